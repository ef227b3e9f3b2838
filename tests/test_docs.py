"""The code of the docs runs as written."""

import json
import re
from pathlib import Path

from verify.claims.registry import claim_names, unregister_claim
from verify.cli import main

DOCS = Path(__file__).resolve().parents[1] / "docs"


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
        if "cv_nonneg" in claim_names():
            unregister_claim("cv_nonneg")
    checks = json.loads((tmp_path / "o" / "results.json").read_text())["checks"]
    assert checks and all(c["claim"] == "cv_nonneg" and c["verdict"] == "holds" for c in checks)
    assert (tmp_path / "o" / "curves" / "cv_nonneg.csv").exists()
    assert "The leave-one-out loss CV(D) is never negative." in (tmp_path / "o" / "report.md").read_text()
