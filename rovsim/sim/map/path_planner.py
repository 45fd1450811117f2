"""Minimum-time planner for one map-mode leg A -> B inside a corridor.

The robot's centre must stay (y + C + 2 b_w)/2 from the centre of every rock
or ditch larger than its y* (a keep-out disc); crossable ones cost their
Eq. (3.2) delay; each move is judged on the slope cells it crosses by its own
heading (pitch g·u against θ_up / θ_dn, roll |g × u| against the crosshill
limit θ_cs of Eq. B.3); climbing costs the Eq. (3.5) delay by height climbed.

Search (:mod:`rovsim.sim.map.grid_kernels`): a 32-connected grid of side h in the
leg frame, searched window by window along the corridor (a receding horizon):
each window searches from the robot's committed position over
[t - back, t + window + lookahead] x a lateral band for the best node of the
window's far edge (cost + straight time to B; in the last window, the goal
site's node with the least cost + approach), and the path to it is
committed up to t + window and string-pulled.  The window search is A*
with h(n) = |n - B| / v: every move costs at least its length / v
(crossing delays and climbing only add), so h is consistent, and with each
target left through a sink edge of cost its straight time to B (or its
approach) the first sink popped is the target a full Dijkstra would pick,
with the same optimal value (ties aside).  When no target is reachable A*
has exhausted the reachable set, exactly as Dijkstra does.  Measured
(``benchmarks/window_search.py --quick``: both searches on the same windows
of 1 km legs, one process, 3 runs): with full knowledge A* settles 13-19 %
fewer nodes and is 1.03-1.17 x faster (the heuristic is weak there: paths
cost 1.2-1.3 x their straight time); with the sensing radius, whose windows
are mostly unseen flat ground, 7-16 x fewer nodes and 4.8-10 x faster.
The band is widened (x2, up to the corridor
half-width W) when no far node is reachable or the path touches the band's
edge.  When even the full corridor width fails, an exact cut test decides:
Dijkstra seeded from *every* free node of the window's back edge; if that
cannot reach the far edge (or B), no path through the corridor exists at this
resolution and the leg is "blocked" (reason "corridor"; "goal" when the far
edge is reachable but B is not); otherwise the committed path is backed up
window by window (doubling) until the search gets through, and the leg is
"blocked" with reason "start" only when the search from A itself fails.
Blocking is therefore decided by exhausting the reachable grid set, never by
a search budget.

In the crossing-delay field the Eq. (3.2) delay of a crossable disc is spread
over its inflated area as δ / (πR/2) per metre of path (πR/2 is the mean chord
of a disc of radius R for straight lines at random offsets), so the search
sees the expected delay of a path; the traverse's reported time charges each
disc touched by the final path exactly once (:mod:`rovsim.sim.map.agent`).

Units: lengths [m], times [s], angles [rad].
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from rovsim.sim.map import grid_kernels as gs
from rovsim.sim.leg_params import LegParams, TraverseError
from rovsim.sim.map.terrain_map import BUMP, TerrainMap

#: Default sensing radius [m] of the limited-perception mode: of the order of the range of a Mars
#: rover's hazard cameras (the MER and Curiosity hazard-avoidance maps reach about 3 m ahead).
DEFAULT_SENSING_RADIUS = 3.0

__all__ = ["DEFAULT_SENSING_RADIUS", "PlannerOptions", "Blocked", "LegPlan", "PlanStats", "LegFrame", "MapSource", "DiscSource", "LegPlanner", "plan_leg", "plan_on_discs"]


@dataclass(frozen=True)
class PlannerOptions:
    """Options of the leg planner.

    Attributes
    ----------
    corridor : float
        Half-width W of the corridor round the line A -> B [m].  Default 25 m,
        by measurement at the Viking Lander 1 density (``benchmarks/map_planner.py``):
        on 1 km legs the optimal paths wander 7-25 m off the line (a lateral
        offset costs almost nothing: 25 m over 1 km lengthens the leg by
        0.03 %), and with W = 25 m vs 60 m the measured legs finish alike
        (1 km, Table 4.3, seed 3: ESLV 0.776 vs 0.767 m/s).  A narrower
        corridor blocks legs (10 m does at this density); a wider one costs
        search time only where the band must widen.
    resolution : float or None
        Grid side h [m]; None: width / 10 (8 cm for the Table 4.3 design, 11 cm for the 12-robot optimum).
        Passages narrower than the footprint plus about h/2 on each side may
        be missed (the conservative edge test, see :mod:`rovsim.sim.map.grid_kernels`).
    window, lookahead : float
        Committed length per search window and the extra length searched
        beyond it [m].
    band : float
        Initial half-width of a window's lateral band round the robot [m].
    back : float
        Length searched behind the robot's position [m].
    site_radius : float
        A site is an area: the goal B is reached at any free point within this
        distance [m] of it (rocks often ring a point at this density, and a
        robot sent to sample a site stops where it can), and the robot samples
        where it stops.  The search charges the offset twice its driving time,
        so the site itself is chosen whenever it can be reached, and an empty
        map gives D / v exactly.  No straight approach is driven: the planned
        path ends at the stopping point, and the next leg starts there
        (``fixed_start``).  The first leg of a robot starts at any free point
        within this distance of the mission's start (the robot is deployed
        there), so a start under a rock moves to free ground.
    site_radius_max : float
        When the site is enclosed (no path reaches any point within the site
        radius) the radius is doubled up to this value [m] before the leg is
        declared "blocked" with reason "start" or "goal".  At the Viking
        Lander 1 density pockets of free ground ringed by rocks are common
        for the Table 4.3 design (its keep-out discs cover about 58 % of the
        ground); a mission planner would move such a site by a few metres.
    sensing_radius : float or None
        None: full knowledge of the map.  Otherwise the robot knows only what
        came within this distance [m] of where it has been (see
        :mod:`rovsim.sim.map.agent`).
    max_look : int
        String pulling tries shortcuts over at most this many grid vertices.
    on_blocked : {"widen", "fail"}
        What :func:`rovsim.sim.map.leg_verdict.decide_leg` does when no path
        is found within ``corridor``: "widen" doubles the corridor half-width
        up to ``max_corridor`` before the leg counts as blocked, "fail" keeps it.
    max_corridor : float
        The widest half-width tried with ``on_blocked = "widen"`` [m].
    min_resolution : float or None
        The finest grid side tried when no path is found and no certificate
        proves that none exists [m]; None: a quarter of the initial grid side.
    max_nodes : int
        Work limit per 400 m of leg: grid nodes settled over all its searches
        (every attempt of :func:`rovsim.sim.map.leg_verdict.decide_leg`, which
        allows a leg of length D max_nodes × max(1, D / 400 m):
        :func:`rovsim.sim.map.leg_verdict.work_limit`).  When it is spent the
        search stops (reason "work limit"), and the leg is blocked only if a
        certificate proves it, otherwise unresolved.  Default 2e7:
        a 400 m leg of the 12-robot optimum at the Viking Lander 1 density
        settles about 1e6; the limit binds only near obstacle percolation,
        where widening to 100 m and refining to h0/4 settle 2e7-5e7 nodes
        (30-45 s) per leg.
    """

    corridor: float = 25.0
    resolution: float | None = None
    window: float = 30.0
    lookahead: float = 8.0
    band: float = 4.0
    back: float = 2.0
    site_radius: float = 2.0
    site_radius_max: float = 8.0
    sensing_radius: float | None = None
    max_look: int = 160
    on_blocked: str = "widen"
    max_corridor: float = 100.0
    min_resolution: float | None = None
    max_nodes: int = 20_000_000

    @classmethod
    def from_mission(cls, mission, **overrides) -> "PlannerOptions":
        """The options of ``mission``'s ``[planner]`` section (:class:`rovsim.io.sections.Planner`), validated.

        ``overrides`` replace any field by name (``corridor=50.0``, ``sensing_radius=3.0``, SI); the
        fields the section does not hold keep their defaults.  A mission without the section gives
        ``PlannerOptions()``.
        """
        sec = mission.planner
        vals = {name: getattr(sec, name) for name in ("corridor", "max_corridor", "on_blocked", "resolution",
                                                      "min_resolution", "site_radius", "site_radius_max")}
        names = tuple(cls.__dataclass_fields__)
        unknown = sorted(set(overrides) - set(names))
        if unknown:
            raise TraverseError(f"unknown planner option(s) {', '.join(unknown)}; allowed: {', '.join(names)}")
        return cls(**{**vals, **overrides}).validated()

    def validated(self) -> "PlannerOptions":
        for name in ("corridor", "window", "lookahead", "band", "back", "site_radius", "site_radius_max", "max_corridor"):
            val = getattr(self, name)
            if not (isinstance(val, (int, float)) and np.isfinite(val) and val > 0):
                raise TraverseError(f"planner option {name} = {val!r} must be a finite length > 0 [m]")
        for name in ("resolution", "sensing_radius", "min_resolution"):
            val = getattr(self, name)
            if val is not None and not (isinstance(val, (int, float)) and np.isfinite(val) and val > 0):
                raise TraverseError(f"planner option {name} = {val!r} must be a finite length > 0 [m] or None")
        if not (isinstance(self.max_look, int) and self.max_look >= 2):
            raise TraverseError(f"planner option max_look = {self.max_look!r} must be an integer >= 2")
        if isinstance(self.max_nodes, bool) or not (isinstance(self.max_nodes, int) and self.max_nodes >= 1):
            raise TraverseError(f"planner option max_nodes = {self.max_nodes!r} must be an integer >= 1")
        if self.on_blocked not in ("widen", "fail"):
            raise TraverseError(f"planner option on_blocked = {self.on_blocked!r} is not allowed; allowed: 'widen', 'fail'")
        if self.max_corridor < self.corridor:
            raise TraverseError(f"planner option max_corridor = {self.max_corridor!r} m must be >= corridor = {self.corridor!r} m")
        return self


@dataclass(frozen=True)
class Blocked:
    """Why and where a leg is blocked.

    Attributes
    ----------
    reason : str
        "corridor" (no path crosses the corridor), "start" (A is enclosed),
        "goal" (B is enclosed), "trapped" (limited perception: the robot has
        driven to a place it cannot leave, e.g. down a slope it cannot climb back),
        "work limit" (``PlannerOptions.max_nodes`` spent: nothing decided).  On one
        grid and in one corridor: :mod:`rovsim.sim.map.leg_verdict` makes the verdict.
    t, d : float
        Farthest point reached, leg frame [m].
    x, y : float
        The same point, world frame [m].
    """

    reason: str
    t: float
    d: float
    x: float
    y: float


@dataclass
class PlanStats:
    """Work done by the planner (for benchmarks and diagnostics)."""

    windows: int = 0
    widenings: int = 0
    backups: int = 0
    cut_tests: int = 0
    nodes: int = 0  # grid nodes settled by the window searches
    max_band: float = 0.0
    max_excursion: float = 0.0
    site_growths: int = 0


@dataclass
class LegPlan:
    """A planned leg: world vertices of the any-angle path, or why it is blocked."""

    points: np.ndarray
    status: str
    blocked: Blocked | None
    resolution: float
    stats: PlanStats = field(default_factory=PlanStats)


# ----------------------------------------------------------------------------
# A search window
# ----------------------------------------------------------------------------
@dataclass
class Scene:
    """Obstacles and slope cells of a region, leg frame (what one window searches)."""

    kt: np.ndarray  # keep-out disc centres t, d [m] and radii [m]
    kd: np.ndarray
    kR: np.ndarray
    ct: np.ndarray  # crossable discs: centres, radii [m], Eq. (3.2) delay [s]
    cd: np.ndarray
    cR: np.ndarray
    cdelay: np.ndarray
    gvec: np.ndarray  # slope vectors (nx, ny, 2) [rad] of cells cx0.., cy0..
    cx0: int
    cy0: int
    kid: np.ndarray | None = None  # map ids of the keep-out and crossable discs
    cid: np.ndarray | None = None


class LegFrame:
    """Leg frame of A -> B: t along the leg, d to its left."""

    def __init__(self, A, B):
        self.A = np.asarray(A, float)
        self.B = np.asarray(B, float)
        delta = self.B - self.A
        self.D = float(np.hypot(*delta))
        self.heading = math.atan2(delta[1], delta[0]) if self.D > 0 else 0.0
        self.ex, self.ey = math.cos(self.heading), math.sin(self.heading)

    def to_leg(self, x, y):
        dx = np.asarray(x) - self.A[0]
        dy = np.asarray(y) - self.A[1]
        return dx * self.ex + dy * self.ey, -dx * self.ey + dy * self.ex

    def to_world(self, t, d):
        t = np.asarray(t, float)
        d = np.asarray(d, float)
        return self.A[0] + t * self.ex - d * self.ey, self.A[1] + t * self.ey + d * self.ex


class MapSource:
    """Obstacles and slopes of a :class:`TerrainMap` as seen by one design, leg frame.

    Every rock and ditch is kept, those whose disc covers A or B too: the
    start and goal sites are areas (``PlannerOptions.site_radius``), and the
    robot stops on free ground within them.

    Each obstacle tile of the map is read once: its rocks and ditches are
    transformed to the leg frame and classified (keep-out or crossable,
    Eq. (3.2) delay) and kept in a small LRU cache (``cache_tiles``); a window
    gathers the tiles that can hold a disc centre it needs (those not cached
    are read together), keeps the centres inside its rectangle and sorts them by t.  The slope cells of a window are
    read from the map directly.
    """

    def __init__(self, p: LegParams, tmap: TerrainMap, frame: LegFrame, *, cache_tiles: int = 1024):
        self.p = p
        self.map = tmap
        self.frame = frame
        self.a = tmap.slope_cell
        self.reach = 0.5 * p.width + max(tmap.reach(BUMP), tmap.reach(1))
        self._tiles = OrderedDict()  # (I, J) -> leg-frame (keep-out arrays, crossable arrays) of the tile
        self._cache_max = int(cache_tiles)

    def _cells(self, t_lo, t_hi, d_lo, d_hi):
        cx, cy = self.frame.to_world(np.array([t_lo, t_lo, t_hi, t_hi]), np.array([d_lo, d_hi, d_lo, d_hi]))
        return (int(math.floor(cx.min() / self.a)) - 1, int(math.floor(cx.max() / self.a)) + 1,
                int(math.floor(cy.min() / self.a)) - 1, int(math.floor(cy.max() / self.a)) + 1)

    def _read_tiles(self, tiles):
        """Read obstacle ``tiles`` (pairs (I, J)) from the map into the cache, leg frame.

        A tile is held as (f (4, n): t, d, R [m], Eq. (3.2) delay [s]; keep-out flags; ids) of its
        rocks and ditches in map order.
        """
        f = self.frame
        obs, counts = self.map.obstacles_by_tile(tiles)
        t, d = f.to_leg(obs["x"], obs["y"])
        diam = obs["diameter"]
        R = 0.5 * (diam + self.p.width)
        bump = obs["kind"] == BUMP
        limit = np.where(bump, self.p.bump_limit, self.p.ditch_limit)
        keep_out = diam > limit
        tstar = np.where(bump, self.p.t_star_bump, self.p.t_star_ditch)
        delay = tstar * diam / limit  # Eq. (3.2)
        cols = np.stack([t, d, R, delay])
        ids = obs["id"]
        cuts = np.cumsum(counts)[:-1].tolist()
        for key, c, k, i in zip(tiles, np.split(cols, cuts, axis=1), np.split(keep_out, cuts), np.split(ids, cuts)):
            self._tiles[key] = (c, k, i)

    def _tiles_over(self, t_lo, t_hi, d_lo, d_hi):
        """Obstacle tiles (I, J) whose square may reach the leg-frame rectangle (1 µm of slack for rounding)."""
        T = self.map.tile_size
        f = self.frame
        cx, cy = f.to_world(np.array([t_lo, t_lo, t_hi, t_hi]), np.array([d_lo, d_hi, d_lo, d_hi]))
        I, J = np.meshgrid(np.arange(int(math.floor(cx.min() / T)) - 1, int(math.floor(cx.max() / T)) + 2),
                           np.arange(int(math.floor(cy.min() / T)) - 1, int(math.floor(cy.max() / T)) + 2), indexing="ij")
        tc, dc = f.to_leg((I.ravel() + 0.5) * T, (J.ravel() + 0.5) * T)
        gap_t = np.maximum(np.maximum(t_lo - tc, tc - t_hi), 0.0)
        gap_d = np.maximum(np.maximum(d_lo - dc, dc - d_hi), 0.0)
        # a point of the tile lies within T/sqrt(2) of the tile's centre
        near = np.hypot(gap_t, gap_d) <= T * math.sqrt(0.5) + 1e-6
        return I.ravel()[near].tolist(), J.ravel()[near].tolist()

    def load(self, t_lo, t_hi, d_lo, d_hi, margin):
        """Discs whose inflated radius may reach the rectangle grown by ``margin``, and the slope cells over it.

        The discs are those with centre t in [t_lo - e, t_hi + e), d in
        [d_lo - e, d_hi + e] (e = ``margin`` + the largest disc radius
        expected), sorted by t.
        """
        ext = margin + self.reach  # a disc centre farther than this from the rectangle cannot touch it
        t0, t1, d0, d1 = t_lo - ext, t_hi + ext, d_lo - ext, d_hi + ext
        keys = list(zip(*self._tiles_over(t0, t1, d0, d1)))
        cache = self._tiles
        missing = [key for key in keys if key not in cache]
        if missing:
            self._read_tiles(missing)
        parts = []
        for key in keys:
            cache.move_to_end(key)
            parts.append(cache[key])
        if parts:
            cols = np.concatenate([q[0] for q in parts], axis=1)
            keep = np.concatenate([q[1] for q in parts])
            ids = np.concatenate([q[2] for q in parts])
        else:
            cols, keep, ids = np.zeros((4, 0)), np.zeros(0, bool), np.zeros(0, np.int64)
        while len(cache) > self._cache_max:
            cache.popitem(last=False)
        ts, ds = cols[0], cols[1]
        inside = (ts >= t0) & (ts < t1) & (ds >= d0) & (ds <= d1)
        out = []
        for which in (keep, ~keep):
            sel = np.nonzero(inside & which)[0]
            sel = sel[_stable_argsort(ts[sel])]
            out.append((cols[0][sel], cols[1][sel], cols[2][sel], cols[3][sel], ids[sel]))  # contiguous, for the kernels
        (kt, kd, kR, _, kid), (ct, cd, cR, cdelay, cid) = out
        cx0, cx1, cy0, cy1 = self._cells(t_lo - margin, t_hi + margin, d_lo - margin, d_hi + margin)
        gv = self.map.slope_grid(cx0, cx1, cy0, cy1)
        return Scene(kt, kd, kR, ct, cd, cR, cdelay, gv, cx0, cy0, kid, cid)


def _stable_argsort(a):
    """``np.argsort(a, kind="stable")`` of a float array: an unstable sort when ``a`` has no ties (the
    permutation that sorts distinct keys is unique, and the unstable sort is about 3 x faster)."""
    order = np.argsort(a)
    s = a[order]
    if s.size > 1 and np.any(s[1:] == s[:-1]):
        order = np.argsort(a, kind="stable")
    return order


#: Side of the buckets of the search's exact disc checks, in grid sides.
FAT_BUCKET = 4.0


class Window:
    """Rasterised search window (grid of side h, nodes on the global leg-frame lattice)."""

    def __init__(self, planner: "LegPlanner", i_lo, i_hi, j_lo, j_hi, scene: Scene):
        h = planner.h
        self.i_lo, self.j_lo = i_lo, j_lo
        self.ni, self.nj = i_hi - i_lo + 1, j_hi - j_lo + 1
        self.t0, self.d0 = i_lo * h, j_lo * h
        self.scene = scene
        self._buckets = None
        self._fat = None
        p = planner.p
        cap = 2.5 * h
        self.clr = np.full((self.ni, self.nj), cap)
        gs.stamp_clearance(self.clr, self.t0, self.d0, h, scene.kt, scene.kd, scene.kR, cap)
        self.gam = np.zeros((self.ni, self.nj))
        if scene.ct.size:
            gs.stamp_cost(self.gam, self.t0, self.d0, h, scene.ct, scene.cd, scene.cR, scene.cdelay / (0.5 * math.pi * scene.cR))
        m = gs.SLOPE_MARGIN
        self.masks = np.stack([gs.slope_masks(scene.gvec, planner.ux, planner.uy, p.theta_up, p.theta_dn, p.theta_cs),
                               gs.slope_masks(scene.gvec, planner.ux, planner.uy, p.theta_up - m, p.theta_dn - m, p.theta_cs - m)])
        f = planner.frame
        frame = gs.CellFrame(float(f.A[0]), float(f.A[1]), float(f.ex), float(f.ey), float(planner.a), int(scene.cx0),
                             int(scene.cy0))
        self.cell = gs.node_cells(float(self.t0), float(self.d0), float(h), self.ni, self.nj, frame)
        self.grid = gs.WindowGrid(float(self.t0), float(self.d0), float(h), self.clr, self.gam)
        self.slopes = gs.SlopeField(np.ascontiguousarray(scene.gvec, dtype=float), self.masks, self.cell, frame,
                                    float(p.theta_up), float(p.theta_dn), float(p.theta_cs))

    def fat_buckets(self, planner) -> gs.FatDiscBuckets:
        """The keep-out discs in buckets of about 4 grid sides (a move's box touches 1-4 of them), built once."""
        if self._fat is None:
            s = self.scene
            self._fat = gs.bucket_fat_discs(s.kt, s.kd, s.kR, FAT_BUCKET * planner.h)
        return self._fat

    def search(self, planner, seeds, seed_cost):
        cost, par = gs.dijkstra(self.grid, self.slopes, self.fat_buckets(planner), planner.model, seeds, seed_cost)
        planner.stats.nodes += int(np.isfinite(cost).sum())
        return cost, par

    def search_to(self, planner, seeds, seed_cost, exit_cost):
        """A* to the target nodes (``exit_cost`` finite, flat): (cost, par, best local (i, j) or None).

        When no target is reachable the search has settled every reachable
        node and ``cost`` is the full Dijkstra's; otherwise it is final only
        at settled nodes (backtrack from ``best`` only).
        """
        cost, par, best, settled = gs.astar(self.grid, self.slopes, self.fat_buckets(planner), planner.model, seeds,
                                            seed_cost, float(planner.frame.D), 0.0, exit_cost)
        planner.stats.nodes += settled
        return cost, par, (None if best < 0 else (best // self.nj, best % self.nj))

    def node(self, i, j):
        return (i - self.i_lo) * self.nj + (j - self.j_lo)

    def backtrack(self, par, li, lj):
        """Grid path (local indices) from a source to node (li, lj)."""
        return gs.backtrack(par, int(li), int(lj), gs.DIRS)

    def buckets(self) -> gs.DiscBuckets:
        s = self.scene
        return gs.bucket_discs(s.kt, s.kd, s.kR, max(0.5, float(s.kR.max()) if s.kR.size else 0.5))

    def string_pull(self, planner, ti, tj):
        """Any-angle vertices (leg frame) of the grid path (local indices ti, tj)."""
        h = planner.h
        pt = self.t0 + ti * h
        pd = self.d0 + tj * h
        if self._buckets is None:
            self._buckets = self.buckets()
        keep = gs.string_pull(pt, pd, self.grid, self.slopes, self._buckets, planner.model, planner.opts.max_look)
        return ti[keep], tj[keep]


# ----------------------------------------------------------------------------
# The planner
# ----------------------------------------------------------------------------
class Sensed:
    """What a robot with a sensing radius r has seen: every place within r of a point it stopped at.

    A disc is known once its keep-out (or contact) radius reaches within r of
    such a point; a slope cell once it comes within r.  Unknown ground is
    planned on as free and flat.  A move shorter than r from the last stop
    therefore only meets known discs and cells: what the robot drives is
    checked against the true map.
    """

    def __init__(self, radius: float):
        self.r = radius
        self.pts = []  # leg-frame stops (t, d)
        self.known = set()  # map ids of the discs seen

    def add(self, t, d):
        self.pts.append((float(t), float(d)))

    def filter(self, scene: Scene, planner: "LegPlanner", t_lo: float, t_hi: float) -> Scene:
        P = np.asarray(self.pts)
        reach = self.r + planner.margin + planner.source.reach
        P = P[(P[:, 0] >= t_lo - reach) & (P[:, 0] <= t_hi + reach)]
        o = np.argsort(P[:, 0], kind="stable")
        pt, pd = P[o, 0], P[o, 1]
        seen = self.known.__contains__
        kk = np.fromiter(map(seen, scene.kid.tolist()), bool, scene.kid.size)
        kc = np.fromiter(map(seen, scene.cid.tolist()), bool, scene.cid.size)
        # discs not known yet: seen now if within r of a stop (the known ones stay known)
        for ids, t, d, R, k in ((scene.kid, scene.kt, scene.kd, scene.kR, kk), (scene.cid, scene.ct, scene.cd, scene.cR, kc)):
            u = np.nonzero(~k)[0]
            if u.size:
                new = u[gs.near_any(t[u], d[u], R[u], pt, pd, self.r)]
                self.known.update(ids[new].tolist())
                k[new] = True
        # slope cells: known when the square comes within r of a stop (distance from a point to a square)
        nx, ny = scene.gvec.shape[:2]
        wx, wy = planner.frame.to_world(P[:, 0], P[:, 1])
        known = gs.cells_near(nx, ny, scene.cx0, scene.cy0, planner.a, np.atleast_1d(wx), np.atleast_1d(wy), self.r)
        g = np.where(known[..., None], scene.gvec, 0.0)
        return Scene(scene.kt[kk], scene.kd[kk], scene.kR[kk], scene.ct[kc], scene.cd[kc], scene.cR[kc], scene.cdelay[kc], g,
                     scene.cx0, scene.cy0, scene.kid[kk], scene.cid[kc])


@dataclass
class _Walk:
    """A leg being planned: the committed path (global lattice vertices) and the window state [nodes]."""

    pts_i: list
    pts_j: list
    b0: int  # initial half-width of the band
    bk0: int  # rows searched behind the robot
    b: int  # current half-width of the band
    bk: int  # current rows behind (sensing: doubled to search back out of a dead end)
    need_hi: int = 0  # after a dead end, every later window must reach past this row (no receding-horizon oscillation)

    @classmethod
    def start(cls, planner: "LegPlanner") -> "_Walk":
        o, h = planner.opts, planner.h
        b0 = max(2, int(round(o.band / h)))
        bk0 = max(1, int(round(o.back / h)))
        return cls([0], [0], b0, bk0, b0, bk0)


class _FullKnowledge:
    """Knowledge policy of :meth:`LegPlanner.plan` with the whole map known.

    Each window reaches ``window`` + ``lookahead`` past the robot and its path
    is committed for ``window``.  When even the full corridor width finds no
    target, the exact cut test (Dijkstra from every free node of the
    window's back edge) decides whether the leg is blocked; otherwise the
    committed path is backed up window by window (doubling) and searched again.
    """

    def __init__(self, planner: "LegPlanner"):
        o, h = planner.opts, planner.h
        self.planner = planner
        self.walk = _Walk.start(planner)
        self.wi = max(1, int(round(o.window / h)))  # committed rows per window
        self.la = max(1, int(round(o.lookahead / h)))
        self.ahead = self.wi + self.la  # rows searched past the robot
        self.marks = [0]  # index in the path of the end of each committed window
        self.backs = 1  # windows to back up at the next dead end

    def at_start(self) -> bool:
        return len(self.walk.pts_i) == 1

    def aims_at_goal(self, final: bool, i_hi: int) -> bool:
        return final

    def dead_end(self, win: Window, cost, final: bool, i_lo: int, i_hi: int):
        """No target on the full corridor width: a blocked :class:`LegPlan`, or None to search again."""
        p, w = self.planner, self.walk
        # exact cut test: can anything crossing the window's back edge get through?
        p.stats.cut_tests += 1
        free0 = np.nonzero(win.clr[0] > 0.0)[0]
        cc, _ = win.search(p, free0.astype(np.int64), np.zeros(free0.size))
        far_ok = bool(np.any(np.isfinite(cc[-1])))
        if final:
            gn, _ = p._site_nodes(win, p.iB)
            got = bool(np.any(np.isfinite(cc.ravel()[gn])))
        else:
            got = far_ok
        if not got:
            reason = "goal" if (final and far_ok) else "corridor"
            if reason == "goal" and p._grow_site(1):
                return None
            return p._result(w.pts_i, w.pts_j, "blocked", p._blocked(reason, win, cc))
        if len(self.marks) <= 1:
            if i_lo > p.i_min:  # the way on may start behind A: search further back (up to the corridor's end)
                w.bk *= 2
                w.need_hi = max(w.need_hi, i_hi)
                p.stats.backups += 1
                return None
            if not p.fixed_start and p._grow_site(0):
                w.bk = w.bk0
                return None
            return p._result(w.pts_i, w.pts_j, "blocked", p._blocked("start", win, cost))
        # back up the committed path and search again from further back
        p.stats.backups += 1
        k = min(self.backs, len(self.marks) - 1)
        cut = self.marks[-1 - k]
        del self.marks[len(self.marks) - k:]
        del w.pts_i[cut + 1:]
        del w.pts_j[cut + 1:]
        # the next windows must reach past the dead end, by a lookahead that doubles with every back-up
        # (a dead end deeper than one lookahead is then passed in O(log depth) back-ups, not one per lookahead)
        w.need_hi = max(w.need_hi, i_hi) + self.la * self.backs
        self.backs *= 2
        return None

    def advance(self, win: Window, ti, tj, goal: bool, final: bool, iP: int) -> bool:
        """Commit the window's path (local ti, tj) up to ``window`` past row iP; True when the leg is finished.

        A window stretched past a dead end (``need_hi``) commits its path up to a lookahead before its far
        edge: that stretch was searched with the dead end in view, and searching it again window by
        window would repeat the long search once per window.
        """
        p, w = self.planner, self.walk
        if not final:
            gi = ti + win.i_lo
            reach = max(iP + self.wi, w.need_hi - self.la)
            stop = int(np.argmax(gi > reach)) if np.any(gi > reach) else ti.size
            ti, tj = ti[:max(stop, 2)], tj[:max(stop, 2)]
        if len(w.pts_i) == 1:  # the robot starts at the best point of the start site, or leaves A by a straight move
            p._set_start(w, int(ti[0] + win.i_lo), int(tj[0] + win.j_lo))
        p._commit(w, win, ti, tj)
        self.marks.append(len(w.pts_i) - 1)
        if w.pts_i[-1] >= w.need_hi:
            w.need_hi = 0
            self.backs = 1
            w.bk = w.bk0
        return final


class _Sensing:
    """Knowledge policy of :meth:`LegPlanner.plan` with a sensing radius r (:class:`Sensed`).

    Each window reaches r + ``lookahead`` past the robot and is searched on
    what has been seen; the robot drives at most r along the plan (so only
    seen ground), looks again and replans.  At a dead end the search reaches
    further back (doubling: the robot may drive back out); when it already
    reaches the corridor's start the robot is enclosed ("start", "trapped")
    or the goal is ("goal").
    """

    def __init__(self, planner: "LegPlanner"):
        o, h = planner.opts, planner.h
        self.planner = planner
        self.walk = _Walk.start(planner)
        self.sens = planner.sensed
        self.ahead = max(1, int(round((self.sens.r + o.lookahead) / h)))
        self.started = False
        self.stuck_at = None
        self.sens.add(0.0, 0.0)

    def at_start(self) -> bool:
        return not self.started

    def aims_at_goal(self, final: bool, i_hi: int) -> bool:
        return self.planner.iB <= i_hi

    def dead_end(self, win: Window, cost, final: bool, i_lo: int, i_hi: int):
        """No target on the full corridor width: a blocked :class:`LegPlan`, or None to search again."""
        p, w = self.planner, self.walk
        if i_lo > p.i_min:  # search further back: the robot may have to drive back out
            iP = w.pts_i[-1]
            w.bk *= 2
            w.need_hi = max(w.need_hi, i_hi)
            self.stuck_at = iP if self.stuck_at is None else max(self.stuck_at, iP)
            p.stats.backups += 1
            return None
        p.stats.cut_tests += 1
        # from where the robot stands nothing leads on: it is enclosed (it drove in over slopes it
        # cannot drive back down, or the start site is ringed), or the corridor is cut
        reason = "start" if len(w.pts_i) == 1 else "trapped"
        if final and np.any(np.isfinite(cost[-1])):
            reason = "goal"
        if reason in ("start", "goal") and not (reason == "start" and p.fixed_start) \
                and p._grow_site(0 if reason == "start" else 1):
            w.bk = w.bk0
            return None
        return p._result(w.pts_i, w.pts_j, "blocked", p._blocked(reason, win, cost))

    def advance(self, win: Window, ti, tj, goal: bool, final: bool, iP: int) -> bool:
        """Drive at most r along the window's path (local ti, tj) and look again; True when B is reached."""
        p, w, sens = self.planner, self.walk, self.sens
        if not self.started:  # the robot starts at the best point of the start site: look from there first
            self.started = True
            p._set_start(w, int(ti[0] + win.i_lo), int(tj[0] + win.j_lo))
            if w.pts_i[-1] != 0 or w.pts_j[-1] != 0:
                sens.add(w.pts_i[-1] * p.h, w.pts_j[-1] * p.h)
                return False
        # drive at most the sensing radius along the plan (every move of it lies in seen ground)
        seg = np.hypot(np.diff(ti), np.diff(tj)) * p.h
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        stop = int(np.searchsorted(cum, 0.999 * sens.r, side="right"))  # nodes 0..stop-1 lie within r of the stop
        done = goal and stop >= ti.size
        ti, tj = ti[:max(stop, 2)], tj[:max(stop, 2)]
        p._commit(w, win, ti, tj)
        sens.add(w.pts_i[-1] * p.h, w.pts_j[-1] * p.h)
        if self.stuck_at is None or w.pts_i[-1] > w.need_hi:
            w.bk = w.bk0
            self.stuck_at = None
            w.need_hi = 0
        return done


class LegPlanner:
    """Plans one leg on ``source``: with full knowledge, or with ``opts.sensing_radius`` on what has been seen."""

    def __init__(self, p: LegParams, source, frame: LegFrame, opts: PlannerOptions, *, fixed_start: bool = False,
                 node_budget: int | None = None):
        self.p = p
        self.fixed_start = bool(fixed_start)
        self.node_budget = int(opts.max_nodes if node_budget is None else node_budget)
        self.source = source
        self.frame = frame
        self.opts = opts
        self.a = source.a
        self.h, self.iB = self.grid(p, frame, opts)
        self.J = int(math.floor(opts.corridor / self.h))  # |j| <= J
        # the corridor: |d| <= W, and t from W behind A to W beyond B (a path may need to reach back)
        self.i_min = -max(int(math.ceil(opts.corridor / self.h)), int(math.ceil(p.width / self.h)))
        self.i_max = self.iB - self.i_min
        ang = np.arctan2(gs.DIRS[:, 1], gs.DIRS[:, 0]) + frame.heading
        self.ux, self.uy = np.cos(ang), np.sin(ang)
        self.dir_len = gs.DIR_LEN * self.h
        self.wxy = np.stack([self.dir_len * self.ux, self.dir_len * self.uy], axis=1)
        self.ndir = 32
        self.climb_k = p.k_slope / (p.v * p.theta_up)  # Eq. (3.5): delay per metre climbed
        cover, ncover = gs.cover_table(self.h)
        self.model = gs.CostModel(gs.DIRS[:self.ndir], self.dir_len, self.wxy, cover, ncover, float(1.0 / p.v),
                                  float(self.climb_k))
        self.stats = PlanStats()
        self.margin = p.width + 3.0 * self.h
        self.site_r = [float(opts.site_radius), float(opts.site_radius)]
        self.sensed = None if opts.sensing_radius is None else Sensed(float(opts.sensing_radius))

    @staticmethod
    def grid(p: LegParams, frame: LegFrame, opts: PlannerOptions):
        """Grid side h [m] (``opts.resolution`` or width / 10, shrunk so that B is a node) and B's index."""
        h0 = opts.resolution if opts.resolution is not None else p.width / 10.0
        n = max(1, int(math.ceil(frame.D / h0)))
        return (frame.D / n if frame.D > 0 else h0), n

    @classmethod
    def grid_side(cls, p: LegParams, frame: LegFrame, opts: PlannerOptions) -> float:
        return cls.grid(p, frame, opts)[0]

    # -- windows ----------------------------------------------------------------
    def window(self, i_lo, i_hi, j_lo, j_hi) -> Window:
        h = self.h
        scene = self.source.load(i_lo * h, i_hi * h, j_lo * h, j_hi * h, self.margin)
        if self.sensed is not None:
            scene = self.sensed.filter(scene, self, i_lo * h, i_hi * h)
        self.stats.windows += 1
        return Window(self, i_lo, i_hi, j_lo, j_hi, scene)

    def _blocked(self, reason, win: Window, cost) -> Blocked:
        fin = np.nonzero(np.isfinite(cost))
        if fin[0].size:
            k = int(np.argmax(fin[0]))
            t = win.t0 + fin[0][k] * self.h
            d = win.d0 + fin[1][k] * self.h
        else:
            t, d = win.t0, 0.0
        x, y = self.frame.to_world(t, d)
        return Blocked(reason, float(t), float(d), float(x), float(y))

    def plan(self) -> LegPlan:
        """Plan the leg window by window (the module docstring); the knowledge policy decides what is committed.

        Full knowledge (:class:`_FullKnowledge`): each window is searched
        ``window`` + ``lookahead`` ahead, its path committed for ``window``;
        a dead end is decided by the exact cut test and otherwise backed out of.
        Sensing (:class:`_Sensing`): each window is searched on what has been
        seen, at most the sensing radius of it is driven, the robot looks
        again; "blocked" means the known map already proves that no path
        exists (the search over the whole known corridor, behind the robot
        too, since it may drive back, reaches neither the goal nor unseen
        ground beyond).
        """
        h = self.h
        policy = _FullKnowledge(self) if self.sensed is None else _Sensing(self)
        walk = policy.walk
        bk0 = walk.bk0
        b0 = walk.b0
        while True:
            if self.stats.nodes > self.node_budget:  # the work limit: no verdict from this search
                x, y = self.frame.to_world(walk.pts_i[-1] * h, walk.pts_j[-1] * h)
                return self._result(walk.pts_i, walk.pts_j, "blocked",
                                    Blocked("work limit", float(walk.pts_i[-1] * h), float(walk.pts_j[-1] * h), float(x), float(y)))
            iP, jP = walk.pts_i[-1], walk.pts_j[-1]
            i_lo = max(self.i_min, iP - walk.bk)
            i_hi = min(self.i_max, max(iP + policy.ahead, walk.need_hi))
            final = i_hi >= self.iB + bk0 or i_hi == self.i_max
            if final:
                i_hi = min(self.i_max, max(i_hi, self.iB + bk0))
            j_lo, j_hi = max(-self.J, jP - walk.b), min(self.J, jP + walk.b)
            if final:  # the band must hold B (j = 0)
                j_lo, j_hi = max(-self.J, min(j_lo, -b0)), min(self.J, max(j_hi, b0))
            full = j_lo == -self.J and j_hi == self.J
            win = self.window(i_lo, i_hi, j_lo, j_hi)
            self.stats.max_band = max(self.stats.max_band, 0.5 * (j_hi - j_lo) * h)
            if policy.at_start() and not self.fixed_start:  # the start site: any free node within the site radius
                seeds, scost = self._site_nodes(win, 0)
            elif policy.at_start():  # the robot stands at A
                seeds, scost = self._escape_nodes(win)
            else:
                seeds, scost = np.array([win.node(iP, jP)], np.int64), np.zeros(1)
            goal = policy.aims_at_goal(final, i_hi)
            exit_cost = self._goal_exit(win) if goal else self._far_exit(win, i_hi)
            cost, par, target = win.search_to(self, seeds, scost, exit_cost)
            if target is None and goal and not final:  # B unreachable: the search was exhausted, cost is complete
                goal = False
                target = self._far_target(win, cost, i_hi)
            if target is None:
                if not full:
                    walk.b *= 2
                    self.stats.widenings += 1
                    continue
                blocked = policy.dead_end(win, cost, final, i_lo, i_hi)
                if blocked is not None:
                    return blocked
                continue
            ti, tj = win.backtrack(par, *target)
            edge = (np.any(tj == 0) and j_lo > -self.J) or (np.any(tj == win.nj - 1) and j_hi < self.J)
            if edge:
                walk.b *= 2
                self.stats.widenings += 1
                continue
            if policy.advance(win, ti, tj, goal, final, iP):
                return self._result(walk.pts_i, walk.pts_j, "ok", None)

    def _commit(self, walk: "_Walk", win: Window, ti, tj):
        """String-pull the grid path (local ti, tj) and append its vertices to the committed path."""
        si, sj = win.string_pull(self, ti, tj)
        walk.pts_i.extend((si[1:] + win.i_lo).tolist())
        walk.pts_j.extend((sj[1:] + win.j_lo).tolist())
        self.stats.max_excursion = max(self.stats.max_excursion, float(np.abs(tj + win.j_lo).max() * self.h))
        walk.b = max(walk.b0, walk.b // 2)

    def _goal_exit(self, win: Window):
        """Exit costs (flat, inf elsewhere) of the goal site's free nodes: the approach, charged as in the search."""
        gn, gc = self._site_nodes(win, self.iB)
        out = np.full(win.ni * win.nj, np.inf)
        out[gn] = gc
        return out

    def _far_rest(self, win: Window, i_hi):
        """Straight time [s] from each node of the window's far edge (global row ``i_hi``) on to B."""
        jj = np.arange(win.nj) + win.j_lo
        return np.hypot((self.iB - i_hi) * self.h, jj * self.h) / self.p.v

    def _far_exit(self, win: Window, i_hi):
        """Exit costs (flat, inf elsewhere) of the far edge's nodes: the straight time on to B."""
        out = np.full(win.ni * win.nj, np.inf)
        out[(win.ni - 1) * win.nj:] = self._far_rest(win, i_hi)
        return out

    def _far_target(self, win: Window, cost, i_hi):
        """The reached node of the window's far edge with the least cost + straight time on to B; None if none.

        ``cost`` must be final on the whole far edge (an exhausted search).
        """
        col = cost[-1]
        if not np.any(np.isfinite(col)):
            return None
        return win.ni - 1, int(np.argmin(col + self._far_rest(win, i_hi)))

    def _result(self, pi, pj, status, blocked) -> LegPlan:
        t = np.asarray(pi, float) * self.h
        d = np.asarray(pj, float) * self.h
        x, y = self.frame.to_world(t, d)
        pts = np.stack([np.atleast_1d(x), np.atleast_1d(y)], axis=1)
        if pi[0] == 0 and pj[0] == 0:
            pts[0] = self.frame.A  # exactly A (the node is A up to rounding)
        if status == "ok" and pi[-1] == self.iB and pj[-1] == 0:
            pts[-1] = self.frame.B
        return LegPlan(pts, status, blocked, self.h, self.stats)

    #: Radius of the straight first moves from a fixed start, in grid sides (:meth:`_escape_nodes`).
    ESCAPE = 6

    def _escape_nodes(self, win: Window):
        """Seeds of a fixed start A: A's node, and the free nodes within ``ESCAPE`` h of A that a straight move
        from A reaches exactly clear of every keep-out disc and within every crossed cell's slope limits,
        at cost length / v + climbing.

        A robot stopped where the previous leg's grid put it (possibly wedged between discs, where no move of
        this grid's 32 directions is clear) can leave by any straight move, not only by the lattice's.
        """
        if win.clr[win.node(0, 0) // win.nj, win.node(0, 0) % win.nj] <= 0.0:
            raise TraverseError(f"the robot's start {tuple(self.frame.A)} lies inside a keep-out disc "
                                "(a leg with fixed_start must start where the robot stands, on free ground)")
        h, k = self.h, self.ESCAPE
        ii, jj = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
        dist = h * np.hypot(ii, jj)
        li, lj = ii - win.i_lo, jj - win.j_lo
        ok = (dist <= k * h) & (dist > 0) & (li >= 0) & (li < win.ni) & (lj >= 0) & (lj < win.nj)
        li, lj, dist = li[ok], lj[ok], dist[ok]
        ok = win.clr[li, lj] > 0.0
        li, lj, dist = li[ok], lj[ok], dist[ok]
        nodes, cost = [win.node(0, 0)], [0.0]
        fat = win.fat_buckets(self)
        for a, b, r in zip(li.tolist(), lj.tolist(), dist.tolist()):
            t, d = win.t0 + a * h, win.d0 + b * h
            if not gs.segment_clear_fat(0.0, 0.0, t, d, fat):
                continue
            fine, climb = gs.segment_slope(0.0, 0.0, t, d, win.slopes, self.climb_k, True)
            if fine:
                nodes.append(a * win.nj + b)
                cost.append(r / self.p.v + climb)
        return np.array(nodes, np.int64), np.array(cost)

    def _set_start(self, walk: "_Walk", i0: int, j0: int) -> None:
        """The path's first vertex: the chosen node of the start site, or -- the robot standing at A -- A and then
        the node of its straight first move (:meth:`_escape_nodes`)."""
        if not self.fixed_start:
            walk.pts_i[0], walk.pts_j[0] = i0, j0
        elif (i0, j0) != (0, 0):
            walk.pts_i.append(i0)
            walk.pts_j.append(j0)

    def _grow_site(self, which) -> bool:
        """Double the start (0) or goal (1) site radius, up to ``site_radius_max``; False when already there."""
        if self.site_r[which] >= self.opts.site_radius_max:
            return False
        self.site_r[which] = min(2.0 * self.site_r[which], self.opts.site_radius_max)
        self.stats.site_growths += 1
        return True

    def _site_nodes(self, win: Window, i_site):
        """Free nodes of ``win`` within the site radius of site (i_site, 0), and their approach cost |n - site| / v."""
        r = self.site_r[0 if i_site == 0 else 1]
        h = self.h
        k = int(math.floor(r / h))
        ii, jj = np.meshgrid(np.arange(i_site - k, i_site + k + 1), np.arange(-k, k + 1), indexing="ij")
        dist = h * np.hypot(ii - i_site, jj)
        li, lj = ii - win.i_lo, jj - win.j_lo
        ok = (dist <= r) & (li >= 0) & (li < win.ni) & (lj >= 0) & (lj < win.nj)
        li, lj, dist = li[ok], lj[ok], dist[ok]
        ok = win.clr[li, lj] > 0.0
        li, lj, dist = li[ok], lj[ok], dist[ok]
        # the search charges the offset twice its driving time, so that the site itself is
        # preferred whenever it can be reached (the traverse charges only what is driven)
        cost = 2.0 * dist / self.p.v
        if i_site != 0:
            # a robot stops where it can drive away in any heading: on a cell whose slope is within every limit
            # (|g| <= min(θ_up, θ_dn, θ_cs)); a stop on a steeper cell may be a one-way trap (driven down into, not
            # out of), so it is chosen only when no such stop is reachable (a penalty far above any leg's time)
            g = win.scene.gvec[win.cell[0, li, lj], win.cell[1, li, lj]]
            p = self.p
            steep = np.hypot(g[:, 0], g[:, 1]) > min(p.theta_up, p.theta_dn, p.theta_cs)
            cost = cost + np.where(steep, self.STEEP_STOP, 0.0)
        return (li * win.nj + lj).astype(np.int64), cost

    #: Exit-cost penalty [s] of a stop on a slope cell steeper than some limit (:meth:`_site_nodes`).
    STEEP_STOP = 1.0e7


def plan_leg(p: LegParams, tmap: TerrainMap, A, B, opts: PlannerOptions | None = None, *, fixed_start: bool = False) -> LegPlan:
    """Minimum-time path A -> B on ``tmap`` on one grid and in one corridor (see the module docstring).

    ``fixed_start``: the robot stands at A (the path starts there exactly);
    otherwise it starts at the best free point of the start site.  A leg
    that finds no path here is not yet proved blocked:
    :func:`rovsim.sim.map.leg_verdict.decide_leg` certifies, refines and widens.
    """
    opts = (opts or PlannerOptions()).validated()
    frame = LegFrame(A, B)
    if frame.D == 0.0:
        return LegPlan(np.array([frame.A, frame.B]), "ok", None, float("nan"))
    return LegPlanner(p, MapSource(p, tmap, frame), frame, opts, fixed_start=fixed_start).plan()


class DiscSource:
    """A constructed scene in place of a :class:`TerrainMap`: keep-out discs on flat ground.

    Parameters
    ----------
    frame : LegFrame
    centers : array_like (n, 2)
        Disc centres, world frame [m].
    radii : array_like (n,)
        Keep-out radii of the robot's centre [m] (rock radius + half the footprint).
    slope_cell : float
        Side of the (flat) slope cells [m].
    """

    def __init__(self, frame: LegFrame, centers, radii, slope_cell: float = 1.0):
        self.frame = frame
        c = np.asarray(centers, float).reshape(-1, 2)
        self.t, self.d = frame.to_leg(c[:, 0], c[:, 1])
        self.R = np.asarray(radii, float).reshape(-1)
        self.a = float(slope_cell)

    def load(self, t_lo, t_hi, d_lo, d_hi, margin):
        f = self.frame
        cx, cy = f.to_world(np.array([t_lo - margin, t_lo - margin, t_hi + margin, t_hi + margin]),
                            np.array([d_lo - margin, d_hi + margin, d_lo - margin, d_hi + margin]))
        cx0, cx1 = int(math.floor(cx.min() / self.a)) - 1, int(math.floor(cx.max() / self.a)) + 1
        cy0, cy1 = int(math.floor(cy.min() / self.a)) - 1, int(math.floor(cy.max() / self.a)) + 1
        g = np.zeros((cx1 - cx0 + 1, cy1 - cy0 + 1, 2))
        z = np.zeros(0)
        # the discs that can reach the rectangle grown by ``margin`` (as MapSource.load), sorted by t
        reach = margin + self.R
        sel = np.nonzero((self.t >= t_lo - reach) & (self.t <= t_hi + reach) & (self.d >= d_lo - reach) & (self.d <= d_hi + reach))[0]
        sel = sel[_stable_argsort(self.t[sel])]
        return Scene(self.t[sel], self.d[sel], self.R[sel], z, z, z, z, g, cx0, cy0, sel, np.zeros(0, np.int64))


def plan_on_discs(p: LegParams, A, B, centers, radii, opts: PlannerOptions | None = None) -> LegPlan:
    """Plan A -> B among keep-out discs on flat ground (constructed scenes, for tests and figures)."""
    opts = (opts or PlannerOptions()).validated()
    frame = LegFrame(A, B)
    return LegPlanner(p, DiscSource(frame, centers, radii), frame, opts).plan()
