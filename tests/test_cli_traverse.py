"""`rovsim traverse` and the validation script's smoke run.

Truths: the closed-form ESLV (the thesis-mode estimate must lie within 4 SE),
the engine's own API (the CLI must report exactly what simulate_thesis returns
for the same seed), and argparse/RovsimError exit codes.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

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
    assert c["eslv_analytic_m_s"] == pytest.approx(tv.analytic_reference(table43, mission)["eslv"], rel=1e-12)
    assert abs(c["eslv_sim_m_s"] - c["eslv_analytic_m_s"]) < 4 * c["eslv_se_m_s"]  # seeded, 4 SE
    assert c["eslv_ci95_m_s"][0] < c["eslv_sim_m_s"] < c["eslv_ci95_m_s"][1]
    assert set(c["classes"]) == set(tv.CLASSES)


def test_traverse_table_output_and_map_mode(capsys, mission_path):
    assert main(["traverse", str(mission_path), "--design", "thesis-table-4.3", "--distance", "25 m", "--replicates", "2",
                 "--mode", "map", "--set", "terrain.bump_L=0.5 1/m^2", "--set", "terrain.ditch_L=0.5 1/m^2", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "mode map" in text and "ESLV simulated" in text and "Table 3.4" in text
    for c in tv.CLASSES:
        assert f"\n  {c} " in text


@pytest.mark.parametrize("argv, msg", [
    (["--distance", "12"], "expected m"),
    (["--distance", "-3 km"], "finite and > 0"),
    (["--distance", "3 kg"], "expected m"),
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
    assert "Where map mode departs" in (tmp_path / "summary.md").read_text()


def test_traverse_physics_traversability_uses_the_physics_limits(capsys, mission_path, mission, table43):
    from rovsim.physics.limits import physics_traversability

    out = _json(capsys, ["traverse", str(mission_path), "--design", "thesis-table-4.3", "--distance", "100 m",
                         "--replicates", "10", "--traversability", "physics", "--json"])
    trav = physics_traversability(table43, mission)  # memoised: the same limits the command used
    assert out["traversability"] == trav.to_dict() and out["traversability"]["source"] == "physics"
    # the analytic reference is the closed form for those limits, not the design's own
    assert out["comparison"]["eslv_analytic_m_s"] == pytest.approx(tv.analytic_reference(table43, mission, trav)["eslv"], rel=1e-12)
    assert out["comparison"]["eslv_analytic_m_s"] != pytest.approx(tv.analytic_reference(table43, mission)["eslv"], rel=1e-3)
