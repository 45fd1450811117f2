"""Completion statistics, prediction errors, P(complete) and the best-team rules (rovsim/analysis/), against hand
calculations."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from rovsim.analysis.best_team import best_simulated_team, best_teams, ceslv_best_team
from rovsim.analysis.comparisons import prediction_error, prediction_errors
from rovsim.analysis.completion import CompletionStats, status_names
from rovsim.analysis.record import ReplicateRecord
from rovsim.analysis.reliability import p_complete, wilson_interval


def test_mean_and_95_ci_of_known_times():
    # times 10, 12, 14, 16 s: mean 13, s^2 = (9 + 1 + 1 + 9) / 3 = 20/3, se = sqrt(20/3 / 4) = 1.290994...,
    # t_{0.975, 3} = 3.182446 (Student t table), half width = 4.108521...
    s = CompletionStats.from_times([10.0, 12.0, 14.0, 16.0])
    assert s.mean == 13.0
    assert s.std == pytest.approx(math.sqrt(20.0 / 3.0), rel=1e-12)
    assert s.se == pytest.approx(1.2909944487358056, rel=1e-12)
    assert s.ci95_low == pytest.approx(13.0 - 3.182446305 * 1.2909944487, rel=1e-8)
    assert s.ci95_high == pytest.approx(13.0 + 4.108521, rel=1e-7)
    # percentiles by linear interpolation: p5 at position 0.15 -> 10 + 0.15*2 = 10.3; p95 at 2.85 -> 14 + 0.85*2 = 15.7
    assert s.p5 == pytest.approx(10.3, rel=1e-12) and s.p95 == pytest.approx(15.7, rel=1e-12)
    assert (s.minimum, s.maximum, s.n, s.n_failed) == (10.0, 16.0, 4, 0)


def test_records_give_the_same_statistics_whatever_their_executor():
    # two finished replicates (1 and 3 s) and one of each way of not finishing: only the status decides
    recs = [ReplicateRecord("ok", 1.0), ReplicateRecord("ok", 3.0), ReplicateRecord("blocked", None, 1),
            ReplicateRecord("incomplete", None, 2), ReplicateRecord("failed", None, 2)]
    s = CompletionStats.from_records(recs)
    assert s.n == 5 and s.n_failed == 3 and s.n_finished == 2
    assert s.mean == 2.0 and s.std == pytest.approx(math.sqrt(2.0), rel=1e-12)  # sqrt(((1-2)^2 + (3-2)^2) / 1)
    assert s.reasons == {"blocked": 1, "incomplete": 1, "failed": 1}
    assert s.to_dict()["n_unfinished"] == 3 and s.to_dict()["n_failed"] == 3
    none = CompletionStats.from_records([ReplicateRecord("unresolved", None)])
    assert not none.defined and math.isnan(none.mean) and none.reasons == {"unresolved": 1}
    assert status_names([0, 2, 3]) == ["ok", "blocked", "unresolved"]


def test_wilson_interval_against_a_hand_calculation():
    # k = 8, n = 10, z = 1.959964: p = 0.8, z^2 = 3.841459, den = 1 + 0.3841459 = 1.3841459,
    # mid = (0.8 + 0.19207294) / den = 0.7167402, half = z sqrt(0.016 + 0.00960365) / den = 1.959964 * 0.1600114 / den
    # = 0.2265777 -> (0.4901625, 0.9433179)
    lo, hi = wilson_interval(8, 10)
    assert lo == pytest.approx(0.4901625, abs=1e-6) and hi == pytest.approx(0.9433179, abs=1e-6)
    # k = 0: the interval starts at 0 and is not empty: hi = z^2/n / (1 + z^2/n) = 0.3841459 / 1.3841459 = 0.2775328
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775328, abs=1e-6)
    # exactly 0 and 1 at the ends for any n (in floats mid - half leaves ~1e-18 at some n, e.g. 100)
    for n in (1, 7, 100, 640):
        assert wilson_interval(0, n)[0] == 0.0 and wilson_interval(n, n)[1] == 1.0
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def test_p_complete_of_records():
    recs = [ReplicateRecord("ok", 5.0)] * 8 + [ReplicateRecord("incomplete", None)] * 2
    p, se, lo, hi = p_complete(recs)
    assert p == 0.8 and se == pytest.approx(math.sqrt(0.8 * 0.2 / 10), rel=1e-12)  # binomial SE, by hand
    assert (lo, hi) == pytest.approx((0.4901625, 0.9433179), abs=1e-6)  # as above


def test_prediction_errors_by_hand():
    stats = CompletionStats.from_times([10.0, 12.0, 14.0])  # mean 12, se = 2 / sqrt(3)
    e = prediction_error(15.0, stats)
    assert e["error_s"] == 3.0 and e["relative"] == 0.25
    assert e["z"] == pytest.approx(3.0 / (2.0 / math.sqrt(3.0)), rel=1e-12)
    undefined = prediction_error(15.0, CompletionStats.from_times([math.nan], ["blocked"]))
    assert all(math.isnan(v) for v in undefined.values())
    preds = SimpleNamespace(ceslv_paths=SimpleNamespace(time=9.0), ceslv_plan=SimpleNamespace(time=12.0),
                            plan=SimpleNamespace(time=18.0))
    errs = prediction_errors(preds, stats)
    assert [errs[k]["error_s"] for k in ("ceslv", "ceslv_plan_distance", "plan")] == [-3.0, 0.0, 6.0]


def test_best_team_rules():
    def team(times, statuses=None):
        return SimpleNamespace(stats=CompletionStats.from_times(times, statuses))

    teams = {3: team([1.0, math.nan], ["ok", "blocked"]), 4: team([7.0, 8.0]), 5: team([5.0, 6.0]), 6: team([5.0, 6.0])}
    assert best_simulated_team(teams) == 5  # 3 is fastest but did not always finish; 5 and 6 tie: the smaller
    assert best_simulated_team({3: teams[3]}) is None
    ts = SimpleNamespace(teams={r: SimpleNamespace(team=r, feasible=f, ceslv=c)
                                for r, f, c in ((1, True, 0.2), (2, True, 0.3), (3, True, 0.3), (4, False, 9.0))})
    assert ceslv_best_team(ts) == 2  # the highest feasible CESLV, the smaller team on a tie

    def rel(p, t):
        return SimpleNamespace(objective=lambda key: {"p_complete": (p, 0.01), "time_completed": (t, 1.0),
                                                      "p_complete_by_deadline": (math.nan, math.nan),
                                                      "samples_by_deadline": (math.nan, math.nan)}[key])

    b = best_teams({2: rel(0.9, 100.0), 3: rel(0.95, 120.0)})
    assert b["p_complete"]["team"] == 3 and b["time_completed"]["team"] == 2 and b["samples_by_deadline"] is None
    assert b["p_complete"]["difference"] == pytest.approx(0.05, rel=1e-12)
