"""Smoke test of validation/leg_verdicts.py --quick: the files it writes and the consistency of their numbers."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from _script_loader import load_module

SCRIPT = Path(__file__).resolve().parents[1] / "validation" / "leg_verdicts.py"


def test_quick_run_writes_verdicts_table_and_figure(tmp_path):
    mod = load_module(SCRIPT)
    out = tmp_path / "lv"
    assert mod.main([str(out), "--quick"]) == 0
    doc = json.loads((out / "leg_verdicts.json").read_text())
    assert doc["legs"] == 2 and doc["length_m"] == 60.0 and doc["teams"] == list(mod.QUICK_TEAMS)
    rows = doc["legs_detail"]
    assert len(rows) == len(doc["teams"]) * doc["legs"] * len(mod.POLICIES)
    for r in rows:
        assert r["verdict"] in ("ok", "blocked", "unresolved")
        assert r["n_attempts"] == len(r["attempts"]) >= 1 and r["wall_s"] > 0
        if r["policy"] == "w25_fail":  # no widening: every attempt in the initial corridor
            assert r["corridor_m"] == 25.0 and all(a["corridor_m"] == 25.0 for a in r["attempts"])
        else:
            assert 25.0 <= r["corridor_m"] <= 100.0
        if r["verdict"] == "ok":
            assert r["eslv_m_s"] == r["straight_m"] / r["time_s"] and r["cert_kind"] == ""
        else:
            assert r["eslv_m_s"] is None
        if r["verdict"] == "blocked":
            assert r["cert_kind"] and r["cert_members"] == len(r["cert_chain"]) >= 1
    for team, per in doc["summary"].items():
        for pol, s in per.items():
            mine = [r for r in rows if str(r["team"]) == team and r["policy"] == pol]
            assert sum(s["counts"].values()) == doc["legs"]
            for v, n in s["counts"].items():
                assert sum(s["w_needed_m"][v].values()) == n == sum(r["verdict"] == v for r in mine)
            assert s["max_over_median"] >= 1.0 and s["median_wall_s"] > 0
            assert s["eslv"]["n"] == s["counts"]["ok"]
            assert all(x["ratio_to_median"] > mod.SLOW_FACTOR for x in s["slow_legs"])
    with open(out / "leg_verdicts.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == len(rows) and set(mod.CSV_FIELDS) <= set(table[0])
    assert (out / "leg_verdicts.png").stat().st_size > 0


def test_a_leg_past_its_time_limit_is_recorded_as_timeout(mission, table43):
    mod = load_module(SCRIPT)
    from rovsim.runtime.seeds import replicate_seeds

    rec, res = mod.run_leg_limited(table43, mission, 400.0, replicate_seeds(0, 1)[0], "widen_100", 1e-3)
    assert res is None and rec["verdict"] == "timeout" and rec["wall_s"] == 1e-3 and rec["eslv_m_s"] is None
    s = mod.team_summary([dict(rec, leg=0)], [res], 1.0)
    assert s["counts"]["timeout"] == 1 and s["w_needed_m"]["timeout"] == {"unknown": 1} and s["eslv"]["n_not_ok"] == 1
