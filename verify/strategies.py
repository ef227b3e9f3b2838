"""Hypothesis strategies for the estimators' inputs (public: use them in your own tests).

Plural nouns, eager argument validation (a bad argument raises ``InvalidArgument`` when the
strategy is built, not when it is drawn), and shrinking towards small, simple cases: short
vectors, few samples, round priors.

>>> from hypothesis import given
>>> from verify.strategies import probability_vectors
>>> @given(probability_vectors(max_size=4))
... def test_sums_to_one(p):
...     assert abs(p.sum() - 1) < 1e-12
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from hypothesis.errors import InvalidArgument

from zeta_theory import DirichletLearner

__all__ = [
    "count_vectors",
    "head_tail_counts",
    "learners",
    "priors",
    "probability_vectors",
    "sizes",
    "successor_sequences",
]


def _check_int(value, name: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidArgument(f"{name}={value!r} must be an int")
    if value < low:
        raise InvalidArgument(f"{name}={value!r} must be >= {low}")
    return int(value)


def _check_range(lo: int, hi: int, lo_name: str, hi_name: str) -> None:
    if hi < lo:
        raise InvalidArgument(f"{hi_name}={hi!r} must be >= {lo_name}={lo!r}")


#: Weights from which probability vectors are normalised: ordinary values, exact zeros and
#: near-degenerate values (tiny against the others).
_weights = st.one_of(
    st.floats(min_value=0.05, max_value=1.0),
    st.just(0.0),
    st.sampled_from([1e-9, 1e-6, 1e-3]),
)


def probability_vectors(
    *, min_size: int = 1, max_size: int = 6, allow_zeros: bool = True, min_support: int = 1
) -> st.SearchStrategy[np.ndarray]:
    """Probability vectors (1-D float64, sum 1) with zeros and near-degenerate entries.

    ``min_support`` is the least number of non-zero entries.
    """
    min_size = _check_int(min_size, "min_size", 1)
    max_size = _check_int(max_size, "max_size", 1)
    min_support = _check_int(min_support, "min_support", 1)
    _check_range(min_size, max_size, "min_size", "max_size")
    if min_support > max_size:
        raise InvalidArgument(f"min_support={min_support} must be <= max_size={max_size}")
    w = (
        _weights
        if allow_zeros
        else st.one_of(st.floats(min_value=0.05, max_value=1.0), st.sampled_from([1e-9, 1e-6, 1e-3]))
    )

    @st.composite
    def build(draw):
        size = draw(st.integers(max(min_size, min_support), max_size))
        raw = np.array(draw(st.lists(w, min_size=size, max_size=size)), dtype=np.float64)
        # guarantee min_support positive entries
        zeros = np.flatnonzero(raw == 0)
        need = min_support - (size - zeros.size)
        if need > 0:
            raw[zeros[:need]] = 1.0
        return raw / raw.sum()

    return build()


def count_vectors(
    n_successors: int | None = None, *, min_total: int = 1, max_total: int = 40, max_successors: int = 6
) -> st.SearchStrategy[np.ndarray]:
    """Integer count vectors over ``n_successors`` (drawn in ``1..max_successors`` when None)."""
    if n_successors is not None:
        n_successors = _check_int(n_successors, "n_successors", 1)
    max_successors = _check_int(max_successors, "max_successors", 1)
    min_total = _check_int(min_total, "min_total", 0)
    max_total = _check_int(max_total, "max_total", 0)
    _check_range(min_total, max_total, "min_total", "max_total")

    @st.composite
    def build(draw):
        S = n_successors if n_successors is not None else draw(st.integers(1, max_successors))
        total = draw(st.integers(min_total, max_total))
        # a random composition of total into S parts
        cuts = sorted(draw(st.lists(st.integers(0, total), min_size=S - 1, max_size=S - 1)))
        edges = np.array([0, *cuts, total])
        return np.diff(edges).astype(np.int64)

    return build()


def successor_sequences(n_successors: int, *, min_size: int = 2, max_size: int = 40) -> st.SearchStrategy[np.ndarray]:
    """Ordered successor sequences: int64 arrays with values in ``0..n_successors-1``."""
    n_successors = _check_int(n_successors, "n_successors", 1)
    min_size = _check_int(min_size, "min_size", 0)
    max_size = _check_int(max_size, "max_size", 0)
    _check_range(min_size, max_size, "min_size", "max_size")
    return st.lists(st.integers(0, n_successors - 1), min_size=min_size, max_size=max_size).map(
        lambda xs: np.array(xs, dtype=np.int64)
    )


def priors(n_successors: int | None = None, *, allow_zero: bool = True, max_value: float = 5.0):
    """Pseudo-counts: a scalar, or (with ``n_successors``) sometimes a length-S vector.

    Includes 0 (maximum likelihood) when ``allow_zero``, round values and small positive ones.
    """
    if n_successors is not None:
        n_successors = _check_int(n_successors, "n_successors", 1)
    if not (isinstance(max_value, (int, float)) and max_value > 0):
        raise InvalidArgument(f"max_value={max_value!r} must be a positive number")
    base = [0.0] if allow_zero else []
    scalar = st.one_of(st.sampled_from(base + [0.5, 1.0]), st.floats(min_value=1e-3, max_value=max_value))
    if n_successors is None:
        return scalar
    vector = st.lists(scalar, min_size=n_successors, max_size=n_successors).map(np.array)
    return st.one_of(scalar, vector)


def learners(n_successors: int | None = None, *, allow_ml: bool = True, max_prior: float = 5.0):
    """:class:`~zeta_theory.DirichletLearner` instances (ML when ``allow_ml``, vector priors with S)."""
    return priors(n_successors, allow_zero=allow_ml, max_value=max_prior).map(DirichletLearner)


def sizes(*, max_successors: int = 5, min_n: int = 2, max_n: int = 40, max_k: int | None = None):
    """Valid ``(S, n, k)``: ``S >= 1``, ``1 <= k < n``."""
    max_successors = _check_int(max_successors, "max_successors", 1)
    min_n = _check_int(min_n, "min_n", 2)
    max_n = _check_int(max_n, "max_n", 2)
    _check_range(min_n, max_n, "min_n", "max_n")
    if max_k is not None:
        max_k = _check_int(max_k, "max_k", 1)

    @st.composite
    def build(draw):
        S = draw(st.integers(1, max_successors))
        n = draw(st.integers(min_n, max_n))
        k = draw(st.integers(1, min(n - 1, max_k or n - 1)))
        return S, n, k

    return build()


def head_tail_counts(n_successors: int, n: int, k: int):
    """``(head, tail)`` int64 count vectors with ``n - k`` and ``k`` samples over ``n_successors``."""
    n_successors = _check_int(n_successors, "n_successors", 1)
    n = _check_int(n, "n", 2)
    k = _check_int(k, "k", 1)
    if k >= n:
        raise InvalidArgument(f"k={k} must be < n={n}")
    return st.tuples(
        count_vectors(n_successors, min_total=n - k, max_total=n - k),
        count_vectors(n_successors, min_total=k, max_total=k),
    )
