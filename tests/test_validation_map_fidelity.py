"""Smoke test of validation/map_fidelity_vs_missions.py --quick: the files it writes and the consistency of their numbers."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from _script_loader import load_module

SCRIPT = Path(__file__).resolve().parents[1] / "validation" / "map_fidelity_vs_missions.py"


def test_quick_run_writes_the_comparison_table_and_figure(tmp_path):
    mod = load_module(SCRIPT)
    out = tmp_path / "mf"
    assert mod.main([str(out), "--quick"]) == 0
    doc = json.loads((out / "map_fidelity_vs_missions.json").read_text())
    assert doc["quick"] and doc["teams"] == list(mod.QUICK_TEAMS) and doc["replicates"] == 2 and doc["segments"] == 8
    assert len(doc["results"]) == 1
    res = doc["results"][0]
    ms, mo, seg = res["missions"]["completion_time_s"], res["model"], res["segments"]
    assert ms["n"] == 2 and mo["n_missions"] == doc["missions"] and seg["n"] == 8
    assert sum(seg["counts"].values()) == 8 and len(seg["verdict_words"]) == 8
    assert sum(mo["statuses"].values()) == mo["n_missions"]
    pc = mo["p_complete"]
    assert pc["n_needed"] == mo["n_draws"] and pc["n_sampled"] == 8
    assert pc["p_complete_ci95"][0] <= pc["p_complete"] <= pc["p_complete_ci95"][1]
    if mo["mean_s"] is not None:
        assert mo["ci95_s"][0] <= mo["mean_s"] <= mo["ci95_s"][1]
        assert mo["mean_s"] >= res["plan"]["max_distance_m"] / 10.0  # at most 10 m/s: a time, not a speed
    if ms["mean"] is not None and mo["mean_s"] is not None:
        c = res["comparison"]
        assert math.isclose(c["difference_s"], mo["mean_s"] - ms["mean"], rel_tol=1e-12)
    with open(out / "map_fidelity_vs_missions.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 1 and tuple(rows[0]) == mod.CSV_FIELDS and rows[0]["team"] == "12"
    assert (out / "map_fidelity_vs_missions.png").stat().st_size > 0
