"""The faster paths of ``zeta-verify experiments``: the bootstrap bands by a count matrix, the
performance profile's counts in one comparison, the beta quantiles without scipy.stats, the task
store's document converted once, scipy.stats imported on first use. Each against the computation it
replaces."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import beta

from verify.claims.experiments import _clopper_pearson
from verify.figures.experiments import (
    _count_at_most,
    _resample_means,
    _row_quantiles,
    bootstrap_band,
    bootstrap_bands,
    performance_profile,
)
from verify.running.store import TaskStore, payload_checksum
from verify.stats import _LazyModule

curves = st.integers(1, 6).flatmap(
    lambda runs: st.integers(1, 7).flatmap(
        lambda k: st.lists(st.floats(0.0, 1e3, allow_nan=False), min_size=runs * k, max_size=runs * k).map(
            lambda v: np.reshape(v, (runs, k))
        )
    )
)


@settings(max_examples=40, deadline=None)
@given(x=curves, resamples=st.integers(1, 50), seed=st.integers(0, 2**32 - 1))
def test_resample_means_are_the_gathered_means(x, resamples, seed):
    idx = np.random.default_rng(seed).integers(0, x.shape[0], size=(resamples, x.shape[0]))
    np.testing.assert_allclose(_resample_means(x, resamples, seed), x[idx].mean(axis=1).T, rtol=1e-12, atol=1e-12)


def test_resample_means_saboteur_another_draw_differs():
    x = np.random.default_rng(1).gamma(2.0, size=(20, 30))
    idx = np.random.default_rng(1).integers(0, 20, size=(200, 20))  # another seed: other resamples
    assert not np.allclose(_resample_means(x, 200, 0), x[idx].mean(axis=1).T)


def test_bootstrap_band_as_before():
    x = np.random.default_rng(3).gamma(2.0, size=(20, 301))
    idx = np.random.default_rng(0).integers(0, 20, size=(2000, 20))
    low, high = np.quantile(x[idx].mean(axis=1), [0.025, 0.975], axis=0)
    m, lo, hi = bootstrap_band(x)
    np.testing.assert_allclose(lo, low, rtol=1e-13)
    np.testing.assert_allclose(hi, high, rtol=1e-13)
    np.testing.assert_array_equal(m, x.mean(axis=0))


@settings(max_examples=40, deadline=None)
@given(
    rows=st.lists(
        st.lists(st.sampled_from([0.0, 0.01, 0.02, 0.05, 0.1, np.nan]), min_size=1, max_size=5), min_size=1, max_size=5
    ).filter(lambda r: len({len(x) for x in r}) == 1)
)
def test_count_at_most_is_searchsorted(rows):
    r = np.sort(np.asarray(rows, dtype=float), axis=1)
    t = np.linspace(0.0, 0.1, 11)
    expected = np.stack([np.searchsorted(row, t, side="right") for row in r])
    np.testing.assert_array_equal(_count_at_most(r, t), expected)


def test_performance_profile_as_before():
    x = np.random.default_rng(5).exponential(0.03, size=20)
    x[:3] = 0.0
    taus = np.linspace(0.0, 0.1, 201)
    rng = np.random.default_rng(0)
    xs = np.sort(x[rng.integers(x.size, size=(1000, x.size))], axis=1)
    reps = np.stack([np.searchsorted(row, taus, side="right") for row in xs]) / x.size
    lo, hi = np.quantile(reps, [0.025, 0.975], axis=0)
    _share, plo, phi = performance_profile(x, taus)
    np.testing.assert_array_equal(plo, lo)
    np.testing.assert_array_equal(phi, hi)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 500), data=st.data(), conf=st.sampled_from([0.5, 0.9, 0.95, 0.99]))
def test_clopper_pearson_is_beta_ppf(n, data, conf):
    k = data.draw(st.integers(0, n))
    a = 1 - conf
    lo = 0.0 if k == 0 else float(beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a / 2, k + 1, n - k))
    assert _clopper_pearson(k, n, conf) == (lo, hi)


def test_task_file_bytes_and_checksum(tmp_path):
    store = TaskStore(tmp_path, "demo")
    result = {"curve": np.arange(4.0), "inf": float("inf"), "n": np.int64(3), "t": (1, 2)}
    path = store.save("k", {"a": 1.5}, result)
    doc = json.loads(path.read_text())
    assert doc["checksum"] == payload_checksum(
        {k: doc[k] for k in ("format", "zeta_theory", "kind", "settings", "result")}
    )
    assert doc["result"] == {"curve": [0.0, 1.0, 2.0, 3.0], "inf": "inf", "n": 3, "t": [1, 2]}
    assert store.load("k", {"a": 1.5}) == doc["result"]
    path.write_text(path.read_text().replace("3.0", "4.0"))  # saboteur: an edited file is refused
    assert store.load("k", {"a": 1.5}) is None


def test_lazy_module_imports_on_first_read():
    lazy = _LazyModule("json")
    assert lazy.dumps([1]) == "[1]"
    with pytest.raises(AttributeError):
        _ = lazy.no_such_name


@pytest.mark.full
def test_experiments_command_imports_no_scipy_stats():
    code = (
        "import sys, verify.cli.experiments, verify.claims.registry as r; r.all_claims(); "
        "print('scipy.stats' in sys.modules, 'statsmodels' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert out.split() == ["False", "False"]


@settings(max_examples=60, deadline=None)
@given(
    rows=st.integers(1, 5).flatmap(
        lambda r: st.integers(1, 40).flatmap(
            lambda n: st.lists(
                st.one_of(st.sampled_from([0.0, 1.0, 1.0, 2.5, np.nan, np.inf]), st.floats(-1e6, 1e6)),
                min_size=r * n,
                max_size=r * n,
            ).map(lambda v: np.reshape(v, (r, n)))
        )
    ),
    qs=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=3),
)
def test_row_quantiles_are_numpys(rows, qs):
    with np.errstate(invalid="ignore"):  # inf - inf inside numpy's interpolation, as in ours
        expected = np.quantile(rows, qs, axis=1)
        got = _row_quantiles(rows, qs)
    np.testing.assert_array_equal(got, expected)


def test_row_quantiles_saboteur_the_other_end_differs():
    x = np.random.default_rng(2).normal(size=(3, 2000))
    assert not np.array_equal(_row_quantiles(x, [0.025]), np.quantile(x, [0.975], axis=1))
    np.testing.assert_array_equal(_row_quantiles(x, [0.025, 0.975]), np.quantile(x, [0.025, 0.975], axis=1))


def test_bands_of_several_curves_at_once_are_each_alone():
    rng = np.random.default_rng(4)
    curves = [
        rng.gamma(2.0, size=(20, 31)),
        rng.gamma(2.0, size=(20, 7)),
        rng.gamma(1.0, size=(5, 31)),
        np.ones((1, 4)),
    ]
    together = bootstrap_bands(curves, value_range=(0.0, 3.0), resamples=500)
    for x, (m, lo, hi) in zip(curves, together):
        m1, lo1, hi1 = bootstrap_band(x, value_range=(0.0, 3.0), resamples=500)
        np.testing.assert_array_equal(m, m1)
        np.testing.assert_allclose(lo, lo1, rtol=1e-13)
        np.testing.assert_allclose(hi, hi1, rtol=1e-13)
    assert not np.allclose(together[0][1], together[0][2])  # saboteur: a band has width
    with pytest.raises(ValueError, match=r"per_run has shape \(3,\)"):
        bootstrap_bands([np.ones((2, 2)), np.zeros(3)])
