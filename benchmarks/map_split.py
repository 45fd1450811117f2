"""Map-mode replicates on a process pool: one task per replicate against one task per robot (``Split``).

Usage::

    python benchmarks/map_split.py [--replicates N] [--window LENGTH_M] [--workers K] [--repeats R] [--json FILE]

Runs ``N`` (default 5) map-mode replicates of the 12-robot plan of the Mars
mission (the CESLV-optimal 12-robot design, Viking Lander 1 ground), every
robot's route cut after ``--window`` metres (default 300 m, so a run takes
seconds, not the 10+ minutes of whole routes), on a pool of ``K`` workers
(default 2), twice per round: once with whole replicates as tasks, once split
into one task per robot (:func:`rovsim.sim.mission.executor.mission_split`).  The two
take turns round by round, so a change of machine load hits both alike;
reported: the best wall time of each over ``R`` rounds (default 3) and the
ratio whole / split, and a check that both give the same records bit for bit.

With N = 5 whole replicates on 2 workers the pool runs 3 rounds of
replicates; split, the same work fills the two workers to the end (ideal
ratio 3 / 2.5 = 1.2 when every robot costs the same).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicates", type=int, default=5)
    ap.add_argument("--window", type=float, default=300.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    from map_planner import CESLV12

    from rovsim.io.mission import load_mission
    from rovsim.model.robot import RobotDesign
    from rovsim.planning.plan import make_plan
    from rovsim.runtime.parallel import run_replicates
    from rovsim.sim.mission.executor import MissionParams, mission_replicate, mission_split

    mission = load_mission(Path(__file__).resolve().parents[1] / "rovsim" / "_missions" / "mars_viking1.toml")
    plan = make_plan(mission, 12, 0.93, "natural")
    params = MissionParams(plan, RobotDesign(**CESLV12), mission, mode="map", window=a.window)
    load0 = os.getloadavg()[0]
    best = {"whole": float("inf"), "split": float("inf")}
    records = {}
    for rnd in range(a.repeats):
        for how in ("whole", "split"):
            t0 = time.perf_counter()
            records[how] = run_replicates(mission_replicate, params, 7, a.replicates, executor="process", workers=a.workers,
                                          chunk_size=1, split=mission_split() if how == "split" else None, progress=False)
            wall = time.perf_counter() - t0
            best[how] = min(best[how], wall)
            print(f"round {rnd + 1}: {how:5s} {wall:.2f} s", flush=True)
    same = records["whole"] == records["split"]
    ratio = best["whole"] / best["split"]
    out = {"replicates": a.replicates, "window_m": a.window, "workers": a.workers, "robots": len(plan.robots),
           "best_whole_s": best["whole"], "best_split_s": best["split"], "ratio_whole_over_split": ratio,
           "identical_records": same, "load_start": load0, "load_end": os.getloadavg()[0]}
    print(f"{a.replicates} replicates x {len(plan.robots)} robots, routes cut at {a.window:g} m, {a.workers} workers: "
          f"whole replicates {best['whole']:.2f} s, one task per robot {best['split']:.2f} s; "
          f"ratio whole / split = {ratio:.2f}; records identical: {same} (load {load0:.1f} -> {out['load_end']:.1f})")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
