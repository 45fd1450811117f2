"""The leg-level map-fidelity model (rovsim.study.map_fidelity): segments, ground indexing, composition, P(complete)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from _plan_helpers import nominal_velocity, plan_of_stops
from rovsim.analysis.map_fidelity_stats import MapFidelityStatsError, p_complete_from_segments
from rovsim.analysis.reliability import wilson_interval
from rovsim.io.mission import load_mission
from rovsim.runtime.parallel import ExecutorOptions
from rovsim.study.map_fidelity import (MapFidelityError, SegmentSample, compose_missions, plan_ground, sample_segments,
                                       segment_seed)
from rovsim.study.simulate import plan_team

SERIAL = ExecutorOptions(executor="serial", progress=False)
FLAT = [("terrain.bump_L", "0 1/m^2"), ("terrain.ditch_L", "0 1/m^2"), ("terrain.slope_sigma", "1e-6 deg"),
        ("delays.k_slope", 0.0)]


@pytest.fixture(scope="module")
def flat_mission(mission_path):
    """The Mars mission on flat, empty ground: no rocks, no ditches, slopes of 1e-6 deg that cost nothing."""
    return load_mission(mission_path, overrides=FLAT)


_v = nominal_velocity


_plan = plan_of_stops


def test_flat_ground_every_segment_is_length_over_v_and_the_mission_is_the_plan_makespan(flat_mission, table43):
    v = _v(table43, flat_mission)
    seg = sample_segments(table43, flat_mission, 3, 7, executor=SERIAL)
    assert seg.statuses == ("ok",) * 3 and seg.length == 400.0
    assert seg.time_array == pytest.approx(400.0 / v, rel=1e-12)
    assert all(w.startswith("path found on a") for w in seg.verdict_words)
    plan, _ = plan_team(flat_mission, 12, v, "makespan", 0)
    c = compose_missions(plan, seg, 20, 3, n_boot=5, n_missions_boot=5)
    hand = max(sum(leg.length for leg in rp.legs()) / v + rp.sampling_time for rp in plan.robots)
    assert c.statuses == ("ok",) * 20 and c.p_finished == 1.0
    assert c.times == pytest.approx(hand, rel=1e-12) and c.mean == pytest.approx(hand, rel=1e-12)
    assert c.times == pytest.approx(plan.makespan(v), rel=1e-12)
    # every robot, not just the last: D_j / v + S_j
    assert c.robot_times[0] == pytest.approx(plan.finish_times(v), rel=1e-12)
    assert c.p_complete.p_complete == 1.0 and c.p_complete.p_complete_high == 1.0 and c.p_complete.p_complete_low < 1e-6


def test_ground_indexing_and_the_cross_country_rule(mission):
    plan = _plan(mission, [[(0, 0), (0, 1), (0, 2)], [(0, 0), (1, 0), (1, 1)], [(2, 5), (3, 5)]])
    g = plan_ground(plan, 400.0)
    x = 2 * 400.0 * math.sin(math.pi / 8)  # between the first sites of neighbouring paths (radius 400 m): 306 m
    assert g.keys[:3] == (("path", 0, 0), ("path", 0, 1), ("path", 0, 2))
    assert g.keys[3:5] == (("cross", (0, 0), (1, 0), 0), ("path", 1, 1))
    assert g.keys[5:11] == tuple(("path", 2, k) for k in range(6))  # start -> site 5: segments (2, 0) .. (2, 5)
    far = 2 * 2400.0 * math.sin(math.pi / 8)  # site 5 of path 2 -> site 5 of path 3: 1837 m, round(4.59) = 5 draws
    assert g.keys[11:] == tuple(("cross", (2, 5), (3, 5), j) for j in range(5)) and g.n_cross_legs == 2
    assert g.n_draws == 16 and g.n_path_segments == 10
    np.testing.assert_allclose(g.weights[0, :3], 1.0)
    assert g.weights[1, 0] == 1.0 and g.weights[1, 3] == pytest.approx(x / 400.0) and g.weights[1, 4] == 1.0
    np.testing.assert_allclose(g.weights[2, 11:], far / (5 * 400.0))
    assert g.weights[2, 11:].sum() * 400.0 == pytest.approx(far)
    np.testing.assert_allclose(g.sampling, [3 * 2 * 600.0, 3 * 2 * 600.0, 2 * 2 * 600.0])
    assert plan_ground(plan, 400.0, sampling_time=60.0).sampling.tolist() == [360.0, 360.0, 240.0]


def test_composition_against_a_hand_calculation_for_a_two_robot_plan(mission):
    plan = _plan(mission, [[(0, 0), (0, 1), (0, 2)], [(0, 0), (1, 0), (1, 1)]])
    x = 2 * 400.0 * math.sin(math.pi / 8)
    S = 3 * 2 * 600.0
    one = compose_missions(plan, SegmentSample.synthetic([500.0], 400.0), 3, 0, n_boot=0)
    assert one.times.tolist() == [max(3 * 500.0, 500.0 + x / 400.0 * 500.0 + 500.0) + S] * 3
    t = np.array([400.0, 450.0, 520.0, 610.0, 700.0])
    c = compose_missions(plan, SegmentSample.synthetic(t, 400.0), 50, 11, n_boot=0)
    d = t[c.draws]  # columns: (0,0), (0,1), (0,2), cross (0,0)-(1,0), (1,1)
    r0 = d[:, 0] + d[:, 1] + d[:, 2] + S
    r1 = d[:, 0] + x / 400.0 * d[:, 3] + d[:, 4] + S
    np.testing.assert_allclose(c.robot_times[:, 0], r0, rtol=1e-13)
    np.testing.assert_allclose(c.robot_times[:, 1], r1, rtol=1e-13)
    np.testing.assert_allclose(c.times, np.maximum(r0, r1), rtol=1e-13)
    assert c.mean == pytest.approx(np.maximum(r0, r1).mean(), rel=1e-13)
    assert math.isnan(c.ci95_low) and c.mc_ci95_low < c.mean < c.mc_ci95_high
    again = compose_missions(plan, SegmentSample.synthetic(t, 400.0), 50, 11, n_boot=0)
    np.testing.assert_array_equal(again.times, c.times)


def test_robots_on_the_same_ground_share_its_draw_and_its_blocking(mission):
    plan = _plan(mission, [[(0, 0), (0, 1)], [(0, 0), (0, 1)], [(1, 0)]])
    t = np.arange(100.0, 124.0)  # 24 distinct times: different draws would differ
    c = compose_missions(plan, SegmentSample.synthetic(t, 400.0), 200, 5, n_boot=0)
    assert plan_ground(plan, 400.0).n_draws == 3
    np.testing.assert_array_equal(c.robot_times[:, 0], c.robot_times[:, 1])
    assert np.any(c.draws[:, 0] != c.draws[:, 2])  # other ground (path 1) draws on its own
    times = t.copy()
    times[0] = np.nan  # segment 0 blocked
    c = compose_missions(plan, SegmentSample.synthetic(times, 400.0), 400, 5, n_boot=0)
    hit = (c.draws[:, :2] == 0).any(axis=1)  # missions whose path-0 ground drew the blocked segment
    assert hit.any() and (~hit).any()
    assert np.all(np.isnan(c.robot_times[hit, 0]) & np.isnan(c.robot_times[hit, 1]))
    assert np.all(np.isfinite(c.robot_times[~hit, :2]))
    no = hit | (c.draws[:, 2] == 0)
    assert np.array_equal(np.isnan(c.times), no) and all((s == "blocked") == b for s, b in zip(c.statuses, no))


def test_p_complete_formula_and_its_interval(mission):
    pc = p_complete_from_segments(3, 40, 7)
    lo, hi = wilson_interval(3, 40)
    assert pc.p_segment == 3 / 40 and (pc.p_segment_low, pc.p_segment_high) == (lo, hi)
    assert pc.p_complete == (1 - 3 / 40) ** 7
    assert (pc.p_complete_low, pc.p_complete_high) == ((1 - hi) ** 7, (1 - lo) ** 7)
    z = 1.959963984540054  # Wilson by hand
    mid = (3 / 40 + z * z / 80) / (1 + z * z / 40)
    half = z * math.sqrt(3 / 40 * 37 / 40 / 40 + z * z / (4 * 1600)) / (1 + z * z / 40)
    assert hi == pytest.approx(mid + half, rel=1e-12) and lo == pytest.approx(mid - half, rel=1e-12)
    zero = p_complete_from_segments(0, 24, 276)
    assert zero.p_complete == 1.0 and zero.p_complete_high == 1.0 and zero.p_segment_low == 0.0
    assert zero.p_complete_low == pytest.approx((1 - wilson_interval(0, 24)[1]) ** 276)
    with pytest.raises(MapFidelityStatsError):
        p_complete_from_segments(5, 4, 1)
    # the composition's empirical P(finished) matches (1 - p)^n for a plan of n = 3 draws
    plan = _plan(mission, [[(0, 0), (0, 1)], [(1, 0)]])
    t = np.array([100.0, np.nan, 120.0, 130.0])
    c = compose_missions(plan, SegmentSample.synthetic(t, 400.0), 20000, 1, n_boot=0)
    assert c.p_complete.n_needed == 3 and c.p_complete.p_complete == 0.75 ** 3
    se = math.sqrt(0.75 ** 3 * (1 - 0.75 ** 3) / 20000)
    assert abs(c.p_finished - 0.75 ** 3) < 4 * se


def test_unresolved_segments_are_not_called_blocked(mission):
    plan = _plan(mission, [[(0, 0)]])
    s = SegmentSample.synthetic([100.0, 1.0], 400.0, statuses=["ok", "unresolved"])
    c = compose_missions(plan, s, 200, 2, n_boot=0)
    assert set(c.statuses) == {"ok", "unresolved"} and s.counts == {"ok": 1, "blocked": 0, "unresolved": 1}
    assert math.isnan(s.times[1])


def test_same_segments_serially_and_on_a_two_worker_pool(mission, table43):
    root = segment_seed(5, 12)
    a = sample_segments(table43, mission, 3, root, length=40.0, executor=SERIAL)
    b = sample_segments(table43, mission, 3, root, length=40.0,
                        executor=ExecutorOptions(executor="process", workers=2, chunk_size=1, progress=False))
    np.testing.assert_array_equal(a.time_array, b.time_array)
    assert a.statuses == b.statuses and a.verdict_words == b.verdict_words and a.headings == b.headings
    assert a.rows == b.rows or all(str(x) == str(y) for x, y in zip(a.rows, b.rows))  # NaN columns compare by text
    alone = sample_segments(table43, mission, 1, root, length=40.0, executor=SERIAL)
    assert alone.times[0] == a.times[0] or (math.isnan(alone.times[0]) and math.isnan(a.times[0]))
