"""The main job's map-fidelity step (rovsim.study.fidelity_runs) and its headline rule (fidelity_recommendation)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from _plan_helpers import nominal_velocity
from rovsim.analysis.best_team import fidelity_recommendation
from rovsim.analysis.reliability import wilson_interval
from rovsim.io.mission import load_mission
from rovsim.runtime.parallel import ExecutorOptions, run_replicates
from rovsim.study.fidelity_runs import _stop_reason, batch_ends, run_team_fidelity
from rovsim.study.simulate import plan_team

SERIAL = ExecutorOptions(executor="serial", progress=False)
FLAT = [("terrain.bump_L", "0 1/m^2"), ("terrain.ditch_L", "0 1/m^2"), ("terrain.slope_sigma", "1e-6 deg"),
        ("delays.k_slope", 0.0), ("tasks.n_paths", 2), ("tasks.sites_per_path", 3)]


_v = nominal_velocity


def _team(mission, design, r=3):
    plan, _ = plan_team(mission, r, _v(design, mission), "makespan", 0)
    return SimpleNamespace(team=r, design=SimpleNamespace(design=design), plan=plan, traversability=None)


def test_batch_ends_double_from_the_first_batch_and_end_at_the_count():
    assert batch_ends(100) == [2, 4, 8, 16, 32, 64, 100]
    assert batch_ends(64) == [2, 4, 8, 16, 32, 64]
    assert batch_ends(1) == [1] and batch_ends(2) == [2] and batch_ends(3) == [2, 3]


def _work(child, params):
    return {"x": float(np.random.default_rng(child).random())}


def test_run_replicates_from_first_gives_the_same_replicates_as_the_whole_sweep():
    whole = run_replicates(_work, None, 11, 6, executor="serial", progress=False)
    tail = run_replicates(_work, None, 11, 6, executor="serial", progress=False, first=4)
    assert tail[:4] == [None] * 4 and tail[4:] == whole[4:]
    with pytest.raises(Exception, match="first=7 is not allowed"):
        run_replicates(_work, None, 11, 6, executor="serial", progress=False, first=7)


def test_the_stopping_rule_is_the_wilson_bound_through_the_plan_draws():
    # 1 of 2 segments not finished: Wilson lower bound of p, then P(complete) <= (1 - p_lo)^n
    lo, _ = wilson_interval(1, 2)
    for n_draws in (1, 10, 240):
        bound = (1.0 - lo) ** n_draws
        why = _stop_reason(1, 2, n_draws, 0.95)
        assert (why is not None) == (bound < 0.95)
        if why is not None:
            assert f"{bound:.3g}" in why and f"{n_draws} ground draws" in why
    # nothing failed: P(complete) can be 1, never a reason to stop
    assert _stop_reason(0, 64, 240, 0.95) is None


def test_flat_ground_every_segment_is_driven_and_the_time_is_the_plan_makespan(mission_path, table43, tmp_path):
    m = load_mission(mission_path, overrides=FLAT)
    team = _team(m, table43)
    f = run_team_fidelity(m, team, segments=5, seed=2, missions=50, out=tmp_path, executor=SERIAL)
    v = _v(table43, m)
    assert f.segments.n == 5 and f.stopped is None and f.segments.counts == {"ok": 5, "blocked": 0, "unresolved": 0}
    assert f.mean == pytest.approx(team.plan.makespan(v), rel=1e-9)
    assert f.p_complete == 1.0 and f.qualifies(0.95) and f.reasons() == {}
    assert (tmp_path / "sim_fidelity" / "team_03").is_dir()
    # resumed from the store: the same segments, read back
    again = run_team_fidelity(m, team, segments=5, seed=2, missions=50, out=tmp_path,
                              executor=ExecutorOptions(executor="serial", progress=False, resume=True))
    assert again.segments.times == f.segments.times and again.mean == f.mean
    d = f.to_dict()
    assert d["segments"] == 5 and d["p_complete"] == 1.0 and d["not_finished_segments"] == []


def test_a_team_that_cannot_get_through_stops_after_the_first_batch(mission_path, table43):
    # 8 rocks and 8 ditches per m^2: the keep-out discs cover the plane, every segment blocked or unresolved
    m = load_mission(mission_path, overrides=[("terrain.bump_L", "8 1/m^2"), ("terrain.ditch_L", "8 1/m^2"),
                                              ("tasks.n_paths", 1), ("tasks.sites_per_path", 3)])
    team = _team(m, table43, r=1)
    f = run_team_fidelity(m, team, segments=50, seed=4, missions=20, executor=SERIAL)
    assert f.segments.n == 2 and f.requested == 50
    assert f.segments.counts["ok"] == 0 and "stopped after 2 segments" in f.stopped
    assert not f.defined and math.isnan(f.ci95[0]) and f.p_complete == 0.0 and not f.qualifies(0.0)
    assert sum(f.reasons().values()) == 2
    assert all(w.startswith(("blocked", "unresolved")) for w in f.reasons())


def _fid(mean, lo, hi, p):
    return SimpleNamespace(mean=mean, ci95=(lo, hi), p_complete=p)


def test_the_recommendation_is_the_fastest_team_that_reaches_the_threshold():
    fid = {10: _fid(100.0, 98.0, 102.0, 0.99), 12: _fid(90.0, 89.0, 91.0, 0.97), 14: _fid(80.0, 79.0, 81.0, 0.5),
           16: _fid(math.nan, math.nan, math.nan, 0.0)}
    rec = fidelity_recommendation(fid, 0.95)
    assert rec.team == 12 and rec.qualifying == (12, 10) and rec.runner_up == 10
    # margin 10 s; SEs 1/1.96 and 2/1.96: CI 10 -/+ hypot(1, 2)
    assert rec.margin == 10.0
    assert rec.margin_low == pytest.approx(10.0 - math.hypot(1.0, 2.0)) and rec.margin_significant
    assert rec.most_likely == 10
    # a lower threshold lets team 14 in; nothing qualifies at 1.0
    assert fidelity_recommendation(fid, 0.5).team == 14
    none = fidelity_recommendation(fid, 1.0)
    assert none.team is None and none.qualifying == () and none.most_likely == 10 and math.isnan(none.margin)
    with pytest.raises(ValueError, match="min_complete=1.5"):
        fidelity_recommendation(fid, 1.5)
