"""Finite Markov decision processes: a validated container, random generators, exact evaluation.

Conventions
-----------
* ``T[s, a, s']`` is the probability of moving to ``s'`` when taking ``a`` in ``s``.
* Rewards are either per state, **received on arriving** in the state (``R.shape == (S,)``, the
  paper's ``R : S -> IR`` and the convention of its grid world), or per state-action
  (``R.shape == (S, A)``, received when the action is taken). Both reduce to an expected
  immediate reward ``r[s, a]`` (:func:`expected_rewards`), which is all planning needs:
  ``Q(s, a) = r[s, a] + gamma * sum_s' T[s, a, s'] V(s')``.
* Every array function accepts leading batch axes (``T`` of shape ``(..., S, A, S)``) so that many
  independent runs or instances are handled by one call.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from zeta_theory.rl.planning import policy_iteration
from zeta_theory.validation import as_rng, check_int, check_real, check_rewards, check_transitions, short_repr

__all__ = [
    "MAX_ABS_REWARD",
    "FiniteMDP",
    "check_policy",
    "check_transitions",
    "expected_rewards",
    "iterative_policy_evaluation",
    "policy_evaluation",
    "policy_matrix",
    "random_mdp",
    "sample_successors",
    "transition_cdf",
]


#: the largest reward magnitude a FiniteMDP accepts: discounted sums r / (1 - gamma) must stay finite
MAX_ABS_REWARD = 1e100


def transition_cdf(T) -> np.ndarray:
    """Cumulative transition probabilities ``cdf[..., s, a, s'] = sum_{j <= s'} T[..., s, a, j]``,
    the table :func:`sample_successors` inverts."""
    return np.cumsum(np.asarray(T, dtype=np.float64), axis=-1)


def sample_successors(cdf: np.ndarray, s, a, u) -> np.ndarray:
    """One simulator step for a batch: successors of ``(s[i], a[i])`` by inversion of uniforms ``u[i]``.

    ``cdf`` is :func:`transition_cdf` of one MDP, shape ``(S, A, S)`` (shared by every element),
    or of one MDP per run, shape ``(R, S, A, S)`` (element ``i`` uses ``cdf[i]``; ``s``, ``a``, ``u``
    of shape ``(R,)``). The successor is the first ``s'`` with ``u <= cdf[..., s, a, s']``, clipped
    to ``S - 1`` against rounding in the last cumulative sum. Draws no random numbers itself.
    """
    cdf = np.asarray(cdf)
    rows = cdf[s, a] if cdf.ndim == 3 else cdf[np.arange(cdf.shape[0]), s, a]
    return np.minimum((rows < np.asarray(u)[..., None]).sum(axis=-1), cdf.shape[-1] - 1)


def expected_rewards(T: np.ndarray, R: np.ndarray, kind: str | None = None) -> np.ndarray:
    """Expected immediate reward ``r[..., s, a]``.

    ``kind="arrival"``: ``R`` (..., S) is received on arriving in a state,
    ``r[s, a] = sum_s' T[s, a, s'] R[s']``. ``kind="state_action"``: ``R`` (..., S, A) is already
    per state-action and is returned broadcast to ``T.shape[:-1]``. ``kind=None`` infers it:
    state-action when ``R`` has one axis fewer than ``T`` and ends in ``(S, A)``.
    """
    T = np.asarray(T, dtype=np.float64)
    R = np.asarray(R, dtype=np.float64)
    S, A = T.shape[-3], T.shape[-2]
    if kind is None:
        kind = "state_action" if (R.ndim == T.ndim - 1 and R.shape[-2:] == (S, A)) else "arrival"
    if kind == "state_action":
        if R.shape[-2:] != (S, A):
            raise ValueError(f"R={short_repr(R)} must end in shape ({S}, {A}) for state-action rewards")
        return np.array(np.broadcast_to(R, np.broadcast_shapes(T.shape[:-1], R.shape)))
    if kind != "arrival":
        raise ValueError(f"kind={kind!r} must be one of 'arrival', 'state_action', None")
    if R.shape[-1] != S:
        raise ValueError(f"R={short_repr(R)} must have shape (S,) = ({S},) or (S, A) matching T of shape {T.shape}")
    batch = np.broadcast_shapes(T.shape[:-3], R.shape[:-1])
    Tb = np.broadcast_to(T, batch + T.shape[-3:])
    Rb = np.broadcast_to(R, batch + (S,))
    flat = Tb.reshape(batch + (S * A, S))
    return np.matmul(flat, Rb[..., None])[..., 0].reshape(batch + (S, A))


def check_policy(policy, n_states: int, n_actions: int, name: str = "policy") -> np.ndarray:
    """A deterministic policy, integer actions in ``[0, A)`` of shape ``(..., S)``, or a stochastic
    one, probabilities of shape ``(..., S, A)`` with finite entries >= 0 and rows summing to 1."""
    S, A = n_states, n_actions
    if np.iscomplexobj(policy):
        raise TypeError(f"{name}={short_repr(policy)} must hold integer actions or real probabilities")
    try:
        arr = np.asarray(policy)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}={short_repr(policy)} must be an array ({exc})") from None
    if arr.dtype.kind in "iu":
        if arr.ndim < 1 or arr.shape[-1] != S:
            raise ValueError(
                f"{name}={short_repr(policy)} of integer actions must have shape (..., {S}), got {arr.shape}"
            )
        if arr.size and (arr.min() < 0 or arr.max() >= A):
            bad = arr[(arr < 0) | (arr >= A)].flat[0]
            raise ValueError(f"{name}={short_repr(policy)} must hold integer actions in [0, {A}), found {int(bad)}")
        return arr
    if arr.dtype.kind != "f":
        raise TypeError(
            f"{name}={short_repr(policy)} must hold integer actions (..., {S}) or probabilities (..., {S}, {A}), "
            f"got dtype {arr.dtype}"
        )
    if arr.ndim < 2 or arr.shape[-2:] != (S, A):
        raise ValueError(
            f"{name}={short_repr(policy)} of probabilities must have shape (..., {S}, {A}), got {arr.shape} "
            "(deterministic policies are integer arrays)"
        )
    if not np.isfinite(arr).all() or (arr < 0).any():
        raise ValueError(f"{name}={short_repr(policy)} must hold probabilities: entries finite and >= 0")
    sums = arr.sum(axis=-1)
    if (np.abs(sums - 1) > 1e-6).any():
        idx = tuple(int(i) for i in np.argwhere(np.abs(sums - 1) > 1e-6)[0])
        raise ValueError(
            f"{name}={short_repr(policy)} must have rows summing to 1: row {idx} sums to {float(sums[idx])!r}"
        )
    return arr


def policy_matrix(T: np.ndarray, policy: np.ndarray) -> np.ndarray:
    """State-to-state matrix ``P[..., s, s']`` of a policy.

    ``policy`` is either deterministic, integer actions of shape ``(..., S)``, or stochastic,
    probabilities of shape ``(..., S, A)``.
    """
    T = np.asarray(T, dtype=np.float64)
    policy = check_policy(policy, T.shape[-3], T.shape[-2])
    if np.issubdtype(policy.dtype, np.integer):
        batch = np.broadcast_shapes(T.shape[:-3], policy.shape[:-1])
        Tb = np.broadcast_to(T, batch + T.shape[-3:])
        pb = np.broadcast_to(policy, batch + policy.shape[-1:])
        return np.take_along_axis(Tb, pb[..., None, None], axis=-2)[..., 0, :]
    return _sum_over_actions(policy[..., None] * T)


def _sum_over_actions(x: np.ndarray) -> np.ndarray:
    """``x.sum(axis=-2)`` for (..., A, k) terms, added in action order (the compiled engine adds
    them in the same order, so both give the same bits)."""
    out = x[..., 0, :].copy()
    for a in range(1, x.shape[-2]):
        out += x[..., a, :]
    return out


def _policy_reward(r: np.ndarray, policy: np.ndarray) -> np.ndarray:
    policy = np.asarray(policy)
    if np.issubdtype(policy.dtype, np.integer):
        batch = np.broadcast_shapes(r.shape[:-2], policy.shape[:-1])
        rb = np.broadcast_to(r, batch + r.shape[-2:])
        pb = np.broadcast_to(policy, batch + policy.shape[-1:])
        return np.take_along_axis(rb, pb[..., None], axis=-1)[..., 0]
    return _sum_over_actions((policy * r)[..., None])[..., 0]


def policy_evaluation(T: np.ndarray, r: np.ndarray, policy: np.ndarray, gamma: float) -> np.ndarray:
    """Exact value ``V^pi`` by the linear solve ``(I - gamma P_pi) V = r_pi`` (batched).

    ``T`` (..., S, A, S) may be substochastic (rows summing to less than 1 mean termination);
    ``r`` (..., S, A) is the expected immediate reward (see :func:`expected_rewards`);
    ``policy`` is (..., S) integer actions or (..., S, A) action probabilities. ``T`` and ``r``
    are checked as the planners check them (:func:`zeta_theory.validation.check_transitions`,
    :func:`~zeta_theory.validation.check_rewards`): finite, non-negative rows summing to at most 1.
    """
    gamma = check_real(gamma, "gamma", low=0.0, high=1.0, low_open=True, high_open=True)
    T = check_transitions(T, "T", substochastic=True)
    P = policy_matrix(T, policy)
    rp = _policy_reward(check_rewards(r, "r"), policy)
    batch = np.broadcast_shapes(P.shape[:-2], rp.shape[:-1])
    S = P.shape[-1]
    M = np.eye(S) - gamma * np.broadcast_to(P, batch + (S, S))
    return np.linalg.solve(M, np.broadcast_to(rp, batch + (S,))[..., None])[..., 0]


def iterative_policy_evaluation(
    T, r, policy, gamma: float, *, tol: float = 1e-12, max_iter: int = 100_000
) -> np.ndarray:
    """Iterative evaluation ``V <- r_pi + gamma P_pi V`` until the sup-norm change is below ``tol``.

    A slow, definition-literal oracle for :func:`policy_evaluation`.
    """
    gamma = check_real(gamma, "gamma", low=0.0, high=1.0, low_open=True, high_open=True)
    P = policy_matrix(T, policy)
    rp = _policy_reward(np.asarray(r, dtype=np.float64), policy)
    V = np.zeros(np.broadcast_shapes(P.shape[:-1], rp.shape))
    for _ in range(max_iter):
        V_new = rp + gamma * np.matmul(P, V[..., None])[..., 0]
        if np.max(np.abs(V_new - V), initial=0.0) < tol:
            return V_new
        V = V_new
    return V


@dataclass(frozen=True, eq=False)
class FiniteMDP:
    """A finite MDP: transitions ``T[s, a, s']``, rewards, a start state.

    Parameters
    ----------
    T : array (S, A, S)
        Transition probabilities, rows summing to 1.
    R : array (S,) or (S, A)
        ``(S,)``: reward of a state, received on arriving in it. ``(S, A)``: reward of taking
        action ``a`` in state ``s``.
    start : int
        The start state (the paper's ``s_I``).
    """

    T: np.ndarray
    R: np.ndarray
    start: int = 0
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        T = check_transitions(self.T, "T")
        if T.ndim != 3:
            raise ValueError(f"T={short_repr(self.T)} must have shape (S, A, S), got shape {T.shape}")
        S, A, _ = T.shape
        if np.iscomplexobj(self.R):
            raise TypeError(f"R={short_repr(self.R)} must be an array of real numbers, got a complex array")
        try:
            R = np.asarray(self.R, dtype=np.float64)
        except (TypeError, ValueError):
            raise TypeError(f"R={short_repr(self.R)} must be an array of real numbers") from None
        if R.shape not in ((S,), (S, A)):
            raise ValueError(
                f"R={short_repr(self.R)} must have shape ({S},) or ({S}, {A}) to match T, got shape {R.shape}"
            )
        if not np.isfinite(R).all() or (R.size and np.abs(R).max() > MAX_ABS_REWARD):
            raise ValueError(
                f"R={short_repr(self.R)} must be finite and at most {MAX_ABS_REWARD:g} in magnitude "
                "(values are summed over the discounted horizon)"
            )
        start = check_int(self.start, "start", low=0, high=S - 1)
        T = T.copy()
        T.setflags(write=False)
        R = R.copy()
        R.setflags(write=False)
        object.__setattr__(self, "T", T)
        object.__setattr__(self, "R", R)
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "meta", dict(self.meta))

    @property
    def n_states(self) -> int:
        return self.T.shape[0]

    @property
    def n_actions(self) -> int:
        return self.T.shape[1]

    @property
    def reward_on_arrival(self) -> bool:
        """True when ``R`` is per state and received on arriving in it."""
        return self.R.ndim == 1

    @functools.cached_property
    def r(self) -> np.ndarray:
        """Expected immediate reward ``r[s, a]`` (computed once; read-only like ``T`` and ``R``)."""
        r = expected_rewards(self.T, self.R, "arrival" if self.reward_on_arrival else "state_action")
        r.setflags(write=False)
        return r

    @property
    def r_max(self) -> float:
        return float(self.R.max())

    def evaluate(self, policy, gamma: float) -> np.ndarray:
        """Exact ``V^pi`` of a deterministic (S,) or stochastic (S, A) policy (batched over leading axes)."""
        return policy_evaluation(self.T, self.r, policy, gamma)

    def solve(self, gamma: float, **kwargs):
        """Optimal values and policy (:func:`zeta_theory.rl.planning.policy_iteration`)."""

        return policy_iteration(self.T, self.r, gamma, **kwargs)

    def with_transitions(self, T) -> FiniteMDP:
        return FiniteMDP(T, self.R, self.start, self.meta)

    @functools.cached_property
    def cdf(self) -> np.ndarray:
        """:func:`transition_cdf` of ``T`` (computed once; read-only)."""
        cdf = transition_cdf(self.T)
        cdf.setflags(write=False)
        return cdf

    def sample_next(self, s, a, u) -> np.ndarray:
        """Successors of ``(s, a)`` by inversion of uniforms ``u`` (:func:`sample_successors`, batched)."""
        return sample_successors(self.cdf, s, a, u)


def random_mdp(
    n_states: int,
    n_actions: int,
    *,
    concentration: float = 1.0,
    n_successors: int | None = None,
    reward: str = "state",
    reward_scale: float = 1.0,
    start: int = 0,
    rng=None,
) -> FiniteMDP:
    """A random MDP with Dirichlet transition rows.

    Each row ``T[s, a]`` is ``Dirichlet(concentration)`` over ``n_successors`` successors drawn
    uniformly without replacement (all states when ``None``: a dense MDP; fewer: a sparse one).
    Rewards are uniform on ``[0, reward_scale]``: per state on arrival (``reward="state"``) or per
    state-action (``reward="state_action"``).
    """
    S = check_int(n_states, "n_states", low=1)
    A = check_int(n_actions, "n_actions", low=1)
    alpha = check_real(concentration, "concentration", low=0.0, low_open=True)
    K = S if n_successors is None else check_int(n_successors, "n_successors", low=1, high=S)
    scale = check_real(reward_scale, "reward_scale", low=0.0)
    if reward not in ("state", "state_action"):
        raise ValueError(f"reward={reward!r} must be one of 'state', 'state_action'")
    gen = as_rng(rng)
    T = np.zeros((S, A, S))
    probs = gen.dirichlet(np.full(K, alpha), size=(S, A))
    # Dirichlet with small concentration can underflow to all-zero rows; fall back to one-hot
    zero = probs.sum(-1) <= 0
    if zero.any():
        probs[zero] = 0.0
        probs[zero, 0] = 1.0
    probs /= probs.sum(-1, keepdims=True)
    if K == S:
        T[:] = probs
    else:
        succ = np.argsort(gen.random((S, A, S)), axis=-1)[..., :K]
        np.put_along_axis(T, succ, probs, axis=-1)
    R = gen.random(S if reward == "state" else (S, A)) * scale
    return FiniteMDP(T, R, start, {"generator": "random_mdp", "concentration": alpha, "n_successors": K})
