"""zeta-theory: learning-progress estimators of Lopes et al. (NIPS 2012)."""

__version__ = "0.1.0"
