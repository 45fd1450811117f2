"""Side-view contact physics with pymunk: a four-wheeled rover crossing one obstacle.

Only :mod:`rovsim.sim` modules import pymunk (this one for the physics).  The rover is seen from
the side (a 2D model, as in App. B): one chassis body and one wheel body per
axle (each wheel body stands for the two wheels of that axle), joined by pivot
joints and driven by speed-controlled motors with an optional torque cap.

Model (see docs/physics.md for the full statement and every reading taken)
---------------------------------------------------------------------------
* **Mass split.**  The design's :class:`rovsim.Evaluation` masses: the wheels
  and motors of one axle sit on that axle's wheel body, everything else is in
  the chassis.  With ``cog="chassis"`` (default) the chassis' centre of mass is
  at the design's CoG (ε forward of the wheelbase centre, z_cg above ground,
  z_cg from :func:`rovsim.model.mechanics.cog_height` with the mission's
  ``model.cog_height`` reading); with ``cog="total"`` it is shifted so that the
  centre of mass of the *whole* rover is at the design's CoG, as the thesis
  assumes in App. B.
* **Body.**  A box of length ``body_length`` (default B, axle to axle) and the
  mission's body height, its bottom at the chassis height of the same reading
  (``"axle"``: d_w/2; ``"clearance"``: d_w).  Any contact between the body and
  the terrain is a *body strike*.
* **Soil contacts** (flat ground, ditch floor).  Coulomb friction whose
  coefficient follows the wheel-soil model at the contact's current normal load
  N (per axle, i.e. two wheels): μ_soil(N) = F_thrust(N)/N with
  F_thrust = 2 (F_s + F_g)(N/2) (Eqs. A.1, A.6), capped at ``soil_mu_cap``; the
  soil resistances R(N) = 2 (R_c + R_b + R_r)(N/2) (Eqs. A.8, A.9, A.14) act as
  an external force at the wheel centre, opposite to the rolling direction.
  The net force the soil can give is therefore the drawbar pull of Eq. (2.7)
  at the wheel's current load.
* **Obstacle contacts** (bumps, rocks, ditch edges).  Coulomb friction μ
  (mission ``obstacle_friction``) and a rolling resistance f·N (Eq. A.14) at
  the wheel centre, so the net tractive effort at the obstacle is (μ - f) N as
  in Eq. (B.13).
* **Drive.**  Each axle's motor holds the wheel's rolling speed at the approach
  speed (default: the nominal velocity v = 2(2h + L) of Table E.1) with at most
  ``torque_cap`` [N·m per axle] (default: r F_thrust(W), which never binds
  quasi-statically).  A wheel transmits at most
  the traction of its contacts; beyond that it slips.
* **Obstacles of real shape.**  ``bump``: a box of height h (length
  ``bump_length``, default h: a square block); ``rock``: a circle of diameter y
  resting on the ground (the terrain model's rocks are spheres, §2.2.3);
  ``ditch``: a gap of length L, infinitely deep (a kill plane) or of finite
  ``ditch_depth``; ``flat``: no obstacle.
* **Outcomes.**  ``success`` once the rear axle is one wheel radius past the
  obstacle's far edge; failures: ``stall`` (the chassis advanced less than
  ``stall_fraction`` of the commanded distance within ``stall_window``),
  ``tip_over`` (pitch beyond ``tip_pitch``), ``body_strike``, ``fall`` (a wheel
  centre below the kill plane of an infinitely deep ditch, half a wheel
  diameter below ground) and ``timeout``.

Units are SI throughout: m, kg, N, N·m, s, rad.  Runs are deterministic: a
fresh :class:`pymunk.Space` per run, a fixed time step, no randomness.

References
----------
.. [1] The seed thesis, App. A (wheel-soil), App. B (obstacles), Table E.1.
.. [2] pymunk 7 documentation, https://www.pymunk.org
"""

from __future__ import annotations

import bisect
import math
from dataclasses import asdict, dataclass, field

import numpy as np
import pymunk

from rovsim.io.mission import MissionError

__all__ = [
    "SHAPES",
    "OUTCOMES",
    "CREEP_SPEED",
    "PYMUNK_VERSION",
    "PhysicsSettings",
    "RoverModel",
    "rover_model",
    "Obstacle",
    "CrossingResult",
    "simulate_crossing",
    "crossing",
]

#: Obstacle shapes understood by :class:`Obstacle`.
SHAPES = ("flat", "bump", "rock", "ditch")
#: Possible outcomes of a crossing, success first.
OUTCOMES = ("success", "stall", "tip_over", "body_strike", "fall", "timeout")
#: The pymunk version, part of every cache key.
PYMUNK_VERSION = pymunk.version
#: The creep speed used for quasi-static comparisons [m/s] (Sojourner's 1 cm/s).
CREEP_SPEED = 0.01

_COG_MODES = ("chassis", "total")

# collision types
_FRONT, _CHASSIS, _SOIL, _ROCK, _REAR = 1, 2, 3, 4, 5
# contact kinds
_KIND_SOIL, _KIND_OBSTACLE = 0, 1


# ----------------------------------------------------------------------------
# Settings
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class PhysicsSettings:
    """Settings of the side-view simulation, SI, checked when built.

    Attributes
    ----------
    speed : float or str
        Approach speed: ``"nominal"`` (the design's v = 2(2h + L), Table E.1),
        ``"creep"`` (:data:`CREEP_SPEED`) or a speed [m/s].
    dt : float
        Fixed time step [s], at most 1/120 s.
    iterations : int
        pymunk solver iterations per step, at least 5.
    collision_slop : float
        Allowed contact overlap [m]; about 2 mm (pymunk's default 0.1 is meant
        for pixels).
    torque_cap : float or None
        Motor torque cap per axle (two motors) [N·m].  None (default) is the
        *traction torque* r F_thrust(W): the largest torque the wheel-soil
        model lets one axle carrying the whole weight transmit, so the cap
        never binds in a quasi-static crossing but an impact cannot draw an
        unbounded torque; ``math.inf`` is unlimited.
    obstacle_friction : float or None
        Wheel-obstacle friction μ [-]; None takes the mission's.
    soil_mu_cap : float
        Largest soil friction coefficient F_thrust(N)/N used [-] (the grouser
        thrust's cohesion term gives traction at vanishing load, which Coulomb
        contacts cannot carry).
    cog : str
        ``"chassis"``: the chassis' centre of mass at the design's CoG;
        ``"total"``: the whole rover's centre of mass there.
    body_length : float or None
        Length of the body box [m]; None is the wheelbase B.
    bump_length : float or None
        Length of a box bump [m]; None makes it equal to its height.
    ditch_depth : float or None
        Depth of a ditch [m]; None is infinitely deep (kill plane).
    run_up : float
        Gap between the front wheel and the obstacle at the start [m].
    stall_window : float
        Time window of the stall test [s].
    stall_fraction : float
        A run stalls if the chassis advances less than this fraction of
        speed x stall_window within one window [-].
    tip_pitch : float
        Pitch magnitude counted as a tip-over [rad].
    resistance_at : str
        Where the resistances act: ``"centre"`` (default, at the wheel centre)
        or ``"contact"`` (at the contact point, as App. B nets them into the
        contact's traction, Eq. B.13).
    edge_angle : float
        A soil contact whose normal leans more than this from the vertical is
        an edge (a ditch lip or wall) and uses the obstacle friction [rad].
    max_time : float or None
        Simulated time limit [s]; None is 4x the nominal crossing time plus two
        stall windows.
    """

    speed: object = "nominal"
    dt: float = 1.0 / 240.0
    iterations: int = 20
    collision_slop: float = 0.002
    torque_cap: float | None = None
    obstacle_friction: float | None = None
    soil_mu_cap: float = 5.0
    cog: str = "chassis"
    body_length: float | None = None
    bump_length: float | None = None
    ditch_depth: float | None = None
    run_up: float = 0.05
    stall_window: float = 1.0
    stall_fraction: float = 0.05
    tip_pitch: float = math.radians(75.0)
    resistance_at: str = "centre"
    edge_angle: float = math.radians(2.0)
    max_time: float | None = None

    def __post_init__(self):
        problems = []

        def num(name, lo=None, hi=None, lo_open=True, allow_none=False):
            v = getattr(self, name)
            if v is None and allow_none:
                return
            ok = isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and math.isfinite(float(v))
            if ok and lo is not None:
                ok = float(v) > lo if lo_open else float(v) >= lo
            if ok and hi is not None:
                ok = float(v) <= hi
            if not ok:
                rng = []
                if lo is not None:
                    rng.append(f"{'>' if lo_open else '>='} {lo:g}")
                if hi is not None:
                    rng.append(f"<= {hi:g}")
                allowed = "a finite number" + (" " + " and ".join(rng) if rng else "") + (" or None" if allow_none else "")
                problems.append((name, f"{v!r} is not allowed; expected {allowed}"))

        sp = self.speed
        if isinstance(sp, str):
            if sp not in ("nominal", "creep"):
                problems.append(("speed", f"{sp!r} is not allowed; expected 'nominal', 'creep' or a speed > 0 [m/s]"))
        else:
            num("speed", 0.0)
        num("dt", 0.0, 1.0 / 120.0)
        if isinstance(self.iterations, bool) or not isinstance(self.iterations, (int, np.integer)) or self.iterations < 5:
            problems.append(("iterations", f"{self.iterations!r} is not allowed; expected an integer >= 5"))
        num("collision_slop", 0.0, 0.01)
        if not (self.torque_cap is None or (isinstance(self.torque_cap, (int, float, np.integer, np.floating)) and not isinstance(self.torque_cap, bool) and float(self.torque_cap) > 0)):
            problems.append(("torque_cap", f"{self.torque_cap!r} is not allowed; expected a torque > 0 [N m], math.inf (unlimited) or None (the traction torque)"))
        num("obstacle_friction", 0.0, 5.0, allow_none=True)
        num("soil_mu_cap", 0.0, 100.0)
        if self.cog not in _COG_MODES:
            problems.append(("cog", f"{self.cog!r} is not allowed; expected one of {', '.join(map(repr, _COG_MODES))}"))
        num("body_length", 0.0, allow_none=True)
        num("bump_length", 0.0, allow_none=True)
        num("ditch_depth", 0.0, allow_none=True)
        num("run_up", 0.0, 10.0, lo_open=False)
        num("stall_window", 0.0, 100.0)
        num("stall_fraction", 0.0, 1.0)
        num("tip_pitch", 0.0, math.pi)
        if self.resistance_at not in ("centre", "contact"):
            problems.append(("resistance_at", f"{self.resistance_at!r} is not allowed; expected 'centre' or 'contact'"))
        num("edge_angle", 0.0, math.pi / 4)
        num("max_time", 0.0, allow_none=True)
        if problems:
            raise MissionError("physics settings", problems)

    @classmethod
    def from_kwargs(cls, settings=None, **kw) -> "PhysicsSettings":
        """``settings`` updated by keyword arguments; unknown names are reported."""
        import dataclasses

        base = settings if settings is not None else cls()
        names = {f.name for f in dataclasses.fields(cls)}
        bad = [k for k in kw if k not in names]
        if bad:
            raise MissionError("physics settings", [(k, f"unknown setting (allowed: {', '.join(sorted(names))})") for k in bad])
        return dataclasses.replace(base, **kw) if kw else base

    def to_dict(self) -> dict:
        return asdict(self)


# ----------------------------------------------------------------------------
# The rover
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class RoverModel:
    """The physical parameters of the side-view rover, SI.

    Positions are in the rover frame with the rover level on flat ground: x
    forward from the middle of the wheelbase, z up from the ground.

    Attributes
    ----------
    B : float
        Wheelbase [m].
    d_w : float
        Wheel diameter [m].
    m_chassis : float
        Chassis (everything but wheels and motors) mass [kg].
    m_axle : float
        Mass of one axle's wheel body (two wheels and two motors) [kg].
    I_chassis, I_axle : float
        Moments of inertia about the own centre of mass [kg m^2]: the chassis
        as a uniform box of the body's size, the axle's wheels as uniform
        discs (the motors' hub mass adds no inertia).
    chassis_x, chassis_z : float
        Chassis centre of mass [m].
    body_length, body_height, body_bottom : float
        Body box: length, height, and height of its bottom above ground [m].
    gravity : float
        [m/s^2].
    mu : float
        Wheel-obstacle friction [-].
    f : float
        Rolling resistance coefficient [-].
    nominal_velocity : float
        v = 2(2h + L) [m/s].
    soil_mu_cap : float
        Cap on the soil friction coefficient [-].
    soil_load, soil_thrust, soil_resistance : tuple of float
        Table of the per-axle soil traction: normal load N [N], gross thrust
        2(F_s + F_g)(N/2) [N] and resistance 2(R_c + R_b + R_r)(N/2) [N].
    cog_mode : str
        ``"chassis"`` or ``"total"``.
    """

    B: float
    d_w: float
    m_chassis: float
    m_axle: float
    I_chassis: float
    I_axle: float
    chassis_x: float
    chassis_z: float
    body_length: float
    body_height: float
    body_bottom: float
    gravity: float
    mu: float
    f: float
    nominal_velocity: float
    soil_mu_cap: float
    soil_load: tuple = field(repr=False)
    soil_thrust: tuple = field(repr=False)
    soil_resistance: tuple = field(repr=False)
    cog_mode: str = "chassis"

    @property
    def r(self) -> float:
        """Wheel radius [m]."""
        return 0.5 * self.d_w

    @property
    def mass(self) -> float:
        """Total mass [kg]."""
        return self.m_chassis + 2.0 * self.m_axle

    @property
    def weight(self) -> float:
        """Total weight on the mission's planet [N]."""
        return self.mass * self.gravity

    @property
    def traction_torque(self) -> float:
        """Default motor torque cap per axle, r F_thrust(W) [N·m] (see :class:`PhysicsSettings`)."""
        return self.r * self.thrust(self.weight)

    @property
    def cog(self) -> tuple:
        """Centre of mass of the whole rover, level, (x, z) [m]."""
        m = self.mass
        return (self.m_chassis * self.chassis_x / m, (self.m_chassis * self.chassis_z + 2.0 * self.m_axle * self.r) / m)

    def thrust(self, N: float) -> float:
        """Largest soil friction force of one axle at normal load N [N]: min(F_thrust(N), μ_cap N)."""
        if N <= 0.0:
            return 0.0
        return min(_interp(N, self.soil_load, self.soil_thrust), self.soil_mu_cap * N)

    def resistance(self, N: float) -> float:
        """Soil resistance R_c + R_b + R_r of one axle at normal load N [N]."""
        if N <= 0.0:
            return 0.0
        return _interp(N, self.soil_load, self.soil_resistance)

    def soil_mu(self, N: float) -> float:
        """Soil friction coefficient at normal load N [-]."""
        if N <= 0.0:
            return self.soil_mu_cap
        return min(_interp(N, self.soil_load, self.soil_thrust) / N, self.soil_mu_cap)

    def to_dict(self) -> dict:
        d = asdict(self)
        for k in ("soil_load", "soil_thrust", "soil_resistance"):
            d[k] = list(d[k])
        return d


def _interp(x, xs, ys):
    """Linear interpolation in a sorted table, clamped at its ends (pure Python, fast for scalars)."""
    i = bisect.bisect_right(xs, x)
    if i <= 0:
        return ys[0]
    if i >= len(xs):
        return ys[-1] + (ys[-1] - ys[-2]) / (xs[-1] - xs[-2]) * (x - xs[-1])
    x0, x1 = xs[i - 1], xs[i]
    return ys[i - 1] + (ys[i] - ys[i - 1]) * (x - x0) / (x1 - x0)


def rover_model(design, mission, settings: PhysicsSettings | None = None, evaluation=None) -> RoverModel:
    """Build the side-view rover of a design on a mission.

    Parameters
    ----------
    design : rovsim.RobotDesign
        Decision variables, SI.
    mission : rovsim.Mission
        Gravity, soil, μ, f, body height and the CoG-height reading.
    settings : PhysicsSettings, optional
        Uses ``cog``, ``body_length``, ``obstacle_friction`` and ``soil_mu_cap``.
    evaluation : rovsim.Evaluation, optional
        The design's evaluation on the mission (computed if not given); its
        masses set the mass split.
    """
    from rovsim.model import mechanics as mech
    from rovsim.model.evaluation import evaluate
    from rovsim.model.soil import wheel_forces

    s = settings if settings is not None else PhysicsSettings()
    e = evaluation if evaluation is not None else evaluate(design, mission)
    k = mission.constants
    m_total = float(e.masses["robot"])
    m_wm = float(e.masses["wheels"]) + float(e.masses["motors"])
    if not (math.isfinite(m_total) and m_total > m_wm > 0.0):
        raise MissionError("design", [("mass", f"robot mass {m_total!r} kg is not finite or not above the wheel+motor mass {m_wm!r} kg (the implicit mass loop did not converge)")])
    d_w, B = float(design.d_w), float(design.B)
    r = 0.5 * d_w
    z_cg, z_bottom = (float(v) for v in mech.cog_height(d_w, k.body_height, mission.model.cog_height))
    m_axle = 0.5 * m_wm
    m_ch = m_total - m_wm
    eps = float(design.eps)
    if s.cog == "chassis":
        cx, cz = eps, z_cg
    else:  # the whole rover's centre of mass at (eps, z_cg)
        cx = eps * m_total / m_ch
        cz = (m_total * z_cg - 2.0 * m_axle * r) / m_ch
    body_len = float(s.body_length) if s.body_length is not None else B
    H = float(k.body_height)
    I_ch = m_ch * (body_len**2 + H**2) / 12.0  # radius of gyration of a uniform box of the body's size
    m_wheel_axle = 0.5 * float(e.masses["wheels"])
    I_axle = 0.5 * m_wheel_axle * r * r  # two uniform discs
    W = m_total * k.gravity
    # Per-axle soil table: dense near zero load, up to 6 W.
    loads = 6.0 * W * np.linspace(0.0, 1.0, 401) ** 2
    wf = wheel_forces(0.5 * loads, d_w, float(design.b_w), mission.soil, k, mission.model)
    thrust = 2.0 * (np.asarray(wf.soil_thrust) + np.asarray(wf.grouser_thrust))  # Eqs. (A.1), (A.6)
    resist = 2.0 * np.asarray(wf.resistance)  # Eqs. (A.8), (A.9), (A.14)
    thrust[0] = resist[0] = 0.0
    mu = float(s.obstacle_friction) if s.obstacle_friction is not None else float(k.obstacle_friction)
    return RoverModel(
        B=B, d_w=d_w, m_chassis=m_ch, m_axle=m_axle, I_chassis=I_ch, I_axle=I_axle,
        chassis_x=cx, chassis_z=cz, body_length=body_len, body_height=H, body_bottom=z_bottom,
        gravity=float(k.gravity), mu=mu, f=float(k.rolling_friction),
        nominal_velocity=float(e.nominal_velocity), soil_mu_cap=float(s.soil_mu_cap),
        soil_load=tuple(float(x) for x in loads), soil_thrust=tuple(float(x) for x in thrust),
        soil_resistance=tuple(float(x) for x in resist), cog_mode=s.cog,
    )


# ----------------------------------------------------------------------------
# Obstacles
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Obstacle:
    """One obstacle of real shape, its near edge at x = 0, SI.

    Attributes
    ----------
    shape : str
        ``"flat"``, ``"bump"`` (box), ``"rock"`` (circle on the ground) or
        ``"ditch"``.
    size : float
        Bump height, rock diameter or ditch length [m]; for ``"flat"`` the
        length of ground counted as the obstacle (0 allowed).
    length : float or None
        Box length [m] (bumps only; None: equal to the height).
    depth : float or None
        Ditch depth [m] (ditches only; None: infinitely deep).
    """

    shape: str
    size: float
    length: float | None = None
    depth: float | None = None

    def __post_init__(self):
        problems = []
        if self.shape not in SHAPES:
            problems.append(("shape", f"{self.shape!r} is not allowed; expected one of {', '.join(SHAPES)}"))
        ok = isinstance(self.size, (int, float, np.integer, np.floating)) and not isinstance(self.size, bool) and math.isfinite(float(self.size))
        if not ok or float(self.size) < 0 or (float(self.size) == 0 and self.shape != "flat"):
            problems.append(("size", f"{self.size!r} is not allowed; expected a finite size > 0 [m] (>= 0 for flat ground)"))
        for name in ("length", "depth"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float, np.integer, np.floating)) and math.isfinite(float(v)) and float(v) > 0):
                problems.append((name, f"{v!r} is not allowed; expected a finite value > 0 [m] or None"))
        if problems:
            raise MissionError("obstacle", problems)

    @property
    def extent(self) -> float:
        """Horizontal extent from the near edge to the far edge [m]."""
        if self.shape == "bump":
            return float(self.length if self.length is not None else self.size)
        return float(self.size)

    def to_dict(self) -> dict:
        return asdict(self)


# ----------------------------------------------------------------------------
# One crossing
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class CrossingResult:
    """The outcome of one simulated crossing, SI.

    Attributes
    ----------
    outcome : str
        One of :data:`OUTCOMES`.
    time : float
        Simulated time at the end of the run [s]: when the rear axle reached
        the finish line for a success (interpolated within the last step),
        when the failure was detected otherwise.
    finish_x : float
        The finish line for the rear axle: one wheel radius past the far edge [m].
    distance : float
        Distance from the rear axle's start to the finish line [m].
    speed : float
        Commanded approach speed [m/s].
    max_pitch : float
        Largest pitch magnitude reached [rad].
    steps : int
        Number of time steps.
    obstacle : Obstacle
    trajectory : dict or None
        With ``record``: arrays ``t`` [s], ``x``, ``z``, ``angle`` of the
        chassis (centre of mass, [m], [rad]), ``front_x``, ``front_z``,
        ``rear_x``, ``rear_z`` wheel centres [m] and ``front_N``, ``rear_N``
        the sum of each wheel's contact normal forces in the step before [N].
    """

    outcome: str
    time: float
    finish_x: float
    distance: float
    speed: float
    max_pitch: float
    steps: int
    obstacle: Obstacle
    trajectory: dict | None = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        return self.outcome == "success"

    def to_dict(self, trajectory: bool = False) -> dict:
        d = {
            "outcome": self.outcome, "success": self.success, "time_s": self.time, "finish_x_m": self.finish_x,
            "distance_m": self.distance, "speed_m_s": self.speed, "max_pitch_rad": self.max_pitch, "steps": self.steps,
            "obstacle": self.obstacle.to_dict(),
        }
        if trajectory and self.trajectory is not None:
            d["trajectory"] = {k: np.asarray(v).tolist() for k, v in self.trajectory.items()}
        return d


def _speed(model: RoverModel, settings: PhysicsSettings) -> float:
    if settings.speed == "nominal":
        return model.nominal_velocity
    if settings.speed == "creep":
        return CREEP_SPEED
    return float(settings.speed)


def _box(body, x0, y0, x1, y1, ctype, friction=1.0):
    s = pymunk.Poly(body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
    s.collision_type = ctype
    s.friction = friction
    s.elasticity = 0.0
    return s


def _terrain(space, obstacle: Obstacle, x_min, x_max, r):
    """Static terrain shapes; returns the kill-plane height (or None)."""
    sb = space.static_body
    deep = 10.0 + 20.0 * r
    shapes = []
    kill = None
    if obstacle.shape == "ditch":
        L = float(obstacle.size)
        depth = obstacle.depth
        bottom = -deep if depth is None else -float(depth) - 1.0
        shapes.append(_box(sb, x_min, bottom, 0.0, 0.0, _SOIL))
        shapes.append(_box(sb, L, bottom, x_max, 0.0, _SOIL))
        if depth is None:
            kill = -r
        else:
            shapes.append(_box(sb, -0.5, -float(depth) - 1.0, L + 0.5, -float(depth), _SOIL))
    else:
        shapes.append(_box(sb, x_min, -1.0, x_max, 0.0, _SOIL))
        if obstacle.shape == "bump":
            shapes.append(_box(sb, 0.0, 0.0, obstacle.extent, float(obstacle.size), _ROCK))
        elif obstacle.shape == "rock":
            a = 0.5 * float(obstacle.size)
            c = pymunk.Circle(sb, a, offset=(a, a))
            c.collision_type = _ROCK
            c.friction = 1.0
            c.elasticity = 0.0
            shapes.append(c)
    space.add(*shapes)
    return kill


def simulate_crossing(model: RoverModel, obstacle: Obstacle, settings: PhysicsSettings | None = None, record: int = 0) -> CrossingResult:
    """Simulate the rover driving into one obstacle, until success or failure.

    The rover starts level on flat ground, moving at the approach speed, its
    front wheel ``run_up`` before the obstacle's near edge (x = 0).  Three
    parts: the space and the rover (:func:`_build_rover`), the contact laws
    (:class:`_ContactLaws`) and the step loop (:func:`_run_steps`).

    Parameters
    ----------
    model : RoverModel
        From :func:`rover_model`.
    obstacle : Obstacle
        The obstacle; ``settings.bump_length`` / ``settings.ditch_depth`` fill
        its length / depth when it leaves them None.
    settings : PhysicsSettings, optional
    record : int
        Record the trajectory every ``record`` steps (0: no trajectory).

    Returns
    -------
    CrossingResult
    """
    s = settings if settings is not None else PhysicsSettings()
    if obstacle.shape == "bump" and obstacle.length is None and s.bump_length is not None:
        obstacle = Obstacle("bump", obstacle.size, length=s.bump_length)
    if obstacle.shape == "ditch" and obstacle.depth is None and s.ditch_depth is not None:
        obstacle = Obstacle("ditch", obstacle.size, depth=s.ditch_depth)
    v = _speed(model, s)

    space = pymunk.Space()
    space.gravity = (0.0, -model.gravity)
    space.iterations = int(s.iterations)
    space.collision_slop = float(s.collision_slop)
    rover = _build_rover(space, model, s, v)
    finish_x = obstacle.extent + model.r
    kill = _terrain(space, obstacle, rover.x_mid0 - model.B - 5.0, finish_x + model.B + 5.0, model.r)
    laws = _ContactLaws(space, model, s)
    return _run_steps(space, rover, laws, model, s, v, obstacle, finish_x, kill, record)


@dataclass
class _Rover:
    """The rover's bodies in a pymunk space (chassis and the two axles' wheels)."""

    chassis: object
    front: object
    rear: object
    x_mid0: float  # initial x of the chassis mid-point between the axles [m]

    @property
    def wheels(self) -> tuple:
        return (self.front, self.rear)


def _build_rover(space, model: RoverModel, s: PhysicsSettings, v: float) -> _Rover:
    """Add the chassis and the two wheels (pivot joints, torque-capped motors) to ``space``, moving at ``v``."""
    r, B = model.r, model.B
    x_front0 = -float(s.run_up) - r  # front axle so that the wheel's front is run_up before x = 0
    x_mid0 = x_front0 - 0.5 * B
    group = pymunk.ShapeFilter(group=1)
    chassis = pymunk.Body(model.m_chassis, model.I_chassis)
    chassis.position = (x_mid0 + model.chassis_x, model.chassis_z)
    hl = 0.5 * model.body_length
    zb, zt = model.body_bottom, model.body_bottom + model.body_height
    verts = [(x - model.chassis_x, z - model.chassis_z) for x, z in ((-hl, zb), (hl, zb), (hl, zt), (-hl, zt))]
    body_shape = pymunk.Poly(chassis, verts)
    body_shape.collision_type = _CHASSIS
    body_shape.filter = group
    body_shape.friction = 0.5
    body_shape.elasticity = 0.0
    chassis.velocity = (v, 0.0)
    space.add(chassis, body_shape)
    wheels = []
    tau = model.traction_torque if s.torque_cap is None else float(s.torque_cap)
    for x, ctype in ((x_mid0 + 0.5 * B, _FRONT), (x_mid0 - 0.5 * B, _REAR)):
        w = pymunk.Body(model.m_axle, model.I_axle)
        w.position = (x, r)
        w.velocity = (v, 0.0)
        w.angular_velocity = -v / r
        c = pymunk.Circle(w, r)
        c.collision_type = ctype
        c.filter = group
        c.friction = 1.0
        c.elasticity = 0.0
        pj = pymunk.PivotJoint(chassis, w, (x, r))
        pj.collide_bodies = False
        mot = pymunk.SimpleMotor(chassis, w, v / r)  # pymunk drives w_wheel - w_chassis to -rate
        mot.max_force = tau
        mot.collide_bodies = False
        space.add(w, c, pj, mot)
        wheels.append(w)
    return _Rover(chassis, wheels[0], wheels[1], x_mid0)


class _ContactLaws:
    """Wheel-terrain contact laws: soil friction from the last step's load, obstacle friction, resistances.

    Each contact's normal force N = impulse / dt is recorded after a step; it
    sets the soil friction coefficient and the resistances of the next step.
    A chassis contact with the terrain is a body strike.
    """

    def __init__(self, space, model: RoverModel, s: PhysicsSettings):
        self.model = model
        self.mu_obs = model.mu
        self.soil_mu = model.soil_mu
        self.sin_edge = math.sin(float(s.edge_angle))
        self.inv_dt = 1.0 / float(s.dt)
        self.static_load = 0.5 * model.weight
        self.last_soil = [self.static_load, self.static_load]  # per wheel: soil normal force of the previous step [N]
        self.contacts = ([], [])  # per wheel: (kind, nx, ny, N) of this step, n = outward terrain normal
        self.strike = False
        for idx, wtype in enumerate((_FRONT, _REAR)):
            for ttype in (_SOIL, _ROCK):
                pre, post = self._handlers(idx, ttype == _ROCK)
                space.on_collision(wtype, ttype, pre_solve=pre, post_solve=post)
        space.on_collision(_CHASSIS, _SOIL, begin=self._on_strike)
        space.on_collision(_CHASSIS, _ROCK, begin=self._on_strike)

    def _on_strike(self, arb, space_, data):
        self.strike = True

    def _handlers(self, idx, rock):
        cl = self.contacts[idx]
        mu_obs, soil_mu, sin_edge, inv_dt, last_soil = self.mu_obs, self.soil_mu, self.sin_edge, self.inv_dt, self.last_soil
        if rock:
            def pre(arb, space_, data):
                arb.friction = mu_obs

            def post(arb, space_, data):
                n = arb.normal  # from the wheel into the terrain
                imp = arb.total_impulse
                cl.append((_KIND_OBSTACLE, -n.x, -n.y, abs(imp.x * n.x + imp.y * n.y) * inv_dt))
        else:
            def pre(arb, space_, data):
                if abs(arb.normal.x) > sin_edge:  # a ditch lip or wall
                    arb.friction = mu_obs
                else:
                    arb.friction = soil_mu(last_soil[idx])  # F_thrust(N)/N, Eqs. (A.1), (A.6)

            def post(arb, space_, data):
                n = arb.normal
                nx, ny = n.x, n.y
                imp = arb.total_impulse
                N = abs(imp.x * nx + imp.y * ny) * inv_dt
                if abs(nx) > sin_edge:
                    cl.append((_KIND_OBSTACLE, -nx, -ny, N))
                else:
                    cl.append((_KIND_SOIL, -nx, -ny, N))
        return pre, post

    def apply_resistances(self, wheels, v_eps: float, at_contact: bool) -> None:
        """Set each wheel's resistance force from its last step's contacts, against the rolling direction."""
        r, f_roll, resistance = self.model.r, self.model.f, self.model.resistance
        for idx in (0, 1):
            cl = self.contacts[idx]
            if not cl:
                self.last_soil[idx] = self.static_load
                continue
            w = wheels[idx]
            u = -w.angular_velocity * r
            sgn = 1.0 if u >= v_eps else (-1.0 if u <= -v_eps else u / v_eps)
            fx = fy = rsum = 0.0
            for kind, nx, ny, N in cl:
                if kind == _KIND_OBSTACLE:
                    rho = f_roll * N  # Eq. (A.14)
                else:
                    rho = resistance(N)  # Eqs. (A.8), (A.9), (A.14)
                    self.last_soil[idx] = N
                fx -= rho * ny  # -rho t with the forward rolling tangent t = (ny, -nx)
                fy += rho * nx
                rsum += rho
            w.force = (sgn * fx, sgn * fy)  # at the wheel centre
            if at_contact:  # the same forces at the contact points: add their moment about the centre
                w.torque = -sgn * r * rsum
            cl.clear()


def _run_steps(space, rover: _Rover, laws: _ContactLaws, model: RoverModel, s: PhysicsSettings, v: float,
               obstacle: Obstacle, finish_x: float, kill, record: int) -> CrossingResult:
    """Step the space at fixed dt until success (rear axle past ``finish_x``), stall, tip-over, strike or fall."""
    dt = float(s.dt)
    chassis, front, rear = rover.chassis, rover.front, rover.rear
    wheels = rover.wheels
    rear_x0 = rear.position.x
    distance = finish_x - rear_x0
    t_max = float(s.max_time) if s.max_time is not None else 4.0 * distance / v + 2.0 * float(s.stall_window)
    n_max = int(math.ceil(t_max / dt))
    window_steps = max(1, int(round(float(s.stall_window) / dt)))
    stall_dx = float(s.stall_fraction) * v * window_steps * dt
    mark_x, mark_step = chassis.position.x, 0
    # Rolling-direction smoothing: below v_eps of rolling speed the resistances fade
    # linearly to zero (a wheel at rest gets none).  The band lies well inside what the
    # stall test calls a stall (a fifth of its speed threshold), so a wheel held back by
    # its torque cap cannot shed its resistance and crawl on below the quasi-static limit.
    v_eps = 0.2 * float(s.stall_fraction) * min(v, CREEP_SPEED)  # [m/s]
    tip = float(s.tip_pitch)
    at_contact = s.resistance_at == "contact"
    max_pitch = 0.0
    rec = {k: [] for k in _TRACK_KEYS} if record else None
    outcome = "timeout"
    step = 0
    rx_prev = rear_x0
    t_end = None
    while step < n_max:
        if rec is not None and step % record == 0:
            _record(rec, step * dt, chassis, front, rear, laws.contacts)
        laws.apply_resistances(wheels, v_eps, at_contact)
        space.step(dt)
        step += 1
        ang = abs(chassis.angle)
        if ang > max_pitch:
            max_pitch = ang
        if laws.strike:
            outcome = "body_strike"
            break
        rx, ry = rear.position
        if kill is not None and (ry < kill or front.position.y < kill):
            outcome = "fall"
            break
        if ang > tip:
            outcome = "tip_over"
            break
        if rx >= finish_x:
            outcome = "success"
            # the moment the rear axle crossed the line, interpolated within the step
            t_end = (step - 1 + (finish_x - rx_prev) / (rx - rx_prev)) * dt if rx > rx_prev else step * dt
            break
        rx_prev = rx
        cx = chassis.position.x
        if cx >= mark_x + stall_dx:
            mark_x, mark_step = cx, step
        elif step - mark_step >= window_steps:
            outcome = "stall"
            break
    if rec is not None:
        _record(rec, step * dt, chassis, front, rear, laws.contacts)
        rec = {k: np.asarray(val) for k, val in rec.items()}
    return CrossingResult(outcome, step * dt if t_end is None else t_end, finish_x, distance, v, max_pitch, step, obstacle, rec)


_TRACK_KEYS = ("t", "x", "z", "angle", "front_x", "front_z", "rear_x", "rear_z", "front_N", "rear_N")


def _record(rec, t, chassis, front, rear, contacts):
    rec["front_N"].append(sum(c[3] for c in contacts[0]))
    rec["rear_N"].append(sum(c[3] for c in contacts[1]))
    rec["t"].append(t)
    rec["x"].append(chassis.position.x)
    rec["z"].append(chassis.position.y)
    rec["angle"].append(chassis.angle)
    rec["front_x"].append(front.position.x)
    rec["front_z"].append(front.position.y)
    rec["rear_x"].append(rear.position.x)
    rec["rear_z"].append(rear.position.y)


def crossing(design, mission, shape: str, size: float, settings: PhysicsSettings | None = None, record: int = 0, **kw) -> CrossingResult:
    """Convenience: build the rover of ``design`` on ``mission`` and simulate one crossing.

    Parameters
    ----------
    design : rovsim.RobotDesign
    mission : rovsim.Mission
    shape : str
        One of :data:`SHAPES`.
    size : float
        Bump height, rock diameter or ditch length [m].
    settings : PhysicsSettings, optional
    record : int
        Trajectory recording interval in steps (0: none).
    **kw
        :class:`PhysicsSettings` fields overriding ``settings``.
    """
    s = PhysicsSettings.from_kwargs(settings, **kw)
    return simulate_crossing(rover_model(design, mission, s), Obstacle(shape, size), s, record=record)
