"""The documentation site builds with warnings as errors, and covers every public name.

``sphinx-build -W --keep-going -b html docs OUT`` in a fresh output folder (``-E``: every page is
read again, so a warning of any page shows). The notebooks are rendered from their stored outputs,
not executed (``tests/test_notebooks.py`` executes them). Skipped without the docs extra."""

import html
import html.parser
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


class _Links(html.parser.HTMLParser):
    """The ``href``/``src`` of a page, its element ids and its first ``<h1>``'s text."""

    def __init__(self):
        super().__init__()
        self.hrefs, self.scripts, self.ids, self.h1 = [], [], set(), None
        self._in_h1 = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if a.get("id"):
            self.ids.add(a["id"])
        if tag == "a" and a.get("href"):
            self.hrefs.append(a["href"])
        if tag == "script" and a.get("src"):
            self.scripts.append(a["src"])
        if tag == "h1" and self.h1 is None:
            self._in_h1, self.h1 = True, ""

    def handle_endtag(self, tag):
        if tag == "h1":
            self._in_h1 = False

    def handle_data(self, data):
        if self._in_h1:
            self.h1 += data


def _parse(page: Path) -> _Links:
    p = _Links()
    p.feed(page.read_text())
    return p


def _first_heading(md: Path) -> str:
    line = next(line for line in md.read_text().splitlines() if line.startswith("# "))
    return re.sub(r"[`*]", "", line[2:]).strip()


def test_every_markdown_page_is_its_own_page_in_the_site(site):
    _, out = site
    for page in DOCS.glob("*.md"):
        if page.name == "changelog.md":  # an include of CHANGELOG.md
            continue
        built = _parse(out / f"{page.stem}.html")
        assert built.h1 is not None and _first_heading(page) in " ".join(built.h1.split()), (page.name, built.h1)


def test_every_internal_link_resolves(site):
    _, out = site
    broken = []
    pages = {p: _parse(p) for p in out.rglob("*.html") if "_static" not in p.parts}
    for page, parsed in pages.items():
        for href in parsed.hrefs:
            if re.match(r"[a-z]+:", href) or href.startswith("#"):
                continue
            target, _, anchor = href.partition("#")
            path = (page.parent / target).resolve()
            if path.is_dir():
                path = path / "index.html"
            if not path.exists():
                broken.append(f"{page.relative_to(out)} -> {href}")
            elif anchor and path.suffix == ".html" and path in pages and anchor not in pages[path].ids:
                broken.append(f"{page.relative_to(out)} -> {href} (no such anchor)")
    assert broken == []


def test_formulas_render_offline(site):
    """Every script a page loads is a file of the site (MathJax included): nothing from a network."""
    _, out = site
    page = out / "figures-and-progress.html"
    assert 'class="math' in page.read_text()  # a page with formulas
    assert any("mathjax" in s.lower() for s in _parse(page).scripts)
    for built in [page, out / "index.html"]:
        scripts = _parse(built).scripts
        for src in scripts:
            assert not re.match(r"(https?:)?//", src), (built.name, src)
            assert (built.parent / src.split("?")[0]).resolve().is_file(), (built.name, src)


def test_the_cli_page_lists_every_subcommand_with_its_help(site):
    from verify.cli import SUBCOMMANDS

    _, out = site
    text = " ".join((out / "cli.html").read_text().split())
    for name, (_module, help_) in SUBCOMMANDS.items():
        assert help_.split("(")[0].strip()[:40] in text, name
        first_option = re.search(r"--[a-z-]+", zeta_docs.command_help(name)).group(0)
        assert first_option in text, (name, first_option)


def test_the_notebooks_are_listed_from_the_folder(site):
    _, out = site
    text = html.unescape((out / "figures-and-progress.html").read_text()).replace("\u2019", "'")
    for name, title in zeta_docs.notebook_titles().items():
        assert name in text and title.split("—")[-1].strip() in text, name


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
