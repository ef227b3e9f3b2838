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

Minimal and worst case: every search has three stages over the same space. The first
(``hypothesis.find``) stops at the first violation and shrinks it to a *minimal* case (small n,
few successors, round numbers): the easiest case to read. The second (``@given`` with
``hypothesis.target``) never stops at a violation: it reports each candidate's *violation size*
(:func:`violation_size`, a signed number, > 0 exactly when the check fails, larger is worse) to
hypothesis, which steers its generation towards larger values. The third climbs from the worst
case so far to neighbouring cases while the violation grows (deterministic). The record's
``worst`` is the candidate with the largest violation over the three (the case, its statistic and
its violation, exact). :func:`brute_force_max` evaluates the same checks on a lattice of the same
space, which tells how close the search gets (``benchmarks/bench_search.py``, docs/counterexample-search.md).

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
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import replace
from itertools import combinations_with_replacement, product, zip_longest
from typing import Any

import numpy as np

from verify.cases import Budget, Case, get_budget
from verify.claims.api import CheckResult
from verify.claims.registry import all_claims, get_claim
from verify.reporting.numbers import format_number
from verify.samplers import MarginalMoments, Sample, SampleCache
from zeta_theory.validation import check_int, check_real

__all__ = [
    "BRUTE_FORCE_GRID",
    "SEARCH_SPACE",
    "SHARED_EXACT_SIZE",
    "VIOLATION_SIZES",
    "brute_force_cases",
    "brute_force_max",
    "case_candidates",
    "no_local_constants",
    "search_all",
    "search_claim",
    "search_plan",
    "violation_size",
]

#: Bounds of the searched space (documented in every search result).
SEARCH_SPACE = {"max_successors": 3, "max_n": 24, "max_k": 6, "max_prior": 3.0, "grid_factor": 2, "grid_points": 5}


def _space(space: dict[str, Any] | None, min_n: int) -> dict[str, Any]:
    """:data:`SEARCH_SPACE` with the overrides of ``space`` (a smaller space for a test or an
    experiment), checked, plus ``min_n``."""

    if space is not None and not isinstance(space, dict):
        raise TypeError(f"space={space!r} must be a dict of SEARCH_SPACE keys")
    unknown = sorted(set(space or {}) - set(SEARCH_SPACE))
    if unknown:
        raise ValueError(f"space has unknown key {unknown[0]!r} (allowed: {', '.join(SEARCH_SPACE)})")
    sp: dict[str, Any] = dict(SEARCH_SPACE, **(space or {}))
    min_n = check_int(min_n, "min_n", low=2)
    for key, low in (("max_successors", 1), ("max_k", 1), ("grid_factor", 2), ("grid_points", 1)):
        sp[key] = check_int(sp[key], f"space {key}", low=low)
    sp["max_n"] = check_int(sp["max_n"], "space max_n", low=min_n)
    sp["max_prior"] = check_real(sp["max_prior"], "space max_prior", low=1e-3)
    sp["min_n"] = min_n
    return sp


def _single_n(claim: str) -> bool:
    """A bound (checked at each n) is searched at single n; a rate on geometric grids of n."""
    return get_claim(claim).kind == "bound"


class _ViolationSizes(Mapping[str, tuple[str, Callable[["CheckResult"], float]]]):
    """A read-only view of the registry: claim name -> (``Claim.violation_text``, ``Claim.violation``)
    for the registered claims that define a violation size."""

    def _sized(self) -> dict[str, tuple[str, Callable[[CheckResult], float]]]:
        return {c.name: (c.violation_text, c.violation) for c in all_claims() if c.violation is not None}

    def __getitem__(self, name: str) -> tuple[str, Callable[[CheckResult], float]]:
        return self._sized()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._sized())

    def __len__(self) -> int:
        return len(self._sized())


#: claim -> (what its violation size is, the function of a CheckResult that computes it): the
#: ``violation_text`` and ``violation`` of every registered claim that has one (a view of the
#: registry, read-only). A claim without one gets 1 when it fails, -1 when it holds, nan otherwise.
VIOLATION_SIZES: Mapping[str, tuple[str, Callable[[CheckResult], float]]] = _ViolationSizes()


def violation_size(result: CheckResult) -> float:
    """How badly ``result`` violates its claim: a signed number, > 0 exactly when the check fails
    (larger is worse), <= 0 when it does not (closer to 0 is closer to failing), nan when the check
    could not decide (undefined quantities, a grid outside the asymptotic regime): its claim's
    :meth:`~verify.claims.registry.Claim.violation_size`. A claim without a ``violation`` gets
    1 / -1 / nan by its verdict."""
    with np.errstate(invalid="ignore"):
        return get_claim(result.claim).violation_size(result)


@contextlib.contextmanager
def no_local_constants() -> Iterator[None]:
    """Within the block, hypothesis draws no constants mined from local source files.

    It relies on hypothesis internals (``providers._get_local_constants`` and its cache of
    constants per choice type); where those are missing, hypothesis has no such feature and
    nothing needs turning off.
    """
    try:
        from hypothesis.internal.conjecture import providers  # lazy: hypothesis is heavy, only the search needs it
        from hypothesis.internal.constants_ast import Constants  # lazy: hypothesis is heavy, only the search needs it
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


def case_candidates(claim: str, min_n: int = 2, space: dict[str, Any] | None = None):
    """A hypothesis strategy of exact-checkable :class:`Case` objects for ``claim`` (n >= min_n)
    over :data:`SEARCH_SPACE` (``space`` overrides some of its bounds)."""
    from hypothesis import strategies as st  # lazy: hypothesis is heavy, only the search needs it

    from verify.strategies import priors, probability_vectors, sizes  # lazy: it imports hypothesis

    sp = _space(space, min_n)
    single = _single_n(claim)
    # each strategy built once, not on every draw (building a composite strategy reads its source):
    # the same strategies, so the same draws
    shapes = sizes(max_successors=sp["max_successors"], min_n=min_n, max_n=sp["max_n"], max_k=sp["max_k"])
    by_size: dict[int, tuple[Any, Any]] = {}

    @st.composite
    def build(draw):
        S, n, k = draw(shapes)
        S = max(S, 2)
        if S not in by_size:
            by_size[S] = (
                probability_vectors(min_size=S, max_size=S),
                priors(S, allow_zero=False, max_value=sp["max_prior"]),
            )
        p = draw(by_size[S][0])
        prior = draw(by_size[S][1])
        prior = tuple(float(x) for x in prior) if np.ndim(prior) else float(prior)
        if single:
            ns: tuple[int, ...] = (n,)
        else:
            ns = tuple(n * sp["grid_factor"] ** i for i in range(sp["grid_points"]))
        return Case(f"search-{claim}", p=tuple(float(x) for x in p), prior=prior, k=k, n=ns, claims=(claim,))

    return build()


def _exact_budget(budget: Budget) -> Budget:
    return replace(budget, name=f"{budget.name}-search", mc_replicates=1, max_enumeration=10**12)


#: at most this many exact samples and marginals kept by :class:`_SharedExact` (the oldest go first)
SHARED_EXACT_SIZE = 4096
_SHARED_EXACT: dict[tuple, Sample | MarginalMoments] = {}


class _SharedExact(SampleCache):
    """The :class:`~verify.samplers.SampleCache` of a searched case whose exact samples and binomial
    marginals are shared with every other searched case of the same ``(p, prior, k, n)`` and budget:
    the searches of eq. 11, eq. 12 and Lemma 3 draw the same candidates, and each stage revisits
    cases. Exact data do not depend on the random stream, so sharing changes no number; only
    cases with the default Dirichlet learner (the search's) share."""

    def __post_init__(self) -> None:
        """Nothing spawned yet: the children of ``rng`` (one per n) only when a sample is drawn
        (:meth:`__getattr__`); a check that reads only binomial marginals needs none."""

    def __getattr__(self, name: str) -> Any:
        if name != "_children":
            raise AttributeError(name)
        SampleCache.__post_init__(self)  # the same children, spawned on first use
        return self.__dict__["_children"]

    def _key(self, what: str, n: int) -> tuple | None:
        c = self.case
        if c.learner is not None or c.estimator is not None:
            return None
        return (what, c.p, c.prior_vector.tobytes(), c.k, n, self.budget)

    def _shared(self, what: str, n: int, compute: Callable[[int], Any]) -> Any:
        key = self._key(what, n)
        if key is None:
            return compute(n)
        if key not in _SHARED_EXACT:
            if len(_SHARED_EXACT) >= SHARED_EXACT_SIZE:
                del _SHARED_EXACT[next(iter(_SHARED_EXACT))]
            _SHARED_EXACT[key] = compute(n)
        return _SHARED_EXACT[key]

    def get(self, n: int) -> Sample:
        """The sample at ``n`` (shared when exact)."""
        if self.method(n) != "exact":
            return super().get(n)
        return self._shared("sample", n, super().get)

    def marginal(self, n: int) -> MarginalMoments:
        """The binomial-marginal moments at ``n`` (shared)."""
        return self._shared("marginal", n, super().marginal)


def _case_text(case: Case) -> str:
    return f"p={list(case.p)}, prior={case.prior}, k={case.k}, n={list(case.n)}"


def _worst_record(case: Case, res: CheckResult, v: float, found_by: str) -> dict[str, Any]:
    return {
        "case": case.to_dict(),
        "statistic": res.statistic,
        "violation": v,
        "verdict": res.verdict,
        "detail": res.counterexample,
        "found_by": found_by,
    }


def _worst_summary(claim: str, worst: dict[str, Any] | None) -> str:
    if worst is None:
        return f"{claim}: no candidate had a defined violation size (every check was undecided)"
    c = worst["case"]
    what = "worst violation found" if worst["violation"] > 0 else "no violation; closest case found"
    return (
        f"{claim}: {what} at p={c['p']}, prior={c['prior']}, k={c['k']}, n={c['n']}: statistic "
        f"{format_number(worst['statistic'], 4)}, violation {format_number(worst['violation'], 4)} "
        f"({worst['found_by']})"
    )


def _neighbours(case: Case, sp: dict[str, Any], single: bool) -> Iterator[Case]:
    """The cases one step from ``case`` in the searched space ``sp``, in a fixed order: one
    successor's weight (relative to the largest) set to an atom of :data:`BRUTE_FORCE_GRID`, the
    prior set to an atom (all successors, or one), n and k one step or to their ends, a successor
    added (at an atom's weight) or removed; the kinds of move taken in turn. Used by the local
    refinement of :func:`search_claim`."""
    weights = tuple(float(w) for w in BRUTE_FORCE_GRID["weights"])
    atoms = tuple(sorted({float(a) for a in BRUTE_FORCE_GRID["priors"] if a <= sp["max_prior"]} | {sp["max_prior"]}))
    p = np.asarray(case.p)
    w = p / p.max()
    S = len(p)
    prior = np.broadcast_to(np.asarray(case.prior, dtype=float), (S,))
    n0, k = case.n[0], case.k

    def make(p_new=None, prior_new=None, k_new=k, n_new=n0) -> Case | None:
        pw = w if p_new is None else np.asarray(p_new, dtype=float)
        pr: Any = case.prior if prior_new is None else prior_new
        if not (1 <= k_new < n_new and k_new <= sp["max_k"] and sp["min_n"] <= n_new <= sp["max_n"]):
            return None
        if pw.sum() <= 0 or not 2 <= len(pw) <= max(2, sp["max_successors"]):
            return None
        ns = (n_new,) if single else tuple(n_new * sp["grid_factor"] ** i for i in range(sp["grid_points"]))
        pr = tuple(float(a) for a in pr) if np.ndim(pr) else float(pr)
        return Case(case.name, p=tuple(float(x) for x in pw / pw.sum()), prior=pr, k=k_new, n=ns, claims=case.claims)

    moves: dict[str, list[Case | None]] = {"n": [], "k": [], "p": [], "prior": [], "S": []}
    for n_new in (n0 + 1, n0 - 1, sp["max_n"], max(sp["min_n"], k + 1)):
        moves["n"].append(make(n_new=n_new))
    for k_new in (k + 1, k - 1, min(n0 - 1, sp["max_k"]), 1):
        moves["k"].append(make(k_new=k_new))
    for j in range(S):
        for a in weights:
            if a != w[j]:
                moves["p"].append(make(p_new=np.where(np.arange(S) == j, a, w)))
    for a in atoms:
        moves["prior"].append(make(prior_new=a))
        for j in range(S):
            if a != prior[j]:
                moves["prior"].append(make(prior_new=np.where(np.arange(S) == j, a, prior)))
    if sp["max_successors"] > S:
        for a in weights:
            moves["S"].append(make(p_new=np.append(w, a), prior_new=np.append(prior, prior[-1])))
    if S > 2:
        for j in range(S):
            moves["S"].append(make(p_new=np.delete(w, j), prior_new=np.delete(prior, j)))
    # round robin over the kinds of move, so that a flat direction does not use up the budget
    out = [c for group in zip_longest(*moves.values()) for c in group]
    seen: set[Case] = {case}
    for c in out:
        if c is not None and c not in seen:
            seen.add(c)
            yield c


def search_claim(
    claim: str,
    *,
    budget="quick",
    seed: int | None = 0,
    max_examples: int | None = None,
    min_n: int = 2,
    maximise: bool = True,
    space: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Search for a minimal exact violation of ``claim`` and for the worst one; a JSON-able record.

    Three stages over the same space, each of at most ``max_examples`` evaluations (default: the
    budget's ``search_examples``): ``hypothesis.find`` for the first violation, shrunk to a minimal
    case (``counterexample``, ``statistic``, its ``violation`` size, ``summary``, ``evaluations``,
    ``verdicts``); then, when ``maximise``, a ``@given`` run that feeds each candidate's
    :func:`violation_size` to ``hypothesis.target``, and a local refinement (first-improvement hill
    climbing from the worst case so far over :func:`_neighbours`, deterministic). ``worst`` is the
    candidate of the three with the largest violation size (``case``, ``statistic``,
    ``violation``, ``verdict``, ``detail``, ``found_by``); with ``worst_search`` (what the size is,
    the evaluations of the last two stages) and ``worst_summary``. A violation <= 0 means no
    candidate failed: ``worst`` is then the closest call.

    ``min_n=3`` excludes n = 2, where every dataset has nu(D) = 0 and the variance bounds fail
    trivially; the runner searches both. ``space`` overrides bounds of :data:`SEARCH_SPACE` (the
    record's ``space`` is the one searched). The same ``seed`` gives the same record.
    """
    from hypothesis import (  # lazy: hypothesis is heavy, only the search needs it
        HealthCheck,
        Phase,
        find,
        given,
        settings,
        target,
    )
    from hypothesis import seed as seed_of  # lazy: hypothesis is heavy, only the search needs it
    from hypothesis.errors import NoSuchExample  # lazy: hypothesis is heavy, only the search needs it

    claim_obj = get_claim(claim)
    if not claim_obj.searchable:
        raise ValueError(f"claim={claim!r} cannot be searched (its Claim has searchable=False)")
    check = claim_obj.check
    budget = get_budget(budget)
    n_ex = budget.search_examples if max_examples is None else int(max_examples)
    exact_budget = _exact_budget(budget)
    sp = _space(space, min_n)
    calls = {"n": 0}
    verdicts = {"holds": 0, "inconclusive": 0, "fails": 0}
    results: dict[Case, CheckResult] = {}  # exact checks are deterministic: each case once
    best: dict[str, Any] = {}

    def evaluate(case: Case, run: str) -> CheckResult:
        res = results.get(case)
        if res is None:
            res = results[case] = check(case, budget=exact_budget, cache=_SharedExact(case, exact_budget, 0))
        v = violation_size(res)
        if not math.isnan(v) and ("v" not in best or v > best["v"]):
            best.update(v=v, case=case, res=res, run=run)
        return res

    def violated(case: Case) -> bool:
        calls["n"] += 1
        v = evaluate(case, "minimal search").verdict
        verdicts[v] = verdicts.get(v, 0) + 1
        return v == "fails"

    t0 = time.perf_counter()
    record: dict[str, Any] = {
        "claim": claim,
        "max_examples": n_ex,
        "space": sp,
        "oracle": "exact (enumeration / binomial marginals)",
        "learner": "DirichletLearner",
    }
    common: dict[str, Any] = {"database": None, "deadline": None, "suppress_health_check": list(HealthCheck)}
    try:
        with no_local_constants():
            case = find(
                case_candidates(claim, min_n, space),
                violated,
                settings=settings(max_examples=n_ex, phases=[Phase.generate, Phase.shrink], **common),
                random=random.Random(seed),
            )
        res = evaluate(case, "minimal search")
        record.update(
            found=True,
            counterexample=case.to_dict(),
            statistic=res.statistic,
            violation=violation_size(res),
            detail=res.counterexample,
        )
        note = " (<nu> = 0: nu(D) = 0 for every dataset)" if res.statistic == math.inf else ""
        record["summary"] = f"{claim} fails at {_case_text(case)} (statistic {format_number(res.statistic, 4)}){note}"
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
    climbs = {"n": 0}
    if maximise and n_ex > 0:

        @settings(max_examples=n_ex, phases=[Phase.generate, Phase.target], **common)
        @given(case_candidates(claim, min_n, space))
        def climb(case: Case) -> None:
            climbs["n"] += 1
            v = violation_size(evaluate(case, "maximising search"))
            if not math.isnan(v):  # target() takes finite numbers only: +-inf become +-1e300
                target(max(min(v, 1e300), -1e300), label=f"{claim} violation")

        if seed is not None:
            climb = seed_of(seed)(climb)
        with no_local_constants():
            climb()
    refined = {"n": 0}
    if maximise and n_ex > 0 and best and best["v"] < math.inf:
        # climb from the best case seen; when stuck, from the next best one not yet climbed from
        sized = [(violation_size(r), i, c) for i, (c, r) in enumerate(results.items())]
        starts = [c for v, _, c in sorted((s for s in sized if not math.isnan(s[0])), key=lambda s: (-s[0], s[1]))]
        climbed: set[Case] = set()
        for start in starts:
            if refined["n"] >= n_ex:
                break
            if start in climbed:
                continue
            current, v_cur = start, violation_size(results[start])
            climbed.add(current)
            moved = True
            while moved and refined["n"] < n_ex:
                moved = False
                for nb in _neighbours(current, sp, _single_n(claim)):
                    if refined["n"] >= n_ex:
                        break
                    if nb in results:
                        continue
                    refined["n"] += 1
                    v = violation_size(evaluate(nb, "local refinement"))
                    if v > v_cur:  # first improvement: move, then look around the new case
                        current, v_cur, moved = nb, v, True
                        climbed.add(current)
                        break
    worst = _worst_record(best["case"], best["res"], best["v"], best["run"]) if best else None
    record["worst"] = worst
    record["worst_search"] = {
        "violation_size": get_claim(claim).violation_text,
        "max_examples": n_ex if maximise else 0,
        "evaluations": climbs["n"],
        "refinement_evaluations": refined["n"],
        "targeted": maximise,
    }
    record["worst_summary"] = _worst_summary(claim, worst)
    record["wall_time_s"] = time.perf_counter() - t0
    return record


#: The lattice of the searched space that :func:`brute_force_max` evaluates: probability vectors
#: normalised from ``weights`` (the strategy's kinds of weight: exact zeros, near-degenerate and
#: ordinary values), Dirichlet priors from ``priors`` (inside the strategy's range 0 < a <= 3),
#: every ``2 <= S <= max_successors``, ``1 <= k <= max_k`` and ``k < n <= max_n`` of
#: :data:`SEARCH_SPACE`. With ``vector_priors_up_to_S = 2`` the two-successor cases take every
#: ordered pair of priors and every ordered p; larger S take scalar priors and p sorted in
#: decreasing order (with a scalar prior the claims are symmetric under relabelling successors).
BRUTE_FORCE_GRID: dict[str, Any] = {
    "weights": (0.0, 1e-9, 1e-6, 1e-3, 0.05, 0.25, 1.0),
    "priors": (1e-3, 0.01, 0.1, 0.5, 1.0, 3.0),
    "vector_priors_up_to_S": 2,
}


def _grid_vectors(weights: tuple[float, ...], S: int, ordered: bool) -> list[tuple[float, ...]]:
    raw = product(weights, repeat=S) if ordered else combinations_with_replacement(sorted(weights, reverse=True), S)
    out: dict[tuple[float, ...], None] = {}
    for w in raw:
        total = math.fsum(w)
        if total > 0:
            out.setdefault(tuple(x / total for x in w), None)
    return list(out)


def brute_force_cases(
    claim: str, *, min_n: int = 2, grid: dict[str, Any] | None = None, space: dict[str, Any] | None = None
) -> list[Case]:
    """The cases of :func:`brute_force_max`: the lattice :data:`BRUTE_FORCE_GRID` (or ``grid``) of
    the space the search draws from. A bound claim (checked at each n) gets one case per (p, prior,
    k) holding every n of the space at once (its check reports the largest violation over n); a
    rate claim one case per (p, prior, k, n) with the search's geometric grid n, 2n, ..., 16n.
    ``space`` overrides bounds of :data:`SEARCH_SPACE`, as in :func:`search_claim`."""

    if not get_claim(claim).searchable:
        raise ValueError(f"claim={claim!r} cannot be searched (its Claim has searchable=False)")
    g = dict(BRUTE_FORCE_GRID, **(grid or {}))
    unknown = sorted(set(g) - set(BRUTE_FORCE_GRID))
    if unknown:
        raise ValueError(f"grid has unknown key {unknown[0]!r} (allowed: {', '.join(BRUTE_FORCE_GRID)})")
    sp = _space(space, min_n)
    max_s, max_k, max_n, factor, points = (
        sp[key] for key in ("max_successors", "max_k", "max_n", "grid_factor", "grid_points")
    )
    single = _single_n(claim)
    weights = tuple(float(w) for w in g["weights"])
    priors = tuple(float(a) for a in g["priors"])
    if not weights or min(weights) < 0 or max(weights) <= 0:
        raise ValueError(f"grid weights={weights!r} must be non-negative numbers, one of them positive")
    if not priors or not all(0 < a <= sp["max_prior"] for a in priors):
        raise ValueError(f"grid priors={priors!r} must lie in (0, {sp['max_prior']}] (the searched range)")
    up_to = g["vector_priors_up_to_S"]
    if isinstance(up_to, bool) or not isinstance(up_to, int):
        raise TypeError(f"grid vector_priors_up_to_S={up_to!r} must be an int")
    cases = []
    for S in range(2, max_s + 1):
        vector = up_to >= S
        prior_list: list[Any] = list(product(priors, repeat=S)) if vector else list(priors)
        for p in _grid_vectors(weights, S, ordered=vector):
            for prior in prior_list:
                for k in range(1, max_k + 1):
                    ns = range(max(min_n, k + 1), max_n + 1)
                    if single:
                        grids = [tuple(ns)] if len(ns) else []
                    else:
                        grids = [tuple(n * factor**i for i in range(points)) for n in ns]
                    for n in grids:
                        cases.append(Case(f"grid-{claim}", p=p, prior=prior, k=k, n=n, claims=(claim,)))
    return cases


def brute_force_max(
    claim: str,
    *,
    min_n: int = 2,
    grid: dict[str, Any] | None = None,
    space: dict[str, Any] | None = None,
    budget="quick",
) -> dict[str, Any]:
    """The largest :func:`violation_size` of ``claim`` over the lattice :func:`brute_force_cases`,
    exact (the search's oracle); a JSON-able record with ``worst`` as in :func:`search_claim` (for a
    bound claim the single n where the largest violation sits), the number of cases and of
    failing cases, and the wall time. It measures how close the directed search comes to the
    maximum; the search also draws points between the grid's (continuous p and priors), so it may
    exceed it."""

    t0 = time.perf_counter()
    check = get_claim(claim).check
    exact_budget = _exact_budget(get_budget(budget))
    cases = brute_force_cases(claim, min_n=min_n, grid=grid, space=space)
    best: tuple[float, Case, CheckResult] | None = None
    fails = undecided = 0
    for case in cases:
        res = check(case, budget=exact_budget, rng=0)
        v = violation_size(res)
        fails += res.verdict == "fails"
        if math.isnan(v):
            undecided += 1
        elif best is None or v > best[0]:
            best = (v, case, res)
    if best is not None and _single_n(claim) and len(best[1].n) > 1:  # the n where it sits
        singles = [replace(best[1], n=(n,)) for n in best[1].n]
        results = [check(one, budget=exact_budget, rng=0) for one in singles]
        sizes = [violation_size(r) for r in results]
        i = max((j for j in range(len(sizes)) if not math.isnan(sizes[j])), key=sizes.__getitem__, default=None)
        if i is not None:
            best = (sizes[i], singles[i], results[i])
    g = dict(BRUTE_FORCE_GRID, **(grid or {}))
    return {
        "claim": claim,
        "space": _space(space, min_n),
        "grid": {k: list(v) if isinstance(v, tuple) else v for k, v in g.items()},
        "cases": len(cases),
        "fails": fails,
        "undecided": undecided,
        "worst": None if best is None else _worst_record(best[1], best[2], best[0], "brute-force grid"),
        "wall_time_s": time.perf_counter() - t0,
    }


def search_plan(claims: Iterable[str]) -> list[tuple[str, int]]:
    """(claim, min_n) searches a run performs: every claim, and the single-n claims again with n >= 3."""
    plan = [(c, 2) for c in claims]
    plan += [(c, 3) for c, _ in list(plan) if _single_n(c)]
    return plan


def search_all(claims: Iterable[str], *, budget="quick", seed: int | None = 0) -> list[dict[str, Any]]:
    return [search_claim(c, budget=budget, seed=seed, min_n=m) for c, m in search_plan(claims)]
