"""verify.figures is the one home for figures: the old import paths give the same objects, and the
figure package knows no claim (its modules import nothing of the claims, checks or reports)."""

import ast
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

OLD_PATHS = [
    ("verify.reporting.plots", "verify.figures.render", ["figure_bytes", "pyplot", "render_settings", "write_figures"]),
    ("verify.reporting.plots", "verify.figures.lemmas", ["lemma1_figures", "overlay_figures", "case_subtitle"]),
    ("verify.reporting.figures", "verify.figures.notebooks", ["plot_lemma1_constant", "to_png", "NOTEBOOK_DPI"]),
    ("verify.reporting.experiment_plots", "verify.figures.experiments", ["plot_panels", "plot_environment", "COLORS"]),
    ("verify.claims.lemma4", "verify.figures.lemma4", ["render_lemma4"]),
]


@pytest.mark.parametrize(("old", "new", "names"), OLD_PATHS, ids=[f"{o}<-{n}" for o, n, _ in OLD_PATHS])
def test_old_import_paths_give_the_figure_package_objects(old, new, names):
    old_mod, new_mod = importlib.import_module(old), importlib.import_module(new)
    for name in names:
        assert getattr(old_mod, name) is getattr(new_mod, name), name
        assert name in old_mod.__all__


def test_the_builtin_claims_draw_with_the_figure_package():
    from verify.claims.registry import get_claim
    from verify.figures import lemmas

    assert get_claim("lemma1").figures.func is lemmas.lemma1_figures
    assert get_claim("lemma3").figures.func is lemmas.calibration_figures


def test_no_figure_module_imports_a_claim_or_a_report():
    bad = []
    for f in sorted((ROOT / "verify" / "figures").glob("*.py")):
        for n in ast.walk(ast.parse(f.read_text())):
            mods = [a.name for a in n.names] if isinstance(n, ast.Import) else []
            mods += [n.module or ""] if isinstance(n, ast.ImportFrom) else []
            allowed = ("verify.figures", "verify.reporting.numbers", "verify.running.store")
            bad += [f"{f.name}:{n.lineno} {m}" for m in mods if m.startswith("verify") and not m.startswith(allowed)]
    assert bad == []


def test_figure_bytes_render_in_the_chosen_format():
    from verify.figures.render import figure_bytes, figure_extension, pyplot, render_settings

    plt = pyplot()
    for fmt in ("png", "pdf", "svg"):
        fig, ax = plt.subplots()
        ax.plot([1, 2], [1, 2])
        with render_settings(fmt, 60):
            assert figure_extension(figure_bytes(fig)) == fmt
    with pytest.raises(ValueError, match="plot_format 'gif' must be one of png, pdf, svg"), render_settings("gif"):
        pass
