"""Quasi-static references for the contact physics: App. B limits and a force-balance LP.

Two independent quasi-static answers to "what is the largest obstacle this
design crosses", to compare with the pymunk limits of :mod:`rovsim.physics.limits`:

* :func:`app_b_limits`: the thesis's own analysis.  The largest bump height h*
  (resp. ditch length L*) for which the Table 3.2 bump margins
  (bump_front_traction, bump_rear_traction, bump_force, bump_stability,
  bump_clearance) (resp. the ditch margins) are all <= 0, for the design's own
  weight, with the rest of the design fixed.  It uses
  :mod:`rovsim.model.mechanics` (Eqs. B.7-B.54, with the errata of
  docs/thesis-notes.md) and :mod:`rovsim.model.soil` directly.
* :func:`threshold_margin` / :func:`static_limit`: the *same physics as the
  pymunk model* (its mass split and CoG, Coulomb friction μ and rolling
  resistance f·N at obstacle contacts, soil thrust and resistance at the
  current load, resistances acting at the wheel centres, the motor torque
  cap), solved as a static force balance at the threshold point of App. B
  with :func:`scipy.optimize.linprog`: the largest backward force P the rover
  can resist at its centre of mass while the climbing wheel touches only the
  obstacle.  P >= 0 means the threshold can be passed.  The soil laws are
  nonlinear in the load; they are linearised at the current soil load and the
  LP is repeated until that load converges (sequential linear programming).

Nothing here imports pymunk.  Units: SI (m, N, rad).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import linprog

__all__ = [
    "ThresholdGeometry",
    "threshold_geometry",
    "threshold_margin",
    "threshold_limit",
    "StaticLimit",
    "static_limit",
    "AppBLimits",
    "app_b_limits",
]

_PHASES = ("front", "rear")
_LP_SHAPES = ("bump", "rock", "ditch")


@dataclass(frozen=True)
class ThresholdGeometry:
    """The rover at the threshold point of one obstacle (App. B, Fig. 2.3), SI.

    ``centres`` are the front and rear wheel centres (x, z) [m]; ``pitch`` the
    chassis pitch, nose up positive [rad]; ``contacts`` a tuple of
    ``(wheel, point, normal, kind)`` with wheel 0 = front, 1 = rear, the
    terrain's outward unit normal (towards the wheel centre) and kind
    ``"soil"`` or ``"obstacle"``.  The climbing wheel touches only the
    obstacle; the other wheel stands on level soil.
    """

    centres: tuple
    pitch: float
    contacts: tuple
    cog: tuple  #: centre of mass of the whole rover (x, z) [m]


def _rotate(q, th):
    c, s = math.cos(th), math.sin(th)
    return (c * q[0] - s * q[1], s * q[0] + c * q[1])


def threshold_geometry(model, shape: str, phase: str, size: float) -> ThresholdGeometry:
    """Threshold configuration of ``model`` (a :class:`rovsim.physics.physics.RoverModel`).

    Parameters
    ----------
    model : RoverModel
    shape : {"bump", "rock", "ditch"}
        Box bump of height ``size``, round rock of diameter ``size``, or an
        infinitely deep ditch of length ``size`` [m].
    phase : {"front", "rear"}
        Which axle climbs.
    size : float
        [m]; a ditch must be shorter than the wheel diameter.
    """
    if shape not in _LP_SHAPES or phase not in _PHASES:
        raise ValueError(f"shape must be one of {_LP_SHAPES} and phase one of {_PHASES}, got {shape!r}, {phase!r}")
    r, B = model.r, model.B
    climb = 0 if phase == "front" else 1
    if shape == "bump":
        h = float(size)
        if h < r:
            xb = math.sqrt(r * r - (r - h) ** 2)  # Eq. (B.17)
            cc, p = (-xb, r), (0.0, h)
        else:  # the wheel meets the vertical face at axle height
            cc, p = (-r, r), (0.0, r)
    elif shape == "rock":
        a = 0.5 * float(size)
        rc = (a, a)
        cc = (a - 2.0 * math.sqrt(r * a), r)
        p = (rc[0] + a * (cc[0] - rc[0]) / (r + a), rc[1] + a * (cc[1] - rc[1]) / (r + a))
    else:
        L = float(size)
        if not 0.0 < L < 2.0 * r:
            raise ValueError(f"a ditch threshold needs 0 < L < d_w, got L = {L!r} m")
        hd = 0.5 * (2.0 * r - math.sqrt(4.0 * r * r - L * L))  # Eq. (B.39)
        cc, p = (0.5 * L, r - hd), (L, 0.0)
    n = ((cc[0] - p[0]) / r, (cc[1] - p[1]) / r)
    # the other wheel on level soil, B away from the climbing one
    dz = r - cc[1]
    dx = math.sqrt(B * B - dz * dz)
    oc = (cc[0] - dx, r) if phase == "front" else (cc[0] + dx, r)
    front, rear = (cc, oc) if phase == "front" else (oc, cc)
    pitch = math.atan2(front[1] - rear[1], front[0] - rear[0])  # ditches: asin(h_d/B), Eq. (B.41) with h_d (erratum 14)
    contacts = (
        (climb, p, n, "obstacle"),
        (1 - climb, (oc[0], 0.0), (0.0, 1.0), "soil"),
    )
    # centre of mass: chassis CoG in the rover frame (rear wheel centre origin), rotated by the pitch
    q = _rotate((0.5 * B + model.chassis_x, model.chassis_z - r), pitch)
    ch = (rear[0] + q[0], rear[1] + q[1])
    m = model.mass
    cog = (
        (model.m_chassis * ch[0] + model.m_axle * (front[0] + rear[0])) / m,
        (model.m_chassis * ch[1] + model.m_axle * (front[1] + rear[1])) / m,
    )
    return ThresholdGeometry((front, rear), pitch, contacts, cog)


def _cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def _slope(fn, x, h):
    return (fn(x + h) - fn(max(x - h, 0.0))) / (x + h - max(x - h, 0.0))


def threshold_margin(model, shape: str, phase: str, size: float, torque_cap=None, resistance_at: str = "centre", *, max_iter: int = 60) -> float:
    """Largest backward force at the centre of mass the rover resists at the threshold [N].

    Solves, with :func:`scipy.optimize.linprog`, the static balance of the
    whole rover at :func:`threshold_geometry`: unknown normal and friction
    forces at each contact, friction cones |F| <= μ N (obstacle) and
    |F| <= F_thrust(N) (soil), resistances f N (obstacle) and R(N) (soil)
    at the wheel centres against the rolling direction, gravity and a
    backward force P at the centre of mass; motor torque |Σ F| r <= τ_cap.
    Maximises P.  The soil laws are linearised at the current soil load and
    the LP repeated until the load converges.

    ``resistance_at="contact"`` applies the resistances at the contact points
    instead, as App. B does (Eq. B.13 nets them into the contact's traction);
    with ``model.cog_mode == "total"`` the LP then solves exactly the thesis's
    balance (Eqs. B.10-B.16, B.21-B.27, B.31-B.37, B.44-B.50).

    Returns
    -------
    float
        P* [N]; ``-inf`` if no static balance exists (the rover tips).
    """
    if resistance_at not in ("centre", "contact"):
        raise ValueError(f"resistance_at must be 'centre' or 'contact', got {resistance_at!r}")
    geo = threshold_geometry(model, shape, phase, size)
    r = model.r
    W = model.weight
    G = geo.cog
    nc = len(geo.contacts)
    nv = 2 * nc + 1  # N_k, F_k, P
    N0 = 0.5 * W
    hN = 1e-4 * W
    P = -math.inf
    for _ in range(max_iter):
        A_eq = np.zeros((3, nv))
        b_eq = np.array([0.0, W, 0.0])
        A_ub, b_ub = [], []
        for k, (wi, p, n, kind) in enumerate(geo.contacts):
            t = (n[1], -n[0])  # forward rolling tangent
            c = geo.centres[wi] if resistance_at == "centre" else p
            iN, iF = 2 * k, 2 * k + 1
            rp = (p[0] - G[0], p[1] - G[1])
            rc = (c[0] - G[0], c[1] - G[1])
            # normal force N n at p, friction F t at p
            A_eq[0, iN] += n[0]
            A_eq[1, iN] += n[1]
            A_eq[2, iN] += _cross(rp, n)
            A_eq[0, iF] += t[0]
            A_eq[1, iF] += t[1]
            A_eq[2, iF] += _cross(rp, t)
            # resistance -rho t at the wheel centre, rho = a + b N
            if kind == "obstacle":
                a, b = 0.0, model.f  # Eq. (A.14)
                row_hi, row_lo = [0.0] * nv, [0.0] * nv
                row_hi[iF], row_hi[iN] = 1.0, -model.mu
                row_lo[iF], row_lo[iN] = -1.0, -model.mu
                A_ub += [row_hi, row_lo]
                b_ub += [0.0, 0.0]
            else:
                R0, R1 = model.resistance(N0), _slope(model.resistance, N0, hN)
                T0, T1 = model.thrust(N0), _slope(model.thrust, N0, hN)
                a, b = R0 - R1 * N0, R1
                row_hi, row_lo = [0.0] * nv, [0.0] * nv
                row_hi[iF], row_hi[iN] = 1.0, -T1
                row_lo[iF], row_lo[iN] = -1.0, -T1
                A_ub += [row_hi, row_lo]
                b_ub += [T0 - T1 * N0, T0 - T1 * N0]
                soil_k = k
            A_eq[0, iN] -= b * t[0]
            A_eq[1, iN] -= b * t[1]
            A_eq[2, iN] -= b * _cross(rc, t)
            b_eq[0] += a * t[0]
            b_eq[1] += a * t[1]
            b_eq[2] += a * _cross(rc, t)
        A_eq[0, nv - 1] = -1.0  # backward test force -P x
        if torque_cap is not None:
            for wi in (0, 1):
                row = [0.0] * nv
                for k, c in enumerate(geo.contacts):
                    if c[0] == wi:
                        row[2 * k + 1] = 1.0
                A_ub += [row, [-x for x in row]]
                b_ub += [torque_cap / r, torque_cap / r]
        bounds = []
        for k in range(nc):
            bounds += [(0.0, None), (None, None)]
        bounds.append((None, None))
        cost = np.zeros(nv)
        cost[-1] = -1.0
        res = linprog(cost, A_ub=np.array(A_ub), b_ub=np.array(b_ub), A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs")
        if res.status != 0:
            return -math.inf
        N_new = float(res.x[2 * soil_k])
        P = float(res.x[-1])
        if abs(N_new - N0) <= 1e-9 * W:
            break
        N0 = N_new
    return P


def threshold_limit(model, shape: str, phase: str, torque_cap=None, tol: float = 1e-5, *, hi: float | None = None, resistance_at: str = "centre") -> float:
    """Largest size whose threshold the rover passes (P* >= 0), by bisection [m].

    The search runs over (0, hi], hi defaulting to the wheel diameter (for a
    ditch: just below it).  Returns ``hi`` if even ``hi`` passes.
    """
    d = model.d_w
    top = float(hi) if hi is not None else (d * (1.0 - 1e-9) if shape == "ditch" else d)
    lo = 1e-6 * d
    if threshold_margin(model, shape, phase, top, torque_cap, resistance_at) >= 0.0:
        return top
    if threshold_margin(model, shape, phase, lo, torque_cap, resistance_at) < 0.0:
        return 0.0
    while top - lo > tol:
        mid = 0.5 * (lo + top)
        if threshold_margin(model, shape, phase, mid, torque_cap, resistance_at) >= 0.0:
            lo = mid
        else:
            top = mid
    return lo


@dataclass(frozen=True)
class StaticLimit:
    """Quasi-static limit of the physics model for one shape, SI [m].

    ``limit`` = min of ``front``/``rear`` (the LP threshold limits),
    ``clearance`` (body bottom height, bumps and rocks), ``stability`` (CoG
    over an axle with one axle on top, bumps and rocks, after Eqs. B.7-B.9)
    and ``geometry`` (ditch shorter than the wheel diameter, Eq. B.54);
    ``binding`` names the smallest.  Entries that do not apply are ``inf``.
    """

    shape: str
    limit: float
    binding: str
    front: float
    rear: float
    clearance: float
    stability: float
    geometry: float

    def to_dict(self) -> dict:
        return asdict(self)


def static_limit(model, shape: str, torque_cap=None, tol: float = 1e-5) -> StaticLimit:
    """Quasi-static crossing limit of the physics model (see :class:`StaticLimit`)."""
    front = threshold_limit(model, shape, "front", torque_cap, tol)
    rear = threshold_limit(model, shape, "rear", torque_cap, tol)
    inf = math.inf
    if shape in ("bump", "rock"):
        clearance = model.body_bottom
        cx, cz = model.cog
        arm = cz - model.r
        up = model.B * math.sin(math.atan2(0.5 * model.B + cx, arm))  # Eq. (B.9), the model's CoG: tips backwards
        down = model.B * math.sin(math.atan2(0.5 * model.B - cx, arm))  # forwards, rear axle on top
        stability, geometry = min(up, down), inf
    else:
        clearance, stability, geometry = inf, inf, model.d_w  # Eq. (B.54)
    parts = {"front": front, "rear": rear, "clearance": clearance, "stability": stability, "geometry": geometry}
    binding = min(parts, key=parts.get)
    return StaticLimit(shape, parts[binding], binding, front, rear, clearance, stability, geometry)


# ----------------------------------------------------------------------------
# The thesis's App. B limits
# ----------------------------------------------------------------------------
BUMP_MARGINS = ("bump_front_traction", "bump_rear_traction", "bump_force", "bump_stability", "bump_clearance")
DITCH_MARGINS = ("ditch_front_traction", "ditch_rear_traction", "ditch_clearance")


@dataclass(frozen=True)
class AppBLimits:
    """Quasi-static App. B limits of a design at its own weight, SI.

    Attributes
    ----------
    h_star : float
        Largest bump height with every bump margin <= 0 [m].
    L_star : float
        Largest ditch length with every ditch margin <= 0 [m].
    h_binding, L_binding : str
        The margin that turns positive just above the limit.
    weight : float
        Weight used [N].
    """

    h_star: float
    L_star: float
    h_binding: str
    L_binding: str
    weight: float

    def to_dict(self) -> dict:
        return asdict(self)


def _axle_traction(load, design, mission):
    from rovsim.model.soil import wheel_forces

    return 2.0 * wheel_forces(0.5 * load, design.d_w, design.b_w, mission.soil, mission.constants, mission.model).drawbar_pull


def app_b_margins(design, mission, size, kind: str, weight: float) -> dict:
    """Table 3.2 bump (``kind="bump"``, size = h) or ditch (``"ditch"``, size = L) margins [N or m].

    Vectorised over ``size``; the weight is held fixed.
    """
    from rovsim.model import mechanics as mech

    k, opts = mission.constants, mission.model
    mu, f = k.obstacle_friction, k.rolling_friction
    z_cg, _ = mech.cog_height(design.d_w, k.body_height, opts.cog_height)
    y = np.asarray(size, dtype=float)
    B, eps, d_w, W = design.B, design.eps, design.d_w, weight
    with np.errstate(all="ignore"):
        if kind == "bump":
            bf = mech.bump_front_forces(W, B, eps, z_cg, d_w, y, mu, f)
            br = mech.bump_rear_forces(W, B, eps, z_cg, d_w, y, mu, f)
            return {
                "bump_front_traction": bf.FT2 - _axle_traction(bf.R2, design, mission),  # B.15
                "bump_rear_traction": br.FT1 - _axle_traction(br.R1, design, mission),  # B.26
                "bump_force": -br.R2,  # B.25
                "bump_stability": y - mech.bump_stability_limit(B, eps, z_cg, d_w),  # B.9
                "bump_clearance": y - d_w,  # B.30
            }
        df = mech.ditch_front_forces(W, B, eps, z_cg, d_w, y, mu, f)
        dr = mech.ditch_rear_forces(W, B, eps, z_cg, d_w, y, mu, f)
        return {
            "ditch_front_traction": df.FT2 - _axle_traction(df.R2, design, mission),  # B.36
            "ditch_rear_traction": dr.FT1 - _axle_traction(dr.R1, design, mission),  # B.49
            "ditch_clearance": y - d_w,  # B.54 (erratum 16)
        }


def _largest_feasible(fn, names, top, n_grid=401, tol=1e-7):
    """Largest y in (0, top] such that every margin fn(y)[name] <= 0 on (0, y]."""
    ys = np.linspace(top * 1e-4, top, n_grid)
    m = fn(ys)
    ok = np.all([np.nan_to_num(m[n], nan=np.inf) <= 0.0 for n in names], axis=0)
    if not ok[0]:
        return 0.0, min(names, key=lambda n: -np.nan_to_num(m[n][0], nan=np.inf))
    bad = np.flatnonzero(~ok)
    if bad.size == 0:
        return float(top), "none"
    lo, hi = float(ys[bad[0] - 1]), float(ys[bad[0]])
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        mm = fn(np.array([mid]))
        if all(np.nan_to_num(mm[n][0], nan=np.inf) <= 0.0 for n in names):
            lo = mid
        else:
            hi = mid
    mm = fn(np.array([hi]))
    binding = max(names, key=lambda n: np.nan_to_num(mm[n][0], nan=np.inf))
    return lo, binding


def app_b_limits(design, mission, weight: float | None = None) -> AppBLimits:
    """The thesis's quasi-static h* and L* for ``design`` at its own weight (App. B, Table 3.2).

    Parameters
    ----------
    design : rovsim.RobotDesign
    mission : rovsim.Mission
    weight : float, optional
        Robot weight [N]; default: the design's evaluated mass times gravity.
    """
    from rovsim.model.evaluation import evaluate

    if weight is None:
        weight = float(evaluate(design, mission).masses["robot"]) * mission.constants.gravity
    d_w = float(design.d_w)
    h, hb = _largest_feasible(lambda y: app_b_margins(design, mission, y, "bump", weight), BUMP_MARGINS, d_w)
    L, lb = _largest_feasible(lambda y: app_b_margins(design, mission, y, "ditch", weight), DITCH_MARGINS, d_w)
    return AppBLimits(h, L, hb, lb, float(weight))
