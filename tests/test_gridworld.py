import pathlib

import numpy as np
import pytest

from verify.claims.experiments import property_share
from zeta_theory.rl import gridworld as gw
from zeta_theory.rl.planning import policy_iteration

REPLICATION = pathlib.Path(__file__).parent / "data" / "replication_instance.npz"


@pytest.fixture
def replication_path():
    return REPLICATION


def test_replication_instance_value(replication_path):
    m = gw.load_instance(replication_path)
    res = policy_iteration(m.T, m.r, 0.95)
    assert round(float(res.V[m.start]), 2) == 12.74
    assert gw.most_likely_path(m, res.policy) == [0, 5, 10, 15, 16, 17, 18, 19, 14]
    assert gw.has_property(m, 0.95)


def test_replication_instance_is_swapped_reading(replication_path):
    rep = gw.row_entropy_report(gw.load_instance(replication_path))
    assert rep["measured_mean_entropy_noisy"] > rep["measured_mean_entropy_other"]


def test_layout_and_neighbours():
    assert gw.reachable(0) == [0, 5, 1]
    assert sorted(gw.reachable(12)) == [7, 11, 12, 13, 17]
    assert gw.intended(0, 0) == 0  # up into the wall
    assert gw.intended(0, 1) == 5 and gw.intended(0, 3) == 1 and gw.intended(7, 4) == 7
    R = gw.grid_rewards()
    assert R[14] == 1 and all(R[s] == -0.1 for s in gw.NEGATIVE) and R.sum() == pytest.approx(0.6)


@pytest.mark.parametrize("reading", ["literal", "swapped"])
def test_transitions_structure(reading):
    T = gw.grid_transitions(np.random.default_rng(7), reading=reading)
    assert np.allclose(T.sum(-1), 1)
    for s in range(25):
        allowed = set(gw.reachable(s))
        for a in range(5):
            support = set(np.nonzero(T[s, a])[0])
            assert support <= allowed
            assert np.argmax(T[s, a]) == gw.intended(s, a)


def test_readings_entropy_order():
    lit = gw.row_entropy_report(gw.make_gridworld(1, reading="literal"))
    swp = gw.row_entropy_report(gw.make_gridworld(1, reading="swapped"))
    assert lit["measured_mean_entropy_noisy"] < lit["measured_mean_entropy_other"]
    assert swp["measured_mean_entropy_noisy"] > swp["measured_mean_entropy_other"]


def test_instance_seed_determinism_and_meta():
    a = gw.make_gridworld(11)
    b = gw.make_gridworld(11)
    c = gw.make_gridworld(12)
    assert np.array_equal(a.T, b.T) and not np.array_equal(a.T, c.T)
    assert a.meta["instance_seed"] == 11 and a.meta["reading"] == gw.DEFAULT_READING


def test_default_instance_has_property_and_is_first():
    m = gw.make_gridworld()
    assert gw.has_property(m)
    assert gw.find_instance_seed(0, gw.DEFAULT_READING) == gw.DEFAULT_INSTANCE_SEED


def test_property_share_ci():
    ps = property_share(60, reading="swapped")
    assert ps.n == 60 and 0 <= ps.low <= ps.share <= ps.high <= 1
    direct = sum(gw.has_property(gw.make_gridworld(i)) for i in range(60))
    assert ps.count == direct
    w = property_share(60, reading="swapped", method="wilson")
    assert w.count == ps.count and w.method == "wilson"


def test_derangement_and_changes():
    rng = np.random.default_rng(0)
    for _ in range(50):
        p = gw.derangement(5, rng)
        assert sorted(p) == list(range(5)) and not (p == np.arange(5)).any()
    m = gw.make_gridworld()
    T1, states = gw.change_one_path_state(m, np.random.default_rng(3))
    assert len(states) == 1
    s = states[0]
    path = gw.most_likely_path(m, policy_iteration(m.T, m.r, 0.95).policy)
    assert s in path and s != gw.GOAL
    others = [x for x in range(25) if x != s]
    assert np.array_equal(T1[others], m.T[others])
    # rows permuted among actions with no fixed point
    for a in range(5):
        matches = [b for b in range(5) if np.array_equal(T1[s, a], m.T[s, b])]
        assert matches and a not in matches
    T2, all_states = gw.change_all_path_states(m, np.random.default_rng(3))
    assert set(all_states) == set(path) - {gw.GOAL}
    for x in all_states:
        assert not any(np.array_equal(T2[x, a], m.T[x, a]) for a in range(5))


def test_bad_input():
    with pytest.raises(ValueError, match="reading="):
        gw.make_gridworld(0, reading="other")
    with pytest.raises(ValueError, match="instance_seed="):
        gw.make_gridworld(-1)
    with pytest.raises(ValueError, match="n="):
        gw.derangement(1)


def test_load_instance_errors(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, T=np.full((2, 1, 2), 0.7), R=np.zeros(2))
    with pytest.raises(ValueError, match="rows summing to 1"):
        gw.load_instance(bad)
    missing = tmp_path / "missing.npz"
    np.savez(missing, T=np.full((2, 1, 2), 0.5))
    with pytest.raises(ValueError, match="'T' and 'R'"):
        gw.load_instance(missing)
    with pytest.raises(ValueError, match="readable"):
        gw.load_instance(tmp_path / "nope.npz")


@pytest.mark.slow
def test_property_share_large():
    ps = property_share(1000, reading="swapped")
    assert 0 < ps.share < 0.1
