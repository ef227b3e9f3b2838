"""The claim registry: every claim the toolkit checks is one :class:`Claim` object registered here.

Every consumer reads the registry and nothing else: the case table (which claims a case may name),
the runner (what to run, per case or once per run), the counterexample search, the report (column
order, the statistic's description, per-check notes), the figures, ``check_learner`` and the pytest
plugin. Adding a claim is one module::

    from verify.claims.api import CheckResult, claim_check
    from verify.claims.registry import Claim, register_claim

    @claim_check
    def check_mine(case, *, budget, cache) -> CheckResult:
        ...  # gather rows from cache.get(n), fit, then a pure decide step

    register_claim(Claim(name="mine", statement="...", statistic="...", check=check_mine))

after which ``zeta-verify lemmas --import mymodule --claim mine`` runs it, and it appears in
results.json, report.md and (with ``figures``) the plots. A package can also register claims at
start-up through the entry-point group ``zeta_verify.claims`` (each entry point names a module, a
:class:`Claim` or a callable returning claims; it is loaded the first time the registry is read).

The built-in claims (Lemma 1, eqs. 11-12, Lemma 2, Lemma 3, Lemma 4, then the claims of the
experiments, ``exp1a`` ... ``exp3b``) are registered by :mod:`verify.claims.builtin` in that
order; the registry's order is the report's order.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import math
import os
import re
import types
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from verify.claims.guard import UserCodeError, user_code, user_code_error
from zeta_theory.learners import DirichletLearner
from zeta_theory.tags import BOOLEAN_TAGS, TAG_HELP, get_tags

__all__ = [
    "CAPABILITIES",
    "ENTRY_POINT_GROUP",
    "LEARNER_CASE_FAMILIES",
    "REPLACE_BUILTIN_ENV",
    "Claim",
    "EntryPointWarning",
    "Kind",
    "Level",
    "add_claim",
    "all_claims",
    "check_claim_names",
    "claim_names",
    "get_claim",
    "is_builtin_claim",
    "learner_capabilities",
    "register_claim",
    "unregister_claim",
]

ENTRY_POINT_GROUP = "zeta_verify.claims"

#: What a claim may require of the object it is checked on (``Claim.requires``): the boolean
#: capability tags of :class:`zeta_theory.tags.Tags`, read from the object by
#: :func:`zeta_theory.tags.get_tags` (``predict``: the ``Learner`` protocol; ``estimate``: the
#: progress-estimator protocol; ``closed_form_loo``; ``dirichlet_closed_forms``: the closed forms of
#: the core ``DirichletLearner`` apply; ``has_loss``; ``has_learner``; ``batched``).
CAPABILITIES = BOOLEAN_TAGS

#: The families of default cases of ``check_learner`` (``Claim.learner_cases``): ``rate``, the
#: ``rate-*`` cases on long geometric n grids; ``calib``, the ``calib-*`` cases from n = 32 on.
LEARNER_CASE_FAMILIES = ("rate", "calib")

Level = Literal["case", "run", "experiment"]
Kind = Literal["rate", "bound", "other"]

_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


@dataclass(frozen=True)
class Claim:
    """One claim of the paper (or of a user), with everything the toolkit needs to check it.

    Parameters
    ----------
    name : str
        Short identifier (lower case, digits, underscores): ``--claim NAME``, column of the report.
    statement : str
        The claim in words (report.md).
    statistic : str
        What the headline statistic of a check is (report.md, "Statistic: ...").
    check : callable
        ``level="case"``: ``check(case, *, budget, rng=None, cache=None) -> CheckResult`` on one
        :class:`~verify.cases.Case` (``cache`` is the case's shared
        :class:`~verify.samplers.SampleCache`). ``level="run"``: ``check(case=None, *, budget,
        rng=None, executor=None) -> CheckResult`` on the claim's own problems.
    level : "case", "run" or "experiment"
        Checked on every case of the table, once per run of ``zeta-verify lemmas``, or by
        ``zeta-verify experiments`` on the experiments' curves (``check(results, cfg_by_exp, *,
        metric, confidence, bootstrap, rng) -> dict | None``, see
        :func:`verify.claims.experiments.score_claim`).
    default : bool
        Part of the default suite (``zeta-verify`` with no ``--claim``). Run-level claims that
        simulate agents are not.
    requires : frozenset of str
        Capability tags (:data:`CAPABILITIES`) the object under test must have
        (:func:`zeta_theory.tags.get_tags`); on a learner or estimator without one the claim is
        skipped with a reason naming the missing tag (``check_learner``, ``check_estimator``).
    kind : "rate", "bound" or "other"
        ``rate``: a statement about how something decays in n (checked on a grid of n, which
        ``check_learner`` extends for large priors; searched on geometric grids ``n, 2n, ...,
        16n``); ``bound``: an inequality at each n (searched at single n, and again with n >= 3,
        since at n = 2 nu(D) = 0 for every dataset); ``other``: neither.
    searchable : bool
        The counterexample search (hypothesis, exact oracle) applies: the check must be decidable
        exactly on small cases of its ``kind``.
    figures : callable, optional
        ``figures(checks_by_claim) -> {kind: png bytes}``: drawn from the checks (as dicts) of one
        case, keyed by claim name; pure, so it can run on a worker.
    report_note : callable, optional
        ``report_note(check_dict) -> str``: the extra text of the check's row in report.md.
    sub_verdicts : callable, optional
        ``sub_verdicts(check_dict) -> {name: verdict}``: verdicts shown beside the main one, under
        the verdict tables of the terminal and report.md (Lemma 4: relative to R-MAX, the premise).
    run_in_runner : callable, optional
        Run-level claims: ``run_in_runner(out, budget, seed, executor, resume) -> check dict``,
        when the claim has tasks of its own to save and resume (Lemma 4); else the runner calls
        ``check`` once.
    learner_parts : tuple of str
        How ``check_learner`` reports the claim: one record per part (``("",)``: one record named
        after the claim; Lemma 1 has ``("rate", "constant")``).
    labels : mapping of str to str
        Short label of each part in ``check_learner``'s messages (key ``""`` for a claim of one
        part); a part without one is labelled by ``statement``.
    learner_cases : tuple of str
        The families of default cases (:data:`LEARNER_CASE_FAMILIES`) ``check_learner`` runs the
        claim on; default all.
    read_part : callable, optional
        ``read_part(result, part) -> LearnerReading`` (:mod:`verify.claims.api`): the verdict,
        statistic, bound, interval, n and text of one part of a result, for ``check_learner``'s
        records. Default (:func:`verify.claims.api.learner_reading`): the result's own verdict and
        numbers, the text ``"<statistic> = X (CI [a, b])"`` and no bound.
    violation : callable, optional
        ``violation(result) -> float`` for the counterexample search: a signed number, > 0 exactly
        when the check fails (larger is worse), <= 0 otherwise. Default: 1 when it fails, -1 when
        it holds, nan when it is inconclusive.
    violation_text : str
        What ``violation`` measures, in words (the search records it).
    applies_to : callable, optional
        ``applies_to(obj) -> str | None``: beyond ``requires``, why the claim does not apply to the
        learner or estimator ``obj`` (None when it does).
    expected_failures : mapping of str to str
        Built-in cases (:func:`verify.cases.builtin_cases`) on which the claim's bound is known not
        to hold: case name -> why (:data:`verify.cases.EXPECTED_FAILURES`; the reports mark such a
        ``fails`` as expected).
    calibration : callable, optional
        ``calibration() -> sequence of`` :class:`verify.claims.api.CalibrationFamily`: synthetic
        data sets whose truth is known, each run through the claim's verdict rule, so that
        :mod:`verify.calibration` (``zeta-verify calibrate``) measures the rule's rate of wrong
        decisions against its nominal level. None: the claim is not calibrated.
    experiment : int, optional
        ``level="experiment"``: the number of the experiment of ``zeta-verify experiments`` the
        claim scores (:attr:`verify.claims.experiment_specs.ExperimentSpec.claims` lists the claims
        of each experiment from this field).
    meta : mapping
        ``level="experiment"``: the claim's row in results.json's ``meta["claims"]`` (``id``,
        ``text`` with ``{change_at}`` filled in, ``agents``, ``kind``); missing keys default to the
        claim's name, its statement, no agents and its ``kind``.
    """

    name: str
    statement: str
    statistic: str
    check: Callable[..., Any]
    level: Level = "case"
    default: bool = True
    requires: frozenset[str] = field(default_factory=frozenset)
    kind: Kind = "other"
    searchable: bool = False
    figures: Callable[[Mapping[str, dict]], dict[str, bytes]] | None = None
    report_note: Callable[[dict], str] | None = None
    sub_verdicts: Callable[[dict], Mapping[str, str]] | None = None
    run_in_runner: Callable[..., dict] | None = None
    learner_parts: tuple[str, ...] = ("",)
    labels: Mapping[str, str] = field(default_factory=dict)
    learner_cases: tuple[str, ...] = LEARNER_CASE_FAMILIES
    read_part: Callable[[Any, str], Any] | None = None
    violation: Callable[[Any], float] | None = None
    violation_text: str = "1 if the check fails, -1 if it holds"
    applies_to: Callable[[Any], str | None] | None = None
    expected_failures: Mapping[str, str] = field(default_factory=dict)
    calibration: Callable[[], Sequence[Any]] | None = None
    experiment: int | None = None
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ValueError(
                f"name={self.name!r} must be a lower-case identifier (letters, digits, underscores, "
                "starting with a letter)"
            )
        for attr in ("statement", "statistic"):
            if not isinstance(getattr(self, attr), str) or not getattr(self, attr).strip():
                raise ValueError(f"{attr}={getattr(self, attr)!r} must be a non-empty string")
        if not callable(self.check):
            raise TypeError(f"check={self.check!r} must be callable")
        if self.level not in ("case", "run", "experiment"):
            raise ValueError(f"level={self.level!r} must be 'case', 'run' or 'experiment'")
        if self.kind not in ("rate", "bound", "other"):
            raise ValueError(f"kind={self.kind!r} must be 'rate', 'bound' or 'other'")
        if self.searchable and (self.level != "case" or self.kind == "other"):
            raise ValueError("searchable=True needs a case-level claim of kind 'rate' or 'bound'")
        req = frozenset(self.requires)
        unknown = sorted(req - set(CAPABILITIES))
        if unknown:
            raise ValueError(f"requires: unknown capability {unknown[0]!r}; known are {', '.join(CAPABILITIES)}")
        object.__setattr__(self, "requires", req)
        for attr in (
            "figures",
            "report_note",
            "sub_verdicts",
            "run_in_runner",
            "read_part",
            "violation",
            "applies_to",
            "calibration",
        ):
            v = getattr(self, attr)
            if v is not None and not callable(v):
                raise TypeError(f"{attr}={v!r} must be callable or None")
        parts = tuple(self.learner_parts)
        if not parts or not all(isinstance(p, str) for p in parts):
            raise ValueError(f"learner_parts={self.learner_parts!r} must be a non-empty tuple of strings")
        object.__setattr__(self, "learner_parts", parts)
        if not isinstance(self.labels, Mapping) or not all(
            isinstance(k, str) and isinstance(v, str) and v.strip() for k, v in self.labels.items()
        ):
            raise TypeError(f"labels={self.labels!r} must map parts to non-empty strings")
        stray = sorted(set(self.labels) - set(parts))
        if stray:
            raise ValueError(f"labels: {stray[0]!r} is not a part of the claim (learner_parts={parts!r})")
        object.__setattr__(self, "labels", dict(self.labels))
        families = tuple(self.learner_cases)
        bad = sorted(set(families) - set(LEARNER_CASE_FAMILIES))
        if bad or not families:
            raise ValueError(
                f"learner_cases={self.learner_cases!r} must name some of {', '.join(LEARNER_CASE_FAMILIES)}"
            )
        object.__setattr__(self, "learner_cases", families)
        if not isinstance(self.expected_failures, Mapping) or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in self.expected_failures.items()
        ):
            raise TypeError(f"expected_failures={self.expected_failures!r} must map case names to reasons")
        object.__setattr__(self, "expected_failures", dict(self.expected_failures))
        if not isinstance(self.violation_text, str) or not self.violation_text.strip():
            raise ValueError(f"violation_text={self.violation_text!r} must be a non-empty string")
        if self.experiment is not None and (
            isinstance(self.experiment, bool) or not isinstance(self.experiment, int) or self.experiment < 1
        ):
            raise ValueError(f"experiment={self.experiment!r} must be None or an experiment number >= 1")
        if not isinstance(self.meta, Mapping) or not all(isinstance(k, str) for k in self.meta):
            raise TypeError(f"meta={self.meta!r} must be a mapping with string keys")
        object.__setattr__(self, "meta", dict(self.meta))

    def label(self, part: str = "") -> str:
        """The short label of ``part`` (``labels``), else the claim's statement."""
        return self.labels.get(part) or self.statement

    def violation_size(self, result: Any) -> float:
        """:attr:`violation` of ``result`` (default 1 / -1 / nan by its verdict), set to 0 when it is
        positive but the check did not fail (inside the bound up to the check's tolerance)."""
        if self.violation is None:
            return {"fails": 1.0, "holds": -1.0}.get(result.verdict, math.nan)
        v = float(self.violation(result))
        if result.verdict != "fails" and v > 0:
            return 0.0
        return v

    def skip_reason(self, obj: Any, subject: str = "learner") -> str | None:
        """Why the claim does not apply to the learner or estimator ``obj`` (None when it does): the
        first tag of ``requires`` its tags lack, named, or the claim's own ``applies_to``."""
        tags = get_tags(obj).names()
        for tag in sorted(self.requires):
            if tag not in tags:
                return f"{self.name} needs the tag {tag} ({TAG_HELP[tag]}), which this {subject} does not have"
        return None if self.applies_to is None else self.applies_to(obj)


_REGISTRY: dict[str, Claim] = {}
_LOADED = {"builtin": False, "entry_points": False}


def _ensure_loaded() -> None:
    if not _LOADED["builtin"]:
        _LOADED["builtin"] = True
        importlib.import_module("verify.claims.builtin")
    if not _LOADED["entry_points"]:
        _LOADED["entry_points"] = True
        _load_entry_points()


#: Environment variable naming (comma-separated) the built-in claims an entry point may replace;
#: without it an entry point that registers a claim of a built-in name is refused with a warning.
REPLACE_BUILTIN_ENV = "ZETA_VERIFY_REPLACE_BUILTIN"

_BUILTIN_NAMES: set[str] = set()
_BUILTIN_CLAIMS: dict[str, Claim] = {}


class EntryPointWarning(UserWarning):
    """A ``zeta_verify.claims`` entry point that could not be used: it is skipped (disabled), the
    command goes on."""


def _load_entry_points() -> None:

    _BUILTIN_NAMES.update(_REGISTRY)
    _BUILTIN_CLAIMS.update(_REGISTRY)
    try:
        eps = list(importlib.metadata.entry_points(group=ENTRY_POINT_GROUP))
    except Exception as exc:  # broken installed metadata: no entry point, said once
        warnings.warn(
            f"cannot read the {ENTRY_POINT_GROUP} entry points ({exc}); none is loaded", EntryPointWarning, stacklevel=2
        )
        return
    for ep in eps:
        try:
            _load_entry_point(ep)
        except Exception as exc:
            label = f"entry point {getattr(ep, 'name', '?')!r} = {getattr(ep, 'value', '?')!r} of {ENTRY_POINT_GROUP}"
            why = exc if isinstance(exc, UserCodeError) else user_code_error(label, exc)
            warnings.warn(f"{why}; it is disabled", EntryPointWarning, stacklevel=2)


def _load_entry_point(ep: Any) -> None:
    """Load one entry point (a module, a Claim or a callable returning claims) and register its
    claims, all or none; UserCodeError naming it for anything wrong."""
    label = f"entry point {ep.name!r} = {ep.value!r} of {ENTRY_POINT_GROUP}"
    before = dict(_REGISTRY)
    try:
        with user_code():
            obj = ep.load()
            if isinstance(obj, Claim):
                claims: list[Any] = [obj]
            elif callable(obj) and not isinstance(obj, type):
                claims = list(obj() or ())
            elif isinstance(obj, types.ModuleType):
                claims = []  # a module: registering its claims was done by importing it
            else:
                raise TypeError(
                    f"it names a {type(obj).__name__}, not a Claim, a function returning claims or a module"
                )
    except Exception as exc:
        _REGISTRY.clear()
        _REGISTRY.update(before)
        raise user_code_error(label, exc) from None
    allowed = {n.strip() for n in os.environ.get(REPLACE_BUILTIN_ENV, "").split(",") if n.strip()}
    for claim in claims:
        if not isinstance(claim, Claim):
            raise UserCodeError(f"{label} gave {type(claim).__name__}, not a verify.claims.registry.Claim")
    # a module's own register_claim calls ran while it was imported: undo those of built-in names too
    replaced = [n for n in _BUILTIN_NAMES if before.get(n) is not _REGISTRY.get(n)]
    replaced += [c.name for c in claims if c.name in _BUILTIN_NAMES]
    refused = sorted(set(replaced) - allowed)
    if refused:
        _REGISTRY.clear()
        _REGISTRY.update(before)
        raise UserCodeError(
            f"{label} would replace the built-in claim {refused[0]!r}; set {REPLACE_BUILTIN_ENV}={refused[0]} to allow it"
        )
    for claim in claims:
        add_claim(claim, replace=True)


def register_claim(claim: Claim, *, replace: bool = False) -> Claim:
    """Add ``claim`` to the registry (after the claims already there) and return it.

    A name already registered raises ValueError unless ``replace=True`` (the new claim then takes
    the old one's place in the order).
    """
    _ensure_loaded()
    return add_claim(claim, replace=replace)


def add_claim(claim: Claim, *, replace: bool = False) -> Claim:
    """:func:`register_claim` without loading the built-in claims and entry points first (for
    :mod:`verify.claims.builtin` itself, which registers the built-ins in their order)."""
    if not isinstance(claim, Claim):
        raise TypeError(f"claim must be a verify.claims.registry.Claim, got {type(claim).__name__}")
    if claim.name in _REGISTRY and not replace:
        raise ValueError(f"claim {claim.name!r} is already registered (pass replace=True to replace it)")
    _REGISTRY[claim.name] = claim
    return claim


def unregister_claim(name: str) -> Claim:
    """Remove the claim called ``name`` from the registry and return it."""
    _ensure_loaded()
    if name not in _REGISTRY:
        raise ValueError(f"claim {name!r} is not registered; registered claims are {', '.join(_REGISTRY)}")
    return _REGISTRY.pop(name)


def get_claim(name: str) -> Claim:
    """The registered claim called ``name``; ValueError naming the known claims otherwise."""
    _ensure_loaded()
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(f"claim {name!r} is unknown; known claims are {', '.join(_REGISTRY)}") from None


def is_builtin_claim(name: str) -> bool:
    """Whether ``name`` is a claim of verify itself (registered by :mod:`verify.claims.builtin` and
    not replaced since): its checks are trusted code, a user's are checked (:func:`verify.claims.api.run_claim_check`)."""
    _ensure_loaded()
    claim = _REGISTRY.get(name)
    return claim is not None and name in _BUILTIN_NAMES and _BUILTIN_CLAIMS.get(name) is claim


def all_claims() -> tuple[Claim, ...]:
    """Every registered claim, in registry (report) order."""
    _ensure_loaded()
    return tuple(_REGISTRY.values())


def claim_names(*, level: Level | tuple[Level, ...] | None = None, default: bool | None = None) -> tuple[str, ...]:
    """Names of the registered claims, in order; filtered by ``level`` (one or several) and
    ``default`` when given."""
    levels = (level,) if isinstance(level, str) else level
    return tuple(
        c.name
        for c in all_claims()
        if (levels is None or c.level in levels) and (default is None or c.default == default)
    )


def learner_capabilities(learner: Any) -> frozenset[str]:
    """The :data:`CAPABILITIES` of ``learner``: the boolean tags it has
    (:func:`zeta_theory.tags.get_tags`); None: the default learner of a case (the core
    ``DirichletLearner``)."""
    if learner is None:
        learner = DirichletLearner()
    return get_tags(learner).names()


def check_claim_names(
    names: Iterable[str] | str, what: str = "claims", *, level: Level | tuple[Level, ...] | None = None
) -> tuple[str, ...]:
    """``names`` as a tuple of registered claim names (duplicates dropped, order kept).

    ValueError naming ``what`` and the unknown name (or the empty list); TypeError for a non-list.
    """
    if isinstance(names, str):
        names = (names,)
    try:
        names = tuple(names)
    except TypeError:
        raise TypeError(f"{what}={names!r} must be a list of claim names") from None
    known = claim_names(level=level)
    for c in names:
        if c not in known:
            raise ValueError(f"{what}: unknown claim {c!r}; known claims are {', '.join(known)}")
    if not names:
        raise ValueError(f"{what}=[] must name at least one claim")
    return tuple(dict.fromkeys(names))
