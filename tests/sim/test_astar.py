"""The planner's focused window search (A*) against a full Dijkstra on the same window.

Truth: the definition of the window's target.  The full multi-source Dijkstra
(``grid_kernels.dijkstra``, run until its heap is empty) gives the cost to come
of every reachable node; the best target is then the minimum over the targets
of cost + exit cost, with the exit cost computed here from the geometry (the
straight time hypot(D - t, d) / v from a far-edge node to B, or twice the
approach |n - B| / v of a goal-site node).  A* must return a target of that
same value (equal-cost ties may pick another node), its cost at the target
must be final (equal to the Dijkstra cost there), and when no target is
reachable it must say so and leave the full Dijkstra's costs.  Tolerance
1e-9 relative: the two searches add the same move costs in other orders and
the keys carry a heuristic, so only round-off can differ (path costs are
sums of a few hundred terms of order 0.1 s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rovsim.sim.map import path_planner as pl
from rovsim.sim.leg_params import check_traversability, leg_params
from rovsim.sim.map.terrain_map import TerrainMap


def _planner(p, source, frame):
    return pl.LegPlanner(p, source, frame, pl.PlannerOptions().validated())


def _seeds(win, planner, li, r):
    """Free nodes of local column ``li`` within r [m] of the line's node (j = 0), zero cost."""
    j = np.arange(win.nj)
    sel = (np.abs((j + win.j_lo) * planner.h) <= r) & (win.clr[li] > 0.0)
    return (li * win.nj + j[sel]).astype(np.int64), np.zeros(int(sel.sum()))


def _check(win, planner, seeds, scost, exit_cost):
    """A* and the exhaustive reference on one window; returns the reference value (inf: no target reachable)."""
    ref_cost, _ = win.search(planner, seeds, scost)
    tot = ref_cost.ravel() + exit_cost
    ref = float(tot.min()) if np.isfinite(tot).any() else math.inf
    cost, par, best = win.search_to(planner, seeds, scost, exit_cost)
    if best is None:
        assert ref == math.inf
        # exhausted: every reachable node settled, the same costs as the full Dijkstra
        fin = np.isfinite(ref_cost)
        assert np.array_equal(np.isfinite(cost), fin)
        np.testing.assert_allclose(cost[fin], ref_cost[fin], rtol=1e-12)
        return ref
    k = best[0] * win.nj + best[1]
    got = cost[best] + exit_cost[k]
    assert got == pytest.approx(ref, rel=1e-9)
    assert cost[best] == pytest.approx(ref_cost[best], rel=1e-9)  # final at the popped target
    ti, tj = win.backtrack(par, *best)
    assert ti[-1] == best[0] and tj[-1] == best[1] and (ti[0] * win.nj + tj[0]) in set(seeds.tolist())
    return ref


@pytest.mark.parametrize("density", [1.0, 3.0, 5.61])
def test_astar_window_optimum_equals_full_dijkstra_on_random_terrain(mission, table43, density):
    # random scenes: Viking slopes, crossable and keep-out rocks and ditches at the given density,
    # random legs of 12-30 m; one window on the middle of each leg (far-edge targets) and one holding B
    # (goal-site targets)
    m = mission.replace(**{"terrain.bump_L": density, "terrain.ditch_L": density})
    p = leg_params(table43, m, check_traversability(None, table43))
    rng = np.random.default_rng(int(density * 100))
    reached = 0
    for scene in range(4):
        tmap = TerrainMap.for_design(m, 1000 + scene, table43)
        A = rng.uniform(-40, 40, 2)
        ang = rng.uniform(0, 2 * math.pi)
        D = rng.uniform(12.0, 30.0)
        B = A + D * np.array([math.cos(ang), math.sin(ang)])
        frame = pl.LegFrame(A, B)
        planner = _planner(p, pl.MapSource(p, tmap, frame), frame)
        h, iB = planner.h, planner.iB
        # far-edge window over [0.2 D, 0.6 D] x ±(1-3) m
        i_lo, i_hi = int(0.2 * iB), int(0.6 * iB)
        half = int(rng.uniform(1.0, 3.0) / h)
        win = planner.window(i_lo, i_hi, -half, half)
        seeds, scost = _seeds(win, planner, 0, 0.5)
        exit_cost = np.full(win.ni * win.nj, np.inf)
        d_far = (np.arange(win.nj) + win.j_lo) * h
        exit_cost[(win.ni - 1) * win.nj:] = np.hypot(frame.D - i_hi * h, d_far) / p.v
        reached += np.isfinite(_check(win, planner, seeds, scost, exit_cost))
        # goal window over [0.7 D, B + 1 m] x ±2 m, targets: free nodes within 1 m of B
        i_lo = int(0.7 * iB)
        win = planner.window(i_lo, iB + int(1.0 / h), -int(2.0 / h), int(2.0 / h))
        seeds, scost = _seeds(win, planner, 0, 0.5)
        ti = (np.arange(win.ni)[:, None] + win.i_lo) * h
        dj = (np.arange(win.nj)[None, :] + win.j_lo) * h
        dist = np.hypot(ti - frame.D, dj)
        exit_cost = np.where((dist <= 1.0) & (win.clr > 0.0), 2.0 * dist / p.v, np.inf).ravel()
        reached += np.isfinite(_check(win, planner, seeds, scost, exit_cost))
    assert reached >= 2  # the scenes test found paths, not only "unreachable"


def test_astar_reports_unreachable_targets_like_the_exhaustive_search(params_flat):
    # a wall of overlapping keep-out discs across the whole window: no far-edge node is reachable;
    # A* must exhaust its heap (best None) with the full Dijkstra's costs on the near side
    p = params_flat
    frame = pl.LegFrame((0.0, 0.0), (12.0, 0.0))
    ys = np.arange(-30.0, 30.0, 0.45)
    src = pl.DiscSource(frame, np.stack([np.full(ys.size, 6.0), ys], 1), np.full(ys.size, 0.3))
    planner = _planner(p, src, frame)
    h = planner.h
    i_hi = int(10.0 / h)
    win = planner.window(0, i_hi, -int(2.0 / h), int(2.0 / h))
    seeds, scost = _seeds(win, planner, 0, 0.5)
    exit_cost = np.full(win.ni * win.nj, np.inf)
    exit_cost[(win.ni - 1) * win.nj:] = np.hypot(frame.D - i_hi * h, (np.arange(win.nj) + win.j_lo) * h) / p.v
    assert _check(win, planner, seeds, scost, exit_cost) == math.inf


@pytest.fixture(scope="module")
def params_flat(mission, table43):
    return leg_params(table43, mission, check_traversability(None, table43))
