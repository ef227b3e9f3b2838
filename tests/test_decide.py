"""The verdict rules as pure functions: every branch of every ``decide_*`` function, from plain numbers
(no sampling, no cases)."""

import math

import pytest

from verify.claims.lemmas import (
    ConstantExtension,
    Decision,
    Exponent,
    FalseKnown,
    decide_grid,
    decide_lemma1,
    decide_lemma1_constant,
    decide_lemma2,
    decide_lemma3,
    decide_variance_bound,
    limit_matches_kc1,
)
from verify.stats import Estimate

NAN, INF = math.nan, math.inf


def exact(v):
    return Estimate(v, 0.0, True)


def mc(v, se):
    return Estimate(v, se, False)


def test_decision_rejects_an_unknown_verdict():
    assert Decision(verdict="holds").p_fail == 1.0
    with pytest.raises(ValueError, match="verdict='maybe'"):
        Decision(verdict="maybe")


# ---------------------------------------------------------------------------- the grid rule
@pytest.mark.parametrize(
    "p_values, upper_ok, undefined, verdict, p_fail, rejected",
    [
        # a significant violation fails, whatever the other points are
        ([0.001, 0.5], [False, True], [False, False], "fails", 0.002, (True, False)),
        ([0.0, 1.0], [True, False], [False, True], "fails", 0.0, (True, False)),
        # Holm steps down: 0.006 is rejected after 0.004 (Bonferroni at 0.01 / 2 would not)
        ([0.004, 0.006], [False, False], [False, False], "fails", 0.008, (True, True)),
        # no significant violation, an undefined point: inconclusive even when every bound is inside
        ([0.5, 1.0], [True, True], [False, True], "inconclusive", 1.0, (False, False)),
        # every upper bound inside: holds
        ([0.9, 0.8], [True, True], [False, False], "holds", 1.0, (False, False)),
        # a bound reaches the limit without a significant violation (0.02 * 2 > 0.01)
        ([0.02, 0.9], [False, True], [False, False], "inconclusive", 0.04, (False, False)),
        # an empty grid holds vacuously
        ([], [], [], "holds", 1.0, ()),
    ],
)
def test_decide_grid(p_values, upper_ok, undefined, verdict, p_fail, rejected):
    d = decide_grid(p_values, upper_ok, undefined, 0.01)
    assert d.verdict == verdict and d.reason is None
    assert d.p_fail == pytest.approx(p_fail)
    assert d.rejected == rejected and len(d.adjusted) == len(p_values)


# -------------------------------------------------------------------------------- eqs 11, 12
@pytest.mark.parametrize(
    "ratios, verdict, reason",
    [
        ([exact(0.5), exact(1.5)], "fails", None),
        ([exact(1.0), exact(1.0 + 1e-12)], "holds", None),  # the bound itself, up to floating point
        ([exact(1.0 + 1e-6)], "fails", None),
        ([exact(INF)], "fails", None),  # Var > 0 over <nu> = 0
        ([mc(0.5, 0.01), mc(0.7, 0.02)], "holds", None),
        ([mc(1.2, 0.01)], "fails", None),
        ([mc(1.0, 0.05)], "inconclusive", "some upper confidence bound reaches 1"),
        ([mc(INF, 0.1)], "inconclusive", "some upper confidence bound reaches 1"),  # +inf with an error bar
        # Bonferroni: 0.9 + z(0.01) 0.04 < 1 alone, but 0.9 + z(0.0025) 0.04 > 1 among four points
        ([mc(0.9, 0.04)], "holds", None),
        ([mc(0.9, 0.04), mc(0.1, 0.01), mc(0.1, 0.01), mc(0.1, 0.01)], "inconclusive", "upper confidence bound"),
        ([exact(NAN), exact(0.5), exact(-INF)], "inconclusive", "ratio undefined at n=3,5"),
        ([exact(NAN), exact(2.0), exact(0.5)], "fails", None),  # a violation elsewhere still fails
    ],
)
def test_decide_variance_bound(ratios, verdict, reason):
    d = decide_variance_bound(ratios, (3, 4, 5, 6)[: len(ratios)], 0.01)
    assert d.verdict == verdict
    if reason is None:
        assert d.reason is None
    else:
        assert reason in d.reason
    if verdict == "fails":
        assert any(d.rejected)
        if all(r.exact for r in ratios):
            assert d.p_fail == 0.0


# ------------------------------------------------------------------------------------ lemma 3
def fk_mc(low, high, total=1000, delta=0.05, undefined=False):
    return FalseKnown(low / total, delta, False, undefined, low, high, total)


@pytest.mark.parametrize(
    "points, verdict",
    [
        ([FalseKnown(0.01, 0.05, True), FalseKnown(0.15, 0.2, True)], "holds"),
        ([FalseKnown(0.01, 0.05, True), FalseKnown(0.21, 0.2, True)], "fails"),
        ([FalseKnown(0.05 * (1 + 1e-12), 0.05, True)], "holds"),  # delta itself, up to floating point
        ([FalseKnown(0.0, 0.05, True, undefined=True), FalseKnown(0.01, 0.05, True)], "inconclusive"),
        ([fk_mc(10, 12)], "holds"),
        ([fk_mc(80, 85)], "fails"),
        ([fk_mc(50, 55)], "inconclusive"),
        # "holds" reads the count at the upper bound of eps*: 10 false-known there would hold, 45 do not
        ([fk_mc(10, 45)], "inconclusive"),
        # ... and "fails" the count at its lower bound: 55 false-known there are not significant, 80 would be
        ([fk_mc(55, 80)], "inconclusive"),
        # an undefined point never counts as a violation, whatever its numbers
        ([FalseKnown(0.3, 0.05, True, undefined=True)], "inconclusive"),
        ([fk_mc(80, 85, undefined=True)], "inconclusive"),
        ([fk_mc(80, 85), fk_mc(0, 0, undefined=True)], "fails"),
        ([fk_mc(10, 12), fk_mc(0, 0, undefined=True)], "inconclusive"),
    ],
)
def test_decide_lemma3(points, verdict):
    d = decide_lemma3(points, 0.01)
    assert d.verdict == verdict and d.reason is None
    if verdict == "fails":
        assert d.p_fail < 0.01
    if all(pt.exact for pt in points):
        assert d.p_fail == (0.0 if verdict == "fails" else 1.0)


# ------------------------------------------------------------------------------ lemma 1 rate
def l1(**kw):
    """Lemma 1's inputs: a five-point grid, all finite, five points in the asymptotic range."""
    base = dict(n_points=5, n_finite=5, zero=False, n_in_range=5, n_min=68.5)
    return {**base, **kw}


def slope(lo, hi, se=0.05, exact=False):
    return Exponent((lo + hi) / 2, (lo, hi), se, 5, exact)


SLOW_EXT = Exponent(-1.87, (-1.9, -1.84), 0.01, 5)  # lower end above -2 + 0.05


@pytest.mark.parametrize(
    "inputs, verdict, reason, p_fail",
    [
        (l1(n_finite=2), "inconclusive", "<zeta_hat> is not finite", 1.0),
        (l1(n_finite=2, zero=True), "inconclusive", "not finite", 1.0),  # undefined before zero
        (l1(n_finite=3, fit=slope(-2.1, -1.9)), "holds", None, None),  # 3 finite points are enough
        (l1(zero=True), "holds", "identically zero", 1.0),
        (l1(n_in_range=2), "inconclusive", "2 point(s) with n >= 68.5", 1.0),
        (l1(n_points=2, n_finite=2, n_in_range=2), "inconclusive", "does not reach the asymptotic regime", 1.0),
        (l1(fit=slope(-1.6, -1.4)), "fails", None, None),
        (l1(fit=slope(-1.6, -1.4), extrapolated=SLOW_EXT), "fails", None, None),  # the model cannot clear it
        (l1(fit=slope(-2.1, -1.9)), "holds", None, None),
        (l1(fit=slope(-2.1, -1.9), extrapolated=Exponent(-2.0, (-2.05, -1.96))), "holds", None, None),
        (l1(fit=slope(-2.1, -1.9), extrapolated=Exponent(-1.93, (-1.97, -1.9))), "holds", None, None),  # CI across
        (l1(fit=slope(-2.1, -1.9), extrapolated=SLOW_EXT), "inconclusive", "extrapolated to n -> infinity", None),
        (l1(fit=slope(-2.1, -1.9), extrapolated=Exponent(INF, (INF, INF))), "holds", None, None),  # not finite
        (l1(fit=slope(-1.9, -1.6)), "inconclusive", "straddles -1.75", None),
        (l1(fit=slope(-1.9, -1.6), extrapolated=SLOW_EXT), "inconclusive", "straddles", None),
        # p_fail: 0/1 on exact values, a t-test otherwise (0.5 at the threshold), or a comparison if se = 0
        (l1(fit=slope(-1.6, -1.4, exact=True)), "fails", None, 0.0),
        (l1(fit=slope(-2.1, -1.9, exact=True)), "holds", None, 1.0),
        (l1(fit=slope(-1.9, -1.6, exact=True)), "inconclusive", "straddles", 1.0),
        (l1(fit=slope(-1.85, -1.65, se=0.1)), "inconclusive", "straddles", 0.5),
        (l1(fit=slope(-1.6, -1.4, se=0.0)), "fails", None, 0.0),
        (l1(fit=slope(-2.1, -1.9, se=0.0)), "holds", None, 1.0),
    ],
)
def test_decide_lemma1(inputs, verdict, reason, p_fail):
    d = decide_lemma1(**inputs)
    assert d.verdict == verdict
    if reason is None:
        assert d.reason is None
    else:
        assert reason in d.reason
    if p_fail is not None:
        assert d.p_fail == pytest.approx(p_fail)
    elif verdict == "fails":
        assert d.p_fail < 0.01
    elif verdict == "holds":
        assert d.p_fail > 0.99


# ------------------------------------------------------------------------------------ lemma 2
UPPER = (0.1, 0.05, 0.03, 0.02)  # the error on the upper grid, last at n = 160


def l2(**kw):
    base = dict(zero_error=False, finite=True, collapsed=False, upper_errors=UPPER, n_min=10.0, n_last=160)
    return {**base, **kw}


def err(lo, hi, se=0.05, exact=False):
    return Exponent((lo + hi) / 2, (lo, hi), se, 4, exact)


DECAYS, FLAT, ACROSS = err(-0.7, -0.3), err(-0.05, 0.05, se=0.005), err(-0.3, 0.1)
FLOOR = (0.008, (0.006, 0.01))  # CI above 0, more than 0.25 of the last error 0.02


@pytest.mark.parametrize(
    "inputs, verdict, reason, p_fail, notes",
    [
        # the means decide first
        (l2(zero_error=True), "holds", "zero on the grid", 1.0, {}),
        (l2(zero_error=True, finite=False), "holds", "zero on the grid", 1.0, {}),
        (l2(finite=False, fit=DECAYS), "inconclusive", "the means are not finite", 1.0, {}),
        (l2(collapsed=True, fit=DECAYS), "fails", "eps' = 0", 0.0, {}),
        (l2(finite=False, collapsed=True, fit=DECAYS), "inconclusive", "not finite", 1.0, {}),
        # no fit (fewer than 3 upper points, or an error that is 0 somewhere there)
        (
            l2(upper_errors=(0.1, 0.05)),
            "inconclusive",
            "fewer than 3 grid points in the asymptotic regime n >= 10",
            1,
            {},
        ),
        (l2(upper_errors=()), "inconclusive", "fewer than 3", 1.0, {}),
        (l2(upper_errors=(0.0, 0.0)), "inconclusive", "fewer than 3", 1.0, {}),
        (l2(finite=False, upper_errors=(0.1, 0.05)), "inconclusive", "not finite", 1.0, {}),
        (l2(finite=False, upper_errors=(0.0, 0.0)), "inconclusive", "not finite", 1.0, {}),
        (l2(collapsed=True, upper_errors=(0.1, 0.05)), "fails", "eps' = 0", 0.0, {}),
        (l2(collapsed=True, upper_errors=()), "fails", "eps' = 0", 0.0, {}),
        # a zero upper grid overrides the means' verdict, a collapse's p_fail of 0 included
        (l2(collapsed=True, upper_errors=(0.0, 0.0)), "holds", "zero on the upper grid", 0.0, {}),
        (l2(collapsed=True, upper_errors=(0.0,) * 4), "holds", "zero on the upper grid", 0.0, {}),
        (l2(finite=False, upper_errors=(0.0,) * 4), "holds", "zero on the upper grid", 1.0, {}),
        (l2(upper_errors=(0.0,) * 4), "holds", "zero on the upper grid", 1.0, {}),
        (l2(upper_errors=(0.1, 0.0, 0.0, 0.0)), "inconclusive", None, 1.0, {}),
        (l2(finite=False, upper_errors=(0.1, 0.0, 0.0, 0.0)), "inconclusive", "not finite", 1.0, {}),
        (l2(collapsed=True, upper_errors=(0.1, 0.0, 0.0, 0.0)), "fails", "eps' = 0", 0.0, {}),
        # the error decays: holds unless it levels off on a floor
        (l2(fit=DECAYS, last_local=-0.5), "holds", None, None, {"error_last_local_exponent": -0.5}),
        (
            l2(fit=DECAYS, floor=FLOOR, last_local=-0.1),
            "inconclusive",
            "levels off: e_n = e_inf + C n^-1/2 + D/n gives e_inf = 0.008 (CI [0.006, 0.01]), more than 0.25 of the "
            "error 0.02 at n = 160, whose last local exponent is -0.100",
            None,
            {"error_floor": 0.008, "error_floor_ci": [0.006, 0.01], "error_last_local_exponent": -0.1},
        ),
        (l2(fit=DECAYS, floor=(0.008, (-0.001, 0.01)), last_local=-0.1), "holds", None, None, None),  # CI reaches 0
        (l2(fit=DECAYS, floor=(0.004, (0.002, 0.006)), last_local=-0.1), "holds", None, None, None),  # small share
        (l2(fit=DECAYS, floor=FLOOR, last_local=-0.3), "holds", None, None, None),  # still steep at the end
        # the error does not vanish: fails when |<zeta_hat>| does (or reaches 0), else the premise is missed
        (l2(fit=FLAT), "fails", "does not vanish along the grid while |<zeta_hat>| does", None, {}),
        (
            l2(fit=FLAT, zeta=Exponent(-1.0, (-1.2, -0.8))),
            "fails",
            "while |<zeta_hat>| does",
            None,
            {"zeta_exponent": -1.0, "zeta_exponent_ci": [-1.2, -0.8]},
        ),
        (l2(fit=FLAT, zeta=Exponent(0.05, (-0.1, 0.2))), "inconclusive", "premise", 1.0, None),
        (l2(fit=err(-0.05, 0.05, exact=True), zeta=Exponent(0.05, (-0.1, 0.2))), "inconclusive", "premise", 1.0, None),
        (l2(fit=ACROSS), "inconclusive", "CI (-0.3, 0.1) straddles -0.1", None, {}),
        # p_fail: 0/1 on exact values, a t-test otherwise (0.5 at the threshold), 1 when se = 0
        (l2(fit=err(-0.7, -0.3, exact=True)), "holds", None, 1.0, None),
        (l2(fit=err(-0.05, 0.05, exact=True)), "fails", "does not vanish", 0.0, None),
        (l2(fit=err(-0.3, 0.1, exact=True)), "inconclusive", "straddles", 1.0, None),
        (l2(fit=err(-0.7, -0.3, exact=True), floor=FLOOR, last_local=-0.1), "inconclusive", "levels off", 1.0, None),
        (l2(fit=err(-0.3, 0.1, se=0.1)), "inconclusive", "straddles", 0.5, None),
        (l2(fit=err(-0.05, 0.05, se=0.0)), "fails", "does not vanish", 1.0, None),
    ],
)
def test_decide_lemma2(inputs, verdict, reason, p_fail, notes):
    d = decide_lemma2(**inputs)
    assert d.verdict == verdict
    if reason is None:
        assert d.reason is None
    else:
        assert reason in d.reason
    if p_fail is not None:
        assert d.p_fail == pytest.approx(p_fail)
    elif verdict == "fails":
        assert d.p_fail < 0.01
    elif verdict == "holds":
        assert d.p_fail > 0.99
    if notes is not None:
        assert dict(d.notes) == notes


# -------------------------------------------------------------------------- lemma 1 constant
@pytest.mark.parametrize(
    "limit, half_width, kc1, matches",
    [
        (2.09, 0.01, 2.0, True),  # within 5%
        (2.2, 0.01, 2.0, False),
        (2.2, 0.25, 2.0, True),  # within its CI
        (1.8, 0.25, 2.0, True),
        (1.7, 0.25, 2.0, False),
        (5e-13, 0.0, 0.0, True),  # k C1 = 0: within rounding
        (1e-9, 0.0, 0.0, False),
        (NAN, 0.1, 2.0, False),
    ],
)
def test_limit_matches_kc1(limit, half_width, kc1, matches):
    assert limit_matches_kc1(limit, half_width, kc1) is matches


def ext(n2_mean, converged, levelled=False, kc1=1.0):
    return ConstantExtension(kc1, 4096, n2_mean, converged, levelled)


@pytest.mark.parametrize(
    "limit_matches, extension, verdict, reason",
    [
        (True, None, "holds", None),
        (False, None, "fails", None),
        (None, None, "inconclusive", "fewer than 3 finite points to extrapolate"),
        # the extended grid, when there is one, decides
        (None, ext(1.04, True), "holds", None),
        (None, ext(0.96, True), "holds", None),
        (None, ext(21.0, True, kc1=20.0), "holds", None),  # 5% exactly is within
        (True, ext(1.06, True), "fails", "n^2 <zeta_hat> = 1.06 at n=4096 is not within 5% of k*C1"),
        (None, ext(0.94, True, levelled=True), "fails", "not within 5% of k*C1"),  # converged: the 5% rule
        (None, ext(1.04, True, levelled=True), "holds", None),
        (True, ext(1.5, False, levelled=True, kc1=2.0), "fails", "levels off at 1.5 (within 1%"),
        (False, ext(2.02, False, levelled=True, kc1=2.0), "inconclusive", "up to n=4096"),  # levelled at k C1
        (True, ext(1.5, False), "inconclusive", "not within 10% of its first-order prediction up to n=4096"),
    ],
)
def test_decide_lemma1_constant(limit_matches, extension, verdict, reason):
    d = decide_lemma1_constant(limit_matches, extension)
    assert d.verdict == verdict
    if reason is None:
        assert d.reason is None
    else:
        assert reason in d.reason
