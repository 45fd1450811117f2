"""``rovsim physics``: strict JSON equal to the Python API, usable t* overrides, errors without tracebacks.

One subprocess test runs ``python -m rovsim`` as a user would; the rest call
:func:`rovsim.cli.main` in-process (faster).  Coarse tolerances (2 cm) keep
each bisection to a handful of crossings.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from rovsim.cli import main
from rovsim.io.mission import load_mission
from rovsim.physics import limits as lm
from rovsim.physics.physics import PhysicsSettings
from rovsim.physics.statics import app_b_limits


def _strict(text):
    def bad(c):
        raise ValueError(f"non-strict JSON constant {c}")

    return json.loads(text, parse_constant=bad)


@pytest.fixture(autouse=True)
def _fresh_cache():
    lm.clear_cache()
    yield
    lm.clear_cache()


def test_physics_json_subprocess_matches_the_api(mission_path, mission, table43, tmp_path):
    r = subprocess.run([sys.executable, "-m", "rovsim", "physics", str(mission_path), "--design", "thesis-table-4.3", "--shape", "bump",
                        "--tol", "2cm", "--speed", "0.5", "--cache", str(tmp_path), "--json"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = _strict(r.stdout)
    assert out["schema"] == "rovsim.physics/1"
    assert set(out["limits"]) == {"bump"}
    lim = out["limits"]["bump"]
    # the bracket of the bisection: lo crossed, hi not, no wider than the tolerance
    assert lim["bounded"] and lim["lo_outcome"] == "success" and lim["hi_outcome"] != "success"
    assert 0 < lim["hi"] - lim["lo"] <= 0.02 and lim["limit"] == lim["lo"]
    assert out["settings"]["speed"] == 0.5 and lim["speed"] == 0.5
    # the same numbers as the Python API in this process (runs are deterministic, so equal to the last bit)
    api = lm.crossing_limit(table43, mission, "bump", tol=0.02, settings=PhysicsSettings(speed=0.5))
    assert lim["limit"] == api.limit and lim["key"] == api.key
    ref = app_b_limits(table43, mission)
    assert out["app_b"]["h_star"] == ref.h_star and out["app_b"]["L_star"] == ref.L_star
    assert out["geometric"] == {"bump_m": table43.d_w, "ditch_m": table43.d_w}  # h <= d_w (B.30), L < d_w (B.54)
    # the limit went to the on-disk cache under its key
    assert (tmp_path / f"physics-limit-{api.key[:40]}.json").is_file()
    assert "Traceback" not in r.stderr


def test_calibrate_delays_prints_usable_overrides(capsys, mission_path, table43):
    rc = main(["physics", str(mission_path), "--design", "thesis-table-4.3", "--shape", "bump", "--tol", "2cm",
               "--calibrate-delays", "--json", "--quiet"])
    assert rc == 0
    out = _strict(capsys.readouterr().out)
    cal = out["delays"]
    assert set(cal["set"]) == {f"delays.t_star_bump={cal['t_star_bump_s']:.6g} s", f"delays.t_star_ditch={cal['t_star_ditch_s']:.6g} s"}
    # the printed --set values load into the mission and give back t* (6 significant digits printed)
    m = load_mission(mission_path, overrides=cal["set"])
    assert m.delays.t_star_bump == pytest.approx(cal["t_star_bump_s"], rel=1e-5)
    assert m.delays.t_star_ditch == pytest.approx(cal["t_star_ditch_s"], rel=1e-5)
    # default --calibrate-for analytic: rocks measured up to the engine's y* = the design's h, ditches up to L
    t43 = table43
    assert cal["for_traversability"] == "analytic" and cal["bump"]["shape"] == "rock"
    assert (cal["y_star_bump_m"], cal["y_star_ditch_m"]) == pytest.approx((t43.h, t43.L), rel=1e-12)
    assert max(cal["bump"]["sizes"]) == pytest.approx(t43.h, rel=1e-12)


def test_text_output(capsys, mission_path):
    rc = main(["physics", str(mission_path), "--design", "thesis-table-4.3", "--shape", "rock", "--tol", "2cm", "--quiet"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "rock diameter" in text and "quasi-static App. B" in text and "geometric limits" in text


@pytest.mark.parametrize("argv,field,value,allowed", [
    (["--dt", "0.1"], "dt", "0.1", "<= 0.00833333"),
    (["--torque-cap", "-3"], "torque_cap", "-3.0", "> 0"),
    (["--mu", "-0.5"], "obstacle_friction", "-0.5", "> 0"),
    (["--tol", "2 m"], "tol", "2.0", "(0, 1) m"),
])
def test_bad_input_is_reported_without_traceback(capsys, mission_path, argv, field, value, allowed):
    rc = main(["physics", str(mission_path), "--design", "thesis-table-4.3", "--quiet", *argv])
    assert rc == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    assert "Traceback" not in cap.err
    assert "rovsim physics: error:" in cap.err
    assert field in cap.err and value in cap.err and allowed in cap.err


def test_bad_speed_and_design(capsys, mission_path):
    with pytest.raises(SystemExit) as ei:  # argparse: usage error, status 2
        main(["physics", str(mission_path), "--design", "thesis-table-4.3", "--speed", "fast"])
    assert ei.value.code == 2
    assert "'fast': expected 'nominal', 'creep' or a speed in m/s" in capsys.readouterr().err
    rc = main(["physics", str(mission_path), "--design", "no-such-design", "--quiet"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "--design" in err and "no-such-design" in err and "thesis-table-4.3" in err


@pytest.mark.parametrize("argv, msg", [
    (["--ditch-depth", "0 m"], "argument --ditch-depth: '0 m': a length must be finite and > 0"),
    (["--ditch-depth", "0.2"], "'0.2' is a plain number, not a length (m, cm, mm, km, in, ft)"),
    (["--tol", "1 s"], "'1 s' is a time (s, min, h), not a length"),
])
def test_length_options_take_units(capsys, mission_path, argv, msg):
    with pytest.raises(SystemExit) as e:
        main(["physics", str(mission_path), "--design", "thesis-table-4.3", "--quiet", *argv])
    assert e.value.code == 2 and msg in capsys.readouterr().err
