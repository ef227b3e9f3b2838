import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from verify.claims.experiments import evaluate_claims, score_claims
from verify.cli.experiments import configure_parser, run
from zeta_theory.rl.experiments import (
    ExperimentConfig,
    fit_parameters,
    run_experiment,
    run_one,
    summarize,
)
from zeta_theory.rl.gridworld import make_gridworld

MDP = make_gridworld()


def parse(*argv):
    p = argparse.ArgumentParser()
    configure_parser(p)
    return p.parse_args(list(argv))


@pytest.mark.full
def test_run_one_shapes_and_determinism():
    cfg = ExperimentConfig(experiment=3, n_runs=3, n_steps=120, change_at=60)
    a = run_one(cfg, MDP, "zeta-EB", seed=4)
    b = run_one(cfg, MDP, "zeta-EB", seed=4)
    assert a["model_error"].shape == (3, 13) and list(a["steps"][:3]) == [0, 10, 20] and a["steps"][-1] == 120
    assert np.array_equal(a["model_error"], b["model_error"])
    assert a["changed_states"] == b["changed_states"] and len(a["changed_states"]) == 3
    # V* changes at the change step, not before
    assert np.all(a["v_star"][:, 0] == a["v_star"][0, 0])
    c = run_one(cfg, MDP, "zeta-EB", seed=5)
    assert not np.array_equal(a["model_error"], c["model_error"])


@pytest.mark.full
def test_runs_are_prefix_stable():
    # run i of an experiment does not depend on how many runs are simulated
    small = run_one(ExperimentConfig(experiment=2, n_runs=2, n_steps=60), MDP, "BEB", seed=1)
    large = run_one(ExperimentConfig(experiment=2, n_runs=4, n_steps=60), MDP, "BEB", seed=1)
    assert np.array_equal(small["model_error"], large["model_error"][:2])


def test_experiment2_priors_are_random_per_run():
    from zeta_theory.rl.experiments import experiment_agents, run_seeds

    cfg = ExperimentConfig(experiment=2, n_runs=2, n_steps=10)
    agents = experiment_agents(cfg, MDP, run_seeds(0, 2, 2))
    p = agents["BEB"].strategy._prior
    assert p.shape == (2, 25, 5, 25) and not np.array_equal(p[0], p[1])
    assert p.min() >= 0 and p.max() <= 2.0 * MDP.T.max()
    m = agents["R-MAX"].strategy._m
    assert m.min() >= 8 and m.max() <= 12


def test_summarize():
    x = np.array([[1.0, 2.0], [3.0, 6.0]])
    s = summarize(x)
    assert np.allclose(s["mean"], [2, 4]) and np.allclose(s["std"], [np.sqrt(2), np.sqrt(8)])
    assert np.allclose(s["stderr"], s["std"] / np.sqrt(2))


def fake(err, n_steps=100, vstar=10.0):
    R, K = err.shape
    return {
        "steps": np.linspace(0, n_steps, K).astype(int),
        "model_error": err,
        "agent_error": err,
        "v_star": np.full((R, K), vstar),
    }


def test_verdicts_follow_the_data():
    cfg = ExperimentConfig(experiment=2, n_runs=10, n_steps=100)
    rng = np.random.default_rng(0)
    good = np.abs(rng.normal(0, 0.01, (10, 11)))
    good[:, -1] = 0.0  # 2a and 2b are read about the policy: every run ends exactly optimal
    good = fake(good)
    bad = fake(5 + rng.normal(0, 0.1, (10, 11)))
    noisy = fake(np.where(np.arange(10)[:, None] < 5, 0.0, 0.5) + np.zeros((10, 11)))
    res = {2: {"R-MAX": bad, "BEB": bad, "zeta-R-MAX": good, "zeta-EB": good}}
    cl = {c["id"]: c["verdict"] for c in evaluate_claims(res, {2: cfg})}
    assert cl == {"2a": "reproduced", "2b": "reproduced"}
    res = {2: {"R-MAX": good, "BEB": good, "zeta-R-MAX": bad, "zeta-EB": bad}}
    cl = {c["id"]: c["verdict"] for c in evaluate_claims(res, {2: cfg})}
    assert cl == {"2a": "not reproduced", "2b": "not reproduced"}
    res = {2: {"R-MAX": noisy, "BEB": noisy, "zeta-R-MAX": noisy, "zeta-EB": noisy}}
    cl = {c["id"]: c["verdict"] for c in evaluate_claims(res, {2: cfg})}
    assert cl == {"2a": "inconclusive", "2b": "inconclusive"}


def test_slowdown_claim():
    cfg = ExperimentConfig(experiment=1, n_runs=6, n_steps=100)
    K = 11
    fast = np.zeros((6, K))
    fast[:, :2] = 5.0
    slow = np.zeros((6, K))
    slow[:, :9] = 5.0
    res = {
        1: {
            "R-MAX": fake(fast),
            "BEB": fake(fast),
            "zeta-R-MAX": fake(slow),
            "zeta-EB": fake(slow),
            "epsilon-greedy": fake(slow),
        }
    }
    c = {x["id"]: x for x in evaluate_claims(res, {1: cfg})}
    assert c["1c"]["verdict"] == "not reproduced"
    # areas under the error curves (trapezoid rule): 8 x 50 + 25 = 425 against 50 + 25 = 75
    assert c["1c"]["per_agent"][0]["ratio"] == pytest.approx(425 / 75)
    res[1]["zeta-R-MAX"] = fake(fast)
    res[1]["zeta-EB"] = fake(fast)
    c = {x["id"]: x for x in evaluate_claims(res, {1: cfg})}
    assert c["1c"]["verdict"] == "reproduced"


def _rule_verdict(per_run, v_star, kind, lo, hi, fraction=0.02):
    """The verdict rule of evaluate_claims, recomputed from a run's written per-run final errors and
    its written interval (a bootstrap percentile interval: within the runs' range)."""
    x = np.asarray(per_run, float)
    assert x.min() - 1e-12 <= lo <= hi <= x.max() + 1e-12
    tol = fraction * abs(float(np.mean(v_star)))
    below, above = hi < tol, lo > tol
    if kind == "fails":
        below, above = above, below
    return "reproduced" if below else ("not reproduced" if above else "inconclusive")


@pytest.mark.full
def test_cli_end_to_end(tmp_path, capsys):
    import csv
    import re

    out = tmp_path / "out"
    run(parse("--experiment", "3", "--runs", "2", "--steps", "90", "--out", str(out)))
    printed = capsys.readouterr().out
    assert "1a " not in printed and str(out / "report.md") in printed
    data = json.loads((out / "results.json").read_text())
    assert set(data) == {
        "meta",
        "experiments",
        "tolerance_sensitivity",
        "tolerance_sensitivity_by_metric",
        "tolerance_robust",
    }
    assert data["meta"]["seed"] == 0 and data["meta"]["instance"]["instance_seed"] == 34
    # docs/outputs.md documents every key written (meta, per agent, per claim, per agent of a claim)
    doc = (Path(__file__).resolve().parents[1] / "docs" / "outputs.md").read_text()
    e3 = data["experiments"]["3"]
    claim = e3["claims"]["model_error"][0]
    keys = set(data["meta"]) | set(data["meta"]["instance"]) | set(e3) | set(e3["agents"]["BEB"])
    keys |= set(claim) | {k for c in e3["claims"]["model_error"] for r in c["per_agent"] for k in r}
    keys |= {k for c in e3["claims"]["model_error"] for f in c["evidence"] for k in f}
    assert sorted(k for k in keys if f"`{k}`" not in doc and f'"{k}"' not in doc) == []
    e3 = data["experiments"]["3"]
    assert set(e3["agents"]) == {"epsilon-greedy", "R-MAX", "BEB", "zeta-R-MAX", "zeta-EB"}
    assert len(e3["agents"]["BEB"]["model_error"]["mean"]) == 10
    # seed 0, 2 runs x 90 steps: the agents have barely explored when the change comes at step 27;
    # with 2 runs the bootstrap interval spans little more than the two values, hence "exploratory"
    verdicts = {m: {c["id"]: c["verdict"] for c in e3["claims"][m]} for m in ("model_error", "agent_error")}
    # (3a under the paper's metric: "not reproduced" since the defaults follow eqs. 1-2 and give never-tried
    # pairs optimistic initial values; with the absorbing construction it was "reproduced")
    assert verdicts == {
        # 3b is read about the policy (a majority of runs exactly optimal): 2 runs cannot decide it
        "model_error": {"3a": "not reproduced", "3b": "inconclusive"},
        "agent_error": {"3a": "reproduced", "3b": "inconclusive"},
    }
    # every per-agent verdict follows the rule applied to the per-run final errors written to final_errors.csv
    rows = list(csv.DictReader((out / "final_errors.csv").open()))
    assert len(rows) == 5 * 2
    kinds = {"3a": "fails", "3b": "converges"}
    for metric, claims in e3["claims"].items():
        for c in claims:
            for r in c["per_agent"]:
                mine = [x for x in rows if x["agent"] == r["agent"]]
                fin = [float(x["final_" + metric]) for x in mine]
                vs = [float(x["v_star_final"]) for x in mine]
                assert r["final_error_mean"] == pytest.approx(np.mean(fin), rel=1e-12)
                assert r["tol"] == pytest.approx(0.02 * abs(np.mean(vs)), rel=1e-12)
                want = _rule_verdict(fin, vs, kinds[c["id"]], r["ci_low"], r["ci_high"])
                assert r["verdict"] == want, (metric, c["id"], r["agent"])
    # claims.csv, the printed table and report.md carry the same verdicts
    written = {
        (x["metric"], x["id"], x["agent"]): (x["overall_verdict"], x["verdict"])
        for x in csv.DictReader((out / "claims.csv").open())
    }
    assert written == {
        (m, c["id"], r["agent"]): (c["verdict"], r["verdict"])
        for m, cs in e3["claims"].items()
        for c in cs
        for r in c["per_agent"]
    }
    assert re.search(r"^3a\s+not reproduced\s+reproduced\s+(yes|no)\s+After the change at step 27,", printed, re.M)
    assert re.search(r"^3b\s+inconclusive\s+inconclusive\s+(yes|no)\s+After the change,", printed, re.M)
    # 2 runs x 90 steps is too small to decide: labelled exploratory everywhere
    assert data["meta"]["exploratory"] is True
    assert data["meta"]["exploratory_reasons"] == [
        "2 runs < 10",
        "90 steps < experiment 3's default change step 900",
        "90 steps < the default length 3000",
    ]
    assert printed.startswith("EXPLORATORY run")
    # the verdicts at tol = 1, 2, 5 and 10 % of |V*(s_I)|; the 2 % column is the run's verdict
    sens = data["tolerance_sensitivity"]
    assert set(sens) == {"3a", "3b"} and all(set(v) == {"1%", "2%", "5%", "10%"} for v in sens.values())
    assert {k: v["2%"] for k, v in sens.items()} == verdicts["model_error"]
    assert data["tolerance_robust"]["model_error"] == {k: len(set(v.values())) == 1 for k, v in sens.items()}
    for f in ("curves.csv", "claims.csv", "final_errors.csv", "figure1_model_error.png", "report.md"):
        assert (out / f).stat().st_size > 0
    # the paper's Figure 1 by default; the secondary figures on demand, the run saying how
    secondary = ("figure1_agent_error", "final_errors", "performance_profile", "environment")
    assert not any((out / f"{f}.png").exists() for f in secondary)
    note = next(line for line in printed.splitlines() if "more figures" in line)
    assert note.startswith(f"4 more figures ({', '.join(secondary)}): zeta-verify experiments ")
    assert note.endswith("--resume --all-plots draws them from the saved tasks")
    assert "Not drawn by this run: `figure1_agent_error`" in (out / "report.md").read_text()
    md = (out / "report.md").read_text()
    assert "| 3 |" in md
    assert "**Exploratory run: too small to decide the claims**" in md
    assert (
        md.count("### Tolerance sensitivity") == 2 and "| claim | tol 1% | tol 2% | tol 5% | tol 10% | robust |" in md
    )
    assert md.count("**overall: 3a** | | | | | | **not reproduced**") == 1  # the paper's metric
    assert md.count("**overall: 3a** | | | | | | **reproduced**") == 1  # the acting policies
    assert md.count("**overall: 3b** | | | | | | **inconclusive**") == 2
    assert "| evidence flags |" in md


@pytest.mark.full
def test_cli_user_instance_and_workers(tmp_path):
    from zeta_theory.rl.mdp import random_mdp

    m = random_mdp(6, 2, rng=3)
    path = tmp_path / "mine.npz"
    np.savez(path, T=m.T, R=m.R, start=2)
    out = tmp_path / "o"
    run(
        parse(
            "--experiment",
            "1",
            "--runs",
            "2",
            "--steps",
            "40",
            "--instance",
            str(path),
            "--out",
            str(out),
            "--workers",
            "2",
        )
    )
    data = json.loads((out / "results.json").read_text())
    assert data["meta"]["instance"]["start"] == 2 and data["meta"]["instance"]["n_states"] == 6
    # V*(s_I) is the user's MDP's, at the user's start state
    from zeta_theory.rl.gridworld import GAMMA

    v = m.solve(GAMMA).V
    assert data["meta"]["instance"]["v_star_start"] == pytest.approx(v[2], rel=1e-12) and v[2] != pytest.approx(v[0])
    serial = tmp_path / "s"
    run(parse("--experiment", "1", "--runs", "2", "--steps", "40", "--instance", str(path), "--out", str(serial)))
    d2 = json.loads((serial / "results.json").read_text())
    assert (
        data["experiments"]["1"]["agents"]["zeta-EB"]["model_error"]
        == d2["experiments"]["1"]["agents"]["zeta-EB"]["model_error"]
    )


def _best_value_by_enumeration(T, r, gamma, start):
    """max over every deterministic policy of V^pi(start), each by a linear solve."""
    import itertools

    S, A, _ = T.shape
    best = -np.inf
    for pol in itertools.product(range(A), repeat=S):
        P = T[np.arange(S), pol]
        v = np.linalg.solve(np.eye(S) - gamma * P, r[np.arange(S), pol])
        best = max(best, v[start])
    return best


def test_cli_state_action_rewards(tmp_path):
    import csv

    from zeta_theory.rl.gridworld import GAMMA
    from zeta_theory.rl.mdp import random_mdp

    m = random_mdp(5, 2, reward="state_action", rng=1)
    assert m.R.shape == (5, 2)
    path = tmp_path / "sa.npz"
    np.savez(path, T=m.T, R=m.R)
    out = tmp_path / "o"
    run(parse("--experiment", "2", "--runs", "2", "--steps", "30", "--instance", str(path), "--out", str(out)))
    inst = json.loads((out / "results.json").read_text())["meta"]["instance"]
    assert inst["reward_on_arrival"] is False and inst["start"] == 0
    # V* is that of the state-action rewards R[s, a] (checked over all 32 deterministic policies)
    best = _best_value_by_enumeration(m.T, m.R, GAMMA, 0)
    assert inst["v_star_start"] == pytest.approx(best, rel=1e-10)
    rows = list(csv.DictReader((out / "final_errors.csv").open()))
    assert len(rows) == 5 * 2
    for x in rows:
        assert float(x["v_star_final"]) == pytest.approx(best, rel=1e-10)
        # no policy beats V*: the errors are values of real policies under the same rewards
        assert float(x["final_model_error"]) >= -1e-9 and float(x["final_agent_error"]) >= -1e-9


@pytest.mark.parametrize(
    "argv, match",
    [
        (("--runs", "0"), "runs=0"),
        (("--steps", "-5"), "steps=-5"),
        (("--seed", "-1"), "seed=-1"),
        (("--record-every", "0"), "record_every=0"),
        (("--workers", "0"), "workers=0"),
        (("--instance", "/nonexistent.npz"), "instance="),
    ],
)
def test_cli_bad_input(argv, match, tmp_path):
    with pytest.raises(ValueError, match=match):
        run(parse(*argv, "--out", str(tmp_path)))


def test_cli_bad_instance_file(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, T=-np.ones((2, 1, 2)), R=np.zeros(2))
    with pytest.raises(ValueError, match="non-negative"):
        run(parse("--instance", str(bad), "--out", str(tmp_path / "o")))


@pytest.mark.full
def test_fit_parameters_scores_each_grid_point_and_puts_the_best_first():
    from zeta_theory.rl.experiments import AGENT_PARAMS

    # neither the grid's order nor beta's is the order of the scores (400 steps: at 200 steps betas
    # of 1 to 10 give exactly tied scores under policy iteration's first-within-tol tie rule)
    grid = [0.5, 10.0, 1.0]
    rows = fit_parameters("zeta-EB", {"beta": grid}, n_runs=2, n_steps=400)
    cfg = ExperimentConfig(experiment=1, n_runs=2, n_steps=400)
    for r in rows:
        # the score of a grid point: the mean model error of a run with its parameters and the fit's seed
        fresh = run_one(cfg, MDP, "zeta-EB", 12345, {"zeta-EB": {**AGENT_PARAMS["zeta-EB"], "beta": r["beta"]}})
        assert r["score"] == pytest.approx(fresh["model_error"].mean(), rel=1e-12)
        assert r["final"] == pytest.approx(fresh["model_error"][:, -1].mean(), rel=1e-12)
        assert (r["alpha"], r["learner_prior"]) == (0.1, 0.01)
    assert [r["beta"] for r in rows] == [1.0, 10.0, 0.5]
    assert rows[0]["score"] < rows[1]["score"] < rows[2]["score"]


@pytest.mark.slow
def test_full_experiment_1_claims():
    cfg = ExperimentConfig(experiment=1)
    res = run_experiment(cfg, MDP, seed=0)
    claims = {c["id"]: c for c in evaluate_claims({1: res}, {1: cfg})}
    # docs/experiment-readings.md §6 (default instance, seed 0, 20 runs x 3000 steps, this version's
    # defaults and tie rule): R-MAX's and zeta-R-MAX's final errors straddle tol (0.26)
    assert {k: c["verdict"] for k, c in claims.items()} == {
        "1a": "not reproduced",  # read about the policy: 1 of 40 runs of R-MAX and BEB ends exactly optimal
        "1b": "not reproduced",  # read about the policy: no run ends on an exactly optimal policy
        "1c": "inconclusive",  # time ratios below 3, zeta-R-MAX straddles tol
        "1d": "reproduced",  # epsilon-greedy's acting policy is never exactly optimal
    }
    assert claims["1b"]["tolerance_verdict"] == "inconclusive"
    assert [r["exact_optimal_runs"] for r in claims["1b"]["per_agent"]] == [0, 0]
    # 1a is read about the policy: its headline does not hang on the tolerance (its profile is beside it)
    assert claims["1a"]["critical"]["parameter"] and not claims["1c"]["depends_on_reading"]
    surv = [r["survival_ratio"] for r in claims["1c"]["per_agent"]]
    assert surv == pytest.approx([1.39, 1.35], abs=0.01)
    final = {r["agent"]: r["final_error_mean"] for k in ("1a", "1b", "1d") for r in claims[k]["per_agent"]}
    assert final == pytest.approx(
        {"R-MAX": 0.180, "BEB": 0.138, "zeta-R-MAX": 0.195, "zeta-EB": 0.156, "epsilon-greedy": 0.116}, abs=0.005
    )
    ratios = [r["ratio"] for r in claims["1c"]["per_agent"]]
    assert ratios == pytest.approx([1.288, 1.621], abs=0.005)


@pytest.mark.parametrize("name", ["epsilon-greedy", "zeta-R-MAX"])
def test_recorded_errors_equal_fresh_evaluations(name):
    # run_agent re-evaluates only the runs whose policy changed since the last record (and all runs
    # after the change of dynamics); every recorded error must equal a fresh exact evaluation
    from zeta_theory.rl.experiments import _change, experiment_agents, run_agent, run_seeds
    from zeta_theory.rl.mdp import expected_rewards, policy_evaluation
    from zeta_theory.rl.planning import policy_iteration

    cfg = ExperimentConfig(experiment=3, n_runs=3, n_steps=200, change_at=100, record_every=5)
    seeds = run_seeds(2, 3, 3)
    agent = experiment_agents(cfg, MDP, seeds)[name]
    T_after, _ = _change(cfg, MDP, seeds)
    log = []
    greedy, acting = agent.greedy_model_policy, agent.acting_policy
    agent.greedy_model_policy = lambda: log.append(["model", greedy().copy()]) or log[-1][1]
    agent.acting_policy = lambda: log.append(["agent", np.array(acting())]) or log[-1][1]
    res = run_agent(
        MDP, agent, [s[0] for s in seeds], n_steps=200, reset_every=30, record_every=5, change_at=100, T_after=T_after
    )
    for j, step in enumerate(res["steps"]):
        T = np.broadcast_to(MDP.T if step < 100 else T_after, (3,) + MDP.T.shape)
        r = expected_rewards(T, MDP.R, "arrival")
        v_star = policy_iteration(T, r, 0.95).V[:, MDP.start]
        (k1, pm), (k2, pa) = log[2 * j], log[2 * j + 1]
        assert (k1, k2) == ("model", "agent")
        assert np.allclose(
            res["model_error"][:, j], v_star - policy_evaluation(T, r, pm, 0.95)[:, MDP.start], rtol=0, atol=1e-12
        )
        assert np.allclose(
            res["agent_error"][:, j], v_star - policy_evaluation(T, r, pa, 0.95)[:, MDP.start], rtol=0, atol=1e-12
        )


def _curves(out):
    data = json.loads((out / "results.json").read_text())
    return {
        e: {a: v["model_error"]["mean"] + v["agent_error"]["mean"] for a, v in x["agents"].items()}
        for e, x in data["experiments"].items()
    }, data["meta"]


@pytest.mark.full
def test_resume_reuses_matching_tasks_only(tmp_path):
    out = tmp_path / "out"
    argv = ("--experiment", "1", "--runs", "2", "--steps", "60", "--out", str(out))
    run(parse(*argv))
    first, meta = _curves(out)
    assert meta["n_tasks_run"] == 5 and meta["n_tasks_resumed"] == 0
    assert len(list((out / "tasks").glob("*.json"))) == 5
    (out / "tasks" / "1-BEB.json").write_text("{not json")  # a damaged file is recomputed
    run(parse(*argv, "--resume"))
    again, meta = _curves(out)
    assert again == first and meta["n_tasks_run"] == 1 and meta["n_tasks_resumed"] == 4
    assert json.loads((out / "tasks" / "1-BEB.json").read_text())["settings"]["agent"] == "BEB"  # rewritten
    run(parse(*argv, "--resume", "--seed", "3"))  # other settings: nothing reused
    other, meta = _curves(out)
    assert meta["n_tasks_run"] == 5 and meta["n_tasks_resumed"] == 0 and other != first
    run(parse(*argv))  # without --resume: all rerun
    assert _curves(out)[1]["n_tasks_run"] == 5
    assert not (out / "final_errors.png").exists()  # a secondary figure: drawn on demand
    run(parse(*argv, "--resume", "--all-plots"))  # what the run's note says: no task runs again
    assert _curves(out)[1]["n_tasks_resumed"] == 5
    for f in ("figure1_model_error", "figure1_agent_error", "final_errors", "performance_profile", "environment"):
        assert (out / f"{f}.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.full
@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_interrupted_experiments_keep_finished_tasks(tmp_path, sig):
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "out"
    # long enough (15 tasks of 3 x 8000 steps) that a loaded machine cannot finish before the signal
    cmd = [sys.executable, "-m", "verify", "experiments", "--runs", "3", "--steps", "8000", "--out", str(out)]
    env = dict(os.environ, PYTHONPATH=str(root))
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and not list((out / "tasks").glob("*.json")):
        time.sleep(0.02)
    proc.send_signal(getattr(signal, sig))
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "--resume" in err and len(err.strip().splitlines()) == 1
    done = list((out / "tasks").glob("*.json"))
    assert 1 <= len(done) < 15
    for f in done:
        json.loads(f.read_text())  # complete, never half-written
    assert not list(out.rglob("*.tmp")) and not (out / "results.json").exists()
    res = subprocess.run(cmd + ["--resume"], env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    resumed, meta = _curves(out)
    assert meta["n_tasks_resumed"] == len(done) and meta["n_tasks_run"] + meta["n_tasks_resumed"] == 15
    fresh = tmp_path / "fresh"
    assert subprocess.run(cmd[:-1] + [str(fresh)], env=env, capture_output=True, timeout=300).returncode == 0
    assert _curves(fresh)[0] == resumed


def test_claims_rule_states_the_configured_numbers():
    from verify.claims.experiments import claims_rule

    txt = claims_rule(ExperimentConfig(converge_tol_fraction=0.05, final_window_fraction=0.2, slowdown_factor=2.5))
    assert "last 20 % of the steps" in txt and "tol = 5 % of |V*(s_I)|" in txt and "below 2.5" in txt
    assert "tol = 2 % of |V*(s_I)|" in claims_rule(ExperimentConfig())


@pytest.mark.full
def test_agent_options_reach_the_agents_and_partial_overrides_merge():
    from zeta_theory.rl.experiments import experiment_agents, run_seeds

    cfg = ExperimentConfig(experiment=1, n_runs=2, n_steps=10)
    opts = {
        "zeta-EB": {"beta": 5.0, "bayesian": True, "negative": "abs", "before_k": "known", "margin": "eq12"},
        "BEB": {"bonus_count": "visits"},
        "R-MAX": {"m_noisy": 20, "optimism": "reward"},
        "epsilon-greedy": {"unvisited_model": "uniform"},
    }
    agents = experiment_agents(cfg, MDP, run_seeds(0, 1, 2), opts)
    z = agents["zeta-EB"].params()
    assert (z["beta"], z["bayesian"], z["negative"], z["before_k"], z["margin"]) == (5.0, True, "abs", "known", "eq12")
    assert z["alpha"] == 0.1 and z["learner_prior"] == 0.01  # the rest of AGENT_PARAMS is kept
    assert agents["BEB"].params()["bonus_count"] == "visits"
    assert agents["R-MAX"].params()["optimism"] == "reward"
    assert agents["R-MAX"].strategy._m.max() == 20.0
    assert agents["epsilon-greedy"].params()["unvisited_model"] == "uniform"
    a = run_one(cfg, MDP, "zeta-EB", 0, opts)
    b = run_one(cfg, MDP, "zeta-EB", 0)
    assert a["params"]["bayesian"] is True and b["params"]["bayesian"] is False


@pytest.mark.parametrize(
    "params, match",
    [
        ({"zeta-EB": {"betta": 1.0}}, r"agent 'zeta-EB'.*betta.*allowed"),
        ({"zeta": {"beta": 1.0}}, r"params has agents \['zeta'\]"),
    ],
)
def test_unknown_agent_parameters_are_errors(params, match):
    from zeta_theory.rl.experiments import experiment_agents, run_seeds

    with pytest.raises(ValueError, match=match):
        experiment_agents(ExperimentConfig(n_runs=1, n_steps=10), MDP, run_seeds(0, 1, 1), params)


def test_rmax_high_thresholds_go_to_the_noisier_cells():
    from zeta_theory.rl.experiments import experiment_agents, run_seeds
    from zeta_theory.rl.gridworld import NOISY, noisier_cells

    assert noisier_cells(MDP) == list(NOISY)
    literal = make_gridworld(reading="literal")
    assert noisier_cells(literal) == [s for s in range(25) if s not in NOISY]
    m = experiment_agents(ExperimentConfig(n_runs=1, n_steps=10), literal, run_seeds(0, 1, 1))["R-MAX"].strategy._m
    assert (m[0, list(NOISY)] == 8).all() and (m[0, 0] == 12).all()


@pytest.mark.parametrize("support", ["support", "every", "thresholds"])
def test_experiment2_wrong_prior_readings(support):
    from zeta_theory.rl.experiments import experiment_agents, run_seeds

    cfg = ExperimentConfig(experiment=2, n_runs=3, n_steps=10, wrong_prior=support)
    agents = experiment_agents(cfg, MDP, run_seeds(0, 2, 3))
    p = agents["BEB"].strategy._prior
    off = np.broadcast_to(MDP.T == 0, p.shape)
    inf = 2.0 * MDP.T
    rm = agents["R-MAX"]
    if support == "support":
        assert (p[off] == 0).all() and (p[~off] > 0).all()
        assert p[~off].min() >= inf[inf > 0].min() and p[~off].max() <= inf.max()
        # prior counts stay below the thresholds on some pairs: R-MAX still has unknown pairs to explore
        assert rm.strategy.unknown(rm).any()
    elif support == "every":
        assert (p[off] > 0).all()
        assert not rm.strategy.unknown(rm).any()
    else:  # the replication's: random thresholds in [8, 12], no pseudo-counts; BEB's prior on every successor
        assert (p[off] > 0).all()
        assert rm.strategy._prior is None and rm.strategy.unknown(rm).all()
        m = rm.strategy._m
        assert m.min() >= 8 and m.max() <= 12 and len(np.unique(m)) > 1


@pytest.mark.parametrize(
    "arrays, match",
    [
        ({"T": np.full((2, 1, 2), 0.5 + 0j), "R": np.zeros(2)}, "complex"),
        ({"T": np.full((2, 1, 2), 0.5), "R": np.zeros(2) + 0j}, "complex"),
        ({"T": np.full((2, 1, 2), 0.5), "R": np.array([0.0, 1e308])}, "at most 1e\\+100"),
        ({"T": np.full((2, 1, 2), 0.5), "R": np.zeros(2), "start": np.array(1.7)}, "start=.*integer state index"),
        ({"T": np.full((2, 1, 2), 0.5), "R": np.zeros(2), "start": np.array([0, 1])}, "start=.*integer state index"),
        ({"T": np.full((2, 1, 2), 0.5), "R": np.zeros(2), "goal": np.array(99)}, "goal=.*in 0..1"),
        ({"T": np.full((2, 1, 2), 0.5), "R": np.zeros(2), "noisy": np.array([0, -1])}, "noisy=.*in 0..1"),
    ],
)
def test_instance_files_are_validated(arrays, match, tmp_path):
    from zeta_theory.rl.gridworld import load_instance

    f = tmp_path / "inst.npz"
    np.savez(f, **arrays)
    with pytest.raises((ValueError, TypeError), match=match):
        load_instance(f)


def _cli(*argv):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "verify", *argv], capture_output=True, text=True, timeout=120)


@pytest.mark.full
def test_cli_unusable_paths_and_huge_sizes_are_one_line_errors(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "tasks").write_text("a file where the tasks folder goes")
    r = _cli("experiments", "--experiment", "1", "--runs", "1", "--steps", "20", "--out", str(out))
    assert r.returncode == 2 and "cannot use the path" in r.stderr and "tasks" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    r = _cli(
        "experiments", "--experiment", "1", "--runs", "100000", "--steps", str(10**6), "--out", str(tmp_path / "m")
    )
    assert r.returncode == 2 and "needs about" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "m").exists()
    r = _cli("experiments", "--steps", str(10**20), "--out", str(tmp_path / "m"))
    assert r.returncode == 2 and "steps=" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    one = tmp_path / "one_action.npz"
    np.savez(one, T=np.full((3, 1, 3), 1 / 3), R=np.array([0.0, 0.0, 1.0]))
    r = _cli("experiments", "--instance", str(one), "--out", str(tmp_path / "e3"))
    assert r.returncode == 2 and "n_actions=1" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "e3").exists()
    r = _cli("experiments", "--replan-every", "0", "--out", str(tmp_path / "never"))
    assert r.returncode == 2 and "replan_every=0" in r.stderr and not (tmp_path / "never").exists()


def test_cli_bad_dask_address_is_one_line_and_writes_nothing(tmp_path):
    pytest.importorskip("dask.distributed")
    r = _cli(
        "experiments",
        "--experiment",
        "1",
        "--runs",
        "1",
        "--steps",
        "20",
        "--dask",
        "foo://x",
        "--out",
        str(tmp_path / "d"),
    )
    assert r.returncode == 2 and "dask='foo://x'" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "d").exists()


def test_parameters_the_experiment_sets_are_errors_and_count_prior_reaches_rmax():
    from zeta_theory.rl.experiments import experiment_agents, run_seeds

    for bad in ({"R-MAX": {"m": 3}}, {"R-MAX": {"prior": 0.0}}, {"BEB": {"prior": 0.0}}):
        with pytest.raises(ValueError, match="set by the experiment"):
            experiment_agents(ExperimentConfig(n_runs=1, n_steps=10), MDP, run_seeds(0, 1, 1), bad)
    cfg = ExperimentConfig(experiment=2, n_runs=2, n_steps=10)
    rm = experiment_agents(cfg, MDP, run_seeds(0, 2, 2), {"R-MAX": {"count_prior": False}})["R-MAX"]
    assert rm.strategy.count_prior is False and rm.strategy.unknown(rm).all()  # prior no longer counts as visits


def test_one_run_or_zero_value_gives_no_verdict_and_negative_values_keep_a_positive_tolerance():
    rng = np.random.default_rng(1)
    good = lambda R, v: fake(np.abs(rng.normal(0, 0.01, (R, 11))), vstar=v)  # noqa: E731
    bad = lambda R, v: fake(5 + rng.normal(0, 0.1, (R, 11)), vstar=v)  # noqa: E731
    for R, v, want in ((1, 10.0, "inconclusive"), (10, 0.0, "inconclusive"), (10, -10.0, "reproduced")):
        cfg = ExperimentConfig(experiment=2, n_runs=R, n_steps=100)
        res = {2: {"R-MAX": bad(R, v), "BEB": bad(R, v), "zeta-R-MAX": good(R, v), "zeta-EB": good(R, v)}}
        cl = evaluate_claims(res, {2: cfg})
        assert {c["tolerance_verdict"] for c in cl} == {want}, (R, v)  # 2a, 2b: read about the policy beside it
        assert all(r["tol"] == 0.02 * abs(v) for c in cl for r in c["per_agent"])


def test_claim_text_states_the_configured_change_step():
    cfg = ExperimentConfig(experiment=3, n_runs=3, n_steps=100, change_at=30)
    res = {3: {a: fake(np.zeros((3, 11))) for a in ("R-MAX", "BEB", "zeta-R-MAX", "zeta-EB")}}
    texts = {c["id"]: c["claim"] for c in evaluate_claims(res, {3: cfg})}
    assert "step 30" in texts["3a"] and "900" not in texts["3a"]


def test_memory_check_counts_the_tasks_that_run_at_once(monkeypatch):
    from verify.cli import experiments as ec
    from zeta_theory.rl.gridworld import make_gridworld

    mdp = make_gridworld()
    monkeypatch.setattr(ec, "_available_memory", lambda: 10 * 2**30)  # 10 GiB
    ec._check_memory(10_000, 3000, 10, mdp, 2)  # about 2.4 GiB per task: two fit
    with pytest.raises(ValueError, match="runs=10000.*8 task"):
        ec._check_memory(10_000, 3000, 10, mdp, 8)
    args = parse("--runs", "10000", "--dask", "local")
    monkeypatch.setattr(
        ec.os, "cpu_count", lambda: 64
    )  # a local cluster has LOCAL_DASK_WORKERS workers, not one per core
    assert ec._validate(args)[0] == 10_000


def _decaying(steps, runs, scale, seed):
    """Errors 5 exp(-t / scale) with 10 % multiplicative noise: settled well before the end."""
    rng = np.random.default_rng(seed)
    return 5.0 * np.exp(-steps / scale)[None, :] * (1 + 0.1 * rng.random((runs, steps.size)))


def test_score_claims_speed_claim_can_fail_on_synthetic_curves():
    steps = np.arange(0, 3001, 10)
    orig = _decaying(steps, 10, 100.0, 0)
    same = {"R-MAX": orig, "BEB": orig, "zeta-R-MAX": orig, "zeta-EB": orig, "epsilon-greedy": orig}
    got = {c["id"]: c["verdict"] for c in score_claims(same, steps, 10.0, experiment=1)}
    assert got["1c"] == "reproduced" and got["1a"] == got["1b"] == "reproduced"
    # the zeta agents' curves are their originals' stretched 5 x in time: clearly slower
    slow = _decaying(steps, 10, 500.0, 0)
    stretched = dict(same, **{"zeta-R-MAX": slow, "zeta-EB": slow})
    c = {c["id"]: c for c in score_claims(stretched, steps, 10.0, experiment=1)}
    assert c["1c"]["verdict"] == "not reproduced"
    assert all(r["ratio_ci_low"] > 3 and r["ratio"] == pytest.approx(5, rel=0.02) for r in c["1c"]["per_agent"])
    # the same holds when the originals settle late (the settling-time ratio was capped there)
    late = _decaying(steps, 10, 400.0, 1)
    later = _decaying(steps, 10, 2000.0, 1)
    c = {
        c["id"]: c
        for c in score_claims(
            dict(same, **{"R-MAX": late, "BEB": late, "zeta-R-MAX": later, "zeta-EB": later}), steps, 10.0, experiment=1
        )
    }
    assert c["1c"]["verdict"] == "not reproduced"


def test_score_claims_is_exported_and_intervals_are_never_negative():
    import verify

    assert "score_claims" in verify.__all__ and verify.score_claims is score_claims
    steps = np.arange(0, 101, 10)
    rng = np.random.default_rng(3)
    tiny = np.abs(rng.normal(0, 0.05, (3, steps.size)))
    tiny[0] = 2.0  # one run far off: a t-interval would reach below 0
    cl = score_claims({"R-MAX": tiny, "BEB": tiny, "zeta-R-MAX": tiny, "zeta-EB": tiny}, steps, 10.0, experiment=2)
    assert cl and all(r["ci_low"] >= 0 for c in cl for r in c["per_agent"])
