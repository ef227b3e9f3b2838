"""The tabulated estimator kernel against the direct evaluation it replaced (a private copy below).

The kernel (``zeta_theory.estimators._loo_terms``) is used for arrays of at least
``_TABLE_MIN_SIZE`` counts; the fixture lowers that bound to 0 and the block to a few rows, so that
small hypothesis examples go through the tabulated path, block boundaries included.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import zeta_theory as zt
import zeta_theory.estimators as est

RTOL = 1e-12


# -- the kernel as it was before tabulation (reference; not part of the package) -------------------
def _ref_cv_nu(counts, prior):
    """CV and nu of the Dirichlet learner, the direct evaluation: a masked log per call."""
    counts = np.asarray(counts, dtype=np.float64)
    S = counts.shape[-1]
    p = np.asarray(prior, dtype=np.float64)
    a = np.full(S, float(p)) if p.ndim == 0 else p
    A = a.sum()
    n = counts @ np.ones(S)
    shift = (p - 1.0) if p.ndim == 0 else (a - 1.0)
    log_num = np.zeros(counts.shape)
    with np.errstate(invalid="ignore", divide="ignore"):
        np.log(counts + shift, out=log_num, where=counts > 0)
        log_den = np.log(n - 1.0 + A)
        mean_log = np.einsum("...j,...j->...", counts, log_num) / n
        infinite = np.isneginf(mean_log)
        cv = log_den - mean_log
        dev = log_num - mean_log[..., None]
        dev *= dev
        nu = np.einsum("...j,...j->...", counts, dev) / n
    cv = np.where(infinite, np.inf, cv)
    nu = np.where(infinite, np.inf, nu)
    return cv, nu


def _ref_zeta_hat(head, tail, prior):
    cv_h, _ = _ref_cv_nu(head, prior)
    cv, nu = _ref_cv_nu(np.asarray(head) + np.asarray(tail), prior)
    with np.errstate(invalid="ignore"):
        return cv_h - cv, nu, np.abs(cv_h) + np.abs(cv)


# -----------------------------------------------------------------------------------------------
@pytest.fixture
def tabulate_small(monkeypatch):  # the same bounds for every example (nothing else to reset)
    monkeypatch.setattr(est, "_TABLE_MIN_SIZE", 0)
    monkeypatch.setattr(est, "_BLOCK_ROWS", 3)
    monkeypatch.setattr(est, "_TABLE_MAX_RATIO", 1e9)


def agree(new, ref, scale=None):
    """Equal infinities and NaNs; finite values within ``RTOL`` of ``scale`` (default: the value)."""
    new, ref = np.asarray(new, float), np.asarray(ref, float)
    assert new.shape == ref.shape
    assert np.array_equal(np.isnan(new), np.isnan(ref))
    assert np.array_equal(np.isinf(new), np.isinf(ref))
    inf = np.isinf(ref)
    assert np.array_equal(new[inf], ref[inf])
    fin = np.isfinite(ref)
    s = np.abs(ref) if scale is None else np.maximum(np.abs(ref), scale)
    assert np.all(np.abs(new[fin] - ref[fin]) <= RTOL * s[fin]), np.max(np.abs(new[fin] - ref[fin]))


priors = st.one_of(
    st.sampled_from([0.0, 1.0, 2.0, 0.5, 1e-3, 1e6, 1e12]),
    st.floats(0.0, 50.0),
    st.integers(0, 10).map(float),
)


@st.composite
def datasets(draw):
    """``(head, tail, prior)``: random counts with zero counts, heads of one sample (n = k + 1),
    integer or float dtype, a scalar or per-successor prior."""
    S = draw(st.integers(1, 9))  # S <= 7: the direct evaluation's order of sums; 8, 9: rounding only
    rows = draw(st.integers(1, 12))
    k = draw(st.integers(1, 8))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    head_n = draw(st.sampled_from([1, 2, 5, 40, 300]))
    p = rng.dirichlet(np.full(S, draw(st.sampled_from([0.1, 1.0, 10.0]))))
    head = rng.multinomial(head_n, p, size=rows)
    tail = rng.multinomial(k, p, size=rows)
    if draw(st.booleans()):  # the tail on one successor only, the head elsewhere: many zeros
        tail = np.zeros_like(tail)
        tail[:, -1] = k
    if draw(st.booleans()):
        prior = draw(priors)
    else:
        prior = np.array(draw(st.lists(priors, min_size=S, max_size=S)))
    if draw(st.booleans()):
        head, tail = head.astype(float), tail.astype(float)
    return head, tail, prior


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(datasets())
def test_kernel_equals_direct_evaluation(tabulate_small, data):
    head, tail, prior = data
    learner = zt.DirichletLearner(prior)
    zh_ref, nu_ref, scale = _ref_zeta_hat(head, tail, prior)
    full = head + tail
    assert est._loo_terms(learner, full, None, True) is not None  # the table takes them
    cv_ref, _ = _ref_cv_nu(full, prior)
    with np.errstate(invalid="ignore"):
        zh = zt.zeta_hat(head, tail, learner)
        z_est, nu_est = zt.PaperEstimator(learner).estimate(head, tail)
        cv, nu = zt.cv_and_variance(full, learner)
        for alpha, margin in ((0.0, "paper"), (1.5, "paper"), (2.0, "eq12")):
            zeta = zt.zeta(head, tail, learner, alpha, margin)
            zeta_ref = est.add_margin(zh_ref, nu_ref, alpha, est.MARGINS[margin])
            agree(zeta, zeta_ref, scale + alpha * np.sqrt(np.abs(nu_ref) * est.MARGINS[margin]))
    agree(zh, zh_ref, scale)
    agree(z_est, zh_ref, scale)
    agree(nu_est, nu_ref)
    agree(nu, nu_ref)
    agree(zt.cv_variance(full, learner), nu_ref)
    agree(cv, cv_ref)
    agree(zt.cv_loss(full, learner), cv_ref)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(datasets())
def test_internal_callers_equal_direct_evaluation(tabulate_small, data):
    """``_cv_nu_unchecked`` (the tracker's, the exact enumeration's, the example estimators'
    entry) on float counts, rows with n = 0 included (NaN there)."""
    head, tail, prior = data
    learner = zt.DirichletLearner(prior)
    counts = np.concatenate([head + tail, np.zeros((1, head.shape[1]))]).astype(float)
    cv_ref, nu_ref = _ref_cv_nu(counts, prior)
    cv_ref[-1] = nu_ref[-1] = np.nan
    cv, nu = est._cv_nu_unchecked(counts, learner)
    agree(cv, cv_ref)
    agree(nu, nu_ref)
    agree(est._cv_nu_unchecked(counts, learner, False)[0], cv_ref)


def test_large_batch_uses_the_table_and_agrees():
    """At the default bounds, 10^4 datasets go through the table (and several blocks)."""
    rng = np.random.default_rng(3)
    p = rng.dirichlet(np.ones(5))
    head, tail = rng.multinomial(40, p, size=20_000), rng.multinomial(10, p, size=20_000)
    assert est._fast_counts(head, zt.DirichletLearner(1.0)) is head
    for prior in (1.0, 0.0, 0.25, np.array([0.1, 1.0, 2.0, 3.0, 4.5])):
        zh_ref, nu_ref, scale = _ref_zeta_hat(head, tail, prior)
        with np.errstate(invalid="ignore"):
            zh, nu = zt.PaperEstimator(zt.DirichletLearner(prior)).estimate(head, tail)
        agree(zh, zh_ref, scale)
        agree(nu, nu_ref)


def test_large_counts_fall_back_to_the_direct_evaluation(monkeypatch):
    monkeypatch.setattr(est, "_TABLE_MIN_SIZE", 0)
    head = np.array([[10**9, 3], [2, 0]])
    tail = np.array([[1, 0], [0, 1]])
    assert est._loo_terms(zt.DirichletLearner(1.0), head, tail, True) is None
    zh_ref, nu_ref, scale = _ref_zeta_hat(head, tail, 1.0)
    zh, nu = zt.PaperEstimator(zt.DirichletLearner(1.0)).estimate(head, tail)
    agree(zh, zh_ref, scale)
    agree(nu, nu_ref)


@pytest.mark.parametrize("dtype", [np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32])
def test_the_kernel_checks_the_counts(dtype):
    """Integer counts go to the kernel unchecked; it checks them block by block (a negative count
    is a huge one as unsigned) and leaves those it does not take to the validation, which raises."""
    learner = zt.DirichletLearner(1.0)
    x = np.ones((3 * est._BLOCK_ROWS, 2), dtype=dtype)
    x[5, 1] = 7
    x[-1, 0] = 9  # the table grows in the last block
    assert est._fast_counts(x, learner) is x
    cv, nu = est._loo_terms(learner, x, None, True)
    agree(cv, _ref_cv_nu(x, 1.0)[0])
    agree(nu, _ref_cv_nu(x, 1.0)[1])
    if np.issubdtype(dtype, np.signedinteger):
        x[-1, 0] = -1
        assert est._loo_terms(learner, x, None, False) is None
        for call in (
            lambda: zt.zeta_hat(x, np.ones_like(x), learner),
            lambda: zt.cv_loss(x, learner),
            lambda: zt.PaperEstimator(learner).estimate(x, np.ones_like(x)),
        ):
            with pytest.raises(ValueError, match=r"(head|counts)=.*must be non-negative"):
                call()
        with pytest.raises(ValueError, match=r"tail=.*must be non-negative"):
            zt.zeta(np.ones_like(x), x, learner, 1.0)
    assert est._fast_counts(x.astype(np.uint64), learner) is None  # not viewed: left to check_counts


def test_same_errors_on_the_fast_path(tabulate_small):
    learner = zt.DirichletLearner(1.0)
    with pytest.raises(ValueError, match=r"head=.*must hold at least one sample"):
        zt.zeta_hat(np.array([[1, 0], [0, 0]]), np.array([[1, 0], [1, 0]]), learner)
    with pytest.raises(ValueError, match=r"head=.*must hold at least one sample"):  # in a later block
        zt.zeta_hat(np.array([[1, 0], [2, 0], [1, 1], [0, 0]]), np.ones((4, 2), int), learner)
    with pytest.raises(ValueError, match=r"must be non-negative"):  # both faults: as the direct path
        zt.zeta_hat(np.array([[0, 0], [2, 0], [1, 1], [1, -1]]), np.ones((4, 2), int), learner)
    with pytest.raises(ValueError, match="must be non-negative"):
        zt.zeta_hat(np.array([[1, -1]]), np.array([[1, 0]]), learner)
    with pytest.raises(ValueError, match="same shape"):
        zt.zeta_hat(np.array([[1, 1]]), np.array([[1, 0, 0]]), learner)
    with pytest.raises(ValueError, match="length 3"):
        zt.zeta_hat(np.array([[1, 1]]), np.array([[1, 0]]), zt.DirichletLearner(np.ones(3)))
    # both faults: the empty head first, as the direct path reports it
    with pytest.raises(ValueError, match=r"head=.*must hold at least one sample"):
        zt.zeta_hat(np.array([[0, 0]]), np.array([[1, 0]]), zt.DirichletLearner(np.ones(3)))
    with pytest.raises(ValueError, match=r"counts=.*at least one sample"):
        zt.cv_variance(np.array([[0, 0], [1, 1]]), learner)


def test_a_wrong_table_is_caught(tabulate_small, monkeypatch):
    """Saboteur: a table whose logarithms are shifted by one count fails the comparison."""
    init = est._LooTable.__init__

    def off_by_one(self, learner, n_successors, c_max):
        init(self, learner, n_successors, c_max + 1)
        self.log_num = self.log_num[1:]
        self.c_log_num = self.c_log_num[1:]

    monkeypatch.setattr(est._LooTable, "__init__", off_by_one)
    head, tail = np.array([[3, 1, 0], [5, 2, 2]]), np.array([[1, 0, 1], [0, 0, 1]])
    zh_ref, _, scale = _ref_zeta_hat(head, tail, 1.0)
    with pytest.raises(AssertionError):
        agree(zt.zeta_hat(head, tail, zt.DirichletLearner(1.0)), zh_ref, scale)
