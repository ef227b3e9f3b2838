"""Hardening of the newer surfaces: nothing written outside ``--out`` or through a link, user code
behind one boundary, every input layer bounded. One test (at least) per attack class of
docs/reliability.md ("The newer surfaces")."""

import argparse
import json
import math
import os
import re
import sys
import warnings

import numpy as np
import pytest

from verify import cli
from verify.cases import MAX_DELTAS, Case
from verify.claims import registry
from verify.claims.api import CheckResult, run_claim_check, validate_result
from verify.claims.guard import UserCodeError, UserCodeExit, user_code, user_code_error
from verify.claims.registry import Claim, EntryPointWarning, register_claim, unregister_claim
from verify.cli.experiments import configure_parser, parse_plan
from verify.cli.lemmas import import_claims_module
from verify.cli.plot import safe_file_stem
from verify.estimator_checks import check_estimator
from verify.learner_checks import check_learner
from verify.reporting.report import verdict_table_text
from verify.reporting.text import csv_cell, md_cell, terminal_text
from verify.running.store import (
    TaskStore,
    UnsafeOutput,
    atomic_write_text,
    ensure_out_dir,
    holding_out_locks,
    write_csv,
)
from zeta_theory import DirichletLearner, PaperEstimator
from zeta_theory.rl import policy_evaluation
from zeta_theory.rl.agents import ZetaEB
from zeta_theory.rl.experiments import ExperimentConfig
from zeta_theory.rl.mdp import random_mdp

posix_only = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs POSIX FIFOs and symlinks")


def _one_line_error(rc, err):
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("zeta-verify: error: "), err
    assert "Traceback" not in err
    return lines[0]


# -- 1. writes: the lock, atomic writes, the store's reads -------------------------------------
@holding_out_locks
def _lock(path):
    ensure_out_dir(path, lock=True)


@posix_only
def test_lock_through_a_symlink_is_refused_and_the_target_untouched(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("keep\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / ".lock").symlink_to(victim)
    with pytest.raises(UnsafeOutput, match=r"\.lock.*symbolic link"):
        _lock(out)
    assert victim.read_text() == "keep\n"


@posix_only
def test_lock_that_is_a_fifo_is_refused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    os.mkfifo(out / ".lock")
    with pytest.raises(UnsafeOutput, match=r"\.lock.*not a regular file"):
        _lock(out)


def test_lock_still_works_on_a_plain_folder(tmp_path):
    _lock(tmp_path / "out")
    assert (tmp_path / "out" / ".lock").read_text().startswith("pid ")


@posix_only
def test_atomic_write_refuses_a_symlinked_output(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("keep")
    (tmp_path / "report.md").symlink_to(victim)
    with pytest.raises(UnsafeOutput, match="report.md.*symbolic link"):
        atomic_write_text(tmp_path / "report.md", "x")
    assert victim.read_text() == "keep"
    (tmp_path / "d").mkdir()
    with pytest.raises(UnsafeOutput, match="not a regular file"):
        atomic_write_text(tmp_path / "d", "x")


def _saved_store(tmp_path):
    store = TaskStore(tmp_path / "cases", "case")
    store.save("a", {"x": 1}, {"r": 2})
    assert store.load("a", {"x": 1}) == {"r": 2}
    path = store.path("a")
    path.unlink()
    return store, path


@posix_only
@pytest.mark.parametrize("kind", ["fifo", "devzero", "directory", "sparse"])
def test_store_loads_only_bounded_regular_files_and_names_them(tmp_path, kind):
    store, path = _saved_store(tmp_path)
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "devzero":
        path.symlink_to("/dev/zero")
    elif kind == "directory":
        path.mkdir()
    else:
        with open(path, "wb") as fh:
            fh.truncate(store.max_bytes + 1)  # sparse: nothing is allocated
    with pytest.raises(ValueError, match=f"saved task file of 'case' '{path}'"):
        store.load("a", {"x": 1})


# -- 1. file names and text from data ----------------------------------------------------------
@pytest.mark.parametrize("key", ["../../victims/pwned", "/etc/passwd", "..", ".", "", "a\x1b[2Jb", "C:\\x"])
def test_figure_file_names_from_data_stay_in_the_folder(key):
    stem = safe_file_stem(key)
    assert stem and stem.strip(".") and "/" not in stem and "\\" not in stem and "\x1b" not in stem


def test_figure_file_names_of_the_runner_are_unchanged():
    key = Case(name="rate-small é", p=(0.5, 0.5), n=(8, 16)).key()
    assert safe_file_stem(key) == key


def test_nested_results_json_is_one_line(tmp_path, capsys):
    (tmp_path / "results.json").write_text("[" * 100_000 + "]" * 100_000)
    line = _one_line_error(cli.main(["plot", str(tmp_path)]), capsys.readouterr().err)
    assert "nested too deeply" in line


def test_terminal_text_escapes_controls_and_bidi():
    assert terminal_text("a\x1b[2Jb\u202ec\x9b") == "a\\x1b[2Jb\\u202ec\\x9b"
    assert terminal_text("plain text, é, 1.5") == "plain text, é, 1.5"
    assert terminal_text("a\nb") == "a\nb" and terminal_text("a\nb", newlines=False) == "a\\x0ab"


def test_md_cell_escapes_table_breakers():
    cell = md_cell("a|b`c\nd\x1b")
    assert "|" not in cell.replace("\\|", "") and "\n" not in cell and "\x1b" not in cell
    assert "\\`" in cell and "<br>" in cell


@pytest.mark.parametrize("bad", ["=HYPERLINK(1)", "+1+1", "-2+3", "@SUM(A1)", "\tx"])
def test_csv_cell_defuses_formulas(bad):
    assert csv_cell(bad).startswith("'")


@pytest.mark.parametrize("ok", ["-inf", "-3", "+1e-5", "nan", "holds", "", "-"])
def test_csv_cell_leaves_numbers_and_words(ok):
    assert csv_cell(ok) == ok


def test_verdict_table_and_csv_escape_case_names(tmp_path):
    name = "evil\x1b]0;pwned\x07\u202e"
    check = {
        "claim": "lemma1",
        "case": {"name": name},
        "verdict": "holds",
        "statistic": 1.0,
        "ci": [0.0, 2.0],
        "details": {},
    }
    table = verdict_table_text([check])
    assert "\x1b" not in table and "\u202e" not in table and "\\x1b" in table
    write_csv(tmp_path / "v.csv", [{"case": "=cmd|' /C calc'!A0", "x": -math.inf}])
    text = (tmp_path / "v.csv").read_text()
    assert "'=cmd" in text and ",-inf" in text


# -- 2. user code at one boundary --------------------------------------------------------------
def test_user_code_turns_system_exit_into_an_exception():
    with pytest.raises(UserCodeExit, match=r"SystemExit\(5\)"), user_code():
        raise SystemExit(5)
    with pytest.raises(KeyboardInterrupt), user_code():  # a real interrupt still interrupts
        raise KeyboardInterrupt
    assert "raised RuntimeError: boom" in str(user_code_error("claim 'x'", RuntimeError("boom")))


@pytest.mark.parametrize(
    "source, needle",
    [
        ("import sys\nsys.exit(4)\n", "SystemExit(4)"),
        ("raise RuntimeError('at import')\n", "RuntimeError: at import"),
        ("def f(:\n", "SyntaxError"),
        ("raise ValueError('bad value')\n", "ValueError: bad value"),
    ],
)
def test_import_of_a_broken_claims_module_names_it(tmp_path, monkeypatch, source, needle):
    name = f"hardening_mod_{abs(hash(source)) % 10**8}"
    (tmp_path / f"{name}.py").write_text(source)
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ValueError, match=rf"--import '{name}'.*{needle.replace('(', '.').replace(')', '.')}"):
        import_claims_module(name)
    sys.modules.pop(name, None)


def test_cli_import_that_exits_is_exit_2_and_writes_nothing(tmp_path, monkeypatch, capsys):
    (tmp_path / "exits_mod.py").write_text("raise SystemExit(4)\n")
    monkeypatch.chdir(tmp_path)
    rc = cli.main(["lemmas", "--import", "exits_mod", "--out", str(tmp_path / "out")])
    line = _one_line_error(rc, capsys.readouterr().err)
    assert "exits_mod" in line and "SystemExit(4)" in line
    assert not (tmp_path / "out").exists()
    sys.modules.pop("exits_mod", None)


class _EP:
    def __init__(self, name, value, load):
        self.name, self.value, self._load = name, value, load

    def load(self):
        return self._load()


def _user_claim(name="hardening_claim", check=None):
    def default_check(case, **kw):
        return CheckResult(claim=name, case=case, verdict="holds", statistic=1.0, ci=(0.0, 2.0))

    return Claim(name=name, statement="s", statistic="t", check=check or default_check)


def _raise(exc):
    raise exc


@pytest.fixture
def clean_registry():
    before = dict(registry._REGISTRY)
    registry.all_claims()
    yield
    registry._REGISTRY.clear()
    registry._REGISTRY.update(before)


@pytest.mark.parametrize(
    "load",
    [
        lambda: _raise(RuntimeError("module raises")),
        lambda: _raise(ModuleNotFoundError("No module named 'gone'")),
        lambda: _raise(AttributeError("no attribute 'claim'")),
        lambda: _raise(SystemExit(3)),
        lambda: 42,
        lambda: lambda: [7],
    ],
)
def test_a_broken_entry_point_is_disabled_with_a_warning(clean_registry, monkeypatch, load):
    names = registry.claim_names()
    monkeypatch.setattr("importlib.metadata.entry_points", lambda group: [_EP("broken", "pkg:thing", load)])
    with pytest.warns(EntryPointWarning, match="entry point 'broken' = 'pkg:thing'.*disabled"):
        registry._load_entry_points()
    assert registry.claim_names() == names


def test_an_entry_point_cannot_replace_a_built_in_unless_allowed(clean_registry, monkeypatch):
    lemma1 = registry.get_claim("lemma1")
    fake = _user_claim("lemma1")
    monkeypatch.setattr("importlib.metadata.entry_points", lambda group: [_EP("sneaky", "pkg:c", lambda: fake)])
    with pytest.warns(EntryPointWarning, match="replace the built-in claim 'lemma1'"):
        registry._load_entry_points()
    assert registry.get_claim("lemma1") is lemma1
    monkeypatch.setenv(registry.REPLACE_BUILTIN_ENV, "lemma1")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        registry._load_entry_points()
    assert registry.get_claim("lemma1") is fake


def test_lemmas_help_works_with_a_broken_entry_point(clean_registry, monkeypatch, capsys):
    monkeypatch.setattr(
        "importlib.metadata.entry_points", lambda group: [_EP("broken", "x:y", lambda: _raise(RuntimeError("no")))]
    )
    monkeypatch.setitem(registry._LOADED, "entry_points", False)
    with pytest.warns(EntryPointWarning):
        assert cli.main(["lemmas", "--help"]) == 0
    assert "--claim" in capsys.readouterr().out


CASE = Case(name="c", p=(0.5, 0.5), n=(8,))


def _forged(**fields):
    res = CheckResult(claim="hardening_claim", case=CASE, verdict="holds", statistic=1.0, ci=(0.0, 2.0))
    for k, v in fields.items():
        object.__setattr__(res, k, v)
    return res


@pytest.mark.parametrize(
    "check, needle",
    [
        (lambda case, **kw: _raise(SystemExit(5)), r"SystemExit\(5\)"),
        (lambda case, **kw: _raise(RuntimeError("oops")), "RuntimeError: oops"),
        (lambda case, **kw: None, "returned NoneType"),
        (lambda case, **kw: _forged(statistic=math.nan), "non-finite statistic"),
        (lambda case, **kw: _forged(p_fail=7.5), "p_fail=7.5"),
        (lambda case, **kw: _forged(claim="lemma2"), "labelled claim='lemma2'"),
        (lambda case, **kw: _forged(verdict="great"), "verdict='great'"),
    ],
)
def test_a_user_claims_check_goes_through_the_boundary(check, needle):
    with pytest.raises(UserCodeError, match=rf"claim 'hardening_claim' on case 'c'.*{needle}"):
        run_claim_check(_user_claim(check=check), CASE, budget="quick")


def test_a_good_user_result_and_an_inconclusive_nan_pass():
    assert run_claim_check(_user_claim(), CASE, budget="quick").verdict == "holds"
    validate_result(_forged(statistic=math.nan, verdict="inconclusive"), "hardening_claim")


def _forging_claim(name, **fields):
    def check(case, *, budget, cache):
        res = CheckResult(claim=name, case=case, verdict="holds", statistic=1.0, ci=(0.0, 2.0))
        for k, v in fields.items():
            object.__setattr__(res, k, v)
        return res

    return Claim(name=name, statement="s", statistic="t", check=check, default=False)


@pytest.mark.parametrize(
    "fields, needle",
    [
        ({"statistic": math.nan}, "statistic=nan with verdict 'holds'"),
        ({"p_fail": 7.5}, r"p_fail=7\.5"),
        ({"claim": "lemma2"}, "labelled claim='lemma2'"),
        ({"verdict": "great"}, "verdict='great'"),
    ],
)
@pytest.mark.parametrize("run, subject", [(check_learner, DirichletLearner(1.0)), (check_estimator, PaperEstimator())])
def test_check_learner_and_estimator_validate_a_user_claims_result(clean_registry, run, subject, fields, needle):
    register_claim(_forging_claim("cl_forged", **fields))
    try:
        statuses = run(subject, claims=["cl_forged"], cases=[CASE], rng=0, on_fail=None)
    finally:
        unregister_claim("cl_forged")
    assert statuses and all(s.claim == "cl_forged" and s.status == "failed" for s in statuses)
    for s in statuses:
        assert re.search(
            rf"claim 'cl_forged' on case 'c': its check returned an unusable result: .*{needle}", s.message
        )


def test_check_learner_names_a_user_claim_that_returns_none_or_exits(clean_registry):
    for name, check in (("cl_none", lambda case, **kw: None), ("cl_exit", lambda case, **kw: _raise(SystemExit(5)))):
        register_claim(Claim(name=name, statement="s", statistic="t", check=check, default=False))
        try:
            (st,) = check_learner(DirichletLearner(1.0), claims=[name], cases=[CASE], rng=0, on_fail=None)
        finally:
            unregister_claim(name)
        assert st.status == "failed" and f"claim {name!r} on case 'c'" in st.message
        assert "returned NoneType" in st.message or "SystemExit(5)" in st.message


# -- 3. estimators wrong everywhere ------------------------------------------------------------
class _NaNZeta:
    def estimate(self, head, tail):
        shape = np.shape(head)[:-1]
        return np.full(shape, np.nan), np.zeros(shape)


class _Complex:
    def estimate(self, head, tail):
        shape = np.shape(head)[:-1]
        return np.zeros(shape) + 1j, np.zeros(shape)


class _Exits:
    def estimate(self, head, tail):
        raise SystemExit(9)


class _NaNLoss:
    def estimate(self, head, tail):
        shape = np.shape(head)[:-1]
        return np.zeros(shape), np.zeros(shape)

    def loss(self, counts):
        return np.full(np.shape(counts)[:-1], np.nan)


@pytest.mark.parametrize(
    "estimator, check, needle",
    [
        (_NaNZeta(), "check_estimate_shape", "zeta_hat is not finite on any"),
        (_Complex(), "check_estimate_shape", "complex"),
        (_Exits(), "check_estimate_shape", r"SystemExit\(9\)"),
        (_NaNLoss(), "check_estimator_loss", "loss.counts. is not finite on any"),
    ],
)
def test_an_estimator_wrong_everywhere_fails_its_contract(estimator, check, needle):
    statuses = {s.check: s for s in check_estimator(estimator, claims=["api"], on_fail=None)}
    assert statuses[check].status == "failed"
    assert re.search(needle, statuses[check].message)


def test_cli_estimator_with_a_bad_loss_writes_nothing(tmp_path, monkeypatch, capsys):
    (tmp_path / "badloss_mod.py").write_text(
        "import numpy as np\n"
        "class E:\n"
        "    loss = 3\n"
        "    def estimate(self, h, t):\n"
        "        s = np.shape(h)[:-1]\n"
        "        return np.zeros(s), np.zeros(s)\n"
    )
    monkeypatch.chdir(tmp_path)
    rc = cli.main(["estimator", "badloss_mod:E", "--out", str(tmp_path / "out")])
    assert "loss" in _one_line_error(rc, capsys.readouterr().err)
    assert not (tmp_path / "out").exists()
    sys.modules.pop("badloss_mod", None)


# -- 4. bounds ---------------------------------------------------------------------------------
def test_deltas_have_a_length_bound():
    with pytest.raises(ValueError, match=f"deltas has {MAX_DELTAS + 1} entries"):
        Case(name="c", p=(0.5, 0.5), n=(8,), deltas=tuple([0.1] * (MAX_DELTAS + 1)))


def test_successors_times_n_is_bounded():
    with pytest.raises(ValueError, match=r"S=len\(p\)=1000 with n up to 10000000"):
        Case(name="c", p=tuple([1e-3] * 1000), n=(10**7,))


def test_constructors_bound_what_run_one_would_fail_on():
    with pytest.raises(ValueError, match="runs=10000000"):
        ExperimentConfig(n_runs=10**7)
    with pytest.raises(ValueError, match="k=1000000000000"):
        ZetaEB(k=10**12)


@pytest.mark.parametrize(
    "row, r, needle",
    [
        ([0.5, 1.0], 0.0, "sums to 1.5"),
        ([1.2, -0.2], 0.0, "non-negative|negative"),
        ([np.nan, 1.0], 0.0, "finite"),
        ([1.0, 0.0], np.nan, "finite"),
    ],
)
def test_policy_evaluation_validates_transitions_and_rewards(row, r, needle):
    T = np.zeros((2, 1, 2))
    T[0, 0], T[1, 0] = row, [0.0, 1.0]
    with pytest.raises(ValueError, match=needle):
        policy_evaluation(T, np.array([[r], [1.0]]), np.zeros(2, int), 0.9)


def test_policy_evaluation_of_a_valid_problem_is_unchanged():
    T = np.zeros((2, 1, 2))
    T[0, 0], T[1, 0] = [1.0, 0.0], [0.0, 1.0]
    assert np.allclose(policy_evaluation(T, np.ones((2, 1)), np.zeros(2, int), 0.9), 10.0)


def test_json_dump_of_store_round_trips(tmp_path):
    store = TaskStore(tmp_path, "case")
    store.save("k", {"a": 1}, {"v": [1.0, math.inf]})
    assert json.loads(store.path("k").read_text())["result"]["v"] == [1.0, "inf"]


# -- 5. every input check before the first write -----------------------------------------------
@pytest.mark.parametrize(
    "prior, total",
    [("1e301", "2e+301"), ("[6e299, 6e299]", "1.2e+300"), ("[1e308, 1e308]", "inf")],
)
def test_cli_prior_total_above_the_bound_is_refused_before_writing(tmp_path, capsys, prior, total):
    cases = tmp_path / "cases.toml"
    cases.write_text(f'[[case]]\nname = "bigprior"\np = [0.5, 0.5]\nprior = {prior}\nk = 1\nn = [10, 20]\n')
    out = tmp_path / "out"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow warning on the way
        rc = cli.main(["lemmas", "--cases", str(cases), "--out", str(out)])
    line = _one_line_error(rc, capsys.readouterr().err)
    assert "(bigprior)" in line and "prior=" in line and f"pseudo-count of {total}" in line
    assert not out.exists()


def test_case_and_learner_refuse_a_prior_total_without_a_numpy_warning():
    with pytest.raises(ValueError, match=r"S=3 successors is a total pseudo-count of 1\.5e\+300"):
        Case(name="c", p=(0.2, 0.3, 0.5), prior=5e299, n=(8,))
    assert Case(name="c", p=(0.5, 0.5), prior=5e299, n=(8,)).prior == 5e299  # the bound itself is allowed
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match=r"total pseudo-count of at most 1e\+300 \(got inf\)"):
            DirichletLearner(np.array([1e308, 1e308]))


def test_cli_replication_change_set_on_a_small_instance_is_refused_before_writing(tmp_path, capsys):
    inst = tmp_path / "three.npz"
    m = random_mdp(3, 2, rng=3)
    np.savez(inst, T=m.T, R=m.R, start=0)
    out = tmp_path / "out"
    argv = ["experiments", "--preset", "replication", "--instance", str(inst), "--runs", "1", "--steps", "20"]
    rc = cli.main([*argv, "--out", str(out), "--no-progress"])
    line = _one_line_error(rc, capsys.readouterr().err)
    assert "change_states=[0, 5, 15" in line and "experiment 3" in line and "0..2" in line
    assert not out.exists()  # refused before experiments 1-2 ran and saved their tasks


def test_replication_change_set_check_passes_on_the_default_instance():
    parser = argparse.ArgumentParser()
    configure_parser(parser)
    args = parser.parse_args(["--preset", "replication", "--runs", "1", "--steps", "20"])
    assert parse_plan(args).cfgs[3].change_states == (0, 5, 15, 16, 17, 18, 19, 14)
