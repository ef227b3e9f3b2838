"""Capability tags: what a learner or a progress estimator supports, read from the object itself.

Modelled on scikit-learn's ``__sklearn_tags__``: an object declares its tags with a method
``__zeta_tags__(self) -> Tags``; :func:`get_tags` reads them, and infers them from the object's
attributes when it declares none. The checks of the ``verify`` package decide which claims apply to
an object from its tags (each claim names the tags it needs), never from its class or its name.

The tags are written for any learner, not only the count-based ones of the paper: a learner of a
continuous model (one with ``fit``/``logpdf`` over arbitrary observations) says
``observations="any"``; the closed forms of the Dirichlet learner are one boolean tag among others.

Inheritance: a subclass inherits its parent's ``__zeta_tags__`` (call ``super().__zeta_tags__()`` and
change what differs, as with scikit-learn), except the tags of :data:`OWN_TAGS`, which describe a
class's own mathematics: a subclass that does not define ``__zeta_tags__`` itself gets them False
(a subclass of ``DirichletLearner`` that overrides its prediction is not the closed-form learner
unless it says so).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Literal

__all__ = ["BOOLEAN_TAGS", "OWN_TAGS", "TAG_HELP", "Tags", "get_tags", "infer_tags"]


@dataclass(frozen=True, kw_only=True)
class Tags:
    """The capabilities of a learner or progress estimator.

    Attributes
    ----------
    observations : "counts" or "any"
        What the object learns from: successor counts over the last axis (the paper's count-based
        learners and estimators), or any observations (a continuous model with ``fit``/``logpdf``).
    predict : bool
        It has ``predict(counts)``: the core ``Learner`` protocol.
    estimate : bool
        It has ``estimate(head, tail) -> (zeta_hat, nu)``: the progress-estimator protocol.
    closed_form_loo : bool
        It has its own closed-form leave-one-out losses (``loo_losses(counts)``); without it the
        toolkit refits the learner once per left-out sample.
    dirichlet_closed_forms : bool
        It is the paper's Dirichlet learner ``T_hat = (c + a) / (n + A)`` (with ``prior`` and
        ``pseudo_counts(S)``), or the paper's estimator of one: the closed forms (exact
        binomial-marginal means, the constant ``k C1`` of Lemma 1) apply.
    has_loss : bool
        The loss of the data is defined: an estimator's ``loss(counts)``, a learner's log-loss of its
        own predictions (eq. 11 bounds its variance).
    has_learner : bool
        There is a model whose error can be measured: a learner itself, an estimator's ``learner``
        (Lemma 2 speaks of its error).
    batched : bool
        Leading axes are independent datasets (one call scores a whole batch).
    likelihood : bool
        It has ``fit(data) -> model`` and ``logpdf(model, x)``: the likelihood-learner protocol of
        :mod:`zeta_theory.likelihood` (any observations; the checks of the likelihood claims apply).
    """

    observations: Literal["counts", "any"] = "counts"
    predict: bool = False
    estimate: bool = False
    closed_form_loo: bool = False
    dirichlet_closed_forms: bool = False
    has_loss: bool = False
    has_learner: bool = False
    batched: bool = True
    likelihood: bool = False

    def __post_init__(self) -> None:
        if self.observations not in ("counts", "any"):
            raise ValueError(f"observations={self.observations!r} must be 'counts' or 'any'")
        for name in BOOLEAN_TAGS:
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"{name}={getattr(self, name)!r} must be True or False")

    def names(self) -> frozenset[str]:
        """The boolean tags that are True."""
        return frozenset(name for name in BOOLEAN_TAGS if getattr(self, name))


#: The boolean tags, in the order of :class:`Tags`.
BOOLEAN_TAGS = (
    "predict",
    "estimate",
    "closed_form_loo",
    "dirichlet_closed_forms",
    "has_loss",
    "has_learner",
    "batched",
    "likelihood",
)

#: Tags a subclass does not inherit unless it defines ``__zeta_tags__`` itself.
OWN_TAGS = ("dirichlet_closed_forms",)

#: What each boolean tag asks of an object, in words (the skip reasons of the checks quote it).
TAG_HELP = {
    "predict": "a predict(counts) method (the Learner protocol)",
    "estimate": "an estimate(head, tail) -> (zeta_hat, nu) method (the progress-estimator protocol)",
    "closed_form_loo": "closed-form leave-one-out losses, loo_losses(counts)",
    "dirichlet_closed_forms": "the Dirichlet learner's closed forms (the core DirichletLearner, or the paper's estimator of one)",
    "has_loss": "a loss of the data, loss(counts)",
    "has_learner": "a learner attribute: the model whose error is measured",
    "batched": "leading axes treated as independent datasets",
    "likelihood": "fit(data) and logpdf(model, x) methods (the likelihood-learner protocol, any observations)",
}


def infer_tags(obj: Any) -> Tags:
    """The tags of an object that declares none, from its attributes: ``predict``, ``estimate``,
    ``loo_losses``, ``loss`` and ``learner``. A learner (``predict`` without ``estimate``) has a loss
    (the log-loss of its predictions) and is its own model. An object with ``fit`` and ``logpdf`` is
    a likelihood learner (``observations="any"``; ``loo_logpdf`` is its closed form)."""
    if callable(getattr(obj, "fit", None)) and callable(getattr(obj, "logpdf", None)):
        return Tags(
            observations="any",
            likelihood=True,
            closed_form_loo=callable(getattr(obj, "loo_logpdf", None)),
            has_loss=True,
            has_learner=True,
        )
    predict = callable(getattr(obj, "predict", None))
    estimate = callable(getattr(obj, "estimate", None))
    is_learner = predict and not estimate
    return Tags(
        predict=predict,
        estimate=estimate,
        closed_form_loo=callable(getattr(obj, "loo_losses", None)),
        has_loss=is_learner or callable(getattr(obj, "loss", None)),
        has_learner=is_learner or getattr(obj, "learner", None) is not None,
    )


def _declaring_class(cls: type) -> type | None:
    for klass in cls.__mro__:
        if "__zeta_tags__" in vars(klass):
            return klass
    return None


def get_tags(obj: Any) -> Tags:
    """The :class:`Tags` of ``obj``: its ``__zeta_tags__()`` when it has one (a :class:`Tags`, else
    TypeError), with the :data:`OWN_TAGS` set False when the method is inherited from a parent
    class; :func:`infer_tags` otherwise."""
    declaring = _declaring_class(type(obj))
    if declaring is None:
        return infer_tags(obj)
    tags = obj.__zeta_tags__()
    if not isinstance(tags, Tags):
        raise TypeError(
            f"{type(obj).__qualname__}.__zeta_tags__() returned {type(tags).__name__}; it must return a "
            "zeta_theory.tags.Tags"
        )
    if declaring is not type(obj):
        own: dict[str, Any] = dict.fromkeys(OWN_TAGS, False)
        tags = dataclasses.replace(tags, **own)
    return tags
