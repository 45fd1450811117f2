"""Smoke test of validation/team_size_study.py (the §4.2 team-size question) on its --quick configuration.

The full run stays outside CI (docs/mission-simulator.md gives its numbers).  Here:
the script runs end to end, writes its CSV/JSON/figure/summary, and its
trend sentence is the verdict function of its own verdicts; the verdict
functions are checked on crafted numbers (a hand-computed CI of a difference,
and each case of the thesis's sampling-time claim).
"""

from __future__ import annotations

import csv
import json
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
    # the sampling time enters the missions: with 10 min per sample every team and planner takes longer than with 1
    # (the common random numbers make the travel part of the same plan identical, so only sampling differs)
    for r in doc["rows"]:
        if r["sample_time_min"] == 10.0:
            short = next(x for x in doc["rows"] if x["sample_time_min"] == 1.0 and x["planner"] == r["planner"]
                         and x["team"] == r["team"])
            assert r["sim_mean_s"] > short["sim_mean_s"]
    # the summary's trend line is the verdict function applied to this run's verdicts
    text = (out / "summary.md").read_text()
    for planner in mod.PLANNERS:
        assert f"- {planner} plans: " + mod.trend_verdict([v for v in doc["verdicts"] if v["planner"] == planner]) in text
    assert text in capsys.readouterr().out


def test_difference_of_two_means_by_hand():
    from types import SimpleNamespace as NS

    mod = _load()
    # a - b = 10 h - 9 h = 3600 s; SE = hypot(0.3 h, 0.4 h) = 0.5 h = 1800 s; 95 %: 3600 ± 1.96 x 1800 = [72, 7128] s
    d, lo, hi = mod._difference(NS(mean=36000.0, se=1080.0), NS(mean=32400.0, se=1440.0))
    assert (d, lo, hi) == pytest.approx((3600.0, 72.0, 7128.0), rel=1e-12)


def _verdicts(fastest, diffs=None):
    """Crafted verdicts of one planner: fastest team per sampling time, and 11 - 12 differences' 'faster' fields."""
    out = []
    for k, (T, r) in enumerate(fastest):
        v = {"sample_time_min": T, "planner": "natural", "fastest_team": r}
        if diffs is not None:
            v["diff_11_minus_12_s"] = {"mean": 0.0, "ci95_low": 0.0, "ci95_high": 0.0, "faster": diffs[k]}
        out.append(v)
    return out


def test_trend_verdict_changes_with_the_numbers():
    mod = _load()
    # a constant answer tests nothing (the old summary counted it as "consistent with the thesis")
    assert "neither supports nor tests" in mod.trend_verdict(_verdicts([(1, 12), (10, 12), (60, 12)], [12, 12, 12]))
    assert "contradicts the claim" in mod.trend_verdict(_verdicts([(1, 12), (60, 11)], [None, 11]))
    # grows 11 -> 12 and team 11 is significantly faster at 1 min: supported
    assert "significantly: consistent" in mod.trend_verdict(_verdicts([(1, 11), (60, 12)], [11, None]))
    # grows, but no difference is significant: not evidence
    assert "not evidence for it" in mod.trend_verdict(_verdicts([(1, 11), (60, 12)], [None, None]))
    assert "not tested" in mod.trend_verdict(_verdicts([(10, 12)]))
    # unsorted input is read in order of sampling time
    assert "1 min → 11, 60 min → 12" in mod.trend_verdict(_verdicts([(60, 12), (1, 11)], [None, 11])[::-1])


def test_bad_arguments_exit_2(capsys):
    mod = _load()
    with pytest.raises(SystemExit) as exc:
        mod.main(["/tmp/unused", "--sample-times", "ten"])
    assert exc.value.code == 2
    assert "sampling times in minutes" in capsys.readouterr().err
