"""The figures of ``zeta-verify experiments`` (matplotlib, Agg backend; PNG, PDF or SVG files, the
format from the file's suffix, at a chosen dpi).

* :func:`plot_panels` -- one panel per experiment, each agent's mean policy value error over runs
  with a 95 % bootstrap interval of the mean, clipped to the metric's range (the layout of the
  paper's Figure 1(b)-(d)).
* :func:`plot_final_errors` -- one panel per experiment, each run's final error per agent (one
  dot a run) with the tolerance lines at fractions of |V*(s_I)| that the verdicts are scored at.
* :func:`plot_performance_profiles` -- one panel per experiment, the share of runs whose final error
  is at most tau against tau (a fraction of |V*(s_I)|), with stratified-bootstrap bands
  (rliable's performance profiles), and the runs that end exactly optimal in the legend.
* :func:`plot_environment` -- the grid: cells coloured by kind (noisy, negative, goal, start),
  each cell's reward, and the optimal policy's most likely path from the start.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import itertools
import math
import textwrap

import matplotlib.pyplot as plt
import numpy as np

from verify.figures.render import RC_PARAMS, _share_mathtext_parser, check_plot_options, fixed_margins, text_height
from verify.running.store import atomic_write_bytes

__all__ = [
    "BAND_LEVEL",
    "BOOTSTRAP_RESAMPLES",
    "COLORS",
    "DPI",
    "FONTS",
    "PANEL_HEIGHT",
    "TITLES",
    "bootstrap_band",
    "bootstrap_bands",
    "final_errors_figure",
    "panels_figure",
    "performance_profile",
    "plot_environment",
    "plot_final_errors",
    "plot_panels",
    "plot_performance_profiles",
]

COLORS = {
    "epsilon-greedy": "#ff7763",
    "R-MAX": "#9d02d7",
    "BEB": "#ffac1e",
    "zeta-R-MAX": "#0000ff",
    "zeta-EB": "#009435",
}
#: resolution of the figures (print quality, as the lemma figures)
DPI = 150
TITLES = {
    1: "Experiment 1: correct assumptions",
    2: "Experiment 2: violated assumptions",
    3: "Experiment 3: change in dynamics",
}


#: font sizes of the experiment figures, in points at the figure's own size (a three-panel figure is
#: 12.6 in wide: at a 7 in text width the ticks print at about 6 pt, the labels at about 7 pt)
FONTS = {"title": 13, "label": 13, "tick": 11.5, "legend": 11.5}
#: confidence level and bootstrap resamples of the bands of :func:`plot_panels`
BAND_LEVEL = 0.95
BOOTSTRAP_RESAMPLES = 2000


def _save(fig, path: Path, dpi: int = DPI, tight: bool = False) -> Path:
    """Write ``fig`` to ``path`` in the format of its suffix (png, pdf or svg; Type 42 fonts in PDF,
    no creation date), at ``dpi``. Every figure here has a fixed layout (margins in inches, set
    when it is built), so it is drawn once; ``tight`` crops to the drawn bounding box instead (a
    second draw)."""
    path = Path(path)
    fmt, dpi = check_plot_options(path.suffix.lstrip(".") or "png", dpi, names=("path suffix", "dpi"))
    metadata = {"png": None, "pdf": {"CreationDate": None}, "svg": {"Date": None}}[fmt]
    buf = io.BytesIO()
    _share_mathtext_parser()  # the log axes' tick labels parsed once for every figure
    with matplotlib.rc_context(RC_PARAMS):  # type: ignore[arg-type]
        fig.savefig(
            buf, format=fmt, dpi=dpi, metadata=metadata, bbox_inches="tight" if tight else None, pad_inches=0.08
        )
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def bootstrap_band(
    per_run, *, level: float = BAND_LEVEL, resamples: int = BOOTSTRAP_RESAMPLES, value_range=(0.0, None), seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(mean, low, high)`` of curves ``per_run`` (shape (runs, K)): the mean over runs and a
    percentile bootstrap interval of it (``resamples`` resamples of the runs, with replacement, at
    ``level``), clipped to ``value_range`` (the metric's range: a policy value error lies in
    [0, |V*|]; None: unbounded). With one run the band is the curve itself."""
    return bootstrap_bands([per_run], level=level, resamples=resamples, value_range=value_range, seed=seed)[0]


def bootstrap_bands(
    curves, *, level: float = BAND_LEVEL, resamples: int = BOOTSTRAP_RESAMPLES, value_range=(0.0, None), seed: int = 0
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """:func:`bootstrap_band` of each of ``curves`` (arrays of shape (runs, K)), all at once: the
    curves with the same number of runs share one draw of resamples (the draw each would make
    alone: ``default_rng(seed)``) and its count matrix; each curve's resample means are one
    product with it, their quantiles one sort of its rows."""
    xs = [np.asarray(c, dtype=float) for c in curves]
    for x in xs:
        if x.ndim != 2 or x.shape[0] < 1:
            raise ValueError(f"per_run has shape {x.shape}; it must be (runs >= 1, K)")
    if not 0 < level < 1:
        raise ValueError(f"level={level!r} must be in (0, 1)")
    lo_r, hi_r = value_range
    qs = ((1 - level) / 2, (1 + level) / 2)
    counts = {runs: _resample_counts(runs, int(resamples), seed) for runs in {x.shape[0] for x in xs} if runs > 1}
    out = []
    for x in xs:
        mean = x.mean(axis=0)
        if x.shape[0] == 1:
            low, high = mean.copy(), mean.copy()
        else:  # (K, resamples): the quantiles along contiguous rows
            low, high = _row_quantiles(_counted_means(x, counts[x.shape[0]]), qs)
        out.append((mean, np.clip(low, lo_r, hi_r), np.clip(high, lo_r, hi_r)))
    return out


def _row_quantiles(values: np.ndarray, qs) -> np.ndarray:
    """``np.quantile(values, qs, axis=1)`` (its default, linear method) by one sort of the rows:
    the same floats (numpy's interpolation, step by step), several times faster than numpy's
    selection by partition on rows of thousands of values. A row holding NaN gives NaN."""
    v = np.asarray(values, dtype=float)
    n = v.shape[1]
    s = np.sort(v, axis=1)  # NaN sorts last
    out = np.empty((len(qs), v.shape[0]))
    for j, q in enumerate(qs):
        h = (n - 1) * float(q)  # numpy's virtual index of the linear method
        lo = math.floor(h)
        hi = min(lo + 1, n - 1)
        g = h - lo
        a, b = s[:, lo], s[:, hi]
        d = b - a
        out[j] = b - d * (1 - g) if g >= 0.5 else a + d * g  # numpy's _lerp, from the nearer end
    out[:, np.isnan(s[:, -1])] = np.nan
    return out


def _resample_counts(runs: int, resamples: int, seed: int) -> np.ndarray:
    """How often each of ``resamples`` bootstrap resamples draws each of ``runs`` runs, shape
    (resamples, runs), float: from one draw ``idx`` of shape (resamples, runs) from
    ``default_rng(seed)``."""
    idx = np.random.default_rng(seed).integers(0, runs, size=(resamples, runs))
    cell = (np.arange(resamples)[:, None] * runs + idx).ravel()
    return np.bincount(cell, minlength=resamples * runs).reshape(resamples, runs).astype(float)


def _counted_means(x: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """The resample means of the rows of ``x`` (shape (runs, K)) for ``counts`` (of
    :func:`_resample_counts`), shape (K, resamples)."""
    # einsum's own loop, not BLAS: a threaded BLAS spins its threads on a product this small, and
    # the process pays for their CPU
    return np.einsum("kn,rn->kr", x.T, counts) / x.shape[0]


def _resample_means(x: np.ndarray, resamples: int, seed: int) -> np.ndarray:
    """The means of ``resamples`` bootstrap resamples of the rows of ``x`` (shape (runs, K)), shape
    (K, resamples): ``x[idx].mean(axis=1).T`` for ``idx`` = one draw of shape (resamples, runs)
    from ``default_rng(seed)``, computed as ``x.T`` times how often each resample draws each run
    (a (resamples, runs) count matrix), over runs -- one matrix product instead of a
    (resamples, runs, K) gather. The same resamples; the sums in another order (rounding level)."""
    return _counted_means(x, _resample_counts(x.shape[0], resamples, seed))


def _bands(cs: list[dict], value_range) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Mean and band of each agent's curve ``cs[i]``: the bootstrap of ``per_run`` when given (all
    of them in one :func:`bootstrap_bands`), else a normal 95 % interval of the mean from
    ``stderr`` (``results.json`` keeps no per-run curves), clipped."""
    boot = [i for i, c in enumerate(cs) if c.get("per_run") is not None]
    out: list[Any] = [None] * len(cs)
    for i, band in zip(boot, bootstrap_bands([cs[i]["per_run"] for i in boot], value_range=value_range)):
        out[i] = band
    lo_r, hi_r = value_range
    for i, c in enumerate(cs):
        if out[i] is None:
            m = np.asarray(c["mean"], dtype=float)
            se = np.asarray(c.get("stderr", np.zeros_like(m)), dtype=float)
            out[i] = (m, np.clip(m - 1.96 * se, lo_r, hi_r), np.clip(m + 1.96 * se, lo_r, hi_r))
    return out


#: the height of one panel of :func:`panels_figure`, inches
PANEL_HEIGHT = 2.15


def panels_figure(
    curves: dict,
    *,
    metric: str = "model_error",
    ylabel: str = "policy value error",
    change_at: int | None = None,
    value_range=(0.0, None),
):
    """The figure of :func:`plot_panels` (a matplotlib ``Figure``, not written), laid out with fixed
    margins: panels of :data:`PANEL_HEIGHT`, the legend below them."""
    exps = sorted(curves, key=lambda e: int(e))
    n = len(exps)
    names = {e: list(curves[e]) for e in exps}
    cells = [curves[e][name] for e in exps for name in names[e]]
    bands = iter(_bands([c[metric] for c in cells], value_range))
    bootstrapped = any(c[metric].get("per_run") is not None for c in cells)
    labelled = any(int(e) == 3 for e in exps) and change_at is not None
    n_handles = len(dict.fromkeys(name for e in exps for name in names[e])) + labelled + 1
    ncol = min(n_handles, 3 if n > 1 else 2)
    legend_rows = -(-n_handles // ncol)
    ylabel_text = textwrap.fill(ylabel, 26)  # a long label on two lines: one line longer than the axes runs off
    top = 0.16 + text_height(FONTS["title"])
    axis_below = 0.22 + text_height(FONTS["tick"]) + text_height(FONTS["label"])  # ticks, labels, x label
    legend_height = (text_height(FONTS["legend"]) + 0.06) * legend_rows  # a row: its text and the spacing
    bottom = axis_below + legend_height + 0.1
    width = max(4.2 * n, 8.8)  # 4.2 in a panel; one panel alone 8.8 in wide: room for its two-column legend
    fig, axes = plt.subplots(1, n, figsize=(width, top + PANEL_HEIGHT + bottom), squeeze=False, sharey=True)
    left = 0.2 + text_height(FONTS["label"], ylabel_text.count("\n") + 1) + 0.5  # y label and tick labels
    fixed_margins(fig, left=left, right=0.15, top=top, bottom=bottom, wspace=0.22)
    for ax, e in zip(axes[0], exps):
        for name in names[e]:
            c = curves[e][name]
            steps = np.asarray(c["steps"])
            m, lo, hi = next(bands)
            col = COLORS.get(name)
            ax.plot(steps, m, label=name, color=col, lw=1.6)
            ax.fill_between(steps, lo, hi, color=col, alpha=0.18, lw=0)
        if int(e) == 3 and change_at is not None:
            ax.axvline(change_at, color="grey", ls="--", lw=1.2, label=f"change of dynamics (step {change_at})")
        ax.set_title(TITLES.get(int(e), f"Experiment {e}"), fontsize=FONTS["title"])
        ax.set_xlabel("step", fontsize=FONTS["label"])
        ax.tick_params(labelsize=FONTS["tick"])
        ax.grid(ls=":", alpha=0.6)
    axes[0][0].set_ylabel(ylabel_text, fontsize=FONTS["label"])
    if value_range[0] is not None:
        axes[0][0].set_ylim(bottom=value_range[0])
    # one legend below the panels (never over a curve): the agents, the band, the change where drawn
    handles: dict[str, Any] = {}
    for ax in axes[0]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    how = "bootstrap over runs" if bootstrapped else "normal, from the standard error"
    band = f"line: mean over runs; shaded: its {100 * BAND_LEVEL:g} % CI ({how})"
    handles[band] = plt.Rectangle((0, 0), 1, 1, color="grey", alpha=0.3, lw=0)
    fig.legend(
        list(handles.values()),
        list(handles),
        loc="upper center",
        bbox_to_anchor=(0.5, (bottom - axis_below) / fig.get_figheight()),
        ncol=ncol,
        fontsize=FONTS["legend"],
        frameon=False,
        borderaxespad=0.0,
        borderpad=0.0,
    )
    return fig


def plot_panels(
    curves: dict,
    path,
    *,
    metric: str = "model_error",
    ylabel: str = "policy value error",
    change_at: int | None = None,
    dpi: int = DPI,
    value_range=(0.0, None),
) -> Path:
    """``curves[experiment][agent] = {"steps": (K,), metric: {"mean": (K,), "stderr": (K,)}}`` (the
    layout of ``results.json["experiments"][e]["agents"]``; experiment keys ints or the strings
    ``"1"``, ``"2"``, ``"3"``), one panel per experiment: each agent's mean over runs with a 95 %
    interval of the mean, a bootstrap over runs where ``metric`` has ``"per_run"`` curves (shape
    (runs, K)), else a normal interval from ``stderr``; clipped to ``value_range``. Written in the
    format of ``path``'s suffix (png, pdf or svg) at ``dpi``."""
    fig = panels_figure(curves, metric=metric, ylabel=ylabel, change_at=change_at, value_range=value_range)
    return _save(fig, Path(path), dpi)


def final_errors_figure(
    finals: dict, v_star: dict, *, fractions=(0.01, 0.02, 0.05, 0.10), ylabel: str = "final policy value error"
):
    """The figure of :func:`plot_final_errors` (a matplotlib ``Figure``, not written), laid out with
    fixed margins: the legend on the right of the panels."""
    exps = sorted(finals, key=lambda e: int(e))
    # 4.2 in a panel, and room for the legend on the right
    fig, axes = plt.subplots(1, len(exps), figsize=(4.2 * len(exps) + 3.2, 4.0), squeeze=False, sharey=True)
    # the agents' names run 30 degrees down to the left of their ticks: room below and between the
    # panels; two-line titles above; the legend in the right margin
    fixed_margins(fig, left=1.25, right=3.3, top=0.25 + text_height(FONTS["title"], 2), bottom=0.95, wspace=0.75)
    rng = np.random.default_rng(0)  # the sideways jitter only
    vmax = max(abs(float(v)) for v in v_star.values()) or 1.0
    floor = 1e-3 * vmax
    styles = ("-", "--", "-.", ":")
    for ax, e in zip(axes[0], exps):
        names = list(finals[e])
        for i, name in enumerate(names):
            x = np.asarray(finals[e][name], dtype=float)
            low = x < floor
            jit = i + rng.uniform(-0.18, 0.18, size=x.size)
            col = COLORS.get(name)
            ax.scatter(jit[~low], x[~low], s=18, color=col, alpha=0.8, lw=0)
            if low.any():
                ax.scatter(jit[low], np.full(low.sum(), floor), s=20, facecolors="none", edgecolors=col, lw=0.9)
            ax.plot([i - 0.28, i + 0.28], [max(x.mean(), floor)] * 2, color="black", lw=1.4)
        vs = abs(float(v_star[e]))
        for f, ls in zip(fractions, itertools.cycle(styles)):
            ax.axhline(f * vs, color="grey", ls=ls, lw=1.0, label=f"tol {100 * f:g} % of |V*| = {f * vs:.2f}")
        ax.set_yscale("log")
        ax.set_xticks(range(len(names)))
        ax.set_xticklabels(names, rotation=30, ha="right", fontsize=FONTS["tick"])
        ax.tick_params(axis="y", labelsize=FONTS["tick"])
        # on two lines: the panels are narrow, one-line titles would run into each other
        ax.set_title(TITLES.get(int(e), f"Experiment {e}").replace(": ", ":\n"), fontsize=FONTS["title"])
        ax.grid(axis="y", ls=":", alpha=0.5)
    axes[0][0].set_ylabel(textwrap.fill(ylabel, 26), fontsize=FONTS["label"])
    handles, labels = axes[0][-1].get_legend_handles_labels()
    handles += [
        plt.Line2D([], [], ls="", marker="o", ms=5, color="grey"),
        plt.Line2D([], [], ls="", marker="o", ms=5, mfc="none", color="grey"),
        plt.Line2D([], [], color="black", lw=1.4),
    ]
    labels += ["one run", f"a run below {floor:.2g} (axis floor)", "mean over runs"]
    right_edge = axes[0][-1].get_position().x1
    fig.legend(
        handles,
        labels,
        fontsize=FONTS["legend"],
        loc="center left",
        bbox_to_anchor=(right_edge + 0.1 / fig.get_figwidth(), 0.5),
        frameon=False,
        borderaxespad=0.0,
    )
    return fig


def plot_final_errors(
    finals: dict,
    v_star: dict,
    path,
    *,
    fractions=(0.01, 0.02, 0.05, 0.10),
    ylabel: str = "final policy value error",
    dpi: int = DPI,
) -> Path:
    """``finals[experiment][agent]`` = per-run final errors (non-negative); ``v_star[experiment]`` =
    |V*(s_I)|. One panel per experiment, a column of dots (one a run, jittered sideways) per agent on
    a log axis, and a dashed line at each tolerance ``fraction * |V*(s_I)|``. Errors below the
    axis' floor (1e-3 of |V*|, exact zeros included) are drawn on it as open markers. Written in
    the format of ``path``'s suffix (png, pdf or svg) at ``dpi``."""
    fig = final_errors_figure(finals, v_star, fractions=fractions, ylabel=ylabel)
    return _save(fig, Path(path), dpi)


def performance_profile(finals, taus, *, bootstrap: int = 1000, confidence: float = 0.95, seed: int = 0):
    """The share of runs whose final error is at most each ``tau`` (``finals`` per-run errors, in
    the units of ``taus``), with a percentile bootstrap band over runs (rliable's performance
    profile for one agent; stratified: each agent's runs are resampled on their own).
    Returns ``(share, low, high)``, arrays like ``taus``."""
    x = np.asarray(finals, dtype=float)
    t = np.asarray(taus, dtype=float)
    share = (x[:, None] <= t[None, :]).mean(axis=0)
    if x.size < 2:
        return share, share.copy(), share.copy()
    rng = np.random.default_rng(seed)
    # per resample, how many of its runs are at most each tau (one comparison for all resamples)
    reps = _count_at_most(x[rng.integers(x.size, size=(bootstrap, x.size))], t) / x.size
    lo, hi = np.quantile(reps, [(1 - confidence) / 2, (1 + confidence) / 2], axis=0)
    return share, lo, hi


def _count_at_most(rows: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Per row of ``rows`` (shape (R, n)), how many of its entries are at most each of ``t``: what
    ``np.searchsorted(np.sort(row), t, side="right")`` counts, as one comparison of shape
    (R, n, len(t)), summed (NaN is at most nothing in both)."""
    return (rows[:, :, None] <= t[None, None, :]).sum(axis=1)


def plot_performance_profiles(
    finals: dict,
    v_star: dict,
    path,
    *,
    exact: dict | None = None,
    default: float = 0.02,
    max_fraction: float = 0.10,
    bootstrap: int = 1000,
    dpi: int = DPI,
) -> Path:
    """One panel per experiment: for each agent the share of runs whose final error is at most tau
    (tau as a fraction of |V*(s_I)|, 0 .. ``max_fraction``) with a 95 % stratified-bootstrap band,
    a line at the ``default`` tolerance, and, in the legend, ``exact[experiment][agent]`` (runs
    ending on an exactly optimal policy, the reading that needs no tolerance) when given."""
    exps = sorted(finals)
    taus = np.linspace(0.0, max_fraction, 201)
    # legends under the panels (each names its own exactly-optimal shares), fonts as the panels'
    fig, axes = plt.subplots(1, len(exps), figsize=(4.6 * len(exps), 5.9), squeeze=False, sharey=True)
    for ax, e in zip(axes[0], exps):
        vs = abs(float(v_star[e])) or 1.0
        for name, x in finals[e].items():
            share, lo, hi = performance_profile(np.asarray(x, dtype=float) / vs, taus, bootstrap=bootstrap)
            col = COLORS.get(name)
            label = name
            if exact and name in exact.get(e, {}):
                k, n = exact[e][name]
                label += f" (exactly optimal {k}/{n})"
            ax.step(100 * taus, share, where="post", color=col, lw=1.6, label=label)
            ax.fill_between(100 * taus, lo, hi, step="post", color=col, alpha=0.15, lw=0)
        ax.axvline(100 * default, color="grey", ls="--", lw=1.0, label=f"default tolerance ({100 * default:g} %)")
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("τ (% of |V*(s_I)|)", fontsize=FONTS["label"])
        ax.set_title(TITLES.get(e, f"Experiment {e}"), fontsize=FONTS["title"])
        ax.tick_params(labelsize=FONTS["tick"])
        ax.grid(ls=":", alpha=0.5)
        ax.legend(fontsize=FONTS["legend"] - 1.5, loc="upper center", bbox_to_anchor=(0.5, -0.17), frameon=False)
    axes[0][0].set_ylabel("share of runs with final error ≤ τ", fontsize=FONTS["label"])
    width, height = fig.get_figwidth(), fig.get_figheight()
    fig.subplots_adjust(
        left=0.85 / width, right=1 - 0.2 / width, bottom=2.0 / height, top=1 - 0.4 / height, wspace=0.12
    )
    return _save(fig, Path(path), dpi, tight=False)


def plot_environment(mdp, path_states, path, *, shape=(5, 5), dpi: int = DPI) -> Path:
    """The grid world with noisy/negative/goal/start cells and the optimal path."""
    rows, cols = shape
    noisy = set(mdp.meta.get("noisy", []))
    negative = set(mdp.meta.get("negative", []))
    goal = mdp.meta.get("goal")
    R = np.asarray(mdp.R) if np.ndim(mdp.R) == 1 else np.asarray(mdp.R).max(axis=1)
    # a fixed layout: the grid in a square axes of 3.55 in, the legend in the 0.45 in below it
    fig = plt.figure(figsize=(3.7, 4.08))
    ax = fig.add_axes((0.075 / 3.7, 0.45 / 4.08, 3.55 / 3.7, 3.55 / 4.08))
    for s in range(rows * cols):
        r, c = divmod(s, cols)
        color = "#f4f4f4"
        if s in noisy:
            color = "#9ad69a"
        if s in negative:
            color = "#7a7a7a"
        if s == goal:
            color = "#ffd54f"
        ax.add_patch(plt.Rectangle((c, rows - 1 - r), 1, 1, facecolor=color, edgecolor="black", lw=0.8))
        label = "I" if s == mdp.start else ("G" if s == goal else "")
        ax.text(c + 0.08, rows - 1 - r + 0.8, str(s), fontsize=7, color="#333333")
        if label:
            ax.text(c + 0.78, rows - 1 - r + 0.72, label, ha="center", va="center", fontsize=13, weight="bold")
        if R[s] != 0:
            ax.text(c + 0.92, rows - 1 - r + 0.08, f"{R[s]:g}", ha="right", fontsize=7)
    xy = [(divmod(s, cols)[1] + 0.5, rows - 1 - divmod(s, cols)[0] + 0.5) for s in path_states]
    if len(xy) > 1:
        xs, ys = zip(*xy)
        ax.plot(xs, ys, color="#d32f2f", lw=2.2, marker="o", ms=4)
        for (x0, y0), (x1, y1) in itertools.pairwise(xy):
            ax.annotate("", xy=(x1, y1), xytext=(x0, y0), arrowprops=dict(arrowstyle="->", color="#d32f2f", lw=1.6))
    ax.set_xlim(0, cols)
    ax.set_ylim(0, rows)
    ax.set_aspect("equal")
    ax.axis("off")
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in ("#9ad69a", "#7a7a7a", "#ffd54f")]
    ax.legend(
        handles + [plt.Line2D([], [], color="#d32f2f", lw=2)],
        ["noisy", "negative (-0.1)", "goal (+1)", "optimal path (most likely)"],
        loc="upper center",
        bbox_to_anchor=(0.5, -0.01),
        ncol=2,
        fontsize=7,
        frameon=False,
    )
    return _save(fig, Path(path), dpi)
