"""The lemmas for likelihood learners of any observations, on cases that name a data law.

Each check draws ``budget.mc_replicates`` datasets of every n of a :class:`~verify.cases.LawCase`
from its law and evaluates the learner's ``zeta_hat``, ``CV`` and ``nu`` through the one code path of
:mod:`zeta_theory.likelihood` (closed-form leave-one-out where the learner has it). There is no
enumeration: the means are Monte-Carlo, with control variates of known mean zero:

* the plug-in progress of a fixed model ``theta`` (the learner's ``pseudo_true(law)``, or a fit on a
  large independent sample), ``n^2 (CV_theta(D^{-k}) - CV_theta(D))``, zero in mean by
  exchangeability whatever ``theta`` is;
* the products ``n s_a(tail) sbar_b(head)`` of the summed scores (in the fixed model's parameters,
  by central differences) of the last k observations and the mean scores of the first n - k:
  independent, so zero in mean when the fixed model is the pseudo-true one (the mean score is then
  zero); the first-order part of ``zeta_hat``'s fluctuation.

Together they remove about 99.9% of the variance of ``n^2 zeta_hat`` on the reference families.

Claims (registered by :mod:`verify.claims.builtin`; they require the tag ``likelihood``):

* ``lik_progress``: Lemma 1's rate (the exponent of ``<zeta_hat>`` in n is below ``-2 + 0.25``) and
  its constant: ``n^2 <zeta_hat> -> (k/2) tr(J^-1 K)`` (Takeuchi's trace, :mod:`zeta_theory.likelihood`),
  the limit extrapolated by a weighted fit ``n^2 <zeta_hat> = L + b / n`` on the grid: holds when the
  limit's whole interval lies within 5% of the prediction (two one-sided tests), fails when it is
  significantly more than 5% off;
* ``lik_cv_variance``, ``lik_zeta_variance``: ``Var CV <= <nu>``, ``Var zeta_hat <= 2 <nu>`` at every n (the grid rule
  of :mod:`verify.claims.lemmas`; a failure names the smallest failing n);
* ``lik_calibration``: the false-known rate of ``|zeta_hat| + alpha sqrt(nu) < |<zeta_hat>|`` is at most
  delta for ``alpha = Phi^-1(1 - delta)``;
* ``lik_certificate``: Lemma 2 where a model error is defined (the learner has ``pseudo_true(law)``):
  a small ``|<zeta_hat>|`` certifies a small model error ``E||theta_hat - theta*||_1`` (the fitted
  parameters against the pseudo-true ones), decided as the count cases' Lemma 2: the error's exponent
  in n on the upper grid must lie below ``-LEMMA2_MIN_DECAY`` while ``|<zeta_hat>|`` decays.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from verify.cases import Budget, Case, LawCase
from verify.claims.api import CalibrationFamily, CheckResult, LearnerReading, claim_check
from verify.claims.lemmas import (
    LEMMA1_SLOPE_TOL,
    LEMMA2_MIN_DECAY,
    FalseKnown,
    decide_lemma3,
    decide_variance_bound,
)
from verify.claims.registry import Claim
from verify.figures.likelihood import likelihood_figures
from verify.reporting.numbers import format_number as _fmt
from verify.samplers import SampleCache, control_variate_mean
from verify.stats import Estimate, clopper_pearson, var_ratio, wls_fit
from verify.stats import scipy_stats as sps  # scipy.stats on first use
from zeta_theory.families import (
    CategoricalLaw,
    CategoricalLearner,
    GaussianLaw,
    GaussianLearner,
    LaplaceLaw,
    LinearGaussianLearner,
    PoissonLaw,
    PoissonLearner,
    RegressionLaw,
)
from zeta_theory.likelihood import likelihood_estimates, model_parameters, takeuchi_trace, zeta_hat_limit_any

__all__ = [
    "CALIBRATION_BUDGET",
    "CONSTANT_REL_TOL",
    "LIKELIHOOD_CLAIMS",
    "LikelihoodSample",
    "as_law_case",
    "check_lik_calibration",
    "check_lik_certificate",
    "check_lik_cv_variance",
    "check_lik_progress",
    "check_lik_zeta_variance",
    "likelihood_calibration_families",
    "likelihood_cases",
    "likelihood_sample",
    "model_error",
    "predicted_limit",
]

#: Relative tolerance of Lemma 1's constant: the extrapolated limit within 5% of (k/2) tr(J^-1 K).
CONSTANT_REL_TOL = 0.05
#: Observations per chunk of the Monte-Carlo (datasets x n x observation size).
_CHUNK_OBS = 2_000_000
#: Size of the independent sample a model without ``pseudo_true`` is fitted on (the control variate).
_THETA_SAMPLE = 1_000_000


@dataclass
class LikelihoodSample:
    """Per-dataset values at one n: ``zeta_hat``, ``cv`` (of D), ``cv_head`` (of D^{-k}), ``nu`` (of D)
    and ``controls`` (columns of zero mean, for the control variates of ``n^2 zeta_hat``)."""

    n: int
    k: int
    size: int
    zeta_hat: np.ndarray
    cv: np.ndarray
    cv_head: np.ndarray
    nu: np.ndarray
    controls: np.ndarray
    method: str = "mc"
    #: ``||theta_hat - theta*||_1`` per dataset (:func:`model_error`), None without a pseudo-true model
    error: np.ndarray | None = None

    @property
    def exact(self) -> bool:
        return False


def as_law_case(case: Case) -> LawCase | None:
    """``case`` itself when it is a :class:`LawCase`; a count case of the core Dirichlet learner as the
    categorical law with :class:`~zeta_theory.families.CategoricalLearner`; None otherwise."""
    if isinstance(case, LawCase):
        return case
    if not case.is_dirichlet:
        return None
    return LawCase(
        case.name,
        law=CategoricalLaw(case.p),
        model=CategoricalLearner(case.S, case.get_learner()),
        k=case.k,
        n=tuple(n for n in case.n if n - case.k >= 2) or (case.k + 2,),
        deltas=case.deltas,
    )


def predicted_limit(case: LawCase) -> tuple[float, float, str]:
    """``(tr(J^-1 K), (k/2) tr, method)`` for the case's learner and law: the learner's closed form,
    or numerical differentiation (:func:`zeta_theory.likelihood.numerical_takeuchi_trace`)."""
    method = "closed form" if callable(getattr(case.model, "takeuchi_trace", None)) else "numerical"
    tr = takeuchi_trace(case.model, case.law, rng=0)
    return tr, zeta_hat_limit_any(tr, case.k), method


def _reference_model(case: LawCase) -> Any:
    """A fixed model for the control variates: the learner's ``pseudo_true(law)``, else its fit on
    :data:`_THETA_SAMPLE` independent observations (then the score products have a mean of order
    ``n k / _THETA_SAMPLE`` instead of 0: below 0.1% of the limit on the default grids)."""
    fn = getattr(case.model, "pseudo_true", None)
    if callable(fn):
        return fn(case.law)
    x = case.law.sample(np.random.default_rng(20121203), (1, _THETA_SAMPLE))
    return case.model.fit(x)


def _scores(learner: Any, model: Any, x: np.ndarray, step: float = 1e-5) -> np.ndarray | None:
    """Per-observation scores of ``logpdf`` in the model's parameters (central differences), or None
    when the model cannot be differentiated."""
    try:
        theta, rebuild = model_parameters(model)
    except TypeError:
        return None
    out = []
    for a in range(theta.size):
        e = np.zeros(theta.size)
        e[a] = step * max(1.0, abs(theta[a]))
        diff = np.asarray(learner.logpdf(rebuild(theta + e), x)) - np.asarray(learner.logpdf(rebuild(theta - e), x))
        out.append(diff / (2 * e[a]))
    return np.stack(out, axis=-1) if out else None


def model_error(learner: Any, x: np.ndarray, truth: Any) -> np.ndarray | None:
    """``||theta_hat - theta*||_1`` of each dataset of ``x``: the learner's fit against the model
    ``truth`` (its ``pseudo_true(law)``, a leading dataset axis of size 1) over the float entries the
    two share (:func:`zeta_theory.likelihood.model_parameters`); None when the models are not float
    arrays or mappings of them, or do not match."""
    fitted = learner.fit(x)
    rows = x.shape[0]
    if isinstance(truth, np.ndarray) and isinstance(fitted, np.ndarray):
        pairs = [(np.asarray(fitted, dtype=np.float64), truth)]
    elif isinstance(truth, dict) and isinstance(fitted, dict) and truth.keys() == fitted.keys():
        pairs = [(np.asarray(fitted[key]), np.asarray(truth[key])) for key in truth]
        if not all(a.dtype.kind == "f" and b.dtype.kind == "f" for a, b in pairs):
            return None
    else:
        return None
    out = np.zeros(rows)
    for fit, true in pairs:
        if fit.shape[:1] != (rows,) or true.shape[1:] != fit.shape[1:]:
            return None
        out += np.abs(fit - true).reshape(rows, -1).sum(axis=1)
    return out


def _controls(case: LawCase, x: np.ndarray, n: int, ref: Any) -> np.ndarray:
    k = case.k
    f = -np.broadcast_to(np.asarray(case.model.logpdf(ref, x), dtype=np.float64), x.shape[:2])
    plug = f[:, : n - k].mean(axis=1) - f.mean(axis=1)
    cols = [n * n * plug]
    s = _scores(case.model, ref, x)
    if s is not None and np.isfinite(s).all():
        tail = s[:, n - k :].sum(axis=1)
        head = s[:, : n - k].mean(axis=1)
        cols += [n * tail[:, a] * head[:, b] for a in range(s.shape[-1]) for b in range(s.shape[-1])]
    return np.stack(cols, axis=1)


def likelihood_sample(case: LawCase, n: int, replicates: int, rng: np.random.Generator) -> LikelihoodSample:
    """``replicates`` datasets of size ``n`` from the case's law, evaluated in chunks."""
    ref = _reference_model(case)
    truth = case.model.pseudo_true(case.law) if callable(getattr(case.model, "pseudo_true", None)) else None
    obs = int(np.prod(getattr(case.law, "obs_shape", ()) or (1,)))
    rows = max(1, min(replicates, _CHUNK_OBS // (n * obs)))
    parts: dict[str, list[np.ndarray]] = {key: [] for key in ("zh", "cv", "cvh", "nu", "c", "err")}
    done = 0
    while done < replicates:
        r = min(rows, replicates - done)
        x = np.asarray(case.law.sample(rng, (r, n)), dtype=np.float64)
        zh, nu, cv, cv_head = likelihood_estimates(x, case.model, case.k)
        parts["zh"].append(zh)
        parts["cv"].append(cv)
        parts["cvh"].append(cv_head)
        parts["nu"].append(nu)
        parts["c"].append(_controls(case, x, n, ref))
        err = None if truth is None else model_error(case.model, x, truth)
        if err is not None:
            parts["err"].append(err)
        done += r
    return LikelihoodSample(
        n=n,
        k=case.k,
        size=replicates,
        zeta_hat=np.concatenate(parts["zh"]),
        cv=np.concatenate(parts["cv"]),
        cv_head=np.concatenate(parts["cvh"]),
        nu=np.concatenate(parts["nu"]),
        controls=np.concatenate(parts["c"]),
        error=np.concatenate(parts["err"]) if parts["err"] and len(parts["err"]) == len(parts["c"]) else None,
    )


def _get(cache: SampleCache, case: LawCase, n: int) -> LikelihoodSample:
    """The case's sample at n, shared by the likelihood claims through the case's SampleCache (its
    per-n child generator, so a sample does not depend on which claims run)."""
    key = ("likelihood", n)
    store = cache._samples
    if key not in store:
        store[key] = likelihood_sample(case, n, cache.budget.mc_replicates, cache._children[n])
    return store[key]


def _cv_mean(x: np.ndarray, controls: np.ndarray) -> Estimate:
    """Mean of ``x`` with the zero-mean ``controls`` (least-squares coefficients)."""
    ok = np.isfinite(x).all() and np.isfinite(controls).all()
    if not ok or controls.shape[1] == 0:
        return control_variate_mean(x, None, 0.0)
    if controls.shape[1] == 1:
        return control_variate_mean(x, controls[:, 0], 0.0)
    cc = controls - controls.mean(axis=0)
    beta = np.linalg.lstsq(cc, x - x.mean(), rcond=None)[0]
    y = x - controls @ beta
    plain = control_variate_mean(x, None, 0.0)
    se = float(np.std(y, ddof=1) / math.sqrt(len(y)))
    return plain if se >= plain.se else Estimate(float(np.mean(y)), se, False)


def _not_applicable(case: Case, claim: str) -> CheckResult:
    why = "the likelihood claims need a case with a data law (LawCase) or the core Dirichlet learner"
    return CheckResult(
        claim=claim,
        case=case,
        verdict="inconclusive",
        statistic=math.nan,
        ci=(math.nan, math.nan),
        details={"reason": why, "method": "none"},
    )


# ------------------------------------------------------------------------------------ Lemma 1
def _samples(case: LawCase, cache: SampleCache) -> list[LikelihoodSample]:
    """The case's sample at every n of its grid (:func:`_get`)."""
    return [_get(cache, case, n) for n in case.n]


def _n2_rows(samples: list[LikelihoodSample]) -> tuple[list[dict[str, Any]], list[Estimate]]:
    rows, ests = [], []
    for s in samples:
        n = s.n
        est = _cv_mean(n * n * s.zeta_hat, s.controls)
        plain = control_variate_mean(n * n * s.zeta_hat, None, 0.0)
        ests.append(est)
        rows.append(
            {
                "n": n,
                "method": s.method,
                "size": s.size,
                "n2_mean_zeta_hat": est.value,
                "se": est.se,
                "se_without_control_variates": plain.se,
                "mean_zeta_hat": est.value / n**2,
                "mean_nu": float(np.mean(s.nu)),
            }
        )
    return rows, ests


def _rate(ns: np.ndarray, ests: list[Estimate], alpha: float) -> dict[str, Any]:
    vals = np.array([e.value for e in ests]) / ns**2
    se = np.array([e.se for e in ests]) / ns**2
    use = (vals > 0) & (vals - 3 * se > 0)
    bound = -2.0 + LEMMA1_SLOPE_TOL
    if use.sum() < 3:
        return {
            "verdict": "inconclusive",
            "reason": "fewer than 3 n with <zeta_hat> significantly > 0",
            "slope": math.nan,
        }
    fit = wls_fit(np.log(ns[use]), np.log(vals[use]), se[use] / vals[use], level=1 - 2 * alpha)
    p_fail = float(sps.norm.sf((fit.slope - bound) / fit.se)) if fit.se > 0 else float(fit.slope > bound)
    if fit.ci[1] < bound:
        verdict = "holds"
    elif p_fail <= alpha:
        verdict = "fails"
    else:
        verdict = "inconclusive"
    return {
        "verdict": verdict,
        "slope": fit.slope,
        "ci": [float(v) for v in fit.ci],
        "p_fail": p_fail,
        "bound": bound,
        "fit_range": [int(n) for n in ns[use]],
    }


def _constant(ns: np.ndarray, ests: list[Estimate], limit: float, alpha: float) -> dict[str, Any]:
    use = ns >= 30 if (ns >= 30).sum() >= 3 else np.arange(len(ns)) >= len(ns) - 3
    y = np.array([e.value for e in ests])[use]
    se = np.array([e.se for e in ests])[use]
    if use.sum() < 3:
        return {"verdict": "inconclusive", "reason": "fewer than 3 n to extrapolate from", "limit_estimate": math.nan}
    fit = wls_fit(1.0 / ns[use], y, se, coef=0, level=1 - 2 * alpha)
    tol = CONSTANT_REL_TOL * abs(limit)
    dist = abs(fit.slope - limit)
    p_fail = float(sps.norm.sf((dist - tol) / fit.se)) if fit.se > 0 else float(dist > tol)
    # holds: the whole interval inside the tolerance (two one-sided tests at level alpha). "Within
    # its interval or 5%" (holds whenever the interval reaches the prediction) held limits 12% off
    # the prediction in every set of its calibration family: a wide interval is no agreement.
    if limit - tol <= fit.ci[0] and fit.ci[1] <= limit + tol:
        verdict = "holds"
    elif p_fail <= alpha:
        verdict = "fails"
    else:
        verdict = "inconclusive"
    return {
        "verdict": verdict,
        "status": "applicable",
        "limit": limit,
        "limit_estimate": fit.slope,
        "limit_ci": [float(v) for v in fit.ci],
        "p_fail": p_fail,
        "fit_range": [int(n) for n in ns[use]],
        "n2_mean_at_largest_n": float(ests[-1].value),
        "n2_se_at_largest_n": float(ests[-1].se),
    }


def _worst(*verdicts: str) -> str:
    if "fails" in verdicts:
        return "fails"
    return "holds" if all(v == "holds" for v in verdicts) else "inconclusive"


@claim_check
def check_lik_progress(case: Case, *, budget: Budget, cache: SampleCache) -> CheckResult:
    """Lemma 1 for a likelihood learner: ``<zeta_hat> = O(1/n^2)`` (statistic: the fitted exponent)
    and ``n^2 <zeta_hat> -> (k/2) tr(J^-1 K)`` (``details["constant"]``). The verdict is the worse of
    the two; ``p_fail`` the Bonferroni of their p-values."""
    lc = as_law_case(case)
    if lc is None:
        return _not_applicable(case, "lik_progress")
    if lc is not case:
        cache = SampleCache(lc, budget, np.random.default_rng(cache._children[case.n[0]].integers(2**63)))
    return _progress_result(case, lc, _samples(lc, cache), budget.alpha)


def _progress_result(case: Case, lc: LawCase, samples: list[LikelihoodSample], alpha: float) -> CheckResult:
    """Lemma 1's verdict from the samples (the check's rule; the calibration families call it on
    synthetic samples)."""
    tr, limit, how = predicted_limit(lc)
    rows, ests = _n2_rows(samples)
    for row in rows:
        row["predicted_limit"] = limit
    ns = np.array(lc.n, dtype=float)
    rate = _rate(ns, ests, alpha)
    const = _constant(ns, ests, limit, alpha)
    const.update(trace=tr, trace_method=how)
    verdict = _worst(rate["verdict"], const["verdict"])
    p_fail = min(1.0, 2 * min(rate.get("p_fail", 1.0), const.get("p_fail", 1.0)))
    counter = None
    if verdict == "fails":
        counter = {"case": lc.name, "n": int(lc.n[-1]), "n2_mean_zeta_hat": ests[-1].value, "predicted": limit}
    details: dict[str, Any] = {
        "method": "mc",
        "law": lc.law.spec(),
        "learner": repr(lc.model),
        "rate": rate,
        "constant": const,
        "curves": {"lik_progress": rows},
    }
    reasons = [d["reason"] for d in (rate, const) if "reason" in d]
    if reasons:
        details["reason"] = "; ".join(reasons)
    ci = tuple(rate.get("ci", (math.nan, math.nan)))
    return CheckResult(
        claim="lik_progress",
        case=case,
        verdict=verdict,
        statistic=float(rate["slope"]),
        ci=(float(ci[0]), float(ci[1])),
        details=details,
        counterexample=counter,
        p_fail=p_fail,
        exact=False,
    )


# ------------------------------------------------------------------------------------ eqs. 11-12
def _variance(case: Case, budget: Budget, cache: SampleCache, claim: str) -> CheckResult:
    lc = as_law_case(case)
    if lc is None:
        return _not_applicable(case, claim)
    if lc is not case:
        cache = SampleCache(lc, budget, np.random.default_rng(cache._children[case.n[0]].integers(2**63)))
    return _variance_result(case, lc, _samples(lc, cache), claim, budget.alpha)


def _variance_result(case: Case, lc: LawCase, samples: list[LikelihoodSample], claim: str, alpha: float) -> CheckResult:
    """Eq. 11's or 12's verdict from the samples (the check's rule; also the calibration families')."""
    factor = 1.0 if claim == "lik_cv_variance" else 2.0
    ests, rows = [], []
    for s in samples:
        n = s.n
        x = s.cv if claim == "lik_cv_variance" else s.zeta_hat
        r = var_ratio(x, s.nu, None, factor)
        ests.append(r)
        lo, hi = r.ci(1 - 2 * alpha)
        rows.append({"n": n, "method": "mc", "size": s.size, "ratio": r.value, "se": r.se, "ci_low": lo, "ci_high": hi})
    decision = decide_variance_bound(ests, lc.n, alpha)
    for row, a in zip(rows, decision.adjusted):
        row["p_adjusted"] = a
    i = int(np.nanargmax([e.value for e in ests]))
    details: dict[str, Any] = {
        "method": "mc",
        "bound": f"Var {'CV' if factor == 1 else 'zeta_hat'} <= {factor:g} <nu>",
        "curves": {claim: rows},
        "argmax_n": lc.n[i],
    }
    counter = None
    if decision.verdict == "fails":
        j = decision.rejected.index(True)  # the grid is sorted: the smallest failing n
        counter = {"case": lc.name, "n": int(lc.n[j]), "ratio": ests[j].value}
        details["smallest_failing_n"] = int(lc.n[j])
    if decision.reason:
        details["reason"] = decision.reason
    return CheckResult(
        claim=claim,
        case=case,
        verdict=decision.verdict,
        statistic=float(ests[i].value),
        ci=ests[i].ci(1 - 2 * alpha),
        details=details,
        counterexample=counter,
        p_fail=decision.p_fail,
        exact=False,
    )


@claim_check
def check_lik_cv_variance(case: Case, *, budget: Budget, cache: SampleCache) -> CheckResult:
    """Eq. 11 for a likelihood learner: ``Var CV <= <nu>`` at every n (statistic: the largest ratio)."""
    return _variance(case, budget, cache, "lik_cv_variance")


@claim_check
def check_lik_zeta_variance(case: Case, *, budget: Budget, cache: SampleCache) -> CheckResult:
    """Eq. 12 for a likelihood learner: ``Var zeta_hat <= 2 <nu>`` at every n (statistic: the largest ratio)."""
    return _variance(case, budget, cache, "lik_zeta_variance")


# ------------------------------------------------------------------------------------ Lemma 3
@claim_check
def check_lik_calibration(case: Case, *, budget: Budget, cache: SampleCache) -> CheckResult:
    """Lemma 3 for a likelihood learner: ``P(|zeta_hat| + alpha sqrt(nu) < |<zeta_hat>|) <= delta`` at
    every (n, delta), ``alpha = Phi^-1(1 - delta)``; ``<zeta_hat>`` with control variates, its
    interval's ends giving the two counts of :class:`~verify.claims.lemmas.FalseKnown`."""
    lc = as_law_case(case)
    if lc is None:
        return _not_applicable(case, "lik_calibration")
    if lc is not case:
        cache = SampleCache(lc, budget, np.random.default_rng(cache._children[case.n[0]].integers(2**63)))
    return _calibration_result(case, lc, _samples(lc, cache), budget.alpha)


def _calibration_result(case: Case, lc: LawCase, samples: list[LikelihoodSample], alpha: float) -> CheckResult:
    """Lemma 3's verdict from the samples (the check's rule; also the calibration families')."""
    points, rows = [], []
    for s in samples:
        n = s.n
        est = _cv_mean(n * n * s.zeta_hat, s.controls)
        lo, hi = est.ci(1 - 2 * alpha)
        eps = abs(est.value) / n**2
        eps_lo = 0.0 if lo <= 0 <= hi else min(abs(lo), abs(hi)) / n**2
        eps_hi = max(abs(lo), abs(hi)) / n**2
        score = np.abs(s.zeta_hat)
        for delta in lc.deltas:
            a = float(sps.norm.ppf(1 - delta))
            with np.errstate(invalid="ignore"):
                margin = score + a * np.sqrt(s.nu)
            rate = float(np.mean(margin < eps))
            low, high = int(np.sum(margin < eps_lo)), int(np.sum(margin < eps_hi))
            points.append(FalseKnown(rate, delta, False, not math.isfinite(est.value), low, high, s.size))
            rows.append({"n": n, "delta": delta, "false_known": rate, "false_known_low": low / s.size})
    decision = decide_lemma3(points, alpha)
    excess = [pt.rate - pt.delta for pt in points]
    i = int(np.argmax(excess))
    ci_rate = clopper_pearson(points[i].count_high, points[i].total, 2 * alpha)
    counter = None
    if decision.verdict == "fails":
        j = decision.rejected.index(True)
        counter = {"case": lc.name, "n": rows[j]["n"], "delta": rows[j]["delta"], "false_known": rows[j]["false_known"]}
    details: dict[str, Any] = {
        "method": "mc",
        "curves": {"lik_calibration": rows},
        "worst_n_delta": [rows[i]["n"], rows[i]["delta"]],
    }
    if decision.verdict == "inconclusive":
        details["reason"] = "some upper confidence bound of the false-known rate reaches delta"
    return CheckResult(
        claim="lik_calibration",
        case=case,
        verdict=decision.verdict,
        statistic=float(excess[i]),
        ci=(float(ci_rate[0] - points[i].delta), float(ci_rate[1] - points[i].delta)),
        details=details,
        counterexample=counter,
        p_fail=decision.p_fail,
        exact=False,
    )


# ------------------------------------------------------------------------------------ Lemma 2
def _exponent(ns: np.ndarray, vals: np.ndarray, se: np.ndarray, alpha: float, margin: float = 3.0) -> Any:
    """WLS fit of ``log vals`` on ``log n`` (None unless every value exceeds ``margin`` standard errors)."""
    if len(ns) < 3 or not (np.isfinite(vals).all() and np.isfinite(se).all()) or not (vals - margin * se > 0).all():
        return None
    return wls_fit(np.log(ns), np.log(vals), np.maximum(se, 1e-300) / vals, level=1 - 2 * alpha)


def _certificate(errors: np.ndarray, zetas: np.ndarray, ns: np.ndarray) -> list[dict[str, Any]]:
    """``eps'(eps) = min{|<zeta_hat>_n| : e_n >= eps}`` on an eps grid (as the count cases' Lemma 2)."""
    if not (np.isfinite(errors).all() and np.isfinite(zetas).all() and errors.max() > 0):
        return []
    out = []
    pos = errors[errors > 0]
    for eps in np.unique(np.concatenate([np.geomspace(pos.min(), errors.max() * 1.5, 12), pos])):
        hit = zetas[errors >= eps]
        out.append(
            {
                "eps": float(eps),
                "eps_prime": float(hit.min()) if hit.size else math.inf,
                "n_at_eps_prime": int(ns[errors >= eps][np.argmin(hit)]) if hit.size else None,
            }
        )
    return out


@claim_check
def check_lik_certificate(case: Case, *, budget: Budget, cache: SampleCache) -> CheckResult:
    """Lemma 2 for a likelihood learner: a small ``|<zeta_hat>|`` certifies a small model error.

    The model error is ``e_n = E||theta_hat - theta*||_1`` (:func:`model_error`: the fitted parameters
    against the learner's ``pseudo_true(law)``), Monte-Carlo on the datasets the other likelihood
    claims use. Statistic: the exponent ``beta`` of ``e_n ~ n^beta`` on the upper half of the grid (at
    least 3 points; WLS with CI). ``holds`` when its CI lies below ``-LEMMA2_MIN_DECAY``; ``fails``
    when ``p_fail = P(beta <= -LEMMA2_MIN_DECAY)`` (one-sided, normal) is at most alpha while
    ``|<zeta_hat>|`` does decay on the same range (the exponent's interval below 0): the error stays
    while the progress vanishes, so no threshold on ``|<zeta_hat>|`` guarantees a small error;
    ``inconclusive`` otherwise, and when the learner defines no pseudo-true model (no model error).
    """
    lc = as_law_case(case)
    if lc is None:
        return _not_applicable(case, "lik_certificate")
    if lc is not case:
        cache = SampleCache(lc, budget, np.random.default_rng(cache._children[case.n[0]].integers(2**63)))
    return _certificate_result(case, lc, _samples(lc, cache), budget.alpha)


def _certificate_result(case: Case, lc: LawCase, samples: list[LikelihoodSample], alpha: float) -> CheckResult:
    """Lemma 2's verdict from the samples (the check's rule; also the calibration families')."""
    rows, errs, zetas = [], [], []
    for s in samples:
        n = s.n
        z = _cv_mean(n * n * s.zeta_hat, s.controls)
        e = control_variate_mean(s.error, None, 0.0) if s.error is not None else Estimate(math.nan, math.nan, False)
        errs.append(e)
        zetas.append(Estimate(abs(z.value) / n**2, z.se / n**2, False))
        rows.append(
            {
                "n": n,
                "method": s.method,
                "size": s.size,
                "mean_model_error": e.value,
                "model_error_se": e.se,
                "abs_mean_zeta_hat": abs(z.value) / n**2,
                "zeta_se": z.se / n**2,
            }
        )
    ns = np.array(lc.n, dtype=float)
    e_val = np.array([e.value for e in errs])
    idx = (
        list(range(len(ns) // 2, len(ns))) if len(ns) - len(ns) // 2 >= 3 else list(range(max(0, len(ns) - 3), len(ns)))
    )
    bound = -LEMMA2_MIN_DECAY
    details: dict[str, Any] = {
        "method": "mc",
        "model_error": "E||theta_hat - theta*||_1 (theta* = the learner's pseudo_true(law))",
        "min_decay": LEMMA2_MIN_DECAY,
        "fit_range": [int(ns[i]) for i in idx],
        "curves": {
            "lik_certificate": rows,
            "lik_certificate_eps": _certificate(e_val, np.array([z.value for z in zetas]), ns),
        },
    }
    verdict, statistic, ci, counter = "inconclusive", math.nan, (math.nan, math.nan), None
    p_fail: float | None = None  # a number only when the exponent was tested
    if not np.isfinite(e_val).all():
        details["reason"] = "the learner defines no pseudo-true model (pseudo_true(law)): no model error"
    elif (e_val[idx] <= 1e-15).all():
        verdict, statistic, ci = "holds", -math.inf, (-math.inf, -math.inf)
        details["reason"] = "the model error is 0 on the upper grid"
    else:
        sel = np.array(idx)
        fit = _exponent(ns[sel], e_val[sel], np.array([errs[i].se for i in idx]), alpha)
        z_val, z_se = np.array([zetas[i].value for i in idx]), np.array([zetas[i].se for i in idx])
        zfit = _exponent(ns[sel], z_val, z_se, alpha, margin=0.0)  # as Lemma 2's: |<zeta_hat>| > 0 suffices
        if zfit is not None:
            details["zeta_exponent"] = zfit.slope
            details["zeta_exponent_ci"] = [float(v) for v in zfit.ci]
        if fit is None:
            details["reason"] = "the model error is not significantly positive on the upper grid"
        else:
            statistic, ci = float(fit.slope), (float(fit.ci[0]), float(fit.ci[1]))
            p_fail = float(sps.norm.cdf((bound - fit.slope) / fit.se)) if fit.se > 0 else float(fit.slope <= bound)
            zeta_decays = zfit is not None and zfit.ci[1] < 0
            if ci[1] < bound:
                verdict = "holds"
            elif p_fail <= alpha and zeta_decays:
                verdict = "fails"
                counter = {
                    "case": lc.name,
                    "n": [int(ns[i]) for i in idx],
                    "error_exponent": statistic,
                    "mean_model_error_at_largest_n": float(e_val[-1]),
                }
            elif not zeta_decays:
                details["reason"] = "|<zeta_hat>| does not decay on the upper grid: the premise is never approached"
            else:
                details["reason"] = "the error exponent's interval straddles -LEMMA2_MIN_DECAY"
    return CheckResult(
        claim="lik_certificate",
        case=case,
        verdict=verdict,
        statistic=statistic,
        ci=ci,
        details=details,
        counterexample=counter,
        p_fail=p_fail,
        exact=False,
    )


# ------------------------------------------------------------------------------------ cases
def likelihood_cases(long: bool = False) -> list[LawCase]:
    """The reference cases: the Gaussian learner on Gaussian and (misspecified) Laplace data, the
    Poisson learner, linear-Gaussian regression with two features, and the Dirichlet learner on
    categories. ``long``: the n grid runs to 5120 (else 640)."""
    top = 10 if long else 7
    grid = tuple(10 * 2**i for i in range(top))
    return [
        LawCase("lik-gauss-k1", law=GaussianLaw(), model=GaussianLearner(), k=1, n=grid),
        LawCase("lik-laplace-k2", law=LaplaceLaw(), model=GaussianLearner(), k=2, n=grid),
        LawCase("lik-poisson-k1", law=PoissonLaw(3.0), model=PoissonLearner(), k=1, n=grid),
        LawCase("lik-regression-k1", law=RegressionLaw(), model=LinearGaussianLearner(), k=1, n=grid),
        LawCase("lik-categorical-k2", law=CategoricalLaw((0.6, 0.3, 0.1)), model=CategoricalLearner(3), k=2, n=grid),
    ]


# ------------------------------------------------------------------------------------ calibration
#: The budget of the calibration families: the lemma claims' (``verify.claims.builtin.CALIBRATION_BUDGET``,
#: which imports this module; ``tests/test_likelihood_calibration.py`` checks they are equal).
CALIBRATION_BUDGET = Budget("calibration", mc_replicates=4000, max_enumeration=0, search_examples=0, alpha=0.01)
#: The grid and k of the calibration families' synthetic samples: those of the reference cases
#: (n = 10..640, k = 1), at the calibration budget's replicates.
_CAL_GRID = tuple(10 * 2**i for i in range(7))


def _cal_case() -> LawCase:
    """The case whose grid, k, deltas and predicted limit ((k/2) tr(J^-1 K) = 1: the normal learner
    on normal data) the synthetic samples stand for."""
    return LawCase("calibration-synthetic", law=GaussianLaw(), model=GaussianLearner(), k=1, n=_CAL_GRID)


def _skewed(rng: np.random.Generator, size: int) -> np.ndarray:
    """Noise of mean 0 and variance 1, skewed as second-order terms are (a normal and a centred chi^2_1)."""
    g = rng.standard_normal(size)
    return 0.6 * rng.standard_normal(size) + 0.8 * (g * g - 1.0) / math.sqrt(2.0)


def _synthetic(
    rng: np.random.Generator,
    n: int,
    R: int,
    n2_mean: float,
    *,
    cv_ratio: float = 0.05,
    zeta_ratio: float | None = None,
    error_mean: float | None = None,
) -> LikelihoodSample:
    """One n's synthetic sample with known truth, shaped as the reference families' (the normal
    learner's magnitudes at the calibration budget): ``n^2 zeta_hat = n2_mean + 0.7 n c + (4 + 140/n) e``
    with a control ``c`` of mean 0 (its correlation with ``n^2 zeta_hat`` the first-order fluctuation
    the control variates remove) and skewed noise ``e``; ``nu`` Gamma-distributed of mean 0.5;
    ``CV`` with ``Var CV = cv_ratio <nu>``; ``zeta_hat``'s variance is that of the first line
    unless ``zeta_ratio`` is given as ``Var zeta_hat / (2 <nu>)`` (then a rescaled copy); the model
    error (``error_mean`` given) Gamma of shape 2 around its mean."""
    c = rng.standard_normal(R)
    y = n2_mean + 0.7 * n * c + (4.0 + 140.0 / n) * _skewed(rng, R)
    nu = rng.gamma(4.0, 0.5 / 4.0, R)
    zh = y / n**2
    if zeta_ratio is not None:
        zh = n2_mean / n**2 + math.sqrt(2.0 * zeta_ratio * 0.5) * _skewed(rng, R)
    cv = 1.4 + math.sqrt(cv_ratio * 0.5) * _skewed(rng, R)
    err = None if error_mean is None else error_mean * rng.gamma(2.0, 0.5, R)
    return LikelihoodSample(
        n=n, k=1, size=R, zeta_hat=zh, cv=cv, cv_head=cv + zh, nu=nu, controls=c[:, None], error=err
    )


def _synthetic_false_known(
    rng: np.random.Generator, n: int, R: int, deltas: tuple[float, ...], rates: dict[float, float]
) -> LikelihoodSample:
    """One n's synthetic sample whose false-known rate ``P(|zeta_hat| + alpha_delta sqrt(nu) < <zeta_hat>)``
    is exactly ``rates[delta]`` for each delta (``alpha_delta = Phi^-1(1 - delta)``): ``nu = 1``,
    ``<zeta_hat> = 3``; ``zeta_hat >= 0`` uniform between consecutive thresholds
    ``t_delta = 3 - alpha_delta`` with the masses the rates ask for, beyond the last one
    ``t + Exp`` with the mean that makes ``<zeta_hat> = 3``. (Per n the scale is free: the rule sees
    ``n^2 zeta_hat``.)"""
    mu = 3.0
    order = sorted(deltas)  # thresholds increase with delta
    t = [mu - float(sps.norm.ppf(1.0 - d)) for d in order]
    q = [rates[d] for d in order]
    if not all(a <= b for a, b in itertools.pairwise(q)) or t[0] <= 0:
        raise ValueError(f"rates={rates!r}: the false-known rates must not decrease with delta")
    edges, masses = [0.0, *t], [q[0]] + [b - a for a, b in itertools.pairwise(q)]
    mean_low = sum(m * 0.5 * (lo + hi) for m, lo, hi in zip(masses, edges, edges[1:]))
    tail = (mu - mean_low) / (1.0 - q[-1]) - t[-1]
    part = rng.choice(len(masses) + 1, size=R, p=[*masses, 1.0 - q[-1]])
    u = rng.random(R)
    z = np.empty(R)
    for j in range(len(masses)):
        sel = part == j
        z[sel] = edges[j] + (edges[j + 1] - edges[j]) * u[sel]
    last = part == len(masses)
    z[last] = t[-1] + rng.exponential(tail, int(last.sum()))
    zh = z / n**2
    nu = np.full(R, 1.0 / n**4)
    return LikelihoodSample(
        n=n, k=1, size=R, zeta_hat=zh, cv=np.zeros(R), cv_head=zh, nu=nu, controls=rng.standard_normal((R, 1))
    )


def _cal_simulate(claim: str, rule: str, make: Any) -> Any:
    """``simulate(rng)``: the synthetic samples ``make(rng, n, R)`` at every n of the grid, through
    the claim's own decision (the function its check calls), its verdict (``rule`` ``"main"``) or a
    sub-verdict (``details[rule]["verdict"]``)."""

    def simulate(rng: np.random.Generator) -> str:
        case = _cal_case()
        R, alpha = CALIBRATION_BUDGET.mc_replicates, CALIBRATION_BUDGET.alpha
        samples = [make(rng, n, R) for n in case.n]
        if claim == "lik_progress":
            res = _progress_result(case, case, samples, alpha)
        elif claim in ("lik_cv_variance", "lik_zeta_variance"):
            res = _variance_result(case, case, samples, claim, alpha)
        elif claim == "lik_calibration":
            res = _calibration_result(case, case, samples, alpha)
        else:
            res = _certificate_result(case, case, samples, alpha)
        return res.verdict if rule == "main" else res.details[rule]["verdict"]

    return simulate


def _progress_families() -> list[tuple[str, str, str, Any, float | None, str]]:
    """(name, rule, truth, make, effect, effect name) of Lemma 1's families: the rate rule on
    ``<zeta_hat> = C n^beta`` (at the bound ``beta = -1.75`` and beyond it), the constant rule on
    ``n^2 <zeta_hat> = L (1 + 10/n + 350/n^2)`` against the predicted 1 (the reference families'
    pre-asymptotic shape), L at the prediction, at the 5% tolerance, and beyond it."""
    bound = -2.0 + LEMMA1_SLOPE_TOL
    out: list[tuple[str, str, str, Any, float | None, str]] = []
    for beta, truth in ((-2.0, "holds"), (bound, "holds"), (-1.6, "fails"), (-1.45, "fails")):
        make = functools.partial(_power_law_sample, beta=beta)
        label = "at the bound" if beta == bound else ("the paper's" if beta == -2.0 else "above the bound")
        out.append(
            (
                f"rate, exponent {beta:g} ({label}, {truth})",
                "rate",
                truth,
                make,
                None if truth == "holds" else beta - bound,
                "exponent + 1.75",
            )
        )
    for L, truth in (
        (1.0, "holds"),
        (1.0 + CONSTANT_REL_TOL, "holds"),
        (1.12, "fails"),
        (1.2, "fails"),
        (1.35, "fails"),
    ):
        make = functools.partial(_limit_sample, limit=L)
        where = "at the prediction" if L == 1.0 else ("at the 5% tolerance" if truth == "holds" else "beyond it")
        out.append(
            (
                f"constant, limit {L:g} x predicted ({where}, {truth})",
                "constant",
                truth,
                make,
                None if truth == "holds" else L - 1.0 - CONSTANT_REL_TOL,
                "|limit / predicted - 1| - 0.05",
            )
        )
    return out


def _power_law_sample(rng: np.random.Generator, n: int, R: int, *, beta: float) -> LikelihoodSample:
    return _synthetic(rng, n, R, (n / 640.0) ** (beta + 2.0))


def _limit_sample(rng: np.random.Generator, n: int, R: int, *, limit: float) -> LikelihoodSample:
    return _synthetic(rng, n, R, limit * (1.0 + 10.0 / n + 350.0 / n**2))


def _ratio_sample(rng: np.random.Generator, n: int, R: int, *, claim: str, ratio: Any) -> LikelihoodSample:
    r = float(ratio(n))
    if claim == "lik_cv_variance":
        return _synthetic(rng, n, R, 1.0, cv_ratio=r)
    return _synthetic(rng, n, R, 1.0, zeta_ratio=r)


def _variance_families(claim: str) -> list[tuple[str, str, str, Any, float | None, str]]:
    """Eq. 11's or 12's families: the ratio exactly at the bound 1 at every n (the grid rule's
    hardest null), and above it at every n or at one n only."""
    rows: list[tuple[str, str, Any, float | None]] = [
        ("ratio 1 at every n (at the bound, holds)", "holds", lambda n: 1.0, None),
        ("ratio 0.5 at every n (holds)", "holds", lambda n: 0.5, None),
        ("ratio 1.05 at every n (fails)", "fails", lambda n: 1.05, 0.05),
        ("ratio 1.1 at every n (fails)", "fails", lambda n: 1.1, 0.1),
        ("ratio 1.3 at n = 20 only, 0.5 elsewhere (fails)", "fails", lambda n: 1.3 if n == 20 else 0.5, 0.3),
    ]
    return [
        (name, "main", truth, functools.partial(_ratio_sample, claim=claim, ratio=ratio), effect, "ratio - 1")
        for name, truth, ratio, effect in rows
    ]


def _false_known_sample(rng: np.random.Generator, n: int, R: int, *, rates: Any) -> LikelihoodSample:
    return _synthetic_false_known(rng, n, R, (0.05, 0.1, 0.2), rates(n))


def _calibration_families() -> list[tuple[str, str, str, Any, float | None, str]]:
    """Lemma 3's families (deltas 0.05, 0.1, 0.2): the false-known rate exactly delta at every
    (n, delta) (the hardest null: 21 points at the bound), half of it, and above it."""
    at = {0.05: 0.05, 0.1: 0.1, 0.2: 0.2}
    half = {d: d / 2 for d in at}
    rows: list[tuple[str, str, Any, float | None]] = [
        ("rate = delta at every (n, delta) (at the bound, holds)", "holds", lambda n: at, None),
        ("rate = delta / 2 (holds)", "holds", lambda n: half, None),
        ("rate 0.07 at delta = 0.05, every n (fails)", "fails", lambda n: {**at, 0.05: 0.07, 0.1: 0.1}, 0.02),
        ("rate 0.1 at delta = 0.05, every n (fails)", "fails", lambda n: {**at, 0.05: 0.1}, 0.05),
        (
            "rate 0.3 at delta = 0.2, n = 80 only (fails)",
            "fails",
            lambda n: {**half, 0.2: 0.3} if n == 80 else half,
            0.1,
        ),
    ]
    return [
        (name, "main", truth, functools.partial(_false_known_sample, rates=rates), effect, "false-known rate - delta")
        for name, truth, rates, effect in rows
    ]


def _error_sample(rng: np.random.Generator, n: int, R: int, *, beta: float) -> LikelihoodSample:
    return _synthetic(rng, n, R, 1.0 + 10.0 / n + 350.0 / n**2, error_mean=0.8 * (n / 10.0) ** beta)


def _certificate_families() -> list[tuple[str, str, str, Any, float | None, str]]:
    """Lemma 2's families: the model error ``E||theta_hat - theta*||_1 ~ n^beta`` while ``<zeta_hat>``
    decays as the reference families' (``n^2 <zeta_hat> -> 1``): beta = -1/2 (a regular model),
    at the bound ``-LEMMA2_MIN_DECAY``, and above it (the error levelling off)."""
    bound = -LEMMA2_MIN_DECAY
    out: list[tuple[str, str, str, Any, float | None, str]] = []
    for beta, truth in ((-0.5, "holds"), (bound, "holds"), (-0.09, "fails"), (-0.05, "fails"), (0.0, "fails")):
        label = "at the bound, " if beta == bound else ""
        out.append(
            (
                f"error exponent {beta:g} ({label}{truth})",
                "main",
                truth,
                functools.partial(_error_sample, beta=beta),
                None if truth == "holds" else beta - bound,
                "error exponent + 0.1",
            )
        )
    return out


def likelihood_calibration_families(claim: str) -> list[CalibrationFamily]:
    """The calibration families of a likelihood claim: synthetic samples of known truth (the
    per-dataset ``zeta_hat``, ``CV``, ``nu``, control variates and model errors a check computes from
    data), at the reference cases' grid and the calibration budget's replicates, decided by the
    claim's own rule (the function its check calls after drawing the data). Cheap: no learner is
    fitted. Nominal: the budget's alpha."""
    table: dict[str, Any] = {
        "lik_progress": _progress_families,
        "lik_cv_variance": functools.partial(_variance_families, "lik_cv_variance"),
        "lik_zeta_variance": functools.partial(_variance_families, "lik_zeta_variance"),
        "lik_calibration": _calibration_families,
        "lik_certificate": _certificate_families,
    }
    if claim not in table:
        raise ValueError(f"claim={claim!r} must be one of {', '.join(table)}")
    return [
        CalibrationFamily(
            name=name,
            claim=claim,
            truth=truth,
            nominal=CALIBRATION_BUDGET.alpha,
            simulate=_cal_simulate(claim, rule, make),
            effect=effect,
            effect_name=effect_name,
            rule=rule,
        )
        for name, rule, truth, make, effect, effect_name in table[claim]()
    ]


# ------------------------------------------------------------------------------------ readings
def _lemma1_reading(res: CheckResult, part: str) -> LearnerReading:
    d = res.details
    if part == "rate":
        rate = d.get("rate", {})
        ci = tuple(rate.get("ci", (math.nan, math.nan)))
        bound = -2.0 + LEMMA1_SLOPE_TOL
        return LearnerReading(
            verdict=rate.get("verdict", res.verdict),
            statistic=float(rate.get("slope", math.nan)),
            bound=bound,
            ci=(float(ci[0]), float(ci[1])),
            n=tuple(rate.get("fit_range") or res.case.n),
            text=f"exponent of <zeta_hat> in n = {_fmt(rate.get('slope'))} (CI [{_fmt(ci[0])}, {_fmt(ci[1])}]) vs bound < {_fmt(bound)}",
            reason=rate.get("reason"),
        )
    c = d.get("constant", {})
    ci = tuple(c.get("limit_ci", (math.nan, math.nan)))
    return LearnerReading(
        verdict=c.get("verdict", "inconclusive"),
        statistic=float(c.get("limit_estimate", math.nan)),
        bound=float(c.get("limit", math.nan)),
        ci=(float(ci[0]), float(ci[1])),
        n=tuple(c.get("fit_range") or res.case.n),
        text=(
            f"extrapolated lim n^2 <zeta_hat> = {_fmt(c.get('limit_estimate'))} (CI [{_fmt(ci[0])}, {_fmt(ci[1])}]) vs "
            f"(k/2) tr(J^-1 K) = {_fmt(c.get('limit'))} (tr = {_fmt(c.get('trace'))}, {c.get('trace_method')}; "
            f"holds when the CI lies within {CONSTANT_REL_TOL:.0%})"
        ),
        reason=c.get("reason"),
        show_counterexample=False,
    )


def _lemma1_note(c: dict) -> str:
    const = c["details"].get("constant", {})
    return (
        f" n^2<zeta_hat> -> {_fmt(const.get('limit_estimate'))} vs (k/2) tr(J^-1 K) = {_fmt(const.get('limit'))}"
        f" ({const.get('verdict')})"
    )


def _ratio_excess(result: CheckResult) -> float:
    return float(result.statistic) - 1.0


def _certificate_margin(result: CheckResult) -> float:
    return float(result.ci[0]) + LEMMA2_MIN_DECAY


_REQUIRES = frozenset({"likelihood"})

#: The likelihood claims, in report order (registered by :mod:`verify.claims.builtin`). Not in the
#: default suite of count cases: they run on cases with a data law.
LIKELIHOOD_CLAIMS = (
    Claim(
        name="lik_progress",
        calibration=functools.partial(likelihood_calibration_families, "lik_progress"),
        statement="Lemma 1 for a likelihood learner: <zeta_hat> = O(1/n^2) and n^2 <zeta_hat> -> (k/2) tr(J^-1 K)",
        statistic="fitted exponent of <zeta_hat> in n",
        check=check_lik_progress,
        default=False,
        requires=_REQUIRES,
        kind="rate",
        figures=likelihood_figures,
        report_note=_lemma1_note,
        learner_parts=("rate", "constant"),
        labels={
            "rate": "Lemma 1 <zeta_hat> = O(1/n^2) (likelihood)",
            "constant": "Lemma 1 constant n^2 <zeta_hat> -> (k/2) tr(J^-1 K)",
        },
        learner_cases=("rate",),
        read_part=_lemma1_reading,
    ),
    Claim(
        name="lik_cv_variance",
        calibration=functools.partial(likelihood_calibration_families, "lik_cv_variance"),
        statement="eq. 11 for a likelihood learner: Var CV <= <nu>",
        statistic="max over n of Var CV / <nu>",
        check=check_lik_cv_variance,
        default=False,
        requires=_REQUIRES,
        kind="bound",
        labels={"": "eq. 11 Var CV <= <nu> (likelihood)"},
        learner_cases=("rate",),
        violation=_ratio_excess,
        violation_text="max over n of Var CV / <nu>, minus 1",
    ),
    Claim(
        name="lik_zeta_variance",
        calibration=functools.partial(likelihood_calibration_families, "lik_zeta_variance"),
        statement="eq. 12 for a likelihood learner: Var zeta_hat <= 2 <nu>",
        statistic="max over n of Var zeta_hat / (2 <nu>)",
        check=check_lik_zeta_variance,
        default=False,
        requires=_REQUIRES,
        kind="bound",
        labels={"": "eq. 12 Var zeta_hat <= 2 <nu> (likelihood)"},
        learner_cases=("rate",),
        violation=_ratio_excess,
        violation_text="max over n of Var zeta_hat / (2 <nu>), minus 1",
    ),
    Claim(
        name="lik_calibration",
        calibration=functools.partial(likelihood_calibration_families, "lik_calibration"),
        statement="Lemma 3 for a likelihood learner: |zeta_hat| + alpha sqrt(nu) < |<zeta_hat>| with probability at most delta",
        statistic="max over (n, delta) of false-known rate - delta",
        check=check_lik_calibration,
        default=False,
        requires=_REQUIRES,
        kind="bound",
        labels={"": "Lemma 3 alpha-delta calibration (likelihood)"},
        learner_cases=("calib",),
    ),
    Claim(
        name="lik_certificate",
        calibration=functools.partial(likelihood_calibration_families, "lik_certificate"),
        statement="Lemma 2 for a likelihood learner: a small |<zeta_hat>| certifies a small model error E||theta_hat - theta*||_1",
        statistic="exponent of E||theta_hat - theta*||_1 in n (upper grid)",
        check=check_lik_certificate,
        default=False,
        requires=_REQUIRES,
        kind="rate",
        labels={"": "Lemma 2 small |<zeta_hat>| => small model error (likelihood)"},
        learner_cases=("rate",),
        violation=_certificate_margin,
        violation_text="lower end of the error exponent's interval + LEMMA2_MIN_DECAY",
    ),
)
