"""The claim checks: one small function per claim of the paper, each returning a :class:`CheckResult`.

In the spirit of scikit-learn's ``estimator_checks``: ``check_<claim>(case, *, budget, rng)`` can be
called alone; the claim registry (:mod:`verify.claims.registry`) maps claim names to them; :func:`run_checks` runs
the claims of a case on one shared :class:`~verify.samplers.SampleCache`. A check gathers its numbers (samples,
means, fits) and leaves the verdict to a pure ``decide_<claim>`` function of those numbers, which returns a
:class:`Decision`. Verdict rules (see each docstring):

* **exact** data (enumeration, or binomial marginals for the Dirichlet learner): the bound is
  compared directly (floating-point tolerance only): ``fails`` or ``holds``; ``inconclusive`` only
  when the quantity is undefined (infinite moments) or the grid does not reach the asymptotic regime.
* **Monte-Carlo** data: ``fails`` when the violation is significant at level ``budget.alpha``
  after Holm's correction over the grid points of the check; ``holds`` when every grid point's
  one-sided upper confidence bound (Bonferroni over the grid) is inside the bound; else
  ``inconclusive``. ``p_fail`` (the smallest Holm-adjusted p-value) lets a run correct across checks.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from verify.cases import Budget, Case, get_budget
from verify.claims.api import VERDICTS, CheckResult, Decision, apply_holm, claim_check, holm_outcome, run_claim_check
from verify.claims.registry import get_claim
from verify.reporting.numbers import format_number
from verify.samplers import SampleCache, control_variate_mean
from verify.stats import (
    REL_TOL,
    Estimate,
    Fit,
    binom_p_greater,
    clopper_pearson,
    holm,
    ks_normal,
    least_squares,
    mean,
    p_greater,
    proportion,
    var_ratio,
    variance,
    wls_fit,
    z_quantile,
)
from verify.stats import scipy_stats as sps  # scipy.stats on first use
from zeta_theory import asymptotics
from zeta_theory.estimators import MARGINS

__all__ = [
    "COVERAGE_ALPHAS",
    "LEMMA1_EXTRAP_TOL",
    "LEMMA1_SLOPE_TOL",
    "LEMMA2_FLOOR_SHARE",
    "LEMMA2_MIN_DECAY",
    "MIN_EXPECTED_COUNT",
    "PRIOR_N_FACTOR",
    "STABLE_SLOPE_TOL",
    "VERDICTS",
    "CheckResult",
    "ConstantExtension",
    "Decision",
    "Exponent",
    "FalseKnown",
    "apply_holm",
    "asymptotic_n_min",
    "check_eq11",
    "check_eq12",
    "check_lemma1",
    "check_lemma2",
    "check_lemma3",
    "check_progress_sign",
    "decide_grid",
    "decide_lemma1",
    "decide_lemma1_constant",
    "decide_lemma2",
    "decide_lemma3",
    "decide_progress_sign",
    "decide_variance_bound",
    "holm_outcome",
    "limit_matches_kc1",
    "run_checks",
]

#: Lemma 1: a fitted exponent above -2 + this on the asymptotic range counts as slower than n^-2.
LEMMA1_SLOPE_TOL = 0.25
#: Lemma 1: "holds" also needs the exponent extrapolated to n -> infinity (a fit with a 1/n correction
#: term, which absorbs the pre-asymptotic drift LEMMA1_SLOPE_TOL allows for) not to lie above -2 + this.
LEMMA1_EXTRAP_TOL = 0.05
#: Lemma 2: the model error must decay at least like n^-LEMMA2_MIN_DECAY on the upper grid.
LEMMA2_MIN_DECAY = 0.1
#: Lemma 2: "holds" is withheld when a fit e_n = e_inf + C n^-1/2 + D / n puts a floor e_inf > 0 (CI
#: above 0) under more than this share of the error at the largest n, while the error's last local
#: exponent is above -2 LEMMA2_MIN_DECAY (it flattens): an inconsistent learner whose error levels off
#: still decays on a finite grid. Without the flattening condition the truncated model misreads
#: consistent learners with large priors (n^-3/2 terms of order A^2) or slow rates as floors.
LEMMA2_FLOOR_SHARE = 0.25
#: Lemma 1: local exponents closer than this (plus 2 s.e.) to the last one form the asymptotic range.
STABLE_SLOPE_TOL = 0.25
#: Lemmas 1-2 are asymptotic: only n with n * (smallest non-zero p_j) >= this count (the usual
#: rule of thumb for the normal approximation of multinomial counts) can be in the asymptotic range.
MIN_EXPECTED_COUNT = 5.0
#: ... and, for the Dirichlet learner, n >= this times its total pseudo-count A: its expansion in 1/n
#: has corrections of relative order A/n, so a large prior keeps n ~ A pre-asymptotic (a prior of
#: 20 on 3 successors shows local exponents -1.58 below n = 256, -1.84 at 512, -1.96 at 1024).
PRIOR_N_FACTOR = 10.0


def asymptotic_n_min(case: Case) -> float:
    """Smallest n of the asymptotic regime: every supported successor expected >= 5 times and, for
    the Dirichlet learner, n >= 10 times its total pseudo-count."""
    p = np.asarray(case.p)
    n_min = MIN_EXPECTED_COUNT / float(p[p > 0].min())
    if case.learner_is_dirichlet:
        n_min = max(n_min, PRIOR_N_FACTOR * float(case.prior_vector.sum()))
    return n_min


# ----------------------------------------------------------------------------------------------
def _methods(rows) -> str:
    ms = sorted({r["method"] for r in rows})
    return "+".join(ms)


def _case_point(case: Case, **extra) -> dict[str, Any]:
    d = {
        "case": case.name,
        "p": list(case.p),
        "prior": list(case.prior) if isinstance(case.prior, tuple) else case.prior,
        "k": case.k,
    }
    d.update(extra)
    return d


def decide_grid(
    p_values: Sequence[float], upper_ok: Sequence[bool], undefined: Sequence[bool], alpha: float
) -> Decision:
    """The grid rule of the module docstring, shared by eqs. 11-12 and Lemma 3.

    One test per grid point: ``p_values`` of "the bound is violated there", ``upper_ok`` whether its
    (Bonferroni) upper confidence bound is inside the bound (exact: the value itself), ``undefined``
    whether the quantity does not exist there. ``fails`` when Holm at level ``alpha`` rejects some
    point; else ``inconclusive`` when some point is undefined; ``holds`` when every upper bound is
    inside; else ``inconclusive``. ``p_fail`` is the smallest adjusted p-value (1 for an empty grid).
    """
    reject, adj = holm(p_values, alpha)
    if reject.any():
        verdict = "fails"
    elif any(undefined):
        verdict = "inconclusive"
    elif all(upper_ok):
        verdict = "holds"
    else:
        verdict = "inconclusive"
    p_fail = float(np.min(adj)) if len(adj) else 1.0
    return Decision(
        verdict=verdict,
        reason=None,
        p_fail=p_fail,
        adjusted=tuple(float(a) for a in adj),
        rejected=tuple(bool(r) for r in reject),
    )


# ------------------------------------------------------------------------------------ lemma 1
def _core_c1(case: Case) -> float:

    return float(
        asymptotics.c1(np.asarray(case.p), case.prior_vector)
    )  # looked up at call time: the closed form under test


def _mean_rows(case: Case, cache: SampleCache):
    """<zeta_hat> and <||T_hat - T||_1> per n, exact (marginals / enumeration) or Monte-Carlo."""
    rows = []
    for n in case.n:
        if case.is_dirichlet:
            mm = cache.marginal(n)
            mz = Estimate(mm.mean_zeta_hat, 0.0, True)
            me = Estimate(mm.mean_l1_error, 0.0, True)
            ks = mm.ks_normal
            mcv = mm.mean_cv
            method = "exact-marginal"
        else:
            s = cache.get(n)
            if s.exact:
                mz = mean(s.zeta_hat, s.w)
                me = mean(s.l1, s.w)
            else:  # Dirichlet control variate with exact marginal means
                mm = cache.marginal(n)
                mz = control_variate_mean(s.zeta_hat, s.zeta_ref, mm.mean_zeta_hat)
                me = control_variate_mean(s.l1, s.l1_ref, mm.mean_l1_error)
            mcv = mean(s.cv, s.w).value
            p = np.asarray(case.p)
            ks = max(
                (ks_normal(s.dev[:, j], s.dev_w, math.sqrt(p[j] * (1 - p[j]))) for j in range(len(p)) if 0 < p[j] < 1),
                default=math.nan,
            )
            method = s.method
        # <zeta_hat> is a difference of two CVs: below this it is 0 up to rounding
        ztol = 64 * np.finfo(float).eps * max(1.0, abs(mcv)) if math.isfinite(mcv) else 0.0
        rows.append({"n": n, "method": method, "mz": mz, "me": me, "ks": ks, "ztol": ztol})
    return rows


def _asymptotic_range(ns, ests, alpha, n_min=0.0, ztols=None):
    """Indices of the asymptotic range of |<zeta_hat>|: after the last resolved sign change, where
    the local log-log exponent has stabilised. Also returns sign-change points and zero flags."""
    zq = z_quantile(alpha / 2)
    signs: list[int | None] = []
    ztols = ztols or [0.0] * len(ests)
    for e, zt_ in zip(ests, ztols):
        v = e.value
        if not math.isfinite(v):
            signs.append(None)
        elif e.exact:
            signs.append(0 if abs(v) <= zt_ else int(np.sign(v)))
        else:
            signs.append(int(np.sign(v)) if abs(v) > zq * e.se else 0)
    changes = []
    last_sign, last_idx = 0, None
    for i, s in enumerate(signs):
        if s in (1, -1):
            if last_sign and s != last_sign:
                changes.append({"between_n": [ns[last_idx], ns[i]]})
            last_sign, last_idx = s, i
    start = 0
    if changes:
        start = ns.index(changes[-1]["between_n"][1])
    # the tail of candidates must be contiguous resolved points
    tail = []
    for i in reversed(range(start, len(ns))):
        if signs[i] in (1, -1) and ns[i] >= n_min:
            tail.append(i)
        else:
            break
    tail = sorted(tail)
    if len(tail) < 2:
        return [], signs, changes
    x = np.log(np.asarray(ns, float)[tail])
    y = np.log(np.abs([ests[i].value for i in tail]))
    sey = np.array([0.0 if ests[i].exact else ests[i].se / abs(ests[i].value) for i in tail])
    local = np.diff(y) / np.diff(x)
    local_se = np.sqrt(sey[1:] ** 2 + sey[:-1] ** 2) / np.diff(x)
    ref = local[-1]
    i0 = len(local) - 1
    while i0 > 0 and abs(local[i0 - 1] - ref) <= STABLE_SLOPE_TOL + 2 * (local_se[i0 - 1] + local_se[-1]):
        i0 -= 1
    return tail[i0:], signs, changes


@dataclass(frozen=True)
class Exponent:
    """A fitted power-law exponent (the slope of a log-log fit).

    ``ci`` is the fit's interval, or on exact values the range of the local exponents between
    neighbours; ``se`` the fit's standard error; ``n_points`` the points fitted; ``exact`` whether the
    values had no sampling error.
    """

    value: float
    ci: tuple[float, float]
    se: float = math.nan
    n_points: int = 0
    exact: bool = False


def _exponent_fit(x, y, se, exact: bool, alpha: float, details: dict) -> tuple[Fit, Exponent]:
    """The log-log WLS fit and its exponent. Exact values have no sampling error: the exponent's
    interval is then the range of the local exponents between neighbours."""
    fit = wls_fit(x, y, se, level=1 - 2 * alpha)
    if exact:
        local = np.diff(y) / np.diff(x)
        details["ci_kind"] = "range of local exponents (exact values)"
        ci = (float(local.min()), float(local.max()))
    else:
        details["ci_kind"] = f"WLS {100 * (1 - 2 * alpha):g}% CI"
        ci = fit.ci
    return fit, Exponent(fit.slope, ci, fit.se, fit.n_points, exact)


def decide_lemma1(
    *,
    n_points: int,
    n_finite: int,
    zero: bool,
    n_in_range: int,
    n_min: float,
    fit: Exponent | None = None,
    extrapolated: Exponent | None = None,
) -> Decision:
    """Lemma 1's rate rule (:func:`check_lemma1`), in this order.

    ``inconclusive`` when ``<zeta_hat>`` is finite at fewer than 3 of the ``n_points`` grid points
    and not at all of them; ``holds`` when it is ``zero`` (exactly, at every point); ``inconclusive``
    when there is no ``fit`` (``n_in_range`` < 3 points in the asymptotic range, n >= ``n_min``).
    Then, with ``thr = -2 + LEMMA1_SLOPE_TOL``: ``fails`` when the exponent's interval lies above
    ``thr``; ``holds`` when it lies below, unless the ``extrapolated`` exponent (n -> infinity, from a
    fit with a 1/n term) has its interval above ``-2 + LEMMA1_EXTRAP_TOL`` (a model, so it can
    withhold "holds" but not establish "fails"); else ``inconclusive``. ``p_fail``: 0/1 on exact
    values, else the one-sided t-test of "exponent > thr" (1 before a fit).
    """
    if n_finite < n_points and n_finite < 3:
        return Decision(
            verdict="inconclusive",
            reason="<zeta_hat> is not finite (the learner gives infinite LOO losses with positive probability)",
        )
    if zero:
        return Decision(verdict="holds", reason="<zeta_hat> is identically zero on the grid")
    if fit is None:
        return Decision(
            verdict="inconclusive",
            reason=f"the grid does not reach the asymptotic regime: {n_in_range} point(s) with "
            f"n >= {n_min:.3g} (5 / min p; for the Dirichlet learner also 10 x its total prior), "
            "after the last sign change and with a stable exponent (need 3)",
        )
    thr = -2 + LEMMA1_SLOPE_TOL
    thr_ext = -2 + LEMMA1_EXTRAP_TOL
    ext = extrapolated
    reason = None
    if fit.ci[0] > thr:
        verdict = "fails"
    elif fit.ci[1] < thr and ext is not None and math.isfinite(ext.value) and ext.ci[0] > thr_ext:
        verdict = "inconclusive"
        reason = (
            f"the exponent extrapolated to n -> infinity (fit with a 1/n term), {ext.value:.3f} "
            f"(CI [{ext.ci[0]:.3f}, {ext.ci[1]:.3f}]), lies above {thr_ext}: the decay may be "
            "slower than n^-2"
        )
    elif fit.ci[1] < thr:
        verdict = "holds"
    else:
        verdict, reason = "inconclusive", f"the exponent's CI {fit.ci} straddles {thr}"
    if fit.exact:
        p_fail = 0.0 if verdict == "fails" else 1.0
    elif fit.se > 0:
        p_fail = float(sps.t.sf((fit.value - thr) / fit.se, max(fit.n_points - 2, 1)))
    else:
        p_fail = float(fit.value <= thr)
    return Decision(verdict=verdict, reason=reason, p_fail=p_fail)


@dataclass(frozen=True)
class ConstantExtension:
    """Lemma 1's constant on the Dirichlet grid continued past a case's last n (exact binomial-marginal
    means), as far as ``n`` where ``n^2 <zeta_hat> = n2_mean``, to be compared with ``kc1 = k C1``.

    ``converged``: ``<zeta_hat>`` came within 10% of its first-order prediction at two consecutive n;
    ``levelled``: it did not, but ``n^2 <zeta_hat>`` changed by less than 1% over the last two
    doublings, inside the asymptotic regime.
    """

    kc1: float
    n: int
    n2_mean: float
    converged: bool
    levelled: bool = False


def decide_lemma1_constant(limit_matches: bool | None, extension: ConstantExtension | None = None) -> Decision:
    """Lemma 1's constant: ``lim n^2 <zeta_hat> = k C1`` (Dirichlet learner).

    With an ``extension`` (the case's grid ended before the pre-asymptotic regime did): ``holds``
    when it converged with ``n^2 <zeta_hat>`` within 5% of ``k C1``, ``fails`` when it converged
    outside, or levelled off outside; else ``inconclusive``. Without: ``limit_matches`` is
    :func:`check_lemma1`'s ``details["constant"]["consistent_with_kC1"]`` (:func:`limit_matches_kc1`
    on the grid): ``holds`` / ``fails``, ``inconclusive`` when None (not extrapolated). ``p_fail`` is
    not used (1).
    """
    if extension is not None:
        e = extension
        within = abs(e.n2_mean - e.kc1) <= 0.05 * e.kc1
        if e.converged:
            if within:
                return Decision(verdict="holds")
            return Decision(
                verdict="fails",
                reason=f"n^2 <zeta_hat> = {format_number(e.n2_mean, 4)} at n={e.n} is not within 5% of k*C1",
            )
        if e.levelled and not within:
            return Decision(
                verdict="fails",
                reason=f"n^2 <zeta_hat> levels off at {format_number(e.n2_mean, 4)} (within 1% over the last two "
                f"doublings, n={e.n}), not within 5% of k*C1 = {format_number(e.kc1, 4)}",
            )
        return Decision(
            verdict="inconclusive", reason=f"<zeta_hat> is not within 10% of its first-order prediction up to n={e.n}"
        )
    if limit_matches is None:
        return Decision(verdict="inconclusive", reason="fewer than 3 finite points to extrapolate n^2 <zeta_hat>")
    return Decision(verdict="holds" if limit_matches else "fails")


def limit_matches_kc1(limit: float, half_width: float, kc1: float) -> bool:
    """Lemma 1's constant on the case's grid: the extrapolated ``lim n^2 <zeta_hat>`` (``limit``, its
    CI ``limit +- half_width``) is within its CI or 5% of ``kc1 = k C1`` (and within 1e-12 always)."""
    return bool(abs(limit - kc1) <= max(half_width, 0.05 * abs(kc1), 1e-12))


def _constant_details(ns, curve, rng_idx, alpha: float, c1: float, kc1: float) -> dict[str, Any]:
    """``details["constant"]`` of :func:`check_lemma1` (Dirichlet learner): where the pre-asymptotic
    regime ends, ``n^2 <zeta_hat>`` at the largest n, and its limit extrapolated linearly in 1/n
    (on the asymptotic range, else the last 3 points) against ``k C1``."""
    const: dict[str, Any] = {"status": "applicable", "C1": c1, "kC1": kc1}
    end = None
    for i in range(len(ns)):
        if all(
            abs(curve[j]["mean_zeta_hat"] / curve[j]["predicted_first_order"] - 1) <= 0.10
            if curve[j]["predicted_first_order"] != 0 and math.isfinite(curve[j]["mean_zeta_hat"])
            else False
            for j in range(i, len(ns))
        ):
            end = ns[i]
            break
    const["pre_asymptotic_ends_at_n"] = end
    const["n2_mean_at_largest_n"] = curve[-1]["n2_mean"]
    const["ratio_to_kC1_at_largest_n"] = curve[-1]["n2_mean"] / kc1 if kc1 else math.nan
    idx = rng_idx if len(rng_idx) >= 3 else list(range(max(0, len(ns) - 3), len(ns)))
    xs = 1 / np.asarray(ns, float)[idx]
    ys = np.array([curve[i]["n2_mean"] for i in idx])
    if np.isfinite(ys).all() and len(idx) >= 3:
        params, ncov, rss = least_squares(np.column_stack([np.ones_like(xs), xs]), ys)
        b0, s0 = float(params[0]), float(math.sqrt(ncov[0, 0] * rss / (len(idx) - 2)))
        half = sps.t.ppf(1 - alpha, len(idx) - 2) * s0
        const["limit_estimate"] = b0
        const["limit_ci"] = [b0 - half, b0 + half]
        const["consistent_with_kC1"] = limit_matches_kc1(b0, half, kc1)
    return const


@claim_check
def check_lemma1(case: Case, *, budget: Budget, cache: SampleCache) -> CheckResult:
    """Lemma 1: ``<zeta_hat> = O(1/n^2)``.

    Statistic: the exponent ``b`` of a log-log fit ``|<zeta_hat>| ~ n^b`` (statsmodels WLS, weights
    from the Monte-Carlo standard errors; OLS on exact values) over the *asymptotic range*: the grid
    points after the last sign change of ``<zeta_hat>`` where the local exponent between
    neighbours has stabilised (within 0.25 of the last one, plus 2 s.e.). Verdict: ``fails`` when the
    CI (level 1 - 2 alpha) lies above ``-2 + 0.25`` (decay clearly slower than n^-2), ``holds`` when
    it lies below, ``inconclusive`` when it straddles or fewer than 3 points are in range.
    ``<zeta_hat>`` identically zero holds trivially. For the Dirichlet learner also
    ``n^2 <zeta_hat>`` against ``k C1`` (extrapolated limit with CI) and where the pre-asymptotic
    regime ends (first n from which ``<zeta_hat>`` stays within 10% of ``C1 (1/(n-k) - 1/n)``); for
    other learners that part is "not applicable".
    """
    alpha = budget.alpha
    rows = _mean_rows(case, cache)
    ns = [r["n"] for r in rows]
    ests = [r["mz"] for r in rows]
    n_min = asymptotic_n_min(case)
    rng_idx, signs, changes = _asymptotic_range(ns, ests, alpha, n_min, [r["ztol"] for r in rows])
    dirichlet = case.kc1_applies
    c1 = _core_c1(case) if dirichlet else math.nan
    kc1 = case.k * c1 if dirichlet else math.nan
    curve = []
    for r, s in zip(rows, signs):
        n, e = r["n"], r["mz"]
        lo, hi = e.ci(1 - alpha)
        pred = c1 * (1 / (n - case.k) - 1 / n) if dirichlet else math.nan
        curve.append(
            {
                "n": n,
                "method": r["method"],
                "mean_zeta_hat": e.value,
                "se": e.se,
                "ci_low": lo,
                "ci_high": hi,
                "abs_mean": abs(e.value),
                "n2_mean": n * n * e.value,
                "n2_ci_low": n * n * lo,
                "n2_ci_high": n * n * hi,
                "predicted_first_order": pred,
                "predicted_kC1_over_n2": kc1 / n**2 if dirichlet else math.nan,
                "sign": s,
                "in_asymptotic_range": ns.index(n) in rng_idx,
            }
        )
    details: dict[str, Any] = {
        "method": _methods(rows),
        "sign_changes": changes,
        "curves": {"lemma1": curve},
        "slope_tolerance": LEMMA1_SLOPE_TOL,
        "asymptotic_n_min": n_min,
    }
    finite = [e for e in ests if math.isfinite(e.value)]
    zero = all(s == 0 and e.exact for s, e in zip(signs, ests)) and len(finite) == len(ests)
    exponent = extrapolated = None
    intercept = math.nan
    if len(rng_idx) >= 3:  # the range holds finite, non-zero values only
        x = np.log(np.asarray(ns, float)[rng_idx])
        y = np.log(np.abs([ests[i].value for i in rng_idx]))
        exact = all(ests[i].exact for i in rng_idx)
        se = None if exact else np.array([max(ests[i].se, 1e-300) / abs(ests[i].value) for i in rng_idx])
        fit, exponent = _exponent_fit(x, y, se, exact, alpha, details)
        intercept = fit.params[0] if fit.params else math.nan
        # the exponent at n -> infinity: log|<zeta_hat>| = a + b log n + c / n (needs 4 points); a
        # decay like n^-1.9 has flat local exponents that the plain fit's tolerance would accept
        if len(rng_idx) >= 4:
            ext = wls_fit(x, y, se, extra=1.0 / np.exp(x), level=1 - 2 * alpha)
            extrapolated = Exponent(ext.slope, ext.ci, ext.se, ext.n_points, exact)
            details["extrapolated_exponent"], details["extrapolated_exponent_ci"] = ext.slope, list(ext.ci)
            details["extrapolated_tolerance"] = LEMMA1_EXTRAP_TOL
    decision = decide_lemma1(
        n_points=len(ests),
        n_finite=len(finite),
        zero=zero,
        n_in_range=len(rng_idx),
        n_min=n_min,
        fit=exponent,
        extrapolated=extrapolated,
    )
    verdict, p_fail, counter = decision.verdict, decision.p_fail, None
    if decision.reason:
        details["reason"] = decision.reason
    statistic, ci = math.nan, (math.nan, math.nan)
    if exponent is not None:
        statistic, ci = exponent.value, exponent.ci
        if verdict == "fails":
            counter = _case_point(case, n=[ns[i] for i in rng_idx], fitted_exponent=exponent.value)
        details["asymptotic_range"] = [ns[i] for i in rng_idx]
        details["fit_points"] = exponent.n_points
        details["fit_intercept"] = intercept
    elif verdict == "holds":  # <zeta_hat> is zero
        statistic, ci = -math.inf, (-math.inf, -math.inf)
    if dirichlet:
        details["constant"] = _constant_details(ns, curve, rng_idx, alpha, c1, kc1)
    else:
        details["constant"] = {
            "status": "not applicable",
            "reason": "k*C1 is the Dirichlet learner's closed form; this learner has none"
            if case.estimator is None
            else "k*C1 is the closed form of the paper's estimator with the Dirichlet learner; "
            "this estimator is not that one",
        }
    details["pre_asymptotic_ends_at_n"] = (
        details["constant"].get("pre_asymptotic_ends_at_n")
        if dirichlet
        else (details.get("asymptotic_range") or [None])[0]
    )
    return CheckResult(
        claim="lemma1",
        case=case,
        verdict=verdict,
        statistic=statistic,
        ci=ci,
        details=details,
        counterexample=counter,
        p_fail=p_fail,
    )


# ----------------------------------------------------------------------------- progress sign
def decide_progress_sign(
    estimates: Sequence[Estimate], ns: Sequence[int], alpha: float, ztols: Sequence[float] | None = None
) -> Decision:
    """The sign of the mean progress (:func:`check_progress_sign`): ``<zeta_hat> > 0`` at every n of
    the asymptotic range (``estimates`` and ``ns``: those points only, finite values).

    A point where ``<zeta_hat>`` is zero (exact, within its rounding tolerance ``ztols``) is one
    where the model no longer learns and is left out. ``fails`` when some point is negative: exact,
    below ``-ztol``; Monte-Carlo, the one-sided test of ``<zeta_hat> >= 0`` rejected by Holm over
    the points at level ``alpha``. ``holds`` when every remaining point is positive (exact: above
    ``ztol``; Monte-Carlo: its one-sided lower bound at level ``1 - alpha / m``, Bonferroni over the
    ``m`` points, above 0), and also when none remains (``<zeta_hat>`` identically zero); else
    ``inconclusive`` (no point in the range, or one not resolved). ``p_fail``: 0/1 on exact data,
    else the smallest Holm-adjusted p-value.
    """
    if not estimates:
        return Decision(
            verdict="inconclusive",
            reason="no finite <zeta_hat> in the asymptotic regime (n >= 5 / min p; for the Dirichlet learner "
            "also 10 x its total prior) on this grid",
        )
    ztols = list(ztols) if ztols is not None else [0.0] * len(estimates)
    exact = all(e.exact for e in estimates)
    live = [i for i, e in enumerate(estimates) if not (e.exact and abs(e.value) <= ztols[i])]
    if not live:
        return Decision(verdict="holds", reason="<zeta_hat> is identically zero on the asymptotic range")
    p = []
    for i in live:
        e = estimates[i]
        if e.exact:
            p.append(0.0 if e.value < -ztols[i] else 1.0)
        elif e.se > 0 and math.isfinite(e.se):
            p.append(float(sps.norm.cdf(e.value / e.se)))
        else:
            p.append(0.0 if e.value < 0 else 1.0)
    reject, adj = holm(p, alpha)
    m = len(live)
    positive = [
        estimates[i].value > ztols[i] if estimates[i].exact else estimates[i].lower(alpha / m) > 0 for i in live
    ]
    if reject.any():
        bad = [ns[live[j]] for j in range(m) if reject[j]]
        verdict, reason = "fails", f"<zeta_hat> < 0 at n={','.join(map(str, bad))}: the estimated progress is negative"
    elif all(positive):
        verdict, reason = "holds", None
    else:
        unresolved = [ns[live[j]] for j in range(m) if not positive[j]]
        verdict = "inconclusive"
        reason = f"<zeta_hat> is not resolved above 0 at n={','.join(map(str, unresolved))}"
    p_fail = (0.0 if verdict == "fails" else 1.0) if exact else float(np.min(adj))
    return Decision(
        verdict=verdict,
        reason=reason,
        p_fail=p_fail,
        adjusted=tuple(float(a) for a in adj),
        rejected=tuple(bool(r) for r in reject),
    )


@claim_check
def check_progress_sign(case: Case, *, budget: Budget, cache: SampleCache) -> CheckResult:
    """The mean progress is positive where the model still learns: ``<zeta_hat> > 0`` at every n of
    the asymptotic range (n >= :func:`asymptotic_n_min`), by :func:`decide_progress_sign`.

    Lemma 1 is judged on ``|<zeta_hat>|``; a progress whose mean is negative (an estimator that
    rewards forgetting) decays as fast and passes it. Statistic: ``n^2 <zeta_hat>`` at the point of
    the range with the smallest lower bound, with its interval (one-sided bounds at level
    ``1 - alpha / m``, Bonferroni over the ``m`` points; a point interval on exact data). The
    ``details["curves"]["progress_sign"]`` rows give every n of the grid.
    """
    alpha = budget.alpha
    rows = _mean_rows(case, cache)
    n_min = asymptotic_n_min(case)
    idx = [i for i, r in enumerate(rows) if r["n"] >= n_min and math.isfinite(r["mz"].value)]
    ests = [rows[i]["mz"] for i in idx]
    ns = [rows[i]["n"] for i in idx]
    decision = decide_progress_sign(ests, ns, alpha, [rows[i]["ztol"] for i in idx])
    m = max(len(idx), 1)
    curve = []
    for r in rows:
        e, n = r["mz"], r["n"]
        curve.append(
            {
                "n": n,
                "method": r["method"],
                "mean_zeta_hat": e.value,
                "se": e.se,
                "n2_mean": n * n * e.value,
                "n2_lower": n * n * e.lower(alpha / m),
                "n2_upper": n * n * e.upper(alpha / m),
                "in_asymptotic_range": n >= n_min,
            }
        )
    details: dict[str, Any] = {"method": _methods(rows), "asymptotic_n_min": n_min, "curves": {"progress_sign": curve}}
    if decision.reason:
        details["reason"] = decision.reason
    statistic, ci, counter = math.nan, (math.nan, math.nan), None
    if idx:
        j = min(range(len(idx)), key=lambda t: curve[idx[t]]["n2_lower"])
        row = curve[idx[j]]
        statistic, ci = row["n2_mean"], (row["n2_lower"], row["n2_upper"])
        details["worst_n"] = row["n"]
        if decision.verdict == "fails":
            counter = _case_point(case, n=[row["n"]], n2_mean_zeta_hat=row["n2_mean"])
    exact = all(e.exact for e in ests)
    return CheckResult(
        claim="progress_sign",
        case=case,
        verdict=decision.verdict,
        statistic=statistic,
        ci=ci,
        details=details,
        counterexample=counter,
        p_fail=None if exact else decision.p_fail,
        exact=True if exact else None,
    )


# --------------------------------------------------------------------------------- eqs 11, 12
def decide_variance_bound(ratios: Sequence[Estimate], ns: Sequence[int], alpha: float) -> Decision:
    """Eqs. 11 and 12: the grid rule (:func:`decide_grid`) for ``ratio <= 1`` at every n.

    ``ratios``: ``Var / (factor <nu>)`` per n of ``ns``. A ratio that is nan (or -inf) is undefined;
    ``+inf`` (a variance over a mean of exactly 0) is a violation when it has no uncertainty. A point
    is inside the bound when its one-sided upper bound at level ``1 - alpha / len(ratios)`` is
    below 1, or, exact, when it is at most 1 up to floating point.
    """
    m = max(1, len(ratios))
    undefined = [not math.isfinite(r.value) and r.value != math.inf for r in ratios]
    p_values = [1.0 if u else p_greater(r, 1.0) for r, u in zip(ratios, undefined)]
    upper_ok = [r.upper(alpha / m) < 1.0 or (r.exact and r.value <= 1.0 + REL_TOL) for r in ratios]
    d = decide_grid(p_values, upper_ok, undefined, alpha)
    if d.verdict != "inconclusive":
        return d
    if any(undefined):
        reason = "ratio undefined at n=" + ",".join(str(n) for n, u in zip(ns, undefined) if u)
    else:
        reason = "some upper confidence bound reaches 1 without a significant violation"
    return dataclasses.replace(d, reason=reason)


def _failing_n_reason(failing: Sequence[int], what: str) -> str:
    """The reason of a grid check that fails: the smallest failing n first, what is wrong there, and
    every failing n."""
    return f"fails first at n={failing[0]} (the smallest failing n: {what}); fails at n=" + ",".join(map(str, failing))


def _variance_check(case: Case, budget: Budget, cache: SampleCache, claim: str) -> CheckResult:
    alpha = budget.alpha
    factor = 1.0 if claim == "eq11" else 2.0
    ests, rows = [], []
    for n in case.n:
        s = cache.get(n)
        x = s.cv if claim == "eq11" else s.zeta_hat
        r = var_ratio(x, s.nu, s.w, factor)
        v = variance(x, s.w)
        with np.errstate(invalid="ignore"):
            mask = factor * s.nu < v.value if math.isfinite(v.value) else np.zeros(len(x), bool)
        share, cnt, tot = proportion(mask, s.w)
        sh_lo, sh_hi = (share, share) if s.exact else clopper_pearson(cnt, tot, 2 * alpha)
        mnu = mean(s.nu, s.w)
        ests.append(r)
        lo, hi = r.ci(1 - 2 * alpha)
        rows.append(
            {
                "n": n,
                "method": s.method,
                "size": s.size,
                "ratio": r.value,
                "se": r.se,
                "ci_low": lo,
                "ci_high": hi,
                "var": v.value,
                "var_se": v.se,
                "mean_nu": mnu.value,
                "mean_nu_se": mnu.se,
                # share of datasets D with Var > factor * nu(D) (factor 1 for eq. 11, 2 for eq. 12)
                "share_var_above_bound": share,
                "share_ci_low": sh_lo,
                "share_ci_high": sh_hi,
            }
        )
    decision = decide_variance_bound(ests, case.n, alpha)
    for row, a in zip(rows, decision.adjusted):
        row["p_adjusted"] = a
    details: dict[str, Any] = {
        "method": _methods(rows),
        "bound": f"Var {'CV' if claim == 'eq11' else 'zeta_hat'} <= {factor:g} <nu>",
        "curves": {claim: rows},
    }
    # the largest ratio (+inf counts); when every ratio is undefined the decision says where
    finite = [i for i, e in enumerate(ests) if math.isfinite(e.value) or e.value == math.inf]
    statistic, ci = math.nan, (math.nan, math.nan)
    if finite:
        i = max(finite, key=lambda j: ests[j].value)
        statistic, ci = ests[i].value, ests[i].ci(1 - 2 * alpha)
        details["argmax_n"] = case.n[i]
    if decision.reason:
        details["reason"] = decision.reason
    counter = None
    if decision.verdict == "fails":
        j = decision.rejected.index(True)
        counter = _case_point(case, n=case.n[j], ratio=ests[j].value, method=rows[j]["method"])
        details["reason"] = _failing_n_reason(
            [n for n, rj in zip(case.n, decision.rejected) if rj],
            f"Var {'CV / <nu>' if claim == 'eq11' else 'zeta_hat / (2 <nu>)'} = "
            f"{format_number(ests[j].value, 4)} > 1"
            + ("; <nu> = 0: nu(D) = 0 for every dataset" if rows[j]["mean_nu"] == 0 else ""),
        )
    # tightness: ratio at the largest n
    details["ratio_at_largest_n"] = rows[-1]["ratio"]
    return CheckResult(
        claim=claim,
        case=case,
        verdict=decision.verdict,
        statistic=float(statistic),
        ci=ci,
        details=details,
        counterexample=counter,
        p_fail=decision.p_fail,
    )


@claim_check
def check_eq11(case: Case, *, budget: Budget, cache: SampleCache) -> CheckResult:
    """Eq. 11: ``Var_D CV(D) <= <nu(D)>`` at every n of the case.

    Statistic: the largest ratio ``Var CV / <nu>`` over n (CI: delta method for Monte-Carlo,
    a point when exact). Also per n: the ratio with CI and the share of datasets with
    ``Var CV > nu(D)``. Verdict rules as in the module docstring, bound 1.
    """
    return _variance_check(case, budget, cache, "eq11")


@claim_check
def check_eq12(case: Case, *, budget: Budget, cache: SampleCache) -> CheckResult:
    """Eq. 12: ``Var_D zeta_hat <= 2 <nu(D)>`` at every n of the case.

    Statistic: the largest ratio ``Var zeta_hat / (2 <nu>)`` over n. Also per n: the ratio with CI
    and the share of datasets with ``Var zeta_hat > 2 nu(D)`` (the bound read per dataset; reported,
    not used in the verdict). Verdict rules as in the module docstring, bound 1.
    """
    return _variance_check(case, budget, cache, "eq12")


# ------------------------------------------------------------------------------------ lemma 2
def _error_floor(n, e, se, alpha):
    """``(e_inf, CI)`` of the WLS fit ``e_n = e_inf + C n^-1/2 + D/n`` (OLS for exact values), or None
    with fewer than 4 points: the limit of the model error if its decay is that of a consistent
    estimator (n^-1/2) plus the next order."""
    if len(n) < 4:
        return None
    fit = wls_fit(n**-0.5, e, se, extra=1.0 / n, level=1 - 2 * alpha, coef=0)
    return (fit.slope, fit.ci) if math.isfinite(fit.slope) and math.isfinite(fit.se) else None


def _zeta_exponent(x, m, estimates, exact: bool, alpha: float) -> Exponent | None:
    """The log-log exponent of ``|<zeta_hat>|`` (values ``m``) on the fit range, or None when it
    reaches 0 there (or is not finite)."""
    if not np.isfinite(m).all() or (m <= 0).any():
        return None
    se = None if exact else np.array([max(est.se, 1e-300) for est in estimates]) / m
    return _exponent_fit(x, np.log(m), se, exact, alpha, {})[1]


def decide_lemma2(
    *,
    zero_error: bool,
    finite: bool,
    collapsed: bool,
    upper_errors: Sequence[float],
    n_min: float,
    fit: Exponent | None = None,
    floor: tuple[float, tuple[float, float]] | None = None,
    last_local: float = math.nan,
    n_last: int = 0,
    zeta: Exponent | None = None,
) -> Decision:
    """Lemma 2's rule (:func:`check_lemma2`).

    Inputs: ``zero_error``, the model error is 0 (below 1e-15) at every n; ``finite``, the means of
    the error and of ``<zeta_hat>`` are finite at every n; ``collapsed``, some exact ``<zeta_hat>``
    is 0 while the error is positive; ``upper_errors``, the error on the upper grid (n >= ``n_min``);
    ``fit``, the error's exponent there (None unless the error is positive at 3 or more points of it);
    ``floor``, ``(e_inf, CI)`` of the fit ``e_n = e_inf + C n^-1/2 + D/n``; ``last_local``, the error's
    last local exponent; ``n_last``, the last n; ``zeta``, the exponent of ``|<zeta_hat>|`` on the
    range (None when it reaches 0 there).

    In this order: ``holds`` for a zero error; ``inconclusive`` when the means are not finite and
    ``fails`` (``p_fail`` 0) for a collapsed certificate (eps' = 0), both kept over a fit, which is
    only reported. With the fit, ``thr = -LEMMA2_MIN_DECAY``: an interval below ``thr`` (the error
    decays) ``holds`` unless a floor with CI above 0 carries more than ``LEMMA2_FLOOR_SHARE`` of the
    last error while the last local exponent is above ``2 thr`` (``inconclusive``, the learner may
    not be consistent); an interval above ``thr`` ``fails`` when ``|<zeta_hat>|`` decays (its
    exponent's interval is below 0) and is ``inconclusive`` when it does not (the premise is not
    approached); an interval across ``thr`` is ``inconclusive``. Without the fit: ``inconclusive``
    with fewer than 3 upper points, unless already decided by a collapse; ``holds`` when the error
    is 0 on the whole upper grid (this also overrides the means' verdicts, a collapse's ``p_fail`` of
    0 included); otherwise the means' verdict, or ``inconclusive``. ``p_fail`` of the fit's verdicts
    (not of the premise case): 0/1 on exact values, else the one-sided t-test of "exponent > thr".
    """
    if zero_error:
        return Decision(verdict="holds", reason="the model error is zero on the grid")
    pre: Decision | None = None  # the means' verdict, before the exponent
    if not finite:
        pre = Decision(verdict="inconclusive", reason="the means are not finite")
    elif collapsed:
        pre = Decision(verdict="fails", reason="<zeta_hat> = 0 while the model error is positive: eps' = 0", p_fail=0.0)
    if fit is not None:
        return pre or _decide_error_exponent(fit, floor, last_local, upper_errors[-1], n_last, zeta)
    if len(upper_errors) < 3 and (pre is None or pre.verdict == "inconclusive"):
        return pre or Decision(
            verdict="inconclusive",
            reason=f"fewer than 3 grid points in the asymptotic regime n >= {n_min:.3g} (5 / min p; "
            "for the Dirichlet learner also 10 x its total prior)",
        )
    if len(upper_errors) and all(v == 0 for v in upper_errors):
        return Decision(
            verdict="holds", reason="the model error is zero on the upper grid", p_fail=pre.p_fail if pre else 1.0
        )
    return pre or Decision(verdict="inconclusive")


def _decide_error_exponent(
    fit: Exponent,
    floor: tuple[float, tuple[float, float]] | None,
    last_local: float,
    last_error: float,
    n_last: int,
    zeta: Exponent | None,
) -> Decision:
    """:func:`decide_lemma2` once the means are finite and the certificate has not collapsed."""
    thr = -LEMMA2_MIN_DECAY
    notes: dict[str, Any] = {}
    if fit.ci[1] < thr:  # the error decays: does it level off?
        if floor is not None:
            notes["error_floor"], notes["error_floor_ci"] = floor[0], list(floor[1])
        notes["error_last_local_exponent"] = last_local
        if (
            floor is not None
            and floor[1][0] > 0
            and floor[0] > LEMMA2_FLOOR_SHARE * last_error
            and last_local > -2 * LEMMA2_MIN_DECAY
        ):
            verdict = "inconclusive"
            reason = (
                f"the model error levels off: e_n = e_inf + C n^-1/2 + D/n gives e_inf = "
                f"{floor[0]:.3g} (CI [{floor[1][0]:.3g}, {floor[1][1]:.3g}]), more than "
                f"{LEMMA2_FLOOR_SHARE:g} of the error {last_error:.3g} at n = {n_last}, "
                f"whose last local exponent is {last_local:.3f}: the learner may not be "
                "consistent"
            )
        else:
            verdict, reason = "holds", None
    elif fit.ci[0] > thr:  # the error does not vanish: does |<zeta_hat>| (the premise)?
        if zeta is not None:
            notes["zeta_exponent"], notes["zeta_exponent_ci"] = float(zeta.value), [float(c) for c in zeta.ci]
        if zeta is not None and not zeta.ci[1] < 0:
            reason = (
                "the model error does not vanish, but neither does |<zeta_hat>| along the "
                "grid: the lemma's premise (small |<zeta_hat>|) is not approached"
            )
            return Decision(verdict="inconclusive", reason=reason, p_fail=1.0, notes=notes)
        verdict, reason = "fails", "the model error does not vanish along the grid while |<zeta_hat>| does"
    else:
        verdict, reason = "inconclusive", f"the error exponent's CI {fit.ci} straddles {thr}"
    if fit.exact:
        p_fail = 0.0 if verdict == "fails" else 1.0
    elif fit.se > 0:
        p_fail = float(sps.t.sf((fit.value - thr) / fit.se, max(fit.n_points - 2, 1)))
    else:
        p_fail = 1.0
    return Decision(verdict=verdict, reason=reason, p_fail=p_fail, notes=notes)


@claim_check
def check_lemma2(case: Case, *, budget: Budget, cache: SampleCache) -> CheckResult:
    """Lemma 2: a small ``|<zeta_hat>|`` implies a small model error ``E||T_hat - T||_1``.

    Over the n grid: ``e_n = E||T_hat - T||_1`` against ``m_n = |<zeta_hat>|``. Statistic: the
    exponent ``beta`` of ``e_n ~ n^beta`` on the upper half of the grid (at least 3 points; WLS with
    CI), i.e. how fast the error vanishes as ``|<zeta_hat>|`` does. Verdict: ``fails`` when the CI
    lies above ``-0.1`` (the error does not vanish: no threshold eps' on ``|<zeta_hat>|`` can
    guarantee an error below every eps) while ``|<zeta_hat>|`` does decay on the same range (its
    exponent's interval lies below 0; if it does not, the grid never approaches the lemma's premise
    and the verdict is ``inconclusive``), or when some exact ``<zeta_hat>`` is 0 while the error is
    positive (the certificate collapses to eps' = 0); ``holds`` when the CI lies below ``-0.1``;
    ``inconclusive`` otherwise, and whenever ``<zeta_hat>`` is not finite (undefined). Reported: the certificate ``eps'(eps) = min{|<zeta_hat>_n| :
    e_n >= eps}`` on an eps grid (the largest threshold that guarantees error < eps on this grid),
    the exponent of ``e`` against ``|<zeta_hat>|``, and the Kolmogorov distance of
    ``sqrt(n)(T_hat_j - p_j)`` to ``N(0, p_j(1-p_j))`` per n (asymptotic normality).
    """
    alpha = budget.alpha
    rows = _mean_rows(case, cache)
    ns = [r["n"] for r in rows]
    curve = []
    for r in rows:
        lo, hi = r["me"].ci(1 - 2 * alpha)
        curve.append(
            {
                "n": r["n"],
                "method": r["method"],
                "mean_l1_error": r["me"].value,
                "l1_se": r["me"].se,
                "l1_ci_low": lo,
                "l1_ci_high": hi,
                "abs_mean_zeta_hat": abs(r["mz"].value),
                "zeta_se": r["mz"].se,
                "ks_normal": r["ks"],
            }
        )
    e = np.array([c["mean_l1_error"] for c in curve])
    m = np.array([c["abs_mean_zeta_hat"] for c in curve])
    # certificate
    cert = []
    if np.isfinite(e).all() and np.isfinite(m).all() and e.max() > 0:
        pos = e[e > 0]
        for eps in np.unique(np.concatenate([np.geomspace(pos.min(), e.max() * 1.5, 12), e[e > 0]])):
            hit = m[e >= eps]
            cert.append(
                {
                    "eps": float(eps),
                    "eps_prime": float(hit.min()) if hit.size else math.inf,
                    "n_at_eps_prime": int(np.asarray(ns)[e >= eps][np.argmin(hit)]) if hit.size else None,
                }
            )
    details: dict[str, Any] = {
        "method": _methods(rows),
        "curves": {"lemma2": curve, "lemma2_certificate": cert},
        "min_decay": LEMMA2_MIN_DECAY,
    }
    exact = all(r["me"].exact for r in rows)
    collapse = [
        i for i, r in enumerate(rows) if r["mz"].exact and abs(r["mz"].value) <= r["ztol"] and r["me"].value > 1e-12
    ]
    n_min = asymptotic_n_min(case)
    details["asymptotic_n_min"] = n_min
    idx = [i for i in range(len(ns) // 2, len(ns)) if ns[i] >= n_min]
    if len(idx) < 3:
        idx = [i for i in range(max(0, len(ns) - 3), len(ns)) if ns[i] >= n_min]
    zero_error = bool(np.isfinite(e).all() and (e <= 1e-15).all())
    finite = bool(np.isfinite(e).all() and np.isfinite(m).all())
    if zero_error:
        idx = []
    exponent = floor = zeta = None
    last_local = math.nan
    fit_details: dict[str, Any] = {}
    if len(idx) >= 3 and (e[idx] > 0).all():
        x = np.log(np.asarray(ns, float)[idx])
        y = np.log(e[idx])
        se = None if exact else np.array([max(rows[i]["me"].se, 1e-300) / e[i] for i in idx])
        _, exponent = _exponent_fit(x, y, se, exact, alpha, fit_details)
        fit_details["fit_range"] = [ns[i] for i in idx]
        if np.isfinite(e[idx]).all():
            floor = _error_floor(np.asarray(ns, float)[idx], e[idx], None if exact else se * e[idx], alpha)
            last_local = float(np.diff(y[-2:])[0] / np.diff(x[-2:])[0])
        zeta = _zeta_exponent(x, m[idx], [rows[i]["mz"] for i in idx], exact, alpha)
    decision = decide_lemma2(
        zero_error=zero_error,
        finite=finite,
        collapsed=bool(collapse),
        upper_errors=tuple(float(v) for v in e[idx]),
        n_min=n_min,
        fit=exponent,
        floor=floor,
        last_local=last_local,
        n_last=ns[idx[-1]] if idx else 0,
        zeta=zeta,
    )
    if not finite or collapse:  # the means decide; a fit is only reported, after their reason
        details["reason"] = decision.reason
    details.update(fit_details)
    details.update(decision.notes)
    if decision.reason:
        details["reason"] = decision.reason
    statistic, ci = math.nan, (math.nan, math.nan)
    if exponent is not None:
        statistic, ci = exponent.value, exponent.ci
        if (m[idx] > 0).all():
            details["error_vs_zeta_exponent"] = wls_fit(np.log(m[idx]), np.log(e[idx]), None).slope
    elif decision.verdict == "holds":  # the error is zero
        statistic, ci = -math.inf, (-math.inf, -math.inf)
    counter = None
    if finite and collapse:  # the certificate collapsed (kept when a zero upper grid overrides the verdict)
        i = collapse[0]
        counter = _case_point(case, n=ns[i], mean_zeta_hat=0.0, mean_l1_error=float(e[i]))
    elif decision.verdict == "fails":
        counter = _case_point(
            case, n=[ns[i] for i in idx], error_exponent=statistic, mean_l1_error_at_largest_n=float(e[-1])
        )
    details["ks_normal_at_largest_n"] = curve[-1]["ks_normal"]
    return CheckResult(
        claim="lemma2",
        case=case,
        verdict=decision.verdict,
        statistic=float(statistic),
        ci=ci,
        details=details,
        counterexample=counter,
        p_fail=decision.p_fail,
    )


# ------------------------------------------------------------------------------------ lemma 3
COVERAGE_ALPHAS = tuple(np.round(np.linspace(0.0, 3.0, 13), 3))


@dataclass(frozen=True)
class FalseKnown:
    """Lemma 3 at one (n, delta): the false-known rate ``FK*`` and the counts its test needs.

    ``rate``: ``FK*`` (exact, or the Monte-Carlo share at ``eps* = |<zeta_hat>|``); ``undefined``:
    ``<zeta_hat>`` is not finite there. Monte-Carlo only: ``count_low`` / ``count_high`` datasets of
    ``total`` are false-known at the lower / upper confidence bound of ``eps*``.
    """

    rate: float
    delta: float
    exact: bool
    undefined: bool = False
    count_low: int = 0
    count_high: int = 0
    total: int = 0


def decide_lemma3(points: Sequence[FalseKnown], alpha: float) -> Decision:
    """Lemma 3 for one margin: the grid rule (:func:`decide_grid`) for ``FK* <= delta`` over the
    (n, delta) points.

    Exact: a point violates the bound iff ``FK* > delta`` beyond floating point. Monte-Carlo: the
    p-value is the exact binomial test of ``count_low`` against ``delta``, and a point is inside the
    bound when the Clopper-Pearson upper bound of ``count_high`` (Bonferroni over the points) is at
    most ``delta``. An undefined point has p-value 1.
    """
    m = len(points)
    p_values, upper_ok = [], []
    for pt in points:
        if pt.exact:
            ok = pt.rate <= pt.delta + REL_TOL * pt.delta  # exact comparison, the common relative tolerance
            p = 1.0 if ok else 0.0
        else:
            p = binom_p_greater(pt.count_low, pt.total, pt.delta)
            ok = clopper_pearson(pt.count_high, pt.total, 2 * alpha / m)[1] <= pt.delta
        p_values.append(1.0 if pt.undefined else p)
        upper_ok.append(ok)
    return decide_grid(p_values, upper_ok, [pt.undefined for pt in points], alpha)


@claim_check
def check_lemma3(case: Case, *, budget: Budget, cache: SampleCache) -> CheckResult:
    """Lemma 3: ``|zeta_hat| + alpha sqrt(nu) < eps  =>  |<zeta_hat>| < eps`` w.p. ``1 - delta``,
    with ``alpha = Phi^{-1}(1 - delta)`` (docs/choices.md §2).

    The false-known rate ``FK(eps) = P(|zeta_hat| + alpha sqrt(nu) < eps  and  |<zeta_hat>| >= eps)``
    is increasing in eps on ``(0, |<zeta_hat>|]`` and 0 beyond, so its supremum over eps is at
    ``eps* = |<zeta_hat>|``: ``FK* = P(|zeta_hat| + alpha sqrt(nu) < |<zeta_hat>|)`` (ties count as not
    known). Checked for every n and delta of the case, for the paper's margin ``alpha sqrt(nu)``
    (the verdict) and the eq. 12 margin ``alpha sqrt(2 nu)`` (``details["eq12_margin"]``).
    Statistic: the largest excess ``FK* - delta``; CI from Clopper-Pearson (Monte-Carlo).
    Exact: fails iff some ``FK* > delta``. Monte-Carlo: one-sided exact binomial tests, Holm over
    (n, delta); holds when every Clopper-Pearson upper bound (Bonferroni) is <= delta.
    ``<zeta_hat>`` is exact for the Dirichlet learner, else estimated from the same sample; then
    ``FK*`` jumps where an atom of ``|zeta_hat| + alpha sqrt(nu)`` sits near ``eps*``, so a Monte-Carlo
    "fails" is tested at the lower confidence bound of ``eps*`` and "holds" needs the
    Clopper-Pearson bound at its upper confidence bound (else inconclusive).
    Also: coverage curves ``P(<zeta_hat> <= zeta_hat + alpha sqrt(c nu))`` against ``Phi(alpha)``.
    """
    a_lvl = budget.alpha
    rows, cov_rows = [], []
    points: dict[str, list[FalseKnown]] = {mg: [] for mg in MARGINS}
    excess: dict[str, list[float]] = {mg: [] for mg in MARGINS}  # FK* - delta, with its CI
    cis: dict[str, list[tuple[float, float]]] = {mg: [] for mg in MARGINS}
    alphas = {delta: float(sps.norm.isf(delta)) for delta in case.deltas}  # Phi^-1(1 - delta)
    nominal = {al: float(sps.norm.cdf(al)) for al in COVERAGE_ALPHAS}
    for n in case.n:
        s = cache.get(n)
        if case.is_dirichlet:
            mz = cache.marginal(n).mean_zeta_hat
            eps_lo = eps_hi = abs(mz)
        else:
            mze = (
                mean(s.zeta_hat, s.w)
                if s.exact
                else control_variate_mean(s.zeta_hat, s.zeta_ref, cache.marginal(n).mean_zeta_hat)
            )
            mz = mze.value
            # eps* is estimated: "fails" must hold at its lower bound, "holds" at its upper bound
            half = 0.0 if mze.exact else z_quantile(a_lvl / (2 * len(case.n))) * mze.se
            eps_lo, eps_hi = max(0.0, abs(mz) - half), abs(mz) + half
        eps = abs(mz)
        absz = np.abs(s.zeta_hat)
        with np.errstate(invalid="ignore"):
            sq = np.sqrt(s.nu)
        bad = np.isnan(absz) | np.isnan(sq)
        for delta in case.deltas:
            al = alphas[delta]
            for mg, fac in MARGINS.items():
                undefined = not math.isfinite(eps)
                with np.errstate(invalid="ignore"):
                    x = absz + al * math.sqrt(fac) * sq
                ev = np.zeros(len(absz), bool) if undefined else (x < eps * (1 - 1e-9)) & ~bad
                rate, cnt, tot = proportion(ev, s.w)
                if s.exact:
                    lo = hi = rate
                    pt = FalseKnown(rate, delta, True, undefined)
                else:
                    ev_lo = np.zeros(len(absz), bool) if undefined else (x < eps_lo * (1 - 1e-9)) & ~bad
                    ev_hi = np.zeros(len(absz), bool) if undefined else (x < eps_hi * (1 - 1e-9)) & ~bad
                    c_lo, c_hi = int(ev_lo.sum()), int(ev_hi.sum())
                    lo = clopper_pearson(c_lo, tot, 2 * a_lvl)[0]
                    hi = clopper_pearson(c_hi, tot, 2 * a_lvl)[1]
                    pt = FalseKnown(rate, delta, False, undefined, c_lo, c_hi, tot)
                points[mg].append(pt)
                excess[mg].append(rate - delta)
                cis[mg].append((lo - delta, hi - delta))
                rows.append(
                    {
                        "n": n,
                        "method": s.method,
                        "delta": delta,
                        "alpha": al,
                        "margin": mg,
                        "eps_star": eps,
                        "eps_star_low": eps_lo,
                        "eps_star_high": eps_hi,
                        "false_known_rate": rate,
                        "ci_low": lo,
                        "ci_high": hi,
                        "count": cnt,
                        "replicates": tot if not s.exact else s.size,
                    }
                )
        for al in COVERAGE_ALPHAS:
            for mg, fac in MARGINS.items():
                with np.errstate(invalid="ignore"):
                    ev = mz <= s.zeta_hat + al * math.sqrt(fac) * sq
                cov, cnt, tot = proportion(ev, s.w)
                lo, hi = (cov, cov) if s.exact else clopper_pearson(cnt, tot, 2 * a_lvl)
                cov_rows.append(
                    {
                        "n": n,
                        "method": s.method,
                        "alpha": float(al),
                        "margin": mg,
                        "coverage": cov,
                        "ci_low": lo,
                        "ci_high": hi,
                        "nominal": nominal[al],
                    }
                )
    details: dict[str, Any] = {
        "method": _methods([{"method": r["method"]} for r in rows]),
        "eps": "eps* = |<zeta_hat>| (the worst case over eps)",
        "curves": {"lemma3": rows, "lemma3_coverage": cov_rows},
    }
    combos = [(n, d) for n in case.n for d in case.deltas]  # the (n, delta) of each point
    paper, e12 = (decide_lemma3(points[mg], a_lvl) for mg in ("paper", "eq12"))
    counter = None
    if paper.verdict == "fails":
        j = paper.rejected.index(True)
        n, delta = combos[j]
        counter = _case_point(
            case, n=n, delta=delta, false_known_rate=float(excess["paper"][j] + delta), margin="paper"
        )
        details["reason"] = _failing_n_reason(
            sorted({combos[i][0] for i, rj in enumerate(paper.rejected) if rj}),
            f"false-known rate {format_number(float(excess['paper'][j] + delta), 4)} > delta {format_number(delta)}",
        )
    i = int(np.argmax(excess["eq12"]))
    details["eq12_margin"] = {
        "verdict": e12.verdict,
        "statistic": excess["eq12"][i],
        "ci": list(cis["eq12"][i]),
        "p_fail": e12.p_fail,
        "worst_n_delta": list(combos[i]),
    }
    i = int(np.argmax(excess["paper"]))
    details["worst_n_delta"] = list(combos[i])
    return CheckResult(
        claim="lemma3",
        case=case,
        verdict=paper.verdict,
        statistic=float(excess["paper"][i]),
        ci=cis["paper"][i],
        details=details,
        counterexample=counter,
        p_fail=paper.p_fail,
    )


# ----------------------------------------------------------------------------------- running
def run_checks(case: Case, *, claims=None, budget="quick", rng=None) -> list[CheckResult]:
    """Run ``claims`` (default: the case's) on one shared sample cache."""
    budget = get_budget(budget)
    cache = SampleCache(case, budget, rng)
    claims = case.claim_list if claims is None else tuple(c for c in claims if case.covers(c))
    return [run_claim_check(get_claim(c), case, budget=budget, cache=cache) for c in claims]
