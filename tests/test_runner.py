"""Runner: identical numbers whatever the executor, atomic per-case files, resume, a real
interrupted run (SIGTERM / SIGINT) followed by --resume, and the results.json schema."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import zeta_theory as zt
from verify.cases import Budget, Case
from verify.running.runner import run

ROOT = Path(__file__).resolve().parents[1]
SMALL = Budget("small", mc_replicates=3000, max_enumeration=400, search_examples=0)
CASES = [
    Case("a", p=(0.5, 0.3, 0.2), prior=1.0, k=2, n=(6, 20, 40)),
    Case("b", p=(0.9, 0.1), prior=0.5, k=1, n=(3, 30, 300)),
    Case("c", p=(0.4, 0.3, 0.2, 0.1), prior=0.2, k=3, n=(10, 25), claims=("eq12", "lemma3")),
]


def _strip(checks):
    return [{k: v for k, v in c.items() if k != "case_wall_time_s"} for c in checks]


def _load(out):
    return json.loads((Path(out) / "results.json").read_text())


@pytest.mark.full
def test_results_identical_serial_processes_and_dask(tmp_path):
    serial = run(CASES, budget=SMALL, seed=3, out=tmp_path / "s", search=False, plots=False)
    procs = run(CASES, budget=SMALL, seed=3, out=tmp_path / "p", workers=2, search=False, plots=False)
    dask = run(CASES, budget=SMALL, seed=3, out=tmp_path / "d", workers=2, dask="local", search=False, plots=False)
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        joined = run(
            CASES, budget=SMALL, seed=3, out=tmp_path / "j", dask=cluster.scheduler_address, search=False, plots=False
        )
    assert _strip(serial.checks) == _strip(procs.checks) == _strip(dask.checks) == _strip(joined.checks)
    assert any("mc" in c["details"]["method"] for c in serial.checks)  # the seed actually matters
    other = run(CASES, budget=SMALL, seed=4, out=tmp_path / "o", search=False, plots=False)
    assert _strip(other.checks) != _strip(serial.checks)


def test_outputs_schema_and_resume(tmp_path):
    out = tmp_path / "r"
    first = run(CASES, budget=SMALL, seed=0, out=out, search=False)
    doc = _load(out)
    assert set(doc) >= {"meta", "checks"}
    meta = doc["meta"]
    for key in ("versions", "seed", "budget", "wall_time_s", "claims", "n_cases"):
        assert key in meta
    assert meta["seed"] == 0 and meta["budget"]["name"] == "small"
    assert len(doc["checks"]) == 6 + 6 + 2
    for c in doc["checks"]:
        assert {"claim", "case", "verdict", "statistic", "ci", "details"} <= set(c)
    for name in ("lemma1", "eq11", "eq12", "lemma2", "lemma2_certificate", "lemma3", "lemma3_coverage"):
        assert (out / "curves" / f"{name}.csv").read_text().startswith("case,")
    assert len(list((out / "plots").glob("*.png"))) == 4 + 4 + 2
    report = (out / "report.md").read_text()
    assert "## Verdicts" in report and "plots/" in report
    assert len(list((out / "cases").glob("*.json"))) == 3
    again = run(CASES, budget=SMALL, seed=0, out=out, resume=True, search=False, plots=False)
    assert again.meta["n_cases_resumed"] == 3 and again.meta["n_cases_run"] == 0
    assert _strip(again.checks) == _strip(first.checks)
    # a different seed does not reuse the files
    other = run(CASES, budget=SMALL, seed=1, out=out, resume=True, search=False, plots=False)
    assert other.meta["n_cases_resumed"] == 0


def test_corrupt_case_file_is_recomputed_on_resume(tmp_path):
    out = tmp_path / "c"
    run(CASES[:1], budget=SMALL, seed=0, out=out, search=False, plots=False)
    f = next((out / "cases").glob("*.json"))
    f.write_text("{not json")
    again = run(CASES[:1], budget=SMALL, seed=0, out=out, resume=True, search=False, plots=False)
    assert again.meta["n_cases_run"] == 1
    json.loads(f.read_text())


def test_bad_input_writes_nothing(tmp_path):
    with pytest.raises(ValueError, match="claim"):
        run(CASES, claims=["lemma9"], out=tmp_path / "x")
    with pytest.raises(ValueError, match="seed"):
        run(CASES, seed=-1, out=tmp_path / "y", budget=SMALL)
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


SLOW_TOML = "\n".join(
    f'[[case]]\nname = "slow{i}"\np = [0.4, 0.3, 0.2, 0.1]\nprior = {0.5 + i / 10}\nk = 3\nn = [80, 160, 320]\n'
    f'claims = ["eq11", "eq12", "lemma3"]\n'
    for i in range(6)
)


@pytest.mark.full
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_interrupted_run_then_resume(tmp_path, sig):
    cases = tmp_path / "cases.toml"
    cases.write_text(SLOW_TOML)
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    cmd = [
        sys.executable,
        "-m",
        "verify",
        "lemmas",
        "--cases",
        str(cases),
        "--out",
        str(out),
        "--budget",
        "quick",
        "--no-search",
        "--no-plots",
    ]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and len(list((out / "cases").glob("*.json"))) < 1:
        time.sleep(0.05)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "resume" in err
    done = list((out / "cases").glob("*.json"))
    assert 1 <= len(done) < 6
    for f in done:
        json.loads(f.read_text())  # complete, never half-written
    assert not list(out.rglob("*.tmp"))
    assert not (out / "results.json").exists()
    res = subprocess.run(cmd + ["--resume"], env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    meta = _load(out)["meta"]
    assert meta["n_cases_resumed"] == len(done) and meta["n_cases_run"] == 6 - len(done)
    assert len(_load(out)["checks"]) == 18


def test_degenerate_and_infinite_cases_run_to_the_end_with_plots(tmp_path):
    cases = [
        Case("ml", p=(0.5, 0.5), prior=0.0, k=1, n=(3, 5, 9)),
        Case("one", p=(1.0,), prior=1.0, k=1, n=(2, 4, 8)),
        Case("deg", p=(1.0, 0.0, 0.0), prior=0.5, k=2, n=(5, 10, 20, 40)),
    ]
    s = run(cases, budget=SMALL, seed=0, out=tmp_path / "d", search=False)
    assert len(s.checks) == 18
    assert len(list((tmp_path / "d" / "plots").glob("*.png"))) == 12
    doc = _load(tmp_path / "d")
    assert {c["verdict"] for c in doc["checks"] if c["case"]["name"] == "ml"} == {"inconclusive"}


def test_no_plots_means_no_plots(tmp_path):
    s = run(CASES[:1], budget=SMALL, seed=0, out=tmp_path / "np", search=False, plots=False)
    assert not list((tmp_path / "np").rglob("*.png"))
    assert (tmp_path / "np" / "report.md").exists() and s.checks


def test_resume_ignores_results_of_another_package_version(tmp_path):
    out = tmp_path / "v"
    run(CASES[:1], budget=SMALL, seed=0, out=out, search=False, plots=False)
    f = next((out / "cases").glob("*.json"))
    doc = json.loads(f.read_text())
    assert doc["zeta_theory"] == zt.__version__
    doc["zeta_theory"] = "0.0.0-other"
    f.write_text(json.dumps(doc))
    again = run(CASES[:1], budget=SMALL, seed=0, out=out, resume=True, search=False, plots=False)
    assert again.meta["n_cases_run"] == 1 and again.meta["n_cases_resumed"] == 0


def test_one_seed_rule():
    import numpy as np

    from verify.running.execution import child_seeds, derive_seed, root_seed

    for seed in (0, 12, 2**40):
        ours, spawned = child_seeds(seed, 4), np.random.SeedSequence(seed).spawn(4)
        assert [s.generate_state(4).tolist() for s in ours] == [s.generate_state(4).tolist() for s in spawned]
        assert derive_seed(seed, 2).generate_state(4).tolist() == spawned[2].generate_state(4).tolist()
    assert derive_seed(3, "a").spawn_key == derive_seed(3, "a").spawn_key != derive_seed(3, "b").spawn_key
    assert root_seed(7) == root_seed(np.int64(7)) == 7
    assert root_seed(np.random.SeedSequence(1)) == root_seed(np.random.SeedSequence(1)) < 2**63
    assert 0 <= root_seed(np.random.default_rng(1)) < 2**63 and 0 <= root_seed(None) < 2**63
    with pytest.raises(ValueError, match="rng"):
        root_seed(-1)
    with pytest.raises(TypeError, match="rng"):
        root_seed(True)


def test_format_number():
    import numpy as np

    from verify.reporting.numbers import format_number

    assert [format_number(x) for x in (0.123456, 3, np.int64(4), True, None, "x")] == [
        "0.1235",
        "3",
        "4",
        "True",
        "-",
        "x",
    ]
    assert [format_number(x, 3) for x in (float("inf"), -np.inf, np.nan, 1234.5)] == ["inf", "-inf", "nan", "1.23e+03"]
    assert [format_number(x, decimals=2) for x in (13.084, np.float64(0.005), None, np.inf)] == [
        "13.08",
        "0.01",
        "-",
        "inf",
    ]


@pytest.mark.full
@pytest.mark.parametrize(("fmt", "magic"), [("pdf", (b"%PDF",)), ("svg", (b"<?xml", b"<svg"))])
def test_plot_format_writes_files_of_that_format(tmp_path, fmt, magic):
    out = tmp_path / fmt
    run(CASES[:1], budget=SMALL, seed=0, out=out, search=False, plot_format=fmt)
    files = sorted((out / "plots").iterdir())
    assert files and all(f.suffix == f".{fmt}" for f in files)
    assert all(f.read_bytes().startswith(magic) for f in files)
    report = (out / "report.md").read_text()
    assert f".{fmt})" in report and ".png)" not in report
    # a rerun as PNG in the same folder leaves no stale figures of the other format
    run(CASES[:1], budget=SMALL, seed=0, out=out, search=False, resume=True)
    assert {f.suffix for f in (out / "plots").iterdir()} == {".png"}


@pytest.mark.full
def test_dpi_changes_the_png_size(tmp_path):
    import matplotlib.image

    sizes = {}
    for dpi in (60, 150):
        run(CASES[:1], budget=SMALL, seed=0, out=tmp_path / str(dpi), search=False, dpi=dpi)
        (f,) = (tmp_path / str(dpi) / "plots").glob("*-lemma1.png")
        sizes[dpi] = matplotlib.image.imread(f).shape[:2]
    assert sizes[150] == (660, 960)  # 6.4 x 4.4 in at 150 dpi
    assert sizes[60] == (264, 384)


@pytest.mark.parametrize(("kw", "word"), [({"plot_format": "jpg"}, "plot_format"), ({"dpi": 20}, "dpi")])
def test_bad_plot_options_are_refused_before_anything_is_written(tmp_path, kw, word):
    with pytest.raises(ValueError, match=word):
        run(CASES[:1], budget=SMALL, seed=0, out=tmp_path / "x", search=False, **kw)
    assert not (tmp_path / "x").exists()


def test_plots_name_every_line_and_clip_nothing(tmp_path, monkeypatch):
    """Each figure (drawn, not saved): as many legend entries as labelled artists, every drawn
    line labelled, mathtext labels, the case's p/prior/k in the title, all text inside the figure."""
    from verify.figures import lemmas as lemma_figures
    from verify.reporting import plots

    cases = [*CASES, Case("deg", p=(1.0, 0.0, 0.0), prior=0.5, k=2, n=(5, 10, 20, 40))]
    s = run(cases, budget=SMALL, seed=0, out=tmp_path / "o", search=False, plots=False)
    figs = []
    monkeypatch.setattr(lemma_figures, "figure_bytes", lambda fig: figs.append(fig) or b"\x89PNG")
    by_case: dict[str, list[dict]] = {}
    for c in s.checks:
        by_case.setdefault(c["case_key"], []).append(c)
    for cs in by_case.values():
        drawn = plots.render_case(cs)
        assert all(isinstance(v, bytes) for v in drawn.values()), drawn
    assert len(figs) == 3 * 4 + 2
    for fig in figs:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        box = fig.bbox
        w, h = fig.get_size_inches()
        # one panel 6.4 x 4.4 in; two 11 in wide, as tall as the legend's rows below the left one need
        assert (w, h) == (6.4, 4.4) or (w == 11.0 and 4.0 <= h <= 6.5), (w, h)
        for ax in fig.axes:
            # an errorbar is one entry (its container's label), its line and caps none of their own
            in_containers = {id(a) for c in ax.containers for a in c.get_children()}
            assert all(not c.get_label().startswith("_") for c in ax.containers)
            lines = [ln for ln in ax.get_lines() if len(ln.get_xdata()) and id(ln) not in in_containers]
            assert all(not ln.get_label().startswith("_") for ln in lines), [ln.get_label() for ln in lines]
            leg = ax.get_legend()
            handles, _ = ax.get_legend_handles_labels()
            if handles:
                assert leg is not None and len(leg.get_texts()) == len(handles)
            # labels, drawn tick labels, title and legend of the axes: all inside the figure
            bb = ax.get_tightbbox(renderer)
            assert box.x0 - 1 <= bb.x0 and bb.x1 <= box.x1 + 1 and box.y0 - 1 <= bb.y0 and bb.y1 <= box.y1 + 1, (
                ax.get_title(),
                bb,
                box,
            )
        title = fig.axes[0].get_title()
        assert "prior" in title and "$k=" in title and "$p=(" in title
        assert "$" in fig.axes[0].get_ylabel() or "ratio" in fig.axes[0].get_ylabel()
        plots.pyplot().close(fig)
