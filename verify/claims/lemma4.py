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

**Fit.** Per configuration, the mean count over instances (each instance: the mean of its runs) and
its standard error over instances (runs on one MDP are not independent draws; with one instance,
over runs). statsmodels WLS (:func:`verify.stats.wls_fit`) of ``log mean(count)``, weights
``1/se^2`` with ``se = sd / (sqrt(N) mean)`` (delta method, floored at half a step per run),
residual scale never below 1, 95 % t CIs, under two laws on the same points:

* power law: ``log count ~ 1 + log S + log A`` (the |S| exponent ``b_S``);
* exponential law: ``log count ~ 1 + S + log A`` (the growth rate per state).

**Model comparison.** ``dAIC = AIC(exponential) - AIC(power)`` (statsmodels' WLS AIC, scale
estimated; both laws have the same number of coefficients, so ``dAIC = n log(RSS_exp/RSS_pow)``);
positive favours the power law. Its uncertainty: a stratified bootstrap over MDP instances
(``n_boot`` = :data:`N_BOOT` replicates; per configuration the instances are redrawn with
replacement, the weights kept; with one instance per configuration the runs are redrawn, which
speaks about those MDPs only), percentile 95 % interval.

**Verdict** (:func:`decide_lemma4`, a pure function of those numbers; the agent under test is
zeta-R-MAX, R-MAX gets the same analysis as the reference):

1. ``fails`` when some configuration did not level off (its count exceeds the horizon; the
   counterexample names it, with every parameter);
2. ``inconclusive`` when fewer than :data:`MIN_SIZES` (4) distinct |S| were fitted: two
   coefficients in |S| and three sizes leave one point to show the curvature;
3. ``fails`` when the dAIC interval lies below ``-AIC_CLEAR`` (clearly exponential);
4. ``holds`` when it lies above ``AIC_CLEAR`` and every configuration levelled off (clearly
   polynomial; ``inconclusive`` if some level-off is unclear);
5. ``inconclusive`` otherwise.

:data:`AIC_CLEAR` = 2: Burnham & Anderson (2002, 2.6) read a difference below 2 as substantial
support for both models. A polynomial law can never be proven from finitely many sizes: the
verdict is about the measured range.

**Relative to R-MAX** (:func:`decide_relative`). The difference of the |S| exponents (agent minus
R-MAX): WLS of ``log(mean_agent / mean_R-MAX)`` per configuration on ``[1, log S, log A]``, whose
slope is that difference; the two agents run on the same MDPs with the same environment streams,
so each point's standard error comes from the paired units (instances, or runs with one
instance); residual scale never below 1, 95 % t CI (a paired bootstrap of the two separate fits
is shown beside it; it sees the sampling noise only, not the lack of fit). ``holds`` ("inherits R-MAX's growth") when its 95 % interval lies within
``+-EXPONENT_MARGIN`` (0.5: half a degree, which cannot change the degree rounded to an integer)
or below ``-EXPONENT_MARGIN`` (slower than R-MAX); ``fails`` above the margin; else
``inconclusive``. Shown beside the main verdict (details, report note).

**Known implies accurate** (the proof's premise; :func:`decide_premise`). Every unknown -> known
change of a visited pair is an event with ``||T_hat(s,a) - T(s,a)||_1``; the share of events
above ``accuracy_tol`` (0.5, i.e. total variation 0.25) at the configured ``(m, alpha)``, with a
95 % cluster-bootstrap interval over MDP instances (events of one run are dependent: a pair can be
marked known more than once; the Clopper-Pearson interval over events is shown as indicative).
``holds`` when the interval lies at or below ``delta`` (0.1), ``fails`` above, else
``inconclusive``. A sub-verdict beside the main one; in the phase diagram the same rule per cell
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
from scipy import stats as sps

from verify.claims.lemmas import CheckResult

# Lemma 4's figures are drawn in verify.figures; render_lemma4 is re-exported (its import path before).
from verify.figures.lemma4 import render_lemma4
from verify.reporting.numbers import format_number
from verify.running.execution import SerialExecutor, root_seed, run_tasks
from verify.running.progress import track
from verify.running.store import TaskStore, from_jsonable, run_stored, to_jsonable
from verify.stats import clopper_pearson, holm, wls_fit
from zeta_theory.rl import pac
from zeta_theory.validation import check_choice, check_int, check_real

__all__ = [
    "AIC_CLEAR",
    "EXPONENT_MARGIN",
    "MIN_SIZES",
    "N_BOOT",
    "PAC_BUDGETS",
    "PHASE_CLEAR",
    "PHASE_MIN_VISITS",
    "REFERENCE",
    "RULE",
    "PACBudget",
    "PACCase",
    "analyse",
    "bootstrap_models",
    "check_lemma4",
    "decide_lemma4",
    "decide_premise",
    "decide_relative",
    "design",
    "get_pac_budget",
    "render_lemma4",
    "report_note",
    "run_in_runner",
    "run_task",
    "sweep_tasks",
    "wls_aic",
]

#: The reference agent: Lemma 4 says zeta-R-MAX is PAC-MDP "from the standard conditions of R-MAX".
REFERENCE = "R-MAX"
#: A law is "clearly" better only when the whole 95 % interval of AIC(exponential) - AIC(power) lies
#: beyond this: Burnham & Anderson (2002, Model Selection and Multimodel Inference, 2.6) read a
#: difference below 2 as substantial support for both models.
AIC_CLEAR = 2.0
#: Fewest distinct |S| for a model comparison: both laws have an intercept and a slope in |S|; four
#: sizes leave two residual degrees of freedom in |S| to show the curvature that tells log-log
#: from semi-log straight (with three, one noisy point decides).
MIN_SIZES = 4
#: "Inherits R-MAX's growth": the 95 % interval of (agent's |S| exponent - R-MAX's) within this.
#: Half a degree: a difference below it cannot change the polynomial degree rounded to an integer.
EXPONENT_MARGIN = 0.5
#: The rule, as stored in the details of every result.
RULE = (
    "fails: a configuration did not level off, or the 95% bootstrap interval of AIC(exp) - AIC(power) "
    "lies below -AIC_CLEAR (2); inconclusive: fewer than MIN_SIZES (4) distinct |S|; holds: the interval "
    "lies above AIC_CLEAR and every configuration levelled off; else inconclusive. Sub-verdicts: inherits "
    "R-MAX's growth (|S| exponent difference within +-EXPONENT_MARGIN (0.5) or below), known implies accurate "
    "(share of inaccurate known events <= delta)."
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
    aic_clear: float = AIC_CLEAR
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
        check_real(self.aic_clear, "aic_clear", low=0.0)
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


def _fit(configs: list[dict]) -> dict:
    """The power law: WLS of log mean count on [1, log S, log A] (95 % t CIs, residual scale >= 1);
    and the exponential law on [1, S, log A] beside it (its slope is the growth rate per state)."""
    pts = [c for c in configs if c["mean"] > 0]
    nan2 = [math.nan, math.nan]
    empty = {
        "b_S": math.nan,
        "ci_S": nan2,
        "se_S": math.nan,
        "b_A": math.nan,
        "ci_A": nan2,
        "se_A": math.nan,
        "intercept": math.nan,
        "rate_S": math.nan,
        "ci_rate_S": nan2,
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


def decide_lemma4(
    delta_aic_ci,
    n_sizes: int,
    *,
    not_levelled: tuple = (),
    level_unclear: tuple = (),
    aic_clear: float | None = None,
    min_sizes: int | None = None,
) -> tuple[str, str]:
    """The Lemma 4 verdict from plain numbers (pure; see the module docstring).

    ``delta_aic_ci``: the 95 % interval of ``AIC(exponential) - AIC(power)`` (positive favours the
    power law); ``n_sizes``: distinct |S| fitted; ``not_levelled`` / ``level_unclear``: names of the
    configurations whose count did / may not level off. Returns ``(verdict, reason)``."""
    aic_clear = AIC_CLEAR if aic_clear is None else check_real(aic_clear, "aic_clear", low=0.0)
    min_sizes = MIN_SIZES if min_sizes is None else check_int(min_sizes, "min_sizes", low=2)
    n_sizes = check_int(n_sizes, "n_sizes", low=0)
    try:
        lo, hi = (float(v) for v in delta_aic_ci)
    except (TypeError, ValueError):
        raise ValueError(f"delta_aic_ci={delta_aic_ci!r} must be two numbers (low, high)") from None
    if not (lo <= hi) and not (math.isnan(lo) or math.isnan(hi)):
        raise ValueError(f"delta_aic_ci={delta_aic_ci!r} must have low <= high")
    ci_txt = f"[{format_number(lo, decimals=1)}, {format_number(hi, decimals=1)}]"
    if not_levelled:
        return "fails", (
            f"{len(not_levelled)} configuration(s) did not level off ({', '.join(not_levelled)}): the sample "
            "complexity exceeds the horizon there"
        )
    if n_sizes < min_sizes:
        return "inconclusive", (
            f"{n_sizes} distinct sizes of S < {min_sizes}: the grid cannot tell a power law from an exponential "
            f"(AIC(exp) - AIC(power) {ci_txt})"
        )
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "inconclusive", f"AIC(exp) - AIC(power) interval {ci_txt} is undefined"
    if hi < -aic_clear:
        return "fails", f"exponential growth in S: AIC(exp) - AIC(power) {ci_txt} < -{format_number(aic_clear)}"
    if lo > aic_clear:
        if level_unclear:
            return "inconclusive", (
                f"AIC(exp) - AIC(power) {ci_txt} > {format_number(aic_clear)} (polynomial), but level-off unclear for "
                f"{', '.join(level_unclear)}"
            )
        return "holds", (
            f"every configuration levelled off; polynomial growth in S: AIC(exp) - AIC(power) {ci_txt} > "
            f"{format_number(aic_clear)}"
        )
    return "inconclusive", (
        f"AIC(exp) - AIC(power) {ci_txt} is not beyond +-{format_number(aic_clear)}: the models are not separated"
    )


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


def _verdict(configs, fit, boot, agent, case):
    """(verdict, reason, p_fail, not-levelled configs) of ``agent`` (:func:`decide_lemma4`)."""
    bad = [c for c in configs if c["status"] == "not levelled"]
    unclear = [c for c in configs if c["status"] == "unclear"]
    name = lambda c: f"S={c['n_states']},A={c['n_actions']}"  # noqa: E731
    v, reason = decide_lemma4(
        boot["delta_aic_ci"][agent],
        boot["n_sizes"],
        not_levelled=tuple(map(name, bad)),
        level_unclear=tuple(map(name, unclear)),
        aic_clear=case.aic_clear,
        min_sizes=case.min_sizes,
    )
    p_level = min((c["p_not_levelled_holm"] for c in configs), default=1.0)
    d = np.asarray(boot["delta_aic_boot"][agent], float)
    # bootstrap p-value of "not clearly exponential" (used for Holm across the checks of a run)
    p_exp = float((1 + np.sum(d >= -case.aic_clear)) / (1 + d.size)) if d.size else 1.0
    return v, reason, (p_level if bad else min(p_level, p_exp)), bad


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
    ci = [math.nan, math.nan]
    if (total > 0).sum() >= 2:
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), 5, len(agent)]))
        idx = rng.integers(0, total.size, size=(case.n_boot, total.size))
        with np.errstate(invalid="ignore", divide="ignore"):
            share_b = above[idx].sum(1) / total[idx].sum(1)
        share_b = share_b[np.isfinite(share_b)]
        ci = [float(v) for v in np.percentile(share_b, [2.5, 97.5])]
    verdict, reason = decide_premise(ci, case.delta)
    return {
        "tol": case.accuracy_tol,
        "events": N,
        "clusters": int((total > 0).sum()),
        "share": main["share"],
        "ci": ci,
        "ci_method": "percentile bootstrap over MDP instances (clusters of dependent events), 95%",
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


def analyse(case: PACCase, budget, sweep: list[dict], phase: list[dict], seed: int = 0) -> CheckResult:
    """The lemma4 :class:`~verify.claims.lemmas.CheckResult` from the task results (``seed``: the
    root seed; the bootstraps draw from it, so the result depends only on it)."""
    b = get_pac_budget(budget)
    agent, ref = case.agent, REFERENCE
    cfgs = {a: _configs(sweep, a, case, b.level) for a in (agent, ref)}
    boot = bootstrap_models(sweep, agent, ref, cfgs, n_boot=case.n_boot, seed=seed)
    per_agent = {}
    for a in (agent, ref):
        fit = _fit(cfgs[a])
        fit.update(
            {
                "delta_aic": boot["delta_aic"][a],
                "delta_aic_ci": boot["delta_aic_ci"][a],
                "share_delta_aic_positive": boot["share_delta_aic_positive"][a],
            }
        )
        v, reason, p_fail, bad = _verdict(cfgs[a], fit, boot, a, case)
        per_agent[a] = {
            "configs": cfgs[a],
            "fit": fit,
            "verdict": v,
            "reason": reason,
            "p_fail": p_fail,
            "bad": bad,
            "accuracy": _accuracy(sweep, a, case, seed),
        }
    rel_v, rel_reason = decide_relative(boot["exponent_difference_ci"], margin=case.exponent_margin)
    relative = {
        "verdict": rel_v,
        "reason": rel_reason,
        "exponent_difference": boot["exponent_difference"],
        "ci": boot["exponent_difference_ci"],
        "se": boot["exponent_difference_se"],
        "margin": case.exponent_margin,
        "bootstrap_ci": boot["exponent_difference_bootstrap_ci"],
        "method": f"WLS of log(mean {agent} / mean {ref}) per configuration (same MDPs and streams) on "
        "[1, log S, log A]: the slope is the difference of the |S| exponents; per-point standard errors from "
        f"the paired units ({boot['unit']}), residual scale >= 1, 95% t CI. Beside it (bootstrap_ci): the paired "
        f"bootstrap ({boot['n_boot']} replicates) of the difference of the two separate fits (sampling noise only)",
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
    details = {
        "method": "simulation (exact policy values by linear solve)",
        "reason": z["reason"],
        "agent": agent,
        "family": case.family,
        "budget": asdict(b),
        "statistic_is": f"AIC(exponential) - AIC(power law) of {agent}'s sample complexity against |S| (and |A|); "
        "positive favours the power law; 95% paired bootstrap interval over MDP instances",
        "rule": RULE,
        "fit": z["fit"],
        "model_comparison": {k: v for k, v in boot.items() if k != "delta_aic_boot"},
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
    out = (
        f" [inherits R-MAX's growth: {rel['verdict']}, exponent difference {f(rel['exponent_difference'])}"
        f" [{f(rel['ci'][0])}, {f(rel['ci'][1])}], margin +-{f(rel['margin'])}]"
        f" [premise known-implies-accurate at m={f(pr['m'])}, alpha={f(pr['alpha'])}: {pr['verdict']},"
        f" share ||T_hat-T||_1 > {f(pr['tol'])} = {f(pr['share'])} [{f(pr['ci'][0])}, {f(pr['ci'][1])}]"
        f" (bootstrap over instances) vs delta {f(pr['delta'])}];"
        f" power law |S|^{f(z['b_S'])} [{f(z['ci_S'][0])}, {f(z['ci_S'][1])}] |A|^{f(z.get('b_A'))};"
        f" exponential rate {f(z.get('rate_S'))}/state;"
        f" R-MAX: {d['R-MAX']['verdict']}, AIC(exp)-AIC(power) {f(r.get('delta_aic'))}"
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
