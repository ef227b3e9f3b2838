"""zeta-theory: the learning-progress estimators of Lopes, Lang, Toussaint and Oudeyer (NIPS 2012).

Reference implementations of the Dirichlet learner, the leave-one-out cross-validation loss, the
learning-progress estimator zeta_hat and its margin zeta (eqs. 4-9), an online tracker, exact
moments by enumeration and asymptotic predictions; finite MDPs, planners, the paper's grid world,
the lockstep agents (epsilon-greedy, R-MAX, BEB, zeta-R-MAX, zeta-EB) and the experiments.
"""

__version__ = "0.2.0"

from . import asymptotics, exact, reference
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
from .learners import DirichletLearner, Learner, generic_loo_losses, loo_losses
from .tracker import ProgressTracker
from . import agents, experiments, gridworld, mdp, planning
from .mdp import FiniteMDP, check_transitions, expected_rewards, policy_evaluation, random_mdp
from .planning import PlanResult, backward_induction, policy_iteration, value_iteration
from .gridworld import (DEFAULT_INSTANCE_SEED, DEFAULT_READING, PropertyShare, change_all_path_states,
                        change_one_path_state, has_property, load_instance, make_gridworld, property_share)
from .agents import BEB, EpsilonGreedy, LockstepAgent, RMax, Strategy, ZetaEB, ZetaRMax
from .experiments import AGENT_PARAMS, ExperimentConfig, evaluate_claims, run_agent, run_experiment, run_one
from . import pac
from .pac import (PACRun, is_communicating, late_increase, levelled_off, measure_sample_complexity, pac_mdp,
                  row_varentropies, zeta_floors)

__all__ = [
    "__version__",
    "Learner",
    "DirichletLearner",
    "loo_losses",
    "generic_loo_losses",
    "cv_loss",
    "cv_variance",
    "cv_and_variance",
    "insample_loss",
    "zeta_hat",
    "zeta_hat_insample",
    "zeta",
    "split_sequence",
    "MARGINS",
    "ProgressTracker",
    "ExactMoments",
    "moments",
    "c1",
    "entropy",
    "varentropy",
    "zeta_hat_limit",
    "predicted_mean_zeta_hat",
    "predicted_mean_cv",
    "exact",
    "asymptotics",
    "reference",
    "FiniteMDP", "check_transitions", "expected_rewards", "policy_evaluation", "random_mdp",
    "PlanResult", "value_iteration", "policy_iteration", "backward_induction",
    "make_gridworld", "load_instance", "has_property", "property_share", "PropertyShare",
    "change_one_path_state", "change_all_path_states", "DEFAULT_INSTANCE_SEED", "DEFAULT_READING",
    "Strategy", "EpsilonGreedy", "RMax", "BEB", "ZetaRMax", "ZetaEB", "LockstepAgent",
    "ExperimentConfig", "AGENT_PARAMS", "run_agent", "run_one", "run_experiment", "evaluate_claims",
    "mdp", "planning", "gridworld", "agents", "experiments",
    "pac", "PACRun", "pac_mdp", "is_communicating", "measure_sample_complexity", "late_increase",
    "levelled_off", "row_varentropies", "zeta_floors",
]
