"""The pytest plugin, run in a separate pytest process (pytester): one test per check, outcomes
follow the statuses, hypothesis profiles come from ZETA_HYPOTHESIS_PROFILE."""

from pathlib import Path

import pytest

pytest_plugins = ["pytester"]

REPO = Path(__file__).resolve().parents[1]

SUITE = """
import numpy as np
import pytest
from verify.pytest_plugin import parametrize_with_lemma_checks
from verify.cases import Case
from zeta_theory import DirichletLearner

CASES = [Case("a", p=(0.8, 0.2), k=1, n=(8, 16, 32, 64, 128, 256, 512, 1024), claims=("lemma2",)),
         Case("b", p=(0.7, 0.3, 0.0), k=1, n=(6, 12, 24, 48, 96, 192, 384, 768), claims=("lemma2",))]


class Uniform:
    def predict(self, counts):
        c = np.asarray(counts, float)
        return np.full(c.shape, 1.0 / c.shape[-1])


@parametrize_with_lemma_checks([DirichletLearner(1.0), Uniform()], claims=["api", "lemma2"], cases=CASES)
def test_lemmas(learner, check):
    check(learner)


@parametrize_with_lemma_checks(Uniform(), claims=["lemma2"], cases=CASES,
                               expected_failures={"lemma2[a]": "ignores its data"})
def test_expected(learner, check):
    check(learner)
"""


@pytest.fixture
def isolated(pytester, monkeypatch):
    monkeypatch.setenv("PYTHONPATH", str(REPO))
    # only the plugins asked for: works whether or not the zeta_verify entry point is installed
    monkeypatch.setenv("PYTEST_DISABLE_PLUGIN_AUTOLOAD", "1")
    monkeypatch.delenv("ZETA_HYPOTHESIS_PROFILE", raising=False)
    monkeypatch.delenv("CI", raising=False)
    return pytester


def test_each_check_is_its_own_test_with_a_readable_id(isolated):
    isolated.makepyfile(test_suite=SUITE)
    r = isolated.runpytest_subprocess("-p", "verify.pytest_plugin", "--collect-only", "-q")
    out = r.stdout.str()
    assert "test_lemmas[DirichletLearner(prior=1.0)-check_predict_simplex]" in out
    assert "test_lemmas[DirichletLearner(prior=1.0)-lemma2[a]]" in out
    assert "test_lemmas[Uniform-lemma2[b]]" in out
    # 5 contract checks + 2 lemma2 cases, for each of 2 learners; 2 more in test_expected
    assert "16 tests collected" in out


def test_outcomes_follow_the_statuses(isolated):
    isolated.makepyfile(test_suite=SUITE)
    r = isolated.runpytest_subprocess("-p", "verify.pytest_plugin", "-rA")
    # Dirichlet: 5 contract (its closed-form loo_losses included) + 2 lemma2 pass; Uniform: 4 contract
    # pass, check_loo_losses skipped (no closed form), lemma2 fails on 2 cases; test_expected: 1 xfail, 1 failed
    r.assert_outcomes(passed=11, failed=3, skipped=1, xfailed=1)
    out = r.stdout.str()
    assert "lemma2[a] FAILED: Lemma 2" in out and "seed=0" in out
    assert "ignores its data" in out


@pytest.mark.parametrize("profile, examples", [("thorough", 2000), ("ci", 60), ("dev", 100)])
def test_hypothesis_profile_from_the_environment(isolated, monkeypatch, profile, examples):
    monkeypatch.setenv("ZETA_HYPOTHESIS_PROFILE", profile)
    isolated.makepyfile(
        test_profile=f"""
from hypothesis import settings
def test_profile():
    assert settings.default.max_examples == {examples}
    assert settings.default.deadline is None
"""
    )
    r = isolated.runpytest_subprocess("-p", "verify.pytest_plugin")
    r.assert_outcomes(passed=1)
    assert f"hypothesis profile '{profile}'" in r.stdout.str()


def test_unknown_profile_is_a_usage_error(isolated, monkeypatch):
    monkeypatch.setenv("ZETA_HYPOTHESIS_PROFILE", "nope")
    isolated.makepyfile(test_x="def test_x():\n    pass\n")
    r = isolated.runpytest_subprocess("-p", "verify.pytest_plugin")
    assert r.ret == pytest.ExitCode.USAGE_ERROR
    assert "ZETA_HYPOTHESIS_PROFILE='nope'" in r.stderr.str()


@pytest.mark.parametrize(
    "name, examples, derandomized, has_database, too_slow_suppressed",
    [("ci", 60, True, False, True), ("dev", 100, False, True, False), ("thorough", 2000, False, True, True)],
)
def test_a_loaded_profile_is_what_hypothesis_tests_run_with(
    name, examples, derandomized, has_database, too_slow_suppressed
):
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    from verify.pytest_plugin import load_hypothesis_profile, register_hypothesis_profiles

    before = settings.get_current_profile_name()
    register_hypothesis_profiles()
    try:
        assert load_hypothesis_profile(name) == name
        s = settings()  # the settings a test without its own @settings gets
        assert s.max_examples == examples and s.deadline is None and s.derandomize is derandomized
        assert (s.database is not None) is has_database
        assert (HealthCheck.too_slow in s.suppress_health_check) is too_slow_suppressed
        if examples <= 100:  # (2000 examples take seconds)
            seen = []

            @given(st.integers())
            def prop(x):
                seen.append(x)

            prop()
            first = list(seen)
            seen.clear()
            prop()
            # a passing @given test runs max_examples examples; derandomised, the same ones every time
            assert len(first) == len(seen) == examples
            assert (first == seen) is derandomized
    finally:
        settings.load_profile(before)


def test_plugin_args_depend_on_the_entry_point(monkeypatch):
    import verify.pytest_plugin as plug

    monkeypatch.setattr(plug, "plugin_installed", lambda: False)
    assert plug.plugin_args() == ["-p", "verify.pytest_plugin"]
    monkeypatch.setattr(plug, "plugin_installed", lambda: True)
    assert plug.plugin_args() == []


OWN_PROFILE = """
from hypothesis import given, settings, strategies as st

settings.register_profile("mine", max_examples=7)
settings.load_profile("mine")
SEEN = []


@given(st.integers())
def test_runs_my_profile(x):
    SEEN.append(x)


def test_my_profile_is_untouched():
    assert settings.get_current_profile_name() == "mine"
    assert settings().max_examples == 7 and len(SEEN) == 7
"""


@pytest.mark.parametrize("ci", [None, "true"])
def test_installing_the_plugin_leaves_a_projects_own_profile_alone(isolated, monkeypatch, ci):
    if ci:
        monkeypatch.setenv("CI", ci)
    isolated.makeconftest(OWN_PROFILE.split("SEEN = []")[0])
    isolated.makepyfile(test_own="from conftest import *\n" + OWN_PROFILE.split('settings.load_profile("mine")')[1])
    r = isolated.runpytest_subprocess("-p", "verify.pytest_plugin", "-p", "no:randomly")
    r.assert_outcomes(passed=2)
    assert "no hypothesis profile loaded (opt-in)" in r.stdout.str()


def test_the_profile_option_opts_in(isolated):
    isolated.makepyfile(
        test_opt="""
from hypothesis import settings
def test_profile():
    assert settings.get_current_profile_name() == "thorough" and settings().max_examples == 2000
"""
    )
    r = isolated.runpytest_subprocess("-p", "verify.pytest_plugin", "--zeta-hypothesis-profile", "thorough")
    r.assert_outcomes(passed=1)
