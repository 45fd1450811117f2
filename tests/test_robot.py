"""Robot design variables, drive power and subsystem masses (thesis §2.4).

Truths used: hand calculations of Eqs. (2.15)-(2.21) for the Table 4.3 design
(quoted against Table 4.3's own masses), the defining equations of the
implicit mass loop rebuilt here from the parts, and API invariants.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import rovsim
from rovsim.model import mechanics as mech
from rovsim.model import robot as rb
from rovsim.model import terrain as tr
from rovsim.io import units as u
from rovsim.io.mission import MissionError
from rovsim.model.soil import wheel_forces


def test_chassis_mass_eq_2_15_by_hand(mission, table43):
    """ρ = 0.1 lb/in³; b_c h_c = 0.325 in x 0.482 in = 0.15665 in²;
    2B + 4C = 6 x 27.96 in = 167.76 in; V = 26.27960 in³ -> 2.627960 lb = 1.192023 kg
    (Table 4.3: 3 lb, rounded)."""
    d = table43
    m = rb.chassis_mass(mission.constants.chassis_density, d.b_c, d.h_c, d.B, d.C)
    assert float(m) == pytest.approx(1.192023, rel=1e-6)  # hand value rounded to 7 digits
    assert float(m) / u.LBM == pytest.approx(3.0, abs=0.5)


def test_wheel_mass_eq_2_17_by_hand(table43):
    """d_w = 0.430276 m, b_w = 0.0430276 m:
    d^2.81 = exp(2.81 ln 0.430276) = exp(-2.369753) = 0.09350383;
    b^0.4 = exp(0.4 ln 0.0430276) = exp(-1.258365) = 0.2841181;
    4 x 26.5 x 0.09350383 x 0.2841181 = 2.816010 kg = 6.208 lb (Table 4.3: 6 lb)."""
    m = rb.wheel_mass(table43.d_w, table43.b_w)
    assert float(m) == pytest.approx(2.816010, rel=1e-6)
    assert float(m) / u.LBM == pytest.approx(6.0, abs=0.5)


def test_motor_mass_eq_2_16_by_hand():
    # 4 a (P/4/1 kW)^b with a = 9.67 kg, b = 0.61: at P = 4 kW it is 4a = 38.68 kg;
    # at P = 100 W: (0.025)^0.61 = exp(0.61 ln 0.025) = 0.1053764 -> 4.075960 kg.
    assert float(rb.motor_mass(4000.0, 9.67, 0.61, 1000.0)) == pytest.approx(38.68, rel=1e-14)
    assert float(rb.motor_mass(100.0, 9.67, 0.61, 1000.0)) == pytest.approx(4.075960, rel=1e-6)
    assert float(rb.motor_mass(-5.0, 9.67, 0.61, 1000.0)) == 0.0  # negative power clipped (erratum 24)


def test_power_masses_eqs_2_19_to_2_21_by_hand():
    # P = 100 W, ρ_s = 1.87 kg/m², η = 0.28, I = 1300 W/m², s = 0.25:
    #   one_plus: 1.87*100*1.25/(0.28*1300) = 233.75/364 = 0.6421703 kg; literal: x 0.25/1.25
    assert float(rb.solar_mass(100.0, 1.87, 0.25, 0.28, 1300.0)) == pytest.approx(0.6421703, rel=1e-6)
    assert float(rb.solar_mass(100.0, 1.87, 0.25, 0.28, 1300.0, "literal")) == pytest.approx(0.6421703 / 5, rel=1e-6)
    # battery: 3 h * 100 W / 145 W h/kg = 2.068966 kg
    assert float(rb.battery_mass(100.0, 3 * 3600.0, 145 * 3600.0)) == pytest.approx(2.068966, rel=1e-6)
    # management: 38.4 kg/kW * 0.1 kW = 3.84 kg
    assert float(rb.management_mass(100.0, 0.0384)) == pytest.approx(3.84, rel=1e-14)


def test_drive_power_eq_2_8_and_obstacle_resistance_eq_2_9():
    # R_obstacle = (1/2)(R_rear + R_front)/2: (10 + 30)/4 = 10 N
    assert float(rb.obstacle_resistance(30.0, 10.0)) == 10.0
    assert float(rb.obstacle_resistance(30.0, -10.0)) == 7.5  # negative impedance clipped (erratum 24)
    # P = v (R_slope + N_b Y_b R_b + N_d Y_d R_d) = 1.5 (20 + 4*0.05*10 + 5*0.04*8) = 1.5*23.6 = 35.4 W
    assert float(rb.drive_power(1.5, 20.0, 4.0, 0.05, 10.0, 5.0, 0.04, 8.0)) == pytest.approx(35.4, rel=1e-14)
    assert float(rb.drive_power(1.5, -100.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)) == 0.0  # never negative


# ----------------------------------------------------------------------------
# The implicit mass loop
# ----------------------------------------------------------------------------
def _mass_from_parts(m, d, mission):
    """Right-hand side of Eq. (2.13) at robot mass m, rebuilt from the equations:
    P_drive (2.8) with R_slope on the mean slope (2.10), the traversable
    obstacle rates (2.11), mean sizes (2.12) and resistances (2.9)."""
    k, t, opts = mission.constants, mission.terrain, mission.model
    W = m * k.gravity
    z_cg, _ = mech.cog_height(d.d_w, k.body_height, opts.cog_height)
    c = d.C + 2 * d.b_w
    v = k.velocity_factor * (2 * d.h + d.L)
    th = tr.mean_slope(-d.theta_dn, d.theta_up, t.slope_sigma, t.slope_mean)
    if opts.slope_wheel_loads == "equal":  # W cos θ̄ / 4 on every wheel
        loads = [0.25 * W * math.cos(th)] * 4
    else:  # half of each axle's B.4/B.5 reaction on the mean slope
        R1 = W / d.B * ((d.B / 2 + d.eps) * math.cos(th) - z_cg * math.sin(th))
        loads = [R1 / 2] * 2 + [(W * math.cos(th) - R1) / 2] * 2
    R_slope = W * math.sin(th) + sum(float(wheel_forces(w, d.d_w, d.b_w, mission.soil, k, opts).resistance) for w in loads)
    mu, f = k.obstacle_friction, k.rolling_friction
    Yb = tr.mean_encountered_size(0.0, d.h, c, t.bump_s)
    Yd = tr.mean_encountered_size(0.0, d.L, c, t.ditch_s)
    Rb = 0.25 * (max(0, mech.bump_front_forces(W, d.B, d.eps, z_cg, d.d_w, Yb, mu, f).FT2)
                 + max(0, mech.bump_rear_forces(W, d.B, d.eps, z_cg, d.d_w, Yb, mu, f).FT1))
    Rd = 0.25 * (max(0, mech.ditch_front_forces(W, d.B, d.eps, z_cg, d.d_w, Yd, mu, f).FT2)
                 + max(0, mech.ditch_rear_forces(W, d.B, d.eps, z_cg, d.d_w, Yd, mu, f).FT1))
    Nb = tr.encounter_rate(0.0, d.h, c, t.bump_L, t.bump_s)
    Nd = tr.encounter_rate(0.0, d.L, c, t.ditch_L, t.ditch_s)
    P_drive = v * (max(0.0, float(R_slope)) + Nb * Yb * Rb + Nd * Yd * Rd)
    P = P_drive + k.electrical_power
    m_motor = 4 * k.motor_a * (P_drive / 4 / k.motor_power_ref) ** k.motor_b
    over = (1 + k.solar_oversizing) if opts.solar_oversizing == "one_plus" else k.solar_oversizing
    m_power = k.solar_density * P * over / (k.solar_efficiency * k.solar_irradiance) + k.battery_backup_time * P / k.battery_specific_energy + k.power_management_coefficient * P
    m_fixed = k.payload_mass + k.electronics_mass + k.thermal_mass
    m_chassis = k.chassis_density * d.b_c * d.h_c * (2 * d.B + 4 * d.C)
    m_wheels = 4 * 26.5 * d.d_w**2.81 * d.b_w**0.4
    return float(m_fixed + m_chassis + m_wheels + m_motor + m_power), float(P_drive), float(m_motor), float(m_power)


@pytest.mark.parametrize("reading", [{}, {"model.cog_height": "clearance"}, {"model.bulldozing": True},
                                     {"model.grouser_surcharge": "none"}, {"model.solar_oversizing": "literal"},
                                     {"model.slope_wheel_loads": "equal"}, {"model.wheel_soil": "wong_reece"}])
def test_mass_loop_fixed_point_satisfies_eq_2_13(mission, table43, reading):
    m_ = mission.replace(**reading)
    ev = rovsim.evaluate(table43, m_)
    assert ev.mass_converged
    m = ev.masses["robot"]
    rhs, P_drive, m_motor, m_power = _mass_from_parts(m, table43, m_)
    assert rhs == pytest.approx(m, rel=1e-9)
    assert ev.drive_power == pytest.approx(P_drive, rel=1e-9)
    assert ev.masses["motors"] == pytest.approx(m_motor, rel=1e-9)
    assert ev.masses["power"] == pytest.approx(m_power, rel=1e-9)
    # Eq. (2.13) and (2.18) as sums of the reported parts
    parts = ("payload", "electronics", "thermal", "chassis", "wheels", "motors", "power")
    assert sum(ev.masses[p] for p in parts) == pytest.approx(m, rel=1e-12)
    assert ev.masses["solar"] + ev.masses["battery"] + ev.masses["management"] == pytest.approx(ev.masses["power"], rel=1e-12)
    assert ev.total_power == pytest.approx(ev.drive_power + m_.constants.electrical_power, rel=1e-12)


@pytest.mark.parametrize("team", [1, 8, 12])
def test_team_mass_is_r_times_robot_mass(mission, table43, team):
    ev = rovsim.evaluate(table43, mission, team=team)
    assert ev.team_mass == pytest.approx(team * ev.masses["robot"], rel=1e-15)  # Eq. (2.14)
    assert ev.margins["mass"] == pytest.approx(ev.team_mass - mission.budget.mass_budget, rel=1e-14)
    assert ev.ceslv == pytest.approx(team * ev.eslv, rel=1e-15)  # Eq. (3.18)


# ----------------------------------------------------------------------------
# RobotDesign
# ----------------------------------------------------------------------------
def test_table43_design_in_si(table43):
    # Table 4.3 converted by the exact inch and degree definitions.
    assert table43.B == pytest.approx(27.96 * 0.0254, rel=1e-15)
    assert table43.C == table43.B
    assert table43.theta_dn == pytest.approx(math.radians(39.90), rel=1e-15)
    assert table43.theta_dn > 0  # a positive magnitude (erratum 3)
    assert table43.b_c == pytest.approx(0.325 * 0.0254, rel=1e-15)  # "horizontal thickness"
    assert table43.h_c == pytest.approx(0.482 * 0.0254, rel=1e-15)


def test_design_array_round_trip(table43):
    x = table43.to_array()
    assert x.shape == (len(rb.DESIGN_VARIABLES),)
    assert rb.RobotDesign.from_array(x) == table43
    X = np.stack([x, 2 * x])
    D = rb.RobotDesign.from_array(X)
    np.testing.assert_array_equal(D.B, [table43.B, 2 * table43.B])
    with pytest.raises(ValueError, match="10 entries"):
        rb.RobotDesign.from_array(x[:9])


def test_design_file_and_errors(tmp_path, table43):
    p = tmp_path / "d.toml"
    p.write_text(
        "[design]\nB = \"27.96 in\"\nd_w = \"16.94 in\"\nb_w = \"1.694 in\"\neps = \"4.378 in\"\n"
        "h_c = \"0.482 in\"\nb_c = \"0.325 in\"\ntheta_up = \"51.81 deg\"\ntheta_dn = \"39.90 deg\"\n"
        "h = \"5.678 in\"\nL = \"16.89 in\"\n"
    )
    d = rb.named_design(str(p))
    for n in rb.DESIGN_VARIABLES:
        assert getattr(d, n) == pytest.approx(getattr(table43, n), rel=1e-14), n
    bad = tmp_path / "bad.toml"
    bad.write_text("B = \"27.96 kg\"\nd_w = \"-1 in\"\nfoo = 1\n")
    with pytest.raises(MissionError) as ei:
        rb.named_design(str(bad))
    msg = str(ei.value)
    assert str(bad) in msg
    for field in ("B", "d_w", "foo", "theta_up"):  # wrong unit, negative, unknown, missing
        assert f"- {field}:" in msg, field
    with pytest.raises(MissionError, match="named design"):
        rb.named_design("no-such-design")


def test_evaluate_rejects_bad_team_and_nonfinite_design(mission, table43):
    for team in (0, -1, 2.5, True):
        with pytest.raises(MissionError, match="team"):
            rovsim.evaluate(table43, mission, team=team)
    with pytest.raises(MissionError, match="h"):
        rovsim.evaluate(replace(table43, h=float("nan")), mission)
