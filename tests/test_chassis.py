"""Chassis stresses (thesis App. C) against beam theory and hand calculations.

Truths used:
* σ = 6M/(b h²) is the elastic section modulus of a b x h rectangle (C.2);
* on level ground the chassis is a simply supported beam of span B with the
  weight at the CoG, a = B/2 + ε from the rear and b = B/2 - ε from the front
  axle: M_max = P a b / B (any strength-of-materials text);
* the remaining terms are hand-evaluated from the printed equations (C.3-C.32,
  with the readings of docs/thesis-notes.md) for forces chosen here, not
  computed by rovsim.model.mechanics.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rovsim.model import chassis as ch
from rovsim.model.mechanics import AxleForces

# Every expected value is a closed-form expression evaluated in double precision.
RTOL = 1e-12

W, B, eps, zcg, zch, bc, hc = 120.0, 0.7, 0.11, 0.29, 0.215, 0.008, 0.012


def test_bending_stress_section_modulus():
    # M = 10 N m on 8 mm x 12 mm: Z = b h^2/6 = 0.008*1.44e-4/6 = 1.92e-7 m^3 -> 52.083 MPa
    assert float(ch.bending_stress(10.0, 0.008, 0.012)) == pytest.approx(10.0 / 1.92e-7, rel=RTOL)
    assert float(ch.bending_stress(-10.0, 0.008, 0.012)) == pytest.approx(10.0 / 1.92e-7, rel=RTOL)


def test_level_ground_is_simply_supported_beam():
    a, b = 0.5 * B + eps, 0.5 * B - eps
    M = W * a * b / B  # P a b / L
    assert float(ch.slope_stress(W, B, eps, zcg, zch, bc, hc, 0.0)) == pytest.approx(6 * M / (bc * hc * hc), rel=RTOL)
    # crosshill at 0: one side beam carries half the weight (C.11 with θ = 0)
    assert float(ch.crosshill_stress(W, B, B, 0.04, eps, zcg, bc, hc, 0.0)) == pytest.approx(3 * M / (bc * hc * hc), rel=RTOL)


def test_slope_stress_hand_evaluation():
    th = 0.6
    c, s = math.cos(th), math.sin(th)
    R1 = W / B * ((0.5 * B + eps) * c - zcg * s)  # B.4
    R2 = W / B * ((0.5 * B - eps) * c + zcg * s)  # B.5
    Wf, Wr = R1 / c, R2 / c  # C.3, C.4
    ax = max(Wf * s, Wr * s) / (bc * hc)  # C.5, C.6
    Mw = 0.5 * W * (zcg - zch) * s  # C.7 with the chassis height of the reading
    Mf = R1 * zch * math.tan(th)  # C.8
    M = Mf + Wf * (0.5 * B - eps) + Mw  # C.10
    assert float(ch.slope_stress(W, B, eps, zcg, zch, bc, hc, th)) == pytest.approx(6 * M / (bc * hc * hc) + ax, rel=RTOL)


def test_crosshill_stress_hand_evaluation():
    th, C, bw = 0.5, 0.7, 0.043
    Ws = W * (0.5 + zcg / (C + bw) * math.tan(th))  # C.11
    Wf = Ws * (0.5 * B + eps) / B  # C.12 read as the front share (erratum 18)
    M = Wf * (0.5 * B - eps)  # C.13
    sig = 6 * M * math.cos(th) / (bc * hc * hc) + 6 * M * math.sin(th) / (bc * bc * hc)  # C.14 + C.15
    assert float(ch.crosshill_stress(W, B, C, bw, eps, zcg, bc, hc, th)) == pytest.approx(sig, rel=RTOL)


FRONT = AxleForces(R1=80.0, R2=60.0, FT1=30.0, FT2=20.0, alpha=0.4, pitch=0.0)
REAR = AxleForces(R1=70.0, R2=90.0, FT1=25.0, FT2=35.0, alpha=0.3, pitch=0.0)
DW = 0.43


def _bump_hand(front, rear):
    area = bc * hc
    arm = 0.5 * B - eps
    # front climb, C.17-C.23
    Wf, Wr = math.hypot(front.R1, front.FT1), math.hypot(front.R2, front.FT2)
    b1, b2 = math.atan(front.FT1 / front.R1), math.atan(front.FT2 / front.R2)
    ax = max(abs(Wf * math.cos(front.alpha + b1)), abs(Wr * math.sin(b2))) / area
    M = 0.5 * DW * front.FT1 + Wf * arm * math.sin(front.alpha + b1)
    s_front = 6 * M / (bc * hc * hc) + ax
    # rear climb, C.24-C.26
    Wf, Wr = math.hypot(rear.R1, rear.FT1), math.hypot(rear.R2, rear.FT2)
    b1, b2 = math.atan(rear.FT1 / rear.R1), math.atan(rear.FT2 / rear.R2)
    ax = max(abs(Wf * math.sin(b1)), abs(Wr * math.cos(rear.alpha + b2))) / area
    M = 0.5 * DW * rear.FT1 + Wf * arm * math.cos(b1)
    s_rear = 6 * M / (bc * hc * hc) + ax
    return s_front, s_rear


def test_bump_stress_hand_evaluation():
    s_front, s_rear = _bump_hand(FRONT, REAR)
    assert float(ch.bump_stress(FRONT, REAR, B, eps, DW, bc, hc)) == pytest.approx(max(s_front, s_rear), rel=RTOL)
    # swapping which climb dominates: scale the rear forces down
    small = AxleForces(*(0.01 * np.array([REAR.R1, REAR.R2, REAR.FT1, REAR.FT2])), alpha=REAR.alpha, pitch=0.0)
    s_front, s_rear = _bump_hand(FRONT, small)
    assert float(ch.bump_stress(FRONT, small, B, eps, DW, bc, hc)) == pytest.approx(max(s_front, s_rear), rel=RTOL)


@pytest.mark.parametrize("c32", ["cos", "sin"])
def test_ditch_stress_hand_evaluation(c32):
    p = 0.15
    fr = AxleForces(80.0, 60.0, 30.0, 20.0, alpha=0.4, pitch=p)
    rr = AxleForces(70.0, 90.0, 25.0, 35.0, alpha=0.3, pitch=p)
    area, arm = bc * hc, 0.5 * B - eps
    Mw = 0.5 * W * (zcg - zch) * math.sin(p)  # C.7 with θ = θ'
    Wf, Wr = math.hypot(80.0, 30.0), math.hypot(60.0, 20.0)
    b1, b2 = math.atan(30.0 / 80.0), math.atan(20.0 / 60.0)
    ax = max(abs(Wf * math.cos(0.4 + b1 - p)), abs(Wr * math.sin(b2 - p))) / area  # C.27, C.28
    sf = 6 * (0.5 * DW * 30.0 + Wf * arm * math.sin(0.4 + b1 - p) + Mw) / (bc * hc * hc) + ax  # C.29
    Wf, Wr = math.hypot(70.0, 25.0), math.hypot(90.0, 35.0)
    b1, b2 = math.atan(25.0 / 70.0), math.atan(35.0 / 90.0)
    ax = max(abs(Wf * math.sin(b1 + p)), abs(Wr * math.cos(0.3 + b2 + p))) / area  # C.30, C.31
    trig = math.cos(b1 + p) if c32 == "cos" else math.sin(b1 + p)  # C.32 (erratum 20: cos)
    sr = 6 * (0.5 * DW * 25.0 + Wf * arm * trig + Mw) / (bc * hc * hc) + ax
    got = ch.ditch_stress(fr, rr, W, B, eps, zcg, zch, DW, bc, hc, c32=c32)
    assert float(got) == pytest.approx(max(sf, sr), rel=RTOL)


def test_stress_scales_with_weight():
    # Every App. C stress is linear in the loads (statics): doubling W doubles σ.
    a = ch.slope_stress(W, B, eps, zcg, zch, bc, hc, 0.7)
    b = ch.slope_stress(2 * W, B, eps, zcg, zch, bc, hc, 0.7)
    assert float(b) == pytest.approx(2 * float(a), rel=RTOL)


# ----------------------------------------------------------------------------
# Downhill stress: which axle carries the worst moment (docs/thesis-notes.md)
# ----------------------------------------------------------------------------
def _beam_by_statics(W, B, eps, zcg, zch, theta):
    """Free-body balance of the robot on a signed slope θ, solved with numpy.linalg.solve,
    then the chassis bending-moment diagram at its four corner points.

    Body frame: x forward along the slope, y slope-normal; contacts at (±B/2, 0),
    beam at height zch, CoG at (ε, zcg).  Unknowns R1, R2, T1, T2 (normal and
    tangential ground forces on the front and rear axles); equations ΣF_x, ΣF_y,
    ΣM about the rear contact, and the thesis's quasi-static assumption that each
    axle's resultant is vertical (T_i = R_i tan θ, so W_f = R_1/cos θ, C.3).
    The moment at a section x_s is the sum of the moments about (x_s, zch) of the
    external loads ahead of it (rigid wheel struts and CoG mast)."""
    gx, gy = -W * math.sin(theta), -W * math.cos(theta)
    A = np.array([
        [0.0, 0.0, 1.0, 1.0],  # ΣF_x: T1 + T2 + gx = 0
        [1.0, 1.0, 0.0, 0.0],  # ΣF_y: R1 + R2 + gy = 0
        [B, 0.0, 0.0, 0.0],  # ΣM about rear contact (-B/2, 0): R1 B + (ε + B/2) gy - zcg gx = 0
        [-math.tan(theta), 0.0, 1.0, 0.0],  # T1 = R1 tan θ
    ])
    rhs = np.array([-gx, -gy, -(eps + 0.5 * B) * gy + zcg * gx, 0.0])
    R1, R2, T1, T2 = np.linalg.solve(A, rhs)
    loads = [((0.5 * B, 0.0), (T1, R1)), ((-0.5 * B, 0.0), (T2, R2)), ((eps, zcg), (gx, gy))]

    def moment(xs):
        return sum((px - xs) * fy - (py - zch) * fx for (px, py), (fx, fy) in loads if px > xs)

    d = 1e-9
    return dict(R1=R1, R2=R2, front_joint=moment(0.5 * B - d), cog_front=moment(eps + d),
                cog_rear=moment(eps - d), rear_joint=moment(-0.5 * B + d))


TABLE43_LIKE = dict(W=120.1, B=0.7102, eps=0.1112, zcg=0.2914, zch=0.2152)  # Table 4.3 geometry (axle reading), SI


@pytest.mark.parametrize("theta_dn", [0.2, 0.5, 0.6964])
def test_downhill_axle_carries_the_worst_moment(theta_dn):
    g = TABLE43_LIKE
    beam = _beam_by_statics(g["W"], g["B"], g["eps"], g["zcg"], g["zch"], -theta_dn)
    # The solve reproduces B.4/B.5 at -θ_dn, and the downhill (front) axle is the heavier one.
    R1, R2 = (g["W"] / g["B"] * ((0.5 * g["B"] + g["eps"]) * math.cos(theta_dn) + g["zcg"] * math.sin(theta_dn)),
              g["W"] / g["B"] * ((0.5 * g["B"] - g["eps"]) * math.cos(theta_dn) - g["zcg"] * math.sin(theta_dn)))
    assert beam["R1"] == pytest.approx(R1, rel=1e-12) and beam["R2"] == pytest.approx(R2, rel=1e-12)
    assert R1 > R2
    # Across the CoG the moment jumps by the couple of the along-slope weight, W sinθ (zcg - zch):
    couple = g["W"] * math.sin(theta_dn) * (g["zcg"] - g["zch"])
    assert beam["cog_rear"] - beam["cog_front"] == pytest.approx(-couple, rel=1e-6)
    # The largest moment of the diagram is on the downhill axle's side of the CoG.
    pts = {k: abs(beam[k]) for k in ("front_joint", "cog_front", "cog_rear", "rear_joint")}
    assert max(pts, key=pts.get) in ("front_joint", "cog_front")
    # "downhill_axle" (C.10 on the downhill axle, magnitudes) bounds every point of the diagram;
    # "mirrored_uphill" (the uphill axle) falls below it near the tipping limit θ_dn = 0.6964 rad.
    bc_, hc_ = 0.00826, 0.01224
    area = bc_ * hc_
    ax = max(R1, R2) * math.tan(theta_dn) / area  # C.5/C.6: W_f sinθ = R1 tanθ
    worst = 6 * max(pts.values()) / (bc_ * hc_**2) + ax
    down = float(ch.downhill_stress(g["W"], g["B"], g["eps"], g["zcg"], g["zch"], bc_, hc_, theta_dn, "downhill_axle"))
    mirrored = float(ch.downhill_stress(g["W"], g["B"], g["eps"], g["zcg"], g["zch"], bc_, hc_, theta_dn, "mirrored_uphill"))
    assert down >= worst
    if theta_dn > 0.69:
        assert mirrored < worst


def test_downhill_axle_stress_hand_evaluation():
    th = 0.6
    c, s, t = math.cos(th), math.sin(th), math.tan(th)
    R1 = W / B * ((0.5 * B + eps) * c + zcg * s)  # B.4 at -θ: the downhill front axle
    R2 = W / B * ((0.5 * B - eps) * c - zcg * s)  # B.5 at -θ
    Wf, Wr = R1 / c, R2 / c  # C.3, C.4
    ax = max(Wf * s, Wr * s) / (bc * hc)  # C.5, C.6
    M = R1 * zch * t + Wf * (0.5 * B - eps) + 0.5 * W * (zcg - zch) * s  # |C.8| + W_f(B/2 - ε) + |C.7|
    got = float(ch.downhill_stress(W, B, eps, zcg, zch, bc, hc, th, "downhill_axle"))
    assert got == pytest.approx(6 * M / (bc * hc * hc) + ax, rel=RTOL)
    # mirrored reading: the uphill equations with ε -> -ε
    assert float(ch.downhill_stress(W, B, eps, zcg, zch, bc, hc, th, "mirrored_uphill")) == pytest.approx(
        float(ch.slope_stress(W, B, -eps, zcg, zch, bc, hc, th)), rel=RTOL)
    with pytest.raises(ValueError, match="downhill_stress reading"):
        ch.downhill_stress(W, B, eps, zcg, zch, bc, hc, th, "uphill")


def test_downhill_axle_bound_over_random_geometries():
    """2000 seeded random robots (B 0.2-2 m, |ε| < 0.45 B, CoG 1-50 cm above the beam) on downhill
    slopes up to their tipping limit B.2: the beam's largest moment is always on the downhill
    axle's side, and the "downhill_axle" stress always bounds the beam's (statics by linalg.solve)."""
    rng = np.random.default_rng(20261217)
    for _ in range(2000):
        B_ = rng.uniform(0.2, 2.0)
        e_ = rng.uniform(-0.45, 0.45) * B_
        zch_ = 0.5 * rng.uniform(0.1, 1.0)
        zcg_ = zch_ + rng.uniform(0.01, 0.5)
        th = rng.uniform(0.01, 0.999) * math.atan((0.5 * B_ - e_) / zcg_)
        beam = _beam_by_statics(100.0, B_, e_, zcg_, zch_, -th)
        pts = {k: abs(beam[k]) for k in ("front_joint", "cog_front", "cog_rear", "rear_joint")}
        assert max(pts, key=pts.get) in ("front_joint", "cog_front")
        worst = 6 * max(pts.values()) / (0.01 * 0.02**2) + max(beam["R1"], beam["R2"]) * math.tan(th) / (0.01 * 0.02)
        assert float(ch.downhill_stress(100.0, B_, e_, zcg_, zch_, 0.01, 0.02, th)) >= worst * (1 - 1e-12)
