"""Bad input raises ValueError/TypeError naming the argument, its value and what is allowed."""

import numpy as np
import pytest

import zeta_theory as zt

L = zt.DirichletLearner(1.0)


@pytest.mark.parametrize(
    "counts, exc, words",
    [
        ([1, -1, 2], ValueError, "counts=.*non-negative"),
        ([1, 0.5, 2], ValueError, "counts=.*whole numbers"),
        ([1, np.nan, 2], ValueError, "counts=.*finite"),
        ([1, np.inf, 2], ValueError, "counts=.*finite"),
        (["a", "b"], TypeError, "counts=.*real numbers"),
        ([True, False], TypeError, "counts=.*real numbers"),
        ([0, 0, 0], ValueError, "counts=.*at least one sample"),
        (3, ValueError, "counts=.*dimension"),
    ],
)
def test_bad_counts(counts, exc, words):
    with pytest.raises(exc, match=words):
        zt.cv_loss(counts, L)


@pytest.mark.parametrize(
    "prior, words",
    [
        (-0.1, r"prior=-0.1 must be finite and >= 0"),
        ([1.0, -1.0], "prior=.*>= 0"),
        (np.nan, "prior=.*finite"),
        ([[1.0]], "prior=.*scalar or a 1-D"),
    ],
)
def test_bad_prior(prior, words):
    with pytest.raises(ValueError, match=words):
        zt.DirichletLearner(prior)


def test_prior_of_wrong_length():
    with pytest.raises(ValueError, match=r"prior=.*length 2.*S=3"):
        zt.cv_loss([1, 2, 3], zt.DirichletLearner([1.0, 2.0]))


def test_head_tail_shapes_and_empty_head():
    with pytest.raises(ValueError, match=r"head.shape=\(3,\).*tail.shape=\(2,\)"):
        zt.zeta_hat([1, 2, 3], [1, 2], L)
    with pytest.raises(ValueError, match=r"head=.*n > k"):
        zt.zeta_hat([0, 0, 0], [1, 2, 3], L)
    with pytest.raises(ValueError, match=r"tail=.*non-negative"):
        zt.zeta_hat([1, 0, 0], [1, -2, 3], L)


def test_zeta_arguments():
    with pytest.raises(ValueError, match=r"alpha=-1.0 must be in \[0.0, inf\]"):
        zt.zeta([1, 1], [1, 0], L, -1.0)
    with pytest.raises(ValueError, match=r"margin='sqrt2' must be one of 'paper', 'eq12'"):
        zt.zeta([1, 1], [1, 0], L, 1.0, margin="sqrt2")
    with pytest.raises(TypeError, match=r"learner=.*predict"):
        zt.cv_loss([1, 2], object())


def test_split_sequence_arguments():
    with pytest.raises(ValueError, match=r"k=3 must be < n=3"):
        zt.split_sequence([0, 1, 1], 3, 2)
    with pytest.raises(ValueError, match=r"k=0 must be >= 1"):
        zt.split_sequence([0, 1, 1], 0, 2)
    with pytest.raises(ValueError, match=r"successors in 0..1"):
        zt.split_sequence([0, 1, 2], 1, 2)
    with pytest.raises(TypeError, match=r"seq=.*integer"):
        zt.split_sequence([0.5, 1.0], 1, 2)


@pytest.mark.parametrize(
    "p, words",
    [
        ([0.5, 0.6], "p=.*simplex: sums to 1.1"),
        ([1.5, -0.5], "p=.*simplex"),
        ([[0.5, 0.5]], "p=.*1-D"),
    ],
)
def test_p_off_the_simplex(p, words):
    with pytest.raises(ValueError, match=words):
        zt.moments(p, 10, 2, L)


def test_moments_arguments():
    with pytest.raises(ValueError, match=r"k=10 must be < n=10"):
        zt.moments([0.5, 0.5], 10, 10, L)
    with pytest.raises(TypeError, match=r"n=2.5 must be an integer"):
        zt.moments([0.5, 0.5], 2.5, 1, L)
    with pytest.raises(
        ValueError, match=r"enumeration size 6,700,424,722,992 .*S\+=6, n=200, k=10.*max_size=50,000,000"
    ):
        zt.moments(np.full(6, 1 / 6), 200, 10, L)
