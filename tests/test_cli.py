"""The zeta-verify command line: dispatch, exit codes, one-line errors, nothing half-written."""

import json
import os
import subprocess
import sys
import time
import types
from pathlib import Path

import pytest

from verify import cli
from verify.cases import Case

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, PYTHONPATH=str(ROOT))

GOOD = """
[[case]]
name = "tiny"
p = [0.6, 0.4]
prior = 1.0
k = 1
n = [3, 5, 8, 12]

[[case]]
name = "vec"
p = [0.5, 0.3, 0.2]
prior = [0.5, 1.0, 2.0]
k = 2
n = [6, 10]
claims = ["eq11", "lemma3"]
"""


def _cli(*args, cwd=None, timeout=120):
    return subprocess.run(
        [sys.executable, "-m", "verify", *args], env=ENV, capture_output=True, text=True, cwd=cwd, timeout=timeout
    )


def _write(tmp_path, text, name="cases.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


def test_lemmas_run_on_a_case_file(tmp_path):
    f = _write(tmp_path, GOOD)
    out = tmp_path / "rep"
    r = _cli(
        "lemmas",
        "--cases",
        str(f),
        "--out",
        str(out),
        "--claim",
        "eq11",
        "--claim",
        "lemma3",
        "--seed",
        "5",
        "--no-plots",
        "--no-search",
    )
    assert r.returncode == 0, r.stderr
    assert "tiny" in r.stdout and "vec" in r.stdout and "checks:" in r.stdout
    doc = json.loads((out / "results.json").read_text())
    assert doc["meta"]["seed"] == 5
    assert sorted({c["claim"] for c in doc["checks"]}) == ["eq11", "lemma3"]
    assert len(doc["checks"]) == 4


def test_the_search_follows_the_claims_of_the_case_file(tmp_path, capsys):
    f = tmp_path / "one.toml"
    f.write_text('[[case]]\nname = "only1"\np = [0.6, 0.4]\nk = 1\nn = [4, 8, 16]\nclaims = ["lemma1"]\n')
    out = tmp_path / "rep"
    assert cli.main(["lemmas", "--cases", str(f), "--budget", "quick", "--out", str(out), "--no-plots"]) == 0
    doc = json.loads((out / "results.json").read_text())
    assert {c["claim"] for c in doc["checks"]} == {"lemma1"}
    assert doc["search"] and {s["claim"] for s in doc["search"]} == {"lemma1"}
    assert "lemma3" not in (out / "search.csv").read_text()


BAD_FILES = {
    "unknown key": ("[[case]]\np=[0.5,0.5]\nk=1\nn=[3,4]\ncolour=3\n", "unknown key 'colour'"),
    "off simplex": ("[[case]]\np=[0.5,0.6]\nk=1\nn=[3,4]\n", "simplex"),
    "negative p": ("[[case]]\np=[1.5,-0.5]\nk=1\nn=[3,4]\n", "simplex"),
    "k >= n": ("[[case]]\np=[0.5,0.5]\nk=3\nn=[3,4]\n", "k=3"),
    "unknown claim": ("[[case]]\np=[0.5,0.5]\nk=1\nn=[3,4]\nclaims=['lemma7']\n", "lemma7"),
    "bad toml": ("[[case]\np=", "malformed TOML"),
    "no cases": ("title = 'x'\n", "unknown top-level key"),
    "missing n": ("[[case]]\np=[0.5,0.5]\nk=1\n", "missing key 'n'"),
    "prior length": ("[[case]]\np=[0.5,0.5]\nprior=[1,2,3]\nk=1\nn=[3]\n", "prior"),
}


@pytest.mark.parametrize("name", list(BAD_FILES))
def test_malformed_case_file_exits_2_with_one_line(tmp_path, name):
    text, needle = BAD_FILES[name]
    f = _write(tmp_path, text)
    out = tmp_path / "never"
    res = _cli("lemmas", "--cases", str(f), "--out", str(out))
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in res.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    "args,needle",
    [
        (["lemmas", "--claim", "lemma9"], "lemma9"),
        (["lemmas", "--budget", "huge"], "budget"),
        (["lemmas", "--workers", "0"], "workers"),
        (["lemmas", "--seed", "-3"], "seed"),
        (["lemmas", "--cases", "/nonexistent/file.toml"], "no such file"),
        (["lemmas", "--bogus"], "unrecognized"),
        (["frobnicate"], "invalid choice"),
        (["learner"], "MODULE:OBJECT"),  # the learner subcommand exists: its target is required
    ],
)
def test_bad_usage_exits_2_in_process(tmp_path, capsys, monkeypatch, args, needle):
    monkeypatch.chdir(tmp_path)
    rc = cli.main(args)
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and needle in err
    assert not (tmp_path / "zeta-report").exists()


def test_unwritable_out_exits_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    f = _write(tmp_path, GOOD)
    rc = cli.main(["lemmas", "--cases", str(f), "--out", str(blocker / "sub")])
    err = capsys.readouterr().err
    assert rc == 2 and "out=" in err and len(err.strip().splitlines()) == 1


def test_unreachable_scheduler_exits_2_and_writes_nothing(tmp_path):
    f = _write(tmp_path, GOOD)
    out = tmp_path / "never"
    res = _cli("lemmas", "--cases", str(f), "--out", str(out), "--dask", "tcp://127.0.0.1:9")
    assert res.returncode == 2
    assert len(res.stderr.strip().splitlines()) == 1 and "scheduler" in res.stderr
    assert not out.exists()


def test_no_arguments_runs_the_quick_suite_on_the_builtin_table(tmp_path, capsys, monkeypatch):
    import verify.cases as cases

    small = [
        Case("one", p=(0.6, 0.4), prior=1.0, k=1, n=(3, 5, 8)),
        Case("two", p=(0.5, 0.5), prior=0.1, k=1, n=(3, 6)),
    ]
    monkeypatch.setattr(cases, "builtin_cases", lambda: small)
    monkeypatch.chdir(tmp_path)
    rc = cli.main([])
    out = capsys.readouterr().out
    assert rc == 0
    assert "one" in out and "two" in out and "lemma1" in out
    doc = json.loads((tmp_path / "zeta-report" / "results.json").read_text())
    assert doc["meta"]["budget"]["name"] == "quick" and len(doc["checks"]) == 12
    assert (tmp_path / "zeta-report" / "report.md").exists()


def test_subcommands_dispatch_lazily_and_map_errors(monkeypatch, capsys):
    calls = {}
    mod = types.ModuleType("verify.cli.experiments")

    def configure_parser(p):
        p.add_argument("--value", type=int, default=1)

    def run(args):
        calls["value"] = args.value
        if args.value < 0:
            raise ValueError("value=-1 must be >= 0")
        if args.value == 99:
            raise TypeError("value=99 must be\nsomething else")
        return 0

    mod.configure_parser, mod.run = configure_parser, run
    monkeypatch.setitem(sys.modules, "verify.cli.experiments", mod)
    assert cli.main(["experiments", "--value", "3"]) == 0 and calls["value"] == 3
    assert cli.main(["experiments", "--value", "-1"]) == 2
    assert capsys.readouterr().err.strip() == "zeta-verify: error: value=-1 must be >= 0"
    assert cli.main(["experiments", "--value", "99"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_lemmas_does_not_import_other_subcommands(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "verify.cli.experiments", None)  # importing it would fail
    f = _write(tmp_path, GOOD)
    rc = cli.main(
        ["lemmas", "--cases", str(f), "--out", str(tmp_path / "o"), "--claim", "eq12", "--no-search", "--no-plots"]
    )
    assert rc == 0


def test_help_exits_0():
    r = _cli("--help")
    assert r.returncode == 0 and "lemmas" in r.stdout and "experiments" in r.stdout
    r = _cli("lemmas", "--help")
    assert r.returncode == 0 and "--resume" in r.stdout and "--dask" in r.stdout


@pytest.mark.slow
def test_quick_builtin_suite_on_2_workers(tmp_path):
    """The quick suite with 2 workers (its wall time is a benchmark number in docs/benchmarks.md, not asserted
    here: the machines are shared)."""
    r = subprocess.run(
        [sys.executable, "-m", "verify", "lemmas", "--workers", "2"],
        env=ENV,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    assert "36 checks" in r.stdout


def test_sigterm_anywhere_in_a_run_is_an_interrupt(monkeypatch, capsys):
    """SIGTERM while a subcommand runs -- also after its tasks, while it writes outputs -- exits 130
    with the subcommand's hint, like Ctrl-C."""
    import signal

    mod = types.ModuleType("verify.cli.experiments")
    mod.INTERRUPT_HINT = "finished tasks are kept"
    mod.configure_parser = lambda p: None

    def run(args):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)
        return 0

    mod.run = run
    monkeypatch.setitem(sys.modules, "verify.cli.experiments", mod)
    assert cli.main(["experiments"]) == 130
    assert capsys.readouterr().err.strip() == "zeta-verify: interrupted; finished tasks are kept"


def test_real_experiments_subcommand_is_dispatched():
    pytest.importorskip("verify.cli.experiments")
    r = _cli("experiments", "--help")
    assert r.returncode == 0 and "usage: zeta-verify experiments" in r.stdout
    r = _cli("experiments", "--runs", "-3")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_an_oserror_that_is_not_about_a_path_is_not_reported_as_bad_input(monkeypatch):
    """A lost connection or a failing task is a real error (traceback), not a one-line usage error."""
    mod = types.ModuleType("verify.cli.experiments")
    mod.configure_parser = lambda p: None

    def run(args):
        raise TimeoutError("worker heartbeat timed out")

    mod.run = run
    monkeypatch.setitem(sys.modules, "verify.cli.experiments", mod)
    with pytest.raises(TimeoutError):
        cli.main(["experiments"])


def test_version(capsys):
    import zeta_theory

    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"zeta-verify {zeta_theory.__version__}"


@pytest.mark.parametrize(
    ("args", "word"), [(["--format", "jpg"], "--format"), (["--dpi", "20"], "--dpi"), (["--dpi", "601"], "--dpi")]
)
def test_bad_plot_format_or_dpi_exits_2_with_one_line(tmp_path, args, word):
    f = _write(tmp_path, GOOD)
    r = _cli("lemmas", "--cases", str(f), "--out", str(tmp_path / "o"), "--no-search", "--no-progress", *args)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert word in r.stderr
    assert not (tmp_path / "o").exists()


def test_format_svg_writes_svg_plots_and_links_them(tmp_path):
    f = _write(tmp_path, GOOD)
    out = tmp_path / "o"
    r = _cli(
        "lemmas", "--cases", str(f), "--out", str(out), "--claim", "eq11", "--no-search", "--no-progress",
        "--format", "svg", "--dpi", "72", "--all-plots",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    svgs = sorted((out / "plots").glob("*.svg"))
    assert svgs and not list((out / "plots").glob("*.png"))
    assert all(p.read_bytes().lstrip()[:5] in (b"<?xml", b"<svg ") for p in svgs)
    assert f"(plots/{svgs[0].name})" in (out / "report.md").read_text()
