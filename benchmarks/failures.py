"""Cost of failures: the default thesis-mode simulation with every failure rate non-zero against rates zero.

    python benchmarks/failures.py                 # teams 1-20, 100 replicates each (a few minutes on 2 cores)
    python benchmarks/failures.py --quick         # two teams, a few replicates (smoke test)
    python benchmarks/failures.py --json out.json
    python benchmarks/failures.py --end-to-end    # also the whole `rovsim run` of both missions (~10 min)

The designs (tradespace, ``--starts``) and plans (makespan planner) are made
once and shared.  Then the simulation step of ``rovsim run`` -- every
feasible team's replicates through :func:`rovsim.study.run.simulate_plan` -- is
timed with the canonical mission (rates zero: the executor) and with
``missions/mars_viking1_failures.toml`` (component failures per hour and per
km, immobilisation, partial failures all non-zero; re-planning on), in
alternating rounds, serial executor (one core, so other jobs on the machine
hit both alike), after an untimed warm-up of each; the best of ``--repeats``
rounds is kept.  Reported: both
wall times and their ratio (goal: failures at most 2x the rates-zero time),
and how much more the robots drive with failures (re-planned tails), which is
where the extra time goes.

With ``--end-to-end`` it also times the whole default thesis-mode run, the
command a user types, ``python -m rovsim run MISSION --map-replicates 0``
(tradespace, planning, simulation, report and figures; the map-mode
comparison is left out, being map mode), for ``missions/mars_viking1.toml``
and ``missions/mars_viking1_failures.toml``, in alternating rounds of fresh
processes (``--e2e-executor``, default serial: one core), best of
``--e2e-repeats``, and reports that ratio too.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--replicates", type=int, default=None)
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--starts", type=int, default=None)
    ap.add_argument("--json", default=None)
    ap.add_argument("--end-to-end", action="store_true", help="also time the whole `rovsim run` of both missions")
    ap.add_argument("--e2e-repeats", type=int, default=1)
    ap.add_argument("--e2e-executor", choices=("serial", "process"), default="serial")
    ap.add_argument("--e2e-out", default=None, help="keep the runs' output directories under this directory")
    a = ap.parse_args(argv)

    from rovsim.io.mission import MISSIONS_DIR, load_mission
    from rovsim.runtime.parallel import ExecutorOptions
    from rovsim.study.run import optimise, plan_team, simulate_plan, team_seed

    base = load_mission(MISSIONS_DIR / "mars_viking1.toml")
    fail = load_mission(MISSIONS_DIR / "mars_viking1_failures.toml")
    teams = (4, 12) if a.quick else tuple(base.budget.team_sizes)
    reps = a.replicates or (5 if a.quick else 100)
    repeats = a.repeats or (1 if a.quick else 2)
    starts = a.starts or (2 if a.quick else 16)
    t0 = time.perf_counter()
    ts = optimise(base, teams, starts=starts, seed=0, progress=False)
    feasible = [r for r in sorted(ts.teams) if ts.teams[r].feasible]
    plans = {r: plan_team(base, r, ts.teams[r].eslv)[0] for r in feasible}
    setup = time.perf_counter() - t0
    ex = ExecutorOptions(executor="serial", progress=False)

    def sweep(mission):
        t = time.perf_counter()
        driven = 0.0
        for r in feasible:
            _, recs = simulate_plan(mission, ts.teams[r].design, plans[r], replicates=reps, seed=team_seed(0, r),
                                    executor=ex, progress=False)
            driven += sum(x.driven_distance for x in recs)
        return time.perf_counter() - t, driven

    for mission in (base, fail):  # warm-up, untimed: imports and first-call costs would otherwise land on round 1
        r = feasible[0]
        simulate_plan(mission, ts.teams[r].design, plans[r], replicates=1, seed=team_seed(0, r), executor=ex, progress=False)
    zero, with_f = [], []
    for _ in range(repeats):
        zero.append(sweep(base))
        with_f.append(sweep(fail))
    tz, dz = min(zero)
    tf, df = min(with_f)
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    out = {"teams": feasible, "replicates": reps, "repeats": repeats, "starts": starts, "setup_s": setup,
           "rates_zero_s": tz, "failures_s": tf, "ratio": tf / tz, "goal_ratio_max": 2.0, "met": tf / tz <= 2.0,
           "driven_km_rates_zero": dz / 1000.0, "driven_km_failures": df / 1000.0, "driven_ratio": df / dz,
           "load_average_end": list(load)}
    print(f"teams {feasible[0]}..{feasible[-1]} ({len(feasible)}), {reps} replicates each, serial, best of {repeats}")
    print(f"  rates zero (executor):       {tz:8.2f} s, {dz / 1000:10.0f} km driven")
    print(f"  failures (all rates > 0):    {tf:8.2f} s, {df / 1000:10.0f} km driven")
    print(f"  ratio failures / rates zero: {tf / tz:8.2f}  (goal <= 2: {'met' if tf / tz <= 2 else 'NOT met'}); "
          f"distance ratio {df / dz:.2f}")
    print(f"  load average at the end: {load[0]:.2f}")
    if a.end_to_end:
        out["end_to_end"] = end_to_end(a.e2e_repeats, a.e2e_executor, a.quick, a.e2e_out)
        e = out["end_to_end"]
        print(f"whole `rovsim run --map-replicates 0` ({e['options']}), best of {e['repeats']}:")
        print(f"  rates zero: {e['rates_zero_s']:8.1f} s   failures: {e['failures_s']:8.1f} s   "
              f"ratio {e['ratio']:.2f} (goal <= 2: {'met' if e['ratio'] <= 2 else 'NOT met'})")
    if a.json:
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(out, fh, indent=1)
    return 0


def end_to_end(repeats: int, executor: str, quick: bool, keep: str | None = None) -> dict:
    """Wall time [s] of ``python -m rovsim run`` for both missions, fresh processes, best of ``repeats``."""
    import subprocess
    import tempfile
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    opts = ["--map-replicates", "0", "--executor", executor, "--quiet"]
    if quick:
        opts += ["--teams", "4,12", "--replicates", "5", "--starts", "2"]
    env = dict(os.environ, PYTHONPATH=str(root) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    times = {"mars_viking1": [], "mars_viking1_failures": []}
    with tempfile.TemporaryDirectory() as scratch:
        tmp = keep or scratch
        for k in range(max(1, repeats)):
            for name in times:
                cmd = [sys.executable, "-m", "rovsim", "run", str(root / "missions" / f"{name}.toml"),
                       "--out", str(Path(tmp) / f"{name}_{k}")] + opts
                t = time.perf_counter()
                res = subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True)
                times[name].append(time.perf_counter() - t)
                if res.returncode != 0:
                    raise SystemExit(f"{' '.join(cmd)} failed ({res.returncode}):\n{res.stderr[-2000:]}")
    tz, tf = min(times["mars_viking1"]), min(times["mars_viking1_failures"])
    return {"options": " ".join(opts), "repeats": max(1, repeats), "rates_zero_s": tz, "failures_s": tf,
            "ratio": tf / tz, "all_s": times}


if __name__ == "__main__":
    sys.exit(main())
