"""The robot: decision variables (Table 3.1), drive power and subsystem masses (§2.4).

Units: lengths [m], angles [rad], masses [kg], power [W], forces [N].
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import numpy as np

from rovsim.io import units as u

__all__ = [
    "RobotDesign",
    "DESIGN_VARIABLES",
    "NAMED_DESIGNS",
    "named_design",
    "chassis_mass",
    "wheel_mass",
    "motor_mass",
    "solar_mass",
    "battery_mass",
    "management_mass",
    "drive_power",
    "obstacle_resistance",
]


@dataclass(frozen=True)
class RobotDesign:
    """The Table 3.1 decision variables, SI.  Fields may be floats or equal-shape arrays.

    ``theta_dn`` is the allowable downhill slope as a positive magnitude.
    The track C equals the wheelbase B (Table 3.1).
    """

    B: float  #: wheelbase = track C [m]
    d_w: float  #: wheel diameter [m]
    b_w: float  #: wheel width [m]
    eps: float  #: CoG forward bias [m]
    h_c: float  #: chassis vertical thickness [m]
    b_c: float  #: chassis horizontal thickness [m]
    theta_up: float  #: allowable uphill slope [rad]
    theta_dn: float  #: allowable downhill slope, magnitude [rad]
    h: float  #: allowable bump height [m]
    L: float  #: allowable ditch length [m]

    @property
    def C(self):
        """Track [m], equal to the wheelbase (Table 3.1)."""
        return self.B

    def to_array(self) -> np.ndarray:
        """Decision vector in :data:`DESIGN_VARIABLES` order."""
        return np.array([getattr(self, n) for n in DESIGN_VARIABLES], dtype=float)

    @classmethod
    def from_array(cls, x) -> "RobotDesign":
        """Build from a vector (or an (..., 10) array: fields become arrays)."""
        x = np.asarray(x, dtype=float)
        if x.shape[-1] != len(DESIGN_VARIABLES):
            raise ValueError(f"a design vector has {len(DESIGN_VARIABLES)} entries ({', '.join(DESIGN_VARIABLES)}), got shape {x.shape}")
        if x.ndim == 1:
            return cls(*(float(v) for v in x))
        return cls(*(x[..., i] for i in range(x.shape[-1])))

    def to_dict(self) -> dict:
        return {k: (float(v) if np.ndim(v) == 0 else np.asarray(v).tolist()) for k, v in asdict(self).items()}

    @classmethod
    def from_file(cls, path) -> "RobotDesign":
        """Read a design TOML file whose values carry units (``B = "27.96 in"``)."""
        import tomllib

        from rovsim.io.mission import MissionError

        try:
            with open(path, "rb") as fh:
                raw = tomllib.load(fh)
        except FileNotFoundError:
            raise MissionError(str(path), [("<file>", "no such design file")]) from None
        except tomllib.TOMLDecodeError as exc:
            raise MissionError(str(path), [("<file>", f"not valid TOML: {exc}")]) from None
        raw = raw.get("design", raw)
        return cls.from_mapping(raw, source=str(path), allow_bare_numbers=False)

    @classmethod
    def from_mapping(cls, raw: dict, source="<design>", allow_bare_numbers: bool = True) -> "RobotDesign":
        """Validate a mapping of field -> quantity string (or SI float) into a design.

        Design *files* must give units (``allow_bare_numbers=False``); the Python
        API may pass SI floats."""
        from rovsim.io.mission import MissionError

        problems, vals = [], {}
        for key in raw:
            if key not in _DIMS:
                problems.append((key, f"unknown design variable (allowed: {', '.join(DESIGN_VARIABLES)})"))
        for name, dim in _DIMS.items():
            if name not in raw:
                problems.append((name, f"missing; a quantity of dimension {dim}"))
                continue
            value = raw[name]
            if not allow_bare_numbers and isinstance(value, (int, float)) and not isinstance(value, bool):
                problems.append((name, f"{value!r} has no unit; write it as a string with a unit of dimension {dim}, e.g. \"{value} in\""))
                continue
            try:
                v = float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else u.to_si(value, dim)
            except (u.UnitError, TypeError, ValueError) as exc:
                problems.append((name, f"{value!r}: {exc}"))
                continue
            if not np.isfinite(v) or (name not in ("eps",) and v <= 0):
                problems.append((name, f"{value!r} must be finite{'' if name == 'eps' else ' and > 0'}"))
                continue
            vals[name] = v
        if problems:
            raise MissionError(source, problems)
        return cls(**vals)


DESIGN_VARIABLES = tuple(f.name for f in fields(RobotDesign))
_DIMS = {
    "B": u.LENGTH,
    "d_w": u.LENGTH,
    "b_w": u.LENGTH,
    "eps": u.LENGTH,
    "h_c": u.LENGTH,
    "b_c": u.LENGTH,
    "theta_up": u.ANGLE,
    "theta_dn": u.ANGLE,
    "h": u.LENGTH,
    "L": u.LENGTH,
}

#: Named designs.  ``thesis-table-4.3``: Table 4.3 (the 12-robot team's design),
#: converted from inches and degrees.
NAMED_DESIGNS = {
    "thesis-table-4.3": RobotDesign(
        B=27.96 * u.INCH,
        d_w=16.94 * u.INCH,
        b_w=1.694 * u.INCH,
        eps=4.378 * u.INCH,
        b_c=0.325 * u.INCH,  # "Chassis Horizontal Thickness"
        h_c=0.482 * u.INCH,  # "Chassis Vertical Thickness"
        theta_up=51.81 * u.DEG,
        theta_dn=39.90 * u.DEG,
        h=5.678 * u.INCH,
        L=16.89 * u.INCH,
    ),
}

#: Table 4.3's subsystem masses [kg], for comparison.
TABLE_4_3_MASSES = {
    "payload": 30 * u.LBM,
    "electronics": 10 * u.LBM,
    "thermal": 5 * u.LBM,
    "chassis": 3 * u.LBM,
    "wheels": 6 * u.LBM,
    "motors": 5 * u.LBM,
    "power": 12 * u.LBM,
}


def named_design(name_or_path) -> RobotDesign:
    """A design by name (see :data:`NAMED_DESIGNS`) or from a TOML file."""
    from pathlib import Path

    from rovsim.io.mission import MissionError

    if name_or_path in NAMED_DESIGNS:
        return NAMED_DESIGNS[name_or_path]
    p = Path(str(name_or_path))
    if p.exists():
        return RobotDesign.from_file(p)
    raise MissionError(str(name_or_path), [("--design", f"not a file and not a named design (named: {', '.join(NAMED_DESIGNS)})")])


# ----------------------------------------------------------------------------
# Subsystem masses (Eqs. 2.15-2.21)
# ----------------------------------------------------------------------------
def chassis_mass(rho, b_c, h_c, B, C):
    """Ladder-frame chassis mass, Eq. (2.15): ρ b_c h_c (2B + 4C) [kg].

    Parameters
    ----------
    rho : numeric
        Chassis material density [kg/m^3].
    b_c, h_c : numeric
        Section thicknesses [m].
    B, C : numeric
        Wheelbase and track [m].
    """
    return rho * b_c * h_c * (2.0 * B + 4.0 * C)  # Eq. (2.15)


def wheel_mass(d_w, b_w):
    """Mass of the four wheels, Eq. (2.17): 4 x 26.5 d_w^2.81 b_w^0.4 [kg], d_w and b_w in m."""
    return 4.0 * 26.5 * np.asanyarray(d_w) ** 2.81 * np.asanyarray(b_w) ** 0.4  # Eq. (2.17)


def motor_mass(P_drive, a, b, P_ref):
    """Mass of the four hub motors, Eq. (2.16): 4 a (P_drive / 4 / P_ref)^b [kg].

    Parameters
    ----------
    P_drive : numeric
        Average drive power [W]; negative values are treated as 0 (erratum 24).
    a : numeric
        Fit coefficient [kg].
    b : numeric
        Fit exponent [-].
    P_ref : numeric
        Power unit of the fit [W] (1 kW for a = 9.67 kg, b = 0.61; erratum 22).
    """
    p = np.maximum(np.asanyarray(P_drive, dtype=float), 0.0)
    return 4.0 * a * (p / (4.0 * P_ref)) ** b  # Eq. (2.16)


def solar_mass(P, rho_solar, oversizing, eta, irradiance, mode="one_plus"):
    """Solar panel mass, Eq. (2.19) [kg].

    ``mode="literal"``: ρ P s / (η I) as printed; ``"one_plus"``: ρ P (1+s)/(η I),
    reading s = 0.25 as 25 % oversizing.
    """
    factor = (1.0 + oversizing) if mode == "one_plus" else oversizing
    return rho_solar * P * factor / (eta * irradiance)  # Eq. (2.19)


def battery_mass(P, T_backup, c_batt):
    """Battery mass, Eq. (2.20): T_backup P / c_batt [kg] (P [W], T [s], c [J/kg])."""
    return T_backup * P / c_batt  # Eq. (2.20)


def management_mass(P, k_P):
    """Power management mass, Eq. (2.21): k_P P [kg] (k_P [kg/W])."""
    return k_P * P  # Eq. (2.21)


def obstacle_resistance(R_front, R_rear):
    r"""Average resistance from an obstacle, Eq. (2.9): :math:`\tfrac12(R_{rear}+R_{front})/2` [N].

    Negative threshold impedances (small ditches) are clipped at 0 (erratum 24).
    """
    return 0.25 * (np.maximum(R_front, 0.0) + np.maximum(R_rear, 0.0))  # Eq. (2.9)


def drive_power(v, R_slope, N_bump, Y_bump, R_bump, N_ditch, Y_ditch, R_ditch):
    r"""Average drive power, Eq. (2.8) [W].

    .. math:: P_{drive} = v(R_{slope} + \dot N_b\bar Y_bR_b + \dot N_d\bar Y_dR_d)

    Parameters
    ----------
    v : numeric
        Nominal velocity [m/s].
    R_slope : numeric
        Resistance on the mean slope, soil included [N]; clipped at 0.
    N_bump, N_ditch : numeric
        Traversable encounters per metre, Eq. (2.11) [1/m].
    Y_bump, Y_ditch : numeric
        Mean traversed size, Eq. (2.12) [m].
    R_bump, R_ditch : numeric
        Average obstacle resistance, Eq. (2.9) [N].
    """
    return v * (np.maximum(R_slope, 0.0) + N_bump * Y_bump * R_bump + N_ditch * Y_ditch * R_ditch)  # Eq. (2.8)
