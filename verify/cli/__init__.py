"""The ``zeta-verify`` command line.

``zeta-verify`` with no arguments runs the quick suite over the built-in cases and prints the
verdict table. Subcommands come from :data:`SUBCOMMANDS`, a small table of
``name -> (module, help)``; a module provides ``configure_parser(parser)`` and ``run(args) -> int``
and is imported only when its subcommand is used. Bad usage or input (including a ``ValueError``,
``TypeError``, ``MemoryError`` or ``OSError`` -- a size too large, a path that cannot be used --
raised by any subcommand) prints one line on stderr and exits with status 2; an interrupted run
(Ctrl-C or SIGTERM, at any point) exits with 130 and says what it kept (the module's ``INTERRUPT_HINT``:
``lemmas``, ``experiments``, ``learner`` and ``estimator`` save every finished case, task or lemma result and
take ``--resume``).
"""

from __future__ import annotations

import argparse
import gc
import importlib
import sys
from collections.abc import Sequence

from verify.reporting.text import terminal_text

__all__ = ["PROG", "SUBCOMMANDS", "UsageError", "add_out_option", "add_progress_option", "main", "nonempty"]

PROG = "zeta-verify"

#: name -> (module providing configure_parser/run, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "lemmas": ("verify.cli.lemmas", "check Lemma 1, eqs. 11-12, Lemma 2 and Lemma 3 on a table of cases"),
    "experiments": ("verify.cli.experiments", "reproduce the paper's experiments"),
    "learner": ("verify.cli.learner", "validate your own learner against the lemmas"),
    "plot": (
        "verify.cli.plot",
        "draw the figures of a finished lemmas, learner or experiments run again: several cases in one "
        "figure (--overlay)",
    ),
    "estimator": ("verify.cli.estimator", "validate your own learning-progress estimator against the lemmas"),
    "calibrate": (
        "verify.cli.calibrate",
        "measure the verdict rules' rates of wrong decisions on synthetic data with a known truth",
    ),
}


class UsageError(Exception):
    """Bad command-line usage (exit status 2)."""


def nonempty(option: str):
    """An argparse ``type=`` refusing an empty (or blank) value of ``option``."""

    def convert(value: str) -> str:
        if not value.strip():
            raise argparse.ArgumentTypeError(f"{option}={value!r} must not be empty")
        return value

    convert.__name__ = option.lstrip("-")
    return convert


def add_out_option(parser: argparse.ArgumentParser, default: str) -> None:
    """The ``--out DIR`` option of a subcommand: each has its own default folder, stated in --help."""
    parser.add_argument(
        "--out", type=nonempty("--out"), default=default, metavar="DIR", help=f"output folder (default ./{default})"
    )


def add_progress_option(parser: argparse.ArgumentParser) -> None:
    """The ``--progress / --no-progress`` option of a subcommand (default: auto)."""
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bars on stderr for every phase longer than a second (default: when stderr is a "
        "terminal and CI is not set)",
    )


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, no usage dump
        raise UsageError(message)


def _build(argv: list[str]) -> tuple[argparse.ArgumentParser, dict]:
    parser = _Parser(prog=PROG, description="Empirical verification of Lopes et al. (NIPS 2012), Section 3.")
    from zeta_theory import __version__  # lazy: `import verify.cli` stays free of numpy and scipy

    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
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
    """Entry point of the ``zeta-verify`` console script and ``python -m verify`` (``argv`` None:
    the program's own arguments, and the process ends with the command)."""
    program = argv is None
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help", "--version")):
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
        from verify.running.execution import sigterm_as_interrupt  # lazy: after parsing; --help stays light
        from verify.running.progress import progress_setting  # lazy: after parsing; --help stays light

        # SIGTERM anywhere in the run (also while writing outputs) is Ctrl-C; --progress/--no-progress
        with sigterm_as_interrupt(), progress_setting(getattr(args, "progress", None)):
            status = int(modules[args.command].run(args) or 0)
        if program:
            # the run is over and its outputs written: the interpreter's exit need not search the
            # objects it made for cycles (0.1-0.3 s of CPU after a run, for nothing)
            gc.freeze()
        return status
    except UsageError as exc:
        print(f"{PROG}: error: {terminal_text(exc, newlines=False)}", file=sys.stderr)
        return 2
    except (ValueError, TypeError) as exc:
        msg = terminal_text(" ".join(str(exc).split()), newlines=False)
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
    except KeyboardInterrupt as exc:
        hint = next((getattr(m, "INTERRUPT_HINT", None) for m in modules.values()), None)
        kept = f"; {exc}" if hasattr(exc, "kept") else ""  # a TasksInterrupted says what it kept
        print(f"{PROG}: interrupted{kept}" + (f"; {hint}" if hint else ""), file=sys.stderr)
        return 130
