"""Count-based learners of a successor distribution, and leave-one-out losses.

A *learner* is any object with ``predict(counts)``: given successor counts over the last axis
(any leading batch axes), it returns the predictive distribution over successors, same shape.
That is the whole :class:`Learner` protocol. A learner may add ``loo_losses(counts)``, a closed
form for the leave-one-out losses; :func:`loo_losses` uses it when present and otherwise builds
the leave-one-out losses from ``predict`` alone, so every count-based learner works.

:class:`DirichletLearner` is the paper's learner: ``T_hat(j) = (c_j + a_j) / (n + A)``.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from zeta_theory.tags import Tags
from zeta_theory.validation import _as_float_array, check_counts, short_repr

__all__ = ["MAX_TOTAL_PRIOR", "DirichletLearner", "Learner", "check_learner_object", "generic_loo_losses", "loo_losses"]


@runtime_checkable
class Learner(Protocol):
    """Anything that maps successor counts to a predictive distribution over the last axis."""

    def predict(self, counts: np.ndarray) -> np.ndarray:  # pragma: no cover - protocol
        ...


def check_learner_object(learner: Any, name: str = "learner", n_successors: int | None = None) -> Any:
    """``learner`` must have a callable ``predict``; TypeError otherwise. With ``n_successors``, a
    :class:`DirichletLearner`'s vector prior must have that length (ValueError otherwise)."""
    if not callable(getattr(learner, "predict", None)):
        raise TypeError(f"{name}={short_repr(learner)} must have a predict(counts) method (the Learner protocol)")
    if n_successors is not None and isinstance(learner, DirichletLearner):
        learner.pseudo_counts(n_successors)
    return learner


def _neg_log(prob: np.ndarray) -> np.ndarray:
    """``-log(prob)`` with ``-log 0 = +inf`` and no warning."""
    with np.errstate(divide="ignore"):
        return -np.log(prob)


#: The largest total pseudo-count ``A = sum_j a_j`` of a Dirichlet prior (beyond it ``n + A``
#: and the predicted probabilities lose all precision or overflow).
MAX_TOTAL_PRIOR = 1e300


class DirichletLearner:
    """Posterior-mean (add-``a``) estimator ``T_hat(j) = (c_j + a_j) / (n + A)``.

    Parameters
    ----------
    prior : float or array_like of shape (S,)
        Pseudo-counts ``a_j >= 0``: a scalar (symmetric) or one per successor. ``prior=0`` is
        maximum likelihood; a left-out singleton then has probability 0 and leave-one-out loss
        ``+inf``, reported as ``inf``.

    Notes
    -----
    Where ``c_j + a_j = 0`` the predicted probability is 0, also when ``n + A = 0`` (maximum
    likelihood fitted to no data predicts nothing, so any outcome scored against it costs ``inf``).
    This is the convention under which the closed-form leave-one-out loss equals refitting.
    """

    def __init__(self, prior: float | np.ndarray = 1.0):
        arr = _as_float_array(prior, "prior")
        if arr.ndim > 1:
            raise ValueError(f"prior={short_repr(prior)} must be a scalar or a 1-D vector of pseudo-counts")
        if not np.isfinite(arr).all() or (arr < 0).any():
            raise ValueError(f"prior={short_repr(prior)} must be finite and >= 0 (pseudo-counts)")
        if arr.ndim == 1 and arr.size == 0:
            raise ValueError(f"prior={short_repr(prior)} must not be empty")
        with np.errstate(over="ignore"):  # a total beyond the float range is inf, refused below
            total = float(arr.sum())
        if total > MAX_TOTAL_PRIOR:
            raise ValueError(
                f"prior={short_repr(prior)} must have a total pseudo-count of at most {MAX_TOTAL_PRIOR:g} "
                f"(got {total!r}); larger totals overflow"
            )
        self.prior = float(arr) if arr.ndim == 0 else arr.copy()
        self.prior_array = arr.copy()
        self.prior_array.setflags(write=False)

    def __repr__(self) -> str:
        return f"DirichletLearner(prior={short_repr(self.prior)})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, DirichletLearner) and np.array_equal(self.prior_array, other.prior_array)

    def __hash__(self) -> int:
        return hash(("DirichletLearner", self.prior_array.shape, self.prior_array.tobytes()))

    def __reduce__(self):
        return (DirichletLearner, (self.prior,))

    def __zeta_tags__(self) -> Tags:
        """The closed-form learner (not inherited by a subclass that does not declare it again)."""
        return Tags(predict=True, closed_form_loo=True, dirichlet_closed_forms=True, has_loss=True, has_learner=True)

    def pseudo_counts(self, n_successors: int) -> np.ndarray:
        """The prior as a length-S vector; ValueError when a vector prior's length is not S."""
        a = self.prior_array
        if a.ndim == 0:
            if float(a) * n_successors > MAX_TOTAL_PRIOR:
                raise ValueError(
                    f"prior={short_repr(self.prior)} times S={n_successors} successors must be a total "
                    f"pseudo-count of at most {MAX_TOTAL_PRIOR:g}; larger totals overflow"
                )
            return np.full(n_successors, float(a))
        if a.shape[0] != n_successors:
            raise ValueError(
                f"prior={short_repr(self.prior)} has length {a.shape[0]}, "
                f"must be a scalar or have length S={n_successors} (the number of successors)"
            )
        return a

    def _a(self, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = self.pseudo_counts(counts.shape[-1])
        return a, a.sum()

    def predict(self, counts: np.ndarray) -> np.ndarray:
        """``(c + a) / (n + A)`` over the last axis; 0 where ``c_j + a_j = 0``."""
        counts = check_counts(counts)
        a, A = self._a(counts)
        num = counts + a
        den = counts.sum(axis=-1, keepdims=True) + A
        with np.errstate(invalid="ignore", divide="ignore"):
            out = num / den
        return np.where(num == 0, 0.0, out)

    def log_loo_numerators(self, counts: np.ndarray, n: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``log(c_j - 1 + a_j)`` (0 where ``c_j = 0``) and ``log(n - 1 + A)``: the closed form's parts."""
        a, A = self._a(counts)
        if n is None:
            n = counts.sum(axis=-1)
        shift = (self.prior_array - 1.0) if self.prior_array.ndim == 0 else (a - 1.0)
        log_num = np.zeros(counts.shape)
        with np.errstate(divide="ignore", invalid="ignore"):
            np.log(counts + shift, out=log_num, where=counts > 0)
            log_den = np.log(n - 1.0 + A)
        return log_num, log_den

    def loo_losses(self, counts: np.ndarray) -> np.ndarray:
        """Closed-form leave-one-out losses ``l_j = -log((c_j - 1 + a_j) / (n - 1 + A))``, O(S).

        ``+inf`` where the numerator is 0 (a left-out singleton under maximum likelihood).
        The value where ``c_j = 0`` is not a loss of any sample and is returned as NaN.
        """
        counts = check_counts(counts)
        log_num, log_den = self.log_loo_numerators(counts)
        with np.errstate(invalid="ignore"):
            out = log_den[..., None] - log_num
        out = np.where(np.isneginf(log_num), np.inf, out)
        return np.where(counts > 0, out, np.nan)


def generic_loo_losses(counts: np.ndarray, learner: Any) -> np.ndarray:
    """Leave-one-out losses from ``learner.predict`` alone.

    For each successor ``j`` with ``c_j > 0``: refit on the counts with one ``j`` removed and score
    ``-log T_hat^{-j}(j)``. Counts are sufficient for a count-based learner, so one refit per
    distinct successor (not per sample) suffices: O(S) calls' worth of work, batched into a single
    ``predict`` over an extra axis of size S. NaN where ``c_j = 0``.
    """
    counts = check_counts(counts)
    S = counts.shape[-1]
    eye = np.eye(S)
    present = counts > 0
    reduced = counts[..., None, :] - np.where(present[..., :, None], eye, 0.0)
    probs = np.asarray(learner.predict(reduced), dtype=np.float64)
    if probs.shape != reduced.shape:
        raise ValueError(
            f"learner.predict returned shape {probs.shape} for counts of shape {reduced.shape}; "
            "it must return a distribution over the last axis with the same shape"
        )
    p_self = np.diagonal(probs, axis1=-2, axis2=-1)
    return np.where(present, _neg_log(p_self), np.nan)


def loo_losses(counts: np.ndarray, learner: Any) -> np.ndarray:
    """Leave-one-out losses per successor: the learner's closed form if it has one, else generic."""
    check_learner_object(learner)
    fn = getattr(learner, "loo_losses", None)
    if callable(fn):
        return np.asarray(fn(counts), dtype=np.float64)
    return generic_loo_losses(counts, learner)
