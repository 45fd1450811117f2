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
    # the thesis's numbers are quoted and the comparison is computed: the Table 4.3 CESLV and its difference from 7.923 m/s
    e43_md = evaluate(table43, mission, team=12)
    assert f"{e43_md.ceslv:.3f} m/s (thesis 7.923, {100 * (e43_md.ceslv / 7.923 - 1):+.1f} %)" in md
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


# ----------------------------------------------------------------------------
# The prose follows the numbers: each verdict function on crafted results
# ----------------------------------------------------------------------------
def test_optimum_and_warm_start_verdicts_follow_the_numbers():
    cs = _load()
    assert "is not the optimum" in cs.optimum_sentence(7.90, 7.95) and "+0.63 %" in cs.optimum_sentence(7.90, 7.95)  # 7.95/7.90 - 1
    assert "does not improve" in cs.optimum_sentence(7.90, 7.90) and "local optimum" in cs.optimum_sentence(7.90, 7.90)
    assert "did not converge" in cs.optimum_sentence(7.90, 7.80)
    assert "+0.63 % over" in cs.warm_start_sentence(7.90, 7.95, "warm 0", True)
    assert "no improvement" in cs.warm_start_sentence(7.90, 7.90, "warm 0", True)
    assert "below the Table 4.3 design" in cs.warm_start_sentence(7.90, 7.80, "warm 0", True)
    assert "itself infeasible" in cs.warm_start_sentence(7.90, 7.95, "warm 0", False)


def test_mass_and_budget_verdicts_follow_the_numbers():
    cs = _load()
    assert "reproduce them" in cs.masses_sentence(0.49) and "do not reproduce" not in cs.masses_sentence(0.49)
    assert "do not reproduce them" in cs.masses_sentence(0.51)  # more than half a pound: outside whole-pound rounding
    s = cs.budget_sentence(851.0, 1000.0, False, 1000.0)
    assert "85.1 % of the 1000 lb budget" in s and "not active" in s and "uses 1000 lb (100.0 %" in s
    assert "constraint is active" in cs.budget_sentence(1000.0, 1000.0, True)


def test_truncation_delay_and_sobol_verdicts_follow_the_numbers():
    cs = _load()
    assert "may be a truncation" in cs.truncation_sentence([20, 14], range(1, 21))
    assert "No best team lies at an end" in cs.truncation_sentence([11, 8, 14], range(1, 21))
    assert "its location does not" in cs.delay_sentence(-5.0, 3.0, [11])
    assert "both the level and the location" in cs.delay_sentence(-5.0, 3.0, [10, 11])
    rows = [{"param": "bump_L", "S1_ceslv": 0.5, "ST_ceslv": 0.6, "S1_team": 0.1, "ST_team": 0.2,
             "S1_ceslv_low": 0.4, "S1_ceslv_high": 0.6, "ST_ceslv_low": 0.5, "ST_ceslv_high": 0.7,
             "S1_team_low": 0.0, "S1_team_high": 0.2, "ST_team_low": 0.1, "ST_team_high": 0.3},
            {"param": "cohesion", "S1_ceslv": 0.01, "ST_ceslv": 0.02, "S1_team": 0.0, "ST_team": 0.05,
             "S1_ceslv_low": 0.0, "S1_ceslv_high": 0.05, "ST_ceslv_low": 0.0, "ST_ceslv_high": 0.06,
             "S1_team_low": 0.0, "S1_team_high": 0.01, "ST_team_low": 0.0, "ST_team_high": 0.1}]
    s = cs.sobol_sentence(rows)  # widest interval 0.2 (bump_L); indices above 0.1: bump_L only
    assert "0.200 wide" in s and "bump_L." in s and "cohesion" not in s
    assert "no error estimate" in cs.sobol_sentence([{"param": "x", "S1_ceslv": 0.1, "ST_ceslv": 0.1, "S1_team": 0, "ST_team": 0}])
