"""Speed of the map-mode leg planner, as ratios against a baseline measured in the same run.

Usage::

    python benchmarks/map_planner.py [--quick] [--distance LENGTH_M] [--sensing-distance LENGTH_M]
                                     [--mission] [--json FILE]

Measures, in one process (one core), at the Viking Lander 1 density
(L = 5.61 m^-2, s = 12.05 m^-1, σ = 24.98°):

1. the baseline: ONE search over the whole corridor of a 60 m leg (window
   = the whole leg, band = the corridor, the same kernels: A* to the goal
   site), s/km;
2. the windowed planner on the same 60 m leg, and the ratio baseline / windowed;
3. the windowed planner on a ``--distance`` leg (default 12 km; 1 km with
   ``--quick``) for the Table 4.3 design and the 12-robot CESLV optimum,
   full knowledge: s/km, km/s, tortuosity (driven / straight), ESLV;
4. the same designs with the sensing radius (3 m) on a ``--sensing-distance``
   leg (default 200 m), and the cost of limited perception (time ratio on the
   same leg and map);
5. with ``--mission``: one replicate of the whole eight-path mission for a
   12-robot plan (``rovsim.sim.mission.executor.run_mission``, map mode).

The first call compiles the numba kernels (cached on disk afterwards); a
warm-up leg runs before any timing.  Speeds vary with machine load; ratios
within one run are what is reported.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

# The 12-robot CESLV optimum of `rovsim tradespace missions/mars_viking1.toml --teams 12 --json` (seed 0) [m, rad].
CESLV12 = {"B": 0.9882848603710701, "d_w": 0.5422340187591603, "b_w": 0.054223456098936834, "eps": 0.17978050594553288,
           "h_c": 0.011478085925730928, "b_c": 0.0070554103863922826, "theta_up": 1.0949314740268372,
           "theta_dn": 0.7356339338561121, "h": 0.2079286977304025, "L": 0.5421048381118163}


def _designs():
    from rovsim.model.robot import RobotDesign, named_design

    return {"table_4_3": named_design("thesis-table-4.3"), "ceslv_12": RobotDesign(**CESLV12)}


def _leg(design, mission, D, seed, planner):
    from rovsim.sim.map.agent import map_replicate

    t0 = time.perf_counter()
    r = map_replicate(design, mission, D, seed, heading=0.3, planner=planner)
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "s_per_km": wall / (D / 1000.0), "km_per_s": (D / 1000.0) / wall, "status": r.status,
            "blocked_reason": r.info["blocked_reason"], "tortuosity": r.distance / D if r.status == "ok" else None,
            "eslv_m_s": r.eslv, "time_s": r.time if r.status == "ok" else None, "windows": r.info["windows"],
            "nodes": r.info["nodes"], "max_excursion_m": r.info["max_excursion_m"],
            "audit": [r.info["keepout_touched"], r.info["slope_violations"]]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--distance", type=float, default=None)
    ap.add_argument("--sensing-distance", type=float, default=200.0)
    ap.add_argument("--mission", action="store_true", help="also one replicate of the whole 12-robot mission")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    from rovsim.io.mission import load_mission
    from rovsim.sim.map.path_planner import DEFAULT_SENSING_RADIUS, PlannerOptions

    here = Path(__file__).resolve().parents[1]
    mission = load_mission(here / "rovsim" / "_missions" / "mars_viking1.toml")
    designs = _designs()
    D = a.distance or (1000.0 if a.quick else 12000.0)
    full = PlannerOptions()
    sens = PlannerOptions(sensing_radius=DEFAULT_SENSING_RADIUS)
    out = {"distance_m": D, "sensing_distance_m": a.sensing_distance, "sensing_radius_m": DEFAULT_SENSING_RADIUS}
    _leg(designs["ceslv_12"], mission, 20.0, 0, full)  # warm-up: numba kernels load or compile
    _leg(designs["ceslv_12"], mission, 20.0, 0, sens)

    # 1-2: one global search over the corridor vs the windowed search, same 60 m leg and map
    Lb = 60.0
    glob = PlannerOptions(window=Lb + 10.0, band=full.corridor)
    base = _leg(designs["ceslv_12"], mission, Lb, 1, glob)
    win = _leg(designs["ceslv_12"], mission, Lb, 1, full)
    out["baseline_global_dijkstra_60m"] = base
    out["windowed_60m"] = win
    print(f"baseline: one search over the {2 * full.corridor:g} m corridor of a {Lb:g} m leg: {base['s_per_km']:.1f} s/km "
          f"(status {base['status']}, driven/straight {base['tortuosity']})")
    print(f"windowed planner, same leg: {win['s_per_km']:.1f} s/km; baseline time / windowed time = "
          f"{base['s_per_km'] / win['s_per_km']:.2f} (driven/straight {win['tortuosity']})")

    # 3-4: the designs
    out["legs"] = {}
    for name, d in designs.items():
        f = _leg(d, mission, D, 2, full)
        out["legs"][f"{name}_full"] = f
        msg = f"{name:10s} full knowledge, {D / 1000:g} km: {f['wall_s']:.1f} s = {f['km_per_s']:.3f} km/s, status {f['status']}"
        if f["status"] == "ok":
            msg += f", driven/straight {f['tortuosity']:.3f}, ESLV {f['eslv_m_s']:.4f} m/s"
        else:
            msg += f" ({f['blocked_reason']})"
        print(msg + f"; {f['wall_s'] / base['wall_s'] * Lb / D:.2f} x the baseline's time per km" if base["wall_s"] else msg)
        s1 = _leg(d, mission, a.sensing_distance, 3, sens)
        f1 = _leg(d, mission, a.sensing_distance, 3, full)
        out["legs"][f"{name}_sensing"] = s1
        out["legs"][f"{name}_full_short"] = f1
        ratio = s1["time_s"] / f1["time_s"] if (s1["time_s"] and f1["time_s"]) else None
        out["legs"][f"{name}_perception_cost"] = ratio
        rs = "undefined (a leg did not finish)" if ratio is None else f"{ratio:.3f}"
        print(f"{name:10s} sensing {DEFAULT_SENSING_RADIUS:g} m, {a.sensing_distance:g} m: {s1['s_per_km']:.1f} s/km"
              f" ({s1['km_per_s']:.4f} km/s) vs full knowledge {f1['s_per_km']:.1f} s/km on the same leg;"
              f" time sensing / full = {rs}")

    if a.mission:
        from rovsim.planning.plan import make_plan
        from rovsim.sim.mission.executor import MissionParams, run_mission

        d = designs["ceslv_12"]
        plan = make_plan(mission, 12, 0.93, "natural")
        t0 = time.perf_counter()
        run = run_mission(MissionParams(plan, d, mission, mode="map"), 0)
        wall = time.perf_counter() - t0
        out["mission_12_robots"] = {"wall_s": wall, "status": [r.status for r in run.robots]}
        print(f"one replicate of the 8-path mission, 12 robots, map mode: {wall:.1f} s (target 60 s);"
              f" robots finished {sum(r.status == 'ok' for r in run.robots)}/{len(run.robots)}")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
