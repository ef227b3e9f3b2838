"""Experiment verdicts that show the constant they hinge on: critical values, reading profiles,
the exact-policy reading, claim 1c's survival ratio, and the calibration of each claim kind's rule."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import binomtest

from verify.claims.api import CalibrationFamily
from verify.claims.experiments import (
    EXACT_TOL,
    experiment_calibration_families,
    km_median,
    reading_profile,
    rmst,
    score_claims,
)
from verify.claims.registry import claim_names, get_claim

STEPS = np.arange(0, 3001, 50)
AGENTS = ("R-MAX", "BEB", "zeta-R-MAX", "zeta-EB", "epsilon-greedy")


def _flat(values):
    return np.repeat(np.asarray(values, dtype=np.float64)[:, None], STEPS.size, axis=1)


def test_critical_value_is_the_worst_agents_mean_error_and_marks_the_reading():
    # mean final errors 1 % and 3 % of |V*| = 10: "converges" changes at 3 %
    rng = np.random.default_rng(0)
    curves = {"R-MAX": _flat(0.1 * rng.uniform(0.9, 1.1, 20)), "BEB": _flat(0.3 * rng.uniform(0.9, 1.1, 20))}
    (c,) = score_claims(curves, STEPS, 10.0, experiment=1)
    assert c["id"] == "1a" and c["critical"]["parameter"] == "converge_tol_fraction"
    assert c["critical"]["value"] == pytest.approx(np.mean(curves["BEB"][:, -1]) / 10.0)
    lo, hi = c["critical"]["ci"]
    assert lo < c["critical"]["value"] < hi and hi < 0.035
    assert c["tolerance_verdict"] == "not reproduced" and not c["depends_on_reading"]
    # 1a is about the policy: its headline is the policy reading (no run ends exactly optimal here)
    assert c["reading"] == "policy" and c["verdict"] == c["policy_verdict"] == "not reproduced"
    # at the critical value's neighbourhood the tolerance verdict changes: the default 3 % is inside;
    # the headline (the policy reading) does not depend on the tolerance
    (c3,) = score_claims(curves, STEPS, 10.0, experiment=1, tol_fraction=0.03)
    lo3, hi3 = c3["critical"]["ci"]
    assert lo3 <= 0.03 <= hi3 and c3["tolerance_verdict"] == "inconclusive" and not c3["depends_on_reading"]
    prof = reading_profile(c)
    assert prof["verdicts"][0] == "not reproduced" and prof["verdicts"][-1] == "reproduced"
    first_yes = prof["values"][prof["verdicts"].index("reproduced")]
    assert first_yes > hi - 0.0025  # the profile turns where the interval ends


def test_exact_optimal_share_is_read_from_the_last_record():
    fin = np.r_[np.zeros(15), np.full(5, 0.05)]
    (c,) = score_claims({"zeta-R-MAX": _flat(fin), "zeta-EB": _flat(fin)}, STEPS, 10.0, experiment=1)
    assert c["id"] == "1b" and c["reading"] == "policy"
    r = c["per_agent"][0]
    assert r["exact_optimal_runs"] == 15 and r["exact_optimal_share"] == 0.75
    lo, hi = r["exact_optimal_ci"]
    ci = binomtest(15, 20).proportion_ci(0.95, method="exact")
    assert (lo, hi) == pytest.approx((ci.low, ci.high))
    assert c["verdict"] == c["policy_verdict"] == "reproduced"
    # a policy that is not optimal passes the tolerance reading, not the policy one
    off = {a: _flat(np.full(20, 0.05)) for a in ("zeta-R-MAX", "zeta-EB")}
    (c,) = score_claims(off, STEPS, 10.0, experiment=1)
    assert c["tolerance_verdict"] == "reproduced" and c["verdict"] == "not reproduced"
    assert EXACT_TOL * 10.0 < 0.05


def test_survival_ratio_is_not_bounded_by_the_horizon():
    t = STEPS.astype(float)
    orig = np.exp(-t[None, :] / 50.0) * np.ones((20, 1))
    never = np.full((20, t.size), 0.5)  # never reaches the original's level
    curves = {"R-MAX": orig, "BEB": orig, "zeta-R-MAX": never, "zeta-EB": never}
    c = {c["id"]: c for c in score_claims(curves, STEPS, 10.0, experiment=1)}["1c"]
    r = c["per_agent"][0]
    assert math.isinf(r["survival_ratio"]) and math.isinf(r["survival_ratio_ci_low"])
    assert r["rmst_ratio"] <= 3000 / r["rmst_original"] + 1e-9  # the restricted mean is bounded
    assert c["verdict"] == "not reproduced" and c["critical"]["parameter"] == "slowdown_factor"


def test_km_median_and_rmst_by_hand():
    times = [10, 20, 30, 40, 100]
    cens = [False, False, True, False, True]
    # S: 0.8 after 10, 0.6 after 20; 30 censored, 2 at risk at 40: 0.6 * 1/2 = 0.3 after 40
    assert km_median(times, cens) == 40
    assert rmst(times, cens, 100) == pytest.approx(10 + 0.8 * 10 + 0.6 * 20 + 0.3 * 60)
    assert math.isinf(km_median([5, 100, 100], [False, True, True]))


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(0, 50), min_size=2, max_size=12), st.integers(0, 11))
def test_km_without_censoring_is_the_empirical_median(times, n_cens):
    t = np.asarray(times, dtype=float)
    cens = np.zeros(t.size, bool)
    assert km_median(t, cens) == np.sort(t)[-(-t.size // 2) - 1]
    # censoring at a horizon after every event: the vectorised medians agree with the loop
    from verify.claims.experiments import _km_medians

    c = np.zeros(t.size, bool)
    c[: min(n_cens, t.size)] = True
    tt = np.where(c, 1000.0, t)
    assert _km_medians(tt[None, :], c[None, :])[0] == km_median(tt, c)


def test_every_experiment_claim_has_calibration_families_of_its_own_rule():
    for name in claim_names(level="experiment"):
        fams = get_claim(name).calibration()
        assert fams and all(isinstance(f, CalibrationFamily) and f.claim == name for f in fams)
        assert {f.truth for f in fams} == {"holds", "fails"}


def _wrong_rate(fam, n, seed):
    rng = np.random.default_rng(seed)
    return sum(fam.wrong(fam.simulate(rng)) for _ in range(n))


def test_calibration_families_cheap():
    """~20 synthetic sets per family, reduced bootstrap: no family is far above its level."""
    for fam in experiment_calibration_families(bootstrap=200, runs=10)[::3]:
        wrong = _wrong_rate(fam, 20, 1)
        assert binomtest(wrong, 20, fam.nominal, alternative="greater").pvalue > 1e-3, fam.name


@pytest.mark.full
def test_calibration_families_full():
    """200 synthetic sets per family with the rules as run: wrong-decision rate <= nominal."""
    for fam in experiment_calibration_families():
        wrong = _wrong_rate(fam, 200, 2)
        assert wrong / 200 <= fam.nominal, (fam.name, wrong)


def test_calibration_families_detect_a_broken_rule(monkeypatch):
    """Saboteur: a rule that always says reproduced is caught on the families whose truth is 'fails'."""
    import verify.claims.experiments as ce

    fam = next(f for f in experiment_calibration_families(bootstrap=50) if f.truth == "fails")
    monkeypatch.setattr(ce, "_cal_verdict", lambda claims, cid: "holds")
    assert _wrong_rate(fam, 5, 0) == 5


def test_score_claims_still_scores_bare_curves_with_the_old_fields():
    rng = np.random.default_rng(1)
    curves = {a: rng.uniform(0, 0.1, (5, STEPS.size)) for a in AGENTS}
    out = score_claims(curves, STEPS, 10.0, experiment=1)
    assert [c["id"] for c in out] == ["1a", "1b", "1c", "1d"]
    for c in out:
        assert {"verdict", "per_agent", "critical", "profile", "depends_on_reading"} <= set(c)
        assert len(c["critical"]["ci"]) == 2


def test_published_comparison_carries_the_published_standard_error():
    from scipy.stats import ttest_ind_from_stats

    from verify.claims.experiments import REPLICATION_PUBLISHED, compare_published
    from zeta_theory.rl.experiments import ExperimentConfig

    steps = np.arange(0, 3001, 50)
    rng = np.random.default_rng(0)
    err = rng.normal(1.0, 0.5, (20, steps.size)).clip(0)
    res = {"R-MAX": {"steps": steps, "model_error": err}}
    pub = {"step 900": {"R-MAX": 1.3}}
    (row,) = compare_published(res, ExperimentConfig(), pub, published_se={"step 900": {"R-MAX": 0.2}})
    lo, hi = row["difference_ci"]
    x = err[:, steps == 900][:, 0]
    assert lo < x.mean() - 1.3 < hi and row["consistent"] == (lo <= 0 <= hi)
    assert row["source"] == "given" and "rerun_mean" not in row
    # Welch's interval contains 0 exactly when Welch's test does not reject at 5 %
    p = ttest_ind_from_stats(x.mean(), x.std(ddof=1), 20, 1.3, 0.2 * np.sqrt(20), 20, equal_var=False).pvalue
    assert (p > 0.05) == row["consistent"]
    assert REPLICATION_PUBLISHED["step 900"]["R-MAX"] == 2.13


def test_welch_interval_by_hand():
    from scipy.stats import t as student

    from verify.claims.experiments import compare_published
    from zeta_theory.rl.experiments import ExperimentConfig

    # ours: 4 runs with step-900 errors 1, 2, 3, 6 (mean 3, s^2 = 14/3); published 2.0 +- 0.5 over 5 runs
    steps = np.array([0, 900, 1800])
    err = np.array([[0.0, 1.0, 0.0], [0.0, 2.0, 0.0], [0.0, 3.0, 0.0], [0.0, 6.0, 0.0]])
    res = {"R-MAX": {"steps": steps, "model_error": err}}
    (row,) = compare_published(
        res,
        ExperimentConfig(),
        {"step 900": {"R-MAX": 2.0}},
        published_se={"step 900": {"R-MAX": 0.5}},
        published_runs=5,
    )
    v1, v2 = (14 / 3) / 4, 0.25  # s^2/n and se_pub^2
    df = (v1 + v2) ** 2 / (v1**2 / 3 + v2**2 / 4)  # Welch-Satterthwaite
    assert df == pytest.approx(2.00694 / 0.46933, rel=1e-4)  # 4.276
    q = student.ppf(0.975, df)  # 2.7071, between the tables' 2.7764 (df 4) and 2.5706 (df 5)
    assert 2.5706 < q < 2.7764
    half = q * math.sqrt(v1 + v2)  # 3.222
    assert row["difference_ci"] == pytest.approx([1.0 - half, 1.0 + half], rel=1e-9)
    assert row["difference_ci"] == pytest.approx([-2.222, 4.222], abs=1e-3)
    assert row["consistent"]
    with pytest.raises(ValueError, match="published_runs"):
        compare_published(res, ExperimentConfig(), {"step 900": {"R-MAX": 2.0}}, published_runs=1)


def test_default_published_table_has_a_two_sample_interval_wherever_the_se_is_known():
    from verify.claims.experiments import (
        REPLICATION_PUBLISHED,
        REPLICATION_PUBLISHED_SE,
        REPLICATION_RERUN,
        REPLICATION_STORED_FILE,
        compare_published,
    )
    from zeta_theory.rl.experiments import ExperimentConfig

    # every published number is what the re-run gives, and carries the re-run's standard error
    for measure, by_agent in REPLICATION_PUBLISHED.items():
        for agent, value in by_agent.items():
            rerun = REPLICATION_RERUN[measure][agent]
            assert value == round(rerun["mean"], 2) and REPLICATION_PUBLISHED_SE[measure][agent] == rerun["se"]
            stored = REPLICATION_STORED_FILE.get(measure, {}).get(agent)
            assert stored is None or stored != value, (measure, agent)
    assert sum(len(v) for v in REPLICATION_PUBLISHED_SE.values()) == 10
    assert sum(len(v) for v in REPLICATION_STORED_FILE.values()) == 7
    rng = np.random.default_rng(1)
    res = {a: {"steps": STEPS, "model_error": rng.gamma(2.0, 0.2, (20, STEPS.size))} for a in AGENTS}
    rows = compare_published(res, ExperimentConfig(record_every=50))
    assert len(rows) == 10
    for r in rows:
        assert "difference_ci" in r and "consistent" in r and r["source"] == "reproduced"
        assert r["rerun_mean"] == REPLICATION_RERUN[r["measure"]][r["agent"]]["mean"]
        lo, hi = r["difference_ci"]
        assert lo < r["mean"] - r["published"] < hi and r["consistent"] == (lo <= 0 <= hi)
        assert ("stored_file_value" in r) == (r["agent"] in REPLICATION_STORED_FILE.get(r["measure"], {}))
    r = next(r for r in rows if r["measure"] == "step 900" and r["agent"] == "R-MAX")
    assert r["stored_file_value"] == 1.37 and r["published"] == 2.13
