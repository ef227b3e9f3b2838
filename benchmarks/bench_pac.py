"""Benchmark of the Lemma 4 measurement.

1. Per-step cost of the exact evaluation of the agents' policies in the true MDP as |S| grows
   (batched linear solve of the runs whose policy changed), beside the cost of the whole step
   (agent acting, learning and replanning), and how often a re-evaluation is needed.
2. How the sweep scales with workers: the same small lemma4 sweep serially and on 2 worker
   processes, in the same run (wall-clock ratio; CPU time and load average recorded, since the
   machine may be shared).

Usage: ``PYTHONPATH=. python benchmarks/bench_pac.py [--steps 400] [--sizes 5 10 20 40 80] [--no-workers]``
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def bench_evaluation(sizes, n_actions, n_runs, steps):
    from zeta_theory.rl import pac

    rows = []
    for S in sizes:
        ms, es, ag = pac.instance_seeds(0, S, n_actions, 0, n_runs)
        mdp = pac.pac_mdp(S, n_actions, rng=np.random.default_rng(ms))
        T, r, eye = np.asarray(mdp.T), mdp.r, np.eye(S)
        pol = np.random.default_rng(1).integers(n_actions, size=(n_runs, S))
        reps = max(20, 2000 // S)
        t0 = time.perf_counter()
        for _ in range(reps):
            pac._values(T, r, pol, 0.9, eye)
        t_eval = (time.perf_counter() - t0) / reps
        t1 = time.perf_counter()
        for _ in range(reps):
            pac._values(T, r, pol[:1], 0.9, eye)
        t_eval1 = (time.perf_counter() - t1) / reps
        agent = pac.make_agent("zeta-R-MAX", S, n_actions, ag)
        res = pac.measure_sample_complexity(mdp, agent, es, horizon=steps)
        per_step = res.seconds / steps
        evals_per_step = (res.n_evaluations - n_runs) / steps
        rows.append(
            {
                "S": S,
                "A": n_actions,
                "runs": n_runs,
                "eval_all_runs_ms": 1e3 * t_eval,
                "eval_one_run_ms": 1e3 * t_eval1,
                "step_ms": 1e3 * per_step,
                "evaluations_per_step": evals_per_step,
                "eval_share_of_step": evals_per_step * t_eval1 / per_step,
            }
        )
    return rows


def bench_workers():
    from verify.claims import lemma4
    from verify.running.execution import executor

    b = lemma4.PACBudget(
        "bench",
        sizes_S=(5, 10, 20),
        sizes_A=(2, 4),
        instances=1,
        runs=4,
        horizon_per_pair=50,
        min_horizon=1000,
        phase_m=(0.5, 2.0),
        phase_alpha=(1.28,),
        phase_horizon=1500,
    )
    out = {}
    for w in (1, 2):
        la = os.getloadavg()[0]
        c0 = time.process_time()
        t0 = time.perf_counter()
        if w == 1:
            res = lemma4.check_lemma4(budget=b, rng=0)
        else:
            with executor(2) as ex:
                res = lemma4.check_lemma4(budget=b, rng=0, executor=ex)
        out[w] = {
            "wall_s": time.perf_counter() - t0,
            "main_cpu_s": time.process_time() - c0,
            "task_cpu_s": res.details["cpu_task_seconds"],
            "load_before": la,
            "statistic": res.statistic,
        }
    assert out[1]["statistic"] == out[2]["statistic"] or (
        np.isnan(out[1]["statistic"]) and np.isnan(out[2]["statistic"])
    )
    out["speedup_2_over_1"] = out[1]["wall_s"] / out[2]["wall_s"]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--sizes", type=int, nargs="+", default=[5, 10, 20, 40, 80])
    ap.add_argument("--actions", type=int, default=4)
    ap.add_argument("--runs", type=int, default=4)
    ap.add_argument("--no-workers", action="store_true")
    args = ap.parse_args()
    print(f"exact evaluation, A={args.actions}, R={args.runs} lockstep runs, {args.steps} steps of zeta-R-MAX")
    print(f"{'S':>4} {'eval R runs ms':>15} {'eval 1 run ms':>14} {'step ms':>8} {'evals/step':>10} {'eval share':>10}")
    for r in bench_evaluation(args.sizes, args.actions, args.runs, args.steps):
        print(
            f"{r['S']:>4} {r['eval_all_runs_ms']:>15.3f} {r['eval_one_run_ms']:>14.3f} {r['step_ms']:>8.3f} "
            f"{r['evaluations_per_step']:>10.2f} {r['eval_share_of_step']:>10.1%}"
        )
    if not args.no_workers:
        w = bench_workers()
        for k in (1, 2):
            print(
                f"workers={k}: wall {w[k]['wall_s']:.1f} s, task CPU {w[k]['task_cpu_s']:.1f} s, "
                f"load average before {w[k]['load_before']:.2f}"
            )
        print(f"speed-up 2 workers / 1: {w['speedup_2_over_1']:.2f}x (identical statistic: {w[1]['statistic']:.3f})")


if __name__ == "__main__":
    main()
