"""Validate your own learner against the paper's lemmas: :func:`check_learner`.

In the spirit of scikit-learn's ``check_estimator``: a learner is any object with
``predict(counts)`` over the last axis (the core ``Learner`` protocol; ``loo_losses`` is optional,
the core refits from ``predict`` otherwise). :func:`learner_checks` lists small named checks, each
callable alone; :func:`check_learner` runs them all and returns one :class:`LearnerCheckStatus`
per check, ``passed``, ``failed``, ``xfail`` or ``skipped``.

Two kinds of check:

* **contract** (``claim="api"``): ``predict`` keeps the shape, returns finite probabilities that sum
  to 1, gives a batch the same answers as its rows one by one, is deterministic and leaves its
  input alone; a learner's own ``loo_losses``, when it has one, equals the leave-one-out refit from
  ``predict`` (eq. 6).
* **lemma** checks (``claim`` a case-level claim of :mod:`verify.claims.registry`): verify's ``check_<claim>`` on
  a table of cases (:func:`default_learner_cases`) with the learner in the case. The rate part of
  Lemma 1 (``lemma1_rate``: the exponent of ``|<zeta_hat>|`` in n) applies to every learner; the
  constant ``k*C1`` (``lemma1_constant``) is the Dirichlet learner's closed form and is *skipped*
  for any other learner, with that reason.

Verdicts map to statuses: ``holds`` -> passed, ``fails`` -> failed, ``inconclusive`` -> skipped
(with the check's reason: the check could not tell at this budget; it never counts as a pass of a
refuted claim nor as a failure). Monte-Carlo failures are corrected with Holm over all lemma checks
of the run (exact failures always stay). The default cases are evaluated exactly (enumeration of
the count vectors), so for them the verdicts are deterministic.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import re
import warnings
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from verify.cases import Budget, Case, LawCase, get_budget, likelihood_claim_names, load_cases
from verify.claims.api import CheckResult, apply_holm, learner_reading, run_claim_check
from verify.claims.guard import UserCodeError, UserCodeExit, user_code
from verify.claims.lemmas import PRIOR_N_FACTOR
from verify.claims.registry import all_claims, claim_names, get_claim
from verify.reporting.numbers import format_number
from verify.running.execution import derive_seed, root_seed
from verify.running.progress import track
from verify.running.store import TaskStore, from_jsonable, to_jsonable
from verify.samplers import SampleCache
from zeta_theory import generic_loo_losses
from zeta_theory.families import (
    CategoricalLaw,
    CategoricalLearner,
    GaussianLaw,
    LaplaceLaw,
    LinearGaussianLearner,
    PoissonLaw,
    PoissonLearner,
    RegressionLaw,
    law_from_spec,
)
from zeta_theory.learners import check_learner_object
from zeta_theory.likelihood import check_likelihood_learner, check_loo_against_refit, refit_loo_logpdf
from zeta_theory.tags import get_tags
from zeta_theory.validation import safe_repr, short_repr

__all__ = [
    "API_CHECKS",
    "LIKELIHOOD_API_CHECKS",
    "LIKELIHOOD_GRID",
    "STATUSES",
    "LearnerCheck",
    "LearnerCheckError",
    "LearnerCheckInterrupted",
    "LearnerCheckStatus",
    "LearnerCheckWarning",
    "UserCodeExit",
    "check_learner",
    "decided_summary",
    "default_learner_cases",
    "default_likelihood_cases",
    "default_likelihood_laws",
    "learner_checks",
    "learner_claim_names",
    "likelihood_learner_checks",
    "supported_sizes",
    "undecided_lemma_checks",
    "user_code",
]

STATUSES = ("passed", "failed", "xfail", "skipped")


#: claims accepted by ``check_learner(claims=...)``: the contract checks and the paper's claims.
def learner_claim_names() -> tuple[str, ...]:
    """What ``check_learner`` can check: ``"api"`` (the learner protocol) and every case-level
    claim of the registry."""
    return ("api", *claim_names(level="case"))


_ON_FAIL = ("raise", "warn", None)


class LearnerCheckError(AssertionError):
    """Raised by ``check_learner(on_fail="raise")``; ``.statuses`` holds every record."""

    def __init__(self, message: str, statuses: Sequence[LearnerCheckStatus] = ()):
        super().__init__(message)
        self.statuses = list(statuses)


class LearnerCheckInterrupted(KeyboardInterrupt):
    """Raised by :func:`check_learner` on Ctrl-C: ``.statuses`` holds the records of the checks that
    finished (Holm over those only), so an interrupted run loses nothing it had finished."""

    def __init__(self, statuses: Sequence[LearnerCheckStatus] = ()):
        super().__init__(f"interrupted after {len(statuses)} finished checks")
        self.statuses = list(statuses)


class LearnerCheckWarning(UserWarning):
    """Issued by ``check_learner(on_fail="warn")`` when a check fails."""


@dataclass(frozen=True)
class LearnerCheckStatus:
    """The outcome of one check of one learner.

    Attributes
    ----------
    check : str
        The check's name, e.g. ``"check_predict_simplex"`` or ``"lemma1_rate[rate-binary]"``.
    claim : str
        ``"api"`` or a case-level claim of the registry.
    status : str
        ``"passed"``, ``"failed"``, ``"xfail"`` (failed as declared in ``expected_failures``) or
        ``"skipped"`` (not applicable, or inconclusive at this budget; see ``reason``).
    message : str
        One line naming the claim, the observed statistic, the bound, n and the seed.
    case : str or None
        Name of the case for lemma checks.
    verdict : str or None
        The check's verdict (``holds``, ``fails``, ``inconclusive``) for lemma checks.
    statistic, bound : float
        The observed headline number and the bound it is compared with.
    ci : (float, float)
    n : tuple of int
        The data sizes the statistic is about.
    seed : int
        Root seed of the run (``check_learner(..., rng=seed)`` reproduces it).
    reason : str or None
        Why skipped / expected to fail / failed, when there is more to say.
    applicable : bool
        False for a lemma check that does not apply to the object under test (skipped by a
        capability tag, or a part of a claim that is another learner's closed form, such as
        ``lemma1_constant``): such a check is not *undecided* and ``strict`` does not count it.
    result : CheckResult or None
        The check's full result (details, curves, counterexample) for lemma checks.
    resumed : bool
        True when ``result`` was reused from a task store (``check_learner(store=..., resume=True)``)
        rather than computed in this run; not part of :meth:`to_dict`.
    """

    check: str
    claim: str
    status: str
    message: str
    case: str | None = None
    verdict: str | None = None
    statistic: float = math.nan
    bound: float = math.nan
    ci: tuple[float, float] = (math.nan, math.nan)
    n: tuple[int, ...] = ()
    seed: int | None = None
    reason: str | None = None
    result: Any = field(default=None, repr=False, compare=False)
    resumed: bool = field(default=False, repr=False, compare=False)
    applicable: bool = True

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status={self.status!r} must be one of {STATUSES}")

    @property
    def passed(self) -> bool:
        return self.status == "passed"

    def to_dict(self) -> dict[str, Any]:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in ("result", "resumed")}
        d["n"], d["ci"] = list(self.n), list(self.ci)
        return d

    def __str__(self) -> str:
        return self.message


# ------------------------------------------------------------------------------------ cases
def supported_sizes(learner: Any, sizes: Iterable[int] = range(2, 9)) -> tuple[int, ...]:
    """The numbers of successors S for which ``learner.predict`` accepts ``(2, S)`` counts and keeps
    the shape (a learner with a length-S vector prior supports that S only)."""
    out = []
    for S in sizes:
        c = np.ones((2, S))
        c[1, 0] = 3
        try:
            with user_code(), np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                r = np.asarray(learner.predict(c))
        except Exception:
            continue
        if r.shape == c.shape:
            out.append(S)
    return tuple(out)


def default_learner_cases(budget: str | Budget = "quick", sizes: Iterable[int] | None = None) -> list[Case]:
    """The cases :func:`check_learner` runs when ``cases`` is None.

    Chosen so that every default case is evaluated *exactly* (by enumeration) within the budget's
    ``max_enumeration``, and to separate correct from broken learners:

    * ``rate-*`` (Lemma 1, Lemma 2, eqs. 11-12) on long geometric n grids: a skewed binary p
      (a data-ignoring learner is not accidentally right, a bias towards uniform shows), a nearly
      degenerate binary p (``(0.95, 0.05)``: far from uniform, so a small constant share of a wrong
      distribution leaves an error floor well above the sampling error), a p with a
      zero-probability successor (mass put off the support costs ``-log(1 - m) ~ m``, linear in
      the misplaced mass, so a pseudo-count ``a(n)`` must be ``O(1)`` there for the 1/n^2 rate)
      and a three-point p with full support. The cases with a support of two successors are
      cheap to enumerate at any n and run to n = 24576..40960, so that Lemma 2 sees a model error
      that stops decreasing at the 0.01 level.
    * ``calib-*`` (Lemma 3) from n = 32 on: Lemma 3 rests on the asymptotic normality of
      ``zeta_hat``; at smaller n it fails for the paper's own Dirichlet learner (for instance
      ``a = 0.1``, ``p = (0.9, 0.05, 0.05)``, ``n = 16``), which ``zeta-verify lemmas`` reports.

    ``sizes``: the numbers of successors the learner supports (:func:`supported_sizes`); the
    binary cases need S = 2, the others S = 3. A learner supporting neither gets the same
    distributions padded with zero-probability successors to its smallest S.

    Each case-level claim runs on the families its ``Claim.learner_cases`` names (``rate``,
    ``calib``; a claim registered without saying runs on both).
    """
    b = get_budget(budget)
    long = b.max_enumeration >= 3_000_000
    three_n = (5, 10, 20, 40, 80, 160, 320) + ((640, 1280) if long else ())
    rate = tuple(c.name for c in all_claims() if c.level == "case" and "rate" in c.learner_cases)
    calib = tuple(c.name for c in all_claims() if c.level == "case" and "calib" in c.learner_cases)
    calib_n = (32, 64, 128, 256)
    sizes = (2, 3) if sizes is None else tuple(sizes)
    cases: list[Case] = []
    if 2 in sizes:
        cases.append(Case("rate-binary", p=(0.8, 0.2), k=1, n=tuple(8 * 2**i for i in range(13)), claims=rate))
    if 2 in sizes:
        cases.append(Case("rate-skewed", p=(0.95, 0.05), k=1, n=tuple(20 * 2**i for i in range(12)), claims=rate))
    three = 3 if 3 in sizes else (min([s for s in sizes if s > 3], default=None) if 2 not in sizes else None)
    if three is not None:
        pad = (0.0,) * (three - 3)
        tag = "" if three == 3 else f"-S{three}"
        cases.append(
            Case(f"rate-sparse{tag}", p=(0.7, 0.3, 0.0) + pad, k=1, n=tuple(6 * 2**i for i in range(13)), claims=rate)
        )
        cases.append(Case(f"rate-three{tag}", p=(0.5, 0.3, 0.2) + pad, k=1, n=three_n, claims=rate))
    if 2 in sizes:
        cases.append(Case("calib-binary", p=(0.8, 0.2), k=2, n=calib_n, claims=calib))
    if three is not None:
        cases.append(Case(f"calib-sparse{tag}", p=(0.7, 0.3, 0.0) + pad, k=1, n=calib_n, claims=calib))
        cases.append(Case(f"calib-three{tag}", p=(0.5, 0.3, 0.2) + pad, k=2, n=calib_n, claims=calib))
    return cases


def _dirichlet_rate_cases(cases: list[Case], learner: Any, factor: float = 4 * PRIOR_N_FACTOR) -> list[Case]:
    """For the core Dirichlet learner Lemmas 1-2 use exact binomial marginals (O(n S) per n), so its
    rate grids can run until ``n >= factor * A`` (A = total pseudo-count): a large prior stays
    pre-asymptotic for ``n`` of the order of ``A`` (the checks' asymptotic range starts at
    ``PRIOR_N_FACTOR * A``; doubling up to four times that leaves at least 3 points in it), and a grid
    that ends there cannot judge a statement about ``n -> infinity``. eqs. 11-12 keep the case's
    own grid (pair enumeration). Applies to a learner with the tag ``dirichlet_closed_forms``."""
    if not get_tags(learner).dirichlet_closed_forms:
        return cases
    out = []
    for c in cases:
        rate = tuple(cl for cl in c.claim_list if get_claim(cl).kind == "rate")
        A = float(learner.pseudo_counts(c.S).sum())
        ns = list(c.n)
        while rate and ns[-1] < factor * A:
            ns.append(ns[-1] * 2)
        if not rate or len(ns) == len(c.n):
            out.append(c)
            continue
        out.append(dataclasses.replace(c, n=tuple(ns), claims=rate))
        rest = tuple(cl for cl in c.claim_list if cl not in rate)
        if rest:
            out.append(dataclasses.replace(c, claims=rest))
    return out


# ----------------------------------------------------------------------------- the checks
@dataclass(frozen=True)
class LearnerCheck:
    """One named check, callable alone: ``check(learner, budget=..., rng=...) -> LearnerCheckStatus``.

    ``part`` distinguishes the two halves of Lemma 1 (``"rate"``, ``"constant"``). ``subject``:
    what is under test, ``"learner"`` (:func:`check_learner`) or ``"estimator"``
    (:func:`verify.estimator_checks.check_estimator`); ``skip``: why a lemma check does not apply to
    it (then it is not computed and its record is ``skipped`` with that reason).
    """

    name: str
    claim: str
    case: Case | None = None
    part: str | None = None
    #: a contract check's function ``func(learner, rng, sizes) -> (statistic, bound, summary)``
    func: Callable[..., tuple[float, float, str]] | None = field(default=None, repr=False, compare=False)
    subject: str = "learner"
    skip: str | None = None
    #: the numbers of successors the object supports (contract checks; default :func:`supported_sizes`)
    sizes: Callable[[Any], tuple[int, ...]] | None = field(default=None, repr=False, compare=False)

    @property
    def lemma_case(self) -> Case:
        """The case of a lemma check (contract checks have none)."""
        if self.case is None:
            raise ValueError(f"check {self.name!r} is a contract check: it has no case")
        return self.case

    def __call__(self, learner: Any, *, budget: str | Budget = "quick", rng: Any = None) -> LearnerCheckStatus:
        seed = root_seed(rng)
        return _run_one(self, learner, get_budget(budget), seed, {})

    @property
    def base(self) -> str:
        return self.name.split("[", 1)[0]


def _case_rng(seed: int, case: Case) -> np.random.Generator:
    # independent of which checks run and in which order
    return np.random.default_rng(derive_seed(seed, case.name))


class _ContractFailure(Exception):
    def __init__(self, message: str, statistic: float = math.nan, bound: float = math.nan):
        super().__init__(message)
        self.statistic, self.bound = statistic, bound


class _ContractSkip(Exception):
    pass


def _probe_counts(rng: np.random.Generator, S: int, rows: int = 24) -> np.ndarray:
    """Count vectors with n >= 1: random small and large counts, point masses, zeros."""
    out: list[np.ndarray] = [
        rng.multinomial(int(rng.integers(1, 40)), rng.dirichlet(np.ones(S))).astype(np.float64) for _ in range(rows - 6)
    ]
    pm = np.zeros(S)
    pm[0] = 1
    out.append(pm)
    pm = np.zeros(S)
    pm[-1] = 17
    out.append(pm)
    out.append(np.ones(S))
    out.append(np.full(S, 1000.0))
    big = np.zeros(S)
    big[0], big[-1] = 10**6, 3
    out.append(big)
    out.append(np.arange(1, S + 1, dtype=float))
    return np.asarray(out, dtype=np.float64)


def _raised(exc: BaseException) -> str:
    """``"raised NAME: MESSAGE"`` for the learner's exception (its own name for a UserCodeExit)."""
    if isinstance(exc, UserCodeExit):
        return f"raised {exc}"[:208]
    return f"raised {type(exc).__name__}: {' '.join(str(exc).split())[:200]}"


def _predict(learner, counts) -> np.ndarray:
    return np.asarray(learner.predict(counts), dtype=np.float64)


def _contract_predict_shape(learner, rng, sizes):
    if not supported_sizes(learner):
        c = np.ones((2, 3))
        _predict(learner, c)  # raises: reported with the learner's own error
        raise _ContractFailure("predict does not return counts-shaped output for any S in 2..8 successors")
    for S in sizes:
        for shape in ((S,), (4, S), (2, 3, S)):
            c = rng.integers(0, 6, size=shape).astype(float)
            c[..., 0] += 1  # n >= 1
            out = _predict(learner, c)
            if out.shape != c.shape:
                raise _ContractFailure(
                    f"predict(counts of shape {c.shape}) returned shape {out.shape}; "
                    "it must return a distribution over the last axis, same shape"
                )
    return (
        math.nan,
        math.nan,
        (
            f"shapes (S,), (4, S), (2, 3, S) kept for S = {', '.join(map(str, sizes))} "
            f"(supported S in 2..8: {', '.join(map(str, supported_sizes(learner)))})"
        ),
    )


def _contract_predict_simplex(learner, rng, sizes):
    worst = 0.0
    raw = np.asarray(learner.predict(np.ones((1, sizes[0]))))
    # sums to 1 up to the precision of the learner's own float type (float32: ~1e-7)
    tol = max(1e-8, 64 * float(np.finfo(raw.dtype).eps)) if np.issubdtype(raw.dtype, np.floating) else 1e-8
    for S in sizes:
        c = _probe_counts(rng, S)
        out = _predict(learner, c)
        if not np.isfinite(out).all():
            i = int(np.argwhere(~np.isfinite(out))[0][0])
            raise _ContractFailure(f"predict({c[i].tolist()}) = {out[i].tolist()} is not finite")
        if (out < -1e-12).any():
            i = int(np.argwhere(out < -1e-12)[0][0])
            raise _ContractFailure(
                f"predict({c[i].tolist()}) = {out[i].tolist()} has a negative probability", float(out.min()), 0.0
            )
        dev = np.abs(out.sum(-1) - 1.0)
        if dev.max() > worst:
            worst = float(dev.max())
        if dev.max() > tol:
            i = int(np.argmax(dev))
            raise _ContractFailure(
                f"predict({c[i].tolist()}) sums to {float(out[i].sum())!r}, not 1 "
                f"(|sum - 1| = {format_number(dev[i], 3)} > {format_number(tol, 3)})",
                float(dev[i]),
                tol,
            )
    summary = f"max |sum - 1| = {format_number(worst, 3)} <= {format_number(tol, 3)} on {len(sizes) * 24} count vectors"
    return worst, tol, summary + " (n >= 1)"


def _contract_predict_batch(learner, rng, sizes):
    worst = 0.0
    for S in sizes:
        c = _probe_counts(rng, S, rows=12)
        batch = _predict(learner, c)
        rows = np.stack([_predict(learner, row) for row in c])
        d = float(np.max(np.abs(batch - rows)))
        worst = max(worst, d)
        if not np.allclose(batch, rows, rtol=1e-9, atol=1e-12):
            i = int(np.argmax(np.abs(batch - rows).max(-1)))
            raise _ContractFailure(
                f"predict of a batch differs from predict of its rows: row {c[i].tolist()} gives "
                f"{rows[i].tolist()} alone but {batch[i].tolist()} in the batch "
                "(the learner must treat leading axes as independent datasets)",
                d,
                1e-9,
            )
        c3 = c[:12].reshape(3, 4, S)
        b3 = _predict(learner, c3)
        d3 = float(np.max(np.abs(b3.reshape(12, S) - batch[:12])))
        worst = max(worst, d3)
        if not np.allclose(b3.reshape(12, S), batch[:12], rtol=1e-9, atol=1e-12):
            raise _ContractFailure(
                "predict of a (3, 4, S) batch differs from the same rows as a (12, S) batch", d3, 1e-9
            )
    return worst, 1e-9, f"batch and row-by-row predictions agree (max difference {format_number(worst, 3)})"


def _contract_predict_deterministic(learner, rng, sizes):
    c = _probe_counts(rng, sizes[0], rows=12)
    keep = c.copy()
    a = _predict(learner, c)
    if not np.array_equal(c, keep):
        raise _ContractFailure("predict modified its input counts in place")
    b = _predict(learner, c.copy())
    if not np.array_equal(a, b, equal_nan=True):
        d = float(np.nanmax(np.abs(a - b)))
        raise _ContractFailure(
            f"two calls of predict on the same counts differ (max difference {format_number(d, 3)}); "
            "the lemma checks need a deterministic learner",
            d,
            0.0,
        )
    return 0.0, 0.0, "same counts, same prediction; input left unchanged"


def _contract_loo_losses(learner, rng, sizes):

    fn = getattr(learner, "loo_losses", None)
    if not callable(fn):
        raise _ContractSkip(
            "the learner has no loo_losses; the core refits it from predict (eq. 6), "
            "so there is no closed form to check"
        )
    worst = 0.0
    for S in sizes:
        c = _probe_counts(rng, S)
        own = np.asarray(fn(c), dtype=np.float64)
        if own.shape != c.shape:
            raise _ContractFailure(f"loo_losses(counts of shape {c.shape}) returned shape {own.shape}")
        ref = generic_loo_losses(c, learner)
        present = c > 0
        a, b = own[present], ref[present]
        same_inf = np.isinf(a) & np.isinf(b) & (np.sign(a) == np.sign(b))
        fin = np.isfinite(a) & np.isfinite(b)
        bad = ~(same_inf | (fin & np.isclose(a, b, rtol=1e-7, atol=1e-9)))
        if fin.any():
            worst = max(worst, float(np.max(np.abs(a[fin] - b[fin]))))
        if bad.any():
            idx = np.argwhere(present)[int(np.flatnonzero(bad)[0])]
            i, j = int(idx[0]), int(idx[1])
            raise _ContractFailure(
                f"loo_losses({c[i].tolist()})[{j}] = {float(own[i, j])!r} but refitting predict without one sample of "
                f"successor {j} gives -log T_hat^-j(j) = {float(ref[i, j])!r} (eq. 6): the closed form is not "
                "leave-one-out",
                float(abs(own[i, j] - ref[i, j])) if np.isfinite(own[i, j] - ref[i, j]) else math.inf,
                1e-7,
            )
    return worst, 1e-7, f"loo_losses equal the refit from predict (max difference {format_number(worst, 3)})"


#: The contract checks: name -> function(learner, rng) -> (statistic, bound, summary).
API_CHECKS: dict[str, Callable] = {
    "check_predict_shape": _contract_predict_shape,
    "check_predict_simplex": _contract_predict_simplex,
    "check_predict_batch": _contract_predict_batch,
    "check_predict_deterministic": _contract_predict_deterministic,
    "check_loo_losses": _contract_loo_losses,
}

#: The label of the contract checks' records (a claim's records are labelled by ``Claim.label``).
_API_LABEL = "Learner protocol"


def _label(claim: str, part: str = "") -> str:
    return get_claim(claim).label(part)


def _check_claims(claims) -> tuple[str, ...]:
    known = learner_claim_names()
    if claims is None:
        return known
    if isinstance(claims, str):
        claims = (claims,)
    claims = tuple(claims)
    for c in claims:
        if c not in known:
            raise ValueError(f"claims: unknown claim {c!r}; known claims are {', '.join(known)}")
    if not claims:
        raise ValueError("claims=[] must name at least one claim")
    return tuple(dict.fromkeys(claims))


def _with_learner(case: Case, learner: Any, subject: str = "learner") -> Case:
    if isinstance(case, LawCase):
        return dataclasses.replace(case, model=learner)
    if subject == "estimator":
        return dataclasses.replace(case, learner=None, estimator=learner)
    return dataclasses.replace(case, learner=learner)


def learner_checks(
    learner: Any = None,
    *,
    claims: Iterable[str] | None = None,
    cases: Sequence[Case] | Case | str | os.PathLike[str] | None = None,
    budget: str | Budget = "quick",
) -> list[LearnerCheck]:
    """The checks :func:`check_learner` runs, in order (contract checks first).

    ``cases``: :class:`~verify.cases.Case` objects (their ``learner`` is replaced by the learner
    under test; their ``claims`` select which lemma checks run on them), a TOML path, or None for
    :func:`default_learner_cases`. A likelihood learner (tag ``likelihood``: ``fit``/``logpdf``) gets
    :func:`likelihood_learner_checks`; a count learner the claims that do not require that tag.
    """
    if learner is not None and get_tags(learner).likelihood:
        return likelihood_learner_checks(learner, claims=claims, cases=cases, budget=budget)
    default_claims = claims is None
    claims = _check_claims(claims)
    if default_claims:
        claims = tuple(c for c in claims if c not in likelihood_claim_names())
    table: list[Case]
    if cases is None:
        sizes = supported_sizes(learner) if learner is not None else None
        table = default_learner_cases(budget, sizes if sizes else None)
        if learner is not None and get_tags(learner).dirichlet_closed_forms:
            table = _dirichlet_rate_cases(table, learner)
    else:
        table = _given_cases(cases)
    out: list[LearnerCheck] = []
    if "api" in claims:
        out += [LearnerCheck(name, "api", func=fn) for name, fn in API_CHECKS.items()]
    skip = None if learner is None else (lambda claim: get_claim(claim).skip_reason(learner, "learner"))
    out += _lemma_check_list(table, claims, "learner", skip)
    return out


def _given_cases(cases: Sequence[Case] | Case | str | os.PathLike[str]) -> list[Case]:
    """The case table of a ``cases`` argument that is not None: a TOML path, a Case or cases."""

    if isinstance(cases, (str, bytes)) or hasattr(cases, "__fspath__"):
        return load_cases(cases)  # type: ignore[arg-type]  # a path; load_cases names a bad one
    if isinstance(cases, Case):
        return [cases]
    table = list(cases)  # any iterable of cases, checked below
    for c in table:
        if not isinstance(c, Case):
            raise TypeError(f"cases must hold verify.cases.Case objects, got {short_repr(c)}")
    names = [c.name for c in table]
    dup = [x for x in names if names.count(x) > 1]
    if dup:
        raise ValueError(f"cases: duplicate case name {dup[0]!r}")
    return table


def _lemma_check_list(
    table: Sequence[Case],
    claims: tuple[str, ...],
    subject: str = "learner",
    skip: Callable[[str], str | None] | None = None,
) -> list[LearnerCheck]:
    """One lemma check per case, claim it covers (of ``claims``) and part; ``skip(claim)`` the
    reason a claim does not apply to the object under test, or None."""
    out = []
    for case in table:
        for cl in claim_names(level="case"):
            if cl not in claims or not case.covers(cl):
                continue
            why = skip(cl) if skip is not None else None
            for part in get_claim(cl).learner_parts:
                name = f"{cl}_{part}[{case.name}]" if part else f"{cl}[{case.name}]"
                out.append(LearnerCheck(name, cl, case, part or None, subject=subject, skip=why))
    return out


# ----------------------------------------------------------------------------- running


def _ns(ns) -> str:
    ns = list(ns)
    if not ns:
        return "-"
    if len(ns) <= 3:
        return ",".join(map(str, ns))
    return f"{ns[0]}..{ns[-1]} ({len(ns)} points)"


def _status_from_result(chk: LearnerCheck, res, seed: int) -> LearnerCheckStatus:
    """The record of one part of a lemma check, read by its claim (:func:`~verify.claims.api.learner_reading`)."""
    r = learner_reading(get_claim(chk.claim), res, chk.part or "")
    where = f"case {chk.lemma_case.name}, n={_ns(r.n)}, {res.details.get('method', '?')}, seed={seed}"
    label = _label(chk.claim, chk.part or "")
    if r.not_applicable is not None:
        return LearnerCheckStatus(
            chk.name,
            chk.claim,
            "skipped",
            f"{chk.name} skipped: {label}: not applicable: {r.text}; {where}",
            chk.lemma_case.name,
            "inconclusive",
            math.nan,
            math.nan,
            (math.nan, math.nan),
            tuple(chk.lemma_case.n),
            seed,
            r.not_applicable,
            res,
            applicable=False,
        )
    verdict, reason = r.verdict, r.reason
    status = {"holds": "passed", "fails": "failed", "inconclusive": "skipped"}[verdict]
    word = {"passed": "passed", "failed": "FAILED", "skipped": "skipped (inconclusive)"}[status]
    msg = f"{chk.name} {word}: {label}: {r.text}; {where}"
    if reason and status != "passed":
        msg += f"; {reason}"
    if status == "failed" and res.counterexample and r.show_counterexample:
        ce = dict(to_jsonable(res.counterexample))
        if not res.case.is_dirichlet:
            ce.pop("prior", None)  # the case's prior is not this learner's
        msg += f"; counterexample {ce}"
    return LearnerCheckStatus(
        chk.name,
        chk.claim,
        status,
        msg,
        chk.lemma_case.name,
        verdict,
        float(r.statistic),
        float(r.bound),
        (float(r.ci[0]), float(r.ci[1])),
        tuple(int(x) for x in r.n),
        seed,
        reason,
        res,
    )


def _run_contract(chk: LearnerCheck, learner, seed: int) -> LearnerCheckStatus:
    rng = np.random.default_rng(derive_seed(seed, chk.name))
    label = _API_LABEL if chk.subject == "learner" else "Estimator protocol"
    sup = (chk.sizes or supported_sizes)(learner)
    sizes = tuple(S for S in (2, 3, 5) if S in sup) or sup[:3] or (2, 3, 5)
    if chk.func is None:
        raise ValueError(f"check {chk.name!r} is not a contract check")
    try:
        with user_code(), np.errstate(all="ignore"):
            stat, bound, summary = chk.func(learner, rng, sizes)
    except _ContractSkip as exc:
        return LearnerCheckStatus(
            chk.name, "api", "skipped", f"{chk.name} skipped: {exc}; seed={seed}", seed=seed, reason=str(exc)
        )
    except _ContractFailure as exc:
        return LearnerCheckStatus(
            chk.name,
            "api",
            "failed",
            f"{chk.name} FAILED: {label}: {exc}; seed={seed}",
            statistic=exc.statistic,
            bound=exc.bound,
            seed=seed,
            reason=str(exc),
        )
    except Exception as exc:  # a learner that raises fails the contract
        reason = f"{'predict' if chk.subject == 'learner' else 'estimate'} {_raised(exc)}"
        return LearnerCheckStatus(
            chk.name, "api", "failed", f"{chk.name} FAILED: {label}: {reason}; seed={seed}", seed=seed, reason=reason
        )
    return LearnerCheckStatus(
        chk.name,
        "api",
        "passed",
        f"{chk.name} passed: {label}: {summary}; seed={seed}",
        statistic=stat,
        bound=bound,
        seed=seed,
    )


def _learner_text(learner: Any) -> str:
    """How a saved lemma result identifies its learner: ``repr(learner)`` with memory addresses
    (`` at 0x...``) removed, so that an object without its own ``__repr__`` is identified by its
    class (its attributes are not seen: give a learner with parameters a ``__repr__`` that shows
    them); the type's qualified name when ``repr`` raises."""
    text = safe_repr(learner)
    if "; repr raised " in text:
        text = f"{type(learner).__module__}.{type(learner).__qualname__}"
    return re.sub(r" at 0x[0-9a-fA-F]+", "", text)


def _task_key(case: Case, claim: str) -> tuple[str, ...]:
    """The task-store key of the raw result of ``claim`` on ``case``: its name, the claim and n
    (first, last and a digest of the whole grid, so a long grid keeps the file name short)."""

    digest = hashlib.sha256(",".join(map(str, case.n)).encode()).hexdigest()[:8]
    return (case.name[:60], claim, f"n{case.n[0]}-{case.n[-1]}", digest)


def _task_settings(chk: LearnerCheck, learner_id: str, budget: Budget, seed: int) -> dict[str, Any]:
    """Everything the raw result of a lemma check depends on (the store adds format and version)."""
    case = dataclasses.replace(chk.lemma_case, learner=None).to_dict()
    case.pop("learner")  # the learner under test is ``learner``
    return {"learner": learner_id, "case": case, "claim": chk.claim, "budget": dataclasses.asdict(budget), "seed": seed}


def _encode_result(res) -> dict[str, Any]:
    """A CheckResult as saved (its case is the run's own, rebuilt on resume)."""
    return {
        "claim": res.claim,
        "verdict": res.verdict,
        "statistic": res.statistic,
        "ci": list(res.ci),
        "p_fail": res.p_fail,
        "exact": res.exact,
        "counterexample": res.counterexample,
        "details": dict(res.details),
    }


def _decode_result(doc: Any, claim: str, case: Case):
    """A saved result back into a CheckResult on ``case`` (the case with the learner under test);
    ValueError/TypeError/KeyError on malformed contents (the store then recomputes it)."""
    doc = from_jsonable(doc)
    if not isinstance(doc, dict) or doc["claim"] != claim:
        raise ValueError("not a saved result of this claim")
    number = (int, float)
    stat, ci, p_fail = doc["statistic"], doc["ci"], doc["p_fail"]
    if not (
        isinstance(stat, number)
        and isinstance(ci, list)
        and len(ci) == 2
        and all(isinstance(x, number) for x in ci)
        and (p_fail is None or isinstance(p_fail, number))
        and isinstance(doc["details"], dict)
        and (doc["counterexample"] is None or isinstance(doc["counterexample"], dict))
        and isinstance(doc["verdict"], str)
    ):
        raise ValueError("malformed saved result")
    return CheckResult(
        claim=claim,
        case=case,
        verdict=doc["verdict"],  # CheckResult rejects an unknown verdict (ValueError)
        statistic=float(stat),
        ci=(float(ci[0]), float(ci[1])),
        details=doc["details"],
        counterexample=doc["counterexample"],
        p_fail=p_fail,
        exact=doc.get("exact"),
    )


@dataclass
class _Saving:
    """Where :func:`check_learner` saves (and, with ``resume``, reuses) raw lemma results."""

    store: TaskStore
    resume: bool
    learner_id: str
    resumed: set = field(default_factory=set)


def _raw_lemma(chk: LearnerCheck, learner, budget: Budget, seed: int, caches: dict, saving: _Saving | None = None):
    """The claim's CheckResult (or the exception) of a lemma check; shares a cache per case.

    With ``saving``: a result is reused from its store when ``saving.resume`` and its saved
    settings match (its memo key then joins ``saving.resumed``), and every new result is saved
    as it finishes; an exception of the learner is never saved."""

    case = _with_learner(chk.lemma_case, learner, chk.subject)
    memo_key = ("result", chk.lemma_case.name, chk.lemma_case.n, chk.claim)
    if memo_key in caches:
        return caches[memo_key]
    if saving is not None:
        task, settings = _task_key(chk.lemma_case, chk.claim), _task_settings(chk, saving.learner_id, budget, seed)
        if saving.resume:
            found = saving.store.load(task, settings, lambda doc: _decode_result(doc, chk.claim, case))
            if found is not None:
                caches[memo_key] = found
                saving.resumed.add(memo_key)
                return found
    key = (chk.lemma_case.name, chk.lemma_case.n)
    if key not in caches:
        caches[key] = SampleCache(case, budget, _case_rng(seed, chk.lemma_case))
    try:
        with user_code(), np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            # a user claim's check is guarded and its result validated (UserCodeError naming the claim)
            caches[memo_key] = run_claim_check(get_claim(chk.claim), case, budget=budget, cache=caches[key])
    except Exception as exc:  # the learner (or a user claim) broke the computation: a failure, with the cause
        caches[memo_key] = exc
    else:
        if saving is not None:
            saving.store.save(task, settings, _encode_result(caches[memo_key]))
    return caches[memo_key]


def _exception_status(chk: LearnerCheck, exc: Exception, seed: int) -> LearnerCheckStatus:
    reason = _raised(exc)
    what = f"computing it with this learner {reason}"
    if isinstance(exc, UserCodeError):  # names the user claim whose check raised or returned an unusable result
        what = " ".join(str(exc).split())[:300]
    return LearnerCheckStatus(
        chk.name,
        chk.claim,
        "failed",
        f"{chk.name} FAILED: {what}; case {chk.lemma_case.name}, n={_ns(chk.lemma_case.n)}, seed={seed}",
        chk.lemma_case.name,
        None,
        n=tuple(chk.lemma_case.n),
        seed=seed,
        reason=reason,
    )


def _run_one(chk: LearnerCheck, learner, budget: Budget, seed: int, caches: dict) -> LearnerCheckStatus:
    if chk.claim == "api":
        return _run_contract(chk, learner, seed)
    if chk.skip is not None:
        return _skip_status(chk, seed)
    res = _raw_lemma(chk, learner, budget, seed, caches)
    if isinstance(res, Exception):
        return _exception_status(chk, res, seed)
    return _status_from_result(chk, res, seed)


def _skip_status(chk: LearnerCheck, seed: int) -> LearnerCheckStatus:
    """The record of a lemma check that does not apply to the object under test (``chk.skip``)."""
    return LearnerCheckStatus(
        chk.name,
        chk.claim,
        "skipped",
        f"{chk.name} skipped: {_label(chk.claim, chk.part or '')}: not applicable: {chk.skip}; "
        f"case {chk.lemma_case.name}, seed={seed}",
        chk.lemma_case.name,
        None,
        n=tuple(chk.lemma_case.n),
        seed=seed,
        reason=chk.skip,
        applicable=False,
    )


def _match_expected(expected: Mapping[str, str] | None, checks: list[LearnerCheck]) -> dict[str, str]:
    """check name -> reason; a key may be a full check name, its base name or a claim."""
    if not expected:
        return {}
    if not isinstance(expected, Mapping):
        raise TypeError(f"expected_failures={short_repr(expected)} must map check names to reasons")
    out: dict[str, str] = {}
    known = _known_check_bases()
    for key, reason in expected.items():
        if not isinstance(key, str):
            raise TypeError(f"expected_failures: key {short_repr(key)} must be a check name (str)")
        hits = [c.name for c in checks if key in (c.name, c.base, c.claim)]
        base = key.split("[", 1)[0]
        if not hits and base not in known and not base.startswith("check_"):
            raise ValueError(
                f"expected_failures: {key!r} matches no check; checks of this run are "
                f"{', '.join(c.name for c in checks)}; other checks are {', '.join(sorted(known))}"
            )
        for h in hits:
            out.setdefault(h, str(reason))
    return out


def _known_check_bases() -> set[str]:
    """Every check base name a run may have, whether or not this run has it (beside any contract
    check, ``check_*``): the learner's contract checks, the case-level claims and their parts (``lemma1_rate``, ``lemma1_constant``)."""
    out = set(API_CHECKS) | {"api"}
    for cl in claim_names(level="case"):
        out.add(cl)
        out.update(f"{cl}_{part}" for part in get_claim(cl).learner_parts if part)
    return out


def check_learner(
    learner: Any,
    *,
    claims: Iterable[str] | None = None,
    cases: Sequence[Case] | str | None = None,
    budget: str | Budget = "quick",
    rng: Any = None,
    on_fail: str | None = "raise",
    expected_failures: Mapping[str, str] | None = None,
    store: TaskStore | None = None,
    resume: bool = False,
    strict: bool = False,
) -> list[LearnerCheckStatus]:
    """Run every applicable check on ``learner`` and return one status record per check.

    Parameters
    ----------
    learner : object
        Anything with ``predict(counts)`` over the last axis (the ``Learner`` protocol); an
        optional ``loo_losses(counts)`` is checked against the refit from ``predict``.
    claims : iterable of str, optional
        Subset of :func:`learner_claim_names` (``"api"`` and the registry's case-level claims); default all.
    cases : sequence of Case, path to a TOML case file, or None
        Default :func:`default_learner_cases` (all evaluated exactly at every budget).
    budget : {"quick", "standard", "full"} or Budget
    rng : None, int, SeedSequence or Generator
        Root of every random draw. The integer seed actually used is in every record and message.
    on_fail : {"raise", "warn", None}
        With failures: raise :class:`LearnerCheckError` (an ``AssertionError``) listing them, issue
        a :class:`LearnerCheckWarning`, or just return the records.
    expected_failures : mapping, optional
        Check name (full, e.g. ``"lemma3[calib-three]"``, base, e.g. ``"lemma3"``, or claim) to
        the reason it is expected to fail. Such a check that fails is ``xfail``; one that passes is
        ``passed`` and its message says it was expected to fail. Any check may be named, also one
        this run does not have (another ``claims`` selection or table of cases); a name that is no
        check at all raises ValueError.
    store : TaskStore, optional
        Save the raw result of every lemma check (the claim's CheckResult, one per case, n grid
        and claim) in this store as it finishes, so that an interrupted run keeps them. The
        settings of a saved result are everything it depends on: the learner (its ``repr`` with
        memory addresses `` at 0x...`` removed, so an object without a ``__repr__`` of its own is
        identified by its class alone: give a learner with parameters a ``__repr__`` that shows
        them; the type's qualified name when ``repr`` raises), the case (``to_dict()`` without its
        learner), the claim, the budget (all fields) and the root seed. A result the learner broke
        (an exception) is never saved. Default: nothing is saved.
    resume : bool
        With ``store``: reuse each saved result whose settings match (marked ``resumed`` in its
        records) and compute only the others; a saved file that is unreadable, of other
        settings or malformed is recomputed. Contract checks are cheap and always rerun, and Holm
        runs over the reused and new lemma results together, so a resumed run gives the statuses
        of an uninterrupted one.
    strict : bool
        Count the lemma checks that were not decided (``skipped`` because inconclusive at this
        budget; not the ones that do not apply, ``applicable`` False) as failures for ``on_fail``: the error or warning lists them
        beside the failed ones (:func:`undecided_lemma_checks`). Their records keep the status
        ``skipped``.

    Returns
    -------
    list of LearnerCheckStatus
    """

    if get_tags(learner).likelihood:
        check_likelihood_learner(learner)
    else:
        check_learner_object(learner)
    _check_run_options(on_fail, store, resume)
    budget = get_budget(budget)
    checks = learner_checks(learner, claims=claims, cases=cases, budget=budget)
    return _run_checks(learner, checks, budget, rng, on_fail, expected_failures, store, resume, strict)


def _check_run_options(on_fail: Any, store: Any, resume: bool) -> None:
    """The options shared by :func:`check_learner` and ``check_estimator``; ValueError/TypeError."""
    if on_fail not in _ON_FAIL:
        raise ValueError(f"on_fail={on_fail!r} must be 'raise', 'warn' or None")
    if store is not None and not isinstance(store, TaskStore):
        raise TypeError(f"store={short_repr(store)} must be a verify.running.store.TaskStore or None")
    if resume and store is None:
        raise ValueError("resume=True needs a store")


def _run_checks(
    learner: Any,
    checks: list[LearnerCheck],
    budget: Budget,
    rng: Any,
    on_fail: str | None,
    expected_failures: Mapping[str, str] | None,
    store: TaskStore | None,
    resume: bool,
    strict: bool,
) -> list[LearnerCheckStatus]:
    """Run ``checks`` on ``learner`` (the object under test: a learner or an estimator, as the
    checks' ``subject`` says): the body of :func:`check_learner` after the checks are built."""
    seed = root_seed(rng)
    expected = _match_expected(expected_failures, checks)
    caches: dict = {}
    raw: dict[str, Any] = {}
    saving = None if store is None else _Saving(store, bool(resume), _learner_text(learner))
    interrupted = False
    try:
        lemma_checks = [c for c in checks if c.claim != "api" and c.skip is None]
        desc = f"{checks[0].subject} checks" if checks else "checks"
        for chk in track(lemma_checks, desc=desc, unit="check"):
            raw[chk.name] = _raw_lemma(chk, learner, budget, seed, caches, saving)
    except KeyboardInterrupt:  # keep the finished lemma checks; the learner is not called again
        interrupted = True
        checks = [c for c in checks if c.name in raw or c.skip is not None]
    # Holm across the Monte-Carlo lemma results of this run (exact failures have p = 0 and stay)
    results = {k: v for k, v in raw.items() if not isinstance(v, Exception)}
    uniq: dict[int, Any] = {}
    for r in results.values():
        uniq.setdefault(id(r), r)
    if uniq:
        corrected = dict(zip(uniq, apply_holm(list(uniq.values()), budget.alpha)))
        results = {k: corrected[id(v)] for k, v in results.items()}
    statuses = []
    for chk in checks:
        if chk.claim == "api":
            st = _run_contract(chk, learner, seed)
        elif chk.skip is not None:
            st = _skip_status(chk, seed)
        elif isinstance(raw[chk.name], Exception):
            st = _exception_status(chk, raw[chk.name], seed)
        else:
            st = _status_from_result(chk, results[chk.name], seed)
            if saving is not None and ("result", chk.lemma_case.name, chk.lemma_case.n, chk.claim) in saving.resumed:
                st = dataclasses.replace(st, resumed=True)
        if chk.name in expected:
            why = expected[chk.name]
            if st.status == "failed":
                st = dataclasses.replace(
                    st,
                    status="xfail",
                    message=st.message.replace(" FAILED:", " xfail:", 1) + f"; expected to fail: {why}",
                    reason=why,
                )
            else:
                st = dataclasses.replace(
                    st, message=st.message + f"; note: declared as an expected failure ({why}) but {st.status}"
                )
        statuses.append(st)
    if interrupted:
        raise LearnerCheckInterrupted(statuses)
    failed = [s for s in statuses if s.status == "failed"]
    undecided = undecided_lemma_checks(statuses) if strict else []
    if (failed or undecided) and on_fail is not None:
        head = (
            f"{len(failed)} of {len(statuses)} checks failed for {short_repr(learner, 80)} "
            f"(budget {budget.name}, seed {seed})"
            + (f"; strict: {len(undecided)} lemma checks not decided count as failures" if undecided else "")
            + ":"
        )
        failed = failed + undecided
        text = "\n".join([head] + [f"  - {s.message}" for s in failed])
        if on_fail == "raise":
            raise LearnerCheckError(text, statuses)
        warnings.warn(text, LearnerCheckWarning, stacklevel=2)
    return statuses


def undecided_lemma_checks(statuses: Sequence[LearnerCheckStatus]) -> list[LearnerCheckStatus]:
    """The lemma checks (not the contract checks) of ``statuses`` that were not decided: status
    ``skipped`` because inconclusive at this budget. A check that does not apply to the object
    under test (``applicable`` False: a missing capability tag, another learner's closed form) is
    not undecided: there is nothing to decide."""
    return [s for s in statuses if s.claim != "api" and s.status == "skipped" and s.applicable]


def _reason_key(s: LearnerCheckStatus) -> str:
    """A skip reason without the n grid it names (so that equal reasons group together)."""
    if s.reason:
        return re.sub(r" at n=[0-9,]+", "", s.reason).replace("; ", ", ").strip()
    return "inconclusive at this budget" if s.verdict == "inconclusive" else "not applicable"


def decided_summary(statuses: Sequence[LearnerCheckStatus], label: str = "the learner") -> tuple[int, int, str]:
    """``(decided, total, line)`` over the applicable lemma checks of ``statuses`` (the ones that do
    not apply are named in the line, not counted): how many were decided
    (passed, failed or xfail) and one line saying so, with the most common reasons of the rest,
    e.g. ``"a:B: 2 of 23 lemma checks decided; 21 skipped (8: ratio undefined; ...)"``."""
    lemma = [s for s in statuses if s.claim != "api" and s.applicable]
    undecided = undecided_lemma_checks(statuses)
    decided = len(lemma) - len(undecided)
    n_na = sum(1 for s in statuses if s.claim != "api" and not s.applicable)
    line = f"{label}: {decided} of {len(lemma)} lemma checks decided"
    if n_na:
        line += f" ({n_na} not applicable)"
    if undecided:
        counts = Counter(_reason_key(s) for s in undecided)
        top = [f"{n}: {reason if len(reason) <= 70 else reason[:67] + '...'}" for reason, n in counts.most_common(3)]
        if len(counts) > 3:
            top.append(f"{sum(n for _r, n in counts.most_common()[3:])} other")
        line += f"; {len(undecided)} skipped ({'; '.join(top)})"
    return decided, len(lemma), line


# ------------------------------------------------------------------ likelihood learners
#: The n grid of the default cases of a likelihood learner.
LIKELIHOOD_GRID = tuple(12 * 2**i for i in range(7))


def default_likelihood_laws(learner: Any) -> list[tuple[str, Any]]:
    """``(name, law)`` of the default cases of a likelihood learner: its ``default_laws`` attribute
    when it has one (a list of laws or law specs); by family for the reference learners (the
    Gaussian learner on Gaussian data of scale 2 and on misspecified Laplace data, Poisson counts,
    a regression design with two features, three categories); for any other learner of scalar
    observations (``obs_ndim`` 0, the default) a Gaussian and a Laplace law, of vector
    observations a regression design."""
    own = getattr(learner, "default_laws", None)
    if own is not None:
        laws = [law_from_spec(x) for x in own]
        return [(f"lik-{law.name}{i}" if i else f"lik-{law.name}", law) for i, law in enumerate(laws)]
    if isinstance(learner, PoissonLearner):
        return [("lik-poisson", PoissonLaw(3.0))]
    if isinstance(learner, LinearGaussianLearner) or getattr(learner, "obs_ndim", 0) == 1:
        return [("lik-regression", RegressionLaw())]
    if isinstance(learner, CategoricalLearner):
        return [("lik-categorical", CategoricalLaw((0.6, 0.3, 0.1) + (0.0,) * (learner.S - 3)))]
    return [("lik-gaussian", GaussianLaw(scale=2.0)), ("lik-laplace", LaplaceLaw())]


def default_likelihood_cases(learner: Any, budget: str | Budget = "quick") -> list[Case]:
    """The cases ``check_learner`` runs a likelihood learner on when ``cases`` is None: one per
    law of :func:`default_likelihood_laws`, ``k = 1``, n = 12..768 (every likelihood claim); n = 12..192
    for a learner without a closed-form ``loo_logpdf`` (refitting costs n fits per dataset)."""
    grid = LIKELIHOOD_GRID if callable(getattr(learner, "loo_logpdf", None)) else LIKELIHOOD_GRID[:5]
    return [LawCase(name, law=law, model=learner, k=1, n=grid) for name, law in default_likelihood_laws(learner)]


def _probe_data(learner: Any, rng: np.random.Generator, rows: int = 3, n: int = 9) -> np.ndarray:
    law = default_likelihood_laws(learner)[0][1]
    return np.asarray(law.sample(rng, (rows, n)), dtype=np.float64)


def _contract_fit_logpdf(learner, rng, sizes):
    x = _probe_data(learner, rng)
    out = np.asarray(learner.logpdf(learner.fit(x), x))
    if out.shape != x.shape[:2]:
        raise _ContractFailure(
            f"logpdf(fit(data), data) has shape {out.shape} for data of shape {x.shape}; expected {x.shape[:2]}"
        )
    if not np.isfinite(out).all():
        raise _ContractFailure("logpdf(fit(data), data) is not finite on data from the learner's default law")
    return 0.0, 0.0, f"fit/logpdf keep the dataset and sample axes (shape {out.shape})"


def _contract_fit_batch(learner, rng, sizes):
    x = _probe_data(learner, rng)
    whole = np.asarray(learner.logpdf(learner.fit(x), x))
    rows = np.concatenate([np.asarray(learner.logpdf(learner.fit(x[i : i + 1]), x[i : i + 1])) for i in range(len(x))])
    err = float(np.max(np.abs(whole - rows)))
    if not err <= 1e-9 * max(1.0, float(np.max(np.abs(whole)))):
        raise _ContractFailure(
            f"a batch of datasets is fitted differently from its rows one by one (max difference {err:.3g})", err, 1e-9
        )
    return err, 1e-9, "a batch gives the same log-densities as its rows one by one"


def _contract_loo(learner, rng, sizes):
    x = _probe_data(learner, rng)
    if not callable(getattr(learner, "loo_logpdf", None)):
        ref = refit_loo_logpdf(learner, x)
        if not np.isfinite(ref).all():
            raise _ContractFailure("the leave-one-out refit gives non-finite log-densities on the default law")
        raise _ContractSkip("no closed-form loo_logpdf: the toolkit refits the learner once per left-out sample")
    try:
        err = check_loo_against_refit(learner, x, rtol=1e-6, atol=1e-8)
    except ValueError as exc:
        raise _ContractFailure(f"{exc} (eq. 6: the left-out sample must not be in the fit)", math.inf, 1e-6) from None
    return err, 1e-6, f"closed-form loo_logpdf equals refitting without the sample (max difference {err:.3g})"


#: The contract checks of a likelihood learner.
LIKELIHOOD_API_CHECKS: dict[str, Callable[..., tuple[float, float, str]]] = {
    "check_fit_logpdf_shape": _contract_fit_logpdf,
    "check_fit_batch": _contract_fit_batch,
    "check_loo_logpdf_matches_refit": _contract_loo,
}


def likelihood_learner_checks(
    learner: Any,
    *,
    claims: Iterable[str] | None = None,
    cases: Sequence[Case] | Case | str | os.PathLike[str] | None = None,
    budget: str | Budget = "quick",
) -> list[LearnerCheck]:
    """The checks of a likelihood learner (``fit``/``logpdf``): the contract checks of
    :data:`LIKELIHOOD_API_CHECKS` and the claims that require the tag ``likelihood`` on
    :func:`default_likelihood_cases` (or ``cases``: :class:`~verify.cases.LawCase` objects or a TOML
    path; their ``model`` is replaced by the learner)."""
    allowed = ("api", *likelihood_claim_names())
    if claims is None:
        chosen = allowed
    else:
        chosen = _check_claims(claims)
        bad = [c for c in chosen if c not in allowed]
        if bad:
            raise ValueError(
                f"claims: {bad[0]!r} is a claim about count learners; a likelihood learner takes {', '.join(allowed)}"
            )
    table = default_likelihood_cases(learner, budget) if cases is None else _given_cases(cases)
    table = [_with_learner(c, learner) if isinstance(c, LawCase) else c for c in table]
    out: list[LearnerCheck] = []
    if "api" in chosen:
        out += [
            LearnerCheck(name, "api", func=fn, sizes=lambda _obj: (1,)) for name, fn in LIKELIHOOD_API_CHECKS.items()
        ]
    skip = lambda claim: get_claim(claim).skip_reason(learner, "learner")  # noqa: E731
    return out + _lemma_check_list(table, chosen, "learner", skip)
