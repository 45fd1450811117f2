"""Failures, immobilisation and re-planning (rovsim/sim/mission/failure_model.py, rovsim/sim/mission/failures.py, rovsim/planning/replan.py).

Truths used here:

* obstacle-free ground (no bumps or ditches, slope sigma 1e-6 rad, k = 0):
  a robot's operating time to finish its route is T = D / v + S exactly and
  its driven distance is D, so with a constant failure rate λ per hour and
  nothing else P(complete) = exp(−λ T), with a rate per metre exp(−λ_d D), and
  with a Weibull clock exp(−(λ T)^k) (closed forms, not our code);
* independent robots without re-planning: P(every sample taken) is the
  product of the robots' survival probabilities;
* invariants: re-planning appends to the survivors' routes, so it never
  takes fewer samples than the baseline on the same streams; samples taken
  plus samples listed missing = samples required; rates zero = the executor.

Statistical checks use seeded replicates and 4 standard errors of a binomial
proportion, sqrt(p (1 − p) / n) (a false alarm about 6e-5 per check).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from rovsim.io.mission import MissionError, load_mission, MISSIONS_DIR
from rovsim.planning.plan import Site, Stop, make_plan
from rovsim.planning.replan import Survivor, replan_orphans
from rovsim.sim.mission.executor import MissionParams, mission_replicate, run_mission
from rovsim.sim.mission.failures import failure_record_columns, failure_replicate, run_mission_failures
from rovsim.sim.mission.failure_model import mean_crossing_probability

from _plan_helpers import MARS, tiny

RTOL = 1e-12  # float64 round-off: the same leg times summed in another order (O(10) additions)


def flat(mission):
    """Nothing to meet: L = 0, slope sigma 1e-6 rad (no slope near any limit), k = 0."""
    return mission.replace(**{"terrain.bump_L": 0.0, "terrain.ditch_L": 0.0, "terrain.slope_sigma": 1e-6,
                              "delays.k_slope": 0.0})


def with_rel(mission, **rel):
    return mission.replace(**{f"reliability.{k}": v for k, v in rel.items()})


def seeds(n, root=12):
    return [np.random.SeedSequence(root, spawn_key=(i,)) for i in range(n)]


def within_4se(hits, n, p):
    se = math.sqrt(p * (1.0 - p) / n)
    assert abs(hits / n - p) <= 4.0 * se, (hits / n, p, se)


def nominal_v(design):
    return 2.0 * (2.0 * design.h + design.L)  # Table E.1 with the velocity factor 2 1/s, by hand


# ----------------------------------------------------------------------------
# Loader
# ----------------------------------------------------------------------------
def test_bad_reliability_inputs_are_reported_together():
    bad = [("reliability.failure_rate_time", "-1e-3 1/h"), ("reliability.failure_rate_distance", "-0.1 1/km"),
           ("reliability.immobilisation_p_max", 1.5), ("reliability.weibull_shape", 0.0),
           ("reliability.partial_failure_rate", "-2 1/h"), ("reliability.lifetime", "lognormal")]
    with pytest.raises(MissionError) as exc:
        load_mission(MISSIONS_DIR / "mars_viking1.toml", overrides=bad)
    text = str(exc.value)
    assert "6 problem(s)" in text
    for field, value in bad:
        assert field in text and str(value) in text
    assert ">= 0" in text and "<= 1" in text and "> 0" in text and "'exponential', 'weibull'" in text


def test_rate_without_a_unit_is_refused():
    with pytest.raises(MissionError, match=r"reliability.failure_rate_time: 0.001 has no unit"):
        load_mission(MISSIONS_DIR / "mars_viking1.toml", overrides=[("reliability.failure_rate_time", 1e-3)])


def test_units_convert_to_si_and_default_is_inactive():
    assert not MARS.reliability.active
    assert "reliability" not in MARS.to_dict()  # default missions keep their content (and result-store hash)
    m = load_mission(MISSIONS_DIR / "mars_viking1.toml", overrides=[("reliability.failure_rate_time", "1 1/h"),
                                                                    ("reliability.failure_rate_distance", "2 1/km"),
                                                                    ("reliability.deadline", "2 h")])
    assert m.reliability.failure_rate_time == pytest.approx(1 / 3600.0, rel=1e-15)
    assert m.reliability.failure_rate_distance == pytest.approx(2e-3, rel=1e-15)
    assert m.reliability.deadline == 7200.0
    assert m.reliability.active and "reliability" in m.to_dict()


# ----------------------------------------------------------------------------
# Rates zero: the executor's numbers
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("route", ["whole", "legs"])
def test_rates_zero_reproduce_the_executor(table43, route):
    m = tiny(n_paths=3, sites=3)
    plan = make_plan(m, 4, 0.7, "makespan", rng=0)
    p = MissionParams(plan, table43, m, route=route)
    for child in seeds(4):
        a = run_mission(p, child)
        b = run_mission_failures(p, child)
        assert b.complete and b.samples_taken == b.samples_required == 3 * 3 * 2 and not b.missing
        assert b.completion_time == pytest.approx(a.completion_time, rel=RTOL)
        for rb, out in zip(a.robots, b.robots):
            assert out.cause == "none"
            assert out.stop_time == pytest.approx(rb.finish_time, rel=RTOL, abs=0.0)
            assert out.driven_distance == pytest.approx(rb.driven_distance, rel=RTOL)


def test_rates_zero_map_mode_reproduces_the_executor(table43):
    m = flat(tiny(n_paths=2, sites=2, spacing=3.0, first=3.0))
    plan = make_plan(m, 2, 0.7, "natural")
    p = MissionParams(plan, table43, m, mode="map")
    a, b = run_mission(p, 5), run_mission_failures(p, 5)
    assert b.complete and b.completion_time == pytest.approx(a.completion_time, rel=RTOL)


def test_failure_stream_does_not_perturb_the_terrain(table43):
    """Low rates: replicates where no robot fails give exactly the executor's completion time."""
    m = tiny(n_paths=3, sites=3)
    plan = make_plan(m, 3, 0.7, "makespan", rng=0)
    quiet = MissionParams(plan, table43, m)
    noisy = MissionParams(plan, table43, with_rel(m, failure_rate_time=1e-6, immobilisation_p_max=1e-7))
    checked = 0
    for child in seeds(10):
        b = run_mission_failures(noisy, child)
        if all(r.cause == "none" and math.isnan(r.partial_time) for r in b.robots):
            assert b.completion_time == pytest.approx(run_mission(quiet, child).completion_time, rel=RTOL)
            checked += 1
    assert checked >= 5  # P(a failure) per replicate is about 1e-6/s x 3 x ~3 h ~ 3 %


def test_default_run_uses_the_executor_record(table43):
    from rovsim.analysis.record import ReplicateRecord
    from rovsim.study.run import simulate_plan
    from rovsim.runtime.parallel import ExecutorOptions, replicate_seed

    m = tiny(n_paths=2, sites=2)
    plan = make_plan(m, 2, 0.7, "makespan", rng=0)
    times, recs = simulate_plan(m, table43, plan, replicates=3, seed=7, executor=ExecutorOptions(executor="serial"),
                                progress=False)
    p = MissionParams(plan, table43, m)
    for i, rec in enumerate(recs):
        assert rec == ReplicateRecord.from_row(mission_replicate(replicate_seed(np.random.SeedSequence(7), i), p))


# ----------------------------------------------------------------------------
# Closed forms
# ----------------------------------------------------------------------------
def test_one_robot_constant_rate_survival_is_exp_minus_lambda_T(table43):
    m = flat(tiny(n_paths=2, sites=3, spacing=200.0, first=200.0, t=300.0))
    plan = make_plan(m, 1, 0.7, "natural")
    T = plan.distances[0] / nominal_v(table43) + plan.sampling_times[0]  # deterministic obstacle-free mission time [s]
    lam = 0.7 / T  # λT = 0.7: P = exp(-0.7) = 0.4966
    p = MissionParams(plan, table43, with_rel(m, failure_rate_time=lam))
    n = 1500
    hits = sum(run_mission_failures(p, c).complete for c in seeds(n))
    within_4se(hits, n, math.exp(-0.7))


def test_one_robot_distance_rate_and_weibull(table43):
    m = flat(tiny(n_paths=2, sites=2, spacing=200.0, first=200.0, t=300.0))
    plan = make_plan(m, 1, 0.7, "natural")
    D = plan.distances[0]
    T = D / nominal_v(table43) + plan.sampling_times[0]
    n = 1000
    p = MissionParams(plan, table43, with_rel(m, failure_rate_distance=0.5 / D))
    within_4se(sum(run_mission_failures(p, c).complete for c in seeds(n, 3)), n, math.exp(-0.5))
    p = MissionParams(plan, table43, with_rel(m, failure_rate_time=0.8 / T, lifetime="weibull", weibull_shape=2.0))
    within_4se(sum(run_mission_failures(p, c).complete for c in seeds(n, 4)), n, math.exp(-0.8 ** 2))


def test_independent_robots_without_replanning_survive_as_a_product(table43):
    m = flat(tiny(n_paths=4, sites=3, spacing=200.0, first=200.0, t=300.0))
    plan = make_plan(m, 3, 0.7, "natural")  # whole paths per robot: two paths, one, one
    T = plan.distances / nominal_v(table43) + plan.sampling_times
    assert np.ptp(T) > 0.05 * T.max()  # routes of different lengths: the product is not a power of one number
    lam = 0.9 / T.sum()
    expected = float(np.prod(np.exp(-lam * T)))  # = exp(-0.9) = 0.4066
    p = MissionParams(plan, table43, with_rel(m, failure_rate_time=lam, replanning=False))
    n = 1500
    hits = sum(run_mission_failures(p, c).complete for c in seeds(n, 5))
    within_4se(hits, n, expected)


def test_mean_crossing_probability_closed_form_against_quadrature():
    for y_star, s, c, n in ((0.2, 12.05, 0.35, 4.0), (0.05, 12.05, 0.1, 1.5), (1.0, 3.0, 0.5, 10.0)):
        dens = lambda y: (c + y) * s * math.exp(-s * y)  # Eq. (2.5) encounter density, up to the factor L
        num = integrate.quad(lambda y: 0.3 * (y / y_star) ** n * dens(y), 0.0, y_star, epsabs=0, epsrel=1e-12)[0]
        den = integrate.quad(dens, 0.0, y_star, epsabs=0, epsrel=1e-12)[0]
        assert mean_crossing_probability(y_star, s, c, 0.3, n) == pytest.approx(num / den, rel=1e-9)


def test_immobilisation_alone_matches_binomial_thinning(table43):
    """Only immobilisation, flat ground except bumps: P(no immobilisation) = E[(1 - p̄)^N] = exp(-λ_b p̄ D)
    for a Poisson number N of crossings with mean λ_b D (probability generating function)."""
    from rovsim.sim.mission.failure_model import crossing_hazard
    from rovsim.sim.traverse import analytic_reference

    m = tiny(n_paths=1, sites=1, spacing=30.0, first=30.0, t=0.0).replace(
        **{"terrain.ditch_L": 0.0, "terrain.slope_sigma": 1e-6, "delays.k_slope": 0.0})
    m = with_rel(m, immobilisation_p_max=0.05, immobilisation_exponent=2.0)
    plan = make_plan(m, 1, 0.7, "natural")
    pbar = crossing_hazard(table43, m).bump
    ref = analytic_reference(table43, m)
    D = plan.distances[0]
    # crossings per metre of straight line, detours included: K_m is the extra distance per metre (Eq. 3.17,
    # T̂ v of the avoided classes), so the cascade drives D / (1 - K_m) (App. D); the driven distance varies a
    # little, so E[exp(-c X)] exceeds exp(-c E[X]) by about c² Var(X) / 2, far below 4 SE here
    rate = ref.N["bc"] / (1.0 - ref.K_m)
    expected = math.exp(-rate * pbar * D)
    n = 1500
    p = MissionParams(plan, table43, m)
    hits = sum(run_mission_failures(p, c).complete for c in seeds(n, 6))
    assert 0.2 < expected < 0.8
    within_4se(hits, n, expected)


# ----------------------------------------------------------------------------
# Re-planning and sample accounting
# ----------------------------------------------------------------------------
def harsh(mission):
    h = 1.0 / 3600.0
    return with_rel(mission, failure_rate_time=0.05 * h, failure_rate_distance=2e-4, immobilisation_p_max=1e-4,
                    partial_failure_rate=0.05 * h, deadline=3.0 * 3600.0)


def test_replanning_never_takes_fewer_samples_and_every_sample_is_accounted_for(table43):
    m = harsh(tiny(n_paths=4, sites=4))
    plan = make_plan(m, 4, 0.7, "makespan", rng=0)
    p = MissionParams(plan, table43, m)
    off = MissionParams(plan, table43, with_rel(m, replanning=False))
    gained = 0
    sites = {s.label: s.samples for s in plan.sites}
    for child in seeds(25, 9):
        run = run_mission_failures(p, child)
        base = run_mission_failures(off, child)
        assert base.samples_taken == base.baseline_sample_times.size  # the in-run baseline is the no-replanning run
        assert run.samples_taken >= base.samples_taken
        assert run.samples_by(3 * 3600.0) >= base.samples_by(3 * 3600.0)
        gained += run.samples_taken > base.samples_taken
        for r in (run, base):
            assert r.samples_taken + sum(r.missing.values()) == r.samples_required == sum(sites.values())
            assert all(sites[k] >= v > 0 for k, v in r.missing.items())
            assert r.complete == (not r.missing)
            if r.complete:
                assert math.isfinite(r.completion_time) and r.completion_time >= r.sample_times.max()
            else:
                assert math.isnan(r.completion_time) and 0.0 < r.end_time < math.inf
            assert np.all(np.diff(r.sample_times) >= 0) and r.sample_times.size == r.samples_taken
    assert gained >= 3  # the rates above fail about one robot in two: re-planning must recover something


def test_legs_mode_with_failures_is_consistent(table43):
    m = harsh(tiny(n_paths=2, sites=3))
    plan = make_plan(m, 3, 0.7, "makespan", rng=0)
    p = MissionParams(plan, table43, m, route="legs")
    for child in seeds(5, 10):
        rec = failure_replicate(child, p)
        assert set(rec) == set(failure_record_columns(3))
        assert rec["samples_taken"] >= rec["nr_samples_taken"]
        assert rec["samples_taken"] + rec["samples_missing"] == rec["samples_required"]
        assert 0 <= rec["samples_by_deadline"] <= rec["samples_taken"]


def test_replan_orphans_on_a_ray_visits_nearest_first():
    # one survivor at the origin, stops on the x axis at 1..5 m handed over in scrambled order:
    # the shortest open tour is outward in order, length 5 m (by hand)
    sites = [Site(0, k, float(k + 1), 0.0, 1, 10.0) for k in range(5)]
    orphans = [Stop(sites[i], 1) for i in (3, 0, 4, 1, 2)]
    tails = replan_orphans(orphans, [Survivor(0, 0.0, 0.0, 0.0, 1.0)])
    assert [s.site.index for s in tails[0]] == [0, 1, 2, 3, 4]


def test_replan_orphans_shares_work_and_merges_split_sites():
    # two survivors at either end of a row of 10 sites 1 m apart: each takes the half nearer to it
    sites = [Site(0, k, float(k), 0.0, 2, 5.0) for k in range(10)]
    orphans = [Stop(s, 1) for s in sites] + [Stop(s, 1) for s in sites]  # every site split in two stops
    tails = replan_orphans(orphans, [Survivor(0, -1.0, 0.0, 0.0, 1.0), Survivor(1, 10.0, 0.0, 0.0, 1.0)])
    got = sorted((s.site.index, s.samples) for t in tails.values() for s in t)
    assert got == [(k, 2) for k in range(10)]  # each site once, with both samples
    assert {s.site.index for s in tails[0]} == set(range(5)) and {s.site.index for s in tails[1]} == set(range(5, 10))


def test_replan_orphans_kernel_matches_the_numpy_reference():
    """The numba re-planner against the numpy version it was ported from (tests/_replan_reference.py), on
    random cases: one to 9 survivors, 1 to 40 orphaned stops (some sites split in two), unequal ready times and
    speeds, and sites on a coarse grid so that equal distances (ties) occur.  The same algorithm with the same
    floating-point operations in the same order (sums pairwise, as numpy does) gives the same tails exactly."""
    from _replan_reference import replan_orphans_reference

    rng = np.random.default_rng(31)
    for case in range(300):
        n, m = int(rng.integers(1, 41)), int(rng.integers(1, 10))
        coarse = case % 3 == 0
        xy = rng.integers(0, 6, (n, 2)).astype(float) if coarse else rng.uniform(-500.0, 500.0, (n, 2))
        sites = [Site(0, k, float(x), float(y), 2, float(rng.choice([0.0, 30.0, 600.0]))) for k, (x, y) in enumerate(xy)]
        orphans = [Stop(st, 1) for st in sites] + [Stop(st, 1) for st in sites if rng.random() < 0.3]
        surv = [Survivor(int(j), float(rng.uniform(-500, 500)), float(rng.uniform(-500, 500)),
                         float(rng.choice([0.0, rng.uniform(0, 3600.0)])), float(rng.choice([0.5, 1.0, 1.7])))
                for j in rng.permutation(20)[:m]]
        assert replan_orphans(orphans, surv) == replan_orphans_reference(orphans, surv), case


def test_partial_failure_slows_the_rest_of_the_drives(table43):
    """Only partial failures, obstacle-free, one robot: the mission is slower than T exactly when the half-speed
    clock runs out before the end of the last drive (operating time t_d), P = 1 - exp(-λ t_d); then it
    takes between T and T + D/v (every remaining metre at half speed)."""
    m = flat(tiny(n_paths=2, sites=2, spacing=200.0, first=200.0, t=300.0))
    plan = make_plan(m, 1, 0.7, "natural")
    v = nominal_v(table43)
    legs = plan.robots[0].legs()
    T = plan.distances[0] / v + plan.sampling_times[0]
    t_d = sum(leg.length for leg in legs) / v + sum(leg.stop.sampling_time for leg in legs[:-1])  # end of the last drive
    lam = 0.6 / t_d
    p = MissionParams(plan, table43, with_rel(m, partial_failure_rate=lam))
    n, slow = 1000, 0
    for c in seeds(n, 11):
        run = run_mission_failures(p, c)
        assert run.complete
        if run.completion_time > T * (1 + 1e-9):
            slow += 1
            assert run.completion_time <= T + plan.distances[0] / v + 1e-6
            assert math.isfinite(run.robots[0].partial_time)
    within_4se(slow, n, 1.0 - math.exp(-0.6))


# ----------------------------------------------------------------------------
# Sampling only the ground a robot can reach (rovsim.sim.mission.failures._reach)
# ----------------------------------------------------------------------------
def _uncut(monkeypatch):
    """Sample every leg in full, as before the reach cut (the reference for the tests below)."""
    from rovsim.sim.mission import failures

    monkeypatch.setattr(failures, "_reach", lambda robot, speed: math.inf)


def test_reach_cut_changes_nothing_leg_by_leg(table43, monkeypatch):
    # leg by leg every leg has its own stream and the leg across the reach is driven whole,
    # so every leg a robot drives is the same draw: the records are identical
    m = harsh(tiny(n_paths=3, sites=3))
    p = MissionParams(make_plan(m, 3, 0.7, "makespan", rng=0), table43, m, route="legs")
    cut = [failure_replicate(c, p) for c in seeds(12, 21)]
    _uncut(monkeypatch)
    full = [failure_replicate(c, p) for c in seeds(12, 21)]
    assert sum(r["n_failed_robots"] for r in cut) >= 3  # failures happen, so the cut was exercised
    for a, b in zip(cut, full):
        assert a.keys() == b.keys()
        assert all(a[k] == b[k] or (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k])) for k in a)


def test_reach_cut_on_flat_ground_is_exact(table43, monkeypatch):
    # obstacle-free: time = driven / v and driven = D on any stretch, so drawing the route up to the reach
    # gives the same timeline as drawing all of it (to round-off)
    m = flat(tiny(n_paths=2, sites=3, spacing=200.0, first=200.0))
    m = with_rel(m, failure_rate_time=0.3 / 3600.0, failure_rate_distance=5e-4)
    p = MissionParams(make_plan(m, 2, 0.7, "makespan", rng=0), table43, m)
    cut = [run_mission_failures(p, c) for c in seeds(20, 22)]
    _uncut(monkeypatch)
    full = [run_mission_failures(p, c) for c in seeds(20, 22)]
    assert sum(r.cause != "none" for run in cut for r in run.robots) >= 5
    for a, b in zip(cut, full):
        assert a.samples_taken == b.samples_taken and a.complete == b.complete
        assert [r.cause for r in a.robots] == [r.cause for r in b.robots]
        for ra, rb in zip(a.robots, b.robots):
            assert ra.stop_time == pytest.approx(rb.stop_time, rel=RTOL)


def test_reach_cut_keeps_the_distribution_of_whole_routes(table43, monkeypatch):
    # a whole route is one traverse: with the cut it is drawn over the reach only, a different draw of the same
    # renewal process, so the outcomes agree in distribution: P(complete) and mean samples within 4 SE of the
    # difference of two estimates (SEs added in quadrature: conservative, the two share their failure clocks)
    m = harsh(tiny(n_paths=3, sites=3))
    p = MissionParams(make_plan(m, 3, 0.7, "makespan", rng=0), table43, m)
    n = 300
    cut = [failure_replicate(c, p) for c in seeds(n, 23)]
    _uncut(monkeypatch)
    full = [failure_replicate(c, p) for c in seeds(n, 23)]
    for key in ("complete", "samples_taken", "n_failed_robots"):
        a = np.array([r["status_code"] == 0 if key == "complete" else r[key] for r in cut], float)
        b = np.array([r["status_code"] == 0 if key == "complete" else r[key] for r in full], float)
        se = math.hypot(a.std(ddof=1), b.std(ddof=1)) / math.sqrt(n)
        assert abs(a.mean() - b.mean()) <= 4.0 * se, (key, a.mean(), b.mean(), se)
    assert sum(r["n_failed_robots"] for r in cut) >= 30  # the rates fail about one robot in two: the cut is exercised


def _first_traverse_fails(monkeypatch, name: str, status: str) -> list:
    """Make the first call of rovsim.sim.mission.failures.<name> (a traverse) end with ``status``; returns the call log
    (clear it to make the next call the first again)."""
    import dataclasses

    import rovsim.sim.mission.failures as fmod

    real, calls = getattr(fmod, name), []

    def wrapped(*args, **kw):
        r = real(*args, **kw)
        calls.append(1)
        return dataclasses.replace(r, status=status, time=math.inf) if len(calls) == 1 else r

    monkeypatch.setattr(fmod, name, wrapped)
    return calls


@pytest.mark.parametrize("route", ["whole", "legs"])
def test_a_stuck_robot_hands_its_stops_to_the_survivors(table43, route, monkeypatch):
    """Robot 0's first traverse is made to diverge: it stops where it starts (cause "stuck"), and
    every one of its stops goes back into the pool.  With no other failure (rates zero, flat ground)
    the survivors then take every sample; without re-planning robot 0's samples are the missing ones."""
    calls = _first_traverse_fails(monkeypatch, "thesis_replicate", "diverged")
    m = flat(tiny(n_paths=3, sites=3))
    plan = make_plan(m, 3, 0.7, "makespan", rng=0)
    own0 = {s.site.key: s.samples for s in plan.robots[0].stops}
    assert own0  # the test needs robot 0 to have work
    for replanning in (True, False):
        calls.clear()
        run = run_mission_failures(MissionParams(plan, table43, m, route=route), 3, replanning=replanning)
        r0 = run.robots[0]
        assert r0.cause == "stuck" and r0.samples == 0 and r0.driven_distance == 0.0
        assert (r0.x, r0.y) == pytest.approx(tuple(plan.robots[0].start))  # stopped where it started
        assert run.samples_taken + sum(run.missing.values()) == run.samples_required
        if replanning:
            assert run.complete and not run.missing and run.replans == 1
            assert sum(o.samples - o.samples_own for o in run.robots[1:]) == sum(own0.values())
        else:
            assert not run.complete
            assert {k: v for k, v in run.missing.items()} == {f"{k[0]}:{k[1]}": n for k, n in sorted(own0.items())}


def test_a_blocked_map_leg_hands_the_robots_stops_to_the_survivors(table43, monkeypatch):
    """Map mode: robot 0's first leg is made "blocked" (no path in the corridor).  It stops at that leg's
    start and its stops go to the other robot, which takes every sample on flat ground."""
    _first_traverse_fails(monkeypatch, "traverse_leg", "blocked")
    m = flat(tiny(n_paths=2, sites=2, spacing=3.0, first=3.0))
    plan = make_plan(m, 2, 0.7, "natural")
    own0 = sum(s.samples for s in plan.robots[0].stops)
    assert own0 > 0 and plan.robots[1].stops
    run = run_mission_failures(MissionParams(plan, table43, m, mode="map"), 5)
    assert run.robots[0].cause == "stuck" and run.robots[0].samples == 0
    assert run.complete and not run.missing and run.replans == 1
    assert run.robots[1].samples - run.robots[1].samples_own == own0
