"""Run the agents on gymnasium environments with Discrete spaces that expose their model.

Toy-text environments (FrozenLake-v1, CliffWalking-v1, Taxi-v4 -- the ``-v0``/``-v3`` ids of older
gymnasium releases are the same models) publish their dynamics as ``env.unwrapped.P[s][a] =
[(prob, s_next, reward, terminated), ...]``. :func:`mdp_from_gym` turns that into a
:class:`~zeta_theory.rl.mdp.FiniteMDP` with state-action rewards ``R[s, a] = sum prob * reward``, in
which every state entered by a terminating transition is made absorbing with zero reward (the
episode ends there), so discounted values equal the expected discounted episode return.
:func:`run_gym` drives :class:`~zeta_theory.rl.agents.LockstepAgent` runs on real environment
instances (one per run, each seeded) and scores them exactly on that model.

gymnasium is an optional dependency (``pip install 'zeta-theory[gym]'``); this module imports it
lazily.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from zeta_theory.rl.agents import LockstepAgent, Strategy
from zeta_theory.rl.mdp import FiniteMDP, policy_evaluation
from zeta_theory.validation import check_int, check_real

__all__ = ["mdp_from_gym", "run_gym"]


def _make(env, **kwargs):
    if isinstance(env, str):
        try:
            import gymnasium as gym  # lazy: optional dependency (gymnasium)
        except ImportError:  # pragma: no cover - depends on the installation
            raise ValueError("env needs gymnasium: pip install 'zeta-theory[gym]'") from None
        return gym.make(env, **kwargs)
    return env


def mdp_from_gym(env, **make_kwargs) -> FiniteMDP:
    """A :class:`FiniteMDP` from a gymnasium env (or env id) exposing ``unwrapped.P``.

    ``meta`` records the env id, the initial-state distribution (``isd``, from
    ``unwrapped.initial_state_distrib`` when present, else a point mass on the start state) and
    the terminal states.
    """
    env = _make(env, **make_kwargs)
    from gymnasium.spaces import Discrete  # lazy: optional dependency (gymnasium)

    if not isinstance(env.observation_space, Discrete) or not isinstance(env.action_space, Discrete):
        raise ValueError(f"env={env!r} must have Discrete observation and action spaces")
    u = env.unwrapped
    if not hasattr(u, "P"):
        raise ValueError(f"env={env!r} must expose its model as env.unwrapped.P")
    S, A = int(env.observation_space.n), int(env.action_space.n)
    T = np.zeros((S, A, S))
    R = np.zeros((S, A))
    terminal = set()
    for s in range(S):
        for a in range(A):
            for prob, s_next, reward, done in u.P[s][a]:
                T[s, a, int(s_next)] += prob
                R[s, a] += prob * reward
                if done:
                    terminal.add(int(s_next))
    for s in terminal:
        T[s] = 0.0
        T[s, :, s] = 1.0
        R[s] = 0.0
    T /= T.sum(-1, keepdims=True)
    isd = getattr(u, "initial_state_distrib", None)
    isd = np.asarray(isd, dtype=np.float64) if isd is not None else None
    if isd is None or isd.shape != (S,):
        obs, _ = env.reset(seed=0)
        isd = np.zeros(S)
        isd[int(obs)] = 1.0
    start = int(np.argmax(isd))
    spec: Any = getattr(env, "spec", None)
    return FiniteMDP(
        T, R, start, {"name": getattr(spec, "id", type(u).__name__), "isd": isd.tolist(), "terminal": sorted(terminal)}
    )


def _instances(env, n_runs, make_kwargs):
    """``n_runs`` environment instances: made from the id with ``make_kwargs``, or ``env`` itself and
    copies made from its spec (which carries the options it was made with, e.g. ``is_slippery``)."""
    if isinstance(env, str):
        return [_make(env, **make_kwargs) for _ in range(n_runs)]
    if make_kwargs:
        raise ValueError(f"make_kwargs={make_kwargs!r} apply to an env id only; env={env!r} is already made")
    spec: Any = getattr(env, "spec", None)
    if n_runs > 1 and spec is None:
        raise ValueError(
            f"env={env!r} has no spec to make the other {n_runs - 1} runs' instances from; "
            "pass its id (and make_kwargs) instead"
        )
    import gymnasium as gym  # lazy: optional dependency (gymnasium)

    return [env] + [gym.make(spec) for _ in range(n_runs - 1)]


def run_gym(
    env,
    strategy_factory,
    *,
    n_runs: int = 1,
    n_steps: int = 1000,
    seed: int = 0,
    gamma: float = 0.95,
    record_every: int = 100,
    make_kwargs: dict | None = None,
    **agent_kwargs,
) -> dict:
    """Run ``n_runs`` agents (``strategy_factory()`` gives each agent's strategy; the runs are in
    lockstep in one :class:`LockstepAgent`) on their own instances of ``env`` for ``n_steps``
    steps, resetting at the end of each episode (termination or truncation).

    ``env`` is an env id (made with ``make_kwargs``, e.g. ``{"is_slippery": False}``) or a made
    env (the other runs' instances are made from its spec, options included). A state in which an
    episode terminated is told to the agent (``observe(terminated=...)``): it is planned as
    absorbing with value 0, as in the exact model, instead of as a never-tried (optimistic) state.

    Returns ``{"mdp", "steps", "model_error", "agent_error", "returns"}``: the policy value errors
    ``isd . (V* - V^pi)`` of the learned model's greedy policy and of the acting policy in the exact
    model, and the undiscounted return of each finished episode per run.
    """
    n_runs = check_int(n_runs, "n_runs", low=1)
    n_steps = check_int(n_steps, "n_steps", low=1)
    record_every = check_int(record_every, "record_every", low=1)
    gamma = check_real(gamma, "gamma", low=0.0, high=1.0, low_open=True, high_open=True)
    envs = _instances(env, n_runs, dict(make_kwargs or {}))
    mdp = mdp_from_gym(envs[0])
    isd = np.asarray(mdp.meta["isd"])
    S, A = mdp.n_states, mdp.n_actions
    ss = np.random.SeedSequence(seed).spawn(n_runs)
    run_seeds = [x.spawn(2) for x in ss]
    strategy = strategy_factory()
    if not isinstance(strategy, Strategy):
        raise TypeError("strategy_factory() must return a Strategy")
    agent = LockstepAgent(
        S,
        A,
        strategy,
        gamma=gamma,
        seeds=[x[1] for x in run_seeds],
        reward_kind="state_action",
        r_max=float(max(mdp.R.max(), 0.0) or 1.0),
        **agent_kwargs,
    )
    opt = mdp.solve(gamma)
    v_star = float(isd @ opt.V)
    states = np.array([int(e.reset(seed=int(x[0].generate_state(1)[0]))[0]) for e, x in zip(envs, run_seeds)])
    steps = list(range(0, n_steps, record_every)) + [n_steps]
    model_err, agent_err = [], []
    returns: list[list[float]] = [[] for _ in range(n_runs)]
    ep_ret = np.zeros(n_runs)

    def record():
        pm = agent.greedy_model_policy()
        model_err.append(v_star - policy_evaluation(mdp.T, mdp.r, pm, gamma) @ isd)
        agent_err.append(v_star - policy_evaluation(mdp.T, mdp.r, agent.acting_policy(), gamma) @ isd)

    rec = 0
    for t in range(n_steps):
        if t == steps[rec]:
            record()
            rec += 1
        actions = agent.act(states)
        nxt = np.empty(n_runs, dtype=np.intp)
        rew = np.empty(n_runs)
        done = np.zeros(n_runs, dtype=bool)
        terminated = np.zeros(n_runs, dtype=bool)
        for i, e in enumerate(envs):
            obs, r, term, trunc, _ = e.step(int(actions[i]))
            nxt[i], rew[i], done[i], terminated[i] = int(obs), r, term or trunc, term
        agent.observe(states, actions, nxt, rew, terminated=terminated)
        ep_ret += rew
        for j in np.nonzero(done)[0]:
            returns[j].append(float(ep_ret[j]))
            ep_ret[j] = 0.0
            nxt[j] = int(envs[j].reset()[0])
        states = nxt
    record()
    return {
        "mdp": mdp,
        "steps": np.asarray(steps),
        "model_error": np.stack(model_err, axis=1),
        "agent_error": np.stack(agent_err, axis=1),
        "returns": returns,
        "v_star": v_star,
    }
