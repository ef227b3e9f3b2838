"""Running many cases: seeds, executors, per-case atomic files, resume, Holm, outputs.

Flow: ``cases -> run_case (one task per case, its own SeedSequence child) -> out/cases/<key>.json``
(the task store of :mod:`verify.running.store`, written atomically as each case finishes)
``-> Holm over all checks -> counterexample search -> results.json, report.md, curves/*.csv,
plots/*.png`` (all atomic). An interrupt (Ctrl-C, SIGTERM) loses at most the cases in flight;
``resume=True`` reuses every finished case file whose settings (case key, index, seed, budget,
claims) and package version match.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from verify.cases import Budget, Case, get_budget
from verify.claims.api import run_claim_check
from verify.claims.lemmas import VERDICTS, apply_holm, run_checks
from verify.claims.registry import check_claim_names, claim_names, get_claim
from verify.reporting.plots import (
    DEFAULT_DPI,
    check_overlay,
    check_plot_options,
    write_figures,
    write_overlays,
)
from verify.reporting.report import expected_fails, verdict_table_text, write_outputs
from verify.running.execution import child_seeds, executor, run_tasks, sigterm_as_interrupt
from verify.running.plot_selection import check_plot_selection, on_demand_note, render_selected
from verify.running.progress import progress_bar, progress_setting, track
from verify.running.store import (
    TaskStore,
    atomic_write_json,
    ensure_out_dir,
    holding_out_locks,
    run_meta,
    run_stored,
    to_jsonable,
)
from verify.search import search_claim, search_plan

__all__ = [
    "Executed",
    "RunPlan",
    "RunSummary",
    "decide_checks",
    "execute",
    "parse_run",
    "plan_case_tasks",
    "run",
    "run_case",
    "run_meta_of",
    "write_run_outputs",
]


def run_case(
    case: Case,
    claims: tuple[str, ...],
    budget: Budget,
    seed: np.random.SeedSequence,
    index: int,
    seed_root: int | None,
    key: str | None = None,
) -> dict[str, Any]:
    """Run the claims of one case (a picklable top-level function for executors).

    ``key`` is the case key computed by the caller (a learner's repr may differ in a worker).
    """

    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    results = run_checks(case, claims=claims, budget=budget, rng=rng)
    return to_jsonable(
        {
            "key": key or case.key(),
            "index": index,
            "seed": seed_root,
            "budget": budget.name,
            "claims": list(claims),
            "case": case.to_dict(),
            "wall_time_s": time.perf_counter() - t0,
            "checks": [r.to_dict() for r in results],
        }
    )


def _case_doc(doc: Any, settings: dict[str, dict]) -> dict:
    """The schema check of a saved case result (a ValueError/TypeError/KeyError names what is
    wrong; the store then recomputes it): the case's key, index, claims and one check per claim,
    each with its verdict, statistic, interval, details and case."""

    if not isinstance(doc, dict) or doc["key"] not in settings:
        raise ValueError("not a case result of this run")
    want = settings[doc["key"]]
    checks = doc["checks"]
    if doc["index"] != want["index"] or not isinstance(checks, list):
        raise ValueError("index or checks of the wrong value")
    if [c["claim"] if isinstance(c, dict) else None for c in checks] != want["claims"]:
        raise ValueError(f"checks do not hold one check per claim {want['claims']}")

    def number(x: Any) -> bool:
        return (isinstance(x, int | float) and not isinstance(x, bool)) or x in ("inf", "-inf", "nan")

    for c in checks:
        ci = c["ci"]
        if c["verdict"] not in VERDICTS:
            raise ValueError(f"verdict {c['verdict']!r} is not one of {VERDICTS}")
        if not (number(c["statistic"]) and isinstance(ci, list) and len(ci) == 2 and all(map(number, ci))):
            raise ValueError("statistic or ci is not a number")
        if not (c["p_fail"] is None or number(c["p_fail"])):
            raise ValueError("p_fail is not a number")
        if not (isinstance(c["details"], dict) and isinstance(c["case"], dict) and isinstance(c["case"]["name"], str)):
            raise ValueError("details or case of the wrong type")
        if not (c["counterexample"] is None or isinstance(c["counterexample"], dict)):
            raise ValueError("counterexample of the wrong type")
    if not number(doc["wall_time_s"]):
        raise ValueError("wall_time_s is not a number")
    return doc


def _plot_task(
    case_checks: list[dict], plot_format: str = "png", dpi: int = 150, selection: str = "all"
) -> tuple[dict, int]:
    """The figures of one case that ``selection`` draws, and how many it left out."""
    return render_selected(case_checks, plot_format, dpi, selection)


def _search_task(claim: str, min_n: int, budget: Budget, seed) -> dict[str, Any]:

    return to_jsonable(search_claim(claim, budget=budget, seed=seed, min_n=min_n))


@dataclass
class RunSummary:
    out: Path
    checks: list[dict]
    meta: dict
    search: list[dict] = field(default_factory=list)
    #: figures left to ``zeta-verify plot`` by ``plot_selection="attention"``
    figures_left: int = 0

    def verdict_table(self) -> str:

        return verdict_table_text(self.checks)


def _progress(total: int, enabled: bool | None):
    return progress_bar(total, "cases", "case", enabled)


@holding_out_locks
def run(
    cases: Sequence[Case],
    *,
    claims: Iterable[str] | None = None,
    budget: str | Budget = "quick",
    seed: int | None = 0,
    out: str | os.PathLike = "zeta-report",
    workers: int | None = None,
    dask: str | None = None,
    resume: bool = False,
    progress: bool | None = None,
    search: bool = True,
    plots: bool = True,
    plot_format: str = "png",
    dpi: int | None = None,
    overlay: str | None = None,
    command: str | None = None,
    plot_selection: str = "all",
) -> RunSummary:
    """Run ``claims`` on ``cases`` and write every output under ``out``.

    ``seed``: root of the SeedSequence; case i gets child i, so numbers do not depend on the
    executor or the number of workers. ``plot_format`` (png, pdf, svg) and ``dpi`` (50-600,
    default 150): how the figures under ``out/plots`` are rendered. ``overlay`` (prior, k, p or
    case; needs ``plots``): also one convergence figure per group of Lemma 1 cases differing only in
    that field (:func:`verify.reporting.plots.write_overlays`). ``plot_selection``: ``all`` figures,
    or (``attention``) only those of the checks that need a look (fail or are inconclusive; a built-in
    case's expected failure does not), the others left to ``zeta-verify plot`` (:mod:`verify.running.plot_selection`; ``RunSummary.figures_left``). Raises ValueError/TypeError on bad input before writing
    anything; KeyboardInterrupt after saving every finished case.
    """
    t_start = time.time()
    plan = parse_run(
        cases,
        claims=claims,
        budget=budget,
        seed=seed,
        out=out,
        workers=workers,
        dask=dask,
        resume=resume,
        progress=progress,
        search=search,
        plots=plots,
        plot_format=plot_format,
        dpi=dpi,
        overlay=overlay,
        command=command,
        plot_selection=plot_selection,
    )
    tasks, settings = plan_case_tasks(plan)
    done = execute(plan, tasks, settings)
    meta = run_meta_of(plan, done, started=t_start, n_tasks=len(tasks))
    write_run_outputs(done, meta, plots=plan.plots, started=t_start)
    return RunSummary(done.out, done.checks, meta, done.search, done.figures_left)


@dataclass(frozen=True)
class RunPlan:
    """A validated :func:`run` (the output of :func:`parse_run`): the cases with their keys, the
    claims to run, the budget, seed and output folder, how the tasks run and what is drawn."""

    cases: list[Case]
    keys: list[str]
    claims: tuple[str, ...]
    budget: Budget
    seed: int | None
    out: str | os.PathLike
    workers: int | None
    dask: str | None
    resume: bool
    progress: bool | None
    search: bool
    plots: bool
    plot_format: str
    dpi: int
    overlay: str | None
    command: str | None
    plot_selection: str = "all"

    @property
    def cases_dir(self) -> Path:
        """Where the task store keeps one file per finished case."""
        return Path(self.out) / "cases"


def parse_run(
    cases: Sequence[Case],
    *,
    claims: Iterable[str] | None,
    budget: str | Budget,
    seed: int | None,
    out: str | os.PathLike,
    workers: int | None,
    dask: str | None,
    resume: bool,
    progress: bool | None,
    search: bool,
    plots: bool,
    plot_format: str,
    dpi: int | None,
    overlay: str | None,
    command: str | None,
    plot_selection: str = "all",
) -> RunPlan:
    """:func:`run`'s arguments checked and turned into a :class:`RunPlan`: the budget, the plot
    options, the cases (at least one, all different), the claims (the registry's default
    case-level claims when None), the seed and ``out``. Bad input raises ValueError/TypeError
    naming the argument; nothing is written."""
    budget = get_budget(budget)

    plot_format, dpi = check_plot_options(plot_format, DEFAULT_DPI if dpi is None else dpi)
    check_plot_selection(plot_selection)
    if overlay is not None:
        check_overlay(overlay)
        if not plots:
            raise ValueError(f"overlay={overlay!r} needs plots=True")
    cases = list(cases)
    if not cases:
        raise ValueError("cases=[] must hold at least one case")
    for c in cases:
        if not isinstance(c, Case):
            raise TypeError(f"cases must hold verify.cases.Case objects, got {type(c).__name__}")
    keys = [c.key() for c in cases]
    if len(set(keys)) != len(keys):
        raise ValueError("cases: two cases are identical (same name and content)")
    want = (
        claim_names(level="case", default=True)
        if claims is None
        else check_claim_names(claims, "claims", level=("case", "run"))
    )
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise ValueError(f"seed={seed!r} must be a non-negative integer")
    if not str(out).strip():
        raise ValueError(f"out={str(out)!r} must not be empty (name a directory)")
    return RunPlan(
        cases=cases,
        keys=keys,
        claims=tuple(want),
        budget=budget,
        seed=seed,
        out=out,
        workers=workers,
        dask=dask,
        resume=resume,
        progress=progress,
        search=search,
        plots=plots,
        plot_format=plot_format,
        dpi=dpi,
        overlay=overlay,
        command=command,
        plot_selection=plot_selection,
    )


def plan_case_tasks(plan: RunPlan) -> tuple[list[tuple[str, tuple]], dict[str, dict]]:
    """One task per case that covers at least one of the plan's claims, as ``(case key, args of
    run_case)`` (case i gets the i-th child of the root seed), and the settings each case result
    depends on (what the task store checks a resumed result against)."""
    seeds = child_seeds(plan.seed, len(plan.cases))
    keys = plan.keys
    per_case_claims = [tuple(cl for cl in plan.claims if c.covers(cl)) for c in plan.cases]
    tasks = [
        (keys[i], (c, cl, plan.budget, seeds[i], i, plan.seed, keys[i]))
        for i, (c, cl) in enumerate(zip(plan.cases, per_case_claims))
        if cl
    ]
    settings = {
        keys[i]: {"key": keys[i], "index": i, "seed": plan.seed, "budget": asdict(plan.budget), "claims": list(cl)}
        for i, cl in enumerate(per_case_claims)
        if cl
    }
    return tasks, settings


@dataclass
class Executed:
    """What :func:`execute` gives: the output folder, the case results by key, how many were
    resumed, the checks after Holm (run-level ones included), the search results and the paths of
    the figures drawn (None without plots)."""

    out: Path
    docs: dict[str, dict]
    n_resumed: int
    checks: list[dict]
    search: list[dict]
    plot_paths: dict[str, dict] | None
    figures_left: int = 0


def execute(plan: RunPlan, tasks: list, settings: dict) -> Executed:
    """Every phase that runs on the executor, in order: the cases (through the task store), the
    run-level claims, the counterexample search, Holm over all checks (:func:`decide_checks`) and
    the figures. The executor is started first (an unreachable scheduler is bad input), then
    ``out`` is created and locked: bad input creates nothing. An interrupt stops the executor
    without waiting for the tasks in flight; each finished case is already saved."""
    store = TaskStore(plan.cases_dir, "case")
    ex_cm = executor(plan.workers, plan.dask)
    ex = ex_cm.__enter__()
    try:
        out = ensure_out_dir(plan.out, lock=True)  # held until run returns: two runs cannot interleave
    except BaseException as exc:
        ex_cm.__exit__(type(exc), exc, exc.__traceback__)
        raise
    plan.cases_dir.mkdir(exist_ok=True)
    bar = _progress(len(tasks), plan.progress) if tasks else None
    exc_info: tuple = (None, None, None)
    try:
        with sigterm_as_interrupt(), progress_setting(plan.progress):
            docs, n_resumed = _run_cases(plan, tasks, settings, store, ex, bar)
            run_level = _run_level_checks(plan, out, ex)
            search_results = _search(plan, ex)
            checks = decide_checks(docs, run_level, plan.budget.alpha)
            plot_paths, left = _draw(plan, checks, out, ex) if plan.plots else (None, 0)
    except BaseException as exc:
        exc_info = (type(exc), exc, exc.__traceback__)
        raise
    finally:
        if bar is not None:
            bar.close()
        ex_cm.__exit__(*exc_info)
    return Executed(out, docs, n_resumed, checks, search_results, plot_paths, left)


def _run_cases(plan: RunPlan, tasks: list, settings: dict, store: TaskStore, ex, bar) -> tuple[dict, int]:
    """Run the case tasks through ``store`` (reusing with ``resume`` the saved results whose
    settings match), advancing ``bar`` as each is saved or resumed; ``(docs by key, n resumed)``."""

    def decode(doc: Any) -> dict:
        return _case_doc(doc, settings)

    docs, n_resumed = run_stored(
        run_case,
        tasks,
        store,
        settings,
        ex,
        resume=plan.resume,
        decode=decode,
        on_done=None if bar is None else (lambda _key: bar.update(1)),
    )
    if bar is not None:
        bar.close()  # the cases are done: the next phases have their own bars
    return docs, n_resumed


def _run_level_checks(plan: RunPlan, out: Path, ex) -> list[dict]:
    """The run-level claims of the plan, each on its own problems (Lemma 4: agents on random
    MDPs) on the same executor: through the claim's ``run_in_runner`` when it has one (its own
    tasks, saved and resumed), else one call of its ``check``."""
    run_level = []
    for cl in plan.claims:
        claim = get_claim(cl)
        if claim.level != "run":
            continue
        if claim.run_in_runner is not None:
            run_level.append(claim.run_in_runner(out, plan.budget, plan.seed, ex, plan.resume))
        else:
            result = run_claim_check(claim, None, budget=plan.budget, rng=plan.seed, executor=ex)
            run_level.append(to_jsonable(result.to_dict()))
    return run_level


def _search(plan: RunPlan, ex) -> list[dict]:
    """The counterexample search (unless switched off or the budget has no examples): one task
    per searchable claim that at least one case of the run covers (a case file naming only
    lemma1 searches only lemma1), on the same executor; results in claim order."""
    if not (plan.search and plan.budget.search_examples > 0):
        return []

    keys = search_plan([cl for cl in plan.claims if get_claim(cl).searchable and any(c.covers(cl) for c in plan.cases)])
    found = dict(
        track(
            run_tasks(_search_task, [(key, (*key, plan.budget, plan.seed)) for key in keys], ex),
            total=len(keys),
            desc="search",
            unit="claim",
        )
    )
    return [found[key] for key in keys]


def decide_checks(docs: dict[str, dict], run_level: list[dict], alpha: float) -> list[dict]:
    """Every check of the run, case by case (each with its case's key and wall time) then the
    run-level ones, with Holm's correction over their ``p_fail`` at family-wise level ``alpha``."""
    checks = []
    for doc in docs.values():
        for chk in doc["checks"]:
            chk = dict(chk)
            chk["case_key"] = doc["key"]
            chk["case_wall_time_s"] = doc["wall_time_s"]
            checks.append(chk)
    checks.extend(run_level)
    return apply_holm(checks, alpha)


def _draw(plan: RunPlan, checks: list[dict], out: Path, ex) -> tuple[dict[str, dict], int]:
    """Each case's figures (those of ``plan.plot_selection``), drawn on the executor and written
    here (workers may not share this filesystem), and with ``overlay`` the figures of several cases
    drawn here from the checks; returns the figure paths by case name (a case's figures left to
    ``zeta-verify plot`` as a ``"not drawn: ..."`` entry) and how many figures were left."""

    by_case: dict[str, list[dict]] = {}
    for chk in checks:
        by_case.setdefault(chk["case_key"], []).append(chk)
    plot_paths: dict[str, dict] = {}
    left: dict[str, int] = {}
    args = [(key, (cs, plan.plot_format, plan.dpi, plan.plot_selection)) for key, cs in by_case.items()]
    for key, (figs, left[key]) in track(run_tasks(_plot_task, args, ex), total=len(by_case), desc="plots", unit="case"):
        plot_paths[key] = write_figures(figs, out / "plots", key, plan.plot_format)
        if left[key]:
            plot_paths[key]["other figures"] = "not drawn: " + on_demand_note(left[key], str(plan.out), short=True)
    plot_paths = {by_case[key][0]["case"]["name"]: plot_paths[key] for key in by_case}
    if plan.overlay is not None:  # several cases in one figure, drawn here from the checks
        plot_paths.update(write_overlays(checks, out / "plots", plan.overlay, plan.plot_format, plan.dpi))
    return plot_paths, sum(left.values())


def run_meta_of(plan: RunPlan, done: Executed, *, started: float, n_tasks: int) -> dict:
    """results.json's ``meta`` (without its ``wall_time_s``): versions, seed, command and
    executor, the budget and claims, the counts of cases run and resumed, the multiple-testing
    rule and the checks expected to fail."""

    return {
        **run_meta(seed=plan.seed, started=started, command=plan.command, workers=plan.workers, dask=plan.dask),
        "budget": asdict(plan.budget),
        "claims": list(plan.claims),
        "n_cases": len(plan.cases),
        "n_cases_run": n_tasks - done.n_resumed,
        "n_cases_resumed": done.n_resumed,
        "alpha_familywise": plan.budget.alpha,
        "multiple_testing": "Holm over the p_fail of all checks (statsmodels multipletests)",
        "mc_retry": "none: a failed Monte-Carlo check is not retried",
        # checks of built-in cases included because the bound is known to fail there (any verdict)
        "expected_failures": expected_fails(done.checks),
    }


def write_run_outputs(done: Executed, meta: dict, *, plots: bool, started: float) -> None:
    """Write results.json first (a failure while drawing or reporting must not lose it), then the
    report writers' outputs, then results.json again with the final ``wall_time_s``."""

    out, checks, search_results = done.out, done.checks, done.search
    with sigterm_as_interrupt():  # a SIGTERM here still unwinds through the atomic writers' cleanup
        meta["wall_time_s"] = time.time() - started
        atomic_write_json(out / "results.json", {"meta": meta, "checks": checks, "search": search_results})
        write_outputs(out, checks, meta, search_results, plots=plots, plot_paths=done.plot_paths)
        meta["wall_time_s"] = time.time() - started
        atomic_write_json(out / "results.json", {"meta": meta, "checks": checks, "search": search_results})
