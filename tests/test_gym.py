import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from zeta_theory.rl.agents import RMax, ZetaRMax
from zeta_theory.rl.gym_adapter import mdp_from_gym, run_gym


def bellman_oracle(P, S, A, gamma, iters=3000):
    """Value iteration directly on the gym model dict (terminal transitions end the episode)."""
    V = np.zeros(S)
    for _ in range(iters):
        Q = np.zeros((S, A))
        for s in range(S):
            for a in range(A):
                Q[s, a] = sum(p * (r + (0.0 if d else gamma * V[s2])) for p, s2, r, d in P[s][a])
        V = Q.max(1)
    return V


def test_frozenlake_model_matches_gym_dynamics():
    env = gym.make("FrozenLake-v1")
    m = mdp_from_gym(env)
    assert (m.n_states, m.n_actions) == (16, 4)
    assert np.allclose(m.T.sum(-1), 1)
    assert m.meta["isd"][0] == 1.0 and 15 in m.meta["terminal"]
    V = m.solve(0.95).V
    oracle = bellman_oracle(env.unwrapped.P, 16, 4, 0.95, iters=600)
    nonterminal = [s for s in range(16) if s not in m.meta["terminal"]]
    assert np.allclose(V[nonterminal], oracle[nonterminal], atol=1e-6)


def test_frozenlake_deterministic_map():
    m = mdp_from_gym("FrozenLake-v1", is_slippery=False)
    # shortest path is 6 steps; reward 1 on the last one
    assert m.solve(0.9).V[0] == pytest.approx(0.9**5)


def test_run_gym_frozenlake_learns_and_is_deterministic():
    kw = dict(n_runs=2, n_steps=600, seed=3, gamma=0.95, record_every=100)
    a = run_gym("FrozenLake-v1", lambda: RMax(m=5), **kw)
    b = run_gym("FrozenLake-v1", lambda: RMax(m=5), **kw)
    assert np.array_equal(a["model_error"], b["model_error"])
    assert a["model_error"].shape == (2, 7)
    assert np.all(a["model_error"] >= -1e-9)
    assert a["model_error"][:, -1].mean() < a["model_error"][:, 0].mean()


def test_run_gym_zeta_agent_runs():
    res = run_gym("FrozenLake-v1", lambda: ZetaRMax(m=0.5, k=3), n_runs=1, n_steps=200, seed=1, record_every=50)
    assert np.isfinite(res["model_error"]).all()


def test_not_a_discrete_model_env():
    with pytest.raises(ValueError, match="Discrete"):
        mdp_from_gym("CartPole-v1")


def test_terminal_states_are_absorbing_for_the_agents():
    """Without being told which states end episodes, optimistic agents are drawn into the holes
    forever (a state left by reset is never tried); told, they learn the deterministic lake."""
    from zeta_theory.rl.agents import BEB, ZetaEB

    for make in (lambda: RMax(m=1), lambda: BEB(beta=1.0), lambda: ZetaEB(k=3)):
        res = run_gym(
            "FrozenLake-v1", make, n_runs=1, n_steps=3000, seed=0, record_every=1000, make_kwargs={"is_slippery": False}
        )
        assert sum(res["returns"][0]) > 100
        assert res["model_error"][0, -1] == pytest.approx(0.0, abs=1e-12)


def test_other_runs_keep_the_env_options():
    env = gym.make("FrozenLake-v1", is_slippery=False)
    res = run_gym(env, lambda: RMax(m=1), n_runs=2, n_steps=2000, seed=0, record_every=1000)
    # both runs live in the deterministic lake: both learn it exactly
    assert np.allclose(res["model_error"][:, -1], 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="make_kwargs"):
        run_gym(env, lambda: RMax(m=1), n_runs=2, n_steps=10, make_kwargs={"is_slippery": True})
