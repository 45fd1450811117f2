"""Plan data: sites, stops, legs, robot and team plans, their checks, and the geometry planners share.

See :mod:`rovsim.planning.plan` for the planners.  Lengths in m, times in s, speeds in m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rovsim.errors import RovsimError

__all__ = ["PLANNERS", "NATURAL_VARIANTS", "PlanError", "Site", "Stop", "Leg", "RobotPlan", "TeamPlan", "tasks_of",
           "sites_from_tasks", "path_lengths", "team_speeds", "check_team", "validate_plan", "format_stops",
           "PlanGeometry", "plan_score", "prepare"]

#: Planner names accepted by :func:`make_plan` and ``rovsim plan --planner``.
PLANNERS = ("natural", "makespan", "explicit")

#: Variants of :func:`natural_plan` (``variant="auto"`` picks per team size).
NATURAL_VARIANTS = ("out_and_back", "crossover", "serpentine", "split_samples")


class PlanError(RovsimError):
    """A bad planner argument or an invalid plan; ``problems`` lists (field, message) pairs."""

    def __init__(self, problems: list[tuple[str, str]], source: str = "plan"):
        self.problems = list(problems)
        lines = [f"{source}: {len(self.problems)} problem(s):"] + [f"  - {f}: {m}" for f, m in self.problems]
        super().__init__("\n".join(lines))


# ----------------------------------------------------------------------------
# Data
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Site:
    """A sampling site.

    Attributes
    ----------
    path : int
        Path number, 0-based, in angular order.
    index : int
        Site number along the path, 0 = nearest the start.
    x, y : float
        Position [m].
    samples : int
        Samples the mission requires here.
    sample_time : float
        Time to take one sample [s].
    """

    path: int
    index: int
    x: float
    y: float
    samples: int
    sample_time: float

    @property
    def key(self) -> tuple[int, int]:
        """``(path, index)``."""
        return (self.path, self.index)

    @property
    def label(self) -> str:
        """``"path:index"``, the mission-file spelling."""
        return f"{self.path}:{self.index}"

    def to_dict(self) -> dict:
        return {"path": self.path, "site": self.index, "x_m": self.x, "y_m": self.y,
                "samples": self.samples, "sample_time_s": self.sample_time}


@dataclass(frozen=True)
class Stop:
    """One visit of a robot to a site, taking ``samples`` (>= 1) of its samples."""

    site: Site
    samples: int

    @property
    def x(self) -> float:
        return self.site.x

    @property
    def y(self) -> float:
        return self.site.y

    @property
    def sampling_time(self) -> float:
        """Time spent sampling at this stop [s]."""
        return self.samples * self.site.sample_time

    def to_dict(self) -> dict:
        return {"path": self.site.path, "site": self.site.index, "samples": self.samples,
                "x_m": self.site.x, "y_m": self.site.y}


@dataclass(frozen=True)
class Leg:
    """A straight leg from (x0, y0) to (x1, y1) [m], ending at ``stop`` (None: the return leg)."""

    x0: float
    y0: float
    x1: float
    y1: float
    length: float  #: straight-line length [m]
    stop: Stop | None


@dataclass(frozen=True)
class RobotPlan:
    """One robot's ordered stops.

    Attributes
    ----------
    robot : int
        Robot number, 0-based.
    stops : tuple of Stop
        Visited in this order, starting from ``start``.
    start : tuple of float
        Start point (x, y) [m].
    return_to_start : bool
        Whether a last leg drives back to ``start``.
    """

    robot: int
    stops: tuple
    start: tuple
    return_to_start: bool = False

    def waypoints(self) -> np.ndarray:
        """Array (k, 2) [m]: the start, every stop, and the start again if returning."""
        pts = [self.start] + [(s.x, s.y) for s in self.stops]
        if self.return_to_start and self.stops:
            pts.append(self.start)
        return np.asarray(pts, dtype=float).reshape(-1, 2)

    def leg_lengths(self) -> np.ndarray:
        """Straight-line length of every leg [m]."""
        w = self.waypoints()
        return np.hypot(w[1:, 0] - w[:-1, 0], w[1:, 1] - w[:-1, 1])

    def legs(self) -> tuple:
        """Every :class:`Leg`, in driving order (what the executor drives)."""
        w, lengths = self.waypoints(), self.leg_lengths()
        ends = list(self.stops) + [None] * (len(lengths) - len(self.stops))
        return tuple(Leg(float(w[i, 0]), float(w[i, 1]), float(w[i + 1, 0]), float(w[i + 1, 1]), float(lengths[i]), ends[i])
                     for i in range(len(lengths)))

    @property
    def distance(self) -> float:
        """Planned straight-line driving distance [m]."""
        return float(self.leg_lengths().sum())

    @property
    def n_samples(self) -> int:
        return int(sum(s.samples for s in self.stops))

    @property
    def sampling_time(self) -> float:
        """Total sampling time [s]."""
        return float(sum(s.sampling_time for s in self.stops))

    def finish_time(self, eslv: float) -> float:
        """Planned finish D / v_esl + S [s] (Eq. 3.9 plus sampling); ``eslv`` [m/s]."""
        return self.distance / float(eslv) + self.sampling_time

    def to_dict(self) -> dict:
        return {"robot": self.robot, "stops": [s.to_dict() for s in self.stops], "stops_text": format_stops(self.stops),
                "distance_m": self.distance, "samples": self.n_samples, "sampling_time_s": self.sampling_time}


@dataclass(frozen=True)
class TeamPlan:
    """A plan for a team: one :class:`RobotPlan` per robot.

    Attributes
    ----------
    robots : tuple of RobotPlan
        ``robots[i].robot == i``.  A robot may have no stops (it stays idle).
    sites : tuple of Site
        Every site of the mission (the samples the plan must take).
    start : tuple of float
        Start point (x, y) [m].
    return_to_start : bool
        Whether the robots drive back to the start at the end.
    planner : str
        ``"natural"``, ``"makespan"`` or ``"explicit"``.
    variant : str
        The plan's shape (e.g. ``"crossover"``); see docs/planning.md.
    planned_eslv : tuple of float
        Per-robot ESLV [m/s] the planner used (empty if it used none).
    robot_types : tuple of str
        The robot type (``[[team.types]]`` name) of every robot of a mixed
        team; empty for the homogeneous team (docs/mixed-teams.md).
    """

    robots: tuple
    sites: tuple
    start: tuple
    return_to_start: bool = False
    planner: str = ""
    variant: str = ""
    planned_eslv: tuple = ()
    robot_types: tuple = ()

    @property
    def team(self) -> int:
        """Team size r."""
        return len(self.robots)

    @property
    def distances(self) -> np.ndarray:
        """Planned distance of each robot [m]."""
        return np.array([r.distance for r in self.robots])

    @property
    def total_distance(self) -> float:
        """Sum over robots of the planned straight-line distance [m]."""
        return float(self.distances.sum())

    @property
    def sampling_times(self) -> np.ndarray:
        """Sampling time of each robot [s]."""
        return np.array([r.sampling_time for r in self.robots])

    @property
    def total_sampling_time(self) -> float:
        """Sum of the sampling time of every required sample [s]."""
        return float(sum(s.samples * s.sample_time for s in self.sites))

    def finish_times(self, eslv) -> np.ndarray:
        """Planned finish of each robot, D_i / v_esl,i + S_i [s]; ``eslv`` [m/s], scalar or per robot."""
        v = team_speeds(eslv, self.team)
        return self.distances / v + self.sampling_times

    def makespan(self, eslv) -> float:
        """Planned mission completion time, the last robot's finish [s]."""
        return float(self.finish_times(eslv).max())

    def sample_counts(self) -> dict:
        """Samples taken per site key, summed over robots."""
        out: dict = {}
        for r in self.robots:
            for s in r.stops:
                out[s.site.key] = out.get(s.site.key, 0) + s.samples
        return out

    def to_dict(self, eslv=None) -> dict:
        """JSON-ready dict (schema ``rovsim.plan/1``); with ``eslv`` [m/s] also the finish times."""
        d = {
            "schema": "rovsim.plan/1",
            "planner": self.planner,
            "variant": self.variant,
            "team": self.team,
            "return_to_start": self.return_to_start,
            "start_m": list(self.start),
            "planned_eslv_m_s": list(self.planned_eslv),
            "total_distance_m": self.total_distance,
            "total_sampling_time_s": self.total_sampling_time,
            "robots": [r.to_dict() for r in self.robots],
        }
        if self.robot_types:  # a mixed team only, so a homogeneous plan's JSON is what it was
            d["robot_types"] = list(self.robot_types)
            for r, name in zip(d["robots"], self.robot_types):
                r["type"] = name
        if eslv is not None:
            fin = self.finish_times(eslv)
            for r, t in zip(d["robots"], fin):
                r["finish_s"] = float(t)
            d["makespan_s"] = float(fin.max())
        return d


# ----------------------------------------------------------------------------
# Sites, helpers, validation
# ----------------------------------------------------------------------------
def tasks_of(obj):
    tasks = getattr(obj, "tasks", obj)
    if not hasattr(tasks, "site_positions"):
        raise PlanError([("tasks", f"expected a Mission or rovsim.io.mission.Tasks, got {type(obj).__name__}")])
    return tasks


def sites_from_tasks(tasks) -> tuple:
    """Every :class:`Site` of a mission's tasks (``Mission`` or ``Tasks``), path by path, outward.

    Only the ``"radial_paths"`` layout of §4.1 exists; site positions come
    from :meth:`rovsim.io.mission.Tasks.site_positions`.
    """
    tasks = tasks_of(tasks)
    if tasks.layout != "radial_paths":
        raise PlanError([("tasks.layout", f"{tasks.layout!r} is not supported; allowed: 'radial_paths'")])
    xy = tasks.site_positions()
    return tuple(
        Site(int(p), int(k), float(xy[p, k, 0]), float(xy[p, k, 1]), int(tasks.samples_per_site), float(tasks.sample_time))
        for p in range(xy.shape[0])
        for k in range(xy.shape[1])
    )


def path_lengths(sites, start) -> dict:
    """Length of each path [m]: the straight distance from ``start`` [m] to its farthest site.

    For the radial layout this is first_site_distance + (sites_per_path - 1)
    x site_spacing (12 km on the Mars mission).
    """
    out: dict = {}
    for s in sites:
        out[s.path] = max(out.get(s.path, 0.0), math.hypot(s.x - start[0], s.y - start[1]))
    return out


def team_speeds(eslv, team: int) -> np.ndarray:
    """ESLV per robot [m/s] from a scalar or a length-``team`` sequence; clear errors otherwise."""
    try:
        v = np.asarray(eslv, dtype=float)
    except (TypeError, ValueError):
        raise PlanError([("eslv", f"{eslv!r} is not a number or a sequence of numbers [m/s]")]) from None
    if v.ndim == 0:
        v = np.full(team, float(v))
    if v.shape != (team,):
        raise PlanError([("eslv", f"needs one value or {team} (one per robot), got shape {v.shape}")])
    if not np.all(np.isfinite(v) & (v > 0)):
        raise PlanError([("eslv", f"{eslv!r}: every ESLV must be finite and > 0 m/s "
                                   "(a design with K_m >= 1 has no finite ESLV)")])
    return v


def check_team(team) -> int:
    if isinstance(team, bool) or not isinstance(team, (int, np.integer)) or team < 1:
        raise PlanError([("team", f"{team!r}: must be an integer >= 1")])
    return int(team)


def validate_plan(plan: TeamPlan, sites=None) -> TeamPlan:
    """Check a plan; return it unchanged or raise :class:`PlanError` listing every problem.

    A valid plan has robots numbered 0..r-1, every stop at a site of ``sites``
    (default ``plan.sites``) with an integer number of samples >= 1, and takes
    every required sample exactly once (the samples of a site may be spread
    over several stops, by one robot or several).
    """
    sites = plan.sites if sites is None else tuple(sites)
    by_key = {s.key: s for s in sites}
    problems = []
    if not plan.robots:
        problems.append(("robots", "a plan needs at least one robot"))
    if plan.robot_types and len(plan.robot_types) != len(plan.robots):
        problems.append(("robot_types", f"names {len(plan.robot_types)} type(s) for {len(plan.robots)} robot(s); "
                                        "give one per robot"))
    for i, r in enumerate(plan.robots):
        if r.robot != i:
            problems.append((f"robots[{i}].robot", f"is {r.robot!r}, expected {i}"))
        for j, s in enumerate(r.stops):
            where = f"robots[{i}].stops[{j}]"
            if isinstance(s.samples, bool) or not isinstance(s.samples, (int, np.integer)) or s.samples < 1:
                problems.append((where, f"samples = {s.samples!r}; must be an integer >= 1"))
            if by_key.get(s.site.key) != s.site:
                problems.append((where, f"site {s.site.label} is not a site of this mission"))
    counts = plan.sample_counts()
    wrong = [(s, counts.get(s.key, 0)) for s in sites if counts.get(s.key, 0) != s.samples]
    if wrong:
        listed = ", ".join(f"{s.label} takes {n} of {s.samples}" for s, n in wrong[:6]) + (" ..." if len(wrong) > 6 else "")
        problems.append(("samples", f"every required sample must be taken exactly once; {len(wrong)} site(s) wrong: {listed}"))
    if problems:
        raise PlanError(problems)
    return plan


def format_stops(stops) -> list:
    """Compact stop list in the mission-file syntax: runs ``"path:first-last[:samples]"``.

    ``[samples]`` is written only when a stop takes fewer than all its site's samples.
    """
    out: list = []
    run: list = []

    def flush():
        if run:
            a, b = run[0], run[-1]
            q = "" if a.samples == a.site.samples else f":{a.samples}"
            rng_ = f"{a.site.index}" if len(run) == 1 else f"{a.site.index}-{b.site.index}"
            out.append(f"{a.site.path}:{rng_}{q}")

    for s in stops:
        if run:
            last = run[-1]
            step = s.site.index - last.site.index
            prev_step = (last.site.index - run[-2].site.index) if len(run) > 1 else step
            if s.site.path == last.site.path and s.samples == last.samples and abs(step) == 1 and step == prev_step:
                run.append(s)
                continue
            flush()
        run = [s]
    flush()
    return out


# ----------------------------------------------------------------------------
# Internal geometry: node 0 is the start, nodes 1..n the sites, node n+1 ("E")
# a virtual end at distance 0 from everything (open routes end there).
# ----------------------------------------------------------------------------
class PlanGeometry:
    """Distances and sample needs of a task set: node 0 the start, 1..n the sites, n+1 a virtual open end."""

    def __init__(self, sites, start):
        self.sites = tuple(sites)
        self.start = (float(start[0]), float(start[1]))
        n = len(self.sites)
        xy = np.array([self.start] + [(s.x, s.y) for s in self.sites], dtype=float).reshape(-1, 2)
        self.Dz = np.zeros((n + 2, n + 2))
        self.Dz[: n + 1, : n + 1] = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
        self.E = n + 1
        self.need = np.array([0] + [s.samples for s in self.sites] + [0], dtype=int)
        self.tsamp = np.array([0.0] + [s.sample_time for s in self.sites] + [0.0])
        self.paths = sorted({s.path for s in self.sites})
        self.path_nodes = {p: [i + 1 for i, s in sorted(enumerate(self.sites), key=lambda t: t[1].index) if s.path == p]
                           for p in self.paths}

    def end(self, ret: bool) -> int:
        return 0 if ret else self.E

    def route_dist(self, nodes, ret: bool) -> float:
        seq = np.array([0, *nodes, self.end(ret)]) if nodes else np.array([0, 0])
        return float(self.Dz[seq[:-1], seq[1:]].sum())

    def times(self, routes, v, ret) -> np.ndarray:
        return np.array([self.route_dist(n, ret) / v[i] + float(np.dot(q, self.tsamp[n])) if n else 0.0
                         for i, (n, q) in enumerate(routes)])

    def to_plan(self, routes, ret, planner, variant, v=None) -> TeamPlan:
        robots = tuple(
            RobotPlan(i, tuple(Stop(self.sites[node - 1], int(q)) for node, q in zip(nodes, qty)), self.start, ret)
            for i, (nodes, qty) in enumerate(routes)
        )
        plan = TeamPlan(robots, self.sites, self.start, ret, planner, variant, tuple(float(x) for x in v) if v is not None else ())
        return validate_plan(plan)


def plan_score(geo, routes, v, ret) -> tuple:
    """(planned makespan [s], total planned distance [m]) of ``routes``; lower is better, in that order."""
    t = geo.times(routes, v, ret)
    return (float(t.max()), float(sum(geo.route_dist(n, ret) for n, _ in routes)))




def prepare(tasks, team, eslv):
    """(team size, :class:`PlanGeometry`, per-robot speeds [m/s]) for a planner."""
    team = check_team(team)
    t = tasks_of(tasks)
    return team, PlanGeometry(sites_from_tasks(t), (t.start_x, t.start_y)), team_speeds(eslv, team)
