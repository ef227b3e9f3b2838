"""Lemma 2 for likelihood learners (``lik_certificate``): the fitted parameters converge to the
pseudo-true ones while ``|<zeta_hat>|`` vanishes; a learner whose fit never converges fails."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from verify import check_learner
from verify.cases import LawCase, get_budget
from verify.claims.likelihood import check_lik_certificate, likelihood_cases, model_error
from zeta_theory import GaussianLaw, GaussianLearner, LinearGaussianLearner, RegressionLaw

SMALL = dataclasses.replace(get_budget("quick"), mc_replicates=600)
GRID = tuple(10 * 2**i for i in range(7))


class _Biased(GaussianLearner):
    """Saboteur: the fitted mean is off by 0.5 at every n (its progress still vanishes like 1/n^2)."""

    def __init__(self):
        super().__init__(variance=1.0)

    def fit(self, data):
        return {"mean": np.asarray(data).mean(-1) + 0.5}

    def loo_logpdf(self, data):
        x = np.asarray(data)
        m = (x.sum(-1, keepdims=True) - x) / (x.shape[-1] - 1) + 0.5
        return -0.5 * np.log(2 * np.pi) - 0.5 * (x - m) ** 2


class _NoTruth:
    """A user model with fit and logpdf alone (no pseudo_true: no model error)."""

    def fit(self, data):
        return {"mu": data.mean(-1)}

    def logpdf(self, model, x):
        return -0.5 * np.log(2 * np.pi) - 0.5 * (x - model["mu"][..., None]) ** 2


def test_model_error_is_the_l1_parameter_distance():
    x = RegressionLaw().sample(np.random.default_rng(0), (4, 30))
    learner = LinearGaussianLearner()
    truth = learner.pseudo_true(RegressionLaw())
    fit = learner.fit(x)
    want = np.abs(fit["coef"] - truth["coef"]).sum(1) + np.abs(fit["var"] - truth["var"])
    np.testing.assert_allclose(model_error(learner, x, truth), want)
    assert model_error(learner, x, {"other": np.zeros(1)}) is None


def test_certificate_holds_and_the_saboteur_fails_cheap():
    good = check_lik_certificate(
        LawCase("g", law=GaussianLaw(), model=GaussianLearner(), k=1, n=GRID), budget=SMALL, rng=0
    )
    assert good.verdict == "holds" and good.statistic < -0.3, good.details
    assert good.details["curves"]["lik_certificate_eps"]
    bad = check_lik_certificate(LawCase("b", law=GaussianLaw(), model=_Biased(), k=1, n=GRID), budget=SMALL, rng=0)
    assert bad.verdict == "fails" and bad.p_fail is not None and bad.p_fail <= SMALL.alpha
    assert bad.counterexample["mean_model_error_at_largest_n"] > 0.4
    assert bad.details["zeta_exponent"] < -1.5


def test_no_pseudo_true_is_inconclusive():
    res = check_lik_certificate(
        LawCase("u", law=GaussianLaw(), model=_NoTruth(), k=1, n=(12, 24, 48)), budget=SMALL, rng=0
    )
    assert res.verdict == "inconclusive" and "pseudo_true" in res.details["reason"] and res.p_fail is None


def test_saboteur_is_caught_by_check_learner():
    case = LawCase("b", law=GaussianLaw(), model=_Biased(), k=1, n=GRID)
    statuses = check_learner(_Biased(), cases=[case], claims=["lik_certificate"], budget=SMALL, on_fail=None, rng=0)
    assert [s.status for s in statuses] == ["failed"]


@pytest.mark.full
@pytest.mark.parametrize("case", likelihood_cases(), ids=lambda c: c.name)
def test_certificate_holds_for_the_reference_learners(case):
    res = check_lik_certificate(case, budget=dataclasses.replace(get_budget("quick"), mc_replicates=5000), rng=1)
    assert res.verdict == "holds", res.details
    assert -0.6 < res.statistic < -0.4  # the parameters converge like n^-1/2
