"""The paper's estimators (eqs. 4, 6, 7, 8, 9) from successor counts, vectorised over leading axes.

Data for one state-action pair are the ordered successors ``D = (s'_1, ..., s'_n)``. Every
estimator here is a function of counts only: ``head`` = counts of the first ``n - k`` samples
(``D^{-k}``, "the experiences in D except the last k", as the paper's words say; its formula
``i < n - k`` would drop k + 1 samples), ``tail`` = counts of the last ``k``.

Infinite values are kept: with a maximum-likelihood learner a left-out singleton costs ``+inf``,
so CV and nu are ``+inf``; ``zeta_hat = CV(D^{-k}) - CV(D)`` is then ``+inf``, ``-inf``, or NaN
when both CVs are infinite (the difference is undefined; that is the only NaN these return).
"""

from __future__ import annotations

from typing import Any, Literal, overload

import numpy as np

from zeta_theory.learners import DirichletLearner, _neg_log, check_learner_object, loo_losses
from zeta_theory.validation import check_choice, check_counts, check_int, check_real, short_repr

__all__ = [
    "MARGINS",
    "add_margin",
    "cv_and_variance",
    "cv_loss",
    "cv_variance",
    "insample_loss",
    "margin_factor",
    "split_sequence",
    "zeta",
    "zeta_hat",
    "zeta_hat_insample",
]

#: Names of the variance margins of eq. 8: ``"paper"`` is ``alpha*sqrt(nu)``, ``"eq12"`` is
#: ``alpha*sqrt(2*nu)`` (the variance bound of eq. 12).
MARGINS = {"paper": 1.0, "eq12": 2.0}


def _row_sum(x: np.ndarray) -> np.ndarray:
    """Sum over the last axis (a matrix-vector product: several times faster than ``sum(-1)``)."""
    return x @ np.ones(x.shape[-1])


@overload
def _cv_nu_unchecked(
    counts: np.ndarray, learner: Any, want_nu: Literal[True] = True
) -> tuple[np.ndarray, np.ndarray]: ...
@overload
def _cv_nu_unchecked(counts: np.ndarray, learner: Any, want_nu: Literal[False]) -> tuple[np.ndarray, None]: ...
@overload
def _cv_nu_unchecked(counts: np.ndarray, learner: Any, want_nu: bool) -> tuple[np.ndarray, np.ndarray | None]: ...
def _cv_nu_unchecked(counts: np.ndarray, learner: Any, want_nu: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """CV (eq. 6) and nu (eq. 9) of validated counts; NaN where ``n = 0``; nu None unless wanted."""
    n = _row_sum(counts)
    with np.errstate(invalid="ignore", divide="ignore"):
        if type(learner) is DirichletLearner:
            # l_j = log(n - 1 + A) - log(c_j - 1 + a_j): CV = log(n-1+A) - mean(log num); nu is the
            # weighted variance of log num (the constant cancels). Two-pass for accuracy.
            log_num, log_den = learner.log_loo_numerators(counts, n)
            mean_log = np.einsum("...j,...j->...", counts, log_num) / n
            infinite = np.isneginf(mean_log)
            cv = log_den - mean_log
            if want_nu:
                dev = log_num - mean_log[..., None]
                dev *= dev
                nu = np.einsum("...j,...j->...", counts, dev) / n
        else:
            l = loo_losses(counts, learner)
            present = counts > 0
            w = counts / n[..., None]
            cv = np.where(present, w * l, 0.0).sum(axis=-1)
            infinite = np.isposinf(cv)
            if want_nu:
                dev = np.where(present, l - cv[..., None], 0.0)
                nu = np.where(present, w * dev * dev, 0.0).sum(axis=-1)
    if infinite.any():
        cv = np.where(infinite, np.inf, cv)
        if want_nu:
            nu = np.where(infinite, np.inf, nu)
    empty = n == 0
    if empty.any():
        cv = np.where(empty, np.nan, cv)
        if want_nu:
            nu = np.where(empty, np.nan, nu)
    return cv, (nu if want_nu else None)


def _checked(counts: Any, name: str, learner: Any) -> np.ndarray:
    c = check_counts(counts, name)
    check_learner_object(learner, n_successors=c.shape[-1])
    n = _row_sum(c)
    if np.any(n < 1):
        raise ValueError(
            f"{name}={short_repr(counts)} must hold at least one sample in every dataset "
            f"(found a count vector summing to 0)"
        )
    return c


def cv_and_variance(counts: Any, learner: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(CV(D), nu(D))`` in one pass (see :func:`cv_loss`, :func:`cv_variance`)."""
    return _cv_nu_unchecked(_checked(counts, "counts", learner), learner)


def cv_loss(counts: Any, learner: Any) -> np.ndarray:
    """Leave-one-out cross-validation loss, eq. 6: ``CV(D) = (1/n) sum_j c_j l_j``.

    ``l_j = -log T_hat^{-j}(j)`` is the loss of a left-out sample with successor ``j`` under the
    model refit without it (closed form for :class:`DirichletLearner`, generic otherwise).

    Parameters
    ----------
    counts : array_like, shape (..., S)
        Successor counts (whole numbers, int or float dtype), at least one sample per dataset.
    learner : Learner
    """
    return _cv_nu_unchecked(_checked(counts, "counts", learner), learner, False)[0]


def cv_variance(counts: Any, learner: Any) -> np.ndarray:
    """nu, eq. 9: ``(1/n) sum_j c_j (l_j - CV(D))^2``, the spread of the leave-one-out losses."""
    return cv_and_variance(counts, learner)[1]


def _insample_unchecked(model_counts: np.ndarray, data_counts: np.ndarray, learner: Any) -> np.ndarray:
    probs = np.asarray(learner.predict(model_counts), dtype=np.float64)
    n = _row_sum(data_counts)
    with np.errstate(invalid="ignore"):
        terms = np.where(data_counts > 0, data_counts * _neg_log(probs), 0.0)
    return terms.sum(axis=-1) / n


def insample_loss(counts: Any, learner: Any) -> np.ndarray:
    """In-sample loss, eq. 4: ``L(T_hat; D) = -(1/n) sum_j c_j log T_hat(j)``, T_hat fit on D."""
    c = _checked(counts, "counts", learner)
    return _insample_unchecked(c, c, learner)


def _head_tail(head: Any, tail: Any, learner: Any) -> tuple[np.ndarray, np.ndarray]:
    h = check_counts(head, "head")
    t = check_counts(tail, "tail")
    if h.shape != t.shape:
        raise ValueError(f"head and tail must have the same shape, got head.shape={h.shape} and tail.shape={t.shape}")
    if np.any(_row_sum(h) < 1):
        raise ValueError(
            f"head={short_repr(head)} must hold at least one sample in every dataset "
            "(zeta_hat needs n > k: D^{-k} may not be empty)"
        )
    check_learner_object(learner, n_successors=h.shape[-1])
    return h, t


def zeta_hat(head: Any, tail: Any, learner: Any) -> np.ndarray:
    """Learning progress, eq. 7 (exact form): ``CV(D^{-k}) - CV(D)``.

    ``head`` holds the counts of the first ``n - k`` samples, ``tail`` those of the last ``k``
    (same shape (..., S)); ``D`` has counts ``head + tail``.
    """
    h, t = _head_tail(head, tail, learner)
    with np.errstate(invalid="ignore"):
        return _cv_nu_unchecked(h, learner, False)[0] - _cv_nu_unchecked(h + t, learner, False)[0]


def zeta_hat_insample(head: Any, tail: Any, learner: Any) -> np.ndarray:
    """Eq. 7, right-hand side: ``L(T_hat^{-k}; D) - L(T_hat; D)``, both scored on all of D."""
    h, t = _head_tail(head, tail, learner)
    c = h + t
    with np.errstate(invalid="ignore"):
        return _insample_unchecked(h, c, learner) - _insample_unchecked(c, c, learner)


def margin_factor(margin: str) -> float:
    """The factor under the square root of eq. 8's margin: 1 for ``"paper"``, 2 for ``"eq12"``."""
    return MARGINS[check_choice(margin, "margin", MARGINS)]


def zeta(head: Any, tail: Any, learner: Any, alpha: float, margin: str = "paper") -> np.ndarray:
    """Eq. 8: ``zeta = zeta_hat + alpha * sqrt(nu(D))`` (``margin="paper"``), or with
    ``sqrt(2 nu(D))`` (``margin="eq12"``, the variance bound of eq. 12). ``alpha >= 0``."""
    alpha = check_real(alpha, "alpha", low=0.0)
    factor = margin_factor(margin)
    h, t = _head_tail(head, tail, learner)
    cv_h = _cv_nu_unchecked(h, learner, False)[0]
    cv, nu = _cv_nu_unchecked(h + t, learner)
    with np.errstate(invalid="ignore"):
        return add_margin(cv_h - cv, nu, alpha, factor)


def add_margin(zh: np.ndarray, nu: np.ndarray, alpha: float, factor: float) -> np.ndarray:
    """``zh + alpha*sqrt(factor*nu)``; ``alpha = 0`` adds exactly nothing, also where nu is inf."""
    if alpha == 0.0:
        return np.asarray(zh, dtype=np.float64) + 0.0
    with np.errstate(invalid="ignore"):
        return zh + alpha * np.sqrt(factor * nu)


def split_sequence(seq: Any, k: int, n_successors: int) -> tuple[np.ndarray, np.ndarray]:
    """Head and tail counts of ordered successor sequences.

    Parameters
    ----------
    seq : array_like of int, shape (..., n)
        Successors in ``0..n_successors-1``, in the order observed (last axis).
    k : int
        ``1 <= k < n``: the tail is the last ``k`` samples, the head the first ``n - k``.
    n_successors : int

    Returns
    -------
    head, tail : ndarray of int64, shape (..., n_successors)
    """
    S = check_int(n_successors, "n_successors", low=1)
    arr = np.asarray(seq)
    if arr.dtype == bool or not np.issubdtype(arr.dtype, np.integer):
        if np.issubdtype(arr.dtype, np.floating) and np.all(np.isfinite(arr)) and np.all(arr == np.floor(arr)):
            arr = arr.astype(np.int64)
        else:
            raise TypeError(f"seq={short_repr(seq)} must be an integer array of successor indices")
    if arr.ndim < 1:
        raise ValueError(f"seq={short_repr(seq)} must have at least one axis (the sample order)")
    n = arr.shape[-1]
    k = check_int(k, "k", low=1)
    if k >= n:
        raise ValueError(f"k={k} must be < n={n} (the sequence length): D^{{-k}} may not be empty")
    if arr.size and (arr.min() < 0 or arr.max() >= S):
        raise ValueError(f"seq={short_repr(seq)} must hold successors in 0..{S - 1} (n_successors={S})")
    onehot = arr[..., None] == np.arange(S)
    head = onehot[..., : n - k, :].sum(axis=-2, dtype=np.int64)
    tail = onehot[..., n - k :, :].sum(axis=-2, dtype=np.int64)
    return head, tail
