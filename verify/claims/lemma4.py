"""Lemma 4 check: zeta-R-MAX is PAC-MDP (sample complexity on random MDPs, beside R-MAX).

The measurement is :mod:`zeta_theory.rl.pac`; this module turns it into a verdict.

**Sweep.** For every ``(S, A)`` of the budget, ``instances`` communicating random MDPs
(:func:`zeta_theory.rl.pac.pac_mdp`) and ``runs`` lockstep runs per MDP, zeta-R-MAX and R-MAX on the
same MDPs and environment streams. One task per (S, A, instance, agent) and one per phase-diagram
cell, run on the run's executor (serial, processes, or Dask); seeds depend only on the root seed.

**Level-off.** Per run: levelled off when the count grew by at most ``level_tol`` (5 %) of its
final value over the last ``late_fraction`` (25 %) of the horizon. Per configuration (agent, S, A)
with ``N`` runs of which ``x`` did not level off: *levelled* when ``x / N <= delta`` (PAC allows a
share delta of failures); *not levelled* when the exact binomial test of "rate <= delta" rejects
at level ``budget.level`` after Holm's correction over the configurations of the agent; otherwise
*unclear*.

**Fit** (:func:`analyse_counts`, on the plain table of runs). Per configuration (agent, S, A) the
mean count over the replicate units: the MDP instances (each the mean of its runs; runs on one MDP
are not independent draws), or the runs when a configuration has one instance. Both laws are
quasi-Poisson GLMs with a log link (McCullagh & Nelder 1989, ch. 9: a unit's variance is ``phi``
times its mean; measured on the real sweeps, var/mean runs from 3 to 270 across configurations
while var/mean^2 spans three decades), weights the number of units:

* power law: ``log mean ~ 1 + log S + log A`` (the |S| exponent ``b_S``);
* exponential law: ``log mean ~ 1 + S + log A`` (the growth rate per state).

**Goodness of fit** (the stated errors). ``phi_pe``, the pure error: the replicates' spread around
their configuration's mean, pooled over configurations (``sum (I - 1)`` degrees of freedom). Each
law's Pearson chi-square in units of ``phi_pe`` over its residual degrees of freedom is a
lack-of-fit F statistic (pure error against lack of fit); its p-value says whether the law fits. A
law that does not fit gets its variances inflated by ``max(1, F)`` (quasi-likelihood).

**Model comparison** (Clauset, Shalizi & Newman 2009; Vuong 1989). ``T = (D_exp - D_power) / phi``,
the difference of the quasi-deviances with the dispersion ``phi = phi_pe max(1, F of the better
law)`` (a QAIC difference: both laws have as many coefficients); positive favours the power law.
With 8 to 15 points Vuong's normal limit is not trusted (his z is reported beside); ``T`` is
calibrated by a parametric bootstrap (:data:`N_BOOT` replicates) under each fitted law, with its
dispersion and with ``phi_pe`` redrawn from its chi-square: ``p_holds = P(T* >= T | exponential)``,
``p_fails = P(T* <= T | power)``. The 95 % interval of ``T`` is model based: ``T`` shifted by the
spread of ``T*`` under the better-fitting law (its coverage is measured, docs/lemma4.md).

**Verdict** (:func:`decide_lemma4`, a pure function of those numbers; the agent under test is
zeta-R-MAX, R-MAX gets the same analysis as the reference):

1. ``fails`` when some configuration did not level off (its count exceeds the horizon; the
   counterexample names it, with every parameter);
2. ``inconclusive`` when fewer than :data:`MIN_SIZES` (4) distinct |S| were fitted: two
   coefficients in |S| and three sizes leave one point to show the curvature;
3. ``inconclusive`` when neither law fits (both lack-of-fit p-values below :data:`GOF_LEVEL`,
   0.05): the reason gives both p-values and which way the dispersion-corrected comparison leans;
4. ``fails`` when the power law is rejected: ``p_fails`` < :data:`LAW_LEVEL` / 2, or its
   lack-of-fit p-value < LAW_LEVEL / 2 while the exponential law fits and ``T < 0`` (Bonferroni:
   a false ``fails`` at most LAW_LEVEL = 0.025);
5. ``holds`` when the exponential law is rejected the same way (``p_holds``, or its lack of fit
   while the power law fits and ``T > 0``) and every configuration levelled off
   (``inconclusive`` if some level-off is unclear);
6. ``inconclusive`` otherwise.

The false decision rates (false ``fails`` on power laws, false ``holds`` on exponential laws, each
at most 0.025) are measured on synthetic laws with the real noise on every built-in grid
(:func:`lemma4_calibration_families`). A polynomial law can never be proven from finitely many
sizes: the verdict is about the measured range.

**Relative to R-MAX** (:func:`relative_exponent`, :func:`decide_relative`). The difference of the
|S| exponents (agent minus R-MAX) of the two agents' quasi-Poisson power-law fits above (each with
its pure-error dispersion inflated by its lack of fit), standard error ``sqrt(se^2 + se_ref^2)``
(the positive covariance of the paired runs left out: conservative), 95 % t interval on the smaller
residual degrees of freedom; the former paired WLS of the log ratio (residual scale >= 1) and a
paired bootstrap of the separate WLS fits are shown beside it. ``holds`` ("inherits R-MAX's growth") when its 95 % interval lies within
``+-EXPONENT_MARGIN`` (0.5: half a degree, which cannot change the degree rounded to an integer)
or below ``-EXPONENT_MARGIN`` (slower than R-MAX); ``fails`` above the margin; else
``inconclusive``. Shown beside the main verdict (details, report note).

**Known implies accurate** (the proof's premise; :func:`decide_premise`). Every unknown -> known
change of a visited pair is an event with ``||T_hat(s,a) - T(s,a)||_1``; the share of events
above ``accuracy_tol`` (0.5, i.e. total variation 0.25) at the configured ``(m, alpha)``, with a
95 % cluster-bootstrap interval over MDP instances (events of one run are dependent: a pair can be
marked known more than once; the Clopper-Pearson interval over events is shown as indicative),
read as Hesterberg's expanded percentile interval at the clusters' effective number
(:func:`premise_interval`). ``holds`` when the interval lies at or below ``delta`` (0.1), ``fails``
above, else ``inconclusive``; its false decision rates (at most 0.025 each way) are measured on
synthetic counts with the real clusters (:func:`premise_calibration_families`). A sub-verdict beside the main one; in the phase diagram the same rule per cell
(Clopper-Pearson over events, indicative) gives the (m, alpha) region where it holds, beside the
predicted boundary ``m = alpha sqrt(varentropy)``.

**Saboteur.** ``PACCase(agent="random-walk", family="combination-lock")`` runs the check on
:class:`zeta_theory.rl.agents.RandomWalkAgent` (random-walk exploration) on combination locks,
where its sample complexity grows like ``A^S``: the check must say ``fails``.

**Phase diagram.** zeta-R-MAX over a grid of ``(m, alpha)`` on one MDP: the measured share of
pairs ever known and known at the end, and the sample complexity, beside the prediction that a
pair whose floor ``alpha * sqrt(varentropy)`` exceeds ``m`` never becomes known. The prediction
is asymptotic (nu -> varentropy): it is scored on (run, pair)s with at least
:data:`PHASE_MIN_VISITS` visits; pairs marked known after a few visits (a small sample's nu(D) can
be 0, e.g. counts (2, 2, 2) make every leave-one-out loss equal) are counted apart.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np

from verify.claims.api import CalibrationFamily
from verify.claims.lemmas import CheckResult

# Lemma 4's figures are drawn in verify.figures; render_lemma4 is re-exported (its import path before).
from verify.figures.lemma4 import render_lemma4
from verify.reporting.numbers import format_number
from verify.running.execution import SerialExecutor, root_seed, run_tasks
from verify.running.progress import track
from verify.running.store import TaskStore, from_jsonable, run_stored, to_jsonable
from verify.stats import clopper_pearson, expanded_percentile_level, holm, wls_fit
from verify.stats import scipy_stats as sps  # scipy.stats on first use
from zeta_theory.rl import pac
from zeta_theory.validation import check_choice, check_int, check_real

__all__ = [
    "EXPONENT_MARGIN",
    "GOF_LEVEL",
    "LAWS",
    "LAW_LEVEL",
    "MIN_SIZES",
    "N_BOOT",
    "PAC_BUDGETS",
    "PHASE_CLEAR",
    "PHASE_MIN_VISITS",
    "PREMISE_CLUSTERS",
    "PREMISE_EFFECTS",
    "PREMISE_LEVEL",
    "PREMISE_RULE",
    "REAL_NOISE",
    "REFERENCE",
    "RELATIVE_EFFECTS",
    "RULE",
    "SYNTHETIC_LAWS",
    "PACBudget",
    "PACCase",
    "analyse",
    "analyse_counts",
    "bootstrap_models",
    "check_lemma4",
    "decide_lemma4",
    "decide_premise",
    "decide_relative",
    "design",
    "get_pac_budget",
    "lemma4_calibration_families",
    "premise_calibration_families",
    "premise_interval",
    "relative_exponent",
    "render_lemma4",
    "report_note",
    "run_in_runner",
    "run_task",
    "sweep_tasks",
    "synthetic_counts",
    "synthetic_premise_counts",
    "wls_aic",
]

#: The reference agent: Lemma 4 says zeta-R-MAX is PAC-MDP "from the standard conditions of R-MAX".
REFERENCE = "R-MAX"
#: Fewest distinct |S| for a model comparison: both laws have an intercept and a slope in |S|; four
#: sizes leave two residual degrees of freedom in |S| to show the curvature that tells log-log
#: from semi-log straight (with three, one noisy point decides).
MIN_SIZES = 4
#: "Inherits R-MAX's growth": the 95 % interval of (agent's |S| exponent - R-MAX's) within this.
#: Half a degree: a difference below it cannot change the polynomial degree rounded to an integer.
EXPONENT_MARGIN = 0.5
#: The rule, as stored in the details of every result.
RULE = (
    "fails: a configuration did not level off, or the power law is rejected (parametric-bootstrap p of the "
    "calibrated dAIC under the fitted power law < LAW_LEVEL/2 = 0.0125, or its lack-of-fit p < 0.0125 while the "
    "exponential law fits and leans its way); holds: the exponential law is rejected the same way, every "
    "configuration levelled off and not both laws fail their lack-of-fit F test (GOF_LEVEL 0.05); inconclusive: "
    "fewer than MIN_SIZES (4) distinct |S|, neither law fits, or the laws are not separated. Sub-verdicts: "
    "inherits R-MAX's growth (|S| exponent difference within +-EXPONENT_MARGIN (0.5) or below), known implies "
    "accurate (share of inaccurate known events <= delta)."
)
#: Bootstrap replicates (model comparison, exponent difference, premise): the Monte-Carlo error of
#: a 2.5 % percentile from 2000 draws is about 0.35 percentage points of probability.
N_BOOT = 2000


@dataclass(frozen=True)
class PACBudget:
    """Effort of the lemma4 sweep (see :data:`PAC_BUDGETS`)."""

    name: str
    sizes_S: tuple[int, ...]
    sizes_A: tuple[int, ...]
    instances: int
    runs: int
    horizon_per_pair: int = pac.HORIZON_PER_PAIR
    min_horizon: int = pac.MIN_HORIZON
    phase_m: tuple[float, ...] = (0.5, 1.0, 1.5, 2.0, 3.0)
    phase_alpha: tuple[float, ...] = (0.5, 1.2815515655446004, 2.5)
    phase_S: int = 10
    phase_A: int = 4
    phase_runs: int = 4
    phase_horizon: int = 3000
    level: float = 0.01


PAC_BUDGETS = {
    # under a minute on 2 cores (measured: see docs/lemma4.md)
    # four sizes (the fewest the rule compares models on) over a short range, two instances: under
    # about a minute of CPU; it says inconclusive when the range cannot separate the laws
    "quick": PACBudget(
        "quick",
        sizes_S=(4, 8, 12, 16),
        sizes_A=(2, 3),
        instances=2,
        runs=4,
        phase_m=(0.5, 1.0, 2.0, 3.0),
        phase_alpha=(0.5, 1.2815515655446004, 2.5),
        phase_horizon=2000,
    ),
    "standard": PACBudget(
        "standard",
        sizes_S=(5, 10, 20, 40, 80),
        sizes_A=(2, 4, 8),
        instances=3,
        runs=4,
        phase_m=(0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0),
        phase_alpha=(0.0, 0.5, 1.0, 1.2815515655446004, 2.0, 3.0),
        phase_horizon=4000,
    ),
    "full": PACBudget(
        "full",
        sizes_S=(5, 10, 20, 40, 80),
        sizes_A=(2, 4, 8),
        instances=5,
        runs=8,
        horizon_per_pair=200,
        min_horizon=4000,
        phase_m=(0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0),
        phase_alpha=(0.0, 0.5, 1.0, 1.2815515655446004, 1.645, 2.0, 2.5, 3.0),
        phase_runs=8,
        phase_horizon=8000,
    ),
}


def get_pac_budget(budget: Any) -> PACBudget:
    """A :class:`PACBudget` from itself, its name, or a verification ``Budget`` (by name)."""
    if isinstance(budget, PACBudget):
        return budget
    name = getattr(budget, "name", budget)
    if name not in PAC_BUDGETS:
        raise ValueError(f"budget={name!r} must be one of {', '.join(map(repr, PAC_BUDGETS))}")
    return PAC_BUDGETS[name]


@dataclass(frozen=True)
class PACCase:
    """What lemma4 is checked on: the generator and agents of :mod:`zeta_theory.rl.pac` and the
    verdict's constants. Plays the role of a :class:`verify.cases.Case` in results."""

    name: str = "random-mdps"
    gamma: float = pac.GAMMA
    eps_fraction: float = pac.EPS_FRACTION
    late_fraction: float = pac.LATE_FRACTION
    level_tol: float = pac.LEVEL_TOL
    delta: float = 0.1
    accuracy_tol: float = 0.5
    law_level: float = 0.025
    gof_level: float = 0.05
    min_sizes: int = MIN_SIZES
    exponent_margin: float = EXPONENT_MARGIN
    n_boot: int = N_BOOT
    agent: str = "zeta-R-MAX"
    family: str = "random"
    agent_params: dict = field(default_factory=lambda: json.loads(json.dumps(pac.DEFAULT_AGENT_PARAMS)))

    def __post_init__(self):
        check_real(self.gamma, "gamma", low=0.0, high=1.0, low_open=True, high_open=True)
        check_real(self.eps_fraction, "eps_fraction", low=0.0, low_open=True)
        check_real(self.late_fraction, "late_fraction", low=0.0, high=1.0, low_open=True, high_open=True)
        check_real(self.level_tol, "level_tol", low=0.0, high=1.0)
        check_real(self.delta, "delta", low=0.0, high=1.0, low_open=True, high_open=True)
        check_real(self.accuracy_tol, "accuracy_tol", low=0.0, low_open=True)
        check_real(self.law_level, "law_level", low=0.0, high=0.5, low_open=True)
        check_real(self.gof_level, "gof_level", low=0.0, high=1.0)
        check_int(self.min_sizes, "min_sizes", low=2)
        check_real(self.exponent_margin, "exponent_margin", low=0.0)
        check_int(self.n_boot, "n_boot", low=10)
        check_choice(self.family, "family", pac.FAMILIES)
        if self.agent not in pac.ALL_AGENTS or self.agent == REFERENCE:
            allowed = ", ".join(repr(a) for a in pac.ALL_AGENTS if a != REFERENCE)
            raise ValueError(f"agent={self.agent!r} must be one of {allowed} (R-MAX is the reference)")
        for a in self.agent_params:
            if a not in pac.ALL_AGENTS:
                raise ValueError(f"agent_params: unknown agent {a!r}; known agents are {', '.join(pac.ALL_AGENTS)}")

    @property
    def claims(self):
        return ("lemma4",)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["generator"] = {
            "function": "zeta_theory.rl.pac.pac_mdp"
            if self.family == "random"
            else "zeta_theory.rl.pac.combination_lock",
            "concentration": pac.CONCENTRATION,
            "n_successors": f"min(S, {pac.MAX_SUCCESSORS})",
            "rewards": "state, U[0, 1], on arrival",
            "start": 0,
            "communicating": "redrawn until the support graph is strongly connected",
        }
        d["eps"] = pac.accuracy_eps(self.eps_fraction, self.gamma)
        return d

    def key(self) -> str:
        blob = json.dumps(self.to_dict(), sort_keys=True, default=str).encode()
        return f"{self.name}-{hashlib.sha256(blob).hexdigest()[:10]}"


# ----------------------------------------------------------------------------------------- tasks
def sweep_tasks(case: PACCase, budget, seed: int) -> list[tuple[tuple, tuple]]:
    """``[(key, (kind, kwargs))]``: one task per (S, A, instance, agent), one per phase cell."""
    b = get_pac_budget(budget)
    tasks: list[tuple[tuple, tuple]] = []
    for S in b.sizes_S:
        for A in b.sizes_A:
            for i in range(b.instances):
                for agent in (case.agent, REFERENCE):
                    kw = dict(
                        n_states=S,
                        n_actions=A,
                        instance=i,
                        agent_name=agent,
                        seed=seed,
                        n_runs=b.runs,
                        gamma=case.gamma,
                        eps_fraction=case.eps_fraction,
                        horizon_per_pair=b.horizon_per_pair,
                        min_horizon=b.min_horizon,
                        params=case.agent_params.get(agent),
                        late_fraction=case.late_fraction,
                        level_tol=case.level_tol,
                    )
                    if (
                        case.family != "random"
                    ):  # the default family keeps the task settings (and saved tasks) of before
                        kw["family"] = case.family
                    tasks.append((("sweep", S, A, i, agent), ("sweep", kw)))
    zp = case.agent_params.get("zeta-R-MAX", {})
    if case.agent != "zeta-R-MAX" or case.family != "random":
        return tasks  # the phase diagram maps zeta-R-MAX's (m, alpha) on random MDPs
    for m in b.phase_m:
        for al in b.phase_alpha:
            kw = dict(
                m=m,
                alpha=al,
                n_states=b.phase_S,
                n_actions=b.phase_A,
                instance=0,
                seed=seed,
                n_runs=b.phase_runs,
                gamma=case.gamma,
                eps_fraction=case.eps_fraction,
                horizon=b.phase_horizon,
                k=zp.get("k", 10),
                learner_prior=zp.get("learner_prior", 0.01),
            )
            tasks.append((("phase", m, al), ("phase", kw)))
    return tasks


def run_task(kind: str, kwargs: dict) -> dict:
    """Run one task (top-level, picklable for process pools and Dask)."""
    if kind == "sweep":
        return pac.run_instance(**kwargs)
    if kind == "phase":
        return pac.phase_point(**kwargs)
    raise ValueError(f"kind={kind!r} must be 'sweep' or 'phase'")


# ----------------------------------------------------------------------------------------- analysis
def _se(x: np.ndarray) -> float:
    return float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else 0.0


def _se_of_mean(instance_means: np.ndarray, runs: np.ndarray) -> float:
    """Standard error of the mean count over random MDPs. Runs on one MDP share it, so with several
    instances the unit is the instance: the spread of the per-instance means, but never below the
    runs' own standard error (with 2 instances the spread has one degree of freedom and can be
    small by chance). With one instance, the runs' standard error (inference about that MDP)."""
    return max(_se(instance_means), _se(runs)) if instance_means.size > 1 else _se(runs)


def _configs(sweep: list[dict], agent: str, case: PACCase, level: float) -> list[dict]:
    rows: dict[tuple[int, int], dict[str, Any]] = {}
    for r in sweep:
        if r["agent"] != agent:
            continue
        key = (r["n_states"], r["n_actions"])
        d = rows.setdefault(key, {"sc": [], "late": [], "lev": [], "horizon": r["horizon"], "by_instance": []})
        d["sc"] += r["sample_complexity"]
        d["late"] += r["late_increase"]
        d["lev"] += r["levelled_off"]
        d["by_instance"].append(float(np.mean(r["sample_complexity"])))
    out = []
    for (S, A), d in sorted(rows.items()):
        sc = np.asarray(d["sc"], float)
        N = sc.size
        x = int(N - np.sum(d["lev"]))
        p = float(sps.binomtest(x, N, case.delta, alternative="greater").pvalue) if N else 1.0
        means = np.asarray(d["by_instance"])
        out.append(
            {
                "agent": agent,
                "n_states": S,
                "n_actions": A,
                "pairs": S * A,
                "horizon": d["horizon"],
                "runs": N,
                "instances": int(means.size),
                "mean": float(means.mean()),
                "se": _se_of_mean(means, sc),
                "se_runs": _se(sc),
                "median": float(np.median(sc)),
                "min": float(sc.min()),
                "max": float(sc.max()),
                "max_late_increase": float(np.max(d["late"])),
                "not_levelled": x,
                "p_not_levelled": p,
            }
        )
    reject, adj = holm([c["p_not_levelled"] for c in out], level)
    for c, rj, a in zip(out, reject, adj):
        c["p_not_levelled_holm"] = float(a)
        c["status"] = "levelled" if c["not_levelled"] <= case.delta * c["runs"] else "not levelled" if rj else "unclear"
    return out


def _undefined_fit() -> dict[str, Any]:
    """The estimates of a law fit that could not be made (every number nan), shared by the fits'
    records."""
    return {
        "b_S": math.nan,
        "ci_S": [math.nan, math.nan],
        "se_S": math.nan,
        "b_A": math.nan,
        "ci_A": [math.nan, math.nan],
        "se_A": math.nan,
        "intercept": math.nan,
        "rate_S": math.nan,
        "ci_rate_S": [math.nan, math.nan],
    }


def _fit(configs: list[dict]) -> dict:
    """The power law: WLS of log mean count on [1, log S, log A] (95 % t CIs, residual scale >= 1);
    and the exponential law on [1, S, log A] beside it (its slope is the growth rate per state)."""
    pts = [c for c in configs if c["mean"] > 0]
    nan2 = [math.nan, math.nan]
    empty = {
        **_undefined_fit(),
        "n_points": len(pts),
        "n_sizes": len({c["n_states"] for c in pts}),
        "note": "too few configurations with a positive count to fit",
    }
    if len(pts) < 4 or len({c["n_states"] for c in pts}) < 2:
        return empty
    S = np.array([c["n_states"] for c in pts], float)
    lS, lA = np.log(S), np.log([c["n_actions"] for c in pts])
    y = np.log([c["mean"] for c in pts])
    se = np.array([_log_se(c) for c in pts])
    vary_A = len(set(lA)) > 1
    fs = wls_fit(lS, y, se, extra=lA if vary_A else None)
    fe = wls_fit(S, y, se, extra=lA if vary_A else None)
    out = {
        "b_S": fs.slope,
        "ci_S": list(fs.ci),
        "se_S": fs.se,
        "intercept": fs.params[0] if fs.params else math.nan,
        "rate_S": fe.slope,
        "ci_rate_S": list(fe.ci),
        "intercept_exp": fe.params[0] if fe.params else math.nan,
        "b_A_exp": fe.params[2] if vary_A and fe.params else math.nan,
        "n_points": fs.n_points,
        "n_sizes": len(set(S)),
        "dof": fs.n_points - (3 if vary_A else 2),
        "method": "statsmodels WLS of log mean count on [1, log S, log A] (power law) and on [1, S, log A] "
        "(exponential law), weights from the standard error over MDP instances, 95% t CIs",
    }
    if vary_A:
        fa = wls_fit(lA, y, se, extra=lS)
        out.update({"b_A": fa.slope, "ci_A": list(fa.ci), "se_A": fa.se})
    else:
        out.update({"b_A": math.nan, "ci_A": nan2, "se_A": math.nan})
    return out


def _log_se(c: dict) -> float:
    """Standard error of log mean count (delta method), never below half a step per run."""
    return max(c["se"], 0.5 / math.sqrt(c["runs"])) / c["mean"]


# ----------------------------------------------------------------------------------- model comparison
def design(n_states, n_actions, model: str) -> np.ndarray:
    """Design matrix of the law ``model`` over the points ``(S, A)``: ``"power"`` ``[1, log S,
    log A]`` or ``"exponential"`` ``[1, S, log A]`` (the |A| column only when |A| varies)."""
    if model not in ("power", "exponential"):
        raise ValueError(f"model={model!r} must be 'power' or 'exponential'")
    S = np.asarray(n_states, float)
    lA = np.log(np.asarray(n_actions, float))
    cols = [np.ones_like(S), np.log(S) if model == "power" else S]
    if np.unique(lA).size > 1:
        cols.append(lA)
    return np.column_stack(cols)


def wls_aic(X: np.ndarray, Y: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """WLS of every row of ``Y`` (B, n) on ``X`` (n, p) with weights ``w`` (n,): ``(coefficients
    (B, p), AIC (B,))``. The AIC is statsmodels' for WLS (Gaussian likelihood with the scale
    estimated, ``n log(2 pi RSS_w / n) + n - sum log w + 2 p``), so differences of two designs on the
    same points and weights are ``n log(RSS_w,1 / RSS_w,2) + 2 (p1 - p2)``."""
    X, Y, w = np.asarray(X, float), np.atleast_2d(np.asarray(Y, float)), np.asarray(w, float)
    n, p = X.shape
    sw = np.sqrt(w)
    H = np.linalg.pinv(X * sw[:, None])  # (p, n)
    beta = (Y * sw) @ H.T
    rss = np.sum(w * (Y - beta @ X.T) ** 2, axis=1)
    with np.errstate(divide="ignore"):
        aic = n * np.log(2 * math.pi * np.maximum(rss, 1e-300) / n) + n - np.sum(np.log(w)) + 2 * p
    return beta, aic


def _unit_means(sweep: list[dict], agent: str) -> dict:
    """``{(S, A): {"instances": (I, R) run counts}}`` of one agent, instances in index order."""
    rows: dict = {}
    for r in sorted((r for r in sweep if r["agent"] == agent), key=lambda r: r["instance"]):
        rows.setdefault((r["n_states"], r["n_actions"]), []).append(np.asarray(r["sample_complexity"], float))
    return {k: np.array(v) for k, v in rows.items()}


def bootstrap_models(sweep: list[dict], agent: str, reference: str, configs: dict, *, n_boot: int, seed: int) -> dict:
    """Paired bootstrap over MDP instances of the model comparison and of the exponent difference.

    Stratified by configuration (S, A): each replicate redraws, with replacement, the instances of
    every configuration (the same draws for ``agent`` and ``reference``: same MDPs, same streams);
    with one instance per configuration the runs are redrawn instead (inference about those MDPs
    only). The weights stay those of the data. Per replicate: the AIC difference ``AIC(exponential)
    - AIC(power)`` of each agent and the difference of their |S| exponents. Percentile 95 %
    intervals. ``configs``: ``{agent: configs of _configs}`` (the points with a positive mean of
    both agents are used)."""
    n_boot = check_int(n_boot, "n_boot", low=10)
    units = {a: _unit_means(sweep, a) for a in (agent, reference)}
    pos = {a: {(c["n_states"], c["n_actions"]): c for c in configs[a] if c["mean"] > 0} for a in (agent, reference)}
    keys = sorted(set(pos[agent]) & set(pos[reference]))
    nan2 = [math.nan, math.nan]
    out = {
        "n_boot": n_boot,
        "seed": seed,
        "points": len(keys),
        "n_sizes": len({k[0] for k in keys}),
        "unit": "instance",
    }
    if len(keys) < 4 or len({k[0] for k in keys}) < 2:
        return {
            **out,
            "delta_aic": dict.fromkeys(units, math.nan),
            "delta_aic_ci": dict.fromkeys(units, nan2),
            "share_delta_aic_positive": dict.fromkeys(units, math.nan),
            "delta_aic_boot": {a: [] for a in units},
            "exponent_difference": math.nan,
            "exponent_difference_ci": nan2,
            "exponent_difference_se": math.nan,
            "exponent_difference_separate_fits": math.nan,
            "exponent_difference_bootstrap_ci": nan2,
        }
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 4]))
    Y = {a: np.empty((n_boot, len(keys))) for a in units}
    one_instance = False
    for j, k in enumerate(keys):
        u_a, u_r = units[agent][k], units[reference][k]
        I, R = u_a.shape
        if I > 1:
            idx = rng.integers(0, I, size=(n_boot, I))
            draws = {agent: u_a.mean(1)[idx].mean(1), reference: u_r.mean(1)[idx].mean(1)}
        else:
            one_instance = True
            idx = rng.integers(0, R, size=(n_boot, R))
            draws = {agent: u_a[0][idx].mean(1), reference: u_r[0][idx].mean(1)}
        for a in units:
            floor = 0.5 / pos[a][k]["runs"]
            Y[a][:, j] = np.log(np.maximum(draws[a], floor))
    if one_instance:
        out["unit"] = "run (one MDP instance per configuration: runs on one MDP are redrawn)"
    S = [k[0] for k in keys]
    A = [k[1] for k in keys]
    Xp, Xe = design(S, A, "power"), design(S, A, "exponential")
    res: dict = {"delta_aic": {}, "delta_aic_ci": {}, "share_delta_aic_positive": {}, "delta_aic_boot": {}, "b_S": {}}
    bS = {}
    for a in units:
        y0 = np.log([pos[a][k]["mean"] for k in keys])
        w = np.array([_log_se(pos[a][k]) ** -2 for k in keys])
        _, aic_p0 = wls_aic(Xp, y0, w)
        _, aic_e0 = wls_aic(Xe, y0, w)
        bp, aic_p = wls_aic(Xp, Y[a], w)
        _, aic_e = wls_aic(Xe, Y[a], w)
        d = aic_e - aic_p
        bS[a] = bp[:, 1]
        res["delta_aic"][a] = float(aic_e0[0] - aic_p0[0])
        res["delta_aic_ci"][a] = [float(v) for v in np.percentile(d, [2.5, 97.5])]
        res["share_delta_aic_positive"][a] = float(np.mean(d > 0))
        res["delta_aic_boot"][a] = d
        res["b_S"][a] = float(wls_aic(Xp, y0, w)[0][0, 1])
    diff = bS[agent] - bS[reference]
    b0 = res.pop("b_S")
    # the paired difference fit: WLS of log(mean_agent / mean_reference) on [1, log S, log A], each
    # point's standard error from the paired units (covariance of the two agents' means over the
    # same instances, or runs), floored as the single fits; its t CI (residual scale >= 1) carries
    # the lack of fit, which a bootstrap with fixed design does not see
    lr, se_lr = [], []
    for k in keys:
        u_a, u_r = units[agent][k], units[reference][k]
        xa, xr = (u_a.mean(1), u_r.mean(1)) if u_a.shape[0] > 1 else (u_a[0], u_r[0])
        ma, mr = pos[agent][k]["mean"], pos[reference][k]["mean"]
        if xa.size > 1:
            c = np.cov(np.vstack([xa / ma, xr / mr])) / xa.size
            v = float(c[0, 0] + c[1, 1] - 2 * c[0, 1])
        else:
            v = 0.0
        floor2 = (0.5 / math.sqrt(pos[agent][k]["runs"]) / ma) ** 2 + (
            0.5 / math.sqrt(pos[reference][k]["runs"]) / mr
        ) ** 2
        lr.append(math.log(ma / mr))
        se_lr.append(math.sqrt(max(v, floor2)))
    lA = np.log(A)
    fd = wls_fit(np.log(S), np.array(lr), np.array(se_lr), extra=lA if np.unique(lA).size > 1 else None)
    return {
        **out,
        **res,
        "exponent_difference": fd.slope,
        "exponent_difference_ci": list(fd.ci),
        "exponent_difference_se": fd.se,
        "exponent_difference_separate_fits": b0[agent] - b0[reference],
        "exponent_difference_bootstrap_ci": [float(v) for v in np.percentile(diff, [2.5, 97.5])],
    }


def decide_relative(diff_ci, *, margin: float | None = None) -> tuple[str, str]:
    """ "Inherits R-MAX's growth" from the 95 % interval of the |S| exponent difference
    (agent minus R-MAX; pure): ``holds`` when the interval lies within ``+-margin`` or below
    ``-margin`` (slower than R-MAX), ``fails`` when it lies above ``margin`` (faster), else
    ``inconclusive``."""
    margin = EXPONENT_MARGIN if margin is None else check_real(margin, "margin", low=0.0)
    try:
        lo, hi = (float(v) for v in diff_ci)
    except (TypeError, ValueError):
        raise ValueError(f"diff_ci={diff_ci!r} must be two numbers (low, high)") from None
    txt = f"[{format_number(lo, decimals=2)}, {format_number(hi, decimals=2)}]"
    m = format_number(margin, decimals=2)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "inconclusive", f"exponent difference {txt} undefined"
    if lo > margin:
        return "fails", f"S exponent exceeds R-MAX's by {txt} > {m}"
    if hi < -margin:
        return "holds", f"S exponent below R-MAX's by {txt} (slower than R-MAX)"
    if -margin <= lo and hi <= margin:
        return "holds", f"S exponent minus R-MAX's {txt} within +-{m}"
    return "inconclusive", f"S exponent minus R-MAX's {txt} not within +-{m}"


def decide_premise(share_ci, delta: float) -> tuple[str, str]:
    """ "Known implies accurate" from the 95 % interval of the share of known events whose model
    error exceeds the tolerance (pure): ``holds`` when the interval lies at or below ``delta``,
    ``fails`` when it lies above, else ``inconclusive``."""
    delta = check_real(delta, "delta", low=0.0, high=1.0)
    try:
        lo, hi = (float(v) for v in share_ci)
    except (TypeError, ValueError):
        raise ValueError(f"share_ci={share_ci!r} must be two numbers (low, high)") from None
    txt = f"[{format_number(lo, decimals=3)}, {format_number(hi, decimals=3)}]"
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "inconclusive", f"share inaccurate {txt} undefined (no known events)"
    if lo > delta:
        return "fails", f"share of inaccurate known pairs {txt} > delta {format_number(delta)}"
    if hi <= delta:
        return "holds", f"share of inaccurate known pairs {txt} <= delta {format_number(delta)}"
    return "inconclusive", f"share of inaccurate known pairs {txt} contains delta {format_number(delta)}"


def premise_interval(above, total, *, n_boot: int = N_BOOT, rng: np.random.Generator) -> list[float]:
    """The 95 % interval of the share of inaccurate known events, ``sum(above) / sum(total)``, from
    per-cluster counts (one cluster per MDP instance: ``above[i]`` of its ``total[i]`` known events
    were inaccurate), the interval :func:`decide_premise` decides on (the real sweep's and the
    calibration families'): a bootstrap over the clusters (``n_boot`` resamples drawn from ``rng``),
    read as Hesterberg's expanded percentile interval (2015) at the clusters' effective number
    ``n_e = (sum total^2)^2 / sum total^4`` (Satterthwaite's degrees of freedom of the cluster
    variance when each cluster's variance grows like its size squared; ``n_e`` = the number of
    clusters when all are of one size): quantiles ``Phi(-sqrt(n_e / (n_e - 1)) t_{n_e - 1, 0.975})``
    and one minus it. The plain 2.5 % / 97.5 % percentiles are too narrow with few, unequal clusters
    (measured: 15, 17 and 14 false ``fails`` in 400 at a true rate of delta on the quick, standard and
    full grids, against a nominal 2.5 %; docs/calibration.md). ``[nan, nan]`` with fewer than two
    clusters that have events."""
    above = np.asarray(above, float)
    total = np.asarray(total, float)
    if above.shape != total.shape or above.ndim != 1:
        raise ValueError(f"above and total must be two 1-d arrays of one length, not {above.shape} and {total.shape}")
    n_boot = check_int(n_boot, "n_boot", low=10)
    if (total > 0).sum() < 2:
        return [math.nan, math.nan]
    idx = rng.integers(0, total.size, size=(n_boot, total.size))
    with np.errstate(invalid="ignore", divide="ignore"):
        share_b = above[idx].sum(1) / total[idx].sum(1)
    share_b = share_b[np.isfinite(share_b)]
    n_e = float((total**2).sum() ** 2 / (total**4).sum())
    q = expanded_percentile_level(0.05, n_e) / 2
    return [float(v) for v in np.quantile(share_b, [q, 1.0 - q])]


def _accuracy(sweep: list[dict], agent: str, case: PACCase, seed: int = 0) -> dict:
    """Known implies accurate: the share of known events with ``||T_hat - T||_1 > tol``; the main
    interval is a cluster bootstrap over MDP instances (every (S, A, instance) is one cluster, its
    runs and events inside it), Clopper-Pearson over events beside it (indicative only)."""
    runs = [r for r in sweep if r["agent"] == agent]
    errs = np.array([e["l1_error"] for r in runs for e in r["known_events"]], float)
    ns = np.array([e["n"] for r in runs for e in r["known_events"]], float)
    rows: list[dict[str, Any]] = []
    for tol in sorted({0.1, 0.25, case.accuracy_tol, 0.75, 1.0}):
        x, N = int((~(errs <= tol)).sum()), int(errs.size)  # an undefined (NaN) error counts as above
        lo, hi = clopper_pearson(x, N, 0.05) if N else (math.nan, math.nan)
        rows.append(
            {
                "agent": agent,
                "tol": tol,
                "events": N,
                "above": x,
                "share": x / N if N else math.nan,
                "ci_low": lo,
                "ci_high": hi,
                "delta": case.delta,
            }
        )
    main = next(r for r in rows if r["tol"] == case.accuracy_tol)
    N = main["events"]
    above = np.array([sum(not (e["l1_error"] <= case.accuracy_tol) for e in r["known_events"]) for r in runs], float)
    total = np.array([len(r["known_events"]) for r in runs], float)
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 5, len(agent)]))
    ci = premise_interval(above, total, n_boot=case.n_boot, rng=rng)
    verdict, reason = decide_premise(ci, case.delta)
    return {
        "tol": case.accuracy_tol,
        "events": N,
        "clusters": int((total > 0).sum()),
        "share": main["share"],
        "ci": ci,
        "ci_method": "expanded percentile bootstrap over MDP instances (clusters of dependent events; at their "
        "effective number), 95%",
        "ci_clopper_pearson": [main["ci_low"], main["ci_high"]],
        "delta": case.delta,
        "verdict": verdict,
        "reason": reason,
        "status": verdict,
        "median_n_at_known": float(np.median(ns)) if N else math.nan,
        "mean_l1_error": float(errs.mean()) if N else math.nan,
        "rows": rows,
        "note": "events of one run are dependent (a pair can be marked known more than once): the interval "
        "resamples MDP instances; the Clopper-Pearson interval over events is indicative only",
    }


#: Phase diagram: a (run, pair) with at least this many visits at the end is "well sampled": nu(D)
#: is then close to the row's varentropy and the floor prediction applies.
PHASE_MIN_VISITS = 100
#: Phase diagram: a pair is predicted never known when its floor is at least this factor times m
#: (clear of the boundary, where nu(D) fluctuates around the varentropy).
PHASE_CLEAR = 1.25


def _phase(phase: list[dict], case: PACCase | None = None) -> dict:
    case = PACCase() if case is None else case
    rows = []
    tot = {
        "never_well": 0,
        "never_well_known": 0,
        "never_few": 0,
        "never_few_known": 0,
        "known_well": 0,
        "known_well_known": 0,
    }
    for r in sorted(phase, key=lambda r: (r["m"], r["alpha"])):
        floor = np.asarray(r["floor"], float)  # (S, A)
        kend = np.asarray(r["known_end"], bool)  # (R, S, A)
        visits = np.asarray(r["visits"], float)
        never = np.broadcast_to(floor >= PHASE_CLEAR * r["m"], kend.shape)
        yes = np.broadcast_to(floor < r["m"], kend.shape)
        well = visits >= PHASE_MIN_VISITS
        sc = np.asarray(r["sample_complexity"], float)
        late = np.asarray(r["late_increase"], float)
        row = {
            "m": r["m"],
            "alpha": r["alpha"],
            "predicted_known_share": r["predicted_known_share"],
            "ever_known_share": r["ever_known_share"],
            "known_share_end": r["known_share_end"],
            "never_pred_well_sampled": int((never & well).sum()),
            "of_which_known_end": int((never & well & kend).sum()),
            "never_pred_few_visits": int((never & ~well).sum()),
            "of_which_known_end_few": int((never & ~well & kend).sum()),
            "known_pred_well_sampled": int((yes & well).sum()),
            "of_which_known_end_yes": int((yes & well & kend).sum()),
            "mean_sample_complexity": float(sc.mean()),
            "horizon": r["horizon"],
            "max_late_increase": float(late.max()),
            "share_runs_levelled": float(np.mean(late <= pac.LEVEL_TOL)),
            "floor_min": float(floor.min()),
            "floor_max": float(floor.max()),
        }
        ev = np.array([e["l1_error"] for e in r.get("known_events", [])], float)
        x = int((~(ev <= case.accuracy_tol)).sum())
        lo, hi = clopper_pearson(x, ev.size, 0.05) if ev.size else (math.nan, math.nan)
        row.update(
            {
                "known_events": int(ev.size),
                "inaccurate": x,
                "share_inaccurate": x / ev.size if ev.size else math.nan,
                "ci_low_inaccurate": lo,
                "ci_high_inaccurate": hi,
                "premise": decide_premise((lo, hi), case.delta)[0],
            }
        )
        rows.append(row)
        tot["never_well"] += row["never_pred_well_sampled"]
        tot["never_well_known"] += row["of_which_known_end"]
        tot["never_few"] += row["never_pred_few_visits"]
        tot["never_few_known"] += row["of_which_known_end_few"]
        tot["known_well"] += row["known_pred_well_sampled"]
        tot["known_well_known"] += row["of_which_known_end_yes"]
    region = []
    for al in sorted({r["alpha"] for r in rows}):
        rr = [r for r in rows if r["alpha"] == al]
        ok = [r["m"] for r in rr if r["premise"] == "holds"]
        v_max = max((r["floor_max"] / al) ** 2 for r in rr) if al > 0 else math.nan
        v_min = min((r["floor_min"] / al) ** 2 for r in rr) if al > 0 else math.nan
        region.append(
            {
                "alpha": al,
                "m_holds": ok,
                "m_fails": [r["m"] for r in rr if r["premise"] == "fails"],
                "largest_m_holds": max(ok) if ok else math.nan,
                "predicted_m_max_varentropy": al * math.sqrt(v_max) if al > 0 else 0.0,
                "predicted_m_min_varentropy": al * math.sqrt(v_min) if al > 0 else 0.0,
            }
        )
    return {
        "rows": rows,
        **tot,
        "premise_region": region,
        "premise_rule": (
            f"per cell: share of known events with ||T_hat-T||_1 > {case.accuracy_tol}, Clopper-Pearson 95% over "
            f"events (indicative: events of a run are dependent); holds when <= delta {case.delta}"
        ),
        "rule": (
            f"per (run, pair) at the end of the horizon: predicted never known when the floor "
            f"alpha*sqrt(varentropy) >= {PHASE_CLEAR} m, predicted known when floor < m; "
            f"'well' = at least {PHASE_MIN_VISITS} visits (nu(D) near the varentropy). Pairs marked "
            f"known after few visits (nu(D) of a small sample can be ~0) are not revisited and stay known."
        ),
    }


# ------------------------------------------------------------------------ the counts' analysis
#: One-sided level of each direction of the power-vs-exponential decision: a false ``fails`` on a
#: power law, and a false ``holds`` on an exponential law, each at most this often (measured: the
#: calibration families, docs/lemma4.md).
LAW_LEVEL = 0.025
#: A law "does not fit" when its lack-of-fit F test (its Pearson chi-square against the pure error
#: of the replicate MDPs) rejects at this level.
GOF_LEVEL = 0.05
#: The two laws compared, in the order of every record.
LAWS = ("power", "exponential")
_ROW_KEYS = ("S", "A", "instance", "run", "agent", "samples")


def _check_rows(rows: Any) -> list[dict]:
    """``rows`` as a list of plain dicts, every field checked (ValueError/TypeError naming it)."""
    if isinstance(rows, str | bytes) or not hasattr(rows, "__iter__"):
        raise TypeError(f"rows={rows!r} must be a sequence of mappings with keys {', '.join(_ROW_KEYS)}")
    out = []
    for i, r in enumerate(rows):
        if not hasattr(r, "keys"):
            raise TypeError(f"rows[{i}]={r!r} must be a mapping with keys {', '.join(_ROW_KEYS)}")
        missing = [k for k in _ROW_KEYS if k not in r]
        if missing:
            raise ValueError(f"rows[{i}] lacks {', '.join(missing)}; every row needs {', '.join(_ROW_KEYS)}")
        d = dict(r)
        for k in ("S", "A"):
            d[k] = check_int(d[k], f"rows[{i}][{k!r}]", low=1)
        for k in ("instance", "run"):
            d[k] = check_int(d[k], f"rows[{i}][{k!r}]", low=0)
        if not isinstance(d["agent"], str) or not d["agent"]:
            raise ValueError(f"rows[{i}]['agent']={d['agent']!r} must be a non-empty string such as 'zeta-R-MAX'")
        d["samples"] = check_real(d["samples"], f"rows[{i}]['samples']", low=0.0)
        out.append(d)
    if not out:
        raise ValueError("rows=[] must hold at least one row")
    return out


def _law_design(S: np.ndarray, A: np.ndarray) -> dict[str, np.ndarray]:
    return {law: design(S, A, law) for law in LAWS}


def _solve(G: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``G^-1 r`` for stacks (B, p, p) and (B, p); the pseudo-inverse where ``G`` is singular (a fit
    whose means underflow to 0 at some points)."""
    G = np.where(np.isfinite(G), G, 0.0)
    r = np.where(np.isfinite(r), r, 0.0)
    try:
        return np.linalg.solve(G, r[..., None])[..., 0]
    except np.linalg.LinAlgError:
        return (np.linalg.pinv(G) @ r[..., None])[..., 0]


def _qp_fit(X: np.ndarray, m: np.ndarray, wt: np.ndarray, iters: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """Quasi-Poisson GLM (log link) of every row of ``m`` (B, n) on ``X`` (n, p), prior weights
    ``wt`` (n,), by iteratively reweighted least squares: ``(coefficients (B, p), fitted means (B, n))``.
    The estimating equations are Poisson's, so any dispersion gives the same coefficients."""
    m = np.atleast_2d(np.asarray(m, float))
    eta = np.log(np.maximum(m, 0.5))
    w0 = wt * np.maximum(m, 0.5)
    G = np.einsum("bn,np,nq->bpq", w0, X, X)
    beta = _solve(G, np.einsum("bn,np,bn->bp", w0, X, eta))
    for _ in range(iters):
        eta = np.clip(beta @ X.T, -300.0, 300.0)
        mu = np.exp(eta)
        W = wt * mu
        z = eta + (m - mu) / mu
        G = np.einsum("bn,np,nq->bpq", W, X, X)
        new = _solve(G, np.einsum("bn,np,bn->bp", W, X, z))
        done = np.max(np.abs(new - beta)) < 1e-10
        beta = new
        if done:
            break
    return beta, np.exp(np.clip(beta @ X.T, -300.0, 300.0))


def _deviance(m: np.ndarray, mu: np.ndarray, wt: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(m > 0, m * np.log(m / mu), 0.0)
    return 2.0 * np.sum(wt * (t - (m - mu)), axis=-1)


def _compare(Xs: dict, m: np.ndarray, wt: np.ndarray, phi_pe: np.ndarray, dof_pe: int) -> dict:
    """Both laws on the data ``m`` (B, n) with pure-error dispersion ``phi_pe`` (B,): per law the
    coefficients, means, deviance, Pearson chi-square in units of the pure error, its lack-of-fit F
    and p-value; and the dispersion-corrected comparison ``T = (D_exp - D_power) / phi`` with
    ``phi = phi_pe max(1, smaller F)`` (quasi-likelihood; a QAIC difference, both laws have as many
    coefficients), positive favouring the power law."""
    out: dict[str, Any] = {}
    for law in LAWS:
        beta, mu = _qp_fit(Xs[law], m, wt)
        n, p = Xs[law].shape
        dof = n - p
        x2 = np.sum(wt * (m - mu) ** 2 / mu, axis=-1) / phi_pe
        F = x2 / dof
        out[law] = {
            "beta": beta,
            "mu": mu,
            "deviance": _deviance(m, mu, wt),
            "chi2": x2,
            "dof": dof,
            "F": F,
            "p": sps.f.sf(F, dof, dof_pe),
        }
    phi = phi_pe * np.maximum(1.0, np.minimum(out["power"]["F"], out["exponential"]["F"]))
    out["phi"] = phi
    out["T"] = (out["exponential"]["deviance"] - out["power"]["deviance"]) / phi
    return out


def _law_units(rows: list[dict]) -> tuple[list[tuple[int, int]], list[np.ndarray], str]:
    """Per configuration (S, A) the replicate units: the MDP instances' mean counts when every
    configuration has at least two instances, else the runs (inference about those MDPs only)."""
    by: dict[tuple[int, int], dict[int, list[tuple[int, float]]]] = {}
    for r in rows:
        by.setdefault((r["S"], r["A"]), {}).setdefault(r["instance"], []).append((r["run"], r["samples"]))
    keys = sorted(by)
    if all(len(by[k]) >= 2 for k in keys):
        units = [np.array([np.mean([v for _, v in sorted(by[k][i])]) for i in sorted(by[k])]) for k in keys]
        return keys, units, "instance"
    units = [np.array([v for i in sorted(by[k]) for _, v in sorted(by[k][i])], float) for k in keys]
    return keys, units, "run (a configuration has one MDP instance: runs on those MDPs are the units)"


def _nan_law_record(reason: str, n_sizes: int, n_points: int) -> dict:
    nan2 = [math.nan, math.nan]
    return {
        "usable": False,
        "note": reason,
        "n_sizes": n_sizes,
        "n_points": n_points,
        "T": math.nan,
        "ci": nan2,
        "p_holds": math.nan,
        "p_fails": math.nan,
        "gof": {law: {"chi2": math.nan, "dof": 0, "F": math.nan, "p": math.nan, "phi": math.nan} for law in LAWS},
        "fit": {
            **_undefined_fit(),
            "intercept_exp": math.nan,
            "b_A_exp": math.nan,
            "n_points": n_points,
            "n_sizes": n_sizes,
            "delta_aic": math.nan,
            "delta_aic_ci": nan2,
            "note": reason,
        },
    }


def _law_analysis(rows: list[dict], *, n_boot: int, seed: int, salt: int) -> dict:
    """The power-vs-exponential analysis of one agent's rows (see :func:`analyse_counts`)."""
    keys, units, unit = _law_units(rows)
    n_sizes = len({k[0] for k in keys})
    S = np.array([k[0] for k in keys], float)
    A = np.array([k[1] for k in keys], float)
    Xs = _law_design(S, A)
    p = Xs["power"].shape[1]
    wt = np.array([u.size for u in units], float)
    m = np.array([u.mean() for u in units])
    dof_pe = int(sum(u.size - 1 for u in units))
    if len(keys) < p + 1 or n_sizes < 2:
        return _nan_law_record(
            f"{len(keys)} configurations over {n_sizes} sizes of S: too few to fit", n_sizes, len(keys)
        )
    if dof_pe < 1 or not np.any(m > 0):
        return _nan_law_record(
            "no replicate units (or every count 0): no pure error to judge the fit", n_sizes, len(keys)
        )
    # pure error (quasi-Poisson: the variance of a unit is phi times its mean), pooled over configurations
    phi_pe = float(sum(np.sum((u - u.mean()) ** 2) / u.mean() for u in units if u.mean() > 0) / dof_pe)
    phi_pe = max(phi_pe, 1e-12)
    obs = _compare(Xs, m[None, :], wt, np.array([phi_pe]), dof_pe)
    T = float(obs["T"][0])
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 6, salt]))
    sims = {}
    for law in LAWS:  # the parametric bootstrap under each fitted law, with its dispersion
        mu = obs[law]["mu"][0]
        disp = phi_pe * max(1.0, float(obs[law]["F"][0]))
        ms = rng.gamma(np.maximum(mu * wt / disp, 1e-12), disp / wt, size=(n_boot, len(keys)))
        pe = phi_pe * rng.chisquare(dof_pe, size=n_boot) / dof_pe
        sims[law] = _compare(Xs, ms, wt, pe, dof_pe)["T"]
    p_holds = float((1 + np.sum(sims["exponential"] >= T)) / (1 + n_boot))
    p_fails = float((1 + np.sum(sims["power"] <= T)) / (1 + n_boot))
    best = min(LAWS, key=lambda law: float(obs[law]["F"][0]))
    tb = sims[best]
    med = float(np.median(tb))
    ci = [T - (float(np.percentile(tb, 97.5)) - med), T + (med - float(np.percentile(tb, 2.5)))]
    # Vuong's normalised log-likelihood ratio (dispersion-corrected quasi-likelihoods), for reference
    ll = {law: wt * (np.where(m > 0, m * np.log(obs[law]["mu"][0]), 0.0) - obs[law]["mu"][0]) for law in LAWS}
    d = (ll["power"] - ll["exponential"]) / float(obs["phi"][0])
    sd = float(d.std())
    vz = float(d.sum() / (math.sqrt(d.size) * sd)) if sd > 0 else math.nan
    gof = {}
    fits: dict[str, dict] = {}
    for law in LAWS:
        o = obs[law]
        F = float(o["F"][0])
        phi_law = phi_pe * max(1.0, F)
        X = Xs[law]
        mu = o["mu"][0]
        cov = phi_law * np.linalg.pinv(X.T @ (X * (wt * mu)[:, None]))
        df = dof_pe if F <= 1.0 else o["dof"]
        tq = float(sps.t.ppf(0.975, df))
        beta = o["beta"][0]
        se = np.sqrt(np.diag(cov))
        fits[law] = {
            "beta": beta,
            "se": se,
            "df": int(df),
            "ci": [[float(b - tq * s), float(b + tq * s)] for b, s in zip(beta, se)],
        }
        gof[law] = {
            "chi2": float(o["chi2"][0]),
            "dof": int(o["dof"]),
            "F": F,
            "p": float(o["p"][0]),
            "phi": max(1.0, F),
            "deviance": float(o["deviance"][0]),
        }
    vary_A = p == 3
    fp, fe = fits["power"], fits["exponential"]
    fit = {
        "b_S": float(fp["beta"][1]),
        "ci_S": fp["ci"][1],
        "se_S": float(fp["se"][1]),
        "df_S": int(fp["df"]),
        "b_A": float(fp["beta"][2]) if vary_A else math.nan,
        "ci_A": fp["ci"][2] if vary_A else [math.nan, math.nan],
        "se_A": float(fp["se"][2]) if vary_A else math.nan,
        "intercept": float(fp["beta"][0]),
        "rate_S": float(fe["beta"][1]),
        "ci_rate_S": fe["ci"][1],
        "intercept_exp": float(fe["beta"][0]),
        "b_A_exp": float(fe["beta"][2]) if vary_A else math.nan,
        "n_points": len(keys),
        "n_sizes": n_sizes,
        "dof": int(obs["power"]["dof"]),
        "delta_aic": T,
        "delta_aic_ci": ci,
        "method": "quasi-Poisson GLM (log link) of the mean count per configuration (S, A) on [1, log S, log A] "
        "(power law) and on [1, S, log A] (exponential law), weights the number of replicate units, variances "
        "phi_pe * mean / units with phi_pe the pooled pure error of the replicates, inflated by the law's "
        "lack-of-fit factor max(1, F); 95% t CIs",
    }
    return {
        "usable": True,
        "unit": unit,
        "n_sizes": n_sizes,
        "n_points": len(keys),
        "phi_pure_error": phi_pe,
        "dof_pure_error": dof_pe,
        "gof": gof,
        "phi_comparison": float(obs["phi"][0]),
        "T": T,
        "ci": ci,
        "ci_law": best,
        "p_holds": p_holds,
        "p_fails": p_fails,
        "vuong_z": vz,
        "vuong_p": float(2 * sps.norm.sf(abs(vz))) if math.isfinite(vz) else math.nan,
        "n_boot": n_boot,
        "fit": fit,
    }


def decide_lemma4(
    p_holds: float,
    p_fails: float,
    gof_p,
    n_sizes: int,
    *,
    not_levelled: tuple = (),
    level_unclear: tuple = (),
    level: float | None = None,
    gof_level: float | None = None,
    min_sizes: int | None = None,
    statistic: str = "",
    statistic_value: float = math.nan,
) -> tuple[str, str]:
    """The Lemma 4 verdict from plain numbers (pure; see the module docstring).

    ``p_holds``: the p-value of "the counts follow the exponential law" against larger ``T``
    (parametric bootstrap under the fitted exponential law); ``p_fails``: that of "they follow the
    power law" against smaller ``T``; ``gof_p``: ``(power, exponential)`` lack-of-fit p-values;
    ``n_sizes``: distinct |S| fitted; ``not_levelled`` / ``level_unclear``: names of the
    configurations whose count did / may not level off; ``statistic``: text quoted in the reason
    (the calibrated dAIC and its interval); ``statistic_value``: the calibrated dAIC ``T`` (its sign
    says which way the comparison leans). A law is rejected at ``level / 2`` by the comparison, or
    by its own lack-of-fit p-value when the other law fits and ``T`` leans to the other law
    (Bonferroni: each direction's error at most ``level``). Returns ``(verdict, reason)``."""
    level = LAW_LEVEL if level is None else check_real(level, "level", low=0.0, high=0.5, low_open=True)
    gof_level = GOF_LEVEL if gof_level is None else check_real(gof_level, "gof_level", low=0.0, high=1.0)
    min_sizes = MIN_SIZES if min_sizes is None else check_int(min_sizes, "min_sizes", low=2)
    n_sizes = check_int(n_sizes, "n_sizes", low=0)
    try:
        ph, pf = float(p_holds), float(p_fails)
        gp, ge = (float(v) for v in gof_p)
    except (TypeError, ValueError):
        raise ValueError(
            f"p_holds={p_holds!r}, p_fails={p_fails!r}, gof_p={gof_p!r} must be numbers (gof_p: two)"
        ) from None
    for name, v in (("p_holds", ph), ("p_fails", pf), ("gof_p[0]", gp), ("gof_p[1]", ge)):
        if not (math.isnan(v) or 0.0 <= v <= 1.0):
            raise ValueError(f"{name}={v!r} must be a probability in [0, 1] (or NaN: undefined)")
    st = f" ({statistic})" if statistic else ""
    fmt = lambda v: format_number(v, decimals=3)  # noqa: E731
    if not_levelled:
        return "fails", (
            f"{len(not_levelled)} configuration(s) did not level off ({', '.join(not_levelled)}): the sample "
            "complexity exceeds the horizon there"
        )
    if n_sizes < min_sizes:
        return "inconclusive", (
            f"{n_sizes} distinct sizes of S < {min_sizes}: the grid cannot tell a power law from an exponential{st}"
        )
    if not all(math.isfinite(v) for v in (ph, pf, gp, ge)):
        return "inconclusive", f"the laws' comparison is undefined (no replicate units to judge the fit){st}"
    fit_txt = f"power p={fmt(gp)}, exponential p={fmt(ge)}"
    if gp < gof_level and ge < gof_level:
        lean = "power" if ph < level / 2 else "exponential" if pf < level / 2 else "neither"
        return "inconclusive", (
            f"neither law fits ({fit_txt}; lack-of-fit F tests at {format_number(gof_level)}); with their "
            f"overdispersion the comparison favours {lean} (p_exp={fmt(ph)}, p_power={fmt(pf)}){st}"
        )
    # each law is rejected (Bonferroni, level/2 per test) by the comparison, or by its own lack of fit
    # when the other law fits and the comparison leans the other way
    half = level / 2
    t = float(statistic_value)
    rej_power = pf < half or (gp < half and ge >= gof_level and t < 0)
    rej_exp = ph < half or (ge < half and gp >= gof_level and t > 0)

    def how(p_cmp: float, p_fit: float) -> str:
        what = f"comparison p={fmt(p_cmp)}" if p_cmp < half else f"lack of fit p={fmt(p_fit)}"
        return f"{what} < {format_number(half)}"

    if rej_power and rej_exp:  # cannot both happen unless the two null distributions are disjoint
        return "inconclusive", f"both laws rejected against each other (p_exp={fmt(ph)}, p_power={fmt(pf)}){st}"
    if rej_power:
        return "fails", (
            f"exponential growth in S: the power law is rejected against the exponential ({how(pf, gp)}; fits: "
            f"{fit_txt}){st}"
        )
    if rej_exp:
        if level_unclear:
            return "inconclusive", (
                f"polynomial growth in S (exponential rejected, {how(ph, ge)}), but level-off unclear for "
                f"{', '.join(level_unclear)}{st}"
            )
        return "holds", (
            f"every configuration levelled off; polynomial growth in S: the exponential law is rejected against "
            f"the power law ({how(ph, ge)}; fits: {fit_txt}){st}"
        )
    return "inconclusive", (
        f"the laws are not separated (p_exp={fmt(ph)}, p_power={fmt(pf)}, both >= {format_number(half)}; "
        f"fits: {fit_txt}){st}"
    )


class _Delta:
    """The one field of a case that :func:`_configs` reads."""

    def __init__(self, delta: float):
        self.delta = delta


def _sweep_from_rows(rows: list[dict]) -> list[dict]:
    """The rows grouped as sweep task results (per agent, S, A, instance), for the level-off table."""
    by: dict[tuple, list[dict]] = {}
    for r in rows:
        by.setdefault((r["agent"], r["S"], r["A"], r["instance"]), []).append(r)
    out = []
    for (agent, S, A, i), rr in sorted(by.items()):
        rr = sorted(rr, key=lambda r: r["run"])
        out.append(
            {
                "agent": agent,
                "n_states": S,
                "n_actions": A,
                "instance": i,
                "horizon": rr[0].get("horizon"),
                "sample_complexity": [float(r["samples"]) for r in rr],
                "late_increase": [float(r.get("late_increase", math.nan)) for r in rr],
                "levelled_off": [bool(r.get("levelled_off", True)) for r in rr],
            }
        )
    return out


def analyse_counts(
    rows,
    *,
    agent: str = "zeta-R-MAX",
    reference: str | None = REFERENCE,
    n_boot: int = N_BOOT,
    seed: int = 0,
    level: float = LAW_LEVEL,
    gof_level: float = GOF_LEVEL,
    min_sizes: int = MIN_SIZES,
    delta: float = 0.1,
    level_off_level: float = 0.01,
    margin: float = EXPONENT_MARGIN,
) -> dict:
    """Lemma 4's verdict from a plain table of measured sample complexities (pure but for ``seed``).

    ``rows``: mappings with ``S``, ``A`` (sizes), ``instance`` (MDP index within (S, A)), ``run``,
    ``agent`` (e.g. ``"zeta-R-MAX"``, ``"R-MAX"``) and ``samples`` (the run's sample complexity);
    optional ``levelled_off`` (bool; absent: True), ``late_increase`` and ``horizon`` feed the
    level-off rule. The analysis of ``agent`` decides; ``reference`` (if it has rows) gets the same
    analysis, under ``"reference"``.

    Per configuration the mean count over the replicate units (MDP instances, each the mean of its
    runs; runs when a configuration has one instance). Both laws are quasi-Poisson GLMs with a log
    link (variance ``phi * mean``); ``phi`` is the pooled pure error of the replicates, so each
    law's Pearson chi-square is judged by a lack-of-fit F test; a law that does not fit has its
    variances inflated by ``F`` (quasi-likelihood). ``T = (D_exp - D_power) / phi`` compares them;
    its null distributions come from a parametric bootstrap (``n_boot`` replicates) under each fitted
    law: ``p_holds = P(T* >= T | exponential)``, ``p_fails = P(T* <= T | power)``. The verdict
    (:func:`decide_lemma4`): ``fails`` when a configuration did not level off or the power law is
    rejected at ``level / 2`` (by ``p_fails``, or by its lack of fit while the exponential fits);
    ``holds`` when the exponential law is rejected so, not both laws misfit and everything
    levelled off; else ``inconclusive`` (with the reason, e.g. "neither law fits (power p=...,
    exponential p=...)").

    Returns a dict with ``verdict``, ``reason``, ``p_fail``, ``statistic`` (``T``), ``ci`` (its
    95 % model-based interval), ``fit``, ``model_comparison``, ``configs`` and, with a reference,
    ``reference`` (the same record for it)."""
    rows = _check_rows(rows)
    n_boot = check_int(n_boot, "n_boot", low=10)
    seed = check_int(seed, "seed", low=0)
    level = check_real(level, "level", low=0.0, high=0.5, low_open=True)
    gof_level = check_real(gof_level, "gof_level", low=0.0, high=1.0)
    min_sizes = check_int(min_sizes, "min_sizes", low=2)
    delta = check_real(delta, "delta", low=0.0, high=1.0, low_open=True, high_open=True)
    level_off_level = check_real(level_off_level, "level_off_level", low=0.0, high=1.0, low_open=True)
    margin = check_real(margin, "margin", low=0.0)
    agents = sorted({r["agent"] for r in rows})
    if agent not in agents:
        raise ValueError(f"agent={agent!r} has no rows; the rows' agents are {', '.join(map(repr, agents))}")
    sweep = _sweep_from_rows(rows)
    out = {}
    names = [agent] + ([reference] if reference is not None and reference in agents and reference != agent else [])
    for salt, a in enumerate(names):
        cfgs = _configs(sweep, a, cast(Any, _Delta(delta)), level_off_level)
        rec = _law_analysis([r for r in rows if r["agent"] == a], n_boot=n_boot, seed=seed, salt=salt)
        bad = [c for c in cfgs if c["status"] == "not levelled"]
        unclear = [c for c in cfgs if c["status"] == "unclear"]
        name = lambda c: f"S={c['n_states']},A={c['n_actions']}"  # noqa: E731
        ci = rec["ci"]
        stat = (
            f"calibrated dAIC {format_number(rec['T'], decimals=1)} [{format_number(ci[0], decimals=1)}, "
            f"{format_number(ci[1], decimals=1)}]"
        )
        v, reason = decide_lemma4(
            rec["p_holds"],
            rec["p_fails"],
            (rec["gof"]["power"]["p"], rec["gof"]["exponential"]["p"]),
            rec["n_sizes"],
            not_levelled=tuple(map(name, bad)),
            level_unclear=tuple(map(name, unclear)),
            level=level,
            gof_level=gof_level,
            min_sizes=min_sizes,
            statistic=stat,
            statistic_value=rec["T"],
        )
        p_level = min((c["p_not_levelled_holm"] for c in cfgs), default=1.0)
        # the Bonferroni-adjusted p-value of "power law" (the comparison, or the lack of fit when the
        # exponential fits and the comparison leans to it), as decide_lemma4 rejects it
        gp, ge = rec["gof"]["power"]["p"], rec["gof"]["exponential"]["p"]
        p_fit = gp if (ge >= gof_level and rec["T"] < 0) else 1.0
        p_law = min(1.0, 2 * min(rec["p_fails"], p_fit)) if math.isfinite(rec["p_fails"]) else 1.0
        fit = dict(rec["fit"])
        out[a] = {
            "agent": a,
            "verdict": v,
            "reason": reason,
            "p_fail": float(p_level if bad else min(p_level, p_law)),
            "statistic": float(rec["T"]),
            "ci": [float(x) for x in rec["ci"]],
            "fit": fit,
            "model_comparison": {k: val for k, val in rec.items() if k != "fit"},
            "configs": cfgs,
            "not_levelled": [name(c) for c in bad],
            "level_unclear": [name(c) for c in unclear],
            "bad": bad,
        }
    res = dict(out[agent])
    res["rule"] = RULE
    if len(out) > 1 and reference is not None:
        res["reference"] = out[reference]
        res["relative"] = relative_exponent(
            cast(dict, out[agent]["fit"]), cast(dict, out[reference]["fit"]), margin=margin
        )
    return res


def relative_exponent(fit: dict, reference_fit: dict, *, margin: float = EXPONENT_MARGIN) -> dict:
    """ "Inherits R-MAX's growth" from the two agents' quasi-Poisson power-law fits (the ``fit``
    records of :func:`analyse_counts`; pure): the difference of the |S| exponents, its standard error
    ``sqrt(se_agent^2 + se_reference^2)`` (each with its law's pure-error dispersion inflated by its
    lack of fit) and its 95 % t interval on the smaller of the two fits' degrees of freedom, then
    :func:`decide_relative`. The two agents run on the same MDPs, so their estimates are positively
    correlated and the interval without the covariance is conservative (wider than the paired one)."""
    margin = check_real(margin, "margin", low=0.0)
    b = float(fit["b_S"]) - float(reference_fit["b_S"])
    se = math.hypot(float(fit["se_S"]), float(reference_fit["se_S"]))
    df = min(int(fit.get("df_S", 0) or 0), int(reference_fit.get("df_S", 0) or 0))
    if math.isfinite(b) and math.isfinite(se) and df >= 1:
        tq = float(sps.t.ppf(0.975, df))
        ci = [b - tq * se, b + tq * se]
    else:
        ci = [math.nan, math.nan]
    v, reason = decide_relative(ci, margin=margin)
    return {
        "verdict": v,
        "reason": reason,
        "exponent_difference": b,
        "ci": ci,
        "se": se,
        "df": df,
        "margin": margin,
    }


def _rows_from_sweep(sweep: list[dict]) -> list[dict]:
    """The sweep's task results as the plain table of :func:`analyse_counts` (one row per run)."""
    return [
        {
            "S": r["n_states"],
            "A": r["n_actions"],
            "instance": r["instance"],
            "run": j,
            "agent": r["agent"],
            "samples": sc,
            "levelled_off": lv,
            "late_increase": li,
            "horizon": r["horizon"],
        }
        for r in sweep
        for j, (sc, li, lv) in enumerate(zip(r["sample_complexity"], r["late_increase"], r["levelled_off"]))
    ]


def analyse(case: PACCase, budget, sweep: list[dict], phase: list[dict], seed: int = 0) -> CheckResult:
    """The lemma4 :class:`~verify.claims.lemmas.CheckResult` from the task results (``seed``: the
    root seed; the bootstraps draw from it, so the result depends only on it)."""
    b = get_pac_budget(budget)
    agent, ref = case.agent, REFERENCE
    cfgs = {a: _configs(sweep, a, case, b.level) for a in (agent, ref)}
    boot = bootstrap_models(sweep, agent, ref, cfgs, n_boot=case.n_boot, seed=seed)
    counts = analyse_counts(
        _rows_from_sweep(sweep),
        agent=agent,
        reference=ref,
        n_boot=case.n_boot,
        seed=seed,
        level=case.law_level,
        gof_level=case.gof_level,
        min_sizes=case.min_sizes,
        delta=case.delta,
        level_off_level=b.level,
        margin=case.exponent_margin,
    )
    per_agent = {}
    for a, rec in ((agent, counts), (ref, counts.get("reference"))):
        if rec is None:  # no R-MAX rows (cannot happen with the sweep's tasks)
            raise ValueError(f"the sweep has no {a} results")
        per_agent[a] = {
            "configs": rec["configs"],
            "fit": rec["fit"],
            "model_comparison": rec["model_comparison"],
            "verdict": rec["verdict"],
            "reason": rec["reason"],
            "p_fail": rec["p_fail"],
            "bad": rec["bad"],
            "accuracy": _accuracy(sweep, a, case, seed),
        }
    relative = {
        **counts["relative"],
        "bootstrap_ci": boot["exponent_difference_bootstrap_ci"],
        "wls_ci": [float(v) for v in boot["exponent_difference_ci"]],
        "method": f"difference of the |S| exponents of the quasi-Poisson power-law fits of {agent} and {ref} (the "
        "main verdict's fits: pure-error dispersion inflated by each law's lack of fit), standard error "
        "sqrt(se^2 + se_ref^2) (the positive covariance of the paired runs left out: conservative), 95% t CI on the "
        "smaller degrees of freedom. Beside it: the paired bootstrap of the difference of the two separate WLS fits "
        f"(bootstrap_ci, {boot['n_boot']} replicates, sampling noise only) and the former paired WLS of "
        "log(mean ratio) with residual scale >= 1 (wls_ci)",
    }
    z = per_agent[agent]
    counter = None
    if z["verdict"] == "fails":
        if z["bad"]:
            w = min(z["bad"], key=lambda c: (c["pairs"], c["n_states"]))
            counter = {
                "n_states": w["n_states"],
                "n_actions": w["n_actions"],
                "horizon": w["horizon"],
                "runs": w["runs"],
                "not_levelled": w["not_levelled"],
                "max_late_increase": w["max_late_increase"],
                "agent": agent,
                "family": case.family,
                "agent_params": case.agent_params.get(agent),
                "gamma": case.gamma,
                "eps": case.eps_fraction / (1 - case.gamma),
                "seed_spawn_key": [w["n_states"], w["n_actions"]],
            }
        else:
            counter = {
                "agent": agent,
                "family": case.family,
                "agent_params": case.agent_params.get(agent),
                "delta_aic": z["fit"]["delta_aic"],
                "delta_aic_ci": z["fit"]["delta_aic_ci"],
                "rate_S": z["fit"]["rate_S"],
                "ci_rate_S": z["fit"]["ci_rate_S"],
                "sizes_S": sorted({c["n_states"] for c in z["configs"]}),
                "sizes_A": sorted({c["n_actions"] for c in z["configs"]}),
            }
    run_rows = [
        {
            "agent": r["agent"],
            "n_states": r["n_states"],
            "n_actions": r["n_actions"],
            "instance": r["instance"],
            "run": j,
            "horizon": r["horizon"],
            "sample_complexity": sc,
            "late_increase": li,
            "levelled_off": lv,
            "known_share_end": (r["known_share"] or [math.nan] * r["n_runs"])[j],
            "seconds": r["seconds"],
        }
        for r in sweep
        for j, (sc, li, lv) in enumerate(zip(r["sample_complexity"], r["late_increase"], r["levelled_off"]))
    ]
    curve_rows = [
        {
            "agent": r["agent"],
            "n_states": r["n_states"],
            "n_actions": r["n_actions"],
            "instance": r["instance"],
            "step": st,
            "mean_count": float(np.mean([c[k] for c in r["curve"]])),
        }
        for r in sweep
        for k, st in enumerate(r["steps"])
    ]
    ph = _phase(phase, case)
    premise = {k: v for k, v in z["accuracy"].items() if k != "rows"}
    headline = f"conclusion {z['verdict']}; premise " + {"holds": "met", "fails": "not met"}.get(
        premise["verdict"], "undecided"
    )
    details = {
        "method": "simulation (exact policy values by linear solve)",
        "headline": headline,
        "reason": f"{headline}: {z['reason']}",
        "agent": agent,
        "family": case.family,
        "budget": asdict(b),
        "statistic_is": f"calibrated dAIC = (D_exp - D_power) / phi of {agent}'s sample complexity against |S| "
        "(and |A|): quasi-Poisson deviances with the pure-error dispersion of the replicate MDPs (inflated by the "
        "better law's lack of fit); positive favours the power law; 95% model-based interval (parametric bootstrap "
        "under the better-fitting law)",
        "rule": RULE,
        "fit": z["fit"],
        "model_comparison": z["model_comparison"],
        "relative_to_R-MAX": relative,
        "premise": {
            "verdict": premise["verdict"],
            "reason": premise["reason"],
            "share": premise["share"],
            "ci": premise["ci"],
            "delta": case.delta,
            "tol": case.accuracy_tol,
            "m": (case.agent_params.get(agent) or {}).get("m"),
            "alpha": (case.agent_params.get(agent) or {}).get("alpha"),
            "region": ph["premise_region"],
        },
        "configs_not_levelled": [f"S={c['n_states']},A={c['n_actions']}" for c in z["bad"]],
        "R-MAX": {k: v for k, v in per_agent[ref].items() if k not in ("configs", "bad")},
        "known_implies_accurate": {
            a: {k: v for k, v in per_agent[a]["accuracy"].items() if k != "rows"} for a in (agent, ref)
        },
        "phase": {k: v for k, v in ph.items() if k != "rows"},
        "instance_meta": [
            {"n_states": r["n_states"], "n_actions": r["n_actions"], "instance": r["instance"], **r["mdp_meta"]}
            for r in sweep
            if r["agent"] == agent
        ],
        "cpu_task_seconds": float(sum(r["seconds"] for r in sweep) + sum(r["seconds"] for r in phase)),
        "curves": {
            "lemma4_configs": per_agent[agent]["configs"] + per_agent[ref]["configs"],
            "lemma4_runs": run_rows,
            "lemma4_count_curves": curve_rows,
            "lemma4_known_accuracy": per_agent[agent]["accuracy"]["rows"] + per_agent[ref]["accuracy"]["rows"],
            "lemma4_phase": ph["rows"],
        },
    }
    fit = z["fit"]
    # CheckResult.case is annotated Case, but lemma4's result holds its PACCase (it has the
    # to_dict that CheckResult.to_dict calls)
    return CheckResult(
        claim="lemma4",
        case=cast(Any, case),
        verdict=z["verdict"],
        statistic=float(fit["delta_aic"]),
        ci=tuple(fit["delta_aic_ci"]),
        details=details,
        counterexample=counter,
        p_fail=float(z["p_fail"]),
    )


def check_lemma4(case: PACCase | None = None, *, budget="quick", rng=None, executor=None) -> CheckResult:
    """Run the lemma4 sweep (serially unless ``executor`` is given) and return its CheckResult.

    ``rng``: an int seed (the runner passes its root seed), a SeedSequence, a Generator, or None
    (fresh entropy), turned into an int root seed by :func:`verify.running.execution.root_seed`; the seed
    used is in ``details["seed"]``."""

    case = PACCase() if case is None else case
    if not isinstance(case, PACCase):
        raise TypeError(
            f"case={case!r} must be a verify.claims.lemma4.PACCase (lemma4 runs on random MDPs, not on a p)"
        )
    b = get_pac_budget(budget)
    seed = root_seed(rng)
    tasks = sweep_tasks(case, b, seed)

    done = track(
        run_tasks(run_task, tasks, executor or SerialExecutor()), total=len(tasks), desc="lemma4 configurations"
    )
    return _analyse_tasks(case, b, seed, tasks, dict(done))


def _analyse_tasks(case, b, seed, tasks, res) -> CheckResult:
    """The CheckResult of the sweep ``tasks`` whose results ``res`` are keyed by task key; the
    root ``seed`` is recorded in the details and in any counterexample."""
    sweep = [res[k] for k, _ in tasks if k[0] == "sweep"]
    phase = [res[k] for k, _ in tasks if k[0] == "phase"]
    out = analyse(case, b, sweep, phase, seed)
    # analyse builds the details and the counterexample as dicts (CheckResult types them as Mappings)
    cast(dict[str, Any], out.details)["seed"] = seed
    if out.counterexample is not None:
        cast(dict[str, Any], out.counterexample)["seed"] = seed
    return out


def _decode_task(doc: Any) -> dict:
    """The schema check of a saved sweep or phase task (the store recomputes it on an error)."""
    if not isinstance(doc, dict):
        raise TypeError("not a mapping")
    for key in ("n_states", "n_actions", "n_runs", "horizon"):
        if not isinstance(doc[key], int) or isinstance(doc[key], bool) or doc[key] < 1:
            raise ValueError(f"{key}={doc[key]!r} is not a positive integer")
    for key in ("sample_complexity", "late_increase") + (("levelled_off",) if "levelled_off" in doc else ()):
        if not isinstance(doc[key], list) or len(doc[key]) != doc["n_runs"]:
            raise ValueError(f"{key} does not hold one value per run")
    return doc


def run_in_runner(out, budget, seed, ex, resume: bool = False) -> dict:
    """lemma4 inside ``verify.running.runner.run``: its tasks on the run's executor ``ex``, each result
    saved atomically under ``out/lemma4/`` as it arrives (reused by ``resume`` when its parameters
    match); returns the check as a results.json dict."""

    t0 = time.perf_counter()
    case = PACCase()
    b = get_pac_budget(budget)
    seed = root_seed(seed)
    tasks = sweep_tasks(case, b, seed)
    store = TaskStore(Path(out) / "lemma4", "lemma4")
    settings = {key: {"args": args} for key, args in tasks}
    res, _ = run_stored(
        run_task, tasks, store, settings, ex, resume=resume, decode=_decode_task, desc="lemma4 configurations"
    )
    res = {k: to_jsonable(v) for k, v in res.items()}
    # non-finite floats come back from JSON as strings
    result = _analyse_tasks(case, b, seed, tasks, {k: from_jsonable(v) for k, v in res.items()})
    chk = to_jsonable(result.to_dict())
    chk["case_key"] = case.key()
    chk["case_wall_time_s"] = time.perf_counter() - t0
    return chk


def report_note(chk: dict) -> str:
    """One line for report.md: the sub-verdicts (relative to R-MAX, premise), exponents, R-MAX
    beside, the premise's region in the phase diagram."""
    d = chk["details"]

    def f(x, n=3):
        try:
            return f"{float(x):.{n}g}"
        except (TypeError, ValueError):
            return str(x)

    return _note(d, f).replace("|", "\\|")  # pipes would end a markdown table cell


def _note(d, f) -> str:
    z, r = d["fit"], d["R-MAX"]["fit"]
    rel, pr, ph = d["relative_to_R-MAX"], d["premise"], d["phase"]
    mc = d.get("model_comparison", {})
    gof = mc.get("gof", {})
    out = (
        (f" {d['headline']};" if "headline" in d else "")
        + (
            f" lack of fit: power p={f(gof['power']['p'])} (phi {f(gof['power']['phi'])}), exponential"
            f" p={f(gof['exponential']['p'])} (phi {f(gof['exponential']['phi'])}); p_exp={f(mc.get('p_holds'))},"
            f" p_power={f(mc.get('p_fails'))};"
            if "power" in gof
            else ""
        )
        + f" [inherits R-MAX's growth: {rel['verdict']}, exponent difference {f(rel['exponent_difference'])}"
        f" [{f(rel['ci'][0])}, {f(rel['ci'][1])}], margin +-{f(rel['margin'])}]"
        f" [premise known-implies-accurate at m={f(pr['m'])}, alpha={f(pr['alpha'])}: {pr['verdict']},"
        f" share ||T_hat-T||_1 > {f(pr['tol'])} = {f(pr['share'])} [{f(pr['ci'][0])}, {f(pr['ci'][1])}]"
        f" (bootstrap over instances) vs delta {f(pr['delta'])}];"
        f" power law |S|^{f(z['b_S'])} [{f(z['ci_S'][0])}, {f(z['ci_S'][1])}] |A|^{f(z.get('b_A'))};"
        f" exponential rate {f(z.get('rate_S'))}/state;"
        f" R-MAX: {d['R-MAX']['verdict']}, calibrated dAIC {f(r.get('delta_aic'))}"
        f" [{f(r.get('delta_aic_ci', ['nan'])[0])}, {f(r.get('delta_aic_ci', [0, 'nan'])[1])}],"
        f" |S|^{f(r['b_S'])} [{f(r['ci_S'][0])}, {f(r['ci_S'][1])}]"
    )
    reg = [x for x in pr.get("region", []) if x["alpha"] > 0]
    if reg:
        out += (
            "; premise holds in the phase diagram (largest m per alpha vs alpha sqrt(max/min varentropy)): "
            + ", ".join(
                f"alpha {f(x['alpha'])}: {f(x['largest_m_holds'])} vs {f(x['predicted_m_max_varentropy'])}/"
                f"{f(x['predicted_m_min_varentropy'])}"
                for x in reg
            )
        )
    if ph.get("never_well") is not None and reg:
        out += (
            f"; phase (end of horizon, per run and pair): floor >= {PHASE_CLEAR} m and >= {PHASE_MIN_VISITS} visits:"
            f" {ph['never_well_known']} of {ph['never_well']} known; floor < m, >= {PHASE_MIN_VISITS} visits:"
            f" {ph['known_well_known']} of {ph['known_well']} known"
        )
    return out


# ------------------------------------------------------------------------------- calibration
#: The noise of the real sweep per budget, estimated from zeta-R-MAX's runs at seed 0 (quasi-Poisson
#: dispersions: a run's count has variance ``phi_run`` times its MDP's mean, an MDP's mean has variance
#: ``phi_instance`` times the law's mean): pooled over configurations, ``phi_run`` from the runs around
#: their MDP's mean, ``phi_instance`` = (pooled spread of the MDPs' means) - ``phi_run`` / runs.
REAL_NOISE = {
    "quick": {"phi_run": 12.29, "phi_instance": 32.27},
    "standard": {"phi_run": 24.17, "phi_instance": 36.97},
    "full": {"phi_run": 21.30, "phi_instance": 70.15},
}
#: The laws of the synthetic families: (intercept, |S| coefficient, |A| exponent) of log mean count.
#: "power-1.66": the quick budget's power-law fit of zeta-R-MAX as first measured (|S|^1.66 |A|^2.88);
#: "power-real" / "exponential-real": the quasi-Poisson fits of each budget's real sweep (seed 0).
SYNTHETIC_LAWS = {
    "quick": {
        "power-1.66": ("power", -0.7907, 1.6587, 2.8753),
        "power-real": ("power", -1.9976, 1.6150, 4.0359),
        "exponential-real": ("exponential", -0.0494, 0.1619, 4.0359),
    },
    "standard": {
        "power-1.66": ("power", -0.7907, 1.6587, 2.8753),
        "power-real": ("power", 1.2857, 1.2022, 1.6136),
        "exponential-real": ("exponential", 4.1195, 0.0311, 1.6136),
    },
    "full": {
        "power-1.66": ("power", -0.7907, 1.6587, 2.8753),
        "power-real": ("power", 1.3317, 1.2001, 1.5871),
        "exponential-real": ("exponential", 4.1541, 0.0311, 1.5871),
    },
}


def synthetic_counts(
    rng: np.random.Generator,
    budget: Any,
    law: tuple[str, float, float, float],
    *,
    noise: dict | None = None,
    agent: str = "zeta-R-MAX",
) -> list[dict]:
    """One synthetic table for :func:`analyse_counts` on the grid of ``budget``: per (S, A) and MDP
    instance a mean ``mu * G`` with ``G`` a gamma instance effect of mean 1 (variance
    ``phi_instance / mu``), per run a gamma-Poisson count with that mean and variance ``phi_run`` times
    it (the real noise, :data:`REAL_NOISE`, by default the budget's). ``law``: ``(kind, intercept,
    coefficient of S (power: of log S), exponent of A)``."""
    b = get_pac_budget(budget)
    kind, c0, cS, cA = law
    check_choice(kind, "law[0]", LAWS)
    nz = REAL_NOISE[b.name] if noise is None else noise
    phi_r = check_real(nz["phi_run"], "noise['phi_run']", low=1.0)
    phi_i = check_real(nz["phi_instance"], "noise['phi_instance']", low=0.0)
    rows = []
    for S in b.sizes_S:
        for A in b.sizes_A:
            mu = math.exp(c0 + (cS * math.log(S) if kind == "power" else cS * S) + cA * math.log(A))
            lam = rng.gamma(mu / phi_i, phi_i, size=b.instances) if phi_i > 0 else np.full(b.instances, mu)
            for i, li in enumerate(lam):
                rate = rng.gamma(li / (phi_r - 1.0), phi_r - 1.0, size=b.runs) if phi_r > 1 else np.full(b.runs, li)
                for j, x in enumerate(rng.poisson(np.maximum(rate, 0.0))):
                    rows.append({"S": S, "A": A, "instance": i, "run": j, "agent": agent, "samples": int(x)})
    return rows


def _family_simulate(budget: str, law: tuple, n_boot: int):
    def simulate(rng: np.random.Generator) -> str:
        rows = synthetic_counts(rng, budget, law)
        seed = int(rng.integers(0, 2**31))
        return analyse_counts(rows, reference=None, n_boot=n_boot, seed=seed)["verdict"]

    return simulate


#: The |S| exponent differences (agent minus R-MAX) of the "relative to R-MAX" families: 0 (the same
#: growth, truth ``holds``) and twice the margin (clearly faster growth, truth ``fails``).
RELATIVE_EFFECTS = (0.0, 2 * EXPONENT_MARGIN)


def _relative_simulate(budget: str, law: tuple, difference: float):
    zeta_law = (law[0], law[1], law[2] + difference, law[3])

    def simulate(rng: np.random.Generator) -> str:
        rows = synthetic_counts(rng, budget, law, agent=REFERENCE) + synthetic_counts(rng, budget, zeta_law)
        seed = int(rng.integers(0, 2**31))
        # the bootstraps do not enter the relative verdict: the fewest replicates the analysis takes
        return analyse_counts(rows, n_boot=10, seed=seed)["relative"]["verdict"]

    return simulate


#: The premise's data per budget, from zeta-R-MAX's sweep at seed 0 (m = 2, alpha = 1.28): the known
#: events of each cluster (one MDP instance, its runs pooled; the sweep's order), and the
#: intra-cluster correlation ``rho`` of "inaccurate" (the moment estimate from the clusters' Pearson
#: chi-square around the pooled share; measured share 0.141, 0.135, 0.134 at quick, standard, full).
PREMISE_CLUSTERS: dict[str, dict[str, Any]] = {
    "quick": {
        "events": (64, 56, 71, 77, 132, 121, 170, 165, 177, 180, 241, 243, 226, 240, 320, 326),
        "rho": 0.0037,
    },
    "standard": {
        "events": (
            *(94, 91, 78, 142, 135, 148, 248, 213, 210, 141, 151, 164, 284, 283, 271, 449, 453, 475, 270, 289),
            *(280, 528, 492, 498, 918, 980, 917, 549, 509, 551, 1087, 1096, 1017, 1889, 1929, 1905, 1117, 1121),
            *(1126, 2119, 2142, 2184, 3823, 3995, 3863),
        ),
        "rho": 0.00189,
    },
    "full": {
        "events": (
            *(178, 165, 165, 183, 164, 286, 283, 282, 281, 273, 507, 447, 441, 487, 492, 278, 306, 327, 314, 318),
            *(543, 556, 556, 530, 549, 904, 912, 1007, 983, 959, 591, 592, 582, 582, 577, 1055, 986, 1013, 1130),
            *(1030, 1882, 1967, 1836, 1886, 1959, 1087, 1104, 1109, 1178, 1181, 2111, 2223, 2073, 2053, 2114),
            *(3814, 3858, 3791, 3890, 3872, 2268, 2267, 2268, 2283, 2314, 4293, 4321, 4300, 4200, 4160, 7731),
            *(8048, 7749, 8015, 7464),
        ),
        "rho": 0.00194,
    },
}
#: The premise families' true false-known rates above delta (truth ``fails``): the rate minus delta.
#: 0.035 is the measured excess (0.135 against 0.1).
PREMISE_EFFECTS = (0.005, 0.01, 0.02, 0.035)
#: One side of the premise's 95 % interval: a false ``fails`` at a true rate delta, and a false
#: ``holds`` above it, each at most this often.
PREMISE_LEVEL = 0.025
#: The rule name of the premise's calibration families.
PREMISE_RULE = "known implies accurate"


def synthetic_premise_counts(
    rng: np.random.Generator, budget: Any, rate: float, *, rho: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """One synthetic premise table ``(above, total)`` on the cluster structure of ``budget``
    (:data:`PREMISE_CLUSTERS`: the real sweep's known events per MDP instance): cluster ``i`` has
    ``total[i]`` events, its own rate drawn from a beta law of mean ``rate`` and intra-cluster
    correlation ``rho`` (default: the budget's measured one), and ``above[i]`` binomial. The true
    false-known rate (the events-weighted share's expectation) is ``rate``."""
    b = get_pac_budget(budget)
    rate = check_real(rate, "rate", low=0.0, high=1.0, low_open=True, high_open=True)
    spec = PREMISE_CLUSTERS[b.name]
    rho = check_real(spec["rho"] if rho is None else rho, "rho", low=0.0, high=1.0, low_open=True, high_open=True)
    total = np.asarray(spec["events"], np.int64)
    k = (1.0 - rho) / rho
    p_i = rng.beta(rate * k, (1.0 - rate) * k, size=total.size)
    return rng.binomial(total, p_i).astype(float), total.astype(float)


def _premise_simulate(budget: str, rate: float, delta: float, n_boot: int):
    def simulate(rng: np.random.Generator) -> str:
        above, total = synthetic_premise_counts(rng, budget, rate)
        return decide_premise(premise_interval(above, total, n_boot=n_boot, rng=rng), delta)[0]

    return simulate


def premise_calibration_families(n_boot: int = N_BOOT, delta: float = 0.1) -> list[CalibrationFamily]:
    """The premise's ("known implies accurate") calibration families on every built-in grid: the true
    false-known rate at ``delta`` (truth ``holds``; the rule errs there most often, a false ``fails``)
    and above it by :data:`PREMISE_EFFECTS` (truth ``fails``; a false ``holds``), on the real sweep's
    cluster structure and noise (:func:`synthetic_premise_counts`), each through
    :func:`premise_interval` and :func:`decide_premise`; nominal :data:`PREMISE_LEVEL`."""
    n_boot = check_int(n_boot, "n_boot", low=10)
    delta = check_real(delta, "delta", low=0.0, high=1.0, low_open=True, high_open=True)
    out = []
    for budget in PREMISE_CLUSTERS:
        for effect in (0.0, *PREMISE_EFFECTS):
            rate = delta + effect
            out.append(
                CalibrationFamily(
                    name=f"known implies accurate, false-known rate {rate:g} vs delta {delta:g}, {budget} grid",
                    claim="lemma4",
                    truth="holds" if effect == 0.0 else "fails",
                    nominal=PREMISE_LEVEL,
                    simulate=_premise_simulate(budget, rate, delta, n_boot),
                    effect=float(effect),
                    effect_name="false-known rate - delta",
                    rule=PREMISE_RULE,
                )
            )
    return out


def lemma4_calibration_families(n_boot: int = N_BOOT) -> list[CalibrationFamily]:
    """Lemma 4's calibration families: synthetic power laws (truth ``holds``) and exponential laws
    (truth ``fails``) on every built-in grid (quick, standard, full) with the real noise
    (:data:`REAL_NOISE`, :data:`SYNTHETIC_LAWS`), each through :func:`analyse_counts`; nominal: the
    one-sided level :data:`LAW_LEVEL` of the direction a wrong decision takes."""
    n_boot = check_int(n_boot, "n_boot", low=10)
    out = []
    for budget, laws in SYNTHETIC_LAWS.items():
        for label, law in laws.items():
            out.append(
                CalibrationFamily(
                    name=f"{label} (|S| coefficient {law[2]:g}), {budget} grid",
                    claim="lemma4",
                    truth="holds" if law[0] == "power" else "fails",
                    nominal=LAW_LEVEL,
                    simulate=_family_simulate(budget, law, n_boot),
                    effect=float(law[2]),
                    effect_name="power-law exponent in |S|" if law[0] == "power" else "exponential rate per state",
                )
            )
        for diff in RELATIVE_EFFECTS:  # "relative to R-MAX": R-MAX on the real power law, zeta-R-MAX beside it
            out.append(
                CalibrationFamily(
                    name=f"relative to R-MAX, |S| exponent difference {diff:+g}, {budget} grid",
                    claim="lemma4",
                    truth="fails" if diff > EXPONENT_MARGIN else "holds",
                    nominal=LAW_LEVEL,
                    simulate=_relative_simulate(budget, laws["power-real"], diff),
                    effect=float(diff),
                    effect_name="|S| exponent difference (agent minus R-MAX)",
                    rule="relative to R-MAX",
                )
            )
    return out + premise_calibration_families(n_boot)
