"""The ``zeta-verify`` command line.

``zeta-verify`` with no arguments runs the quick suite over the built-in cases and prints the
verdict table. Subcommands come from :data:`SUBCOMMANDS`, a small table of
``name -> (module, help)``; a module provides ``configure_parser(parser)`` and ``run(args) -> int``
and is imported only when its subcommand is used. Bad usage or input (including a ``ValueError``,
``TypeError``, ``MemoryError`` or ``OSError`` -- a size too large, a path that cannot be used --
raised by any subcommand) prints one line on stderr and exits with status 2; an interrupted run
(Ctrl-C or SIGTERM, at any point) exits with 130 and says what it kept (the module's ``INTERRUPT_HINT``:
``lemmas`` and ``experiments`` save every finished case or task and take ``--resume``).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

__all__ = ["SUBCOMMANDS", "configure_parser", "main", "run"]

PROG = "zeta-verify"

#: what an interrupted ``lemmas`` run keeps (a subcommand's module may define its own)
INTERRUPT_HINT = "finished cases are saved, rerun with --resume"

#: name -> (module providing configure_parser/run, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "lemmas": ("verify.cli", "check Lemma 1, eqs. 11-12, Lemma 2 and Lemma 3 on a table of cases"),
    "experiments": ("verify.experiments_cli", "reproduce the paper's experiments"),
    "learner": ("verify.learner_cli", "validate your own learner against the lemmas"),
}


class UsageError(Exception):
    """Bad command-line usage (exit status 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, no usage dump
        raise UsageError(message)


def configure_parser(parser: argparse.ArgumentParser) -> None:
    """Options of ``zeta-verify lemmas``."""
    from .cases import ALL_CLAIMS, BUDGETS, CLAIMS

    parser.add_argument(
        "--claim",
        action="append",
        metavar="NAME",
        dest="claims",
        help=f"claim to check (repeatable; default {', '.join(CLAIMS)}; "
        f"also: {', '.join(c for c in ALL_CLAIMS if c not in CLAIMS)})",
    )
    parser.add_argument("--cases", metavar="FILE.toml", help="TOML file of [[case]] tables (default: built-in table)")
    parser.add_argument(
        "--budget",
        default="quick",
        metavar="|".join(BUDGETS),
        help="effort: quick (<= 60 s on 2 cores), standard (<= 10 min), full (cluster)",
    )
    parser.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    parser.add_argument("--out", default="zeta-report", metavar="DIR", help="output folder (default ./zeta-report)")
    parser.add_argument("--workers", type=int, default=None, metavar="N", help="worker processes")
    parser.add_argument(
        "--dask",
        default=None,
        metavar="ADDRESS|local",
        help="run on dask.distributed: 'local' starts a LocalCluster, else a scheduler address",
    )
    parser.add_argument("--resume", action="store_true", help="skip cases already finished in --out")
    parser.add_argument("--no-search", action="store_true", help="skip the hypothesis counterexample search")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar on stderr (default: when stderr is a terminal)",
    )


def run(args: argparse.Namespace) -> int:
    """Run ``zeta-verify lemmas``; prints the verdict table."""
    from .cases import ALL_CLAIMS as CLAIMS
    from .cases import builtin_cases, get_budget, load_cases
    from .runner import run as run_cases

    claims = args.claims
    if claims:
        for c in claims:
            if c not in CLAIMS:
                raise ValueError(f"--claim {c!r} is unknown; known claims are {', '.join(CLAIMS)}")
    budget = get_budget(args.budget)
    if args.seed is not None and args.seed < 0:
        raise ValueError(f"--seed {args.seed} must be >= 0")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers {args.workers} must be >= 1")
    cases = load_cases(args.cases) if args.cases else builtin_cases()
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
        command=" ".join([PROG, *getattr(args, "argv", [])]),
    )
    print(summary.verdict_table())
    print(f"wall time {summary.meta['wall_time_s']:.1f} s; report: {summary.out / 'report.md'}")
    return 0


def _build(argv: list[str]) -> tuple[argparse.ArgumentParser, dict]:
    parser = _Parser(prog=PROG, description="Empirical verification of Lopes et al. (NIPS 2012), Section 3.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    modules = {}
    chosen = argv[0] if argv and not argv[0].startswith("-") else None
    for name, (modname, help_) in SUBCOMMANDS.items():
        sp = sub.add_parser(name, help=help_, description=help_)
        if name == chosen:
            try:
                mod = importlib.import_module(modname)
            except ImportError as exc:
                if exc.name != modname:
                    raise
                raise UsageError(
                    f"subcommand {name!r} is not available in this installation (no module {modname})"
                ) from None
            mod.configure_parser(sp)
            modules[name] = mod
    return parser, modules


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``zeta-verify`` console script and ``python -m verify``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help")):
        argv = ["lemmas", *argv]  # options without a command are options of the default, lemmas
    modules: dict = {}
    try:
        parser, modules = _build(argv)
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # --help
            return int(exc.code or 0)
        if args.command is None:
            raise UsageError(f"choose a command: {', '.join(SUBCOMMANDS)}")
        args.argv = argv
        from .execution import sigterm_as_interrupt

        with sigterm_as_interrupt():  # SIGTERM anywhere in the run (also while writing outputs) is Ctrl-C
            return int(modules[args.command].run(args) or 0)
    except UsageError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, TypeError) as exc:
        msg = " ".join(str(exc).split())
        print(f"{PROG}: error: {msg}", file=sys.stderr)
        return 2
    except MemoryError as exc:
        why = f" ({type(exc).__name__}: {' '.join(str(exc).split())})" if str(exc) else ""
        print(
            f"{PROG}: error: not enough memory for this run: a size (--steps, --runs, a case's n) is too large{why}",
            file=sys.stderr,
        )
        return 2
    except OSError as exc:
        if not getattr(exc, "filename", None):
            raise  # not about a path (a lost connection, a failing task): a real error, with its traceback
        print(f"{PROG}: error: cannot use the path {exc.filename!r}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        hint = next((getattr(m, "INTERRUPT_HINT", None) for m in modules.values()), None)
        print(f"{PROG}: interrupted" + (f"; {hint}" if hint else ""), file=sys.stderr)
        return 130
