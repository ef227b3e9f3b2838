"""verify: the laboratory around ``zeta_theory`` (cases, samplers, checks, reports, command line).

Names are imported lazily on first use (PEP 562), so ``import verify`` (for instance by the pytest
plugin at pytest start-up) does not pull in scipy and statsmodels until a check is used.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    # the lemma harness
    "BUDGETS": "cases",
    "CLAIMS": "cases",
    "Budget": "cases",
    "Case": "cases",
    "builtin_cases": "cases",
    "get_budget": "cases",
    "load_cases": "cases",
    "CHECKS": "checks",
    "CheckResult": "checks",
    "apply_holm": "checks",
    "check_eq11": "checks",
    "check_eq12": "checks",
    "check_lemma1": "checks",
    "check_lemma2": "checks",
    "check_lemma3": "checks",
    "run_checks": "checks",
    "RunSummary": "runner",
    "run": "runner",
    "Sample": "samplers",
    "SampleCache": "samplers",
    "dirichlet_marginal": "samplers",
    "exact_sample": "samplers",
    "mc_sample": "samplers",
    "sample": "samplers",
    "search_all": "search",
    "search_claim": "search",
    # validate your own learner
    "check_learner": "learner_checks",
    "default_learner_cases": "learner_checks",
    "supported_sizes": "learner_checks",
    "LearnerCheck": "learner_checks",
    "LearnerCheckStatus": "learner_checks",
    "LearnerCheckError": "learner_checks",
    "LearnerCheckWarning": "learner_checks",
    "LEARNER_CLAIMS": "learner_checks",
    "parametrize_with_lemma_checks": "pytest_plugin",
}

# (the list of checks is verify.learner_checks.learner_checks: a package attribute of that name would
# be shadowed by the submodule)
__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'verify' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
