"""Smoke test of validation/eslv_vs_map.py on a tiny configuration, and its covering number by hand."""

from __future__ import annotations

import json
import math
from pathlib import Path

from _script_loader import load_module

SCRIPT = Path(__file__).resolve().parents[1] / "validation" / "eslv_vs_map.py"


def test_tiny_run_writes_numbers_figure_and_computed_summary(tmp_path):
    mod = load_module(SCRIPT)
    out = tmp_path / "evm"
    assert mod.main([str(out), "--quick", "--densities", "0.25", "--leg", "15", "--replicates", "2"]) == 0
    data = json.loads((out / "eslv_vs_map.json").read_text())
    rows = data["rows"]
    assert {r["knowledge"] for r in rows} == {"full", "sensing"} and all(r["L"] == 0.25 for r in rows)
    for r in rows:
        # covering number: expected value L_keepout π E[R²] with R = (y + w)/2, y > y* exponential (hand
        # integral below); over a 50 m x 20 m window it is a Poisson sum, so a factor 3 either side is ample
        assert 0.0 <= r["covering_number"] < 1.0
        if r["eslv_sim"] is not None:
            assert r["ratio"] == r["eslv_sim"] / r["eslv_analytic"]
        # a map-mode leg is ok, blocked (certified) or unresolved: the three counts add up to the replicates
        assert r["n_ok"] + r["blocked"] + r["unresolved"] == r["n"]
    assert (out / "eslv_vs_map.png").stat().st_size > 0
    text = (out / "summary.md").read_text()
    for r in rows:  # every row's numbers are in the table
        assert f"{r['eslv_analytic']:.3f}" in text


def test_covering_number_matches_the_poisson_expectation(mission, table43):
    mod = load_module(SCRIPT)
    m = mission.replace(**{"terrain.bump_L": 2.0, "terrain.ditch_L": 2.0})
    s = m.terrain.bump_s
    w = table43.C + 2 * table43.b_w
    # rocks above h (ditches above L) with diameter y = y* + Exp(s): E[R²] = E[((y + w)/2)²]
    #   = ((y* + w)/2)² + (y* + w)/(2 s) + 1/(2 s²)  (mean 1/s, variance 1/s² of the excess, halved)
    expect = 0.0
    for ystar in (table43.h, table43.L):
        a = 0.5 * (ystar + w)
        ER2 = a * a + a / s + 0.5 / (s * s)
        expect += 2.0 * math.exp(-s * ystar) * math.pi * ER2
    got = [mod.covering_number(table43, m, seed, 0.0) for seed in range(12)]
    mean = sum(got) / len(got)
    # 12 windows of 1000 m²: about 12 x 1000 x 0.27 = 3200 keep-out discs; 10 % covers the Poisson spread
    assert abs(mean - expect) < 0.1 * expect, (mean, expect)
