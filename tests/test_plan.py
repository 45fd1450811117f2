"""Tests of rovsim.planning.plan: sites, plans, the natural / makespan / explicit planners.

Expected values are hand calculations on the mission geometry (stated in the
comments), limiting cases and invariants; none is copied from the code.
Distances are sums of a few float64 terms, so rtol = 1e-12 (round-off only).
"""

from __future__ import annotations

import functools
import itertools
import json
import math
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _plan_helpers import MARS, R_OUT, RANDOM_TASKS, RTOL, V43, T, tiny
from rovsim.planning import plan as pl
from rovsim.cli import main
from rovsim.io.mission import MISSIONS_DIR, MissionError, load_mission, mission_from_dict

SEG = (T.sites_per_path - 1) * T.site_spacing  # first -> last site along a path [m]
HALF = math.pi / T.n_paths  # half the angle between neighbouring paths [rad]


def chord(radius):
    """Straight distance between the sites at ``radius`` on neighbouring paths [m]."""
    return 2.0 * radius * math.sin(HALF)


@functools.lru_cache(maxsize=None)
def mars_plan(planner, r):
    if planner == "natural":
        return pl.natural_plan(MARS, r, V43)
    return pl.makespan_plan(MARS, r, V43, rng=12345)


def check_invariants(plan, mission, r):
    """Plan-independent truths: team size, sample bookkeeping, stop contents."""
    assert plan.team == r
    assert [rb.robot for rb in plan.robots] == list(range(r))
    required = {(p, k): mission.tasks.samples_per_site
                for p in range(mission.tasks.n_paths) for k in range(mission.tasks.sites_per_path)}
    taken: dict = {}
    for rb in plan.robots:
        assert rb.start == (mission.tasks.start_x, mission.tasks.start_y)
        for s in rb.stops:
            assert isinstance(s.samples, int) and s.samples >= 1
            assert s.site.key in required  # no robot visits a site that does not need it
            taken[s.site.key] = taken.get(s.site.key, 0) + s.samples
    assert taken == required  # every required sample exactly once
    pl.validate_plan(plan)


# ----------------------------------------------------------------------------
# Sites and plan objects
# ----------------------------------------------------------------------------
def test_sites_follow_the_radial_geometry():
    sites = pl.sites_from_tasks(MARS)
    assert len(sites) == T.n_paths * T.sites_per_path == 240
    for s in sites:
        # Section 4.1: site k of path p is 400 m + k x 400 m out at heading p x 45 deg.
        r = T.first_site_distance + s.index * T.site_spacing
        ang = T.first_heading + s.path * 2 * math.pi / T.n_paths
        assert s.x == pytest.approx(r * math.cos(ang), abs=1e-9)  # abs: cos(90 deg) round-off
        assert s.y == pytest.approx(r * math.sin(ang), abs=1e-9)
        assert (s.samples, s.sample_time) == (2, 600.0)


def test_legs_waypoints_and_return_to_start():
    plan = pl.natural_plan(MARS, 8, V43)
    rb = plan.robots[3]
    legs = rb.legs()
    assert len(legs) == len(rb.stops) == 30
    assert (legs[0].x0, legs[0].y0) == rb.start
    assert all(l.stop is s for l, s in zip(legs, rb.stops))
    assert sum(l.length for l in legs) == pytest.approx(rb.distance, rel=RTOL)
    back = pl.natural_plan(MARS, 8, V43, return_to_start=True)
    # Returning adds the last site's distance from the start (12 km) to each robot.
    assert back.robots[3].distance == pytest.approx(2 * R_OUT, rel=RTOL)
    assert back.robots[3].legs()[-1].stop is None
    assert back.robots[3].waypoints()[-1].tolist() == list(back.start)


def test_format_stops_runs():
    plan = pl.natural_plan(MARS, 12, V43)
    assert pl.format_stops(plan.robots[0].stops) == ["0:0-19"]
    assert pl.format_stops(plan.robots[1].stops) == ["0:20-29", "1:29-20"]


# ----------------------------------------------------------------------------
# Hand-calculated tiny mission: 2 paths (180 deg apart) x 2 sites at 400 and
# 800 m, 2 samples of 600 s each, ESLV 1 m/s.
# ----------------------------------------------------------------------------
def test_tiny_mission_single_robot_by_hand():
    m = tiny()
    # Sites on a line through the start at +400, +800 (path 0) and -400, -800 (path 1).
    # r = 1 natural: out-and-back = 800 out + 400 back (sampling) + 800 through the
    # start to -400 + 400 out = 2400 m; crossover = 400 + 400 + 1600 (across the
    # outer ends) + 400 = 2800 m.  Sampling 8 x 600 s; ESLV 1 m/s.
    nat = pl.natural_plan(m, 1, 1.0)
    assert nat.variant == "out_and_back"
    assert nat.makespan(1.0) == pytest.approx(2400 + 4800, rel=RTOL)
    cross = pl.natural_plan(m, 1, 1.0, variant="crossover")
    assert cross.total_distance == pytest.approx(2800, rel=RTOL)
    # Brute force over all 24 visiting orders of an open route from 0.
    best = min(abs(o[0]) + sum(abs(b - a) for a, b in zip(o, o[1:])) for o in itertools.permutations((400, 800, -400, -800)))
    assert best == 2400
    ms = pl.makespan_plan(m, 1, 1.0, rng=0)
    assert ms.makespan(1.0) == pytest.approx(best + 4800, rel=RTOL)
    # Returning to the start: 1600 + 1600 m whatever the order.
    back = pl.makespan_plan(m, 1, 1.0, rng=0, return_to_start=True)
    assert back.makespan(1.0) == pytest.approx(3200 + 4800, rel=RTOL)


def test_tiny_mission_two_robots_by_hand():
    m = tiny()
    # r = 2 = n_paths: one path each, 800 m + 4 x 600 s = 3200 s.  Lower bound:
    # both far sites (800 m, opposite sides) must be reached; one robot reaching
    # both drives >= 2400 m, so each robot reaches one: >= 800 s + the larger
    # sampling share >= 2400 s.  So 3200 s is optimal and the makespan plan must hit it.
    nat = pl.natural_plan(m, 2, 1.0)
    assert nat.variant == "one_path_each"
    assert nat.makespan(1.0) == pytest.approx(3200, rel=RTOL)
    ms = pl.makespan_plan(m, 2, 1.0, rng=0)
    assert ms.makespan(1.0) == pytest.approx(3200, rel=RTOL)


# ----------------------------------------------------------------------------
# Natural plans on the Mars mission, by hand (R = 12 km, segment 11.6 km, 45 deg)
# ----------------------------------------------------------------------------
def test_natural_one_robot_crosses_over_every_path():
    plan = mars_plan("natural", 1)
    assert plan.variant == "crossover"
    # 400 m out, 8 path segments, 4 crossings at the outer end and 3 at the inner end.
    d = T.first_site_distance + 8 * SEG + 4 * chord(R_OUT) + 3 * chord(T.first_site_distance)
    assert plan.total_distance == pytest.approx(d, rel=RTOL)
    assert plan.makespan(V43) == pytest.approx(d / V43 + T.total_sampling_time, rel=RTOL)


def test_natural_small_teams_take_whole_paths():
    plan = mars_plan("natural", 4)
    assert plan.variant == "crossover"
    for rb in plan.robots:
        assert len({s.site.path for s in rb.stops}) == 2
        assert rb.distance == pytest.approx(T.first_site_distance + 2 * SEG + chord(R_OUT), rel=RTOL)
    # Out and back: drive out 12 km, sample back in (11.6 km), cross near the start, sample out.
    oab = pl.natural_plan(MARS, 4, V43, variant="out_and_back")
    assert oab.robots[0].distance == pytest.approx(R_OUT + SEG + chord(T.first_site_distance) + SEG, rel=RTOL)
    # r = 3: 3 + 3 + 2 paths.
    assert [len({s.site.path for s in rb.stops}) for rb in mars_plan("natural", 3).robots] == [3, 3, 2]


def test_natural_eight_robots_one_path_each():
    plan = mars_plan("natural", 8)
    assert plan.variant == "one_path_each"
    for p, rb in enumerate(plan.robots):
        assert [s.site.key for s in rb.stops] == [(p, k) for k in range(30)]
        assert rb.distance == pytest.approx(R_OUT, rel=RTOL)
    # 12 km / ESLV + 60 samples x 10 min.
    assert plan.makespan(V43) == pytest.approx(R_OUT / V43 + 60 * 600, rel=RTOL)


def test_natural_sixteen_robots_two_per_path():
    plan = mars_plan("natural", 16)
    # Split sites: the far robot drives 12 km and takes 15 sites x 2 samples.
    # Split samples: both drive 12 km and take 30 samples: the same makespan, so
    # the tie goes to the shorter total distance (16 x 9 km < 16 x 12 km).
    assert plan.variant == "split_sites"
    expect = R_OUT / V43 + 30 * 600
    assert plan.makespan(V43) == pytest.approx(expect, rel=RTOL)
    samples = pl.natural_plan(MARS, 16, V43, variant="split_samples")
    assert samples.makespan(V43) == pytest.approx(expect, rel=RTOL)
    assert all(len(rb.stops) == 30 and all(s.samples == 1 for s in rb.stops) for rb in samples.robots)
    check_invariants(samples, MARS, 16)
    for p in range(8):
        paths = [{s.site.path for s in rb.stops} for rb in plan.robots[2 * p : 2 * p + 2]]
        assert paths == [{p}, {p}]


def test_natural_twelve_robots_cross_at_the_outer_end():
    plan = mars_plan("natural", 12)
    assert plan.variant == "serpentine"
    assert all(rb.n_samples == 40 for rb in plan.robots)
    # Robot 1: out to site 20 (8.4 km), sample out to 12 km, cross (chord), sample in to site 20.
    d = (T.first_site_distance + 20 * T.site_spacing) + 9 * T.site_spacing + chord(R_OUT) + 9 * T.site_spacing
    assert plan.robots[1].distance == pytest.approx(d, rel=RTOL)


def test_natural_eleven_robots_split_a_site():
    plan = mars_plan("natural", 11)
    # 480 samples / 11 = 43.6: chunks of 44 and 43 samples, so some site's two
    # samples go to two robots.
    assert sorted({rb.n_samples for rb in plan.robots}) == [43, 44]
    assert any(s.samples == 1 for rb in plan.robots for s in rb.stops)


# ----------------------------------------------------------------------------
# Invariants for every team size, both planners
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("r", range(1, 31))
@pytest.mark.parametrize("planner", ["natural", "makespan"])
def test_mars_plans_are_valid_for_every_team(planner, r):
    check_invariants(mars_plan(planner, r), MARS, r)


@pytest.mark.parametrize("r", range(1, 25))
def test_makespan_planner_never_worse_than_natural_on_mars(r):
    nat, ms = mars_plan("natural", r), mars_plan("makespan", r)
    assert ms.makespan(V43) <= nat.makespan(V43) * (1 + RTOL)


def test_makespan_planner_improves_awkward_team_sizes():
    # The natural rule for r = 9..15 gives some robots long crossover chunks
    # (e.g. 24.8 km for r = 12 against 12 km for a radial share); the planner
    # must do clearly better there, by more than 10 %.
    for r in (9, 11, 12):
        assert mars_plan("makespan", r).makespan(V43) < 0.9 * mars_plan("natural", r).makespan(V43)


@pytest.mark.parametrize("r", [1, 5, 8, 12, 16, 24, 30])
def test_makespan_respects_lower_bounds(r):
    ms = mars_plan("makespan", r).makespan(V43)
    # (i) the robot that takes a sample at a path's last site drives >= 12 km and samples >= 600 s;
    # (ii) 480 x 600 s of sampling over r robots: someone samples >= the mean.
    assert ms >= R_OUT / V43 + 600 * (1 - RTOL)
    assert ms >= T.total_sampling_time / r * (1 - RTOL)


def test_makespan_planner_is_reproducible():
    a = pl.makespan_plan(MARS, 11, V43, rng=7).to_dict()
    b = pl.makespan_plan(MARS, 11, V43, rng=np.random.default_rng(7)).to_dict()
    assert a == b


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(ret=st.booleans(), seed=st.integers(0, 2**32 - 1), **RANDOM_TASKS)
def test_planner_invariants_on_random_missions(n_paths, sites, samples, spacing, first, t, r, eslv, ret, seed):
    m = tiny(n_paths, sites, samples, spacing, first, t)
    nat = pl.natural_plan(m, r, eslv, return_to_start=ret)
    ms = pl.makespan_plan(m, r, eslv, rng=seed, return_to_start=ret)
    for plan in (nat, ms):
        check_invariants(plan, m, r)
        assert plan.return_to_start is ret
    assert ms.makespan(eslv) <= nat.makespan(eslv) * (1 + RTOL)
    # Someone drives to the farthest site (and back if returning) and samples there.
    far = first + (sites - 1) * spacing
    assert ms.makespan(eslv) >= far * (2 if ret else 1) / eslv * (1 - 1e-9) + t


# ----------------------------------------------------------------------------
# Validation and bad input
# ----------------------------------------------------------------------------
def test_validate_plan_reports_every_problem():
    plan = pl.natural_plan(tiny(), 2, 1.0)
    r0 = plan.robots[0]
    bad = pl.TeamPlan(
        (pl.RobotPlan(0, (pl.Stop(r0.stops[0].site, 0),) + r0.stops[1:], r0.start),
         pl.RobotPlan(1, (pl.Stop(pl.Site(9, 9, 0.0, 0.0, 2, 600.0), 2),), r0.start)),
        plan.sites, plan.start,
    )
    with pytest.raises(pl.PlanError) as err:
        pl.validate_plan(bad)
    fields = [f for f, _ in err.value.problems]
    assert "robots[0].stops[0]" in fields and "robots[1].stops[0]" in fields and "samples" in fields


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"team": 0}, "team"),
        ({"team": 2.5}, "team"),
        ({"eslv": 0.0}, "eslv"),
        ({"eslv": float("nan")}, "eslv"),
        ({"eslv": [1.0, 2.0, 3.0]}, "eslv"),
        ({"eslv": "fast"}, "eslv"),
        ({"variant": "zigzag"}, "variant"),
        ({"variant": "split_samples"}, "variant"),
    ],
)
def test_bad_planner_arguments_name_the_field(kwargs, field):
    args = {"team": 2, "eslv": 1.0, **kwargs}
    team, eslv = args.pop("team"), args.pop("eslv")
    with pytest.raises(pl.PlanError) as err:
        pl.natural_plan(MARS, team, eslv, **args)
    assert err.value.problems[0][0] == field


def test_make_plan_dispatch_errors():
    with pytest.raises(pl.PlanError, match="planner"):
        pl.make_plan(MARS, 2, 1.0, "greedy")
    with pytest.raises(pl.PlanError, match="ESLV"):
        pl.make_plan(MARS, 2, None, "makespan")
    with pytest.raises(pl.PlanError, match="no explicit plan for team 2"):
        pl.make_plan(MARS, 2, planner="explicit")


# ----------------------------------------------------------------------------
# Explicit plans from the mission file
# ----------------------------------------------------------------------------
EXPLICIT = MISSIONS_DIR / "mars_viking1_explicit_plan.toml"


def test_explicit_plan_variant_is_the_canonical_mission():
    m = load_mission(EXPLICIT)
    assert [team for team, _name, _robots in m.plans] == [12, 16]
    same = m.replace(name=MARS.name, path=MARS.path, plans=())
    assert same == MARS  # the variant is a verbatim copy plus [[plans]]


def test_mission_plans_are_plain_data_and_replace_takes_them_back():
    # Mission.plans holds (team, name, robots) plain tuples (rovsim.io.plans); the planning
    # layer's ExplicitPlan is built from them and gives them back as .data.
    m = load_mission(EXPLICIT)
    for team, name, robots in m.plans:
        assert isinstance(team, int) and isinstance(name, str) and len(robots) == team
        assert all(isinstance(stop, tuple) and len(stop) == 3 for stops in robots for stop in stops)
    objs = pl.explicit_plans(m)
    assert [p.team for p in objs] == [12, 16] and tuple(p.data for p in objs) == m.plans
    only16 = MARS.replace(plans=(objs[1].data,))
    assert [p[0] for p in only16.plans] == [16]
    assert only16.changes[-1].field == "plans" and only16.changes[-1].new == (16,)
    assert pl.explicit_plan(only16, 16).robots == pl.explicit_plan(m, 16).robots
    # replace validates the plans against the tasks like the loader does
    team, name, robots = objs[1].data
    with pytest.raises(MissionError) as err:
        MARS.replace(plans=((team, name, robots[:-1]),))
    assert "has 15 robot(s) but team = 16" in dict(err.value.problems)["plans[0].robots"]
    with pytest.raises(MissionError) as err:
        MARS.replace(plans=(objs[1],))  # a plan object, not its plain data
    assert "plans[0]" in dict(err.value.problems)


def test_explicit_plans_load_and_match_hand_distances():
    m = load_mission(EXPLICIT)
    p12 = pl.explicit_plan(m, 12)
    check_invariants(p12, m, 12)
    assert p12.planner == "explicit"
    # Robots 0-7: sites 0-19 of one path, 8 km.  Robots 8-11: out to site 20
    # (8.4 km), sample out (3.6 km), cross at 12 km, sample in (3.6 km).
    for rb in p12.robots[:8]:
        assert rb.distance == pytest.approx(T.first_site_distance + 19 * T.site_spacing, rel=RTOL)
    for rb in p12.robots[8:]:
        assert rb.distance == pytest.approx(8400 + 3600 + chord(R_OUT) + 3600, rel=RTOL)
    p16 = pl.make_plan(m, 16, planner="explicit")
    check_invariants(p16, m, 16)
    assert all(s.samples == 1 for rb in p16.robots for s in rb.stops)


def _raw_with_plans(plans):
    raw = tomllib.loads((MISSIONS_DIR / "mars_viking1.toml").read_text())
    raw["plans"] = plans
    return raw


def test_explicit_plan_round_trip_through_the_file_syntax():
    # A makespan plan written with format_stops and read back by the loader gives
    # the same stops: the printed plan is a valid [[plans]] entry.
    plan = mars_plan("makespan", 11)
    raw = _raw_with_plans([{"team": 11, "robots": [pl.format_stops(rb.stops) for rb in plan.robots]}])
    again = pl.explicit_plan(mission_from_dict(raw, "<round-trip>"), 11)
    assert [[(s.site.key, s.samples) for s in rb.stops] for rb in again.robots] == \
           [[(s.site.key, s.samples) for s in rb.stops] for rb in plan.robots]


@pytest.mark.parametrize(
    "plans, field, words",
    [
        ([{"team": 1, "robots": [["0:0-29", "x"]]}], "plans[0].robots[0][1]", "expected"),
        ([{"team": 1, "robots": [["8:0"]]}], "plans[0].robots[0][0]", "path must be 0..7"),
        ([{"team": 1, "robots": [["0:0:3"]]}], "plans[0].robots[0][0]", "samples 1..2"),
        ([{"team": 1, "robots": [["0:0-29"]]}], "plans[0].robots", "exactly 2 sample(s)"),
        ([{"team": 2, "robots": [["0:0-29"]]}], "plans[0].robots", "has 1 robot(s) but team = 2"),
        ([{"team": 0, "robots": []}], "plans[0].team", "integer >= 1"),
        ([{"team": 1, "robots": [[]], "colour": "red"}], "plans[0].colour", "unknown key"),
        ("not a table", "plans", "array of tables"),
    ],
)
def test_explicit_plan_errors_name_the_field(plans, field, words):
    with pytest.raises(MissionError) as err:
        mission_from_dict(_raw_with_plans(plans), "<test>")
    msgs = dict(err.value.problems)
    assert field in msgs and words in msgs[field]


def test_explicit_plan_duplicate_team_is_an_error():
    all_paths = [[f"{p}:0-29" for p in range(8)]]
    with pytest.raises(MissionError) as err:
        mission_from_dict(_raw_with_plans([{"team": 1, "robots": all_paths}, {"team": 1, "robots": all_paths}]), "<t>")
    assert "plans[1].team" in dict(err.value.problems)


# ----------------------------------------------------------------------------
# Command line
# ----------------------------------------------------------------------------
def test_cli_plan_json(capsys):
    assert main(["plan", "mars_viking1", "--team", "8", "--eslv", "0.5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    fin = [r["finish_s"] for r in out["plan"]["robots"]]
    # One path each at 0.5 m/s: 12 km / 0.5 m/s + 60 x 600 s.
    assert max(fin) == pytest.approx(R_OUT / 0.5 + 36000, rel=RTOL)
    assert out["predictions"]["plan"]["time_s"] == pytest.approx(max(fin), rel=RTOL)


def test_cli_plan_table_and_errors(capsys):
    assert main(["plan", "mars_viking1", "--team", "3", "--planner", "makespan"]) == 0
    text = capsys.readouterr().out
    assert "(b) plan-aware prediction" in text and "ESLV 0.7335" in text
    # the design used is said, also when it is the default
    assert "from named design thesis-table-4.3 (the default: no --design given)" in text
    with pytest.raises(SystemExit) as e:
        main(["plan", "mars_viking1", "--team", "0"])
    assert e.value.code == 2 and "argument --team: 0 is not allowed: it must be >= 1" in capsys.readouterr().err
    assert main(["plan", "mars_viking1"]) == 2
    assert "--team: missing: give --team N, or --design RESULTS_DIR:TEAM" in capsys.readouterr().err


def test_cli_plan_defaults_to_the_planner_of_run_and_to_a_runs_design(capsys, tmp_path):
    import json

    import rovsim
    from rovsim.study.run import RunOptions

    assert RunOptions().planner == "makespan"
    assert main(["plan", "mars_viking1", "--team", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["plan"]["planner"] == RunOptions().planner
    # a run's team 16 design (here: Table 4.3 lengths x 0.9, as a run would have written it)
    d = rovsim.named_design("thesis-table-4.3")
    d = type(d)(**{k: v * (0.9 if k not in ("theta_up", "theta_dn") else 1.0) for k, v in d.to_dict().items()})
    (tmp_path / "run.json").write_text(json.dumps({"best_team_simulated": 16, "teams": [{"team": 16, "feasible": True,
                                                                                         "design": d.to_dict()}]}))
    assert main(["plan", "mars_viking1", "--design", f"{tmp_path}:16", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    m = rovsim.load_mission("mars_viking1")
    assert out["plan"]["team"] == 16 and out["design"] == d.to_dict()  # the team and the design of the reference
    assert out["eslv_m_s"] == rovsim.evaluate(d, m).eslv and f"team 16 of {tmp_path}" in out["eslv_source"]
