"""The named steps of the command-line orchestrators, each on its own: ``zeta-verify
experiments`` (verify.cli.experiments), ``zeta-verify learner`` (verify.cli.learner) and the case
runner (verify.running.runner), and the experiments' declarations (verify.claims.experiment_specs)."""

import argparse
from dataclasses import asdict

import numpy as np
import pytest

from verify import cli
from verify.cases import Case, get_budget
from verify.claims.experiment_specs import EXPERIMENTS, FIGURES, get_experiment
from verify.claims.experiments import CLAIMS
from verify.claims.registry import claim_names
from verify.cli import experiments as ec
from verify.cli import learner as lc
from verify.running import runner
from zeta_theory.rl.agents import AGENT_NAMES


def parse(*argv, configure=ec.configure_parser):
    p = argparse.ArgumentParser()
    configure(p)
    return p.parse_args(list(argv))


def _cli_error(capsys, argv):
    rc = cli.main(argv)
    err = capsys.readouterr().err.strip()
    assert rc == 2, err
    return err.removeprefix("zeta-verify: error: ")


# ----------------------------------------------------------------------------- experiment table
def test_every_built_in_experiment_claim_belongs_to_exactly_one_spec():
    named = [c for spec in EXPERIMENTS for c in spec.claims]
    assert sorted(named) == sorted(f"exp{cid}" for _e, cid, *_ in CLAIMS)
    assert set(named) <= set(claim_names(level="experiment"))
    for e, cid, *_ in CLAIMS:
        assert f"exp{cid}" in get_experiment(e).claims


def test_specs_name_known_figures_and_config_fields():
    from zeta_theory.rl.experiments import ExperimentConfig

    fields = set(asdict(ExperimentConfig()))
    assert [s.number for s in EXPERIMENTS] == [1, 2, 3]
    for spec in EXPERIMENTS:
        assert set(spec.figures) <= {f.name for f in FIGURES}
        assert set(spec.settings) | set(spec.reads) <= fields
        assert spec.settings["experiment"] == spec.number
    assert [s.number for s in EXPERIMENTS if s.needs_change] == [3]
    assert [s.number for s in EXPERIMENTS if s.compares_published] == [1]


def test_get_experiment_refuses_an_unknown_number():
    with pytest.raises(ValueError, match=r"experiment=4 .*known are 1, 2, 3"):
        get_experiment(4)


# ----------------------------------------------------------------------------- experiments: parse
@pytest.mark.parametrize(
    "argv",
    [
        ("--runs", "0"),
        ("--steps", "-3"),
        ("--record-every", "0"),
        ("--replan-every", "0"),
        ("--prior-support", "all", "--wrong-prior", "support"),
    ],
)
def test_parse_plan_refuses_bad_input_with_the_command_line_message(argv, capsys, tmp_path):
    out = tmp_path / "never"
    with pytest.raises(ValueError) as exc:
        ec.parse_plan(parse(*argv, "--out", str(out)))
    assert _cli_error(capsys, ["experiments", *argv, "--out", str(out)]) == " ".join(str(exc.value).split())
    assert not out.exists()


def test_parse_plan_builds_each_experiment_config_from_its_spec_and_the_preset():
    plan = ec.parse_plan(parse("--experiment", "2", "--runs", "3", "--steps", "200", "--preset", "replication"))
    assert plan.exps == [2] and list(plan.cfgs) == [2]
    cfg = plan.first
    assert (cfg.experiment, cfg.n_runs, cfg.n_steps, cfg.change_at) == (2, 3, 200, 60)
    assert cfg.wrong_prior == "thresholds" and plan.record_every == cfg.record_every == 50
    assert plan.params and plan.preset == "replication"
    assert plan.command == "zeta-verify experiments"
    explicit = ec.parse_plan(parse("--preset", "replication", "--record-every", "7", "--wrong-prior", "support"))
    assert explicit.exps == [1, 2, 3] and explicit.record_every == 7 and explicit.wrong_prior == "support"


def test_plan_tasks_lists_every_agent_and_experiment_longest_first():
    plan = ec.parse_plan(parse("--experiment", "all", "--runs", "2", "--steps", "60"))
    tasks, settings = ec.plan_tasks(plan)
    keys = [k for k, _ in tasks]
    assert keys == [(e, a) for a in ec.TASK_ORDER for e in (1, 2, 3)]
    assert sorted(ec.TASK_ORDER) == sorted(AGENT_NAMES) and set(settings) == set(keys)
    for (e, a), args in tasks:
        assert args[0] == asdict(plan.cfgs[e]) and args[2] == a and args[3] == plan.seed
        assert settings[(e, a)]["agent"] == a and settings[(e, a)]["config"]["experiment"] == e


def _fake_results(exps, runs=3, records=6, n_steps=50):
    steps = np.linspace(0, n_steps, records).astype(np.int64)
    rng = np.random.default_rng(0)
    res = {}
    for e in exps:
        res[e] = {}
        for a in AGENT_NAMES:
            err = rng.random((runs, records))
            res[e][a] = {
                "steps": steps,
                "model_error": err,
                "agent_error": 2 * err,
                "v_star": np.full((runs, records), 10.0),
                "params": {},
                "seconds": 0.0,
                "cpu_seconds": 0.0,
                "n_plans": 1,
                "changed_states": [[4]] * runs if e == 3 else None,
            }
    return res


def test_decide_and_summarise_on_fake_results():
    plan = ec.parse_plan(parse("--runs", "3", "--steps", "50", "--record-every", "10"))
    results = _fake_results(plan.exps)
    verdicts = ec.decide(plan, results)
    assert set(verdicts.claims) == set(ec.METRICS) and verdicts.published is None
    assert {c["id"] for c in verdicts.claims["model_error"]} == {cid for _e, cid, *_ in CLAIMS}
    assert verdicts.exploratory  # 3 runs x 50 steps cannot decide the claims
    tables = ec.summarise(plan, results, verdicts.claims)
    assert list(tables.experiments) == [1, 2, 3]
    assert tables.experiments[3]["changed_states"] == [[4]] * 3 and tables.experiments[1]["changed_states"] is None
    n_agents, n_metrics = len(AGENT_NAMES), len(ec.METRICS)
    assert len(tables.curve_rows) == 3 * n_agents * n_metrics * 6
    assert len(tables.final_rows) == 3 * n_agents * 3
    assert len(tables.claim_rows) == sum(len(c["per_agent"]) for m in ec.METRICS for c in verdicts.claims[m])
    entry = tables.experiments[1]["agents"]["R-MAX"]
    want = results[1]["R-MAX"]["model_error"][:, -1]  # the final window (last 10 %) is the last record
    np.testing.assert_allclose(entry["final_model_error"]["per_run"], want)
    assert entry["final_agent_error"]["mean"] == pytest.approx(2 * want.mean())


# ----------------------------------------------------------------------------- learner: parse
LEARNER_SRC = """
import numpy as np

class Laplace:
    def predict(self, counts):
        c = np.asarray(counts, dtype=float)
        return (c + 1.0) / (c.sum(-1, keepdims=True) + c.shape[-1])
"""


@pytest.fixture
def learner_module(tmp_path, monkeypatch):
    import sys
    import uuid

    name = f"steplearners_{uuid.uuid4().hex[:8]}"
    (tmp_path / f"{name}.py").write_text(LEARNER_SRC)
    monkeypatch.chdir(tmp_path)
    yield name
    sys.modules.pop(name, None)
    if str(tmp_path) in sys.path:
        sys.path.remove(str(tmp_path))


@pytest.mark.parametrize(
    "extra",
    [("--seed", "-1"), ("--xfail", "=why"), ("--budget", "huge"), ("--claim", "nope")],
)
def test_parse_learner_plan_refuses_bad_input_with_the_command_line_message(extra, learner_module, capsys, tmp_path):
    argv = [f"{learner_module}:Laplace", *extra, "--out", str(tmp_path / "never")]
    with pytest.raises(ValueError) as exc:
        lc.parse_learner_plan(parse(*argv, configure=lc.configure_parser))
    assert _cli_error(capsys, ["learner", *argv]) == " ".join(str(exc.value).split())
    assert not (tmp_path / "never").exists()


def test_parse_learner_plan_gives_a_plan(learner_module):
    args = parse(f"{learner_module}:Laplace", "--claim", "api", "--xfail", "api=known", configure=lc.configure_parser)
    plan = lc.parse_learner_plan(args)
    assert plan.label == f"{learner_module}:Laplace" and type(plan.learner).__name__ == "Laplace"
    assert plan.expected == {"api": "known"} and plan.claims == ["api"] and plan.budget == get_budget("quick")
    assert not (plan.strict or plan.resume or plan.no_plots) and plan.subject is lc.LEARNER


# ----------------------------------------------------------------------------- runner: parse, plan, decide
CASES = [
    Case("a", p=(0.5, 0.3, 0.2), prior=1.0, k=2, n=(6, 20)),
    Case("c", p=(0.4, 0.6), prior=0.2, k=1, n=(10, 25), claims=("eq12",)),
]

DEFAULTS = dict(
    claims=None,
    budget="quick",
    seed=0,
    out="somewhere",
    workers=None,
    dask=None,
    resume=False,
    progress=None,
    search=True,
    plots=True,
    plot_format="png",
    dpi=None,
    overlay=None,
    command=None,
)


@pytest.mark.parametrize(
    "cases, change, match",
    [
        ([], {}, r"cases=\[\] must hold at least one case"),
        ([1], {}, "must hold verify.cases.Case objects, got int"),
        (CASES + CASES[:1], {}, "two cases are identical"),
        (CASES, {"seed": -1}, "seed=-1 must be a non-negative integer"),
        (CASES, {"out": " "}, "must not be empty"),
        (CASES, {"overlay": "prior", "plots": False}, "needs plots=True"),
        (CASES, {"claims": ["nope"]}, "nope"),
    ],
)
def test_parse_run_refuses_bad_input_like_run(cases, change, match, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    kw = {**DEFAULTS, **change}
    with pytest.raises((ValueError, TypeError), match=match):
        runner.parse_run(cases, **kw)
    with pytest.raises((ValueError, TypeError), match=match):
        runner.run(cases, **kw)
    assert list(tmp_path.iterdir()) == []


def test_plan_case_tasks_gives_one_task_per_covering_case_with_its_seed():
    plan = runner.parse_run(CASES, **{**DEFAULTS, "claims": ["lemma1", "eq12"]})
    assert plan.claims == ("lemma1", "eq12") and plan.budget == get_budget("quick")
    tasks, settings = runner.plan_case_tasks(plan)
    assert [k for k, _ in tasks] == plan.keys == [c.key() for c in CASES]
    assert [args[1] for _, args in tasks] == [("lemma1", "eq12"), ("eq12",)]
    assert [settings[k]["index"] for k in plan.keys] == [0, 1]
    seeds = [args[3] for _, args in tasks]
    assert [s.spawn_key for s in seeds] == [(0,), (1,)]
    only = runner.parse_run(CASES, **{**DEFAULTS, "claims": ["lemma1"]})
    tasks, settings = runner.plan_case_tasks(only)
    assert [k for k, _ in tasks] == [CASES[0].key()] and list(settings) == [CASES[0].key()]


def test_decide_checks_tags_each_check_with_its_case_and_applies_holm():
    def check(claim, verdict, p):
        return {"claim": claim, "verdict": verdict, "p_fail": p, "details": {}, "counterexample": None}

    docs = {
        "k1": {
            "key": "k1",
            "wall_time_s": 1.5,
            "checks": [check("lemma1", "fails", 0.04), check("eq12", "holds", 0.9)],
        },
        "k2": {"key": "k2", "wall_time_s": 2.0, "checks": [check("lemma1", "fails", 0.001)]},
    }
    out = runner.decide_checks(docs, [check("lemma4", "holds", None)], alpha=0.05)
    assert [c.get("case_key") for c in out] == ["k1", "k1", "k2", None]
    assert [c.get("case_wall_time_s") for c in out[:3]] == [1.5, 1.5, 2.0]
    # Holm over 4 checks (no p_fail counts as 1): 0.001 * 4 < 0.05 stays a failure, 0.04 * 3 does not
    assert out[2]["verdict"] == "fails" and out[0]["verdict"] == "inconclusive"
    assert out[0]["verdict_before_holm"] == "fails" and out[1]["verdict"] == "holds"
