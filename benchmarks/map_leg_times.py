"""Wall time of every map-mode leg of the main job's missions, and the slowest against the median.

Usage::

    python benchmarks/map_leg_times.py RESULTS_DIR [--teams 12,16] [--replicates N] [--json FILE]

``RESULTS_DIR`` is the output of ``rovsim run`` (its ``designs/team_XX.toml``
and ``run.json`` give the designs, the seed and the planner).  For each team
the script rebuilds the team's plan exactly as the main job does and drives
replicates 0 .. N-1 (default 1) of its map-mode comparison (the same streams
as ``sim_map/team_XX``), one robot after another in this process, timing
every leg (:func:`rovsim.sim.map.agent.traverse_leg`).  It prints, per team,
the number of legs, the median and the largest leg time, their ratio, and for
every leg slower than 10x the median its verdict and planner work (windows,
back-ups, band widenings, cut tests, settled nodes, attempts), so that the
cause of a slow leg can be read off.  Every leg is audited as it is driven
(a violation raises).

Wall times depend on the machine and its load; the ratios are the result.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path)
    ap.add_argument("--teams", default="12,16")
    ap.add_argument("--replicates", type=int, default=1)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)

    from rovsim.io.mission import load_mission
    from rovsim.report.designs import resolve_design
    from rovsim.runtime import seeds
    from rovsim.sim.mission import executor as ex
    from rovsim.study.simulate import plan_team

    doc = json.loads((a.results / "run.json").read_text())
    opts = doc["run"]["options"]
    mission = load_mission(doc["mission"]["path"]) if "path" in doc.get("mission", {}) else load_mission(
        Path(__file__).resolve().parents[1] / "missions" / "mars_viking1.toml")
    seed = int(opts.get("seed", 0))
    timed = []
    real = ex.traverse_leg

    def timing(*args, **kw):
        t0 = time.perf_counter()
        r = real(*args, **kw)
        timed.append((time.perf_counter() - t0, r))
        return r

    ex.traverse_leg = timing
    out = {}
    for team in (int(t) for t in a.teams.split(",")):
        team_doc = next(t for t in doc["teams"] if t["team"] == team)
        design = resolve_design(f"{a.results}:{team}").design
        plan = plan_team(mission, team, team_doc["eslv_m_s"], opts.get("planner", "makespan"), seed)[0]
        params = ex.MissionParams(plan, design, mission, mode="map")
        timed.clear()
        for i in range(a.replicates):
            ex.run_mission(params, seeds.replicate_seed(seeds.map_team_seed(seed, team), i))
        times = [t for t, _ in timed]
        med = statistics.median(times)
        slow = [(t, r) for t, r in timed if t > 10 * med]
        out[team] = {"legs": len(times), "median_s": med, "max_s": max(times), "max_over_median": max(times) / med,
                     "total_s": sum(times),
                     "verdicts": {v: sum(r.status == v for _, r in timed) for v in ("ok", "blocked", "unresolved")},
                     "slow_legs": [{"seconds": t, "verdict": r.info["verdict_words"],
                                    **{k: r.info[k] for k in ("windows", "backups", "widenings", "cut_tests", "nodes")},
                                    "attempts": r.info["attempts"]} for t, r in slow]}
        o = out[team]
        print(f"team {team}: {o['legs']} legs, median {med:.2f} s, max {o['max_s']:.2f} s ({o['max_over_median']:.1f}x), "
              f"total {o['total_s']:.0f} s; verdicts {o['verdicts']}")
        for s in o["slow_legs"]:
            print(f"   slow leg {s['seconds']:.1f} s: {s['verdict']}; windows {s['windows']}, back-ups {s['backups']}, "
                  f"widenings {s['widenings']}, cut tests {s['cut_tests']}, nodes {s['nodes']}, attempts {len(s['attempts'])}")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
