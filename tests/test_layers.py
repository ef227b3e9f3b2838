"""The layers of the tree: the model package imports with numpy and scipy alone and holds no
verdicts; no import circles; no private names imported across packages; literal ``__all__``s."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("zeta_theory", "verify")


def _modules() -> dict[str, Path]:
    mods = {}
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            mods[".".join(parts)] = f
    return mods


MODULES = _modules()


def _imports(path: Path, top_level_only: bool) -> list[tuple[str, list[str]]]:
    tree = ast.parse(path.read_text())
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    out = []
    for n in nodes:
        if isinstance(n, ast.ImportFrom) and n.module and n.level == 0:
            out.append((n.module, [a.name for a in n.names]))
        elif isinstance(n, ast.Import):
            out += [(a.name, []) for a in n.names]
    return out


def _cycles(top_level_only: bool) -> list[list[str]]:
    graph = {m: set() for m in MODULES}
    for m, f in MODULES.items():
        for mod, names in _imports(f, top_level_only):
            for t in [mod, *(f"{mod}.{x}" for x in names)]:
                if t in MODULES and t != m:
                    graph[m].add(t)
    # strongly connected components (Tarjan)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found = []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return found


@pytest.mark.parametrize("top_level_only", [True, False], ids=["module-level", "with-function-level"])
def test_no_import_circles(top_level_only):
    assert _cycles(top_level_only) == []


def test_the_cycle_detector_finds_a_circle(monkeypatch, tmp_path):
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("from verify.fake_b import x\n")
    b.write_text("import verify.fake_a\n")
    monkeypatch.setitem(MODULES, "verify.fake_a", a)
    monkeypatch.setitem(MODULES, "verify.fake_b", b)
    assert ["verify.fake_a", "verify.fake_b"] in _cycles(True)


def _package(module: str) -> str:
    """The package a module belongs to for this rule: ``zeta_theory.rl``, ``zeta_theory`` or ``verify``."""
    return "zeta_theory.rl" if module.startswith("zeta_theory.rl") else module.split(".")[0]


def test_no_private_names_imported_across_packages():
    bad = []
    for m, f in MODULES.items():
        home = _package(m)
        for mod, names in _imports(f, top_level_only=False):
            if mod.split(".")[0] not in PACKAGES or _package(mod) == home:
                continue
            parts = mod.split(".") + names
            private = [p for p in parts if p.startswith("_") and not (p.startswith("__") and p.endswith("__"))]
            if private:
                bad.append(f"{m}: from {mod} import {', '.join(names)}")
    assert bad == []


def test_model_package_imports_with_numpy_and_scipy_alone():
    """zeta_theory (and zeta_theory.rl) import with the standard library, numpy and scipy only."""
    code = """
import sys
allowed = set(sys.stdlib_module_names) | {"numpy", "scipy", "zeta_theory"}
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] not in allowed and not name.startswith("_"):
            raise ImportError(f"zeta_theory imported {name}")
        return None
sys.meta_path.insert(0, Block())
import zeta_theory, zeta_theory.rl
from zeta_theory.rl import agents, experiments, gridworld, mdp, pac, planning
print("ok")
"""
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=False)
    assert res.returncode == 0 and res.stdout.strip() == "ok", res.stderr[-2000:]


def test_the_import_blocker_bites():
    code = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] == "statsmodels":
            raise ImportError(name)
sys.meta_path.insert(0, Block())
import statsmodels
"""
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=False)
    assert res.returncode != 0 and "ImportError" in res.stderr


def test_model_package_holds_no_statistics_tests_or_verdicts():
    offenders = []
    for m, f in MODULES.items():
        if not m.startswith("zeta_theory"):
            continue
        for mod, names in _imports(f, top_level_only=False):
            if mod.startswith(("scipy.stats", "statsmodels", "verify")) or (mod == "scipy" and "stats" in names):
                offenders.append(f"{m}: {mod}")
    assert offenders == []


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.count(".") <= 1))
def test_all_is_a_literal_list_of_defined_names(module):
    import importlib

    tree = ast.parse(MODULES[module].read_text())
    assigns = [
        n for n in tree.body if isinstance(n, ast.Assign) and any(getattr(t, "id", "") == "__all__" for t in n.targets)
    ]
    if not assigns:
        pytest.skip("no __all__")
    value = assigns[-1].value
    assert isinstance(value, ast.List | ast.Tuple) and all(isinstance(e, ast.Constant) for e in value.elts)
    mod = importlib.import_module(module)
    missing = [name for name in mod.__all__ if not hasattr(mod, name)]
    assert missing == []
