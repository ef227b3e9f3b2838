"""Execute the notebooks in place with small, clean outputs (for committing).

    python notebooks/run_notebooks.py [--budget quick] [NOTEBOOK ...]

Sets ``ZETA_NOTEBOOK_BUDGET`` for the kernel, runs every cell with nbclient, and strips the noisy
metadata (timings, kernel versions) so a diff shows only real changes. The package must be
importable by the kernel (installed, or the repository root on ``PYTHONPATH``; this script puts it
there).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
NOTEBOOKS = sorted(HERE.glob("0*.ipynb"))


def execute(path: Path, budget: str = "quick", timeout: int = 600, write: bool = True):
    """Run one notebook; returns the executed notebook (written back when ``write``)."""
    import nbformat
    from nbclient import NotebookClient

    os.environ["ZETA_NOTEBOOK_BUDGET"] = budget
    os.environ["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p and Path(p).resolve() != ROOT]
    )
    os.environ.setdefault("MPLBACKEND", "Agg")
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",
        record_timing=False,
        resources={"metadata": {"path": str(path.parent)}},
    )
    client.execute()
    strip(nb)
    if write:
        nbformat.write(nb, path)
    return nb


def strip(nb) -> None:
    """Remove timing and environment metadata; keep outputs."""
    nb.metadata = {
        "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
        "language_info": {"name": "python"},
    }
    for cell in nb.cells:
        cell.metadata.pop("execution", None)
        cell.metadata.pop("ExecuteTime", None)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", default="quick")
    ap.add_argument("notebooks", nargs="*", type=Path)
    args = ap.parse_args(argv)
    for path in args.notebooks or NOTEBOOKS:
        execute(Path(path).resolve(), args.budget)
        print(f"executed {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
