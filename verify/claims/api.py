"""The claim author's API: what a check returns, how its verdict is reached, and the rule for ``p_fail``.

A claim (:class:`verify.claims.registry.Claim`) has a check: a function of a case that returns a
:class:`CheckResult`. This module holds everything a check needs beyond the registry:

* :class:`CheckResult` and :class:`Decision`, keyword-only records with ``to_dict`` /
  ``from_dict`` (a plain-JSON round trip);
* :func:`claim_check`, a decorator that owns what every case-level check repeats: the budget
  (a name or a :class:`~verify.cases.Budget`), the random generator (None, a seed, a SeedSequence
  or a Generator) and the case's shared :class:`~verify.samplers.SampleCache`;
* :class:`LearnerReading`, how ``check_learner`` reads one part of a result (statistic, bound,
  text) when the claim says more than its defaults;
* :func:`apply_holm`, Holm's step-down correction across the checks of a run, with the rule for
  ``p_fail`` below.

The rule for ``p_fail``
-----------------------
``p_fail`` is the p-value of "the claim is violated": the probability, *when the claim holds*, that
the check's Monte-Carlo data would look at least as violating as they do; so the probability that a
Monte-Carlo check says ``fails`` on a claim that holds is at most its level when it says ``fails``
only for ``p_fail <= alpha``. A run (``zeta-verify lemmas``, ``check_learner``) corrects the
``fails`` across all its checks with Holm (:func:`apply_holm`), so that the probability of one or
more false ``fails`` in the whole run stays at most ``budget.alpha``:

* Holm applies only to the results that carry a p-value (``p_fail`` is a number); it counts them
  and no others.
* An exact result (``exact=True``: enumeration, closed forms) is never demoted: its ``fails`` is
  certain, whatever its ``p_fail`` (give 0, or nothing).
* A Monte-Carlo ``fails`` (``exact`` False or not given) without a p-value is refused: the
  :class:`CheckResult` raises ValueError naming ``p_fail``, since Holm could not weigh it and the
  run could not tell a real violation from sampling noise.
* A ``fails`` whose Holm-adjusted p-value is above ``alpha`` becomes ``inconclusive`` (with the
  reason), and loses its counterexample; ``holds`` and ``inconclusive`` are never changed.

A check that runs no test (it says ``holds`` or ``inconclusive`` only) leaves ``p_fail`` None.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, cast, overload

from verify.cases import Budget, Case, get_budget
from verify.claims.guard import UserCodeError, user_code, user_code_error
from verify.claims.registry import Claim, get_claim, is_builtin_claim
from verify.reporting.numbers import format_number
from verify.samplers import SampleCache
from verify.stats import holm

__all__ = [
    "TRUTHS",
    "VERDICTS",
    "CalibrationFamily",
    "CheckResult",
    "Decision",
    "LearnerReading",
    "apply_holm",
    "claim_check",
    "holm_outcome",
    "learner_reading",
    "prepare",
    "run_claim_check",
    "validate_result",
]

VERDICTS = ("holds", "fails", "inconclusive")


def _check_verdict(verdict: Any) -> None:
    if verdict not in VERDICTS:
        raise ValueError(f"verdict={verdict!r} must be one of {VERDICTS}")


def _check_p_fail(p_fail: Any) -> None:
    if p_fail is None:
        return
    if isinstance(p_fail, bool) or not isinstance(p_fail, int | float) or p_fail < 0.0 or p_fail > 1.0:
        raise ValueError(f"p_fail={p_fail!r} must be None or a probability in [0, 1]")


_RESULT_FIELDS = ("claim", "case", "verdict", "statistic", "ci", "details", "counterexample", "p_fail", "exact")
_RESULT_REQUIRED = 5


@dataclass(frozen=True, kw_only=True, init=False)
class CheckResult:
    """Outcome of one check on one case (keyword arguments only).

    Attributes
    ----------
    claim : str
        The name of a registered claim (:mod:`verify.claims.registry`).
    case : Case
    verdict : str
        ``"holds"``, ``"fails"`` or ``"inconclusive"``.
    statistic : float
        The claim's headline number (see the check's docstring).
    ci : (float, float)
        Its confidence interval (a point interval when exact).
    details : dict
        Everything else: per-n rows (``details["curves"]``), methods, reasons, sub-results.
    counterexample : dict or None
        When the verdict is ``fails``: the smallest failing configuration found in the case.
    p_fail : float or None
        p-value of "the claim is violated" (the module's rule): 0 or 1 when exact; None when the
        check runs no test. Holm across the checks of a run uses it.
    exact : bool or None
        True when the verdict is certain (exact data): a ``fails`` is then never demoted; False or
        None: Monte-Carlo or not said, so a ``fails`` needs ``p_fail``.

    Positional arguments (``claim, case, verdict, statistic, ci, details, counterexample,
    p_fail``, the order of earlier versions) are still accepted, with a DeprecationWarning.
    """

    claim: str
    case: Case
    verdict: str
    statistic: float
    ci: tuple[float, float]
    details: Mapping[str, Any] = field(default_factory=dict)
    counterexample: Mapping[str, Any] | None = None
    p_fail: float | None = None
    exact: bool | None = None

    @overload
    def __init__(
        self,
        *,
        claim: str,
        case: Case,
        verdict: str,
        statistic: float,
        ci: tuple[float, float],
        details: Mapping[str, Any] | None = ...,
        counterexample: Mapping[str, Any] | None = ...,
        p_fail: float | None = ...,
        exact: bool | None = ...,
    ) -> None: ...

    @overload
    def __init__(self, *args: Any, **kwargs: Any) -> None: ...

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        if args:
            warnings.warn(
                "CheckResult takes keyword arguments (claim=..., case=..., verdict=..., statistic=..., ci=...); "
                "positional arguments are deprecated",
                DeprecationWarning,
                stacklevel=2,
            )
            if len(args) > len(_RESULT_FIELDS):
                raise TypeError(f"CheckResult takes at most {len(_RESULT_FIELDS)} arguments, got {len(args)}")
            for name, value in zip(_RESULT_FIELDS, args):
                if name in kwargs:
                    raise TypeError(f"CheckResult got {name!r} both by position and by keyword")
                kwargs[name] = value
        unknown = sorted(set(kwargs) - set(_RESULT_FIELDS))
        if unknown:
            raise TypeError(
                f"CheckResult got an unknown argument {unknown[0]!r}; its fields are {', '.join(_RESULT_FIELDS)}"
            )
        missing = [name for name in _RESULT_FIELDS[:_RESULT_REQUIRED] if name not in kwargs]
        if missing:
            raise TypeError(f"CheckResult needs {', '.join(missing)}")
        kwargs.setdefault("details", {})
        if kwargs["details"] is None:
            kwargs["details"] = {}
        for name in _RESULT_FIELDS:
            object.__setattr__(self, name, kwargs.get(name))
        self.__post_init__()

    def __post_init__(self) -> None:
        _check_verdict(self.verdict)
        if not isinstance(self.claim, str):
            raise TypeError(f"claim={self.claim!r} must be a claim name (str)")
        _check_p_fail(self.p_fail)
        if self.exact not in (None, True, False):
            raise TypeError(f"exact={self.exact!r} must be True, False or None")
        if self.verdict == "fails" and self.p_fail is None and self.exact is not True:
            raise ValueError(
                f"claim {self.claim!r}: a Monte-Carlo 'fails' needs p_fail, the p-value of the violation (Holm's "
                "correction across the checks of a run weighs it); pass exact=True for a fail reached on exact data"
            )
        ci = tuple(self.ci)
        if len(ci) != 2:
            raise ValueError(f"ci={self.ci!r} must be a pair (low, high)")
        object.__setattr__(self, "ci", ci)

    def to_dict(self) -> dict[str, Any]:
        """The result as plain data (its case as ``Case.to_dict()``); ``exact`` only when set."""
        out = {
            "claim": self.claim,
            "case": self.case.to_dict(),
            "verdict": self.verdict,
            "statistic": self.statistic,
            "ci": list(self.ci),
            "p_fail": self.p_fail,
            "counterexample": self.counterexample,
            "details": dict(self.details),
        }
        if self.exact is not None:
            out["exact"] = self.exact
        return out

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any], case: Case | None = None) -> CheckResult:
        """The result of :meth:`to_dict` back (``case``: the case to attach; default rebuilt with
        the fields of ``doc["case"]``, with the default learner: a learner or estimator object is
        saved as its repr only)."""
        if not isinstance(doc, Mapping):
            raise TypeError(f"doc={doc!r} must be a mapping (a CheckResult.to_dict())")
        if case is None:
            case = _case_from_dict(doc["case"])
        ci = doc["ci"]
        return cls(
            claim=doc["claim"],
            case=case,
            verdict=doc["verdict"],
            statistic=float(doc["statistic"]),
            ci=(float(ci[0]), float(ci[1])),
            details=dict(doc.get("details") or {}),
            counterexample=doc.get("counterexample"),
            p_fail=None if doc.get("p_fail") is None else float(doc["p_fail"]),
            exact=doc.get("exact"),
        )


def _case_from_dict(d: Mapping[str, Any]) -> Case:
    prior = d.get("prior", 1.0)
    return Case(
        d["name"],
        p=tuple(d["p"]),
        prior=tuple(prior) if isinstance(prior, list | tuple) else prior,
        k=d.get("k", 1),
        n=tuple(d["n"]),
        claims=tuple(d["claims"]) if d.get("claims") is not None else None,
        deltas=tuple(d.get("deltas", (0.05, 0.1, 0.2))),
    )


@dataclass(frozen=True, kw_only=True)
class Decision:
    """A verdict reached from plain numbers by a ``decide_*`` function (the checks gather the
    numbers, these functions hold the verdict rules).

    Attributes
    ----------
    verdict : str
        ``"holds"``, ``"fails"`` or ``"inconclusive"``.
    reason : str or None
        Why, when there is more to say than the verdict (a check's ``details["reason"]``).
    p_fail : float
        p-value of "the claim is violated": 0 or 1 on exact data, 1 where the rule runs no test.
    adjusted : tuple of float
        Grid rules: each point's Holm-adjusted p-value; else empty.
    rejected : tuple of bool
        Grid rules: whether each point's violation is significant after Holm; else empty.
    notes : dict
        Numbers the rule weighed beyond its main inputs, for the check's ``details``.
    """

    verdict: str
    reason: str | None = None
    p_fail: float = 1.0
    adjusted: tuple[float, ...] = ()
    rejected: tuple[bool, ...] = ()
    notes: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _check_verdict(self.verdict)
        _check_p_fail(self.p_fail)
        object.__setattr__(self, "adjusted", tuple(float(a) for a in self.adjusted))
        object.__setattr__(self, "rejected", tuple(bool(r) for r in self.rejected))

    def to_dict(self) -> dict[str, Any]:
        return {
            "verdict": self.verdict,
            "reason": self.reason,
            "p_fail": self.p_fail,
            "adjusted": list(self.adjusted),
            "rejected": list(self.rejected),
            "notes": dict(self.notes),
        }

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any]) -> Decision:
        if not isinstance(doc, Mapping):
            raise TypeError(f"doc={doc!r} must be a mapping (a Decision.to_dict())")
        return cls(
            verdict=doc["verdict"],
            reason=doc.get("reason"),
            p_fail=float(doc.get("p_fail", 1.0)),
            adjusted=tuple(doc.get("adjusted", ())),
            rejected=tuple(doc.get("rejected", ())),
            notes=dict(doc.get("notes") or {}),
        )


@dataclass(frozen=True, kw_only=True)
class LearnerReading:
    """How ``check_learner`` reads one part of a claim's result (``Claim.read_part``).

    ``verdict``, ``reason``: the part's verdict and why; ``statistic``, ``bound``, ``ci``: its
    numbers; ``n``: the data sizes they are about; ``text``: "what = value (CI [a, b]) vs bound
    ..."; ``not_applicable``: set when the part does not apply to this learner (the record is
    skipped with this reason; ``text`` then says so); ``show_counterexample``: a failed record
    quotes the result's counterexample (False when the part's verdict is not the result's).
    """

    verdict: str
    statistic: float
    ci: tuple[float, float]
    n: tuple[int, ...]
    text: str
    bound: float = math.nan
    reason: str | None = None
    not_applicable: str | None = None
    show_counterexample: bool = True

    def __post_init__(self) -> None:
        _check_verdict(self.verdict)


def learner_reading(claim: Claim, result: CheckResult, part: str = "") -> LearnerReading:
    """How ``check_learner`` reads ``result`` for ``part`` of ``claim``: its ``read_part`` when it has
    one, else the result's verdict, statistic and interval on the case's n grid, with no bound and
    the text ``"<Claim.statistic> = X (CI [a, b])"``."""
    if claim.read_part is not None:
        reading = claim.read_part(result, part)
        if not isinstance(reading, LearnerReading):
            raise TypeError(f"claim {claim.name!r}: read_part returned {type(reading).__name__}, not a LearnerReading")
        return reading
    ci = (float(result.ci[0]), float(result.ci[1]))
    text = (
        f"{claim.statistic} = {format_number(result.statistic)} (CI [{format_number(ci[0])}, {format_number(ci[1])}])"
    )
    reason = result.details.get("reason")
    return LearnerReading(
        verdict=result.verdict,
        statistic=float(result.statistic),
        ci=ci,
        n=tuple(result.case.n),
        text=text,
        reason=reason if isinstance(reason, str) else None,
    )


def claim_check(func: Callable[..., CheckResult]) -> Callable[..., CheckResult]:
    """Make ``func(case, *, budget, cache)`` a case-level check ``check(case, *, budget="quick",
    rng=None, cache=None)``.

    The wrapper checks that ``case`` is a :class:`~verify.cases.Case` (TypeError), resolves
    ``budget`` (a name or a Budget) to a :class:`~verify.cases.Budget` and, when no ``cache`` is
    given, builds the case's :class:`~verify.samplers.SampleCache` from ``rng`` (None, a seed, a
    SeedSequence or a Generator; each n draws from its own child generator). ``func`` receives the
    Budget and the cache; inside a run, the runner passes the case's shared cache.
    """

    def check(case: Case, *, budget: str | Budget = "quick", rng: Any = None, cache: SampleCache | None = None):
        b, c = prepare(case, budget, rng, cache)
        return func(case, budget=b, cache=c)

    functools.update_wrapper(check, func)
    vars(check).pop("__wrapped__", None)  # its signature is the wrapper's, not func's
    return check


def prepare(case: Case, budget: str | Budget, rng: Any, cache: SampleCache | None) -> tuple[Budget, SampleCache]:
    """The Budget and SampleCache of a case-level check (what :func:`claim_check` does)."""
    if not isinstance(case, Case):
        raise TypeError(f"case={case!r} must be a verify.cases.Case")
    b = get_budget(budget)
    if cache is None:
        cache = SampleCache(case, b, rng)
    elif not isinstance(cache, SampleCache):
        raise TypeError(f"cache={cache!r} must be a verify.samplers.SampleCache or None")
    return b, cache


# ------------------------------------------------------------------------------------ user claims
def validate_result(result: Any, claim: str, where: str = "") -> CheckResult:
    """``result`` of the check of ``claim`` when it is a usable :class:`CheckResult`: the verdict
    one of :data:`VERDICTS`, the claim name ``claim``, a finite statistic unless the verdict is
    ``inconclusive``, ``p_fail`` None or in [0, 1]; :class:`~verify.claims.guard.UserCodeError`
    (a ValueError) naming the claim (and ``where``, e.g. the case) otherwise."""
    label = f"claim {claim!r}" + (f" on {where}" if where else "")
    if not isinstance(result, CheckResult):
        raise UserCodeError(f"{label}: its check returned {type(result).__name__}, not a CheckResult")
    problem = None
    try:
        _check_verdict(result.verdict)
        _check_p_fail(result.p_fail)
    except ValueError as exc:
        problem = str(exc)
    if problem is None and result.claim != claim:
        problem = f"the result is labelled claim={result.claim!r}, not {claim!r}"
    if problem is None:
        try:
            stat = float(result.statistic)
        except (TypeError, ValueError):
            stat = math.nan
            if result.verdict == "inconclusive":
                problem = f"statistic={result.statistic!r} is not a number"
        if problem is None and not math.isfinite(stat) and result.verdict != "inconclusive":
            problem = f"statistic={result.statistic!r} with verdict {result.verdict!r} (a non-finite statistic can only be inconclusive)"
    if problem is not None:
        raise UserCodeError(f"{label}: its check returned an unusable result: {problem}")
    return result


def run_claim_check(claim: Claim, case: Case | None, **kwargs: Any) -> CheckResult:
    """``claim.check(case, **kwargs)`` through the user-code boundary: a built-in claim's check is
    called as it is; a user claim's (:func:`verify.claims.registry.is_builtin_claim` False) runs in
    :func:`~verify.claims.guard.user_code`, any exception (``SystemExit`` included) becoming a
    :class:`~verify.claims.guard.UserCodeError` naming the claim and the case, and its result is
    checked by :func:`validate_result`."""
    if is_builtin_claim(claim.name) and get_claim(claim.name) is claim:
        return claim.check(case, **kwargs)
    where = "" if case is None else f"case {getattr(case, 'name', case)!r}"
    try:
        with user_code():
            result = claim.check(case, **kwargs)
    except Exception as exc:
        raise user_code_error(
            f"claim {claim.name!r}" + (f" on {where}" if where else "") + ": its check", exc
        ) from None
    return validate_result(result, claim.name, where)


# ------------------------------------------------------------------------------------ Holm
def holm_outcome(
    verdict: str, rejected: bool, adjusted_p: float, n_checks: int, alpha: float
) -> tuple[str, str | None]:
    """One check's verdict after Holm over ``n_checks`` checks: a "fails" whose adjusted p-value
    is not rejected becomes "inconclusive" (returned with the reason); anything else stays."""
    if verdict == "fails" and not rejected:
        return "inconclusive", (
            f"violation not significant after Holm over {n_checks} checks (adjusted p={adjusted_p:.3g} > {alpha})"
        )
    return verdict, None


def _get(check: Any, key: str) -> Any:
    if isinstance(check, CheckResult):
        return getattr(check, key)
    return check.get(key)


def _p_value(check: Any) -> float | None:
    """The p-value a check carries (None: none, or not a number)."""
    p = _get(check, "p_fail")
    if isinstance(p, bool) or not isinstance(p, int | float):
        return None
    return float(p)


def _refuse_unweighable(check: Any) -> None:
    if _get(check, "verdict") == "fails" and _p_value(check) is None and _get(check, "exact") is not True:
        raise ValueError(
            f"claim {_get(check, 'claim')!r}: a Monte-Carlo 'fails' without p_fail cannot be corrected across the "
            "checks of a run; give its CheckResult p_fail (the p-value of the violation), or exact=True"
        )


def apply_holm(checks: Sequence[Any], alpha: float) -> list:
    """Holm over the ``p_fail`` of the checks of a run, by the module's rule: only the checks that
    carry a p-value are counted and may be demoted; an exact ``fails`` (``exact=True``) never is; a
    Monte-Carlo ``fails`` without a p-value raises ValueError naming ``p_fail``. A demoted check
    loses its counterexample and says why in its ``details["reason"]``.

    ``checks``: :class:`CheckResult` objects (their ``details`` gain ``holm_adjusted_p_fail`` and
    ``verdict_before_holm``) or check records as in results.json (dicts, which gain the two keys at
    the top level); the same kind is returned. A check without a p-value gains
    ``holm_adjusted_p_fail`` None.
    """
    checks = list(checks)
    if not checks:
        return checks
    for c in checks:
        _refuse_unweighable(c)
    tested = [i for i, c in enumerate(checks) if _p_value(c) is not None]
    reject, adj = (
        holm([cast(float, _p_value(checks[i])) for i in tested], alpha, statsmodels=True) if tested else ((), ())
    )
    by_index = {i: (bool(r), float(a)) for i, r, a in zip(tested, reject, adj)}
    out: list = []
    for i, c in enumerate(checks):
        before = _get(c, "verdict")
        rej, a = by_index.get(i, (True, None))
        verdict, reason = before, None
        if a is not None and _get(c, "exact") is not True:
            verdict, reason = holm_outcome(before, rej, a, len(tested), alpha)
        if isinstance(c, CheckResult):
            details = dict(c.details, holm_adjusted_p_fail=a, verdict_before_holm=before)
            counter = c.counterexample
            if reason is not None:
                details["reason"], counter = reason, None
            out.append(dataclasses.replace(c, verdict=verdict, details=details, counterexample=counter))
        else:
            rec = dict(c, verdict_before_holm=before, holm_adjusted_p_fail=a)
            rec["verdict"] = verdict
            if reason is not None:
                rec["details"], rec["counterexample"] = (
                    dict(cast("dict[str, Any]", rec["details"]), reason=reason),
                    None,
                )
            out.append(rec)
    return out


#: What a calibration family's synthetic truth can be.
TRUTHS = ("holds", "fails")


@dataclass(frozen=True, kw_only=True)
class CalibrationFamily:
    """Synthetic data whose truth is known, for measuring a verdict rule's error rates.

    ``simulate(rng)`` draws one synthetic data set (from ``rng``, a :class:`numpy.random.Generator`)
    whose truth is ``truth`` and returns the verdict (``"holds"``, ``"fails"`` or
    ``"inconclusive"``) that the claim's rule reaches on it. A *wrong decision* is a verdict that is
    decisive and not the truth: a false ``holds`` on a family whose truth is ``"fails"``, a false
    ``fails`` on one whose truth is ``"holds"``; ``inconclusive`` is never wrong (it costs power).
    :mod:`verify.calibration` runs a family many times and compares its rate of wrong decisions,
    with an exact binomial interval, against ``nominal``, the rate the rule promises at most.

    Parameters
    ----------
    name : str
        Unique among the claim's families, e.g. ``"power-law, quick grid"``.
    claim : str
        The claim (registry name) whose rule is calibrated.
    truth : "holds" or "fails"
        What the synthetic data make true.
    nominal : float
        The rule's promised bound on the rate of wrong decisions on this family, in (0, 1).
    simulate : callable
        ``simulate(rng) -> verdict``, pure but for ``rng``.
    effect : float, optional
        The effect size of the family (distance from the claim's boundary, in the units of
        ``effect_name``) for power curves; None for a family at the boundary.
    effect_name : str
        What ``effect`` measures.
    rule : str
        Which verdict of the claim the family calibrates (``"main"``, or a sub-verdict's name).
    """

    name: str
    claim: str
    truth: str
    nominal: float
    simulate: Callable[[Any], str]
    effect: float | None = None
    effect_name: str = ""
    rule: str = "main"

    def __post_init__(self) -> None:
        for attr in ("name", "claim", "rule"):
            v = getattr(self, attr)
            if not isinstance(v, str) or not v.strip():
                raise ValueError(f"{attr}={v!r} must be a non-empty string")
        if self.truth not in TRUTHS:
            raise ValueError(f"truth={self.truth!r} must be one of {TRUTHS}")
        nominal = self.nominal
        if isinstance(nominal, bool) or not isinstance(nominal, int | float) or not 0.0 < nominal < 1.0:
            raise ValueError(f"nominal={nominal!r} must be a probability in (0, 1)")
        if not callable(self.simulate):
            raise TypeError(f"simulate={self.simulate!r} must be callable")
        if self.effect is not None and (
            isinstance(self.effect, bool) or not isinstance(self.effect, int | float) or not math.isfinite(self.effect)
        ):
            raise ValueError(f"effect={self.effect!r} must be None or a finite number")

    def wrong(self, verdict: str) -> bool:
        """Whether ``verdict`` is a wrong decision on this family (decisive, and not the truth)."""
        _check_verdict(verdict)
        return verdict != "inconclusive" and verdict != self.truth
