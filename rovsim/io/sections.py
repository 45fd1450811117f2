"""The frozen sections of a :class:`~rovsim.io.mission.Mission`, all values SI.

One dataclass per TOML table (``[soil]``, ``[terrain]``, ``[constants]``,
``[budget]``, ``[delays]``, ``[model]``, ``[tasks]``, ``[reliability]``,
``[planner]``), and
:class:`FieldChange`, the record of one value changed after the file was read.
The fields each table accepts, with units and ranges, are in
:mod:`rovsim.io.fields`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Soil", "Terrain", "Constants", "Budget", "Delays", "ModelOptions", "Tasks", "Reliability", "Planner", "FieldChange",
           "same_value"]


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
    max_covering: float | None = None  #: optimizer constraint covering(design) <= this [-] (docs/connectivity.md); None: off
    eslv: str = "thesis"  #: ESLV of evaluate / the optimizer: "thesis" (Eq. 3.15) or "map_calibrated" (rovsim.model.eslv_calibrated)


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


def same_value(a, b) -> bool:
    """Equal values, arrays included (elementwise, same shape)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.shape(a) == np.shape(b) and np.array_equal(a, b))
    return a == b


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
class Planner:
    """The map-mode leg planner (``[planner]``; the defaults are those of
    :class:`rovsim.sim.map.path_planner.PlannerOptions`, which
    ``PlannerOptions.from_mission`` builds from this section).

    Map mode only: thesis mode plans no legs.  The leg verdict
    (:func:`rovsim.sim.map.leg_verdict.decide_leg`) widens the corridor up to
    ``max_corridor`` and refines the grid down to ``min_resolution``.
    """

    corridor: float = 25.0  #: half-width W of the corridor round each leg's line A -> B [m]
    max_corridor: float = 100.0  #: widest half-width tried with on_blocked = "widen" [m]
    on_blocked: str = "widen"  #: "widen": double the corridor up to max_corridor before a leg counts as blocked; "fail": keep it
    resolution: float | None = None  #: initial grid side h0 [m]; None: the footprint width / 10
    min_resolution: float | None = None  #: finest grid side of the refinement [m]; None: h0 / 4
    site_radius: float = 2.0  #: a site is reached anywhere on free ground within this distance of it [m]
    site_radius_max: float = 8.0  #: an enclosed site's radius is doubled up to this [m]
