"""``zeta-verify calibrate``: the measured error rates of the verdict rules (:mod:`verify.calibration`).

Pipeline: parse the options, plan (the families and the number of sets), run (every family's data
sets, on ``--workers`` processes: the same numbers with any number), decide (each family's status
against its nominal level), report (the table on the terminal, ``calibration.md`` and
``calibration.json`` in ``--out``), draw (``calibration.png``). Exit status: 0 when every family is
at or below its nominal error rate (within noise: :mod:`verify.calibration`'s rule), 1 when some family
is above it, 2 for bad input.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path

from verify.calibration import CALIBRATION_SETS, calibrate, calibration_families, sets_for, table_markdown, table_text
from verify.claims.registry import all_claims
from verify.cli import add_out_option, add_progress_option
from verify.cli.lemmas import import_claims_module
from verify.figures.calibration import calibration_figure
from verify.running.store import atomic_write_bytes

__all__ = ["INTERRUPT_HINT", "Plan", "configure_parser", "decide", "draw", "plan", "report", "run"]

#: what an interrupted ``calibrate`` run keeps
INTERRUPT_HINT = "nothing is saved before the end: rerun it"


def configure_parser(parser: argparse.ArgumentParser) -> None:
    """Options of ``zeta-verify calibrate``."""

    sets = ", ".join(f"{k} {v}" for k, v in CALIBRATION_SETS.items())
    parser.add_argument(
        "--claim",
        action="append",
        metavar="NAME",
        dest="claims",
        help="claim whose families to run (repeatable; default all)",
    )
    parser.add_argument(
        "--import",
        action="append",
        metavar="MODULE",
        dest="imports",
        default=[],
        help="import MODULE first (repeatable)",
    )
    parser.add_argument(
        "--budget", default="quick", metavar="quick|standard|full", help=f"data sets per family: {sets}"
    )
    parser.add_argument("--sets", type=int, default=None, metavar="N", help="data sets per family (overrides --budget)")
    parser.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    parser.add_argument("--workers", type=int, default=None, metavar="N", help="worker processes (same numbers)")
    parser.add_argument("--no-plots", action="store_true", help="skip the figure")
    add_out_option(parser, "zeta-calibration")
    add_progress_option(parser)


@dataclass(frozen=True)
class Plan:
    """What a ``calibrate`` run does, its options checked."""

    claims: tuple[str, ...] | None
    imports: tuple[str, ...]
    sets: int
    budget: str
    seed: int
    workers: int | None
    out: Path
    plots: bool
    progress: bool | None


def plan(args: argparse.Namespace) -> Plan:
    """The options checked (ValueError naming the option): the families' claims known and with
    families, the sets, seed and workers whole numbers."""

    for module in args.imports:
        import_claims_module(module)
    if args.seed < 0:
        raise ValueError(f"--seed {args.seed} must be >= 0")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers {args.workers} must be >= 1")
    if args.sets is not None and args.sets < 1:
        raise ValueError(f"--sets {args.sets} must be >= 1")
    try:
        n = sets_for(args.budget, args.sets)
    except ValueError:
        raise ValueError(f"--budget {args.budget!r} must be quick, standard or full") from None
    claims = tuple(args.claims) if args.claims else None
    if claims:
        known = [c.name for c in all_claims() if c.calibration is not None]
        for c in claims:
            if c not in known:
                raise ValueError(
                    f"--claim {c!r} has no calibration families; claims with families are {', '.join(known)}"
                )
    if not calibration_families(claims):
        raise ValueError("no registered claim has calibration families")
    return Plan(
        claims,
        tuple(args.imports),
        n,
        args.budget,
        args.seed,
        args.workers,
        Path(args.out),
        not args.no_plots,
        args.progress,
    )


def decide(doc: dict) -> int:
    """The exit status of a calibration (as plain data): 0 when every family is calibrated, else 1."""
    return 0 if doc["calibrated"] else 1


def report(doc: dict, p: Plan) -> None:
    """The table on the terminal; ``calibration.md`` and ``calibration.json`` in ``--out``."""

    p.out.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(p.out / "calibration.json", json.dumps(doc, indent=1, allow_nan=True).encode())
    md = [
        "# Calibration of the verdict rules",
        "",
        f"{doc['sets']} synthetic data sets per family, seed {doc['seed']}; wrong decisions with exact "
        f"(Clopper-Pearson) {100 * doc['ci_level']:g}% intervals against the nominal level.",
        "",
        table_markdown(doc),
        "",
        "calibrated: " + ("yes" if doc["calibrated"] else "no"),
        "",
    ]
    if p.plots:
        md.insert(-2, "![calibration](calibration.png)\n")
    atomic_write_bytes(p.out / "calibration.md", "\n".join(md).encode())
    print(table_text(doc))


def draw(doc: dict, p: Plan) -> None:
    """``calibration.png`` in ``--out`` (unless ``--no-plots``)."""
    if not p.plots:
        return

    atomic_write_bytes(p.out / "calibration.png", calibration_figure(doc))


def run(args: argparse.Namespace) -> int:
    """Run ``zeta-verify calibrate``: parse, plan, run, decide, report, draw."""

    p = plan(args)
    result = calibrate(p.claims, sets=p.sets, seed=p.seed, workers=p.workers, imports=p.imports, progress=p.progress)
    doc = result.to_dict()
    doc["meta"]["budget"] = None if args.sets is not None else p.budget
    status = decide(doc)
    report(doc, p)
    draw(doc, p)
    print(f"results: {p.out / 'calibration.md'}")
    return status
