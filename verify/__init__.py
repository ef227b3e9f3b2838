"""verify: the laboratory around ``zeta_theory``: checks of the paper's claims, with verdicts.

The tree is the map:

* ``verify.claims``: the claim registry, the claim author's API (``verify.claims.api``:
  ``CheckResult``, ``Decision``, ``claim_check``, the rule for ``p_fail``) and the claims themselves
  (``lemmas`` for Lemma 1, eqs. 11-12, Lemma 2 and Lemma 3; ``lemma4``; ``experiments`` for the
  claims of Section 4);
* ``verify.cases``, ``verify.samplers``, ``verify.stats``: what a check is run on, how its data are
  drawn (exactly or by Monte-Carlo), the statistics of its verdicts;
* ``verify.running``: the suite runner, executors (processes, Dask) and the saved-results store;
* ``verify.figures``: every figure, drawn from plain dicts and arrays (no claim knowledge);
* ``verify.reporting``: verdict tables, report.md, a run's figures laid out per case;
* ``verify.cli``: the ``zeta-verify`` command;
* ``verify.learner_checks``, ``verify.estimator_checks`` and ``verify.pytest_plugin``: validate your
  own learner or progress estimator;
  ``verify.search`` and ``verify.strategies``: counterexample search and hypothesis strategies.

The sub-packages are layers, imported one way (base, figures, claims, checks, reporting, the
runner, the command line): docs/architecture.md says which module stands where and why, and
``tests/test_layers.py`` enforces it.

Names are imported lazily on first use (PEP 562), so ``import verify`` (for instance by the pytest
plugin at pytest start-up) does not pull in scipy and statsmodels until a check is used.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = [
    "BUDGETS",
    "Budget",
    "Case",
    "CheckResult",
    "Claim",
    "Decision",
    "LearnerCheckError",
    "LearnerCheckStatus",
    "LearnerCheckWarning",
    "RunSummary",
    "builtin_cases",
    "check_estimator",
    "check_learner",
    "claim_check",
    "claim_names",
    "get_claim",
    "load_cases",
    "parametrize_with_estimator_checks",
    "parametrize_with_lemma_checks",
    "register_claim",
    "run_checks",
    "run_suite",
    "score_claims",
    "search_claim",
]

#: where each public name lives (imported on first use)
_HOME = {
    "BUDGETS": ("verify.cases", "BUDGETS"),
    "Budget": ("verify.cases", "Budget"),
    "Case": ("verify.cases", "Case"),
    "builtin_cases": ("verify.cases", "builtin_cases"),
    "load_cases": ("verify.cases", "load_cases"),
    "CheckResult": ("verify.claims.api", "CheckResult"),
    "Decision": ("verify.claims.api", "Decision"),
    "claim_check": ("verify.claims.api", "claim_check"),
    "run_checks": ("verify.claims.lemmas", "run_checks"),
    "Claim": ("verify.claims.registry", "Claim"),
    "claim_names": ("verify.claims.registry", "claim_names"),
    "get_claim": ("verify.claims.registry", "get_claim"),
    "register_claim": ("verify.claims.registry", "register_claim"),
    "score_claims": ("verify.claims.experiments", "score_claims"),
    "RunSummary": ("verify.running.runner", "RunSummary"),
    "run_suite": ("verify.running.runner", "run"),
    "search_claim": ("verify.search", "search_claim"),
    "check_learner": ("verify.learner_checks", "check_learner"),
    "check_estimator": ("verify.estimator_checks", "check_estimator"),
    "LearnerCheckError": ("verify.learner_checks", "LearnerCheckError"),
    "LearnerCheckStatus": ("verify.learner_checks", "LearnerCheckStatus"),
    "LearnerCheckWarning": ("verify.learner_checks", "LearnerCheckWarning"),
    "parametrize_with_lemma_checks": ("verify.pytest_plugin", "parametrize_with_lemma_checks"),
    "parametrize_with_estimator_checks": ("verify.pytest_plugin", "parametrize_with_estimator_checks"),
}


def __getattr__(name: str) -> Any:
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module 'verify' has no attribute {name!r}")
    value = getattr(importlib.import_module(home[0]), home[1])
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
