"""Hardening: bad input is refused early, with one line naming the argument, the file or the limit."""

import re

import pytest

from verify import cli
from verify.cases import parse_case
from zeta_theory.validation import check_int

#: seconds from the signal to the interrupt being handled that the signal trials accept (measured:
#: 0.1-0.14 s idle, 1.05 s once for a local Dask cluster on a loaded machine; see docs/reliability.md)
HANDLED_WITHIN_S = 5.0


def _main(capsys, *argv):
    rc = cli.main(list(argv))
    err = capsys.readouterr().err
    return rc, err


def _one_line_error(rc, err):
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("zeta-verify: error: "), err
    assert "Traceback" not in err
    return lines[0]


# -- 1. integer bounds --------------------------------------------------------------------------
@pytest.mark.parametrize("x", [1e308, 1e20, 2.0**60, -1e300])
def test_check_int_rejects_inexact_large_floats(x):
    with pytest.raises(ValueError, match="n="):
        check_int(x, "n")


def test_check_int_still_accepts_exact_floats_and_big_ints():
    assert check_int(3.0, "n") == 3
    assert check_int(2.0**53, "n") == 2**53
    assert check_int(10**30, "n") == 10**30


@pytest.mark.parametrize(
    ("table", "needle"),
    [
        ({"p": [0.5, 0.5], "k": 1, "n": [10**8]}, "n=100000000 must be <= 10000000"),
        ({"p": [0.5, 0.5], "k": 1, "n": [1e308]}, "n=1e+308"),
        ({"p": [0.5, 0.5], "k": 10**12, "n": [10]}, "k=1000000000000 must be <= "),
        ({"p": [0.5, 0.5], "k": 1, "n": list(range(2, 1100))}, "at most 1000"),
        ({"p": [1 / 1001] * 1001, "k": 1, "n": [10]}, "must be <= 1000"),
    ],
)
def test_case_sizes_are_bounded(table, needle):
    with pytest.raises(ValueError) as info:
        parse_case(table)
    assert needle in str(info.value)


def test_cli_rejects_huge_n_before_creating_anything(tmp_path, capsys):
    f = tmp_path / "c.toml"
    f.write_text("[[case]]\np = [0.5, 0.5]\nk = 1\nn = [1e12]\n")
    out = tmp_path / "out"
    rc, err = _main(capsys, "lemmas", "--cases", str(f), "--out", str(out))
    line = _one_line_error(rc, err)
    assert "n=" in line
    assert not out.exists()


# -- 2. empty --out / --dask --------------------------------------------------------------------
@pytest.mark.parametrize(
    "argv",
    [
        ["lemmas", "--out", ""],
        ["lemmas", "--dask", ""],
        ["experiments", "--out", ""],
        ["experiments", "--dask", ""],
        ["learner", "--out", ""],
    ],
)
def test_empty_out_or_dask_is_refused(argv, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, err = _main(capsys, *argv)
    line = _one_line_error(rc, err)
    assert argv[1] in line and "must not be empty" in line
    assert list(tmp_path.iterdir()) == []


def test_ensure_out_dir_refuses_empty(tmp_path, monkeypatch):
    from verify.running.store import ensure_out_dir

    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match="out=''"):
        ensure_out_dir("")


# -- 3. case and instance files -----------------------------------------------------------------
def _npz(tmp_path, name="inst.npz", **arrays):
    import numpy as np

    f = tmp_path / name
    with open(f, "wb") as fh:
        np.savez(fh, **arrays)
    return f


def _good_arrays():
    import numpy as np

    T = np.full((2, 1, 2), 0.5)
    return {"T": T, "R": np.array([0.0, 1.0])}


def test_deeply_nested_case_file_is_one_line(tmp_path, capsys):
    f = tmp_path / "deep.toml"
    f.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    out = tmp_path / "out"
    rc, err = _main(capsys, "lemmas", "--cases", str(f), "--out", str(out))
    line = _one_line_error(rc, err)
    assert str(f) in line
    assert not out.exists()


def _bad_instances(tmp_path):
    import numpy as np

    good = _npz(tmp_path, **_good_arrays())
    data = good.read_bytes()
    empty = tmp_path / "empty.npz"
    empty.write_bytes(b"")
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(data[: len(data) // 2])
    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(data[:60] + bytes(b ^ 0xFF for b in data[60:200]) + data[200:])
    npy = tmp_path / "T.npy"
    np.save(npy, np.full((2, 1, 2), 0.5))
    text = tmp_path / "text.npz"
    text.write_text("hello, not an archive\n")
    obj = _npz(tmp_path, "obj.npz", T=np.array([{"a": 1}, None], dtype=object), R=np.zeros(2))
    return [empty, truncated, corrupt, npy, text, obj]


def test_bad_instance_files_raise_value_error_naming_the_file(tmp_path):
    from zeta_theory.rl.gridworld import load_instance

    for f in _bad_instances(tmp_path):
        with pytest.raises(ValueError) as info:
            load_instance(f)
        assert str(f) in str(info.value), (f, info.value)


def test_good_instance_still_loads(tmp_path):
    from zeta_theory.rl.gridworld import load_instance

    mdp = load_instance(_npz(tmp_path, **_good_arrays()))
    assert mdp.n_states == 2


def test_bad_instance_files_on_the_cli(tmp_path, capsys):
    out = tmp_path / "out"
    for f in _bad_instances(tmp_path):
        rc, err = _main(capsys, "experiments", "--instance", str(f), "--out", str(out), "--runs", "1", "--steps", "5")
        line = _one_line_error(rc, err)
        assert str(f) in line
        assert not out.exists()


def test_fifo_and_devices_are_refused(tmp_path, capsys):
    import os

    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    out = tmp_path / "out"
    for path in (str(fifo), "/dev/zero", str(tmp_path)):
        rc, err = _main(capsys, "lemmas", "--cases", path, "--out", str(out))
        assert "regular file" in _one_line_error(rc, err) and path in err
        rc, err = _main(capsys, "experiments", "--instance", path, "--out", str(out))
        assert "regular file" in _one_line_error(rc, err) and path in err
    assert not out.exists()


def test_oversized_files_are_refused_before_reading(tmp_path, monkeypatch):
    from verify import cases
    from zeta_theory.rl import gridworld

    f = tmp_path / "big.toml"
    f.write_text("# " + "x" * 100 + "\n")
    monkeypatch.setattr(cases, "MAX_CASE_FILE_BYTES", 50)
    with pytest.raises(ValueError, match="at most 50 bytes"):
        cases.load_cases(f)
    g = _npz(tmp_path, **_good_arrays())
    monkeypatch.setattr(gridworld, "MAX_INSTANCE_BYTES", 50)
    with pytest.raises(ValueError, match="at most 50 bytes"):
        gridworld.load_instance(g)


# -- 4. numeric API validation ------------------------------------------------------------------
def _mdp_arrays():
    import numpy as np

    T = np.zeros((2, 2, 2))
    T[:, 0, 0] = 1.0
    T[:, 1, 1] = 1.0
    R = np.array([[0.0, 1.0], [1.0, 0.0]])
    return T, R


@pytest.mark.parametrize("prior", [1e308, [1e300, 1e300], [1e301]])
def test_dirichlet_prior_whose_total_overflows_is_refused(prior):
    from zeta_theory import DirichletLearner

    with pytest.raises(ValueError, match="prior=.*total pseudo-count"):
        DirichletLearner(prior)


def test_dirichlet_scalar_prior_total_checked_against_s():
    from zeta_theory import DirichletLearner

    learner = DirichletLearner(6e299)
    with pytest.raises(ValueError, match="prior=.*S=2"):
        learner.predict([1.0, 1.0])
    assert DirichletLearner(1.0).predict([1.0, 1.0]).tolist() == [0.5, 0.5]


@pytest.mark.parametrize("policy", [[0, -1], [0, 2], [0, 1, 0]])
def test_policy_evaluation_refuses_bad_actions(policy):
    import numpy as np

    from zeta_theory.rl.mdp import policy_evaluation

    T, R = _mdp_arrays()
    with pytest.raises(ValueError, match=r"policy=.*(\[0, 2\)|shape)"):
        policy_evaluation(T, R, np.array(policy), 0.9)


def test_evaluate_refuses_non_probability_rows():
    import numpy as np

    from zeta_theory.rl.mdp import FiniteMDP

    T, R = _mdp_arrays()
    mdp = FiniteMDP(T, R)
    with pytest.raises(ValueError, match="policy=.*probabilities"):
        mdp.evaluate(np.array([[2.0, -1.0], [0.5, 0.5]]), 0.9)
    with pytest.raises(ValueError, match="policy=.*summing to 1"):
        mdp.evaluate(np.array([[0.7, 0.7], [0.5, 0.5]]), 0.9)
    V = mdp.evaluate(np.array([[0.0, 1.0], [1.0, 0.0]]), 0.9)
    assert np.allclose(V, mdp.evaluate(np.array([1, 0]), 0.9))


def test_planners_validate_rows_and_rewards():
    import numpy as np

    from zeta_theory.rl.planning import policy_iteration, value_iteration

    T, R = _mdp_arrays()
    T_bad = T.copy()
    T_bad[0, 0] = [1.0, 0.4]
    for planner in (value_iteration, policy_iteration):
        with pytest.raises(ValueError, match="T=.*rows summing to 1"):
            planner(T_bad, R, 0.9)
        R_bad = R.copy()
        R_bad[0, 0] = np.nan
        with pytest.raises(ValueError, match="r=.*finite"):
            planner(T, R_bad, 0.9)
        assert planner(T, R, 0.9).converged


@pytest.mark.parametrize("reward", [float("nan"), float("inf"), -float("inf")])
def test_lockstep_observe_refuses_non_finite_rewards(reward):
    import numpy as np

    from zeta_theory.rl.agents import LockstepAgent, RMax

    agent = LockstepAgent(2, 2, RMax(m=2), gamma=0.9, seeds=(0,))
    before = agent.R_hat.copy()
    with pytest.raises(ValueError, match="reward=.*finite"):
        agent.observe(np.array([0]), np.array([1]), np.array([1]), reward)
    assert np.array_equal(agent.R_hat, before, equal_nan=True)
    assert agent.counts.sum() == 0


# -- 5. report tables and file modes ------------------------------------------------------------
def _report_md(tmp_path, names):
    from verify.reporting.report import _markdown

    checks = [
        {
            "case": {"name": name},
            "claim": "someclaim",
            "verdict": "holds",
            "statistic": 0.5,
            "ci": [0.1, 0.9],
            "details": {"method": "exact", "reason": "a | b\nc"},
        }
        for name in names
    ]
    meta = {
        "budget": {"name": "quick"},
        "seed": 0,
        "n_cases": len(names),
        "n_cases_resumed": 0,
        "wall_time_s": 1.0,
        "alpha_familywise": 0.01,
        "multiple_testing": "holm",
        "mc_retry": "none",
        "versions": {"numpy": "x"},
    }
    return _markdown(checks, meta, [], {}, tmp_path)


def _table_rows(md):
    rows = [line for line in md.splitlines() if line.startswith("|")]
    return rows


def test_case_names_with_pipes_and_newlines_keep_report_tables_intact(tmp_path):
    md = _report_md(tmp_path, ["plain", "a|b", "two\nlines", "back\\|slash"])
    rows = _table_rows(md)
    # verdict table: header, rule, 4 rows; claim table: header, rule, 4 rows
    assert len(rows) == 12
    for row in rows:
        cells = re.split(r"(?<!\\)\|", row)[1:-1]
        assert len(cells) in (2, 6), row
    assert "| a\\|b |" in md and "two<br>lines" in md


def test_atomic_writes_honour_the_umask(tmp_path):
    import os

    from verify.running.store import atomic_write_text

    old = os.umask(0o022)
    try:
        p = atomic_write_text(tmp_path / "a.txt", "x")
        assert p.stat().st_mode & 0o777 == 0o644
        os.umask(0o077)
        q = atomic_write_text(tmp_path / "b.txt", "x")
        assert q.stat().st_mode & 0o777 == 0o600
        os.umask(0o002)
        r = atomic_write_text(tmp_path / "a.txt", "y")
        assert r.stat().st_mode & 0o777 == 0o664
    finally:
        os.umask(old)
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


# -- 6. .npz arrays checked from their headers before loading -----------------------------------
def _bomb(tmp_path, shape=(8000, 2, 8000)):
    """A small, highly compressed .npz whose T inflates to shape (8000, 2, 8000) float64 (1 GB)."""
    import zipfile

    from numpy.lib import format as npy_format

    f = tmp_path / "bomb.npz"
    import numpy as np

    with zipfile.ZipFile(f, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        with zf.open("T.npy", "w", force_zip64=True) as fh:
            npy_format.write_array_header_1_0(fh, {"descr": "<f8", "fortran_order": False, "shape": shape})
            chunk = bytes(8 * 1024 * 1024)
            total = 8 * shape[0] * shape[1] * shape[2]
            for _ in range(total // len(chunk)):
                fh.write(chunk)
            fh.write(bytes(total % len(chunk)))
        with zf.open("R.npy", "w") as fh:
            np.lib.format.write_array(fh, np.zeros(shape[0]))
    return f


def test_npz_bomb_is_refused_from_its_header_before_loading(tmp_path, monkeypatch):
    import numpy as np

    from zeta_theory.rl import gridworld

    f = _bomb(tmp_path)
    assert f.stat().st_size < 5 * 2**20  # about 1 MB on disk
    loads = []
    monkeypatch.setattr(np.lib.format, "read_array", lambda *a, **k: loads.append(a) or 1 / 0)
    with pytest.raises(ValueError) as info:
        gridworld.load_instance(f)
    msg = str(info.value)
    assert str(f) in msg and "'T'" in msg and "(8000, 2, 8000)" in msg and "MiB" in msg
    assert loads == []  # no array was read


def test_npz_headers_read_shapes_and_dtypes(tmp_path):
    import numpy as np

    from zeta_theory.rl.gridworld import npz_headers

    f = _npz(tmp_path, T=np.zeros((3, 2, 3), dtype=np.float32), R=np.arange(3), actions=np.array(["a", "b"]))
    h = npz_headers(f)
    assert h["T"] == ((3, 2, 3), np.dtype(np.float32))
    assert h["R"][0] == (3,) and h["R"][1].kind == "i"
    assert h["actions"][1].kind == "U"


@pytest.mark.parametrize(
    ("arrays", "needle"),
    [
        ({"T": "object", "R": "zeros"}, "array 'T' of instance=.* dtype object"),
        ({"T": "good", "R": "object"}, "array 'R' of instance=.* dtype object"),
        ({"T": "good", "R": "zeros", "goal": "object"}, "array 'goal' of instance=.* dtype object"),
        ({"T": "strings", "R": "zeros"}, "array 'T' of instance=.* real numbers"),
        ({"T": "flat", "R": "zeros"}, r"array 'T' of instance=.* shape \(S, A, S\), got \(2, 4\)"),
    ],
)
def test_npz_bad_dtypes_and_shapes_name_the_array(tmp_path, arrays, needle):
    import numpy as np

    from zeta_theory.rl.gridworld import load_instance

    kinds = {
        "object": np.array([{"a": 1}, None], dtype=object),
        "zeros": np.zeros(2),
        "good": np.full((2, 1, 2), 0.5),
        "strings": np.array(["a", "b"]),
        "flat": np.full((2, 4), 0.25),
    }
    f = _npz(tmp_path, **{k: kinds[v] for k, v in arrays.items()})
    with pytest.raises(ValueError, match=needle):
        load_instance(f)


@pytest.mark.full
def test_npz_bomb_on_the_cli_is_one_line_and_creates_nothing(tmp_path, capsys):
    f = _bomb(tmp_path)
    out = tmp_path / "a" / "out"
    rc, err = _main(capsys, "experiments", "--instance", str(f), "--out", str(out), "--runs", "1", "--steps", "5")
    line = _one_line_error(rc, err)
    assert str(f) in line and "'T'" in line
    assert not (tmp_path / "a").exists()


# -- 7. user code: SystemExit and exceptions (repr included) are the learner's fault -------------
_TINY_CASES = '[[case]]\nname = "tiny"\np = [0.3, 0.7]\nk = 1\nn = [4, 8, 16]\nclaims = ["lemma3"]\n'

_LAPLACE = """
import numpy as np

class L:
    def predict(self, counts):
        c = np.asarray(counts, dtype=float)
        {predict_extra}
        return (c + 1) / (c + 1).sum(-1, keepdims=True)
{repr_extra}
"""


def _learner_module(tmp_path, monkeypatch, name, *, head="", predict_extra="", repr_extra=""):
    import sys

    (tmp_path / f"{name}.py").write_text(
        head + _LAPLACE.format(predict_extra=predict_extra or "pass", repr_extra=repr_extra)
    )
    (tmp_path / "tiny.toml").write_text(_TINY_CASES)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", list(sys.path))
    monkeypatch.delitem(sys.modules, name, raising=False)
    return f"{name}:L"


def test_sys_exit_at_import_is_one_line_exit_2(tmp_path, monkeypatch, capsys):
    target = _learner_module(tmp_path, monkeypatch, "exit_at_import", head="import sys\nsys.exit(3)\n")
    out = tmp_path / "out"
    rc, err = _main(capsys, "learner", target, "--out", str(out), "--cases", "tiny.toml")
    line = _one_line_error(rc, err)
    assert "exit_at_import" in line and "SystemExit(3)" in line
    assert not out.exists()


@pytest.mark.parametrize(
    ("where", "kwargs"),
    [
        ("construction", {"repr_extra": "    def __init__(self):\n        raise SystemExit(5)\n"}),
        ("attribute", {"head": "def __getattr__(name):\n    raise SystemExit(4)\n"}),
    ],
)
def test_sys_exit_while_building_the_learner_is_one_line(tmp_path, monkeypatch, capsys, where, kwargs):
    target = _learner_module(tmp_path, monkeypatch, f"exit_in_{where}", **kwargs)
    if where == "attribute":
        target = target.replace(":L", ":Missing")
    rc, err = _main(capsys, "learner", target, "--out", str(tmp_path / "out"), "--cases", "tiny.toml")
    line = _one_line_error(rc, err)
    assert "SystemExit" in line
    assert not (tmp_path / "out").exists()


def test_predict_raising_system_exit_fails_its_checks_and_saves_the_run(tmp_path, monkeypatch, capsys):
    import json

    target = _learner_module(
        tmp_path, monkeypatch, "exit_in_predict", predict_extra="if c.sum() > 1e5:\n            raise SystemExit(7)"
    )
    out = tmp_path / "out"
    rc = cli.main(["learner", target, "--out", str(out), "--cases", "tiny.toml", "--no-plots"])
    printed = capsys.readouterr()
    assert rc == 1 and "Traceback" not in printed.err
    assert "SystemExit(7)" in printed.out
    doc = json.loads((out / "results.json").read_text())
    statuses = {r["check"]: r["status"] for r in doc["learner_checks"]}
    assert len(statuses) == 6  # every check is reported
    assert "failed" in statuses.values() and "passed" in statuses.values()
    assert any("SystemExit(7)" in r["message"] for r in doc["learner_checks"])


@pytest.mark.parametrize("exc", ["RuntimeError('no repr')", "SystemExit(9)"])
def test_learner_whose_repr_raises_is_reported_and_saved(tmp_path, monkeypatch, capsys, exc):
    import json

    target = _learner_module(
        tmp_path, monkeypatch, "bad_repr_" + exc[:3], repr_extra=f"    def __repr__(self):\n        raise {exc}\n"
    )
    out = tmp_path / "out"
    rc = cli.main(["learner", target, "--out", str(out), "--cases", "tiny.toml", "--no-plots"])
    printed = capsys.readouterr()
    assert rc in (0, 1) and "Traceback" not in printed.err
    warning = [line for line in printed.err.splitlines() if line]
    assert len(warning) == 1 and "repr raised" in warning[0]
    doc = json.loads((out / "results.json").read_text())
    assert len(doc["learner_checks"]) == 6 and doc["checks"]
    assert "repr raised" in doc["meta"]["learner"]["repr"]
    assert list((out / "learner").iterdir())  # the lemma result was saved


def test_safe_repr_and_short_repr_never_raise():
    from zeta_theory.validation import safe_repr

    class Bad:
        def __repr__(self):
            raise ValueError("boom")

    class Exits:
        def __repr__(self):
            raise SystemExit(2)

    assert safe_repr(Bad()) == "<Bad object; repr raised ValueError: boom>"
    assert "SystemExit" in safe_repr(Exits())
    from zeta_theory.validation import short_repr

    assert "repr raised" in short_repr(Bad())


def test_check_learner_api_catches_system_exit_from_predict():
    import numpy as np

    from verify.learner_checks import check_learner

    class Exits:
        def predict(self, counts):
            c = np.asarray(counts, dtype=float)
            if c.shape[-1] == 3:  # an S it "does not support": supported_sizes survives it
                raise SystemExit(11)
            if c.sum() > 1e5:
                raise SystemExit(12)
            return (c + 1) / (c + 1).sum(-1, keepdims=True)

    statuses = check_learner(Exits(), claims=["api"], on_fail=None, rng=0)
    assert any("SystemExit(12)" in s.message for s in statuses if s.status == "failed")
    assert any(s.status == "passed" for s in statuses)


def test_oversized_learner_module_is_refused_before_import(tmp_path, monkeypatch, capsys):
    from verify.cli import learner as learner_cli

    target = _learner_module(tmp_path, monkeypatch, "big_module", head="# " + "x" * 200 + "\n")
    monkeypatch.setattr(learner_cli, "MAX_MODULE_BYTES", 100)
    rc, err = _main(capsys, "learner", target, "--out", str(tmp_path / "out"), "--cases", "tiny.toml")
    line = _one_line_error(rc, err)
    assert "big_module.py" in line and "at most 100 bytes" in line
    assert not (tmp_path / "out").exists()


# -- 8. an unreachable --dask address creates nothing ---------------------------------------------
@pytest.mark.parametrize("command", ["lemmas", "experiments"])
def test_unreachable_dask_leaves_no_folders_behind(tmp_path, capsys, monkeypatch, command):
    pytest.importorskip("dask.distributed")
    import socket

    from verify.running import execution

    monkeypatch.setattr(execution, "DASK_CONNECT_TIMEOUT", "1s")
    with socket.socket() as s:  # a free port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "a" / "b" / "out"
    extra = ["--runs", "1", "--steps", "5"] if command == "experiments" else ["--budget", "quick"]
    rc, err = _main(capsys, command, "--dask", f"tcp://127.0.0.1:{port}", "--out", str(out), *extra)
    line = _one_line_error(rc, err)
    assert "dask=" in line and "cannot reach" in line
    assert list(tmp_path.iterdir()) == []


def test_ensure_out_dir_removes_the_folders_it_made_when_unwritable(tmp_path, monkeypatch):
    import tempfile

    from verify.running import store

    def refuse(*a, **k):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(tempfile, "NamedTemporaryFile", refuse)
    with pytest.raises(ValueError, match="not a writable directory"):
        store.ensure_out_dir(tmp_path / "x" / "y" / "out")
    assert list(tmp_path.iterdir()) == []


# -- 9. resume never trusts a saved file: schema and checksum ------------------------------------
_TWO_CASES = (
    '[[case]]\nname = "one"\np = [0.3, 0.7]\nk = 1\nn = [4, 8]\nclaims = ["lemma3"]\n'
    '[[case]]\nname = "two"\np = [0.5, 0.5]\nk = 1\nn = [4, 8]\nclaims = ["lemma3"]\n'
)


def _lemmas(tmp_path, capsys, *extra):
    f = tmp_path / "two.toml"
    f.write_text(_TWO_CASES)
    rc = cli.main(["lemmas", "--cases", str(f), "--out", str(tmp_path / "out"), "--no-search", "--no-plots", *extra])
    return rc, capsys.readouterr()


def _results(tmp_path):
    import json

    return json.loads((tmp_path / "out" / "results.json").read_text())


def _tamper_all(tmp_path, edit):
    import json

    files = sorted((tmp_path / "out" / "cases").glob("*.json"))
    for f in files:
        doc = json.loads(f.read_text())
        edit(doc)
        f.write_text(json.dumps(doc))
    return files


def _reseal(doc):
    from verify.running.store import payload_checksum

    doc["checksum"] = payload_checksum({k: doc[k] for k in ("format", "zeta_theory", "kind", "settings", "result")})


@pytest.mark.parametrize(
    ("name", "edit", "reason"),
    [
        ("checks emptied", lambda d: d["result"].update(checks=[]), "checksum mismatch"),
        ("verdict edited", lambda d: d["result"]["checks"][0].update(verdict="holds", statistic=0.0), "checksum"),
        ("old format without checksum", lambda d: (d.pop("checksum"), d.update(format=2)), "format 2"),
        ("checksum removed", lambda d: d.pop("checksum"), "checksum mismatch"),
        ("checks emptied, resealed", lambda d: (d["result"].update(checks=[]), _reseal(d)), "wrong structure"),
        ("no wall time, resealed", lambda d: (d["result"].pop("wall_time_s"), _reseal(d)), "wrong structure"),
        ("checks a string, resealed", lambda d: (d["result"].update(checks="x"), _reseal(d)), "wrong structure"),
        ("check a list, resealed", lambda d: (d["result"].update(checks=[[1]]), _reseal(d)), "wrong structure"),
        ("case a string, resealed", lambda d: (d["result"]["checks"][0].update(case="x"), _reseal(d)), "structure"),
        ("result a list, resealed", lambda d: (d.update(result=[1, 2]), _reseal(d)), "wrong structure"),
        ("not a dict", lambda d: (d.clear(), d.update(a=1)), "not a task file"),
    ],
)
def test_resume_recomputes_tampered_case_files_and_says_which(tmp_path, capsys, name, edit, reason):
    rc, _ = _lemmas(tmp_path, capsys)
    assert rc == 0
    before = _results(tmp_path)["checks"]
    files = _tamper_all(tmp_path, edit)
    rc, printed = _lemmas(tmp_path, capsys, "--resume")
    assert rc == 0, printed.err
    lines = [line for line in printed.err.splitlines() if line.startswith("resume: recomputing")]
    assert len(lines) == len(files) == 2, printed.err
    assert all(reason in line for line in lines) and {f.name for f in files} <= {
        line.split("/")[-1].split(":")[0] for line in lines
    }
    after = _results(tmp_path)
    assert after["meta"]["n_cases_resumed"] == 0
    strip = ("case_wall_time_s",)
    assert [{k: v for k, v in c.items() if k not in strip} for c in after["checks"]] == [
        {k: v for k, v in c.items() if k not in strip} for c in before
    ]
    # and the recomputed files are trusted again
    rc, printed = _lemmas(tmp_path, capsys, "--resume")
    assert "resume:" not in printed.err and _results(tmp_path)["meta"]["n_cases_resumed"] == 2


def test_store_rejects_every_structural_damage_without_crashing(tmp_path):
    import json

    from verify.running.store import TaskStore, report_rejected

    s = TaskStore(tmp_path, "demo")
    good = s.save("k", {"a": 1}, {"curve": [1.0, 2.0]})
    doc = json.loads(good.read_text())
    bad = [
        "[]",
        "null",
        '"text"',
        "{}",
        json.dumps(dict(doc, result={"curve": [0.0, 0.0]})),
        json.dumps(dict(doc, checksum=None)),
        json.dumps(dict(doc, checksum=["x"])),
        "[" * 100000 + "]" * 100000,
    ]
    for text in bad:
        good.write_text(text)
        assert s.load("k", {"a": 1}, decode=lambda r: r["curve"][1]) is None
    assert len(s.rejected) == len(bad)
    import io

    buf = io.StringIO()
    assert report_rejected([s], file=buf, limit=3) == len(bad)
    assert len(buf.getvalue().splitlines()) == 4 and "more saved files" in buf.getvalue()


@pytest.mark.full
def test_experiment_curves_zeroed_or_nan_are_recomputed(tmp_path, capsys):
    import json

    out = tmp_path / "out"
    argv = ["experiments", "--experiment", "1", "--runs", "2", "--steps", "20", "--out", str(out)]
    assert cli.main(argv) == 0
    capsys.readouterr()
    before = json.loads((out / "results.json").read_text())["experiments"]
    files = sorted((out / "tasks").glob("*.json"))
    for i, f in enumerate(files):
        doc = json.loads(f.read_text())
        curve = doc["result"]["model_error"]
        doc["result"]["model_error"] = [[0.0 if i % 2 else "nan" for _ in row] for row in curve]
        f.write_text(json.dumps(doc))
    assert cli.main([*argv, "--resume"]) == 0
    err = capsys.readouterr().err
    assert err.count("resume: recomputing") == len(files) == 5 and "checksum mismatch" in err
    after = json.loads((out / "results.json").read_text())["experiments"]
    for name, agent in before["1"]["agents"].items():
        assert after["1"]["agents"][name]["model_error"] == agent["model_error"]


@pytest.mark.full
def test_experiment_task_of_a_wrong_structure_is_recomputed(tmp_path, capsys):
    import json

    out = tmp_path / "out"
    argv = ["experiments", "--experiment", "1", "--runs", "2", "--steps", "20", "--out", str(out)]
    assert cli.main(argv) == 0
    edits = [
        lambda r: r.pop("params"),
        lambda r: r.update(model_error=[1.0, 2.0]),
        lambda r: r.update(steps=[[1]]),
        lambda r: r.update(seconds="fast"),
        lambda r: r.update(agent_error=r["agent_error"][:1]),
    ]
    files = sorted((out / "tasks").glob("*.json"))
    for f, edit in zip(files, edits):
        doc = json.loads(f.read_text())
        edit(doc["result"])
        _reseal(doc)
        f.write_text(json.dumps(doc))
    capsys.readouterr()
    assert cli.main([*argv, "--resume"]) == 0
    err = capsys.readouterr().err
    assert err.count("wrong structure") == len(files), err


def test_lemma4_saved_points_of_a_wrong_structure_are_rejected():
    from verify.claims.lemma4 import _decode_task

    good = {
        "n_states": 3,
        "n_actions": 2,
        "n_runs": 2,
        "horizon": 10,
        "sample_complexity": [1, 2],
        "late_increase": [0, 0],
    }
    assert _decode_task(good) is good
    for bad in (
        [],
        {k: v for k, v in good.items() if k != "horizon"},
        dict(good, n_runs=True),
        dict(good, sample_complexity=[1]),
        dict(good, late_increase="x"),
        dict(good, levelled_off=[True]),
    ):
        with pytest.raises((KeyError, TypeError, ValueError)):
            _decode_task(bad)


# -- 10. a lock on --out ----------------------------------------------------------------------------
def test_second_run_on_a_locked_out_is_refused(tmp_path, capsys):
    import subprocess
    import sys
    import time

    out = tmp_path / "out"
    out.mkdir()
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import fcntl, sys, time, os\n"
            f"fh = open({str(out / '.lock')!r}, 'a+'); fcntl.flock(fh, fcntl.LOCK_EX)\n"
            "fh.write(f'pid {os.getpid()}'); fh.flush(); print('locked', flush=True); time.sleep(60)\n",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        t0 = time.monotonic()
        for argv in (
            ["lemmas", "--out", str(out), "--no-search", "--no-plots"],
            ["experiments", "--out", str(out), "--runs", "1", "--steps", "5"],
        ):
            rc, err = _main(capsys, *argv)
            line = _one_line_error(rc, err)
            assert "in use by another run" in line and f"pid {holder.pid}" in line
        assert time.monotonic() - t0 < 30
        assert sorted(p.name for p in out.iterdir()) == [".lock"]
    finally:
        holder.kill()
        holder.wait()


def test_lock_is_released_when_the_run_ends(tmp_path, capsys):
    import fcntl

    rc, _ = _lemmas(tmp_path, capsys)
    assert rc == 0
    with open(tmp_path / "out" / ".lock", "a+") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)  # free again: no BlockingIOError


# -- 11. signals: cancel within a second, keep what finished, no orphan workers -------------------
_SIGNAL_SCRIPT = """
import os, sys, time
from pathlib import Path


def task(i, folder):
    Path(folder, f"pid-{i}").write_text(str(os.getpid()))
    if i >= 2:
        time.sleep(300)  # the tasks in flight when the signal comes: never waited for
    return {"i": i}


if __name__ == "__main__":
    from verify.running.execution import executor, sigterm_as_interrupt
    from verify.running.store import TaskStore, run_stored

    out, workers, dask = Path(sys.argv[1]), int(sys.argv[2]), (sys.argv[3] if len(sys.argv) > 3 else None)
    tasks = [((i,), (i, str(out))) for i in range(6)]
    settings = {(i,): {"i": i} for i in range(6)}
    try:
        with sigterm_as_interrupt(), executor(workers, dask) as ex:
            run_stored(task, tasks, TaskStore(out / "tasks", "demo"), settings, ex,
                       on_done=lambda key: print("done", key[0], flush=True))
    except KeyboardInterrupt as exc:
        print(f"interrupted at {time.monotonic()}: {exc}", file=sys.stderr, flush=True)
        sys.exit(130)
"""


def _gone(pid: int) -> bool:
    """The process has exited (a zombie waiting for its reaper counts as gone)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


def _wait_gone(pids, timeout):
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not all(map(_gone, pids)):
        time.sleep(0.05)
    return [p for p in pids if not _gone(p)]


def _signal_trial(tmp_path, sig, *, workers=2, dask=None):
    """Start 6 tasks (0 and 1 quick, the rest sleeping 300 s) on the executor, wait until the two
    quick ones are saved and two slow ones run, send ``sig`` to the parent; return what it left."""
    import os
    import subprocess
    import sys
    import time
    from pathlib import Path

    script = tmp_path / "trial.py"
    script.write_text(_SIGNAL_SCRIPT)
    out = tmp_path / "out"
    out.mkdir()
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    argv = [sys.executable, str(script), str(out), str(workers)] + ([dask] if dask else [])
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        done = set()
        while len(done) < 2:
            line = proc.stdout.readline()
            assert line, proc.stderr.read()
            done.add(line.split()[1])
        deadline = time.monotonic() + 60
        while len(list(out.glob("pid-*"))) < 4 and time.monotonic() < deadline:
            time.sleep(0.05)
        workers_pids = {int(p.read_text()) for p in out.glob("pid-*")}
        assert len(workers_pids) >= 1 and os.getpid() not in workers_pids
        time.sleep(0.3)
        t0 = time.monotonic()
        proc.send_signal(sig)
        rc = proc.wait(timeout=60)
        elapsed = time.monotonic() - t0
        err = proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    handled = None
    for line in err.splitlines():
        if line.startswith("interrupted at "):
            handled = float(line.split()[2].rstrip(":")) - t0
    saved = sorted(p.name for p in (out / "tasks").glob("*.json"))
    return {"rc": rc, "elapsed": elapsed, "handled": handled, "err": err, "saved": saved, "pids": workers_pids}


def test_sigterm_cancels_running_pool_tasks_at_once_and_keeps_the_finished(tmp_path):
    import signal

    r = _signal_trial(tmp_path, signal.SIGTERM)
    assert r["rc"] == 130, r["err"]
    # cancelled at once: 0.1 s measured on an idle machine, about 1 s under heavy load; the bound leaves
    # room for a loaded CI machine and is still far below the 300 s the tasks in flight would take
    assert r["handled"] is not None and r["handled"] < HANDLED_WITHIN_S, r
    assert r["elapsed"] < 30  # the tasks in flight would take 300 s
    assert "2 of 6 tasks finished and are saved under" in r["err"]
    assert r["saved"] == ["0.json", "1.json"]
    assert _wait_gone(r["pids"], 5) == []  # no worker left running


@pytest.mark.slow
def test_sigint_cancels_running_pool_tasks_at_once(tmp_path):
    import signal

    r = _signal_trial(tmp_path, signal.SIGINT)
    assert r["rc"] == 130 and r["handled"] < HANDLED_WITHIN_S and r["saved"] == ["0.json", "1.json"], r
    assert _wait_gone(r["pids"], 5) == []


@pytest.mark.slow
@pytest.mark.parametrize("trial", range(3))
def test_pool_workers_exit_when_the_parent_is_killed(tmp_path, trial):
    import signal

    r = _signal_trial(tmp_path, signal.SIGKILL)
    assert r["rc"] == -signal.SIGKILL
    assert _wait_gone(r["pids"], 5) == [], "orphaned pool workers still running 5 s after SIGKILL"


@pytest.mark.slow
@pytest.mark.parametrize("sig", ["SIGTERM", "SIGKILL"])
def test_local_dask_cluster_stops_with_its_parent(tmp_path, sig):
    pytest.importorskip("dask.distributed")
    import signal

    r = _signal_trial(tmp_path, getattr(signal, sig), dask="local")
    if sig == "SIGTERM":
        assert r["rc"] == 130 and r["handled"] < HANDLED_WITHIN_S and r["saved"] == ["0.json", "1.json"], r
    assert _wait_gone(r["pids"], 10) == []


@pytest.mark.slow
def test_cli_sigint_says_what_was_kept(tmp_path):
    """zeta-verify lemmas with two workers, interrupted: exit 130 within seconds, a line saying
    how many cases were kept, and --resume completes the run."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    cases = tmp_path / "c.toml"
    cases.write_text(
        "".join(f'[[case]]\nname = "c{i}"\np = [0.3, 0.7]\nk = 1\nn = [4, 8]\nclaims = ["lemma3"]\n' for i in range(3))
        + '[[case]]\nname = "slow"\np = [0.2, 0.3, 0.5]\nk = 1\nn = [1000, 100000, 10000000]\n'
    )
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    argv = [sys.executable, "-m", "verify", "lemmas", "--cases", str(cases), "--out", str(out)]
    proc = subprocess.Popen(
        [*argv, "--workers", "2", "--budget", "full", "--no-search"], env=env, stderr=subprocess.PIPE, text=True
    )
    deadline = time.monotonic() + 120
    while len(list((out / "cases").glob("c*.json"))) < 3 and time.monotonic() < deadline:
        time.sleep(0.1)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    rc = proc.wait(timeout=60)
    err = proc.stderr.read()
    assert rc == 130 and time.monotonic() - t0 < 30, err
    assert "interrupted; 3 of 4 tasks finished and are saved under" in err, err
