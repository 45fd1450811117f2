"""Immobilisation derived from the pymunk crossing model (rovsim/physics/immobilisation.py, [reliability]).

Truths used here:

* collapsed bounds (every range 0): every draw is the nominal soil and
  friction, so p(y) is a step at the nominal crossing limit Y0 found by the
  limit finder called directly (rovsim.physics.limits.crossing_limit), and
  p̄ = ∫_{Y0}^{y*} (c + y) e^{−sy} dy / ∫_0^{y*} (c + y) e^{−sy} dy by
  scipy quadrature, up to the one grid cell over which the interpolation
  spreads the step;
* the quadrature of mean_failure_probability against scipy.integrate.quad
  for a table whose p is exactly linear in y (no interpolation error);
* with bounds, p is non-decreasing, and 0 just below the smallest drawn
  limit: pymunk crossings of that size, run directly for every drawn
  condition, all succeed;
* the draws: seeded, inside the bounds, mean within 4 SE of the nominal
  (uniform on nominal ± Δ: variance Δ²/3).

pymunk runs are kept few (2-3 conditions, about 1 s in all); the limits are cached.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import integrate

import rovsim
from rovsim.io.mission import MissionError
from rovsim.model.evaluation import evaluate
from rovsim.physics.immobilisation import (GRID, FailureTable, crossing_failure_table, mean_failure_probability,
                                           sample_conditions)
from rovsim.physics.limits import crossing_limit
from rovsim.physics.physics import Obstacle, PhysicsSettings, rover_model, simulate_crossing

MARS = rovsim.load_mission("mars_viking1")
PHYS = {"reliability.immobilisation": "physics"}


def physics(**ranges):
    return MARS.replace(**PHYS, **{f"reliability.physics_{k}_range": v for k, v in ranges.items()})


def _density_ratio(lo, hi, y_star, s, c):
    """∫_lo^hi (c + y) e^{−sy} dy / ∫_0^{y*} (c + y) e^{−sy} dy by quadrature."""
    f = lambda y: (c + y) * math.exp(-s * y)
    return integrate.quad(f, lo, hi)[0] / integrate.quad(f, 0.0, y_star)[0]


# ----------------------------------------------------------------------------
# The mission section
# ----------------------------------------------------------------------------
def test_physics_option_loads_with_units_and_defaults_to_the_power_law():
    assert MARS.reliability.immobilisation == "power_law" and not MARS.reliability.active
    m = MARS.replace(**PHYS, **{"reliability.physics_cohesion_range": "200 Pa",
                                "reliability.physics_friction_angle_range": "5 deg",
                                "reliability.physics_obstacle_friction_range": 0.2, "reliability.physics_samples": 4})
    r = m.reliability
    assert r.active  # the physics p(y) is a failure mechanism of its own
    assert r.physics_cohesion_range == 200.0 and r.physics_friction_angle_range == pytest.approx(math.radians(5.0), rel=1e-15)
    assert (r.physics_obstacle_friction_range, r.physics_samples) == (0.2, 4)


@pytest.mark.parametrize("key, value, needle", [
    ("physics_cohesion_range", "1 MPa", "soil.cohesion"),  # c - Δc < 0 (c = 618 Pa)
    ("physics_friction_angle_range", "40 deg", "soil.friction_angle"),  # 30° - 40° < 0
    ("physics_obstacle_friction_range", 0.6, "constants.obstacle_friction"),  # 0.5 - 0.6 < 0
    ("physics_samples", 0, "integer >= 1"),
    ("physics_cohesion_range", "-1 Pa", ">= 0"),
])
def test_bad_bounds_get_the_loaders_clear_error(key, value, needle):
    with pytest.raises(MissionError) as exc:
        MARS.replace(**PHYS, **{f"reliability.{key}": value})
    text = str(exc.value)
    assert f"reliability.{key}" in text and needle in text  # names the field, the value's context and what is allowed


def test_unknown_immobilisation_form_is_refused():
    with pytest.raises(MissionError, match="reliability.immobilisation"):
        MARS.replace(**{"reliability.immobilisation": "lognormal"})


def test_bad_table_arguments_are_reported(table43):
    with pytest.raises(MissionError, match="shape") as exc:
        crossing_failure_table(table43, physics(), "slope", -1.0, 0, samples=1)
    assert "y_star" in str(exc.value)


# ----------------------------------------------------------------------------
# Draws
# ----------------------------------------------------------------------------
def test_conditions_are_seeded_inside_the_bounds_and_centred():
    m = physics(cohesion=300.0, friction_angle=math.radians(8.0), obstacle_friction=0.25)
    a, b = sample_conditions(m, 3000, 7), sample_conditions(m, 3000, 7)
    assert np.array_equal(a.cohesion, b.cohesion) and np.array_equal(a.obstacle_friction, b.obstacle_friction)
    assert not np.array_equal(a.cohesion, sample_conditions(m, 3000, 8).cohesion)
    for x, nominal, half in ((a.cohesion, MARS.soil.cohesion, 300.0), (a.friction_angle, MARS.soil.friction_angle, math.radians(8.0)),
                             (a.obstacle_friction, MARS.constants.obstacle_friction, 0.25)):
        assert np.all(np.abs(x - nominal) <= half)
        se = half / math.sqrt(3.0) / math.sqrt(x.size)  # uniform on nominal ± half: sd = half / sqrt(3)
        assert abs(x.mean() - nominal) <= 4.0 * se


# ----------------------------------------------------------------------------
# The table
# ----------------------------------------------------------------------------
def test_quadrature_of_a_linear_table_matches_scipy(table43):
    # p(y) = y / y* exactly (linear on the grid: interpolation is exact), so p̄ = ∫ (y/y*) w / ∫ w
    y_star, s, c = 0.3, 7.0, 0.5
    u = np.linspace(0.0, 1.0, GRID)
    cond = sample_conditions(physics(), 1, 0)
    t = FailureTable("bump", y_star, u, u.copy(), np.zeros(1), cond)
    f = lambda y: (c + y) * math.exp(-s * y)
    truth = integrate.quad(lambda y: (y / y_star) * f(y), 0.0, y_star)[0] / integrate.quad(f, 0.0, y_star)[0]
    # trapezoid on 2001 nodes over a smooth integrand: error ~ h^2/12 * max|g''| ~ 1e-8 here
    assert mean_failure_probability(t, s, c) == pytest.approx(truth, rel=1e-6)


def test_collapsed_bounds_give_a_step_at_the_nominal_limit(table43):
    m = physics()  # every range 0: each draw is the nominal soil and friction
    y0 = crossing_limit(table43, m, "bump").limit  # the limit finder itself, at the nominal conditions
    y_star = 1.3 * y0  # the step inside the crossed range
    t = crossing_failure_table(table43, m, "bump", y_star, 0, samples=2)
    assert np.allclose(t.limits, y0, rtol=0, atol=0)
    du = y_star / (GRID - 1)  # the interpolation spreads the step over one grid cell
    y = np.linspace(0.0, y_star, 400)
    p = t.probability(y)
    assert np.all(p[y <= y0 - du] == 0.0) and np.all(p[y >= y0 + du] == 1.0)
    assert np.all(np.diff(p) >= 0.0)
    assert t.probability(1.01 * y_star) == 0.0  # beyond y*: avoided, not crossed
    s, c = m.terrain.bump_s, table43.C + 2.0 * table43.b_w
    truth = _density_ratio(y0, y_star, y_star, s, c)
    smear = _density_ratio(y0 - du, y0 + du, y_star, s, c)  # the most the one-cell ramp can move p̄
    assert abs(mean_failure_probability(t, s, c) - truth) <= smear


def test_varied_friction_gives_a_monotone_probability_zero_below_every_limit(table43):
    m = physics(obstacle_friction=0.3, cohesion=300.0)
    t = crossing_failure_table(table43, m, "ditch", 0.8, 11, samples=3)
    assert np.all(np.diff(t.p) >= 0.0) and t.p[0] == 0.0
    lo, hi = t.limits.min(), t.limits.max()
    y = np.linspace(0.0, 0.8, 300)
    p = t.probability(y)
    du = 0.8 / (GRID - 1)
    assert np.all(p[y <= lo - du] == 0.0) and np.all(p[(y >= hi + du) & (y <= 0.8)] == 1.0)
    # independent of the table: pymunk crossings just below the smallest limit succeed under every drawn condition
    ev = evaluate(table43, m)
    for k in range(len(t.conditions)):
        mk = m.replace(reliability=type(m.reliability)(), **{"soil.cohesion": float(t.conditions.cohesion[k]),
                                                              "soil.friction_angle": float(t.conditions.friction_angle[k])})
        sk = dataclasses.replace(PhysicsSettings(), obstacle_friction=float(t.conditions.obstacle_friction[k]))
        r = simulate_crossing(rover_model(table43, mk, sk, evaluation=ev), Obstacle("ditch", 0.97 * lo), sk)
        assert r.outcome == "success", (k, r.outcome)
    # the same seed gives the same table (memoised)
    assert crossing_failure_table(table43, m, "ditch", 0.8, 11, samples=3) is t


def test_crossing_hazard_uses_the_physics_table(table43):
    from rovsim.physics.immobilisation import with_crossing_failure
    from rovsim.sim.mission.failure_model import crossing_hazard
    from rovsim.sim.traversability import Traversability

    m = physics(obstacle_friction=0.3).replace(**{"reliability.physics_samples": 2})
    with pytest.raises(MissionError, match="with_crossing_failure"):  # the sim layer cannot run pymunk itself
        crossing_hazard(table43, m)
    y0 = crossing_limit(table43, m, "bump").limit
    # the design's own h lies below every drawn physics limit (Table 4.3: h = 0.144 m, limits about 0.27 m),
    # so nothing it crosses fails: p̄ = 0 exactly
    h = crossing_hazard(table43, m, with_crossing_failure(table43, m))
    t = crossing_failure_table(table43, m, "bump", table43.h, int(m.reliability.physics_seed), samples=2)
    assert t.limits.min() > table43.h and h.bump == 0.0
    # with y* above the limits, p̄ is the table's mean, between the step bounds of the two limits
    trav = Traversability(table43.theta_up, table43.theta_dn, 1.3 * y0, table43.L, None, "analytic")
    hb = crossing_hazard(table43, m, with_crossing_failure(table43, m, trav)).bump
    tb = crossing_failure_table(table43, m, "bump", 1.3 * y0, int(m.reliability.physics_seed), samples=2)
    s, c = m.terrain.bump_s, table43.C + 2.0 * table43.b_w
    assert hb == mean_failure_probability(tb, s, c)
    lo, hi = tb.limits.min(), tb.limits.max()
    du = 1.3 * y0 / (GRID - 1)
    assert _density_ratio(hi + du, 1.3 * y0, 1.3 * y0, s, c) <= hb <= _density_ratio(max(lo - du, 0.0), 1.3 * y0, 1.3 * y0, s, c)


def test_run_with_the_physics_immobilisation(tmp_path):
    # rovsim run end to end: the tables are made per design above the sim layer and carried in run.json
    import json

    from rovsim.runtime.parallel import ExecutorOptions
    from rovsim.study.run import RunOptions, run_study

    m = MARS.replace(**PHYS, **{"tasks.n_paths": 2, "tasks.sites_per_path": 2, "terrain.bump_L": 0.05,
                                "terrain.ditch_L": 0.05, "reliability.physics_samples": 1,
                                "reliability.physics_obstacle_friction_range": 0.1})
    res = run_study(m, RunOptions(teams=(2,), replicates=3, starts=1, seed=1, figures=False, map_replicates=0),
                    out=tmp_path / "run", executor=ExecutorOptions(executor="serial", progress=False), progress=False)
    tr = res.teams[2].traversability
    assert tr is not None and tr.source == "analytic" and len(tr.crossing_failure) == 2
    design = res.teams[2].design.design
    t = crossing_failure_table(design, m, "bump", design.h, 0, samples=1)
    assert tr.crossing_failure[0] == mean_failure_probability(t, m.terrain.bump_s, design.C + 2.0 * design.b_w)
    doc = json.loads((tmp_path / "run" / "run.json").read_text(encoding="utf-8"))
    entry = next(e for e in doc["teams"] if e["team"] == 2)["simulation"]
    assert entry["traversability"]["crossing_failure"] == list(tr.crossing_failure)
    assert entry["reliability"]["n"] == 3
    assert "pymunk crossing fails" in (tmp_path / "run" / "summary.md").read_text(encoding="utf-8")
