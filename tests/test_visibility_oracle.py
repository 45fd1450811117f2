"""Self-tests of the tangent-visibility-graph oracle (tests/_visibility_oracle.py) against closed forms
and against an independent brute-force graph (sampled boundary points, all free chords)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from _visibility_oracle import segment_point_distance, shortest_path


def _side(d, R):
    """From a point at distance d of a disc's centre, the tangent to the disc and the arc on to the
    point of the disc at right angles to the line point-centre (the 'top').

    Right triangle point - tangent point - centre: tangent length sqrt(d^2 - R^2), and the tangent
    point's radius makes the angle acos(R / d) with the radius towards the point; the top is at pi/2
    from that radius, so the arc is R (pi/2 - acos(R / d)).
    """
    return math.sqrt(d * d - R * R) + R * (0.5 * math.pi - math.acos(R / d))


def test_no_discs_is_the_straight_line():
    r = shortest_path((1.0, -2.0), (7.0, 6.0), np.zeros((0, 2)), np.zeros(0))
    assert r.reachable and r.length == pytest.approx(10.0, rel=1e-12)


def test_disc_off_the_line_is_ignored():
    r = shortest_path((0.0, 0.0), (10.0, 0.0), [(5.0, 2.0)], [1.5])
    assert r.length == pytest.approx(10.0, rel=1e-12)


@pytest.mark.parametrize("d, R", [(5.0, 1.0), (3.0, 2.5), (10.0, 0.3)])
def test_one_disc_centred_on_the_segment(d, R):
    # A and B at distance d on either side of the centre, on a line through it.  By symmetry the
    # path goes over the top: tangent A -> T1 (length sqrt(d^2 - R^2)), arc T1 -> T2, tangent T2 -> B.
    # The tangent points' radii make the angle acos(R / d) with the radii towards A and towards B,
    # which are pi apart, so the arc spans pi - 2 acos(R / d):
    #     L = 2 sqrt(d^2 - R^2) + R (pi - 2 acos(R / d))     (= 2 _side(d, R))
    L = 2 * math.sqrt(d * d - R * R) + R * (math.pi - 2 * math.acos(R / d))
    assert L == pytest.approx(2 * _side(d, R), rel=1e-12)
    r = shortest_path((-d, 0.0), (d, 0.0), [(0.0, 0.0)], [R])
    assert r.reachable and r.length == pytest.approx(L, rel=1e-10)
    # off-axis copy (rotated and shifted): same length
    th = 0.7
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    o = np.array([3.0, -4.0])
    r2 = shortest_path(rot @ (-d, 0.0) + o, rot @ (d, 0.0) + o, [o], [R])
    assert r2.length == pytest.approx(L, rel=1e-10)


def test_two_separated_discs_on_the_line_are_passed_on_one_side():
    # equal discs R at (-a, 0), (a, 0), A = (-a - s, 0), B = (a + s, 0), separated (a > R).
    # Same side: _side(s) + 2a (the top common tangent, parallel to the centre line) + _side(s).
    # The S-shaped path (over the first, under the second, through the origin by point symmetry)
    # replaces 'arc to the top + a' by 'arc to the internal tangent + sqrt(a^2 - R^2)', longer by
    # a f(R / a), f(x) = x asin x + sqrt(1 - x^2) - 1, f(0) = 0, f' = asin x > 0: same side wins.
    R, a, s = 1.0, 2.5, 4.0
    same = 2 * _side(s, R) + 2 * a
    S = 2 * (math.sqrt(s * s - R * R) + R * (math.pi - math.acos(R / s) - math.acos(R / a)) + math.sqrt(a * a - R * R))
    assert same < S
    r = shortest_path((-a - s, 0.0), (a + s, 0.0), [(-a, 0.0), (a, 0.0)], [R, R])
    assert r.length == pytest.approx(same, rel=1e-10)


def test_two_separated_discs_staggered_leave_the_straight_line_free():
    r = shortest_path((0.0, 0.0), (10.0, 0.0), [(3.0, 1.01), (7.0, -1.01)], [1.0, 1.0])
    assert r.length == pytest.approx(10.0, rel=1e-12)


def test_s_shaped_path_between_staggered_discs():
    # discs R at (-a, e) and (a, -e) crossing the line; A, B on the line far out: the internal common
    # tangent through the origin (point symmetry) is the crossing.  Check against the brute force.
    c = [(-2.0, 0.6), (2.0, -0.6)]
    R = [1.0, 1.0]
    r = shortest_path((-7.0, 0.0), (7.0, 0.0), c, R)
    ub = _brute_force((-7.0, 0.0), (7.0, 0.0), c, R)
    assert r.length <= ub <= r.length * (1 + 5e-4)
    assert r.length > 14.0


def test_overlapping_discs_are_passed_round_their_union():
    # two discs of radii R1, R2, centres L apart on the line (L < R1 + R2: they overlap), A at d1
    # before the first centre, B at d2 after the second.  Over the top: tangent from A to disc 1
    # (sqrt(d1^2 - R1^2)), arc on disc 1 from the tangent point (angle pi - acos(R1 / d1)) to the
    # top external common tangent's point (normal angle phi = acos((R1 - R2) / L)), that tangent
    # (length sqrt(L^2 - (R1 - R2)^2)), arc on disc 2 from phi down to acos(R2 / d2), tangent to B.
    # The form holds when both arcs are > 0 (else a tangent from A or B to the other disc passes
    # over the first one: the taut string touches one disc only); the arcs and the tangent lie above
    # the notch where the circles cross, so outside the other disc.
    R1, R2, L, d1, d2 = 1.0, 0.9, 1.4, 5.0, 5.0
    phi = math.acos((R1 - R2) / L)
    assert math.pi - math.acos(R1 / d1) - phi > 0.1 and phi - math.acos(R2 / d2) > 0.1
    exact = (math.sqrt(d1 * d1 - R1 * R1) + R1 * (math.pi - math.acos(R1 / d1) - phi)
             + math.sqrt(L * L - (R1 - R2) ** 2) + R2 * (phi - math.acos(R2 / d2)) + math.sqrt(d2 * d2 - R2 * R2))
    c = [(0.0, 0.0), (L, 0.0)]
    r = shortest_path((-d1, 0.0), (L + d2, 0.0), c, [R1, R2])
    assert r.reachable and r.length == pytest.approx(exact, rel=1e-10)
    # the symmetric case is the planner test's formula: _side + centre distance + _side
    r = shortest_path((-5.0, 0.0), (5.0 + 1.6, 0.0), [(0.0, 0.0), (1.6, 0.0)], [0.8, 0.8])
    assert r.length == pytest.approx(2 * _side(5.0, 0.8) + 1.6, rel=1e-10)
    # and the brute force agrees on the asymmetric one
    ub = _brute_force((-d1, 0.0), (L + d2, 0.0), c, [R1, R2])
    assert exact <= ub <= exact * (1 + 5e-4)


def test_a_wall_of_overlapping_discs_across_the_corridor_leaves_no_path():
    ys = np.arange(-6.0, 6.01, 0.5)
    c = np.stack([np.full(ys.size, 5.0), ys], 1)
    rect = (-1.0, 11.0, -5.0, 5.0)
    r = shortest_path((0.0, 0.0), (10.0, 0.0), c, np.full(ys.size, 0.3), rect=rect)
    assert not r.reachable and r.length == math.inf
    # the same wall with one disc removed (a gap of 0.4 m of free centre space): through the gap
    keep = np.abs(ys - 1.0) > 1e-9
    r = shortest_path((0.0, 0.0), (10.0, 0.0), c[keep], np.full(keep.sum(), 0.3), rect=rect)
    assert r.reachable and 10.0 < r.length < 2 * math.hypot(5.0, 1.0) + 1e-9
    # without the corridor the wall can be passed round its end
    r = shortest_path((0.0, 0.0), (10.0, 0.0), c, np.full(ys.size, 0.3))
    assert r.reachable and r.length > 2 * math.hypot(5.0, 6.3) - 1e-9


def test_a_disc_crossing_a_corridor_wall_is_passed_on_its_free_side():
    # a disc centred at the corridor's top wall: the path cannot go over it, it goes under
    rect = (-1.0, 11.0, -3.0, 1.0)
    r = shortest_path((0.0, 0.0), (10.0, 0.0), [(5.0, 1.0)], [1.5], rect=rect)
    # under: A and B at distance hypot(5, 1) from the centre, symmetric: tangent + arc + tangent
    d = math.hypot(5.0, 1.0)
    below = math.atan2(1.0, 5.0)  # the radii towards A and B are this much below the horizontal, so
    # they are pi - 2 below apart round the bottom; each tangent point is acos(R / d) further round
    arc = math.pi - 2 * (math.acos(1.5 / d) + below)
    exact = 2 * math.sqrt(d * d - 1.5 ** 2) + 1.5 * arc
    assert r.length == pytest.approx(exact, rel=1e-10)
    assert r.path[:, 1].max() <= 1.0 + 1e-9


def test_a_enclosed_by_a_ring_has_no_path():
    k = np.arange(16)
    c = np.stack([2.0 * np.cos(2 * np.pi * k / 16), 2.0 * np.sin(2 * np.pi * k / 16)], 1)
    r = shortest_path((0.0, 0.0), (10.0, 0.0), c, np.full(16, 0.5))  # neighbours 0.78 m apart: overlap
    assert not r.reachable
    r = shortest_path((10.0, 0.0), (0.0, 0.0), c, np.full(16, 0.5))  # B enclosed
    assert not r.reachable
    r = shortest_path((0.0, 0.0), (10.0, 0.0), c, np.full(16, 0.38))  # gaps of 0.02 m: through one
    assert r.reachable and 10.0 < r.length < 10.1


def test_site_inside_a_disc_has_no_path():
    assert not shortest_path((0.0, 0.0), (10.0, 0.0), [(0.2, 0.0)], [0.5]).reachable


def _brute_force(A, B, centers, radii, rect=None, n=256):
    """Upper bound on the shortest length, independent of the tangent construction.

    Nodes: A, B and n points on each circle at radius R / cos(pi / n) (slightly outside, so that the
    chord between neighbours clears the disc), not inside another disc nor outside the rectangle;
    edges: every pair of nodes whose segment clears every disc (exact point-segment distance).
    Every path of this graph is feasible, so its shortest length is >= the exact one, and exceeds
    it by O(R (pi / n)^2) (chords for arcs, sampled tangent points).
    """
    c = np.asarray(centers, float).reshape(-1, 2)
    R = np.asarray(radii, float)
    a = 2 * np.pi * np.arange(n) / n
    Rout = R / math.cos(math.pi / n) * (1 + 1e-12)
    P = [np.asarray(A, float)[None], np.asarray(B, float)[None]]
    for i in range(R.size):
        P.append(c[i] + Rout[i] * np.stack([np.cos(a), np.sin(a)], 1))
    P = np.concatenate(P)
    ok = np.all(np.hypot(*(P[:, None, :] - c[None]).transpose(2, 0, 1)) >= R[None], axis=1)
    if rect is not None:
        ok &= (P[:, 0] >= rect[0]) & (P[:, 0] <= rect[1]) & (P[:, 1] >= rect[2]) & (P[:, 1] <= rect[3])
    ok[:2] = True
    P = P[ok]
    iu, ju = np.triu_indices(P.shape[0], 1)
    free = np.all(segment_point_distance(P[iu], P[ju], c) >= R[None] - 1e-12, axis=1)
    w = np.hypot(*(P[ju[free]] - P[iu[free]]).T)
    g = csr_matrix((w, (iu[free], ju[free])), shape=(P.shape[0],) * 2)
    return float(dijkstra(g, directed=False, indices=0)[1])


@pytest.mark.parametrize("seed", range(4))
def test_random_overlapping_scenes_agree_with_the_brute_force(seed):
    rng = np.random.default_rng(100 + seed)
    k = 5
    c = np.stack([rng.uniform(2.0, 8.0, k), rng.uniform(-1.5, 1.5, k)], 1)
    R = rng.uniform(0.4, 1.2, k)
    A, B = (0.0, 0.0), (10.0, 0.0)
    rect = (-1.0, 11.0, -2.5, 2.5) if seed % 2 else None
    r = shortest_path(A, B, c, R, rect=rect)
    ub = _brute_force(A, B, c, R, rect=rect, n=200)
    if not r.reachable:
        assert ub == math.inf
    else:
        assert r.length <= ub + 1e-9 and ub <= r.length * (1 + 1e-3)
