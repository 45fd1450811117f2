"""Tests of the limit bisection and cache (rovsim.physics.limits) and of the quasi-static references (rovsim.physics.statics).

Truths used: re-simulation of the final bracket; the thesis's closed-form
App. B balances (rovsim.model.mechanics) for the LP; the LP force balance (no
pymunk) for the pymunk limits at creep speed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rovsim.io.mission import MissionError
from rovsim.physics import limits as lm
from rovsim.physics.physics import Obstacle, PhysicsSettings, rover_model, simulate_crossing
from rovsim.physics.statics import app_b_limits, static_limit, threshold_limit, threshold_margin
from rovsim.sim.traversability import Traversability


@pytest.fixture(autouse=True)
def _fresh_cache():
    lm.clear_cache()
    yield
    lm.clear_cache()


def test_bracket_contains_the_switch_and_a_rerun_is_identical(mission, table43):
    tol = 4e-3  # coarse: about 8 crossings
    res = lm.crossing_limit(table43, mission, "bump", tol=tol)
    assert res.bounded and res.hi - res.lo <= tol and res.limit == res.lo
    m = rover_model(table43, mission)
    # re-simulate both ends of the final bracket: the switch lies between them
    assert simulate_crossing(m, Obstacle("bump", res.lo)).outcome == "success"
    above = simulate_crossing(m, Obstacle("bump", res.hi)).outcome
    assert above != "success" and above == res.hi_outcome
    # every size tried below lo crossed... and every size tried above hi failed
    assert all(o == "success" for s, o in res.evaluations if s <= res.lo)
    assert all(o != "success" for s, o in res.evaluations if s >= res.hi)
    lm.clear_cache()
    again = lm.crossing_limit(table43, mission, "bump", tol=tol)
    assert again == res  # same evaluations, same floats, same key


def test_scan_finds_the_first_failure_of_a_non_monotone_switch(mission, table43):
    # At its nominal 1.435 m/s the Table 4.3 rover hops over round rocks, and
    # whether it lands on its wheels or its body is not monotone in the rock's
    # size.  Truth: an independent grid (6 mm, not a multiple of the scan's
    # d_w/40 = 10.8 mm step) from 6 mm up to the scanned limit: every rock on it
    # is crossed, so the limit is a size below which the rover never failed.
    tol = 4e-3
    res = lm.crossing_limit(table43, mission, "rock", tol=tol)
    assert res.bounded and res.scan_step == pytest.approx(table43.d_w / 40, rel=1e-12)
    m = rover_model(table43, mission)
    for y in np.arange(0.006, res.lo, 0.006):
        assert simulate_crossing(m, Obstacle("rock", float(y))).outcome == "success", y
    assert simulate_crossing(m, Obstacle("rock", res.hi)).outcome == res.hi_outcome != "success"
    # the plain bracket growth (assumes a single switch) can only report the same or a larger size
    plain = lm.crossing_limit(table43, mission, "rock", tol=tol, scan_step=None)
    assert plain.scan_step is None and plain.limit >= res.limit - tol


def test_cache_memory_and_disk(mission, table43, tmp_path, monkeypatch):
    tol = 8e-3
    first = lm.crossing_limit(table43, mission, "ditch", tol=tol, cache_dir=tmp_path)
    files = list(tmp_path.glob("physics-limit-*.json"))
    assert len(files) == 1

    def boom(*a, **k):
        raise AssertionError("simulated although cached")

    monkeypatch.setattr(lm, "simulate_crossing", boom)
    assert lm.crossing_limit(table43, mission, "ditch", tol=tol) is first  # in-memory LRU
    lm.clear_cache()
    assert lm.crossing_limit(table43, mission, "ditch", tol=tol, cache_dir=tmp_path) == first  # from disk
    # a different setting is a different key: it must simulate
    with pytest.raises(AssertionError, match="cached"):
        lm.crossing_limit(table43, mission, "ditch", tol=tol, cache_dir=tmp_path, obstacle_friction=0.4)


def test_physics_traversability(mission, table43):
    tol = 8e-3
    trav = lm.physics_traversability(table43, mission, tol=tol)
    assert isinstance(trav, Traversability) and trav.source == "physics"
    assert trav.rock_limit is not None and trav.rock_or_bump_limit == trav.rock_limit
    assert (trav.theta_up, trav.theta_dn) == (table43.theta_up, table43.theta_dn)
    # the same numbers as the individual limits (served from the cache)
    assert trav.bump_limit == lm.crossing_limit(table43, mission, "bump", tol=tol).limit
    assert trav.ditch_limit == lm.crossing_limit(table43, mission, "ditch", tol=tol).limit


def test_physics_traversability_second_call_is_free(mission, table43, monkeypatch):
    # the traversal engine calls this once per run or replicate: a repeated call
    # must neither simulate nor even rebuild the rover model
    tol = 8e-3
    first = lm.physics_traversability(table43, mission, tol=tol)

    def boom(*a, **k):
        raise AssertionError("recomputed although memoised")

    monkeypatch.setattr(lm, "simulate_crossing", boom)
    monkeypatch.setattr(lm, "rover_model", boom)
    assert lm.physics_traversability(table43, mission, tol=tol) is first
    # other settings are another entry, and need the model again
    with pytest.raises(AssertionError, match="memoised"):
        lm.physics_traversability(table43, mission, tol=tol, obstacle_friction=0.4)


def test_limit_input_errors(mission, table43):
    with pytest.raises(MissionError, match="shape"):
        lm.crossing_limit(table43, mission, "flat")
    with pytest.raises(MissionError, match="tol"):
        lm.crossing_limit(table43, mission, "bump", tol=-1.0)
    with pytest.raises(MissionError, match="lo/hi"):
        lm.crossing_limit(table43, mission, "bump", lo=0.2, hi=0.1)
    with pytest.raises(MissionError, match="scan_step"):
        lm.crossing_limit(table43, mission, "bump", scan_step=-0.01)


# ----------------------------------------------------------------------------
# The quasi-static references
# ----------------------------------------------------------------------------
def test_lp_reproduces_the_closed_form_app_b_limits(mission, table43):
    # With the whole rover's CoG at the design's CoG, the resistances at the
    # contact points and no cap on the soil friction, the LP is the thesis's
    # balance (B.21-B.27 corrected, B.44-B.50).  Both sides bisect to 1e-5 m;
    # App. B's binding constraints are the rear tractions for this design.
    ref = app_b_limits(table43, mission)
    assert (ref.h_binding, ref.L_binding) == ("bump_rear_traction", "ditch_rear_traction")
    m = rover_model(table43, mission, PhysicsSettings(cog="total", soil_mu_cap=100.0))
    assert threshold_limit(m, "bump", "rear", resistance_at="contact", tol=1e-6) == pytest.approx(ref.h_star, abs=2e-5)
    assert threshold_limit(m, "ditch", "rear", resistance_at="contact", tol=1e-6) == pytest.approx(ref.L_star, abs=2e-5)


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mu=st.floats(0.3, 0.9))
def test_lp_margin_changes_sign_at_its_limit(mission, table43, mu):
    m = rover_model(table43, mission, PhysicsSettings(obstacle_friction=mu))
    lim = threshold_limit(m, "bump", "rear", tol=1e-6)
    assert 0 < lim < m.d_w
    assert threshold_margin(m, "bump", "rear", lim - 1e-5) >= 0.0
    assert threshold_margin(m, "bump", "rear", lim + 1e-5) < 0.0


@pytest.mark.parametrize("shape,delta", [("bump", 3e-3), ("rock", 3e-3), ("ditch", 4e-3)])
def test_creep_speed_limits_agree_with_the_static_force_balance(mission, table43, shape, delta):
    # The LP (rovsim.physics.statics, no pymunk) solves the static balance of the
    # same rover at App. B's threshold point.  At the creep speed (1 cm/s) the
    # pymunk rover crosses just below that limit and fails just above it.
    # Tolerance: the kinetic energy at 1 cm/s is worth v^2/2g = 0.01 mm of
    # height, the contact slop is 2 mm, the stall test needs 0.5 mm of progress
    # per second; a ditch near its limit (L -> d_w, contact angle ~12 deg) is
    # ~2x more sensitive to the contact overlap: 3 mm, and 4 mm for ditches.
    m = rover_model(table43, mission)
    ref = static_limit(m, shape, tol=1e-5)
    assert ref.binding == "rear"  # the rear axle's climb limits all three for this design
    s = PhysicsSettings(speed="creep", dt=1.0 / 120.0)
    assert simulate_crossing(m, Obstacle(shape, ref.limit - delta), s).outcome == "success"
    assert simulate_crossing(m, Obstacle(shape, ref.limit + delta), s).outcome != "success"
    assert math.isfinite(ref.limit)


@pytest.mark.parametrize("cap_fraction", [0.35, 0.75])
def test_torque_capped_creep_limit_agrees_with_the_static_force_balance(mission, table43, cap_fraction):
    # With a motor torque cap below what the climb needs, the LP's torque rows
    # |F| r <= tau bind.  The pymunk rover must then stall just above the LP
    # limit and cross just below it: a wheel held back by its cap may not
    # shed its rolling resistance and crawl on (the resistance's smoothing band
    # lies inside what the stall test calls a stall).  Tolerance 3 mm as in the
    # uncapped test above.
    m = rover_model(table43, mission)
    cap = cap_fraction * m.r * m.weight / 2.0  # [N m] per axle, a fraction of r W / 2
    ref = static_limit(m, "bump", torque_cap=cap, tol=1e-5)
    assert 0.01 < ref.limit < static_limit(m, "bump", tol=1e-5).limit  # the cap binds
    s = PhysicsSettings(speed="creep", dt=1.0 / 120.0, torque_cap=cap)
    assert simulate_crossing(m, Obstacle("bump", ref.limit - 3e-3), s).outcome == "success"
    assert simulate_crossing(m, Obstacle("bump", ref.limit + 3e-3), s).outcome == "stall"
