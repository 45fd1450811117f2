"""Wheel loads on the mean slope (drive power, Eq. 2.8) and in the sinkage limit.

Truths: a hand calculation of the B.4/B.5 axle loads and of Bekker's
compaction resistance (A.8) for the Table 4.3 geometry, written out below;
Jensen's inequality (R_c is convex in the load, exponent (2n+2)/(2n+1) > 1, so
unequal loads resist more than equal ones of the same sum); and the limiting
case ε = 0, θ = 0 where both readings coincide.
"""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from rovsim.model import evaluation as ev
from rovsim.model import mechanics as mech
from rovsim.model import soil as so

HAND_RTOL = 1e-6  # hand values carry 7 significant figures


def test_axle_wheel_loads_by_hand(table43):
    """Table 4.3 (axle reading): B = 0.710184 m, ε = 0.1112012 m, z_cg = d/2 + 3 in = 0.291338 m.

    At θ = 0.05 rad, W = 120 N: cos = 0.9987503, sin = 0.04997917.
      R1 = 120/0.710184 [(0.355092 + 0.1112012) 0.9987503 - 0.291338 x 0.04997917]
         = 168.9703 x [0.4657105 - 0.01456083] = 168.9703 x 0.4511496 = 76.23089 N
      R2 = 120 cos θ - R1 = 119.8500 - 76.23089 = 43.61915 N
    Per wheel: 38.11544 N front and 21.80957 N rear (equal split: 29.96251 N)."""
    d = table43
    zcg = 0.5 * d.d_w + 3 * 0.0254
    f, r = mech.slope_wheel_loads(120.0, d.B, d.eps, zcg, 0.05, "axle")
    assert float(f) == pytest.approx(38.11544, rel=HAND_RTOL)
    assert float(r) == pytest.approx(21.80957, rel=HAND_RTOL)
    fe, re_ = mech.slope_wheel_loads(120.0, d.B, d.eps, zcg, 0.05, "equal")
    assert float(fe) == float(re_) == pytest.approx(29.96251, rel=HAND_RTOL)
    assert float(2 * (f + r)) == pytest.approx(4 * float(fe), rel=1e-12)  # same total W cos θ


def test_slope_resistance_axle_vs_equal(mission, table43):
    """R_slope less gravity = Σ_wheels (R_c + R_r); R_r sums to f W cosθ either way, and the
    axle reading's R_c exceeds the equal one's by Jensen's inequality."""
    d, s = table43, mission.soil
    zcg = 0.5 * d.d_w + 3 * 0.0254
    W, th = 120.0, 0.05
    m_axle = mission.replace(**{"model.slope_wheel_loads": "axle"})
    m_equal = mission.replace(**{"model.slope_wheel_loads": "equal"})
    rc = lambda w: float(so.compaction_resistance(w, d.d_w, d.b_w, s.k_c, s.k_phi, s.n))  # noqa: E731
    f = mission.constants.rolling_friction
    hand_axle = 2 * (rc(38.11544) + rc(21.80957)) + f * W * math.cos(th)
    hand_equal = 4 * rc(29.96251) + f * W * math.cos(th)
    assert float(ev.slope_soil_resistance(W, th, d, zcg, m_axle)) == pytest.approx(hand_axle, rel=1e-6)
    assert float(ev.slope_soil_resistance(W, th, d, zcg, m_equal)) == pytest.approx(hand_equal, rel=1e-6)
    assert hand_axle > hand_equal
    # ε = 0 on level ground: both readings give W/4 per wheel.
    level = replace(d, eps=0.0)
    assert float(ev.slope_soil_resistance(W, 0.0, level, zcg, m_axle)) == pytest.approx(
        float(ev.slope_soil_resistance(W, 0.0, level, zcg, m_equal)), rel=1e-14)


def test_sinkage_limit_uses_heaviest_wheel(mission, table43):
    """The margin is the A.5 sinkage of the front wheel, W(B/2 + ε)/(2B) on level ground."""
    d, s = table43, mission.soil
    e = ev.evaluate(d, mission, team=12)
    W = e.masses["robot"] * mission.constants.gravity
    front = W * (0.5 * d.B + d.eps) / (2 * d.B)
    z = (3 * front / ((3 - s.n) * (s.k_c + d.b_w * s.k_phi) * math.sqrt(d.d_w))) ** (2 / (2 * s.n + 1))  # A.5
    assert e.margins["sinkage_limit"] == pytest.approx(z - mission.constants.max_sinkage_ratio * d.d_w, rel=1e-12)
    eq = ev.evaluate(d, mission.replace(**{"model.slope_wheel_loads": "equal"}), team=12)
    We = eq.masses["robot"] * mission.constants.gravity
    ze = (3 * We / 4 / ((3 - s.n) * (s.k_c + d.b_w * s.k_phi) * math.sqrt(d.d_w))) ** (2 / (2 * s.n + 1))
    assert eq.margins["sinkage_limit"] == pytest.approx(ze - mission.constants.max_sinkage_ratio * d.d_w, rel=1e-12)
