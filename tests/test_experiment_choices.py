"""The choices that move mid-run numbers: tie-breaking of the greedy policies and BEB's model."""

from __future__ import annotations

import numpy as np
import pytest

from zeta_theory.rl.agents import BEB, LockstepAgent, RMax
from zeta_theory.rl.engine import unsupported
from zeta_theory.rl.experiments import REPLICATION_PRESET, ExperimentConfig, run_one
from zeta_theory.rl.gridworld import make_gridworld

MDP = make_gridworld()


@pytest.mark.parametrize("ties", ["keep", "first", "random"])
def test_tie_rules_pick_among_the_maximisers(ties):
    agent = LockstepAgent(2, 3, RMax(m=1), seeds=[0, 1, 2], ties=ties, engine="python")
    T = np.zeros((3, 2, 3, 2))
    T[..., 1] = 1.0
    r = np.zeros((3, 2, 3))
    r[:, :, 1:] = 1.0  # actions 1 and 2 tie, action 0 is worse
    V = np.full((3, 2), 1.0 / (1 - agent.gamma))
    prev = np.full((3, 2), 2, dtype=np.intp)
    if ties == "keep":
        return  # keep is policy iteration's own rule (no re-pick)
    got = agent._break_ties(T, r, V, prev)
    assert set(np.unique(got)) <= {1, 2}
    if ties == "first":
        assert (got == 1).all()


def test_random_ties_draw_both_maximisers():
    agent = LockstepAgent(2, 3, RMax(m=1), seeds=list(range(20)), ties="random", engine="python")
    T = np.zeros((20, 2, 3, 2))
    T[..., 1] = 1.0
    r = np.zeros((20, 2, 3))
    r[:, :, 1:] = 1.0
    got = agent._break_ties(T, r, np.full((20, 2), 20.0), np.zeros((20, 2), dtype=np.intp))
    assert set(np.unique(got)) == {1, 2}


def test_bad_choices_are_refused_by_name():
    with pytest.raises(ValueError, match="ties"):
        LockstepAgent(2, 2, RMax(m=1), ties="last")
    with pytest.raises(ValueError, match="model"):
        BEB(model="median")
    with pytest.raises(ValueError, match="ties"):
        ExperimentConfig(ties="middle")
    with pytest.raises(ValueError, match="beb_model"):
        ExperimentConfig(beb_model="mode")


def test_compiled_engine_says_why_it_does_not_run_other_rules():
    pytest.importorskip("numba")
    a = LockstepAgent(2, 2, RMax(m=1), seeds=[0], ties="first")
    assert "ties='first'" in unsupported(a)
    b = LockstepAgent(2, 2, BEB(beta=1.0, model="sample"), seeds=[0])
    assert "model='sample'" in unsupported(b)
    with pytest.raises(ValueError, match="ties"):
        ExperimentConfig(engine="compiled", ties="random")


def test_sampled_beb_rows_are_distributions_that_differ_from_the_mean():
    prior = np.full((25, 4, 25), 0.5)
    cfg = ExperimentConfig(n_runs=2, n_steps=40, engine="python", beb_model="sample")
    res = run_one(cfg, MDP, "BEB", 0)
    assert res["params"]["model"] == "sample"
    agent = LockstepAgent(25, 4, BEB(beta=1.0, prior=prior, model="sample"), seeds=[0, 1], engine="python")
    s = np.array([0, 0])
    agent.observe(s, np.array([1, 1]), np.array([5, 5]), 0.0)
    row = agent.T_hat[:, 0, 1]
    assert np.allclose(row.sum(axis=-1), 1.0) and (row >= 0).all()
    assert not np.allclose(row[0], row[1])  # two runs, two draws


def test_default_choices_keep_the_default_numbers():
    cfg = ExperimentConfig(n_runs=2, n_steps=60, engine="python")
    base = run_one(cfg, MDP, "R-MAX", 0)
    same = run_one(ExperimentConfig(n_runs=2, n_steps=60, engine="python", ties="keep"), MDP, "R-MAX", 0)
    assert np.array_equal(base["model_error"], same["model_error"])


def test_replication_preset_uses_the_replications_choices():
    assert REPLICATION_PRESET["config"]["ties"] == "random"
    assert REPLICATION_PRESET["config"]["beb_model"] == "sample"
