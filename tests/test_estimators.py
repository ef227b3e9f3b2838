"""The estimators against the paper's definitions, refit by refit, and their invariants."""

import numpy as np
import pytest
from hypothesis import find, given
from hypothesis import strategies as st

import zeta_theory as zt
from verify.strategies import count_vectors, learners, successor_sequences
from zeta_theory import reference as ref

S = 4


from zeta_theory.reference import PredictOnlyDirichlet as PredictOnly


def close(a, b, rtol=1e-10, atol=1e-12):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return bool(np.all((a == b) | np.isclose(a, b, rtol=rtol, atol=atol) | (np.isnan(a) & np.isnan(b))))


@given(successor_sequences(S, min_size=2, max_size=30), learners(S))
def test_closed_form_equals_literal_refit(seq, learner):
    c = np.bincount(seq, minlength=S)
    assert close(zt.cv_loss(c, learner), ref.literal_cv_loss(seq, S, learner))
    assert close(zt.cv_variance(c, learner), ref.literal_cv_variance(seq, S, learner))
    assert close(zt.insample_loss(c, learner), ref.literal_insample_loss(seq, S, learner))


@given(successor_sequences(S, min_size=3, max_size=30), learners(S), st.data())
def test_zeta_hat_equals_literal_refit(seq, learner, data):
    k = data.draw(st.integers(1, seq.size - 1))
    head, tail = zt.split_sequence(seq, k, S)
    assert close(zt.zeta_hat(head, tail, learner), ref.literal_zeta_hat(seq, k, S, learner))


@given(count_vectors(S, min_total=1, max_total=40), learners(S))
def test_generic_loo_equals_closed_form(c, learner):
    generic = PredictOnly(learner.prior)
    present = c > 0
    assert close(zt.generic_loo_losses(c, learner)[present], learner.loo_losses(c)[present])
    assert close(zt.cv_loss(c, generic), zt.cv_loss(c, learner))
    assert close(zt.cv_variance(c, generic), zt.cv_variance(c, learner))


@given(count_vectors(S, min_total=1, max_total=40), learners(S), st.permutations(range(S)))
def test_invariant_under_relabelling(c, learner, perm):
    perm = np.array(perm)
    prior = np.asarray(learner.prior)
    relabelled = zt.DirichletLearner(prior[perm] if prior.ndim else learner.prior)
    for f in (zt.cv_loss, zt.cv_variance, zt.insample_loss):
        assert close(f(c[perm], relabelled), f(c, learner))


@given(successor_sequences(S, min_size=4, max_size=30), learners(S), st.data())
def test_invariant_under_reordering_within_head_and_tail(seq, learner, data):
    k = data.draw(st.integers(1, seq.size - 1))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    shuffled = np.concatenate([rng.permutation(seq[: seq.size - k]), rng.permutation(seq[seq.size - k :])])
    assert close(ref.literal_zeta_hat(shuffled, k, S, learner), ref.literal_zeta_hat(seq, k, S, learner))
    assert close(
        zt.zeta_hat(*zt.split_sequence(shuffled, k, S), learner), zt.zeta_hat(*zt.split_sequence(seq, k, S), learner)
    )


@given(count_vectors(S, min_total=1, max_total=60), learners(S))
def test_cv_at_least_insample_and_nu_nonnegative(c, learner):
    cv, nu = zt.cv_and_variance(c, learner)
    assert cv >= zt.insample_loss(c, learner) - 1e-12
    assert nu >= 0 or np.isposinf(nu)


@given(st.lists(count_vectors(S, min_total=1, max_total=20), min_size=1, max_size=5), learners(S))
def test_vectorised_equals_one_at_a_time(cs, learner):
    batch = np.stack(cs)
    got = zt.cv_and_variance(batch, learner)
    for i, c in enumerate(cs):
        assert close(got[0][i], zt.cv_loss(c, learner)) and close(got[1][i], zt.cv_variance(c, learner))
    stacked = np.stack([batch, batch[::-1]])  # two leading axes
    assert zt.cv_loss(stacked, learner).shape == stacked.shape[:-1]


def test_maximum_likelihood_keeps_inf():
    ml = zt.DirichletLearner(0)
    assert np.isposinf(zt.cv_loss([1, 2, 0], ml))
    assert np.isposinf(zt.cv_variance([1, 2, 0], ml))
    assert zt.cv_loss([2, 2, 0], ml) == pytest.approx(np.log(3))
    assert zt.cv_variance([2, 2, 0], ml) == 0
    # head has no singleton, the tail adds one: CV(D) is inf, zeta_hat is -inf
    assert np.isneginf(zt.zeta_hat([2, 2, 0], [0, 0, 1], ml))
    assert np.isposinf(zt.zeta_hat([1, 2, 0], [1, 0, 0], ml))
    assert np.isnan(zt.zeta_hat([1, 2, 0], [0, 0, 1], ml))  # inf - inf: undefined
    assert np.isposinf(ref.literal_cv_loss([0], 3, ml))
    assert np.isposinf(zt.cv_loss([1, 0, 0], ml))


def test_known_values():
    # two successors, counts (3, 1), prior 1: l_0 = -log(3/5), l_1 = -log(1/5)
    learner = zt.DirichletLearner(1.0)
    l0, l1 = -np.log(3 / 5), -np.log(1 / 5)
    cv = (3 * l0 + l1) / 4
    assert zt.cv_loss([3, 1], learner) == pytest.approx(cv, rel=1e-14)
    assert zt.cv_variance([3, 1], learner) == pytest.approx((3 * (l0 - cv) ** 2 + (l1 - cv) ** 2) / 4, rel=1e-13)
    # zeta: the paper's margin and the eq. 12 margin
    zh = zt.zeta_hat([2, 1], [1, 0], learner)
    nu = zt.cv_variance([3, 1], learner)
    assert zt.zeta([2, 1], [1, 0], learner, 1.5) == pytest.approx(zh + 1.5 * np.sqrt(nu))
    assert zt.zeta([2, 1], [1, 0], learner, 1.5, margin="eq12") == pytest.approx(zh + 1.5 * np.sqrt(2 * nu))


def test_insample_form_of_zeta_hat():
    learner = zt.DirichletLearner(0.5)
    head, tail = np.array([5, 3, 0]), np.array([1, 1, 1])
    expected = zt.insample_loss(head + tail, learner)
    probs_head = learner.predict(head)
    lhs = -np.sum((head + tail) * np.log(probs_head)) / 11
    assert zt.zeta_hat_insample(head, tail, learner) == pytest.approx(lhs - expected, rel=1e-13)


def test_split_sequence_follows_the_words():
    head, tail = zt.split_sequence([0, 1, 2, 2, 1], 2, 3)
    np.testing.assert_array_equal(head, [1, 1, 1])  # first n - k = 3 samples
    np.testing.assert_array_equal(tail, [0, 1, 1])
    h, t = zt.split_sequence(np.array([[0, 1, 1], [2, 2, 0]]), 1, 3)
    np.testing.assert_array_equal(h, [[1, 1, 0], [0, 0, 2]])
    np.testing.assert_array_equal(t, [[0, 1, 0], [1, 0, 0]])


# --- saboteurs: each broken estimator is caught by the oracle comparison above -----------


def _no_leave_one_out(head, tail, learner):
    return zt.insample_loss(head, learner) - zt.insample_loss(head + tail, learner)


def _k_off_by_one(seq, k, learner):
    # the formula's reading i < n - k drops k + 1 samples
    return ref.literal_cv_loss(seq[: seq.size - k - 1], S, learner) - ref.literal_cv_loss(seq, S, learner)


def _nu_divided_by_n(counts, learner):
    return zt.cv_variance(counts, learner) / np.sum(counts)


@pytest.mark.parametrize("prior", [0.5, 1.0])
def test_saboteurs_are_caught(prior):
    learner = zt.DirichletLearner(prior)
    seqs = successor_sequences(S, min_size=5, max_size=20)

    def differs(a, b):
        return not close(a, b)

    # find raises when no sequence tells a saboteur from the definition; the found one must differ
    sabotaged = [
        lambda s: differs(
            _no_leave_one_out(*zt.split_sequence(s, 2, S), learner), ref.literal_zeta_hat(s, 2, S, learner)
        ),
        lambda s: differs(_k_off_by_one(s, 2, learner), zt.zeta_hat(*zt.split_sequence(s, 2, S), learner)),
        lambda s: differs(
            _nu_divided_by_n(np.bincount(s, minlength=S), learner), ref.literal_cv_variance(s, S, learner)
        ),
    ]
    for caught in sabotaged:
        assert caught(find(seqs, caught))
