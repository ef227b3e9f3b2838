"""The paper's three experiments (Section 4; docs/choices.md §4), run in lockstep over runs.

* :func:`run_agent` simulates R runs of one agent on an MDP (optionally with a change of dynamics
  at a given step) and records, every ``record_every`` steps, two policy value errors at the start
  state, both evaluated exactly (linear solves) in the *true* current model:

  - ``model``: ``V*(s_I) - V^{pi_That}(s_I)`` with ``pi_That`` optimal for the learned model (mean
    transitions, learned rewards, no bonus) -- the paper's metric;
  - ``agent``: ``V*(s_I) - V^{pi_agent}(s_I)`` with the agent's own acting policy (bonus,
    optimism, epsilon) -- the replication's second metric.

* :func:`experiment_agents` builds the five agents of experiment 1, 2 or 3 with the parameters of
  :data:`AGENT_PARAMS` (see there for how they were chosen), and :func:`run_experiment` runs them;
  :mod:`verify.claims.experiments` scores the paper's claims on their outputs.

Seeds. Run ``i`` of experiment ``e`` draws everything from ``SeedSequence(seed, spawn_key=(e, i))``:
its children are the environment's noise, the agent's noise, the random prior (experiment 2) and
the change (experiment 3). All agents of an experiment see the same run seeds (common random
numbers), and results do not depend on the number of workers.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from zeta_theory.rl._compiled import KeptEvaluation, LoopState, MetricModel, Records
from zeta_theory.rl.agents import (
    AGENT_NAMES,
    BEB,
    BEB_MODELS,
    TIE_RULES,
    EpsilonGreedy,
    LockstepAgent,
    RMax,
    RunStreams,
    ZetaEB,
    ZetaRMax,
)
from zeta_theory.rl.backends import compiled_available, compiled_unavailable_reason, resolve
from zeta_theory.rl.engine import (
    SEGMENT_STEPS,
    CompiledRun,
    as_c64,
    standard_acting_policy,
    use_compiled,
)
from zeta_theory.rl.gridworld import (
    GAMMA,
    change_all_path_states,
    change_one_path_state,
    make_gridworld,
    noisier_cells,
    permute_state_actions,
)
from zeta_theory.rl.mdp import FiniteMDP, expected_rewards, policy_evaluation, sample_successors, transition_cdf
from zeta_theory.rl.planning import bellman_q, policy_iteration
from zeta_theory.validation import check_choice, check_int, check_real

__all__ = [
    "AGENT_OPTIONS",
    "AGENT_PARAMS",
    "MAX_RUNS",
    "MAX_STEPS",
    "REPLICATION_PRESET",
    "WRONG_PRIORS",
    "ExperimentConfig",
    "epsilon_soft_floor",
    "experiment_agents",
    "final_policy_optimal",
    "fit_parameters",
    "kept_evaluations",
    "random_action_floor",
    "run_agent",
    "run_experiment",
    "run_one",
    "run_seeds",
    "summarize",
]

#: Agent parameters. Source: the published replication's parameters fitted for the paper's
#: metric (its ``main.py``, ``agent_param_opt``): epsilon 0.3; R-MAX m = 8 on ordinary cells and
#: 12 on noisy cells; BEB beta = 7 with informative prior 2 x T; zeta-EB beta = 3, alpha = 0.1;
#: zeta-R-MAX threshold 2, alpha = 0.3; zeta learner pseudo-count 0.01 for both zeta agents.
#: ``fit_parameters`` re-runs a grid search around them (grid, budget and seed recorded).
AGENT_PARAMS: dict[str, dict[str, Any]] = {
    "epsilon-greedy": {"epsilon": 0.3},
    "R-MAX": {"m_other": 8, "m_noisy": 12},
    "BEB": {"beta": 7.0, "prior_scale": 2.0},
    "zeta-R-MAX": {"m": 2.0, "alpha": 0.3, "learner_prior": 0.01},
    "zeta-EB": {"beta": 3.0, "alpha": 0.1, "learner_prior": 0.01},
}


@dataclass
class ExperimentConfig:
    """Settings of one experiment (defaults: the paper's and docs/choices.md §4's)."""

    experiment: int = 1
    n_runs: int = 20
    n_steps: int = 3000  # at most MAX_STEPS
    reset_every: int = 30
    k: int = 10
    gamma: float = GAMMA
    record_every: int = 10
    change_at: int = 900
    change: str = "one"  # experiment 3: "one" path state (the paper) or "all" (stronger)
    converge_tol_fraction: float = 0.02  # converged: final error below this fraction of V*(s_I)
    final_window_fraction: float = 0.1  # final error: mean over the last 10 % of the steps
    slowdown_factor: float = 3.0  # "only moderately more steps": ratio of error-curve areas <= 3
    agents: tuple = AGENT_NAMES
    planner: str = "pi"  # zeta_theory.rl.backends.PLANNERS: what plans
    # zeta_theory.rl.backends.ENGINES: how the runs are stepped and planned, not what they are
    # ("python": python steps and the numpy planner; "auto": compiled where it can run)
    engine: str = "auto"
    replan_every: int = 1
    wrong_prior: str = "every"  # experiment 2's reading: WRONG_PRIORS
    change_states: tuple | None = None  # experiment 3: the states one of which changes (None: the optimal path's)
    ties: str = "keep"  # zeta_theory.rl.agents.TIE_RULES: how greedy policies pick among tied actions
    beb_model: str = "mean"  # zeta_theory.rl.agents.BEB_MODELS: BEB plans on the posterior mean or a draw

    def __post_init__(self):
        self.experiment = check_int(self.experiment, "experiment", low=1, high=3)
        self.n_runs = check_int(self.n_runs, "runs", low=1, high=MAX_RUNS)
        self.n_steps = check_int(self.n_steps, "steps", low=1, high=MAX_STEPS)
        self.reset_every = check_int(self.reset_every, "reset_every", low=1)
        self.k = check_int(self.k, "k", low=1)
        self.gamma = check_real(self.gamma, "gamma", low=0.0, high=1.0, low_open=True, high_open=True)
        self.record_every = check_int(self.record_every, "record_every", low=1)
        self.change_at = check_int(self.change_at, "change_at", low=0)
        self.change = check_choice(self.change, "change", ("one", "all"))
        self.wrong_prior = check_choice(self.wrong_prior, "wrong_prior", WRONG_PRIORS)
        planner, engine = resolve(self.planner, self.engine, where="ExperimentConfig")
        assert planner is not None and engine is not None
        self.planner, self.engine = planner, engine
        if self.engine == "compiled" and (self.planner != "pi" or not compiled_available()):
            raise ValueError(
                f"engine='compiled' needs planner='pi' and the compiled engine (planner={self.planner!r}; "
                f"{compiled_unavailable_reason() or 'compiled engine available'}); use engine='auto' or 'python'"
            )
        self.ties = check_choice(self.ties, "ties", TIE_RULES)
        self.beb_model = check_choice(self.beb_model, "beb_model", BEB_MODELS)
        if self.engine == "compiled" and (self.ties != "keep" or self.beb_model != "mean"):
            raise ValueError(
                f"engine='compiled' keeps the previous action on ties and plans BEB on the posterior mean "
                f"(ties={self.ties!r}, beb_model={self.beb_model!r}); use engine='auto' or 'python' (python runs them)"
            )
        if self.change_states is not None:
            states = tuple(check_int(x, "change_states", low=0) for x in self.change_states)
            if not states:
                raise ValueError("change_states=() must name at least one state (or be None)")
            self.change_states = states
        for a in self.agents:
            check_choice(a, "agent", AGENT_NAMES)
        self.agents = tuple(self.agents)


#: Experiment 2's readings of "wrong priors/thresholds" (``ExperimentConfig.wrong_prior``):
#: "every" -- R-MAX's and BEB's random pseudo-counts on every successor, counted as R-MAX's visits;
#: "support" -- the same on the informative prior's support only; "thresholds" -- the published
#: replication's: R-MAX gets random thresholds and no pseudo-counts, BEB the random prior on every
#: successor.
WRONG_PRIORS = ("every", "support", "thresholds")

#: upper bound of a run's length (a billion steps take days; larger numbers are typing errors)
MAX_STEPS = 10**9
#: Most independent runs of one experiment (each holds its own model of the MDP in memory).
MAX_RUNS = 100_000


def run_seeds(seed: int, experiment: int, n_runs: int):
    """Per run: (env, agent, prior, change) seed sequences."""
    return [tuple(np.random.SeedSequence(seed, spawn_key=(experiment, i)).spawn(4)) for i in range(n_runs)]


def kept_evaluations(R: int, S: int, A: int) -> KeptEvaluation:
    """Empty kept evaluations of R policies on S states and A actions, the state that
    :func:`zeta_theory.rl._compiled.eval_update` keeps up to date (rank-one updates per switched state)."""
    return KeptEvaluation(
        N=np.zeros((R, S, S)), V=np.zeros((R, S)), P=np.zeros((R, S, S)), rp=np.zeros((R, S)),
        nrank=np.zeros(R, dtype=np.int64), work=np.zeros((4, max(S, A))), M=np.zeros((S, S)),
    )  # fmt: skip


def _mixture(T: np.ndarray, r: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """The rows and rewards (R, S, A, S), (R, S, A) of the epsilon-greedy policies: entry ``a`` is
    the mixture that acts ``a`` with probability ``1 - eps`` and uniformly at random otherwise
    (summed in action order); ``(T, r)`` itself when ``eps = 0``."""
    if eps <= 0:
        return T, r
    A = T.shape[2]
    w = np.full((A, A), eps / A)
    w[np.arange(A), np.arange(A)] += 1.0 - eps  # w[a, a2]: the weight of action a2 when acting a
    Tx, rx = np.zeros_like(T), np.zeros_like(r)
    for a2 in range(A):
        Tx += w[None, None, :, a2, None] * T[:, :, a2, None, :]
        rx += w[None, None, :, a2] * r[:, :, a2, None]
    return Tx, rx


def run_agent(
    mdp: FiniteMDP,
    agent: LockstepAgent,
    env_seeds,
    *,
    n_steps: int,
    reset_every: int = 30,
    record_every: int = 10,
    gamma: float = GAMMA,
    change_at: int | None = None,
    T_after=None,
    engine: str = "auto",
) -> dict:
    """Simulate the agent's R runs for ``n_steps`` steps; return the recorded curves.

    ``T_after`` (S, A, S) or (R, S, A, S) replaces the true dynamics from step ``change_at`` on.
    Returns ``{"steps": (K,), "model_error": (R, K), "agent_error": (R, K), "v_star": (R, K)}``
    with records at steps 0, record_every, ... and at the last step. ``engine``: "auto"
    (default), "compiled" or "python" (:mod:`zeta_theory.rl.engine`; the same runs either way):
    how the steps run; the agent's own ``engine`` says how its planner runs.
    """
    R, S, A = agent.n_runs, mdp.n_states, mdp.n_actions
    if (agent.n_states, agent.n_actions) != (S, A):
        raise ValueError(f"agent of shape {(agent.n_states, agent.n_actions)} does not match the MDP {(S, A)}")
    n_steps = check_int(n_steps, "steps", low=1)
    reset_every = check_int(reset_every, "reset_every", low=1)
    record_every = check_int(record_every, "record_every", low=1)
    env = RunStreams(env_seeds)
    if len(env) != R:
        raise ValueError(f"env_seeds has {len(env)} seeds for {R} runs")
    ri = np.arange(R)
    start = mdp.start
    arrival = mdp.reward_on_arrival
    if (agent.reward_kind == "arrival") != arrival:
        raise ValueError(f"agent reward_kind={agent.reward_kind!r} does not match R of shape {mdp.R.shape}")
    R_state = mdp.R

    def set_true(T):
        T = np.broadcast_to(np.asarray(T, dtype=np.float64), (R, S, A, S))
        r = expected_rewards(T, R_state, "arrival" if arrival else "state_action")
        opt = policy_iteration(T, r, gamma)
        return T, transition_cdf(T), r, opt.V[:, start]

    T_true, cdf, r_true, v_star = set_true(mdp.T)
    steps = list(range(0, n_steps, record_every)) + [n_steps]
    K = len(steps)
    model_err = np.empty((R, K))
    agent_err = np.empty((R, K))
    vstar_rec = np.empty((R, K))
    rec = 0
    states = np.full(R, start, dtype=np.intp)

    # the policies are evaluated in the true model by kept inverses, rank-one updates per changed
    # state (zeta_theory.rl._compiled.eval_update, the same kernel in both engines, so the same
    # bits, whatever the planner); without numba, or for an agent whose acting policy is not
    # LockstepAgent's epsilon-greedy one, by a solve where they changed
    kept = standard_acting_policy(agent) and compiled_available()  # (may import numba: a run starts)
    key_m, key_a = np.zeros((R, S), dtype=np.intp), np.zeros((R, S), dtype=np.intp)
    known = np.zeros(R, dtype=np.bool_)  # per run: evaluated since the true model was set
    ev_m, ev_a = kept_evaluations(R, S, A), kept_evaluations(R, S, A)

    def true_arrays(eps):
        Tc, rc = as_c64(T_true), as_c64(r_true)
        return Tc, rc, *_mixture(Tc, rc, eps)

    # the python loop's true arrays and the epsilon they were mixed with (a strategy of its own may
    # change its epsilon between records: the mixtures are then rebuilt)
    arrays: list = [None, None]

    # values at the start state of the last evaluated policies, per run (agents not kept): a run
    # whose policy did not change since the last record (and the true model neither) keeps its value
    last: dict[str, list[Any]] = {"model": [None, None], "agent": [None, None]}

    def value_at_start(kind, key, policy):
        prev_key, val = last[kind]
        todo = ri if prev_key is None else np.flatnonzero((key != prev_key).any(axis=-1))
        if prev_key is None:
            val = np.empty(R)
        if todo.size:
            val[todo] = policy_evaluation(T_true[todo], r_true[todo], policy[todo], gamma)[:, start]
        last[kind] = [key.copy(), val]
        return val

    def record(j):
        pm = agent.greedy_model_policy()
        if kept:
            # deliberately lazy: the compiled module imports numba (kept: it is available)
            from zeta_theory.rl._compiled import eval_update  # lazy: loads numba, only for a compiled run

            eps = float(agent.strategy.epsilon)
            if arrays[0] is None or eps != arrays[1]:
                arrays[0], arrays[1] = true_arrays(eps), eps
                known[:] = False
            Tc, rc, Tx, rx = arrays[0]
            eval_update(Tc, rc, np.ascontiguousarray(pm, dtype=np.intp), key_m, known, float(gamma), ev_m)
            eval_update(Tx, rx, np.ascontiguousarray(agent.policy, dtype=np.intp), key_a, known, float(gamma), ev_a)
            known[:] = True
            model_err[:, j] = v_star - ev_m.V[:, start]
            agent_err[:, j] = v_star - ev_a.V[:, start]
        else:
            model_err[:, j] = v_star - value_at_start("model", pm, pm)
            agent_err[:, j] = v_star - value_at_start("agent", agent.policy, agent.acting_policy())
        vstar_rec[:, j] = v_star

    if use_compiled(engine, agent):
        # the same loop in compiled segments, split where the true model changes
        run = CompiledRun(agent, model=True)
        valid = np.zeros(1, dtype=np.bool_)
        loop = LoopState(
            states, np.asarray(steps, dtype=np.int64), np.zeros(1, dtype=np.int64), reset_every, int(start)
        )
        out = Records(model_err, agent_err, vstar_rec)
        R_arr = as_c64(R_state)

        def true_model():
            Tc, rc, Tx, rx = true_arrays(float(agent.strategy.epsilon))
            # the metric's discount is run_agent's gamma, which may differ from the agent's
            mc = MetricModel(
                Tt=Tc, rt=rc, Tmix=Tx, rmix=rx, v_star=as_c64(v_star), start=int(start), key_m=key_m, key_a=key_a,
                valid=valid, ev_m=ev_m, ev_a=ev_a, gamma=float(gamma),
            )  # fmt: skip
            return mc, as_c64(cdf)

        mc, cdf_c = true_model()
        t = 0
        try:  # an interrupt lands between segments: the agent is handed back as of the last one
            while t < n_steps:
                if change_at is not None and T_after is not None and t == change_at:
                    T_true, cdf, r_true, v_star = set_true(T_after)
                    valid[0] = False
                    mc, cdf_c = true_model()
                t1 = min(n_steps, t + SEGMENT_STEPS)
                if change_at is not None and T_after is not None and t < change_at < t1:
                    t1 = change_at
                run.experiment_segment(t, t1, t1 == n_steps, mc, env.take(t1 - t), cdf_c, R_arr, loop, out)
                t = t1
        finally:
            run.close()
        return {"steps": np.asarray(steps), "model_error": model_err, "agent_error": agent_err, "v_star": vstar_rec}
    for t in range(n_steps):
        if change_at is not None and T_after is not None and t == change_at:
            T_true, cdf, r_true, v_star = set_true(T_after)
            last = {"model": [None, None], "agent": [None, None]}
            arrays[0] = None  # the next record mixes the new model and evaluates from scratch
        if t == steps[rec]:
            record(rec)
            rec += 1
        if t > 0 and t % reset_every == 0:
            states[:] = start
        a = agent.act(states)
        u = env.next()
        s_next = sample_successors(cdf, states, a, u)
        agent.observe(states, a, s_next, R_state[s_next] if arrival else R_state[states, a])
        states = s_next
    record(rec)
    return {"steps": np.asarray(steps), "model_error": model_err, "agent_error": agent_err, "v_star": vstar_rec}


def _informative_prior(T, scale):
    return scale * np.asarray(T)


#: options of :class:`LockstepAgent` that a per-agent parameter dict may set (the rest of the dict
#: goes to the agent's strategy)
AGENT_OPTIONS = ("optimism", "unvisited_model", "never_tried")
_STRATEGIES = {"epsilon-greedy": EpsilonGreedy, "R-MAX": RMax, "BEB": BEB, "zeta-R-MAX": ZetaRMax, "zeta-EB": ZetaEB}
#: per-agent keys that the experiments turn into strategy arguments themselves
_DERIVED = {"R-MAX": ("m_other", "m_noisy"), "BEB": ("prior_scale",)}
#: strategy arguments the experiments set (from the derived keys): not settable per agent
_SET_BY_EXPERIMENT = {"R-MAX": ("m", "prior"), "BEB": ("prior",)}


def _strategy(name, kw):
    try:
        return _STRATEGIES[name](**kw)
    except TypeError as e:  # an unknown key: name the agent and what it accepts
        allowed = sorted(
            (
                {f.name for f in dataclasses.fields(_STRATEGIES[name]) if f.init}
                | set(AGENT_OPTIONS)
                | set(_DERIVED.get(name, ()))
            )
            - set(_SET_BY_EXPERIMENT.get(name, ()))
        )
        raise ValueError(f"parameters {sorted(kw)} of agent {name!r}: {e}; allowed: {allowed}") from None


def experiment_agents(cfg: ExperimentConfig, mdp: FiniteMDP, seeds, params=None) -> dict:
    """The agents of ``cfg.experiment`` as ``{name: LockstepAgent}``, with per-run parameters.

    ``params`` maps agent names to parameter dicts merged into :data:`AGENT_PARAMS` (a partial
    dict overrides only its keys). Keys other than the derived ones below go to the agent's
    strategy (for instance ``negative``, ``before_k``, ``margin``, ``bayesian`` of the zeta agents,
    ``bonus_count`` of BEB, ``count_prior`` of R-MAX: whether experiment 2's prior counts as visits,
    default True) or, for :data:`AGENT_OPTIONS`, to :class:`LockstepAgent`; an unknown key, or one
    the experiment sets itself (R-MAX's ``m`` and ``prior``, BEB's ``prior``: give ``m_other``,
    ``m_noisy``, ``prior_scale``), raises ValueError.

    Experiment 1 and 3: BEB gets the informative prior ``prior_scale * T`` (T before any change),
    R-MAX thresholds ``m_noisy`` on the noisier cells (:func:`zeta_theory.rl.gridworld.noisier_cells`:
    the labelled noisy cells, unless their rows are the less noisy ones) and ``m_other`` elsewhere.
    Experiment 2 (``cfg.wrong_prior``, :data:`WRONG_PRIORS`): in each run, BEB's and R-MAX's prior
    pseudo-counts are i.i.d. uniform between the lowest and highest entries of the informative
    prior, on every successor (``"every"``, the paper's words read literally: the prior may put mass on
    cells a move cannot reach, and its totals exceed R-MAX's thresholds, so R-MAX treats every pair
    as known from the start) or only on the informative prior's support (``"support"``: the
    successors the true model can reach, the cell and its neighbours on the grid; lowest and
    highest taken over the support; 0 elsewhere); R-MAX counts them as visits ("translated to
    counts"), and R-MAX's thresholds are uniform integers between the lowest and highest
    informative thresholds. ``"thresholds"`` (the published replication's reading): R-MAX gets only
    the random thresholds (no pseudo-counts), BEB the random prior on every successor. The zeta
    agents and epsilon-greedy get no knowledge.
    """
    unknown = set(params or {}) - set(AGENT_NAMES)
    if unknown:
        raise ValueError(f"params has agents {sorted(unknown)}; allowed: {list(AGENT_NAMES)}")
    for name, p in (params or {}).items():
        fixed = sorted(set(p) & set(_SET_BY_EXPERIMENT.get(name, ())))
        if fixed:
            raise ValueError(
                f"parameters {fixed} of agent {name!r} are set by the experiment; give {list(_DERIVED[name])} instead"
            )
    params = {name: {**AGENT_PARAMS[name], **(params or {}).get(name, {})} for name in AGENT_NAMES}
    S, A = mdp.n_states, mdp.n_actions
    R = cfg.n_runs
    agent_seeds = [s[1] for s in seeds]
    base: dict[str, Any] = dict(
        gamma=cfg.gamma,
        seeds=agent_seeds,
        r_max=float(max(mdp.R.max(), 0.0) or 1.0),
        planner=cfg.planner,
        # the planner's engine: numpy with engine="python", else compiled where it can run
        engine="python" if cfg.engine == "python" else "auto",
        replan_every=cfg.replan_every,
        reward_kind="arrival" if mdp.reward_on_arrival else "state_action",
        ties=cfg.ties,
    )
    p_rm, p_beb = params["R-MAX"], params["BEB"]
    m_inf = np.full((S, A), float(p_rm["m_other"]))
    m_inf[noisier_cells(mdp)] = float(p_rm["m_noisy"])
    prior_inf = _informative_prior(mdp.T, p_beb["prior_scale"])
    if cfg.experiment == 2:
        support = prior_inf > 0 if cfg.wrong_prior == "support" else np.ones(prior_inf.shape, bool)
        lo, hi = float(prior_inf[support].min()), float(prior_inf[support].max())
        m_lo, m_hi = int(m_inf.min()), int(m_inf.max())
        priors = np.empty((R, S, A, S))
        m_rand = np.empty((R, S, A))
        for i, s in enumerate(seeds):
            g = np.random.default_rng(s[2])
            priors[i] = np.where(support, g.uniform(lo, hi, size=(S, A, S)), 0.0)
            m_rand[i] = g.integers(m_lo, m_hi + 1, size=(S, A))
        # count_prior: RMax's default (True) or the user's; the replication's reading gives R-MAX no prior
        rm_kw: dict[str, Any] = {"m": m_rand} if cfg.wrong_prior == "thresholds" else {"m": m_rand, "prior": priors}
        beb_prior = priors
    else:
        rm_kw, beb_prior = {"m": m_inf}, prior_inf
    out = {}
    for name in cfg.agents:
        kw = {k: v for k, v in params[name].items() if k not in _DERIVED.get(name, ())}
        agent_kw = {k: kw.pop(k) for k in AGENT_OPTIONS if k in kw}
        if name == "R-MAX":
            kw = {**kw, **rm_kw}
        elif name == "BEB":
            kw = {"model": cfg.beb_model, **kw, "prior": beb_prior}
        elif name in ("zeta-R-MAX", "zeta-EB"):
            kw = {"k": cfg.k, **kw}
        out[name] = LockstepAgent(S, A, _strategy(name, kw), **base, **agent_kw)
    return out


def _change(cfg, mdp, seeds):
    if cfg.experiment != 3:
        return None, None
    T_after = np.empty((cfg.n_runs,) + mdp.T.shape)
    states = []
    fn = change_one_path_state if cfg.change == "one" else change_all_path_states
    for i, s in enumerate(seeds):
        g = np.random.default_rng(s[3])
        if cfg.change_states is None:
            T_after[i], st = fn(mdp, g, gamma=cfg.gamma)
        else:  # an explicit change set (e.g. the published replication's list)
            bad = [x for x in cfg.change_states if x >= mdp.n_states]
            if bad:
                raise ValueError(f"change_states={list(cfg.change_states)} must lie in 0..{mdp.n_states - 1}")
            cand = list(cfg.change_states)
            st = [int(cand[g.integers(len(cand))])] if cfg.change == "one" else cand
            T_after[i] = permute_state_actions(mdp.T, st, g)
        states.append(st)
    return T_after, states


def run_one(cfg: ExperimentConfig, mdp: FiniteMDP, agent_name: str, seed: int, params=None) -> dict:
    """One agent of one experiment (all runs in lockstep): curves, timing and parameters."""
    cfg = ExperimentConfig(**{**asdict(cfg), "agents": (agent_name,)})
    seeds = run_seeds(seed, cfg.experiment, cfg.n_runs)
    if cfg.engine != "python":
        compiled_available()  # numba's import (once a process) is not the agents' work: before their timer
    # the agents' time: their set-up (priors, first plans, experiment 3's change), their runs and
    # the check of their final policies
    t0 = time.perf_counter()
    c0 = time.process_time()
    agent = experiment_agents(cfg, mdp, seeds, params)[agent_name]
    T_after, changed = _change(cfg, mdp, seeds)
    unk0 = agent.strategy.unknown(agent)
    res = run_agent(
        mdp,
        agent,
        [s[0] for s in seeds],
        n_steps=cfg.n_steps,
        reset_every=cfg.reset_every,
        record_every=cfg.record_every,
        gamma=cfg.gamma,
        change_at=cfg.change_at if cfg.experiment == 3 else None,
        T_after=T_after,
        engine=cfg.engine,
    )
    optimal = final_policy_optimal(mdp, agent, cfg.gamma, T_after)
    res["seconds"] = time.perf_counter() - t0
    res["cpu_seconds"] = time.process_time() - c0
    res["params"] = agent.params()
    res["changed_states"] = changed
    res["n_plans"] = agent.n_plans
    # evidence of what the setup decides (per run): pairs known at step 0 and at the end (agents with
    # a knownness), pairs never tried by the end, and the value random actions alone cost
    S, A = mdp.n_states, mdp.n_actions
    res["n_pairs"] = S * A
    res["untried_at_end"] = (agent.n == 0).reshape(agent.n_runs, -1).sum(axis=1)
    if unk0 is not None:
        unk1 = agent.strategy.unknown(agent)
        res["known_at_start"] = (~unk0).reshape(agent.n_runs, -1).sum(axis=1)
        res["known_at_end"] = (~unk1).reshape(agent.n_runs, -1).sum(axis=1)
    res["final_policy_optimal"] = optimal
    eps = agent.strategy.epsilon
    res["random_action_floor"] = random_action_floor(mdp, eps, cfg.gamma) if eps > 0 else 0.0
    res["epsilon_soft_floor"] = epsilon_soft_floor(mdp, eps, cfg.gamma) if eps > 0 else 0.0
    return res


def final_policy_optimal(mdp: FiniteMDP, agent: LockstepAgent, gamma: float = GAMMA, T_final=None) -> np.ndarray:
    """Per run: whether the agent's greedy policy of the learned model is optimal in every state of
    the true model (``T_final``, (S, A, S) or (R, S, A, S); default ``mdp.T``): each state's action
    reaches the optimal value there, ``Q*(s, pi(s)) >= V*(s) - 1e-9 (1 + |V*(s)|)`` (ties among
    optimal actions count as optimal)."""
    R = agent.n_runs
    T = np.broadcast_to(np.asarray(mdp.T if T_final is None else T_final, dtype=np.float64), (R, *mdp.T.shape))
    r = expected_rewards(T, mdp.R, "arrival" if mdp.reward_on_arrival else "state_action")
    opt = policy_iteration(T, r, gamma)
    Q = bellman_q(T, r, opt.V, gamma)
    pi = agent.greedy_model_policy()
    q_pi = np.take_along_axis(Q, pi[..., None], axis=-1)[..., 0]
    return np.all(q_pi >= opt.V - 1e-9 * (1.0 + np.abs(opt.V)), axis=-1)


def random_action_floor(mdp: FiniteMDP, epsilon: float, gamma: float = GAMMA) -> float:
    """``V*(s_I) - V^pi(s_I)`` in ``mdp`` for the policy that acts optimally w.p. ``1 - epsilon`` and
    uniformly at random otherwise: the error random actions alone put under an epsilon-greedy agent's
    acting policy, however well it has learned (the optimal policy's error once mixed with random
    actions; the best epsilon-soft policy, optimal for the mixed model, can do slightly better:
    :func:`epsilon_soft_floor`)."""
    epsilon = check_real(epsilon, "epsilon", low=0.0, high=1.0)
    opt = mdp.solve(gamma)
    S, A = mdp.n_states, mdp.n_actions
    P = np.full((S, A), epsilon / A)
    P[np.arange(S), opt.policy] += 1.0 - epsilon
    r = expected_rewards(mdp.T, mdp.R, "arrival" if mdp.reward_on_arrival else "state_action")
    v = policy_evaluation(mdp.T, r, P, gamma)
    return float(opt.V[mdp.start] - v[mdp.start])


def epsilon_soft_floor(mdp: FiniteMDP, epsilon: float, gamma: float = GAMMA) -> float:
    """``V*(s_I) - max_pi V^pi(s_I)`` over the epsilon-soft policies (the chosen action w.p.
    ``1 - epsilon``, uniformly random otherwise): the least error any acting policy with ``epsilon``
    random actions can have; the optimal policy of the mixed model ``(1 - epsilon) T(s, a) +
    epsilon mean_b T(s, b)``. At most :func:`random_action_floor`."""
    epsilon = check_real(epsilon, "epsilon", low=0.0, high=1.0)
    opt = mdp.solve(gamma)
    r = expected_rewards(mdp.T, mdp.R, "arrival" if mdp.reward_on_arrival else "state_action")
    T_mix = (1.0 - epsilon) * mdp.T + epsilon * mdp.T.mean(axis=1, keepdims=True)
    r_mix = (1.0 - epsilon) * r + epsilon * r.mean(axis=1, keepdims=True)
    best = policy_iteration(T_mix, r_mix, gamma)
    return float(opt.V[mdp.start] - best.V[mdp.start])


def summarize(curves: np.ndarray) -> dict:
    """Mean, standard deviation (ddof=1) and standard error across runs (axis 0)."""
    R = curves.shape[0]
    sd = curves.std(axis=0, ddof=1) if R > 1 else np.zeros(curves.shape[1:])
    return {"mean": curves.mean(axis=0), "std": sd, "stderr": sd / np.sqrt(R)}


def run_experiment(cfg: ExperimentConfig, mdp: FiniteMDP | None = None, seed: int = 0, params=None) -> dict:
    """All agents of one experiment, serially (see ``verify.cli.experiments`` for parallel runs)."""
    mdp = make_gridworld() if mdp is None else mdp
    return {name: run_one(cfg, mdp, name, seed, params) for name in cfg.agents}


def fit_parameters(
    agent_name: str,
    grid: dict,
    *,
    experiment: int = 1,
    n_runs: int = 10,
    n_steps: int = 1500,
    seed: int = 12345,
    mdp: FiniteMDP | None = None,
) -> list[dict]:
    """Grid search of one agent's parameters on one experiment: the score is the mean policy value
    error (model metric) over all recorded steps (area under the curve, lower is better). The seed
    is separate from the evaluation seeds. Returns one row per grid point, best first."""

    mdp = make_gridworld() if mdp is None else mdp
    keys = sorted(grid)
    rows = []
    for values in itertools.product(*(grid[k] for k in keys)):
        p = dict(AGENT_PARAMS[agent_name], **dict(zip(keys, values)))
        cfg = ExperimentConfig(experiment=experiment, n_runs=n_runs, n_steps=n_steps)
        res = run_one(cfg, mdp, agent_name, seed, {agent_name: p})
        rows.append(
            {
                "agent": agent_name,
                **p,
                "score": float(res["model_error"].mean()),
                "final": float(res["model_error"][:, -1].mean()),
            }
        )
    rows.sort(key=lambda r: r["score"])
    return rows


#: ``zeta-verify experiments --preset replication``: the settings and readings of the published
#: replication (Chartouny, Nadal, Khamassi, ReScience C; its ``main.py``, ``agents.py`` and
#: ``generation_env.py``) where they differ from the defaults. Its parameters (AGENT_PARAMS), run
#: length, resets, k and gamma are already the defaults, and so are its R-MAX optimism (eq. 2's
#: reward replacement) and its optimistic initial values of never-tried pairs. ``config``:
#: experiment 2 read as random R-MAX thresholds without pseudo-counts; its metric stride of 50
#: steps and its "last 500 steps" window; its experiment-3 change set (its list of optimal-path
#: states, which holds the goal 14 and not the cell 10). ``agent_params``: a negative zeta floored
#: at 0.001 (its ``max(LP, 0.001)``); a never-tried pair's mean model uniform over all states (its
#: initial ``tSAS``, which its learned-model policy of the metric plans on; under the default
#: optimistic initial values the agents' own plans never use that row).
REPLICATION_PRESET: dict[str, dict[str, Any]] = {
    "config": {
        "wrong_prior": "thresholds",
        "record_every": 50,
        "final_window_fraction": 500 / 3000,
        "change_states": (0, 5, 15, 16, 17, 18, 19, 14),
        "ties": "random",  # its value iteration breaks ties at random
        "beb_model": "sample",  # its BEB draws each visited pair's row from the Dirichlet posterior
    },
    "agent_params": {
        "epsilon-greedy": {"unvisited_model": "uniform"},
        "R-MAX": {"unvisited_model": "uniform"},
        "BEB": {"unvisited_model": "uniform"},
        "zeta-R-MAX": {"negative": "floor", "unvisited_model": "uniform"},
        "zeta-EB": {"negative": "floor", "unvisited_model": "uniform"},
    },
}
