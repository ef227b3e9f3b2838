"""A claim registered from outside the package shows its own text and numbers on every surface.

The toy claims live in a module written to a temporary folder (as a user's would), imported with
``--import`` by the command line and with importlib in-process. Every surface is checked: the
verdict table, results.json, report.md, the figures, ``check_learner``, ``check_estimator``, the
pytest plugin and the counterexample search. Also: a user claim's exact fail stays ``fails``, and
the worked example of docs/adding-a-claim.md runs, with a claim that holds and one that fails.
"""

from __future__ import annotations

import importlib
import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import zeta_theory as zt
from verify import check_estimator, check_learner
from verify.cases import Case, get_budget
from verify.claims.registry import claim_names, get_claim, unregister_claim
from verify.pytest_plugin import parametrize_with_lemma_checks
from verify.reporting.numbers import format_number
from verify.reporting.report import search_text
from verify.search import search_claim

ROOT = Path(__file__).resolve().parents[1]

TOY = textwrap.dedent(
    """
    import io

    import numpy as np

    from verify.claims.api import CheckResult, claim_check
    from verify.claims.registry import Claim, register_claim


    @claim_check
    def check_toy(case, *, budget, cache):
        rows = []
        for n in case.n:
            s = cache.get(n)
            rows.append({"n": n, "mean_nu": float(np.average(s.nu, weights=s.w)), "exact": s.exact})
        stat = max(r["mean_nu"] for r in rows)
        verdict = "holds" if stat < 50 else "inconclusive"
        method = "exact" if all(r["exact"] for r in rows) else "monte-carlo"
        return CheckResult(
            claim="toy", case=case, verdict=verdict, statistic=stat, ci=(stat, stat),
            details={"method": method, "curves": {"toy": rows}},
        )


    @claim_check
    def check_toyfail(case, *, budget, cache):
        return CheckResult(
            claim="toyfail", case=case, verdict="fails", statistic=7.0, ci=(7.0, 7.0),
            details={"method": "exact"}, counterexample={"n": case.n[0]}, exact=True,
        )


    def toy_figures(by_claim):
        import matplotlib

        matplotlib.use("Agg", force=True)
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots()
        ax.plot([0, 1], [0, by_claim["toy"]["statistic"]])
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        plt.close(fig)
        return {"toyplot": buf.getvalue()}


    register_claim(
        Claim(
            name="toy",
            statement="Toy claim: <nu> stays below 50",
            statistic="toy max of <nu>",
            check=check_toy,
            default=False,
            kind="bound",
            searchable=True,
            figures=toy_figures,
            report_note=lambda c: f" toy note {c['statistic']:.6f}",
            violation=lambda r: r.statistic - 50,
            violation_text="toy: max of <nu> minus 50",
        )
    )
    register_claim(
        Claim(
            name="toyfail",
            statement="Toyfail claim: always refuted exactly",
            statistic="toyfail constant",
            check=check_toyfail,
            default=False,
        )
    )
    """
)

#: Text of the built-in claims' statistics and readings: none may show on a toy claim's surface.
OTHERS = ("false-known", "exponent", "Var CV", "Var zeta_hat", "k*C1", "E||T_hat", "Lemma", "eq. 1")


@pytest.fixture
def toy(tmp_path, monkeypatch):
    (tmp_path / "toy_claims_surface.py").write_text(TOY)
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.import_module("toy_claims_surface")
    yield importlib.import_module("toy_claims_surface")
    for name in ("toy", "toyfail"):
        if name in claim_names():
            unregister_claim(name)
    sys.modules.pop("toy_claims_surface", None)


def _no_other_text(text: str) -> None:
    for other in OTHERS:
        assert other not in text, (other, text)


def test_the_command_line_shows_the_toy_claims_own_text(tmp_path):
    (tmp_path / "toy_claims_surface.py").write_text(TOY)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(tmp_path)]), CI="1")
    cmd = [sys.executable, "-m", "verify", "lemmas", "--import", "toy_claims_surface"]
    cmd += ["--claim", "toy", "--claim", "toyfail", "--budget", "quick", "--out", "out", "--no-progress"]
    cmd += ["--all-plots"]  # the toy's checks hold: by default only failing checks' figures are drawn
    run = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, check=False)
    assert run.returncode in (0, 1), run.stderr
    out = tmp_path / "out"
    doc = json.loads((out / "results.json").read_text())
    toy_checks = [c for c in doc["checks"] if c["claim"] == "toy"]
    fail_checks = [c for c in doc["checks"] if c["claim"] == "toyfail"]
    assert toy_checks and fail_checks and {c["claim"] for c in doc["checks"]} == {"toy", "toyfail"}
    # the table: the toy column with the toy's numbers; the exact fail stays FAILS
    header = next(line for line in run.stdout.splitlines() if line.startswith("case"))
    assert header.split()[1:] == ["toy", "toyfail"]
    for c in toy_checks:
        row = next(line for line in run.stdout.splitlines() if line.startswith(c["case"]["name"] + " "))
        assert f"({format_number(c['statistic'], 3)})" in row and "FAILS" in row
    assert all(c["verdict"] == "fails" and c["verdict_before_holm"] == "fails" for c in fail_checks)
    assert {c["verdict"] for c in toy_checks} <= {"holds", "inconclusive"} and any(
        c["verdict"] == "holds" for c in toy_checks
    )
    # report.md: the toy claims' statements, statistics and notes, nothing of another claim
    report = (out / "report.md").read_text()
    for text in ("Toy claim: <nu> stays below 50", "toy max of <nu>", "Toyfail claim", "toyfail constant"):
        assert text in report
    for c in toy_checks:
        assert f"toy note {c['statistic']:.6f}" in report
    # the figures: the toy's own
    assert any("toyplot" in p.name for p in out.rglob("*.png"))
    # the search: the toy's violation size, in the record and the terminal
    assert "toy: max of <nu> minus 50" in (out / "results.json").read_text()
    assert re.search(r"^\s*toy: ", run.stdout, flags=re.M)
    for line in run.stdout.splitlines():
        if line.strip().startswith(("toy", "toyfail")):
            _no_other_text(line)


def test_check_learner_and_check_estimator_read_the_toy_claim(toy):
    for run, subject in ((check_learner, zt.DirichletLearner(1.0)), (check_estimator, zt.PaperEstimator())):
        st = run(subject, claims=["toy", "toyfail"], rng=0, on_fail=None)
        toy_st = [s for s in st if s.claim == "toy"]
        fail_st = [s for s in st if s.claim == "toyfail"]
        assert toy_st and fail_st
        for s in toy_st:
            assert s.status in ("passed", "skipped") and s.statistic == s.result.statistic
            assert "Toy claim: <nu> stays below 50" in s.message
            assert f"toy max of <nu> = {format_number(s.result.statistic)}" in s.message
            _no_other_text(s.message)
        for s in fail_st:
            assert s.status == "failed" and s.verdict == "fails"  # an exact fail is never demoted
            assert "toyfail constant = 7" in s.message and "counterexample" in s.message
            _no_other_text(s.message)


def test_the_plugin_and_the_search_read_the_toy_claim(toy):
    mark = parametrize_with_lemma_checks(zt.DirichletLearner(1.0), claims=["toy"])
    params = mark.args[1]
    assert params and all("-toy[" in p.id for p in params)
    learner, check = params[0].values
    st = check(learner)
    assert st.claim == "toy" and "toy max of <nu> = " in st.message
    rec = search_claim("toy", budget="quick", seed=0)
    assert rec["claim"] == "toy" and rec["worst_search"]["violation_size"] == "toy: max of <nu> minus 50"
    assert not rec["found"] and rec["worst"]["violation"] <= 0
    worst = rec["worst"]
    again = _rerun(worst["case"])
    assert again.statistic == worst["statistic"] and get_claim("toy").violation_size(again) == worst["violation"]
    assert worst["violation"] == min(0.0, worst["statistic"] - 50)  # the toy's own size, not a verdict's +-1
    text = search_text([rec])
    assert "toy" in text
    _no_other_text(text)


def _rerun(w):
    """The toy check re-run on the search's worst case (exact)."""
    prior = tuple(w["prior"]) if isinstance(w["prior"], list) else w["prior"]
    case = Case("worst", p=tuple(w["p"]), prior=prior, k=w["k"], n=tuple(w["n"]), claims=("toy",))
    return get_claim("toy").check(case, budget=get_budget("quick"), rng=0)


def test_the_adding_a_claim_example_holds_and_fails(tmp_path, monkeypatch):
    """The worked example of docs/adding-a-claim.md: one claim holds, one fails and stays failed."""
    from verify.cli import main

    (module,) = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "adding-a-claim.md").read_text(), flags=re.S)
    (tmp_path / "my_claims_example.py").write_text(module)  # a name no other test imports
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    argv = ["lemmas", "--import", "my_claims_example", "--claim", "cv_nonneg", "--claim", "zeta_nonneg"]
    try:
        code = main([*argv, "--out", "o", "--no-progress", "--no-search", "--no-plots"])
        checks = json.loads((tmp_path / "o" / "results.json").read_text())["checks"]
        holds = [c for c in checks if c["claim"] == "cv_nonneg"]
        fails = [c for c in checks if c["claim"] == "zeta_nonneg"]
        assert code == 0 and holds and fails  # lemmas exits 0 with a report of fails
        assert all(c["verdict"] == "holds" for c in holds)
        assert all(c["verdict"] == c["verdict_before_holm"] == "fails" for c in fails)
        st = check_learner(zt.DirichletLearner(1.0), claims=["zeta_nonneg"], rng=0, on_fail=None)
        assert st and all(s.status == "failed" for s in st)
        assert "smallest zeta_hat(D) over the datasets of every n = -" in st[0].message
    finally:
        for name in ("cv_nonneg", "zeta_nonneg"):
            if name in claim_names():
                unregister_claim(name)
        sys.modules.pop("my_claims_example", None)
