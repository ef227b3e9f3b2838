"""Samplers: the distribution of the estimators over random data ``D`` for one case and one n.

Two ways to get it, chosen automatically per (case, n) and recorded in every result:

* **exact** — enumerate every pair of count vectors ``head ~ Mult(n-k, p)``,
  ``tail ~ Mult(k, p)`` over the support of ``p`` with its multinomial probability (the core's
  ``zeta_theory.exact.count_vectors``, which ``zeta_theory.exact.moments`` enumerates too), and
  evaluate the core estimators on all of them at once. This gives the full joint law of
  ``(zeta_hat, CV, nu, ||T_hat - T||_1)`` per dataset, which the joint events of eq. 12 and
  Lemma 3 need (``zeta_theory.exact.moments`` gives the moments; the tests check that both agree).
* **mc** — draw ``head`` and ``tail`` counts directly (never sequences), vectorised over
  replicates in chunks; every statistic then carries a standard error.

A case with a progress estimator (``case.estimator``, the core ``ProgressEstimator`` protocol) is
evaluated through it: ``zeta_hat`` and ``nu`` from ``estimate(head, tail)``, ``cv`` (and
``cv_head``) from its optional ``loss`` (NaN without one), ``l1`` and ``dev`` from its optional
``learner`` (NaN without one); its Monte-Carlo samples carry the paper's estimator with
``DirichletLearner(case.prior_vector)`` on the same data as control variate.

For the core ``DirichletLearner`` the per-successor LOO loss depends on ``c_j`` alone, so the means
``<CV_m>`` and ``<||T_hat - T||_1>`` are sums over binomial marginals (:func:`dirichlet_marginal`):
exact at any n in O(n S). Lemma 1 and Lemma 2 use them for the Dirichlet learner, whatever the n.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from verify.cases import Budget, Case
from verify.stats import Estimate, ks_normal, mean
from verify.stats import scipy_stats as sps  # scipy.stats on first use
from zeta_theory import DirichletLearner, cv_and_variance, cv_loss
from zeta_theory.exact import compositions, count_vectors
from zeta_theory.exact import enumeration_size as _core_enumeration_size
from zeta_theory.validation import as_rng, short_repr

__all__ = [
    "MarginalMoments",
    "Sample",
    "SampleCache",
    "compositions",  # zeta_theory.exact.compositions, re-exported
    "control_variate_mean",
    "dirichlet_marginal",
    "exact_sample",
    "mc_sample",
    "sample",
    "support_enumeration_size",
]


#: Number of (head, tail) pairs over the support of ``p`` (the core's count).
support_enumeration_size = _core_enumeration_size


@dataclass
class Sample:
    """Per-dataset values of the estimators for one (case, n), exact or Monte-Carlo.

    ``w`` holds the probabilities of the enumerated datasets (exact) or is None (Monte-Carlo,
    equal weights). Arrays: ``zeta_hat``, ``cv`` (of D), ``cv_head`` (of D^{-k}), ``nu`` (of D),
    ``l1`` (``||T_hat(D) - p||_1``); ``dev`` = ``sqrt(n) (T_hat(D) - p)`` (for Monte-Carlo only on
    the first chunk, at most 50 000 rows, with its own weights ``dev_w``).
    """

    n: int
    k: int
    method: str
    size: int
    w: np.ndarray | None
    zeta_hat: np.ndarray
    cv: np.ndarray
    cv_head: np.ndarray
    nu: np.ndarray
    l1: np.ndarray
    dev: np.ndarray
    dev_w: np.ndarray | None = None
    zeta_ref: np.ndarray | None = None  # control variate: zeta_hat of DirichletLearner(case.prior)
    l1_ref: np.ndarray | None = None  # control variate: its L1 error

    @property
    def exact(self) -> bool:
        return self.method == "exact"


def _evaluate(
    head: np.ndarray,
    tail: np.ndarray,
    learner,
    p: np.ndarray,
    n: int,
    head_index=None,
    cv_head=None,
    want_dev: bool = True,
):

    full = head + tail
    with np.errstate(all="ignore"):
        if cv_head is None:
            cvh = np.asarray(cv_loss(head, learner), dtype=float)
        else:
            cvh = cv_head[head_index]
        cv, nu = (np.asarray(x, dtype=float) for x in cv_and_variance(full, learner))
        z = cvh - cv
        pred = np.asarray(learner.predict(full), dtype=float)
        l1 = np.abs(pred - p).sum(-1)
        dev = math.sqrt(n) * (pred - p) if want_dev else None
    return z, cv, cvh, nu, l1, dev


def _evaluate_estimator(head: np.ndarray, tail: np.ndarray, estimator, p: np.ndarray, n: int, want_dev: bool = True):
    """:func:`_evaluate` through a progress estimator: ``(zeta_hat, cv, cv_head, nu, l1, dev)``."""
    full = head + tail
    shape = head.shape[:-1]
    with np.errstate(all="ignore"):
        out = estimator.estimate(head, tail)
        if not (isinstance(out, tuple) and len(out) == 2):
            raise TypeError(f"estimate(head, tail) must return a pair (zeta_hat, nu), got {short_repr(out)}")
        z, nu = (np.asarray(x, dtype=float) for x in out)
        if z.shape != shape or nu.shape != shape:
            raise ValueError(
                f"estimate(head, tail) for counts of shape {head.shape} returned zeta_hat of shape {z.shape} "
                f"and nu of shape {nu.shape}; both must have shape {shape}"
            )
        loss = getattr(estimator, "loss", None)
        nan = np.full(shape, np.nan)
        cv = np.asarray(loss(full), dtype=float) if callable(loss) else nan
        cvh = np.asarray(loss(head), dtype=float) if callable(loss) else nan
        learner = getattr(estimator, "learner", None)
        if learner is not None:
            pred = np.asarray(learner.predict(full), dtype=float)
            l1 = np.abs(pred - p).sum(-1)
            dev = math.sqrt(n) * (pred - p) if want_dev else None
        else:
            l1 = nan
            dev = np.full(head.shape, np.nan) if want_dev else None
    return z, cv, cvh, nu, l1, dev


def exact_sample(case: Case, n: int, *, chunk_pairs: int = 250_000) -> Sample:
    """Enumerate all (head, tail) pairs over the support of ``p`` (see the module docstring)."""
    p = np.asarray(case.p)
    k = case.k
    H, wh = count_vectors(p, n - k)
    T, wt = count_vectors(p, k)
    S = len(p)
    learner = case.get_learner()

    est = case.estimator
    with np.errstate(all="ignore"):
        cvh_unique = None if est is not None else np.asarray(cv_loss(H, learner), dtype=float)
    # sqrt(n)(T_hat - p) per dataset is only needed without the Dirichlet closed forms
    keep_dev = not case.is_dirichlet
    # evaluate in chunks of heads so that peak memory stays ~ chunk_pairs rows of temporaries
    parts: dict[str, list] = {key: [] for key in ("z", "cv", "cvh", "nu", "l1", "dev", "w")}
    step = max(1, chunk_pairs // max(1, len(T)))
    for h0 in range(0, len(H), step):
        hs = np.arange(h0, min(len(H), h0 + step))
        hi = np.repeat(hs, len(T))
        ti = np.tile(np.arange(len(T)), len(hs))
        if est is not None:
            z, cv, cvh, nu, l1, dev = _evaluate_estimator(H[hi], T[ti], est, p, n, want_dev=keep_dev)
        else:
            z, cv, cvh, nu, l1, dev = _evaluate(
                H[hi], T[ti], learner, p, n, head_index=hi, cv_head=cvh_unique, want_dev=keep_dev
            )
        if keep_dev:
            parts["dev"].append(dev)
        for key, val in zip(("z", "cv", "cvh", "nu", "l1"), (z, cv, cvh, nu, l1)):
            parts[key].append(val)
        parts["w"].append((wh[hs, None] * wt[None, :]).ravel())
    z, cv, cvh, nu, l1, w = (np.concatenate(parts[key]) for key in ("z", "cv", "cvh", "nu", "l1", "w"))
    dev = np.concatenate(parts["dev"]) if keep_dev else np.zeros((0, S))
    w = w / w.sum()
    return Sample(n, k, "exact", len(w), w, z, cv, cvh, nu, l1, dev, w if keep_dev else None)


def mc_sample(case: Case, n: int, replicates: int, rng: np.random.Generator, chunk: int = 200_000) -> Sample:
    """``replicates`` datasets: head ~ Mult(n-k, p) and tail ~ Mult(k, p) drawn as counts.

    For a learner other than the core ``DirichletLearner``, and for an estimator, the same datasets
    are also scored by the paper's estimator with ``DirichletLearner(case.prior_vector)``
    (``zeta_ref``, ``l1_ref``): a control variate whose exact
    means are known from the binomial marginals (see :func:`control_variate_mean`).
    """
    p = np.asarray(case.p)
    learner = case.get_learner()
    ref = None
    if not case.is_dirichlet:
        ref = DirichletLearner(case.prior_vector)
    keys = ("z", "cv", "cvh", "nu", "l1", "zr", "lr")
    out: dict[str, list] = {key: [] for key in keys}
    dev = None
    done = 0
    while done < replicates:
        m = min(chunk, replicates - done)
        head = rng.multinomial(n - case.k, p, size=m).astype(float)
        tail = rng.multinomial(case.k, p, size=m).astype(float)
        if case.estimator is not None:
            z, cv, cvh, nu, l1, d = _evaluate_estimator(head, tail, case.estimator, p, n, want_dev=dev is None)
        else:
            z, cv, cvh, nu, l1, d = _evaluate(head, tail, learner, p, n, want_dev=dev is None)
        vals = [z, cv, cvh, nu, l1]
        if ref is not None:
            zr, _, _, _, lr, _ = _evaluate(head, tail, ref, p, n, want_dev=False)
            vals += [zr, lr]
        for key, val in zip(keys, vals):
            out[key].append(val)
        if dev is None:
            dev = d[:50_000].copy()  # not a view that keeps the whole chunk alive
        done += m
    cat = {key: np.concatenate(v) if v else None for key, v in out.items()}
    # with replicates >= 1 (every budget's) the loop ran: the estimators' lists are not empty and
    # dev is set (only "zr" and "lr" stay empty, without a reference learner)
    return Sample(
        n,
        case.k,
        "mc",
        replicates,
        None,
        cast(np.ndarray, cat["z"]),
        cast(np.ndarray, cat["cv"]),
        cast(np.ndarray, cat["cvh"]),
        cast(np.ndarray, cat["nu"]),
        cast(np.ndarray, cat["l1"]),
        cast(np.ndarray, dev),
        None,
        zeta_ref=cat["zr"],
        l1_ref=cat["lr"],
    )


def control_variate_mean(x: np.ndarray, ref: np.ndarray | None, ref_mean: float):
    """Monte-Carlo mean of ``x`` with control variate ``ref`` of known mean ``ref_mean``.

    ``x - beta (ref - ref_mean)`` with ``beta = cov(x, ref) / var(ref)`` estimated from the sample
    (bias O(1/R)); its standard error replaces the plain one. Falls back to the plain mean when
    there is no usable reference (None, non-finite, or no variance).
    """

    plain = mean(x, None)
    if ref is None or not (np.isfinite(ref).all() and np.isfinite(x).all() and math.isfinite(ref_mean)):
        return plain
    vr = float(np.var(ref))
    if vr <= 0:
        return plain
    beta = float(np.mean((x - x.mean()) * (ref - ref.mean()))) / vr
    y = x - beta * (ref - ref_mean)
    est = mean(y, None)
    if est.se >= plain.se:
        return plain
    # a perfectly correlated reference gives se 0: keep a floor at rounding level
    return Estimate(est.value, max(est.se, 1e-13 * abs(est.value) + 1e-300), False)


def sample(case: Case, n: int, budget: Budget, rng: np.random.Generator) -> Sample:
    """Exact when the enumeration fits ``budget.max_enumeration``, Monte-Carlo otherwise."""
    if support_enumeration_size(case.p, n, case.k) <= budget.max_enumeration:
        return exact_sample(case, n)
    return mc_sample(case, n, budget.mc_replicates, rng, budget.chunk)


@dataclass(frozen=True)
class MarginalMoments:
    """Exact Dirichlet-learner quantities from binomial marginals (any n)."""

    n: int
    k: int
    mean_cv: float
    mean_cv_head: float
    mean_zeta_hat: float
    mean_l1_error: float
    ks_normal: float  # largest KS distance of sqrt(n)(T_hat_j - p_j) to N(0, p_j(1-p_j))


def _mean_cv_marginal(p: np.ndarray, a: np.ndarray, m: int) -> float:
    A = float(a.sum())
    total = 0.0
    c = np.arange(1, m + 1, dtype=float)
    js = np.flatnonzero(p > 0)
    with np.errstate(all="ignore"):
        pms = sps.binom.pmf(c, m, p[js, None])  # one call: row i is successor js[i]'s marginal
        for i, j in enumerate(js):
            pm = pms[i]
            ell = -np.log((c - 1 + a[j]) / (m - 1 + A))
            keep = pm > 0
            total += float(np.sum(pm[keep] * c[keep] * ell[keep]))
    return total / m


def dirichlet_marginal(p, prior, n: int, k: int) -> MarginalMoments:
    """Exact ``<CV>``, ``<zeta_hat>``, ``<||T_hat - p||_1>`` and the normality distance for a
    Dirichlet learner, from the binomial marginals ``c_j ~ Bin(n, p_j)``.

    Valid because the Dirichlet LOO loss of successor j is ``-log((c_j - 1 + a_j)/(n - 1 + A))``,
    a function of ``c_j`` only, and ``T_hat_j = (c_j + a_j)/(n + A)``.
    """
    p = np.asarray(p, dtype=float)
    a = np.broadcast_to(np.asarray(prior, dtype=float), p.shape)
    A = float(a.sum())
    cv_n = _mean_cv_marginal(p, a, n)
    cv_h = _mean_cv_marginal(p, a, n - k)
    c = np.arange(0, n + 1, dtype=float)
    l1 = 0.0
    ks = 0.0
    pms = sps.binom.pmf(c, n, p[:, None])  # one call: row j is successor j's marginal
    for j in range(len(p)):
        pm = pms[j]
        that = (c + a[j]) / (n + A)
        l1 += float(np.sum(pm * np.abs(that - p[j])))
        if 0 < p[j] < 1:
            ks = max(ks, ks_normal(math.sqrt(n) * (that - p[j]), pm, math.sqrt(p[j] * (1 - p[j]))))
    with np.errstate(invalid="ignore"):
        mz = cv_h - cv_n
    return MarginalMoments(n, k, cv_n, cv_h, float(mz), l1, ks)


@dataclass
class SampleCache:
    """Samples of one case, one per n, built on first use and shared by the checks of the case.

    Each n gets its own child generator of ``rng`` (spawned once, in grid order), so a sample does
    not depend on which claims are checked or in which order.
    """

    case: Case
    budget: Budget
    rng: Any = None
    _samples: dict = field(default_factory=dict)
    _marginal: dict = field(default_factory=dict)

    def __post_init__(self) -> None:

        gen = as_rng(self.rng)
        self._children = dict(zip(self.case.n, gen.spawn(len(self.case.n))))

    def get(self, n: int) -> Sample:
        if n not in self._samples:
            self._samples[n] = sample(self.case, n, self.budget, self._children[n])
        return self._samples[n]

    def marginal(self, n: int) -> MarginalMoments:
        if n not in self._marginal:
            self._marginal[n] = dirichlet_marginal(self.case.p, self.case.prior_vector, n, self.case.k)
        return self._marginal[n]

    def method(self, n: int) -> str:
        return "exact" if support_enumeration_size(self.case.p, n, self.case.k) <= self.budget.max_enumeration else "mc"
