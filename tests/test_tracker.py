"""The online tracker equals recomputation from scratch."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import zeta_theory as zt
from verify.strategies import learners

NS, NA = 3, 2


def transitions(max_size=60):
    return st.lists(
        st.tuples(st.integers(0, NS - 1), st.integers(0, NA - 1), st.integers(0, NS - 1)), min_size=1, max_size=max_size
    )


def recompute(trs, k, learner, alpha, margin):
    zeta = np.full((NS, NA), np.nan)
    cv = np.full((NS, NA), np.nan)
    for s in range(NS):
        for a in range(NA):
            seq = np.array([sn for (si, ai, sn) in trs if (si, ai) == (s, a)], dtype=np.int64)
            if seq.size >= 1:
                cv[s, a] = zt.cv_loss(np.bincount(seq, minlength=NS), learner)
            if seq.size > k:
                zeta[s, a] = zt.zeta(*zt.split_sequence(seq, k, NS), learner, alpha, margin)
    return cv, zeta


def same(a, b):
    return np.all((a == b) | np.isclose(a, b, rtol=1e-12, atol=1e-13) | (np.isnan(a) & np.isnan(b)))


@given(transitions(), st.integers(1, 6), learners(NS), st.sampled_from([0.0, 1.3]), st.sampled_from(["paper", "eq12"]))
def test_tracker_equals_recomputation(trs, k, learner, alpha, margin):
    tr = zt.ProgressTracker(NS, NA, NS, k, learner, alpha, margin=margin)
    half = len(trs) // 2
    for s, a, sn in trs[:half]:
        tr.update(s, a, sn)
    if trs[half:]:
        s, a, sn = map(np.array, zip(*trs[half:]))
        tr.update(s, a, sn)  # a batch, applied in order
    cv, zeta = recompute(trs, k, learner, alpha, margin)
    assert same(tr.cv, cv)
    assert same(tr.zeta, zeta)
    assert np.array_equal(tr.zeta_defined, ~np.isnan(zeta) | (tr.n > k))
    assert tr.counts.sum() == len(trs)


@given(st.integers(1, 4), st.integers(1, 40), st.integers(0, 2**31))
def test_lockstep_runs_equal_separate_runs(R, T, seed):
    rng = np.random.default_rng(seed)
    s, a, sn = rng.integers(0, NS, (T, R)), rng.integers(0, NA, (T, R)), rng.integers(0, NS, (T, R))
    learner = zt.DirichletLearner(0.5)
    batched = zt.ProgressTracker(NS, NA, NS, 3, learner, 1.0, n_runs=R)
    batched.update(s, a, sn)
    for r in range(R):
        single = zt.ProgressTracker(NS, NA, NS, 3, learner, 1.0)
        single.update(s[:, r], a[:, r], sn[:, r])
        assert same(batched.zeta[r], single.zeta) and same(batched.nu[r], single.nu)
        assert np.array_equal(batched.tail_counts[r], single.tail_counts)


def test_tail_holds_the_last_k():
    tr = zt.ProgressTracker(1, 1, 3, 2, zt.DirichletLearner(1.0))
    tr.update([0, 0, 0, 0], [0, 0, 0, 0], [0, 1, 2, 2])
    np.testing.assert_array_equal(tr.tail_counts[0, 0], [0, 0, 2])
    np.testing.assert_array_equal(tr.head_counts[0, 0], [1, 1, 0])
    assert tr.zeta_hat[0, 0] == pytest.approx(zt.zeta_hat([1, 1, 0], [0, 0, 2], zt.DirichletLearner(1.0)))


def test_views_are_read_only_and_undefined_is_nan():
    tr = zt.ProgressTracker(2, 2, 2, 3, zt.DirichletLearner(1.0), 1.0)
    tr.update(0, 1, 1)
    assert np.isnan(tr.zeta[0, 1]) and not tr.zeta_defined[0, 1]
    assert np.isfinite(tr.cv[0, 1]) and np.isnan(tr.cv[1, 1])
    with pytest.raises(ValueError):
        tr.counts[0, 0, 0] = 5


def test_bad_arguments():
    L = zt.DirichletLearner(1.0)
    with pytest.raises(ValueError, match="k=0 must be >= 1"):
        zt.ProgressTracker(2, 2, 2, 0, L)
    with pytest.raises(ValueError, match="alpha=-1.0"):
        zt.ProgressTracker(2, 2, 2, 1, L, -1.0)
    with pytest.raises(ValueError, match="prior=.*length 3.*S=2"):
        zt.ProgressTracker(2, 2, 2, 1, zt.DirichletLearner([1, 1, 1]))
    tr = zt.ProgressTracker(2, 2, 2, 1, L, n_runs=3)
    with pytest.raises(ValueError, match=r"s has shape \(2,\)"):
        tr.update([0, 1], [0, 1], [0, 1])
    with pytest.raises(ValueError, match=r"s_next=.*0..1"):
        tr.update([0, 1, 1], [0, 1, 0], [0, 1, 2])
