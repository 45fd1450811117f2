"""Tradespace benchmark: the full r = 1..20 Mars tradespace, and evaluations per second.

    python benchmarks/tradespace.py                  # r = 1..20, 16 starts, strategies (a) and (b)
    python benchmarks/tradespace.py --json out.json  # also write the numbers as JSON
    python benchmarks/tradespace.py --quick          # r = 11..12, 8 starts (a smoke run)

Goals: the full tradespace in at most 60 s on a 2-core machine with
at least 16 starts per team size; at least 20,000 evaluations of objective +
constraints per second.  Every number is measured in this run:

* ``scalar``: :func:`rovsim.evaluate` called once per design (objective and
  all 24 margins of one design, with its masses and ESLV terms); the
  baseline of every ratio below;
* ``batched, 11 rows``: :func:`rovsim.model.evaluation.evaluate_batch` on the
  optimizer's finite-difference stencil (a centre and its ten
  perturbations);
* ``batched, 2000 rows``: the same on one large batch (the ceiling of the
  vectorised model);
* ``tradespace``: :func:`rovsim.optimize.tradespace.run_tradespace` on the Mars
  mission, wall time and designs evaluated per second of wall time (the
  lock-step engine batches the requests of all starts of a group, see
  docs/optimizer.md).

Timings are the best of ``--repeats`` for the micro-benchmarks (the least
noisy estimate on a shared machine) and a single run for the tradespace.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time


def _best(fn, repeats):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None) -> int:
    import numpy as np

    from rovsim.optimize import design as ds
    from rovsim.model import evaluation as ev
    from rovsim.io.mission import MISSIONS_DIR, load_mission
    from rovsim.model.robot import RobotDesign
    from rovsim.optimize.tradespace import run_tradespace

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--mission", default=str(MISSIONS_DIR / "mars_viking1.toml"))
    p.add_argument("--teams", default="1-20")
    p.add_argument("--starts", type=int, default=16)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--no-strategy-b", action="store_true", help="time strategy (a) only")
    p.add_argument("--quick", action="store_true", help="teams 11-12, 8 starts, 1 repeat")
    p.add_argument("--json", default=None, metavar="FILE")
    a = p.parse_args(argv)
    if a.quick:
        a.teams, a.starts, a.repeats = "11-12", 8, 1

    mission = load_mission(a.mission)
    team = 12
    # Designs spread over the optimizer's box (the same Sobol points it starts from).
    X = ds.DEFAULT_SPACE.to_design_array(ds.sobol_starts(2048, seed=a.seed))
    designs = [RobotDesign.from_array(x) for x in X[:200]]

    t_scalar = _best(lambda: [ev.evaluate(d, mission, team=team) for d in designs], a.repeats)
    scalar_rate = len(designs) / t_scalar
    stencils = [X[i:i + 11] for i in range(0, 11 * 40, 11)]
    t_b11 = _best(lambda: [ev.evaluate_batch(s, mission, team=team) for s in stencils], a.repeats)
    b11_rate = 11 * len(stencils) / t_b11
    big = X[:2000]
    t_big = _best(lambda: ev.evaluate_batch(big, mission, team=team), a.repeats)
    big_rate = len(big) / t_big

    t0 = time.perf_counter()
    cpu0 = time.process_time()
    ts = run_tradespace(mission, a.teams, starts=a.starts, seed=a.seed, progress=False, strategy_b=not a.no_strategy_b)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    n_eval = ts.n_evaluations
    ts_rate = n_eval / wall

    res = {
        "machine": {"python": sys.version.split()[0], "platform": platform.platform(), "cpus": os.cpu_count()},
        "mission": mission.name,
        "teams": a.teams,
        "starts": a.starts,
        "seed": a.seed,
        "strategy_b": not a.no_strategy_b,
        "scalar_evaluations_per_s": scalar_rate,
        "batched11_evaluations_per_s": b11_rate,
        "batched2000_evaluations_per_s": big_rate,
        "batched11_over_scalar": b11_rate / scalar_rate,
        "batched2000_over_scalar": big_rate / scalar_rate,
        "tradespace_wall_s": wall,
        "tradespace_cpu_s": cpu,
        "tradespace_evaluations": n_eval,
        "tradespace_evaluations_per_s": ts_rate,
        "tradespace_over_scalar": ts_rate / scalar_rate,
        "tradespace_wall_if_scalar_s": n_eval / scalar_rate,
        "best_team": ts.best_team,
        "best_ceslv_m_s": None if ts.best is None else ts.best.ceslv,
        "strategies_agree": ts.strategies_agree(),
        "goals": {"tradespace_wall_s_max": 60.0, "evaluations_per_s_min": 20000.0},
    }
    print(f"mission {mission.name}, teams {a.teams}, {a.starts} starts, strategy (b) {'on' if res['strategy_b'] else 'off'}; "
          f"{res['machine']['cpus']} CPUs, Python {res['machine']['python']}")
    print(f"  scalar   rovsim.evaluate          {scalar_rate:10.0f} evaluations/s   (baseline, 1.00x)")
    print(f"  batched  evaluate_batch, 11 rows  {b11_rate:10.0f} evaluations/s   ({b11_rate / scalar_rate:.2f}x)")
    print(f"  batched  evaluate_batch, 2000     {big_rate:10.0f} evaluations/s   ({big_rate / scalar_rate:.2f}x)")
    print(f"  tradespace: {wall:.1f} s wall ({cpu:.1f} s CPU), {n_eval} designs evaluated, {ts_rate:.0f}/s "
          f"({ts_rate / scalar_rate:.2f}x scalar; the scalar path would need {n_eval / scalar_rate:.0f} s)")
    print(f"  best team {ts.best_team}, CESLV {res['best_ceslv_m_s']:.4f} m/s; strategies agree: {ts.strategies_agree()}")
    print(f"  goals: wall <= 60 s: {'met' if wall <= 60 else 'NOT met'}; >= 20000 evaluations/s: "
          f"scalar {'met' if scalar_rate >= 2e4 else 'NOT met'}, batched {'met' if big_rate >= 2e4 else 'NOT met'}, "
          f"in the tradespace {'met' if ts_rate >= 2e4 else 'NOT met'}")
    if a.json:
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(res, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
