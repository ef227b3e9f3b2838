"""The notebooks run top to bottom at the smoke budget (nbclient), and the committed copies carry
clean outputs: several figures at print quality (150 dpi), printed conclusions, no errors."""

import base64
import importlib.util
import struct
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NB_DIR = ROOT / "notebooks"
NOTEBOOKS = [
    "01_convergence_rates.ipynb",
    "02_variance_and_calibration.ipynb",
    "03_paper_experiments.ipynb",
    "04_validate_your_estimator.ipynb",
    "05_validate_a_progress_estimator.ipynb",
    "06_likelihood_models.ipynb",
]

#: figures each notebook shows (committed at the default budget; the smoke run may show fewer)
MIN_FIGURES = {
    "01_convergence_rates.ipynb": 4,
    "02_variance_and_calibration.ipynb": 3,
    "03_paper_experiments.ipynb": 3,
    "04_validate_your_estimator.ipynb": 3,
    "05_validate_a_progress_estimator.ipynb": 2,
    "06_likelihood_models.ipynb": 2,
}
#: at most this many bytes per committed notebook (its figures are base64 PNGs at 150 dpi)
MAX_NOTEBOOK_BYTES = 1_000_000

nbformat = pytest.importorskip("nbformat")
pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")


def _png_dpi(data: bytes) -> tuple[int, float]:
    """(width in pixels, dots per inch from the pHYs chunk) of PNG bytes."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width = struct.unpack(">I", data[16:20])[0]
    pos, dpi = 8, 0.0
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos : pos + 8])
        if kind == b"pHYs":
            ppx, _, unit = struct.unpack(">IIB", data[pos + 8 : pos + 17])
            dpi = ppx * 0.0254 if unit == 1 else 0.0
            break
        pos += 12 + length
    return width, dpi


def _pngs(nb) -> list[bytes]:
    return [
        base64.b64decode(o["data"]["image/png"])
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.outputs
        if "image/png" in o.get("data", {})
    ]


def _runner():
    spec = importlib.util.spec_from_file_location("run_notebooks", NB_DIR / "run_notebooks.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.full
@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_executes_at_smoke_budget(name, monkeypatch):
    # execute() sets these for the kernel; monkeypatch restores them afterwards
    monkeypatch.setenv("ZETA_NOTEBOOK_BUDGET", "smoke")
    monkeypatch.setenv("PYTHONPATH", str(ROOT))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = _runner().execute(NB_DIR / name, budget="smoke", timeout=300, write=False)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.get("execution_count") for c in code)
    errors = [o for c in code for o in c.outputs if o.output_type == "error"]
    assert not errors, errors
    pngs = _pngs(nb)
    assert len(pngs) >= 2
    for data in pngs:  # print quality: 150 dpi, at least 3.2 inches wide
        width, dpi = _png_dpi(data)
        assert round(dpi) >= 150 and width >= 480, (width, dpi)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_committed_notebook_has_small_clean_outputs(name):
    path = NB_DIR / name
    assert path.stat().st_size < MAX_NOTEBOOK_BYTES
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    assert set(nb.metadata) <= {"kernelspec", "language_info"}
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.outputs for c in code), "every code cell of a committed notebook shows its output"
    assert not any("execution" in c.metadata for c in code)
    assert not any(o.output_type == "error" for c in code for o in c.outputs)
    text = "".join(o.get("text", "") for c in code for o in c.outputs)
    assert "Traceback" not in text and "\x1b[" not in text  # no tracebacks, no terminal colours
    pngs = _pngs(nb)
    assert len(pngs) >= MIN_FIGURES[name]
    for data in pngs:
        width, dpi = _png_dpi(data)
        assert round(dpi) >= 150 and width >= 480, (width, dpi)
    # a notebook teaches: it opens with its question and ends by saying what to conclude
    text = [c.source for c in nb.cells if c.cell_type == "markdown"]
    assert "**The question.**" in text[0]
    assert any(t.startswith("## What to conclude") for t in text)
    for c in code:  # logic lives in the library; a notebook only sets parameters and displays
        assert "class " not in c.source
        assert "def " not in c.source or "def test_lemmas" in c.source  # 04 writes a test file as text


def test_figure_helpers(monkeypatch):
    from verify.reporting.figures import format_table, notebook_budget, status_counts

    monkeypatch.setenv("ZETA_NOTEBOOK_BUDGET", "smoke")
    assert notebook_budget() == "smoke"
    monkeypatch.setenv("ZETA_NOTEBOOK_BUDGET", "huge")
    with pytest.raises(ValueError, match="ZETA_NOTEBOOK_BUDGET"):
        notebook_budget()
    text = format_table([{"a": 1, "b": float("inf")}, {"a": 22, "b": 0.5}])
    assert text.splitlines()[0].split() == ["a", "b"] and "inf" in text
    assert status_counts([]) == {"passed": 0, "failed": 0, "xfail": 0, "skipped": 0}
