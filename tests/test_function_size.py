"""No function in ``verify/cli`` or ``verify/running`` is longer than :data:`MAX_LINES` lines.

The orchestrators there are pipelines of named steps (parse, plan tasks, run, decide, report,
draw); a function that grows past the limit is a step that wants splitting. Lines are counted from
the ``def`` (decorators excluded) to the function's last line, nested functions included in their
parent and counted on their own as well.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("verify/cli", "verify/running")
MAX_LINES = 80


def _modules():
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


def long_functions(source: str, limit: int = MAX_LINES) -> list[tuple[str, int]]:
    """``(qualified name, lines)`` of every function of ``source`` longer than ``limit`` lines."""
    out = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                name = f"{prefix}{child.name}"
                lines = (child.end_lineno or child.lineno) - child.lineno + 1
                if lines > limit:
                    out.append((name, lines))
                visit(child, f"{name}.")
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.")
            else:
                visit(child, prefix)

    visit(ast.parse(source), "")
    return out


def test_the_packages_have_modules():
    assert len(_modules()) >= 8


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_function_is_longer_than_the_limit(path):
    found = long_functions(path.read_text(encoding="utf-8"))
    assert not found, ", ".join(
        f"{path.relative_to(ROOT)}: {name} has {n} lines (at most {MAX_LINES})" for name, n in found
    )


def test_the_counter_finds_a_long_function_a_method_and_a_nested_one():
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_LINES))
    src = (
        f"def long():\n{body}\n\n"
        f"def short():\n    return 1\n\n"
        f"class K:\n    def method(self):\n{body.replace('    ', '        ')}\n\n"
        f"def outer():\n    def inner():\n{body.replace('    ', '        ')}\n    return inner\n"
    )
    found = dict(long_functions(src))
    assert found["long"] == MAX_LINES + 1
    assert found["K.method"] == MAX_LINES + 1
    assert found["outer.inner"] == MAX_LINES + 1 and found["outer"] == MAX_LINES + 3
    assert "short" not in found
    assert long_functions("def f():\n" + "\n".join(f"    x{i} = {i}" for i in range(MAX_LINES - 1))) == []
