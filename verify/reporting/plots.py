"""PNG figures of the curves behind the verdicts (matplotlib, Agg backend; written atomically).

One figure per case and kind: ``lemma1`` (log-log |<zeta_hat>| against n with its CI band, the
fitted exponent on the asymptotic range, an n^-2 reference and the predicted k*C1/n^2),
``variance`` (the eq. 11 and eq. 12 ratios against n, bound at 1), ``calibration`` (Lemma 3:
false-known rate against delta; coverage of both margins against Phi(alpha)) and
``certificate`` (Lemma 2: error against |<zeta_hat>| and eps'(eps)).
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from verify.reporting.numbers import format_number
from verify.running.store import atomic_write_bytes

__all__ = [
    "calibration_figures",
    "certificate_figures",
    "lemma1_figures",
    "plot_case",
    "png_bytes",
    "pyplot",
    "render_case",
    "variance_figures",
    "write_figures",
]


def pyplot():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def png_bytes(fig) -> bytes:
    """The figure as PNG bytes (written to nothing here: see :func:`plot_case`)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    pyplot().close(fig)
    return buf.getvalue()


def _num(x) -> float:
    if isinstance(x, str):
        return float(x)  # "inf", "nan"
    return math.nan if x is None else float(x)


def _plot_lemma1(chk: dict) -> bytes:
    plt = pyplot()
    rows = chk["details"]["curves"]["lemma1"]
    n = np.array([r["n"] for r in rows], float)
    m = np.array([_num(r["abs_mean"]) for r in rows])
    lo = np.array([_num(r["ci_low"]) for r in rows])
    hi = np.array([_num(r["ci_high"]) for r in rows])
    fig, ax = plt.subplots(figsize=(6, 4.2), layout="constrained")
    ok = np.isfinite(m) & (m > 0)
    ax.loglog(n[ok], m[ok], "o-", label="|<zeta_hat>|")
    band_lo = np.where(np.sign(lo) == np.sign(hi), np.minimum(np.abs(lo), np.abs(hi)), np.nan)
    band_hi = np.maximum(np.abs(lo), np.abs(hi))
    bok = ok & np.isfinite(band_hi)
    if bok.any():
        ax.fill_between(
            n[bok],
            np.where(np.isfinite(band_lo[bok]), band_lo[bok], m[bok] * 1e-3),
            band_hi[bok],
            alpha=0.25,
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
            lw=2,
            label=f"fit: n^{format_number(slope, decimals=2)} ({chk['verdict']})",
        )
    if ok.any():
        j = np.flatnonzero(ok)[-1]
        ax.loglog(n, m[j] * (n / n[j]) ** -2.0, ":", color="grey", label="n^-2 reference")
    const = d.get("constant", {})
    if const.get("status") == "applicable" and _num(const.get("kC1")) > 0:
        ax.loglog(n, _num(const["kC1"]) / n**2, "--", label=f"k*C1/n^2 (k*C1={format_number(_num(const['kC1']), 3)})")
    if not ok.any():
        ax.set_yscale("linear")
        ax.text(0.5, 0.5, "no finite non-zero <zeta_hat>", transform=ax.transAxes, ha="center")
    ax.set_xlabel("n")
    ax.set_ylabel("|<zeta_hat>|")
    ax.set_title(f"Lemma 1 — {chk['case']['name']}")
    ax.legend(fontsize=7)
    return png_bytes(fig)


def _plot_variance(chks: dict[str, dict]) -> bytes:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.2), layout="constrained")
    drawn = False
    for claim, label in (("eq11", "Var CV / <nu>"), ("eq12", "Var zeta_hat / (2<nu>)")):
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
        ax.errorbar(
            n[fin],
            r_[fin],
            yerr=[np.clip(r_[fin] - lo[fin], 0, None), np.clip(hi[fin] - r_[fin], 0, None)],
            fmt="o-",
            capsize=3,
            label=f"{label} ({chks[claim]['verdict']})",
        )
    ax.axhline(1.0, color="k", lw=1, ls="--", label="bound")
    if drawn:
        ax.set_xscale("log")
    else:
        ax.text(0.5, 0.5, "ratios undefined (infinite moments)", transform=ax.transAxes, ha="center")
    ax.set_xlabel("n")
    ax.set_ylabel("ratio")
    name = next(iter(chks.values()))["case"]["name"]
    ax.set_title(f"eqs. 11-12 — {name}")
    ax.legend(fontsize=7)
    return png_bytes(fig)


def _plot_calibration(chk: dict) -> bytes:
    plt = pyplot()
    rows = chk["details"]["curves"]["lemma3"]
    cov = chk["details"]["curves"]["lemma3_coverage"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2), layout="constrained")
    ns = sorted({r["n"] for r in rows})
    for mg, ls in (("paper", "-"), ("eq12", "--")):
        for n in ns:
            rr = [r for r in rows if r["n"] == n and r["margin"] == mg]
            a1.plot(
                [r["delta"] for r in rr],
                [_num(r["false_known_rate"]) for r in rr],
                ls,
                marker="o",
                ms=3,
                label=f"n={n} {mg}" if len(ns) <= 6 or n in (ns[0], ns[-1]) else None,
            )
    dl = sorted({r["delta"] for r in rows})
    a1.plot([0, max(dl)], [0, max(dl)], "k:", label="rate = delta")
    a1.set_xlabel("delta")
    a1.set_ylabel("false-known rate at eps* = |<zeta_hat>|")
    a1.set_title(f"Lemma 3 — {chk['case']['name']} ({chk['verdict']})")
    a1.legend(fontsize=6)
    nmax = max(r["n"] for r in cov)
    for mg, ls in (("paper", "-"), ("eq12", "--")):
        rr = [r for r in cov if r["n"] == nmax and r["margin"] == mg]
        a2.plot(
            [r["nominal"] for r in rr],
            [_num(r["coverage"]) for r in rr],
            ls,
            marker="o",
            ms=3,
            label=f"{mg} margin, n={nmax}",
        )
    a2.plot([0.5, 1], [0.5, 1], "k:", label="Phi(alpha)")
    a2.set_xlabel("Phi(alpha)")
    a2.set_ylabel("P(<zeta_hat> <= zeta_hat + margin)")
    a2.set_title("coverage")
    a2.legend(fontsize=7)
    return png_bytes(fig)


def _plot_certificate(chk: dict) -> bytes:
    plt = pyplot()
    rows = chk["details"]["curves"]["lemma2"]
    cert = chk["details"]["curves"]["lemma2_certificate"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2), layout="constrained")
    m = np.array([_num(r["abs_mean_zeta_hat"]) for r in rows])
    e = np.array([_num(r["mean_l1_error"]) for r in rows])
    ok = np.isfinite(m) & np.isfinite(e) & (m > 0) & (e > 0)
    a1.loglog(m[ok], e[ok], "o-")
    for r, mm, ee, o in zip(rows, m, e, ok):
        if o:
            a1.annotate(str(r["n"]), (mm, ee), fontsize=6)
    a1.set_xlabel("|<zeta_hat>|")
    a1.set_ylabel("E||T_hat - T||_1")
    a1.set_title(f"Lemma 2 — {chk['case']['name']} ({chk['verdict']})")
    if cert:
        eps = np.array([_num(c["eps"]) for c in cert])
        ep = np.array([_num(c["eps_prime"]) for c in cert])
        fin = np.isfinite(ep) & (ep > 0) & np.isfinite(eps) & (eps > 0)
        if fin.any():
            a2.step(eps[fin], ep[fin], where="post")
            a2.set_xscale("log")
            a2.set_yscale("log")
    a2.set_xlabel("eps (model-error target)")
    a2.set_ylabel("eps' (threshold on |<zeta_hat>|)")
    a2.set_title("certificate eps'(eps)")
    return png_bytes(fig)


# -- the figures of each built-in claim: figures(checks_by_claim) -> {kind: png bytes} -----------
def lemma1_figures(by_claim: Mapping[str, dict]) -> dict[str, bytes]:
    return {"lemma1": _plot_lemma1(by_claim["lemma1"])}


def variance_figures(by_claim: Mapping[str, dict]) -> dict[str, bytes]:
    """eq. 11 and eq. 12 share one figure, drawn once (by eq12 when both were checked)."""
    var = {c: by_claim[c] for c in ("eq11", "eq12") if c in by_claim}
    return {"variance": _plot_variance(var)}


def eq11_figures(by_claim: Mapping[str, dict]) -> dict[str, bytes]:
    return {} if "eq12" in by_claim else variance_figures(by_claim)


def calibration_figures(by_claim: Mapping[str, dict]) -> dict[str, bytes]:
    return {"calibration": _plot_calibration(by_claim["lemma3"])}


def certificate_figures(by_claim: Mapping[str, dict]) -> dict[str, bytes]:
    return {"certificate": _plot_certificate(by_claim["lemma2"])}


def render_case(case_checks: list[dict]) -> dict[str, bytes | str]:
    """Every figure the checks of one case support, as PNG bytes: ``{kind: bytes}``.

    Each claim of the registry draws its own (``Claim.figures``), in registry order. A figure that
    cannot be drawn (e.g. nothing finite to put on a log axis) never stops the run: its entry is
    the string ``"not drawn: <reason>"``. Pure (no files): safe on remote workers.
    """
    from verify.claims.registry import all_claims

    by = {c["claim"]: c for c in case_checks}
    out: dict[str, bytes | str] = {}
    for claim in all_claims():
        if claim.name not in by or claim.figures is None:
            continue
        try:
            out.update(claim.figures(by))
        except Exception as exc:
            pyplot().close("all")
            out[claim.name] = f"not drawn: {type(exc).__name__}: {exc}"
    return out


def write_figures(figures: dict[str, bytes | str], plots_dir: Path, key: str) -> dict[str, str]:
    """Write rendered figures atomically as ``plots_dir/<key>-<kind>.png``; ``{kind: path or reason}``."""
    plots_dir.mkdir(parents=True, exist_ok=True)
    out: dict[str, str] = {}
    for kind, data in figures.items():
        if isinstance(data, bytes):
            out[kind] = str(atomic_write_bytes(plots_dir / f"{key}-{kind}.png", data))
        else:
            out[kind] = data
    return out


def plot_case(case_checks: list[dict], plots_dir: Path, key: str) -> dict[str, str]:
    """Render and write the figures of one case; ``{kind: path}`` (or ``"not drawn: ..."``)."""
    return write_figures(render_case(case_checks), plots_dir, key)
