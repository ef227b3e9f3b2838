"""The figures of a run laid out per case: :func:`render_case` asks each claim of the registry for
its figures (``Claim.figures``), :func:`plot_case` writes them.

The drawing itself lives in :mod:`verify.figures` (the one home for figures); the names this module
had before are re-exported below, so ``from verify.reporting.plots import figure_bytes`` and the
like keep working. Figures are rendered as PNG (default), PDF or SVG at a chosen dpi:
:func:`render_case` takes ``plot_format`` and ``dpi`` and every claim's ``figures`` function, which
calls :func:`~verify.figures.render.figure_bytes`, renders in them.
"""

from __future__ import annotations

from pathlib import Path

from verify.claims.registry import all_claims

# Re-exported from verify.figures for the import paths of earlier releases (users, notebooks, docs).
from verify.figures.lemmas import (
    OVERLAY_FIELDS,
    OVERLAY_MAX_CASES,
    calibration_figures,
    case_subtitle,
    certificate_figures,
    check_overlay,
    eq11_figures,
    lemma1_figures,
    overlay_figures,
    overlay_groups,
    variance_figures,
    write_overlays,
)
from verify.figures.render import (
    DEFAULT_DPI,
    DPI_RANGE,
    FIGSIZE,
    PLOT_FORMATS,
    WIDE_FIGSIZE,
    check_plot_options,
    figure_bytes,
    figure_extension,
    png_bytes,
    pyplot,
    render_settings,
    write_figures,
)

__all__ = [
    "DEFAULT_DPI",
    "DPI_RANGE",
    "FIGSIZE",
    "OVERLAY_FIELDS",
    "OVERLAY_MAX_CASES",
    "PLOT_FORMATS",
    "WIDE_FIGSIZE",
    "calibration_figures",
    "case_subtitle",
    "certificate_figures",
    "check_overlay",
    "check_plot_options",
    "eq11_figures",
    "figure_bytes",
    "figure_extension",
    "lemma1_figures",
    "overlay_figures",
    "overlay_groups",
    "plot_case",
    "png_bytes",
    "pyplot",
    "render_case",
    "render_settings",
    "variance_figures",
    "write_figures",
    "write_overlays",
]


def render_case(case_checks: list[dict], plot_format: str = "png", dpi: int = DEFAULT_DPI) -> dict[str, bytes | str]:
    """Every figure the checks of one case support, as bytes in ``plot_format`` (png, pdf or svg)
    at ``dpi``: ``{kind: bytes}``.

    Each claim of the registry draws its own (``Claim.figures``), in registry order. A figure that
    cannot be drawn (e.g. nothing finite to put on a log axis) never stops the run: its entry is
    the string ``"not drawn: <reason>"``. Pure (no files): safe on remote workers.
    """
    by = {c["claim"]: c for c in case_checks}
    out: dict[str, bytes | str] = {}
    with render_settings(plot_format, dpi):
        for claim in all_claims():
            if claim.name not in by or claim.figures is None:
                continue
            try:
                out.update(claim.figures(by))
            except Exception as exc:
                pyplot().close("all")
                out[claim.name] = f"not drawn: {type(exc).__name__}: {exc}"
    return out


def plot_case(
    case_checks: list[dict], plots_dir: Path, key: str, plot_format: str = "png", dpi: int = DEFAULT_DPI
) -> dict[str, str]:
    """Render and write the figures of one case; ``{kind: path}`` (or ``"not drawn: ..."``)."""
    return write_figures(render_case(case_checks, plot_format, dpi), plots_dir, key, plot_format)
