"""The one place where text that comes from data (a case's name, a claim's reason, a learner's repr,
an error message quoting a file) is made safe for where it is shown: the terminal
(:func:`terminal_text`), a Markdown table cell (:func:`md_cell`) and a CSV cell (:func:`csv_cell`).

Every report writer and the command line go through these functions, so a case named
``"\\x1b[2J"`` or ``"\\u202egnp.exe"`` cannot clear the screen, reorder what the reader sees, add a
column to report.md or run as a formula in a spreadsheet.
"""

from __future__ import annotations

import re
from typing import Any

__all__ = ["csv_cell", "md_cell", "terminal_text"]

#: C0 controls but tab and newline, DEL, C1 controls, and the bidirectional-text controls
#: (embeddings, overrides, isolates, marks) that reorder what a reader sees.
_UNSAFE = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]")
_UNSAFE_ALL = re.compile("[\x00-\x1f\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]")


def _escape(match: re.Match[str]) -> str:
    code = ord(match.group())
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def terminal_text(text: Any, *, newlines: bool = True) -> str:
    """``text`` with every control character (ESC sequences included), C1 control and bidi
    override shown as an escape (``\\x1b``, ``\\u202e``); tabs and, with ``newlines``, line breaks
    kept. Text without them is returned unchanged."""
    text = str(text)
    return (_UNSAFE if newlines else _UNSAFE_ALL).sub(_escape, text)


def md_cell(value: object) -> str:
    """``value`` as the text of one Markdown table cell: backslashes, ``|`` and backticks escaped,
    line breaks as ``<br>`` (a raw newline or ``|`` would end the row or add a column) and control
    characters as escapes (:func:`terminal_text`)."""
    text = str(value).replace("\\", "\\\\").replace("|", "\\|").replace("`", "\\`")
    text = terminal_text(text.replace("\r\n", "\n").replace("\r", "\n"))
    return "<br>".join(text.split("\n"))


_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*([eE][+-]?\d+)?|\.\d+([eE][+-]?\d+)?|inf|nan)$")


def csv_cell(value: Any) -> Any:
    """A value for a CSV cell: a string that a spreadsheet would run as a formula (starting with
    ``=``, ``+``, ``-``, ``@``, a tab or a carriage return, and not a number such as ``-inf`` or
    ``-3``, nor a lone sign) gets a leading ``'``; control characters become escapes. Anything but a string is
    returned unchanged."""
    if not isinstance(value, str):
        return value
    text = terminal_text(value)
    if len(value) > 1 and value[:1] in ("=", "+", "-", "@", "\t", "\r") and not _NUMBER.match(value):
        text = "'" + text
    return text
