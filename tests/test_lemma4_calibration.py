"""Lemma 4's verdict rule on plain tables (``analyse_counts``) and its calibration families:
synthetic power and exponential laws with the real noise, the rate of wrong decisions against the
rule's one-sided level on every built-in grid."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as sps

from verify.claims import lemma4
from verify.claims.api import CalibrationFamily
from verify.claims.registry import get_claim
from verify.stats import clopper_pearson

POWER = ("power", -0.7907, 1.6587, 2.8753)
EXPONENTIAL = ("exponential", -0.0494, 0.1619, 4.0359)


def _rows(law=POWER, budget="standard", seed=0):
    return lemma4.synthetic_counts(np.random.default_rng(seed), budget, law)


def test_analyse_counts_decides_clear_laws_on_the_standard_grid():
    holds = lemma4.analyse_counts(_rows(POWER), reference=None, n_boot=200)
    fails = lemma4.analyse_counts(_rows(EXPONENTIAL), reference=None, n_boot=200)
    assert holds["verdict"] == "holds", holds["reason"]
    assert fails["verdict"] == "fails", fails["reason"]
    assert holds["fit"]["ci_S"][0] < 1.6587 < holds["fit"]["ci_S"][1]
    assert holds["statistic"] > 0 > fails["statistic"] and fails["p_fail"] < lemma4.LAW_LEVEL


def test_neither_law_fits_is_inconclusive_and_says_so():
    # a sum of the two laws' shapes with tiny noise: neither single law describes it
    rows = _rows(POWER)
    for r in rows:
        r["samples"] = round(r["samples"] * (3.0 if r["S"] in (10, 40) else 1.0))
    rec = lemma4.analyse_counts(rows, reference=None, n_boot=200)
    assert rec["verdict"] == "inconclusive"
    assert rec["reason"].startswith("neither law fits (power p="), rec["reason"]
    gof = rec["model_comparison"]["gof"]
    assert gof["power"]["p"] < 0.05 and gof["exponential"]["p"] < 0.05 and gof["power"]["phi"] > 1


def test_a_configuration_that_did_not_level_off_fails():
    rows = _rows(POWER)
    for r in rows:
        if r["S"] == 80 and r["A"] == 8:
            r["levelled_off"] = False
    rec = lemma4.analyse_counts(rows, reference=None, n_boot=50)
    assert rec["verdict"] == "fails" and rec["not_levelled"] == ["S=80,A=8"]


def test_reference_gets_the_same_analysis():
    rows = _rows(POWER) + [dict(r, agent="R-MAX") for r in _rows(EXPONENTIAL, seed=1)]
    rec = lemma4.analyse_counts(rows, n_boot=100)
    assert rec["verdict"] == "holds" and rec["reference"]["verdict"] == "fails"


def test_one_instance_per_configuration_uses_the_runs():
    rows = [r for r in _rows(POWER) if r["instance"] == 0]
    rec = lemma4.analyse_counts(rows, reference=None, n_boot=50)
    assert rec["model_comparison"]["unit"].startswith("run")


@settings(max_examples=10, deadline=None)
@given(st.randoms(use_true_random=False))
def test_the_rows_order_does_not_matter(rnd):
    rows = _rows(POWER, budget="quick")
    shuffled = rows[:]
    rnd.shuffle(shuffled)
    a = lemma4.analyse_counts(rows, reference=None, n_boot=20)
    b = lemma4.analyse_counts(shuffled, reference=None, n_boot=20)
    assert a["verdict"] == b["verdict"] and a["statistic"] == pytest.approx(b["statistic"], rel=1e-9)


@pytest.mark.parametrize(
    "rows, kw, exc, name",
    [
        ("abc", {}, TypeError, "rows"),
        ([], {}, ValueError, "rows"),
        ([{"S": 4}], {}, ValueError, "lacks"),
        ([{"S": 0, "A": 2, "instance": 0, "run": 0, "agent": "a", "samples": 1}], {}, ValueError, "'S'"),
        ([{"S": 4, "A": 2, "instance": 0, "run": 0, "agent": "", "samples": 1}], {}, ValueError, "agent"),
        ([{"S": 4, "A": 2, "instance": 0, "run": 0, "agent": "a", "samples": -1}], {}, ValueError, "samples"),
        ([{"S": 4, "A": 2, "instance": 0, "run": 0, "agent": "a", "samples": 1}], {}, ValueError, "agent='zeta"),
        (
            [{"S": 4, "A": 2, "instance": 0, "run": 0, "agent": "zeta-R-MAX", "samples": 1}],
            {"level": 0.9},
            ValueError,
            "level",
        ),
    ],
)
def test_analyse_counts_rejects_bad_input(rows, kw, exc, name):
    with pytest.raises(exc, match=name):
        lemma4.analyse_counts(rows, **kw)


def test_families_are_registered_on_the_claim():
    fams = get_claim("lemma4").calibration()
    assert all(isinstance(f, CalibrationFamily) for f in fams)
    n_premise = len(lemma4.PREMISE_CLUSTERS) * (1 + len(lemma4.PREMISE_EFFECTS))
    assert {f.truth for f in fams} == {"holds", "fails"} and len(fams) == 15 + n_premise
    assert {f.rule for f in fams} == {"main", "relative to R-MAX", lemma4.PREMISE_RULE}
    assert sum(f.rule == "relative to R-MAX" for f in fams) == 2 * len(lemma4.SYNTHETIC_LAWS)
    assert {f.name.rsplit(", ", 1)[1] for f in fams} == {"quick grid", "standard grid", "full grid"}
    assert all(f.nominal == lemma4.LAW_LEVEL for f in fams if f.rule != lemma4.PREMISE_RULE)
    premise = [f for f in fams if f.rule == lemma4.PREMISE_RULE]
    assert len(premise) == n_premise and all(f.nominal == lemma4.PREMISE_LEVEL for f in premise)
    # per grid: the truth-holds family at delta (the rule's worst case), then the violating ones
    assert [f.effect for f in premise[: 1 + len(lemma4.PREMISE_EFFECTS)]] == [0.0, *lemma4.PREMISE_EFFECTS]
    assert [f.truth for f in premise[:2]] == ["holds", "fails"]


def test_synthetic_premise_counts_have_the_real_structure_and_rate():
    rng = np.random.default_rng(0)
    for budget, spec in lemma4.PREMISE_CLUSTERS.items():
        above, total = lemma4.synthetic_premise_counts(rng, budget, 0.1)
        assert total.tolist() == list(spec["events"]) and np.all((above >= 0) & (above <= total))
    # the events-weighted share is unbiased for the true rate (100 standard tables: sd ~ 0.0003)
    shares = [
        a.sum() / t.sum() for a, t in (lemma4.synthetic_premise_counts(rng, "standard", 0.12) for _ in range(100))
    ]
    assert np.mean(shares) == pytest.approx(0.12, abs=0.0015)
    with pytest.raises(ValueError, match="rate"):
        lemma4.synthetic_premise_counts(rng, "quick", 1.5)


def test_premise_interval_is_the_expanded_percentile_at_the_effective_clusters():
    above = np.array([10.0, 20.0, 30.0, 5.0, 12.0, 18.0, 9.0, 25.0])
    for total in (np.full(8, 100.0), np.array([100.0, 100.0, 100.0, 100.0, 400.0, 400.0, 50.0, 50.0])):
        ci = lemma4.premise_interval(above, total, n_boot=400, rng=np.random.default_rng(1))
        # n_e = (sum t^2)^2 / sum t^4 (8 for equal clusters), quantiles Phi(-sqrt(n_e/(n_e-1)) t_{n_e-1}(0.975))
        n_e = (total**2).sum() ** 2 / (total**4).sum()
        q = sps.norm.cdf(-np.sqrt(n_e / (n_e - 1)) * sps.t.ppf(0.975, n_e - 1))
        idx = np.random.default_rng(1).integers(0, 8, size=(400, 8))
        boot = above[idx].sum(1) / total[idx].sum(1)
        assert ci == pytest.approx(np.quantile(boot, [q, 1 - q]), rel=1e-12)
        assert q < 0.025 and ci[0] <= np.percentile(boot, 2.5) and ci[1] >= np.percentile(boot, 97.5)
    assert n_e < 8  # unequal clusters count as fewer
    assert np.isnan(lemma4.premise_interval([1.0, 0.0], [5.0, 0.0], n_boot=10, rng=np.random.default_rng(0))).all()
    with pytest.raises(ValueError, match="above and total"):
        lemma4.premise_interval([1.0], [1.0, 2.0], rng=np.random.default_rng(0))


@pytest.mark.parametrize("grid", ["quick grid", "standard grid"])
def test_premise_families_rarely_decide_wrongly(grid):
    # the boundary family (true rate = delta) and the nearest violating one; at the nominal 2.5 %, 3 or
    # more wrong decisions in 30 sets happen with probability 4 %
    fams = [f for f in lemma4.premise_calibration_families(n_boot=400) if f.name.endswith(grid)][:2]
    for fam in fams:
        assert _wrong(fam, 30, seed=5) <= 2, fam.name


def test_premise_saboteur_the_plain_percentile_interval_errs_more_often():
    """The expansion matters: the plain 2.5 % / 97.5 % percentiles of the same bootstrap make more
    false ``fails`` at a true rate of delta on the quick grid's 16 clusters than the rule does."""
    rng = np.random.default_rng(3)
    plain = expanded = 0
    for _ in range(300):
        above, total = lemma4.synthetic_premise_counts(rng, "quick", 0.1)
        seed = int(rng.integers(2**31))
        ci = lemma4.premise_interval(above, total, n_boot=400, rng=np.random.default_rng(seed))
        idx = np.random.default_rng(seed).integers(0, total.size, size=(400, total.size))
        lo = np.percentile(above[idx].sum(1) / total[idx].sum(1), 2.5)
        expanded += lemma4.decide_premise(ci, 0.1)[0] == "fails"
        plain += lo > 0.1
    assert expanded < plain


def _wrong(fam: CalibrationFamily, n: int, seed: int) -> int:
    rng = np.random.default_rng(np.random.SeedSequence([seed, len(fam.name)]))
    return sum(fam.wrong(fam.simulate(rng)) for _ in range(n))


@pytest.mark.parametrize("i", range(3))
def test_quick_grid_families_rarely_decide_wrongly(i):
    fam = [
        f for f in lemma4.lemma4_calibration_families(n_boot=200) if f.name.endswith("quick grid") and f.rule == "main"
    ][i]
    # at the nominal 2.5 %, 3 or more wrong decisions in 20 sets happen with probability 1.4 %
    assert _wrong(fam, 20, seed=7) <= 2


@pytest.mark.parametrize("grid", ["quick grid", "standard grid"])
def test_relative_families_rarely_decide_wrongly(grid):
    fams = [f for f in lemma4.lemma4_calibration_families() if f.rule == "relative to R-MAX" and f.name.endswith(grid)]
    assert [f.truth for f in fams] == ["holds", "fails"]
    for fam in fams:  # at the nominal 2.5 %, 2 or more wrong decisions in 8 sets happen with probability 1.7 %
        assert _wrong(fam, 8, seed=11) <= 1, fam.name


def test_relative_to_r_max_uses_both_quasi_poisson_fits():
    law = lemma4.SYNTHETIC_LAWS["standard"]["power-real"]
    faster = (law[0], law[1], law[2] + 1.0, law[3])
    rng = np.random.default_rng(3)
    ref = lemma4.synthetic_counts(rng, "standard", law, agent="R-MAX")
    same = lemma4.analyse_counts(ref + lemma4.synthetic_counts(rng, "standard", law), n_boot=10)
    fast = lemma4.analyse_counts(ref + lemma4.synthetic_counts(rng, "standard", faster), n_boot=10)
    for rec in (same, fast):
        rel, a, r = rec["relative"], rec["fit"], rec["reference"]["fit"]
        assert rel["exponent_difference"] == pytest.approx(a["b_S"] - r["b_S"], rel=1e-12)
        assert rel["se"] == pytest.approx(np.hypot(a["se_S"], r["se_S"]), rel=1e-12)
        assert rel["ci"][0] < rel["exponent_difference"] < rel["ci"][1]
    assert same["relative"]["verdict"] == "holds" and fast["relative"]["verdict"] == "fails"
    assert "relative" not in lemma4.analyse_counts(ref, agent="R-MAX", n_boot=10)


def test_relative_exponent_is_undefined_without_a_usable_fit():
    fit = {"b_S": 1.0, "se_S": 0.1, "df_S": 5}
    rel = lemma4.relative_exponent(fit, {"b_S": float("nan"), "se_S": float("nan"), "df_S": 0})
    assert rel["verdict"] == "inconclusive" and "undefined" in rel["reason"]
    with pytest.raises(ValueError, match="margin"):
        lemma4.relative_exponent(fit, fit, margin=-1.0)


@pytest.mark.full
def test_every_family_is_at_or_below_its_nominal_rate(capsys):
    lines = []
    bad = []
    for fam in lemma4.lemma4_calibration_families():
        # the premise's families are cheap and its boundary family's true rate (about 0.016, measured
        # on 4000 sets per grid) is near its nominal 0.025: 200 sets would exceed it 1 time in 10
        n = 2000 if fam.rule == lemma4.PREMISE_RULE else 200
        w = _wrong(fam, n, seed=2024)
        lo, hi = clopper_pearson(w, n, 0.05)
        lines.append(
            f"{fam.name}: truth {fam.truth}, wrong {w}/{n} = {w / n:.3f} [{lo:.3f}, {hi:.3f}] vs {fam.nominal}"
        )
        if w / n > fam.nominal:
            bad.append(fam.name)
    with capsys.disabled():
        print("\n" + "\n".join(lines))
    assert not bad, lines
