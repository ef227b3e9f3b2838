"""Rendering and writing figures: the file formats and resolution, the shared figure sizes, the
matplotlib handle (Agg backend), figure bytes without dates, and atomic writes.

Every figure of the toolkit renders through :func:`figure_bytes` (the report's, in the format and dpi of
:func:`render_settings`) or returns a matplotlib ``Figure`` (the notebooks'). Nothing here knows a
claim: the functions take plain dicts, arrays and bytes.
"""

from __future__ import annotations

import contextvars
import functools
import io
import math
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from verify.reporting.numbers import format_number
from verify.running.store import atomic_write_bytes

__all__ = [
    "DEFAULT_DPI",
    "DPI_RANGE",
    "FIGSIZE",
    "MATHTEXT_CACHE_SIZE",
    "PLOT_FORMATS",
    "RC_PARAMS",
    "WIDE_FIGSIZE",
    "as_float",
    "check_plot_options",
    "declared_kinds",
    "draws_kinds",
    "figure_bytes",
    "figure_extension",
    "figures_not_rendered",
    "fixed_margins",
    "inspect_figures",
    "png_bytes",
    "pyplot",
    "render_settings",
    "short_number",
    "text_height",
    "write_figures",
]

#: file formats of the figures (``--format``)
PLOT_FORMATS = ("png", "pdf", "svg")
#: default resolution of raster output (``--dpi``); vector formats embed it for images only
DEFAULT_DPI = 150
#: allowed ``--dpi`` (inclusive)
DPI_RANGE = (50, 600)
#: size of a one-panel figure, inches (two-panel figures are wider)
FIGSIZE = (6.4, 4.4)
WIDE_FIGSIZE = (11.0, 4.4)

_SETTINGS: contextvars.ContextVar[tuple[str, int]] = contextvars.ContextVar(
    "zeta_plot_settings", default=("png", DEFAULT_DPI)
)
_INSPECT: contextvars.ContextVar[Callable[[Any], None] | None] = contextvars.ContextVar(
    "zeta_plot_inspect", default=None
)
_MAGIC = ((b"\x89PNG", "png"), (b"%PDF", "pdf"), (b"<?xml", "svg"), (b"<svg", "svg"))


def check_plot_options(plot_format, dpi, names: tuple[str, str] = ("plot_format", "dpi")) -> tuple[str, int]:
    """``(format, dpi)`` checked; ValueError naming the option (``names``: how the caller spells them)."""
    if not isinstance(plot_format, str) or plot_format.lower() not in PLOT_FORMATS:
        raise ValueError(f"{names[0]} {plot_format!r} must be one of {', '.join(PLOT_FORMATS)}")
    if isinstance(dpi, bool) or not isinstance(dpi, (int, np.integer)) or not DPI_RANGE[0] <= dpi <= DPI_RANGE[1]:
        raise ValueError(f"{names[1]} {dpi!r} must be an integer in [{DPI_RANGE[0]}, {DPI_RANGE[1]}]")
    return plot_format.lower(), int(dpi)


@contextmanager
def render_settings(plot_format: str = "png", dpi: int = DEFAULT_DPI) -> Iterator[None]:
    """Within the block, :func:`figure_bytes` renders as ``plot_format`` at ``dpi``."""
    token = _SETTINGS.set(check_plot_options(plot_format, dpi))
    try:
        yield
    finally:
        _SETTINGS.reset(token)


#: matplotlib settings of every figure: TrueType (Type 42) fonts in PDF and PostScript, not the Type 3
#: fonts matplotlib embeds by default (camera-ready checks reject Type 3)
RC_PARAMS: dict[str, Any] = {"pdf.fonttype": 42, "ps.fonttype": 42}


@contextmanager
def inspect_figures(callback: Callable[[Any], None]) -> Iterator[None]:
    """Within the block, :func:`figure_bytes` calls ``callback(fig)`` on each figure (drawn) before
    rendering it: for tests that look at a figure's artists (every text on the canvas)."""
    token = _INSPECT.set(callback)
    try:
        yield
    finally:
        _INSPECT.reset(token)


def pyplot():
    import matplotlib  # lazy: matplotlib is heavy, only for drawing

    matplotlib.use("Agg", force=True)
    matplotlib.rcParams.update(RC_PARAMS)  # type: ignore[arg-type]
    import matplotlib.pyplot as plt  # lazy: matplotlib is heavy, only for drawing

    _share_mathtext_parser()
    return plt


#: how many parsed mathtext strings the shared parser keeps (matplotlib's own cache keeps 50 per renderer)
MATHTEXT_CACHE_SIZE = 2048


@functools.cache
def _share_mathtext_parser() -> None:
    """Every Agg renderer of the process parses mathtext through one parser, so its cache stays warm.

    matplotlib builds a ``MathTextParser`` per ``RendererAgg`` (one per figure saved), and the
    parser's cache of parsed strings (an ``lru_cache`` keyed by the parser instance, the string,
    the dpi and the font) starts empty with each: the same tick labels (``$10^{2}$``) are parsed
    again for every figure. Parsing is pure (matplotlib keeps the pyparsing grammar class-wide
    already), so one shared parser with a larger cache draws byte-identical figures, faster.
    """
    from matplotlib.backends import backend_agg  # lazy: matplotlib is heavy, only for drawing
    from matplotlib.mathtext import MathTextParser  # lazy: matplotlib is heavy, only for drawing

    class _SharedMathTextParser(MathTextParser):
        _parse_cached = functools.lru_cache(MATHTEXT_CACHE_SIZE)(
            MathTextParser._parse_cached.__wrapped__  # type: ignore[attr-defined]  # matplotlib's lru_cache
        )

    shared = _SharedMathTextParser("path")
    init = backend_agg.RendererAgg.__init__

    @functools.wraps(init)
    def __init__(self, *args, **kwargs) -> None:
        init(self, *args, **kwargs)
        self.mathtext_parser = shared

    backend_agg.RendererAgg.__init__ = __init__  # type: ignore[method-assign]


def text_height(points: float, lines: int = 1) -> float:
    """Inches that ``lines`` lines of text at ``points`` take (matplotlib's line spacing, 1.2)."""
    return lines * 1.2 * points / 72


def fixed_margins(fig, *, left: float, right: float, top: float, bottom: float, wspace: float = 0.0) -> None:
    """Place ``fig``'s grid of axes by margins in inches (``wspace``: the gap between panels, inches)
    instead of a layout engine (constrained layout lays the figure out in a dry run of its draw,
    a tight bounding box in another): the figure is drawn once, and its axes keep their size
    whatever the labels' lengths. The margins must hold the labels: the figure tests check that
    every text stays on the canvas."""
    width, height = fig.get_figwidth(), fig.get_figheight()
    ncols = fig.axes[0].get_subplotspec().get_gridspec().ncols if fig.axes else 1
    panel = (width - left - right - wspace * (ncols - 1)) / ncols
    fig.subplots_adjust(
        left=left / width,
        right=1 - right / width,
        bottom=bottom / height,
        top=1 - top / height,
        wspace=wspace / panel if ncols > 1 else 0.0,
    )


def _plain_tick(v: float, _pos=None) -> str:
    return f"{v:g}" if v > 0 else ""


def _two_five_tick(v: float, _pos=None) -> str:
    if not v > 0:
        return ""
    mantissa = v / 10 ** math.floor(math.log10(v) + 1e-12)
    return _log_tick(v) if round(mantissa) in (2, 5) and abs(mantissa - round(mantissa)) < 1e-6 else ""


def _log_tick(v: float, _pos=None) -> str:
    """One format for every tick of a log axis: plain between 0.001 and 10^4, else a power of ten
    (``10^-5``, ``2 x 10^-5`` in mathtext)."""
    if not v > 0:
        return ""
    if 1e-3 <= v < 1e4:
        return f"{v:g}"
    e = math.floor(math.log10(v) + 1e-12)
    mantissa = round(v / 10**e, 6)
    return f"$10^{{{e}}}$" if mantissa == 1 else f"${mantissa:g}\\times10^{{{e}}}$"


def _log_y_ticks(ax) -> None:
    """A log y axis labelled in :func:`_log_tick`'s one format; where fewer than two decades' ticks
    are in view (a narrow range), the 2 and 5 of each decade are labelled too."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter  # lazy: matplotlib is heavy

    lo, hi = ax.get_ylim()
    if not (lo > 0 and hi > lo):
        return
    ax.yaxis.set_major_formatter(FuncFormatter(_log_tick))
    if math.floor(math.log10(hi)) - math.ceil(math.log10(lo)) < 1:  # at most one power of ten in view
        ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_minor_formatter(NullFormatter())


_NOT_RENDERED: contextvars.ContextVar[bool] = contextvars.ContextVar("zeta_plot_not_rendered", default=False)


@contextmanager
def figures_not_rendered() -> Iterator[None]:
    """Within the block, :func:`figure_bytes` closes each figure without drawing it and returns
    ``b""``: which figures (kinds) a claim's ``figures`` function makes, for the cost of building
    them (about 15 ms each) rather than of drawing and encoding them (ten times that)."""
    token = _NOT_RENDERED.set(True)
    try:
        yield
    finally:
        _NOT_RENDERED.reset(token)


def draws_kinds(kinds: Callable[..., set[str]]) -> Callable[[Callable], Callable]:
    """Decorator of a claim's ``figures(checks_by_claim, **kw)`` function: ``kinds(checks_by_claim,
    **kw)`` says, without building anything, which kinds it would draw (the keys of its result)
    from the same arguments, an empty set where it would raise. :func:`declared_kinds` reads it."""

    def attach(figures: Callable) -> Callable:
        figures.figure_kinds = kinds  # type: ignore[attr-defined]
        return figures

    return attach


def declared_kinds(figures: Callable, by_claim: Mapping[str, dict]) -> set[str] | None:
    """The kinds ``figures(by_claim)`` draws as its :func:`draws_kinds` declaration says (through a
    ``functools.partial``, with the partial's arguments), or None when it declares none (then
    only building its figures tells)."""
    func, args, kw = figures, (), {}
    if isinstance(figures, functools.partial):
        func, args, kw = figures.func, figures.args, figures.keywords
    kinds = getattr(func, "figure_kinds", None)
    return None if kinds is None else set(kinds(by_claim, *args, **kw))


def figure_bytes(fig) -> bytes:
    """The figure rendered in the current format and dpi (:func:`render_settings`; PNG at
    :data:`DEFAULT_DPI` outside it) and closed. No dates in PDF/SVG: equal figures, equal bytes.
    Inside :func:`figures_not_rendered`: closed, not drawn, ``b""``."""
    from matplotlib.ticker import FuncFormatter, NullFormatter  # lazy: matplotlib is heavy, only for drawing

    if _NOT_RENDERED.get():
        pyplot().close(fig)
        return b""
    fmt, dpi = _SETTINGS.get()
    metadata = {"png": None, "pdf": {"CreationDate": None}, "svg": {"Date": None}}[fmt]
    for ax in fig.axes:  # matplotlib's labelled minor ticks of a short log axis run into each other
        if ax.get_xscale() == "log":  # label 1, 2 and 5 per decade, as plain numbers
            ax.xaxis.set_major_formatter(FuncFormatter(_log_tick))
            lo, hi = ax.get_xlim()
            wide = lo > 0 and hi / lo > 10**2.5  # beyond 2.5 decades 2 and 5 run into their neighbours
            ax.xaxis.set_minor_formatter(NullFormatter() if wide else FuncFormatter(_two_five_tick))
        if ax.get_yscale() == "log":
            _log_y_ticks(ax)
    inspect = _INSPECT.get()
    if inspect is not None:
        fig.canvas.draw()
        fig.canvas.draw()  # the second draw lays out as savefig's does (constrained layout settles)
        inspect(fig)
    buf = io.BytesIO()
    import matplotlib  # lazy: matplotlib is heavy

    with matplotlib.rc_context(RC_PARAMS):  # type: ignore[arg-type]
        fig.savefig(buf, format=fmt, dpi=dpi, metadata=metadata)
    pyplot().close(fig)
    return buf.getvalue()


#: the name claims have used; renders in the current format (PNG unless told otherwise)
png_bytes = figure_bytes


def figure_extension(data: bytes, default: str = "png") -> str:
    """File extension of rendered figure bytes, from their first bytes (``default`` if unknown)."""
    head = data[:64].lstrip()
    for magic, ext in _MAGIC:
        if head.startswith(magic):
            return ext
    return default


def as_float(x) -> float:
    """A plotted value as a float: None is nan, the JSON strings ``"inf"`` and ``"nan"`` are read."""
    if isinstance(x, str):
        return float(x)  # "inf", "nan"
    return math.nan if x is None else float(x)


def short_number(x, digits: int = 3) -> str:
    """``x`` (as :func:`as_float` reads it) in ``digits`` significant digits, for labels."""
    return format_number(as_float(x), digits)


def write_figures(
    figures: dict[str, bytes | str], plots_dir: Path, key: str, plot_format: str = "png"
) -> dict[str, str]:
    """Write rendered figures atomically as ``plots_dir/<key>-<kind>.<ext>``; ``{kind: path or reason}``.

    The extension follows the bytes (a claim may render PNG itself), else ``plot_format``.
    """
    plots_dir.mkdir(parents=True, exist_ok=True)
    out: dict[str, str] = {}
    for kind, data in figures.items():
        if isinstance(data, bytes):
            ext = figure_extension(data, plot_format)
            out[kind] = str(atomic_write_bytes(plots_dir / f"{key}-{kind}.{ext}", data))
        else:
            out[kind] = data
    return out
