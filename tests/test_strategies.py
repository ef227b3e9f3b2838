"""The public hypothesis strategies draw valid values and validate their arguments eagerly."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis.errors import InvalidArgument

import zeta_theory as zt
from verify import strategies as vs


@given(vs.probability_vectors(max_size=5, min_support=2))
def test_probability_vectors(p):
    assert p.ndim == 1 and abs(p.sum() - 1) < 1e-12 and (p >= 0).all() and (p > 0).sum() >= 2


@given(vs.count_vectors(4, min_total=3, max_total=9))
def test_count_vectors(c):
    assert c.shape == (4,) and 3 <= c.sum() <= 9 and (c >= 0).all() and c.dtype == np.int64


@given(vs.successor_sequences(3, min_size=2, max_size=8))
def test_successor_sequences(seq):
    assert 2 <= seq.size <= 8 and seq.min() >= 0 and seq.max() <= 2


@given(vs.sizes(max_successors=4, max_n=20))
def test_sizes(snk):
    S, n, k = snk
    assert S >= 1 and 1 <= k < n <= 20


@given(vs.learners(3))
def test_learners(learner):
    assert isinstance(learner, zt.DirichletLearner)
    assert np.isfinite(zt.cv_loss([2, 1, 1], learner)) or learner.prior_array.min() == 0


@given(vs.head_tail_counts(3, 12, 4))
def test_head_tail_counts(ht):
    head, tail = ht
    assert head.sum() == 8 and tail.sum() == 4


@pytest.mark.parametrize(
    "build",
    [
        lambda: vs.probability_vectors(min_size=3, max_size=2),
        lambda: vs.probability_vectors(max_size=2, min_support=3),
        lambda: vs.count_vectors(0),
        lambda: vs.successor_sequences(2, min_size=5, max_size=1),
        lambda: vs.sizes(min_n=1),
        lambda: vs.head_tail_counts(2, 5, 5),
        lambda: vs.priors(max_value=-1),
    ],
)
def test_bad_arguments_fail_when_built(build):
    with pytest.raises(InvalidArgument):
        build()
