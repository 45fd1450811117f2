"""Slope cells crossed by a polyline: chords of each straight move in square cells.

Units: lengths [m].
"""

from __future__ import annotations

import numpy as np

from rovsim.sim.map.disc_index import ranges_to_pairs

__all__ = ["CellChords", "cell_chords"]


class CellChords:
    """Chords of a polyline's moves inside square cells of side ``a``, in driving order.

    Attributes
    ----------
    move : ndarray of int
        Index of the move (segment k runs from vertex k to k + 1).
    ix, iy : ndarray of int
        Cell indices (cell = [ix a, (ix + 1) a) x [iy a, (iy + 1) a)).
    length : ndarray
        Chord length [m].
    dx, dy : ndarray
        Chord displacement [m].
    """

    def __init__(self, move, ix, iy, length, dx, dy):
        self.move, self.ix, self.iy, self.length, self.dx, self.dy = move, ix, iy, length, dx, dy

    @property
    def n(self) -> int:
        return int(self.move.size)


def cell_chords(points, a: float, eps: float = 1e-12) -> CellChords:
    """Split the moves of polyline ``points`` (N, 2) [m] at the lines x = i a and y = j a."""
    pts = np.asarray(points, float).reshape(-1, 2)
    x0, y0 = pts[:-1, 0], pts[:-1, 1]
    x1, y1 = pts[1:, 0], pts[1:, 1]
    n = x0.size
    mv = [np.arange(n), np.arange(n)]
    fr = [np.zeros(n), np.ones(n)]
    for p0, p1 in ((x0, x1), (y0, y1)):
        lo = np.ceil(np.minimum(p0, p1) / a).astype(np.int64)
        hi = np.floor(np.maximum(p0, p1) / a).astype(np.int64) + 1
        rows, cols = ranges_to_pairs(lo, hi)
        if rows.size:
            den = (p1 - p0)[rows]
            with np.errstate(invalid="ignore", divide="ignore"):
                f = (cols * a - p0[rows]) / den
            ok = np.isfinite(f) & (f > 0) & (f < 1)
            mv.append(rows[ok])
            fr.append(f[ok])
    mv = np.concatenate(mv)
    fr = np.concatenate(fr)
    o = np.lexsort((fr, mv))
    mv, fr = mv[o], fr[o]
    i0 = np.nonzero(mv[1:] == mv[:-1])[0]
    move = mv[i0]
    f0, f1 = fr[i0], fr[i0 + 1]
    sx = (x1 - x0)[move]
    sy = (y1 - y0)[move]
    fm = 0.5 * (f0 + f1)
    ix = np.floor((x0[move] + fm * sx) / a).astype(np.int64)
    iy = np.floor((y0[move] + fm * sy) / a).astype(np.int64)
    dx = (f1 - f0) * sx
    dy = (f1 - f0) * sy
    length = np.hypot(dx, dy)
    keep = length > eps
    return CellChords(move[keep], ix[keep], iy[keep], length[keep], dx[keep], dy[keep])
