"""The README: a short pitch that opens with exactly the two set-up commands (CI runs the second
one verbatim), whose examples run and print what they say, and whose links resolve."""

import re
from pathlib import Path

from doc_examples import blocks, check_verdict_rows, run_page

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def readme_commands():
    text = README.read_text()
    block = re.search(r"```bash\n(.*?)```", text, re.S)
    assert block, "README has no bash block"
    assert text.index("```bash") < text.index("## "), "the commands must come before the first section"
    return [line for line in block.group(1).splitlines() if line.strip()]


def test_readme_opens_with_two_commands():
    cmds = readme_commands()
    assert len(cmds) == 2
    assert "zeta-verify" in cmds[0] and "pytest" in cmds[1]


def test_ci_runs_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text()
    assert readme_commands()[1] in ci.splitlines()


def test_readme_is_a_pitch():
    assert len(README.read_bytes()) <= 10_500, "the README is a pitch; the manual is in docs/"


def test_readme_examples_run_and_print_what_they_say(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run_page(README) == 2


def test_readme_verdict_table_is_the_quick_suites():
    """The rows of the README's sample run are those of the quick suite at seed 0 (the golden file)."""
    (console,) = [b for b in blocks(README, "console") if b.startswith("$ zeta-verify\n")]
    assert check_verdict_rows(console) >= 3


def test_readme_links_resolve():
    for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README.read_text()):
        if not target.startswith("http"):
            assert (ROOT / target).exists(), target


def test_ci_also_runs_every_test_the_default_deselects():
    """The default selection leaves out the markers `slow` and `full`; CI runs exactly those after it,
    and fails on a pytest call that collects nothing."""
    import tomllib

    ini = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert "-m 'not slow and not full'" in ini["addopts"]
    assert {m.split(":")[0] for m in ini["markers"]} >= {"slow", "full"}
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert '.venv/bin/python -m pytest -m "full or slow"' in ci
    runs = [i for i, line in enumerate(ci) if "-m pytest" in line]
    assert len(runs) == 2
    for i in runs:  # each run's status is checked, exit 5 (nothing collected) included
        assert any(line.startswith("check_pytest ") for line in ci[i + 1 : i + 5])
    assert any('"$1" -eq 5' in line for line in ci)
