"""The traversal engine: thesis mode against the closed form, map-mode invariants.

Truths: the closed-form ESLV (Eq. 3.15 / D.12) and Table 3.4 per-class N, T̂
(rovsim.model.eslv, itself checked against quad in tests/test_eslv.py); Poisson
moments; hand calculations of detour geometry (a semicircle round a disc
centred on the line adds (π-2)R, Eq. 3.3 with y = 2R); D/v on empty ground.
Statistical tests are seeded and assert |estimate - truth| < 4 SE.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rovsim.errors import RovsimError
from rovsim.sim import traverse as tv
from rovsim.sim.map.terrain_map import TerrainMap
from rovsim.runtime.seeds import replicate_seeds
from rovsim.sim.traversability import Traversability


def _mission(mission, **over):
    return mission.replace(**over) if over else mission


# (name, mission overrides [SI], traversability or None); K_m from easy (0.02) to hard (0.73)
CASES = [
    ("table43-viking1", {}, None),
    ("easy-sparse-gentle", {"terrain.bump_L": 0.5, "terrain.ditch_L": 0.5, "terrain.slope_sigma": math.radians(10)}, None),
    ("hard-Km-0.73", {}, (0.5, 0.4, 0.02, 0.1)),
    ("tilted-mean-slope", {"terrain.slope_mean": math.radians(6)}, None),
    ("steep-sigma-35deg", {"terrain.slope_sigma": math.radians(35)}, None),
]


def _trav(spec, design):
    return None if spec is None else Traversability(*spec)


@pytest.mark.parametrize("name, over, spec", CASES, ids=[c[0] for c in CASES])
def test_thesis_mode_matches_closed_form_eslv(mission, table43, name, over, spec):
    m = _mission(mission, **over)
    trav = _trav(spec, table43)
    ref = tv.analytic_reference(table43, m, trav)
    batch = tv.simulate_thesis(table43, m, 400.0, 120, rng=2024, traversability=trav, progress=False)
    est = batch.eslv()
    assert est["n_not_ok"] == 0
    # the closed form is exact for the renewal process; 4 SE is a 6e-5 two-sided false-alarm rate
    assert abs(est["eslv"] - ref.eslv) < 4.0 * est["se"], (name, est, ref.eslv)
    # the interval is not so wide that the test is empty: the SE is below 1 % of ESLV
    assert est["se"] < 0.01 * ref.eslv
    if name == "hard-Km-0.73":
        assert ref.K_m > 0.7


@pytest.mark.parametrize("name, over, spec", [CASES[0], CASES[2]], ids=[CASES[0][0], CASES[2][0]])
def test_thesis_mode_per_class_counts_and_delays_match_table_3_4(mission, table43, name, over, spec):
    m = _mission(mission, **over)
    trav = _trav(spec, table43)
    ref = tv.analytic_reference(table43, m, trav)
    batch = tv.simulate_thesis(table43, m, 400.0, 120, rng=7, traversability=trav, progress=False)
    for c, e in batch.per_class().items():
        N, N_se = e["N"]
        T, T_se = e["T_hat"]
        assert abs(N - ref.N[c]) < 4.0 * N_se, (c, N, ref.N[c], N_se)  # ratio estimator, delta-method SE
        if c in ("usm", "dsm", "dsc"):
            # deterministic per encounter: Δ/v (Eq. 3.7) and 0 (Eq. 3.6), up to summation rounding
            assert T == pytest.approx(ref.T_hat[c], rel=1e-12, abs=1e-15)
        else:
            assert abs(T - ref.T_hat[c]) < 4.0 * T_se, (c, T, ref.T_hat[c], T_se)


def test_thesis_mode_diverges_cleanly_when_Km_at_least_1(mission, table43):
    trav = Traversability(0.2, 0.2, 0.01, 0.01)
    ref = tv.analytic_reference(table43, mission, trav)
    assert ref.K_m >= 1.0 and not ref.finite
    batch = tv.simulate_thesis(table43, mission, 20.0, 3, rng=0, traversability=trav, max_extra_factor=20.0, progress=False)
    assert set(batch.status.tolist()) == {"diverged"} and np.all(np.isinf(batch.time))
    est = batch.eslv()
    assert est["eslv"] is None and est["lo"] is None and est["n_not_ok"] == 3 and est["not_finished"] == {"diverged": 3}


def test_thesis_mode_same_seed_same_numbers_and_spawned_streams(mission, table43):
    a = tv.simulate_thesis(table43, mission, 200.0, 5, rng=99, progress=False)
    b = tv.simulate_thesis(table43, mission, 200.0, 5, rng=99, progress=False)
    assert np.array_equal(a.time, b.time) and all(np.array_equal(a.counts[c], b.counts[c]) for c in a.counts)
    # replicate i is the SeedSequence(99).spawn child i, alone or in the batch
    kids = np.random.SeedSequence(99).spawn(5)
    for i in (0, 3):
        r = tv.thesis_replicate(table43, mission, 200.0, kids[i])
        assert r.time == a.time[i]
        alone = tv.simulate_thesis(table43, mission, 200.0, 1, rng=99, first_replicate=i, progress=False)
        assert alone.time[0] == a.time[i]
    assert np.unique(a.time).size == 5  # independent streams differ
    c = tv.simulate_thesis(table43, mission, 200.0, 5, rng=100, progress=False)
    assert not np.array_equal(a.time, c.time)


def _empty_ground(mission):
    # no rocks or ditches, a practically flat field (σ = 1e-6 rad: no patch ever exceeds the limits) and k = 0
    return mission.replace(**{"terrain.bump_L": 0.0, "terrain.ditch_L": 0.0, "terrain.slope_sigma": 1e-6, "delays.k_slope": 0.0})


def test_zero_obstacle_terrain_takes_exactly_D_over_v(mission, table43):
    m = _empty_ground(mission)
    v = tv.analytic_reference(table43, m).nominal_velocity
    r = tv.thesis_replicate(table43, m, 1234.5, 1)
    assert r.time == pytest.approx(1234.5 / v, rel=1e-15) and r.distance == 1234.5
    tmap = TerrainMap.for_design(m, 1, table43)
    rm = tv.traverse_leg(table43, m, (10.0, -3.0), (130.0, 157.0), tmap)
    # 200 m leg (3-4-5 triangle); pieces sum to the straight line up to float rounding
    assert rm.status == "ok"
    assert rm.distance == pytest.approx(200.0, rel=1e-12)
    assert rm.time == pytest.approx(200.0 / v, rel=1e-12)
    assert sum(rm.counts[c] for c in ("usm", "dsm", "bc", "bm", "dc", "dm")) == 0


def test_map_mode_contact_counts_match_poisson_rate(mission, table43):
    # no rock is blocked (limits far above any sampled size), no slope is avoided and crossing or
    # climbing costs nothing (t* = k = 0): the straight line is the fastest path, the footprint
    # sweeps it, so the number of bumps touched is Poisson with mean L (c + 1/s) D (Eq. 2.5)
    trav = Traversability(1.5, 1.5, 5.0, 5.0)
    m = mission.replace(**{"terrain.slope_sigma": math.radians(5), "delays.t_star_bump": 0.0, "delays.t_star_ditch": 0.0,
                           "delays.k_slope": 0.0})
    D = 300.0
    lam = m.terrain.bump_L * (table43.C + 2 * table43.b_w + 1.0 / m.terrain.bump_s)
    r = tv.map_replicate(table43, m, D, 5, trav)
    assert r.distance == pytest.approx(D, rel=1e-12)
    for c in ("bc", "dc"):
        assert abs(r.counts[c] - lam * D) < 4.0 * math.sqrt(lam * D), c  # Poisson SD
    # slope cells: one visit per cell crossed, i.e. 1 + the grid lines crossed (hand count from the end
    # points); averaged over headings that is D (4/π)/a = D/B with a = 4B/π (Cauchy), Eq. (2.1)
    a = r.info["slope_cell_m"]
    assert a == pytest.approx(4 * table43.B / math.pi, rel=1e-15)
    phi = r.info["heading_rad"]
    x1, y1 = D * math.cos(phi), D * math.sin(phi)
    # the leg starts at the origin, a grid corner: its first cell is the one it enters
    e = 1e-9
    lines = abs(math.floor(x1 / a) - math.floor(e * math.cos(phi) / a)) + abs(math.floor(y1 / a) - math.floor(e * math.sin(phi) / a))
    assert r.counts["usc"] + r.counts["dsc"] == 1 + lines


def test_map_same_ground_same_obstacles_and_reverse_sees_opposite_slope(mission, table43):
    trav = Traversability(1.5, 1.5, 5.0, 5.0)  # straight line both ways (nothing costs): the same cells and rocks
    mission = mission.replace(**{"delays.t_star_bump": 0.0, "delays.t_star_ditch": 0.0, "delays.k_slope": 0.0})
    A, B = (3.0, 4.0), (43.0, -26.0)
    shared = TerrainMap.for_design(mission, 77, table43)
    r1 = tv.traverse_leg(table43, mission, A, B, shared, trav)
    r2 = tv.traverse_leg(table43, mission, A, B, shared, trav)  # one robot driving twice
    r3 = tv.traverse_leg(table43, mission, A, B, TerrainMap.for_design(mission, 77, table43), trav)  # another robot, same seed
    assert r1.counts == r2.counts == r3.counts and r1.time == r2.time == r3.time
    # the same straight line driven both ways meets the same discs and sees every slope reversed
    from rovsim.sim.leg_params import leg_params
    from rovsim.sim.map.agent import audit_track

    p = leg_params(table43, mission, trav)
    fwd = audit_track(p, shared, np.array([A, B]))
    back = audit_track(p, shared, np.array([B, A]))
    for k in fwd.crossed:
        assert sorted(fwd.crossed[k]) == sorted(back.crossed[k])
    np.testing.assert_allclose(np.sort(fwd.pitch), np.sort(-back.pitch), rtol=0, atol=1e-12)
    other = tv.traverse_leg(table43, mission, A, B, TerrainMap.for_design(mission, 78, table43), trav)
    assert other.counts != r1.counts


def test_map_mode_low_density_runs_and_is_reproducible(mission, table43):
    m = mission.replace(**{"terrain.bump_L": 0.5, "terrain.ditch_L": 0.5})
    a = tv.simulate_map(table43, m, 60.0, 3, rng=4, progress=False)
    b = tv.simulate_map(table43, m, 60.0, 3, rng=4, progress=False)
    assert np.array_equal(a.time, b.time) and set(a.status.tolist()) == {"ok"}
    assert np.all(a.distance >= a.straight_distance - 1e-9)  # detours never shorten a leg
    # rocks avoided (map mode counts what the straight line A -> B cuts): Poisson with mean N_bm (Table 3.4,
    # per metre of line) x the straight distance, about 17 here; within 4 sigma, which also keeps the count
    # above zero, so the robot did drive round rocks (the few discs covering A or B are not counted: < 1 sigma)
    mu = tv.analytic_reference(table43, m).N["bm"] * float(a.straight_distance.sum())
    assert abs(int(a.counts["bm"].sum()) - mu) < 4.0 * math.sqrt(mu) and mu > 10.0
    r = tv.map_replicate(table43, m, 60.0, replicate_seeds(4, 3)[1], record_track=True)
    assert r.time == a.time[1] and r.track is not None and r.track.shape[1] == 2
    np.testing.assert_allclose(r.track[0], [0.0, 0.0], atol=1e-9)
    assert np.hypot(*(r.track[-1] - 60.0 * np.array([math.cos(r.info["heading_rad"]), math.sin(r.info["heading_rad"])]))) <= 2.0


# ----------------------------------------------------------------------------
# Bad input
# ----------------------------------------------------------------------------
def test_bad_input_gives_clear_errors(mission, table43):
    tmap = TerrainMap.for_design(mission, 0, table43)
    cases = [
        (lambda: tv.simulate_thesis(table43, mission, -5.0, 3), "distance"),
        (lambda: tv.simulate_thesis(table43, mission, "far", 3), "distance"),
        (lambda: tv.simulate_thesis(table43, mission, 10.0, 0), "n_replicates"),
        (lambda: tv.simulate_thesis(table43, mission, 10.0, 2, traversability=Traversability(-1.0, 0.5, 0.1, 0.1)), "theta_up"),
        (lambda: tv.simulate_thesis(table43, mission, 10.0, 2, traversability="strong"), "traversability"),
        (lambda: tv.simulate_thesis(table43, mission, 10.0, 2, max_extra_factor=-1), "max_extra_factor"),
        (lambda: tv.traverse_leg(table43, mission, (0, 0), (1, float("nan")), tmap), "end_xy"),
        (lambda: tv.traverse_leg(table43, mission, (0, 0, 0), (1, 1), tmap), "start_xy"),
        (lambda: tv.traverse_leg(table43, mission, (0, 0), (1, 1), "map"), "terrain_map"),
        (lambda: tv.traverse_leg(table43, mission, (0, 0), (1, 1), tmap, planner=tv.PlannerOptions(corridor=0.0)), "corridor"),
        (lambda: tv.traverse_leg(table43, mission, (0, 0), (1, 1), tmap, planner="wide"), "planner"),
    ]
    for fn, field in cases:
        with pytest.raises(RovsimError, match=field):
            fn()
