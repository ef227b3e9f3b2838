"""``zeta-verify estimator MODULE:OBJECT``: put your own progress estimator through
:func:`~verify.estimator_checks.check_estimator`.

``MODULE:OBJECT`` names an estimator instance (an object with ``estimate(head, tail) -> (zeta_hat,
nu)``, the core ``ProgressEstimator`` protocol) or a class with a no-argument constructor, importable
from the current directory, e.g. ``zeta_theory.example_estimators:KFoldEstimator``. Everything else
is ``zeta-verify learner`` (:mod:`verify.cli.learner`, the same code): the same options (``--claim``,
``--cases``, ``--budget``, ``--seed``, ``--xfail``, ``--strict``, ``--no-plots``, ``--resume``), the
same outputs with ``estimator`` for ``learner`` (``estimator_checks.csv``, an "Estimator checks"
section at the top of ``report.md``, results.json's ``estimator_checks``, raw lemma results under
``--out/estimator/``; default ``--out ./zeta-estimator-report``) and the same exit status: 0 when no
check failed, 1 when any failed (with ``--strict``, also when an applicable lemma check was inconclusive), 2 for bad
usage (one line on stderr), 130 when interrupted.
"""

from __future__ import annotations

import argparse

from verify.cli import learner
from verify.cli.learner import ESTIMATOR

__all__ = ["INTERRUPT_HINT", "configure_parser", "run"]

#: what an interrupted ``estimator`` run keeps
INTERRUPT_HINT = learner.INTERRUPT_HINT.replace("--out/learner", "--out/estimator")


def configure_parser(parser: argparse.ArgumentParser) -> None:
    """Options of ``zeta-verify estimator`` (those of ``zeta-verify learner``)."""
    learner.configure_parser(parser, ESTIMATOR)


def run(args: argparse.Namespace) -> int:
    """Run ``zeta-verify estimator``; prints one line per check and a summary."""
    return learner.run(args, ESTIMATOR)
