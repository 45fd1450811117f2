"""``rovsim evaluate``: strict JSON with the documented keys (README), errors without tracebacks.

The subprocess tests run ``python -m rovsim`` exactly as a user would; the rest
call :func:`rovsim.cli.main` in-process (faster).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

import rovsim
from rovsim.cli import main


def _strict(text):
    def bad(c):
        raise ValueError(f"non-strict JSON constant {c}")

    return json.loads(text, parse_constant=bad)


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "rovsim", *map(str, args)], capture_output=True, text=True, timeout=120)


REQUIRED = [
    "K_m.usm", "K_m.dsm", "K_m.bm", "K_m.dm", "K_m.total",
    "K_c.usc", "K_c.dsc", "K_c.bc", "K_c.dc", "K_c.total",
    "eslv_m_s", "ceslv_m_s", "nominal_velocity_m_s",
    "masses_kg.payload", "masses_kg.electronics", "masses_kg.thermal", "masses_kg.chassis",
    "masses_kg.wheels", "masses_kg.motors", "masses_kg.power", "masses_kg.robot",
    "params.delays.k_slope", "params.delays.t_star_bump", "params.delays.t_star_ditch",
    "params.model.cog_height", "params.model.bulldozing", "params.model.grouser_surcharge",
    "params.model.solar_oversizing", "params.terrain.slope_sigma", "params.soil.cohesion",
    "covering.bump", "covering.ditch", "covering.total", "covering.area_fraction",
]


def _get(d, dotted):
    for part in dotted.split("."):
        d = d[part]
    return d


def test_evaluate_json_subprocess(mission_path, mission, table43):
    r = run_cli("evaluate", mission_path, "--design", "thesis-table-4.3", "--json", "--team", "12")
    assert r.returncode == 0, r.stderr
    out = _strict(r.stdout)
    for key in REQUIRED:
        _get(out, key)  # KeyError names the missing key
    for c in rovsim.model.evaluation.CONSTRAINTS:
        assert isinstance(out["margins"][c], float), c
    # the JSON carries the same numbers as the Python API (SI)
    ev = rovsim.evaluate(table43, mission, team=12)
    assert out["eslv_m_s"] == pytest.approx(ev.eslv, rel=1e-15)
    assert out["ceslv_m_s"] == pytest.approx(12 * ev.eslv, rel=1e-15)
    assert out["masses_kg"]["robot"] == pytest.approx(ev.masses["robot"], rel=1e-15)
    assert out["params"]["delays"]["k_slope"] == mission.delays.k_slope
    assert out["params"]["model"]["cog_height"] == mission.model.cog_height


def test_malformed_mission_subprocess(tmp_path, mission_path):
    bad = tmp_path / "bad.toml"
    text = mission_path.read_text(encoding="utf-8").replace('cohesion = "0.3 psi"', 'cohesion = "0.3 m"')
    assert text != mission_path.read_text(encoding="utf-8")
    bad.write_text(text, encoding="utf-8")
    r = run_cli("evaluate", bad, "--design", "thesis-table-4.3", "--json")
    assert r.returncode == 2
    assert r.stdout == ""
    assert "Traceback" not in r.stderr
    assert str(bad) in r.stderr and "soil.cohesion" in r.stderr and "'0.3 m'" in r.stderr


def test_set_changes_result_subprocess(mission_path):
    a = _strict(run_cli("evaluate", mission_path, "--design", "thesis-table-4.3", "--json").stdout)
    r = run_cli("evaluate", mission_path, "--design", "thesis-table-4.3", "--json", "--set", "terrain.slope_sigma=20 deg")
    assert r.returncode == 0, r.stderr
    b = _strict(r.stdout)
    assert b["params"]["terrain"]["slope_sigma"] == pytest.approx(math.radians(20), rel=1e-15)
    # A narrower slope distribution means fewer untraversable slopes: K_m.usm falls, ESLV rises.
    assert b["K_m"]["usm"] < a["K_m"]["usm"]
    assert b["eslv_m_s"] > a["eslv_m_s"]


def test_table_output_in_process(mission_path, capsys):
    assert main(["evaluate", str(mission_path), "--design", "thesis-table-4.3"]) == 0
    out = capsys.readouterr().out
    assert "ESLV" in out and "downhill_stability" in out


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--design", "no-such-design"], "no-such-design"),
        (["--design", "thesis-table-4.3", "--set", "terrain.nope=1"], "--set terrain.nope"),
        (["--design", "thesis-table-4.3", "--set", "terrain.slope_sigma"], "KEY=VALUE"),
    ],
)
def test_user_errors_exit_2_without_traceback(mission_path, capsys, args, needle):
    assert main(["evaluate", str(mission_path), *args]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_missing_mission_file(tmp_path, capsys):
    assert main(["evaluate", str(tmp_path / "absent.toml"), "--design", "thesis-table-4.3"]) == 2
    assert "no such mission file" in capsys.readouterr().err


def test_team_must_be_at_least_one(mission_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["evaluate", str(mission_path), "--design", "thesis-table-4.3", "--team", "0"])
    assert e.value.code == 2 and "argument --team: 0 is not allowed: it must be >= 1" in capsys.readouterr().err


def test_an_infeasible_team_is_called_infeasible_before_any_speed(mission_path, capsys):
    # 25 robots of Table 4.3 weigh 25 x 71.1 lb = 1778 lb > the 1000 lb budget: the mass constraint is violated
    assert main(["evaluate", str(mission_path), "--design", "thesis-table-4.3", "--team", "25"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    verdict = next(i for i, line in enumerate(lines) if "INFEASIBLE for a team of 25" in line)
    assert "mass" in lines[verdict]
    assert verdict < next(i for i, line in enumerate(lines) if "CESLV" in line)


def test_a_result_reference_is_a_design(mission_path, mission, tmp_path, capsys):
    import json

    import rovsim

    d = rovsim.named_design("thesis-table-4.3")
    (tmp_path / "run.json").write_text(json.dumps({"schema": "rovsim.run/1", "best_team_simulated": 12, "best_team_ceslv": 11,
                                                   "teams": [{"team": 12, "feasible": True, "design": d.to_dict()},
                                                             {"team": 30, "feasible": False, "design": None}]}))
    assert main(["evaluate", str(mission_path), "--design", f"{tmp_path}:12", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # team 12 by default (the reference's), and the very numbers of evaluating that design directly
    assert out["team"] == 12 and out["ceslv_m_s"] == rovsim.evaluate(d, mission, 12).ceslv
    assert main(["evaluate", str(mission_path), "--design", f"{tmp_path}:30"]) == 2
    assert "has no feasible design for team 30; teams with a design: 12" in capsys.readouterr().err
    assert main(["evaluate", str(mission_path), "--design", f"{tmp_path / 'nothing'}:3"]) == 2
    assert "holds no run.json or tradespace.json" in capsys.readouterr().err
