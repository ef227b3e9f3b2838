"""Model-based exploration agents on one core, R independent runs in lockstep.

One :class:`LockstepAgent` holds, for ``R`` independent runs at once (a leading run axis on every
array), the transition counts, the learned state rewards, the mean model ``T_hat`` and the current
plan. What distinguishes the paper's five agents is a small *strategy* object that turns the
agent's data into (i) optional pseudo-counts for the model mean, (ii) a mask of *unknown* pairs
that are planned optimistically and (iii) an additive reward bonus:

======================  ====================================================================
strategy                rule
======================  ====================================================================
:class:`EpsilonGreedy`  unknown = never tried (optimistic initial values); acts at random w.p. epsilon
:class:`RMax`           unknown = ``n(s, a) < m(s, a)`` (per-pair thresholds)
:class:`BEB`            Dirichlet prior ``alpha(s, a, s')`` in the model mean; bonus ``beta / (1 + n + sum alpha)``
                        (Kolter & Ng's posterior count; ``bonus_count="visits"``: ``beta / (1 + n)``)
:class:`ZetaRMax`       unknown = ``zeta(s, a) >= m`` (eq. 2), or fewer than ``k + 1`` samples
:class:`ZetaEB`         bonus ``beta / (1 + 1/sqrt(zeta(s, a)))`` (eq. 3)
======================  ====================================================================

Planning. Rewards are received on arriving in a state; the agent's reward model ``R_hat(s)`` is
the reward seen on arriving in ``s`` (0 until visited); with ``reward_kind="state_action"`` (for
MDPs with rewards per pair, e.g. gymnasium's) it is the mean reward seen for each pair. The planned MDP has
``r(s, a) = sum_s' T_hat(s, a, s') R_hat(s') + bonus(s, a)``. An unknown pair is R-MAX's
optimism: by default (``optimism="reward"``, eqs. 1-2 of the paper) its reward is replaced by
``r_max`` and its transitions are the learned ones; ``optimism="absorbing"`` instead pins its value
at ``r_max / (1 - gamma)``, as if it led to a fictitious absorbing state paying ``r_max`` forever
(the classic construction of Brafman and Tennenholtz). A never-tried pair of an optimistic agent
has an optimistic initial value (``never_tried="optimistic"``, default): it is pinned at
``(r_max + b) / (1 - gamma)`` with ``b`` the strategy's largest bonus (``beta`` for BEB and
zeta-EB, 0 for the others; for R-MAX and zeta-R-MAX only while the pair is unknown), the value of
a pair that pays its reward and bonus bounds forever and the initial value of the published
replication; ``never_tried="model"`` plans it on the default model rows instead (see
``unvisited_model``). Planning is exact policy iteration,
warm-started from the previous policy (``planner="pi"``), or warm-started value iteration with a
residual stop (``planner="vi"``); ``replan_every`` sets how often (in steps) the acting policy is
recomputed.

Open choices of the paper (docs/choices.md §4), each a named option:

* ``learner_prior`` (zeta agents): the Dirichlet learner's symmetric pseudo-count for CV/zeta,
  default 0.01 (the value used by the published replication; 0 makes left-out singletons' loss
  infinite).
* ``negative`` (zeta agents): a negative zeta is clipped at :data:`NEGATIVE_FLOOR` (``"floor"``,
  default; the published replication's ``max(zeta, 0.001)``: zeta-EB keeps a bonus of about
  0.03 beta there, so a pair whose new samples raised its CV is not treated as fully known; the
  measured choice is in docs/experiment-readings.md), clipped at 0 (``"clip"``), or ``"abs"``:
  zeta is Lemma 3's statistic ``|zeta_hat| + alpha sqrt(nu)`` (the absolute value of the
  estimate, then the margin).
* ``before_k`` (zeta agents): with ``n <= k`` samples zeta is undefined; ``"unknown"`` (default)
  treats the pair as maximally promising (zeta = +inf: unknown for zeta-R-MAX, full bonus
  ``beta`` for zeta-EB); ``"known"`` treats it as zeta = 0.
* ``bayesian`` (zeta-EB): False (default) plans on the maximum-likelihood mean; True adds the
  learner's pseudo-counts to the model mean.
* ``replan_every``: 1 (default: replan after every step).
* ``unvisited_model``: the mean model of a never-tried pair without a prior: ``"self"`` (default,
  stays put) or ``"uniform"``.

zeta comes from :class:`zeta_theory.ProgressTracker` (the core estimators, updated for the pair
each run just visited, R runs in lockstep).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from zeta_theory.estimators import MARGINS, add_margin, margin_factor
from zeta_theory.learners import DirichletLearner
from zeta_theory.rl.backends import compiled_available, compiled_unavailable_reason, resolve
from zeta_theory.rl.planning import IncrementalPI, _max_last, _pi_core, _vi_core, bellman_q
from zeta_theory.tracker import ProgressTracker
from zeta_theory.validation import as_rng, check_choice, check_int, check_real, short_repr

__all__ = [
    "AGENT_NAMES",
    "BEB",
    "BEB_MODELS",
    "MAX_PROGRESS_WINDOW",
    "NEGATIVE_FLOOR",
    "NEGATIVE_READINGS",
    "TIE_RULES",
    "EpsilonGreedy",
    "LockstepAgent",
    "RMax",
    "RandomWalkAgent",
    "RunStreams",
    "Strategy",
    "ZetaEB",
    "ZetaRMax",
]

AGENT_NAMES = ("epsilon-greedy", "R-MAX", "BEB", "zeta-R-MAX", "zeta-EB")

#: how a greedy policy picks among actions tied up to ``1e-10 (1 + |Q|)``: "keep" the previous
#: action (exact policy iteration's rule; the default), the "first" tied action (value iteration's
#: argmax), or one drawn at "random" (the published replication's)
TIE_RULES = ("keep", "first", "random")

#: BEB's model: the posterior "mean", or a row "sample"d from the posterior after each visit
BEB_MODELS = ("mean", "sample")

#: the tolerance of a tie (policy iteration's improvement threshold)
_TIE_TOL = 1e-10
#: readings of a negative zeta (``negative=``): clip at 0, clip at :data:`NEGATIVE_FLOOR` (the
#: published replication's ``max(zeta, 0.001)``), or Lemma 3's ``|zeta_hat| + margin``
NEGATIVE_READINGS = ("clip", "floor", "abs")
NEGATIVE_FLOOR = 1e-3


# ----------------------------------------------------------------------------- random streams
class RunStreams:
    """One independent stream of uniforms per run, drawn in blocks.

    Run ``i`` always consumes its own generator's numbers in the same order, whatever the number
    of runs simulated alongside it, so lockstep runs equal one-at-a-time runs with the same seeds.
    """

    def __init__(self, seeds, block: int = 512):
        self._gens = [as_rng(s) for s in seeds]
        self._block = int(block)
        self._buf = np.empty((len(self._gens), 0))
        self._pos = 0

    def __len__(self):
        return len(self._gens)

    def _refill(self) -> None:
        self._buf = np.stack([g.random(self._block) for g in self._gens]) if self._gens else np.empty((0, self._block))
        self._pos = 0

    def next(self) -> np.ndarray:
        """One uniform per run, shape (R,)."""
        if self._pos >= self._buf.shape[1]:
            self._refill()
        u = self._buf[:, self._pos]
        self._pos += 1
        return u

    def take(self, n: int) -> np.ndarray:
        """The next ``n`` uniforms of every run, shape (R, n): the numbers ``n`` calls of
        :meth:`next` would return, column by column (the stream advances the same way)."""
        out = np.empty((len(self._gens), n))
        i = 0
        while i < n:
            if self._pos >= self._buf.shape[1]:
                self._refill()
            k = min(n - i, self._buf.shape[1] - self._pos)
            out[:, i : i + k] = self._buf[:, self._pos : self._pos + k]
            self._pos += k
            i += k
        return out


# ----------------------------------------------------------------------------- strategies
@dataclass
class Strategy:
    """Base class: what makes an agent explore. Subclasses override the hooks below."""

    name: str = field(default="greedy", init=False)
    epsilon: float = field(default=0.0, init=False)

    def setup(self, agent: LockstepAgent) -> None:
        """Allocate per-run arrays once the agent's shapes are known."""

    def model_prior(self, agent) -> np.ndarray | None:
        """Pseudo-counts (broadcastable to (R, S, A, S)) added to the counts in the model mean."""
        return None

    def observe(self, agent, s, a, s_next) -> None:
        """Called after the agent's counts are updated with one transition per run."""

    def unknown(self, agent) -> np.ndarray | None:
        """Boolean (R, S, A): pairs planned optimistically."""
        return None

    def bonus(self, agent) -> np.ndarray | None:
        """Additive reward bonus (R, S, A)."""
        return None

    def untried_bonus(self) -> float | None:
        """The bonus of a never-tried pair's optimistic initial value ``(r_max + b) / (1 - gamma)``
        (``never_tried="optimistic"``; only unknown pairs for strategies with a knownness), or None:
        never-tried pairs are not pinned (no optimism)."""
        return None

    def params(self) -> dict:
        out = {}
        for k, v in self.__dict__.items():
            if k.startswith("_"):
                continue
            if isinstance(v, np.ndarray):
                out[k] = {"shape": list(v.shape), "min": float(v.min()), "max": float(v.max()), "mean": float(v.mean())}
            else:
                out[k] = v
        return out


def _check_prior(prior):
    """``prior`` must be None or finite pseudo-counts >= 0."""
    if prior is not None:
        p = np.asarray(prior, dtype=np.float64)
        if not np.isfinite(p).all() or (p < 0).any():
            raise ValueError("prior must hold finite pseudo-counts >= 0")


def _prior_counts(prior, agent):
    """Optional pseudo-counts broadcast to the agent's (R, S, A, S) counts, and their totals (R, S, A)
    (0.0 without a prior)."""
    if prior is None:
        return None, 0.0
    p = np.broadcast_to(np.asarray(prior, dtype=np.float64), agent.counts.shape)
    return p, p.sum(-1)


def _per_pair(x, name, agent, *, low, low_open=False):
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 0:
        v = check_real(float(arr), name, low=low, low_open=low_open)
        arr = np.full((agent.n_runs, agent.n_states, agent.n_actions), v)
    else:
        try:
            arr = np.array(np.broadcast_to(arr, (agent.n_runs, agent.n_states, agent.n_actions)))
        except ValueError:
            raise ValueError(
                f"{name} must be a scalar or broadcast to (R, S, A) = "
                f"{(agent.n_runs, agent.n_states, agent.n_actions)}, got shape {arr.shape}"
            ) from None
        bad = ~np.isfinite(arr) | (arr <= low if low_open else arr < low)
        if bad.any():
            raise ValueError(f"{name}={arr[bad].flat[0]!r} must be {'>' if low_open else '>='} {low} (per-pair array)")
    return arr


@dataclass
class EpsilonGreedy(Strategy):
    """Model-based epsilon-greedy with optimistic initial values: a never-tried pair is planned at
    ``r_max / (1 - gamma)``; with probability ``epsilon`` the agent acts uniformly at random."""

    epsilon: float = 0.1
    optimistic: bool = True

    def __post_init__(self):
        self.name = "epsilon-greedy"
        self.epsilon = check_real(self.epsilon, "epsilon", low=0.0, high=1.0)

    def unknown(self, agent):
        return agent.n == 0 if self.optimistic else None

    def untried_bonus(self):
        return 0.0 if self.optimistic else None


@dataclass
class RMax(Strategy):
    """R-MAX: a pair is unknown while ``n(s, a) + prior_total < m(s, a)``.

    ``m`` is a scalar or a per-pair array broadcastable to (R, S, A) (thresholds matched to each
    cell's noise, or random ones). ``prior``: optional pseudo-counts (R, S, A, S) added to the
    counts in the model mean; with ``count_prior=True`` they also count as visits (the
    paper's experiment 2: a random prior "translated to counts for R-MAX")."""

    m: object = 10
    prior: object = None
    count_prior: bool = True

    def __post_init__(self):
        self.name = "R-MAX"
        m = np.asarray(self.m, dtype=np.float64)
        if not np.isfinite(m).all() or (m < 1).any():
            raise ValueError(f"m={self.m!r} must be >= 1")
        _check_prior(self.prior)

    def setup(self, agent):
        self._m = _per_pair(self.m, "m", agent, low=1.0)
        self._prior, tot = _prior_counts(self.prior, agent)
        self._prior_tot = tot if self.count_prior else 0.0

    def model_prior(self, agent):
        return self._prior

    def unknown(self, agent):
        return agent.n + self._prior_tot < self._m

    def untried_bonus(self):
        return 0.0  # a never-tried unknown pair: r_max / (1 - gamma)


@dataclass
class BEB(Strategy):
    """Bayesian exploration bonus (Kolter & Ng 2009): Dirichlet prior ``prior`` (R, S, A, S) or
    (S, A, S) in the model mean and bonus ``beta / (1 + n_eff(s, a))`` where ``n_eff`` is the
    posterior total (``bonus_count="posterior"``: visits + prior total, as in Kolter & Ng) or the
    visits alone (``"visits"``)."""

    beta: float = 1.0
    prior: object = None
    bonus_count: str = "posterior"
    #: "mean": plan on the posterior mean (the paper's words); "sample": after each visit the
    #: pair's model row is a draw from its Dirichlet posterior (the published replication's)
    model: str = "mean"

    def __post_init__(self):
        self.name = "BEB"
        self.beta = check_real(self.beta, "beta", low=0.0)
        self.bonus_count = check_choice(self.bonus_count, "bonus_count", ("posterior", "visits"))
        self.model = check_choice(self.model, "model", BEB_MODELS)
        _check_prior(self.prior)

    def setup(self, agent):
        self._prior, self._prior_tot = _prior_counts(self.prior, agent)

    def model_prior(self, agent):
        return self._prior

    def bonus(self, agent):
        n_eff = agent.n + (self._prior_tot if self.bonus_count == "posterior" else 0.0)
        return self.beta / (1.0 + n_eff)

    def untried_bonus(self):
        return self.beta  # the largest bonus: (r_max + beta) / (1 - gamma), the published replication's


#: Largest window ``k`` of the zeta strategies (each state-action keeps its last ``k`` successors).
MAX_PROGRESS_WINDOW = 100_000


@dataclass
class _ZetaBase(Strategy):
    k: int = 10
    alpha: float = 0.0
    learner_prior: float = 0.01
    negative: str = "floor"
    before_k: str = "unknown"
    margin: str = "paper"

    def _check(self):
        self.k = check_int(self.k, "k", low=1, high=MAX_PROGRESS_WINDOW)
        self.alpha = check_real(self.alpha, "alpha", low=0.0)
        self.learner_prior = check_real(self.learner_prior, "learner_prior", low=0.0)
        self.negative = check_choice(self.negative, "negative", NEGATIVE_READINGS)
        self.before_k = check_choice(self.before_k, "before_k", ("unknown", "known"))
        self.margin = check_choice(self.margin, "margin", MARGINS)

    def setup(self, agent):
        self._prog = ProgressTracker(
            agent.n_states,
            agent.n_actions,
            agent.n_states,
            self.k,
            DirichletLearner(self.learner_prior),
            self.alpha,
            margin=self.margin,
            n_runs=agent.n_runs,
        )

    def observe(self, agent, s, a, s_next):
        self._prog.update_checked(s, a, s_next)  # indices validated by LockstepAgent.observe

    def zeta_values(self) -> np.ndarray:
        """zeta after the negative-value rule, +inf (or 0) where undefined (n <= k)."""
        if self.negative in ("clip", "floor"):
            z = np.maximum(self._prog.zeta, 0.0 if self.negative == "clip" else NEGATIVE_FLOOR)
        else:  # Lemma 3's statistic |zeta_hat| + alpha sqrt(nu) (the margin added to |zeta_hat|)
            z = add_margin(np.abs(self._prog.zeta_hat), self._prog.nu, self.alpha, margin_factor(self.margin))
        undefined = np.asarray(self._prog.n) <= self.k
        z[undefined | np.isnan(z)] = np.inf if self.before_k == "unknown" else 0.0
        return z


@dataclass
class ZetaRMax(_ZetaBase):
    """zeta-R-MAX (eq. 2): a pair is unknown unless ``zeta(s, a) < m``."""

    m: float = 1.0

    def __post_init__(self):
        self.name = "zeta-R-MAX"
        self._check()
        self.m = check_real(self.m, "m", low=0.0, low_open=True)

    def unknown(self, agent):
        return ~(self.zeta_values() < self.m)

    def untried_bonus(self):
        return 0.0


@dataclass
class ZetaEB(_ZetaBase):
    """zeta-EB (eq. 3): bonus ``beta / (1 + 1/sqrt(zeta))`` (= ``beta`` where zeta is +inf, 0 where 0)."""

    beta: float = 1.0
    bayesian: bool = False

    def __post_init__(self):
        self.name = "zeta-EB"
        self._check()
        self.beta = check_real(self.beta, "beta", low=0.0)

    def model_prior(self, agent):
        return self.learner_prior if self.bayesian and self.learner_prior > 0 else None

    def bonus(self, agent):
        z = self.zeta_values()
        with np.errstate(invalid="ignore", divide="ignore"):
            sq = np.sqrt(z)
            frac = np.where(np.isinf(sq), 1.0, sq / (1.0 + sq))
        return self.beta * frac

    def untried_bonus(self):
        return self.beta  # the bonus of zeta = +inf: (r_max + beta) / (1 - gamma)


# ----------------------------------------------------------------------------- the core
class LockstepAgent:
    """R independent runs of one model-based agent, advanced together.

    Parameters
    ----------
    n_states, n_actions : sizes of the MDP (the states are known from the start).
    strategy : a :class:`Strategy` (one per agent; it may hold per-run arrays).
    gamma : discount in (0, 1).
    seeds : one seed (int / SeedSequence) per run for the agent's own randomness (epsilon draws).
    r_max : the optimistic reward (default 1, the goal reward).
    planner : what plans (:data:`zeta_theory.rl.backends.PLANNERS`): "pi" (the product: exact
        policy iteration, kept up to date incrementally by
        :class:`~zeta_theory.rl.planning.IncrementalPI`), "reference" (a test oracle: exact policy
        iteration, warm-started, re-run at every plan; same decisions, slower) or "vi" (value
        iteration, warm-started, residual stop ``vi_tol``; a product: the published replication's
        kind of planner).
        ``"pi-numpy"`` (deprecated) is ``planner="pi", engine="python"``.
    engine : how the planner runs (:data:`zeta_theory.rl.backends.ENGINES`): "auto" (default;
        with ``planner="pi"``: the compiled kernel where numba is there, else the reference
        planner, which makes the same decisions faster than the numpy class on small MDPs),
        "compiled" (the compiled kernel; ValueError without it) or "python" (the numpy
        IncrementalPI, the tested reference of the kernel; the compiled engine of
        :func:`~zeta_theory.rl.experiments.run_agent` then steps this agent in python). The old
        "numpy" / "numba" are accepted with a DeprecationWarning.
    replan_every : recompute the acting policy every this many steps (1 = every step).
    unvisited_model : mean model of a never-tried pair without prior: "self" or "uniform".
    optimism : "reward" (default: an unknown pair's reward is r_max, its transitions the learned
        ones; eqs. 1-2) or "absorbing" (unknown pair pinned at r_max/(1-gamma)).
    never_tried : "optimistic" (default: a never-tried pair the strategy plans optimistically is
        pinned at ``(r_max + b) / (1 - gamma)``, ``b`` the strategy's :meth:`Strategy.untried_bonus`)
        or "model" (planned on the default model rows with the strategy's reward and bonus).
    reward_kind : "arrival" (rewards of states, received on arriving; the paper's) or
        "state_action" (rewards of pairs, received when acting).
    ties : how the greedy policies (acting and learned-model) pick among tied actions
        (:data:`TIE_RULES`): "keep" (default: the previous action, exact policy iteration's rule),
        "first" or "random". Other rules than "keep" plan with the reference planner in python.
    """

    def __init__(
        self,
        n_states: int,
        n_actions: int,
        strategy: Strategy,
        *,
        gamma: float = 0.95,
        seeds=(0,),
        r_max: float = 1.0,
        planner: str = "pi",
        engine: str = "auto",
        replan_every: int = 1,
        vi_tol: float = 1e-6,
        unvisited_model: str = "self",
        optimism: str = "reward",
        reward_kind: str = "arrival",
        never_tried: str = "optimistic",
        ties: str = "keep",
    ):
        self.n_states = S = check_int(n_states, "n_states", low=1)
        self.n_actions = A = check_int(n_actions, "n_actions", low=1)
        if not isinstance(strategy, Strategy):
            raise TypeError(f"strategy={strategy!r} must be a Strategy")
        self.strategy = strategy
        self.gamma = check_real(gamma, "gamma", low=0.0, high=1.0, low_open=True, high_open=True)
        self.r_max = check_real(r_max, "r_max")
        planner, engine = resolve(planner, engine, where="LockstepAgent")
        assert planner is not None and engine is not None
        if engine == "compiled" and planner != "pi":
            raise ValueError(f"engine='compiled' plans with planner='pi' only, got planner={planner!r}")
        if engine == "compiled" and not compiled_available():
            raise ValueError(
                f"engine='compiled' cannot run here: {compiled_unavailable_reason()}; use engine='auto' or 'python'"
            )
        self.ties = check_choice(ties, "ties", TIE_RULES)
        if engine == "compiled" and self.ties != "keep":
            raise ValueError(
                f"engine='compiled' keeps the previous action on ties, got ties={self.ties!r}; "
                "use engine='auto' or 'python' (they run it in python)"
            )
        self.planner, self.engine = planner, engine
        self.replan_every = check_int(replan_every, "replan_every", low=1)
        self.vi_tol = check_real(vi_tol, "vi_tol", low=0.0, low_open=True)
        self.unvisited_model = check_choice(unvisited_model, "unvisited_model", ("self", "uniform"))
        self.optimism = check_choice(optimism, "optimism", ("absorbing", "reward"))
        self.never_tried = check_choice(never_tried, "never_tried", ("optimistic", "model"))
        self.reward_kind = check_choice(reward_kind, "reward_kind", ("arrival", "state_action"))
        seeds = list(seeds)
        if not seeds:
            raise ValueError("seeds=[] must hold one seed per run")
        self.n_runs = R = len(seeds)
        self.streams = RunStreams(seeds)
        # ties="random" and BEB's sampled rows draw from a stream of their own (the epsilon draws
        # of the runs' streams stay as they are)
        self._aux_rng = np.random.default_rng([_seed_word(x) for x in seeds] + [0x7135])
        self.counts = np.zeros((R, S, A, S))
        self.n = np.zeros((R, S, A))
        self.R_hat = np.zeros((R, S) if self.reward_kind == "arrival" else (R, S, A))
        #: states each run has seen an episode terminate in (see ``observe(terminated=...)``)
        self.terminal = np.zeros((R, S), dtype=bool)
        self.T_hat = np.zeros((R, S, A, S))
        self._ri = np.arange(R)
        self._si = np.arange(S)[None, :]
        self._eye = np.eye(S)
        strategy.setup(self)
        prior = strategy.model_prior(self)
        self._prior, self._prior_tot = _prior_counts(prior, self)
        self._init_model()
        self._r_hat: np.ndarray | None = self._full_model_rewards() if self.reward_kind == "arrival" else None
        self.policy = np.zeros((R, S), dtype=np.intp)
        self.model_policy = np.zeros((R, S), dtype=np.intp)
        self.V = np.zeros((R, S))
        self._Q: np.ndarray | None = None
        self._residual = np.zeros(R)
        self._steps_since_plan = 0
        self.n_plans = 0
        #: policy-iteration improvement checks summed over plans (with R runs in lockstep a plan
        #: takes as many checks as its slowest run needs)
        self.n_pi_checks = 0
        self._T_plan: np.ndarray | None = None
        self._unk_prev: np.ndarray | None = None
        self._touched: list[tuple[np.ndarray, np.ndarray]] = []
        self._P_prev: np.ndarray | None = None
        self._rp_prev: np.ndarray | None = None
        self._inc: IncrementalPI | None = None
        self._inc_model: IncrementalPI | None = None
        self._n_model: np.ndarray | None = None
        self._term_model: np.ndarray | None = None
        self._plan_rows: tuple[np.ndarray, ...] | None = None
        self._term_prev: np.ndarray | None = None
        self._plan_T: np.ndarray | None = None
        self._plan_r: np.ndarray | None = None
        self.plan()

    # -- model
    def _default_rows(self):
        S = self.n_states
        if self.unvisited_model == "uniform":
            return np.full((self.n_runs, S, self.n_actions, S), 1.0 / S)
        rows = np.zeros((self.n_runs, S, self.n_actions, S))
        idx = np.arange(S)
        rows[:, idx, :, idx] = 1.0
        return rows

    def _init_model(self):
        if self._prior is None:
            self.T_hat = self._default_rows()
        else:
            tot = self._prior_tot[..., None]
            with np.errstate(invalid="ignore", divide="ignore"):
                T = np.where(tot > 0, self._prior / np.where(tot > 0, tot, 1.0), 0.0)
            self.T_hat = np.where(tot > 0, T, self._default_rows())

    def _update_rows(self, s, a):
        ri = self._ri
        c = self.counts[ri, s, a]
        n = self.n[ri, s, a][:, None]
        if self._prior is None:
            self.T_hat[ri, s, a] = c / n
        else:
            p = self._prior[ri, s, a]
            if getattr(self.strategy, "model", "mean") == "sample":  # a draw from the Dirichlet posterior
                g = self._aux_rng.gamma(c + p)
                self.T_hat[ri, s, a] = g / g.sum(axis=-1, keepdims=True)
            else:
                self.T_hat[ri, s, a] = (c + p) / (n + self._prior_tot[ri, s, a][:, None])

    # -- acting
    def act(self, states) -> np.ndarray:
        """Actions (R,) for the current states (R,), epsilon-random where the strategy says so."""
        states = self._indices(states, "states")
        try:
            if (states < 0).any():  # negative indices would wrap around
                raise IndexError
            a = self.policy[self._ri, states]
        except IndexError:
            raise ValueError(f"states={states!r} must lie in 0..{self.n_states - 1}") from None
        eps = self.strategy.epsilon
        if eps > 0:
            u = self.streams.next()
            v = self.streams.next()
            rand = u < eps
            a = np.where(rand, np.minimum((v * self.n_actions).astype(np.intp), self.n_actions - 1), a)
        return a

    def _indices(self, x, name) -> np.ndarray:
        """``x`` as (n_runs,) intp indices (range not checked), or a ValueError naming ``name``."""
        arr = np.asarray(x)
        if arr.shape != self._ri.shape or arr.dtype.kind not in "iu":
            raise ValueError(
                f"{name} of shape {arr.shape} and dtype {arr.dtype} must be integer indices of shape "
                f"(n_runs,) = {self._ri.shape}"
            )
        return arr.astype(np.intp, copy=False)  # unsigned values too large for intp turn negative here

    def _out_of_range(self, s, a, s_next) -> ValueError:
        return ValueError(
            f"s={s!r}, a={a!r}, s_next={s_next!r} must lie in 0..{self.n_states - 1} (states) "
            f"and 0..{self.n_actions - 1} (actions)"
        )

    def observe(self, s, a, s_next, reward, terminated=None) -> None:
        """Learn from one transition per run: (R,) arrays; ``reward`` (scalar or (R,)) is received on
        arriving in ``s_next``. ``terminated`` (optional (R,) bools): the episode ended on arriving in
        ``s_next``, which the run then knows as terminal (planned with value 0, never unknown, no
        bonus). Bad input raises ``ValueError`` before anything is learned."""
        ri = self._ri
        s, a, s_next = self._indices(s, "s"), self._indices(a, "a"), self._indices(s_next, "s_next")
        if ((s | a | s_next) < 0).any():  # negative indices would wrap around
            raise self._out_of_range(s, a, s_next)
        try:
            reward = np.broadcast_to(np.asarray(reward, dtype=np.float64), ri.shape)
        except (TypeError, ValueError):
            raise ValueError(f"reward={reward!r} must be a number or {ri.shape[0]} numbers (one per run)") from None
        if not np.isfinite(reward).all():
            bad = reward[~np.isfinite(reward)].flat[0]
            raise ValueError(f"reward={short_repr(reward)} must be finite, found {float(bad)!r}")
        term = None if terminated is None else np.asarray(terminated)
        if term is not None and (term.shape != ri.shape or term.dtype != bool):
            raise ValueError(f"terminated of shape {term.shape} and dtype {term.dtype} must be {ri.shape[0]} bools")
        try:
            self.counts[ri, s, a, s_next] += 1  # nothing is changed when an index is too large
        except IndexError:
            raise self._out_of_range(s, a, s_next) from None
        if term is not None and term.any():
            self.terminal[ri[term], s_next[term]] = True
        self.n[ri, s, a] += 1
        if self.reward_kind == "arrival":
            old = self.R_hat[ri, s_next]
            self.R_hat[ri, s_next] = reward
            moved = np.flatnonzero(self.R_hat[ri, s_next] != old)
        else:  # running mean of the rewards seen for the pair
            self.R_hat[ri, s, a] += (reward - self.R_hat[ri, s, a]) / self.n[ri, s, a]
        self._update_rows(s, a)
        if self.reward_kind == "arrival":  # r_hat changes in the updated rows, and in runs whose R_hat changed
            assert self._r_hat is not None  # set in __init__ for arrival rewards
            self._r_hat[ri, s, a] = np.einsum("rs,rs->r", self.T_hat[ri, s, a], self.R_hat)
            if moved.size:
                self._r_hat[moved] = self._full_model_rewards(moved)
        self._touched.append((s, a))
        self.strategy.observe(self, s, a, s_next)
        self._steps_since_plan += 1
        if self._steps_since_plan >= self.replan_every:
            self.plan()

    # -- planning
    def _full_model_rewards(self, runs=None) -> np.ndarray:
        """``T_hat R_hat`` (arrival rewards) of all runs or of ``runs``."""
        T, Rh = (self.T_hat, self.R_hat) if runs is None else (self.T_hat[runs], self.R_hat[runs])
        S, A = self.n_states, self.n_actions
        return np.matmul(T.reshape(-1, S * A, S), Rh[..., None])[..., 0].reshape(-1, S, A)

    def model_rewards(self) -> np.ndarray:
        """``r_hat(s, a) = sum_s' T_hat(s, a, s') R_hat(s')`` (R, S, A), no bonus (state-action
        rewards: the mean reward seen for the pair, 0 if never tried). Kept up to date by
        :meth:`observe` (the rows just updated, and whole runs whose ``R_hat`` changed)."""
        return (self.R_hat if self._r_hat is None else self._r_hat).copy()

    @property
    def last_residual(self) -> np.ndarray:
        """Sup-norm Bellman residual (R,) of the last plan's values in the planning model (exact
        policy iteration: rounding level)."""
        if self._Q is None and self._incremental() and self._plan_T is not None and self._plan_r is not None:
            self._Q = bellman_q(self._plan_T, self._plan_r, self.V, self.gamma)
            self._plan_T = self._plan_r = None
        if self._Q is not None:
            self._residual = np.abs(_max_last(self._Q) - self.V).max(axis=-1)
            self._Q = None
        return self._residual

    def planning_model(self) -> tuple[np.ndarray, np.ndarray]:
        """The (T, r) the acting policy is optimal for: model mean, bonus, optimistic unknown pairs.

        ``T`` is kept between calls and only the rows whose unknown status changed, or whose
        counts changed, are rewritten (do not modify the returned array).
        """
        r = self.model_rewards()
        b = self.strategy.bonus(self)
        if b is not None:
            r = r + b
        unk = self.strategy.unknown(self)
        term = self.terminal[..., None] if self.terminal.any() else None
        if term is not None:  # known terminal states: rows of zeros and reward 0 pin their value at 0
            r = np.where(term, 0.0, r)
            if unk is not None:
                unk = unk & ~term
        # never-tried pairs pinned at the strategy's optimistic initial value (never_tried="optimistic")
        b_pin = self.strategy.untried_bonus() if self.never_tried == "optimistic" else None
        pin = None
        if b_pin is not None:
            pin = self.n == 0 if unk is None else (self.n == 0) & unk
            if term is not None:
                pin = pin & ~term
        absorbing = unk is not None and self.optimism == "absorbing"
        if not absorbing and (pin is None or not pin.any()):
            rows = self._rows_since_last_plan()
            # after a plan on pinned rows (self._T_plan) every formerly pinned row may have changed
            self._plan_rows = None if self._T_plan is not None else rows
            self._touched = []
            self._T_plan = None
            T = self.T_hat if term is None else np.where(term[..., None], 0.0, self.T_hat)
            if unk is not None and unk.any():
                r = np.where(unk, self.r_max, r)
            return T, r
        zero = np.zeros(self.n.shape, dtype=bool)  # the pinned rows
        for mask in (unk if absorbing else None, pin, term):
            if mask is not None:
                zero = zero | mask
        if self._T_plan is None:
            self._T_plan = np.where(zero[..., None], 0.0, self.T_hat)
            self._plan_rows = None
        else:
            changed = zero != self._unk_prev
            for ts, ta in self._touched:
                changed[self._ri, ts, ta] = True
            idx = np.nonzero(changed)
            if idx[0].size:
                self._T_plan[idx] = np.where(zero[idx][:, None], 0.0, self.T_hat[idx])
            self._plan_rows = idx
        self._unk_prev = zero.copy()
        self._touched = []
        if absorbing and unk is not None:
            r = np.where(unk, self.r_max / (1.0 - self.gamma), r)
        elif unk is not None:
            r = np.where(unk, self.r_max, r)
        if pin is not None and b_pin is not None:  # a zero row and reward v give the value v
            r = np.where(pin, (self.r_max + b_pin) / (1.0 - self.gamma), r)
        return self._T_plan, r

    def _rows_since_last_plan(self):
        """``(run, s, a)`` indices of the rows of the planned ``T`` that may have changed since the
        last call of :meth:`planning_model` with ``optimism="reward"`` (or no unknown pairs): the
        pairs observed since, and every pair of a state that became terminal; None the first time."""
        term = self.terminal.copy()
        prev, self._term_prev = self._term_prev, term
        if prev is None:
            return None
        parts = [(self._ri, ts, ta) for ts, ta in self._touched]
        new_term = np.nonzero(term & ~prev)
        if new_term[0].size:
            A = self.n_actions
            parts.append(
                (np.repeat(new_term[0], A), np.repeat(new_term[1], A), np.tile(np.arange(A), new_term[0].size))
            )
        if not parts:
            e = np.zeros(0, dtype=np.intp)
            return e, e, e
        bs, ss, aa = zip(*parts)
        return np.concatenate(bs), np.concatenate(ss), np.concatenate(aa)

    def _incremental(self) -> bool:
        """Plans with :class:`IncrementalPI`: ``planner="pi"`` with ``engine="python"`` or
        ``"compiled"``, or ``"auto"`` where the compiled kernel is there (the numpy version is
        slower than the reference planner on small MDPs: without numba, ``"auto"`` runs the
        reference planner, which makes the same decisions). The first call may import numba."""
        if self.ties != "keep":  # IncrementalPI keeps the previous action among tied ones
            return False
        return self.planner == "pi" and (self.engine != "auto" or compiled_available())

    def plan(self) -> None:
        """Recompute the acting policy (warm-started), exactly.

        With ``planner="pi"`` (default; with ``engine="auto"`` and without numba, as
        ``"reference"``): :class:`zeta_theory.rl.planning.IncrementalPI`, policy
        iteration kept up to date under the rows and rewards that changed since the last plan
        (rank-one updates of the policy values, a bound that proves most runs' policies
        unchanged; docs/performance.md). With ``planner="reference"``: warm-started policy
        iteration in which the runs whose planned rows under the current policy did not change
        keep their exact values and skip the first evaluation (the planner before the incremental
        one; same decisions; the test oracle of ``"pi"``). With ``planner="vi"``: warm-started
        value iteration to residual ``vi_tol``."""
        T, r = self.planning_model()
        if self._incremental():
            inc = self._inc
            if inc is None or self._plan_rows is None:
                self._inc = inc = IncrementalPI(T, r, self.gamma, self.policy, engine=self.engine)
            else:
                inc.update(T, r, self._plan_rows, policy=self.policy)
            self.policy, self.V = inc.policy.copy(), inc.V.copy()
            self._Q, self._plan_T, self._plan_r = None, T, r
            self.n_pi_checks += inc.rounds
        elif self.planner == "vi":
            res = _vi_core(T, r, self.gamma, T.shape[:-3], self.V, self.vi_tol, 100_000)
            self.policy, self.V, self._residual, self._Q = res.policy, res.V, res.residual, None
        else:
            # runs whose rows under the current policy did not change keep their exact values
            bi, si = self._ri[:, None], self._si
            policy = self.policy.copy()
            P = T[bi, si, policy]
            rp = r[bi, si, policy]
            if self._P_prev is None:
                stale = np.ones(self.n_runs, dtype=bool)
            else:
                stale = (self._P_prev != P).reshape(self.n_runs, -1).any(axis=1) | (rp != self._rp_prev).any(axis=1)
            plan = _pi_core(T, r, self.gamma, policy, self.V.copy(), stale, self._eye, P0=P, rp0=rp, residual=False)
            V, Q, policy = plan.V, plan.Q, plan.policy
            if plan.rounds > 1:  # some runs switched actions: their rows under the new policy
                moved = np.flatnonzero((policy != self.policy).any(axis=1))
                P[moved] = T[moved[:, None], si, policy[moved]]
                rp[moved] = r[moved[:, None], si, policy[moved]]
            self.policy, self.V, self._Q = policy, V, Q  # the residual is computed when asked for
            self.n_pi_checks += plan.rounds
            self._P_prev, self._rp_prev = P, rp
        if self.ties != "keep":
            self.policy = self._break_ties(T, r, self.V, self.policy)
            self._P_prev = None  # the reference planner re-evaluates every run from the new policy
        self._steps_since_plan = 0
        self.n_plans += 1

    def _break_ties(self, T, r, V, policy) -> np.ndarray:
        """``policy`` with each state's action re-picked among the actions tied with the best (up
        to ``1e-10 (1 + |Q|)``) by ``ties``: the first of them, or one drawn at random."""
        Q = bellman_q(T, r, V, self.gamma)
        best = Q.max(axis=-1, keepdims=True)
        tied = best - _TIE_TOL * (1.0 + np.abs(best)) <= Q
        if self.ties == "first":
            return np.argmax(tied, axis=-1).astype(np.intp)
        keys = np.where(tied, self._aux_rng.random(tied.shape), -1.0)
        return np.argmax(keys, axis=-1).astype(np.intp)

    def greedy_model_policy(self) -> np.ndarray:
        """The optimal policy (R, S) of the learned model: mean transitions, learned rewards, no bonus."""
        policy = self.model_policy.copy()
        T, r = self.T_hat, self.model_rewards()
        if self.terminal.any():  # known terminal states have value 0
            T = np.where(self.terminal[..., None, None], 0.0, T)
            r = np.where(self.terminal[..., None], 0.0, r)
        if self._incremental():  # kept up to date from the pairs visited since the last call
            inc = self._inc_model
            if inc is None:
                self._inc_model = inc = IncrementalPI(T, r, self.gamma, policy, engine=self.engine)
            else:
                rows = np.nonzero((self.n != self._n_model) | (self.terminal != self._term_model)[..., None])
                inc.update(T, r, rows)
            self._n_model, self._term_model = self.n.copy(), self.terminal.copy()
            self.model_policy = inc.policy.copy()
            return self.model_policy.copy()
        res = _pi_core(
            T,
            r,
            self.gamma,
            policy,
            np.zeros((self.n_runs, self.n_states)),
            np.ones(self.n_runs, dtype=bool),
            self._eye,
        )
        policy = res.policy if self.ties == "keep" else self._break_ties(T, r, res.V, res.policy)
        self.model_policy = policy
        return policy

    def acting_policy(self) -> np.ndarray:
        """The agent's current behaviour: (R, S) actions, or (R, S, A) probabilities with epsilon > 0."""
        eps = self.strategy.epsilon
        if eps <= 0:
            return self.policy
        P = np.full((self.n_runs, self.n_states, self.n_actions), eps / self.n_actions)
        P[self._ri[:, None], np.arange(self.n_states)[None, :], self.policy] += 1.0 - eps
        return P

    def params(self) -> dict:
        return {
            "strategy": self.strategy.name,
            **self.strategy.params(),
            "gamma": self.gamma,
            "r_max": self.r_max,
            "planner": self.planner,
            "replan_every": self.replan_every,
            "unvisited_model": self.unvisited_model,
            "optimism": self.optimism,
            "never_tried": self.never_tried,
            "reward_kind": self.reward_kind,
            "ties": self.ties,
        }


def _seed_word(seed) -> int:
    """One 32-bit word of a run's seed (an int or a SeedSequence), for the agent's own stream."""
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return int(ss.generate_state(1)[0])


class RandomWalkAgent(LockstepAgent):
    """A saboteur of the PAC-MDP checks: R-MAX's knownness without R-MAX's directed exploration.

    In every run that still has an unknown pair (``n(s, a) < m``, :class:`RMax`), the acting policy
    is redrawn after every plan, uniformly at random per state from the run's own stream: the agent
    explores by a random walk. Once every pair of a run is known, the run follows the plan (exact
    policy iteration on the learned model). On a combination lock (one correct action per state,
    every other action back to the start) a random walk needs about ``A^S`` steps to reach the far
    end, so the sample complexity grows exponentially in ``|S|``. Acts deterministically given the
    policy (``strategy.epsilon == 0``), so a step's policy can be scored as any other agent's.
    """

    def __init__(self, n_states: int, n_actions: int, *, m: float = 1, **kwargs):
        super().__init__(n_states, n_actions, RMax(m=m), **kwargs)

    def plan(self) -> None:
        super().plan()
        pairs = self.strategy.unknown(self)
        assert pairs is not None  # R-MAX always has a knownness
        unknown = np.any(np.asarray(pairs).reshape(self.n_runs, -1), axis=1, keepdims=True)  # (R, 1)
        if unknown.any():
            u = np.stack([self.streams.next() for _ in range(self.n_states)], axis=1)  # (R, S)
            walk = np.minimum((u * self.n_actions).astype(np.intp), self.n_actions - 1)
            self.policy = np.where(unknown, walk, self.policy)

    def params(self) -> dict:
        return {**super().params(), "explore": "random walk while some pair is unknown"}
