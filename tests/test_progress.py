"""Progress bars: on a terminal or with --progress, on stderr; nothing with --no-progress, off a
terminal or under CI; the results do not depend on them."""

import io
import json

import pytest

from verify.cli import main
from verify.running.progress import progress_bar, progress_enabled, progress_setting, track

CASES = """
[[case]]
name = "tiny"
p = [0.6, 0.4]
prior = 1.0
k = 1
n = [3, 5, 8, 12]

[[case]]
name = "three"
p = [0.5, 0.3, 0.2]
prior = 0.5
k = 2
n = [6, 10, 14]
claims = ["lemma1", "eq11"]
"""


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_switch_resolves_explicit_then_setting_then_auto(monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    monkeypatch.setattr("sys.stderr", io.StringIO())
    assert progress_enabled() is False  # not a terminal
    monkeypatch.setattr("sys.stderr", _Tty())
    assert progress_enabled() is True
    monkeypatch.setenv("CI", "true")
    assert progress_enabled() is False  # CI: silent even on a terminal
    with progress_setting(True):
        assert progress_enabled() is True
        with progress_setting(None):  # None keeps the enclosing setting
            assert progress_enabled() is True
        with progress_setting(False):
            assert progress_enabled() is False
            assert progress_enabled(True) is True  # an explicit argument wins
    with pytest.raises(TypeError, match="progress='yes'"):
        progress_enabled("yes")


def test_track_yields_the_items_unchanged_and_draws_only_when_on(monkeypatch):
    err = io.StringIO()
    monkeypatch.setattr("sys.stderr", err)
    items = [3, 1, 2]
    assert list(track(iter(items), total=3, desc="things")) == items
    assert err.getvalue() == ""  # auto, not a terminal
    assert list(track(items, desc="things", enabled=True)) == items
    assert "things" in err.getvalue() and "3/3" in err.getvalue()
    err.truncate(0)
    err.seek(0)
    with progress_setting(False), progress_bar(5, "quiet") as bar:
        bar.update(5)
        assert not bar.active
    assert err.getvalue() == ""


def test_track_closes_its_bar_when_interrupted(monkeypatch):
    err = io.StringIO()
    monkeypatch.setattr("sys.stderr", err)

    def boom():
        yield 1
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        list(track(boom(), total=2, desc="work", enabled=True))
    assert "work" in err.getvalue() and "1/2" in err.getvalue()


def _lemmas(tmp_path, name, *flags):
    f = tmp_path / "cases.toml"
    f.write_text(CASES)
    out = tmp_path / name
    assert main(["lemmas", "--cases", str(f), "--out", str(out), "--no-search", *flags]) == 0
    return json.loads((out / "results.json").read_text())


def _numbers(results):
    return [{k: v for k, v in c.items() if "wall_time" not in k} for c in results["checks"]]


def test_lemmas_progress_on_stderr_only_when_asked_and_same_results(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    on = _lemmas(tmp_path, "on", "--progress")
    err = capsys.readouterr().err
    assert "cases" in err and "2/2" in err and "plots" in err
    off = _lemmas(tmp_path, "off", "--no-progress")
    assert capsys.readouterr().err == ""
    auto = _lemmas(tmp_path, "auto")  # stderr captured: not a terminal
    assert capsys.readouterr().err == ""
    assert _numbers(on) == _numbers(off) == _numbers(auto)


def test_lemmas_search_has_its_bar(tmp_path, capsys):
    f = tmp_path / "cases.toml"
    f.write_text(CASES)
    assert (
        main(["lemmas", "--cases", str(f), "--out", str(tmp_path / "o"), "--claim", "eq11", "--no-plots", "--progress"])
        == 0
    )
    assert "search" in capsys.readouterr().err


@pytest.mark.full
def test_learner_and_experiments_have_bars(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = ["learner", "zeta_theory:DirichletLearner", "--claim", "api", "--claim", "lemma1", "--out", "l"]
    main([*args, "--progress"])
    assert "learner checks" in capsys.readouterr().err
    main([*args, "--no-progress"])
    assert "learner checks" not in capsys.readouterr().err
    ex = ["experiments", "--experiment", "3", "--runs", "2", "--steps", "60", "--out"]
    assert main([*ex, "e1", "--progress"]) == 0
    err = capsys.readouterr().err
    assert "experiment tasks" in err and "5/5" in err
    assert main([*ex, "e2", "--no-progress"]) == 0
    assert "experiment tasks" not in capsys.readouterr().err
    a = json.loads((tmp_path / "e1" / "results.json").read_text())["experiments"]
    b = json.loads((tmp_path / "e2" / "results.json").read_text())["experiments"]
    strip = {
        e: {n: {k: v for k, v in ag.items() if "seconds" not in k} for n, ag in x["agents"].items()}
        for e, x in a.items()
    }
    strip_b = {
        e: {n: {k: v for k, v in ag.items() if "seconds" not in k} for n, ag in x["agents"].items()}
        for e, x in b.items()
    }
    assert strip == strip_b


def _double(x):
    return 2 * x


def test_stored_tasks_count_resumed_ones_and_give_the_same_results(tmp_path, capsys):
    # the pipeline of cases, experiment tasks and Lemma 4 configurations (run_stored, desc=...)
    from verify.running.execution import SerialExecutor
    from verify.running.store import TaskStore, run_stored

    tasks = [(f"t{i}", (i,)) for i in range(4)]
    settings = {f"t{i}": {"i": i} for i in range(4)}
    store = TaskStore(tmp_path / "t", "demo")
    with progress_setting(True):
        first, _ = run_stored(_double, tasks[:2], store, settings, SerialExecutor(), desc="configurations")
        again, n_resumed = run_stored(
            _double, tasks, store, settings, SerialExecutor(), resume=True, desc="configurations"
        )
    err = capsys.readouterr().err
    assert "configurations" in err and "2/2" in err and "4/4" in err
    assert n_resumed == 2 and list(again.values()) == [0, 2, 4, 6] and list(first.values()) == [0, 2]
    with progress_setting(False):
        quiet, _ = run_stored(_double, tasks, TaskStore(tmp_path / "u", "demo"), settings, SerialExecutor(), desc="x")
    assert capsys.readouterr().err == "" and quiet == again


def _sleep_then(key_delay):
    import time

    time.sleep(key_delay)
    return key_delay


def test_over_an_executor_the_bar_counts_tasks_as_they_complete(capsys):
    # the bar wraps run_tasks, which yields futures as they complete (a pool, or dask's executor)
    import concurrent.futures as cf

    from verify.running.execution import run_tasks

    with cf.ThreadPoolExecutor(2) as ex, progress_setting(True):
        order = [
            key
            for key, _ in track(
                run_tasks(_sleep_then, [("slow", (0.5,)), ("fast", (0.0,))], ex), total=2, desc="futures"
            )
        ]
    assert order == ["fast", "slow"]  # completion order, not submission order
    err = capsys.readouterr().err
    assert "futures" in err and "2/2" in err


def test_learner_plots_have_a_bar(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    main(["learner", "zeta_theory:DirichletLearner", "--claim", "lemma1", "--out", "l", "--progress"])
    err = capsys.readouterr().err
    assert "learner checks" in err and "plots" in err
