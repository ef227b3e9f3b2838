"""The paper's 5x5 grid world (Fig. 1(a)), reconstructed as in docs/choices.md §4.

Layout (states numbered row by row from the top-left; I start, G goal, ``#`` negative, ``~`` noisy)::

     I  ~  .  ~  .        0  1  2  3  4
     .  #  #  #  .        5  6  7  8  9
     .  ~  #  ~  G       10 11 12 13 14
     .  .  .  .  .       15 16 17 18 19
     .  .  .  .  .       20 21 22 23 24

Actions: up, down, left, right, stay. A move lands on the cell itself or a neighbour. Each
state-action's successor distribution is a Dirichlet sample over the cells reachable from the
state (itself and its neighbours), rearranged so that the intended cell -- the neighbour in the
action's direction, or the cell itself for *stay* and for a move into a wall -- gets the largest
probability (the largest sampled entry is swapped onto the intended cell; the others keep their
sampled order). Rewards are received on arriving in a state: 1 at the goal, -0.1 on the negative
cells.

Concentrations: the paper says 0.1 for noisy cells and 1.0 for the others ("literal" reading).
Read literally, 0.1 gives *less* noisy rows, so later work swapped them ("swapped": noisy 1.0,
others 0.1; the published replication's instance uses it). Both are available; the reading is
recorded in every instance's ``meta``. :func:`row_entropy_report` measures both cell types.

The instance (the sampled dynamics) has its own seed (``instance_seed``), kept apart from the
agents' noise. :data:`DEFAULT_INSTANCE_SEED` is the first seed, searched from 0 upwards, whose
instance under the default ("swapped") reading has the paper's property (the optimal policy's most
likely path from I reaches G avoiding the noisy and negative cells); a test checks it.
"""

from __future__ import annotations

import math
import zipfile
import zlib
from typing import Any

import numpy as np
from numpy.lib import format as npy_format
from scipy.special import digamma

from zeta_theory.rl.mdp import FiniteMDP, check_transitions
from zeta_theory.validation import as_rng, check_choice, check_int, check_real, check_regular_file, short_repr

__all__ = [
    "ACTIONS",
    "DEFAULT_INSTANCE_SEED",
    "DEFAULT_READING",
    "GAMMA",
    "GOAL",
    "GOAL_REWARD",
    "MAX_INSTANCE_ARRAY_BYTES",
    "MAX_INSTANCE_BYTES",
    "NEGATIVE",
    "NEGATIVE_REWARD",
    "NOISY",
    "N_COLS",
    "N_ROWS",
    "READINGS",
    "START",
    "change_all_path_states",
    "change_one_path_state",
    "derangement",
    "find_instance_seed",
    "grid_rewards",
    "grid_transitions",
    "has_property",
    "intended",
    "load_instance",
    "make_gridworld",
    "most_likely_path",
    "noisier_cells",
    "npz_headers",
    "path_states",
    "permute_state_actions",
    "reachable",
    "row_entropy_report",
]

N_ROWS = 5
N_COLS = 5
START = 0
GOAL = 14
NEGATIVE = (6, 7, 8, 12)
NOISY = (1, 3, 11, 13)
ACTIONS = ("up", "down", "left", "right", "stay")
GOAL_REWARD = 1.0
NEGATIVE_REWARD = -0.1
GAMMA = 0.95
#: concentration (noisy cells, other cells) for each reading
READINGS = {"literal": (0.1, 1.0), "swapped": (1.0, 0.1)}
DEFAULT_READING = "swapped"
#: first seed >= 0 whose "swapped" instance has the property (found by find_instance_seed(0, "swapped"))
DEFAULT_INSTANCE_SEED = 34

_MOVES = {0: (-1, 0), 1: (1, 0), 2: (0, -1), 3: (0, 1), 4: (0, 0)}


def _rc(s: int) -> tuple[int, int]:
    return divmod(int(s), N_COLS)


def reachable(s: int) -> list[int]:
    """Cells reachable from ``s`` in one step: itself, then its neighbours (up, down, left, right)."""
    r, c = _rc(s)
    out = [int(s)]
    for a in range(4):
        dr, dc = _MOVES[a]
        rr, cc = r + dr, c + dc
        if 0 <= rr < N_ROWS and 0 <= cc < N_COLS:
            out.append(rr * N_COLS + cc)
    return out


def intended(s: int, a: int) -> int:
    """The cell action ``a`` aims at from ``s`` (``s`` itself for stay and for a move into a wall)."""
    r, c = _rc(s)
    dr, dc = _MOVES[int(a)]
    rr, cc = r + dr, c + dc
    if 0 <= rr < N_ROWS and 0 <= cc < N_COLS:
        return rr * N_COLS + cc
    return int(s)


def grid_rewards(
    goal: int = GOAL, negative=NEGATIVE, goal_reward: float = GOAL_REWARD, negative_reward: float = NEGATIVE_REWARD
) -> np.ndarray:
    R = np.zeros(N_ROWS * N_COLS)
    R[list(negative)] = negative_reward
    R[goal] = goal_reward
    return R


def grid_transitions(
    rng=None, *, reading: str = DEFAULT_READING, noisy=NOISY, concentrations: tuple[float, float] | None = None
) -> np.ndarray:
    """Sample ``T`` (25, 5, 25) as described in the module docstring.

    ``concentrations=(noisy, other)`` overrides the ``reading``.
    """
    reading = check_choice(reading, "reading", READINGS)
    c_noisy, c_other = READINGS[reading] if concentrations is None else concentrations
    c_noisy = check_real(c_noisy, "concentration_noisy", low=0.0, low_open=True)
    c_other = check_real(c_other, "concentration_other", low=0.0, low_open=True)
    gen = as_rng(rng, "rng")
    S, A = N_ROWS * N_COLS, len(ACTIONS)
    T = np.zeros((S, A, S))
    noisy = {int(x) for x in noisy}
    for s in range(S):
        cells = reachable(s)
        conc = c_noisy if s in noisy else c_other
        for a in range(A):
            p = gen.dirichlet(np.full(len(cells), conc))
            if not np.isfinite(p).all() or p.sum() <= 0:  # underflow at tiny concentrations
                p = np.zeros(len(cells))
                p[0] = 1.0
            j_int = cells.index(intended(s, a))
            j_max = int(np.argmax(p))
            p[j_int], p[j_max] = p[j_max], p[j_int]
            T[s, a, cells] = p / p.sum()
    return T


def make_gridworld(
    instance_seed: int = DEFAULT_INSTANCE_SEED,
    *,
    reading: str = DEFAULT_READING,
    concentrations: tuple[float, float] | None = None,
) -> FiniteMDP:
    """The grid world instance drawn with ``instance_seed`` (its own seed, apart from any agent's)."""
    seed = check_int(instance_seed, "instance_seed", low=0)
    T = grid_transitions(np.random.default_rng(seed), reading=reading, concentrations=concentrations)
    conc = READINGS[reading] if concentrations is None else tuple(concentrations)
    return FiniteMDP(
        T,
        grid_rewards(),
        START,
        {
            "name": "lopes2012-grid",
            "instance_seed": seed,
            "reading": reading,
            "concentration_noisy": float(conc[0]),
            "concentration_other": float(conc[1]),
            "noisy": list(NOISY),
            "negative": list(NEGATIVE),
            "goal": GOAL,
            "shape": [N_ROWS, N_COLS],
        },
    )


#: Largest instance file read, in bytes.
MAX_INSTANCE_BYTES = 200 * 1024 * 1024

#: Largest total size of an instance's arrays once loaded, in bytes (checked from the ``.npy``
#: headers before any array is read; T of 2000 states and 8 actions takes 256 MB).
MAX_INSTANCE_ARRAY_BYTES = 256 * 1024 * 1024


def npz_headers(path) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """Name -> (shape, dtype) of every array of the ``.npz`` archive ``path``, read from the
    ``.npy`` header of each member without loading any array.

    Raises ValueError naming the file (and the array) when the archive or a header cannot be read.
    """

    out: dict[str, tuple[tuple[int, ...], np.dtype]] = {}
    try:
        with zipfile.ZipFile(path) as zf:
            for info in zf.infolist():
                key = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
                try:
                    with zf.open(info) as fh:
                        version = npy_format.read_magic(fh)
                        if version == (1, 0):
                            shape, _fortran, dtype = npy_format.read_array_header_1_0(fh)
                        elif version == (2, 0):
                            shape, _fortran, dtype = npy_format.read_array_header_2_0(fh)
                        else:
                            raise ValueError(f".npy format version {version[0]}.{version[1]} is not read")
                except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
                    raise ValueError(
                        f"array {key!r} of instance={str(path)!r} has no readable .npy header ({_one_line(exc)})"
                    ) from None
                out[key] = (tuple(int(n) for n in shape), np.dtype(dtype))
    except (OSError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        raise ValueError(f"instance={str(path)!r} is not a readable .npz file ({_one_line(exc)})") from None
    return out


def _check_headers(headers: dict[str, tuple[tuple[int, ...], np.dtype]], path) -> None:
    """Dtypes, T's shape and the memory the arrays would take, from their headers (nothing loaded)."""
    where = f"of instance={str(path)!r}"
    for key, (_shape, dtype) in headers.items():
        if dtype.hasobject:
            raise ValueError(f"array {key!r} {where} has dtype {dtype} (Python objects); numeric arrays are read")
        numeric = dtype.kind in "iuf" and dtype.fields is None
        if key in ("T", "R", "start", "goal", "noisy", "negative") and not numeric:
            raise ValueError(f"array {key!r} {where} has dtype {dtype}; it must hold real numbers (int or float)")
    if "T" in headers:
        shape = headers["T"][0]
        if len(shape) != 3 or shape[0] != shape[2]:
            raise ValueError(f"array 'T' {where} must have shape (S, A, S), got {shape}")
    sizes = {key: math.prod(shape) * dtype.itemsize for key, (shape, dtype) in headers.items()}
    # T is also held as float64 and normalised (two more copies of its S*A*S entries)
    total = sum(sizes.values()) + (2 * 8 * math.prod(headers["T"][0]) if "T" in headers else 0)
    if total > MAX_INSTANCE_ARRAY_BYTES:
        big = max(sizes, key=sizes.__getitem__)
        shape, dtype = headers[big]
        raise ValueError(
            f"instance={str(path)!r} would take {total / 2**20:.0f} MiB once loaded (array {big!r} of shape "
            f"{shape} and dtype {dtype}: {sizes[big] / 2**20:.0f} MiB); at most "
            f"{MAX_INSTANCE_ARRAY_BYTES / 2**20:.0f} MiB are loaded"
        )


def load_instance(path) -> FiniteMDP:
    """An MDP from an ``.npz`` with ``T`` (S, A, S) and ``R`` (S,) or (S, A), optional ``start``,
    ``goal``, ``noisy``, ``negative`` (e.g. ``data/replication_instance.npz``).

    Anything wrong with the file (not a regular file, too large, not an ``.npz`` archive, truncated
    or corrupted, an array that cannot be read) raises a ValueError naming the file. The shape and
    dtype of every array are read from its ``.npy`` header first (:func:`npz_headers`): object
    dtypes, a ``T`` that is not (S, A, S) and arrays that would take more than
    :data:`MAX_INSTANCE_ARRAY_BYTES` once loaded are refused before any array is loaded."""
    check_regular_file(path, "instance", max_bytes=MAX_INSTANCE_BYTES)
    if not zipfile.is_zipfile(path):
        with open(path, "rb") as fh:
            npy = fh.read(6) == b"\x93NUMPY"
        what = "a single .npy array, not an .npz archive of named arrays" if npy else "not an .npz archive"
        raise ValueError(f"instance={str(path)!r} is {what}")
    _check_headers(npz_headers(path), path)
    try:
        d = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(f"instance={str(path)!r} is not a readable .npz file ({_one_line(exc)})") from None
    if not isinstance(d, np.lib.npyio.NpzFile):
        raise ValueError(f"instance={str(path)!r} is a single .npy array, not an .npz archive of named arrays")
    try:
        return _instance_from(d, path)
    except (OSError, ValueError, TypeError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        msg = _one_line(exc)
        if "instance=" in msg:
            raise
        raise ValueError(f"instance={str(path)!r}: {msg}") from None
    finally:
        d.close()


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _instance_from(d, path) -> FiniteMDP:
    def get(key):
        try:
            return d[key]
        except ValueError as exc:  # object arrays (allow_pickle=False) and the like
            raise ValueError(f"array {key!r} of instance={str(path)!r} cannot be read: {_one_line(exc)}") from None
        except (OSError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
            raise ValueError(
                f"array {key!r} of instance={str(path)!r} is truncated or corrupted ({_one_line(exc)})"
            ) from None

    if "T" not in d or "R" not in d:
        raise ValueError(f"instance={str(path)!r} must contain arrays 'T' and 'R', found {sorted(d.files)}")
    T = check_transitions(get("T"), "T", atol=1e-6)
    if T.ndim != 3:
        raise ValueError(f"T of instance={str(path)!r} must have shape (S, A, S), got {T.shape}")
    T = T / T.sum(-1, keepdims=True)
    meta: dict[str, Any] = {"name": str(path), "source": str(path)}
    S = T.shape[0]
    for key in ("goal", "noisy", "negative"):
        if key in d:
            meta[key] = _state_indices(get(key), key, path, S, scalar=key == "goal")
    if "actions" in d:
        meta["actions"] = [str(x) for x in get("actions")]
    if T.shape[0] == N_ROWS * N_COLS:
        meta.setdefault("shape", [N_ROWS, N_COLS])
    start = _state_indices(get("start"), "start", path, S, scalar=True) if "start" in d else 0
    return FiniteMDP(T, get("R"), start, meta)


def _state_indices(x, key, path, n_states, *, scalar):
    """Integer state indices in 0..S-1 stored under ``key`` of an instance file (a scalar or a list)."""
    arr = np.asarray(x)
    try:
        if arr.ndim > (0 if scalar else 1):
            raise ValueError
        vals = [check_int(v, key, low=0, high=n_states - 1) for v in np.atleast_1d(arr).tolist()]
    except (TypeError, ValueError):
        what = "an integer state index" if scalar else "a list of integer state indices"
        raise ValueError(
            f"{key}={short_repr(x)} of instance={str(path)!r} must be {what} in 0..{n_states - 1}"
        ) from None
    return vals[0] if scalar else vals


def most_likely_path(mdp: FiniteMDP, policy, max_len: int | None = None, stop=None) -> list[int]:
    """Follow ``policy`` from the start, always to the most likely successor, until ``stop``
    (default: the goal in ``mdp.meta``), a repeated state, or ``max_len`` states."""
    policy = np.asarray(policy)
    goal = mdp.meta.get("goal") if stop is None else stop
    max_len = max_len or mdp.n_states + 1
    path = [mdp.start]
    while len(path) < max_len:
        s = path[-1]
        if goal is not None and s == goal:
            break
        nxt = int(np.argmax(mdp.T[s, int(policy[s])]))
        if nxt in path:
            path.append(nxt)
            break
        path.append(nxt)
    return path


def has_property(mdp: FiniteMDP, gamma: float = GAMMA, *, noisy=None, negative=None, goal=None) -> bool:
    """The paper's property: the optimal policy's most likely path from the start reaches the goal
    without entering a noisy or a negative cell."""
    noisy = mdp.meta.get("noisy", NOISY) if noisy is None else noisy
    negative = mdp.meta.get("negative", NEGATIVE) if negative is None else negative
    goal = mdp.meta.get("goal", GOAL) if goal is None else goal
    pol = mdp.solve(gamma).policy
    path = most_likely_path(mdp, pol, stop=goal)
    bad = {int(x) for x in noisy} | {int(x) for x in negative}
    return path[-1] == goal and not (set(path) & bad)


def find_instance_seed(
    first_seed: int = 0, reading: str = DEFAULT_READING, gamma: float = GAMMA, max_tries: int = 10_000
) -> int:
    """The first seed ``>= first_seed`` whose instance has the property."""
    first = check_int(first_seed, "first_seed", low=0)
    for seed in range(first, first + check_int(max_tries, "max_tries", low=1)):
        if has_property(make_gridworld(seed, reading=reading), gamma):
            return seed
    raise ValueError(f"max_tries={max_tries!r} must be larger: no instance with the property found")


def derangement(n: int, rng=None) -> np.ndarray:
    """A uniformly random permutation of ``range(n)`` without fixed points (n >= 2)."""
    n = check_int(n, "n", low=2)
    gen = as_rng(rng)
    while True:
        p = gen.permutation(n)
        if not (p == np.arange(n)).any():
            return p


def permute_state_actions(T: np.ndarray, states, rng=None) -> np.ndarray:
    """A copy of ``T`` where, for each state in ``states``, the rows are permuted among the
    actions so that no action keeps its own row: ``T'[s, a] = T[s, sigma(a)]``, ``sigma(a) != a``."""
    gen = as_rng(rng)
    T2 = np.array(T, dtype=np.float64, copy=True)
    for s in states:
        sigma = derangement(T2.shape[-2], gen)
        T2[..., int(s), :, :] = np.asarray(T)[..., int(s), sigma, :]
    return T2


def path_states(mdp: FiniteMDP, gamma: float = GAMMA, include_goal: bool = False) -> list[int]:
    """The states experiment 3 may change; a ValueError when there are none or the rows of a state
    cannot be permuted among its actions (fewer than 2 actions)."""
    if mdp.n_actions < 2:
        raise ValueError(
            f"instance has n_actions={mdp.n_actions}: experiment 3's change permutes a state's rows "
            "among its actions and needs at least 2"
        )
    pol = mdp.solve(gamma).policy
    goal = mdp.meta.get("goal")
    path = most_likely_path(mdp, pol, stop=goal)
    states = [s for s in dict.fromkeys(path) if include_goal or s != goal]
    if not states:
        raise ValueError(
            f"instance's optimal path {path} has no state besides the goal {goal}: experiment 3 has nothing to change"
        )
    return states


def change_one_path_state(mdp: FiniteMDP, rng=None, *, gamma: float = GAMMA, include_goal: bool = False):
    """Experiment 3's change: one random state on the optimal path (the most likely path of the
    optimal policy, without the goal unless ``include_goal``) gets its rows deranged among its
    actions. Returns ``(T_after, [state])``."""
    gen = as_rng(rng)
    states = path_states(mdp, gamma, include_goal)
    s = int(states[gen.integers(len(states))])
    return permute_state_actions(mdp.T, [s], gen), [s]


def change_all_path_states(mdp: FiniteMDP, rng=None, *, gamma: float = GAMMA, include_goal: bool = False):
    """The stronger change: every optimal-path state's rows deranged. Returns ``(T_after, states)``."""
    gen = as_rng(rng)
    states = path_states(mdp, gamma, include_goal)
    return permute_state_actions(mdp.T, states, gen), states


def _entropy_rows(T):
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -np.where(T > 0, T * np.log(T), 0.0).sum(-1)
    return h


def noisier_cells(mdp: FiniteMDP) -> list[int]:
    """The cells whose dynamics are the noisier group: the labelled noisy cells (``meta["noisy"]``)
    when their rows have the larger mean successor entropy, otherwise all the other cells (under
    the "literal" reading the labelled cells are the least noisy). No labels: no cells."""
    noisy = [s for s in mdp.meta.get("noisy", []) if 0 <= s < mdp.n_states]
    other = [s for s in range(mdp.n_states) if s not in noisy]
    if not noisy or not other:
        return noisy
    H = _entropy_rows(mdp.T)
    return noisy if H[noisy].mean() >= H[other].mean() else other


def row_entropy_report(mdp: FiniteMDP) -> dict:
    """Mean successor entropy (nats) of noisy and of other cells' rows, and the theoretical
    Dirichlet means for both readings over 5 outcomes."""

    H = _entropy_rows(mdp.T)
    noisy = list(mdp.meta.get("noisy", NOISY))
    other = [s for s in range(mdp.n_states) if s not in noisy]

    def mean_dirichlet_entropy(c, K=5):
        # E[H] of a symmetric Dirichlet(c) over K outcomes
        return float(digamma(K * c + 1) - digamma(c + 1))

    return {
        "measured_mean_entropy_noisy": float(H[noisy].mean()),
        "measured_mean_entropy_other": float(H[other].mean()),
        "expected_entropy_5_outcomes": {f"concentration={c}": mean_dirichlet_entropy(c) for c in (0.1, 1.0)},
    }
