"""The verdict on one map-mode leg: a path, a proof that none exists, or "unresolved".

A grid search that finds no path proves only that there is no path on that
grid and in that corridor.  :func:`decide_leg` turns the search into a
verdict that does not depend on either:

1. Plan on the initial grid (side h0, ``PlannerOptions.resolution`` or
   w / 10) in the corridor of half-width W = ``PlannerOptions.corridor``.
2. When no path is found, look for a certificate
   (:func:`rovsim.sim.map.certificate.separation_certificate`): a chain of
   overlapping keep-out discs and slope cells that no heading may cross, in
   exact geometry, that separates the robot from the goal site inside the
   corridor (from wall to wall), or a ring that encloses the start or the goal.
3. A ring is a verdict for every corridor: the leg is **blocked**.
   Otherwise, with ``on_blocked = "widen"``, the corridor is doubled (up to
   ``max_corridor``) and the leg planned again on the initial grid; with
   "fail" it stays.  A chain from wall to wall in the last corridor makes the
   leg "blocked within W".
4. When the last corridor has no certificate, the grid may be too coarse (a
   gap narrower than the footprint plus about h/2 is missed by the
   conservative edge test): h is halved, down to ``min_resolution`` (default
   h0 / 4), and the leg planned again.  Still no path and no certificate at
   the floor: the leg is **unresolved**, with the finest h tried.  It is never
   reported blocked.
5. Every search of a leg counts against one work limit,
   ``PlannerOptions.max_nodes`` settled grid nodes per 400 m of leg
   (:func:`work_limit`; a leg shorter than 400 m gets the whole of it): when it
   is spent the attempts stop, and the leg is blocked only if a certificate proves it,
   otherwise unresolved ("work limit").

Sites are areas (``PlannerOptions.site_radius``, grown up to
``site_radius_max`` when a site is enclosed): the robot may stop anywhere on
free ground within the site radius r of the goal that the search used.  The
certificate must therefore separate the start from every such point.  It is computed without the obstacles that
reach into the goal's site disc (and into the start's, when the robot does
not yet stand at a fixed point): then the whole site disc is free and lies
with the goal, so a separation of start and goal separates the start from
every point of the site; putting the left-out obstacles back only removes
free space, so the proof holds for the real ground.  Leaving obstacles out
can only lose proofs, never make a false one.

The corridor of a plan is the planner's search region: |d| <= W and t from
W behind A to W beyond B (leg frame), the rectangle of the certificate.

Units: lengths [m], times [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from rovsim.sim.leg_params import LegParams
from rovsim.sim.map.certificate import Certificate, SlopeCells, separation_certificate
from rovsim.sim.map.path_planner import DiscSource, LegFrame, LegPlan, LegPlanner, MapSource, PlannerOptions
from rovsim.sim.map.terrain_map import TerrainMap

__all__ = ["VERDICTS", "WORK_LIMIT_LENGTH", "Attempt", "LegVerdict", "decide_leg", "decide_on_discs", "leg_certificate",
           "work_limit"]

#: The verdicts of a leg.
VERDICTS = ("ok", "blocked", "unresolved")


@dataclass(frozen=True)
class Attempt:
    """One search of a leg: corridor half-width W [m], grid side h [m], its outcome and the certificate found."""

    corridor: float
    resolution: float
    status: str  # "ok", "no path", "work limit" (the search stopped on the limit, or, not made, the limit was spent
    #              before it) or "memory limit" (not made: above MAX_BAND_CELLS_PER_M)
    certificate: str  # "" (none looked for: a refined grid of a corridor already searched), "none", or its kind

    def to_dict(self) -> dict:
        return {"corridor_m": self.corridor, "resolution_m": self.resolution, "status": self.status,
                "certificate": self.certificate}


@dataclass(frozen=True)
class LegVerdict:
    """The outcome of :func:`decide_leg`.

    Attributes
    ----------
    status : {"ok", "blocked", "unresolved"}
    plan : LegPlan
        The plan of the last attempt (its points are the path when "ok",
        the committed part when not).
    corridor : float
        Half-width W of the corridor that decided [m]: the one the path was
        found in, the one the certificate holds in, or the widest tried.
    resolution : float
        Grid side of the deciding attempt [m] (the finest tried when unresolved).
    certificate : Certificate or None
        The proof of a "blocked" leg (None otherwise).
    attempts : tuple of Attempt
        Every search, in order.
    """

    status: str
    plan: LegPlan
    corridor: float
    resolution: float
    certificate: Certificate | None
    attempts: tuple

    @property
    def words(self) -> str:
        """What was shown, in words (never more than the verdict backs)."""
        if self.status == "ok":
            return f"path found on a {100 * self.resolution:.2f} cm grid within W = {self.corridor:g} m"
        if self.status == "blocked":
            return self.certificate.verdict
        if self.attempts and self.attempts[-1].status == "work limit":
            return (f"unresolved: the planner's work limit was spent (last search on a {100 * self.resolution:.2f} cm "
                    f"grid within W = {self.corridor:g} m), and no certificate that no path exists")
        return (f"unresolved: no path found on grids down to {100 * self.resolution:.2f} cm within W = "
                f"{self.corridor:g} m, and no certificate that none exists")


def _site_clear(c, R, site, r):
    """Discs (centres c (n, 2), radii R) that do not reach into the disc of radius r round ``site``."""
    if r <= 0.0 or R.size == 0:
        return np.ones(R.size, bool)
    return np.hypot(c[:, 0] - site[0], c[:, 1] - site[1]) >= R + r


def _cells_clear(cells: SlopeCells, site, r):
    """Cells whose square does not reach into the disc of radius r round ``site``."""
    if r <= 0.0 or cells.ij.shape[0] == 0:
        return np.ones(cells.ij.shape[0], bool)
    a = cells.side
    lo = cells.ij * a
    near = np.clip(np.asarray(site, float)[None, :], lo, lo + a)
    return np.hypot(near[:, 0] - site[0], near[:, 1] - site[1]) >= r


#: Half-length [m] of the strip round the place a search got stuck in which a certificate is looked for first
#: (a wall or ring that stopped the search lies there; beyond two windows and lookaheads of the default options).
STRIP = 80.0
#: Longest corridor [m] whose every obstacle is also searched for a certificate (in the last corridor, once).  A
#: longer one is searched in the strip only: the whole of a 7.2 km x 200 m corridor at the Viking Lander 1 density
#: holds millions of obstacles (tens of seconds and gigabytes per leg), while the wall that stopped the cut test
#: lies in the window where it stopped.  Fewer obstacles can lose a proof, never make a false one.
FULL_CORRIDOR_MAX = 1200.0


def leg_certificate(planner: LegPlanner, source, around: float | None = None) -> Certificate | None:
    """A certificate that ``planner``'s leg has no path in its corridor, or None.

    The corridor is the planner's search region (t in [i_min h, i_max h],
    |d| <= J h); the obstacles are every keep-out disc that can reach it and
    the slope cells over it, less those that reach into a site disc of the
    radius the search used (module docstring).  With ``around`` (a leg-frame
    t [m]) only the obstacles of the strip t ± :data:`STRIP` are used: a
    certificate found with fewer obstacles holds with all of them, and the
    strip of a long, wide corridor holds a small part of its discs.
    """
    f = planner.frame
    h = planner.h
    t_lo, t_hi, W = planner.i_min * h, planner.i_max * h, planner.J * h
    a, b = (t_lo, t_hi) if around is None else (max(t_lo, around - STRIP), min(t_hi, around + STRIP))
    scene = source.load(a, b, -W, W, 0.0)
    cx, cy = f.to_world(scene.kt, scene.kd)
    centres = np.stack([np.atleast_1d(cx), np.atleast_1d(cy)], axis=1).reshape(-1, 2)
    R = np.asarray(scene.kR, float)
    p = planner.p
    cells = SlopeCells.from_grid(scene.gvec, scene.cx0, scene.cy0, planner.a, p.theta_up, p.theta_dn, p.theta_cs)
    r_goal = float(planner.site_r[1])  # the site radii the search used (grown when a site was enclosed)
    r_start = 0.0 if planner.fixed_start else float(planner.site_r[0])
    keep = _site_clear(centres, R, f.B, r_goal) & _site_clear(centres, R, f.A, r_start)
    ckeep = _cells_clear(cells, f.B, r_goal) & _cells_clear(cells, f.A, r_start)
    sel = cells.impassable() & ckeep
    cells = SlopeCells(cells.side, cells.ij[sel], cells.g[sel], p.theta_up, p.theta_dn, p.theta_cs)
    return separation_certificate(f.A, f.B, (t_lo, t_hi, W), centres[keep], R[keep], cells)


def decide_leg(p: LegParams, tmap: TerrainMap, A, B, opts: PlannerOptions | None = None, *,
               fixed_start: bool = False) -> LegVerdict:
    """Plan A -> B and decide the leg: ok, blocked (with a certificate) or unresolved (module docstring).

    Parameters
    ----------
    p : LegParams
    tmap : TerrainMap
    A, B : (float, float)
        Start and goal site, world frame [m].
    opts : PlannerOptions or None
        ``corridor``, ``resolution``, ``on_blocked``, ``max_corridor`` and
        ``min_resolution`` decide the attempts.
    fixed_start : bool
        The robot stands at A (it is not a site to be chosen within).
    """
    opts = (opts or PlannerOptions()).validated()
    frame = LegFrame(A, B)
    return _decide(p, MapSource(p, tmap, frame) if frame.D > 0 else None, frame, opts, fixed_start)


def decide_on_discs(p: LegParams, A, B, centers, radii, opts: PlannerOptions | None = None, *,
                    fixed_start: bool = False) -> LegVerdict:
    """:func:`decide_leg` among keep-out discs on flat ground (constructed scenes; centres world [m], keep-out radii [m])."""
    opts = (opts or PlannerOptions()).validated()
    frame = LegFrame(A, B)
    return _decide(p, DiscSource(frame, centers, radii), frame, opts, fixed_start)


#: Largest grid the verdict asks for, in band cells per metre of leg, 2 W / h² (W corridor half-width [m], h grid
#: side [m]).  The planner's windows hold the whole band, so memory grows as W / h²: a 25 cm-wide design refined to
#: 6.3 mm within W = 100 m (5.0e6 cells/m) took 12.4 GB in one process, and two workers exhausted 24 GB.  Above the
#: cap an attempt is not made (recorded as "memory limit") and the leg, without a certificate, is unresolved on the
#: grids tried.  The default Mars designs stay below it (the finest, team 19's at 0.91 cm and W = 100 m: 2.4e6).
MAX_BAND_CELLS_PER_M = 3.0e6


#: The leg length the work limit ``PlannerOptions.max_nodes`` is given for [m]: a leg of length D may settle
#: max_nodes × max(1, D / WORK_LIMIT_LENGTH) nodes (:func:`work_limit`), since the nodes a search settles grow with
#: the leg's length (a band of the same width along it).  400 m is the map-fidelity segment, so segments keep the
#: limit they had; a 3-7 km leg of a whole mission, from the start to a route's first site, gets 8-18 times it.
WORK_LIMIT_LENGTH = 400.0


def work_limit(max_nodes: int, D: float) -> int:
    """Grid nodes a leg of length ``D`` [m] may settle over all its searches: max_nodes × max(1, D / 400 m)."""
    return int(int(max_nodes) * max(1.0, float(D) / WORK_LIMIT_LENGTH))


def band_cells_per_m(W: float, h: float) -> float:
    """Band cells per metre of leg of a corridor of half-width ``W`` [m] on a grid of side ``h`` [m]: 2 W / h²."""
    return 2.0 * float(W) / float(h) ** 2


def _decide(p: LegParams, source, frame: LegFrame, opts: PlannerOptions, fixed_start: bool) -> LegVerdict:
    if frame.D == 0.0:
        plan = LegPlan(np.array([frame.A, frame.B]), "ok", None, float("nan"))
        return LegVerdict("ok", plan, float(opts.corridor), float("nan"), None, ())
    h0 = opts.resolution if opts.resolution is not None else p.width / 10.0
    h_floor = opts.min_resolution if opts.min_resolution is not None else 0.25 * h0
    attempts = []
    spent = [0]  # grid nodes settled by the leg's searches so far (work_limit bounds them)
    budget = work_limit(opts.max_nodes, frame.D)

    full = {}  # corridor W -> certificate from every obstacle of the corridor (looked for once per W: it needs no grid)

    def attempt(W, h, look=True):
        planner = LegPlanner(p, source, frame, replace(opts, corridor=W, resolution=h), fixed_start=fixed_start,
                             node_budget=budget - spent[0])
        plan = planner.plan()
        spent[0] += planner.stats.nodes
        if plan.status == "ok":
            attempts.append(Attempt(W, planner.h, "ok", ""))
            return planner, plan, None
        # first where the search got stuck (cheap), then -- in the last corridor -- the whole corridor
        cert = leg_certificate(planner, source, around=plan.blocked.t) if look and plan.blocked is not None else None
        last = not (opts.on_blocked == "widen" and W < opts.max_corridor)
        short = (planner.i_max - planner.i_min) * planner.h <= FULL_CORRIDOR_MAX
        if cert is None and look and last and short and W not in full:
            full[W] = leg_certificate(planner, source)
            cert = full[W]
        limit = plan.blocked is not None and plan.blocked.reason == "work limit"
        label = "" if not look else ("none" if cert is None else cert.kind)
        attempts.append(Attempt(W, planner.h, "work limit" if limit else "no path", label))
        return planner, plan, cert

    def out_of_work():
        return spent[0] >= budget

    def fits(W, h):  # the grid is within MAX_BAND_CELLS_PER_M; else the attempt is recorded, not made
        if band_cells_per_m(W, h) <= MAX_BAND_CELLS_PER_M:
            return True
        attempts.append(Attempt(W, h, "memory limit", ""))
        return False

    # widen on the initial grid: a path, a ring (blocked in every corridor), or the widest corridor
    W = float(opts.corridor)
    planner = plan = cert = None
    while True:
        if not fits(W, h0):  # only the first corridor can fail here (a wider one is checked before widening)
            break
        planner, plan, cert = attempt(W, h0)
        if plan.status == "ok":
            return LegVerdict("ok", plan, W, planner.h, None, tuple(attempts))
        if cert is not None and not cert.uses_walls:
            return LegVerdict("blocked", plan, W, planner.h, cert, tuple(attempts))
        if out_of_work():
            # a next corridor not tried is recorded (once), so that the verdict says the work ran out first
            if opts.on_blocked == "widen" and W < opts.max_corridor and attempts[-1].status != "work limit":
                attempts.append(Attempt(min(2.0 * W, float(opts.max_corridor)), h0, "work limit", ""))
            break
        if opts.on_blocked == "widen" and W < opts.max_corridor:
            wider = min(2.0 * W, float(opts.max_corridor))
            if not fits(wider, h0):
                break
            W = wider
            continue
        break
    # no certificate in the widest corridor: the grid may be too coarse; refine down to the floor
    # (the whole corridor was searched for a certificate once: a finer grid changes no geometry, so none is looked for)
    h = h0
    while plan is not None and cert is None and 0.5 * h >= h_floor * (1.0 - 1e-9):
        if out_of_work():  # the next grid is not tried (recorded once: a corridor not tried already says so)
            if not attempts or attempts[-1].status != "work limit":
                attempts.append(Attempt(W, 0.5 * h, "work limit", ""))
            break
        if not fits(W, 0.5 * h):
            break
        h *= 0.5
        planner, plan, cert = attempt(W, h, look=False)
        if plan.status == "ok":
            return LegVerdict("ok", plan, W, planner.h, None, tuple(attempts))
    if plan is None:  # not even the first corridor on the initial grid fits the memory cap
        raise ValueError(f"leg verdict: the initial grid h = {h0:g} m in W = {W:g} m needs "
                         f"{band_cells_per_m(W, h0):.3g} band cells per metre, above MAX_BAND_CELLS_PER_M = "
                         f"{MAX_BAND_CELLS_PER_M:.3g}; give the planner a coarser resolution or a narrower corridor")
    if cert is not None:
        return LegVerdict("blocked", plan, W, planner.h, cert, tuple(attempts))
    return LegVerdict("unresolved", plan, W, planner.h, None, tuple(attempts))
