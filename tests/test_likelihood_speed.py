"""The fast leave-one-out kernels of the reference learners (tabulated Poisson, counted categorical,
explicit-inverse least squares) against a private copy of the straightforward implementations they
replaced: the same leave-one-out log-densities, CV, nu and zeta_hat."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import gammaln

from zeta_theory import (
    CategoricalLaw,
    CategoricalLearner,
    DirichletLearner,
    LinearGaussianLearner,
    PoissonLaw,
    PoissonLearner,
    RegressionLaw,
)
from zeta_theory.likelihood import cv_and_nu_from_losses, likelihood_estimates

_LOG_2PI = np.log(2 * np.pi)


# ------------------------------------------------ the reference implementations (private copy)
def _ref_poisson(x: np.ndarray, prior) -> np.ndarray:
    a, b = prior if prior is not None else (0.0, 0.0)
    n = x.shape[-1]
    total = x @ np.ones(n)
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = (total[..., None] - x + a) / (n - 1 + b)
    table = gammaln(np.arange(int(x.max()) + 1.0) + 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(x > 0, x * np.log(rate), 0.0)
    out -= rate
    out -= np.take(table, x.astype(np.intp))
    return out


def _ref_categorical(x: np.ndarray, S: int, prior) -> np.ndarray:
    labels = x.astype(np.intp)
    counts = (labels[..., None] == np.arange(S)).sum(axis=-2).astype(np.float64)
    losses = DirichletLearner(prior).loo_losses(counts)
    return -np.take_along_axis(losses, labels, axis=-1)


def _ref_regression(z: np.ndarray) -> np.ndarray:
    X, y = z[..., :-1], z[..., -1]
    n = X.shape[-2]
    XA = X @ np.linalg.inv(np.swapaxes(X, -1, -2) @ X)
    coef = (np.swapaxes(XA, -1, -2) @ y[..., None])[..., 0]
    e = y - (X @ coef[..., None])[..., 0]
    h = (XA * X).sum(axis=-1)
    c = e / (1.0 - h)
    rss_i = (e * e).sum(axis=-1)[..., None] - c * c * (1.0 - h)
    var = np.maximum(rss_i, 0.0) / (n - 1)
    return -0.5 * (c * c / var + np.log(var) + _LOG_2PI)


def _same(new: np.ndarray, ref: np.ndarray, rtol: float = 1e-12, atol: float = 0.0) -> None:
    assert new.shape == ref.shape
    fin = np.isfinite(ref)
    assert np.array_equal(np.isfinite(new), fin)
    assert np.array_equal(new[~fin], ref[~fin], equal_nan=True)
    np.testing.assert_allclose(new[fin], ref[fin], rtol=rtol, atol=atol)


def _same_estimates(data: np.ndarray, learner, ref_loo, atol: float) -> None:
    """zeta_hat, nu, CV through the one code path against the reference losses' (k = 1)."""
    zh, nu, cv, cv_head = likelihood_estimates(data, learner, 1)
    n = data.shape[1]
    rcv, rnu = cv_and_nu_from_losses(-ref_loo(data))
    rcv_head, _ = cv_and_nu_from_losses(-ref_loo(data[:, : n - 1]), want_nu=False)
    _same(cv, rcv, atol=atol)
    _same(cv_head, rcv_head, atol=atol)
    _same(nu, rnu, atol=atol)
    with np.errstate(invalid="ignore"):
        _same(zh, rcv_head - rcv, rtol=0.0, atol=atol * (1.0 + np.nanmax(np.abs(np.where(np.isfinite(rcv), rcv, 0)))))


@settings(max_examples=25, deadline=None)
@given(
    rate=st.sampled_from([0.05, 0.5, 3.0, 20.0]),
    prior=st.sampled_from([None, (1.0, 1.0), (0.5, 2.0)]),
    n=st.integers(3, 40),
    seed=st.integers(0, 2**31),
)
def test_poisson_kernel_equals_the_formula(rate, prior, n, seed):
    x = PoissonLaw(rate).sample(np.random.default_rng(seed), (30, n))
    learner = PoissonLearner(prior)
    np.testing.assert_array_equal(learner.loo_logpdf(x), _ref_poisson(x, prior))
    _same_estimates(x, learner, lambda d: _ref_poisson(d, prior), atol=0.0)


def test_poisson_large_counts_use_the_formula():
    x = np.array([[0.0, 5e4, 3e4, 1.0], [2.0, 0.0, 7.0, 1e5]])
    np.testing.assert_array_equal(PoissonLearner().loo_logpdf(x), _ref_poisson(x, None))


@settings(max_examples=25, deadline=None)
@given(
    S=st.integers(2, 12),
    prior=st.sampled_from([0.0, 0.5, 1.0]),
    n=st.integers(3, 70),
    seed=st.integers(0, 2**31),
)
def test_categorical_kernel_equals_the_formula(S, prior, n, seed):
    p = np.random.default_rng(seed).dirichlet(np.ones(S))
    x = CategoricalLaw(p / p.sum()).sample(np.random.default_rng(seed + 1), (30, n))
    learner = CategoricalLearner(S, prior)
    _same(learner.loo_logpdf(x), _ref_categorical(x, S, prior), rtol=0.0)
    _same_estimates(x, learner, lambda d: _ref_categorical(d, S, prior), atol=0.0)


def test_categorical_vector_prior_and_leading_axes():
    x = CategoricalLaw((0.5, 0.3, 0.2)).sample(np.random.default_rng(3), (2, 4, 9))
    learner = CategoricalLearner(3, DirichletLearner([0.5, 1.0, 2.0]))
    _same(learner.loo_logpdf(x), _ref_categorical(x, 3, [0.5, 1.0, 2.0]), rtol=0.0)


@settings(max_examples=25, deadline=None)
@given(
    coef=st.sampled_from([(1.0,), (1.0, -0.5), (0.3, 2.0, -1.0)]),
    intercept=st.booleans(),
    noise=st.sampled_from(["gaussian", "laplace"]),
    n=st.integers(20, 60),
    seed=st.integers(0, 2**31),
)
def test_regression_kernel_equals_the_formula(coef, intercept, noise, n, seed):
    z = RegressionLaw(coef, noise=noise, intercept=intercept).sample(np.random.default_rng(seed), (30, n))
    learner = LinearGaussianLearner()
    _same(learner.loo_logpdf(z), _ref_regression(z), rtol=1e-12, atol=1e-12)
    _same_estimates(z, learner, _ref_regression, atol=1e-12)


def test_bad_counts_still_raise():
    for learner, bad in [(PoissonLearner(), [[1.0, -1.0, 2.0]]), (CategoricalLearner(3), [[0.0, 3.0, 1.0]])]:
        try:
            learner.loo_logpdf(np.asarray(bad))
        except ValueError as exc:
            assert "data=" in str(exc)
        else:  # pragma: no cover - the failure
            raise AssertionError(f"{learner!r} accepted {bad}")
    try:
        PoissonLearner().loo_logpdf(np.asarray([[1.0, 0.5, 2.0]]))
    except ValueError as exc:
        assert "whole numbers" in str(exc)
    else:  # pragma: no cover
        raise AssertionError("0.5 accepted as a count")
