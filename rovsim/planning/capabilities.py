"""The planners' rule for mixed teams: a task goes only to a robot that has the capability it needs.

Every task of the radial-path mission (§4.1) is a set of samples to core, so
it needs :data:`rovsim.io.team_types.TASK_CAPABILITY` (``"core"``).  A robot
without it (a scout) is given no stops; the planner plans the capable robots
as a team of their own, each at its own ESLV, and the plan is written back at
the robots' own numbers (docs/mixed-teams.md).  When every robot can core the
planner's own result is returned unchanged, so a team of one type gets
exactly the homogeneous plan.

Speeds in m/s.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rovsim.io.team_types import TASK_CAPABILITY
from rovsim.planning.tasks import PlanError, RobotPlan, TeamPlan, check_team, team_speeds, validate_plan

__all__ = ["check_robot_types", "capable_robots", "plan_capable"]


def check_robot_types(robot_types, team: int) -> tuple:
    """``robot_types`` as a tuple of one type per robot (objects with ``name`` and ``can(capability)``).

    Raises
    ------
    PlanError
        When there is not exactly one type per robot, or a type is not a robot type.
    """
    types = tuple(robot_types)
    if len(types) != team:
        raise PlanError([("robot_types", f"gives {len(types)} type(s) for a team of {team}; give one per robot")])
    bad = [i for i, t in enumerate(types) if not (hasattr(t, "name") and callable(getattr(t, "can", None)))]
    if bad:
        raise PlanError([("robot_types", f"entry {bad[0]} ({types[bad[0]]!r}) is not a rovsim.io.team_types.RobotType")])
    return types


def capable_robots(robot_types, capability: str = TASK_CAPABILITY) -> np.ndarray:
    """Indices of the robots whose type has ``capability`` (``"core"``: those that may take samples)."""
    return np.array([i for i, t in enumerate(robot_types) if t.can(capability)], dtype=int)


def plan_capable(planner, tasks, team, eslv, robot_types, **options) -> TeamPlan:
    """Run ``planner(tasks, k, eslv_k, **options)`` on the k robots able to core; the others get no stops.

    Parameters
    ----------
    planner : callable
        A planner with the signature of :func:`rovsim.planning.makespan.makespan_plan` (its homogeneous form).
    tasks : Mission or rovsim.io.mission.Tasks
    team : int
        Team size r (every robot, capable or not).
    eslv : float or sequence of float
        ESLV of every robot [m/s] (Eq. 3.15), in robot order.
    robot_types : sequence of rovsim.io.team_types.RobotType
        The type of every robot.

    Returns
    -------
    TeamPlan
        Robot i's stops are those the planner gave the capable robot in i's place; ``planned_eslv`` holds every
        robot's ESLV and ``robot_types`` every robot's type name.  With every robot capable, the planner's plan
        with only ``robot_types`` added.

    Raises
    ------
    PlanError
        When no robot can core (the mission's tasks cannot be done).
    """
    team = check_team(team)
    v = team_speeds(eslv, team)
    types = check_robot_types(robot_types, team)
    names = tuple(t.name for t in types)
    idx = capable_robots(types)
    if idx.size == 0:
        raise PlanError([("robot_types", f"no robot can take samples: every task needs {TASK_CAPABILITY!r}, and the "
                                         f"team's types {sorted(set(names))!r} have no robot with it")])
    if idx.size == team:
        return dataclasses.replace(planner(tasks, team, v, **options), robot_types=names)
    sub = planner(tasks, int(idx.size), v[idx], **options)
    by_robot = {int(i): sub.robots[k] for k, i in enumerate(idx)}
    robots = tuple(RobotPlan(i, by_robot[i].stops if i in by_robot else (), sub.start, sub.return_to_start)
                   for i in range(team))
    plan = TeamPlan(robots, sub.sites, sub.start, sub.return_to_start, sub.planner, sub.variant,
                    tuple(float(x) for x in v), names)
    return validate_plan(plan)
