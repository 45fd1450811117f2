"""Parameters of one design driving on one mission's terrain, shared by both traversal modes.

Units: lengths [m], times [s], speeds [m/s], angles [rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rovsim.errors import RovsimError
from rovsim.sim.traversability import Traversability

__all__ = ["TraverseError", "LegParams", "check_traversability", "leg_params", "check_distance", "check_n", "check_point"]


class TraverseError(RovsimError):
    """Bad input to the traversal engine (the message names the field and what is allowed)."""


@dataclass(frozen=True)
class LegParams:
    """What the traversal engine needs of a design and a mission.

    Attributes
    ----------
    v : float
        Nominal speed v = 2(2h + L) (Table E.1) [m/s].
    patch : float
        Slope patch length Δ = B [m].
    width : float
        Path width C + 2 b_w [m].
    theta_up, theta_dn : float
        Steepest uphill and downhill slope crossed [rad].
    theta_cs : float
        Steepest crosshill slope the robot stands (Eq. B.3) [rad].
    bump_limit, ditch_limit : float
        y* of rocks and ditches [m].
    k_slope, t_star_bump, t_star_ditch : float
        Delay constants of Eqs. (3.5), (3.2) [-], [s], [s].
    """

    v: float
    patch: float
    width: float
    theta_up: float
    theta_dn: float
    theta_cs: float
    bump_limit: float
    ditch_limit: float
    k_slope: float
    t_star_bump: float
    t_star_ditch: float


def check_traversability(trav, design) -> Traversability:
    """The limits to use: ``trav`` validated, or the design's own when None."""
    if trav is None:
        return Traversability.analytic(design)
    if not isinstance(trav, Traversability):
        raise TraverseError(f"traversability must be a rovsim.sim.traversability.Traversability or None, not {type(trav).__name__}")
    bad = [(n, getattr(trav, n)) for n in ("theta_up", "theta_dn", "bump_limit", "ditch_limit")
           if not (np.isfinite(getattr(trav, n)) and getattr(trav, n) > 0)]
    if trav.rock_limit is not None and not (np.isfinite(trav.rock_limit) and trav.rock_limit > 0):
        bad.append(("rock_limit", trav.rock_limit))
    if bad:
        raise TraverseError("traversability: " + "; ".join(f"{n} = {v!r} must be finite and > 0" for n, v in bad))
    return trav


def crosshill_limit(design, mission) -> float:
    """Steepest stable crosshill slope of ``design``, Eq. (B.3): atan((C + b_w) / (2 z_cg)) [rad]."""
    from rovsim.model.mechanics import cog_height, crosshill_stability_limit

    z_cg, _ = cog_height(design.d_w, mission.constants.body_height, mission.model.cog_height)
    return float(crosshill_stability_limit(design.C, design.b_w, z_cg))  # Eq. (B.3)


def leg_params(design, mission, trav: Traversability) -> LegParams:
    """:class:`LegParams` of ``design`` on ``mission`` with limits ``trav``."""
    vals = design.to_array()
    if vals.ndim != 1 or not np.all(np.isfinite(vals)):
        raise TraverseError("design: every variable must be a finite scalar (one design per traverse)")
    v = float(mission.constants.velocity_factor * (2.0 * design.h + design.L))  # Table E.1: v = 2(2h + L)
    if not v > 0:
        raise TraverseError(f"design: nominal velocity v = 2(2h + L) = {v!r} m/s must be > 0")
    return LegParams(
        v=v, patch=float(design.B), width=float(design.C + 2.0 * design.b_w),
        theta_up=float(trav.theta_up), theta_dn=float(trav.theta_dn), theta_cs=crosshill_limit(design, mission),
        bump_limit=float(trav.rock_or_bump_limit), ditch_limit=float(trav.ditch_limit),
        k_slope=float(mission.delays.k_slope), t_star_bump=float(mission.delays.t_star_bump),
        t_star_ditch=float(mission.delays.t_star_ditch),
    )


def check_distance(distance) -> float:
    """A straight distance [m]: finite and > 0."""
    try:
        D = float(distance)
    except (TypeError, ValueError):
        raise TraverseError(f"distance {distance!r} must be a number of metres") from None
    if not (np.isfinite(D) and D > 0):
        raise TraverseError(f"distance {distance!r} m must be finite and > 0")
    return D


def check_n(n) -> int:
    """A number of replicates: an integer >= 1."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise TraverseError(f"n_replicates {n!r} must be an integer >= 1")
    return int(n)


def check_point(xy, name):
    """A point (x, y) [m] as a finite float array."""
    try:
        a = np.asarray(xy, dtype=float).reshape(2)
    except (TypeError, ValueError):
        raise TraverseError(f"{name} {xy!r} must be a pair of coordinates (x, y) in metres") from None
    if not np.all(np.isfinite(a)):
        raise TraverseError(f"{name} {xy!r} must be finite")
    return a


def heading_of(A, B) -> float:
    """Heading of A -> B [rad] (0 when A = B)."""
    d = np.asarray(B, float) - np.asarray(A, float)
    return math.atan2(d[1], d[0]) if np.any(d) else 0.0
