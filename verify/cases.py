"""Cases and budgets: what a check is run on, and how much effort it may spend.

A :class:`Case` is a frozen description of one empirical question: the true successor distribution
``p``, the learner (a Dirichlet prior, or any object with ``predict(counts)``), the number ``k`` of
most recent samples that ``zeta_hat`` leaves out, the grid of data sizes ``n`` and the claims to check.
Case files are TOML (``[[case]]`` tables), read with :func:`load_cases`.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from verify.claims.registry import check_claim_names, claim_names
from zeta_theory import DirichletLearner
from zeta_theory.families import law_from_spec, learner_from_spec
from zeta_theory.learners import MAX_TOTAL_PRIOR
from zeta_theory.likelihood import check_likelihood_learner
from zeta_theory.progress import check_estimator_object
from zeta_theory.tags import get_tags
from zeta_theory.validation import (
    check_int,
    check_probability_vector,
    check_real,
    check_regular_file,
    safe_repr,
    short_repr,
)

__all__ = [
    "BUDGETS",
    "CASE_KEYS",
    "EXPECTED_FAILURES",
    "LAW_CASE_KEYS",
    "MAX_CASE_FILE_BYTES",
    "MAX_DELTAS",
    "MAX_GRID",
    "MAX_N",
    "MAX_SUCCESSORS",
    "MAX_WORK",
    "Budget",
    "Case",
    "LawCase",
    "builtin_cases",
    "expected_failure",
    "get_budget",
    "likelihood_claim_names",
    "load_cases",
    "parse_case",
]

#: Largest data size ``n`` (and so ``k``) a case may ask for.
MAX_N = 10**7
#: Most data sizes in one case's ``n`` grid.
MAX_GRID = 1000
#: Most successors (``len(p)``) of a case.
MAX_SUCCESSORS = 1000

#: Most failure probabilities in one case's ``deltas``.
MAX_DELTAS = 100
#: Largest ``len(p) * max(n)`` of a case: the work of one sample of its largest data size, which
#: every claim repeats many times (each size has its own bound, their product has this one).
MAX_WORK = 10**9

#: Largest case file read, in bytes.
MAX_CASE_FILE_BYTES = 10 * 1024 * 1024

#: Keys allowed in a ``[[case]]`` table of a case file.
CASE_KEYS = ("name", "p", "prior", "k", "n", "claims", "deltas")


#: Keys allowed in a ``[[case]]`` table that names a data law (a :class:`LawCase`).
LAW_CASE_KEYS = ("name", "law", "learner", "k", "n", "claims", "deltas")


def likelihood_claim_names() -> tuple[str, ...]:
    """The case-level claims about likelihood learners: those that require the tag ``likelihood``."""
    from verify.claims.registry import all_claims  # the registry's modules import this one

    return tuple(c.name for c in all_claims() if c.level == "case" and "likelihood" in c.requires)


def _default_claims() -> tuple[str, ...]:

    return claim_names(level="case", default=True)


@dataclass(frozen=True)
class Case:
    """One case: distribution ``p``, learner, ``k`` and a grid of data sizes ``n``.

    Parameters
    ----------
    name : str
        Label used in reports and file names.
    p : sequence of float
        True successor distribution (on the simplex; zero entries allowed).
    prior : float or sequence of float
        Dirichlet pseudo-count(s) ``a >= 0``; used when ``learner`` is None (the paper's learner).
    k : int
        Number of most recent samples left out by ``zeta_hat`` (``1 <= k < min(n)``).
    n : sequence of int
        Data sizes, strictly increasing after sorting; each must exceed ``k``.
    claims : sequence of str, optional
        The case-level claims of the registry (:mod:`verify.claims.registry`) to check on this
        case. None (the default) means every case-level claim a run asks for; ``claims`` then
        shows the default ones (``covers`` tells whether a claim applies).
    learner : object, optional
        Anything with ``predict(counts)`` (the core ``Learner`` protocol). None means
        ``DirichletLearner(prior)``. Checks that need the Dirichlet closed forms (the constant
        ``k*C1`` of Lemma 1, exact means from binomial marginals) report them as not applicable
        for other learners and fall back to enumeration or Monte-Carlo.
    deltas : sequence of float
        Failure probabilities for Lemma 3 (``alpha = Phi^{-1}(1 - delta)``).
    estimator : object, optional
        A progress estimator (the core ``ProgressEstimator`` protocol, ``estimate(head, tail) ->
        (zeta_hat, nu)``) whose ``zeta_hat`` and ``nu`` the checks judge instead of the paper's;
        its optional ``learner`` gives the model error of Lemma 2 and its optional ``loss`` the CV
        of eq. 11. ``learner`` must then be None. Such a case is never evaluated by the Dirichlet
        closed forms (``is_dirichlet`` is False).
    """

    name: str
    p: tuple[float, ...]
    prior: float | tuple[float, ...] = 1.0
    k: int = 1
    n: tuple[int, ...] = (10, 20, 40, 80)
    claims: tuple[str, ...] | None = None
    learner: Any = field(default=None, compare=False)
    deltas: tuple[float, ...] = (0.05, 0.1, 0.2)
    estimator: Any = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise TypeError(f"name={self.name!r} must be a non-empty string")
        if hasattr(self.p, "__len__") and len(self.p) > MAX_SUCCESSORS:
            raise ValueError(f"p has {len(self.p)} entries; S=len(p) must be <= {MAX_SUCCESSORS}")
        p = check_probability_vector(self.p, "p", atol=1e-6)
        object.__setattr__(self, "p", tuple(float(x) for x in p))
        S = len(p)
        if np.ndim(self.prior) == 0:
            prior: Any = check_real(self.prior, "prior", low=0.0)
        else:
            arr = np.asarray(self.prior, dtype=float)
            if arr.shape != (S,):
                raise ValueError(
                    f"prior={short_repr(self.prior)} must be a number or a list of {S} numbers (one per successor)"
                )
            prior = tuple(check_real(float(x), "prior", low=0.0) for x in arr)
        total = prior * S if isinstance(prior, float) else sum(prior)  # Python floats: inf, no warning
        if total > MAX_TOTAL_PRIOR:
            raise ValueError(
                f"prior={short_repr(self.prior)} with S={S} successors is a total pseudo-count of {total!r}; "
                f"it must be at most {MAX_TOTAL_PRIOR:g} (larger totals overflow)"
            )
        object.__setattr__(self, "prior", prior)
        k = check_int(self.k, "k", low=1, high=MAX_N - 1)
        object.__setattr__(self, "k", k)
        if isinstance(self.n, (int, np.integer)):
            raise TypeError(f"n={self.n!r} must be a list of data sizes")
        if hasattr(self.n, "__len__") and len(self.n) > MAX_GRID:
            raise ValueError(f"n has {len(self.n)} data sizes; the grid must hold at most {MAX_GRID}")
        ns = sorted({check_int(x, "n", low=1, high=MAX_N) for x in self.n})
        if not ns:
            raise ValueError("n=[] must hold at least one data size")
        if ns[0] <= k:
            raise ValueError(f"k={k} must be < every n (got n={ns[0]}): zeta_hat needs n > k")
        if S * ns[-1] > MAX_WORK:
            raise ValueError(
                f"S=len(p)={S} with n up to {ns[-1]}: S * max(n) = {S * ns[-1]} must be <= {MAX_WORK} "
                "(each is within its own bound, together they are too much work); use fewer successors or smaller n"
            )
        object.__setattr__(self, "n", tuple(ns))
        if self.claims is not None:
            if isinstance(self.claims, str | bytes) or not hasattr(self.claims, "__iter__"):
                raise TypeError(f"claims={short_repr(self.claims)} must be a list of claim names")
            object.__setattr__(self, "claims", check_claim_names(self.claims, "claims", level="case"))
        if hasattr(self.deltas, "__len__") and len(self.deltas) > MAX_DELTAS:
            raise ValueError(f"deltas has {len(self.deltas)} entries; at most {MAX_DELTAS} failure probabilities")
        ds = tuple(check_real(d, "deltas", low=0.0, high=1.0, low_open=True, high_open=True) for d in self.deltas)
        if not ds:
            raise ValueError("deltas=[] must hold at least one failure probability in (0, 1)")
        object.__setattr__(self, "deltas", ds)
        if self.learner is not None and not callable(getattr(self.learner, "predict", None)):
            raise TypeError(f"learner={short_repr(self.learner)} must have a predict(counts) method")
        if self.estimator is not None:
            check_estimator_object(self.estimator)
            if self.learner is not None:
                raise ValueError("a case with an estimator must have learner=None (the estimator's learner is used)")

    # -- learner -------------------------------------------------------------------------------
    def get_learner(self):
        """The learner object (``DirichletLearner(prior)`` when none was given; with an estimator,
        the estimator's ``learner``, None when it has none)."""
        if self.estimator is not None:
            return getattr(self.estimator, "learner", None)
        if self.learner is not None:
            return self.learner

        return DirichletLearner(np.asarray(self.prior) if isinstance(self.prior, tuple) else self.prior)

    @property
    def is_dirichlet(self) -> bool:
        """True when the learner has the Dirichlet learner's closed forms (its tag
        ``dirichlet_closed_forms``, :func:`zeta_theory.tags.get_tags`; the case's own learner has
        them); False for a case with an estimator."""
        if self.estimator is not None:
            return False
        if self.learner is None:
            return True
        return get_tags(self.learner).dirichlet_closed_forms

    @property
    def prior_vector(self) -> np.ndarray:
        """The Dirichlet pseudo-counts as a length-S vector: the learner's own for a
        ``DirichletLearner`` (also an estimator's), else the case's ``prior`` (that of the
        Monte-Carlo control variate)."""
        learner = self.get_learner() if self.estimator is not None else self.learner
        prior = learner.prior if self.learner_is_dirichlet and learner is not None else self.prior
        return np.broadcast_to(np.asarray(prior, dtype=float), (len(self.p),)).copy()

    @property
    def learner_is_dirichlet(self) -> bool:
        """True when the model ``T_hat`` is the core ``DirichletLearner``'s (with an estimator: its
        ``learner``), so that its prior sets where the asymptotic regime begins."""
        if self.estimator is None:
            return self.is_dirichlet
        return get_tags(self.get_learner()).dirichlet_closed_forms

    @property
    def kc1_applies(self) -> bool:
        """True when Lemma 1's constant ``k C1`` (the closed form of the paper's estimator with the
        core Dirichlet learner) applies: the Dirichlet learner, or the core ``PaperEstimator`` of
        a ``DirichletLearner``."""
        if self.estimator is None:
            return self.is_dirichlet
        return get_tags(self.estimator).dirichlet_closed_forms

    @property
    def S(self) -> int:
        return len(self.p)

    @property
    def claim_list(self) -> tuple[str, ...]:
        """The claims checked on this case by default: ``claims``, or the registry's default
        case-level claims when ``claims`` is None."""
        return _default_claims() if self.claims is None else self.claims

    def covers(self, claim: str) -> bool:
        """Whether ``claim`` is checked on this case when a run asks for it (a case made without
        ``claims`` covers every case-level claim, including ones registered later)."""
        if self.claims is not None:
            return claim in self.claims

        return claim in claim_names(level="case")

    # -- identity ------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        d = {
            "name": self.name,
            "p": list(self.p),
            "prior": list(self.prior) if isinstance(self.prior, tuple) else self.prior,
            "k": self.k,
            "n": list(self.n),
            "claims": list(self.claim_list),
            "deltas": list(self.deltas),
        }
        d["learner"] = "DirichletLearner" if self.learner is None else safe_repr(self.learner)
        if self.estimator is not None:  # only then: the keys of other cases stay as they were
            d["learner"] = safe_repr(self.get_learner())
            d["estimator"] = safe_repr(self.estimator)
        return d

    def key(self) -> str:
        """A stable file-name-safe identifier (name plus a hash of the content)."""
        blob = json.dumps(self.to_dict(), sort_keys=True).encode()
        safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in self.name)[:60]
        return f"{safe}-{hashlib.sha256(blob).hexdigest()[:10]}"


@dataclass(frozen=True)
class LawCase(Case):
    """A case of a likelihood learner on data from a named law (any observations, not counts).

    Parameters
    ----------
    name : str
    law : law object or mapping
        The data law, e.g. ``{"law": "laplace", "scale": 1.0}`` or a regression design
        ``{"law": "regression", "coef": [1.0, -0.5], "noise": "gaussian"}``
        (:func:`zeta_theory.families.law_from_spec`).
    model : learner object, name or mapping
        The likelihood learner (``fit``/``logpdf``), or a reference learner's spec such as
        ``{"name": "gaussian"}`` (:func:`zeta_theory.families.learner_from_spec`).
    k, n, deltas
        As for :class:`Case`; ``n - k`` must be at least the learner's ``n_min`` when it has one.
    claims : sequence of str, optional
        Case-level claims that require the tag ``likelihood``; default all of them
        (:func:`likelihood_claim_names`).

    ``p`` is not used (a placeholder); ``is_dirichlet`` is False and ``get_learner()`` is the model.
    """

    p: tuple[float, ...] = (1.0,)
    law: Any = None
    model: Any = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.law is None:
            raise ValueError(f"case {self.name!r}: law=None; a LawCase needs a data law, e.g. {{'law': 'gaussian'}}")
        if self.model is None:
            raise ValueError(f"case {self.name!r}: model=None; a LawCase needs a likelihood learner")
        if self.learner is not None or self.estimator is not None:
            raise ValueError("a LawCase takes its learner as model=; learner and estimator must be None")
        object.__setattr__(self, "law", law_from_spec(self.law))
        object.__setattr__(self, "model", check_likelihood_learner(learner_from_spec(self.model), "model"))
        claims = self.claims
        object.__setattr__(self, "claims", None)
        super().__post_init__()
        if claims is not None:
            if isinstance(claims, str | bytes) or not hasattr(claims, "__iter__"):
                raise TypeError(f"claims={short_repr(claims)} must be a list of claim names")
            allowed = likelihood_claim_names()
            names = check_claim_names(claims, "claims", level="case")
            bad = [c for c in names if c not in allowed]
            if bad:
                raise ValueError(
                    f"claims: {bad[0]!r} is a claim about count data; a case with a data law takes "
                    f"{', '.join(allowed) or 'no claims'}"
                )
            object.__setattr__(self, "claims", names)
        need = self.n_min
        if self.n[0] - self.k < need:
            raise ValueError(
                f"n={self.n[0]} with k={self.k} leaves n - k = {self.n[0] - self.k} observations in D^{{-k}}; "
                f"{self.model!r} needs at least {need} on {self.law!r}"
            )

    @property
    def n_min(self) -> int:
        """The fewest observations the learner's leave-one-out fit needs (its ``n_min``, or
        ``n_min_for(p)`` for a regression learner; 2 when it says nothing)."""
        fn = getattr(self.model, "n_min_for", None)
        if callable(fn):
            return int(fn(getattr(self.law, "p", 1)))
        return int(getattr(self.model, "n_min", 2))

    def get_learner(self):
        return self.model

    @property
    def is_dirichlet(self) -> bool:
        return False

    @property
    def learner_is_dirichlet(self) -> bool:
        return False

    @property
    def kc1_applies(self) -> bool:
        return False

    @property
    def claim_list(self) -> tuple[str, ...]:
        return likelihood_claim_names() if self.claims is None else self.claims

    def covers(self, claim: str) -> bool:
        return claim in self.claim_list

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "law": self.law.spec() if callable(getattr(self.law, "spec", None)) else safe_repr(self.law),
            "learner": safe_repr(self.model),
            "k": self.k,
            "n": list(self.n),
            "claims": list(self.claim_list),
            "deltas": list(self.deltas),
        }


@dataclass(frozen=True)
class Budget:
    """How much work a check may do.

    ``max_enumeration``: largest number of (head, tail) count pairs enumerated exactly; beyond
    it the sampler uses ``mc_replicates`` Monte-Carlo datasets. ``alpha``: the error level of a
    Monte-Carlo "fails" (family-wise over the n grid of a check, and Holm over the checks of a run).
    ``search_examples``: hypothesis examples per claim in the counterexample search.
    """

    name: str
    mc_replicates: int
    max_enumeration: int
    search_examples: int
    alpha: float = 0.01
    chunk: int = 200_000


BUDGETS = {
    "quick": Budget("quick", mc_replicates=40_000, max_enumeration=1_000_000, search_examples=30),
    "standard": Budget("standard", mc_replicates=400_000, max_enumeration=5_000_000, search_examples=200),
    "full": Budget("full", mc_replicates=4_000_000, max_enumeration=20_000_000, search_examples=2000),
}


def get_budget(budget: str | Budget) -> Budget:
    if isinstance(budget, Budget):
        return budget
    if budget not in BUDGETS:
        raise ValueError(f"budget={budget!r} must be one of {', '.join(map(repr, BUDGETS))}")
    return BUDGETS[budget]


def builtin_cases() -> list[Case]:
    """The built-in table run by ``zeta-verify`` with no arguments.

    Chosen to span regimes where the bounds hold comfortably and where they are known to be
    fragile (near-degenerate p, small n, sparse support, small priors).
    """
    return [
        Case("uniform3-a1-k2", p=(1 / 3, 1 / 3, 1 / 3), prior=1.0, k=2, n=(3, 5, 8, 12, 20, 32, 50, 80, 128)),
        Case("skewed3-a1-k5", p=(0.7, 0.2, 0.1), prior=1.0, k=5, n=(6, 8, 12, 20, 32, 50, 80, 128, 200)),
        Case(
            "neardeg2-a0.5-k2", p=(0.95, 0.05), prior=0.5, k=2, n=(3, 4, 6, 8, 12, 16, 24, 32, 64, 128, 256, 512, 1024)
        ),
        Case("sparse4-a0.1-k3", p=(0.6, 0.4, 0.0, 0.0), prior=0.1, k=3, n=(4, 6, 10, 16, 25, 40, 64, 100)),
        Case("paper4-a1-k10", p=(0.4, 0.3, 0.2, 0.1), prior=1.0, k=10, n=(11, 15, 20, 30, 50, 80, 130, 200, 400)),
        Case("binary-a0.05-k1", p=(0.5, 0.5), prior=0.05, k=1, n=(2, 3, 4, 6, 10, 16, 30, 60, 120)),
    ]


class _ExpectedFailures(Mapping[tuple[str, str], str]):
    """A read-only view of the registry: ``(case name, claim) -> reason`` from every claim's
    ``Claim.expected_failures``."""

    def _all(self) -> dict[tuple[str, str], str]:
        from verify.claims.registry import all_claims  # the registry's modules import this one

        return {(case, c.name): why for c in all_claims() for case, why in c.expected_failures.items()}

    def __getitem__(self, key: tuple[str, str]) -> str:
        return self._all()[key]

    def __iter__(self) -> Iterator[tuple[str, str]]:
        return iter(self._all())

    def __len__(self) -> int:
        return len(self._all())


#: Checks of the built-in table (:func:`builtin_cases`) that fail on purpose: ``(case name, claim)
#: -> why the paper's bound does not hold there`` (each claim's ``Claim.expected_failures``). The
#: table includes regimes where the bounds are known to be fragile; these are the cells where the
#: quick suite finds them broken. The reports mark such a ``fails`` as expected (a check listed here
#: that holds, or a ``fails`` not listed here, is shown plainly). Only the built-in cases themselves
#: match (:func:`expected_failure`).
EXPECTED_FAILURES: Mapping[tuple[str, str], str] = _ExpectedFailures()


def expected_failure(case: Case | dict, claim: str) -> str | None:
    """Why ``claim`` is expected to fail on ``case`` (a :class:`Case` or a check record's
    ``case`` dict), or None. Only a case equal to the built-in case of that name (same content,
    the paper's Dirichlet learner) matches: a case file that reuses a built-in name does not."""
    name = case.name if isinstance(case, Case) else case.get("name") if isinstance(case, dict) else None
    reason = EXPECTED_FAILURES.get((name, claim)) if isinstance(name, str) else None
    if reason is None:
        return None
    builtin = next((c for c in builtin_cases() if c.name == name), None)
    if builtin is None:
        return None
    got = case.to_dict() if isinstance(case, Case) else case
    want = builtin.to_dict()
    same = all(got.get(k) == want[k] for k in ("name", "p", "prior", "k", "n", "deltas", "learner"))
    return reason if same else None


def parse_case(table: Any, index: int = 0) -> Case:
    """A :class:`Case` from one ``[[case]]`` table; ValueError/TypeError naming the problem."""
    where = f"case #{index + 1}"
    if not isinstance(table, dict):
        raise ValueError(f"{where} must be a table")
    if "law" in table:
        return _parse_law_case(table, where, index)
    unknown = [key for key in table if key not in CASE_KEYS]
    if unknown:
        raise ValueError(f"{where}: unknown key {unknown[0]!r} (allowed: {', '.join(CASE_KEYS)})")
    missing = [key for key in ("p", "k", "n") if key not in table]
    if missing:
        raise ValueError(f"{where}: missing key {missing[0]!r}")
    kwargs = dict(table)
    kwargs.setdefault("name", f"case{index + 1}")
    kwargs.setdefault("prior", 1.0)
    for key in ("p", "n", "claims", "deltas"):
        if key in kwargs and not isinstance(kwargs[key], list):
            raise ValueError(f"{where}: {key}={kwargs[key]!r} must be a list")
    for key in ("p", "n", "claims", "deltas"):
        if key in kwargs:
            kwargs[key] = tuple(kwargs[key])
    if isinstance(kwargs.get("prior"), list):
        kwargs["prior"] = tuple(kwargs["prior"])
    try:
        return Case(**kwargs)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{where} ({kwargs.get('name')}): {exc}") from None


def _parse_law_case(table: dict, where: str, index: int) -> LawCase:
    """A :class:`LawCase` from a ``[[case]]`` table with a ``law`` key (and a ``learner``)."""
    unknown = [key for key in table if key not in LAW_CASE_KEYS]
    if unknown:
        raise ValueError(f"{where}: unknown key {unknown[0]!r} (a case with a law allows: {', '.join(LAW_CASE_KEYS)})")
    missing = [key for key in ("law", "learner", "k", "n") if key not in table]
    if missing:
        raise ValueError(f"{where}: missing key {missing[0]!r}")
    kwargs = dict(table)
    kwargs.setdefault("name", f"case{index + 1}")
    kwargs["model"] = kwargs.pop("learner")
    for key in ("n", "claims", "deltas"):
        if key in kwargs:
            if not isinstance(kwargs[key], list):
                raise ValueError(f"{where}: {key}={kwargs[key]!r} must be a list")
            kwargs[key] = tuple(kwargs[key])
    try:
        return LawCase(**kwargs)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{where} ({kwargs.get('name')}): {exc}") from None


def load_cases(path: str | Path) -> list[Case]:
    """Read a TOML case file: an array of ``[[case]]`` tables."""
    path = Path(path)
    check_regular_file(path, "cases", max_bytes=MAX_CASE_FILE_BYTES)
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_CASE_FILE_BYTES + 1)
    except FileNotFoundError:
        raise ValueError(f"cases={str(path)!r}: no such file") from None
    except OSError as exc:
        raise ValueError(f"cases={str(path)!r}: cannot read ({exc.strerror})") from None
    if len(data) > MAX_CASE_FILE_BYTES:
        raise ValueError(f"cases={str(path)!r}: larger than {MAX_CASE_FILE_BYTES} bytes")
    try:
        doc = tomllib.loads(data.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"cases={str(path)!r}: malformed TOML ({exc})") from None
    except RecursionError:
        raise ValueError(f"cases={str(path)!r}: malformed TOML (nested too deeply)") from None
    extra = [key for key in doc if key != "case"]
    if extra:
        raise ValueError(f"cases={str(path)!r}: unknown top-level key {extra[0]!r} (expected [[case]] tables)")
    tables = doc.get("case")
    if not isinstance(tables, list) or not tables:
        raise ValueError(f"cases={str(path)!r}: no [[case]] tables")
    cases = [parse_case(t, i) for i, t in enumerate(tables)]
    names = [c.name for c in cases]
    dup = [x for x in names if names.count(x) > 1]
    if dup:
        raise ValueError(f"cases={str(path)!r}: duplicate case name {dup[0]!r}")
    return cases
