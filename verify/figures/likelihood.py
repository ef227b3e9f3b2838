"""Figures of the likelihood claims: ``n^2 <zeta_hat>`` against the predicted constant
``(k/2) tr(J^-1 K)``, and eqs. 11-12's variance ratios, drawn from the rows of the checks
(``details["curves"]`` of a result, as plain dicts). Built without pyplot (no global state)."""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["likelihood_figures", "plot_likelihood_convergence", "plot_likelihood_variance"]


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=150, bbox_inches="tight")
    return buf.getvalue()


def _figure(w: float, h: float, ncols: int = 1):
    from matplotlib.figure import Figure  # lazy: matplotlib is heavy

    fig = Figure(figsize=(w, h), layout="constrained")
    return fig, [fig.add_subplot(1, ncols, i + 1) for i in range(ncols)]


def plot_likelihood_convergence(curves: Mapping[str, Sequence[Mapping[str, Any]]], z: float = 1.96):
    """``n^2 <zeta_hat> / ((k/2) tr(J^-1 K))`` against n, one curve per case (``label -> rows`` with
    ``n``, ``n2_mean_zeta_hat``, ``se``, ``predicted_limit``), with its interval (``z`` standard
    errors); 1 is the predicted constant, the grey band within 5% of it. Legend beside the axes."""
    fig, (ax,) = _figure(7.6, 4.4)
    ax.axhspan(0.95, 1.05, color="0.85", lw=0, label="within 5% of $(k/2)\\,\\mathrm{tr}(J^{-1}K)$")
    ax.axhline(1.0, color="k", lw=1)
    for i, (label, rows) in enumerate(curves.items()):
        n = np.array([r["n"] for r in rows], float)
        lim = np.array([r["predicted_limit"] for r in rows], float)
        y = np.array([r["n2_mean_zeta_hat"] for r in rows], float) / lim
        se = np.array([r["se"] for r in rows], float) / lim
        colour = f"C{i % 10}"
        ax.fill_between(n, y - z * se, y + z * se, color=colour, alpha=0.18, lw=0)
        ax.semilogx(n, y, "o-", ms=4, lw=1.3, color=colour, label=f"{label} (limit {lim[0]:.4g})")
    ax.set_yscale("log")  # the small-n values are several times the limit
    ax.set_xlabel("$n$ (observations)")
    ax.set_ylabel("$n^2\\langle\\hat\\zeta\\rangle\\,/\\,(k/2)\\,\\mathrm{tr}(J^{-1}K)$")
    ax.set_title("Lemma 1's constant for likelihood learners (Takeuchi)", fontsize=10)
    ax.legend(fontsize=7.5, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    ax.grid(alpha=0.3)
    return fig


def plot_likelihood_variance(curves: Mapping[str, Mapping[str, Sequence[Mapping[str, Any]]]]):
    """Eq. 11 (``Var CV / <nu>``, left) and eq. 12 (``Var zeta_hat / 2<nu>``, right) against n per case
    (``label -> {"cv": rows, "zeta": rows}``, rows with ``n`` and ``ratio``); the bound is 1."""
    fig, axes = _figure(10.0, 4.2, ncols=2)
    for i, (label, parts) in enumerate(curves.items()):
        for ax, key in zip(axes, ("cv", "zeta")):
            rows = parts.get(key) or ()
            if rows:
                ax.loglog(
                    [r["n"] for r in rows], [r["ratio"] for r in rows], "o-", ms=4, color=f"C{i % 10}", label=label
                )
    for ax, title in zip(axes, ("eq. 11: Var CV / <nu>", "eq. 12: Var zeta_hat / (2 <nu>)")):
        ax.axhline(1.0, color="k", lw=1, ls="--", label="bound 1")
        ax.set_xlabel("$n$")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2)
    return fig


def likelihood_figures(by_claim: Mapping[str, Mapping[str, Any]]) -> dict[str, bytes]:
    """The figures of one case's likelihood checks (``claim name -> check dict``): the convergence of
    ``n^2 <zeta_hat>`` from the check whose curves hold ``n2_mean_zeta_hat`` rows."""
    out: dict[str, bytes] = {}
    for check in by_claim.values():
        for rows in (check.get("details", {}).get("curves") or {}).values():
            if rows and "n2_mean_zeta_hat" in rows[0]:
                out["likelihood_constant"] = _png(plot_likelihood_convergence({check["case"]["name"]: rows}))
    return out
