"""Speed of the traversal engine, as ratios against baselines measured in the same run.

Usage::

    python benchmarks/traverse.py [--quick] [--json FILE]

Measures, in one process (so "per core"):

1. the ceiling: numpy's raw ``Generator.standard_exponential`` in the engine's
   chunk size, numbers per second;
2. thesis mode (:func:`rovsim.sim.traverse.simulate_thesis`, Table 4.3 design,
   Viking Lander 1 terrain, 12 km legs): obstacle events per second (an event
   is one slope patch, bump or ditch met, every cascade layer included);
3. the baseline: the same traverse written as a straightforward Python loop
   per event with the standard library's ``random`` (exponential gaps and
   sizes, a Gaussian per patch, the same cascade), events per second;
4. the cost of the 2D contact checks (numpy index vs pymunk segment queries
   on the same scene).  Map mode's leg planner: ``benchmarks/map_planner.py``.

Speeds vary with machine load; the ratios are what is reported.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import sys
import time
from pathlib import Path

import numpy as np


def exp_ceiling(seconds=1.0):
    from rovsim.sim.thesis.renewal import CHUNK

    g = np.random.default_rng(0)
    n = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        g.standard_exponential(CHUNK)
        n += CHUNK
    return n / (time.perf_counter() - t0)


def thesis_engine(design, mission, D, n):
    from rovsim.sim.traverse import simulate_thesis

    t0 = time.perf_counter()
    b = simulate_thesis(design, mission, D, n, rng=1, progress=False)
    dt = time.perf_counter() - t0
    events = int(sum(b.counts[c].sum() for c in b.counts))
    return events / dt, events, dt, b


def python_loop_traverse(rnd, D, patch, width, mu, sig, theta_up, theta_dn, streams, v, k, t_star):
    """One thesis-mode traverse, one Python step per event (stdlib random).  Returns (time [s], events)."""
    x = D
    driven = 0.0
    delay = 0.0
    events = 0
    while x > 0.0:
        driven += x
        extra = 0.0
        # slope patches: floor(x/Δ + U), Gaussian angles (Eq. 2.1, §2.2.2)
        for _ in range(int(x / patch + rnd.random())):
            th = rnd.gauss(mu, sig)
            events += 1
            if th > theta_up or th < -theta_dn:
                extra += patch  # Eq. (3.7)
            elif th > 0.0:
                delay += k * patch * th / (v * theta_up)  # Eq. (3.5)
        # bumps and ditches: Poisson stream of rate L (c + 1/s), sizes (c+y) s² e^{-sy}/(sc+1) (Eq. 2.5)
        for L, s, ystar, ts in streams:
            lam = L * (width + 1.0 / s)
            p_exp = s * width / (s * width + 1.0)
            pos = rnd.expovariate(lam)
            while pos < x:
                y = rnd.expovariate(s) if rnd.random() < p_exp else rnd.expovariate(s) + rnd.expovariate(s)
                events += 1
                if y > ystar:
                    extra += 0.5 * (math.pi - 2.0) * y  # Eq. (3.3)
                else:
                    delay += ts * y / ystar  # Eq. (3.2)
                pos += rnd.expovariate(lam)
        x = extra  # App. D: the detours are new ground
    return driven / v + delay, events


def python_baseline(design, mission, D, n):
    t = mission.terrain
    v = float(mission.constants.velocity_factor * (2 * design.h + design.L))
    streams = [(t.bump_L, t.bump_s, design.h, mission.delays.t_star_bump), (t.ditch_L, t.ditch_s, design.L, mission.delays.t_star_ditch)]
    rnd = random.Random(1)
    ev = 0
    times = []
    t0 = time.perf_counter()
    for _ in range(n):
        tt, e = python_loop_traverse(rnd, D, design.B, design.C + 2 * design.b_w, t.slope_mean, t.slope_sigma, design.theta_up,
                                     design.theta_dn, streams, v, mission.delays.k_slope, None)
        ev += e
        times.append(tt)
    dt = time.perf_counter() - t0
    return ev / dt, ev, dt, D / float(np.mean(times))


def contact_cost():
    """A map-agent-sized scene: 5000 discs, 500 thick segments; build and query times of each index."""
    import pymunk  # noqa: F401  (imports outside the timed regions)
    from scipy.spatial import cKDTree  # noqa: F401

    from rovsim.sim.map.disc_index import DiscIndex, Path2D, discs_touching_path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "sim"))  # pymunk's reference scene
    from _pymunk_scene import PymunkDiscScene

    rng = np.random.default_rng(0)
    n = 5000
    c = rng.uniform(0, 100, (n, 2))
    r = rng.exponential(1 / 12.05, n)
    p0 = rng.uniform(0, 100, (500, 2))
    p1 = p0 + rng.normal(scale=1.0, size=(500, 2))
    hw = 0.4
    t0 = time.perf_counter()
    idx = DiscIndex(c, r)
    t_idx_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    idx.segments_touching(p0, p1, hw)
    t_idx = time.perf_counter() - t0
    t0 = time.perf_counter()
    scene = PymunkDiscScene(c, r)
    t_pm_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    scene.segments_touching(p0, p1, hw)
    t_pm = time.perf_counter() - t0
    path = Path2D.segments(p0[:, 0], p0[:, 1], p1[:, 0], p1[:, 1])
    t0 = time.perf_counter()
    discs_touching_path(path, c[:, 0], c[:, 1], r + hw, axis_y=None)
    t_sort = time.perf_counter() - t0
    return {"segments": 500, "discs": n, "kdtree_us_per_segment": 1e6 * t_idx / 500, "pymunk_us_per_segment": 1e6 * t_pm / 500,
            "sort_search_us_per_segment": 1e6 * t_sort / 500, "kdtree_build_ms": 1e3 * t_idx_build,
            "pymunk_build_ms": 1e3 * t_pm_build, "sort_search_build_ms": 0.0}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="traversal engine speed")
    p.add_argument("--quick", action="store_true", help="shorter runs (1 km map legs)")
    p.add_argument("--json", default=None, metavar="FILE", help="also write the numbers to FILE")
    a = p.parse_args(argv)

    import rovsim

    mission = rovsim.load_mission(rovsim.io.mission.MISSIONS_DIR / "mars_viking1.toml")
    design = rovsim.named_design("thesis-table-4.3")
    out = {}
    ceil = exp_ceiling(0.5 if a.quick else 1.5)
    out["numpy_exponential_per_s"] = ceil
    n_th = 20 if a.quick else 100
    eng, ev, dt, batch = thesis_engine(design, mission, 12000.0, n_th)
    out["thesis"] = {"events_per_s": eng, "events": ev, "wall_s": dt, "replicates": n_th, "leg_m": 12000.0,
                     "eslv": batch.eslv()["eslv"]}
    n_py = 2 if a.quick else 6
    py, ev_py, dt_py, eslv_py = python_baseline(design, mission, 12000.0, n_py)
    out["python_loop"] = {"events_per_s": py, "events": ev_py, "wall_s": dt_py, "replicates": n_py, "eslv": eslv_py}
    out["ratios"] = {"engine_over_python_loop": eng / py, "engine_over_exponential_ceiling": eng / ceil,
                     "exponentials_per_event_at_ceiling": ceil / eng}
    print(f"numpy standard_exponential ceiling: {ceil / 1e6:.1f} M numbers/s")
    print(f"thesis engine: {eng / 1e6:.1f} M events/s ({ev} events, {n_th} x 12 km, {dt:.2f} s)  ESLV {batch.eslv()['eslv']:.4f}")
    print(f"python loop (stdlib random): {py / 1e6:.2f} M events/s ({ev_py} events, {dt_py:.2f} s)  ESLV {eslv_py:.4f}")
    print(f"  engine / python loop = {eng / py:.1f} x   engine / exponential ceiling = {eng / ceil:.2f}")

    # map mode (the leg planner) has its own benchmark: benchmarks/map_planner.py
    out["contact"] = contact_cost()
    c = out["contact"]
    print(f"contact checks ({c['discs']} discs, {c['segments']} thick segments): k-d tree {c['kdtree_us_per_segment']:.1f} us/segment,"
          f" sort-and-search {c['sort_search_us_per_segment']:.1f} us/segment, pymunk {c['pymunk_us_per_segment']:.1f} us/segment;"
          f" build: k-d tree {c['kdtree_build_ms']:.1f} ms, pymunk space {c['pymunk_build_ms']:.1f} ms, sort-and-search none (sorts per call)")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
