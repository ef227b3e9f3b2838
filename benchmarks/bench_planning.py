"""Agents against the cost of planning (the targets: at most 3 batched Bellman backups per lockstep
step, Figure 1 and Lemma 4 5x faster than the reference planner): every ratio is measured in the same run.

Run from the repository root::

    PYTHONPATH=. python benchmarks/bench_planning.py --parts step        # [1] lockstep step in backups
    PYTHONPATH=. python benchmarks/bench_planning.py --parts figure1     # [2] Figure 1 full, reference vs pi
    PYTHONPATH=. python benchmarks/bench_planning.py --parts lemma4      # [3] Lemma 4's standard budget
    OPENBLAS_NUM_THREADS=1 PYTHONPATH=. python benchmarks/bench_planning.py --parts scaling --png docs/img/scaling.png

Parts:

1. **step**: CPU time of one lockstep step of 20 runs of each agent of experiment 1 on the grid
   world (S = 25, A = 5), 3000 steps, metric every 10 steps (everything ``run_agent`` does; the
   best of ``--repeat`` runs, default 3, each with a new agent), in
   units of one batched Bellman backup (:func:`zeta_theory.rl.planning.bellman_q` on the same
   20 models, timed in the same run), for each planner (``reference``, ``pi``, and ``pi`` with ``engine="python"``).
2. **figure1**: ``zeta-verify experiments`` with its defaults (3 experiments x 5 agents x 20 runs
   x 3000 steps), serially, with ``--planner reference`` and with the default planner; CPU time of
   the whole command (process CPU, start and outputs included) and the ratio; checks that the
   results (curves, verdicts) are the same.
3. **lemma4**: every task of Lemma 4's budget (``--budget standard``, default; ``full`` runs only
   the defaults) on ``--workers`` processes, with the reference planner and the python engine
   and with the defaults: CPU summed over tasks, wall time, ratio, the same results and verdict.
4. **scaling**: CPU time per agent-step against S (25, 50, 100, 200) and A (2, 5, 10) on random
   MDPs (R-MAX, 4 runs, Lemma 4's loop), for reference, pi-python and compiled, the fitted
   exponents, and the compiled planner's share, plotted.

Configurations (:data:`CONFIGS`): ``reference`` (the planner and loop before the incremental planner),
``pi-python`` (the incremental planner stepped in python), ``compiled`` (the default engine).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

import numpy as np

from zeta_theory.rl.agents import AGENT_NAMES
from zeta_theory.rl.experiments import ExperimentConfig, experiment_agents, run_agent, run_seeds
from zeta_theory.rl.gridworld import make_gridworld
from zeta_theory.rl.planning import bellman_q

#: what is compared: name -> (planner, the planner's engine, the steps' engine). "reference": the
#: planner and loop before the incremental planner (warm-started policy iteration re-run at every plan,
#: one lockstep step at a time in python); "pi-python": the incremental planner (its compiled
#: kernel), still stepped in python; "compiled": the default (whole runs in numba,
#: zeta_theory.rl.engine); "python": the incremental planner without numba (planner="pi",
#: engine="python").
CONFIGS = {
    "reference": ("reference", "auto", "python"),
    "pi-python": ("pi", "auto", "python"),
    "compiled": ("pi", "auto", "compiled"),
    "python": ("pi", "python", "python"),
}
PLANNERS = ("reference", "pi-python", "compiled")


def _cpu(f, repeat=1):
    best = np.inf
    for _ in range(repeat):
        t0 = time.process_time()
        f()
        best = min(best, time.process_time() - t0)
    return best


def backup_seconds(T, r, V, gamma, n=400, repeat=5):
    """CPU seconds of one ``bellman_q`` on the batch (best of ``repeat`` blocks of ``n`` calls)."""
    return _cpu(lambda: [bellman_q(T, r, V, gamma) for _ in range(n)], repeat) / n


def _warm_up():
    """Compile (or load from numba's cache) the kernels before timing."""
    mdp = make_gridworld()
    cfg = ExperimentConfig(experiment=1, n_runs=2, n_steps=50)
    seeds = run_seeds(0, 1, 2)
    for name in AGENT_NAMES:
        ag = experiment_agents(cfg, mdp, seeds)[name]
        run_agent(mdp, ag, [s[0] for s in seeds], n_steps=50)
    from zeta_theory.rl import pac

    pmdp = pac.make_mdp("random", 5, 2, rng=np.random.default_rng(0))
    pac.measure_sample_complexity(pmdp, pac.make_agent("zeta-R-MAX", 5, 2, [0]), [1], horizon=50)


def bench_step(n_runs=20, n_steps=3000, planners=PLANNERS, repeat=3):
    """The lockstep step of each agent and configuration: the best of ``repeat`` runs (each with
    a new agent), against the best of the backup's timing blocks before and after."""
    _warm_up()
    mdp = make_gridworld()
    seeds = run_seeds(0, 1, n_runs)
    rows = {}
    for pl in planners:
        planner, how, eng = CONFIGS[pl]
        cfg = ExperimentConfig(experiment=1, n_runs=n_runs, n_steps=n_steps, planner=planner, engine=how)
        for name in AGENT_NAMES:
            ag = experiment_agents(cfg, mdp, seeds)[name]
            T, r = ag.planning_model()
            tb = backup_seconds(np.array(T), r, ag.V, ag.gamma)
            res: dict = {}
            t = np.inf
            for _ in range(repeat):
                ag = experiment_agents(cfg, mdp, seeds)[name]

                def go(ag=ag, res=res, eng=eng):
                    res.update(run_agent(mdp, ag, [s[0] for s in seeds], n_steps=n_steps, engine=eng))

                t = min(t, _cpu(go))
            tb = min(tb, backup_seconds(np.array(T), r, ag.V, ag.gamma))
            rows[(pl, name)] = (t / n_steps, tb, res)
    print(
        f"\n[1] one lockstep step of {n_runs} runs, experiment 1, {n_steps} steps, metric every 10 steps, best of {repeat}"
    )
    print("    in batched Bellman backups (bellman_q on the same 20 models, timed in the same run)")
    print(f"{'agent':16s} " + " ".join(f"{p:>18s}" for p in planners) + "   same results")
    for name in AGENT_NAMES:
        cells = []
        for pl in planners:
            t, tb, _ = rows[(pl, name)]
            cells.append(f"{t * 1e6:7.0f}us {t / tb:6.1f}bk")
        ref = rows[(planners[0], name)][2]
        same = all(
            np.allclose(rows[(pl, name)][2][k], ref[k], rtol=0, atol=1e-9)
            for pl in planners[1:]
            for k in ("model_error", "agent_error")
        )
        print(f"{name:16s} " + " ".join(f"{c:>18s}" for c in cells) + f"   {same}")
    for pl in planners:
        mean_bk = np.mean([rows[(pl, n)][0] / rows[(pl, n)][1] for n in AGENT_NAMES])
        print(f"mean over agents, {pl:10s}: {mean_bk:5.1f} backups per lockstep step")
    return rows


def bench_figure1(planners=("reference", "pi"), extra=()):
    import resource
    import subprocess
    import sys

    out = {}
    for pl in planners:
        with tempfile.TemporaryDirectory() as d:
            main = "import sys; from verify.cli import main; sys.exit(main(sys.argv[1:]))"
            cmd = [sys.executable, "-c", main, "experiments", "--out", d, "--planner", pl, *extra]
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            wall = time.perf_counter() - t0
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
            with open(f"{d}/results.json") as fh:
                res = json.load(fh)
        out[pl] = (wall, cpu, res)
    print("\n[2] Figure 1 full: zeta-verify experiments (defaults: 3 x 5 agents x 20 runs x 3000 steps), serial")
    for pl, (wall, cpu, _) in out.items():
        print(f"--planner {pl:10s}: {cpu:7.1f} s CPU of the whole command ({wall:6.1f} s wall)")
    if "reference" in out:
        for pl in planners:
            if pl != "reference":
                print(f"ratio reference / {pl}: {out['reference'][1] / out[pl][1]:5.2f}x (CPU)")
        ref = out["reference"][2]["experiments"]
        for pl in planners:
            if pl == "reference":
                continue
            other = out[pl][2]["experiments"]
            same = True
            for e in ref:
                for a, v in ref[e]["agents"].items():
                    w = other[e]["agents"][a]
                    for k in ("model_error", "agent_error"):
                        same &= v[k]["mean"] == w[k]["mean"]
                same &= json.dumps(ref[e]["claims"], sort_keys=True) == json.dumps(other[e]["claims"], sort_keys=True)
            print(f"curves and claims of {pl} identical to reference: {same}")
    return out


def _timed_task(task):
    """One Lemma 4 task in a worker: (key, CPU seconds of the task, its result)."""
    from verify.claims.lemma4 import run_task

    key, (kind, kw), extra = task
    t0 = time.process_time()
    out = run_task(kind, {**kw, **extra})
    return key, time.process_time() - t0, out


def bench_lemma4(budget="standard", workers=2, seed=0):
    """Every task of Lemma 4's ``budget`` (the sweep and the phase diagram), as
    ``zeta-verify lemmas --claim lemma4 --budget BUDGET`` runs them, once with the planner and loop
    before the incremental planner (reference planner, python engine) and once with the defaults
    (compiled engine), on ``workers`` processes; the CPU time summed over tasks, the ratio, the
    wall time, and whether the results and the verdict are the same."""
    from concurrent.futures import ProcessPoolExecutor

    from verify.claims.lemma4 import PACCase, _analyse_tasks, get_pac_budget, sweep_tasks

    case, b = PACCase(), get_pac_budget(budget)
    tasks = sweep_tasks(case, b, seed)
    configs = {"reference": {"planner": "reference", "engine": "python"}, "compiled": {}}
    if budget == "full":
        configs = {"compiled": {}}  # the full budget's reference would take many hours
    _warm_up()  # compile (or load) the kernels once, before the workers start
    out = {}
    print(f"\n[3] Lemma 4, budget {budget!r}: {len(tasks)} tasks on {workers} workers, seed {seed}")
    for name, extra in configs.items():
        t0 = time.perf_counter()
        with ProcessPoolExecutor(workers) as ex:
            done = list(ex.map(_timed_task, [(k, t, extra) for k, t in tasks], chunksize=1))
        wall = time.perf_counter() - t0
        cpu = sum(c for _, c, _ in done)
        res = {k: r for k, _, r in done}
        verdict = _analyse_tasks(case, b, seed, tasks, res)
        out[name] = (cpu, wall, res, verdict)
        by_size: dict = {}
        for (k, _t), (_k, c, _r) in zip(tasks, done):
            if k[0] == "sweep":
                by_size[(k[1], k[2])] = by_size.get((k[1], k[2]), 0.0) + c
        big = sorted(by_size.items(), key=lambda x: -x[1])[:3]
        print(
            f"{name:10s}: {cpu:8.1f} s CPU summed over tasks, {wall:7.1f} s wall; verdict {verdict.verdict!r}; "
            f"costliest sizes: " + ", ".join(f"{sa} {c:.0f} s" for sa, c in big)
        )
    if "reference" in out:
        ref, new = out["reference"], out["compiled"]
        print(f"ratio reference / compiled: {ref[0] / new[0]:.1f}x CPU, {ref[1] / new[1]:.1f}x wall")
        print(f"every task's result identical (timing aside): {_same_tasks(ref[2], new[2])}")
        print(f"verdicts: {ref[3].verdict!r} / {new[3].verdict!r}")
    return out


def _same_tasks(a, b):
    """The two runs' task results are equal but for their timing fields (and the agents' planner)."""

    def strip(r):
        r = {k: v for k, v in r.items() if k not in ("seconds",)}
        if isinstance(r.get("params"), dict):
            r["params"] = {k: v for k, v in r["params"].items() if k != "planner"}
        return json.dumps(r, sort_keys=True, default=str)

    return a.keys() == b.keys() and all(strip(a[k]) == strip(b[k]) for k in a)


def bench_scaling(sizes_S=(25, 50, 100, 200), sizes_A=(2, 5, 10), n_runs=4, n_steps=2000, png=None):
    """CPU per agent-step of R-MAX (m = 2) on random communicating MDPs: Lemma 4's measurement loop
    (:func:`zeta_theory.rl.pac.measure_sample_complexity`) for ``n_steps`` steps, each planner and
    engine of :data:`PLANNERS`, and for the compiled engine the share of its planner (the same run
    with planning once at the end: ``replan_every = n_steps``)."""
    from zeta_theory.rl import pac
    from zeta_theory.rl.agents import LockstepAgent, RMax
    from zeta_theory.rl.planning import bellman_q as _bq

    _warm_up()
    rows = []
    for A in sizes_A:
        for S in sizes_S:
            mdp = pac.pac_mdp(S, A, rng=np.random.default_rng(S * 100 + A))
            seeds = [np.random.SeedSequence(7, spawn_key=(S, A, i)).spawn(2) for i in range(n_runs)]
            row = {"S": S, "A": A}
            for pl, replan in [(p, 1) for p in PLANNERS] + [("compiled-noplan", n_steps)]:
                planner, how, eng = CONFIGS["compiled" if pl == "compiled-noplan" else pl]
                ag = LockstepAgent(
                    S,
                    A,
                    RMax(m=2),
                    gamma=0.9,
                    seeds=[s[1] for s in seeds],
                    planner=planner,
                    engine=how,
                    replan_every=replan,
                )
                t0 = time.process_time()
                pac.measure_sample_complexity(
                    mdp, ag, [s[0] for s in seeds], horizon=n_steps, gamma=0.9, track_known=False, engine=eng
                )
                row[pl] = (time.process_time() - t0) / (n_steps * n_runs)
            T, r = ag.planning_model()
            T = np.array(T)
            row["backup_per_run"] = _cpu(lambda T=T, r=r, ag=ag: _bq(T, r, ag.V, ag.gamma), 20) / n_runs
            rows.append(row)
    print(f"\n[4] CPU per agent-step, R-MAX (m = 2), {n_runs} lockstep runs, {n_steps} steps, random MDPs")
    print(f"{'S':>4s} {'A':>3s} " + " ".join(f"{p:>11s}" for p in PLANNERS) + f" {'planner':>8s} {'backup/run':>11s}")
    for row in sorted(rows, key=lambda x: (x["A"], x["S"])):
        share = 1.0 - row["compiled-noplan"] / row["compiled"]
        print(
            f"{row['S']:4d} {row['A']:3d} "
            + " ".join(f"{row[p] * 1e6:9.1f}us" for p in PLANNERS)
            + f" {100 * share:7.0f}% {row['backup_per_run'] * 1e6:9.1f}us"
        )
    fits = {}
    for pl in PLANNERS:
        for A in sizes_A:
            sub = [x for x in rows if x["A"] == A]
            x = np.log([r["S"] for r in sub])
            y = np.log([r[pl] for r in sub])
            (slope, _), cov = np.polyfit(x, y, 1, cov=True)
            fits[(pl, A)] = slope
            se = float(np.sqrt(cov[0, 0]))
            print(f"fitted exponent of S ({pl}, A = {A}): {slope:.2f} +- {se:.2f} (standard error of the LS slope)")
    for pl in PLANNERS:
        for S in sizes_S:
            sub = [x for x in rows if x["S"] == S]
            slope = np.polyfit(np.log([r["A"] for r in sub]), np.log([r[pl] for r in sub]), 1)[0]
            print(f"fitted exponent of A ({pl}, S = {S}): {slope:.2f}")
    if png:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6.4, 5.4), dpi=150)
        colours = {"reference": "C3", "pi-python": "C1", "compiled": "C0"}  # colour: engine
        for A, ls, mk in zip(sizes_A, ("-", "--", ":"), ("o", "s", "^")):  # line style: A
            sub = sorted((x for x in rows if x["A"] == A), key=lambda x: x["S"])
            for pl in PLANNERS:
                ax.plot(
                    [x["S"] for x in sub],
                    [x[pl] * 1e6 for x in sub],
                    ls,
                    color=colours[pl],
                    marker=mk,
                    label=f"{pl}, A = {A} (slope {fits[(pl, A)]:.2f})",
                )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(list(sizes_S), [str(S) for S in sizes_S])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("number of states S")
        ax.set_ylabel("CPU time per agent-step (us)")
        ax.set_title(f"R-MAX on random MDPs, Lemma 4's loop, {n_runs} lockstep runs, {n_steps} steps")
        ax.legend(fontsize=6, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.14))
        fig.tight_layout()
        os.makedirs(os.path.dirname(png) or ".", exist_ok=True)
        fig.savefig(png)
        with open(os.path.splitext(png)[0] + ".json", "w") as fh:
            json.dump(rows, fh, indent=1)
        print(f"plot: {png} (data: {os.path.splitext(png)[0]}.json)")
    return rows, fits


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", default="step,figure1,lemma4,scaling")
    ap.add_argument("--png", default=None, help="where to save the scaling plot")
    ap.add_argument("--quick", action="store_true", help="small sizes (smoke run)")
    ap.add_argument("--budget", default="standard", choices=["quick", "standard", "full"], help="Lemma 4's budget")
    ap.add_argument("--workers", type=int, default=2, help="worker processes for Lemma 4's tasks")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each agent in the step part (the best counts)")
    a = ap.parse_args()
    parts = set(a.parts.split(","))
    if "step" in parts:
        bench_step(n_steps=300 if a.quick else 3000, repeat=a.repeat)
    if "figure1" in parts:
        bench_figure1(extra=("--steps", "300") if a.quick else ())
    if "lemma4" in parts:
        bench_lemma4(budget="quick" if a.quick else a.budget, workers=a.workers)
    if "scaling" in parts:
        if a.quick:
            bench_scaling(sizes_S=(10, 20, 40), sizes_A=(2, 3), n_steps=100, png=a.png)
        else:
            bench_scaling(png=a.png)


if __name__ == "__main__":
    main()
