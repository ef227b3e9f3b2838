"""Likelihood learners of any observations: closed-form leave-one-out against refitting, Takeuchi's
trace in closed form against numerical differentiation, the one code path to zeta_hat / nu / zeta,
data-law cases, the likelihood claims and check_learner with saboteurs."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from verify import check_learner
from verify.cases import LawCase, get_budget, load_cases, parse_case
from verify.claims.likelihood import check_lik_progress, check_lik_zeta_variance, likelihood_cases
from verify.learner_checks import learner_checks
from zeta_theory import (
    CategoricalLaw,
    CategoricalLearner,
    DirichletLearner,
    GaussianLaw,
    GaussianLearner,
    LaplaceLaw,
    LinearGaussianLearner,
    PoissonLaw,
    PoissonLearner,
    RegressionLaw,
    get_tags,
    law_from_spec,
    learner_from_spec,
    likelihood_zeta,
    likelihood_zeta_hat,
    likelihood_zeta_hat_and_nu,
    loo_logpdf,
    numerical_takeuchi_trace,
    takeuchi_trace,
    zeta_hat_limit,
    zeta_hat_limit_any,
)
from zeta_theory.estimators import cv_and_variance
from zeta_theory.estimators import zeta_hat as count_zeta_hat
from zeta_theory.likelihood import cv_and_nu_from_losses, refit_loo_logpdf

FAMILIES = [
    (GaussianLearner(), GaussianLaw(1.0, 2.0)),
    (GaussianLearner(prior=(0.0, 1.0, 2.0, 1.0)), LaplaceLaw()),
    (GaussianLearner(variance=2.0), LaplaceLaw()),
    (GaussianLearner(variance=1.0, prior=(0.5, 2.0)), GaussianLaw()),
    (PoissonLearner(), PoissonLaw(3.0)),
    (PoissonLearner(prior=(1.0, 0.5)), PoissonLaw(0.7)),
    (LinearGaussianLearner(), RegressionLaw()),
    (LinearGaussianLearner(ridge=0.7), RegressionLaw(coef=(0.5, 1.0, -1.0), noise="laplace", intercept=True)),
    (CategoricalLearner(3, 0.5), CategoricalLaw((0.6, 0.3, 0.1))),
]
IDS = [f"{type(learner).__name__}-{law.name}-{i}" for i, (learner, law) in enumerate(FAMILIES)]
SMALL = dataclasses.replace(get_budget("quick"), mc_replicates=3000)


@settings(max_examples=15, deadline=None)
@given(
    family=st.sampled_from(range(len(FAMILIES))),
    n=st.integers(6, 14),
    rows=st.integers(1, 3),
    seed=st.integers(0, 2**32 - 1),
)
def test_closed_form_loo_equals_refitting(family, n, rows, seed):
    learner, law = FAMILIES[family]
    data = law.sample(np.random.default_rng(seed), (rows, n))
    closed = loo_logpdf(learner, data, check=True)  # raises when they differ
    np.testing.assert_allclose(closed, refit_loo_logpdf(learner, data), rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize(("learner", "law"), FAMILIES, ids=IDS)
def test_takeuchi_closed_form_equals_numerical(learner, law):
    closed = takeuchi_trace(learner, law)
    numerical = numerical_takeuchi_trace(learner, law, rng=3, size=50_000, model=learner.pseudo_true(law))
    tol = 0.08 if law.name == "laplace" or getattr(law, "noise", "") == "laplace" else 0.03
    assert numerical == pytest.approx(closed, rel=tol)


def test_worked_constants():
    assert takeuchi_trace(GaussianLearner(), GaussianLaw()) == 2.0
    assert takeuchi_trace(GaussianLearner(), LaplaceLaw()) == 3.5
    assert zeta_hat_limit_any(takeuchi_trace(GaussianLearner(), LaplaceLaw()), 2) == 3.5  # 1.75 k
    assert zeta_hat_limit_any(takeuchi_trace(PoissonLearner(), PoissonLaw(2.0)), 4) == 2.0  # k / 2
    assert takeuchi_trace(LinearGaussianLearner(), RegressionLaw(coef=(1.0, 2.0, 3.0))) == 4.0  # p + 1
    # the Dirichlet learner: the toolkit's own k C1
    trace = takeuchi_trace(CategoricalLearner(3, 1.0), CategoricalLaw((0.6, 0.3, 0.1)))
    assert zeta_hat_limit_any(trace, 2) == zeta_hat_limit([0.6, 0.3, 0.1], 2, 1.0) == 2.0


def test_categorical_learner_is_the_dirichlet_learner():
    rng = np.random.default_rng(0)
    labels = rng.choice(3, size=(50, 20), p=[0.5, 0.3, 0.2]).astype(float)
    onehot = (labels[..., None] == np.arange(3)).astype(np.int64)
    head, tail = onehot[:, :18].sum(1), onehot[:, 18:].sum(1)
    learner = DirichletLearner(0.5)
    zh, nu = likelihood_zeta_hat_and_nu(labels, CategoricalLearner(3, learner), 2)
    np.testing.assert_allclose(zh, count_zeta_hat(head, tail, learner), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(nu, cv_and_variance(head + tail, learner)[1], rtol=1e-10, atol=1e-14)


def test_one_code_path_from_losses():
    losses = np.array([[1.0, 2.0, 3.0], [0.5, 0.5, np.inf]])
    cv, nu = cv_and_nu_from_losses(losses)
    assert cv[0] == 2.0 and nu[0] == pytest.approx(2.0 / 3.0)
    assert math.isinf(cv[1]) and math.isinf(nu[1])
    data = GaussianLaw().sample(np.random.default_rng(1), (4, 10))
    zh, nu = likelihood_zeta_hat_and_nu(data, GaussianLearner(), 2)
    np.testing.assert_allclose(likelihood_zeta_hat(data, GaussianLearner(), 2), zh)
    np.testing.assert_allclose(likelihood_zeta(data, GaussianLearner(), 2, 1.5, "eq12"), zh + 1.5 * np.sqrt(2 * nu))
    # a batch axis more: the same numbers
    z2 = likelihood_zeta_hat(data.reshape(2, 2, 10), GaussianLearner(), 2)
    np.testing.assert_allclose(z2.ravel(), zh)


def test_bad_inputs_name_the_argument():
    with pytest.raises(TypeError, match="learner="):
        likelihood_zeta_hat(np.zeros((2, 5)), object(), 1)
    with pytest.raises(ValueError, match="data="):
        likelihood_zeta_hat(np.zeros((2, 2)), GaussianLearner(), 1)
    with pytest.raises(ValueError, match="non-negative whole numbers"):
        PoissonLearner().fit(np.array([[0.5, 1.0]]))
    with pytest.raises(ValueError, match="unknown key 'sigma'"):
        law_from_spec({"law": "laplace", "sigma": 1.0})
    with pytest.raises(ValueError, match="law='cauchy' must be one of"):
        law_from_spec({"law": "cauchy"})
    with pytest.raises(ValueError, match="prior="):
        GaussianLearner(prior=(0.0, 1.0))
    assert isinstance(learner_from_spec({"name": "poisson", "prior": [1.0, 1.0]}), PoissonLearner)


def test_tags():
    class Bare:
        def fit(self, data):
            return data.mean(-1)

        def logpdf(self, model, x):
            return -0.5 * (x - model[..., None]) ** 2

    tags = get_tags(Bare())
    assert tags.likelihood and tags.observations == "any" and not tags.closed_form_loo
    assert get_tags(GaussianLearner()).closed_form_loo and not get_tags(DirichletLearner()).likelihood


def test_law_cases_from_a_case_file(tmp_path):
    path = tmp_path / "cases.toml"
    path.write_text(
        '[[case]]\nname = "lap"\nlaw = {law = "laplace", scale = 1.0}\nlearner = "gaussian"\nk = 2\nn = [10, 20]\n'
        '[[case]]\nname = "reg"\nlaw = {law = "regression", coef = [1.0, 2.0], noise = "gaussian"}\n'
        'learner = {name = "linear-gaussian", ridge = 0.1}\nk = 1\nn = [8, 16]\nclaims = ["lik_progress"]\n'
        '[[case]]\nname = "counts"\np = [0.5, 0.5]\nk = 1\nn = [4, 8]\n'
    )
    lap, reg, counts = load_cases(path)
    assert isinstance(lap, LawCase) and lap.law == LaplaceLaw() and isinstance(lap.get_learner(), GaussianLearner)
    assert not lap.is_dirichlet and "lik_zeta_variance" in lap.claim_list and reg.claim_list == ("lik_progress",)
    assert not isinstance(counts, LawCase)
    with pytest.raises(ValueError, match="unknown key 'p'"):
        parse_case({"law": {"law": "gaussian"}, "learner": "gaussian", "k": 1, "n": [5], "p": [1.0]})
    with pytest.raises(ValueError, match="claim about count data"):
        parse_case({"law": {"law": "gaussian"}, "learner": "gaussian", "k": 1, "n": [5], "claims": ["lemma1"]})
    with pytest.raises(ValueError, match="needs at least 3"):
        LawCase("tiny", law=GaussianLaw(), model=GaussianLearner(), k=2, n=(4, 8))


def test_lemma1_constant_cheap():
    case = LawCase("g", law=GaussianLaw(), model=GaussianLearner(), k=1, n=(20, 40, 80, 160))
    res = check_lik_progress(case, budget=SMALL, rng=0)
    const = res.details["constant"]
    assert const["limit"] == 1.0 and const["trace_method"] == "closed form"
    assert abs(const["limit_estimate"] - 1.0) < 0.5
    assert res.verdict != "fails" and res.p_fail is not None


def test_count_learners_keep_their_checks():
    names = {c.claim for c in learner_checks(DirichletLearner(1.0))}
    assert "lemma1" in names and not any(n.startswith("lik_") for n in names)
    lik = {c.claim for c in learner_checks(GaussianLearner())}
    assert "lik_progress" in lik and "lemma1" not in lik


class _InSampleLoo(GaussianLearner):
    """Saboteur: its "leave-one-out" scores each sample under the model fitted with it."""

    def loo_logpdf(self, data):
        return self.logpdf(self.fit(data), data)


class _FixedVariance(GaussianLearner):
    """Saboteur: claims mean and variance but never fits the variance."""

    def fit(self, data):
        return {**super().fit(data), "var": np.ones(np.shape(data)[:-1])}

    def loo_logpdf(self, data):
        x = np.asarray(data)
        m = (x.sum(-1, keepdims=True) - x) / (x.shape[-1] - 1)
        return -0.5 * np.log(2 * np.pi) - 0.5 * (x - m) ** 2


def test_in_sample_saboteur_fails_the_contract():
    st_ = check_learner(_InSampleLoo(), claims=["api"], on_fail=None, rng=0)
    assert [s.status for s in st_ if s.check == "check_loo_logpdf_matches_refit"] == ["failed"]


def test_fixed_variance_saboteur_is_caught():
    case = LawCase("g", law=GaussianLaw(scale=2.0), model=_FixedVariance(), k=1, n=(20, 40, 80, 160))
    statuses = check_learner(_FixedVariance(), cases=[case], claims=["lik_progress"], budget=SMALL, on_fail=None, rng=0)
    assert {s.check: s.status for s in statuses}["lik_progress_constant[g]"] == "failed"


class _UserGauss:
    """A user model defined by fit and logpdf alone."""

    def fit(self, data):
        return {"mu": data.mean(-1), "s2": data.var(-1)}

    def logpdf(self, model, x):
        s2 = model["s2"][..., None]
        return -0.5 * np.log(2 * np.pi * s2) - (x - model["mu"][..., None]) ** 2 / (2 * s2)


def test_user_model_runs_through_check_learner_cheap():
    case = LawCase("u", law=GaussianLaw(), model=_UserGauss(), k=1, n=(12, 24, 48))
    statuses = check_learner(
        _UserGauss(), cases=[case], budget=dataclasses.replace(SMALL, mc_replicates=500), on_fail=None, rng=0
    )
    assert {s.status for s in statuses} <= {"passed", "skipped"}
    assert any(s.claim == "lik_progress" for s in statuses)


@pytest.mark.full
def test_user_model_runs_through_check_learner():
    statuses = check_learner(
        _UserGauss(), budget=dataclasses.replace(SMALL, mc_replicates=4000), on_fail="raise", rng=0
    )
    assert sum(s.status == "passed" for s in statuses) >= 10


@pytest.mark.full
@pytest.mark.parametrize("case", likelihood_cases(long=True), ids=lambda c: c.name)
def test_constant_agrees_on_a_long_grid(case):
    budget = dataclasses.replace(get_budget("quick"), mc_replicates=20_000)
    res = check_lik_progress(case, budget=budget, rng=1)
    const = res.details["constant"]
    lo, hi = const["limit_ci"]
    # the prediction inside the interval (or within 5% of it); "holds" needs the whole interval
    # within 5%, more replicates than this test affords: not "fails" is what it can assert
    assert const["verdict"] != "fails", const
    assert lo - 0.05 * const["limit"] <= const["limit"] <= hi + 0.05 * const["limit"]
    assert res.details["rate"]["verdict"] == "holds"


@pytest.mark.full
def test_eq12_fails_at_small_n_for_the_gaussian_learner():
    # Var zeta_hat is infinite while the leave-one-out variance estimates of D^{-k} rest on chi^2
    # with at most 4 degrees of freedom (n - k <= 6); the Monte-Carlo finds the violation at n = 7
    case = LawCase("g-small", law=GaussianLaw(), model=GaussianLearner(), k=2, n=tuple(range(5, 13)))
    res = check_lik_zeta_variance(case, budget=dataclasses.replace(get_budget("quick"), mc_replicates=200_000), rng=0)
    assert res.verdict == "fails"
    assert res.counterexample["n"] == res.details["smallest_failing_n"] <= case.k + 6
