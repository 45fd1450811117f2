"""Tests of the pymunk side-view model (rovsim.physics.physics) and the measured delays (rovsim.physics.delays).

Truths used: the closed-form flat-ground time D/v; the lever rule for the
static axle loads; the closed-form torque a wheel needs against its soil
resistance; the LP force balance of rovsim.physics.statics (a static solution,
independent of pymunk) for "far below the limit"; plain geometry (a ditch
wider than the wheel, a bump twice the wheel diameter) for "far above".
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rovsim.io.mission import MissionError, load_mission
from rovsim.model.evaluation import evaluate
from rovsim.physics import delays as dl
from rovsim.physics.physics import Obstacle, PhysicsSettings, crossing, rover_model, simulate_crossing
from rovsim.physics.statics import static_limit


@pytest.fixture(scope="module")
def model(mission, table43):
    return rover_model(table43, mission)


@pytest.fixture(scope="module")
def lp_limits(model):
    """Quasi-static limits of the same model from the LP force balance (no pymunk)."""
    return {sh: static_limit(model, sh, tol=1e-4).limit for sh in ("bump", "rock", "ditch")}


# ----------------------------------------------------------------------------
# The model
# ----------------------------------------------------------------------------
def test_mass_split_follows_the_evaluation(mission, table43):
    e = evaluate(table43, mission)
    m = rover_model(table43, mission, evaluation=e)
    # exact bookkeeping: chassis + two axles = the robot; axles carry wheels and motors
    assert m.mass == pytest.approx(e.masses["robot"], rel=1e-12)
    assert 2 * m.m_axle == pytest.approx(e.masses["wheels"] + e.masses["motors"], rel=1e-12)
    # default: the chassis' centre of mass at the design's CoG (eps, z_cg of the "axle" reading)
    z_cg = 0.5 * table43.d_w + 0.5 * mission.constants.body_height
    assert (m.chassis_x, m.chassis_z) == pytest.approx((table43.eps, z_cg), rel=1e-12)
    # cog="total": the whole rover's centre of mass there instead
    t = rover_model(table43, mission, PhysicsSettings(cog="total"), evaluation=e)
    assert t.cog == pytest.approx((table43.eps, z_cg), rel=1e-12)


def test_flat_ground_no_delay_no_failure(model):
    for speed in ("nominal", 0.2):
        s = PhysicsSettings(speed=speed)
        r = simulate_crossing(model, Obstacle("flat", 0.0), s, record=10)
        assert r.outcome == "success"
        # closed form: the finish line is reached at D / v; the finish time is
        # interpolated within a step, so only the start transient (a few
        # micrometres of settling, << v dt) separates them: 1 % of a step.
        assert r.time == pytest.approx(r.distance / r.speed, abs=0.01 * s.dt)
        assert r.max_pitch < 1e-3  # stays level (rad)
        # and the speed is held: the chassis' horizontal speed equals v at the end
        tr = r.trajectory
        v_end = (tr["x"][-1] - tr["x"][-2]) / (tr["t"][-1] - tr["t"][-2])
        assert v_end == pytest.approx(r.speed, rel=1e-3)


@pytest.mark.parametrize("resistance_at", ["contact", "centre"])
def test_flat_ground_axle_loads(mission, table43, resistance_at):
    s = PhysicsSettings(speed=0.2, resistance_at=resistance_at)
    m = rover_model(table43, mission, s)
    r = simulate_crossing(m, Obstacle("flat", 0.0), s, record=1)
    Nf, Nr = r.trajectory["front_N"][-5:].mean(), r.trajectory["rear_N"][-5:].mean()
    W, (cx, _), B = m.weight, m.cog, m.B
    Nf_true = W * (0.5 * B + cx) / B  # lever rule
    if resistance_at == "centre":
        # resistances act at axle height r while the soil pushes at the ground:
        # a couple (R_f + R_r) r moves load from the front to the rear axle (fixed point)
        for _ in range(50):
            Nf_true = W * (0.5 * B + cx) / B - (m.resistance(Nf_true) + m.resistance(W - Nf_true)) * m.r / B
    # steady driving on flat ground is a static problem; the solver's residual
    # is far below 0.1 % of the load at 20 iterations
    assert Nf == pytest.approx(Nf_true, rel=1e-3)
    assert Nr == pytest.approx(W - Nf_true, rel=1e-3)


def test_torque_cap_against_soil_resistance(model):
    # closed form: holding speed on flat ground needs r R(N) on each axle
    W, (cx, _), B = model.weight, model.cog, model.B
    need = max(model.r * model.resistance(W * (0.5 * B + cx) / B), model.r * model.resistance(W * (0.5 * B - cx) / B))
    low = simulate_crossing(model, Obstacle("flat", 0.0), PhysicsSettings(speed=0.2, torque_cap=0.25 * need))
    high = simulate_crossing(model, Obstacle("flat", 0.0), PhysicsSettings(speed=0.2, torque_cap=2.0 * need))
    assert low.outcome == "stall"
    assert high.outcome == "success"


def test_runs_are_deterministic(model):
    a = simulate_crossing(model, Obstacle("bump", 0.12), record=1)
    b = simulate_crossing(model, Obstacle("bump", 0.12), record=1)
    assert a.outcome == b.outcome and a.time == b.time and a.steps == b.steps
    for k in a.trajectory:
        assert np.array_equal(a.trajectory[k], b.trajectory[k]), k


# ----------------------------------------------------------------------------
# Far below the limit always crosses, far above never does
# ----------------------------------------------------------------------------
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(speed=st.floats(0.05, 2.0), frac=st.floats(0.05, 0.3), shape=st.sampled_from(["bump", "rock", "ditch"]))
def test_far_below_the_quasi_static_limit_always_crosses(model, lp_limits, speed, frac, shape):
    # a size at most 30 % of the static (LP) limit of the same model, at any speed
    r = simulate_crossing(model, Obstacle(shape, frac * lp_limits[shape]), PhysicsSettings(speed=speed))
    assert r.outcome == "success", (shape, frac, speed, r.outcome)


@pytest.mark.parametrize("speed", ["nominal", 0.05])
@pytest.mark.parametrize("shape,factor", [("bump", 2.0), ("rock", 3.0), ("ditch", 3.0)])
def test_far_above_never_crosses(model, speed, shape, factor):
    # geometry: a box twice the wheel diameter cannot be climbed (it is taller
    # than the wheel and hits the body), a rock three wheel diameters across
    # neither, and a ditch three wheel diameters long swallows a wheel
    r = simulate_crossing(model, Obstacle(shape, factor * model.d_w), PhysicsSettings(speed=speed))
    assert r.outcome != "success"
    if shape == "ditch":
        assert r.outcome in ("fall", "body_strike")


def test_finite_depth_ditch_is_driven_through(model):
    # a ditch longer than the wheel: infinitely deep it is a failure, 0.2 r deep
    # it is a step far below the bump limit and the rover drives through
    L = 1.5 * model.d_w
    s = PhysicsSettings(speed=0.05)
    assert simulate_crossing(model, Obstacle("ditch", L), s).outcome in ("fall", "body_strike")
    assert simulate_crossing(model, Obstacle("ditch", L, depth=0.2 * model.r), s).outcome == "success"


# ----------------------------------------------------------------------------
# Bad input
# ----------------------------------------------------------------------------
def test_bad_settings_are_reported_together():
    with pytest.raises(MissionError) as ei:
        PhysicsSettings(dt=0.1, iterations=3, speed="fast", cog="middle")
    text = str(ei.value)
    for field in ("dt", "iterations", "speed", "cog"):
        assert f"- {field}:" in text
    assert "0.1" in text and "0.00833333" in text  # the value and the bound 1/120 s


def test_bad_obstacle_and_unknown_setting(mission, table43):
    with pytest.raises(MissionError, match="shape"):
        Obstacle("cube", 0.1)
    with pytest.raises(MissionError, match="size"):
        Obstacle("bump", -0.1)
    with pytest.raises(MissionError, match="speedd"):
        crossing(table43, mission, "bump", 0.1, speedd=1.0)


def test_analytic_modules_do_not_import_pymunk():
    code = (
        "import sys, rovsim, rovsim.model.evaluation, rovsim.model.mechanics, rovsim.model.soil, rovsim.physics.statics, rovsim.sim.traversability; "
        "sys.exit(1 if 'pymunk' in sys.modules else 0)"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


# ----------------------------------------------------------------------------
# Delays
# ----------------------------------------------------------------------------
def test_delays_and_calibration_round_trip(mission, table43, model):
    s = PhysicsSettings()
    # flat ground: zero delay against the closed-form time D / v (see above)
    flat = simulate_crossing(model, Obstacle("flat", 0.1), s)
    assert flat.time - flat.distance / flat.speed == pytest.approx(0.0, abs=0.01 * s.dt)
    cal = dl.calibrate_delays(table43, mission, fractions=(0.3, 0.6, 1.0))
    for c in (cal.bump, cal.ditch):
        assert c.n_crossed == 3
        assert all(d >= -0.01 * s.dt for d in c.delays)  # an obstacle never saves time
    assert cal.bump.delays[0] < cal.bump.delays[-1]  # a larger bump delays more
    # the printed overrides are accepted by the mission loader and give back t*
    m2 = load_mission(mission.path, overrides=cal.overrides())
    assert m2.delays.t_star_bump == pytest.approx(cal.t_star_bump, rel=1e-5)  # printed to 6 significant digits
    assert m2.delays.t_star_ditch == pytest.approx(cal.t_star_ditch, rel=1e-5)
    # calibrated for the analytic limits: measured on rocks (the terrain's bumps) up to the engine's y* = h, ditches up to L
    assert (cal.bump.shape, cal.target) == ("rock", "analytic")
    assert max(cal.bump.sizes) == pytest.approx(table43.h, rel=1e-12) and max(cal.ditch.sizes) == pytest.approx(table43.L, rel=1e-12)


def test_calibrated_t_star_charges_the_measured_delay_under_physics_limits(mission, table43, model):
    """With --traversability physics and t* calibrated for it, the delay the engine charges at a size is the measured one.

    The engine charges t* y / y* (Eq. 3.2) with y* its own limit (here the
    pymunk rock and ditch limits).  Its charge per metre of size is read from
    the closed form the engine reports, T̂_bc = t* E[y] / y* (Table 3.4), and
    compared with delays measured afresh by crossing_delay (rocks, the shape
    the terrain draws; infinitely deep ditches).  Truths: (1) a least-squares
    line through the origin leaves residuals orthogonal to the sizes,
    sum y (charged - measured) = 0 (the normal equation), to rounding; (2)
    for a power law t = c y^p with 1 <= p <= 3 sampled at f = 0.1 ... 1.0 of
    y*, the fitted value at y* is sum f^(p+1) / sum f^2 of the true one,
    0.658 (p = 3) to 1 (p = 1), so the rock charge at y* must lie within
    [0.6, 1.0] x the measured delay (rocks measure p = 1.85).  Before the
    calibration used the engine's y* (box bumps up to h, t* = 0.295 s), the
    rock charge at y* was 0.30 x the measured delay, and sum y (charged -
    measured) was about -0.66 sum y t.
    """
    from rovsim.model import terrain as tr
    from rovsim.sim import traverse as tv
    from rovsim.physics.limits import physics_traversability

    s = PhysicsSettings()
    trav = physics_traversability(table43, mission)
    cal = dl.calibrate_delays(table43, mission, traversability=trav)
    assert cal.target == "physics" and cal.bump.shape == "rock"
    m_cal = mission.replace(**{"delays.t_star_bump": cal.t_star_bump, "delays.t_star_ditch": cal.t_star_ditch})
    ref = tv.analytic_reference(table43, m_cal, trav)
    width = table43.C + 2.0 * table43.b_w
    charged_at_ystar = {}
    for cls, shape, y_star, s_size in (("bc", "rock", trav.rock_limit, mission.terrain.bump_s),
                                       ("dc", "ditch", trav.ditch_limit, mission.terrain.ditch_s)):
        per_m = ref.T_hat[cls] / float(tr.mean_encountered_size(0.0, y_star, width, s_size))  # engine's charge [s/m]
        y = np.array(dl.DEFAULT_FRACTIONS) * y_star
        measured = np.array([dl.crossing_delay(model, Obstacle(shape, float(v)), s)[0] for v in y])
        assert np.all(np.isfinite(measured))  # every size up to the limit is crossed
        charged = per_m * y
        # (1) the normal equation, relative to sum y t (float rounding of the sums and of T̂ only)
        assert float(np.sum(y * (charged - measured))) == pytest.approx(0.0, abs=1e-9 * float(np.sum(y * measured)))
        charged_at_ystar[shape] = (per_m * y_star, measured[-1])
    c, m = charged_at_ystar["rock"]
    assert 0.6 * m <= c <= 1.0 * m  # (2)


def test_delay_input_errors(mission, table43):
    from rovsim.errors import RovsimError

    with pytest.raises(RovsimError, match="sizes"):
        dl.measure_delays(table43, mission, "bump", sizes=[0.1, -1.0])
    with pytest.raises(RovsimError, match="shape"):
        dl.measure_delays(table43, mission, "cube")
    with pytest.raises(RovsimError, match="traversability 'map' is not allowed"):
        dl.calibrate_delays(table43, mission, traversability="map")


def test_creep_speed_is_one_centimetre_per_second(model):
    """speed="creep" drives at the documented 1 cm/s: on flat ground the run takes D / (0.01 m/s)."""
    r = simulate_crossing(model, Obstacle("flat", 0.0), PhysicsSettings(speed="creep"))
    assert r.outcome == "success"
    # closed form D / v with v = 0.01 m/s, to within two time steps (start and finish-line crossing)
    assert r.time == pytest.approx(r.distance / 0.01, abs=2 * PhysicsSettings().dt)


def test_validation_script_smoke(tmp_path):
    """validation/physics_vs_quasistatic.py on its tiny configuration writes every table and figure."""
    import json
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "validation" / "physics_vs_quasistatic.py"
    out = tmp_path / "out"
    subprocess.run([sys.executable, str(script), str(out), "--quick", "--quiet"], check=True, timeout=300)
    for name in ("designs.csv", "sweep_mu.csv", "sweep_speed.csv", "sweep_torque.csv", "convergence.csv", "delays.csv", "traverse.csv",
                 "limits_by_design.png", "sweeps.png", "convergence.png", "delays.png", "snapshot.png", "traverse.png"):
        assert (out / name).stat().st_size > 0, name
    summary = json.loads((out / "summary.json").read_text())
    row = summary["designs"][0]
    assert row["design"] == "table-4.3"
    # the quasi-static references are ordered as the model readings predict (docs/physics.md):
    # the resistances at the wheel centres and the mass split both lower the bump limit below App. B's
    assert row["bump_static_m"] < row["h_star_app_b_m"] <= row["d_w_m"]
