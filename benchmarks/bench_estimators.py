"""Estimator benchmark: ratios against baselines measured in the same run.

Run:  python benchmarks/bench_estimators.py [--quick] [--json FILE]

1. Closed-form CV + nu of one dataset against the definition-literal refit (one refit per
   left-out sample) at n = 50, 200, 1000. Target: >= 500x at n = 1000.
2. zeta_hat + cv_variance over 10^6 count vectors (S = 5 and S = 25) against one np.log pass over
   the same (10^6, S) array. Target: within 10x for S = 5.
3. ProgressTracker cost per transition, one run and 20 runs in lockstep.

Times are the best of several repeats (shared machines are noisy); only the ratios are targets.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import zeta_theory as zt
from zeta_theory import reference as ref


def best_time(fn, repeats=5, min_time=0.05):
    """Best per-call time over ``repeats`` timings, each looping until ``min_time`` elapsed."""
    best = np.inf
    for _ in range(repeats):
        calls, t0 = 0, time.perf_counter()
        while True:
            fn()
            calls += 1
            dt = time.perf_counter() - t0
            if dt >= min_time:
                break
        best = min(best, dt / calls)
    return best


def bench_closed_vs_literal(rng, ns, repeats):
    rows = []
    learner = zt.DirichletLearner(1.0)
    for n in ns:
        seq = rng.integers(0, 5, n)
        counts = np.bincount(seq, minlength=5)
        t_closed = best_time(lambda: zt.cv_and_variance(counts, learner), repeats)
        t_lit = best_time(
            lambda: (ref.literal_cv_loss(seq, 5, learner), ref.literal_cv_variance(seq, 5, learner)),
            max(1, repeats // 2),
            min_time=0.0,
        )
        rows.append({"n": n, "closed_s": t_closed, "literal_s": t_lit, "ratio": t_lit / t_closed})
    return rows


def bench_batch(rng, sizes, N, repeats):
    rows = []
    learner = zt.DirichletLearner(1.0)
    for S in sizes:
        p = rng.dirichlet(np.ones(S))
        head = rng.multinomial(40, p, size=N)
        tail = rng.multinomial(10, p, size=N)
        full = head + tail
        t_log = best_time(lambda: np.log(full + 1.0), repeats)
        t_est = best_time(lambda: (zt.zeta_hat(head, tail, learner), zt.cv_variance(full, learner)), repeats)
        t_zeta = best_time(lambda: zt.zeta(head, tail, learner, 1.0), repeats)
        rows.append(
            {
                "S": S,
                "N": N,
                "log_pass_s": t_log,
                "zeta_hat+cv_variance_s": t_est,
                "ratio": t_est / t_log,
                "zeta_s": t_zeta,
                "zeta_ratio": t_zeta / t_log,
            }
        )
    return rows


def bench_tracker(rng, T, repeats):
    rows = []
    learner = zt.DirichletLearner(1.0)
    for R in (None, 20):
        shape = (T,) if R is None else (T, R)
        s, a, sn = rng.integers(0, 25, shape), rng.integers(0, 5, shape), rng.integers(0, 25, shape)

        def run():
            tr = zt.ProgressTracker(25, 5, 25, 10, learner, 1.0, n_runs=R)
            tr.update(s, a, sn)
            return tr

        t = best_time(run, repeats, min_time=0.0)
        transitions = T * (1 if R is None else R)
        rows.append(
            {"runs": 1 if R is None else R, "steps": T, "s_per_step": t / T, "s_per_transition": t / transitions}
        )
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    ap.add_argument("--json", help="also write the numbers to this file")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    repeats = 2 if args.quick else 5
    out = {
        "closed_vs_literal": bench_closed_vs_literal(rng, [50, 200] if args.quick else [50, 200, 1000], repeats),
        "batch": bench_batch(rng, [5, 25], 10_000 if args.quick else 1_000_000, repeats),
        "tracker": bench_tracker(rng, 200 if args.quick else 2000, repeats),
    }
    print("closed form vs literal refit (CV + nu of one dataset)")
    for r in out["closed_vs_literal"]:
        print(
            f"  n={r['n']:5d}  closed {r['closed_s'] * 1e6:9.1f} us  literal {r['literal_s'] * 1e3:9.2f} ms  ratio {r['ratio']:8.0f}x"
        )
    print("zeta_hat + cv_variance over N count vectors, against one np.log pass")
    for r in out["batch"]:
        print(
            f"  S={r['S']:3d} N={r['N']:8d}  log {r['log_pass_s'] * 1e3:8.1f} ms  estimators "
            f"{r['zeta_hat+cv_variance_s'] * 1e3:8.1f} ms  ratio {r['ratio']:5.1f}x   (zeta alone {r['zeta_ratio']:4.1f}x)"
        )
    print("ProgressTracker (25 states, 5 actions, k=10)")
    for r in out["tracker"]:
        print(
            f"  runs={r['runs']:3d}  {r['s_per_step'] * 1e6:7.1f} us per step  {r['s_per_transition'] * 1e6:7.2f} us per transition"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
