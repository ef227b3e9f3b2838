"""zeta-verify learner MODULE:OBJECT: outputs, exit status 0/1/2, one-line errors."""

import json
import os
import subprocess
import sys
import uuid
from pathlib import Path

import pytest

from verify.cli import main

REPO = Path(__file__).resolve().parents[1]

LEARNERS = """
import numpy as np

class Laplace:
    def predict(self, counts):
        c = np.asarray(counts, float)
        return (c + 1.0) / (c.sum(-1, keepdims=True) + c.shape[-1])

class Uniform:
    def predict(self, counts):
        c = np.asarray(counts, float)
        return np.full(c.shape, 1.0 / c.shape[-1])

class MaxLikelihood:
    # infinite leave-one-out losses (a left-out singleton has probability 0): most checks skip
    def predict(self, counts):
        c = np.asarray(counts, float)
        tot = c.sum(-1, keepdims=True)
        return np.where(tot > 0, c / np.where(tot > 0, tot, 1.0), 1.0 / c.shape[-1])

class NeedsArgs:
    def __init__(self, a):
        self.a = a
    def predict(self, counts):
        return counts

laplace = Laplace()
namespace = type("NS", (), {"inner": Laplace()})
not_a_learner = 42
"""


@pytest.fixture
def project(tmp_path, monkeypatch):
    """A folder with a learner module under a unique name, as the current directory."""
    name = f"mylearners_{uuid.uuid4().hex[:8]}"
    (tmp_path / f"{name}.py").write_text(LEARNERS)
    (tmp_path / "broken_mod.py").write_text("raise RuntimeError('import-time bug')\n")
    monkeypatch.chdir(tmp_path)
    yield tmp_path, name
    sys.modules.pop(name, None)
    if str(tmp_path) in sys.path:
        sys.path.remove(str(tmp_path))


def test_correct_learner_exits_0_and_writes_the_lemmas_outputs(project, capsys):
    tmp, mod = project
    (tmp / "cases.toml").write_text(
        '[[case]]\nname = "bin"\np = [0.8, 0.2]\nk = 1\n'
        'n = [8, 16, 32, 64, 128, 256, 512, 1024]\nclaims = ["lemma1", "lemma2"]\n'
    )
    rc = main(
        [
            "learner",
            f"{mod}:Laplace",
            "--out",
            "rep",
            "--claim",
            "api",
            "--claim",
            "lemma2",
            "--claim",
            "lemma1",
            "--cases",
            "cases.toml",
        ]
    )
    out = capsys.readouterr()
    assert rc == 0, out.out
    rep = tmp / "rep"
    for f in (
        "results.json",
        "report.md",
        "verdicts.csv",
        "learner_checks.csv",
        "curves/lemma1.csv",
        "curves/lemma2.csv",
    ):
        assert (rep / f).exists(), f
    assert list((rep / "plots").glob("*.png"))
    doc = json.loads((rep / "results.json").read_text())
    assert doc["meta"]["learner"]["target"] == f"{mod}:Laplace"
    assert {c["claim"] for c in doc["checks"]} == {"lemma1", "lemma2"}
    statuses = {r["check"]: r["status"] for r in doc["learner_checks"]}
    assert statuses["lemma2[bin]"] == "passed" and statuses["lemma1_constant[bin]"] == "skipped"
    report = (rep / "report.md").read_text()
    assert report.startswith("# zeta-verify report\n\n## Learner checks")
    assert "## Verdicts" in report  # the lemmas' report follows
    assert "[PASSED ] lemma2[bin] passed" in out.out


def test_instances_and_dotted_paths(project, capsys):
    _tmp, mod = project
    assert main(["learner", f"{mod}:namespace.inner", "--claim", "api", "--out", "r", "--no-plots"]) == 0
    assert main(["learner", f"{mod}:laplace", "--claim", "api", "--out", "r", "--no-plots"]) == 0


def test_broken_learner_exits_1(project, capsys):
    tmp, mod = project
    rc = main(["learner", f"{mod}:Uniform", "--claim", "lemma2", "--out", "rep", "--no-plots"])
    out = capsys.readouterr().out
    assert rc == 1
    assert "[FAILED ] lemma2[rate-binary] FAILED" in out
    doc = json.loads((tmp / "rep" / "results.json").read_text())
    assert all(r["status"] == "failed" for r in doc["learner_checks"])


def test_xfail_option_turns_a_failure_into_exit_0(project, capsys):
    _tmp, mod = project
    rc = main(
        [
            "learner",
            f"{mod}:Uniform",
            "--claim",
            "lemma2",
            "--out",
            "rep",
            "--no-plots",
            "--xfail",
            "lemma2=ignores data on purpose",
        ]
    )
    assert rc == 0
    assert "xfail" in capsys.readouterr().out


@pytest.mark.parametrize(
    "target, pattern",
    [
        ("nosuchmodule_xyz:Foo", "cannot import module 'nosuchmodule_xyz'"),
        ("{mod}:Missing", "has no object 'Missing'"),
        ("{mod}:not_a_learner", "has no predict"),
        ("{mod}:NeedsArgs", "no-argument constructor"),
        ("{mod}", "MODULE:OBJECT"),
        ("broken_mod:X", "RuntimeError: import-time bug"),
    ],
)
def test_bad_usage_exits_2_with_one_line(project, capsys, target, pattern):
    tmp, mod = project
    rc = main(["learner", target.format(mod=mod), "--out", "rep"])
    err = capsys.readouterr().err
    assert rc == 2
    assert pattern in err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp / "rep").exists()  # nothing written


@pytest.mark.parametrize(
    "extra, pattern",
    [
        (["--claim", "lemma9"], "unknown claim"),
        (["--budget", "huge"], "budget"),
        (["--cases", "missing.toml"], "no such file"),
        (["--xfail", "lemma9=x"], "matches no check"),
    ],
)
def test_bad_options_exit_2(project, capsys, extra, pattern):
    _tmp, mod = project
    assert main(["learner", f"{mod}:Laplace", "--out", "rep", *extra]) == 2
    err = capsys.readouterr().err
    assert pattern in err and err.count("\n") == 1


def test_console_entry_in_a_subprocess(project):
    tmp, mod = project
    env = dict(os.environ, PYTHONPATH=str(REPO))
    r = subprocess.run(
        [sys.executable, "-m", "verify", "learner", f"{mod}:Uniform", "--claim", "api", "--out", "rep", "--no-plots"],
        cwd=tmp,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr  # the uniform learner keeps the contract; only the lemmas catch it
    r = subprocess.run(
        [sys.executable, "-m", "verify", "learner", "nosuch:X"],
        cwd=tmp,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


def test_unusable_out_is_reported_before_any_check_runs(project, capsys):
    tmp, _mod = project
    (tmp / "counting.py").write_text(
        "import numpy as np\nfrom pathlib import Path\n"
        "class Counting:\n"
        "    def predict(self, counts):\n"
        "        with open('calls', 'a') as f:\n"
        "            f.write('.')\n"
        "        c = np.asarray(counts, float)\n"
        "        return (c + 1.0) / (c.sum(-1, keepdims=True) + c.shape[-1])\n"
    )
    (tmp / "blocker").write_text("a file where --out's parent should be")
    rc = main(["learner", "counting:Counting", "--out", "blocker/rep"])
    err = capsys.readouterr().err
    assert rc == 2 and "out=" in err and len(err.strip().splitlines()) == 1
    probes = len((tmp / "calls").read_text()) if (tmp / "calls").exists() else 0
    sys.modules.pop("counting", None)
    # only the cheap probe of which sizes the learner supports ran, not the checks
    assert main(["learner", "counting:Counting", "--out", "rep", "--claim", "api", "--no-plots"]) == 0
    assert probes < len((tmp / "calls").read_text()) - probes
    sys.modules.pop("counting", None)


def test_interrupted_learner_run_keeps_the_finished_checks(project, capsys):
    tmp, mod = project
    (tmp / "stopping.py").write_text(
        "import numpy as np\n"
        "class Stopping:\n"
        "    def predict(self, counts):\n"
        "        c = np.asarray(counts, float)\n"
        "        if c.shape[-1] == 3 and c.sum(-1).max() >= 100:\n"
        "            raise KeyboardInterrupt  # as if Ctrl-C arrived during the three-successor cases\n"
        "        return (c + 1.0) / (c.sum(-1, keepdims=True) + c.shape[-1])\n"
    )
    # an earlier, complete run in the same --out must not leak into the interrupted run's report
    assert main(["learner", f"{mod}:Laplace", "--claim", "lemma1", "--out", "rep", "--no-plots"]) == 0
    rc = main(["learner", "stopping:Stopping", "--out", "rep", "--no-plots"])
    err = capsys.readouterr().err
    sys.modules.pop("stopping", None)
    assert rc == 130 and "writes those that finished to --out" in err
    doc = json.loads((tmp / "rep" / "results.json").read_text())
    assert doc["meta"]["interrupted"] is True
    done = {r["check"] for r in doc["learner_checks"]}
    assert "lemma1_rate[rate-binary]" in done and "lemma1_rate[rate-three]" not in done
    assert not any(c.startswith("api") for c in done)  # the learner is not called again after the interrupt
    report = (tmp / "rep" / "report.md").read_text()
    assert report.count("## Learner checks") == 1 and "**Interrupted**" in report and "stopping:Stopping" in report


def test_few_decided_lemma_checks_warn_and_strict_makes_them_failures(project, capsys):
    _tmp, mod = project
    args = ["learner", f"{mod}:MaxLikelihood", "--claim", "eq11", "--claim", "lemma2", "--no-plots"]
    assert main([*args, "--out", "plain"]) == 0
    cap = capsys.readouterr()
    warning = [line for line in cap.err.splitlines() if line.startswith("warning:")]
    assert len(warning) == 1, cap.err
    assert f"{mod}:MaxLikelihood: 0 of 8 lemma checks decided; 8 skipped (" in warning[0]
    assert "4: ratio undefined" in warning[0] and "4: the means are not finite" in warning[0]
    assert "--strict" not in cap.out
    assert main([*args, "--out", "strict", "--strict"]) == 1
    cap = capsys.readouterr()
    assert "warning:" not in cap.err
    assert "--strict: 8 lemma checks not decided count as failures:" in cap.out
    assert "  - eq11[rate-binary]: ratio undefined at n=" in cap.out
    assert "  - lemma2[rate-three]: the means are not finite" in cap.out
    doc = json.loads((_tmp / "strict" / "results.json").read_text())
    assert doc["meta"]["strict"] is True
    assert {r["status"] for r in doc["learner_checks"]} == {"skipped"}  # the records are unchanged


def test_strict_passes_when_every_lemma_check_is_decided(project, capsys):
    _tmp, mod = project
    rc = main(["learner", f"{mod}:Laplace", "--claim", "lemma2", "--out", "r", "--no-plots", "--strict"])
    cap = capsys.readouterr()
    assert rc == 0, cap.out
    assert "--strict:" not in cap.out and "warning:" not in cap.err
