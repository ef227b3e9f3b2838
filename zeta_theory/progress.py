"""The progress-estimator protocol, and the paper's estimator as its reference implementation.

A *progress estimator* is any object with ``estimate(head, tail)``: for the counts of the first
``n - k`` samples (``head``, the data ``D^{-k}``) and of the last ``k`` (``tail``), arrays of shape
``(..., S)`` batched over the leading axes, it returns ``(zeta_hat, nu)``, two float arrays of shape
``(...)``: the estimate of the learning progress and its variance proxy. That is the whole
:class:`ProgressEstimator` protocol. Two attributes are optional:

* ``learner``: the learner whose model ``T_hat`` the estimate is about (Lemma 2 speaks of its model
  error ``E||T_hat(D) - T||_1``; without it that claim cannot be checked);
* ``loss(counts)``: the loss of the data whose variance eq. 11 bounds by ``<nu>`` (for the paper's
  estimator the leave-one-out loss CV(D) of eq. 6).

:class:`PaperEstimator` is eq. 7 (exact form) with eq. 9's nu, for any learner: its ``estimate``
is :func:`~zeta_theory.estimators.zeta_hat` and :func:`~zeta_theory.estimators.cv_variance` of
``head + tail``, computed in one pass (for the Dirichlet learner, the head's and the full data's
leave-one-out logarithms come from one table of ``log(c - 1 + a)`` per count value). Other estimators live in
:mod:`zeta_theory.example_estimators`; ``verify.check_estimator`` puts any of them through the lemmas.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from zeta_theory.estimators import _head_tail, _head_tail_counts, _zeta_nu_unchecked, cv_loss
from zeta_theory.learners import DirichletLearner, check_learner_object
from zeta_theory.tags import Tags, get_tags
from zeta_theory.validation import short_repr

__all__ = [
    "PaperEstimator",
    "ProgressEstimator",
    "check_estimator_object",
    "estimator_learner",
    "head_tail",
]


@runtime_checkable
class ProgressEstimator(Protocol):
    """Anything that maps (head, tail) counts to ``(zeta_hat, nu)`` over the leading axes."""

    def estimate(self, head: np.ndarray, tail: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        ...


def check_estimator_object(estimator: Any, name: str = "estimator") -> Any:
    """``estimator`` must have a callable ``estimate``; a ``learner`` attribute, when not None, must
    have a callable ``predict`` and an optional ``loss`` must be callable. TypeError otherwise."""
    if not callable(getattr(estimator, "estimate", None)):
        raise TypeError(
            f"{name}={short_repr(estimator)} must have an estimate(head, tail) method (the ProgressEstimator protocol)"
        )
    learner = getattr(estimator, "learner", None)
    if learner is not None:
        check_learner_object(learner, f"{name}.learner")
    loss = getattr(estimator, "loss", None)
    if loss is not None and not callable(loss):
        raise TypeError(f"{name}.loss={short_repr(loss)} must be a method loss(counts) or absent")
    return estimator


def estimator_learner(estimator: Any) -> Any:
    """The ``learner`` of an estimator, or None when it has none."""
    return getattr(estimator, "learner", None)


def head_tail(head: Any, tail: Any, learner: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """Validated float ``(head, tail)`` counts of the same shape (..., S), every head non-empty
    (``n > k``); with ``learner``, also the learner (and its prior's length). The input check of
    every estimator of the core."""
    h, t = _head_tail(head, tail, DirichletLearner(0.0) if learner is None else learner)
    return h, t


class PaperEstimator:
    """The paper's estimator: ``zeta_hat = CV(D^{-k}) - CV(D)`` (eq. 7) and ``nu = nu(D)`` (eq. 9).

    Parameters
    ----------
    learner : Learner, optional
        Any learner with ``predict(counts)``; default ``DirichletLearner(1.0)``.

    ``estimate(head, tail)`` equals ``(zeta_hat(head, tail, learner), cv_variance(head + tail,
    learner))`` exactly; ``loss(counts)`` is ``cv_loss(counts, learner)``, the CV whose variance
    eq. 11 bounds. Should satisfy every lemma the learner does (it is what the lemmas are about).
    """

    def __init__(self, learner: Any = None):
        self.learner = DirichletLearner(1.0) if learner is None else check_learner_object(learner)

    def __repr__(self) -> str:
        return f"PaperEstimator(learner={self.learner!r})"

    def __eq__(self, other: object) -> bool:
        return type(other) is PaperEstimator and other.learner == self.learner

    def __hash__(self) -> int:
        return hash(("PaperEstimator", repr(self.learner)))

    def __zeta_tags__(self) -> Tags:
        """The paper's estimator: it has the Dirichlet closed forms when its learner has them."""
        return Tags(
            estimate=True,
            dirichlet_closed_forms=get_tags(self.learner).dirichlet_closed_forms,
            has_loss=True,
            has_learner=True,
        )

    def estimate(self, head: Any, tail: Any) -> tuple[np.ndarray, np.ndarray]:
        h, t, name = _head_tail_counts(head, tail, self.learner)
        zh, nu = _zeta_nu_unchecked(h, t, self.learner, True, name)
        assert nu is not None
        return zh, nu

    def loss(self, counts: Any) -> np.ndarray:

        return cv_loss(counts, self.learner)
