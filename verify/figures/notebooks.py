"""The notebooks' figures (``notebooks/0*.ipynb``), drawn from the rows and records that
:mod:`verify.reporting.figures` computes (its tables call the checks; these functions only draw).

Figures are ``matplotlib.figure.Figure`` objects built without pyplot (no global state), with
mathtext labels and legends beside or below the axes (never over the curves); :func:`to_png`
renders one at :data:`NOTEBOOK_DPI` (150, print quality).
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from verify.reporting.numbers import format_number

__all__ = [
    "NOTEBOOK_DPI",
    "ZETA",
    "plot_estimator_convergence",
    "plot_final_errors",
    "plot_learner_rates",
    "plot_lemma1_constant",
    "plot_variance_calibration",
    "to_png",
]

#: resolution of the notebooks' figures (print quality)
NOTEBOOK_DPI = 150
ZETA = r"|\langle\hat\zeta\rangle|"


def to_png(fig, dpi: int = NOTEBOOK_DPI) -> bytes:
    """PNG bytes of a figure at ``dpi`` (default :data:`NOTEBOOK_DPI`), tight box."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return buf.getvalue()


def _figure(w: float, h: float, ncols: int = 1):
    from matplotlib.figure import Figure  # lazy: matplotlib is heavy, only for drawing

    fig = Figure(figsize=(w, h), layout="constrained")
    axes = [fig.add_subplot(1, ncols, i + 1) for i in range(ncols)]
    return fig, axes


def _legends_below(axes, ncol: int = 1) -> None:
    """Each panel's legend under it (never over a curve), and a light grid."""
    for a in axes:
        a.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=ncol)
        a.grid(alpha=0.3)


def _plain_log_ticks(ax, ns) -> None:
    """A log x axis with ticks at the n of the data (at most 8, spread), as plain integers: no
    minor tick labels (matplotlib's 2x10^1, 3x10^1, ... run into each other)."""
    from matplotlib.ticker import (  # lazy: matplotlib is heavy
        FixedLocator,
        NullFormatter,
        NullLocator,
        StrMethodFormatter,
    )

    ns = [int(v) for v in ns]
    if len(ns) > 8:
        ns = [ns[i] for i in np.linspace(0, len(ns) - 1, 8).round().astype(int)]
    ax.xaxis.set_major_locator(FixedLocator(ns))
    ax.xaxis.set_major_formatter(StrMethodFormatter("{x:.0f}"))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.xaxis.set_minor_formatter(NullFormatter())


def plot_lemma1_constant(rows: Sequence[Mapping[str, Any]]):
    """``n^2 <zeta_hat> / (k C1)`` against n per row: 1 is Lemma 1's constant; colour by
    distribution, marker and line style by prior; the grey band is within 10% of the constant."""
    fig, (ax,) = _figure(7.2, 4.4)
    dists = list(dict.fromkeys(r["p"] for r in rows))
    priors = list(dict.fromkeys(r["prior"] for r in rows))
    styles = ["o-", "s--", "^:", "D-."]
    ax.axhspan(0.9, 1.1, color="0.85", lw=0, label="within 10% of $kC_1$")
    ax.axhline(1.0, color="k", lw=1, label="$n^2\\langle\\hat\\zeta\\rangle = kC_1$")
    for row in rows:
        curve = row["result"].details["curves"][row["result"].claim]
        n = np.array([c["n"] for c in curve], float)
        y = np.array([c["n2_mean"] for c in curve], float) / float(row["kC1"])
        ax.semilogx(
            n,
            y,
            styles[priors.index(row["prior"]) % len(styles)],
            ms=4,
            lw=1.3,
            # colour by row (the colour cycle), marker and line style by prior
            color=f"C{rows.index(row) % 10}" if len(dists) == 1 else f"C{dists.index(row['p']) % 10}",
            label=f"{row['p']}, prior {row['prior']:g} ($kC_1={format_number(row['kC1'], 3)}$)",
        )
    _plain_log_ticks(ax, sorted({c["n"] for row in rows for c in row["result"].details["curves"][row["result"].claim]}))
    ax.set_xlabel("$n$ (observations)")
    ax.set_ylabel("$n^2\\langle\\hat\\zeta\\rangle\\,/\\,kC_1$")
    ax.set_title("Lemma 1's constant: $n^2\\langle\\hat\\zeta\\rangle \\to kC_1$", fontsize=10)
    ax.legend(fontsize=7.5, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    ax.grid(alpha=0.3)
    return fig


def plot_variance_calibration(rows: Sequence[Mapping[str, Any]], *, claims: tuple[str, str, str]):
    """Left: ``Var CV / <nu>`` (eq. 11, solid) and ``Var zeta_hat / 2<nu>`` (eq. 12, dotted)
    against n, bound 1. Right: Lemma 3's worst-case false-known rate against n at the smallest
    delta of each case (the paper's margin), that delta dashed. Legends below the panels.
    ``claims``: the names of the eq. 11, eq. 12 and Lemma 3 claims (the keys of ``row["results"]``)."""
    cv, zeta, calib = claims
    fig, (a1, a2) = _figure(10.0, 4.6, ncols=2)
    deltas: set = set()
    for i, row in enumerate(rows):
        res = row["results"]
        color = f"C{i % 10}"
        if cv in res:
            c = res[cv].details["curves"][cv]
            a1.loglog([r["n"] for r in c], [r["ratio"] for r in c], "o-", ms=4, lw=1.3, color=color,
                      label=f"{row['case']}: eq. 11")  # fmt: skip
        if zeta in res:
            c = res[zeta].details["curves"][zeta]
            a1.loglog([r["n"] for r in c], [r["ratio"] for r in c], "s:", ms=4, lw=1.3, color=color,
                      label=f"{row['case']}: eq. 12")  # fmt: skip
        if calib in res:
            c = [r for r in res[calib].details["curves"][calib] if r["margin"] == "paper"]
            d0 = min(r["delta"] for r in c)
            pts = sorted((r["n"], r["false_known_rate"]) for r in c if r["delta"] == d0)
            a2.semilogx([x for x, _ in pts], [f for _, f in pts], "o-", ms=4, lw=1.3, color=color,
                        label=f"{row['case']} ({res[calib].verdict})")  # fmt: skip
            deltas.add(d0)
    a1.axhline(1.0, color="k", lw=1, ls="--", label="bound (ratio = 1)")
    a1.set_xlabel("$n$ (observations)")
    a1.set_ylabel("variance / bound")
    a1.set_title(
        r"eq. 11: $\mathrm{Var}\,CV/\langle\nu\rangle$; eq. 12: $\mathrm{Var}\,\hat\zeta/2\langle\nu\rangle$",
        fontsize=10,
    )
    for d0 in sorted(deltas):
        a2.axhline(d0, color="k", ls="--", lw=1, label=rf"$\delta = {d0:g}$ (above it: fails)")
    a2.set_xlabel("$n$ (observations)")
    a2.set_ylabel(r"false-known rate at $\epsilon^*$")
    a2.set_title(r"Lemma 3: $P(\mathrm{known}\ \mathrm{and}\ |\langle\hat\zeta\rangle| \geq \epsilon^*)$", fontsize=10)
    _legends_below((a1, a2), ncol=2)
    return fig


def plot_learner_rates(
    statuses_by_learner: Mapping[str, Sequence[Any]], case: str = "rate-binary", *, checks: tuple[str, str]
):
    """``|<zeta_hat>|`` (left) and ``E||T_hat - T||_1`` (right) against n on one case, per learner,
    from the records of :func:`~verify.check_learner`, with slope references ``n^-2`` (left) and
    ``n^-1/2`` (right) through the first learner's last point. Legends below the panels.
    ``checks``: the record names (before ``[case]``) of Lemma 1's rate and of Lemma 2."""
    rate_check, error_check = checks
    fig, (a1, a2) = _figure(10.0, 4.6, ncols=2)
    ref1 = ref2 = None
    for i, (label, sts) in enumerate(statuses_by_learner.items()):
        by = {s.check: s for s in sts}
        color = f"C{i % 10}"
        r1 = by.get(f"{rate_check}[{case}]")
        if r1 is not None and r1.result is not None:
            c = r1.result.details["curves"][r1.result.claim]
            n = np.array([r["n"] for r in c], float)
            m = np.array([r["abs_mean"] for r in c], float)
            ok = m > 0
            slope = format_number(float(r1.result.statistic), 2)
            a1.loglog(n[ok], m[ok], "o-", ms=4, lw=1.3, color=color, label=f"{label}: $n^{{{slope}}}$, {r1.status}")
            if ref1 is None and ok.any():
                ref1 = (n[ok], m[ok][-1] * (n[ok] / n[ok][-1]) ** -2.0)
        r2 = by.get(f"{error_check}[{case}]")
        if r2 is not None and r2.result is not None:
            c = r2.result.details["curves"][r2.result.claim]
            n2 = np.array([r["n"] for r in c], float)
            e = np.array([r["mean_l1_error"] for r in c], float)
            a2.loglog(n2, e, "o-", ms=4, lw=1.3, color=color, label=f"{label}: {r2.status}")
            if ref2 is None and len(n2):
                ref2 = (n2, 3.0 * e[-1] * (n2 / n2[-1]) ** -0.5)
    if ref1 is not None:
        a1.loglog(*ref1, color="k", ls=(0, (5, 3)), lw=1.2, label="slope $n^{-2}$ (reference)")
    if ref2 is not None:
        a2.loglog(*ref2, color="k", ls=(0, (5, 3)), lw=1.2, label=r"slope $n^{-1/2}$ (reference, offset $\times 3$)")
    a1.set_xlabel("$n$ (observations)")
    a1.set_ylabel(f"${ZETA}$")
    a1.set_title(f"Lemma 1: the rate ({case})", fontsize=10)
    a2.set_xlabel("$n$ (observations)")
    a2.set_ylabel(r"$E\,\|\hat T - T\|_1$")
    a2.set_title(f"Lemma 2: the model error ({case})", fontsize=10)
    _legends_below((a1, a2), ncol=1)
    return fig


def plot_final_errors(results: Mapping[str, Any], metric: str = "model_error"):
    """The final error behind each claim's verdict of ``zeta-verify experiments`` (its results.json):
    one panel per experiment, per agent the mean final error over runs with its 95% bootstrap
    interval (the claims' own), and the tolerance (2% of |V*(s_I)|) dashed. Log x axis."""
    exps = sorted(results["experiments"], key=int)
    fig, axes = _figure(3.6 * len(exps), 3.4, ncols=len(exps))
    for ax, e in zip(axes, exps):
        seen: dict[str, Mapping[str, Any]] = {}
        tol = math.nan
        for c in results["experiments"][e]["claims"][metric]:
            for r in c["per_agent"]:
                seen.setdefault(r["agent"], r)
                tol = float(r["tol"])
        agents = list(seen)
        y = np.arange(len(agents))
        m = np.array([float(seen[a]["final_error_mean"]) for a in agents])
        lo = np.array([float(seen[a]["ci_low"]) for a in agents])
        hi = np.array([float(seen[a]["ci_high"]) for a in agents])
        ax.errorbar(m, y, xerr=[m - lo, hi - m], fmt="o", color="C0", capsize=3, label="mean, 95% bootstrap CI")
        if math.isfinite(tol):
            ax.axvline(tol, color="k", ls="--", lw=1, label=f"tolerance {format_number(tol, 2)}")
        ax.set_yticks(y, agents)
        ax.set_xscale("log")
        ax.set_xlabel("final error (last 10% of the steps)")
        ax.set_title(f"Experiment {e}", fontsize=10)
        ax.grid(alpha=0.3, axis="x")
        ax.invert_yaxis()
    axes[0].legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.28), ncol=1)
    return fig


def plot_estimator_convergence(
    statuses_by_estimator: Mapping[str, Sequence[Any]],
    rate_case: str = "rate-binary",
    calib_case: str = "calib-three",
    delta: float = 0.05,
    *,
    checks: tuple[str, str, str],
):
    """Three panels side by side, one line per estimator, from the records of
    :func:`~verify.check_estimator`: ``n^2 <zeta_hat>`` against n (Lemma 1: it levels off when
    ``<zeta_hat> = O(1/n^2)``; the paper's limit is ``k C1``), ``Var zeta_hat / (2 <nu>)`` against n
    (eq. 12: at most 1) on ``rate_case``, and the false-known rate of Lemma 3 at ``delta`` (paper
    margin) against n on ``calib_case`` (at most ``delta``). Missing checks leave a panel's line out.
    ``checks``: the record names (before ``[case]``) of Lemma 1's rate, eq. 12 and Lemma 3."""
    rate_check, variance_check, calib_check = checks
    from matplotlib.ticker import NullFormatter  # lazy: matplotlib is heavy, only for drawing

    fig, (a1, a2, a3) = _figure(12.0, 4.6, ncols=3)
    # distinct markers and dashes: estimators that share zeta_hat (or a rate of 0) draw on top of each other
    styles = [dict(marker=m, ls=l, ms=ms, mfc="none") for m, l, ms in (("o", "-", 8), ("s", "--", 5.5), ("^", ":", 4))]
    for i, (label, sts) in enumerate(statuses_by_estimator.items()):
        st = styles[i % len(styles)]
        by = {s.check: s for s in sts}
        r1 = by.get(f"{rate_check}[{rate_case}]")
        if r1 is not None and r1.result is not None:
            c = r1.result.details["curves"][r1.result.claim]
            a1.semilogx([r["n"] for r in c], [r["n2_mean"] for r in c], lw=1.2, **st, label=f"{label}: {r1.status}")
        r2 = by.get(f"{variance_check}[{rate_case}]")
        if r2 is not None and r2.result is not None:
            c = r2.result.details["curves"][r2.result.claim]
            a2.loglog([r["n"] for r in c], [r["ratio"] for r in c], lw=1.2, **st, label=f"{label}: {r2.status}")
        r3 = by.get(f"{calib_check}[{calib_case}]")
        if r3 is not None and r3.result is not None:
            c = [
                r
                for r in r3.result.details["curves"][r3.result.claim]
                if r["margin"] == "paper" and r["delta"] == delta
            ]
            a3.semilogx(
                [r["n"] for r in c], [r["false_known_rate"] for r in c], lw=1.2, **st, label=f"{label}: {r3.status}"
            )
    a2.axhline(1.0, color="k", ls="--", lw=0.8, label="bound 1")
    a3.axhline(delta, color="k", ls="--", lw=0.8, label=rf"$\delta$ = {delta:g}")
    a1.axhline(0.0, color="0.5", lw=0.5)
    a1.set_ylabel(r"$n^2\langle\hat\zeta\rangle$")
    a1.set_title(f"Lemma 1 ({rate_case})", fontsize=10)
    a2.set_ylabel(r"$\mathrm{Var}\,\hat\zeta\;/\;(2\langle\nu\rangle)$")
    a2.set_title(f"eq. 12 ({rate_case})", fontsize=10)
    a3.set_ylabel("false-known rate")
    a3.set_title(f"Lemma 3, paper margin ({calib_case})", fontsize=10)
    for a in (a1, a2, a3):
        a.set_xlabel("$n$ (observations)")
        a.xaxis.set_minor_formatter(NullFormatter())
    _legends_below((a1, a2, a3))
    return fig
