"""The probability that a crossing fails, from the pymunk crossing model under uncertain soil and friction.

The thesis sizes a design so that it crosses bumps and ditches up to its
limits y* (App. B) on the nominal soil (Table 4.1) with the nominal
wheel-obstacle friction μ (Table E.1).  On real ground these vary.  This
module turns that variation into the per-crossing immobilisation
probability p(y) of :mod:`rovsim.sim.mission.failure_model` (``[reliability]
immobilisation = "physics"``):

1. K conditions are drawn, independently and uniformly within the stated
   bounds, with the mission's ``physics_seed`` (or any ``rng``): soil
   cohesion c ± Δc [Pa], soil friction angle φ ± Δφ [rad] and obstacle
   friction μ ± Δμ [-] (``physics_*_range`` of ``[reliability]``).
2. For each condition the largest size the design crosses, Y*_k, is found
   by :func:`rovsim.physics.limits.crossing_limit` (pymunk, cached per rover
   model on disk and in memory) on the mission with that soil and that μ;
   the design itself (its masses) is the one sized for the nominal soil.
3. A crossing of size y fails under condition k when y is above Y*_k (the
   limit finder's definition: Y*_k is the largest size below the first
   failure), so

       p(y) = #{k : Y*_k < y} / K,

   the empirical distribution function of the limits.  It is tabulated at
   u = y / y* on a uniform grid over [0, 1] (y* the traversal engine's
   limit: the crossed range) and interpolated linearly.

The per-crossing mean p̄ over the crossed sizes of the thesis's encounter
law (Eq. 2.5, density ∝ (c + y) s e^{−s y} on 0 ≤ y ≤ y*) is then a
quadrature of the table (:func:`mean_failure_probability`).  Tables are
memoised per (design, mission, shape, y*, settings, seed).

Units: sizes [m], cohesion [Pa], angles [rad].
"""

from __future__ import annotations

import dataclasses
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from rovsim.io.mission import MissionError
from rovsim.physics.limits import DEFAULT_TOL, LRU_SIZE, crossing_limit
from rovsim.physics.physics import PhysicsSettings, rover_model

__all__ = ["Conditions", "FailureTable", "sample_conditions", "crossing_failure_table", "mean_failure_probability",
           "with_crossing_failure", "clear_tables"]

#: Grid points of u = y / y* in a table.
GRID = 101
#: Obstacle shapes a table can be made for.
SHAPES = ("bump", "rock", "ditch")

_TABLES: OrderedDict = OrderedDict()


@dataclass(frozen=True)
class Conditions:
    """Soil and friction conditions drawn within the bounds (one entry per draw).

    Attributes
    ----------
    cohesion : ndarray
        Soil cohesion c [Pa].
    friction_angle : ndarray
        Soil friction angle φ [rad].
    obstacle_friction : ndarray
        Wheel-obstacle friction μ [-].
    """

    cohesion: np.ndarray
    friction_angle: np.ndarray
    obstacle_friction: np.ndarray

    def __len__(self) -> int:
        return int(self.cohesion.size)


@dataclass(frozen=True)
class FailureTable:
    """p(y) = P(a crossing of size y fails) for one design and obstacle shape.

    Attributes
    ----------
    shape : str
        ``"bump"``, ``"rock"`` or ``"ditch"``.
    y_star : float
        The engine's crossing limit y* [m]; the table covers 0 <= y <= y*.
    u : ndarray
        Grid of y / y* [-].
    p : ndarray
        P(fail) at the grid points [-], non-decreasing.
    limits : ndarray
        The crossing limits Y*_k of the K conditions, in draw order [m].
    conditions : Conditions
        The conditions drawn.
    """

    shape: str
    y_star: float
    u: np.ndarray
    p: np.ndarray
    limits: np.ndarray = field(repr=False)
    conditions: Conditions = field(repr=False)

    def probability(self, y):
        """p(y) [-] for sizes ``y`` [m], linear between the grid points; 0 outside 0 <= y <= y* (not crossed)."""
        y = np.asarray(y, float)
        inside = (y >= 0.0) & (y <= self.y_star)
        return np.where(inside, np.interp(y / self.y_star, self.u, self.p), 0.0)


def clear_tables() -> None:
    """Forget the memoised tables (the crossing limits stay cached in rovsim.physics.limits)."""
    _TABLES.clear()


def _bounds(mission):
    rel, soil, k = mission.reliability, mission.soil, mission.constants
    return ((soil.cohesion, rel.physics_cohesion_range), (soil.friction_angle, rel.physics_friction_angle_range),
            (k.obstacle_friction, rel.physics_obstacle_friction_range))


def sample_conditions(mission, n: int, rng=None) -> Conditions:
    """Draw ``n`` conditions uniformly within the mission's bounds (nominal ± ``physics_*_range``).

    Parameters
    ----------
    mission : rovsim.Mission
        Nominal soil (``soil.cohesion`` [Pa], ``soil.friction_angle`` [rad]), ``constants.obstacle_friction`` [-]
        and the half-widths of ``[reliability]``.
    n : int
        Number of conditions.
    rng : int, SeedSequence, Generator or None
        Three uniforms per condition, in the order c, φ, μ.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise MissionError("physics immobilisation", [("samples", f"{n!r} is not allowed; expected an integer >= 1")])
    gen = np.random.default_rng(rng)
    u = gen.random((int(n), 3))
    cols = [lo_hi[0] + (2.0 * u[:, i] - 1.0) * lo_hi[1] for i, lo_hi in enumerate(_bounds(mission))]
    return Conditions(np.asarray(cols[0], float), np.asarray(cols[1], float), np.asarray(cols[2], float))


def _memo_key(design, mission, shape, y_star, n, rng, tol, settings):
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        seed = ("int", int(rng))
    elif isinstance(rng, np.random.SeedSequence):
        seed = ("ss", repr(rng.entropy), tuple(rng.spawn_key))
    else:
        return None  # a Generator (or None) draws differently each time: not memoised
    key = (design, mission, shape, float(y_star), int(n), seed, float(tol), settings)
    try:
        hash(key)
    except TypeError:
        return None
    return key


def crossing_failure_table(design, mission, shape: str, y_star: float, rng=None, *, samples: int | None = None,
                           tol: float = DEFAULT_TOL, settings: PhysicsSettings | None = None, cache_dir=None) -> FailureTable:
    """Tabulate p(y) = P(the pymunk crossing of size y fails) over 0 <= y <= y* (module docstring).

    Parameters
    ----------
    design : rovsim.RobotDesign
    mission : rovsim.Mission
        Nominal soil and friction, and the bounds (``[reliability] physics_*``).
    shape : {"bump", "rock", "ditch"}
        Obstacle shape (bump height, rock diameter, ditch length).
    y_star : float
        The traversal engine's limit for this obstacle type [m] (> 0).
    rng : int, SeedSequence, Generator or None
        Stream of the condition draws (int or SeedSequence: the table is memoised).
    samples : int, optional
        Conditions K (default ``reliability.physics_samples``).
    tol : float
        Bisection tolerance of each limit [m].
    settings : PhysicsSettings, optional
        Crossing settings (its ``obstacle_friction`` is replaced by each draw's μ).
    cache_dir : str or Path, optional
        On-disk cache of the limits.

    Returns
    -------
    FailureTable
    """
    problems = []
    if shape not in SHAPES:
        problems.append(("shape", f"{shape!r} is not allowed; expected one of {', '.join(SHAPES)}"))
    if not (isinstance(y_star, (int, float, np.floating)) and np.isfinite(y_star) and y_star > 0):
        problems.append(("y_star", f"{y_star!r} is not allowed; expected a crossing limit > 0 [m]"))
    if problems:
        raise MissionError("physics immobilisation", problems)
    n = mission.reliability.physics_samples if samples is None else samples
    s = settings if settings is not None else PhysicsSettings()
    key = _memo_key(design, mission, shape, y_star, n, rng, tol, s)
    if key is not None and key in _TABLES:
        _TABLES.move_to_end(key)
        return _TABLES[key]
    from rovsim.model.evaluation import evaluate

    cond = sample_conditions(mission, n, rng)
    ev = evaluate(design, mission)  # the design as sized for the nominal soil: its masses do not change
    limits = np.empty(len(cond))
    for k in range(len(cond)):
        # the drawn soil on a mission whose own reliability section plays no part (its bounds are about the nominal)
        m_k = mission.replace(origin="physics immobilisation", reliability=type(mission.reliability)(),
                              **{"soil.cohesion": float(cond.cohesion[k]), "soil.friction_angle": float(cond.friction_angle[k])})
        s_k = dataclasses.replace(s, obstacle_friction=float(cond.obstacle_friction[k]))
        mdl = rover_model(design, m_k, s_k, evaluation=ev)
        limits[k] = crossing_limit(design, m_k, shape, tol=tol, settings=s_k, model=mdl, cache_dir=cache_dir).limit
    u = np.linspace(0.0, 1.0, GRID)
    # P(Y* < y) at each grid size: a crossing of y fails when y is above the limit (y = Y* is crossed)
    p = np.searchsorted(np.sort(limits), u * float(y_star), side="left") / len(cond)
    table = FailureTable(shape, float(y_star), u, p.astype(float), limits, cond)
    if key is not None:
        _TABLES[key] = table
        while len(_TABLES) > LRU_SIZE:
            _TABLES.popitem(last=False)
    return table


def mean_failure_probability(table: FailureTable, s: float, width: float, points: int = 20 * (GRID - 1) + 1) -> float:
    """p̄ = E[p(Y) | Y <= y*] for the crossed sizes of the thesis's encounter law [-].

    The encounter rate density of Eq. (2.5) is L (c + y) s e^{−s y}; over the
    crossed range 0 <= y <= y* the mean of the tabulated p is

        p̄ = ∫ p(y) (c + y) e^{−s y} dy / ∫ (c + y) e^{−s y} dy,

    by the trapezoidal rule on ``points`` sizes (a refinement of the table's
    grid, so every node of the piecewise-linear p is a quadrature node).

    Parameters
    ----------
    table : FailureTable
    s : float
        Size parameter of the obstacle law [1/m].
    width : float
        Path width c = C + 2 b_w [m].
    points : int
        Quadrature nodes.
    """
    y = np.linspace(0.0, table.y_star, int(points))
    w = (width + y) * np.exp(-s * y)  # Eq. (2.5) without the constant L s
    den = np.trapezoid(w, y)
    if not den > 0.0:
        return 0.0
    return float(min(max(np.trapezoid(table.probability(y) * w, y) / den, 0.0), 1.0))


def with_crossing_failure(design, mission, traversability=None, cache_dir=None):
    """``traversability`` (None: the design's own limits) with ``crossing_failure`` = (p̄ bump, p̄ ditch) set.

    The tables are made for the limits the traversal engine uses: a box bump
    up to the analytic h, a spherical rock up to the physics rock limit when
    ``traversability`` has one, and the ditch up to its ditch limit; seeded by
    ``reliability.physics_seed``, so every design sees the same conditions.
    An obstacle type that the terrain does not have gets p̄ = 0.

    Parameters
    ----------
    design : rovsim.RobotDesign
    mission : rovsim.Mission
    traversability : Traversability, optional
    cache_dir : str or Path, optional
        On-disk cache of the crossing limits.

    Returns
    -------
    Traversability
    """
    from rovsim.sim.traversability import Traversability

    trav = Traversability.analytic(design) if traversability is None else traversability
    t, seed = mission.terrain, int(mission.reliability.physics_seed)
    width = float(design.C + 2.0 * design.b_w)
    out = []
    for shape, y_star, L, s in (("bump" if trav.rock_limit is None else "rock", float(trav.rock_or_bump_limit),
                                 t.bump_L, t.bump_s), ("ditch", float(trav.ditch_limit), t.ditch_L, t.ditch_s)):
        if L <= 0.0 or y_star <= 0.0:  # nothing of this type is crossed
            out.append(0.0)
            continue
        table = crossing_failure_table(design, mission, shape, y_star, seed, cache_dir=cache_dir)
        out.append(mean_failure_probability(table, s, width))
    return dataclasses.replace(trav, crossing_failure=(out[0], out[1]))
