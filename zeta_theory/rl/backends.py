"""The words for how the agents run and what plans them, and whether the compiled engine is there.

One vocabulary across the API, the command line, the docs and the results files:

* ``engine`` -- *how* code runs: ``"auto"`` (default: compiled where it can, else python),
  ``"python"`` (numpy and python loops only) or ``"compiled"`` (the numba twins of
  :mod:`zeta_theory.rl._compiled`; an error where they cannot run);
* ``planner`` -- *what algorithm* plans: ``"pi"`` (exact policy iteration kept up to date
  incrementally, the product), ``"vi"`` (value iteration with a residual stop, the published
  replication's kind of planner; a product too), ``"reference"`` (policy iteration re-run at every plan: the test
  oracle of ``"pi"``).

The spellings of the previous release are accepted for one more release with a
:class:`DeprecationWarning` that names the new spelling: ``engine="numpy"`` (now ``"python"``),
``engine="numba"`` (now ``"compiled"``) and ``planner="pi-numpy"`` (now ``planner="pi",
engine="python"``). :func:`resolve` is the one place that maps them; every entry point calls it.

numba is imported only when a compiled run starts: :func:`compiled_available` builds the
compiled module (:func:`zeta_theory.rl._compiled.build`, which imports numba) on its first call
and caches the answer, so ``import zeta_theory.rl`` and the
commands that run no agent do not pay the compiler's 2-3 s of start-up.
"""

from __future__ import annotations

import functools
import importlib.util
import warnings
from typing import overload

from zeta_theory.rl._compiled import build
from zeta_theory.validation import check_choice

__all__ = [
    "DEPRECATED_ENGINES",
    "DEPRECATED_PLANNERS",
    "ENGINES",
    "PLANNERS",
    "compiled_available",
    "compiled_unavailable_reason",
    "resolve",
]

#: how code runs
ENGINES = ("auto", "compiled", "python")
#: what plans: the products ``"pi"`` and ``"vi"``, the test oracle ``"reference"``
PLANNERS = ("pi", "reference", "vi")
#: the previous release's engine names -> the new ones (accepted with a DeprecationWarning)
DEPRECATED_ENGINES = {"numpy": "python", "numba": "compiled"}
#: the previous release's planner names -> the new (planner, engine)
DEPRECATED_PLANNERS = {"pi-numpy": ("pi", "python")}


@overload
def resolve(planner: str, engine: str, *, where: str = "") -> tuple[str, str]: ...
@overload
def resolve(planner: None = None, *, engine: str, where: str = "") -> tuple[None, str]: ...
@overload
def resolve(
    planner: str | None = None, engine: str | None = None, *, where: str = ""
) -> tuple[str | None, str | None]: ...
def resolve(planner: str | None = None, engine: str | None = None, *, where: str = "") -> tuple[str | None, str | None]:
    """``(planner, engine)`` in the current spelling (None stays None).

    An old spelling (:data:`DEPRECATED_ENGINES`, :data:`DEPRECATED_PLANNERS`) gives a
    :class:`DeprecationWarning` naming the new one; ``planner="pi-numpy"`` becomes
    ``planner="pi"`` with ``engine="python"`` (ValueError if ``engine`` asks for the compiled
    engine). Anything else raises ValueError naming the argument and the allowed values.
    ``where`` names the entry point in the messages (e.g. ``"LockstepAgent"``)."""
    at = f"{where}: " if where else ""
    if engine is not None and engine in DEPRECATED_ENGINES:
        new = DEPRECATED_ENGINES[engine]
        warnings.warn(
            f"{at}engine={engine!r} is deprecated and will be removed in the next release; use engine={new!r}",
            DeprecationWarning,
            stacklevel=3,
        )
        engine = new
    if engine is not None:
        engine = check_choice(engine, "engine", ENGINES)
    if planner is not None and planner in DEPRECATED_PLANNERS:
        new_planner, new_engine = DEPRECATED_PLANNERS[planner]
        if engine not in (None, "auto", new_engine):
            raise ValueError(
                f"{at}planner={planner!r} (deprecated: planner={new_planner!r}, engine={new_engine!r}) "
                f"contradicts engine={engine!r}"
            )
        warnings.warn(
            f"{at}planner={planner!r} is deprecated and will be removed in the next release; use "
            f"planner={new_planner!r}, engine={new_engine!r}",
            DeprecationWarning,
            stacklevel=3,
        )
        planner, engine = new_planner, new_engine
    if planner is not None:
        planner = check_choice(planner, "planner", PLANNERS)
    return planner, engine


@functools.lru_cache(maxsize=1)
def compiled_unavailable_reason() -> str | None:
    """Why the compiled engine cannot run here (None: it can); the first call imports numba and
    builds the compiled module (cached; numba keeps its compiled kernels on disk)."""
    if importlib.util.find_spec("numba") is None:  # cheap: no import
        return "numba is not installed (pip install 'zeta-theory[fast]')"
    return build()  # numba is imported there


def compiled_available() -> bool:
    """Whether the compiled engine can run (see :func:`compiled_unavailable_reason`)."""
    return compiled_unavailable_reason() is None
