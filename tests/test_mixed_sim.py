"""Simulation of mixed teams (issue 25 item 5): per-robot designs in the executor, per-type samples in map fidelity.

Truths: a robot of a mixed team draws exactly what the same robot of a homogeneous team of ITS design draws
(same stream, same legs), so a mixed replicate is assembled from homogeneous ones; a mixed team whose types
share one design/sample is the homogeneous team bit for bit; closed-form compositions of constant samples;
re-planned stops never reach a robot that cannot core.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rovsim.io.loader import load_mission
from rovsim.model.robot import named_design
from rovsim.planning.mixed import plan_mixed
from rovsim.runtime.seeds import replicate_seed
from rovsim.sim.fidelity.failures import FidelityFailureParams, run_fidelity_failures
from rovsim.sim.fidelity.segments import SegmentSample
from rovsim.sim.mission.executor import ExecutorError, MissionParams, run_mission
from rovsim.sim.mission.failures import run_mission_failures
from rovsim.study.map_fidelity import compose_missions

MIXED = load_mission("mars_viking1_mixed")
CORER, SCOUT = MIXED.team_types
D1 = named_design("thesis-table-4.3")
D2 = dataclasses.replace(D1, h=1.15 * D1.h, L=1.1 * D1.L)  # another corer design: faster v = 2(2h + L)
TYPES = (CORER, CORER, SCOUT, CORER)


def _plan(types=TYPES, v=(0.5, 0.6, 0.9, 0.55)):
    return plan_mixed(MIXED, types, np.array(v[:len(types)], float), rng=1)


def test_each_robot_of_a_mixed_team_drives_as_in_a_homogeneous_team_of_its_own_design():
    plan = _plan()
    designs = (D1, D2, D1, D2)
    child = replicate_seed(7, 3)
    for route in ("whole", "legs"):
        mixed = run_mission(MissionParams(plan, D1, MIXED, route=route, designs=designs), child)
        for d in (D1, D2):
            homo = run_mission(MissionParams(plan, d, MIXED, route=route), child)
            for j, dj in enumerate(designs):
                if dj is d:
                    assert mixed.robots[j] == homo.robots[j]
        assert mixed.robots[2].n_legs == 0 and mixed.robots[2].finish_time == 0.0  # the scout has no stops
        assert mixed.completion_time == max(r.finish_time for r in mixed.robots)
    # a design with a larger v = 2(2h + L) finishes the same route faster on average (independent truth: Eq. 3.15)
    t = {d: np.mean([run_mission(MissionParams(plan, d, MIXED), replicate_seed(1, i)).robots[0].travel_time
                     for i in range(20)]) for d in (D1, D2)}
    assert t[D2] < t[D1]


def test_designs_all_one_design_is_the_homogeneous_team_and_the_manifest_is_unchanged():
    plan = _plan()
    child = replicate_seed(3, 0)
    a = run_mission(MissionParams(plan, D1, MIXED, route="legs"), child).to_record()
    b = run_mission(MissionParams(plan, D1, MIXED, route="legs", designs=(D1,) * 4), child).to_record()
    assert a == b
    assert "designs" not in MissionParams(plan, D1, MIXED).to_dict()
    assert "designs" in MissionParams(plan, D1, MIXED, designs=(D1,) * 4).to_dict()


def test_bad_designs_are_named():
    plan = _plan()
    with pytest.raises(ExecutorError, match="designs: 2 design"):
        MissionParams(plan, D1, MIXED, designs=(D1, D2))
    with pytest.raises(ExecutorError, match="tuple of rovsim.RobotDesign"):
        MissionParams(plan, D1, MIXED, designs=[D1] * 4)


def test_compose_mixed_closed_form_and_identical_types():
    plan = _plan()
    L0 = float(MIXED.tasks.site_spacing)
    s1 = SegmentSample.synthetic([1000.0] * 8, L0)
    s2 = SegmentSample.synthetic([500.0] * 8, L0)
    c = compose_missions(plan, {"corer": s1, "scout": s2}, 20, 4, n_boot=5, n_missions_boot=5)
    g = c.ground
    expect = g.weights.sum(axis=1) * 1000.0 + g.sampling  # corers at 1000 s per segment; the scout has no ground
    assert np.allclose(c.robot_times, expect[None, :])
    assert c.mean == pytest.approx(expect.max())
    # one sample for every type is the homogeneous composition, draw for draw
    s = SegmentSample.synthetic(list(np.linspace(900.0, 1100.0, 8)), L0)
    a = compose_missions(plan, s, 50, 9, n_boot=10, n_missions_boot=20)
    b = compose_missions(plan, {"corer": s, "scout": s}, 50, 9, n_boot=10, n_missions_boot=20)
    assert np.array_equal(a.times, b.times) and a.ci95_low == b.ci95_low and a.ci95_high == b.ci95_high
    # a blocked corer segment blocks the corer's mission; the scout (no ground) never does
    bad = SegmentSample.synthetic([1000.0] * 399 + [np.nan], L0)
    c = compose_missions(plan, {"corer": bad, "scout": SegmentSample.synthetic([5.0] * 400, L0)}, 200, 4, n_boot=0)
    h = compose_missions(plan, bad, 200, 4, n_boot=0)
    assert 0.0 < c.p_finished < 1.0 and np.array_equal(c.times, h.times, equal_nan=True)
    assert c.statuses == h.statuses
    # the scout drives no ground, so it needs no sample; a corer does
    assert np.allclose(compose_missions(plan, {"corer": s1}, 5, 0, n_boot=0).times, expect.max(), rtol=1e-12)
    with pytest.raises(Exception, match="no sample for robot type"):
        compose_missions(plan, {"scout": s1}, 5, 0)


def _failing_mission():
    fail = load_mission("mars_viking1_failures")
    rel = dataclasses.replace(fail.reliability, failure_rate_time=fail.reliability.failure_rate_time * 30.0)
    return MIXED.replace(reliability=rel)


def test_failures_replanned_stops_go_to_corers_only():
    m = _failing_mission()
    plan = plan_mixed(m, (CORER, SCOUT, CORER, CORER), np.array([0.5, 0.9, 0.5, 0.5]), rng=0)
    params = MissionParams(plan, D1, m, designs=(D1, D1, D1, D2))
    replans = 0
    for i in range(30):
        run = run_mission_failures(params, replicate_seed(5, i), replanning=True)
        replans += run.replans
        assert run.robots[1].samples == 0  # the scout never takes a sample, re-planned or not
    assert replans > 0  # the check above was exercised


def test_failures_in_map_fidelity_with_a_sample_per_type():
    m = _failing_mission()
    plan = plan_mixed(m, (CORER, SCOUT, CORER), np.array([0.5, 0.9, 0.5]), rng=0)
    L0 = float(m.tasks.site_spacing)
    s1 = SegmentSample.synthetic([1000.0] * 6, L0, crossings=[(3, 2)] * 6)
    params = MissionParams(plan, D1, m, mode="map", designs=(D1, D1, D2))
    a = run_fidelity_failures(FidelityFailureParams(params, {"corer": s1, "scout": s1}), replicate_seed(2, 0))
    b = run_fidelity_failures(FidelityFailureParams(MissionParams(plan, D1, m, mode="map"), s1), replicate_seed(2, 0))
    # robot 0 and the scout have design D1 in both; the same draws, so the same outcome
    assert a.robots[0] == b.robots[0] and a.robots[1] == b.robots[1]


def test_gantt_colours_robots_by_type():
    from matplotlib.colors import to_rgba

    from rovsim.report.run import TYPE_COLOURS, figure_gantt

    plan = _plan()
    run = run_mission(MissionParams(plan, D1, MIXED, route="legs", designs=(D1, D2, D1, D2)), replicate_seed(0, 0))
    fig = figure_gantt(run, plan=plan)
    ax = fig.axes[0]
    face = {c.get_gid(): tuple(c.get_facecolor()[0]) for c in ax.collections if c.get_gid()}
    assert face["bars-robot-0-drive"] == to_rgba(TYPE_COLOURS[0][0])  # corer: the first type's shades
    assert face["bars-robot-3-sample"] == to_rgba(TYPE_COLOURS[0][1])
    assert "bars-robot-2-drive" not in face  # the scout has no stops, so no bars
    labels = [t.get_text() for t in ax.get_yticklabels()]
    assert labels[2].startswith("robot 2 (scout)") and labels[0].startswith("robot 0 (corer)")
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "corer: driving" in legend and "scout: taking samples" in legend
    # a homogeneous plan keeps today's colours
    homo = figure_gantt(run_mission(MissionParams(plan, D1, MIXED, route="legs"), replicate_seed(0, 0)))
    f2 = {c.get_gid(): tuple(c.get_facecolor()[0]) for c in homo.axes[0].collections if c.get_gid()}
    assert f2["bars-robot-0-drive"] == to_rgba("tab:blue")


def test_scouted_composition_closed_form():
    from rovsim.sim.fidelity.scouting import compose_scouted

    plan = plan_mixed(MIXED, (CORER, SCOUT), np.array([0.5, 0.9]), rng=0)
    L0 = float(MIXED.tasks.site_spacing)
    F, Sn = 1000.0, 1500.0  # corer: full-knowledge and sensing time per segment [s]

    def smp(t):
        return SegmentSample.synthetic([t] * 6, L0)

    from rovsim.sim.fidelity.ground import plan_ground

    g = plan_ground(plan, L0)
    S = g.sampling[0]
    W = g.weights[0].sum()
    # no scout driving: every corer leg with its sensing radius
    c0 = compose_scouted(plan, {"corer": {"full": smp(F), "sensing": smp(Sn)}, "scout": {"full": smp(1.0),
                         "sensing": smp(1.0)}}, 10, 0, scout_types=(), n_paths=MIXED.tasks.n_paths, n_boot=0)
    assert c0.mean == pytest.approx(W * Sn + S)
    # a very fast scout (it takes every path: it is the only one) maps all ground within a second, so the corer
    # uses full knowledge everywhere except on its first piece of ground (started at t = 0, before any map) and
    # on cross-country legs (never scouted)
    c1 = compose_scouted(plan, {"corer": {"full": smp(F), "sensing": smp(Sn)}, "scout": {"full": smp(1e-3),
                         "sensing": smp(1e-3)}}, 10, 0, scout_types=("scout",), n_paths=MIXED.tasks.n_paths, n_boot=0)
    w_cross = sum(w for k, w in zip(g.keys, g.weights[0]) if k[0] == "cross")
    first_leg = plan.robots[0].legs()[0]
    w_first = first_leg.length / L0 if plan.robots[0].stops[0].site.key[1] == 0 else 1.0
    assert c1.mean == pytest.approx(W * F + S + (w_cross + w_first) * (Sn - F))
    assert c1.mean < c0.mean
    # a very slow scout is never ahead: no gain
    c2 = compose_scouted(plan, {"corer": {"full": smp(F), "sensing": smp(Sn)}, "scout": {"full": smp(1e9),
                         "sensing": smp(1e9)}}, 10, 0, scout_types=("scout",), n_paths=MIXED.tasks.n_paths, n_boot=0)
    assert c2.mean == pytest.approx(c0.mean)
