"""Speed of the map-mode leg planner, as ratios against a baseline measured in the same run.

Usage::

    python benchmarks/map_planner.py [--quick] [--distance LENGTH_M] [--sensing-distance LENGTH_M]
                                     [--mission] [--json FILE]
    python benchmarks/map_planner.py --certified [--certified-legs N] [--certified-length LENGTH_M]
                                     [--repeats K] [--extra-team R] [--seed S] [--json FILE]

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

``--certified`` (alone; the measurements above are skipped): the cost of the
certified verdict.  On the same legs (``--certified-legs`` legs of
``--certified-length`` m, each from the origin at a random heading on its
own map, streams of :func:`rovsim.runtime.seeds.replicate_seeds` of
``--seed``) for Table 4.3 and the 12-robot optimum of the tradespace
(``run_tradespace(mission, [12], starts=16, seed=0)``; ``--extra-team R``
adds the optimum of R), it times the bare planner
:func:`rovsim.sim.map.path_planner.plan_leg` (one grid, one corridor: the
baseline) against :func:`rovsim.sim.map.leg_verdict.decide_leg` (certificate,
refinement, widening to 100 m), each on a fresh copy of the leg's map,
alternating which goes first and repeating ``--repeats`` times (median per
leg).  It prints the ratio of the medians over the legs the bare planner
finishes (target <= 1.2x) and, separately, the cost on the legs it does
not finish (what the verdict then costs, and what it decided).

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


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def _median(x):
    import statistics

    return statistics.median(x) if x else None


def certified(mission, legs, length, repeats, seed, extra_teams=()) -> dict:
    """Bare planner (one attempt) against the certified verdict, on the same legs (see the module docstring)."""
    import math

    import numpy as np

    from rovsim.model.robot import named_design
    from rovsim.runtime.seeds import child, replicate_seeds
    from rovsim.sim.leg_params import check_traversability, leg_params
    from rovsim.sim.map.leg_verdict import decide_leg
    from rovsim.sim.map.path_planner import PlannerOptions, plan_leg
    from rovsim.sim.map.terrain_map import TerrainMap
    from rovsim.tradespace import run_tradespace

    teams = sorted({12, *extra_teams})
    ts = run_tradespace(mission, teams, starts=16, seed=0, progress=False, strategy_b=False)
    designs = {"table_4_3": named_design("thesis-table-4.3")}
    designs.update({f"optimum_{r}": ts.teams[r].design for r in teams if ts.teams[r].feasible})
    opts = PlannerOptions()  # W = 25 m, widen to 100 m, h0 = w/10, floor h0/4
    out = {"legs": legs, "length_m": length, "repeats": repeats, "seed": seed,
           "options": {"corridor": opts.corridor, "on_blocked": opts.on_blocked, "max_corridor": opts.max_corridor},
           "designs": {}}
    for name, d in designs.items():
        p = leg_params(d, mission, check_traversability(None, d))
        # warm-up (numba kernels) on a short leg
        w = TerrainMap.for_design(mission, 0, d)
        plan_leg(p, w, (0.0, 0.0), (10.0, 0.0), opts)
        decide_leg(p, TerrainMap.for_design(mission, 0, d), (0.0, 0.0), (10.0, 0.0), opts)
        rows = []
        for i, ss in enumerate(replicate_seeds(seed, legs)):
            heading = float(np.random.default_rng(child(ss, 1)).uniform(0.0, 2.0 * math.pi))
            B = (length * math.cos(heading), length * math.sin(heading))
            tb, tv = [], []
            for k in range(repeats):
                def bare():
                    return plan_leg(p, TerrainMap.for_design(mission, child(ss, 0), d), (0.0, 0.0), B, opts)

                def verdict():
                    return decide_leg(p, TerrainMap.for_design(mission, child(ss, 0), d), (0.0, 0.0), B, opts)

                if (i + k) % 2 == 0:  # alternate which goes first
                    t1, plan = _timed(bare)
                    t2, v = _timed(verdict)
                else:
                    t2, v = _timed(verdict)
                    t1, plan = _timed(bare)
                tb.append(t1)
                tv.append(t2)
            rows.append({"leg": i, "bare_status": plan.status, "bare_s": _median(tb), "verdict_s": _median(tv),
                         "verdict": v.status, "corridor_m": v.corridor, "resolution_m": v.resolution,
                         "attempts": len(v.attempts), "nodes_bare": plan.stats.nodes})
        fin = [r for r in rows if r["bare_status"] == "ok"]
        rest = [r for r in rows if r["bare_status"] != "ok"]
        mb, mv = _median([r["bare_s"] for r in fin]), _median([r["verdict_s"] for r in fin])
        res = {"rows": rows, "finished": len(fin), "not_finished": len(rest),
               "finished_median_bare_s": mb, "finished_median_verdict_s": mv,
               "finished_ratio_of_medians": (mv / mb) if fin else None,
               "finished_per_leg_ratio_median": _median([r["verdict_s"] / r["bare_s"] for r in fin]),
               "not_finished_median_bare_s": _median([r["bare_s"] for r in rest]),
               "not_finished_median_verdict_s": _median([r["verdict_s"] for r in rest]),
               "not_finished_ratio_of_medians": (_median([r["verdict_s"] for r in rest]) /
                                                 _median([r["bare_s"] for r in rest])) if rest else None,
               "not_finished_verdicts": {s: sum(r["verdict"] == s for r in rest) for s in ("ok", "blocked", "unresolved")}}
        out["designs"][name] = res
        if fin:
            print(f"{name:10s} {len(fin)}/{legs} legs of {length:g} m finish at the first attempt: median bare plan_leg "
                  f"{mb:.3f} s, decide_leg {mv:.3f} s; ratio of medians {res['finished_ratio_of_medians']:.3f} "
                  f"(target <= 1.2; per-leg ratio median {res['finished_per_leg_ratio_median']:.3f})")
        else:
            print(f"{name:10s} no leg finishes at the first attempt")
        if rest:
            print(f"{name:10s} {len(rest)} leg(s) do not finish at the first attempt: median bare "
                  f"{res['not_finished_median_bare_s']:.3f} s, decide_leg {res['not_finished_median_verdict_s']:.3f} s "
                  f"(ratio {res['not_finished_ratio_of_medians']:.2f}); decided {res['not_finished_verdicts']}; "
                  + ", ".join(f"leg {r['leg']}: {r['bare_s']:.2f} s -> {r['verdict_s']:.2f} s ({r['verdict']}, W = "
                              f"{r['corridor_m']:g} m, h = {r['resolution_m']:.4f} m, {r['attempts']} attempts)" for r in rest))
        else:
            print(f"{name:10s} every leg finishes at the first attempt (no cost of a leg that does not)")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--distance", type=float, default=None)
    ap.add_argument("--sensing-distance", type=float, default=200.0)
    ap.add_argument("--mission", action="store_true", help="also one replicate of the whole 12-robot mission")
    ap.add_argument("--json", default=None)
    ap.add_argument("--certified", action="store_true",
                    help="only: bare plan_leg against decide_leg on the same legs (module docstring)")
    ap.add_argument("--certified-legs", type=int, default=None, help="legs per design (default 20; 4 with --quick)")
    ap.add_argument("--certified-length", type=float, default=None, help="leg length [m] (default 400; 100 with --quick)")
    ap.add_argument("--repeats", type=int, default=3, help="timings per leg and planner (median taken)")
    ap.add_argument("--extra-team", type=int, action="append", default=[], help="also the optimum of this team size")
    ap.add_argument("--seed", type=int, default=7, help="root seed of the --certified legs")
    a = ap.parse_args(argv)
    from rovsim.io.mission import load_mission
    from rovsim.sim.map.path_planner import DEFAULT_SENSING_RADIUS, PlannerOptions

    here = Path(__file__).resolve().parents[1]
    mission = load_mission(here / "rovsim" / "_missions" / "mars_viking1.toml")
    if a.certified:
        out = certified(mission, a.certified_legs or (4 if a.quick else 20),
                        a.certified_length or (100.0 if a.quick else 400.0), max(1, a.repeats), a.seed, a.extra_team)
        if a.json:
            Path(a.json).write_text(json.dumps(out, indent=2, default=float))
        return 0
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
