"""Example progress estimators beyond the paper's, for exercising the lemma checks.

Each implements the :class:`~zeta_theory.progress.ProgressEstimator` protocol: ``estimate(head,
tail) -> (zeta_hat, nu)`` over the leading axes of ``(..., S)`` count arrays, with a ``learner``
attribute (default ``DirichletLearner(1.0)``: the model whose error Lemma 2 speaks of) and, where
the estimator is a difference of a loss of the data, ``loss(counts)`` (the loss whose variance
eq. 11 bounds by ``<nu>``). ``verify.check_estimator`` checks each against Lemma 1 (``<zeta_hat> =
O(1/n^2)``), eqs. 11-12 (variance against ``<nu>``), Lemma 2 and Lemma 3 (calibration of
``zeta_hat + alpha sqrt(nu)``). Notation: ``n`` samples, ``k`` in the tail, ``S`` successors, i.i.d.
data from ``p``; ``sigma^2`` the variance of a sample's loss (the varentropy of ``p`` for a
consistent learner). The paper's ``zeta_hat`` has ``Var zeta_hat ~ (k/n)^2 (sigma^2/(n-k) +
sigma^2/k) ~ k sigma^2 / n^2``, most of it from the ``k`` tail samples, and ``nu -> sigma^2``: eq.
12's bound ``2 <nu>`` is loose by a factor of order ``n^2 / k``.

What each should satisfy, and why (the measured verdicts are in docs/estimators.md):

:class:`InSampleEstimator`
    The paper's in-sample approximation, eq. 7 right-hand side: ``L(T_hat^{-k}; D) - L(T_hat; D)``,
    both models scored on all of D (no refit per sample), with the spread of the in-sample losses
    ``-log T_hat(s')`` over D as ``nu``. To second order it is ``KL(T_hat || T_hat^{-k})`` plus a
    term ``O(1/n^3)``, with ``T_hat - T_hat^{-k} ~ (k/n)(tail frequencies - T_hat)``, so
    ``<zeta_hat> ~ k (S - 1) / (2 n^2)``: Lemma 1's rate should hold (not its constant ``k C1``).
    ``Var L(T_hat; D) ~ sigma^2 / n`` and ``nu -> sigma^2``: eqs. 11 and 12 should hold loosely.
    Lemma 2: the Dirichlet learner is consistent. Lemma 3: the margin ``alpha sqrt(nu)`` is of
    order 1 against ``|<zeta_hat>| = O(1/n^2)``; only datasets with ``nu = 0`` (one successor seen)
    can be falsely known. Measured (``check_estimator``, quick, seed 0): passes every check that
    applies (exponents -1.97 to -2.01); ``Var zeta_hat`` decays like ``n^-4``, not ``n^-2``: the
    approximation holds for the mean, not dataset by dataset.
:class:`KFoldEstimator`
    K-fold cross-validation instead of leave-one-out (``folds`` a parameter; ``folds >= n`` is
    leave-one-out exactly). The folds are *stratified and deterministic* so that the estimate is a
    function of the counts: the samples sorted by successor are dealt round-robin to the folds
    (sample ``i`` of the sorted order to fold ``i mod K``), as a stratified K-fold without shuffling
    does. ``CV_K(D)`` scores each fold under the model fitted on the other folds; ``nu`` is the
    spread of those held-out losses (eq. 9's, with folds); ``loss`` is ``CV_K``. What to expect:
    a held-out fold has the frequencies of the training folds up to rounding, so ``CV_K(D)`` is
    close to an *in-sample* loss (that of a Dirichlet learner with pseudo-counts ``a K/(K-1)``),
    whose mean increases with n (``E L(T_hat; D_n) ~ H(p) - (S-1)/(2n)``), plus rounding terms of
    the same order ``1/n^2`` in ``zeta_hat`` that depend on ``n mod K`` and on the counts. So
    ``|<zeta_hat>| = O(1/n^2)`` as a bound, but its sign and ``n^2 <zeta_hat>`` change with
    ``n mod K``: on a geometric grid whose ``n mod K`` cycles, Lemma 1's check finds no stable
    exponent after the last sign change (inconclusive); on a grid with a fixed ``n mod K`` it can
    decide, and ``<zeta_hat>`` can then be *negative*: the estimator reports negative progress on
    average. Eqs. 11-12 should hold as for the paper's estimator (``nu`` is a spread of losses);
    Lemma 2 with the learner; Lemma 3 with room (the margin is of order 1). Measured (``folds=5``,
    quick, seed 0): Lemma 1's rate inconclusive on three of the four default rate cases, holds on
    the one whose grid is all multiples of 5 with ``n^2 <zeta_hat> -> -1.62``; everything else passes.
:class:`JackknifeEstimator`
    The paper's ``zeta_hat`` with a jackknife variance proxy instead of nu: ``zeta_hat`` is a
    two-sample statistic (head and tail), so ``nu`` is the grouped delete-one jackknife
    ``(m-1)/m sum_i (zeta_hat_(i) - mean)^2`` over the head's ``m = n - k`` samples plus the same
    over the tail's ``k``: meant as an estimate of ``Var zeta_hat`` itself (``~ k sigma^2 / n^2``),
    not of the spread of a loss, which would make Lemma 3's margin a real confidence bound. It
    should *not* satisfy eq. 12, and why is the point of the example: the delete-one jackknife
    assumes that each group enters through a smooth function of its *mean*; ``zeta_hat`` depends on
    its tail through a *sum* (deleting a tail sample shortens the tail rather than re-weighting it),
    so the tail term, which carries almost all of ``Var zeta_hat``, comes out ``((k-1)/k)^2`` times
    too small: 0 for ``k = 1``, a quarter for ``k = 2``. Predicted eq. 12 ratio ``Var zeta_hat / (2
    <nu>) ~ k^2 / (2 (k-1)^2)``: of order ``n`` for ``k = 1``, 2 for ``k = 2``, 1.125 for ``k = 3``,
    below 1 from ``k = 4``. Lemma 1 and Lemma 2 are those of the paper's ``zeta_hat``; it has no
    ``loss`` (eq. 11 does not apply). Measured (quick, seed 0): eq. 12 fails on every default rate
    case (k = 1; ratio 3853 at n = 32768 on ``p = (0.8, 0.2)``, first failing at n = 16); at
    n = 4096 the ratio is 1.99, 1.121, 0.8865, 0.6517 for k = 2, 3, 4, 8 (as predicted).
:class:`InformationGainEstimator`
    The information gain ``KL(T_hat(D) || T_hat(D^{-k}))`` between the models fitted on D and on
    ``D^{-k}`` (the Bayesian-surprise measure of progress), with the paper's ``nu(D)`` as variance
    proxy. ``KL ~ (1/2) sum_j (T_hat_j - T_hat^{-k}_j)^2 / T_hat_j`` gives ``<zeta_hat> ~ k (S - 1)
    / (2 n^2)``: Lemma 1's rate should hold; it is never negative, so ``|<zeta_hat>|`` has no sign
    change. ``Var zeta_hat = O(1/n^4)``: eq. 12 holds with room. Lemma 2: with the learner. It has no
    ``loss``. Measured (quick, seed 0): passes every check that applies (exponents -1.96 to -1.99).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from zeta_theory.estimators import _cv_nu_unchecked
from zeta_theory.learners import DirichletLearner, _neg_log, check_learner_object
from zeta_theory.progress import head_tail
from zeta_theory.tags import Tags
from zeta_theory.validation import check_counts, check_int, short_repr

__all__ = ["InSampleEstimator", "InformationGainEstimator", "JackknifeEstimator", "KFoldEstimator"]


def _row_sum(x: np.ndarray) -> np.ndarray:
    return x.sum(axis=-1)


class _WithLearner:
    """A learner attribute (default ``DirichletLearner(1.0)``), repr and equality by parameters."""

    learner: Any

    def __init__(self, learner: Any = None):
        self.learner = DirichletLearner(1.0) if learner is None else check_learner_object(learner)

    def _params(self) -> dict[str, Any]:
        return {"learner": self.learner}

    def __zeta_tags__(self) -> Tags:
        """An estimator with a learner; a loss when the class defines ``loss(counts)``."""
        return Tags(estimate=True, has_loss=callable(getattr(self, "loss", None)), has_learner=True)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f'{k}={v!r}' for k, v in self._params().items())})"

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and repr(other) == repr(self)

    def __hash__(self) -> int:
        return hash(repr(self))


def _predict(learner: Any, counts: np.ndarray) -> np.ndarray:
    return np.asarray(learner.predict(counts), dtype=np.float64)


def _scored(counts: np.ndarray, probs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(L, spread)``: the mean loss ``-(1/n) sum_j c_j log probs_j`` and the count-weighted
    variance of ``-log probs_j``; ``+inf`` for both where a seen successor has probability 0."""
    n = _row_sum(counts)
    present = counts > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        l = np.where(present, _neg_log(probs), 0.0)
        L = (counts * l).sum(axis=-1) / n
        dev = np.where(present, l - L[..., None], 0.0)
        spread = (counts * dev * dev).sum(axis=-1) / n
    inf = np.isinf(L)
    return L, np.where(inf, np.inf, spread)


class InSampleEstimator(_WithLearner):
    """Eq. 7, right-hand side: ``zeta_hat = L(T_hat^{-k}; D) - L(T_hat; D)``; ``nu`` the spread of
    the in-sample losses ``-log T_hat(s')`` over D; ``loss`` the in-sample loss (eq. 4).
    See the module docstring for the lemmas it should satisfy."""

    def estimate(self, head: Any, tail: Any) -> tuple[np.ndarray, np.ndarray]:
        h, t = head_tail(head, tail, self.learner)
        c = h + t
        L_full, nu = _scored(c, _predict(self.learner, c))
        L_head, _ = _scored(c, _predict(self.learner, h))
        with np.errstate(invalid="ignore"):
            return L_head - L_full, nu

    def loss(self, counts: Any) -> np.ndarray:
        c = check_counts(counts, "counts")
        return _scored(c, _predict(self.learner, c))[0]


def _fold_counts(counts: np.ndarray, folds: int) -> np.ndarray:
    """Counts per fold, shape (..., K, S): the samples sorted by successor dealt round-robin.

    Successor ``j`` holds sorted positions ``[s_j, s_j + c_j)`` (``s_j`` the counts before it);
    fold ``f`` gets the positions ``i = f mod K``, of which there are ``g(b) = floor((b - f + K -
    1) / K)`` below ``b``."""
    c = counts.astype(np.float64)
    start = np.cumsum(c, axis=-1) - c
    f = np.arange(folds, dtype=np.float64)[:, None]  # (K, 1)
    s = start[..., None, :]
    e = (start + c)[..., None, :]
    return np.floor((e - f + folds - 1) / folds) - np.floor((s - f + folds - 1) / folds)


class KFoldEstimator(_WithLearner):
    """Stratified K-fold cross-validation in place of leave-one-out: ``zeta_hat = CV_K(D^{-k}) -
    CV_K(D)``, ``nu`` the spread of the held-out losses, ``loss = CV_K``.

    Parameters
    ----------
    folds : int
        ``K >= 2``; a dataset of ``n <= K`` samples gets one sample per fold (leave-one-out).
    learner : Learner, optional
        Default ``DirichletLearner(1.0)``.
    """

    def __init__(self, folds: int = 5, learner: Any = None):
        self.folds = check_int(folds, "folds", low=2)
        super().__init__(learner)

    def _params(self) -> dict[str, Any]:
        return {"folds": self.folds, "learner": self.learner}

    def _cv(self, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        F = _fold_counts(counts, self.folds)  # (..., K, S)
        train = counts[..., None, :] - F
        probs = _predict(self.learner, train)
        n = _row_sum(counts)
        present = F > 0
        with np.errstate(invalid="ignore", divide="ignore"):
            l = np.where(present, _neg_log(probs), 0.0)
            cv = (F * l).sum(axis=(-2, -1)) / n
            dev = np.where(present, l - cv[..., None, None], 0.0)
            nu = (F * dev * dev).sum(axis=(-2, -1)) / n
        inf = np.isinf(cv)
        return cv, np.where(inf, np.inf, nu)

    def estimate(self, head: Any, tail: Any) -> tuple[np.ndarray, np.ndarray]:
        h, t = head_tail(head, tail, self.learner)
        cv_h, _ = self._cv(h)
        cv, nu = self._cv(h + t)
        with np.errstate(invalid="ignore"):
            return cv_h - cv, nu

    def loss(self, counts: Any) -> np.ndarray:
        c = check_counts(counts, "counts")
        if np.any(_row_sum(c) < 1):
            raise ValueError(f"counts={short_repr(counts)} must hold at least one sample in every dataset")
        return self._cv(c)[0]


class JackknifeEstimator(_WithLearner):
    """The paper's ``zeta_hat`` with the grouped delete-one jackknife estimate of its variance as
    ``nu`` (head and tail groups). See the module docstring: the tail term is ``((k-1)/k)^2`` of
    what it should be (0 for ``k = 1``), so the proxy underestimates ``Var zeta_hat``."""

    def _zh(self, h: np.ndarray, t: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            return _cv_nu_unchecked(h, self.learner, False)[0] - _cv_nu_unchecked(h + t, self.learner, False)[0]

    def _group(self, group: np.ndarray, deleted: np.ndarray) -> np.ndarray:
        """``(m-1)/m sum_i (theta_(i) - mean)^2`` from the per-successor deletions ``deleted``."""
        m = _row_sum(group)
        w = np.where(group > 0, group, 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            d = np.where(group > 0, deleted, 0.0)
            mean = (w * d).sum(axis=-1) / m
            dev = np.where(group > 0, d - mean[..., None], 0.0)
            out = (m - 1) / m * (w * dev * dev).sum(axis=-1)
        return np.where(m > 1, out, 0.0)

    def estimate(self, head: Any, tail: Any) -> tuple[np.ndarray, np.ndarray]:
        h, t = head_tail(head, tail, self.learner)
        S = h.shape[-1]
        eye = np.eye(S)
        zh = self._zh(h, t)
        # delete one sample of successor j from the head (where h_j > 0 and the head keeps one)
        h_del = h[..., None, :] - np.where((h > 0)[..., :, None], eye, 0.0)
        ok_h = (_row_sum(h_del) >= 1)[..., None]
        h_del = np.where(ok_h, h_del, h[..., None, :])
        z_head = self._zh(h_del, np.broadcast_to(t[..., None, :], h_del.shape))
        t_del = t[..., None, :] - np.where((t > 0)[..., :, None], eye, 0.0)
        z_tail = self._zh(np.broadcast_to(h[..., None, :], t_del.shape), t_del)
        nu = self._group(h, z_head) + self._group(t, z_tail)
        return zh, np.where(np.isfinite(zh), nu, np.inf)


class InformationGainEstimator(_WithLearner):
    """``zeta_hat = KL(T_hat(D) || T_hat(D^{-k}))``, the information gain of the last k samples,
    with the paper's ``nu(D)`` (eq. 9) as variance proxy. ``+inf`` where ``T_hat(D^{-k})`` puts 0 on
    a successor ``T_hat(D)`` predicts."""

    def estimate(self, head: Any, tail: Any) -> tuple[np.ndarray, np.ndarray]:
        h, t = head_tail(head, tail, self.learner)
        c = h + t
        q = _predict(self.learner, c)
        r = _predict(self.learner, h)
        with np.errstate(invalid="ignore", divide="ignore"):
            terms = np.where(q > 0, q * (np.log(q) - np.log(r)), 0.0)
        kl = terms.sum(axis=-1)
        _, nu = _cv_nu_unchecked(c, self.learner)
        return np.maximum(kl, 0.0), nu
