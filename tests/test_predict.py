"""Tests of rovsim.planning.predict: (a) the thesis's CESLV estimate, (b) the plan-aware estimate.

Truths: hand calculations on small geometry, the Mars geometry in closed form
(path length 400 m + 29 x 400 m = 12 km), and the invariant (b) >= (a) for a
team with one ESLV (the max of the robots' finish times is never below their
mean, which is (a) with the plan's distance).  rtol = 1e-12: round-off only.
"""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _plan_helpers import MARS, R_OUT, RANDOM_TASKS, RTOL, V43, T, tiny
from rovsim.planning import plan as pl
from rovsim.planning import predict as pr


def test_tiny_mission_predictions_by_hand():
    # 2 paths x 2 sites (400, 800 m, opposite sides), 2 x 600 s per site, ESLV 1 m/s.
    m = tiny()
    one = pl.natural_plan(m, 1, 1.0)  # out-and-back, 2400 m (see test_plan)
    p = pr.predict(one, 1.0)
    assert p.plan.time == pytest.approx(2400 + 4800, rel=RTOL)  # (b)
    assert p.ceslv_plan.time == pytest.approx(2400 / 1.0 + 4800 / 1, rel=RTOL)  # (a), plan distance
    assert p.ceslv_paths.time == pytest.approx(1600 / 1.0 + 4800 / 1, rel=RTOL)  # (a), 2 paths x 800 m
    two = pl.natural_plan(m, 2, 1.0)  # one path each, 800 m and 2400 s each
    p = pr.predict(two, 1.0)
    assert p.plan.time == pytest.approx(800 + 2400, rel=RTOL)
    # CESLV = 2 m/s; 1600 m / 2 m/s + 4800 s / 2 = 3200 s, equal to (b): a balanced plan.
    assert p.ceslv_plan.time == pytest.approx(3200, rel=RTOL)
    assert p.ceslv_paths.time == pytest.approx(3200, rel=RTOL)
    assert p.ceslv_plan.ceslv == pytest.approx(2.0, rel=RTOL)


@pytest.mark.parametrize("r", [1, 8, 11, 12, 16, 30])
def test_plan_free_ceslv_estimate_on_mars(r):
    # 8 paths x 12 km / (r ESLV) + 480 samples x 600 s / r.
    est = pr.ceslv_estimate(MARS, V43, team=r, distance="paths")
    assert est.distance == pytest.approx(8 * R_OUT, rel=RTOL)
    assert est.time == pytest.approx(8 * R_OUT / (r * V43) + 480 * 600 / r, rel=RTOL)
    assert est.ceslv == pytest.approx(r * V43, rel=RTOL)


def test_eight_robots_balanced_plan_all_predictions_agree():
    plan = pl.natural_plan(MARS, 8, V43)
    p = pr.predict(plan, V43)
    expect = R_OUT / V43 + 60 * 600  # every robot: 12 km and 60 samples
    for t in (p.plan.time, p.ceslv_plan.time, p.ceslv_paths.time):
        assert t == pytest.approx(expect, rel=RTOL)


def test_ceslv_given_directly_and_per_robot_eslv():
    plan = pl.natural_plan(MARS, 2, V43)
    a = pr.ceslv_estimate(plan, ceslv=1.5)
    b = pr.ceslv_estimate(plan, [0.5, 1.0])  # Eq. (3.18): CESLV = 0.5 + 1.0
    assert a.time == pytest.approx(b.time, rel=RTOL)
    assert a.time == pytest.approx(plan.total_distance / 1.5 + T.total_sampling_time / 2, rel=RTOL)
    est = pr.plan_estimate(plan, [0.5, 1.0])
    d0, d1 = plan.robots[0].distance, plan.robots[1].distance
    s0, s1 = plan.robots[0].sampling_time, plan.robots[1].sampling_time
    assert est.time == pytest.approx(max(d0 / 0.5 + s0, d1 / 1.0 + s1), rel=RTOL)
    assert est.critical_robot == 0


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(planner=st.sampled_from(["natural", "makespan"]), **RANDOM_TASKS)
def test_plan_estimate_never_below_the_ceslv_estimate(n_paths, sites, samples, spacing, first, t, r, eslv, planner):
    m = tiny(n_paths, sites, samples, spacing, first, t)
    plan = pl.make_plan(m, r, eslv, planner, rng=0)
    p = pr.predict(plan, eslv)
    # Mean of the finish times = (a) with the plan's distance; the max is >= the mean.
    mean = sum(p.plan.finish_times) / r
    assert p.ceslv_plan.time == pytest.approx(mean, rel=1e-9)  # 1e-9: sums of up to 30 terms
    assert p.plan.time >= p.ceslv_plan.time * (1 - 1e-9)
    # Someone drives to the farthest site; the sum of path lengths (plan-free) has
    # no such ordering with the plan distance: chords between paths can be shorter.
    assert p.ceslv_plan.distance >= p.ceslv_paths.distance / n_paths * (1 - 1e-9)


def test_to_dict_is_strict_json():
    plan = pl.makespan_plan(MARS, 12, V43, rng=0)
    d = pr.predict(plan, V43).to_dict()
    text = json.dumps(d, allow_nan=False)
    assert json.loads(text)["plan"]["team"] == 12
    assert math.isfinite(d["ceslv_paths"]["time_s"])


@pytest.mark.parametrize(
    "call, field",
    [
        (lambda p: pr.ceslv_estimate(p), "eslv"),
        (lambda p: pr.ceslv_estimate(p, 1.0, ceslv=2.0), "eslv"),
        (lambda p: pr.ceslv_estimate(p, 1.0, distance="manhattan"), "distance"),
        (lambda p: pr.ceslv_estimate(p, 1.0, team=3), "team"),
        (lambda p: pr.ceslv_estimate(MARS, 1.0, team=3), "distance"),
        (lambda p: pr.ceslv_estimate(MARS, 1.0, distance="paths"), "team"),
        (lambda p: pr.ceslv_estimate(p, ceslv=-1.0), "eslv"),
        (lambda p: pr.plan_estimate(p, [1.0]), "eslv"),
        (lambda p: pr.plan_estimate("plan", 1.0), "plan"),
    ],
)
def test_bad_input_names_the_field(call, field):
    plan = pl.natural_plan(MARS, 2, V43)
    with pytest.raises(pl.PlanError) as err:
        call(plan)
    assert err.value.problems[0][0] == field
