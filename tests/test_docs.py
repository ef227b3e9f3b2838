"""The code of the docs runs as written."""

import gzip
import json
import re
import shlex
from pathlib import Path

import pytest
from doc_examples import blocks, check_verdict_rows, run_page

from verify.claims.registry import claim_names, unregister_claim
from verify.cli import main

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _blocks(page: str, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", (DOCS / page).read_text(), flags=re.S)


def test_adding_a_claim_page_runs_end_to_end(tmp_path, monkeypatch):
    (module,) = _blocks("adding-a-claim.md", "python")
    (tmp_path / "my_claims.py").write_text(module)
    (command,) = _blocks("adding-a-claim.md", "bash")
    argv = command.split()
    assert argv[:2] == ["zeta-verify", "lemmas"]
    monkeypatch.chdir(tmp_path)
    try:
        assert main([*argv[1:], "--out", "o", "--no-progress", "--no-search"]) == 0
    finally:
        for name in ("cv_nonneg", "zeta_nonneg"):  # the page's two claims
            if name in claim_names():
                unregister_claim(name)
    checks = json.loads((tmp_path / "o" / "results.json").read_text())["checks"]
    assert checks and all(c["claim"] == "cv_nonneg" and c["verdict"] == "holds" for c in checks)
    assert (tmp_path / "o" / "curves" / "cv_nonneg.csv").exists()
    assert "The leave-one-out loss CV(D) is never negative." in (tmp_path / "o" / "report.md").read_text()


# ------------------------------------------------------------------ every page's examples run
GUIDE_PAGES = sorted(p.name for p in DOCS.glob("*.md") if p.name != "adding-a-claim.md" and blocks(p, "python"))


def test_the_guide_pages_have_examples():
    # the jobs of the user guide show runnable code, and this file runs it
    assert {"zeta-hat.md", "run-the-suite.md", "validate-a-learner.md", "strategies.md"} <= set(GUIDE_PAGES)


@pytest.mark.parametrize("page", GUIDE_PAGES)
def test_python_examples_run_and_print_what_they_say(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # examples that write files write them here
    assert run_page(DOCS / page) > 0


def _console_commands() -> list[tuple[str, list[str]]]:
    out = []
    for page in sorted([*DOCS.glob("*.md"), ROOT / "README.md"]):
        for block in blocks(page, "console"):
            for line in block.splitlines():
                if line.startswith("$ zeta-verify"):
                    out.append((page.name, shlex.split(line[2:], comments=True)))
    return out


def test_every_documented_command_line_parses():
    """Every ``$ zeta-verify ...`` line of the docs and the README is accepted by the parser of this
    version (parsed, not run), so an option renamed or removed shows up here."""
    from verify.cli import UsageError, _build

    commands = _console_commands()
    assert len(commands) >= 15
    bad = []
    for page, argv in commands:
        argv = argv[1:]
        if not argv or argv[0].startswith("-"):
            argv = ["lemmas", *argv]
        try:
            parser, _ = _build(argv)
            parser.parse_args(argv)
        except (UsageError, SystemExit) as exc:
            bad.append(f"{page}: zeta-verify {' '.join(argv)}: {exc}")
    assert bad == []


def test_outputs_page_names_every_key_of_results_json():
    """docs/outputs.md documents every key of the quick suite's results.json (the golden file)."""
    golden = json.loads(gzip.decompress((ROOT / "tests" / "data" / "quick_results.json.gz").read_bytes()))
    text = (DOCS / "outputs.md").read_text()
    keys = set(golden) | set(golden["meta"]) | set(golden["checks"][0]) | set(golden["checks"][0]["case"])
    keys |= set(golden["search"][0]) | {"versions", "seed", "command", "started_utc", "executor", "wall_time_s"}
    missing = sorted(k for k in keys if f"`{k}`" not in text and f'"{k}"' not in text)
    assert missing == []


def test_run_the_suite_shows_the_quick_suites_table():
    (sample,) = [b for b in blocks(DOCS / "run-the-suite.md", "text") if b.startswith("case ")]
    assert check_verdict_rows(sample) == 6
