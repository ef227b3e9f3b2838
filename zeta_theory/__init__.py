"""zeta-theory: the learning-progress estimators of Lopes, Lang, Toussaint and Oudeyer (NIPS 2012).

Reference implementations of the Dirichlet learner, the leave-one-out cross-validation loss, the
learning-progress estimator zeta_hat and its margin zeta (eqs. 4-9), an online tracker, exact
moments by enumeration and asymptotic predictions.
"""

__version__ = "0.1.0"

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
]
