"""Slope, bump and ditch mechanics (thesis App. B) against independent truths.

The force solutions (B.14-B.16, B.25-B.27, B.35-B.37, B.48-B.50) are checked
against a direct ``numpy.linalg.solve`` of the rigid-body equilibrium of the
robot at the obstacle's threshold point.  The free-body diagrams are rebuilt
here from the geometry of App. B, in world coordinates, *without* using the
thesis's moment arms:

* the robot drives in +x; ground is y = 0; wheel radius r = d_w/2;
* CoG in the body frame: B/2 + ε ahead of the rear axle and z_cg - r above
  the axle line (z_cg is the CoG height of the level robot);
* a wheel touching an obstacle edge E is pushed along the unit normal
  n = (centre - E)/r; its traction acts along the tangent t = (n_y, -n_x)
  (forward and up), with F_T = (μ - f) R (B.13, B.24, B.34, B.47);
* the wheel on level ground has a vertical reaction and a horizontal traction;
* moments are taken about the *world origin* (not the contact point the
  thesis uses), so the check does not share the thesis's algebra.

Erratum 11 (+R2 sin α in B.22), 12 (no "+h" in B.25) and 13 (B.26 brackets)
follow from these balances; erratum 14 (the pitch uses h_d) from the ditch
geometry.  Both solutions are exact in double precision, so they must agree
to ~1e-12; we allow 1e-9 relative for the conditioning of the 4x4 systems.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from rovsim.model import mechanics as mech

RTOL = 1e-9


def cross(p, u):
    return p[0] * u[1] - p[1] * u[0]


def solve_equilibrium(forces, W, G, climb, m):
    """Solve ΣF = 0, ΣM_origin = 0 and the friction law for 4 unknown magnitudes.

    forces : dict name -> (point, unit direction) for R1, FT1, R2, FT2
    G : CoG position; W : weight [N] acting along -y
    climb : "1" or "2", the axle whose wheel is on the obstacle (friction law)
    """
    names = ["R1", "FT1", "R2", "FT2"]
    A = np.zeros((4, 4))
    b = np.zeros(4)
    for j, nm in enumerate(names):
        p, u = forces[nm]
        A[0, j] = u[0]
        A[1, j] = u[1]
        A[2, j] = cross(p, u)
    b[1] = W  # Σ F_y - W = 0
    b[2] = -cross(G, (0.0, -W))  # Σ M + M_W = 0
    A[3, names.index("FT" + climb)] = 1.0
    A[3, names.index("R" + climb)] = -m  # F_T = (μ - f) R
    # Near-singular systems (e.g. R2 -> infinity for a rear climb whose B.25
    # denominator vanishes) are skipped by the property tests via ``cond``.
    x = np.linalg.solve(A, b)
    out = dict(zip(names, x))
    out["cond"] = np.linalg.cond(A)
    return out


def edge_contact(centre, edge):
    """Normal and tangent unit vectors of a wheel touching an edge point."""
    n = np.subtract(centre, edge)
    n = n / np.hypot(*n)
    t = np.array([n[1], -n[0]])
    return n, t


def rot(theta, v):
    c, s = math.cos(theta), math.sin(theta)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


# --- the four free-body diagrams ------------------------------------------------
def fbd_bump_front(W, B, eps, z_cg, d_w, h):
    r = 0.5 * d_w
    C1 = np.array([B, r])  # front axle; the rear wheel stands at the origin
    E = np.array([B + math.sqrt(r * r - (r - h) ** 2), h])  # edge on the wheel circle
    n, t = edge_contact(C1, E)
    G = np.array([0.5 * B + eps, z_cg])
    forces = {"R1": (E, n), "FT1": (E, t), "R2": ((0.0, 0.0), (0.0, 1.0)), "FT2": ((0.0, 0.0), (1.0, 0.0))}
    return forces, G, "1", math.atan2(n[1], -n[0])


def fbd_bump_rear(W, B, eps, z_cg, d_w, h):
    r = 0.5 * d_w
    C2 = np.array([0.0, r])  # rear axle
    E = np.array([math.sqrt(r * r - (r - h) ** 2), h])
    n, t = edge_contact(C2, E)
    P1 = (B, 0.0)
    G = np.array([0.5 * B + eps, z_cg])
    forces = {"R2": (E, n), "FT2": (E, t), "R1": (P1, (0.0, 1.0)), "FT1": (P1, (1.0, 0.0))}
    return forces, G, "2", math.atan2(n[1], -n[0])


def fbd_ditch_front(W, B, eps, z_cg, d_w, L):
    """Front wheel spanning a ditch of length L, resting on both edges at y = 0."""
    r = 0.5 * d_w
    yc = math.sqrt(r * r - 0.25 * L * L)  # centre height of a wheel resting on both edges
    pitch = math.asin((r - yc) / B)  # nose down: front axle r - yc lower than the rear one
    A2 = np.array([0.0, r])  # rear axle (rear wheel on level ground at the origin)
    C1 = A2 + rot(-pitch, (B, 0.0))
    assert abs(C1[1] - yc) < 1e-12
    E = np.array([C1[0] + 0.5 * L, 0.0])  # far edge
    n, t = edge_contact(C1, E)
    G = A2 + rot(-pitch, (0.5 * B + eps, z_cg - r))
    forces = {"R1": (E, n), "FT1": (E, t), "R2": ((0.0, 0.0), (0.0, 1.0)), "FT2": ((0.0, 0.0), (1.0, 0.0))}
    return forces, G, "1", math.atan2(n[1], -n[0]), pitch, r - yc


def fbd_ditch_rear(W, B, eps, z_cg, d_w, L):
    """Rear wheel spanning the ditch; the front wheel on level ground ahead."""
    r = 0.5 * d_w
    yc = math.sqrt(r * r - 0.25 * L * L)
    pitch = math.asin((r - yc) / B)  # nose up
    C2 = np.array([0.0, yc])  # rear wheel centre
    A1 = C2 + rot(pitch, (B, 0.0))  # front axle
    assert abs(A1[1] - r) < 1e-12
    P1 = (A1[0], 0.0)
    E = np.array([0.5 * L, 0.0])  # far (forward) edge of the ditch
    n, t = edge_contact(C2, E)
    G = C2 + rot(pitch, (0.5 * B + eps, z_cg - r))
    forces = {"R2": (E, n), "FT2": (E, t), "R1": (P1, (0.0, 1.0)), "FT1": (P1, (1.0, 0.0))}
    return forces, G, "2", math.atan2(n[1], -n[0]), pitch, r - yc


def _check(got, want, alpha_got=None, alpha_want=None):
    for nm in ("R1", "FT1", "R2", "FT2"):
        g = float(getattr(got, nm))
        assert g == pytest.approx(want[nm], rel=RTOL, abs=1e-9 * abs(want["R1"]) + 1e-12), nm
    if alpha_want is not None:
        assert float(alpha_got) == pytest.approx(alpha_want, rel=1e-12, abs=1e-12)


# --- design space for the checks --------------------------------------------------
geom = dict(
    W=st.floats(10.0, 2000.0),
    B=st.floats(0.3, 2.0),
    eps_frac=st.floats(-0.45, 0.45),  # ε as a fraction of B
    d_frac=st.floats(0.2, 0.9),  # d_w as a fraction of B (wheels must not touch)
    zc_extra=st.floats(0.0, 0.5),  # CoG above the axle line [m]
    y_frac=st.floats(0.02, 0.98),  # obstacle size as a fraction of d_w
    mu=st.floats(0.2, 1.2),
    f=st.floats(0.0, 0.15),
)


def _unpack(W, B, eps_frac, d_frac, zc_extra, y_frac, mu, f):
    d_w = d_frac * B
    return W, B, eps_frac * B, 0.5 * d_w + zc_extra, d_w, y_frac * d_w, mu, f


CASES = {
    "bump_front (B.14-B.16)": (fbd_bump_front, mech.bump_front_forces),
    "bump_rear (B.25-B.27)": (fbd_bump_rear, mech.bump_rear_forces),
    "ditch_front (B.35-B.37)": (fbd_ditch_front, mech.ditch_front_forces),
    "ditch_rear (B.48-B.50)": (fbd_ditch_rear, mech.ditch_rear_forces),
}


@pytest.mark.parametrize("case", list(CASES))
@settings(max_examples=150, deadline=None)
@given(**geom)
def test_force_solutions_solve_their_balance(case, W, B, eps_frac, d_frac, zc_extra, y_frac, mu, f):
    fbd, fun = CASES[case]
    W, B, eps, z_cg, d_w, y, mu, f = _unpack(W, B, eps_frac, d_frac, zc_extra, y_frac, mu, f)
    forces, G, climb, alpha, *ditch = fbd(W, B, eps, z_cg, d_w, y)
    want = solve_equilibrium(forces, W, G, climb, mu - f)
    assume(want["cond"] < 1e7)
    got = fun(W, B, eps, z_cg, d_w, y, mu, f)
    _check(got, want, got.alpha, alpha)
    if ditch:  # erratum 14: the pitch follows from the contact height h_d
        assert float(got.pitch) == pytest.approx(ditch[0], rel=1e-12, abs=1e-15)


def test_force_solutions_for_table43(mission, table43):
    """The same four checks at the Table 4.3 design's own limits h and L."""
    d, k = table43, mission.constants
    z_cg, _ = mech.cog_height(d.d_w, k.body_height, mission.model.cog_height)
    W, mu, f = 120.0, k.obstacle_friction, k.rolling_friction
    for case, (fbd, fun) in CASES.items():
        y = d.h if case.startswith("bump") else d.L
        out = fbd(W, d.B, d.eps, z_cg, d.d_w, y)
        want = solve_equilibrium(out[0], W, out[1], out[2], mu - f)
        _check(fun(W, d.B, d.eps, z_cg, d.d_w, y, mu, f), want)


def test_printed_b25_b26_violate_the_balance(table43):
    """Errata 11-13 documented: the printed B.25 (with "+h" in the numerator) and
    B.26 (cos α + (f - μ sin α)) do not satisfy the rear-climb equilibrium; the
    free-body solution differs from them by far more than rounding."""
    d = table43
    W, mu, f, z_cg = 120.0, 0.5, 0.1, 0.3
    forces, G, climb, _ = fbd_bump_rear(W, d.B, d.eps, z_cg, d.d_w, d.h)
    want = solve_equilibrium(forces, W, G, climb, mu - f)
    x_b = 0.5 * math.sqrt(d.d_w**2 - (d.d_w - 2 * d.h) ** 2)  # B.17
    a = math.asin((d.d_w - 2 * d.h) / d.d_w)  # B.18
    m, arm = mu - f, 0.5 * d.B - x_b + d.eps  # B.28/B.29: d_cg sin β
    R2_printed = W * (d.B - x_b + d.h - arm) / ((d.B - x_b) * (m * math.cos(a) + math.sin(a)) - d.h * (math.cos(a) + (f - mu) * math.sin(a)))
    FT1_printed = want["R2"] * (math.cos(a) + (f - mu * math.sin(a)))
    assert abs(R2_printed / want["R2"] - 1) > 0.05
    assert abs(FT1_printed / want["FT1"] - 1) > 0.05
    # the corrected forms (no +h; cos α + (f - μ) sin α) are the solution
    R2_fixed = W * (d.B - x_b - arm) / ((d.B - x_b) * (m * math.cos(a) + math.sin(a)) - d.h * (math.cos(a) + (f - mu) * math.sin(a)))
    assert R2_fixed == pytest.approx(want["R2"], rel=1e-12)
    assert want["R2"] * (math.cos(a) + (f - mu) * math.sin(a)) == pytest.approx(want["FT1"], rel=1e-12)


def test_force_solutions_vectorised(table43):
    d = table43
    hs = np.array([0.02, 0.08, 0.14])
    got = mech.bump_rear_forces(100.0, d.B, d.eps, 0.3, d.d_w, hs, 0.5, 0.1)
    for i, h in enumerate(hs):
        one = mech.bump_rear_forces(100.0, d.B, d.eps, 0.3, d.d_w, float(h), 0.5, 0.1)
        assert got.R2[i] == pytest.approx(float(one.R2), rel=1e-15)


def test_flat_ground_limits_recover_static_axle_loads():
    # h -> 0: the bump contact becomes the ground below the axle (α = 90°), and
    # the reactions must be the static axle loads W(B/2 ± ε)/B.
    W, B, eps, zc, d = 100.0, 1.0, 0.1, 0.4, 0.5
    fr = mech.bump_front_forces(W, B, eps, zc, d, 0.0, 0.5, 0.1)
    assert float(fr.R1) == pytest.approx(W * (0.5 * B + eps) / B, rel=1e-12)
    assert float(fr.R2) == pytest.approx(W * (0.5 * B - eps) / B, rel=1e-12)
    rr = mech.bump_rear_forces(W, B, eps, zc, d, 0.0, 0.5, 0.1)
    assert float(rr.R2) == pytest.approx(W * (0.5 * B - eps) / B, rel=1e-12)
    assert float(rr.R1) == pytest.approx(W * (0.5 * B + eps) / B, rel=1e-12)


def test_geometry_impossible_obstacles_give_nan():
    with np.errstate(invalid="ignore"):
        assert np.isnan(float(mech.bump_front_forces(100.0, 1.0, 0.0, 0.4, 0.5, 0.6, 0.5, 0.1).R1))  # h > d_w
        assert np.isnan(float(mech.ditch_front_forces(100.0, 1.0, 0.0, 0.4, 0.5, 0.6, 0.5, 0.1).R1))  # L > d_w


# ----------------------------------------------------------------------------
# Contact geometry (B.17, B.18, B.38, B.39)
# ----------------------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(d=st.floats(0.05, 2.0), frac=st.floats(0.0, 1.0))
def test_contact_geometry_on_the_wheel_circle(d, frac):
    r, y = 0.5 * d, frac * d
    x_b, alpha = mech.bump_contact_geometry(d, y)
    # the edge (x_b, h) lies on the circle of radius r centred at (0, r)
    assert float(x_b) ** 2 + (r - y) ** 2 == pytest.approx(r * r, rel=1e-12)
    assert math.sin(float(alpha)) == pytest.approx((r - y) / r, abs=1e-12)
    alpha_d, h_d, _ = mech.ditch_contact_geometry(d, y, 10.0 * d)
    # the edges (±L/2, 0) lie on the circle centred (0, r - h_d)
    assert (0.5 * y) ** 2 + (r - float(h_d)) ** 2 == pytest.approx(r * r, rel=1e-12)
    assert math.cos(float(alpha_d)) == pytest.approx(y / d, abs=1e-12)


# ----------------------------------------------------------------------------
# Slopes (B.1-B.6)
# ----------------------------------------------------------------------------
@settings(max_examples=100, deadline=None)
@given(W=st.floats(1.0, 1e3), B=st.floats(0.2, 2.0), eps_frac=st.floats(-0.45, 0.45), z=st.floats(0.05, 1.0), th=st.floats(-1.4, 1.4))
def test_slope_axle_loads_solve_their_balance(W, B, eps_frac, z, th):
    """Eqs. (B.4), (B.5) against a 2x2 solve in the slope frame: Σ F_normal = 0
    and Σ M about the CoG = 0.  Both tractions act at ground level, so only their
    sum, W sin θ (Eq. B.6 at the limit), enters the moment."""
    eps = eps_frac * B
    a = 0.5 * B + eps  # CoG ahead of the rear contact, along the slope
    # unknowns R1 (front, at x = B) and R2 (rear, at x = 0); CoG at (a, z)
    A = np.array([[1.0, 1.0], [B - a, -a]])
    b = np.array([W * math.cos(th), -z * W * math.sin(th)])  # traction T = W sinθ at y = 0, lever -z about G
    # moment of traction about G: r = (x - a, -z), F = (T, 0) -> -(-z) T = z T; balance: (B-a)R1 - a R2 + z T = 0
    R1, R2 = np.linalg.solve(A, b)
    g1, g2 = mech.slope_axle_loads(W, B, eps, z, th)
    assert float(g1) == pytest.approx(R1, rel=1e-10, abs=1e-10 * W)
    assert float(g2) == pytest.approx(R2, rel=1e-10, abs=1e-10 * W)


@settings(max_examples=100, deadline=None)
@given(B=st.floats(0.2, 2.0), eps_frac=st.floats(-0.45, 0.45), z=st.floats(0.05, 1.0), dth=st.floats(1e-6, 0.05))
def test_front_load_vanishes_exactly_at_uphill_stability_limit(B, eps_frac, z, dth):
    """B.1 is the slope where the front reaction B.4 reaches zero (CoG over the
    rear contact); B.2 likewise for the rear reaction going downhill."""
    eps = eps_frac * B
    up = float(mech.uphill_stability_limit(B, eps, z))
    dn = float(mech.downhill_stability_limit(B, eps, z))
    R1, _ = mech.slope_axle_loads(1.0, B, eps, z, up)
    _, R2 = mech.slope_axle_loads(1.0, B, eps, z, -dn)
    assert abs(float(R1)) < 1e-12 and abs(float(R2)) < 1e-12
    assert float(mech.slope_axle_loads(1.0, B, eps, z, up - dth)[0]) > 0
    assert float(mech.slope_axle_loads(1.0, B, eps, z, up + dth)[0]) < 0
    assert float(mech.slope_axle_loads(1.0, B, eps, z, -dn + dth)[1]) > 0
    assert float(mech.slope_axle_loads(1.0, B, eps, z, -dn - dth)[1]) < 0


def test_slope_stability_limits_hand_values():
    # B = 0.8 m, ε = 0.1 m, z_cg = 0.5 m, C = 0.8 m, b_w = 0.1 m:
    # up: atan(0.5/0.5) = 45°; down: atan(0.3/0.5) = 30.963757°; cross: atan(0.9/1.0) = 41.987212°
    assert math.degrees(float(mech.uphill_stability_limit(0.8, 0.1, 0.5))) == pytest.approx(45.0, rel=1e-13)
    assert math.degrees(float(mech.downhill_stability_limit(0.8, 0.1, 0.5))) == pytest.approx(30.96375653207352, rel=1e-12)
    assert math.degrees(float(mech.crosshill_stability_limit(0.8, 0.1, 0.5))) == pytest.approx(41.98721249581666, rel=1e-12)


@settings(max_examples=100, deadline=None)
@given(B=st.floats(0.2, 2.0), eps_frac=st.floats(-0.45, 0.45), d_frac=st.floats(0.1, 0.9), zc_extra=st.floats(0.01, 1.0))
def test_bump_stability_limit_puts_cog_over_rear_axle(B, eps_frac, d_frac, zc_extra):
    """B.7-B.9: with the front wheels on a bump of height h_max (front axle raised
    by h_max, so pitch asin(h_max/B)), the CoG is directly above the rear axle."""
    eps, d_w = eps_frac * B, d_frac * B
    z_cg = 0.5 * d_w + zc_extra
    hmax = float(mech.bump_stability_limit(B, eps, z_cg, d_w, "front"))
    psi = math.asin(hmax / B)
    G = rot(psi, (0.5 * B + eps, z_cg - 0.5 * d_w))  # relative to the rear axle
    assert abs(G[0]) < 1e-12 * B
    # a lower bump leaves the CoG ahead of the rear axle (stable)
    G_low = rot(math.asin(0.9 * hmax / B), (0.5 * B + eps, z_cg - 0.5 * d_w))
    assert G_low[0] > 0


@settings(max_examples=100, deadline=None)
@given(B=st.floats(0.2, 2.0), eps_frac=st.floats(-0.45, 0.45), d_frac=st.floats(0.1, 0.9), zc_extra=st.floats(0.01, 1.0))
def test_bump_stability_rear_climb_puts_cog_over_front_axle(B, eps_frac, d_frac, zc_extra):
    """§B.2 "stable until its CoG is directly above either of its axles": with the
    rear wheels on a bump of height h (rear axle raised, nose-down pitch asin(h/B)),
    the CoG reaches the vertical of the front axle at the rear-climb limit; the
    "both" reading is the smaller of the two limits."""
    eps, d_w = eps_frac * B, d_frac * B
    z_cg = 0.5 * d_w + zc_extra
    both = float(mech.bump_stability_limit(B, eps, z_cg, d_w, "both"))
    front = float(mech.bump_stability_limit(B, eps, z_cg, d_w, "front"))
    # rear limit by geometry: vector front axle -> CoG in the body frame is (-(B/2 - eps), z_cg - d_w/2);
    # pitching nose-down by psi rotates it by -psi; the CoG is over the front axle when its x is 0.
    a2, b = 0.5 * B - eps, z_cg - 0.5 * d_w
    psi = math.atan2(a2, b)  # x = -a2 cos(psi) + b sin(psi) = 0
    rear = B * math.sin(psi)
    assert both == pytest.approx(min(front, rear), rel=1e-12)
    G = rot(-math.asin(rear / B), (-a2, b))
    assert abs(G[0]) < 1e-12 * B


def test_cog_height_readings(table43, mission):
    d, H = table43.d_w, mission.constants.body_height
    assert mech.cog_height(d, H, "axle") == pytest.approx((0.5 * d + 0.5 * H, 0.5 * d))
    assert mech.cog_height(d, H, "clearance") == pytest.approx((d + 0.5 * H, d))
    with pytest.raises(ValueError, match="cog_height"):
        mech.cog_height(d, H, "middle")
