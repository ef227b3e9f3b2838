"""The docs state no count the code could change: the subcommands and the notebooks are listed from
the code when the site is built (docs/_ext/zeta_docs.py), never counted in prose; every subcommand has
its help on the CLI page; no page is named like one of Sphinx's own (``search``, ``genindex``)."""

import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS / "_ext"))

COUNT = re.compile(
    r"\b(one|two|three|four|five|six|seven|eight|nine|ten|\d+)\s+(sub-?commands|notebooks)\b|\b0\d\s*[-–]\s*0\d\b",
    re.I,
)
#: the pages Sphinx's HTML builder writes itself: a Markdown page of that name is shadowed by it
SPHINX_PAGES = {"search", "genindex", "py-modindex", "modindex"}


def _pages():
    return [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]


def test_no_page_counts_subcommands_or_notebooks_in_prose():
    hits = [f"{p.name}: {m.group(0)}" for p in _pages() for m in COUNT.finditer(p.read_text())]
    assert hits == []


def test_the_count_check_sees_a_count():  # the check itself can fail
    assert COUNT.search("with three subcommands") and COUNT.search("four notebooks, 01-04")


def test_every_subcommand_is_on_the_cli_page():
    from verify.cli import SUBCOMMANDS

    text = (DOCS / "cli.md").read_text()
    assert "```{zeta-verify-commands}" in text and "```{zeta-verify-other-commands}" in text
    described = set(re.findall(r"^## zeta-verify (\S+)$", text, flags=re.M))
    helped = set(re.findall(r"^```\{zeta-verify-help\} (\S+)$", text, flags=re.M))
    assert described <= set(SUBCOMMANDS) and helped == described
    # the rest get a heading and their help from the directive: nothing is left out
    assert {"lemmas", "experiments", "learner", "estimator", "plot"} <= described


def test_the_directives_read_the_code():
    pytest.importorskip("sphinx", reason="the docs extra is not installed")
    import zeta_docs

    from verify.cli import SUBCOMMANDS

    assert list(zeta_docs.subcommands()) == list(SUBCOMMANDS)
    titles = zeta_docs.notebook_titles()
    assert sorted(titles) == sorted(p.name for p in (ROOT / "notebooks").glob("*.ipynb"))
    assert titles["04_validate_your_estimator.ipynb"] == "04 — Validate your own learner"


def test_no_page_is_shadowed_by_a_sphinx_page():
    assert {p.stem for p in DOCS.glob("*.md")} & SPHINX_PAGES == set()
