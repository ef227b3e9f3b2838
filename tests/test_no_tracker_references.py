"""No text of the tree points at an issue tracker the reader does not have ("issue" and a number): a
reference says what it means (the target, the version, the change) instead of a number."""

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SUFFIXES = (".py", ".md", ".toml", ".cfg", ".txt", ".ipynb")
#: "issue" or "issues", an optional "#", a number (any case)
TRACKER_REFERENCE = re.compile(r"\bissues?\s*#?\d+", re.IGNORECASE)


def _tracked_text_files() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [ROOT / f for f in out.splitlines() if f.endswith(SUFFIXES) and (ROOT / f).is_file()]


def _references(path: Path, root: Path = ROOT) -> list[str]:
    text = path.read_text(encoding="utf-8", errors="replace")
    return [
        f"{path.relative_to(root)}:{text.count(chr(10), 0, m.start()) + 1}: {m.group(0)!r}"
        for m in TRACKER_REFERENCE.finditer(text)
    ]


def test_no_text_file_refers_to_an_issue_by_number():
    files = _tracked_text_files()
    assert any(f.name == "CHANGELOG.md" for f in files)
    assert [r for f in files for r in _references(f)] == []


def test_the_pattern_finds_a_numbered_reference_and_spares_prose(tmp_path):
    bad = tmp_path / "notes.md"
    one, two = "Issue" + " 16", "issues" + " #15"  # split: this file is tracked text too
    bad.write_text(f"fine: issued by check_learner, colour #009435\nslow ({one}) and {two}\n")
    assert _references(bad, tmp_path) == [f"notes.md:2: {one!r}", f"notes.md:2: {two!r}"]
