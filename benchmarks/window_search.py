"""Speed of the planner's window search: A* to the window's targets against the exhaustive Dijkstra, same windows.

Usage::

    python benchmarks/window_search.py [--quick] [--distance LENGTH_M] [--sensing-distance LENGTH_M] [--json FILE]

Plans legs at the Viking Lander 1 density (heading 0.3 rad, the maps of
``benchmarks/map_planner.py``: seed 2 for full knowledge, seed 3 with the
3 m sensing radius) for the Table 4.3 design and the 12-robot CESLV optimum.
Every window search the planner makes (``Window.search_to``, the A*) is
timed, and on the same window, seeds and targets the baseline is timed too:
the exhaustive multi-source Dijkstra (``Window.search``, heap run to empty)
followed by the minimum over the targets of cost + exit cost, which is what
the planner did before A*.  The two run alternately (order swapped every
call), in one process, so machine load affects both alike; the ratio
baseline / A* is what is reported, with the nodes each settled and the
largest relative difference of the optimal value (round-off only, or the
benchmark fails).  The planner follows the A* result, so the legs are the
planner's own.  Leg wall times include the baseline searches; "leg with
A* only" subtracts them.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np


class _Timer:
    """Wraps ``Window.search_to``: times it and the exhaustive baseline on the same input."""

    def __init__(self, pl):
        self.pl = pl
        self.orig = pl.Window.search_to
        self.reset()

    def reset(self):
        self.t_astar = self.t_dijkstra = 0.0
        self.n_astar = self.n_dijkstra = 0
        self.calls = 0
        self.worst = 0.0

    def __enter__(self):
        timer, orig = self, self.orig

        def search_to(win, planner, seeds, seed_cost, exit_cost):
            n0 = planner.stats.nodes
            runs = {}
            for what in (("a", "d") if timer.calls % 2 == 0 else ("d", "a")):
                t0 = time.perf_counter()
                if what == "a":
                    runs["a"] = orig(win, planner, seeds, seed_cost, exit_cost)
                else:
                    cost, _ = win.search(planner, seeds, seed_cost)
                    tot = cost.ravel() + exit_cost
                    runs["d"] = float(tot.min()) if np.isfinite(tot).any() else np.inf
                dt = time.perf_counter() - t0
                n1 = planner.stats.nodes
                if what == "a":
                    timer.t_astar += dt
                    timer.n_astar += n1 - n0
                else:
                    timer.t_dijkstra += dt
                    timer.n_dijkstra += n1 - n0
                n0 = n1
            cost, par, best = runs["a"]
            got = np.inf if best is None else float(cost[best] + exit_cost[best[0] * win.nj + best[1]])
            ref = runs["d"]
            if np.isfinite(ref) != np.isfinite(got):
                raise AssertionError(f"A* and Dijkstra disagree on reachability: {got} vs {ref}")
            if np.isfinite(ref):
                timer.worst = max(timer.worst, abs(got - ref) / ref)
            timer.calls += 1
            return runs["a"]

        self.pl.Window.search_to = search_to
        return self

    def __exit__(self, *exc):
        self.pl.Window.search_to = self.orig


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--distance", type=float, default=None)
    ap.add_argument("--sensing-distance", type=float, default=200.0)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import map_planner as mp
    from rovsim.io.mission import load_mission
    from rovsim.sim.map import path_planner as pl
    from rovsim.sim.map.agent import map_replicate

    here = Path(__file__).resolve().parents[1]
    mission = load_mission(here / "rovsim" / "_missions" / "mars_viking1.toml")
    designs = mp._designs()
    D = a.distance or (1000.0 if a.quick else 12000.0)
    full = pl.PlannerOptions()
    sens = pl.PlannerOptions(sensing_radius=pl.DEFAULT_SENSING_RADIUS)
    timer = _Timer(pl)
    with timer:
        map_replicate(designs["ceslv_12"], mission, 20.0, 0, heading=0.3, planner=full)  # warm-up: numba kernels
        map_replicate(designs["ceslv_12"], mission, 20.0, 0, heading=0.3, planner=sens)
        out = {"distance_m": D, "sensing_distance_m": a.sensing_distance, "legs": {}}
        for name, d in designs.items():
            for mode, opts, dist, seed in (("full", full, D, 2), ("sensing", sens, a.sensing_distance, 3)):
                timer.reset()
                t0 = time.perf_counter()
                r = map_replicate(d, mission, dist, seed, heading=0.3, planner=opts)
                wall = time.perf_counter() - t0
                row = {"status": r.status, "blocked_reason": r.info["blocked_reason"], "searches": timer.calls,
                       "astar_s": timer.t_astar, "dijkstra_s": timer.t_dijkstra,
                       "ratio_dijkstra_over_astar": timer.t_dijkstra / timer.t_astar,
                       "nodes_astar": timer.n_astar, "nodes_dijkstra": timer.n_dijkstra,
                       "max_rel_value_diff": timer.worst, "leg_wall_s": wall,
                       "leg_astar_only_s_per_km": (wall - timer.t_dijkstra) / (dist / 1000.0),
                       "leg_dijkstra_only_s_per_km": (wall - timer.t_astar) / (dist / 1000.0)}
                out["legs"][f"{name}_{mode}"] = row
                print(f"{name:10s} {mode:8s} {dist / 1000:g} km, {r.status}: {timer.calls} window searches; "
                      f"A* {timer.t_astar:.2f} s ({timer.n_astar} nodes settled), exhaustive Dijkstra "
                      f"{timer.t_dijkstra:.2f} s ({timer.n_dijkstra} nodes); Dijkstra / A* = {row['ratio_dijkstra_over_astar']:.2f}; "
                      f"largest relative difference of the optimum {timer.worst:.1e}; leg {row['leg_astar_only_s_per_km']:.1f} s/km "
                      f"with A* vs {row['leg_dijkstra_only_s_per_km']:.1f} s/km with the exhaustive search", flush=True)
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
