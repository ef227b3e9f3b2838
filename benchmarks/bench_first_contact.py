"""What a new user meets first, against its own baseline in the same run, CPU (user + sys of the
process and its children), repeats interleaved so that every command sees the same load:

* ``zeta-verify`` (the quick suite, as it runs by default) against the same command without plots
  and search (its checks alone; the goal: at most 2x);
* ``zeta-verify experiments`` (Figure 1, its defaults) against its agents' CPU, the sum of its
  tasks' ``cpu_seconds`` (``meta.task_cpu_seconds`` of its results.json; the goal: at most 2x).

Prints each command's CPU per repeat, the medians and both ratios (the medians' ratio; for the
experiments also the ratio per repeat, the agents measured in the same process).

Warm runs, as a user meets them after the first: each command runs once unmeasured first (numba's
compile cache and Python's bytecode cache filled), and the commands may write Python's bytecode
cache even where the environment says not to (``PYTHONDONTWRITEBYTECODE``: in a fresh clone every
run would compile every module of the package from source, which an installed package never
does); ``--no-bytecode-cache`` keeps the environment's setting (modules without a cached bytecode
file then compile at every run).

    python benchmarks/bench_first_contact.py [--repeats 3] [--parts main,experiments] [--no-bytecode-cache]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile

PARTS = ("main", "experiments")


def _cpu(args: list[str], out: str, env: dict[str, str] | None = None) -> float:
    """CPU seconds of ``python -m verify ARGS --out OUT`` (a child process, waited for)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(
        [sys.executable, "-m", "verify", *args, "--out", out], check=True, stdout=subprocess.DEVNULL, env=env
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _series(name: str, xs: list[float]) -> str:
    return f"{name}: {', '.join(f'{x:.2f}' for x in xs)} s CPU, median {statistics.median(xs):.2f}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--parts", default=",".join(PARTS), help=f"comma-separated, of {', '.join(PARTS)}")
    parser.add_argument(
        "--no-bytecode-cache",
        action="store_true",
        help="keep the environment's PYTHONDONTWRITEBYTECODE (modules without cached bytecode compile at every run)",
    )
    opts = parser.parse_args(argv)
    parts = [p for p in opts.parts.split(",") if p]
    if not parts or any(p not in PARTS for p in parts):
        parser.error(f"--parts={opts.parts!r} must name some of {', '.join(PARTS)}")
    env = dict(os.environ)
    if not opts.no_bytecode_cache:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
    commands = {
        "full": ["--no-progress"],
        "checks": ["lemmas", "--no-plots", "--no-search", "--no-progress"],
        "exp": ["experiments", "--no-progress"],
    }
    chosen = [k for k, part in (("full", "main"), ("checks", "main"), ("exp", "experiments")) if part in parts]
    full: list[float] = []
    checks: list[float] = []
    exp: list[float] = []
    agents: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in chosen:  # warm-up, not measured: the caches as after a first run
            _cpu(commands[name], os.path.join(tmp, f"warm-{name}"), env)
        for i in range(opts.repeats):
            if "main" in parts:
                full.append(_cpu(commands["full"], os.path.join(tmp, f"full{i}"), env))
                checks.append(_cpu(commands["checks"], os.path.join(tmp, f"checks{i}"), env))
            if "experiments" in parts:
                out = os.path.join(tmp, f"exp{i}")
                exp.append(_cpu(commands["exp"], out, env))
                with open(os.path.join(out, "results.json"), encoding="utf-8") as fh:
                    agents.append(float(json.load(fh)["meta"]["task_cpu_seconds"]))
    if full:
        f, c = statistics.median(full), statistics.median(checks)
        print(_series("zeta-verify (quick suite)", full))
        print(_series("its checks alone (--no-plots --no-search)", checks))
        print(f"main job / checks alone: {f / c:.2f}x (goal <= 2)")
    if exp:
        e, a = statistics.median(exp), statistics.median(agents)
        print(_series("zeta-verify experiments", exp))
        print(_series("its agents (meta.task_cpu_seconds)", agents))
        per = ", ".join(f"{x / y:.2f}" for x, y in zip(exp, agents))
        print(f"experiments / its agents: {e / a:.2f}x (goal <= 2); per repeat {per}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
