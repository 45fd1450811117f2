"""What every mission field accepts: unit (dimension), range, choices, default.

:data:`FIELD_SPECS` maps each TOML table to its section dataclass
(:mod:`rovsim.io.sections`) and to one :class:`FieldSpec` per field.  The
loader (:mod:`rovsim.io.loader`) reads a table against these specifications,
and the error messages say what a field allows from them
(:meth:`FieldSpec.allowed`).  :func:`parse_team_sizes` reads the team-size
syntax (``"1-20"``, ``"8,11,12,16"``) of ``budget.team_sizes`` and of the
command line's ``--teams``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from rovsim.io import units as u
from rovsim.io.sections import Budget, Constants, Delays, ModelOptions, Planner, Reliability, Soil, Tasks, Terrain

__all__ = ["FieldSpec", "Q", "NUM", "INT", "CHOICE", "BOOL", "FIELD_SPECS", "TOP_KEYS", "parse_team_sizes", "check_range",
           "unit_suffix_key"]


@dataclass(frozen=True)
class FieldSpec:
    """What one mission field accepts.

    ``kind`` is ``"q"`` (a quantity with a unit of dimension ``dim``, read to
    SI), ``"num"``, ``"int"``, ``"bool"``, ``"choice"`` (one of ``choices``) or
    ``"teams"`` (:func:`parse_team_sizes`); ``lo``/``hi`` bound the SI value
    (open bounds when ``lo_open``/``hi_open``); a field with a ``default`` may
    be left out, and so may an ``optional`` one, which then holds None (its
    meaning, ``unset``, is said in the messages).  Build one with :func:`Q`,
    :func:`NUM`, :func:`INT`, :func:`CHOICE` or :func:`BOOL`.
    """

    kind: str  # "q" (quantity), "num", "int", "bool", "choice", "str", "teams", "qlist"
    dim: Any = None  # units.Dim, or callable(raw_section_values)->Dim
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple = ()
    default: Any = None  # if not None the field is optional
    doc: str = ""
    optional: bool = False  # may be left out without a default: the section then holds None
    unset: str = ""  # what None means, in words ("the footprint width / 10")

    @property
    def required(self) -> bool:
        """True when the field must be given (it has neither a default nor is optional)."""
        return self.default is None and not self.optional

    def allowed(self, dim=None) -> str:
        """What the field accepts, in words; ``dim`` is the resolved dimension of a quantity whose unit depends
        on other fields (k_c, k_phi)."""
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "bool":
            return "true or false"
        if self.kind == "teams":
            return "team sizes like '1-20' or '8,11,12,16' (integers >= 1)"
        parts = []
        if self.lo is not None:
            parts.append(f"{'>' if self.lo_open else '>='} {self.lo:g}")
        if self.hi is not None:
            parts.append(f"{'<' if self.hi_open else '<='} {self.hi:g}")
        rng = " and ".join(parts) if parts else "any finite value"
        if self.kind == "q":
            d = dim if dim is not None else (None if callable(self.dim) else self.dim)
            what = u.describe(d) if d is not None else "a quantity whose unit depends on soil.n (docs: README, Mission files)"
            text = f"{what}, finite and {rng} in SI units" if parts else f"{what}, finite"
            return text + (f", or left out ({self.unset})" if self.optional and self.unset else "")
        if self.kind == "int":
            return f"an integer {rng}"
        return f"a finite number {rng}" + (f", or left out ({self.unset})" if self.optional and self.unset else "")

    def _dimstr(self):
        return "see docs" if callable(self.dim) else str(self.dim)


def Q(dim, *, lo=None, hi=None, lo_open=False, hi_open=False, default=None, doc="", optional=False, unset=""):
    return FieldSpec("q", dim, lo, hi, lo_open, hi_open, default=default, doc=doc, optional=optional, unset=unset)


def NUM(lo=None, hi=None, lo_open=False, hi_open=False, default=None, doc=""):
    return FieldSpec("num", None, lo, hi, lo_open, hi_open, default=default, doc=doc)


def INT(lo=None, hi=None, default=None, doc=""):
    return FieldSpec("int", None, lo, hi, default=default, doc=doc)


def CHOICE(*choices, default=None, doc=""):
    return FieldSpec("choice", choices=tuple(choices), default=default, doc=doc)


def BOOL(default=None, doc=""):
    return FieldSpec("bool", default=default, doc=doc)


def _kc_dim(vals):  # k_c in force / length^(n+1)
    n = vals.get("n", 0.0)
    return u.FORCE * u.LENGTH ** (-(n + 1.0))


def _kphi_dim(vals):  # k_phi in force / length^(n+2)
    n = vals.get("n", 0.0)
    return u.FORCE * u.LENGTH ** (-(n + 2.0))


FIELD_SPECS: dict[str, tuple[type, dict[str, FieldSpec]]] = {
    "soil": (
        Soil,
        {
            "cohesion": Q(u.PRESSURE, lo=0),
            "friction_angle": Q(u.ANGLE, lo=0, hi=math.pi / 2, lo_open=True, hi_open=True),
            "n": NUM(lo=0, hi=3, lo_open=True, hi_open=True),
            "k_c": Q(_kc_dim, lo=0),
            "k_phi": Q(_kphi_dim, lo=0),
            "shear_modulus_K": Q(u.LENGTH, lo=0, lo_open=True),
            "unit_weight": Q(u.UNIT_WEIGHT, lo=0),
            "bearing_Nc": NUM(lo=0, lo_open=True),
            "bearing_Ngamma": NUM(lo=0, lo_open=True),
        },
    ),
    "terrain": (
        Terrain,
        {
            "slope_mean": Q(u.ANGLE, lo=-math.pi / 2, hi=math.pi / 2, lo_open=True, hi_open=True),
            "slope_sigma": Q(u.ANGLE, lo=0, hi=math.pi / 2, lo_open=True, hi_open=True),
            "bump_s": Q(u.LINEAR_DENSITY, lo=0, lo_open=True),
            "bump_L": Q(u.AREAL_DENSITY, lo=0),
            "ditch_s": Q(u.LINEAR_DENSITY, lo=0, lo_open=True),
            "ditch_L": Q(u.AREAL_DENSITY, lo=0),
        },
    ),
    "constants": (
        Constants,
        {
            "gravity": Q(u.ACCEL, lo=0, lo_open=True),
            "payload_mass": Q(u.MASS, lo=0),
            "electronics_mass": Q(u.MASS, lo=0),
            "thermal_mass": Q(u.MASS, lo=0),
            "wheel_slip": NUM(lo=0, hi=1, lo_open=True, hi_open=True),
            "grouser_height_ratio": NUM(lo=0, hi=0.5),
            "rolling_friction": NUM(lo=0, hi=1),
            "obstacle_friction": NUM(lo=0, lo_open=True, hi=5),
            "yield_strength": Q(u.PRESSURE, lo=0, lo_open=True),
            "chassis_density": Q(u.DENSITY, lo=0, lo_open=True),
            "velocity_factor": Q(u.FREQ, lo=0, lo_open=True),
            "electrical_power": Q(u.POWER, lo=0),
            "battery_specific_energy": Q(u.SPECIFIC_ENERGY, lo=0, lo_open=True),
            "battery_backup_time": Q(u.TIME, lo=0),
            "solar_irradiance": Q(u.IRRADIANCE, lo=0, lo_open=True),
            "solar_efficiency": NUM(lo=0, hi=1, lo_open=True),
            "solar_oversizing": NUM(lo=0),
            "solar_density": Q(u.MASS_PER_AREA, lo=0),
            "power_management_coefficient": Q(u.MASS_PER_POWER, lo=0),
            "motor_a": Q(u.MASS, lo=0),
            "motor_b": NUM(lo=0, lo_open=True, hi=3),
            "motor_power_ref": Q(u.POWER, lo=0, lo_open=True),
            "min_wheel_separation": Q(u.LENGTH, lo=0),
            "body_height": Q(u.LENGTH, lo=0, lo_open=True),
            "min_wheel_width_ratio": NUM(lo=0),
            "chassis_thickness_ratio": NUM(lo=0, lo_open=True),
            "max_sinkage_ratio": NUM(lo=0, hi=0.5, lo_open=True),
        },
    ),
    "budget": (
        Budget,
        {
            "mass_budget": Q(u.MASS, lo=0, lo_open=True),
            "team_sizes": FieldSpec("teams"),
        },
    ),
    "delays": (
        Delays,
        {
            "k_slope": NUM(lo=0),
            "t_star_bump": Q(u.TIME, lo=0),
            "t_star_ditch": Q(u.TIME, lo=0),
        },
    ),
    "model": (
        ModelOptions,
        {
            "cog_height": CHOICE("axle", "clearance", default="axle"),
            "bulldozing": BOOL(default=False),
            "grouser_surcharge": CHOICE("contact_pressure", "none", default="contact_pressure"),
            "solar_oversizing": CHOICE("one_plus", "literal", default="one_plus"),
            "ditch_moment_c32": CHOICE("cos", "sin", default="cos"),
            "bump_stability": CHOICE("both", "front", default="both"),
            "soil_thrust": CHOICE("printed", "janosi_hanamoto", default="printed"),
            "downhill_stress": CHOICE("downhill_axle", "mirrored_uphill", default="downhill_axle"),
            "slope_wheel_loads": CHOICE("axle", "equal", default="axle"),
            "wheel_soil": CHOICE("bekker", "wong_reece", default="bekker"),
            "wong_reece_c1": NUM(lo=0, hi=1, default=0.43),
            "wong_reece_c2": NUM(lo=0, hi=1, default=0.32),
            # the connectivity constraint of the optimizer (rovsim.optimize.connectivity); left out: off
            "max_covering": FieldSpec("num", lo=0, hi=10, lo_open=True, optional=True,
                                      unset="off: no covering constraint"),
            # the ESLV the model reports and the optimizer maximises (rovsim.model.eslv_calibrated)
            "eslv": CHOICE("thesis", "map_calibrated", default="thesis"),
        },
    ),
    "tasks": (
        Tasks,
        {
            "layout": CHOICE("radial_paths"),
            "start_x": Q(u.LENGTH, default="0 m"),
            "start_y": Q(u.LENGTH, default="0 m"),
            "n_paths": INT(lo=1, hi=64),
            "first_heading": Q(u.ANGLE, default="0 deg"),
            "sites_per_path": INT(lo=1, hi=10000),
            "site_spacing": Q(u.LENGTH, lo=0, lo_open=True),
            "first_site_distance": Q(u.LENGTH, lo=0, lo_open=True),
            "samples_per_site": INT(lo=1, hi=100),
            "sample_time": Q(u.TIME, lo=0),
        },
    ),
    "reliability": (
        Reliability,
        {
            "failure_rate_time": Q(u.FREQ, lo=0, default="0 1/h"),
            "failure_rate_distance": Q(u.LINEAR_DENSITY, lo=0, default="0 1/km"),
            "lifetime": CHOICE("exponential", "weibull", default="exponential"),
            "weibull_shape": NUM(lo=0, lo_open=True, hi=20, default=1.0),
            "immobilisation_p_max": NUM(lo=0, hi=1, default=0.0),
            "immobilisation_exponent": NUM(lo=0, lo_open=True, hi=100, default=4.0),
            "partial_failure_rate": Q(u.FREQ, lo=0, default="0 1/h"),
            "replanning": BOOL(default=True),
            "deadline": Q(u.TIME, lo=0, default="0 s"),
            "immobilisation": CHOICE("power_law", "physics", default="power_law"),
            "physics_cohesion_range": Q(u.PRESSURE, lo=0, default="0 Pa"),
            "physics_friction_angle_range": Q(u.ANGLE, lo=0, default="0 deg"),
            "physics_obstacle_friction_range": NUM(lo=0, default=0.0),
            "physics_samples": INT(lo=1, hi=10000, default=16),
            "physics_seed": INT(lo=0, default=0),
        },
    ),
    "planner": (
        Planner,
        {
            "corridor": Q(u.LENGTH, lo=0, lo_open=True, default="25 m"),
            "max_corridor": Q(u.LENGTH, lo=0, lo_open=True, default="100 m"),
            "on_blocked": CHOICE("widen", "fail", default="widen"),
            "resolution": Q(u.LENGTH, lo=0, lo_open=True, optional=True, unset="default: the footprint width / 10"),
            "min_resolution": Q(u.LENGTH, lo=0, lo_open=True, optional=True,
                                unset="default: a quarter of the initial grid side"),
            "site_radius": Q(u.LENGTH, lo=0, lo_open=True, default="2 m"),
            "site_radius_max": Q(u.LENGTH, lo=0, lo_open=True, default="8 m"),
        },
    ),
}
TOP_KEYS = {"name": str, "source": str}


def parse_team_sizes(text) -> tuple[int, ...]:
    """Parse ``"1-20"``, ``"8,11,12,16"``, ``"1-5,8"`` or a list of ints."""
    if isinstance(text, (list, tuple)):
        items = [str(t) for t in text]
    elif isinstance(text, int) and not isinstance(text, bool):
        items = [str(text)]
    elif isinstance(text, str):
        items = [p.strip() for p in text.split(",") if p.strip()]
    else:
        raise ValueError(f"cannot read team sizes from {text!r}")
    out: list[int] = []

    def whole(part: str, item: str) -> int:
        try:
            return int(part)
        except ValueError:
            raise ValueError(f"{item!r} is not a whole number or a range of them") from None

    for item in items:
        if "-" in item:
            a, b = item.split("-", 1)
            lo, hi = whole(a, item), whole(b, item)
            if hi < lo:
                raise ValueError(f"empty range {item!r}")
            out.extend(range(lo, hi + 1))
        else:
            out.append(whole(item, item))
    if not out or min(out) < 1:
        raise ValueError(f"team sizes must be integers >= 1, got {text!r}")
    return tuple(sorted(set(out)))


def check_range(spec: FieldSpec, v: float) -> bool:
    """True when the SI value ``v`` is finite and inside the field's bounds."""
    if not math.isfinite(v):
        return False
    if spec.lo is not None and (v < spec.lo or (spec.lo_open and v == spec.lo)):
        return False
    if spec.hi is not None and (v > spec.hi or (spec.hi_open and v == spec.hi)):
        return False
    return True


def unit_suffix_key(key: str, names) -> tuple[str, str] | None:
    """``cohesion_psi`` -> ("cohesion", "psi") when ``cohesion`` is a field."""
    for name in names:
        if key.startswith(name + "_"):
            suffix = key[len(name) + 1 :]
            try:
                u.parse_unit(suffix)
            except u.UnitError:
                continue
            return name, suffix
    return None

