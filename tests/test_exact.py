"""Exact moments: against brute-force enumeration of sequences, Monte-Carlo, and the asymptotics."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import zeta_theory as zt
from verify.strategies import learners, probability_vectors
from zeta_theory.reference import PredictOnlyDirichlet as PredictOnly


def brute_force(p, n, k, learner):
    """Enumerate every ordered sequence: the oracle for the count enumeration."""
    S = len(p)
    seqs = np.array(list(itertools.product(range(S), repeat=n)))
    probs = np.prod(np.asarray(p)[seqs], axis=1)
    head, tail = zt.split_sequence(seqs, k, S)
    z = zt.zeta_hat(head, tail, learner)
    cv, nu = zt.cv_and_variance(head + tail, learner)
    l1 = np.abs(learner.predict(head + tail) - p).sum(-1)

    def mean(v):
        return float(np.dot(probs, v))

    return dict(
        mean_zeta_hat=mean(z),
        var_zeta_hat=mean((z - mean(z)) ** 2),
        mean_cv=mean(cv),
        var_cv=mean((cv - mean(cv)) ** 2),
        mean_nu=mean(nu),
        mean_l1_error=mean(l1),
    )


@settings(max_examples=25)
@given(probability_vectors(min_size=2, max_size=3), st.integers(3, 7), st.data(), learners(3, allow_ml=False))
def test_count_enumeration_equals_sequence_enumeration(p, n, data, learner):
    k = data.draw(st.integers(1, n - 1))
    if np.ndim(learner.prior):
        learner = zt.DirichletLearner(np.asarray(learner.prior)[: p.size])
    got = zt.moments(p, n, k, learner)
    want = brute_force(p, n, k, learner)
    for name, value in want.items():
        assert getattr(got, name) == pytest.approx(value, rel=1e-9, abs=1e-12), name
    values, probs = got.zeta_hat_dist
    assert probs.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.dot(values, probs) == pytest.approx(got.mean_zeta_hat, rel=1e-9, abs=1e-12)


def test_generic_learner_gives_the_same_moments():
    p = [0.2, 0.3, 0.5]
    a = zt.moments(p, 20, 5, zt.DirichletLearner(0.7))
    b = zt.moments(p, 20, 5, PredictOnly(0.7))
    for name in ("mean_zeta_hat", "var_zeta_hat", "mean_nu", "var_cv", "mean_l1_error"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-10)


@pytest.mark.parametrize("p, prior", [([0.1, 0.2, 0.3, 0.4], 0.5), ([0.7, 0.3, 0.0], 1.0), ([0.5, 0.5], 0.0)])
def test_exact_agrees_with_monte_carlo(p, prior):
    rng = np.random.default_rng(12345)
    n, k, R = 25, 5, 200_000
    learner = zt.DirichletLearner(prior)
    ex = zt.moments(p, n, k, learner)
    head = rng.multinomial(n - k, p, size=R)
    tail = rng.multinomial(k, p, size=R)
    z = zt.zeta_hat(head, tail, learner)
    nu = zt.cv_variance(head + tail, learner)
    if not np.all(np.isfinite(z)):  # maximum likelihood: infinities with positive probability
        assert not np.isfinite(ex.mean_zeta_hat) or not np.isfinite(ex.var_zeta_hat)
        return
    se = z.std(ddof=1) / np.sqrt(R)
    assert abs(z.mean() - ex.mean_zeta_hat) < 4.5 * se
    se_nu = nu.std(ddof=1) / np.sqrt(R)
    assert abs(nu.mean() - ex.mean_nu) < 4.5 * se_nu
    # variance: normal-theory se of the sample variance, inflated by kurtosis
    m4 = np.mean((z - z.mean()) ** 4)
    se_var = np.sqrt((m4 - z.var() ** 2) / R)
    assert abs(z.var(ddof=1) - ex.var_zeta_hat) < 4.5 * se_var


@pytest.mark.parametrize(
    "p, prior, k",
    [
        ([0.5, 0.5], 1.0, 3),
        ([0.2, 0.8], 0.5, 5),
        ([0.6, 0.3, 0.1], 1.0, 4),
        ([0.5, 0.5, 0.0], 2.0, 3),  # a zero: the prior off the support enters C1
        ([0.3, 0.3, 0.4], [0.2, 1.0, 3.0], 2),  # a vector prior
    ],
)
def test_n2_mean_zeta_hat_approaches_k_c1(p, prior, k):
    learner = zt.DirichletLearner(prior)
    limit = zt.zeta_hat_limit(p, k, prior)
    ns = [40, 80, 160, 320] if len(p) == 2 else [30, 60, 120]
    errors = [abs(n * n * zt.moments(p, n, k, learner, distributions=False).mean_zeta_hat - limit) for n in ns]
    # the deviation shrinks like 1/n: each doubling of n at least cuts it by a third ...
    assert all(e2 < 0.67 * e1 for e1, e2 in itertools.pairwise(errors)), errors
    # ... and n * deviation stays bounded (a 1/n correction, not a wrong constant)
    assert errors[-1] * ns[-1] < 3 * errors[0] * ns[0]


def test_the_wrong_constant_is_caught():
    """The asymptotic test bites: with C1 off by the prior term it fails."""
    p, prior, k = [0.5, 0.5, 0.0], 2.0, 3
    learner = zt.DirichletLearner(prior)
    wrong = k * 0.5 * (2 - 1)  # forgets a (S - S+)
    ns = [30, 60, 120]
    errors = [abs(n * n * zt.moments(p, n, k, learner, distributions=False).mean_zeta_hat - wrong) for n in ns]
    assert not all(e2 < 0.67 * e1 for e1, e2 in itertools.pairwise(errors))


def test_nu_tends_to_varentropy():
    p = [0.1, 0.2, 0.7]
    learner = zt.DirichletLearner(1.0)
    ve = zt.varentropy(p)
    gaps = [abs(zt.moments(p, n, 5, learner, distributions=False).mean_nu - ve) for n in (20, 40, 80)]
    assert gaps[2] < gaps[1] < gaps[0] and gaps[2] < 0.1 * ve


def test_mean_cv_first_order():
    p, prior = [0.25, 0.25, 0.5], 1.0
    m = zt.moments(p, 120, 5, zt.DirichletLearner(prior), distributions=False)
    pred = zt.predicted_mean_cv(p, 120, prior)
    assert abs(m.mean_cv - pred) < 0.05 * zt.c1(p, prior) / 120


def test_compositions():
    c = zt.exact.compositions(4, 3)
    assert c.shape == (15, 3) and np.all(c.sum(1) == 4) and len({tuple(r) for r in c}) == 15
    assert zt.exact.compositions(0, 3).tolist() == [[0, 0, 0]]


def test_infinite_moments_are_reported_as_inf():
    m = zt.moments([0.5, 0.5], 6, 2, zt.DirichletLearner(0.0))
    assert np.isposinf(m.var_cv) and np.isposinf(m.mean_cv)
    assert np.isnan(m.mean_zeta_hat)  # inf - inf occurs with positive probability


def test_degenerate_p():
    m = zt.moments([0.0, 1.0, 0.0], 12, 3, zt.DirichletLearner(0.5))
    assert m.enumeration_size == 1 and m.var_zeta_hat == 0
    assert m.mean_zeta_hat == pytest.approx(zt.predicted_mean_zeta_hat([0, 1, 0], 12, 3, 0.5), rel=0.01)
