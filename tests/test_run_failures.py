"""`rovsim run` with failures (rovsim/study/main_job.py, rovsim/analysis/reliability.py, rovsim/report/failures_section.py).

One small run with failures is made once per module (two 1.2-km paths,
teams 1 and 2, sparse ground as in tests/test_run.py).  Truths: the
statistics in run.json and summary.md recomputed from the stored replicates
(the store's CSV, not our summary code), the best team under each objective
recomputed from those, and the honesty rules (no infinite or zero time for an
incomplete mission).
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from rovsim.cli import main
from rovsim.io.mission import MISSIONS_DIR, load_mission
from rovsim.runtime.parallel import ExecutorOptions
from rovsim.study.run import RunOptions, run_study

BASE = load_mission(MISSIONS_DIR / "mars_viking1_failures.toml")
# rates raised so that a 1.2 km, ~5 h mission fails often enough to measure with 30 replicates
MISSION = BASE.replace(**{"tasks.n_paths": 2, "tasks.sites_per_path": 3, "terrain.bump_L": 0.05, "terrain.ditch_L": 0.05,
                          "terrain.slope_sigma": math.radians(10.0),
                          "reliability.failure_rate_time": 0.1 / 3600.0, "reliability.failure_rate_distance": 2e-4,
                          "reliability.deadline": 4.0 * 3600.0})
N = 30
SERIAL = ExecutorOptions(executor="serial", progress=False)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("runf") / "out"
    res = run_study(MISSION, RunOptions(teams=(1, 2), replicates=N, starts=1, seed=4, map_window=1.0, map_seconds=20.0,
                                        map_replicates=2),
                    out=out, executor=SERIAL, progress=False)
    return res, out, json.loads((out / "run.json").read_text(encoding="utf-8"))


def _stored(out, r):
    with (out / "sim" / f"team_{r:02d}" / "replicates.csv").open() as fh:
        return list(csv.DictReader(fh))


def test_statistics_follow_from_the_stored_replicates(study):
    res, out, doc = study
    for r in (1, 2):
        rows = _stored(out, r)
        assert len(rows) == N
        done = np.array([int(x["status_code"]) == 0 for x in rows], bool)
        rel = next(t for t in doc["teams"] if t["team"] == r)["simulation"]["reliability"]
        p = done.mean()
        assert rel["p_complete"] == pytest.approx(p, rel=1e-12)
        assert rel["p_complete_se"] == pytest.approx(math.sqrt(p * (1 - p) / N), rel=1e-12)
        t = np.array([float(x["mission_time_s"]) for x in rows])
        assert np.all(np.isnan(t[~done])) and np.all(np.isfinite(t[done]) & (t[done] > 0))
        if done.any():
            assert rel["time_mean"] == pytest.approx(t[done].mean(), rel=1e-12)
        byd = np.array([int(x["samples_by_deadline"]) for x in rows])
        assert rel["samples_by_deadline_mean"] == pytest.approx(byd.mean(), rel=1e-12)
        taken = np.array([int(x["samples_taken"]) for x in rows])
        assert np.all(taken >= np.array([int(x["nr_samples_taken"]) for x in rows]))
        # the prediction table's (c): mean over the completed replicates, failed = incomplete ones
        s = res.teams[r].stats
        assert s.n == N and s.n_failed == int((~done).sum())


def test_best_teams_and_summary(study):
    res, out, doc = study
    text = (out / "summary.md").read_text()
    assert "## Failures" in text and "∞" not in text and "inf" not in text.replace("information", "")
    vals = {}
    for r in (1, 2):
        rows = _stored(out, r)
        vals[r] = np.mean([int(x["samples_by_deadline"]) for x in rows])
    best = max(vals, key=lambda r: (vals[r], -r))
    if vals[1] != vals[2]:
        assert f"most samples expected by the deadline: **team {best}**" in text
    pc = {r: np.mean([int(x["complete_by_deadline"]) for x in _stored(out, r)]) for r in (1, 2)}
    assert res.best_team == max(pc, key=lambda r: (pc[r], -r)) or pc[1] == pc[2]
    for name in ("completion_cdf.png", "reliability_vs_team.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_prints_completion_probability(tmp_path, capsys):
    out = tmp_path / "cli"
    argv = ["run", str(MISSIONS_DIR / "mars_viking1_failures.toml"), "--teams", "2", "--replicates", "3", "--starts", "1",
            "--no-figures", "--executor", "serial", "--quiet", "--out", str(out), "--map-replicates", "0",
            "--set", "tasks.n_paths=2", "--set", "tasks.sites_per_path=2", "--set", "terrain.bump_L=\"0.05 1/m^2\"",
            "--set", "terrain.ditch_L=\"0.05 1/m^2\""]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "P(complete)" in printed and "nan" not in printed


def test_map_comparison_with_failures_counts_incomplete_missions(study):
    # map mode with failures (the executor with failures, on a shared map): a mission that did not complete is NaN
    # in the store, with its status ("incomplete" or "failed": no robot survived) counted in the statistics; the
    # completed ones give the mean, recomputed here from the store
    res, out, doc = study
    assert res.map_comparison
    for r, c in res.map_comparison.items():
        with (out / "sim_map" / f"team_{r:02d}" / "replicates.csv").open() as fh:
            rows = list(csv.DictReader(fh))
        x = np.array([float(row["mission_time_s"]) for row in rows])
        why = {4: "failed", 5: "incomplete"}
        truth = {}
        for row in rows:
            if int(row["status_code"]) != 0:
                truth[why[int(row["status_code"])]] = truth.get(why[int(row["status_code"])], 0) + 1
        assert x.size == c.stats.n == 2
        done = x[np.isfinite(x)]
        assert c.stats.n_finished == done.size
        assert c.stats.reasons == truth and sum(truth.values()) == x.size - done.size
        ct = next(t for t in doc["teams"] if t["team"] == r)["map_simulation"]["completion_time_s"]
        if done.size:
            assert ct["mean"] == pytest.approx(done.mean(), rel=1e-12)
        else:
            assert ct["mean"] is None
