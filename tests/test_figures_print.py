"""Figures a reviewer accepts: every text on the canvas, TrueType (not Type 3) fonts in PDF, the bands of
Figure 1 inside the metric's range, the deciding n in the calibration figure, the experiment figures in
the format of their file's suffix."""

import gzip
import json
import re
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from verify.figures import experiments as xfig
from verify.figures.render import figure_bytes, inspect_figures, pyplot, render_settings
from verify.reporting.plots import render_case

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = json.loads(gzip.decompress((ROOT / "tests" / "data" / "quick_results.json.gz").read_bytes()))


def _case_checks(name: str) -> list[dict]:
    return [c for c in GOLDEN["checks"] if c["case"]["name"] == name]


def texts_off_canvas(fig) -> list[str]:
    """The visible, non-empty texts of a (drawn) figure whose window extent leaves the canvas."""
    from matplotlib.text import Text

    renderer = fig.canvas.get_renderer()
    box = fig.bbox
    hidden = set()  # the labels of ticks outside the view: matplotlib keeps them but does not draw them
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                loc = tick.get_loc()
                if loc is None or not lo - 1e-9 * abs(lo) <= loc <= hi + 1e-9 * abs(hi):
                    hidden |= {id(tick.label1), id(tick.label2)}
    off = []
    for t in fig.findobj(Text):
        if not t.get_visible() or not t.get_text().strip() or id(t) in hidden:
            continue
        bb = t.get_window_extent(renderer)
        if bb.x0 < box.x0 - 1 or bb.y0 < box.y0 - 1 or bb.x1 > box.x1 + 1 or bb.y1 > box.y1 + 1:
            off.append(f"{t.get_text()!r} at {bb.bounds}")
    return off


def _inspected(render) -> list[list[str]]:
    found: list[list[str]] = []
    with inspect_figures(lambda fig: found.append(texts_off_canvas(fig))):
        render()
    return found


def test_a_text_off_the_canvas_is_seen():  # the check itself can fail
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.set_ylabel("a label far too long to fit along the height of this small axes, by far")
    fig.canvas.draw()
    assert texts_off_canvas(fig)
    plt.close(fig)


@pytest.mark.full  # the lemma1 figure of one case, drawn three times
def test_the_lemma1_figure_keeps_every_text_on_the_canvas():
    checks = [c for c in _case_checks("sparse4-a0.1-k3") if c["claim"] == "lemma1"]
    found = _inspected(lambda: render_case(checks))
    assert found and found == [[]] * len(found)


@pytest.mark.full  # every kind of figure of two cases (about 10 figures drawn)
@pytest.mark.parametrize("case", ["sparse4-a0.1-k3", "paper4-a1-k10"])
def test_every_case_figure_keeps_every_text_on_the_canvas(case):
    found = _inspected(lambda: render_case(_case_checks(case)))
    assert len(found) >= 4 and found == [[]] * len(found)


def _curves(runs=6, k=30, seed=0, exps=("1", "2", "3")):
    rng = np.random.default_rng(seed)
    out = {}
    for e in exps:
        out[e] = {}
        for name in xfig.COLORS:
            per_run = np.clip(10 * np.exp(-np.linspace(0, 3, k)) + rng.normal(0, 2, (runs, k)), 0, 13)
            m = per_run.mean(0)
            out[e][name] = {
                "steps": np.arange(k) * 10,
                "model_error": {"mean": m, "std": per_run.std(0), "stderr": per_run.std(0) / np.sqrt(runs)},
            }
            out[e][name]["model_error"]["per_run"] = per_run
    return out


@pytest.mark.parametrize("exps", [("1",), ("1", "2", "3")])
def test_one_or_three_panels_keep_every_text_on_the_canvas(exps):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # "constrained_layout not applied": a legend too wide for the figure
        fig = xfig.panels_figure(_curves(exps=exps), change_at=90, value_range=(0.0, 13.0))
        fig.canvas.draw()
        finals = {e: {n: np.ones(3) for n in xfig.COLORS} for e in exps}
        fig2 = xfig.final_errors_figure(finals, dict.fromkeys(exps, 13.0))
        fig2.canvas.draw()
    assert texts_off_canvas(fig) == [] == texts_off_canvas(fig2)
    pyplot().close(fig)
    pyplot().close(fig2)


def test_figure1_keeps_every_text_on_the_canvas_and_names_its_band():
    fig = xfig.panels_figure(_curves(), change_at=90, value_range=(0.0, 13.0))
    fig.canvas.draw()
    assert texts_off_canvas(fig) == []
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("mean over runs; shaded: its 95 % CI (bootstrap over runs)" in lab for lab in labels)
    assert any("change of dynamics" in lab for lab in labels)  # string keys "3": the change line is drawn
    assert [a.get_title() for a in fig.axes] == [xfig.TITLES[e] for e in (1, 2, 3)]
    pyplot().close(fig)


def test_the_final_errors_figure_keeps_every_text_on_the_canvas():
    finals = {e: {n: np.abs(np.random.default_rng(1).normal(1, 1, 8)) for n in xfig.COLORS} for e in (1, 2, 3)}
    fig = xfig.final_errors_figure(finals, {1: 13.0, 2: 13.0, 3: 12.0})
    fig.canvas.draw()
    assert texts_off_canvas(fig) == []
    pyplot().close(fig)


@settings(max_examples=25, deadline=None)
@given(
    runs=st.integers(1, 8),
    k=st.integers(1, 6),
    top=st.floats(0.5, 20),
    seed=st.integers(0, 2**16),
)
def test_bootstrap_bands_lie_in_the_metric_range_and_hold_the_mean(runs, k, top, seed):
    x = np.random.default_rng(seed).uniform(0, top, (runs, k))
    mean, low, high = xfig.bootstrap_band(x, value_range=(0.0, top), resamples=200, seed=seed)
    assert np.allclose(mean, x.mean(0))
    assert (low >= 0).all() and (high <= top).all() and (low <= high + 1e-12).all()
    assert (low <= mean + 1e-9).all() and (mean <= high + 1e-9).all()  # a percentile interval of the mean


def test_bootstrap_band_refuses_bad_input():
    with pytest.raises(ValueError, match=r"per_run has shape \(3,\)"):
        xfig.bootstrap_band(np.zeros(3))
    with pytest.raises(ValueError, match="level=1.5"):
        xfig.bootstrap_band(np.zeros((2, 3)), level=1.5)


def _pdf_fonts(data: bytes) -> set[str]:
    """The /Subtype of every font dictionary of a PDF (object streams inflated)."""
    chunks = [data]
    for m in re.finditer(rb"stream\r?\n(.*?)\r?\nendstream", data, flags=re.S):
        try:
            chunks.append(zlib.decompress(m.group(1)))
        except zlib.error:
            pass
    text = b"\n".join(chunks)
    return {s.decode() for s in re.findall(rb"/Type\s*/Font\b[^>]*?/Subtype\s*/(\w+)", text)} | {
        s.decode() for s in re.findall(rb"/Subtype\s*/(\w+)[^>]*?/Type\s*/Font\b", text)
    }


def test_pdf_figures_embed_truetype_fonts_not_type3():
    plt = pyplot()
    fig, ax = plt.subplots()
    ax.plot([1, 2], [1, 2], label="$k C_1 / n^2$")
    ax.set_xlabel("n (observations)")
    ax.legend()
    with render_settings("pdf", 72):
        data = figure_bytes(fig)
    fonts = _pdf_fonts(data)
    assert fonts and "Type3" not in fonts, fonts
    assert fonts <= {"Type0", "TrueType", "CIDFontType2", "Type1"}, fonts


def test_the_pdf_font_check_sees_type3():  # the check itself can fail
    import io

    import matplotlib

    plt = pyplot()
    fig, ax = plt.subplots()
    ax.set_xlabel("n")
    buf = io.BytesIO()
    with matplotlib.rc_context({"pdf.fonttype": 3}):
        fig.savefig(buf, format="pdf")
    plt.close(fig)
    assert "Type3" in _pdf_fonts(buf.getvalue())


def test_plot_panels_writes_the_format_of_the_suffix(tmp_path):
    curves = _curves(runs=2, k=4, exps=("1",))
    for fmt, magic in (("pdf", b"%PDF"), ("svg", b"<?xml"), ("png", b"\x89PNG")):
        path = xfig.plot_panels(curves, tmp_path / f"f.{fmt}", dpi=60)
        assert path.read_bytes().startswith(magic), fmt
    with pytest.raises(ValueError, match="path suffix 'gif'"):
        xfig.plot_panels(curves, tmp_path / "f.gif")


@pytest.mark.full  # the calibration figure of one case
def test_the_calibration_figure_shows_the_deciding_n():
    chk = next(c for c in _case_checks("sparse4-a0.1-k3") if c["claim"] == "lemma3")
    deciding = chk["details"]["worst_n_delta"][0]
    labels: list[str] = []

    def legend_texts(fig):
        for ax in fig.axes:
            if ax.get_legend() is not None:
                labels.extend(t.get_text() for t in ax.get_legend().get_texts())

    with inspect_figures(legend_texts):
        render_case([chk])
    assert any(f"$n={deciding}$" in lab and "(decides)" in lab for lab in labels), labels


def _constant_rows(p=(0.5, 0.5), priors=(0.5, 1.0, 2.0), ns=(16, 32, 64, 128, 256, 512)):
    from types import SimpleNamespace

    rows = []
    for a in priors:
        curve = [{"n": n, "n2_mean": 1.0 + a / n} for n in ns]
        rows.append(
            {
                "p": p,
                "prior": a,
                "kC1": 1.0,
                "result": SimpleNamespace(claim="lemma1", details={"curves": {"lemma1": curve}}),
            }
        )
    return rows


def test_the_lemma1_constant_figure_has_plain_ticks_and_a_colour_per_line():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from verify.figures.notebooks import plot_lemma1_constant

    fig = plot_lemma1_constant(_constant_rows())
    FigureCanvasAgg(fig).draw()
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["16", "32", "64", "128", "256", "512"]
    assert [t.get_text() for t in ax.get_xticklabels(minor=True) if t.get_text()] == []
    colours = {tuple(line.get_color()) if not isinstance(line.get_color(), str) else line.get_color()
               for line in ax.get_lines()[1:]}  # fmt: skip
    assert len(colours) == 3
    assert texts_off_canvas(fig) == []
