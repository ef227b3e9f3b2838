"""The paper's estimators (eqs. 4, 6, 7, 8, 9) from successor counts, vectorised over leading axes.

Data for one state-action pair are the ordered successors ``D = (s'_1, ..., s'_n)``. Every
estimator here is a function of counts only: ``head`` = counts of the first ``n - k`` samples
(``D^{-k}``, "the experiences in D except the last k", as the paper's words say; its formula
``i < n - k`` would drop k + 1 samples), ``tail`` = counts of the last ``k``.

Infinite values are kept: with a maximum-likelihood learner a left-out singleton costs ``+inf``,
so CV and nu are ``+inf``; ``zeta_hat = CV(D^{-k}) - CV(D)`` is then ``+inf``, ``-inf``, or NaN
when both CVs are infinite (the difference is undefined; that is the only NaN these return).
"""

from __future__ import annotations

from typing import Any, Literal, overload

import numpy as np

from zeta_theory.learners import DirichletLearner, _neg_log, check_learner_object, loo_losses
from zeta_theory.tags import get_tags
from zeta_theory.validation import check_choice, check_counts, check_int, check_real, short_repr

__all__ = [
    "MARGINS",
    "add_margin",
    "cv_and_variance",
    "cv_loss",
    "cv_variance",
    "insample_loss",
    "margin_factor",
    "split_sequence",
    "zeta",
    "zeta_hat",
    "zeta_hat_insample",
]

#: Names of the variance margins of eq. 8: ``"paper"`` is ``alpha*sqrt(nu)``, ``"eq12"`` is
#: ``alpha*sqrt(2*nu)`` (the variance bound of eq. 12).
MARGINS = {"paper": 1.0, "eq12": 2.0}


def _row_sum(x: np.ndarray) -> np.ndarray:
    """Sum over the last axis (a matrix-vector product: several times faster than ``sum(-1)``)."""
    return x @ np.ones(x.shape[-1])


#: The tabulated kernel is used for arrays of at least this many counts (below it, the direct
#: logarithms cost less than setting up the tables).
_TABLE_MIN_SIZE = 2048
#: A table has at most this many entries per count of the data (else the direct evaluation).
_TABLE_MAX_RATIO = 1.0
#: Counts below this bound are tabulated (their sums stay exact).
_FAST_COUNT_MAX = 2**40
#: Rows per block of the tabulated kernel: a block's temporaries stay in the CPU cache (8192 was
#: the fastest of 4096..32768: smaller blocks pay numpy's per-call cost, about 1 us, more often).
_BLOCK_ROWS = 8192


#: Per learner class, whether its tags declare the Dirichlet closed forms (the tabulated kernel and
#: the closed-form leave-one-out apply exactly to those learners). Read once per class: the kernel
#: asks on every call, and ``dirichlet_closed_forms`` is a tag a class declares for itself (never
#: inherited, :data:`zeta_theory.tags.OWN_TAGS`).
_CLOSED_FORMS: dict[type, bool] = {}


def _closed_forms(learner: Any) -> bool:
    """Whether ``learner``'s tags declare ``dirichlet_closed_forms`` (cached per class)."""
    known = _CLOSED_FORMS.get(type(learner))
    if known is None:
        known = _CLOSED_FORMS[type(learner)] = bool(get_tags(learner).dirichlet_closed_forms)
    return known


def _fast_counts(x: Any, learner: Any) -> np.ndarray | None:
    """``x`` itself when the tabulated kernel may index with it as it is: a large enough integer
    array (unsigned of at most 32 bits, or signed) for the Dirichlet learner; else None. Its values
    are checked by the kernel, block by block (:func:`_loo_terms`); where they do not fit, the
    caller validates with ``check_counts``, which also words the errors."""
    if (
        _closed_forms(learner)
        and isinstance(x, np.ndarray)
        and (x.dtype.kind == "i" or (x.dtype.kind == "u" and x.dtype.itemsize < 8))
        and x.ndim >= 1
        and x.size >= _TABLE_MIN_SIZE
    ):
        return x
    return None


def _tabulates(learner: Any, counts: np.ndarray) -> bool:
    """Whether the tabulated kernel may take these counts (it still checks their values)."""
    return (
        _closed_forms(learner)
        and counts.ndim >= 1
        and counts.size >= _TABLE_MIN_SIZE
        and (counts.dtype.kind in "iu" or counts.dtype == np.float64)
    )


class _LooTable:
    """The closed form's logarithms, tabulated once per call for every count ``0..c_max``.

    ``log_num[c] = log(c - 1 + a)`` (0 at ``c = 0``: a successor never seen has no left-out
    sample), ``c_log_num[c] = c * log_num[c]`` and ``log_den[n] = log(n - 1 + A)`` for
    ``n <= S c_max``: the same arguments as the direct evaluation, so the same numbers. A prior
    that is not one value for every successor gets one row of ``log_num`` per successor
    (``offsets``, shape (S, 1), index into them). ``finite``: no ``-inf`` in the table (it has one
    only where a prior is 0, maximum likelihood: a left-out singleton), so no infinite CV.
    """

    __slots__ = ("A", "c_log_num", "c_max", "finite", "log_den", "log_num", "offsets")

    def __init__(self, learner: DirichletLearner, n_successors: int, c_max: int):
        self.c_max = c_max
        a = learner.pseudo_counts(n_successors)
        self.A = a.sum()
        values = np.arange(c_max + 1.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            if learner.prior_array.ndim == 0 or bool(np.all(a == a[0])):
                shift = (learner.prior_array - 1.0) if learner.prior_array.ndim == 0 else (a[0] - 1.0)
                log_num = np.log(values + shift)
                log_num[0] = 0.0
                self.offsets: np.ndarray | None = None
                c_values: np.ndarray = values
            else:
                log_num = np.log(values[None, :] + (a - 1.0)[:, None])
                log_num[:, 0] = 0.0
                self.offsets = np.arange(n_successors, dtype=np.intp)[:, None] * (c_max + 1)
                c_values = np.broadcast_to(values, log_num.shape)
            self.log_num = log_num.ravel()
            self.c_log_num = (c_values * log_num).ravel()
            self.log_den = np.log(np.arange(n_successors * c_max + 1.0) - 1.0 + self.A)
        self.finite = not bool(np.isneginf(self.log_num).any())


class _Block:
    """The work arrays of one block of rows, reused from block to block. The kernel works on
    blocks transposed, shape (S, rows): a row per successor, so that sums over successors are
    sums of contiguous rows and ``x - mean`` broadcasts along them."""

    def __init__(self, rows: int, S: int):
        self.S = S
        self.head = np.empty(S * rows, np.intp)  # the head's counts (table indices)
        self.full = np.empty(S * rows, np.intp)  # head + tail
        self.index = np.empty(S * rows, np.intp)  # counts + offsets (a prior per successor)
        self.floats = np.empty(S * rows)  # counts as floats (nu's weights)
        self.logs = np.empty(S * rows)
        self.prod = np.empty(S * rows)
        self.n = np.empty(rows)
        self.mean = np.empty(rows)
        self.tmp = np.empty(rows)
        self.cv_head = np.empty(rows)
        self.n_int = np.empty(rows, np.intp)
        self.tmp_int = np.empty(rows, np.intp)

    def mat(self, buf: np.ndarray, b: int) -> np.ndarray:
        """A contiguous (S, b) view of one of the flat buffers."""
        return buf[: self.S * b].reshape(self.S, b)


def _lane_sum(x: np.ndarray, out: np.ndarray, tmp: np.ndarray) -> np.ndarray:
    """The sum of the rows of ``x`` (S, b), into ``out``, in the order ``einsum("ij->i")`` adds a
    row of S <= 7 (the direct evaluation's order, hence its exact numbers): the even and the odd
    entries in two running sums, then their sum. Larger S differ from it by rounding only."""
    S = x.shape[0]
    if S == 1:
        np.copyto(out, x[0])
        return out
    if S >= 3:
        np.add(x[0], x[2], out=out)
        for j in range(4, S, 2):
            out += x[j]
    else:
        np.copyto(out, x[0])
    if S >= 4:
        np.add(x[1], x[3], out=tmp)
        for j in range(5, S, 2):
            tmp += x[j]
        out += tmp
    else:
        out += x[1]
    return out


def _block_terms(table: _LooTable, counts: np.ndarray, w: _Block, cv: np.ndarray, nu: np.ndarray | None) -> np.ndarray:
    """CV (into ``cv``) and nu (into ``nu`` unless None) of one block of counts, transposed (S, b)
    integers; returns the block's row sums (integers). The direct evaluation's arithmetic:
    ``mean = (sum_j c_j log_num_j) / n``, ``cv = log_den - mean``, the two-pass
    ``nu = (sum_j c_j (log_num_j - mean)^2) / n``; ``+inf`` where the mean is ``-inf`` (a left-out
    singleton under maximum likelihood); NaN where ``n = 0`` (there ``mean = 0 / 0``).

    Costs in us for a block of 8192 x 5 counts in cache, measured on a 2-core AMD EPYC (one log
    pass over them: about 95): on the right of each step."""
    b = counts.shape[1]
    n_int = _lane_sum(counts, w.n_int[:b], w.tmp_int[:b])  # 6; exact: counts below 2^40
    n = w.n[:b]
    np.copyto(n, n_int, casting="unsafe")  # 1
    idx = counts if table.offsets is None else np.add(counts, table.offsets, out=w.mat(w.index, b))  # 5
    logs, mean, tmp = w.mat(w.logs, b), w.mean[:b], w.tmp[:b]
    if nu is None:  # one gather of c log(c - 1 + a), tabulated
        np.take(table.c_log_num, idx, out=logs, mode="clip")  # 20
        _lane_sum(logs, mean, tmp)  # 6
    else:  # log(c - 1 + a) gathered once, weighted twice (the mean, then the spread about it)
        np.take(table.log_num, idx, out=logs, mode="clip")  # 20
        cf = w.mat(w.floats, b)
        np.copyto(cf, counts, casting="unsafe")  # 10
        prod = np.multiply(cf, logs, out=w.mat(w.prod, b))  # 8
        _lane_sum(prod, mean, tmp)  # 6
    mean /= n  # 4
    np.take(table.log_den, n_int, out=cv, mode="clip")  # 5
    cv -= mean  # 1
    if nu is not None:
        logs -= mean  # 9
        logs *= logs  # 6
        np.multiply(cf, logs, out=prod)  # 8
        _lane_sum(prod, nu, tmp)  # 6
        nu /= n  # 4
    if not table.finite:
        infinite = np.isneginf(mean)
        cv[infinite] = np.inf
        if nu is not None:
            nu[infinite] = np.inf
    return n_int


def _loo_terms(
    learner: DirichletLearner, head: np.ndarray, tail: np.ndarray | None, want_nu: bool, strict: bool = False
) -> tuple[np.ndarray, np.ndarray | None] | None:
    """Eqs. 6, 7 and 9 of a Dirichlet learner from tabulated logarithms, block by block of
    :data:`_BLOCK_ROWS` rows: ``(zeta_hat, nu(D)) = (CV(head) - CV(D), nu(D))`` with
    ``D = head + tail`` when ``tail`` is given, else ``(CV(D), nu(D))`` with ``D = head``; nu None
    unless wanted. Counts are whole numbers (float64 or integers).

    None where the table does not take the counts: a count negative or beyond the table's bound,
    or (``strict``) a head, or without ``tail`` a dataset, without samples; the caller then
    validates and evaluates directly (which words the errors). The table (:class:`_LooTable`) is
    built for the largest counts of the first block and rebuilt for larger ones: the counts are
    checked where they are in the cache anyway, not in a pass of their own."""
    S = head.shape[-1]
    shape = head.shape[:-1]
    h2 = head.reshape(-1, S)
    t2 = None if tail is None else tail.reshape(-1, S)
    N = h2.shape[0]
    bound = min(_FAST_COUNT_MAX - 1, _TABLE_MAX_RATIO * h2.size / S - 1)  # the largest count tabulated
    out = np.empty(N)
    nu = np.empty(N) if want_nu else None
    rows = min(_BLOCK_ROWS, N)
    w = _Block(rows, S)
    table: _LooTable | None = None
    with np.errstate(invalid="ignore", divide="ignore"):
        for i in range(0, N, rows):
            j = min(N, i + rows)
            b = j - i
            hb = w.mat(w.head, b)
            np.copyto(hb, h2[i:j].T, casting="unsafe")  # transposed, as table indices: 20 us a block
            top = int(hb.view(np.uintp).max())  # 5 us; a negative count is at least 2^63 as unsigned
            if t2 is not None:
                cb = w.mat(w.full, b)
                np.copyto(cb, t2[i:j].T, casting="unsafe")
                top += int(cb.view(np.uintp).max())
            if table is None or top > table.c_max:
                if top > bound:
                    return None
                table = _LooTable(learner, S, top)
            nu_b = None if nu is None else nu[i:j]
            if t2 is None:
                n = _block_terms(table, hb, w, out[i:j], nu_b)
                if strict and n.min() < 1:
                    return None
                continue
            cv_head = w.cv_head[:b]
            n_head = _block_terms(table, hb, w, cv_head, None)
            if strict and n_head.min() < 1:
                return None
            cb += hb
            cv = out[i:j]
            _block_terms(table, cb, w, cv, nu_b)
            np.subtract(cv_head, cv, out=cv)  # zeta_hat
    return out.reshape(shape), None if nu is None else nu.reshape(shape)


def _finish(
    cv: np.ndarray, nu: np.ndarray | None, infinite: np.ndarray, n: np.ndarray
) -> tuple[np.ndarray, np.ndarray | None]:
    """``+inf`` where a leave-one-out loss is infinite, NaN where ``n = 0``."""
    if infinite.any():
        cv = np.where(infinite, np.inf, cv)
        if nu is not None:
            nu = np.where(infinite, np.inf, nu)
    empty = n == 0
    if empty.any():
        cv = np.where(empty, np.nan, cv)
        if nu is not None:
            nu = np.where(empty, np.nan, nu)
    return cv, nu


@overload
def _cv_nu_unchecked(
    counts: np.ndarray, learner: Any, want_nu: Literal[True] = True, n: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]: ...
@overload
def _cv_nu_unchecked(
    counts: np.ndarray, learner: Any, want_nu: Literal[False], n: np.ndarray | None = None
) -> tuple[np.ndarray, None]: ...
@overload
def _cv_nu_unchecked(
    counts: np.ndarray, learner: Any, want_nu: bool, n: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray | None]: ...
def _cv_nu_unchecked(
    counts: np.ndarray, learner: Any, want_nu: bool = True, n: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray | None]:
    """CV (eq. 6) and nu (eq. 9) of validated counts; NaN where ``n = 0``; nu None unless wanted.

    ``counts`` are float64, or integers from :func:`_fast_counts`; ``n``: their float row sums
    when the caller has them. The Dirichlet learner on enough data: the tabulated kernel
    (:func:`_loo_terms`), with the same numbers as the direct evaluation below.
    """
    if _tabulates(learner, counts):
        terms = _loo_terms(learner, counts, None, want_nu)
        if terms is not None:
            return terms
    counts = counts.astype(np.float64, copy=False)
    if n is None:
        n = _row_sum(counts)
    nu = None
    with np.errstate(invalid="ignore", divide="ignore"):
        if _closed_forms(learner):
            # l_j = log(n - 1 + A) - log(c_j - 1 + a_j): CV = log(n-1+A) - mean(log num); nu is the
            # weighted variance of log num (the constant cancels). Two-pass for accuracy.
            log_num, log_den = learner.log_loo_numerators(counts, n)
            mean_log = np.einsum("...j,...j->...", counts, log_num) / n
            infinite = np.isneginf(mean_log)
            cv = log_den - mean_log
            if want_nu:
                dev = log_num - mean_log[..., None]
                dev *= dev
                nu = np.einsum("...j,...j->...", counts, dev) / n
        else:
            l = loo_losses(counts, learner)
            present = counts > 0
            w = counts / n[..., None]
            cv = np.where(present, w * l, 0.0).sum(axis=-1)
            infinite = np.isposinf(cv)
            if want_nu:
                dev = np.where(present, l - cv[..., None], 0.0)
                nu = np.where(present, w * dev * dev, 0.0).sum(axis=-1)
    return _finish(cv, nu, infinite, n)


def _zeta_nu_unchecked(
    h: np.ndarray, t: np.ndarray, learner: Any, want_nu: bool = True, head_name: str | None = None
) -> tuple[np.ndarray, np.ndarray | None]:
    """``(zeta_hat, nu(D))`` of validated head and tail counts (nu None unless wanted).

    For the Dirichlet learner on enough data the head's and the full data's logarithms come from
    one table, and integer counts are used as indices as they are (:func:`_loo_terms`). With
    ``head_name`` (from :func:`_head_tail_counts`), the counts are integers not yet checked: the
    kernel checks them, and where it does not take them they are validated here.
    """
    if _tabulates(learner, h):
        terms = _loo_terms(learner, h, t, want_nu, strict=head_name is not None)
        if terms is not None:
            return terms
    if head_name is not None:
        h, t = _head_tail(h, t, learner)  # raises where the kernel found a count out of range
    hf, tf = h.astype(np.float64, copy=False), t.astype(np.float64, copy=False)
    cv_h = _cv_nu_unchecked(hf, learner, False)[0]
    cv, nu = _cv_nu_unchecked(hf + tf, learner, want_nu)
    with np.errstate(invalid="ignore"):
        return cv_h - cv, nu


def _checked_sums(counts: Any, name: str, learner: Any) -> tuple[np.ndarray, np.ndarray]:
    """Validated float64 counts and their sums."""
    c = check_counts(counts, name)
    check_learner_object(learner, n_successors=c.shape[-1])
    n = _row_sum(c)
    if np.any(n < 1):
        raise ValueError(
            f"{name}={short_repr(counts)} must hold at least one sample in every dataset "
            f"(found a count vector summing to 0)"
        )
    return c, n


def _cv_nu_checked(counts: Any, learner: Any, want_nu: bool) -> tuple[np.ndarray, np.ndarray | None]:
    """CV and nu of unvalidated counts: integer arrays straight to the tabulated kernel, which
    checks them (:func:`_fast_counts`); else, or where the kernel does not take them, validated
    (:func:`_checked_sums`, the errors) and evaluated by :func:`_cv_nu_unchecked`."""
    c = _fast_counts(counts, learner)
    if c is not None:
        try:
            check_learner_object(learner, n_successors=c.shape[-1])
        except ValueError:
            check_counts(counts, "counts")  # a fault of the counts is reported first, as below
            raise
        terms = _loo_terms(learner, c, None, want_nu, strict=True)
        if terms is not None:
            return terms
    c, n = _checked_sums(counts, "counts", learner)
    return _cv_nu_unchecked(c, learner, want_nu, n)


def _checked(counts: Any, name: str, learner: Any) -> np.ndarray:
    c = check_counts(counts, name)
    check_learner_object(learner, n_successors=c.shape[-1])
    n = _row_sum(c)
    if np.any(n < 1):
        raise ValueError(
            f"{name}={short_repr(counts)} must hold at least one sample in every dataset "
            f"(found a count vector summing to 0)"
        )
    return c


def cv_and_variance(counts: Any, learner: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(CV(D), nu(D))`` in one pass (see :func:`cv_loss`, :func:`cv_variance`)."""
    cv, nu = _cv_nu_checked(counts, learner, True)
    assert nu is not None
    return cv, nu


def cv_loss(counts: Any, learner: Any) -> np.ndarray:
    """Leave-one-out cross-validation loss, eq. 6: ``CV(D) = (1/n) sum_j c_j l_j``.

    ``l_j = -log T_hat^{-j}(j)`` is the loss of a left-out sample with successor ``j`` under the
    model refit without it (closed form for :class:`DirichletLearner`, generic otherwise).

    Parameters
    ----------
    counts : array_like, shape (..., S)
        Successor counts (whole numbers, int or float dtype), at least one sample per dataset.
    learner : Learner
    """
    return _cv_nu_checked(counts, learner, False)[0]


def cv_variance(counts: Any, learner: Any) -> np.ndarray:
    """nu, eq. 9: ``(1/n) sum_j c_j (l_j - CV(D))^2``, the spread of the leave-one-out losses."""
    return cv_and_variance(counts, learner)[1]


def _insample_unchecked(model_counts: np.ndarray, data_counts: np.ndarray, learner: Any) -> np.ndarray:
    probs = np.asarray(learner.predict(model_counts), dtype=np.float64)
    n = _row_sum(data_counts)
    with np.errstate(invalid="ignore"):
        terms = np.where(data_counts > 0, data_counts * _neg_log(probs), 0.0)
    return terms.sum(axis=-1) / n


def insample_loss(counts: Any, learner: Any) -> np.ndarray:
    """In-sample loss, eq. 4: ``L(T_hat; D) = -(1/n) sum_j c_j log T_hat(j)``, T_hat fit on D."""
    c = _checked(counts, "counts", learner)
    return _insample_unchecked(c, c, learner)


def _head_tail(head: Any, tail: Any, learner: Any) -> tuple[np.ndarray, np.ndarray]:
    h = check_counts(head, "head")
    t = check_counts(tail, "tail")
    if h.shape != t.shape:
        raise ValueError(f"head and tail must have the same shape, got head.shape={h.shape} and tail.shape={t.shape}")
    if np.any(_row_sum(h) < 1):
        raise ValueError(
            f"head={short_repr(head)} must hold at least one sample in every dataset "
            "(zeta_hat needs n > k: D^{-k} may not be empty)"
        )
    check_learner_object(learner, n_successors=h.shape[-1])
    return h, t


def _head_tail_counts(head: Any, tail: Any, learner: Any) -> tuple[np.ndarray, np.ndarray, str | None]:
    """:func:`_head_tail` for the kernel: integer counts kept as they are when the tabulated kernel
    indexes with them (:func:`_fast_counts`); then the third item is ``"head"``, and the kernel checks
    their values and that every head has a sample (``_zeta_nu_unchecked(..., head_name=)``), else
    None (checked here)."""
    h, t = _fast_counts(head, learner), _fast_counts(tail, learner)
    if h is None or t is None:
        return (*_head_tail(head, tail, learner), None)
    if h.shape != t.shape:
        raise ValueError(f"head and tail must have the same shape, got head.shape={h.shape} and tail.shape={t.shape}")
    try:
        check_learner_object(learner, n_successors=h.shape[-1])
    except ValueError:
        _head_tail(head, tail, DirichletLearner(0.0))  # a fault of the counts is reported first, as there
        raise
    return h, t, "head"


def zeta_hat(head: Any, tail: Any, learner: Any) -> np.ndarray:
    """Learning progress, eq. 7 (exact form): ``CV(D^{-k}) - CV(D)``.

    ``head`` holds the counts of the first ``n - k`` samples, ``tail`` those of the last ``k``
    (same shape (..., S)); ``D`` has counts ``head + tail``.
    """
    h, t, name = _head_tail_counts(head, tail, learner)
    return _zeta_nu_unchecked(h, t, learner, False, name)[0]


def zeta_hat_insample(head: Any, tail: Any, learner: Any) -> np.ndarray:
    """Eq. 7, right-hand side: ``L(T_hat^{-k}; D) - L(T_hat; D)``, both scored on all of D."""
    h, t = _head_tail(head, tail, learner)
    c = h + t
    with np.errstate(invalid="ignore"):
        return _insample_unchecked(h, c, learner) - _insample_unchecked(c, c, learner)


def margin_factor(margin: str) -> float:
    """The factor under the square root of eq. 8's margin: 1 for ``"paper"``, 2 for ``"eq12"``."""
    return MARGINS[check_choice(margin, "margin", MARGINS)]


def zeta(head: Any, tail: Any, learner: Any, alpha: float, margin: str = "paper") -> np.ndarray:
    """Eq. 8: ``zeta = zeta_hat + alpha * sqrt(nu(D))`` (``margin="paper"``), or with
    ``sqrt(2 nu(D))`` (``margin="eq12"``, the variance bound of eq. 12). ``alpha >= 0``."""
    alpha = check_real(alpha, "alpha", low=0.0)
    factor = margin_factor(margin)
    h, t, name = _head_tail_counts(head, tail, learner)
    zh, nu = _zeta_nu_unchecked(h, t, learner, True, name)
    assert nu is not None
    return add_margin(zh, nu, alpha, factor)


def add_margin(zh: np.ndarray, nu: np.ndarray, alpha: float, factor: float) -> np.ndarray:
    """``zh + alpha*sqrt(factor*nu)``; ``alpha = 0`` adds exactly nothing, also where nu is inf."""
    if alpha == 0.0:
        return np.asarray(zh, dtype=np.float64) + 0.0
    with np.errstate(invalid="ignore"):
        margin = np.sqrt(factor * nu)
        if isinstance(margin, np.ndarray) and margin.shape == np.shape(zh):  # in place: the same numbers
            margin *= alpha
            margin += zh
            return margin
        return zh + alpha * margin


def split_sequence(seq: Any, k: int, n_successors: int) -> tuple[np.ndarray, np.ndarray]:
    """Head and tail counts of ordered successor sequences.

    Parameters
    ----------
    seq : array_like of int, shape (..., n)
        Successors in ``0..n_successors-1``, in the order observed (last axis).
    k : int
        ``1 <= k < n``: the tail is the last ``k`` samples, the head the first ``n - k``.
    n_successors : int

    Returns
    -------
    head, tail : ndarray of int64, shape (..., n_successors)
    """
    S = check_int(n_successors, "n_successors", low=1)
    arr = np.asarray(seq)
    if arr.dtype == bool or not np.issubdtype(arr.dtype, np.integer):
        if np.issubdtype(arr.dtype, np.floating) and np.all(np.isfinite(arr)) and np.all(arr == np.floor(arr)):
            arr = arr.astype(np.int64)
        else:
            raise TypeError(f"seq={short_repr(seq)} must be an integer array of successor indices")
    if arr.ndim < 1:
        raise ValueError(f"seq={short_repr(seq)} must have at least one axis (the sample order)")
    n = arr.shape[-1]
    k = check_int(k, "k", low=1)
    if k >= n:
        raise ValueError(f"k={k} must be < n={n} (the sequence length): D^{{-k}} may not be empty")
    if arr.size and (arr.min() < 0 or arr.max() >= S):
        raise ValueError(f"seq={short_repr(seq)} must hold successors in 0..{S - 1} (n_successors={S})")
    onehot = arr[..., None] == np.arange(S)
    head = onehot[..., : n - k, :].sum(axis=-2, dtype=np.int64)
    tail = onehot[..., n - k :, :].sum(axis=-2, dtype=np.int64)
    return head, tail
