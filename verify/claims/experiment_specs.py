"""The paper's three experiments, one declaration each: its settings, its scoring, its figures.

The shape is bsuite's ``experiments/<name>/`` (a sweep, an analysis, its plots), flattened into one
table: :data:`EXPERIMENTS` holds one :class:`ExperimentSpec` per experiment of Section 4 of Lopes et
al. (2012), and :data:`FIGURES` one :class:`FigureSpec` per figure file a run of ``zeta-verify
experiments`` draws a panel of each experiment in. ``zeta-verify experiments``
(:mod:`verify.cli.experiments`) reads this table to build each experiment's configuration, to check
an instance before anything runs, to know which experiment the published replication's numbers
are compared on, and to know which figures to draw; the figure-drawing functions themselves live
in :mod:`verify.reporting.experiment_plots` (a figure is named here by its file and kind, so this
module imports nothing from the reporting layer).

The scoring of an experiment is its claims in the registry (:mod:`verify.claims.registry`, level
``"experiment"``; the built-in ones are :data:`verify.claims.experiments.CLAIMS`, registered as
``exp1a`` ... ``exp3b``): ``ExperimentSpec.claims`` reads them from the registry, by their
``Claim.experiment``. A claim registered from outside
the package is scored too (:func:`verify.claims.experiments.evaluate_claims` reads the registry).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

from verify.claims.registry import all_claims

__all__ = ["EXPERIMENTS", "FIGURES", "ExperimentSpec", "FigureSpec", "get_experiment"]


@dataclass(frozen=True)
class FigureSpec:
    """One figure file of ``zeta-verify experiments``: ``name`` (the file is ``<name>.png``),
    ``kind`` (``"panels"``: mean +/- std curves of ``metric``, one panel per experiment, drawn by
    :func:`verify.reporting.experiment_plots.plot_panels`; ``"final_errors"``: each run's final
    error of ``metric`` with the tolerance lines, by
    :func:`verify.reporting.experiment_plots.plot_final_errors`; ``"performance_profile"``: the
    share of runs whose final error is at most tau against tau, by
    :func:`verify.figures.experiments.plot_performance_profiles`) and its y-axis label."""

    name: str
    kind: Literal["panels", "final_errors", "performance_profile"]
    metric: str
    ylabel: str


@dataclass(frozen=True)
class ExperimentSpec:
    """One experiment of the paper's Section 4.

    Parameters
    ----------
    number : int
        The experiment's number (1, 2 or 3): ``--experiment N``, the keys of results.json.
    title : str
        What the experiment varies, in words.
    settings : mapping
        The :class:`~zeta_theory.rl.experiments.ExperimentConfig` fields this experiment fixes
        (the rest come from the command line, the same for every experiment).
    reads : tuple of str
        The command-line settings (ExperimentConfig fields) only this experiment uses.
    figures : tuple of str
        Names of the :data:`FIGURES` it has a panel in.
    needs_change : bool
        The instance must have a state to change (checked before anything runs).
    compares_published : bool
        With ``--preset replication``, the published replication's numbers are compared with this
        experiment's (its Figure 2 is experiment 1).
    """

    number: int
    title: str
    settings: Mapping[str, Any]
    reads: tuple[str, ...] = ()
    figures: tuple[str, ...] = ()
    needs_change: bool = False
    compares_published: bool = False

    @property
    def claims(self) -> tuple[str, ...]:
        """Registry names of the experiment-level claims that score this experiment (those whose
        :attr:`~verify.claims.registry.Claim.experiment` is its number), in registry order: the
        built-in ones and any registered from outside the package."""
        return tuple(c.name for c in all_claims() if c.level == "experiment" and c.experiment == self.number)


#: The figure files, in the order they are drawn (``environment.png``, the instance's map, is drawn
#: once per run on the 5 x 5 grid world and belongs to no experiment).
FIGURES = (
    FigureSpec("figure1_model_error", "panels", "model_error", "policy value error (learned-model policy)"),
    FigureSpec("figure1_agent_error", "panels", "agent_error", "policy value error (agent policy)"),
    FigureSpec("final_errors", "final_errors", "model_error", "final error (learned-model policy)"),
    FigureSpec("performance_profile", "performance_profile", "model_error", "share of runs with final error <= tau"),
)

_ALL_FIGURES = tuple(f.name for f in FIGURES)


#: The experiments, in order.
EXPERIMENTS = (
    ExperimentSpec(
        number=1,
        title="correct prior: every agent knows the right thresholds and priors",
        settings={"experiment": 1},
        figures=_ALL_FIGURES,
        compares_published=True,
    ),
    ExperimentSpec(
        number=2,
        title="wrong prior: R-MAX's and BEB's thresholds or pseudo-counts are random",
        settings={"experiment": 2},
        reads=("wrong_prior",),
        figures=_ALL_FIGURES,
    ),
    ExperimentSpec(
        number=3,
        title="change of the environment: an optimal-path state is permuted during the run",
        settings={"experiment": 3},
        reads=("change", "change_at", "change_states"),
        figures=_ALL_FIGURES,
        needs_change=True,
    ),
)


def get_experiment(number: int) -> ExperimentSpec:
    """The :class:`ExperimentSpec` of experiment ``number``; ValueError naming the known ones."""
    for spec in EXPERIMENTS:
        if spec.number == number:
            return spec
    known = ", ".join(str(s.number) for s in EXPERIMENTS)
    raise ValueError(f"experiment={number!r} is not an experiment; known are {known}")
