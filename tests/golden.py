"""The quick suite's results.json without what varies from run to run (times, dates, versions).

``tests/data/quick_results.json.gz`` was written by the quick suite (``zeta-verify --seed 0``)
before the package was split into layers (with hypothesis' mining of source constants off, as the
search now runs: see ``verify.search.no_local_constants``), then rewritten once when the eq. 11 /
eq. 12 rows' share key became ``share_var_above_bound`` (the new file equals the old one with that
key renamed, checked before it was written) and once more when ``meta.expected_failures`` was
added (the old file plus that key, the only difference from a new run), and once when the search
records gained ``violation``, ``worst``, ``worst_search`` and ``worst_summary`` (the directed
search for the worst case; every other key unchanged, checked before it was written), and once when
the default claim ``progress_sign`` was added (its rows, each case's ``claims`` and ``case_key``; every
other key unchanged, checked with :func:`differences` before it was written), and once when every
built-in case's grid gained its smallest n, ``n = k + 1`` (the rows of those n, the verdicts they change:
five new expected failures, and Lemma 2's fit on the upper half of two longer grids; the search records
unchanged, checked with :func:`differences` before it was written);
``test_golden.py`` compares every later run with it, so
a change of any verdict, statistic or counterexample at the default seed shows up as a failure.
Regenerate it (``python tests/golden.py OUT/results.json``) only with a CHANGELOG entry that says
which numbers changed and why.
"""

from __future__ import annotations

import gzip
import json
import math
import sys
from pathlib import Path
from typing import Any

GOLDEN = Path(__file__).parent / "data" / "quick_results.json.gz"
VOLATILE = {"wall_time_s", "case_wall_time_s", "started_utc", "command", "versions", "executor"}
#: Keys of a search record that depend on the installed hypothesis: the directed search for the
#: worst case follows hypothesis' targeting heuristics, which change between its releases (6.177
#: finds eq. 11's worst at violation 1.87 where the release that wrote the file found 6.97). The
#: first counterexample, the verdict counts and every check are the same on every release;
#: ``test_golden.py`` checks the worst case by its properties instead.
HYPOTHESIS_DEPENDENT = {"worst", "worst_summary"}


def stable(doc: Any) -> Any:
    """``doc`` without the keys in :data:`VOLATILE` (at any depth) and the search records' keys in
    :data:`HYPOTHESIS_DEPENDENT`."""
    if isinstance(doc, dict):
        search = "worst_search" in doc
        return {
            k: stable(v) for k, v in doc.items() if k not in VOLATILE and not (search and k in HYPOTHESIS_DEPENDENT)
        }
    if isinstance(doc, list):
        return [stable(v) for v in doc]
    return doc


def differences(a: Any, b: Any, path: str = "", rel: float = 1e-9) -> list[str]:
    """Where ``a`` and ``b`` differ (floats within ``rel`` count as equal; NaN equals NaN)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = [f"{path}/{k}: only on one side" for k in sorted(set(a) ^ set(b))]
        for k in sorted(set(a) & set(b)):
            out += differences(a[k], b[k], f"{path}/{k}", rel)
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: length {len(a)} != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{path}[{i}]", rel)]
    if isinstance(a, float) and isinstance(b, float | int) and not isinstance(b, bool):
        if (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=rel, abs_tol=1e-300):
            return []
        return [f"{path}: {a!r} != {b!r}"]
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


def load_golden() -> Any:
    with gzip.open(GOLDEN, "rt") as fh:
        return json.load(fh)


if __name__ == "__main__":
    doc = stable(json.loads(Path(sys.argv[1]).read_text()))
    with gzip.open(GOLDEN, "wt") as fh:
        json.dump(doc, fh, sort_keys=True)
    print(f"wrote {GOLDEN}")
