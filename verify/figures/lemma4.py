"""The figures of the Lemma 4 check (:mod:`verify.claims.lemma4`), drawn from its check dict:
``lemma4-sample-complexity`` (count against |S| per |A| and agent, with the power-law and
exponential fits) and ``lemma4-phase`` (the (m, alpha) phase diagram)."""

from __future__ import annotations

import math

import numpy as np

from verify.figures.render import WIDE_FIGSIZE, figure_bytes, pyplot
from verify.reporting.numbers import format_number

__all__ = ["REFERENCE", "render_lemma4"]

#: the reference agent's key in the check's details (``details["R-MAX"]`` holds its fit)
REFERENCE = "R-MAX"
_num = float  # plotted values may be "inf"/"nan" strings from JSON; float() reads both


def render_lemma4(chk: dict) -> dict[str, bytes]:
    """Bytes (in the format of the render in progress: PNG unless told) of ``lemma4-sample-complexity`` (count against |S| per |A| and agent, with the
    fits) and ``lemma4-phase``
    (measured share of pairs known at the end over (alpha, m), mean sample complexity in each cell,
    with the predicted boundaries m = alpha sqrt(v) for the largest and smallest row varentropy v)."""
    plt = pyplot()
    from matplotlib.lines import Line2D  # matplotlib loads when a figure is drawn, after pyplot() chose Agg

    d = chk["details"]
    cfgs = d["curves"][f"{chk['claim']}_configs"]
    tested = d.get("agent", "zeta-R-MAX")
    fits = {tested: d["fit"], REFERENCE: d["R-MAX"]["fit"]}
    fig, axes = plt.subplots(1, 2, figsize=(WIDE_FIGSIZE[0], WIDE_FIGSIZE[1] + 0.9), sharey=True, layout="constrained")
    ends: list[float] = []  # the means and the ends of the bars: the y range
    for ax, agent in zip(axes, (tested, REFERENCE)):
        rows = [c for c in cfgs if c["agent"] == agent]
        for j, A in enumerate(sorted({c["n_actions"] for c in rows})):
            rr = sorted([c for c in rows if c["n_actions"] == A], key=lambda c: c["n_states"])
            S = np.array([c["n_states"] for c in rr], float)
            m = np.array([_num(c["mean"]) for c in rr])
            se = np.array([_num(c["se"]) for c in rr])
            ok = np.array([c["status"] == "levelled" for c in rr])
            col = f"C{j}"
            pos = m > 0
            # a lower end below 1% of its mean (an interval reaching 0) does not set the range
            ends += [*m[pos], *(m - se)[pos & (m - se > 0.01 * m)], *(m + se)[pos & np.isfinite(se)]]
            ax.errorbar(S[pos], m[pos], yerr=se[pos], fmt="-", color=col, capsize=3, label=f"$|A|={A}$ (mean ± se)")
            ax.plot(S[pos & ok], m[pos & ok], "o", color=col)
            ax.plot(S[pos & ~ok], m[pos & ~ok], "x", color="red", ms=9, mew=2)
            f = fits[agent]
            xs = np.geomspace(S.min(), S.max(), 20)
            bA = _num(f.get("b_A", math.nan))
            if math.isfinite(_num(f["b_S"])):
                ax.plot(
                    xs,
                    np.exp(_num(f["intercept"])) * xs ** _num(f["b_S"]) * A ** (bA if math.isfinite(bA) else 0),
                    ":",
                    color=col,
                )
            bAe = _num(f.get("b_A_exp", math.nan))
            if math.isfinite(_num(f.get("rate_S", math.nan))):
                ax.plot(
                    xs,
                    np.exp(_num(f["intercept_exp"]) + _num(f["rate_S"]) * xs) * A ** (bAe if math.isfinite(bAe) else 0),
                    "--",
                    color=col,
                    lw=0.8,
                )
        f = fits[agent]
        ax.set_xscale("log")
        ax.set_yscale("log")
        sizes = sorted({c["n_states"] for c in rows})
        ax.set_xticks(sizes, [str(v) for v in sizes])
        ax.minorticks_off()
        ax.set_xlabel("$|S|$ (states)")
        ci = f["ci_S"]
        dci = f.get("delta_aic_ci", [math.nan, math.nan])
        ax.set_title(
            "{}: $|S|^{{{}}}$ [{}, {}], $|A|^{{{}}}$\ncalibrated dAIC (quasi-Poisson) {} [{}, {}]".format(
                agent,
                *(format_number(_num(x), decimals=2) for x in (f["b_S"], ci[0], ci[1], f.get("b_A", math.nan))),
                *(format_number(_num(x), decimals=1) for x in (f.get("delta_aic", math.nan), dci[0], dci[1])),
            ),
            fontsize=9,
        )
        handles, _ = ax.get_legend_handles_labels()
        proxies = [  # the markers and fit lines, named once (their colour is the |A| of the bars)
            Line2D([], [], ls="none", marker="o", color="0.3", label="levelled off"),
            Line2D([], [], ls="none", marker="x", color="red", ms=9, mew=2, label="not levelled off at the end"),
            Line2D([], [], ls=":", color="0.3", label="power-law fit"),
            Line2D([], [], ls="--", lw=0.8, color="0.3", label="exponential fit"),
        ]
        ax.legend(handles=handles + proxies, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=3)
    pos_ends = [v for v in ends if math.isfinite(v) and v > 0]
    if pos_ends:  # a bar reaching 0 runs off the bottom instead of stretching the axis down to 1e-14
        axes[0].set_ylim(min(pos_ends) / 2, max(pos_ends) * 2)
    axes[0].set_ylabel(r"steps not $\epsilon$-optimal (mean over runs)")
    fig.suptitle(f"Lemma 4 sample complexity ({chk['verdict']} for {tested})", fontsize=10)
    out = {f"{chk['claim']}-sample-complexity": figure_bytes(fig)}
    ph = d["curves"][f"{chk['claim']}_phase"]
    if ph:
        ms = sorted({r["m"] for r in ph})
        als = sorted({r["alpha"] for r in ph})
        grid = np.full((len(ms), len(als)), np.nan)
        scg = np.full_like(grid, np.nan)
        for r in ph:
            i, j = ms.index(r["m"]), als.index(r["alpha"])
            grid[i, j] = _num(r["known_share_end"])
            scg[i, j] = _num(r["mean_sample_complexity"])
        fig, ax = plt.subplots(figsize=(6.4, 4.8), layout="constrained")
        im = ax.imshow(
            grid,
            origin="lower",
            aspect="auto",
            vmin=0,
            vmax=1,
            cmap="viridis",
            extent=(-0.5, len(als) - 0.5, -0.5, len(ms) - 0.5),
        )
        for i in range(len(ms)):
            for j in range(len(als)):
                ax.text(
                    j,
                    i,
                    format_number(scg[i, j], decimals=0),
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="white" if grid[i, j] < 0.5 else "black",
                )
        # predicted boundaries m = alpha * sqrt(v) for the largest and smallest row varentropy
        fl = [r for r in ph if r["alpha"] > 0]
        if fl:
            r0 = max(fl, key=lambda r: r["alpha"])
            vmax, vmin = (r0["floor_max"] / r0["alpha"]) ** 2, (r0["floor_min"] / r0["alpha"]) ** 2
            ja = np.linspace(0, len(als) - 1, 200)
            a_c = np.interp(ja, np.arange(len(als)), als)
            for v, ls, lab in (
                (vmax, "-", r"$m = \alpha\sqrt{v_{\max}}$ (largest row varentropy)"),
                (vmin, "--", r"$m = \alpha\sqrt{v_{\min}}$ (smallest row varentropy)"),
            ):
                mm = a_c * math.sqrt(v)
                im_ = np.interp(mm, ms, np.arange(len(ms)), left=np.nan, right=np.nan)
                ax.plot(ja, im_, ls, color="red", lw=1.5, label=lab)
        ax.set_xticks(range(len(als)), [format_number(a, 2) for a in als])
        ax.set_yticks(range(len(ms)), [format_number(m, 3) for m in ms])
        ax.set_xlabel(r"$\alpha$")
        ax.set_ylabel("threshold $m$")
        fig.colorbar(im, ax=ax, label="share of pairs known at the end")
        ax.set_title("zeta-R-MAX phase diagram (numbers: mean sample complexity)", fontsize=9)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=1)
        out[f"{chk['claim']}-phase"] = figure_bytes(fig)
    return out
