"""Wong-Reece rigid wheel in loose soil: stresses integrated over the contact angle.

An alternative to the closed forms of App. A (``[model] wheel_soil = "wong_reece"``).
The wheel of radius r = d_w/2 and width b touches the soil from the entry
angle θ_1 (front) to the exit angle θ_2 = 0 (no rebound), angles measured from
the downward vertical, positive forwards (Wong & Reece 1967; Wong 2008, Ch. 2):

* peak of the normal stress at θ_m = (c_1 + c_2 s) θ_1                      (WR.1)
* normal stress, front region θ_m <= θ <= θ_1:
  σ(θ) = (k_c/b + k_φ) r^n (cos θ - cos θ_1)^n                             (WR.2)
* rear region 0 <= θ < θ_m, with the equivalent angle
  θ_e = θ_1 - (θ/θ_m)(θ_1 - θ_m):  σ(θ) = (k_c/b + k_φ) r^n (cos θ_e - cos θ_1)^n   (WR.3)
* shear displacement j(θ) = r[(θ_1 - θ) - (1 - s)(sin θ_1 - sin θ)]        (WR.4)
* shear stress τ(θ) = (c + σ tan φ)(1 - e^{-j/K})  (Janosi-Hanamoto)        (WR.5)
* vertical balance W = r b ∫ (σ cos θ + τ sin θ) dθ  -> θ_1, so the sinkage
  z = r(1 - cos θ_1) depends on the slip                                   (WR.6)
* thrust F = r b ∫ τ cos θ dθ, motion resistance R = r b ∫ σ sin θ dθ,
  drawbar pull F - R                                                       (WR.7)

The Bekker moduli have the units of App. A (k_c [N/m^(n+1)], k_φ [N/m^(n+2)]).
All functions are numpy vectorised over the wheel load.  The integrals use a
fixed Gauss-Legendre rule on each region after the substitutions
θ = θ_m v² (rear) and θ = θ_1 - (θ_1 - θ_m) u² (front), which smooth the
(θ_1 - θ)^n and θ^n endpoint behaviour of σ; θ_1 is found by a fixed number of
secant steps on log W(θ_1), started from Bekker's sinkage (Eq. A.5), so that a
wheel's result does not depend on the other wheels in the batch.

References
----------
.. [1] Wong, J. Y. and Reece, A. R. (1967), Prediction of rigid wheel
   performance based on the analysis of soil-wheel stresses, Part I,
   J. Terramechanics 4(1), 81-98.
.. [2] Wong, J. Y. (2008), *Theory of Ground Vehicles*, 4th ed., Wiley, Ch. 2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["WongReeceSoil", "WongReeceWheel", "peak_angle", "normal_stress", "shear_stress", "contact_integrals", "solve_wheel"]

#: Gauss-Legendre nodes per contact region.  16 nodes after the substitutions
#: agree with adaptive quadrature to ~2e-9 relative (tests/test_wong_reece.py).
N_NODES = 16
#: Secant steps on log W(θ_1); from Bekker's start the load balance closes to
#: ~1e-14 relative after 3 (the last step needs no new load evaluation).
N_SECANT = 3
#: Largest entry angle [rad]: the wheel is buried to its axle.
THETA1_MAX = 0.5 * np.pi

_GL_X, _GL_W = np.polynomial.legendre.leggauss(N_NODES)
_U = 0.5 * (_GL_X + 1.0)  # nodes on (0, 1)
_UW = 0.5 * _GL_W


@dataclass(frozen=True)
class WongReeceSoil:
    """Soil and wheel-soil constants of the Wong-Reece model, SI.

    Attributes: cohesion c [Pa], friction_angle φ [rad], k_c [N/m^(n+1)],
    k_phi [N/m^(n+2)], n [-], shear_modulus_K [m], c1 and c2 of Eq. (WR.1) [-].
    """

    cohesion: float
    friction_angle: float
    k_c: float
    k_phi: float
    n: float
    shear_modulus_K: float
    c1: float = 0.43
    c2: float = 0.32


@dataclass(frozen=True)
class WongReeceWheel:
    """One wheel's equilibrium state (fields broadcast with the load) [SI].

    theta1 : entry angle θ_1 [rad];  theta_m : peak-stress angle [rad];
    sinkage : z = r(1 - cos θ_1) [m];  contact_length : r sin θ_1 [m];
    thrust : F [N];  resistance : R [N];  load : the vertical load carried [N];
    torque : r² b ∫ τ dθ [N m].
    """

    theta1: object
    theta_m: object
    sinkage: object
    contact_length: object
    thrust: object
    resistance: object
    load: object
    torque: object

    @property
    def drawbar_pull(self):
        """F - R, Eq. (WR.7) [N]."""
        return self.thrust - self.resistance


def peak_angle(theta1, slip, c1, c2):
    """Angle of the peak normal stress, θ_m = (c_1 + c_2 s) θ_1, Eq. (WR.1) [rad]."""
    return (c1 + c2 * slip) * np.asanyarray(theta1)  # Eq. (WR.1)


def normal_stress(theta, theta1, theta_m, r, b, soil: WongReeceSoil):
    r"""Normal stress on the rim at angle θ, Eqs. (WR.2), (WR.3) [Pa].

    Parameters
    ----------
    theta : numeric
        Rim angle from the downward vertical [rad], 0 <= θ <= θ_1.
    theta1, theta_m : numeric
        Entry and peak angles [rad].
    r, b : numeric
        Wheel radius and width [m].
    soil : WongReeceSoil
    """
    theta = np.asanyarray(theta, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        rear = theta < theta_m
        te = np.where(rear, theta1 - theta / np.where(theta_m > 0, theta_m, 1.0) * (theta1 - theta_m), theta)  # Eq. (WR.3)
        base = np.maximum(np.cos(te) - np.cos(theta1), 0.0)
    return (soil.k_c / b + soil.k_phi) * r**soil.n * base**soil.n  # Eqs. (WR.2), (WR.3)


def shear_stress(theta, theta1, sigma, r, slip, soil: WongReeceSoil):
    """Shear stress on the rim, Eqs. (WR.4), (WR.5) [Pa].

    Parameters
    ----------
    theta, theta1 : numeric
        Rim and entry angles [rad].
    sigma : numeric
        Normal stress at θ [Pa].
    r : numeric
        Wheel radius [m].
    slip : numeric
        Slip s [-].
    soil : WongReeceSoil
    """
    j = r * ((theta1 - theta) - (1.0 - slip) * (np.sin(theta1) - np.sin(theta)))  # Eq. (WR.4)
    return (soil.cohesion + sigma * np.tan(soil.friction_angle)) * (1.0 - np.exp(-np.maximum(j, 0.0) / soil.shear_modulus_K))  # Eq. (WR.5)


def contact_integrals(theta1, r, b, slip, soil: WongReeceSoil):
    """Vertical load, thrust, resistance and torque for entry angles θ_1, Eqs. (WR.6), (WR.7).

    Parameters
    ----------
    theta1 : numeric
        Entry angle(s) [rad] (any shape; 0 gives zeros).
    r, b : numeric
        Wheel radius and width [m] (broadcast with θ_1).
    slip : numeric
        Slip [-].
    soil : WongReeceSoil

    Returns
    -------
    load, thrust, resistance, torque : numeric
        [N], [N], [N], [N m], each of the shape of θ_1.
    """
    t1 = np.asanyarray(theta1, dtype=float)[..., None]
    r_ = np.asanyarray(r, dtype=float)[..., None]
    b_ = np.asanyarray(b, dtype=float)[..., None]
    tm = peak_angle(t1, slip, soil.c1, soil.c2)  # Eq. (WR.1)
    u2 = _U * _U
    # Front region θ = θ_1 - (θ_1 - θ_m) u²; rear region θ = θ_m v².  At v = u the
    # rear equivalent angle θ_e of Eq. (WR.3) equals the front θ, so both regions
    # share the normal stresses at these nodes.
    th_f = t1 - (t1 - tm) * u2
    th_r = tm * u2
    sig = (soil.k_c / b_ + soil.k_phi) * r_**soil.n * np.maximum(np.cos(th_f) - np.cos(t1), 0.0) ** soil.n  # Eqs. (WR.2), (WR.3)
    jac_f = 2.0 * (t1 - tm) * _U * _UW
    jac_r = 2.0 * tm * _U * _UW
    strength = soil.cohesion + sig * np.tan(soil.friction_angle)
    sin_t1 = np.sin(t1)
    out = []
    for th, jac in ((th_f, jac_f), (th_r, jac_r)):
        j = r_ * ((t1 - th) - (1.0 - slip) * (sin_t1 - np.sin(th)))  # Eq. (WR.4)
        tau = strength * -np.expm1(-np.maximum(j, 0.0) / soil.shear_modulus_K)  # Eq. (WR.5)
        c, s = np.cos(th), np.sin(th)
        out.append((((sig * c + tau * s) * jac).sum(-1), ((tau * c) * jac).sum(-1), ((sig * s) * jac).sum(-1), (tau * jac).sum(-1)))
    rb = r_[..., 0] * b_[..., 0]
    load = rb * (out[0][0] + out[1][0])  # Eq. (WR.6)
    thrust = rb * (out[0][1] + out[1][1])  # Eq. (WR.7)
    resistance = rb * (out[0][2] + out[1][2])  # Eq. (WR.7)
    torque = r_[..., 0] * rb * (out[0][3] + out[1][3])
    return load, thrust, resistance, torque


def solve_wheel(wheel_load, d_w, b_w, slip, soil: WongReeceSoil) -> WongReeceWheel:
    """Equilibrium of a driven rigid wheel carrying ``wheel_load``: θ_1 from Eq. (WR.6), then (WR.7).

    Parameters
    ----------
    wheel_load : numeric
        Vertical load [N]; <= 0 gives a lifted wheel (all zero).
    d_w, b_w : numeric
        Wheel diameter and width [m].
    slip : numeric
        Slip s [-], 0 <= s < 1.
    soil : WongReeceSoil

    Returns
    -------
    WongReeceWheel
        A load beyond what the wheel carries when buried to its axle
        (θ_1 = π/2) gives θ_1 = π/2 and that (smaller) load in ``load``.
    """
    W = np.maximum(np.asanyarray(wheel_load, dtype=float), 0.0)
    r = 0.5 * np.asanyarray(d_w, dtype=float)
    b = np.asanyarray(b_w, dtype=float)
    W, r, b = np.broadcast_arrays(W, r, b)
    lifted = W <= 0.0
    Wt = np.where(lifted, 1.0, W)
    # Start: Bekker's static sinkage, Eq. (A.5).
    z0 = (3.0 * Wt / ((3.0 - soil.n) * (soil.k_c + b * soil.k_phi) * np.sqrt(2.0 * r))) ** (2.0 / (2.0 * soil.n + 1.0))
    t_a = np.arccos(np.clip(1.0 - z0 / r, -1.0, 1.0))
    t_a = np.clip(t_a, 1e-6, THETA1_MAX)
    t_b = np.clip(1.2 * t_a, 1e-6, THETA1_MAX)
    la, lb = np.log(t_a), np.log(t_b)
    target = np.log(Wt)
    fa = np.log(contact_integrals(t_a, r, b, slip, soil)[0]) - target
    fb = np.log(contact_integrals(t_b, r, b, slip, soil)[0]) - target
    for k in range(N_SECANT):  # secant on log W(log θ_1): nearly linear (W ~ θ_1^(2n+2))
        df = fb - fa
        step_ok = np.abs(df) > 0.0
        ln = np.where(step_ok, lb - fb * (lb - la) / np.where(step_ok, df, 1.0), lb)
        la, fa = lb, fb
        lb = np.minimum(ln, np.log(THETA1_MAX))
        if k < N_SECANT - 1:
            fb = np.log(contact_integrals(np.exp(lb), r, b, slip, soil)[0]) - target
    t1 = np.where(lifted, 0.0, np.exp(lb))
    load, thrust, res, torque = contact_integrals(t1, r, b, slip, soil)
    tm = peak_angle(t1, slip, soil.c1, soil.c2)
    z = r * (1.0 - np.cos(t1))
    lw = r * np.sin(t1)
    return WongReeceWheel(t1, tm, z, lw, thrust, res, load, torque)
