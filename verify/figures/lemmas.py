"""The figures of the built-in lemma claims, drawn from their checks' dicts (a results.json entry or
``CheckResult.to_dict()``): one figure per case and kind, ``lemma1`` (log-log |<zeta_hat>| against n
with its CI band where the values are estimated, the fitted exponent on the asymptotic range, a
dashed n^-2 reference and the predicted k*C1/n^2), ``variance`` (the eq. 11 and eq. 12 ratios
against n, bound at 1), ``calibration`` (Lemma 3: false-known rate against delta; coverage of both
margins against Phi(alpha)) and ``certificate`` (Lemma 2: error against |<zeta_hat>| and eps'(eps));
and the overlays, several Lemma 1 cases in one convergence figure.

The ``*_figures(checks_by_claim)`` functions are what the built-in claims attach as
``Claim.figures``; each renders through :func:`verify.figures.render.figure_bytes`, in the format and
dpi of the render in progress. Pure: nothing here writes a file but :func:`write_overlays`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from verify.figures.render import (
    DEFAULT_DPI,
    FIGSIZE,
    WIDE_FIGSIZE,
    as_float,
    draws_kinds,
    figure_bytes,
    figure_extension,
    fixed_margins,
    pyplot,
    render_settings,
    short_number,
    text_height,
)
from verify.reporting.numbers import format_number
from verify.running.store import atomic_write_bytes

__all__ = [
    "OVERLAY_FIELDS",
    "OVERLAY_MAX_CASES",
    "ZETA",
    "calibration_figures",
    "case_subtitle",
    "certificate_figures",
    "check_overlay",
    "eq11_figures",
    "lemma1_figures",
    "overlay_figures",
    "overlay_groups",
    "variance_figures",
    "write_overlays",
]

_num = as_float
_g = short_number


def case_subtitle(case: Mapping) -> str:
    """``p = (...), prior a, k = K`` of a case (mathtext), for a title's second line; a case with a
    progress estimator shows the estimator's class in place of the prior."""
    p = case.get("p")
    parts = []
    if isinstance(p, (list, tuple)) and p:
        shown = ", ".join(format_number(_num(x), decimals=2) for x in p[:6])
        parts.append(f"$p=({shown}{', …' if len(p) > 6 else ''})$")
    if case.get("estimator"):  # a progress estimator under test: its class, not the case's prior
        parts.append(str(case["estimator"]).split("(")[0].replace("$", ""))
    elif case.get("prior") is not None:
        parts.append(f"prior ${_g(case['prior'])}$")
    if case.get("k") is not None:
        parts.append(f"$k={case['k']}$")
    return ", ".join(parts)


def _title(ax, what: str, chk: dict, verdict: str | None = None) -> int:
    """Set ``ax``'s title (the claim, the case and its subtitle); returns its number of lines."""
    case = chk.get("case") or {}
    head = f"{what} — {case.get('name', '?')}" + (f" ({verdict})" if verdict else "")
    sub = case_subtitle(case)
    ax.set_title(head + ("\n" + sub if sub else ""), fontsize=10)
    return 2 if sub else 1


#: the margins of a lemma figure drawn in a fixed layout, inches: the y label and its tick labels
#: on the left, the tick labels and the x label below (matplotlib's default 10 pt text)
_LEFT, _RIGHT, _BELOW = 0.85, 0.2, 0.62


def _title_margin(lines: int) -> float:
    """Inches above the axes for a title of ``lines`` lines at 10 pt (mathtext is taller)."""
    return 0.1 + text_height(10, lines) + 0.03 * lines


def _legend(ax, **kw) -> None:
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**{"fontsize": 8, "framealpha": 0.9, **kw})


ZETA = r"|\langle\hat\zeta\rangle|"


def _plot_lemma1(chk: dict) -> bytes:
    plt = pyplot()
    rows = chk["details"]["curves"][chk["claim"]]
    n = np.array([r["n"] for r in rows], float)
    m = np.array([_num(r["abs_mean"]) for r in rows])
    lo = np.array([_num(r["ci_low"]) for r in rows])
    hi = np.array([_num(r["ci_high"]) for r in rows])
    fig, ax = plt.subplots(figsize=FIGSIZE, layout="constrained")
    ok = np.isfinite(m) & (m > 0)
    exact = all(str(r.get("method", "")).startswith("exact") for r in rows)
    ax.loglog(n[ok], m[ok], "o-", ms=5, color="C0", zorder=4, label=f"${ZETA}$" + (" (exact)" if exact else ""))
    # a band only where the interval has width: exact values have none
    band_lo = np.where(np.sign(lo) == np.sign(hi), np.minimum(np.abs(lo), np.abs(hi)), np.nan)
    band_hi = np.maximum(np.abs(lo), np.abs(hi))
    bok = ok & np.isfinite(band_hi) & np.isfinite(lo) & (lo < hi)
    if bok.any():
        ax.fill_between(
            n[bok],
            np.where(np.isfinite(band_lo[bok]), band_lo[bok], m[bok] * 1e-3),
            band_hi[bok],
            color="C0",
            alpha=0.2,
            lw=0,
            label="CI",
        )
    d = chk["details"]
    rng = d.get("asymptotic_range")
    slope = _num(chk["statistic"])
    if rng and math.isfinite(slope) and "fit_intercept" in d:
        xs = np.array(rng, float)
        ax.loglog(
            xs,
            np.exp(_num(d["fit_intercept"])) * xs**slope,
            "-",
            color="C1",
            lw=7,
            alpha=0.35,
            solid_capstyle="butt",
            zorder=2,  # a wide pale stroke under the points: the fit never hides them
            label=f"fit on $n\\geq{int(min(xs))}$: $n^{{{format_number(slope, decimals=2)}}}$ ({chk['verdict']})",
        )
    const = d.get("constant", {})
    if const.get("status") == "applicable" and _num(const.get("kC1")) > 0:
        ax.loglog(
            n,
            _num(const["kC1"]) / n**2,
            ls="--",
            marker="D",
            ms=5,
            mfc="none",
            color="C2",
            lw=1.4,
            zorder=5,  # dashed with open diamonds at each n: told apart from the points and the fit
            label=f"$kC_1/n^2$ ($kC_1={_g(const['kC1'])}$)",
        )
    if ok.any():
        # slope -2 through 3x the last point: parallel to, never on top of, the fit
        j = np.flatnonzero(ok)[-1]
        ax.loglog(
            n,
            3.0 * m[j] * (n / n[j]) ** -2.0,
            ls=(0, (1, 2)),
            color="C3",
            lw=1.6,
            zorder=3,
            label="$n^{-2}$ reference (offset $\\times 3$)",
        )
    else:
        ax.set_yscale("linear")
        ax.text(0.5, 0.5, r"no finite non-zero $\langle\hat\zeta\rangle$", transform=ax.transAxes, ha="center")
    ax.set_xlabel("$n$ (observations)")
    ax.set_ylabel(f"${ZETA}$")
    _title(ax, "Lemma 1", chk)
    _legend(ax, loc="best")
    return figure_bytes(fig)


def _plot_variance(chks: dict[str, dict], claims: tuple[str, str]) -> bytes:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=FIGSIZE)  # a fixed layout (drawn once): the margins are set below
    drawn = False
    labels = zip(
        claims,
        (
            r"eq. 11: $\mathrm{Var}\,\mathrm{CV} / \langle\nu\rangle$",
            r"eq. 12: $\mathrm{Var}\,\hat\zeta / 2\langle\nu\rangle$",
        ),
    )
    for j, (claim, label) in enumerate(labels):
        if claim not in chks:
            continue
        rows = chks[claim]["details"]["curves"][claim]
        n = np.array([r["n"] for r in rows], float)
        r_ = np.array([_num(r["ratio"]) for r in rows])
        lo = np.array([_num(r["ci_low"]) for r in rows])
        hi = np.array([_num(r["ci_high"]) for r in rows])
        fin = np.isfinite(r_) & np.isfinite(lo) & np.isfinite(hi)
        if not fin.any():
            continue
        drawn = True
        lab = f"{label} ({chks[claim]['verdict']})"
        if (lo[fin] < hi[fin]).any():
            ax.errorbar(
                n[fin],
                r_[fin],
                yerr=[np.clip(r_[fin] - lo[fin], 0, None), np.clip(hi[fin] - r_[fin], 0, None)],
                fmt="o-",
                color=f"C{j}",
                capsize=3,
                label=lab + ", CI",
            )
        else:  # exact ratios: no interval to draw
            ax.plot(n[fin], r_[fin], "o-", color=f"C{j}", label=lab + ", exact")
    ax.axhline(1.0, color="k", lw=1, ls="--", label="bound (ratio = 1)")
    if drawn:
        ax.set_xscale("log")
    else:
        ax.text(0.5, 0.5, "ratios undefined (infinite moments)", transform=ax.transAxes, ha="center")
    ax.set_xlabel("$n$ (observations)")
    ax.set_ylabel("ratio to the bound")
    lines = _title(ax, "eqs. 11–12", next(iter(chks.values())))
    fixed_margins(fig, left=_LEFT, right=_RIGHT, top=_title_margin(lines), bottom=_BELOW)
    _legend(ax, loc="best")
    return figure_bytes(fig)


def _plot_calibration(chk: dict, margins: Mapping[str, str]) -> bytes:
    plt = pyplot()
    rows = chk["details"]["curves"][chk["claim"]]
    cov = chk["details"]["curves"][f"{chk['claim']}_coverage"]
    ns = sorted({r["n"] for r in rows})
    # the smallest, a middle and the largest n, and the n that decides the verdict (the worst
    # (n, delta) of the check): every line drawn is named in the legend
    shown = sorted({ns[0], ns[len(ns) // 2], ns[-1]}) if ns else []
    worst = chk["details"].get("worst_n_delta")
    deciding = worst[0] if isinstance(worst, (list, tuple)) and worst and worst[0] in ns else None
    if deciding is not None and deciding not in shown:
        shown = sorted([*shown, deciding])
    # a fixed layout (drawn once): the legend of the left panel below it, its rows counted here
    ncol = 2 if len(shown) > 3 else 3
    legend_rows = -(-(len(margins) * len(shown) + 1) // ncol)
    below = _BELOW + 0.06 + 0.18 * legend_rows
    case = chk.get("case") or {}
    top = _title_margin(2 if case_subtitle(case) else 1)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(WIDE_FIGSIZE[0], top + 2.9 + below))
    fixed_margins(fig, left=_LEFT, right=_RIGHT, top=top, bottom=below, wspace=0.85)
    # hollow circles under small squares: both margins stay visible where they coincide; the
    # circles shrink with n, so equal rates at several n show as nested rings
    styles = {mg: (ls, mk, label) for (mg, label), (ls, mk) in zip(margins.items(), (("-", "o"), ("--", "s")))}
    marks: dict[str, dict[str, Any]] = {"o": {"ms": 7, "mfc": "none"}, "s": {"ms": 4}}
    for mg, (ls, mk, mlab) in styles.items():
        for i, n in enumerate(shown):
            rr = sorted((r for r in rows if r["n"] == n and r["margin"] == mg), key=lambda r: r["delta"])
            if not rr:
                continue
            a1.plot(
                [r["delta"] for r in rr],
                [_num(r["false_known_rate"]) for r in rr],
                ls=ls,
                marker=mk,
                **(marks[mk] | ({"ms": 13 - 2.5 * i} if mk == "o" else {})),
                color=f"C{i}",
                label=f"$n={n}$, {mlab}" + (" (decides)" if n == deciding else ""),
            )
    dl = sorted({r["delta"] for r in rows})
    if dl:
        a1.plot([0, max(dl)], [0, max(dl)], "k:", label=r"rate $=\delta$")
    a1.set_xlabel(r"$\delta$")
    a1.set_ylabel(r"false-known rate at $\epsilon^* = " + ZETA + "$")
    _title(a1, "Lemma 3", chk, chk["verdict"])
    _legend(a1, loc="upper center", bbox_to_anchor=(0.5, -(_BELOW - 0.1) / 2.9), ncol=ncol, borderaxespad=0.0)
    nmax = max((r["n"] for r in cov), default=None)
    for i, (mg, (ls, mk, mlab)) in enumerate(styles.items()):
        rr = sorted((r for r in cov if r["n"] == nmax and r["margin"] == mg), key=lambda r: r["nominal"])
        if not rr:
            continue
        a2.plot(
            [r["nominal"] for r in rr],
            [_num(r["coverage"]) for r in rr],
            ls=ls,
            marker=mk,
            **marks[mk],
            color=f"C{i + 3}",
            label=f"{mlab}, $n={nmax}$",
        )
    a2.plot([0.5, 1], [0.5, 1], "k:", label=r"coverage $=\Phi(\alpha)$")
    a2.set_xlabel(r"$\Phi(\alpha)$")
    a2.set_ylabel(r"$P(\langle\hat\zeta\rangle \leq \hat\zeta + \mathrm{margin})$")
    a2.set_title(f"coverage at the largest $n$ ({nmax})", fontsize=10)
    _legend(a2, loc="lower right")
    return figure_bytes(fig)


def _plot_certificate(chk: dict) -> bytes:
    plt = pyplot()
    rows = chk["details"]["curves"][chk["claim"]]
    cert = chk["details"]["curves"][f"{chk['claim']}_certificate"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=WIDE_FIGSIZE, layout="constrained")
    m = np.array([_num(r["abs_mean_zeta_hat"]) for r in rows])
    e = np.array([_num(r["mean_l1_error"]) for r in rows])
    ok = np.isfinite(m) & np.isfinite(e) & (m > 0) & (e > 0)
    if ok.any():
        a1.loglog(m[ok], e[ok], "o-", label="one point per $n$ (labelled)")
    for r, mm, ee, o in zip(rows, m, e, ok):
        if o:
            a1.annotate(str(r["n"]), (mm, ee), fontsize=7, xytext=(3, 3), textcoords="offset points")
    a1.set_xlabel(f"${ZETA}$")
    a1.set_ylabel(r"$E\,\|\hat T - T\|_1$")
    _title(a1, "Lemma 2", chk, chk["verdict"])
    _legend(a1, loc="best")
    if cert:
        eps = np.array([_num(c["eps"]) for c in cert])
        ep = np.array([_num(c["eps_prime"]) for c in cert])
        fin = np.isfinite(ep) & (ep > 0) & np.isfinite(eps) & (eps > 0)
        if fin.any():
            a2.step(eps[fin], ep[fin], where="post", label=r"$\epsilon'(\epsilon)$")
            a2.set_xscale("log")
            a2.set_yscale("log")
    a2.set_xlabel(r"$\epsilon$ (model-error target)")
    a2.set_ylabel(r"$\epsilon'$ (threshold on $" + ZETA + "$)")
    a2.set_title(r"certificate $\epsilon'(\epsilon)$", fontsize=10)
    _legend(a2, loc="best")
    return figure_bytes(fig)


# -- the figures of each built-in claim: figures(checks_by_claim) -> {kind: bytes} ---------------
# The claims attach these with their own names bound (functools.partial in verify.claims.builtin):
# a figure is drawn from the data it is given and never looks a claim up by name. Each declares the
# kinds it draws (draws_kinds): which figures a run leaves to ``zeta-verify plot`` is known without
# building them.
def _has_rows(chk: Any, *curves: str, keys: tuple[str, ...] = ("n",)) -> bool:
    """Whether ``chk`` has every curve its figure reads, each a list of rows holding ``keys``
    (where the figure would raise on a missing field, it is not drawn)."""
    try:
        found = chk["details"]["curves"]
        return all(isinstance(found[c], list) and all(k in r for r in found[c] for k in keys) for c in curves)
    except (KeyError, TypeError):
        return False


def _lemma1_kinds(by_claim: Mapping[str, dict], *, claim: str) -> set[str]:
    chk = by_claim[claim]
    ok = _has_rows(chk, chk["claim"], keys=("n", "abs_mean", "ci_low", "ci_high")) and "statistic" in chk
    return {claim} if ok else set()


@draws_kinds(_lemma1_kinds)
def lemma1_figures(by_claim: Mapping[str, dict], *, claim: str) -> dict[str, bytes]:
    """The convergence figure of the check of ``claim``, kind ``claim``."""
    return {claim: _plot_lemma1(by_claim[claim])}


def _variance_kinds(by_claim: Mapping[str, dict], *, claims: tuple[str, str]) -> set[str]:
    present = [c for c in claims if c in by_claim]
    ok = bool(present) and all(_has_rows(by_claim[c], c, keys=("n", "ratio", "ci_low", "ci_high")) for c in present)
    return {"variance"} if ok else set()


@draws_kinds(_variance_kinds)
def variance_figures(by_claim: Mapping[str, dict], *, claims: tuple[str, str]) -> dict[str, bytes]:
    """The variance ratios of ``claims`` (eq. 11's, eq. 12's) share one figure, kind ``variance``."""
    var = {c: by_claim[c] for c in claims if c in by_claim}
    return {"variance": _plot_variance(var, claims)}


def _eq11_kinds(by_claim: Mapping[str, dict], *, claims: tuple[str, str]) -> set[str]:
    return set() if claims[1] in by_claim else _variance_kinds(by_claim, claims=claims)


@draws_kinds(_eq11_kinds)
def eq11_figures(by_claim: Mapping[str, dict], *, claims: tuple[str, str]) -> dict[str, bytes]:
    """:func:`variance_figures` unless the second of ``claims`` was checked too (it draws the figure)."""
    return {} if claims[1] in by_claim else variance_figures(by_claim, claims=claims)


def _calibration_kinds(by_claim: Mapping[str, dict], *, claim: str, margins: Mapping[str, str]) -> set[str]:
    chk = by_claim[claim]
    c = chk.get("claim") if isinstance(chk, Mapping) else None
    ok = (
        isinstance(c, str)
        and _has_rows(chk, c, keys=("n", "margin", "delta", "false_known_rate"))
        and _has_rows(chk, f"{c}_coverage", keys=("n", "margin", "nominal", "coverage"))
        and "verdict" in chk
    )
    return {"calibration"} if ok else set()


@draws_kinds(_calibration_kinds)
def calibration_figures(by_claim: Mapping[str, dict], *, claim: str, margins: Mapping[str, str]) -> dict[str, bytes]:
    """The calibration figure of ``claim``'s check, kind ``calibration``; ``margins`` maps the
    margins of its rows (the paper's first) to their legend labels."""
    return {"calibration": _plot_calibration(by_claim[claim], margins)}


def _certificate_kinds(by_claim: Mapping[str, dict], *, claim: str) -> set[str]:
    chk = by_claim[claim]
    c = chk.get("claim") if isinstance(chk, Mapping) else None
    ok = (
        isinstance(c, str)
        and _has_rows(chk, c, keys=("n", "abs_mean_zeta_hat", "mean_l1_error"))
        and _has_rows(chk, f"{c}_certificate", keys=("eps", "eps_prime"))
        and "verdict" in chk
    )
    return {"certificate"} if ok else set()


@draws_kinds(_certificate_kinds)
def certificate_figures(by_claim: Mapping[str, dict], *, claim: str) -> dict[str, bytes]:
    """The certificate figure of ``claim``'s check, kind ``certificate``."""
    return {"certificate": _plot_certificate(by_claim[claim])}


# -- several cases in one convergence figure (``zeta-verify lemmas --overlay``, ``zeta-verify plot``)
#: what ``--overlay`` can vary within one figure; ``case`` puts every Lemma 1 case in one figure
OVERLAY_FIELDS = ("prior", "k", "p", "case")
#: at most this many cases share one overlay figure (more would be unreadable); the rest go to more figures
OVERLAY_MAX_CASES = 8


def check_overlay(field, name: str = "overlay") -> str:
    """``field`` checked against :data:`OVERLAY_FIELDS`; ValueError naming ``name`` otherwise."""
    if not isinstance(field, str) or field not in OVERLAY_FIELDS:
        raise ValueError(f"{name} {field!r} must be one of {', '.join(OVERLAY_FIELDS)}")
    return field


def _frozen(v):
    return tuple(v) if isinstance(v, list) else v


def _is_convergence_check(chk: Mapping) -> bool:
    """A check an overlay can draw: its curve (``details["curves"][its claim]``) has
    ``|<zeta_hat>|`` (``abs_mean``) per n, as Lemma 1's has."""
    rows = (chk.get("details") or {}).get("curves", {}).get(chk.get("claim"))
    return bool(rows) and all(isinstance(r, Mapping) and "abs_mean" in r and "n" in r for r in rows)


def overlay_groups(checks: list[dict], field: str) -> list[tuple[str, list[dict]]]:
    """The checks with a convergence curve (Lemma 1's) grouped for overlays varying ``field``:
    checks of one claim on cases equal in every other of p, prior, k and learner share a group; ``(subtitle, checks)`` per group of two or more cases, in
    the order of first appearance (a group larger than :data:`OVERLAY_MAX_CASES` is split)."""
    field = check_overlay(field)
    fixed = [f for f in ("p", "prior", "k", "learner") if f != field and field != "case"]
    groups: dict[tuple, list[dict]] = {}
    for chk in checks:
        if not _is_convergence_check(chk):
            continue
        case = chk.get("case") or {}
        groups.setdefault((chk["claim"], *(_frozen(case.get(f)) for f in fixed)), []).append(chk)
    out = []
    for chks in groups.values():
        if len(chks) < 2:
            continue
        case = chks[0]["case"]
        sub = case_subtitle({f: case.get(f) for f in fixed if f != "learner"}) if fixed else ""
        learner = case.get("learner")
        if "learner" in fixed and learner and learner != "DirichletLearner":
            sub = (sub + ", " if sub else "") + f"learner {learner[:40]}"
        for i in range(0, len(chks), OVERLAY_MAX_CASES):
            out.append((sub, chks[i : i + OVERLAY_MAX_CASES]))
    return out


def _overlay_label(case: Mapping, field: str) -> str:
    if field == "prior":
        return f"prior ${_g(case.get('prior'))}$" if not isinstance(case.get("prior"), list) else str(case.get("name"))
    if field == "k":
        return f"$k={case.get('k')}$"
    if field == "p":
        return case_subtitle({"p": case.get("p")})
    return str(case.get("name"))


def _plot_overlay(chks: list[dict], field: str, subtitle: str) -> bytes:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(FIGSIZE[0], FIGSIZE[1] + 1.0), layout="constrained")
    banded = False
    drawn = 0
    predicted: dict[str, list[tuple[str, dict, np.ndarray]]] = {}
    for i, chk in enumerate(chks):
        color = f"C{i % 10}"
        rows = chk["details"]["curves"][chk["claim"]]
        n = np.array([r["n"] for r in rows], float)
        m = np.array([_num(r["abs_mean"]) for r in rows])
        lo = np.array([_num(r["ci_low"]) for r in rows])
        hi = np.array([_num(r["ci_high"]) for r in rows])
        ok = np.isfinite(m) & (m > 0)
        if not ok.any():
            continue
        drawn += 1
        slope = _num(chk.get("statistic"))
        fit = f": fit $n^{{{format_number(slope, decimals=2)}}}$" if math.isfinite(slope) else ""
        label = f"{_overlay_label(chk['case'], field)}{fit} ({chk.get('verdict', '?')})"
        ax.loglog(n[ok], m[ok], "o-", ms=4, lw=1.4, color=color, zorder=3, label=label)
        bok = ok & np.isfinite(lo) & np.isfinite(hi) & (lo < hi) & (np.sign(lo) == np.sign(hi))
        if bok.any():
            band = np.abs(np.stack([lo[bok], hi[bok]]))
            ax.fill_between(n[bok], band.min(0), band.max(0), color=color, alpha=0.15, lw=0)
            banded = True
        const = chk["details"].get("constant", {})
        if const.get("status") == "applicable" and _num(const.get("kC1")) > 0:
            predicted.setdefault(_g(const["kC1"], 4), []).append((color, chk, n))
    # one line per distinct prediction: cases that share k*C1 share one grey line and the legend
    # says so; the prediction of a single case takes that case's colour
    for kc1_text, users in predicted.items():
        ns = np.unique(np.concatenate([u[2] for u in users]))
        if len(users) == 1:
            color, who = users[0][0], _overlay_label(users[0][1]["case"], field)
        else:
            color, who = "k", ("all cases" if len(users) == drawn else f"{len(users)} cases")
        kc1 = _num(users[0][1]["details"]["constant"]["kC1"])
        # a wide pale stroke under the points: visible also where the points fall on it
        ax.loglog(
            ns, kc1 / ns**2, "-", lw=6, alpha=0.28, solid_capstyle="butt", color=color, zorder=2,
            label=f"predicted $kC_1/n^2$, $kC_1={kc1_text}$ ({who})",
        )  # fmt: skip
    if not drawn:
        ax.set_yscale("linear")
        ax.text(0.5, 0.5, r"no finite non-zero $\langle\hat\zeta\rangle$", transform=ax.transAxes, ha="center")
    if drawn > 1 and len(predicted) == 1 and len(next(iter(predicted.values()))) == drawn:
        # every case has the same k*C1: Lemma 1 predicts one curve for all, and the figure says so
        ax.text(
            0.98,
            0.97,
            f"all {drawn} cases share $kC_1$: one predicted curve;\nthe cases differ only where the points part",
            transform=ax.transAxes,
            ha="right",
            va="top",
            fontsize=8,
            bbox={"boxstyle": "round", "fc": "white", "ec": "0.7", "alpha": 0.9},
        )
    if banded:  # the shaded areas are not lines: one proxy entry says what they are
        ax.fill_between([], [], [], color="0.6", alpha=0.3, lw=0, label="shaded: confidence interval")
    ax.set_xlabel("$n$ (observations)")
    ax.set_ylabel(f"${ZETA}$")
    what = {"prior": "priors", "k": "values of $k$", "p": "distributions", "case": "cases"}[field]
    ax.set_title(f"Lemma 1 over {what}" + (f"\n{subtitle}" if subtitle else ""), fontsize=10)
    handles, labels = ax.get_legend_handles_labels()
    if handles:  # below the axes, next to the x label (a figure legend: no gap to fill)
        fig.legend(
            handles, labels, loc="outside lower center", ncol=1 if len(handles) <= 5 else 2, fontsize=7.5, frameon=False
        )
    return figure_bytes(fig)


def overlay_figures(
    checks: list[dict], field: str, plot_format: str = "png", dpi: int = DEFAULT_DPI
) -> dict[str, tuple[str, bytes]]:
    """Convergence figures with several cases each (:func:`overlay_groups`): per case its
    ``|<zeta_hat>|`` against n, the fitted exponent and verdict, and, for the Dirichlet learner, the
    predicted ``k C1 / n^2`` as a wide pale line under the points (in the case's colour, or
    grey and shared by the cases with the same ``k C1``). ``{file stem: (subtitle, bytes)}``, stems
    ``overlay-<field>-<i>``. Pure (no files)."""
    out: dict[str, tuple[str, bytes]] = {}
    with render_settings(plot_format, dpi):
        for i, (sub, chks) in enumerate(overlay_groups(checks, field), 1):
            out[f"overlay-{field}-{i}"] = (sub or "all cases", _plot_overlay(chks, field, sub))
    return out


def write_overlays(
    checks: list[dict], plots_dir: Path, field: str, plot_format: str = "png", dpi: int = DEFAULT_DPI
) -> dict[str, dict[str, str]]:
    """Draw and write :func:`overlay_figures` as ``plots_dir/overlay-<field>-<i>.<ext>``; returns
    ``{"overlay of <field>": {subtitle: path}}`` (the shape of the report's plot links), with one
    ``"not drawn: ..."`` entry when no two Lemma 1 cases differ only in ``field``."""
    figs = overlay_figures(checks, field, plot_format, dpi)
    title = f"overlay of {field}"
    if not figs:
        why = "every case" if field == "case" else f"cases that differ only in {field}"
        return {title: {"figure": f"not drawn: needs two or more Lemma 1 checks of {why}"}}
    plots_dir.mkdir(parents=True, exist_ok=True)
    paths = {}
    for stem, (sub, data) in figs.items():
        ext = figure_extension(data, plot_format)
        label = sub.replace("$", "")
        paths[label if label not in paths else f"{label} ({stem})"] = str(
            atomic_write_bytes(plots_dir / f"{stem}.{ext}", data)
        )
    return {title: paths}
