"""``zeta-verify lemmas``: the lemma checks over a table of cases (the default command)."""

from __future__ import annotations

import argparse
import importlib
import os
import sys

import verify.cases
from verify.cases import BUDGETS, expected_failure, get_budget, load_cases
from verify.claims.guard import user_code, user_code_error
from verify.claims.registry import claim_names
from verify.cli import add_out_option, add_progress_option, nonempty
from verify.reporting.plots import check_overlay, check_plot_options
from verify.reporting.report import search_text
from verify.running.plot_selection import on_demand_note
from verify.running.runner import run as run_cases

__all__ = ["INTERRUPT_HINT", "configure_parser", "import_claims_module", "run", "strict_problems"]

#: what an interrupted ``lemmas`` run keeps
INTERRUPT_HINT = "finished cases are saved, rerun with --resume"


def configure_parser(parser: argparse.ArgumentParser) -> None:
    """Options of ``zeta-verify lemmas``."""

    default = claim_names(level=("case", "run"), default=True)
    other = claim_names(level=("case", "run"), default=False)

    parser.add_argument(
        "--claim",
        action="append",
        metavar="NAME",
        dest="claims",
        help=f"claim to check (repeatable; default {', '.join(default)}; also: {', '.join(other) or 'none'}; "
        "claims registered by an --import module too)",
    )
    parser.add_argument(
        "--import",
        action="append",
        metavar="MODULE",
        dest="imports",
        default=[],
        help="import MODULE first (repeatable): a module that registers claims with "
        "verify.claims.registry.register_claim",
    )
    parser.add_argument("--cases", metavar="FILE.toml", help="TOML file of [[case]] tables (default: built-in table)")
    parser.add_argument(
        "--budget",
        default="quick",
        metavar="|".join(BUDGETS),
        help="effort: quick (<= 60 s on 2 cores), standard (<= 10 min), full (cluster)",
    )
    parser.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    add_out_option(parser, "zeta-report")
    parser.add_argument("--workers", type=int, default=None, metavar="N", help="worker processes")
    parser.add_argument(
        "--dask",
        type=nonempty("--dask"),
        default=None,
        metavar="ADDRESS|local",
        help="run on dask.distributed: 'local' starts a LocalCluster, else a scheduler address",
    )
    parser.add_argument("--resume", action="store_true", help="skip cases already finished in --out")
    parser.add_argument("--no-search", action="store_true", help="skip the hypothesis counterexample search")
    parser.add_argument("--no-plots", action="store_true", help="skip the plots")
    parser.add_argument(
        "--all-plots",
        action="store_true",
        help="draw every figure (default: only the figures of the checks that fail or are inconclusive, "
        "a built-in case's expected failures aside; zeta-verify plot RUN_DIR draws the others later)",
    )
    parser.add_argument(
        "--format",
        dest="plot_format",
        default="png",
        metavar="png|pdf|svg",
        help="file format of the plots (default png; the extension follows)",
    )
    parser.add_argument(
        "--dpi", type=int, default=150, metavar="N", help="resolution of the plots, 50 to 600 (default 150)"
    )
    parser.add_argument(
        "--overlay",
        default=None,
        metavar="prior|k|p|case",
        help="also draw several cases in one convergence figure (plots/overlay-FIELD-I.*): the Lemma 1 "
        "cases that differ only in FIELD (case: all of them), each with its predicted k*C1/n^2 as a pale line; "
        "zeta-verify plot draws them from a finished run",
    )
    parser.add_argument(
        "--strict",
        action="store_true",
        help="exit with status 1 when a check fails (other than a built-in case's expected failure) or is "
        "inconclusive, and list them (a CI gate)",
    )
    add_progress_option(parser)


def strict_problems(checks: list[dict]) -> list[str]:
    """The checks of a finished run that ``--strict`` counts against it, one line each: a ``fails``
    that is not an expected failure of a built-in case (:func:`verify.cases.expected_failure`), and
    an ``inconclusive`` (not decided)."""
    out = []
    for c in checks:
        raw = c.get("case")
        case: dict = raw if isinstance(raw, dict) else {}
        where = f"{c.get('claim')} on {case.get('name', '?')}"
        if c.get("verdict") == "fails" and expected_failure(case, c.get("claim", "")) is None:
            out.append(f"{where}: fails")
        elif c.get("verdict") == "inconclusive":
            reason = (c.get("details") or {}).get("reason")
            out.append(f"{where}: inconclusive" + (f" ({reason})" if isinstance(reason, str) else ""))
    return out


def import_claims_module(module: str) -> None:
    """Import ``module`` (from the current directory too), which registers claims; ValueError
    naming it when it cannot be imported or its code raises anything (``SystemExit`` included:
    the user-code boundary, :mod:`verify.claims.guard`)."""
    if not isinstance(module, str) or not module.strip():
        raise ValueError(f"--import {module!r} must name a module")
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    try:
        with user_code():
            importlib.import_module(module)
    except ImportError as exc:
        raise ValueError(f"--import {module!r}: cannot import it ({' '.join(str(exc).split())})") from None
    except Exception as exc:
        raise user_code_error(f"--import {module!r}: importing it", exc) from None


def run(args: argparse.Namespace) -> int:
    """Run ``zeta-verify lemmas``; prints the verdict table."""

    for module in args.imports:
        import_claims_module(module)
    claims = args.claims
    if claims:
        known = claim_names(level=("case", "run"))
        for c in claims:
            if c not in known:
                raise ValueError(f"--claim {c!r} is unknown; known claims are {', '.join(known)}")
    budget = get_budget(args.budget)
    if args.seed is not None and args.seed < 0:
        raise ValueError(f"--seed {args.seed} must be >= 0")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers {args.workers} must be >= 1")

    plot_format, dpi = check_plot_options(args.plot_format, args.dpi, names=("--format", "--dpi"))
    if args.overlay is not None:
        check_overlay(args.overlay, "--overlay")
        if args.no_plots:
            raise ValueError(f"--overlay {args.overlay} draws plots: it cannot go with --no-plots")
    if args.all_plots and args.no_plots:
        raise ValueError("--all-plots draws every plot: it cannot go with --no-plots")
    cases = load_cases(args.cases) if args.cases else verify.cases.builtin_cases()  # read at run time: replaceable
    summary = run_cases(
        cases,
        claims=claims,
        budget=budget,
        seed=args.seed,
        out=args.out,
        workers=args.workers,
        dask=args.dask,
        resume=args.resume,
        progress=args.progress,
        search=not args.no_search,
        plots=not args.no_plots,
        plot_format=plot_format,
        dpi=dpi,
        overlay=args.overlay,
        command=" ".join(["zeta-verify", *getattr(args, "argv", [])]),
        plot_selection="all" if args.all_plots else "attention",
    )
    print(summary.verdict_table())
    if summary.search:
        print(search_text(summary.search))
    if summary.figures_left:
        print(on_demand_note(summary.figures_left, args.out))
    print(f"wall time {summary.meta['wall_time_s']:.1f} s; report: {summary.out / 'report.md'}")
    if getattr(args, "strict", False):
        problems = strict_problems(summary.checks)
        if problems:
            print(f"--strict: {len(problems)} checks failed or were not decided:")
            for line in problems:
                print(f"  - {line}")
            return 1
    return 0
