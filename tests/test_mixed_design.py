"""The design search of mixed teams (rovsim.optimize.mixed, rovsim.planning.mixed; docs/mixed-teams.md).

Truths: two identical types split equally are the homogeneous team of the same total count (the same per-robot
cap, so the same design and the same plan); the homogeneous team's prediction (b) recomputed with the planner
directly; the optimizer's own result without warm starts (the search adds starts, so it can only be as fast or
faster); Table 3.2 feasibility by rovsim.evaluate for the homogeneous team; a scout-only team, which cannot core;
and the mass arithmetic of the shares, by hand.  Small settings (4 starts) keep each search to seconds on the
Mars mission; the numbers are compared with each other, never with stored values.
"""

from __future__ import annotations

import numpy as np
import pytest

from rovsim.io.loader import load_mission
from rovsim.io.mission_error import MissionError
from rovsim.io.team_types import RobotType
from rovsim.model.evaluation import evaluate
from rovsim.optimize.design import optimize_team
from rovsim.optimize.mixed import compositions, search_mixed, share_grid, type_fixed_mass, type_mission
from rovsim.planning.makespan import makespan_plan
from rovsim.planning.mixed import composition_plan, design_mixed_team
from rovsim.planning.predict import plan_estimate

MARS = load_mission("mars_viking1")
P = MARS.constants.payload_mass
FAST = dict(starts=4, seed=0, grid=2, refine=0, ladder=3)


def test_share_grid_and_compositions():
    assert share_grid((3,), 4) == [(1.0,)]
    g = share_grid((1, 2), 2)
    assert g[0] == pytest.approx((1 / 3, 2 / 3)) and sorted(g[1:]) == [(0.0, 1.0), (0.5, 0.5), (1.0, 0.0)]
    assert share_grid((2, 0, 2), 4)[0] == (0.5, 0.5)  # types with count 0 take no share
    assert len(share_grid((1, 1, 1), 2)) == 1 + 6  # the equal point and the 6 points of the 2-division triangle
    a, b = RobotType("a", P, ("core",), 0, 2), RobotType("b", 5.0, ("scout",), 1, 1)
    assert compositions((a, b)) == [(0, 1), (1, 1), (2, 1)]
    assert compositions((RobotType("a", P, ("core",), 0, 1),)) == [(1,)]


def test_type_mission_sets_payload_and_budget():
    s = RobotType("s", 5.0, ("scout",), 1, 1)
    m = type_mission(MARS, s, 100.0)
    assert m.constants.payload_mass == 5.0 and m.budget.mass_budget == 100.0
    k = MARS.constants
    assert type_fixed_mass(MARS, s) == pytest.approx(5.0 + k.electronics_mass + k.thermal_mass, rel=1e-15)


def test_two_identical_types_reproduce_the_homogeneous_team():
    a, b = RobotType("a", P, ("core",), 1, 2), RobotType("b", P, ("core",), 0, 1)
    res = design_mixed_team(MARS.replace(team_types=(a, b)), prune=False, **FAST)
    homog, split = res.result((2, 0)), res.result((1, 1))
    assert homog.feasible and split.feasible
    # the equal split gives each robot the cap B/2 of the homogeneous team of two: the same design, the same plan
    equal = split.points[0]
    assert equal.fractions == pytest.approx((0.5, 0.5))
    assert equal.time == homog.time
    assert split.time <= homog.time  # the search over shares includes that point
    v = homog.designs[0].design.eslv
    B = MARS.budget.mass_budget
    assert homog.designs[0].budget == pytest.approx(B, rel=1e-12)
    # (b) of the homogeneous team, recomputed with the planner directly
    direct = plan_estimate(makespan_plan(MARS, 2, v, rng=0), v).time
    assert homog.time == pytest.approx(direct, rel=1e-12)
    # the design is a feasible design of the homogeneous team of two (Table 3.2, 2 m_robot <= B)
    e = evaluate(homog.designs[0].design.design, MARS, team=2, feasibility_tol=0.0)
    assert e.feasible and 2 * e.masses["robot"] <= B
    # ... and at least as fast as the optimizer alone finds for one robot under B/2 (the search only adds starts)
    alone = optimize_team(MARS.replace(**{"budget.mass_budget": B / 2}), 1, starts=4, seed=0)
    assert v >= alone.eslv
    # the plan of a searched composition is the one it was scored with
    plan = composition_plan(MARS.replace(team_types=(a, b)), split)
    assert plan_estimate(plan, split.eslv).time == split.time
    assert plan.robot_types == ("a", "b")
    assert res.best.time == min(r.time for r in res.results if r.feasible)


def test_a_scout_only_team_is_infeasible_for_a_coring_mission():
    corer, scout = RobotType("corer", P, ("core",), 0, 0), RobotType("scout", 5.0, ("scout",), 1, 2)
    res = design_mixed_team(MARS.replace(team_types=(corer, scout)), **FAST)
    assert res.best is None and res.n_designs == 0  # nothing optimised: the rule is known before any design
    assert [r.status for r in res.results] == ["capability", "capability"]
    assert all("'core'" in r.reason for r in res.results)


def test_mass_floor_compositions_are_infeasible():
    B = MARS.budget.mass_budget
    heavy = RobotType("heavy", B / 2, ("core",), 1, 2)  # two of them carry the whole budget as payload alone
    res = search_mixed(MARS.replace(team_types=(heavy,)), lambda types, v: 1.0, **FAST)
    assert res.result((2,)).status == "mass" and "reach the budget" in res.result((2,)).reason


def test_scouts_are_dead_weight_under_prediction_b():
    # Until map mode gives scouts a role (issue 25 item 4), (b) sees a scout only as mass taken from the corers.
    corer, scout = RobotType("corer", P, ("core",), 2, 2), RobotType("scout", 5.0, ("scout",), 0, 1)
    res = design_mixed_team(MARS.replace(team_types=(corer, scout)), **FAST)
    assert res.best.counts == (2, 0)
    with_scout = res.result((2, 1))
    if with_scout.feasible:
        assert with_scout.time >= res.best.time
        spent = sum(with_scout.budgets)
        assert spent == pytest.approx(MARS.budget.mass_budget, rel=1e-12)  # the budget is shared, all of it
    else:
        assert with_scout.status == "pruned" and with_scout.bound > res.best.time


def test_search_arguments_are_checked():
    with pytest.raises(MissionError, match="team.types"):
        search_mixed(MARS, lambda t, v: 1.0)
    m = MARS.replace(team_types=(RobotType("a", P, ("core",), 1, 1),))
    with pytest.raises(MissionError, match="grid"):
        search_mixed(m, lambda t, v: 1.0, grid=0)
    assert np.isfinite(share_grid((1, 1), 1)[0]).all()
