"""Compiled stable counting sorts: the bucket grids of the map-mode planner and the
tiles of a :class:`rovsim.sim.map.terrain_map.TerrainMap` block.

numba compiles these on first use (cached on disk next to this module).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["counting_sort", "sort_into_tiles"]


@njit(cache=True)
def counting_sort(b, nb):
    """Stable sort of bucket numbers ``b`` in [0, nb): (start (nb + 1): first position of each bucket, order).

    ``order`` is the permutation of a stable argsort of ``b``; start[v] = #(b < v).
    """
    start = np.zeros(nb + 1, np.int64)
    for k in range(b.size):
        start[b[k] + 1] += 1
    for v in range(nb):
        start[v + 1] += start[v]
    fill = start[:-1].copy()
    order = np.empty(b.size, np.int64)
    for k in range(b.size):
        order[fill[b[k]]] = k
        fill[b[k]] += 1
    return start, order


@njit(cache=True)
def sort_into_tiles(xy, diam, nb, bi, bj, tile, base):
    """Sort the obstacles of an ``nb`` x ``nb`` block of tiles by tile, keeping draw order within a tile.

    Parameters
    ----------
    xy : ndarray (n, 2)
        Centres in block coordinates, in tile units, in [0, nb).
    diam : ndarray (n,)
        Diameters [m].
    nb : int
        Tiles per block side.
    bi, bj : int
        Index of the block's first tile (block index times ``nb``).
    tile : float
        Tile side [m].
    base : ndarray (nb²,) of int64
        Id of the first obstacle of each tile; the others follow in draw order.

    Returns
    -------
    xyd : ndarray (3, n)
        World x = (bi + xy_0) tile, y = (bj + xy_1) tile [m] and diameter [m], tile by tile
        (tile (a, b) of the block is number a nb + b, a = floor(xy_0)).
    start : ndarray (nb² + 1,)
        First column of each tile in ``xyd``.
    ids : ndarray (n,) of int64
        base[tile] + position in the tile.
    """
    n = xy.shape[0]
    which = np.empty(n, np.int64)
    for k in range(n):
        which[k] = min(int(xy[k, 0]), nb - 1) * nb + min(int(xy[k, 1]), nb - 1)
    start, order = counting_sort(which, nb * nb)
    xyd = np.empty((3, n))
    ids = np.empty(n, np.int64)
    fi = float(bi)
    fj = float(bj)
    for q in range(n):
        k = order[q]
        xyd[0, q] = (fi + xy[k, 0]) * tile
        xyd[1, q] = (fj + xy[k, 1]) * tile
        xyd[2, q] = diam[k]
    for v in range(nb * nb):
        for q in range(start[v], start[v + 1]):
            ids[q] = base[v] + (q - start[v])
    return xyd, start, ids
