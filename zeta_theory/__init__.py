"""zeta-theory: the learning-progress estimators of Lopes, Lang, Toussaint and Oudeyer (NIPS 2012).

Reference implementations of the Dirichlet learner, the leave-one-out cross-validation loss, the
learning-progress estimator zeta_hat and its margin zeta (eqs. 4-9), an online tracker, exact
moments by enumeration and asymptotic predictions; finite MDPs, planners, the paper's grid world,
the lockstep agents (epsilon-greedy, R-MAX, BEB, zeta-R-MAX, zeta-EB) and the experiments.
"""

__version__ = "0.2.0"

from . import agents, asymptotics, exact, experiments, gridworld, mdp, pac, planning, reference
from .agents import BEB, EpsilonGreedy, LockstepAgent, RMax, Strategy, ZetaEB, ZetaRMax
from .asymptotics import c1, entropy, predicted_mean_cv, predicted_mean_zeta_hat, varentropy, zeta_hat_limit
from .estimators import (
    MARGINS,
    cv_and_variance,
    cv_loss,
    cv_variance,
    insample_loss,
    split_sequence,
    zeta,
    zeta_hat,
    zeta_hat_insample,
)
from .exact import ExactMoments, moments
from .experiments import AGENT_PARAMS, ExperimentConfig, evaluate_claims, run_agent, run_experiment, run_one
from .gridworld import (
    DEFAULT_INSTANCE_SEED,
    DEFAULT_READING,
    PropertyShare,
    change_all_path_states,
    change_one_path_state,
    has_property,
    load_instance,
    make_gridworld,
    property_share,
)
from .learners import DirichletLearner, Learner, generic_loo_losses, loo_losses
from .mdp import FiniteMDP, check_transitions, expected_rewards, policy_evaluation, random_mdp
from .pac import (
    PACRun,
    is_communicating,
    late_increase,
    levelled_off,
    measure_sample_complexity,
    pac_mdp,
    row_varentropies,
    zeta_floors,
)
from .planning import PlanResult, backward_induction, policy_iteration, value_iteration
from .tracker import ProgressTracker

__all__ = [
    "AGENT_PARAMS",
    "BEB",
    "DEFAULT_INSTANCE_SEED",
    "DEFAULT_READING",
    "MARGINS",
    "DirichletLearner",
    "EpsilonGreedy",
    "ExactMoments",
    "ExperimentConfig",
    "FiniteMDP",
    "Learner",
    "LockstepAgent",
    "PACRun",
    "PlanResult",
    "ProgressTracker",
    "PropertyShare",
    "RMax",
    "Strategy",
    "ZetaEB",
    "ZetaRMax",
    "__version__",
    "agents",
    "asymptotics",
    "backward_induction",
    "c1",
    "change_all_path_states",
    "change_one_path_state",
    "check_transitions",
    "cv_and_variance",
    "cv_loss",
    "cv_variance",
    "entropy",
    "evaluate_claims",
    "exact",
    "expected_rewards",
    "experiments",
    "generic_loo_losses",
    "gridworld",
    "has_property",
    "insample_loss",
    "is_communicating",
    "late_increase",
    "levelled_off",
    "load_instance",
    "loo_losses",
    "make_gridworld",
    "mdp",
    "measure_sample_complexity",
    "moments",
    "pac",
    "pac_mdp",
    "planning",
    "policy_evaluation",
    "policy_iteration",
    "predicted_mean_cv",
    "predicted_mean_zeta_hat",
    "property_share",
    "random_mdp",
    "reference",
    "row_varentropies",
    "run_agent",
    "run_experiment",
    "run_one",
    "split_sequence",
    "value_iteration",
    "varentropy",
    "zeta",
    "zeta_floors",
    "zeta_hat",
    "zeta_hat_insample",
    "zeta_hat_limit",
]
