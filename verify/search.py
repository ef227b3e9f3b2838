"""Counterexample search: hypothesis explores the case space (p, n, k, prior) with the exact oracle
and shrinks a violation to a minimal case.

The space comes from the shared strategies of :mod:`verify.strategies` (``probability_vectors``,
``priors``, ``sizes``). For eq. 11, eq. 12 and Lemma 3 a candidate is a single n (the bound is
checked at that n by exact enumeration); for Lemma 1 and Lemma 2, which are statements about a
rate, a candidate is the geometric grid ``n, 2n, 4n, 8n, 16n`` (exact binomial-marginal means of
the Dirichlet learner). A candidate counts as a violation only when its check returns ``fails`` on
exact data. When nothing is found, the result says so together with the number of examples tried
and how many of them held and how many were inconclusive (an inconclusive candidate, e.g. a Lemma 1
grid that does not reach the asymptotic regime, could not have failed: it was not tested).

Reproducibility: hypothesis (6.131 and later) also draws, now and then, literal constants that it
finds in the source of every imported module outside site-packages. The examples a seed produces
would then depend on the code's literals and on which modules happen to be imported (an editable
install and a wheel would search different cases). The search turns that off while it runs
(:func:`no_local_constants`), so a seed gives the same candidates wherever it runs.
"""

from __future__ import annotations

import contextlib
import math
import random
import time
from collections.abc import Iterable, Iterator
from dataclasses import replace
from typing import Any

import numpy as np

from verify.cases import Budget, Case, get_budget
from verify.reporting.numbers import format_number

__all__ = ["SEARCH_SPACE", "case_candidates", "search_all", "search_claim", "search_plan"]

#: Bounds of the searched space (documented in every search result).
SEARCH_SPACE = {"max_successors": 3, "max_n": 24, "max_k": 6, "max_prior": 3.0, "grid_factor": 2, "grid_points": 5}


def _single_n(claim: str) -> bool:
    """A bound (checked at each n) is searched at single n; a rate on geometric grids of n."""
    from verify.claims.registry import get_claim

    return get_claim(claim).kind == "bound"


@contextlib.contextmanager
def no_local_constants() -> Iterator[None]:
    """Within the block, hypothesis draws no constants mined from local source files.

    It relies on hypothesis internals (``providers._get_local_constants`` and its cache of
    constants per choice type); where those are missing, hypothesis has no such feature and
    nothing needs turning off.
    """
    try:
        from hypothesis.internal.conjecture import providers
        from hypothesis.internal.constants_ast import Constants
    except ImportError:  # an older hypothesis: no constant mining
        yield
        return
    original = getattr(providers, "_get_local_constants", None)
    cache = getattr(providers, "CONSTANTS_CACHE", None)
    if original is None:
        yield
        return

    def forget() -> None:  # the constants cached per choice type include the mined ones
        store: Any = getattr(cache, "cache", None)
        if hasattr(store, "clear"):
            store.clear()

    empty = Constants()
    providers._get_local_constants = lambda: empty
    forget()
    try:
        yield
    finally:
        providers._get_local_constants = original
        forget()


def case_candidates(claim: str, min_n: int = 2):
    """A hypothesis strategy of exact-checkable :class:`Case` objects for ``claim`` (n >= min_n)."""
    from hypothesis import strategies as st

    from verify.strategies import priors, probability_vectors, sizes

    sp = SEARCH_SPACE
    single = _single_n(claim)

    @st.composite
    def build(draw):
        S, n, k = draw(sizes(max_successors=sp["max_successors"], min_n=min_n, max_n=sp["max_n"], max_k=sp["max_k"]))
        S = max(S, 2)
        p = draw(probability_vectors(min_size=S, max_size=S))
        prior = draw(priors(S, allow_zero=False, max_value=sp["max_prior"]))
        prior = tuple(float(x) for x in prior) if np.ndim(prior) else float(prior)
        if single:
            ns: tuple[int, ...] = (n,)
        else:
            ns = tuple(n * sp["grid_factor"] ** i for i in range(sp["grid_points"]))
        return Case(f"search-{claim}", p=tuple(float(x) for x in p), prior=prior, k=k, n=ns, claims=(claim,))

    return build()


def _exact_budget(budget: Budget) -> Budget:
    return replace(budget, name=f"{budget.name}-search", mc_replicates=1, max_enumeration=10**12)


def search_claim(
    claim: str, *, budget="quick", seed: int | None = 0, max_examples: int | None = None, min_n: int = 2
) -> dict[str, Any]:
    """Search for a minimal exact violation of ``claim``; a JSON-able record of what was done.

    ``min_n=3`` excludes n = 2, where every dataset has nu(D) = 0 and the variance bounds fail
    trivially; the runner searches both.
    """
    from hypothesis import HealthCheck, Phase, find, settings
    from hypothesis.errors import NoSuchExample

    from verify.claims.registry import get_claim

    claim_obj = get_claim(claim)
    if not claim_obj.searchable:
        raise ValueError(f"claim={claim!r} cannot be searched (its Claim has searchable=False)")
    check = claim_obj.check
    budget = get_budget(budget)
    n_ex = budget.search_examples if max_examples is None else int(max_examples)
    exact_budget = _exact_budget(budget)
    calls = {"n": 0}
    verdicts = {"holds": 0, "inconclusive": 0, "fails": 0}

    def violated(case: Case) -> bool:
        calls["n"] += 1
        v = check(case, budget=exact_budget, rng=0).verdict
        verdicts[v] = verdicts.get(v, 0) + 1
        return v == "fails"

    t0 = time.perf_counter()
    record: dict[str, Any] = {
        "claim": claim,
        "max_examples": n_ex,
        "space": dict(SEARCH_SPACE, min_n=min_n),
        "oracle": "exact (enumeration / binomial marginals)",
        "learner": "DirichletLearner",
    }
    try:
        with no_local_constants():
            case = find(
                case_candidates(claim, min_n),
                violated,
                settings=settings(
                    max_examples=n_ex,
                    database=None,
                    deadline=None,
                    suppress_health_check=list(HealthCheck),
                    phases=[Phase.generate, Phase.shrink],
                ),
                random=random.Random(seed),
            )
        res = check(case, budget=exact_budget, rng=0)
        record.update(found=True, counterexample=case.to_dict(), statistic=res.statistic, detail=res.counterexample)
        note = " (<nu> = 0: nu(D) = 0 for every dataset)" if res.statistic == math.inf else ""
        record["summary"] = (
            f"{claim} fails at p={list(case.p)}, prior={case.prior}, k={case.k}, "
            f"n={list(case.n)} (statistic {format_number(res.statistic, 4)}){note}"
        )
    except NoSuchExample:
        record.update(
            found=False,
            counterexample=None,
            summary=(
                f"{claim}: no violation in {n_ex} examples of the searched space (n >= {min_n}); "
                f"{verdicts['holds']} held, {verdicts['inconclusive']} were inconclusive "
                "(those could not have failed)"
            ),
        )
    record["evaluations"] = calls["n"]
    record["verdicts"] = verdicts  # of every candidate evaluated (generation and shrinking)
    record["wall_time_s"] = time.perf_counter() - t0
    return record


def search_plan(claims: Iterable[str]) -> list[tuple[str, int]]:
    """(claim, min_n) searches a run performs: every claim, and the single-n claims again with n >= 3."""
    plan = [(c, 2) for c in claims]
    plan += [(c, 3) for c, _ in list(plan) if _single_n(c)]
    return plan


def search_all(claims: Iterable[str], *, budget="quick", seed: int | None = 0) -> list[dict[str, Any]]:
    return [search_claim(c, budget=budget, seed=seed, min_n=m) for c, m in search_plan(claims)]
