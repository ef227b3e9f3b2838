import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from zeta_theory.rl.mdp import (
    FiniteMDP,
    check_transitions,
    expected_rewards,
    iterative_policy_evaluation,
    policy_evaluation,
    random_mdp,
)


def small_mdp():
    T = np.zeros((2, 2, 2))
    T[0, 0] = [1, 0]
    T[0, 1] = [0, 1]
    T[1, :] = [0, 1]
    return FiniteMDP(T, np.array([0.0, 1.0]), 0)


def test_arrival_reward_value_closed_form():
    m = small_mdp()
    V = m.evaluate(np.array([1, 0]), 0.9)
    # from 1: reward 1 on arrival forever -> 1/(1-0.9) = 10; from 0: go to 1 -> 1 + 0.9*10
    assert pytest.approx([10.0, 10.0]) == V


def test_state_action_rewards():
    m = small_mdp()
    m2 = FiniteMDP(m.T, np.array([[0.0, 2.0], [1.0, 1.0]]), 0)
    assert m2.r.shape == (2, 2)
    assert m2.evaluate(np.array([1, 0]), 0.5)[1] == pytest.approx(2.0)


@settings(max_examples=30, deadline=None)
@given(
    S=st.integers(1, 6),
    A=st.integers(1, 4),
    gamma=st.floats(0.05, 0.95),
    seed=st.integers(0, 2**31),
    sparse=st.booleans(),
)
def test_linear_solve_equals_iterative(S, A, gamma, seed, sparse):
    rng = np.random.default_rng(seed)
    m = random_mdp(S, A, n_successors=max(1, S // 2) if sparse else None, rng=rng)
    pol = rng.integers(A, size=S)
    assert np.allclose(m.evaluate(pol, gamma), iterative_policy_evaluation(m.T, m.r, pol, gamma), atol=1e-8)
    # stochastic policies too
    P = rng.dirichlet(np.ones(A), size=S)
    assert np.allclose(
        policy_evaluation(m.T, m.r, P, gamma), iterative_policy_evaluation(m.T, m.r, P, gamma), atol=1e-8
    )


def test_batched_evaluation_matches_single():
    rng = np.random.default_rng(1)
    mdps = [random_mdp(5, 3, rng=rng) for _ in range(4)]
    T = np.stack([m.T for m in mdps])
    r = np.stack([m.r for m in mdps])
    pol = rng.integers(3, size=(4, 5))
    Vb = policy_evaluation(T, r, pol, 0.9)
    for i, m in enumerate(mdps):
        assert np.allclose(Vb[i], m.evaluate(pol[i], 0.9))


def test_random_mdp_sparsity_and_determinism():
    a = random_mdp(10, 3, n_successors=3, rng=5)
    b = random_mdp(10, 3, n_successors=3, rng=5)
    assert np.array_equal(a.T, b.T) and np.array_equal(a.R, b.R)
    assert ((a.T > 0).sum(-1) <= 3).all()
    assert np.allclose(a.T.sum(-1), 1)


def test_expected_rewards_arrival():
    m = small_mdp()
    assert np.allclose(expected_rewards(m.T, m.R), [[0, 1], [1, 1]])


@pytest.mark.parametrize(
    "T, match",
    [
        (np.full((2, 2, 2), 0.6), "T=.*rows summing to 1"),
        (np.array([[[1.5, -0.5]], [[0.5, 0.5]]]), "T=.*non-negative"),
        (np.full((2, 2, 3), 1 / 3), "T=.*shape"),
        (np.full((2, 2), 0.5), "T=.*shape"),
        (np.array([[[np.nan, 1.0]], [[0.5, 0.5]]]), "T=.*finite"),
    ],
)
def test_bad_transitions(T, match):
    with pytest.raises(ValueError, match=match):
        FiniteMDP(T, np.zeros(T.shape[0] if T.ndim else 1), 0)


def test_bad_rewards_and_start():
    m = small_mdp()
    with pytest.raises(ValueError, match="R=.*shape"):
        FiniteMDP(m.T, np.zeros(3), 0)
    with pytest.raises(ValueError, match="start=5"):
        FiniteMDP(m.T, m.R, 5)
    with pytest.raises(ValueError, match="gamma="):
        m.evaluate(np.array([0, 0]), 1.0)
    with pytest.raises(ValueError, match="gamma="):
        m.evaluate(np.array([0, 0]), 0.0)


def test_check_transitions_substochastic():
    T = np.full((2, 1, 2), 0.25)
    assert check_transitions(T, substochastic=True).shape == (2, 1, 2)
    with pytest.raises(ValueError):
        check_transitions(T)


def test_arrays_are_frozen():
    m = small_mdp()
    with pytest.raises(ValueError):
        m.T[0, 0, 0] = 0.5


def test_sample_successors_inverts_the_cdf_for_one_or_per_run_mdps():
    from zeta_theory.rl.mdp import sample_successors, transition_cdf

    m = random_mdp(6, 3, rng=0)
    rng = np.random.default_rng(1)
    s, a, u = rng.integers(6, size=50), rng.integers(3, size=50), rng.random(50)
    want = [min(int((np.cumsum(m.T[si, ai]) < ui).sum()), 5) for si, ai, ui in zip(s, a, u)]
    assert m.sample_next(s, a, u).tolist() == want
    assert sample_successors(transition_cdf(m.T), s, a, u).tolist() == want
    per_run = transition_cdf(np.broadcast_to(m.T, (50, 6, 3, 6)))
    assert sample_successors(per_run, s, a, u).tolist() == want
