"""Learners of any observations: the likelihood-learner protocol and the paper's estimators for it.

The paper states its estimator for any learner that minimises a loss (Section 3). The count-based
:class:`~zeta_theory.learners.Learner` protocol covers learners of a successor distribution; this
module covers learners of any regular likelihood model:

* ``fit(data) -> model``: ``data`` of shape ``(..., n, *obs)`` (leading axes independent datasets,
  then ``n`` observations, each of shape ``obs``); the model is anything ``logpdf`` understands, with
  the leading dataset axes (an array, or a mapping of arrays: then :func:`numerical_takeuchi_trace`
  can differentiate it).
* ``logpdf(model, x) -> (..., m)``: the log-density (or log-mass) of ``m`` observations
  ``x`` of shape ``(..., m, *obs)`` under each dataset's model.
* optional ``loo_logpdf(data) -> (..., n)``: a closed form of the leave-one-out log-densities
  ``log p(x_i | D without i)``; :func:`loo_logpdf` uses it when present and refits otherwise, and
  compares the two when asked (``check=True``).
* optional ``loo_estimates(data, k) -> (CV(D^{-k}), CV(D), nu(D)) or None``: a fused kernel over
  datasets ``data`` of shape ``(N, n, *obs)`` (validated), for speed; :func:`likelihood_estimates`
  uses it when it returns arrays, and the per-sample losses of ``loo_logpdf`` otherwise (None: the
  kernel does not apply to these data).

From the per-sample leave-one-out losses ``l_i = -log p(x_i | D without i)`` one code path
(:func:`cv_and_nu_from_losses`) gives the paper's ``CV(D) = (1/n) sum_i l_i`` (eq. 6) and
``nu(D) = (1/n) sum_i (l_i - CV(D))^2`` (eq. 9); ``zeta_hat = CV(D^{-k}) - CV(D)`` (eq. 7, ``D^{-k}``
the first ``n - k`` observations) and ``zeta = zeta_hat + alpha sqrt(c nu)`` (eq. 8, with the margins
of :data:`zeta_theory.estimators.MARGINS`). Infinite losses follow the count estimators' rules.

The predicted constant: for a regular model fitted by maximum likelihood the expected held-out
log-loss after ``m`` samples is ``H + tr(J^-1 K) / (2m) + o(1/m)`` (Takeuchi; ``J`` the expected
Hessian of the negative log-likelihood at the pseudo-true parameter, ``K`` the expected outer
product of its score; ``tr = d`` when the model is well specified). Leave-one-out CV on ``n``
samples estimates the loss of models fitted on ``n - 1``, so

    n^2 <zeta_hat>  ->  (k / 2) tr(J^-1 K)

(:func:`zeta_hat_limit_any`). :func:`takeuchi_trace` uses a learner's closed form
(``takeuchi_trace(law)``) and :func:`numerical_takeuchi_trace` central finite differences of
``logpdf`` in the model's parameters otherwise.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np

from zeta_theory.estimators import _finish, add_margin, margin_factor
from zeta_theory.validation import as_rng, check_int, check_real, short_repr

__all__ = [
    "BLOCK_ROWS",
    "LikelihoodLearner",
    "check_likelihood_learner",
    "check_loo_against_refit",
    "cv_and_nu_from_losses",
    "is_likelihood_learner",
    "likelihood_cv",
    "likelihood_cv_and_variance",
    "likelihood_estimates",
    "likelihood_zeta",
    "likelihood_zeta_hat",
    "likelihood_zeta_hat_and_nu",
    "loo_logpdf",
    "model_parameters",
    "numerical_takeuchi_trace",
    "refit_loo_logpdf",
    "takeuchi_trace",
    "zeta_hat_limit_any",
]

#: Datasets per block of the vectorised path (2048: fastest of 256..4096 at n = 50; fewer numpy calls
#: per observation, the temporaries of a block still mostly in the L2 and L3 caches).
BLOCK_ROWS = 2048


@runtime_checkable
class LikelihoodLearner(Protocol):
    """Anything with ``fit(data) -> model`` and ``logpdf(model, x)``, batched over datasets."""

    def fit(self, data: np.ndarray) -> Any:  # pragma: no cover - protocol
        ...

    def logpdf(self, model: Any, x: np.ndarray) -> np.ndarray:  # pragma: no cover - protocol
        ...


def is_likelihood_learner(obj: Any) -> bool:
    """Whether ``obj`` has callable ``fit`` and ``logpdf`` (the likelihood-learner protocol)."""
    return callable(getattr(obj, "fit", None)) and callable(getattr(obj, "logpdf", None))


def check_likelihood_learner(learner: Any, name: str = "learner") -> Any:
    """``learner`` itself; TypeError unless it has callable ``fit`` and ``logpdf``."""
    if not is_likelihood_learner(learner):
        raise TypeError(
            f"{name}={short_repr(learner)} must have fit(data) and logpdf(model, x) methods "
            "(the likelihood-learner protocol)"
        )
    return learner


def _obs_ndim(learner: Any) -> int:
    nd = getattr(learner, "obs_ndim", 0)
    if isinstance(nd, bool) or not isinstance(nd, int | np.integer) or nd < 0:
        raise TypeError(f"learner.obs_ndim={nd!r} must be a non-negative int (the axes of one observation)")
    return int(nd)


def _check_data(data: Any, learner: Any, name: str = "data", min_n: int = 2) -> np.ndarray:
    """``data`` as a float64 array of shape ``(..., n, *obs)`` with ``n >= min_n``, finite."""
    try:
        arr = np.asarray(data, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name}={short_repr(data)} must be a numeric array of observations") from None
    nd = _obs_ndim(learner)
    if arr.ndim < nd + 1:
        raise ValueError(
            f"{name}={short_repr(data)} must have shape (..., n{', obs' * nd}): at least {nd + 1} axes, got {arr.ndim}"
        )
    n = arr.shape[arr.ndim - nd - 1]
    if n < min_n:
        raise ValueError(f"{name}={short_repr(data)} must hold at least {min_n} observations per dataset, got n={n}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}={short_repr(data)} must be finite")
    return arr


def _sample_axis(arr: np.ndarray, learner: Any) -> int:
    return arr.ndim - _obs_ndim(learner) - 1


def _logpdf(learner: Any, model: Any, x: np.ndarray, want: tuple[int, ...]) -> np.ndarray:
    out = np.asarray(learner.logpdf(model, x), dtype=np.float64)
    if out.shape != want:
        raise ValueError(
            f"learner.logpdf returned shape {out.shape} for observations of shape {x.shape}; expected {want}"
        )
    return out


def refit_loo_logpdf(learner: Any, data: Any) -> np.ndarray:
    """``log p(x_i | D without i)`` by refitting ``n`` times (each fit batched over the datasets)."""
    check_likelihood_learner(learner)
    arr = _check_data(data, learner)
    ax = _sample_axis(arr, learner)
    n = arr.shape[ax]
    out = np.empty(arr.shape[: ax + 1])
    for i in range(n):
        rest = np.delete(arr, i, axis=ax)
        model = learner.fit(rest)
        xi = np.take(arr, [i], axis=ax)
        out[..., i] = _logpdf(learner, model, xi, arr.shape[:ax] + (1,))[..., 0]
    return out


def loo_logpdf(learner: Any, data: Any, *, check: bool = False, rtol: float = 1e-7, atol: float = 1e-9) -> np.ndarray:
    """Leave-one-out log-densities, shape ``(..., n)``: the learner's ``loo_logpdf`` when it has one
    (with ``check=True`` compared against :func:`refit_loo_logpdf`, ValueError on a mismatch),
    else the refit."""
    check_likelihood_learner(learner)
    fn = getattr(learner, "loo_logpdf", None)
    if not callable(fn):
        return refit_loo_logpdf(learner, data)
    arr = _check_data(data, learner)
    ax = _sample_axis(arr, learner)
    got = np.asarray(fn(arr), dtype=np.float64)
    if got.shape != arr.shape[: ax + 1]:
        raise ValueError(
            f"learner.loo_logpdf returned shape {got.shape} for data of shape {arr.shape}; expected {arr.shape[: ax + 1]}"
        )
    if check:
        check_loo_against_refit(learner, arr, got, rtol=rtol, atol=atol)
    return got


def check_loo_against_refit(
    learner: Any, data: Any, closed: np.ndarray | None = None, *, rtol: float = 1e-7, atol: float = 1e-9
) -> float:
    """The largest difference between the learner's closed-form ``loo_logpdf`` and refitting;
    ValueError naming the first dataset and sample where they differ beyond ``rtol``/``atol``."""
    arr = _check_data(data, learner)
    if closed is None:
        closed = np.asarray(learner.loo_logpdf(arr), dtype=np.float64)
    ref = refit_loo_logpdf(learner, arr)
    both_inf = (closed == ref) & np.isinf(ref)
    with np.errstate(invalid="ignore"):
        diff = np.where(both_inf, 0.0, np.abs(closed - ref))
    bad = ~(diff <= atol + rtol * np.abs(np.where(both_inf, 0.0, ref)))
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(
            f"learner.loo_logpdf disagrees with refitting at index {idx}: closed form {closed[idx]!r}, "
            f"refit {ref[idx]!r} (rtol={rtol}, atol={atol})"
        )
    return float(np.max(diff)) if diff.size else 0.0


def cv_and_nu_from_losses(losses: Any, want_nu: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """``(CV, nu)`` of per-sample leave-one-out losses over the last axis: eq. 6's mean and eq. 9's
    ``(1/n) sum_i (l_i - CV)^2`` (two-pass); ``+inf`` where a loss is ``+inf`` (nu too)."""
    l = np.asarray(losses, dtype=np.float64)
    if l.ndim < 1 or l.shape[-1] < 1:
        raise ValueError(f"losses={short_repr(losses)} must have a last axis of at least one sample")
    n = l.shape[-1]
    ones = np.full(n, 1.0 / n)
    with np.errstate(invalid="ignore"):
        cv = l @ ones
        infinite = np.isposinf(cv)
        nu = None
        if want_nu:
            dev = l - cv[..., None]
            np.multiply(dev, dev, out=dev)
            nu = dev @ ones
    return _finish(cv, nu, infinite, np.full(cv.shape, float(n)))


def _blocks(arr: np.ndarray, ax: int):
    """Slices of the flattened dataset axes, :data:`BLOCK_ROWS` at a time."""
    lead = arr.shape[:ax]
    flat = arr.reshape((-1,) + arr.shape[ax:])
    N = flat.shape[0]
    rows = max(1, min(BLOCK_ROWS, N))
    return lead, flat, [(i, min(N, i + rows)) for i in range(0, N, rows)]


def _loss_block(learner: Any, block: np.ndarray) -> np.ndarray:
    """``-loo_logpdf`` of a block of validated data (the closed form without re-validating)."""
    fn = getattr(learner, "loo_logpdf", None)
    if not callable(fn):
        return -refit_loo_logpdf(learner, block)
    out = np.asarray(fn(block), dtype=np.float64)
    want = block.shape[: _sample_axis(block, learner) + 1]
    if out.shape != want:
        raise ValueError(
            f"learner.loo_logpdf returned shape {out.shape} for data of shape {block.shape}; expected {want}"
        )
    return np.negative(out, out=out)


def likelihood_cv_and_variance(data: Any, learner: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(CV(D), nu(D))`` (eqs. 6, 9) of each dataset of ``data`` (shape ``(..., n, *obs)``)."""
    check_likelihood_learner(learner)
    arr = _check_data(data, learner)
    ax = _sample_axis(arr, learner)
    lead, flat, blocks = _blocks(arr, ax)
    cv = np.empty(flat.shape[0])
    nu = np.empty(flat.shape[0])
    for i, j in blocks:
        c, v = cv_and_nu_from_losses(_loss_block(learner, flat[i:j]))
        cv[i:j] = c
        nu[i:j] = v
    return cv.reshape(lead), nu.reshape(lead)


def likelihood_cv(data: Any, learner: Any) -> np.ndarray:
    """``CV(D)``, eq. 6, of each dataset of ``data``."""
    return likelihood_cv_and_variance(data, learner)[0]


def _fused_estimates(learner: Any, flat: np.ndarray, k: int, out: np.ndarray) -> bool:
    """``out[:] = (zeta_hat, nu, CV(D), CV(D^{-k}))`` by the learner's ``loo_estimates`` fused kernel
    (``(CV(D^{-k}), CV(D), nu(D))``, with ``nu = +inf`` where CV is, as :func:`cv_and_nu_from_losses`);
    False (``out`` untouched) where it has none or it returns None."""
    fused = getattr(learner, "loo_estimates", None)
    got = fused(flat, k) if callable(fused) else None
    if got is None:
        return False
    cv_h, cv, v = (np.asarray(a, dtype=np.float64) for a in got)
    if not cv_h.shape == cv.shape == v.shape == (flat.shape[0],):
        raise ValueError(
            f"learner.loo_estimates returned shapes {cv_h.shape}, {cv.shape}, {v.shape} for {flat.shape[0]} datasets"
        )
    with np.errstate(invalid="ignore"):
        out[0] = cv_h - cv
    out[1] = np.where(np.isposinf(cv), np.inf, v)
    out[2], out[3] = cv, cv_h
    return True


def likelihood_estimates(data: Any, learner: Any, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(zeta_hat, nu(D), CV(D), CV(D^{-k}))`` of each dataset of ``data`` in one pass: ``D^{-k}`` the
    first ``n - k`` observations, ``zeta_hat = CV(D^{-k}) - CV(D)`` (eq. 7), ``nu`` eq. 9's of all of D."""
    check_likelihood_learner(learner)
    k = check_int(k, "k", low=1)
    arr = _check_data(data, learner, min_n=k + 2)
    ax = _sample_axis(arr, learner)
    lead, flat, blocks = _blocks(arr, ax)
    n = arr.shape[ax]
    out = np.empty((4, flat.shape[0]))
    if _fused_estimates(learner, flat, k, out):
        blocks = []
    for i, j in blocks:
        block = flat[i:j]
        cv_h, _ = cv_and_nu_from_losses(_loss_block(learner, block[:, : n - k]), want_nu=False)
        cv, v = cv_and_nu_from_losses(_loss_block(learner, block))
        with np.errstate(invalid="ignore"):
            out[0, i:j] = cv_h - cv
        out[1, i:j], out[2, i:j], out[3, i:j] = v, cv, cv_h
    zh, nu, cv_all, cv_head = (row.reshape(lead) for row in out)
    return zh, nu, cv_all, cv_head


def likelihood_zeta_hat_and_nu(data: Any, learner: Any, k: int) -> tuple[np.ndarray, np.ndarray]:
    """``(zeta_hat, nu(D))`` of each dataset (:func:`likelihood_estimates`)."""
    zh, nu, _, _ = likelihood_estimates(data, learner, k)
    return zh, nu


def likelihood_zeta_hat(data: Any, learner: Any, k: int) -> np.ndarray:
    """Learning progress, eq. 7: ``CV(D^{-k}) - CV(D)`` of each dataset of ``data``."""
    return likelihood_zeta_hat_and_nu(data, learner, k)[0]


def likelihood_zeta(data: Any, learner: Any, k: int, alpha: float, margin: str = "paper") -> np.ndarray:
    """Eq. 8: ``zeta_hat + alpha sqrt(nu)`` (``margin="paper"``) or ``+ alpha sqrt(2 nu)`` (``"eq12"``)."""
    alpha = check_real(alpha, "alpha", low=0.0)
    factor = margin_factor(margin)
    zh, nu = likelihood_zeta_hat_and_nu(data, learner, k)
    return add_margin(zh, nu, alpha, factor)


# ------------------------------------------------------------------------ the predicted constant
def zeta_hat_limit_any(trace: float, k: int) -> float:
    """``lim n^2 <zeta_hat> = (k / 2) tr(J^-1 K)``."""
    k = check_int(k, "k", low=1)
    t = check_real(trace, "trace")
    return 0.5 * k * t


def model_parameters(model: Any) -> tuple[np.ndarray, Any]:
    """The free parameters of one fitted model (leading dataset axis of size 1) as a flat vector,
    and a function ``rebuild(theta)`` giving the model back with ``theta``: the model must be a float
    array or a mapping of float arrays (TypeError otherwise)."""
    if isinstance(model, np.ndarray):
        keys: list[Any] = [None]
        leaves = [model]
    elif isinstance(model, Mapping):
        keys = [key for key, v in model.items() if np.asarray(v).dtype.kind == "f"]
        leaves = [np.asarray(model[key]) for key in keys]
    else:
        raise TypeError(
            f"model={short_repr(model)} must be a float array or a mapping of float arrays to be differentiated "
            "numerically; give the learner a takeuchi_trace(law) closed form otherwise"
        )
    shapes = [leaf.shape for leaf in leaves]
    theta = np.concatenate([leaf.ravel() for leaf in leaves]) if leaves else np.empty(0)

    def rebuild(t: np.ndarray) -> Any:
        parts, pos = [], 0
        for shape in shapes:
            size = int(np.prod(shape))
            parts.append(np.asarray(t[pos : pos + size]).reshape(shape))
            pos += size
        if keys == [None]:
            return parts[0]
        out = dict(model)
        out.update(zip(keys, parts))
        return out

    return theta, rebuild


def numerical_takeuchi_trace(
    learner: Any, law: Any, *, rng: Any = None, size: int = 200_000, step: float = 1e-4, model: Any = None
) -> float:
    """``tr(J^-1 K)`` by central finite differences of ``logpdf`` in the model's parameters.

    ``size`` observations are drawn from ``law`` (``law.sample(rng, (1, size))``); the model is fitted
    on them (unless ``model`` is given), so that the mean score there is zero; ``J`` is minus the
    mean Hessian of ``logpdf`` and ``K`` the mean outer product of its gradient, over those
    observations. The model must be differentiable in its float leaves (:func:`model_parameters`).
    """
    check_likelihood_learner(learner)
    size = check_int(size, "size", low=10)
    step = check_real(step, "step", low=0.0, low_open=True)
    x = np.asarray(law.sample(as_rng(rng), (1, size)), dtype=np.float64)
    if model is None:
        model = learner.fit(x)
    theta, rebuild = model_parameters(model)
    d = theta.size
    if d == 0:
        raise ValueError(f"model={short_repr(model)} has no float parameters to differentiate")
    h = step * np.maximum(1.0, np.abs(theta))

    def f(t: np.ndarray) -> np.ndarray:
        return _logpdf(learner, rebuild(t), x, (1, size))[0]

    f0 = f(theta)
    plus, minus = [], []
    for a in range(d):
        e = np.zeros(d)
        e[a] = h[a]
        plus.append(f(theta + e))
        minus.append(f(theta - e))
    grad = np.stack([(plus[a] - minus[a]) / (2 * h[a]) for a in range(d)])
    hess = np.empty((d, d))
    for a in range(d):
        hess[a, a] = np.mean(plus[a] - 2 * f0 + minus[a]) / h[a] ** 2
        for b in range(a + 1, d):
            ea, eb = np.zeros(d), np.zeros(d)
            ea[a], eb[b] = h[a], h[b]
            v = f(theta + ea + eb) - f(theta + ea - eb) - f(theta - ea + eb) + f(theta - ea - eb)
            hess[a, b] = hess[b, a] = np.mean(v) / (4 * h[a] * h[b])
    J = -hess
    K = grad @ grad.T / size
    try:
        return float(np.trace(np.linalg.solve(J, K)))
    except np.linalg.LinAlgError:
        raise ValueError(
            f"the Hessian of learner.logpdf in the model's parameters is singular at {short_repr(theta)}: "
            "the parameters are redundant (give the model free parameters only)"
        ) from None


def takeuchi_trace(learner: Any, law: Any, **numerical: Any) -> float:
    """``tr(J^-1 K)`` for ``learner`` on data from ``law``: the learner's ``takeuchi_trace(law)`` closed
    form when it has one, else :func:`numerical_takeuchi_trace` (keyword arguments passed on)."""
    fn = getattr(learner, "takeuchi_trace", None)
    if callable(fn):
        return float(fn(law))
    return numerical_takeuchi_trace(learner, law, **numerical)
