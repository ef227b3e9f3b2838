"""Example learners: identities, the simplex, leave-one-out against literal refits, and the
verdicts their docstrings promise."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import zeta_theory as zt
from verify.learner_checks import check_learner
from verify.strategies import count_vectors, successor_sequences
from zeta_theory.example_learners import PSEUDO_COUNT_RULES, AddConstantLearner, GoodTuringLearner, ShrinkageLearner
from zeta_theory.reference import literal_cv_loss, literal_loo_losses

EXAMPLES = [
    AddConstantLearner("minimax"),
    AddConstantLearner("jeffreys"),
    AddConstantLearner(("power", 2.0, 0.3)),
    ShrinkageLearner(),
    ShrinkageLearner(floor=0.0),
    GoodTuringLearner(),
]


@settings(max_examples=60, deadline=None)
@given(count_vectors(min_total=0, max_total=60), st.sampled_from(EXAMPLES))
def test_predictions_lie_on_the_simplex(c, learner):
    p = learner.predict(c)
    assert p.shape == c.shape
    assert np.isfinite(p).all() and (p >= 0).all()
    assert p.sum() == pytest.approx(1.0, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(count_vectors(min_total=0, max_total=60), st.floats(0.01, 10.0))
def test_constant_rule_is_the_dirichlet_learner(c, a):
    np.testing.assert_allclose(AddConstantLearner(a).predict(c), zt.DirichletLearner(a).predict(c), rtol=1e-12)


@settings(max_examples=40, deadline=None)
@given(successor_sequences(3, min_size=2, max_size=25), st.sampled_from(EXAMPLES))
def test_generic_loo_equals_the_literal_refit(seq, learner):
    counts = np.bincount(seq, minlength=3).astype(float)
    per_sample = literal_loo_losses(seq, 3, learner)
    per_succ = zt.loo_losses(counts, learner)
    np.testing.assert_allclose(per_sample, per_succ[seq], rtol=1e-10)
    assert zt.cv_loss(counts, learner) == pytest.approx(literal_cv_loss(seq, 3, learner), rel=1e-10)


def test_batched_predictions_equal_row_by_row():
    rng = np.random.default_rng(1)
    c = rng.integers(0, 5, size=(4, 6, 3)).astype(float)
    for L in EXAMPLES:
        batch = L.predict(c)
        rows = np.array([[L.predict(r) for r in plane] for plane in c])
        np.testing.assert_allclose(batch, rows, rtol=1e-13)


def test_named_rules_and_bad_rules():
    assert AddConstantLearner("minimax").pseudo_count(np.array([16.0]), 4)[0] == 1.0  # sqrt(16)/4
    assert AddConstantLearner("perks").pseudo_count(np.array([7.0]), 4)[0] == 0.25
    assert set(PSEUDO_COUNT_RULES) == {"laplace", "jeffreys", "perks", "minimax"}
    np.testing.assert_allclose(AddConstantLearner(("power", 1.0, 0.5)).predict([4.0, 0.0]), [6 / 8, 2 / 8])
    with pytest.raises(ValueError, match="rule="):
        AddConstantLearner("nope")
    with pytest.raises(ValueError, match="power"):
        AddConstantLearner(("pow", 1, 2))
    with pytest.raises(ValueError, match="pseudo-count"):
        AddConstantLearner(lambda n, S: -np.ones_like(n)).predict([1.0, 2.0])
    # no data and no pseudo-count: uniform, not NaN
    np.testing.assert_allclose(AddConstantLearner("minimax").predict([0.0, 0.0, 0.0]), [1 / 3] * 3)


def test_shrinkage_intensity_matches_the_formula():
    c = np.array([6.0, 3.0, 1.0])
    th = c / 10
    lam = (1 - (th**2).sum()) / (9 * ((1 / 3 - th) ** 2).sum())
    L = ShrinkageLearner(floor=0.0)
    assert L.intensity(c) == pytest.approx(lam)
    np.testing.assert_allclose(L.predict(c), lam / 3 + (1 - lam) * th)
    assert ShrinkageLearner().intensity([5.0, 0.0, 0.0]) == pytest.approx(1 / 6)  # floor 1/(n+1) at a point mass
    assert ShrinkageLearner(floor=0.0).intensity([5.0, 0.0, 0.0]) == 0.0
    # the pure Hausser-Strimmer rule gives an infinite LOO loss next to a point mass (docstring)
    assert math.isinf(zt.cv_loss(np.array([4.0, 1.0, 0.0]), ShrinkageLearner(floor=0.0)))
    assert math.isfinite(zt.cv_loss(np.array([4.0, 1.0, 0.0]), ShrinkageLearner()))


def test_good_turing_missing_mass():
    L = GoodTuringLearner()
    c = np.array([3.0, 1.0, 0.0, 0.0])  # N1 = 1, n = 4, U = 2: M = 2/6
    np.testing.assert_allclose(L.predict(c), [(4 / 6) * 3 / 4, (4 / 6) / 4, 1 / 6, 1 / 6])
    np.testing.assert_allclose(L.predict([2.0, 1.0]), [2 / 3, 1 / 3])  # all seen: maximum likelihood
    assert np.isfinite(zt.loo_losses(np.array([1.0, 1.0, 1.0]), L)).all()  # refits without a singleton


@pytest.mark.parametrize(
    "learner, fails",
    [
        (GoodTuringLearner(), set()),
        (AddConstantLearner("jeffreys"), set()),
        # sqrt(n)/S off the support of p: mass ~ n^-1/2 lost linearly -> <zeta_hat> ~ n^-1.5 (docstring)
        (AddConstantLearner("minimax"), {"lemma1_rate[rate-sparse]"}),
        (
            AddConstantLearner(("power", 1.0, 0.8)),
            {
                "lemma1_rate[rate-binary]",
                "lemma1_rate[rate-skewed]",
                "lemma1_rate[rate-sparse]",
                "lemma1_rate[rate-three]",
            },
        ),
    ],
)
def test_documented_lemma1_and_lemma2_verdicts(learner, fails):
    st_ = check_learner(learner, claims=["lemma1", "lemma2"], rng=0, on_fail=None)
    assert {s.check for s in st_ if s.status == "failed"} == fails


def test_documented_lemma3_verdict_of_the_shrinkage_learner():
    st_ = {s.check: s for s in check_learner(ShrinkageLearner(), claims=["lemma3"], rng=0, on_fail=None)}
    assert st_["lemma3[calib-three]"].status == "failed"
    assert st_["lemma3[calib-binary]"].status == "passed"
