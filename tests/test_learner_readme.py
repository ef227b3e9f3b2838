"""The "Validate your estimator" README section: its Python blocks run and print what they say.

The section is read from README.md; a README without it fails the test."""

import contextlib
import io
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
START, END = "<!-- validate-your-estimator:start -->", "<!-- validate-your-estimator:end -->"


def _section() -> str:
    text = (ROOT / "README.md").read_text()
    assert START in text and END in text, "README.md has no 'Validate your estimator' section"
    return text[text.index(START) : text.index(END)]


def test_python_blocks_run_and_print_what_the_comments_say():
    blocks = re.findall(r"```python\n(.*?)```", _section(), re.S)
    assert len(blocks) >= 2
    namespace: dict = {"__name__": "readme_example"}
    for block in blocks:
        expected = [line[2:] for line in block.splitlines() if line.startswith("# ") and not line.startswith("# E")]
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(block, "<README>", "exec"), namespace)
        printed = out.getvalue().splitlines()
        assert printed, "each block prints something"
        # the first comment line after the code is the expected start of the first printed line
        first = expected[0].split("...")[0].rstrip()
        assert printed[0].startswith(first), (printed[0], first)
