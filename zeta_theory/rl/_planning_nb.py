"""Compiled twin of :class:`zeta_theory.rl.planning.IncrementalPI` (optional, needs numba).

The numpy class is the reference; this kernel runs the same algorithm one run at a time in
compiled loops (Sherman-Morrison updates applied row by row instead of one batched Woodbury
update, so values agree with the numpy class up to rounding and decisions agree through the
tolerance rules of policy iteration). ``tests/test_incremental_planning.py`` checks that the two agree.
"""

from __future__ import annotations

from typing import Any

import numpy as np

njit: Any
try:  # numba is optional: without it the numpy class runs
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    njit = None

__all__ = ["HAVE_NUMBA", "inc_update", "inc_update_run", "inv_dd", "solve_dd"]

HAVE_NUMBA = njit is not None


def _inc_update(
    T, r, changed, gamma, tol, pol, V, V_Q, Q, N, P, rp, r_prev, rowsum, nrank, max_rank, refresh_every, max_iter, stats
):
    """One update of every run (see IncrementalPI.update); returns the improvement checks."""
    B, S, A, _ = T.shape
    rounds_max = 1
    dirty = np.zeros((S, A), dtype=np.bool_)
    pend = np.full(S, -1, dtype=np.int64)
    for b in range(B):
        n = _inc_update_run(
            b,
            T,
            r,
            changed,
            gamma,
            tol,
            pol,
            V,
            V_Q,
            Q,
            N,
            P,
            rp,
            r_prev,
            rowsum,
            nrank,
            max_rank,
            refresh_every,
            max_iter,
            stats,
            dirty,
            pend,
        )
        if n > rounds_max:
            rounds_max = n
    return rounds_max


def _inc_update_run(
    b,
    T,
    r,
    changed,
    gamma,
    tol,
    pol,
    V,
    V_Q,
    Q,
    N,
    P,
    rp,
    r_prev,
    rowsum,
    nrank,
    max_rank,
    refresh_every,
    max_iter,
    stats,
    dirty,
    pend,
):
    """One update of run ``b`` (``changed[b]`` (S, A): its pairs whose row of ``T`` may have changed;
    ``dirty`` (S, A) bool and ``pend`` (S,) int scratch); returns its improvement checks (1 when
    the bound proves the policy unchanged or nothing changed)."""
    _B, S, A, _ = T.shape
    touched = False
    n_on = 0
    for s in range(S):
        for a in range(A):
            c = changed[b, s, a]
            dirty[s, a] = False
            if not c and r[b, s, a] == r_prev[b, s, a]:
                continue
            touched = True
            dirty[s, a] = True
            if c:
                acc = 0.0
                for t in range(S):
                    acc += T[b, s, a, t]
                rowsum[b, s, a] = acc
            r_prev[b, s, a] = r[b, s, a]
            if a == pol[b, s]:
                n_on += 1
    if not touched:
        return 1
    fresh = n_on > max_rank
    if not fresh:
        for s in range(S):
            a = pol[b, s]
            if not dirty[s, a]:
                continue
            same = r[b, s, a] == rp[b, s]
            for t in range(S):
                if T[b, s, a, t] != P[b, s, t]:
                    same = False
                    break
            if not same:
                _rank_one(T, r, b, s, a, gamma, V, N, P, rp)
                nrank[b] += 1
                stats[0] += 1
    else:
        _fresh(T, r, b, gamma, pol, V, N, P, rp, nrank)
        stats[2] += 1
    # Q = r + gamma T V_Q on the changed pairs
    for s in range(S):
        for a in range(A):
            if dirty[s, a] or fresh:
                acc = 0.0
                for t in range(S):
                    acc += T[b, s, a, t] * V_Q[b, t]
                Q[b, s, a] = r[b, s, a] + gamma * acc
    # the bound
    dV = 0.0
    for s in range(S):
        d = abs(V[b, s] - V_Q[b, s])
        if d > dV:
            dV = d
    safe = not fresh
    if safe:
        for s in range(S):
            lim = V[b, s] + tol * (1.0 + abs(V[b, s]))
            for a in range(A):
                if a == pol[b, s]:
                    continue
                if Q[b, s, a] + gamma * rowsum[b, s, a] * dV > lim:
                    safe = False
                    break
            if not safe:
                break
    if safe:
        stats[3] += 1
        return 1
    _backup(T, r, b, gamma, V, V_Q, Q)
    stats[1] += 1
    if _off(Q, V, pol, b) or nrank[b] > refresh_every:
        _fresh(T, r, b, gamma, pol, V, N, P, rp, nrank)
        _backup(T, r, b, gamma, V, V_Q, Q)
        stats[2] += 1
    n = 0
    while True:
        n += 1
        n_sw = 0
        for s in range(S):
            pend[s] = -1
            q_max = Q[b, s, 0]
            for a in range(1, A):
                if Q[b, s, a] > q_max:
                    q_max = Q[b, s, a]
            lim = q_max - tol * (1.0 + abs(q_max))
            best = 0
            for a in range(A):
                if Q[b, s, a] >= lim:
                    best = a
                    break
            q_cur = Q[b, s, pol[b, s]]
            if q_max > q_cur + tol * (1.0 + abs(q_cur)) and best != pol[b, s]:
                pend[s] = best
                n_sw += 1
        if n_sw == 0 or n >= max_iter:  # policy_iteration's rule: the last check switches nothing
            break
        for s in range(S):
            if pend[s] >= 0:
                pol[b, s] = pend[s]
        if n_sw > max_rank:
            _fresh(T, r, b, gamma, pol, V, N, P, rp, nrank)
            stats[2] += 1
        else:
            for s in range(S):
                if pend[s] >= 0:
                    _rank_one(T, r, b, s, pend[s], gamma, V, N, P, rp)
                    nrank[b] += 1
                    stats[0] += 1
        _backup(T, r, b, gamma, V, V_Q, Q)
        stats[1] += 1
        if _off(Q, V, pol, b) or nrank[b] > refresh_every:
            _fresh(T, r, b, gamma, pol, V, N, P, rp, nrank)
            _backup(T, r, b, gamma, V, V_Q, Q)
            stats[2] += 1
    return n


def _rank_one(T, r, b, s, a, gamma, V, N, P, rp):
    """Sherman-Morrison: row s of run b's policy matrix becomes T[b, s, a] (reward r[b, s, a])."""
    S = V.shape[1]
    d = T[b, s, a] - P[b, s]
    v = np.zeros(S)
    for i in range(S):
        di = d[i]
        if di != 0.0:
            for j in range(S):
                v[j] += di * N[b, i, j]
    denom = 1.0 - gamma * v[s]
    rho = r[b, s, a] - rp[b, s]
    for i in range(S):
        rho += gamma * d[i] * V[b, i]
    w = np.empty(S)
    for i in range(S):
        w[i] = N[b, i, s] / denom
    for i in range(S):
        gw = gamma * w[i]
        for j in range(S):
            N[b, i, j] += gw * v[j]
        V[b, i] += w[i] * rho
    for j in range(S):
        P[b, s, j] = T[b, s, a, j]
    rp[b, s] = r[b, s, a]


def _fresh(T, r, b, gamma, pol, V, N, P, rp, nrank):
    """Run b's policy evaluated from scratch: rows, inverse, values."""
    S = V.shape[1]
    M = np.empty((S, S))
    for s in range(S):
        a = pol[b, s]
        for t in range(S):
            P[b, s, t] = T[b, s, a, t]
            M[s, t] = (1.0 if s == t else 0.0) - gamma * T[b, s, a, t]
        rp[b, s] = r[b, s, a]
    Nb = N[b]
    inv_dd(M, Nb)
    for i in range(S):
        acc = 0.0
        for j in range(S):
            acc += Nb[i, j] * rp[b, j]
        V[b, i] = acc
    nrank[b] = 0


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


def solve_dd(M, x):
    """Solve ``M y = x`` in place (``x`` becomes ``y``; ``M`` is overwritten) by Gaussian
    elimination without pivoting, for strictly diagonally dominant ``M`` (see :func:`inv_dd`)."""
    S = M.shape[0]
    for k in range(S):
        p = 1.0 / M[k, k]
        for i in range(k + 1, S):
            f = M[i, k] * p
            if f != 0.0:
                for j in range(k + 1, S):
                    M[i, j] -= f * M[k, j]
                x[i] -= f * x[k]
    for i in range(S - 1, -1, -1):
        acc = x[i]
        for j in range(i + 1, S):
            acc -= M[i, j] * x[j]
        x[i] = acc / M[i, i]
    return x


def _backup(T, r, b, gamma, V, V_Q, Q):
    S, A = Q.shape[1], Q.shape[2]
    for s in range(S):
        for a in range(A):
            acc = 0.0
            for t in range(S):
                acc += T[b, s, a, t] * V[b, t]
            Q[b, s, a] = r[b, s, a] + gamma * acc
    for t in range(S):
        V_Q[b, t] = V[b, t]


def _off(Q, V, pol, b):
    """The Bellman equation of run b's policy is off by more than rounding."""
    S = V.shape[1]
    vmax = 0.0
    for s in range(S):
        if abs(V[b, s]) > vmax:
            vmax = abs(V[b, s])
    lim = 1e-12 * (1.0 + vmax)
    for s in range(S):  # noqa: SIM110 (a plain loop compiles)
        if abs(Q[b, s, pol[b, s]] - V[b, s]) > lim:
            return True
    return False


inc_update: Any
if HAVE_NUMBA:
    # reassociation lets the compiler vectorise the dot products (rounding-level differences from
    # the numpy class, absorbed by the tolerance rules); no fast-math NaN/inf assumptions
    _FM = {"reassoc", "contract"}
    _rank_one = njit(cache=True, fastmath=_FM)(_rank_one)
    inv_dd = njit(cache=True, fastmath=_FM)(inv_dd)
    solve_dd = njit(cache=True, fastmath=_FM)(solve_dd)
    _fresh = njit(cache=True, fastmath=_FM)(_fresh)
    _backup = njit(cache=True, fastmath=_FM)(_backup)
    _off = njit(cache=True)(_off)
    inc_update_run = njit(cache=True, fastmath=_FM)(_inc_update_run)
    _inc_update_run = inc_update_run
    inc_update = njit(cache=True, fastmath=_FM)(_inc_update)
else:  # pragma: no cover
    inc_update = inc_update_run = None
