"""The lemma4 check (verify.claims.lemma4): verdict rules on synthetic sweeps (both outcomes), the fit,
a real failing configuration, workers 1 vs 2, the runner/CLI integration with resume, bad input."""

import json

import numpy as np
import pytest

from verify.claims import lemma4
from verify.claims.lemma4 import PACBudget, PACCase
from verify.claims.registry import claim_names, get_claim

TINY = PACBudget(
    "tiny",
    sizes_S=(4, 6, 8),
    sizes_A=(2, 3),
    instances=1,
    runs=2,
    horizon_per_pair=20,
    min_horizon=300,
    phase_m=(0.3, 3.0),
    phase_alpha=(1.0,),
    phase_S=5,
    phase_A=2,
    phase_runs=2,
    phase_horizon=300,
)


def _strip_times(x):
    if isinstance(x, dict):
        return {k: _strip_times(v) for k, v in x.items() if "seconds" not in k and "wall_time" not in k}
    if isinstance(x, list):
        return [_strip_times(v) for v in x]
    return x


def _fake_sweep(kind: str, *, runs=8, sizes=((5, 2), (10, 2), (20, 2), (5, 4), (10, 4), (20, 4)), b_S=2.0):
    """Task results with count curves that level off ("flat") or keep growing ("linear")."""
    out = []
    steps = np.arange(1, 101) * 10
    rng = np.random.default_rng(0)
    for agent in ("zeta-R-MAX", "R-MAX"):
        for S, A in sizes:
            total = 2.0 * S**b_S * A
            curves = []
            for _ in range(runs):
                level = total * rng.uniform(0.8, 1.2)
                if kind == "linear" and agent == "zeta-R-MAX" and S == 20 and A == 4:
                    c = np.round(level * steps / steps[-1])
                else:
                    c = np.round(np.minimum(1.0, 2 * steps / steps[-1]) * level)
                curves.append(c.astype(int).tolist())
            from zeta_theory.rl.pac import late_increase

            li = late_increase(np.array(curves), steps)
            out.append(
                {
                    "agent": agent,
                    "n_states": S,
                    "n_actions": A,
                    "instance": 0,
                    "horizon": 1000,
                    "n_runs": runs,
                    "sample_complexity": [c[-1] for c in curves],
                    "late_increase": li.tolist(),
                    "levelled_off": (li <= 0.05).tolist(),
                    "steps": steps.tolist(),
                    "curve": curves,
                    "known_events": [
                        {"run": 0, "step": 1, "s": 0, "a": 0, "n": 12, "l1_error": e} for e in (0.1, 0.2, 0.3, 0.6)
                    ],
                    "known_share": [1.0] * runs,
                    "mdp_meta": {},
                    "seconds": 0.0,
                }
            )
    return out


def test_verdict_holds_on_levelled_quadratic_growth():
    res = lemma4.analyse(PACCase(), TINY, _fake_sweep("flat"), [])
    assert res.verdict == "holds", res.details["reason"]
    assert res.statistic == pytest.approx(2.0, abs=0.15)
    assert res.ci[0] < 2.0 < res.ci[1]
    assert res.details["fit"]["b_A"] == pytest.approx(1.0, abs=0.2)
    acc = res.details["known_implies_accurate"]["zeta-R-MAX"]
    assert acc["events"] == 6 * 4 and acc["share"] == pytest.approx(0.25)


def test_verdict_fails_when_a_configuration_keeps_growing():
    res = lemma4.analyse(PACCase(), TINY, _fake_sweep("linear"), [])
    assert res.verdict == "fails"
    assert res.counterexample["n_states"] == 20 and res.counterexample["n_actions"] == 4
    assert "did not level off" in res.details["reason"]
    assert res.details["R-MAX"]["verdict"] == "holds"  # only zeta-R-MAX's curves were made to grow
    assert res.p_fail < 0.01


def test_verdict_fails_on_a_high_exponent_and_is_inconclusive_in_between():
    assert lemma4.analyse(PACCase(), TINY, _fake_sweep("flat", b_S=4.5), []).verdict == "fails"
    assert lemma4.analyse(PACCase(max_degree_S=2.0), TINY, _fake_sweep("flat"), []).verdict == "inconclusive"


def test_real_sweep_fails_when_m_is_below_every_floor():
    """zeta-R-MAX with m far below the floors: pairs stay unknown, the agent explores for ever and
    the count does not level off on the configurations where exploring costs anything."""
    case = PACCase(
        agent_params={"zeta-R-MAX": {"m": 0.02, "alpha": 3.0, "k": 5, "learner_prior": 0.01}, "R-MAX": {"m": 5}}
    )
    b = PACBudget(
        "t",
        sizes_S=(6, 8),
        sizes_A=(3,),
        instances=1,
        runs=4,
        horizon_per_pair=40,
        min_horizon=600,
        phase_m=(),
        phase_alpha=(),
    )
    res = lemma4.check_lemma4(case, budget=b, rng=1)
    cfg = [c for c in res.details["curves"]["lemma4_configs"] if c["agent"] == "zeta-R-MAX"]
    assert res.verdict == "fails", (res.details["reason"], cfg)
    assert res.counterexample["agent_params"]["m"] == 0.02
    assert res.counterexample["seed"] == 1 and res.counterexample["n_actions"] == 3


def test_check_runs_alone_and_workers_give_identical_results():
    from verify.running.execution import executor

    a = lemma4.check_lemma4(budget=TINY, rng=3)
    configs = a.details["curves"]["lemma4_configs"]
    assert {c["agent"] for c in configs} == {"zeta-R-MAX", "R-MAX"} and len(configs) == 2 * 6
    assert get_claim("lemma4").level == "run" and "lemma4" not in claim_names(level="case")
    assert len(a.details["curves"]["lemma4_phase"]) == 2
    # seed 3: both runs of zeta-R-MAX at S=8, A=3 keep growing, more than delta = 0.1 of the runs;
    # but "rate <= delta" has p = 0.1^2 = 0.01, 0.06 after Holm over the 6 configurations, not below
    # the level 0.01: unclear, so the verdict is inconclusive (not fails); the others levelled off
    (worst,) = [c for c in configs if c["agent"] == "zeta-R-MAX" and c["status"] != "levelled"]
    assert (worst["n_states"], worst["n_actions"], worst["runs"], worst["not_levelled"]) == (8, 3, 2, 2)
    assert worst["p_not_levelled"] == pytest.approx(0.01) and worst["p_not_levelled_holm"] == pytest.approx(0.06)
    assert worst["status"] == "unclear" and a.p_fail == pytest.approx(0.06)
    assert a.verdict == "inconclusive" and a.counterexample is None
    assert a.details["reason"] == "level-off unclear for S=8,A=3"
    assert a.statistic == pytest.approx(4.184905047354114, rel=1e-6) and a.ci[0] < a.statistic < a.ci[1]
    # through the registry of run-level checks, on 2 workers: the same result
    with executor(2) as ex:
        b = get_claim("lemma4").check(budget=TINY, rng=3, executor=ex)
    da, db = _strip_times(a.to_dict()), _strip_times(b.to_dict())
    assert json.dumps(da, sort_keys=True, default=str) == json.dumps(db, sort_keys=True, default=str)
    c = get_claim("lemma4").check(budget=TINY, rng=4)
    assert _strip_times(c.to_dict()) != da


def test_runner_and_cli_integration_with_resume(tmp_path, monkeypatch):
    from verify.cases import builtin_cases
    from verify.cli import main
    from verify.running.runner import run

    monkeypatch.setitem(lemma4.PAC_BUDGETS, "quick", TINY)
    out = tmp_path / "r"
    s = run(builtin_cases()[:1], claims=["lemma4"], budget="quick", out=out, search=False, plots=True)
    doc = json.loads((out / "results.json").read_text())
    (chk,) = [c for c in doc["checks"] if c["claim"] == "lemma4"]
    # the runner's root seed 0 reaches the check: its numbers are those of check_lemma4(rng=0)
    assert chk["details"]["seed"] == 0
    assert chk["verdict"] == "inconclusive"
    assert chk["details"]["reason"] == "level-off unclear for S=6,A=3, S=8,A=2, S=8,A=3"
    assert chk["statistic"] == pytest.approx(0.9451414996960592, rel=1e-6)
    assert chk["ci"] == pytest.approx(chk["details"]["fit"]["ci_S"]) and chk["ci"][0] < chk["statistic"] < chk["ci"][1]
    assert "fit" in chk["details"] and "phase" in chk["details"] and "known_implies_accurate" in chk["details"]
    import csv

    rows = list(csv.DictReader((out / "curves" / "lemma4_configs.csv").open()))
    assert len(rows) == 2 * 6 and {r["status"] for r in rows if r["agent"] == "zeta-R-MAX"} == {"levelled", "unclear"}
    pngs = sorted(p.name for p in (out / "plots").glob("*.png"))
    assert any("sample-complexity" in p for p in pngs) and any("phase" in p for p in pngs)
    md = (out / "report.md").read_text()
    assert "## lemma4" in md
    import re

    (row,) = [ln for ln in md.splitlines() if ln.startswith("| random-mdps |") and "simulation" in ln]
    assert len(re.split(r"(?<!\\)\|", row)) == 8  # 6 cells: no unescaped pipe inside the note
    assert s.checks[0]["claim"] == "lemma4"

    def boom(*a, **k):
        raise AssertionError("resume must not rerun finished lemma4 tasks")

    monkeypatch.setattr(lemma4, "run_task", boom)
    s2 = run(builtin_cases()[:1], claims=["lemma4"], budget="quick", out=out, search=False, plots=False, resume=True)
    assert _strip_times(s2.checks[0]) == _strip_times(s.checks[0])
    monkeypatch.undo()
    assert main(["lemmas", "--claim", "nonsense", "--out", str(tmp_path / "x")]) == 2


def test_lemma4_runs_only_when_asked_for_by_name(tmp_path, monkeypatch):
    import dataclasses

    from verify.cases import Case
    from verify.claims import registry
    from verify.claims.lemmas import run_checks
    from verify.running.runner import run

    class Asked(Exception):
        pass

    def asked(*args, **kwargs):
        raise Asked

    # the registry's entry is what the runner calls (restored by monkeypatch after the test)
    monkeypatch.setitem(registry._REGISTRY, "lemma4", dataclasses.replace(get_claim("lemma4"), run_in_runner=asked))
    case = Case("small", p=(0.6, 0.4), prior=1.0, k=1, n=(4, 8, 16))
    s = run([case], budget="quick", out=tmp_path / "default", search=False, plots=False, progress=False)
    per_case = ["lemma1", "eq11", "eq12", "lemma2", "lemma3"]
    assert [c["claim"] for c in s.checks] == per_case
    assert json.loads((tmp_path / "default" / "results.json").read_text())["meta"]["claims"] == per_case
    with pytest.raises(Asked):  # named: it runs
        run([case], claims=["eq11", "lemma4"], budget="quick", out=tmp_path / "named", search=False, plots=False)
    # it is not a claim about one case's successor distribution: a case cannot ask for it
    with pytest.raises(ValueError, match="unknown claim 'lemma4'"):
        Case("c", p=(0.5, 0.5), k=1, n=(3,), claims=("lemma4",))
    assert [r.claim for r in run_checks(case, claims=("lemma4", "eq11"), budget="quick", rng=0)] == ["eq11"]


@pytest.mark.parametrize(
    "call, exc, name",
    [
        (lambda: PACCase(delta=2.0), ValueError, "delta"),
        (lambda: PACCase(gamma=1.0), ValueError, "gamma"),
        (lambda: PACCase(agent_params={"BEB": {}}), ValueError, "agent_params"),
        (lambda: lemma4.get_pac_budget("huge"), ValueError, "budget"),
        (lambda: lemma4.run_task("other", {}), ValueError, "kind"),
        (lambda: lemma4.check_lemma4("p", budget=TINY), TypeError, "case"),
        (lambda: lemma4.check_lemma4(budget=TINY, rng=-1), ValueError, "rng"),
    ],
)
def test_bad_input(call, exc, name):
    with pytest.raises(exc, match=name):
        call()


@pytest.mark.slow
def test_quick_budget_end_to_end():
    # the README's quick-budget numbers for seed 0
    res = lemma4.check_lemma4(budget="quick", rng=0)
    assert res.verdict == "holds", res.details["reason"]
    assert res.statistic == pytest.approx(2.10, abs=0.005)
    assert res.ci == pytest.approx((1.21, 2.99), abs=0.005)
    assert res.details["fit"]["b_A"] == pytest.approx(1.79, abs=0.005)
    assert res.details["R-MAX"]["verdict"] == "holds"
    assert res.details["R-MAX"]["fit"]["b_S"] == pytest.approx(1.79, abs=0.005)
    assert res.details["known_implies_accurate"]["zeta-R-MAX"]["share"] == pytest.approx(0.147, abs=0.0005)


def test_dask_executor_gives_the_serial_result():
    pytest.importorskip("dask.distributed")
    from verify.running.execution import executor

    small = PACBudget(
        "d",
        sizes_S=(4, 6),
        sizes_A=(2,),
        instances=1,
        runs=2,
        horizon_per_pair=20,
        min_horizon=200,
        phase_m=(1.0,),
        phase_alpha=(1.0,),
        phase_S=4,
        phase_A=2,
        phase_runs=2,
        phase_horizon=200,
    )
    serial = lemma4.check_lemma4(budget=small, rng=9)
    with executor(2, "local") as ex:
        dist = lemma4.check_lemma4(budget=small, rng=9, executor=ex)
    assert json.dumps(_strip_times(serial.to_dict()), sort_keys=True, default=str) == json.dumps(
        _strip_times(dist.to_dict()), sort_keys=True, default=str
    )


def test_standard_error_is_over_mdp_instances():
    """Runs on one MDP share it: with several instances the unit is the instance (but never below the
    runs' own standard error); with one instance, the runs."""
    from verify.claims.lemma4 import _se_of_mean

    runs = np.array([0, 0, 0, 0, 40, 50, 60, 50], float)
    means = np.array([0.0, 50.0])
    assert _se_of_mean(means, runs) == pytest.approx(25.0)  # sd([0, 50]) / sqrt(2)
    close = np.array([24.0, 26.0])
    assert _se_of_mean(close, runs) == pytest.approx(runs.std(ddof=1) / np.sqrt(8))  # floored at the runs' se
    assert _se_of_mean(np.array([25.0]), runs) == pytest.approx(runs.std(ddof=1) / np.sqrt(8))
