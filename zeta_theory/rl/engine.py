"""Which agents the compiled engine runs, and how an agent's state is handed to it.

:func:`zeta_theory.rl.experiments.run_agent` and :func:`zeta_theory.rl.pac.measure_sample_complexity`
take ``engine=``:

* ``"python"``: the reference, one lockstep step at a time through :class:`LockstepAgent`'s
  ``act`` / ``observe`` / ``plan`` (whatever the strategy, planner or MDP);
* ``"compiled"``: whole segments of steps in the compiled twin
  (:mod:`zeta_theory.rl._compiled`, needs numba), on the agent's own arrays;
* ``"auto"`` (default): compiled where :func:`unsupported` finds nothing against it, else python.

That is how the *steps* run; how the agent's planner runs is the agent's own ``engine``
(:class:`~zeta_theory.rl.agents.LockstepAgent`; an agent with ``engine="python"`` plans with the
numpy planner and is stepped in python). The words, and the old spellings still accepted, are
:mod:`zeta_theory.rl.backends`'s.

The compiled engine covers the five agents of the paper as :mod:`zeta_theory.rl.agents` defines
them (every option of their strategies), planned by the default ``planner="pi"``, with rewards
received on arrival and no terminal states. Other agents (user strategies, subclasses such as
:class:`~zeta_theory.rl.agents.RandomWalkAgent`, the other planners) run in python. Both engines
draw the same numbers from the same streams, so a seed gives the same run in either;
``tests/test_engine.py`` checks that they agree.

After a compiled segment the agent is the agent the python engine would have left (counts, model,
tracker, plan, policy, streams), so it can go on stepping in python.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from zeta_theory.estimators import margin_factor
from zeta_theory.rl._compiled import (
    BONUS_BEB,
    BONUS_NONE,
    BONUS_ZETA,
    NEGATIVE_ABS,
    NEGATIVE_CLIP,
    NEGATIVE_FLOOR,
    UNKNOWN_NEVER_TRIED,
    UNKNOWN_NONE,
    UNKNOWN_RMAX,
    UNKNOWN_ZETA,
    AgentArrays,
    Scalars,
    TrackerArrays,
)
from zeta_theory.rl.agents import BEB, EpsilonGreedy, LockstepAgent, RMax, ZetaEB, ZetaRMax, _ZetaBase
from zeta_theory.rl.backends import ENGINES, compiled_unavailable_reason, resolve
from zeta_theory.rl.planning import IncrementalPI

__all__ = [
    "ENGINES", "MAX_RANK_FRACTION", "SEGMENT_STEPS", "CompiledRun", "as_c64", "standard_acting_policy", "unsupported",
    "use_compiled",
]  # fmt: skip


def __getattr__(name: str) -> Any:
    """``HAVE_NUMBA`` and ``PIVOT_DTYPE`` of the previous release, computed on first use (they
    import numba): :func:`zeta_theory.rl.backends.compiled_available` is the lazy check."""
    if name == "HAVE_NUMBA":
        return compiled_unavailable_reason() is None
    if name == "PIVOT_DTYPE":
        compiled_unavailable_reason()  # builds the compiled module (imports numba), once
        # read after the build, which sets it (a top-level import would hold the placeholder)
        from zeta_theory.rl._compiled import PIVOT_DTYPE  # lazy: loads numba, only for a compiled run

        return PIVOT_DTYPE
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: the compiled planner updates a run's policy values by rank-one (Sherman-Morrison) steps for up
#: to this fraction of S changed rows at once before it inverts afresh: one step costs O(S^2),
#: an inversion O(S^3) (about 27 steps at S = 25, measured), and the guard against rounding
#: drift re-inverts when the Bellman equation is off
MAX_RANK_FRACTION = 0.5
#: steps per compiled call: bounds the memory of the pre-drawn uniforms and the time an
#: interrupt (Ctrl-C) waits for the kernel to return
SEGMENT_STEPS = 2048

_KNOWN = (EpsilonGreedy, RMax, BEB, ZetaRMax, ZetaEB)
_NEGATIVE = {"clip": NEGATIVE_CLIP, "floor": NEGATIVE_FLOOR, "abs": NEGATIVE_ABS}
#: methods whose replacement on an instance (a wrapper that logs, a test's spy) leaves it to python
_AGENT_HOOKS = {"act", "observe", "plan", "planning_model", "greedy_model_policy", "acting_policy", "model_rewards"}
_STRATEGY_HOOKS = {"observe", "unknown", "bonus", "model_prior", "untried_bonus", "zeta_values"}
#: the methods the compiled engine reproduces, as defined when this module was imported: a class
#: whose method was replaced since (a patch in a test, a wrapper) runs in python
_ORIGINAL: dict[type, dict[str, Any]] = {
    cls: {
        name: getattr(cls, name)
        for name in (_AGENT_HOOKS if cls is LockstepAgent else _STRATEGY_HOOKS)
        if hasattr(cls, name)
    }
    for cls in (LockstepAgent, *_KNOWN)
}


def unsupported(agent: LockstepAgent) -> str | None:
    """Why the compiled engine cannot run ``agent`` (None: it can). The first call imports numba
    (a run is about to start)."""
    why = compiled_unavailable_reason()
    if why is not None:
        return why
    if type(agent) is not LockstepAgent:
        return f"{type(agent).__name__} is not a LockstepAgent itself (a subclass may change its steps)"
    if type(agent.strategy) not in _KNOWN:
        return f"strategy {type(agent.strategy).__name__} is not one of {[c.__name__ for c in _KNOWN]}"
    replaced = sorted(set(vars(agent)) & _AGENT_HOOKS) + sorted(set(vars(agent.strategy)) & _STRATEGY_HOOKS)
    if replaced:
        return f"methods {replaced} are replaced on the instance"
    patched = [
        f"{cls.__name__}.{name}" for cls in (LockstepAgent, type(agent.strategy)) for name, fn in _ORIGINAL[cls].items()
        if getattr(cls, name) is not fn
    ]  # fmt: skip
    if patched:
        return f"methods {patched} are replaced on the class"
    if agent.planner != "pi":
        return f"planner={agent.planner!r} (the compiled engine plans with 'pi')"
    if getattr(agent, "ties", "keep") != "keep":
        return f"ties={agent.ties!r} (the compiled engine keeps the previous action on ties)"
    if getattr(agent.strategy, "model", "mean") != "mean":
        return f"BEB model={getattr(agent.strategy, 'model', None)!r} (the compiled engine plans on the posterior mean)"
    if agent.engine == "python":
        return "the agent's engine='python' (its planner runs in numpy)"
    if agent.reward_kind != "arrival":
        return f"reward_kind={agent.reward_kind!r} (the compiled engine takes rewards on arrival)"
    if agent.terminal.any():
        return "the agent knows terminal states"
    if agent._steps_since_plan or agent._inc is None:
        return "the agent has observed transitions since its last plan"
    if not np.array_equal(agent.policy, agent._inc.policy):
        return "the agent's policy was set since its last plan"
    st = agent.strategy
    if isinstance(st, _ZetaBase):
        p = st._prog
        if (st.k, st.alpha, margin_factor(st.margin)) != (p.k, p.alpha, p._factor):
            return "the strategy's k, alpha or margin differ from its tracker's (changed after set-up)"
    return None


def standard_acting_policy(agent: LockstepAgent) -> bool:
    """Whether ``agent.acting_policy()`` is LockstepAgent's own (epsilon-greedy on ``agent.policy``
    with the strategy's epsilon): not replaced on the instance, a subclass or the class."""
    original = _ORIGINAL[LockstepAgent]["acting_policy"]
    return "acting_policy" not in vars(agent) and getattr(type(agent), "acting_policy", None) is original


def use_compiled(engine: str, agent: LockstepAgent) -> bool:
    """Whether ``engine`` (:data:`ENGINES`) runs ``agent`` compiled; ValueError when
    ``engine="compiled"`` cannot."""
    _, engine = resolve(engine=engine, where="use_compiled")
    if engine == "python":
        return False
    why = unsupported(agent)
    if why is not None and engine == "compiled":
        raise ValueError(f"engine='compiled' cannot run this agent: {why}; use engine='auto' or 'python'")
    return why is None


def _f64(x, shape) -> np.ndarray:
    """``x`` broadcast to ``shape`` as a new writable C-ordered float64 array (the compiled code is
    typed by dtype, layout and writability: one type per argument means one compilation)."""
    return np.array(np.broadcast_to(np.asarray(x, dtype=np.float64), shape), order="C")


def as_c64(x) -> np.ndarray:
    """A new writable C-ordered float64 copy of ``x`` (see :func:`_f64`)."""
    return np.array(x, dtype=np.float64, order="C")


class CompiledRun:
    """An agent's state packed for the compiled engine; :meth:`close` hands it back.

    ``model=True`` also packs the learned model's own planner (the metric of ``run_agent``).
    """

    def __init__(self, agent: LockstepAgent, *, model: bool):
        self.agent = ag = agent
        st = agent.strategy
        R, S, A = ag.n_runs, ag.n_states, ag.n_actions
        g = ag.gamma
        unk = st.unknown(ag)
        bonus = st.bonus(ag)
        b_pin = st.untried_bonus() if ag.never_tried == "optimistic" else None
        never = ag.n == 0
        pin = np.zeros((R, S, A), dtype=bool) if b_pin is None else (never if unk is None else never & unk)
        T0, r0 = ag.planning_model()
        zero3 = np.zeros((R, S, A))
        unk_kind, bonus_kind, beta, m_zeta = UNKNOWN_NONE, BONUS_NONE, 0.0, 0.0
        m_arr, count_tot, bonus_add = zero3, zero3, zero3
        if isinstance(st, EpsilonGreedy):
            unk_kind = UNKNOWN_NEVER_TRIED if st.optimistic else UNKNOWN_NONE
        elif isinstance(st, RMax):
            unk_kind, m_arr, count_tot = UNKNOWN_RMAX, st._m, _f64(st._prior_tot, (R, S, A))
        elif isinstance(st, BEB):
            bonus_kind, beta = BONUS_BEB, st.beta
            bonus_add = _f64(st._prior_tot if st.bonus_count == "posterior" else 0.0, (R, S, A))
        elif isinstance(st, ZetaRMax):
            unk_kind, m_zeta = UNKNOWN_ZETA, st.m
        elif isinstance(st, ZetaEB):
            bonus_kind, beta = BONUS_ZETA, st.beta
        has_prior = ag._prior is not None
        pend = np.ones((R, S, A), dtype=bool)  # the first plan scans every pair of every run
        if model:
            if ag._inc_model is None:
                ag._inc_model = IncrementalPI(
                    ag.T_hat, ag.model_rewards(), g, ag.model_policy.copy(), engine="compiled"
                )
                pend_model = np.zeros((R, S, A), dtype=bool)
            else:
                pend_model = ag.n != ag._n_model
        else:
            pend_model = np.zeros((R, S, A), dtype=bool)
        assert ag._r_hat is not None  # arrival rewards
        self.ag = AgentArrays(
            counts=ag.counts,
            n=ag.n,
            R_hat=ag.R_hat,
            T_hat=ag.T_hat,
            r_hat=ag._r_hat,
            prior=_f64(ag._prior, (R, S, A, S)) if has_prior else np.zeros((1, 1, 1, 1)),
            prior_tot=_f64(ag._prior_tot, (R, S, A)) if has_prior else np.zeros((1, 1, 1)),
            m=_f64(m_arr, (R, S, A)),
            count_tot=count_tot,
            bonus_add=bonus_add,
            unk=np.zeros((R, S, A), dtype=bool) if unk is None else np.array(unk, dtype=bool),
            bonus=zero3.copy() if bonus is None else _f64(bonus, (R, S, A)),
            pin=np.array(pin, dtype=bool),
            plan_T=np.array(T0, dtype=np.float64),
            plan_r=np.array(r0, dtype=np.float64),
            pend=pend,
            pend_model=pend_model,
            pair_list=np.zeros((2, R, S * A), dtype=np.int64),
            pair_count=np.full((2, R), -1, dtype=np.int64),  # no lists yet: the first updates scan every pair
            counters=np.array([0, ag.n_plans, ag.n_pi_checks], dtype=np.int64),
            uniforms=np.zeros((R, 0)),  # the agent's uniforms of the segment, set per call
        )
        zeta = isinstance(st, _ZetaBase)
        if isinstance(st, _ZetaBase):
            p = st._prog
            self.tr = TrackerArrays(
                p._counts, p._tail, p._n, p._buf, p._cv, p._nu, p._zeta_hat, p._zeta, np.zeros(S), np.zeros(S)
            )
            k, alpha, factor = st.k, st.alpha, margin_factor(st.margin)
            shift = float(p.learner.prior_array - 1.0)
            a_tot = float(p.learner.pseudo_counts(S).sum())
            negative, before_unknown = _NEGATIVE[st.negative], st.before_k == "unknown"
        else:
            z4, z3 = np.zeros((1, 1, 1, 1)), np.zeros((1, 1, 1))
            i3, i4 = np.zeros((1, 1, 1), dtype=np.int64), np.zeros((1, 1, 1, 1), dtype=np.int64)
            self.tr = TrackerArrays(
                z4, z4.copy(), i3, i4, z3, z3.copy(), z3.copy(), z3.copy(), np.zeros(1), np.zeros(1)
            )
            k, alpha, factor, shift, a_tot, negative, before_unknown = 1, 0.0, 1.0, 0.0, 0.0, NEGATIVE_CLIP, True
        inc = ag._inc
        assert inc is not None  # unsupported() checked it
        self.inc = inc.kernel_state()
        self.minc = ag._inc_model.kernel_state() if model and ag._inc_model is not None else None
        self.pr = Scalars(
            gamma=float(g),
            r_max=float(ag.r_max),
            r_unk=float(ag.r_max / (1.0 - g)),
            r_pin=0.0 if b_pin is None else float((ag.r_max + b_pin) / (1.0 - g)),
            absorbing=ag.optimism == "absorbing" and unk is not None,
            pin_untried=b_pin is not None,
            unk_kind=int(unk_kind),
            bonus_kind=int(bonus_kind),
            beta=float(beta),
            m_zeta=float(m_zeta),
            k=int(k),
            alpha=float(alpha),
            factor=float(factor),
            shift=shift,
            a_tot=a_tot,
            negative=int(negative),
            before_unknown=bool(before_unknown),
            has_prior=bool(has_prior),
            epsilon=float(st.epsilon),
            replan_every=int(ag.replan_every),
            tol=float(inc.tol),
            max_rank=int(max(inc.max_rank, MAX_RANK_FRACTION * S)),
            refresh_every=int(inc.refresh_every),
            max_iter=int(inc.max_iter),
            zeta=bool(zeta),
        )

    def _with_uniforms(self, n_steps: int):
        ag = self.agent
        au = ag.streams.take(2 * n_steps) if ag.strategy.epsilon > 0 else np.zeros((ag.n_runs, 0))
        return self.ag._replace(uniforms=au)

    def experiment_segment(self, t0, t1, final, mc, env_u, cdf, R_state, loop, out) -> None:
        """run_agent's steps ``t0 .. t1 - 1`` (see :func:`zeta_theory.rl._compiled._experiment_segment`)."""
        # deliberately lazy: the compiled module imports numba, which only a compiled run needs
        from zeta_theory.rl._compiled import experiment_segment  # lazy: loads numba, only for a compiled run

        assert self.minc is not None
        experiment_segment(
            t0, t1, final, self._with_uniforms(t1 - t0), self.tr, self.inc, self.minc, mc, self.pr, env_u, cdf, R_state,
            loop, out, np.ones(t1 - t0, dtype=np.int64),
        )  # fmt: skip

    def pac_segment(self, t0, t1, env_u, cdf, R_state, pm, events) -> None:
        """measure_sample_complexity's steps ``t0 .. t1 - 1``."""
        # deliberately lazy: the compiled module imports numba, which only a compiled run needs
        from zeta_theory.rl._compiled import pac_segment  # lazy: loads numba, only for a compiled run

        sa = np.zeros((self.agent.n_runs, 3), dtype=np.int64)
        pac_segment(
            t0, t1, self._with_uniforms(t1 - t0), self.tr, self.inc, self.pr, env_u, cdf, R_state, pm, events, sa
        )

    def close(self) -> None:
        """Hand the state back: the agent goes on as if the python engine had run these steps."""
        ag = self.agent
        counters = self.ag.counters
        ag.n_plans, ag.n_pi_checks = int(counters[1]), int(counters[2])
        inc = ag._inc
        assert inc is not None
        inc.add_kernel_stats(self.inc)
        ag.policy, ag.V = inc.policy.copy(), inc.V.copy()
        if self.minc is not None and ag._inc_model is not None:
            ag._inc_model.add_kernel_stats(self.minc)
            ag.model_policy = ag._inc_model.policy.copy()
            # pairs observed since the last record are still pending for the model's planner (an
            # interrupted run): they count as changed at the next python update
            ag._n_model = np.where(self.ag.pend_model, -1.0, ag.n)
            ag._term_model = ag.terminal.copy()
        # the planning model is rebuilt at the next python plan; the plan itself is current
        ag._T_plan = ag._unk_prev = ag._term_prev = ag._plan_rows = None
        ag._touched = []
        if bool(self.ag.pend.any()):  # observed since the last plan (replan_every > 1): replan from scratch
            ag._inc = None
            ag._steps_since_plan = int(counters[0])
        if ag._inc is not None:  # the planning model of the last plan (last_residual)
            ag._Q, ag._plan_T, ag._plan_r = None, self.ag.plan_T, self.ag.plan_r
        else:
            ag._Q = ag._plan_T = ag._plan_r = None
