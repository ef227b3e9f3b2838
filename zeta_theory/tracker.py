"""Online learning-progress tracker for every state-action pair, over independent runs in lockstep.

The tracker keeps, per (run, state, action): the successor counts, a ring buffer of the last ``k``
successors and the counts of those ``k`` (the tail). After each transition it recomputes CV, nu,
zeta_hat and zeta for the one pair that changed, from counts: O(S) per run and update, whatever
``n`` is. The values equal recomputation from scratch with :mod:`zeta_theory.estimators`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from zeta_theory.estimators import _cv_nu_unchecked, add_margin, margin_factor
from zeta_theory.learners import check_learner_object
from zeta_theory.validation import check_int, check_real

__all__ = ["ProgressTracker"]


class ProgressTracker:
    """Counts, CV, nu, zeta_hat and zeta of all state-action pairs, updated one transition at a time.

    Parameters
    ----------
    n_states, n_actions : int
    n_successors : int or None
        Number of possible successors (``None``: ``n_states``).
    k : int
        ``k >= 1``; zeta_hat of a pair is defined once it has ``n > k`` samples.
    learner : Learner
        The model whose learning progress is tracked (e.g. ``DirichletLearner(1.0)``).
    alpha : float
        Margin weight of eq. 8, ``alpha >= 0``.
    margin : {"paper", "eq12"}
        ``zeta = zeta_hat + alpha*sqrt(nu)`` or ``+ alpha*sqrt(2 nu)``.
    n_runs : int or None
        With an int ``R``, every array gets a leading axis of R independent runs and each
        :meth:`update` takes one transition per run. ``None``: a single run, no leading axis.

    Attributes
    ----------
    counts : ndarray (R, S, A, S')
        Successor counts (float64 holding whole numbers).
    n : ndarray (R, S, A) int64
        Visits per pair.
    head_counts, tail_counts : ndarray (R, S, A, S')
        Counts of all but the last ``k`` successors, and of the last ``min(n, k)``.
    cv, nu : ndarray (R, S, A)
        Eqs. 6 and 9 of all data of each pair; NaN where ``n == 0`` (``cv_defined`` is False).
    zeta_hat, zeta : ndarray (R, S, A)
        Eqs. 7 and 8; NaN where ``n <= k`` (``zeta_defined`` is False). ``+inf`` values are kept
        (maximum-likelihood learner); zeta_hat is NaN where both CVs are infinite.
    """

    def __init__(
        self,
        n_states: int,
        n_actions: int,
        n_successors: int | None,
        k: int,
        learner: Any,
        alpha: float = 0.0,
        *,
        margin: str = "paper",
        n_runs: int | None = None,
    ):
        S = check_int(n_states, "n_states", low=1)
        A = check_int(n_actions, "n_actions", low=1)
        Sp = S if n_successors is None else check_int(n_successors, "n_successors", low=1)
        self.k = check_int(k, "k", low=1)
        self.learner = check_learner_object(learner, n_successors=Sp)
        self.alpha = check_real(alpha, "alpha", low=0.0)
        self._factor = margin_factor(margin)
        self.margin = margin
        self.batched = n_runs is not None
        R = 1 if n_runs is None else check_int(n_runs, "n_runs", low=1)
        self.n_states, self.n_actions, self.n_successors, self.n_runs = S, A, Sp, R
        self._counts = np.zeros((R, S, A, Sp))
        self._tail = np.zeros((R, S, A, Sp))
        self._n = np.zeros((R, S, A), dtype=np.int64)
        self._buf = np.zeros((R, S, A, self.k), dtype=np.int64)
        self._cv = np.full((R, S, A), np.nan)
        self._nu = np.full((R, S, A), np.nan)
        self._zeta_hat = np.full((R, S, A), np.nan)
        self._zeta = np.full((R, S, A), np.nan)
        self._runs = np.arange(R)

    # -- ingestion -------------------------------------------------------------------------
    def _check_index(self, x: Any, name: str, high: int, shape: tuple[int, ...]) -> np.ndarray:
        arr = np.asarray(x)
        if arr.dtype == bool or not np.issubdtype(arr.dtype, np.integer):
            raise TypeError(f"{name}={x!r} must be integer state/action indices")
        if arr.shape != shape:
            raise ValueError(f"{name} has shape {arr.shape}, must have shape {shape}")
        if arr.size and (arr.min() < 0 or arr.max() >= high):
            raise ValueError(f"{name}={x!r} must lie in 0..{high - 1}")
        return arr.astype(np.int64, copy=False)

    def update(self, s: Any, a: Any, s_next: Any) -> None:
        """Ingest transitions ``(s, a, s_next)``.

        Single run (``n_runs=None``): scalars, or 1-D arrays of equal length applied in order.
        Batched (``n_runs=R``): arrays of shape (R,) (one transition per run, all runs in
        lockstep) or (T, R) (T lockstep steps, applied in order).
        """
        shape = np.shape(s)
        if self.batched:
            if len(shape) not in (1, 2) or shape[-1] != self.n_runs:
                raise ValueError(f"s has shape {shape}, must be (n_runs,)=({self.n_runs},) or (T, {self.n_runs})")
        elif len(shape) > 1:
            raise ValueError(f"s has shape {shape}, must be a scalar or 1-D (a batch in order)")
        s_arr = self._check_index(s, "s", self.n_states, shape)
        a_arr = self._check_index(a, "a", self.n_actions, shape)
        sn_arr = self._check_index(s_next, "s_next", self.n_successors, shape)
        if self.batched:
            if s_arr.ndim == 1:
                self.update_checked(s_arr, a_arr, sn_arr)
            else:
                for t in range(shape[0]):
                    self.update_checked(s_arr[t], a_arr[t], sn_arr[t])
        else:
            for si, ai, sni in zip(np.atleast_1d(s_arr), np.atleast_1d(a_arr), np.atleast_1d(sn_arr)):
                self.update_checked(np.array([si]), np.array([ai]), np.array([sni]))

    def update_checked(self, s: np.ndarray, a: np.ndarray, sn: np.ndarray) -> None:
        """One lockstep transition per run (arrays of shape (n_runs,), or (1,) unbatched) whose
        indices the caller has already validated (``update`` validates, then calls this; the
        agents call it directly after validating in ``LockstepAgent.observe``)."""
        r = self._runs
        n_old = self._n[r, s, a]
        pos = n_old % self.k
        full = n_old >= self.k
        if full.any():
            rf, sf, af = r[full], s[full], a[full]
            old = self._buf[rf, sf, af, pos[full]]
            self._tail[rf, sf, af, old] -= 1.0
        self._buf[r, s, a, pos] = sn
        self._tail[r, s, a, sn] += 1.0
        self._counts[r, s, a, sn] += 1.0
        self._n[r, s, a] = n_old + 1
        c = self._counts[r, s, a]
        cv, nu = _cv_nu_unchecked(c, self.learner)
        self._cv[r, s, a] = cv
        self._nu[r, s, a] = nu
        defined = n_old + 1 > self.k
        if defined.any():
            rd, sd, ad = r[defined], s[defined], a[defined]
            cv_head = _cv_nu_unchecked(c[defined] - self._tail[rd, sd, ad], self.learner, False)[0]
            with np.errstate(invalid="ignore"):
                zh = cv_head - cv[defined]
                self._zeta_hat[rd, sd, ad] = zh
                self._zeta[rd, sd, ad] = add_margin(zh, nu[defined], self.alpha, self._factor)

    # -- views -------------------------------------------------------------------------------
    def _out(self, x: np.ndarray) -> np.ndarray:
        x = x if self.batched else x[0]
        v = x.view()
        v.setflags(write=False)
        return v

    @property
    def counts(self) -> np.ndarray:
        return self._out(self._counts)

    @property
    def n(self) -> np.ndarray:
        return self._out(self._n)

    @property
    def tail_counts(self) -> np.ndarray:
        return self._out(self._tail)

    @property
    def head_counts(self) -> np.ndarray:
        return self._out(self._counts - self._tail)

    @property
    def cv(self) -> np.ndarray:
        return self._out(self._cv)

    @property
    def nu(self) -> np.ndarray:
        return self._out(self._nu)

    @property
    def cv_defined(self) -> np.ndarray:
        return self._out(self._n > 0)

    @property
    def zeta_defined(self) -> np.ndarray:
        return self._out(self._n > self.k)

    @property
    def zeta_hat(self) -> np.ndarray:
        return self._out(self._zeta_hat)

    @property
    def zeta(self) -> np.ndarray:
        return self._out(self._zeta)
