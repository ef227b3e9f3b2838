"""Agents against the cost of planning (issue 16): every ratio is measured in the same run.

Run from the repository root::

    PYTHONPATH=. python benchmarks/bench_planning.py --parts step        # [1] lockstep step in backups
    PYTHONPATH=. python benchmarks/bench_planning.py --parts figure1     # [2] Figure 1 full, reference vs pi
    PYTHONPATH=. python benchmarks/bench_planning.py --parts lemma4      # [3] Lemma 4 configurations
    OPENBLAS_NUM_THREADS=1 PYTHONPATH=. python benchmarks/bench_planning.py --parts scaling --png docs/img/scaling.png

Parts:

1. **step**: CPU time of one lockstep step of 20 runs of each agent of experiment 1 on the grid
   world (S = 25, A = 5), 3000 steps, metric every 10 steps (everything ``run_agent`` does), in
   units of one batched Bellman backup (:func:`zeta_theory.rl.planning.bellman_q` on the same
   20 models, timed in the same run), for each planner (``reference``, ``pi``, ``pi-numpy``).
2. **figure1**: ``zeta-verify experiments`` with its defaults (3 experiments x 5 agents x 20 runs
   x 3000 steps), serially, with ``--planner reference`` and with the default planner; CPU time of
   the whole command (process CPU, start and outputs included) and the ratio; checks that the
   results (curves, verdicts) are the same.
3. **lemma4**: the agents of Lemma 4's sweep (:func:`zeta_theory.rl.pac.measure_sample_complexity`)
   on two of the largest configurations of the standard budget, one instance, 4 runs, the standard
   horizon, reference against default planner.
4. **scaling**: CPU time per agent-step against S (25, 50, 100, 200) and A (2, 5, 10) on random
   MDPs (R-MAX, 4 runs), the fitted exponent in S, and where the time goes (planner kernel
   against the rest), plotted.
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

#: what is compared: name -> (planner, engine). "reference": the planner and loop when the issue was
#: filed (warm-started policy iteration re-run at every plan, one lockstep step at a time in python);
#: "pi-python": the incremental planner, still stepped in python; "compiled": the default (whole
#: runs in numba, zeta_theory.rl.engine); "pi-numpy": the incremental planner without numba.
CONFIGS = {
    "reference": ("reference", "python"),
    "pi-python": ("pi", "python"),
    "compiled": ("pi", "compiled"),
    "pi-numpy": ("pi-numpy", "python"),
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


def bench_step(n_runs=20, n_steps=3000, planners=PLANNERS):
    _warm_up()
    mdp = make_gridworld()
    seeds = run_seeds(0, 1, n_runs)
    rows = {}
    for pl in planners:
        planner, eng = CONFIGS[pl]
        cfg = ExperimentConfig(experiment=1, n_runs=n_runs, n_steps=n_steps, planner=planner, engine=eng)
        for name in AGENT_NAMES:
            ag = experiment_agents(cfg, mdp, seeds)[name]
            T, r = ag.planning_model()
            tb = backup_seconds(np.array(T), r, ag.V, ag.gamma)
            res = {}

            def go(ag=ag, res=res, eng=eng):
                res.update(run_agent(mdp, ag, [s[0] for s in seeds], n_steps=n_steps, engine=eng))

            t = _cpu(go)
            tb = min(tb, backup_seconds(np.array(T), r, ag.V, ag.gamma))
            rows[(pl, name)] = (t / n_steps, tb, res)
    print(f"\n[1] one lockstep step of {n_runs} runs, experiment 1, {n_steps} steps, metric every 10 steps")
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


def bench_lemma4(configs=((40, 8), (80, 2)), agents=("R-MAX", "zeta-R-MAX"), n_runs=4):
    from zeta_theory.rl import pac

    print(f"\n[3] Lemma 4's sweep: one instance, {n_runs} lockstep runs, horizon 100 S A (the standard budget's)")
    print(f"{'(S, A)':>9s} {'agent':12s} {'reference':>10s} {'pi':>8s} {'ratio':>6s}  same counts")
    tot = {"reference": 0.0, "pi": 0.0}
    for S, A in configs:
        for name in agents:
            res = {}
            for pl in ("reference", "pi"):
                mdp_seed, env_seeds, agent_seeds = pac.instance_seeds(0, S, A, 0, n_runs)
                mdp = pac.make_mdp("random", S, A, rng=np.random.default_rng(mdp_seed))

                def go(pl=pl, mdp=mdp, env_seeds=env_seeds, agent_seeds=agent_seeds, name=name, S=S, A=A):
                    ag = pac.make_agent(name, S, A, agent_seeds, planner=pl)
                    return pac.measure_sample_complexity(mdp, ag, env_seeds, horizon=pac.horizon_for(S, A))

                t0 = time.process_time()
                run = go()
                res[pl] = (time.process_time() - t0, run.sample_complexity)
                tot[pl] += res[pl][0]
            same = np.array_equal(res["pi"][1], res["reference"][1])
            print(
                f"{(S, A)!s:>9s} {name:12s} {res['reference'][0]:9.1f}s {res['pi'][0]:7.1f}s "
                f"{res['reference'][0] / res['pi'][0]:5.1f}x  {same}"
            )
    print(f"total: reference {tot['reference']:.1f} s, pi {tot['pi']:.1f} s, ratio {tot['reference'] / tot['pi']:.1f}x")
    return tot


def bench_scaling(sizes_S=(25, 50, 100, 200), sizes_A=(2, 5, 10), n_runs=4, n_steps=2000, png=None):
    from zeta_theory.rl import pac
    from zeta_theory.rl.agents import LockstepAgent, RMax, RunStreams
    from zeta_theory.rl.planning import IncrementalPI

    _warm_up()
    rows = []
    for A in sizes_A:
        for S in sizes_S:
            mdp = pac.pac_mdp(S, A, rng=np.random.default_rng(S * 100 + A))
            seeds = [np.random.SeedSequence(7, spawn_key=(S, A, i)).spawn(2) for i in range(n_runs)]
            for pl in ("reference", "pi"):
                ag = LockstepAgent(S, A, RMax(m=2), gamma=0.9, seeds=[s[1] for s in seeds], planner=pl)
                env = RunStreams([s[0] for s in seeds])
                states = np.zeros(n_runs, dtype=np.intp)
                kernel = [0.0]
                if pl == "pi":
                    orig = IncrementalPI.update

                    def timed(self, *a, orig=orig, **k):
                        t0 = time.process_time()
                        orig(self, *a, **k)
                        kernel[0] += time.process_time() - t0

                    IncrementalPI.update = timed
                t0 = time.process_time()
                for _ in range(n_steps):
                    a = ag.act(states)
                    s_next = mdp.sample_next(states, a, env.next())
                    ag.observe(states, a, s_next, mdp.R[s_next])
                    states = s_next
                t = (time.process_time() - t0) / (n_steps * n_runs)
                if pl == "pi":
                    IncrementalPI.update = orig
                T, r = ag.planning_model()
                tb = backup_seconds(np.array(T), r, ag.V, ag.gamma, n=50, repeat=3) / n_runs
                rows.append((S, A, pl, t, kernel[0] / (n_steps * n_runs), tb))
    print(f"\n[4] CPU per agent-step, R-MAX (m = 2), {n_runs} lockstep runs, {n_steps} steps, random MDPs")
    print(f"{'S':>4s} {'A':>3s} {'reference':>11s} {'pi':>9s} {'pi kernel':>10s} {'backup/run':>11s}")
    by = {}
    for S, A, pl, t, k, tb in rows:
        by.setdefault((S, A), {})[pl] = (t, k, tb)
    for (S, A), d in sorted(by.items(), key=lambda x: (x[0][1], x[0][0])):
        print(
            f"{S:4d} {A:3d} {d['reference'][0] * 1e6:9.0f}us {d['pi'][0] * 1e6:7.0f}us "
            f"{d['pi'][1] * 1e6:8.0f}us {d['pi'][2] * 1e6:9.1f}us"
        )
    fits = {}
    for pl in ("reference", "pi"):
        for A in sizes_A:
            x = np.log(list(sizes_S))
            y = np.log([by[(S, A)][pl][0] for S in sizes_S])
            (slope, _), cov = np.polyfit(x, y, 1, cov=True)
            fits[(pl, A)] = slope
            se = float(np.sqrt(cov[0, 0]))
            print(f"fitted exponent of S ({pl}, A = {A}): {slope:.2f} +- {se:.2f} (standard error of the LS slope)")
    if png:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6.4, 5.2), dpi=150)
        for A, c in zip(sizes_A, ("C0", "C1", "C2")):
            for pl, ls in (("reference", "--"), ("pi", "-")):
                ys = [by[(S, A)][pl][0] * 1e6 for S in sizes_S]
                ax.plot(sizes_S, ys, ls, color=c, marker="o", label=f"{pl}, A = {A} (slope {fits[(pl, A)]:.2f})")
            ax.plot(
                sizes_S,
                [by[(S, A)]["pi"][1] * 1e6 for S in sizes_S],
                ":",
                color=c,
                marker="x",
                label=f"pi kernel only, A = {A}",
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(list(sizes_S), [str(S) for S in sizes_S])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("number of states S")
        ax.set_ylabel("CPU time per agent-step (us)")
        ax.set_title(f"R-MAX on random MDPs, {n_runs} lockstep runs, {n_steps} steps")
        ax.legend(fontsize=6, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.14))
        fig.tight_layout()
        os.makedirs(os.path.dirname(png) or ".", exist_ok=True)
        fig.savefig(png)
        with open(os.path.splitext(png)[0] + ".json", "w") as fh:
            json.dump([dict(zip(("S", "A", "planner", "step_s", "kernel_s", "backup_per_run_s"), r)) for r in rows], fh)
        print(f"plot: {png} (data: {os.path.splitext(png)[0]}.json)")
    return rows, fits


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", default="step,figure1,lemma4,scaling")
    ap.add_argument("--png", default=None, help="where to save the scaling plot")
    ap.add_argument("--quick", action="store_true", help="small sizes (smoke run)")
    a = ap.parse_args()
    parts = set(a.parts.split(","))
    if "step" in parts:
        bench_step(n_steps=300 if a.quick else 3000)
    if "figure1" in parts:
        bench_figure1(extra=("--steps", "300") if a.quick else ())
    if "lemma4" in parts:
        bench_lemma4(configs=((10, 2),) if a.quick else ((40, 8), (80, 2)))
    if "scaling" in parts:
        if a.quick:
            bench_scaling(sizes_S=(10, 20), sizes_A=(2,), n_steps=100, png=a.png)
        else:
            bench_scaling(png=a.png)


if __name__ == "__main__":
    main()
