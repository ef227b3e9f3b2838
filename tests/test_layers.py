"""The layers of the tree: the model package imports with numpy and scipy alone and holds no
verdicts; no import circles; verify's layers import one way (docs/architecture.md); no private
names imported across packages; literal, complete ``__all__``s in every module."""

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


#: verify's layers, bottom to top (docs/architecture.md says why): a module may import from its own
#: layer and the layers below it, never from one above. A module belongs to the layer of the
#: longest prefix that names it (``verify.running.store`` is in "base", ``verify.running.runner``,
#: like the rest of ``verify.running``, in "running"); the root ``verify`` names only itself.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    # no claim, no verdict: statistics, number formatting, the task store, executors, progress bars
    (
        "base",
        (
            "verify.stats",
            "verify.reporting.numbers",
            "verify.reporting.text",
            "verify.running.store",
            "verify.running.execution",
            "verify.running.progress",
        ),
    ),
    # drawing over plain dicts and arrays: the one home for figures
    ("figures", ("verify.figures",)),
    # the registry, the cases a claim runs on, its samplers, and the claims (which attach their figures)
    ("claims", ("verify.claims", "verify.cases", "verify.samplers", "verify.strategies")),
    # the checks built on the claims: counterexample search, your learner, your estimator, pytest
    ("checks", ("verify.search", "verify.learner_checks", "verify.estimator_checks", "verify.pytest_plugin")),
    # results laid out: verdict tables, report.md, the figures of a run per case, the notebooks' tables
    ("reporting", ("verify.reporting",)),
    # the suite run of ``zeta-verify lemmas``: plan, run, decide, report, draw
    ("running", ("verify.running", "verify.calibration")),
    ("cli", ("verify.cli", "verify.__main__")),
    # the lazy public names (``verify.check_learner`` ...)
    ("api", ("verify",)),
)
LAYER_NAMES = [name for name, _ in LAYERS]


def _layer(module: str) -> str | None:
    best = None
    for name, prefixes in LAYERS:
        for p in prefixes:
            hit = module == p or (p != "verify" and module.startswith(p + "."))
            if hit and (best is None or len(p) > best[0]):
                best = (len(p), name)
    return None if best is None else best[1]


def _verify_imports(path: Path, module: str) -> list[tuple[int, str]]:
    """Every verify module ``path`` imports, at module level and inside functions: (line, module);
    ``from verify.x import y`` counts ``verify.x.y`` when y is a module, else ``verify.x``."""
    out = []
    for n in ast.walk(ast.parse(path.read_text())):
        if isinstance(n, ast.Import):
            targets = [a.name for a in n.names]
        elif isinstance(n, ast.ImportFrom):
            base = n.module or ""
            if n.level:  # relative: resolved against the importing module's package
                pkg = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
                base = ".".join(pkg[: len(pkg) - n.level + 1] + ([n.module] if n.module else []))
            subs = [f"{base}.{a.name}" for a in n.names if f"{base}.{a.name}" in MODULES]
            targets = subs if len(subs) == len(n.names) else [base, *subs]
        else:
            continue
        out += [(n.lineno, t) for t in targets if t == "verify" or t.startswith("verify.")]
    return out


def _reverse_arrows(modules: dict[str, Path]) -> list[str]:
    bad = []
    for m, f in modules.items():
        if not m.startswith("verify"):
            continue
        here = LAYER_NAMES.index(_layer(m) or "api")
        for line, t in _verify_imports(f, m):
            there = _layer(t)
            if there is not None and LAYER_NAMES.index(there) > here:
                where = f.relative_to(ROOT) if f.is_relative_to(ROOT) else f
                bad.append(f"{where}:{line}: {m} ({LAYER_NAMES[here]}) imports {t} ({there})")
    return bad


def test_every_verify_module_has_a_layer():
    assert [m for m in MODULES if m.startswith("verify") and _layer(m) is None] == []
    assert _layer("verify") == "api" and _layer("verify.new_module") is None


def test_verify_layers_import_one_way():
    """No arrow from a lower layer to a higher one, imports inside functions included."""
    assert _reverse_arrows(MODULES) == []


def test_the_layer_check_names_file_and_line_of_a_reverse_arrow(tmp_path):
    claim = tmp_path / "fake_claim.py"
    claim.write_text("import math\n\n\ndef f():\n    from verify.reporting.report import md_cell\n")
    figure = tmp_path / "fake_figure.py"
    figure.write_text("from verify.claims import registry\n")
    fine = tmp_path / "fake_cli.py"
    fine.write_text("from verify.figures import render\nimport verify.claims.registry\n")
    found = _reverse_arrows({"verify.claims.fake": claim, "verify.figures.fake": figure, "verify.cli.fake": fine})
    assert found == [
        f"{claim}:5: verify.claims.fake (claims) imports verify.reporting.report (reporting)",
        f"{figure}:1: verify.figures.fake (figures) imports verify.claims.registry (claims)",
    ]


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


def _public_names(tree: ast.Module) -> list[str]:
    """The public names a module defines at its top level: functions, classes and assigned names
    not starting with ``_`` (imported names are not its own; type variables are not API)."""
    names = []
    for n in tree.body:
        if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.append(n.name)
        elif isinstance(n, ast.Assign):
            if isinstance(n.value, ast.Call) and getattr(n.value.func, "id", "") == "TypeVar":
                continue
            names += [e.id for t in n.targets for e in ast.walk(t) if isinstance(e, ast.Name)]
        elif isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name):
            names.append(n.target.id)
    return [x for x in dict.fromkeys(names) if not x.startswith("_")]


def _all_node(tree: ast.Module) -> ast.expr | None:
    assigns = [
        n for n in tree.body if isinstance(n, ast.Assign) and any(getattr(t, "id", "") == "__all__" for t in n.targets)
    ] + [n for n in tree.body if isinstance(n, ast.AnnAssign) and getattr(n.target, "id", "") == "__all__"]
    return assigns[-1].value if assigns else None


#: every module of both packages but the private ones (``_compiled``, ``__main__``)
PUBLIC_MODULES = sorted(m for m in MODULES if not any(p.startswith("_") for p in m.split(".")))


@pytest.mark.parametrize("module", PUBLIC_MODULES)
def test_all_is_a_literal_complete_list_of_defined_names(module):
    """``__all__`` is a literal list of names the module has, and names every public name it
    defines; a module without one defines no public name."""
    import importlib

    tree = ast.parse(MODULES[module].read_text())
    value = _all_node(tree)
    if value is None:
        assert _public_names(tree) == [], f"{module} defines public names but has no __all__"
        return
    assert isinstance(value, ast.List | ast.Tuple) and all(isinstance(e, ast.Constant) for e in value.elts)
    listed = [e.value for e in value.elts]
    assert [n for n in _public_names(tree) if n not in listed] == [], f"public names of {module} missing from __all__"
    mod = importlib.import_module(module)
    missing = [name for name in mod.__all__ if not hasattr(mod, name)]
    assert missing == []


def test_the_all_check_reaches_nested_modules_and_finds_a_missing_name():
    assert {"verify.claims.registry", "verify.running.store", "zeta_theory.rl.planning"} <= set(PUBLIC_MODULES)
    assert len(PUBLIC_MODULES) > sum(m.count(".") <= 1 for m in PUBLIC_MODULES)
    tree = ast.parse(
        'from x import y\n__all__ = ["f"]\nT = TypeVar("T")\nLIMIT = 3\n_p = 1\ndef f(): ...\nclass C: ...\n'
    )
    assert _public_names(tree) == ["LIMIT", "f", "C"]


def test_the_architecture_page_shows_the_layers_of_the_test_in_order():
    page = (ROOT / "docs" / "architecture.md").read_text()
    rows = [line for line in page.splitlines() if line.startswith("| ") and not line.startswith("| layer")]
    assert [r.split("|")[1].strip() for r in rows] == LAYER_NAMES
    for (name, prefixes), row in zip(LAYERS, rows):
        assert all(f"`{p}`" in row for p in prefixes if p not in ("verify.running", "verify.reporting")), name
