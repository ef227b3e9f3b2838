"""Planning in finite MDPs, batched over leading axes of independent problems.

All planners take ``T`` of shape ``(..., S, A, S)`` and an expected immediate reward ``r`` of
shape ``(..., S, A)`` (see :func:`zeta_theory.rl.mdp.expected_rewards`). Rows of ``T`` may be
substochastic: a row summing to 0 makes ``Q(s, a) = r[s, a]`` exactly, which is how agents pin an
unknown pair to an optimistic value (R-MAX's fictitious absorbing state).

* :func:`value_iteration` -- discounted value iteration, warm-startable, stopping when the
  sup-norm Bellman residual of every problem is below ``tol``; the residual is reported.
* :func:`policy_iteration` -- exact (Howard) policy iteration by batched linear solves,
  warm-startable from a policy; it ends with the exact optimal values of the final policy.
* :func:`backward_induction` -- finite-horizon optimal values and policies.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from zeta_theory.rl._compiled import KERNEL_STATS, PlannerState
from zeta_theory.rl.backends import compiled_available, compiled_unavailable_reason, resolve
from zeta_theory.validation import check_int, check_real, check_rewards, check_transitions

__all__ = [
    "IncrementalPI",
    "PICore",
    "PlanResult",
    "backward_induction",
    "bellman_q",
    "greedy",
    "policy_iteration",
    "row_supports",
    "value_iteration",
]


@dataclass(frozen=True)
class PlanResult:
    """Result of a discounted planner.

    ``V`` (..., S), ``Q`` (..., S, A), ``policy`` (..., S) greedy actions; ``residual`` (...) the
    sup-norm Bellman residual ``max_s |(BV)(s) - V(s)|`` of the returned ``V``; ``n_iter`` the
    number of sweeps (value iteration) or improvement steps (policy iteration); ``converged``
    whether every problem met the stopping rule.
    """

    V: np.ndarray
    Q: np.ndarray
    policy: np.ndarray
    residual: np.ndarray
    n_iter: int
    converged: bool


def _flat(T):
    S, A = T.shape[-3], T.shape[-2]
    return T.reshape(T.shape[:-3] + (S * A, T.shape[-1]))


def bellman_q(T: np.ndarray, r: np.ndarray, V: np.ndarray, gamma: float) -> np.ndarray:
    """``Q[..., s, a] = r[..., s, a] + gamma * sum_s' T[..., s, a, s'] V[..., s']``."""
    S, A = T.shape[-3], T.shape[-2]
    TV = np.matmul(_flat(T), V[..., None])[..., 0]
    return r + gamma * TV.reshape(TV.shape[:-1] + (S, A))


def _max_last(Q: np.ndarray) -> np.ndarray:
    """``Q.max(axis=-1)``; for few actions an elementwise maximum over the action slices is much
    faster than numpy's reduction along a short last axis."""
    A = Q.shape[-1]
    if A > 8:
        return Q.max(axis=-1)
    out = Q[..., 0].copy()
    for a in range(1, A):
        np.maximum(out, Q[..., a], out=out)
    return out


def _best_actions(Q: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Policy iteration's switch targets: the first action whose ``Q`` lies within
    ``tol * (1 + |max Q|)`` of the maximum (so that actions tied up to rounding are told apart by
    their index, not by the rounding of their values), and the maximum ``max_a Q``."""
    q_max = _max_last(Q)
    near = (q_max - tol * (1.0 + np.abs(q_max)))[..., None] <= Q
    return np.argmax(near, axis=-1), q_max


def greedy(Q: np.ndarray) -> np.ndarray:
    """Greedy actions (first maximiser on ties)."""
    return np.argmax(Q, axis=-1)


def _check_common(T, r, gamma):
    T = np.asarray(T, dtype=np.float64)
    r = np.asarray(r, dtype=np.float64)
    if T.ndim < 3 or T.shape[-1] != T.shape[-3]:
        raise ValueError(f"T must have shape (..., S, A, S), got shape {T.shape}")
    if r.shape[-2:] != T.shape[-3:-1]:
        raise ValueError(f"r must have shape (..., S, A) = (..., {T.shape[-3]}, {T.shape[-2]}), got shape {r.shape}")
    T = check_transitions(T, "T", substochastic=True)
    r = check_rewards(r, "r")
    gamma = check_real(gamma, "gamma", low=0.0, high=1.0, low_open=True, high_open=True)
    batch = np.broadcast_shapes(T.shape[:-3], r.shape[:-2])
    T = np.broadcast_to(T, batch + T.shape[-3:])
    r = np.broadcast_to(r, batch + r.shape[-2:])
    return T, r, gamma, batch


def value_iteration(T, r, gamma: float, *, V0=None, tol: float = 1e-8, max_iter: int = 100_000) -> PlanResult:
    """Discounted value iteration ``V <- max_a (r + gamma T V)``, batched.

    Stops when the sup-norm residual ``max_s |BV - V|`` is below ``tol`` for every problem, or after
    ``max_iter`` sweeps. ``V0`` (..., S) warm-starts it (for instance from the previous step's values).
    The returned ``V`` is within ``residual / (1 - gamma)`` of the optimum in sup norm.
    """
    T, r, gamma, batch = _check_common(T, r, gamma)
    tol = check_real(tol, "tol", low=0.0, low_open=True)
    max_iter = check_int(max_iter, "max_iter", low=1)
    return _vi_core(T, r, gamma, batch, V0, tol, max_iter)


def _vi_core(T, r, gamma, batch, V0, tol, max_iter) -> PlanResult:
    """Value iteration on validated, broadcast (batch..., S, A, S) / (batch..., S, A) arrays (the
    agents' own models are valid by construction and skip :func:`_check_common` on every plan)."""
    S, A = T.shape[-1], T.shape[-2]
    B = int(np.prod(batch, dtype=np.int64))
    Tf = _flat(T).reshape((B, S * A, S))
    rb = r.reshape((B, S, A))
    V = np.zeros((B, S)) if V0 is None else np.array(np.broadcast_to(V0, batch + (S,)), dtype=np.float64).reshape(B, S)
    n = 0
    active = np.arange(B)
    Ta, ra, Va = Tf, rb, V.copy()
    # sweep only the problems that have not met the stopping rule yet (compacted when some stop)
    while n < max_iter and active.size:
        # einsum beats stacked matmul (one gemv per problem) for batches of small MDPs
        Q = ra + gamma * np.einsum("bkt,bt->bk", Ta, Va).reshape((active.size, S, A))
        V_new = _max_last(Q)
        res = np.abs(V_new - Va).max(axis=-1)
        Va = V_new
        n += 1
        done = res < tol
        if done.any():
            V[active] = Va
            keep = ~done
            active, Ta, ra, Va = active[keep], Ta[keep], ra[keep], Va[keep]
    if active.size:
        V[active] = Va
    V = V.reshape(batch + (S,))
    # Q and the residual are those of the returned V
    Q = bellman_q(T, r, V, gamma)
    residual = np.abs(_max_last(Q) - V).max(axis=-1)
    return PlanResult(V, Q, greedy(Q), residual, n, bool(np.all(residual < tol)))


def _policy_values(P, rp, gamma, eye):
    """``(I - gamma P)^-1 rp`` for rows ``P`` (k, S, S) and rewards ``rp`` (k, S) of policies."""
    return np.linalg.solve(eye - gamma * P, rp[..., None])[..., 0]


def _evaluate(T, r, policy, gamma, eye, idx=None):
    """Exact values of deterministic policies; T (B, S, A, S), r (B, S, A), policy (B, S).

    With ``idx``, only problems ``idx`` are evaluated (rows gathered without copying ``T``)."""
    B, S = policy.shape
    si = np.arange(S)[None, :]
    if idx is None:
        bi = np.arange(B)[:, None]
        pol = policy
    else:
        bi = idx[:, None]
        pol = policy[idx]
    return _policy_values(T[bi, si, pol], r[bi, si, pol], gamma, eye)


def policy_iteration(T, r, gamma: float, *, policy0=None, max_iter: int = 1000, tol: float = 1e-10) -> PlanResult:
    """Exact policy iteration, batched: evaluate by linear solve, improve greedily, repeat.

    An action is switched only when it improves ``Q`` by more than ``tol * (1 + |Q|)`` (so ties
    never cycle). ``policy0`` (..., S) warm-starts it; a warm start close to the answer usually
    needs one or two improvement steps. The result's ``V`` is the exact value of the returned
    policy and ``residual`` its Bellman residual.
    """
    T, r, gamma, batch = _check_common(T, r, gamma)
    max_iter = check_int(max_iter, "max_iter", low=1)
    S, A = T.shape[-1], T.shape[-2]
    B = int(np.prod(batch, dtype=np.int64))
    Tb = T.reshape((B, S, A, S))
    rb = r.reshape((B, S, A))
    if policy0 is None:
        policy = np.argmax(rb, axis=-1)
    else:
        p0 = np.asarray(policy0)
        if p0.dtype.kind not in "iu" or (p0.size and (p0.min() < 0 or p0.max() >= A)):
            raise ValueError(f"policy0 must hold integer actions in 0..{A - 1}, got {p0!r}")
        try:
            policy = np.array(np.broadcast_to(p0, batch + (S,)), dtype=np.intp).reshape(B, S)
        except ValueError:
            raise ValueError(f"policy0 of shape {p0.shape} must broadcast to {batch + (S,)}") from None
    V, Q, policy, residual, n, converged = _pi_core(
        Tb, rb, gamma, policy, np.zeros((B, S)), np.ones(B, dtype=bool), np.eye(S), max_iter, tol
    )
    assert residual is not None  # _pi_core computes it unless residual=False
    return PlanResult(
        V.reshape(batch + (S,)),
        Q.reshape(batch + (S, A)),
        policy.reshape(batch + (S,)),
        residual.reshape(batch),
        n,
        converged,
    )


class PICore(NamedTuple):
    """What :func:`_pi_core` returns: values, Q, greedy policy (updated in place), the final
    Bellman residual (None when not asked for), the number of improvement rounds, convergence."""

    V: np.ndarray
    Q: np.ndarray
    policy: np.ndarray
    residual: np.ndarray | None
    rounds: int
    converged: bool


def _pi_core(
    Tb, rb, gamma, policy, V, stale, eye, max_iter=1000, tol=1e-10, P0=None, rp0=None, residual=True
) -> PICore:
    """Policy iteration on validated (B, S, A, S) / (B, S, A) arrays; ``policy`` and ``V`` (B, S)
    are updated in place; ``V`` must be exact for ``policy`` where ``stale`` is False. ``P0``,
    ``rp0``: optional rows and rewards (B, S, S) / (B, S) of the initial ``policy`` (the caller
    has them already). ``residual=False`` skips the final residual (None is returned)."""
    B, S, _A = rb.shape
    bi = np.arange(B)[:, None]
    si = np.arange(S)[None, :]
    idx = np.nonzero(stale)[0]
    whole = idx.size == B
    if idx.size:
        if P0 is None:
            Vi = _evaluate(Tb, rb, policy, gamma, eye, None if whole else idx)
        else:
            Vi = _policy_values(P0, rp0, gamma, eye) if whole else _policy_values(P0[idx], rp0[idx], gamma, eye)
        if whole:
            V = Vi
        else:
            V[idx] = Vi
    Q = bellman_q(Tb, rb, V, gamma)
    n = 0
    converged = False
    check = None  # problems to test for improvement: all at first, then those just re-evaluated
    while True:
        n += 1
        if check is None:
            Qc, pc, bc = Q, policy, bi
        else:
            Qc, pc, bc = Q[check], policy[check], np.arange(check.size)[:, None]
        best, q_best = _best_actions(Qc, tol)
        q_cur = Qc[bc, si, pc]
        switch = (q_best > q_cur + tol * (1.0 + np.abs(q_cur))) & (best != pc)
        local = np.nonzero(switch.any(axis=-1))[0]
        if local.size == 0:
            converged = True
            break
        if n >= max_iter:
            break
        active = local if check is None else check[local]
        policy[active] = np.where(switch[local], best[local], pc[local])
        # re-evaluate only the problems whose policy changed
        Va = _evaluate(Tb, rb, policy, gamma, eye, active)
        V[active] = Va
        Q[active] = bellman_q(Tb[active], rb[active], Va, gamma)
        check = active
    res = np.abs(_max_last(Q) - V).max(axis=-1) if residual else None
    return PICore(V, Q, policy, res, n, converged)


def backward_induction(T, r, horizon: int, *, terminal=None) -> tuple[np.ndarray, np.ndarray]:
    """Finite-horizon optimal values and policies (undiscounted), batched.

    Returns ``V`` of shape ``(H + 1, ..., S)`` with ``V[t]`` the optimal value with ``H - t``
    steps to go (``V[H]`` = ``terminal``, zeros by default) and ``policy`` of shape
    ``(H, ..., S)`` with ``policy[t]`` the optimal action at time ``t``.
    """
    T = np.asarray(T, dtype=np.float64)
    r = np.asarray(r, dtype=np.float64)
    H = check_int(horizon, "horizon", low=0)
    batch = np.broadcast_shapes(T.shape[:-3], r.shape[:-2])
    T = np.broadcast_to(T, batch + T.shape[-3:])
    r = np.broadcast_to(r, batch + r.shape[-2:])
    S = T.shape[-1]
    V = np.zeros((H + 1,) + batch + (S,))
    if terminal is not None:
        V[H] = terminal
    pol = np.zeros((H,) + batch + (S,), dtype=np.intp)
    for t in range(H - 1, -1, -1):
        Q = bellman_q(T, r, V[t + 1], 1.0)
        pol[t] = np.argmax(Q, axis=-1)
        V[t] = _max_last(Q)
    return V, pol


def row_supports(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each row of ``T`` (..., S): the indices of its nonzero entries, in increasing order
    and first along the last axis (the rest is padding), and their number."""
    nz = T != 0
    return np.argsort(~nz, axis=-1, kind="stable").astype(np.int64), nz.sum(-1).astype(np.int64)


class IncrementalPI:
    """Exact policy iteration kept up to date while the model changes a few entries at a time.

    Holds, for ``B`` problems (runs) at once, a policy ``policy`` (B, S), its exact values ``V``
    (B, S), the inverse ``N = (I - gamma P_pi)^-1`` (B, S, S) of its evaluation matrix and
    ``Q = r + gamma T V_Q`` for values ``V_Q`` (B, S) of the last exact backup. :meth:`update`
    takes the new ``(T, r)`` and the pairs whose rows of ``T`` may have changed, and returns with
    the policy that warm-started policy iteration (:func:`policy_iteration`'s rule: an action is
    switched only when it improves ``Q`` by more than ``tol * (1 + |Q|)``, to the first maximiser)
    reaches from the current one:

    * a changed row or reward under the current policy changes ``V`` by a rank-one
      (Sherman-Morrison) update of ``N``: ``O(S^2)`` per run instead of a solve's ``O(S^3)``;
    * a changed pair off the policy changes one entry of ``Q``;
    * a run is checked for improvement exactly (a batched backup) only when the bound
      ``Q(s, a) + gamma |T(s, a)|_1 max_t (V - V_Q)(t) <= V(s) + tol (1 + |V(s)|)`` fails for some
      ``(s, a)``: where it holds no action can be switched, since ``Q`` of the current values is
      the stored one plus ``gamma T(s, a) (V - V_Q)`` and ``T >= 0`` (the signed maximum: when
      values only fall, as a bonus that shrinks makes them, the bound is below ``Q``). The
      compiled twin checks only the states where the bound fails, when there are at most
      :data:`zeta_theory.rl._compiled.PARTIAL_STATES` of them (the same switches: the others
      provably keep their actions);
    * runs whose policy switches go through improvement rounds with rank-one updates per switched
      state.

    A run is re-evaluated from scratch (inverse and solve) when more than ``max_rank`` of its rows
    change at once, after ``refresh_every`` rank-one updates, or when the Bellman equation of its
    policy is off by more than ``1e-12 (1 + max |V|)`` (rounding drift). Arrays are validated by
    the caller (the agents' models are valid by construction).

    Roles: with ``engine="compiled"`` (what ``"auto"`` picks where numba is there) this is the
    product, the agents' default ``planner="pi"``, run by the compiled kernel
    :func:`zeta_theory.rl._compiled.inc_update`. With ``engine="python"`` it runs this class's own
    numpy code: a test oracle of the kernel (slower than the reference planner on small MDPs, so
    ``"auto"`` without numba plans with the reference planner instead); the tests compare them.
    ``engine``: ``"auto"``, ``"python"`` or ``"compiled"`` (:mod:`zeta_theory.rl.backends`; the
    old ``"numpy"`` / ``"numba"`` with a DeprecationWarning).
    """

    def __init__(
        self,
        T,
        r,
        gamma: float,
        policy,
        *,
        tol: float = 1e-10,
        max_iter: int = 1000,
        max_rank: int = 6,
        refresh_every: int = 1000,
        engine: str = "auto",
    ):
        B, S, A, _ = T.shape
        self.gamma, self.tol, self.max_iter = float(gamma), float(tol), int(max_iter)
        self.max_rank, self.refresh_every = int(max_rank), int(refresh_every)
        self._bi = np.arange(B)
        self._si = np.arange(S)[None, :]
        self._eye = np.eye(S)
        self.policy = np.array(policy, dtype=np.intp)
        self.V = np.zeros((B, S))
        self.V_Q = np.zeros((B, S))
        self.Q = np.zeros((B, S, A))
        self.N = np.zeros((B, S, S))
        self.P = np.zeros((B, S, S))
        self.rp = np.zeros((B, S))
        self.r = np.array(r, dtype=np.float64)
        self.rowsum = T.sum(-1)
        #: the nonzero entries of each row of T (indices first, in order; the compiled engine's
        #: backups run over them) and their number
        self.supp, self.nnz = row_supports(T)
        self._n_rank_one = np.zeros(B, dtype=np.int64)
        #: improvement checks of the last update (1 when no run needed one)
        self.rounds = 0
        #: counters: rank-one updates, exact backups (runs), re-evaluations from scratch (runs),
        #: updates the bound proved unchanged (the compiled twin also counts improvement rounds it
        #: proved empty), checks of a few states (compiled twin only)
        self.stats = dict.fromkeys(KERNEL_STATS, 0)
        _, engine = resolve(engine=engine, where="IncrementalPI")
        if engine == "compiled" and not compiled_available():
            raise ValueError(
                f"engine='compiled' cannot run here: {compiled_unavailable_reason()}; use engine='python' or 'auto'"
            )
        #: "compiled" (the twin, zeta_theory.rl._compiled.inc_update) or "python" (this class's numpy code)
        self.engine = engine if engine != "auto" else ("compiled" if compiled_available() else "python")
        self._fresh(T, self.r, self._bi)
        self.rounds = self._pi(T, self.r, self._bi)

    # -- exact pieces
    def _fresh(self, T, r, idx):
        """Evaluate the policies of runs ``idx`` from scratch: rows, inverse, values, Q."""
        pol = self.policy[idx]
        bi = idx[:, None]
        P = T[bi, self._si, pol]
        rp = r[bi, self._si, pol]
        N = np.linalg.inv(self._eye - self.gamma * P)
        self.P[idx], self.rp[idx], self.N[idx] = P, rp, N
        self.V[idx] = np.einsum("bij,bj->bi", N, rp)
        self._n_rank_one[idx] = 0
        self.stats["fresh"] += idx.size
        self._backup(T, r, idx)

    def _backup(self, T, r, idx):
        V = self.V[idx]
        self.Q[idx] = bellman_q(T[idx], r[idx], V, self.gamma)
        self.V_Q[idx] = V
        self.stats["backups"] += idx.size

    def _set_rows(self, T, r, b, s, fresh):
        """The policy rows ``(b, s)`` (distinct pairs; several per run allowed) now hold the rows
        and rewards of ``T``, ``r`` under ``policy``: one batched Woodbury (for one row per run,
        Sherman-Morrison) update of ``N`` and the exact new values ``V``. Runs with more than
        ``max_rank`` changed rows, and the runs ``fresh``, are left to a re-evaluation from
        scratch: returns those runs."""
        if fresh.size and b.size:
            keep = ~np.isin(b, fresh)
            b, s = b[keep], s[keep]
        if b.size == 0:
            return fresh
        order = np.argsort(b, kind="stable")
        b, s = b[order], s[order]
        new = np.empty(b.size, dtype=bool)
        new[0] = True
        np.not_equal(b[1:], b[:-1], out=new[1:])
        start = np.flatnonzero(new)
        gi = np.cumsum(new) - 1
        rank = np.arange(b.size) - start[gi]
        kmax = int(rank[-1] if start.size == 1 else rank.max()) + 1
        if kmax > self.max_rank:
            counts = np.diff(np.append(start, b.size))
            many = b[start[counts > self.max_rank]]
            fresh = np.union1d(fresh, many)
            keep = ~np.isin(b, many)
            if not keep.any():
                return fresh
            return self._set_rows(T, r, b[keep], s[keep], fresh)
        runs = b[start]
        m = runs.size
        g = self.gamma
        a = self.policy[b, s]
        S = self.V.shape[1]
        Sidx = np.zeros((m, kmax), dtype=np.intp)
        Sidx[gi, rank] = s
        D = np.zeros((m, kmax, S))
        D[gi, rank] = T[b, s, a] - self.P[b, s]
        rho = np.zeros((m, kmax))
        rho[gi, rank] = (r[b, s, a] - self.rp[b, s]) + g * np.einsum("ks,ks->k", D[gi, rank], self.V[b])
        whole = m == self._bi.size
        N = self.N if whole else self.N[runs]
        km = np.arange(m)[:, None]
        NU = N[km, :, Sidx].transpose(0, 2, 1)  # (m, S, kmax): the columns s of N
        DN = np.matmul(D, N)  # (m, kmax, S)
        C = np.eye(kmax) - g * np.take_along_axis(DN, Sidx[:, None, :], axis=2)
        X = np.linalg.solve(C, np.concatenate([DN, rho[:, :, None]], axis=2))
        N += g * np.matmul(NU, X[:, :, :S])
        if not whole:
            self.N[runs] = N
        self.V[runs] += np.matmul(NU, X[:, :, S:])[:, :, 0]
        self.P[b, s] = T[b, s, a]
        self.rp[b, s] = r[b, s, a]
        self._n_rank_one[runs] += kmax
        self.stats["rank_one"] += b.size
        return fresh

    def _pi(self, T, r, idx) -> int:
        """Policy iteration from the current policies of runs ``idx`` (values exact, ``Q`` exact for
        them): returns the number of improvement checks."""
        tol = self.tol
        check = idx
        n = 0
        while check.size:
            n += 1
            Qc = self.Q[check]
            pc = self.policy[check]
            kb = np.arange(check.size)[:, None]
            best, q_best = _best_actions(Qc, tol)
            q_cur = Qc[kb, self._si, pc]
            switch = (q_best > q_cur + tol * (1.0 + np.abs(q_cur))) & (best != pc)
            local = np.nonzero(switch.any(axis=-1))[0]
            if local.size == 0 or n >= self.max_iter:
                break
            active = check[local]
            sw = switch[local]
            self.policy[active] = np.where(sw, best[local], pc[local])
            lb, ls = np.nonzero(sw)
            fresh = self._set_rows(T, r, active[lb], ls, np.zeros(0, dtype=np.intp))
            if fresh.size:
                self._fresh(T, r, fresh)
            rest = np.setdiff1d(active, fresh, assume_unique=True) if fresh.size else active
            if rest.size:
                self._backup(T, r, rest)
                self._guard(T, r, rest)
            check = active
        return max(n, 1)

    def _guard(self, T, r, idx):
        """Re-evaluate from scratch the runs ``idx`` (Q exact for V) whose policy's Bellman equation
        is off by more than rounding, or that had many rank-one updates."""
        q_pol = self.Q[idx[:, None], self._si, self.policy[idx]]
        off = np.abs(q_pol - self.V[idx]).max(axis=-1) > 1e-12 * (1.0 + np.abs(self.V[idx]).max(axis=-1))
        off |= self._n_rank_one[idx] > self.refresh_every
        if off.any():
            self._fresh(T, r, idx[off])

    # -- the step
    def update(self, T, r, rows=None, policy=None) -> None:
        """Bring the plan up to date with the new model ``(T, r)``.

        ``rows``: ``(b, s, a)`` index arrays of the pairs whose row of ``T`` may have changed since
        the last call (None: any); changes of ``r`` are found by comparison. ``policy`` (B, S):
        the acting policy, if someone else changed it since (its runs restart from it)."""
        r = np.asarray(r, dtype=np.float64)
        if self.engine == "compiled":
            self._update_compiled(T, r, rows, policy)
            return
        fresh = np.zeros(0, dtype=np.intp)
        if policy is not None:
            ext = np.flatnonzero((policy != self.policy).any(axis=1))
            if ext.size:
                self.policy[ext] = policy[ext]
                fresh = ext
        if rows is None:
            fresh = self._bi
            self.rowsum = T.sum(-1)
            b = s = a = np.zeros(0, dtype=np.intp)
        else:
            b, s, a = (np.asarray(x, dtype=np.intp) for x in rows)
            if b.size:
                self.rowsum[b, s, a] = T[b, s, a].sum(-1)
        rb, rs, ra = np.nonzero(r != self.r)
        if rb.size:
            b, s, a = np.concatenate([b, rb]), np.concatenate([s, rs]), np.concatenate([a, ra])
        self.r = r.copy()
        if b.size:  # one entry per changed pair
            flat = np.unique((b * T.shape[1] + s) * T.shape[2] + a)
            b, s, a = np.unravel_index(flat, T.shape[:3])
            b, s, a = b.astype(np.intp), s.astype(np.intp), a.astype(np.intp)
        on = a == self.policy[b, s]
        # policy rows that really changed get a rank-one update (off-policy ones only touch Q)
        ob, os_ = b[on], s[on]
        if ob.size:
            oa = a[on]
            moved = (T[ob, os_, oa] != self.P[ob, os_]).any(axis=-1) | (r[ob, os_, oa] != self.rp[ob, os_])
            ob, os_ = ob[moved], os_[moved]
        fresh = self._set_rows(T, r, ob, os_, fresh)
        if fresh.size:
            self._fresh(T, r, fresh)
        # keep Q = r + gamma T V_Q exact on the changed pairs
        if b.size:
            self.Q[b, s, a] = r[b, s, a] + self.gamma * np.einsum("ks,ks->k", T[b, s, a], self.V_Q[b])
        # which runs can switch? the bound proves "no" for most of them
        runs = np.unique(np.concatenate([b, fresh]))
        if runs.size == 0:
            self.rounds = 1
            return
        dV = (self.V[runs] - self.V_Q[runs]).max(axis=-1)
        V = self.V[runs]
        Qr = self.Q[runs]
        bound = Qr + (self.gamma * dV)[:, None, None] * self.rowsum[runs]
        ok = bound <= (V + self.tol * (1.0 + np.abs(V)))[..., None]
        ok[np.arange(runs.size)[:, None], self._si, self.policy[runs]] = True  # the current action
        safe = ok.reshape(runs.size, -1).all(axis=1)
        # a run proven safe keeps its policy; the others get an exact check (and rounds)
        self.stats["bound_skips"] += int(safe.sum())
        todo = runs[~safe]
        if todo.size:
            self._backup(T, r, todo)
            self._guard(T, r, todo)
        self.rounds = self._pi(T, r, todo) if todo.size else 1

    def _update_compiled(self, T, r, rows, policy):
        """:meth:`update` by the compiled twin (same algorithm, one run at a time)."""
        # deliberately lazy: the compiled module imports numba (this engine was checked available)
        from zeta_theory.rl._compiled import inc_update  # lazy: loads numba, only for a compiled run

        B, S, A = self.Q.shape
        if rows is None:
            changed = np.ones((B, S, A), dtype=bool)
        else:
            changed = np.zeros((B, S, A), dtype=bool)
            changed[rows] = True
        if policy is not None:
            ext = np.flatnonzero((policy != self.policy).any(axis=1))
            if ext.size:  # someone else set these runs' policies: restart them from it
                self.policy[ext] = policy[ext]
                changed[ext] = True
                self.r[ext] = np.nan  # every reward counts as changed
        state = self.kernel_state()
        self.rounds = int(
            inc_update(
                np.ascontiguousarray(T, dtype=np.float64),
                np.ascontiguousarray(r),
                changed,
                self.gamma,
                self.tol,
                self.max_rank,
                self.refresh_every,
                self.max_iter,
                state,
            )
        )
        self.add_kernel_stats(state)

    def kernel_state(self) -> PlannerState:
        """The arrays the compiled planner updates in place (:class:`zeta_theory.rl._compiled.PlannerState`):
        policy, V, V_Q, Q, N, P, rp, r, rowsum, supp, nnz, rank-one counts, new counters (rank-one
        updates, backups, fresh evaluations, bound skips, partial checks), and scratch."""
        _B, S, A = self.Q.shape
        return PlannerState(
            policy=self.policy, V=self.V, V_Q=self.V_Q, Q=self.Q, N=self.N, P=self.P, rp=self.rp, r_prev=self.r,
            rowsum=self.rowsum, supp=self.supp, nnz=self.nnz, nrank=self._n_rank_one,
            stats=np.zeros(len(KERNEL_STATS), dtype=np.int64), dlist=np.zeros(S * A, dtype=np.int64),
            fails=np.zeros(S, dtype=np.int64), pend=np.zeros(S, dtype=np.int64), work=np.zeros((4, max(S, A))),
            M=np.zeros((S, S)),
        )  # fmt: skip

    def add_kernel_stats(self, state: PlannerState) -> None:
        """Add the counters of a :meth:`kernel_state`, after the compiled planner ran on it, to
        :attr:`stats`."""
        for k, v in zip(KERNEL_STATS, state.stats):
            self.stats[k] += int(v)
