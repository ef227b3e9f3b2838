"""Progress bars of the long phases (cases, search, plots, experiment tasks, learner checks, Lemma 4
configurations), on stderr, through one switch.

Whether a bar is drawn is decided by :func:`progress_enabled`, in this order: an explicit
``enabled`` argument; the setting of the innermost :func:`progress_setting` block (the CLI's
``--progress`` / ``--no-progress``, or ``progress=`` of :func:`verify.running.runner.run`); else
*auto*: on when stderr is a terminal and the environment variable ``CI`` is not set. In auto mode
a bar appears only once its phase has lasted :data:`AUTO_DELAY_S` seconds (short phases print
nothing); forced on, it appears at once. A bar counts tasks as they *finish*: over a process pool
or dask.distributed the iterator it wraps is :func:`verify.running.execution.run_tasks`, which
yields futures as they complete. Progress never changes a result: it only observes the iteration.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import sys
from collections.abc import Iterable, Iterator
from typing import Any, TypeVar

__all__ = ["AUTO_DELAY_S", "ProgressBar", "progress_bar", "progress_enabled", "progress_setting", "track"]

#: in auto mode a bar shows only after its phase has run this long (seconds)
AUTO_DELAY_S = 1.0

_SETTING: contextvars.ContextVar[bool | None] = contextvars.ContextVar("zeta_progress", default=None)
T = TypeVar("T")


def _check(enabled: Any, name: str = "progress") -> bool | None:
    if enabled is None or isinstance(enabled, bool):
        return enabled
    raise TypeError(f"{name}={enabled!r} must be True, False or None (auto: when stderr is a terminal)")


def progress_enabled(enabled: bool | None = None) -> bool:
    """Whether bars are drawn: ``enabled`` if given, else the current :func:`progress_setting`,
    else auto (stderr is a terminal and ``CI`` is not set)."""
    enabled = _check(enabled)
    if enabled is None:
        enabled = _SETTING.get()
    if enabled is None:
        return _auto()
    return enabled


def _auto() -> bool:
    if os.environ.get("CI"):
        return False
    try:
        return bool(sys.stderr.isatty())
    except (AttributeError, ValueError):  # replaced or closed stderr
        return False


@contextlib.contextmanager
def progress_setting(enabled: bool | None) -> Iterator[None]:
    """Within the block, bars follow ``enabled`` (``None``: keep the enclosing setting)."""
    enabled = _check(enabled)
    if enabled is None:
        yield
        return
    token = _SETTING.set(enabled)
    try:
        yield
    finally:
        _SETTING.reset(token)


class ProgressBar:
    """A bar over ``total`` steps (``update(n)``, ``close()``; a context manager); does nothing when
    progress is off."""

    def __init__(self, total: int | None, desc: str, unit: str = "task", enabled: bool | None = None) -> None:
        self._bar = None
        forced = _check(enabled) if enabled is not None else _SETTING.get()
        if not progress_enabled(enabled):
            return
        try:
            from tqdm import tqdm  # lazy: optional dependency (tqdm)
        except ImportError:  # pragma: no cover - tqdm is a dependency
            return
        self._bar = tqdm(
            total=total,
            desc=desc,
            unit=unit,
            file=sys.stderr,
            delay=0.0 if forced else AUTO_DELAY_S,
            dynamic_ncols=True,
            leave=True,
        )

    @property
    def active(self) -> bool:
        """Whether a bar is drawn."""
        return self._bar is not None

    def update(self, n: int = 1) -> None:
        if self._bar is not None:
            self._bar.update(n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def progress_bar(total: int | None, desc: str, unit: str = "task", enabled: bool | None = None) -> ProgressBar:
    """A :class:`ProgressBar` (a no-op when progress is off)."""
    return ProgressBar(total, desc, unit, enabled)


def track(
    iterable: Iterable[T], *, total: int | None = None, desc: str, unit: str = "task", enabled: bool | None = None
) -> Iterator[T]:
    """Yield the items of ``iterable`` unchanged, one bar step after each (``total`` defaults to
    ``len(iterable)`` when it has one). The bar closes when the iteration ends or is interrupted."""
    if total is None:
        try:
            total = len(iterable)  # type: ignore[arg-type]
        except TypeError:
            total = None
    with ProgressBar(total, desc, unit, enabled) as bar:
        for item in iterable:
            yield item
            bar.update(1)
