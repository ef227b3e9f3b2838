"""The tabulated kernel of zeta_theory.estimators applies to the learners whose capability tags
declare the Dirichlet closed forms (zeta_theory.tags), not to a class by name."""

from __future__ import annotations

import numpy as np

from zeta_theory import estimators
from zeta_theory.learners import DirichletLearner
from zeta_theory.tags import Tags


class _Sub(DirichletLearner):
    """Inherits the closed forms' methods but not the tag (a subclass may change the model)."""


class _Declares(DirichletLearner):
    """A subclass that declares the tag again: the closed forms apply."""

    def __zeta_tags__(self) -> Tags:
        return Tags(predict=True, closed_form_loo=True, dirichlet_closed_forms=True, has_loss=True, has_learner=True)


def test_the_kernel_reads_the_tag_per_class():
    assert estimators._closed_forms(DirichletLearner(1.0))
    assert not estimators._closed_forms(_Sub(1.0))
    assert estimators._closed_forms(_Declares(0.5))
    assert not estimators._closed_forms(object())


def test_tabulated_and_direct_kernels_agree():
    counts = np.random.default_rng(0).integers(1, 6, size=(estimators._TABLE_MIN_SIZE, 3))
    assert estimators._tabulates(DirichletLearner(1.0), counts)
    assert not estimators._tabulates(_Sub(1.0), counts)
    assert estimators._tabulates(_Declares(1.0), counts)
    np.testing.assert_allclose(
        estimators.cv_and_variance(counts, _Sub(1.0)), estimators.cv_and_variance(counts, DirichletLearner(1.0)),
        rtol=1e-9, atol=1e-12,
    )  # fmt: skip
