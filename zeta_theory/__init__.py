"""zeta-theory: the learning-progress estimators of Lopes, Lang, Toussaint and Oudeyer (NIPS 2012).

The core, importable with numpy and scipy alone: the Dirichlet learner, the leave-one-out
cross-validation loss, the learning-progress estimator zeta_hat and its margin zeta (eqs. 4-9), an
online tracker, exact moments by enumeration and asymptotic predictions, and the progress-estimator
protocol (:mod:`zeta_theory.progress`: ``estimate(head, tail) -> (zeta_hat, nu)``, the paper's
estimator as its reference implementation; more in :mod:`zeta_theory.example_estimators`).

The reinforcement-learning part (finite MDPs, planners, the paper's grid world, the lockstep agents
epsilon-greedy, R-MAX, BEB, zeta-R-MAX and zeta-EB, the experiments and the Lemma 4 measurement)
is the sub-package :mod:`zeta_theory.rl`. Verdicts and statistical tests are not here: they are
the laboratory's, in the ``verify`` package.
"""

__version__ = "0.2.0"

from zeta_theory import asymptotics, exact, progress, reference
from zeta_theory.asymptotics import c1, entropy, predicted_mean_cv, predicted_mean_zeta_hat, varentropy, zeta_hat_limit
from zeta_theory.estimators import (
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
from zeta_theory.exact import ExactMoments, moments
from zeta_theory.learners import DirichletLearner, Learner, generic_loo_losses, loo_losses
from zeta_theory.progress import PaperEstimator, ProgressEstimator
from zeta_theory.tags import Tags, get_tags
from zeta_theory.tracker import ProgressTracker

__all__ = [
    "MARGINS",
    "DirichletLearner",
    "ExactMoments",
    "Learner",
    "PaperEstimator",
    "ProgressEstimator",
    "ProgressTracker",
    "Tags",
    "__version__",
    "asymptotics",
    "c1",
    "cv_and_variance",
    "cv_loss",
    "cv_variance",
    "entropy",
    "exact",
    "generic_loo_losses",
    "get_tags",
    "insample_loss",
    "loo_losses",
    "moments",
    "predicted_mean_cv",
    "predicted_mean_zeta_hat",
    "progress",
    "reference",
    "split_sequence",
    "varentropy",
    "zeta",
    "zeta_hat",
    "zeta_hat_insample",
    "zeta_hat_limit",
]
