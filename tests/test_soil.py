"""Wheel-soil interaction (thesis App. A) against hand calculations and identities.

Truths used:
* a hand calculation, written out below, for one wheel of the Table 4.3 design
  carrying W/4 on level ground (W from Table 4.3's own subsystem masses);
* Bekker's compaction resistance is the work of pressing the soil, per unit
  travel: R_c = b ∫_0^z p dz' with p = (k_c/b + k_φ) z'^n, integrated with quad;
* the grouser (blade) thrust is the integral of the Rankine passive pressure
  γ z N_φ + q N_φ + 2c√N_φ over the blade depth, integrated with quad;
* N_φ = tan²(45°+φ/2) = (1+sin φ)/(1-sin φ) (Rankine), and N_φ(30°) = 3;
* scaling laws and limits (z ∝ W^{2/(2n+1)}, F_s → cA + W tanφ as slip·l/K → ∞).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate

from rovsim.model import soil as so
from rovsim.io import units as u

# Hand values below are quoted to 6-7 significant figures; 1e-5 relative covers
# their rounding while still catching any wrong factor or exponent.
HAND_RTOL = 1e-5


def test_one_wheel_carrying_quarter_weight_by_hand(mission, table43):
    r"""Table 4.3 design, level ground, one wheel with W/4; soil of Table 4.1.

    Load.  Table 4.3's masses sum to 30+10+5+3+6+5+12 = 71 lb = 32.20506 kg.
    g = 12.2 ft/s^2 = 3.718560 m/s^2, so W = 119.7564 N and W_w = W/4 = 29.93911 N.

    Soil in SI (1 lbf = 4.448222 N, 1 in = 0.0254 m):
      k_c   = 2.3 lbf/in^1.7  = 10.23091 N / 1.941857e-3 m^1.7 = 5268.621 N/m^1.7
      k_phi = 16.8 lbf/in^2.7 = 74.73012 N / 4.932318e-5 m^2.7 = 1.515112e6 N/m^2.7
      c = 0.3 psi = 2068.427 Pa;  phi = 30 deg, tan phi = 0.5773503;  K = 0.4 in = 0.01016 m
      gamma = 0.0208 lbf/in^3 = 0.09252302 N / 1.638706e-5 m^3 = 5646.100 N/m^3
    Wheel: d_w = 16.94 in = 0.430276 m, b_w = 1.694 in = 0.0430276 m, sqrt(d_w) = 0.6559543.

    Sinkage (A.5), n = 0.7:
      k_c + b_w k_phi = 5268.621 + 65191.62 = 70460.24
      denominator (3-n)(k_c+b k_phi)sqrt(d) = 2.3 * 70460.24 * 0.6559543 = 106303.0
      3 W_w / denominator = 89.81733 / 106303.0 = 8.449181e-4  (ln = -7.076271)
      z_w = (8.449181e-4)^(2/2.4) = exp(-5.896892) = 2.747971e-3 m
    Contact length (A.3): l_w = sqrt((0.430276 - 0.002748)*0.002748) = sqrt(1.174835e-3) = 0.03427586 m
    Contact area (A.4):   A_w = 0.0430276 * 0.03427586 = 1.474808e-3 m^2
    Soil thrust (A.1), slip s = 0.35:
      c A_w = 3.050533 N;  W_w tan phi = 17.28535 N;  sum 20.33589 N
      s l_w / K = 0.35 * 0.03427586 / 0.01016 = 1.180763;  1 - e^-1.180763 = 1 - 0.3070444 = 0.6929556
      F_s = 20.33589 * 0.6929556 = 14.09187 N
    Grouser thrust (A.6 corrected, q = W_w/A_w), h_g = 0.05 d_w = 0.0215138 m, N_phi = tan^2 60 = 3:
      q = 29.93911 / 1.474808e-3 = 20300.34 Pa
      1/2 gamma h_g N_phi = 182.2036 Pa;  q N_phi = 60901.03 Pa;  2 c sqrt(N_phi) = 7165.242 Pa
      F_g = b_w h_g * 68248.48 Pa = 9.256872e-4 m^2 * 68248.48 Pa = 63.17674 N
    Compaction (A.8): exponent (2n+2)/(2n+1) = 1.416667
      (3 W_w/sqrt d)^1.416667 = 136.9262^1.416667 = 1063.382
      (3-n)^1.416667 (n+1) (k_c+b k_phi)^(1/2.4) = 3.254226 * 1.7 * 104.7072 = 579.2598
      R_c = 1063.382 / 579.2598 = 1.835760 N
    Bulldozing (A.9, Wong's form, errata 9), N_c = 37.16, N_gamma = 19.13:
      alpha = acos(1 - 2 z/d) = acos(0.9872269) = 0.1600022 rad
      l_r = z tan^2(30 deg) = z/3 = 9.159904e-4 m
      K_c = (37.16 - 0.5773503) * 0.75 = 27.43699;  K_gamma = (2*19.13/0.5773503 + 1) * 0.75 = 50.45120
      prefactor b sin(alpha+phi)/(2 sin alpha cos phi) = 0.0430276*0.6315889/(2*0.1593204*0.8660254) = 0.09848039 m
      2 z c K_c = 311.9025 N/m;  gamma z^2 K_gamma = 2.151020 N/m;  first term 0.09848039*314.0535 = 30.92811 N
      pi gamma l_r^3 (90-30)/540 = 1.514707e-6 N;  pi c l_r^2/180 = 3.029001e-5 N;  c l_r^2 tan 60 = 3.005957e-3 N
      R_b = 30.93115 N
    Rolling (A.14), f = 0.1: R_r = 2.993911 N
    Drawbar pull (2.7): 14.09187 + 63.17674 - 1.835760 - 30.93115 - 2.993911 = 41.50779 N (72.43894 N without R_b)
    """
    Ww = 0.25 * sum(u.LBM * m for m in (30, 10, 5, 3, 6, 5, 12)) * mission.constants.gravity
    assert Ww == pytest.approx(29.93911, rel=HAND_RTOL)
    s, k, d = mission.soil, mission.constants, table43
    opts = replace(mission.model, bulldozing=True, grouser_surcharge="contact_pressure")
    wf = so.wheel_forces(Ww, d.d_w, d.b_w, s, k, opts)
    assert float(wf.sinkage) == pytest.approx(2.747971e-3, rel=HAND_RTOL)
    assert float(wf.contact_length) == pytest.approx(0.03427586, rel=HAND_RTOL)
    assert float(wf.contact_area) == pytest.approx(1.474808e-3, rel=HAND_RTOL)
    assert float(wf.soil_thrust) == pytest.approx(14.09187, rel=HAND_RTOL)
    assert float(wf.grouser_thrust) == pytest.approx(63.17674, rel=HAND_RTOL)
    assert float(wf.compaction) == pytest.approx(1.835760, rel=HAND_RTOL)
    assert float(wf.bulldozing) == pytest.approx(30.93115, rel=HAND_RTOL)
    assert float(wf.rolling) == pytest.approx(2.993911, rel=HAND_RTOL)
    assert float(wf.drawbar_pull) == pytest.approx(41.50779, rel=HAND_RTOL)
    assert float(wf.resistance) == pytest.approx(1.835760 + 30.93115 + 2.993911, rel=HAND_RTOL)
    # The individual functions give the same numbers.
    assert float(so.sinkage(Ww, d.d_w, d.b_w, s.k_c, s.k_phi, s.n)) == pytest.approx(2.747971e-3, rel=HAND_RTOL)
    assert float(so.compaction_resistance(Ww, d.d_w, d.b_w, s.k_c, s.k_phi, s.n)) == pytest.approx(1.835760, rel=HAND_RTOL)
    # Readings: without bulldozing R_b = 0; without surcharge the q N_phi term goes:
    # F_g = 9.256872e-4 * (182.2036 + 7165.242) = 6.801393 N.
    off = so.wheel_forces(Ww, d.d_w, d.b_w, s, k, replace(opts, bulldozing=False))
    assert float(off.bulldozing) == 0.0
    assert float(off.drawbar_pull) == pytest.approx(72.43894, rel=HAND_RTOL)
    none = so.wheel_forces(Ww, d.d_w, d.b_w, s, k, replace(opts, grouser_surcharge="none"))
    assert float(none.grouser_thrust) == pytest.approx(6.801393, rel=HAND_RTOL)


def test_compaction_is_work_of_pressing_soil(mission, table43):
    """R_c (A.8) = b ∫_0^{z_w} (k_c/b + k_φ) z^n dz with z_w from A.5 (Bekker)."""
    s, d = mission.soil, table43
    for W in (5.0, 30.0, 120.0):
        z = float(so.sinkage(W, d.d_w, d.b_w, s.k_c, s.k_phi, s.n))
        work = integrate.quad(lambda x: d.b_w * (s.k_c / d.b_w + s.k_phi) * x**s.n, 0.0, z, epsrel=1e-13)[0]
        rc = float(so.compaction_resistance(W, d.d_w, d.b_w, s.k_c, s.k_phi, s.n))
        assert rc == pytest.approx(work, rel=1e-10)


def test_grouser_thrust_is_integral_of_passive_pressure(mission, table43):
    """Bekker's blade: F = b ∫_0^{h_g} (γ z N_φ + q N_φ + 2c√N_φ) dz."""
    s, d = mission.soil, table43
    nphi = math.tan(math.pi / 4 + s.friction_angle / 2) ** 2
    hg = 0.05 * d.d_w
    for q in (0.0, 2.0e4):
        p = lambda z: s.unit_weight * z * nphi + q * nphi + 2 * s.cohesion * math.sqrt(nphi)  # noqa: E731
        F = d.b_w * integrate.quad(p, 0.0, hg, epsrel=1e-13)[0]
        got = float(so.grouser_thrust(d.b_w, hg, s.unit_weight, s.cohesion, s.friction_angle, q))
        assert got == pytest.approx(F, rel=1e-12)


@settings(max_examples=50, deadline=None)
@given(phi=st.floats(0.01, 1.4))
def test_flow_value_is_rankine_passive_coefficient(phi):
    assert float(so.flow_value(phi)) == pytest.approx((1 + math.sin(phi)) / (1 - math.sin(phi)), rel=1e-10)


def test_flow_value_at_30_degrees_is_three():
    assert float(so.flow_value(math.radians(30))) == pytest.approx(3.0, rel=1e-14)


def test_soil_thrust_limits(mission):
    s = mission.soil
    W, A, l = 30.0, 1.5e-3, 0.034
    full = s.cohesion * A + W * math.tan(s.friction_angle)  # Mohr-Coulomb maximum
    # slip*l/K -> infinity: full shear strength mobilised
    assert float(so.soil_thrust(W, A, l, s.cohesion, s.friction_angle, 0.999, 1e-9)) == pytest.approx(full, rel=1e-14)
    # no slip: no thrust
    assert float(so.soil_thrust(W, A, l, s.cohesion, s.friction_angle, 0.0, s.shear_modulus_K)) == 0.0


def test_bulldozing_vanishes_without_sinkage(mission, table43):
    s, d = mission.soil, table43
    rb0 = so.bulldozing_resistance(0.0, d.d_w, d.b_w, s.cohesion, s.friction_angle, s.unit_weight, s.bearing_Nc, s.bearing_Ngamma)
    assert float(rb0) == 0.0


def test_rolling_resistance_eq_a14():
    assert float(so.rolling_resistance(40.0, 0.1)) == pytest.approx(4.0, rel=1e-15)


def test_lifted_wheel_gives_no_force(mission, table43):
    wf = so.wheel_forces(np.array([-5.0, 0.0]), table43.d_w, table43.b_w, mission.soil, mission.constants,
                         replace(mission.model, bulldozing=True))
    for name in ("sinkage", "contact_length", "soil_thrust", "grouser_thrust", "compaction", "bulldozing", "rolling"):
        np.testing.assert_array_equal(getattr(wf, name), [0.0, 0.0], err_msg=name)


@settings(max_examples=80, deadline=None)
@given(W=st.floats(0.1, 1e3), ratio=st.floats(1.001, 10.0), d=st.floats(0.1, 1.5), bfrac=st.floats(0.05, 0.5))
def test_sinkage_rises_with_load_by_its_scaling_law(mission, W, ratio, d, bfrac):
    s = mission.soil
    b = bfrac * d
    z1 = float(so.sinkage(W, d, b, s.k_c, s.k_phi, s.n))
    z2 = float(so.sinkage(W * ratio, d, b, s.k_c, s.k_phi, s.n))
    assert z2 > z1 > 0
    assert z2 / z1 == pytest.approx(ratio ** (2 / (2 * s.n + 1)), rel=1e-12)  # A.5: z ∝ W^{2/(2n+1)}


@settings(max_examples=60, deadline=None)
@given(W=st.floats(0.5, 500.0), dW=st.floats(0.01, 100.0))
def test_resistances_and_thrusts_rise_with_load(mission, table43, W, dW):
    opts = replace(mission.model, bulldozing=True)
    a = so.wheel_forces(W, table43.d_w, table43.b_w, mission.soil, mission.constants, opts)
    b = so.wheel_forces(W + dW, table43.d_w, table43.b_w, mission.soil, mission.constants, opts)
    for name in ("sinkage", "contact_length", "soil_thrust", "compaction", "bulldozing", "rolling"):
        assert float(getattr(b, name)) > float(getattr(a, name)), name


# ----------------------------------------------------------------------------
# soil_thrust = "janosi_hanamoto": the shear stress averaged over the contact
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("slip", [0.05, 0.35, 0.9])
def test_janosi_hanamoto_thrust_is_integral_of_shear_over_the_patch(mission, table43, slip):
    """F = b ∫_0^lw τ(x) dx with τ = (c + p tanφ)(1 - e^{-j/K}), j = s·x, p = W/(b lw) uniform.

    quad integrates the shear-displacement law directly; the closed form must
    agree to quad's tolerance (1e-12 requested, 1e-10 asserted)."""
    s, d = mission.soil, table43
    W = 30.0
    z = float(so.sinkage(W, d.d_w, d.b_w, s.k_c, s.k_phi, s.n))
    lw = float(so.contact_length(z, d.d_w))
    A = d.b_w * lw
    p = W / A
    tau = lambda x: (s.cohesion + p * math.tan(s.friction_angle)) * (1.0 - math.exp(-slip * x / s.shear_modulus_K))  # noqa: E731
    F = d.b_w * integrate.quad(tau, 0.0, lw, epsrel=1e-12)[0]
    got = float(so.soil_thrust_janosi_hanamoto(W, A, lw, s.cohesion, s.friction_angle, slip, s.shear_modulus_K))
    assert got == pytest.approx(F, rel=1e-10)
    # The printed Eq. (A.1) is the shear at the rear of the patch (x = lw) times the area: never less.
    printed = float(so.soil_thrust(W, A, lw, s.cohesion, s.friction_angle, slip, s.shear_modulus_K))
    assert printed == pytest.approx(A * tau(lw), rel=1e-12)
    assert printed > got


def test_janosi_hanamoto_thrust_limits(mission):
    s = mission.soil
    W, A, lw = 30.0, 1.5e-3, 0.034
    full = s.cohesion * A + W * math.tan(s.friction_angle)
    # s lw / K -> infinity: both forms mobilise the full Mohr-Coulomb strength.
    # With s lw/K = 0.999*0.034/1e-9 = 3.4e7 the averaged factor is 1 - 1/3.4e7 (rel 3e-8 below full).
    for f in (so.soil_thrust, so.soil_thrust_janosi_hanamoto):
        assert float(f(W, A, lw, s.cohesion, s.friction_angle, 0.999, 1e-9)) == pytest.approx(full, rel=1e-7)
    # s lw / K -> 0: 1 - (1 - e^{-x})/x = x/2 - x^2/6 + ..., so factor/(x/2) = 1 - x/3; at x = 1e-6 that is 3e-7 off.
    K = 0.0254
    x = 1e-6
    slip = x * K / lw  # so that s lw / K = 1e-6
    got = float(so.soil_thrust_janosi_hanamoto(W, A, lw, s.cohesion, s.friction_angle, slip, K))
    assert got == pytest.approx(full * x / 2.0, rel=1e-6)
    # no slip, no thrust (and no division by zero)
    assert float(so.soil_thrust_janosi_hanamoto(W, A, lw, s.cohesion, s.friction_angle, 0.0, K)) == 0.0


def test_table43_wheel_thrust_factors_by_hand(mission, table43):
    """Table 4.3 wheel with W/4 = 29.93911 N: s lw/K = 1.180763 (hand calculation above).

    printed factor 1 - e^{-1.180763} = 0.6929556;
    averaged factor 1 - (1 - 0.3070444)/1.180763 = 1 - 0.5868741 = 0.4131259;
    F_s = 20.33589 N x 0.4131259 = 8.401281 N (printed: 14.09187 N)."""
    s, k, d = mission.soil, mission.constants, table43
    Ww = 0.25 * sum(u.LBM * m for m in (30, 10, 5, 3, 6, 5, 12)) * k.gravity
    jh = so.wheel_forces(Ww, d.d_w, d.b_w, s, k, replace(mission.model, soil_thrust="janosi_hanamoto"))
    assert float(jh.soil_thrust) == pytest.approx(8.401281, rel=HAND_RTOL)
    pr = so.wheel_forces(Ww, d.d_w, d.b_w, s, k, replace(mission.model, soil_thrust="printed"))
    assert float(pr.soil_thrust) == pytest.approx(14.09187, rel=HAND_RTOL)
