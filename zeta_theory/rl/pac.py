"""Lemma 4 measured: the sample complexity of R-MAX-style agents on random MDPs.

PAC-MDP (paper Section 2, after Kakade 2003): the *sample complexity* of an agent is the number of
time steps ``t`` at which its current policy ``pi_t`` is not eps-optimal at the current state,

    V^{pi_t}(s_t) < V*(s_t) - eps,

both values exact in the *true* MDP (a run's policy values are updated only when its policy
changed: one rank-one update of the kept inverse of ``I - gamma P_pi`` per state whose action
changed, as :func:`zeta_theory.rl.experiments.run_agent` keeps its evaluations; batched linear
solves where numba is missing). Lemma 4 says zeta-R-MAX with a Dirichlet learner has, for some threshold
``m``, a sample complexity polynomial in ``|S|`` and ``|A|`` (with probability ``1 - delta``).
This module runs the measurement; the verdict rules (fits, level-off, known-implies-accurate) live
in ``verify.claims.lemma4``.

Everything here is plain computation; every choice is a named parameter with a documented default:

* **MDPs** (:func:`pac_mdp`): :func:`zeta_theory.rl.mdp.random_mdp` with ``n_successors =
  min(S, MAX_SUCCESSORS)`` (5) successors per row drawn uniformly without replacement and
  ``Dirichlet(CONCENTRATION)`` (1.0) probabilities over them; state rewards ``U[0, 1]`` received
  on arrival; start state 0. An instance is kept only if its support graph is strongly connected
  (the MDP is communicating; :func:`is_communicating`); otherwise it is redrawn from the same
  generator (the number of draws is recorded in ``mdp.meta["draws"]``).
* **combination locks** (:func:`combination_lock`, ``family="combination-lock"``): the family
  on which the saboteur :class:`zeta_theory.rl.agents.RandomWalkAgent` needs ``~A^S`` steps.
* **gamma** = :data:`GAMMA` (0.9); **eps** = :data:`EPS_FRACTION` (0.1) times ``1/(1-gamma)``, the
  range of values (rewards lie in [0, 1]): eps = 1.0.
* **horizon** (:func:`horizon_for`): ``max(MIN_HORIZON, HORIZON_PER_PAIR * S * A)`` steps
  (defaults 2000 and 100: five times R-MAX's ``m`` = 20 visits per pair, for the travel between
  them and zeta-R-MAX's re-exploration),
  one continuing episode from the start state, no resets (the PAC-MDP setting).
* **level-off** (:func:`late_increase`): per run, the share of the final count added during the
  last :data:`LATE_FRACTION` (25 %) of the horizon; a run has levelled off when that share is at
  most :data:`LEVEL_TOL` (0.05) -- a count still growing at a constant rate would have 25 %.
  A run whose final count is zero has levelled off trivially.
* **known events**: each time a visited pair turns from unknown to known, ``||T_hat(s,a) -
  T(s,a)||_1``, its count, the run and the step are recorded (both agents; R-MAX's are a
  reference).

Seeds (common random numbers): instance ``i`` of size ``(S, A)`` uses
``SeedSequence(seed, spawn_key=(S, A, i))``; its first child draws the MDP, child ``1 + r`` is run
``r``'s pair ``(env, agent)``. Every agent sees the same MDPs and the same environment streams, and
nothing depends on how tasks are distributed over workers.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from zeta_theory.estimators import margin_factor
from zeta_theory.rl._compiled import PacArrays, PacEvents
from zeta_theory.rl.agents import LockstepAgent, RandomWalkAgent, RMax, RunStreams, ZetaRMax
from zeta_theory.rl.backends import compiled_available, resolve
from zeta_theory.rl.engine import SEGMENT_STEPS, CompiledRun, as_c64, use_compiled
from zeta_theory.rl.experiments import kept_evaluations
from zeta_theory.rl.mdp import FiniteMDP, random_mdp
from zeta_theory.rl.planning import _policy_values, policy_iteration
from zeta_theory.validation import as_rng, check_choice, check_int, check_real

__all__ = [
    "AGENTS",
    "ALL_AGENTS",
    "CONCENTRATION",
    "DEFAULT_AGENT_PARAMS",
    "EPS_FRACTION",
    "FAMILIES",
    "GAMMA",
    "HORIZON_PER_PAIR",
    "LATE_FRACTION",
    "LEVEL_TOL",
    "MAX_SUCCESSORS",
    "MIN_HORIZON",
    "N_CHECKPOINTS",
    "PACRun",
    "accuracy_eps",
    "combination_lock",
    "horizon_for",
    "instance_seeds",
    "is_communicating",
    "late_increase",
    "levelled_off",
    "make_agent",
    "make_mdp",
    "measure_sample_complexity",
    "pac_mdp",
    "phase_point",
    "row_varentropies",
    "run_instance",
    "zeta_floors",
]

GAMMA = 0.9
EPS_FRACTION = 0.1
CONCENTRATION = 1.0
MAX_SUCCESSORS = 5
HORIZON_PER_PAIR = 100
MIN_HORIZON = 2000
LATE_FRACTION = 0.25
LEVEL_TOL = 0.05
N_CHECKPOINTS = 100

AGENTS = ("zeta-R-MAX", "R-MAX")
#: Every agent :func:`make_agent` builds: the two of the sweep and the saboteur ``"random-walk"``
#: (:class:`zeta_theory.rl.agents.RandomWalkAgent`), whose sample complexity is exponential in |S|
#: on combination locks; the checks must report it as failing.
ALL_AGENTS = AGENTS + ("random-walk",)
#: MDP families of the sweep: :func:`pac_mdp` and :func:`combination_lock`.
FAMILIES = ("random", "combination-lock")

#: Agent parameters of the sample-complexity sweep. R-MAX: m = 20 visits. zeta-R-MAX: k = 10,
#: alpha = Phi^{-1}(0.9) = 1.2816 (delta = 0.1, docs/choices.md §2), threshold m = 2.0 (the
#: published replication's zeta-R-MAX threshold; above the margin floor alpha * sqrt(varentropy)
#: of every row of the instances measured, see :func:`zeta_floors`; the phase diagram maps the
#: other choices), learner pseudo-count 0.01, negative zeta clipped at 0, a pair with n <= k unknown.
DEFAULT_AGENT_PARAMS: dict[str, dict[str, Any]] = {
    "R-MAX": {"m": 20},
    "zeta-R-MAX": {"m": 2.0, "alpha": 1.2815515655446004, "k": 10, "learner_prior": 0.01},
    "random-walk": {"m": 1},
}


# ----------------------------------------------------------------------------------- MDPs
def is_communicating(T: np.ndarray) -> bool:
    """True when the support graph of ``T`` (an edge s -> s' if some action reaches s') is
    strongly connected: every state can reach every other, so every pair can be revisited."""

    from scipy.sparse import csr_matrix  # lazy: scipy.sparse is heavy, and only this check needs it
    from scipy.sparse.csgraph import connected_components  # lazy: scipy.sparse is heavy (as above)

    adj = csr_matrix((np.asarray(T) > 0).any(axis=1))
    n, _ = connected_components(adj, directed=True, connection="strong")
    return n == 1


def pac_mdp(
    n_states: int,
    n_actions: int,
    *,
    rng=None,
    concentration: float = CONCENTRATION,
    max_successors: int = MAX_SUCCESSORS,
    max_draws: int = 1000,
) -> FiniteMDP:
    """A communicating random MDP of the sweep (see the module docstring); redrawn until its
    support graph is strongly connected (at most ``max_draws`` draws, else ValueError)."""
    S = check_int(n_states, "n_states", low=1)
    A = check_int(n_actions, "n_actions", low=1)
    concentration = check_real(concentration, "concentration", low=0.0, low_open=True)
    K = min(S, check_int(max_successors, "max_successors", low=1))
    max_draws = check_int(max_draws, "max_draws", low=1)
    gen = as_rng(rng)
    for draw in range(1, max_draws + 1):
        mdp = random_mdp(S, A, concentration=concentration, n_successors=K, reward="state", rng=gen)
        if is_communicating(mdp.T):
            meta = {**mdp.meta, "draws": draw, "reward": "state, U[0, 1], on arrival", "start": 0}
            return FiniteMDP(mdp.T, mdp.R, 0, meta)
    raise ValueError(f"max_draws={max_draws} draws gave no communicating MDP for n_states={S}, n_actions={A}")


def combination_lock(n_states: int, n_actions: int, *, rng=None) -> FiniteMDP:
    """A combination lock of ``S`` states: in state ``s`` one action (drawn uniformly per state
    from ``rng``) moves to ``s + 1`` (the last state stays), every other action goes back to state
    0. Reward 1 on arriving in the last state, 0 elsewhere; start state 0. Deterministic and
    communicating. A uniformly random walk reaches the last state in about ``A^(S-1)`` steps; a
    directed explorer (R-MAX) in ``O(S^2 A)``."""
    S = check_int(n_states, "n_states", low=2)
    A = check_int(n_actions, "n_actions", low=1)
    gen = as_rng(rng)
    right = gen.integers(0, A, size=S)
    T = np.zeros((S, A, S))
    T[:, :, 0] = 1.0
    for s in range(S):
        T[s, right[s], 0] = 0.0
        T[s, right[s], min(s + 1, S - 1)] = 1.0
    R = np.zeros(S)
    R[-1] = 1.0
    meta = {"family": "combination-lock", "right_actions": right.tolist(), "reward": "1 on arriving in S-1", "start": 0}
    return FiniteMDP(T, R, 0, meta)


def make_mdp(family: str, n_states: int, n_actions: int, *, rng=None) -> FiniteMDP:
    """An instance of ``family`` (:data:`FAMILIES`): :func:`pac_mdp` or :func:`combination_lock`."""
    family = check_choice(family, "family", FAMILIES)
    return (pac_mdp if family == "random" else combination_lock)(n_states, n_actions, rng=rng)


def row_varentropies(T: np.ndarray) -> np.ndarray:
    """``Var_p[-log p]`` of every row ``p = T[s, a]`` (S, A): the limit of nu as n grows."""
    T = np.asarray(T, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        lp = np.where(T > 0, np.log(np.where(T > 0, T, 1.0)), 0.0)
    H = -(T * lp).sum(-1)
    return (T * (lp + H[..., None]) ** 2).sum(-1)


def zeta_floors(T: np.ndarray, alpha: float, margin: str = "paper") -> np.ndarray:
    """The asymptotic floor of zeta per pair, ``alpha * sqrt(varentropy)`` (``sqrt(2 varentropy)``
    with ``margin="eq12"``): zeta_hat -> 0 and nu -> varentropy, so a pair whose floor exceeds the
    threshold ``m`` is predicted never to become known for large n."""
    alpha = check_real(alpha, "alpha", low=0.0)
    return alpha * np.sqrt(margin_factor(margin) * row_varentropies(T))


def horizon_for(n_states: int, n_actions: int, *, per_pair: int = HORIZON_PER_PAIR, minimum: int = MIN_HORIZON) -> int:
    """``max(minimum, per_pair * S * A)`` steps."""
    S = check_int(n_states, "n_states", low=1)
    A = check_int(n_actions, "n_actions", low=1)
    return max(check_int(minimum, "minimum", low=1), check_int(per_pair, "per_pair", low=1) * S * A)


# ----------------------------------------------------------------------------------- level-off
def late_increase(curve: np.ndarray, steps: np.ndarray, *, late_fraction: float = LATE_FRACTION) -> np.ndarray:
    """Share of the final count added over the last ``late_fraction`` of the horizon, per run.

    ``curve`` (R, K) is the cumulative count at ``steps`` (K,), increasing, the last being the
    horizon. Returns ``(C(H) - C((1 - late_fraction) H)) / C(H)`` (0 where ``C(H) = 0``), reading
    the count at the last checkpoint not after ``(1 - late_fraction) H``.
    """
    curve = np.atleast_2d(np.asarray(curve, dtype=np.float64))
    steps = np.asarray(steps)
    if steps.ndim != 1 or steps.size != curve.shape[-1] or steps.size < 2:
        raise ValueError(
            f"steps of shape {steps.shape} must be one-dimensional, match curve's last axis "
            f"{curve.shape[-1]} and hold at least 2 checkpoints"
        )
    if np.any(np.diff(steps) <= 0):
        raise ValueError("steps must be strictly increasing")
    late_fraction = check_real(late_fraction, "late_fraction", low=0.0, high=1.0, low_open=True, high_open=True)
    if np.any(np.diff(curve, axis=-1) < 0):
        raise ValueError("curve must be a cumulative count (non-decreasing along its last axis)")
    H = steps[-1]
    j = int(np.searchsorted(steps, (1.0 - late_fraction) * H, side="right")) - 1
    j = max(j, 0)
    final = curve[:, -1]
    inc = final - curve[:, j]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(final > 0, inc / np.where(final > 0, final, 1.0), 0.0)


def levelled_off(
    curve: np.ndarray, steps: np.ndarray, *, late_fraction: float = LATE_FRACTION, tol: float = LEVEL_TOL
) -> np.ndarray:
    """Per run: the count added over the last ``late_fraction`` of the horizon is at most ``tol``
    times the final count (a count growing at a constant rate adds ``late_fraction`` of it)."""
    tol = check_real(tol, "tol", low=0.0, high=1.0)
    return late_increase(curve, steps, late_fraction=late_fraction) <= tol


# ----------------------------------------------------------------------------------- simulation
@dataclass
class PACRun:
    """Result of :func:`measure_sample_complexity` for R lockstep runs.

    ``steps`` (K,): checkpoints (the last is the horizon); ``curve`` (R, K): cumulative number of
    non-eps-optimal steps before each checkpoint; ``sample_complexity`` (R,): the final count;
    ``known_events``: one dict per unknown -> known change of a visited pair (run, step, s, a, n,
    l1 error); ``known_share`` (R,): share of pairs known at the end (``known_end`` (R, S, A):
    which); ``ever_known`` (R, S, A):
    pairs known at some step; ``n_evaluations``: number of (run) policy evaluations done.
    """

    steps: np.ndarray
    curve: np.ndarray
    sample_complexity: np.ndarray
    known_events: list = field(default_factory=list)
    known_share: np.ndarray | None = None
    known_end: np.ndarray | None = None
    ever_known: np.ndarray | None = None
    visits: np.ndarray | None = None
    n_evaluations: int = 0
    seconds: float = 0.0


def _values(T, r, policy, gamma, eye):
    """Exact V^pi in the one true MDP T (S, A, S) for deterministic policies (B, S)."""
    si = np.arange(policy.shape[-1])[None, :]
    return _policy_values(T[si, policy], r[si, policy], gamma, eye)


def _l1(x: np.ndarray) -> float:
    """``sum |x|`` added in index order (as the compiled engine adds it: the same bits)."""
    acc = 0.0
    for v in np.abs(x).tolist():
        acc += v
    return acc


def measure_sample_complexity(
    mdp: FiniteMDP,
    agent: LockstepAgent,
    env_seeds,
    *,
    horizon: int,
    gamma: float = GAMMA,
    eps: float | None = None,
    n_checkpoints: int = N_CHECKPOINTS,
    track_known: bool = True,
    engine: str = "auto",
) -> PACRun:
    """Run ``agent``'s R runs for ``horizon`` steps on ``mdp`` and count non-eps-optimal steps.

    At step t the agent's policy ``pi_t`` (planned from the data before t) and the state ``s_t``
    are scored with ``V^{pi_t}(s_t) < V*(s_t) - eps`` in the true MDP; then the agent acts, the
    environment samples ``s_{t+1}`` by inversion of run r's uniform stream and the agent learns.
    ``eps`` defaults to ``EPS_FRACTION / (1 - gamma)``. ``gamma`` must be the agent's. ``engine``:
    "auto" (default), "compiled" or "python" (:mod:`zeta_theory.rl.engine`; the same runs either way).
    """
    if not isinstance(mdp, FiniteMDP):
        raise TypeError(f"mdp={mdp!r} must be a FiniteMDP")
    if not isinstance(agent, LockstepAgent):
        raise TypeError(f"agent={agent!r} must be a LockstepAgent")
    S, A = mdp.n_states, mdp.n_actions
    if (agent.n_states, agent.n_actions) != (S, A):
        raise ValueError(f"agent of shape {(agent.n_states, agent.n_actions)} does not match the MDP {(S, A)}")
    if mdp.R.ndim != 1 or agent.reward_kind != "arrival":
        raise ValueError("mdp.R must be per state (received on arrival) and the agent's reward_kind 'arrival'")
    horizon = check_int(horizon, "horizon", low=2)
    gamma = check_real(gamma, "gamma", low=0.0, high=1.0, low_open=True, high_open=True)
    if abs(gamma - agent.gamma) > 1e-12:
        raise ValueError(f"gamma={gamma!r} must equal the agent's gamma={agent.gamma!r}")
    eps = accuracy_eps(gamma=gamma) if eps is None else check_real(eps, "eps", low=0.0, low_open=True)
    n_checkpoints = check_int(n_checkpoints, "n_checkpoints", low=2)
    if agent.strategy.epsilon > 0:
        raise ValueError("agent must act deterministically (strategy epsilon = 0)")
    R = agent.n_runs
    env = RunStreams(env_seeds)
    if len(env) != R:
        raise ValueError(f"env_seeds has {len(env)} seeds for {R} runs")
    t0 = time.perf_counter()
    T = np.asarray(mdp.T)
    r = mdp.r
    v_star = policy_iteration(T, r, gamma).V
    eye = np.eye(S)
    ri = np.arange(R)
    steps = np.unique(np.linspace(0, horizon, n_checkpoints + 1).round().astype(np.int64))[1:]
    curve = np.zeros((R, steps.size), dtype=np.int64)
    count = np.zeros(R, dtype=np.int64)
    # the policies' values in the true MDP are kept up to date by rank-one updates per changed
    # state (zeta_theory.rl._compiled.eval_update, the same kernel in both engines, so the same
    # bits; O(S^2) per changed state instead of a solve's O(S^3)); without numba, by solves
    kept = compiled_available()  # (may import numba: a run starts)
    Tc, rc = as_c64(T)[None], as_c64(r)[None]
    kept_ev = kept_evaluations(R, S, A)
    pol_prev = np.ascontiguousarray(agent.policy, dtype=np.intp).copy()
    if kept:
        # deliberately lazy: the compiled module imports numba (kept: it is available)
        from zeta_theory.rl._compiled import eval_update  # lazy: loads numba, only where it is available

        # the agent's gamma, as the compiled loop's (equal to gamma within 1e-12, checked above)
        g_eval = float(agent.gamma)
        eval_update(Tc, rc, pol_prev, pol_prev.copy(), np.zeros(R, dtype=np.bool_), g_eval, kept_ev)
        V_pi = kept_ev.V
        known = np.ones(R, dtype=np.bool_)
    else:
        V_pi = _values(T, r, pol_prev, gamma, eye)
    n_eval = R
    states = np.full(R, mdp.start, dtype=np.intp)
    thresh = v_star - eps
    unk = agent.strategy.unknown(agent)
    ever_known = None if unk is None else ~unk.copy()
    events: list[dict[str, Any]] = []
    ci = 0
    compiled = use_compiled(engine, agent)
    if compiled:  # the same loop in compiled segments
        run = CompiledRun(agent, model=False)
        track = track_known and unk is not None
        known_sa = np.zeros((R, S, A), dtype=bool) if ever_known is None else ever_known
        n_ev, ci_arr, n_ev_arr = np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64), np.array([n_eval])
        pm = PacArrays(
            Tt=Tc, rt=rc, thresh=as_c64(thresh), pol_prev=pol_prev, ev=kept_ev, n_below=count, states=states, ckpt=steps,
            ci=ci_arr, curve=curve, track=track, ever_known=known_sa, n_eval=n_ev_arr,
        )  # fmt: skip
        cdf = as_c64(mdp.cdf)[None]
        R_arr = as_c64(mdp.R)
        t = 0
        try:  # an interrupt lands between segments: the agent is handed back as of the last one
            while t < horizon:
                t1 = min(horizon, t + SEGMENT_STEPS)
                n_ev[0] = 0
                ev = PacEvents(ints=np.zeros((R * (t1 - t), 5), dtype=np.int64), l1=np.zeros(R * (t1 - t)), n=n_ev)
                run.pac_segment(t, t1, env.take(t1 - t), cdf, R_arr, pm, ev)
                n_new = int(n_ev[0])
                for (i, step, s_i, a_i, n_i), l1 in zip(ev.ints[:n_new].tolist(), ev.l1[:n_new].tolist()):
                    events.append({"run": i, "step": step, "s": s_i, "a": a_i, "n": n_i, "l1_error": l1})
                t = t1
        finally:
            run.close()
        n_eval = int(n_ev_arr[0])
    for t in range(0 if compiled else horizon):
        pol = agent.policy
        changed = np.nonzero((pol != pol_prev).any(axis=1))[0]
        if changed.size:
            if kept:  # a rank-one update per changed state of the changed runs (the others: none)
                eval_update(Tc, rc, np.ascontiguousarray(pol, dtype=np.intp), pol_prev, known, g_eval, kept_ev)
            else:
                V_pi[changed] = _values(T, r, pol[changed], gamma, eye)
                pol_prev[changed] = pol[changed]
            n_eval += changed.size
        count += V_pi[ri, states] < thresh[states]
        a = agent.act(states)
        u = env.next()
        s_next = mdp.sample_next(states, a, u)
        agent.observe(states, a, s_next, mdp.R[s_next])
        if track_known and unk is not None:
            # whether a strategy's unknown() is None depends on its settings, not on the data: unk is
            # not None, so neither is this
            unk_new = cast(np.ndarray, agent.strategy.unknown(agent))
            became = np.nonzero(unk[ri, states, a] & ~unk_new[ri, states, a])[0]
            for i in became:
                s_i, a_i = int(states[i]), int(a[i])
                events.append(
                    {
                        "run": int(i),
                        "step": t,
                        "s": s_i,
                        "a": a_i,
                        "n": int(agent.n[i, s_i, a_i]),
                        "l1_error": _l1(agent.T_hat[i, s_i, a_i] - T[s_i, a_i]),
                    }
                )
            ever_known |= ~unk_new
            unk = unk_new
        states = s_next
        while ci < steps.size and steps[ci] == t + 1:
            curve[:, ci] = count
            ci += 1
    final_unk = agent.strategy.unknown(agent)
    return PACRun(
        steps=steps,
        curve=curve,
        sample_complexity=count.copy(),
        known_events=events,
        known_share=None if final_unk is None else (~final_unk).reshape(R, -1).mean(-1),
        known_end=None if final_unk is None else ~final_unk,
        ever_known=ever_known,
        visits=agent.n.copy(),
        n_evaluations=int(n_eval),
        seconds=time.perf_counter() - t0,
    )


# ----------------------------------------------------------------------------------- agents, tasks
def make_agent(
    name: str,
    n_states: int,
    n_actions: int,
    seeds,
    *,
    gamma: float = GAMMA,
    params: dict | None = None,
    replan_every: int = 1,
    planner: str = "pi",
    engine: str = "auto",
) -> LockstepAgent:
    """``"R-MAX"``, ``"zeta-R-MAX"`` or the saboteur ``"random-walk"`` (:data:`ALL_AGENTS`) with
    :data:`DEFAULT_AGENT_PARAMS` updated by ``params``; r_max = 1 (the largest reward), optimism by
    the absorbing state, policy-iteration planner (``planner``, ``engine``: how it plans, see
    :class:`LockstepAgent`)."""
    name = check_choice(name, "agent", ALL_AGENTS)
    p = {**DEFAULT_AGENT_PARAMS[name], **(params or {})}
    common = dict(
        gamma=gamma,
        seeds=seeds,
        r_max=1.0,
        planner=planner,
        engine=engine,
        replan_every=replan_every,
        reward_kind="arrival",
        optimism="absorbing",  # the PAC analysis' construction (the agents' default is eq. 2's reward)
    )
    if name == "random-walk":
        return RandomWalkAgent(n_states, n_actions, **p, **common)
    strat = RMax(**p) if name == "R-MAX" else ZetaRMax(**p)
    return LockstepAgent(n_states, n_actions, strat, **common)


def accuracy_eps(eps_fraction: float = EPS_FRACTION, gamma: float = GAMMA) -> float:
    """The accuracy ``eps = eps_fraction / (1 - gamma)``: a fraction of the value range (rewards in [0, 1])."""
    eps_fraction = check_real(eps_fraction, "eps_fraction", low=0.0, low_open=True)
    gamma = check_real(gamma, "gamma", low=0.0, high=1.0, low_open=True, high_open=True)
    return eps_fraction / (1.0 - gamma)


def instance_seeds(seed: int, n_states: int, n_actions: int, instance: int, n_runs: int):
    """(mdp seed, [env seeds], [agent seeds]) of one instance (module docstring)."""
    ss = np.random.SeedSequence(seed, spawn_key=(int(n_states), int(n_actions), int(instance)))
    kids = ss.spawn(1 + n_runs)
    pairs = [k.spawn(2) for k in kids[1:]]
    return kids[0], [p[0] for p in pairs], [p[1] for p in pairs]


def _simulate(
    n_states,
    n_actions,
    instance,
    agent_name,
    params,
    *,
    seed,
    n_runs,
    gamma,
    eps_fraction,
    horizon,
    n_checkpoints=N_CHECKPOINTS,
    family="random",
    planner="pi",
    engine="auto",
):
    """Instance ``instance`` of size (S, A), the agent's ``n_runs`` lockstep runs on it, measured:
    ``(S, A, n_runs, eps, mdp, agent, PACRun)``; ``horizon`` may be a function of (S, A).
    ``planner`` and ``engine`` (:class:`LockstepAgent`, :mod:`zeta_theory.rl.engine`) change how
    fast, not what: the same runs (``engine`` sets how the steps run and how the agent plans)."""
    S = check_int(n_states, "n_states", low=2)
    A = check_int(n_actions, "n_actions", low=1)
    n_runs = check_int(n_runs, "n_runs", low=1)
    eps = accuracy_eps(eps_fraction, gamma)
    H = check_int(horizon(S, A) if callable(horizon) else horizon, "horizon", low=2)
    mdp_seed, env_seeds, agent_seeds = instance_seeds(seed, S, A, instance, n_runs)
    mdp = make_mdp(family, S, A, rng=np.random.default_rng(mdp_seed))
    planner, engine = resolve(planner, engine, where="pac")
    assert planner is not None
    # engine="python": python steps and the numpy planner; else the planner compiled where it can run
    agent_engine = "python" if engine == "python" else "auto"
    agent = make_agent(agent_name, S, A, agent_seeds, gamma=gamma, params=params, planner=planner, engine=agent_engine)
    res = measure_sample_complexity(
        mdp, agent, env_seeds, horizon=H, gamma=gamma, eps=eps, n_checkpoints=n_checkpoints, engine=engine
    )
    return S, A, n_runs, H, eps, mdp, agent, res


def run_instance(
    n_states: int,
    n_actions: int,
    instance: int,
    agent_name: str,
    *,
    seed: int = 0,
    n_runs: int = 4,
    gamma: float = GAMMA,
    eps_fraction: float = EPS_FRACTION,
    horizon_per_pair: int = HORIZON_PER_PAIR,
    min_horizon: int = MIN_HORIZON,
    params: dict | None = None,
    n_checkpoints: int = N_CHECKPOINTS,
    late_fraction: float = LATE_FRACTION,
    level_tol: float = LEVEL_TOL,
    family: str = "random",
    planner: str = "pi",
    engine: str = "auto",
) -> dict:
    """One task of the sweep: one agent's ``n_runs`` lockstep runs on instance ``instance`` of size
    (S, A) of the MDP ``family`` (:data:`FAMILIES`). Returns a plain dict (picklable, JSON-ready)
    with every parameter that ran (``planner`` and ``engine`` change only the speed: see
    :func:`_simulate`)."""
    S, A, n_runs, H, eps, mdp, agent, res = _simulate(
        n_states,
        n_actions,
        instance,
        agent_name,
        params,
        seed=seed,
        n_runs=n_runs,
        gamma=gamma,
        eps_fraction=eps_fraction,
        n_checkpoints=n_checkpoints,
        horizon=lambda S, A: horizon_for(S, A, per_pair=horizon_per_pair, minimum=min_horizon),
        family=family,
        planner=planner,
        engine=engine,
    )
    late = late_increase(res.curve, res.steps, late_fraction=late_fraction)
    out = {
        "n_states": S,
        "n_actions": A,
        "instance": int(instance),
        "agent": agent_name,
        "family": family,
        "seed": seed,
        "n_runs": n_runs,
        "horizon": H,
        "gamma": gamma,
        "eps": eps,
        "eps_fraction": float(eps_fraction),
        "late_fraction": late_fraction,
        "level_tol": level_tol,
        "params": agent.params(),
        "mdp_meta": dict(mdp.meta),
        "sample_complexity": res.sample_complexity.tolist(),
        "late_increase": late.tolist(),
        "levelled_off": (late <= level_tol).tolist(),
        "steps": res.steps.tolist(),
        "curve": res.curve.tolist(),
        "known_events": res.known_events,
        "known_share": None if res.known_share is None else res.known_share.tolist(),
        "n_evaluations": res.n_evaluations,
        "seconds": res.seconds,
    }
    if agent_name == "zeta-R-MAX":
        floors = zeta_floors(mdp.T, agent.strategy.alpha, agent.strategy.margin)
        out["floor_max"] = float(floors.max())
        out["share_floor_above_m"] = float((floors >= agent.strategy.m).mean())
    return out


def phase_point(
    m: float,
    alpha: float,
    *,
    n_states: int = 10,
    n_actions: int = 4,
    instance: int = 0,
    seed: int = 0,
    n_runs: int = 4,
    gamma: float = GAMMA,
    eps_fraction: float = EPS_FRACTION,
    horizon: int = 4000,
    k: int = 10,
    learner_prior: float = 0.01,
    planner: str = "pi",
    engine: str = "auto",
) -> dict:
    """One cell of the (m, alpha) phase diagram: zeta-R-MAX with threshold ``m`` and margin weight
    ``alpha`` on one instance. Returns, per pair, the predicted floor ``alpha*sqrt(varentropy)``
    and whether it was ever known and known at the end (in any run), the share of pairs ever known and known at the end,
    and the sample complexity of each run."""
    m = check_real(m, "m", low=0.0, low_open=True)
    alpha = check_real(alpha, "alpha", low=0.0)
    S, A, n_runs, horizon, eps, mdp, _agent, res = _simulate(
        n_states,
        n_actions,
        instance,
        "zeta-R-MAX",
        {"m": m, "alpha": alpha, "k": k, "learner_prior": learner_prior},
        seed=seed,
        n_runs=n_runs,
        gamma=gamma,
        eps_fraction=eps_fraction,
        horizon=horizon,
        planner=planner,
        engine=engine,
    )
    floors = zeta_floors(mdp.T, alpha)
    late = late_increase(res.curve, res.steps)
    return {
        "m": m,
        "alpha": alpha,
        "n_states": S,
        "n_actions": A,
        "instance": instance,
        "seed": seed,
        "n_runs": n_runs,
        "horizon": horizon,
        "gamma": gamma,
        "eps": eps,
        "k": k,
        "learner_prior": learner_prior,
        "floor": floors.tolist(),
        "ever_known_any_run": res.ever_known.any(axis=0).tolist(),
        "known_end_any_run": res.known_end.any(axis=0).tolist(),
        "known_end": res.known_end.tolist(),
        "visits": res.visits.astype(np.int64).tolist(),
        "ever_known_share": float(res.ever_known.mean()),
        "known_share_end": float(res.known_share.mean()),
        "predicted_known_share": float((floors < m).mean()),
        "min_visits": float(res.visits.min()),
        "sample_complexity": res.sample_complexity.tolist(),
        "late_increase": late.tolist(),
        "known_events": [{"run": e["run"], "n": e["n"], "l1_error": e["l1_error"]} for e in res.known_events],
        "seconds": res.seconds,
    }
