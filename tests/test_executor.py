"""The mission executor (rovsim/sim/mission/executor.py).

Truths used here:

* obstacle-free ground (no bumps or ditches, a slope sigma far below every
  limit, k = 0): every robot drives exactly its planned straight legs at the
  nominal speed v = 2(2h + L), so it finishes at D_i / v + S_i, exactly (up to
  float round-off);
* one robot in thesis mode: E[finish] = D / ESLV + S exactly (Eq. 3.9 with the
  App. D cascade, Eq. D.12), i.e. prediction (b) is exact in expectation;
* invariants: completion = max finish, the timeline adds up, streams are
  pure functions of the replicate's SeedSequence.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rovsim.model.eslv import CLASSES
from rovsim.errors import RovsimError
from rovsim.planning.plan import RobotPlan, Stop, TeamPlan, make_plan, sites_from_tasks
from rovsim.planning.predict import plan_estimate
from rovsim.sim.mission.executor import (ExecutorError, MissionParams, mission_part_order, mission_parts, mission_replicate,
                                 mission_split, record_columns, replicate_map, route_legs, run_mission)
from rovsim.runtime.parallel import run_replicates
from rovsim.sim.traverse import analytic_reference

from _plan_helpers import MARS, tiny

RTOL = 1e-12  # float64 round-off of sums of O(100) leg lengths / times


def flat(mission):
    """The same mission on ground with nothing to meet: L = 0, slope sigma 1e-6 rad (P(|θ| > 0.5 rad) = 0), k = 0."""
    return mission.replace(**{"terrain.bump_L": 0.0, "terrain.ditch_L": 0.0, "terrain.slope_sigma": 1e-6,
                              "delays.k_slope": 0.0})


def seeds(n, root=2026):
    return [np.random.SeedSequence(root, spawn_key=(i,)) for i in range(n)]


# ----------------------------------------------------------------------------
# Obstacle-free: simulated = planned distance / v + sampling, exactly
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("team", [1, 3, 8, 12])
@pytest.mark.parametrize("route", ["whole", "legs"])
def test_obstacle_free_thesis_mode_is_distance_over_v_plus_sampling(table43, team, route):
    m = flat(MARS)
    plan = make_plan(m, team, 0.7, "makespan", rng=0)
    p = MissionParams(plan, table43, m, route=route)
    v = 2.0 * (2.0 * table43.h + table43.L)  # Table E.1, velocity factor 2 1/s (hand formula, not the executor's)
    expected = plan.distances / v + plan.sampling_times
    run = run_mission(p, 7)
    np.testing.assert_allclose(run.finish_times, expected, rtol=RTOL)
    assert run.completion_time == pytest.approx(expected.max(), rel=RTOL)
    assert run.status == "ok"
    for rb in run.robots:
        assert rb.driven_distance == pytest.approx(rb.planned_distance, rel=RTOL)  # no detours
        assert all(rb.counts[c] == 0 for c in ("usm", "dsm", "bc", "bm", "dc", "dm"))


def test_obstacle_free_map_mode_is_distance_over_v_plus_sampling(table43):
    # map mode: 2 paths x 3 sites 5 m apart, 3 robots (one crosses between paths)
    m = flat(tiny(n_paths=2, sites=3, spacing=5.0, first=5.0))
    plan = make_plan(m, 3, 0.7, "natural")
    run = run_mission(MissionParams(plan, table43, m, mode="map"), 3, record_tracks=True)
    v = 2.0 * (2.0 * table43.h + table43.L)
    np.testing.assert_allclose(run.finish_times, plan.distances / v + plan.sampling_times, rtol=RTOL)
    for rb, rp in zip(run.robots, plan.robots):
        assert len(rb.tracks) == len(rp.legs())
        w = rp.waypoints()
        for k, tr in enumerate(rb.tracks):  # each track runs from its leg's start to its stop
            np.testing.assert_allclose(tr[0], w[k], atol=1e-9)
            np.testing.assert_allclose(tr[-1], w[k + 1], atol=1e-9)


# ----------------------------------------------------------------------------
# Thesis mode, one robot: mean completion = (b) within 4 SE
# ----------------------------------------------------------------------------
def test_single_robot_thesis_mean_matches_plan_prediction(table43):
    # two 2-km paths, one robot (crossover plan): D = 6 km, S = 10 x 2 x 600 s.  (b) = D / ESLV + S is
    # exact in expectation for one robot (Eq. D.12), so the sample mean must be within 4 SE of it
    # (two-sided, P(fail) ~ 6e-5 for a correct executor; seeded, so deterministic).
    m = tiny(n_paths=2, sites=5)
    eslv = analytic_reference(table43, m).eslv
    plan = make_plan(m, 1, eslv, "natural")
    b = plan_estimate(plan, eslv).time
    p = MissionParams(plan, table43, m)
    x = np.array([run_mission(p, s).completion_time for s in seeds(600)])
    se = x.std(ddof=1) / math.sqrt(x.size)
    assert abs(x.mean() - b) < 4.0 * se, (x.mean(), b, se)
    # the test has power: (a) with the sampling time left out, or v instead of ESLV, is hundreds of SE away
    v = p.nominal_velocity
    assert abs(x.mean() - (plan.total_distance / v + plan.total_sampling_time)) > 20 * se
    assert abs(x.mean() - plan.total_distance / eslv) > 20 * se


def test_whole_route_and_leg_by_leg_have_the_same_distribution(table43):
    # route="whole" drives one traverse of sum(legs); "legs" one per leg.  Thesis-mode ground is Poisson,
    # so both have the same distribution (docstring of rovsim.sim.mission.executor).  Mean: within 4 SE of the
    # difference; variance: log variance ratio within 4 SE, SE ~ sqrt(2/(n1-1) + 2/(n2-1)) (normal
    # approximation: the travel time is a sum of thousands of encounters).
    m = tiny(n_paths=1, sites=5)  # 2 km, 6 legs (5 stops)
    plan = make_plan(m, 1, 0.7, "natural")
    n = 400
    w = np.array([run_mission(MissionParams(plan, table43, m, route="whole"), s).completion_time for s in seeds(n, 1)])
    g = np.array([run_mission(MissionParams(plan, table43, m, route="legs"), s).completion_time for s in seeds(n, 2)])
    se = math.hypot(w.std(ddof=1), g.std(ddof=1)) / math.sqrt(n)
    assert abs(w.mean() - g.mean()) < 4 * se
    log_ratio = math.log(w.var(ddof=1) / g.var(ddof=1))
    assert abs(log_ratio) < 4 * math.sqrt(4.0 / (n - 1))


# ----------------------------------------------------------------------------
# Map mode: robots on the same ground meet the same terrain
# ----------------------------------------------------------------------------
def _twin_plan(mission, robots=2):
    """``robots`` robots with identical routes (every site of path 0, one sample each) plus nothing else."""
    sites = sites_from_tasks(mission)
    start = (mission.tasks.start_x, mission.tasks.start_y)
    path0 = [s for s in sites if s.path == 0]
    assert all(s.samples == robots for s in path0)
    rps = tuple(RobotPlan(j, tuple(Stop(s, 1) for s in path0), start) for j in range(robots))
    return TeamPlan(rps, tuple(path0), start, planner="explicit", variant="twins")


def test_map_mode_split_into_robots_gives_the_same_records(table43):
    # One task per robot: each part rebuilds the replicate's map from its stream, so the records must equal
    # the whole replicates' bit for bit (independent truth: mission_replicate run directly, unsplit).
    m = tiny(n_paths=2, sites=3, spacing=3.0, first=3.0)  # Viking Lander 1 ground, 3 robots, 6-12 m routes
    plan = make_plan(m, 3, 0.7, "natural")
    p = MissionParams(plan, table43, m, mode="map")
    assert mission_parts(p) == 3 and mission_parts(MissionParams(plan, table43, m)) == 1  # thesis mode runs whole
    length = [sum(leg.length for leg in route_legs(rp)) for rp in plan.robots]
    order = mission_part_order(p)
    assert sorted(order) == [0, 1, 2] and all(length[a] >= length[b] for a, b in zip(order, order[1:]))
    ref = [mission_replicate(c, p) for c in seeds(3, 5)]
    assert sum(r["count.bc"] + r["count.bm"] for r in ref) > 0  # they do meet rocks
    got = run_replicates(mission_replicate, p, 5, 3, executor="process", workers=2, chunk_size=1, split=mission_split(),
                         progress=False)
    assert got == [{k: (int(v) if isinstance(v, bool) else v) for k, v in r.items()} for r in ref]


def test_map_mode_robots_on_the_same_path_meet_the_same_terrain(table43):
    m = tiny(n_paths=1, sites=2, spacing=4.0, first=4.0)  # 8 m of Viking Lander 1 ground, 2 samples per site
    plan = _twin_plan(m)
    p = MissionParams(plan, table43, m, mode="map")
    run = run_mission(p, 11)
    a, b = run.robots
    assert sum(a.counts.values()) > 10  # they do meet something (8 m at 5.6 rocks/m^2)
    assert a.counts == b.counts
    assert a.driven_distance == pytest.approx(b.driven_distance, rel=1e-12)
    assert a.finish_time == pytest.approx(b.finish_time, rel=1e-12)
    # another replicate has another map: the same route meets other ground
    other = run_mission(p, 12)
    assert other.robots[0].counts != a.counts or other.robots[0].driven_distance != a.driven_distance
    # the map is a pure function of the replicate's stream: rebuilt, it holds the same rocks
    o1 = replicate_map(p, 11).obstacles_near_segment((0.0, 0.0), (8.0, 0.0), 1.0)
    o2 = replicate_map(p, 11).obstacles_near_segment((0.0, 0.0), (8.0, 0.0), 1.0)
    np.testing.assert_array_equal(o1["x"], o2["x"])
    np.testing.assert_array_equal(o1["diameter"], o2["diameter"])


def test_thesis_mode_robots_get_independent_streams(table43):
    # same routes, thesis mode: each robot's ground is its own stream (child + (1, j)), so twins differ
    m = tiny(n_paths=1, sites=3)
    run = run_mission(MissionParams(_twin_plan(m), table43, m), 5)
    assert run.robots[0].travel_time != run.robots[1].travel_time


# ----------------------------------------------------------------------------
# Streams, records, completion
# ----------------------------------------------------------------------------
def test_replicate_is_a_pure_function_of_its_stream(table43):
    m = tiny(n_paths=3, sites=4)
    p = MissionParams(make_plan(m, 2, 0.7, "natural"), table43, m)
    child = np.random.SeedSequence(99, spawn_key=(4,))
    first = mission_replicate(child, p)
    assert child.n_children_spawned == 0  # the child is read, never spawned from
    assert mission_replicate(child, p) == first
    assert mission_replicate(np.random.SeedSequence(99, spawn_key=(4,)), p) == first
    assert list(first) == list(record_columns(2))


def test_replicates_are_independent(table43):
    # replicate i's stream is child i of the root: completion times of neighbouring replicates are
    # uncorrelated (|rho| < 4 / sqrt(n) for independent pairs) and all distinct
    m = tiny(n_paths=2, sites=3)
    p = MissionParams(make_plan(m, 2, 0.7, "natural"), table43, m)
    n = 300
    x = np.array([mission_replicate(s, p)["mission_time_s"] for s in seeds(n, 3)])
    assert len(np.unique(x)) == n
    rho = np.corrcoef(x[:-1], x[1:])[0, 1]
    assert abs(rho) < 4 / math.sqrt(n - 1)


def test_completion_is_the_last_robots_finish_and_idle_robots_finish_at_zero(table43):
    m = tiny(n_paths=1, sites=2)  # 2 sites x 2 samples = 4 samples: a fifth robot has nothing to do
    plan = make_plan(m, 5, 0.7, "makespan", rng=0)
    idle = [j for j, rp in enumerate(plan.robots) if not rp.stops]
    assert idle
    run = run_mission(MissionParams(plan, table43, m, route="legs"), 8)
    fin = run.finish_times
    assert run.completion_time == fin.max()
    assert run.last_robot == int(np.argmax(fin))
    for j in idle:
        assert fin[j] == 0.0 and run.robots[j].n_legs == 0
    rec = run.to_record()
    assert rec["mission_time_s"] == max(rec[f"finish_s.r{j}"] for j in range(5))
    assert rec["travel_time_s"] == pytest.approx(sum(rec[f"travel_s.r{j}"] for j in range(5)), rel=RTOL)
    assert rec["delay_s.bm"] == pytest.approx(sum(r.delays["bm"] for r in run.robots), rel=RTOL)


def test_leg_by_leg_timeline_adds_up(table43):
    m = tiny(n_paths=2, sites=3)
    plan = make_plan(m, 2, 0.7, "natural")
    run = run_mission(MissionParams(plan, table43, m, route="legs"), 21)
    for rb, rp in zip(run.robots, plan.robots):
        segs = rb.segments
        assert segs[0].start == 0.0
        for s0, s1 in zip(segs[:-1], segs[1:]):
            assert s1.start == s0.end  # no gaps: the robot drives or samples all the time
        assert segs[-1].end == pytest.approx(rb.finish_time, rel=RTOL)
        samples = [s for s in segs if s.kind == "sample"]
        assert [s.samples for s in samples] == [st.samples for st in rp.stops]
        for s in samples:
            assert s.end - s.start == pytest.approx(s.samples * m.tasks.sample_time, rel=RTOL)
        drive = sum(s.end - s.start for s in segs if s.kind == "drive")
        assert drive == pytest.approx(rb.travel_time, rel=RTOL)
        assert rb.sampling_time == pytest.approx(rp.sampling_time, rel=RTOL)


def test_diverged_cascade_is_reported_not_crashed(table43):
    # max_extra_factor tiny: the first detour stops the robot ("diverged", K_m >= 1 in the thesis's terms)
    m = tiny(n_paths=1, sites=3)
    p = MissionParams(make_plan(m, 1, 0.7, "natural"), table43, m, max_extra_factor=1e-9)
    run = run_mission(p, 1)
    assert run.status == "diverged" and math.isinf(run.completion_time)
    rec = run.to_record()
    assert rec["ok"] is False and rec["status_code"] == 1 and rec["n_failed_robots"] == 1
    assert math.isnan(rec["mission_time_s"])  # a replicate that did not finish has no completion time


# ----------------------------------------------------------------------------
# Windows
# ----------------------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(team=st.integers(1, 6), window=st.floats(0.5, 5000.0))
def test_route_window_cuts_every_route_at_the_window(team, window):
    m = tiny(n_paths=2, sites=3)
    plan = make_plan(m, team, 0.7, "natural")
    for rp in plan.robots:
        legs = route_legs(rp, window)
        total = sum(leg.length for leg in legs)
        assert total == pytest.approx(min(window, rp.distance), rel=1e-9, abs=1e-9)
        full = rp.legs()
        assert all(a == b for a, b in zip(legs[:-1], full))  # whole legs kept unchanged, in order
        if rp.distance > window and legs:
            assert legs[-1].stop is None  # the cut leg's stop is not reached


# ----------------------------------------------------------------------------
# Bad input
# ----------------------------------------------------------------------------
def test_bad_parameters_are_named(table43):
    m = tiny()
    plan = make_plan(m, 2, 0.7, "natural")
    cases = [
        (dict(mode="physics"), "mode 'physics' is not allowed; allowed: 'thesis', 'map'"),
        (dict(route="all"), "route 'all' is not allowed"),
        (dict(window=-1.0), "window -1.0 must be None or a finite length > 0"),
        (dict(max_extra_factor=0), "max_extra_factor 0 must be a finite number > 0"),
        (dict(traversability="analytic"), "traversability must be a rovsim.sim.traversability.Traversability or None"),
    ]
    for kw, msg in cases:
        with pytest.raises(ExecutorError, match=msg.replace("(", r"\(").replace(")", r"\)")):
            MissionParams(plan, table43, m, **kw)
    with pytest.raises(ExecutorError, match="plan must be a rovsim.planning.plan.TeamPlan, not list"):
        MissionParams([], table43, m)
    with pytest.raises(ExecutorError, match="mode 'map' needs terrain.slope_mean = 0"):
        MissionParams(plan, table43, m.replace(**{"terrain.slope_mean": 0.1}), mode="map")
    p = MissionParams(plan, table43, m)
    with pytest.raises(ExecutorError, match="child -3 must be a numpy.random.SeedSequence"):
        run_mission(p, -3)
    with pytest.raises(ExecutorError, match="params must be a rovsim.sim.mission.executor.MissionParams"):
        run_mission({"plan": plan}, 0)
    assert issubclass(ExecutorError, RovsimError)


def test_every_class_is_recorded(table43):
    rec = mission_replicate(np.random.SeedSequence(0), MissionParams(make_plan(tiny(), 1, 0.7, "natural"), table43, tiny()))
    assert {f"count.{c}" for c in CLASSES} <= set(rec) and {f"delay_s.{c}" for c in CLASSES} <= set(rec)
