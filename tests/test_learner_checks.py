"""check_learner: correct learners pass, saboteurs are caught by the check that should catch them,
status records and messages are complete, expected failures, on_fail, seeds."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import zeta_theory as zt
from verify.cases import Budget, Case
from verify.learner_checks import (
    API_CHECKS,
    LearnerCheckError,
    LearnerCheckStatus,
    LearnerCheckWarning,
    check_learner,
    decided_summary,
    default_learner_cases,
    learner_checks,
    undecided_lemma_checks,
)
from zeta_theory.example_learners import AddConstantLearner, GoodTuringLearner


# ----------------------------------------------------------------------------- saboteurs
class PlainLaplace:
    """Correct: add-one, written by hand, predict only."""

    def predict(self, counts):
        c = np.asarray(counts, float)
        return (c + 1.0) / (c.sum(-1, keepdims=True) + c.shape[-1])


class InconsistentMixture:
    """Saboteur: keeps a constant 30% weight on a fixed wrong distribution (all mass on successor 0),
    so its model error tends to 0.3 * ||delta_0 - p||_1, not 0."""

    def predict(self, counts):
        c = np.asarray(counts, float)
        S = c.shape[-1]
        q = np.zeros(S)
        q[0] = 1.0
        return 0.7 * (c + 0.5) / (c.sum(-1, keepdims=True) + 0.5 * S) + 0.3 * q


class SlowPseudoCount:
    """Saboteur: pseudo-count n^0.75. Bias ~ n^-0.25, CV excess ~ n^-0.5, so <zeta_hat> ~ n^-1.5,
    slower than 1/n^2. (A pseudo-count sqrt(n) is the boundary: bias^2 ~ 1/n keeps the 1/n^2 rate
    on a full-support p; see zeta_theory.example_learners.)"""

    def predict(self, counts):
        c = np.asarray(counts, float)
        n = c.sum(-1, keepdims=True)
        a = n**0.75
        with np.errstate(invalid="ignore"):
            out = (c + a) / (n + c.shape[-1] * a)
        return np.where(n == 0, 1.0 / c.shape[-1], out)


class IgnoresData:
    """Saboteur: always uniform."""

    def predict(self, counts):
        c = np.asarray(counts, float)
        return np.full(c.shape, 1.0 / c.shape[-1])


class NoLeaveOneOut(zt.DirichletLearner):
    """Saboteur: a 'closed form' loo_losses that scores the in-sample fit (no leave-one-out)."""

    def loo_losses(self, counts):
        c = np.asarray(counts, float)
        return np.where(c > 0, -np.log(self.predict(c)), np.nan)


class Unnormalised:
    def predict(self, counts):
        c = np.asarray(counts, float)
        return (c + 1.0) / (c.sum(-1, keepdims=True) + 1.0)


class RowCoupled:
    """Saboteur: normalises over the whole batch, so a row's answer depends on the other rows."""

    def predict(self, counts):
        c = np.asarray(counts, float) + 1.0
        return c / c.sum(-1, keepdims=True) * (1 + 0.01 * (c.ndim > 1 and c.shape[0] > 1))


class Raises:
    def predict(self, counts):
        raise RuntimeError("boom")


#: a small exact case for tests of the options (the default cases are for verdicts)
SMALL = [Case("small", p=(0.8, 0.2), k=1, n=(8, 16, 32, 64, 128, 256, 512, 1024), claims=("lemma2",))]


def _by_name(statuses):
    return {s.check: s for s in statuses}


@pytest.fixture(scope="module")
def dirichlet_statuses():
    return check_learner(zt.DirichletLearner(1.0), rng=0, on_fail=None)


@pytest.fixture(scope="module")
def goodturing_statuses():
    return check_learner(GoodTuringLearner(), rng=0, on_fail=None)


# --------------------------------------------------------------------- correct learners pass
def test_dirichlet_passes_every_check_including_the_constant(dirichlet_statuses):
    st_ = _by_name(dirichlet_statuses)
    assert all(s.status == "passed" for s in dirichlet_statuses if s.check != "check_loo_losses"), [
        s.message for s in dirichlet_statuses if s.status != "passed"
    ]
    assert st_["check_loo_losses"].status == "passed"  # DirichletLearner has a closed form: checked
    consts = [s for s in dirichlet_statuses if s.check.startswith("lemma1_constant")]
    assert len(consts) == 4 and all(s.status == "passed" for s in consts)
    c = st_["lemma1_constant[rate-binary]"]
    assert math.isclose(c.bound, 1 * 0.5, rel_tol=1e-12)  # k*C1 = 1 * (2 - 1)/2
    assert abs(c.statistic - c.bound) <= 0.05 * c.bound


def test_correct_example_learner_passes_and_constant_is_skipped_with_reason(goodturing_statuses):
    assert not [s.message for s in goodturing_statuses if s.status == "failed"]
    st_ = _by_name(goodturing_statuses)
    for case in ("rate-binary", "rate-skewed", "rate-sparse", "rate-three"):
        assert st_[f"lemma1_rate[{case}]"].status == "passed"  # the rate part applies
        const = st_[f"lemma1_constant[{case}]"]
        assert const.status == "skipped" and "k*C1" in const.reason and "Dirichlet" in const.reason
    assert st_["check_loo_losses"].status == "skipped"  # no closed form of its own


def test_hand_written_laplace_passes_with_the_dirichlet_numbers(dirichlet_statuses):
    plain = _by_name(check_learner(PlainLaplace(), rng=0, on_fail=None))
    ref = _by_name(dirichlet_statuses)
    assert not [s.message for s in plain.values() if s.status == "failed"]
    for name, s in plain.items():
        if name.startswith("lemma1_rate"):
            # the same <zeta_hat> at every n; the Dirichlet learner's asymptotic range also knows its prior
            # (n >= 10 x its total pseudo-count), so compare the curves rather than the fitted exponents
            got = {r["n"]: r["mean_zeta_hat"] for r in s.result.details["curves"]["lemma1"]}
            want = {r["n"]: r["mean_zeta_hat"] for r in ref[name].result.details["curves"]["lemma1"]}
            common = sorted(set(got) & set(want))
            assert len(common) >= 4, name
            assert np.allclose([got[n] for n in common], [want[n] for n in common], rtol=1e-6, atol=1e-12), name
        elif name.startswith(("eq11", "eq12", "lemma2", "lemma3")):
            # generic leave-one-out from predict == the Dirichlet closed form (exact data)
            assert s.statistic == pytest.approx(ref[name].statistic, rel=1e-6, abs=1e-9), name


# ---------------------------------------------------------------------- saboteurs are caught
def _failed(learner, **kw):
    with pytest.raises(LearnerCheckError) as info:
        check_learner(learner, rng=0, **kw)
    failed = {s.check for s in info.value.statuses if s.status == "failed"}
    assert failed, "a LearnerCheckError must list failures"
    for name in failed:
        assert name in str(info.value)
    return failed, info.value


def test_inconsistent_learner_is_caught_by_lemma2():
    failed, _ = _failed(InconsistentMixture(), claims=["lemma1", "lemma2"])
    # lemma 2 fails on every default case; its <zeta_hat> is still O(1/n^2), so no lemma1_rate fails
    assert failed == {"lemma2[rate-binary]", "lemma2[rate-skewed]", "lemma2[rate-sparse]", "lemma2[rate-three]"}


def test_slow_decay_learner_is_caught_by_lemma1_rate():
    failed, exc = _failed(SlowPseudoCount(), claims=["lemma1", "lemma2"])
    # lemma1_rate fails on every default case (lemma 2 does not: its error still vanishes)
    assert failed == {
        "lemma1_rate[rate-binary]",
        "lemma1_rate[rate-skewed]",
        "lemma1_rate[rate-sparse]",
        "lemma1_rate[rate-three]",
    }
    s = _by_name(exc.statuses)["lemma1_rate[rate-binary]"]
    assert -1.75 < s.statistic < -1.1 and s.bound == -1.75


def test_data_ignoring_learner_is_caught_by_lemma2():
    failed, _exc = _failed(IgnoresData(), claims=["lemma2"])
    assert failed == {"lemma2[rate-binary]", "lemma2[rate-skewed]", "lemma2[rate-sparse]", "lemma2[rate-three]"}


def test_no_leave_one_out_closed_form_is_caught_by_the_contract():
    failed, exc = _failed(NoLeaveOneOut(1.0), claims=["api"])
    assert failed == {"check_loo_losses"}
    assert "not leave-one-out" in _by_name(exc.statuses)["check_loo_losses"].message


@pytest.mark.parametrize(
    "learner, checks",
    [
        (Unnormalised(), {"check_predict_simplex"}),
        # its rows sum to 1.01 in a batch: off the simplex there too
        (RowCoupled(), {"check_predict_batch", "check_predict_simplex"}),
    ],
)
def test_contract_violations_are_caught(learner, checks):
    failed, _ = _failed(learner, claims=["api"])
    assert failed == checks


def test_a_learner_that_raises_fails_every_check_without_raising_itself():
    st_ = _by_name(check_learner(Raises(), rng=0, on_fail=None, claims=["api", "eq11"]))
    # every check that calls predict fails with the error; check_loo_losses has no closed form to call
    assert {k: s.status for k, s in st_.items()} == {
        "check_predict_shape": "failed",
        "check_predict_simplex": "failed",
        "check_predict_batch": "failed",
        "check_predict_deterministic": "failed",
        "check_loo_losses": "skipped",
        "eq11[rate-binary]": "failed",
        "eq11[rate-skewed]": "failed",
        "eq11[rate-sparse]": "failed",
        "eq11[rate-three]": "failed",
    }
    assert all("RuntimeError: boom" in s.reason for k, s in st_.items() if s.status == "failed")


# ----------------------------------------------------------------------- records and options
def test_messages_name_claim_statistic_bound_n_and_seed(dirichlet_statuses):
    for s in dirichlet_statuses:
        assert isinstance(s, LearnerCheckStatus)
        assert s.seed == 0 and "seed=0" in s.message and s.check in s.message
        if s.claim != "api":
            assert "n=" in s.message and "bound" in s.message and s.n
            # the record is that of the harness's result for the case named in the check
            assert s.check.endswith(f"[{s.case}]") and s.result.case.name == s.case
            assert s.result.claim == s.claim and s.verdict == "holds" and s.status == "passed"
            assert set(s.n) <= set(s.result.case.n)
            if not s.check.startswith("lemma1_constant"):
                assert s.verdict == s.result.verdict and s.statistic == s.result.statistic
                assert s.ci == s.result.ci
    s = _by_name(dirichlet_statuses)["lemma2[rate-three]"]
    assert "Lemma 2" in s.message and "exponent" in s.message
    assert s.to_dict()["check"] == "lemma2[rate-three]" and "result" not in s.to_dict()


def test_check_names_and_order():
    names = [c.name for c in learner_checks(zt.DirichletLearner(1.0))]
    assert names[: len(API_CHECKS)] == list(API_CHECKS)
    assert len(names) == len(set(names))
    assert "lemma1_rate[rate-binary]" in names and "lemma3[calib-three]" in names
    assert [c.name for c in learner_checks(claims=["api"])] == list(API_CHECKS)


def test_expected_failures_become_xfail_and_unknown_keys_are_rejected():
    st_ = check_learner(
        IgnoresData(),
        rng=0,
        claims=["lemma2"],
        on_fail="raise",
        cases=SMALL,
        expected_failures={"lemma2": "this learner ignores its data on purpose"},
    )
    assert {s.status for s in st_} == {"xfail"}
    assert all("ignores its data on purpose" in s.message for s in st_)
    st2 = check_learner(
        PlainLaplace(),
        rng=0,
        claims=["lemma2"],
        on_fail="raise",
        cases=SMALL,
        expected_failures={"lemma2[small]": "just testing"},
    )
    assert _by_name(st2)["lemma2[small]"].status == "passed"
    assert "expected failure" in _by_name(st2)["lemma2[small]"].message
    with pytest.raises(ValueError, match="matches no check"):
        check_learner(PlainLaplace(), claims=["api"], expected_failures={"lemma9": "typo"})


def test_on_fail_warn_and_none():
    with pytest.warns(LearnerCheckWarning, match="lemma2"):
        st_ = check_learner(IgnoresData(), rng=0, claims=["lemma2"], on_fail="warn", cases=SMALL)
    assert {s.status for s in st_} == {"failed"}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_learner(IgnoresData(), rng=0, claims=["lemma2"], on_fail=None, cases=SMALL)
    with pytest.raises(ValueError, match="on_fail"):
        check_learner(PlainLaplace(), on_fail="ignore")
    with pytest.raises(TypeError, match="predict"):
        check_learner(object())
    with pytest.raises(ValueError, match="unknown claim"):
        check_learner(PlainLaplace(), claims=["lemma7"])


def test_a_check_is_callable_alone():
    chk = next(c for c in learner_checks(claims=["lemma2"], cases=SMALL) if c.name == "lemma2[small]")
    assert chk(PlainLaplace(), rng=3).status == "passed"
    assert chk(IgnoresData(), rng=3).status == "failed"


MC_BUDGET = Budget("mc-small", mc_replicates=3000, max_enumeration=0, search_examples=0)


def test_monte_carlo_runs_are_reproducible_from_the_reported_seed():
    cases = [Case("mc", p=(0.6, 0.3, 0.1), k=1, n=(10, 20, 40), claims=("eq11", "lemma3"))]
    a = check_learner(PlainLaplace(), cases=cases, budget=MC_BUDGET, rng=None, on_fail=None)
    seed = a[0].seed
    assert all(s.seed == seed for s in a)
    b = check_learner(PlainLaplace(), cases=cases, budget=MC_BUDGET, rng=seed, on_fail=None)
    assert [(s.check, s.status, s.statistic) for s in a] == [(s.check, s.status, s.statistic) for s in b]
    assert [(s.check, s.result.details["method"]) for s in a if s.claim != "api"] == [
        ("eq11[mc]", "mc"),
        ("lemma3[mc]", "mc"),
    ]
    c = check_learner(PlainLaplace(), cases=cases, budget=MC_BUDGET, rng=seed + 1, on_fail=None)
    assert [s.statistic for s in c if s.claim != "api"] != [s.statistic for s in a if s.claim != "api"]


def test_user_cases_replace_the_learner_and_toml_paths_work(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[[case]]\nname = "mine"\np = [0.9, 0.1]\nk = 1\nn = [8, 16, 32, 64, 128]\nclaims = ["eq11"]\n')
    st_ = check_learner(PlainLaplace(), cases=str(f), claims=["eq11"], rng=0, on_fail=None)
    assert [s.check for s in st_] == ["eq11[mine]"] and st_[0].status == "passed"


def test_default_cases_are_exact_at_every_budget():
    from verify.cases import BUDGETS
    from verify.samplers import support_enumeration_size

    for b in BUDGETS.values():
        for c in default_learner_cases(b):
            assert max(support_enumeration_size(c.p, n, c.k) for n in c.n) <= b.max_enumeration, (b.name, c.name)


@settings(max_examples=4, deadline=None)
@given(st.floats(0.05, 5.0))
def test_add_constant_rule_equals_dirichlet_on_the_contract_and_eq11(a):
    # identity: a constant rule is the Dirichlet learner, so the same checks give the same numbers
    cases = [Case("small", p=(0.7, 0.3), k=1, n=(4, 8, 16), claims=("eq11", "eq12"))]
    x = check_learner(AddConstantLearner(a), cases=cases, claims=["eq11", "eq12"], rng=0, on_fail=None)
    y = check_learner(zt.DirichletLearner(a), cases=cases, claims=["eq11", "eq12"], rng=0, on_fail=None)
    for s, t in zip(x, y):
        assert s.check == t.check and s.status == t.status
        assert s.statistic == pytest.approx(t.statistic, rel=1e-7, abs=1e-12)


class OnlyFourSuccessors:
    """Correct add-one learner that only accepts S = 4 (like a fixed-length vector prior)."""

    def predict(self, counts):
        c = np.asarray(counts, float)
        if c.shape[-1] != 4:
            raise ValueError("this learner is built for 4 successors")
        return (c + np.array([1.0, 1.0, 2.0, 2.0])) / (c.sum(-1, keepdims=True) + 6.0)


def test_vector_prior_dirichlet_gets_the_cases_of_its_size_and_passes():
    learner = zt.DirichletLearner(np.array([1.0, 2.0, 3.0]))
    names = [c.name for c in learner_checks(learner)]
    assert "lemma1_rate[rate-sparse]" in names and not any("binary" in n for n in names)
    st_ = check_learner(learner, rng=0, claims=["api", "lemma1"])  # raises on any failure
    assert {s.status for s in st_} == {"passed"}


def test_a_learner_of_one_other_size_gets_padded_cases():
    from verify.learner_checks import supported_sizes

    L = OnlyFourSuccessors()
    assert supported_sizes(L) == (4,)
    checks = learner_checks(L, claims=["lemma2"])
    assert [c.name for c in checks] == ["lemma2[rate-sparse-S4]", "lemma2[rate-three-S4]"]
    assert checks[0].case.p == (0.7, 0.3, 0.0, 0.0)
    st_ = check_learner(L, rng=0, claims=["api", "lemma2"])
    assert not [s for s in st_ if s.status == "failed"]


def test_lemma1_constant_extends_the_grid_for_a_large_prior():
    case = Case("three", p=(0.5, 0.3, 0.2), k=1, n=(5, 10, 20, 40, 80, 160, 320), claims=("lemma1",))
    st_ = {
        s.check: s
        for s in check_learner(zt.DirichletLearner(50.0), rng=0, cases=[case], claims=["lemma1"], on_fail=None)
    }
    s = st_["lemma1_constant[three]"]
    assert s.status == "passed" and "extended" in s.message and s.n[0] > 320


def test_package_exports_are_lazy_and_complete():
    import subprocess
    import sys

    import verify

    assert verify.check_learner is check_learner
    assert set(verify.__all__) <= set(dir(verify))
    for name in verify.__all__:
        getattr(verify, name)
    with pytest.raises(AttributeError):
        verify.no_such_name
    code = "import sys, verify; print('statsmodels' in sys.modules, 'scipy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def test_a_constant_cv_is_zero_over_zero_not_a_ratio_of_rounding_errors():
    # IgnoresData has CV = log S for every dataset: Var CV = 0 = <nu> exactly, so eq. 11/12 hold
    # (0/0 = 0); only rounding noise could make them "fail". Lemma 2 is what catches this learner.
    st_ = check_learner(IgnoresData(), rng=0, on_fail=None, claims=["eq11", "eq12"])
    assert {s.status for s in st_} == {"passed"} and all(s.statistic == 0.0 for s in st_)


def test_large_dirichlet_prior_is_judged_on_a_grid_that_reaches_its_asymptotic_regime():
    names = {c.name: c for c in learner_checks(zt.DirichletLearner(200.0), claims=["lemma2", "eq11"])}
    assert names["lemma2[rate-three]"].case.n[-1] >= 20 * 600  # A = 3 * 200
    assert names["eq11[rate-three]"].case.n[-1] == 320  # pair enumeration keeps the case's grid


class Float32Laplace:
    def predict(self, counts):
        c = np.asarray(counts, np.float32)
        return ((c + 1) / (c.sum(-1, keepdims=True) + c.shape[-1])).astype(np.float32)


def test_float32_learner_keeps_the_contract_at_its_precision():
    st_ = _by_name(check_learner(Float32Laplace(), claims=["api"], rng=0))
    assert st_["check_predict_simplex"].status == "passed" and st_["check_predict_simplex"].bound > 1e-8


def test_a_single_case_is_accepted():
    st_ = check_learner(PlainLaplace(), cases=SMALL[0], claims=["lemma2"], rng=0)
    assert [s.check for s in st_] == ["lemma2[small]"]


@pytest.mark.full
def test_lemma1_constant_tests_the_shipped_closed_form(monkeypatch):
    """A C1 that drops the off-support pseudo-counts must fail the constant part (the grid
    extension used to recompute its own, correct, C1)."""
    import zeta_theory as zt
    from verify import check_learner
    from zeta_theory import asymptotics

    def wrong_c1(p, prior):
        return 0.5 * (np.count_nonzero(np.asarray(p) > 0) - 1)

    monkeypatch.setattr(asymptotics, "c1", wrong_c1)
    res = {r.check: r.status for r in check_learner(zt.DirichletLearner(0.5), claims=["lemma1"], rng=0, on_fail=None)}
    assert res["lemma1_constant[rate-sparse]"] == "failed"
    monkeypatch.undo()
    res = {r.check: r.status for r in check_learner(zt.DirichletLearner(0.5), claims=["lemma1"], rng=0, on_fail=None)}
    assert res["lemma1_constant[rate-sparse]"] == "passed"


def test_decay_like_n_to_the_minus_1_9_does_not_pass_lemma1():
    """Pseudo-count n^0.1 off the support: <zeta_hat> ~ n^-1.9 with flat local exponents. The plain
    fit's tolerance (-2 + 0.25) would accept it; the exponent extrapolated with a 1/n term withholds
    "holds"."""
    res = {
        r.check: r
        for r in check_learner(AddConstantLearner(("power", 1.0, 0.1)), claims=["lemma1"], rng=0, on_fail=None)
    }
    r = res["lemma1_rate[rate-sparse]"]
    assert r.status == "skipped" and r.verdict == "inconclusive" and "extrapolated" in r.message
    assert r.result.details["extrapolated_exponent_ci"][0] > -1.95


class SlightlyStubborn:
    """Saboteur: 1 % of its mass on the uniform distribution whatever the data. Its error levels off
    near 0.006, below what the grid's decay exponent alone can see. Caught where the error has
    flattened by the end of the grid (rate-binary: last local exponent -0.16); on rate-sparse (-0.21)
    it still passes, like a consistent learner of rate n^-1/4 (-0.20) it cannot be told from."""

    def predict(self, counts):
        c = np.asarray(counts, float)
        S = c.shape[-1]
        return 0.99 * (c + 0.5) / (c.sum(-1, keepdims=True) + 0.5 * S) + 0.01 / S


def test_an_error_floor_withholds_lemma2():
    res = {r.check: r for r in check_learner(SlightlyStubborn(), claims=["lemma2"], rng=0, on_fail=None)}
    name = "lemma2[rate-binary]"
    assert res[name].status == "skipped" and res[name].verdict == "inconclusive" and "levels off" in res[name].message
    assert res[name].result.details["error_floor_ci"][0] > 0
    # consistent learners keep their verdicts, a large prior (n^-3/2 terms of order A^2) included
    for prior in (0.5, 20.0):
        ok = {
            r.check: r.status for r in check_learner(zt.DirichletLearner(prior), claims=["lemma2"], rng=0, on_fail=None)
        }
        assert set(ok.values()) == {"passed"}, (prior, ok)


@pytest.mark.full
def test_levelling_constant_fails_only_inside_the_asymptotic_regime():
    """A successor of probability 1e-9 looks off the support for every n the extension reaches:
    n^2 <zeta_hat> levels off at the off-support value, which is not a failure of k C1."""
    case = Case("tiny", p=(0.5, 0.5 - 1e-9, 1e-9), prior=1.0, k=2, n=(32, 64, 128, 256, 512))
    res = {
        r.check: r.status
        for r in check_learner(zt.DirichletLearner(1.0), cases=[case], claims=["lemma1"], rng=0, on_fail=None)
    }
    assert res["lemma1_constant[tiny]"] == "skipped"


class MaxLikelihood:
    """Maximum likelihood: infinite leave-one-out losses, so most lemma checks are skipped."""

    def predict(self, counts):
        c = np.asarray(counts, float)
        tot = c.sum(-1, keepdims=True)
        return np.where(tot > 0, c / np.where(tot > 0, tot, 1.0), 1.0 / c.shape[-1])


def test_strict_counts_undecided_lemma_checks_as_failures():
    kwargs = {"claims": ["api", "eq12", "lemma2"], "budget": "quick", "rng": 0}
    statuses = check_learner(MaxLikelihood(), on_fail="raise", **kwargs)  # nothing failed: no error
    undecided = undecided_lemma_checks(statuses)
    assert len(undecided) == 8 and all(s.claim != "api" and s.status == "skipped" for s in undecided)
    decided, total, line = decided_summary(statuses, "ml")
    assert (decided, total) == (0, 8)
    assert line.startswith("ml: 0 of 8 lemma checks decided; 8 skipped (4: ratio undefined; 4: the means")
    with pytest.raises(LearnerCheckError) as err:
        check_learner(MaxLikelihood(), on_fail="raise", strict=True, **kwargs)
    text = str(err.value)
    assert "0 of " in text and "strict: 8 lemma checks not decided count as failures" in text
    assert text.count("\n  - ") == 8 and "eq12[rate-binary] skipped" in text
    # the records are those of a run without strict
    assert [s.status for s in err.value.statuses] == [s.status for s in statuses]
    # every lemma check decided: strict changes nothing
    ok = check_learner(PlainLaplace(), claims=["lemma2"], cases=SMALL, budget="quick", rng=0, strict=True)
    assert decided_summary(ok)[:2] == (1, 1)
