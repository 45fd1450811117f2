"""Explicit team plans: the plans written in a mission file's ``[[plans]]``.

The loader validates ``[[plans]]`` completely (:mod:`rovsim.io.plans`) and
keeps them on the mission as plain ``(team, name, robots)`` tuples;
:func:`explicit_plans` turns them into :class:`ExplicitPlan` objects and
:func:`rovsim.planning.plan.explicit_plan` into the :class:`TeamPlan` of one
team size (docs/planning.md).  A plan of a mission with robot types may
name the type of every robot (``types = [...]`` in the file, kept on the
mission as ``Mission.plan_types``); :attr:`ExplicitPlan.types` holds them and
the loader has checked that no robot unable to core has a stop
(:func:`rovsim.io.team_types.read_plan_types`, docs/mixed-teams.md).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ExplicitPlan", "explicit_plans"]


@dataclass(frozen=True)
class ExplicitPlan:
    """A team plan written in the mission file (``[[plans]]``), 0-based indices.

    ``robots[i]`` is robot i's ordered stops as ``(path, site, samples)``
    tuples.  The file writes a stop as ``"path:site[:samples]"`` or a run of
    sites as ``"path:first-last[:samples]"`` (descending runs go inward);
    samples default to every sample the site requires.
    """

    team: int  #: team size r the plan is for
    robots: tuple  #: per robot, a tuple of (path, site, samples)
    name: str = ""
    types: tuple = ()  #: per robot, its type name (``[[team.types]]``); empty: not named

    @classmethod
    def from_data(cls, data, types=()) -> "ExplicitPlan":
        """The plan of one plain ``(team, name, robots)`` tuple, as ``Mission.plans`` holds it, with its robots' types."""
        team, name, robots = data
        return cls(team=team, robots=robots, name=name, types=tuple(types))

    @property
    def data(self) -> tuple:
        """The plan as the plain ``(team, name, robots)`` tuple ``Mission.replace(plans=...)`` takes."""
        return (self.team, self.name, self.robots)


def explicit_plans(mission) -> tuple[ExplicitPlan, ...]:
    """The mission's ``[[plans]]`` as :class:`ExplicitPlan` objects, in file order (none: an empty tuple)."""
    types = dict(getattr(mission, "plan_types", ()))
    return tuple(ExplicitPlan.from_data(p, types.get(p[0], ())) for p in getattr(mission, "plans", ()))
