"""Missions with failures in map fidelity (rovsim.sim.fidelity, rovsim.study.fidelity_failures)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from _plan_helpers import nominal_velocity, plan_of_stops
from rovsim.analysis.reliability import completion_causes, wilson_interval
from rovsim.io.mission import MISSIONS_DIR, load_mission
from rovsim.runtime import seeds
from rovsim.runtime.parallel import ExecutorOptions
from rovsim.sim.fidelity.errors import MapFidelityError
from rovsim.sim.fidelity.failures import FidelityFailureParams, fidelity_failure_replicate
from rovsim.sim.fidelity.legs import FidelityLegs
from rovsim.sim.mission.executor import ExecutorError, MissionParams
from rovsim.sim.mission.failure_model import crossing_hazard
from rovsim.sim.mission.failures import CAUSES
from rovsim.study.fidelity_failures import run_team_fidelity_failures
from rovsim.study.map_fidelity import SegmentSample, compose_missions, plan_ground, sample_segments
from rovsim.study.simulate import plan_team

SERIAL = ExecutorOptions(executor="serial", progress=False)
FLAT = [("terrain.bump_L", "0 1/m^2"), ("terrain.ditch_L", "0 1/m^2"), ("terrain.slope_sigma", "1e-6 deg"),
        ("delays.k_slope", 0.0), ("tasks.n_paths", 2), ("tasks.sites_per_path", 3)]
SMALL = [("tasks.n_paths", 3), ("tasks.sites_per_path", 4)]
NO_RATES = [("reliability.failure_rate_time", "0 1/h"), ("reliability.failure_rate_distance", "0 1/km"),
            ("reliability.partial_failure_rate", "0 1/h"), ("reliability.immobilisation_p_max", 0.0)]


_v = nominal_velocity


def _team(plan, design, r=None):
    return SimpleNamespace(team=plan.team if r is None else r, design=SimpleNamespace(design=design), plan=plan,
                           traversability=None)


_plan = plan_of_stops


def _failures(overrides):
    return load_mission(MISSIONS_DIR / "mars_viking1_failures.toml", overrides=overrides)


def test_rates_zero_on_flat_ground_every_mission_takes_the_plan_makespan(mission_path, table43, tmp_path):
    m = load_mission(mission_path, overrides=FLAT)  # no [reliability]: every rate zero
    v = _v(table43, m)
    seg = sample_segments(table43, m, 2, 7, executor=SERIAL)  # real map-mode segments on empty ground
    assert seg.statuses == ("ok", "ok") and seg.crossing_counts.tolist() == [[0, 0], [0, 0]]
    plan, _ = plan_team(m, 3, v, "makespan", 0)
    f = run_team_fidelity_failures(m, _team(plan, table43), seg, replicates=4, seed=3, out=tmp_path, executor=SERIAL)
    assert [r.status for r in f.records] == ["ok"] * 4
    # D_j / v + S_j of the last robot: every leg's time is ℓ / v, whatever draws it took
    assert [r.completion_time for r in f.records] == pytest.approx([plan.makespan(v)] * 4, rel=1e-9)
    assert f.p_complete == 1.0 and f.causes.counts == {"robot_failures": 0, "blocked": 0, "unresolved": 0}
    assert f.reliability.failed_mean == 0.0 and f.reliability.replans_mean == 0.0
    assert (tmp_path / "sim_fidelity_failures" / "team_03").is_dir()
    assert f.to_dict()["completion"]["p_complete"] == 1.0


def test_rates_zero_follow_the_composition_law_replicate_by_replicate_and_in_the_mean(mission, table43):
    m = load_mission(MISSIONS_DIR / "mars_viking1.toml", overrides=SMALL)
    v = _v(table43, m)
    plan, _ = plan_team(m, 3, v, "makespan", 0)
    rng = np.random.default_rng(4)
    seg = SegmentSample.synthetic(rng.gamma(3.0, 100.0, 40), 400.0)
    n, seed = 300, 11
    f = run_team_fidelity_failures(m, _team(plan, table43), seg, replicates=n, seed=seed, executor=SERIAL)
    t = np.array([r.completion_time for r in f.records])
    # each replicate: max_j Σ_g W[j, g] t(draw g) + S_j with the replicate's own draws (robots share ground)
    ground = plan_ground(plan, 400.0)
    root = seeds.fidelity_failure_seed(seed, 3)
    for i in (0, 1, 17, n - 1):
        legs = FidelityLegs(plan, seg, seeds.child(root, i))
        idx = np.array([legs.draw(k) for k in ground.keys])
        hand = float(np.max(ground.weights @ seg.time_array[idx] + ground.sampling))
        assert t[i] == pytest.approx(hand, rel=1e-9)
    # the law: compose_missions' mean within 4 SE (of both samples)
    c = compose_missions(plan, seg, 20000, 5, n_boot=0)
    se = math.hypot(t.std(ddof=1) / math.sqrt(n), c.times.std(ddof=1) / math.sqrt(c.n))
    assert abs(t.mean() - c.mean) < 4 * se
    assert t.std(ddof=1) > 0  # the draws do vary between replicates


def test_an_all_blocked_sample_stops_every_robot_and_nothing_completes(mission, table43):
    plan = _plan(mission, [[(0, 0), (0, 1)], [(1, 0)]])
    row = {"status_code": 2, "time_s": math.nan, "distance_m": 0.0, "heading_rad": 0.0, "corridor_m": 100.0,
           "resolution_m": 0.05, "bc": 0, "dc": 0, "cert_kind": 0, "cert_members": 12, "cert_cells": 0,
           "cert_x_m": 1.0, "cert_y_m": 2.0, "cert_t_lo_m": 10.0, "cert_t_hi_m": 12.0, "cert_corridor_m": 100.0,
           "cert_uses_walls": 1, "unresolved_resolution_m": math.nan, "unresolved_corridor_m": math.nan}
    seg = SegmentSample.from_rows([row, row], 400.0)
    f = run_team_fidelity_failures(_failures(NO_RATES), _team(plan, table43), seg, replicates=20, seed=1,
                                   executor=SERIAL)
    assert {r.status for r in f.records} == {"blocked"}
    assert all(r.completion_time is None and r.n_failed_robots == 2 for r in f.records)
    assert all(r.details[f"cause.r{j}"] == CAUSES["stuck"] for r in f.records for j in (0, 1))
    # the record carries the deciding segment's certificate summary (no reference: it is the segment's)
    rec = f.records[0]
    assert rec.certificate is None
    assert rec.verdict_words == "blocked within W = 100 m (certificate: chain of 12 discs from wall to wall)"
    assert f.p_complete == 0.0 and f.causes.counts == {"robot_failures": 0, "blocked": 20, "unresolved": 0}
    assert f.causes.p("blocked") == 1.0 and f.causes.ci95("blocked") == pytest.approx(wilson_interval(20, 20))
    assert f.reliability.causes["stuck"] == 2.0
    # unresolved ground is reported as unresolved, never as blocked
    un = SegmentSample.synthetic([math.nan] * 3, 400.0, ["unresolved"] * 3)
    g = run_team_fidelity_failures(_failures(NO_RATES), _team(plan, table43), un, replicates=5, seed=1,
                                   executor=SERIAL)
    assert {r.status for r in g.records} == {"unresolved"} and g.causes.counts["unresolved"] == 5


def _one_robot(mission):
    """One robot: three segments out along path 0, then cross-country to the first site of path 1."""
    plan = _plan(mission, [[(0, 0), (0, 1), (0, 2), (1, 0)]])
    legs = plan.robots[0].legs()
    return plan, [leg.length for leg in legs]


def test_one_robot_with_time_and_distance_clocks_against_the_hand_calculation(table43):
    m = _failures(NO_RATES[2:] + [("reliability.failure_rate_distance", "0.2 1/km"),
                                  ("reliability.failure_rate_time", "0.05 1/h")])
    plan, ell = _one_robot(m)
    assert ell[:3] == pytest.approx([400.0] * 3) and 800 < ell[3] < 1200  # 3 path segments, a 2-draw cross leg
    t_seg = 500.0
    seg = SegmentSample.synthetic([t_seg] * 5, 400.0, distances=[400.0] * 5)
    n = 600
    f = run_team_fidelity_failures(m, _team(plan, table43), seg, replicates=n, seed=2, executor=SERIAL)
    lam_d, lam_h = 0.2e-3, 0.05 / 3600.0
    st = m.tasks.sample_time
    # stop k is reached after driven distance D_k and operating time T_k (each leg ℓ: distance ℓ, time ℓ t/ℓ₀)
    D = np.cumsum(ell)
    T = np.cumsum(np.array(ell) * t_seg / 400.0) + 2 * st * np.arange(4)
    p_hand = math.exp(-lam_d * D[-1] - lam_h * (T[-1] + 2 * st))
    k = sum(r.finished for r in f.records)
    lo, hi = wilson_interval(k, n, z=4.0)
    assert lo < p_hand < hi
    assert f.causes.counts["robot_failures"] == n - k and f.causes.p_complete == k / n
    # samples taken: sample q of stop k is taken iff both clocks outlast it
    e_samples = sum(math.exp(-lam_d * D[i] - lam_h * (T[i] + q * st)) for i in range(4) for q in (1, 2))
    s = np.array([r.details["samples_taken"] for r in f.records], float)
    assert abs(s.mean() - e_samples) < 4 * s.std(ddof=1) / math.sqrt(n)
    # a completed mission takes exactly the planned time
    done = [r.completion_time for r in f.records if r.finished]
    assert done == pytest.approx([T[-1] + 2 * st] * len(done), rel=1e-12)


def test_immobilisation_is_drawn_from_the_crossings_of_the_drawn_segments(table43):
    m = _failures(NO_RATES[:3] + [("reliability.immobilisation_p_max", 0.01)])
    plan, ell = _one_robot(m)
    hz = crossing_hazard(table43, m, None)
    bc, dc = 100, 100
    seg = SegmentSample.synthetic([500.0] * 4, 400.0, crossings=[(bc, dc)] * 4)
    # the route is one traverse: N bumps = 3 segments' + round(ℓ_cross / ℓ₀ × bc) (the same for ditches)
    nb = 3 * bc + round(ell[3] / 400.0 * bc)
    nd = 3 * dc + round(ell[3] / 400.0 * dc)
    p_hand = (1.0 - hz.bump) ** nb * (1.0 - hz.ditch) ** nd
    assert 0.2 < p_hand < 0.8
    n = 600
    f = run_team_fidelity_failures(m, _team(plan, table43), seg, replicates=n, seed=5, executor=SERIAL)
    k = sum(r.finished for r in f.records)
    lo, hi = wilson_interval(k, n, z=4.0)
    assert lo < p_hand < hi
    assert f.reliability.causes["immobilised"] == pytest.approx((n - k) / n)
    # without crossing counts immobilisation cannot be drawn: said so, not silently zero
    p = FidelityFailureParams(MissionParams(plan, table43, m, mode="map"), SegmentSample.synthetic([500.0], 400.0))
    with pytest.raises(ExecutorError, match="crossing counts"):
        fidelity_failure_replicate(seeds.child(np.random.SeedSequence(5), 0), p)


def test_ground_draws_are_shared_and_do_not_depend_on_who_asks_first(mission):
    plan = _plan(mission, [[(0, 0), (0, 2)], [(1, 0)]])
    seg = SegmentSample.synthetic(np.arange(1.0, 51.0), 400.0)
    child = seeds.child(np.random.SeedSequence(9), 0)
    a, b = FidelityLegs(plan, seg, child), FidelityLegs(plan, seg, child)
    keys = [("path", 0, 0), ("path", 0, 1), ("path", 0, 2), ("cross", (-1, -1), (1, 0), 0)]
    first = [a.draw(k) for k in keys]
    assert [b.draw(k) for k in keys[::-1]][::-1] == first
    # out and back along a path: the same ground, the same time
    leg_out, = [leg for leg in plan.robots[0].legs() if leg.stop.site.key == (0, 2)]
    from rovsim.planning.plan import Leg
    back = Leg(leg_out.x1, leg_out.y1, leg_out.x0, leg_out.y0, leg_out.length, None)
    assert a.traverse(back).time == a.traverse(leg_out).time
    assert a.traverse(leg_out).draws[0][0] == ("path", 0, 1) and a.traverse(back).draws[0][0] == ("path", 0, 2)
    with pytest.raises(MapFidelityError, match="neither a site of the plan nor its start"):
        a.point_key((123.0, 45.0))


def test_params_are_checked(mission, table43):
    plan = _plan(mission, [[(0, 0)]])
    seg = SegmentSample.synthetic([1.0], 400.0)
    with pytest.raises(MapFidelityError, match="mission.mode 'thesis' must be 'map'"):
        FidelityFailureParams(MissionParams(plan, table43, mission), seg)
    with pytest.raises(MapFidelityError, match="segments must be"):
        FidelityFailureParams(MissionParams(plan, table43, mission, mode="map"), [1.0])


def test_same_records_serially_and_on_a_two_worker_pool(table43):
    m = _failures([("tasks.n_paths", 3), ("tasks.sites_per_path", 4), ("reliability.failure_rate_distance", "0.3 1/km")])
    plan, _ = plan_team(m, 3, _v(table43, m), "makespan", 0)
    rng = np.random.default_rng(8)
    seg = SegmentSample.synthetic(rng.gamma(3.0, 100.0, 30), 400.0, ["ok"] * 29 + ["blocked"],
                                  crossings=rng.integers(0, 300, (30, 2)))
    a = run_team_fidelity_failures(m, _team(plan, table43), seg, replicates=8, seed=4, executor=SERIAL)
    b = run_team_fidelity_failures(m, _team(plan, table43), seg, replicates=8, seed=4,
                                   executor=ExecutorOptions(executor="process", workers=2, progress=False))
    assert [_row(r.to_row()) for r in a.records] == [_row(r.to_row()) for r in b.records]
    assert len({r.status for r in a.records}) > 1  # the check is not over identical outcomes
    # replicate i is a pure function of its stream, run alone
    p = FidelityFailureParams(MissionParams(plan, table43, m, mode="map"), seg)
    one = fidelity_failure_replicate(seeds.child(seeds.fidelity_failure_seed(4, 3), 5), p)
    assert _row(one) == _row(a.records[5].to_row())
    assert completion_causes(a.records).n == 8


def _row(row: dict) -> str:
    """A row as text, so that NaN compares equal to NaN."""
    return repr(sorted((k, float(v)) for k, v in row.items()))
