"""``zeta-verify plot``: draw the figures of a finished ``zeta-verify lemmas`` (or ``learner``) run again, from its
``results.json``, without rerunning a check: several cases in one convergence figure
(``--overlay prior|k|p|case``, with the predicted ``k C1 / n^2`` of each case) and, with
``--per-case`` or without ``--overlay``, every per-case figure, in any ``--format`` and ``--dpi``.

The folder of a ``zeta-verify experiments`` run works too: Figure 1's panels and the final errors are
drawn again from its ``results.json`` and the per-run curves of its ``tasks/`` (bootstrap bands, as
the run drew them; without ``tasks/``, normal intervals from the stored standard errors), in
``--format`` at ``--dpi`` (the grid-world figure needs the instance: rerun ``experiments`` for it).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from verify.claims.experiment_specs import FIGURES, get_experiment
from verify.claims.experiments import TOLERANCE_FRACTIONS
from verify.cli import add_progress_option, nonempty
from verify.reporting.experiment_plots import plot_final_errors, plot_panels
from verify.reporting.plots import (
    DEFAULT_DPI,
    DPI_RANGE,
    OVERLAY_FIELDS,
    check_overlay,
    check_plot_options,
    render_case,
    write_figures,
    write_overlays,
)
from verify.reporting.text import terminal_text
from verify.running.progress import track
from verify.running.store import read_input_file

__all__ = ["MAX_RESULTS_BYTES", "configure_parser", "run", "safe_file_stem"]

#: Largest results.json read, in bytes.
MAX_RESULTS_BYTES = 1024 * 1024 * 1024


def safe_file_stem(key: object) -> str:
    """A figure file name's stem from a case key read from results.json: letters, digits and
    ``-_.`` kept (a key the runner wrote is already so, and is unchanged), anything else -- ``/``,
    a drive, a control character -- as ``_``; never empty, ``.`` or ``..``, at most 100 characters.
    So no file name built from the data can leave the output folder."""
    stem = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in str(key))[:100]
    return stem if stem.strip(".") else "case" + stem.replace(".", "_")


def configure_parser(parser: argparse.ArgumentParser) -> None:
    """Options of ``zeta-verify plot``."""

    parser.add_argument(
        "run_dir",
        metavar="RUN_DIR",
        help="folder of a zeta-verify lemmas, learner or experiments run (holds results.json)",
    )
    parser.add_argument(
        "--overlay",
        action="append",
        default=[],
        metavar="|".join(OVERLAY_FIELDS),
        help="one convergence figure per group of Lemma 1 cases that differ only in this field (case: all "
        "Lemma 1 cases in one figure), each case with its predicted k*C1/n^2 as a pale line (repeatable)",
    )
    parser.add_argument(
        "--per-case", action="store_true", help="also redraw every per-case figure (the default without --overlay)"
    )
    parser.add_argument(
        "--out", type=nonempty("--out"), default=None, metavar="DIR", help="output folder (default RUN_DIR/plots)"
    )
    parser.add_argument("--format", dest="plot_format", default="png", metavar="png|pdf|svg", help="default png")
    parser.add_argument(
        "--dpi",
        type=int,
        default=DEFAULT_DPI,
        metavar="N",
        help=f"resolution, {DPI_RANGE[0]} to {DPI_RANGE[1]} (default {DEFAULT_DPI})",
    )
    add_progress_option(parser)


def run(args: argparse.Namespace) -> int:
    """Draw the figures; prints one line per file written."""

    plot_format, dpi = check_plot_options(args.plot_format, args.dpi, names=("--format", "--dpi"))
    fields = [check_overlay(f, "--overlay") for f in args.overlay]
    run_dir = Path(args.run_dir)
    results = run_dir / "results.json"
    if not results.is_file():
        raise ValueError(
            f"RUN_DIR {args.run_dir!r} holds no results.json (give the --out folder of a lemmas or learner run)"
        )
    data = read_input_file(results, "results.json", max_bytes=MAX_RESULTS_BYTES)
    try:
        doc = json.loads(data.decode("utf-8"))
        if isinstance(doc, dict) and "experiments" in doc and "checks" not in doc:
            return _redraw_experiments(run_dir, doc, Path(args.out) if args.out else run_dir, plot_format, dpi)
        checks = doc["checks"]
        if not isinstance(checks, list) or not all(isinstance(c, dict) and "claim" in c for c in checks):
            raise TypeError
    except RecursionError:
        raise ValueError(f"{str(results)!r} is nested too deeply to be the results.json of a run") from None
    except (ValueError, KeyError, TypeError):
        raise ValueError(f"{str(results)!r} is not the results.json of a zeta-verify lemmas or learner run") from None
    checks = [c for c in checks if isinstance(c.get("case"), dict) and isinstance(c.get("details"), dict)]
    out = Path(args.out) if args.out else run_dir / "plots"
    written: dict[str, dict[str, str]] = {}
    if args.per_case or not fields:
        by_case: dict[str, list[dict]] = {}
        for chk in checks:
            by_case.setdefault(safe_file_stem(chk.get("case_key") or chk["case"]["name"]), []).append(chk)
        for key, cs in track(list(by_case.items()), desc="plots", unit="case"):
            written[cs[0]["case"]["name"]] = write_figures(render_case(cs, plot_format, dpi), out, key, plot_format)
    for field in fields:
        written.update(write_overlays(checks, out, field, plot_format, dpi))
    for name, kinds in written.items():
        for kind, path in kinds.items():
            print(terminal_text(f"{name} / {kind}: {path}", newlines=False))
    return 0


def _experiment_runs(run_dir: Path, e: str, agents) -> dict[str, dict] | None:
    """The per-run curves of experiment ``e`` from ``run_dir/tasks`` (None when a task is missing)."""
    from verify.cli.experiments import _decode_task  # lazy: that module loads the agents and their engine

    out = {}
    for name in agents:
        try:
            data = read_input_file(run_dir / "tasks" / f"{e}-{name}.json", "task file", max_bytes=MAX_RESULTS_BYTES)
        except FileNotFoundError:
            return None
        res = _decode_task(json.loads(data.decode("utf-8")).get("result"))
        if res is None:
            return None
        out[name] = res
    return out


def _redraw_experiments(run_dir: Path, doc: dict, out: Path, plot_format: str, dpi: int) -> int:
    """Figure 1's panels and the final errors of an ``experiments`` run, from its results.json and
    tasks/; prints one line per file written."""
    exps = doc["experiments"]
    runs = {e: _experiment_runs(run_dir, e, x["agents"]) for e, x in exps.items()}
    v_start = abs(float(doc["meta"]["instance"]["v_star_start"]))
    v_star = {e: abs(float(np.mean(r[next(iter(r))]["v_star"][:, -1]))) if r else v_start for e, r in runs.items()}
    change_at = next((x["config"].get("change_at") for x in exps.values()), None)
    out.mkdir(parents=True, exist_ok=True)
    for fig in FIGURES:
        chosen = [e for e in exps if fig.name in get_experiment(int(e)).figures]
        if not chosen:
            continue
        file = out / f"{fig.name}.{plot_format}"
        if fig.kind == "panels":
            curves: dict[str, dict[str, Any]] = {}
            for e in chosen:
                curves[e] = {}
                found = runs[e]
                for name, a in exps[e]["agents"].items():
                    per_run = found[name][fig.metric] if found else None
                    curves[e][name] = {"steps": a["steps"], fig.metric: {**a[fig.metric], "per_run": per_run}}
            top = max(v_star[e] for e in chosen)
            highest = max(max(a[fig.metric]["mean"]) for e in chosen for a in exps[e]["agents"].values())
            value_range = (0.0, top if highest <= top else None)
            plot_panels(curves, file, metric=fig.metric, ylabel=fig.ylabel, change_at=change_at, dpi=dpi,
                        value_range=value_range)  # fmt: skip
        elif fig.kind == "final_errors":
            finals = {e: {n: a[f"final_{fig.metric}"]["per_run"] for n, a in exps[e]["agents"].items()} for e in chosen}
            plot_final_errors(
                finals, {e: v_star[e] for e in chosen}, file, fractions=TOLERANCE_FRACTIONS, ylabel=fig.ylabel, dpi=dpi
            )
        else:  # the performance profile counts exactly optimal runs from the per-run curves' ends
            print(f"{fig.name}: not redrawn (zeta-verify experiments draws it)")
            continue
        print(f"{fig.name}: {file}")
    return 0
