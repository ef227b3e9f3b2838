"""``zeta-verify learner MODULE:OBJECT``: put your own learner through :func:`~verify.check_learner`.

``MODULE:OBJECT`` names a learner instance or a class with a no-argument constructor (``OBJECT`` may
be a dotted attribute path), importable from the current directory (it is put first on
``sys.path``). The outputs are those of ``zeta-verify lemmas`` (``results.json``, ``report.md``,
``verdicts.csv``, ``curves/*.csv``, ``plots/*.png``, written by the same report and plot writers),
plus ``learner_checks.csv`` and a "Learner checks" section at the top of ``report.md`` with one
line per check (contract checks included).

The raw result of every lemma check (one per case, n grid and claim) is saved under
``--out/learner/`` in the one task-file format of :class:`~verify.running.store.TaskStore` (kind
``"learner"``) as it finishes; ``--resume`` reuses each one computed with the same learner
(``repr`` without memory addresses), case, claim, budget, seed and package version, and computes
only the rest. Contract checks always rerun, and Holm runs over reused and new results together,
so a resumed run gives the statuses of an uninterrupted one.

Exit status: 0 when no check failed (skipped and expected failures do not count), 1 when any
failed (with ``--strict``, also when a lemma check was inconclusive at this budget; they are
listed; a check that does not apply to the object is not undecided), 2 for bad usage: unimportable module, missing object, an object without ``predict``, a
class that cannot be built without arguments, an unknown claim or budget, a bad case file. Errors
are one line on stderr, without a traceback (``verify.cli.main`` prints them). Without ``--strict``,
a run that decided (passed, failed or xfail) fewer than half of its lemma checks says so in one
warning line on stderr, with the most common reasons of the rest.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import inspect
import os
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from verify.cases import BUDGETS, get_budget
from verify.cli import add_out_option, add_progress_option
from verify.estimator_checks import check_estimator, estimator_checks
from verify.learner_checks import (
    LearnerCheckInterrupted,
    UserCodeExit,
    check_learner,
    decided_summary,
    learner_checks,
    learner_claim_names,
    undecided_lemma_checks,
    user_code,
)
from verify.reporting.figures import status_counts
from verify.reporting.report import md_cell, write_outputs
from verify.running.store import (
    TaskStore,
    atomic_write_json,
    atomic_write_text,
    ensure_out_dir,
    holding_out_locks,
    report_rejected,
    run_meta,
    to_jsonable,
    write_csv,
)
from zeta_theory.progress import check_estimator_object
from zeta_theory.validation import check_regular_file, safe_repr

__all__ = [
    "ESTIMATOR",
    "INTERRUPT_HINT",
    "LEARNER",
    "MAX_MODULE_BYTES",
    "LearnerPlan",
    "Subject",
    "configure_parser",
    "learner_exit_status",
    "learner_meta",
    "load_learner",
    "load_target",
    "parse_learner_plan",
    "run",
    "run_learner_checks",
    "write_learner_outputs",
]


@dataclass(frozen=True)
class Subject:
    """What a ``zeta-verify learner``-like command puts through the checks: ``learner`` (this
    module) or ``estimator`` (:mod:`verify.cli.estimator`). ``method`` is the protocol's method,
    ``example`` a target for --help; the outputs are ``<word>_checks.csv``, the results.json key
    ``<word>_checks``, meta ``<word>``, the store ``--out/<word>/``."""

    word: str
    method: str
    protocol: str
    example: str


LEARNER = Subject("learner", "predict(counts)", "the Learner protocol", "mylearners:Laplace")
ESTIMATOR = Subject("estimator", "estimate(head, tail)", "the ProgressEstimator protocol", "myestimators:TwoFold")


def configure_parser(parser: argparse.ArgumentParser, subject: Subject = LEARNER) -> None:
    """Options of ``zeta-verify learner`` (and, with ``subject=ESTIMATOR``, ``zeta-verify estimator``)."""

    parser.add_argument(
        "target",
        metavar="MODULE:OBJECT",
        help=f"{'an' if subject.word[0] in 'aeiou' else 'a'} {subject.word} instance or a class with a no-argument constructor, e.g. {subject.example}",
    )
    parser.add_argument(
        "--claim",
        action="append",
        metavar="NAME",
        dest="claims",
        help=f"claim to check (repeatable; default all): {', '.join(learner_claim_names())}",
    )
    parser.add_argument(
        "--cases", metavar="FILE.toml", help="TOML file of [[case]] tables (default: the learner cases)"
    )
    parser.add_argument("--budget", default="quick", metavar="|".join(BUDGETS), help="effort (default quick)")
    parser.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    add_out_option(parser, f"zeta-{subject.word}-report")
    add_progress_option(parser)
    parser.add_argument(
        "--xfail",
        action="append",
        default=[],
        metavar="CHECK=REASON",
        help="declare an expected failure (check name, base name or claim; any check, also one this "
        "run does not have); repeatable",
    )
    parser.add_argument(
        "--strict",
        action="store_true",
        help="count lemma checks that were not decided (inconclusive at this budget; not the ones that "
        "do not apply) as failures for the exit status, and list them",
    )
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    parser.add_argument(
        "--resume",
        action="store_true",
        help=f"reuse the lemma results saved under --out/{subject.word}/ by an earlier (or interrupted) run "
        f"with the same {subject.word} repr, cases, claims, budget and seed; compute only the rest",
    )


def load_learner(target: str, *, cwd: str | os.PathLike | None = None) -> tuple[Any, str]:
    """The learner named by ``MODULE:OBJECT`` (instance, or class built without arguments).

    Raises ValueError with a one-line message for every kind of bad target.
    """
    return load_target(target, cwd=cwd)


def load_target(target: str, *, cwd: str | os.PathLike | None = None, subject: Subject = LEARNER) -> tuple[Any, str]:
    """The object named by ``MODULE:OBJECT`` (instance, or class built without arguments), which
    must have the method of ``subject``'s protocol; ValueError with a one-line message otherwise."""
    if not isinstance(target, str) or target.count(":") != 1 or not all(target.split(":")):
        raise ValueError(f"{subject.word} target {target!r} must have the form MODULE:OBJECT (e.g. {subject.example})")

    modname, objpath = target.split(":")
    here = str(Path(cwd or os.getcwd()).resolve())
    if here not in sys.path:
        sys.path.insert(0, here)
    # the learner's own code runs below: its exceptions and SystemExit are its fault, one line each
    _check_module_file(modname)
    try:
        with user_code():
            module = importlib.import_module(modname)
    except ImportError as exc:
        raise ValueError(
            f"cannot import module {modname!r} ({type(exc).__name__}: {_one_line(exc)}); "
            "it must be importable from the current directory"
        ) from None
    except Exception as exc:  # an error (or sys.exit) while executing the module
        raise ValueError(f"importing module {modname!r} {_raised(exc)}") from None
    obj: Any = module
    for part in objpath.split("."):
        try:
            with user_code():
                obj = getattr(obj, part)
        except AttributeError:
            raise ValueError(f"module {modname!r} has no object {objpath!r}") from None
        except Exception as exc:  # a property or module __getattr__ of the user's
            raise ValueError(f"getting {objpath!r} from module {modname!r} {_raised(exc)}") from None
    label = f"{modname}:{objpath}"
    if inspect.isclass(obj):
        try:
            with user_code():
                obj = obj()
        except Exception as exc:
            raise ValueError(
                f"{label} is a class but {objpath}() failed ({_raised(exc).removeprefix('raised ')}); "
                "name an instance or a class with a no-argument constructor"
            ) from None
    try:
        with user_code():
            method = getattr(obj, subject.method.split("(")[0], None)
    except Exception as exc:
        raise ValueError(f"{label}.{subject.method.split('(')[0]} {_raised(exc)}") from None
    if not callable(method):
        raise ValueError(f"{label} = {type(obj).__name__} object has no {subject.method} method ({subject.protocol})")
    return obj, label


#: Largest learner module file imported, in bytes.
MAX_MODULE_BYTES = 10 * 1024 * 1024


def _check_module_file(modname: str) -> None:
    """The source file of ``modname``, when it is a file not yet imported, must be a regular file
    (not a FIFO or a device) of at most :data:`MAX_MODULE_BYTES`, before it is read."""

    if modname in sys.modules:
        return
    try:
        with user_code():  # a dotted name imports its parent packages
            spec = importlib.util.find_spec(modname)
    except ImportError:
        return  # said by the import itself
    except Exception as exc:
        raise ValueError(f"importing module {modname!r} {_raised(exc)}") from None
    if spec is not None and spec.has_location and spec.origin:
        check_regular_file(spec.origin, f"module {modname!r}", max_bytes=MAX_MODULE_BYTES)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _raised(exc: BaseException) -> str:

    if isinstance(exc, UserCodeExit):
        return f"raised {exc}"
    return f"raised {type(exc).__name__}: {_one_line(exc)}"


def _parse_xfail(items) -> dict[str, str]:
    out = {}
    for it in items or []:
        name, _sep, reason = it.partition("=")
        if not name:
            raise ValueError(f"--xfail {it!r} must be CHECK=REASON")
        out[name] = reason or "declared with --xfail"
    return out


def _check_dicts(statuses) -> list[dict]:
    """The verification's check records (one per lemma CheckResult) for the report writers."""

    out, seen = [], set()
    for s in statuses:
        r = s.result
        if r is None or id(r) in seen:
            continue
        seen.add(id(r))
        d = to_jsonable(r.to_dict())
        d["case_key"] = r.case.key()
        d["verdict_before_holm"] = r.details.get("verdict_before_holm", d["verdict"])
        d["holm_adjusted_p_fail"] = r.details.get("holm_adjusted_p_fail", d.get("p_fail"))
        out.append(d)
    return out


def _learner_section(
    statuses, label: str, learner_repr: str, interrupted: bool = False, subject: Subject = LEARNER
) -> str:

    counts = status_counts(statuses)
    L = [
        f"## {subject.word.capitalize()} checks",
        "",
        f"{subject.word.capitalize()} `{label}` = `{learner_repr}`: {len(statuses)} checks, {counts['passed']} passed, "
        f"**{counts['failed']} failed**, {counts['xfail']} xfail, {counts['skipped']} skipped."
        + (
            " **Interrupted**: only the lemma checks that finished are listed (Holm over those)." if interrupted else ""
        ),
        "",
        "| check | status | message |",
        "|---|---|---|",
    ]
    for s in statuses:
        msg = md_cell(s.message)
        st = f"**{s.status}**" if s.status == "failed" else s.status
        L.append(f"| `{s.check}` | {st} | {msg} |")
    L.append("")
    return "\n".join(L)


#: what an interrupted ``learner`` run keeps
INTERRUPT_HINT = (
    "an interrupt during the lemma checks writes those that finished to --out (results.json "
    "meta.interrupted = true, said in report.md) and keeps their results under --out/learner; "
    "rerun with --resume for all"
)


def run(args: argparse.Namespace, subject: Subject = LEARNER) -> int:
    """Run ``zeta-verify learner`` (``subject=ESTIMATOR``: ``zeta-verify estimator``) holding the
    lock on ``--out`` it takes (two runs cannot interleave)."""

    return holding_out_locks(_run)(args, subject)


def _run(args: argparse.Namespace, subject: Subject = LEARNER) -> int:
    """The body of :func:`run`; prints one line per check and a summary.

    The steps: :func:`parse_learner_plan` (arguments -> :class:`LearnerPlan`, nothing written on
    bad input), :func:`run_learner_checks` (the task store under ``--out/<word>/``),
    :func:`learner_meta`, :func:`write_learner_outputs` and :func:`learner_exit_status`.
    """

    t0 = time.time()
    plan = parse_learner_plan(args, subject)
    statuses, interrupted, out = run_learner_checks(plan)
    checks = _check_dicts(statuses)
    learner_repr = safe_repr(plan.learner)
    if "; repr raised " in learner_repr:  # the learner's fault, said once; the run is reported as usual
        print(f"warning: {plan.label}: {learner_repr.strip('<>')}; reported under its class name", file=sys.stderr)
    meta = learner_meta(plan, statuses, checks, learner_repr, interrupted=interrupted, started=t0)
    report = write_learner_outputs(plan, out, statuses, checks, meta, learner_repr, interrupted=interrupted, started=t0)
    return learner_exit_status(plan, statuses, meta, report, interrupted=interrupted)


@dataclass(frozen=True)
class LearnerPlan:
    """A validated ``zeta-verify learner`` (or ``estimator``) run, the output of
    :func:`parse_learner_plan`: the subject and the object put through its checks (with its
    ``MODULE:OBJECT`` label), the budget, seed, claims, cases file and declared expected failures,
    the output folder and the switches."""

    subject: Subject
    learner: Any
    label: str
    budget: Any
    seed: int | None
    claims: list[str] | None
    cases: str | None
    expected: dict[str, str]
    out: str
    resume: bool
    strict: bool
    no_plots: bool
    command: str


def _subject_checks(subject: Subject) -> tuple[Callable[..., Any], Callable[..., Any]]:
    """``(check, build)`` of ``subject``: the function that runs its checks and the one that
    builds (and so validates) the list of checks without running them."""

    check: Callable[..., Any] = check_learner
    build: Callable[..., Any] = learner_checks
    if subject.word == "estimator":
        check, build = check_estimator, estimator_checks
    return check, build


def _check_target_object(obj: Any, label: str, subject: Subject) -> None:
    """The loaded object's own checks (an estimator's ``learner`` and ``loss`` of the right type),
    made before anything is written; ValueError naming the target otherwise."""

    if subject.word != "estimator":
        return
    try:
        check_estimator_object(obj, label)
    except TypeError as exc:
        raise ValueError(str(exc)) from None


def parse_learner_plan(args: argparse.Namespace, subject: Subject = LEARNER) -> LearnerPlan:
    """The command line's arguments checked and turned into a :class:`LearnerPlan`: the target
    loaded, the budget, seed and ``--xfail`` items parsed, the claims and cases validated by
    building the checks. Bad input raises ValueError with a one-line message; nothing is written."""

    learner, label = load_target(args.target, subject=subject)
    _check_target_object(learner, label, subject)
    budget = get_budget(args.budget)
    if args.seed is not None and args.seed < 0:
        raise ValueError(f"--seed {args.seed} must be >= 0")
    expected = _parse_xfail(getattr(args, "xfail", []))
    cases = args.cases if args.cases else None
    # claims and cases are validated first (bad ones write nothing), then --out, then the checks run
    _check, build = _subject_checks(subject)
    build(learner, claims=args.claims, cases=cases, budget=budget)
    return LearnerPlan(
        subject=subject,
        learner=learner,
        label=label,
        budget=budget,
        seed=args.seed,
        claims=args.claims,
        cases=cases,
        expected=expected,
        out=args.out,
        resume=bool(getattr(args, "resume", False)),
        strict=bool(getattr(args, "strict", False)),
        no_plots=bool(args.no_plots),
        command=" ".join(["zeta-verify", *getattr(args, "argv", ["learner", args.target])]),
    )


def run_learner_checks(plan: LearnerPlan) -> tuple[list, bool, Path]:
    """Create (and lock) ``--out`` and run the plan's checks through the task store under
    ``--out/<word>/`` (with ``--resume``, reusing the saved lemma results whose settings match).
    Returns ``(statuses, interrupted, out)``: an interrupt during the lemma checks gives the
    statuses of those that finished and ``interrupted=True``."""

    word = plan.subject.word
    out = ensure_out_dir(plan.out, lock=True)  # held until run returns: two runs cannot interleave
    store = TaskStore(out / word, word)
    try:
        check, _build = _subject_checks(plan.subject)
        statuses = check(
            plan.learner,
            claims=plan.claims,
            cases=plan.cases,
            budget=plan.budget,
            rng=plan.seed,
            on_fail=None,
            expected_failures=plan.expected,
            store=store,
            resume=plan.resume,
        )
        interrupted = False
    except LearnerCheckInterrupted as exc:  # write what finished, then exit as interrupted
        statuses, interrupted = exc.statuses, True
    report_rejected([store])  # saved results a resume did not trust, one line each
    return statuses, interrupted, out


def learner_meta(
    plan: LearnerPlan, statuses: list, checks: list[dict], learner_repr: str, *, interrupted: bool, started: float
) -> dict:
    """results.json's ``meta`` (without its ``wall_time_s``): versions and command, budget and
    claims, the subject, the counts of cases and lemma results run and resumed, the multiple
    testing rule and the run's switches."""

    n_cases = len({c["case"]["name"] for c in checks})
    # a result (or a case) is resumed when it (every lemma result of the case) came from the store
    lemma = [s for s in statuses if s.result is not None]
    by_case: dict[str, bool] = {}
    for s in lemma:
        by_case[s.result.case.name] = by_case.get(s.result.case.name, True) and s.resumed
    n_cases_resumed = sum(by_case.values())
    return {
        **run_meta(seed=plan.seed, started=started, command=plan.command),
        "budget": asdict(plan.budget),
        "claims": list(plan.claims) if plan.claims else None,
        plan.subject.word: {"target": plan.label, "repr": learner_repr},
        "n_cases": n_cases,
        "n_cases_run": n_cases - n_cases_resumed,
        "n_cases_resumed": n_cases_resumed,
        "n_results": len({id(s.result) for s in lemma}),
        "n_results_resumed": len({id(s.result) for s in lemma if s.resumed}),
        "alpha_familywise": plan.budget.alpha,
        "multiple_testing": "Holm over the p_fail of all lemma checks (statsmodels multipletests)",
        "mc_retry": "none: a failed Monte-Carlo check is not retried",
        "interrupted": interrupted,
        "strict": plan.strict,
    }


def write_learner_outputs(
    plan: LearnerPlan,
    out: Path,
    statuses: list,
    checks: list[dict],
    meta: dict,
    learner_repr: str,
    *,
    interrupted: bool,
    started: float,
) -> Path:
    """Write ``<word>_checks.csv``, the lemma outputs of the report writers (report.md,
    verdicts.csv, curves, plots unless ``--no-plots`` or interrupted) with the checks section at
    the top of report.md, then results.json, setting ``meta["wall_time_s"]`` (seconds since
    ``started``). Returns report.md's path."""

    word = plan.subject.word
    rows = [s.to_dict() for s in statuses]
    write_csv(out / f"{word}_checks.csv", rows)
    report = out / "report.md"
    body = "# zeta-verify report\n\n"  # never the report of an earlier run in the same --out
    if checks:
        meta["wall_time_s"] = time.time() - started
        write_outputs(out, checks, meta, [], plots=not (plan.no_plots or interrupted))  # an interrupt exits fast
        body = report.read_text()
    title, _, rest = body.partition("\n")
    section = _learner_section(statuses, plan.label, learner_repr, interrupted, plan.subject)
    atomic_write_text(report, title + "\n\n" + section + rest)
    meta["wall_time_s"] = time.time() - started
    atomic_write_json(
        out / "results.json",
        to_jsonable({"meta": meta, f"{word}_checks": rows, "checks": checks, "search": []}),
    )
    return report


def learner_exit_status(plan: LearnerPlan, statuses: list, meta: dict, report: Path, *, interrupted: bool) -> int:
    """Print one line per check and the summary; return the exit status (1 when a check failed,
    with ``--strict`` also when a lemma check was not decided; else 0), or raise
    KeyboardInterrupt when the run was interrupted (after its outputs were written)."""

    label = plan.label
    for s in statuses:
        print(f"[{s.status.upper():7}] {s.message}")
    counts = status_counts(statuses)
    print(
        f"{label}: {len(statuses)} checks{' (interrupted: only those that finished)' if interrupted else ''}: "
        f"{counts['passed']} passed, {counts['failed']} failed, "
        f"{counts['xfail']} xfail, {counts['skipped']} skipped; wall time {meta['wall_time_s']:.1f} s; "
        f"report: {report}"
    )
    if interrupted:
        raise KeyboardInterrupt
    undecided = undecided_lemma_checks(statuses)
    if plan.strict:
        if undecided:
            print(f"--strict: {len(undecided)} lemma checks not decided count as failures:")
            for s in undecided:
                print(f"  - {s.check}: {s.reason or s.message}")
        return 1 if counts["failed"] or undecided else 0
    decided, total, line = decided_summary(statuses, label)
    if total and 2 * decided < total:
        print(f"warning: {line}; --strict makes them failures", file=sys.stderr)
    return 1 if counts["failed"] else 0
