"""Certified leg verdicts (rovsim.sim.map.leg_verdict): constructed scenes whose answer is known by hand.

Every scene is built from keep-out discs on flat ground (the robot's centre must stay R from each
centre), so its truth is geometry: a wall of overlapping discs from corridor wall to corridor wall
separates A from B (two discs overlap when their centres are closer than the sum of their radii),
a gap between two discs is free when their centres are farther apart than the sum.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rovsim.sim.leg_params import check_traversability, leg_params
from rovsim.sim.map import agent
from rovsim.sim.map.agent import AuditError, audit_track
from rovsim.sim.map.certificate import separation_certificate
from rovsim.sim.map.leg_verdict import decide_on_discs
from rovsim.sim.map.path_planner import LegPlan, PlannerOptions
from rovsim.sim.map.terrain_map import BUMP, TerrainMap


@pytest.fixture(scope="module")
def params(mission, table43):
    return leg_params(table43, mission, check_traversability(None, table43))


def _wall(x, lo, hi, R=0.3):
    """Discs of radius R centred on t = x from d = lo to d = hi, neighbours 1.5 R apart (they overlap)."""
    d = np.arange(lo, hi + 1e-9, 1.5 * R)
    return np.stack([np.full(d.size, x), d], 1), np.full(d.size, R)


def test_wall_across_the_corridor_is_blocked_with_a_certificate_that_verifies(params):
    cen, R = _wall(5.0, -40.0, 40.0)
    opts = PlannerOptions(corridor=3.0, on_blocked="fail")
    v = decide_on_discs(params, (0.0, 0.0), (10.0, 0.0), cen, R, opts)
    assert v.status == "blocked" and v.certificate is not None
    assert v.certificate.kind == "separates" and v.certificate.uses_walls
    # the corridor proved is the grid's: |d| <= J h with J = floor(W / h), t from ceil(W / h) h behind A
    h = v.resolution
    J = math.floor(3.0 / h)
    assert v.certificate.W == pytest.approx(J * h) and f"within W = {J * h:g} m" in v.words
    # the certificate re-checks against the scene, independently of the search
    rect = (-math.ceil(3.0 / h) * h, 10.0 + math.ceil(3.0 / h) * h, J * h)
    # (its disc indices refer to the discs the search loaded: rebuild those arrays from the chain, with every other
    # entry a disc far away that no check can use, so that the verification rests on the chain's own geometry)
    c = v.certificate
    n = int(c.disc_index.max()) + 1
    cen_v, R_v = np.full((n, 2), 1e6), np.full(n, 0.1)
    cen_v[c.disc_index], R_v[c.disc_index] = c.disc_centres, c.disc_radii
    assert all(any(np.allclose(x, y) for y in cen) for x in c.disc_centres)  # the chain's discs are the scene's
    assert c.verify((0.0, 0.0), (10.0, 0.0), rect, cen_v, R_v)
    # one attempt only: a certificate needs no finer grid, and "fail" does not widen
    assert [a.corridor for a in v.attempts] == [3.0]


def test_widening_doubles_the_corridor_up_to_max_and_says_which_w_was_needed(params):
    # the wall ends at |d| = 5 m: blocked within 3 m (the wall reaches both corridor walls), free at 6 m
    cen, R = _wall(5.0, -5.0, 5.0)
    v = decide_on_discs(params, (0.0, 0.0), (10.0, 0.0), cen, R, PlannerOptions(corridor=3.0, max_corridor=12.0))
    assert v.status == "ok" and v.corridor == 6.0
    assert [(a.corridor, a.status) for a in v.attempts] == [(3.0, "no path"), (6.0, "ok")]
    assert v.attempts[0].certificate == "separates"
    # a wall wider than the widest corridor stays blocked, within the widest corridor
    cen, R = _wall(5.0, -40.0, 40.0)
    v = decide_on_discs(params, (0.0, 0.0), (10.0, 0.0), cen, R, PlannerOptions(corridor=3.0, max_corridor=12.0))
    assert v.status == "blocked" and v.corridor == 12.0
    assert [a.corridor for a in v.attempts] == [3.0, 6.0, 12.0]


def test_a_ring_round_the_goal_is_blocked_for_every_corridor_without_widening(params):
    # 24 discs of R = 0.5 m on a circle of radius 2.5 m round B: neighbours 0.65 m apart (< 2R), the ring is closed,
    # and its outside reaches nowhere near the goal site's 8 m disc? It does: the site disc holds the ring, so the
    # certificate must use no obstacle reaching into it -- the ring is made of radius 10 m instead (outside the site).
    n, rad, R = 120, 10.0, 0.5
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    B = np.array([40.0, 0.0])
    cen = B + rad * np.stack([np.cos(a), np.sin(a)], 1)
    v = decide_on_discs(params, (0.0, 0.0), B, cen, np.full(n, R), PlannerOptions(corridor=15.0, max_corridor=60.0))
    assert v.status == "blocked"
    assert v.certificate.kind == "encloses_B" and not v.certificate.uses_walls
    assert [a.corridor for a in v.attempts] == [15.0]


def test_a_path_that_exists_only_behind_a_is_found(params):
    # A in a cup open to the back: a front wall at t = 1 (|d| <= 3) and side walls at d = +-3 from t = -6 to 1.
    # The only way out leads back past t = -6 (more than the 2 m the windows search behind the robot).
    front, Rf = _wall(1.0, -3.0, 3.0)
    t = np.arange(-6.0, 1.0 + 1e-9, 0.45)
    sides = np.concatenate([np.stack([t, np.full(t.size, 3.0)], 1), np.stack([t, np.full(t.size, -3.0)], 1)])
    cen = np.concatenate([front, sides])
    R = np.full(cen.shape[0], 0.3)
    v = decide_on_discs(params, (0.0, 0.0), (20.0, 0.0), cen, R, PlannerOptions(corridor=10.0), fixed_start=True)
    assert v.status == "ok"
    assert v.plan.points[:, 0].min() < -6.0  # it drove back out of the cup
    assert np.allclose(v.plan.points[0], (0.0, 0.0)) and np.allclose(v.plan.points[-1], (20.0, 0.0))


def test_a_gap_outside_the_initial_band_is_found(params):
    # a wall across with one free gap of 1 m (centre space) at d = 7 m: farther off the line than the 4 m band
    gap_d, gap = 7.0, 1.0
    lo, Rl = _wall(5.0, -40.0, gap_d - gap / 2 - 0.3)
    hi = np.stack([np.full(200, 5.0), gap_d + gap / 2 + 0.3 + 0.45 * np.arange(200)], 1)
    cen = np.concatenate([lo, hi])
    R = np.full(cen.shape[0], 0.3)
    v = decide_on_discs(params, (0.0, 0.0), (10.0, 0.0), cen, R, PlannerOptions(corridor=25.0), fixed_start=True)
    assert v.status == "ok" and v.corridor == 25.0
    assert v.plan.points[:, 1].max() > 4.0  # beyond the initial band
    _assert_clear(v.plan.points, cen, R)


def _assert_clear(points, cen, R):
    """Every segment of the path keeps at least R from every centre (exact point-segment distance)."""
    P, Q = points[:-1], points[1:]
    d = Q - P
    L2 = np.maximum((d * d).sum(1), 1e-300)
    s = np.clip(((cen[None, :, :] - P[:, None, :]) * d[:, None, :]).sum(2) / L2[:, None], 0, 1)
    near = P[:, None, :] + s[..., None] * d[:, None, :]
    assert np.all(np.hypot(*(near - cen[None]).transpose(2, 0, 1)) >= R[None, :] - 1e-9)


@pytest.mark.parametrize("rock_gap, refined", [(1.05, None), (1.01, True)])
def test_a_gap_just_wider_than_the_footprint_is_found(params, rock_gap, refined):
    # two walls' end discs leave a rock gap of 1.05 w (free centre-space gap 0.05 w ~ h0 / 2, h0 = w / 10: found on the
    # initial grid) or 1.01 w (0.01 w ~ h0 / 10: the initial grid's conservative edge test misses it, a finer one finds it)
    w = params.width
    R = 0.3 + w / 2  # keep-out radius of a rock of radius 0.3 m
    free = (rock_gap - 1.0) * w
    c = 1.234  # the gap's centre, off the grid's rows and off the straight line
    lo = np.stack([np.full(60, 5.0), c - free / 2 - R - 1.2 * R * np.arange(60)], 1)
    hi = np.stack([np.full(60, 5.0), c + free / 2 + R + 1.2 * R * np.arange(60)], 1)
    cen = np.concatenate([lo, hi])
    Rs = np.full(cen.shape[0], R)
    opts = PlannerOptions(corridor=4.0, on_blocked="fail", min_resolution=w / 80)
    v = decide_on_discs(params, (0.0, 0.0), (10.0, 0.0), cen, Rs, opts, fixed_start=True)
    assert v.status == "ok"
    if refined:
        assert v.resolution < v.attempts[0].resolution  # found on a refined grid
    assert v.attempts[0].certificate == "none"  # the corridor holds no certificate where a gap is free ...
    assert all(a.certificate == "" for a in v.attempts[1:-1])  # ... and a finer grid changes no geometry
    _assert_clear(v.plan.points, cen, Rs)
    # the path goes through the gap: within the free strip at t = 5
    pts = v.plan.points
    k = np.searchsorted(pts[:, 0], 5.0)
    f = (5.0 - pts[k - 1, 0]) / (pts[k, 0] - pts[k - 1, 0])
    d5 = pts[k - 1, 1] + f * (pts[k, 1] - pts[k - 1, 1])
    assert abs(d5 - c) < free / 2


def test_a_certificate_is_never_claimed_where_the_exact_oracle_finds_a_path(params):
    # the same gap scene: the certificate, computed directly, finds no separation (the gap is free by 0.05 w)
    w = params.width
    R = 0.3 + w / 2
    free = 0.05 * w
    cen = np.array([[5.0, -free / 2 - R], [5.0, free / 2 + R]])
    assert separation_certificate((0.0, 0.0), (10.0, 0.0), (-1.0, 11.0, (free / 2 + 2 * R) * 0.999), cen, np.full(2, R)) is None


# ----------------------------------------------------------------------------
# The track audit
# ----------------------------------------------------------------------------
def test_audit_catches_a_track_planted_through_a_keepout_disc(mission, table43, params):
    tmap = TerrainMap.for_design(mission, 7, table43)
    obs = tmap.obstacles_in_tiles(np.array([[i, j] for i in range(-2, 3) for j in range(-2, 3)]))
    big = np.nonzero((obs["kind"] == BUMP) & (obs["diameter"] > params.bump_limit))[0]
    assert big.size, "the map must hold a rock the design cannot cross"
    x, y = obs["x"][big[0]], obs["y"][big[0]]
    aud = audit_track(params, tmap, np.array([[x - 3.0, y], [x + 3.0, y]]))  # straight through its centre
    assert aud.keepout_touched >= 1


def test_audit_catches_a_track_planted_up_a_too_steep_cell(table43):
    import rovsim

    steep = rovsim.load_mission("missions/mars_viking1.toml", overrides=[("terrain.slope_sigma", "30 deg")])
    p = leg_params(table43, steep, check_traversability(None, table43))
    tmap = TerrainMap.for_design(steep, 3, table43)
    a = tmap.slope_cell
    ix, iy = np.meshgrid(np.arange(-20, 20), np.arange(-20, 20), indexing="ij")
    g = tmap.slope_vectors(ix.ravel(), iy.ravel())
    k = int(np.argmax(np.hypot(g[:, 0], g[:, 1])))
    assert np.hypot(*g[k]) > p.theta_up, "the steep map must hold a cell steeper than the design climbs"
    c = (np.array([ix.ravel()[k], iy.ravel()[k]]) + 0.5) * a
    u = g[k] / np.hypot(*g[k])  # straight up its slope: pitch |g| > theta_up
    aud = audit_track(p, tmap, np.array([c - 0.3 * a * u, c + 0.3 * a * u]))
    assert aud.slope_violations >= 1


def test_traverse_leg_fails_loudly_when_the_audit_finds_a_violation(mission, table43, params, monkeypatch):
    tmap = TerrainMap.for_design(mission, 7, table43)
    obs = tmap.obstacles_in_tiles(np.array([[i, j] for i in range(-2, 3) for j in range(-2, 3)]))
    big = np.nonzero((obs["kind"] == BUMP) & (obs["diameter"] > params.bump_limit))[0]
    x, y = float(obs["x"][big[0]]), float(obs["y"][big[0]])
    A, B = (x - 3.0, y), (x + 3.0, y)
    real = agent.decide_leg

    def planted(p, tm, A_, B_, opts, fixed_start=False):
        v = real(p, tm, A_, B_, opts, fixed_start=fixed_start)
        bad = LegPlan(np.array([A_, B_], float), "ok", None, v.plan.resolution, v.plan.stats)
        return type(v)("ok", bad, v.corridor, v.resolution, None, v.attempts)

    monkeypatch.setattr(agent, "decide_leg", planted)
    with pytest.raises(AuditError, match="keep-out"):
        agent.traverse_leg(table43, mission, A, B, tmap)


def test_the_work_limit_stops_the_search_and_only_a_certificate_can_then_block(params):
    # a tiny limit (1000 settled nodes, far below the ~1e4 that the first 38 m window of this 200 m leg settles)
    # stops the search after its first window:
    # an open scene is then unresolved ("work limit"), never blocked, and no further attempts are made ...
    cen, R = np.array([[100.0, 0.0]]), np.array([1.0])  # one disc on the line: a path exists round it
    v = decide_on_discs(params, (0.0, 0.0), (200.0, 0.0), cen, R, PlannerOptions(corridor=3.0, max_nodes=1000))
    assert v.status == "unresolved" and v.certificate is None and "work limit" in v.words
    assert [a.status for a in v.attempts] == ["work limit"]
    # ... while a wall across the corridor is still blocked: the certificate needs no search
    cen, R = _wall(5.0, -40.0, 40.0)
    v = decide_on_discs(params, (0.0, 0.0), (200.0, 0.0), cen, R, PlannerOptions(corridor=3.0, on_blocked="fail", max_nodes=1000))
    assert v.status == "blocked" and v.certificate.kind == "separates"


def test_a_robot_wedged_in_an_off_lattice_channel_leaves_by_a_straight_move(params, monkeypatch):
    # A between two large keep-out discs whose boundaries leave a channel of half-width 0.1 h along the direction
    # (5, 1) (11.3 deg, none of the grid's 32 directions): within 6 h of A the only lattice node in the channel is
    # (5 h, h) -- every lattice move from A leaves it.  A robot standing at A must leave by that straight move.
    from rovsim.sim.map.path_planner import LegPlanner

    D = 20.0
    h = D / math.ceil(D / (params.width / 10))  # the grid side of this leg (B is a node)
    u = np.array([5.0, 1.0]) / math.hypot(5.0, 1.0)
    n = np.array([-u[1], u[0]])
    R, half = 3.0, 0.1 * h
    cen = np.array([n * (R + half), -n * (R + half)])
    opts = PlannerOptions(corridor=5.0, on_blocked="fail", min_resolution=h)
    v = decide_on_discs(params, (0.0, 0.0), (D, 0.0), cen, np.full(2, R), opts, fixed_start=True)
    assert v.status == "ok"
    assert np.allclose(v.plan.points[0], (0.0, 0.0)) and np.allclose(v.plan.points[1], (5 * h, h))
    _assert_clear(v.plan.points, cen, np.full(2, R))
    # without the straight first moves the robot cannot leave (and no certificate claims it is enclosed)
    monkeypatch.setattr(LegPlanner, "ESCAPE", 0)
    v = decide_on_discs(params, (0.0, 0.0), (D, 0.0), cen, np.full(2, R), opts, fixed_start=True)
    assert v.status == "unresolved"


def test_a_certificate_is_looked_for_first_in_the_strip_where_the_search_stopped(params):
    # a wall across the corridor at t = 5 m of a 300 m leg: the strip round t = 5 holds it, the strip round
    # t = 200 (beyond STRIP = 80 m of it) does not -- fewer obstacles can only lose proofs -- and the whole corridor does
    from rovsim.sim.map.leg_verdict import STRIP, leg_certificate
    from rovsim.sim.map.path_planner import DiscSource, LegFrame, LegPlanner

    cen, R = _wall(5.0, -40.0, 40.0)
    frame = LegFrame((0.0, 0.0), (300.0, 0.0))
    source = DiscSource(frame, cen, R)
    planner = LegPlanner(params, source, frame, PlannerOptions(corridor=3.0))
    assert 200.0 - STRIP > 5.0 + 0.3
    assert leg_certificate(planner, source, around=5.0).kind == "separates"
    assert leg_certificate(planner, source, around=200.0) is None
    assert leg_certificate(planner, source).kind == "separates"


def test_a_goal_stop_on_a_steeper_cell_costs_the_penalty_and_a_level_one_does_not(table43):
    # on steep ground (slope σ = 30 deg) the goal site's candidate stops are split by their cell's slope read
    # from the map itself: |g| <= min(θ_up, θ_dn, θ_cs) -> approach cost 2 r / v only; steeper -> + STEEP_STOP
    import rovsim
    from rovsim.sim.map.path_planner import LegFrame, LegPlanner, MapSource

    steep = rovsim.load_mission("missions/mars_viking1.toml", overrides=[("terrain.slope_sigma", "30 deg")])
    p = leg_params(table43, steep, check_traversability(None, table43))
    tmap = TerrainMap.for_design(steep, 11, table43)
    frame = LegFrame((0.0, 0.0), (40.0, 0.0))
    planner = LegPlanner(p, MapSource(p, tmap, frame), frame, PlannerOptions())
    k = int(math.ceil(2.5 / planner.h))
    win = planner.window(planner.iB - k, planner.iB + k, -k, k)
    nodes, cost = planner._site_nodes(win, planner.iB)
    li, lj = nodes // win.nj, nodes % win.nj
    x, y = frame.to_world(win.t0 + li * planner.h, win.d0 + lj * planner.h)
    a = tmap.slope_cell
    g = tmap.slope_vectors(np.floor(x / a).astype(int), np.floor(y / a).astype(int))
    level = np.hypot(g[:, 0], g[:, 1]) <= min(p.theta_up, p.theta_dn, p.theta_cs)
    assert level.any() and (~level).any()  # the site area holds both kinds at this seed
    offset = np.hypot(x - 40.0, y - 0.0)
    assert np.allclose(cost[level], 2 * offset[level] / p.v)
    assert np.allclose(cost[~level], 2 * offset[~level] / p.v + LegPlanner.STEEP_STOP)


def test_a_grid_above_the_memory_cap_is_not_tried_and_the_leg_stays_unresolved(params, monkeypatch):
    # the scene of the refined-gap test (rock gap 1.01 w: found only on a refined grid), with the cap lowered
    # between the initial grid and its first refinement: the refinement is recorded as "memory limit", not made
    from rovsim.sim.map import leg_verdict as lv

    w = params.width
    R = 0.3 + w / 2
    free = 0.01 * w
    c = 1.234
    lo = np.stack([np.full(60, 5.0), c - free / 2 - R - 1.2 * R * np.arange(60)], 1)
    hi = np.stack([np.full(60, 5.0), c + free / 2 + R + 1.2 * R * np.arange(60)], 1)
    cen = np.concatenate([lo, hi])
    Rs = np.full(cen.shape[0], R)
    opts = PlannerOptions(corridor=4.0, on_blocked="fail", min_resolution=w / 80)
    h0 = w / 10
    cap = 0.5 * (lv.band_cells_per_m(4.0, h0) + lv.band_cells_per_m(4.0, h0 / 2))
    monkeypatch.setattr(lv, "MAX_BAND_CELLS_PER_M", cap)
    v = decide_on_discs(params, (0.0, 0.0), (10.0, 0.0), cen, Rs, opts, fixed_start=True)
    assert v.status == "unresolved" and v.certificate is None
    assert [a.status for a in v.attempts] == ["no path", "memory limit"]
    # (the planner snaps its side so that the band holds a whole number of cells: within 1 % of the side asked for)
    assert v.resolution == pytest.approx(h0, rel=0.01) and v.attempts[1].resolution == pytest.approx(h0 / 2)
    # 2 W / h^2 by hand
    assert lv.band_cells_per_m(100.0, 0.01) == pytest.approx(2e6)
    # a cap below even the first grid is a clear error, not a crash
    monkeypatch.setattr(lv, "MAX_BAND_CELLS_PER_M", 1.0)
    with pytest.raises(ValueError, match="MAX_BAND_CELLS_PER_M"):
        decide_on_discs(params, (0.0, 0.0), (10.0, 0.0), cen, Rs, opts, fixed_start=True)


def test_the_work_limit_grows_with_the_leg_length(params):
    from rovsim.sim.map.leg_verdict import WORK_LIMIT_LENGTH, work_limit

    assert work_limit(1000, 200.0) == 1000 and work_limit(1000, WORK_LIMIT_LENGTH) == 1000
    assert work_limit(1000, 3 * WORK_LIMIT_LENGTH) == 3000 and work_limit(10, 1000.0) == 25
    # on open ground the nodes a search settles grow with the leg's length: find the smallest limit N (to 5 %)
    # with which an open 400 m leg finishes; then a 1200 m leg, which needs about 3 N, finishes with the limit
    # 1.2 N (scaled: 3.6 N) and not with 0.6 N (scaled: 1.8 N)
    none = (np.zeros((0, 2)), np.zeros(0))

    def ok(D, n):
        return decide_on_discs(params, (0.0, 0.0), (D, 0.0), *none, PlannerOptions(corridor=3.0, max_nodes=n)).status == "ok"

    lo, hi = 1000, 4_000_000
    assert ok(400.0, hi) and not ok(400.0, lo)
    while hi > 1.05 * lo:
        mid = int(math.sqrt(lo * hi))
        lo, hi = (lo, mid) if ok(400.0, mid) else (mid, hi)
    assert ok(1200.0, int(1.2 * hi))
    assert not ok(1200.0, int(0.6 * hi))
