"""Map fidelity in the main job: every team gets it, the answer leads with it (summary, run.json, run.csv, CLI)."""

from __future__ import annotations

import csv
import json
import math

import pytest

from _plan_helpers import MARS
from rovsim.runtime.parallel import ExecutorOptions
from rovsim.study.fidelity_runs import run_team_fidelity
from rovsim.study.run import RunError, RunOptions, run_study

# two paths of 3 sites on sparse ground: every design gets through, map fidelity takes seconds
MISSION = MARS.replace(**{"tasks.n_paths": 2, "tasks.sites_per_path": 3, "terrain.bump_L": 0.05, "terrain.ditch_L": 0.05,
                          "terrain.slope_sigma": math.radians(10.0)})
SERIAL = ExecutorOptions(executor="serial", progress=False)
SEED = 5


def _entry(doc, r):
    return next(t for t in doc["teams"] if t["team"] == r)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("fid") / "out"
    res = run_study(MISSION, RunOptions(teams=(1, 2), replicates=6, segments=6, starts=1, seed=SEED, map_seconds=30.0),
                    out=out, executor=SERIAL, progress=False)
    return res, out, json.loads((out / "run.json").read_text(encoding="utf-8"))


def test_every_feasible_team_has_map_fidelity_and_the_file_carries_it(run):
    res, out, doc = run
    assert sorted(res.fidelity) == sorted(res.teams) == [1, 2]
    for r, f in res.fidelity.items():
        e = _entry(doc, r)["map_fidelity"]
        assert e["segments"] == f.segments.n == 6 and e["segments_requested"] == 6
        assert e["completion_time_s"]["mean"] == f.mean and e["p_complete"] == f.p_complete
        assert (out / "sim_fidelity" / f"team_{r:02d}").is_dir()
        # the predictions' errors are against the map-fidelity mean, by definition
        p = e["predictions"]["plan"]
        assert p["error_s"] == pytest.approx(res.teams[r].predictions.plan.time - f.mean, rel=1e-12)
    rec = doc["recommendation"]
    assert rec["source"] == "map fidelity" and rec["team"] == res.recommendation.team == doc["best_team_map_fidelity"]
    # the rule, checked by hand: the fastest qualifying team
    ok = [r for r, f in res.fidelity.items() if f.p_complete >= 0.95 and math.isfinite(f.mean)]
    assert rec["team"] == min(ok, key=lambda r: res.fidelity[r].mean)
    assert doc["run"]["options"]["segments"] == 6 and doc["run"]["options"]["min_complete"] == 0.95
    rows = list(csv.DictReader((out / "run.csv").open()))
    for row in rows:
        assert float(row["fidelity_mean_s"]) == res.fidelity[int(row["team"])].mean


def test_the_summary_opens_with_the_map_fidelity_recommendation(run):
    res, out, _ = run
    text = (out / "summary.md").read_text()
    answer = text.split("## Answer", 1)[1].strip().splitlines()
    b = res.recommendation.team
    f = res.fidelity[b]
    assert answer[0].startswith(f"- **Recommended: team {b}**, the fastest on real paths (map fidelity)")
    assert f"**{f.mean / 3600:.3f} h**" in answer[0]
    assert "## Map fidelity: every team on real paths" in text
    # the figures are of the recommended team
    assert (out / f"gantt_team_{b:02d}.png").exists() and (out / "completion_vs_team.png").exists()


def test_the_main_job_gives_the_numbers_of_run_team_fidelity(run):
    res, _, _ = run
    r = 2
    again = run_team_fidelity(MISSION, res.teams[r], segments=6, seed=SEED, executor=SERIAL)
    assert again.segments.times == res.fidelity[r].segments.times and again.mean == res.fidelity[r].mean


def test_a_team_that_cannot_get_through_is_never_recommended_and_the_run_says_so(tmp_path):
    dense = MISSION.replace(**{"terrain.bump_L": 8.0, "terrain.ditch_L": 8.0, "tasks.n_paths": 1})
    res = run_study(dense, RunOptions(teams=(1,), replicates=3, segments=20, starts=1, seed=SEED, figures=False),
                    out=tmp_path / "o", executor=SERIAL, progress=False)
    f = res.fidelity[1]
    assert f.stopped is not None and f.segments.n == 2 and f.p_complete == 0.0
    assert res.recommendation.team is None and res.recommendation.most_likely == 1
    assert res.headline_team == res.best_team  # the thesis-mode team is shown, and the note says why
    assert any("no team reaches P(complete) >= 0.95" in n for n in res.notes)
    text = (tmp_path / "o" / "summary.md").read_text()
    assert "- **No team reaches P(complete) ≥ 0.95 on real paths (map fidelity)**" in text.split("## Answer", 1)[1].splitlines()[2]
    doc = json.loads((tmp_path / "o" / "run.json").read_text())
    assert doc["recommendation"]["team"] is None and doc["best_team_map_fidelity"] is None


def test_segments_zero_leaves_map_fidelity_out(tmp_path):
    res = run_study(MISSION, RunOptions(teams=(1,), replicates=2, segments=0, starts=1, seed=SEED, figures=False),
                    out=tmp_path / "o", executor=SERIAL, progress=False)
    assert res.fidelity == {} and res.recommendation is None and res.headline_team == res.best_team
    doc = json.loads((tmp_path / "o" / "run.json").read_text())
    assert doc["recommendation"] is None and "map_fidelity" not in _entry(doc, 1)


@pytest.mark.parametrize("kw, words", [
    (dict(min_complete=1.5), "min_complete=1.5 is not allowed: it must be a probability in [0, 1]"),
    (dict(segments=-1), "segments=-1 is not allowed: it must be an integer >= 0"),
])
def test_bad_options_name_the_field(kw, words):
    with pytest.raises(RunError, match=words.replace("[", r"\[").replace("]", r"\]")):
        RunOptions(**kw)


def test_segments_default_to_the_replicates():
    from rovsim.study.options import MAX_DEFAULT_SEGMENTS

    assert RunOptions(replicates=7).fidelity_segments == 7 and RunOptions(replicates=7, segments=3).fidelity_segments == 3
    assert RunOptions().fidelity_segments == MAX_DEFAULT_SEGMENTS == 64  # the default run: 100 replicates, 64 segments
    assert RunOptions(replicates=100, segments=100).fidelity_segments == 100


def test_with_failures_map_fidelity_counts_robot_failures_and_blocking_separately(tmp_path, mission_path):
    from rovsim.io.mission import MISSIONS_DIR, load_mission

    # the failures mission on the sparse two-path ground, with a distance clock of 1 per 2 km: a robot that drives
    # D metres survives with probability exp(-D / 2000), so most 4-robot missions lose a robot
    m = load_mission(MISSIONS_DIR / "mars_viking1_failures.toml",
                     overrides=[("tasks.n_paths", 2), ("tasks.sites_per_path", 3), ("terrain.bump_L", "0.05 1/m^2"),
                                ("terrain.ditch_L", "0.05 1/m^2"), ("terrain.slope_sigma", "10 deg"),
                                ("reliability.failure_rate_distance", "0.5 1/km")])
    res = run_study(m, RunOptions(teams=(2,), replicates=30, segments=4, starts=1, seed=SEED, figures=False),
                    out=tmp_path / "o", executor=SERIAL, progress=False)
    f = res.fidelity[2]
    assert f.failures is not None and f.failures.n == 30
    c = f.causes
    # every mission is complete or incomplete for exactly one cause; every segment finished, so only robot failures
    assert c.complete + sum(c.counts.values()) == 30 and c.counts["blocked"] == c.counts["unresolved"] == 0
    assert c.counts["robot_failures"] > 0 and f.p_complete == c.complete / 30 < 0.95
    assert (tmp_path / "o" / "sim_fidelity_failures" / "team_02").is_dir()
    doc = json.loads((tmp_path / "o" / "run.json").read_text())
    e = _entry(doc, 2)["map_fidelity"]
    assert e["p_complete"] == f.p_complete and e["incomplete_causes"]["incomplete"]["robot_failures"]["count"] > 0
    assert e["blocking_only"]["p_complete"] == 1.0  # without failures, the segments alone complete every mission
    text = (tmp_path / "o" / "summary.md").read_text()
    assert "incomplete over 30 missions with failures: robot failures" in text
    assert res.recommendation.team is None and res.recommendation.most_likely == 2
