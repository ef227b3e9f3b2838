"""No built-in claim name is spelled outside the modules that define the claim.

Everything about a claim lives on its :class:`~verify.claims.registry.Claim`, so the consumers (the
runner, the learner and estimator checks, the search, the report, the plugin) read the registry and
never switch on a claim's name. This test reads every string literal of ``verify/`` (docstrings
aside) and fails on a built-in claim's name found outside the claim's own modules: the module of
its check and the module that builds its ``Claim``. The entries of ``__all__`` are Python names
(``lemma1_figures``), not data, and are not read.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from verify.claims.builtin import BUILTIN_CLAIMS
from verify.claims.experiment_specs import EXPERIMENTS, get_experiment
from verify.claims.experiments import CLAIMS, EXPERIMENT_CLAIMS
from verify.claims.likelihood import LIKELIHOOD_CLAIMS
from verify.claims.registry import Claim, all_claims, register_claim, unregister_claim
from verify.cli.experiments import _claim_row

ROOT = Path(__file__).resolve().parents[1]
VERIFY = ROOT / "verify"


def _module_of(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _defining_modules() -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for claims, home in (
        (BUILTIN_CLAIMS, "verify.claims.builtin"),
        (LIKELIHOOD_CLAIMS, "verify.claims.likelihood"),
        (EXPERIMENT_CLAIMS, "verify.claims.experiments"),
    ):
        for c in claims:
            out[c.name] = {home, c.check.__module__}
    return out


def _docstring_nodes(tree: ast.AST) -> set[int]:
    """The string constants that are not data: docstrings and the entries of ``__all__``."""
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets):
            ids.update(id(c) for c in ast.walk(node.value) if isinstance(c, ast.Constant))
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                ids.add(id(body[0].value))
    return ids


def spellings(text: str, names: list[str]) -> list[tuple[int, str, str]]:
    """``(line, name, literal)`` for every string literal of the source ``text`` (docstrings aside)
    that contains one of ``names`` as a word (letters and digits around it break the word; an
    underscore does not: ``"lemma1_rate"`` spells ``lemma1``)."""
    tree = ast.parse(text)
    docs = _docstring_nodes(tree)
    pats = {n: re.compile(rf"(?<![A-Za-z0-9]){re.escape(n)}(?![A-Za-z0-9])") for n in names}
    hits = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs:
            for name, pat in pats.items():
                if pat.search(node.value):
                    hits.append((node.lineno, name, node.value))
    return sorted(hits)


def _all_spellings() -> list[tuple[str, int, str, str]]:
    homes = _defining_modules()
    names = sorted(homes)
    out = []
    for path in sorted(VERIFY.rglob("*.py")):
        module = _module_of(path)
        for line, name, literal in spellings(path.read_text(), names):
            if module not in homes[name]:
                out.append((path.relative_to(ROOT).as_posix(), line, name, literal))
    return out


def test_no_builtin_claim_name_is_spelled_outside_its_modules():
    stray = _all_spellings()
    assert not stray, "claim names spelled outside their modules:\n" + "\n".join(
        f"  {path}:{line}: {name!r} in {literal[:80]!r}" for path, line, name, literal in stray
    )


@pytest.mark.parametrize(
    ("source", "found"),
    [
        ('x = "lemma1"', ["lemma1"]),
        ('x = f"{a}_lemma3[{b}]"', ["lemma3"]),
        ('x = "lemma1_rate"', ["lemma1"]),
        ('x = "lemma12"', []),
        ('x = "prelemma1"', []),
        ('def f():\n    """lemma1 in a docstring"""\n    return 1', []),
        ("# lemma1 in a comment\nx = 1", []),
        ('x = ("eq11", "eq12")', ["eq11", "eq12"]),
        ('__all__ = ["lemma1_figures", "eq11_figures"]', []),
        ('__all__ = ["f"]\ny = ["lemma1"]', ["lemma1"]),
    ],
)
def test_the_scanner_sees_literals_not_docstrings(source, found):
    assert [name for _line, name, _lit in spellings(source, ["lemma1", "lemma3", "eq11", "eq12"])] == found


def test_an_experiment_claim_registered_from_outside_scores_its_experiment_and_is_listed():
    """ExperimentSpec.claims and results.json's meta["claims"] read the registry, not a list."""
    builtin_rows = [_claim_row(c, 40) for c in all_claims() if c.level == "experiment"]
    assert builtin_rows == [[e, cid, text.format(change_at=40), agents, kind] for e, cid, text, agents, kind in CLAIMS]
    before = get_experiment(2).claims
    toy = Claim(name="toy_exp", statement="a toy experiment claim", statistic="none", check=lambda *a, **k: None,
                level="experiment", experiment=2, default=False)  # fmt: skip
    register_claim(toy)
    try:
        assert get_experiment(2).claims == (*before, "toy_exp")
        assert all("toy_exp" not in s.claims for s in EXPERIMENTS if s.number != 2)
        assert _claim_row(toy, 40) == [2, "toy_exp", "a toy experiment claim", (), "other"]
    finally:
        unregister_claim("toy_exp")
    assert get_experiment(2).claims == before


@pytest.mark.parametrize(("field", "value"), [("experiment", 0), ("experiment", True), ("meta", [1])])
def test_bad_experiment_fields_are_refused(field, value):
    with pytest.raises((ValueError, TypeError), match=field):
        Claim(name="x", statement="s", statistic="t", check=print, level="experiment", **{field: value})
