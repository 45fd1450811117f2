"""Smoke test of validation/case_study.py on its --quick configuration (r = 12, one start).

The full run stays outside CI (docs/optimizer.md gives its numbers).  Here the
script must finish, write every file it promises, cover every comparison point
of the optimizer, and carry the same numbers in its JSON as the model gives
(the Table 4.3 CESLV, re-evaluated independently).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from _script_loader import load_module

from rovsim import evaluate

SCRIPT = Path(__file__).resolve().parents[1] / "validation" / "case_study.py"


def _load():
    return load_module(SCRIPT)


def test_case_study_quick(tmp_path, mission, table43):
    out = tmp_path / "cs"
    assert _load().run([str(out), "--quick", "--quiet"]) == 0
    md = (out / "case_study.md").read_text()
    for heading in ("Best team", "trend shift between 8 and 9", "Table 4.3", "Mass budget ±25 %",
                    "Robustness to slope σ and the bump parameters", "Dependence on k and t*", "Global sensitivity"):
        assert heading in md, heading
    assert "7.923" in md and "7.95" in md
    doc = json.loads((out / "case_study.json").read_text())
    assert doc["schema"] == "rovsim.case_study/1" and doc["options"]["quick"] is True
    e43 = evaluate(table43, mission, team=12)
    assert doc["table43"]["ceslv_12_m_s"] == pytest.approx(e43.ceslv, rel=1e-12)
    # The optimum started from Table 4.3 can only be better than Table 4.3 itself.
    assert doc["table43"]["optimum_12_with_table43_warm_start_m_s"] >= e43.ceslv
    # Calibration: each reported (k, t*) pair gives the thesis's 7.923 m/s for Table 4.3 (brentq, xtol 1e-9 s).
    for row in doc["delays"]["calibration"]["t_star_for_k"]:
        if row["t_star_s"] is not None:
            m = mission.replace(**{"delays.k_slope": row["k"], "delays.t_star_bump": row["t_star_s"],
                                   "delays.t_star_ditch": row["t_star_s"]})
            assert evaluate(table43, m, team=12).ceslv == pytest.approx(7.923, rel=1e-6)
    assert len(doc["delays"]["variants"]) == 2
    for f in ("tradespace/tradespace.json", "tradespace/tradespace.csv", "tradespace/fig_4_4_ceslv.png",
              "sensitivity/sensitivity_oat.csv", "sensitivity/fig_4_7_sensitivity.png", "fig_delay_parameters.png"):
        assert (out / f).stat().st_size > 0, f
