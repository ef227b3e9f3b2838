"""The paper's Section 4 claims, scored on the outputs of :mod:`zeta_theory.rl.experiments`.

Verdicts and statistics live here, in the laboratory; the model package only simulates.

* :data:`CLAIMS` and :func:`evaluate_claims`: the claims of experiments 1-3 with their verdicts and
  intervals; :func:`claims_rule` states the rule in words, with the configuration's numbers.
* :func:`property_share`: the share of random grid-world instances with the property the paper's
  Fig. 1(a) has (the optimal path avoids the noisy and negative cells), with a binomial interval.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from verify.claims.registry import Claim, claim_names, get_claim
from zeta_theory.rl.experiments import ExperimentConfig
from zeta_theory.rl.gridworld import DEFAULT_READING, GAMMA, has_property, make_gridworld
from zeta_theory.validation import check_choice, check_int, check_real

__all__ = [
    "CLAIMS",
    "EXPERIMENT_CLAIMS",
    "PropertyShare",
    "claims_rule",
    "evaluate_claims",
    "property_share",
    "score_claim",
]


# ----------------------------------------------------------------------------- claims and verdicts
#: The paper's Section 4 claims: (experiment, id, text, agents, kind)
CLAIMS = [
    (1, "1a", "With correct assumptions R-MAX and BEB converge to the optimal policy", ("R-MAX", "BEB"), "converges"),
    (
        1,
        "1b",
        "zeta-R-MAX and zeta-EB converge to the correct final policy without that knowledge",
        ("zeta-R-MAX", "zeta-EB"),
        "converges",
    ),
    (
        1,
        "1c",
        "zeta-R-MAX and zeta-EB need only moderately more steps than R-MAX and BEB",
        ("zeta-R-MAX", "zeta-EB"),
        "moderately_slower",
    ),
    (1, "1d", "epsilon-greedy does not find the optimal policy in reasonable time", ("epsilon-greedy",), "fails"),
    (
        2,
        "2a",
        "With wrong priors/thresholds R-MAX and BEB do not converge to the optimal policy",
        ("R-MAX", "BEB"),
        "fails",
    ),
    (2, "2b", "zeta-R-MAX and zeta-EB again converge to the optimal policy", ("zeta-R-MAX", "zeta-EB"), "converges"),
    (3, "3a", "After the change at step {change_at}, R-MAX and BEB cannot compensate", ("R-MAX", "BEB"), "fails"),
    (
        3,
        "3b",
        "After the change, zeta-R-MAX and zeta-EB refocus and recover the optimal policy",
        ("zeta-R-MAX", "zeta-EB"),
        "converges",
    ),
]


def _final_errors(res, cfg, metric):
    steps = res["steps"]
    w = steps >= (1.0 - cfg.final_window_fraction) * cfg.n_steps
    return res[metric][:, w].mean(axis=1)


def _settling_times(res, cfg, tol, metric):
    """Per run: first recorded step from which the error stays below ``tol`` (n_steps if never)."""
    err = res[metric]
    steps = res["steps"]
    start = cfg.change_at if cfg.experiment == 3 else 0
    ok = err <= tol
    out = np.full(err.shape[0], float(cfg.n_steps))
    for i in range(err.shape[0]):
        bad = np.nonzero(~ok[i] | (steps < start))[0]
        last_bad = bad.max() if bad.size else -1
        if last_bad + 1 < len(steps):
            out[i] = steps[last_bad + 1] - start
    return out


def _t_ci(x, confidence=0.95):
    from scipy.special import stdtrit  # the t quantile, without importing scipy.stats (1 s)

    x = np.asarray(x, dtype=np.float64)
    m = float(x.mean())
    if x.size < 2:  # no spread to estimate
        return m, float("nan"), float("nan")
    if np.all(x == x[0]):
        return m, m, m
    se = float(x.std(ddof=1) / np.sqrt(x.size))
    q = float(stdtrit(x.size - 1, 0.5 + confidence / 2))
    return m, m - q * se, m + q * se


def claims_rule(cfg: ExperimentConfig, confidence: float = 0.95) -> str:
    """The verdict rule of :func:`evaluate_claims` in words, with ``cfg``'s numbers."""
    pct = round(100 * confidence)
    return (
        f"A run's final error is its mean policy value error over the last {100 * cfg.final_window_fraction:g} % "
        f"of the steps; 'converges' is reproduced when the {pct} % t-interval of the mean final error across "
        f"runs lies below tol = {100 * cfg.converge_tol_fraction:g} % of |V*(s_I)|, not reproduced when it lies "
        "above, inconclusive otherwise ('fails' is the mirror image; inconclusive with one run or V*(s_I) = 0). 'Moderately more steps': ratio of mean "
        "settling times (first step after which the error stays below tol; never = full length) with a "
        f"{pct} % bootstrap interval, reproduced when below {cfg.slowdown_factor:g} (and the zeta agent "
        "converges), not reproduced when above."
    )


def evaluate_claims(
    results: dict,
    cfg_by_exp: dict,
    *,
    metric: str = "model_error",
    confidence: float = 0.95,
    bootstrap: int = 2000,
    seed: int = 0,
) -> list[dict]:
    """Score the experiment-level claims of the registry (the built-in ones are :data:`CLAIMS`,
    registered as ``exp1a`` ... ``exp3b``) on ``results[experiment][agent]`` (outputs of
    :func:`run_one`), in registry order.

    * "converges": the final error (mean over the last ``final_window_fraction`` of the steps, per
      run) has a ``confidence`` t-interval across runs entirely below ``tol`` (reproduced), entirely
      above (not reproduced), or straddling it (inconclusive). ``tol`` is
      ``converge_tol_fraction * |V*(s_I)|``. With one run (no interval) or ``V*(s_I) = 0`` (no
      tolerance) every claim is inconclusive.
    * "fails": the mirror image (reproduced when the interval lies above ``tol``).
    * "moderately_slower": the ratio of mean settling times (zeta agent / its original, runs that
      never settle count as the full length) with a bootstrap interval over runs; reproduced when
      the interval lies below ``slowdown_factor``, not reproduced when above, and the zeta agent
      must also converge.
    A claim whose experiment or agents were not run is omitted.
    """
    rng = np.random.default_rng(seed)
    out = []
    for name in claim_names(level="experiment"):
        scored = get_claim(name).check(
            results, cfg_by_exp, metric=metric, confidence=confidence, bootstrap=bootstrap, rng=rng
        )
        if scored is not None:
            out.append(scored)
    return out


_PARTNER = {"zeta-R-MAX": "R-MAX", "zeta-EB": "BEB"}


def score_claim(
    claim_row: tuple,
    results: dict,
    cfg_by_exp: dict,
    *,
    metric: str,
    confidence: float,
    bootstrap: int,
    rng: np.random.Generator,
) -> dict | None:
    """Score one claim of :data:`CLAIMS` (``claim_row``) as :func:`evaluate_claims` describes; None when
    its experiment or agents were not run. ``rng`` draws the bootstrap of the speed claims (shared
    by the claims of a run, in registry order)."""
    exp, cid, text, agents, kind = claim_row
    partner = _PARTNER
    if exp not in results or any(a not in results[exp] for a in agents):
        return None
    cfg = cfg_by_exp[exp]
    rows, verdicts = [], []
    for a in agents:
        res = results[exp][a]
        vstar = float(np.mean(res["v_star"][:, -1]))
        tol = cfg.converge_tol_fraction * abs(vstar)
        fin = _final_errors(res, cfg, metric)
        m, lo, hi = _t_ci(fin, confidence)
        row = {
            "agent": a,
            "final_error_mean": m,
            "ci_low": lo,
            "ci_high": hi,
            "tol": tol,
            "converged_runs": int((fin <= tol).sum()),
            "runs": int(fin.size),
        }
        if fin.size < 2 or not tol > 0:
            # one run has no interval; V*(s_I) = 0 leaves no tolerance relative to it
            row["note"] = "one run: no confidence interval" if fin.size < 2 else "V*(s_I) = 0: no relative tolerance"
            v = "inconclusive"
        elif kind == "converges":
            v = "reproduced" if hi < tol else ("not reproduced" if lo > tol else "inconclusive")
        elif kind == "fails":
            v = "reproduced" if lo > tol else ("not reproduced" if hi < tol else "inconclusive")
        else:
            p = partner[a]
            if p not in results[exp]:
                continue
            t_z = _settling_times(res, cfg, tol, metric)
            t_o = _settling_times(results[exp][p], cfg, tol, metric)
            ratios = []
            for _ in range(bootstrap):
                i = rng.integers(t_z.size, size=t_z.size)
                j = rng.integers(t_o.size, size=t_o.size)
                ratios.append(t_z[i].mean() / max(t_o[j].mean(), cfg.record_every))
            rlo, rhi = np.quantile(ratios, [(1 - confidence) / 2, (1 + confidence) / 2])
            ratio = t_z.mean() / max(t_o.mean(), cfg.record_every)
            row.update(
                {
                    "compared_with": p,
                    "settling_mean": float(t_z.mean()),
                    "settling_mean_original": float(t_o.mean()),
                    "ratio": float(ratio),
                    "ratio_ci_low": float(rlo),
                    "ratio_ci_high": float(rhi),
                    "factor": cfg.slowdown_factor,
                }
            )
            conv = hi < tol
            if conv and rhi <= cfg.slowdown_factor:
                v = "reproduced"
            elif lo > tol or rlo > cfg.slowdown_factor:
                v = "not reproduced"
            else:
                v = "inconclusive"
        row["verdict"] = v
        rows.append(row)
        verdicts.append(v)
    if not verdicts:
        return None
    if all(v == "reproduced" for v in verdicts):
        verdict = "reproduced"
    elif any(v == "not reproduced" for v in verdicts):
        verdict = "not reproduced"
    else:
        verdict = "inconclusive"
    return {
        "experiment": exp,
        "id": cid,
        "claim": text.format(change_at=cfg.change_at),
        "kind": kind,
        "metric": metric,
        "verdict": verdict,
        "per_agent": rows,
    }


@dataclass(frozen=True)
class PropertyShare:
    """Share of random instances with the property: ``count`` of ``n``, ``share``, and a
    ``confidence`` interval ``(low, high)`` by ``method`` ("clopper-pearson" or "wilson")."""

    count: int
    n: int
    share: float
    low: float
    high: float
    confidence: float
    method: str
    reading: str
    first_seed: int


def property_share(
    n_instances: int = 1000,
    *,
    first_seed: int = 0,
    reading: str = DEFAULT_READING,
    gamma: float = GAMMA,
    confidence: float = 0.95,
    method: str = "clopper-pearson",
) -> PropertyShare:
    """Measure the share of instances (seeds ``first_seed .. first_seed + n - 1``) with the property."""
    from scipy.stats import binomtest

    n = check_int(n_instances, "n_instances", low=1)
    first = check_int(first_seed, "first_seed", low=0)
    confidence = check_real(confidence, "confidence", low=0.0, high=1.0, low_open=True, high_open=True)
    method = check_choice(method, "method", ("clopper-pearson", "wilson"))
    count = sum(has_property(make_gridworld(first + i, reading=reading), gamma) for i in range(n))
    ci = binomtest(count, n).proportion_ci(
        confidence_level=confidence, method="exact" if method == "clopper-pearson" else "wilson"
    )
    return PropertyShare(int(count), n, count / n, float(ci.low), float(ci.high), confidence, method, reading, first)


#: The claims of :data:`CLAIMS` as registry entries (level "experiment": scored by
#: ``zeta-verify experiments`` on the experiments' curves, in this order).
EXPERIMENT_CLAIMS = tuple(
    Claim(
        name=f"exp{cid}",
        statement=f"Experiment {exp}: " + text.replace(" at step {change_at}", ""),
        statistic=(
            "ratio of mean settling times (zeta agent / its original) with a bootstrap interval"
            if kind == "moderately_slower"
            else "per agent: the mean final policy value error with its t-interval, against tol"
        ),
        check=functools.partial(score_claim, (exp, cid, text, agents, kind)),
        level="experiment",
    )
    for exp, cid, text, agents, kind in CLAIMS
)
