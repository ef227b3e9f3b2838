"""The paper's Section 4 claims, scored on the outputs of :mod:`zeta_theory.rl.experiments`.

Verdicts and statistics live here, in the laboratory; the model package only simulates.

* :data:`CLAIMS` and :func:`evaluate_claims`: the claims of experiments 1-3 with their verdicts and
  intervals; :func:`claims_rule` states the rule in words, with the configuration's numbers.
* :func:`score_claims`: the same verdicts on bare error curves (a dict agent -> (runs, records)
  array on a step grid), for testing the verdict logic on synthetic curves.
* :func:`tolerance_sensitivity`: every claim's verdict at several tolerances (1, 2, 5, 10 % of
  |V*(s_I)| by default); a claim is robust when its verdict is the same at all of them.
* :func:`property_share`: the share of random grid-world instances with the property the paper's
  Fig. 1(a) has (the optimal path avoids the noisy and negative cells), with a binomial interval.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from scipy.stats import binomtest

from verify.claims.registry import Claim, claim_names, get_claim
from zeta_theory.rl.experiments import ExperimentConfig
from zeta_theory.rl.gridworld import DEFAULT_READING, GAMMA, has_property, make_gridworld
from zeta_theory.validation import check_choice, check_int, check_real

__all__ = [
    "CLAIMS",
    "EXPERIMENT_CLAIMS",
    "REPLICATION_PUBLISHED",
    "TOLERANCE_FRACTIONS",
    "PropertyShare",
    "claims_rule",
    "compare_published",
    "evaluate_claims",
    "evidence_flags",
    "property_share",
    "robust_claims",
    "score_claim",
    "score_claims",
    "tolerance_sensitivity",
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


def _start(cfg):
    """The step from which the speed of an agent is measured (the change, in experiment 3)."""
    return cfg.change_at if cfg.experiment == 3 else 0


def _settling_times(res, cfg, tol, metric):
    """Per run: first recorded step from which the error stays below ``tol`` (n_steps if never;
    see :func:`_censored` for which runs never settle)."""
    err = res[metric]
    steps = res["steps"]
    start = _start(cfg)
    ok = err <= tol
    out = np.full(err.shape[0], float(cfg.n_steps))
    for i in range(err.shape[0]):
        bad = np.nonzero(~ok[i] | (steps < start))[0]
        last_bad = bad.max() if bad.size else -1
        if last_bad + 1 < len(steps):
            out[i] = steps[last_bad + 1] - start
    return out


def _censored(res, tol, metric):
    """Per run: True when the run never settles below ``tol`` (its last record is above it): its
    settling time is only known to exceed the run's length."""
    return res[metric][:, -1] > tol


def _error_areas(res, cfg, metric):
    """Per run: the area under the error curve (trapezoid rule on the recorded steps) from the
    start of the measurement (step 0, or the change in experiment 3) to the last record. A run
    that never settles keeps adding area until the end; nothing is capped at the run's length."""
    steps = np.asarray(res["steps"], dtype=np.float64)
    w = steps >= _start(cfg)
    s, e = steps[w], np.asarray(res[metric], dtype=np.float64)[:, w]
    if s.size < 2:
        return np.zeros(e.shape[0])
    return (0.5 * (e[:, 1:] + e[:, :-1]) * np.diff(s)).sum(axis=1)


def _boot_mean_ci(x, confidence, bootstrap, rng):
    """Mean of ``x`` with a ``confidence`` bootstrap percentile interval (resampling the runs).

    A percentile interval lies within [min(x), max(x)], so the interval of a non-negative error is
    never below 0. One value: no interval (nan); all values equal: the degenerate interval."""
    x = np.asarray(x, dtype=np.float64)
    m = float(x.mean())
    if x.size < 2:  # no spread to estimate
        return m, float("nan"), float("nan")
    if np.all(x == x[0]):
        return m, m, m
    means = x[rng.integers(x.size, size=(bootstrap, x.size))].mean(axis=1)
    lo, hi = np.quantile(means, [(1 - confidence) / 2, (1 + confidence) / 2])
    return m, float(lo), float(hi)


def claims_rule(cfg: ExperimentConfig, confidence: float = 0.95) -> str:
    """The verdict rule of :func:`evaluate_claims` in words, with ``cfg``'s numbers."""
    pct = round(100 * confidence)
    return (
        f"A run's final error is its mean policy value error over the last {100 * cfg.final_window_fraction:g} % "
        f"of the steps; 'converges' is reproduced when the {pct} % bootstrap percentile interval (over runs) of "
        f"the mean final error lies below tol = {100 * cfg.converge_tol_fraction:g} % of |V*(s_I)|, not "
        "reproduced when it lies above, inconclusive otherwise ('fails' is the mirror image; inconclusive with "
        "one run or V*(s_I) = 0). 'Moderately more steps': ratio of the mean areas under the error curves "
        "(zeta agent / its original, from step 0, or from the change in experiment 3, to the last step; a run "
        f"that never settles is not capped at the run's length) with a {pct} % bootstrap interval, reproduced "
        f"when the interval lies below {cfg.slowdown_factor:g} and the zeta agent converges, not reproduced when "
        f"it lies above {cfg.slowdown_factor:g} or the zeta agent's final error lies above tol, inconclusive "
        "otherwise. Settling times (first step after which the error stays below tol) are reported with the "
        "number of runs that never settle (censored at the run's length), not used for the verdict."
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
      run) has a ``confidence`` bootstrap percentile interval of its mean across runs entirely below
      ``tol`` (reproduced), entirely above (not reproduced), or straddling it (inconclusive).
      ``tol`` is ``converge_tol_fraction * |V*(s_I)|``. With one run (no interval) or
      ``V*(s_I) = 0`` (no tolerance) every claim is inconclusive.
    * "fails": the mirror image (reproduced when the interval lies above ``tol``).
    * "moderately_slower": the ratio of the mean areas under the error curves (zeta agent / its
      original; from the change in experiment 3) with a bootstrap interval over runs; reproduced
      when the interval lies below ``slowdown_factor`` and the zeta agent converges, not reproduced
      when it lies above or the zeta agent's final error lies above ``tol``. The settling times
      and the number of runs that never settle (censored) are reported alongside.

    A claim whose experiment or agents were not run is omitted. ``seed`` seeds the bootstrap
    stream, shared by the claims in registry order.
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


def score_claims(
    curves: dict,
    steps,
    v_star: float,
    *,
    experiment: int,
    tol_fraction: float = 0.02,
    n_steps: int | None = None,
    change_at: int | None = None,
    final_window_fraction: float = 0.1,
    slowdown_factor: float = 3.0,
    confidence: float = 0.95,
    bootstrap: int = 2000,
    seed: int = 0,
) -> list[dict]:
    """The claims of ``experiment`` scored on bare error curves, by :func:`evaluate_claims`.

    ``curves`` maps an agent name (those of :data:`CLAIMS`: "R-MAX", "BEB", "zeta-R-MAX",
    "zeta-EB", "epsilon-greedy") to an array (runs, records) of non-negative errors recorded at
    ``steps`` (increasing, from 0); ``v_star`` is the optimal value at the start state (the
    tolerance is ``tol_fraction * |v_star|``). ``n_steps`` defaults to the last step, ``change_at``
    (experiment 3) to 30 % of it, the record stride to the first step gap. Returns the scored claims
    (dicts with ``id``, ``verdict``, ``per_agent`` ...) whose agents are all in ``curves``."""
    exp = check_int(experiment, "experiment", low=1, high=3)
    grid = np.asarray(steps, dtype=np.int64)
    if grid.ndim != 1 or grid.size < 1 or np.any(np.diff(grid) <= 0):
        raise ValueError("steps must be a non-empty increasing 1-d grid")
    arrays = {}
    for a, c in curves.items():
        c = np.asarray(c, dtype=np.float64)
        if c.ndim != 2 or c.shape[1] != grid.size:
            raise ValueError(f"curves[{a!r}] must have shape (runs, {grid.size}), not {c.shape}")
        arrays[a] = c
    last = int(grid[-1]) if n_steps is None else check_int(n_steps, "n_steps", low=1)
    cfg = ExperimentConfig(
        experiment=exp,
        n_runs=max((c.shape[0] for c in arrays.values()), default=1),
        n_steps=max(last, 1),
        record_every=int(grid[1] - grid[0]) if grid.size > 1 else 1,
        change_at=round(0.3 * last) if change_at is None else change_at,
        converge_tol_fraction=tol_fraction,
        final_window_fraction=final_window_fraction,
        slowdown_factor=slowdown_factor,
    )
    vs = float(v_star)
    results = {
        exp: {
            a: {"steps": grid, "model_error": c, "agent_error": c, "v_star": np.full(c.shape, vs)}
            for a, c in arrays.items()
        }
    }
    return evaluate_claims(
        results, {exp: cfg}, metric="model_error", confidence=confidence, bootstrap=bootstrap, seed=seed
    )


#: the tolerances of :func:`tolerance_sensitivity` (fractions of |V*(s_I)|)
TOLERANCE_FRACTIONS = (0.01, 0.02, 0.05, 0.10)


def tolerance_sensitivity(
    results: dict,
    cfg_by_exp: dict,
    *,
    metric: str = "model_error",
    fractions=TOLERANCE_FRACTIONS,
    confidence: float = 0.95,
    bootstrap: int = 2000,
    seed: int = 0,
) -> dict:
    """Every claim's verdict with ``converge_tol_fraction`` set to each of ``fractions`` (the rest of
    the configuration and the bootstrap seed unchanged): ``{claim id: {"1%": verdict, ...}}``.
    A claim is robust when all its verdicts are equal (:func:`robust_claims`)."""
    out: dict = {}
    for f in fractions:
        cfgs = {e: dataclasses.replace(c, converge_tol_fraction=float(f)) for e, c in cfg_by_exp.items()}
        label = f"{100 * f:g}%"
        for c in evaluate_claims(results, cfgs, metric=metric, confidence=confidence, bootstrap=bootstrap, seed=seed):
            out.setdefault(c["id"], {})[label] = c["verdict"]
    return out


def robust_claims(sensitivity: dict) -> dict:
    """``{claim id: True}`` when the claim's verdict is the same at every tolerance of ``sensitivity``
    (an output of :func:`tolerance_sensitivity`), else False."""
    return {cid: len(set(v.values())) == 1 for cid, v in sensitivity.items()}


_PARTNER = {"zeta-R-MAX": "R-MAX", "zeta-EB": "BEB"}


def _pct(share: float) -> str:
    """A share as a percentage: whole numbers from 1 %, two significant digits below."""
    p = 100 * share
    return f"{p:.0f}" if p >= 1 else f"{p:.2g}"


def evidence_flags(res: dict, agent: str, kind: str, metric: str, tol: float) -> list[dict]:
    """Flags of one agent's result (an output of :func:`zeta_theory.rl.experiments.run_one`) that say
    how much of its verdict follows from the setup rather than the data: each a dict with ``flag``,
    ``value``, ``text`` and ``decides`` (True when the flag alone fixes the agent's verdict).

    * ``known_at_step_0``: share of pairs the agent marks known before any step (prior pseudo-counts
      counted as visits); all of them in every run: it never explores, and "fails" follows.
    * ``never_tried``: share of pairs never tried by the end (mean over runs).
    * ``random_action_floor`` (acting-policy metric, agents with epsilon > 0): the error of the
      optimal policy mixed with epsilon random actions; above tol, "fails" follows from epsilon.
    * ``never_known`` (zeta-R-MAX): runs that end with no pair marked known.

    Results without these fields (e.g. :func:`score_claims`' bare curves) have no flags."""
    flags: list[dict] = []
    n_pairs = res.get("n_pairs")
    if n_pairs is None:
        return flags
    n_pairs = float(n_pairs)
    if "known_at_start" in res:
        k0 = np.asarray(res["known_at_start"], dtype=np.float64)
        share = float(k0.mean() / n_pairs)
        if share > 0:
            every = bool((k0 == n_pairs).all())
            flags.append(
                {
                    "flag": "known_at_step_0",
                    "value": share,
                    "text": f"{agent} marks {_pct(share)} % of pairs known at step 0"
                    + (" in every run: it never explores" if every else ""),
                    "decides": every and kind == "fails",
                }
            )
    if "untried_at_end" in res:
        u = float(np.mean(res["untried_at_end"]) / n_pairs)
        if u > 0:
            flags.append(
                {
                    "flag": "never_tried",
                    "value": u,
                    "text": f"{agent} never tried {_pct(u)} % of pairs (mean over runs)",
                    "decides": False,
                }
            )
    floor = float(res.get("random_action_floor", 0.0) or 0.0)
    if metric == "agent_error" and floor > 0:
        flags.append(
            {
                "flag": "random_action_floor",
                "value": floor,
                "text": f"random actions alone cost {floor:.2f} (tol {tol:.2f}) in {agent}'s acting policy",
                "decides": floor > tol,
            }
        )
    if agent == "zeta-R-MAX" and "known_at_end" in res:
        none = int((np.asarray(res["known_at_end"]) == 0).sum())
        runs = int(np.asarray(res["known_at_end"]).size)
        if none:
            flags.append(
                {
                    "flag": "never_known",
                    "value": none / runs,
                    "text": f"{agent} ends with no pair marked known in {none}/{runs} runs",
                    "decides": False,
                }
            )
    return flags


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
    its experiment or agents were not run. ``rng`` draws the bootstraps (shared by the claims of a
    run, in registry order)."""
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
        m, lo, hi = _boot_mean_ci(fin, confidence, bootstrap, rng)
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
            orig = results[exp][p]
            a_z = _error_areas(res, cfg, metric)
            a_o = _error_areas(orig, cfg, metric)
            floor = tol * cfg.record_every  # the area of an error at tol over one record interval
            iz = rng.integers(a_z.size, size=(bootstrap, a_z.size))
            io = rng.integers(a_o.size, size=(bootstrap, a_o.size))
            ratios = a_z[iz].mean(axis=1) / np.maximum(a_o[io].mean(axis=1), floor)
            rlo, rhi = np.quantile(ratios, [(1 - confidence) / 2, (1 + confidence) / 2])
            ratio = a_z.mean() / max(a_o.mean(), floor)
            t_z = _settling_times(res, cfg, tol, metric)
            t_o = _settling_times(orig, cfg, tol, metric)
            row.update(
                {
                    "compared_with": p,
                    "area_mean": float(a_z.mean()),
                    "area_mean_original": float(a_o.mean()),
                    "ratio": float(ratio),
                    "ratio_ci_low": float(rlo),
                    "ratio_ci_high": float(rhi),
                    "factor": cfg.slowdown_factor,
                    "settling_mean": float(t_z.mean()),
                    "settling_mean_original": float(t_o.mean()),
                    "censored_runs": int(_censored(res, tol, metric).sum()),
                    "censored_runs_original": int(_censored(orig, tol, metric).sum()),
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
        row["evidence"] = evidence_flags(res, a, kind, metric, tol)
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
        "evidence": [f for r in rows for f in r["evidence"]],
        "decided_by_setup": any(f["decides"] for r in rows for f in r["evidence"]),
    }


#: The published replication's Figure 2 (experiment 1, correct prior, the paper's metric with the
#: sign dropped; Chartouny, Nadal, Khamassi, ReScience C): the mean error over the last 500 steps
#: and the error at step 900, per agent.
REPLICATION_PUBLISHED = {
    "last 500 steps": {"R-MAX": 0.16, "zeta-R-MAX": 0.15, "BEB": 0.19, "zeta-EB": 0.12, "epsilon-greedy": 0.16},
    "step 900": {"R-MAX": 1.37, "zeta-R-MAX": 8.19, "BEB": 0.54, "zeta-EB": 0.43, "epsilon-greedy": 0.37},
}


def compare_published(
    results_exp1: dict,
    cfg: ExperimentConfig,
    published: dict | None = None,
    *,
    metric: str = "model_error",
    confidence: float = 0.95,
    bootstrap: int = 2000,
    seed: int = 0,
) -> list[dict]:
    """The published numbers (default :data:`REPLICATION_PUBLISHED`) beside ours: for each agent of
    ``results_exp1`` (experiment 1's outputs of :func:`run_one`) and measure, our mean over runs with a
    ``confidence`` bootstrap percentile interval, and whether the published number lies in it.
    "last 500 steps": a run's mean over the records with ``n_steps - 500 <= step < n_steps`` (the
    replication records every 50 steps before acting, so its last record is step 2950); "step 900":
    the record at step 900. A measure the run has no record for is left out."""
    published = REPLICATION_PUBLISHED if published is None else published
    rng = np.random.default_rng(seed)
    rows = []
    for measure, by_agent in published.items():
        for agent, value in by_agent.items():
            if agent not in results_exp1:
                continue
            res = results_exp1[agent]
            steps = np.asarray(res["steps"])
            err = np.asarray(res[metric], dtype=np.float64)
            if measure == "step 900":
                w = steps == 900
            else:
                w = (steps >= cfg.n_steps - 500) & (steps < cfg.n_steps)
            if not w.any():
                continue
            x = err[:, w].mean(axis=1)
            m, lo, hi = _boot_mean_ci(x, confidence, bootstrap, rng)
            rows.append(
                {
                    "agent": agent,
                    "measure": measure,
                    "published": float(value),
                    "mean": m,
                    "ci_low": lo,
                    "ci_high": hi,
                    "inside": bool(lo <= value <= hi),
                }
            )
    return rows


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
            "ratio of mean areas under the error curves (zeta agent / its original) with a bootstrap interval"
            if kind == "moderately_slower"
            else "per agent: the mean final policy value error with its bootstrap interval, against tol"
        ),
        check=functools.partial(score_claim, (exp, cid, text, agents, kind)),
        level="experiment",
        experiment=exp,
        meta={"id": cid, "text": text, "agents": agents, "kind": kind},
    )
    for exp, cid, text, agents, kind in CLAIMS
)
