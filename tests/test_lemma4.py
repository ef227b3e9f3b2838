"""The lemma4 check (verify.claims.lemma4): the pure decide functions branch by branch, the AIC
against statsmodels, verdict rules on synthetic sweeps (power law, exponential law, too few sizes),
the saboteur (random walks on combination locks) failing, a real failing configuration, workers 1
vs 2, the runner/CLI integration with resume, bad input."""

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


FIVE = tuple((S, A) for S in (5, 10, 20, 40, 80) for A in (2, 4))


def _fake_sweep(kind: str, *, runs=8, sizes=((5, 2), (10, 2), (20, 2), (5, 4), (10, 4), (20, 4)), b_S=2.0, law="power"):
    """Task results with count curves that level off ("flat") or keep growing ("linear"); the final
    count is 2 S^b_S A (``law="power"``) or 2 * 2^(S/5) A (``law="exp"``), times U(0.8, 1.2)."""
    out = []
    steps = np.arange(1, 101) * 10
    rng = np.random.default_rng(0)
    for agent in ("zeta-R-MAX", "R-MAX"):
        for S, A in sizes:
            total = 2.0 * (S**b_S if law == "power" else 2.0 ** (S / 5)) * A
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
    res = lemma4.analyse(PACCase(), TINY, _fake_sweep("flat", sizes=FIVE), [], 0)
    assert res.verdict == "holds", res.details["reason"]
    # recomputed for the quasi-Poisson rule: the calibrated dAIC and its model-based interval
    assert res.statistic == pytest.approx(403.84968986751306, rel=1e-9)
    assert res.ci == pytest.approx((165.08905868686503, 649.070517637171), rel=1e-9)
    assert res.details["headline"] == "conclusion holds; premise not met"
    assert res.details["reason"].startswith("conclusion holds; premise not met: every configuration levelled off")
    gof = res.details["model_comparison"]["gof"]
    assert gof["power"]["p"] > 0.05 > gof["exponential"]["p"]
    fit = res.details["fit"]
    assert fit["b_S"] == pytest.approx(2.0, abs=0.1) and fit["ci_S"][0] < 2.0 < fit["ci_S"][1]
    assert fit["b_A"] == pytest.approx(1.0, abs=0.2)
    acc = res.details["known_implies_accurate"]["zeta-R-MAX"]
    assert acc["events"] == 10 * 4 and acc["share"] == pytest.approx(0.25)
    # every cluster has the same share 1/4: the bootstrap interval over instances is that point
    assert acc["ci"] == pytest.approx([0.25, 0.25]) and acc["verdict"] == "fails"
    rel = res.details["relative_to_R-MAX"]
    assert rel["verdict"] == "holds" and abs(rel["exponent_difference"]) < 0.1  # same law for both agents


def test_three_sizes_are_inconclusive_even_when_the_fit_is_clear():
    res = lemma4.analyse(PACCase(), TINY, _fake_sweep("flat"), [], 0)
    assert res.verdict == "inconclusive"
    assert "3 distinct sizes of S < 4" in res.details["reason"]
    assert res.ci[0] > 2.0  # the comparison alone would say "power law"


def test_verdict_fails_on_exponential_growth():
    res = lemma4.analyse(PACCase(), TINY, _fake_sweep("flat", sizes=FIVE, law="exp"), [], 0)
    assert res.verdict == "fails" and res.statistic < -2.0, res.details["reason"]
    assert res.details["fit"]["rate_S"] == pytest.approx(np.log(2) / 5, rel=0.05)
    assert res.counterexample["sizes_S"] == [5, 10, 20, 40, 80] and "delta_aic_ci" in res.counterexample
    assert res.p_fail < lemma4.LAW_LEVEL


def test_verdict_fails_when_a_configuration_keeps_growing():
    res = lemma4.analyse(PACCase(), TINY, _fake_sweep("linear"), [], 0)
    assert res.verdict == "fails"
    assert res.counterexample["n_states"] == 20 and res.counterexample["n_actions"] == 4
    assert "did not level off" in res.details["reason"]
    assert res.details["R-MAX"]["verdict"] == "inconclusive"  # three sizes: no model comparison
    assert res.p_fail < 0.01


FIT = (0.5, 0.5)  # lack-of-fit p-values of (power, exponential): both laws fit
NOFIT = (0.001, 0.0001)


@pytest.mark.parametrize(
    "p, n_sizes, gof, kw, verdict, starts",
    [
        ((0.001, 0.9), 5, FIT, {"not_levelled": ("S=80,A=8",)}, "fails", "1 configuration(s) did not level off"),
        ((0.001, 0.9), 3, FIT, {}, "inconclusive", "3 distinct sizes of S < 4"),
        ((0.9, 0.001), 3, FIT, {}, "inconclusive", "3 distinct sizes of S < 4"),
        ((float("nan"), float("nan")), 5, FIT, {}, "inconclusive", "the laws' comparison is undefined"),
        ((0.9, 0.001), 5, FIT, {}, "fails", "exponential growth in S"),
        ((0.9, 0.001), 5, FIT, {"level_unclear": ("S=5,A=2",)}, "fails", "exponential growth in S"),
        ((0.001, 0.9), 5, FIT, {}, "holds", "every configuration levelled off"),
        ((0.001, 0.9), 5, (0.01, 0.5), {}, "holds", "every configuration levelled off"),  # one law fits
        (
            (0.001, 0.9),
            5,
            FIT,
            {"level_unclear": ("S=5,A=2",)},
            "inconclusive",
            "polynomial growth in S (exponential rejected, comparison p=0.001 < 0.0125), but level-off unclear",
        ),
        ((0.001, 0.9), 5, NOFIT, {}, "inconclusive", "neither law fits (power p=0.001, exponential p=0.000"),
        ((0.9, 0.001), 5, NOFIT, {}, "inconclusive", "neither law fits"),
        ((0.3, 0.4), 5, FIT, {}, "inconclusive", "the laws are not separated (p_exp=0.300, p_power=0.400"),
        ((0.03, 0.9), 5, FIT, {}, "inconclusive", "the laws are not separated"),
        ((0.03, 0.9), 5, FIT, {"level": 0.1}, "holds", "every configuration"),
        ((0.3, 0.4), 5, (0.5, 0.001), {"statistic_value": 5.0}, "holds", "every configuration"),
        ((0.3, 0.4), 5, (0.5, 0.001), {"statistic_value": -5.0}, "inconclusive", "the laws are not separated"),
        ((0.3, 0.4), 5, (0.001, 0.5), {"statistic_value": -5.0}, "fails", "exponential growth in S"),
        ((0.3, 0.4), 5, (0.001, 0.5), {}, "inconclusive", "the laws are not separated"),  # T undefined
        ((0.01, 0.01), 5, FIT, {}, "inconclusive", "both laws rejected"),
        ((0.001, 0.9), 3, FIT, {"min_sizes": 3}, "holds", "every configuration"),
    ],
)
def test_decide_lemma4_branches(p, n_sizes, gof, kw, verdict, starts):
    v, reason = lemma4.decide_lemma4(*p, gof, n_sizes, **kw)
    assert v == verdict and reason.startswith(starts), reason


def test_neither_law_fits_is_said_with_both_p_values():
    v, reason = lemma4.decide_lemma4(0.001, 0.9, NOFIT, 5, statistic="calibrated dAIC 16.4 [-17.9, 32.0]")
    assert v == "inconclusive" and "comparison favours power" in reason and reason.endswith("32.0])")


@pytest.mark.parametrize(
    "ci, kw, verdict, starts",
    [
        ((-0.3, 0.4), {}, "holds", "S exponent minus R-MAX's [-0.30, 0.40] within"),
        ((0.6, 1.2), {}, "fails", "S exponent exceeds R-MAX's"),
        ((-1.2, -0.6), {}, "holds", "S exponent below R-MAX's"),
        ((-0.3, 0.7), {}, "inconclusive", "S exponent minus R-MAX's [-0.30, 0.70] not within"),
        ((-0.3, 0.7), {"margin": 1.0}, "holds", "S exponent minus"),
        ((float("nan"), 0.1), {}, "inconclusive", "exponent difference"),
    ],
)
def test_decide_relative_branches(ci, kw, verdict, starts):
    v, reason = lemma4.decide_relative(ci, **kw)
    assert v == verdict and reason.startswith(starts), reason


@pytest.mark.parametrize(
    "ci, verdict",
    [
        ((0.02, 0.08), "holds"),
        ((0.02, 0.1), "holds"),
        ((0.13, 0.17), "fails"),
        ((0.05, 0.15), "inconclusive"),
        ((float("nan"), float("nan")), "inconclusive"),
    ],
)
def test_decide_premise_branches(ci, verdict):
    assert lemma4.decide_premise(ci, 0.1)[0] == verdict


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: lemma4.decide_lemma4(0.1, 0.1, (0.5,), 5), "gof_p"),
        (lambda: lemma4.decide_lemma4(1.5, 0.1, (0.5, 0.5), 5), "p_holds"),
        (lambda: lemma4.decide_lemma4(0.1, 0.1, (0.5, 0.5), -1), "n_sizes"),
        (lambda: lemma4.decide_lemma4(0.1, 0.1, (0.5, 0.5), 5, level=0.7), "level"),
        (lambda: lemma4.decide_relative("ab"), "diff_ci"),
        (lambda: lemma4.decide_relative((0.0, 1.0), margin=-1.0), "margin"),
        (lambda: lemma4.decide_premise((0.0, 1.0), 2.0), "delta"),
        (lambda: lemma4.design([4, 8], [2, 2], "cubic"), "model"),
    ],
)
def test_decide_functions_reject_bad_input(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_wls_aic_is_statsmodels_aic():
    import statsmodels.api as sm

    rng = np.random.default_rng(1)
    S = np.array([5, 10, 20, 40, 80, 5, 10, 20, 40, 80], float)
    A = np.array([2] * 5 + [4] * 5, float)
    y = 2 * np.log(S) + np.log(A) + rng.normal(0, 0.1, S.size)
    w = rng.uniform(10, 100, S.size)
    for model in ("power", "exponential"):
        X = lemma4.design(S, A, model)
        beta, aic = lemma4.wls_aic(X, y, w)
        ref = sm.WLS(y, X, weights=w).fit()
        assert aic[0] == pytest.approx(ref.aic, rel=1e-10) and beta[0] == pytest.approx(ref.params, rel=1e-10)
    assert lemma4.design(S[:5], A[:5], "power").shape == (5, 2)  # one |A|: no |A| column


def _saboteur(sizes, runs, mult, seed=0):
    """The saboteur's sweep: random walks and R-MAX (m = 1) on combination locks of |A| = 2, the
    horizon ``mult * 2^S`` per size (a random walk needs ~2^S steps), one lock per size (every lock
    of a size is the same up to relabelling, so the runs are independent draws)."""
    from zeta_theory.rl import pac

    params = {"R-MAX": {"m": 1}, "random-walk": {"m": 1}}
    case = PACCase(agent="random-walk", family="combination-lock", agent_params=params)
    b = PACBudget("saboteur", sizes_S=sizes, sizes_A=(2,), instances=1, runs=runs, phase_m=(), phase_alpha=())
    sweep = [
        pac.run_instance(
            S,
            2,
            0,
            a,
            seed=seed,
            n_runs=runs,
            horizon_per_pair=1,
            min_horizon=mult * 2**S,
            params=params[a],
            family="combination-lock",
        )
        for S in sizes
        for a in ("random-walk", "R-MAX")
    ]
    return lemma4.analyse(case, b, sweep, [], seed)


@pytest.mark.full
def test_saboteur_needs_exponentially_many_steps_and_fails_on_its_law():
    """Fast: the random walk on one lock of S = 6 costs far more than R-MAX on the same lock and
    streams, and counts drawn from its law (geometric hitting times of mean 2^S, 32 runs per size)
    over the sizes of the slow test (2 to 10) give ``fails`` for the saboteur case."""
    from zeta_theory.rl import pac

    kw = dict(seed=0, n_runs=4, horizon_per_pair=1, min_horizon=1024, family="combination-lock")
    walk = pac.run_instance(6, 2, 0, "random-walk", params={"m": 1}, **kw)
    rmax = pac.run_instance(6, 2, 0, "R-MAX", params={"m": 1}, **kw)
    assert np.mean(walk["sample_complexity"]) > 4 * np.mean(rmax["sample_complexity"])
    assert all(walk["levelled_off"])
    case = PACCase(agent="random-walk", family="combination-lock")
    sweep = _fake_sweep("flat", runs=32, sizes=tuple((S, 2) for S in (2, 3, 4, 6, 8, 10)), law="exp")
    rng = np.random.default_rng(0)
    for r in sweep:
        if r["agent"] == "zeta-R-MAX":
            r["agent"] = "random-walk"
            S = r["n_states"]
            r["sample_complexity"] = rng.geometric(2.0**-S, size=32).tolist()
    res = lemma4.analyse(case, TINY, sweep, [], 0)
    assert res.verdict == "fails" and "exponential growth in S" in res.details["reason"], res.details["reason"]


@pytest.mark.slow
def test_saboteur_random_walk_on_combination_locks_fails():
    res = _saboteur((2, 3, 4, 5, 6, 7), runs=32, mult=16)
    assert res.verdict == "fails", res.details["reason"]
    # the headline names the premise first ("conclusion fails; premise met: exponential growth ..."); the
    # calibrated dAIC leans exponential (the verdict is the parametric bootstrap's p-value, not the interval)
    assert "exponential growth in S" in res.details["reason"] and res.statistic < 0
    assert res.details["agent"] == "random-walk" and res.counterexample["agent"] == "random-walk"
    assert res.details["fit"]["rate_S"] > 0.5  # near log 2 per state
    assert res.details["relative_to_R-MAX"]["verdict"] == "fails"  # grows faster than R-MAX


@pytest.mark.slow
def test_saboteur_fails_on_a_wider_range():
    res = _saboteur((2, 3, 4, 6, 8, 10), runs=32, mult=16)
    assert res.verdict == "fails" and "exponential growth" in res.details["reason"], res.details["reason"]
    assert res.details["relative_to_R-MAX"]["verdict"] == "fails"


@pytest.mark.full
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


@pytest.mark.full
def test_check_runs_alone_and_workers_give_identical_results():
    from verify.running.execution import executor

    a = lemma4.check_lemma4(budget=TINY, rng=3)
    configs = a.details["curves"]["lemma4_configs"]
    assert {c["agent"] for c in configs} == {"zeta-R-MAX", "R-MAX"} and len(configs) == 2 * 6
    assert get_claim("lemma4").level == "run" and "lemma4" not in claim_names(level="case")
    assert len(a.details["curves"]["lemma4_phase"]) == 2
    # seed 3: both runs of zeta-R-MAX at S=8, A=3 keep growing, more than delta = 0.1 of the runs;
    # but "rate <= delta" has p = 0.1^2 = 0.01, 0.06 after Holm over the 6 configurations, not below
    # the level 0.01: unclear (not fails); the others levelled off. Three sizes: inconclusive
    (worst,) = [c for c in configs if c["agent"] == "zeta-R-MAX" and c["status"] != "levelled"]
    assert (worst["n_states"], worst["n_actions"], worst["runs"], worst["not_levelled"]) == (8, 3, 2, 2)
    assert worst["p_not_levelled"] == pytest.approx(0.01) and worst["p_not_levelled_holm"] == pytest.approx(0.06)
    assert worst["status"] == "unclear" and a.p_fail == pytest.approx(0.06)
    assert a.verdict == "inconclusive" and a.counterexample is None
    assert "3 distinct sizes of S < 4: the grid cannot tell" in a.details["reason"]
    # the AIC difference (recomputed for the model-comparison rule)
    assert a.statistic == pytest.approx(-0.12089192789973545, rel=1e-6) and a.ci[0] < a.statistic < a.ci[1]
    # through the registry of run-level checks, on 2 workers: the same result
    with executor(2) as ex:
        b = get_claim("lemma4").check(budget=TINY, rng=3, executor=ex)
    da, db = _strip_times(a.to_dict()), _strip_times(b.to_dict())
    assert json.dumps(da, sort_keys=True, default=str) == json.dumps(db, sort_keys=True, default=str)
    c = get_claim("lemma4").check(budget=TINY, rng=4)
    assert _strip_times(c.to_dict()) != da


@pytest.mark.full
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
    assert "3 distinct sizes of S < 4" in chk["details"]["reason"]
    assert chk["statistic"] == pytest.approx(-0.35573619439397125, rel=1e-6)  # the calibrated dAIC
    assert (
        chk["ci"] == pytest.approx(chk["details"]["fit"]["delta_aic_ci"])
        and chk["ci"][0] < chk["statistic"] < chk["ci"][1]
    )
    for key in ("fit", "phase", "known_implies_accurate", "model_comparison", "relative_to_R-MAX", "premise"):
        assert key in chk["details"]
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
    assert "inherits R-MAX's growth:" in row and "premise known-implies-accurate" in row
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
    per_case = ["lemma1", "progress_sign", "eq11", "eq12", "lemma2", "lemma3"]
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
        (lambda: PACCase(agent="R-MAX"), ValueError, "agent"),
        (lambda: PACCase(family="grid"), ValueError, "family"),
        (lambda: PACCase(n_boot=3), ValueError, "n_boot"),
        (lambda: PACCase(law_level=0.0), ValueError, "law_level"),
        (lambda: PACCase(gof_level=2.0), ValueError, "gof_level"),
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
    # docs/lemma4.md's quick-budget numbers for seed 0: four sizes 4..16 cannot separate the laws
    res = lemma4.check_lemma4(budget="quick", rng=0)
    assert res.verdict == "inconclusive", res.details["reason"]
    # the calibrated dAIC of the quasi-Poisson fits (docs/lemma4.md): the laws are not separated
    assert "the laws are not separated" in res.details["reason"]
    assert res.statistic == pytest.approx(0.507, abs=0.005)
    assert res.ci == pytest.approx((-4.050, 6.230), abs=0.005)
    assert res.details["fit"]["b_S"] == pytest.approx(1.615, abs=0.005)
    assert res.details["R-MAX"]["verdict"] == "inconclusive"
    assert res.details["R-MAX"]["fit"]["b_S"] == pytest.approx(1.425, abs=0.005)
    # the quasi-Poisson fits of four sizes with two instances: too wide to say
    assert res.details["relative_to_R-MAX"]["verdict"] == "inconclusive"
    assert res.details["relative_to_R-MAX"]["ci"] == pytest.approx((-1.464, 1.844), abs=0.005)
    assert res.details["relative_to_R-MAX"]["wls_ci"] == pytest.approx((0.267, 0.355), abs=0.005)
    assert res.details["premise"]["verdict"] == "fails"
    assert res.details["premise"]["share"] == pytest.approx(0.1406, abs=0.0005)


@pytest.mark.full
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
