"""Checks: verdicts follow exact computations, Monte-Carlo verdicts follow the truth within their
uncertainty, saboteur learners are caught, and the result record is complete."""

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as sps

import zeta_theory as zt
from verify.cases import Budget, Case
from verify.claims.lemmas import (
    CheckResult,
    apply_holm,
    check_eq11,
    check_eq12,
    check_lemma1,
    check_lemma2,
    check_lemma3,
    run_checks,
)
from verify.claims.registry import claim_names, get_claim
from verify.running.store import to_jsonable
from verify.strategies import priors, probability_vectors, sizes

EXACT = Budget("exact-test", mc_replicates=10, max_enumeration=10**9, search_examples=0)
MC = Budget("mc-test", mc_replicates=40_000, max_enumeration=0, search_examples=0)


import itertools

from zeta_theory.reference import PredictOnlyDirichlet as PlainDirichlet


class UniformLearner:
    """Saboteur: ignores the data."""

    def predict(self, counts):
        c = np.asarray(counts, float)
        return np.full(c.shape, 1.0 / c.shape[-1])


class GrowingPriorLearner:
    """Saboteur: pseudo-count growing like n^0.8, so the CV excess is ~n^-0.4 and <zeta_hat> ~ n^-1.4."""

    def predict(self, counts):
        c = np.asarray(counts, float)
        n = c.sum(-1, keepdims=True)
        b = np.maximum(n, 1.0) ** 0.8
        return (c + b) / (n + c.shape[-1] * b)


# ------------------------------------------------------------------ exact verdicts vs the core
@settings(max_examples=30, deadline=None)
@given(
    p=probability_vectors(min_size=2, max_size=3),
    snk=sizes(max_successors=3, min_n=2, max_n=12, max_k=4),
    prior=priors(allow_zero=False, max_value=3.0),
)
def test_exact_variance_verdicts_equal_the_core_exact_comparison(p, snk, prior):
    _, n, k = snk
    case = Case("h", p=tuple(p), prior=float(prior), k=k, n=(n,))
    m = zt.moments(case.p, n, k, case.get_learner())
    r11 = check_eq11(case, budget=EXACT, rng=0)
    r12 = check_eq12(case, budget=EXACT, rng=0)
    tol = 1e-9

    def expect(var, bound):
        if bound <= 0:
            return "holds" if var <= 1e-12 else "fails"
        return "fails" if var / bound > 1 + tol else "holds"

    assert r11.verdict == expect(m.var_cv, m.mean_nu)
    assert r12.verdict == expect(m.var_zeta_hat, 2 * m.mean_nu)
    if m.mean_nu > 0:
        assert r12.statistic == pytest.approx(m.var_zeta_hat / (2 * m.mean_nu), rel=1e-8, abs=1e-12)
        assert r11.statistic == pytest.approx(m.var_cv / m.mean_nu, rel=1e-8, abs=1e-12)


def _brute_false_known(p, prior, n, k, delta, factor):
    """Independent FK* from the core's own enumeration helpers and estimators."""
    p = np.asarray(p)
    supp = np.flatnonzero(p > 0)
    L = zt.DirichletLearner(prior)
    H = zt.exact.compositions(n - k, len(supp))
    T = zt.exact.compositions(k, len(supp))
    wh = zt.exact.multinomial_pmf(H, p[supp])
    wt = zt.exact.multinomial_pmf(T, p[supp])
    S = len(p)
    Hf = np.zeros((len(H), S))
    Hf[:, supp] = H
    Tf = np.zeros((len(T), S))
    Tf[:, supp] = T
    h = np.repeat(Hf, len(T), 0)
    t = np.tile(Tf, (len(H), 1))
    w = np.outer(wh, wt).ravel()
    z = zt.zeta_hat(h, t, L)
    nu = zt.cv_variance(h + t, L)
    mz = zt.moments(p, n, k, L).mean_zeta_hat
    alpha = sps.norm.isf(delta)
    ev = np.abs(z) + alpha * np.sqrt(factor * nu) < abs(mz) * (1 - 1e-9)
    return float(w[ev].sum())


@pytest.mark.parametrize(
    "p,prior,k,n",
    [
        ((0.5, 0.5), 0.05, 1, 6),
        ((0.6, 0.4, 0.0, 0.0), 0.1, 3, 6),
        ((0.7, 0.2, 0.1), 1.0, 2, 8),
        ((0.9, 0.1), 0.5, 2, 10),
    ],
)
def test_lemma3_exact_rate_equals_brute_force(p, prior, k, n):
    case = Case("l3", p=p, prior=prior, k=k, n=(n,), deltas=(0.05, 0.2))
    r = check_lemma3(case, budget=EXACT, rng=0)
    rows = r.details["curves"]["lemma3"]
    for row in rows:
        fac = 1.0 if row["margin"] == "paper" else 2.0
        assert row["false_known_rate"] == pytest.approx(
            _brute_false_known(p, prior, n, k, row["delta"], fac), abs=1e-12
        )
    for margin, res in (("paper", r), ("eq12", r.details["eq12_margin"])):
        worst = max(row["false_known_rate"] - row["delta"] for row in rows if row["margin"] == margin)
        verdict, statistic = (r.verdict, r.statistic) if margin == "paper" else (res["verdict"], res["statistic"])
        assert statistic == pytest.approx(worst, abs=1e-12), margin
        assert verdict == ("fails" if worst > 1e-12 else "holds"), margin


def test_lemma3_known_failure_and_success():
    fail = check_lemma3(Case("f", p=(0.5, 0.5), prior=0.05, k=1, n=(3, 4, 6)), budget=EXACT, rng=0)
    assert fail.verdict == "fails" and fail.p_fail == 0.0
    # the counterexample: the first (n, delta) whose exact false-known rate exceeds delta
    ce = fail.counterexample
    assert (ce["n"], ce["delta"], ce["margin"], ce["p"], ce["prior"], ce["k"]) == (
        3,
        0.05,
        "paper",
        [0.5, 0.5],
        0.05,
        1,
    )
    assert ce["false_known_rate"] == pytest.approx(_brute_false_known((0.5, 0.5), 0.05, 3, 1, 0.05, 1.0), abs=1e-12)
    assert ce["false_known_rate"] == pytest.approx(0.25)
    # the statistic: the largest excess, at n = 6
    assert fail.statistic == pytest.approx(_brute_false_known((0.5, 0.5), 0.05, 6, 1, 0.05, 1.0) - 0.05, abs=1e-12)
    ok = check_lemma3(Case("o", p=(0.5, 0.3, 0.2), prior=1.0, k=2, n=(20, 30)), budget=EXACT, rng=0)
    assert ok.verdict == "holds" and ok.statistic < 0


# --------------------------------------------------------------------------------- lemma 1 / 2
def test_lemma1_dirichlet_holds_and_constant_matches_kC1():
    case = Case("d", p=(0.4, 0.3, 0.2, 0.1), prior=1.0, k=10, n=(50, 100, 200, 400, 800, 1600))
    r = check_lemma1(case, budget=EXACT, rng=0)
    assert r.verdict == "holds" and -2.1 < r.statistic < -1.9
    const = r.details["constant"]
    assert const["kC1"] == pytest.approx(zt.zeta_hat_limit(case.p, case.k, 1.0))
    assert const["consistent_with_kC1"] is True
    assert abs(const["ratio_to_kC1_at_largest_n"] - 1) < 0.02


def test_lemma1_growing_prior_saboteur_fails():
    case = Case("s", p=(0.7, 0.3), prior=1.0, k=2, n=(20, 40, 80, 160, 320, 640), learner=GrowingPriorLearner())
    r = check_lemma1(case, budget=EXACT, rng=0)
    assert r.verdict == "fails", r.details
    # the fitted exponent is that of the saboteur's <zeta_hat> ~ n^-1.4, well above the fail rule's -1.75
    assert r.statistic > -1.75 and r.ci[0] < -1.4 < r.ci[1]
    assert r.details["constant"]["status"] == "not applicable"
    assert r.counterexample["fitted_exponent"] == r.statistic
    assert (r.counterexample["case"], r.counterexample["n"]) == ("s", [20, 40, 80, 160, 320, 640])


def test_lemma2_uniform_saboteur_fails_and_dirichlet_holds():
    bad = check_lemma2(Case("u", p=(0.7, 0.2, 0.1), k=1, n=(5, 10, 20), learner=UniformLearner()), budget=EXACT, rng=0)
    assert bad.verdict == "fails"
    # the uniform prediction's L1 error is ||p - 1/3||_1 = 11/15 at every n, while <zeta_hat> = 0
    assert bad.counterexample["n"] == 5 and bad.counterexample["mean_zeta_hat"] == 0.0
    assert bad.counterexample["mean_l1_error"] == pytest.approx(11 / 15, rel=1e-12)
    assert [c["mean_l1_error"] for c in bad.details["curves"]["lemma2"]] == pytest.approx([11 / 15] * 3, rel=1e-12)
    good = check_lemma2(Case("g", p=(0.7, 0.2, 0.1), prior=1.0, k=2, n=(10, 20, 40, 80, 160, 320)), budget=EXACT, rng=0)
    assert good.verdict == "holds" and -0.7 < good.statistic < -0.3
    cert = good.details["curves"]["lemma2_certificate"]
    assert cert and all(c["eps_prime"] > 0 for c in cert)
    # eps'(eps) is non-decreasing in eps
    eps_p = [c["eps_prime"] for c in cert]
    assert all(b >= a for a, b in itertools.pairwise(eps_p))


def test_generic_learner_runs_every_check_with_generic_loo():
    case = Case("g", p=(0.6, 0.4), prior=1.0, k=1, n=(4, 8, 16, 32), learner=PlainDirichlet(1.0))
    ref = Case("g", p=(0.6, 0.4), prior=1.0, k=1, n=(4, 8, 16, 32))
    res = run_checks(case, budget=EXACT, rng=0)
    ref_res = run_checks(ref, budget=EXACT, rng=0)
    for a, b in zip(res, ref_res):
        assert a.claim == b.claim
        assert a.verdict == b.verdict, a.claim
        if a.claim == "progress_sign":
            # the statistic is the worst point of the asymptotic range, which starts later for the
            # Dirichlet learner (n >= 10 A): compare the curves, n by n
            for ra, rb in zip(a.details["curves"]["progress_sign"], b.details["curves"]["progress_sign"]):
                assert ra["n"] == rb["n"] and ra["n2_mean"] == pytest.approx(rb["n2_mean"], rel=1e-6, abs=1e-9)
        elif math.isfinite(b.statistic):
            assert a.statistic == pytest.approx(b.statistic, rel=1e-6, abs=1e-9)
    assert res[0].details["constant"]["status"] == "not applicable"


# ------------------------------------------------------------------------------ Monte-Carlo
def test_mc_detects_a_real_eq11_violation_and_confirms_a_holding_bound():
    bad = check_eq11(Case("b", p=(0.9, 0.1), prior=1.0, k=1, n=(3, 4, 8)), budget=MC, rng=1)
    assert bad.details["method"] == "mc"
    assert bad.verdict == "fails" and bad.counterexample["n"] == 3
    assert bad.p_fail < 1e-6
    case = Case("g", p=(0.5, 0.5), prior=0.1, k=1, n=(5, 8, 12))
    good = check_eq12(case, budget=MC, rng=1)
    assert good.verdict == "holds"
    exact = check_eq12(case, budget="quick", rng=1)  # small n: exact enumeration
    assert exact.details["method"] == "exact"
    lo, hi = good.ci
    assert lo <= exact.statistic <= hi  # the Monte-Carlo interval covers the truth


def test_mc_near_the_bound_is_inconclusive_not_a_verdict():
    # exact ratio 1.011 at n=4: 2000 replicates cannot resolve a 1% violation
    small = dataclasses.replace(MC, mc_replicates=2000)
    r = check_eq11(Case("n", p=(0.95, 0.05), prior=0.5, k=1, n=(4,)), budget=small, rng=0)
    assert r.verdict == "inconclusive"
    exact = check_eq11(Case("n", p=(0.95, 0.05), prior=0.5, k=1, n=(4,)), budget=EXACT, rng=0)
    assert exact.verdict == "fails" and exact.statistic == pytest.approx(1.011, abs=1e-3)


def test_mc_lemma3_with_generic_learner():
    case = Case("m", p=(0.5, 0.5), prior=0.05, k=1, n=(3, 4), learner=PlainDirichlet(0.05))
    r = check_lemma3(case, budget=MC, rng=2)
    assert r.details["method"] == "mc"
    assert r.verdict == "fails"
    rows = r.details["curves"]["lemma3"]
    assert all(0 <= row["ci_low"] <= row["false_known_rate"] <= row["ci_high"] <= 1 for row in rows)


def test_holm_demotes_weak_monte_carlo_fails_only():
    case = Case("x", p=(0.5, 0.5), k=1, n=(3,))
    weak = CheckResult(
        claim="eq11",
        case=case,
        verdict="fails",
        statistic=1.1,
        ci=(1.0, 1.2),
        details={},
        counterexample={"n": 3},
        p_fail=0.004,
    )
    exact = CheckResult(
        claim="eq12",
        case=case,
        verdict="fails",
        statistic=2.0,
        ci=(2.0, 2.0),
        details={},
        counterexample={"n": 3},
        p_fail=0.0,
    )
    ok = [
        CheckResult(
            claim="lemma1",
            case=case,
            verdict="holds",
            statistic=-2.0,
            ci=(-2.1, -1.9),
            details={},
            counterexample=None,
            p_fail=1.0,
        )
        for _ in range(8)
    ]
    out = apply_holm([weak, exact, *ok], alpha=0.01)
    assert out[0].verdict == "inconclusive" and "Holm" in out[0].details["reason"]
    assert out[0].details["verdict_before_holm"] == "fails" and out[0].counterexample is None
    assert out[1].verdict == "fails" and out[1].counterexample == {"n": 3}
    assert all(o.verdict == "holds" for o in out[2:])


# ------------------------------------------------------------------------------ the record
def test_check_results_are_frozen_complete_and_jsonable():
    case = Case("r", p=(0.6, 0.4), prior=1.0, k=1, n=(4, 8, 16))
    # exact enumeration: eq. 11/12 hold with the core's ratios; every false-known rate is 0 (statistic
    # -min(delta)); the grid is below the asymptotic regime (n >= 5 / min p = 12.5 and 10 x prior 2 = 20)
    # of lemmas 1 and 2
    want = {
        "lemma1": "inconclusive",
        "progress_sign": "inconclusive",
        "eq11": "holds",
        "eq12": "holds",
        "lemma2": "inconclusive",
        "lemma3": "holds",
    }
    ms = [zt.moments(case.p, n, case.k, case.get_learner()) for n in case.n]
    stats = {
        "eq11": max(m.var_cv / m.mean_nu for m in ms),
        "eq12": max(m.var_zeta_hat / (2 * m.mean_nu) for m in ms),
        "lemma3": -0.05,
    }
    for claim in claim_names(level="case", default=True):  # the count claims (not the likelihood ones)
        r = get_claim(claim).check(case, budget="quick", rng=0)
        assert r.claim == claim and r.case is case
        assert r.verdict == want[claim], (claim, r.details.get("reason"))
        assert isinstance(r.ci, tuple) and len(r.ci) == 2
        if claim in stats:
            assert r.details["method"] == "exact" and r.ci == (r.statistic, r.statistic)
            assert r.statistic == pytest.approx(stats[claim], rel=1e-9), claim
        else:
            assert "asymptotic regime" in r.details["reason"] and r.counterexample is None
        assert "method" in r.details and "curves" in r.details
        with pytest.raises(dataclasses.FrozenInstanceError):
            r.verdict = "holds"
        json.dumps(to_jsonable(r.to_dict()), allow_nan=False)


def test_checks_are_deterministic_given_rng():
    case = Case("det", p=(0.5, 0.3, 0.2), prior=1.0, k=2, n=(30, 60))
    a = run_checks(case, budget=MC, rng=5)
    b = run_checks(case, budget=MC, rng=5)
    assert [to_jsonable(x.to_dict()) for x in a] == [to_jsonable(x.to_dict()) for x in b]


def test_infinite_moments_are_inconclusive_not_nan_verdicts():
    ml = Case("ml", p=(0.5, 0.5), prior=0.0, k=1, n=(3, 4, 5))
    r = check_eq12(ml, budget=EXACT, rng=0)
    assert r.verdict == "inconclusive"
    r1 = check_lemma1(ml, budget=EXACT, rng=0)
    assert r1.verdict == "inconclusive"


def test_bad_case_arguments_raise_named_errors():
    with pytest.raises(ValueError, match="p="):
        Case("b", p=(0.5, 0.6), k=1, n=(3,))
    with pytest.raises(ValueError, match="k=3"):
        Case("b", p=(0.5, 0.5), k=3, n=(3, 5))
    with pytest.raises(ValueError, match="unknown claim"):
        Case("b", p=(0.5, 0.5), k=1, n=(3,), claims=("lemma9",))
    with pytest.raises(TypeError, match="learner"):
        Case("b", p=(0.5, 0.5), k=1, n=(3,), learner=object())
    with pytest.raises(TypeError):
        check_eq11("not a case", budget="quick", rng=0)


@settings(max_examples=15, deadline=None)  # statsmodels' Holm runs gc.collect() per call: slow here
@given(
    st.lists(st.one_of(st.floats(0, 1), st.sampled_from([0.0, 1.0, 0.001, 0.01])), min_size=1, max_size=30),
    st.sampled_from([0.01, 0.05, 0.2]),
)
def test_holm_equals_statsmodels(pvals, alpha):
    from verify.stats import holm

    r1, a1 = holm(pvals, alpha)
    r2, a2 = holm(pvals, alpha, statsmodels=True)
    np.testing.assert_array_equal(r1, r2)
    np.testing.assert_allclose(a1, a2, rtol=1e-12, atol=1e-15)


def test_mc_lemma1_with_control_variate_holds_for_a_correct_learner_and_catches_a_saboteur():
    good = Case("cv", p=(0.6, 0.4), prior=1.0, k=2, n=(15, 30, 60, 120, 240), learner=PlainDirichlet(0.4))
    r = check_lemma1(good, budget=MC, rng=0)
    assert r.details["method"] == "mc" and r.verdict == "holds"
    assert r.ci[0] > -2.3 and r.ci[1] < -1.75  # near the predicted -2, clear of the fail rule
    bad = Case("s", p=(0.7, 0.3), prior=1.0, k=2, n=(20, 40, 80, 160, 320, 640), learner=GrowingPriorLearner())
    rb = check_lemma1(bad, budget=MC, rng=0)
    assert rb.details["method"] == "mc" and rb.verdict == "fails" and rb.statistic > -1.75


def test_control_variate_mean_is_unbiased_and_tighter():
    from verify.samplers import control_variate_mean, exact_sample, mc_sample

    case = Case("cvm", p=(0.5, 0.3, 0.2), prior=1.0, k=2, n=(10,), learner=PlainDirichlet(0.3))
    ex = exact_sample(case, 10)
    truth = float((ex.w * ex.zeta_hat).sum())
    from verify.samplers import dirichlet_marginal
    from verify.stats import mean

    ref_mean = dirichlet_marginal(case.p, case.prior_vector, 10, 2).mean_zeta_hat
    zs = []
    for seed in range(20):
        s = mc_sample(case, 10, 5000, np.random.default_rng(seed))
        est = control_variate_mean(s.zeta_hat, s.zeta_ref, ref_mean)
        assert est.se < mean(s.zeta_hat, None).se
        zs.append((est.value - truth) / est.se)
    assert abs(np.mean(zs)) < 0.8 and 0.5 < np.std(zs) < 1.6


MC_VS_EXACT = [
    Case("e1", p=(0.9, 0.1), prior=1.0, k=1, n=(3, 4, 8)),
    Case("e2", p=(0.5, 0.5), prior=0.05, k=1, n=(3, 4, 6)),
    Case("e3", p=(0.6, 0.4, 0.0, 0.0), prior=0.1, k=3, n=(6, 10)),
    Case("e4", p=(0.5, 0.3, 0.2), prior=1.0, k=2, n=(6, 10, 20)),
    Case("e5", p=(0.95, 0.05), prior=0.5, k=2, n=(4, 8, 16)),
    Case("e6", p=(0.7, 0.3), prior=2.0, k=3, n=(5, 9, 17)),
]


@pytest.mark.parametrize("case", MC_VS_EXACT, ids=lambda c: c.name)
def test_monte_carlo_never_contradicts_the_exact_verdict(case):
    """MC may be inconclusive, but never says holds where exact says fails, or the reverse."""
    claims = ("eq11", "eq12", "lemma3")
    exact = {r.claim: r.verdict for r in run_checks(case, claims=claims, budget=EXACT, rng=0)}
    small = dataclasses.replace(MC, mc_replicates=20_000)
    agree = 0
    for seed in range(3):
        for r in run_checks(case, claims=claims, budget=small, rng=seed):
            assert r.details["method"] == "mc"
            assert r.verdict in (exact[r.claim], "inconclusive"), (r.claim, r.verdict, exact[r.claim], r.statistic)
            agree += r.verdict == exact[r.claim]
    # and it is mostly decisive: at least 6 of the 9 verdicts are the exact one (a Monte-Carlo check
    # that always answered "inconclusive" would never contradict anything)
    assert agree >= 6


@settings(max_examples=40, deadline=None)
@given(
    p=probability_vectors(min_size=1, max_size=4),
    snk=sizes(max_successors=4, min_n=2, max_n=30, max_k=5),
    prior=priors(allow_zero=True, max_value=3.0),
    mult=st.sampled_from([2, 3]),
)
def test_every_check_runs_on_arbitrary_cases(p, snk, prior, mult):
    """No crash, a valid verdict and strict JSON on any case, exact or Monte-Carlo."""
    _, n, k = snk
    case = Case("fuzz", p=tuple(p), prior=float(prior), k=k, n=(n, n * mult, n * mult * mult))
    budget = Budget("fuzz", mc_replicates=500, max_enumeration=3000, search_examples=0)
    res = run_checks(case, budget=budget, rng=0)
    assert [r.claim for r in res] == list(claim_names(level="case", default=True))
    for r in res:
        assert (r.verdict == "fails") == (r.counterexample is not None)
        lo, hi = r.ci
        if math.isfinite(lo) and math.isfinite(hi):
            assert lo <= hi and (not math.isfinite(r.statistic) or lo - 1e-12 <= r.statistic <= hi + 1e-12), (
                r.claim,
                r.ci,
            )
        json.dumps(to_jsonable(r.to_dict()), allow_nan=False)


class _ParityLearner:
    """A saboteur whose error does not vanish (odd n: half uniform) and whose |<zeta_hat>| grows."""

    def predict(self, counts):
        c = np.asarray(counts, float)
        n = c.sum(-1, keepdims=True)
        T = (c + 1) / (n + c.shape[-1])
        return np.where(n % 2 == 1, 0.5 * T + 0.5 / c.shape[-1], T)


def test_lemma2_does_not_fail_when_zeta_hat_does_not_decay():
    """The fail rule reads "the error does not vanish while |<zeta_hat>| does": here neither vanishes,
    so the grid never approaches the lemma's premise and the verdict must be inconclusive."""
    case = Case(
        "parity", p=(0.7, 0.3), prior=1.0, k=1, n=(21, 41, 81, 161, 321), learner=_ParityLearner(), claims=("lemma2",)
    )
    r = check_lemma2(case, budget=Budget("b", mc_replicates=2000, max_enumeration=10**6, search_examples=0), rng=0)
    m = [c["abs_mean_zeta_hat"] for c in r.details["curves"]["lemma2"]]
    assert m[-1] > m[0] and r.details["zeta_exponent_ci"][1] > 0
    assert r.verdict == "inconclusive" and "premise" in r.details["reason"]
    assert r.counterexample is None


def test_lemma2_inconclusive_when_zeta_hat_is_undefined():
    """Maximum likelihood (prior 0): <zeta_hat> is NaN at every n; the error's decay alone decides nothing."""
    case = Case("ml", p=(0.5, 0.3, 0.2), prior=0.0, k=2, n=(20, 40, 80, 160, 320, 640))
    r = check_lemma2(case, budget="quick", rng=0)
    assert all(math.isnan(c["abs_mean_zeta_hat"]) for c in r.details["curves"]["lemma2"])
    assert r.verdict == "inconclusive" and r.details["reason"] == "the means are not finite"


class _NaNAtOneSize:
    """Dirichlet (a = 1) except at total count 21, where it predicts NaN: the error mean is undefined there."""

    def predict(self, counts):
        c = np.asarray(counts, float)
        n = c.sum(-1, keepdims=True)
        return np.where(n == 21, np.nan, (c + 1) / (n + c.shape[-1]))


def test_lemma2_inconclusive_when_the_error_mean_is_undefined_somewhere():
    case = Case(
        "nan21", p=(0.7, 0.3), prior=1.0, k=1, n=(21, 41, 81, 161, 321), learner=_NaNAtOneSize(), claims=("lemma2",)
    )
    r = check_lemma2(case, budget=Budget("b", mc_replicates=2000, max_enumeration=10**6, search_examples=0), rng=0)
    assert r.verdict == "inconclusive" and r.details["reason"] == "the means are not finite"


def test_lemma1_large_dirichlet_prior_is_pre_asymptotic_not_a_failure():
    """A prior of 20 on 3 successors keeps n ~ 60 pre-asymptotic (local exponents -1.58 up to n = 256):
    on that grid Lemma 1 is inconclusive, not failed; a grid past 10 x the total prior holds."""
    from verify.cases import Case
    from verify.claims.lemmas import check_lemma1

    short = Case("prior20", p=(0.7, 0.3, 0.0), prior=20.0, k=1, n=(12, 16, 24, 32, 48, 64, 96, 128, 192, 256))
    r = check_lemma1(short, budget="quick", rng=0)
    assert r.verdict == "inconclusive" and "10 x its total prior" in r.details["reason"]
    long = Case("prior20", p=(0.7, 0.3, 0.0), prior=20.0, k=1, n=tuple(150 * 2**i for i in range(8)))
    assert check_lemma1(long, budget="quick", rng=0).verdict == "holds"


@settings(max_examples=40, deadline=None)
@given(
    st.integers(3, 12),
    st.booleans(),
    st.booleans(),
    st.integers(0, 2**32 - 1),
)
def test_wls_fit_equals_statsmodels(npts, weighted, extra, seed):
    """The direct fit gives statsmodels' WLS / OLS: coefficients, standard errors and intervals."""
    import statsmodels.api as sm

    from verify.stats import wls_fit

    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(0.0, 5.0, npts)) + np.arange(npts)
    y = 1.0 - 1.7 * x + rng.normal(0.0, 0.3, npts)
    se = rng.uniform(0.05, 0.5, npts) if weighted else None
    z = 1.0 / np.exp(x / 4) if extra else None
    fit = wls_fit(x, y, se, extra=z, level=0.9)
    X = np.column_stack([np.ones_like(x), x] + ([z] if extra else []))
    dof = npts - X.shape[1]
    if dof < (0 if weighted else 1):  # too few points: no fit
        assert math.isnan(fit.slope) and fit.params == ()
        return
    if weighted:
        res = sm.WLS(y, X, weights=1.0 / se**2).fit()
        s = math.sqrt(res.normalized_cov_params[1, 1] * (max(1.0, res.scale) if dof > 0 else 1.0))
    else:
        res = sm.OLS(y, X).fit()
        s = float(res.bse[1])
    q = sps.t.ppf(0.95, dof) if dof > 0 else sps.norm.ppf(0.95)
    np.testing.assert_allclose(fit.params, res.params, rtol=1e-10, atol=1e-12)
    if math.isfinite(s):
        assert fit.se == pytest.approx(s, rel=1e-9)
        assert fit.ci == pytest.approx((res.params[1] - q * s, res.params[1] + q * s), rel=1e-9, abs=1e-12)
