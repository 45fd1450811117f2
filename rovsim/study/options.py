"""Options of the main job (:func:`rovsim.study.main_job.run_study`), checked when built.

Units: lengths [m], times [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rovsim.errors import RovsimError
from rovsim.io.fields import FIELD_SPECS

__all__ = ["DEFAULT_REPLICATES", "DEFAULT_MAP_REPLICATES", "MAP_MODE_REPLICATES", "DEFAULT_MIN_COMPLETE", "MAX_DEFAULT_SEGMENTS", "RUN_PLANNERS", "TRAVERSABILITY_SOURCES", "PLANNER_ON_BLOCKED",
           "RunError", "RunOptions"]

#: Replicates per team of ``rovsim run`` (the defaults finish in < 5 min on 2 cores: docs/mission-simulator.md).
DEFAULT_REPLICATES = 100
#: Whole-mission map-mode replicates per compared team (rovsim.study.map_runs); 0: the default run leaves them out
#: (every team gets map fidelity instead, rovsim.study.fidelity_runs).
DEFAULT_MAP_REPLICATES = 0
#: Replicates per team of ``rovsim run --mode map`` (whole map-mode missions cost minutes each).
MAP_MODE_REPLICATES = 5
#: The headline's threshold on P(complete) (``--min-complete``).
DEFAULT_MIN_COMPLETE = 0.95
#: Map-fidelity segments per team when ``--segments`` is not given: ``--replicates``, at most this many (64
#: segments of every Mars team cost about 3.5 min of the default run on 2 cores; docs/mission-simulator.md).
MAX_DEFAULT_SEGMENTS = 64
#: Planners the run can simulate (``explicit`` needs ``[[plans]]`` in the mission for every team).
RUN_PLANNERS = ("makespan", "natural", "explicit")
#: Where the crossing limits come from: the design's own (Table 3.1) or the pymunk side-view model.
TRAVERSABILITY_SOURCES = ("analytic", "physics")
#: What the map-mode leg verdict may do when no path is found within the corridor (``[planner] on_blocked``).
PLANNER_ON_BLOCKED = FIELD_SPECS["planner"][1]["on_blocked"].choices


class RunError(RovsimError):
    """Bad options for the main job, or an output directory that cannot be used."""


# ----------------------------------------------------------------------------
# Options and statistics
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class RunOptions:
    """Options of :func:`run_study` (checked when built).

    Attributes
    ----------
    teams : tuple of int or None
        Team sizes; None = the mission's ``budget.team_sizes``.
    replicates : int
        Mission replicates per team (>= 1).
    mode : {"thesis", "map"}
        Executor mode (:mod:`rovsim.sim.mission.executor`).
    planner : {"makespan", "natural", "explicit"}
        The plan that is simulated; the natural plan is always reported too.
    seed : int
        Root seed of the optimizer's starts, the makespan planner and the simulation.
    starts : int
        Multistart SLSQP starts per team size.
    route : {"whole", "legs"}
        Thesis mode: one traverse per robot route (fast) or one per leg.
    figures : bool
        Also make the figures (and their illustration replicates).
    map_window : float
        Length of route each robot drives in the map figure [m].
    traversability : {"analytic", "physics"}
        Crossing limits the simulation uses: the design's own θ_up, θ_dn, h, L
        (the thesis's), or :func:`rovsim.physics.limits.physics_traversability`
        (pymunk side view; the slope limits stay the design's).  Plans and
        predictions (a), (b) always use the design's analytic ESLV; with
        physics limits (b) is also given for the ESLV of the limits simulated.
    map_seconds : float
        Wall-time budget of the map-figure replicate [s]; it runs in a child
        process that is stopped after this long (a design that avoids nearly
        every rock can take far longer), and the figure is then left out with a note.
    map_replicates : int
        Thesis-mode runs: map-mode replicates of the whole mission for each
        compared team (:mod:`rovsim.study.map_runs`); 0 leaves the
        comparison out.  Ignored in map mode (the simulation is map mode).
    map_teams : tuple of int or None
        Teams of the map-mode comparison; None: the team with the highest
        CESLV and the simulated best team.
    corridor, max_corridor : float or None
        Map mode (the simulation, the map-mode comparison and the map figure):
        the leg planner's initial and widest corridor half-width [m]; None: the
        mission's ``planner.corridor`` / ``planner.max_corridor``.
    on_blocked : {"widen", "fail"} or None
        Map mode: what the leg verdict does when no path is found within the
        corridor; None: the mission's ``planner.on_blocked``.
    segments : int or None
        Map fidelity (:mod:`rovsim.study.fidelity_runs`): certified map-mode
        segments per team (at most; a team that cannot reach ``min_complete``
        stops early); None: ``replicates``, at most :data:`MAX_DEFAULT_SEGMENTS`; 0 leaves map fidelity out (the
        headline then comes from the simulation, with a note).
    min_complete : float
        The headline team is the fastest in map fidelity among the teams with
        P(complete) >= ``min_complete`` [-].

    The three planner options act through the mission: :meth:`planner_mission`
    returns the mission with its ``[planner]`` section so changed (recorded in
    ``Mission.changes``; the results store's hash of the mission follows),
    and that is the mission to simulate (``rovsim run`` passes it to
    :func:`run_study`).
    """

    teams: tuple | None = None
    replicates: int = DEFAULT_REPLICATES
    mode: str = "thesis"
    planner: str = "makespan"
    seed: int = 0
    starts: int = 16
    route: str = "whole"
    figures: bool = True
    map_window: float = 2.0
    traversability: str = "analytic"
    map_seconds: float = 30.0
    map_replicates: int = DEFAULT_MAP_REPLICATES
    map_teams: tuple | None = None
    corridor: float | None = None
    max_corridor: float | None = None
    on_blocked: str | None = None
    segments: int | None = None
    min_complete: float = DEFAULT_MIN_COMPLETE

    @property
    def fidelity_segments(self) -> int:
        """Map-fidelity segments per team: :attr:`segments`, or when it is None :attr:`replicates` capped at
        :data:`MAX_DEFAULT_SEGMENTS`."""
        return min(self.replicates, MAX_DEFAULT_SEGMENTS) if self.segments is None else int(self.segments)

    def __post_init__(self):
        from rovsim.sim.mission.executor import MODES, ROUTES

        problems = []

        def count(name, lo):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                problems.append(f"{name}={v!r} is not allowed: it must be an integer >= {lo}")

        count("replicates", 1)
        count("starts", 1)
        count("seed", 0)
        count("map_replicates", 0)
        if self.segments is not None:
            count("segments", 0)
        w = self.min_complete
        if isinstance(w, bool) or not (isinstance(w, (int, float, np.floating)) and 0.0 <= w <= 1.0):
            problems.append(f"min_complete={w!r} is not allowed: it must be a probability in [0, 1]")

        def team_sizes(name):  # None, or a non-empty set of team sizes (stored sorted)
            v = getattr(self, name)
            if v is None:
                return
            sizes = tuple(v)
            if not sizes or any(isinstance(t, bool) or not isinstance(t, (int, np.integer)) or t < 1 for t in sizes):
                problems.append(f"{name}={v!r} is not allowed: team sizes are integers >= 1")
            else:
                object.__setattr__(self, name, tuple(sorted({int(t) for t in sizes})))

        team_sizes("teams")
        team_sizes("map_teams")
        if self.mode not in MODES:
            problems.append(f"mode={self.mode!r} is not allowed; allowed: {', '.join(MODES)}")
        if self.route not in ROUTES:
            problems.append(f"route={self.route!r} is not allowed; allowed: {', '.join(ROUTES)}")
        if self.planner not in RUN_PLANNERS:
            problems.append(f"planner={self.planner!r} is not allowed; allowed: {', '.join(RUN_PLANNERS)}")
        w = self.map_window
        if isinstance(w, bool) or not (isinstance(w, (int, float)) and math.isfinite(w) and w > 0):
            problems.append(f"map_window={w!r} is not allowed: it must be a finite length > 0 [m]")
        if self.traversability not in TRAVERSABILITY_SOURCES:
            problems.append(f"traversability={self.traversability!r} is not allowed; allowed: {', '.join(TRAVERSABILITY_SOURCES)}")
        w = self.map_seconds
        if isinstance(w, bool) or not (isinstance(w, (int, float)) and math.isfinite(w) and w > 0):
            problems.append(f"map_seconds={w!r} is not allowed: it must be a finite time > 0 [s]")
        for name in ("corridor", "max_corridor"):
            w = getattr(self, name)
            if w is not None and (isinstance(w, bool) or not (isinstance(w, (int, float, np.floating)) and math.isfinite(w) and w > 0)):
                problems.append(f"{name}={w!r} is not allowed: it must be None (the mission's planner.{name}) "
                                "or a finite length > 0 [m]")
        if (isinstance(self.corridor, (int, float)) and isinstance(self.max_corridor, (int, float))
                and not problems and self.max_corridor < self.corridor):
            problems.append(f"max_corridor={self.max_corridor!r} is not allowed: it must be >= corridor={self.corridor!r} [m]")
        if self.on_blocked is not None and self.on_blocked not in PLANNER_ON_BLOCKED:
            problems.append(f"on_blocked={self.on_blocked!r} is not allowed; allowed: None (the mission's planner.on_blocked), "
                            f"{', '.join(PLANNER_ON_BLOCKED)}")
        if problems:
            raise RunError("run options: " + "; ".join(problems))

    def planner_changes(self) -> dict:
        """The ``[planner]`` values these options set, as ``{"planner.FIELD": SI value}`` (empty: the mission's own)."""
        vals = {"corridor": self.corridor, "max_corridor": self.max_corridor, "on_blocked": self.on_blocked}
        return {f"planner.{k}": (float(v) if k != "on_blocked" else v) for k, v in vals.items() if v is not None}

    def planner_mission(self, mission):
        """``mission`` with its ``[planner]`` section changed by :attr:`corridor`, :attr:`max_corridor` and
        :attr:`on_blocked` (the same object when none is given); the changes are recorded with origin
        ``"run options"``.

        Raises
        ------
        RunError
            When the result is not a valid section, naming the option (e.g. a corridor wider than the
            mission's ``planner.max_corridor``).
        """
        from rovsim.io.mission_error import MissionError

        # only what differs from the mission's section (applying the options twice changes nothing more)
        changes = {k: v for k, v in self.planner_changes().items() if getattr(mission.planner, k.split(".", 1)[1]) != v}
        if not changes:
            return mission
        try:
            return mission.replace(origin="run options", **changes)
        except MissionError as exc:
            words = "; ".join(f"{field} {msg}" for field, msg in exc.problems)
            given = ", ".join(f"{k.split('.', 1)[1]}={v!r}" for k, v in changes.items())
            raise RunError(f"run options {given} do not fit the [planner] section of mission {mission.name}: {words} "
                           "(set corridor and max_corridor together: --corridor, --max-corridor)") from None

    def to_dict(self) -> dict:
        return {"teams": None if self.teams is None else list(self.teams), "replicates": self.replicates, "mode": self.mode,
                "planner": self.planner, "seed": self.seed, "starts": self.starts, "route": self.route,
                "figures": self.figures, "map_window_m": self.map_window, "traversability": self.traversability,
                "map_seconds": self.map_seconds, "map_replicates": self.map_replicates,
                "map_teams": None if self.map_teams is None else list(self.map_teams),
                "segments": self.fidelity_segments, "min_complete": self.min_complete,
                # the planner options only when given (a run without them writes the options it always did)
                **({"corridor_m": self.corridor} if self.corridor is not None else {}),
                **({"max_corridor_m": self.max_corridor} if self.max_corridor is not None else {}),
                **({"on_blocked": self.on_blocked} if self.on_blocked is not None else {})}
