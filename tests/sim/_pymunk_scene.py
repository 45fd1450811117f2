"""pymunk's answer to the contact questions of :mod:`rovsim.sim.map.disc_index` (the tests' reference).

Test-only: the engine uses the numpy/scipy indexes of rovsim.sim.map.disc_index; the
tests and the traverse benchmark check those against pymunk's segment queries.
"""

from __future__ import annotations

import numpy as np

from rovsim.sim.map.disc_index import Path2D


class PymunkDiscScene:
    """The same contact question answered by pymunk (the reference implementation).

    Static ``pymunk.Circle`` shapes, one per disc, queried with
    ``Space.segment_query(a, b, radius=half_width)``.

    Parameters
    ----------
    centers : array_like, shape (n, 2)
        Disc centres [m].
    radii : array_like, shape (n,)
        Disc radii [m].
    """

    def __init__(self, centers, radii):
        import pymunk

        self._pymunk = pymunk
        self.centers = np.asarray(centers, float).reshape(-1, 2)
        self.radii = np.broadcast_to(np.asarray(radii, float), (self.centers.shape[0],))
        self.space = pymunk.Space()
        self.space.collision_slop = 0.002  # SI: 2 mm (STYLE.md); irrelevant to queries, set for consistency
        body = self.space.static_body
        self._index = {}
        shapes = []
        for i, ((x, y), r) in enumerate(zip(self.centers, self.radii)):
            s = pymunk.Circle(body, float(r), (float(x), float(y)))
            self._index[s] = i
            shapes.append(s)
        self.space.add(*shapes)
        self._filter = pymunk.ShapeFilter()

    def segments_touching(self, p0, p1, half_width: float = 0.0):
        """Pairs (segment k, disc i) that pymunk reports for the thick segment query."""
        p0 = np.asarray(p0, float).reshape(-1, 2)
        p1 = np.asarray(p1, float).reshape(-1, 2)
        ks, ids = [], []
        for k, (a, b) in enumerate(zip(p0, p1)):
            for info in self.space.segment_query((float(a[0]), float(a[1])), (float(b[0]), float(b[1])), float(half_width), self._filter):
                ks.append(k)
                ids.append(self._index[info.shape])
        return np.asarray(ks, np.int64), np.asarray(ids, np.int64)

    def path_touching(self, path: Path2D, half_width: float = 0.0, max_step_angle: float = np.pi / 720):
        """Discs touched by a :class:`Path2D` (arcs as fine polylines); bool per disc."""
        pts = path.points(max_step_angle)
        k, i = self.segments_touching(pts[:-1], pts[1:], half_width)
        hit = np.zeros(self.centers.shape[0], bool)
        hit[i] = True
        return hit
