"""The main job (rovsim/study/run.py, rovsim/report/run.py, rovsim/cli/run.py).

One small run (two 1.2-km paths, teams 1, 2 and an infeasible 30) is made
once per module and checked against independent truths: the statistics
recomputed from the stored replicates, prediction (a) by hand from the task
geometry, (b) from the plan written in run.json, and the team streams rerun
alone.  Executors and resume are tested in tests/test_run_scale.py.
"""

from __future__ import annotations

import csv
import json
import re
import math

import numpy as np
import pytest
from scipy import stats

from rovsim.cli import main
from rovsim.errors import RovsimError
from rovsim.report.explore import build_page, extract_page_data, load_results
from rovsim.runtime.parallel import ExecutorOptions, replicate_seed
from rovsim.report.run import fmt_hours
from rovsim.study.run import (CompletionStats, RunError, RunOptions, best_simulated_team, map_illustration, run_study,
                              simulate_plan, team_seed, team_traversability)
from rovsim.sim.mission.executor import MissionParams
from rovsim.sim.traverse import analytic_reference

from _plan_helpers import MARS

# Two paths of 3 sites (1.2 km each) on sparse ground (0.05 rocks and ditches per m^2 instead of 5.61, slope
# sigma 10 deg): the optimizer's small-team designs avoid every rock (h ~ 1 mm), and on Viking Lander 1
# ground the map-mode engine takes minutes to find their detours; here the map figure takes a second.
MISSION = MARS.replace(**{"tasks.n_paths": 2, "tasks.sites_per_path": 3, "terrain.bump_L": 0.05, "terrain.ditch_L": 0.05,
                          "terrain.slope_sigma": math.radians(10.0)})
SEED = 3
N = 40
COMPARED = 5  # whole map-mode missions per compared team (the comparison is opt-in: DEFAULT_MAP_REPLICATES = 0)
SERIAL = ExecutorOptions(executor="serial", progress=False)
REL = 1e-12  # float64 round-off: the same numbers through JSON / CSV (repr round-trips exactly) or a short sum


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "out"
    res = run_study(MISSION, RunOptions(teams=(2, 1, 30, 2), replicates=N, starts=1, seed=SEED, map_window=2.0, map_seconds=30.0,
                                        map_replicates=COMPARED),
                    out=out, executor=SERIAL, progress=False)
    return res, out, json.loads((out / "run.json").read_text(encoding="utf-8"))


def _entry(doc, r):
    return next(t for t in doc["teams"] if t["team"] == r)


def test_files_are_written(study):
    res, out, _ = study
    b = res.best_team
    assert not res.notes, res.notes
    for name in ("summary.md", "run.json", "run.csv", "tradespace.json", "completion_vs_team.png", f"gantt_team_{b:02d}.png",
                 f"gantt_team_{b:02d}.csv", f"map_team_{b:02d}.png", f"map_team_{b:02d}.json"):
        assert (out / name).is_file(), name
    for png in out.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for r in (1, 2):
        assert (out / "sim" / f"team_{r:02d}" / "replicates.csv").is_file()
    assert not (out / "sim" / "team_30").exists()


def test_every_optimal_design_is_written_as_a_design_file(study):
    from rovsim.report.designs import resolve_design
    from rovsim.model.robot import RobotDesign

    res, out, doc = study
    assert sorted(f.name for f in (out / "designs").iterdir()) == ["team_01.toml", "team_02.toml"]  # 30: infeasible
    for r in (1, 2):
        # read back through the ordinary design-file reader: the numbers of run.json, exactly (repr round-trips)
        assert RobotDesign.from_file(out / "designs" / f"team_{r:02d}.toml").to_dict() == _entry(doc, r)["design"]
        assert resolve_design(f"{out}:{r}").design.to_dict() == _entry(doc, r)["design"]
    choice = resolve_design(str(out))  # a bare directory: the run's simulated best team
    assert choice.team == res.best_team and "simulated best" in choice.source


def test_summary_has_the_answer_and_the_design_table(study):
    res, out, _ = study
    text = (out / "summary.md").read_text()
    answer = text.split("## Answer", 1)[1].split("##", 1)[0]
    s = res.teams[res.best_team].stats
    assert f"**team {res.best_team}**, mean completion time {fmt_hours(s.mean)} h" in answer
    assert f"designs/team_{res.best_team:02d}.toml" in answer
    rows = [line for line in text.split("## Optimal designs", 1)[1].split("##", 1)[0].splitlines() if line.startswith("| 1 |")
            or line.startswith("| 2 |")]
    for line, r in zip(rows, (1, 2)):
        d = res.tradespace.teams[r].design
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert float(cells[1]) == pytest.approx(d.B, abs=5e-4) and float(cells[10]) == pytest.approx(d.L, abs=5e-5)


def test_infeasible_team_is_reported_not_simulated(study):
    res, out, doc = study
    assert sorted(res.teams) == [1, 2]
    e30 = _entry(doc, 30)
    assert e30["feasible"] is False and "mass" in e30["blocking"] and "simulation" not in e30
    assert all("simulation" in _entry(doc, r) for r in (1, 2))
    assert "Not simulated (no feasible design, see the tradespace table): team(s) 30." in (out / "summary.md").read_text()
    with (out / "run.csv").open() as fh:
        assert [int(row["team"]) for row in csv.DictReader(fh)] == [1, 2]


def test_run_json_schema_and_options(study):
    res, _, doc = study
    assert doc["schema"] == "rovsim.run/1"
    assert doc["run"]["options"]["teams"] == [1, 2, 30]  # sorted, deduplicated
    assert doc["run"]["options"]["traversability"] == "analytic"
    assert doc["run"]["best_team_simulated"] == res.best_team
    means = {r: _entry(doc, r)["simulation"]["completion_time_s"]["mean"] for r in (1, 2)}
    assert res.best_team == min(means, key=means.get)
    # both answers, named apart: the lowest simulated mean and the highest CESLV; no ambiguous "best_team"
    assert doc["best_team_simulated"] == min(means, key=means.get)
    ceslv = {r: _entry(doc, r)["ceslv_m_s"] for r in (1, 2)}
    assert doc["best_team_ceslv"] == max(ceslv, key=ceslv.get)
    assert "best_team" not in doc and doc["unfinished_teams"] == {}
    for r in (1, 2):
        sim, e = _entry(doc, r)["simulation"], _entry(doc, r)
        assert sim["mode"] == "thesis" and sim["route"] == "whole" and sim["replicates"] == N
        # analytic limits are the design's own decision variables h, L, theta_up, theta_dn (Table 3.1)
        assert sim["traversability"]["source"] == "analytic"
        assert sim["traversability"]["bump_limit"] == e["design"]["h"]
        assert sim["traversability"]["ditch_limit"] == e["design"]["L"]
        # ESLV of the limits simulated = the tradespace's ESLV (two code paths: evaluate() and analytic_reference())
        assert sim["eslv_simulated_limits_m_s"] == pytest.approx(e["eslv_m_s"], rel=1e-9)


def test_statistics_match_the_stored_replicates(study):
    _, out, doc = study
    for r in (1, 2):
        with (out / "sim" / f"team_{r:02d}" / "replicates.csv").open() as fh:
            rows = sorted(csv.DictReader(fh), key=lambda row: int(row["replicate"]))
        assert [int(row["replicate"]) for row in rows] == list(range(N))
        x = np.array([float(row["mission_time_s"]) for row in rows])
        ct = _entry(doc, r)["simulation"]["completion_time_s"]
        se = x.std(ddof=1) / math.sqrt(N)
        half = stats.t.ppf(0.975, N - 1) * se  # Student t, n - 1 degrees of freedom
        truth = {"mean": x.mean(), "se": se, "ci95_low": x.mean() - half, "ci95_high": x.mean() + half,
                 "p5": np.percentile(x, 5), "p95": np.percentile(x, 95), "min": x.min(), "max": x.max()}
        for k, v in truth.items():
            assert ct[k] == pytest.approx(v, rel=REL), k
        assert ct["n"] == N and ct["n_failed"] == 0


def test_map_comparison_runs_for_the_ceslv_and_simulated_best_teams(study):
    from rovsim.runtime.seeds import map_team_seed
    from rovsim.sim.mission.executor import run_mission
    res, out, doc = study
    # the default: the highest-CESLV team and the simulated best team, each with its reasons
    want = {}
    for r, why in ((doc["best_team_ceslv"], "ceslv-best"), (doc["best_team_simulated"], "simulated-best")):
        want.setdefault(r, []).append(why)
    assert doc["map_comparison_teams"] == {str(r): w for r, w in sorted(want.items())}
    for r in want:
        ms = _entry(doc, r)["map_simulation"]
        assert ms["mode"] == "map" and ms["replicates"] == COMPARED
        # statistics recomputed from the stored map-mode replicates
        with (out / "sim_map" / f"team_{r:02d}" / "replicates.csv").open() as fh:
            rows = sorted(csv.DictReader(fh), key=lambda row: int(row["replicate"]))
        x = np.array([float(row["mission_time_s"]) for row in rows])
        assert x.size == COMPARED and np.all(np.isfinite(x))  # sparse ground: every replicate finishes
        ct = ms["completion_time_s"]
        half = stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size)
        assert ct["mean"] == pytest.approx(x.mean(), rel=REL)
        assert ct["ci95_high"] - ct["mean"] == pytest.approx(half, rel=1e-9)
        # replicate 1 rerun alone from its stream (MAP_STREAM, r, 1) gives the stored time exactly
        tr = res.teams[r]
        again = run_mission(MissionParams(tr.plan, tr.design.design, MISSION, mode="map"),
                            replicate_seed(map_team_seed(SEED, r), 1))
        assert again.completion_time == pytest.approx(x[1], rel=REL)
        # map mode drives real detours: never shorter than the plan's straight legs (within the site radius,
        # 2 m per stop, which a robot may stop short of)
        stops = sum(len(rp.stops) for rp in tr.plan.robots)
        assert min(ms["driven_distance_m"]) >= tr.plan.total_distance - 2.0 * 2 * stops
        # the summary's row carries the JSON's numbers
        text = (out / "summary.md").read_text()
        row = next(line for line in text.splitlines()
                   if line.startswith(f"| {r} | {', '.join(want[r])} |"))
        assert f"| {fmt_hours(ct['mean'])} |" in row and f"| {x.size} of {x.size} |" in row


def test_map_comparison_of_a_team_that_cannot_get_through(tmp_path):
    # ground so dense (8 rocks and ditches per m^2 of each kind) that the small designs' keep-out discs cover the plane:
    # every map-mode replicate is blocked, reported as not finished with its reason, never as a time
    dense = MISSION.replace(**{"terrain.bump_L": 8.0, "terrain.ditch_L": 8.0, "tasks.n_paths": 1})
    res = run_study(dense, RunOptions(teams=(1,), replicates=3, starts=1, seed=SEED, figures=False, map_replicates=2),
                    out=tmp_path / "o", executor=SERIAL, progress=False)
    c = res.map_comparison[1]
    assert c.stats.n == 2 and c.stats.n_finished == 0 and c.stats.reasons == {"blocked": 2}
    assert c.tortuosity is None
    doc = json.loads((tmp_path / "o" / "run.json").read_text())
    ct = _entry(doc, 1)["map_simulation"]["completion_time_s"]
    assert ct["mean"] is None and ct["n_unfinished"] == 2 and ct["unfinished_reasons"] == {"blocked": 2}
    text = (tmp_path / "o" / "summary.md").read_text()
    # the words are the certificates': where they hold (within W, or any corridor for a ring) and what they are
    line = next(ln for ln in text.splitlines() if "no map-mode replicate finished" in ln)
    assert re.search(r"no map-mode replicate finished \(2 blocked (\(|within W = |in any corridor)", line), line
    assert "certificate" in line and "cannot" not in line
    assert "inf" not in text.split("## Map mode")[1].split("##")[0]


def test_answer_says_when_the_simulated_best_team_does_not_get_through_in_map_mode(study, tmp_path):
    import dataclasses

    from rovsim.report.run import write_summary

    res, _, _ = study
    best = res.best_team
    other = next(r for r in res.teams if r != best)
    c = next(iter(res.map_comparison.values()))
    blocked = CompletionStats.from_times([math.inf] * 3, ["blocked"] * 3)
    done = CompletionStats.from_times([7200.0, 7300.0, 7400.0])  # mean 2.03 h, by hand
    comp = {best: dataclasses.replace(c, team=best, why=("simulated-best",), stats=blocked),
            other: dataclasses.replace(c, team=other, why=("ceslv-best",), stats=done)}
    write_summary(dataclasses.replace(res, map_comparison=comp), tmp_path / "s.md")
    answer = (tmp_path / "s.md").read_text().split("## Inputs")[0]
    assert f"team {best} (simulated-best) finished none of 3 (3 blocked)" in answer
    assert f"team {other} (ceslv-best) finished 3 of 3, mean 2.03 h" in answer
    assert f"**On sampled ground the simulated best team {best} does not get through** (0 of 3" in answer
    assert f"team {other} is the fastest that completes every replicate (2.03 h)" in answer


def test_map_comparison_can_be_left_out_or_pointed_at_teams(study, tmp_path):
    import dataclasses

    from rovsim.report.run import write_summary
    from rovsim.study.map_runs import map_comparison_teams

    res, _, _ = study
    # left out (map_replicates=0 gives an empty comparison): no map block in run.json, no section
    none = dataclasses.replace(res, map_comparison={})
    doc = none.to_dict()
    assert all("map_simulation" not in t for t in doc["teams"]) and doc["map_comparison_teams"] == {}
    write_summary(none, tmp_path / "none.md")
    assert "## Map mode" not in (tmp_path / "none.md").read_text()
    # which teams: the two picks (one entry when they coincide), or the teams asked for that were simulated
    sim = {1: None, 2: None}
    assert map_comparison_teams(2, 1, None, sim) == {1: ("simulated-best",), 2: ("ceslv-best",)}
    assert map_comparison_teams(2, 2, None, sim) == {2: ("ceslv-best", "simulated-best")}
    assert map_comparison_teams(2, None, None, sim) == {2: ("ceslv-best",)}  # no simulated best team
    assert map_comparison_teams(2, 1, (1, 7), sim) == {1: ("asked",)}
    res2 = run_study(MISSION, RunOptions(teams=(1,), replicates=2, starts=1, seed=SEED, figures=False, map_replicates=1,
                                         map_teams=(1, 7)), out=None, executor=SERIAL, progress=False)
    assert sorted(res2.map_comparison) == [1] and res2.map_comparison[1].stats.n == 1
    assert any("team(s) 7 asked for but not simulated" in n for n in res2.notes)
    # ground with a mean slope: map mode cannot run (its slope field is isotropic), and the run says so
    tilted = MISSION.replace(**{"terrain.slope_mean": math.radians(2.0)})
    res3 = run_study(tilted, RunOptions(teams=(1,), replicates=2, starts=1, seed=SEED, figures=False, map_replicates=1),
                     out=None, executor=SERIAL, progress=False)
    assert res3.map_comparison == {} and res3.fidelity == {} and res3.recommendation is None
    assert "map-mode comparison not run: map mode needs terrain.slope_mean = 0" in res3.notes
    assert ("map fidelity not run: map mode needs terrain.slope_mean = 0; the headline comes from the thesis-mode "
            "simulation") in res3.notes


def test_predictions_by_hand(study):
    _, _, doc = study
    t = MISSION.tasks
    path = t.first_site_distance + (t.sites_per_path - 1) * t.site_spacing  # start -> farthest site [m]
    S = t.n_paths * t.sites_per_path * t.samples_per_site * t.sample_time  # total sampling [s]
    for r in (1, 2):
        e = _entry(doc, r)
        sim = e["simulation"]
        # (a): sum of path lengths / CESLV + S / r (section 3.2.3), CESLV = r x ESLV (Eq. 3.18)
        assert e["ceslv_m_s"] == pytest.approx(r * e["eslv_m_s"], rel=REL)
        assert sim["prediction_ceslv_s"] == pytest.approx(t.n_paths * path / e["ceslv_m_s"] + S / r, rel=REL)
        # (b): max over the plan's robots of D_i / ESLV + S_i, from the plan as written
        robots = sim["plan"]["robots"]
        assert sum(rb["samples"] for rb in robots) == t.n_paths * t.sites_per_path * t.samples_per_site
        b = max(rb["distance_m"] / e["eslv_m_s"] + rb["sampling_time_s"] for rb in robots)
        assert sim["prediction_plan_s"] == pytest.approx(b, rel=REL)
        errs = sim["errors"]["plan"]
        m = sim["completion_time_s"]["mean"]
        assert errs["relative"] == pytest.approx((b - m) / m, rel=1e-9)


def test_single_robot_plan_prediction_within_4_se(study):
    # r = 1: (b) is exact in expectation (Eq. D.12), so the simulated mean is within 4 SE of it
    _, _, doc = study
    sim = _entry(doc, 1)["simulation"]
    assert abs(sim["errors"]["plan"]["z"]) < 4.0


def test_csv_rows_equal_json(study):
    _, out, doc = study
    with (out / "run.csv").open() as fh:
        rows = {int(row["team"]): row for row in csv.DictReader(fh)}
    for r in (1, 2):
        sim = _entry(doc, r)["simulation"]
        assert float(rows[r]["sim_mean_s"]) == sim["completion_time_s"]["mean"]
        assert float(rows[r]["sim_p95_s"]) == sim["completion_time_s"]["p95"]
        assert float(rows[r]["prediction_plan_s"]) == sim["prediction_plan_s"]
        assert float(rows[r]["prediction_ceslv_s"]) == sim["prediction_ceslv_s"]
        assert rows[r]["traversability"] == "analytic"


def test_summary_tables(study):
    res, out, _ = study
    text = (out / "summary.md").read_text()
    assert "## Completion time: predictions against the simulation" in text
    assert "Crossing limits simulated: analytic" in text
    for r in (1, 2):
        tr = res.teams[r]
        row = next(line for line in text.splitlines() if line.startswith(f"| {r} | {tr.plan.planner} ("))
        assert f"| {fmt_hours(tr.stats.mean)} |" in row
        assert f"| {fmt_hours(tr.predictions.plan.time)} |" in row
    assert f"**team {res.best_team}**" in text


def test_each_team_reruns_alone_with_the_same_numbers(study):
    # team r's replicate i has the stream SeedSequence(seed, spawn_key=(r, i)), whatever else ran
    res, _, _ = study
    tr = res.teams[2]
    times, records = simulate_plan(MISSION, tr.design.design, tr.plan, replicates=5, seed=team_seed(SEED, 2),
                                   executor=SERIAL, progress=False)
    np.testing.assert_array_equal(times, tr.completion_times[:5])
    assert replicate_seed(team_seed(SEED, 2), 4).spawn_key == (2, 4)
    # the teams' streams differ: team 1 and team 2 do not share numbers
    assert not np.any(np.isin(res.teams[1].completion_times, tr.completion_times))


def test_explorer_reads_run_output(study):
    _, out, doc = study
    rs = load_results(out)
    assert rs.kind == "run"
    data = extract_page_data(build_page([out]).html)
    assert data["runs"][0]["data"]["teams"][0]["simulation"]["completion_time_s"]["mean"] == \
        doc["teams"][0]["simulation"]["completion_time_s"]["mean"]


def test_map_illustration_time_budget_is_enforced(study):
    # a budget far shorter than starting a child process: no result, a note, and the child is gone
    res, _, _ = study
    tr = res.teams[1]
    p = MissionParams(tr.plan, tr.design.design, MISSION, mode="map", window=2.0)
    run, note = map_illustration(p, replicate_seed(1, 0), 1e-3)
    assert run is None and "did not finish within 0.001 s" in note


def test_completion_stats_small_cases():
    s = CompletionStats.from_times([10.0, 12.0, 14.0])
    assert s.mean == 12.0 and s.std == 2.0  # hand calculation
    assert s.ci95_high - s.mean == pytest.approx(stats.t.ppf(0.975, 2) * 2.0 / math.sqrt(3), rel=REL)
    one = CompletionStats.from_times([5.0])
    assert one.mean == 5.0 and math.isnan(one.se) and math.isnan(one.ci95_low)
    # an unfinished replicate is counted with its reason and kept out of the statistics (never an infinite mean)
    failed = CompletionStats.from_times([1.0, 3.0, math.inf], statuses=["ok", "ok", "blocked"])
    assert failed.n_failed == 1 and failed.n_finished == 2 and failed.reasons == {"blocked": 1}
    assert failed.mean == 2.0 and failed.std == math.sqrt(2.0)  # (1 + 3)/2; sqrt(((1-2)^2 + (3-2)^2) / 1)
    assert failed.to_dict()["unfinished_reasons"] == {"blocked": 1} and failed.to_dict()["n_finished"] == 2
    # nothing finished: every statistic undefined (NaN -> null in run.json), not 0 and not inf
    none = CompletionStats.from_times([math.inf, math.inf], statuses=["diverged", "blocked"])
    assert not none.defined and none.n_failed == 2 and none.reasons == {"diverged": 1, "blocked": 1}
    assert all(math.isnan(v) for v in (none.mean, none.ci95_low, none.ci95_high, none.p5, none.p95))
    assert none.reasons_text() == "1 blocked, 1 diverged"
    with pytest.raises(RovsimError, match="no completion times"):
        CompletionStats.from_times([])


def test_teams_with_unfinished_replicates_are_never_the_best():
    class T:  # the part of TeamResult the rule reads
        def __init__(self, times, statuses):
            self.stats = CompletionStats.from_times(times, statuses)

    fast_but_unreliable = T([1.0, math.inf], ["ok", "blocked"])
    slow = T([5.0, 6.0], ["ok", "ok"])
    slower = T([7.0, 8.0], ["ok", "ok"])
    assert best_simulated_team({3: fast_but_unreliable, 4: slower, 5: slow}) == 5
    assert best_simulated_team({3: fast_but_unreliable}) is None
    assert best_simulated_team({}) is None


# ----------------------------------------------------------------------------
# Bad options
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("kw, msg", [
    (dict(replicates=0), "replicates=0 is not allowed: it must be an integer >= 1"),
    (dict(starts=1.5), "starts=1.5 is not allowed"),
    (dict(teams=(0, 3)), "teams=(0, 3) is not allowed: team sizes are integers >= 1"),
    (dict(teams=()), "teams=() is not allowed"),
    (dict(mode="real"), "mode='real' is not allowed; allowed: thesis, map"),
    (dict(planner="best"), "planner='best' is not allowed; allowed: makespan, natural, explicit"),
    (dict(traversability="magic"), "traversability='magic' is not allowed; allowed: analytic, physics"),
    (dict(map_window=float("nan")), "map_window=nan is not allowed"),
    (dict(map_seconds=0), "map_seconds=0 is not allowed: it must be a finite time > 0"),
    (dict(map_replicates=-1), "map_replicates=-1 is not allowed: it must be an integer >= 0"),
    (dict(map_teams=(0,)), "map_teams=(0,) is not allowed: team sizes are integers >= 1"),
])
def test_bad_run_options_are_named(kw, msg):
    with pytest.raises(RunError, match=msg.replace("(", r"\(").replace(")", r"\)")):
        RunOptions(**kw)


def test_run_refuses_to_overwrite_or_resume_nothing(study, tmp_path):
    _, out, _ = study
    with pytest.raises(RunError, match="already holds a rovsim run.*--resume"):
        run_study(MISSION, RunOptions(teams=(1,), replicates=2, starts=1), out=out, executor=SERIAL, progress=False)
    with pytest.raises(RunError, match="resume needs an output directory"):
        run_study(MISSION, RunOptions(teams=(1,), replicates=2, starts=1), out=None,
                  executor=ExecutorOptions(executor="serial", resume=True), progress=False)
    with pytest.raises(RunError, match="mission must be a rovsim.Mission"):
        run_study("mars_viking1", RunOptions(teams=(1,)), progress=False)
    with pytest.raises(RunError, match="traversability='pymunk' is not allowed"):
        team_traversability(None, MISSION, "pymunk")


@pytest.mark.parametrize("argv, msg", [
    (["--replicates", "0"], "0 is not allowed: it must be >= 1"),
    (["--teams", "eight"], "'eight'"),
    (["--traversability", "magic"], "invalid choice: 'magic'"),
    (["--mode", "real"], "invalid choice: 'real'"),
])
def test_cli_rejects_bad_arguments(capsys, argv, msg):
    with pytest.raises(SystemExit) as exc:
        main(["run", "mars_viking1", *argv])
    assert exc.value.code == 2
    assert msg in capsys.readouterr().err


def test_cli_reports_run_errors_without_traceback(capsys, study):
    _, out, _ = study
    assert main(["run", "mars_viking1", "--teams", "1", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "already holds a rovsim run" in err and "Traceback" not in err
    with pytest.raises(SystemExit) as e:
        main(["run", "mars_viking1", "--map-window", "-1 m", "--quiet"])
    assert e.value.code == 2 and "'-1 m': a length must be finite and > 0" in capsys.readouterr().err


# ----------------------------------------------------------------------------
# --traversability physics
# ----------------------------------------------------------------------------
def _physics_run(tmp_path):
    out = tmp_path / "phys"
    res = run_study(MISSION, RunOptions(teams=(2,), replicates=8, starts=1, seed=SEED, traversability="physics", map_replicates=0,
                                        figures=False), out=out, executor=SERIAL, progress=False)
    return res, out, json.loads((out / "run.json").read_text(encoding="utf-8"))


def _check_physics_run(res, out, doc, truth):
    tr = res.teams[2]
    sim = _entry(doc, 2)["simulation"]
    assert doc["run"]["options"]["traversability"] == "physics"
    assert sim["traversability"] == truth.to_dict()
    assert _entry(doc, 2)["design"]["theta_up"] == truth.theta_up  # slope limits stay the design's own
    # ESLV for those limits: Table 3.4 cut at them (the closed form of the traversal engine)
    assert sim["eslv_simulated_limits_m_s"] == pytest.approx(analytic_reference(tr.design.design, MISSION, truth).eslv,
                                                            rel=REL)
    b_star = max(rb["distance_m"] / sim["eslv_simulated_limits_m_s"] + rb["sampling_time_s"] for rb in sim["plan"]["robots"])
    assert sim["prediction_plan_simulated_limits_s"] == pytest.approx(b_star, rel=REL)
    # the replicates were driven with those limits: rerunning with them reproduces the stored times,
    # and the design's own limits give other numbers
    times, _ = simulate_plan(MISSION, tr.design.design, tr.plan, replicates=3, seed=team_seed(SEED, 2),
                             traversability=truth, executor=SERIAL, progress=False)
    np.testing.assert_array_equal(times, tr.completion_times[:3])
    own, _ = simulate_plan(MISSION, tr.design.design, tr.plan, replicates=3, seed=team_seed(SEED, 2),
                           executor=SERIAL, progress=False)
    assert not np.array_equal(own, times)
    text = (out / "summary.md").read_text()
    assert "Crossing limits simulated: physics" in text and "### Crossing limits simulated" in text


def test_physics_traversability_plumbing(tmp_path, monkeypatch):
    # the pymunk bisection costs seconds to a minute per design (the real one is the slow test below); here
    # physics_traversability is replaced by limits 3x the design's own bump, 0.5x its ditch, a 2h rock, so the
    # test checks what rovsim.study.run does with whatever the physics model returns
    from rovsim.physics import limits
    from rovsim.sim.traversability import Traversability

    made = {}

    def fake(design, mission, cache_dir=None, **kw):
        made["cache_dir"] = cache_dir
        made["t"] = Traversability(design.theta_up, design.theta_dn, 3 * design.h, 0.5 * design.L, 2 * design.h, "physics")
        return made["t"]

    monkeypatch.setattr(limits, "physics_traversability", fake)
    res, out, doc = _physics_run(tmp_path)
    assert made["cache_dir"] == str(out / "physics_limits")
    _check_physics_run(res, out, doc, made["t"])


@pytest.mark.slow
def test_physics_traversability_run(tmp_path):
    from rovsim.physics.limits import physics_traversability

    res, out, doc = _physics_run(tmp_path)
    truth = physics_traversability(res.teams[2].design.design, MISSION)
    assert truth.source == "physics" and truth.rock_limit is not None
    _check_physics_run(res, out, doc, truth)


# ----------------------------------------------------------------------------
# What the figures draw (matplotlib artists, found by their gid)
# ----------------------------------------------------------------------------
def _by_gid(fig, prefix):
    return [a for a in fig.findobj(lambda a: (a.get_gid() or "").startswith(prefix))]


def test_mission_map_draws_every_robots_route_in_its_own_colour(study):
    from matplotlib.colors import to_hex

    from rovsim.report.run import figure_mission_map

    res, out, _ = study
    for r in (1, 2):
        tr = res.teams[r]
        fig = figure_mission_map(tr, MISSION)
        routes = _by_gid(fig, "route-robot-")
        assert len(routes) == sum(1 for rp in tr.plan.robots if rp.stops) == r
        assert len({to_hex(line.get_color()) for line in routes}) == len(routes)  # one colour per robot
        for line, rp in zip(routes, tr.plan.robots):
            xy = np.column_stack(line.get_data())
            # the plan's waypoints, shifted sideways by at most half the drawing offset (3 % of the mission radius,
            # 1.2 km here) per robot sharing the path: 2 robots at most here
            np.testing.assert_allclose(xy, rp.waypoints(), atol=0.03 * 1200.0)
            assert f"robot {rp.robot}: path" in line.get_label()
        assert len(_by_gid(fig, "path-")) == MISSION.tasks.n_paths
        sites = _by_gid(fig, "sites")[0]
        assert len(sites.get_xdata()) == MISSION.tasks.n_paths * MISSION.tasks.sites_per_path
    assert (out / f"mission_map_team_{res.best_team:02d}.png").is_file()


def test_completion_figure_marks_the_best_team_zooms_and_keeps_the_legend_off_the_data(study):
    from rovsim.report.run import figure_completion_vs_team

    res, _, _ = study
    fig = figure_completion_vs_team(res)
    stars = _by_gid(fig, "best-team")
    assert len(stars) == 2  # in the full panel and in the zoomed one
    b = res.recommendation.team  # the run leads with map fidelity: the star is its recommendation, at its mean
    assert b is not None and b == res.headline_team
    for star in stars:
        assert list(star.get_xdata()) == [b]
        assert star.get_ydata()[0] == res.fidelity[b].mean / 3600
    # every team's map-fidelity point (all reach the threshold on this sparse ground), in both panels
    from matplotlib.lines import Line2D

    pts = [c for c in _by_gid(fig, "fidelity") if c.get_gid() == "fidelity" and isinstance(c, Line2D)
           and c.get_marker() == "D"]
    assert len(pts) == 2 and all(sorted(p.get_xdata()) == [1, 2] for p in pts)
    for p in pts:
        assert sorted(p.get_ydata()) == sorted(res.fidelity[r].mean / 3600 for r in (1, 2))
    # one box (distribution) per team in each panel
    assert sorted(b.get_gid() for b in _by_gid(fig, "box-team-")) == sorted([f"box-team-{r}" for r in (1, 2)] * 2)
    fig.canvas.draw()
    legend = fig.legends[0].get_window_extent()
    for ax in fig.axes:
        assert legend.y1 <= ax.get_window_extent().y0  # below every panel, not on the data


def test_gantt_rows_name_the_path_and_sites_of_each_robot(study):
    from rovsim.report.run import figure_gantt, route_words

    res, _, _ = study
    b = res.best_team
    fig = figure_gantt(res.timeline, plan=res.teams[b].plan)
    ticks = [t.get_text() for t in fig.axes[0].get_yticklabels()]
    assert ticks == [f"robot {rp.robot}: {route_words(rp)}" for rp in res.teams[b].plan.robots]
    # a robot serving sites 0, 1 and 2 of path 1 reads "path 1 sites 0–2"
    assert all("path" in t and "site" in t for t in ticks)
    assert "simulated mission" in fig.axes[0].get_title()


def test_route_words_by_hand():
    from rovsim.planning.plan import RobotPlan, Site, Stop
    from rovsim.report.run import route_words

    sites = [Site(2, i, 0.0, 0.0, 2, 600.0) for i in range(5)]
    rp = RobotPlan(0, tuple(Stop(sites[i], 2) for i in (0, 1, 2, 4)), (0.0, 0.0))
    assert route_words(rp) == "path 2 sites 0–2, 4"
    assert route_words(RobotPlan(1, (Stop(sites[3], 1),), (0.0, 0.0))) == "path 2 site 3 (part of the samples)"
    assert route_words(RobotPlan(2, (), (0.0, 0.0))) == "idle"


def test_unfinished_replicates_are_reported_as_such(study, tmp_path):
    import dataclasses

    from rovsim.report.run import figure_completion_vs_team, write_summary

    res, _, _ = study
    # team 1 as if 3 of its replicates had been blocked: reported with count and reason, never the best
    t1 = res.teams[1]
    times = t1.completion_times.copy()
    times[:3] = math.inf
    st = CompletionStats.from_times(times, ["blocked"] * 3 + ["ok"] * (len(times) - 3))
    teams = {**res.teams, 1: dataclasses.replace(t1, stats=st, completion_times=times)}
    fake = dataclasses.replace(res, teams=teams, best_team=best_simulated_team(teams))
    assert fake.best_team == 2
    write_summary(fake, tmp_path / "summary.md")
    text = (tmp_path / "summary.md").read_text()
    assert f"team 1: 3 of {N} replicates did not finish (3 blocked)" in text
    row = next(line for line in text.splitlines() if line.startswith(f"| 1 | {t1.plan.planner} ("))
    assert f"| {N - 3} of {N} (3 blocked) |" in row
    assert _by_gid(figure_completion_vs_team(fake), "unfinished")
    doc = fake.to_dict()
    assert doc["unfinished_teams"] == {"1": {"n_unfinished": 3, "n": N, "reasons": {"blocked": 3}}}
    # nothing finished anywhere: undefined, no best team
    none = CompletionStats.from_times([math.inf] * 4, ["diverged"] * 4)
    teams = {r: dataclasses.replace(t, stats=none) for r, t in res.teams.items()}
    fake = dataclasses.replace(res, teams=teams, best_team=best_simulated_team(teams))
    assert fake.best_team is None and fake.any_finished  # map fidelity finished: something did
    fake = dataclasses.replace(fake, fidelity={}, recommendation=None)  # and without it, nothing
    assert not fake.any_finished
    write_summary(fake, tmp_path / "none.md")
    text = (tmp_path / "none.md").read_text()
    assert "**No replicate of any team finished**" in text
    row = next(line for line in text.splitlines() if line.startswith(f"| 2 | {res.teams[2].plan.planner} ("))
    assert "| undefined | undefined | undefined | 0 of 4 (4 diverged) |" in row


def test_cli_says_so_and_exits_3_when_nothing_finished(capsys, tmp_path, monkeypatch):
    # every replicate "blocked": the record of an unfinished mission (a status and no time)
    import rovsim.study.main_job as main_job
    from rovsim.analysis.record import ReplicateRecord

    def blocked(mission, design, plan, *, replicates, **kw):
        recs = [ReplicateRecord("blocked", None, 1, 10.0) for _ in range(replicates)]
        return np.full(replicates, math.nan), recs

    monkeypatch.setattr(main_job, "simulate_plan", blocked)
    out = tmp_path / "blocked"
    rc = main(["run", "mars_viking1", "--set", "tasks.n_paths=2", "--set", "tasks.sites_per_path=3", "--teams", "1,2",
               "--starts", "1", "--replicates", "3", "--segments", "0", "--executor", "serial", "--no-figures", "--quiet",
               "--out", str(out)])
    assert rc == 3
    text = capsys.readouterr().out
    assert "no replicate of any team finished: every simulated completion time is undefined" in text
    row = next(line for line in text.splitlines() if line.strip().startswith("1 "))
    assert "undefined" in row and "0/3 (3 blocked with no certificate recorded)" in row
    doc = json.loads((out / "run.json").read_text())
    assert doc["best_team_simulated"] is None and doc["best_team_ceslv"] in (1, 2)
    assert doc["unfinished_teams"]["1"] == {"n_unfinished": 3, "n": 3, "reasons": {"blocked": 3}}
    assert _entry(doc, 1)["simulation"]["completion_time_s"]["mean"] is None  # undefined, not 0 or inf
    assert "**No replicate of any team finished**" in (out / "summary.md").read_text()
    # --json prints run.json itself on standard output (same exit status)
    rc = main(["run", "mars_viking1", "--set", "tasks.n_paths=2", "--set", "tasks.sites_per_path=3", "--teams", "1",
               "--starts", "1", "--replicates", "2", "--executor", "serial", "--no-figures", "--out", str(tmp_path / "j"),
               "--json"])
    cap = capsys.readouterr()
    assert rc == 3 and json.loads(cap.out) == json.loads((tmp_path / "j" / "run.json").read_text())
    assert "no replicate of any team finished" in cap.err


def test_cli_map_mode_defaults_to_the_map_replicate_count(tmp_path):
    from rovsim.study.run import MAP_MODE_REPLICATES

    out = tmp_path / "m"
    rc = main(["run", "mars_viking1", "--set", "tasks.n_paths=1", "--set", "tasks.sites_per_path=1",
               "--set", 'tasks.first_site_distance="20 m"', "--set", 'terrain.bump_L="0.05 1/m^2"',
               "--set", 'terrain.ditch_L="0.05 1/m^2"', "--teams", "1", "--mode", "map", "--starts", "1",
               "--no-figures", "--executor", "serial", "--quiet", "--out", str(out)])
    assert rc == 0
    doc = json.loads((out / "run.json").read_text())
    assert doc["run"]["options"]["mode"] == "map" and doc["run"]["options"]["replicates"] == MAP_MODE_REPLICATES
    assert _entry(doc, 1)["simulation"]["replicates"] == MAP_MODE_REPLICATES
    assert doc["map_comparison_teams"] == {}  # the simulation is map mode already: no second map-mode run


def test_run_json_and_the_returned_result_agree(study):
    # the report's own wall time is in both: run.json is written again once it is known
    import dataclasses

    from rovsim.io.jsonout import dumps

    res, out, doc = study
    assert "report" in res.seconds and doc["run"]["seconds"] == pytest.approx(res.seconds, rel=0, abs=0)
    assert json.loads(dumps(res.to_dict(), indent=1)) == doc
    assert dataclasses.is_dataclass(res)
    # the map figure's data comes with the result (computed by the study), and is what map_team_XX.json holds
    if res.map_window is not None:
        assert json.loads((out / f"map_team_{res.best_team:02d}.json").read_text()) == json.loads(dumps(res.map_window))
