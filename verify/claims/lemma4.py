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

**Fit.** WLS (statsmodels, via :func:`verify.stats.wls_fit`) of ``log mean(count)`` on
``[1, log S, log A]`` over the configurations with a positive mean, weights ``1/se^2`` with
``se = sd / (sqrt(N) mean)`` (delta method), residual scale never below 1; 95 % CIs.

**Verdict** (zeta-R-MAX; R-MAX gets the same analysis as a reference, in ``details``):
``fails`` when some configuration did not level off (the counterexample names it, with every
parameter) or when the CI's lower bound of the |S| exponent exceeds ``max_degree_S`` (3: R-MAX's
known bounds are quadratic in |S|; anything at most cubic is accepted as "polynomial" on the
measured range); ``holds`` when every configuration levelled off and the CI's upper bound is below
``max_degree_S``; else ``inconclusive``. A polynomial law can never be proven from finitely many
sizes: the verdict is about the measured range.

**Known implies accurate.** Every unknown -> known change of a visited pair is an event with
``||T_hat(s,a) - T(s,a)||_1``; the share of events above ``accuracy_tol`` (0.5, i.e. total
variation 0.25) is reported with its Clopper-Pearson interval beside ``delta = 1 - Phi(alpha)``
(and at other tolerances). Events of one run are not independent (a pair can be marked known more
than once), so the interval is indicative.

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
from dataclasses import asdict, dataclass, field
from typing import Any, cast

import numpy as np
from scipy import stats as sps

from verify.claims.lemmas import CheckResult
from verify.reporting.numbers import format_number
from verify.stats import clopper_pearson, holm, wls_fit
from zeta_theory.rl import pac
from zeta_theory.validation import check_real

__all__ = [
    "MAX_DEGREE_S",
    "PAC_BUDGETS",
    "PACBudget",
    "PACCase",
    "analyse",
    "check_lemma4",
    "get_pac_budget",
    "render_lemma4",
    "run_task",
    "sweep_tasks",
]

#: The |S| exponent at or above which the measured growth no longer counts as "polynomial of low
#: degree" (R-MAX's sample-complexity bounds are quadratic in |S|).
MAX_DEGREE_S = 3.0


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
    # under a minute on 2 cores (measured: see the README)
    "quick": PACBudget("quick", sizes_S=(5, 10, 20), sizes_A=(2, 4), instances=1, runs=4),
    "standard": PACBudget(
        "standard",
        sizes_S=(5, 10, 20, 40, 80),
        sizes_A=(2, 4, 8),
        instances=2,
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
    """A :class:`PACBudget` from itself, its name, or a harness ``Budget`` (by name)."""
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
    max_degree_S: float = MAX_DEGREE_S
    accuracy_tol: float = 0.5
    agent_params: dict = field(default_factory=lambda: json.loads(json.dumps(pac.DEFAULT_AGENT_PARAMS)))

    def __post_init__(self):
        check_real(self.gamma, "gamma", low=0.0, high=1.0, low_open=True, high_open=True)
        check_real(self.eps_fraction, "eps_fraction", low=0.0, low_open=True)
        check_real(self.late_fraction, "late_fraction", low=0.0, high=1.0, low_open=True, high_open=True)
        check_real(self.level_tol, "level_tol", low=0.0, high=1.0)
        check_real(self.delta, "delta", low=0.0, high=1.0, low_open=True, high_open=True)
        check_real(self.max_degree_S, "max_degree_S", low=0.0, low_open=True)
        check_real(self.accuracy_tol, "accuracy_tol", low=0.0, low_open=True)
        for a in self.agent_params:
            if a not in pac.AGENTS:
                raise ValueError(f"agent_params: unknown agent {a!r}; known agents are {', '.join(pac.AGENTS)}")

    @property
    def claims(self):
        return ("lemma4",)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["generator"] = {
            "function": "zeta_theory.rl.pac.pac_mdp",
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
                for agent in pac.AGENTS:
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
                    tasks.append((("sweep", S, A, i, agent), ("sweep", kw)))
    zp = case.agent_params.get("zeta-R-MAX", {})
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
    pts = [c for c in configs if c["mean"] > 0]
    if len(pts) < 4 or len({c["n_states"] for c in pts}) < 2:
        return {
            "b_S": math.nan,
            "ci_S": [math.nan, math.nan],
            "se_S": math.nan,
            "b_A": math.nan,
            "ci_A": [math.nan, math.nan],
            "se_A": math.nan,
            "intercept": math.nan,
            "n_points": len(pts),
            "note": "too few configurations with a positive count to fit",
        }
    lS = np.log([c["n_states"] for c in pts])
    lA = np.log([c["n_actions"] for c in pts])
    y = np.log([c["mean"] for c in pts])
    se = np.array([max(c["se"], 0.5 / math.sqrt(c["runs"])) / c["mean"] for c in pts])
    vary_A = len(set(lA)) > 1
    fs = wls_fit(lS, y, se, extra=lA if vary_A else None)
    out = {
        "b_S": fs.slope,
        "ci_S": list(fs.ci),
        "se_S": fs.se,
        "intercept": fs.params[0] if fs.params else math.nan,
        "n_points": fs.n_points,
        "dof": fs.n_points - (3 if vary_A else 2),
        "method": "statsmodels WLS of log mean count on [1, log S, log A], weights from the standard "
        "error over MDP instances, 95% t CI",
    }
    if vary_A:
        fa = wls_fit(lA, y, se, extra=lS)
        out.update({"b_A": fa.slope, "ci_A": list(fa.ci), "se_A": fa.se})
    else:
        out.update({"b_A": math.nan, "ci_A": [math.nan, math.nan], "se_A": math.nan})
    return out


def _verdict(configs, fit, case):
    bad = [c for c in configs if c["status"] == "not levelled"]
    p_level = min((c["p_not_levelled_holm"] for c in configs), default=1.0)
    b, (lo, hi), se = fit["b_S"], fit["ci_S"], fit["se_S"]
    # the same t law as the CI (dof = points - parameters), so the p-value and the CI agree
    dof = fit.get("dof", 0)
    t_law = sps.t(dof) if dof > 0 else sps.norm
    p_exp = float(t_law.sf((b - case.max_degree_S) / se)) if math.isfinite(b) and se > 0 else 1.0
    if bad:
        w = max(bad, key=lambda c: c["not_levelled"] / c["runs"])
        reason = (
            f"{len(bad)} configuration(s) did not level off, e.g. S={w['n_states']}, A={w['n_actions']}: "
            f"{w['not_levelled']} of {w['runs']} runs still growing over the last "
            f"{case.late_fraction:.0%} of {w['horizon']} steps (share > delta={case.delta})"
        )
        return "fails", reason, min(p_level, 1.0), bad
    b_txt, ci_txt = (
        format_number(b, decimals=2),
        f"CI [{format_number(lo, decimals=2)}, {format_number(hi, decimals=2)}]",
    )
    if math.isfinite(lo) and lo > case.max_degree_S:
        return "fails", f"exponent in S {b_txt}, {ci_txt} above degree {case.max_degree_S}", p_exp, []
    if all(c["status"] == "levelled" for c in configs) and math.isfinite(hi) and hi < case.max_degree_S:
        return (
            "holds",
            (f"every configuration levelled off; exponent in S {b_txt}, {ci_txt} < {case.max_degree_S}"),
            min(p_level, p_exp),
            [],
        )
    unclear = [f"S={c['n_states']},A={c['n_actions']}" for c in configs if c["status"] == "unclear"]
    why = (
        f"level-off unclear for {', '.join(unclear)}"
        if unclear
        else f"{ci_txt} of the exponent in S contains degree {case.max_degree_S} or is undefined"
    )
    return "inconclusive", why, min(p_level, p_exp), []


def _accuracy(sweep: list[dict], agent: str, case: PACCase) -> dict:
    errs = np.array([e["l1_error"] for r in sweep if r["agent"] == agent for e in r["known_events"]], float)
    ns = np.array([e["n"] for r in sweep if r["agent"] == agent for e in r["known_events"]], float)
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
    p = float(sps.binomtest(main["above"], N, case.delta, alternative="greater").pvalue) if N else 1.0
    status = (
        "no events"
        if not N
        else "share above delta"
        if p < 0.05
        else "share below delta"
        if main["ci_high"] < case.delta
        else "consistent with delta"
    )
    return {
        "tol": case.accuracy_tol,
        "events": N,
        "share": main["share"],
        "ci": [main["ci_low"], main["ci_high"]],
        "delta": case.delta,
        "p_share_gt_delta": p,
        "status": status,
        "median_n_at_known": float(np.median(ns)) if N else math.nan,
        "mean_l1_error": float(errs.mean()) if N else math.nan,
        "rows": rows,
        "note": "events of one run are dependent (a pair can be marked known more than once): CI indicative",
    }


#: Phase diagram: a (run, pair) with at least this many visits at the end is "well sampled": nu(D)
#: is then close to the row's varentropy and the floor prediction applies.
PHASE_MIN_VISITS = 100
#: Phase diagram: a pair is predicted never known when its floor is at least this factor times m
#: (clear of the boundary, where nu(D) fluctuates around the varentropy).
PHASE_CLEAR = 1.25


def _phase(phase: list[dict]) -> dict:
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
        rows.append(row)
        tot["never_well"] += row["never_pred_well_sampled"]
        tot["never_well_known"] += row["of_which_known_end"]
        tot["never_few"] += row["never_pred_few_visits"]
        tot["never_few_known"] += row["of_which_known_end_few"]
        tot["known_well"] += row["known_pred_well_sampled"]
        tot["known_well_known"] += row["of_which_known_end_yes"]
    return {
        "rows": rows,
        **tot,
        "rule": (
            f"per (run, pair) at the end of the horizon: predicted never known when the floor "
            f"alpha*sqrt(varentropy) >= {PHASE_CLEAR} m, predicted known when floor < m; "
            f"'well' = at least {PHASE_MIN_VISITS} visits (nu(D) near the varentropy). Pairs marked "
            f"known after few visits (nu(D) of a small sample can be ~0) are not revisited and stay known."
        ),
    }


def analyse(case: PACCase, budget, sweep: list[dict], phase: list[dict]) -> CheckResult:
    """The lemma4 :class:`~verify.claims.lemmas.CheckResult` from the task results."""
    b = get_pac_budget(budget)
    per_agent = {}
    for agent in pac.AGENTS:
        cfg = _configs(sweep, agent, case, b.level)
        fit = _fit(cfg)
        v, reason, p_fail, bad = _verdict(cfg, fit, case)
        per_agent[agent] = {
            "configs": cfg,
            "fit": fit,
            "verdict": v,
            "reason": reason,
            "p_fail": p_fail,
            "bad": bad,
            "accuracy": _accuracy(sweep, agent, case),
        }
    z = per_agent["zeta-R-MAX"]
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
                "agent_params": case.agent_params.get("zeta-R-MAX"),
                "gamma": case.gamma,
                "eps": case.eps_fraction / (1 - case.gamma),
                "seed_spawn_key": [w["n_states"], w["n_actions"]],
            }
        else:
            counter = {"b_S": z["fit"]["b_S"], "ci_S": z["fit"]["ci_S"], "max_degree_S": case.max_degree_S}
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
    ph = _phase(phase)
    details = {
        "method": "simulation (exact policy values by linear solve)",
        "reason": z["reason"],
        "budget": asdict(b),
        "statistic_is": "fitted exponent of zeta-R-MAX's sample complexity in |S| (WLS, 95% CI)",
        "fit": z["fit"],
        "configs_not_levelled": [f"S={c['n_states']},A={c['n_actions']}" for c in z["bad"]],
        "R-MAX": {k: v for k, v in per_agent["R-MAX"].items() if k not in ("configs", "bad")},
        "known_implies_accurate": {
            a: {k: v for k, v in per_agent[a]["accuracy"].items() if k != "rows"} for a in pac.AGENTS
        },
        "phase": {k: v for k, v in ph.items() if k != "rows"},
        "instance_meta": [
            {"n_states": r["n_states"], "n_actions": r["n_actions"], "instance": r["instance"], **r["mdp_meta"]}
            for r in sweep
            if r["agent"] == "zeta-R-MAX"
        ],
        "cpu_task_seconds": float(sum(r["seconds"] for r in sweep) + sum(r["seconds"] for r in phase)),
        "curves": {
            "lemma4_configs": per_agent["zeta-R-MAX"]["configs"] + per_agent["R-MAX"]["configs"],
            "lemma4_runs": run_rows,
            "lemma4_count_curves": curve_rows,
            "lemma4_known_accuracy": per_agent["zeta-R-MAX"]["accuracy"]["rows"]
            + per_agent["R-MAX"]["accuracy"]["rows"],
            "lemma4_phase": ph["rows"],
        },
    }
    fit = z["fit"]
    # CheckResult.case is annotated Case, but lemma4's result holds its PACCase (it has the
    # to_dict that CheckResult.to_dict calls)
    return CheckResult(
        "lemma4",
        cast(Any, case),
        z["verdict"],
        float(fit["b_S"]),
        tuple(fit["ci_S"]),
        details,
        counter,
        float(z["p_fail"]),
    )


def check_lemma4(case: PACCase | None = None, *, budget="quick", rng=None, executor=None) -> CheckResult:
    """Run the lemma4 sweep (serially unless ``executor`` is given) and return its CheckResult.

    ``rng``: an int seed (the runner passes its root seed), a SeedSequence, a Generator, or None
    (fresh entropy), turned into an int root seed by :func:`verify.running.execution.root_seed`; the seed
    used is in ``details["seed"]``."""
    from verify.running.execution import SerialExecutor, root_seed, run_tasks

    case = PACCase() if case is None else case
    if not isinstance(case, PACCase):
        raise TypeError(
            f"case={case!r} must be a verify.claims.lemma4.PACCase (lemma4 runs on random MDPs, not on a p)"
        )
    b = get_pac_budget(budget)
    seed = root_seed(rng)
    tasks = sweep_tasks(case, b, seed)
    return _analyse_tasks(case, b, seed, tasks, dict(run_tasks(run_task, tasks, executor or SerialExecutor())))


def _analyse_tasks(case, b, seed, tasks, res) -> CheckResult:
    """The CheckResult of the sweep ``tasks`` whose results ``res`` are keyed by task key; the
    root ``seed`` is recorded in the details and in any counterexample."""
    sweep = [res[k] for k, _ in tasks if k[0] == "sweep"]
    phase = [res[k] for k, _ in tasks if k[0] == "phase"]
    out = analyse(case, b, sweep, phase)
    # analyse builds the details and the counterexample as dicts (CheckResult types them as Mappings)
    cast(dict[str, Any], out.details)["seed"] = seed
    if out.counterexample is not None:
        cast(dict[str, Any], out.counterexample)["seed"] = seed
    return out


def run_in_runner(out, budget, seed, ex, resume: bool = False) -> dict:
    """lemma4 inside ``verify.running.runner.run``: its tasks on the run's executor ``ex``, each result
    saved atomically under ``out/lemma4/`` as it arrives (reused by ``resume`` when its parameters
    match); returns the check as a results.json dict."""
    import time
    from pathlib import Path

    from verify.running.execution import root_seed
    from verify.running.store import TaskStore, from_jsonable, run_stored, to_jsonable

    t0 = time.perf_counter()
    case = PACCase()
    b = get_pac_budget(budget)
    seed = root_seed(seed)
    tasks = sweep_tasks(case, b, seed)
    store = TaskStore(Path(out) / "lemma4", "lemma4")
    settings = {key: {"args": args} for key, args in tasks}
    res, _ = run_stored(run_task, tasks, store, settings, ex, resume=resume)
    res = {k: to_jsonable(v) for k, v in res.items()}
    # non-finite floats come back from JSON as strings
    result = _analyse_tasks(case, b, seed, tasks, {k: from_jsonable(v) for k, v in res.items()})
    chk = to_jsonable(result.to_dict())
    chk["case_key"] = case.key()
    chk["case_wall_time_s"] = time.perf_counter() - t0
    return chk


# ----------------------------------------------------------------------------------------- plots
_num = float  # plotted values may be "inf"/"nan" strings from JSON; float() reads both


def render_lemma4(chk: dict) -> dict[str, bytes]:
    """PNG bytes of ``lemma4-sample-complexity`` (count against |S| per |A| and agent, with the
    fits) and ``lemma4-phase``
    (measured share of pairs known at the end over (alpha, m), mean sample complexity in each cell,
    with the predicted boundaries m = alpha sqrt(v) for the largest and smallest row varentropy v)."""
    from verify.reporting.plots import png_bytes, pyplot

    plt = pyplot()
    d = chk["details"]
    cfgs = d["curves"]["lemma4_configs"]
    fits = {"zeta-R-MAX": d["fit"], "R-MAX": d["R-MAX"]["fit"]}
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), sharey=True)
    for ax, agent in zip(axes, pac.AGENTS):
        rows = [c for c in cfgs if c["agent"] == agent]
        for j, A in enumerate(sorted({c["n_actions"] for c in rows})):
            rr = sorted([c for c in rows if c["n_actions"] == A], key=lambda c: c["n_states"])
            S = np.array([c["n_states"] for c in rr], float)
            m = np.array([_num(c["mean"]) for c in rr])
            se = np.array([_num(c["se"]) for c in rr])
            ok = np.array([c["status"] == "levelled" for c in rr])
            col = f"C{j}"
            pos = m > 0
            ax.errorbar(S[pos], m[pos], yerr=se[pos], fmt="-", color=col, capsize=3, label=f"|A|={A}")
            ax.plot(S[pos & ok], m[pos & ok], "o", color=col)
            ax.plot(S[pos & ~ok], m[pos & ~ok], "x", color="red", ms=9, mew=2)
            f = fits[agent]
            if math.isfinite(_num(f["b_S"])) and math.isfinite(_num(f.get("b_A", math.nan))):
                xs = np.geomspace(S.min(), S.max(), 20)
                ax.plot(xs, np.exp(_num(f["intercept"])) * xs ** _num(f["b_S"]) * A ** _num(f["b_A"]), ":", color=col)
        f = fits[agent]
        ax.set_xscale("log")
        ax.set_yscale("log")
        sizes = sorted({c["n_states"] for c in rows})
        ax.set_xticks(sizes, [str(v) for v in sizes])
        ax.minorticks_off()
        ax.set_xlabel("|S|")
        ci = f["ci_S"]
        ax.set_title(
            "{}: |S|^{} [{}, {}], |A|^{}".format(
                agent, *(format_number(_num(x), decimals=2) for x in (f["b_S"], ci[0], ci[1], f.get("b_A", math.nan)))
            ),
            fontsize=9,
        )
        ax.legend(fontsize=7, title="x: not levelled off", title_fontsize=7)
    axes[0].set_ylabel("steps not eps-optimal (mean over runs)")
    fig.suptitle(f"Lemma 4 sample complexity ({chk['verdict']} for zeta-R-MAX)", fontsize=10)
    out = {"lemma4-sample-complexity": png_bytes(fig)}
    ph = d["curves"]["lemma4_phase"]
    if ph:
        ms = sorted({r["m"] for r in ph})
        als = sorted({r["alpha"] for r in ph})
        grid = np.full((len(ms), len(als)), np.nan)
        scg = np.full_like(grid, np.nan)
        for r in ph:
            i, j = ms.index(r["m"]), als.index(r["alpha"])
            grid[i, j] = _num(r["known_share_end"])
            scg[i, j] = _num(r["mean_sample_complexity"])
        fig, ax = plt.subplots(figsize=(6.5, 4.8))
        im = ax.imshow(
            grid,
            origin="lower",
            aspect="auto",
            vmin=0,
            vmax=1,
            cmap="viridis",
            extent=(-0.5, len(als) - 0.5, -0.5, len(ms) - 0.5),
        )
        for i in range(len(ms)):
            for j in range(len(als)):
                ax.text(
                    j,
                    i,
                    format_number(scg[i, j], decimals=0),
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="white" if grid[i, j] < 0.5 else "black",
                )
        # predicted boundaries m = alpha * sqrt(v) for the largest and smallest row varentropy
        fl = [r for r in ph if r["alpha"] > 0]
        if fl:
            r0 = max(fl, key=lambda r: r["alpha"])
            vmax, vmin = (r0["floor_max"] / r0["alpha"]) ** 2, (r0["floor_min"] / r0["alpha"]) ** 2
            ja = np.linspace(0, len(als) - 1, 200)
            a_c = np.interp(ja, np.arange(len(als)), als)
            for v, ls, lab in (
                (vmax, "-", "m = alpha sqrt(max varentropy)"),
                (vmin, "--", "m = alpha sqrt(min varentropy)"),
            ):
                mm = a_c * math.sqrt(v)
                im_ = np.interp(mm, ms, np.arange(len(ms)), left=np.nan, right=np.nan)
                ax.plot(ja, im_, ls, color="red", lw=1.5, label=lab)
        ax.set_xticks(range(len(als)), [format_number(a, 2) for a in als])
        ax.set_yticks(range(len(ms)), [format_number(m, 3) for m in ms])
        ax.set_xlabel("alpha")
        ax.set_ylabel("threshold m")
        fig.colorbar(im, ax=ax, label="share of pairs known at the end")
        ax.set_title("zeta-R-MAX phase diagram (numbers: mean sample complexity)", fontsize=9)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
        out["lemma4-phase"] = png_bytes(fig)
    return out


def report_note(chk: dict) -> str:
    """One line for report.md: exponents, R-MAX beside, known-implies-accurate, phase finding."""
    d = chk["details"]

    def f(x, n=3):
        try:
            return f"{float(x):.{n}g}"
        except (TypeError, ValueError):
            return str(x)

    z, r = d["fit"], d["R-MAX"]["fit"]
    ka = d["known_implies_accurate"]["zeta-R-MAX"]
    ph = d["phase"]
    return _note(d, z, r, ka, ph, f).replace("|", "\\|")  # pipes would end a markdown table cell


def _note(d, z, r, ka, ph, f) -> str:
    return (
        f" |A| exponent {f(z.get('b_A'))} [{f(z['ci_A'][0])}, {f(z['ci_A'][1])}];"
        f" R-MAX: {d['R-MAX']['verdict']}, |S|^{f(r['b_S'])} [{f(r['ci_S'][0])}, {f(r['ci_S'][1])}],"
        f" |A|^{f(r.get('b_A'))};"
        f" known-implies-accurate: share ||T_hat-T||_1 > {f(ka['tol'])} = {f(ka['share'])}"
        f" [{f(ka['ci'][0])}, {f(ka['ci'][1])}] vs delta {f(ka['delta'])} ({ka['status']}, {ka['events']} events);"
        f" phase (end of horizon, per run and pair): floor >= {PHASE_CLEAR} m and >= {PHASE_MIN_VISITS} visits:"
        f" {ph['never_well_known']} of {ph['never_well']} known; floor >= {PHASE_CLEAR} m, fewer visits:"
        f" {ph['never_few_known']} of {ph['never_few']} known; floor < m, >= {PHASE_MIN_VISITS} visits:"
        f" {ph['known_well_known']} of {ph['known_well']} known"
    )
