"""The calibration harness: measured error rates of the verdict rules on synthetic data with a known truth."""

import json

import numpy as np
import pytest

from verify.calibration import (
    STATUSES,
    calibrate,
    calibration_families,
    family_status,
    run_family_sets,
    sets_for,
)
from verify.claims.api import CalibrationFamily
from verify.claims.builtin import CALIBRATION_BUDGET, lemma_calibration_cases
from verify.claims.registry import Claim, get_claim, register_claim, unregister_claim
from verify.cli import main


def test_family_status_rule():
    assert family_status(0, 40, 0.01)[2] == STATUSES[0]
    rate, (lo, hi), status = family_status(1, 40, 0.01)  # 2.5% > 1%, but not significantly
    assert status == STATUSES[1] and lo <= 0.01 < rate <= hi
    assert family_status(10, 40, 0.01)[2] == STATUSES[2]


def test_sets_for_and_bad_arguments():
    assert sets_for("quick") == 40 and sets_for("full", 7) == 7
    for bad in (0, -1, 2.5, True):
        with pytest.raises(ValueError, match="sets="):
            sets_for("quick", bad)
    with pytest.raises(ValueError, match="budget="):
        sets_for("huge")
    with pytest.raises(ValueError, match="seed="):
        calibrate(sets=1, seed=-1)


def test_every_lemma_family_runs_and_is_calibrated_on_a_reduced_grid():
    result = calibrate(["eq11", "eq12", "lemma3"], sets=2, seed=0)
    assert result.calibrated and result.sets == 2
    assert {f.claim for f in result.families} == {"eq11", "eq12", "lemma3"}
    doc = json.loads(json.dumps(result.to_dict()))
    assert all(f["sets"] == 2 and sum(f["counts"].values()) == 2 for f in doc["families"])


def test_the_same_numbers_per_family_and_set_whatever_the_selection():
    a = run_family_sets("eq12", "p = (0.8, 0.2), a = 0.5 (holds)", 0, 3, seed=5)
    b = run_family_sets("eq12", "p = (0.8, 0.2), a = 0.5 (holds)", 1, 3, seed=5)
    assert a[1:] == b


def test_lemma_families_truth_is_the_exact_verdict_and_covers_holds_and_fails():
    cases = lemma_calibration_cases()
    assert set(cases) == {"lemma1", "progress_sign", "eq11", "eq12", "lemma2", "lemma3"}
    fams = calibration_families(["eq11"])
    assert {f.truth for f in fams} == {"holds", "fails"}
    assert all(f.nominal == CALIBRATION_BUDGET.alpha for f in fams)
    assert [f.effect is None for f in fams] == [f.truth == "holds" for f in fams]


def test_every_lemma_claim_has_a_holding_and_a_violating_family():
    for claim in lemma_calibration_cases():
        fams = calibration_families([claim])
        assert {f.truth for f in fams} == {"holds", "fails"}, claim


def test_lemma2_biased_mixture_is_decided_fails_on_the_monte_carlo_path():
    fam = next(f for f in calibration_families(["lemma2"]) if f.truth == "fails")
    assert fam.effect is not None and fam.effect > 0  # the exact error exponent lies above -0.1
    verdicts = [fam.simulate(np.random.default_rng(i)) for i in range(3)]
    assert "holds" not in verdicts and "fails" in verdicts


def _saboteur_claim(nominal_rate: float) -> Claim:
    """A user claim whose rule says fails on a holding truth with probability ``nominal_rate``."""

    def simulate(rng):
        return "fails" if rng.random() < nominal_rate else "holds"

    return Claim(
        name="calib_saboteur",
        statement="a rule that errs",
        statistic="none",
        check=lambda case, **kw: None,
        default=False,
        calibration=lambda: [
            CalibrationFamily(name="null", claim="calib_saboteur", truth="holds", nominal=0.01, simulate=simulate)
        ],
    )


def test_a_rule_that_errs_more_than_it_promises_is_above_nominal_and_exits_1(tmp_path):
    register_claim(_saboteur_claim(0.5), replace=True)
    try:
        r = calibrate(["calib_saboteur"], sets=30, seed=0)
        assert not r.calibrated and r.families[0].status == "above nominal"
        rc = main(["calibrate", "--claim", "calib_saboteur", "--sets", "30", "--out", str(tmp_path), "--no-plots"])
        assert rc == 1
        doc = json.loads((tmp_path / "calibration.json").read_text())
        assert doc["calibrated"] is False and "above nominal" in (tmp_path / "calibration.md").read_text()
        register_claim(_saboteur_claim(0.0), replace=True)
        assert (
            main(["calibrate", "--claim", "calib_saboteur", "--sets", "5", "--out", str(tmp_path), "--no-plots"]) == 0
        )
    finally:
        unregister_claim("calib_saboteur")


def test_calibrate_bad_input_exits_2(tmp_path, capsys):
    assert main(["calibrate", "--sets", "0", "--out", str(tmp_path)]) == 2
    assert main(["calibrate", "--claim", "lemma4_nope", "--out", str(tmp_path)]) == 2
    assert main(["calibrate", "--budget", "huge", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--sets 0" in err and "--budget 'huge'" in err


def test_calibration_figure_draws():
    from verify.figures.calibration import calibration_figure

    doc = calibrate(["eq12"], sets=1, seed=0).to_dict()
    assert calibration_figure(doc)[:4] == b"\x89PNG"


def _fake_doc(n_claims: int, per_claim: int) -> dict:
    fams = []
    for c in range(n_claims):
        for j in range(per_claim):
            truth = "fails" if j % 2 else "holds"
            fams.append(
                {
                    "claim": f"claim{c}",
                    "family": f"a family whose name is rather long, setting {j}, grid {j % 3}",
                    "rule": "main" if c % 3 else "sub rule",
                    "truth": truth,
                    "nominal": 0.01 if c % 2 else 0.05,
                    "rate": 0.0 if j % 4 else 0.02,
                    "ci": [0.0, 0.03],
                    "status": "at or below nominal",
                    "calibrated": True,
                    "effect": float(j) if truth == "fails" else None,
                    "effect_name": f"unit {c % 4}",
                    "power": 0.5 if truth == "fails" else None,
                }
            )
    return {"families": fams, "sets": 400, "ci_level": 0.95}


def test_calibration_figure_shows_every_family_in_a_bounded_height():
    """Every family is a labelled row (grouped by claim and rule, in columns), the figure stays under
    2000 px at the default dpi for 130 families, and power has one panel per effect unit with its own
    x label; the layout is fixed (no constrained layout)."""
    from verify.figures.calibration import calibration_layout, calibration_plot
    from verify.figures.render import DEFAULT_DPI, pyplot

    fig = calibration_plot(_fake_doc(13, 10))  # built, not rendered (the other test renders)
    assert fig.get_figheight() * DEFAULT_DPI <= 2000 and not fig.get_constrained_layout()
    rate_axes = [ax for ax in fig.axes if ax.get_xlabel() == "wrong-decision rate / nominal"]
    labels = [t.get_text() for ax in rate_axes for t in ax.get_yticklabels()]
    assert len(labels) == 130 and 2 <= len(rate_axes) <= 4
    power_axes = [ax for ax in fig.axes if ax not in rate_axes]
    assert sorted(ax.get_xlabel() for ax in power_axes) == [f"unit {u}" for u in range(4)]
    pyplot().close(fig)
    per, cols = calibration_layout([10] * 13)
    assert sorted(i for c in cols for i in c) == list(range(13)) and per * len(cols) >= 13 * 11


def test_calibration_layout_keeps_groups_whole_when_they_fit():
    from verify.figures.calibration import ROWS_PER_COLUMN, calibration_layout

    per, cols = calibration_layout([3, 4, 2])
    assert cols == [[0, 1, 2]] and per == 12
    per, cols = calibration_layout([ROWS_PER_COLUMN + 5, 2])  # a group longer than a column
    assert per >= ROWS_PER_COLUMN + 6 and [i for c in cols for i in c] == [0, 1]


@pytest.mark.slow
def test_every_registered_family_is_calibrated_on_the_full_grid():
    result = calibrate(budget="standard", seed=0, workers=2)
    bad = [(f.claim, f.family, f.rate, f.ci) for f in result.families if not f.calibrated]
    assert bad == []


@pytest.mark.full
def test_workers_give_the_same_numbers():
    a = calibrate(["eq11"], sets=4, seed=3).to_dict()["families"]
    b = calibrate(["eq11"], sets=4, seed=3, workers=2).to_dict()["families"]
    assert a == b


def test_get_claim_has_families_for_every_lemma_claim():
    for name in lemma_calibration_cases():
        assert get_claim(name).calibration is not None
    assert np.isfinite([f.effect for f in calibration_families(["lemma3"]) if f.effect is not None]).all()
