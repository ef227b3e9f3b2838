"""The quick suite at seed 0 gives the verdicts and numbers recorded in tests/data (see golden.py)."""

import json

from golden import differences, load_golden, stable

from verify.cases import builtin_cases
from verify.running.runner import run


def test_quick_suite_matches_the_recorded_results(tmp_path):
    run(builtin_cases(), budget="quick", seed=0, out=tmp_path, progress=False, plots=False)
    got = stable(json.loads((tmp_path / "results.json").read_text()))
    want = load_golden()
    diff = differences(got, want)
    assert not diff, f"{len(diff)} differences from the recorded quick suite, first: {diff[:5]}"


def test_the_comparison_bites():
    want = load_golden()
    changed = json.loads(json.dumps(want))
    changed["checks"][3]["statistic"] *= 1 + 1e-6
    changed["checks"][0]["verdict"] = "fails" if want["checks"][0]["verdict"] != "fails" else "holds"
    assert len(differences(changed, want)) == 2
