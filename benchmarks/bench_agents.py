"""Speed of the agents, the planners and the Figure 1 reproduction (a benchmark, not a unit test).

Run from the repository root::

    PYTHONPATH=. python benchmarks/bench_agents.py            # everything, about 2 minutes on 2 cores
    PYTHONPATH=. python benchmarks/bench_agents.py --quick    # smaller sizes, for a smoke run
    PYTHONPATH=. python benchmarks/bench_agents.py --parts 1 --runs 40   # part 1 only, 40 lockstep runs

It prints, all measured in the same run:

1. agent-steps per second of each agent with 20 runs in lockstep against the same agent run one
   run at a time (20 separate single-run agents, same seeds, same steps), and the ratio
   (target >= 8x). The metric is not recorded during this part (planning and learning only).
2. a value-iteration sweep over a batch of random MDPs (25 states, 5 actions, gamma 0.95, tol
   1e-8): batched ``value_iteration`` against a plain per-MDP numpy loop, and against
   pymdptoolbox's ``ValueIteration`` when it is installed (skipped otherwise).
3. the full Figure 1 reproduction: 3 experiments x 5 agents x 20 runs x 3000 steps, metric every
   10 steps, through ``zeta-verify experiments`` with ``--workers 2`` (target <= 20 s on 2 cores,
   never above 60 s), and serially.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np

from zeta_theory.rl.agents import AGENT_NAMES
from zeta_theory.rl.experiments import ExperimentConfig, experiment_agents, run_agent, run_seeds
from zeta_theory.rl.gridworld import make_gridworld
from zeta_theory.rl.mdp import random_mdp
from zeta_theory.rl.planning import value_iteration


def bench_lockstep(n_runs=20, n_steps=3000):
    mdp = make_gridworld()
    cfg = ExperimentConfig(experiment=1, n_runs=n_runs, n_steps=n_steps)
    seeds = run_seeds(0, 1, n_runs)
    rows = []
    for name in AGENT_NAMES:
        agent = experiment_agents(cfg, mdp, seeds)[name]
        t0 = time.process_time()
        run_agent(mdp, agent, [s[0] for s in seeds], n_steps=n_steps, record_every=n_steps)
        t_lock = time.process_time() - t0
        checks_lock = agent.n_pi_checks / agent.n_plans
        t_single = 0.0
        checks_single = 0.0
        cfg1 = ExperimentConfig(experiment=1, n_runs=1, n_steps=n_steps)
        for i in range(n_runs):
            a1 = experiment_agents(cfg1, mdp, [seeds[i]])[name]
            t0 = time.process_time()
            run_agent(mdp, a1, [seeds[i][0]], n_steps=n_steps, record_every=n_steps)
            t_single += time.process_time() - t0
            checks_single += a1.n_pi_checks / a1.n_plans / n_runs
        lock_sps = n_runs * n_steps / t_lock
        single_sps = n_runs * n_steps / t_single
        rows.append((name, lock_sps, single_sps, lock_sps / single_sps, checks_lock, checks_single))
    print(
        f"\n[1] agent-steps per CPU-second, grid world, {n_runs} runs x {n_steps} steps (experiment 1 parameters; "
        "process CPU time, so that other load on a shared machine does not count)"
    )
    print(
        "    PI checks per plan: improvement checks of policy iteration per replanning; in lockstep a plan "
        "takes as many as its slowest run"
    )
    print(
        f"{'agent':16s} {'lockstep':>12s} {'one-at-a-time':>14s} {'ratio':>7s}   {'PI checks per plan: lockstep / alone':>36s}"
    )
    for name, a, b, r, cl, cs in rows:
        print(f"{name:16s} {a:12.0f} {b:14.0f} {r:6.1f}x   {cl:20.2f} / {cs:.2f}")
    return rows


def _plain_vi(T, r, gamma, tol):
    V = np.zeros(T.shape[0])
    while True:
        V_new = (r + gamma * T @ V).max(axis=1)
        if np.abs(V_new - V).max() < tol:
            return V_new
        V = V_new


def bench_vi(n_mdps=200, repeats=3):
    rng = np.random.default_rng(0)
    mdps = [random_mdp(25, 5, concentration=0.5, rng=rng) for _ in range(n_mdps)]
    T = np.stack([m.T for m in mdps])
    r = np.stack([m.r for m in mdps])
    gamma, tol = 0.95, 1e-8
    best = lambda f: min((lambda t0: (f(), time.perf_counter() - t0)[1])(time.perf_counter()) for _ in range(repeats))  # noqa: E731
    t_batch = best(lambda: value_iteration(T, r, gamma, tol=tol))
    t_loop = best(lambda: [_plain_vi(T[i], r[i], gamma, tol) for i in range(n_mdps)])
    Vb = value_iteration(T, r, gamma, tol=tol).V
    Vl = np.stack([_plain_vi(T[i], r[i], gamma, tol) for i in range(n_mdps)])
    print(f"\n[2] value iteration, {n_mdps} random MDPs (25 states, 5 actions), gamma {gamma}, tol {tol}")
    print(f"batched value_iteration : {t_batch * 1e3:8.1f} ms")
    print(
        f"plain per-MDP numpy loop: {t_loop * 1e3:8.1f} ms   ratio {t_loop / t_batch:5.1f}x   "
        f"max |dV| {np.abs(Vb - Vl).max():.1e}"
    )
    try:
        import mdptoolbox.mdp as mtb
    except ImportError:
        print("pymdptoolbox           : not installed, skipped")
        return t_batch, t_loop, None

    def toolbox():
        out = []
        for i in range(n_mdps):
            vi = mtb.ValueIteration(np.transpose(T[i], (1, 0, 2)), r[i], gamma, epsilon=tol, max_iter=100000)
            vi.max_iter = 100000  # it otherwise replaces max_iter by its own (loose) iteration bound
            vi.run()
            out.append(vi.V)
        return out

    t_tb = best(toolbox)
    pols = []
    for i in range(n_mdps):
        vi = mtb.ValueIteration(np.transpose(T[i], (1, 0, 2)), r[i], gamma, epsilon=tol, max_iter=100000)
        vi.max_iter = 100000
        vi.run()
        pols.append(np.asarray(vi.policy))
    # its stopping rule bounds the span of the last change, so its V may be off by a constant:
    # compare the exact values of its greedy policies with the optimum instead
    from zeta_theory.rl.mdp import policy_evaluation
    from zeta_theory.rl.planning import policy_iteration

    gap = np.abs(policy_evaluation(T, r, np.stack(pols), gamma) - policy_iteration(T, r, gamma).V).max()
    print(
        f"pymdptoolbox loop       : {t_tb * 1e3:8.1f} ms   ratio {t_tb / t_batch:5.1f}x   "
        f"max |V^pi - V*| of its policies {gap:.1e} (span-based stopping rule)"
    )
    return t_batch, t_loop, t_tb


def bench_figure1(workers=2, serial=True, extra=()):
    import argparse as ap
    import json

    from verify.cli.experiments import configure_parser, run

    out = {}
    for w in [workers, 1] if serial else [workers]:
        p = ap.ArgumentParser()
        configure_parser(p)
        with tempfile.TemporaryDirectory() as d:
            args = p.parse_args(["--out", d] + (["--workers", str(w)] if w > 1 else []) + list(extra))
            t0 = time.perf_counter()
            run(args)
            wall = time.perf_counter() - t0
            with open(f"{d}/results.json") as fh:
                cpu = json.load(fh)["meta"]["task_cpu_seconds"]
            out[w] = (wall, cpu)
    print(
        "\n[3] full Figure 1 reproduction: 3 experiments x 5 agents x 20 runs x 3000 steps, metric every 10 steps"
        + (f" (options {' '.join(extra)})" if extra else " (default options: replan every step)")
    )
    for w, (t, cpu) in out.items():
        print(
            f"workers={w}: {t:6.1f} s wall (all outputs written); tasks' CPU time {cpu:6.1f} s "
            f"(= {cpu / w:5.1f} s per worker if evenly spread)"
        )
    try:
        print(f"load average during the run: {os.getloadavg()}")
    except OSError:  # pragma: no cover
        pass
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller sizes (smoke run)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--runs", type=int, default=20, help="lockstep runs in part 1 (default 20)")
    ap.add_argument("--parts", default="1,2,3", help="comma-separated parts to run (default 1,2,3)")
    a = ap.parse_args()
    parts = set(a.parts.split(","))
    if a.quick:
        bench_lockstep(n_runs=a.runs, n_steps=200)
        bench_vi(n_mdps=40, repeats=1)
        return
    if "1" in parts:
        bench_lockstep(n_runs=a.runs)
    if "2" in parts:
        bench_vi()
    if "3" in parts:
        bench_figure1(a.workers)
        bench_figure1(a.workers, serial=False, extra=("--replan-every", "3"))


if __name__ == "__main__":
    main()
