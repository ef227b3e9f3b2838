"""Atomic, crash-safe output files shared by every ``zeta-verify`` subcommand.

A result file is either absent or complete: each writer writes a temporary file in the same
folder, flushes it to disk and renames it over the target (``os.replace`` is atomic on POSIX and
Windows). An interrupted run therefore never leaves a half-written file behind.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import platform
import sys
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "ensure_out_dir",
    "to_jsonable",
    "versions",
    "write_csv",
]


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file + ``os.replace``)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, tuples, dataclass-like mappings and non-finite floats to JSON.

    Non-finite floats become the strings ``"inf"``, ``"-inf"`` and ``"nan"`` so that the file is
    strict JSON (``json.loads`` of standard parsers) and an infinite value is never silently lost.
    """
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [to_jsonable(v) for v in obj.tolist()]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return x
    if hasattr(obj, "__dataclass_fields__"):
        return {f: to_jsonable(getattr(obj, f)) for f in obj.__dataclass_fields__}
    if isinstance(obj, Path):
        return str(obj)
    return obj


def from_jsonable(obj: Any) -> Any:
    """Undo :func:`to_jsonable`'s strings for non-finite floats (``"inf"``, ``"-inf"``, ``"nan"``)."""
    if isinstance(obj, dict):
        return {k: from_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [from_jsonable(v) for v in obj]
    if obj in ("inf", "-inf", "nan"):
        return float(obj)
    return obj


def atomic_write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as strict, indented JSON atomically (see :func:`to_jsonable`)."""
    return atomic_write_text(path, json.dumps(to_jsonable(obj), indent=2, allow_nan=False) + "\n")


def write_csv(
    path: str | os.PathLike, rows: Iterable[Mapping[str, Any]], fieldnames: Sequence[str] | None = None
) -> Path:
    """Write a tidy table (one mapping per row) as CSV, atomically."""
    rows = list(rows)
    if fieldnames is None:
        fieldnames = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(fieldnames), lineterminator="\n")
    w.writeheader()
    plain = (int, str)
    for r in rows:
        w.writerow(
            {
                k: v if type(v) in plain or (type(v) is float and math.isfinite(v)) else to_jsonable(v)
                for k, v in ((k, r.get(k, "")) for k in fieldnames)
            }
        )
    return atomic_write_text(path, buf.getvalue())


def ensure_out_dir(out: str | os.PathLike, name: str = "out") -> Path:
    """Create ``out`` (and parents) and check it is writable; ValueError naming it otherwise."""
    path = Path(out)
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".write-probe.", delete=True):
            pass
    except OSError as exc:
        raise ValueError(f"{name}={str(out)!r} is not a writable directory ({exc.strerror or exc})") from None
    return path


def versions() -> dict[str, str]:
    """Versions of Python, the platform and the scientific stack, for ``results.json`` meta."""
    import scipy
    import statsmodels

    from zeta_theory import __version__

    return {
        "zeta_theory": __version__,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "statsmodels": statsmodels.__version__,
    }
