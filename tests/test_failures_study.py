"""Smoke test of validation/failures_study.py on a shrunken mission (2 sites per path).

The full study stays outside CI (docs/failures.md gives its numbers).  Here: the
script runs end to end, writes its files, and its verdicts follow from its own
rows (best team = arg-best of the rows' values; the no-replanning baseline never
beats re-planning; factor 0 completes every mission).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from _script_loader import load_module

SCRIPT = Path(__file__).resolve().parents[1] / "validation" / "failures_study.py"


def test_quick_run(tmp_path, capsys):
    mod = load_module(SCRIPT)
    out = tmp_path / "fs"
    argv = [str(out), "--quick", "--teams", "2,3", "--factors", "0,1,8", "--margins", "0.5", "--replicates", "4",
            "--sites-per-path", "2", "--executor", "serial", "--quiet"]
    assert mod.main(argv) == 0
    for name in ("failures_study.csv", "failures_study.json", "best_team_vs_failure_rate.png", "completion_cdf.png",
                 "summary.md"):
        assert (out / name).is_file(), name
    doc = json.loads((out / "failures_study.json").read_text())
    assert doc["schema"] == "rovsim.failures_study/1"
    rows = doc["rows"]
    with (out / "failures_study.csv").open() as fh:
        assert len([r for r in csv.DictReader(fh) if r["kind"] == "sweep"]) == len(rows) == 3 * 2
    for r in rows:
        if r["factor"] == 0.0:
            assert r["p_complete"] == 1.0 and r["robots_lost"] == 0.0
        assert r["p_complete"] >= r["nr_p_complete"]
        assert r["samples_by_deadline"] >= r["nr_samples_by_deadline"]
    for f, best in doc["best"].items():
        here = [r for r in rows if r["factor"] == float(f)]
        b = best["samples_by_deadline"]
        if b and not b["all_equal"]:
            assert b["team"] == max(here, key=lambda r: (r["samples_by_deadline"], -r["team"]))["team"]
        b = best["time_completed"]
        if b:
            done = [r for r in here if math.isfinite(r["time_mean_s"])]
            assert b["team"] == min(done, key=lambda r: (r["time_mean_s"], r["team"]))["team"]
    text = (out / "summary.md").read_text()
    assert "## Best team size against the failure rate" in text and "inf" not in text and "∞" not in text
    assert "factor 0: best team" in capsys.readouterr().out
