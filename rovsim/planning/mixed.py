"""Mixed teams in the planning layer: their plans and the plan-aware design search (docs/mixed-teams.md).

* :func:`team_robot_types`: the type of every robot of a composition (robots in ``[[team.types]]`` order);
* :func:`plan_time`: the plan-aware estimate (b), max_i(D_i / ESLV_i + S_i), of a mixed team's plan
  (:func:`rovsim.planning.predict.plan_estimate`) with tasks only on robots that can core
  (:mod:`rovsim.planning.capabilities`);
* :func:`design_mixed_team`: :func:`rovsim.optimize.mixed.search_mixed` with that estimate as its objective;
* :func:`composition_plan`: the plan of one searched composition, as the search scored it.

Speeds in m/s, times in s.
"""

from __future__ import annotations

import math

from rovsim.optimize.mixed import MixedSearch, robot_types_of, search_mixed
from rovsim.planning.makespan import makespan_plan
from rovsim.planning.natural import natural_plan
from rovsim.planning.predict import plan_estimate
from rovsim.planning.tasks import PlanError, TeamPlan

__all__ = ["MIXED_PLANNERS", "team_robot_types", "plan_mixed", "plan_time", "no_corer", "design_mixed_team",
           "composition_plan"]

#: Planners the design search can score a composition with.
MIXED_PLANNERS = ("makespan", "natural")


def team_robot_types(mission, counts) -> tuple:
    """The type of every robot of the composition ``counts`` (one count per ``mission.team_types``, in order)."""
    types = mission.team_types
    if len(counts) != len(types):
        raise PlanError([("counts", f"{tuple(counts)!r} gives {len(counts)} count(s) for the mission's "
                                    f"{len(types)} robot type(s) {[t.name for t in types]!r}")])
    return robot_types_of(types, counts)


def plan_mixed(mission, robot_types, eslv, *, planner: str = "makespan", rng=0, **options) -> TeamPlan:
    """The plan of a mixed team: tasks only on robots whose type can core, each at its own ESLV [m/s]."""
    if planner not in MIXED_PLANNERS:
        raise PlanError([("planner", f"{planner!r}; allowed: " + ", ".join(repr(p) for p in MIXED_PLANNERS))])
    team = len(robot_types)
    if planner == "natural":
        return natural_plan(mission, team, eslv, robot_types=robot_types, **options)
    return makespan_plan(mission, team, eslv, rng=rng, robot_types=robot_types, **options)


def plan_time(mission, robot_types, eslv, *, planner: str = "makespan", rng=0, **options) -> float:
    """Prediction (b) of a mixed team [s]: max_i(D_i / ESLV_i + S_i) of its plan; inf when no robot can core."""
    try:
        plan = plan_mixed(mission, robot_types, eslv, planner=planner, rng=rng, **options)
    except PlanError as exc:
        if no_corer(exc):
            return math.inf
        raise
    return plan_estimate(plan, plan.planned_eslv).time


def no_corer(exc: PlanError) -> bool:
    """True when ``exc`` says the team has no robot able to core (its mission time is then inf)."""
    return any(f == "robot_types" and "no robot can take samples" in m for f, m in exc.problems)


def design_mixed_team(mission, *, planner: str = "makespan", rng=0, restarts: int = 6, starts: int = 8, seed=0,
                      grid: int = 4, refine: int = 2, prune: bool = True, ladder: int = 8,
                      progress=None) -> MixedSearch:
    """The fastest composition of the mission's ``[[team.types]]`` by prediction (b) (docs/mixed-teams.md).

    Parameters
    ----------
    mission : Mission
        With ``team_types``.
    planner : {"makespan", "natural"}
        The planner whose plan (b) scores; ``rng`` (the same for every composition, so that they are compared on
        equal terms) and ``restarts`` go to the makespan planner.
    starts, seed, grid, refine, prune, ladder, progress :
        As :func:`rovsim.optimize.mixed.search_mixed`.
    """
    options = {"restarts": restarts} if planner == "makespan" else {}

    def team_time(robot_types, eslv):
        return plan_time(mission, robot_types, eslv, planner=planner, rng=rng, **options)

    return search_mixed(mission, team_time, starts=starts, seed=seed, grid=grid, refine=refine, prune=prune,
                        ladder=ladder, progress=progress)


def composition_plan(mission, result, *, planner: str = "makespan", rng=0, restarts: int = 6) -> TeamPlan:
    """The plan of a feasible :class:`rovsim.optimize.mixed.CompositionResult`, as :func:`design_mixed_team` scored it."""
    if not result.feasible:
        raise PlanError([("result", f"composition {result.counts!r} is {result.status}: {result.reason}")])
    options = {"restarts": restarts} if planner == "makespan" else {}
    return plan_mixed(mission, team_robot_types(mission, result.counts), result.eslv, planner=planner, rng=rng,
                      **options)
