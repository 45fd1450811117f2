"""``rovsim.evaluate``: the Table 3.2 margins, Table 4.3 under each reading, batch form.

Truths used:
* Table 4.3 of the thesis (subsystem masses to its 1-lb rounding, and the fact
  that a published optimum has active constraints), with hand-computed
  stability limits from the design's dimensions;
* Table 3.2's constraint expressions, recomposed here from the lower-level
  model functions (each tested against its own truth in the other files);
* invariants: evaluate == evaluate_batch, sign change of a margin at its limit.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from _script_loader import load_module
from hypothesis import given, settings
from hypothesis import strategies as st

import rovsim
from rovsim.model import chassis as ch
from rovsim.model import evaluation as ev_mod
from rovsim.model import mechanics as mech
from rovsim.io import units as u
from rovsim.model.soil import wheel_forces

DATA = Path(__file__).resolve().parent / "data"


# ----------------------------------------------------------------------------
# Table 4.3
# ----------------------------------------------------------------------------
def test_table43_masses_match_thesis_within_rounding(mission, table43):
    """Default reading (the mission file's [model]): Table 4.3 lists chassis 3,
    wheels 6, motors 5 and power 12 lb, rounded to whole pounds (±0.5 lb)."""
    ev = rovsim.evaluate(table43, mission)
    lb = {k: v / u.LBM for k, v in ev.masses.items()}
    for key, table in (("chassis", 3), ("wheels", 6), ("motors", 5), ("power", 12)):
        assert lb[key] == pytest.approx(table, abs=0.5), key
    for key, table in (("payload", 30), ("electronics", 10), ("thermal", 5)):  # fixed masses, exact
        assert lb[key] == pytest.approx(table, rel=1e-14), key
    assert lb["robot"] == pytest.approx(71, abs=1.5)  # the sum of seven ±0.5 lb roundings, at worst ±3.5


def test_table43_active_and_violated_constraints_default_reading(mission, table43):
    """Hand check of the active constraints (axle reading, z_cg = d_w/2 + H/2):
    z_cg = 8.47 + 3 = 11.47 in; B/2 - ε = 13.98 - 4.378 = 9.602 in;
    θ_dn^stable = atan(9.602/11.47) = 39.934° vs θ_dn = 39.90°: margin -0.034° =
    -5.94e-4 rad, active to the table's rounding.  b_w/d_w = 1.694/16.94 = 0.1 = r_w:
    active.  θ_up^stable = atan(18.358/11.47) = 58.00° > 51.81°: slack."""
    ev = rovsim.evaluate(table43, mission)
    assert ev.margins["downhill_stability"] == pytest.approx(math.radians(39.90 - 39.93406094134102), rel=1e-6)
    assert ev.margins["min_wheel_width"] == pytest.approx(0.0, abs=1e-12)
    assert ev.margins["uphill_stability"] == pytest.approx(math.radians(51.81 - 58.00303381216501), rel=1e-6)
    assert set(ev.active) == {"downhill_stability", "min_wheel_width"}
    assert ev.violated == ()
    assert ev.feasible
    # ditch length 16.89 in against wheel 16.94 in: nearly active (-0.05 in)
    assert ev.margins["ditch_clearance"] == pytest.approx(-0.05 * u.INCH, rel=1e-9)


def test_clearance_reading_makes_table43_unstable(mission, table43):
    """Clearance reading, z_cg = d_w + H/2 = 19.94 in: θ_up^stable = atan(18.358/19.94)
    = 42.63° < 51.81°, θ_dn^stable = atan(9.602/19.94) = 25.71° < 39.90°, and the
    crosshill limit atan(29.654/39.88) = 36.63° < (51.81+39.90)/2 = 45.86°: all
    three stability constraints are violated, so Table 4.3 was not optimised under it."""
    ev = rovsim.evaluate(table43, mission.replace(**{"model.cog_height": "clearance"}))
    assert ev.margins["uphill_stability"] == pytest.approx(math.radians(51.81 - 42.63459133208255), rel=1e-6)
    assert ev.margins["downhill_stability"] == pytest.approx(math.radians(39.90 - 25.7128911132566), rel=1e-6)
    assert ev.margins["crosshill_stability"] == pytest.approx(math.radians(45.855 - 36.6337817658516), rel=1e-6)
    assert {"uphill_stability", "downhill_stability", "crosshill_stability"} <= set(ev.violated)
    assert not ev.feasible


def test_table43_readings_file_is_current():
    """Golden file: regenerate with ``python tests/data/make_table43_readings.py``."""
    mod = load_module(DATA / "make_table43_readings.py")
    text = mod.build()
    stored = (DATA / "table43_readings.md").read_text(encoding="utf-8")
    assert text == stored, "tests/data/table43_readings.md is stale: run python tests/data/make_table43_readings.py"
    # and the default row agrees with the table to its rounding
    default = next(line for line in text.splitlines() if line.startswith("| mission default"))
    cells = [c.strip() for c in default.strip("|").split("|")]
    for cell, table in zip(cells[1:5], (3, 6, 5, 12)):
        assert abs(float(cell) - table) <= 0.5


# ----------------------------------------------------------------------------
# Table 3.2 margins recomposed from the model functions
# ----------------------------------------------------------------------------
def _avail(axle_load, d, mission):
    """Available traction of one axle: two wheels each carrying half the axle load (B.6)."""
    return 2 * float(wheel_forces(0.5 * axle_load, d.d_w, d.b_w, mission.soil, mission.constants, mission.model).drawbar_pull)


@pytest.mark.parametrize("reading", [{}, {"model.bulldozing": True}, {"model.cog_height": "clearance"},
                                     {"model.downhill_stress": "mirrored_uphill", "model.slope_wheel_loads": "equal"},
                                     {"model.wheel_soil": "wong_reece"}])
def test_margins_recomposed_from_model_functions(mission, table43, reading):
    m = mission.replace(**reading)
    d, k = table43, m.constants
    ev = rovsim.evaluate(d, m)
    W = ev.masses["robot"] * k.gravity
    z_cg, z_ch = mech.cog_height(d.d_w, k.body_height, m.model.cog_height)
    mu, f = k.obstacle_friction, k.rolling_friction
    want = {}
    want["uphill_stability"] = d.theta_up - math.atan((d.B / 2 + d.eps) / z_cg)
    want["downhill_stability"] = d.theta_dn - math.atan((d.B / 2 - d.eps) / z_cg)
    want["crosshill_stability"] = (d.theta_up + d.theta_dn) / 2 - math.atan((d.C + d.b_w) / (2 * z_cg))
    R1, R2 = mech.slope_axle_loads(W, d.B, d.eps, z_cg, d.theta_up)
    want["uphill_traction"] = -(_avail(R1, d, m) + _avail(R2, d, m) - W * math.sin(d.theta_up))
    bf = mech.bump_front_forces(W, d.B, d.eps, z_cg, d.d_w, d.h, mu, f)
    br = mech.bump_rear_forces(W, d.B, d.eps, z_cg, d.d_w, d.h, mu, f)
    want["bump_front_traction"] = bf.FT2 - _avail(bf.R2, d, m)  # rear axle must push the climbing front
    want["bump_rear_traction"] = br.FT1 - _avail(br.R1, d, m)
    want["bump_force"] = -br.R2
    a, a2 = d.B / 2 + d.eps, d.B / 2 - d.eps  # tip over the rear axle (B.9) or the front axle (rear climb)
    want["bump_stability"] = d.h - min(d.B * a / math.hypot(z_cg - d.d_w / 2, a), d.B * a2 / math.hypot(z_cg - d.d_w / 2, a2))
    want["bump_clearance"] = d.h - d.d_w
    df = mech.ditch_front_forces(W, d.B, d.eps, z_cg, d.d_w, d.L, mu, f)
    dr = mech.ditch_rear_forces(W, d.B, d.eps, z_cg, d.d_w, d.L, mu, f)
    want["ditch_front_traction"] = df.FT2 - _avail(df.R2, d, m)
    want["ditch_rear_traction"] = dr.FT1 - _avail(dr.R1, d, m)
    want["ditch_clearance"] = d.L - d.d_w  # erratum 16
    sy = k.yield_strength
    want["uphill_stress"] = ch.slope_stress(W, d.B, d.eps, z_cg, z_ch, d.b_c, d.h_c, d.theta_up) - sy
    if m.model.downhill_stress == "mirrored_uphill":  # the uphill equations with ε -> -ε
        want["downhill_stress"] = ch.slope_stress(W, d.B, -d.eps, z_cg, z_ch, d.b_c, d.h_c, d.theta_dn) - sy
    else:  # C.10 on the downhill axle: R1 of B.4 at -θ_dn, arm B/2 - ε, terms as magnitudes
        th = d.theta_dn
        R1d, R2d = mech.slope_axle_loads(W, d.B, d.eps, z_cg, -th)
        M = R1d * z_ch * math.tan(th) + R1d / math.cos(th) * (d.B / 2 - d.eps) + 0.5 * W * (z_cg - z_ch) * math.sin(th)
        want["downhill_stress"] = 6 * M / (d.b_c * d.h_c**2) + max(R1d, R2d) * math.tan(th) / (d.b_c * d.h_c) - sy
    want["crosshill_stress"] = ch.crosshill_stress(W, d.B, d.C, d.b_w, d.eps, z_cg, d.b_c, d.h_c, (d.theta_up + d.theta_dn) / 2) - sy
    want["bump_stress"] = ch.bump_stress(bf, br, d.B, d.eps, d.d_w, d.b_c, d.h_c) - sy
    want["ditch_stress"] = ch.ditch_stress(df, dr, W, d.B, d.eps, z_cg, z_ch, d.d_w, d.b_c, d.h_c, m.model.ditch_moment_c32) - sy
    want["wheel_separation"] = d.d_w - d.B + k.min_wheel_separation
    want["cog_forward_limit"] = d.eps - d.B / 2
    want["cog_backward_limit"] = -d.eps - d.B / 2
    want["min_wheel_width"] = k.min_wheel_width_ratio - d.b_w / d.d_w
    want["chassis_thickness_ratio"] = d.h_c / d.b_c - k.chassis_thickness_ratio
    heaviest = W / 4 if m.model.slope_wheel_loads == "equal" else W * (d.B / 2 + d.eps) / (2 * d.B)  # B.4 at θ = 0, per wheel
    z = float(wheel_forces(heaviest, d.d_w, d.b_w, m.soil, m.constants, m.model).sinkage)
    want["sinkage_limit"] = z - k.max_sinkage_ratio * d.d_w
    want["mass"] = ev.masses["robot"] - m.budget.mass_budget
    assert set(want) == set(ev_mod.CONSTRAINTS)
    for name, val in want.items():
        scale = ev_mod.margin_scales(m)[name]
        assert ev.margins[name] == pytest.approx(float(val), rel=1e-10, abs=1e-12 * scale), name
        assert ev.normalized_margins[name] == pytest.approx(ev.margins[name] / scale, rel=1e-14, abs=1e-300)


@settings(max_examples=40, deadline=None)
@given(delta=st.floats(1e-6, 0.05), sign=st.sampled_from([-1.0, 1.0]))
def test_uphill_stability_margin_changes_sign_at_b1_limit(mission, table43, delta, sign):
    # B.1 limit by hand from the geometry (axle reading): atan((B/2 + ε)/(d_w/2 + H/2))
    k = mission.constants
    limit = math.atan((table43.B / 2 + table43.eps) / (table43.d_w / 2 + k.body_height / 2))
    ev = rovsim.evaluate(replace(table43, theta_up=limit + sign * delta), mission)
    assert np.sign(ev.margins["uphill_stability"]) == sign
    assert ev.margins["uphill_stability"] == pytest.approx(sign * delta, rel=1e-6, abs=1e-13)
    if abs(delta - ev.feasibility_tol) > 1e-9:  # at the tolerance itself rounding decides
        assert ("uphill_stability" in ev.violated) == (sign > 0 and delta > ev.feasibility_tol)


@settings(max_examples=40, deadline=None)
@given(delta=st.floats(1e-6, 0.02), sign=st.sampled_from([-1.0, 1.0]))
def test_geometric_margins_change_sign_at_their_limits(mission, table43, delta, sign):
    d = table43
    ev = rovsim.evaluate(replace(d, L=d.d_w + sign * delta), mission)  # ditch clearance: L = d_w
    assert np.sign(ev.margins["ditch_clearance"]) == sign
    r_w = mission.constants.min_wheel_width_ratio
    ev = rovsim.evaluate(replace(d, b_w=r_w * d.d_w - sign * delta), mission)  # b_w = r_w d_w
    assert np.sign(ev.margins["min_wheel_width"]) == sign


def test_bump_force_margin_is_negative_rear_reaction(mission, table43):
    # R2 of the rear climb grows as the CoG moves back: a CoG far forward with a high
    # bump lifts the rear wheel off (R2 < 0), which the constraint must flag.
    ok = rovsim.evaluate(table43, mission)
    assert ok.margins["bump_force"] < 0
    bad = rovsim.evaluate(replace(table43, eps=0.45 * table43.B, h=0.9 * table43.d_w), mission)
    assert bad.margins["bump_force"] > 0 and "bump_force" in bad.violated


# ----------------------------------------------------------------------------
# Batch form and result object
# ----------------------------------------------------------------------------
def test_evaluate_batch_matches_evaluate(mission, table43):
    rng = np.random.default_rng(20240611)
    x0 = table43.to_array()
    X = x0 * rng.uniform(0.8, 1.2, size=(12, x0.size))
    X[0] = x0
    b = rovsim.evaluate_batch(X, mission, team=12)
    assert b.margins.shape == (12, len(ev_mod.CONSTRAINTS))
    for i, x in enumerate(X):
        e = rovsim.evaluate(rovsim.RobotDesign.from_array(x), mission, team=12)
        np.testing.assert_allclose(b.margins[i], [e.margins[c] for c in ev_mod.CONSTRAINTS], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(b.normalized[i], [e.normalized_margins[c] for c in ev_mod.CONSTRAINTS], rtol=1e-9, atol=1e-15)
        assert b.eslv[i] == pytest.approx(e.eslv, rel=1e-13)
        assert b.ceslv[i] == pytest.approx(e.ceslv, rel=1e-13)
        # the mass loop stops at 1e-12 relative change, element by element in the batch
        assert b.robot_mass[i] == pytest.approx(e.masses["robot"], rel=1e-10)
        assert b.K_c[i] == pytest.approx(e.K_c["total"], rel=1e-13)
        assert b.K_m[i] == pytest.approx(e.K_m["total"], rel=1e-13)
        assert b.nominal_velocity[i] == pytest.approx(e.nominal_velocity, rel=1e-15)
    one = rovsim.evaluate_batch(x0, mission, team=12)
    np.testing.assert_allclose(one.margins[0], b.margins[0], rtol=1e-9)


def test_batch_rows_do_not_depend_on_their_neighbours(mission, table43):
    # Invariant: a design's result is a function of that design alone.  The mass
    # fixed point stops updating a row once it has converged, so a design that
    # shares a batch with slow-converging (or runaway) ones gets the same bits as
    # when it is evaluated alone, and the optimizer's results do not depend on
    # how its starts are grouped.
    rng = np.random.default_rng(7)
    x0 = table43.to_array()
    X = x0 * rng.uniform(0.5, 1.5, size=(40, x0.size))
    b = rovsim.evaluate_batch(X, mission, team=12)
    for i in range(len(X)):
        one = rovsim.evaluate_batch(X[i:i + 1], mission, team=12)
        np.testing.assert_array_equal(one.margins[0], b.margins[i])
        np.testing.assert_array_equal(one.robot_mass[0], b.robot_mass[i])
        np.testing.assert_array_equal(one.eslv[0], b.eslv[i])
    perm = rng.permutation(len(X))
    np.testing.assert_array_equal(rovsim.evaluate_batch(X[perm], mission, team=12).margins, b.margins[perm])


def test_nominal_velocity_table_e1(mission, table43):
    # v = 2(2h + L) = 2(2*5.678 + 16.89) in/s = 56.492 in/s = 1.4348968 m/s
    assert rovsim.evaluate(table43, mission).nominal_velocity == pytest.approx(56.492 * 0.0254, rel=1e-14)


def test_to_dict_is_strict_json_with_stable_keys(mission, table43):
    d = rovsim.evaluate(table43, mission, team=12).to_dict()
    text = json.dumps(d, allow_nan=False)
    back = json.loads(text)
    assert set(back["margins"]) == set(ev_mod.CONSTRAINTS)
    assert {"usc", "dsc", "bc", "dc", "total"} == set(back["K_c"])
    assert {"usm", "dsm", "bm", "dm", "total"} == set(back["K_m"])
    assert set(ev_mod.MASS_KEYS) | {"robot"} <= set(back["masses_kg"])
    assert back["team"] == 12


def test_diverging_or_impossible_design_is_reported_not_crashed(mission, table43):
    # A bump taller than the wheel has no contact geometry: NaN margins are violations.
    with np.errstate(all="ignore"):
        ev = rovsim.evaluate(replace(table43, h=1.5 * table43.d_w), mission)
    assert not ev.feasible
    assert "bump_clearance" in ev.violated
    # A huge allowable bump makes v, hence drive power, enormous: the mass loop
    # diverges and is reported as an infinite mass, with the fixed masses intact.
    with np.errstate(all="ignore"):
        ev = rovsim.evaluate(replace(table43, h=100.0), mission)
    assert ev.masses["robot"] == math.inf and not ev.mass_converged
    assert "mass" in ev.violated
    assert ev.masses["payload"] == pytest.approx(mission.constants.payload_mass)
    from rovsim.io.jsonout import dumps

    json.loads(dumps(ev.to_dict()))  # the CLI's strict JSON turns inf into null


def test_analytic_layer_does_not_import_pymunk():
    # House rule: only rovsim/sim/ may import pymunk; evaluating a design must not.
    import subprocess
    import sys

    code = (
        "import sys, rovsim; from rovsim.io.mission import load_mission; "
        "rovsim.evaluate(rovsim.named_design('thesis-table-4.3'), load_mission('mars_viking1')); "
        "print('pymunk' in sys.modules)"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "False"
