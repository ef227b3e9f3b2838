"""The compiled engine (zeta_theory.rl.engine) against the python engine, the reference: the same
runs (curves, counts, tracker, plans, policies, streams) for every agent and option, in the
experiments' loop and in Lemma 4's, and a saboteur that shows the comparison bites."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from zeta_theory.rl import engine, pac
from zeta_theory.rl.agents import BEB, EpsilonGreedy, LockstepAgent, RandomWalkAgent, RMax, Strategy, ZetaEB, ZetaRMax
from zeta_theory.rl.backends import compiled_available, compiled_unavailable_reason
from zeta_theory.rl.experiments import ExperimentConfig, _change, experiment_agents, run_agent, run_seeds
from zeta_theory.rl.gridworld import make_gridworld
from zeta_theory.rl.mdp import random_mdp

# tests/test_backends.py fails (not skips) where the compiled engine is expected but missing
pytestmark = pytest.mark.skipif(
    not compiled_available(), reason=f"the compiled engine is unavailable: {compiled_unavailable_reason()}"
)

STRATS = {
    "eps": lambda S, A, o: EpsilonGreedy(epsilon=0.3, optimistic=o["optimistic"]),
    "rmax": lambda S, A, o: RMax(m=np.arange(S * A).reshape(S, A) % 3 + 1, prior=o["prior"], count_prior=o["count"]),
    "beb": lambda S, A, o: BEB(beta=1.5, prior=o["prior"], bonus_count=o["bonus_count"]),
    "zrmax": lambda S, A, o: ZetaRMax(
        m=0.5, alpha=o["alpha"], k=2, negative=o["negative"], before_k=o["before_k"], margin=o["margin"]
    ),
    "zeb": lambda S, A, o: ZetaEB(
        beta=1.0, alpha=o["alpha"], k=3, negative=o["negative"], before_k=o["before_k"], bayesian=o["count"]
    ),
}


def _agent(name, S, A, seeds, opts):
    prior = np.full((S, A, S), 0.3) if opts["with_prior"] else None
    strat = STRATS[name](S, A, {**opts, "prior": prior})
    return LockstepAgent(
        S,
        A,
        strat,
        gamma=0.9,
        seeds=seeds,
        optimism=opts["optimism"],
        unvisited_model=opts["unvisited"],
        never_tried=opts["never_tried"],
        replan_every=opts["replan_every"],
    )


def _same_agents(a, b):
    for key in ("counts", "n", "R_hat", "policy", "model_policy", "n_plans", "n_pi_checks"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    for key in ("T_hat", "V"):
        assert np.allclose(getattr(a, key), getattr(b, key), rtol=1e-12, atol=1e-12), key
    assert np.allclose(a.model_rewards(), b.model_rewards(), rtol=1e-12, atol=1e-12)
    if hasattr(a.strategy, "_prog"):
        pa, pb = a.strategy._prog, b.strategy._prog
        for key in ("_counts", "_tail", "_n", "_buf"):
            assert np.array_equal(getattr(pa, key), getattr(pb, key)), key
        for key in ("_cv", "_nu", "_zeta_hat", "_zeta"):
            assert np.allclose(getattr(pa, key), getattr(pb, key), rtol=1e-12, atol=1e-12, equal_nan=True), key
    assert np.array_equal(a.streams.next(), b.streams.next())  # the streams are at the same place


def _same_curves(x, y):
    """The metric depends only on the decisions and the true model: the same bits."""
    for key in ("steps", "model_error", "agent_error", "v_star"):
        assert np.array_equal(x[key], y[key]), key


OPTIONS = st.fixed_dictionaries(
    {
        "optimism": st.sampled_from(["reward", "absorbing"]),
        "unvisited": st.sampled_from(["self", "uniform"]),
        "never_tried": st.sampled_from(["optimistic", "model"]),
        "replan_every": st.sampled_from([1, 1, 3]),
        "with_prior": st.booleans(),
        "optimistic": st.booleans(),
        "count": st.booleans(),
        "bonus_count": st.sampled_from(["posterior", "visits"]),
        "alpha": st.sampled_from([0.0, 0.3]),
        "negative": st.sampled_from(["clip", "floor", "abs"]),
        "before_k": st.sampled_from(["unknown", "known"]),
        "margin": st.sampled_from(["paper", "eq12"]),
    }
)


@pytest.mark.full
@settings(max_examples=60, deadline=None)
@given(
    S=st.integers(2, 7),
    A=st.integers(1, 4),
    seed=st.integers(0, 2**20),
    name=st.sampled_from(sorted(STRATS)),
    opts=OPTIONS,
    n_steps=st.integers(1, 90),
)
def test_compiled_runs_are_the_python_runs(S, A, seed, name, opts, n_steps):
    mdp = random_mdp(S, A, concentration=0.7, rng=seed)
    seeds = [np.random.SeedSequence(seed, spawn_key=(i,)).spawn(2) for i in range(3)]
    out = {}
    for eng in ("python", "compiled"):
        ag = _agent(name, S, A, [s[1] for s in seeds], opts)
        res = run_agent(
            mdp, ag, [s[0] for s in seeds], n_steps=n_steps, reset_every=7, record_every=5, gamma=0.9, engine=eng
        )
        out[eng] = res, ag
    _same_curves(out["python"][0], out["compiled"][0])
    _same_agents(out["python"][1], out["compiled"][1])


@pytest.mark.full
@pytest.mark.parametrize("experiment", [1, 2, 3])
def test_the_paper_experiments_compiled_are_the_python_ones(experiment):
    mdp = make_gridworld()
    cfg = ExperimentConfig(experiment=experiment, n_runs=3, n_steps=400, change_at=150)
    seeds = run_seeds(0, experiment, cfg.n_runs)
    T_after, _ = _change(cfg, mdp, seeds)
    for name in cfg.agents:
        out = {}
        for eng in ("python", "compiled"):
            ag = experiment_agents(cfg, mdp, seeds)[name]
            res = run_agent(
                mdp,
                ag,
                [s[0] for s in seeds],
                n_steps=cfg.n_steps,
                change_at=cfg.change_at if experiment == 3 else None,
                T_after=T_after,
                engine=eng,
            )
            out[eng] = res, ag
        _same_curves(out["python"][0], out["compiled"][0])
        _same_agents(out["python"][1], out["compiled"][1])


@pytest.mark.full
def test_a_compiled_agent_goes_on_in_python_as_if_python_had_run():
    mdp = make_gridworld()
    cfg = ExperimentConfig(experiment=1, n_runs=2, n_steps=100)
    seeds = run_seeds(3, 1, 2)
    env = [s[0] for s in seeds]
    for name in ("zeta-EB", "BEB"):
        a = experiment_agents(cfg, mdp, seeds)[name]
        b = experiment_agents(cfg, mdp, seeds)[name]
        run_agent(mdp, a, env, n_steps=100, engine="compiled")
        run_agent(mdp, b, env, n_steps=100, engine="python")
        res_a = run_agent(mdp, a, env, n_steps=100, engine="python")
        res_b = run_agent(mdp, b, env, n_steps=100, engine="compiled")
        _same_curves(res_a, res_b)
        _same_agents(a, b)


@pytest.mark.full
@pytest.mark.parametrize("name", ["R-MAX", "zeta-R-MAX"])
@pytest.mark.parametrize("S,A", [(6, 2), (12, 3)])
def test_lemma4_measurement_compiled_is_the_python_one(name, S, A):
    out = {}
    for eng in ("python", "compiled"):
        mdp_seed, env_seeds, agent_seeds = pac.instance_seeds(1, S, A, 0, 3)
        mdp = pac.make_mdp("random", S, A, rng=np.random.default_rng(mdp_seed))
        ag = pac.make_agent(name, S, A, agent_seeds, params={"m": 3} if name == "R-MAX" else None)
        out[eng] = pac.measure_sample_complexity(mdp, ag, env_seeds, horizon=600, engine=eng), ag
    (x, ax), (y, ay) = out["python"], out["compiled"]
    for key in ("steps", "curve", "sample_complexity", "known_share", "known_end", "ever_known", "visits"):
        assert np.array_equal(getattr(x, key), getattr(y, key)), key
    assert x.n_evaluations == y.n_evaluations
    assert len(x.known_events) == len(y.known_events) > 0
    assert x.known_events == y.known_events
    _same_agents(ax, ay)


@pytest.mark.full
@pytest.mark.parametrize("family,name,S,A", [("random", "zeta-R-MAX", 30, 3), ("combination-lock", "R-MAX", 8, 3)])
def test_lemma4_kept_evaluations_count_as_the_solves(family, name, S, A, monkeypatch):
    """The compiled loop's kept evaluations against the python loop that solves per changed policy
    (numba taken away from it): the same counts, curves, events and evaluations, also on the
    combination lock, whose values tie with the thresholds in exact arithmetic."""
    out = {}
    for eng in ("compiled", "python"):
        if eng == "python":
            monkeypatch.setattr(pac, "compiled_available", lambda: False)
        mdp_seed, env_seeds, agent_seeds = pac.instance_seeds(2, S, A, 0, 3)
        mdp = pac.make_mdp(family, S, A, rng=np.random.default_rng(mdp_seed))
        ag = pac.make_agent(name, S, A, agent_seeds, params={"m": 3} if name == "R-MAX" else None)
        out[eng] = pac.measure_sample_complexity(mdp, ag, env_seeds, horizon=1500, engine=eng)
    x, y = out["compiled"], out["python"]
    for key in ("curve", "sample_complexity", "ever_known", "visits"):
        assert np.array_equal(getattr(x, key), getattr(y, key)), key
    assert x.n_evaluations == y.n_evaluations > 3 and x.known_events == y.known_events
    assert x.sample_complexity.sum() > 0


@pytest.mark.full
def test_the_comparison_bites(monkeypatch):
    """A compiled engine that plans with a slightly wrong optimistic reward is told apart."""
    mdp = make_gridworld()
    cfg = ExperimentConfig(experiment=1, n_runs=2, n_steps=300)
    seeds = run_seeds(0, 1, 2)
    ref = run_agent(mdp, experiment_agents(cfg, mdp, seeds)["R-MAX"], [s[0] for s in seeds], n_steps=300)
    init = engine.CompiledRun.__init__

    def sabotaged(self, agent, *, model):
        init(self, agent, model=model)
        self.pr = self.pr._replace(r_max=self.pr.r_max * 0.5)  # r_max halved

    monkeypatch.setattr(engine.CompiledRun, "__init__", sabotaged)
    got = run_agent(
        mdp, experiment_agents(cfg, mdp, seeds)["R-MAX"], [s[0] for s in seeds], n_steps=300, engine="compiled"
    )
    with pytest.raises(AssertionError):
        _same_curves(ref, got)


class _MyStrategy(Strategy):
    pass


@pytest.mark.parametrize(
    "make, why",
    [
        (lambda: LockstepAgent(3, 2, RMax(m=2), seeds=[0], planner="reference"), "planner='reference'"),
        (lambda: LockstepAgent(3, 2, _MyStrategy(), seeds=[0]), "strategy _MyStrategy"),
        (lambda: RandomWalkAgent(3, 2, m=1, seeds=[0]), "RandomWalkAgent"),
        (lambda: LockstepAgent(3, 2, RMax(m=2), seeds=[0], reward_kind="state_action"), "reward_kind"),
    ],
)
def test_what_the_compiled_engine_does_not_run_is_named(make, why):
    ag = make()
    assert why in engine.unsupported(ag)
    assert not engine.use_compiled("auto", ag)
    with pytest.raises(ValueError, match="engine='compiled' cannot run this agent"):
        engine.use_compiled("compiled", ag)


def test_an_agent_with_a_replaced_method_runs_in_python():
    ag = LockstepAgent(3, 2, RMax(m=2), seeds=[0])
    ag.plan = ag.plan  # a spy or wrapper on the instance
    assert "replaced on the instance" in engine.unsupported(ag)


def test_engine_names_are_checked():
    ag = LockstepAgent(3, 2, RMax(m=2), seeds=[0])
    with pytest.raises(ValueError, match="engine"):
        engine.use_compiled("fast", ag)
    with pytest.raises(ValueError, match="engine"):
        run_agent(random_mdp(3, 2, rng=0), ag, [1], n_steps=5, engine="fast")


@pytest.mark.full
def test_the_metric_uses_run_agents_own_gamma():
    """run_agent's gamma (the metric's discount) may differ from the agent's planning gamma."""
    mdp = random_mdp(5, 2, concentration=0.7, rng=3)
    out = {}
    for eng in ("python", "compiled"):
        ag = LockstepAgent(5, 2, RMax(m=3), gamma=0.9, seeds=[1, 2, 3])
        out[eng] = run_agent(mdp, ag, [4, 5, 6], n_steps=60, gamma=0.95, engine=eng)
    _same_curves(out["python"], out["compiled"])


def test_what_the_engine_cannot_reproduce_runs_in_python(monkeypatch):
    """A policy set by hand since the last plan, a strategy's k changed after set-up, a method
    patched on the class: each is named by unsupported(), and "auto" gives the python run."""
    mdp = random_mdp(5, 2, concentration=0.7, rng=3)

    def make():
        return LockstepAgent(5, 2, BEB(beta=1.0), gamma=0.9, seeds=[1, 2])

    ag = make()
    ag.policy = np.ones_like(ag.policy)
    assert "policy was set" in engine.unsupported(ag)
    ref = make()
    ref.policy = np.ones_like(ref.policy)
    _same_curves(
        run_agent(mdp, ag, [3, 4], n_steps=40, gamma=0.9),
        run_agent(mdp, ref, [3, 4], n_steps=40, gamma=0.9, engine="python"),
    )
    z = LockstepAgent(5, 2, ZetaRMax(m=0.5, k=3), gamma=0.9, seeds=[1])
    z.strategy.k = 8
    assert "k, alpha or margin" in engine.unsupported(z)
    original = RMax.unknown
    monkeypatch.setattr(RMax, "unknown", lambda self, agent: original(self, agent))
    assert "RMax.unknown" in engine.unsupported(LockstepAgent(5, 2, RMax(m=2), seeds=[0]))


@pytest.mark.full
def test_an_interrupted_run_hands_the_agent_back(monkeypatch):
    """An interrupt lands between segments: the agent is as the python engine leaves it after the
    steps of the finished segments, and can go on."""
    mdp = make_gridworld()
    cfg = ExperimentConfig(experiment=1, n_runs=2, n_steps=10)
    seeds = run_seeds(0, 1, 2)
    monkeypatch.setattr(engine, "SEGMENT_STEPS", 100)
    import zeta_theory.rl.experiments as zx

    monkeypatch.setattr(zx, "SEGMENT_STEPS", 100)
    calls = []
    seg = engine.CompiledRun.experiment_segment

    def interrupted(self, *a, **k):
        if calls:
            raise KeyboardInterrupt
        calls.append(1)
        seg(self, *a, **k)

    monkeypatch.setattr(engine.CompiledRun, "experiment_segment", interrupted)
    ag = experiment_agents(cfg, mdp, seeds)["zeta-EB"]
    with pytest.raises(KeyboardInterrupt):
        run_agent(mdp, ag, [s[0] for s in seeds], n_steps=300, engine="compiled")
    ref = experiment_agents(cfg, mdp, seeds)["zeta-EB"]
    run_agent(mdp, ref, [s[0] for s in seeds], n_steps=100, engine="python")
    for key in ("counts", "n", "policy", "n_plans"):
        assert np.array_equal(getattr(ag, key), getattr(ref, key)), key
    assert ag._T_plan is None and ag._touched == []  # the planning model is rebuilt at the next plan
    # the pairs observed since the last record (steps 90-99) are still pending for the learned
    # model's planner: its next update takes them in
    assert (ag._n_model != ag.n).any()
    assert np.array_equal(ag.greedy_model_policy(), ref.greedy_model_policy())


@settings(max_examples=40, deadline=None)
@given(
    S=st.integers(1, 9),
    A=st.integers(1, 4),
    R=st.integers(1, 3),
    eps=st.sampled_from([0.0, 0.2]),
    n_changes=st.integers(0, 12),
    seed=st.integers(0, 2**20),
)
def test_kept_evaluations_are_the_solves(S, A, R, eps, n_changes, seed):
    """The metric's kept evaluations (rank-one updates per changed state, from scratch past S/2 or
    when the model is new) give the values of a solve, through any sequence of policies."""
    from zeta_theory.rl import _compiled
    from zeta_theory.rl.experiments import _mixture, kept_evaluations
    from zeta_theory.rl.mdp import policy_evaluation

    rng = np.random.default_rng(seed)
    T = rng.dirichlet(np.full(S, 0.5), size=(R, S, A)) * (rng.random((R, S, A, 1)) < 0.9)  # some rows 0
    r = rng.random((R, S, A))
    Tx, rx = _mixture(T, r, eps)
    ev, key, known = kept_evaluations(R, S, A), np.zeros((R, S), dtype=np.intp), np.zeros(R, dtype=np.bool_)
    pol = rng.integers(0, A, (R, S))
    for _ in range(6):
        _compiled.eval_update(Tx, rx, pol, key, known, 0.9, ev)
        known[:] = True
        probs = np.full((R, S, A), eps / A)
        probs[np.arange(R)[:, None], np.arange(S)[None, :], pol] += 1.0 - eps
        want = policy_evaluation(T, r, pol if eps == 0 else probs, 0.9)
        assert np.allclose(ev.V, want, rtol=1e-10, atol=1e-10)
        assert np.array_equal(key, pol)
        pol = pol.copy()
        b, s = rng.integers(0, R, n_changes), rng.integers(0, S, n_changes)
        pol[b, s] = rng.integers(0, A, n_changes)


@pytest.mark.full
def test_recorded_errors_are_those_of_solves():
    """run_agent's curves (kept evaluations) against solves of the final policies, in both engines."""
    from zeta_theory.rl.mdp import expected_rewards, policy_evaluation

    mdp = make_gridworld()
    seeds = run_seeds(0, 1, 3)
    cfg = ExperimentConfig(experiment=1, n_runs=3, n_steps=400)
    for eng in ("compiled", "python"):
        for name in ("epsilon-greedy", "zeta-EB"):
            ag = experiment_agents(cfg, mdp, seeds)[name]
            out = run_agent(mdp, ag, [s[0] for s in seeds], n_steps=400, engine=eng)
            T = np.broadcast_to(mdp.T, (3, *mdp.T.shape))
            r = expected_rewards(T, mdp.R, "arrival")
            v_agent = policy_evaluation(T, r, ag.acting_policy(), 0.95)[:, mdp.start]
            v_model = policy_evaluation(T, r, ag.model_policy, 0.95)[:, mdp.start]
            assert np.allclose(out["agent_error"][:, -1], out["v_star"][:, -1] - v_agent, rtol=0, atol=1e-9)
            assert np.allclose(out["model_error"][:, -1], out["v_star"][:, -1] - v_model, rtol=0, atol=1e-9)


def test_kept_evaluations_follow_a_changing_epsilon():
    """A strategy of its own that anneals its epsilon (python engine): each record evaluates the
    acting policy with the epsilon of that step."""
    from dataclasses import dataclass

    from zeta_theory.rl.mdp import expected_rewards, policy_evaluation

    @dataclass
    class Annealed(EpsilonGreedy):
        def observe(self, agent, s, a, s_next):
            self.epsilon *= 0.99

    mdp = make_gridworld()
    ag = LockstepAgent(25, 5, Annealed(epsilon=0.5), gamma=0.95, seeds=[1, 2])
    out = run_agent(mdp, ag, [3, 4], n_steps=95)
    T = np.broadcast_to(mdp.T, (2, *mdp.T.shape))
    v = policy_evaluation(T, expected_rewards(T, mdp.R, "arrival"), ag.acting_policy(), 0.95)[:, mdp.start]
    assert ag.strategy.epsilon < 0.5
    assert np.allclose(out["agent_error"][:, -1], out["v_star"][:, -1] - v, rtol=0, atol=1e-9)
