"""The built-in claims of the paper, registered in report order.

Each is one :class:`~verify.claims.registry.Claim`: its statement, the statistic its check
reports, the check (in :mod:`verify.claims.lemmas` or :mod:`verify.claims.lemma4`), its figures
(:mod:`verify.figures`), its note in report.md, its labels, default cases and reading in
``check_learner``, its violation size in the counterexample search, and the capability tags it
needs (below).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping

import numpy as np

from verify.cases import Budget, Case
from verify.claims import lemma4, lemmas
from verify.claims.api import CalibrationFamily, CheckResult, LearnerReading
from verify.claims.experiments import EXPERIMENT_CLAIMS
from verify.claims.lemmas import LEMMA1_SLOPE_TOL, LEMMA2_MIN_DECAY, ConstantExtension, asymptotic_n_min
from verify.claims.likelihood import LIKELIHOOD_CLAIMS
from verify.claims.registry import Claim, add_claim
from verify.figures import lemmas as plots
from verify.reporting.numbers import format_number as _fmt
from verify.samplers import dirichlet_marginal
from zeta_theory import asymptotics
from zeta_theory.example_estimators import JackknifeEstimator
from zeta_theory.learners import DirichletLearner
from zeta_theory.progress import PaperEstimator, head_tail
from zeta_theory.reference import PredictOnlyDirichlet

__all__ = [
    "BUILTIN_CLAIMS",
    "CALIBRATION_BUDGET",
    "EQ11",
    "EQ12",
    "LEMMA1",
    "LEMMA2",
    "LEMMA3",
    "extend_constant",
    "lemma_calibration_cases",
]

#: The names of the built-in lemma claims, for the code that shows one claim's results (the
#: notebooks' tables and figures, :mod:`verify.reporting.figures`): spelled here, beside their
#: ``Claim``, and nowhere else.
LEMMA1, EQ11, EQ12, LEMMA2, LEMMA3 = "lemma1", "eq11", "eq12", "lemma2", "lemma3"


def _lemma1_note(c: dict) -> str:
    d = c["details"]
    const = d.get("constant", {})
    if const.get("status") == "applicable":
        note = (
            f" n^2<zeta_hat> at largest n = {_fmt(const.get('n2_mean_at_largest_n'))} vs kC1 = "
            f"{_fmt(const.get('kC1'))}; limit {_fmt(const.get('limit_estimate'))}; "
            f"pre-asymptotic ends at n = {const.get('pre_asymptotic_ends_at_n')}"
        )
    else:
        note = f" k*C1: not applicable ({_not_dirichlet(c)})"
    if d.get("sign_changes"):
        where = ", ".join(f"n={a}..{b}" for a, b in (s["between_n"] for s in d["sign_changes"]))
        note += f"; <zeta_hat> of the {_subject(c)} changes sign between {where} (progress_sign judges the sign)"
    return note


def _subject(c: dict) -> str:
    """What a check dict is about: ``"estimator"`` (a case with an estimator) or ``"learner"``."""
    return "estimator" if c.get("case", {}).get("estimator") is not None else "learner"


def _not_dirichlet(c: dict) -> str:
    if _subject(c) == "estimator":
        return "the estimator is not the paper's estimator with the Dirichlet learner"
    return "the learner is not the Dirichlet learner"


def _progress_sign_note(c: dict) -> str:
    d = c["details"]
    if "worst_n" not in d:
        return ""
    return f" smallest n^2<zeta_hat> lower bound at n = {d['worst_n']} of the {_subject(c)}"


def _eq12_note(c: dict) -> str:
    rows = c["details"]["curves"]["eq12"]
    shares = [r["share_var_above_bound"] for r in rows if isinstance(r.get("share_var_above_bound"), int | float)]
    return " max share Var>2nu(D): " + _fmt(max(shares, default=float("nan")), 3)


def _lemma3_note(c: dict) -> str:
    e12 = c["details"].get("eq12_margin", {})
    return f" eq12 margin: {e12.get('verdict')} ({_fmt(e12.get('statistic'), 3)})"


def _lemma4_sub_verdicts(c: dict) -> dict[str, str]:
    d = c["details"]
    return {
        "inherits R-MAX's growth": d["relative_to_R-MAX"]["verdict"],
        "premise known-implies-accurate": d["premise"]["verdict"],
    }


def _lemma4_figures(by_claim: Mapping[str, dict]) -> dict[str, bytes]:
    return lemma4.render_lemma4(by_claim["lemma4"])


#: the claims whose variance ratios share one figure (eq. 11's, eq. 12's; drawn by the second)
_VARIANCE_CLAIMS = (EQ11, EQ12)
#: Lemma 3's margins (the paper's first) and their legend labels in its calibration figure
_LEMMA3_MARGINS = {"paper": "paper margin", "eq12": "eq. 12 margin"}


# ------------------------------------------------------------------ check_learner's readings
def _ci_text(res: CheckResult) -> str:
    return f"{_fmt(res.statistic)} (CI [{_fmt(res.ci[0])}, {_fmt(res.ci[1])}])"


def _method(res: CheckResult) -> str:
    return str(res.details.get("method", "?"))


def _reason(res: CheckResult) -> str | None:
    r = res.details.get("reason")
    return r if isinstance(r, str) else None


def extend_constant(case: Case, n_max: int = 2**21) -> ConstantExtension | None:
    """For a Dirichlet case whose grid ends before the asymptotic regime of Lemma 1's constant:
    continue the grid geometrically with the exact binomial-marginal means (O(n S) per n) until
    ``<zeta_hat>`` is within 10% of its first-order prediction ``C1 (1/(n-k) - 1/n)`` at two
    consecutive points (:func:`~verify.claims.lemmas.decide_lemma1_constant` then compares
    ``n^2 <zeta_hat>`` with ``k C1``)."""
    p, a, k = np.asarray(case.p), case.prior_vector, case.k
    c1 = float(asymptotics.c1(p, a))  # the closed form under test, not a copy of it
    kc1 = k * c1
    if not (kc1 > 0 and math.isfinite(kc1)) or not (a > 0).all():
        return None
    n = case.n[-1]
    close = 0
    hist = []
    while n < n_max and close < 2:
        n *= 2
        mz = dirichlet_marginal(p, a, n, k).mean_zeta_hat
        if not math.isfinite(mz):
            return None
        pred = c1 * (1 / (n - k) - 1 / n)
        close = close + 1 if abs(mz / pred - 1) <= 0.10 else 0
        hist.append((n, n * n * mz))
    last = hist[-1]
    if close >= 2:
        return ConstantExtension(kc1, last[0], last[1], converged=True)
    # never near the prediction: if n^2 <zeta_hat> has levelled off inside the asymptotic regime (a
    # successor of tiny probability looks off the support below 5 / p_j), its limit is not k*C1
    levelled = (
        len(hist) >= 3
        and hist[-3][0] >= asymptotic_n_min(case)
        and max(abs(h[1] / last[1] - 1) for h in hist[-3:]) < 0.01
    )
    return ConstantExtension(kc1, last[0], last[1], converged=False, levelled=levelled)


def _lemma1_reading(res: CheckResult, part: str) -> LearnerReading:
    d = res.details
    if part == "rate":
        ns = d.get("asymptotic_range") or list(res.case.n)
        bound = -2 + LEMMA1_SLOPE_TOL
        text = f"exponent of |<zeta_hat>| in n = {_ci_text(res)} vs bound < {_fmt(bound)} (= -2 + {LEMMA1_SLOPE_TOL})"
        return LearnerReading(
            verdict=res.verdict,
            statistic=res.statistic,
            bound=bound,
            ci=res.ci,
            n=tuple(ns),
            text=text,
            reason=_reason(res),
        )
    const = d.get("constant", {})
    if const.get("status") != "applicable":
        why = const.get("reason", "k*C1 is the Dirichlet learner's closed form; this learner has none")
        return LearnerReading(
            verdict="inconclusive",
            statistic=math.nan,
            ci=(math.nan, math.nan),
            n=tuple(res.case.n),
            text=f"{why} (the rate part, {res.claim}_rate, still applies)",
            reason=why,
            not_applicable=why,
        )
    ext = extend_constant(res.case) if const.get("pre_asymptotic_ends_at_n") is None else None
    decision = lemmas.decide_lemma1_constant(const.get("consistent_with_kC1"), ext)
    if ext is not None:
        return LearnerReading(
            verdict=decision.verdict,
            statistic=ext.n2_mean,
            bound=const.get("kC1", math.nan),
            ci=(ext.n2_mean, ext.n2_mean),
            n=(ext.n,),
            text=(
                f"n^2 <zeta_hat> = {_fmt(ext.n2_mean)} at n={ext.n} (grid extended with the exact "
                f"binomial marginals) vs bound k*C1 = {_fmt(const.get('kC1'))} (within 5%)"
            ),
            reason=decision.reason,
            show_counterexample=False,
        )
    kc1 = const.get("kC1", math.nan)
    lim = const.get("limit_estimate", const.get("n2_mean_at_largest_n", math.nan))
    ci = tuple(const.get("limit_ci", (math.nan, math.nan)))
    text = (
        f"extrapolated lim n^2 <zeta_hat> = {_fmt(lim)} (CI [{_fmt(ci[0])}, {_fmt(ci[1])}]) vs bound "
        f"k*C1 = {_fmt(kc1)} (within its CI or 5%)"
    )
    return LearnerReading(
        verdict=decision.verdict,
        statistic=lim,
        bound=kc1,
        ci=(ci[0], ci[1]),
        n=tuple(res.case.n),
        text=text,
        reason=decision.reason,
        show_counterexample=False,
    )


def _progress_sign_reading(res: CheckResult, part: str) -> LearnerReading:
    n = res.details.get("worst_n")
    text = f"n^2 <zeta_hat> (smallest lower bound on the asymptotic range) = {_ci_text(res)} vs bound > 0"
    return LearnerReading(
        verdict=res.verdict,
        statistic=res.statistic,
        bound=0.0,
        ci=res.ci,
        n=(n,) if n is not None else tuple(res.case.n),
        text=text,
        reason=_reason(res),
    )


def _variance_reading(var: str, factor: str):
    def read(res: CheckResult, part: str) -> LearnerReading:
        d = res.details
        ns = [d["argmax_n"]] if "argmax_n" in d else list(res.case.n)
        text = f"max over n of Var {var} / ({factor}<nu>) = {_ci_text(res)} vs bound <= 1"
        return LearnerReading(
            verdict=res.verdict,
            statistic=res.statistic,
            bound=1.0,
            ci=res.ci,
            n=tuple(ns),
            text=text,
            reason=_reason(res),
        )

    return read


def _lemma2_reading(res: CheckResult, part: str) -> LearnerReading:
    ns = res.details.get("fit_range") or list(res.case.n)
    text = f"exponent of E||T_hat - T||_1 in n = {_ci_text(res)} vs bound < {_fmt(-LEMMA2_MIN_DECAY)}"
    return LearnerReading(
        verdict=res.verdict,
        statistic=res.statistic,
        bound=-LEMMA2_MIN_DECAY,
        ci=res.ci,
        n=tuple(ns),
        text=text,
        reason=_reason(res),
    )


def _lemma3_reading(res: CheckResult, part: str) -> LearnerReading:
    wn = res.details.get("worst_n_delta", [None, None])
    ns = [wn[0]] if wn[0] is not None else list(res.case.n)
    text = f"max over (n, delta) of false-known rate - delta = {_ci_text(res)} at delta={_fmt(wn[1])} vs bound <= 0"
    return LearnerReading(
        verdict=res.verdict, statistic=res.statistic, bound=0.0, ci=res.ci, n=tuple(ns), text=text, reason=_reason(res)
    )


# ------------------------------------------------------------------ the search's violation sizes
def _ratio_excess(result: CheckResult) -> float:
    return float(result.statistic) - 1.0


def _false_known_excess(result: CheckResult) -> float:
    return float(result.statistic)


def _lemma1_margin(result: CheckResult) -> float:
    return float(result.ci[0]) - (-2.0 + LEMMA1_SLOPE_TOL)


def _lemma2_margin(result: CheckResult) -> float:
    if result.verdict == "fails" and (result.counterexample or {}).get("mean_zeta_hat") == 0.0:
        return math.inf  # the certificate collapses (eps' = 0): no threshold certifies anything
    return float(result.ci[0]) + LEMMA2_MIN_DECAY


# ------------------------------------------------------------------ calibration families
#: The Monte-Carlo path of the lemma checks as the calibration runs it: enumeration off, so that
#: every number is Monte-Carlo, at the level of a run (false fails at most alpha per check).
CALIBRATION_BUDGET = Budget("calibration", mc_replicates=4000, max_enumeration=0, search_examples=0, alpha=0.01)
_EXACT = Budget("exact", mc_replicates=1, max_enumeration=10**9, search_examples=0, alpha=0.01)


class _TrainingLossDifference:
    """Saboteur estimator: the training-loss difference without leave-one-out, ``L(T_hat^{-k};
    D^{-k}) - L(T_hat; D)``, whose mean is negative (about ``-(S-1) k / (2 n^2)``)."""

    learner = DirichletLearner(1.0)

    def __repr__(self) -> str:
        return "TrainingLossDifference()"

    def _loss(self, c: np.ndarray) -> np.ndarray:
        probs = np.asarray(self.learner.predict(c), dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            return -(np.where(c > 0, c * np.log(probs), 0.0)).sum(-1) / c.sum(-1)

    def estimate(self, head, tail):
        h, t = head_tail(head, tail, self.learner)
        return self._loss(h) - self._loss(h + t), np.ones(h.shape[:-1])


class _SlowProgress:
    """Saboteur estimator: the paper's ``zeta_hat`` plus ``1 / n``, so that ``<zeta_hat>`` decays like
    ``n^-1``, not ``n^-2``."""

    inner = PaperEstimator()
    learner = inner.learner

    def __repr__(self) -> str:
        return "SlowProgress()"

    def estimate(self, head, tail):
        z, nu = self.inner.estimate(head, tail)
        n = np.asarray(head, dtype=np.float64).sum(-1) + np.asarray(tail, dtype=np.float64).sum(-1)
        return z + 1.0 / n, nu


class _BiasedMixture:
    """Saboteur learner: ``0.8 * Dirichlet(0.5) + 0.2 * q`` with a fixed wrong ``q = (0.95, 0.05)``.
    Its model error levels off at ``0.2 ||q - p||_1`` (0.18 for ``p = (0.5, 0.5)``) while its
    ``|<zeta_hat>|`` vanishes: Lemma 2's certificate fails."""

    weight = 0.2
    wrong = (0.95, 0.05)
    inner = DirichletLearner(0.5)

    def __repr__(self) -> str:
        return "BiasedMixture()"

    def predict(self, counts):
        probs = np.asarray(self.inner.predict(counts), dtype=np.float64)
        return (1.0 - self.weight) * probs + self.weight * np.asarray(self.wrong)


def lemma_calibration_cases() -> dict[str, list[tuple[str, Case, str]]]:
    """The synthetic cases of the lemma claims' calibration families: claim -> ``(family name, case,
    effect name)``. The truth of each is its exact verdict (enumeration); the family decides it on
    the Monte-Carlo path (:data:`CALIBRATION_BUDGET`). The null cases are those of
    ``benchmarks/false_fail.py`` (the measured false-fail table), with the boundary of eq. 11."""
    rates = Case("rates", p=(0.5, 0.5), prior=0.5, k=1, n=(10, 20, 40, 80, 160), learner=PredictOnlyDirichlet(1.0))
    near = Case("near-eq11", p=(0.8, 0.2), prior=0.5, k=1, n=(4, 5, 6))
    three = Case("three", p=(0.5, 0.3, 0.2), prior=1.0, k=2, n=(6, 10, 20))
    slope = "fitted exponent + 1.75"
    ratio = "ratio - 1"
    excess = "false-known rate - delta"
    return {
        "lemma1": [
            ("Dirichlet seen through predict (holds)", rates, slope),
            (
                "paper's zeta_hat + 1/n (fails)",
                Case("slow", p=(0.5, 0.5), k=1, n=rates.n, estimator=_SlowProgress()),
                slope,
            ),
        ],
        "progress_sign": [
            ("Dirichlet seen through predict (holds)", rates, "smallest n^2 <zeta_hat>"),
            (
                "training-loss difference (fails)",
                Case("training-loss", p=(0.8, 0.2), k=1, n=(32, 64, 128, 256), estimator=_TrainingLossDifference()),
                "smallest n^2 <zeta_hat>",
            ),
        ],
        "eq11": [
            (
                "boundary, Var CV / <nu> = 0.9974 (holds)",
                Case("boundary-eq11", p=(0.95, 0.05), prior=0.48, k=1, n=(4,)),
                ratio,
            ),
            ("p = (0.8, 0.2), a = 0.5 (holds)", near, ratio),
            (
                "p = (0.9, 0.1), a = 0.2, n = 3, 4 (fails)",
                Case("eq11-fails", p=(0.9, 0.1), prior=0.2, k=1, n=(3, 4)),
                ratio,
            ),
        ],
        "eq12": [
            ("p = (0.8, 0.2), a = 0.5 (holds)", near, ratio),
            (
                "jackknife nu, k = 1 (fails)",
                Case("jackknife", p=(0.8, 0.2), k=1, n=(8, 16), estimator=JackknifeEstimator()),
                ratio,
            ),
        ],
        "lemma2": [
            ("Dirichlet seen through predict (holds)", rates, "error exponent + 0.1"),
            (
                "0.8 Dirichlet + 0.2 fixed wrong q, n = 10..640 (fails)",
                Case("biased-mixture", p=(0.5, 0.5), k=1, n=(10, 20, 40, 80, 160, 320, 640), learner=_BiasedMixture()),
                "error exponent + 0.1",
            ),
        ],
        "lemma3": [
            ("three successors, k = 2 (holds)", three, excess),
            ("a = 0.05, n = 3..6 (fails)", Case("lemma3-fails", p=(0.5, 0.5), prior=0.05, k=1, n=(3, 4, 6)), excess),
        ],
    }


def _effect(claim: str, res: CheckResult) -> float:
    """The exact statistic's signed distance from the claim's boundary (> 0: violated)."""
    if claim == "lemma1":
        return float(res.statistic) - (-2 + LEMMA1_SLOPE_TOL)
    if claim == "lemma2":
        return float(res.statistic) + LEMMA2_MIN_DECAY
    if claim == "progress_sign":
        return -float(res.statistic)
    if claim == "lemma3":
        return float(res.statistic)
    return float(res.statistic) - 1.0


def _simulator(check, case: Case):
    def simulate(rng) -> str:
        return check(case, budget=CALIBRATION_BUDGET, rng=rng).verdict

    return simulate


def _lemma_families(claim: str, check):
    """The families of a lemma claim (:func:`lemma_calibration_cases`), truth and effect from the
    exact verdict."""

    def families() -> list[CalibrationFamily]:
        out = []
        for name, case, effect_name in lemma_calibration_cases()[claim]:
            exact = check(case, budget=_EXACT, rng=0)
            if exact.verdict not in ("holds", "fails"):
                raise ValueError(f"calibration case {case.name!r} of {claim!r}: exact verdict {exact.verdict!r}")
            out.append(
                CalibrationFamily(
                    name=name,
                    claim=claim,
                    truth=exact.verdict,
                    nominal=CALIBRATION_BUDGET.alpha,
                    simulate=_simulator(check, case),
                    effect=_effect(claim, exact) if exact.verdict == "fails" else None,
                    effect_name=effect_name,
                )
            )
        return out

    return families


# Every violation size is the margin of the check's own verdict rule on exact data, so that its
# value is > 0 exactly when the check fails (Claim.violation_size enforces that for the others).
BUILTIN_CLAIMS = (
    Claim(
        name="lemma1",
        statement="Lemma 1: the expected learning progress <zeta_hat> of the Dirichlet learner decays as O(1/n^2)",
        statistic="fitted exponent of |<zeta_hat>| in n",
        check=lemmas.check_lemma1,
        calibration=_lemma_families("lemma1", lemmas.check_lemma1),
        kind="rate",
        searchable=True,
        figures=functools.partial(plots.lemma1_figures, claim=LEMMA1),
        report_note=_lemma1_note,
        learner_parts=("rate", "constant"),
        labels={"rate": "Lemma 1 <zeta_hat> = O(1/n^2)", "constant": "Lemma 1 constant n^2 <zeta_hat> -> k*C1"},
        learner_cases=("rate",),
        read_part=_lemma1_reading,
        violation=_lemma1_margin,
        violation_text=(
            "lower end of the exponent's interval - (-2 + LEMMA1_SLOPE_TOL): how much slower than n^-1.75 "
            "|<zeta_hat>| decays at the least"
        ),
    ),
    Claim(
        name="progress_sign",
        statement="the mean progress <zeta_hat> is positive where the model still learns (the asymptotic range)",
        statistic="n^2 <zeta_hat> at the point of the asymptotic range with the smallest lower bound",
        check=lemmas.check_progress_sign,
        calibration=_lemma_families("progress_sign", lemmas.check_progress_sign),
        kind="rate",
        report_note=_progress_sign_note,
        labels={"": "mean progress n^2 <zeta_hat> > 0"},
        learner_cases=("rate",),
        read_part=_progress_sign_reading,
    ),
    Claim(
        name="eq11",
        statement="eq. 11: the variance of the cross-validation loss is at most <nu>",
        statistic="max over n of Var CV / <nu>",
        check=lemmas.check_eq11,
        calibration=_lemma_families("eq11", lemmas.check_eq11),
        kind="bound",
        searchable=True,
        figures=functools.partial(plots.eq11_figures, claims=_VARIANCE_CLAIMS),
        requires=frozenset({"has_loss"}),
        labels={"": "eq. 11 Var CV <= <nu>"},
        learner_cases=("rate",),
        read_part=_variance_reading("CV", ""),
        violation=_ratio_excess,
        violation_text="max over n of Var CV / <nu>, minus 1",
        expected_failures={
            "uniform3-a1-k2": (
                "eq. 11 (Var CV <= <nu>) fails at the smallest n, n = k + 1 = 3: the datasets whose "
                "leave-one-out losses are all equal (counts (1, 1, 1) and (3, 0, 0)) have nu(D) = 0, and "
                "Var CV / <nu> = 1.28 (smallest failing n = 3)"
            ),
            "neardeg2-a0.5-k2": (
                "eq. 11 (Var CV <= <nu>) is not exact at small n: at the nearly degenerate p=(0.95, 0.05) "
                "with the small prior a=0.5 the ratio Var CV / <nu> exceeds 1 at n = k + 1 = 3 (2.46: the "
                "datasets (3, 0) and (0, 3) have nu(D) = 0; smallest failing n = 3) and at n=4 (1.011)"
            ),
            "binary-a0.05-k1": (
                "eq. 11 (Var CV <= <nu>) fails at the smallest n, n = k + 1 = 2: nu(D) = 0 for every dataset "
                "of two samples, so <nu> = 0 < Var CV (ratio inf; smallest failing n = 2)"
            ),
        },
    ),
    Claim(
        name="eq12",
        statement="eq. 12: the variance of zeta_hat is at most 2 <nu>",
        statistic="max over n of Var zeta_hat / (2 <nu>)",
        check=lemmas.check_eq12,
        calibration=_lemma_families("eq12", lemmas.check_eq12),
        kind="bound",
        searchable=True,
        figures=functools.partial(plots.variance_figures, claims=_VARIANCE_CLAIMS),
        report_note=_eq12_note,
        labels={"": "eq. 12 Var zeta_hat <= 2 <nu>"},
        learner_cases=("rate",),
        read_part=_variance_reading("zeta_hat", "2 "),
        violation=_ratio_excess,
        violation_text="max over n of Var zeta_hat / (2 <nu>), minus 1",
        expected_failures={
            "neardeg2-a0.5-k2": (
                "eq. 12 (Var zeta_hat <= 2 <nu>) fails at the smallest n, n = k + 1 = 3: at the nearly "
                "degenerate p=(0.95, 0.05) with the small prior a=0.5 the datasets (3, 0) and (0, 3) have "
                "nu(D) = 0, and Var zeta_hat / (2 <nu>) = 1.23 (smallest failing n = 3)"
            ),
            "binary-a0.05-k1": (
                "eq. 12 (Var zeta_hat <= 2 <nu>) fails at the smallest n, n = k + 1 = 2: nu(D) = 0 for every "
                "dataset of two samples, so <nu> = 0 < Var zeta_hat (ratio inf; smallest failing n = 2)"
            ),
        },
    ),
    Claim(
        name="lemma2",
        statement="Lemma 2: a small |<zeta_hat>| certifies a small model error E||T_hat - T||_1",
        statistic="exponent of E||T_hat - T||_1 in n (upper grid)",
        check=lemmas.check_lemma2,
        calibration=_lemma_families("lemma2", lemmas.check_lemma2),
        kind="rate",
        searchable=True,
        figures=functools.partial(plots.certificate_figures, claim=LEMMA2),
        requires=frozenset({"has_learner"}),
        labels={"": "Lemma 2 small |<zeta_hat>| => small model error"},
        learner_cases=("rate",),
        read_part=_lemma2_reading,
        violation=_lemma2_margin,
        violation_text=(
            "lower end of the error exponent's interval + LEMMA2_MIN_DECAY (inf when <zeta_hat> = 0 with a "
            "positive error)"
        ),
    ),
    Claim(
        name="lemma3",
        statement="Lemma 3: with alpha = Phi^-1(1 - delta), zeta_hat + alpha sqrt(nu) < 0 (known) wrongly with probability at most delta",
        statistic="max over (n, delta) of false-known rate - delta (paper margin)",
        check=lemmas.check_lemma3,
        calibration=_lemma_families("lemma3", lemmas.check_lemma3),
        kind="bound",
        searchable=True,
        figures=functools.partial(plots.calibration_figures, claim=LEMMA3, margins=_LEMMA3_MARGINS),
        report_note=_lemma3_note,
        labels={"": "Lemma 3 alpha-delta calibration"},
        learner_cases=("calib",),
        read_part=_lemma3_reading,
        violation=_false_known_excess,
        violation_text="max over (n, delta) of the false-known rate minus delta (paper margin)",
        expected_failures={
            "skewed3-a1-k5": (
                "Lemma 3 fails at the smallest n, n = k + 1 = 6: datasets whose leave-one-out losses are all "
                "equal have nu(D) = 0, so the margin alpha sqrt(nu) vanishes and the false-known rate, 0.0619 "
                "at every delta, exceeds delta = 0.05 (smallest failing n = 6)"
            ),
            "sparse4-a0.1-k3": (
                "Lemma 3 rests on the asymptotic normality of zeta_hat, which fails at small n with the "
                "small prior a=0.1 on a sparse p (two of four successors never seen): the false-known rate "
                "exceeds delta (smallest failing n = k + 1 = 4)"
            ),
            "binary-a0.05-k1": (
                "Lemma 3 rests on the asymptotic normality of zeta_hat, which fails at small n with the "
                "very small prior a=0.05 (zeta_hat takes few, far-apart values): the false-known rate "
                "exceeds delta (smallest failing n = k + 1 = 2, and every n of the grid)"
            ),
        },
    ),
    Claim(
        name="lemma4",
        statement="Lemma 4: zeta-R-MAX is PAC-MDP: its sample complexity grows polynomially in |S| and |A|",
        statistic="AIC(exponential) - AIC(power law) of zeta-R-MAX's sample complexity against |S| on random MDPs (WLS; positive: polynomial)",
        check=lemma4.check_lemma4,
        level="run",
        default=False,
        figures=_lemma4_figures,
        report_note=lemma4.report_note,
        sub_verdicts=_lemma4_sub_verdicts,
        run_in_runner=lemma4.run_in_runner,
        calibration=lemma4.lemma4_calibration_families,
    ),
)

for _claim in BUILTIN_CLAIMS + LIKELIHOOD_CLAIMS + EXPERIMENT_CLAIMS:
    add_claim(_claim)
