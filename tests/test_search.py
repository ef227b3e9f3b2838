"""Counterexample search: finds and shrinks real violations, reports the budget when none."""

import pytest

from verify.cases import Budget, Case
from verify.claims.registry import get_claim
from verify.search import case_candidates, search_claim

EXACT = Budget("exact", mc_replicates=1, max_enumeration=10**9, search_examples=0)


@pytest.mark.parametrize("claim", ["eq11", "lemma3"])
def test_search_finds_and_shrinks_a_violation(claim):
    rec = search_claim(claim, budget="quick", seed=0, max_examples=25)
    assert rec["found"] is True
    cx = rec["counterexample"]
    case = Case(
        "again",
        p=tuple(cx["p"]),
        prior=cx["prior"] if not isinstance(cx["prior"], list) else tuple(cx["prior"]),
        k=cx["k"],
        n=tuple(cx["n"]),
    )
    # the recorded case really violates the bound on exact data
    assert get_claim(claim).check(case, budget=EXACT, rng=0).verdict == "fails"
    # shrunk: tiny n, few successors
    assert max(cx["n"]) <= 6 and len(cx["p"]) <= 3
    assert rec["evaluations"] >= 1 and "fails at" in rec["summary"]


def test_search_reports_the_budget_when_nothing_is_found():
    rec = search_claim("lemma2", budget="quick", seed=0, max_examples=10)
    v = rec["verdicts"]
    assert v["fails"] == 0 and v["holds"] + v["inconclusive"] == rec["evaluations"]
    assert f"{v['holds']} held, {v['inconclusive']} were inconclusive" in rec["summary"]
    assert rec["found"] is False and rec["counterexample"] is None
    assert rec["max_examples"] == 10 and "no violation in 10 examples" in rec["summary"]


def test_search_is_reproducible():
    a = search_claim("eq12", budget="quick", seed=3, max_examples=15)
    b = search_claim("eq12", budget="quick", seed=3, max_examples=15)
    assert a["found"] == b["found"] and a["counterexample"] == b["counterexample"]


def test_candidates_are_valid_cases():
    from hypothesis import given, settings

    @settings(max_examples=20, deadline=None)
    @given(case_candidates("lemma1"))
    def inner(case):
        assert case.k < min(case.n) and len(case.n) == 5

    inner()
