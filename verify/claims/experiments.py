"""The paper's Section 4 claims, scored on the outputs of :mod:`zeta_theory.rl.experiments`.

Verdicts and statistics live here, in the laboratory; the model package only simulates.

* :data:`CLAIMS` and :func:`evaluate_claims`: the claims of experiments 1-3 with their verdicts and
  intervals; :func:`claims_rule` states the rule in words, with the configuration's numbers.
* :func:`score_claims`: the same verdicts on bare error curves (a dict agent -> (runs, records)
  array on a step grid), for testing the verdict logic on synthetic curves.
* :func:`reading_profile`: a scored claim's verdict at every value of its reading's constant (the
  tolerance of "converges", the factor of "moderately more steps"), from the claim's own numbers;
  each scored claim also carries ``critical`` (the value at which its verdict changes, with a
  bootstrap interval over runs), ``depends_on_reading`` and the constant-free ``exact_optimal``
  share (runs whose final greedy policy is exactly optimal at the start state).
* :func:`km_median`, :func:`rmst`: Kaplan-Meier median and restricted mean of right-censored times
  (claim 1c's settling times).
* :func:`experiment_calibration_families`: synthetic final errors and curves with a known truth,
  through each claim kind's rule (for :mod:`verify.calibration`).
* :func:`tolerance_sensitivity`: every claim's verdict at several tolerances (1, 2, 5, 10 % of
  |V*(s_I)| by default); a claim is robust when its verdict is the same at all of them.
* :func:`property_share`: the share of random grid-world instances with the property the paper's
  Fig. 1(a) has (the optimal path avoids the noisy and negative cells), with a binomial interval.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.special import betaincinv, stdtrit

from verify.claims.api import CalibrationFamily
from verify.claims.registry import Claim, claim_names, get_claim
from verify.stats import expanded_percentile_level
from zeta_theory.rl.experiments import ExperimentConfig
from zeta_theory.rl.gridworld import DEFAULT_READING, GAMMA, has_property, make_gridworld
from zeta_theory.validation import check_choice, check_int, check_real

__all__ = [
    "CLAIMS",
    "EXACT_TOL",
    "EXPERIMENT_CLAIMS",
    "LEVEL_QUANTILE",
    "POLICY_CLAIMS",
    "PROFILE_GRID",
    "REPLICATION_PROVENANCE",
    "REPLICATION_PUBLISHED",
    "REPLICATION_PUBLISHED_SE",
    "REPLICATION_RERUN",
    "REPLICATION_RUNS",
    "REPLICATION_STORED_FILE",
    "TOLERANCE_FRACTIONS",
    "PropertyShare",
    "claims_rule",
    "compare_published",
    "evaluate_claims",
    "evidence_flags",
    "experiment_calibration_families",
    "km_median",
    "property_share",
    "reading_profile",
    "rmst",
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


def _adjusted(x, confidence, bootstrap, rng, k):
    """Mean of ``x`` with its ``confidence`` interval and, for a claim over ``k`` agents, the
    interval at ``1 - (1 - confidence) / k`` from the same bootstrap draws: the bound a claim
    refuted by *any* one of its ``k`` agents uses (Bonferroni), so that its rate of wrong refusals
    stays at the rule's level."""
    x = np.asarray(x, dtype=np.float64)
    if x.size < 2 or np.all(x == x[0]):  # no resampling: the interval is nan or degenerate
        m, lo, hi = _boot_mean_ci(x, confidence, bootstrap, rng)
        return m, lo, hi, lo, hi
    a = expanded_percentile_level((1 - confidence) / max(k, 1), x.size)
    qs = [(1 - confidence) / 2, (1 + confidence) / 2, a / 2, 1 - a / 2]  # both from the same draws
    lo, hi, lo_k, hi_k = np.quantile(_resample_means(x, bootstrap, rng), qs)
    return float(x.mean()), float(lo), float(hi), float(lo_k), float(hi_k)


def _resample_means(x: np.ndarray, bootstrap: int, rng) -> np.ndarray:
    """The means of ``bootstrap`` resamples of the runs ``x`` (with replacement), drawn from ``rng``."""
    return x[rng.integers(x.size, size=(bootstrap, x.size))].mean(axis=1)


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
    lo, hi = np.quantile(_resample_means(x, bootstrap, rng), [(1 - confidence) / 2, (1 + confidence) / 2])
    return m, float(lo), float(hi)


#: a final error at most this fraction of max(1, |V*(s_I)|) is exactly optimal (rounding level)
EXACT_TOL = 1e-9

#: the grid of each reading's constant the verdicts are profiled over (:func:`reading_profile`)
PROFILE_GRID = {
    "converge_tol_fraction": tuple(round(0.0025 * i, 4) for i in range(1, 41)),  # 0.25 % .. 10 % of |V*|
    "slowdown_factor": tuple(round(1.0 + 0.25 * i, 2) for i in range(0, 21)),  # 1 .. 6
}

#: claim 1c's error level: this quantile of the original agent's final errors (the level three in
#: four of its runs end at or below; at the mean, about half its own runs would never settle and
#: its median time would lie at the horizon)
LEVEL_QUANTILE = 0.75

#: claims whose words are about the policy itself ("converge to the optimal policy", "the correct
#: final policy", "does not find the optimal policy", "recover the optimal policy"): their headline
#: verdict is the exact-optimal reading, the tolerance profile beside it. 1c (speed) and 3a
#: ("cannot compensate": the error) are about the error and keep the tolerance reading.
POLICY_CLAIMS = ("1a", "1b", "1d", "2a", "2b", "3b")


def _exact_optimal(res, metric) -> np.ndarray:
    """Per run: the last record's error is at rounding level (the final greedy policy is optimal
    from the start state: its value there is V*(s_I))."""
    last = np.asarray(res[metric], dtype=np.float64)[:, -1]
    scale = np.maximum(1.0, np.abs(np.asarray(res["v_star"], dtype=np.float64)[:, -1]))
    return last <= EXACT_TOL * scale


def _clopper_pearson(k: int, n: int, confidence: float) -> tuple[float, float]:
    """Exact binomial interval of ``k`` successes in ``n`` trials: the beta quantiles, by
    ``scipy.special.betaincinv`` (what ``scipy.stats.beta.ppf`` computes, the same floats, without
    importing scipy.stats)."""
    a = 1 - confidence
    lo = 0.0 if k == 0 else float(betaincinv(k, n - k + 1, a / 2))
    hi = 1.0 if k == n else float(betaincinv(k + 1, n - k, 1 - a / 2))
    return lo, hi


def _share_verdict(lo: float, hi: float, kind: str) -> str:
    """The policy reading of a claim: 'converges' is reproduced when the interval of the share of
    runs ending on an exactly optimal policy lies above 1/2 (most runs), not reproduced below; 'fails'
    is the mirror image."""
    if kind == "fails":
        return "reproduced" if hi < 0.5 else ("not reproduced" if lo > 0.5 else "inconclusive")
    return "reproduced" if lo > 0.5 else ("not reproduced" if hi < 0.5 else "inconclusive")


def km_median(times, censored) -> float:
    """Kaplan-Meier median of right-censored ``times`` (``censored[i]``: only known to exceed
    ``times[i]``): the first time at which the survival estimate reaches 1/2; ``inf`` when it never
    does (more than half the runs are still censored: the median lies beyond the horizon)."""
    t = np.asarray(times, dtype=np.float64)
    c = np.asarray(censored, dtype=bool)
    surv = 1.0
    for u in np.unique(t[~c]):
        at_risk = int((t >= u).sum())
        d = int(((t == u) & ~c).sum())
        surv *= 1.0 - d / at_risk
        if surv <= 0.5 + 1e-12:  # rounding: 0.6 * (1 - 1/6) is 0.5
            return float(u)
    return float("inf")


def _km_medians(times: np.ndarray, censored: np.ndarray) -> np.ndarray:
    """:func:`km_median` of each row of ``times`` (B, n) / ``censored`` (B, n), vectorised for
    censoring after every event (a run that never settles is censored at the horizon, after all
    the settling times): the Kaplan-Meier curve is then the empirical one, and the median the
    ceil(n/2)-th smallest time, ``inf`` when that one is censored."""
    t = np.where(censored, np.inf, times)
    if np.any(censored) and np.min(times[censored]) < np.max(np.where(censored, -np.inf, times)):
        return np.array([km_median(a, b) for a, b in zip(times, censored, strict=True)])
    k = -(-t.shape[1] // 2)
    return np.sort(t, axis=1)[:, k - 1]


def rmst(times, censored, horizon: float) -> float:
    """Restricted mean survival time: the area under the Kaplan-Meier curve from 0 to ``horizon``
    (bounded by the horizon; :func:`km_median` is not)."""
    t = np.asarray(times, dtype=np.float64)
    c = np.asarray(censored, dtype=bool)
    surv, prev, area = 1.0, 0.0, 0.0
    for u in np.unique(t[~c]):
        if u > horizon:
            break
        area += surv * (u - prev)
        prev = u
        surv *= 1.0 - int(((t == u) & ~c).sum()) / int((t >= u).sum())
    return float(area + surv * (horizon - prev))


def _quantiles(x, confidence) -> tuple[float, float]:
    """Percentile interval of bootstrap replicates that may be infinite (no interpolation)."""
    x = np.asarray(x, dtype=np.float64)
    with np.errstate(invalid="ignore"):  # infinite replicates: no interpolation, no warning
        lo = float(np.quantile(x, (1 - confidence) / 2, method="lower"))
        hi = float(np.quantile(x, (1 + confidence) / 2, method="higher"))
    return lo, hi


def _survival_ratio(res, orig, cfg, metric, confidence, bootstrap, rng, k: int = 1) -> dict:
    """Claim 1c's speed: the level is the error the original reaches (the :data:`LEVEL_QUANTILE`
    quantile of its runs' final errors: three in four of its runs end at or below it); per run, the
    time (from the start of the measurement) from which the error stays at or below it to the end,
    censored at the horizon when the last record is above it. The ratio of the Kaplan-Meier medians
    (zeta agent / original; ``inf`` when the zeta agent's median lies beyond the horizon), with a
    bootstrap interval over runs (and its lower end at the ``k``-agent Bonferroni level, the bound a
    refusal by any one agent uses), and the restricted means to the horizon beside it."""
    level = float(np.quantile(_final_errors(orig, cfg, metric), LEVEL_QUANTILE))
    floor = float(cfg.record_every)  # a median of 0 (settled at the first record) counts as one stride
    t_z, t_o = _settling_times(res, cfg, level, metric), _settling_times(orig, cfg, level, metric)
    c_z, c_o = _censored(res, level, metric), _censored(orig, level, metric)
    horizon = float(cfg.n_steps - _start(cfg))

    def ratio(iz, io):
        mz, mo = km_median(t_z[iz], c_z[iz]), km_median(t_o[io], c_o[io])
        if math.isinf(mo):
            return float("nan") if math.isinf(mz) else 0.0
        return mz / max(mo, floor)

    point = ratio(np.arange(t_z.size), np.arange(t_o.size))
    iz = rng.integers(t_z.size, size=(bootstrap, t_z.size))
    io = rng.integers(t_o.size, size=(bootstrap, t_o.size))
    mz, mo = _km_medians(t_z[iz], c_z[iz]), _km_medians(t_o[io], c_o[io])
    with np.errstate(invalid="ignore"):
        reps = np.where(np.isinf(mo), np.where(np.isinf(mz), np.nan, 0.0), mz / np.maximum(mo, floor))
    reps = reps[~np.isnan(reps)]
    nan = float("nan")
    lo, hi = _quantiles(reps, confidence) if reps.size else (nan, nan)
    lo_k = _quantiles(reps, 1 - (1 - confidence) / k)[0] if reps.size else nan
    r_z, r_o = rmst(t_z, c_z, horizon), rmst(t_o, c_o, horizon)
    return {
        "level": level,
        "median_time": km_median(t_z, c_z),
        "median_time_original": km_median(t_o, c_o),
        "rmst": r_z,
        "rmst_original": r_o,
        "rmst_ratio": r_z / max(r_o, floor),
        "survival_ratio": point,
        "survival_ratio_ci_low": lo,
        "survival_ratio_ci_high": hi,
        "survival_ratio_ci_low_any": lo_k,
        "horizon": horizon,
        "censored_at_level": int(c_z.sum()),
        "censored_at_level_original": int(c_o.sum()),
    }


def _critical_tolerance(rows: list, kind: str) -> dict:
    """The tolerance (fraction of |V*(s_I)|) at which a 'converges' / 'fails' claim's verdict changes:
    the largest (converges) or smallest (fails) agent's mean final error over |V*(s_I)|. Its interval
    is the band of tolerances at which the verdict is neither reproduced nor not reproduced, from
    the agents' bootstrap intervals over runs (converges: from the largest Bonferroni lower end to
    the largest upper end; fails: from the smallest lower end to the smallest Bonferroni upper end),
    so the verdict at the default is decided exactly when the default lies outside it."""
    if any("note" in r for r in rows):
        nan = float("nan")
        return {"parameter": "converge_tol_fraction", "value": nan, "ci": [nan, nan]}
    scale = [r["v_star_abs"] for r in rows]
    mean = [r["final_error_mean"] / v for r, v in zip(rows, scale, strict=True)]
    if kind == "converges":
        lo = max(r["ci_low_any"] / v for r, v in zip(rows, scale, strict=True))
        hi = max(r["ci_high"] / v for r, v in zip(rows, scale, strict=True))
        value = max(mean)
    else:
        lo = min(r["ci_low"] / v for r, v in zip(rows, scale, strict=True))
        hi = min(r["ci_high_any"] / v for r, v in zip(rows, scale, strict=True))
        value = min(mean)
    return {"parameter": "converge_tol_fraction", "value": float(value), "ci": [float(lo), float(hi)]}


def _verdict_at(rows: list, kind: str, parameter: str, value: float) -> str:
    """A claim's overall verdict with its reading's constant set to ``value``, from its per-agent
    numbers (the intervals do not depend on the constant)."""
    verdicts = []
    for r in rows:
        if "note" in r:
            verdicts.append("inconclusive")
            continue
        tol = r["tol"] if parameter != "converge_tol_fraction" else value * r["v_star_abs"]
        lo, hi, lo_k, hi_k = r["ci_low"], r["ci_high"], r["ci_low_any"], r["ci_high_any"]
        if kind == "fails":
            v = "reproduced" if lo > tol else ("not reproduced" if hi_k < tol else "inconclusive")
        elif kind == "converges":
            v = "reproduced" if hi < tol else ("not reproduced" if lo_k > tol else "inconclusive")
        else:
            factor = value if parameter == "slowdown_factor" else r["factor"]
            rlo, rhi = r["survival_ratio_ci_low_any"], r["survival_ratio_ci_high"]
            if hi < tol and rhi <= factor:
                v = "reproduced"
            elif lo_k > tol or rlo > factor:
                v = "not reproduced"
            else:
                v = "inconclusive"
        verdicts.append(v)
    return _overall(verdicts)


def _overall(verdicts: list) -> str:
    if verdicts and all(v == "reproduced" for v in verdicts):
        return "reproduced"
    if any(v == "not reproduced" for v in verdicts):
        return "not reproduced"
    return "inconclusive"


def reading_profile(claim: dict, grid=None) -> dict:
    """A scored claim's verdict at every value of its reading's constant: ``{"parameter", "values",
    "verdicts"}`` (``grid`` defaults to :data:`PROFILE_GRID` of the parameter). The tolerance of
    "converges"/"fails" is a fraction of |V*(s_I)|; the factor of "moderately more steps" is
    profiled at the configured tolerance."""
    parameter = "slowdown_factor" if claim["kind"] == "moderately_slower" else "converge_tol_fraction"
    values = tuple(PROFILE_GRID[parameter] if grid is None else grid)
    return {
        "parameter": parameter,
        "values": [float(v) for v in values],
        "verdicts": [_verdict_at(claim["per_agent"], claim["kind"], parameter, float(v)) for v in values],
    }


def claims_rule(cfg: ExperimentConfig, confidence: float = 0.95) -> str:
    """The verdict rule of :func:`evaluate_claims` in words, with ``cfg``'s numbers."""
    pct = round(100 * confidence)
    return (
        f"A run's final error is its mean policy value error over the last {100 * cfg.final_window_fraction:g} % "
        f"of the steps; 'converges' is reproduced when the {pct} % bootstrap percentile interval (over runs) of "
        f"the mean final error lies below tol = {100 * cfg.converge_tol_fraction:g} % of |V*(s_I)|, not "
        "reproduced when it lies above, inconclusive otherwise ('fails' is the mirror image; inconclusive with "
        "one run or V*(s_I) = 0). 'The correct final policy' (1b) is read about the policy: the share of runs "
        f"whose last greedy policy is exactly optimal at s_I (error <= {EXACT_TOL:g} max(1, |V*|)), reproduced "
        f"when its {pct} % Clopper-Pearson interval lies above 1/2, not reproduced below; the other claims show "
        "this reading beside their tolerance verdict. 'Moderately more steps': per run, the time (from step 0, "
        "or from the change in experiment 3) from which the error stays at or below the level its original reaches "
        f"(the {100 * LEVEL_QUANTILE:g} % quantile of the original's final errors), censored at the horizon when it never does; the ratio of the Kaplan-Meier median times "
        f"(zeta agent / its original; infinite when the median lies beyond the horizon) with a {pct} % bootstrap "
        f"interval, reproduced when the interval lies at or below {cfg.slowdown_factor:g} and the zeta agent "
        f"converges, not reproduced when it lies above {cfg.slowdown_factor:g} or the zeta agent's final error "
        "lies above tol, inconclusive otherwise; the ratio of error-curve areas and of restricted mean times are "
        "reported beside it. Each claim's critical value is the value of its reading's constant (tol as a "
        "fraction of |V*(s_I)|, or the factor) at which its verdict changes, with a bootstrap interval over runs; "
        "a verdict whose critical interval contains the default depends on the reading."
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
      optimal policy mixed with epsilon random actions, and (``epsilon_soft_floor``, when recorded)
      the least error of any epsilon-soft policy; above tol, "fails" follows from epsilon.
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
        soft = res.get("epsilon_soft_floor")
        text = f"random actions alone cost {floor:.2f} under the optimal policy"
        if soft is not None:  # the least error of any acting policy with these random actions
            text += f", at least {float(soft):.2f} under any epsilon-soft policy"
        flags.append(
            {
                "flag": "random_action_floor",
                "value": floor,
                "text": text + f" (tol {tol:.2f}) in {agent}'s acting policy",
                "decides": (floor if soft is None else float(soft)) > tol,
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
    # the reading's numbers draw from a stream of their own: the verdicts' bootstraps stay as they were
    aux = rng.spawn(1)[0]
    rows, verdicts = [], []
    for a in agents:
        res = results[exp][a]
        vstar = float(np.mean(res["v_star"][:, -1]))
        tol = cfg.converge_tol_fraction * abs(vstar)
        fin = _final_errors(res, cfg, metric)
        m, lo, hi, lo_k, hi_k = _adjusted(fin, confidence, bootstrap, rng, len(agents))
        exact = _exact_optimal(res, metric)
        k = int(exact.sum())
        s_lo, s_hi = _clopper_pearson(k, int(exact.size), confidence)
        row = {
            "agent": a,
            "final_error_mean": m,
            "ci_low": lo,
            "ci_high": hi,
            "ci_low_any": lo_k,
            "ci_high_any": hi_k,
            "tol": tol,
            "v_star_abs": abs(vstar),
            "converged_runs": int((fin <= tol).sum()),
            "runs": int(fin.size),
            "exact_optimal_runs": k,
            "exact_optimal_share": k / exact.size,
            "exact_optimal_ci": [s_lo, s_hi],
            "policy_verdict": _share_verdict(s_lo, s_hi, "fails" if kind == "fails" else "converges"),
        }
        if "final_policy_optimal" in res:  # every state's action optimal in the true model
            row["optimal_everywhere_runs"] = int(np.asarray(res["final_policy_optimal"]).sum())
        if fin.size < 2 or not tol > 0:
            # one run has no interval; V*(s_I) = 0 leaves no tolerance relative to it
            row["note"] = "one run: no confidence interval" if fin.size < 2 else "V*(s_I) = 0: no relative tolerance"
            v = "inconclusive"
        elif kind == "converges":
            v = "reproduced" if hi < tol else ("not reproduced" if lo_k > tol else "inconclusive")
        elif kind == "fails":
            v = "reproduced" if lo > tol else ("not reproduced" if hi_k < tol else "inconclusive")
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
            surv = _survival_ratio(res, orig, cfg, metric, confidence, bootstrap, aux, len(agents))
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
                    **surv,
                }
            )
            conv = hi < tol
            shi = surv["survival_ratio_ci_high"]
            if conv and shi <= cfg.slowdown_factor:
                v = "reproduced"
            elif lo_k > tol or surv["survival_ratio_ci_low_any"] > cfg.slowdown_factor:
                v = "not reproduced"
            else:
                v = "inconclusive"
        row["verdict"] = v
        row["evidence"] = evidence_flags(res, a, kind, metric, tol)
        rows.append(row)
        verdicts.append(v)
    if not verdicts:
        return None
    tolerance_verdict = _overall(verdicts)
    policy_verdict = _overall([r["policy_verdict"] for r in rows])
    if kind == "moderately_slower":
        crit = _critical_factor(rows)
        default = float(cfg.slowdown_factor)
    else:
        crit = _critical_tolerance(rows, kind)
        default = float(cfg.converge_tol_fraction)
    lo_c, hi_c = crit["ci"]
    depends = bool(lo_c <= default <= hi_c) if not (math.isnan(lo_c) or math.isnan(hi_c)) else True
    reading = "policy" if cid in POLICY_CLAIMS else ("factor" if kind == "moderately_slower" else "tolerance")
    claim = {
        "experiment": exp,
        "id": cid,
        "claim": text.format(change_at=cfg.change_at),
        "kind": kind,
        "metric": metric,
        "verdict": policy_verdict if reading == "policy" else tolerance_verdict,
        "reading": reading,
        "tolerance_verdict": tolerance_verdict,
        "policy_verdict": policy_verdict,
        "critical": {**crit, "default": default},
        "depends_on_reading": depends and reading != "policy",
        "per_agent": rows,
        "evidence": [f for r in rows for f in r["evidence"]],
        "decided_by_setup": any(f["decides"] for r in rows for f in r["evidence"]),
    }
    claim["profile"] = reading_profile(claim)
    return claim


def _critical_factor(rows) -> dict:
    """The factor at which claim 1c's verdict changes: the largest agent's Kaplan-Meier median ratio;
    its interval runs from the largest (Bonferroni) lower to the largest upper end of the agents'
    intervals: the factors at which the speed part of the verdict is undecided."""
    value = float(max(r["survival_ratio"] for r in rows))
    lo = max(r["survival_ratio_ci_low_any"] for r in rows)
    hi = max(r["survival_ratio_ci_high"] for r in rows)
    return {"parameter": "slowdown_factor", "value": value, "ci": [float(lo), float(hi)]}


#: The published replication's code re-run as its main.py's first evaluation runs it (its article's
#: Figure 2: environment 'Lopes' = its ``Environments/Transitions_-0.1_1.npy`` and ``Rewards_-0.1.npy``,
#: parameters agent_param_opt, 100 trials of 30 steps, the metric every 50 steps; 20 iterations per
#: agent, seeds 100-119 R-MAX, 120-139 zeta-R-MAX, 140-159 BEB, 160-179 zeta-EB, 180-199
#: epsilon-greedy, NumPy's legacy global generator as its play_with_params seeds it; main.py at
#: commit eba924f, main_functions.py at 6667179): per agent and measure (experiment 1, correct prior,
#: the paper's metric with the sign dropped; the mean error over the last 500 steps and the error at
#: step 900) the mean over the 20 runs and its standard error (sd with ddof=1 over sqrt(20); the
#: replication's own plotted SEM divides np.std, ddof=0, by sqrt(20): sqrt(19/20) of these).
REPLICATION_RERUN = {
    "last 500 steps": {
        "R-MAX": {"mean": 0.1607, "se": 0.0365},
        "zeta-R-MAX": {"mean": 0.0922, "se": 0.0203},
        "BEB": {"mean": 0.2054, "se": 0.0429},
        "zeta-EB": {"mean": 0.0925, "se": 0.0210},
        "epsilon-greedy": {"mean": 0.1574, "se": 0.0255},
    },
    "step 900": {
        "R-MAX": {"mean": 2.1276, "se": 0.6961},
        "zeta-R-MAX": {"mean": 8.7491, "se": 0.9587},
        "BEB": {"mean": 0.6145, "se": 0.1459},
        "zeta-EB": {"mean": 0.4055, "se": 0.0920},
        "epsilon-greedy": {"mean": 0.3686, "se": 0.0708},
    },
}

#: The published numbers the default comparison uses: those the replication's code reproduces at its
#: seeds (:data:`REPLICATION_RERUN`'s means, to two decimals), so that each carries the standard
#: error of its own runs (:data:`REPLICATION_PUBLISHED_SE`). Where its article's figure (its stored
#: result) shows another number, that one is :data:`REPLICATION_STORED_FILE`'s, shown beside it.
REPLICATION_PUBLISHED = {
    measure: {agent: round(v["mean"], 2) for agent, v in by_agent.items()}
    for measure, by_agent in REPLICATION_RERUN.items()
}

#: Where each published number comes from (shown in report.md's table).
REPLICATION_PROVENANCE = {
    "reproduced": (
        "the replication's main.py re-run (its first evaluation, the article's Figure 2: environment 'Lopes', "
        "agent_param_opt, 20 iterations per agent, seeds 100-199; main.py at commit eba924f, main_functions.py "
        "at 6667179)"
    ),
    "stored": (
        "the replication's stored result of its article's Figure 2 (a time-stamped "
        "Data/Article/OptimalPolicy/NNNNNNN_polerror_opti.npy; which one is not recorded, see "
        "docs/experiment-readings.md), which its code at its seeds does not reproduce"
    ),
}

#: The article's Figure 2 (its stored result) where it differs from what the replication's code
#: reproduces at its seeds (:data:`REPLICATION_PUBLISHED`); the stored result holds mean curves only,
#: so these numbers have no standard error.
REPLICATION_STORED_FILE = {
    "last 500 steps": {"zeta-R-MAX": 0.15, "BEB": 0.19, "zeta-EB": 0.12},
    "step 900": {"R-MAX": 1.37, "zeta-R-MAX": 8.19, "BEB": 0.54, "zeta-EB": 0.43},
}

#: The number of runs behind each published mean (20 iterations per agent in main.py's first evaluation).
REPLICATION_RUNS = 20

#: The published numbers' standard errors over their :data:`REPLICATION_RUNS` runs ({measure: {agent:
#: se}}), from :data:`REPLICATION_RERUN`: with one, the comparison is a two-sample (Welch) interval
#: of ours minus the published.
REPLICATION_PUBLISHED_SE = {
    measure: {agent: v["se"] for agent, v in by_agent.items()} for measure, by_agent in REPLICATION_RERUN.items()
}


def _welch(x, published: float, se_pub: float, n_pub: int, confidence: float) -> tuple[float, float]:
    """Welch's interval for mean(x) - published, the published mean carrying its standard error
    ``se_pub`` from ``n_pub`` runs: ``d -+ t_q(df) sqrt(s^2/n + se_pub^2)`` with d the difference of
    the means and Welch-Satterthwaite's df."""
    x = np.asarray(x, dtype=np.float64)
    v1 = float(x.var(ddof=1)) / x.size if x.size > 1 else 0.0
    v2 = float(se_pub) ** 2
    se = math.sqrt(v1 + v2)
    if se == 0:
        d = float(x.mean()) - published
        return d, d
    df = (v1 + v2) ** 2 / ((v1**2 / (x.size - 1) if x.size > 1 else 0.0) + (v2**2 / (n_pub - 1) if n_pub > 1 else 0.0))
    q = float(stdtrit(df, (1 + confidence) / 2))
    d = float(x.mean()) - published
    return d - q * se, d + q * se


def compare_published(
    results_exp1: dict,
    cfg: ExperimentConfig,
    published: dict | None = None,
    *,
    published_se: dict | None = None,
    published_runs: int = REPLICATION_RUNS,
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
    the record at step 900. A measure the run has no record for is left out.

    With ``published_se`` (``{measure: {agent: se}}``, the published means' standard errors over
    ``published_runs`` runs) a row also has ``difference_ci``, Welch's interval of ours minus the
    published, and ``consistent`` (it contains 0): the published mean's own error counts.

    The default table (``published`` not given; ``published_se`` defaults to
    :data:`REPLICATION_PUBLISHED_SE`) compares against the numbers the replication's code reproduces
    (``source`` "reproduced", :data:`REPLICATION_RERUN`; ``rerun_mean`` and ``rerun_se``, unrounded)
    and has ``stored_file_value`` where its article's figure shows another number
    (:data:`REPLICATION_STORED_FILE`). A given ``published`` table has ``source`` "given"."""
    default = published is None
    if published is None:
        published, published_se = (
            REPLICATION_PUBLISHED,
            REPLICATION_PUBLISHED_SE if published_se is None else published_se,
        )
    n_pub = check_int(published_runs, "published_runs", low=2)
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
            row = {
                "agent": agent,
                "measure": measure,
                "published": float(value),
                "mean": m,
                "ci_low": lo,
                "ci_high": hi,
                "inside": bool(lo <= value <= hi),
                "source": "given",
            }
            rerun = REPLICATION_RERUN.get(measure, {}).get(agent) if default else None
            if rerun is not None:
                row.update(source="reproduced", rerun_mean=float(rerun["mean"]), rerun_se=float(rerun["se"]))
                stored = REPLICATION_STORED_FILE.get(measure, {}).get(agent)
                if stored is not None:
                    row["stored_file_value"] = float(stored)
            se = (published_se or {}).get(measure, {}).get(agent)
            if se is not None:
                dlo, dhi = _welch(x, float(value), float(se), n_pub, confidence)
                row.update({"difference_ci": [dlo, dhi], "consistent": bool(dlo <= 0.0 <= dhi)})
            rows.append(row)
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
    from scipy.stats import binomtest  # lazy: scipy.stats is heavy to import, needed here only

    ci = binomtest(count, n).proportion_ci(
        confidence_level=confidence, method="exact" if method == "clopper-pearson" else "wilson"
    )
    return PropertyShare(int(count), n, count / n, float(ci.low), float(ci.high), confidence, method, reading, first)


# ----------------------------------------------------------------------------- calibration
_CAL_STEPS = np.arange(0, 3001, 50)
_CAL_VSTAR = 10.0  # |V*(s_I)|: tol = 0.2 at the default fraction
_CAL_RUNS = 20  # the default number of runs of zeta-verify experiments


def _cal_verdict(claims: list, cid: str, key: str = "verdict") -> str:
    """The calibration's verdict names of claim ``cid``'s verdict ``key`` (reproduced -> holds)."""
    v = next(c[key] for c in claims if c["id"] == cid)
    return {"reproduced": "holds", "not reproduced": "fails"}.get(v, "inconclusive")


def _flat(errors: np.ndarray) -> np.ndarray:
    """Curves (runs, records) that sit at each run's final error on every record."""
    return np.repeat(np.asarray(errors, dtype=np.float64)[:, None], _CAL_STEPS.size, axis=1)


def _final_error_family(cid, exp, agents, ratio, bootstrap, runs, key="verdict"):
    """Final errors with a true mean ``ratio * tol`` (gamma, shape 2: skewed as the runs' are);
    ``key``: the verdict judged (``"tolerance_verdict"`` for a policy claim's tolerance reading)."""
    tol = 0.02 * _CAL_VSTAR

    def simulate(rng):
        curves = {a: _flat(rng.gamma(2.0, ratio * tol / 2.0, size=runs)) for a in agents}
        scored = score_claims(curves, _CAL_STEPS, _CAL_VSTAR, experiment=exp, bootstrap=bootstrap)
        return _cal_verdict(scored, cid, key)

    return simulate


def _policy_family(cid, exp, agents, p, bootstrap, runs):
    """Runs whose last record is exact (optimal policy) with probability ``p``, else off by 0.1."""

    def simulate(rng):
        curves = {}
        for a in agents:
            fin = np.where(rng.random(runs) < p, 0.0, 0.1)
            curves[a] = _flat(fin)
        return _cal_verdict(score_claims(curves, _CAL_STEPS, _CAL_VSTAR, experiment=exp, bootstrap=bootstrap), cid)

    return simulate


def _speed_family(cid, stretch, bootstrap, runs):
    """Error curves ``p + (5 - p) exp(-t / s)`` (per run: plateau ``p`` uniform on [0, 0.1], scale
    ``s`` lognormal around 50 steps); the zeta agents' scales are ``stretch`` times their originals'
    (the true ratio of the median times to any level is ``stretch``)."""
    t = _CAL_STEPS.astype(np.float64)

    def curves(rng, factor):
        p = rng.uniform(0.0, 0.1, size=(runs, 1))
        s = 50.0 * factor * np.exp(rng.normal(0.0, 0.3, size=(runs, 1)))
        return p + (5.0 - p) * np.exp(-t[None, :] / s)

    def simulate(rng):
        c = {"R-MAX": curves(rng, 1.0), "BEB": curves(rng, 1.0)}
        c.update({"zeta-R-MAX": curves(rng, stretch), "zeta-EB": curves(rng, stretch)})
        return _cal_verdict(score_claims(c, _CAL_STEPS, _CAL_VSTAR, experiment=1, bootstrap=bootstrap), cid)

    return simulate


def _families_of(cid: str, bootstrap: int, runs: int) -> list[CalibrationFamily]:
    """The calibration families of claim ``cid`` of :data:`CLAIMS`, through its own rule."""
    exp, _cid, _text, agents, kind = next(row for row in CLAIMS if row[1] == cid)
    name = f"exp{cid}"
    fams = []
    if cid in POLICY_CLAIMS:
        for p in (0.3, 0.4, 0.45, 0.55, 0.6, 0.7):
            fams.append(
                CalibrationFamily(
                    name=f"policy reading: P(exactly optimal) = {p:g}",
                    claim=name,
                    truth="holds" if (p > 0.5) == (kind == "converges") else "fails",
                    nominal=0.05,
                    simulate=_policy_family(cid, exp, agents, p, bootstrap, runs),
                    effect=abs(p - 0.5),
                    effect_name="|P(exactly optimal) - 1/2|",
                )
            )
        for ratio in (0.5, 2.0):  # the tolerance reading shown beside the headline
            fams.append(
                CalibrationFamily(
                    name=f"tolerance reading, {kind}: true mean final error {ratio:g} tol",
                    claim=name,
                    truth="holds" if (ratio < 1) == (kind == "converges") else "fails",
                    nominal=0.05,
                    simulate=_final_error_family(cid, exp, agents, ratio, bootstrap, runs, "tolerance_verdict"),
                    effect=abs(math.log(ratio)),
                    effect_name="|log(true mean error / tol)|",
                    rule="tolerance reading",
                )
            )
    elif kind == "moderately_slower":
        for stretch in (1.0, 2.0, 2.7, 3.3, 4.5, 6.0):
            fams.append(
                CalibrationFamily(
                    name=f"moderately more steps: true time ratio {stretch:g}",
                    claim=name,
                    truth="holds" if stretch < 3.0 else "fails",
                    nominal=0.05,
                    simulate=_speed_family(cid, stretch, bootstrap, runs),
                    effect=abs(math.log(stretch / 3.0)),
                    effect_name="|log(true time ratio / factor)|",
                )
            )
    else:
        for ratio in (0.5, 0.8, 0.95, 1.05, 1.25, 2.0):
            truth = "holds" if (ratio < 1) == (kind == "converges") else "fails"
            fams.append(
                CalibrationFamily(
                    name=f"{kind}: true mean final error {ratio:g} tol",
                    claim=name,
                    truth=truth,
                    nominal=0.05,
                    simulate=_final_error_family(cid, exp, agents, ratio, bootstrap, runs),
                    effect=abs(math.log(ratio)),
                    effect_name="|log(true mean error / tol)|",
                )
            )
    return fams


def experiment_calibration_families(*, bootstrap: int = 2000, runs: int = _CAL_RUNS) -> list[CalibrationFamily]:
    """Synthetic experiment outputs whose truth is known, through each experiment claim kind's rule
    (:func:`score_claims`, ``bootstrap`` resamples, ``runs`` runs per agent, |V*(s_I)| = 10, the
    default tolerance 2 % and factor 3), one claim per kind:

    * the policy reading, "converges" (1a) and "fails" (2a), on runs that end exactly optimal with
      probability p (1a holds when p > 1/2, 2a when p < 1/2), and their tolerance readings (shown
      beside the headline) on final errors of true mean 0.5 tol and 2 tol;
    * "fails" read by the tolerance (3a) on final errors whose true mean is a multiple of tol (above
      it: the claim holds);
    * "moderately more steps" (1c) on decaying curves whose zeta agents are their originals
      stretched in time by a known factor (holds: stretch below 3).

    The nominal level of each is 0.05, the two-sided level of the rules' 95 % intervals (a wrong
    decision needs the interval on the wrong side of the boundary: at most 2.5 % per agent). Each
    claim's own families (its agents, its experiment) are its ``Claim.calibration``."""
    check_int(bootstrap, "bootstrap", low=10)
    check_int(runs, "runs", low=2)
    return [f for cid in ("1a", "2a", "3a", "1c") for f in _families_of(cid, bootstrap, runs)]


def _claim_families(name: str) -> list[CalibrationFamily]:
    """The calibration families of one experiment claim (``Claim.calibration``)."""
    return _families_of(name.removeprefix("exp"), 2000, _CAL_RUNS)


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
        calibration=functools.partial(_claim_families, f"exp{cid}"),
        experiment=exp,
        meta={"id": cid, "text": text, "agents": agents, "kind": kind},
    )
    for exp, cid, text, agents, kind in CLAIMS
)
