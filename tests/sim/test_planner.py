"""The map-mode leg planner: known optima, blocking by exact connectivity, and a track audit.

Truths: hand geometry (tangent-arc-tangent round a disc, straight line through
a slot or a gap), the definition of "blocked" (a wall of overlapping keep-out
discs across the whole corridor leaves no path), and, for random terrain, the
map itself: every driven track is sampled densely here and checked against
every keep-out disc and every slope cell it crosses, without the planner's
own bookkeeping.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rovsim.sim.map import path_planner as pl
from rovsim.sim import traverse as tv
from rovsim.sim.leg_params import check_traversability, leg_params
from rovsim.sim.map.agent import audit_track
from rovsim.sim.map.terrain_map import BUMP, TerrainMap


@pytest.fixture(scope="module")
def params(mission, table43):
    return leg_params(table43, mission, check_traversability(None, table43))


def _length(points):
    return float(np.hypot(*np.diff(points, axis=0).T).sum())


def test_single_disc_detour_is_tangent_arc_tangent_within_1_percent(params):
    # a disc of radius R centred on the line halfway between A and B, |AB| = D: the shortest path
    # is tangent (length sqrt(d² - R²), d = D/2) + arc (angle π - 2 acos(R/d)) + tangent
    R, D = 1.0, 10.0
    r = pl.plan_on_discs(params, (0.0, 0.0), (D, 0.0), [(D / 2, 0.0)], [R])
    d = D / 2
    opt = 2 * math.sqrt(d * d - R * R) + R * (math.pi - 2 * math.acos(R / d))
    assert r.status == "ok"
    assert opt <= _length(r.points) < 1.01 * opt  # never shorter (it clears the disc), within 1 %


def test_two_discs_on_the_line_are_passed_by_the_shorter_common_outline(params):
    # two equal discs on the line, touching each other: the optimum is the taut string over both,
    # tangent + quarter arc + straight top (between the tops) + quarter arc + tangent; hand formula below
    R, D = 0.8, 12.0
    c1, c2 = 5.0, 5.0 + 2 * R
    r = pl.plan_on_discs(params, (0.0, 0.0), (D, 0.0), [(c1, 0.0), (c2, 0.0)], [R, R])
    d = c1  # A to the first centre; B to the second is D - c2 = 5.4 (not symmetric)
    e = D - c2

    def side(dd):  # tangent from a point at distance dd on the line + arc up to the top of the disc
        return math.sqrt(dd * dd - R * R) + R * (math.pi / 2 - math.acos(R / dd))

    opt = side(d) + (c2 - c1) + side(e)
    assert r.status == "ok"
    assert opt - 1e-9 <= _length(r.points) < 1.01 * opt


def test_slot_between_two_walls_is_driven_straight(params):
    # two walls of overlapping discs parallel to the line, 0.5 m of free centre space each side:
    # the straight line is free and optimal, length D exactly
    xs = np.arange(-2.0, 22.0, 0.3)
    cen = np.concatenate([np.stack([xs, np.full(xs.size, 0.9)], 1), np.stack([xs, np.full(xs.size, -0.9)], 1)])
    r = pl.plan_on_discs(params, (0.0, 0.0), (20.0, 0.0), cen, np.full(cen.shape[0], 0.4))
    assert r.status == "ok"
    assert _length(r.points) == pytest.approx(20.0, rel=1e-9)


def _wall(x, gap_centre, gap, R=0.3, half=30.0):
    """Overlapping discs across y in [-half, half] at t = x, leaving a free centre-space gap of width ``gap``."""
    step = 1.5 * R  # neighbours overlap: no passage between them
    lo = gap_centre - gap / 2 - R  # centre of the disc just below the gap
    hi = gap_centre + gap / 2 + R
    below = np.arange(lo, -half - R, -step)
    above = np.arange(hi, half + R, step)
    ys = np.concatenate([below, above])
    return np.stack([np.full(ys.size, x), ys], 1), np.full(ys.size, R)


def test_wall_across_the_corridor_is_blocked_with_reason_and_place(params):
    cen, R = _wall(6.0, 0.0, -0.05)  # discs overlap at the "gap" too
    r = pl.plan_on_discs(params, (0.0, 0.0), (12.0, 0.0), cen, R, pl.PlannerOptions(corridor=8.0))
    assert r.status == "blocked" and r.blocked.reason == "corridor"
    assert r.blocked.t < 6.0  # the farthest point reached lies before the wall


def test_gap_just_wider_than_the_footprint_is_driven_through(params):
    opts = pl.PlannerOptions(corridor=8.0)
    h = params.width / 10
    # the discs are already inflated by half the footprint: a centre-space gap of 3 h is a physical
    # gap 3 h wider than the footprint (the grid needs one node row inside it)
    cen, R = _wall(6.0, 1.0, 3 * h)
    r = pl.plan_on_discs(params, (0.0, 0.0), (12.0, 0.0), cen, R, opts)
    assert r.status == "ok"
    # through the gap at d = 1: about 2 sqrt(6² + 1²) = 12.17 m (round the wall's ends it would be >= 2 sqrt(36 + 8²) = 20 m)
    assert _length(r.points) < 12.5


def test_gap_just_narrower_than_the_footprint_goes_round_or_is_blocked(params):
    h = params.width / 10
    cen, R = _wall(6.0, 1.0, -0.2 * h)  # the footprint does not fit by a fifth of a grid side
    blocked = pl.plan_on_discs(params, (0.0, 0.0), (12.0, 0.0), cen, R, pl.PlannerOptions(corridor=8.0))
    assert blocked.status == "blocked"
    cen, R = _wall(6.0, 1.0, -0.2 * h, half=5.0)  # a shorter wall: the robot goes round its end
    r = pl.plan_on_discs(params, (0.0, 0.0), (12.0, 0.0), cen, R, pl.PlannerOptions(corridor=8.0))
    assert r.status == "ok" and _length(r.points) > 2 * math.hypot(6.0, 5.0)


def test_empty_map_takes_exactly_D_over_v(mission, table43):
    m = mission.replace(**{"terrain.bump_L": 0.0, "terrain.ditch_L": 0.0, "terrain.slope_sigma": 1e-6, "delays.k_slope": 0.0})
    tmap = TerrainMap.for_design(m, 1, table43)
    r = tv.traverse_leg(table43, m, (10.0, -3.0), (70.0, 77.0), tmap)  # a 3-4-5 leg of 100 m
    v = tv.analytic_reference(table43, m).nominal_velocity
    assert r.status == "ok"
    assert r.distance == pytest.approx(100.0, rel=1e-12) and r.time == pytest.approx(100.0 / v, rel=1e-12)


def _dense_audit(p, tmap, track, A, B):
    """Sample the track every 1 cm: distance to every keep-out disc, and the slope limits of each sample's cell."""
    pts = np.asarray(track)
    seg = np.diff(pts, axis=0)
    n = np.maximum(1, np.ceil(np.hypot(*seg.T) / 0.01).astype(int))
    samples = np.concatenate([pts[i] + np.linspace(0, 1, k, endpoint=False)[:, None] * seg[i] for i, k in enumerate(n)] + [pts[-1:]])
    u = np.concatenate([np.repeat(seg / np.hypot(*seg.T)[:, None], n, axis=0), seg[-1:] / np.hypot(*seg[-1])])
    lo, hi = samples.min(axis=0) - 3.0, samples.max(axis=0) + 3.0
    obs = tmap.obstacles_in_tiles(np.array([(i, j) for i in range(int(lo[0] // 8) - 1, int(hi[0] // 8) + 2)
                                            for j in range(int(lo[1] // 8) - 1, int(hi[1] // 8) + 2)]))
    R = 0.5 * (obs["diameter"] + p.width)
    lim = np.where(obs["kind"] == BUMP, p.bump_limit, p.ditch_limit)
    ko = obs["diameter"] > lim
    ends = (np.hypot(obs["x"] - A[0], obs["y"] - A[1]) < R) | (np.hypot(obs["x"] - B[0], obs["y"] - B[1]) < R)
    sel = ko & ~ends
    worst = np.inf
    for k in np.nonzero(sel)[0]:
        worst = min(worst, float(np.min(np.hypot(samples[:, 0] - obs["x"][k], samples[:, 1] - obs["y"][k]) - R[k])))
    a = tmap.slope_cell
    g = tmap.slope_vectors(np.floor(samples[:, 0] / a), np.floor(samples[:, 1] / a))
    pitch = g[:, 0] * u[:, 0] + g[:, 1] * u[:, 1]
    roll = np.abs(g[:, 0] * u[:, 1] - g[:, 1] * u[:, 0])
    # samples on a cell boundary belong to either cell: skip the 1e-9 m neighbourhood of the grid lines
    inner = (np.abs(samples / a - np.round(samples / a)) > 1e-9).all(axis=1)
    bad = inner & ((pitch > p.theta_up + 1e-9) | (pitch < -p.theta_dn - 1e-9) | (roll > p.theta_cs + 1e-9))
    return worst, int(bad.sum())


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_track_audit_on_random_terrain(mission, table43, seed):
    # medium density (L = 2 per m² of each kind) and the Viking slopes: a 25 m leg per scene
    m = mission.replace(**{"terrain.bump_L": 2.0, "terrain.ditch_L": 2.0})
    p = leg_params(table43, m, check_traversability(None, table43))
    tmap = TerrainMap.for_design(m, 100 + seed, table43)
    rng = np.random.default_rng(seed)
    A = rng.uniform(-50, 50, 2)
    ang = rng.uniform(0, 2 * math.pi)
    B = A + 25.0 * np.array([math.cos(ang), math.sin(ang)])
    r = tv.traverse_leg(table43, m, A, B, tmap, record_track=True)
    if r.status != "ok":
        assert r.info["blocked_reason"] in ("corridor", "start", "goal", "trapped")
        return
    worst, bad = _dense_audit(p, tmap, r.track, A, B)
    assert worst >= -1e-9, worst  # no sample inside a keep-out disc
    assert bad == 0
    aud = audit_track(p, tmap, r.track)
    assert aud.keepout_touched == 0 and aud.slope_violations == 0
    assert r.distance >= r.straight_distance - 1e-9


def test_same_seed_same_result_and_shared_ground(mission, table43):
    m = mission.replace(**{"terrain.bump_L": 1.0, "terrain.ditch_L": 1.0})
    A, B = (3.0, 4.0), (23.0, -6.0)
    shared = TerrainMap.for_design(m, 77, table43)
    r1 = tv.traverse_leg(table43, m, A, B, shared, record_track=True)
    r2 = tv.traverse_leg(table43, m, A, B, TerrainMap.for_design(m, 77, table43), record_track=True)
    assert r1.time == r2.time and r1.counts == r2.counts and np.array_equal(r1.track, r2.track)


def test_limited_perception_is_safe_reproducible_and_order_free(mission, table43):
    # a short leg at medium density; the sensing robot drives only what it has seen, so its track
    # passes the same audit as the full-knowledge one; running either mode first changes nothing
    m = mission.replace(**{"terrain.bump_L": 2.0, "terrain.ditch_L": 2.0})
    p = leg_params(table43, m, check_traversability(None, table43))
    A, B = np.array([1.0, 2.0]), np.array([19.0, 10.0])
    sens = pl.PlannerOptions(sensing_radius=pl.DEFAULT_SENSING_RADIUS)
    runs = {}
    for order in (("full", "sensing"), ("sensing", "full")):
        tmap = TerrainMap.for_design(m, 5, table43)  # one map, both modes on it, in either order
        for mode in order:
            r = tv.traverse_leg(table43, m, A, B, tmap, record_track=True, planner=sens if mode == "sensing" else None)
            runs.setdefault(mode, []).append(r)
    for mode, (a, b) in runs.items():
        assert a.status == b.status and a.time == b.time and np.array_equal(a.track, b.track), mode
    s, f = runs["sensing"][0], runs["full"][0]
    if s.status == "ok":
        worst, bad = _dense_audit(p, TerrainMap.for_design(m, 5, table43), s.track, A, B)
        assert worst >= -1e-9 and bad == 0
        if f.status == "ok":
            # knowing less never helps: the full-knowledge plan is the optimum of the same cost the
            # sensing robot pays, up to the search's expected-delay field (5 % allowance)
            assert s.time >= 0.95 * f.time


def test_low_density_map_eslv_lies_between_the_closed_form_and_v(mission, table43):
    # L = 0.25 per m², no crossing or climbing cost (t* = k = 0) and practically flat ground: map mode's
    # time is its driven length / v.  The thesis charges every keep-out rock the line meets a semicircle
    # (Eq. 3.3); the planner's tangent detours are never longer, so analytic ESLV <= map ESLV <= v
    # (the stated geometry of the difference); 4 SE of slack on the lower side
    m = mission.replace(**{"terrain.bump_L": 0.25, "terrain.ditch_L": 0.25, "terrain.slope_sigma": 1e-6,
                           "delays.t_star_bump": 0.0, "delays.t_star_ditch": 0.0, "delays.k_slope": 0.0})
    b = tv.simulate_map(table43, m, 80.0, 4, rng=11, progress=False)
    ref = tv.analytic_reference(table43, m)
    est = b.eslv()
    assert est["n"] == 4
    assert est["eslv"] + 4 * est["se"] >= ref.eslv
    assert est["eslv"] <= ref.nominal_velocity * (1 + 1e-12)


def test_audit_of_a_track_that_never_left_its_start(mission, table43, params):
    # a leg blocked where it starts has a one-point track: it drives nothing, so it touches no disc,
    # crosses no slope cell and breaks no limit (the audit must say so, not fail)
    tmap = TerrainMap.for_design(mission, 5, table43)
    aud = audit_track(params, tmap, np.array([[3.0, 4.0]]))
    assert aud.keepout_touched == 0 and aud.slope_violations == 0 and aud.chords.n == 0
    assert aud.crossed[BUMP].size == 0
