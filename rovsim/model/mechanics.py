"""Quasi-static slope, bump and ditch traversal (thesis App. B).

Conventions (see docs/thesis-notes.md):

* Subscript 1 is the front axle, 2 the rear axle.  Reactions R and tractions
  F_T in the bump and ditch balances are *per axle* (both wheels together);
  in B.6 the tractions are per wheel.
* θ_dn is a positive magnitude (Tables 3.2, 4.3); the signed downhill slope
  is -θ_dn (erratum 3).
* ε > 0 moves the CoG forward.  z_cg comes from :func:`cog_height`.

All functions are numpy vectorised.  Units: forces [N], lengths [m], angles
[rad].  Geometrically impossible inputs (a bump higher than the wheel, a ditch
wider than the wheel) give NaN, inside ``np.errstate``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "cog_height",
    "uphill_stability_limit",
    "downhill_stability_limit",
    "crosshill_stability_limit",
    "slope_axle_loads",
    "slope_wheel_loads",
    "bump_contact_geometry",
    "bump_stability_limit",
    "AxleForces",
    "bump_front_forces",
    "bump_rear_forces",
    "ditch_contact_geometry",
    "ditch_front_forces",
    "ditch_rear_forces",
]


def cog_height(d_w, body_height, reading="axle"):
    """Height of the CoG and of the chassis (body bottom) above ground [m].

    Parameters
    ----------
    d_w : numeric
        Wheel diameter [m].
    body_height : numeric
        Body height [m] (6 in in Table E.1); the CoG is at mid-body (§2.1).
    reading : {"axle", "clearance"}
        ``"clearance"``: the body's bottom is at the wheel diameter, as §2.1
        says ("the clearance height ... is equal to the diameter"), so
        z_cg = d_w + H/2.  ``"axle"``: the body's bottom is at axle height,
        z_cg = d_w/2 + H/2; this is the reading under which Table 4.3's
        θ_dn = 39.90° is exactly the downhill stability limit (erratum 17).

    Returns
    -------
    z_cg, z_chassis : numeric
    """
    if reading == "clearance":
        bottom = np.asanyarray(d_w, dtype=float)
    elif reading == "axle":
        bottom = 0.5 * np.asanyarray(d_w, dtype=float)
    else:
        raise ValueError(f"cog_height reading must be 'axle' or 'clearance', got {reading!r}")
    return bottom + 0.5 * body_height, bottom


# ----------------------------------------------------------------------------
# Slopes (B.1-B.6)
# ----------------------------------------------------------------------------
def uphill_stability_limit(B, eps, z_cg):
    r"""Steepest stable uphill slope, Eq. (B.1) [rad]: :math:`\arctan\frac{B/2+\epsilon}{z_{cg}}`.

    Parameters
    ----------
    B : numeric
        Wheelbase [m].
    eps : numeric
        CoG forward bias [m].
    z_cg : numeric
        CoG height [m].
    """
    return np.arctan((0.5 * B + eps) / z_cg)  # Eq. (B.1)


def downhill_stability_limit(B, eps, z_cg):
    r"""Steepest stable downhill slope (magnitude), Eq. (B.2) [rad]: :math:`\arctan\frac{B/2-\epsilon}{z_{cg}}`."""
    return np.arctan((0.5 * B - eps) / z_cg)  # Eq. (B.2)


def crosshill_stability_limit(C, b_w, z_cg):
    r"""Steepest stable crosshill slope, Eq. (B.3) [rad]: :math:`\arctan\frac{C+b_w}{2z_{cg}}`.

    Parameters
    ----------
    C : numeric
        Track, inside distance between wheels [m].
    b_w : numeric
        Wheel width [m].
    z_cg : numeric
        CoG height [m].
    """
    return np.arctan((C + b_w) / (2.0 * z_cg))  # Eq. (B.3)


def slope_axle_loads(W, B, eps, z_cg, theta):
    r"""Normal reactions on the front and rear axles on a slope, Eqs. (B.4), (B.5) [N].

    .. math:: R_1 = \frac{W}{B}\left[(B/2+\epsilon)\cos\theta - z_{cg}\sin\theta\right],\quad
              R_2 = \frac{W}{B}\left[(B/2-\epsilon)\cos\theta + z_{cg}\sin\theta\right]

    Parameters
    ----------
    W : numeric
        Robot weight [N].
    B, eps, z_cg : numeric
        Wheelbase, CoG bias, CoG height [m].
    theta : numeric
        Signed slope [rad], positive uphill.

    Returns
    -------
    R1, R2 : numeric
        Front and rear axle normal loads [N].
    """
    c, s = np.cos(theta), np.sin(theta)
    R1 = W / B * ((0.5 * B + eps) * c - z_cg * s)  # Eq. (B.4)
    R2 = W / B * ((0.5 * B - eps) * c + z_cg * s)  # Eq. (B.5)
    return R1, R2


def slope_wheel_loads(W, B, eps, z_cg, theta, reading="axle"):
    r"""Slope-normal load on one front and one rear wheel [N].

    ``reading="axle"``: half of each axle's reaction, R_1/2 and R_2/2 of
    Eqs. (B.4), (B.5); ``"equal"``: W cos θ / 4 on every wheel (ignores the
    CoG bias and the load transfer).  Both sum to W cos θ over four wheels.

    Parameters
    ----------
    W : numeric
        Robot weight [N].
    B, eps, z_cg : numeric
        Wheelbase, CoG bias, CoG height [m].
    theta : numeric
        Signed slope [rad], positive uphill.
    reading : {"axle", "equal"}

    Returns
    -------
    front, rear : numeric
        Load on one front wheel and on one rear wheel [N].
    """
    if reading == "equal":
        w = 0.25 * W * np.cos(theta)
        return w, w
    if reading != "axle":
        raise ValueError(f"slope_wheel_loads reading must be 'axle' or 'equal', got {reading!r}")
    R1, R2 = slope_axle_loads(W, B, eps, z_cg, theta)  # Eqs. (B.4), (B.5)
    return 0.5 * R1, 0.5 * R2


# ----------------------------------------------------------------------------
# Bumps (B.7-B.30)
# ----------------------------------------------------------------------------
def bump_contact_geometry(d_w, h):
    r"""Contact distance and angle of a wheel on a box bump, Eqs. (B.17), (B.18).

    .. math:: x_b = \tfrac12\sqrt{d_w^2-(d_w-2h)^2},\quad \alpha=\arcsin\frac{d_w-2h}{d_w}

    Parameters
    ----------
    d_w : numeric
        Wheel diameter [m].
    h : numeric
        Bump height [m], 0 <= h <= d_w.

    Returns
    -------
    x_b [m], alpha [rad]
    """
    with np.errstate(invalid="ignore"):
        x_b = 0.5 * np.sqrt(d_w * d_w - (d_w - 2.0 * h) ** 2)  # Eq. (B.17)
        alpha = np.arcsin((d_w - 2.0 * h) / d_w)  # Eq. (B.18)
    return x_b, alpha


def bump_stability_limit(B, eps, z_cg, d_w, reading="both"):
    r"""Largest bump crossed without tipping, Eqs. (B.7)-(B.9) [m].

    .. math:: h_{max} = \frac{B(B/2+\epsilon)}{\sqrt{(z_{cg}-d_w/2)^2+(B/2+\epsilon)^2}}

    B.9 is the front-wheel climb (the robot tips back over the rear axle).
    §B.2 asks for stability over *either* axle: the rear-wheel climb tips the
    robot forward over the front axle, the same formula with ε → -ε.
    ``reading="both"`` (default) returns the smaller of the two;
    ``"front"`` returns B.9 as printed.
    """
    b = z_cg - 0.5 * d_w
    a = 0.5 * B + eps
    front = B * a / np.sqrt(b * b + a * a)  # Eq. (B.9)
    if reading == "front":
        return front
    a2 = 0.5 * B - eps
    return np.minimum(front, B * a2 / np.sqrt(b * b + a2 * a2))


@dataclass(frozen=True)
class AxleForces:
    """Per-axle forces at an obstacle's threshold point [N], and its geometry.

    ``R1``/``R2`` are normal reactions and ``FT1``/``FT2`` tractions on the
    front/rear axles.  The climbing axle's R and F_T act at the obstacle
    contact; the other axle's act on level soil.  ``alpha`` is the contact
    angle [rad] and ``pitch`` the chassis pitch θ' [rad] (0 for bumps).
    """

    R1: object
    R2: object
    FT1: object
    FT2: object
    alpha: object
    pitch: object


def bump_front_forces(W, B, eps, z_cg, d_w, h, mu, f) -> AxleForces:
    r"""Front wheels climbing a box bump of height h, Eqs. (B.10)-(B.20).

    Solution (B.14)-(B.16), with m = μ - f:

    .. math:: R_1 = \frac{W(B+x_b-d_{cg}\sin\beta)}{(B+x_b)(m\cos\alpha+\sin\alpha)+h(\cos\alpha-m\sin\alpha)},
              \; F_{T,2} = R_1(\cos\alpha - m\sin\alpha),\; R_2 = W - R_1(m\cos\alpha+\sin\alpha)

    with :math:`d_{cg}\sin\beta = B/2 + x_b - \epsilon` (B.19, B.20).  F_T,2 is the
    traction the rear axle must produce on the soil (Table 3.2 "Bump Front Traction").

    Parameters
    ----------
    W : numeric
        Robot weight [N].
    B, eps, z_cg, d_w, h : numeric
        Wheelbase, CoG bias, CoG height, wheel diameter, bump height [m].
    mu : numeric
        Wheel-obstacle friction coefficient [-].
    f : numeric
        Rolling resistance coefficient [-].
    """
    m = mu - f
    x_b, alpha = bump_contact_geometry(d_w, h)
    ca, sa = np.cos(alpha), np.sin(alpha)
    arm = 0.5 * B + x_b - eps  # d_cg sin(beta), Eqs. (B.19), (B.20)
    with np.errstate(invalid="ignore", divide="ignore"):
        R1 = W * (B + x_b - arm) / ((B + x_b) * (m * ca + sa) + h * (ca - m * sa))  # Eq. (B.14)
    FT1 = R1 * m  # Eq. (B.13)
    FT2 = R1 * (ca - m * sa)  # Eq. (B.15)
    R2 = W - R1 * (m * ca + sa)  # Eq. (B.16)
    return AxleForces(R1, R2, FT1, FT2, alpha, np.zeros_like(alpha))


def bump_rear_forces(W, B, eps, z_cg, d_w, h, mu, f) -> AxleForces:
    r"""Rear wheels climbing a box bump of height h, Eqs. (B.21)-(B.29), corrected.

    With erratum 11 (+R_2 sin α in B.22), erratum 12 (no "+h" in B.25's
    numerator) and erratum 13 (B.26 brackets), and m = μ - f:

    .. math:: R_2 = \frac{W(B-x_b-d_{cg}\sin\beta)}{(B-x_b)(m\cos\alpha+\sin\alpha)-h(\cos\alpha-m\sin\alpha)},
              \; F_{T,1} = R_2(\cos\alpha - m\sin\alpha),\; R_1 = W - R_2(m\cos\alpha+\sin\alpha)

    with :math:`d_{cg}\sin\beta = B/2 - x_b + \epsilon` (B.28, B.29).  F_T,1 is
    the traction the front axle must produce on the soil.
    """
    m = mu - f
    x_b, alpha = bump_contact_geometry(d_w, h)
    ca, sa = np.cos(alpha), np.sin(alpha)
    arm = 0.5 * B - x_b + eps  # d_cg sin(beta), Eqs. (B.28), (B.29)
    with np.errstate(invalid="ignore", divide="ignore"):
        R2 = W * (B - x_b - arm) / ((B - x_b) * (m * ca + sa) - h * (ca - m * sa))  # Eq. (B.25), corrected
    FT2 = R2 * m  # Eq. (B.24)
    FT1 = R2 * (ca - m * sa)  # Eq. (B.26), corrected
    R1 = W - R2 * (m * ca + sa)  # Eq. (B.27)
    return AxleForces(R1, R2, FT1, FT2, alpha, np.zeros_like(alpha))


# ----------------------------------------------------------------------------
# Ditches (B.31-B.54)
# ----------------------------------------------------------------------------
def ditch_contact_geometry(d_w, L, B):
    r"""Contact angle, contact height and chassis pitch for a ditch, Eqs. (B.38), (B.39), (B.41).

    .. math:: \alpha = \arccos\frac{L}{d_w},\quad h_d = \tfrac12(d_w-\sqrt{d_w^2-L^2}),
              \quad \theta' = \arcsin\frac{h_d}{B}

    B.41 prints h; the pitch follows from the contact height h_d (erratum 14).

    Parameters
    ----------
    d_w : numeric
        Wheel diameter [m].
    L : numeric
        Ditch length [m], 0 <= L <= d_w.
    B : numeric
        Wheelbase [m].

    Returns
    -------
    alpha [rad], h_d [m], pitch [rad]
    """
    with np.errstate(invalid="ignore"):
        alpha = np.arccos(L / d_w)  # Eq. (B.38)
        h_d = 0.5 * (d_w - np.sqrt(d_w * d_w - L * L))  # Eq. (B.39)
        pitch = np.arcsin(h_d / B)  # Eq. (B.41), with h_d (erratum 14)
    return alpha, h_d, pitch


def ditch_front_forces(W, B, eps, z_cg, d_w, L, mu, f) -> AxleForces:
    r"""Front wheels climbing out of an infinitely deep ditch of length L, Eqs. (B.31)-(B.43).

    .. math:: R_2 = W\frac{x_{cg}}{d_2},\; R_1 = \frac{W(1-x_{cg}/d_2)}{m\cos\alpha+\sin\alpha},
              \; F_{T,2} = R_1(\cos\alpha-m\sin\alpha)

    with :math:`d_2=\sqrt{B^2-h_d^2}+L/2` (B.40) and
    :math:`x_{cg}=d_{wcg}\cos(\theta'+\varphi)+L/2` (B.42, B.43), where
    φ = atan((z_cg - d_w/2)/(B/2 - ε)) (erratum 15).
    """
    m = mu - f
    alpha, h_d, pitch = ditch_contact_geometry(d_w, L, B)
    a = 0.5 * B - eps  # CoG behind the front axle, body frame
    b = z_cg - 0.5 * d_w  # CoG above the axle line, body frame
    with np.errstate(invalid="ignore", divide="ignore"):
        d2 = np.sqrt(B * B - h_d * h_d) + 0.5 * L  # Eq. (B.40)
        # d_wcg cos(theta' + phi) with d_wcg = hypot(a, b) (B.42), phi = atan2(b, a) (erratum 15)
        x_cg = a * np.cos(pitch) - b * np.sin(pitch) + 0.5 * L  # Eq. (B.43)
        R2 = W * x_cg / d2  # Eq. (B.37)
        ca, sa = np.cos(alpha), np.sin(alpha)
        R1 = W * (1.0 - x_cg / d2) / (m * ca + sa)  # Eq. (B.35)
    FT1 = R1 * m  # Eq. (B.34)
    FT2 = R1 * (ca - m * sa)  # Eq. (B.36)
    return AxleForces(R1, R2, FT1, FT2, alpha, pitch)


def ditch_rear_forces(W, B, eps, z_cg, d_w, L, mu, f) -> AxleForces:
    r"""Rear wheels climbing out of an infinitely deep ditch of length L, Eqs. (B.44)-(B.53).

    .. math:: R_1 = W\frac{x_{cg}}{d_1},\; R_2 = \frac{W(1-x_{cg}/d_1)}{m\cos\alpha+\sin\alpha},
              \; F_{T,1} = R_2(\cos\alpha-m\sin\alpha)

    with :math:`d_1=\sqrt{B^2-h_d^2}-L/2` (B.51) and
    :math:`x_{cg}=d_{wcg}\cos(\theta'+\varphi)-L/2` (B.52, B.53), where
    φ = atan((z_cg - d_w/2)/(B/2 + ε)) (erratum 15).
    """
    m = mu - f
    alpha, h_d, pitch = ditch_contact_geometry(d_w, L, B)
    a = 0.5 * B + eps  # CoG ahead of the rear axle, body frame
    b = z_cg - 0.5 * d_w
    with np.errstate(invalid="ignore", divide="ignore"):
        d1 = np.sqrt(B * B - h_d * h_d) - 0.5 * L  # Eq. (B.51)
        x_cg = a * np.cos(pitch) - b * np.sin(pitch) - 0.5 * L  # Eq. (B.53)
        R1 = W * x_cg / d1  # Eq. (B.50)
        ca, sa = np.cos(alpha), np.sin(alpha)
        R2 = W * (1.0 - x_cg / d1) / (m * ca + sa)  # Eq. (B.48)
    FT2 = R2 * m  # Eq. (B.47)
    FT1 = R2 * (ca - m * sa)  # Eq. (B.49)
    return AxleForces(R1, R2, FT1, FT2, alpha, pitch)
