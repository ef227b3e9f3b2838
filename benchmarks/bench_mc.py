"""Monte-Carlo throughput: vectorised replicates/s per case against a one-replicate-at-a-time loop.

Run: ``PYTHONPATH=. python benchmarks/bench_mc.py [--replicates 200000] [--loop 2000]``.
Both paths compute the same per-dataset quantities (zeta_hat, CV, nu, the L1 error) with the core
estimators, from head/tail counts drawn directly; the loop draws and evaluates one dataset per
iteration, as a naive harness would. Prints one line per case and the speed-up.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from verify.cases import builtin_cases
from verify.samplers import _evaluate, mc_sample


def loop_rate(case, n, reps, rng):
    p = np.asarray(case.p)
    learner = case.get_learner()
    t0 = time.perf_counter()
    for _ in range(reps):
        head = rng.multinomial(n - case.k, p).astype(float)
        tail = rng.multinomial(case.k, p).astype(float)
        _evaluate(head, tail, learner, p, n)
    return reps / (time.perf_counter() - t0)


def vector_rate(case, n, reps, rng):
    t0 = time.perf_counter()
    mc_sample(case, n, reps, rng)
    return reps / (time.perf_counter() - t0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicates", type=int, default=200_000)
    ap.add_argument("--loop", type=int, default=2_000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    print(f"{'case':20s} {'n':>5s} {'vectorised rep/s':>18s} {'loop rep/s':>12s} {'speed-up':>9s}")
    ups = []
    for case in builtin_cases():
        n = case.n[-1]
        v = vector_rate(case, n, args.replicates, rng)
        lo = loop_rate(case, n, args.loop, rng)
        ups.append(v / lo)
        print(f"{case.name:20s} {n:5d} {v:18,.0f} {lo:12,.0f} {v / lo:8.0f}x")
    print(f"median speed-up {np.median(ups):.0f}x (target >= 100x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
