"""Validate your own progress estimator against the paper's lemmas: :func:`check_estimator`.

The counterpart of :func:`~verify.learner_checks.check_learner` for the part the lemmas are about:
a *progress estimator* is any object with ``estimate(head, tail) -> (zeta_hat, nu)`` over the
leading axes of ``(..., S)`` count arrays (the core ``ProgressEstimator`` protocol,
:mod:`zeta_theory.progress`), with an optional ``learner`` (the model whose error Lemma 2 speaks of)
and an optional ``loss(counts)`` (the loss of the data whose variance eq. 11 bounds by ``<nu>``).
The paper's estimator is :class:`zeta_theory.progress.PaperEstimator`.

The records, statuses (``passed``, ``failed``, ``xfail``, ``skipped``), expected failures,
``on_fail``, ``strict``, store and resume are those of ``check_learner`` (the same machinery runs
both). Two kinds of check:

* **contract** (``claim="api"``): ``estimate`` returns two arrays of the leading shape, gives a batch
  the same answers as its rows one by one, is deterministic and leaves its input alone, and its
  ``nu`` is ``>= 0``; its ``learner``, when it has one, returns probabilities summing to 1.
* **lemma** checks: verify's checks of Lemma 1 (rate; the constant ``k*C1`` applies to the
  paper's estimator with the Dirichlet learner only), eq. 11 (needs the tag ``has_loss``), eq. 12,
  Lemma 2 (needs ``has_learner``) and Lemma 3 on the default cases of ``check_learner``, with ``zeta_hat`` and
  ``nu`` taken from the estimator: exact enumeration of the (head, tail) count vectors where it fits
  the budget, Monte-Carlo otherwise (with the paper's estimator on the same data as control variate
  for the means). A claim that needs a capability tag the estimator lacks (its tags:
  :func:`zeta_theory.tags.get_tags`) is ``skipped`` with a reason naming the tag.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from verify.cases import Budget, Case, get_budget, likelihood_claim_names
from verify.claims.guard import user_code
from verify.claims.registry import get_claim
from verify.learner_checks import (
    LearnerCheck,
    LearnerCheckStatus,
    _check_claims,
    _check_run_options,
    _contract_predict_simplex,
    _ContractFailure,
    _ContractSkip,
    _given_cases,
    _lemma_check_list,
    _probe_counts,
    _run_checks,
    default_learner_cases,
)
from verify.reporting.numbers import format_number
from verify.running.store import TaskStore
from zeta_theory.progress import check_estimator_object

__all__ = [
    "DEFINED_MAX_HEAD",
    "DEFINED_MAX_K",
    "ESTIMATOR_API_CHECKS",
    "check_estimator",
    "estimator_checks",
    "estimator_skip_reason",
    "supported_estimator_sizes",
]


def supported_estimator_sizes(estimator: Any, sizes: Iterable[int] = range(2, 9)) -> tuple[int, ...]:
    """The numbers of successors S for which ``estimator.estimate`` accepts ``(2, S)`` head and tail
    counts and returns two arrays of shape ``(2,)``."""
    out = []
    for S in sizes:
        h = np.ones((2, S))
        h[1, 0] = 3
        t = np.zeros((2, S))
        t[:, -1] = 1
        try:
            with user_code(), np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                z, nu = estimator.estimate(h, t)
        except Exception:  # SystemExit too (the user-code boundary): this S is not supported
            continue
        if np.shape(z) == (2,) and np.shape(nu) == (2,):
            out.append(S)
    return tuple(out)


def estimator_skip_reason(estimator: Any, claim: str) -> str | None:
    """Why ``claim`` does not apply to ``estimator`` (None when it does): the first capability tag
    the claim requires (``Claim.requires``) that the estimator's tags (:func:`zeta_theory.tags.get_tags`)
    lack, e.g. ``has_learner`` (a ``learner`` attribute) or ``has_loss`` (a ``loss(counts)``
    method), or the claim's own ``applies_to`` rule."""
    return get_claim(claim).skip_reason(estimator, "estimator")


# ------------------------------------------------------------------------------ contract checks
def _estimate(estimator, head, tail) -> tuple[np.ndarray, np.ndarray]:
    out = estimator.estimate(head, tail)
    if not (isinstance(out, tuple) and len(out) == 2):
        raise _ContractFailure(f"estimate(head, tail) returned {type(out).__name__}, not a pair (zeta_hat, nu)")
    return _real(out[0], "estimate's zeta_hat"), _real(out[1], "estimate's nu")


def _real(x: Any, what: str) -> np.ndarray:
    """``x`` as a float array; a complex (the imaginary part would be dropped) or non-numeric
    output fails the contract, naming ``what``."""
    if np.iscomplexobj(x):
        raise _ContractFailure(f"{what} is complex ({np.asarray(x).dtype}); it must be real numbers")
    try:
        return np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise _ContractFailure(f"{what} is not an array of numbers ({type(exc).__name__}: {exc})") from None


def _require_some_finite(values: np.ndarray, what: str, n: int) -> None:
    """An output that is NaN (or not finite) on every probe dataset is wrong everywhere: it fails."""
    if values.size and not np.isfinite(values).any():
        raise _ContractFailure(
            f"{what} is not finite on any of the {n} probe datasets (first value {float(values.flat[0])!r}): "
            "an output that is wrong everywhere cannot be checked against the lemmas",
            math.nan,
            math.nan,
        )


def _probe_pairs(rng: np.random.Generator, S: int, rows: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """Head counts with n - k >= 1 (:func:`~verify.learner_checks._probe_counts`) and tails of 1..4."""
    head = _probe_counts(rng, S, rows)
    tail = np.stack([rng.multinomial(int(rng.integers(1, 5)), np.full(S, 1.0 / S)) for _ in range(rows)])
    return head, tail.astype(np.float64)


def _contract_estimate_shape(estimator, rng, sizes):
    if not supported_estimator_sizes(estimator):
        _estimate(estimator, np.ones((2, 3)), np.ones((2, 3)))  # raises: reported with its own error
        raise _ContractFailure("estimate does not return two arrays of shape (2,) for (2, S) counts, S in 2..8")
    for S in sizes:
        for shape in ((S,), (4, S), (2, 3, S)):
            h = rng.integers(0, 6, size=shape).astype(float)
            h[..., 0] += 1
            t = rng.integers(0, 3, size=shape).astype(float)
            t[..., -1] += 1
            z, nu = _estimate(estimator, h, t)
            if z.shape != shape[:-1] or nu.shape != shape[:-1]:
                raise _ContractFailure(
                    f"estimate(counts of shape {shape}) returned zeta_hat of shape {z.shape} and nu of shape "
                    f"{nu.shape}; both must have the leading shape {shape[:-1]}"
                )
    h, t = _probe_pairs(rng, sizes[0])
    _require_some_finite(_estimate(estimator, h, t)[0], "zeta_hat", len(h))
    return (
        math.nan,
        math.nan,
        f"shapes (S,), (4, S), (2, 3, S) give (), (4,), (2, 3) for S = {', '.join(map(str, sizes))}",
    )


def _close(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    same_inf = np.isinf(a) & np.isinf(b) & (np.sign(a) == np.sign(b))
    both_nan = np.isnan(a) & np.isnan(b)
    with np.errstate(invalid="ignore"):
        return same_inf | both_nan | np.isclose(a, b, rtol=1e-9, atol=1e-12)


def _contract_estimate_batch(estimator, rng, sizes):
    worst = 0.0
    for S in sizes:
        h, t = _probe_pairs(rng, S, rows=12)
        zb, nb = _estimate(estimator, h, t)
        rows = [_estimate(estimator, h[i], t[i]) for i in range(len(h))]
        zr, nr = np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
        for what, b, r in (("zeta_hat", zb, zr), ("nu", nb, nr)):
            ok = _close(b, r)
            fin = np.isfinite(b) & np.isfinite(r)
            if fin.any():
                worst = max(worst, float(np.max(np.abs(b[fin] - r[fin]))))
            if not ok.all():
                i = int(np.flatnonzero(~ok)[0])
                raise _ContractFailure(
                    f"estimate of a batch differs from estimate of its rows: head {h[i].tolist()}, tail "
                    f"{t[i].tolist()} gives {what} = {float(r[i])!r} alone but {float(b[i])!r} in the batch "
                    "(the estimator must treat leading axes as independent datasets)",
                    float(abs(b[i] - r[i])) if np.isfinite(b[i] - r[i]) else math.inf,
                    1e-9,
                )
        z3, n3 = _estimate(estimator, h.reshape(3, 4, S), t.reshape(3, 4, S))
        if not (_close(z3.reshape(12), zb).all() and _close(n3.reshape(12), nb).all()):
            raise _ContractFailure("estimate of a (3, 4, S) batch differs from the same rows as a (12, S) batch")
    return worst, 1e-9, f"batch and row-by-row estimates agree (max difference {format_number(worst, 3)})"


def _contract_estimate_deterministic(estimator, rng, sizes):
    h, t = _probe_pairs(rng, sizes[0], rows=12)
    keep_h, keep_t = h.copy(), t.copy()
    a = _estimate(estimator, h, t)
    if not (np.array_equal(h, keep_h) and np.array_equal(t, keep_t)):
        raise _ContractFailure("estimate modified its input counts in place")
    b = _estimate(estimator, h.copy(), t.copy())
    for what, x, y in (("zeta_hat", a[0], b[0]), ("nu", a[1], b[1])):
        if not np.array_equal(x, y, equal_nan=True):
            d = float(np.nanmax(np.abs(x - y)))
            raise _ContractFailure(
                f"two calls of estimate on the same counts give different {what} (max difference "
                f"{format_number(d, 3)}); the lemma checks need a deterministic estimator",
                d,
                0.0,
            )
    return 0.0, 0.0, "same counts, same estimate; input left unchanged"


def _contract_nu_nonnegative(estimator, rng, sizes):
    worst = math.inf
    for S in sizes:
        h, t = _probe_pairs(rng, S)
        _, nu = _estimate(estimator, h, t)
        bad = np.isnan(nu) | (nu < 0)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise _ContractFailure(
                f"nu = {float(nu[i])!r} for head {h[i].tolist()}, tail {t[i].tolist()}: a variance proxy must be "
                ">= 0 (or +inf)",
                float(nu[i]),
                0.0,
            )
        worst = min(worst, float(nu.min()))
    return worst, 0.0, f"nu >= 0 on {len(sizes) * 24} datasets (smallest {format_number(worst, 3)})"


def _contract_estimator_learner(estimator, rng, sizes):
    learner = getattr(estimator, "learner", None)
    if learner is None:
        raise _ContractSkip("the estimator has no learner attribute (Lemma 2 is skipped)")
    if not callable(getattr(learner, "predict", None)):
        raise _ContractFailure(f"estimator.learner = {type(learner).__name__} object has no predict(counts) method")
    stat, bound, summary = _contract_predict_simplex(learner, rng, sizes)
    return stat, bound, f"its learner's predict: {summary}"


#: The smallest data sets of the contract check of undefined values: every (head, tail) pair with
#: k = 1..DEFINED_MAX_K tail samples and 1..DEFINED_MAX_HEAD head samples (n = k + 1 is the smallest
#: n of each k), on the two smallest supported S.
DEFINED_MAX_K = 3
DEFINED_MAX_HEAD = 4


def _compositions(total: int, S: int) -> np.ndarray:
    """Every count vector of ``S`` successors summing to ``total``, one per row."""
    if S == 1:
        return np.array([[total]], dtype=np.float64)
    rows = [
        np.concatenate([[first], rest])
        for first in range(total, -1, -1)
        for rest in _compositions(total - first, S - 1)
    ]
    return np.array(rows, dtype=np.float64)


def _small_pairs(S: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(head, tail, head_size)``: every pair of :data:`DEFINED_MAX_K` / :data:`DEFINED_MAX_HEAD`."""
    heads, tails, sizes = [], [], []
    for k in range(1, DEFINED_MAX_K + 1):
        tk = _compositions(k, S)
        for m in range(1, DEFINED_MAX_HEAD + 1):
            hm = _compositions(m, S)
            heads.append(np.repeat(hm, len(tk), axis=0))
            tails.append(np.tile(tk, (len(hm), 1)))
            sizes.append(np.full(len(hm) * len(tk), m))
    return np.concatenate(heads), np.concatenate(tails), np.concatenate(sizes)


def _learner_can_be_undefined(estimator: Any) -> bool:
    """Whether the estimator's learner makes ``zeta_hat`` undefined on some small data sets: its
    ``predict`` of all-zero counts is not finite (it cannot predict without data: a leave-one-out
    refit on a ``D^-k`` of one sample is undefined), or it gives a successor probability 0 after
    one sample (a maximum-likelihood learner: leave-one-out losses are then +inf and ``zeta_hat``
    can be ``inf - inf``)."""
    learner = getattr(estimator, "learner", None)
    if learner is None or not callable(getattr(learner, "predict", None)):
        return False
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            probs = np.asarray(learner.predict(np.array([[0.0, 0.0], [1.0, 0.0]])), dtype=np.float64)
    except Exception:
        return True
    return not bool(np.isfinite(probs).all()) or bool((probs <= 0).any())


def _contract_estimate_defined(estimator, rng, sizes):
    """Undefined values are seen: ``zeta_hat`` must be a number (finite, or +-inf where a learner
    gives a seen successor probability 0) on every data set with ``n > k``, the smallest included;
    NaN is allowed only when the estimator's learner makes it undefined
    (:func:`_learner_can_be_undefined`). NaN and inf are counted and reported."""
    allow = _learner_can_be_undefined(estimator)
    total = n_nan = n_inf = n_allowed = 0
    for S in sizes[:2]:
        h, t, m = _small_pairs(S)
        z, _nu = _estimate(estimator, h, t)
        if z.shape != (len(h),):
            raise _ContractFailure(f"estimate of {len(h)} data sets returned zeta_hat of shape {z.shape}")
        nan = np.isnan(z)
        allowed = nan if allow else np.zeros_like(nan)
        bad = nan & ~allowed
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise _ContractFailure(
                f"zeta_hat is NaN on {int(bad.sum())} of {len(h)} small data sets with n > k (S = {S}), e.g. "
                f"head {h[i].tolist()}, tail {t[i].tolist()} (D^-k of {int(m[i])} samples): zeta_hat is defined "
                "wherever n > k when the learner predicts positive probabilities from any data, none included",
                float(bad.sum()),
                0.0,
            )
        total, n_nan, n_allowed = total + len(h), n_nan + int(nan.sum()), n_allowed + int(allowed.sum())
        n_inf += int(np.isinf(z).sum())
    summary = f"zeta_hat on all {total} data sets with k <= {DEFINED_MAX_K}, n = k+1..k+{DEFINED_MAX_HEAD}: "
    summary += f"NaN on {n_nan}" + (" (allowed: the learner gives probability 0 or none without data)" if n_nan else "")
    summary += f", +-inf on {n_inf}"
    return float(n_nan + n_inf), 0.0, summary


def _contract_estimator_loss(estimator, rng, sizes):
    loss = getattr(estimator, "loss", None)
    if loss is None:
        raise _ContractSkip("the estimator has no loss(counts) method (eq. 11 is skipped)")
    n = 0
    for S in sizes:
        counts = _probe_counts(rng, S)
        out = _real(loss(counts), "loss(counts)")
        if out.shape != counts.shape[:-1]:
            raise _ContractFailure(
                f"loss(counts of shape {counts.shape}) returned shape {out.shape}; it must have the leading shape "
                f"{counts.shape[:-1]}"
            )
        _require_some_finite(out, "loss(counts)", len(counts))
        n += len(counts)
    return math.nan, math.nan, f"real, counts-shaped and finite somewhere on {n} datasets"


#: The contract checks of an estimator: name -> function(estimator, rng, sizes) -> (statistic, bound, summary).
ESTIMATOR_API_CHECKS: dict[str, Callable] = {
    "check_estimate_shape": _contract_estimate_shape,
    "check_estimate_batch": _contract_estimate_batch,
    "check_estimate_deterministic": _contract_estimate_deterministic,
    "check_nu_nonnegative": _contract_nu_nonnegative,
    "check_estimator_learner": _contract_estimator_learner,
    "check_estimate_defined": _contract_estimate_defined,
    "check_estimator_loss": _contract_estimator_loss,
}


# ------------------------------------------------------------------------------------ running
def estimator_checks(
    estimator: Any = None,
    *,
    claims: Iterable[str] | None = None,
    cases: Sequence[Case] | Case | str | None = None,
    budget: str | Budget = "quick",
) -> list[LearnerCheck]:
    """The checks :func:`check_estimator` runs, in order (contract checks first); a lemma check the
    estimator lacks something for has its ``skip`` reason (:func:`estimator_skip_reason`).

    ``cases``: :class:`~verify.cases.Case` objects (the estimator under test replaces their learner),
    a TOML path, or None for the default cases of ``check_learner`` on the sizes S the estimator
    supports. The claims about likelihood learners (tag ``likelihood``) are not among the default ones."""
    default_claims = claims is None
    claims = _check_claims(claims)
    if default_claims:
        claims = tuple(c for c in claims if c not in likelihood_claim_names())
    if cases is None:
        sizes = supported_estimator_sizes(estimator) if estimator is not None else None
        table = default_learner_cases(budget, sizes if sizes else None)
    else:
        table = _given_cases(cases)
    sizes_of = supported_estimator_sizes
    out: list[LearnerCheck] = []
    if "api" in claims:
        out += [
            LearnerCheck(name, "api", func=fn, subject="estimator", sizes=sizes_of)
            for name, fn in ESTIMATOR_API_CHECKS.items()
        ]
    skip = None if estimator is None else (lambda claim: estimator_skip_reason(estimator, claim))
    return out + _lemma_check_list(table, claims, "estimator", skip)


def check_estimator(
    estimator: Any,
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
    """Run every check on a progress estimator and return one status record per check.

    Parameters are those of :func:`~verify.learner_checks.check_learner`, with ``estimator`` (any
    object with ``estimate(head, tail) -> (zeta_hat, nu)``; optional ``learner`` and ``loss``) in
    place of the learner: ``claims`` (``"api"`` and the registry's case-level claims), ``cases``,
    ``budget``, ``rng``, ``on_fail`` (``"raise"``: :class:`~verify.learner_checks.LearnerCheckError`),
    ``expected_failures``, ``store`` / ``resume`` (the estimator is identified by its ``repr``
    without memory addresses: give an estimator with parameters a ``__repr__`` that shows them) and
    ``strict``.

    Returns
    -------
    list of LearnerCheckStatus
    """

    check_estimator_object(estimator)
    _check_run_options(on_fail, store, resume)
    budget = get_budget(budget)
    checks = estimator_checks(estimator, claims=claims, cases=cases, budget=budget)
    return _run_checks(estimator, checks, budget, rng, on_fail, expected_failures, store, resume, strict)
