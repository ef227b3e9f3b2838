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

from zeta_theory import asymptotics, exact, families, likelihood, progress, reference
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
from zeta_theory.families import (
    CategoricalLaw,
    CategoricalLearner,
    GaussianLaw,
    GaussianLearner,
    LaplaceLaw,
    LinearGaussianLearner,
    PoissonLaw,
    PoissonLearner,
    RegressionLaw,
    law_from_spec,
    learner_from_spec,
)
from zeta_theory.learners import DirichletLearner, Learner, generic_loo_losses, loo_losses
from zeta_theory.likelihood import (
    LikelihoodLearner,
    likelihood_cv,
    likelihood_cv_and_variance,
    likelihood_zeta,
    likelihood_zeta_hat,
    likelihood_zeta_hat_and_nu,
    loo_logpdf,
    numerical_takeuchi_trace,
    takeuchi_trace,
    zeta_hat_limit_any,
)
from zeta_theory.progress import PaperEstimator, ProgressEstimator
from zeta_theory.tags import Tags, get_tags
from zeta_theory.tracker import ProgressTracker

__all__ = [
    "MARGINS",
    "CategoricalLaw",
    "CategoricalLearner",
    "DirichletLearner",
    "ExactMoments",
    "GaussianLaw",
    "GaussianLearner",
    "LaplaceLaw",
    "Learner",
    "LikelihoodLearner",
    "LinearGaussianLearner",
    "PaperEstimator",
    "PoissonLaw",
    "PoissonLearner",
    "ProgressEstimator",
    "ProgressTracker",
    "RegressionLaw",
    "Tags",
    "__version__",
    "asymptotics",
    "c1",
    "cv_and_variance",
    "cv_loss",
    "cv_variance",
    "entropy",
    "exact",
    "families",
    "generic_loo_losses",
    "get_tags",
    "insample_loss",
    "law_from_spec",
    "learner_from_spec",
    "likelihood",
    "likelihood_cv",
    "likelihood_cv_and_variance",
    "likelihood_zeta",
    "likelihood_zeta_hat",
    "likelihood_zeta_hat_and_nu",
    "loo_logpdf",
    "loo_losses",
    "moments",
    "numerical_takeuchi_trace",
    "predicted_mean_cv",
    "predicted_mean_zeta_hat",
    "progress",
    "reference",
    "split_sequence",
    "takeuchi_trace",
    "varentropy",
    "zeta",
    "zeta_hat",
    "zeta_hat_insample",
    "zeta_hat_limit",
    "zeta_hat_limit_any",
]
