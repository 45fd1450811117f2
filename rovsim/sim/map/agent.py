"""Map-mode traversal: the robot drives a planned leg across a sampled :class:`TerrainMap`.

:func:`traverse_leg` plans the leg with :func:`rovsim.sim.map.path_planner.plan_leg`
(a complete minimum-time planner in a corridor) and then accounts for the
driven polyline exactly, independently of the planner's bookkeeping:

* crossable rocks and ditches (diameter y <= y*) whose disc the footprint
  (width w = C + 2 b_w) touches -- centre closer than (y + w)/2 to the
  track -- each cost t* y / y* once (Eq. 3.2);
* the track is cut into chords in the slope cells; each chord's height
  climbed g·Δx > 0 costs k g·Δx / (v θ_up) (Eq. 3.5 with Δθ read as the
  height climbed, as thesis mode's k Δ θ / (v θ_up) for a straight patch);
  a cell visit is counted "usc" or "dsc" by the sign of its net climb;
* the avoided classes are what the straight line A -> B would have met:
  keep-out rocks / ditches whose disc it cuts ("bm", "dm") and slope cells it
  crosses at a heading they forbid ("usm" if the pitch is up, "dsm" if
  down).  Their delay is the detour's extra time (driven - D)/v, split over
  them in proportion to the thesis's own delays (Eqs. 3.3, 3.7): a global
  path cannot charge its detour to single obstacles.
* the track audit (keep-out discs touched, chords against a slope limit),
  computed from the map alone, runs on every driven polyline; a violation is
  a planner bug and raises :class:`AuditError`.

The leg's verdict -- a path, a certified "blocked", or "unresolved" -- comes
from :func:`rovsim.sim.map.leg_verdict.decide_leg` (certificate, grid
refinement, corridor widening).  Sites are areas: the path ends where the
robot stops to sample (within the site radius of B) and the next leg starts
there; no straight approach is driven or charged.

Time = driven / v + crossing delays (bc, dc) + climbing delay (usc).

Units: lengths [m], times [s], speeds [m/s], angles [rad].
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from rovsim.model import eslv as es
from rovsim.model.eslv import CLASSES
from rovsim.sim.map import disc_index as ct
from rovsim.sim.map import grid_kernels as gs
from rovsim.sim.leg_params import (LegParams, TraverseError, check_distance, check_n, check_point, check_traversability,
                        leg_params)
from rovsim.sim.map.path_cells import cell_chords
from rovsim.errors import RovsimError
from rovsim.sim.map.leg_verdict import decide_leg
from rovsim.sim.map.path_planner import PlannerOptions
from rovsim.sim.traverse_results import TraverseBatch, TraverseResult, run_batch
from rovsim.runtime.seeds import child, replicate_seeds, root_seed_sequence
from rovsim.sim.map.terrain_map import BUMP, DITCH, TerrainMap

__all__ = ["AuditError", "MapLegInfo", "TrackAudit", "audit_track", "traverse_leg", "map_replicate", "iter_map", "simulate_map"]


class AuditError(RovsimError):
    """A driven track touches a keep-out disc or drives a chord against a slope limit (a planner bug)."""


@dataclass(frozen=True)
class MapLegInfo:
    """Diagnostics of one map-mode leg.

    Attributes
    ----------
    verdict : str
        "ok", "blocked" (with a certificate) or "unresolved" (:mod:`rovsim.sim.map.leg_verdict`).
    verdict_words : str
        What was shown: the grid side and corridor of the path, the certificate, or what was tried.
    resolution_m : float
        Grid side h of the deciding search [m].
    corridor_m : float
        Corridor half-width W of the deciding search [m] (the one needed when widened).
    attempts : list of dict
        Every search of the leg: corridor_m, resolution_m, status, certificate kind.
    certificate : dict or None
        The certificate of a blocked leg (:meth:`rovsim.sim.map.certificate.Certificate.to_dict`).
    vertices : int
        Vertices of the driven polyline.
    windows, widenings, backups, cut_tests : int
        Planner work: search windows, band widenings, back-ups, exact cut tests.
    nodes : int
        Grid nodes settled over all searches (A* stops at its target; an exhaustive search settles every reachable node).
    site_growths : int
        Times a site radius was doubled because the site was enclosed.
    max_band_m, max_excursion_m : float
        Widest band searched and largest distance of the path from the line [m].
    start_offset_m, goal_offset_m : float
        Distance of the path's first point from A (0 when the robot stands at A) and of its
        stopping point from B [m] (within the site radius; a site under a rock moves to free ground).
    keepout_touched, slope_violations : int
        Track audit: keep-out discs the track touches, chords driven against a slope limit (0 by construction).
    blocked_reason : str or None
        "corridor", "start", "goal" or "trapped" when blocked (:class:`rovsim.sim.map.path_planner.Blocked`).
    blocked_at : tuple or None
        World point (x, y) farthest reached when blocked [m].
    end_xy : tuple
        Where the leg ended (world) [m].
    slope_cell_m : float
        Side of the slope cells [m].
    """

    verdict: str
    verdict_words: str
    resolution_m: float
    corridor_m: float
    attempts: list
    certificate: dict | None
    vertices: int
    windows: int
    widenings: int
    backups: int
    cut_tests: int
    nodes: int
    site_growths: int
    max_band_m: float
    max_excursion_m: float
    start_offset_m: float
    goal_offset_m: float
    keepout_touched: int
    slope_violations: int
    blocked_reason: str | None
    blocked_at: tuple | None
    end_xy: tuple
    slope_cell_m: float


@dataclass(frozen=True)
class TrackAudit:
    """What a driven polyline meets on the map, computed from the map alone.

    Attributes
    ----------
    crossed : dict
        kind (BUMP, DITCH) -> diameters [m] of the crossable discs touched (each once).
    keepout_touched : int
        Keep-out discs the swept footprint touches.
    chords : CellChords
        The track cut into slope-cell chords.
    slope : ndarray (n, 2)
        Slope vector g [rad] of each chord's cell.
    pitch, roll : ndarray
        Each chord's pitch g·u and roll |g × u| [rad].
    slope_violations : int
        Chords with pitch > θ_up, pitch < -θ_dn or roll > θ_cs.
    """

    crossed: dict
    keepout_touched: int
    chords: object
    slope: np.ndarray
    pitch: np.ndarray
    roll: np.ndarray
    slope_violations: int


def _obstacles_along(tmap: TerrainMap, points, margin):
    """Rocks and ditches of the tiles within ``margin`` [m] of a polyline.

    The polyline is sampled every T/2 (T the tile side), so each of its points
    lies within T/4 of a sample, and an obstacle within ``margin`` of it lies
    within r = margin + T/4 of that sample: in a tile at most ceil(r / T)
    tiles away from the sample's tile.
    """
    T = tmap.tile_size
    pts = np.asarray(points, float)
    seglen = np.hypot(*np.diff(pts, axis=0).T)
    k = np.maximum(1, np.ceil(seglen / (0.5 * T)).astype(np.int64))
    rows, cols = ct.ranges_to_pairs(np.zeros(k.size, np.int64), k + 1)
    f = cols / k[rows]
    samp = pts[rows] + f[:, None] * (pts[rows + 1] - pts[rows])
    reach = int(math.ceil((margin + 0.25 * T) / T))
    base = np.floor(samp / T).astype(np.int64)
    off = np.arange(-reach, reach + 1)
    oi, oj = np.meshgrid(off, off, indexing="ij")
    tiles = (base[:, None, :] + np.stack([oi.ravel(), oj.ravel()], axis=1)[None, :, :]).reshape(-1, 2)
    if tiles.size == 0:  # a single point (a leg blocked where it starts)
        return tmap.obstacles_in_tiles(tiles)
    lo = tiles.min(axis=0)
    span = int(tiles[:, 1].max() - lo[1]) + 1
    key = np.unique((tiles[:, 0] - lo[0]) * span + (tiles[:, 1] - lo[1]))
    tiles = np.stack([key // span + lo[0], key % span + lo[1]], axis=1)
    return tmap.obstacles_in_tiles(tiles)


def _chord_slopes(g, ch):
    """Pitch g·u and roll |g × u| [rad] of each chord of ``ch`` (u its heading, ``g`` (n, 2) its cell's slope vector)."""
    ux, uy = ch.dx / ch.length, ch.dy / ch.length
    return g[:, 0] * ux + g[:, 1] * uy, np.abs(g[:, 0] * uy - g[:, 1] * ux)


#: A chord whose both ends lie within this distance of the same cell boundary line runs along it [m].
BOUNDARY_EPS = 1e-9


def _on_boundary_and_allowed(p: LegParams, tmap: TerrainMap, pts, ch, bad, tol) -> np.ndarray:
    """Of the chords ``bad``: those that run along a cell boundary and that the cell across it allows.

    A chord exactly on the line between two slope cells belongs to neither more than the other: which
    one a computation assigns it to depends on the sign of a rounding error (a move along the world x
    axis from the start (0, 0), a cell corner, has y = ±1e-16 at its end, depending on how the leg
    frame is rotated back).  The planner's traversal and this audit may so see different cells; the
    chord is accepted when the neighbouring cell across the boundary allows its heading too.
    """
    a = float(tmap.slope_cell)
    ok = np.zeros(ch.n, bool)
    for k in np.nonzero(bad)[0]:
        m = int(ch.move[k])
        (xa, ya), (xb, yb) = pts[m], pts[m + 1]
        for coord0, coord1, dix, diy, idx in ((ya, yb, 0, 1, ch.iy[k]), (xa, xb, 1, 0, ch.ix[k])):
            line = round(coord0 / a) * a
            if abs(coord0 - line) > BOUNDARY_EPS or abs(coord1 - line) > BOUNDARY_EPS:
                continue
            # the cell across the line: the chord was put in cell idx; the line is its lower or upper edge
            other = idx - 1 if abs(idx * a - line) <= BOUNDARY_EPS else idx + 1
            jx = np.array([ch.ix[k] if dix == 0 else other])
            jy = np.array([ch.iy[k] if diy == 0 else other])
            g2 = tmap.slope_vectors(jx, jy)
            ux, uy = ch.dx[k] / ch.length[k], ch.dy[k] / ch.length[k]
            pitch = g2[0, 0] * ux + g2[0, 1] * uy
            roll = abs(g2[0, 0] * uy - g2[0, 1] * ux)
            if not (pitch > p.theta_up + tol or pitch < -p.theta_dn - tol or roll > p.theta_cs + tol):
                ok[k] = True
    return ok


def audit_track(p: LegParams, tmap: TerrainMap, points) -> TrackAudit:
    """Check a driven polyline against the map: discs touched and slope limits per chord.

    Independent of the planner: it uses only the map, the design's limits and
    the polyline (``points`` (N, 2), world frame [m]).  Every rock and ditch
    counts, those under the leg's sites too (the robot stops on free ground).
    """
    pts = np.asarray(points, float).reshape(-1, 2)
    w = p.width
    obs = _obstacles_along(tmap, pts, 0.5 * w + max(tmap.reach(BUMP), tmap.reach(DITCH)))
    R = 0.5 * (obs["diameter"] + w)
    crossed = {BUMP: np.zeros(0), DITCH: np.zeros(0)}
    touched = 0
    if pts.shape[0] >= 2 and obs["x"].size:
        buckets = gs.bucket_discs(obs["x"], obs["y"], R, max(0.5, float(R.max())))
        hit = np.nonzero(gs.discs_touched(pts[:, 0].copy(), pts[:, 1].copy(), buckets))[0]
        # classify only the discs touched (in map order)
        x, y, diam, kind, Rh = obs["x"][hit], obs["y"][hit], obs["diameter"][hit], obs["kind"][hit], R[hit]
        keep_out = diam > np.where(kind == BUMP, p.bump_limit, p.ditch_limit)
        touched = int(np.sum(keep_out))
        for k in (BUMP, DITCH):
            crossed[k] = diam[~keep_out & (kind == k)]
    ch = cell_chords(pts, tmap.slope_cell)
    g = tmap.slope_vectors(ch.ix, ch.iy)
    if ch.n:
        pitch, roll = _chord_slopes(g, ch)
        tol = 1e-9  # [rad] rounding of the exact checks
        bad = (pitch > p.theta_up + tol) | (pitch < -p.theta_dn - tol) | (roll > p.theta_cs + tol)
        if bad.any():
            bad &= ~_on_boundary_and_allowed(p, tmap, pts, ch, bad, tol)
    else:
        pitch = roll = np.zeros(0)
        bad = np.zeros(0, bool)
    return TrackAudit(crossed, touched, ch, g, pitch, roll, int(bad.sum()))


def _straight_line_meets(p: LegParams, tmap: TerrainMap, A, B):
    """What the straight line A -> B would meet that the robot cannot cross: counts and thesis delays [s]."""
    obs = tmap.obstacles_near_segment(A, B, 0.5 * p.width + max(tmap.reach(BUMP), tmap.reach(DITCH)))
    R = 0.5 * (obs["diameter"] + p.width)
    limit = np.where(obs["kind"] == BUMP, p.bump_limit, p.ditch_limit)
    dist = ct.point_segment_distance(obs["x"], obs["y"], A[0], A[1], B[0], B[1])
    at_ends = (np.hypot(obs["x"] - A[0], obs["y"] - A[1]) < R) | (np.hypot(obs["x"] - B[0], obs["y"] - B[1]) < R)
    met = (dist < R) & (obs["diameter"] > limit) & ~at_ends
    counts = dict.fromkeys(CLASSES, 0)
    weight = dict.fromkeys(CLASSES, 0.0)
    for kind, c in ((BUMP, "bm"), (DITCH, "dm")):
        y = obs["diameter"][met & (obs["kind"] == kind)]
        counts[c] = int(y.size)
        weight[c] = float(es.delay_avoid_obstacle(y.sum(), p.v))  # Eq. (3.4)
    ch = cell_chords(np.array([A, B], float), tmap.slope_cell)
    if ch.n:
        pitch, roll = _chord_slopes(tmap.slope_vectors(ch.ix, ch.iy), ch)
        bad = (pitch > p.theta_up) | (pitch < -p.theta_dn) | (roll > p.theta_cs)
        up = pitch >= 0
        counts["usm"] = int(np.sum(bad & up))
        counts["dsm"] = int(np.sum(bad & ~up))
        for c in ("usm", "dsm"):
            weight[c] = counts[c] * float(es.delay_avoid_slope(p.patch, p.v))  # Eq. (3.7)
    return counts, weight


def _account(p: LegParams, tmap: TerrainMap, pts, A, B, D):
    """Counts and delays per class, driven distance and audit of a finished leg."""
    aud = audit_track(p, tmap, pts)
    counts = dict.fromkeys(CLASSES, 0)
    delays = dict.fromkeys(CLASSES, 0.0)
    for kind, c, ts, lim in ((BUMP, "bc", p.t_star_bump, p.bump_limit), (DITCH, "dc", p.t_star_ditch, p.ditch_limit)):
        counts[c] = int(aud.crossed[kind].size)
        delays[c] = float(es.delay_traversable_obstacle(aud.crossed[kind].sum(), lim, ts))  # Eq. (3.2)
    ch = aud.chords
    if ch.n:
        g = aud.slope
        rise = g[:, 0] * ch.dx + g[:, 1] * ch.dy
        delays["usc"] = float(p.k_slope * np.maximum(rise, 0.0).sum() / (p.v * p.theta_up))  # Eq. (3.5), by height climbed
        new = np.ones(ch.n, bool)
        new[1:] = (ch.ix[1:] != ch.ix[:-1]) | (ch.iy[1:] != ch.iy[:-1])
        visit = np.add.reduceat(rise, np.nonzero(new)[0])
        counts["usc"] = int(np.sum(visit >= 0))
        counts["dsc"] = int(np.sum(visit < 0))
    driven = float(np.hypot(*np.diff(pts, axis=0).T).sum())
    return counts, delays, driven, aud


def traverse_leg(design, mission, start_xy, end_xy, terrain_map: TerrainMap, traversability=None,
                 record_track: bool = False, *, planner: PlannerOptions | None = None,
                 fixed_start: bool = False) -> TraverseResult:
    """Drive one leg A -> B across a :class:`TerrainMap` (map mode).

    Parameters
    ----------
    design : RobotDesign
    mission : Mission
        Delays (k, t*), the velocity factor and the crosshill limit's CoG model.
    start_xy, end_xy : (float, float)
        A and B in world coordinates [m].
    terrain_map : TerrainMap
        The ground (its slope cell is bound to 4B/π of ``design`` if unset).
    traversability : Traversability or None
        Limits deciding cross or avoid; None = the design's own.
    record_track : bool
        Also return the driven track (N, 2) [m].
    planner : PlannerOptions or None
        Corridor, resolution and the other planner options (None: defaults).
    fixed_start : bool
        The robot stands at ``start_xy`` (a later leg of a route: it starts
        where the previous leg stopped); otherwise it starts at the best free
        point within the site radius (the first leg).

    Returns
    -------
    TraverseResult
        ``mode="map"``; ``status`` "ok", "blocked" (``info["certificate"]``) or
        "unresolved" (``info["attempts"]``).

    Raises
    ------
    AuditError
        When the driven track touches a keep-out disc or drives against a slope limit.
    """
    trav = check_traversability(traversability, design)
    p = leg_params(design, mission, trav)
    if not isinstance(terrain_map, TerrainMap):
        raise TraverseError(f"terrain_map must be a rovsim.sim.map.terrain_map.TerrainMap, not {type(terrain_map).__name__}")
    if planner is not None and not isinstance(planner, PlannerOptions):
        raise TraverseError(f"planner must be a rovsim.sim.map.path_planner.PlannerOptions or None, not {type(planner).__name__}")
    opts = (planner or PlannerOptions()).validated()
    A = check_point(start_xy, "start_xy")
    B = check_point(end_xy, "end_xy")
    terrain_map.bind_slope_cell(design)
    D = float(np.hypot(*(B - A)))
    verdict = decide_leg(p, terrain_map, A, B, opts, fixed_start=fixed_start)
    plan = verdict.plan
    pts = plan.points
    counts, delays, driven, aud = _account(p, terrain_map, pts, A, B, D)
    if aud.keepout_touched or aud.slope_violations:
        raise AuditError(f"map-mode track audit failed on the leg {tuple(A)} -> {tuple(B)}: {aud.keepout_touched} keep-out "
                         f"disc(s) touched, {aud.slope_violations} chord(s) against a slope limit (a planner bug)")
    start_offset = float(np.hypot(*(pts[0] - A)))
    goal_offset = float(np.hypot(*(pts[-1] - B))) if verdict.status == "ok" else math.nan
    if verdict.status == "ok":
        met, weight = _straight_line_meets(p, terrain_map, A, B)
        for c in ("usm", "dsm", "bm", "dm"):
            counts[c] = met[c]
        wsum = sum(weight[c] for c in ("usm", "dsm", "bm", "dm"))
        extra = max(driven - D, 0.0) / p.v
        if wsum > 0:
            for c in ("usm", "dsm", "bm", "dm"):
                delays[c] = extra * weight[c] / wsum
        time = driven / p.v + delays["usc"] + delays["bc"] + delays["dc"]
    else:
        time = math.inf
    st = plan.stats
    info = MapLegInfo(
        verdict=verdict.status, verdict_words=verdict.words, resolution_m=float(verdict.resolution),
        corridor_m=float(verdict.corridor), attempts=[a.to_dict() for a in verdict.attempts],
        certificate=None if verdict.certificate is None else verdict.certificate.to_dict(), vertices=int(pts.shape[0]),
        windows=st.windows, widenings=st.widenings, backups=st.backups, cut_tests=st.cut_tests, nodes=st.nodes,
        site_growths=st.site_growths,
        max_band_m=float(st.max_band), max_excursion_m=float(st.max_excursion),
        start_offset_m=start_offset, goal_offset_m=goal_offset,
        keepout_touched=aud.keepout_touched, slope_violations=aud.slope_violations,
        blocked_reason=None if plan.blocked is None else plan.blocked.reason,
        blocked_at=None if plan.blocked is None else (plan.blocked.x, plan.blocked.y),
        end_xy=(float(pts[-1, 0]), float(pts[-1, 1])), slope_cell_m=float(terrain_map.slope_cell),
    )
    track = pts.copy() if record_track else None
    return TraverseResult(time, driven, D, counts, delays, p.v, "map", verdict.status, asdict(info), track)


def map_replicate(design, mission, distance, seed, traversability=None, *, heading=None, record_track=False,
                  planner: PlannerOptions | None = None) -> TraverseResult:
    """One map-mode replicate: a fresh map from ``seed`` and a straight leg of ``distance`` [m].

    The map uses child (0,) of the replicate's SeedSequence; the heading
    (uniform on [0, 2π) unless given [rad]) uses child (1,).  The leg starts
    at the origin.
    """
    D = check_distance(distance)
    ss = root_seed_sequence(seed)
    tmap = TerrainMap.for_design(mission, child(ss, 0), design)
    if heading is None:
        heading = float(np.random.default_rng(child(ss, 1)).uniform(0.0, 2.0 * math.pi))
    B = (D * math.cos(heading), D * math.sin(heading))
    r = traverse_leg(design, mission, (0.0, 0.0), B, tmap, traversability, record_track, planner=planner)
    info = dict(r.info)
    info["heading_rad"] = float(heading)
    return TraverseResult(r.time, r.distance, r.straight_distance, r.counts, r.delays, r.nominal_velocity, r.mode, r.status,
                          info, r.track)


def iter_map(design, mission, distance, n_replicates, rng=None, traversability=None, *, first_replicate: int = 0,
             heading=None, planner: PlannerOptions | None = None):
    """Yield map-mode replicates one by one (each on its own map)."""
    trav = check_traversability(traversability, design)
    leg_params(design, mission, trav)
    check_distance(distance)
    n = check_n(n_replicates)
    for ss in replicate_seeds(rng, n, first_replicate):
        yield map_replicate(design, mission, distance, ss, trav, heading=heading, planner=planner)


def simulate_map(design, mission, distance, n_replicates, rng=None, traversability=None, *, first_replicate: int = 0,
                 heading=None, progress=None, on_result=None, planner: PlannerOptions | None = None) -> TraverseBatch:
    """Map-mode Monte Carlo: each replicate drives a straight leg of ``distance`` [m]
    from the origin at a random heading across its own map (see :func:`map_replicate`).

    Arguments as :func:`rovsim.sim.thesis.engine.simulate_thesis`; ``planner`` as :func:`traverse_leg`.
    """
    trav = check_traversability(traversability, design)
    p = leg_params(design, mission, trav)
    TerrainMap(mission, 0)  # validates the terrain for map mode before any work
    it = iter_map(design, mission, distance, n_replicates, rng, trav, first_replicate=first_replicate, heading=heading,
                  planner=planner)
    return run_batch(it, check_n(n_replicates), "map", p.v, first_replicate, trav, progress, on_result, "map traverse")
