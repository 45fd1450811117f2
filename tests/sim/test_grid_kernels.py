"""Compiled planner kernels and the planner's map reading against plain-numpy reference implementations.

The references are brute force (every disc against every segment, every
point against every stop) and share no code with the kernels, so a kernel
that drops a candidate (a bucket edge, a clipped range) or changes a
comparison fails here.
"""

from __future__ import annotations

import numpy as np
import pytest

from rovsim.sim.map import grid_kernels as gs
from rovsim.sim.map.counting_sort import counting_sort


def _brute_clear(p0, p1, c, R):
    """True when segment p0-p1 keeps a distance >= R from every centre c (exact point-segment distance)."""
    s = p1 - p0
    den = float(s @ s)
    q = c - p0
    f = np.clip((q @ s) / den, 0.0, 1.0) if den > 0 else np.zeros(len(c))
    r = q - f[:, None] * s
    return bool(np.all((r * r).sum(axis=1) >= R * R))


@pytest.mark.parametrize("seed", range(6))
def test_fat_buckets_decide_every_segment_as_brute_force(seed):
    # random discs of mixed sizes in a 6 m x 3 m box and short and long random segments
    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 60))
    t = rng.uniform(-1.0, 5.0, n)
    d = rng.uniform(-1.5, 1.5, n)
    R = rng.exponential(0.15, n) + 0.01
    side = float(rng.choice([0.05, 0.2, 0.7]))
    fat = gs.bucket_fat_discs(t, d, R, side)
    c = np.stack([t, d], axis=1)
    n_blocked = 0
    for _ in range(400):
        p0 = rng.uniform([-1.5, -2.0], [5.5, 2.0])
        p1 = p0 + rng.normal(0.0, float(rng.choice([0.05, 0.3, 2.0])), 2)
        want = _brute_clear(p0, p1, c, R) if n else True
        got = gs.segment_clear_fat(p0[0], p0[1], p1[0], p1[1], fat)
        assert got == want, (p0, p1)
        n_blocked += not want
    assert n == 0 or n_blocked > 0  # the scenes do exercise blocked segments


def test_fat_buckets_list_each_disc_in_every_bucket_its_square_overlaps():
    # 0.2 m buckets from t0 = min(t - R) - 0.2 = -0.25, d0 = min(d - R) - 0.2 = -0.45 (set by disc 2).
    # disc 0, (0.5, 0.5) R 0.24: square [0.26, 0.74]^2 -> t buckets 2..4, d buckets 3..5: 9 buckets;
    # disc 1, (3, 0) R 0.1: t [2.9, 3.1] -> (2.9 + 0.25) / 0.2 = 15.75 .. 16.75: 15..16; d [-0.1, 0.1] -> 1..2: 4;
    # disc 2, (0, -0.2) R 0.05: its square starts on a bucket edge; the slack adds the bucket before: 2 x 2 = 4.
    t, d, R = np.array([0.5, 3.0, 0.0]), np.array([0.5, 0.0, -0.2]), np.array([0.24, 0.1, 0.05])
    fat = gs.bucket_fat_discs(t, d, R, 0.2)
    start, items = fat.start, fat.items
    assert fat.x0 == pytest.approx(-0.25, abs=1e-15) and fat.y0 == pytest.approx(-0.45, abs=1e-15)
    nbd = fat.ny
    lists = [set(items[start[b]:start[b + 1]].tolist()) for b in range(start.size - 1)]
    holding = {k: sorted((b // nbd, b % nbd) for b, s in enumerate(lists) if k in s) for k in range(3)}
    assert holding[0] == [(i, j) for i in (2, 3, 4) for j in (3, 4, 5)]
    assert holding[1] == [(i, j) for i in (15, 16) for j in (1, 2)]
    assert holding[2] == [(i, j) for i in (0, 1) for j in (0, 1)]
    assert start[-1] == 9 + 4 + 4


def test_fat_buckets_of_no_discs_clear_every_segment():
    fat = gs.bucket_fat_discs(np.zeros(0), np.zeros(0), np.zeros(0), 0.3)
    assert gs.segment_clear_fat(0.0, 0.0, 5.0, 1.0, fat)


@pytest.mark.parametrize("seed", range(3))
def test_ball_cover_accepts_only_moves_that_clear_every_disc(seed):
    # clearances by brute force (min over discs of distance - R, capped at 2.5 h) on a 30 x 20 grid;
    # every move the ball-cover test accepts must keep its distance >= R from every disc (brute force),
    # and the test must accept a good share of the moves whose end balls alone do not cover them
    rng = np.random.default_rng(seed)
    h, ni, nj = 0.1, 30, 20
    n = 25
    t, d = rng.uniform(-0.5, 3.5, n), rng.uniform(-0.5, 2.5, n)
    R = rng.uniform(0.05, 0.4, n)
    ti, dj = np.meshgrid(h * np.arange(ni), h * np.arange(nj), indexing="ij")
    clr = np.minimum((np.hypot(ti[..., None] - t, dj[..., None] - d) - R).min(axis=-1), 2.5 * h)
    cover, ncover = gs.cover_table(h)
    c = np.stack([t, d], axis=1)
    tried = accepted = 0
    for i in range(ni):
        for j in range(nj):
            if clr[i, j] <= 0:
                continue
            for k, (di, dj_) in enumerate(gs.DIRS):
                i2, j2 = i + di, j + dj_
                if not (0 <= i2 < ni and 0 <= j2 < nj) or clr[i2, j2] <= 0:
                    continue
                ln = gs.DIR_LEN[k] * h
                if clr[i, j] + clr[i2, j2] > ln:
                    continue
                tried += 1
                if gs.ball_cover(clr, i, j, k, clr[i, j], clr[i2, j2], ln, cover, ncover):
                    accepted += 1
                    assert _brute_clear(np.array([i * h, j * h]), np.array([i2 * h, j2 * h]), c, R), (i, j, k)
    assert tried > 200 and 0.2 < accepted / tried < 1.0


def test_cover_table_lists_nodes_between_the_ends_of_each_move():
    # (1, 0): the four nodes beside it, offset 1 from its line; (3, 2): nodes of its box nearest the line,
    # (1, 1) and (2, 1) at 1/sqrt(13) grid units (e² = 1/13), projections 5/sqrt(13) and 8/sqrt(13)
    tab, cnt = gs.cover_table(2.0)
    assert cnt[0] == 4 and sorted(map(tuple, tab[0, :, :2].tolist())) == [(0, -1), (0, 1), (1, -1), (1, 1)]
    assert np.allclose(tab[0, :, 3], 4.0)  # e = 1 grid unit = 2 m
    k = 24
    assert tuple(gs.DIRS[k]) == (3, 2)
    got = {tuple(r[:2]): r[2:] for r in tab[k, :2].tolist()}
    assert set(got) == {(1.0, 1.0), (2.0, 1.0)}
    assert np.allclose(got[(1.0, 1.0)], [2.0 * 5 / np.sqrt(13), 4.0 / 13])
    assert np.allclose(got[(2.0, 1.0)], [2.0 * 8 / np.sqrt(13), 4.0 / 13])


@pytest.mark.parametrize("seed", range(3))
def test_box_allows_only_moves_whose_cells_all_allow_their_heading(seed):
    # truth: the move sampled every 1/200 of its length, each sample's cell judged by numpy with the
    # move's own heading; a move the box test accepts must pass at every sample, and the test must
    # accept a good share of the moves that cross a cell boundary
    rng = np.random.default_rng(seed)
    nx, ny, a = 6, 5, 1.0
    g = rng.normal(0.0, 0.35, (nx, ny, 2))
    phi = rng.uniform(0, 2 * np.pi)
    ang = np.arctan2(gs.DIRS[:, 1], gs.DIRS[:, 0]) + phi
    ux, uy = np.cos(ang), np.sin(ang)
    up, dn, cs = 0.35, 0.3, 0.4
    m = gs.SLOPE_MARGIN
    masks = np.stack([gs.slope_masks(g, ux, uy, up, dn, cs), gs.slope_masks(g, ux, uy, up - m, dn - m, cs - m)])
    tried = accepted = 0
    f = np.linspace(0.0, 1.0, 201)
    for _ in range(3000):
        k = int(rng.integers(32))
        p0 = rng.uniform([0.0, 0.0], [nx * a, ny * a])
        p1 = p0 + rng.uniform(0.05, 0.45) * np.array([ux[k], uy[k]])
        pc, qc = np.floor(p0 / a).astype(int), np.floor(p1 / a).astype(int)
        if (pc == qc).all() or not (0 <= qc[0] < nx and 0 <= qc[1] < ny):
            continue
        tried += 1
        if gs.box_allows(masks, pc[0], pc[1], qc[0], qc[1], k):
            accepted += 1
            pts = p0 + f[:, None] * (p1 - p0)
            c = np.floor(pts / a).astype(int)
            u = (p1 - p0) / np.hypot(*(p1 - p0))
            gg = g[c[:, 0], c[:, 1]]
            pitch = gg @ u
            roll = np.abs(gg[:, 0] * u[1] - gg[:, 1] * u[0])
            assert np.all((pitch <= up) & (pitch >= -dn) & (roll <= cs)), (p0, p1, k)
    assert tried > 500 and 0.1 < accepted / tried < 0.9


@pytest.mark.parametrize("seed", range(4))
def test_stamps_equal_brute_force_over_every_node(seed):
    # reference: every node against every disc in numpy, with the kernels' own formulas (x = t0 + i h - t,
    # c = sqrt(x² + y²) - R, capped; density summed disc by disc in order), so equality is exact
    rng = np.random.default_rng(seed)
    h, ni, nj = 0.08, 60, 45
    t0, d0 = 3.0 * h, -20.0 * h
    n = 40
    t, d = rng.uniform(t0 - 0.5, t0 + ni * h + 0.5, n), rng.uniform(d0 - 0.5, d0 + nj * h + 0.5, n)
    R = rng.exponential(0.2, n) + 0.02
    t[:3], d[:3], R[:3] = t0 + 10 * h, d0 + 10 * h, 4 * h  # discs centred on nodes: nodes exactly at R
    dens = rng.uniform(0.1, 2.0, n)
    x, y = _offsets(t0, d0, h, ni, nj, t, d)
    want_g = np.zeros((ni, nj))
    for k in range(n):
        want_g += np.where(x[..., k] ** 2 + y[..., k] ** 2 < R[k] ** 2, dens[k], 0.0)
    clr, gam, cap = _stamp_and_compare(t0, d0, h, (ni, nj), (t, d, R, dens), want_g)
    assert (clr <= 0).any() and (clr == cap).any() and (gam > 0).any()


def _offsets(t0, d0, h, ni, nj, t, d):
    """Node-minus-centre offsets x, y (ni, nj, n) [m], with the kernels' formula x = t0 + i h - t."""
    return (t0 + np.arange(ni) * h)[:, None, None] - t, (d0 + np.arange(nj) * h)[None, :, None] - d


def _stamp_and_compare(t0, d0, h, shape, discs, want_g):
    """Run both stamping kernels on discs (t, d, R, density); assert the clearance (brute force here) and the cost
    equal the references exactly; return (clr, gam, cap)."""
    t, d, R, dens = discs
    x, y = _offsets(t0, d0, h, shape[0], shape[1], t, d)
    cap = 2.5 * h
    want_c = np.minimum(np.min(np.sqrt(x * x + y * y) - R, axis=-1), cap)
    clr = np.full(shape, cap)
    gs.stamp_clearance(clr, t0, d0, h, t, d, R, cap)
    gam = np.zeros(shape)
    gs.stamp_cost(gam, t0, d0, h, t, d, R, dens)
    assert np.array_equal(clr, want_c)
    assert np.array_equal(gam, want_g)
    return clr, gam, cap


@pytest.mark.parametrize("seed", range(6))
def test_stamps_equal_brute_force_for_disc_edges_through_nodes(seed):
    # discs whose edge passes (up to rounding) exactly through a node: R is the kernels' own distance
    # from the centre to a random node, and 3-4-5 discs (R = 5h about a node, nodes at (3h, 4h) on the
    # edge); the span ends of stamp_cost are decided right at the x² + y² < R² boundary.  Reference:
    # every node tested against every disc (numpy, the kernels' formulas, discs added in order); a
    # disc's cost covers the nodes of its box [ceil((t - R - t0)/h), floor((t + R - t0)/h)] (same in d),
    # which can drop a node a rounding error inside the edge, so the reference applies that box too
    rng = np.random.default_rng(100 + seed)
    h, ni, nj = float(rng.uniform(0.05, 0.15)), 70, 53
    t0, d0 = float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3))
    n = 300
    t = rng.uniform(t0 - 0.5, t0 + ni * h + 0.5, n)
    d = rng.uniform(d0 - 0.5, d0 + nj * h + 0.5, n)
    ii, jj = rng.integers(0, ni, n), rng.integers(0, nj, n)
    R = np.hypot(t0 + ii * h - t, d0 + jj * h - d)  # edge through node (ii, jj)
    m = n // 4  # centred on nodes, R = 5 h: the edge runs through the nodes at (±3, ±4) and (±4, ±3)
    ci, cj = rng.integers(0, ni, m), rng.integers(0, nj, m)
    t[:m], d[:m] = t0 + ci * h, d0 + cj * h
    R[:m] = 5 * h
    R[m:2 * m] = np.nextafter(R[m:2 * m], np.inf)  # a hair either side of the node
    R[2 * m:3 * m] = np.nextafter(R[2 * m:3 * m], 0.0)
    dens = rng.uniform(0.1, 2.0, n)
    x, y = _offsets(t0, d0, h, ni, nj, t, d)
    i, j = np.arange(ni)[:, None], np.arange(nj)[None, :]
    want_g = np.zeros((ni, nj))
    for k in range(n):
        box = ((i >= np.ceil((t[k] - R[k] - t0) / h)) & (i <= np.floor((t[k] + R[k] - t0) / h))
               & (j >= np.ceil((d[k] - R[k] - d0) / h)) & (j <= np.floor((d[k] + R[k] - d0) / h)))
        want_g += np.where(box & (x[..., k] ** 2 + y[..., k] ** 2 < R[k] ** 2), dens[k], 0.0)
    _stamp_and_compare(t0, d0, h, (ni, nj), (t, d, R, dens), want_g)
    on_edge = (x * x + y * y == R * R).sum()
    assert on_edge > 0  # some nodes sit exactly on an edge (the strict test keeps them out)


@pytest.mark.parametrize("seed", range(4))
def test_bucket_discs_order_is_a_stable_argsort_of_the_bucket_numbers(seed):
    # reference: numpy's stable argsort of the bucket numbers and the first position of each bucket
    # (searchsorted); centres on a coarse lattice put many discs in one bucket (ties keep input order)
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 400))
    x = np.round(rng.uniform(-3.0, 7.0, n), 1)
    y = np.round(rng.uniform(-2.0, 2.0, n), 1)
    bk = gs.bucket_discs(x, y, np.full(n, 0.1), 0.5)
    start, order = bk.start, bk.items
    x0, y0, side, nbx, nby = bk.x0, bk.y0, bk.side, bk.nx, bk.ny
    b = ((x - x0) // side).astype(np.int64) * int(nby) + ((y - y0) // side).astype(np.int64)
    want = np.argsort(b, kind="stable")
    assert np.array_equal(order, want)
    assert np.array_equal(start, np.searchsorted(b[want], np.arange(int(nbx * nby) + 1)))
    assert (np.diff(start) > 1).any()  # buckets holding several discs


@pytest.mark.parametrize("seed", range(4))
def test_counting_sort_is_numpys_stable_argsort(seed):
    # reference: np.argsort(kind="stable") and the first position of each key (searchsorted); few
    # distinct keys, so most keys repeat (ties keep input order), some keys absent
    rng = np.random.default_rng(seed)
    nb = int(rng.integers(1, 30))
    b = rng.integers(0, nb, int(rng.integers(0, 3000)))
    start, order = counting_sort(b, nb)
    want = np.argsort(b, kind="stable")
    assert np.array_equal(order, want)
    assert np.array_equal(start, np.searchsorted(b[want], np.arange(nb + 1)))


@pytest.mark.parametrize("seed", range(4))
def test_slope_masks_set_the_bits_of_the_allowed_headings_as_numpy(seed):
    # reference: the (cells x headings) table of pitch g·u and roll |g x u| against the limits, bits summed
    rng = np.random.default_rng(seed)
    g = rng.normal(0.0, 0.45, (int(rng.integers(1, 9)), int(rng.integers(1, 9)), 2))
    ang = np.arctan2(gs.DIRS[:, 1], gs.DIRS[:, 0]) + rng.uniform(0, 2 * np.pi)
    ux, uy = np.cos(ang), np.sin(ang)
    up, dn, cs = 0.4, 0.3, 0.5
    gg = g.reshape(-1, 2)
    pitch = gg[:, :1] * ux + gg[:, 1:] * uy
    roll = np.abs(gg[:, :1] * uy - gg[:, 1:] * ux)
    ok = (pitch <= up) & (pitch >= -dn) & (roll <= cs)
    want = (ok.astype(np.uint64) * (np.uint64(1) << np.arange(32, dtype=np.uint64))).sum(axis=1).reshape(g.shape[:2])
    got = gs.slope_masks(g, ux, uy, up, dn, cs)
    assert got.dtype == np.uint32 and np.array_equal(got.astype(np.uint64), want)
    assert 0 < ok.mean() < 1  # some headings allowed, some forbidden
    # a flat cell allows every heading
    assert gs.slope_masks(np.zeros((1, 1, 2)), ux, uy, up, dn, cs)[0, 0] == 0xFFFFFFFF


@pytest.mark.parametrize("heading", [0.0, 0.7, 3.0, -2.4])
def test_node_cells_are_the_cells_of_the_nodes_world_points(heading):
    # reference: node (i, j) at t = t0 + h i, d = d0 + h j, to the world with numpy, floor(x / a) - cx0
    t0, d0, h, ni, nj, a = 12.3, -3.1, 0.083, 40, 31, 1.27
    ax, ay, ex, ey = 5.0, -7.0, np.cos(heading), np.sin(heading)
    t = t0 + h * np.arange(ni)[:, None]
    d = d0 + h * np.arange(nj)[None, :]
    x, y = ax + t * ex - d * ey, ay + t * ey + d * ex
    cx0, cy0 = int(np.floor(x.min() / a)) - 1, int(np.floor(y.min() / a)) - 1
    got = gs.node_cells(t0, d0, h, ni, nj, gs.CellFrame(ax, ay, float(ex), float(ey), a, cx0, cy0))
    want = np.stack([np.floor(x / a).astype(np.int32) - cx0, np.floor(y / a).astype(np.int32) - cy0])
    assert got.dtype == np.int32 and np.array_equal(got, want)
    assert got.min() >= 1 and got[0].max() >= 2  # the window spans several cells


@pytest.mark.parametrize("seed", range(4))
def test_near_any_flags_the_discs_seen_from_some_stop_as_numpy(seed):
    # reference: the full (discs x stops) table of hypot(centre - stop) - R <= r; the stops are drawn near
    # the discs' edges so that flags and non-flags both occur, and some distances land on r exactly
    rng = np.random.default_rng(seed)
    n, m, r = int(rng.integers(0, 300)), int(rng.integers(1, 12)), 3.0
    t, d = rng.uniform(0.0, 20.0, n), rng.uniform(-5.0, 5.0, n)
    R = rng.exponential(0.3, n)
    pt, pd = rng.uniform(0.0, 20.0, m), rng.uniform(-5.0, 5.0, m)
    if n:
        t[0], d[0], R[0], pt[0], pd[0] = 4.0, 0.0, 1.0, 0.0, 0.0  # distance 4 - R 1 = r: seen (<=)
    want = (np.hypot(t[:, None] - pt[None, :], d[:, None] - pd[None, :]) - R[:, None] <= r).any(axis=1)
    o = np.argsort(pt)
    got = gs.near_any(t, d, R, pt[o], pd[o], r)
    assert np.array_equal(got, want)
    assert n == 0 or (got[0] and 0 < got.sum() < n)


@pytest.mark.parametrize("seed", range(4))
def test_cells_near_flags_the_cells_within_r_of_some_point_as_numpy(seed):
    # reference: for each point, the distance from the point to each square cell (0 inside), <= r
    rng = np.random.default_rng(seed)
    nx, ny, cx0, cy0, a, r = int(rng.integers(1, 15)), int(rng.integers(1, 15)), -3, 5, 1.27, 3.0
    px = rng.uniform(cx0 * a - 4.0, (cx0 + nx) * a + 4.0, int(rng.integers(1, 6)))
    py = rng.uniform(cy0 * a - 4.0, (cy0 + ny) * a + 4.0, px.size)
    ix, iy = np.meshgrid(np.arange(nx) + cx0, np.arange(ny) + cy0, indexing="ij")
    want = np.zeros((nx, ny), bool)
    for x, y in zip(px, py):
        dx = np.clip(np.maximum(ix * a - x, x - (ix + 1) * a), 0.0, None)
        dy = np.clip(np.maximum(iy * a - y, y - (iy + 1) * a), 0.0, None)
        want |= dx ** 2 + dy ** 2 <= r ** 2
    assert np.array_equal(gs.cells_near(nx, ny, cx0, cy0, a, px, py, r), want)
    # a point at a cell's centre sees that cell: a point 3 m right of a cell's edge at mid-height sees it (<=)
    c = gs.cells_near(1, 1, 0, 0, 1.0, np.array([4.0]), np.array([0.5]), 3.0)
    assert c[0, 0] and not gs.cells_near(1, 1, 0, 0, 1.0, np.array([4.001]), np.array([0.5]), 3.0)[0, 0]


@pytest.mark.parametrize("heading", [0.0, 0.3, 2.2, -1.9])
def test_map_source_window_holds_exactly_the_discs_of_its_rectangle(mission, table43, heading):
    # brute force: every obstacle of a generous tile box, to the leg frame by hand, classified by the
    # design's limits; the window must hold exactly those with centre in its rectangle grown by
    # e = margin + reach (t half-open, d closed), sorted by t, and the slope cells of its box
    from rovsim.sim.map import path_planner as pl
    from rovsim.sim.leg_params import check_traversability, leg_params
    from rovsim.sim.map.terrain_map import BUMP, TerrainMap

    p = leg_params(table43, mission, check_traversability(None, table43))
    tmap = TerrainMap.for_design(mission, 7, table43)
    D = 60.0
    A, B = np.array([3.0, -2.0]), np.array([3.0 + D * np.cos(heading), -2.0 + D * np.sin(heading)])
    frame = pl.LegFrame(A, B)
    src = pl.MapSource(p, tmap, frame)
    t_lo, t_hi, d_lo, d_hi = 10.0, 30.0, -4.0, 3.0
    sc = src.load(t_lo, t_hi, d_lo, d_hi, 1.0)
    e = 1.0 + src.reach
    tiles = np.array([(i, j) for i in range(-12, 13) for j in range(-12, 13)])
    obs = tmap.obstacles_in_tiles(tiles)
    ex, ey = (B - A) / D
    t = (obs["x"] - A[0]) * ex + (obs["y"] - A[1]) * ey
    d = -(obs["x"] - A[0]) * ey + (obs["y"] - A[1]) * ex
    R = 0.5 * (obs["diameter"] + p.width)
    ends = (np.hypot(t, d) < R) | (np.hypot(t - D, d) < R)
    inside = (t >= t_lo - e) & (t < t_hi + e) & (d >= d_lo - e) & (d <= d_hi + e) & ~ends
    ko = obs["diameter"] > np.where(obs["kind"] == BUMP, p.bump_limit, p.ditch_limit)
    for ids, tt, sel in ((sc.kid, sc.kt, inside & ko), (sc.cid, sc.ct, inside & ~ko)):
        assert np.all(np.diff(tt) >= 0)
        assert sorted(ids.tolist()) == sorted(obs["id"][sel].tolist())
        assert ids.size > 10  # the rectangle does hold discs of both kinds
    nx, ny = sc.gvec.shape[:2]
    want = tmap.slope_vectors(np.repeat(np.arange(nx) + sc.cx0, ny), np.tile(np.arange(ny) + sc.cy0, nx))
    assert np.array_equal(sc.gvec.reshape(-1, 2), want)
    # a rectangle read partly from the tile cache (tiny, so tiles are evicted and read again) holds the
    # same discs, in the same order, as one read by a fresh source
    small = pl.MapSource(p, tmap, frame, cache_tiles=3)
    for lo in (5.0, 12.0, 25.0, 12.0):
        got = small.load(lo, lo + 15.0, -6.0, 2.0, 1.0)
        ref = pl.MapSource(p, tmap, frame).load(lo, lo + 15.0, -6.0, 2.0, 1.0)
        for name in ("kt", "kd", "kR", "kid", "ct", "cd", "cR", "cdelay", "cid"):
            assert np.array_equal(getattr(got, name), getattr(ref, name))


@pytest.mark.parametrize("seed", range(4))
def test_dijkstra_costs_equal_scipy_csgraph_on_random_weighted_grids(seed):
    # Independent truth for the search and its heap: scipy's Dijkstra on the explicit graph of the 32 grid
    # moves between free nodes, each of weight l (1/v + (Γ_p + Γ_q)/2) (flat ground: no climbing, every
    # heading allowed; no discs, and free nodes' balls of 0.25 m cover every move of at most 0.1 sqrt(13) m).
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra as sp_dijkstra

    rng = np.random.default_rng(seed)
    ni, nj, h, inv_v = 17, 13, 0.1, 2.0
    clr = np.where(rng.random((ni, nj)) < 0.25, -1.0, 0.25)
    gam = rng.random((ni, nj)) * 3.0
    n_src = 3
    src = rng.choice(np.flatnonzero(clr.ravel() > 0), n_src, replace=False).astype(np.int64)
    src_cost = rng.random(n_src)
    dirs = gs.DIRS
    dir_len = gs.DIR_LEN * h
    wxy = np.stack([dir_len * dirs[:, 0] / gs.DIR_LEN, dir_len * dirs[:, 1] / gs.DIR_LEN], axis=1)
    # one flat 100 m slope cell allowing every heading, limits 1 rad
    frame = gs.CellFrame(0.0, 0.0, 1.0, 0.0, 100.0, 0, 0)
    slopes = gs.SlopeField(np.zeros((1, 1, 2)), np.full((2, 1, 1), 0xFFFFFFFF, np.uint32), np.zeros((2, ni, nj), np.int32),
                           frame, 1.0, 1.0, 1.0)
    none = np.zeros(0)
    fat = gs.bucket_fat_discs(none, none, none, 0.4)
    model = gs.CostModel(dirs, dir_len, wxy, *gs.cover_table(h), inv_v, 0.0)
    cost, par = gs.dijkstra(gs.WindowGrid(0.0, 0.0, h, clr, gam), slopes, fat, model, src, src_cost)
    rows, cols, w = [], [], []
    for i in range(ni):
        for j in range(nj):
            for k, (di, dj) in enumerate(dirs):
                a, b = i + di, j + dj
                if 0 <= a < ni and 0 <= b < nj and clr[i, j] > 0 and clr[a, b] > 0:
                    rows.append(i * nj + j)
                    cols.append(a * nj + b)
                    w.append(dir_len[k] * (inv_v + 0.5 * (gam[i, j] + gam[a, b])))
    # a super source joined to each seed by an edge of its seed cost
    N = ni * nj
    rows += [N] * n_src
    cols += src.tolist()
    w += src_cost.tolist()
    graph = coo_matrix((w, (rows, cols)), shape=(N + 1, N + 1)).tocsr()
    ref = sp_dijkstra(graph, indices=N)[:N].reshape(ni, nj)
    assert np.array_equal(np.isinf(cost), np.isinf(ref))
    fin = np.isfinite(ref)
    np.testing.assert_allclose(cost[fin], ref[fin], rtol=1e-12, atol=0)  # float sums of ~20 edges in either order
    # every reached non-source node's parent move is a tight edge of the graph
    ii, jj = np.nonzero(par >= 0)
    for i, j in zip(ii, jj):
        k = par[i, j]
        a, b = i - dirs[k, 0], j - dirs[k, 1]
        step = dir_len[k] * (inv_v + 0.5 * (gam[a, b] + gam[i, j]))
        assert cost[i, j] == pytest.approx(cost[a, b] + step, rel=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_backtrack_returns_the_path_whose_moves_the_parents_record(seed):
    # a self-avoiding walk of random grid moves written into a parent grid (source -1, others -2 unreached);
    # following the parents back from the walk's end must give the walk itself
    rng = np.random.default_rng(seed)
    ni, nj = 60, 50
    par = np.full((ni, nj), -2, np.int8)
    i, j = 30, 25
    par[i, j] = -1
    walk = [(i, j)]
    for _ in range(200):
        k = int(rng.integers(0, 32))
        a, b = i + gs.DIRS[k, 0], j + gs.DIRS[k, 1]
        if 0 <= a < ni and 0 <= b < nj and par[a, b] == -2:
            par[a, b] = k
            i, j = a, b
            walk.append((i, j))
    pi, pj = gs.backtrack(par, i, j, gs.DIRS)
    assert len(walk) > 50
    assert list(zip(pi.tolist(), pj.tolist())) == walk
    assert gs.backtrack(par, walk[0][0], walk[0][1], gs.DIRS)[0].tolist() == [walk[0][0]]
