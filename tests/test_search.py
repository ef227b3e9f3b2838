"""Counterexample search: finds and shrinks real violations, reports the budget when none."""

import math

import pytest

from verify.cases import Budget, Case
from verify.claims.lemmas import CheckResult
from verify.claims.registry import Claim, get_claim, register_claim, unregister_claim
from verify.reporting.report import search_text
from verify.search import (
    SEARCH_SPACE,
    VIOLATION_SIZES,
    brute_force_cases,
    brute_force_max,
    case_candidates,
    search_claim,
    violation_size,
)

EXACT = Budget("exact", mc_replicates=1, max_enumeration=10**9, search_examples=0)


@pytest.mark.parametrize("claim", ["eq11", "lemma3"])
def test_search_finds_and_shrinks_a_violation(claim):
    rec = search_claim(claim, budget="quick", seed=0, max_examples=25, maximise=False)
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
    rec = search_claim("lemma2", budget="quick", seed=0, max_examples=10, maximise=False)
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


# ---------------------------------------------------------------------------------- worst case


def _case_from(d):
    prior = tuple(d["prior"]) if isinstance(d["prior"], list) else d["prior"]
    return Case("again", p=tuple(d["p"]), prior=prior, k=d["k"], n=tuple(d["n"]))


def check_peak(case, *, budget="quick", rng=None, cache=None):
    """A saboteur bound whose worst case is known: statistic n / max_n + k / max_k (largest over
    the case's n), failing above 1.5; the largest violation in the space is 0.5, at n = 24, k = 6."""
    stat = max(n / SEARCH_SPACE["max_n"] + case.k / SEARCH_SPACE["max_k"] for n in case.n)
    verdict = "fails" if stat > 1.5 else "holds"
    return CheckResult(
        claim="peak",
        case=case,
        verdict=verdict,
        statistic=stat,
        ci=(stat, stat),
        details={},
        counterexample=None,
        p_fail=0.0 if verdict == "fails" else 1.0,
    )


@pytest.fixture
def peak():
    register_claim(
        Claim(
            name="peak",
            statement="saboteur",
            statistic="n/24 + k/6",
            check=check_peak,
            kind="bound",
            searchable=True,
            violation=lambda r: r.statistic - 1.5,
            violation_text="statistic - 1.5",
        )
    )
    assert VIOLATION_SIZES["peak"][0] == "statistic - 1.5"  # the search's view of the registry
    yield
    unregister_claim("peak")


def test_the_worst_case_of_a_saboteur_is_its_known_maximum(peak):
    rec = search_claim("peak", budget="quick", seed=0)
    assert rec["found"] and 0 < rec["violation"] < 0.5  # the minimal case barely fails
    worst = rec["worst"]
    assert worst["violation"] == 0.5 and worst["case"]["n"] == [24] and worst["case"]["k"] == 6
    grid = brute_force_max("peak", grid={"weights": (1.0,), "priors": (1.0,)})
    assert grid["worst"]["violation"] == 0.5 and grid["worst"]["case"]["n"] == [24]
    assert grid["cases"] == 2 * SEARCH_SPACE["max_k"]  # S = 2 and S = 3, one case per k (all n at once)


def test_without_a_registered_size_the_verdict_is_the_size():
    register_claim(
        Claim(
            name="peak", statement="saboteur", statistic="n/24 + k/6", check=check_peak, kind="bound", searchable=True
        ),
        replace=True,
    )
    assert "peak" not in VIOLATION_SIZES
    c = Case("x", p=(0.5, 0.5), k=6, n=(24,), claims=("peak",))
    assert violation_size(check_peak(c)) == 1.0
    assert violation_size(check_peak(Case("x", p=(0.5, 0.5), k=1, n=(3,), claims=("peak",)))) == -1.0
    unregister_claim("peak")


def test_worst_is_at_least_the_first_counterexample_and_is_exact():
    rec = search_claim("eq11", budget="quick", seed=0, min_n=3)
    worst = rec["worst"]
    assert rec["found"] and worst["violation"] >= rec["violation"] > 0
    again = get_claim("eq11").check(_case_from(worst["case"]), budget=EXACT, rng=0)
    assert again.verdict == worst["verdict"] == "fails"
    assert again.statistic == pytest.approx(worst["statistic"], rel=1e-12)
    assert violation_size(again) == pytest.approx(worst["violation"], rel=1e-12)
    assert "worst violation found" in rec["worst_summary"]
    text = search_text([rec])
    assert "searched space n >= 3" in text and "worst violation (" in text and "search: 1 of 1 searches" in text


def test_a_search_without_violation_reports_the_closest_case():
    rec = search_claim("lemma2", budget="quick", seed=0, max_examples=6)
    assert not rec["found"] and rec["worst"]["violation"] <= 0
    assert "closest case" in rec["worst_summary"]


@pytest.mark.parametrize("claim", ["eq11", "eq12", "lemma3", "lemma1"])
def test_violation_size_is_positive_exactly_when_the_check_fails(claim):
    from hypothesis import given, settings

    @settings(max_examples=12, deadline=None, database=None)
    @given(case_candidates(claim, min_n=3))
    def inner(case):
        res = get_claim(claim).check(case, budget=EXACT, rng=0)
        v = violation_size(res)
        if res.verdict == "fails":
            assert v > 0
        else:
            assert math.isnan(v) or v <= 0

    inner()


def test_worst_case_search_is_reproducible():
    a = search_claim("eq12", budget="quick", seed=5, min_n=3, max_examples=12)
    b = search_claim("eq12", budget="quick", seed=5, min_n=3, max_examples=12)
    assert a["worst"] == b["worst"] and a["worst_search"] == b["worst_search"]


#: A small space (two successors, n = 3, k = 1) and a lattice of it (81 cases). Measured: the quick
#: search (30 + 30 examples, then at most 30 refinement steps) reaches the lattice maximum of eq. 12
#: (1.117e7, at p = (1e-9, 1 - 1e-9), prior (1, 0.001)) exactly at seeds 0, 2 and 3; at seed 1 it
#: stops at a local maximum 177 (docs/counterexample-search.md).
SMALL = {"max_successors": 2, "max_n": 3, "max_k": 1}
SMALL_GRID = {"weights": (0.0, 1e-9, 1e-3, 1.0), "priors": (1e-3, 1.0, 3.0)}


def test_on_a_small_space_the_search_reaches_the_brute_force_maximum():
    grid = brute_force_max("eq12", min_n=3, space=SMALL, grid=SMALL_GRID)
    rec = search_claim("eq12", budget="quick", seed=0, min_n=3, space=SMALL)
    assert rec["space"]["max_n"] == 3 and grid["worst"]["case"]["n"] == [3] and grid["cases"] == 81
    assert grid["worst"]["violation"] > 1e6
    assert rec["worst"]["violation"] == pytest.approx(grid["worst"]["violation"], rel=1e-9)


def test_brute_force_grid_matches_the_space_and_rejects_bad_grids():
    cases = brute_force_cases("lemma1", space={"max_n": 5, "max_k": 2}, grid={"weights": (1.0,), "priors": (0.5,)})
    assert {c.n for c in cases} == {tuple(n * 2**i for i in range(5)) for n in range(2, 6)}
    assert all(c.k < c.n[0] and c.k <= 2 for c in cases)
    with pytest.raises(ValueError, match="unknown key 'weight'"):
        brute_force_cases("eq12", grid={"weight": (1.0,)})
    with pytest.raises(ValueError, match="priors"):
        brute_force_cases("eq12", grid={"priors": (5.0,)})
    with pytest.raises(ValueError, match="unknown key 'n'"):
        search_claim("eq12", space={"n": 3})
