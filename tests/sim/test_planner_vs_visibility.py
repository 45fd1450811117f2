"""The leg planner against an exact oracle: shortest paths among keep-out discs on flat ground.

On flat ground with keep-out discs only, the minimum time is the shortest length / v, and the exact
shortest length comes from the tangent visibility graph (``tests/_visibility_oracle.py``, independent
of the planner).  On seeded random scenes (legs of 10-30 m, up to 30 discs, any heading) the planner's
driven length must lie within 1 % of the exact one (never below it: its path is feasible), its
verdict (ok / blocked) must be the oracle's, and every segment of its path must clear every disc by an
exact point-segment distance computed here.

The corridor.  The planner's grid spans t in [-ceil(w / h) h, D + ceil(w / h) h] (w: footprint width)
and |d| <= floor(W / h) h in the leg frame; the oracle is given that rectangle, so both solve the same
problem.  In the open scenes the discs keep well inside the corridor (|d| + R <= 4.2 m, W = 10 m), so
only the ends of the rectangle can matter; the blocked-verdict scenes use a 3 m corridor crossed by a
band of discs, or a ring of discs round A or B.

The sites.  A site counts as reached anywhere within ``site_radius`` and the straight approach from
the stopping point is charged as driven.  The exact comparison sets the site radius below the grid
side (only the site's own node; ``site_radius_max`` equal to it, so no growth): the path then starts
at A and ends at B.  A second run with the default options compares the total driven length,
approaches included.

Blocked verdicts are compared only on scenes where the oracle's verdict is robust: unchanged when
every keep-out radius (and the corridor's walls) moves by 0.75 h either way, i.e. no gap of free
centre space is within +-1.5 h of zero (a gap between rocks within +-1.5 h of the footprint width),
where the grid legitimately may or may not find a passage.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from _visibility_oracle import shortest_path
from rovsim.io.mission import MISSIONS_DIR, load_mission
from rovsim.model.robot import named_design
from rovsim.sim.leg_params import check_traversability, leg_params
from rovsim.sim.map import path_planner as pl

TOL = 0.01  # planner length / exact length - 1
N_OPEN = 20
SITE_R = 1e-3  # < h: the site's node only


@pytest.fixture(scope="module")
def params(mission, table43):
    return leg_params(table43, mission, check_traversability(None, table43))


def _exact_options(W):
    return pl.PlannerOptions(corridor=W, site_radius=SITE_R, site_radius_max=SITE_R)


def _clear_sites(D, c, R, margin=0.3):
    """Drop the discs within ``margin`` of A = (0, 0) or B = (D, 0) (leg frame)."""
    ok = (np.hypot(c[:, 0], c[:, 1]) > R + margin) & (np.hypot(c[:, 0] - D, c[:, 1]) > R + margin)
    return c[ok], R[ok]


def _open_scene(seed):
    """Leg frame: D, corridor W, centres (n, 2), keep-out radii (n,)."""
    rng = np.random.default_rng(seed)
    D = rng.uniform(10.0, 30.0)
    n = int(rng.integers(5, 31))
    c = np.stack([rng.uniform(1.0, D - 1.0, n), rng.uniform(-3.0, 3.0, n)], 1)
    R = rng.uniform(0.4, 1.2, n)
    return (D, 10.0) + _clear_sites(D, c, R)


def _band_scene(rng):
    """A band of 30 discs across a 3 m corridor halfway along the leg: blocked or not."""
    W = 3.0
    D = rng.uniform(10.0, 30.0)
    n = 30
    c = np.stack([rng.uniform(D / 2 - 1.5, D / 2 + 1.5, n), rng.uniform(-W - 0.5, W + 0.5, n)], 1)
    R = rng.uniform(0.45, 0.9, n)
    return (D, W) + _clear_sites(D, c, R)


def _ring_scene(rng):
    """A jittered ring of discs round A or B (corridor 10 m): enclosed or not."""
    D = rng.uniform(10.0, 30.0)
    n = int(rng.integers(14, 25))
    at = float(rng.integers(2)) * D
    rho = rng.uniform(1.5, 2.5)
    a = 2 * np.pi * (np.arange(n) + rng.uniform(-0.3, 0.3, n)) / n
    rr = rho + rng.uniform(-0.2, 0.2, n)
    c = np.stack([at + rr * np.cos(a), rr * np.sin(a)], 1)
    R = np.clip(rng.uniform(0.45, 1.0, n) * 2 * rho * math.sin(math.pi / n), 0.35, 1.2)
    return (D, 10.0) + _clear_sites(D, c, R)


def _to_world(seed, D, c):
    """A random heading and origin: world A, B and centres of the leg-frame scene."""
    rng = np.random.default_rng(10_000 + seed)
    th = rng.uniform(-math.pi, math.pi)
    o = rng.uniform(-50.0, 50.0, 2)
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    return o, o + rot @ np.array([D, 0.0]), c @ rot.T + o


def _rect(p, D, W, h, shrink=0.0):
    """The planner's grid rectangle in the leg frame (t0, t1, d0, d1), moved inwards by ``shrink``."""
    back = math.ceil(p.width / h - 1e-9) * h
    J = math.floor(W / h + 1e-9)
    return (-back + shrink, D + back - shrink, -J * h + shrink, J * h - shrink)


def _seg_point_dist(P, Q, C):
    """Exact distance of each point C[k] to each segment P[i] Q[i]: (n_seg, n_points)."""
    out = np.empty((len(P), len(C)))
    for i, (p0, p1) in enumerate(zip(P, Q)):
        d = p1 - p0
        L2 = float(d @ d)
        for k, ck in enumerate(C):
            s = 0.0 if L2 == 0.0 else min(1.0, max(0.0, float((ck - p0) @ d) / L2))
            out[i, k] = math.hypot(*(ck - (p0 + s * d)))
    return out


def _check_feasible(points, cw, R):
    """Every segment of the planned path clears every keep-out disc (exact, to rounding)."""
    if len(R) == 0 or len(points) < 2:
        return
    dist = _seg_point_dist(points[:-1], points[1:], cw)
    worst = float((dist - R[None, :]).min())
    assert worst >= -1e-9, f"a segment enters a keep-out disc by {-worst:.3g} m"


def _driven(plan, A, B):
    """The planner's driven length: its path plus the straight approaches from and to the sites."""
    P = plan.points
    return float(np.hypot(*np.diff(P, axis=0).T).sum() + math.hypot(*(P[0] - A)) + math.hypot(*(P[-1] - B)))


def _compare(p, seed, D, W, c, R, opts):
    A, B, cw = _to_world(seed, D, c)
    plan = pl.plan_on_discs(p, A, B, cw, R, opts)
    exact = shortest_path((0.0, 0.0), (D, 0.0), c, R, rect=_rect(p, D, W, plan.resolution))
    return A, B, cw, plan, exact


# Scenes on which the planner is more than 1 % longer than the exact shortest path: none found
# (seeds 0-19; ratios 1.0000-1.0062).  Such a case would be listed here as
# seed: "cause (grid side / string pulling / site radius)" and marked xfail(strict=True).
KNOWN_LONG: dict[int, str] = {}


@pytest.mark.parametrize("seed", [pytest.param(s, marks=pytest.mark.xfail(strict=True, reason=KNOWN_LONG[s]))
                                  if s in KNOWN_LONG else s for s in range(N_OPEN)])
def test_open_scene_length_within_1_percent_of_the_exact_shortest(params, seed):
    D, W, c, R = _open_scene(seed)
    A, B, cw, plan, exact = _compare(params, seed, D, W, c, R, _exact_options(W))
    assert exact.reachable
    assert plan.status == "ok"
    assert np.allclose(plan.points[0], A) and np.allclose(plan.points[-1], B)
    _check_feasible(plan.points, cw, R)
    L = _driven(plan, A, B)
    assert L >= exact.length * (1 - 1e-9), (L, exact.length)  # feasible, so never shorter
    assert L / exact.length - 1 <= TOL, f"seed {seed}: planner / exact = {L / exact.length:.5f}"
    # time is length / v on flat ground with keep-out discs only
    assert L / params.v == pytest.approx(exact.length / params.v, rel=TOL)


def test_open_scenes_with_the_default_site_radius_total_driven_length(params):
    # the default options (site radius 2 m, growing to 8 m): compare the total driven length, the
    # straight approaches included (charged as driven); A and B are free here, so the planner
    # prefers the sites themselves (the search charges an approach twice its length)
    ratios = []
    for seed in range(N_OPEN):
        if seed in KNOWN_LONG:
            continue
        D, W, c, R = _open_scene(seed)
        A, B, cw, plan, exact = _compare(params, seed, D, W, c, R, pl.PlannerOptions(corridor=W))
        assert plan.status == "ok"
        _check_feasible(plan.points, cw, R)
        ratios.append(_driven(plan, A, B) / exact.length)
    ratios = np.array(ratios)
    assert ratios.min() >= 1 - 1e-9 and ratios.max() <= 1 + TOL, ratios


def _robust_scenes(make, p, count, seed0, max_tries=80):
    """The first ``count`` scenes from ``make`` (seeds seed0, seed0 + 1, ...) whose oracle verdict is
    robust: the same with every radius (and the corridor walls) moved 0.75 h in and out."""
    out = []
    for s in range(seed0, seed0 + max_tries):
        D, W, c, R = make(np.random.default_rng(s))
        h = pl.LegPlanner.grid_side(p, pl.LegFrame((0.0, 0.0), (D, 0.0)), _exact_options(W))
        res = [shortest_path((0.0, 0.0), (D, 0.0), c, R + dl, rect=_rect(p, D, W, h, dl)) for dl in (-0.75 * h, 0.0, 0.75 * h)]
        if len({r.reachable for r in res}) == 1:
            out.append((s, D, W, c, R, res[1]))
            if len(out) == count:
                break
    return out


# The verdict scenes are chosen at collection (the choice needs the grid side, hence the design's
# footprint): the Table 4.3 design on the Viking Lander 1 mission, as the ``params`` fixture.
_P = leg_params(named_design("thesis-table-4.3"), load_mission(MISSIONS_DIR / "mars_viking1.toml"),
                check_traversability(None, named_design("thesis-table-4.3")))
_VERDICT = {"band": _robust_scenes(_band_scene, _P, 10, 0), "ring": _robust_scenes(_ring_scene, _P, 10, 1000)}

# Robust-verdict scenes that are reachable but on which the planner is more than 1 % longer than the
# exact path (diagnosed with the scripts' numbers in the reasons; the tolerance is not loosened).
KNOWN_LONG_VERDICT = {
    ("ring", 1012): "grid side: the exact path threads a gap of 0.13 h (1 cm) of free centre space between two "
                    "ring discs, below what a grid of side h = 7.9 cm resolves; the planner takes the next gap "
                    "(1.66 h) round the ring, 4.6 % longer; the exact length with every radius + 0.5 h is "
                    "1.047 x, above the planner's 1.046 x, and at h / 4 the planner is within 0.9 %",
}


@pytest.mark.parametrize("kind", ["band", "ring"])
def test_blocked_verdict_is_the_oracles_on_robust_scenes(params, kind):
    assert params == _P
    scenes = _VERDICT[kind]
    assert len(scenes) == 10
    verdicts = []
    for s, D, W, c, R, exact in scenes:
        A, B, cw = _to_world(s, D, c)
        plan = pl.plan_on_discs(params, A, B, cw, R, _exact_options(W))
        verdicts.append(exact.reachable)
        assert plan.status == ("ok" if exact.reachable else "blocked"), f"seed {s}: oracle reachable = {exact.reachable}"
        if exact.reachable:
            _check_feasible(plan.points, cw, R)
            assert _driven(plan, A, B) >= exact.length * (1 - 1e-9)
        elif kind == "band":
            assert plan.blocked.reason == "corridor"
        else:
            assert plan.blocked.reason in ("start", "goal")
    assert any(verdicts) and not all(verdicts)  # both verdicts are exercised


_REACHABLE = [(k, s) for k in _VERDICT for (s, *_, e) in _VERDICT[k] if e.reachable]


@pytest.mark.parametrize("kind, seed", [
    pytest.param(k, s, marks=pytest.mark.xfail(strict=True, reason=KNOWN_LONG_VERDICT[(k, s)]))
    if (k, s) in KNOWN_LONG_VERDICT else (k, s) for k, s in _REACHABLE], ids=[f"{k}-{s}" for k, s in _REACHABLE])
def test_robust_scene_length_within_1_percent_of_the_exact_shortest(params, kind, seed):
    (D, W, c, R, exact), = [sc[1:] for sc in _VERDICT[kind] if sc[0] == seed]
    A, B, cw = _to_world(seed, D, c)
    plan = pl.plan_on_discs(params, A, B, cw, R, _exact_options(W))
    assert plan.status == "ok"
    ratio = _driven(plan, A, B) / exact.length
    assert ratio - 1 <= TOL, f"{kind} seed {seed}: planner / exact = {ratio:.5f}"
