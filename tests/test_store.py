"""The task store and the one pipeline every command runs on: saved as finished, reused only for
the same settings, format and version, never trusted when damaged, identical on any executor, and
an interrupt keeps every finished task."""

import json

import pytest

from verify.running import store as st
from verify.running.execution import executor
from verify.running.store import STORE_FORMAT, TaskStore, run_stored, task_file_name


def square(x):
    return {"x": x, "square": x * x}


def interrupt_at_three(x):
    if x == 3:
        raise KeyboardInterrupt
    return {"x": x, "square": x * x}


TASKS = [((i,), (i,)) for i in range(6)]
SETTINGS = {(i,): {"x": i, "rule": "square"} for i in range(6)}


def test_save_then_load_and_every_mismatch_is_recomputed(tmp_path, monkeypatch):
    s = TaskStore(tmp_path, "demo")
    s.save(("a", 1.5), {"p": [1, 2]}, {"r": 1})
    assert s.path(("a", 1.5)).name == "a-1p5.json"
    assert s.load(("a", 1.5), {"p": [1, 2]}) == {"r": 1}
    assert s.load(("a", 1.5), {"p": (1, 2)}) == {"r": 1}  # compared as JSON
    assert s.load(("a", 1.5), {"p": [1, 3]}) is None  # other settings
    assert TaskStore(tmp_path, "other").load(("a", 1.5), {"p": [1, 2]}) is None  # other kind
    assert s.load(("b",), {}) is None  # missing
    doc = json.loads(s.path(("a", 1.5)).read_text())
    assert doc["format"] == STORE_FORMAT and doc["kind"] == "demo"
    s.path(("a", 1.5)).write_text(json.dumps(dict(doc, format=STORE_FORMAT - 1)))
    assert s.load(("a", 1.5), {"p": [1, 2]}) is None  # another format
    s.path(("a", 1.5)).write_text(json.dumps(doc))
    monkeypatch.setattr(st, "_package_version", lambda: "99.0")
    assert s.load(("a", 1.5), {"p": [1, 2]}) is None  # another package version
    monkeypatch.undo()
    s.path(("a", 1.5)).write_text("{not json")
    assert s.load(("a", 1.5), {"p": [1, 2]}) is None  # damaged


def test_decode_rejects_bad_contents_instead_of_crashing(tmp_path):
    s = TaskStore(tmp_path, "demo")
    s.save("k", {}, {"curve": [1, 2]})
    assert s.load("k", {}, decode=lambda r: r["curve"][1]) == 2
    assert s.load("k", {}, decode=lambda r: r["missing"]) is None
    assert s.load("k", {}, decode=lambda r: None) is None


def test_file_names_are_path_safe():
    assert task_file_name("../etc/passwd") == ".._etc_passwd.json"
    assert task_file_name((1, "zeta-R-MAX")) == "1-zeta-R-MAX.json"


@pytest.mark.parametrize("workers", [None, 2])
def test_pipeline_results_do_not_depend_on_the_executor(tmp_path, workers):
    with executor(workers) as ex:
        got, n_resumed = run_stored(square, TASKS, TaskStore(tmp_path, "demo"), SETTINGS, ex)
    assert n_resumed == 0 and list(got) == [k for k, _ in TASKS]
    assert [r["square"] for r in got.values()] == [0, 1, 4, 9, 16, 25]
    assert len(list(tmp_path.glob("*.json"))) == 6


def test_interrupt_keeps_finished_tasks_and_resume_runs_only_the_rest(tmp_path):
    store = TaskStore(tmp_path, "demo")
    with executor(None) as ex, pytest.raises(KeyboardInterrupt):
        run_stored(interrupt_at_three, TASKS, store, SETTINGS, ex)
    assert sorted(p.name for p in tmp_path.glob("*.json")) == ["0.json", "1.json", "2.json"]
    assert not list(tmp_path.glob("*.tmp"))
    calls = []

    def counted(x):
        calls.append(x)
        return square(x)

    with executor(None) as ex:
        got, n_resumed = run_stored(counted, TASKS, store, SETTINGS, ex, resume=True)
    assert n_resumed == 3 and calls == [3, 4, 5]
    assert [r["square"] for r in got.values()] == [0, 1, 4, 9, 16, 25]
    # without resume everything is recomputed
    calls.clear()
    with executor(None) as ex:
        run_stored(counted, TASKS, store, SETTINGS, ex, resume=False)
    assert calls == [0, 1, 2, 3, 4, 5]


def test_a_changed_setting_recomputes_only_that_task(tmp_path):
    store = TaskStore(tmp_path, "demo")
    with executor(None) as ex:
        run_stored(square, TASKS, store, SETTINGS, ex)
    changed = dict(SETTINGS)
    changed[(4,)] = {"x": 4, "rule": "cube"}
    calls = []

    def counted(x):
        calls.append(x)
        return square(x)

    with executor(None) as ex:
        _, n_resumed = run_stored(counted, TASKS, store, changed, ex, resume=True)
    assert n_resumed == 5 and calls == [4]
