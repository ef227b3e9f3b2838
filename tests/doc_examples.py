"""Run the code examples of the documentation (README.md and docs/*.md) as they are written.

A ```python block runs in a namespace shared with the page's earlier blocks. Comment lines at its
end (after the last line of code) are the output it prints: each segment between ``...`` must
appear in the printed text, in order (whitespace and line breaks do not count), so an example's
stated output cannot drift from what the code prints. A block whose first line is a file name
(``# test_my_learner.py``) is a file to save, not code to run here.
"""

from __future__ import annotations

import contextlib
import gzip
import io
import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FENCE = re.compile(r"^```(\w+)[^\n]*\n(.*?)^```", re.S | re.M)
FILE_NAME = re.compile(r"#\s*[\w./-]+\.py\s*$")


def blocks(path: Path, lang: str) -> list[str]:
    """The fenced code blocks of language ``lang`` in the Markdown file ``path``."""
    return [body for fence_lang, body in FENCE.findall(path.read_text()) if fence_lang == lang]


def expected_output(block: str) -> list[str]:
    """The trailing comment lines of ``block`` (its stated output), without the ``# ``."""
    lines = block.rstrip().splitlines()
    out: list[str] = []
    while lines and lines[-1].startswith("#"):
        out.insert(0, lines.pop()[1:].strip())
    return out if lines else []


def _squash(text: str) -> str:
    return " ".join(text.split())


def check_output(printed: str, expected: list[str], where: str) -> None:
    """Each ``...``-separated segment of ``expected`` appears in ``printed``, in order."""
    text, pos = _squash(printed), 0
    for segment in _squash(" ".join(expected)).split("..."):
        segment = segment.strip()
        if not segment:
            continue
        found = text.find(segment, pos)
        assert found >= 0, f"{where}: printed {printed!r}, which does not contain {segment!r} (in order)"
        pos = found + len(segment)


def run_page(path: Path) -> int:
    """Run every python block of ``path`` in order; returns how many ran."""
    namespace: dict = {"__name__": f"docs_{path.stem.replace('-', '_')}"}
    ran = 0
    for i, block in enumerate(blocks(path, "python")):
        if FILE_NAME.fullmatch(block.splitlines()[0].strip()):
            continue
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(block, f"<{path.name} block {i + 1}>", "exec"), namespace)
        expected = expected_output(block)
        if expected:
            check_output(out.getvalue(), expected, f"{path.name} block {i + 1}")
        ran += 1
    return ran


def check_verdict_rows(text: str) -> int:
    """The verdict-table rows in ``text`` (a sample of the terminal output of ``zeta-verify``) are
    those of the quick suite at seed 0: ``tests/data/quick_results.json.gz``, the golden file that
    ``tests/test_golden.py`` compares every run with. Returns the number of rows checked."""
    golden = json.loads(gzip.decompress((ROOT / "tests" / "data" / "quick_results.json.gz").read_bytes()))
    checks = {(c["case"]["name"], c["claim"]): c for c in golden["checks"]}
    names = {name for name, _ in checks}
    lines = text.splitlines()
    (header,) = [line.split() for line in lines if line.split()[:1] == ["case"]]
    rows = [line for line in lines if line.split()[:1] and line.split()[0] in names]
    for row in rows:
        name = row.split()[0]
        cells = re.findall(r"(holds|FAILS(?: \(expected\))?|inconclusive) \(([-\d.e+]+|-?inf)\)", row)
        assert len(cells) == len(header) - 1, row
        for claim, (verdict, stat) in zip(header[1:], cells):
            check = checks[(name, claim)]
            assert verdict.split()[0].lower() == check["verdict"], (name, claim)
            want = float(check["statistic"])  # "inf" is stored as a string
            assert float(stat) == float(f"{want:.3g}"), (name, claim, stat, check["statistic"])
            assert ("expected" in verdict) == (check["verdict"] == "fails"), (name, claim)
    summary = re.search(r"(\d+) checks: (\d+) holds, (\d+) fails", text)
    assert summary, "no summary line"
    verdicts = [c["verdict"] for c in golden["checks"]]
    assert [int(x) for x in summary.groups()] == [len(verdicts), verdicts.count("holds"), verdicts.count("fails")]
    return len(rows)
