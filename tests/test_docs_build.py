"""The documentation site builds with warnings as errors, and covers every public name.

``sphinx-build -W --keep-going -b html docs OUT`` in a fresh output folder (``-E``: every page is
read again, so a warning of any page shows). The notebooks are rendered from their stored outputs,
not executed (``tests/test_notebooks.py`` executes them). Skipped without the docs extra."""

import importlib
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

# the docs extra (pyproject's ``docs``): without it the whole file skips instead of failing to collect
for _module in ("docutils", "sphinx", "myst_nb", "furo"):
    pytest.importorskip(_module, reason="the docs extra is not installed (pip install -e '.[docs]')")

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS / "_ext"))
import zeta_docs

pytestmark = pytest.mark.full  # a Sphinx build of the whole site, in a subprocess


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("html")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-E", "-W", "--keep-going", "-q", "-b", "html", str(DOCS), str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    return proc, out


def test_docs_build_without_warnings(site):
    proc, out = site
    assert proc.returncode == 0 and "WARNING" not in proc.stderr and "ERROR" not in proc.stderr, proc.stderr
    assert (out / "index.html").exists()


def test_every_page_is_in_the_site(site):
    _, out = site
    for page in DOCS.glob("*.md"):
        assert (out / f"{page.stem}.html").exists(), page.name
    for nb in (ROOT / "notebooks").glob("*.ipynb"):
        html = (out / "notebooks" / f"{nb.stem}.html").read_text()
        cells = json.loads(nb.read_text())["cells"]
        images = sum("image/png" in o.get("data", {}) for c in cells for o in c.get("outputs", []))
        assert html.count("<img") >= images, f"{nb.name}: rendered without its stored figures"


def test_api_reference_documents_every_public_name(site):
    _, out = site
    ids = set()
    for page in (out / "api").glob("*.html"):
        ids |= set(re.findall(r'id="([\w.]+)"', page.read_text()))
    modules = zeta_docs.public_modules()
    assert {"zeta_theory", "zeta_theory.rl.agents", "verify", "verify.learner_checks"} <= set(modules)
    homes = zeta_docs.canonical_homes(modules)
    missing = []
    for mod in modules:
        for name in importlib.import_module(mod).__all__:
            obj = getattr(importlib.import_module(mod), name)
            if type(obj).__name__ == "module":
                continue
            if f"{homes[(mod, name)]}.{name}" not in ids:
                missing.append(f"{mod}.{name}")
    assert missing == []


def test_cli_reference_is_the_parsers_help(site):
    _, out = site
    html = (out / "cli.html").read_text()
    for command in ("", "lemmas", "experiments", "learner"):
        first_option = re.search(r"--[a-z-]+", zeta_docs.command_help(command)[200:]).group(0)
        assert first_option in html, (command, first_option)
    assert "--resume" in html and "--strict" in html and "--instance" in html
