"""Definition-literal estimators: refit the model for every left-out sample.

These exist only as test oracles and as the baseline of the benchmark. They take one ordered
successor sequence and follow the paper's words: drop sample ``i``, fit the learner on the rest,
score the dropped sample; ``D^{-k}`` is the sequence without its last ``k`` samples.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from zeta_theory.learners import DirichletLearner

__all__ = [
    "PredictOnlyDirichlet",
    "literal_cv_loss",
    "literal_cv_variance",
    "literal_insample_loss",
    "literal_loo_losses",
    "literal_zeta_hat",
]


def _fit(seq: np.ndarray, n_successors: int) -> np.ndarray:
    return np.bincount(seq, minlength=n_successors).astype(np.float64)


def literal_loo_losses(seq: Any, n_successors: int, learner: Any) -> np.ndarray:
    """Per-sample leave-one-out losses ``-log T_hat^{-i}(s'_i)``, one refit per sample."""
    seq = np.asarray(seq, dtype=np.int64)
    out = np.empty(seq.size)
    for i in range(seq.size):
        rest = np.delete(seq, i)
        prob = learner.predict(_fit(rest, n_successors))[seq[i]]
        with np.errstate(divide="ignore"):
            out[i] = -np.log(prob)
    return out


def literal_cv_loss(seq: Any, n_successors: int, learner: Any) -> float:
    """Eq. 6 by refitting: the mean of the per-sample leave-one-out losses."""
    return float(np.mean(literal_loo_losses(seq, n_successors, learner)))


def literal_cv_variance(seq: Any, n_successors: int, learner: Any) -> float:
    """Eq. 9 by refitting: the (1/n) variance of the per-sample leave-one-out losses."""
    l = literal_loo_losses(seq, n_successors, learner)
    if np.isinf(l).any():
        return float("inf")
    return float(np.mean((l - l.mean()) ** 2))


def literal_zeta_hat(seq: Any, k: int, n_successors: int, learner: Any) -> float:
    """Eq. 7 by refitting: ``CV(D without its last k samples) - CV(D)``."""
    seq = np.asarray(seq, dtype=np.int64)
    with np.errstate(invalid="ignore"):
        return literal_cv_loss(seq[: seq.size - k], n_successors, learner) - literal_cv_loss(seq, n_successors, learner)


def literal_insample_loss(seq: Any, n_successors: int, learner: Any) -> float:
    """Eq. 4: ``-(1/n) sum_i log T_hat(s'_i)`` with T_hat fitted on the whole sequence."""
    seq = np.asarray(seq, dtype=np.int64)
    prob = learner.predict(_fit(seq, n_successors))[seq]
    with np.errstate(divide="ignore"):
        return float(-np.mean(np.log(prob)))


class PredictOnlyDirichlet:
    """The Dirichlet learner seen only through ``predict``: no closed form, so every consumer
    (estimators, exact moments, the lemma checks) takes its generic leave-one-out path. A test and
    benchmark tool: the generic path must agree with the closed form."""

    def __init__(self, prior: float | np.ndarray = 1.0):

        self._inner = DirichletLearner(prior)
        self.prior = self._inner.prior

    def predict(self, counts: Any) -> np.ndarray:
        return self._inner.predict(counts)

    def __repr__(self) -> str:
        return f"PredictOnlyDirichlet({self.prior!r})"

    def __reduce__(self):
        return (PredictOnlyDirichlet, (self.prior,))
