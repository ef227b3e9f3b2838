"""The claim registry: a claim defined here, in a user's module, runs end to end with no edit to
the package (command line, results.json, report.md, figures, check_learner)."""

import io
import json

import numpy as np
import pytest

from verify.cases import Case, builtin_cases
from verify.claims.lemmas import CheckResult
from verify.claims.registry import (
    Claim,
    all_claims,
    claim_names,
    get_claim,
    learner_capabilities,
    register_claim,
    unregister_claim,
)
from verify.cli import main
from zeta_theory import DirichletLearner
from zeta_theory.reference import PredictOnlyDirichlet


def check_toy(case, *, budget="quick", rng=None, cache=None):
    """A toy claim: the mean of the first successor's prediction on the all-ones count vector is
    at most 1 (always true for a learner on the simplex); statistic = that mean."""
    learner = case.get_learner()
    x = float(np.asarray(learner.predict(np.ones(case.S)))[0])
    verdict = "holds" if x <= 1.0 else "fails"
    return CheckResult(
        claim="toy",
        case=case,
        verdict=verdict,
        statistic=x,
        ci=(x, x),
        details={"method": "exact", "curves": {"toy": [{"n": 1, "value": x}]}},
        counterexample=None,
        p_fail=1.0,
    )


def toy_figures(by_claim):
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, by_claim["toy"]["statistic"]])
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return {"toy": buf.getvalue()}


TOY = Claim(
    name="toy",
    statement="Toy: a prediction lies on the simplex",
    statistic="first successor's predicted probability",
    check=check_toy,
    default=False,
    figures=toy_figures,
    report_note=lambda c: f" toy note {c['statistic']:.3f}",
)


@pytest.fixture
def toy():
    register_claim(TOY)
    yield TOY
    unregister_claim("toy")


def test_builtin_claims_in_report_order():
    experiments = tuple(f"exp{c}" for c in ("1a", "1b", "1c", "1d", "2a", "2b", "3a", "3b"))
    likelihood = ("lik_progress", "lik_cv_variance", "lik_zeta_variance", "lik_calibration", "lik_certificate")
    assert claim_names() == (
        "lemma1",
        "progress_sign",
        "eq11",
        "eq12",
        "lemma2",
        "lemma3",
        "lemma4",
        *likelihood,
        *experiments,
    )
    assert claim_names(level="experiment") == experiments
    assert get_claim("exp3a").statement == "Experiment 3: After the change, R-MAX and BEB cannot compensate"
    assert claim_names(level="case", default=True) == ("lemma1", "progress_sign", "eq11", "eq12", "lemma2", "lemma3")
    assert [c.name for c in all_claims() if c.searchable] == ["lemma1", "eq11", "eq12", "lemma2", "lemma3"]
    assert get_claim("lemma4").level == "run" and not get_claim("lemma4").default


def test_registering_a_claim_and_running_it_from_the_command_line(toy, tmp_path, capsys):
    assert "toy" in claim_names() and "toy" not in claim_names(default=True)
    out = tmp_path / "out"
    assert main(["lemmas", "--claim", "toy", "--out", str(out), "--no-progress", "--all-plots"]) == 0
    doc = json.loads((out / "results.json").read_text())
    assert doc["meta"]["claims"] == ["toy"]
    toys = [c for c in doc["checks"] if c["claim"] == "toy"]
    assert len(toys) == len(builtin_cases()) and all(c["verdict"] == "holds" for c in toys)
    # the uniform-3 case predicts 1/3 for every successor from the all-ones counts
    assert toys[0]["statistic"] == pytest.approx(1 / 3)
    report = (out / "report.md").read_text()
    assert "## toy" in report and "Toy: a prediction lies on the simplex." in report
    assert "Statistic: first successor's predicted probability." in report and "toy note 0.333" in report
    pngs = sorted(p.name for p in (out / "plots").glob("*-toy.png"))
    assert len(pngs) == len(builtin_cases())
    assert (out / "plots" / pngs[0]).read_bytes()[:4] == b"\x89PNG"
    assert "toy" in capsys.readouterr().out  # the verdict table has its column


def test_a_registered_claim_reaches_check_learner(toy):
    from verify.learner_checks import check_learner

    statuses = check_learner(PredictOnlyDirichlet(1.0), claims=["toy"], on_fail=None)
    assert statuses and all(s.claim == "toy" and s.status == "passed" for s in statuses)


def test_registry_rejects_bad_claims_and_duplicates(toy):
    with pytest.raises(ValueError, match="already registered"):
        register_claim(TOY)
    with pytest.raises(ValueError, match="name='Bad name'"):
        Claim(name="Bad name", statement="s", statistic="t", check=check_toy)
    with pytest.raises(ValueError, match="requires: unknown capability 'gpu'"):
        Claim(name="x", statement="s", statistic="t", check=check_toy, requires={"gpu"})
    with pytest.raises(ValueError, match="searchable=True"):
        Claim(name="x", statement="s", statistic="t", check=check_toy, searchable=True)
    with pytest.raises(TypeError, match="check="):
        Claim(name="x", statement="s", statistic="t", check=3)
    with pytest.raises(TypeError, match="Claim"):
        register_claim("toy")
    with pytest.raises(ValueError, match="claim 'nope' is unknown; known claims are lemma1"):
        get_claim("nope")


def test_unknown_claim_on_the_command_line_names_it(capsys, tmp_path):
    assert main(["lemmas", "--claim", "toy", "--out", str(tmp_path / "x")]) == 2
    assert "--claim 'toy' is unknown" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


USER_MODULE = """
from verify.claims.lemmas import CheckResult
from verify.claims.registry import Claim, register_claim


def check_k(case, *, budget="quick", rng=None, cache=None):
    return CheckResult(claim="kfold", case=case, verdict="holds", statistic=float(case.k), ci=(case.k, case.k), details={"method": "exact"})


register_claim(Claim(name="kfold", statement="k is a size", statistic="k", check=check_k, default=False))
"""


def test_import_option_loads_a_module_that_registers_claims(tmp_path, monkeypatch, capsys):
    (tmp_path / "kfold_claims.py").write_text(USER_MODULE)
    monkeypatch.chdir(tmp_path)
    try:
        rc = main(
            ["lemmas", "--import", "kfold_claims", "--claim", "kfold", "--out", "o", "--no-plots", "--no-progress"]
        )
        assert rc == 0
        checks = json.loads((tmp_path / "o" / "results.json").read_text())["checks"]
        assert [c["statistic"] for c in checks] == [c.k for c in builtin_cases()]
    finally:
        if "kfold" in claim_names():
            unregister_claim("kfold")
    assert main(["lemmas", "--import", "no_such_module_xyz", "--out", "p"]) == 2
    assert "--import 'no_such_module_xyz': cannot import it" in capsys.readouterr().err


def test_case_claims_select_and_none_covers_every_case_claim(toy):
    plain = Case("c", p=(0.5, 0.5), k=1, n=(4, 8))
    only = Case("d", p=(0.5, 0.5), k=1, n=(4, 8), claims=("eq11",))
    assert plain.covers("toy") and plain.covers("lemma1") and not plain.covers("lemma4")
    assert only.covers("eq11") and not only.covers("toy")
    assert plain.to_dict()["claims"] == list(claim_names(level="case", default=True))


def test_capabilities_by_behaviour_not_by_name():
    assert "dirichlet_closed_forms" in learner_capabilities(DirichletLearner(1.0))
    assert "dirichlet_closed_forms" in learner_capabilities(None)
    # a class of the same name is not the core learner: a subclass does not inherit the closed forms

    class DirichletLearnerLookalike(DirichletLearner):
        pass

    DirichletLearnerLookalike.__name__ = "DirichletLearner"
    caps = learner_capabilities(DirichletLearnerLookalike(1.0))
    assert "dirichlet_closed_forms" not in caps and {"predict", "has_loss", "has_learner"} <= caps


@pytest.mark.full
def test_a_registered_experiment_claim_is_scored_by_the_experiments_command(tmp_path, capsys):
    """An experiment-level claim added to the registry appears in the experiments' claims."""
    from verify.claims.experiments import evaluate_claims
    from zeta_theory.rl.experiments import ExperimentConfig, run_one
    from zeta_theory.rl.gridworld import make_gridworld

    def never_worse_than_five(results, cfg_by_exp, *, metric, confidence, bootstrap, rng):
        if 1 not in results:
            return None
        worst = max(float(np.max(r[metric][:, -1])) for r in results[1].values())
        return {
            "experiment": 1,
            "id": "mine",
            "claim": "final error below 5",
            "verdict": "reproduced" if worst < 5 else "not reproduced",
            "per_agent": [],
        }

    cfg = ExperimentConfig(experiment=1, n_runs=2, n_steps=60, agents=("R-MAX",))
    res = {1: {"R-MAX": run_one(cfg, make_gridworld(), "R-MAX", seed=0)}}
    mine = Claim(name="exp_mine", statement="s", statistic="t", check=never_worse_than_five, level="experiment")
    register_claim(mine)
    try:
        ids = [c["id"] for c in evaluate_claims(res, {1: cfg})]
    finally:
        unregister_claim("exp_mine")
    assert ids[-1] == "mine" and "mine" not in [c["id"] for c in evaluate_claims(res, {1: cfg})]
    # an experiment claim is not a claim of zeta-verify lemmas
    assert main(["lemmas", "--claim", "exp1a", "--out", str(tmp_path / "x")]) == 2
    assert "--claim 'exp1a' is unknown" in capsys.readouterr().err


def test_lemma4_sub_verdicts_are_shown_under_the_verdict_table():
    from verify.reporting.report import sub_verdict_lines, verdict_table_text

    chk = {
        "claim": "lemma4",
        "case": {"name": "random-mdps"},
        "verdict": "holds",
        "statistic": 38.2,
        "ci": [27.7, 40.1],
        "details": {"relative_to_R-MAX": {"verdict": "holds"}, "premise": {"verdict": "fails"}},
    }
    want = "lemma4 on random-mdps: holds (inherits R-MAX's growth: holds; premise known-implies-accurate: fails)"
    assert sub_verdict_lines([chk]) == [want]
    assert want in verdict_table_text([chk]).splitlines()
    # a record without them (an older result) shows the main verdict only
    assert sub_verdict_lines([dict(chk, details={})]) == []
