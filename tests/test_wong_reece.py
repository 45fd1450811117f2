"""Wong-Reece rigid wheel (rovsim.model.wong_reece) against independent truths.

* The vectorised fixed Gauss-Legendre quadrature against scipy's adaptive
  ``quad`` of stress distributions written out again here, scalar, from
  Wong & Reece (1967): σ front/rear, j, τ (Janosi-Hanamoto).
* A peer implementation as an oracle, on a published input set: Wong & Reece
  (1967) Part I, Table 1, compact sand (c = 0.1 psi, φ = 33.3°, k1 = 20,
  k2 = 2.5, n = 0.47, K = 1.5 in; wheel r = 24.7 in, b = 6 in, W = 2006 lb;
  slip 0.228, c1 = 0.43, c2 = 0.32), as transcribed in jcmadsen/pyTerramechanics
  (plot_WongReece.py, commit 11ef69d).  That repository's WongReece.py (scipy
  quad + fsolve, inch-pound units) was run unchanged at that commit: it gives
  θ1 = 0.6379716580 rad (36.553°) and drawbar pull 295.86427 lb.  Its pressure
  law is (k1 + k2 b)(z/b)^n, which for this b is Bekker's (k_c/b + k_φ) z^n with
  k_c = 0, k_φ = (k1 + k2 b)/b^n.
* A limiting case with a closed form: without shear (c = 0, φ = 0) and with the
  peak at the rear (c1 = c2 = 0) the wheel is Bekker's, and its motion
  resistance r b ∫σ sinθ dθ is exactly the work of pressing the soil,
  b (k_c/b + k_φ) z^(n+1)/(n+1) (the identity behind Eq. A.8).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from rovsim.model import wong_reece as wr

IN, LBF = 0.0254, 4.4482216152605  # exact definitions of the inch and the pound-force


def _mars(mission, c1=0.43, c2=0.32):
    s = mission.soil
    return wr.WongReeceSoil(s.cohesion, s.friction_angle, s.k_c, s.k_phi, s.n, s.shear_modulus_K, c1, c2)


def _quad_integrals(t1, r, b, slip, so):
    """Load, thrust, resistance by adaptive quad of the scalar stress laws (independent of the module)."""
    tm = (so.c1 + so.c2 * slip) * t1
    k = so.k_c / b + so.k_phi

    def sigma(th):
        te = th if th >= tm else t1 - th / tm * (t1 - tm)
        return k * r**so.n * max(math.cos(te) - math.cos(t1), 0.0) ** so.n

    def tau(th):
        j = r * ((t1 - th) - (1 - slip) * (math.sin(t1) - math.sin(th)))
        return (so.cohesion + sigma(th) * math.tan(so.friction_angle)) * (1 - math.exp(-j / so.shear_modulus_K))

    def q(f):
        opts = dict(epsabs=0.0, epsrel=1e-12, limit=200)
        return r * b * (integrate.quad(f, 0.0, tm, **opts)[0] + integrate.quad(f, tm, t1, **opts)[0])

    return (q(lambda t: sigma(t) * math.cos(t) + tau(t) * math.sin(t)), q(lambda t: tau(t) * math.cos(t)),
            q(lambda t: sigma(t) * math.sin(t)))


@pytest.mark.parametrize("t1,slip", [(0.05, 0.1), (0.19, 0.35), (0.45, 0.8)])
def test_fixed_quadrature_matches_adaptive_quad(mission, table43, t1, slip):
    so = _mars(mission)
    r, b = 0.5 * table43.d_w, table43.b_w
    load, thrust, res, _ = wr.contact_integrals(np.array([t1]), r, b, slip, so)
    q_load, q_thrust, q_res = _quad_integrals(t1, r, b, slip, so)
    # 16 nodes per region after the endpoint substitutions: measured error ~2e-9; 1e-7 leaves margin.
    assert float(load[0]) == pytest.approx(q_load, rel=1e-7)
    assert float(thrust[0]) == pytest.approx(q_thrust, rel=1e-7)
    assert float(res[0]) == pytest.approx(q_res, rel=1e-7)


def test_wong_reece_1967_compact_sand_against_peer_oracle():
    n, b, r = 0.47, 6.0, 24.7
    kphi = (20.0 + 2.5 * b) / b**n * LBF / IN ** (n + 2)  # lbf/in^(n+2) -> N/m^(n+2)
    so = wr.WongReeceSoil(0.1 * LBF / IN**2, math.radians(33.3), 0.0, kphi, n, 1.5 * IN, 0.43, 0.32)
    w = wr.solve_wheel(2006.0 * LBF, 2 * r * IN, b * IN, 0.228, so)
    # The oracle's fsolve closes the load balance to 1e-13 lb; its quad to ~1e-10: 1e-7 covers both.
    assert float(w.theta1) == pytest.approx(0.6379716580, rel=1e-7)
    assert float(w.drawbar_pull) == pytest.approx(295.86427 * LBF, rel=1e-6)
    assert float(w.load) == pytest.approx(2006.0 * LBF, rel=1e-12)
    assert float(w.theta_m) == pytest.approx((0.43 + 0.32 * 0.228) * 0.6379716580, rel=1e-7)


@pytest.mark.parametrize("W", [2.0, 30.0, 150.0])
def test_without_shear_resistance_is_work_of_pressing_soil(mission, table43, W):
    s = mission.soil
    so = wr.WongReeceSoil(0.0, 0.0, s.k_c, s.k_phi, s.n, s.shear_modulus_K, 0.0, 0.0)
    w = wr.solve_wheel(W, table43.d_w, table43.b_w, 0.35, so)
    b, z = table43.b_w, float(w.sinkage)
    work = b * (s.k_c / b + s.k_phi) * z ** (s.n + 1) / (s.n + 1)
    assert float(w.resistance) == pytest.approx(work, rel=1e-7)  # quadrature error only
    assert float(w.thrust) == 0.0
    assert float(w.load) == pytest.approx(W, rel=1e-12)


def test_load_balance_lifted_wheels_and_batch_independence(mission, table43):
    so = _mars(mission)
    W = np.array([0.0, -3.0, 1.0, 30.0, 300.0])
    w = wr.solve_wheel(W, table43.d_w, table43.b_w, 0.35, so)
    assert np.all(np.asarray(w.sinkage)[:2] == 0.0) and np.all(np.asarray(w.thrust)[:2] == 0.0)
    np.testing.assert_allclose(np.asarray(w.load)[2:], W[2:], rtol=1e-12)
    # A wheel's answer does not depend on the batch it is solved in (fixed iteration counts).
    alone = wr.solve_wheel(30.0, table43.d_w, table43.b_w, 0.35, so)
    assert float(alone.resistance) == pytest.approx(float(np.asarray(w.resistance)[3]), rel=1e-14)
