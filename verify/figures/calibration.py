"""The calibration figure: every family's rate of wrong decisions with its exact interval, in units of
its nominal level, grouped by claim; and power against effect size, one panel per effect unit (drawn
from :meth:`verify.calibration.CalibrationResult.to_dict`).

The layout is fixed (explicit margins in inches, no constrained layout): the rates fill up to
:data:`MAX_RATE_COLUMNS` columns of at most about :data:`ROWS_PER_COLUMN` rows each (a claim's group
stays in one column when it fits), the power panels :data:`POWER_COLUMNS` to a row below them.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping, Sequence
from typing import Any

from verify.figures.render import figure_bytes, pyplot

__all__ = [
    "LABEL_CHARS",
    "MAX_RATE_COLUMNS",
    "POWER_COLUMNS",
    "RATE_CAP",
    "ROWS_PER_COLUMN",
    "calibration_figure",
    "calibration_layout",
    "calibration_plot",
    "family_groups",
]

#: Rows (families and group headers) per column of the rate chart before another column is opened.
ROWS_PER_COLUMN = 46
#: At most this many columns of rates (beyond, the columns grow taller).
MAX_RATE_COLUMNS = 4
#: Power panels per row.
POWER_COLUMNS = 5
#: The rate axis ends at this many nominal levels at most; an interval beyond it ends in an arrow.
RATE_CAP = 6.0
#: Longest family label (characters); a longer one is shortened in the middle.
LABEL_CHARS = 56

_ROW_IN = 0.14  # height of a row of the rate chart, inches
_LABEL_IN = 2.55  # room for the labels left of a rate column
_PLOT_IN = 1.55  # width of a rate column's axes
_GAP_IN = 0.3  # between columns
_POWER_IN = (2.1, 1.45)  # one power panel's axes (width, height)
_TOP_IN, _RATES_BOTTOM_IN, _POWER_TITLE_IN, _POWER_BOTTOM_IN, _SIDE_IN = 0.75, 0.5, 0.55, 0.75, 0.25
_COLOURS = {"at or below nominal": "tab:blue", "within noise of nominal": "tab:orange", "above nominal": "tab:red"}


def _group_key(f: Mapping[str, Any]) -> str:
    return f["claim"] + ("" if f.get("rule", "main") == "main" else f" ({f['rule']})")


def _label(f: Mapping[str, Any]) -> str:
    """The family's name without its rule's name in front (the group header says it), at most
    :data:`LABEL_CHARS` characters."""
    name, rule = str(f["family"]), str(f.get("rule", "main"))
    for sep in (", ", ": ", " "):
        if rule != "main" and name.startswith(rule + sep) and len(name) > len(rule + sep):
            name = name[len(rule + sep) :]
            break
    if len(name) > LABEL_CHARS:
        half = (LABEL_CHARS - 1) // 2
        name = name[:half] + "\u2026" + name[-(LABEL_CHARS - 1 - half) :]
    return name


def family_groups(fams: Sequence[Mapping[str, Any]]) -> list[tuple[str, list[Mapping[str, Any]]]]:
    """The families grouped by claim and rule (``"claim"`` or ``"claim (rule)"``), in their order
    of first appearance."""
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for f in fams:
        groups.setdefault(_group_key(f), []).append(f)
    return list(groups.items())


def calibration_layout(group_sizes: Sequence[int]) -> tuple[int, list[list[int]]]:
    """``(rows per column, [[group index, ...] per column])``: groups (a header row and their
    families) packed in order into at most :data:`MAX_RATE_COLUMNS` columns of about
    :data:`ROWS_PER_COLUMN` rows; a group moves to the next column rather than split when that
    keeps within the columns, and a group longer than a column gets a column of its own height."""
    rows = [s + 1 for s in group_sizes]
    total = sum(rows)
    if not rows:
        return 1, [[]]
    ncols = max(1, min(MAX_RATE_COLUMNS, math.ceil(total / ROWS_PER_COLUMN)))
    per = max(max(rows), math.ceil(total / ncols))
    while True:
        cols: list[list[int]] = [[]]
        used = 0
        for i, r in enumerate(rows):
            if used + r > per and cols[-1]:
                cols.append([])
                used = 0
            cols[-1].append(i)
            used += r
        if len(cols) <= ncols:
            return per, cols
        per += 1


def _rate_column(ax, groups, col: list[int], per: int, xmax: float) -> None:
    y = per - 1
    ticks, labels = [], []
    for gi in col:
        key, fams = groups[gi]
        noms = {f["nominal"] for f in fams}
        nominal = f"nominal {next(iter(noms)):g}" if len(noms) == 1 else "nominal per family"
        ax.axhspan(y - 0.5, y + 0.5, color="0.92", lw=0, zorder=0)
        ax.text(
            -0.02,
            y,
            f"{key}  [{nominal}]",
            transform=ax.get_yaxis_transform(),
            ha="right",
            va="center",
            fontsize=6.5,
            fontweight="bold",
        )
        y -= 1
        for f in fams:
            nom = float(f["nominal"])
            lo, hi = (float(v) / nom for v in f["ci"])
            rate = float(f["rate"]) / nom
            colour = _COLOURS.get(f["status"], "black")
            ax.plot([lo, min(hi, xmax)], [y, y], color=colour, lw=1.6, solid_capstyle="butt")
            if hi > xmax:
                ax.plot([xmax], [y], ">", color=colour, ms=3.5)
            marker = "o" if f["truth"] == "holds" else "s"
            ax.plot([min(rate, xmax)], [y], marker, color=colour, ms=3.2, mec="black", mew=0.4, zorder=3)
            ticks.append(y)
            labels.append(_label(f))
            y -= 1
    ax.axvline(1.0, color="black", lw=0.8, ls="--")
    ax.set_ylim(-0.5, per - 0.5)
    ax.set_xlim(-0.03 * xmax, xmax)  # a rate of 0 shows beside the axis, not under it
    ax.set_yticks(ticks)
    ax.set_yticklabels(labels, fontsize=6)
    ax.tick_params(axis="y", length=0, pad=2)
    ax.tick_params(axis="x", labelsize=6.5)
    ax.set_xlabel("wrong-decision rate / nominal", fontsize=7)
    ax.grid(axis="x", color="0.85", lw=0.5)


def _series(fams: Sequence[Mapping[str, Any]]) -> dict[str, list[tuple[float, float]]]:
    """A group's violating families as lines ``label -> [(effect, power)]``: one line when the
    effects are distinct; else one line per setting named after the family name's last comma
    (e.g. ``"quick grid"``) when that makes them distinct; else points only (a label ending in
    ``" (points)"``)."""
    key = _group_key(fams[0])
    pts = [(float(f["effect"]), float(f["power"])) for f in fams]
    if len({p[0] for p in pts}) == len(pts):
        return {key: pts}
    by: dict[str, list[tuple[float, float]]] = {}
    for f, p in zip(fams, pts):
        name = str(f["family"])
        by.setdefault(f"{key}, {name.rsplit(', ', 1)[-1]}" if ", " in name else key, []).append(p)
    if all(len({p[0] for p in v}) == len(v) for v in by.values()):
        return by
    return {f"{key} (points)": pts}


def _power_units(fams: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, list[tuple[float, float]]]]:
    """effect unit -> line label -> [(effect, power)] of the families whose truth fails (the lines
    of one claim and rule: :func:`_series`)."""
    grouped: dict[str, dict[str, list[Mapping[str, Any]]]] = {}
    for f in fams:
        if f.get("power") is None or f.get("effect") is None:
            continue
        unit = f.get("effect_name") or "effect size"
        grouped.setdefault(unit, {}).setdefault(_group_key(f), []).append(f)
    return {unit: {k: v for g in groups.values() for k, v in _series(g).items()} for unit, groups in grouped.items()}


def _power_panel(ax, unit: str, lines: Mapping[str, list[tuple[float, float]]]) -> None:
    """One unit's power lines; when they all belong to one claim and rule, that is the panel's title
    and the legend names only what tells the lines apart."""
    keys = [k.removesuffix(" (points)") for k in lines]
    common = next((g for g in {k.split(", ")[0] for k in keys} if all(k.split(", ")[0] == g for k in keys)), None)
    for key, label, pts in zip(lines, keys, lines.values()):
        pts = sorted(pts)
        style = "o" if key.endswith(" (points)") else "o-"
        short = label[len(common) + 2 :] if common and label != common else label
        ax.plot([p[0] for p in pts], [p[1] for p in pts], style, ms=3, lw=1, label=short)
    ax.set_ylim(-0.04, 1.04)
    ax.set_xlabel("\n".join(textwrap.wrap(unit, 34)), fontsize=6.5)
    ax.tick_params(labelsize=6)
    ax.grid(color="0.88", lw=0.5)
    if common:
        ax.set_title(common, fontsize=6.5)
    if len(lines) > 1:
        ax.legend(fontsize=5, loc="best", handlelength=1.5, borderaxespad=0.3, framealpha=0.8)


def calibration_figure(doc: Mapping[str, Any]) -> bytes:
    """PNG (or the format of :func:`~verify.figures.render.render_settings`) of
    :func:`calibration_plot` of ``doc``."""
    return figure_bytes(calibration_plot(doc))


def calibration_plot(doc: Mapping[str, Any]):
    """The matplotlib ``Figure`` (not rendered) of a calibration result as plain data. Top, every family in its claim's group (a shaded header naming the claim,
    the rule and the nominal level): the wrong-decision rate divided by the nominal level (circle:
    false fails of a family whose truth holds; square: false holds of one whose truth fails) with its
    Clopper-Pearson interval, the dashed line the nominal level; blue at or below it, orange within
    noise, red above. Below, the power (share of correct ``fails``) of the violating families
    against their effect size, one panel per effect unit, one line per claim and rule."""
    plt = pyplot()
    fams = list(doc.get("families", ()))
    groups = family_groups(fams)
    per, cols = calibration_layout([len(g[1]) for g in groups])
    ratios = [float(f["ci"][1]) / float(f["nominal"]) for f in fams]
    xmax = min(RATE_CAP, max([2.0, *ratios]) * 1.05)
    units = _power_units(fams)
    prow = math.ceil(len(units) / POWER_COLUMNS)
    ncol = len(cols)
    col_w = _LABEL_IN + _PLOT_IN + _GAP_IN
    width = max(_SIDE_IN * 2 + ncol * col_w, _SIDE_IN * 2 + min(len(units), POWER_COLUMNS) * (_POWER_IN[0] + 0.5))
    rates_h = per * _ROW_IN
    power_h = prow * (_POWER_IN[1] + _POWER_BOTTOM_IN) + (_POWER_TITLE_IN if units else 0.0)
    height = _TOP_IN + rates_h + _RATES_BOTTOM_IN + power_h
    fig = plt.figure(figsize=(width, height))
    for c, col in enumerate(cols):
        left = _SIDE_IN + c * col_w + _LABEL_IN
        ax = fig.add_axes((left / width, 1 - (_TOP_IN + rates_h) / height, _PLOT_IN / width, rates_h / height))
        _rate_column(ax, groups, col, per, xmax)
    level = 100 * float(doc.get("ci_level", 0.95))
    n_bad = sum(1 for f in fams if not f.get("calibrated", True))
    fig.text(
        0.5,
        1 - 0.18 / height,
        f"{len(fams)} families, {doc.get('sets', '?')} synthetic data sets each: rate of wrong decisions "
        f"({level:g}% exact interval) in units of the nominal level; {n_bad} above nominal",
        ha="center",
        va="top",
        fontsize=9,
    )
    fig.text(
        0.5,
        1 - 0.42 / height,
        "circle: false fails (truth holds); square: false holds (truth fails); dashed: nominal; "
        "blue: at or below, orange: within noise, red: above; arrow: interval beyond the axis",
        ha="center",
        va="top",
        fontsize=7,
    )
    if units:
        top = _TOP_IN + rates_h + _RATES_BOTTOM_IN
        fig.text(
            0.5,
            1 - (top + 0.12) / height,
            "power (share of correct fails) against effect size, per effect unit",
            ha="center",
            va="top",
            fontsize=8,
        )
        for i, (unit, lines) in enumerate(units.items()):
            r, c = divmod(i, POWER_COLUMNS)
            left = _SIDE_IN + 0.45 + c * (_POWER_IN[0] + 0.5)
            bottom = top + _POWER_TITLE_IN + (r + 1) * _POWER_IN[1] + r * _POWER_BOTTOM_IN
            ax = fig.add_axes((left / width, 1 - bottom / height, _POWER_IN[0] / width, _POWER_IN[1] / height))
            _power_panel(ax, unit, lines)
            if c == 0:
                ax.set_ylabel("power", fontsize=7)
    return fig
