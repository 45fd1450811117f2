"""Scouts that lead corers, the scout-aware plan and the scouting objective (rovsim.sim.fidelity.scouting,
rovsim.study.scouting; docs/mixed-teams.md "Scouts").

Truths: closed forms of compositions of constant samples (a scout so fast that it maps every leg before a
corer starts any but its very first segment; a scout so slow it is never ahead); prediction (b) recomputed by
rovsim.planning.predict (the scouting objective at κ = 1, and at κ < 1 with no scout driving, where every
speed is κ × v); the planner's per-robot speeds; the search with κ = 1 against the (b) search.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rovsim.errors import RovsimError
from rovsim.io.loader import load_mission
from rovsim.planning.mixed import plan_mixed, team_robot_types
from rovsim.planning.predict import plan_estimate
from rovsim.sim.fidelity.errors import MapFidelityError
from rovsim.sim.fidelity.ground import plan_ground
from rovsim.sim.fidelity.scouting import compose_scouted
from rovsim.sim.fidelity.segments import SegmentSample
from rovsim.study.scouting import knowledge_factor, scout_aware_plan, scouting_time

MIXED = load_mission("mars_viking1_mixed")
CORER, SCOUT = MIXED.team_types
L0 = float(MIXED.tasks.site_spacing)
F, SN = 1000.0, 1500.0  # a corer's full-knowledge and sensing time per segment [s]


def _smp(t, n=6):
    return SegmentSample.synthetic([t] * n, L0)


def _samples(scout_t):
    return {"corer": {"full": _smp(F), "sensing": _smp(SN)}, "scout": {"full": _smp(scout_t), "sensing": _smp(scout_t)}}


def _plan(types=(CORER, CORER, CORER, SCOUT), v=(0.5, 0.55, 0.6, 0.9)):
    return plan_mixed(MIXED, types, np.array(v, float), rng=1)


def test_a_scout_leading_every_corer_maps_all_but_each_corers_first_segment():
    plan = _plan()
    g = plan_ground(plan, L0)
    corers = [j for j, rp in enumerate(plan.robots) if rp.stops]
    c = compose_scouted(plan, _samples(1e-3), 10, 0, scout_types=("scout",), n_paths=MIXED.tasks.n_paths,
                        n_boot=0, route="lead")
    expect = []
    for j in corers:
        first = plan.robots[j].stops[0].site.key  # leg 0 runs out along the first stop's path from the start
        w0 = g.weights[j][g.keys.index(("path", first[0], 0))]
        expect.append(g.weights[j].sum() * F + g.sampling[j] + w0 * (SN - F))
    # every corer drives on scouted ground everywhere except the segment it starts at t = 0, before any map;
    # the lead rule also drives (and maps) the corers' cross-country legs
    assert c.robot_times[0, corers] == pytest.approx(expect, rel=1e-12)
    assert c.mean == pytest.approx(max(expect), rel=1e-12)
    paths = compose_scouted(plan, _samples(1e-3), 10, 0, scout_types=("scout",), n_paths=MIXED.tasks.n_paths,
                            n_boot=0, route="paths")
    assert c.mean <= paths.mean + 1e-9  # "paths" never maps cross-country legs


def test_a_scout_too_slow_to_get_ahead_changes_nothing_and_an_idle_scout_neither():
    plan = _plan()
    args = dict(n_paths=MIXED.tasks.n_paths, n_boot=0)
    none = compose_scouted(plan, _samples(1.0), 10, 0, scout_types=(), **args)
    slow = compose_scouted(plan, _samples(1e9), 10, 0, scout_types=("scout",), route="lead", **args)
    g = plan_ground(plan, L0)
    assert none.mean == pytest.approx(max(g.weights[j].sum() * SN + g.sampling[j]
                                          for j, rp in enumerate(plan.robots) if rp.stops), rel=1e-12)
    assert slow.mean == pytest.approx(none.mean, rel=1e-12)
    assert float(np.mean(slow.scouted_share)) == 0.0


def test_lead_order_puts_the_named_corer_first():
    plan = _plan()
    corers = [j for j, rp in enumerate(plan.robots) if rp.stops]
    # a scout about as fast as the corers' driving leads exactly one corer before the mission ends
    args = dict(n_paths=MIXED.tasks.n_paths, n_boot=0, route="lead", scout_types=("scout",))
    for j in corers:
        c = compose_scouted(plan, _samples(0.5 * F), 5, 0, lead=(j,), **args)
        none = compose_scouted(plan, _samples(0.5 * F), 5, 0, lead=(j,), **{**args, "scout_types": ()})
        # the led corer gains; it is the one whose time falls most
        gain = none.robot_times[0, corers] - c.robot_times[0, corers]
        assert gain[corers.index(j)] > 0 and gain[corers.index(j)] == gain.max()


def test_bad_route_is_named():
    with pytest.raises(MapFidelityError, match="route: 'zigzag'; allowed: 'paths', 'lead'"):
        compose_scouted(_plan(), _samples(1.0), 2, 0, route="zigzag")


def test_scouting_time_reduces_to_prediction_b():
    rt = (CORER, CORER, CORER, SCOUT)
    v = {"corer": 0.6, "scout": 0.9}
    plan, led = scout_aware_plan(MIXED, rt, [0.6, 0.6, 0.6, 0.9], 1.0, rng=1)
    assert led == (0,)
    b = plan_estimate(plan, plan.planned_eslv).time
    # kappa = 1: knowledge is worth nothing, so the scouts' maps change nothing: (b) of the plan
    assert scouting_time(MIXED, plan, v, 1.0, led=led) == pytest.approx(b, rel=1e-12)
    # no scout driving (a homogeneous plan): (b) at kappa x every speed
    homog = dataclasses.replace(plan_mixed(MIXED, rt[:3], np.full(3, 0.6), rng=1), robot_types=())
    k = 0.7
    slow = plan_estimate(homog, np.full(3, 0.6 * k)).time
    assert scouting_time(MIXED, homog, {"": 0.6}, k) == pytest.approx(slow, rel=1e-12)


def test_scout_aware_plan_counts_on_the_led_corer():
    rt = team_robot_types(MIXED, (3, 1))
    k = 0.6
    plan, led = scout_aware_plan(MIXED, rt, [0.6, 0.6, 0.6, 0.9], k, rng=1)
    assert led == (0,)
    assert plan.planned_eslv == pytest.approx((0.6, 0.6 * k, 0.6 * k, 0.9), rel=1e-15)
    assert len(plan.robots[3].stops) == 0  # the scout never gets a coring task
    # the planner gives the faster, led corer more of the mission
    d = [sum(leg.length for leg in rp.legs()) + 0.0 for rp in plan.robots[:3]]
    n = [len(rp.stops) for rp in plan.robots[:3]]
    assert n[0] >= max(n[1:]) and d[0] > 0
    # no scout: nobody is led and every corer plans at kappa x its speed
    plan0, led0 = scout_aware_plan(MIXED, rt[:3], [0.6, 0.6, 0.6], k, rng=1)
    assert led0 == () and plan0.planned_eslv == pytest.approx((0.6 * k,) * 3, rel=1e-15)


@pytest.mark.parametrize("bad", [0.0, 1.5, -1, "x", float("nan")])
def test_bad_knowledge_factor_is_named(bad):
    with pytest.raises(RovsimError, match="knowledge_factor: .*allowed: a number in \\(0, 1\\]"):
        scouting_time(MIXED, _plan(), {"corer": 0.6, "scout": 0.9}, bad)


def test_knowledge_factor_of_samples():
    assert knowledge_factor({"full": _smp(F), "sensing": _smp(SN)}) == pytest.approx(F / SN, rel=1e-15)
    assert knowledge_factor({"full": _smp(SN), "sensing": _smp(F)}) == 1.0  # capped: sensing cannot help
    assert math.isnan(knowledge_factor({"full": _smp(F), "sensing": SegmentSample.synthetic([math.nan] * 3, L0)}))


def test_the_scouting_objective_at_kappa_one_is_the_b_objective():
    from rovsim.planning.mixed import plan_time
    from rovsim.study.scouting import scouting_objective

    m = load_mission("mars_viking1").replace(team_types=(CORER, SCOUT))
    obj = scouting_objective(m, 1.0, rng=0, restarts=2)
    rng = np.random.default_rng(3)
    for counts in ((3, 0), (3, 1), (2, 2), (5, 1)):
        rt = team_robot_types(m, counts)
        v = {"corer": rng.uniform(0.3, 1.0), "scout": rng.uniform(0.3, 1.0)}
        eslv = [v[t.name] for t in rt]
        assert obj(rt, eslv) == pytest.approx(plan_time(m, rt, eslv, rng=0, restarts=2), rel=1e-9)
    assert obj(team_robot_types(m, (0, 2)), [0.9, 0.9]) == math.inf  # no robot can core


def test_the_scouted_reading_with_the_lead_route_and_the_scout_aware_plan():
    from rovsim.study.scouting import scouted_reading

    plan = _plan()
    smp = _samples(1e-3)
    r = scouted_reading(MIXED, plan, {"corer": None, "scout": None}, samples=smp, missions=20)
    assert r["route"] == "lead" and r["p_finished"] == 1.0
    lead = compose_scouted(plan, smp, 20, 0, scout_types=("scout",), n_paths=MIXED.tasks.n_paths, n_boot=0,
                           route="lead")
    assert r["mean_s"] == pytest.approx(lead.mean, rel=1e-12)  # constant samples: the stream does not matter
    a = r["scout_aware"]
    assert a["knowledge_factor"] == pytest.approx(F / SN, rel=1e-15) and a["led"] == [0]
    # the scout-aware plan with its scout idle is (b) at kappa x the speeds it planned for the others and the
    # sensing draw for the led corer too; with the scout leading it, never slower
    assert a["mean_s"] <= a["scouts_idle"]["mean_s"] + 1e-6
    assert a["stops"][3] == 0  # the scout never gets a coring task
