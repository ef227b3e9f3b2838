import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from zeta_theory.rl.mdp import policy_evaluation, random_mdp
from zeta_theory.rl.planning import backward_induction, bellman_q, policy_iteration, value_iteration


def batch(n, S, A, seed, **kw):
    rng = np.random.default_rng(seed)
    ms = [random_mdp(S, A, rng=rng, **kw) for _ in range(n)]
    return np.stack([m.T for m in ms]), np.stack([m.r for m in ms])


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(1, 5),
    S=st.integers(1, 7),
    A=st.integers(1, 4),
    gamma=st.floats(0.1, 0.97),
    seed=st.integers(0, 2**31),
)
def test_batched_vi_equals_per_mdp_vi(n, S, A, gamma, seed):
    T, r = batch(n, S, A, seed, concentration=0.5)
    res = value_iteration(T, r, gamma, tol=1e-10)
    for i in range(n):
        one = value_iteration(T[i], r[i], gamma, tol=1e-10)
        assert np.allclose(res.V[i], one.V, atol=1e-7)
    assert res.converged and np.all(res.residual < 1e-10)


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(1, 4),
    S=st.integers(1, 7),
    A=st.integers(1, 4),
    gamma=st.floats(0.1, 0.97),
    seed=st.integers(0, 2**31),
)
def test_policy_iteration_is_optimal_and_matches_vi(n, S, A, gamma, seed):
    T, r = batch(n, S, A, seed)
    pi = policy_iteration(T, r, gamma)
    vi = value_iteration(T, r, gamma, tol=1e-11)
    assert np.allclose(pi.V, vi.V, atol=1e-6)
    # the returned V is the exact value of the returned policy and satisfies Bellman optimality
    assert np.allclose(pi.V, policy_evaluation(T, r, pi.policy, gamma))
    assert np.all(bellman_q(T, r, pi.V, gamma).max(-1) <= pi.V + 1e-9)


def test_warm_start_reduces_work_and_keeps_answer():
    T, r = batch(6, 12, 4, 3)
    cold = value_iteration(T, r, 0.95, tol=1e-9)
    warm = value_iteration(T, r, 0.95, V0=cold.V + 1e-3, tol=1e-9)
    assert warm.n_iter < cold.n_iter
    assert np.allclose(warm.V, cold.V, atol=1e-6)
    pi_cold = policy_iteration(T, r, 0.95)
    pi_warm = policy_iteration(T, r, 0.95, policy0=pi_cold.policy)
    assert pi_warm.n_iter == 1 and np.array_equal(pi_warm.policy, pi_cold.policy)


def test_residual_reported_and_bound():
    T, r = batch(3, 6, 3, 9)
    res = value_iteration(T, r, 0.9, tol=1e-3)
    exact = policy_iteration(T, r, 0.9).V
    assert res.residual.shape == (3,)
    assert np.all(np.abs(res.V - exact).max(-1) <= res.residual / 0.1 + 1e-9)


def test_max_iter_not_converged():
    T, r = batch(2, 6, 3, 2)
    res = value_iteration(T, r, 0.99, tol=1e-12, max_iter=3)
    assert not res.converged and res.n_iter == 3


def test_substochastic_rows_pin_q():
    T, r = batch(1, 4, 2, 0)
    T = T.copy()
    r = r.copy()
    T[0, 1, 0] = 0.0
    r[0, 1, 0] = 7.0
    res = policy_iteration(T, r, 0.9)
    assert res.Q[0, 1, 0] == pytest.approx(7.0)


def test_backward_induction_against_enumeration():
    T, r = batch(2, 3, 2, 4)
    H = 3
    V, pol = backward_induction(T, r, H)
    assert V.shape == (H + 1, 2, 3) and pol.shape == (H, 2, 3)
    # brute force over all deterministic non-stationary policies for H steps from every state
    import itertools

    for b in range(2):
        best = np.full(3, -np.inf)
        for seq in itertools.product(range(2**3), repeat=H):
            v = np.zeros(3)
            for t in reversed(range(H)):
                a = np.array([(seq[t] >> s) & 1 for s in range(3)])
                v = r[b, np.arange(3), a] + T[b, np.arange(3), a] @ v
            best = np.maximum(best, v)
        assert np.allclose(V[0, b], best)


def test_bad_gamma():
    T, r = batch(1, 2, 2, 0)
    for g in (0.0, 1.0, -0.5, 1.5):
        with pytest.raises(ValueError, match="gamma="):
            value_iteration(T, r, g)
        with pytest.raises(ValueError, match="gamma="):
            policy_iteration(T, r, g)


@pytest.mark.parametrize(
    "policy0, match", [([-1, 0, 0], "0..1"), ([2, 0, 0], "0..1"), ([0.5, 0, 0], "integer"), ([0, 0], "broadcast")]
)
def test_bad_warm_start_policy(policy0, match):
    T, r = batch(1, 3, 2, 0)
    with pytest.raises(ValueError, match=match):
        policy_iteration(T[0], r[0], 0.9, policy0=np.asarray(policy0))
