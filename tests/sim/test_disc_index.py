"""2D contact checks: the numpy/scipy indexes against pymunk queries and brute force.

Truths: pymunk's thick-segment query (an independent implementation), dense
sampling of the path (brute-force distance), and arc length r·|Δa|.
"""

from __future__ import annotations

import math

import numpy as np

from _pymunk_scene import PymunkDiscScene
import pytest

from rovsim.sim.map.disc_index import (
    ARC,
    DiscIndex,
    Path2D,
    discs_touching_path,
    point_arc_distance,
    point_segment_distance,
)


def _dense(path: Path2D, n=4000):
    """Points densely sampled along the path (brute-force truth for distances)."""
    out = []
    for i in range(path.n):
        f = np.linspace(0.0, 1.0, n)
        if path.kind[i] == ARC:
            a = path.a0[i] + f * (path.a1[i] - path.a0[i])
            out.append(np.stack([path.cx[i] + path.r[i] * np.cos(a), path.cy[i] + path.r[i] * np.sin(a)], 1))
        else:
            out.append(np.stack([path.x0[i] + f * (path.x1[i] - path.x0[i]), path.y0[i] + f * (path.y1[i] - path.y0[i])], 1))
    return np.concatenate(out)


def test_point_segment_distance_hand_values():
    # hand calculation: segment (0,0)-(4,0); (2,3) is 3 above its middle, (7,4) is 5 from the end (3-4-5)
    d = point_segment_distance(np.array([2.0, 7.0, -1.0]), np.array([3.0, 4.0, 0.0]), 0.0, 0.0, 4.0, 0.0)
    np.testing.assert_allclose(d, [3.0, 5.0, 1.0], rtol=0, atol=1e-15)  # exact arithmetic up to rounding
    # a degenerate segment is a point
    assert point_segment_distance(3.0, 4.0, 0.0, 0.0, 0.0, 0.0) == pytest.approx(5.0, abs=1e-15)


def test_point_arc_distance_matches_dense_sampling():
    rng = np.random.default_rng(0)
    for _ in range(20):
        cx, cy, r = rng.normal(size=2).tolist() + [rng.uniform(0.2, 2.0)]
        a0 = rng.uniform(-math.pi, math.pi)
        a1 = a0 + rng.uniform(-3.0, 3.0)
        arc = Path2D.arcs(cx, cy, r, a0, a1)
        pts = _dense(arc, 20000)
        px, py = rng.normal(scale=2.0, size=(2, 30))
        brute = np.min(np.hypot(px[:, None] - pts[None, :, 0], py[:, None] - pts[None, :, 1]), axis=1)
        got = point_arc_distance(px, py, cx, cy, r, a0, a1)
        # sampling step r|Δa|/20000 <= 3e-4 m bounds the brute-force error (chord spacing)
        np.testing.assert_allclose(got, brute, atol=3e-4 * r)
        assert np.all(got <= brute + 1e-12)  # the exact distance is never above a sampled one


def test_path_lengths_closed_form():
    p = Path2D.concat([Path2D.segments([0.0, 3.0], [0.0, 0.0], [3.0, 3.0], [0.0, 4.0]), Path2D.arcs(3.0, 6.0, 2.0, -math.pi / 2, 0.0)])
    # 3 + 4 + (π/2)·2, hand calculation
    assert p.length == pytest.approx(7.0 + math.pi, rel=1e-14)
    pts = p.points(max_step_angle=1e-3)
    poly = np.hypot(*np.diff(pts, axis=0).T).sum()
    assert poly == pytest.approx(p.length, rel=1e-6)  # chord error (δ²/24 relative) with δ = 1e-3


def _random_path(rng):
    """A connected path of segments and arcs, like a detour (each piece starts where the last ended)."""
    parts = []
    x, y = 0.0, 0.0
    for _ in range(5):
        if rng.random() < 0.5:
            x1, y1 = x + rng.uniform(0.5, 3.0), rng.uniform(-0.5, 0.5)
            parts.append(Path2D.segments(x, y, x1, y1))
        else:
            r = rng.uniform(0.2, 1.0)
            a0 = rng.uniform(0.3, math.pi - 0.3)
            cx, cy = x - r * math.cos(a0), y - r * math.sin(a0)
            arc = Path2D.arcs(cx, cy, r, a0, a0 - rng.uniform(0.3, 2.5))
            parts.append(arc)
            x1, y1 = float(arc.x1[0]), float(arc.y1[0])
        x, y = x1, y1
    return Path2D.concat(parts)


@pytest.mark.parametrize("seed", range(6))
def test_discs_touching_path_agrees_with_pymunk_and_brute_force(seed):
    rng = np.random.default_rng(seed)
    path = _random_path(rng)
    xmin, xmax, ymin, ymax = path.bounds()
    n = 400
    cx = rng.uniform(xmin.min() - 1, xmax.max() + 1, n)
    cy = rng.uniform(ymin.min() - 1, ymax.max() + 1, n)
    r = rng.exponential(0.1, n) + 0.01
    half_w = 0.2  # half footprint [m]
    R = r + half_w
    brute = np.min(np.hypot(cx[:, None] - _dense(path)[None, :, 0], cy[:, None] - _dense(path)[None, :, 1]), axis=1)
    clear = np.abs(brute - R) > 2e-3  # skip discs within the sampling/polyline error of the boundary
    ours = discs_touching_path(path, cx, cy, R, axis_y=None)
    pm = PymunkDiscScene(np.stack([cx, cy], 1), r).path_touching(path, half_width=half_w)
    assert np.array_equal(ours[clear], (brute < R)[clear])
    assert np.array_equal(ours[clear], pm[clear])
    assert ours.sum() > 5  # the scene is not trivially empty


def test_discs_touching_axis_intervals_agree_with_generic_path():
    # the on-axis interval shortcut and the generic pieces answer the same question
    rng = np.random.default_rng(4)
    path = Path2D.segments([0.0, 4.0, 9.0], [0.0, 0.0, 0.0], [3.0, 8.0, 12.0], [0.0, 0.0, 0.0])
    cx, cy = rng.uniform(-1, 13, 3000), rng.uniform(-1, 1, 3000)
    R = rng.uniform(0.05, 0.6, 3000)
    a = discs_touching_path(path, cx, cy, R, axis_y=0.0)
    b = discs_touching_path(path, cx, cy, R, axis_y=None)
    assert np.array_equal(a, b)


def test_disc_index_segments_and_pairs_agree_with_pymunk_and_brute_force():
    rng = np.random.default_rng(2)
    n = 600
    c = rng.uniform(0, 20, (n, 2))
    r = rng.exponential(0.08, n) + 0.01
    idx = DiscIndex(c, r)
    p0 = rng.uniform(0, 20, (40, 2))
    p1 = p0 + rng.normal(scale=2.0, size=(40, 2))
    half_w = 0.3
    k, i = idx.segments_touching(p0, p1, half_w)
    pk, pi = PymunkDiscScene(c, r).segments_touching(p0, p1, half_w)
    d = point_segment_distance(c[None, :, 0], c[None, :, 1], p0[:, None, 0], p0[:, None, 1], p1[:, None, 0], p1[:, None, 1])
    truth = d < r[None, :] + half_w
    near = np.abs(d - (r[None, :] + half_w)) < 1e-9
    ours = np.zeros_like(truth)
    ours[k, i] = True
    theirs = np.zeros_like(truth)
    theirs[pk, pi] = True
    assert np.array_equal(ours[~near], truth[~near])
    assert np.array_equal(theirs[~near], truth[~near])
    # overlapping pairs against all-pairs brute force
    pairs = idx.overlapping_pairs()
    dd = np.hypot(c[:, None, 0] - c[None, :, 0], c[:, None, 1] - c[None, :, 1])
    iu, ju = np.nonzero(np.triu(dd < r[:, None] + r[None, :], 1))
    assert set(map(tuple, pairs.tolist())) == set(zip(iu.tolist(), ju.tolist()))


def test_empty_inputs():
    assert discs_touching_path(Path2D.empty(), [1.0], [1.0], [1.0]).tolist() == [False]
    idx = DiscIndex(np.zeros((0, 2)), np.zeros(0))
    assert len(idx) == 0 and idx.overlapping_pairs().shape == (0, 2)
    k, i = idx.segments_touching([[0, 0]], [[1, 1]], 0.1)
    assert k.size == 0 and i.size == 0
