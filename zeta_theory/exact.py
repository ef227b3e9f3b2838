"""Exact moments of the estimators under i.i.d. data, by enumerating count vectors.

With i.i.d. successors from ``p``, the head (first ``n - k`` samples) and the tail (last ``k``) have
independent counts ``head ~ Multinomial(n - k, p)`` and ``tail ~ Multinomial(k, p)``, and every
estimator is a function of these counts. So the exact distribution of ``zeta_hat`` is a finite sum
over pairs of count vectors, and that of ``CV(D)`` and ``nu(D)`` a sum over ``Multinomial(n, p)``
count vectors. Only the support of ``p`` is enumerated (a zero-probability successor never occurs),
which makes near-degenerate distributions cheap.

The enumeration is linear in ``C(n-k+S+-1, S+-1) * C(k+S+-1, S+-1)``; S+ <= 4 with n <= 60 takes
seconds. A case larger than ``max_size`` raises ``ValueError`` naming the size.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass, field
from math import comb
from typing import Any

import numpy as np
from scipy.special import gammaln

from zeta_theory.estimators import _cv_nu_unchecked
from zeta_theory.learners import check_learner_object
from zeta_theory.progress import check_estimator_object
from zeta_theory.validation import check_int, check_probability_vector, check_real

__all__ = [
    "DEFAULT_MAX_SIZE",
    "EstimatorMoments",
    "ExactMoments",
    "compositions",
    "count_vectors",
    "enumeration_size",
    "estimator_moments",
    "moments",
    "multinomial_pmf",
]

DEFAULT_MAX_SIZE = 50_000_000


def compositions(m: int, parts: int) -> np.ndarray:
    """All vectors of ``parts`` non-negative integers summing to ``m``, shape (C(m+parts-1, parts-1), parts)."""
    m = check_int(m, "m", low=0)
    parts = check_int(parts, "parts", low=1)
    if parts == 1:
        return np.array([[m]], dtype=np.int64)
    bars = np.fromiter(
        itertools.chain.from_iterable(itertools.combinations(range(m + parts - 1), parts - 1)), dtype=np.int64
    ).reshape(-1, parts - 1)
    ends = np.empty((bars.shape[0], parts + 1), dtype=np.int64)
    ends[:, 0] = -1
    ends[:, 1:-1] = bars
    ends[:, -1] = m + parts - 1
    return np.diff(ends, axis=1) - 1


def multinomial_pmf(counts: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``Multinomial(n, p)`` probabilities of count vectors (rows), ``p > 0`` on every column."""
    counts = np.asarray(counts, dtype=np.float64)
    m = counts.sum(axis=-1)
    logp = gammaln(m + 1) - gammaln(counts + 1).sum(axis=-1) + counts @ np.log(p)
    return np.exp(logp)


@functools.lru_cache(maxsize=64)
def _shared_compositions(m: int, parts: int) -> np.ndarray:
    # read-only: the same head and tail sets recur over the cases of a run
    out = compositions(m, parts)
    out.setflags(write=False)
    return out


def count_vectors(p: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Every count vector of ``m`` i.i.d. draws from ``p`` with its ``Multinomial(m, p)`` probability.

    Only the support of ``p`` is enumerated (rows are the :func:`compositions` of ``m`` over the
    support, in that order), so a zero-probability successor costs nothing. Returns
    ``(counts, probs)``: ``counts`` float64 of shape (N, S), zero off the support, and ``probs`` (N,).
    ``p`` must be a probability vector (not checked here).
    """
    p = np.asarray(p, dtype=np.float64)
    support = np.flatnonzero(p > 0)
    comp = _shared_compositions(int(m), int(support.size))
    counts = np.zeros((comp.shape[0], p.size))
    counts[:, support] = comp
    return counts, multinomial_pmf(comp, p[support])


def enumeration_size(p: Any, n: int, k: int) -> int:
    """Number of (head, tail) count-vector pairs :func:`moments` enumerates for this case."""
    sp = int(np.count_nonzero(np.asarray(p, dtype=float) > 0))
    return comb(n - k + sp - 1, sp - 1) * comb(k + sp - 1, sp - 1)


def _weighted_moments(values: np.ndarray, probs: np.ndarray) -> tuple[float, float]:
    """Mean and variance of a finite distribution; inf/NaN-safe (never turns an inf into NaN)."""
    live = probs > 0
    v, w = values[live], probs[live]
    if np.isnan(v).any():
        return float("nan"), float("nan")
    if np.isinf(v).any():
        has_pos, has_neg = np.isposinf(v).any(), np.isneginf(v).any()
        mean = float("nan") if (has_pos and has_neg) else (float("inf") if has_pos else float("-inf"))
        return mean, float("inf")
    mean = float(np.dot(w, v) / w.sum())
    d = v - mean
    return mean, float(np.dot(w, d * d) / w.sum())


def _distribution(values: np.ndarray, probs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge equal values: sorted unique values and their total probabilities (NaN kept last)."""
    uniq, inv = np.unique(values, return_inverse=True, equal_nan=True)
    return uniq, np.bincount(inv.ravel(), weights=probs.ravel(), minlength=uniq.size)


@dataclass(frozen=True)
class ExactMoments:
    """Exact moments of the estimators for ``n`` i.i.d. samples from ``p`` (``k`` in the tail).

    ``cv`` and ``nu`` are of the full data D (``n`` samples), ``cv_head`` of ``D^{-k}``.
    ``zeta_hat_dist`` and ``nu_dist`` are ``(values, probabilities)`` with equal values merged.
    ``mean_l1_error`` is ``E ||T_hat(D) - p||_1``. Moments of a distribution with an infinite
    value with positive probability are ``inf`` (the mean NaN if both signs occur).
    """

    p: np.ndarray
    n: int
    k: int
    learner: Any
    mean_zeta_hat: float
    var_zeta_hat: float
    mean_cv: float
    var_cv: float
    mean_cv_head: float
    var_cv_head: float
    cov_cv_head_cv: float
    mean_nu: float
    var_nu: float
    mean_l1_error: float
    zeta_hat_dist: tuple[np.ndarray, np.ndarray] = field(repr=False)
    nu_dist: tuple[np.ndarray, np.ndarray] = field(repr=False)
    cv_dist: tuple[np.ndarray, np.ndarray] = field(repr=False)
    enumeration_size: int = 0

    @property
    def sd_zeta_hat(self) -> float:
        return float(np.sqrt(self.var_zeta_hat))

    def prob_nu_below(self, threshold: float) -> float:
        """``P(nu(D) < threshold)``, e.g. the share of datasets with ``Var zeta_hat > 2 nu(D)``."""
        v, w = self.nu_dist
        return float(w[v < threshold].sum())


def _check_pnk(p: Any, n: Any, k: Any) -> tuple[np.ndarray, int, int]:
    """Validated ``(p, n, k)`` of an enumeration: a probability vector, ``n >= 2``, ``1 <= k < n``."""
    p = check_probability_vector(p, "p")
    n = check_int(n, "n", low=2)
    k = check_int(k, "k", low=1)
    if k >= n:
        raise ValueError(f"k={k} must be < n={n}: D^{{-k}} may not be empty")
    return p, n, k


def moments(
    p: Any, n: int, k: int, learner: Any, *, max_size: float = DEFAULT_MAX_SIZE, distributions: bool = True
) -> ExactMoments:
    """Exact moments of CV, nu and zeta_hat by enumerating head and tail count vectors.

    Parameters
    ----------
    p : array_like (S,)
        True successor distribution (on the simplex; zeros allowed).
    n : int
        Number of samples, ``n > k``.
    k : int
        Tail length, ``1 <= k < n``.
    learner : Learner
        Any count-based learner (closed form for :class:`DirichletLearner`, generic otherwise).
    max_size : float
        Largest number of (head, tail) pairs to enumerate; larger cases raise ``ValueError``.
    distributions : bool
        Also build the merged distribution of zeta_hat (costs a sort of all pairs).
    """
    p, n, k = _check_pnk(p, n, k)
    S = p.size
    check_learner_object(learner, n_successors=S)
    max_size = check_real(max_size, "max_size", low=1.0)
    support = np.flatnonzero(p > 0)
    sp = support.size
    size = enumeration_size(p, n, k)
    if size > max_size:
        raise ValueError(
            f"enumeration size {size:,} (= {comb(n - k + sp - 1, sp - 1):,} head x {comb(k + sp - 1, sp - 1):,} "
            f"tail count vectors for S+={sp}, n={n}, k={k}) exceeds max_size={max_size:,.0f}; "
            "use a Monte-Carlo sampler for this case"
        )
    head_counts, ph = count_vectors(p, n - k)
    tail_counts, pt = count_vectors(p, k)
    full_counts, pc = count_vectors(p, n)
    # the same vectors over the support only, as integers: the keys below
    heads, tails, fulls = (c[:, support].astype(np.int64) for c in (head_counts, tail_counts, full_counts))
    cv_h = _cv_nu_unchecked(head_counts, learner, False)[0]
    cv_c, nu_c = _cv_nu_unchecked(full_counts, learner)
    probs_c = np.asarray(learner.predict(full_counts), dtype=np.float64)
    l1 = np.abs(probs_c - p).sum(axis=-1)

    # Index of head + tail among the full compositions: a linear key in base n + 1.
    base = (n + 1) ** np.arange(sp, dtype=np.int64)
    key_c = fulls @ base
    order = np.argsort(key_c)
    key_sorted = key_c[order]
    key_h, key_t = heads @ base, tails @ base

    mean_cv_head, var_cv_head = _weighted_moments(cv_h, ph)
    mean_cv, var_cv = _weighted_moments(cv_c, pc)
    mean_nu, var_nu = _weighted_moments(nu_c, pc)
    mean_l1, _ = _weighted_moments(l1, pc)
    with np.errstate(invalid="ignore"):
        mean_zh = mean_cv_head - mean_cv

    # Second pass over all pairs, in chunks of heads: variance, covariance, distribution.
    chunk = max(1, int(2_000_000 // max(1, tails.shape[0])))
    var_acc = cov_acc = 0.0
    any_nan = any_inf = False
    z_parts, w_parts = [], []
    finite_mean = np.isfinite(mean_zh) and np.isfinite(mean_cv_head) and np.isfinite(mean_cv)
    for start in range(0, heads.shape[0], chunk):
        sl = slice(start, start + chunk)
        idx = order[np.searchsorted(key_sorted, key_h[sl, None] + key_t[None, :])]
        cvc = cv_c[idx]
        with np.errstate(invalid="ignore"):
            z = cv_h[sl, None] - cvc
        w = ph[sl, None] * pt[None, :]
        live = w > 0
        any_nan |= bool(np.isnan(z[live]).any())
        any_inf |= bool(np.isinf(z[live]).any())
        if finite_mean and not (any_nan or any_inf):
            d = z - mean_zh
            var_acc += float(np.sum(w * d * d))
            cov_acc += float(np.sum(w * (cv_h[sl, None] - mean_cv_head) * (cvc - mean_cv)))
        if distributions:
            z_parts.append(z.ravel())
            w_parts.append(w.ravel())
    if any_nan:
        mean_zh, var_zh, cov = float("nan"), float("nan"), float("nan")
    elif any_inf or not finite_mean:
        var_zh, cov = float("inf"), float("nan")
    else:
        var_zh, cov = var_acc, cov_acc
    if distributions:
        zeta_dist = _distribution(np.concatenate(z_parts), np.concatenate(w_parts))
    else:
        zeta_dist = (np.empty(0), np.empty(0))
    return ExactMoments(
        p=p,
        n=n,
        k=k,
        learner=learner,
        mean_zeta_hat=float(mean_zh),
        var_zeta_hat=float(var_zh),
        mean_cv=mean_cv,
        var_cv=var_cv,
        mean_cv_head=mean_cv_head,
        var_cv_head=var_cv_head,
        cov_cv_head_cv=float(cov),
        mean_nu=mean_nu,
        var_nu=var_nu,
        mean_l1_error=mean_l1,
        zeta_hat_dist=zeta_dist,
        nu_dist=_distribution(nu_c, pc),
        cv_dist=_distribution(cv_c, pc),
        enumeration_size=size,
    )


@dataclass(frozen=True)
class EstimatorMoments:
    """Exact moments of a progress estimator's ``(zeta_hat, nu)`` for ``n`` i.i.d. samples from ``p``
    (``k`` in the tail): ``zeta_hat_dist`` and ``nu_dist`` are ``(values, probabilities)`` with equal
    values merged; moments of a law with an infinite value are ``inf`` (NaN if both signs occur)."""

    p: np.ndarray
    n: int
    k: int
    estimator: Any
    mean_zeta_hat: float
    var_zeta_hat: float
    mean_nu: float
    zeta_hat_dist: tuple[np.ndarray, np.ndarray] = field(repr=False)
    nu_dist: tuple[np.ndarray, np.ndarray] = field(repr=False)
    enumeration_size: int = 0


def estimator_moments(
    p: Any, n: int, k: int, estimator: Any, *, max_size: float = DEFAULT_MAX_SIZE, chunk_pairs: int = 250_000
) -> EstimatorMoments:
    """Exact moments of any progress estimator (``estimate(head, tail) -> (zeta_hat, nu)``, the
    :class:`~zeta_theory.progress.ProgressEstimator` protocol) by enumerating every (head, tail)
    pair of count vectors over the support of ``p``, in chunks of ``chunk_pairs`` pairs.

    For :class:`~zeta_theory.progress.PaperEstimator` the moments equal those of :func:`moments`.
    """

    p, n, k = _check_pnk(p, n, k)
    check_estimator_object(estimator)
    max_size = check_real(max_size, "max_size", low=1.0)
    size = enumeration_size(p, n, k)
    if size > max_size:
        raise ValueError(f"enumeration size {size:,} exceeds max_size={max_size:,.0f}; use a Monte-Carlo sampler")
    H, wh = count_vectors(p, n - k)
    T, wt = count_vectors(p, k)
    z_parts, nu_parts, w_parts = [], [], []
    step = max(1, int(chunk_pairs) // max(1, len(T)))
    for h0 in range(0, len(H), step):
        hs = np.arange(h0, min(len(H), h0 + step))
        hi, ti = np.repeat(hs, len(T)), np.tile(np.arange(len(T)), len(hs))
        with np.errstate(all="ignore"):
            z, nu = estimator.estimate(H[hi], T[ti])
        z_parts.append(np.asarray(z, dtype=np.float64).ravel())
        nu_parts.append(np.asarray(nu, dtype=np.float64).ravel())
        w_parts.append((wh[hs, None] * wt[None, :]).ravel())
    z, nu, w = (np.concatenate(x) for x in (z_parts, nu_parts, w_parts))
    mean_z, var_z = _weighted_moments(z, w)
    mean_nu, _ = _weighted_moments(nu, w)
    return EstimatorMoments(
        p=p,
        n=n,
        k=k,
        estimator=estimator,
        mean_zeta_hat=mean_z,
        var_zeta_hat=var_z,
        mean_nu=mean_nu,
        zeta_hat_dist=_distribution(z, w),
        nu_dist=_distribution(nu, w),
        enumeration_size=size,
    )
