"""The quick suite at seed 0 gives the verdicts and numbers recorded in tests/data (see golden.py)."""

import json

from golden import differences, load_golden, stable

from verify.cases import builtin_cases
from verify.running.runner import run


def test_quick_suite_matches_the_recorded_results(tmp_path):
    run(builtin_cases(), budget="quick", seed=0, out=tmp_path, progress=False, plots=False)
    doc = json.loads((tmp_path / "results.json").read_text())
    want = load_golden()
    diff = differences(stable(doc), stable(want))
    assert not diff, f"{len(diff)} differences from the recorded quick suite, first: {diff[:5]}"
    # the directed worst case depends on hypothesis' release (golden.HYPOTHESIS_DEPENDENT): it is
    # checked by what must hold on every release
    for rec in doc["search"]:
        worst = rec.get("worst")
        if not worst:
            continue
        violation = float(worst["violation"])  # "inf" is stored as a string
        assert (worst["verdict"] == "fails") == (violation > 0), rec["worst_summary"]
        if rec.get("found") and rec.get("violation") is not None:
            assert worst["verdict"] == "fails" and violation >= float(rec["violation"]), rec["worst_summary"]


def test_the_comparison_bites():
    want = load_golden()
    changed = json.loads(json.dumps(want))
    changed["checks"][3]["statistic"] *= 1 + 1e-6
    changed["checks"][0]["verdict"] = "fails" if want["checks"][0]["verdict"] != "fails" else "holds"
    assert len(differences(changed, want)) == 2
