"""The one boundary between verify and user code.

Every call into code verify did not write -- a module named by ``--import``, a
``zeta_verify.claims`` entry point, a user claim's check, a learner's ``predict``, an estimator's
``estimate`` -- runs inside :func:`user_code`. Whatever that code raises comes out as an ordinary
``Exception`` (``SystemExit``, ``GeneratorExit`` and other ``BaseException`` escapes become
:class:`UserCodeExit`), so that user code can never end the process; :func:`user_code_error` then
turns it into a :class:`UserCodeError`, a ``ValueError`` of one line naming the module, entry
point, claim or object (exit status 2 on the command line: unusable input).

``KeyboardInterrupt`` is the one exception let through unchanged. A real Ctrl-C (or SIGTERM, which
the command line turns into one) arrives as a KeyboardInterrupt raised at whatever line runs,
inside user code or not, and cannot be told apart from one that user code raises itself; since
an interrupt must always stop a run (exit 130, finished work kept), both are treated as an
interrupt.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

__all__ = ["UserCodeError", "UserCodeExit", "describe_exception", "user_code", "user_code_error"]


class UserCodeExit(Exception):
    """User code raised ``SystemExit`` (or another ``BaseException`` that is not Ctrl-C): turned into
    an ordinary exception, so that it fails what it was called for and the process goes on."""

    def __init__(self, exc: BaseException) -> None:
        self.original = exc
        why = " ".join(str(exc).split())
        super().__init__(
            f"{type(exc).__name__}({why}): tried to stop the process"
            if isinstance(exc, SystemExit)
            else f"{type(exc).__name__}: {why}"
        )

    def __reduce__(self):  # picklable across worker processes: rebuilt from its message
        return (_rebuild_exit, (str(self),))


def _rebuild_exit(message: str) -> UserCodeExit:
    out = UserCodeExit.__new__(UserCodeExit)
    Exception.__init__(out, message)
    out.original = None  # type: ignore[assignment]
    return out


class UserCodeError(ValueError):
    """User code failed (raised, tried to exit, or returned something unusable): one line naming
    it. A ``ValueError``, so the command line prints it and exits with status 2."""


def describe_exception(exc: BaseException, limit: int = 200) -> str:
    """``"raised NAME: MESSAGE"`` of an exception of user code, on one line (a SystemExit as the
    attempt to stop the process it was)."""
    if isinstance(exc, UserCodeExit):
        return f"raised {exc}"[: limit + 8]
    return f"raised {type(exc).__name__}: {' '.join(str(exc).split())[:limit] or '(no message)'}"


@contextlib.contextmanager
def user_code() -> Iterator[None]:
    """Run user code: its ``SystemExit`` and other non-``Exception`` escapes become
    :class:`UserCodeExit`; ``Exception``\\ s pass unchanged (the caller says whose they are, e.g.
    with :func:`user_code_error`); KeyboardInterrupt still interrupts (the module says why)."""
    try:
        yield
    except (KeyboardInterrupt, Exception):
        raise
    except BaseException as exc:
        raise UserCodeExit(exc) from None


def user_code_error(what: str, exc: BaseException) -> UserCodeError:
    """The :class:`UserCodeError` for ``exc`` raised by the user code ``what`` (e.g. ``"--import
    module 'mine'"``, ``"claim 'mine' on case 'c'"``): ``"<what> raised NAME: MESSAGE"``."""
    return UserCodeError(f"{what} {describe_exception(exc)}")
