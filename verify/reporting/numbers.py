"""The one number formatter of the reports, tables, messages and plot labels."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["format_number"]


def format_number(x: Any, digits: int = 4, *, decimals: int | None = None) -> str:
    """A number for a table, a message or a plot label: ``digits`` significant digits, or a fixed
    ``decimals`` digits after the point when given; ``inf``/``-inf``/``nan`` spelled out, integers
    and bools as they are, ``None`` as ``-``, strings unchanged. The one number formatter of the
    reports and messages."""
    if isinstance(x, str):
        return x
    if x is None:
        return "-"
    if isinstance(x, (bool, np.bool_)):
        return str(bool(x))
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{decimals}f}" if decimals is not None else f"{v:.{digits}g}"
