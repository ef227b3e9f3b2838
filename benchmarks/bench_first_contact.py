"""What a new user meets first, against its own baseline in the same run: CPU (user + sys of the
process and its children) of ``zeta-verify`` (the quick suite, as it runs by default) and of the
same command without plots and search (its checks alone), three repeats each, interleaved so that
both see the same load; prints the medians and their ratio (the goal: at most 2).

    python benchmarks/bench_first_contact.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile


def _cpu(args: list[str], out: str) -> float:
    """CPU seconds of ``python -m verify ARGS --out OUT`` (a child process, waited for)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-m", "verify", *args, "--out", out], check=True, stdout=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    opts = parser.parse_args(argv)
    full, checks = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(opts.repeats):
            full.append(_cpu(["--no-progress"], os.path.join(tmp, f"full{i}")))
            checks.append(
                _cpu(["lemmas", "--no-plots", "--no-search", "--no-progress"], os.path.join(tmp, f"checks{i}"))
            )
    f, c = statistics.median(full), statistics.median(checks)
    print(f"zeta-verify (quick suite): {', '.join(f'{x:.2f}' for x in full)} s CPU, median {f:.2f}")
    print(f"its checks alone (--no-plots --no-search): {', '.join(f'{x:.2f}' for x in checks)} s CPU, median {c:.2f}")
    print(f"main job / checks alone: {f / c:.2f}x (goal <= 2)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
