"""The incremental planner (planner="pi", engine "compiled" or "python") against the reference planner: same
decisions and values over whole runs, for every agent, every optimism option and both readings of never-tried pairs."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from zeta_theory.rl.agents import BEB, EpsilonGreedy, LockstepAgent, RandomWalkAgent, RMax, ZetaEB, ZetaRMax
from zeta_theory.rl.backends import compiled_available
from zeta_theory.rl.experiments import run_agent
from zeta_theory.rl.mdp import random_mdp
from zeta_theory.rl.planning import IncrementalPI, policy_iteration

STRATS = {
    "eps": lambda S, A: EpsilonGreedy(epsilon=0.3),
    "rmax": lambda S, A: RMax(m=2),
    "beb": lambda S, A: BEB(beta=1.0, prior=np.full((S, A, S), 0.2)),
    "beb-noprior": lambda S, A: BEB(beta=2.0),
    "zrmax": lambda S, A: ZetaRMax(m=0.5, alpha=0.2, k=2),
    "zeb": lambda S, A: ZetaEB(beta=1.0, alpha=0.1, k=2),
}
HAVE_COMPILED = compiled_available()
#: the incremental planner's engines (planner="pi"), each against planner="reference"
FAST = ["python"] + (["compiled"] if HAVE_COMPILED else [])


def _how(p):
    """LockstepAgent's planner and engine for ``p``: "reference", or an engine of planner "pi"."""
    return {"planner": "reference"} if p == "reference" else {"planner": "pi", "engine": p}


def _run(
    planner, name, S, A, seed, optimism, unvisited, n_runs=3, n_steps=60, kind="arrival", never_tried="optimistic"
):
    mdp = random_mdp(S, A, concentration=0.7, rng=seed, reward="state" if kind == "arrival" else "state_action")
    seeds = [np.random.SeedSequence(seed, spawn_key=(i,)).spawn(2) for i in range(n_runs)]
    ag = LockstepAgent(
        S,
        A,
        STRATS[name](S, A),
        gamma=0.9,
        seeds=[s[1] for s in seeds],
        **_how(planner),
        optimism=optimism,
        unvisited_model=unvisited,
        reward_kind=kind,
        never_tried=never_tried,
    )
    policies = []
    orig = ag.plan

    def plan():
        orig()
        policies.append(ag.policy.copy())

    ag.plan = plan
    res = run_agent(mdp, ag, [s[0] for s in seeds], n_steps=n_steps, reset_every=7, record_every=5, gamma=0.9)
    return res, np.array(policies), ag


@settings(max_examples=40, deadline=None)
@given(
    S=st.integers(2, 7),
    A=st.integers(1, 4),
    seed=st.integers(0, 2**20),
    name=st.sampled_from(sorted(STRATS)),
    optimism=st.sampled_from(["absorbing", "reward"]),
    unvisited=st.sampled_from(["self", "uniform"]),
    kind=st.sampled_from(["arrival", "state_action"]),
    never_tried=st.sampled_from(["optimistic", "model"]),
)
def test_fast_planner_decides_as_the_reference_over_whole_runs(
    S, A, seed, name, optimism, unvisited, kind, never_tried
):
    ref, pol_ref, ag_ref = _run("reference", name, S, A, seed, optimism, unvisited, kind=kind, never_tried=never_tried)
    for planner in FAST:
        got, pol, ag = _run(planner, name, S, A, seed, optimism, unvisited, kind=kind, never_tried=never_tried)
        assert np.array_equal(pol, pol_ref), planner  # every plan's policy, every run
        for k in ("model_error", "agent_error"):
            assert np.array_equal(got[k], ref[k]), (planner, k)
        assert np.allclose(ag.V, ag_ref.V, rtol=1e-9, atol=1e-9)
        assert np.all(ag.last_residual < 1e-8)


def test_random_walk_saboteur_same_with_both_planners():
    mdp = random_mdp(5, 2, concentration=0.7, rng=3)
    out = {}
    for planner in ["reference", *FAST]:
        ag = RandomWalkAgent(5, 2, m=2, gamma=0.9, seeds=[1, 2], **_how(planner))
        out[planner] = run_agent(mdp, ag, [5, 6], n_steps=80, record_every=5, gamma=0.9)["agent_error"]
    for planner in FAST:
        assert np.array_equal(out[planner], out["reference"])


def test_observe_terminated_same_with_both_planners():
    rng = np.random.default_rng(0)
    S, A, R = 5, 2, 3
    ags = {
        p: LockstepAgent(S, A, BEB(beta=1.0), gamma=0.9, seeds=list(range(R)), **_how(p)) for p in ["reference", *FAST]
    }
    for _ in range(60):
        s, a, s2 = (rng.integers(0, n, R) for n in (S, A, S))
        term = rng.random(R) < 0.1
        rew = rng.choice([0.0, 1.0], R)
        for ag in ags.values():
            ag.observe(s, a, s2, rew, terminated=term)
        for p in FAST:
            assert np.array_equal(ags[p].policy, ags["reference"].policy)


def _random_model(rng, B, S, A):
    T = rng.dirichlet(np.full(S, 0.5), size=(B, S, A))
    T[rng.random((B, S, A)) < 0.2] = 0.0  # pinned pairs (rows of zeros)
    r = rng.random((B, S, A)) * 2
    return T, r


@settings(max_examples=60, deadline=None)
@given(
    B=st.integers(1, 4),
    S=st.integers(1, 8),
    A=st.integers(1, 4),
    seed=st.integers(0, 2**20),
    engine=st.sampled_from(["python", "compiled"] if HAVE_COMPILED else ["python"]),
    n_rows=st.integers(0, 12),
)
def test_incremental_pi_is_optimal_after_every_update(B, S, A, seed, engine, n_rows):
    """After any sequence of row and reward changes the policy is optimal, its values exact, and it
    is the policy the reference warm-started policy iteration reaches from the same start."""
    rng = np.random.default_rng(seed)
    T, r = _random_model(rng, B, S, A)
    inc = IncrementalPI(T, r, 0.9, np.zeros((B, S), dtype=np.intp), engine=engine)
    pol = policy_iteration(T, r, 0.9, policy0=np.zeros((B, S), dtype=np.intp)).policy
    assert np.array_equal(inc.policy, pol)
    for _ in range(8):
        b, s, a = rng.integers(0, B, n_rows), rng.integers(0, S, n_rows), rng.integers(0, A, n_rows)
        T[b, s, a] = rng.dirichlet(np.full(S, 0.5), size=n_rows) * (rng.random((n_rows, 1)) < 0.8)
        # rewards changed elsewhere, without hints: up (values rise) or down (values fall, as the
        # bonus agents' do, where the bound's signed max_t (V - V_Q)(t) is negative)
        r[rng.random((B, S, A)) < 0.05] += rng.choice([-0.5, 0.5])
        start = inc.policy.copy()
        inc.update(T, r, (b, s, a))
        ref = policy_iteration(T, r, 0.9, policy0=start)
        assert np.array_equal(inc.policy, ref.policy)
        assert np.allclose(inc.V, ref.V, rtol=1e-10, atol=1e-10)


@pytest.mark.full
@pytest.mark.skipif(not HAVE_COMPILED, reason="the compiled engine is not available")
def test_compiled_and_python_engines_agree_on_long_runs():
    S, A = 25, 5
    from zeta_theory.rl.gridworld import make_gridworld

    mdp = make_gridworld()
    seeds = [np.random.SeedSequence(11, spawn_key=(i,)).spawn(2) for i in range(4)]
    out = {}
    for eng in ("compiled", "python"):
        ag = LockstepAgent(
            S, A, ZetaEB(beta=3.0, alpha=0.1, k=10), gamma=0.95, seeds=[s[1] for s in seeds], planner="pi", engine=eng
        )
        res = run_agent(mdp, ag, [s[0] for s in seeds], n_steps=600)
        out[eng] = (res, ag)
    assert np.array_equal(out["compiled"][1].policy, out["python"][1].policy)
    for k in ("model_error", "agent_error"):
        assert np.array_equal(out["compiled"][0][k], out["python"][0][k])
    assert np.allclose(out["compiled"][1].V, out["python"][1].V, rtol=1e-10, atol=1e-10)


def test_engine_option_validated():
    T = np.full((1, 2, 1, 2), 0.5)
    with pytest.raises(ValueError, match="engine"):
        IncrementalPI(T, np.zeros((1, 2, 1)), 0.9, np.zeros((1, 2), dtype=np.intp), engine="fortran")


def test_switches_go_to_the_first_action_tied_up_to_rounding():
    """0.1 + 0.2 exceeds 0.3 by one ulp: numpy's argmax would pick action 1; the rule picks the first
    action within tol of the best, whichever computation rounded up."""
    T = np.zeros((1, 3, 1))
    r = np.array([[0.3, 0.1 + 0.2, 0.0]])
    assert r[0, 1] > r[0, 0]
    res = policy_iteration(T, r, 0.9, policy0=np.array([2]))
    assert res.policy.tolist() == [0]
    for engine in ["python", "compiled"] if HAVE_COMPILED else ["python"]:
        inc = IncrementalPI(T[None], r[None], 0.9, np.array([[2]]), engine=engine)
        assert inc.policy.tolist() == [[0]]
        r2 = r.copy()
        r2[0, 2] = -1.0  # a change the planner must see (the current action got worse)
        inc.update(T[None], r2[None], None)
        assert inc.policy.tolist() == [[0]]


@pytest.mark.full
def test_cli_planner_reference_gives_the_same_results(tmp_path):
    import json

    from verify.cli import main

    out = {}
    for planner in ("reference", "pi"):
        d = tmp_path / planner
        argv = [
            "experiments",
            "--experiment",
            "1",
            "--runs",
            "2",
            "--steps",
            "60",
            "--planner",
            planner,
            "--out",
            str(d),
        ]
        assert main(argv) == 0
        out[planner] = json.loads((d / "results.json").read_text())["experiments"]["1"]["agents"]
    for name, res in out["reference"].items():
        assert res["params"]["planner"] == "reference" and out["pi"][name]["params"]["planner"] == "pi"
        assert res["model_error"] == out["pi"][name]["model_error"]
        assert res["agent_error"] == out["pi"][name]["agent_error"]


def test_without_numba_pi_runs_the_reference_planner(monkeypatch):
    from zeta_theory.rl import agents

    monkeypatch.setattr(agents, "compiled_available", lambda: False)
    ag = LockstepAgent(4, 2, RMax(m=2), gamma=0.9, seeds=[0, 1], planner="pi")
    ag.observe(np.array([0, 1]), np.array([1, 0]), np.array([2, 3]), 0.0)
    assert ag._inc is None and ag._inc_model is None  # the reference path
    ag2 = LockstepAgent(4, 2, RMax(m=2), gamma=0.9, seeds=[0, 1], planner="pi", engine="python")
    ag2.observe(np.array([0, 1]), np.array([1, 0]), np.array([2, 3]), 0.0)
    assert ag2._inc is not None and ag2._inc.engine == "python"
    assert np.array_equal(ag.policy, ag2.policy)
