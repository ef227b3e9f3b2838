import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from zeta_theory.rl.agents import BEB, EpsilonGreedy, LockstepAgent, RMax, ZetaEB, ZetaRMax
from zeta_theory.rl.experiments import run_agent
from zeta_theory.rl.gridworld import make_gridworld
from zeta_theory.rl.mdp import random_mdp

MDP = make_gridworld()


def strategies():
    return {
        "eps": lambda: EpsilonGreedy(epsilon=0.2),
        "rmax": lambda: RMax(m=3),
        "beb": lambda: BEB(beta=2.0, prior=0.5 * MDP.T),
        "zrmax": lambda: ZetaRMax(m=1.0, alpha=0.3, k=3),
        "zeb": lambda: ZetaEB(beta=2.0, alpha=0.1, k=3),
    }


def simulate(strategy_factory, seeds, n_steps=120, **kw):
    seeds = [np.random.SeedSequence(s).spawn(2) for s in seeds]
    agent = LockstepAgent(25, 5, strategy_factory(), gamma=0.95, seeds=[s[1] for s in seeds], **kw)
    return run_agent(MDP, agent, [s[0] for s in seeds], n_steps=n_steps, reset_every=30, record_every=10), agent


@pytest.mark.full
@pytest.mark.parametrize("name", list(strategies()))
def test_lockstep_equals_one_at_a_time(name):
    f = strategies()[name]
    seeds = [3, 8, 21]
    together, ag = simulate(f, seeds)
    for i, s in enumerate(seeds):
        alone, ag1 = simulate(f, [s])
        assert np.array_equal(together["model_error"][i], alone["model_error"][0])
        assert np.array_equal(together["agent_error"][i], alone["agent_error"][0])
        assert np.array_equal(ag.counts[i], ag1.counts[0])


@pytest.mark.full
@pytest.mark.parametrize("name", list(strategies()))
def test_same_seed_twice_is_identical(name):
    a, _ = simulate(strategies()[name], [5, 6])
    b, _ = simulate(strategies()[name], [5, 6])
    assert np.array_equal(a["model_error"], b["model_error"]) and np.array_equal(a["agent_error"], b["agent_error"])
    c, _ = simulate(strategies()[name], [7, 6])
    assert not (
        np.array_equal(a["model_error"][0], c["model_error"][0])
        and np.array_equal(a["agent_error"][0], c["agent_error"][0])
    )


@pytest.mark.full
def test_counts_and_model_mean_are_consistent():
    _, ag = simulate(lambda: RMax(m=2), [1, 2], n_steps=200)
    assert ag.counts.sum() == 2 * 200
    assert np.array_equal(ag.counts.sum(-1), ag.n)
    visited = ag.n > 0
    assert np.allclose(ag.T_hat[visited], ag.counts[visited] / ag.n[visited][:, None])
    # every observed transition is possible in the true MDP
    assert not (ag.counts[:, MDP.T == 0] > 0).any()


@pytest.mark.full
def test_rmax_unknown_pairs_pinned_optimistic():
    _, ag = simulate(lambda: RMax(m=5), [4], n_steps=60, optimism="absorbing")
    T, r = ag.planning_model()
    unk = ag.n < 5
    assert np.all(r[unk] == pytest.approx(1.0 / 0.05)) and np.all(T[unk] == 0)
    assert np.all(r[~unk] <= 1.0 + 1e-12)


@pytest.mark.full
def test_rmax_default_is_eq2_reward_replacement():
    """optimism="reward" (default): a tried unknown pair keeps its learned row and gets reward r_max;
    a never-tried one is pinned at r_max / (1 - gamma); never_tried="model" plans it on the
    default (stay-put) row with reward r_max instead."""
    _, ag = simulate(lambda: RMax(m=5), [4], n_steps=60)
    assert ag.optimism == "reward" and ag.never_tried == "optimistic"
    T, r = ag.planning_model()
    tried_unk = (ag.n > 0) & (ag.n < 5)
    untried = ag.n == 0
    assert tried_unk.any() and untried.any()
    assert np.all(r[tried_unk] == 1.0) and np.allclose(T[tried_unk], ag.T_hat[tried_unk])
    assert np.all(r[untried] == pytest.approx(1.0 / 0.05)) and np.all(T[untried] == 0)
    _, ag2 = simulate(lambda: RMax(m=5), [4], n_steps=60, never_tried="model")
    T2, r2 = ag2.planning_model()
    assert np.all(r2[untried] == 1.0) and np.allclose(T2[untried], ag2.T_hat[untried])


@pytest.mark.full
def test_never_tried_pairs_of_bonus_agents_get_the_largest_bonus_forever():
    """zeta-EB and BEB (never_tried="optimistic"): a never-tried pair is worth (r_max + beta) / (1 - gamma),
    more than any tried pair can be planned at; with "model" it is at most what staying put earns."""
    for strat in (lambda: ZetaEB(beta=3.0, k=3), lambda: BEB(beta=3.0, prior=2.0 * MDP.T)):
        _, ag = simulate(strat, [5], n_steps=40)
        untried = ag.n == 0
        assert untried.any()
        assert np.allclose(ag.V.max(axis=-1), 4.0 / 0.05)
        T, r = ag.planning_model()
        assert np.all(r[untried] == pytest.approx(4.0 / 0.05)) and np.all(T[untried] == 0)
        _, ag2 = simulate(strat, [5], n_steps=40, never_tried="model")
        assert ag2.V.max() < 4.0 / 0.05 - 1.0


@pytest.mark.full
def test_beb_bonus_and_prior():
    s = BEB(beta=4.0, prior=2.0 * MDP.T)
    _, ag = simulate(lambda: s, [9], n_steps=50)
    assert np.allclose(s.bonus(ag), 4.0 / (1.0 + ag.n + 2.0))
    vis = ag.n[0] > 0
    expect = (ag.counts[0] + 2.0 * MDP.T) / (ag.n[0] + 2.0)[..., None]
    assert np.allclose(ag.T_hat[0][vis], expect[vis])
    s2 = BEB(beta=4.0, prior=2.0 * MDP.T, bonus_count="visits")
    _, ag2 = simulate(lambda: s2, [9], n_steps=50)
    assert np.allclose(s2.bonus(ag2), 4.0 / (1.0 + ag2.n))


def loo_oracle(seq, S, prior):
    """Definition-literal CV: refit without each sample, score it."""
    seq = list(seq)
    losses = []
    for i in range(len(seq)):
        rest = seq[:i] + seq[i + 1 :]
        c = np.bincount(rest, minlength=S).astype(float)
        p = (c[seq[i]] + prior) / (len(rest) + S * prior)
        losses.append(-np.log(p))
    losses = np.array(losses)
    return losses.mean(), ((losses - losses.mean()) ** 2).mean()


def test_agent_zeta_matches_definition():
    """The zeta the agents act on is eq. 8 of each pair's successor sequence, by literal refits."""
    rng = np.random.default_rng(0)
    R, S, A, k, prior, alpha = 3, 4, 2, 3, 0.1, 0.5
    strategy = ZetaRMax(m=1.0, alpha=alpha, k=k, learner_prior=prior, negative="abs", before_k="known")
    agent = LockstepAgent(S, A, strategy, seeds=list(range(R)))
    seqs = {}
    for _ in range(300):
        s, a, sn = rng.integers(S, size=R), rng.integers(A, size=R), rng.integers(S, size=R)
        strategy.observe(agent, s, a, sn)
        for r in range(R):
            seqs.setdefault((r, s[r], a[r]), []).append(sn[r])
    z = strategy.zeta_values()
    for (r, s, a), seq in seqs.items():
        if len(seq) > k:
            cv_h, _ = loo_oracle(seq[:-k], S, prior)
            cv_f, nu_f = loo_oracle(seq, S, prior)
            assert z[r, s, a] == pytest.approx(abs(cv_h - cv_f) + alpha * np.sqrt(nu_f), rel=1e-9, abs=1e-12)
        else:
            assert z[r, s, a] == 0.0  # before_k="known"


@pytest.mark.full
def test_zeta_options():
    s = ZetaEB(beta=2.0, alpha=0.0, k=2, negative="abs")
    _, ag = simulate(lambda: s, [1], n_steps=200)
    z = s.zeta_values()
    undefined = ag.n <= 2
    assert np.all(np.isinf(z[undefined]))
    assert np.all(z[~undefined] >= 0)
    b = s.bonus(ag)
    assert np.allclose(b[undefined], 2.0)
    assert np.allclose(b[~undefined], 2.0 * np.sqrt(z[~undefined]) / (1 + np.sqrt(z[~undefined])))
    s2 = ZetaRMax(m=0.5, k=2, before_k="known")
    _, ag2 = simulate(lambda: s2, [1], n_steps=50)
    assert not s2.unknown(ag2)[ag2.n <= 2].any()


@pytest.mark.full
def test_vi_planner_and_replan_schedule_run():
    r1, _ = simulate(lambda: RMax(m=3), [1], planner="vi", n_steps=60)
    r2, ag = simulate(lambda: RMax(m=3), [1], replan_every=5, n_steps=60)
    assert np.isfinite(r1["model_error"]).all() and np.isfinite(r2["model_error"]).all()
    assert ag.n_plans == 1 + 60 // 5


@pytest.mark.full
def test_errors_nonnegative_and_start_value():
    res, _ = simulate(lambda: EpsilonGreedy(epsilon=0.1), [0, 1], n_steps=40)
    assert np.all(res["model_error"] >= -1e-9) and np.all(res["agent_error"] >= -1e-9)
    assert res["v_star"][0, 0] == pytest.approx(MDP.solve(0.95).V[0])


@pytest.mark.full
def test_random_mdp_runs():
    m = random_mdp(6, 3, rng=1)
    seeds = np.random.SeedSequence(0).spawn(4)
    ag = LockstepAgent(6, 3, ZetaRMax(m=1.0, k=2), seeds=seeds[:2])
    res = run_agent(m, ag, seeds[2:], n_steps=50)
    assert res["model_error"].shape == (2, 6)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: BEB(beta=-1.0), "beta="),
        (lambda: ZetaEB(beta=-0.1), "beta="),
        (lambda: RMax(m=0.5), "m="),
        (lambda: ZetaRMax(k=0), "k="),
        (lambda: ZetaEB(alpha=-1.0), "alpha="),
        (lambda: ZetaRMax(alpha=-0.5), "alpha="),
        (lambda: EpsilonGreedy(epsilon=1.5), "epsilon="),
        (lambda: EpsilonGreedy(epsilon=-0.1), "epsilon="),
        (lambda: ZetaRMax(negative="zero"), "negative="),
        (lambda: LockstepAgent(25, 5, RMax(m=2), gamma=1.0), "gamma="),
        (lambda: LockstepAgent(25, 5, RMax(m=2), gamma=0.0), "gamma="),
        (lambda: LockstepAgent(25, 5, RMax(m=2), planner="x"), "planner="),
    ],
)
def test_bad_parameters(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_bad_per_pair_threshold():
    with pytest.raises(ValueError, match="m="):
        LockstepAgent(2, 2, RMax(m=np.array([[1.0, 0.0], [2.0, 2.0]])))


@pytest.mark.full
def test_plan_is_optimal_for_planning_model():
    from zeta_theory.rl.planning import value_iteration

    _, ag = simulate(strategies()["zeb"], [1, 2], n_steps=80)
    T, r = ag.planning_model()
    vi = value_iteration(T, r, 0.95, tol=1e-12)
    assert np.allclose(ag.V, vi.V, atol=1e-8)


STRATS = {
    "eps": lambda S, A: EpsilonGreedy(epsilon=0.3),
    "rmax": lambda S, A: RMax(m=2),
    "beb": lambda S, A: BEB(beta=1.0, prior=np.full((S, A, S), 0.2)),
    "zrmax": lambda S, A: ZetaRMax(m=0.5, alpha=0.2, k=2),
    "zeb": lambda S, A: ZetaEB(beta=1.0, alpha=0.1, k=2),
}


@pytest.mark.full
@settings(max_examples=15, deadline=None)
@given(
    S=st.integers(2, 6),
    A=st.integers(1, 3),
    n_runs=st.integers(2, 4),
    seed=st.integers(0, 2**20),
    name=st.sampled_from(sorted(STRATS)),
)
def test_lockstep_equals_single_runs_on_random_mdps(S, A, n_runs, seed, name):
    mdp = random_mdp(S, A, concentration=0.7, rng=seed)
    seeds = [np.random.SeedSequence(seed, spawn_key=(i,)).spawn(2) for i in range(n_runs)]

    def go(idx):
        ag = LockstepAgent(S, A, STRATS[name](S, A), gamma=0.9, seeds=[seeds[i][1] for i in idx])
        return run_agent(mdp, ag, [seeds[i][0] for i in idx], n_steps=40, reset_every=7, record_every=5, gamma=0.9)

    together = go(list(range(n_runs)))
    for i in range(n_runs):
        alone = go([i])
        assert np.array_equal(together["model_error"][i], alone["model_error"][0])
        assert np.array_equal(together["agent_error"][i], alone["agent_error"][0])


@pytest.mark.parametrize(
    "bad, match",
    [
        ({"s": [-1, 0]}, "must lie in"),
        ({"s_next": [0, 25]}, "must lie in"),
        ({"a": [0, 5]}, "must lie in"),
        ({"a": [0.0, 1.0]}, "integer indices"),
        ({"s": [0]}, r"shape \(n_runs,\) = \(2,\)"),
    ],
)
def test_observe_rejects_bad_indices_and_changes_nothing(bad, match):
    ag = LockstepAgent(25, 5, RMax(m=3), gamma=0.95, seeds=[0, 1])
    args = {"s": [0, 1], "a": [0, 1], "s_next": [1, 2], **bad}
    before = ag.counts.copy()
    with pytest.raises(ValueError, match=match):
        ag.observe(np.asarray(args["s"]), np.asarray(args["a"]), np.asarray(args["s_next"]), np.zeros(2))
    assert np.array_equal(ag.counts, before)


@pytest.mark.full
def test_negative_rules_against_the_tracker():
    """ "clip": max(zeta, 0) with zeta = zeta_hat + alpha sqrt(nu); "abs": Lemma 3's |zeta_hat| + alpha sqrt(nu)."""
    for negative in ("clip", "abs"):
        s = ZetaRMax(m=1.0, alpha=0.5, k=3, negative=negative)
        _, _ag = simulate(lambda s=s: s, [4], n_steps=300)
        prog = s._prog
        defined = np.asarray(prog.n) > 3
        zh, nu = np.asarray(prog.zeta_hat)[defined], np.asarray(prog.nu)[defined]
        want = np.maximum(zh + 0.5 * np.sqrt(nu), 0.0) if negative == "clip" else np.abs(zh) + 0.5 * np.sqrt(nu)
        assert defined.sum() > 10 and (zh < 0).any()
        assert np.allclose(s.zeta_values()[defined], want)


@settings(max_examples=20, deadline=None)
@given(
    S=st.integers(2, 6),
    A=st.integers(1, 3),
    n_runs=st.integers(1, 3),
    seed=st.integers(0, 2**20),
    kind=st.sampled_from(["arrival", "state_action"]),
    prior=st.booleans(),
)
def test_cached_model_rewards_equal_a_full_recomputation(S, A, n_runs, seed, kind, prior):
    """The agent keeps r_hat = T_hat R_hat up to date row by row; rewards here are random on every
    visit, so R_hat keeps changing and whole runs must be recomputed too."""
    rng = np.random.default_rng(seed)
    strat = BEB(beta=0.5, prior=np.full((S, A, S), 0.3)) if prior else RMax(m=2)
    ag = LockstepAgent(S, A, strat, gamma=0.9, seeds=list(range(n_runs)), reward_kind=kind)
    for _ in range(30):
        s, a, s2 = (rng.integers(0, n, n_runs) for n in (S, A, S))
        ag.observe(s, a, s2, rng.choice([0.0, 1.0, -0.5], n_runs))
        want = np.einsum("rsat,rt->rsa", ag.T_hat, ag.R_hat) if kind == "arrival" else ag.R_hat
        assert np.allclose(ag.model_rewards(), want, rtol=1e-12, atol=1e-12)
        assert np.all(ag.last_residual < 1e-9)


def test_observe_terminated_and_bad_input():
    ag = LockstepAgent(4, 2, RMax(m=3), gamma=0.9, seeds=[0, 1])
    ag.observe(np.array([0, 0]), np.array([1, 1]), np.array([3, 2]), 1.0, terminated=np.array([True, False]))
    assert ag.terminal[0, 3] and not ag.terminal[1].any()
    T, r = ag.planning_model()
    assert np.all(T[0, 3] == 0) and np.all(r[0, 3] == 0)  # value pinned at 0, not optimistic
    assert np.all(r[1, 3] == pytest.approx(1 / 0.1))
    before = ag.counts.copy()
    for kw, match in (({"reward": np.zeros(3)}, "reward"), ({"terminated": np.array([1, 0])}, "terminated")):
        args = {"reward": 0.0, **kw}
        with pytest.raises(ValueError, match=match):
            ag.observe(
                np.array([0, 1]), np.array([0, 0]), np.array([1, 1]), args["reward"], terminated=args.get("terminated")
            )
    assert np.array_equal(ag.counts, before)
    # mixed unsigned and signed indices are fine; states for act are checked
    ag.observe(np.array([0, 1], dtype=np.uint64), np.array([0, 0]), np.array([1, 1]), 0.0)
    for bad in ([-1, 0], [0, 4], [0.5, 1.0], [0]):
        with pytest.raises(ValueError, match="states"):
            ag.act(np.asarray(bad))
    with pytest.raises(ValueError, match="prior"):
        RMax(m=2, prior=-np.ones((4, 2, 4)))
