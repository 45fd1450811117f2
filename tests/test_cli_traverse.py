"""`rovsim traverse` and the validation script's smoke run.

Truths: the closed-form ESLV (the thesis-mode estimate must lie within 4 SE),
the engine's own API (the CLI must report exactly what simulate_thesis returns
for the same seed), and argparse/RovsimError exit codes.
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from _script_loader import load_module

from rovsim.cli import main
from rovsim.sim import traverse as tv

ROOT = Path(__file__).resolve().parents[1]


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_traverse_json_matches_engine_and_closed_form(capsys, mission_path, mission, table43):
    out = _json(capsys, ["traverse", str(mission_path), "--design", "thesis-table-4.3", "--distance", "0.3km",
                         "--replicates", "40", "--seed", "5", "--json"])
    assert out["schema"] == "rovsim.traverse_cli/1" and out["distance_m"] == pytest.approx(300.0, rel=1e-15)
    batch = tv.simulate_thesis(table43, mission, 300.0, 40, rng=5, progress=False)
    assert out["batch"]["mean_time_s"] == batch.mean_time()[0]  # same seed, same numbers
    c = out["comparison"]
    assert c["eslv_analytic_m_s"] == pytest.approx(tv.analytic_reference(table43, mission).eslv, rel=1e-12)
    assert abs(c["eslv_sim_m_s"] - c["eslv_analytic_m_s"]) < 4 * c["eslv_se_m_s"]  # seeded, 4 SE
    # the interval is the normal-theory one for E[T] mapped through D / E[T] (docs/simulator.md), checked by hand from the
    # reported mean time and its SE with the tabulated 97.5 % normal quantile 1.959964
    T, se_T = out["batch"]["mean_time_s"], out["batch"]["mean_time_se_s"]
    assert c["eslv_ci95_m_s"] == pytest.approx([300.0 / (T + 1.959964 * se_T), 300.0 / (T - 1.959964 * se_T)], rel=1e-6)
    assert set(c["classes"]) == set(tv.CLASSES)


def test_traverse_table_output_and_map_mode(capsys, mission_path):
    assert main(["traverse", str(mission_path), "--design", "thesis-table-4.3", "--distance", "25 m", "--replicates", "2",
                 "--mode", "map", "--set", "terrain.bump_L=0.5 1/m^2", "--set", "terrain.ditch_L=0.5 1/m^2", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "mode map" in text and "ESLV simulated" in text and "Table 3.4" in text
    for c in tv.CLASSES:
        assert f"\n  {c} " in text


@pytest.mark.parametrize("argv, msg", [
    (["--distance", "12"], "'12' is a plain number, not a length (m, cm, mm, km, in, ft); write a length with its unit"),
    (["--distance", "-3 km"], "finite and > 0"),
    (["--distance", "3 kg"], "'3 kg' is a mass (kg, g, lb), not a length"),
    (["--replicates", "0"], ">= 1"),
    (["--mode", "grid"], "invalid choice"),
    (["--traversability", "magic"], "invalid choice"),
])
def test_traverse_bad_arguments_exit_2_with_a_message(capsys, mission_path, argv, msg):
    with pytest.raises(SystemExit) as e:
        main(["traverse", str(mission_path), "--design", "thesis-table-4.3"] + argv)
    assert e.value.code == 2
    assert msg in capsys.readouterr().err


def test_traverse_bad_mission_value_is_reported_without_traceback(capsys, mission_path):
    rc = main(["traverse", str(mission_path), "--design", "thesis-table-4.3", "--distance", "10m", "--replicates", "1",
               "--mode", "map", "--set", "terrain.slope_mean=3 deg"])
    assert rc == 2
    assert "terrain.slope_mean" in capsys.readouterr().err


def test_validation_script_quick_smoke(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "validation" / "eslv_vs_mc.py"), str(tmp_path), "--quick", "--quiet"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res["thesis_outside_4se"] == []
    for f in ("eslv_vs_mc.csv", "per_class.csv", "eslv_vs_mc.png", "summary.md"):
        assert (tmp_path / f).stat().st_size > 0
    # every row carries its computed filling factor (the departures section's verdicts are tested below on crafted rows)
    rows = list(csv.DictReader((tmp_path / "eslv_vs_mc.csv").open()))
    assert len(rows) == 2 * res["cases"] and all(math.isfinite(float(r["eta_avoided"])) for r in rows)


def _map_row(eta, blocked, groups):
    return {"mode": "map", "eta_avoided": eta, "n_not_ok": blocked, "n_ok": 2, "avoided_per_group": groups}


def _pc(cls, n_sim, n_tab, n_se, t_sim=1.0, t_tab=1.0):
    return {"mode": "map", "class": cls, "N_sim_per_m": n_sim, "N_table_3_4": n_tab, "N_se": n_se, "T_hat_sim_s": t_sim,
            "T_hat_table_3_4": t_tab}


def test_eslv_vs_mc_departures_follow_the_numbers():
    mod = load_module(ROOT / "validation" / "eslv_vs_mc.py")
    calm = "\n".join(mod.departure_lines([_map_row(0.2, 0, 1.0), _map_row(0.4, 0, 1.0)],
                                          [_pc("bc", 1.0, 1.1, 0.05), _pc("bm", 0, 0, 0, 0.5, 1.0)]))
    # |1.0 - 1.1| / 0.05 = 2 SE; detour 0.5 of the semicircle; no groups; nothing blocked
    assert "largest |z| = 2.00 over 1" in calm and "all within 4 SE" in calm
    assert "median 0.50" in calm and "shorter than" in calm
    assert "single obstacle" in calm and "No case had a blocked leg (η up to 0.40)" in calm
    rough = "\n".join(mod.departure_lines([_map_row(0.5, 0, 1.3), _map_row(0.9, 2, 2.0), _map_row(0.7, 1, 1.5)],
                                           [_pc("dc", 1.0, 1.5, 0.1), _pc("bm", 0, 0, 0, 1.5, 1.0)]))
    assert "1 outside 4 SE" in rough and "longer than" in rough and "groups of obstacles" in rough
    # blocked at eta 0.7-0.9, lowest 0.7 / 1.128 = 0.62 eta_c; finished cases up to 0.5: no overlap
    assert "2 of 3 cases had blocked legs, at η = 0.70–0.90 (lowest 0.62 η_c)" in rough and "at most 0.50" in rough
    assert "overlap" not in rough
    assert "overlap" in "\n".join(mod.departure_lines([_map_row(0.8, 0, 1.0), _map_row(0.6, 1, 1.0)], []))


def test_filling_factor_by_hand(mission, table43):
    """η for rocks alone: the script's closed form against numerical integration of π R² n(y) over y > y* (Eq. 2.3)."""
    from scipy.integrate import quad

    mod = load_module(ROOT / "validation" / "eslv_vs_mc.py")
    m = mission.replace(**{"terrain.ditch_L": 0.0})
    t, w = m.terrain, table43.C + 2 * table43.b_w
    # n(y) = L s e^{-s y} rocks per m² per m of size; each blocks a disc of radius (w + y)/2
    numeric, err = quad(lambda y: t.bump_L * t.bump_s * math.exp(-t.bump_s * y) * math.pi * (w + y) ** 2 / 4, table43.h, math.inf)
    assert mod.filling_factor(table43, m) == pytest.approx(numeric, rel=1e-9)  # quad's estimated error is ~1e-12 relative
    # limiting case: a huge limit leaves nothing to drive round
    from rovsim.sim.traversability import Traversability

    assert mod.filling_factor(table43, m, Traversability(0.5, 0.5, 100.0, 100.0)) == pytest.approx(0.0, abs=1e-30)


def test_traverse_physics_traversability_uses_the_physics_limits(capsys, mission_path, mission, table43):
    from rovsim.physics.limits import physics_traversability

    out = _json(capsys, ["traverse", str(mission_path), "--design", "thesis-table-4.3", "--distance", "100 m",
                         "--replicates", "10", "--traversability", "physics", "--json"])
    trav = physics_traversability(table43, mission)  # memoised: the same limits the command used
    assert out["traversability"] == trav.to_dict() and out["traversability"]["source"] == "physics"
    # the analytic reference is the closed form for those limits, not the design's own
    assert out["comparison"]["eslv_analytic_m_s"] == pytest.approx(tv.analytic_reference(table43, mission, trav).eslv, rel=1e-12)
    assert out["comparison"]["eslv_analytic_m_s"] != pytest.approx(tv.analytic_reference(table43, mission).eslv, rel=1e-3)


def test_nothing_finished_is_undefined_and_exits_3(capsys, mission_path):
    # 60 rocks/m^2: K_m = 1.53 >= 1 for the Table 4.3 design, so the App. D detour cascade grows without bound
    # (a supercritical branching process over ~4000 encounters per layer: extinction has no practical chance,
    # and the run is seeded) and every replicate stops as "diverged"
    argv = ["traverse", str(mission_path), "--design", "thesis-table-4.3", "--distance", "100 m", "--replicates", "3",
            "--set", "terrain.bump_L=60 1/m^2", "--quiet"]
    assert main(argv) == 3
    cap = capsys.readouterr()
    assert "0 finished, 3 did not finish (3 diverged)" in cap.out
    assert "ESLV simulated undefined (no replicate finished)" in cap.out and "0.00000" not in cap.out
    assert "no replicate finished (3 diverged)" in cap.err
    assert main(argv + ["--json"]) == 3
    c = json.loads(capsys.readouterr().out)["comparison"]
    assert c["eslv_sim_m_s"] is None and c["eslv_ci95_m_s"] == [None, None]
    assert c["n_ok"] == 0 and c["n_not_ok"] == 3 and c["unfinished_reasons"] == {"diverged": 3}
