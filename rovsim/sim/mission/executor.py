"""The mission executor: a team plan driven through the traversal engine.

Every robot of a :class:`rovsim.planning.plan.TeamPlan` starts at the start point at
time 0, drives its legs one after another and takes its samples at each stop
(``samples x sample_time``).  Robots do not interact: they never wait for each
other or collide (the thesis models none of this).  The mission's completion
time is the last robot's finish (§4.1: "complete once all the core samples
have been collected").

Modes
-----
``"thesis"``
    The renewal process of :func:`rovsim.sim.traverse.thesis_replicate`
    (§2.2, §3.2, App. D).  With ``route="whole"`` (the default, and the fast
    one) each robot's route is ONE thesis-mode traverse of its total planned
    distance D_i = Σ_k ℓ_k.  This has the distribution of the leg-by-leg sum
    because the thesis-mode ground is memoryless: bumps and ditches are
    Poisson streams, and the sum of independent Poisson counts over the legs
    is the Poisson count over their total length (for every layer of the
    App. D cascade, since each layer's extra distance is again exposed to
    independent Poisson streams).  The one non-Poisson part is the number of
    slope patches, ``floor(x/Δ + U)`` per traverse: its mean is x/Δ either
    way, and its variance is at most 1/4 per traverse, so the whole-route
    form has a slightly smaller variance of the slope-patch count (at most
    n_legs/4 patches², i.e. a relative change in the variance of the travel
    time far below Monte Carlo error on the Mars mission).
    ``tests/test_executor.py`` checks mean and variance against
    ``route="legs"`` within 4 standard errors.
    ``route="legs"`` drives every leg as its own traverse, and gives the
    per-leg timeline (the Gantt chart of ``rovsim run``).
``"map"``
    Leg by leg with :func:`rovsim.sim.map.agent.traverse_leg` across ONE
    :class:`rovsim.sim.map.terrain_map.TerrainMap` per replicate, shared by the whole
    team, so robots that drive the same ground meet the same rocks, ditches
    and slope cells.  Map mode costs about 1.5-4 s of one core per km at
    the Viking Lander 1 density (``benchmarks/map_planner.py``), so a
    replicate of the whole Mars mission takes minutes; ``window=`` cuts every
    route after a length, for figures.

Random streams
--------------
A replicate is a pure function of its ``SeedSequence`` child (from
:func:`rovsim.runtime.parallel.run_replicates`) and the parameters.  Sub-streams are
derived without spawning (which would mutate the child), by extending the
child's spawn key:

* ``child + (0,)``: the replicate's terrain map (map mode);
* ``child + (1, j)``: robot j's whole route (thesis mode, ``route="whole"``);
* ``child + (2, j, k)``: leg k of robot j (thesis mode, ``route="legs"``).

Failures
--------
:func:`run_mission` is the failure-free executor of the thesis (§1.3): it
ignores the mission's ``[reliability]`` section.  Missions with failures run
through :func:`rovsim.sim.mission.failures.run_mission_failures`, which drives the same
traverses on the same streams and adds failures (``rovsim run`` picks it when
any rate is non-zero).

Units: lengths [m], times [s], speeds [m/s].
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from rovsim.io.mission import Mission
from rovsim.errors import RovsimError
from rovsim.model.eslv import CLASSES
from rovsim.model.robot import RobotDesign
from rovsim.planning.plan import Leg, TeamPlan
from rovsim.runtime import seeds
from rovsim.runtime.backends import Split
from rovsim.sim.map.agent import traverse_leg
from rovsim.sim.map.path_planner import PlannerOptions
from rovsim.sim.map.terrain_map import TerrainMap
from rovsim.sim.thesis.engine import thesis_replicate
from rovsim.sim.traversability import Traversability

__all__ = [
    "MODES",
    "ROUTES",
    "STATUS_CODES",
    "ROW_HEAD",
    "NO_CERTIFICATE",
    "CERTIFICATE_LEG_BITS",
    "CERTIFICATE_KINDS",
    "VERDICT_COLUMNS",
    "OPTIONAL_VERDICT_COLUMNS",
    "certificate_id",
    "certificate_leg",
    "certificate_centre",
    "verdict_columns",
    "row_head",
    "ExecutorError",
    "MissionParams",
    "Segment",
    "RobotRun",
    "MissionRun",
    "route_legs",
    "replicate_map",
    "run_mission",
    "mission_replicate",
    "mission_split",
    "mission_parts",
    "mission_part",
    "mission_combine",
    "mission_part_order",
    "record_columns",
    "blocked_leg_verdict",
]

#: Simulation modes (see the module docstring).
MODES = ("thesis", "map")
#: How thesis mode drives a route: one traverse of the total distance, or leg by leg.
ROUTES = ("whole", "legs")
#: Replicate status and its integer code in replicate rows: the one vocabulary of
#: :class:`rovsim.analysis.record.ReplicateRecord`, shared by both executors.
#: ``ok``: every robot finished (the only status with a completion time);
#: ``diverged``: a thesis-mode detour cascade diverged (K_m >= 1); ``blocked``:
#: a map-mode leg is certified blocked (:mod:`rovsim.sim.map.leg_verdict`: a chain
#: of keep-out discs and slope cells from wall to wall of the corridor W, or a
#: ring round a site); ``unresolved``: a map-mode leg with no path on grids down
#: to the finest side tried and no certificate; ``failed``: with failures, every
#: robot failed before the samples were taken; ``incomplete``: with failures,
#: samples are missing at the end.  A robot's status is one of the first four.
STATUS_CODES = {"ok": 0, "diverged": 1, "blocked": 2, "unresolved": 3, "failed": 4, "incomplete": 5}
#: The first columns of every replicate row, in order (both executors).
ROW_HEAD = ("status_code", "mission_time_s", "n_failed_robots", "driven_distance_m", "certificate")
#: ``certificate`` value of a row without one.
NO_CERTIFICATE = -1
#: Certificate references: ``certificate = robot * 2**CERTIFICATE_LEG_BITS + leg``, with ``leg`` the index of
#: the blocked leg among the legs the robot drove (its route's legs in order; with failures, the legs appended
#: by re-planning follow its own).  :func:`certificate_leg` reads it back.
CERTIFICATE_LEG_BITS = 20
#: Certificate kind codes in rows (``cert_kind``; -1: no certificate).
CERTIFICATE_KINDS = {"separates": 0, "encloses_A": 1, "encloses_B": 2, "start_covered": 3, "goal_covered": 4}
#: The verdict columns of every replicate row (both executors), right after :data:`ROW_HEAD`:
#: a blocked replicate's certificate summary (``cert_kind`` (:data:`CERTIFICATE_KINDS`), ``cert_members`` (chain
#: members), ``cert_cells`` (of which slope cells; the others are keep-out discs),
#: ``cert_x_m``/``cert_y_m`` (world centre of the chain's members), ``cert_t_lo_m``/``cert_t_hi_m`` (leg-frame
#: t-range of the chain), ``cert_corridor_m`` (the corridor half-width W it holds in), ``cert_uses_walls``
#: (0/1: a chain from wall to wall, "blocked within W"; 0: a ring, blocked for every W)), and an unresolved
#: replicate's ``unresolved_resolution_m`` (finest grid side tried), ``unresolved_corridor_m`` (W) and
#: ``unresolved_work_limit`` (1: the leg's work limit ``max_nodes`` was spent before the grids and corridors were
#: all tried; 0: they were).  Unused columns hold -1 (integers) or NaN.  Rows written before
#: ``unresolved_work_limit`` existed lack it (:data:`OPTIONAL_VERDICT_COLUMNS`).
VERDICT_COLUMNS = ("cert_kind", "cert_members", "cert_cells", "cert_x_m", "cert_y_m", "cert_t_lo_m", "cert_t_hi_m", "cert_corridor_m",
                   "cert_uses_walls", "unresolved_resolution_m", "unresolved_corridor_m", "unresolved_work_limit")
#: Verdict columns that rows written by earlier versions may lack (read as unknown).
OPTIONAL_VERDICT_COLUMNS = ("unresolved_work_limit",)


def certificate_id(robot: int, leg: int) -> int:
    """The certificate reference of robot ``robot``'s blocked leg ``leg`` (:data:`CERTIFICATE_LEG_BITS`)."""
    if not (0 <= int(leg) < 2 ** CERTIFICATE_LEG_BITS and int(robot) >= 0):
        raise ExecutorError(f"certificate reference: robot {robot!r} must be >= 0 and leg {leg!r} in [0, 2**{CERTIFICATE_LEG_BITS})")
    return int(robot) * 2 ** CERTIFICATE_LEG_BITS + int(leg)


def certificate_leg(ref: int) -> tuple:
    """``(robot, leg)`` of a certificate reference (:func:`certificate_id`)."""
    if int(ref) < 0:
        raise ExecutorError(f"certificate reference {ref!r} names no certificate (-1: none)")
    return divmod(int(ref), 2 ** CERTIFICATE_LEG_BITS)


def certificate_centre(cert: dict, cell_side: float) -> tuple:
    """World (x, y) [m] of the centre of a certificate's members (mean of disc centres and cell centres)."""
    pts = [np.asarray(cert.get("disc_centres", []), float).reshape(-1, 2)]
    ij = np.asarray(cert.get("cell_ij", []), float).reshape(-1, 2)
    if ij.size:
        pts.append((ij + 0.5) * float(cell_side))
    p = np.concatenate(pts)
    return (float(p[:, 0].mean()), float(p[:, 1].mean())) if p.size else (math.nan, math.nan)


def verdict_columns(status: str, leg_verdict: dict | None) -> dict:
    """The :data:`VERDICT_COLUMNS` of a replicate of ``status`` whose deciding robot stopped on ``leg_verdict``.

    ``leg_verdict`` is a :attr:`RobotRun.leg_verdict` (None: nothing to record).
    """
    out = {"cert_kind": -1, "cert_members": -1, "cert_cells": -1, "cert_x_m": math.nan, "cert_y_m": math.nan, "cert_t_lo_m": math.nan,
           "cert_t_hi_m": math.nan, "cert_corridor_m": math.nan, "cert_uses_walls": -1,
           "unresolved_resolution_m": math.nan, "unresolved_corridor_m": math.nan, "unresolved_work_limit": -1}
    if leg_verdict is None:
        return out
    cert = leg_verdict.get("certificate")
    if status == "blocked" and cert is not None:
        x, y = certificate_centre(cert, leg_verdict.get("slope_cell_m", math.nan))
        out.update(cert_kind=CERTIFICATE_KINDS.get(cert["kind"], -1), cert_members=len(cert["disc_index"]) + len(cert["cell_index"]),
                   cert_cells=len(cert["cell_index"]), cert_x_m=x, cert_y_m=y,
                   cert_t_lo_m=float(cert["t_range"][0]), cert_t_hi_m=float(cert["t_range"][1]),
                   cert_corridor_m=float(leg_verdict["corridor_m"]), cert_uses_walls=int(bool(cert["uses_walls"])))
    elif status == "unresolved":
        spent = any(a.get("status") == "work limit" for a in leg_verdict.get("attempts", ()))
        out.update(unresolved_resolution_m=float(leg_verdict["resolution_m"]),
                   unresolved_corridor_m=float(leg_verdict["corridor_m"]), unresolved_work_limit=int(spent))
    return out


def leg_verdict_of(result, leg: int, start, goal) -> dict:
    """What a map-mode leg's :class:`rovsim.sim.traverse_results.TraverseResult` decided (a :attr:`RobotRun.leg_verdict`)."""
    info = result.info
    return {"leg": int(leg), "start_m": [float(start[0]), float(start[1])], "goal_m": [float(goal[0]), float(goal[1])],
            "verdict": info["verdict"], "words": info["verdict_words"], "corridor_m": float(info["corridor_m"]),
            "resolution_m": float(info["resolution_m"]), "attempts": list(info["attempts"]),
            "slope_cell_m": float(info["slope_cell_m"]), "certificate": info["certificate"]}


class ExecutorError(RovsimError):
    """Bad input to the mission executor (the message names the field and what is allowed)."""


# ----------------------------------------------------------------------------
# Parameters
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class MissionParams:
    """Everything one mission replicate needs (picklable, described in the results manifest).

    Attributes
    ----------
    plan : TeamPlan
        Who drives where and samples what (:mod:`rovsim.planning.plan`).
    design : RobotDesign
        The design of every robot of the (homogeneous) team; with ``designs``, the team's reference design
        (the one map mode binds the replicate map's slope cell to, and :attr:`nominal_velocity`'s).
    mission : Mission
        Terrain statistics, delays (k, t*) and the velocity factor.
    mode : {"thesis", "map"}
    traversability : Traversability or None
        Limits deciding cross or avoid; None = the design's own (analytic).
    route : {"whole", "legs"}
        Thesis mode only: one traverse per robot route, or one per leg.
        Map mode always drives leg by leg.
    window : float or None
        Drive only the first ``window`` metres of every robot's route (the
        leg that crosses it is cut there and its stop is not reached); None
        drives the whole plan.  For map-mode illustrations [m].
    max_extra_factor : float
        Thesis mode: a traverse whose detour cascade passes this many times
        its distance is stopped as "diverged" (K_m >= 1) [-].
    planner : PlannerOptions or None
        Map mode: corridor half-width, resolution and the other options of the
        leg planner (:mod:`rovsim.sim.map.path_planner`); None: the mission's
        ``[planner]`` section (:attr:`planner_options`; without the section,
        the planner's defaults).
    designs : tuple of RobotDesign or None
        A mixed team (docs/mixed-teams.md): one design per robot of the plan, robot j driving with
        ``designs[j]`` (its own v, limits and delays; its own stream as in a homogeneous team).  None: every
        robot has ``design`` (the homogeneous team, exactly as before ``designs`` existed).  With
        ``designs``, ``traversability`` must be None (each robot's own analytic limits).
    """

    plan: TeamPlan
    design: RobotDesign
    mission: Mission
    mode: str = "thesis"
    traversability: Traversability | None = None
    route: str = "whole"
    window: float | None = None
    max_extra_factor: float = 100.0
    planner: PlannerOptions | None = None
    designs: tuple | None = None

    def __post_init__(self):
        problems = []
        if not isinstance(self.plan, TeamPlan):
            problems.append(f"plan must be a rovsim.planning.plan.TeamPlan, not {type(self.plan).__name__}")
        if self.designs is not None:
            if not isinstance(self.designs, tuple) or not all(isinstance(d, RobotDesign) for d in self.designs):
                problems.append("designs must be None or a tuple of rovsim.RobotDesign (one per robot)")
            elif isinstance(self.plan, TeamPlan) and len(self.designs) != len(self.plan.robots):
                problems.append(f"designs: {len(self.designs)} design(s) for the plan's {len(self.plan.robots)} robots")
            elif not all(np.all(np.isfinite(d.to_array())) and d.to_array().ndim == 1 for d in self.designs):
                problems.append("designs: every variable of every design must be a finite scalar")
            if self.traversability is not None:
                problems.append("traversability must be None with designs (each robot drives with its own limits)")
        if not isinstance(self.design, RobotDesign):
            problems.append(f"design must be a rovsim.RobotDesign, not {type(self.design).__name__}")
        elif not np.all(np.isfinite(self.design.to_array())) or self.design.to_array().ndim != 1:
            problems.append("design: every variable must be a finite scalar (one design for the whole team)")
        if not isinstance(self.mission, Mission):
            problems.append(f"mission must be a rovsim.Mission, not {type(self.mission).__name__}")
        if self.mode not in MODES:
            problems.append(f"mode {self.mode!r} is not allowed; allowed: {', '.join(map(repr, MODES))}")
        if self.route not in ROUTES:
            problems.append(f"route {self.route!r} is not allowed; allowed: {', '.join(map(repr, ROUTES))}")
        if self.traversability is not None and not isinstance(self.traversability, Traversability):
            problems.append(f"traversability must be a rovsim.sim.traversability.Traversability or None, "
                            f"not {type(self.traversability).__name__}")
        if self.window is not None and not (isinstance(self.window, (int, float)) and math.isfinite(self.window) and self.window > 0):
            problems.append(f"window {self.window!r} must be None or a finite length > 0 [m]")
        if self.planner is not None and not isinstance(self.planner, PlannerOptions):
            problems.append(f"planner must be a rovsim.sim.map.path_planner.PlannerOptions or None, not {type(self.planner).__name__}")
        f = self.max_extra_factor
        if isinstance(f, bool) or not (isinstance(f, (int, float)) and math.isfinite(f) and f > 0):
            problems.append(f"max_extra_factor {f!r} must be a finite number > 0")
        if not problems and self.mode == "map" and self.mission.terrain.slope_mean != 0.0:
            problems.append(f"mode 'map' needs terrain.slope_mean = 0 (got {self.mission.terrain.slope_mean!r} rad): "
                            "an isotropic slope field has zero mean along every heading")
        if problems:
            raise ExecutorError("mission executor: " + "; ".join(problems))

    @property
    def team(self) -> int:
        """Team size r."""
        return self.plan.team

    def to_dict(self) -> dict:
        """Every field by name (what the results manifest records); ``designs`` only when given, so that a
        homogeneous team's manifest is the one it was before ``designs`` existed."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if not (f.name == "designs" and self.designs is None)}

    def design_of(self, j: int) -> RobotDesign:
        """Robot j's design: ``designs[j]``, or ``design`` for a homogeneous team."""
        return self.design if self.designs is None else self.designs[j]

    def for_robot(self, j: int) -> "MissionParams":
        """The parameters robot j drives with: ``self`` for a homogeneous team, else the same with
        ``design = designs[j]`` and no ``designs``."""
        if self.designs is None:
            return self
        return dataclasses.replace(self, design=self.designs[j], designs=None)

    @property
    def planner_options(self) -> PlannerOptions:
        """The leg planner's options map mode drives with: :attr:`planner` when given, else the mission's
        ``[planner]`` section (:meth:`PlannerOptions.from_mission`)."""
        return self.planner if self.planner is not None else PlannerOptions.from_mission(self.mission)

    @property
    def nominal_velocity(self) -> float:
        """v = 2(2h + L) of the design (Table E.1) [m/s]."""
        return float(self.mission.constants.velocity_factor * (2.0 * self.design.h + self.design.L))


# ----------------------------------------------------------------------------
# Results
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Segment:
    """One entry of a robot's timeline.

    Attributes
    ----------
    robot : int
    kind : str
        ``"drive"`` or ``"sample"``.
    start, end : float
        Times since the mission start [s].
    leg : int
        Index of the leg in the robot's route (the sample segment of a stop
        has the index of the leg that reached it).
    site : str
        ``"path:index"`` of the stop (empty for a leg that ends at no stop).
    samples : int
        Samples taken (sample segments; 0 for drives).
    distance : float
        Distance driven, detours included [m] (0 for sample segments).
    """

    robot: int
    kind: str
    start: float
    end: float
    leg: int
    site: str
    samples: int
    distance: float

    def to_dict(self) -> dict:
        return {"robot": self.robot, "kind": self.kind, "start_s": self.start, "end_s": self.end, "leg": self.leg,
                "site": self.site, "samples": self.samples, "distance_m": self.distance}


@dataclass(frozen=True)
class RobotRun:
    """One robot's simulated route.

    Attributes
    ----------
    robot : int
    status : str
        ``"ok"``, ``"diverged"`` (thesis mode, K_m >= 1), ``"blocked"`` (map
        mode: a certificate proves the leg has no path within the corridor W,
        or none at all for a ring) or ``"unresolved"`` (map mode: no path on
        the grids tried and no certificate); the robot stops at the first
        leg that is not ``"ok"``.
    finish_time : float
        Time of its last sample [s] (``inf`` unless ``status == "ok"``; 0 for an idle robot).
    travel_time : float
        Driving time, obstacle delays included [s].
    sampling_time : float
        Sampling time of the stops reached [s].
    planned_distance : float
        Straight-line length of the legs driven (the plan's, or up to the window) [m].
    driven_distance : float
        Distance driven, detours included [m].
    n_legs : int
        Legs driven.
    counts : dict
        Encounters per Table 3.3 class [-].
    delays : dict
        Time lost per class [s].
    segments : tuple of Segment
        The timeline (leg-by-leg routes only; empty for ``route="whole"``).
    tracks : tuple of ndarray
        Map mode with ``record_tracks``: each leg's driven track (N, 2) [m].
    leg_verdict : dict or None
        Map mode, a robot stopped by a leg that is not "ok": ``leg`` (its index),
        ``start_m``/``goal_m`` (A and B of the leg, world [m]), ``verdict``,
        ``words`` (what was shown), ``corridor_m`` (W that decided), ``resolution_m``
        (grid side; the finest tried when unresolved), ``attempts``, ``slope_cell_m``
        and ``certificate`` (the full
        :meth:`rovsim.sim.map.certificate.Certificate.to_dict` of a blocked leg, else None).
    """

    robot: int
    status: str
    finish_time: float
    travel_time: float
    sampling_time: float
    planned_distance: float
    driven_distance: float
    n_legs: int
    counts: dict
    delays: dict
    segments: tuple = ()
    tracks: tuple = field(default=(), repr=False)
    leg_verdict: dict | None = field(default=None, repr=False)

    @property
    def certificate(self) -> dict | None:
        """The full certificate (dict) of the leg that blocked this robot (None unless ``status == "blocked"``)."""
        return None if self.leg_verdict is None else self.leg_verdict.get("certificate")

    @property
    def certificate_id(self) -> int:
        """The reference of that certificate (:func:`certificate_id`; :data:`NO_CERTIFICATE` when none)."""
        if self.status != "blocked" or self.certificate is None:
            return NO_CERTIFICATE
        return certificate_id(self.robot, self.leg_verdict["leg"])

    def to_dict(self, tracks: bool = False) -> dict:
        d = {"robot": self.robot, "status": self.status, "finish_time_s": self.finish_time, "travel_time_s": self.travel_time,
             "sampling_time_s": self.sampling_time, "planned_distance_m": self.planned_distance,
             "driven_distance_m": self.driven_distance, "n_legs": self.n_legs,
             "counts": {c: int(self.counts[c]) for c in CLASSES}, "delays_s": {c: float(self.delays[c]) for c in CLASSES},
             "segments": [s.to_dict() for s in self.segments]}
        if tracks:
            d["tracks_m"] = [np.asarray(t).tolist() for t in self.tracks]
        if self.leg_verdict is not None:
            d["leg_verdict"] = self.leg_verdict
        return d


@dataclass(frozen=True)
class MissionRun:
    """One simulated mission (one replicate).

    Attributes
    ----------
    mode, route : str
        As in :class:`MissionParams` (map mode reports ``route="legs"``).
    completion_time : float
        The last robot's finish [s]; ``inf`` if any robot failed.
    last_robot : int
        The robot that finishes last (lowest number on ties; -1 if every robot is idle).
    status : str
        ``"ok"``; ``"blocked"`` when a robot is blocked (the first such robot's
        certificate is the replicate's); else the first failed robot's status
        (``"unresolved"`` is never reported as blocked).
    robots : tuple of RobotRun
    nominal_velocity : float
        v of the design [m/s].
    """

    mode: str
    route: str
    completion_time: float
    last_robot: int
    status: str
    robots: tuple
    nominal_velocity: float

    @property
    def team(self) -> int:
        return len(self.robots)

    @property
    def finish_times(self) -> np.ndarray:
        """Finish time of every robot [s]."""
        return np.array([r.finish_time for r in self.robots], float)

    @property
    def deciding_robot(self):
        """The :class:`RobotRun` whose status is the replicate's (the first such robot), or None when ``ok``."""
        return next((r for r in self.robots if r.status == self.status), None) if self.status != "ok" else None

    def to_record(self) -> dict:
        """The replicate's flat row (the :func:`mission_replicate` record; keys: :func:`record_columns`).

        :meth:`rovsim.analysis.record.ReplicateRecord.from_row` reads it:
        ``mission_time_s`` is NaN unless every robot finished; a blocked
        replicate carries its certificate's reference and summary
        (:data:`VERDICT_COLUMNS`), an unresolved one its finest grid and W.
        """
        who = self.deciding_robot
        rec = row_head(self.status, self.completion_time, sum(r.status != "ok" for r in self.robots),
                       float(sum(r.driven_distance for r in self.robots)),
                       who.certificate_id if who is not None else NO_CERTIFICATE)
        rec.update(verdict_columns(self.status, None if who is None else who.leg_verdict))
        rec["last_robot"] = self.last_robot
        rec["ok"] = self.status == "ok"
        rec["travel_time_s"] = float(sum(r.travel_time for r in self.robots))
        for c in CLASSES:
            rec[f"delay_s.{c}"] = float(sum(r.delays[c] for r in self.robots))
        for c in CLASSES:
            rec[f"count.{c}"] = int(sum(r.counts[c] for r in self.robots))
        for r in self.robots:
            rec[f"finish_s.r{r.robot}"] = r.finish_time
        for r in self.robots:
            rec[f"travel_s.r{r.robot}"] = r.travel_time
        return rec

    def to_dict(self, tracks: bool = False) -> dict:
        return {"schema": "rovsim.mission_run/1", "mode": self.mode, "route": self.route, "team": self.team,
                "completion_time_s": self.completion_time, "last_robot": self.last_robot, "status": self.status,
                "nominal_velocity_m_s": self.nominal_velocity, "robots": [r.to_dict(tracks) for r in self.robots]}


def row_head(status: str, completion_time: float, n_failed_robots: int, driven_distance: float,
             certificate: int = NO_CERTIFICATE) -> dict:
    """The :data:`ROW_HEAD` columns of a replicate row (both executors build their rows on it).

    ``mission_time_s`` is ``completion_time`` [s] when ``status == "ok"`` and
    NaN otherwise: a replicate that did not finish has no completion time.
    ``driven_distance`` [m]; ``certificate`` is :data:`NO_CERTIFICATE` unless blocked.
    """
    if status not in STATUS_CODES:
        raise ExecutorError(f"replicate status {status!r} is not allowed; allowed: {', '.join(STATUS_CODES)}")
    return {"status_code": STATUS_CODES[status], "mission_time_s": float(completion_time) if status == "ok" else math.nan,
            "n_failed_robots": int(n_failed_robots), "driven_distance_m": float(driven_distance),
            "certificate": int(certificate)}


def record_columns(team: int) -> tuple:
    """Names of the scalars in a :func:`mission_replicate` record for a team of ``team`` robots.

    :data:`ROW_HEAD` (``status_code`` (:data:`STATUS_CODES`), ``mission_time_s``
    [s] (NaN unless ``ok``), ``n_failed_robots``, ``driven_distance_m``
    (summed over robots) [m], ``certificate`` (:func:`certificate_id`)), then
    :data:`VERDICT_COLUMNS`, then ``last_robot``, ``ok``
    (0/1), ``travel_time_s`` (summed over robots) [s], ``delay_s.<class>``
    (summed over robots) [s], ``count.<class>`` (summed) [-], then per robot
    j ``finish_s.r<j>`` and ``travel_s.r<j>`` [s] (``finish_s`` is ``inf``
    for a robot that did not finish).
    """
    head = ROW_HEAD + VERDICT_COLUMNS + ("last_robot", "ok", "travel_time_s")
    return (head + tuple(f"delay_s.{c}" for c in CLASSES) + tuple(f"count.{c}" for c in CLASSES)
            + tuple(f"finish_s.r{j}" for j in range(team)) + tuple(f"travel_s.r{j}" for j in range(team)))


# ----------------------------------------------------------------------------
# Routes
# ----------------------------------------------------------------------------
def route_legs(robot_plan, window: float | None = None) -> tuple:
    """The legs a robot drives: ``robot_plan.legs()``, cut after ``window`` metres [m] if given.

    The leg that crosses ``window`` ends at the point ``window`` metres along
    the route, with ``stop=None`` (its stop is not reached); later legs are
    dropped.
    """
    legs = robot_plan.legs()
    if window is None:
        return legs
    out, done = [], 0.0
    for leg in legs:
        if done + leg.length <= window:
            out.append(leg)
            done += leg.length
            continue
        f = (window - done) / leg.length
        if f > 0.0:
            x1 = leg.x0 + f * (leg.x1 - leg.x0)
            y1 = leg.y0 + f * (leg.y1 - leg.y0)
            out.append(Leg(leg.x0, leg.y0, x1, y1, float(math.hypot(x1 - leg.x0, y1 - leg.y0)), None))
        break
    return tuple(out)


# ----------------------------------------------------------------------------
# The executor
# ----------------------------------------------------------------------------
def _zero_counts() -> tuple[dict, dict]:
    return {c: 0 for c in CLASSES}, {c: 0.0 for c in CLASSES}


def _whole_route(params: MissionParams, j: int, legs, child) -> RobotRun:
    """Thesis mode, one traverse of the robot's total planned distance."""
    counts, delays = _zero_counts()
    D = float(sum(leg.length for leg in legs))
    S = float(sum(leg.stop.sampling_time for leg in legs if leg.stop is not None))
    travel, driven, status = 0.0, 0.0, "ok"
    if D > 0.0:
        r = thesis_replicate(params.design, params.mission, D, seeds.child(child, 1, j), params.traversability,
                             max_extra_factor=params.max_extra_factor)
        travel, driven, status = r.time, r.distance, r.status
        counts, delays = dict(r.counts), dict(r.delays)
    finish = travel + S if status == "ok" else math.inf
    return RobotRun(j, status, finish, travel, S, D, driven, len(legs), counts, delays)


def _leg_by_leg(params: MissionParams, j: int, legs, child, tmap, record_tracks: bool) -> RobotRun:
    """Each leg its own traverse (thesis mode) or drive on the shared map (map mode); sample at each stop."""
    counts, delays = _zero_counts()
    t = travel = sampling = planned = driven = 0.0
    status, segments, tracks, n = "ok", [], [], 0
    verdict = None
    pos = None  # map mode: where the robot stopped last (a site is reached anywhere within the planner's site radius)
    for k, leg in enumerate(legs):
        if params.mode == "map":
            start = (leg.x0, leg.y0) if pos is None else pos
            r = traverse_leg(params.design, params.mission, start, (leg.x1, leg.y1), tmap, params.traversability,
                             record_tracks, planner=params.planner_options, fixed_start=pos is not None)
            if r.status == "ok":
                pos = tuple(r.info["end_xy"])
            else:
                verdict = leg_verdict_of(r, k, start, (leg.x1, leg.y1))
            if record_tracks and r.track is not None:
                tracks.append(np.asarray(r.track))
        elif leg.length > 0.0:
            r = thesis_replicate(params.design, params.mission, leg.length, seeds.child(child, 2, j, k), params.traversability,
                                 max_extra_factor=params.max_extra_factor)
        else:
            r = None  # a zero-length leg (a second visit to the same site) takes no time
        n += 1
        planned += leg.length
        site = leg.stop.site.label if leg.stop is not None else ""
        if r is not None:
            for c in CLASSES:
                counts[c] += r.counts[c]
                delays[c] += r.delays[c]
            driven += r.distance
            if r.status != "ok":
                status = r.status
                segments.append(Segment(j, "drive", t, math.inf, k, site, 0, r.distance))
                break
            segments.append(Segment(j, "drive", t, t + r.time, k, site, 0, r.distance))
            t += r.time
            travel += r.time
        if leg.stop is not None:
            s = leg.stop.sampling_time
            segments.append(Segment(j, "sample", t, t + s, k, site, leg.stop.samples, 0.0))
            t += s
            sampling += s
    finish = t if status == "ok" else math.inf
    return RobotRun(j, status, finish, travel, sampling, planned, driven, n, counts, delays, tuple(segments), tuple(tracks),
                    verdict)


def _as_seed_sequence(child) -> np.random.SeedSequence:
    try:
        return seeds.as_seed_sequence(child, "child")
    except seeds.SeedError:
        raise ExecutorError(f"child {child!r} must be a numpy.random.SeedSequence (a replicate's stream) or a seed int >= 0") from None


def replicate_map(params: MissionParams, child) -> TerrainMap:
    """The terrain map a map-mode replicate drives on (a pure function of ``child``: stream ``child + (0,)``).

    Built again from the same ``child`` it holds the same rocks, ditches and
    slope cells, so figures can show the ground a replicate met.
    """
    return TerrainMap.for_design(params.mission, seeds.child(_as_seed_sequence(child), 0), params.design)


def run_mission(params: MissionParams, child, *, record_tracks: bool = False) -> MissionRun:
    """Simulate one mission replicate and return everything about it.

    Parameters
    ----------
    params : MissionParams
    child : numpy.random.SeedSequence or int
        The replicate's stream (``rovsim.runtime.parallel.replicate_seed(seed, i)``
        for replicate i of a run); an int seed is wrapped in a SeedSequence.
        It is never spawned from (its state is not changed).
    record_tracks : bool
        Map mode: keep every leg's driven track (for figures).

    Returns
    -------
    MissionRun
        Robot j finishes at the sum of its legs' travel times plus its
        sampling times; the completion time is the largest finish.
    """
    if not isinstance(params, MissionParams):
        raise ExecutorError(f"params must be a rovsim.sim.mission.executor.MissionParams, not {type(params).__name__}")
    child = _as_seed_sequence(child)
    tmap = replicate_map(params, child) if params.mode == "map" else None
    return _assemble(params, [_robot(params, j, child, tmap, record_tracks) for j in range(len(params.plan.robots))])


def _robot(params: MissionParams, j: int, child, tmap, record_tracks: bool) -> RobotRun:
    """Robot j's run: its legs one by one (map mode, thesis legs) or its whole route as one traverse."""
    legs = route_legs(params.plan.robots[j], params.window)
    params = params.for_robot(j)  # a mixed team: robot j's own design (the same map and streams)
    if params.mode == "map" or params.route == "legs":
        return _leg_by_leg(params, j, legs, child, tmap, record_tracks)
    return _whole_route(params, j, legs, child)


def _assemble(params: MissionParams, robots) -> MissionRun:
    """The replicate from its robots' runs (robot j at index j): completion = the last finish."""
    leg_by_leg = params.mode == "map" or params.route == "legs"
    fin = np.array([r.finish_time for r in robots], float)
    failed = [r.status for r in robots if r.status != "ok"]
    busy = [r for r in robots if r.n_legs > 0]
    last = int(np.argmax(fin)) if busy else -1
    completion = float(fin.max()) if robots else 0.0
    status = "blocked" if "blocked" in failed else (failed[0] if failed else "ok")
    return MissionRun(params.mode, "legs" if leg_by_leg else "whole", completion, last, status,
                      tuple(robots), params.nominal_velocity)


def mission_replicate(child, params: MissionParams) -> dict:
    """The work unit of :func:`rovsim.runtime.parallel.run_replicates`: one replicate's small scalars.

    ``mission_replicate(child, params) == run_mission(params, child).to_record()``;
    the keys are :func:`record_columns` ``(params.team)``.
    """
    return run_mission(params, child).to_record()


# ----------------------------------------------------------------------------
# A map-mode replicate split into one task per robot
# ----------------------------------------------------------------------------
def mission_parts(params: MissionParams) -> int:
    """Parts of a replicate for :func:`mission_split`: one per robot in map mode, else 1 (the replicate runs whole).

    Map-mode robots drive independently on a map that is a pure function of
    the replicate's stream (each part rebuilds it, holding the same ground),
    and a robot's legs take minutes at the Viking Lander 1 density, so a
    replicate is worth splitting.  Thesis-mode replicates take milliseconds.
    """
    return len(params.plan.robots) if params.mode == "map" else 1


def mission_part(child, params: MissionParams, j: int) -> RobotRun:
    """Robot j of a replicate, alone (its own copy of the replicate's map in map mode)."""
    child = _as_seed_sequence(child)
    tmap = replicate_map(params, child) if params.mode == "map" else None
    return _robot(params, j, child, tmap, False)


def mission_combine(child, params: MissionParams, robots) -> dict:
    """The :func:`mission_replicate` record of a replicate from its robots' runs (robot j at index j)."""
    return _assemble(params, list(robots)).to_record()


def mission_part_order(params: MissionParams) -> list:
    """Robots longest planned route first (ties by index): the long ones start first, the short ones fill in."""
    length = [sum(leg.length for leg in route_legs(rp, params.window)) for rp in params.plan.robots]
    return sorted(range(len(length)), key=lambda j: (-length[j], j))


def mission_split():
    """The :class:`rovsim.runtime.parallel.Split` of :func:`mission_replicate`: one task per robot in map mode.

    ``mission_combine(child, p, [mission_part(child, p, j) for j ...]) ==
    mission_replicate(child, p)`` for every ``child`` and ``p``.
    """
    return Split(mission_parts, mission_part, mission_combine, mission_part_order)


def blocked_leg_verdict(child, params: MissionParams, certificate: int) -> dict:
    """The full verdict of a stored blocked replicate's leg, computed again from its stream (no failures).

    A replicate is a pure function of its ``child`` and ``params``, so the
    blocked robot (``certificate_leg(certificate)``) is driven again alone
    (:func:`mission_part`) and its :attr:`RobotRun.leg_verdict` returned: the
    certificate (``["certificate"]``, with its discs, cells and radii), the
    words, W and the leg.  For figures and users; replicates with failures:
    :func:`rovsim.sim.mission.failures.failure_leg_verdict`.

    Raises
    ------
    ExecutorError
        When the robot is not blocked on that leg (another stream or params).
    """
    j, k = certificate_leg(certificate)
    if params.mode != "map" or not 0 <= j < len(params.plan.robots):
        raise ExecutorError(f"certificate {certificate}: robot {j} of a map-mode plan is needed "
                            f"(mode {params.mode!r}, {len(params.plan.robots)} robots)")
    run = mission_part(child, params, j)
    if run.status != "blocked" or run.certificate_id != int(certificate):
        raise ExecutorError(f"certificate {certificate}: robot {j} is {run.status!r} when driven again"
                            + (f" (stopped on leg {run.leg_verdict['leg']})" if run.leg_verdict else "")
                            + f", not blocked on leg {k}: this is not the replicate's stream or params")
    return run.leg_verdict
