"""The readings and evidence of the experiments: experiment 2's --wrong-prior readings, the
replication preset and its published numbers, the evidence flags beside each verdict, the
random-action floor, experiment 3's change set, the negative-zeta readings and the final-error
figure."""

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from verify.claims.experiments import REPLICATION_PUBLISHED, compare_published, evidence_flags
from verify.cli.experiments import configure_parser, run
from zeta_theory.rl.agents import NEGATIVE_FLOOR, LockstepAgent, ZetaEB
from zeta_theory.rl.experiments import (
    REPLICATION_PRESET,
    ExperimentConfig,
    epsilon_soft_floor,
    random_action_floor,
    run_one,
)
from zeta_theory.rl.gridworld import load_instance, make_gridworld
from zeta_theory.rl.mdp import expected_rewards, policy_evaluation

MDP = make_gridworld()
REPLICATION = Path(__file__).parent / "data" / "replication_instance.npz"


def parse(*argv):
    p = argparse.ArgumentParser()
    configure_parser(p)
    return p.parse_args(list(argv))


def test_random_action_floor_is_the_error_of_the_epsilon_mixed_optimal_policy():
    assert random_action_floor(MDP, 0.0) == pytest.approx(0.0, abs=1e-9)
    opt = MDP.solve(0.95)
    r = expected_rewards(MDP.T, MDP.R, "arrival")
    v_uniform = policy_evaluation(MDP.T, r, np.full((25, 5), 0.2), 0.95)[MDP.start]
    assert random_action_floor(MDP, 1.0) == pytest.approx(opt.V[MDP.start] - v_uniform, rel=1e-10)
    f = [random_action_floor(MDP, e) for e in (0.1, 0.3, 0.6)]
    assert 0 < f[0] < f[1] < f[2]


def test_epsilon_soft_floor_is_the_best_epsilon_soft_policys_error():
    # by hand: value iteration on the epsilon-mixed model, independent of the policy iteration used
    eps, gamma = 0.3, 0.95
    r = expected_rewards(MDP.T, MDP.R, "arrival")
    T_mix = (1 - eps) * MDP.T + eps * MDP.T.mean(axis=1, keepdims=True)
    r_mix = (1 - eps) * r + eps * r.mean(axis=1, keepdims=True)
    v = np.zeros(MDP.n_states)
    for _ in range(2000):
        v = (r_mix + gamma * T_mix @ v).max(axis=1)
    v_star = MDP.solve(gamma).V[MDP.start]
    soft, floor = epsilon_soft_floor(MDP, eps), random_action_floor(MDP, eps)
    assert soft == pytest.approx(v_star - v[MDP.start], abs=1e-9)
    assert round(soft, 2) == 6.04 and round(floor, 2) == 6.16  # the default instance's numbers
    # no epsilon-soft policy does better: random base policies, each evaluated exactly
    rng = np.random.default_rng(0)
    for _ in range(20):
        base = rng.integers(0, MDP.n_actions, MDP.n_states)
        P = np.full((MDP.n_states, MDP.n_actions), eps / MDP.n_actions)
        P[np.arange(MDP.n_states), base] += 1 - eps
        assert v_star - policy_evaluation(MDP.T, r, P, gamma)[MDP.start] >= soft - 1e-9
    assert epsilon_soft_floor(MDP, 0.0) == pytest.approx(0.0, abs=1e-9)


def test_random_action_flag_names_both_floors_and_the_soft_one_decides():
    res = {"n_pairs": 125, "random_action_floor": 0.30, "epsilon_soft_floor": 0.20}
    (flag,) = evidence_flags(res, "epsilon-greedy", "fails", "agent_error", 0.25)
    assert flag["flag"] == "random_action_floor" and flag["value"] == 0.30
    assert "0.30 under the optimal policy" in flag["text"]
    assert "at least 0.20 under any epsilon-soft policy" in flag["text"]
    assert not flag["decides"]  # the best epsilon-soft policy (0.20) is below tol 0.25
    (flag,) = evidence_flags({**res, "epsilon_soft_floor": 0.26}, "epsilon-greedy", "fails", "agent_error", 0.25)
    assert flag["decides"]
    assert "best acting" not in flag["text"]


@pytest.mark.full
def test_evidence_flags_say_when_the_setup_decides():
    # experiment 2 with pseudo-counts on every successor: R-MAX knows every pair at step 0
    cfg = ExperimentConfig(experiment=2, n_runs=2, n_steps=60, wrong_prior="every")
    res = run_one(cfg, MDP, "R-MAX", 0)
    assert (np.asarray(res["known_at_start"]) == 125).all()
    flags = {f["flag"]: f for f in evidence_flags(res, "R-MAX", "fails", "model_error", 0.25)}
    assert flags["known_at_step_0"]["decides"] and flags["known_at_step_0"]["value"] == 1.0
    assert flags["never_tried"]["value"] > 0.5  # it hardly explores
    # the replication's reading: no pair known at step 0, no flag
    cfg = ExperimentConfig(experiment=2, n_runs=2, n_steps=60, wrong_prior="thresholds")
    res = run_one(cfg, MDP, "R-MAX", 0)
    assert (np.asarray(res["known_at_start"]) == 0).all()
    assert "known_at_step_0" not in {f["flag"] for f in evidence_flags(res, "R-MAX", "fails", "model_error", 0.25)}
    # epsilon-greedy's acting policy: epsilon = 0.3 alone costs more than tol
    res = run_one(ExperimentConfig(experiment=1, n_runs=2, n_steps=30), MDP, "epsilon-greedy", 0)
    floor = random_action_floor(MDP, 0.3)
    assert res["random_action_floor"] == pytest.approx(floor)
    fl = {f["flag"]: f for f in evidence_flags(res, "epsilon-greedy", "fails", "agent_error", 0.25)}
    assert fl["random_action_floor"]["decides"] and floor > 0.25
    assert "random_action_floor" not in {
        f["flag"] for f in evidence_flags(res, "epsilon-greedy", "fails", "model_error", 0.25)
    }
    # bare curves carry no flags
    assert evidence_flags({"model_error": np.zeros((2, 3))}, "R-MAX", "fails", "model_error", 0.25) == []


@pytest.mark.full
def test_explicit_change_set_draws_from_it():
    cfg = ExperimentConfig(experiment=3, n_runs=6, n_steps=20, change_at=10, change_states=(14, 19))
    res = run_one(cfg, MDP, "R-MAX", 1)
    assert all(len(st) == 1 and st[0] in (14, 19) for st in res["changed_states"])
    with pytest.raises(ValueError, match="change_states"):
        run_one(ExperimentConfig(experiment=3, n_runs=1, n_steps=20, change_states=(30,)), MDP, "R-MAX", 1)
    with pytest.raises(ValueError, match="change_states"):
        ExperimentConfig(change_states=())


def test_negative_floor_keeps_a_small_bonus():
    """The same data under clip and floor: where clip gives a defined zeta of 0 (a negative zeta_hat
    plus margin), floor gives NEGATIVE_FLOOR, and zeta-EB's bonus there is beta / (1 + 1/sqrt(0.001));
    elsewhere the two agree."""
    agents = {neg: LockstepAgent(25, 5, ZetaEB(beta=3.0, k=2, negative=neg), seeds=[0]) for neg in ("clip", "floor")}
    assert LockstepAgent(25, 5, ZetaEB(), seeds=[0]).strategy.negative == "floor"  # the default
    rng = np.random.default_rng(0)
    s = np.zeros(1, dtype=np.intp)
    for _ in range(400):
        a = rng.integers(5, size=1)
        s2 = np.asarray([rng.integers(25)], dtype=np.intp)
        for ag in agents.values():
            ag.observe(s, a, s2, 0.0)
        s = s2
    zc, zf = (agents[k].strategy.zeta_values() for k in ("clip", "floor"))
    neg = zc == 0.0
    assert neg.any() and np.all(zf[neg] == NEGATIVE_FLOOR)
    assert np.array_equal(zc[~neg], zf[~neg])
    bonus = agents["floor"].strategy.bonus(agents["floor"])
    assert np.allclose(bonus[neg], 3.0 / (1.0 + 1.0 / np.sqrt(NEGATIVE_FLOOR)))
    assert np.all(agents["clip"].strategy.bonus(agents["clip"])[neg] == 0.0)


def test_compare_published_marks_numbers_inside_our_interval():
    steps = np.arange(0, 3001, 50)
    err = np.tile(np.where(steps == 900, 1.4, 0.16), (4, 1)) + np.linspace(-0.01, 0.01, 4)[:, None]
    res = {"R-MAX": {"steps": steps, "model_error": err}}
    rows = compare_published(res, ExperimentConfig(n_steps=3000, record_every=50))
    by = {r["measure"]: r for r in rows}
    assert set(by) == set(REPLICATION_PUBLISHED) and all(r["agent"] == "R-MAX" for r in rows)
    assert by["last 500 steps"]["inside"] and by["last 500 steps"]["mean"] == pytest.approx(0.16)
    assert not by["step 900"]["inside"]  # 2.13 lies above our [1.39, 1.41]
    assert by["step 900"]["source"] == "reproduced" and by["step 900"]["stored_file_value"] == 1.37


def test_report_table_shows_the_two_sample_interval_and_the_stored_figure_s_number():
    from verify.cli.experiments import _published_lines

    steps = np.arange(0, 3001, 50)
    rng = np.random.default_rng(2)
    res = {a: {"steps": steps, "model_error": rng.gamma(2.0, 0.2, (20, steps.size))} for a in ("R-MAX", "BEB")}
    rows = compare_published(res, ExperimentConfig(n_steps=3000, record_every=50))
    text = "\n".join(_published_lines(rows))
    r900 = next(line for line in text.splitlines() if line.startswith("| R-MAX | step 900 |"))
    d = next(r for r in rows if r["agent"] == "R-MAX" and r["measure"] == "step 900")["difference_ci"]
    assert f"[{d[0]:.2f}, {d[1]:.2f}]" in r900 and "2.13 (reproduced; stored figure 1.37)" in r900
    b900 = next(line for line in text.splitlines() if line.startswith("| BEB | step 900 |"))
    assert "0.61 (reproduced; stored figure 0.54)" in b900 and "published standard error not known" not in b900


@pytest.mark.parametrize("argv, match", [(("--wrong-prior", "every", "--prior-support", "support"), "contradicts")])
def test_cli_wrong_prior_conflict(argv, match, tmp_path):
    with pytest.raises(ValueError, match=match):
        run(parse("--experiment", "2", "--runs", "1", "--steps", "5", "--out", str(tmp_path / "o"), *argv))


@pytest.mark.full
def test_cli_preset_replication(tmp_path, capsys):
    out = tmp_path / "rep"
    argv = ("--experiment", "1", "--runs", "2", "--steps", "1000", "--instance", str(REPLICATION), "--out", str(out))
    run(parse("--preset", "replication", "--all-plots", *argv))
    printed = capsys.readouterr().out
    assert "published replication numbers inside our 95 % interval:" in printed
    assert "consistent with the published mean and its standard error (Welch 95 %): " in printed
    data = json.loads((out / "results.json").read_text())
    meta = data["meta"]
    assert meta["preset"] == "replication" and meta["wrong_prior"] == "thresholds" and meta["record_every"] == 50
    cfg = data["experiments"]["1"]["config"]
    assert cfg["change_states"] == list(REPLICATION_PRESET["config"]["change_states"])
    assert cfg["final_window_fraction"] == pytest.approx(1 / 6)
    assert meta["agent_params"]["zeta-EB"]["negative"] == "floor"
    assert all(p["unvisited_model"] == "uniform" for p in meta["agent_params"].values())
    rows = data["published_replication"]
    assert len(rows) == 10 and {r["measure"] for r in rows} == set(REPLICATION_PUBLISHED)
    md = (out / "report.md").read_text()
    assert "## The published replication's numbers beside ours" in md
    assert md.count("| last 500 steps |") == 5 and md.count("| step 900 |") == 5
    assert (out / "final_errors.png").stat().st_size > 0
    # explicit options win over the preset
    out2 = tmp_path / "rep2"
    run(parse("--preset", "replication", "--record-every", "25", "--wrong-prior", "support", *argv[:-1], str(out2)))
    meta2 = json.loads((out2 / "results.json").read_text())["meta"]
    assert meta2["record_every"] == 25 and meta2["wrong_prior"] == "support"


def test_replication_instance_loads():
    assert load_instance(REPLICATION).n_states == 25
