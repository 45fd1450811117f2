"""Mission files: the frozen :class:`Mission` and its validating TOML loader.

A mission file (``missions/*.toml``) holds the soil (Table 4.1), the terrain
statistics (Table 4.2), the design constants (Table E.1), the mass budget, the
two delay parameters the thesis never gives (k and t*), the model readings
(``[model]``) and the mission's tasks.  Every dimensional value carries its
unit, either as a string (``cohesion = "0.3 psi"``) or under a unit-suffixed
key (``cohesion_psi = 0.3``).  The loader converts to SI once and reports
*every* problem in one :class:`MissionError` naming file, field, value and what
is allowed.

``load_mission(path, overrides={"terrain.slope_sigma": "20 deg"})`` applies
``--set`` style overrides to the raw file before validation.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from rovsim.errors import RovsimError
from rovsim.io import units as u
from rovsim.io.rock_abundance import size_frequency_from_rock_abundance

__all__ = [
    "Soil",
    "Terrain",
    "Constants",
    "Budget",
    "Delays",
    "ModelOptions",
    "Tasks",
    "Reliability",
    "Mission",
    "FieldChange",
    "MissionError",
    "load_mission",
    "duplicate_keys",
    "mission_from_dict",
    "parse_team_sizes",
    "parse_override",
    "MISSIONS_DIR",
    "FIELD_SPECS",
    "check_range",
]

#: The repository's ``missions/`` folder (present in a source checkout).
MISSIONS_DIR = Path(__file__).resolve().parents[1] / "_missions"  # the top-level missions/, shipped as package data


class MissionError(RovsimError):
    """One or more problems in a mission (or design) file.

    ``problems`` is a list of ``(field, message)`` pairs; ``str()`` lists all.
    """

    def __init__(self, source: str, problems: list[tuple[str, str]]):
        self.source = source
        self.problems = list(problems)
        lines = [f"{source}: {len(self.problems)} problem(s):"]
        lines += [f"  - {f}: {m}" for f, m in self.problems]
        super().__init__("\n".join(lines))


# ----------------------------------------------------------------------------
# Field specifications
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class _Spec:
    kind: str  # "q" (quantity), "num", "int", "bool", "choice", "str", "teams", "qlist"
    dim: Any = None  # units.Dim, or callable(raw_section_values)->Dim
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple = ()
    default: Any = None  # if not None the field is optional
    doc: str = ""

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
            return f"{what}, finite and {rng} in SI units" if parts else f"{what}, finite"
        if self.kind == "int":
            return f"an integer {rng}"
        return f"a finite number {rng}"

    def _dimstr(self):
        return "see docs" if callable(self.dim) else str(self.dim)


def Q(dim, *, lo=None, hi=None, lo_open=False, hi_open=False, default=None, doc=""):
    return _Spec("q", dim, lo, hi, lo_open, hi_open, default=default, doc=doc)


def NUM(lo=None, hi=None, lo_open=False, hi_open=False, default=None, doc=""):
    return _Spec("num", None, lo, hi, lo_open, hi_open, default=default, doc=doc)


def INT(lo=None, hi=None, default=None, doc=""):
    return _Spec("int", None, lo, hi, default=default, doc=doc)


def CHOICE(*choices, default=None, doc=""):
    return _Spec("choice", choices=tuple(choices), default=default, doc=doc)


def BOOL(default=None, doc=""):
    return _Spec("bool", default=default, doc=doc)


def _kc_dim(vals):  # k_c in force / length^(n+1)
    n = vals.get("n", 0.0)
    return u.FORCE * u.LENGTH ** (-(n + 1.0))


def _kphi_dim(vals):  # k_phi in force / length^(n+2)
    n = vals.get("n", 0.0)
    return u.FORCE * u.LENGTH ** (-(n + 2.0))


# ----------------------------------------------------------------------------
# Sections (frozen dataclasses, SI floats)
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Soil:
    """Bekker/Terzaghi soil parameters, SI (Table 4.1 for the Mars case)."""

    cohesion: float  #: c [Pa]
    friction_angle: float  #: phi [rad]
    k_c: float  #: cohesive modulus [N/m^(n+1)]
    k_phi: float  #: frictional modulus [N/m^(n+2)]
    n: float  #: sinkage exponent [-]
    shear_modulus_K: float  #: shear deformation modulus K [m]
    unit_weight: float  #: gamma_s [N/m^3]
    bearing_Nc: float  #: Terzaghi bearing capacity factor N_c [-]
    bearing_Ngamma: float  #: Terzaghi bearing capacity factor N_gamma [-]



@dataclass(frozen=True)
class Terrain:
    """Terrain statistics (Table 4.2): Gaussian slopes, exponential obstacles."""

    slope_mean: float  #: mean slope [rad] (the model assumes 0)
    slope_sigma: float  #: slope standard deviation [rad]
    bump_s: float  #: bump size-distribution parameter s [1/m]
    bump_L: float  #: bump areal density L [1/m^2]
    ditch_s: float  #: ditch size-distribution parameter s [1/m]
    ditch_L: float  #: ditch areal density L [1/m^2]


@dataclass(frozen=True)
class Constants:
    """Design constants and relationships (Table E.1), SI."""

    gravity: float  #: [m/s^2]
    payload_mass: float  #: [kg]
    electronics_mass: float  #: [kg]
    thermal_mass: float  #: [kg]
    wheel_slip: float  #: nominal wheel slip s [-]
    grouser_height_ratio: float  #: grouser height / d_w [-]
    rolling_friction: float  #: f [-]
    obstacle_friction: float  #: mu [-]
    yield_strength: float  #: sigma_yield [Pa]
    chassis_density: float  #: rho [kg/m^3]
    velocity_factor: float  #: v = velocity_factor*(2h+L) [1/s]
    electrical_power: float  #: electronics power [W]
    battery_specific_energy: float  #: c_batt [J/kg]
    battery_backup_time: float  #: T_backup [s]
    solar_irradiance: float  #: I [W/m^2]
    solar_efficiency: float  #: eta [-]
    solar_oversizing: float  #: oversizing factor [-]
    solar_density: float  #: rho_solar [kg/m^2]
    power_management_coefficient: float  #: k_P [kg/W]
    motor_a: float  #: motor fit coefficient a [kg]
    motor_b: float  #: motor fit exponent b [-]
    motor_power_ref: float  #: power unit of the motor fit [W]
    min_wheel_separation: float  #: s_w [m]
    body_height: float  #: robot body height [m]
    min_wheel_width_ratio: float  #: r_w [-]
    chassis_thickness_ratio: float  #: r_t [-]
    max_sinkage_ratio: float  #: r_s [-]


@dataclass(frozen=True)
class Budget:
    mass_budget: float  #: team mass budget [kg]
    team_sizes: tuple[int, ...]  #: team sizes to study


@dataclass(frozen=True)
class Delays:
    """The two delay parameters the thesis never gives (see docs/thesis-notes.md)."""

    k_slope: float  #: dimensionless slope-delay constant k of Eq. (3.5)
    t_star_bump: float  #: delay t* for the largest traversable bump, Eq. (3.2) [s]
    t_star_ditch: float  #: delay t* for the largest traversable ditch, Eq. (3.2) [s]


@dataclass(frozen=True)
class ModelOptions:
    """Named readings of ambiguous places in the thesis (docs/thesis-notes.md)."""

    cog_height: str = "axle"  #: "axle" or "clearance" (erratum 17)
    bulldozing: bool = False  #: include R_b of Eq. (A.9) in drawbar pull
    grouser_surcharge: str = "contact_pressure"  #: "contact_pressure" or "none" (erratum 8)
    solar_oversizing: str = "one_plus"  #: "one_plus": area x (1+s); "literal": x s (Eq. 2.19)
    ditch_moment_c32: str = "cos"  #: "cos" (erratum 20) or "sin" (as printed)
    bump_stability: str = "both"  #: "both": tip-over over either axle; "front": B.9 as printed
    soil_thrust: str = "printed"  #: Eq. (A.1) "printed" (rear-of-patch shear, optimistic) or "janosi_hanamoto" (patch average)
    downhill_stress: str = "downhill_axle"  #: C.10 on the downhill axle (statics) or "mirrored_uphill" (uphill axle)
    slope_wheel_loads: str = "axle"  #: wheel loads of the slope resistance and sinkage limit: "axle" (B.4/B.5) or "equal" (W cos θ̄/4)
    wheel_soil: str = "bekker"  #: wheel-soil layer: "bekker" (App. A closed forms) or "wong_reece" (stress integration)
    wong_reece_c1: float = 0.43  #: θ_m = (c1 + c2 s) θ1, Wong & Reece (1967) [-]
    wong_reece_c2: float = 0.32  #: [-]


@dataclass(frozen=True)
class Tasks:
    """The radial-path sampling mission of Ch. 4 (Fig. 4.1)."""

    layout: str  #: "radial_paths"
    start_x: float  #: [m]
    start_y: float  #: [m]
    n_paths: int
    first_heading: float  #: heading of path 0 [rad], counter-clockwise from +x
    sites_per_path: int
    site_spacing: float  #: [m]
    first_site_distance: float  #: [m]
    samples_per_site: int
    sample_time: float  #: time per sample [s]

    @property
    def path_angle(self) -> float:
        """Angle between neighbouring paths [rad]."""
        return 2.0 * math.pi / self.n_paths

    def site_positions(self):
        """Array (n_paths, sites_per_path, 2) of site coordinates [m]."""
        import numpy as np

        k = np.arange(self.n_paths)
        head = self.first_heading + k * self.path_angle
        dist = self.first_site_distance + self.site_spacing * np.arange(self.sites_per_path)
        x = self.start_x + np.cos(head)[:, None] * dist[None, :]
        y = self.start_y + np.sin(head)[:, None] * dist[None, :]
        return np.stack([x, y], axis=-1)

    @property
    def total_sampling_time(self) -> float:
        """Sum of all sampling times [s]."""
        return self.n_paths * self.sites_per_path * self.samples_per_site * self.sample_time


@dataclass(frozen=True)
class FieldChange:
    """One mission value changed after its file was read, SI.

    Attributes
    ----------
    field : str
        ``"section.field"``, or ``"plans"`` (then old and new are the plans'
        team sizes).
    old, new : object
        The value before and after (SI; ``old`` is None when the file alone
        did not validate).
    origin : str
        Where the change came from: ``"--set"`` (command line or
        ``load_mission(overrides=...)``), ``"api"`` (:meth:`Mission.replace`),
        or the label a caller passed to :meth:`Mission.replace`.
    """

    field: str
    old: Any
    new: Any
    origin: str

    def to_dict(self) -> dict:
        return {"field": self.field, "old": _jsonable(self.old), "new": _jsonable(self.new), "origin": self.origin}

    def __str__(self) -> str:
        return f"{self.field}: {self.old!r} -> {self.new!r} ({self.origin})"


def _jsonable(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    return list(v) if isinstance(v, tuple) else v


def _same(a, b) -> bool:
    """Equal values, arrays included (elementwise, same shape)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.shape(a) == np.shape(b) and np.array_equal(a, b))
    return a == b


#: Top-level Mission fields that :meth:`Mission.replace` sets without recording a change (where it came from, not what it is).
_META_FIELDS = ("name", "source", "path")


@dataclass(frozen=True)
class Reliability:
    """Robot failures and immobilisation (``[reliability]``; all rates 0 = the thesis's robots never fail, §1.3).

    The model is described in docs/failures.md and sampled by
    :mod:`rovsim.sim.mission.failure_model`.
    """

    failure_rate_time: float = 0.0  #: component failures per operating hour, λ_h [1/s]
    failure_rate_distance: float = 0.0  #: component failures per distance driven, λ_d [1/m]
    lifetime: str = "exponential"  #: "exponential" or "weibull": cumulative hazard H = (λ x)^k
    weibull_shape: float = 1.0  #: Weibull shape k [-] (k = 1 is the exponential)
    immobilisation_p_max: float = 0.0  #: probability that a crossing of size y* immobilises the robot [-]
    immobilisation_exponent: float = 4.0  #: n of p(y) = p_max (y / y*)^n [-]
    partial_failure_rate: float = 0.0  #: partial failures (speed halved for good) per operating hour [1/s]
    replanning: bool = True  #: re-plan the lost robot's tasks across the survivors (False: they are lost)
    deadline: float = 0.0  #: mission deadline for the by-deadline outputs [s]; 0 = none
    #: p(y) per crossing: "power_law" p_max (y/y*)^n, or "physics": P(the pymunk crossing fails) with the soil
    #: and friction drawn within the bounds below (rovsim.physics.immobilisation)
    immobilisation: str = "power_law"
    physics_cohesion_range: float = 0.0  #: soil cohesion varies in c ± this [Pa]
    physics_friction_angle_range: float = 0.0  #: soil friction angle varies in φ ± this [rad]
    physics_obstacle_friction_range: float = 0.0  #: wheel-obstacle friction varies in μ ± this [-]
    physics_samples: int = 16  #: soil/friction conditions drawn per design and obstacle type [-]
    physics_seed: int = 0  #: seed of those draws (the same conditions for every design)

    @property
    def active(self) -> bool:
        """True when any failure mechanism has a non-zero rate or probability (the physics p(y) always is one)."""
        return (self.failure_rate_time > 0.0 or self.failure_rate_distance > 0.0 or self.immobilisation_p_max > 0.0
                or self.partial_failure_rate > 0.0 or self.immobilisation == "physics")


@dataclass(frozen=True)
class Mission:
    """A validated mission, all values SI.  Build it with :func:`load_mission`."""

    name: str
    source: str
    soil: Soil
    terrain: Terrain
    constants: Constants
    budget: Budget
    delays: Delays
    model: ModelOptions
    tasks: Tasks
    path: str = ""  #: file it was read from
    overrides: tuple = ()  #: the --set overrides applied, as (key, value) pairs, as written
    plans: tuple = ()  #: explicit team plans from ``[[plans]]`` (:class:`ExplicitPlan`; docs/planning.md)
    reliability: Reliability = field(default_factory=Reliability)  #: ``[reliability]`` (default: robots never fail)
    #: every value changed after the file was read (:class:`FieldChange`: field, old -> new, origin), oldest first;
    #: provenance only, so it takes no part in equality
    changes: tuple = field(default=(), compare=False)

    def replace(self, *, origin: str = "api", **changes) -> "Mission":
        """Return a validated copy with values replaced, the changes recorded.

        ``m.replace(**{"terrain.slope_sigma": 0.3})`` takes SI numbers (a
        quantity may also be given as a string with a unit, ``"20 deg"``).
        Keys: ``"section.field"``, a whole section (``delays=Delays(...)``),
        ``plans`` (a tuple of :class:`ExplicitPlan`), or ``name``, ``source``,
        ``path``.  The copy goes through the loader's checks
        (:func:`mission_from_dict`, ranges, choices, cross-field checks and
        the plans against the tasks); every problem is reported at once in one
        :class:`MissionError`.  Each value that differs is appended to
        :attr:`changes` as a :class:`FieldChange` with ``origin`` (default
        ``"api"``); ``name``, ``source`` and ``path`` are not recorded.
        """
        import dataclasses

        where = f"{self.path or self.name} (Mission.replace)"
        if not isinstance(origin, str) or not origin:
            raise MissionError(where, [("origin", f"{origin!r} must be a non-empty string naming where the change comes from")])
        problems: list[tuple[str, str]] = []
        raw = self._raw_si()
        requested: list[str] = []
        meta = {}
        for key, val in changes.items():
            if "." in key:
                sec, name = key.split(".", 1)
                if sec not in FIELD_SPECS:
                    problems.append((key, f"unknown section {sec!r} (allowed: {', '.join(FIELD_SPECS)})"))
                elif name not in FIELD_SPECS[sec][1]:
                    problems.append((key, f"unknown field {name!r} (allowed: {', '.join(FIELD_SPECS[sec][1])})"))
                else:
                    raw[sec][name] = val
                    requested.append(key)
            elif key in FIELD_SPECS:
                cls = FIELD_SPECS[key][0]
                if not isinstance(val, cls):
                    problems.append((key, f"{val!r} must be a {cls.__name__} (or set its fields as {key}.FIELD)"))
                    continue
                for f in fields(cls):
                    raw[key][f.name] = getattr(val, f.name)
                    requested.append(f"{key}.{f.name}")
            elif key == "plans":
                if not isinstance(val, (tuple, list)) or not all(isinstance(p, ExplicitPlan) for p in val):
                    problems.append(("plans", f"{val!r} must be a tuple of ExplicitPlan"))
                    continue
                raw["plans"] = [_plan_to_raw(p) for p in val]
                requested.append("plans")
            elif key in _META_FIELDS:
                if not isinstance(val, str):
                    problems.append((key, f"{val!r} must be a string"))
                    continue
                meta[key] = val
            else:
                problems.append((key, f"unknown field (allowed: {', '.join(_META_FIELDS)}, plans, a section "
                                      f"({', '.join(FIELD_SPECS)}) or SECTION.FIELD)"))
        for key in ("name", "source"):
            if key in meta:
                raw[key] = meta[key]
        try:
            new = mission_from_dict(raw, source=where, si=True)
        except MissionError as exc:
            problems.extend(exc.problems)
        if problems:
            raise MissionError(where, problems)
        recorded = []
        for key in dict.fromkeys(requested):
            if key == "plans":
                old_v, new_v = tuple(p.team for p in self.plans), tuple(p.team for p in new.plans)
                if self.plans == new.plans:
                    continue
            else:
                sec, name = key.split(".", 1)
                old_v, new_v = getattr(getattr(self, sec), name), getattr(getattr(new, sec), name)
                if _same(old_v, new_v):
                    continue
            recorded.append(FieldChange(key, old_v, new_v, origin))
        return dataclasses.replace(new, path=meta.get("path", self.path), overrides=self.overrides, changes=self.changes + tuple(recorded))

    def _raw_si(self) -> dict:
        """The mission as a raw dict of SI values, as :func:`mission_from_dict` reads with ``si=True``."""
        raw: dict[str, Any] = {"name": self.name, "source": self.source}
        for sec in FIELD_SPECS:
            section = getattr(self, sec)
            raw[sec] = {f.name: getattr(section, f.name) for f in fields(section)}
        if self.plans:
            raw["plans"] = [_plan_to_raw(p) for p in self.plans]
        return raw

    def to_dict(self) -> dict:
        """Every value, SI, as plain JSON-able data (units in the README schema)."""
        d = asdict(self)
        if self.reliability == Reliability():
            # written only when set: a mission without failures keeps its content hash (result stores stay resumable)
            d.pop("reliability")
        else:  # the physics-immobilisation fields only when they are set: earlier failure runs keep their hash too
            base = Reliability()
            for name in ("immobilisation", "physics_cohesion_range", "physics_friction_angle_range",
                         "physics_obstacle_friction_range", "physics_samples", "physics_seed"):
                if getattr(self.reliability, name) == getattr(base, name):
                    d["reliability"].pop(name)
        d["budget"]["team_sizes"] = list(self.budget.team_sizes)
        d["overrides"] = [list(p) for p in self.overrides]
        d["changes"] = [c.to_dict() for c in self.changes]
        return d


FIELD_SPECS: dict[str, tuple[type, dict[str, _Spec]]] = {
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
            "team_sizes": _Spec("teams"),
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
}
_TOP_KEYS = {"name": str, "source": str}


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
    for item in items:
        if "-" in item:
            a, b = item.split("-", 1)
            lo, hi = int(a), int(b)
            if hi < lo:
                raise ValueError(f"empty range {item!r}")
            out.extend(range(lo, hi + 1))
        else:
            out.append(int(item))
    if not out or min(out) < 1:
        raise ValueError(f"team sizes must be integers >= 1, got {text!r}")
    return tuple(sorted(set(out)))


def check_range(spec: _Spec, v: float) -> bool:
    if not math.isfinite(v):
        return False
    if spec.lo is not None and (v < spec.lo or (spec.lo_open and v == spec.lo)):
        return False
    if spec.hi is not None and (v > spec.hi or (spec.hi_open and v == spec.hi)):
        return False
    return True


def _unit_suffix_key(key: str, names) -> tuple[str, str] | None:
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


def _plain(value):
    """A numpy scalar (or 0-d array) as the Python number it holds (``Mission.replace`` takes numpy values too)."""
    if isinstance(value, np.generic) or (isinstance(value, np.ndarray) and value.ndim == 0):
        return value.item()
    return value


def _si_array(spec: _Spec, fname: str, value, problems: list):
    """An array of SI values for a real-valued field (the optimizer's vectorised scenarios), checked elementwise; None if bad."""
    if value.dtype.kind not in "iuf" or value.size == 0:
        problems.append((fname, f"an array of dtype {value.dtype} is not allowed; must be real numbers, each {spec.allowed()}"))
        return None
    v = value.astype(float)
    ok = np.isfinite(v)  # check_range, elementwise
    if spec.lo is not None:
        ok &= (v > spec.lo) if spec.lo_open else (v >= spec.lo)
    if spec.hi is not None:
        ok &= (v < spec.hi) if spec.hi_open else (v <= spec.hi)
    if not ok.all():
        bad = v[~ok]
        problems.append((fname, f"{int(bad.size)} of {v.size} array values out of range (first {float(bad.flat[0])!r} SI); "
                                f"each must be {spec.allowed()}"))
        return None
    return v


def _read_section(sec: str, raw: Any, problems: list, si: bool = False) -> dict | None:
    cls, specs = FIELD_SPECS[sec]
    if raw is None:
        raw = {}
        if any(s.default is None for s in specs.values()):
            problems.append((sec, "missing section [" + sec + "]"))
            return None
    if not isinstance(raw, dict):
        problems.append((sec, f"expected a table [{sec}], got {raw!r}"))
        return None
    # Resolve unit-suffixed keys.
    vals: dict[str, Any] = {}
    for key, value in raw.items():
        if key in specs:
            if key in vals:
                problems.append((f"{sec}.{key}", "given twice (plain and unit-suffixed key)"))
            vals[key] = value
            continue
        hit = _unit_suffix_key(key, specs)
        if hit and specs[hit[0]].kind == "q" and isinstance(value, (int, float)) and not isinstance(value, bool):
            name, suffix = hit
            if name in vals:
                problems.append((f"{sec}.{key}", f"given twice (also as {sec}.{name})"))
            vals[name] = f"{value!r} {suffix}"
            continue
        problems.append((f"{sec}.{key}", f"unknown key {key!r} (allowed: {', '.join(specs)})"))
    # Dimensionless first (k_c's unit depends on n).
    out: dict[str, Any] = {}
    order = sorted(specs, key=lambda k: specs[k].kind == "q")
    for name in order:
        spec = specs[name]
        fname = f"{sec}.{name}"
        if name not in vals:
            if spec.default is None:
                problems.append((fname, f"missing; must be {spec.allowed()}"))
                continue
            value = spec.default
        else:
            value = _plain(vals[name]) if si else vals[name]
        if spec.kind == "q":
            if callable(spec.dim) and "n" not in out:
                continue  # unit depends on n, which is itself invalid (reported)
            dim = spec.dim(out) if callable(spec.dim) else spec.dim
            if si and isinstance(value, np.ndarray):
                arr = _si_array(spec, fname, value, problems)
                if arr is not None:
                    out[name] = arr
                continue
            if si and isinstance(value, (int, float)) and not isinstance(value, bool):
                if not check_range(spec, float(value)):
                    problems.append((fname, f"{value!r} (SI) is out of range; must be {spec.allowed()}"))
                    continue
                out[name] = float(value)
                continue
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                problems.append(
                    (fname, f"{value!r} has no unit; write {u.describe(dim)} as a string with its unit, "
                            f"e.g. \"{value} {u.example_unit(dim)}\"")
                )
                continue
            try:
                v = u.to_si(value, dim)
            except u.UnitError as exc:
                problems.append((fname, f"{value!r}: {exc}"))
                continue
            if not check_range(spec, v):
                problems.append((fname, f"{value!r} (= {v:g} SI) is out of range; must be {spec.allowed(dim)}"))
                continue
            out[name] = v
        elif spec.kind == "num" and si and isinstance(value, np.ndarray):
            arr = _si_array(spec, fname, value, problems)
            if arr is not None:
                out[name] = arr
        elif spec.kind in ("num", "int"):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                problems.append((fname, f"{value!r} is not a number; must be {spec.allowed()}"))
                continue
            if spec.kind == "int" and (not isinstance(value, int)):
                problems.append((fname, f"{value!r} is not an integer; must be {spec.allowed()}"))
                continue
            if not check_range(spec, float(value)):
                problems.append((fname, f"{value!r} is out of range; must be {spec.allowed()}"))
                continue
            out[name] = int(value) if spec.kind == "int" else float(value)
        elif spec.kind == "bool":
            if not isinstance(value, bool):
                problems.append((fname, f"{value!r} is not a boolean; must be {spec.allowed()}"))
                continue
            out[name] = value
        elif spec.kind == "choice":
            if value not in spec.choices:
                problems.append((fname, f"{value!r} is not allowed; must be {spec.allowed()}"))
                continue
            out[name] = value
        elif spec.kind == "teams":
            try:
                out[name] = parse_team_sizes(value)
            except (ValueError, TypeError) as exc:
                problems.append((fname, f"{value!r}: {exc}; must be {spec.allowed()}"))
    if len(out) != len(specs):
        return None
    return out


def mission_from_dict(raw: dict, source: str = "<mission>", overrides=(), si: bool = False, problems=()) -> Mission:
    """Validate a raw (TOML-decoded) mission dict and build a :class:`Mission`.

    With ``si=True`` a quantity may be a plain number, read as SI (what
    :meth:`Mission.replace` passes); otherwise it must carry its unit.
    ``problems`` are ``(field, message)`` pairs found before (bad ``--set`` keys); they are reported
    together with every problem of the file in one :class:`MissionError`.
    """
    problems: list[tuple[str, str]] = list(problems)
    if not isinstance(raw, dict):
        raise MissionError(source, [("<file>", "top level must be a table")])
    for key in raw:
        if key not in FIELD_SPECS and key not in _TOP_KEYS and key not in _EXTRA_KEYS:
            problems.append((key, f"unknown key or section {key!r} (allowed: {', '.join([*_TOP_KEYS, *FIELD_SPECS, *_EXTRA_KEYS])})"))
    tops = {}
    for key in _TOP_KEYS:
        val = raw.get(key, "")
        if not isinstance(val, str):
            problems.append((key, f"{val!r} must be a string"))
            val = ""
        tops[key] = val
    terrain_raw = _rock_abundance(raw.get("terrain"), problems)
    sections = {}
    for sec in FIELD_SPECS:
        sections[sec] = _read_section(sec, terrain_raw if sec == "terrain" else raw.get(sec), problems, si=si)
    # Cross-field checks.
    c = sections.get("constants")
    if c and c["max_sinkage_ratio"] >= 1:
        problems.append(("constants.max_sinkage_ratio", "must be < 1"))
    _physics_bounds(sections.get("reliability"), sections.get("soil"), c, problems)
    plans = _read_plans(raw.get("plans"), sections.get("tasks"), problems)
    if problems:
        raise MissionError(source, problems)
    built = {sec: FIELD_SPECS[sec][0](**vals) for sec, vals in sections.items()}
    return Mission(
        name=tops["name"] or Path(source).stem,
        source=tops["source"],
        path=source,
        overrides=tuple(overrides),
        plans=plans,
        **built,
    )


def _physics_bounds(rel, soil, constants, problems: list) -> None:
    """The bounds of the physics-derived immobilisation must stay physical: c - Δc >= 0, 0 < φ ± Δφ < 90°,
    0 < μ - Δμ and μ + Δμ <= 5 (the pymunk model's friction range)."""
    if not rel or rel.get("immobilisation") != "physics" or not soil or not constants:
        return
    c, dc = soil["cohesion"], rel["physics_cohesion_range"]
    if c - dc < 0.0:
        problems.append(("reliability.physics_cohesion_range", f"{dc!r} Pa is larger than soil.cohesion = {c!r} Pa; "
                         "the cohesion c ± range must stay >= 0"))
    phi, dphi = soil["friction_angle"], rel["physics_friction_angle_range"]
    if not 0.0 < phi - dphi or not phi + dphi < 0.5 * math.pi:
        problems.append(("reliability.physics_friction_angle_range",
                         f"{math.degrees(dphi):g} deg around soil.friction_angle = {math.degrees(phi):g} deg leaves "
                         "(0, 90) deg; the friction angle φ ± range must stay inside it"))
    mu, dmu = constants["obstacle_friction"], rel["physics_obstacle_friction_range"]
    if not 0.0 < mu - dmu or not mu + dmu <= 5.0:
        problems.append(("reliability.physics_obstacle_friction_range",
                         f"{dmu!r} around constants.obstacle_friction = {mu!r} leaves (0, 5]; μ ± range must stay inside it"))


def _rock_abundance(raw_terrain, problems: list):
    """Turn ``[terrain] rock_abundance = k`` into the bump parameters of Eq. (2.2).

    The Golombek-Rapp model gives the bumps (rocks) only: s = q(k) and
    L = 2 k q(k)²/π (rovsim.io.rock_abundance.size_frequency_from_rock_abundance,
    derivation in docs/thesis-notes.md).  It may not be combined with an
    explicit ``bump_L`` or ``bump_s``; the ditches keep their own parameters.
    Returns the terrain table to validate, with bump_L and bump_s in place of k.
    """
    if not isinstance(raw_terrain, dict) or "rock_abundance" not in raw_terrain:
        return raw_terrain
    out = dict(raw_terrain)
    k = out.pop("rock_abundance")
    placeholders = {"bump_L": "1 1/m^2", "bump_s": "1 1/m"}  # keep the reader from also reporting them missing
    explicit = [key for key in out if key in placeholders or _unit_suffix_key(key, tuple(placeholders))]
    if explicit:
        problems.append(("terrain.rock_abundance", f"given together with {', '.join('terrain.' + e for e in explicit)}; "
                         "the rock abundance sets bump_L and bump_s (Golombek-Rapp), so give either it or both of them"))
        return {**placeholders, **{key: v for key, v in out.items() if key not in explicit}}
    if isinstance(k, bool) or not isinstance(k, (int, float)) or not math.isfinite(k) or not 0.0 < k < 1.0:
        problems.append(("terrain.rock_abundance", f"{k!r} must be a number with 0 < k < 1 (the fractional area covered by rocks, e.g. 0.07)"))
        return {**out, **placeholders}
    L, s = size_frequency_from_rock_abundance(float(k))
    out["bump_L"] = f"{float(L)!r} 1/m^2"
    out["bump_s"] = f"{float(s)!r} 1/m"
    return out


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``KEY=VALUE`` from ``--set``.  VALUE is read as a TOML value when it
    parses as one (``0.8``, ``true``, ``"20 deg"``), otherwise as a string."""
    if "=" not in text:
        raise MissionError("--set", [(text, "expected KEY=VALUE, e.g. terrain.slope_sigma=\"20 deg\"")])
    key, _, value = text.partition("=")
    key, value = key.strip(), value.strip()
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    return key, parsed


def _apply_overrides(raw: dict, overrides, source: str) -> tuple:
    import copy

    raw = copy.deepcopy(raw)
    problems = []
    for key, value in overrides:
        parts = key.split(".")
        if len(parts) == 1 and key in _TOP_KEYS:
            raw[key] = value
            continue
        if len(parts) != 2 or parts[0] not in FIELD_SPECS:
            problems.append((f"--set {key}", f"must be SECTION.FIELD with SECTION one of {', '.join(FIELD_SPECS)}"))
            continue
        sec, name = parts
        specs = FIELD_SPECS[sec][1]
        target = raw.setdefault(sec, {})
        if (sec, name) == ("terrain", "rock_abundance"):
            # Describing the rocks by their abundance replaces the file's bump_L and bump_s.
            for k in list(target):
                if k in ("bump_L", "bump_s") or _unit_suffix_key(k, ("bump_L", "bump_s")):
                    del target[k]
            target[name] = value
            continue
        if sec == "terrain" and (name in ("bump_L", "bump_s") or _unit_suffix_key(name, ("bump_L", "bump_s"))):
            target.pop("rock_abundance", None)  # an explicit bump parameter replaces a file's rock abundance
        hit = None if name in specs else _unit_suffix_key(name, specs)
        if name not in specs and not hit:
            problems.append((f"--set {key}", f"unknown field (allowed: {', '.join(specs)})"))
            continue
        base = hit[0] if hit else name
        # Remove any other spelling of the same field.
        for k in list(target):
            if k == base or (_unit_suffix_key(k, [base]) is not None):
                del target[k]
        target[name] = value
    return raw, problems


def load_mission(path: str | Path, overrides=()) -> Mission:
    """Read, override and validate a mission file.

    Parameters
    ----------
    path : str or Path
        A TOML file, or the name of a file in the repository's ``missions/``
        (``"mars_viking1"``).
    overrides : iterable of (key, value) or "KEY=VALUE" strings
        Applied to the raw file before validation, e.g. ``("terrain.slope_sigma", "20 deg")``.
        Each value they change is recorded in ``Mission.changes`` (origin ``"--set"``).
    """
    p = Path(path)
    if not p.exists() and not p.suffix and (MISSIONS_DIR / f"{p}.toml").exists():
        p = MISSIONS_DIR / f"{p}.toml"
    source = str(path)
    if not p.exists():
        raise MissionError(source, [("<file>", "no such mission file")])
    if p.is_dir():
        raise MissionError(source, [("<file>", "is a directory; expected a mission TOML file (e.g. missions/mars_viking1.toml)")])
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise MissionError(source, [("<file>", f"is not UTF-8 text ({exc.reason} at byte {exc.start}); expected a mission TOML file")]) from None
    except OSError as exc:
        raise MissionError(source, [("<file>", f"cannot be read: {exc.strerror or exc}")]) from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        dup = duplicate_keys(text)
        if dup:
            raise MissionError(source, [(k, f"given twice, at lines {a} and {b}; keep one") for k, a, b in dup]) from None
        raise MissionError(source, [("<file>", f"not valid TOML: {exc}")]) from None
    ovr = [parse_override(o) if isinstance(o, str) else tuple(o) for o in overrides]
    over_raw, set_problems = _apply_overrides(raw, ovr, source)
    m = mission_from_dict(over_raw, source=source, overrides=ovr, problems=set_problems)
    if not ovr:
        return m
    try:
        base = mission_from_dict(raw, source=source)
    except MissionError:  # the file alone does not validate; the overrides fix it
        base = None
    recorded = []
    for key, _ in ovr:
        parts = key.split(".")
        if len(parts) != 2:
            continue  # a top-level string (name, source): not a value
        sec, name = parts
        # terrain.rock_abundance is not a field: it changes bump_L and bump_s, which are recorded.
        names = ("bump_L", "bump_s") if (sec, name) == ("terrain", "rock_abundance") else (name,)
        for name in names:
            if name not in FIELD_SPECS[sec][1]:
                name = _unit_suffix_key(name, FIELD_SPECS[sec][1])[0]
            new_v = getattr(getattr(m, sec), name)
            old_v = None if base is None else getattr(getattr(base, sec), name)
            if base is None or old_v != new_v:
                recorded.append(FieldChange(f"{sec}.{name}", old_v, new_v, "--set"))
    import dataclasses

    return dataclasses.replace(m, changes=tuple(recorded))


def duplicate_keys(text: str) -> list[tuple[str, int, int]]:
    """Keys (and tables) a TOML text defines twice, as ``(dotted key, first line, second line)``.

    A light line scanner for the error message only (tomllib names neither
    key nor table): headers ``[a.b]`` and ``[[a]]`` and ``key = value`` lines,
    multi-line strings skipped.  Empty when it finds none.
    """
    import re

    header = re.compile(r"^\s*(\[\[?)\s*([^\[\]]+?)\s*\]\]?\s*(#.*)?$")
    keyline = re.compile(r"^\s*((?:[A-Za-z0-9_-]+|\"[^\"]*\"|'[^']*')(?:\s*\.\s*(?:[A-Za-z0-9_-]+|\"[^\"]*\"|'[^']*'))*)\s*=")

    def norm(k):  # a key as a tuple of its parts (a quoted "a.b" is one part)
        return tuple(part.strip().strip("\"'") for part in re.split(r"\.(?=(?:[^\"']|\"[^\"]*\"|'[^']*')*$)", k))

    seen_tables: dict[tuple, int] = {}
    keys: dict[tuple, int] = {}
    table: tuple = ()
    out = []
    in_string = None
    for lineno, line in enumerate(text.splitlines(), start=1):
        if in_string:
            if in_string in line:
                in_string = None
            continue
        m = header.match(line)
        if m:
            table = norm(m[2])
            if m[1] == "[":
                if table in seen_tables:
                    out.append((f"[{'.'.join(table)}]", seen_tables[table], lineno))
                seen_tables.setdefault(table, lineno)
            else:  # [[array]]: a fresh table each time
                keys = {k: v for k, v in keys.items() if k[: len(table)] != table}
            continue
        m = keyline.match(line)
        if m:
            full = table + norm(m[1])
            if full in keys:
                out.append((".".join(full), keys[full], lineno))
            else:
                keys[full] = lineno
            rest = line[m.end():]
            for q in ('"""', "'''"):
                if rest.count(q) == 1:
                    in_string = q
    return out


# ----------------------------------------------------------------------------
# Explicit team plans ([[plans]], optional).  Semantics: rovsim.planning.plan, docs/planning.md.
# ----------------------------------------------------------------------------
#: Optional top-level keys besides the sections and the strings in _TOP_KEYS.
_EXTRA_KEYS = ("plans",)


@dataclass(frozen=True)
class ExplicitPlan:
    """A team plan written in the mission file (``[[plans]]``), 0-based indices.

    ``robots[i]`` is robot i's ordered stops as ``(path, site, samples)``
    tuples.  The file writes a stop as ``"path:site[:samples]"`` or a run of
    sites as ``"path:first-last[:samples]"`` (descending runs go inward);
    samples default to every sample the site requires.
    """

    team: int  #: team size r the plan is for
    robots: tuple  #: per robot, a tuple of (path, site, samples)
    name: str = ""


def _plan_to_raw(plan: ExplicitPlan) -> dict:
    """An :class:`ExplicitPlan` written back as the file's ``[[plans]]`` table."""
    return {"team": plan.team, "name": plan.name, "robots": [[f"{p}:{s}:{q}" for p, s, q in stops] for stops in plan.robots]}


def _read_plans(raw, tasks: dict | None, problems: list) -> tuple:
    """Validate ``[[plans]]`` against the (already read) tasks; every sample exactly once."""
    import re

    if raw is None:
        return ()
    if not isinstance(raw, list) or not all(isinstance(p, dict) for p in raw):
        problems.append(("plans", "must be an array of tables, written [[plans]] with team = R and robots = [[...], ...]"))
        return ()
    stop_re = re.compile(r"^\s*(\d+)\s*:\s*(\d+)(?:\s*-\s*(\d+))?(?:\s*:\s*(\d+))?\s*$")
    out, seen = [], {}
    for k, plan in enumerate(raw):
        where = f"plans[{k}]"
        bad = len(problems)
        for key in plan:
            if key not in ("team", "name", "robots"):
                problems.append((f"{where}.{key}", f"unknown key {key!r} (allowed: team, name, robots)"))
        team, name, robots = plan.get("team"), plan.get("name", ""), plan.get("robots")
        if isinstance(team, bool) or not isinstance(team, int) or team < 1:
            problems.append((f"{where}.team", f"{team!r}: must be an integer >= 1"))
        elif team in seen:
            problems.append((f"{where}.team", f"{team} already has a plan (plans[{seen[team]}])"))
        else:
            seen[team] = k
        if not isinstance(name, str):
            problems.append((f"{where}.name", f"{name!r} must be a string"))
        if not isinstance(robots, list) or not all(isinstance(r, list) for r in robots):
            problems.append((f"{where}.robots", 'must be a list with one list of stops per robot, e.g. [["0:0-29"], ["1:0-29"]]'))
            continue
        if isinstance(team, int) and len(robots) != team:
            problems.append((f"{where}.robots", f"has {len(robots)} robot(s) but team = {team!r}"))
        if tasks is None:
            continue  # the [tasks] section is itself invalid (reported)
        n_p, n_s, n_q = tasks["n_paths"], tasks["sites_per_path"], tasks["samples_per_site"]
        taken: dict[tuple[int, int], int] = {}
        parsed = []
        for i, stops in enumerate(robots):
            mine = []
            for j, text in enumerate(stops):
                fld = f"{where}.robots[{i}][{j}]"
                m = stop_re.match(text) if isinstance(text, str) else None
                if not m:
                    problems.append((fld, f"{text!r}: expected \"path:site[:samples]\" or \"path:first-last[:samples]\" (0-based integers)"))
                    continue
                path, a = int(m[1]), int(m[2])
                b = int(m[3]) if m[3] is not None else a
                q = int(m[4]) if m[4] is not None else n_q
                if not (path < n_p and a < n_s and b < n_s and 1 <= q <= n_q):
                    problems.append((fld, f"{text!r}: path must be 0..{n_p - 1}, site 0..{n_s - 1}, samples 1..{n_q}"))
                    continue
                for site in range(a, b + 1) if b >= a else range(a, b - 1, -1):
                    mine.append((path, site, q))
                    taken[(path, site)] = taken.get((path, site), 0) + q
            parsed.append(tuple(mine))
        if len(problems) > bad:
            continue
        wrong = [(p, s, taken.get((p, s), 0)) for p in range(n_p) for s in range(n_s) if taken.get((p, s), 0) != n_q]
        if wrong:
            listed = ", ".join(f"{p}:{s} has {t}" for p, s, t in wrong[:6]) + (" ..." if len(wrong) > 6 else "")
            problems.append((f"{where}.robots", f"every site needs exactly {n_q} sample(s) in total; {len(wrong)} site(s) do not: {listed}"))
            continue
        out.append(ExplicitPlan(team=team, robots=tuple(parsed), name=name))
    return tuple(out)
