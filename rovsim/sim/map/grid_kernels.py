"""Compiled kernels of the map-mode planner: rasterising obstacles, the grid search,
exact segment checks and string pulling.

The planner (:mod:`rovsim.sim.map.path_planner`) works in the leg frame (t along A -> B,
d to the left) on a square grid of side ``h``: node (i, j) is the point
t = t0 + i h, d = d0 + j h of a window.  Nodes are joined to 32
neighbours (the 8 of the unit square, the 8 knight moves, the (3, 1) and
(3, 2) families), so a grid path already turns in steps of at most 18.4 deg
before it is string-pulled.

Safety of every grid edge is proved, not assumed: each node carries its
clearance c = min over keep-out discs of (distance to the centre - radius),
capped at ``cap`` >= 2 h.  An edge p-q of length l is used only if
c(p) + c(q) > l: the two balls of radius c(p) and c(q) round its ends then
cover the whole segment, so no point of it lies inside a keep-out disc.  This
is conservative near a disc by at most l/2 (half a grid edge), the "stated
resolution" of the planner.  The search itself does not lose those edges: an
edge whose end balls do not cover it is tried with the ball of one node
beside it (:func:`ball_cover`), and otherwise checked exactly against the
discs (:func:`segment_clear_fat`); both accept only segments that clear every
disc, so the search's graph is the set of exactly clear moves.  Slopes: an edge in grid direction k is used only
if every slope cell its bounding box touches allows heading k (the bit k of
the cell's mask), again conservative; the string-pulled path is re-checked
exactly, segment by segment, against every slope cell it crosses.

numba compiles these kernels on first use (cached on disk next to this
module, so later processes load them in well under a second).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from rovsim.sim.map.counting_sort import counting_sort

__all__ = [
    "DIRS",
    "DIR_LEN",
    "WindowGrid",
    "CellFrame",
    "SlopeField",
    "DiscBuckets",
    "FatDiscBuckets",
    "CostModel",
    "bucket_discs",
    "bucket_fat_discs",
    "stamp_clearance",
    "stamp_cost",
    "slope_masks",
    "node_cells",
    "dijkstra",
    "astar",
    "segment_disc_ok",
    "segment_slope",
    "string_pull",
    "backtrack",
]

#: The 32 grid moves (di, dj): unit square neighbours, knight moves, then the (3, 1) and (3, 2)
#: families; the largest gap between move headings is 18.4 deg (between (1, 0) and (3, 1)), so a
#: narrow cone of allowed headings on a steep slope cell (pitch and roll limits) is still reachable.
DIRS = np.array([(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1),
                 (2, 1), (1, 2), (-1, 2), (-2, 1), (-2, -1), (-1, -2), (1, -2), (2, -1),
                 (3, 1), (1, 3), (-1, 3), (-3, 1), (-3, -1), (-1, -3), (1, -3), (3, -1),
                 (3, 2), (2, 3), (-2, 3), (-3, 2), (-3, -2), (-2, -3), (2, -3), (3, -2)], dtype=np.int64)
#: Their lengths in grid units.
DIR_LEN = np.hypot(DIRS[:, 0], DIRS[:, 1])


# ----------------------------------------------------------------------------
# The kernels' arguments: named tuples of arrays and scalars (numba passes them
# by value and reads their fields by name at compile time).  Build them with
# the types given (float, int, C-contiguous arrays): another field type compiles
# (and caches) another specialisation of every kernel that takes them.
# ----------------------------------------------------------------------------
class WindowGrid(NamedTuple):
    """A search window's grid: node (i, j) at t = t0 + i h, d = d0 + j h (leg frame), and its node fields."""

    t0: float  #: t of node row 0 [m]
    d0: float  #: d of node column 0 [m]
    h: float  #: grid side [m]
    clr: np.ndarray  #: (ni, nj) clearance of each node from the keep-out discs [m] (<= 0: not free)
    gam: np.ndarray  #: (ni, nj) crossing-delay density of each node [s/m]


class CellFrame(NamedTuple):
    """Where a leg-frame point lies among the slope cells: the leg frame in the world and the cells' lattice.

    World x = ax + t ex - d ey, y = ay + t ey + d ex; the point's local cell is
    (floor(x / a) - cx0, floor(y / a) - cy0).
    """

    ax: float  #: A, world x [m]
    ay: float  #: A, world y [m]
    ex: float  #: unit vector A -> B, world x
    ey: float  #: unit vector A -> B, world y
    a: float  #: slope cell side [m]
    cx0: int  #: world index of local cell column 0
    cy0: int  #: world index of local cell row 0


class SlopeField(NamedTuple):
    """The slope cells covering a window and the limits a move is judged by."""

    gvec: np.ndarray  #: (nx, ny, 2) slope vector g of each local cell [rad]
    masks: np.ndarray  #: (2, nx, ny) uint32 allowed-heading bits: [0] with the limits, [1] tightened by SLOPE_MARGIN
    cell: np.ndarray  #: (2, ni, nj) int32 local cell (x, y) of each window node (:func:`node_cells`)
    frame: CellFrame  #: leg frame and cell lattice
    theta_up: float  #: uphill pitch limit [rad]
    theta_dn: float  #: downhill pitch limit [rad]
    theta_cs: float  #: crosshill roll limit [rad]


class DiscBuckets(NamedTuple):
    """Discs (centre x, y, radius R [m]) bucketed by centre (:func:`bucket_discs`; side >= the largest R).

    Bucket (i, j) = [x0 + i side, x0 + (i + 1) side) x [y0 + j side, ...) lists
    ``items[start[i ny + j]:start[i ny + j + 1]]``.  Queried with one bucket of
    slack round a segment's box (:func:`segment_disc_ok`, :func:`discs_touched`).
    """

    x: np.ndarray
    y: np.ndarray
    R: np.ndarray
    start: np.ndarray  #: (nx ny + 1,) CSR start of each bucket
    items: np.ndarray  #: disc indices, bucket by bucket
    x0: float
    y0: float
    side: float
    nx: int
    ny: int


class FatDiscBuckets(NamedTuple):
    """Discs bucketed in every bucket their bounding square overlaps (:func:`bucket_fat_discs`).

    Same layout as :class:`DiscBuckets`; queried with the buckets of a
    segment's own bounding box (:func:`segment_clear_fat`).
    """

    x: np.ndarray
    y: np.ndarray
    R: np.ndarray
    start: np.ndarray
    items: np.ndarray
    x0: float
    y0: float
    side: float
    nx: int
    ny: int


class CostModel(NamedTuple):
    """The grid moves and what they cost: move k goes from node (i, j) to (i, j) + dirs[k]."""

    dirs: np.ndarray  #: (n, 2) int64 grid moves (a prefix of :data:`DIRS`)
    dir_len: np.ndarray  #: (n,) their lengths [m]
    wxy: np.ndarray  #: (n, 2) their world-frame displacements [m] (climbing)
    cover: np.ndarray  #: (32, N_COVER, 4) :func:`cover_table` of the grid side
    ncover: np.ndarray  #: (32,) its counts
    inv_v: float  #: 1 / v [s/m]
    climb_k: float  #: k / (v θ_up) [s/m]: delay per metre climbed (Eq. 3.5)


#: Largest number of intermediate nodes tried per move by the ball-cover test of the search.
N_COVER = 4
#: Margin [m] by which the balls must overlap in the ball-cover test (far above the rounding of the clearances).
COVER_MARGIN = 1e-9


def cover_table(h):
    """Intermediate nodes of each grid move for the search's ball-cover test, grid side ``h`` [m].

    For move k (p -> p + DIRS[k]) the nodes (a, b) of the move's bounding box
    (or, for the four axis moves, the two rows beside it) other than its ends,
    nearest the segment first, at most N_COVER.  Returns (table (32, N_COVER, 4):
    a, b [grid units], s = position of the node's projection along the move [m],
    e² = squared distance of the node from the move's line [m²]; count (32,)).
    """
    tab = np.zeros((DIRS.shape[0], N_COVER, 4))
    cnt = np.zeros(DIRS.shape[0], np.int64)
    for k, (di, dj) in enumerate(DIRS):
        ln = math.hypot(di, dj)
        ux, uy = di / ln, dj / ln
        ra = range(min(0, di), max(0, di) + 1)
        rb = range(min(0, dj), max(0, dj) + 1)
        if di == 0:
            ra = range(-1, 2)
        if dj == 0:
            rb = range(-1, 2)
        cand = []
        for a in ra:
            for b in rb:
                if (a, b) in ((0, 0), (di, dj)):
                    continue
                s_ = a * ux + b * uy
                e = a * uy - b * ux
                if 0.0 <= s_ <= ln:
                    cand.append((abs(e), a, b, s_, e * e))
        cand.sort()
        for q, (_, a, b, s_, e2) in enumerate(cand[:N_COVER]):
            tab[k, q] = (a, b, s_ * h, e2 * h * h)
        cnt[k] = min(len(cand), N_COVER)
    return tab, cnt


@njit(cache=True)
def ball_cover(clr, i, j, k, cp, c2, ln, cover, ncover):
    """True when the free balls round p = (i, j), q = p + move k and one node between them cover the move.

    The ball of radius clr round a node holds no point of a keep-out disc.
    Node r (projection s along the move, squared offset e² from its line,
    from :func:`cover_table`) covers [s - w, s + w] of the move, w² = c_r² - e²;
    with [0, c_p] and [l - c_q, l] the whole move is covered, with
    COVER_MARGIN to spare, when w >= max(s - c_p, l - c_q - s) + margin.
    """
    ni, nj = clr.shape
    for q in range(ncover[k]):
        a = i + int(cover[k, q, 0])
        b = j + int(cover[k, q, 1])
        if a < 0 or a >= ni or b < 0 or b >= nj:
            continue
        cr = clr[a, b]
        if cr <= 0.0:
            continue
        s = cover[k, q, 2]
        m = max(s - cp, ln - c2 - s) + COVER_MARGIN
        if cr * cr >= m * m + cover[k, q, 3]:
            return True
    return False


@njit(cache=True)
def stamp_clearance(clr, t0, d0, h, dt, dd, R, cap):
    """Lower ``clr`` (ni, nj) to min(distance - R) over keep-out discs (t, d, R), capped at ``cap`` [m]."""
    ni, nj = clr.shape
    for k in range(dt.size):
        reach = R[k] + cap
        i0 = max(0, int(math.floor((dt[k] - reach - t0) / h)))
        i1 = min(ni - 1, int(math.ceil((dt[k] + reach - t0) / h)))
        j0 = max(0, int(math.floor((dd[k] - reach - d0) / h)))
        j1 = min(nj - 1, int(math.ceil((dd[k] + reach - d0) / h)))
        Rk = R[k]
        dk = dd[k]
        for i in range(i0, i1 + 1):
            x = t0 + i * h - dt[k]
            x2 = x * x
            row = clr[i]
            for j in range(j0, j1 + 1):
                y = d0 + j * h - dk
                c = math.sqrt(x2 + y * y) - Rk
                row[j] = c if c < row[j] else row[j]  # branch-free (the loop vectorises)


@njit(cache=True)
def stamp_cost(gam, t0, d0, h, dt, dd, R, density):
    """Add ``density`` [s/m] to ``gam`` (ni, nj) at the nodes inside each crossable disc (t, d, R).

    Every node of a disc's box gets ``density`` or +0.0 added, which leaves any value but -0.0 unchanged.
    """
    ni, nj = gam.shape
    for k in range(dt.size):
        i0 = max(0, int(math.ceil((dt[k] - R[k] - t0) / h)))
        i1 = min(ni - 1, int(math.floor((dt[k] + R[k] - t0) / h)))
        j0 = max(0, int(math.ceil((dd[k] - R[k] - d0) / h)))
        j1 = min(nj - 1, int(math.floor((dd[k] + R[k] - d0) / h)))
        r2 = R[k] * R[k]
        dk = dd[k]
        g = density[k]
        for i in range(i0, i1 + 1):
            x = t0 + i * h - dt[k]
            x2 = x * x
            row = gam[i]
            for j in range(j0, j1 + 1):
                y = d0 + j * h - dk
                # branch-free (the loop vectorises): adding +0.0 leaves a node's sum unchanged
                row[j] += g if x2 + y * y < r2 else 0.0


@njit(cache=True)
def slope_masks(g, ux, uy, theta_up, theta_dn, theta_cs):
    """Bit k of the mask of a cell with slope vector g is set when heading k is allowed there.

    Heading u (unit vector, world frame) on a cell with slope vector g [rad]
    has pitch g·u and roll |g × u| (the small-angle components of the slope
    along and across the heading): allowed when -θ_dn <= g·u <= θ_up and
    |g × u| <= θ_cs (Eqs. B.1-B.3 limits).  ``g`` (nx, ny, 2); returns (nx, ny) uint32.
    """
    nx, ny = g.shape[0], g.shape[1]
    out = np.zeros((nx, ny), np.uint32)
    for a in range(nx):
        for b in range(ny):
            gx = g[a, b, 0]
            gy = g[a, b, 1]
            m = 0
            for k in range(ux.size):
                pitch = gx * ux[k] + gy * uy[k]
                roll = abs(gx * uy[k] - gy * ux[k])
                if pitch <= theta_up and pitch >= -theta_dn and roll <= theta_cs:
                    m |= 1 << k
            out[a, b] = m
    return out


@njit(cache=True)
def node_cells(t0, d0, h, ni, nj, frame):
    """Slope cell of each node of a window, local indices (2, ni, nj) int32.

    Node (i, j) lies at t = t0 + h i, d = d0 + h j (leg frame); ``frame`` is
    the :class:`CellFrame` (world x = A_x + t e_x - d e_y, y = A_y + t e_y + d e_x).
    """
    ax, ay, ex, ey, a = frame.ax, frame.ay, frame.ex, frame.ey, frame.a
    cx0 = frame.cx0
    cy0 = frame.cy0
    out = np.empty((2, ni, nj), np.int32)
    for i in range(ni):
        t = t0 + h * i
        for j in range(nj):
            d = d0 + h * j
            out[0, i, j] = int(math.floor((ax + t * ex - d * ey) / a)) - cx0
            out[1, i, j] = int(math.floor((ay + t * ey + d * ex) / a)) - cy0
    return out


@njit(cache=True)
def _bucket_box(ax, ay, bx, by, x0, y0, bs, nbx, nby):
    """Bucket index ranges (i0, i1, j0, j1) covering segment a-b's bounding box, one bucket of slack each side."""
    i0 = max(0, int(math.floor((min(ax, bx) - x0) / bs)) - 1)
    i1 = min(nbx - 1, int(math.floor((max(ax, bx) - x0) / bs)) + 1)
    j0 = max(0, int(math.floor((min(ay, by) - y0) / bs)) - 1)
    j1 = min(nby - 1, int(math.floor((max(ay, by) - y0) / bs)) + 1)
    return i0, i1, j0, j1


@njit(cache=True)
def _dist2_to_segment(qx, qy, sx, sy, den):
    """Squared distance [m²] from point q (relative to the segment's start) to the segment s (den = |s|²)."""
    f = 0.0
    if den > 0.0:
        f = min(1.0, max(0.0, (qx * sx + qy * sy) / den))
    rx = qx - f * sx
    ry = qy - f * sy
    return rx * rx + ry * ry


@njit(cache=True)
def segment_disc_ok(p0t, p0d, p1t, p1d, buckets):
    """True when segment p0-p1 comes no closer than R to any disc of a :class:`DiscBuckets` grid."""
    b0, b1, c0, c1 = _bucket_box(p0t, p0d, p1t, p1d, buckets.x0, buckets.y0, buckets.side, buckets.nx, buckets.ny)
    return _buckets_clear(p0t, p0d, p1t, p1d, buckets, b0, b1, c0, c1)


@njit(cache=True)
def _buckets_clear(p0t, p0d, p1t, p1d, buckets, b0, b1, c0, c1):
    """True when segment p0-p1 comes no closer than R to any disc listed in buckets [b0, b1] x [c0, c1]."""
    dt, dd, R = buckets.x, buckets.y, buckets.R
    bstart, bitems = buckets.start, buckets.items
    nbd = buckets.ny
    sx = p1t - p0t
    sy = p1d - p0d
    den = sx * sx + sy * sy
    for b in range(b0, b1 + 1):
        for c in range(c0, c1 + 1):
            bb = b * nbd + c
            for q in range(bstart[bb], bstart[bb + 1]):
                k = bitems[q]
                if _dist2_to_segment(dt[k] - p0t, dd[k] - p0d, sx, sy, den) < R[k] * R[k]:
                    return False
    return True


@njit(cache=True)
def segment_slope(p0t, p0d, p1t, p1d, slopes, climb_k, check):
    """Walk the world-frame slope cells crossed by a move; return (ok, climb cost [s]).

    Exact: every cell of ``slopes`` (:class:`SlopeField`) the open segment
    passes through is visited (Amanatides-Woo traversal); with ``check`` its
    pitch g·u and roll |g × u| are compared with the limits.  The climb cost
    is ``climb_k`` [s/m] times the height climbed.
    """
    fr = slopes.frame
    ax, ay, ex, ey, a = fr.ax, fr.ay, fr.ex, fr.ey, fr.a
    cx0 = fr.cx0
    cy0 = fr.cy0
    gvec = slopes.gvec
    theta_up, theta_dn, theta_cs = slopes.theta_up, slopes.theta_dn, slopes.theta_cs
    nx = gvec.shape[0]
    ny = gvec.shape[1]
    x0 = ax + p0t * ex - p0d * ey
    y0 = ay + p0t * ey + p0d * ex
    x1 = ax + p1t * ex - p1d * ey
    y1 = ay + p1t * ey + p1d * ex
    dx = x1 - x0
    dy = y1 - y0
    ln = math.sqrt(dx * dx + dy * dy)
    if ln == 0.0:
        return True, 0.0
    ux = dx / ln
    uy = dy / ln
    ix = int(math.floor(x0 / a))
    iy = int(math.floor(y0 / a))
    jx = int(math.floor(x1 / a))
    jy = int(math.floor(y1 / a))
    stx = 1 if dx > 0 else -1
    sty = 1 if dy > 0 else -1
    if dx != 0.0:
        nxt = ((ix + (1 if dx > 0 else 0)) * a - x0) / dx
        dlx = a / abs(dx)
    else:
        nxt = np.inf
        dlx = np.inf
    if dy != 0.0:
        nyt = ((iy + (1 if dy > 0 else 0)) * a - y0) / dy
        dly = a / abs(dy)
    else:
        nyt = np.inf
        dly = np.inf
    s = 0.0
    cost = 0.0
    steps = abs(jx - ix) + abs(jy - iy) + 2
    for _ in range(steps):
        s_end = min(nxt, nyt, 1.0)
        lx = ix - cx0
        ly = iy - cy0
        if lx < 0 or ly < 0 or lx >= nx or ly >= ny:
            return False, 0.0
        gx = gvec[lx, ly, 0]
        gy = gvec[lx, ly, 1]
        pitch = gx * ux + gy * uy
        if check:
            roll = abs(gx * uy - gy * ux)
            if pitch > theta_up or pitch < -theta_dn or roll > theta_cs:
                return False, 0.0
        if pitch > 0.0:
            cost += climb_k * pitch * (s_end - s) * ln
        if s_end >= 1.0:
            break
        s = s_end
        if nxt <= nyt:
            ix += stx
            nxt += dlx
        else:
            iy += sty
            nyt += dly
    return True, cost


#: Slack [m] added round a disc's bounding square and a segment's bounding box when they are
#: bucketed, far above the rounding of the coordinates (~1e-15 m), so no candidate is lost at a bucket edge.
FAT_SLACK = 1e-9


@njit(cache=True)
def _fat_box(t_lo, t_hi, d_lo, d_hi, t0, d0, bs, nbt, nbd):
    """Bucket index ranges (i0, i1, j0, j1) of the box [t_lo, t_hi] x [d_lo, d_hi] grown by FAT_SLACK
    (buckets of side ``bs`` from (t0, d0), nbt x nbd of them)."""
    i0 = max(0, int(math.floor((t_lo - FAT_SLACK - t0) / bs)))
    i1 = min(nbt - 1, int(math.floor((t_hi + FAT_SLACK - t0) / bs)))
    j0 = max(0, int(math.floor((d_lo - FAT_SLACK - d0) / bs)))
    j1 = min(nbd - 1, int(math.floor((d_hi + FAT_SLACK - d0) / bs)))
    return i0, i1, j0, j1


def bucket_fat_discs(t, d, R, side) -> FatDiscBuckets:
    """Bucket grid listing each disc (centre t, d, radius R [m]) in every bucket (side ``side`` [m]) its bounding
    square overlaps, as a :class:`FatDiscBuckets`.

    A segment can then meet only the discs listed in the buckets its own
    bounding box overlaps (:func:`segment_clear_fat`): a point of the segment
    inside a disc lies in both boxes, hence in a bucket of both (FAT_SLACK
    covers rounding).
    """
    t, d, R = (np.ascontiguousarray(a, dtype=float) for a in (t, d, R))
    t0, d0, nbt, nbd, start, items = _fat_buckets(t, d, R, float(side))
    return FatDiscBuckets(t, d, R, start, items, t0, d0, float(side), nbt, nbd)


@njit(cache=True)
def _fat_buckets(t, d, R, side):
    """The grid of :func:`bucket_fat_discs`: (t0, d0, nbt, nbd, CSR start, items)."""
    n = t.size
    if n == 0:
        return 0.0, 0.0, 1, 1, np.zeros(2, np.int64), np.zeros(0, np.int64)
    t0 = np.inf
    d0 = np.inf
    t1 = -np.inf
    d1 = -np.inf
    for k in range(n):
        t0 = min(t0, t[k] - R[k])
        d0 = min(d0, d[k] - R[k])
        t1 = max(t1, t[k] + R[k])
        d1 = max(d1, d[k] + R[k])
    t0 -= side
    d0 -= side
    nbt = int((t1 - t0) // side) + 2
    nbd = int((d1 - d0) // side) + 2
    start = np.zeros(nbt * nbd + 1, np.int64)
    for k in range(n):
        i0, i1, j0, j1 = _fat_box(t[k] - R[k], t[k] + R[k], d[k] - R[k], d[k] + R[k], t0, d0, side, nbt, nbd)
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                start[i * nbd + j + 1] += 1
    for b in range(nbt * nbd):
        start[b + 1] += start[b]
    items = np.empty(start[-1], np.int64)
    fill = start[:-1].copy()
    for k in range(n):
        i0, i1, j0, j1 = _fat_box(t[k] - R[k], t[k] + R[k], d[k] - R[k], d[k] + R[k], t0, d0, side, nbt, nbd)
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                items[fill[i * nbd + j]] = k
                fill[i * nbd + j] += 1
    return t0, d0, nbt, nbd, start, items


@njit(cache=True)
def segment_clear_fat(p0t, p0d, p1t, p1d, fat):
    """True when segment p0-p1 comes no closer than R to any disc of a :class:`FatDiscBuckets` grid ``fat``."""
    i0, i1, j0, j1 = _fat_box(min(p0t, p1t), max(p0t, p1t), min(p0d, p1d), max(p0d, p1d), fat.x0, fat.y0, fat.side,
                              fat.nx, fat.ny)
    return _buckets_clear(p0t, p0d, p1t, p1d, fat, i0, i1, j0, j1)


#: Margin [rad] by which the strict heading masks tighten the slope limits.  The exact check's
#: heading comes from the move's world end points, the masks' from the grid direction: they differ
#: by rounding only (world coordinates within 1e5 m of the origin carry < 5e-11 m of it, so < 1e-6 rad
#: of heading for moves of 0.1 mm or more), and pitch g·u and roll |g × u| by |g| times that.
SLOPE_MARGIN = 1e-5


@njit(cache=True)
def box_allows(masks, pxc, pyc, qxc, qyc, k):
    """True when every slope cell of the box between cells (pxc, pyc) and (qxc, qyc) allows heading k with margin.

    A segment lies in the box of its end points, so it crosses only cells of
    this box.  Boxes wider than 2 x 2 cells or reaching outside the grid give
    False (the caller then walks the cells exactly).
    """
    x0 = min(pxc, qxc)
    x1 = max(pxc, qxc)
    y0 = min(pyc, qyc)
    y1 = max(pyc, qyc)
    if x1 - x0 > 1 or y1 - y0 > 1 or x0 < 0 or y0 < 0 or x1 >= masks.shape[1] or y1 >= masks.shape[2]:
        return False
    bit = np.uint32(1) << np.uint32(k)
    for x in range(x0, x1 + 1):
        for y in range(y0, y1 + 1):
            if (masks[1, x, y] & bit) == 0:
                return False
    return True


@njit(cache=True)
def _grow(hk, hv, n):
    """The heap's arrays with twice the room (the first ``n`` entries kept)."""
    hk2 = np.empty(2 * hk.size)
    hv2 = np.empty(2 * hk.size, np.int64)
    hk2[:n] = hk[:n]
    hv2[:n] = hv[:n]
    return hk2, hv2


@njit(cache=True, inline="always")
def _sift_up(hk, hv, pos, i, key, val):
    """Place (key, val) at slot ``i`` of the heap or above it (parents with larger keys move down through a hole)."""
    while i > 0:
        up = (i - 1) >> 1
        if hk[up] <= key:
            break
        hk[i] = hk[up]
        hv[i] = hv[up]
        if hv[i] >= 0:
            pos[hv[i]] = i
        i = up
    hk[i] = key
    hv[i] = val
    if val >= 0:
        pos[val] = i


@njit(cache=True, inline="always")
def _push(hk, hv, n, key, val, pos):
    """Push node ``val`` with ``key`` on the indexed binary min-heap of ``n`` entries, or lower its key; returns the new n.

    ``pos[val]`` is the node's slot (-1: not in the heap).  A node already in
    the heap has its key lowered in place (callers push only improvements), so
    the heap holds each node at most once and no stale entry is ever popped.
    Negative values (the search's sink entries) are pushed once and not indexed.
    """
    if val >= 0 and pos[val] >= 0:
        _sift_up(hk, hv, pos, pos[val], key, val)
        return n
    _sift_up(hk, hv, pos, n, key, val)
    return n + 1


@njit(cache=True, inline="always")
def _pop(hk, hv, n, pos):
    """Pop the least key: (key, val, n - 1).  The last entry is sifted down from the root through a hole."""
    key = hk[0]
    val = hv[0]
    if val >= 0:
        pos[val] = -1
    n -= 1
    if n == 0:
        return key, val, n
    lk = hk[n]
    lv = hv[n]
    i = 0
    while True:
        l = 2 * i + 1
        if l >= n:
            break
        r = l + 1
        m = l
        if r < n and hk[r] < hk[l]:
            m = r
        if lk <= hk[m]:
            break
        hk[i] = hk[m]
        hv[i] = hv[m]
        if hv[i] >= 0:
            pos[hv[i]] = i
        i = m
    hk[i] = lk
    hv[i] = lv
    if lv >= 0:
        pos[lv] = i
    return key, val, n


@njit(cache=True)
def dijkstra(grid, slopes, fat, model, seeds, seed_cost):
    """Multi-source Dijkstra on a window grid; returns (cost, parent direction).

    Parameters
    ----------
    grid : WindowGrid
        The window's nodes, their clearance [m] (a node is free when > 0) and
        crossing-delay density [s/m].
    slopes : SlopeField
        Slope cells covering the window (local cell indices), their heading
        masks and the limits.  A move inside one cell is allowed when the
        cell's masks[0] allows its heading; a move between two cells is
        allowed at once when every cell of the box of cells between its ends
        allows its heading in masks[1] (tightened by SLOPE_MARGIN, far above
        any rounding of the heading); otherwise the cells it crosses are
        walked exactly (:func:`segment_slope`).
    fat : FatDiscBuckets
        Keep-out discs (t, d, R [m]) in the grid of :func:`bucket_fat_discs`
        (each disc listed in every bucket it overlaps), for the exact checks
        of moves that pass close to a disc.
    model : CostModel
        The moves, their lengths, world displacements, cover table (a move
        whose end balls do not cover it is first tried with one intermediate
        node's ball, :func:`ball_cover`, and only then checked exactly
        against the discs), 1 / v and the climbing delay per metre climbed.
    seeds : ndarray of int64
        Flat node indices (i nj + j) of the sources; ``seed_cost`` their costs [s].

    Returns
    -------
    cost : ndarray (ni, nj) float64
        Cost to come [s] (inf: not reached).
    par : ndarray (ni, nj) int8
        Direction index of the move that reached the node (-1: a source; -2: not reached).
    """
    cost, par, _, _ = _search(grid, slopes, fat, model, seeds, seed_cost, 0.0, 0.0, np.empty(0), 0.0)
    return cost, par


@njit(cache=True)
def astar(grid, slopes, fat, model, seeds, seed_cost, goal_t, goal_d, exit_cost):
    """A* on a window grid towards a set of target nodes, each with an exit cost; returns (cost, parent, best, settled).

    The moves, their checks and their costs are those of :func:`dijkstra`.
    The heap is keyed by g(n) + h(n) with h(n) = |n - goal| / v, the straight
    time to the goal (goal_t, goal_d) (leg frame [m]).  Every move of length
    l costs at least l / v (crossing delays and climbing only add), so h is
    consistent: h(p) <= w(p, q) + h(q) by the triangle inequality, and a
    popped node's cost is final.  A target n is left through a virtual sink
    edge of cost ``exit_cost[n]``; when n is settled the sink is pushed with
    key g(n) + exit_cost[n], which is >= g(n) + h(n) as long as
    exit_cost[n] >= |n - goal| / v (true of both uses: the straight time
    from a far-edge node to B, and twice the approach of a goal-site node).
    The first sink popped is therefore a target minimising g + exit_cost,
    the same optimum as a full Dijkstra followed by a minimum over the
    targets (only equal-cost ties may be resolved differently).

    Parameters
    ----------
    grid, slopes, fat, model, seeds, seed_cost
        As :func:`dijkstra`.
    goal_t, goal_d : float
        Leg-frame point [m] the heuristic aims at (B).
    exit_cost : ndarray (ni nj,)
        Cost [s] of leaving each node to the sink (inf: not a target).

    Returns
    -------
    cost : ndarray (ni, nj) float64
        Cost to come [s]; final at settled nodes, tentative (an upper bound)
        at the other reached ones, inf where not reached.  When ``best`` is
        -1 the heap was exhausted, every reachable node is settled and
        ``cost`` equals the full Dijkstra's.
    par : ndarray (ni, nj) int8
        As :func:`dijkstra`; backtrack only from settled nodes (``best``).
    best : int
        Flat index of the best target, -1 when no target is reachable.
    settled : int
        Number of nodes settled.
    """
    return _search(grid, slopes, fat, model, seeds, seed_cost, goal_t, goal_d, exit_cost, model.inv_v)


@njit(cache=True)
def _search(grid, slopes, fat, model, seeds, seed_cost, gt, gd, exit_cost, h_per_m):
    """The search of :func:`dijkstra` and :func:`astar`: heap key g(n) + h_per_m |n - (gt, gd)| (0: Dijkstra);
    targets have a finite ``exit_cost`` (size 0: none, the heap is run to exhaustion).  Returns
    (cost, par, best, settled) as :func:`astar` does."""
    clr, gam = grid.clr, grid.gam
    t0, d0, h = grid.t0, grid.d0, grid.h
    masks, gvec, cell = slopes.masks, slopes.gvec, slopes.cell
    dirs, dir_len, wxy = model.dirs, model.dir_len, model.wxy
    cover, ncover = model.cover, model.ncover
    inv_v, climb_k = model.inv_v, model.climb_k
    ni, nj = clr.shape
    targets = exit_cost.size > 0
    cost = np.full((ni, nj), np.inf)
    par = np.full((ni, nj), -2, np.int8)
    done = np.zeros((ni, nj), np.bool_)
    hk = np.empty(1024)
    hv = np.empty(1024, np.int64)
    n = 0
    pos = np.full(ni * nj, -1, np.int64)  # heap slot of each node (-1: not in the heap)
    for s in range(seeds.size):
        i = seeds[s] // nj
        j = seeds[s] % nj
        if seed_cost[s] < cost[i, j]:
            cost[i, j] = seed_cost[s]
            par[i, j] = -1
            if n >= hk.size:
                hk, hv = _grow(hk, hv, n)
            key = seed_cost[s]
            if h_per_m > 0.0:
                x = t0 + i * h - gt
                y = d0 + j * h - gd
                key += h_per_m * math.sqrt(x * x + y * y)
            n = _push(hk, hv, n, key, seeds[s], pos)
    nd = dirs.shape[0]
    best = -1
    settled = 0
    while n > 0:
        _, u, n = _pop(hk, hv, n, pos)
        if u < 0:  # the sink, entered from target -1 - u
            best = -1 - u
            break
        i = u // nj
        j = u % nj
        if done[i, j]:
            continue
        done[i, j] = True
        settled += 1
        c = cost[i, j]
        if targets and exit_cost[u] < np.inf:
            if n >= hk.size:
                hk, hv = _grow(hk, hv, n)
            n = _push(hk, hv, n, c + exit_cost[u], -1 - u, pos)
        cp = clr[i, j]
        pxc = cell[0, i, j]
        pyc = cell[1, i, j]
        for k in range(nd):
            i2 = i + dirs[k, 0]
            j2 = j + dirs[k, 1]
            if i2 < 0 or i2 >= ni or j2 < 0 or j2 >= nj or done[i2, j2]:
                continue
            c2 = clr[i2, j2]
            ln = dir_len[k]
            if c2 <= 0.0:
                continue
            w = ln * (inv_v + 0.5 * (gam[i, j] + gam[i2, j2]))
            dz = gvec[pxc, pyc, 0] * wxy[k, 0] + gvec[pxc, pyc, 1] * wxy[k, 1]
            if dz > 0.0:
                w += climb_k * dz
            nc = c + w
            if not nc < cost[i2, j2]:  # no improvement: whether the move is allowed does not matter
                continue
            if cp + c2 <= ln and not ball_cover(clr, i, j, k, cp, c2, ln, cover, ncover):
                # the balls do not cover the move: check it exactly
                if not segment_clear_fat(t0 + i * h, d0 + j * h, t0 + i2 * h, d0 + j2 * h, fat):
                    continue
            qxc = cell[0, i2, j2]
            qyc = cell[1, i2, j2]
            if qxc == pxc and qyc == pyc:
                if (masks[0, pxc, pyc] & (np.uint32(1) << np.uint32(k))) == 0:
                    continue
            elif not box_allows(masks, pxc, pyc, qxc, qyc, k):
                # crosses a slope cell boundary: every cell crossed must allow the heading
                ok, _ = segment_slope(t0 + i * h, d0 + j * h, t0 + i2 * h, d0 + j2 * h, slopes, 0.0, True)
                if not ok:
                    continue
            cost[i2, j2] = nc
            par[i2, j2] = k
            if n >= hk.size:
                hk, hv = _grow(hk, hv, n)
            key = nc
            if h_per_m > 0.0:
                x = t0 + i2 * h - gt
                y = d0 + j2 * h - gd
                key += h_per_m * math.sqrt(x * x + y * y)
            n = _push(hk, hv, n, key, np.int64(i2 * nj + j2), pos)
    return cost, par, best, settled


@njit(cache=True)
def backtrack(par, li, lj, dirs):
    """Grid path (local indices (i, j), int64) from a source to node (li, lj) through the parent moves ``par``.

    ``par[i, j]`` is the move k (``dirs[k]``) that reached node (i, j), negative at a source.
    """
    n = 1
    i, j = li, lj
    while par[i, j] >= 0:
        k = par[i, j]
        i -= dirs[k, 0]
        j -= dirs[k, 1]
        n += 1
    pi = np.empty(n, np.int64)
    pj = np.empty(n, np.int64)
    i, j = li, lj
    q = n - 1
    pi[q], pj[q] = i, j
    while par[i, j] >= 0:
        k = par[i, j]
        i -= dirs[k, 0]
        j -= dirs[k, 1]
        q -= 1
        pi[q], pj[q] = i, j
    return pi, pj


@njit(cache=True)
def _seg_gamma(p0t, p0d, p1t, p1d, grid):
    """Crossing-delay cost of a move: ∫ Γ ds with Γ (``grid.gam``) sampled at nearest nodes every h/2 [s]."""
    gam, t0, d0, h = grid.gam, grid.t0, grid.d0, grid.h
    ni, nj = gam.shape
    dx = p1t - p0t
    dy = p1d - p0d
    ln = math.sqrt(dx * dx + dy * dy)
    n = max(1, int(math.ceil(2.0 * ln / h)))
    tot = 0.0
    for q in range(n):
        f = (q + 0.5) / n
        i = int(round((p0t + f * dx - t0) / h))
        j = int(round((p0d + f * dy - d0) / h))
        i = min(max(i, 0), ni - 1)
        j = min(max(j, 0), nj - 1)
        tot += gam[i, j]
    return tot * ln / n


@njit(cache=True)
def string_pull(pt, pd, grid, slopes, buckets, model, max_look):
    """Any-angle smoothing of a grid path (leg frame points ``pt``, ``pd`` [m]) on a window.

    From each anchor the path jumps to the farthest later vertex (at most
    ``max_look`` ahead) whose straight move is exactly clear of the keep-out
    discs (``buckets``, a :class:`DiscBuckets`) and within the slope limits
    of ``slopes`` at its own heading, and whose cost (length / v +
    crossing-delay field of ``grid`` + climb, ``model``'s 1 / v and climbing
    delay) is not above that of the grid path it replaces.  Returns the
    indices of the kept vertices.
    """
    n = pt.size
    inv_v, climb_k = model.inv_v, model.climb_k
    # cost of each grid move, cumulated
    cum = np.zeros(n)
    for q in range(1, n):
        ln = math.sqrt((pt[q] - pt[q - 1]) ** 2 + (pd[q] - pd[q - 1]) ** 2)
        ok, cl = segment_slope(pt[q - 1], pd[q - 1], pt[q], pd[q], slopes, climb_k, False)
        cum[q] = cum[q - 1] + ln * inv_v + _seg_gamma(pt[q - 1], pd[q - 1], pt[q], pd[q], grid) + cl
    keep = np.zeros(n, np.int64)
    m = 0
    keep[m] = 0
    m += 1
    i = 0
    while i < n - 1:
        best = i + 1
        for j in range(min(n - 1, i + max_look), i + 1, -1):
            if not segment_disc_ok(pt[i], pd[i], pt[j], pd[j], buckets):
                continue
            ok, cl = segment_slope(pt[i], pd[i], pt[j], pd[j], slopes, climb_k, True)
            if not ok:
                continue
            ln = math.sqrt((pt[j] - pt[i]) ** 2 + (pd[j] - pd[i]) ** 2)
            c = ln * inv_v + _seg_gamma(pt[i], pd[i], pt[j], pd[j], grid) + cl
            if c <= cum[j] - cum[i] + 1e-12:
                best = j
                break
        keep[m] = best
        m += 1
        i = best
    return keep[:m]


@njit(cache=True)
def near_any(t, d, R, pt, pd, r):
    """Flags of the discs (centre t, d, radius R [m]) whose edge comes within ``r`` [m] of some point (pt, pd).

    Disc k is flagged when hypot(t_k - pt_q, d_k - pd_q) - R_k <= r for some
    q.  ``pt`` must be sorted (``pd`` in the same order): only the points
    with |t_k - pt_q| <= R_k + r (+ 1 µm for rounding) are compared, as
    hypot(x, y) >= |x|.
    """
    out = np.zeros(t.size, np.bool_)
    for k in range(t.size):
        reach = R[k] + r + 1e-6
        q = np.searchsorted(pt, t[k] - reach)
        while q < pt.size and pt[q] <= t[k] + reach:
            if math.hypot(t[k] - pt[q], d[k] - pd[q]) - R[k] <= r:
                out[k] = True
                break
            q += 1
    return out


@njit(cache=True)
def cells_near(nx, ny, cx0, cy0, a, px, py, r):
    """Flags (nx, ny) of the square cells [ix a, (ix + 1) a) x [iy a, (iy + 1) a), ix = cx0.., iy = cy0..,
    that come within ``r`` [m] of some point (px, py) (distance from a point to a square)."""
    out = np.zeros((nx, ny), np.bool_)
    r2 = r * r
    for q in range(px.size):
        for u in range(nx):
            ix = cx0 + u
            dx = max(max(ix * a - px[q], px[q] - (ix + 1) * a), 0.0)
            for v in range(ny):
                iy = cy0 + v
                dy = max(max(iy * a - py[q], py[q] - (iy + 1) * a), 0.0)
                if dx * dx + dy * dy <= r2:
                    out[u, v] = True
    return out


def bucket_discs(x, y, R, side) -> DiscBuckets:
    """Bucket grid (side ``side`` >= the largest R [m]) of the centres of discs (x, y, radius R [m]), a :class:`DiscBuckets`.

    Each disc is listed in the bucket of its centre, in input order within a bucket.
    """
    x, y, R = (np.ascontiguousarray(a, dtype=float) for a in (x, y, R))
    side = float(side)
    if x.size == 0:
        return DiscBuckets(x, y, R, np.zeros(2, np.int64), np.zeros(0, np.int64), 0.0, 0.0, side, 1, 1)
    x0, y0 = float(x.min()) - side, float(y.min()) - side
    nbx = int((x.max() - x0) // side) + 2
    nby = int((y.max() - y0) // side) + 2
    b = ((x - x0) // side).astype(np.int64) * nby + ((y - y0) // side).astype(np.int64)
    start, order = counting_sort(b, nbx * nby)
    return DiscBuckets(x, y, R, start, order, x0, y0, side, nbx, nby)


@njit(cache=True)
def discs_touched(px, py, buckets):
    """Flags of the discs of ``buckets`` (a :class:`DiscBuckets`) that some segment of the polyline (px, py) comes
    closer to than their R.  Exact point-segment distances."""
    cx, cy, R = buckets.x, buckets.y, buckets.R
    bstart, bitems = buckets.start, buckets.items
    hit = np.zeros(cx.size, np.bool_)
    x0, y0, bs = buckets.x0, buckets.y0, buckets.side
    nbx = buckets.nx
    nby = buckets.ny
    for s in range(px.size - 1):
        ax, ay, bx, by = px[s], py[s], px[s + 1], py[s + 1]
        i0, i1, j0, j1 = _bucket_box(ax, ay, bx, by, x0, y0, bs, nbx, nby)
        sx = bx - ax
        sy = by - ay
        den = sx * sx + sy * sy
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                bb = i * nby + j
                for q in range(bstart[bb], bstart[bb + 1]):
                    k = bitems[q]
                    if hit[k]:
                        continue
                    if _dist2_to_segment(cx[k] - ax, cy[k] - ay, sx, sy, den) < R[k] * R[k]:
                        hit[k] = True
    return hit
