"""Plans of mixed teams: tasks only on robots that can core, each at its own ESLV (rovsim.planning.capabilities).

Truths: the homogeneous planner run on the corers alone (the rule says the scouts are simply left out), the
limiting case of a team of one type (exactly today's plan), validate_plan's every-sample-once check, and the
explicit plan of missions/mars_viking1_mixed.toml written by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rovsim.io.loader import load_mission
from rovsim.io.team_types import RobotType
from rovsim.planning import plan as pl
from rovsim.planning.makespan import makespan_plan
from rovsim.planning.mixed import plan_time, team_robot_types
from rovsim.planning.natural import natural_plan
from rovsim.planning.predict import plan_estimate
from rovsim.planning.tasks import PlanError

MARS = load_mission("mars_viking1")
MIXED = load_mission("mars_viking1_mixed")
CORER, SCOUT = MIXED.team_types


def _stops(plan):
    return [r.stops for r in plan.robots]


def test_makespan_planner_never_gives_a_coring_task_to_a_scout():
    # Scouts twice as fast as the corers: a planner blind to roles would load them first.
    types = (CORER, SCOUT, CORER, SCOUT, CORER)
    v = np.array([0.5, 1.0, 0.6, 1.0, 0.55])
    plan = makespan_plan(MARS, 5, v, rng=3, robot_types=types)
    assert plan.robot_types == ("corer", "scout", "corer", "scout", "corer")
    assert plan.robots[1].stops == () and plan.robots[3].stops == ()
    assert all(r.robot == i for i, r in enumerate(plan.robots))
    pl.validate_plan(plan)  # every required sample taken exactly once, by the corers
    # the corers get exactly the plan the homogeneous planner makes for a team of the three of them
    alone = makespan_plan(MARS, 3, v[[0, 2, 4]], rng=3)
    assert [plan.robots[i].stops for i in (0, 2, 4)] == _stops(alone)
    assert plan.planned_eslv == tuple(v)
    est = plan_estimate(plan, v)
    assert est.time == pytest.approx(alone.makespan(v[[0, 2, 4]]), rel=1e-12)
    assert est.finish_times[1] == 0.0 and est.finish_times[3] == 0.0  # a scout with no stops is done at once
    d = plan.to_dict(v)
    assert d["robot_types"] == list(plan.robot_types) and [r["type"] for r in d["robots"]][:2] == ["corer", "scout"]


def test_natural_planner_follows_the_same_rule():
    types = (SCOUT, CORER, CORER)
    plan = natural_plan(MARS, 3, [2.0, 0.5, 0.5], robot_types=types)
    assert plan.robots[0].stops == ()
    assert _stops(plan)[1:] == _stops(natural_plan(MARS, 2, [0.5, 0.5]))


@pytest.mark.parametrize("team", [1, 5, 12])
def test_a_team_of_one_type_gets_exactly_todays_plan(team):
    v = np.linspace(0.4, 0.9, team)
    today = makespan_plan(MARS, team, v, rng=7)
    typed = makespan_plan(MARS, team, v, rng=7, robot_types=(CORER,) * team)
    assert typed.robots == today.robots and typed.variant == today.variant
    assert typed.planned_eslv == today.planned_eslv and today.robot_types == ()
    d = typed.to_dict(v)
    assert d.pop("robot_types") == ["corer"] * team
    for r in d["robots"]:
        assert r.pop("type") == "corer"
    assert d == today.to_dict(v)
    assert "robot_types" not in today.to_dict(v)  # a homogeneous plan's JSON is what it was
    nat = natural_plan(MARS, team, v, robot_types=(CORER,) * team)
    assert nat.robots == natural_plan(MARS, team, v).robots


def test_a_team_that_cannot_core_has_no_plan():
    with pytest.raises(PlanError, match="no robot can take samples"):
        makespan_plan(MARS, 2, 1.0, robot_types=(SCOUT, SCOUT))
    assert math.isinf(plan_time(MARS, (SCOUT,), [1.0]))
    with pytest.raises(PlanError, match="one per robot"):
        makespan_plan(MARS, 3, 1.0, robot_types=(CORER, SCOUT))
    with pytest.raises(PlanError, match="RobotType"):
        makespan_plan(MARS, 2, 1.0, robot_types=("corer", "scout"))


def test_explicit_plan_names_robot_types():
    plan = pl.make_plan(MIXED, 13, planner="explicit")
    assert plan.robot_types == ("corer",) * 12 + ("scout",)
    assert plan.robots[12].stops == ()
    homog = pl.make_plan(load_mission("mars_viking1_explicit_plan"), 12, planner="explicit")
    assert _stops(plan)[:12] == _stops(homog) and homog.robot_types == ()


def test_team_robot_types_and_composition_plans():
    assert team_robot_types(MIXED, (2, 1)) == (CORER, CORER, SCOUT)
    with pytest.raises(PlanError, match="2 robot type"):
        team_robot_types(MIXED, (2,))
    light = RobotType("light", 5.0, ("core",), 0, 2)
    m = MARS.replace(team_types=(CORER, light))
    assert team_robot_types(m, (1, 2)) == (CORER, light, light)
