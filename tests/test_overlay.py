"""Several cases in one convergence figure: ``run(overlay=...)``, ``zeta-verify lemmas --overlay``
and ``zeta-verify plot``; the predicted k*C1/n^2 lines are the closed form's, every line is named."""

import json

import numpy as np
import pytest

from verify.cases import Case
from verify.cli import main
from verify.figures import lemma4 as lemma4_figures
from verify.figures import lemmas as plots
from verify.figures.render import pyplot
from verify.running.runner import run
from zeta_theory.asymptotics import zeta_hat_limit

N = (10, 20, 40, 80, 160, 320)
P3 = (0.7, 0.2, 0.1)
CASES = [
    Case("a0.5", p=P3, prior=0.5, k=2, n=N, claims=("lemma1",)),
    Case("a2", p=P3, prior=2.0, k=2, n=N, claims=("lemma1",)),
    Case("sparse-k1", p=(0.6, 0.4, 0.0, 0.0), prior=1.0, k=1, n=N, claims=("lemma1",)),
    Case("sparse-k3", p=(0.6, 0.4, 0.0, 0.0), prior=1.0, k=3, n=N, claims=("lemma1",)),
]


@pytest.fixture(scope="module")
def checks(tmp_path_factory):
    out = tmp_path_factory.mktemp("ov") / "run"
    return run(CASES, budget="quick", seed=0, out=out, search=False, plots=False, progress=False).checks


def test_groups_vary_only_the_chosen_field(checks):
    by = {f: [[c["case"]["name"] for c in g] for _, g in plots.overlay_groups(checks, f)] for f in plots.OVERLAY_FIELDS}
    assert by["prior"] == [["a0.5", "a2"]]
    assert by["k"] == [["sparse-k1", "sparse-k3"]]
    assert by["p"] == []  # no two cases share prior and k but differ in p
    assert by["case"] == [["a0.5", "a2", "sparse-k1", "sparse-k3"]]
    with pytest.raises(ValueError, match="must be one of prior, k, p, case"):
        plots.overlay_groups(checks, "learner")


def test_overlay_draws_the_predictions_and_names_every_line(checks, monkeypatch):
    figs = []
    monkeypatch.setattr(plots, "figure_bytes", lambda fig: figs.append(fig) or b"\x89PNG")
    drawn = plots.overlay_figures(checks, "case")
    assert list(drawn) == ["overlay-case-1"]
    (fig,) = figs
    fig.canvas.draw()
    (ax,) = fig.axes
    lines = [ln for ln in ax.get_lines() if len(ln.get_xdata())]
    assert all(not ln.get_label().startswith("_") for ln in lines)
    handles, labels = ax.get_legend_handles_labels()
    legend = ax.get_legend() or fig.legends[0]  # a figure legend below the x label
    assert len(legend.get_texts()) == len(handles)
    predicted = [ln for ln in lines if ln.get_label().startswith("predicted")]
    # the two priors share k*C1 = 2 (full support): one shared line; the sparse cases have their own
    want = sorted({zeta_hat_limit(c.p, c.k, c.prior) for c in CASES})
    assert len(predicted) == len(want) == 3
    for ln in predicted:
        x, y = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
        kc1 = y[0] * x[0] ** 2
        assert np.allclose(y * x**2, kc1) and min(abs(kc1 - w) for w in want) < 1e-9
    assert sum("(2 cases)" in lab for lab in labels) == 1
    assert sum(lab.startswith("prior") or "fit $n^" in lab for lab in labels) == 4
    renderer = fig.canvas.get_renderer()
    for bb in (ax.get_tightbbox(renderer), legend.get_window_extent(renderer)):  # legend below, inside the figure
        box = fig.bbox
        assert box.x0 - 1 <= bb.x0 and bb.x1 <= box.x1 + 1 and box.y0 - 1 <= bb.y0 and bb.y1 <= box.y1 + 1
    pyplot().close(fig)


def test_run_with_overlay_writes_and_links_the_figure(tmp_path):
    out = tmp_path / "o"
    run(CASES[:2], budget="quick", seed=0, out=out, search=False, overlay="prior", progress=False)
    assert (out / "plots" / "overlay-prior-1.png").read_bytes()[:4] == b"\x89PNG"
    assert "(plots/overlay-prior-1.png)" in (out / "report.md").read_text()
    # no group: the report says why, nothing is drawn
    run(CASES[:2], budget="quick", seed=0, out=out, search=False, overlay="k", progress=False)
    assert (
        not list((out / "plots").glob("overlay-*"))
        and "not drawn: needs two or more" in (out / "report.md").read_text()
    )
    with pytest.raises(ValueError, match="overlay='prior' needs plots=True"):
        run(CASES[:2], budget="quick", seed=0, out=tmp_path / "x", overlay="prior", plots=False)
    assert not (tmp_path / "x").exists()


def test_plot_command_redraws_from_a_finished_run(tmp_path, capsys):
    cases = tmp_path / "cases.toml"
    cases.write_text(
        "".join(
            f'[[case]]\nname = "{c.name}"\np = {list(c.p)}\nprior = {c.prior}\nk = {c.k}\nn = {list(c.n)}\n'
            'claims = ["lemma1"]\n\n'
            for c in CASES
        )
    )
    out = tmp_path / "run"
    assert main(["lemmas", "--cases", str(cases), "--out", str(out), "--no-search", "--no-plots"]) == 0
    before = json.loads((out / "results.json").read_text())
    capsys.readouterr()
    assert (
        main(
            [
                "plot",
                str(out),
                "--overlay",
                "k",
                "--overlay",
                "prior",
                "--format",
                "svg",
                "--out",
                str(tmp_path / "figs"),
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert {p.name for p in (tmp_path / "figs").iterdir()} == {"overlay-k-1.svg", "overlay-prior-1.svg"}
    assert "overlay-k-1.svg" in printed and "overlay-prior-1.svg" in printed
    assert json.loads((out / "results.json").read_text()) == before  # the run is not touched
    assert main(["plot", str(out), "--out", str(tmp_path / "pc")]) == 0  # no --overlay: the per-case figures
    assert len(list((tmp_path / "pc").glob("*-lemma1.png"))) == 4


@pytest.mark.parametrize(
    ("args", "word"),
    [
        (["plot", "nowhere"], "holds no results.json"),
        (["plot", ".", "--overlay", "n"], "--overlay 'n' must be one of"),
        (["lemmas", "--overlay", "prior", "--no-plots"], "cannot go with --no-plots"),
        (["lemmas", "--overlay", "x"], "--overlay 'x'"),
    ],
)
def test_bad_overlay_usage_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys, args, word):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "results.json").write_text('{"checks": []}')
    assert main(args) == 2
    err = capsys.readouterr().err
    assert word in err and len(err.strip().splitlines()) == 1


def test_the_docs_page_runs_as_written(tmp_path, monkeypatch, capsys):
    import re
    from pathlib import Path

    page = (Path(__file__).resolve().parents[1] / "docs" / "figures-and-progress.md").read_text()
    (toml,) = re.findall(r"```toml\n(.*?)```", page, flags=re.S)
    consoles = re.findall(r"```console\n(.*?)```", page, flags=re.S)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sweep.toml").write_text(toml)
    sweep = next(b for b in consoles if "--overlay prior --no-search" in b)
    command, listing = sweep.split("\n", 1)
    argv = command.removeprefix("$ ").split()
    assert argv[:2] == ["zeta-verify", "lemmas"]
    assert main([*argv[1:], "--no-progress"]) == 0
    listed = [line for line in listing.splitlines() if line and not line.startswith("$")]
    assert sorted(str(p) for p in Path("zeta-report/plots").glob("overlay-*")) == listed
    for line in next(b for b in consoles if "zeta-verify plot zeta-report" in b).splitlines():
        argv = line.removeprefix("$ ").split("#")[0].split()
        assert main([*argv[1:], "--no-progress"]) == 0, line
    assert len(list(Path("figures").glob("*.svg"))) == 2
    (python,) = re.findall(r"```python\n(.*?)```", page, flags=re.S)
    exec(compile(python.replace("...", "pass"), "figures-and-progress.md", "exec"), {})


def test_lemma4_figures_name_their_marks_and_keep_the_data_in_range(monkeypatch):
    """From the Lemma 4 check of a quick run (details trimmed to what the figures read;
    tests/data/lemma4_figure_check.json): the markers and fit lines are in the legends, a standard
    error reaching 0 does not stretch the log axis, nothing falls outside the figures."""
    from pathlib import Path

    render_lemma4 = lemma4_figures.render_lemma4

    chk = json.loads((Path(__file__).parent / "data" / "lemma4_figure_check.json").read_text())
    figs = []
    monkeypatch.setattr(lemma4_figures, "figure_bytes", lambda fig: figs.append(fig) or b"\x89PNG")
    assert set(render_lemma4(chk)) == {"lemma4-sample-complexity", "lemma4-phase"}
    sc, phase = figs
    means = [float(c["mean"]) for c in chk["details"]["curves"]["lemma4_configs"] if float(c["mean"]) > 0]
    for fig in figs:
        fig.canvas.draw()
        box = fig.bbox
        for ax in fig.axes:
            bb = ax.get_tightbbox(fig.canvas.get_renderer())
            assert box.x0 - 1 <= bb.x0 and bb.x1 <= box.x1 + 1 and box.y0 - 1 <= bb.y0 and bb.y1 <= box.y1 + 1
    for ax in sc.axes:
        texts = [t.get_text() for t in ax.get_legend().get_texts()]
        assert {"levelled off", "not levelled off at the end", "power-law fit", "exponential fit"} <= set(texts)
        assert sum(t.startswith("$|A|=") for t in texts) == len(
            {c["n_actions"] for c in chk["details"]["curves"]["lemma4_configs"]}
        )
        lo, hi = ax.get_ylim()
        assert min(means) / 10 < lo <= min(means) and hi >= max(means)
    (ax,) = [a for a in phase.axes if a.get_legend() is not None]
    drawn = [ln for ln in ax.get_lines() if len(ln.get_xdata())]
    assert drawn and all(not ln.get_label().startswith("_") for ln in drawn)
    for fig in figs:
        pyplot().close(fig)
