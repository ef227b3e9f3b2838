"""Argument validation in one place.

Every public function validates through these helpers, so every bad argument raises a
``ValueError`` or ``TypeError`` whose message names the argument, its value and what is allowed,
in the form ``"name=value must be ..."``.
"""

from __future__ import annotations

import numbers
import os
import stat
from collections.abc import Iterable
from typing import Any

import numpy as np

__all__ = [
    "as_rng",
    "check_choice",
    "check_counts",
    "check_int",
    "check_probability_vector",
    "check_real",
    "check_regular_file",
    "check_rewards",
    "check_transitions",
    "safe_repr",
    "short_repr",
]


def safe_repr(value: Any) -> str:
    """``repr(value)``, or ``<TYPE object; repr raised ERROR>`` when its ``__repr__`` raises (an
    exception or ``SystemExit``: user code never breaks a message). Ctrl-C still interrupts."""
    try:
        return repr(value)
    except KeyboardInterrupt:
        raise
    except BaseException as exc:
        why = " ".join(str(exc).split())[:80]
        return f"<{type(value).__name__} object; repr raised {type(exc).__name__}{': ' + why if why else ''}>"


def short_repr(value: Any, limit: int = 60) -> str:
    """``repr`` of ``value`` cut to ``limit`` characters (arrays are summarised; see :func:`safe_repr`)."""
    if isinstance(value, np.ndarray):
        text = np.array2string(value, threshold=8, edgeitems=2, separator=", ").replace("\n", "")
        text = f"array({text}, shape={value.shape})" if value.ndim > 1 or value.size > 8 else text
    else:
        text = safe_repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _as_float_array(x: Any, name: str) -> np.ndarray:
    try:
        arr = np.asarray(x)
    except Exception as exc:  # ragged lists and the like
        raise TypeError(f"{name}={short_repr(x)} must be an array of numbers ({exc})") from None
    if arr.dtype == bool or not (np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)):
        raise TypeError(f"{name}={short_repr(x)} must be an array of real numbers, got dtype {arr.dtype}")
    return arr.astype(np.float64, copy=False)


def check_counts(x: Any, name: str = "counts", *, min_ndim: int = 1) -> np.ndarray:
    """Counts over the last axis: finite, non-negative whole numbers (int or float dtype).

    Returns a float64 array (the input itself when it already is one). The common case costs two
    reductions (min and max) plus, for floats, one whole-number comparison; the offending value is
    looked up only when a check fails.
    """
    if isinstance(x, np.ndarray) and x.dtype.kind in "iu":
        if x.size and x.min() < 0:
            raise ValueError(f"{name}={short_repr(x)} must be non-negative, found {x[x < 0].flat[0]!r}")
        x_int = x
        arr = x.astype(np.float64)
    else:
        x_int = None
        arr = _as_float_array(x, name)
    if arr.ndim < min_ndim:
        raise ValueError(
            f"{name}={short_repr(x)} must have at least {min_ndim} dimension(s) "
            f"(the last axis indexes successors), got shape {arr.shape}"
        )
    if arr.shape[-1:] == (0,):
        raise ValueError(f"{name}={short_repr(x)} must have at least one successor on its last axis")
    if arr.size == 0 or x_int is not None:
        return arr
    lo, hi = arr.min(), arr.max()
    if arr.dtype.kind == "f" and not (np.isfinite(lo) and np.isfinite(hi)):
        bad = ~np.isfinite(arr)
        raise ValueError(f"{name}={short_repr(x)} must be finite, found {arr[bad].flat[0]!r}")
    if lo < 0:
        raise ValueError(f"{name}={short_repr(x)} must be non-negative, found {arr[arr < 0].flat[0]!r}")
    if arr.dtype.kind == "f" and not np.array_equal(np.floor(arr), arr):
        frac = arr != np.floor(arr)
        raise ValueError(f"{name}={short_repr(x)} must hold whole numbers, found {arr[frac].flat[0]!r}")
    return arr


def check_probability_vector(p: Any, name: str = "p", *, atol: float = 1e-9) -> np.ndarray:
    """A 1-D probability vector: finite, entries >= 0, summing to 1 within ``atol``.

    Returns a float64 copy renormalised to sum exactly to 1 (up to rounding).
    """
    arr = _as_float_array(p, name)
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name}={short_repr(p)} must be a non-empty 1-D probability vector, got shape {arr.shape}")
    if not np.isfinite(arr).all() or (arr < 0).any():
        raise ValueError(f"{name}={short_repr(p)} must lie on the probability simplex: entries finite and >= 0")
    total = float(arr.sum())
    if abs(total - 1.0) > atol:
        raise ValueError(f"{name}={short_repr(p)} must lie on the probability simplex: sums to {total!r}, not 1")
    return arr / total


#: The largest magnitude up to which every whole float is exactly an integer.
_MAX_EXACT_FLOAT_INT = 2**53


def check_int(x: Any, name: str, *, low: int | None = None, high: int | None = None) -> int:
    """A whole number (Python or numpy integer, or an integral float) in ``[low, high]``."""
    if isinstance(x, (bool, np.bool_)):
        raise TypeError(f"{name}={x!r} must be an integer, not a bool")
    if isinstance(x, numbers.Integral):
        v = int(x)
    elif isinstance(x, numbers.Real) and float(x).is_integer():
        if abs(float(x)) > _MAX_EXACT_FLOAT_INT:
            raise ValueError(
                f"{name}={short_repr(x)} must be an integer; a float beyond 2**53 is not exact (give an int)"
            )
        # typeshed gives int() no overload for numbers.Real (its __trunc__ is not typed as returning
        # int); the usual Reals (float, numpy floats, Fraction) define __int__
        v = int(x)  # type: ignore[call-overload]
    else:
        raise TypeError(f"{name}={short_repr(x)} must be an integer")
    if low is not None and v < low:
        raise ValueError(f"{name}={v!r} must be >= {low}")
    if high is not None and v > high:
        raise ValueError(f"{name}={v!r} must be <= {high}")
    return v


def check_real(
    x: Any,
    name: str,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """A finite real number in the interval given by ``low``/``high`` (closed unless ``*_open``)."""
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Real):
        raise TypeError(f"{name}={short_repr(x)} must be a real number")
    v = float(x)
    if not np.isfinite(v):
        raise ValueError(f"{name}={v!r} must be finite")
    lo = "(" if low_open else "["
    hi = ")" if high_open else "]"
    interval = f"{lo}{'-inf' if low is None else low}, {'inf' if high is None else high}{hi}"
    if low is not None and (v < low or (low_open and v == low)):
        raise ValueError(f"{name}={v!r} must be in {interval}")
    if high is not None and (v > high or (high_open and v == high)):
        raise ValueError(f"{name}={v!r} must be in {interval}")
    return v


def check_regular_file(path: Any, name: str, *, max_bytes: int) -> int:
    """Check that ``path`` is an existing regular file (not a FIFO, a device or a directory) of at
    most ``max_bytes`` bytes, before it is opened; returns its size. ValueError naming it otherwise."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise ValueError(f"{name}={str(path)!r} is not a readable file: no such file") from None
    except (OSError, TypeError, ValueError) as exc:
        raise ValueError(
            f"{name}={str(path)!r} is not a readable file ({getattr(exc, 'strerror', None) or exc})"
        ) from None
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{name}={str(path)!r} must be a regular file (not a directory, FIFO or device)")
    if st.st_size > max_bytes:
        raise ValueError(f"{name}={str(path)!r} is {st.st_size} bytes; files of at most {max_bytes} bytes are read")
    return int(st.st_size)


def check_rewards(r, name: str = "r") -> np.ndarray:
    """Expected immediate rewards as a float64 array: real and finite; TypeError/ValueError naming
    ``name`` otherwise (the planners' and ``policy_evaluation``'s reward check)."""
    if np.iscomplexobj(r):
        raise TypeError(f"{name}={short_repr(r)} must be an array of real numbers, got a complex array")
    try:
        arr = np.asarray(r, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}={short_repr(r)} must be an array of real numbers ({exc})") from None
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}={short_repr(r)} must be finite (expected immediate rewards)")
    return arr


def check_transitions(T, name: str = "T", *, atol: float = 1e-8, substochastic: bool = False) -> np.ndarray:
    """Validate a transition array of shape ``(..., S, A, S)``; return it as float64.

    Entries must be finite and non-negative, the last axis must have the size of the first
    state axis, and each row ``T[..., s, a, :]`` must sum to 1 within ``atol`` (or to at most 1
    when ``substochastic``).
    """
    if np.iscomplexobj(T):
        raise TypeError(f"{name}={short_repr(T)} must be an array of real numbers, got a complex array")
    try:
        arr = np.asarray(T, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}={short_repr(T)} must be an array of real numbers ({exc})") from None
    if arr.ndim < 3:
        raise ValueError(f"{name}={short_repr(T)} must have shape (S, A, S), got shape {arr.shape}")
    if arr.shape[-1] != arr.shape[-3]:
        raise ValueError(
            f"{name}={short_repr(T)} must have shape (S, A, S) with matching state axes, got shape {arr.shape}"
        )
    if arr.shape[-1] == 0 or arr.shape[-2] == 0:
        raise ValueError(f"{name}={short_repr(T)} must have at least one state and one action, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}={short_repr(T)} must be finite")
    if (arr < 0).any():
        idx = tuple(int(i) for i in np.argwhere(arr < 0)[0])
        raise ValueError(f"{name}={short_repr(T)} must be non-negative, found {float(arr[idx])!r} at index {idx}")
    sums = arr.sum(axis=-1)
    bad = (sums > 1 + atol) if substochastic else (np.abs(sums - 1) > atol)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"{name}={short_repr(T)} must have rows summing to 1: row {idx} sums to {float(sums[idx])!r}")
    return arr


def check_choice(x: Any, name: str, choices: Iterable[str]) -> str:
    """One of ``choices``."""
    choices = tuple(choices)
    if x not in choices:
        raise ValueError(f"{name}={x!r} must be one of {', '.join(map(repr, choices))}")
    return x


def as_rng(rng: Any = None, name: str = "rng") -> np.random.Generator:
    """``np.random.default_rng(rng)``, with a clear error for anything it does not accept."""
    if isinstance(rng, np.random.Generator):
        return rng
    if (
        rng is None
        or isinstance(rng, (np.random.SeedSequence, np.random.BitGenerator))
        or (isinstance(rng, numbers.Integral) and not isinstance(rng, bool) and int(rng) >= 0)
    ):
        # numpy's stubs take int and numpy integers as seeds, not every numbers.Integral
        return np.random.default_rng(rng)  # type: ignore[arg-type]
    raise TypeError(f"{name}={short_repr(rng)} must be None, a non-negative int, a SeedSequence or a Generator")
