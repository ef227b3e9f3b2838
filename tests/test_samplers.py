"""Samplers: exact enumeration against the core's exact moments, marginal closed forms against
enumeration, Monte-Carlo against exact within its standard errors, reproducibility."""

import math

import numpy as np
import pytest
from hypothesis import given, settings

import zeta_theory as zt
from verify.cases import Budget, Case
from verify.samplers import (
    SampleCache,
    compositions,
    dirichlet_marginal,
    exact_sample,
    mc_sample,
    support_enumeration_size,
)
from verify.stats import mean, var_ratio, variance
from verify.strategies import priors, probability_vectors, sizes
from zeta_theory.reference import PredictOnlyDirichlet as PlainDirichlet

CASES = [
    Case("u3", p=(1 / 3, 1 / 3, 1 / 3), prior=1.0, k=2, n=(9,)),
    Case("sk", p=(0.7, 0.2, 0.1), prior=0.5, k=3, n=(12,)),
    Case("sparse", p=(0.6, 0.4, 0.0), prior=0.1, k=2, n=(10,)),
    Case("vec", p=(0.5, 0.25, 0.25), prior=(0.2, 1.0, 2.0), k=4, n=(11,)),
    Case("nd", p=(0.97, 0.03), prior=0.5, k=1, n=(6,)),
]


def test_compositions_count_and_sum():
    for m, S in [(0, 1), (5, 1), (4, 3), (7, 4)]:
        c = compositions(m, S)
        assert len(c) == math.comb(m + S - 1, S - 1)
        assert (c.sum(1) == m).all() and (c >= 0).all()
        assert len({tuple(r) for r in c}) == len(c)


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_exact_sample_matches_core_exact_moments(case):
    n = case.n[0]
    s = exact_sample(case, n)
    m = zt.moments(case.p, n, case.k, case.get_learner())
    assert s.size == m.enumeration_size == support_enumeration_size(case.p, n, case.k)
    assert math.isclose(s.w.sum(), 1.0, rel_tol=1e-12)
    for ours, core in [
        (mean(s.zeta_hat, s.w).value, m.mean_zeta_hat),
        (variance(s.zeta_hat, s.w).value, m.var_zeta_hat),
        (mean(s.nu, s.w).value, m.mean_nu),
        (variance(s.cv, s.w).value, m.var_cv),
        (mean(s.cv, s.w).value, m.mean_cv),
        (mean(s.l1, s.w).value, m.mean_l1_error),
    ]:
        assert ours == pytest.approx(core, rel=1e-9, abs=1e-13)


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_dirichlet_marginal_matches_enumeration(case):
    n = case.n[0]
    mm = dirichlet_marginal(case.p, case.prior_vector, n, case.k)
    m = zt.moments(case.p, n, case.k, case.get_learner())
    assert mm.mean_zeta_hat == pytest.approx(m.mean_zeta_hat, rel=1e-9, abs=1e-14)
    assert mm.mean_cv == pytest.approx(m.mean_cv, rel=1e-10)
    assert mm.mean_l1_error == pytest.approx(m.mean_l1_error, rel=1e-9)
    assert 0 <= mm.ks_normal <= 1


def test_generic_learner_exact_matches_dirichlet():
    c1 = Case("a", p=(0.5, 0.3, 0.2), prior=0.7, k=2, n=(8,))
    c2 = Case("a", p=(0.5, 0.3, 0.2), prior=0.7, k=2, n=(8,), learner=PlainDirichlet(0.7))
    assert not c2.is_dirichlet and c1.is_dirichlet
    s1, s2 = exact_sample(c1, 8), exact_sample(c2, 8)
    np.testing.assert_allclose(s1.zeta_hat, s2.zeta_hat, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(s1.nu, s2.nu, rtol=1e-10, atol=1e-13)


@pytest.mark.parametrize("case", CASES[:4], ids=lambda c: c.name)
def test_mc_agrees_with_exact_within_standard_errors(case):
    n = case.n[0]
    ex = exact_sample(case, n)
    mc = mc_sample(case, n, 100_000, np.random.default_rng(7))
    assert mc.method == "mc" and mc.w is None and mc.size == 100_000
    for name in ("zeta_hat", "cv", "nu", "l1"):
        e = mean(getattr(ex, name), ex.w).value
        m = mean(getattr(mc, name), None)
        assert abs(m.value - e) <= 4.5 * m.se + 1e-12, name
    e = variance(ex.zeta_hat, ex.w).value
    v = variance(mc.zeta_hat, None)
    assert abs(v.value - e) <= 4.5 * v.se
    for x, fac in (("cv", 1.0), ("zeta_hat", 2.0)):
        re = var_ratio(getattr(ex, x), ex.nu, ex.w, fac).value
        rm = var_ratio(getattr(mc, x), mc.nu, None, fac)
        assert abs(rm.value - re) <= 4.5 * rm.se


def test_mc_standard_errors_are_calibrated():
    """Over independent seeds the z-scores of the MC mean against exact look standard normal."""
    case = CASES[1]
    n = case.n[0]
    e = mean(exact_sample(case, n).zeta_hat, exact_sample(case, n).w).value
    zs = []
    for seed in range(40):
        m = mean(mc_sample(case, n, 4000, np.random.default_rng(seed)).zeta_hat, None)
        zs.append((m.value - e) / m.se)
    zs = np.array(zs)
    assert abs(zs.mean()) < 0.6 and 0.6 < zs.std() < 1.5


def test_mc_reproducible_and_seed_dependent():
    case = CASES[0]
    a = mc_sample(case, 9, 5000, np.random.default_rng(3))
    b = mc_sample(case, 9, 5000, np.random.default_rng(3))
    c = mc_sample(case, 9, 5000, np.random.default_rng(4))
    np.testing.assert_array_equal(a.zeta_hat, b.zeta_hat)
    assert not np.array_equal(a.zeta_hat, c.zeta_hat)


def test_mc_chunking_does_not_change_the_draws_count():
    s = mc_sample(CASES[0], 9, 2500, np.random.default_rng(0), chunk=1000)
    assert len(s.zeta_hat) == 2500 and len(s.nu) == 2500


def test_automatic_choice_is_recorded():
    case = Case("c", p=(0.5, 0.3, 0.2), prior=1.0, k=2, n=(8, 200))
    small = Budget("t", mc_replicates=1000, max_enumeration=5000, search_examples=0)
    cache = SampleCache(case, small, 0)
    assert cache.get(8).method == "exact" and cache.method(8) == "exact"
    assert cache.get(200).method == "mc" and cache.get(200).size == 1000


def test_cache_samples_do_not_depend_on_access_order():
    case = Case("c", p=(0.5, 0.3, 0.2), prior=1.0, k=2, n=(30, 60))
    b = Budget("t", mc_replicates=500, max_enumeration=0, search_examples=0)
    c1, c2 = SampleCache(case, b, 11), SampleCache(case, b, 11)
    x = c1.get(60).zeta_hat
    c2.get(30)
    np.testing.assert_array_equal(x, c2.get(60).zeta_hat)


@settings(max_examples=25, deadline=None)
@given(
    p=probability_vectors(min_size=2, max_size=3),
    snk=sizes(max_successors=3, min_n=3, max_n=14, max_k=4),
    prior=priors(allow_zero=False, max_value=3.0),
)
def test_marginal_mean_equals_enumeration_everywhere(p, snk, prior):
    _, n, k = snk
    mm = dirichlet_marginal(p, np.full(len(p), prior), n, k)
    m = zt.moments(p, n, k, zt.DirichletLearner(prior))
    assert mm.mean_zeta_hat == pytest.approx(m.mean_zeta_hat, rel=1e-7, abs=1e-12)
    assert mm.mean_l1_error == pytest.approx(m.mean_l1_error, rel=1e-7, abs=1e-12)
