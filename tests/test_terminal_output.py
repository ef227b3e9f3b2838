"""The terminal output of ``lemmas`` and ``experiments`` reads at a glance: the counterexample search
one block per searched space with 4 significant digits and a summary line that counts its findings;
the verdict table's legend without ``(expected)`` when nothing is expected; the experiments' overall
line and their flags above the noise floor."""

import gzip
import json
import re
from pathlib import Path

import pytest

from verify.cli.experiments import TERMINAL_FLAG_FLOOR, Verdicts, overall_line, terminal_flags
from verify.reporting.report import LEGEND, LEGEND_EXPECTED, legend, search_found, search_text, verdict_table_text

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = json.loads(gzip.decompress((ROOT / "tests" / "data" / "quick_results.json.gz").read_bytes()))


def test_the_search_block_has_one_block_per_space_and_counts_its_findings():
    text = search_text(GOLDEN["search"])
    lines = text.splitlines()
    spaces = [line for line in lines if line.startswith(" searched space ")]
    assert [s.split(",")[0] for s in spaces] == [" searched space n >= 2", " searched space n >= 3"]
    found = [s for s in GOLDEN["search"] if search_found(s)]
    assert lines[-1].startswith(f"search: {len(found)} of {len(GOLDEN['search'])} searches found a violation")
    for s in found:
        assert f"{s['claim']} (n >= {s['space']['min_n']})" in lines[-1]
    # every number at 4 significant digits at most: no float with 5 or more digits after the leading ones
    assert not re.search(r"\d\.\d{5,}", text), text
    assert "e-10" not in text and "1.7808994146018593" not in text


def _with_worst(rec: dict, violation: float, found_by: str = "local refinement") -> dict:
    """A search record with the worst case of its maximising stages (the golden file keeps none)."""
    case = {"p": [0.5, 0.5], "prior": [0.001, 1.0], "k": 2, "n": [3]}
    worst = {"case": case, "statistic": 1 + violation, "violation": violation, "found_by": found_by}
    return {**rec, "worst": worst}


def test_a_violation_found_only_by_the_maximising_search_counts_as_found():
    plain = next(s for s in GOLDEN["search"] if not s["found"] and s["space"]["min_n"] == 3)
    assert not search_found(plain)
    rec = _with_worst(plain, 0.4990000001)
    assert search_found(rec)
    text = search_text([rec])
    assert f"{rec['claim']}: FAILS, found by the local refinement" in text
    assert "worst violation (local refinement): p=[0.5, 0.5], prior=[0.001, 1], k=2, n=[3]" in text
    assert "violation 0.499" in text and "0.4990000001" not in text
    assert "no violation" not in text and text.endswith(f"{rec['claim']} (n >= 3)")


def test_a_search_that_found_nothing_says_so():
    rec = next(s for s in GOLDEN["search"] if not search_found(s))
    text = search_text([rec])
    assert f"{rec['claim']}: no violation in {rec['max_examples']} examples" in text
    assert text.endswith("search: 0 of 1 searches found a violation")
    closest = search_text([_with_worst(rec, -0.1639, "maximising search")])
    assert "closest case (maximising search)" in closest and "0 of 1 searches" in closest
    assert search_text([]) == ""


def test_the_legend_names_expected_failures_only_when_there_are_some():
    assert legend(True) == LEGEND
    assert LEGEND_EXPECTED not in legend(False)
    plain = [c for c in GOLDEN["checks"] if c["case"]["name"] == "paper4-a1-k10"]
    assert LEGEND_EXPECTED not in verdict_table_text(plain)
    assert LEGEND_EXPECTED in verdict_table_text(GOLDEN["checks"])
    assert "see report.md" not in legend(True, in_report=True)


def _flag(name, value, decides=False):
    return {"flag": name, "value": value, "text": f"{name} {value}", "decides": decides}


def test_flags_below_the_noise_floor_stay_off_the_terminal():
    small = _flag("never_tried", TERMINAL_FLAG_FLOOR / 20)
    kept = [
        _flag("never_tried", TERMINAL_FLAG_FLOOR),
        _flag("known_at_step_0", TERMINAL_FLAG_FLOOR / 2, decides=True),
        _flag("random_action_floor", 0.001),
    ]
    assert terminal_flags([small, *kept]) == kept


@pytest.mark.parametrize("exploratory", [[], ["4 runs < 10"]])
def test_the_overall_line_counts_the_verdicts(exploratory):
    claims = [{"id": "1a", "verdict": "reproduced"}, {"id": "1b", "verdict": "reproduced"}]
    claims.append({"id": "2a", "verdict": "not reproduced"})
    tol = {"1a": {"1%": "reproduced", "10%": "reproduced"}, "1b": {"1%": "reproduced", "10%": "not reproduced"}}
    tol["2a"] = {"1%": "not reproduced", "10%": "not reproduced"}
    v = Verdicts(
        claims={"model_error": claims, "agent_error": []},
        tolerance={"model_error": tol},
        exploratory=exploratory,
        published=None,
    )
    line = overall_line(v)
    assert line.startswith("overall: 3 claims, 2 reproduced, 1 not reproduced (paper metric); 2 robust")
    assert ("EXPLORATORY" in line) == bool(exploratory)
