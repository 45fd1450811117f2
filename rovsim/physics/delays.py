"""Measured crossing delays: a physics-based t* for Eq. (3.2) and a check of its linearity.

The thesis models the delay of crossing a traversable bump or ditch of size y
as linear in y, Eq. (3.2): t̂ = t* y / y*, and gives no value for t*
(erratum 6).  Here the delay is *measured* in the pymunk side-view model
(:mod:`rovsim.physics.physics`) as the thesis defines it (§3.2.1): the time the
crossing takes minus the time the same distance takes on level, unhindered
ground.  Both runs start from the same state and end when the rear axle
reaches the same finish line (one wheel radius past the obstacle).

:func:`measure_delays` measures the delay over a set of sizes and fits it:
through the origin (Eq. 3.2's form, giving t* = slope x y*), with an
intercept, and as a power law t̂ ∝ y^p (p = 1 if the delay is linear).
:func:`calibrate_delays` returns t*_bump and t*_ditch for a design, to be
used as ``--set delays.t_star_bump=...`` (``rovsim physics --calibrate-delays``).
Because the engine charges t* y / y* with *its* y* (the design's h and L, or
the pymunk limits under ``--traversability physics``), a calibration is made
for one traversability: sizes are measured up to that y*, and t* is the
fitted slope times that y*.
Units: SI (m, s).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from rovsim.errors import RovsimError
from rovsim.physics.limits import physics_traversability
from rovsim.physics.physics import Obstacle, PhysicsSettings, rover_model, simulate_crossing
from rovsim.sim.traversability import Traversability

__all__ = ["DEFAULT_FRACTIONS", "DelayCurve", "crossing_delay", "measure_delays", "CALIBRATION_TARGETS", "DelayCalibration", "calibrate_delays"]

#: Sizes measured by default, as fractions of y*.
DEFAULT_FRACTIONS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)


class DelayError(RovsimError):
    """No crossing succeeded, so no delay can be fitted."""


def crossing_delay(model, obstacle: Obstacle, settings: PhysicsSettings | None = None, flat_time: float | None = None):
    """Delay of one crossing: its time minus the time on flat ground to the same finish line [s].

    Parameters
    ----------
    model : RoverModel
    obstacle : Obstacle
    settings : PhysicsSettings, optional
    flat_time : float, optional
        Time of the flat-ground run to the same finish line [s] (simulated if
        not given).

    Returns
    -------
    delay : float
        [s]; NaN if the crossing failed.
    result : CrossingResult
    flat_time : float
        [s].
    """
    s = settings if settings is not None else PhysicsSettings()
    res = simulate_crossing(model, obstacle, s)
    if flat_time is None:
        flat = simulate_crossing(model, Obstacle("flat", _extent(obstacle, s)), s)
        if not flat.success:  # pragma: no cover - flat ground never fails for a feasible design
            raise DelayError(f"the rover failed on flat ground ({flat.outcome}); no delay baseline")
        flat_time = flat.time
    delay = res.time - flat_time if res.success else math.nan
    return delay, res, flat_time


def _extent(obstacle, s):
    if obstacle.shape == "bump":
        return float(obstacle.length if obstacle.length is not None else (s.bump_length if s.bump_length is not None else obstacle.size))
    return float(obstacle.size)


@dataclass(frozen=True)
class DelayCurve:
    """Measured crossing delay against obstacle size, and its fits, SI.

    Attributes
    ----------
    shape : str
        ``"bump"``, ``"rock"`` or ``"ditch"``.
    sizes, delays : tuple of float
        Sizes [m] and delays [s] (NaN where the crossing failed).
    outcomes : tuple of str
    y_star : float
        The y* of Eq. (3.2) [m] (the design's h or L unless given).
    slope : float
        Least-squares slope through the origin, t̂ = slope y [s/m].
    t_star : float
        slope x y* [s]: the calibrated t* of Eq. (3.2).
    t_star_measured : float
        The delay measured at y = y* [s] (NaN if that crossing failed).
    intercept, slope_affine : float
        Fit t̂ = intercept + slope_affine y [s], [s/m].
    r2 : float
        Coefficient of determination of the fit through the origin [-].
    exponent : float
        p of the power-law fit t̂ ∝ y^p over positive delays [-] (1: linear).
    speed : float
        Approach speed [m/s].
    """

    shape: str
    sizes: tuple
    delays: tuple
    outcomes: tuple
    y_star: float
    slope: float
    t_star: float
    t_star_measured: float
    intercept: float
    slope_affine: float
    r2: float
    exponent: float
    speed: float

    @property
    def n_crossed(self) -> int:
        return sum(o == "success" for o in self.outcomes)

    def to_dict(self) -> dict:
        d = asdict(self)
        for k in ("sizes", "delays", "outcomes"):
            d[k] = list(d[k])
        return d


def _fit(y, t):
    """Fits of delay t [s] against size y [m]: through the origin, affine, power law."""
    slope = float(np.sum(y * t) / np.sum(y * y))
    resid = t - slope * y
    ss_tot = float(np.sum((t - t.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid**2)) / ss_tot if ss_tot > 0 else (1.0 if np.allclose(resid, 0) else 0.0)
    if y.size >= 2:
        b, a = np.polyfit(y, t, 1)
    else:
        a, b = math.nan, math.nan
    pos = t > 0
    if np.count_nonzero(pos) >= 2:
        p = float(np.polyfit(np.log(y[pos]), np.log(t[pos]), 1)[0])
    else:
        p = math.nan
    return slope, float(a), float(b), r2, p


def measure_delays(design, mission, shape: str = "bump", *, sizes=None, fractions=DEFAULT_FRACTIONS, y_star: float | None = None,
                   settings: PhysicsSettings | None = None, model=None, progress=None, **kw) -> DelayCurve:
    """Measure the crossing delay over obstacle sizes and fit Eq. (3.2).

    Parameters
    ----------
    design : rovsim.RobotDesign
    mission : rovsim.Mission
    shape : {"bump", "rock", "ditch"}
    sizes : sequence of float, optional
        Sizes [m]; default ``fractions`` x y*.
    fractions : sequence of float
        Fractions of y* used when ``sizes`` is not given.
    y_star : float, optional
        y* of Eq. (3.2) [m]; default the design's h (bumps, rocks) or L (ditches).
    settings : PhysicsSettings, optional
    model : RoverModel, optional
    progress : callable, optional
        Called once per size measured.
    **kw
        PhysicsSettings fields.
    """
    if shape not in ("bump", "rock", "ditch"):
        raise RovsimError(f"delay shape {shape!r} is not allowed; expected 'bump', 'rock' or 'ditch'")
    s = PhysicsSettings.from_kwargs(settings, **kw)
    mdl = model if model is not None else rover_model(design, mission, s)
    ys = float(y_star) if y_star is not None else float(design.L if shape == "ditch" else design.h)
    sz = np.asarray(sizes if sizes is not None else [f * ys for f in fractions], dtype=float)
    if sz.ndim != 1 or sz.size == 0 or not np.all(np.isfinite(sz)) or np.any(sz <= 0):
        raise RovsimError(f"delay sizes must be a non-empty list of finite sizes > 0 m, got {sizes!r}")
    delays, outcomes, speed = [], [], None
    flat_cache = {}
    for y in sz:
        ob = Obstacle(shape, float(y))
        ext = _extent(ob, s)
        d, res, ft = crossing_delay(mdl, ob, s, flat_cache.get(ext))
        flat_cache[ext] = ft
        delays.append(d)
        outcomes.append(res.outcome)
        speed = res.speed
        if progress is not None:
            progress()
    t = np.asarray(delays)
    ok = np.isfinite(t)
    if not np.any(ok):
        raise DelayError(f"no {shape} crossing succeeded at sizes {sz.tolist()} m; no delay to fit")
    slope, a, b, r2, p = _fit(sz[ok], t[ok])
    at_star = [d for y, d in zip(sz, delays) if abs(y - ys) <= 1e-12 * max(1.0, ys)]
    return DelayCurve(shape, tuple(float(x) for x in sz), tuple(float(x) for x in delays), tuple(outcomes), ys, slope, slope * ys,
                      float(at_star[0]) if at_star else math.nan, a, b, r2, p, float(speed))


#: What a calibration's t* is for: the y* the traversal engine will divide by.
CALIBRATION_TARGETS = ("analytic", "physics")


@dataclass(frozen=True)
class DelayCalibration:
    """Physics-based t* for bumps and ditches (Eq. 3.2), on the engine's scale, SI.

    The traversal engine charges t* y / y* for a crossed obstacle of size y,
    with y* its own limit: the design's h and L (``--traversability
    analytic``) or the pymunk rock and ditch limits (``--traversability
    physics``).  A calibration is therefore made *for* one of them: the
    delays are measured at fractions of that y*, on the shape the engine's
    terrain draws (round rocks for the bump class), and t* = slope x y*, so
    that the delay charged at a size is the fitted measured delay at that
    size.

    Attributes
    ----------
    t_star_bump, t_star_ditch : float
        Calibrated t* [s] (fit through the origin, times the engine's y*).
    bump, ditch : DelayCurve
        The measurements behind them (``bump.shape`` is the shape measured).
    target : str
        ``"analytic"`` or ``"physics"``: the traversability the t* are for.
    y_star_bump, y_star_ditch : float
        The engine's y* under ``target`` [m] (rock limit, ditch limit).
    """

    t_star_bump: float
    t_star_ditch: float
    bump: DelayCurve
    ditch: DelayCurve
    target: str = "analytic"

    @property
    def y_star_bump(self) -> float:
        return self.bump.y_star

    @property
    def y_star_ditch(self) -> float:
        return self.ditch.y_star

    @property
    def slope_bump(self) -> float:
        """Fitted delay per metre of bump (rock) size [s/m]."""
        return max(self.bump.slope, 0.0)

    @property
    def slope_ditch(self) -> float:
        """Fitted delay per metre of ditch length [s/m]."""
        return max(self.ditch.slope, 0.0)

    def overrides(self) -> list:
        """``--set`` values for the mission file's ``[delays]`` (valid with ``--traversability`` = ``target``)."""
        return [f"delays.t_star_bump={self.t_star_bump:.6g} s", f"delays.t_star_ditch={self.t_star_ditch:.6g} s"]

    def to_dict(self) -> dict:
        return {"t_star_bump_s": self.t_star_bump, "t_star_ditch_s": self.t_star_ditch, "set": self.overrides(),
                "for_traversability": self.target, "y_star_bump_m": self.y_star_bump, "y_star_ditch_m": self.y_star_ditch,
                "slope_bump_s_per_m": self.slope_bump, "slope_ditch_s_per_m": self.slope_ditch,
                "bump": self.bump.to_dict(), "ditch": self.ditch.to_dict()}


def calibrate_delays(design, mission, settings: PhysicsSettings | None = None, fractions=DEFAULT_FRACTIONS, bump_shape: str = "rock",
                     progress=None, traversability="analytic", **kw) -> DelayCalibration:
    """Calibrate the mission's t*_bump and t*_ditch for ``design`` from measured delays.

    The delays are measured at ``fractions`` of the y* the traversal engine
    will use and fitted through the origin, t̂ = slope y; then
    t* = slope y*, so that the engine's Eq. (3.2) charge t* y / y* is
    slope y, the fitted measured delay at size y.

    Parameters
    ----------
    design : rovsim.RobotDesign
    mission : rovsim.Mission
    settings : PhysicsSettings, optional
        Default: the design's nominal speed.
    fractions : sequence of float
        Sizes measured, as fractions of the engine's y*.
    bump_shape : {"rock", "bump"}
        Shape standing for the bump class: round rocks (default; the terrain
        model's bumps are rocks, and the engine draws rocks) or the thesis's
        box bumps.
    progress : callable, optional
        Called once per crossing measured.
    traversability : {"analytic", "physics"} or Traversability
        The limits the engine will run with, hence the y* of Eq. (3.2):
        ``"analytic"`` the design's h and L; ``"physics"`` the pymunk rock
        and ditch limits at ``settings``
        (:func:`rovsim.physics.limits.physics_traversability`, the limits of
        ``--traversability physics`` at the default settings); or a
        :class:`~rovsim.sim.traversability.Traversability` already computed.
    **kw
        PhysicsSettings fields.
    """
    if bump_shape not in ("bump", "rock"):
        raise RovsimError(f"bump_shape {bump_shape!r} is not allowed; expected 'rock' or 'bump'")
    s = PhysicsSettings.from_kwargs(settings, **kw)
    if isinstance(traversability, Traversability):
        trav = traversability
    elif isinstance(traversability, str) and traversability == "analytic":
        trav = Traversability.analytic(design)
    elif isinstance(traversability, str) and traversability == "physics":
        trav = physics_traversability(design, mission, settings=s)
    else:
        raise RovsimError(f"traversability {traversability!r} is not allowed; expected 'analytic', 'physics' or a Traversability")
    mdl = rover_model(design, mission, s)
    b = measure_delays(design, mission, bump_shape, fractions=fractions, y_star=trav.rock_or_bump_limit, settings=s, model=mdl,
                       progress=progress)
    d = measure_delays(design, mission, "ditch", fractions=fractions, y_star=trav.ditch_limit, settings=s, model=mdl, progress=progress)
    return DelayCalibration(max(b.t_star, 0.0), max(d.t_star, 0.0), b, d, trav.source)
