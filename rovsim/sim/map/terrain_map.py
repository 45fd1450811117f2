"""Map-mode terrain: the lazy tiled terrain map.

Map mode (spatially explicit)
-----------------------------
:class:`TerrainMap` is generated lazily in square tiles.  A tile's contents are
a pure function of (map seed, layer, tile index) through ``SeedSequence``
spawn keys, so two robots -- or one robot driving twice -- on the same ground
meet the same obstacles, whatever order the tiles are visited in.  Rocks
(bumps) and ditches are 2D Poisson fields of density L with exponential
diameters (Golombek & Rapp, Eq. 2.2), treated as discs of diameter y.  The
slope field is a grid of square cells; each cell holds an isotropic Gaussian
"slope vector" g ~ N(0, σ² I) [rad], and the along-track slope on heading u is
g·u: N(0, σ²) in every heading, and the reverse heading sees -g·u.

Units: lengths [m], angles [rad], densities [1/m^2], size parameters [1/m].
"""

from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np

from rovsim.runtime.seeds import child, root_seed_sequence
from rovsim.sim.map.disc_index import point_segment_distance

__all__ = ["TerrainMap", "BUMP", "DITCH"]

#: Obstacle kinds in a :class:`TerrainMap`.
BUMP, DITCH = 0, 1
_SLOPE_LAYER = 2


def _zig(i):
    """Map a signed tile index to a non-negative spawn key (0,-1,1,-2,.. -> 0,1,2,3,..)."""
    i = int(i)
    return 2 * i if i >= 0 else -2 * i - 1



# Map mode: lazy tiled terrain
# ----------------------------------------------------------------------------
class TerrainMap:
    """A spatially explicit terrain map, generated lazily in tiles.

    Parameters
    ----------
    mission : Mission
        Its ``terrain`` statistics are used (``slope_mean`` must be 0: an
        isotropic slope field has zero mean along every heading).
    seed : int, SeedSequence, Generator or None
        The map seed.  Tile contents are pure functions of (seed, tile).
    tile_size : float
        Side of the square obstacle tiles [m].  8 m keeps a tile at about 360
        obstacles at the Viking Lander 1 density while a 12 km leg touches only
        a few thousand tiles.
    slope_cell : float or None
        Side ``a`` of the square slope cells [m].  None binds it on first use
        to 4Δ/π for the first design that drives on the map (see
        :meth:`bind_slope_cell`): by Cauchy's formula a straight line at a
        uniformly random heading crosses a square cell of side a along a mean
        chord of πa/4, so a = 4B/π gives the thesis's mean patch length
        Δ = B (§2.2.2).  A homogeneous team shares one B, so one map serves
        the team.
    size_tail : float
        Probability per obstacle that it is larger than the reach used when
        collecting obstacles near a path (default 1e-12).  Obstacles are not
        truncated; a larger one whose centre lies in a tile that is not
        collected is missed, with this probability.
    cache_tiles : int
        Number of tiles kept in memory (LRU; default 16384, about 190 MB at
        the Viking Lander 1 density, enough for the corridors of a whole
        mission replicate).  Tiles are regenerated on demand, identically, so
        the cache changes speed only.
    block : int
        Tiles are generated ``block`` x ``block`` at a time from one random
        stream (default 4: a 32 m block, about 5,700 rocks and ditches at the
        Viking Lander 1 density).
    """

    def __init__(self, mission, seed=None, *, tile_size: float = 8.0, slope_cell: float | None = None,
                 size_tail: float = 1e-12, cache_tiles: int = 16384, block: int = 4):
        from rovsim.io.mission import MissionError

        t = mission.terrain
        problems = []
        if abs(t.slope_mean) > 0.0:
            problems.append(("terrain.slope_mean", f"{t.slope_mean!r} rad: map mode needs 0 (an isotropic slope field has zero mean along every heading)"))
        if not (np.isfinite(tile_size) and tile_size > 0):
            problems.append(("tile_size", f"{tile_size!r} must be a finite length > 0 [m]"))
        if slope_cell is not None and not (np.isfinite(slope_cell) and slope_cell > 0):
            problems.append(("slope_cell", f"{slope_cell!r} must be a finite length > 0 [m] or None"))
        if not (0.0 < size_tail < 1.0):
            problems.append(("size_tail", f"{size_tail!r} must be in (0, 1)"))
        if not (isinstance(block, (int, np.integer)) and not isinstance(block, bool) and block >= 1):
            problems.append(("block", f"{block!r} must be an integer >= 1 (tiles per block side)"))
        if problems:
            raise MissionError("TerrainMap", problems)
        self.block = int(block)
        self.terrain = t
        self.seed_seq = root_seed_sequence(seed)
        self.tile_size = float(tile_size)
        self.size_tail = float(size_tail)
        self._slope_cell = None if slope_cell is None else float(slope_cell)
        self._cache: OrderedDict = OrderedDict()
        self._cache_max = int(cache_tiles)
        self.tiles_generated = 0  #: number of tile generations (cache misses), for benchmarks

    # -- construction helpers -------------------------------------------------
    @classmethod
    def for_design(cls, mission, seed, design, **kw) -> "TerrainMap":
        """A map whose slope cell is bound to ``design`` (a = 4B/π)."""
        m = cls(mission, seed, **kw)
        m.bind_slope_cell(design)
        return m

    @property
    def slope_cell(self) -> float | None:
        """Side of the slope cells [m] (None until bound)."""
        return self._slope_cell

    def bind_slope_cell(self, design) -> float:
        """Fix the slope cell to 4B/π for ``design`` unless already fixed; return it."""
        if self._slope_cell is None:
            self._slope_cell = 4.0 * float(design.B) / math.pi
        return self._slope_cell

    def reach(self, kind: int) -> float:
        """Radius [m] exceeded by an obstacle of ``kind`` with probability ``size_tail``."""
        s = self.terrain.bump_s if kind == BUMP else self.terrain.ditch_s
        return 0.5 * math.log(1.0 / self.size_tail) / s

    # -- tiles ----------------------------------------------------------------
    def _tile(self, layer: int, I: int, J: int):
        key = (layer, I, J)
        hit = self._cache.get(key)
        if hit is not None:
            self._cache.move_to_end(key)
            return hit
        nb = self.block
        return self._block(layer, I // nb, J // nb)[(I % nb, J % nb)]

    def _block(self, layer: int, BI: int, BJ: int) -> dict:
        """Generate the ``block`` x ``block`` tiles of block (BI, BJ) from one stream and cache them.

        One random stream per block, not per tile: making a stream costs more
        than drawing a block's few thousand obstacles.  A tile's content is
        still a pure function of (seed, layer, block).  An obstacle tile is
        held as (xyd (3, n): x [m], y [m], diameter [m]; ids), its obstacles
        in draw order.
        """
        nb = self.block
        gen = np.random.default_rng(child(self.seed_seq, layer, _zig(BI), _zig(BJ)))
        T = self.tile_size
        if layer == _SLOPE_LAYER:
            m = self._cells_per_tile()
            data = self.terrain.slope_sigma * gen.standard_normal((nb * m, nb * m, 2))
            parts = {(a, b): data[a * m:(a + 1) * m, b * m:(b + 1) * m] for a in range(nb) for b in range(nb)}
        else:
            # the compiled kernel is imported here, not at module level, so that thesis mode does not load numba
            from rovsim.sim.map.counting_sort import sort_into_tiles

            L, s = (self.terrain.bump_L, self.terrain.bump_s) if layer == BUMP else (self.terrain.ditch_L, self.terrain.ditch_s)
            n = int(gen.poisson(L * (nb * T) ** 2))
            xy = gen.random((n, 2)) * nb  # block coordinates in tile units
            diam = gen.standard_exponential(n) / s  # Eq. (2.2): exponential diameters
            # a stable counting sort by tile: each tile's obstacles keep their draw order
            base = _obstacle_id_base(layer, BI * nb + np.arange(nb), BJ * nb + np.arange(nb))
            xyd, cuts, ids = sort_into_tiles(xy, diam, nb, BI * nb, BJ * nb, T, base)
            if n and int(np.diff(cuts).max()) >= 1 << 20:
                raise ValueError("terrain map too dense for obstacle ids (more than 2^20 obstacles in a tile)")
            cuts = cuts.tolist()
            parts = {}
            for a in range(nb):
                for b in range(nb):
                    c0, c1 = cuts[a * nb + b], cuts[a * nb + b + 1]
                    parts[(a, b)] = (xyd[:, c0:c1], ids[c0:c1])
        self.tiles_generated += nb * nb
        cache = self._cache
        for (a, b), data in parts.items():
            cache[(layer, BI * nb + a, BJ * nb + b)] = data
        while len(cache) > self._cache_max:
            cache.popitem(last=False)
        return parts

    def _cells_per_tile(self) -> int:
        if self._slope_cell is None:
            raise RuntimeError("TerrainMap slope cell is not bound yet (bind_slope_cell(design) or slope_cell=...)")
        return max(1, int(round(self.tile_size / self._slope_cell)))

    def _layers(self):
        """The obstacle layers present (density > 0)."""
        return [layer for layer, L in ((BUMP, self.terrain.bump_L), (DITCH, self.terrain.ditch_L)) if L > 0]

    def obstacles_in_tiles(self, tiles) -> dict:
        """Concatenate the rocks and ditches of obstacle ``tiles`` ((k, 2) int array).

        Returns a dict of arrays: ``kind`` (:data:`BUMP`/:data:`DITCH`), ``x``,
        ``y`` (centre [m]), ``diameter`` [m] and ``id`` (unique in the map):
        all the rocks, tile by tile, then all the ditches.
        """
        tiles = [(int(I), int(J)) for I, J in tiles]
        xyd, ids, kind = [], [], []
        for layer in self._layers():
            got = [self._tile(layer, I, J) for I, J in tiles]
            xyd += [g[0] for g in got]
            ids += [g[1] for g in got]
            kind.append(np.full(sum(g[1].size for g in got), layer, dtype=np.int8))
        return _obstacle_dict(xyd, ids, kind)

    def obstacles_by_tile(self, tiles):
        """The rocks and ditches of obstacle ``tiles`` (pairs (I, J)), tile by tile.

        Returns the dict of :meth:`obstacles_in_tiles`, ordered by tile (in
        each tile the rocks, then the ditches, as :meth:`tile_obstacles`), and
        the number of obstacles of each tile (int64 array).
        """
        layers = self._layers()
        xyd, ids = [], []
        for I, J in tiles:
            for layer in layers:
                g = self._tile(layer, int(I), int(J))
                xyd.append(g[0])
                ids.append(g[1])
        sizes = np.array([i.size for i in ids], np.int64)
        kind = [np.repeat(np.tile(np.array(layers, np.int8), len(tiles)), sizes)] if ids else []
        counts = sizes.reshape(len(tiles), len(layers)).sum(axis=1) if layers else np.zeros(len(tiles), np.int64)
        return _obstacle_dict(xyd, ids, kind), counts

    def tile_obstacles(self, I: int, J: int) -> dict:
        """The rocks and ditches of obstacle tile (I, J): the dict of :meth:`obstacles_in_tiles` for that tile."""
        return self.obstacles_by_tile([(I, J)])[0]

    def tiles_near_segment(self, a, b, margin: float) -> np.ndarray:
        """Obstacle tiles (k, 2) that may hold a point within ``margin`` [m] of segment a-b."""
        T = self.tile_size
        a = np.asarray(a, float)
        b = np.asarray(b, float)
        lo = np.floor((np.minimum(a, b) - margin) / T).astype(np.int64)
        hi = np.floor((np.maximum(a, b) + margin) / T).astype(np.int64)
        I, J = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1), indexing="ij")
        I = I.ravel()
        J = J.ravel()
        centre = np.stack([(I + 0.5) * T, (J + 0.5) * T], axis=1)
        keep = point_segment_distance(centre[:, 0], centre[:, 1], a[0], a[1], b[0], b[1]) <= margin + T * math.sqrt(0.5)
        return np.stack([I[keep], J[keep]], axis=1)

    def obstacles_near_segment(self, a, b, margin: float) -> dict:
        """Rocks and ditches whose centres lie within ``margin`` [m] of segment a-b (world frame)."""
        tiles = self.tiles_near_segment(a, b, margin)
        obs = self.obstacles_in_tiles(tiles)
        if obs["x"].size:
            a = np.asarray(a, float)
            b = np.asarray(b, float)
            keep = point_segment_distance(obs["x"], obs["y"], a[0], a[1], b[0], b[1]) <= margin
            obs = {k: v[keep] for k, v in obs.items()}
        return obs

    def slope_grid(self, cx0: int, cx1: int, cy0: int, cy1: int) -> np.ndarray:
        """Slope vectors g [rad] of the cells cx0..cx1 x cy0..cy1 (inclusive), shape (nx, ny, 2)."""
        m = self._cells_per_tile()
        out = np.empty((cx1 - cx0 + 1, cy1 - cy0 + 1, 2))
        for TI in range(cx0 // m, cx1 // m + 1):
            x0, x1 = max(cx0, TI * m), min(cx1, TI * m + m - 1)
            for TJ in range(cy0 // m, cy1 // m + 1):
                y0, y1 = max(cy0, TJ * m), min(cy1, TJ * m + m - 1)
                g = self._tile(_SLOPE_LAYER, TI, TJ)
                out[x0 - cx0:x1 - cx0 + 1, y0 - cy0:y1 - cy0 + 1] = g[x0 - TI * m:x1 - TI * m + 1, y0 - TJ * m:y1 - TJ * m + 1]
        return out

    def slope_vectors(self, ix, iy) -> np.ndarray:
        """Slope vectors g [rad] of cells (ix, iy), shape (n, 2); along-track slope is g·u."""
        ix = np.asarray(ix, dtype=np.int64)
        iy = np.asarray(iy, dtype=np.int64)
        m = self._cells_per_tile()
        out = np.empty((ix.size, 2))
        if ix.size == 0:
            return out
        I = np.floor_divide(ix, m)
        J = np.floor_divide(iy, m)
        li = ix - I * m
        lj = iy - J * m
        i0, j0 = int(I.min()), int(J.min())
        span = int(J.max()) - j0 + 1
        key = (I - i0) * span + (J - j0)  # tile number; group the cells by tile
        order = np.argsort(key, kind="stable")
        ks = key[order]
        cuts = np.flatnonzero(np.diff(ks)) + 1
        for sel in np.split(order, cuts):
            k = int(key[sel[0]])
            g = self._tile(_SLOPE_LAYER, k // span + i0, k % span + j0)
            out[sel] = g[li[sel], lj[sel]]
        return out


def _obstacle_dict(xyd, ids, kind) -> dict:
    """The obstacle dict of :meth:`TerrainMap.obstacles_in_tiles` from per-tile (3, n) arrays, ids and kinds."""
    if not xyd:
        return {"kind": np.zeros(0, np.int8), "x": np.zeros(0), "y": np.zeros(0), "diameter": np.zeros(0), "id": np.zeros(0, np.int64)}
    a = np.concatenate(xyd, axis=1)
    return {"kind": np.concatenate(kind), "x": a[0], "y": a[1], "diameter": a[2], "id": np.concatenate(ids)}


def _obstacle_id_base(layer, I, J):
    """First obstacle id of each tile (I_a, J_b), flattened a-major: ids are 63-bit
    (zig I: 21 bits, zig J: 21 bits, layer: 1 bit, index in the tile: 20 bits)."""
    zi = np.where(I >= 0, 2 * I, -2 * I - 1).astype(np.int64)
    zj = np.where(J >= 0, 2 * J, -2 * J - 1).astype(np.int64)
    if zi.max() >= 1 << 21 or zj.max() >= 1 << 21:
        raise ValueError("terrain map too large for obstacle ids (more than 2^20 tiles per axis)")
    return (((((zi[:, None] << 21) | zj[None, :]) << 1) | layer) << 20).ravel()
