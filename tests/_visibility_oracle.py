"""Exact shortest path in the plane among open keep-out discs: the tangent visibility graph (test oracle).

Independent of the planner (no rovsim imports).  The free space is the plane
(optionally intersected with an axis-aligned rectangle, the corridor) minus
the union of the *open* discs |x - c_i| < R_i; the path may touch a disc's
boundary.  A shortest path in such a space is a taut string: straight
segments, each tangent at both ends to a disc (or ending at A or B), joined
by arcs of disc boundaries.  It never follows the rectangle's walls nor
passes through a point where two circles cross, since both are convex
corners of the free space, which a taut string does not touch.

The graph
---------
* nodes: A, B, and every tangent point: the two tangent points of the lines
  through A (and B) tangent to each circle, and the 2 + 2 tangent points of
  the external and internal common tangents of each pair of circles (each
  segment gets its own pair of nodes, tagged with its circles and angles);
* straight edges: each such tangent segment (and A-B), kept only if it
  enters no open disc (exact point-segment distance >= R_k - tol for every
  k) and both ends lie in the rectangle (convex, so then the whole segment
  does);
* arc edges: along each circle, between angularly consecutive nodes on it
  (cyclically), kept only if the arc meets none of the circle's *blocked
  intervals*: the open angular intervals of the circle lying inside another
  disc (or outside the rectangle).  So an arc is always on the boundary of
  the union (and inside the corridor).  A point node strictly inside a
  blocked interval gets no arc and no straight edge (its segment would enter
  that disc).

Dijkstra (heapq) from A; B unreachable means "no path" (A or B enclosed by a
ring, or a wall of discs across the corridor).  A or B strictly inside a disc
or outside the rectangle also gives "no path".

Tangent geometry (unit vector u(a) = (cos a, sin a), centre distance
L = |c_j - c_i|, direction angle th of c_j - c_i):
* from a point P at distance d > R from c at angle phi (of P - c): the
  tangent points are c + R u(phi +- acos(R / d)) (right angle at the tangent
  point: cos = R / d);
* external tangent: a line with unit normal n tangent to both circles on the
  same side has n.c_i + R_i = n.c_j + R_j, so n.(c_j - c_i) = R_i - R_j:
  n = u(th +- acos((R_i - R_j) / L)) (needs L > |R_i - R_j|), touching at
  c_i + R_i n and c_j + R_j n;
* internal tangent: n.c_i + R_i = n.c_j - R_j, so n.(c_j - c_i) = R_i + R_j:
  n = u(th +- acos((R_i + R_j) / L)) (needs L > R_i + R_j), touching at
  c_i + R_i n and c_j - R_j n.
Blocked interval of circle i by disc k (L = |c_k - c_i|,
|R_i - R_k| < L < R_i + R_k): centred on the angle of c_k - c_i, half-width
acos((L^2 + R_i^2 - R_k^2) / (2 L R_i)) (law of cosines); all of circle i if
L + R_i <= R_k; none if the circles do not cross otherwise.  Blocked by a wall
{m.x > b} (m a unit outward normal of angle psi): cos(a - psi) > (b - m.c) / R.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * math.pi

__all__ = ["OracleResult", "shortest_path", "segment_point_distance"]


@dataclass
class OracleResult:
    """``length`` [m] of the shortest path (inf when none); ``path``: its graph vertices (A, tangent
    points, B: consecutive vertices on one circle are joined by an arc of it, others by a segment);
    ``nodes``, ``edges``: size of the graph."""

    length: float
    path: np.ndarray
    reachable: bool
    nodes: int
    edges: int


def segment_point_distance(P, Q, C):
    """Distances of points C (m, 2) to the segments P -> Q (n, 2) each: (n, m)."""
    P = np.asarray(P, float).reshape(-1, 2)
    Q = np.asarray(Q, float).reshape(-1, 2)
    C = np.asarray(C, float).reshape(-1, 2)
    d = Q - P  # (n, 2)
    dd = np.einsum("ij,ij->i", d, d)[:, None]  # (n, 1)
    w = C[None, :, :] - P[:, None, :]  # (n, m, 2)
    s = np.einsum("nmk,nk->nm", w, d)
    s = np.where(dd > 0, s / np.where(dd > 0, dd, 1.0), 0.0)
    s = np.clip(s, 0.0, 1.0)
    foot = P[:, None, :] + s[..., None] * d[:, None, :]
    return np.hypot(*(C[None, :, :] - foot).transpose(2, 0, 1))


def _blocked_intervals(c, R, i, rect):
    """Blocked open angular intervals (centre, half-width) of circle i; half-width >= pi: all of it."""
    out = []
    ci, Ri = c[i], R[i]
    for k in range(len(R)):
        if k == i:
            continue
        L = math.hypot(*(c[k] - ci))
        if L + Ri <= R[k]:  # circle i inside (or on) disc k: all blocked
            out.append((0.0, math.pi + 1.0))
        elif L < Ri + R[k] and L > Ri - R[k]:
            cosb = (L * L + Ri * Ri - R[k] * R[k]) / (2.0 * L * Ri)
            out.append((math.atan2(*(c[k] - ci)[::-1]), math.acos(max(-1.0, min(1.0, cosb)))))
    if rect is not None:
        x0, x1, y0, y1 = rect
        for psi, m, b in ((0.0, (1.0, 0.0), x1), (math.pi, (-1.0, 0.0), -x0),
                          (0.5 * math.pi, (0.0, 1.0), y1), (-0.5 * math.pi, (0.0, -1.0), -y0)):
            s = (b - (m[0] * ci[0] + m[1] * ci[1])) / Ri
            if s <= -1.0:
                out.append((0.0, math.pi + 1.0))
            elif s < 1.0:
                out.append((psi, math.acos(s)))
    return out


def _arc_free(a0, span, blocked, tol):
    """True when the ccw arc [a0, a0 + span] meets no open blocked interval (shrunk by ``tol`` [rad])."""
    for g, beta in blocked:
        if beta >= math.pi:
            return False
        g0 = (g - a0) % TWO_PI
        for gg in (g0 - TWO_PI, g0, g0 + TWO_PI):
            if gg - beta < span - tol and gg + beta > tol:
                return False
    return True


def shortest_path(A, B, centers, radii, rect=None, tol=1e-9) -> OracleResult:
    """Exact shortest path A -> B avoiding the open discs (centers (n, 2), radii (n,)) [m].

    ``rect`` = (x0, x1, y0, y1): the path must also stay in this rectangle (None: the whole plane).
    ``tol`` [m]: a segment may come this much inside a disc (rounding of tangency).
    """
    A = np.asarray(A, float).reshape(2)
    B = np.asarray(B, float).reshape(2)
    c = np.asarray(centers, float).reshape(-1, 2)
    R = np.asarray(radii, float).reshape(-1)
    n = R.size

    def inside_rect(P):
        P = np.atleast_2d(P)
        if rect is None:
            return np.ones(P.shape[0], bool)
        x0, x1, y0, y1 = rect
        return (P[:, 0] >= x0 - tol) & (P[:, 0] <= x1 + tol) & (P[:, 1] >= y0 - tol) & (P[:, 1] <= y1 + tol)

    none = OracleResult(math.inf, np.zeros((0, 2)), False, 0, 0)
    for P in (A, B):
        if n and np.any(np.hypot(*(c - P).T) < R - tol):
            return none
        if not inside_rect(P)[0]:
            return none

    # nodes: 0 = A, 1 = B, then tangent points (circle, angle)
    pts = [A, B]
    circ = [-1, -1]
    ang = [0.0, 0.0]
    seg_a, seg_b = [], []  # candidate straight edges (node ids)

    def add_node(i, a):
        pts.append(c[i] + R[i] * np.array([math.cos(a), math.sin(a)]))
        circ.append(i)
        ang.append(a % TWO_PI)
        return len(pts) - 1

    seg_a.append(0)
    seg_b.append(1)
    for site in (0, 1):
        P = pts[site]
        for i in range(n):
            d = math.hypot(*(P - c[i]))
            if d <= R[i]:
                continue
            phi = math.atan2(P[1] - c[i][1], P[0] - c[i][0])
            al = math.acos(R[i] / d)
            for sgn in (1.0, -1.0):
                seg_a.append(site)
                seg_b.append(add_node(i, phi + sgn * al))
    for i in range(n):
        for j in range(i + 1, n):
            v = c[j] - c[i]
            L = math.hypot(*v)
            if L == 0.0:
                continue
            th = math.atan2(v[1], v[0])
            if L > abs(R[i] - R[j]):  # external tangents: same normal on both circles
                be = math.acos((R[i] - R[j]) / L)
                for sgn in (1.0, -1.0):
                    a = th + sgn * be
                    seg_a.append(add_node(i, a))
                    seg_b.append(add_node(j, a))
            if L > R[i] + R[j]:  # internal tangents: opposite normals
                be = math.acos((R[i] + R[j]) / L)
                for sgn in (1.0, -1.0):
                    a = th + sgn * be
                    seg_a.append(add_node(i, a))
                    seg_b.append(add_node(j, a + math.pi))
    pts = np.array(pts)
    circ = np.array(circ)
    ang = np.array(ang)
    seg_a = np.array(seg_a)
    seg_b = np.array(seg_b)

    adj = [[] for _ in range(len(pts))]
    # straight edges: both ends in the rectangle, and no disc entered
    P, Q = pts[seg_a], pts[seg_b]
    ok = inside_rect(P) & inside_rect(Q)
    if n:
        dist = segment_point_distance(P, Q, c)
        ok &= np.all(dist >= R[None, :] - tol, axis=1)
    lens = np.hypot(*(Q - P).T)
    n_edges = 0
    for a, b, w in zip(seg_a[ok].tolist(), seg_b[ok].tolist(), lens[ok].tolist()):
        adj[a].append((b, w))
        adj[b].append((a, w))
        n_edges += 1
    # arc edges between angularly consecutive nodes of each circle, on the boundary of the union
    for i in range(n):
        ids = np.nonzero(circ == i)[0]
        if ids.size < 2:
            continue
        ids = ids[np.argsort(ang[ids], kind="stable")]
        blocked = _blocked_intervals(c, R, i, rect)
        atol = tol / R[i]
        for k in range(ids.size):
            u, w = ids[k], ids[(k + 1) % ids.size]
            a0 = ang[u]
            span = (ang[w] - a0) % TWO_PI
            if _arc_free(a0, span, blocked, atol):
                length = R[i] * span
                adj[u].append((w, length))
                adj[w].append((u, length))
                n_edges += 1

    # Dijkstra from A
    dist = np.full(len(pts), math.inf)
    prev = np.full(len(pts), -1)
    dist[0] = 0.0
    heap = [(0.0, 0)]
    while heap:
        du, u = heapq.heappop(heap)
        if du > dist[u]:
            continue
        if u == 1:
            break
        for v, w in adj[u]:
            nd = du + w
            if nd < dist[v]:
                dist[v] = nd
                prev[v] = u
                heapq.heappush(heap, (nd, v))
    if not math.isfinite(dist[1]):
        return OracleResult(math.inf, np.zeros((0, 2)), False, len(pts), n_edges)
    path = [1]
    while path[-1] != 0:
        path.append(int(prev[path[-1]]))
    return OracleResult(float(dist[1]), pts[path[::-1]], True, len(pts), n_edges)
