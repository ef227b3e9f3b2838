"""verify.check_estimator: the paper's estimator passes, every saboteur is caught by the check it
breaks, a claim the estimator lacks something for is skipped with the reason; the CLI
``zeta-verify estimator`` and the pytest plugin's ``parametrize_with_estimator_checks``."""

from __future__ import annotations

import json
import sys
import uuid
from pathlib import Path

import numpy as np
import pytest

from verify import check_estimator, parametrize_with_estimator_checks
from verify.cases import Budget, Case
from verify.cli import main
from verify.estimator_checks import estimator_checks
from verify.learner_checks import LearnerCheckError, decided_summary
from verify.samplers import exact_sample, mc_sample
from zeta_theory import DirichletLearner, PaperEstimator

pytest_plugins = ["pytester"]

REPO = Path(__file__).resolve().parents[1]

RATE = Case("rate-small", p=(0.8, 0.2), k=1, n=tuple(32 * 2**i for i in range(8)), claims=("lemma1", "eq11", "eq12"))
CALIB = Case("calib-small", p=(0.8, 0.2), k=2, n=(32, 64), claims=("lemma3",))
LEMMA2 = Case("l2-small", p=(0.8, 0.2), k=1, n=tuple(32 * 2**i for i in range(8)), claims=("lemma2",))


# ----------------------------------------------------------------------------- saboteurs
class _Wrap:
    """The paper's estimator with the Dirichlet learner, changed by a subclass."""

    def __init__(self):
        self.paper = PaperEstimator(DirichletLearner(1.0))
        self.learner = self.paper.learner

    def __repr__(self) -> str:
        return type(self).__name__

    def loss(self, counts):
        return self.paper.loss(counts)


class Shifted(_Wrap):
    """zeta_hat + 0.01: <zeta_hat> does not vanish (Lemma 1)."""

    def estimate(self, head, tail):
        z, nu = self.paper.estimate(head, tail)
        return z + 0.01, nu


class BiasOverN(_Wrap):
    """zeta_hat + 1/n: a bias decaying like 1/n (Lemma 1)."""

    def estimate(self, head, tail):
        z, nu = self.paper.estimate(head, tail)
        n = np.asarray(head).sum(-1) + np.asarray(tail).sum(-1)
        return z + 1.0 / n, nu


class ShrunkNu(_Wrap):
    """nu replaced by 0.1 nu / n^2: below Var zeta_hat ~ k sigma^2 / n^2 (eq. 12). (A plain
    0.1 nu does not bite: eq. 12's 2 <nu> is loose by a factor of order n^2 / k.)"""

    def estimate(self, head, tail):
        z, nu = self.paper.estimate(head, tail)
        n = np.asarray(head).sum(-1) + np.asarray(tail).sum(-1)
        return z, 0.1 * nu / n**2


class LoudLoss(_Wrap):
    """loss = 10 CV(D): its variance is 100 times that eq. 11 bounds by <nu>."""

    def estimate(self, head, tail):
        return self.paper.estimate(head, tail)

    def loss(self, counts):
        return 10.0 * self.paper.loss(counts)


class RareJumpNoMargin(_Wrap):
    """zeta_hat + 1 on the rare datasets whose tail is all successor 1, and nu = 0: most datasets
    are far below the mean, with no margin (Lemma 3's false-known rate is large)."""

    def estimate(self, head, tail):
        z, _nu = self.paper.estimate(head, tail)
        t = np.asarray(tail, float)
        return z + (t[..., 1] == t.sum(-1)), np.zeros(z.shape)


class Uniform:
    def predict(self, counts):
        c = np.asarray(counts, float)
        return np.full(c.shape, 1.0 / c.shape[-1])


class WrongLearner(_Wrap):
    """The paper's zeta_hat, but a learner attribute that ignores the data (Lemma 2)."""

    def __init__(self):
        super().__init__()
        self.learner = Uniform()

    def estimate(self, head, tail):
        return self.paper.estimate(head, tail)


class Bare:
    """Only estimate: no learner, no loss."""

    def __init__(self):
        self.paper = PaperEstimator()

    def __repr__(self) -> str:
        return "Bare()"

    def estimate(self, head, tail):
        return self.paper.estimate(head, tail)


SABOTEURS = [
    (Shifted(), "lemma1_rate[rate-small]", RATE),
    (BiasOverN(), "lemma1_rate[rate-small]", RATE),
    (ShrunkNu(), "eq12[rate-small]", RATE),
    (LoudLoss(), "eq11[rate-small]", RATE),
    (RareJumpNoMargin(), "lemma3[calib-small]", CALIB),
    (WrongLearner(), "lemma2[l2-small]", LEMMA2),
]


def _by_name(statuses):
    return {s.check: s for s in statuses}


def test_check_estimator_passes_the_paper_estimator():
    st = check_estimator(PaperEstimator(), rng=0, on_fail=None)
    counts = {k: sum(s.status == k for s in st) for k in ("passed", "failed", "skipped", "xfail")}
    assert counts["failed"] == 0 and counts["skipped"] == 0, [s.message for s in st if not s.passed]
    names = _by_name(st)
    assert {"check_estimate_shape", "lemma1_constant[rate-binary]", "eq11[rate-three]", "lemma3[calib-three]"} <= set(
        names
    )
    # the lemma checks ran through the protocol (enumeration of the estimator's values), not the closed forms
    res = names["lemma1_rate[rate-binary]"].result
    assert res.case.estimator == PaperEstimator() and not res.case.is_dirichlet
    assert res.details["method"] == "exact"
    assert decided_summary(st)[0] == decided_summary(st)[1]


@pytest.mark.parametrize(("est", "check", "case"), SABOTEURS, ids=lambda x: repr(x) if not isinstance(x, Case) else "")
def test_every_saboteur_is_caught(est, check, case):
    st = _by_name(check_estimator(est, cases=[case], rng=0, on_fail=None))
    assert st[check].status == "failed", st[check].message
    assert "counterexample" in st[check].message and "seed=0" in st[check].message
    ce = st[check].result.counterexample
    assert ce["case"] == case.name and ce["n"]
    # the paper's estimator passes the same check on the same case
    ref = _by_name(check_estimator(PaperEstimator(), claims=[st[check].claim], cases=[case], rng=0, on_fail=None))
    assert ref[check].status == "passed", ref[check].message


def test_smallest_case_of_the_saboteur():
    """A failure names the first n of the grid where the bound is violated."""
    st = _by_name(check_estimator(LoudLoss(), claims=["eq11"], cases=[RATE], rng=0, on_fail=None))
    ce = st["eq11[rate-small]"].result.counterexample
    assert ce["n"] == 32 and ce["ratio"] > 1


def test_missing_learner_and_loss_skip_with_the_reason():
    st = _by_name(check_estimator(Bare(), cases=[RATE, LEMMA2], rng=0, on_fail=None))
    assert st["lemma2[l2-small]"].status == "skipped"
    assert (
        "the tag has_learner" in st["lemma2[l2-small]"].reason and "learner attribute" in st["lemma2[l2-small]"].reason
    )
    assert st["eq11[rate-small]"].status == "skipped" and "loss(counts)" in st["eq11[rate-small]"].reason
    assert st["check_estimator_learner"].status == "skipped"
    assert st["lemma1_constant[rate-small]"].status == "skipped"  # k*C1: not the paper's estimator object
    assert st["lemma1_rate[rate-small]"].status == "passed" and st["eq12[rate-small]"].status == "passed"
    assert st["lemma2[l2-small]"].result is None  # not computed


def test_on_fail_expected_failures_and_strict():
    with pytest.raises(LearnerCheckError, match="eq12"):
        check_estimator(ShrunkNu(), claims=["eq12"], cases=[RATE], rng=0)
    st = check_estimator(
        ShrunkNu(), claims=["eq12"], cases=[RATE], rng=0, expected_failures={"eq12": "nu too small by design"}
    )
    assert [s.status for s in st] == ["xfail"] and "nu too small by design" in st[0].message
    # a check that does not apply (Bare has no learner: Lemma 2 needs one) is not undecided
    na = check_estimator(Bare(), claims=["lemma2"], cases=[LEMMA2], rng=0, strict=True)
    assert [(s.status, s.applicable) for s in na] == [("skipped", False)]
    with pytest.raises(TypeError, match="estimate"):
        check_estimator(DirichletLearner(1.0))
    with pytest.raises(ValueError, match="on_fail"):
        check_estimator(PaperEstimator(), on_fail="explode")


# ----------------------------------------------------------------------------- contract saboteurs
class ScalarOut(Bare):
    def estimate(self, head, tail):
        z, nu = self.paper.estimate(head, tail)
        return float(np.mean(z)), float(np.mean(nu))


class BatchCoupled(Bare):
    def estimate(self, head, tail):
        z, nu = self.paper.estimate(head, tail)
        return z - np.mean(z), nu


class Noisy(Bare):
    def __init__(self):
        super().__init__()
        self.rng = np.random.default_rng()

    def estimate(self, head, tail):
        z, nu = self.paper.estimate(head, tail)
        return z + 1e-3 * self.rng.standard_normal(np.shape(z)), nu


class InPlace(Bare):
    def estimate(self, head, tail):
        out = self.paper.estimate(head, tail)
        if isinstance(head, np.ndarray):
            head += 1
        return out


class NegativeNu(Bare):
    def estimate(self, head, tail):
        z, nu = self.paper.estimate(head, tail)
        return z, nu - 1.0


@pytest.mark.parametrize(
    ("est", "check"),
    [
        (ScalarOut(), "check_estimate_shape"),
        (BatchCoupled(), "check_estimate_batch"),
        (Noisy(), "check_estimate_deterministic"),
        (InPlace(), "check_estimate_deterministic"),
        (NegativeNu(), "check_nu_nonnegative"),
    ],
    ids=lambda x: type(x).__name__ if not isinstance(x, str) else x,
)
def test_contract_saboteurs(est, check):
    st = _by_name(check_estimator(est, claims=["api"], rng=0, on_fail=None))
    assert st[check].status == "failed", st[check].message
    assert st[check].message.startswith(f"{check} FAILED: Estimator protocol")
    assert st["check_estimator_learner"].status == "skipped"


def test_contract_of_a_learner_attribute():
    class Bad(Bare):
        class learner:
            @staticmethod
            def predict(counts):
                return np.asarray(counts, float) + 1.0

    st = _by_name(check_estimator(Bad(), claims=["api"], rng=0, on_fail=None))
    assert st["check_estimator_learner"].status == "failed"


# ----------------------------------------------------------------------------- samplers
def test_exact_sample_through_the_protocol_equals_the_learner_path():
    case = Case("c", p=(0.5, 0.3, 0.2), k=2, n=(12,))
    a = exact_sample(case, 12)
    b = exact_sample(Case("c", p=(0.5, 0.3, 0.2), k=2, n=(12,), estimator=PaperEstimator()), 12)
    for x in ("zeta_hat", "nu", "cv", "l1", "w"):
        np.testing.assert_allclose(getattr(b, x), getattr(a, x), rtol=1e-12, atol=1e-15)


def test_monte_carlo_path_uses_the_paper_estimator_as_control_variate():
    budget = Budget("tiny", mc_replicates=20_000, max_enumeration=10, search_examples=1)
    case = Case("mc", p=(0.8, 0.2), k=1, n=(64,), estimator=PaperEstimator(DirichletLearner(1.0)))
    s = mc_sample(case, 64, 20_000, np.random.default_rng(0))
    assert s.method == "mc" and s.zeta_ref is not None
    np.testing.assert_array_equal(s.zeta_ref, s.zeta_hat)  # same data, same estimator
    st = _by_name(check_estimator(PaperEstimator(), claims=["eq12"], cases=[RATE], budget=budget, rng=0, on_fail=None))
    assert st["eq12[rate-small]"].status == "passed"
    assert "mc" in st["eq12[rate-small]"].message
    st = _by_name(check_estimator(ShrunkNu(), claims=["eq12"], cases=[RATE], budget=budget, rng=0, on_fail=None))
    assert st["eq12[rate-small]"].status == "failed"


def test_case_with_an_estimator():
    c = Case("c", p=(0.5, 0.5), n=(4,), estimator=PaperEstimator())
    assert c.to_dict()["estimator"] == "PaperEstimator(learner=DirichletLearner(prior=1.0))"
    assert "estimator" not in Case("c", p=(0.5, 0.5), n=(4,)).to_dict()  # other cases unchanged
    assert c.kc1_applies and not c.is_dirichlet and c.learner_is_dirichlet
    with pytest.raises(TypeError, match="estimate"):
        Case("c", p=(0.5, 0.5), n=(4,), estimator=object())
    with pytest.raises(ValueError, match="learner=None"):
        Case("c", p=(0.5, 0.5), n=(4,), estimator=PaperEstimator(), learner=DirichletLearner(1.0))


def test_estimator_checks_lists_skips_before_running():
    checks = {c.name: c for c in estimator_checks(Bare(), cases=[RATE, LEMMA2])}
    assert checks["lemma2[l2-small]"].skip and checks["eq11[rate-small]"].skip
    assert checks["eq12[rate-small]"].skip is None and checks["eq12[rate-small]"].subject == "estimator"


# ----------------------------------------------------------------------------- CLI
MODULE = """
import numpy as np
from zeta_theory import PaperEstimator

class Shrunk:
    def __init__(self):
        self.paper = PaperEstimator()
    def __repr__(self):
        return "Shrunk()"
    def estimate(self, head, tail):
        z, nu = self.paper.estimate(head, tail)
        n = np.asarray(head).sum(-1) + np.asarray(tail).sum(-1)
        return z, 0.1 * nu / n**2

paper = PaperEstimator()
"""

CASES = """
[[case]]
name = "small"
p = [0.8, 0.2]
k = 1
n = [32, 64, 128]
claims = ["eq12"]
"""


@pytest.fixture
def project(tmp_path, monkeypatch):
    name = f"myestimators_{uuid.uuid4().hex[:8]}"
    (tmp_path / f"{name}.py").write_text(MODULE)
    (tmp_path / "cases.toml").write_text(CASES)
    monkeypatch.chdir(tmp_path)
    yield tmp_path, name
    sys.modules.pop(name, None)
    if str(tmp_path) in sys.path:
        sys.path.remove(str(tmp_path))


def test_cli_outputs_and_exit_status(project, capsys):
    tmp, name = project
    assert main(["estimator", f"{name}:paper", "--cases", "cases.toml", "--no-plots"]) == 0
    out = tmp / "zeta-estimator-report"
    doc = json.loads((out / "results.json").read_text())
    assert doc["meta"]["estimator"]["target"] == f"{name}:paper"
    assert {r["status"] for r in doc["estimator_checks"]} == {"passed"}
    assert (out / "estimator_checks.csv").exists() and "## Estimator checks" in (out / "report.md").read_text()
    assert any(p.suffix == ".json" for p in (out / "estimator").rglob("*"))
    assert main(["estimator", f"{name}:Shrunk", "--cases", "cases.toml", "--no-plots", "--out", "r2"]) == 1
    assert "eq12[small] FAILED" in capsys.readouterr().out
    assert main(["estimator", f"{name}:Shrunk", "--cases", "cases.toml", "--no-plots", "--out", "r2", "--resume"]) == 1
    doc = json.loads((tmp / "r2" / "results.json").read_text())
    assert doc["meta"]["n_results_resumed"] == doc["meta"]["n_results"] == 1
    args = ["estimator", f"{name}:Shrunk", "--cases", "cases.toml", "--no-plots", "--out", "r3"]
    assert main([*args, "--xfail", "eq12=by design"]) == 0
    capsys.readouterr()
    assert main(["estimator", "zeta_theory.learners:DirichletLearner"]) == 2
    assert "no estimate(head, tail) method" in capsys.readouterr().err
    assert main(["estimator", f"{name}:nothing"]) == 2
    assert main(["estimator", "nocolon"]) == 2
    assert "estimator target" in capsys.readouterr().err


def test_cli_strict(project, capsys):
    tmp, name = project
    (tmp / "bare.toml").write_text(CASES.replace('["eq12"]', '["eq11"]'))
    (tmp / f"{name}.py").write_text(
        MODULE + "\nclass Bare:\n    def estimate(self, h, t):\n        return paper.estimate(h, t)\n"
    )
    sys.modules.pop(name, None)
    base = ["estimator", f"{name}:Bare", "--cases", "bare.toml", "--no-plots", "--claim", "eq11"]
    assert main(base) == 0
    # eq. 11 needs a loss: not applicable, which is not undecided
    assert main([*base, "--strict", "--out", "s"]) == 0
    assert "not decided count as failures" not in capsys.readouterr().out


# ----------------------------------------------------------------------------- pytest plugin
SUITE = """
import numpy as np
from verify.pytest_plugin import parametrize_with_estimator_checks
from verify.cases import Case
from zeta_theory import PaperEstimator

CASES = [Case("a", p=(0.8, 0.2), k=1, n=(32, 64, 128), claims=("eq12",))]


class Shrunk:
    def __init__(self):
        self.paper = PaperEstimator()
    def __repr__(self):
        return "Shrunk()"
    def estimate(self, head, tail):
        z, nu = self.paper.estimate(head, tail)
        n = np.asarray(head).sum(-1) + np.asarray(tail).sum(-1)
        return z, 0.1 * nu / n**2


@parametrize_with_estimator_checks([PaperEstimator(), Shrunk()], claims=["api", "eq12"], cases=CASES)
def test_estimators(estimator, check):
    check(estimator)
"""


@pytest.mark.full
def test_plugin_parametrisation(pytester, monkeypatch):
    monkeypatch.setenv("PYTHONPATH", str(REPO))
    monkeypatch.setenv("PYTEST_DISABLE_PLUGIN_AUTOLOAD", "1")
    pytester.makepyfile(test_suite=SUITE)
    r = pytester.runpytest_subprocess("-p", "verify.pytest_plugin", "-rA")
    # PaperEstimator: 7 contract + eq12 pass; Shrunk: 6 contract pass, learner and loss checks skipped, eq12 fails
    r.assert_outcomes(passed=13, failed=1, skipped=2)
    out = r.stdout.str()
    assert "test_estimators[Shrunk()-eq12[a]]" in out and "eq12[a] FAILED" in out


def test_parametrize_with_estimator_checks_ids():
    mark = parametrize_with_estimator_checks(PaperEstimator(), claims=["eq12"], cases=[RATE])
    ids = [p.id for p in mark.args[1]]
    assert ids == ["PaperEstimator(learner=DirichletLearner(prior=1.0))-eq12[rate-small]"]
    with pytest.raises(ValueError, match="at least one"):
        parametrize_with_estimator_checks([])


def test_the_docs_example_runs(tmp_path, monkeypatch):
    import re

    text = (REPO / "docs" / "estimators.md").read_text()
    first = re.findall(r"```python\n(.*?)```", text, flags=re.S)[0]
    namespace: dict = {}
    monkeypatch.chdir(tmp_path)
    exec(compile(first, "docs/estimators.md", "exec"), namespace)
    st = _by_name(namespace["statuses"])
    assert st["eq12[rate-binary]"].status == "passed" and st["check_estimate_batch"].status == "passed"


def test_exact_sample_of_an_estimator_is_the_oracle_of_its_monte_carlo_sample():
    from zeta_theory.exact import estimator_moments
    from zeta_theory.example_estimators import KFoldEstimator

    est = KFoldEstimator(3)
    case = Case("kf", p=(0.6, 0.3, 0.1), k=2, n=(14,), estimator=est)
    ex = exact_sample(case, 14)
    m = estimator_moments(case.p, 14, 2, est)
    assert ex.w.sum() == pytest.approx(1.0)
    assert np.dot(ex.w, ex.zeta_hat) == pytest.approx(m.mean_zeta_hat, rel=1e-10, abs=1e-15)
    assert np.dot(ex.w, ex.nu) == pytest.approx(m.mean_nu, rel=1e-10)
    mc = mc_sample(case, 14, 100_000, np.random.default_rng(1))
    se = mc.zeta_hat.std() / np.sqrt(mc.size)
    assert abs(mc.zeta_hat.mean() - m.mean_zeta_hat) < 5 * se
    assert abs(mc.cv.mean() - np.dot(ex.w, ex.cv)) < 5 * mc.cv.std() / np.sqrt(mc.size)


@pytest.mark.slow
def test_measured_verdicts_of_the_examples_are_those_of_the_docs():
    """docs/estimators.md's table: which checks fail or are not decided, per example (quick, seed 0)."""
    from zeta_theory.example_estimators import (
        InformationGainEstimator,
        InSampleEstimator,
        JackknifeEstimator,
        KFoldEstimator,
    )

    rate = ("rate-binary", "rate-skewed", "rate-sparse", "rate-three")
    const = {f"lemma1_constant[{c}]" for c in rate}
    eq11 = {f"eq11[{c}]" for c in rate}
    want = {
        InSampleEstimator(): (set(), const),
        KFoldEstimator(): (
            # negative mean progress where n mod K leaves a fold short (docs/estimators.md)
            {"progress_sign[rate-binary]", "progress_sign[rate-skewed]", "progress_sign[rate-three]"},
            const | {"lemma1_rate[rate-binary]", "lemma1_rate[rate-sparse]", "lemma1_rate[rate-three]"},
        ),
        # no loss(counts): eq. 11 and the loss contract are skipped
        JackknifeEstimator(): ({f"eq12[{c}]" for c in rate}, const | eq11 | {"check_estimator_loss"}),
        InformationGainEstimator(): (set(), const | eq11 | {"check_estimator_loss"}),
    }
    for est, (failed, skipped) in want.items():
        st = check_estimator(est, rng=0, on_fail=None)
        assert {s.check for s in st if s.status == "failed"} == failed, est
        assert {s.check for s in st if s.status == "skipped"} == skipped, est


# ----------------------------------------------------------------------------- progress sign, NaN, strict
class TrainingLossDifference:
    """Saboteur: the training-loss difference without leave-one-out; n^2 <zeta_hat> = -0.496 at n = 256,
    p = (0.8, 0.2), k = 1 (exact): Lemma 1's rate holds (it is judged on |<zeta_hat>|), the sign does not."""

    def __init__(self):
        self.learner = DirichletLearner(1.0)

    def __repr__(self):
        return "TrainingLossDifference()"

    def _loss(self, c):
        probs = self.learner.predict(c)
        return -(np.where(c > 0, c * np.log(probs), 0.0)).sum(-1) / c.sum(-1)

    def estimate(self, head, tail):
        h, t = np.asarray(head, float), np.asarray(tail, float)
        return self._loss(h) - self._loss(h + t), np.ones(h.shape[:-1])


def test_negative_progress_fails_check_estimator():
    case = Case("neg", p=(0.8, 0.2), k=1, n=(64, 128, 256))
    st = check_estimator(TrainingLossDifference(), claims=["lemma1", "progress_sign"], cases=[case], on_fail=None)
    by = {s.check: s for s in st}
    assert by["lemma1_rate[neg]"].status == "passed"
    sign = by["progress_sign[neg]"]
    assert sign.status == "failed" and sign.verdict == "fails"
    row = next(r for r in sign.result.details["curves"]["progress_sign"] if r["n"] == 256)
    assert row["n2_mean"] == pytest.approx(-0.496, abs=5e-4)
    with pytest.raises(LearnerCheckError, match="progress_sign"):
        check_estimator(TrainingLossDifference(), claims=["progress_sign"], cases=[case])


def test_paper_estimator_progress_is_positive():
    case = Case("pos", p=(0.8, 0.2), k=1, n=(64, 128, 256))
    st = check_estimator(PaperEstimator(), claims=["progress_sign"], cases=[case])
    assert [s.status for s in st] == ["passed"] and st[0].statistic > 0


class NaNOnSmallHeads(Bare):
    """Saboteur: NaN wherever D^-k has fewer than 2 samples."""

    learner = DirichletLearner(1.0)

    def estimate(self, head, tail):
        z, nu = self.paper.estimate(head, tail)
        return np.where(np.asarray(head).sum(-1) < 2, np.nan, z), nu


def test_nan_where_zeta_hat_is_defined_fails_the_contract_and_is_counted():
    st = {s.check: s for s in check_estimator(NaNOnSmallHeads(), claims=["api"], rng=0, on_fail=None)}
    bad = st["check_estimate_defined"]
    assert bad.status == "failed" and "NaN on" in bad.message and "D^-k of 1 samples" in bad.message
    ok = {s.check: s for s in check_estimator(PaperEstimator(), claims=["api"], rng=0)}
    assert ok["check_estimate_defined"].status == "passed" and "NaN on 0" in ok["check_estimate_defined"].message
    # a maximum-likelihood learner makes zeta_hat undefined (inf - inf): NaN is allowed and counted
    ml = {
        s.check: s for s in check_estimator(PaperEstimator(DirichletLearner(0.0)), claims=["api"], rng=0, on_fail=None)
    }
    msg = ml["check_estimate_defined"].message
    assert ml["check_estimate_defined"].status == "passed" and "allowed" in msg and "NaN on 0" not in msg


def test_strict_passes_for_a_sound_user_estimator_and_xfail_accepts_any_check():
    from zeta_theory.example_estimators import InformationGainEstimator

    small = [Case("rate-small", p=(0.8, 0.2), k=1, n=(16, 32, 64, 128))]
    st = check_estimator(InformationGainEstimator(), cases=small, rng=0, strict=True)  # no error
    assert any(not s.applicable for s in st)  # lemma1_constant, eq11: not applicable, not undecided
    # any check may be declared, also one this run does not have; a name that is no check is refused
    check_estimator(
        InformationGainEstimator(), claims=["api"], rng=0, expected_failures={"lemma1_constant": "x", "eq12[y]": "z"}
    )
    with pytest.raises(ValueError, match="matches no check"):
        check_estimator(InformationGainEstimator(), claims=["api"], rng=0, expected_failures={"lemma9": "x"})
