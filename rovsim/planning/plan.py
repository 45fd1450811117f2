"""Team plans for a mission's tasks: sites, stops, robot and team plans, planners.

The case-study mission (§4.1, Fig. 4.1) is a set of *sites* on radial paths,
each needing a number of samples that take a fixed time each.  Every robot
starts at the start point.  A :class:`TeamPlan` gives each robot an ordered
tuple of :class:`Stop` s (a site and how many of its samples the robot takes
there).  Legs between consecutive stops are straight lines; robots may detour
around obstacles but come back to the sites (that is the executor's business).
The samples of one site may be split between robots.  Robots do **not** return
to the start at the end unless ``return_to_start=True``.

Planners (any team size r >= 1; docs/planning.md says exactly what they do):

* :func:`natural_plan`: the thesis's natural plans of §4.2 (whole paths per
  robot for r < n_paths, one path each for r = n_paths, two robots per path
  for r = 2 n_paths, otherwise equal shares of a serpentine tour, which splits
  paths and crosses over between them);
* :func:`makespan_plan`: minimises the planned makespan
  max_i(D_i / ESLV_i + S_i) with an exact min-max partition of serpentine
  tours followed by local search; never worse than :func:`natural_plan`;
* :func:`explicit_plan`: a plan written in the mission file (``[[plans]]``,
  read by :mod:`rovsim.planning.explicit`).

A mixed team (``robot_types=``, one :class:`rovsim.io.team_types.RobotType`
per robot) gets tasks only on robots able to core, each at its own ESLV
(:mod:`rovsim.planning.capabilities`, docs/mixed-teams.md).

Planned travel time uses Eq. (3.9), E[T] = D / v_esl, for each leg.  All
lengths are in m, times in s, speeds in m/s.
"""

from __future__ import annotations

from rovsim.planning.explicit import ExplicitPlan, explicit_plans
from rovsim.planning.makespan import makespan_plan
from rovsim.planning.natural import natural_plan
from rovsim.planning.tasks import (
    NATURAL_VARIANTS,
    PLANNERS,
    Leg,
    PlanError,
    RobotPlan,
    Site,
    Stop,
    TeamPlan,
    check_team,
    format_stops,
    path_lengths,
    sites_from_tasks,
    team_speeds,
    validate_plan,
)

__all__ = [
    "PLANNERS",
    "check_team",
    "team_speeds",
    "NATURAL_VARIANTS",
    "PlanError",
    "Site",
    "Stop",
    "Leg",
    "RobotPlan",
    "TeamPlan",
    "sites_from_tasks",
    "path_lengths",
    "validate_plan",
    "format_stops",
    "natural_plan",
    "makespan_plan",
    "ExplicitPlan",
    "explicit_plans",
    "explicit_plan",
    "make_plan",
]

# ----------------------------------------------------------------------------
# Explicit plans and dispatch
# ----------------------------------------------------------------------------
def explicit_plan(mission, team: int, *, return_to_start: bool = False) -> TeamPlan:
    """The plan for ``team`` robots written in the mission file's ``[[plans]]`` (see docs/planning.md)."""
    team = check_team(team)
    plans = explicit_plans(mission)
    match = [p for p in plans if p.team == team]
    if not match:
        have = ", ".join(str(p.team) for p in plans) or "none"
        raise PlanError([("plans", f"the mission has no explicit plan for team {team} (plans for teams: {have})")])
    sites = sites_from_tasks(mission)
    start = (mission.tasks.start_x, mission.tasks.start_y)
    by_key = {s.key: s for s in sites}
    robots = tuple(RobotPlan(i, tuple(Stop(by_key[(p, k)], q) for p, k, q in stops), start, return_to_start)
                   for i, stops in enumerate(match[0].robots))
    return validate_plan(TeamPlan(robots, sites, start, return_to_start, "explicit", match[0].name,
                                  robot_types=match[0].types))


def make_plan(mission, team: int, eslv=None, planner: str = "natural", *, rng=None, **options) -> TeamPlan:
    """Dispatch to :func:`natural_plan`, :func:`makespan_plan` or :func:`explicit_plan`.

    ``eslv`` [m/s] is required by the natural and makespan planners; extra
    keyword ``options`` go to the planner (``robot_types=`` plans a mixed
    team with the natural or makespan planner, docs/mixed-teams.md; an
    explicit plan carries the types its file names).
    """
    if planner not in PLANNERS:
        raise PlanError([("planner", f"{planner!r}; allowed: " + ", ".join(repr(p) for p in PLANNERS))])
    if planner == "explicit":
        return explicit_plan(mission, team, **options)
    if eslv is None:
        raise PlanError([("eslv", f"the {planner} planner needs the robots' ESLV [m/s]")])
    if planner == "natural":
        return natural_plan(mission, team, eslv, **options)
    return makespan_plan(mission, team, eslv, rng=rng, **options)
