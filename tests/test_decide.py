"""The verdict rules as pure functions: every branch of every ``decide_*`` function, from plain numbers
(no sampling, no cases)."""

import math

import pytest

from verify.checks import (
    Decision,
    FalseKnown,
    decide_grid,
    decide_lemma3,
    decide_variance_bound,
)
from verify.stats import Estimate

NAN, INF = math.nan, math.inf


def exact(v):
    return Estimate(v, 0.0, True)


def mc(v, se):
    return Estimate(v, se, False)


def test_decision_rejects_an_unknown_verdict():
    assert Decision("holds").p_fail == 1.0
    with pytest.raises(ValueError, match="verdict='maybe'"):
        Decision("maybe")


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
