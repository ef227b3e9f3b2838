"""The claim author's API (verify.claims.api) and the capability tags (zeta_theory.tags)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import zeta_theory as zt
from verify.cases import Case, get_budget
from verify.claims import lemmas
from verify.claims.api import CheckResult, Decision, apply_holm, claim_check, holm_outcome, learner_reading
from verify.claims.registry import Claim
from verify.samplers import SampleCache
from zeta_theory.example_estimators import InformationGainEstimator, KFoldEstimator
from zeta_theory.example_learners import AddConstantLearner
from zeta_theory.tags import BOOLEAN_TAGS, Tags, get_tags, infer_tags

CASE = Case("c", p=(0.6, 0.4), k=1, n=(4, 8))

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
verdicts = st.sampled_from(["holds", "fails", "inconclusive"])
probs = st.floats(min_value=0.0, max_value=1.0)
plain = st.dictionaries(
    st.text("abc", min_size=1, max_size=3), st.one_of(finite, st.text(max_size=4), st.booleans()), max_size=3
)


@st.composite
def results(draw):
    verdict = draw(verdicts)
    exact = draw(st.sampled_from([None, True, False]))
    p = draw(st.one_of(st.none(), probs))
    if verdict == "fails" and p is None and exact is not True:
        p = draw(probs)
    lo, hi = sorted((draw(finite), draw(finite)))
    return CheckResult(
        claim=draw(st.sampled_from(["toy", "lemma3"])),
        case=CASE,
        verdict=verdict,
        statistic=draw(finite),
        ci=(lo, hi),
        details=draw(plain),
        counterexample=draw(st.one_of(st.none(), plain)),
        p_fail=p,
        exact=exact,
    )


@given(results())
def test_a_result_round_trips_through_plain_data(res):
    doc = res.to_dict()
    assert CheckResult.from_dict(doc, case=CASE) == res
    assert CheckResult.from_dict(doc).to_dict() == doc  # the case rebuilt from its fields


@given(
    verdicts,
    st.one_of(st.none(), st.text(max_size=8)),
    probs,
    st.lists(probs, max_size=4),
    st.lists(st.booleans(), max_size=4),
    plain,
)
def test_a_decision_round_trips_through_plain_data(verdict, reason, p, adjusted, rejected, notes):
    d = Decision(verdict=verdict, reason=reason, p_fail=p, adjusted=adjusted, rejected=rejected, notes=notes)
    assert Decision.from_dict(d.to_dict()) == d


def test_results_and_decisions_take_keywords():
    with pytest.raises(TypeError):
        Decision("holds")  # type: ignore[misc]
    assert Decision(verdict="holds").p_fail == 1.0
    with pytest.warns(DeprecationWarning, match="keyword arguments"):
        old = CheckResult("toy", CASE, "holds", 1.0, (1.0, 1.0))
    assert old == CheckResult(claim="toy", case=CASE, verdict="holds", statistic=1.0, ci=(1.0, 1.0))
    with pytest.raises(TypeError, match="unknown argument 'p'"):
        CheckResult(claim="toy", case=CASE, verdict="holds", statistic=1.0, ci=(1, 1), p=0.1)
    with pytest.raises(TypeError, match="needs ci"):
        CheckResult(claim="toy", case=CASE, verdict="holds", statistic=1.0)
    with pytest.raises(ValueError, match="verdict='maybe'"):
        CheckResult(claim="toy", case=CASE, verdict="maybe", statistic=1.0, ci=(1, 1))
    with pytest.raises(ValueError, match="p_fail=1.5"):
        CheckResult(claim="toy", case=CASE, verdict="holds", statistic=1.0, ci=(1, 1), p_fail=1.5)
    assert lemmas.CheckResult is CheckResult and lemmas.Decision is Decision  # the old home still works


def test_a_monte_carlo_fail_without_p_fail_is_refused():
    with pytest.raises(ValueError, match="needs p_fail"):
        CheckResult(claim="toy", case=CASE, verdict="fails", statistic=1.0, ci=(1, 1))
    with pytest.raises(ValueError, match="needs p_fail"):
        CheckResult(claim="toy", case=CASE, verdict="fails", statistic=1.0, ci=(1, 1), exact=False)
    # a record (results.json) is refused the same way
    rec = {"claim": "toy", "verdict": "fails", "p_fail": None, "details": {}, "counterexample": None}
    with pytest.raises(ValueError, match="p_fail"):
        apply_holm([rec], 0.05)


def _res(verdict, p, exact=None, claim="toy"):
    return CheckResult(claim=claim, case=CASE, verdict=verdict, statistic=1.0, ci=(1, 1), p_fail=p, exact=exact)


def test_holm_never_demotes_an_exact_fail_and_counts_only_p_values():
    exact = _res("fails", None, exact=True)
    exact_with_p = _res("fails", 0.9, exact=True)
    weak = _res("fails", 0.02)  # alone it would be significant at 0.05
    untested = [_res("holds", None) for _ in range(5)]
    tested = [_res("holds", 1.0) for _ in range(5)]
    out = apply_holm([exact, exact_with_p, weak, *untested], 0.05)
    assert [r.verdict for r in out[:3]] == ["fails", "fails", "fails"]  # 2 p-values: 0.02 * 2 <= 0.05
    assert out[0].details["holm_adjusted_p_fail"] is None and out[0].details["verdict_before_holm"] == "fails"
    out = apply_holm([exact, weak, *tested], 0.05)  # 6 p-values: 0.02 * 6 > 0.05
    assert [r.verdict for r in out[:2]] == ["fails", "inconclusive"]
    assert "after Holm over 6 checks" in out[1].details["reason"] and out[1].counterexample is None
    # records (dicts) follow the same rule
    recs = [dict(r.to_dict(), case={"name": "c"}) for r in (exact, weak, *tested)]
    assert [r["verdict"] for r in apply_holm(recs, 0.05)[:2]] == ["fails", "inconclusive"]


def test_holm_outcome_only_demotes_fails():
    assert holm_outcome("fails", False, 0.2, 3, 0.05)[0] == "inconclusive"
    assert holm_outcome("fails", True, 0.01, 3, 0.05) == ("fails", None)
    assert holm_outcome("holds", False, 1.0, 3, 0.05) == ("holds", None)


def test_claim_check_owns_budget_rng_and_cache():
    seen = {}

    @claim_check
    def check_toy(case, *, budget, cache):
        """A toy check."""
        seen["budget"], seen["cache"] = budget, cache
        x = float(cache.get(case.n[0]).nu.mean())
        return CheckResult(claim="toy", case=case, verdict="holds", statistic=x, ci=(x, x))

    a = check_toy(CASE, budget="quick", rng=3)
    assert seen["budget"] == get_budget("quick") and isinstance(seen["cache"], SampleCache)
    assert check_toy(CASE, rng=3) == a and check_toy(CASE, rng=np.random.default_rng(3)) == a
    mine = SampleCache(CASE, get_budget("quick"), 0)
    check_toy(CASE, cache=mine)
    assert seen["cache"] is mine
    assert check_toy.__doc__ == "A toy check." and check_toy.__name__ == "check_toy"
    with pytest.raises(TypeError, match="must be a verify.cases.Case"):
        check_toy("not a case")
    with pytest.raises(TypeError, match="SampleCache"):
        check_toy(CASE, cache={})
    with pytest.raises(ValueError):
        check_toy(CASE, budget="huge")


# ----------------------------------------------------------------------------------- tags
def test_tags_are_declared_or_inferred():
    d = get_tags(zt.DirichletLearner(1.0))
    assert d.dirichlet_closed_forms and d.closed_form_loo and d.predict and d.observations == "counts"
    assert get_tags(zt.PaperEstimator()).dirichlet_closed_forms
    assert not get_tags(zt.PaperEstimator(AddConstantLearner())).dirichlet_closed_forms
    assert not get_tags(AddConstantLearner()).dirichlet_closed_forms and get_tags(AddConstantLearner()).has_loss
    assert get_tags(KFoldEstimator()).has_loss and not get_tags(InformationGainEstimator()).has_loss

    class Plain:
        def predict(self, counts):
            return counts

    t = get_tags(Plain())
    assert t.predict and t.has_loss and t.has_learner and not t.closed_form_loo and not t.estimate

    class Estimator:
        learner = None

        def estimate(self, head, tail):
            return head, tail

    t = get_tags(Estimator())
    assert t.estimate and not t.has_learner and not t.has_loss and not t.predict
    assert infer_tags(Estimator()) == t


def test_closed_forms_are_not_inherited_unless_declared():
    class Sub(zt.DirichletLearner):
        pass

    class Declared(zt.DirichletLearner):
        def __zeta_tags__(self):
            return super().__zeta_tags__()

    assert not get_tags(Sub(1.0)).dirichlet_closed_forms and get_tags(Sub(1.0)).closed_form_loo
    assert get_tags(Declared(1.0)).dirichlet_closed_forms
    assert not Case("s", p=(0.5, 0.5), learner=Sub(1.0)).is_dirichlet
    assert Case("d", p=(0.5, 0.5), learner=Declared(1.0)).is_dirichlet


def test_bad_tags_are_refused():
    class Bad:
        def __zeta_tags__(self):
            return {"predict": True}

    with pytest.raises(TypeError, match="must return a zeta_theory.tags.Tags"):
        get_tags(Bad())
    with pytest.raises(ValueError, match="observations"):
        Tags(observations="images")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="has_loss=1"):
        Tags(has_loss=1)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        Tags(True)  # type: ignore[misc]
    assert set(Tags(**dict.fromkeys(BOOLEAN_TAGS, True)).names()) == set(BOOLEAN_TAGS)


def test_a_claim_is_skipped_naming_the_tag_it_needs():
    def check(case, **_):
        raise AssertionError("not run")

    claim = Claim(name="needs_loo", statement="s", statistic="x", check=check, requires={"closed_form_loo"})
    assert claim.skip_reason(zt.DirichletLearner(1.0)) is None
    why = claim.skip_reason(AddConstantLearner())
    assert why is not None and "closed_form_loo" in why and "loo_losses" in why
    with pytest.raises(ValueError, match="unknown capability 'fast'"):
        Claim(name="bad", statement="s", statistic="x", check=check, requires={"fast"})
    own = Claim(name="own", statement="s", statistic="x", check=check, applies_to=lambda obj: "never")
    assert own.skip_reason(zt.DirichletLearner(1.0)) == "never"


def test_a_claim_without_a_reading_reads_generically():
    def check(case, **_):
        raise AssertionError("not run")

    claim = Claim(name="generic", statement="Generic: x is small", statistic="largest x", check=check)
    res = CheckResult(claim="generic", case=CASE, verdict="holds", statistic=0.25, ci=(0.125, 0.5))
    r = learner_reading(claim, res)
    assert r.text == "largest x = 0.25 (CI [0.125, 0.5])" and math.isnan(r.bound) and r.n == CASE.n
    assert claim.label() == "Generic: x is small" and claim.violation_size(res) == -1.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert claim.violation_size(_res("inconclusive", None, claim="generic")) != claim.violation_size(res)


def test_calibration_family_counts_decisive_wrong_verdicts_only():
    from verify.claims.api import CalibrationFamily

    fam = CalibrationFamily(name="null", claim="toy", truth="holds", nominal=0.05, simulate=lambda rng: "holds")
    assert fam.wrong("fails") and not fam.wrong("holds") and not fam.wrong("inconclusive")
    alt = CalibrationFamily(name="alt", claim="toy", truth="fails", nominal=0.05, simulate=lambda rng: "x", effect=1.0)
    assert alt.wrong("holds") and not alt.wrong("fails")
    for bad in ({"truth": "maybe"}, {"nominal": 1.0}, {"nominal": True}, {"name": " "}, {"effect": float("nan")}):
        kwargs = dict(name="f", claim="toy", truth="holds", nominal=0.05, simulate=lambda rng: "holds") | bad
        with pytest.raises(ValueError, match=next(iter(bad))):
            CalibrationFamily(**kwargs)
    with pytest.raises(TypeError, match="simulate"):
        CalibrationFamily(name="f", claim="toy", truth="holds", nominal=0.05, simulate=3)
