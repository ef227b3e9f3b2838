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

from zeta_theory.validation import check_int, check_real, check_transitions, short_repr

__all__ = ["PlanResult", "backward_induction", "bellman_q", "greedy", "policy_iteration", "value_iteration"]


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
    if not np.isfinite(r).all():
        raise ValueError(f"r={short_repr(r)} must be finite (expected immediate rewards)")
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
        best = np.argmax(Qc, axis=-1)
        q_cur = Qc[bc, si, pc]
        q_best = Qc[bc, si, best]
        switch = q_best > q_cur + tol * (1.0 + np.abs(q_cur))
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
