"""Sample-complexity measurement (zeta_theory.rl.pac): counting against a brute-force loop, lockstep
equals one-at-a-time, determinism, level-off detection, the generator, the phase prediction, bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from zeta_theory.rl import _compiled, pac
from zeta_theory.rl.agents import RunStreams
from zeta_theory.rl.backends import compiled_available
from zeta_theory.rl.experiments import kept_evaluations
from zeta_theory.rl.mdp import iterative_policy_evaluation, policy_evaluation
from zeta_theory.rl.planning import value_iteration


def _tiny_mdp(seed=3, S=4, A=2):
    return pac.pac_mdp(S, A, rng=np.random.default_rng(seed))


def _brute_force(mdp, make_agent, env_seed, horizon, gamma, eps):
    """One run, the definition literally: iterative evaluation of the current policy at every step."""
    agent = make_agent()
    env = RunStreams([env_seed])
    T, r, S = np.asarray(mdp.T), mdp.r, mdp.n_states
    v_star = value_iteration(T, r, gamma, tol=1e-12).V
    s, count, curve = mdp.start, 0, []
    for _t in range(horizon):
        V = iterative_policy_evaluation(T, r, agent.policy[0], gamma, tol=1e-12)
        count += int(V[s] < v_star[s] - eps)
        curve.append(count)
        a = int(agent.act(np.array([s]))[0])
        u = env.next()[0]
        # the same inversion as the measurement: first index whose cdf is >= u
        s_next = int(min((np.cumsum(T[s, a]) < u).sum(), S - 1))
        agent.observe(np.array([s]), np.array([a]), np.array([s_next]), mdp.R[s_next])
        s = s_next
    return count, np.array(curve)


@pytest.mark.full
@pytest.mark.parametrize("name", ["R-MAX", "zeta-R-MAX"])
def test_count_matches_brute_force_loop(name):
    mdp = _tiny_mdp()
    gamma, eps, H = 0.9, 0.3, 300
    params = {"m": 3} if name == "R-MAX" else {"m": 2.0, "k": 2}
    seeds = np.random.SeedSequence(11).spawn(2)
    make = lambda: pac.make_agent(name, mdp.n_states, mdp.n_actions, [seeds[1]], gamma=gamma, params=params)  # noqa: E731
    expect, curve = _brute_force(mdp, make, seeds[0], H, gamma, eps)
    res = pac.measure_sample_complexity(mdp, make(), [seeds[0]], horizon=H, gamma=gamma, eps=eps, n_checkpoints=H)
    assert res.sample_complexity[0] == expect
    assert np.array_equal(res.curve[0], curve[res.steps - 1])
    assert 0 < expect < H  # the tiny case is informative: some but not all steps are counted


@pytest.mark.full
def test_lockstep_runs_equal_runs_alone():
    mdp = _tiny_mdp(5, S=5, A=3)
    ss = np.random.SeedSequence(2).spawn(6)
    env, ag = ss[:3], ss[3:]
    mk = lambda seeds: pac.make_agent("zeta-R-MAX", 5, 3, seeds, params={"k": 3})  # noqa: E731
    together = pac.measure_sample_complexity(mdp, mk(ag), env, horizon=400)
    for i in range(3):
        alone = pac.measure_sample_complexity(mdp, mk([ag[i]]), [env[i]], horizon=400)
        assert alone.sample_complexity[0] == together.sample_complexity[i]
        assert np.array_equal(alone.curve[0], together.curve[i])
        ev_t = [{k: v for k, v in e.items() if k != "run"} for e in together.known_events if e["run"] == i]
        ev_a = [{k: v for k, v in e.items() if k != "run"} for e in alone.known_events]
        assert ev_t == ev_a


@pytest.mark.full
def test_known_events_record_true_model_error():
    mdp = _tiny_mdp(1, S=4, A=2)
    res = pac.measure_sample_complexity(
        mdp, pac.make_agent("R-MAX", 4, 2, [0, 1], params={"m": 5}), [7, 8], horizon=500
    )
    assert res.known_events, "R-MAX with m=5 must mark pairs known in 500 steps"
    for e in res.known_events:
        assert e["n"] == 5  # R-MAX marks a pair known at exactly m visits
        assert 0.0 <= e["l1_error"] <= 2.0
    # each pair is marked known at most once per run by R-MAX
    keys = [(e["run"], e["s"], e["a"]) for e in res.known_events]
    assert len(keys) == len(set(keys))


@pytest.mark.full
def test_run_instance_deterministic_and_common_random_numbers():
    kw = dict(n_runs=2, min_horizon=300, horizon_per_pair=10)
    a = pac.run_instance(5, 2, 0, "R-MAX", seed=4, **kw)
    b = pac.run_instance(5, 2, 0, "R-MAX", seed=4, **kw)
    assert a["sample_complexity"] == b["sample_complexity"] and a["curve"] == b["curve"]
    c = pac.run_instance(5, 2, 0, "R-MAX", seed=5, **kw)
    assert c["mdp_meta"] != a["mdp_meta"] or c["curve"] != a["curve"]
    z = pac.run_instance(5, 2, 0, "zeta-R-MAX", seed=4, **kw)
    assert z["mdp_meta"] == a["mdp_meta"]  # same MDP for both agents
    ms, _, _ = pac.instance_seeds(4, 5, 2, 0, 2)
    m1 = pac.pac_mdp(5, 2, rng=np.random.default_rng(ms))
    m2 = pac.pac_mdp(5, 2, rng=np.random.default_rng(ms))
    assert np.array_equal(m1.T, m2.T) and np.array_equal(m1.R, m2.R)


def test_generator_is_communicating_and_sparse():
    for seed in range(5):
        mdp = pac.pac_mdp(20, 3, rng=np.random.default_rng(seed))
        assert pac.is_communicating(mdp.T)
        assert ((mdp.T > 0).sum(-1) <= pac.MAX_SUCCESSORS).all()
        assert mdp.meta["draws"] >= 1 and mdp.R.min() >= 0 and mdp.R.max() <= 1
    T = np.zeros((3, 1, 3))
    T[0, 0, 1] = T[1, 0, 0] = T[2, 0, 2] = 1.0  # state 2 is absorbing and unreachable
    assert not pac.is_communicating(T)


# ------------------------------------------------------------------------------------- level-off
def test_level_off_on_synthetic_curves():
    steps = np.arange(1, 101) * 10
    linear = np.arange(1, 101)[None, :] * 3  # never stops: 25 % added in the last quarter
    saturating = np.minimum(np.arange(1, 101), 40)[None, :]
    late_blip = saturating.copy()
    late_blip[0, 90:] += 5  # 5 of 45 late: 11 % > 5 %
    zero = np.zeros((1, 100))
    li = pac.late_increase(np.vstack([linear, saturating, late_blip, zero]), steps)
    assert li[0] == pytest.approx(0.25, abs=0.011)
    assert li[1] == 0.0 and li[3] == 0.0
    assert li[2] == pytest.approx(5 / 45)
    lev = pac.levelled_off(np.vstack([linear, saturating, late_blip, zero]), steps)
    assert lev.tolist() == [False, True, False, True]
    assert pac.levelled_off(late_blip, steps, tol=0.2).tolist() == [True]


def test_sqrt_growth_is_not_levelled_but_log_growth_is_close():
    steps = np.arange(1, 1001)
    sqrt_curve = np.floor(10 * np.sqrt(steps))[None, :]
    assert not pac.levelled_off(sqrt_curve, steps)[0]  # sqrt(t) adds 13 % in the last quarter


# ------------------------------------------------------------------------------------- phase
def test_floors_and_varentropy_match_core():
    from zeta_theory import varentropy

    mdp = _tiny_mdp(2, S=6, A=2)
    v = pac.row_varentropies(mdp.T)
    for s in range(6):
        for a in range(2):
            assert v[s, a] == pytest.approx(varentropy(mdp.T[s, a]), abs=1e-12)
    assert np.allclose(pac.zeta_floors(mdp.T, 2.0), 2.0 * np.sqrt(v))
    assert np.allclose(pac.zeta_floors(mdp.T, 2.0, "eq12"), 2.0 * np.sqrt(2 * v))


@pytest.mark.full
def test_m_below_floor_never_known_measured():
    """Threshold m at half the smallest floor: at the end no well-sampled pair (>= 100 visits) is
    known in any run (nu(D) -> varentropy) and the agent keeps exploring; the pairs known at the
    end were marked after a few visits (small-sample nu(D) near 0) and never revisited. m far above
    every floor: every pair known."""
    alpha = 2.5
    ms, _, _ = pac.instance_seeds(0, 6, 2, 0, 3)
    T = pac.pac_mdp(6, 2, rng=np.random.default_rng(ms)).T
    floors = pac.zeta_floors(T, alpha)
    assert floors.min() > 0
    low = pac.phase_point(0.5 * floors.min(), alpha, n_states=6, n_actions=2, n_runs=3, horizon=3000, k=5)
    assert low["predicted_known_share"] == 0.0
    known, visits = np.array(low["known_end"]), np.array(low["visits"])
    assert (visits >= 100).sum() >= 10  # the measurement reaches the asymptotic regime
    assert not known[visits >= 100].any()  # the prediction, measured
    assert (visits[known] < 30).all()  # the exceptions: marked known early, never revisited
    assert low["known_share_end"] < 0.5
    high = pac.phase_point(2.0 * floors.max() + 1.0, alpha, n_states=6, n_actions=2, n_runs=3, horizon=3000, k=5)
    assert high["predicted_known_share"] == 1.0
    assert high["known_share_end"] == 1.0


# ------------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: pac.pac_mdp(0, 2), "n_states"),
        (lambda: pac.pac_mdp(3, 2, concentration=0.0), "concentration"),
        (lambda: pac.horizon_for(5, 2, per_pair=0), "per_pair"),
        (lambda: pac.late_increase(np.zeros((1, 3)), np.array([1, 2, 3]), late_fraction=1.5), "late_fraction"),
        (lambda: pac.levelled_off(np.zeros((1, 3)), np.array([1, 2, 3]), tol=-0.1), "tol"),
        (lambda: pac.late_increase(np.zeros((1, 3)), np.array([1, 2])), "steps"),
        (lambda: pac.late_increase(np.array([[3, 2, 1]]), np.array([1, 2, 3])), "curve"),
        (lambda: pac.zeta_floors(np.ones((2, 1, 2)) / 2, -1.0), "alpha"),
        (lambda: pac.make_agent("BEB", 3, 2, [0]), "agent"),
        (lambda: pac.run_instance(1, 2, 0, "R-MAX"), "n_states"),
        (lambda: pac.run_instance(3, 2, 0, "R-MAX", n_runs=0), "n_runs"),
        (lambda: pac.phase_point(0.0, 1.0), "m"),
    ],
)
def test_bad_input_names_the_argument(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_measure_rejects_mismatches():
    mdp = _tiny_mdp()
    agent = pac.make_agent("R-MAX", 4, 2, [0])
    with pytest.raises(ValueError, match="horizon"):
        pac.measure_sample_complexity(mdp, agent, [1], horizon=1)
    with pytest.raises(ValueError, match="gamma"):
        pac.measure_sample_complexity(mdp, agent, [1], horizon=10, gamma=0.5)
    with pytest.raises(ValueError, match="eps"):
        pac.measure_sample_complexity(mdp, agent, [1], horizon=10, eps=0.0)
    with pytest.raises(ValueError, match="env_seeds"):
        pac.measure_sample_complexity(mdp, agent, [1, 2], horizon=10)
    with pytest.raises(ValueError, match="does not match"):
        pac.measure_sample_complexity(mdp, pac.make_agent("R-MAX", 5, 2, [0]), [1], horizon=10)
    with pytest.raises(TypeError, match="mdp"):
        pac.measure_sample_complexity("mdp", agent, [1], horizon=10)


def test_combination_lock_and_the_random_walk_saboteur():
    from zeta_theory.rl import pac
    from zeta_theory.rl.agents import RandomWalkAgent

    mdp = pac.combination_lock(5, 3, rng=np.random.default_rng(0))
    right = mdp.meta["right_actions"]
    for s in range(5):
        for a in range(3):
            nxt = min(s + 1, 4) if a == right[s] else 0
            assert mdp.T[s, a, nxt] == 1.0
    assert pac.is_communicating(mdp.T) and mdp.R.tolist() == [0, 0, 0, 0, 1.0]
    agent = pac.make_agent("random-walk", 5, 3, [1, 2])
    assert isinstance(agent, RandomWalkAgent) and agent.params()["explore"].startswith("random walk")
    with pytest.raises(ValueError, match="family"):
        pac.make_mdp("grid", 5, 3)
    with pytest.raises(ValueError, match="agent"):
        pac.make_agent("BEB", 5, 3, [1])
    # same seed, same numbers
    a = pac.run_instance(4, 2, 0, "random-walk", seed=5, n_runs=2, min_horizon=200, family="combination-lock")
    b = pac.run_instance(4, 2, 0, "random-walk", seed=5, n_runs=2, min_horizon=200, family="combination-lock")
    assert a["sample_complexity"] == b["sample_complexity"] and a["family"] == "combination-lock"


# ----------------------------------------------------------------------------------- kept evaluations
needs_kept = pytest.mark.skipif(not compiled_available(), reason="the kept evaluations need numba")


@needs_kept
@settings(max_examples=30, deadline=None)
@given(
    S=st.integers(1, 9),
    A=st.integers(1, 4),
    R=st.integers(1, 3),
    n_changes=st.integers(0, 12),
    seed=st.integers(0, 2**20),
)
def test_kept_evaluations_of_one_shared_model_are_the_solves(S, A, R, n_changes, seed):
    """Lemma 4's loop keeps the runs' evaluations in one true model (shape (1, S, A, S)): through
    any sequence of policies, rank-one updates per changed state (from scratch past S/2 changes)
    give a solve's values."""
    rng = np.random.default_rng(seed)
    T = rng.dirichlet(np.full(S, 0.5), size=(S, A))
    r = rng.random((S, A))
    ev, pol = kept_evaluations(R, S, A), rng.integers(0, A, (R, S))
    key, known = np.zeros((R, S), dtype=np.intp), np.zeros(R, dtype=np.bool_)
    for _ in range(6):
        _compiled.eval_update(T[None], r[None], pol, key, known, 0.9, ev)
        known[:] = True
        want = policy_evaluation(np.broadcast_to(T, (R, S, A, S)), np.broadcast_to(r, (R, S, A)), pol, 0.9)
        assert np.allclose(ev.V, want, rtol=1e-10, atol=1e-10)
        assert np.array_equal(key, pol)
        pol = pol.copy()
        b, s = rng.integers(0, R, n_changes), rng.integers(0, S, n_changes)
        pol[b, s] = rng.integers(0, A, n_changes)


def _checking_eval_update(monkeypatch, seen, corrupt=False):
    """Wrap the kept evaluations of the python loop: after each update, the values of the
    evaluated policies against a solve (``corrupt``: a saboteur that skips the updates)."""
    real = _compiled.eval_update

    def spy(T, r, pol, key, known, gamma, ev):
        if not (corrupt and known.all()):
            real(T, r, pol, key, known, gamma, ev)
        else:
            key[:] = pol
        R = pol.shape[0]
        want = policy_evaluation(np.broadcast_to(T[0], (R, *T.shape[1:])), np.broadcast_to(r[0], (R, *r.shape[1:])),
                                 pol, gamma)  # fmt: skip
        seen.append(float(np.abs(ev.V - want).max()))

    monkeypatch.setattr(_compiled, "eval_update", spy)


@needs_kept
@settings(max_examples=8, deadline=None)
@given(S=st.integers(2, 7), A=st.integers(1, 3), seed=st.integers(0, 2**16), name=st.sampled_from(pac.AGENTS))
def test_the_pac_loop_keeps_the_values_of_solves(S, A, seed, name):
    """measure_sample_complexity (python engine): every kept evaluation is a solve's, and the
    counts, curves, events and evaluations are those of the loop that solves (numba absent)."""
    mdp_seed, env_seeds, agent_seeds = pac.instance_seeds(seed, S, A, 0, 2)
    mdp = pac.make_mdp("random", S, A, rng=np.random.default_rng(mdp_seed))
    params = {"m": 2} if name == "R-MAX" else None
    seen: list[float] = []
    with pytest.MonkeyPatch.context() as mp:
        _checking_eval_update(mp, seen)
        kept = pac.measure_sample_complexity(
            mdp, pac.make_agent(name, S, A, agent_seeds, params=params, engine="python"), env_seeds, horizon=150,
            engine="python",
        )  # fmt: skip
    assert len(seen) >= 1 and max(seen) < 1e-10
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pac, "compiled_available", lambda: False)
        solved = pac.measure_sample_complexity(
            mdp, pac.make_agent(name, S, A, agent_seeds, params=params, engine="python"), env_seeds, horizon=150,
            engine="python",
        )  # fmt: skip
    for key in ("curve", "sample_complexity", "ever_known"):
        assert np.array_equal(getattr(kept, key), getattr(solved, key)), key
    assert kept.n_evaluations == solved.n_evaluations and kept.known_events == solved.known_events


@needs_kept
def test_the_kept_values_check_bites(monkeypatch):
    """A saboteur that keeps the first evaluations and skips every update is caught."""
    mdp_seed, env_seeds, agent_seeds = pac.instance_seeds(0, 6, 2, 0, 2)
    mdp = pac.make_mdp("random", 6, 2, rng=np.random.default_rng(mdp_seed))
    seen: list[float] = []
    _checking_eval_update(monkeypatch, seen, corrupt=True)
    agent = pac.make_agent("R-MAX", 6, 2, agent_seeds, params={"m": 2}, engine="python")
    pac.measure_sample_complexity(mdp, agent, env_seeds, horizon=150, engine="python")
    assert len(seen) > 1 and max(seen) > 1e-3
