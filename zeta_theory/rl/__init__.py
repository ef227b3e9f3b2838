"""zeta_theory.rl: finite MDPs, planners, the paper's grid world, the lockstep agents, the
experiments of Section 4 and the sample-complexity measurement of Lemma 4.

Model code only: simulations and exact evaluations. The verdicts on the paper's claims are
computed from these outputs by ``verify.claims``.
"""

from zeta_theory.rl import agents, experiments, gridworld, mdp, pac, planning
from zeta_theory.rl.agents import BEB, EpsilonGreedy, LockstepAgent, RMax, Strategy, ZetaEB, ZetaRMax
from zeta_theory.rl.experiments import AGENT_PARAMS, ExperimentConfig, run_agent, run_experiment, run_one
from zeta_theory.rl.gridworld import (
    DEFAULT_INSTANCE_SEED,
    DEFAULT_READING,
    change_all_path_states,
    change_one_path_state,
    has_property,
    load_instance,
    make_gridworld,
)
from zeta_theory.rl.mdp import FiniteMDP, check_transitions, expected_rewards, policy_evaluation, random_mdp
from zeta_theory.rl.pac import PACRun, measure_sample_complexity, pac_mdp
from zeta_theory.rl.planning import PlanResult, backward_induction, policy_iteration, value_iteration

__all__ = [
    "AGENT_PARAMS",
    "BEB",
    "DEFAULT_INSTANCE_SEED",
    "DEFAULT_READING",
    "EpsilonGreedy",
    "ExperimentConfig",
    "FiniteMDP",
    "LockstepAgent",
    "PACRun",
    "PlanResult",
    "RMax",
    "Strategy",
    "ZetaEB",
    "ZetaRMax",
    "agents",
    "backward_induction",
    "change_all_path_states",
    "change_one_path_state",
    "check_transitions",
    "expected_rewards",
    "experiments",
    "gridworld",
    "has_property",
    "load_instance",
    "make_gridworld",
    "mdp",
    "measure_sample_complexity",
    "pac",
    "pac_mdp",
    "planning",
    "policy_evaluation",
    "policy_iteration",
    "random_mdp",
    "run_agent",
    "run_experiment",
    "run_one",
    "value_iteration",
]
