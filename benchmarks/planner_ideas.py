"""What each proposed speed-up of the map-mode leg planner could give, as ratios measured in one run.

Usage::

    python benchmarks/planner_ideas.py [--quick] [--distance LENGTH_M] [--oracle-distance LENGTH_M]
                                       [--tile-distance LENGTH_M] [--json FILE]

Plans one full-knowledge leg (``--distance``, default 12 km; 1 km with
``--quick``; heading 0.3 rad, map seed 2 as ``benchmarks/map_planner.py``)
for the Table 4.3 design and the 12-robot CESLV optimum at the Viking
Lander 1 density, with the current planner, and measures on the planner's
own windows, in the same process:

1. **the leg** (``map_replicate``): wall time, km/s, and where it goes: the
   window searches (A*), the window rasters (``Window.__init__``: clearance,
   crossing-delay field, slope masks, node cells), the map reading
   (``MapSource.load``, map tiles generated on first use) and the rest.
2. **no restart when the band doubles**: the A* time spent in searches
   whose result is thrown away because the band is then widened (no target,
   or the path touches the band's edge).  Resuming instead of restarting can
   save at most that time (a resumed search still has to settle the new
   band), so leg time / (leg time - that time) is an upper bound of its
   speed-up.
3. **rasters shared between overlapping windows**: the raster time of the
   nodes that an earlier window of the leg had already rasterised (on each
   row, the overlap with the hull of the columns rasterised before; the
   window's raster time is shared out in proportion to its nodes): what a
   shared raster would not stamp again; upper bound leg time / (leg time -
   that time).
4. **map tiles shared by legs over the same ground**: the same leg planned
   a second time on the same :class:`TerrainMap` object (its tiles already
   generated and cached) against a fresh map; measured ratio.  The bare
   planner (:func:`rovsim.sim.map.path_planner.plan_leg`) is timed, cold
   and warm alternately (3 times, median), on a leg of ``--tile-distance``
   (default 1 km).
5. **an admissible cost-to-go heuristic per window**: an oracle bound.  On
   each window search of a leg of ``--oracle-distance`` (default 1 km; 300 m
   with ``--quick``) the exact cost-to-go H* (a backward
   Dijkstra from the window's targets, each starting at its exit cost, over
   the same moves, checks and costs) is computed, and A* is re-run with
   h = max(straight time, α H*) for α = 1, 0.99, 0.95, 0.9, 0.8 (each consistent:
   α H* is a scaled exact distance, α <= 1).  Any coarse heuristic gives at
   most what the exact one (α = 1) gives; α < 1 shows how fast the gain falls
   when the heuristic misses a fraction of the true cost.  Reported: nodes
   settled and A* time against the current straight-line A* on the same
   windows (the time of the backward search itself, which a real heuristic
   would replace by a coarse one, is not counted), and the largest relative
   difference of the optimal value (round-off only, or the run fails).

Speeds vary with machine load; each ratio is formed from times taken in the
same run, interleaved where the two variants run on the same input.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

from rovsim.sim.map.grid_kernels import _grow, _pop, _push, ball_cover, box_allows, segment_clear_fat, segment_slope

ROOT = Path(__file__).resolve().parents[1]


# ----------------------------------------------------------------------------
# Oracle heuristic (idea 5): backward Dijkstra and A* with a node heuristic
# ----------------------------------------------------------------------------
@njit(cache=False)
def _backward(grid, slopes, fat, model, exit_cost):
    """Exact cost-to-go [s] of every node to the targets (exit_cost finite), over the moves of the planner's search."""
    clr, gam = grid.clr, grid.gam
    t0, d0, h = grid.t0, grid.d0, grid.h
    masks, gvec, cell = slopes.masks, slopes.gvec, slopes.cell
    dirs, dir_len, wxy = model.dirs, model.dir_len, model.wxy
    cover, ncover = model.cover, model.ncover
    inv_v, climb_k = model.inv_v, model.climb_k
    ni, nj = clr.shape
    H = np.full((ni, nj), np.inf)
    done = np.zeros((ni, nj), np.bool_)
    hk = np.empty(1024)
    hv = np.empty(1024, np.int64)
    pos = np.full(ni * nj, -1, np.int64)
    n = 0
    for u in range(ni * nj):
        if exit_cost[u] < np.inf and clr[u // nj, u % nj] > 0.0:
            H[u // nj, u % nj] = exit_cost[u]
            if n >= hk.size:
                hk, hv = _grow(hk, hv, n)
            n = _push(hk, hv, n, exit_cost[u], u, pos)
    while n > 0:
        _, u, n = _pop(hk, hv, n, pos)
        i2 = u // nj
        j2 = u % nj
        if done[i2, j2]:
            continue
        done[i2, j2] = True
        c2 = clr[i2, j2]
        for k in range(dirs.shape[0]):
            i = i2 - dirs[k, 0]
            j = j2 - dirs[k, 1]
            if i < 0 or i >= ni or j < 0 or j >= nj or done[i, j]:
                continue
            cp = clr[i, j]
            if cp <= 0.0:
                continue
            ln = dir_len[k]
            pxc = cell[0, i, j]
            pyc = cell[1, i, j]
            w = ln * (inv_v + 0.5 * (gam[i, j] + gam[i2, j2]))
            dz = gvec[pxc, pyc, 0] * wxy[k, 0] + gvec[pxc, pyc, 1] * wxy[k, 1]
            if dz > 0.0:
                w += climb_k * dz
            nc = H[i2, j2] + w
            if not nc < H[i, j]:
                continue
            if cp + c2 <= ln and not ball_cover(clr, i, j, k, cp, c2, ln, cover, ncover):
                if not segment_clear_fat(t0 + i * h, d0 + j * h, t0 + i2 * h, d0 + j2 * h, fat):
                    continue
            qxc = cell[0, i2, j2]
            qyc = cell[1, i2, j2]
            if qxc == pxc and qyc == pyc:
                if (masks[0, pxc, pyc] & (np.uint32(1) << np.uint32(k))) == 0:
                    continue
            elif not box_allows(masks, pxc, pyc, qxc, qyc, k):
                ok, _ = segment_slope(t0 + i * h, d0 + j * h, t0 + i2 * h, d0 + j2 * h, slopes, 0.0, True)
                if not ok:
                    continue
            H[i, j] = nc
            if n >= hk.size:
                hk, hv = _grow(hk, hv, n)
            n = _push(hk, hv, n, nc, np.int64(i * nj + j), pos)
    return H


@njit(cache=False)
def _astar_h(grid, slopes, fat, model, seeds, seed_cost, hh, exit_cost):
    """The planner's A* (:func:`rovsim.sim.map.grid_kernels.astar`) with the node heuristic ``hh`` (ni, nj) [s]
    in place of the straight time; nodes with hh = inf cannot reach a target and are not pushed.
    Returns (best value g + exit, settled)."""
    clr, gam = grid.clr, grid.gam
    t0, d0, h = grid.t0, grid.d0, grid.h
    masks, gvec, cell = slopes.masks, slopes.gvec, slopes.cell
    dirs, dir_len, wxy = model.dirs, model.dir_len, model.wxy
    cover, ncover = model.cover, model.ncover
    inv_v, climb_k = model.inv_v, model.climb_k
    ni, nj = clr.shape
    cost = np.full((ni, nj), np.inf)
    done = np.zeros((ni, nj), np.bool_)
    hk = np.empty(1024)
    hv = np.empty(1024, np.int64)
    pos = np.full(ni * nj, -1, np.int64)
    n = 0
    for s in range(seeds.size):
        i = seeds[s] // nj
        j = seeds[s] % nj
        if seed_cost[s] < cost[i, j] and hh[i, j] < np.inf:
            cost[i, j] = seed_cost[s]
            if n >= hk.size:
                hk, hv = _grow(hk, hv, n)
            n = _push(hk, hv, n, seed_cost[s] + hh[i, j], seeds[s], pos)
    settled = 0
    best = np.inf
    while n > 0:
        key, u, n = _pop(hk, hv, n, pos)
        if u < 0:
            best = key
            break
        i = u // nj
        j = u % nj
        if done[i, j]:
            continue
        done[i, j] = True
        settled += 1
        c = cost[i, j]
        if exit_cost[u] < np.inf:
            if n >= hk.size:
                hk, hv = _grow(hk, hv, n)
            n = _push(hk, hv, n, c + exit_cost[u], -1 - u, pos)
        cp = clr[i, j]
        pxc = cell[0, i, j]
        pyc = cell[1, i, j]
        for k in range(dirs.shape[0]):
            i2 = i + dirs[k, 0]
            j2 = j + dirs[k, 1]
            if i2 < 0 or i2 >= ni or j2 < 0 or j2 >= nj or done[i2, j2]:
                continue
            c2 = clr[i2, j2]
            ln = dir_len[k]
            if c2 <= 0.0 or not hh[i2, j2] < np.inf:
                continue
            w = ln * (inv_v + 0.5 * (gam[i, j] + gam[i2, j2]))
            dz = gvec[pxc, pyc, 0] * wxy[k, 0] + gvec[pxc, pyc, 1] * wxy[k, 1]
            if dz > 0.0:
                w += climb_k * dz
            nc = c + w
            if not nc < cost[i2, j2]:
                continue
            if cp + c2 <= ln and not ball_cover(clr, i, j, k, cp, c2, ln, cover, ncover):
                if not segment_clear_fat(t0 + i * h, d0 + j * h, t0 + i2 * h, d0 + j2 * h, fat):
                    continue
            qxc = cell[0, i2, j2]
            qyc = cell[1, i2, j2]
            if qxc == pxc and qyc == pyc:
                if (masks[0, pxc, pyc] & (np.uint32(1) << np.uint32(k))) == 0:
                    continue
            elif not box_allows(masks, pxc, pyc, qxc, qyc, k):
                ok, _ = segment_slope(t0 + i * h, d0 + j * h, t0 + i2 * h, d0 + j2 * h, slopes, 0.0, True)
                if not ok:
                    continue
            cost[i2, j2] = nc
            if n >= hk.size:
                hk, hv = _grow(hk, hv, n)
            n = _push(hk, hv, n, nc + hh[i2, j2], np.int64(i2 * nj + j2), pos)
    return best, settled


ALPHAS = (1.0, 0.99, 0.95, 0.9, 0.8)


# ----------------------------------------------------------------------------
# Instrumentation of one leg
# ----------------------------------------------------------------------------
class _Probe:
    """Wraps the planner's window construction, map reading and window search to time them (ideas 1-3, 5)."""

    def __init__(self, pl, oracle: bool):
        self.pl = pl
        self.oracle = oracle
        self.reset()

    def reset(self):
        self.t_search = self.t_raster = self.t_load = 0.0
        self.t_discarded = 0.0  # A* time of searches followed by a widening
        self.t_raster_repeat = 0.0  # raster time of rows rasterised before over the same or a wider band
        self.searches = 0
        self.rows = {}  # global row -> hull (j_lo, j_hi) of the columns rasterised so far
        self.pending = None  # (planner, widenings before, A* time) of the last search
        self.o_time = {"straight": 0.0, **{a: 0.0 for a in ALPHAS}}
        self.o_nodes = {"straight": 0, **{a: 0 for a in ALPHAS}}
        self.o_worst = 0.0
        self.o_windows = 0

    def _settle_pending(self, planner):
        if self.pending is not None:
            p, w0, dt = self.pending
            if p.stats.widenings > w0:
                self.t_discarded += dt
            self.pending = None

    def __enter__(self):
        pl, probe = self.pl, self
        self.orig = (pl.Window.__init__, pl.MapSource.load, pl.Window.search_to, pl.LegPlanner._result)
        o_init, o_load, o_search, o_result = self.orig

        def init(win, planner, i_lo, i_hi, j_lo, j_hi, scene):
            probe._settle_pending(planner)
            t0 = time.perf_counter()
            o_init(win, planner, i_lo, i_hi, j_lo, j_hi, scene)
            dt = time.perf_counter() - t0
            probe.t_raster += dt
            rep = 0  # nodes of this window inside the columns an earlier window rasterised on the same row
            for r in range(i_lo, i_hi + 1):
                seen = probe.rows.get(r)
                if seen is None:
                    probe.rows[r] = (j_lo, j_hi)
                else:
                    rep += max(0, min(seen[1], j_hi) - max(seen[0], j_lo) + 1)
                    probe.rows[r] = (min(seen[0], j_lo), max(seen[1], j_hi))
            probe.t_raster_repeat += dt * rep / ((i_hi - i_lo + 1) * (j_hi - j_lo + 1))

        def load(src, *a):
            t0 = time.perf_counter()
            out = o_load(src, *a)
            probe.t_load += time.perf_counter() - t0
            return out

        def search_to(win, planner, seeds, seed_cost, exit_cost):
            t0 = time.perf_counter()
            out = o_search(win, planner, seeds, seed_cost, exit_cost)
            dt = time.perf_counter() - t0
            probe.t_search += dt
            probe.searches += 1
            probe.pending = (planner, planner.stats.widenings, dt)
            if probe.oracle and out[2] is not None:
                probe._oracle(win, planner, seeds, seed_cost, exit_cost, out)
            return out

        def result(planner, *a):
            probe._settle_pending(planner)
            return o_result(planner, *a)

        pl.Window.__init__, pl.MapSource.load, pl.Window.search_to, pl.LegPlanner._result = init, load, search_to, result
        return self

    def __exit__(self, *exc):
        pl = self.pl
        pl.Window.__init__, pl.MapSource.load, pl.Window.search_to, pl.LegPlanner._result = self.orig

    def _oracle(self, win, planner, seeds, seed_cost, exit_cost, out):
        from rovsim.sim.map import grid_kernels as gs

        fat = win.fat_buckets(planner)
        cost, _, best = out
        ref = float(cost[best] + exit_cost[best[0] * win.nj + best[1]])
        H = _backward(win.grid, win.slopes, fat, planner.model, exit_cost)
        ii, jj = np.meshgrid(np.arange(win.ni), np.arange(win.nj), indexing="ij")
        straight = np.hypot(win.t0 + ii * planner.h - planner.frame.D, win.d0 + jj * planner.h) * planner.model.inv_v
        straight = np.where(np.isfinite(H), straight, np.inf)
        order = ["straight", *ALPHAS]
        if self.o_windows % 2:
            order = order[::-1]
        for a in order:
            if a == "straight":
                t0 = time.perf_counter()
                _, _, _, st = gs.astar(win.grid, win.slopes, fat, planner.model, seeds, seed_cost, float(planner.frame.D),
                                       0.0, exit_cost)
                self.o_time[a] += time.perf_counter() - t0
                self.o_nodes[a] += int(st)
                continue
            hh = np.maximum(straight, a * H)
            t0 = time.perf_counter()
            val, st = _astar_h(win.grid, win.slopes, fat, planner.model, seeds, seed_cost, hh, exit_cost)
            self.o_time[a] += time.perf_counter() - t0
            self.o_nodes[a] += int(st)
            rel = abs(val - ref) / ref
            if not rel < 1e-9:
                raise AssertionError(f"oracle A* (alpha {a}) found {val!r}, the planner {ref!r}")
            self.o_worst = max(self.o_worst, rel)
        self.o_windows += 1


def _warm(mission, designs, pl):
    """Load or compile the planner's kernels and compile the oracle's (numba, no disk cache) before any timing."""
    leg_breakdown(mission, designs["ceslv_12"], 20.0, True, pl)


def leg_breakdown(mission, design, D, oracle, pl):
    """Ideas 1-3 (and 5 with ``oracle``) on one leg: a dict of times [s] and ratios."""
    from rovsim.sim.map.agent import map_replicate

    opts = pl.PlannerOptions(max_nodes=10**9)  # a 12 km leg of the Table 4.3 design settles more than the default 2e7
    probe = _Probe(pl, oracle=False)
    with probe:
        t0 = time.perf_counter()
        r = map_replicate(design, mission, D, 2, heading=0.3, planner=opts)
        wall = time.perf_counter() - t0
    out = {"status": r.status, "wall_s": wall, "km_per_s": D / 1000.0 / wall, "windows": r.info["windows"],
           "widenings": r.info["widenings"], "nodes": r.info["nodes"],
           "search_s": probe.t_search, "raster_s": probe.t_raster, "map_read_s": probe.t_load,
           "rest_s": wall - probe.t_search - probe.t_raster - probe.t_load,
           "no_restart": {"discarded_search_s": probe.t_discarded,
                          "upper_bound_ratio": wall / (wall - probe.t_discarded)},
           "shared_rasters": {"repeated_raster_s": probe.t_raster_repeat,
                              "upper_bound_ratio": wall / (wall - probe.t_raster_repeat)}}
    if oracle:
        probe = _Probe(pl, oracle=True)
        with probe:
            map_replicate(design, mission, D, 2, heading=0.3, planner=opts)
        base_t, base_n = probe.o_time["straight"], probe.o_nodes["straight"]
        out["heuristic_oracle"] = {"windows": probe.o_windows, "straight_astar_s": base_t, "straight_nodes": base_n,
                                   "max_rel_value_diff": probe.o_worst,
                                   "alpha": {str(a): {"astar_s": probe.o_time[a], "nodes": probe.o_nodes[a],
                                                      "time_ratio": base_t / probe.o_time[a],
                                                      "node_ratio": base_n / probe.o_nodes[a]} for a in ALPHAS}}
    return out


def shared_tiles(mission, design, D, repeats, pl):
    """Idea 4: the bare planner on a fresh map against a second plan of the same leg on the same map object."""
    from rovsim.sim.leg_params import check_traversability, leg_params
    from rovsim.sim.map.terrain_map import TerrainMap

    p = leg_params(design, mission, check_traversability(None, design))
    B = (D * math.cos(0.3), D * math.sin(0.3))
    opts = pl.PlannerOptions()
    cold, warm = [], []
    for k in range(repeats):
        m = TerrainMap.for_design(mission, 2, design)
        t0 = time.perf_counter()
        a = pl.plan_leg(p, m, (0.0, 0.0), B, opts)
        cold.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        b = pl.plan_leg(p, m, (0.0, 0.0), B, opts)
        warm.append(time.perf_counter() - t0)
        if not np.array_equal(a.points, b.points):
            raise AssertionError("the same leg planned twice on one map differs")
    c, w = statistics.median(cold), statistics.median(warm)
    return {"length_m": D, "cold_s": c, "warm_s": w, "ratio": c / w}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--distance", type=float, default=None, help="leg length [m] (default 12 km; 1 km with --quick)")
    ap.add_argument("--oracle-distance", type=float, default=None,
                    help="leg length [m] of the heuristic oracle (default 1 km; 300 m with --quick)")
    ap.add_argument("--tile-distance", type=float, default=None, help="leg length [m] of idea 4 (default 1 km; 300 m with --quick)")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import map_planner as mp
    from rovsim.io.mission import load_mission
    from rovsim.sim.map import path_planner as pl

    mission = load_mission(ROOT / "rovsim" / "_missions" / "mars_viking1.toml")
    designs = mp._designs()
    D = a.distance or (1000.0 if a.quick else 12000.0)
    Do = a.oracle_distance or (300.0 if a.quick else 1000.0)
    Dt = a.tile_distance or (300.0 if a.quick else 1000.0)
    _warm(mission, designs, pl)
    out = {"distance_m": D, "oracle_distance_m": Do, "tile_distance_m": Dt, "designs": {}}
    for name, d in designs.items():
        res = leg_breakdown(mission, d, D, False, pl)
        res["oracle_leg"] = leg_breakdown(mission, d, Do, True, pl)["heuristic_oracle"]
        res["shared_tiles"] = shared_tiles(mission, d, Dt, 3, pl)
        out["designs"][name] = res
        w = res["wall_s"]
        print(f"{name:10s} {D / 1000:g} km leg ({res['status']}): {w:.2f} s = {res['km_per_s']:.3f} km/s; "
              f"A* {res['search_s'] / w:.0%}, rasters {res['raster_s'] / w:.0%}, map reading {res['map_read_s'] / w:.0%}, "
              f"rest {res['rest_s'] / w:.0%}; {res['windows']} windows, {res['widenings']} widenings", flush=True)
        nr, sr = res["no_restart"], res["shared_rasters"]
        print(f"  no restart on widening: {nr['discarded_search_s']:.2f} s of A* thrown away; upper bound "
              f"{nr['upper_bound_ratio']:.3f} x")
        print(f"  shared rasters: {sr['repeated_raster_s']:.2f} s rasterising rows already rasterised; upper bound "
              f"{sr['upper_bound_ratio']:.3f} x")
        st = res["shared_tiles"]
        print(f"  shared map tiles: {Dt:g} m plan_leg on a fresh map {st['cold_s']:.3f} s, again on the same map "
              f"{st['warm_s']:.3f} s: {st['ratio']:.3f} x")
        o = res["oracle_leg"]
        print(f"  exact cost-to-go heuristic ({Do:g} m leg, {o['windows']} windows): straight-line A* "
              f"{o['straight_nodes']} nodes, {o['straight_astar_s']:.3f} s; "
              + "; ".join(f"alpha {k}: {v['nodes']} nodes ({v['node_ratio']:.2f} x fewer), A* {v['time_ratio']:.2f} x faster"
                          for k, v in o["alpha"].items())
              + f" (optimum differs by <= {o['max_rel_value_diff']:.1e})", flush=True)
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
