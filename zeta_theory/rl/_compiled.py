"""The compiled code of the agents (optional, needs numba): the incremental planner's twin and
the engine that runs whole agent runs.

**The planner.** :class:`zeta_theory.rl.planning.IncrementalPI` (numpy) is the reference;
:func:`inc_update` runs the same algorithm one run at a time in compiled loops (Sherman-Morrison
updates applied row by row instead of one batched Woodbury update, inverses by elimination
without pivoting), so values agree with the numpy class up to rounding and decisions agree
through the tolerance rules of policy iteration (``tests/test_incremental_planning.py``).

**The engine.** The python agent (:class:`zeta_theory.rl.agents.LockstepAgent`'s ``act``,
``observe``, ``plan``, the strategies, the zeta tracker) and the measurement loops of
:func:`zeta_theory.rl.experiments.run_agent` and :func:`zeta_theory.rl.pac.measure_sample_complexity`
are the reference. :func:`experiment_segment` and :func:`pac_segment` run the same steps in
compiled loops, one call for a whole segment of steps, on the agent's own arrays (updated in
place): acting, the environment's inversion sampling (the uniforms are drawn beforehand from the
same per-run streams, so the numbers are the same), the counts, the model rows and rewards, the
tracker's leave-one-out losses of the visited pair, the strategy's rule for that pair, the
planning model's changed entries, the incremental planner and the metric's policy evaluations in
the true model (kept inverses with a rank-one update per changed state, :func:`eval_update_run`,
which the python loops call too, so the curves are the same bits).
:mod:`zeta_theory.rl.engine` packs an agent into the tuples below and decides when this path
applies; ``tests/test_engine.py`` checks that both engines give the same runs.

**No reference counting.** The planner and the two segment kernels are compiled without numba's
runtime (``_nrt=False``, as numba compiles parts of its own library): they allocate nothing (the
callers hand in every scratch array) and call LAPACK's solve the way numba's ``np.linalg.solve``
does, without its copies. With the runtime, the atomic reference counts of the arrays these
functions pass around and slice took about a third of their time (perf samples on the grid
world); the arithmetic is the same.

All of it lives in one module on purpose: numba's on-disk cache checks only the source file of
each function, so a kernel that inlined a function of another file could be loaded stale after
that file changed.

Named records (:class:`typing.NamedTuple`, which numba passes as tuples and reads by field name:
the same machine code as positional reads): ``ag`` :class:`AgentArrays`, ``tr``
:class:`TrackerArrays` (zeta agents; shape-1 placeholders otherwise), ``inc``
:class:`PlannerState` (:meth:`zeta_theory.rl.planning.IncrementalPI.kernel_state`), ``pr``
:class:`Scalars` (:class:`zeta_theory.rl.engine.CompiledRun`), and the loops' :class:`MetricModel`,
:class:`KeptEvaluation`, :class:`LoopState`, :class:`Records`, :class:`PacArrays`,
:class:`PacEvents`. The strategies' rules are the named codes ``UNKNOWN_*``, ``BONUS_*``,
``NEGATIVE_*``. The records are defined in this file, not another, for numba's cache (a record's
type key holds its class and field types, not its field names).

**Loaded lazily.** Importing this module does not import numba: :func:`build` does (once), on
the first compiled run (:func:`zeta_theory.rl.backends.compiled_available`), and wraps the
kernels with ``njit``; before it, and where it fails, the kernels are plain python functions and
:data:`UNAVAILABLE_REASON` says why.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

njit: Any = None
#: why the kernels are not compiled (None: compiled; set by :func:`build`)
_NOT_BUILT = "not built yet (zeta_theory.rl._compiled.build)"
UNAVAILABLE_REASON: str | None = _NOT_BUILT
#: whether the kernels below are compiled (numba imported and its internals found; set by :func:`build`)
HAVE_NUMBA = False
#: the dtype of LAPACK's pivot indices (the ``piv`` scratch of the evaluations; numba's, once built)
PIVOT_DTYPE: Any = np.int32
#: numba's LAPACK solve and its kind (set by :func:`build`)
_xgesv: Any = None
_GESV_KIND = 0

__all__ = [
    "BONUS_BEB", "BONUS_NONE", "BONUS_ZETA", "HAVE_NUMBA", "KERNEL_STATS", "NEGATIVE_ABS", "NEGATIVE_CLIP", "NEGATIVE_FLOOR",
    "PIVOT_DTYPE", "STAT_BACKUPS", "STAT_BOUND_SKIPS", "STAT_FRESH", "STAT_PARTIAL_CHECKS", "STAT_RANK_ONE",
    "UNAVAILABLE_REASON", "UNKNOWN_NEVER_TRIED", "UNKNOWN_NONE", "UNKNOWN_RMAX", "UNKNOWN_ZETA",
    "AgentArrays", "KeptEvaluation", "LoopState", "MetricModel", "PacArrays", "PacEvents", "PlannerState", "Records",
    "Scalars", "TrackerArrays", "build", "eval_update", "experiment_segment", "inc_update", "inc_update_run",
    "inv_dd", "pac_segment",
]  # fmt: skip

# -- the strategies' rules, as the scalar codes of :class:`Scalars` (compile-time constants)
#: ``unk_kind``: no unknown pairs (epsilon-greedy without optimism, BEB, zeta-EB)
UNKNOWN_NONE = 0
#: ``unk_kind``: unknown = never tried (epsilon-greedy's optimistic initial values)
UNKNOWN_NEVER_TRIED = 1
#: ``unk_kind``: R-MAX's ``n + prior total < m``
UNKNOWN_RMAX = 2
#: ``unk_kind``: zeta-R-MAX's ``not zeta < m`` (eq. 2)
UNKNOWN_ZETA = 3
#: ``bonus_kind``: no bonus
BONUS_NONE = 0
#: ``bonus_kind``: BEB's ``beta / (1 + n + bonus_add)``
BONUS_BEB = 1
#: ``bonus_kind``: zeta-EB's ``beta sqrt(zeta) / (1 + sqrt(zeta))`` (eq. 3)
BONUS_ZETA = 2
#: ``negative`` (the zeta agents' reading of a negative zeta): clipped at 0
NEGATIVE_CLIP = 0
#: ``negative``: clipped at the agents' NEGATIVE_FLOOR
NEGATIVE_FLOOR = 1
#: ``negative``: Lemma 3's ``|zeta_hat| + margin``
NEGATIVE_ABS = 2


#: the planner's counters, in the order of :attr:`PlannerState.stats` (``STAT_*`` below)
KERNEL_STATS = ("rank_one", "backups", "fresh", "bound_skips", "partial_checks")
STAT_RANK_ONE, STAT_BACKUPS, STAT_FRESH, STAT_BOUND_SKIPS, STAT_PARTIAL_CHECKS = range(5)


# -- the named records the kernels take (numba passes a NamedTuple as a tuple: the fields are
# read by name here and in zeta_theory.rl.engine, never by position)
class AgentArrays(NamedTuple):
    """An agent's arrays (leading run axis R), updated in place by the kernels."""

    counts: np.ndarray  # (R,S,A,S)
    n: np.ndarray  # (R,S,A)
    R_hat: np.ndarray  # (R,S)
    T_hat: np.ndarray  # (R,S,A,S)
    r_hat: np.ndarray  # (R,S,A)
    prior: np.ndarray  # (R,S,A,S), or (1,1,1,1) without a prior
    prior_tot: np.ndarray  # (R,S,A), or (1,1,1)
    m: np.ndarray  # (R,S,A) R-MAX's thresholds
    count_tot: np.ndarray  # (R,S,A) R-MAX's prior totals counted as visits
    bonus_add: np.ndarray  # (R,S,A) BEB's prior totals in its bonus
    unk: np.ndarray  # (R,S,A) bool
    bonus: np.ndarray  # (R,S,A)
    pin: np.ndarray  # (R,S,A) bool
    plan_T: np.ndarray  # (R,S,A,S) the planning model
    plan_r: np.ndarray  # (R,S,A)
    pend: np.ndarray  # (R,S,A) bool: pairs changed since the last plan
    pend_model: np.ndarray  # (R,S,A) bool: pairs changed since the last record
    pair_list: np.ndarray  # (2,R,S*A) int64: the same pairs listed (flat s A + a; 0: pend, 1: pend_model)
    pair_count: np.ndarray  # (2,R) int64: their numbers (-1: not listed, the planner scans every pair)
    counters: np.ndarray  # int64 [steps since the last plan, plans, improvement checks]
    uniforms: np.ndarray  # (R, 2 n) the agent's uniforms of the segment (set per call)


class TrackerArrays(NamedTuple):
    """The zeta tracker's arrays (shape-1 placeholders for the other agents) and two (S,) scratch vectors."""

    counts: np.ndarray
    tail: np.ndarray
    n: np.ndarray  # int64
    buf: np.ndarray  # int64 ring buffer
    cv: np.ndarray
    nu: np.ndarray
    zeta_hat: np.ndarray
    zeta: np.ndarray
    head: np.ndarray  # (S,) scratch
    logs: np.ndarray  # (S,) scratch


class PlannerState(NamedTuple):
    """The incremental planner's state (:meth:`zeta_theory.rl.planning.IncrementalPI.kernel_state`):
    its arrays, updated in place, new counters and scratch."""

    policy: np.ndarray
    V: np.ndarray
    V_Q: np.ndarray
    Q: np.ndarray
    N: np.ndarray
    P: np.ndarray
    rp: np.ndarray
    r_prev: np.ndarray
    rowsum: np.ndarray
    supp: np.ndarray
    nnz: np.ndarray
    nrank: np.ndarray  # rank-one updates since the last inversion, per run
    stats: np.ndarray  # (5,) int64: rank-one updates, backups, fresh evaluations, bound skips, partial checks
    dlist: np.ndarray  # (S A,) int64 scratch
    fails: np.ndarray  # (S,) int64 scratch
    pend: np.ndarray  # (S,) int64 scratch
    work: np.ndarray  # (4, max(S, A)) scratch
    M: np.ndarray  # (S, S) scratch


class Scalars(NamedTuple):
    """The scalars of a run (:class:`zeta_theory.rl.engine.CompiledRun`)."""

    gamma: float
    r_max: float
    r_unk: float  # an unknown pair's pinned value with absorbing optimism, r_max / (1 - gamma)
    r_pin: float  # a never-tried pair's pinned value, (r_max + b) / (1 - gamma)
    absorbing: bool  # absorbing optimism (and the strategy has unknown pairs)
    pin_untried: bool  # never-tried pairs are pinned (never_tried="optimistic")
    unk_kind: int  # UNKNOWN_*
    bonus_kind: int  # BONUS_*
    beta: float
    m_zeta: float
    k: int
    alpha: float
    factor: float  # the margin's factor
    shift: float  # the learner's prior - 1
    a_tot: float  # the learner's pseudo-counts in total
    negative: int  # NEGATIVE_*
    before_unknown: bool  # before_k == "unknown"
    has_prior: bool
    epsilon: float
    replan_every: int
    tol: float
    max_rank: int
    refresh_every: int
    max_iter: int
    zeta: bool  # a zeta agent (its tracker is updated)


class KeptEvaluation(NamedTuple):
    """Policy evaluations kept up to date (:func:`_eval_update_run`): the inverse of
    ``I - gamma P_pol``, the values, the policy's rows and rewards, the rank-one updates since the
    last inversion, and scratch."""

    N: np.ndarray  # (R,S,S)
    V: np.ndarray  # (R,S)
    P: np.ndarray  # (R,S,S)
    rp: np.ndarray  # (R,S)
    nrank: np.ndarray  # (R,) int64
    work: np.ndarray  # (4, max(S, A)) scratch
    M: np.ndarray  # (S,S) scratch


class MetricModel(NamedTuple):
    """run_agent's true model and the state of its metric's evaluations."""

    Tt: np.ndarray
    rt: np.ndarray
    Tmix: np.ndarray  # the epsilon mixtures' rows
    rmix: np.ndarray
    v_star: np.ndarray
    start: int
    key_m: np.ndarray
    key_a: np.ndarray
    valid: np.ndarray  # (1,) bool: the runs were recorded since the true model was set
    ev_m: KeptEvaluation
    ev_a: KeptEvaluation
    gamma: float  # the metric's discount


class LoopState(NamedTuple):
    """run_agent's loop: the runs' states, the record steps, the next record, resets, the start state."""

    states: np.ndarray
    rec_steps: np.ndarray
    rec: np.ndarray  # (1,) int64
    reset_every: int
    start: int


class Records(NamedTuple):
    """run_agent's recorded curves (R, K)."""

    model_err: np.ndarray
    agent_err: np.ndarray
    v_star: np.ndarray


class PacArrays(NamedTuple):
    """measure_sample_complexity's loop state."""

    Tt: np.ndarray  # (1,S,A,S)
    rt: np.ndarray  # (1,S,A)
    thresh: np.ndarray  # (S,)
    pol_prev: np.ndarray  # the evaluated policies (the key of ``ev``)
    ev: KeptEvaluation  # their evaluations in the true model, kept up to date (ev.V: the values)
    n_below: np.ndarray  # per run: steps whose policy was below V* - eps at the state
    states: np.ndarray
    ckpt: np.ndarray
    ci: np.ndarray  # (1,)
    curve: np.ndarray
    track: bool
    ever_known: np.ndarray
    n_eval: np.ndarray  # (1,)


class PacEvents(NamedTuple):
    """Pairs that became known: (cap, 5) int64 rows (run, step, s, a, n), their L1 errors, their number."""

    ints: np.ndarray
    l1: np.ndarray
    n: np.ndarray  # (1,)


def _inc_update(T, r, changed, gamma, tol, max_rank, refresh_every, max_iter, inc):
    """One update of every run (see IncrementalPI.update); returns the improvement checks."""
    rounds_max = 1
    plist = np.zeros((T.shape[0], 1), dtype=np.int64)
    pcount = np.full(T.shape[0], -1, dtype=np.int64)  # no pair lists: scan ``changed``
    for b in range(T.shape[0]):
        n = _inc_update_run(b, T, r, changed, plist, pcount, gamma, tol, max_rank, refresh_every, max_iter, inc)
        if n > rounds_max:
            rounds_max = n
    return rounds_max


def _inc_update_run(b, T, r, changed, plist, pcount, gamma, tol, max_rank, refresh_every, max_iter, inc):
    """One update of run ``b`` (``changed[b]`` (S, A): its pairs whose row of ``T`` may have
    changed; ``inc``: the planner's state, :meth:`zeta_theory.rl.planning.IncrementalPI.kernel_state`);
    returns its improvement checks (1 when the bound proves the policy unchanged or nothing
    changed).

    ``pcount[b] >= 0``: the caller lists the changed pairs, ``plist[b, :pcount[b]]`` (flat
    indices ``s A + a``, each once), and no other pair's reward changed; otherwise every pair is
    scanned (changed rows, and rewards that differ from the last update's)."""
    pol, V, V_Q, Q, N, P, rp, r_prev, rowsum, supp, nnz, nrank, stats, dlist, fails, pend, work, M = inc
    _B, S, A, _ = T.shape
    # the changed pairs, in increasing flat index (the order of the scan)
    nd = 0
    n_on = 0
    n_list = pcount[b]
    for i in range(S * A if n_list < 0 else n_list):
        f = i if n_list < 0 else plist[b, i]
        s, a = f // A, f % A
        c = changed[b, s, a]
        if not c and r[b, s, a] == r_prev[b, s, a]:
            continue
        if c:
            acc = 0.0
            k = 0
            for t in range(S):
                x = T[b, s, a, t]
                acc += x
                if x != 0.0:
                    supp[b, s, a, k] = t
                    k += 1
            rowsum[b, s, a] = acc
            nnz[b, s, a] = k
        r_prev[b, s, a] = r[b, s, a]
        if a == pol[b, s]:
            n_on += 1
        j = nd  # insertion into the sorted list (a listed order is the caller's)
        while j > 0 and dlist[j - 1] > f:
            dlist[j] = dlist[j - 1]
            j -= 1
        dlist[j] = f
        nd += 1
    if nd == 0:
        return 1
    fresh = n_on > max_rank
    if not fresh:
        for i in range(nd):
            s, a = dlist[i] // A, dlist[i] % A
            if a != pol[b, s]:
                continue
            same = r[b, s, a] == rp[b, s]
            for t in range(S):
                if T[b, s, a, t] != P[b, s, t]:
                    same = False
                    break
            if not same:
                _rank_one(T, r, b, s, a, gamma, V, N, P, rp, work)
                nrank[b] += 1
                stats[STAT_RANK_ONE] += 1
        # Q = r + gamma T V_Q on the changed pairs
        for i in range(nd):
            s, a = dlist[i] // A, dlist[i] % A
            acc = 0.0
            for k in range(nnz[b, s, a]):
                t = supp[b, s, a, k]
                acc += T[b, s, a, t] * V_Q[b, t]
            Q[b, s, a] = r[b, s, a] + gamma * acc
        n_fail = _bound(b, gamma, tol, pol, V, V_Q, Q, rowsum, fails)
        if n_fail == 0:
            stats[STAT_BOUND_SKIPS] += 1
            return 1
        n_sw, off = _check_some(T, r, b, gamma, tol, pol, V, V_Q, Q, supp, nnz, pend, fails, n_fail, work, stats)
    else:
        _fresh(T, r, b, gamma, pol, V, N, P, rp, nrank, M)
        stats[STAT_FRESH] += 1
        n_sw, off = _check(T, r, b, gamma, tol, pol, V, V_Q, Q, supp, nnz, pend)
        stats[STAT_BACKUPS] += 1
    if off or nrank[b] > refresh_every:
        _fresh(T, r, b, gamma, pol, V, N, P, rp, nrank, M)
        n_sw, off = _check(T, r, b, gamma, tol, pol, V, V_Q, Q, supp, nnz, pend)
        stats[STAT_BACKUPS] += 1
        stats[STAT_FRESH] += 1
    n = 0
    while True:
        n += 1
        if n_sw == 0 or n >= max_iter:  # policy_iteration's rule: the last check switches nothing
            break
        for s in range(S):
            if pend[s] >= 0:
                pol[b, s] = pend[s]
        if n_sw > max_rank:
            _fresh(T, r, b, gamma, pol, V, N, P, rp, nrank, M)
            stats[STAT_FRESH] += 1
            n_sw, off = _check(T, r, b, gamma, tol, pol, V, V_Q, Q, supp, nnz, pend)
            stats[STAT_BACKUPS] += 1
        else:
            for s in range(S):
                if pend[s] >= 0:
                    _rank_one(T, r, b, s, pend[s], gamma, V, N, P, rp, work)
                    nrank[b] += 1
                    stats[STAT_RANK_ONE] += 1
            n_fail = _bound(b, gamma, tol, pol, V, V_Q, Q, rowsum, fails)
            if n_fail == 0:  # no state can switch: this round's check is proven empty
                n_sw, off = 0, False
                stats[STAT_BOUND_SKIPS] += 1
            else:
                n_sw, off = _check_some(
                    T, r, b, gamma, tol, pol, V, V_Q, Q, supp, nnz, pend, fails, n_fail, work, stats
                )
        if off or nrank[b] > refresh_every:
            _fresh(T, r, b, gamma, pol, V, N, P, rp, nrank, M)
            n_sw, off = _check(T, r, b, gamma, tol, pol, V, V_Q, Q, supp, nnz, pend)
            stats[STAT_BACKUPS] += 1
            stats[STAT_FRESH] += 1
    return n


#: the compiled planner checks only the states where the bound fails when they are at most this
#: many (their Q is then computed but not stored, so the bound's reference V_Q stays); beyond it,
#: a full check, which also resets the reference. Measured on the grid world's bonus agents
#: against 0 (a full check every time), 2, 6, 8, 12 and 25: 0 and 25 about 10% slower, the
#: others alike within the machine's noise
PARTIAL_STATES = 4


def _bound(b, gamma, tol, pol, V, V_Q, Q, rowsum, fails):
    """The states of run b where the bound cannot prove the current action kept, that is where
    ``Q(s, a) + gamma |T(s, a)|_1 max_t (V - V_Q)(t) > V(s) + tol (1 + |V(s)|)`` for another
    action (``Q`` holds ``r + gamma T V_Q`` and ``T >= 0``, so ``Q`` of the current values is at
    most the left side); their indices go to ``fails``, their number is returned."""
    S, A = Q.shape[1], Q.shape[2]
    dV = -np.inf
    for s in range(S):
        d = V[b, s] - V_Q[b, s]
        if d > dV:
            dV = d
    gdV = gamma * dV
    n = 0
    for s in range(S):
        lim = V[b, s] + tol * (1.0 + abs(V[b, s]))
        p = pol[b, s]
        for a in range(A):
            if a != p and Q[b, s, a] + gdV * rowsum[b, s, a] > lim:
                fails[n] = s
                n += 1
                break
    return n


def _check_some(T, r, b, gamma, tol, pol, V, V_Q, Q, supp, nnz, pend, fails, n_fail, work, stats):
    """The exact improvement check of run b on the states ``fails[:n_fail]`` only (the bound
    proves that the others keep their actions): :func:`_check`'s switch rule on their exact
    ``Q``, which is not stored (``Q`` stays ``r + gamma T V_Q``). Beyond :data:`PARTIAL_STATES`
    states, the full check. Returns the number of switches and whether the Bellman equation of a
    checked state is off."""
    if n_fail > PARTIAL_STATES:
        stats[STAT_BACKUPS] += 1
        return _check(T, r, b, gamma, tol, pol, V, V_Q, Q, supp, nnz, pend)
    stats[STAT_PARTIAL_CHECKS] += 1
    S = Q.shape[1]
    q = work[3]
    lim_off = _lim_off(V, b)
    for s in range(S):
        pend[s] = -1
    off = False
    n_sw = 0
    for i in range(n_fail):
        s = fails[i]
        new, o = _switch(T, r, b, s, gamma, tol, pol, V, supp, nnz, q, lim_off)
        off = off or o
        if new >= 0:
            pend[s] = new
            n_sw += 1
    return n_sw, off


def _lim_off(V, b):
    """How far run b's Bellman equation may be off by rounding: ``1e-12 (1 + max |V|)``."""
    vmax = 0.0
    for s in range(V.shape[1]):
        if abs(V[b, s]) > vmax:
            vmax = abs(V[b, s])
    return 1e-12 * (1.0 + vmax)


def _switch(T, r, b, s, gamma, tol, pol, V, supp, nnz, q, lim_off):
    """Policy iteration's switch rule at state s of run b: its exact ``Q(s, .) = r + gamma T V``
    over each row's support into ``q`` (a row of Q, or scratch); an action is switched only when
    another improves Q by more than ``tol (1 + |Q|)``, to the first action within
    ``tol (1 + |max Q|)`` of the maximum. Returns the new action (-1: none) and whether the
    Bellman equation is off there by more than ``lim_off``."""
    A = T.shape[2]
    q_max = -np.inf
    for a in range(A):
        acc = 0.0
        for k in range(nnz[b, s, a]):
            t = supp[b, s, a, k]
            acc += T[b, s, a, t] * V[b, t]
        q[a] = r[b, s, a] + gamma * acc
        if a == 0 or q[a] > q_max:
            q_max = q[a]
    lim = q_max - tol * (1.0 + abs(q_max))
    best = 0
    for a in range(A):
        if q[a] >= lim:
            best = a
            break
    q_cur = q[pol[b, s]]
    off = abs(q_cur - V[b, s]) > lim_off
    if q_max > q_cur + tol * (1.0 + abs(q_cur)) and best != pol[b, s]:
        return best, off
    return -1, off


def _check(T, r, b, gamma, tol, pol, V, V_Q, Q, supp, nnz, pend):
    """One exact improvement check of run b, in one pass over the states: the backup
    ``Q = r + gamma T V`` over each row's support (``supp``, ``nnz``: the indices of the nonzero
    entries of each row, kept up to date with the rows; then ``V_Q = V``), and policy iteration's
    switch rule (an action is switched only when another improves ``Q`` by more than
    ``tol (1 + |Q|)``, to the first action within ``tol (1 + |max Q|)`` of the maximum).
    ``pend[s]``: the new action of state s, or -1. Returns the number of switches and whether the
    policy's Bellman equation is off by more than rounding (``1e-12 (1 + max |V|)``)."""
    S = Q.shape[1]
    lim_off = _lim_off(V, b)
    off = False
    n_sw = 0
    for s in range(S):
        new, o = _switch(T, r, b, s, gamma, tol, pol, V, supp, nnz, Q[b, s], lim_off)
        off = off or o
        pend[s] = new
        if new >= 0:
            n_sw += 1
    for t in range(S):
        V_Q[b, t] = V[b, t]
    return n_sw, off


def _rank_one(T, r, b, s, a, gamma, V, N, P, rp, work):
    """Sherman-Morrison: row s of run b's policy matrix becomes T[c, s, a] (reward r[c, s, a]),
    ``c = b``, or 0 when the model ``T`` (R or 1, S, A, S) is one for all runs; ``work`` (3, S)
    scratch (no allocation per update)."""
    S = V.shape[1]
    c = b if T.shape[0] > 1 else 0
    d, v, w = work[0], work[1], work[2]
    for i in range(S):
        d[i] = T[c, s, a, i] - P[b, s, i]
        v[i] = 0.0
    for i in range(S):
        di = d[i]
        if di != 0.0:
            for j in range(S):
                v[j] += di * N[b, i, j]
    denom = 1.0 - gamma * v[s]
    rho = r[c, s, a] - rp[b, s]
    for i in range(S):
        rho += gamma * d[i] * V[b, i]
    for i in range(S):
        w[i] = N[b, i, s] / denom
    for i in range(S):
        gw = gamma * w[i]
        for j in range(S):
            N[b, i, j] += gw * v[j]
        V[b, i] += w[i] * rho
    for j in range(S):
        P[b, s, j] = T[c, s, a, j]
    rp[b, s] = r[c, s, a]


def _fresh(T, r, b, gamma, pol, V, N, P, rp, nrank, M):
    """Run b's policy evaluated from scratch: rows, inverse, values (``M`` (S, S) scratch); the
    model ``T`` (R or 1, S, A, S) as in :func:`_rank_one`."""
    S = V.shape[1]
    c = b if T.shape[0] > 1 else 0
    for s in range(S):
        a = pol[b, s]
        for t in range(S):
            P[b, s, t] = T[c, s, a, t]
            M[s, t] = (1.0 if s == t else 0.0) - gamma * T[c, s, a, t]
        rp[b, s] = r[c, s, a]
    Nb = N[b]
    inv_dd(M, Nb)
    for i in range(S):
        acc = 0.0
        for j in range(S):
            acc += Nb[i, j] * rp[b, j]
        V[b, i] = acc
    nrank[b] = 0


def _eval_update_run(b, T, r, pol, key, known, gamma, ev):
    """Run ``b``'s policy ``pol`` evaluated exactly in the model ``(T, r)`` (R or 1, S, A, S),
    (R or 1, S, A), kept up to date:
    ``ev`` = (N, V, P, rp, nrank, work, M), the inverse of ``I - gamma P_pol``, the values, the
    policy's rows and rewards, the rank-one updates since the last inversion, and scratch (as the
    planner's, :func:`_fresh` and :func:`_rank_one`). A rank-one update per state whose action
    differs from ``key`` (the policy of the last call, set to ``pol`` after); evaluated from
    scratch when ``known`` is false (no last call, or the model changed), when more than S/2
    states changed, or after 1000 updates."""
    N, V, P, rp, nrank, work, M = ev
    S = pol.shape[1]
    n = 0
    for s in range(S):
        if pol[b, s] != key[b, s]:
            n += 1
    if not known or 2 * n > S or nrank[b] + n > 1000:
        _fresh(T, r, b, gamma, pol, V, N, P, rp, nrank, M)
    else:
        for s in range(S):
            a = pol[b, s]
            if a != key[b, s]:
                _rank_one(T, r, b, s, a, gamma, V, N, P, rp, work)
                nrank[b] += 1
    for s in range(S):
        key[b, s] = pol[b, s]


def _eval_update(T, r, pol, key, known, gamma, ev):
    """:func:`_eval_update_run` of every run (``known`` (R,) bool)."""
    for b in range(pol.shape[0]):
        eval_update_run(b, T, r, pol, key, known[b], gamma, ev)


def inv_dd(M, X):
    """``X = M^-1`` by Gauss-Jordan elimination without pivoting; ``M`` is overwritten.

    For the matrices planning inverts, ``I - gamma P`` with ``P`` (sub)stochastic and
    ``gamma < 1``, which are strictly diagonally dominant by rows: elimination without pivoting
    is then stable (its growth factor is at most 2) and needs no row exchanges. Several times
    faster than a LAPACK call for the small matrices of the agents.
    """
    S = M.shape[0]
    for i in range(S):
        for j in range(S):
            X[i, j] = 1.0 if i == j else 0.0
    for k in range(S):
        p = 1.0 / M[k, k]
        for j in range(k + 1, S):
            M[k, j] *= p
        for j in range(S):
            X[k, j] *= p
        for i in range(S):
            if i == k:
                continue
            f = M[i, k]
            if f != 0.0:
                for j in range(k + 1, S):
                    M[i, j] -= f * M[k, j]
                for j in range(S):
                    X[i, j] -= f * X[k, j]


#: the agents' NEGATIVE_FLOOR (zeta_theory.rl.agents), repeated for the compiled code
_NEG_FLOOR = 1e-3


def _cv_nu(c, shift, a_tot, want_nu, logs):
    """CV (eq. 6) and nu (eq. 9) of one count vector under the Dirichlet learner with scalar
    prior ``a`` (``shift = a - 1``, ``a_tot = S a``); nu is NaN unless wanted; ``logs`` (S,)
    scratch."""
    S = c.shape[0]
    n = 0.0
    for j in range(S):
        n += c[j]
    if n == 0.0:
        return np.nan, np.nan
    log_den = np.log(n - 1.0 + a_tot)
    m = 0.0
    for j in range(S):
        if c[j] > 0.0:
            logs[j] = np.log(c[j] + shift)
            m += c[j] * logs[j]
    m /= n
    if m == -np.inf:
        return np.inf, np.inf
    cv = log_den - m
    nu = np.nan
    if want_nu:
        acc = 0.0
        for j in range(S):
            if c[j] > 0.0:
                d = logs[j] - m
                acc += c[j] * d * d
        nu = acc / n
    return cv, nu


def _track(b, s, a, sn, tr, pr):
    """The zeta tracker's update for the pair run ``b`` visited (ProgressTracker.update_checked)."""
    t_counts, t_tail, t_n, t_buf, t_cv, t_nu, t_zh, t_z, head, logs = tr
    k, alpha, factor, shift, a_tot = pr.k, pr.alpha, pr.factor, pr.shift, pr.a_tot
    n_old = t_n[b, s, a]
    pos = n_old % k
    if n_old >= k:
        old = t_buf[b, s, a, pos]
        t_tail[b, s, a, old] -= 1.0
    t_buf[b, s, a, pos] = sn
    t_tail[b, s, a, sn] += 1.0
    t_counts[b, s, a, sn] += 1.0
    t_n[b, s, a] = n_old + 1
    c = t_counts[b, s, a]
    cv, nu = _cv_nu(c, shift, a_tot, True, logs)
    t_cv[b, s, a] = cv
    t_nu[b, s, a] = nu
    if n_old + 1 > k:
        S = c.shape[0]
        for j in range(S):
            head[j] = c[j] - t_tail[b, s, a, j]
        cvh, _ = _cv_nu(head, shift, a_tot, False, logs)
        zh = cvh - cv
        t_zh[b, s, a] = zh
        t_z[b, s, a] = zh + 0.0 if alpha == 0.0 else zh + alpha * np.sqrt(factor * nu)


def _zeta_value(b, s, a, tr, pr):
    """``_ZetaBase.zeta_values`` of one pair: the negative-value rule, +inf (or 0) where undefined."""
    t_n, t_nu, t_zh, t_z = tr.n, tr.nu, tr.zeta_hat, tr.zeta
    k, alpha, factor, negative, before_unknown = pr.k, pr.alpha, pr.factor, pr.negative, pr.before_unknown
    if negative == NEGATIVE_ABS:  # Lemma 3's |zeta_hat| + margin
        z = abs(t_zh[b, s, a])
        z = z + 0.0 if alpha == 0.0 else z + alpha * np.sqrt(factor * t_nu[b, s, a])
    else:
        z = t_z[b, s, a]
        floor = 0.0 if negative == NEGATIVE_CLIP else _NEG_FLOOR
        if z < floor:  # np.maximum: NaN stays NaN
            z = floor
    if t_n[b, s, a] <= k or np.isnan(z):
        z = np.inf if before_unknown else 0.0
    return z


def _plan_pair(b, s, a, ag, pr):
    """The planning model's entry of one pair (LockstepAgent.planning_model) from the stored
    unknown / pin / bonus values: its reward and its row (zeros where pinned)."""
    T_hat, r_hat, unk, bonus, pin, plan_T, plan_r = ag.T_hat, ag.r_hat, ag.unk, ag.bonus, ag.pin, ag.plan_T, ag.plan_r
    r_max, r_unk, r_pin, absorbing = pr.r_max, pr.r_unk, pr.r_pin, pr.absorbing
    u = unk[b, s, a]
    p = pin[b, s, a]
    r = r_hat[b, s, a] + bonus[b, s, a]
    if u:
        r = r_unk if absorbing else r_max
    if p:
        r = r_pin
    plan_r[b, s, a] = r
    S = T_hat.shape[3]
    if (u and absorbing) or p:
        for j in range(S):
            plan_T[b, s, a, j] = 0.0
    else:
        for j in range(S):
            plan_T[b, s, a, j] = T_hat[b, s, a, j]


def _pair_rules(b, s, a, ag, tr, pr):
    """The strategy's unknown / bonus / pin of the pair run ``b`` just visited (``n >= 1`` now)."""
    n, m_arr, count_tot, bonus_add = ag.n, ag.m, ag.count_tot, ag.bonus_add
    unk, bonus, pin = ag.unk, ag.bonus, ag.pin
    unk_kind, bonus_kind, beta, m_zeta = pr.unk_kind, pr.bonus_kind, pr.beta, pr.m_zeta
    nn = n[b, s, a]
    z = 0.0
    if unk_kind == UNKNOWN_ZETA or bonus_kind == BONUS_ZETA:
        z = _zeta_value(b, s, a, tr, pr)
    if unk_kind == UNKNOWN_NEVER_TRIED:  # epsilon-greedy's optimistic initial values: never tried
        unk[b, s, a] = nn == 0.0
    elif unk_kind == UNKNOWN_RMAX:  # R-MAX
        unk[b, s, a] = nn + count_tot[b, s, a] < m_arr[b, s, a]
    elif unk_kind == UNKNOWN_ZETA:  # zeta-R-MAX, eq. 2
        unk[b, s, a] = not (z < m_zeta)
    if bonus_kind == BONUS_BEB:  # BEB
        bonus[b, s, a] = beta / (1.0 + (nn + bonus_add[b, s, a]))
    elif bonus_kind == BONUS_ZETA:  # zeta-EB, eq. 3
        sq = np.sqrt(z)
        bonus[b, s, a] = beta * (1.0 if np.isinf(sq) else sq / (1.0 + sq))
    pin[b, s, a] = pr.pin_untried and nn == 0.0 and (unk_kind == UNKNOWN_NONE or unk[b, s, a])


def _observe(b, s, a, sn, reward, ag, tr, pr):
    """LockstepAgent.observe for run ``b`` (arrival rewards, no terminal states), without planning."""
    counts, n, R_hat, T_hat, r_hat, prior, prior_tot = (
        ag.counts,
        ag.n,
        ag.R_hat,
        ag.T_hat,
        ag.r_hat,
        ag.prior,
        ag.prior_tot,
    )
    pend, pend_model = ag.pend, ag.pend_model
    has_prior = pr.has_prior
    S, A = T_hat.shape[1], T_hat.shape[2]
    counts[b, s, a, sn] += 1.0
    n[b, s, a] += 1.0
    old = R_hat[b, sn]
    R_hat[b, sn] = reward
    moved = R_hat[b, sn] != old
    nn = n[b, s, a]
    if has_prior:
        tot = nn + prior_tot[b, s, a]
        for j in range(S):
            T_hat[b, s, a, j] = (counts[b, s, a, j] + prior[b, s, a, j]) / tot
    else:
        for j in range(S):
            T_hat[b, s, a, j] = counts[b, s, a, j] / nn
    acc = 0.0
    for j in range(S):
        acc += T_hat[b, s, a, j] * R_hat[b, j]
    r_hat[b, s, a] = acc
    if moved:  # the learned reward of a state changed: every pair's expected reward may have
        for s2 in range(S):
            for a2 in range(A):
                acc = 0.0
                for j in range(S):
                    acc += T_hat[b, s2, a2, j] * R_hat[b, j]
                r_hat[b, s2, a2] = acc
    if pr.zeta:
        _track(b, s, a, sn, tr, pr)
    _pair_rules(b, s, a, ag, tr, pr)
    if moved:
        for s2 in range(S):
            for a2 in range(A):
                _plan_pair(b, s2, a2, ag, pr)
    else:
        _plan_pair(b, s, a, ag, pr)
    plist, pcount = ag.pair_list, ag.pair_count
    for w in range(2):  # the pair is pending for the agent's planner (0) and the model's (1)
        mask = pend if w == 0 else pend_model
        if moved:  # every pair's reward may have changed: the planner scans them all
            pcount[w, b] = -1
        if not mask[b, s, a]:
            mask[b, s, a] = True
            c = pcount[w, b]
            if c >= 0:
                plist[w, b, c] = s * A + a
                pcount[w, b] = c + 1


def _update(b, w, T, r, pend, ag, inc, pr):
    """Run ``b``'s incremental planner ``inc`` brought up to date with ``(T, r)``; its pending
    pairs are the mask ``pend`` and the list ``w`` (0: the agent's plan, 1: the learned model's
    greedy policy), both cleared. Returns the improvement checks."""
    plist, pcount = ag.pair_list, ag.pair_count
    gamma, tol, max_rank, refresh_every, max_iter = pr.gamma, pr.tol, pr.max_rank, pr.refresh_every, pr.max_iter
    S, A = r.shape[1], r.shape[2]
    k = inc_update_run(b, T, r, pend, plist[w], pcount[w], gamma, tol, max_rank, refresh_every, max_iter, inc)
    c = pcount[w, b]
    if c < 0:
        for s in range(S):
            for a in range(A):
                pend[b, s, a] = False
    else:
        for i in range(c):
            f = plist[w, b, i]
            pend[b, f // A, f % A] = False
    pcount[w, b] = 0
    return k


def _plan_all(ag, inc, pr):
    """LockstepAgent.plan: the incremental planner brought up to date in every run."""
    counters = ag.counters
    rounds = 1
    for b in range(ag.plan_r.shape[0]):
        k = _update(b, 0, ag.plan_T, ag.plan_r, ag.pend, ag, inc, pr)
        if k > rounds:
            rounds = k
    counters[0] = 0
    counters[1] += 1
    counters[2] += rounds


def _step_run(b, st, a, u, cdf, R_state, ag, tr, pr):
    """The environment's successor of ``(st, a)`` by inversion of ``u`` (sample_successors), then
    the agent learns from it; returns the successor."""
    S = cdf.shape[3]
    c = b if cdf.shape[0] > 1 else 0
    k = 0
    for j in range(S):
        if cdf[c, st, a, j] < u:
            k += 1
    sn = min(k, S - 1)
    _observe(b, st, a, sn, R_state[sn], ag, tr, pr)
    return sn


def _act(b, st, t, ag, inc, pr):
    """LockstepAgent.act for run ``b``: the policy's action, random w.p. epsilon (uniforms u, v of
    step ``t`` of the run's own stream, drawn beforehand)."""
    pol, eps = inc.policy, pr.epsilon
    a = pol[b, st]
    if eps > 0.0:
        au = ag.uniforms
        A = ag.n.shape[2]
        if au[b, 2 * t] < eps:
            a = min(int(au[b, 2 * t + 1] * A), A - 1)
    return a


def _values(Tt, rt, b, pol, eps, gamma, M, rhs, piv):
    """Exact V^pi of run ``b``'s policy (epsilon-greedy mixture with ``eps > 0``) in the true model
    ``Tt`` (R or 1, S, A, S), ``rt`` (R or 1, S, A), into ``rhs`` (S,): ``policy_evaluation``'s
    solve of ``(I - gamma P) V = r``, the same bits. ``M`` (S, S) gets the matrix transposed (that
    is, in LAPACK's column order), ``piv`` (S,) int32 its pivots."""
    c = b if Tt.shape[0] > 1 else 0
    S, A = Tt.shape[1], Tt.shape[2]
    for s in range(S):
        for j in range(S):
            M[j, s] = 0.0
        rhs[s] = 0.0
        if eps > 0.0:
            for a in range(A):
                w = eps / A
                if a == pol[b, s]:
                    w += 1.0 - eps
                for j in range(S):
                    M[j, s] += w * Tt[c, s, a, j]
                rhs[s] += w * rt[c, s, a]
        else:
            a = pol[b, s]
            for j in range(S):
                M[j, s] = Tt[c, s, a, j]
            rhs[s] = rt[c, s, a]
        for j in range(S):
            M[j, s] = (1.0 if s == j else 0.0) - gamma * M[j, s]
    info = _xgesv(_GESV_KIND, S, 1, M.ctypes, S, piv.ctypes, rhs.ctypes, S)
    if info != 0:
        raise ValueError("singular policy evaluation matrix")


def _same_policy(pol, key, b):
    for s in range(pol.shape[1]):  # noqa: SIM110 (a plain loop compiles)
        if pol[b, s] != key[b, s]:
            return False
    return True


def _record(b, j, known, ag, inc, minc, mc, pr, out):
    """run_agent's record ``j`` of run ``b``: the learned model's greedy policy (its own incremental
    planner) and the agent's acting policy (its rows in ``Tmix``, ``rmix``: the epsilon mixtures),
    each evaluated at the start state in the true model, kept up to date from the run's last
    record (``known``: there was one since the true model was set)."""
    m_pol = minc.policy
    Tt, rt, Tmix, rmix, v_star, start, key_m, key_a, _valid, ev_m, ev_a, g_metric = mc
    model_err, agent_err, vstar_rec = out
    _update(b, 1, ag.T_hat, ag.r_hat, ag.pend_model, ag, minc, pr)
    eval_update_run(b, Tt, rt, m_pol, key_m, known, g_metric, ev_m)
    eval_update_run(b, Tmix, rmix, inc.policy, key_a, known, g_metric, ev_a)
    model_err[b, j] = v_star[b] - ev_m.V[b, start]
    agent_err[b, j] = v_star[b] - ev_a.V[b, start]
    vstar_rec[b, j] = v_star[b]


def _experiment_segment(t0, t1, final, ag, tr, inc, minc, mc, pr, env_u, cdf, R_state, loop, out, rounds):
    """Steps ``t0 .. t1 - 1`` of run_agent (records at ``rec_steps``, resets every
    ``reset_every`` steps), and the last record if ``final``. ``env_u`` (R, t1 - t0) and the agent's
    uniforms (R, 2 (t1 - t0)) cover exactly these steps. ``loop`` = (states, rec_steps, rec (1,),
    reset_every, start); ``rounds`` (at least t1 - t0,) int64 scratch.

    The runs are independent, so the segment runs them one after the other, each through all of
    its steps (its arrays stay in the cache), not in lockstep: the same numbers in another order.
    What the lockstep agent counts across runs (its plans, and for each plan the most
    improvement checks of any run) is added up as the lockstep loop would."""
    states, rec_steps, rec, reset_every, start = loop
    valid = mc.valid
    R = states.shape[0]
    replan_every = pr.replan_every
    counters = ag.counters
    K = rec_steps.shape[0]
    for p in range(t1 - t0):  # for each plan of the segment: the most checks over runs
        rounds[p] = 1
    known0 = valid[0]  # every run has been recorded before this segment
    j, since, n_plan = rec[0], counters[0], 0
    for b in range(R):
        j, since, n_plan, known = rec[0], counters[0], 0, known0
        for t in range(t0, t1):
            if j < K and t == rec_steps[j]:
                _record(b, j, known, ag, inc, minc, mc, pr, out)
                known = True
                j += 1
            if t > 0 and t % reset_every == 0:
                states[b] = start
            a = _act(b, states[b], t - t0, ag, inc, pr)
            states[b] = _step_run(b, states[b], a, env_u[b, t - t0], cdf, R_state, ag, tr, pr)
            since += 1
            if since >= replan_every:
                k = _update(b, 0, ag.plan_T, ag.plan_r, ag.pend, ag, inc, pr)
                if k > rounds[n_plan]:
                    rounds[n_plan] = k
                n_plan += 1
                since = 0
        if final:
            _record(b, j, known, ag, inc, minc, mc, pr, out)
            known = True
        if known:
            valid[0] = True
    rec[0] = j
    counters[0] = since
    counters[1] += n_plan
    for p in range(n_plan):
        counters[2] += rounds[p]


def _pac_segment(t0, t1, ag, tr, inc, pr, env_u, cdf, R_state, pm, events, sa):
    """Steps ``t0 .. t1 - 1`` of measure_sample_complexity: score each run's policy at its state
    in the true MDP (its evaluation kept up to date where the policy changed: a rank-one update
    per changed state, :func:`_eval_update_run`), act, learn, plan, record the pairs that became
    known and the checkpoints. ``pm`` = (Tt (1,S,A,S), rt (1,S,A), thresh (S,), pol_prev, ev,
    count, states, ckpt, ci (1,), curve, track, ever_known, n_eval (1,)); ``events`` = (ints
    (cap, 5): run, step, s, a, n; l1 (cap,); n (1,)); ``sa`` (R, 3) int64 scratch."""
    Tt, rt, thresh, pol_prev, ev, count, states, ckpt, ci, curve, track, ever_known, n_eval = pm
    V_pi = ev.V
    ev_int, ev_l1, n_ev = events
    T_hat, n, unk, counters = ag.T_hat, ag.n, ag.unk, ag.counters
    pol = inc.policy
    gamma, replan_every = pr.gamma, pr.replan_every
    R = states.shape[0]
    S = T_hat.shape[1]
    K = ckpt.shape[0]
    # sa[b]: (s, a, unknown before) of this step of run b
    for t in range(t0, t1):
        for b in range(R):
            if not _same_policy(pol, pol_prev, b):
                eval_update_run(b, Tt, rt, pol, pol_prev, True, gamma, ev)
                n_eval[0] += 1
            st = states[b]
            if V_pi[b, st] < thresh[st]:
                count[b] += 1
            a = pol[b, st]
            sa[b, 0], sa[b, 1], sa[b, 2] = st, a, unk[b, st, a]
            states[b] = _step_run(b, st, a, env_u[b, t - t0], cdf, R_state, ag, tr, pr)
        counters[0] += 1
        if counters[0] >= replan_every:
            _plan_all(ag, inc, pr)
        if track:
            for b in range(R):
                s, a = sa[b, 0], sa[b, 1]
                if sa[b, 2] and not unk[b, s, a]:
                    e = n_ev[0]
                    ev_int[e, 0], ev_int[e, 1], ev_int[e, 2], ev_int[e, 3] = b, t, s, a
                    ev_int[e, 4] = int(n[b, s, a])
                    acc = 0.0
                    for j in range(S):
                        acc += abs(T_hat[b, s, a, j] - Tt[0, s, a, j])
                    ev_l1[e] = acc
                    n_ev[0] = e + 1
                if not unk[b, s, a]:
                    ever_known[b, s, a] = True
        while ci[0] < K and ckpt[ci[0]] == t + 1:
            for b in range(R):
                curve[b, ci[0]] = count[b]
            ci[0] += 1


inc_update: Any = None
inc_update_run: Any = None
eval_update: Any = None
eval_update_run: Any = None
experiment_segment: Any = None
pac_segment: Any = None


def build() -> str | None:
    """Import numba and compile-wrap the kernels, once (numba compiles each on its first call, or
    loads it from its on-disk cache); returns why it could not (None: built), also kept in
    :data:`UNAVAILABLE_REASON`. Without numba, or without the private internals used here, the
    package runs the numpy planner and the python engine."""
    global njit, HAVE_NUMBA, PIVOT_DTYPE, UNAVAILABLE_REASON, _xgesv, _GESV_KIND
    global inc_update, inc_update_run, eval_update, eval_update_run, experiment_segment, pac_segment
    global inv_dd, _rank_one, _fresh, _lim_off, _switch, _check, _bound, _check_some, _inc_update_run
    if HAVE_NUMBA or UNAVAILABLE_REASON != _NOT_BUILT:
        return UNAVAILABLE_REASON
    try:
        # deliberately lazy: numba costs 2-3 s to import, which only a compiled run needs
        from numba import njit as _njit  # lazy: numba is heavy, only for a compiled run
        from numba import types  # lazy: numba is heavy, only for a compiled run
        from numba.np.linalg import (  # lazy: numba is heavy, only for a compiled run
            _LAPACK,
            F_INT_nptype,
            get_blas_kind,
        )

        # numba's own LAPACK solve (what its np.linalg.solve calls), without the allocations, so
        # that the engine's kernels can run without reference counting
        xgesv = _LAPACK().numba_xgesv(types.float64)
        gesv_kind = ord(get_blas_kind(types.float64, "solve"))
    except (ImportError, AttributeError) as exc:  # numba absent, or without the internals used here
        UNAVAILABLE_REASON = f"the compiled module could not be built: {type(exc).__name__}: {exc}"
        return UNAVAILABLE_REASON
    njit, _xgesv, _GESV_KIND, PIVOT_DTYPE = _njit, xgesv, gesv_kind, F_INT_nptype
    # reassociation lets the compiler vectorise the dot products of the planner (rounding-level
    # differences from the numpy class, absorbed by the tolerance rules); no fast-math NaN/inf
    # assumptions. What the engine's kernels call is inlined: a call that passes a few dozen
    # arrays costs their reference counting, more than the arithmetic of these small functions
    # (the planner is not: inlined, it compiled slower and ran slower, measured).
    _FM = {"reassoc", "contract"}
    _inl = {"cache": True, "inline": "always"}
    inv_dd = njit(cache=True, fastmath=_FM)(inv_dd)
    _rank_one = njit(fastmath=_FM, **_inl)(_rank_one)
    _fresh = njit(fastmath=_FM, **_inl)(_fresh)
    _lim_off = njit(fastmath=_FM, **_inl)(_lim_off)
    _switch = njit(fastmath=_FM, **_inl)(_switch)
    _check = njit(fastmath=_FM, **_inl)(_check)
    _bound = njit(fastmath=_FM, **_inl)(_bound)
    _check_some = njit(fastmath=_FM, **_inl)(_check_some)
    inc_update_run = _inc_update_run = njit(cache=True, fastmath=_FM, _nrt=False)(_inc_update_run)
    inc_update = njit(cache=True, fastmath=_FM)(_inc_update)
    eval_update_run = njit(cache=True, fastmath=_FM, _nrt=False)(_eval_update_run)
    eval_update = njit(cache=True)(_eval_update)
    for _name in (
        "_cv_nu", "_track", "_zeta_value", "_plan_pair", "_pair_rules", "_observe", "_update", "_plan_all", "_step_run",
        "_act", "_values", "_same_policy", "_record",
    ):  # fmt: skip
        globals()[_name] = njit(**_inl)(globals()[_name])
    experiment_segment = njit(cache=True, _nrt=False)(_experiment_segment)
    pac_segment = njit(cache=True, _nrt=False)(_pac_segment)
    HAVE_NUMBA, UNAVAILABLE_REASON = True, None
    return None
