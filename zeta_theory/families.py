"""Reference likelihood learners with closed forms, and the data laws they are checked on.

Learners (the protocol of :mod:`zeta_theory.likelihood`: ``fit``, ``logpdf``, closed-form
``loo_logpdf``, the closed-form ``takeuchi_trace(law)`` and the pseudo-true model ``pseudo_true(law)``):

* :class:`GaussianLearner`: a normal model, mean and variance (``variance=None``) or the mean
  alone with a known variance; maximum likelihood, or with ``prior`` the posterior-mean plug-in of a
  conjugate prior (normal-inverse-gamma ``(mu0, kappa0, a0, b0)``, with the variance ``b_n / a_n``,
  the inverse of the posterior mean precision; or normal ``(mu0, kappa0)`` for the mean with a
  known variance). Leave-one-out by downdating the mean and the sum of squares.
* :class:`PoissonLearner`: rate ``(a + sum x) / (b + n)`` (``prior=(a, b)``, a Gamma prior's
  posterior mean; ``prior=None``: maximum likelihood).
* :class:`LinearGaussianLearner`: ``y = x . beta + noise`` with unknown noise variance,
  observations ``(x_1..x_p, y)``; least squares or ridge (``ridge > 0``); leave-one-out by the
  hat-matrix identity ``y_i - x_i . beta^{-i} = e_i / (1 - h_ii)`` and a downdate of the residual
  sum of squares.
* :class:`CategoricalLearner`: the paper's Dirichlet learner on category labels.

Laws (``sample(rng, shape) -> (*shape, *obs)`` and their moments): :class:`GaussianLaw`,
:class:`LaplaceLaw`, :class:`PoissonLaw`, :class:`RegressionLaw`, :class:`CategoricalLaw`;
:func:`law_from_spec` and :func:`learner_from_spec` read them from plain mappings (case files).

Takeuchi's trace ``tr(J^-1 K)`` in closed form (``kappa`` the kurtosis ``E(x - mu)^4 / sigma^4``):
Gaussian with unknown variance ``1 + (kappa - 1) / 2`` (2 on normal data, 3.5 on Laplace data);
known variance ``sigma0^2``: ``Var x / sigma0^2``; Poisson ``Var x / E x``; linear-Gaussian with
``p`` coefficients on a standard-normal design ``p + (kappa_noise - 1) / 2``; categorical ``2 C1``
(:func:`zeta_theory.asymptotics.c1`: ``S+ - 1`` plus the prior put off the support).
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.special import gammaln

from zeta_theory.asymptotics import c1
from zeta_theory.learners import DirichletLearner
from zeta_theory.tags import Tags
from zeta_theory.validation import check_int, check_probability_vector, check_real, short_repr

__all__ = [
    "LAWS",
    "LEARNERS",
    "CategoricalLaw",
    "CategoricalLearner",
    "GaussianLaw",
    "GaussianLearner",
    "LaplaceLaw",
    "LinearGaussianLearner",
    "PoissonLaw",
    "PoissonLearner",
    "RegressionLaw",
    "law_from_spec",
    "learner_from_spec",
]

_LOG_2PI = math.log(2 * math.pi)


def _tags() -> Tags:
    return Tags(observations="any", likelihood=True, closed_form_loo=True, has_loss=True, has_learner=True)


def _gauss_logpdf(r: np.ndarray, var: np.ndarray) -> np.ndarray:
    """``log N(r; 0, var)``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        out = r * r / var
        out += np.log(var)
        out += _LOG_2PI
        out *= -0.5
    return out


#: Largest table (entries) a tabulated leave-one-out kernel builds per block.
_TABLE_MAX = 1 << 16


def _whole_numbers(x: np.ndarray) -> np.ndarray | None:
    """``x`` as ``intp`` when every entry is a non-negative whole number that fits, else None."""
    with np.errstate(invalid="ignore"):
        xi = x.astype(np.intp)
    if xi.size and ((xi != x).any() or xi.min() < 0):
        return None
    return xi


def _sym_inverse(g: Mapping[tuple[int, int], np.ndarray], p: int) -> dict[tuple[int, int], np.ndarray]:
    """The upper triangle ``{(j, k): (A^-1)_jk}`` of symmetric ``p x p`` matrices (``p <= 3``) given by
    their upper triangle ``g``, by the adjugate (batched over the entries' shape)."""
    if p == 1:
        return {(0, 0): 1.0 / g[0, 0]}
    if p == 2:
        det = g[0, 0] * g[1, 1] - g[0, 1] * g[0, 1]
        return {(0, 0): g[1, 1] / det, (0, 1): -g[0, 1] / det, (1, 1): g[0, 0] / det}
    a, b, c, d, e, f = g[0, 0], g[0, 1], g[0, 2], g[1, 1], g[1, 2], g[2, 2]
    adj = {
        (0, 0): d * f - e * e,
        (0, 1): c * e - b * f,
        (0, 2): b * e - c * d,
        (1, 1): a * f - c * c,
        (1, 2): b * c - a * e,
        (2, 2): a * d - b * b,
    }
    det = a * adj[0, 0] + b * adj[0, 1] + c * adj[0, 2]
    return {jk: v / det for jk, v in adj.items()}


# ----------------------------------------------------------------------------------- laws
class _Law:
    obs_shape: tuple[int, ...] = ()
    name = ""

    def spec(self) -> dict[str, Any]:  # pragma: no cover - overridden
        raise NotImplementedError

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.spec().items() if k != "law")
        return f"{type(self).__name__}({args})"

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and self.spec() == other.spec()

    def __hash__(self) -> int:
        return hash(repr(self))


class GaussianLaw(_Law):
    """Normal observations ``N(loc, scale^2)``."""

    name = "gaussian"

    def __init__(self, loc: float = 0.0, scale: float = 1.0):
        self.loc = check_real(loc, "loc")
        self.scale = check_real(scale, "scale", low=0.0, low_open=True)
        self.mean, self.var, self.kurtosis = self.loc, self.scale**2, 3.0

    def spec(self) -> dict[str, Any]:
        return {"law": self.name, "loc": self.loc, "scale": self.scale}

    def sample(self, rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
        return rng.normal(self.loc, self.scale, size=shape)


class LaplaceLaw(_Law):
    """Laplace observations (density ``exp(-|x - loc| / scale) / (2 scale)``): variance ``2 scale^2``,
    kurtosis 6 (excess 3)."""

    name = "laplace"

    def __init__(self, loc: float = 0.0, scale: float = 1.0):
        self.loc = check_real(loc, "loc")
        self.scale = check_real(scale, "scale", low=0.0, low_open=True)
        self.mean, self.var, self.kurtosis = self.loc, 2 * self.scale**2, 6.0

    def spec(self) -> dict[str, Any]:
        return {"law": self.name, "loc": self.loc, "scale": self.scale}

    def sample(self, rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
        return rng.laplace(self.loc, self.scale, size=shape)


class PoissonLaw(_Law):
    """Poisson counts of mean ``rate`` (as floats)."""

    name = "poisson"

    def __init__(self, rate: float = 3.0):
        self.rate = check_real(rate, "rate", low=0.0, low_open=True)
        self.mean, self.var, self.kurtosis = self.rate, self.rate, 3.0 + 1.0 / self.rate

    def spec(self) -> dict[str, Any]:
        return {"law": self.name, "rate": self.rate}

    def sample(self, rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
        return rng.poisson(self.rate, size=shape).astype(np.float64)


class RegressionLaw(_Law):
    """``y = x . coef + noise``: observations ``(x_1..x_p, y)`` with a standard-normal design (the first
    column all ones when ``intercept``) and Gaussian or Laplace noise of scale ``scale``."""

    name = "regression"
    NOISES = ("gaussian", "laplace")
    FEATURE_LAWS = ("gaussian",)

    def __init__(
        self,
        coef: Any = (1.0, -0.5),
        noise: str = "gaussian",
        scale: float = 1.0,
        intercept: bool = False,
        design: str = "gaussian",
    ):
        arr = np.asarray(coef, dtype=np.float64)
        if arr.ndim != 1 or arr.size < 1 or not np.isfinite(arr).all():
            raise ValueError(f"coef={short_repr(coef)} must be a non-empty list of finite numbers (one per feature)")
        if noise not in self.NOISES:
            raise ValueError(f"noise={noise!r} must be one of {', '.join(self.NOISES)}")
        if design not in self.FEATURE_LAWS:
            raise ValueError(f"design={design!r} must be one of {', '.join(self.FEATURE_LAWS)}")
        if not isinstance(intercept, bool):
            raise TypeError(f"intercept={intercept!r} must be True or False")
        self.coef = tuple(float(c) for c in arr)
        self.noise, self.design, self.intercept = noise, design, intercept
        self.scale = check_real(scale, "scale", low=0.0, low_open=True)
        self.p = arr.size
        self.obs_shape = (self.p + 1,)
        self.noise_var = self.scale**2 * (1.0 if noise == "gaussian" else 2.0)
        self.noise_kurtosis = 3.0 if noise == "gaussian" else 6.0

    def spec(self) -> dict[str, Any]:
        return {
            "law": self.name,
            "coef": list(self.coef),
            "noise": self.noise,
            "scale": self.scale,
            "intercept": self.intercept,
            "design": self.design,
        }

    def sample(self, rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
        out = np.empty((*shape, self.p + 1))
        out[..., : self.p] = rng.standard_normal((*shape, self.p))
        if self.intercept:
            out[..., 0] = 1.0
        eps = rng.normal(0.0, self.scale, shape) if self.noise == "gaussian" else rng.laplace(0.0, self.scale, shape)
        out[..., self.p] = out[..., : self.p] @ np.asarray(self.coef) + eps
        return out


class CategoricalLaw(_Law):
    """Category labels ``0..S-1`` with probabilities ``p`` (as floats)."""

    name = "categorical"

    def __init__(self, p: Any = (0.6, 0.3, 0.1)):
        self.p = tuple(float(x) for x in check_probability_vector(p, "p", atol=1e-6))

    def spec(self) -> dict[str, Any]:
        return {"law": self.name, "p": list(self.p)}

    def sample(self, rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
        return rng.choice(len(self.p), size=shape, p=np.asarray(self.p)).astype(np.float64)


#: The laws by name (``law_from_spec``), with the keys each accepts.
LAWS: dict[str, tuple[type, tuple[str, ...]]] = {
    "gaussian": (GaussianLaw, ("loc", "scale")),
    "laplace": (LaplaceLaw, ("loc", "scale")),
    "poisson": (PoissonLaw, ("rate",)),
    "regression": (RegressionLaw, ("coef", "noise", "scale", "intercept", "design")),
    "categorical": (CategoricalLaw, ("p",)),
}


def _from_spec(spec: Any, what: str, key: str, table: Mapping[str, tuple[type, tuple[str, ...]]]) -> Any:
    if isinstance(spec, str):
        spec = {key: spec}
    if not isinstance(spec, Mapping):
        raise TypeError(f"{what}={short_repr(spec)} must be a mapping with a {key!r} key (or a name)")
    name = spec.get(key)
    if not isinstance(name, str) or name not in table:
        raise ValueError(f"{what}: {key}={name!r} must be one of {', '.join(table)}")
    cls, keys = table[name]
    extra = [k for k in spec if k != key and k not in keys]
    if extra:
        raise ValueError(f"{what} ({name}): unknown key {extra[0]!r} (allowed: {', '.join(keys) or 'none'})")
    kwargs = {k: v for k, v in spec.items() if k != key}
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} ({name}): {exc}") from None


def law_from_spec(spec: Any) -> Any:
    """A law from a mapping such as ``{"law": "laplace", "scale": 1.0}`` (or a law object itself).
    Names and keys: :data:`LAWS`; ValueError naming an unknown name or key."""
    if isinstance(spec, _Law):
        return spec
    return _from_spec(spec, "law", "law", LAWS)


def _check_law(law: Any, *attrs: str) -> Any:
    missing = [a for a in attrs if not hasattr(law, a)]
    if missing:
        raise ValueError(f"law={short_repr(law)} has no {missing[0]!r}: this closed form needs {', '.join(attrs)}")
    return law


# ----------------------------------------------------------------------------------- learners
class GaussianLearner:
    """A normal model of scalar observations (``data`` of shape ``(..., n)``).

    Parameters
    ----------
    variance : float, optional
        None: the variance is a parameter too (d = 2); a number: known variance, the mean alone
        (d = 1).
    prior : tuple, optional
        None: maximum likelihood. Unknown variance: ``(mu0, kappa0, a0, b0)`` of a
        normal-inverse-gamma prior (model: the posterior mean of the mean, and ``b_n / a_n``); known
        variance: ``(mu0, kappa0)``, a normal prior of variance ``variance / kappa0`` on the mean.
    """

    obs_ndim = 0

    def __init__(self, variance: float | None = None, prior: Any = None):
        self.variance = None if variance is None else check_real(variance, "variance", low=0.0, low_open=True)
        want = 4 if self.variance is None else 2
        if prior is not None:
            vals = tuple(prior) if isinstance(prior, list | tuple) else None
            if vals is None or len(vals) != want:
                names = "(mu0, kappa0, a0, b0)" if want == 4 else "(mu0, kappa0)"
                raise ValueError(f"prior={short_repr(prior)} must be None or {names}")
            mu0 = check_real(vals[0], "prior mu0")
            rest = tuple(check_real(v, "prior", low=0.0) for v in vals[1:])
            prior = (mu0, *rest)
        self.prior = prior
        self.n_params = 2 if self.variance is None else 1
        #: smallest n for which the leave-one-out fit is defined
        self.n_min = 3 if self.variance is None and (prior is None or prior[3] == 0) else 2

    def __repr__(self) -> str:
        return f"GaussianLearner(variance={self.variance!r}, prior={self.prior!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, GaussianLearner) and repr(self) == repr(other)

    def __hash__(self) -> int:
        return hash(repr(self))

    def __zeta_tags__(self) -> Tags:
        return _tags()

    def _model(self, n: Any, m: np.ndarray, ss: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(mean, variance)`` of the model fitted to ``n`` points of mean ``m`` and sum of squares ``ss``."""
        if self.prior is None:
            var = ss / n if self.variance is None else np.full(np.shape(m), self.variance)
            return m, var
        mu0, kappa0 = self.prior[0], self.prior[1]
        kappa = kappa0 + n
        mu = (kappa0 * mu0 + n * m) / kappa
        if self.variance is not None:
            return mu, np.full(np.shape(m), self.variance)
        a = self.prior[2] + 0.5 * n
        b = self.prior[3] + 0.5 * ss + 0.5 * kappa0 * n * (m - mu0) ** 2 / kappa
        return mu, b / a

    def fit(self, data: Any) -> dict[str, np.ndarray]:
        x = np.asarray(data, dtype=np.float64)
        n = x.shape[-1]
        m = x.mean(axis=-1)
        d = x - m[..., None]
        ss = np.einsum("...i,...i->...", d, d)
        mu, var = self._model(n, m, ss)
        if self.variance is not None:
            return {"mean": mu}
        return {"mean": mu, "var": var}

    def _var(self, model: Mapping[str, Any]) -> np.ndarray:
        return np.asarray(model["var"]) if self.variance is None else np.asarray(self.variance)

    def logpdf(self, model: Mapping[str, Any], x: Any) -> np.ndarray:
        x = np.asarray(x, dtype=np.float64)
        mu = np.asarray(model["mean"])[..., None]
        var = self._var(model)
        return _gauss_logpdf(x - mu, var[..., None] if var.ndim else var)

    def loo_logpdf(self, data: Any) -> np.ndarray:
        x = np.asarray(data, dtype=np.float64)
        n = x.shape[-1]
        m = x @ np.full(n, 1.0 / n)
        d = x - m[..., None]
        if self.prior is None:
            return self._loo_ml(d, n)
        ss = np.einsum("...i,...i->...", d, d)
        # without i: mean m_i = m - d_i / (n-1), sum of squares ss - n/(n-1) d_i^2
        m_i = m[..., None] - d / (n - 1)
        ss_i = np.maximum(ss[..., None] - (n / (n - 1)) * d * d, 0.0)
        mu_i, var_i = self._model(n - 1, m_i, ss_i)
        return _gauss_logpdf(x - mu_i, var_i)

    def loo_estimates(self, data: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``(CV(D^{-k}), CV(D), nu(D))`` of validated datasets ``data`` (shape ``(N, n)``) by the compiled
        fused kernel (maximum likelihood, mean and variance, at least :data:`_COMPILED_MIN_OBS`
        observations, numba installed), or None where it does not apply (then :meth:`loo_logpdf`'s
        path). The same numbers within rounding (``tests/test_likelihood_speed.py``)."""
        x = np.asarray(data)
        if type(self) is not GaussianLearner:  # a subclass may change loo_logpdf: the kernel is this class's
            return None
        if self.prior is not None or self.variance is not None or x.ndim != 2 or x.dtype != np.float64:
            return None
        if x.size < _COMPILED_MIN_OBS or x.shape[1] - k < self.n_min:
            return None
        kernels = _compiled_kernels("gauss")
        if kernels is None:
            return None
        return _fused(np.ascontiguousarray(x), k, kernels)

    def _loo_ml(self, d: np.ndarray, n: int) -> np.ndarray:
        """Maximum likelihood's leave-one-out log-densities from the deviations ``d = x - mean``, in
        place: ``x_i - m_i = n/(n-1) d_i`` and ``ss_i = ss - n/(n-1) d_i^2``."""
        c = n / (n - 1.0)
        d *= d  # d^2
        if self.variance is not None:
            d *= -0.5 * c * c / self.variance
            d -= 0.5 * (_LOG_2PI + math.log(self.variance))
            return d
        ss = d @ np.ones(n)
        r2 = d * (c * c)
        d *= -c
        d += ss[..., None]
        np.maximum(d, 0.0, out=d)
        d *= 1.0 / (n - 1)  # var_i
        with np.errstate(divide="ignore", invalid="ignore"):
            r2 /= d
            np.log(d, out=d)
        d += r2
        d += _LOG_2PI
        d *= -0.5
        return d

    def pseudo_true(self, law: Any) -> dict[str, np.ndarray]:
        """The model the fit tends to on data from ``law`` (leading dataset axis of size 1)."""
        _check_law(law, "mean", "var")
        if self.variance is not None:
            return {"mean": np.array([law.mean])}
        return {"mean": np.array([law.mean]), "var": np.array([law.var])}

    def takeuchi_trace(self, law: Any) -> float:
        """``1 + (kurtosis - 1) / 2`` (mean and variance), ``Var x / variance`` (known variance)."""
        if self.variance is not None:
            return float(_check_law(law, "var").var / self.variance)
        return 1.0 + 0.5 * (float(_check_law(law, "kurtosis").kurtosis) - 1.0)


class PoissonLearner:
    """A Poisson model of counts (``data`` of shape ``(..., n)``, non-negative whole numbers):
    rate ``(a + sum x) / (b + n)`` with ``prior=(a, b)`` (a Gamma prior's posterior mean), the sample
    mean with ``prior=None``."""

    obs_ndim = 0
    n_params = 1

    def __init__(self, prior: Any = None):
        if prior is not None:
            vals = tuple(prior) if isinstance(prior, list | tuple) else ()
            if len(vals) != 2:
                raise ValueError(f"prior={short_repr(prior)} must be None or (a, b), a Gamma prior's shape and rate")
            prior = (check_real(vals[0], "prior a", low=0.0), check_real(vals[1], "prior b", low=0.0))
        self.prior = prior
        self.n_min = 2

    def __repr__(self) -> str:
        return f"PoissonLearner(prior={self.prior!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, PoissonLearner) and self.prior == other.prior

    def __hash__(self) -> int:
        return hash(repr(self))

    def __zeta_tags__(self) -> Tags:
        return _tags()

    @staticmethod
    def _counts(data: Any) -> np.ndarray:
        x = np.asarray(data, dtype=np.float64)
        if x.size and (x.min() < 0 or not np.array_equal(x, np.floor(x))):
            raise ValueError(f"data={short_repr(data)} must hold non-negative whole numbers (Poisson counts)")
        return x

    def _rate(self, total: np.ndarray, n: Any) -> np.ndarray:
        a, b = self.prior if self.prior is not None else (0.0, 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            return (total + a) / (n + b)

    def fit(self, data: Any) -> dict[str, np.ndarray]:
        x = self._counts(data)
        return {"rate": self._rate(x.sum(axis=-1), x.shape[-1])}

    @staticmethod
    def _logpmf(x: np.ndarray, rate: np.ndarray) -> np.ndarray:
        top = int(x.max()) if x.size else 0
        table = gammaln(np.arange(top + 1.0) + 1.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            out = np.where(x > 0, x * np.log(rate), 0.0)
        out -= rate
        out -= np.take(table, x.astype(np.intp))
        return out

    def logpdf(self, model: Mapping[str, Any], x: Any) -> np.ndarray:
        x = self._counts(x)
        return self._logpmf(x, np.asarray(model["rate"])[..., None])

    def loo_logpdf(self, data: Any) -> np.ndarray:
        x = np.asarray(data, dtype=np.float64)
        xi = _whole_numbers(x)
        if xi is None:  # not small whole numbers: validate (ValueError) and use the formula
            x = self._counts(data)
        n = x.shape[-1]
        total = x @ np.ones(n)
        if xi is not None:
            fast = self._loo_tabulated(xi, total, n)
            if fast is not None:
                return fast
        return self._logpmf(x, self._rate(total[..., None] - x, n - 1))

    def _loo_tabulated(self, xi: np.ndarray, total: np.ndarray, n: int) -> np.ndarray | None:
        """The leave-one-out log-pmf gathered from a table over the pairs ``(x_i, S - x_i)``: the
        values :meth:`_logpmf` gives, bit for bit (``S`` the dataset's total; None when the table
        would be large)."""
        if not xi.size:
            return None
        top, tmax = int(xi.max()), int(total.max())
        if (top + 1) * (tmax + 1) > _TABLE_MAX:
            return None
        rest = np.arange(tmax + 1.0)
        table = self._logpmf(np.arange(top + 1.0)[:, None], self._rate(rest, n - 1)[None, :])
        # x_i * (tmax + 1) + (S - x_i) = x_i * tmax + S
        idx = xi * tmax
        idx += total.astype(np.intp)[..., None]
        return np.take(table.ravel(), idx, mode="clip")

    def pseudo_true(self, law: Any) -> dict[str, np.ndarray]:
        return {"rate": np.array([float(_check_law(law, "mean").mean)])}

    def takeuchi_trace(self, law: Any) -> float:
        """``Var x / E x`` (1 on Poisson data)."""
        _check_law(law, "mean", "var")
        return float(law.var / law.mean)


# ------------------------------------------------ compiled fused kernels (optional: needs numba)
#: Fewest observations (datasets x n) for which :meth:`LinearGaussianLearner.loo_estimates` uses
#: the compiled kernel: below it, the numpy kernel costs less than loading the compiled code.
_COMPILED_MIN_OBS = 1 << 16
#: Datasets per block of the compiled kernels (their per-observation terms W and T between the two
#: compiled passes; 128..2048 measured at n = 50: 2048 the fastest, by a few percent).
_FUSED_ROWS = 2048
#: The compiled kernels once built (``"ls2"``, ``"gauss"``), or why they could not be (``"unavailable"``).
_COMPILED: dict[str, Any] = {}


def _inv2(a11: float, a12: float, a22: float, v1: float, v2: float) -> tuple[float, float, float, float, float]:
    """``(A^-1_11, 2 A^-1_12, A^-1_22, beta_1, beta_2)`` of the Gram matrix ``A`` (upper triangle
    ``a``) and ``X'y = v``, by the adjugate (the numpy kernel's explicit formulas)."""
    det = a11 * a22 - a12 * a12
    i11 = a22 / det
    i12 = -a12 / det
    i22 = a11 / det
    return i11, 2.0 * i12, i22, i11 * v1 + i12 * v2, i12 * v1 + i22 * v2


def _ls2_terms(z: np.ndarray, k: int, W: np.ndarray, T: np.ndarray, x1: np.ndarray, x2: np.ndarray,
               y: np.ndarray, eh: np.ndarray, ef: np.ndarray) -> None:  # fmt: skip
    """Least squares of two coefficients, leave-one-out of the head ``D^{-k}`` and of ``D``, dataset by
    dataset of ``z`` (shape ``(b, n, 3)``): for each left-out observation, ``w_i = RSS_{-i}`` into
    ``W[d, off + i]`` and ``t_i = (m - 1) c_i^2 / w_i`` into ``T[d, off + i]`` (``c_i = e_i / (1 - h_ii)``
    the leave-one-out residual, ``m`` the fit's size; ``off = 0`` for the head's ``n - k``, ``n - k``
    for D's ``n``). The Gram sums of D are the head's plus its last ``k`` observations, and both fits'
    residuals and leverages come from the same loads and products of each observation.

    Per observation and fit one division: with ``a = 1 - h_ii`` and ``q = RSS a - e^2``, ``w = q / a``
    and ``t = (m - 1) e^2 / (a q)``, both from ``1 / (a q)``. Where ``a`` or ``q`` is not positive (a
    leverage of 1, a perfect fit), the numpy kernel's own formula (NaN there)."""
    N, n = z.shape[0], z.shape[1]
    mh = n - k
    for d in range(N):
        for i in range(n):
            x1[i] = z[d, i, 0]
            x2[i] = z[d, i, 1]
            y[i] = z[d, i, 2]
        g11 = g12 = g22 = t1 = t2 = 0.0
        for i in range(mh):
            g11 += x1[i] * x1[i]
            g12 += x1[i] * x2[i]
            g22 += x2[i] * x2[i]
            t1 += x1[i] * y[i]
            t2 += x2[i] * y[i]
        hi11, hi12, hi22, hb1, hb2 = _inv2(g11, g12, g22, t1, t2)
        for i in range(mh, n):
            g11 += x1[i] * x1[i]
            g12 += x1[i] * x2[i]
            g22 += x2[i] * x2[i]
            t1 += x1[i] * y[i]
            t2 += x2[i] * y[i]
        fi11, fi12, fi22, fb1, fb2 = _inv2(g11, g12, g22, t1, t2)
        for i in range(n):
            eh[i] = y[i] - hb1 * x1[i] - hb2 * x2[i]
            ef[i] = y[i] - fb1 * x1[i] - fb2 * x2[i]
        for i in range(n):  # the squared residuals (the residuals themselves are not needed again)
            eh[i] = eh[i] * eh[i]
            ef[i] = ef[i] * ef[i]
        rh = _vec_sum(eh, mh)
        rf = _vec_sum(ef, n)
        mmh = mh - 1.0
        mmf = n - 1.0
        bad = 0
        for i in range(mh):  # both fits
            u = x1[i]
            v = x2[i]
            uu = u * u
            uv = u * v
            vv = v * v
            a = 1.0 - hi11 * uu - hi12 * uv - hi22 * vv
            q = rh * a - eh[i]
            inv = 1.0 / (a * q)
            W[d, i] = q * q * inv
            T[d, i] = mmh * eh[i] * inv
            bad += not (a > 0.0 and q > 0.0)
            a = 1.0 - fi11 * uu - fi12 * uv - fi22 * vv
            q = rf * a - ef[i]
            inv = 1.0 / (a * q)
            W[d, mh + i] = q * q * inv
            T[d, mh + i] = mmf * ef[i] * inv
            bad += not (a > 0.0 and q > 0.0)
        for i in range(mh, n):  # D's last k
            u = x1[i]
            v = x2[i]
            a = 1.0 - fi11 * (u * u) - fi12 * (u * v) - fi22 * (v * v)
            q = rf * a - ef[i]
            inv = 1.0 / (a * q)
            W[d, mh + i] = q * q * inv
            T[d, mh + i] = mmf * ef[i] * inv
            bad += not (a > 0.0 and q > 0.0)
        if bad:  # the formula where a or q is not positive (e^2 and the residual's sign: e c = e^2 / a)
            for i in range(n):
                u = x1[i]
                v = x2[i]
                for which in range(2):
                    if which == 0 and i >= mh:
                        continue
                    i11, i12, i22, rss, ee, mm, col = (
                        (hi11, hi12, hi22, rh, eh[i], mmh, i)
                        if which == 0
                        else (fi11, fi12, fi22, rf, ef[i], mmf, mh + i)
                    )
                    a = 1.0 - i11 * (u * u) - i12 * (u * v) - i22 * (v * v)
                    if not (a > 0.0 and rss * a - ee > 0.0):
                        w = max(rss - ee / a, 0.0)
                        W[d, col] = w
                        T[d, col] = mm * (ee / (a * a)) / w


def _gauss_terms(x: np.ndarray, k: int, W: np.ndarray, T: np.ndarray, es: np.ndarray) -> None:
    """The maximum-likelihood normal model (mean and variance), leave-one-out of the head ``D^{-k}``
    and of ``D``, dataset by dataset of ``x`` (shape ``(b, n)``): for each left-out observation
    ``w_i = ss - c d_i^2`` (``d_i = x_i - mean``, ``ss`` the sum of the ``d^2``, ``c = m / (m - 1)``,
    the numpy kernel's two-pass downdate) into ``W[d, off + i]`` and ``t_i = (m - 1) c^2 d_i^2 / w_i``
    into ``T[d, off + i]`` (``off`` as :func:`_ls2_terms`)."""
    N, n = x.shape[0], x.shape[1]
    mh = n - k
    for d in range(N):
        for which in range(2):
            m, off = (mh, 0) if which == 0 else (n, mh)
            mean = _row_sum(x, d, 0, m) / m
            for i in range(m):
                dv = x[d, i] - mean
                es[i] = dv * dv
            ss = _vec_sum(es, m)
            c = m / (m - 1.0)
            cc = (m - 1.0) * (c * c)
            for i in range(m):
                w = max(ss - c * es[i], 0.0)
                W[d, off + i] = w
                T[d, off + i] = cc * es[i] / w


def _vec_sum(x: np.ndarray, m: int) -> float:
    """``sum(x[:m])`` in four running sums."""
    r0 = r1 = r2 = r3 = 0.0
    i = 0
    while i + 4 <= m:
        r0 += x[i]
        r1 += x[i + 1]
        r2 += x[i + 2]
        r3 += x[i + 3]
        i += 4
    while i < m:
        r0 += x[i]
        i += 1
    return (r0 + r1) + (r2 + r3)


def _row_sum(x: np.ndarray, d: int, lo: int, hi: int) -> float:
    """``sum(x[d, lo:hi])`` in four running sums (no chain of dependent additions)."""
    r0 = r1 = r2 = r3 = 0.0
    i = lo
    while i + 4 <= hi:
        r0 += x[d, i]
        r1 += x[d, i + 1]
        r2 += x[d, i + 2]
        r3 += x[d, i + 3]
        i += 4
    while i < hi:
        r0 += x[d, i]
        i += 1
    return (r0 + r1) + (r2 + r3)


def _fused_finish(L: np.ndarray, T: np.ndarray, n: int, k: int, cv_head: np.ndarray, cv: np.ndarray,
                  nu: np.ndarray) -> None:  # fmt: skip
    """CV of the head and of D, and nu of D (eqs. 6, 9), from ``L = log w`` and ``T`` of
    :func:`_ls2_terms`: each loss is ``0.5 (t_i + log w_i - log(m - 1) + log 2 pi)`` (the normal
    log-density of ``c_i`` with variance ``w_i / (m - 1)``); nu two-pass, as the numpy path."""
    mh = n - k
    ch = 0.5 * (_LOG_2PI - math.log(mh - 1.0))
    cf = 0.5 * (_LOG_2PI - math.log(n - 1.0))
    for d in range(L.shape[0]):
        for i in range(mh + n):
            L[d, i] += T[d, i]  # t_i + log w_i
        cv_head[d] = 0.5 * (_row_sum(L, d, 0, mh) / mh) + ch
        mean = _row_sum(L, d, mh, mh + n) / n
        cv[d] = 0.5 * mean + cf
        for i in range(mh, mh + n):
            dv = L[d, i] - mean
            L[d, i] = dv * dv
        nu[d] = 0.25 * (_row_sum(L, d, mh, mh + n) / n)


def _fused(z: np.ndarray, k: int, kernels: tuple[Any, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(CV(D^{-k}), CV(D), nu(D))`` of datasets ``z`` (shape ``(N, n, *obs)``) by ``kernels`` (the
    terms, :func:`_ls2_terms` or :func:`_gauss_terms`, then :func:`_fused_finish`: compiled, or the
    plain functions), block by block of :data:`_FUSED_ROWS`, the logarithms by numpy between them
    (vectorised: numba's are not)."""
    terms, finish = kernels
    N, n = z.shape[0], z.shape[1]
    rows = max(1, min(_FUSED_ROWS, N))
    W = np.empty((rows, 2 * n - k))
    T = np.empty_like(W)
    scratch = [np.empty(n) for _ in range(5 if z.ndim == 3 else 1)]
    out = np.empty((3, N))
    with np.errstate(divide="ignore", invalid="ignore"):
        for i in range(0, N, rows):
            j = min(N, i + rows)
            w, t = W[: j - i], T[: j - i]
            terms(z[i:j], k, w, t, *scratch)
            np.log(w, out=w)
            finish(w, t, n, k, out[0, i:j], out[1, i:j], out[2, i:j])
    return out[0], out[1], out[2]


def _compiled_kernels(which: str = "ls2") -> tuple[Any, Any] | None:
    """The compiled terms (``which``: ``"ls2"`` :func:`_ls2_terms`, ``"gauss"`` :func:`_gauss_terms`)
    and :func:`_fused_finish` (built once, numba's on-disk cache after the first build), or None
    where numba is missing or fails (the reason in ``_COMPILED["unavailable"]``)."""
    if which in _COMPILED:
        return _COMPILED[which]
    if "unavailable" in _COMPILED:
        return None
    if importlib.util.find_spec("numba") is None:  # cheap: no import
        _COMPILED["unavailable"] = "numba is not installed (pip install 'zeta-theory[fast]')"
        return None
    try:
        from numba import njit  # lazy: numba is heavy and optional

        # error_model="numpy": a division by zero gives inf/NaN as numpy does (and lets the loops vectorise)
        jit = njit(cache=True, error_model="numpy")
        for helper in ("_row_sum", "_vec_sum", "_inv2"):  # called by the kernels: compiled first, under their names
            globals()[helper] = jit(globals()[helper])
        finish = jit(_fused_finish)
        _COMPILED["ls2"] = (jit(_ls2_terms), finish)
        _COMPILED["gauss"] = (jit(_gauss_terms), finish)
    except Exception as exc:  # pragma: no cover - a broken numba install
        _COMPILED["unavailable"] = f"numba failed: {exc!r}"
        return None
    return _COMPILED[which]


class LinearGaussianLearner:
    """Linear regression with Gaussian noise of unknown variance: observations ``(x_1..x_p, y)``
    (``data`` of shape ``(..., n, p + 1)``); least squares (``ridge=0``) or ridge, noise variance the
    mean squared residual."""

    obs_ndim = 1

    def __init__(self, ridge: float = 0.0):
        self.ridge = check_real(ridge, "ridge", low=0.0)

    def __repr__(self) -> str:
        return f"LinearGaussianLearner(ridge={self.ridge!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, LinearGaussianLearner) and self.ridge == other.ridge

    def __hash__(self) -> int:
        return hash(repr(self))

    def __zeta_tags__(self) -> Tags:
        return _tags()

    def n_min_for(self, p: int) -> int:
        """Smallest n with a leave-one-out fit of ``p`` coefficients and a positive noise variance."""
        return p + 2

    @staticmethod
    def _split(data: Any) -> tuple[np.ndarray, np.ndarray]:
        z = np.asarray(data, dtype=np.float64)
        if z.ndim < 2 or z.shape[-1] < 2:
            raise ValueError(f"data={short_repr(data)} must have shape (..., n, p + 1): features then the response")
        return z[..., :-1], z[..., -1]

    def _gram_inv(self, X: np.ndarray) -> np.ndarray:
        A = np.einsum("...ip,...iq->...pq", X, X)
        if self.ridge:
            A = A + self.ridge * np.eye(X.shape[-1])
        return np.linalg.inv(A)

    def fit(self, data: Any) -> dict[str, np.ndarray]:
        X, y = self._split(data)
        Ainv = self._gram_inv(X)
        coef = np.einsum("...pq,...iq,...i->...p", Ainv, X, y)
        e = y - np.einsum("...ip,...p->...i", X, coef)
        return {"coef": coef, "var": np.einsum("...i,...i->...", e, e) / X.shape[-2]}

    def logpdf(self, model: Mapping[str, Any], x: Any) -> np.ndarray:
        X, y = self._split(x)
        mu = np.einsum("...ip,...p->...i", X, np.asarray(model["coef"]))
        return _gauss_logpdf(y - mu, np.asarray(model["var"])[..., None])

    def loo_logpdf(self, data: Any) -> np.ndarray:
        X, y = self._split(data)
        n = X.shape[-2]
        if X.shape[-1] <= 3 and not self.ridge:
            return self._loo_small(X, y)
        Xt = np.swapaxes(X, -1, -2)
        gram = Xt @ X
        A = gram + self.ridge * np.eye(X.shape[-1]) if self.ridge else gram
        XA = X @ np.linalg.inv(A)
        coef = (np.swapaxes(XA, -1, -2) @ y[..., None])[..., 0]
        e = y - (X @ coef[..., None])[..., 0]
        h = (XA * X).sum(axis=-1)
        c = e / (1.0 - h)  # y_i - x_i . beta^{-i}
        rss = (e * e).sum(axis=-1)[..., None]
        if self.ridge:
            # sum_{j != i} (e_j + H_ji c_i)^2 = RSS + 2 c_i (He)_i + c_i^2 (H^2)_ii - c_i^2
            he = (XA @ (Xt @ e[..., None]))[..., 0]
            hh = ((XA @ gram) * XA).sum(axis=-1)
            rss_i = rss + 2 * c * he + c * c * (hh - 1.0)
        else:
            rss_i = rss - c * c * (1.0 - h)  # = RSS - e_i^2 / (1 - h_ii)
        return _gauss_logpdf(c, np.maximum(rss_i, 0.0) / (n - 1))

    def loo_estimates(self, data: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``(CV(D^{-k}), CV(D), nu(D))`` of validated datasets ``data`` (shape ``(N, n, p + 1)``) by the
        compiled fused kernel (least squares of two coefficients, at least :data:`_COMPILED_MIN_OBS`
        observations, numba installed), or None where it does not apply: then
        :func:`zeta_theory.likelihood.likelihood_estimates` takes :meth:`loo_logpdf`'s path. The same
        numbers within rounding (``tests/test_likelihood_speed.py``)."""
        z = np.asarray(data)
        if type(self) is not LinearGaussianLearner:  # a subclass may change loo_logpdf: the kernel is this class's
            return None
        if self.ridge or z.ndim != 3 or z.shape[-1] != 3 or z.dtype != np.float64 or z.size < 3 * _COMPILED_MIN_OBS:
            return None
        if z.shape[1] - k < self.n_min_for(2):
            return None
        kernels = _compiled_kernels()
        if kernels is None:
            return None
        return _fused(np.ascontiguousarray(z), k, kernels)

    @staticmethod
    def _loo_small(X: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Least squares' leave-one-out log-densities for ``p <= 3`` features, column by column: the
        Gram matrix of each dataset inverted by explicit formulas (no per-dataset linear algebra)."""
        n, p = X.shape[-2], X.shape[-1]
        ones = np.ones(n)
        cols = [X[..., j] for j in range(p)]
        prods = {(j, k): cols[j] * cols[k] for j in range(p) for k in range(j, p)}
        g = {jk: v @ ones for jk, v in prods.items()}
        inv = _sym_inverse(g, p)
        b = [(cols[j] * y) @ ones for j in range(p)]
        e = y.copy()
        for j in range(p):
            coef_j = inv[min(j, 0), max(j, 0)] * b[0]
            for q in range(1, p):
                coef_j = coef_j + inv[min(j, q), max(j, q)] * b[q]
            e -= coef_j[..., None] * cols[j]
        omh = np.ones(e.shape)  # 1 - h_ii, h_ii = x_i' A^-1 x_i
        for (j, k), v in prods.items():
            v *= (inv[j, k] if j == k else 2.0 * inv[j, k])[..., None]
            omh -= v
        c = e / omh  # y_i - x_i . beta^{-i}
        rss = (e * e) @ ones
        e *= c  # c_i^2 (1 - h_ii) = e_i^2 / (1 - h_ii)
        np.subtract(rss[..., None], e, out=e)
        np.maximum(e, 0.0, out=e)
        e *= 1.0 / (n - 1)
        return _gauss_logpdf(c, e)

    def pseudo_true(self, law: Any) -> dict[str, np.ndarray]:
        _check_law(law, "coef", "noise_var")
        return {"coef": np.asarray([law.coef]), "var": np.array([law.noise_var])}

    def takeuchi_trace(self, law: Any) -> float:
        """``p + (kurtosis of the noise - 1) / 2`` on a standard-normal design independent of the noise."""
        _check_law(law, "p", "noise_kurtosis")
        return float(law.p) + 0.5 * (float(law.noise_kurtosis) - 1.0)


class CategoricalLearner:
    """The paper's Dirichlet learner on category labels ``0..S-1`` (``data`` of shape ``(..., n)``):
    the model is ``T_hat = (c + a) / (n + A)`` (its first ``S - 1`` entries, the free parameters)."""

    obs_ndim = 0

    def __init__(self, n_categories: int, prior: Any = 1.0):
        self.S = check_int(n_categories, "n_categories", low=2)
        self.dirichlet = prior if isinstance(prior, DirichletLearner) else DirichletLearner(prior)
        self.dirichlet.pseudo_counts(self.S)
        self.n_params = self.S - 1
        self.n_min = 2
        self._tables: dict[int, np.ndarray] = {}  # n -> the losses of counts 0..n

    def __repr__(self) -> str:
        return f"CategoricalLearner(n_categories={self.S}, prior={self.dirichlet.prior!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, CategoricalLearner) and repr(self) == repr(other)

    def __hash__(self) -> int:
        return hash(repr(self))

    def __zeta_tags__(self) -> Tags:
        return _tags()

    def _labels(self, data: Any) -> np.ndarray:
        x = np.asarray(data, dtype=np.float64)
        if x.size and (x.min() < 0 or x.max() > self.S - 1 or not np.array_equal(x, np.floor(x))):
            raise ValueError(f"data={short_repr(data)} must hold category labels 0..{self.S - 1}")
        return x.astype(np.intp)

    def _counts(self, labels: np.ndarray) -> np.ndarray:
        return (labels[..., None] == np.arange(self.S)).sum(axis=-2).astype(np.float64)

    def fit(self, data: Any) -> dict[str, np.ndarray]:
        probs = self.dirichlet.predict(self._counts(self._labels(data)))
        return {"prob": probs[..., :-1]}

    def logpdf(self, model: Mapping[str, Any], x: Any) -> np.ndarray:
        head = np.asarray(model["prob"])
        probs = np.concatenate([head, 1.0 - head.sum(axis=-1, keepdims=True)], axis=-1)
        labels = self._labels(x)
        with np.errstate(divide="ignore"):
            return np.log(np.take_along_axis(probs, labels, axis=-1))

    def loo_logpdf(self, data: Any) -> np.ndarray:
        x = np.asarray(data, dtype=np.float64)
        xi = _whole_numbers(x)
        if xi is None or not xi.size or xi.max() > self.S - 1:  # validate (ValueError) the slow way
            labels = self._labels(data)
            losses = self.dirichlet.loo_losses(self._counts(labels))
            return -np.take_along_axis(losses, labels, axis=-1)
        # the loss of sample i depends on its category's count alone: count each dataset's labels
        # with one bincount of (dataset, label) indices, then gather the O(S) losses per dataset
        n, S = x.shape[-1], self.S
        flat = xi.reshape(-1, n)
        idx = flat + (np.arange(flat.shape[0]) * S)[:, None]
        bits = n.bit_length()
        if S * bits <= 52:  # each label a bit field of its own (exact in float64): one row sum counts all S
            fields = np.take(np.ldexp(1.0, np.arange(S) * bits), flat, mode="clip")
            packed = (fields @ np.ones(n)).astype(np.int64)[:, None]
            counts = np.right_shift(packed, np.arange(S) * bits) & ((1 << bits) - 1)
        else:
            counts = np.bincount(idx.ravel(), minlength=flat.shape[0] * S)
        if type(self.dirichlet) is DirichletLearner:  # the losses of counts 0..n, tabulated once
            cell = counts.reshape(-1, S) * S
            cell += np.arange(S)
            losses = np.take(self._loss_table(n).ravel(), cell, mode="clip")
        else:
            losses = self.dirichlet.loo_losses(counts.reshape(-1, S).astype(np.float64))
        out = np.take(losses.ravel(), idx, mode="clip")
        return np.negative(out, out=out).reshape(x.shape)

    def loo_estimates(self, data: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``(CV(D^{-k}), CV(D), nu(D))`` of validated datasets ``data`` (shape ``(N, n)``) from each
        dataset's label counts alone (the loss of a sample depends on its category's count only:
        ``CV = sum_j c_j l(c_j) / m``, ``nu = sum_j c_j (l(c_j) - CV)^2 / m``), the head's counts those
        of D less its last ``k`` labels; the Dirichlet learner's losses tabulated per ``m``
        (:meth:`_loss_table`). None where it does not apply (then :meth:`loo_logpdf`'s path, which
        validates the labels): a prior other than a plain :class:`DirichletLearner`, labels not all
        in ``0..S-1``, too many categories for the bit fields, a subclass."""
        x = np.asarray(data)
        if type(self) is not CategoricalLearner:  # a subclass may change loo_logpdf: the counts are this class's
            return None
        if x.ndim != 2 or type(self.dirichlet) is not DirichletLearner:
            return None
        N, n = x.shape
        bits = n.bit_length()
        if self.S * bits > 52:
            return None
        out = np.empty((3, N))
        field = np.ldexp(1.0, np.arange(self.S) * bits)
        shifts = np.arange(self.S) * bits
        tables = (self._loss_table(n - k), self._loss_table(n))
        rows = 8192
        for i in range(0, N, rows):
            xi = _whole_numbers(x[i : i + rows])
            if xi is None or not xi.size or xi.max() > self.S - 1:
                return None
            fields = np.take(field, xi, mode="clip")
            packed = (fields @ np.ones(n)).astype(np.int64)
            tail = (fields[:, n - k :] @ np.ones(k)).astype(np.int64)
            full = np.right_shift(packed[:, None], shifts) & ((1 << bits) - 1)
            head = full - (np.right_shift(tail[:, None], shifts) & ((1 << bits) - 1))
            out[0, i : i + rows], _ = self._count_terms(head, tables[0], n - k, want_nu=False)
            out[1, i : i + rows], out[2, i : i + rows] = self._count_terms(full, tables[1], n, want_nu=True)
        return out[0], out[1], out[2]

    def _count_terms(self, counts: np.ndarray, table: np.ndarray, m: int, want_nu: bool) -> tuple[np.ndarray, Any]:
        """CV and nu (eqs. 6, 9) of datasets of ``m`` labels from their counts (``(b, S)`` integers)."""
        cell = counts * self.S
        cell += np.arange(self.S)
        losses = np.take(table.ravel(), cell, mode="clip")  # NaN where a count is 0: weighted out below
        seen = counts > 0
        w = counts.astype(np.float64)
        with np.errstate(invalid="ignore"):
            cv = np.where(seen, w * losses, 0.0).sum(axis=1) / m
            if not want_nu:
                return cv, None
            dev = losses - cv[:, None]
            nu = np.where(seen, w * (dev * dev), 0.0).sum(axis=1) / m
        return cv, nu

    def _loss_table(self, n: int) -> np.ndarray:
        """``DirichletLearner.loo_losses`` of a category seen ``c = 0..n`` times in ``n`` samples,
        shape ``(n + 1, S)`` (the same operations, so the same numbers)."""
        table = self._tables.get(n)
        if table is None:
            c = np.repeat(np.arange(n + 1.0)[:, None], self.S, axis=1)
            log_num, log_den = self.dirichlet.log_loo_numerators(c, np.full(n + 1, float(n)))
            with np.errstate(invalid="ignore"):
                out = log_den[:, None] - log_num
            out = np.where(np.isneginf(log_num), np.inf, out)
            table = np.where(c > 0, out, np.nan)
            if len(self._tables) < 64:
                self._tables[n] = table
        return table

    def pseudo_true(self, law: Any) -> dict[str, np.ndarray]:
        return {"prob": np.asarray([_check_law(law, "p").p[:-1]])}

    def takeuchi_trace(self, law: Any) -> float:
        """``2 C1``: ``S+ - 1`` plus twice the prior put off the support (the toolkit's ``k C1`` is
        ``(k/2)`` times this)."""
        return 2.0 * c1(np.asarray(_check_law(law, "p").p), self.dirichlet)


#: The reference learners by name (``learner_from_spec``), with the keys each accepts.
LEARNERS: dict[str, tuple[type, tuple[str, ...]]] = {
    "gaussian": (GaussianLearner, ("variance", "prior")),
    "poisson": (PoissonLearner, ("prior",)),
    "linear-gaussian": (LinearGaussianLearner, ("ridge",)),
    "categorical": (CategoricalLearner, ("n_categories", "prior")),
}


def learner_from_spec(spec: Any) -> Any:
    """A reference learner from a name or a mapping such as ``{"name": "gaussian", "variance": 1.0}``
    (an object with ``fit`` and ``logpdf`` is returned as it is). Names and keys: :data:`LEARNERS`."""
    if callable(getattr(spec, "fit", None)) and callable(getattr(spec, "logpdf", None)):
        return spec
    return _from_spec(spec, "learner", "name", LEARNERS)
