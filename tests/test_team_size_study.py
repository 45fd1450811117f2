"""Smoke test of validation/team_size_study.py (the §4.2 team-size question) on its --quick configuration.

The full run stays outside CI (docs/mission-simulator.md gives its numbers).  Here:
the script runs end to end, writes its CSV/JSON/figure/summary, and its
verdicts follow from its own rows (fastest team = lowest mean; the 11 − 12
difference and its CI recomputed from the two rows' means and SEs).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest
from _script_loader import load_module

SCRIPT = Path(__file__).resolve().parents[1] / "validation" / "team_size_study.py"


def _load():
    return load_module(SCRIPT)


def test_quick_run(tmp_path, capsys):
    mod = _load()
    out = tmp_path / "tss"
    assert mod.main([str(out), "--quick", "--replicates", "3", "--executor", "serial", "--quiet"]) == 0
    for name in ("team_size_study.csv", "team_size_study.json", "team_size_study.png", "summary.md"):
        assert (out / name).is_file(), name
    doc = json.loads((out / "team_size_study.json").read_text())
    assert doc["schema"] == "rovsim.team_size_study/1"
    with (out / "team_size_study.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    # 2 sampling times x 2 planners x teams 11, 12
    assert len(rows) == len(doc["rows"]) == 8
    assert {float(r["sample_time_min"]) for r in rows} == {1.0, 10.0}
    for v in doc["verdicts"]:
        here = [r for r in doc["rows"] if r["sample_time_min"] == v["sample_time_min"] and r["planner"] == v["planner"]]
        assert v["fastest_team"] == min(here, key=lambda r: r["sim_mean_s"])["team"]
        a, b = (next(r for r in here if r["team"] == t) for t in (11, 12))
        d = v["diff_11_minus_12_s"]
        assert d["mean"] == pytest.approx(a["sim_mean_s"] - b["sim_mean_s"], rel=1e-12)
        half = 1.96 * math.hypot(a["sim_se_s"], b["sim_se_s"])  # normal CI of a difference of independent means
        assert d["ci95_high"] - d["mean"] == pytest.approx(half, rel=1e-9)
    # the sampling time enters the missions: with 10 min per sample every team and planner takes longer than with 1
    # (the common random numbers make the travel part of the same plan identical, so only sampling differs)
    for r in doc["rows"]:
        if r["sample_time_min"] == 10.0:
            short = next(x for x in doc["rows"] if x["sample_time_min"] == 1.0 and x["planner"] == r["planner"]
                         and x["team"] == r["team"])
            assert r["sim_mean_s"] > short["sim_mean_s"]
    assert "## Verdicts" in (out / "summary.md").read_text()
    assert "fastest team" in capsys.readouterr().out


def test_bad_arguments_exit_2(capsys):
    mod = _load()
    with pytest.raises(SystemExit) as exc:
        mod.main(["/tmp/unused", "--sample-times", "ten"])
    assert exc.value.code == 2
    assert "write sampling times in minutes" in capsys.readouterr().err
