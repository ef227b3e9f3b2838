"""The likelihood claims' calibration families: synthetic samples of known truth through each claim's
own decision (cheap: no learner is fitted); the full measurement is the slow test of
tests/test_calibration.py (every registered family at the standard budget)."""

from __future__ import annotations

import numpy as np
import pytest

from verify.calibration import calibrate, calibration_families
from verify.claims import likelihood as lik
from verify.claims.builtin import CALIBRATION_BUDGET as LEMMA_BUDGET
from verify.claims.registry import get_claim
from verify.stats import Estimate

LIK = ("lik_progress", "lik_cv_variance", "lik_zeta_variance", "lik_calibration", "lik_certificate")


def test_the_budget_is_the_lemma_families():
    assert lik.CALIBRATION_BUDGET == LEMMA_BUDGET


def test_every_likelihood_claim_has_holding_and_violating_families_with_effects():
    for claim in LIK:
        assert get_claim(claim).calibration is not None
        fams = calibration_families([claim])
        rules = {f.rule for f in fams}
        for rule in rules:
            assert {f.truth for f in fams if f.rule == rule} == {"holds", "fails"}, (claim, rule)
        assert all(f.nominal == LEMMA_BUDGET.alpha for f in fams)
        assert all((f.effect is None) == (f.truth == "holds") for f in fams)
        assert all(f.effect > 0 for f in fams if f.effect is not None)
    assert {f.rule for f in calibration_families(["lik_progress"])} == {"rate", "constant"}
    with pytest.raises(ValueError, match="claim="):
        lik.likelihood_calibration_families("lemma1")


def test_every_likelihood_family_runs_and_is_calibrated_on_a_reduced_grid():
    result = calibrate(list(LIK), sets=3, seed=0)
    assert result.calibrated and {f.claim for f in result.families} == set(LIK)
    assert all(f.sets == 3 for f in result.families)


def test_the_families_decide_by_the_claims_own_rule(monkeypatch):
    """simulate goes through the function the check calls: replacing it changes the verdicts."""
    fam = next(f for f in calibration_families(["lik_cv_variance"]) if f.truth == "holds" and "0.5" in f.name)
    assert fam.simulate(np.random.default_rng(0)) == "holds"

    class _Fails:
        verdict = "fails"

    monkeypatch.setattr(lik, "_variance_result", lambda *a, **k: _Fails())
    assert fam.simulate(np.random.default_rng(0)) == "fails"


def test_the_synthetic_false_known_rates_are_exact():
    rates = {0.05: 0.05, 0.1: 0.12, 0.2: 0.3}
    R = 200_000
    s = lik._synthetic_false_known(np.random.default_rng(1), 40, R, (0.05, 0.1, 0.2), rates)
    mu = 3.0 / 40**2
    assert abs(np.mean(s.zeta_hat) - mu) < 5 * np.std(s.zeta_hat) / np.sqrt(R)
    for delta, rate in rates.items():
        a = lik.sps.norm.ppf(1 - delta)
        got = np.mean(np.abs(s.zeta_hat) + a * np.sqrt(s.nu) < mu)
        assert abs(got - rate) < 5 * np.sqrt(rate * (1 - rate) / R), (delta, got)
    with pytest.raises(ValueError, match="must not decrease"):
        lik._synthetic_false_known(np.random.default_rng(1), 40, 10, (0.05, 0.1, 0.2), {0.05: 0.2, 0.1: 0.1, 0.2: 0.2})


def test_the_constant_holds_only_when_its_interval_is_within_the_tolerance():
    """A wide interval that reaches the prediction is no agreement (inconclusive); a narrow one
    within 5% holds; one significantly beyond 5% fails."""
    ns = np.array([40.0, 80.0, 160.0, 320.0, 640.0])

    def ests(limit: float, se: float) -> list[Estimate]:
        return [Estimate(limit + 10.0 / n, se, False) for n in ns]

    assert lik._constant(ns, ests(1.12, 0.1), 1.0, 0.01)["verdict"] == "inconclusive"
    assert lik._constant(ns, ests(1.01, 0.002), 1.0, 0.01)["verdict"] == "holds"
    assert lik._constant(ns, ests(1.3, 0.01), 1.0, 0.01)["verdict"] == "fails"
