"""The fast leave-one-out kernels of the reference learners (tabulated Poisson, counted categorical,
explicit-inverse least squares, the fused least-squares kernel) against a private copy of the straightforward implementations they
replaced: the same leave-one-out log-densities, CV, nu and zeta_hat."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import gammaln

import zeta_theory.families as fam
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
    # the estimates from the label counts (loo_estimates): the same up to rounding (nu exactly 0, not
    # 1e-32, where every label of a dataset is one category)
    _same_estimates(x, learner, lambda d: _ref_categorical(d, S, prior), atol=1e-12)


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


# ------------------------------------------------ the fused least-squares kernel (compiled with numba)
def _ref_estimates(z: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(CV(D^{-k}), CV(D), nu(D)) from the reference leave-one-out losses."""
    n = z.shape[1]
    cv, nu = cv_and_nu_from_losses(-_ref_regression(z))
    cv_head, _ = cv_and_nu_from_losses(-_ref_regression(z[:, : n - k]), want_nu=False)
    return cv_head, cv, nu


def _refit_extended(z: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(CV(D^{-k}), CV(D), nu(D)) by refitting without each observation, in long double: the normal
    equations solved by Cramer's rule, the loss the normal log-density of the held-out residual."""
    zl = z.astype(np.longdouble)
    log2pi = np.log(np.longdouble(2.0) * np.pi)

    def losses(zz: np.ndarray) -> np.ndarray:
        N, n, _ = zz.shape
        out = np.empty((N, n), dtype=np.longdouble)
        for d in range(N):
            for i in range(n):
                keep = np.arange(n) != i
                X, y = zz[d, keep, :2], zz[d, keep, 2]
                A, b = X.T @ X, X.T @ y
                det = A[0, 0] * A[1, 1] - A[0, 1] ** 2
                coef = np.array([A[1, 1] * b[0] - A[0, 1] * b[1], A[0, 0] * b[1] - A[0, 1] * b[0]]) / det
                r = y - X @ coef
                var = (r @ r) / (n - 1)
                ri = zz[d, i, 2] - zz[d, i, :2] @ coef
                out[d, i] = 0.5 * (ri * ri / var + np.log(var) + log2pi)
        return out

    full, head = losses(zl), losses(zl[:, : z.shape[1] - k])
    cv = full.mean(axis=1)
    nu = ((full - cv[:, None]) ** 2).mean(axis=1)
    return head.mean(axis=1).astype(np.float64), cv.astype(np.float64), nu.astype(np.float64)


def _same_fused(got, ref, rtol: float = 1e-12) -> None:
    """Within ``rtol`` relative, and ``rtol`` of the largest value where a CV is near 0 (a mean of
    losses of both signs: its rounding is that of the losses, not of the mean)."""
    for new, old in zip(got, ref):
        fin = np.asarray(old)[np.isfinite(old)]
        scale = max(1.0, float(np.max(np.abs(fin)))) if fin.size else 1.0
        _same(np.asarray(new), old, rtol=rtol, atol=rtol * scale)


@settings(max_examples=30, deadline=None)
@given(
    coef=st.sampled_from([(1.0, -0.5), (0.3, 2.0), (0.0, 0.0)]),
    intercept=st.booleans(),
    noise=st.sampled_from(["gaussian", "laplace"]),
    scale=st.sampled_from([0.1, 1.0, 50.0]),
    n=st.integers(8, 24),
    k=st.integers(1, 2),
    seed=st.integers(0, 2**31),
)
def test_fused_kernel_equals_the_reference(coef, intercept, noise, scale, n, k, seed):
    """The fused kernel's own source, run as plain python on a few datasets (cheap: nothing compiled),
    against the reference implementation and against refitting in extended precision: CV of the
    head and of D, nu, to 1e-12 relative. (On ill-conditioned data, noise 1e-3 of the signal and
    n = 6, both this kernel and the former one are 1e-11 off the extended-precision values.)"""
    z = RegressionLaw(coef, noise=noise, scale=scale, intercept=intercept).sample(np.random.default_rng(seed), (3, n))
    got = fam._fused(z, k, (fam._ls2_terms, fam._fused_finish))
    _same_fused(got, _ref_estimates(z, k))
    _same_fused(got, _refit_extended(z, k))


def test_fused_kernel_degenerate_fits_are_nan_as_the_former_kernel():
    """A perfect fit (y = 0: every residual and RSS exactly 0) and collinear features (a singular
    Gram matrix): NaN where the former kernel (loo_logpdf's explicit inverses) gives NaN."""

    class Former(LinearGaussianLearner):
        loo_estimates = None

    rng = np.random.default_rng(5)
    z = RegressionLaw().sample(rng, (4, 8))
    z[0, :, 2] = 0.0
    z[1, :, 1] = z[1, :, 0]
    got = fam._fused(z, 1, (fam._ls2_terms, fam._fused_finish))
    with np.errstate(all="ignore"):
        _, nu, cv, cv_head = likelihood_estimates(z, Former(), 1)
    assert np.isnan(got[1][0]) and np.isnan(got[2][0]) and np.isnan(cv[0]) and np.isnan(nu[0])
    for new, old in zip(got, (cv_head, cv, nu)):
        np.testing.assert_allclose(new[2:], old[2:], rtol=1e-12)
        assert np.array_equal(np.isfinite(new), np.isfinite(old))


def test_fused_kernel_saboteur_is_caught():
    """A kernel that forgets to leave the observation out (in-sample residuals) differs."""
    z = RegressionLaw().sample(np.random.default_rng(2), (5, 12))

    def in_sample_terms(zb, k, W, T, *scratch):
        fam._ls2_terms(zb, k, W, T, *scratch)
        T *= 0.9  # t_i scaled: as if the residual were not inflated by 1 / (1 - h_ii)

    got = fam._fused(z, 1, (in_sample_terms, fam._fused_finish))
    with pytest.raises(AssertionError):
        _same_fused(got, _ref_estimates(z, 1))


def test_fused_path_applies_only_where_it_may(monkeypatch):
    """Small inputs, ridge, other p, and a missing numba take the loo_logpdf path (None)."""
    learner = LinearGaussianLearner()
    small = RegressionLaw().sample(np.random.default_rng(0), (10, 20))
    assert learner.loo_estimates(small, 1) is None
    big = np.zeros((fam._COMPILED_MIN_OBS // 10 + 1, 10, 3))
    assert LinearGaussianLearner(ridge=1.0).loo_estimates(big, 1) is None
    assert learner.loo_estimates(np.zeros((big.shape[0], 10, 4)), 1) is None
    assert learner.loo_estimates(big, 7) is None  # a head of 3 < p + 2
    monkeypatch.setattr(fam, "_COMPILED", {"unavailable": "numba is not installed"})
    assert learner.loo_estimates(big, 1) is None
    assert fam._compiled_kernels() is None


@pytest.mark.full
@settings(max_examples=6, deadline=None)
@given(
    noise=st.sampled_from(["gaussian", "laplace"]),
    intercept=st.booleans(),
    n=st.sampled_from([13, 30, 50]),
    k=st.integers(1, 3),
    seed=st.integers(0, 2**31),
)
def test_compiled_fused_kernel_equals_the_reference(noise, intercept, n, k, seed):
    """The compiled kernel, through likelihood_estimates (enough observations to take it), against the
    reference: CV, CV of the head, nu to 1e-12 relative, zeta_hat to 1e-12 of the CV's scale."""
    pytest.importorskip("numba")
    N = fam._COMPILED_MIN_OBS // n + 3
    z = RegressionLaw(noise=noise, intercept=intercept).sample(np.random.default_rng(seed), (N, n))
    learner = LinearGaussianLearner()
    assert learner.loo_estimates(z, k) is not None
    zh, nu, cv, cv_head = likelihood_estimates(z, learner, k)
    ref_head, ref_cv, ref_nu = _ref_estimates(z, k)
    _same_fused((cv_head, cv, nu), (ref_head, ref_cv, ref_nu))
    np.testing.assert_allclose(zh, ref_head - ref_cv, rtol=0.0, atol=1e-12 * np.max(np.abs(ref_cv)))


# ------------------------------------------------ the fused normal kernel (mean and variance)
class _FormerGaussian(GaussianLearner):
    loo_estimates = None  # the loo_logpdf path: the former kernel


def _gauss_extended(x: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(CV(D^{-k}), CV(D), nu(D)) by refitting the normal model without each observation, in long double."""
    xl = x.astype(np.longdouble)
    log2pi = np.log(np.longdouble(2.0) * np.pi)

    def losses(xx: np.ndarray) -> np.ndarray:
        n = xx.shape[1]
        out = np.empty(xx.shape, dtype=np.longdouble)
        for i in range(n):
            rest = np.delete(xx, i, axis=1)
            mu = rest.mean(axis=1)
            var = ((rest - mu[:, None]) ** 2).mean(axis=1)
            out[:, i] = 0.5 * ((xx[:, i] - mu) ** 2 / var + np.log(var) + log2pi)
        return out

    full, head = losses(xl), losses(xl[:, : x.shape[1] - k])
    cv = full.mean(axis=1)
    nu = ((full - cv[:, None]) ** 2).mean(axis=1)
    return head.mean(axis=1).astype(np.float64), cv.astype(np.float64), nu.astype(np.float64)


@settings(max_examples=30, deadline=None)
@given(
    law=st.sampled_from([GaussianLaw(0.0, 1.0), GaussianLaw(5.0, 2.0), LaplaceLaw(-2.0, 3.0)]),
    n=st.integers(8, 30),
    k=st.integers(1, 2),
    seed=st.integers(0, 2**31),
)
def test_fused_gaussian_kernel_equals_the_former_kernel(law, n, k, seed):
    """The normal kernel's own source as plain python (cheap) against the former kernel and an
    extended-precision refit: CV of the head and of D, nu, to 1e-12 relative. (For n of 3 to 5 the
    downdated sum of squares ``ss - c d_i^2`` cancels: both kernels are some 1e-11 apart there.)"""
    x = law.sample(np.random.default_rng(seed), (4, n))
    got = fam._fused(x, k, (fam._gauss_terms, fam._fused_finish))
    _, nu, cv, cv_head = likelihood_estimates(x, _FormerGaussian(), k)
    _same_fused(got, (cv_head, cv, nu))
    _same_fused(got, _gauss_extended(x, k))


def _worst(got, truth) -> float:
    return max(float(np.max(np.abs(g / t - 1.0))) for g, t in zip(got, truth))


def test_fused_kernels_ill_conditioned_as_accurate_as_the_former():
    """Where float64 itself loses digits (a mean 500 standard deviations from 0 with n = 8; least
    squares with noise 1e-3 of the signal and n = 6), both kernels are some 1e-11 off the
    extended-precision values: the fused kernels no further off than the former ones."""
    rng = np.random.default_rng(11)
    x = GaussianLaw(5.0, 0.01).sample(rng, (40, 8))
    new = fam._fused(x, 2, (fam._gauss_terms, fam._fused_finish))
    _, nu, cv, cv_head = likelihood_estimates(x, _FormerGaussian(), 2)
    truth = _gauss_extended(x, 2)
    assert _worst(new, truth) <= 1.5 * _worst((cv_head, cv, nu), truth) + 1e-13

    class Former(LinearGaussianLearner):
        loo_estimates = None

    z = RegressionLaw(scale=1e-3).sample(rng, (40, 6))
    new = fam._fused(z, 1, (fam._ls2_terms, fam._fused_finish))
    _, nu, cv, cv_head = likelihood_estimates(z, Former(), 1)
    truth = _refit_extended(z, 1)
    assert _worst(new, truth) <= 1.5 * _worst((cv_head, cv, nu), truth) + 1e-13


def test_fused_gaussian_applies_only_to_maximum_likelihood():
    big = np.zeros((fam._COMPILED_MIN_OBS // 10 + 1, 10))
    assert GaussianLearner(variance=1.0).loo_estimates(big, 1) is None
    assert GaussianLearner(prior=(0.0, 1.0, 1.0, 1.0)).loo_estimates(big, 1) is None
    assert GaussianLearner().loo_estimates(big[:10], 1) is None


@pytest.mark.full
@settings(max_examples=6, deadline=None)
@given(n=st.sampled_from([10, 20, 50]), k=st.integers(1, 2), seed=st.integers(0, 2**31))
def test_compiled_fused_gaussian_kernel_equals_the_former_kernel(n, k, seed):
    pytest.importorskip("numba")
    x = LaplaceLaw().sample(np.random.default_rng(seed), (fam._COMPILED_MIN_OBS // n + 3, n))
    assert GaussianLearner().loo_estimates(x, k) is not None
    got = likelihood_estimates(x, GaussianLearner(), k)
    ref = likelihood_estimates(x, _FormerGaussian(), k)
    _same_fused(got[1:], ref[1:])
    np.testing.assert_allclose(got[0], ref[0], rtol=0.0, atol=1e-12 * np.max(np.abs(ref[2])))


def test_count_path_still_validates_labels():
    """Labels out of range or not whole: the count path declines, loo_logpdf's path raises."""
    for bad in ([[0.0, 3.0, 1.0, 2.0]], [[0.0, 0.5, 1.0, 2.0]], [[0.0, -1.0, 1.0, 2.0]]):
        assert CategoricalLearner(3).loo_estimates(np.asarray(bad), 1) is None
        with pytest.raises(ValueError, match="category labels"):
            likelihood_estimates(np.asarray(bad), CategoricalLearner(3), 1)


def test_subclasses_take_their_own_loo_logpdf():
    """A subclass may change loo_logpdf (a saboteur does): the fused kernels are their class's only."""

    class Sub(GaussianLearner):
        def loo_logpdf(self, data):
            return self.logpdf(self.fit(data), data)  # in-sample

    class SubLS(LinearGaussianLearner):
        pass

    class SubCat(CategoricalLearner):
        pass

    x = np.zeros((fam._COMPILED_MIN_OBS // 10 + 1, 10))
    assert Sub().loo_estimates(x, 1) is None
    assert SubLS().loo_estimates(np.zeros(x.shape + (3,)), 1) is None
    assert SubCat(3).loo_estimates(x, 1) is None
    data = GaussianLaw().sample(np.random.default_rng(0), (50, 8))
    cv = likelihood_estimates(data, Sub(), 1)[2]
    np.testing.assert_allclose(cv, -Sub().loo_logpdf(data).mean(axis=1), rtol=1e-12)
