"""Statistics behind the verdicts: weighted moments with standard errors, ratio CIs, one-sided
tests, Clopper-Pearson intervals, WLS slopes and Holm's step-down correction.

Conventions. For an exact sample (``w`` = probabilities) every estimate has standard error 0 and a
"test" is a comparison: p-value 0 when the bound is violated beyond a floating-point tolerance,
1 otherwise. For a Monte-Carlo sample (``w is None``) standard errors come from the sample.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "REL_TOL",
    "Estimate",
    "Fit",
    "binom_p_greater",
    "clopper_pearson",
    "expanded_percentile_level",
    "holm",
    "ks_normal",
    "least_squares",
    "mean",
    "p_greater",
    "proportion",
    "scipy_stats",
    "var_ratio",
    "variance",
    "wls_fit",
    "z_quantile",
]


class _LazyModule:
    """A module imported on the first attribute read (``scipy_stats.norm``)."""

    def __init__(self, name: str) -> None:
        self._name = name

    def __getattr__(self, attr: str) -> Any:
        return getattr(importlib.import_module(self._name), attr)  # lazy: see scipy_stats


#: ``scipy.stats``, imported on first use: it costs 0.3-0.4 s to import, and a command that computes
#: none of these statistics (``zeta-verify experiments``, ``--help``) should not pay for it
scipy_stats = _LazyModule("scipy.stats")
_sps = scipy_stats

#: relative tolerance for exact comparisons (floating point, not statistics)
REL_TOL = 1e-9


@dataclass(frozen=True)
class Estimate:
    """A value with its standard error (0 when exact) and whether it is exact."""

    value: float
    se: float
    exact: bool

    def ci(self, level: float = 0.95) -> tuple[float, float]:
        if self.exact or not math.isfinite(self.se):
            return (self.value, self.value) if self.exact else (-math.inf, math.inf)
        z = _sps.norm.ppf(0.5 + level / 2)
        return (self.value - z * self.se, self.value + z * self.se)

    def upper(self, alpha: float) -> float:
        """One-sided upper confidence bound at level ``1 - alpha``."""
        if self.exact:
            return self.value
        return self.value + z_quantile(alpha) * self.se

    def lower(self, alpha: float) -> float:
        if self.exact:
            return self.value
        return self.value - z_quantile(alpha) * self.se


def z_quantile(alpha: float) -> float:
    """``Phi^{-1}(1 - alpha)``."""
    return float(_sps.norm.isf(alpha))


def _finite(x: np.ndarray, w: np.ndarray | None) -> bool:
    if w is None:
        return bool(np.isfinite(x).all())
    return bool(np.isfinite(x[w > 0]).all())


def mean(x: np.ndarray, w: np.ndarray | None) -> Estimate:
    """Mean under the sample's law (nan or +-inf propagate; never hidden)."""
    if w is not None:
        pos = w > 0
        with np.errstate(all="ignore"):
            v = float(np.sum(w[pos] * x[pos]))
        return Estimate(v, 0.0, True)
    with np.errstate(all="ignore"):
        v = float(np.mean(x))
        se = float(np.std(x, ddof=1) / math.sqrt(len(x))) if len(x) > 1 else math.inf
    return Estimate(v, se, False)


def variance(x: np.ndarray, w: np.ndarray | None) -> Estimate:
    """Variance, with a standard error from the fourth central moment for Monte-Carlo."""
    if not _finite(x, w):
        return Estimate(math.nan, math.nan, w is not None)
    if w is not None:
        m = float(np.sum(w * x))
        return Estimate(float(np.sum(w * (x - m) ** 2)), 0.0, True)
    R = len(x)
    d = x - x.mean()
    v = float(np.sum(d * d) / (R - 1))
    m4 = float(np.mean(d**4))
    se = math.sqrt(max(m4 - v * v, 0.0) / R)
    return Estimate(v, se, False)


def var_ratio(x: np.ndarray, y: np.ndarray, w: np.ndarray | None, factor: float = 1.0) -> Estimate:
    """``Var(x) / (factor * E[y])`` with a delta-method standard error (Monte-Carlo).

    Exact: the ratio itself. ``0/0`` (no variability and ``E[y] = 0``) is 0: the bound
    ``Var <= factor * E[y]`` holds with equality. ``v/0`` with ``v > 0`` is ``+inf``.
    Non-finite inputs give nan (the moments do not exist).
    """
    if not (_finite(x, w) and _finite(y, w)):
        return Estimate(math.nan, math.nan, w is not None)
    if w is not None:
        mx = float(np.sum(w * x))
        vx = float(np.sum(w * (x - mx) ** 2))
        my = float(np.sum(w * y)) * factor
        scale = max(1.0, float(np.max(np.abs(x)))) ** 2
        # both sides at rounding level (e.g. a learner whose CV is the same for every dataset):
        # 0/0, not a ratio of two rounding errors
        tiny = (64 * np.finfo(float).eps) ** 2 * scale
        if vx <= tiny and my <= tiny:
            return Estimate(0.0, 0.0, True)
        if my <= 0.0:
            return Estimate(0.0 if vx <= 1e-13 * scale else math.inf, 0.0, True)
        return Estimate(vx / my, 0.0, True)
    R = len(x)
    u = (x - x.mean()) ** 2 * (R / (R - 1))
    v = y * factor
    mu, mv = float(u.mean()), float(v.mean())
    tiny = (64 * np.finfo(float).eps) ** 2 * max(1.0, float(np.max(np.abs(x)))) ** 2
    if mu <= tiny and mv <= tiny:  # rounding level on both sides: 0/0
        return Estimate(0.0, 0.0, False)
    if mv <= 0.0:  # every sampled nu is 0: the ratio is 0 (no variability) or +inf
        return Estimate(0.0 if mu == 0 else math.inf, 0.0, False)
    r = mu / mv
    cu = np.cov(np.vstack([u, v]))
    var_r = (cu[0, 0] - 2 * r * cu[0, 1] + r * r * cu[1, 1]) / (mv * mv * R)
    return Estimate(r, math.sqrt(max(var_r, 0.0)), False)


def proportion(mask: np.ndarray, w: np.ndarray | None) -> tuple[float, int, int]:
    """``(P(event), count, replicates)``; for exact samples count/replicates are 0."""
    if w is not None:
        return float(np.sum(w[mask])), 0, 0
    return float(np.mean(mask)), int(np.sum(mask)), len(mask)


def clopper_pearson(count: int, total: int, alpha: float = 0.05) -> tuple[float, float]:
    """Two-sided Clopper-Pearson ("beta") interval at level ``1 - alpha`` (statsmodels)."""
    from statsmodels.stats.proportion import proportion_confint  # lazy: statsmodels is heavy

    lo, hi = proportion_confint(count, total, alpha=alpha, method="beta")
    return float(0.0 if np.isnan(lo) else lo), float(1.0 if np.isnan(hi) else hi)


def p_greater(est: Estimate, bound: float) -> float:
    """One-sided p-value of H0: true value <= bound, against H1: true value > bound.

    Exact estimates: 0 when the value exceeds ``bound`` beyond :data:`REL_TOL`, else 1.
    """
    if not math.isfinite(est.value):
        # +inf with no uncertainty (e.g. a variance over a mean of exactly 0) is a violation
        if est.value == math.inf and (est.exact or est.se == 0.0):
            return 0.0
        return 1.0
    if est.exact:
        return 0.0 if est.value > bound + REL_TOL * max(1.0, abs(bound)) else 1.0
    if est.se <= 0:
        return 0.0 if est.value > bound else 1.0
    return float(_sps.norm.sf((est.value - bound) / est.se))


def expanded_percentile_level(a: float, n: float) -> float:
    """The two-sided level of Hesterberg's expanded percentile interval (2015, "What teachers should
    know about the bootstrap") for a mean of ``n`` values (``n`` may be an effective number, not a
    whole one): quantiles at half of ``2 Phi(-sqrt(n / (n - 1)) t_{n-1, 1 - a/2})`` and one minus it,
    instead of ``a / 2``. A percentile interval of a mean of few skewed values is too narrow (its
    coverage is below nominal); the expansion restores it."""
    from scipy.special import ndtr, stdtrit  # lazy: scipy is heavy; import verify.stats stays light

    return float(2 * ndtr(-math.sqrt(n / (n - 1)) * stdtrit(n - 1, 1 - a / 2)))


def binom_p_greater(count: int, total: int, p0: float) -> float:
    """Exact binomial one-sided p-value of H0: rate <= p0."""
    if total == 0:
        return 1.0
    return float(_sps.binomtest(count, total, p0, alternative="greater").pvalue)


@dataclass(frozen=True)
class Fit:
    """A WLS fit ``y = X beta``: coefficient of interest, its CI, the points used."""

    slope: float
    ci: tuple[float, float]
    se: float
    n_points: int
    params: tuple[float, ...]


def wls_fit(
    x: np.ndarray,
    y: np.ndarray,
    se: np.ndarray | None = None,
    *,
    extra: np.ndarray | None = None,
    level: float = 0.95,
    coef: int = 1,
) -> Fit:
    """WLS of ``y`` on ``[1, x (, extra)]``; the reported coefficient is that of ``x``
    (``coef=0``: the intercept's).

    With standard errors ``se`` of ``y`` (Monte-Carlo) the weights are ``1/se^2`` and the
    residual scale is estimated from the fit but never taken below 1 (so the CI is at least as wide
    as the sampling error alone); without them (exact values) ordinary least squares, whose CI
    measures how far the points are from the fitted power law. The fit is statsmodels' WLS / OLS
    computed directly (:func:`least_squares`: the same pseudo-inverse, without its per-call set-up).
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    cols = [np.ones_like(x), x] + ([np.asarray(extra, float)] if extra is not None else [])
    X = np.column_stack(cols)
    npts = len(x)
    if npts < X.shape[1] + 1 - (1 if se is not None else 0) or npts < 2:
        return Fit(math.nan, (math.nan, math.nan), math.nan, npts, ())
    dof = npts - X.shape[1]
    if se is not None:
        wts = 1.0 / np.maximum(np.asarray(se, float), 1e-300) ** 2
        params, ncov, rss = least_squares(X, y, wts)
        scale = max(1.0, rss / dof) if dof > 0 else 1.0
        b, s = float(params[coef]), float(math.sqrt(ncov[coef, coef] * scale))
        q = _sps.t.ppf(0.5 + level / 2, dof) if dof > 0 else _sps.norm.ppf(0.5 + level / 2)
    else:
        params, ncov, rss = least_squares(X, y)
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = np.float64(rss) / dof  # inf or nan without residual degrees of freedom, as statsmodels'
        b, s = float(params[coef]), float(np.sqrt(ncov[coef, coef] * scale))
        q = _sps.t.ppf(0.5 + level / 2, dof)
    return Fit(b, (b - q * s, b + q * s), s, npts, tuple(float(v) for v in params))


def least_squares(
    X: np.ndarray, y: np.ndarray, weights: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, float]:
    """Weighted least squares as statsmodels' ``WLS(y, X, weights).fit()`` computes it: the rows
    scaled by ``sqrt(weights)``, ``params = pinv(Xw) yw``, the normalised covariance
    ``pinv(Xw) pinv(Xw)^T`` (times the residual scale: the parameters' covariance) and the weighted
    residual sum of squares. ``weights=None``: ordinary least squares."""
    X = np.asarray(X, float)
    y = np.asarray(y, float)
    if weights is not None:
        sw = np.sqrt(np.asarray(weights, float))
        X, y = X * sw[:, None], y * sw
    pinv = np.linalg.pinv(X, rcond=1e-15)
    params = pinv @ y
    resid = y - X @ params
    return params, pinv @ pinv.T, float(resid @ resid)


def holm(pvalues, alpha: float, *, statsmodels: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Holm's step-down correction: ``(reject, adjusted p-values)``.

    ``statsmodels=True`` calls ``statsmodels.stats.multitest.multipletests(method="holm")``
    (used once per run, over all checks). Inside a check the same step-down is computed here:
    statsmodels' Holm branch runs ``gc.collect()`` on every call, which costs ~0.1 s in a process
    holding many objects (hypothesis search); ``tests/test_checks.py`` checks both agree.
    """
    pv = np.asarray(list(pvalues), float)
    if pv.size == 0:
        return np.zeros(0, bool), np.zeros(0)
    pv = np.where(np.isnan(pv), 1.0, pv)
    if statsmodels:
        from statsmodels.stats.multitest import multipletests  # lazy: statsmodels is heavy

        reject, adj, _, _ = multipletests(pv, alpha=alpha, method="holm")
        return reject, adj
    m = pv.size
    order = np.argsort(pv, kind="mergesort")
    ps = pv[order]
    adj_sorted = np.minimum(1.0, np.maximum.accumulate(ps * np.arange(m, 0, -1)))
    notreject = ps > alpha / np.arange(m, 0, -1)
    first = np.flatnonzero(notreject)
    rej_sorted = np.ones(m, bool)
    if first.size:
        rej_sorted[first[0] :] = False
    reject = np.empty(m, bool)
    adj = np.empty(m)
    reject[order] = rej_sorted
    adj[order] = adj_sorted
    return reject, adj


def ks_normal(x: np.ndarray, w: np.ndarray | None, sigma: float) -> float:
    """Kolmogorov distance between the (weighted) law of ``x`` and ``N(0, sigma^2)``."""
    if sigma <= 0 or len(x) == 0:
        return math.nan
    order = np.argsort(x, kind="stable")
    xs = x[order]
    ws = np.full(len(x), 1.0 / len(x)) if w is None else w[order] / w.sum()
    # merge ties
    uniq, idx = np.unique(xs, return_index=True)
    cw = np.add.reduceat(ws, idx)
    F = np.cumsum(cw)
    Fm = F - cw
    G = _sps.norm.cdf(uniq / sigma)
    return float(np.max(np.maximum(np.abs(F - G), np.abs(Fm - G))))
