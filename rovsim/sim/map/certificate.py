r"""Exact certificates that a map-mode leg A -> B is blocked.

The question
------------
A leg A -> B is driven inside the corridor of its leg frame (t along A -> B,
A at t = 0, B at t = D; d to the left): the open rectangle
:math:`R = (t_{lo}, t_{hi}) \times (-W, W)`.  The robot's centre may not enter
the open keep-out disc :math:`|x - c_i| < R_i` of any rock or ditch too large
to cross, nor any slope cell in which no heading is allowed.  The free space is

.. math::

    F = R \setminus \Big(\bigcup_i \{|x - c_i| < R_i\} \cup \bigcup_k Q_k\Big),

with :math:`Q_k` the half-open square :math:`[i a, (i+1) a) \times [j a, (j+1) a)`
(world frame) of an impassable cell.  A *certificate* proves that A and B lie
in different connected components of F: no path of any shape, at any
resolution, within this corridor.  In a passable cell the heading limits are
ignored (every heading is taken as allowed) and cells not given are taken as
passable: both only enlarge F, so a certificate for this F holds for the real
problem a fortiori.

The graph
---------
Nodes are the keep-out discs, the impassable cells and one node "outside" (the
complement :math:`O = \mathbb{R}^2 \setminus R` of the open rectangle, a
closed, connected set that does not meet the segment AB since A and B lie in
R).  Two obstacles are joined when their union contains a polyline between
them, and each edge carries that polyline (leg frame):

- disc i - disc j, when :math:`|c_i - c_j| < R_i + R_j - \epsilon` (ε =
  :data:`EPS`): the segment :math:`c_i \to c_j`;
- disc i - cell k, when :math:`\mathrm{dist}(c_i, \bar Q_k) < R_i - \epsilon`:
  :math:`c_i \to p \to` the centre of k, p the nearest point of the closed square;
- cell k - cell l, when they share an edge (not only a corner): centre to centre;
- disc i - outside, when the signed distance δ of :math:`c_i` to the walls
  (negative outside) is below :math:`R_i - \epsilon`: :math:`c_i` to the point
  ε/2 beyond the nearest wall along its normal;
- cell k - outside, when a corner of k pulled ε into k lies at least ε outside
  the rectangle: centre to that point.

Each polyline lies in the union of its two obstacles (a segment between two
strictly overlapping discs is covered by the two radii along it; the segment
from a point of the closed square to the centre lies in the open square,
which is inside the half-open cell, except for its first point, which is in
the disc).  The margin ε keeps every polyline at least about 0.4 ε inside the
obstacles, far more than the rounding of coordinates (about 1e-13 m for
coordinates of 1e3 m), so the polylines computed in floating point lie in the
obstacles too.

*Corner contact.*  Two impassable cells that meet only at a corner are not
joined.  With half-open cells the shared corner of cells (i+1, j) and (i, j+1)
belongs to cell (i+1, j+1): if that cell and cell (i, j) are passable a robot
drives diagonally through the corner, so joining the two would be unsound.
(For the other diagonal the corner is blocked, but only at one point, and the
method does not claim it.)  Contacts within ε (tangencies) are not claimed
either: the result is then None.  Both omissions only drop edges, which can
never create a certificate.

Each edge is labelled with the parity of the crossings of its polyline with
the segment AB: a segment PQ (leg frame) counts when P and Q lie on different
sides of the line d = 0, a vertex with d >= 0 counting as above (the
half-open rule of the crossing-number test), and the crossing abscissa lies in
(0, D).  An edge whose polyline passes within ε of A or B is dropped (its
label would hang on rounding).

Why an odd cycle proves separation (soundness)
----------------------------------------------
Concatenating the polylines of a cycle, and joining consecutive visits to
"outside" by paths in O, gives a closed curve γ in the obstacles that does not
pass through A or B.  For a closed polygon and points off it, the
crossing-number test is exact: the number of its segments crossing the ray
from A in the +t direction (half-open rule) has the parity of the winding
number w(γ, A), and likewise for B; the difference of the two counts is the
number of crossings with t in (0, D] -- exactly the labels' sum (a crossing at
t = 0 or D would put A or B on γ, and a path in O never meets AB).  So an odd
cycle has w(γ, A) ≢ w(γ, B) (mod 2), and A and B lie in different components
of :math:`\mathbb{R}^2 \setminus \gamma` (the winding number is constant on
each).  F is disjoint from γ, so every component of F lies inside one
component of the complement of γ: A and B are separated in F.  This is the
Jordan-curve argument; nothing is sampled.

When A or B itself lies in an obstacle (more than ε inside a disc, or more
than ε inside an impassable cell) the result is of kind "start_covered" or
"goal_covered", with the covering obstacle as its only member: there is no
path because the robot cannot stand there, which is not a separation.

Why an odd cycle is found when A and B are separated (completeness)
-------------------------------------------------------------------
By Alexander duality on the sphere, A and B are separated by the obstacle set
iff some 1-cycle in it has odd intersection number with AB.  For a union of
convex sets (discs, squares) every 1-cycle is homologous to a cycle of the
nerve's 1-skeleton (nerve theorem: all intersections are convex), and the
intersection number with AB is a homology invariant, so some graph cycle is
odd.  A graph with Z2 edge labels has an odd cycle iff the labels are not of
the form p(u) + p(v) -- iff the connected component containing some node v
also contains v's second copy in the double cover (the graph on (node,
parity) pairs in which edge (u, v, l) joins (u, s) to (v, s + l)).  The
search is complete up to the omissions above (contacts within ε, corner
contacts, and the outside node, which is not convex: a disc containing a
whole corner of the rectangle meets it in a non-contractible set).  There it
may return None for a blocked leg; it never returns a certificate for an open
one.

Search
------
Overlapping discs are found with :class:`scipy.spatial.cKDTree` (discs binned
by radius so that a few large discs do not widen every query), then filtered
exactly; the double cover's components come from
:func:`scipy.sparse.csgraph.connected_components` and the shortest odd closed
walk through one node of a bad component from a breadth-first search
(:func:`scipy.sparse.csgraph.breadth_first_order`), reduced to a simple odd
cycle.  Cycles that do not use "outside" are looked for first: such a
certificate holds for every corridor width.  Measured with ``python -m
rovsim.sim.map.certificate`` (:func:`_benchmark`: 40,000 discs, R = 0.25 m +
exponential, in a 1000 m x 50 m corridor, plus 54,000 slope cells, one core):
0.30-0.41 s at covering number 0.87 (no certificate: both searches run to the
end), 0.16-0.33 s at 1.3 (a ring of 28 discs round A is found).

Units: lengths [m], angles [rad].  A, B, the disc centres and the cells are in
the world frame; the corridor rectangle is given in the leg frame of A -> B.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components
from scipy.spatial import cKDTree

__all__ = ["EPS", "SlopeCells", "Certificate", "cell_impassable", "separation_certificate"]

#: Margin [m] by which contacts must be strict to be claimed, and the least
#: clearance of a certificate's curve from A and B.  Rounding of leg-frame
#: coordinates up to 1e5 m is about 1e-11 m.
EPS = 1e-9


def cell_impassable(g, theta_up, theta_dn, theta_cs):
    r"""Whether no heading at all is allowed in a slope cell.

    Parameters
    ----------
    g : array_like, shape (..., 2)
        Slope vectors of the cells [rad].
    theta_up, theta_dn, theta_cs : float
        Largest allowed pitch up, pitch down and roll [rad], all >= 0.

    Returns
    -------
    numpy.ndarray of bool, shape (...)
        True where every heading violates a limit.

    Notes
    -----
    With :math:`G = |g|` and φ the angle between the heading u and g, the
    pitch is :math:`g \cdot u = G \cos\varphi` and the roll is
    :math:`|g \times u| = G |\sin\varphi|`.  As u turns, :math:`c = \cos\varphi`
    takes every value of [-1, 1], with :math:`|\sin\varphi| = \sqrt{1 - c^2}`.
    The roll limit allows :math:`G^2 (1 - c^2) \le \theta_{cs}^2`, i.e. every c
    when :math:`G \le \theta_{cs}`, else :math:`|c| \ge k` with
    :math:`k G = \sqrt{G^2 - \theta_{cs}^2}`.  The pitch limits allow
    :math:`-\theta_{dn} \le G c \le \theta_{up}`, an interval containing c = 0.
    So when :math:`G \le \theta_{cs}` the heading across the slope (c = 0) is
    allowed; otherwise c = k is allowed iff :math:`kG \le \theta_{up}` and c = -k
    iff :math:`kG \le \theta_{dn}`, and any other allowed c would need a larger
    |c|, hence a larger pitch.  The cell is impassable iff

    .. math::

        G^2 > \theta_{cs}^2 + \max(\theta_{up}, \theta_{dn})^2 ,

    which also covers :math:`G \le \theta_{cs}` (then the inequality fails).
    """
    g = np.asanyarray(g, dtype=float)
    if g.shape[-1:] != (2,):
        raise ValueError(f"g must have shape (..., 2), got {g.shape}")
    lims = np.array([theta_up, theta_dn, theta_cs], float)
    if not np.all(np.isfinite(lims) & (lims >= 0)):
        raise ValueError(f"limits theta_up, theta_dn, theta_cs = {lims.tolist()} must be finite and >= 0 [rad]")
    G2 = g[..., 0] ** 2 + g[..., 1] ** 2
    return G2 > theta_cs ** 2 + max(theta_up, theta_dn) ** 2


@dataclass(frozen=True, eq=False)
class SlopeCells:
    """Slope cells of a region (world frame).

    Attributes
    ----------
    side : float
        Side a of the square cells [m]; cell (i, j) covers [i a, (i+1) a) x [j a, (j+1) a).
    ij : numpy.ndarray, shape (n, 2), int
        Cell indices (i, j), distinct.
    g : numpy.ndarray, shape (n, 2)
        Slope vectors [rad].
    theta_up, theta_dn, theta_cs : float
        Limits of pitch up, pitch down and roll [rad].
    """

    side: float
    ij: np.ndarray
    g: np.ndarray
    theta_up: float
    theta_dn: float
    theta_cs: float

    def __post_init__(self):
        ij = np.asarray(self.ij, dtype=np.int64).reshape(-1, 2)
        g = np.asarray(self.g, dtype=float).reshape(-1, 2)
        problems = []
        if not (np.isfinite(self.side) and self.side > 0):
            problems.append(f"side = {self.side!r} must be a finite length > 0 [m]")
        if ij.shape != g.shape:
            problems.append(f"ij {ij.shape} and g {g.shape} must have the same shape (n, 2)")
        if not np.all(np.isfinite(g)):
            problems.append("g must be finite")
        for name in ("theta_up", "theta_dn", "theta_cs"):
            val = getattr(self, name)
            if not (np.isfinite(val) and val >= 0):
                problems.append(f"{name} = {val!r} must be finite and >= 0 [rad]")
        if ij.shape[0] and np.unique(ij, axis=0).shape[0] != ij.shape[0]:
            problems.append("cell indices ij must be distinct")
        if problems:
            raise ValueError("SlopeCells: " + "; ".join(problems))
        ij.setflags(write=False)
        g.setflags(write=False)
        object.__setattr__(self, "ij", ij)
        object.__setattr__(self, "g", g)

    @classmethod
    def from_grid(cls, gvec, cx0, cy0, side, theta_up, theta_dn, theta_cs) -> "SlopeCells":
        """Cells cx0.., cy0.. of a grid of slope vectors ``gvec`` (nx, ny, 2) [rad] (the planner's ``Scene`` layout)."""
        gvec = np.asarray(gvec, float)
        I, J = np.meshgrid(np.arange(gvec.shape[0]) + int(cx0), np.arange(gvec.shape[1]) + int(cy0), indexing="ij")
        return cls(side, np.stack([I.ravel(), J.ravel()], axis=1), gvec.reshape(-1, 2), theta_up, theta_dn, theta_cs)

    def impassable(self) -> np.ndarray:
        """Boolean mask of the cells in which no heading is allowed (:func:`cell_impassable`)."""
        return cell_impassable(self.g, self.theta_up, self.theta_dn, self.theta_cs)


@dataclass(frozen=True, eq=False)
class Certificate:
    """Proof that a leg cannot be driven (see the module docstring).

    Attributes
    ----------
    kind : str
        "separates" (a chain across the corridor, from wall to wall),
        "encloses_A" / "encloses_B" (a closed ring with odd winding number
        round A / B: it separates that point from B / A and from infinity, for
        every corridor width), "start_covered" / "goal_covered" (A / B lies
        inside the single member).
    chain : tuple of (str, int)
        The members in cycle order (the last is joined to the first):
        ("disc", index into the disc arrays), ("cell", index into
        ``cells.ij``) or ("outside", -1).
    disc_index, disc_centres, disc_radii : numpy.ndarray
        The chain's discs in chain order: indices, world centres [m], radii [m].
    cell_index, cell_ij, cell_g : numpy.ndarray
        The chain's cells in chain order: indices into ``cells``, cell indices
        (i, j), slope vectors [rad].
    uses_walls : bool
        The chain passes through "outside": the verdict is "blocked within
        this corridor" only.
    t_range, d_range : tuple of float
        Leg-frame extent of the chain's obstacles [m].
    crossings : int
        Crossings of the certificate's curve with the segment AB (odd).
    curve : numpy.ndarray, shape (m, 2)
        The closed curve, world frame [m]; a row of NaN marks a passage through
        "outside" (the corridor's complement).
    D, W : float
        Leg length and corridor half-width [m].
    """

    kind: str
    chain: tuple
    disc_index: np.ndarray
    disc_centres: np.ndarray
    disc_radii: np.ndarray
    cell_index: np.ndarray
    cell_ij: np.ndarray
    cell_g: np.ndarray
    uses_walls: bool
    t_range: tuple
    d_range: tuple
    crossings: int
    curve: np.ndarray = field(repr=False)
    D: float = 0.0
    W: float = 0.0

    @property
    def verdict(self) -> str:
        """What the certificate shows, in words."""
        if self.kind in ("start_covered", "goal_covered"):
            site = "A" if self.kind == "start_covered" else "B"
            return f"{site} lies inside an obstacle ({self.chain[0][0]} {self.chain[0][1]})"
        where = f"t in [{self.t_range[0]:.3f}, {self.t_range[1]:.3f}] m"
        n = len(self.chain)
        if self.uses_walls:
            return f"blocked within W = {self.W:g} m: a chain of {n} obstacles from wall to wall, {where}"
        site = "A" if self.kind == "encloses_A" else "B"
        return f"blocked: a ring of {n} obstacles encloses {site} (any corridor width), {where}"

    def to_dict(self) -> dict:
        """Plain-Python form for JSON."""
        return {"kind": self.kind, "verdict": self.verdict, "chain": [list(m) for m in self.chain],
                "disc_index": self.disc_index.tolist(), "disc_centres": self.disc_centres.tolist(),
                "disc_radii": self.disc_radii.tolist(), "cell_index": self.cell_index.tolist(),
                "cell_ij": self.cell_ij.tolist(), "cell_g": self.cell_g.tolist(), "uses_walls": self.uses_walls,
                "t_range": list(self.t_range), "d_range": list(self.d_range), "crossings": self.crossings,
                "curve": [None if not np.all(np.isfinite(q)) else [float(q[0]), float(q[1])] for q in self.curve],
                "D": self.D, "W": self.W}

    def problems(self, A, B, rect, disc_centres, disc_radii, cells: SlopeCells | None = None, eps: float = EPS) -> list:
        """Re-check the certificate against the scene; return what is wrong (empty: valid).

        Independent of the search: it rebuilds the curve from the chain in the
        world frame, checks that every member is a genuine obstacle of the
        scene (disc centre and radius as given, cell impassable by
        :func:`cell_impassable`), that consecutive members overlap by more
        than ``eps`` (cells: share an edge), that the curve keeps ``eps`` from
        A and B, and counts the crossings of the curve with AB by orientation
        predicates.  Arguments as for :func:`separation_certificate`.
        """
        return _verify(self, A, B, rect, disc_centres, disc_radii, cells, eps)

    def verify(self, A, B, rect, disc_centres, disc_radii, cells: SlopeCells | None = None, eps: float = EPS) -> bool:
        """True when :meth:`problems` finds nothing."""
        return not self.problems(A, B, rect, disc_centres, disc_radii, cells, eps)


# ----------------------------------------------------------------------------
# Scene and frame
# ----------------------------------------------------------------------------
class _Scene:
    """Validated inputs with leg-frame copies."""

    def __init__(self, A, B, rect, disc_centres, disc_radii, cells, eps):
        A = np.asarray(A, float).reshape(2)
        B = np.asarray(B, float).reshape(2)
        c = np.asarray(disc_centres, float).reshape(-1, 2)
        R = np.asarray(disc_radii, float).reshape(-1)
        t_lo, t_hi, W = (float(x) for x in rect)
        problems = []
        D = float(np.hypot(*(B - A)))
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B)) and D > 0):
            problems.append("A and B must be finite and distinct")
        if c.shape[0] != R.shape[0]:
            problems.append(f"{c.shape[0]} disc centres but {R.shape[0]} radii")
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(R)) and np.all(R > 0)):
            problems.append("disc centres must be finite and radii finite and > 0 [m]")
        if not (np.isfinite(W) and W > 0 and np.isfinite(t_lo) and np.isfinite(t_hi)):
            problems.append(f"rect (t_lo, t_hi, W) = {rect!r} must be finite with W > 0 [m]")
        elif not (t_lo < 0 and t_hi > D):
            problems.append(f"A (t = 0) and B (t = {D:g}) must lie strictly inside the corridor t in ({t_lo:g}, {t_hi:g})")
        if not (np.isfinite(eps) and eps > 0):
            problems.append(f"eps = {eps!r} must be > 0 [m]")
        if cells is not None and not isinstance(cells, SlopeCells):
            problems.append("cells must be a SlopeCells or None")
        if problems:
            raise ValueError("separation_certificate: " + "; ".join(problems))
        self.A, self.B, self.D = A, B, D
        self.ex, self.ey = (B - A) / D
        self.t_lo, self.t_hi, self.W = t_lo, t_hi, W
        self.eps = float(eps)
        self.c, self.R = c, R
        self.cl = self.to_leg(c)
        self.cells = cells
        if cells is not None and cells.ij.shape[0]:
            self.cell_sel = np.nonzero(cells.impassable())[0]
        else:
            self.cell_sel = np.zeros(0, np.int64)
        a = cells.side if cells is not None else 1.0
        self.a = a
        self.qij = cells.ij[self.cell_sel] if cells is not None else np.zeros((0, 2), np.int64)
        self.qc = (self.qij + 0.5) * a  # cell centres, world
        self.qcl = self.to_leg(self.qc)

    def to_leg(self, p):
        p = np.asarray(p, float)
        dx = p[..., 0] - self.A[0]
        dy = p[..., 1] - self.A[1]
        return np.stack([dx * self.ex + dy * self.ey, -dx * self.ey + dy * self.ex], axis=-1)

    def to_world(self, q):
        q = np.asarray(q, float)
        t, d = q[..., 0], q[..., 1]
        return np.stack([self.A[0] + t * self.ex - d * self.ey, self.A[1] + t * self.ey + d * self.ex], axis=-1)

    def wall_gap(self, q):
        """Signed distance from leg-frame points q to the corridor walls (< 0 outside) and the nearest wall's outward normal."""
        gaps = np.stack([q[..., 0] - self.t_lo, self.t_hi - q[..., 0], self.W - q[..., 1], self.W + q[..., 1]], axis=-1)
        k = np.argmin(gaps, axis=-1)
        normals = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
        return np.take_along_axis(gaps, k[..., None], axis=-1)[..., 0], normals[k]


# ----------------------------------------------------------------------------
# Edges
# ----------------------------------------------------------------------------
def _close_pairs(c, R, slack):
    """Pairs (i < j) of discs with |c_i - c_j| < R_i + R_j - slack, via kd-trees over radius classes."""
    n = R.size
    if n < 2:
        return np.zeros((0, 2), np.int64)
    cls = np.floor(np.log2(R / R.min())).astype(np.int64)  # radii within a factor 2 share a class
    groups = [np.nonzero(cls == k)[0] for k in np.unique(cls)]
    trees = [cKDTree(c[g]) for g in groups]
    rmax = [float(R[g].max()) for g in groups]
    out = []
    for a in range(len(groups)):
        for b in range(a, len(groups)):
            r = rmax[a] + rmax[b]
            if a == b:
                p = trees[a].query_pairs(r, output_type="ndarray")
                i, j = groups[a][p[:, 0]], groups[a][p[:, 1]]
            else:
                m = trees[a].sparse_distance_matrix(trees[b], r, output_type="ndarray")
                i, j = groups[a][m["i"]], groups[b][m["j"]]
            out.append(np.stack([np.minimum(i, j), np.maximum(i, j)], axis=1))
    p = np.concatenate(out).astype(np.int64)
    dist = np.hypot(*(c[p[:, 0]] - c[p[:, 1]]).T)
    return p[dist < R[p[:, 0]] + R[p[:, 1]] - slack]


def _edges(s: _Scene, with_outside: bool):
    """Edges (u, v), leg-frame polylines (k, 3, 2) and labels of the obstacle graph; node numbering:
    discs 0..n-1, impassable cells n..n+m-1, outside n+m."""
    n, m = s.R.size, s.cell_sel.size
    out_node = n + m
    eps = s.eps
    us, vs, polys = [], [], []

    def add(u, v, pts):
        pts = list(pts)
        while len(pts) < 3:
            pts.append(pts[-1])
        us.append(np.asarray(u, np.int64))
        vs.append(np.asarray(v, np.int64))
        polys.append(np.stack(pts, axis=1))

    p = _close_pairs(s.c, s.R, eps)  # disc - disc
    add(p[:, 0], p[:, 1], [s.cl[p[:, 0]], s.cl[p[:, 1]]])

    if m:
        a = s.a
        # disc - cell: candidates by centre distance, then the exact distance to the closed square
        tq = cKDTree(s.qc)
        td = cKDTree(s.c) if n else None
        if n:
            sd = td.sparse_distance_matrix(tq, float(s.R.max()) + a * math.sqrt(0.5), output_type="ndarray")
            i, k = sd["i"].astype(np.int64), sd["j"].astype(np.int64)
            lo = s.qij[k] * a
            near = np.clip(s.c[i], lo, lo + a)  # Eq.: nearest point of the closed square
            ok = np.hypot(*(s.c[i] - near).T) < s.R[i] - eps
            i, k, near = i[ok], k[ok], near[ok]
            add(i, n + k, [s.cl[i], s.to_leg(near), s.qcl[k]])
        # cell - cell: shared edges
        base = s.qij.min(axis=0)
        q = s.qij - base
        span = int(q[:, 1].max()) + 2
        key = q[:, 0] * span + q[:, 1]
        order = np.argsort(key)
        skey = key[order]
        for di, dj in ((1, 0), (0, 1)):
            nk = (q[:, 0] + di) * span + (q[:, 1] + dj)
            pos = np.minimum(np.searchsorted(skey, nk), skey.size - 1)
            hit = skey[pos] == nk
            k1 = np.nonzero(hit)[0]
            k2 = order[pos[hit]]
            add(n + k1, n + k2, [s.qcl[k1], s.qcl[k2]])
    if with_outside:
        # disc - outside
        gap, normal = s.wall_gap(s.cl)
        i = np.nonzero(gap < s.R - eps)[0]
        step = np.maximum(gap[i] + 0.5 * eps, 0.0)
        add(i, np.full(i.size, out_node), [s.cl[i], s.cl[i] + step[:, None] * normal[i]])
        if m:
            # cell - outside: a corner pulled eps into the cell, eps outside the corridor
            corners = []
            for ox, oy in ((0, 0), (1, 0), (0, 1), (1, 1)):
                w = (s.qij + np.array([ox, oy])) * s.a + np.array([eps if ox == 0 else -eps, eps if oy == 0 else -eps])
                corners.append(s.to_leg(w))
            corners = np.stack(corners, axis=1)  # (m, 4, 2)
            g, _ = s.wall_gap(corners)
            outside = g <= -eps
            k = np.nonzero(outside.any(axis=1))[0]
            first = np.argmax(outside[k], axis=1)
            add(n + k, np.full(k.size, out_node), [s.qcl[k], corners[k, first]])
    u = np.concatenate(us)
    v = np.concatenate(vs)
    poly = np.concatenate(polys)
    lab, near_site = _labels(poly, s.D, eps)
    keep = ~near_site
    return u[keep], v[keep], poly[keep], lab[keep]


def _seg_cross(P, Q, D):
    """Segments P -> Q (leg frame) crossing the segment AB (d = 0, 0 < t < D), half-open rule (d >= 0 is above)."""
    up_p = P[..., 1] >= 0
    up_q = Q[..., 1] >= 0
    sw = up_p != up_q
    with np.errstate(divide="ignore", invalid="ignore"):
        tc = P[..., 0] + (Q[..., 0] - P[..., 0]) * (P[..., 1] / (P[..., 1] - Q[..., 1]))
    return sw & (tc > 0) & (tc < D), sw, tc


def _point_seg_dist(P, Q, X):
    d = Q - P
    L2 = (d * d).sum(-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(L2 > 0, ((X - P) * d).sum(-1) / L2, 0.0)
    w = np.clip(w, 0.0, 1.0)
    r = P + w[..., None] * d - X
    return np.hypot(r[..., 0], r[..., 1])


def _labels(poly, D, eps):
    """Crossing parity of each polyline (k, 3, 2) with AB, and whether it passes within eps of A or B."""
    P, Q = poly[:, :-1], poly[:, 1:]
    cross, _, _ = _seg_cross(P, Q, D)
    lab = (cross.sum(axis=1) & 1).astype(np.int64)
    near = np.zeros(poly.shape[0], bool)
    for X in (np.array([0.0, 0.0]), np.array([D, 0.0])):
        near |= (_point_seg_dist(P, Q, X) < eps).any(axis=1)
    return lab, near


# ----------------------------------------------------------------------------
# Odd cycles
# ----------------------------------------------------------------------------
def _odd_cycle(nn, u, v, lab):
    """A simple cycle of odd label sum in the graph (nn nodes; edges u-v with labels), as (nodes, edges), or None."""
    if u.size == 0:
        return None
    rows = np.concatenate([2 * u, 2 * u + 1])
    cols = np.concatenate([2 * v + lab, 2 * v + 1 - lab])
    G = csr_matrix((np.ones(rows.size, np.int8), (rows, cols)), shape=(2 * nn, 2 * nn))
    _, comp = connected_components(G, directed=False)
    bad = np.nonzero(comp[0::2] == comp[1::2])[0]
    if bad.size == 0:
        return None
    s0 = int(bad[0])
    _, pred = breadth_first_order(G, 2 * s0, directed=False, return_predecessors=True)
    lifted = [2 * s0 + 1]
    while lifted[-1] != 2 * s0:
        lifted.append(int(pred[lifted[-1]]))
    walk = [x // 2 for x in lifted[::-1]]  # closed walk s0 -> ... -> s0 of odd parity
    # edge of each step, by sorted (min, max) key
    lo, hi = np.minimum(u, v), np.maximum(u, v)
    key = lo * nn + hi
    order = np.argsort(key)
    skey = key[order]
    a, b = np.array(walk[:-1]), np.array(walk[1:])
    wk = np.minimum(a, b) * nn + np.maximum(a, b)
    edges = order[np.searchsorted(skey, wk)].tolist()
    # reduce to a simple odd cycle: cut out closed sub-walks, keeping the odd part
    while True:
        seen = {}
        for k, node in enumerate(walk[:-1]):
            if node in seen:
                j = seen[node]
                if int(lab[edges[j:k]].sum()) & 1:
                    walk, edges = walk[j:k + 1], edges[j:k]
                else:
                    walk, edges = walk[:j] + walk[k:], edges[:j] + edges[k:]
                break
            seen[node] = k
        else:
            return walk, edges


def separation_certificate(A, B, rect, disc_centres, disc_radii, cells: SlopeCells | None = None, *,
                           eps: float = EPS) -> Certificate | None:
    """Prove that A and B are separated in the corridor's free space, or return None.

    Parameters
    ----------
    A, B : array_like, shape (2,)
        Start and goal, world frame [m].
    rect : tuple of float
        (t_lo, t_hi, W): the open corridor t in (t_lo, t_hi), d in (-W, W),
        leg frame of A -> B [m]; t_lo < 0 and t_hi > |AB| (A and B inside).
    disc_centres : array_like, shape (n, 2)
        Keep-out disc centres, world frame [m].
    disc_radii : array_like, shape (n,)
        Keep-out radii R_i [m] (> 0); the open disc |x - c_i| < R_i is forbidden.
    cells : SlopeCells or None
        Slope cells; those in which no heading is allowed are obstacles,
        all others (and all cells not given) are free.
    eps : float
        Contacts are claimed only when strict by more than ``eps`` [m].

    Returns
    -------
    Certificate or None
        A certificate (kinds "encloses_A", "encloses_B", "separates",
        "start_covered", "goal_covered"; see :class:`Certificate`) when the
        separation is proved; None when it is not (A and B connected, or a
        contact within ``eps`` or at a cell corner that the method does not
        claim).

    Raises
    ------
    ValueError
        For malformed input, or A or B not strictly inside the corridor.
    """
    s = _Scene(A, B, rect, disc_centres, disc_radii, cells, eps)
    cov = _covered(s)
    if cov is not None:
        return cov
    n, m = s.R.size, s.cell_sel.size
    nn = n + m + 1
    for with_outside in (False, True):
        u, v, poly, lab = _edges(s, with_outside)
        found = _odd_cycle(nn, u, v, lab)
        if found is not None:
            return _build(s, found, u, v, poly, lab)
    return None


def _covered(s: _Scene):
    """A 'start_covered' / 'goal_covered' certificate when A or B lies more than eps inside an obstacle."""
    for kind, X in (("start_covered", s.A), ("goal_covered", s.B)):
        if s.R.size:
            inside = np.nonzero(np.hypot(*(s.c - X).T) < s.R - s.eps)[0]
            if inside.size:
                return _build_single(s, kind, ("disc", int(inside[0])))
        if s.cell_sel.size:
            lo = s.qij * s.a
            inside = np.nonzero(np.all((X > lo + s.eps) & (X < lo + s.a - s.eps), axis=1))[0]
            if inside.size:
                return _build_single(s, kind, ("cell", int(s.cell_sel[inside[0]])))
    return None


def _members(s: _Scene, chain):
    di = np.array([k for t, k in chain if t == "disc"], np.int64)
    ci = np.array([k for t, k in chain if t == "cell"], np.int64)
    ext_t, ext_d = [], []
    if di.size:
        ext_t += [s.cl[di, 0] - s.R[di], s.cl[di, 0] + s.R[di]]
        ext_d += [s.cl[di, 1] - s.R[di], s.cl[di, 1] + s.R[di]]
    ij = s.cells.ij[ci] if ci.size else np.zeros((0, 2), np.int64)
    if ci.size:
        corners = s.to_leg(np.concatenate([(ij + np.array(o)) * s.a for o in ((0, 0), (1, 0), (0, 1), (1, 1))]))
        ext_t.append(corners[:, 0])
        ext_d.append(corners[:, 1])
    t = np.concatenate(ext_t) if ext_t else np.zeros(1)
    d = np.concatenate(ext_d) if ext_d else np.zeros(1)
    g = s.cells.g[ci] if ci.size else np.zeros((0, 2))
    return dict(disc_index=di, disc_centres=s.c[di], disc_radii=s.R[di], cell_index=ci, cell_ij=ij, cell_g=g,
                t_range=(float(t.min()), float(t.max())), d_range=(float(d.min()), float(d.max())))


def _build_single(s, kind, member):
    return Certificate(kind=kind, chain=(member,), uses_walls=False, crossings=0, curve=np.zeros((0, 2)),
                       D=s.D, W=s.W, **_members(s, (member,)))


def _build(s: _Scene, found, u, v, poly, lab):
    walk, edges = found
    n, m = s.R.size, s.cell_sel.size

    def member(x):
        if x < n:
            return ("disc", int(x))
        if x < n + m:
            return ("cell", int(s.cell_sel[x - n]))
        return ("outside", -1)

    chain = tuple(member(x) for x in walk[:-1])
    pieces = []
    for k, e in enumerate(edges):
        pts = poly[e] if u[e] == walk[k] else poly[e][::-1]
        pieces.append(pts)
    # curve: consecutive polylines, NaN where the chain passes through outside
    rows = []
    for k, pts in enumerate(pieces):
        rows.append(pts)
        if walk[k + 1] == n + m:
            rows.append(np.full((1, 2), np.nan))
    curve_leg = np.concatenate(rows)
    crossings = int(sum(int(_seg_cross(p[:-1], p[1:], s.D)[0].sum()) for p in pieces))
    uses_walls = any(t == "outside" for t, _ in chain)
    if uses_walls:
        kind = "separates"
    else:  # crossing number of the ray from A towards -t
        P, Q = curve_leg[:-1], curve_leg[1:]
        _, sw, tc = _seg_cross(P, Q, s.D)
        kind = "encloses_A" if int((sw & (tc < 0)).sum()) & 1 else "encloses_B"
    return Certificate(kind=kind, chain=chain, uses_walls=uses_walls, crossings=crossings, curve=s.to_world(curve_leg),
                       D=s.D, W=s.W, **_members(s, chain))


# ----------------------------------------------------------------------------
# Independent check
# ----------------------------------------------------------------------------
def _orient(P, Q, X):
    """Twice the signed area of (P, Q, X): > 0 when X is left of P -> Q."""
    return (Q[0] - P[0]) * (X[1] - P[1]) - (Q[1] - P[1]) * (X[0] - P[0])


def _verify(cert: Certificate, A, B, rect, centres, radii, cells, eps):
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    centres = np.asarray(centres, float).reshape(-1, 2)
    radii = np.asarray(radii, float).reshape(-1)
    t_lo, t_hi, W = (float(x) for x in rect)
    D = float(np.hypot(*(B - A)))
    e = (B - A) / D
    nrm = np.array([-e[1], e[0]])  # left of A -> B
    # corridor as a world polygon (counter-clockwise)
    poly = [A + t * e + d * nrm for t, d in ((t_lo, -W), (t_hi, -W), (t_hi, W), (t_lo, W))]
    problems = []

    def inside_margin(X):
        """Least signed distance from X to the corridor's edges (> 0 inside)."""
        return min(_orient(poly[k], poly[(k + 1) % 4], X) / float(np.hypot(*(poly[(k + 1) % 4] - poly[k])))
                   for k in range(4))

    for name, X in (("A", A), ("B", B)):
        if not inside_margin(X) > 0:
            problems.append(f"{name} is not inside the corridor")
    # members genuine
    geo = []
    for kind, k in cert.chain:
        if kind == "disc":
            if not 0 <= k < radii.size:
                problems.append(f"disc {k} is not in the scene")
                geo.append(None)
                continue
            geo.append(("disc", centres[k], radii[k]))
        elif kind == "cell":
            if cells is None or not 0 <= k < cells.ij.shape[0]:
                problems.append(f"cell {k} is not in the scene")
                geo.append(None)
                continue
            if not bool(cell_impassable(cells.g[k], cells.theta_up, cells.theta_dn, cells.theta_cs)):
                problems.append(f"cell {k} {cells.ij[k].tolist()} allows some heading")
            geo.append(("cell", cells.ij[k] * cells.side, cells.side, cells.ij[k]))
        elif kind == "outside":
            geo.append(("outside",))
        else:
            problems.append(f"unknown member kind {kind!r}")
            geo.append(None)
    # the stored members must be those of the scene
    di = [k for t, k in cert.chain if t == "disc"]
    if list(cert.disc_index) != di or (di and not (np.array_equal(cert.disc_centres, centres[di]) and np.array_equal(cert.disc_radii, radii[di]))):
        problems.append("stored discs differ from the scene's")
    ci = [k for t, k in cert.chain if t == "cell"]
    if list(cert.cell_index) != ci or (ci and cells is not None and not np.array_equal(cert.cell_ij, cells.ij[ci])):
        problems.append("stored cells differ from the scene's")
    if problems or any(gm is None for gm in geo):
        return problems

    def covers(gm, X, margin):
        if gm[0] == "disc":
            return float(np.hypot(*(X - gm[1]))) < gm[2] - margin
        if gm[0] == "cell":
            return bool(np.all(X > gm[1] + margin) and np.all(X < gm[1] + gm[2] - margin))
        return inside_margin(X) <= -margin

    if cert.kind in ("start_covered", "goal_covered"):
        X = A if cert.kind == "start_covered" else B
        if len(geo) != 1 or not covers(geo[0], X, eps):
            problems.append(f"{cert.kind}: the member does not cover the site by eps")
        return problems

    def to_outside(gm):
        """From a member to a point eps/2 outside the corridor, inside the member; None if it does not reach out."""
        if gm[0] == "disc":
            c, r = gm[1], gm[2]
            gaps = [(_orient(poly[k], poly[(k + 1) % 4], c) / float(np.hypot(*(poly[(k + 1) % 4] - poly[k]))), k) for k in range(4)]
            g, k = min(gaps)
            if not g < r - eps:
                return None
            edge = poly[(k + 1) % 4] - poly[k]
            out = np.array([edge[1], -edge[0]]) / float(np.hypot(*edge))  # right of the ccw edge: outward
            return [c, c + max(g + 0.5 * eps, 0.0) * out]
        lo, a = gm[1], gm[2]
        for ox, oy in ((0, 0), (1, 0), (0, 1), (1, 1)):
            w = lo + np.array([ox * a + (eps if ox == 0 else -eps), oy * a + (eps if oy == 0 else -eps)])
            if inside_margin(w) <= -eps:
                return [lo + 0.5 * a, w]
        return None

    def link(g1, g2):
        """Polyline from member g1 to member g2 inside their union, or None when they do not overlap strictly."""
        if g1[0] == "disc" and g2[0] == "disc":
            return [g1[1], g2[1]] if float(np.hypot(*(g1[1] - g2[1]))) < g1[2] + g2[2] - eps else None
        if g1[0] == "cell" and g2[0] == "cell":
            return [g1[1] + 0.5 * g1[2], g2[1] + 0.5 * g2[2]] if int(np.abs(g1[3] - g2[3]).sum()) == 1 else None
        if g1[0] == "outside" or g2[0] == "outside":
            if g1[0] == g2[0]:
                return None
            pts = to_outside(g2 if g1[0] == "outside" else g1)
            return None if pts is None else (pts[::-1] if g1[0] == "outside" else pts)
        flip = g1[0] == "cell"
        dk, ck = (g2, g1) if flip else (g1, g2)
        p = np.clip(dk[1], ck[1], ck[1] + ck[2])
        if not float(np.hypot(*(dk[1] - p))) < dk[2] - eps:
            return None
        pts = [dk[1], p, ck[1] + 0.5 * ck[2]]
        return pts[::-1] if flip else pts

    if len(geo) < 2:
        problems.append("a separating chain needs at least two members")
        return problems
    crossings = 0
    behind = 0  # crossings of the ray from A away from B (winding parity of A for a closed ring)
    far = A - (2.0 * D + 1e6) * e  # beyond every member (the ring is bounded)
    for k in range(len(geo)):
        g1, g2 = geo[k], geo[(k + 1) % len(geo)]
        pts = link(g1, g2)
        if pts is None:
            problems.append(f"members {cert.chain[k]} and {cert.chain[(k + 1) % len(geo)]} do not overlap by eps")
            continue
        for P, Q in zip(pts[:-1], pts[1:]):
            if (_orient(A, B, P) >= 0) != (_orient(A, B, Q) >= 0) and (_orient(P, Q, A) > 0) != (_orient(P, Q, far) > 0):
                behind += 1
            for X in (A, B):
                if float(_point_seg_dist(P, Q, X)) < eps:
                    problems.append("the curve passes within eps of A or B")
            o1, o2 = _orient(A, B, P), _orient(A, B, Q)
            if (o1 >= 0) != (o2 >= 0):
                o3, o4 = _orient(P, Q, A), _orient(P, Q, B)
                if (o3 > 0) != (o4 > 0):
                    crossings += 1
    if crossings % 2 != 1:
        problems.append(f"the curve crosses AB {crossings} times (even)")
    if crossings != cert.crossings:
        problems.append(f"stored crossings {cert.crossings} but the curve crosses AB {crossings} times")
    uses = any(t == "outside" for t, _ in cert.chain)
    if uses != cert.uses_walls:
        problems.append("uses_walls disagrees with the chain")
    if uses and cert.kind != "separates":
        problems.append(f"a chain through the walls must be of kind 'separates', not {cert.kind!r}")
    if not uses:
        kind = "encloses_A" if behind % 2 else "encloses_B"
        if cert.kind != kind:
            problems.append(f"a closed ring of this winding must be of kind {kind!r}, not {cert.kind!r}")
    return problems


def _benchmark(n=40_000, length=1000.0, W=25.0, repeats=3, seed=1):
    """Time :func:`separation_certificate` on ``n`` random discs in a ``length`` x 2 ``W`` corridor [s]."""
    import time

    rng = np.random.default_rng(seed)
    A, B = np.array([1.0, 0.0]), np.array([length - 1.0, 0.0])
    rect = (-1.0, length - 1.0, W)
    rows = []
    for eta in (0.87, 1.3):
        dens = n / ((length + 4) * (2 * W + 4))
        m = (-0.5 + math.sqrt(0.25 - 8 * (0.0625 - eta / (dens * math.pi)))) / 4  # E[R^2] = (0.25 + m)^2 + m^2
        R = 0.25 + rng.exponential(m, n)
        c = np.stack([rng.uniform(-2, length + 2, n), rng.uniform(-W - 2, W + 2, n)], axis=1)
        keep = (np.hypot(*(c - A).T) >= R) & (np.hypot(*(c - B).T) >= R)
        c, R = c[keep], R[keep]
        I, J = np.meshgrid(np.arange(-1, int(length) + 2), np.arange(-int(W) - 2, int(W) + 2), indexing="ij")
        cells = SlopeCells(1.0, np.stack([I.ravel(), J.ravel()], axis=1), rng.normal(0.0, 0.1, (I.size, 2)), 0.3, 0.3, 0.2)
        for cc in (None, cells):
            times = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                cert = separation_certificate(A, B, rect, c, R, cc)
                times.append(time.perf_counter() - t0)
            rows.append({"covering": eta, "discs": int(R.size), "cells": 0 if cc is None else int(cc.ij.shape[0]),
                         "seconds": times, "result": None if cert is None else cert.verdict})
    return rows


if __name__ == "__main__":
    for row in _benchmark():
        print(row)
