"""Imports sit at the top of their module.

An import inside a function is allowed only as a deliberate lazy import (an optional or heavy
dependency: matplotlib, numba, statsmodels, dask, gymnasium, hypothesis, ...) or to break a cycle,
and then it says why in a comment on its line (``# lazy: matplotlib is heavy``). This test parses
every module of ``zeta_theory`` and ``verify`` and names each import inside a function that has
no comment on its line.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("zeta_theory", "verify")


def uncommented_function_imports(text: str) -> list[int]:
    """The lines of the imports inside a function of the source ``text`` with no comment on their
    first line."""
    lines = text.splitlines()
    out = []
    for fn in ast.walk(ast.parse(text)):
        if isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
            for node in ast.walk(fn):
                if isinstance(node, ast.Import | ast.ImportFrom) and "#" not in lines[node.lineno - 1]:
                    out.append(node.lineno)
    return sorted(set(out))


def test_every_import_inside_a_function_says_why():
    bad = [
        f"{path.relative_to(ROOT).as_posix()}:{line}"
        for pkg in PACKAGES
        for path in sorted((ROOT / pkg).rglob("*.py"))
        for line in uncommented_function_imports(path.read_text())
    ]
    assert not bad, "imports inside functions without a comment saying why (move them to the top):\n  " + "\n  ".join(
        bad
    )


@pytest.mark.parametrize(
    ("source", "found"),
    [
        ("import os\n\ndef f():\n    return os.sep", []),
        ("def f():\n    import os\n    return os.sep", [2]),
        ("def f():\n    import numba  # lazy: numba is heavy\n    return numba", []),
        ("class A:\n    def m(self):\n        from x import (\n            y,\n        )\n", [3]),
        ("async def f():\n    import os\n", [2]),
        ("def f():\n    def g():\n        import os\n    return g", [3]),
    ],
)
def test_the_scanner_finds_function_imports_without_a_comment(source, found):
    assert uncommented_function_imports(source) == found
