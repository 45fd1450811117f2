"""Reference legs of the map-mode planner: every field of a fixed set of legs, for bit-for-bit comparisons.

Usage::

    python benchmarks/reference_legs.py --out FILE [--team12 DESIGN_TOML]
    python benchmarks/reference_legs.py --check FILE [--team12 DESIGN_TOML]

Plans 16 fixed legs (``rovsim.sim.map.agent.traverse_leg``) at the Viking
Lander 1 density (``missions/mars_viking1.toml``), on
``TerrainMap.for_design(mission, seed, design)`` maps, for two designs: the
named design ``thesis-table-4.3`` and the 12-robot optimum (the design file
``--team12``, read with ``RobotDesign.from_file`` as ``rovsim evaluate
--design FILE`` reads it; default ``/tmp/baseline_mars/designs/team_12.toml``),
with full knowledge and with the 3 m sensing radius, several map seeds,
headings and lengths of 100-400 m.  Three of the legs come out blocked
("corridor" twice, "trapped" once), and the set goes through the planner's
rarer branches: band widenings, back-ups after a cut test (full knowledge)
and after a dead end (sensing), site radii grown (the list is printed with
each leg's status and that work).

Every field of each result is written: status, time, distance, straight
distance, nominal velocity, counts and delays per class, the whole ``info``
dict (planner work, nodes settled, audit, blocking reason and point) and
every point of the driven track.  Floats are written by ``json`` with
``repr`` (the shortest string that reads back to the same double), so a
saved file holds them at full precision; ``inf`` is written as
``Infinity``.

``--check FILE`` plans the same legs and compares every field with the saved
file using ``==`` (no tolerance); it lists the legs and fields that differ
and exits with status 1 if any does.  Use it before and after a change of
the planner that must not change any plan: save the reference from the
unchanged code first, then check after each step.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_TEAM12 = Path("/tmp/baseline_mars/designs/team_12.toml")

#: (design key, knowledge, map seed, heading [rad], length [m]).
LEGS = (
    ("table_4_3", "full", 2, 0.3, 300.0),
    ("table_4_3", "full", 5, 1.9, 200.0),
    ("table_4_3", "full", 11, -2.2, 400.0),
    ("table_4_3", "sensing", 3, 0.3, 200.0),
    ("table_4_3", "sensing", 7, 2.6, 150.0),
    ("table_4_3", "sensing", 13, -0.8, 100.0),
    ("team_12", "full", 2, 0.3, 400.0),
    ("team_12", "full", 4, -1.2, 250.0),
    ("team_12", "full", 9, 2.9, 300.0),
    ("team_12", "sensing", 3, 0.3, 200.0),
    ("team_12", "sensing", 6, 1.1, 150.0),
    ("team_12", "sensing", 12, -2.7, 250.0),
    # full knowledge through the planner's rarer branches: backing up after a cut test (ok, and blocked)
    # and a site radius grown
    ("table_4_3", "full", 25, 1.8, 200.0),
    ("table_4_3", "full", 27, -3.08, 220.0),
    ("table_4_3", "full", 33, 1.12, 180.0),
    ("team_12", "full", 37, -2.36, 220.0),
)


def _designs(team12: Path):
    from rovsim import named_design
    from rovsim.model.robot import RobotDesign

    return {"table_4_3": named_design("thesis-table-4.3"), "team_12": RobotDesign.from_file(team12)}


def _plain(v):
    """JSON-ready copy of ``v``: tuples to lists, numpy scalars and arrays to Python numbers and lists."""
    import numpy as np

    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return _plain(v.tolist())
    if isinstance(v, np.generic):
        return v.item()
    return v


def run_legs(team12: Path) -> dict:
    """Plan every leg of :data:`LEGS`; returns {leg name: every field of its result}."""
    from rovsim import load_mission
    from rovsim.sim.map import path_planner as pl
    from rovsim.sim.map.agent import traverse_leg
    from rovsim.sim.map.terrain_map import TerrainMap

    mission = load_mission(ROOT / "missions" / "mars_viking1.toml")
    designs = _designs(team12)
    opts = {"full": pl.PlannerOptions(), "sensing": pl.PlannerOptions(sensing_radius=pl.DEFAULT_SENSING_RADIUS)}
    out = {}
    for key, mode, seed, heading, D in LEGS:
        design = designs[key]
        tmap = TerrainMap.for_design(mission, seed, design)
        B = (D * math.cos(heading), D * math.sin(heading))
        t0 = time.perf_counter()
        r = traverse_leg(design, mission, (0.0, 0.0), B, tmap, record_track=True, planner=opts[mode])
        wall = time.perf_counter() - t0
        name = f"{key}/{mode}/seed{seed}/heading{heading:g}/{D:g}m"
        out[name] = _plain({"status": r.status, "time": r.time, "distance": r.distance,
                            "straight_distance": r.straight_distance, "nominal_velocity": r.nominal_velocity,
                            "mode": r.mode, "counts": r.counts, "delays": r.delays, "info": r.info, "track": r.track})
        i = r.info
        print(f"{name:45s} {r.status:8s} {i['blocked_reason'] or '':9s} {wall:6.2f} s  windows {i['windows']}, widenings "
              f"{i['widenings']}, backups {i['backups']}, cut tests {i['cut_tests']}, site growths {i['site_growths']}",
              flush=True)
    return out


def _diff(a, b, where=""):
    """Paths of the fields where ``a`` and ``b`` differ (compared with ==)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = [f"{where}/{k}: only in one" for k in sorted(set(a) ^ set(b))]
        for k in sorted(set(a) & set(b)):
            out += _diff(a[k], b[k], f"{where}/{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: length {len(a)} vs {len(b)}"]
        out = []
        for k, (x, y) in enumerate(zip(a, b)):
            out += _diff(x, y, f"{where}[{k}]")
        return out
    return [] if a == b else [f"{where}: {a!r} vs {b!r}"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--out", type=Path, help="write the legs' results to this JSON file")
    g.add_argument("--check", type=Path, help="compare the legs' results with this saved JSON file (==)")
    ap.add_argument("--team12", type=Path, default=DEFAULT_TEAM12, help="design file of the 12-robot optimum")
    a = ap.parse_args(argv)
    got = run_legs(a.team12)
    if a.out:
        a.out.write_text(json.dumps(got, indent=1))
        print(f"wrote {len(got)} legs to {a.out}")
        return 0
    # compare the JSON forms (what the saved file can hold), field by field
    want = json.loads(a.check.read_text())
    diffs = _diff(json.loads(json.dumps(got)), want)
    if diffs:
        print(f"{len(diffs)} fields differ:")
        for line in diffs[:50]:
            print("  " + line)
        return 1
    print(f"identical: all {len(got)} legs, every field (==)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
