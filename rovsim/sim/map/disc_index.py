"""2D contact checks between a robot footprint swept along a path and disc obstacles.

The footprint of width w = C + 2 b_w swept along a path touches a disc of
radius r when the disc's centre lies closer than r + w/2 to the path: the
footprint is treated as a disc of diameter w (so the obstacle is the disc
inflated by half the footprint width, as in Fig. 2.9, where an obstacle of
size y is met when its centre lies within (c + y)/2 of the path's centre line).

The tests check these indexes against pymunk's thick-segment queries
(``Space.segment_query(a, b, radius=w/2)``, tests/sim/_pymunk_scene.py) on
random scenes; about 10 µs per segment query (see ``benchmarks/traverse.py``).

* the numpy/scipy index -- :class:`DiscIndex` (a ``scipy.spatial.cKDTree``
  over disc centres; used for the obstacle-cluster graph and for generic
  segment sweeps) and :func:`discs_touching_path`, a sort-and-search index
  specialised to a path made of straight pieces and circular arcs in the leg
  frame.  The map-mode agent uses these, never pymunk, in its inner loop.

A path is a :class:`Path2D` of pieces in order: straight segments and circular
arcs (``kind`` :data:`SEGMENT` / :data:`ARC`).  An arc runs from angle ``a0`` to
``a1`` (radians, counter-clockwise positive) on the circle (cx, cy, r).

Units: lengths [m], angles [rad].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "SEGMENT",
    "ARC",
    "Path2D",
    "point_segment_distance",
    "point_arc_distance",
    "ranges_to_pairs",
    "discs_touching_path",
    "DiscIndex",
]

SEGMENT, ARC = 0, 1


# ----------------------------------------------------------------------------
# Elementary distances
# ----------------------------------------------------------------------------
def point_segment_distance(px, py, ax, ay, bx, by):
    """Distance [m] from points (px, py) to segments (a, b); all arguments broadcast."""
    dx = bx - ax
    dy = by - ay
    den = dx * dx + dy * dy
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(den > 0, ((px - ax) * dx + (py - ay) * dy) / np.where(den > 0, den, 1.0), 0.0)
    s = np.clip(s, 0.0, 1.0)
    return np.hypot(px - (ax + s * dx), py - (ay + s * dy))


def point_arc_distance(px, py, cx, cy, r, a0, a1):
    """Distance [m] from points to circular arcs (centre (cx, cy), radius r, angles a0 -> a1 [rad]).

    The arc is the set of points at angles between a0 and a1 (either order,
    span below 2π).  Where the direction from the centre to the point lies
    within the arc the distance is | |p - c| - r |; otherwise it is the
    distance to the nearer end point.
    """
    lo = np.minimum(a0, a1)
    span = np.abs(a1 - a0)
    ang = np.arctan2(py - cy, px - cx)
    rel = np.mod(ang - lo, 2.0 * np.pi)
    inside = rel <= span
    rho = np.hypot(px - cx, py - cy)
    d_in = np.abs(rho - r)
    e0 = np.hypot(px - (cx + r * np.cos(a0)), py - (cy + r * np.sin(a0)))
    e1 = np.hypot(px - (cx + r * np.cos(a1)), py - (cy + r * np.sin(a1)))
    return np.where(inside, d_in, np.minimum(e0, e1))


# ----------------------------------------------------------------------------
# Paths made of segments and arcs
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Path2D:
    """A planar path: pieces in driving order, each a straight segment or a circular arc.

    All arrays have one entry per piece.  ``x0, y0, x1, y1`` are the piece's
    start and end points [m] (for arcs they follow from the circle and the
    angles).  ``cx, cy, r, a0, a1`` describe arcs (NaN for segments).
    ``owner`` is a free integer label per piece (the map agent stores the
    obstacle the robot is driving round, -1 on its own line).
    """

    kind: np.ndarray
    x0: np.ndarray
    y0: np.ndarray
    x1: np.ndarray
    y1: np.ndarray
    cx: np.ndarray
    cy: np.ndarray
    r: np.ndarray
    a0: np.ndarray
    a1: np.ndarray
    owner: np.ndarray

    @classmethod
    def empty(cls) -> "Path2D":
        z = np.zeros(0)
        return cls(np.zeros(0, np.int8), z, z, z, z, z, z, z, z, z, np.zeros(0, np.int64))

    @classmethod
    def segments(cls, x0, y0, x1, y1, owner=-1) -> "Path2D":
        """Straight pieces from (x0, y0) to (x1, y1)."""
        x0, y0, x1, y1 = (np.atleast_1d(np.asarray(v, float)) for v in (x0, y0, x1, y1))
        n = x0.size
        nan = np.full(n, np.nan)
        return cls(np.zeros(n, np.int8), x0, y0, x1, y1, nan, nan, nan, nan, nan, np.broadcast_to(np.asarray(owner, np.int64), (n,)).copy())

    @classmethod
    def arcs(cls, cx, cy, r, a0, a1, owner=-1) -> "Path2D":
        """Arc pieces on circles (cx, cy, r) from angle a0 to a1 [rad]."""
        cx, cy, r, a0, a1 = (np.atleast_1d(np.asarray(v, float)) for v in (cx, cy, r, a0, a1))
        n = cx.size
        return cls(np.ones(n, np.int8), cx + r * np.cos(a0), cy + r * np.sin(a0), cx + r * np.cos(a1), cy + r * np.sin(a1),
                   cx, cy, r, a0, a1, np.broadcast_to(np.asarray(owner, np.int64), (n,)).copy())

    @staticmethod
    def concat(paths) -> "Path2D":
        paths = [p for p in paths if p.n]
        if not paths:
            return Path2D.empty()
        return Path2D(*(np.concatenate([getattr(p, f) for p in paths]) for f in _FIELDS))

    def take(self, idx) -> "Path2D":
        return Path2D(*(getattr(self, f)[idx] for f in _FIELDS))

    @property
    def n(self) -> int:
        return int(self.kind.size)

    @property
    def lengths(self) -> np.ndarray:
        """Length of each piece [m]."""
        seg = np.hypot(self.x1 - self.x0, self.y1 - self.y0)
        arc = np.abs(self.a1 - self.a0) * self.r
        return np.where(self.kind == ARC, arc, seg)

    @property
    def length(self) -> float:
        """Total length [m]."""
        return float(self.lengths.sum())

    def bounds(self):
        """Per-piece bounding boxes (xmin, xmax, ymin, ymax) [m]."""
        xmin = np.minimum(self.x0, self.x1)
        xmax = np.maximum(self.x0, self.x1)
        ymin = np.minimum(self.y0, self.y1)
        ymax = np.maximum(self.y0, self.y1)
        a = self.kind == ARC
        if np.any(a):
            # an arc reaches its circle's extreme in a direction it sweeps through
            for k, (dx, dy) in enumerate(((1, 0), (0, 1), (-1, 0), (0, -1))):
                ang = k * np.pi / 2
                lo = np.minimum(self.a0[a], self.a1[a])
                hit = np.mod(ang - lo, 2 * np.pi) <= np.abs(self.a1[a] - self.a0[a])
                ext_x = self.cx[a] + dx * self.r[a]
                ext_y = self.cy[a] + dy * self.r[a]
                if dx:
                    tgt = xmax if dx > 0 else xmin
                    fn = np.maximum if dx > 0 else np.minimum
                    tgt[a] = np.where(hit, fn(tgt[a], ext_x), tgt[a])
                else:
                    tgt = ymax if dy > 0 else ymin
                    fn = np.maximum if dy > 0 else np.minimum
                    tgt[a] = np.where(hit, fn(tgt[a], ext_y), tgt[a])
        return xmin, xmax, ymin, ymax

    def transformed(self, ox, oy, heading) -> "Path2D":
        """The path rotated by ``heading`` [rad] and translated by (ox, oy) [m]."""
        c, s = np.cos(heading), np.sin(heading)

        def tx(x, y):
            return ox + c * x - s * y, oy + s * x + c * y

        x0, y0 = tx(self.x0, self.y0)
        x1, y1 = tx(self.x1, self.y1)
        cx, cy = tx(self.cx, self.cy)
        return Path2D(self.kind, x0, y0, x1, y1, cx, cy, self.r, self.a0 + heading, self.a1 + heading, self.owner)

    def points(self, max_step_angle: float = np.pi / 36) -> np.ndarray:
        """Vertices (N, 2) [m] of a polyline through the path (arcs split every ``max_step_angle``)."""
        out = [np.array([[self.x0[0], self.y0[0]]])] if self.n else [np.zeros((0, 2))]
        for i in range(self.n):
            if self.kind[i] == ARC:
                k = max(1, int(np.ceil(abs(self.a1[i] - self.a0[i]) / max_step_angle)))
                a = np.linspace(self.a0[i], self.a1[i], k + 1)[1:]
                out.append(np.stack([self.cx[i] + self.r[i] * np.cos(a), self.cy[i] + self.r[i] * np.sin(a)], axis=1))
            else:
                out.append(np.array([[self.x1[i], self.y1[i]]]))
        return np.concatenate(out)


_FIELDS = ("kind", "x0", "y0", "x1", "y1", "cx", "cy", "r", "a0", "a1", "owner")


def ranges_to_pairs(starts, stops):
    """Flatten ranges [starts[i], stops[i]) into (row i, column j) index pairs."""
    counts = np.maximum(stops - starts, 0)
    total = int(counts.sum())
    if total == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    rows = np.repeat(np.arange(starts.size), counts)
    offs = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    return rows, np.repeat(starts, counts) + offs


def discs_touching_path(path: Path2D, cx, cy, R, tol: float = 0.0, axis_y: float | None = 0.0):
    """Which discs the path comes closer to than their radius: dist(centre, path) < R - tol.

    This is the numpy sort-and-search contact index used by the map agent.
    Segments lying on the line y = ``axis_y`` (the robot's own line in the leg
    frame) are handled as one sorted set of intervals; every other piece is
    matched with the discs whose centres fall in its x-range (discs sorted by
    x, ``searchsorted``), and exact distances are computed for those pairs.

    Parameters
    ----------
    path : Path2D
    cx, cy : array_like
        Disc centres [m].
    R : array_like
        Disc radii [m] (already inflated by half the footprint width).
    tol : float
        A disc is touched when the distance is below ``R - tol`` [m] (a path
        that hugs a disc, at exactly R, does not touch it for tol > 0).
    axis_y : float or None
        y of the axis line whose segments get the interval treatment; None
        treats all pieces generically.

    Returns
    -------
    ndarray of bool
        One flag per disc.
    """
    cx = np.asarray(cx, float)
    cy = np.asarray(cy, float)
    R = np.broadcast_to(np.asarray(R, float), cx.shape)
    hit = np.zeros(cx.size, dtype=bool)
    if cx.size == 0 or path.n == 0:
        return hit
    Rt = R - tol
    on_axis = np.zeros(path.n, bool)
    if axis_y is not None:
        on_axis = (path.kind == SEGMENT) & (path.y0 == axis_y) & (path.y1 == axis_y)
    if np.any(on_axis):
        lo = np.minimum(path.x0[on_axis], path.x1[on_axis])
        hi = np.maximum(path.x0[on_axis], path.x1[on_axis])
        order = np.argsort(lo)
        lo, hi = lo[order], hi[order]
        hi = np.maximum.accumulate(hi)
        dy = np.abs(cy - axis_y)
        near = dy < Rt
        h = np.sqrt(np.maximum(Rt * Rt - dy * dy, 0.0))
        # disc touches interval k if lo_k < cx + h and hi_k > cx - h; check the
        # last interval starting before cx + h (hi is a running max)
        k = np.searchsorted(lo, cx + h, side="left") - 1
        ok = near & (k >= 0)
        ok[ok] &= hi[k[ok]] > (cx - h)[ok]
        # a disc that straddles only a point of an interval end is not touched
        # (strict <): the check above is strict on both ends.
        hit |= ok
    gen = ~on_axis
    if np.any(gen):
        p = path.take(np.nonzero(gen)[0])
        xmin, xmax, ymin, ymax = p.bounds()
        order = np.argsort(cx)
        xs = cx[order]
        rmax = float(Rt.max())
        starts = np.searchsorted(xs, xmin - rmax, side="left")
        stops = np.searchsorted(xs, xmax + rmax, side="right")
        rows, cols = ranges_to_pairs(starts, stops)
        if rows.size:
            j = order[cols]
            keep = ~hit[j] & (cy[j] > ymin[rows] - Rt[j]) & (cy[j] < ymax[rows] + Rt[j]) & (cx[j] > xmin[rows] - Rt[j]) & (cx[j] < xmax[rows] + Rt[j])
            rows, j = rows[keep], j[keep]
            if rows.size:
                dist = np.empty(rows.size)
                isarc = p.kind[rows] == ARC
                s = ~isarc
                dist[s] = point_segment_distance(cx[j[s]], cy[j[s]], p.x0[rows[s]], p.y0[rows[s]], p.x1[rows[s]], p.y1[rows[s]])
                a = isarc
                dist[a] = point_arc_distance(cx[j[a]], cy[j[a]], p.cx[rows[a]], p.cy[rows[a]], p.r[rows[a]], p.a0[rows[a]], p.a1[rows[a]])
                touched = j[dist < Rt[j]]
                hit[touched] = True
    return hit


# ----------------------------------------------------------------------------
# The k-d tree index
# ----------------------------------------------------------------------------
class DiscIndex:
    """A scipy ``cKDTree`` over disc centres.

    Parameters
    ----------
    centers : array_like, shape (n, 2)
        Disc centres [m].
    radii : array_like, shape (n,)
        Disc radii [m].
    """

    def __init__(self, centers, radii):
        from scipy.spatial import cKDTree

        self.centers = np.asarray(centers, float).reshape(-1, 2)
        self.radii = np.broadcast_to(np.asarray(radii, float), (self.centers.shape[0],)).copy()
        self.rmax = float(self.radii.max()) if self.radii.size else 0.0
        self._tree = cKDTree(self.centers) if self.radii.size else None

    def __len__(self) -> int:
        return int(self.radii.size)

    def overlapping_pairs(self, slack: float = 0.0) -> np.ndarray:
        """Pairs (k, 2), i < j, of discs closer than r_i + r_j + slack [m]."""
        if self._tree is None:
            return np.zeros((0, 2), np.int64)
        pairs = self._tree.query_pairs(2.0 * self.rmax + slack, output_type="ndarray")
        if pairs.size == 0:
            return pairs.reshape(0, 2)
        d = np.hypot(*(self.centers[pairs[:, 0]] - self.centers[pairs[:, 1]]).T)
        return pairs[d < self.radii[pairs[:, 0]] + self.radii[pairs[:, 1]] + slack]

    def touching_discs(self, centers, radii, slack: float = 0.0):
        """Pairs (query k, disc i) where query disc k overlaps indexed disc i."""
        centers = np.asarray(centers, float).reshape(-1, 2)
        radii = np.broadcast_to(np.asarray(radii, float), (centers.shape[0],))
        if self._tree is None or centers.shape[0] == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        lists = self._tree.query_ball_point(centers, radii + self.rmax + slack)
        k = np.repeat(np.arange(centers.shape[0]), [len(v) for v in lists])
        i = np.fromiter((x for v in lists for x in v), dtype=np.int64, count=k.size)
        if k.size:
            d = np.hypot(*(centers[k] - self.centers[i]).T)
            keep = d < radii[k] + self.radii[i] + slack
            k, i = k[keep], i[keep]
        return k, i

    def segments_touching(self, p0, p1, half_width: float = 0.0):
        """Pairs (segment k, disc i) with dist(centre_i, segment_k) < r_i + half_width.

        Parameters
        ----------
        p0, p1 : array_like, shape (m, 2)
            Segment end points [m].
        half_width : float
            Half the footprint width [m] (the sweep's radius).
        """
        p0 = np.asarray(p0, float).reshape(-1, 2)
        p1 = np.asarray(p1, float).reshape(-1, 2)
        if self._tree is None or p0.shape[0] == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        mid = 0.5 * (p0 + p1)
        half = 0.5 * np.hypot(*(p1 - p0).T)
        lists = self._tree.query_ball_point(mid, half + half_width + self.rmax)
        k = np.repeat(np.arange(p0.shape[0]), [len(v) for v in lists])
        i = np.fromiter((x for v in lists for x in v), dtype=np.int64, count=k.size)
        if k.size:
            d = point_segment_distance(self.centers[i, 0], self.centers[i, 1], p0[k, 0], p0[k, 1], p1[k, 0], p1[k, 1])
            keep = d < self.radii[i] + half_width
            k, i = k[keep], i[keep]
        return k, i
