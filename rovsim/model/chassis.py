"""Chassis stresses of the ladder frame (thesis App. C).

The chassis is a beam of rectangular section b_c x h_c (horizontal x
vertical thickness), loaded by the wheel forces and by the robot's weight
concentrated at the CoG (Eq. C.1: σ_max = σ_bend + σ_axial, with the larger of
the front and rear axial stresses and σ_bend = 6 M_max / (b_c h_c^2), Eq. C.2).

As in the thesis, the forces are the per-axle forces of App. B applied to one
beam section.  Moments and stresses are taken as magnitudes.  Where the
thesis's lever arms use the wheel diameter d_w as the chassis height
(C.7, C.8), we use the chassis height z_chassis of the chosen CoG reading
(equal to d_w under the "clearance" reading, so the printed equations are
recovered exactly).  Units: forces [N], lengths [m], angles [rad], stresses [Pa].
"""

from __future__ import annotations

import numpy as np

from rovsim.model.mechanics import AxleForces, slope_axle_loads

__all__ = [
    "bending_stress",
    "slope_stress",
    "downhill_stress",
    "crosshill_stress",
    "bump_stress",
    "ditch_stress",
]


def bending_stress(M, b_c, h_c):
    r"""Bending stress of the rectangular section, Eq. (C.2): :math:`6M/(b_ch_c^2)` [Pa].

    Parameters
    ----------
    M : numeric
        Bending moment [N m].
    b_c, h_c : numeric
        Horizontal and vertical section thickness [m].
    """
    return 6.0 * np.abs(M) / (b_c * h_c * h_c)  # Eq. (C.2)


def slope_stress(W, B, eps, z_cg, z_chassis, b_c, h_c, theta):
    r"""Chassis stress on an uphill slope θ >= 0, Eqs. (C.3)-(C.10) [Pa].

    .. math:: \sigma = \frac{6(M_f + W_f(B/2-\epsilon) + M_w)}{b_ch_c^2}
              + \frac{\max(W_f, W_r)\sin\theta}{b_ch_c}

    with W_f = R_1/cosθ, W_r = R_2/cosθ (C.3, C.4), M_w = (W/2)(z_cg - z_ch) sinθ
    (C.7) and M_f = R_1 z_ch tanθ (C.8).  The downhill stress, for which the
    thesis prints no equations, is :func:`downhill_stress`.

    Parameters
    ----------
    W : numeric
        Robot weight [N].
    B, eps, z_cg, z_chassis : numeric
        Wheelbase, CoG bias, CoG height, chassis height [m].
    b_c, h_c : numeric
        Section thicknesses [m].
    theta : numeric
        Slope magnitude [rad].
    """
    R1, R2 = slope_axle_loads(W, B, eps, z_cg, theta)
    c, s = np.cos(theta), np.sin(theta)
    Wf = R1 / c  # Eq. (C.3)
    Wr = R2 / c  # Eq. (C.4)
    area = b_c * h_c
    sig_front = np.abs(Wf * s) / area  # Eq. (C.5)
    sig_rear = np.abs(Wr * s) / area  # Eq. (C.6)
    Mw = 0.5 * W * (z_cg - z_chassis) * s  # Eq. (C.7)
    Mf = R1 * z_chassis * np.tan(theta)  # Eq. (C.8)
    Mmax = Mf + Wf * (0.5 * B - eps) + Mw  # Eq. (C.10)
    return bending_stress(Mmax, b_c, h_c) + np.maximum(sig_front, sig_rear)  # Eq. (C.1)


def downhill_stress(W, B, eps, z_cg, z_chassis, b_c, h_c, theta_dn, reading="downhill_axle"):
    r"""Chassis stress driving down a slope of magnitude θ_dn, C.1-C.10 applied downhill [Pa].

    The thesis prints the uphill analysis only (C.3-C.10).  Its bending
    moment at the CoG is taken on the side of the *front* axle,
    M_f + W_f (B/2 - ε) + M_w.  The beam statics (docs/thesis-notes.md,
    "Downhill chassis stress") show that on any slope the moment on the
    downhill side of the CoG exceeds the uphill side's by the couple
    W sinθ (z_cg - z_ch) of the weight's along-slope component, and that the
    downhill axle is also the heavier one.  So the worst moment on a downhill
    run is on the downhill axle's side.

    Parameters
    ----------
    W, B, eps, z_cg, z_chassis, b_c, h_c : numeric
        As in :func:`slope_stress` [N], [m].
    theta_dn : numeric
        Downhill slope magnitude [rad].
    reading : {"downhill_axle", "mirrored_uphill"}
        ``"downhill_axle"`` (default): C.10 for a robot facing downhill,
        with the front (downhill, heavier) axle's reaction R_1 of B.4 at
        -θ_dn and its arm B/2 - ε, each of M_f, W_f(B/2 - ε) and M_w taken as
        a magnitude (as the uphill C.10 adds them).  With their signs the
        braking traction's M_f would cancel most of the moment and the result
        would fall below the moment the beam carries at the downhill axle's
        joint (docs/thesis-notes.md).  ``"mirrored_uphill"``: the uphill
        analysis mirrored (θ → θ_dn, ε → -ε), which puts the moment on the
        uphill axle (arm B/2 + ε), nearly unloaded near the tipping limit.
    """
    if reading == "downhill_axle":
        th = np.asanyarray(theta_dn, dtype=float)
        c, s, t = np.cos(th), np.sin(th), np.tan(th)
        R1, R2 = slope_axle_loads(W, B, eps, z_cg, -th)  # Eqs. (B.4), (B.5) at -θ_dn: R1 is the downhill axle
        Wf, Wr = R1 / c, R2 / c  # Eqs. (C.3), (C.4)
        area = b_c * h_c
        sig_axial = np.maximum(np.abs(Wf * s), np.abs(Wr * s)) / area  # Eqs. (C.5), (C.6)
        Mw = 0.5 * W * (z_cg - z_chassis) * s  # Eq. (C.7), magnitude
        Mf = np.abs(R1) * z_chassis * t  # Eq. (C.8), magnitude, downhill axle
        Mmax = Mf + np.abs(Wf) * (0.5 * B - eps) + np.abs(Mw)  # Eq. (C.10) on the downhill axle, magnitudes
        return bending_stress(Mmax, b_c, h_c) + sig_axial  # Eq. (C.1)
    if reading == "mirrored_uphill":
        return slope_stress(W, B, -np.asanyarray(eps, dtype=float), z_cg, z_chassis, b_c, h_c, theta_dn)  # Eq. (C.10) mirrored
    raise ValueError(f"downhill_stress reading must be 'downhill_axle' or 'mirrored_uphill', got {reading!r}")


def crosshill_stress(W, B, C, b_w, eps, z_cg, b_c, h_c, theta):
    r"""Chassis stress on a crosshill slope θ, Eqs. (C.11)-(C.16) [Pa].

    .. math:: W_s = W\left(\tfrac12 + \frac{z_{cg}}{C+b_w}\tan\theta\right),\quad
              W_f = W_s\frac{B/2+\epsilon}{B},\quad
              \sigma = 6W_f\left(\tfrac B2-\epsilon\right)\left(\frac{\cos\theta}{b_ch_c^2}+\frac{\sin\theta}{b_c^2h_c}\right)

    C.12 prints W_f = W_s/B, which is not a force (erratum 18).  We read it as
    the front wheel's share of the side load, W_s (B/2+ε)/B, which makes
    W_f (B/2-ε) the simply-supported beam moment P a b / B at the CoG.
    """
    Ws = W * (0.5 + z_cg / (C + b_w) * np.tan(theta))  # Eq. (C.11)
    Wf = Ws * (0.5 * B + eps) / B  # Eq. (C.12), read per erratum 18
    M = Wf * (0.5 * B - eps)  # Eq. (C.13)
    return 6.0 * np.abs(M) * (np.cos(theta) / (b_c * h_c * h_c) + np.sin(theta) / (b_c * b_c * h_c))  # Eq. (C.16)


def _resultants(F: AxleForces):
    Wf = np.hypot(F.R1, F.FT1)  # Eq. (C.18)
    Wr = np.hypot(F.R2, F.FT2)
    beta1 = np.arctan2(F.FT1, F.R1)  # Eq. (C.19)
    beta2 = np.arctan2(F.FT2, F.R2)  # Eq. (C.20)
    return Wf, Wr, beta1, beta2


def bump_stress(front: AxleForces, rear: AxleForces, B, eps, d_w, b_c, h_c):
    r"""Chassis stress crossing a bump: the larger of the front and rear climbs, Eqs. (C.17)-(C.26) [Pa].

    Front climb: σ_f = W_f cos(α+β_1)/(bh) (C.21), σ_r = W_r sin β_2/(bh)
    (C.22, labelled σ_front in print: erratum 19),
    M = (d_w/2) F_T1 + W_f (B/2-ε) sin(α+β_1) (C.17, C.23; M_w = 0 at θ = 0).
    Rear climb: σ_f = W_f sin β_1/(bh) (C.24), σ_r = W_r cos(α+β_2)/(bh) (C.25),
    M = (d_w/2) F_T1 + W_f (B/2-ε) cos β_1 (C.26).

    Parameters
    ----------
    front, rear : AxleForces
        From :func:`rovsim.model.mechanics.bump_front_forces` / ``bump_rear_forces``.
    B, eps, d_w, b_c, h_c : numeric
        Wheelbase, CoG bias, wheel diameter, section thicknesses [m].
    """
    area = b_c * h_c
    arm = 0.5 * B - eps
    Wf, Wr, b1, b2 = _resultants(front)
    a = front.alpha
    s_front = np.maximum(np.abs(Wf * np.cos(a + b1)), np.abs(Wr * np.sin(b2))) / area  # Eqs. (C.21), (C.22)
    M_front = 0.5 * d_w * front.FT1 + Wf * arm * np.sin(a + b1)  # Eqs. (C.17), (C.23)
    sig_front_climb = bending_stress(M_front, b_c, h_c) + s_front
    Wf, Wr, b1, b2 = _resultants(rear)
    a = rear.alpha
    s_rear = np.maximum(np.abs(Wf * np.sin(b1)), np.abs(Wr * np.cos(a + b2))) / area  # Eqs. (C.24), (C.25)
    M_rear = 0.5 * d_w * rear.FT1 + Wf * arm * np.cos(b1)  # Eq. (C.26)
    sig_rear_climb = bending_stress(M_rear, b_c, h_c) + s_rear
    return np.maximum(sig_front_climb, sig_rear_climb)


def ditch_stress(front: AxleForces, rear: AxleForces, W, B, eps, z_cg, z_chassis, d_w, b_c, h_c, c32="cos"):
    r"""Chassis stress crossing a ditch: the larger of the front and rear climbs, Eqs. (C.27)-(C.32) [Pa].

    The chassis is pitched by θ' (B.41).  Front climb: σ_f = W_f cos(α+β_1-θ'),
    σ_r = W_r sin(β_2-θ'), M = M_f + W_f(B/2-ε) sin(α+β_1-θ') + M_w (C.27-C.29).
    Rear climb: σ_f = W_f sin(β_1+θ'), σ_r = W_r cos(α+β_2+θ') (C.30, C.31) and
    M = M_f + W_f(B/2-ε) cos(β_1+θ') + M_w (C.32 with cos, erratum 20;
    ``c32="sin"`` gives the printed form).  M_w is C.7 with θ = θ'.
    """
    area = b_c * h_c
    arm = 0.5 * B - eps
    Wf, Wr, b1, b2 = _resultants(front)
    a, p = front.alpha, front.pitch
    Mw = 0.5 * W * (z_cg - z_chassis) * np.sin(p)  # Eq. (C.7) with θ = θ'
    s_ax = np.maximum(np.abs(Wf * np.cos(a + b1 - p)), np.abs(Wr * np.sin(b2 - p))) / area  # Eqs. (C.27), (C.28)
    M = 0.5 * d_w * front.FT1 + Wf * arm * np.sin(a + b1 - p) + Mw  # Eq. (C.29)
    sig_f = bending_stress(M, b_c, h_c) + s_ax
    Wf, Wr, b1, b2 = _resultants(rear)
    a, p = rear.alpha, rear.pitch
    Mw = 0.5 * W * (z_cg - z_chassis) * np.sin(p)
    s_ax = np.maximum(np.abs(Wf * np.sin(b1 + p)), np.abs(Wr * np.cos(a + b2 + p))) / area  # Eqs. (C.30), (C.31)
    trig = np.cos(b1 + p) if c32 == "cos" else np.sin(b1 + p)
    M = 0.5 * d_w * rear.FT1 + Wf * arm * trig + Mw  # Eq. (C.32)
    sig_r = bending_stress(M, b_c, h_c) + s_ax
    return np.maximum(sig_f, sig_r)
