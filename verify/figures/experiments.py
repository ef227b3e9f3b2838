"""The figures of ``zeta-verify experiments`` (matplotlib, Agg backend, PNG files).

* :func:`plot_panels` -- one panel per experiment, each agent's mean policy value error with a
  +/- one standard deviation band across runs (the layout of the paper's Figure 1(b)-(d)).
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

import matplotlib.pyplot as plt
import numpy as np

from verify.running.store import atomic_write_bytes

__all__ = [
    "COLORS",
    "DPI",
    "TITLES",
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


def _save(fig, path: Path, dpi: int = DPI, tight: bool = True) -> Path:
    buf = io.BytesIO()
    # a tight bounding box draws the figure twice; the panels set their margins instead
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight" if tight else None)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def plot_panels(
    curves: dict,
    path,
    *,
    metric: str = "model_error",
    ylabel: str = "policy value error",
    change_at: int | None = None,
    dpi: int = DPI,
) -> Path:
    """``curves[experiment][agent] = {"steps": (K,), metric: {"mean": (K,), "std": (K,)}}`` (the
    layout of ``results.json["experiments"][e]["agents"]``), one panel per experiment."""
    exps = sorted(curves)
    fig, axes = plt.subplots(1, len(exps), figsize=(5.2 * len(exps), 4.0), squeeze=False, sharey=True)
    for ax, e in zip(axes[0], exps):
        for name, c in curves[e].items():
            steps = np.asarray(c["steps"])
            m = np.asarray(c[metric]["mean"], dtype=float)
            sd = np.asarray(c[metric]["std"], dtype=float)
            col = COLORS.get(name)
            ax.plot(steps, m, label=name, color=col, lw=1.4)
            ax.fill_between(steps, m - sd, m + sd, color=col, alpha=0.15, lw=0)
        if e == 3 and change_at is not None:
            ax.axvline(change_at, color="grey", ls="--", lw=1, label=f"change of dynamics (step {change_at})")
        ax.set_title(TITLES.get(e, f"Experiment {e}"), fontsize=10)
        ax.set_xlabel("step")
        ax.grid(ls=":", alpha=0.6)
    axes[0][0].set_ylabel(ylabel + " (mean ± std)")
    # one legend below the panels (never over a curve): the agents, and the change where drawn
    handles: dict[str, Any] = {}
    for ax in axes[0]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.set_figheight(fig.get_figheight() + 0.5)
    fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    width, height = fig.get_figwidth(), fig.get_figheight()  # margins in inches: the y label, ticks, legend
    fig.subplots_adjust(
        left=0.8 / width, right=1 - 0.1 / width, bottom=1.0 / height, top=1 - 0.35 / height, wspace=0.06
    )
    return _save(fig, Path(path), dpi, tight=False)


def plot_final_errors(
    finals: dict,
    v_star: dict,
    path,
    *,
    fractions=(0.01, 0.02, 0.05, 0.10),
    ylabel: str = "final policy value error",
    dpi: int = 110,
) -> Path:
    """``finals[experiment][agent]`` = per-run final errors (non-negative); ``v_star[experiment]`` =
    |V*(s_I)|. One panel per experiment, a column of dots (one a run, jittered sideways) per agent on
    a log axis, and a dashed line at each tolerance ``fraction * |V*(s_I)|``. Errors below the
    axis' floor (1e-3 of |V*|, exact zeros included) are drawn on it as open markers."""
    exps = sorted(finals)
    fig, axes = plt.subplots(1, len(exps), figsize=(4.6 * len(exps), 4.2), squeeze=False, sharey=True)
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
            ax.scatter(jit[~low], x[~low], s=14, color=col, alpha=0.8, lw=0)
            if low.any():
                ax.scatter(jit[low], np.full(low.sum(), floor), s=16, facecolors="none", edgecolors=col, lw=0.8)
            ax.plot([i - 0.28, i + 0.28], [max(x.mean(), floor)] * 2, color="black", lw=1.2)
        vs = abs(float(v_star[e]))
        for f, ls in zip(fractions, itertools.cycle(styles)):
            ax.axhline(f * vs, color="grey", ls=ls, lw=0.9, label=f"tol {100 * f:g} % of |V*| = {f * vs:.2f}")
        ax.set_yscale("log")
        ax.set_xticks(range(len(names)))
        ax.set_xticklabels(names, rotation=30, ha="right", fontsize=8)
        ax.set_title(TITLES.get(e, f"Experiment {e}"), fontsize=10)
        ax.grid(axis="y", ls=":", alpha=0.5)
    axes[0][0].set_ylabel(ylabel)
    handles, labels = axes[0][-1].get_legend_handles_labels()
    handles += [
        plt.Line2D([], [], ls="", marker="o", ms=4, color="grey"),
        plt.Line2D([], [], ls="", marker="o", ms=4, mfc="none", color="grey"),
        plt.Line2D([], [], color="black", lw=1.2),
    ]
    labels += ["one run", f"a run below {floor:.2g} (axis floor)", "mean over runs"]
    axes[0][-1].legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    # margins in inches (the y label; the rotated agent names; the legend on the right), as
    # plot_panels: no tight bounding box, so the figure is drawn once
    width, height = fig.get_figwidth(), fig.get_figheight()
    fig.subplots_adjust(
        left=0.75 / width, right=1 - 2.0 / width, bottom=0.85 / height, top=1 - 0.35 / height, wspace=0.15
    )
    return _save(fig, Path(path), dpi, tight=False)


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
    xs = np.sort(x[rng.integers(x.size, size=(bootstrap, x.size))], axis=1)
    reps = np.stack([np.searchsorted(row, t, side="right") for row in xs]) / x.size
    lo, hi = np.quantile(reps, [(1 - confidence) / 2, (1 + confidence) / 2], axis=0)
    return share, lo, hi


def plot_performance_profiles(
    finals: dict,
    v_star: dict,
    path,
    *,
    exact: dict | None = None,
    default: float = 0.02,
    max_fraction: float = 0.10,
    bootstrap: int = 1000,
    dpi: int = 110,
) -> Path:
    """One panel per experiment: for each agent the share of runs whose final error is at most tau
    (tau as a fraction of |V*(s_I)|, 0 .. ``max_fraction``) with a 95 % stratified-bootstrap band,
    a line at the ``default`` tolerance, and, in the legend, ``exact[experiment][agent]`` (runs
    ending on an exactly optimal policy, the reading that needs no tolerance) when given."""
    exps = sorted(finals)
    taus = np.linspace(0.0, max_fraction, 201)
    fig, axes = plt.subplots(1, len(exps), figsize=(4.6 * len(exps), 4.0), squeeze=False, sharey=True)
    for ax, e in zip(axes[0], exps):
        vs = abs(float(v_star[e])) or 1.0
        for name, x in finals[e].items():
            share, lo, hi = performance_profile(np.asarray(x, dtype=float) / vs, taus, bootstrap=bootstrap)
            col = COLORS.get(name)
            label = name
            if exact and name in exact.get(e, {}):
                k, n = exact[e][name]
                label += f" (exactly optimal {k}/{n})"
            ax.step(100 * taus, share, where="post", color=col, lw=1.4, label=label)
            ax.fill_between(100 * taus, lo, hi, step="post", color=col, alpha=0.15, lw=0)
        ax.axvline(100 * default, color="grey", ls="--", lw=0.9)
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("tau (% of |V*(s_I)|)")
        ax.set_title(TITLES.get(e, f"Experiment {e}"), fontsize=10)
        ax.grid(ls=":", alpha=0.5)
        ax.legend(fontsize=6.5, loc="lower right", frameon=False)
    axes[0][0].set_ylabel("share of runs with final error <= tau")
    width, height = fig.get_figwidth(), fig.get_figheight()
    fig.subplots_adjust(left=0.75 / width, right=1 - 0.2 / width, bottom=0.6 / height, top=1 - 0.35 / height)
    return _save(fig, Path(path), dpi, tight=False)


def plot_environment(mdp, path_states, path, *, shape=(5, 5)) -> Path:
    """The grid world with noisy/negative/goal/start cells and the optimal path."""
    rows, cols = shape
    noisy = set(mdp.meta.get("noisy", []))
    negative = set(mdp.meta.get("negative", []))
    goal = mdp.meta.get("goal")
    R = np.asarray(mdp.R) if np.ndim(mdp.R) == 1 else np.asarray(mdp.R).max(axis=1)
    fig, ax = plt.subplots(figsize=(4.6, 4.6))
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
    return _save(fig, Path(path))
