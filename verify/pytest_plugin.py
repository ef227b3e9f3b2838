"""pytest plugin: the lemma checks of :func:`~verify.check_learner` as tests of your own suite.

Registered as the ``pytest11`` entry point ``zeta_verify`` (after ``pip install``, pytest loads it
itself; ``-p zeta_verify`` names it); from a source checkout without the entry point, load it with
``-p verify.pytest_plugin``. Both spellings work either way: loaded by ``-p verify.pytest_plugin``
while the entry point is installed, the module blocks the entry point's name
(:func:`pytest_plugin_registered`), so pytest does not register it a second time under another
name. It provides

* :func:`parametrize_with_lemma_checks`, like scikit-learn's ``parametrize_with_checks``: every check
  of every learner becomes its own test, with an id ``<learner>-<check>``::

      from verify.pytest_plugin import parametrize_with_lemma_checks
      from zeta_theory import DirichletLearner

      @parametrize_with_lemma_checks([DirichletLearner(1.0), MyLearner()])
      def test_lemmas(learner, check):
          check(learner)

  A failed check fails its test with the check's message (claim, statistic, bound, n, seed); a
  skipped one (not applicable, or inconclusive) is reported as skipped with the reason; a check
  named in ``expected_failures`` that fails is an ``xfail``. The checks of one learner are computed
  once, on first use, and shared by its tests (so Holm's correction across them is that of
  :func:`check_learner`).
* :func:`parametrize_with_estimator_checks`, the same for progress estimators (the checks of
  :func:`~verify.check_estimator`), with the arguments ``estimator, check``::

      from verify.pytest_plugin import parametrize_with_estimator_checks
      from zeta_theory.progress import PaperEstimator

      @parametrize_with_estimator_checks([PaperEstimator(), MyEstimator()])
      def test_estimator_lemmas(estimator, check):
          check(estimator)
* hypothesis profiles ``ci`` (derandomised, no example database), ``dev`` (hypothesis' defaults,
  no deadline) and ``thorough`` (2000 examples), **opt-in**: the plugin registers and loads one
  only when asked, by ``--zeta-hypothesis-profile NAME`` or ``ZETA_HYPOTHESIS_PROFILE=NAME``.
  Installing the package changes nothing in anyone else's test run: a project's own hypothesis
  profiles and settings are left as they are. (This project's own tests load them in conftest,
  ``ci`` under ``CI``, else ``dev``.)
* ``ZETA_LEMMA_BUDGET`` (``quick``/``standard``/``full``): the default budget of the lemma checks.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from importlib.metadata import entry_points
from typing import Any

from verify.cases import BUDGETS
from verify.estimator_checks import check_estimator, estimator_checks
from verify.learner_checks import LearnerCheckError, check_learner, learner_checks
from zeta_theory.validation import safe_repr

__all__ = [
    "BUDGET_ENV",
    "ENTRY_POINT",
    "PROFILES",
    "PROFILE_ENV",
    "LemmaCheck",
    "load_hypothesis_profile",
    "parametrize_with_estimator_checks",
    "parametrize_with_lemma_checks",
    "plugin_args",
    "plugin_installed",
    "pytest_addoption",
    "pytest_configure",
    "pytest_plugin_registered",
    "pytest_report_header",
    "register_hypothesis_profiles",
]

PROFILE_ENV = "ZETA_HYPOTHESIS_PROFILE"
BUDGET_ENV = "ZETA_LEMMA_BUDGET"
#: name -> keyword arguments of ``hypothesis.settings.register_profile``
PROFILES: dict[str, dict[str, Any]] = {
    "ci": dict(derandomize=True, database=None, deadline=None, max_examples=60),
    "dev": dict(deadline=None, max_examples=100),
    "thorough": dict(deadline=None, max_examples=2000),
}


def register_hypothesis_profiles() -> None:
    """Register :data:`PROFILES` (idempotent; the project's own tests load them through conftest).

    Each profile is hypothesis' ``default`` profile with its own settings on top: not the profile
    loaded when this runs (hypothesis loads its own ``ci`` profile when it detects a CI
    environment, and ``dev`` would otherwise inherit its derandomisation there)."""
    from hypothesis import HealthCheck, settings  # lazy: hypothesis is heavy, only the search needs it

    base = settings.get_profile("default")
    for name, kw in PROFILES.items():
        kw = dict(kw)
        if name in ("ci", "thorough"):
            kw["suppress_health_check"] = [HealthCheck.too_slow]
        settings.register_profile(name, parent=base, **kw)


def _profile_name() -> str:
    return os.environ.get(PROFILE_ENV) or ("ci" if os.environ.get("CI") else "dev")


def load_hypothesis_profile(name: str | None = None) -> str:
    """Load profile ``name`` (default from ``ZETA_HYPOTHESIS_PROFILE``); ValueError if unknown."""
    from hypothesis import settings  # lazy: hypothesis is heavy, only the search needs it

    name = name or _profile_name()
    if name not in PROFILES:
        raise ValueError(f"{PROFILE_ENV}={name!r} must be one of {', '.join(PROFILES)}")
    settings.load_profile(name)
    return name


def _budget() -> str:

    b = os.environ.get(BUDGET_ENV) or "quick"
    if b not in BUDGETS:
        raise ValueError(f"{BUDGET_ENV}={b!r} must be one of {', '.join(BUDGETS)}")
    return b


def plugin_installed() -> bool:
    """Whether this module is registered as a ``pytest11`` entry point (pytest then loads it itself)."""

    return any(ep.value == __name__ for ep in entry_points(group="pytest11"))


def plugin_args() -> list[str]:
    """``["-p", "verify.pytest_plugin"]`` unless the entry point is installed.

    pytest refuses to register one plugin module under two names, so with the entry point
    installed an extra ``-p verify.pytest_plugin`` (or ``pytest_plugins = [...]``) is an error.
    """
    return [] if plugin_installed() else ["-p", __name__]


# ---------------------------------------------------------------------------- pytest hooks
#: the name of this module's ``pytest11`` entry point (pyproject.toml)
ENTRY_POINT = "zeta_verify"


def pytest_plugin_registered(plugin, manager) -> None:
    """Registered under its module name (``-p verify.pytest_plugin``), this module blocks its entry
    point's name, so that pytest's loading of the ``pytest11`` entry points that follows skips it
    (registering one module under two names is an error in pytest)."""
    if (
        plugin is sys.modules[__name__]
        and manager.get_name(plugin) != ENTRY_POINT
        and manager.get_plugin(ENTRY_POINT) is None
        and not manager.is_blocked(ENTRY_POINT)
    ):
        manager.set_blocked(ENTRY_POINT)


def pytest_addoption(parser) -> None:
    group = parser.getgroup("zeta-verify")
    group.addoption(
        "--zeta-hypothesis-profile",
        default=None,
        metavar="NAME",
        help=f"load the zeta-verify hypothesis profile NAME ({', '.join(PROFILES)}); default: none, "
        f"unless {PROFILE_ENV} is set",
    )


def _asked_profile(config) -> str | None:
    return config.getoption("zeta_hypothesis_profile", default=None) or os.environ.get(PROFILE_ENV) or None


def pytest_configure(config) -> None:
    import pytest  # lazy: pytest is there only in a test run

    config.addinivalue_line(
        "markers", "lemma_check: a check of verify.check_learner (from parametrize_with_lemma_checks)"
    )
    name = _asked_profile(config)
    if name is None:  # opt-in: nothing of hypothesis is touched unless asked for
        return
    register_hypothesis_profiles()
    try:
        load_hypothesis_profile(name)
    except ValueError as exc:
        raise pytest.UsageError(str(exc)) from None


def pytest_report_header(config) -> str:
    name = _asked_profile(config)
    profile = f"hypothesis profile {name!r}" if name else "no hypothesis profile loaded (opt-in)"
    return f"zeta-verify: {profile}, lemma budget {os.environ.get(BUDGET_ENV) or 'quick'!r} ({BUDGET_ENV})"


# ------------------------------------------------------------------------- parametrization
class _Suite:
    """All checks of one learner (``subject="estimator"``: one estimator), run once on first use."""

    def __init__(self, learner, claims, cases, budget, rng, expected_failures, subject: str = "learner"):
        self.learner, self.claims, self.cases = learner, claims, cases
        self.budget, self.rng, self.expected = budget, rng, expected_failures
        self.subject = subject
        self._statuses: dict[str, Any] | None = None

    def status(self, name: str):
        if self._statuses is None:
            run: Callable[..., Any] = check_learner
            if self.subject == "estimator":
                run = check_estimator
            budget = self.budget or _budget()
            res = run(
                self.learner,
                claims=self.claims,
                cases=self.cases,
                budget=budget,
                rng=self.rng,
                on_fail=None,
                expected_failures=self.expected,
            )
            self._statuses = {s.check: s for s in res}
        return self._statuses[name]


class LemmaCheck:
    """The ``check`` argument of a parametrized test: ``check(learner)`` runs one named check."""

    def __init__(self, name: str, suite: _Suite):
        self.name, self._suite = name, suite

    def __repr__(self) -> str:
        return self.name

    def __call__(self, learner: Any = None):
        import pytest  # lazy: pytest is there only in a test run

        if learner is not None and learner is not self._suite.learner:
            raise ValueError(f"{self.name} was parametrized for {self._suite.learner!r}, not {learner!r}")
        st = self._suite.status(self.name)
        if st.status == "failed":
            raise LearnerCheckError(st.message, [st])
        if st.status == "skipped":
            pytest.skip(st.message)
        if st.status == "xfail":
            pytest.xfail(st.message)
        return st


def _learner_id(learner: Any) -> str:

    r = safe_repr(learner)
    if not r or "; repr raised " in r or " at 0x" in r or len(r) > 60:
        return type(learner).__name__
    return r.replace(" ", "")


def parametrize_with_lemma_checks(
    learners: Any,
    *,
    claims: Iterable[str] | None = None,
    cases: Sequence | str | None = None,
    budget: str | None = None,
    rng: Any = 0,
    expected_failures: Mapping[str, str] | None = None,
):
    """``pytest.mark.parametrize("learner, check", ...)`` over every check of every learner.

    ``learners``: one learner or a list of them. ``claims``, ``cases``, ``expected_failures``: as
    in :func:`~verify.check_learner`. ``budget``: default ``ZETA_LEMMA_BUDGET`` or ``"quick"``.
    ``rng``: the root seed (default 0, so a run is reproducible). Test ids are
    ``<learner>-<check name>``, e.g. ``DirichletLearner(prior=1.0)-lemma1_rate[rate-binary]``.
    """

    return _parametrize("learner", learners, learner_checks, claims, cases, budget, rng, expected_failures)


def _parametrize(subject: str, objects: Any, build, claims, cases, budget, rng, expected_failures):
    """The ``parametrize`` mark of :func:`parametrize_with_lemma_checks` (``subject="learner"``,
    ``build=learner_checks``) and :func:`parametrize_with_estimator_checks` (``"estimator"``)."""
    import pytest  # lazy: pytest is there only in a test run

    objects = list(objects) if isinstance(objects, (list, tuple)) else [objects]
    if not objects:
        raise ValueError(f"{subject}s=[] must hold at least one {subject}")
    params = []
    ids_seen: dict[str, int] = {}
    for obj in objects:
        # the builders also take a TOML path (see their docstrings), which their annotations omit
        checks = build(obj, claims=claims, cases=cases, budget=budget or _budget())
        suite = _Suite(obj, claims, cases, budget, rng, expected_failures, subject=subject)
        lid = _learner_id(obj)
        k = ids_seen.get(lid, 0)
        ids_seen[lid] = k + 1
        if k:
            lid = f"{lid}{k}"
        for chk in checks:
            params.append(
                pytest.param(obj, LemmaCheck(chk.name, suite), id=f"{lid}-{chk.name}", marks=pytest.mark.lemma_check)
            )
    return pytest.mark.parametrize(f"{subject}, check", params)


def parametrize_with_estimator_checks(
    estimators: Any,
    *,
    claims: Iterable[str] | None = None,
    cases: Sequence | str | None = None,
    budget: str | None = None,
    rng: Any = 0,
    expected_failures: Mapping[str, str] | None = None,
):
    """``pytest.mark.parametrize("estimator, check", ...)`` over every check of every progress
    estimator (:func:`~verify.check_estimator`); as :func:`parametrize_with_lemma_checks` otherwise.
    Test ids are ``<estimator>-<check name>``, e.g. ``PaperEstimator(...)-eq12[rate-binary]``."""

    return _parametrize("estimator", estimators, estimator_checks, claims, cases, budget, rng, expected_failures)
