"""Units: imperial-to-SI constants and a small parser for quantities with units.

Everything inside rovsim is SI (m, kg, N, s, rad, W, J).  The thesis gives many
values in imperial units; they are converted here, once, when a mission or
design file is read.  Nothing else in the package converts units.

A quantity string is ``"<number> <unit expression>"``, for example
``"0.3 psi"``, ``"12.05 1/m"``, ``"2.3 lbf/in^1.7"`` or ``"145 W*h/kg"``.
A unit expression is a product of unit symbols, each with an optional
exponent (``^``, which may be fractional or negative), joined by ``*`` or
``/``.  Everything after the first ``/`` is in the denominator, so
``W*h/kg`` means W·h·kg⁻¹ and ``lbf/in^2`` means lbf·in⁻².
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

# --- exact conversion constants (SI per unit) ---------------------------------
INCH = 0.0254  #: m per inch (exact)
FOOT = 0.3048  #: m per foot (exact)
LBM = 0.45359237  #: kg per pound-mass (exact)
G0 = 9.80665  #: standard gravity, m/s^2 (exact; defines lbf)
LBF = LBM * G0  #: N per pound-force (4.4482216152605 N)
PSI = LBF / INCH**2  #: Pa per psi
KSI = 1000.0 * PSI  #: Pa per ksi
DEG = math.pi / 180.0  #: rad per degree
MINUTE = 60.0
HOUR = 3600.0

# Dimension vectors: exponents of (kg, m, s, rad).
_DIM_NAMES = ("kg", "m", "s", "rad")


@dataclass(frozen=True)
class Dim:
    """Physical dimension as exponents of kg, m, s and rad."""

    kg: float = 0.0
    m: float = 0.0
    s: float = 0.0
    rad: float = 0.0

    def __mul__(self, other: "Dim") -> "Dim":
        return Dim(self.kg + other.kg, self.m + other.m, self.s + other.s, self.rad + other.rad)

    def __pow__(self, p: float) -> "Dim":
        return Dim(self.kg * p, self.m * p, self.s * p, self.rad * p)

    def close(self, other: "Dim", tol: float = 1e-9) -> bool:
        return all(abs(a - b) <= tol for a, b in zip(self._t(), other._t()))

    def _t(self):
        return (self.kg, self.m, self.s, self.rad)

    def __str__(self) -> str:
        parts = []
        for name, e in zip(_DIM_NAMES, self._t()):
            if abs(e) < 1e-12:
                continue
            parts.append(name if abs(e - 1) < 1e-12 else f"{name}^{e:g}")
        return "*".join(parts) if parts else "1"


ONE = Dim()
MASS = Dim(kg=1)
LENGTH = Dim(m=1)
TIME = Dim(s=1)
ANGLE = Dim(rad=1)
FORCE = Dim(kg=1, m=1, s=-2)
PRESSURE = Dim(kg=1, m=-1, s=-2)
POWER = Dim(kg=1, m=2, s=-3)
ENERGY = Dim(kg=1, m=2, s=-2)
ACCEL = Dim(m=1, s=-2)
SPEED = Dim(m=1, s=-1)
DENSITY = Dim(kg=1, m=-3)
UNIT_WEIGHT = Dim(kg=1, m=-2, s=-2)  # N/m^3
FREQ = Dim(s=-1)
AREAL_DENSITY = Dim(m=-2)  # count per area
LINEAR_DENSITY = Dim(m=-1)  # count per length
SPECIFIC_ENERGY = Dim(m=2, s=-2)  # J/kg
IRRADIANCE = Dim(kg=1, s=-3)  # W/m^2
MASS_PER_AREA = Dim(kg=1, m=-2)
MASS_PER_POWER = Dim(m=-2, s=3)  # kg/W = s^3/m^2

# symbol -> (SI factor, dimension)
_UNITS: dict[str, tuple[float, Dim]] = {
    "1": (1.0, ONE),
    # length
    "m": (1.0, LENGTH),
    "cm": (0.01, LENGTH),
    "mm": (0.001, LENGTH),
    "km": (1000.0, LENGTH),
    "in": (INCH, LENGTH),
    "ft": (FOOT, LENGTH),
    # mass
    "kg": (1.0, MASS),
    "g": (0.001, MASS),
    "lb": (LBM, MASS),
    "lbm": (LBM, MASS),
    # force
    "N": (1.0, FORCE),
    "kN": (1000.0, FORCE),
    "lbf": (LBF, FORCE),
    # pressure
    "Pa": (1.0, PRESSURE),
    "kPa": (1000.0, PRESSURE),
    "MPa": (1e6, PRESSURE),
    "psi": (PSI, PRESSURE),
    "ksi": (KSI, PRESSURE),
    # time
    "s": (1.0, TIME),
    "min": (MINUTE, TIME),
    "h": (HOUR, TIME),
    "hr": (HOUR, TIME),
    # angle
    "rad": (1.0, ANGLE),
    "deg": (DEG, ANGLE),
    # power, energy
    "W": (1.0, POWER),
    "kW": (1000.0, POWER),
    "J": (1.0, ENERGY),
}

_NUM_RE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?inf|nan)\s*(.*?)\s*$", re.I)
_SYM_RE = re.compile(r"^([A-Za-z]+|1)(?:\^\(?([-+]?\d*\.?\d+)\)?)?$")


class UnitError(ValueError):
    """A quantity string could not be parsed or has the wrong dimension."""


def parse_unit(expr: str) -> tuple[float, Dim]:
    """Parse a unit expression such as ``"lbf/in^1.7"`` into (SI factor, dimension)."""
    expr = expr.strip().replace("·", "*").replace(" ", "")
    if expr == "":
        return 1.0, ONE
    num, slash, den = expr.partition("/")
    factor, dim = 1.0, ONE
    for sign, part in ((1.0, num), (-1.0, den)):
        if part == "" and sign < 0 and slash:
            raise UnitError(f"empty denominator in unit {expr!r}")
        if part == "":
            continue
        for sym in part.replace("/", "*").split("*"):
            m = _SYM_RE.match(sym)
            if not m or m.group(1) not in _UNITS:
                known = ", ".join(sorted(k for k in _UNITS if k != "1"))
                raise UnitError(f"unknown unit {sym!r} in {expr!r} (known units: {known})")
            f, d = _UNITS[m.group(1)]
            p = float(m.group(2)) if m.group(2) else 1.0
            factor *= f ** (sign * p)
            dim = dim * (d ** (sign * p))
    return factor, dim


def parse_quantity(text: str) -> tuple[float, Dim]:
    """Parse ``"<number> <unit>"`` into (value in SI, dimension)."""
    if not isinstance(text, str):
        raise UnitError(f"expected a string like '0.3 psi', got {text!r}")
    m = _NUM_RE.match(text)
    if not m:
        raise UnitError(f"cannot read a number followed by a unit in {text!r}")
    value = float(m.group(1))
    factor, dim = parse_unit(m.group(2))
    return value * factor, dim


#: Names and example units of the dimensions rovsim reads, for messages: (dimension, name, units).
_DIM_WORDS = (
    (ONE, "a plain number", ()),
    (LENGTH, "a length", ("m", "cm", "mm", "km", "in", "ft")),
    (MASS, "a mass", ("kg", "g", "lb")),
    (TIME, "a time", ("s", "min", "h")),
    (ANGLE, "an angle", ("deg", "rad")),
    (FORCE, "a force", ("N", "kN", "lbf")),
    (PRESSURE, "a pressure", ("Pa", "kPa", "psi")),
    (POWER, "a power", ("W", "kW")),
    (ENERGY, "an energy", ("J", "W*h")),
    (SPEED, "a speed", ("m/s", "km/h", "in/s")),
    (ACCEL, "an acceleration", ("m/s^2", "ft/s^2")),
    (DENSITY, "a density", ("kg/m^3", "lb/ft^3")),
    (UNIT_WEIGHT, "a unit weight", ("N/m^3", "lbf/ft^3")),
    (FREQ, "a rate", ("1/s", "1/min")),
    (AREAL_DENSITY, "a number per area", ("1/m^2", "1/ft^2")),
    (LINEAR_DENSITY, "a number per length", ("1/m", "1/ft")),
    (SPECIFIC_ENERGY, "an energy per mass", ("J/kg", "W*h/kg")),
    (IRRADIANCE, "an irradiance", ("W/m^2",)),
    (MASS_PER_AREA, "a mass per area", ("kg/m^2", "lb/ft^2")),
    (MASS_PER_POWER, "a mass per power", ("kg/W", "kg/kW")),
)


def _si_expression(dim: Dim) -> str:
    """The dimension as an SI unit expression: ``"N/m^2.7"`` for force per length^2.7, else ``"kg*m^-1*s^-2"``."""
    if abs(dim.kg - 1) < 1e-12 and abs(dim.s + 2) < 1e-12 and abs(dim.rad) < 1e-12:
        e = dim.m - 1.0  # N * m^e
        if abs(e) < 1e-12:
            return "N"
        return f"N/m^{-e:g}" if e < 0 else f"N*m^{e:g}"
    return str(dim)


def describe(dim: Dim) -> str:
    """A dimension in words with its usual units: ``"a pressure (Pa, kPa, psi)"``.

    Dimensions without a name (e.g. k_c's N/m^(n+1)) read ``"a quantity in N/m^2.7 (or any unit of that dimension)"``.
    """
    for d, name, units in _DIM_WORDS:
        if d.close(dim):
            return f"{name} ({', '.join(units)})" if units else name
    return f"a quantity in {_si_expression(dim)} (or any unit of that dimension)"


def example_unit(dim: Dim) -> str:
    """A unit to show in an example value of dimension ``dim`` (``"psi"`` for a pressure, ``"N/m^2.7"``, ...)."""
    for d, _, units in _DIM_WORDS:
        if d.close(dim) and units:
            return units[-1] if d is PRESSURE else units[0]
    return _si_expression(dim)


def to_si(text: str, expected: Dim) -> float:
    """Convert a quantity string to SI, checking it has dimension ``expected``.

    Raises :class:`UnitError` naming, in words, the expected and received dimensions
    (``"'3 kg' is a mass (kg, g, lb), not a length (m, cm, mm, km, in, ft)"``).
    """
    value, dim = parse_quantity(text)
    if not dim.close(expected):
        raise UnitError(f"{text!r} is {describe(dim)}, not {describe(expected)}")
    return value
