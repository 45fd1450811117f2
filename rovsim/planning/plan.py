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
* :func:`explicit_plan`: a plan written in the mission file (``[[plans]]``).

Planned travel time uses Eq. (3.9), E[T] = D / v_esl, for each leg.  All
lengths are in m, times in s, speeds in m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rovsim.io.mission import RovsimError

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
    "explicit_plan",
    "make_plan",
]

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
    """

    robots: tuple
    sites: tuple
    start: tuple
    return_to_start: bool = False
    planner: str = ""
    variant: str = ""
    planned_eslv: tuple = ()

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
        if eslv is not None:
            fin = self.finish_times(eslv)
            for r, t in zip(d["robots"], fin):
                r["finish_s"] = float(t)
            d["makespan_s"] = float(fin.max())
        return d


# ----------------------------------------------------------------------------
# Sites, helpers, validation
# ----------------------------------------------------------------------------
def _tasks_of(obj):
    tasks = getattr(obj, "tasks", obj)
    if not hasattr(tasks, "site_positions"):
        raise PlanError([("tasks", f"expected a Mission or rovsim.io.mission.Tasks, got {type(obj).__name__}")])
    return tasks


def sites_from_tasks(tasks) -> tuple:
    """Every :class:`Site` of a mission's tasks (``Mission`` or ``Tasks``), path by path, outward.

    Only the ``"radial_paths"`` layout of §4.1 exists; site positions come
    from :meth:`rovsim.io.mission.Tasks.site_positions`.
    """
    tasks = _tasks_of(tasks)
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
class _Geo:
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


def _score(geo, routes, v, ret) -> tuple:
    t = geo.times(routes, v, ret)
    return (float(t.max()), float(sum(geo.route_dist(n, ret) for n, _ in routes)))


# ----------------------------------------------------------------------------
# Natural plans (§4.2)
# ----------------------------------------------------------------------------
def _whole_path_routes(geo, r, style, ret):
    """Whole paths per robot: contiguous groups in angular order, larger groups first."""
    q, rem = divmod(len(geo.paths), r)
    routes, k = [], 0
    for i in range(r):
        group = geo.paths[k : k + q + (1 if i < rem else 0)]
        k += len(group)
        nodes: list = []
        for j, p in enumerate(group):
            out = geo.path_nodes[p]
            if style == "crossover":  # out along even, cross at the outer end, in along odd, cross at the inner end
                nodes += out if j % 2 == 0 else out[::-1]
            else:  # out-and-back: drive out, sample on the way back; the last path outward unless returning
                nodes += out if (j == len(group) - 1 and not ret) else out[::-1]
        routes.append((nodes, [int(geo.need[n]) for n in nodes]))
    return routes


def _serpentine(geo, first: int = 0, parity: int = 0) -> list:
    """Tour over every site: paths in angular order from ``first``, outward and inward alternately."""
    order = geo.paths[first:] + geo.paths[:first]
    tour: list = []
    for j, p in enumerate(order):
        tour += geo.path_nodes[p] if (j + parity) % 2 == 0 else geo.path_nodes[p][::-1]
    return tour


def _chunk_routes(geo, tour, bounds, ret):
    """Routes for sample-unit chunks [bounds[k], bounds[k+1]) of ``tour``, each oriented to start nearer."""
    units = np.repeat(np.asarray(tour, dtype=int), geo.need[tour])
    routes = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        nodes, qty = [], []
        for u in units[a:b]:
            if nodes and nodes[-1] == u:
                qty[-1] += 1
            else:
                nodes.append(int(u))
                qty.append(1)
        if nodes and not ret and geo.Dz[0, nodes[-1]] < geo.Dz[0, nodes[0]]:
            nodes, qty = nodes[::-1], qty[::-1]
        routes.append((nodes, qty))
    return routes


def _equal_bounds(total: int, r: int) -> list:
    q, rem = divmod(total, r)
    sizes = [q + 1] * rem + [q] * (r - rem)
    return [0, *np.cumsum(sizes).tolist()]


def _split_samples_routes(geo):
    """r = 2 n_paths: both robots of a path visit every site outward, splitting its samples."""
    routes = []
    for p in geo.paths:
        nodes = geo.path_nodes[p]
        for half in (0, 1):
            q = [(int(geo.need[n]) + 1 - half) // 2 for n in nodes]
            keep = [(n, k) for n, k in zip(nodes, q) if k > 0]
            routes.append(([n for n, _ in keep], [k for _, k in keep]))
    return routes


def _natural_candidates(geo, r, variant, ret):
    """{variant name: routes} for ``variant`` (or every rule that applies to r when "auto")."""
    n_paths = len(geo.paths)
    W = int(geo.need.sum())
    if variant == "auto":
        if r < n_paths:
            wanted = ("out_and_back", "crossover")
        elif r == 2 * n_paths and int(geo.need[1:-1].min()) >= 2:
            wanted = ("serpentine", "split_samples")
        else:
            wanted = ("serpentine",)
    else:
        if variant not in NATURAL_VARIANTS:
            raise PlanError([("variant", f"{variant!r}; allowed: 'auto', " + ", ".join(repr(v) for v in NATURAL_VARIANTS))])
        if variant == "split_samples" and r != 2 * n_paths:
            raise PlanError([("variant", f"'split_samples' needs a team of 2 x n_paths = {2 * n_paths}, got {r}")])
        wanted = (variant,)
    out = {}
    for name in wanted:
        if name in ("out_and_back", "crossover"):
            routes = _whole_path_routes(geo, min(r, n_paths), name, ret)
        elif name == "split_samples":
            routes = _split_samples_routes(geo)
        else:
            routes = _chunk_routes(geo, _serpentine(geo), _equal_bounds(W, r), ret)
        routes += [([], [])] * (r - len(routes))
        label = name
        if name == "serpentine" and r == n_paths:
            label = "one_path_each"
        elif name == "serpentine" and r == 2 * n_paths:
            label = "split_sites"
        out[label] = routes
    return out


def _prepare(tasks, team, eslv):
    team = check_team(team)
    t = _tasks_of(tasks)
    return team, _Geo(sites_from_tasks(t), (t.start_x, t.start_y)), team_speeds(eslv, team)


def _natural_routes(geo, team, v, variant, ret):
    cands = _natural_candidates(geo, team, variant, ret)
    best = min(cands, key=lambda k: _score(geo, cands[k], v, ret))
    return best, cands[best]


def natural_plan(tasks, team: int, eslv, *, variant: str = "auto", return_to_start: bool = False) -> TeamPlan:
    """The thesis's natural plan (§4.2) for a team of ``team`` robots.

    Parameters
    ----------
    tasks : Mission or rovsim.io.mission.Tasks
        The mission whose sites are planned.
    team : int
        Team size r >= 1.
    eslv : float or sequence of float
        ESLV of every robot [m/s] (Eq. 3.15), used to choose between variants
        by planned makespan (ties: shorter total distance).
    variant : str
        ``"auto"`` (the rule for r below) or one of :data:`NATURAL_VARIANTS`.
    return_to_start : bool
        Add a last leg back to the start (default False: robots stay out).

    Notes
    -----
    ``"auto"``: r < n_paths: whole paths per robot (contiguous groups,
    ceil/floor of n_paths / r each), either ``"out_and_back"`` (drive out,
    sample on the way back, the last path sampled outward) or ``"crossover"``
    (out along one path, cross at the outer end to the neighbour, back in,
    cross at the inner end...), whichever has the smaller makespan.  Otherwise
    the serpentine tour (path 0 out, path 1 in, path 2 out, ...) is cut into r
    contiguous chunks of equal sample count (differing by at most one sample),
    each driven from its end nearer the start.  For r = n_paths this is one
    path each; for r = 2 n_paths it is two robots per path splitting the sites
    (``"split_sites"``), compared with ``"split_samples"`` (both robots visit
    every site and take half its samples).
    """
    team, geo, v = _prepare(tasks, team, eslv)
    name, routes = _natural_routes(geo, team, v, variant, return_to_start)
    return geo.to_plan(routes, return_to_start, "natural", name, v)


# ----------------------------------------------------------------------------
# Makespan planner: exact min-max partition of serpentine tours (construction)
# ----------------------------------------------------------------------------
def _dp_partition(geo, tour, v, ret):
    """Optimal split of ``tour`` (in sample units) into <= r contiguous chunks minimising the makespan.

    Chunk [i, j) costs (approach + along-tour distance) / v_k + sampling, the
    approach being the nearer end (or both ends when returning).  Dynamic
    programme over robots: f_k(j) = min(f_{k-1}(j), min_i max(f_{k-1}(i), T_k(i, j))).
    """
    units = np.repeat(np.asarray(tour, dtype=int), geo.need[tour])
    n = len(units)
    r = min(len(v), n)  # more robots than samples: the rest stay idle
    cum = np.concatenate([[0.0], np.cumsum(geo.Dz[units[:-1], units[1:]])])
    app = geo.Dz[0, units]
    S = np.concatenate([[0.0], np.cumsum(geo.tsamp[units])])
    appr = (app[:, None] + app[None, :]) if ret else np.minimum(app[:, None], app[None, :])
    dist = cum[None, :] - cum[:, None] + appr  # [first unit i, last unit l]
    dist[np.tril_indices(n, -1)] = np.inf
    samp = S[None, 1:] - S[:-1, None]
    f = np.full(n + 1, np.inf)
    f[0] = 0.0
    back = np.full((r, n + 1), -1, dtype=int)
    cols = np.arange(n)
    Tk, vk = None, None
    for k in range(r):
        if v[k] != vk:
            Tk, vk = dist / v[k] + samp, v[k]
        cand = np.maximum(f[:n, None], Tk)
        arg = cand.argmin(axis=0)
        g = cand[arg, cols]
        better = g < f[1:]
        f[1:] = np.where(better, g, f[1:])
        back[k, 1:][better] = arg[better]
    bounds_by_robot = [None] * r
    j = n
    for k in range(r - 1, -1, -1):
        i = back[k, j]
        if i >= 0:
            bounds_by_robot[k] = (i, j)
            j = i
    routes = []
    for b in bounds_by_robot:
        routes += _chunk_routes(geo, tour, list(b), ret) if b else [([], [])]
    return routes + [([], [])] * (len(v) - r)


# ----------------------------------------------------------------------------
# Local search
# ----------------------------------------------------------------------------
class _LocalSearch:
    """Improve the critical (last-finishing) robot: 2-opt and or-opt in its route,
    and moves of whole stops or some samples to other robots."""

    def __init__(self, geo, routes, v, ret):
        self.g, self.v, self.ret = geo, np.asarray(v, float), ret
        self.nodes = [list(n) for n, _ in routes]
        self.qty = [list(q) for _, q in routes]
        self.r = len(routes)
        self.member = np.zeros((self.r, geo.E + 1), dtype=bool)
        for b, nodes in enumerate(self.nodes):
            self.member[b, nodes] = True
        self.dist = np.array([geo.route_dist(n, ret) for n in self.nodes])
        self.samp = np.array([float(np.dot(q, geo.tsamp[n])) if n else 0.0 for n, q in zip(self.nodes, self.qty)])

    def routes(self):
        return [(list(n), list(q)) for n, q in zip(self.nodes, self.qty)]

    def times(self):
        return self.dist / self.v + self.samp

    def _refresh(self, b):
        self.dist[b] = self.g.route_dist(self.nodes[b], self.ret)
        self.samp[b] = float(np.dot(self.qty[b], self.g.tsamp[self.nodes[b]])) if self.nodes[b] else 0.0
        self.member[b] = False
        self.member[b, self.nodes[b]] = True

    def _seq(self, b):
        return np.array([0, *self.nodes[b], self.g.end(self.ret)])

    def two_opt(self, a, tol) -> bool:
        """Best segment reversal of route a (Euclidean distances are symmetric)."""
        P, Dz = self._seq(a), self.g.Dz
        m = len(P) - 2
        if m < 2:
            return False
        x, y, z = P[:m], P[1 : m + 1], P[2 : m + 2]  # p[i-1], p[i], p[i+1] for i = 1..m
        delta = Dz[x[:, None], y[None, :]] + Dz[y[:, None], z[None, :]] - Dz[x, y][:, None] - Dz[y, z][None, :]
        delta[np.tril_indices(m)] = 0.0
        i, j = np.unravel_index(int(delta.argmin()), delta.shape)
        if delta[i, j] >= -tol:
            return False
        self.nodes[a][i : j + 1] = self.nodes[a][i : j + 1][::-1]
        self.qty[a][i : j + 1] = self.qty[a][i : j + 1][::-1]
        self._refresh(a)
        return True

    def or_opt(self, a, tol) -> bool:
        """Best move of a run of 1-3 stops elsewhere in route a, either orientation."""
        Dz, nodes = self.g.Dz, self.nodes[a]
        m = len(nodes)
        best = (-tol, None)
        for L in (1, 2, 3):
            for i in range(0, m - L + 1):
                seg = nodes[i : i + L]
                rest = nodes[:i] + nodes[i + L :]
                P = np.array([0, *nodes, self.g.end(self.ret)])
                gain = Dz[P[i], P[i + 1]] + Dz[P[i + L], P[i + L + 1]] - Dz[P[i], P[i + L + 1]]
                R = np.array([0, *rest, self.g.end(self.ret)])
                u, w = R[:-1], R[1:]
                for rev in (False, True):
                    s0, s1 = (seg[-1], seg[0]) if rev else (seg[0], seg[-1])
                    cost = Dz[u, s0] + Dz[s1, w] - Dz[u, w] - gain
                    cost[i] = np.inf  # putting it back where it was
                    k = int(cost.argmin())
                    if cost[k] < best[0]:
                        best = (cost[k], (i, L, k, rev))
        if best[1] is None:
            return False
        i, L, k, rev = best[1]
        seg_n, seg_q = nodes[i : i + L], self.qty[a][i : i + L]
        if rev:
            seg_n, seg_q = seg_n[::-1], seg_q[::-1]
        rest_n = nodes[:i] + nodes[i + L :]
        rest_q = self.qty[a][:i] + self.qty[a][i + L :]
        self.nodes[a] = rest_n[:k] + seg_n + rest_n[k:]
        self.qty[a] = rest_q[:k] + seg_q + rest_q[k:]
        self._refresh(a)
        return True

    def _insertion(self):
        """Edge arrays of every route, grouped by robot (for vectorised cheapest insertion)."""
        U, W, starts = [], [], []
        for b in range(self.r):
            P = self._seq(b)
            starts.append(sum(len(x) for x in U))
            U.append(P[:-1])
            W.append(P[1:])
        return np.concatenate(U), np.concatenate(W), np.array(starts)

    def transfer(self, a, T, tol) -> bool:
        """Best move of a whole stop, or of some of its samples, from robot a to another robot."""
        if self.r < 2 or not self.nodes[a]:
            return False
        Dz, tsamp = self.g.Dz, self.g.tsamp
        U, W, starts = self._insertion()
        P = self._seq(a)
        gains = Dz[P[:-2], P[1:-1]] + Dz[P[1:-1], P[2:]] - Dz[P[:-2], P[2:]]
        best = (T[a] - tol, None)
        for idx, (s, q) in enumerate(zip(self.nodes[a], self.qty[a])):
            t = tsamp[s]
            ins = np.minimum.reduceat(Dz[U, s] + Dz[s, W] - Dz[U, W], starts)
            ins[self.member[:, s]] = 0.0
            ins[a] = np.inf
            extra = T + ins / self.v  # b's time with the visit, before sampling
            ta = (self.dist[a] - gains[idx]) / self.v[a] + self.samp[a] - q * t
            score = np.maximum(ta, extra + q * t)
            b = int(score.argmin())
            if score[b] < best[0]:
                best = (score[b], (idx, b, q))
            if q > 1 and t > 0:
                m_star = (T[a] - extra) / (2.0 * t)
                for m in (np.floor(m_star), np.ceil(m_star)):
                    m = np.clip(m, 1, q - 1)
                    score = np.maximum(T[a] - m * t, extra + m * t)
                    b = int(score.argmin())
                    if score[b] < best[0]:
                        best = (score[b], (idx, b, int(m[b])))
        if best[1] is None:
            return False
        idx, b, m = best[1]
        s = self.nodes[a][idx]
        if m == self.qty[a][idx]:
            del self.nodes[a][idx], self.qty[a][idx]
        else:
            self.qty[a][idx] -= m
        if self.member[b, s]:
            self.qty[b][self.nodes[b].index(s)] += m
        else:
            Pb = self._seq(b)
            k = int((Dz[Pb[:-1], s] + Dz[s, Pb[1:]] - Dz[Pb[:-1], Pb[1:]]).argmin())
            self.nodes[b].insert(k, s)
            self.qty[b].insert(k, m)
        self._refresh(a)
        self._refresh(b)
        return True

    def run(self, max_moves: int):
        for _ in range(max_moves):
            T = self.times()
            a = int(T.argmax())
            tol = 1e-12 * max(T[a], 1.0)
            if not (self.two_opt(a, tol) or self.transfer(a, T, tol) or self.or_opt(a, tol)):
                break
        return self.routes()

    def polish(self):
        """Shorten every robot's own route (2-opt, or-opt): no finish time grows."""
        for b in range(self.r):
            for _ in range(20 * (len(self.nodes[b]) + 1)):
                tol = 1e-12 * max(self.dist[b], 1.0)
                if not (self.two_opt(b, tol) or self.or_opt(b, tol)):
                    break
        return self.routes()

    def kick(self, rng, n_moves: int):
        """Random perturbation: move whole stops to random robots at their cheapest position."""
        for _ in range(n_moves):
            owners = [b for b in range(self.r) if self.nodes[b]]
            a = int(rng.choice(owners))
            b = int(rng.integers(self.r - 1))
            b += b >= a
            idx = int(rng.integers(len(self.nodes[a])))
            s, q = self.nodes[a].pop(idx), self.qty[a].pop(idx)
            if self.member[b, s]:
                self.qty[b][self.nodes[b].index(s)] += q
            else:
                Pb, Dz = self._seq(b), self.g.Dz
                k = int((Dz[Pb[:-1], s] + Dz[s, Pb[1:]] - Dz[Pb[:-1], Pb[1:]]).argmin())
                self.nodes[b].insert(k, s)
                self.qty[b].insert(k, q)
            self._refresh(a)
            self._refresh(b)


def makespan_plan(tasks, team: int, eslv, *, rng=None, return_to_start: bool = False,
                  restarts: int = 6, max_moves: int | None = None) -> TeamPlan:
    """A plan minimising the planned makespan max_i(D_i / v_esl,i + S_i).

    Parameters
    ----------
    tasks : Mission or rovsim.io.mission.Tasks
    team : int
        Team size r >= 1.
    eslv : float or sequence of float
        ESLV of every robot [m/s] (Eq. 3.15); travel time of a leg is
        length / ESLV (Eq. 3.9).
    rng : int, numpy.random.Generator or None
        Seeds the perturbations of the iterated local search.
    return_to_start : bool
        Include a last leg back to the start in every robot's route.
    restarts : int
        Random perturbation + local search rounds after the first descent.
    max_moves : int, optional
        Cap on improving moves per descent (default 20 x (sites + r)).

    Notes
    -----
    Construction: for four serpentine tours (starting outward or inward, at
    path 0 or 1) an exact dynamic programme cuts the tour, at sample
    granularity, into <= r contiguous chunks minimising the makespan.  Local
    search then repeatedly improves the last robot to finish: 2-opt and
    or-opt in its route, and moves of a whole stop or of some samples to
    another robot (cheapest insertion).  It starts from the best construction
    and from :func:`natural_plan`; the best result is kept, so the plan is
    never worse than the natural plan.  Same ``rng`` -> same plan.
    """
    team, geo, v = _prepare(tasks, team, eslv)
    gen = np.random.default_rng(rng)
    restarts = int(restarts)
    if restarts < 0:
        raise PlanError([("restarts", f"{restarts!r}: must be an integer >= 0")])
    moves = int(max_moves) if max_moves is not None else 20 * (len(geo.sites) + team)
    ret = return_to_start
    nat_name, nat = _natural_routes(geo, team, v, "auto", ret)
    tours = [_serpentine(geo, first % len(geo.paths), parity) for first in (0, 1) for parity in (0, 1)]
    built = min((_dp_partition(geo, t, v, ret) for t in tours), key=lambda rt: _score(geo, rt, v, ret))
    results = [("natural+search", _LocalSearch(geo, nat, v, ret).run(moves)),
               ("partition+search", _LocalSearch(geo, built, v, ret).run(moves))]
    best_name, best = min(results, key=lambda nr: _score(geo, nr[1], v, ret))
    for _ in range(restarts):
        ls = _LocalSearch(geo, best, v, ret)
        if sum(len(n) for n in ls.nodes) == 0 or team < 2:
            break
        ls.kick(gen, max(1, len(geo.sites) // (10 * team) + 1))
        cand = ls.run(moves)
        if _score(geo, cand, v, ret) < _score(geo, best, v, ret):
            best_name, best = best_name.split("+")[0] + "+search+kick", cand
    best = _LocalSearch(geo, best, v, ret).polish()
    plan = geo.to_plan(best, ret, "makespan", best_name, v)
    natural = geo.to_plan(nat, ret, "makespan", f"natural:{nat_name}", v)
    # Guarantee on the plans' own arithmetic (the search used a distance matrix).
    return plan if plan.makespan(v) <= natural.makespan(v) else natural


# ----------------------------------------------------------------------------
# Explicit plans and dispatch
# ----------------------------------------------------------------------------
def explicit_plan(mission, team: int, *, return_to_start: bool = False) -> TeamPlan:
    """The plan for ``team`` robots written in the mission file's ``[[plans]]`` (see docs/planning.md)."""
    team = check_team(team)
    plans = getattr(mission, "plans", ())
    match = [p for p in plans if p.team == team]
    if not match:
        have = ", ".join(str(p.team) for p in plans) or "none"
        raise PlanError([("plans", f"the mission has no explicit plan for team {team} (plans for teams: {have})")])
    sites = sites_from_tasks(mission)
    start = (mission.tasks.start_x, mission.tasks.start_y)
    by_key = {s.key: s for s in sites}
    robots = tuple(RobotPlan(i, tuple(Stop(by_key[(p, k)], q) for p, k, q in stops), start, return_to_start)
                   for i, stops in enumerate(match[0].robots))
    return validate_plan(TeamPlan(robots, sites, start, return_to_start, "explicit", match[0].name))


def make_plan(mission, team: int, eslv=None, planner: str = "natural", *, rng=None, **options) -> TeamPlan:
    """Dispatch to :func:`natural_plan`, :func:`makespan_plan` or :func:`explicit_plan`.

    ``eslv`` [m/s] is required by the natural and makespan planners; extra
    keyword ``options`` go to the planner.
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
