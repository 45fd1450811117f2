"""Wheel-soil interaction: Bekker rigid wheel in loose soil (thesis App. A).

Drawbar pull of one wheel, Eq. (2.7):
:math:`F_{dp} = F_s + F_g - R_c - R_b - R_r`.

All functions are numpy vectorised and SI: forces [N], lengths [m],
pressures [Pa], angles [rad], k_c [N/m^(n+1)], k_phi [N/m^(n+2)],
unit weight [N/m^3].  A wheel load <= 0 (a lifted wheel) gives zero sinkage
and zero force.

References
----------
.. [1] The seed thesis, App. A.
.. [2] Wong, J. Y. (2008), *Theory of Ground Vehicles*, 4th ed., Wiley, Ch. 2.
.. [3] Bekker, M. G. (1969), *Introduction to Terrain-Vehicle Systems*.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovsim.model.wong_reece import WongReeceSoil, solve_wheel

__all__ = [
    "sinkage",
    "contact_length",
    "contact_area",
    "soil_thrust",
    "soil_thrust_janosi_hanamoto",
    "flow_value",
    "grouser_thrust",
    "compaction_resistance",
    "bulldozing_resistance",
    "rolling_resistance",
    "WheelForces",
    "wheel_forces",
]


def sinkage(wheel_load, d_w, b_w, k_c, k_phi, n):
    r"""Static sinkage of a rigid wheel, Eq. (A.5) [m].

    .. math:: z_w = \left[\frac{3W}{(3-n)(k_c + b_w k_\phi)\sqrt{d_w}}\right]^{\frac{2}{2n+1}}

    Parameters
    ----------
    wheel_load : numeric
        Vertical load on one wheel W [N].
    d_w : numeric
        Wheel diameter [m].
    b_w : numeric
        Wheel width [m].
    k_c : numeric
        Cohesive modulus [N/m^(n+1)].
    k_phi : numeric
        Frictional modulus [N/m^(n+2)].
    n : numeric
        Sinkage exponent [-].
    """
    w = np.maximum(np.asanyarray(wheel_load, dtype=float), 0.0)
    return (3.0 * w / ((3.0 - n) * (k_c + b_w * k_phi) * np.sqrt(d_w))) ** (2.0 / (2.0 * n + 1.0))  # Eq. (A.5)


def contact_length(z_w, d_w):
    r"""Horizontal wheel-soil contact length, Eq. (A.3): :math:`l_w=\sqrt{(d_w-z_w)z_w}` [m].

    Parameters
    ----------
    z_w : numeric
        Sinkage [m].
    d_w : numeric
        Wheel diameter [m].
    """
    return np.sqrt(np.maximum((d_w - z_w) * z_w, 0.0))  # Eq. (A.3)


def contact_area(l_w, b_w):
    """Horizontal contact area, Eq. (A.4): A_w = b_w l_w [m^2]."""
    return b_w * l_w  # Eq. (A.4)


def soil_thrust(wheel_load, area, l_w, cohesion, phi, slip, K):
    r"""Mohr-Coulomb soil thrust with slip, Eq. (A.1) [N].

    .. math:: F_s = (cA_w + W\tan\phi)\left(1 - e^{-s l_w/K}\right)

    Parameters
    ----------
    wheel_load : numeric
        Vertical wheel load W [N].
    area : numeric
        Contact area A_w [m^2].
    l_w : numeric
        Contact length [m].
    cohesion : numeric
        Soil cohesion c [Pa].
    phi : numeric
        Angle of internal friction [rad].
    slip : numeric
        Wheel slip s, Eq. (A.2) [-].
    K : numeric
        Shear deformation modulus [m].
    """
    w = np.maximum(wheel_load, 0.0)
    return (cohesion * area + w * np.tan(phi)) * (1.0 - np.exp(-slip * l_w / K))  # Eq. (A.1)


def soil_thrust_janosi_hanamoto(wheel_load, area, l_w, cohesion, phi, slip, K):
    r"""Soil thrust with the shear stress averaged over the contact, Eq. (A.1) as Janosi-Hanamoto integrate it [N].

    .. math:: F_s = (cA_w + W\tan\phi)\left[1 - \frac{K}{s l_w}\left(1 - e^{-s l_w/K}\right)\right]

    The shear displacement grows along the contact, j(x) = s x for a point
    that has travelled x from the front of the patch, and the shear stress is
    τ(x) = (c + p tan φ)(1 - e^{-j/K}) (Janosi & Hanamoto 1961).  Eq. (A.1) as
    printed applies the stress at the *rear* of the patch (x = l_w) to the
    whole patch; integrating τ over 0 <= x <= l_w at uniform pressure gives
    the bracket above (the same integral as Wong 2008, Ch. 2, for a
    uniform contact pressure).  For the Table 4.3 wheel
    (s l_w / K = 1.18) the printed factor is 0.693 and the averaged one 0.413,
    so the printed form is optimistic by 68 %.  As s l_w/K -> infinity both
    factors tend to 1; as s l_w/K -> 0 this one tends to s l_w / (2K).

    Parameters as in :func:`soil_thrust`.
    """
    w = np.maximum(wheel_load, 0.0)
    x = np.asanyarray(slip * l_w / K, dtype=float)
    safe = np.where(x > 0.0, x, 1.0)
    factor = np.where(x > 0.0, 1.0 + np.expm1(-safe) / safe, 0.0)  # 1 - (1 - e^{-x})/x, Eq. (A.1) averaged
    return (cohesion * area + w * np.tan(phi)) * factor


def flow_value(phi):
    r"""Flow value :math:`N_\phi = \tan^2(45^\circ + \phi/2)`, Eq. (A.7) [-]."""
    return np.tan(np.pi / 4.0 + 0.5 * np.asanyarray(phi)) ** 2  # Eq. (A.7)


def grouser_thrust(b_w, h_g, unit_weight, cohesion, phi, surcharge):
    r"""Thrust of one grouser acting as a soil-cutting blade, Eq. (A.6) [N].

    Bekker's blade form, as corrected in docs/thesis-notes.md (erratum 8):

    .. math:: F_g = b_w h_g\left(\tfrac12\gamma_s h_g N_\phi + q N_\phi + 2c\sqrt{N_\phi}\right)

    where q is a *pressure*.  The thesis prints the wheel load W_w in place of
    q and omits the h_g in the γ term; both are dimensionally inconsistent.

    Parameters
    ----------
    b_w : numeric
        Wheel (blade) width [m].
    h_g : numeric
        Grouser height [m].
    unit_weight : numeric
        Soil unit weight γ_s [N/m^3].
    cohesion : numeric
        c [Pa].
    phi : numeric
        Internal friction angle [rad].
    surcharge : numeric
        Surcharge pressure q on the soil in front of the blade [Pa].
    """
    nphi = flow_value(phi)
    return b_w * h_g * (0.5 * unit_weight * h_g * nphi + surcharge * nphi + 2.0 * cohesion * np.sqrt(nphi))  # Eq. (A.6)


def compaction_resistance(wheel_load, d_w, b_w, k_c, k_phi, n):
    r"""Compaction resistance of a rigid wheel, Eq. (A.8) [N].

    .. math:: R_c = \frac{(3W/\sqrt{d_w})^{\frac{2n+2}{2n+1}}}
              {(3-n)^{\frac{2n+2}{2n+1}}(n+1)(k_c+b_wk_\phi)^{\frac{1}{2n+1}}}

    Parameters as in :func:`sinkage`.
    """
    w = np.maximum(np.asanyarray(wheel_load, dtype=float), 0.0)
    e = (2.0 * n + 2.0) / (2.0 * n + 1.0)
    return (3.0 * w / np.sqrt(d_w)) ** e / ((3.0 - n) ** e * (n + 1.0) * (k_c + b_w * k_phi) ** (1.0 / (2.0 * n + 1.0)))  # Eq. (A.8)


def bulldozing_resistance(z_w, d_w, b_w, cohesion, phi, unit_weight, N_c, N_gamma):
    r"""Bulldozing resistance of a rigid wheel, Eqs. (A.9)-(A.13) [N].

    As corrected against Bekker/Wong (errata 9): γ multiplies the second term,
    and the last term uses tan(45° + φ/2):

    .. math:: R_b = \frac{b\sin(\alpha+\phi)}{2\sin\alpha\cos\phi}(2zcK_c + \gamma z^2K_\gamma)
              + \frac{\pi\gamma l_r^3(90^\circ-\phi)}{540} + \frac{\pi c l_r^2}{180}
              + c l_r^2\tan(45^\circ+\phi/2)

    with α = arccos(1 - 2z/d) (A.10), l_r = z tan²(45° - φ/2) (A.11),
    K_c = (N_c - tan φ)cos²φ (A.12) and K_γ = (2N_γ/tan φ + 1)cos²φ (A.13).
    The angles in the second and third terms are in degrees, as in Wong.

    Parameters
    ----------
    z_w : numeric
        Sinkage [m].
    d_w, b_w : numeric
        Wheel diameter and width [m].
    cohesion : numeric
        c [Pa].
    phi : numeric
        Internal friction angle [rad].
    unit_weight : numeric
        γ [N/m^3].
    N_c, N_gamma : numeric
        Terzaghi bearing capacity factors [-].
    """
    z = np.maximum(np.asanyarray(z_w, dtype=float), 0.0)
    alpha = np.arccos(np.clip(1.0 - 2.0 * z / d_w, -1.0, 1.0))  # Eq. (A.10)
    l_r = z * np.tan(np.pi / 4.0 - 0.5 * phi) ** 2  # Eq. (A.11)
    Kc = (N_c - np.tan(phi)) * np.cos(phi) ** 2  # Eq. (A.12)
    Kg = (2.0 * N_gamma / np.tan(phi) + 1.0) * np.cos(phi) ** 2  # Eq. (A.13)
    phi_deg = np.degrees(phi)
    with np.errstate(invalid="ignore", divide="ignore"):
        front = b_w * np.sin(alpha + phi) / (2.0 * np.sin(alpha) * np.cos(phi)) * (2.0 * z * cohesion * Kc + unit_weight * z * z * Kg)
    front = np.where(z > 0.0, front, 0.0)
    rb = (
        front
        + np.pi * unit_weight * l_r**3 * (90.0 - phi_deg) / 540.0
        + np.pi * cohesion * l_r**2 / 180.0
        + cohesion * l_r**2 * np.tan(np.pi / 4.0 + 0.5 * phi)
    )  # Eq. (A.9)
    return rb


def rolling_resistance(wheel_load, f):
    """Internal rolling resistance, Eq. (A.14): R_r = f W [N].

    Parameters
    ----------
    wheel_load : numeric
        Wheel load [N].
    f : numeric
        Coefficient of rolling friction [-].
    """
    return f * np.maximum(wheel_load, 0.0)  # Eq. (A.14)


@dataclass(frozen=True)
class WheelForces:
    """Components of one wheel's drawbar pull (Table 2.2), SI.

    Every field is a float or an array of the broadcast shape of the inputs.
    """

    sinkage: object  #: z_w [m]
    contact_length: object  #: l_w [m]
    contact_area: object  #: A_w [m^2]
    soil_thrust: object  #: F_s [N]
    grouser_thrust: object  #: F_g [N]
    compaction: object  #: R_c [N]
    bulldozing: object  #: R_b [N]
    rolling: object  #: R_r [N]

    @property
    def drawbar_pull(self):
        """F_dp = F_s + F_g - R_c - R_b - R_r, Eq. (2.7) [N]."""
        return self.soil_thrust + self.grouser_thrust - self.compaction - self.bulldozing - self.rolling  # Eq. (2.7)

    @property
    def resistance(self):
        """Soil and internal resistance R_c + R_b + R_r [N]."""
        return self.compaction + self.bulldozing + self.rolling


def wheel_forces(wheel_load, d_w, b_w, soil, constants, options) -> WheelForces:
    """All drawbar-pull components for one wheel (App. A).

    Parameters
    ----------
    wheel_load : numeric
        Vertical load on the wheel [N].
    d_w, b_w : numeric
        Wheel diameter and width [m].
    soil : rovsim.io.mission.Soil
    constants : rovsim.io.mission.Constants
        Uses wheel_slip, grouser_height_ratio and rolling_friction.
    options : rovsim.io.mission.ModelOptions
        ``bulldozing`` (include R_b), ``grouser_surcharge``, ``soil_thrust``
        (Eq. A.1 printed or patch-averaged) and ``wheel_soil``: with
        ``"wong_reece"`` the sinkage, contact length, soil thrust and
        compaction (motion) resistance come from
        :func:`rovsim.model.wong_reece.solve_wheel` at the nominal slip, and
        ``soil_thrust`` is not used.
    """
    w = np.maximum(np.asanyarray(wheel_load, dtype=float), 0.0)
    if options.wheel_soil == "wong_reece":
        # Sinkage, thrust and compaction from the stress integrals of rovsim.model.wong_reece
        # (slip sinkage, θ_m = (c1 + c2 s) θ_1); grousers, bulldozing and rolling as below.
        wr = solve_wheel(w, d_w, b_w, constants.wheel_slip, WongReeceSoil(
            soil.cohesion, soil.friction_angle, soil.k_c, soil.k_phi, soil.n, soil.shear_modulus_K,
            options.wong_reece_c1, options.wong_reece_c2))
        z, lw, fs, rc = wr.sinkage, wr.contact_length, wr.thrust, wr.resistance
        aw = contact_area(lw, b_w)
    else:
        z = sinkage(w, d_w, b_w, soil.k_c, soil.k_phi, soil.n)
        lw = contact_length(z, d_w)
        aw = contact_area(lw, b_w)
        thrust = soil_thrust_janosi_hanamoto if options.soil_thrust == "janosi_hanamoto" else soil_thrust
        fs = thrust(w, aw, lw, soil.cohesion, soil.friction_angle, constants.wheel_slip, soil.shear_modulus_K)
        rc = compaction_resistance(w, d_w, b_w, soil.k_c, soil.k_phi, soil.n)
    if options.grouser_surcharge == "contact_pressure":
        with np.errstate(invalid="ignore", divide="ignore"):
            q = np.where(aw > 0.0, w / np.where(aw > 0, aw, 1.0), 0.0)
    else:
        q = 0.0
    hg = constants.grouser_height_ratio * d_w
    fg = grouser_thrust(b_w, hg, soil.unit_weight, soil.cohesion, soil.friction_angle, q)
    fg = np.where(w > 0.0, fg, 0.0)  # a lifted wheel's grousers bite nothing
    if options.bulldozing:
        rb = bulldozing_resistance(z, d_w, b_w, soil.cohesion, soil.friction_angle, soil.unit_weight, soil.bearing_Nc, soil.bearing_Ngamma)
    else:
        rb = np.zeros_like(z)
    rr = rolling_resistance(w, constants.rolling_friction)
    return WheelForces(z, lw, aw, fs, fg, rc, rb, rr)
