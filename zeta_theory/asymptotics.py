"""Asymptotic predictions for the Dirichlet learner under i.i.d. data (docs/choices.md §2).

For ``n`` i.i.d. samples from ``p`` with support size ``S+`` and pseudo-counts ``a_j``,

    E[CV(D_n)] = H(p) + C1/n + O(1/n^2),   C1 = (S+ - 1)/2 + sum_{j: p_j = 0} a_j,

(a second-order expansion of ``c_j log(c_j - 1 + a_j)`` around ``n p_j``; for a symmetric prior
the sum is ``a (S - S+)``). Hence ``<zeta_hat> = E CV(D_{n-k}) - E CV(D_n) = k C1/(n(n-k)) + O(1/n^3)``
and ``n^2 <zeta_hat> -> k C1``: Lemma 1 with its constant. ``nu(D)`` tends to the varentropy
``Var_p[-log p]``, which does not vanish. These are predictions; the test suite checks them
against exact enumeration rather than assuming them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from zeta_theory.learners import DirichletLearner
from zeta_theory.validation import check_int, check_probability_vector

__all__ = ["c1", "entropy", "predicted_mean_cv", "predicted_mean_zeta_hat", "varentropy", "zeta_hat_limit"]


def _prior_vector(prior: Any, S: int) -> np.ndarray:
    learner = prior if isinstance(prior, DirichletLearner) else DirichletLearner(prior)
    return learner.pseudo_counts(S)


def entropy(p: Any) -> float:
    """Shannon entropy ``H(p)`` in nats."""
    p = check_probability_vector(p)
    q = p[p > 0]
    return float(-(q * np.log(q)).sum())


def varentropy(p: Any) -> float:
    """``Var_p[-log p]``: the limit of ``nu(D)`` as ``n`` grows."""
    p = check_probability_vector(p)
    q = p[p > 0]
    lq = np.log(q)
    return float((q * (lq + entropy(p)) ** 2).sum())


def c1(p: Any, prior: Any) -> float:
    """First-order constant of ``E[CV] - H(p)``: ``(S+ - 1)/2 + sum of the prior off the support``.

    ``prior`` is a pseudo-count (scalar or vector) or a :class:`DirichletLearner`.
    """
    p = check_probability_vector(p)
    a = _prior_vector(prior, p.size)
    s_plus = int(np.count_nonzero(p > 0))
    return 0.5 * (s_plus - 1) + float(a[p == 0].sum())


def zeta_hat_limit(p: Any, k: int, prior: Any) -> float:
    """``lim n^2 <zeta_hat> = k C1`` (Lemma 1's constant)."""
    k = check_int(k, "k", low=1)
    return k * c1(p, prior)


def predicted_mean_zeta_hat(p: Any, n: Any, k: int, prior: Any) -> np.ndarray:
    """First-order prediction ``C1 (1/(n-k) - 1/n)`` of ``<zeta_hat>`` (arrays of n allowed)."""
    k = check_int(k, "k", low=1)
    n = np.asarray(n, dtype=np.float64)
    if np.any(n <= k):
        raise ValueError(f"n={n!r} must be > k={k}")
    return c1(p, prior) * (1.0 / (n - k) - 1.0 / n)


def predicted_mean_cv(p: Any, n: Any, prior: Any) -> np.ndarray:
    """First-order prediction ``H(p) + C1/n`` of ``E[CV(D_n)]``."""
    n = np.asarray(n, dtype=np.float64)
    return entropy(p) + c1(p, prior) / n
