"""Example learners beyond the Dirichlet learner, for exercising the lemma checks.

Each implements the :class:`~zeta_theory.learners.Learner` protocol (``predict(counts)`` over the
last axis, vectorised over leading axes). None has a closed-form ``loo_losses``: the core's
:func:`~zeta_theory.learners.loo_losses` refits them from ``predict`` (one refit per distinct
successor), which is exactly the leave-one-out of eq. 6 for a count-based learner.

Whether the paper's lemmas should hold, in brief (``n`` samples, ``S`` successors, i.i.d. data).
The excess ``E[CV(D_n)] - H(p)`` of a smoothed estimator is, to first order, the expected
KL divergence ``KL(p || T_hat)`` ~ ``(variance + squared bias) / p``. With variance ``O(1/n)`` and
bias ``b_n``, ``E[CV(D_n)] = H(p) + c/n + O(b_n^2)``, so
``<zeta_hat> = E CV(D_{n-k}) - E CV(D_n) ~ k * d/dn (c/n + b_n^2)``:

* ``b_n = O(n^{-1/2})`` (any pseudo-count ``a(n) = O(sqrt n)``) gives ``<zeta_hat> = O(1/n^2)``:
  Lemma 1's *rate* holds, but its constant is no longer the Dirichlet ``k*C1``.
* ``b_n ~ n^{-beta}`` with ``beta < 1/2`` (pseudo-count ``a(n) ~ n^gamma``, ``gamma > 1/2``) gives
  ``<zeta_hat> ~ n^{-1-2 beta}``, slower than ``1/n^2``: Lemma 1 fails.
* Lemma 2 (small ``|<zeta_hat>|`` implies small model error) needs consistency: ``T_hat -> p``.
  A learner with ``a(n)/n -> 0`` is consistent; one that keeps a fixed share of a wrong
  distribution, or ignores the data, is not.

The classes:

:class:`AddConstantLearner`
    ``T_hat(j) = (c_j + a(n)) / (n + S a(n))`` with a rule for ``a(n)``: a number, ``"laplace"``
    (1), ``"jeffreys"`` (1/2), ``"perks"`` (1/S), ``"minimax"`` (``sqrt(n)/S``, the minimax
    estimator for squared error), ``("power", c, gamma)`` (``c n^gamma``) or a callable
    ``a(n, S)``. Lemma 1's rate holds for the constant rules and for ``"minimax"``
    (``gamma = 1/2``, the boundary case: the bias is ``O(n^{-1/2})``, its square ``O(1/n)``);
    it fails for ``("power", c, gamma)`` with ``gamma > 1/2``. Lemma 2 holds for ``gamma < 1``.
    Caveat, measured: when ``p`` has a zero-probability successor the pseudo-count put there is mass
    lost from the support, and ``-log(1 - m) ~ m`` is *linear* in it; with ``"minimax"`` that is
    ``~ n^{-1/2}``, so ``<zeta_hat> ~ n^{-3/2}`` and Lemma 1 fails (fitted exponent -1.55 on
    ``p = (0.7, 0.3, 0)``, n = 12..6144, exact), while it holds on full-support ``p`` (-1.87, -1.91).
    Lemma 1 on a sparse ``p`` needs the off-support mass to be ``O(1/n)``, i.e. ``a(n) = O(1)``.
:class:`ShrinkageLearner`
    James-Stein shrinkage of the maximum-likelihood estimate towards the uniform distribution with
    the data-driven intensity of Hausser & Strimmer (2009), ``lambda = (1 - sum theta^2) /
    ((n - 1) sum (1/S - theta)^2)`` clipped to ``[floor(n), 1]``. ``lambda = O(1/n)``, so the bias is
    ``O(1/n)``: Lemma 1's rate and Lemma 2 should hold. The floor (default ``1/(n + 1)``) keeps
    every probability positive: with ``floor=0`` (the pure Hausser-Strimmer rule) leaving out a
    singleton next to a point mass gives ``lambda = 0``, a zero probability and an infinite LOO loss
    with positive probability, so the moments the lemmas speak of do not exist. Measured: Lemma 3
    (the alpha-delta calibration of ``zeta``) *fails* for it at moderate n where it holds for the
    Dirichlet learner: false-known rate 0.09 > delta = 0.05 at n = 32 for ``p = (0.5, 0.3, 0.2)``,
    k = 2 (exact): its data-driven intensity makes ``zeta_hat`` of a dataset small when the data
    look uniform, whatever ``<zeta_hat>`` is.
:class:`GoodTuringLearner`
    Good-Turing missing mass: the unseen successors share ``M = (N1 + 1) / (n + 2)`` uniformly
    (``N1`` = number of successors seen exactly once; the ``+1, +2`` keep ``M`` in ``(0, 1)``), the
    seen ones get ``(1 - M) c_j / n``; no missing mass when every successor was seen. Consistent
    (``M -> 0``) with ``O(1/n)`` bias on the support: Lemma 1's rate and Lemma 2 should hold.
    Its LOO losses are always finite (the refit without a singleton puts ``M > 0`` on it).
    Measured: passes every check of ``check_learner`` at the quick budget.

Deliberately broken learners for demonstrations live in the tests and notebook 04; see
``tests/test_learner_checks.py``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from zeta_theory.tags import Tags
from zeta_theory.validation import check_counts, check_real, short_repr

__all__ = ["PSEUDO_COUNT_RULES", "AddConstantLearner", "GoodTuringLearner", "ShrinkageLearner"]

#: Named pseudo-count rules of :class:`AddConstantLearner`: ``a(n, S)``.
PSEUDO_COUNT_RULES: dict[str, Callable[[np.ndarray, int], np.ndarray]] = {
    "laplace": lambda n, S: np.ones_like(n),
    "jeffreys": lambda n, S: np.full_like(n, 0.5),
    "perks": lambda n, S: np.full_like(n, 1.0 / S),
    "minimax": lambda n, S: np.sqrt(n) / S,
}


def _uniform_where(mask: np.ndarray, probs: np.ndarray) -> np.ndarray:
    S = probs.shape[-1]
    return np.where(mask[..., None], 1.0 / S, probs)


class AddConstantLearner:
    """Add-``a(n)`` estimator ``T_hat(j) = (c_j + a(n)) / (n + S a(n))`` with a data-dependent constant.

    Parameters
    ----------
    rule : float, str, tuple or callable
        A pseudo-count ``a > 0`` (same as ``DirichletLearner(a)``); one of
        :data:`PSEUDO_COUNT_RULES`; ``("power", c, gamma)`` for ``a(n) = c n^gamma``; or a
        callable ``a(n, S)`` taking an array of sample sizes and returning pseudo-counts ``>= 0``.

    Notes
    -----
    Where ``n + S a(n) = 0`` (no data and no pseudo-count) the prediction is uniform. See the
    module docstring for when the lemmas hold.
    """

    def __init__(self, rule: Any = "minimax"):
        self.rule = rule
        if isinstance(rule, str):
            if rule not in PSEUDO_COUNT_RULES:
                raise ValueError(
                    f"rule={rule!r} must be a number, a callable, ('power', c, gamma) or one of "
                    f"{', '.join(map(repr, PSEUDO_COUNT_RULES))}"
                )
            self._fn = PSEUDO_COUNT_RULES[rule]
        elif isinstance(rule, tuple):
            if len(rule) != 3 or rule[0] != "power":
                raise ValueError(f"rule={rule!r} must be ('power', c, gamma)")
            c = check_real(rule[1], "c", low=0.0)
            g = check_real(rule[2], "gamma", low=0.0)
            self._fn = lambda n, S: c * n**g
        elif callable(rule):
            self._fn = rule
        else:
            a = check_real(rule, "rule", low=0.0)
            self._fn = lambda n, S: np.full_like(n, a)

    def __repr__(self) -> str:
        return f"AddConstantLearner(rule={short_repr(self.rule)})"

    def __zeta_tags__(self) -> Tags:
        """A count-based learner with no closed forms: leave-one-out by refitting ``predict``."""
        return Tags(predict=True, has_loss=True, has_learner=True)

    def pseudo_count(self, n: Any, S: int) -> np.ndarray:
        """``a(n)`` for an array of sample sizes."""
        n = np.asarray(n, dtype=np.float64)
        a = np.asarray(self._fn(n, S), dtype=np.float64)
        a = np.broadcast_to(a, n.shape)
        if not np.isfinite(a).all() or (a < 0).any():
            raise ValueError(f"rule={short_repr(self.rule)} gave a pseudo-count that is not finite and >= 0")
        return a

    def predict(self, counts: Any) -> np.ndarray:
        counts = check_counts(counts)
        S = counts.shape[-1]
        n = counts.sum(axis=-1)
        a = self.pseudo_count(n, S)
        den = n + S * a
        with np.errstate(invalid="ignore", divide="ignore"):
            out = (counts + a[..., None]) / den[..., None]
        return _uniform_where(den == 0, out)


class ShrinkageLearner:
    """James-Stein shrinkage towards uniform with the Hausser-Strimmer intensity.

    ``T_hat = lambda u + (1 - lambda) c / n`` with ``u = 1/S`` and
    ``lambda = clip((1 - sum_j theta_j^2) / ((n - 1) sum_j (u - theta_j)^2), floor(n), 1)``,
    ``theta = c / n``. ``lambda = 1`` (uniform) for ``n <= 1`` and when ``theta`` is uniform.

    Parameters
    ----------
    floor : float or callable, default ``"1/(n+1)"``
        Least intensity: a number in ``[0, 1]``, a callable ``floor(n)`` or the default string
        ``"1/(n+1)"``. ``floor=0`` is the pure Hausser-Strimmer estimator (infinite LOO losses
        possible; see the module docstring).
    """

    def __init__(self, floor: Any = "1/(n+1)"):
        self.floor = floor
        if floor == "1/(n+1)":
            self._floor = lambda n: 1.0 / (n + 1.0)
        elif callable(floor):
            self._floor = floor
        else:
            f = check_real(floor, "floor", low=0.0, high=1.0)
            self._floor = lambda n: np.full_like(n, f)

    def __repr__(self) -> str:
        return f"ShrinkageLearner(floor={short_repr(self.floor)})"

    def __zeta_tags__(self) -> Tags:
        """A count-based learner with no closed forms: leave-one-out by refitting ``predict``."""
        return Tags(predict=True, has_loss=True, has_learner=True)

    def intensity(self, counts: Any) -> np.ndarray:
        """The shrinkage intensity ``lambda`` per count vector."""
        counts = check_counts(counts)
        S = counts.shape[-1]
        n = counts.sum(axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            theta = counts / n[..., None]
            num = 1.0 - (theta**2).sum(axis=-1)
            den = (n - 1.0) * ((1.0 / S - theta) ** 2).sum(axis=-1)
            lam = num / den
        lam = np.where((n <= 1) | ~(den > 0) | ~np.isfinite(lam), 1.0, lam)
        lo = np.broadcast_to(np.asarray(self._floor(n), dtype=np.float64), n.shape)
        return np.clip(np.maximum(lam, lo), 0.0, 1.0)

    def predict(self, counts: Any) -> np.ndarray:
        counts = check_counts(counts)
        S = counts.shape[-1]
        n = counts.sum(axis=-1)
        lam = self.intensity(counts)[..., None]
        with np.errstate(invalid="ignore", divide="ignore"):
            theta = counts / n[..., None]
        theta = np.where((n == 0)[..., None], 1.0 / S, theta)
        return lam / S + (1.0 - lam) * theta


class GoodTuringLearner:
    """Good-Turing missing mass spread uniformly over the unseen successors.

    With ``U`` unseen successors (``c_j = 0``) and ``N1`` successors seen once,
    ``M = (N1 + 1) / (n + 2)`` if ``U > 0`` else 0; ``T_hat(j) = M / U`` for unseen ``j`` and
    ``(1 - M) c_j / n`` for seen ``j``. Uniform when ``n = 0``.
    """

    def __repr__(self) -> str:
        return "GoodTuringLearner()"

    def __zeta_tags__(self) -> Tags:
        """A count-based learner with no closed forms: leave-one-out by refitting ``predict``."""
        return Tags(predict=True, has_loss=True, has_learner=True)

    def missing_mass(self, counts: Any) -> np.ndarray:
        counts = check_counts(counts)
        n = counts.sum(axis=-1)
        unseen = (counts == 0).sum(axis=-1)
        n1 = (counts == 1).sum(axis=-1)
        return np.where(unseen > 0, (n1 + 1.0) / (n + 2.0), 0.0)

    def predict(self, counts: Any) -> np.ndarray:
        counts = check_counts(counts)
        n = counts.sum(axis=-1)
        unseen = counts == 0
        U = unseen.sum(axis=-1)
        M = self.missing_mass(counts)
        with np.errstate(invalid="ignore", divide="ignore"):
            seen_part = (1.0 - M)[..., None] * counts / n[..., None]
            unseen_part = (M / U)[..., None]
        out = np.where(unseen, unseen_part, seen_part)
        return _uniform_where(n == 0, out)
