"""The calibration figure: each family's rate of wrong decisions with its exact interval beside its
nominal level, and power against effect size (drawn from :meth:`verify.calibration.CalibrationResult.to_dict`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from verify.figures.render import figure_bytes, pyplot

__all__ = ["calibration_figure"]


def calibration_figure(doc: Mapping[str, Any]) -> bytes:
    """PNG (or the format of :func:`~verify.figures.render.render_settings`) of a calibration
    result as plain data: left, per family, the wrong-decision rate (dot) with its Clopper-Pearson
    interval (bar) and the nominal level (cross), red when above nominal; right, the power
    (share of correct ``fails``) of each violating family against its effect size, per claim."""
    plt = pyplot()
    fams = list(doc.get("families", ()))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 0.35 * max(len(fams), 4) + 1.5), width_ratios=(3, 2))
    for i, f in enumerate(fams):
        y = len(fams) - 1 - i
        lo, hi = f["ci"]
        color = "tab:red" if not f["calibrated"] else "tab:blue"
        ax.plot([lo, hi], [y, y], color=color, lw=2)
        ax.plot([f["rate"]], [y], "o", color=color)
        ax.plot([f["nominal"]], [y], "x", color="black")
    ax.set_yticks(range(len(fams)))
    ax.set_yticklabels([f"{f['claim']}: {f['family']} [{f['error_kind']}]" for f in reversed(fams)], fontsize=7)
    ax.set_xlabel(f"rate of wrong decisions ({100 * doc.get('ci_level', 0.95):g}% exact interval); x: nominal")
    ax.set_xlim(0, max([0.1] + [f["ci"][1] for f in fams]) * 1.05)
    ax.set_title(f"{doc.get('sets', '?')} synthetic data sets per family")
    by_claim: dict[str, list[tuple[float, float]]] = {}
    for f in fams:
        if f.get("power") is not None and f.get("effect") is not None:
            by_claim.setdefault(f["claim"], []).append((f["effect"], f["power"]))
    for claim, pts in by_claim.items():
        pts.sort()
        bx.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=claim)
    bx.set_ylim(-0.02, 1.02)
    bx.set_xlabel("effect size (distance of the exact statistic from the bound)")
    bx.set_ylabel("power (share of correct fails)")
    if by_claim:
        bx.legend(fontsize=7)
    bx.set_title("power against effect size")
    fig.tight_layout()
    return figure_bytes(fig)
