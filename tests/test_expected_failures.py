"""The built-in cases that fail on purpose are marked as expected in the reports and results.json."""

import dataclasses
import json

from verify.cases import EXPECTED_FAILURES, Case, builtin_cases, expected_failure
from verify.reporting.report import LEGEND, expected_fails, verdict_table_text
from verify.running.runner import run


def _check(case: Case, claim: str, verdict: str, statistic: float = 0.5) -> dict:
    return {
        "case": case.to_dict(),
        "claim": claim,
        "verdict": verdict,
        "statistic": statistic,
        "ci": [statistic, statistic],
        "details": {"method": "exact"},
    }


def _builtin(name: str) -> Case:
    return next(c for c in builtin_cases() if c.name == name)


def test_every_expected_failure_names_a_builtin_case_and_a_reason():
    names = {c.name for c in builtin_cases()}
    assert len(EXPECTED_FAILURES) == 8
    for (name, claim), reason in EXPECTED_FAILURES.items():
        assert name in names and claim in _builtin(name).claim_list
        assert len(reason) > 40
        assert expected_failure(_builtin(name), claim) == reason
        assert expected_failure(_builtin(name).to_dict(), claim) == reason
    assert expected_failure(_builtin("neardeg2-a0.5-k2"), "lemma3") is None


def test_a_case_file_reusing_a_builtin_name_is_not_expected_to_fail():
    case = dataclasses.replace(_builtin("neardeg2-a0.5-k2"), k=1)
    assert expected_failure(case, "eq11") is None
    assert expected_failure(Case("binary-a0.05-k1", p=(0.5, 0.5), prior=1.0, k=1, n=(3, 4)), "lemma3") is None


def _suite_like() -> list[dict]:
    checks = []
    for case in builtin_cases():
        for claim in case.claim_list:
            checks.append(_check(case, claim, "fails" if (case.name, claim) in EXPECTED_FAILURES else "holds"))
    return checks


def test_terminal_table_marks_expected_failures_and_counts_them():
    checks = _suite_like()
    text = verdict_table_text(checks)
    lines = text.splitlines()
    assert lines[-1] == "36 checks: 28 holds, 8 fails (8 expected), 0 inconclusive"
    assert lines[-2] == LEGEND and "(expected)" in LEGEND and "statistic" in LEGEND
    assert text.count("FAILS (expected) (0.5)") == 8
    # every row as long as the header: cells stay within their column
    width = len(lines[0])
    assert all(len(line) == width for line in lines[2:-2])
    assert lines[1] == "-" * width


def test_an_unexpected_fail_and_an_expected_fail_that_holds_are_shown_plainly():
    checks = _suite_like()
    for c in checks:
        if (c["case"]["name"], c["claim"]) == ("neardeg2-a0.5-k2", "eq11"):
            c["verdict"] = "holds"
        if (c["case"]["name"], c["claim"]) == ("uniform3-a1-k2", "lemma1"):
            c["verdict"] = "fails"
    text = verdict_table_text(checks)
    assert text.splitlines()[-1] == "36 checks: 28 holds, 8 fails (7 expected), 0 inconclusive"
    assert text.count("FAILS (expected)") == 7
    row = next(line for line in text.splitlines() if line.startswith("uniform3-a1-k2"))
    assert "FAILS (0.5)" in row and row.count("expected") == 1  # lemma1 plain, eq11 expected
    # no expected failure at all: the summary line says nothing about it
    plain = verdict_table_text([_check(Case("x", p=(0.5, 0.5)), "lemma1", "fails")])
    assert plain.splitlines()[-1] == "1 checks: 0 holds, 1 fails, 0 inconclusive"
    listed = expected_fails(checks)
    assert {(e["case"], e["claim"], e["verdict"]) for e in listed} == {
        (case, claim, "holds" if (case, claim) == ("neardeg2-a0.5-k2", "eq11") else "fails")
        for case, claim in EXPECTED_FAILURES
    }


def test_a_run_lists_expected_failures_in_meta_and_report_md(tmp_path):
    cases = [c for c in builtin_cases() if c.name in ("neardeg2-a0.5-k2", "sparse4-a0.1-k3")]
    summary = run(cases, budget="quick", seed=0, out=tmp_path, search=False, plots=False)
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["meta"]["expected_failures"] == [
        {
            "case": "neardeg2-a0.5-k2",
            "claim": "eq11",
            "verdict": "fails",
            "reason": EXPECTED_FAILURES[("neardeg2-a0.5-k2", "eq11")],
        },
        {
            "case": "neardeg2-a0.5-k2",
            "claim": "eq12",
            "verdict": "fails",
            "reason": EXPECTED_FAILURES[("neardeg2-a0.5-k2", "eq12")],
        },
        {
            "case": "sparse4-a0.1-k3",
            "claim": "lemma3",
            "verdict": "fails",
            "reason": EXPECTED_FAILURES[("sparse4-a0.1-k3", "lemma3")],
        },
    ]
    assert all("expected" not in c for c in doc["checks"])  # the check records are unchanged
    assert summary.verdict_table().splitlines()[-1] == "12 checks: 9 holds, 3 fails (3 expected), 0 inconclusive"
    md = (tmp_path / "report.md").read_text()
    verdicts = md.split("## Verdicts")[1].split("## lemma1")[0]
    assert verdicts.count("**fails** (expected) (") == 3
    assert "Expected failures" in verdicts and EXPECTED_FAILURES[("sparse4-a0.1-k3", "lemma3")] in verdicts
