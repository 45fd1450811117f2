"""Mixed-team study: does a team with a scout beat the best homogeneous team on real paths,
by how much, and at which obstacle density does scouting start to pay?

For the Mars mission of ``missions/mars_viking1_mixed.toml`` (corer and scout types):

1. designs: the homogeneous team of ``--homogeneous`` corers (default 12, the default run's map-fidelity
   recommendation at the Viking Lander 1 density) with the main job's design (the tradespace of every team size) and the best composition with at least one scout near it
   (:func:`rovsim.study.mixed_run.narrowed_types`, :func:`rovsim.planning.mixed.design_mixed_team` at the
   run's settings), each with its plan;
2. for every density factor f (bump and ditch areal densities ``terrain.bump_L``, ``ditch_L`` times f):
   full-knowledge and sensing-radius segment samples of every design from one segment stream, composed
   by :func:`rovsim.sim.fidelity.scouting.compose_scouted` into
   * the homogeneous team with every leg at the sensing radius (no scout),
   * the mixed team with its scout driving ahead (full knowledge on scouted ground),
   * the same mixed team with its scout idle (what the scout's driving is worth);
   * the mixed team with its scout on the ``"lead"`` route (it shadows the critical corers) and with the
     scout-aware plan (:func:`rovsim.study.scouting.scout_aware_plan`: the led corer planned at its
     full-knowledge speed), scout driving and idle;
   and, in the run's regime (full knowledge everywhere), both teams composed with
   :func:`rovsim.study.map_fidelity.compose_missions`;
3. the knowledge factor κ (sensing-radius ESLV / full-knowledge ESLV of the homogeneous design's samples) at
   every density, and the search of compositions with the scouting objective
   (:func:`rovsim.study.scouting.design_scouted_team`, which credits what a scout's maps save) at that κ: does
   any composition with a scout win when scouts are scored for their maps?  Without ``--quick`` also at the
   κ values of ``--kappas``, to find the κ below which a scout starts to pay.

Failures: with ``--failures`` the mission's ``[reliability]`` is that of
``missions/mars_viking1_failures.toml`` and the run's map fidelity with failures
is added (:func:`rovsim.study.scouting.mixed_fidelity`); the scouting regime has no failure model (see
docs/mixed-teams.md).

    python validation/mixed_team_study.py            # ~15-25 min on 2 cores
    python validation/mixed_team_study.py --quick    # a minute: 3 segments per sample, two densities

Writes ``validation/out/mixed_team_study.json`` (``--out``) and prints a table.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

from dataclasses import replace

import numpy as np


def _h(x):
    return "–" if x is None or not math.isfinite(x) else f"{x / 3600:.2f}"


def _mci(c):
    """Mean (95 % CI) in hours, or why there is none."""
    if not math.isfinite(c.mean):
        return f"– (P(finished) {c.p_finished:.3f})"
    return f"{_h(c.mean)} ({_h(c.ci95_low)}–{_h(c.ci95_high)})" + ("" if c.p_finished == 1.0 else f", P {c.p_finished:.3f}")


def _pct(x):
    return "–" if x is None or not math.isfinite(x) else f"{100 * x:+.1f} %"


def main(argv=None) -> dict:
    from rovsim.io.jsonout import dumps
    from rovsim.io.loader import load_mission
    from rovsim.planning.mixed import composition_plan, design_mixed_team, team_robot_types
    from rovsim.planning.plan import make_plan
    from rovsim.runtime.parallel import ExecutorOptions
    from rovsim.runtime.seeds import planner_seed
    from rovsim.sim.fidelity.scouting import compose_scouted
    from rovsim.study.map_fidelity import compose_missions
    from rovsim.study.mixed_run import RUN_SEARCH, narrowed_types, type_designs
    from rovsim.study.optimise import optimise
    from rovsim.study.scouting import _knowledge_samples, design_scouted_team, knowledge_factor, scout_aware_plan

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--segments", type=int, default=24)
    ap.add_argument("--densities", default="0.25,0.5,1.0")
    ap.add_argument("--homogeneous", type=int, default=12)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--failures", action="store_true")
    ap.add_argument("--kappas", default="0.7,0.55,0.4", help="extra knowledge factors for the scouting search")
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "mixed_team_study.json"))
    a = ap.parse_args(argv)
    n = 3 if a.quick else a.segments
    dens = (0.25, 1.0) if a.quick else tuple(float(x) for x in a.densities.split(","))
    missions = 200 if a.quick else 1000
    ex = ExecutorOptions(executor="serial") if a.quick else ExecutorOptions()
    t0 = time.perf_counter()
    mission = load_mission("mars_viking1_mixed")
    r0 = int(a.homogeneous)
    # the homogeneous team's design is the main job's: the sweep over every team size (each warm-started from its
    # neighbours; a size optimised alone with few starts can land far below it: r = 12 with 4 starts gave 0.61 m/s)
    home = optimise(mission, mission.budget.team_sizes, starts=16, seed=a.seed, progress=False).teams[r0]
    home_plan = make_plan(mission, r0, home.eslv, "makespan", rng=planner_seed(a.seed, r0))
    search = design_mixed_team(mission.replace(team_types=narrowed_types(mission.team_types, r0, 2, True)),
                               seed=a.seed, **RUN_SEARCH)
    best = search.best
    mix_plan = composition_plan(mission, best)
    mix_designs = type_designs(best)
    out = {"homogeneous": {"team": r0, "eslv_m_s": home.eslv}, "mixed": best.to_dict(), "segments": n,
           "missions": missions, "densities": {}}
    print(f"homogeneous team {r0} (ESLV {home.eslv:.3f} m/s); mixed {dict((td.type.name, td.count) for td in best.designs)}")
    print("density | homogeneous, sensing [h] | mixed, scout driving [h] | mixed, scout idle [h] | "
          "scouting gain | mixed vs homogeneous | full knowledge: homogeneous / mixed [h]")
    for k, f in enumerate(dens):
        m = mission.replace(**{"terrain.bump_L": mission.terrain.bump_L * f, "terrain.ditch_L": mission.terrain.ditch_L * f})
        hs = _knowledge_samples(m, {"": home.design}, n, a.seed, 10 * k, ex)
        ms = _knowledge_samples(m, mix_designs, n, a.seed, 10 * k + 1, ex)
        h_sens = compose_scouted(replace(home_plan, robot_types=()), hs, missions, 1, n_paths=m.tasks.n_paths)
        kinds = {t.name: t for t in m.team_types}
        scouts = tuple(x for x in mix_designs if not kinds[x].can("core"))
        mix_types = team_robot_types(m, best.counts)
        mix_types_names = [t.name for t in mix_types]
        m_eslv = {x: v["full"].eslv() for x, v in ms.items()}
        drive = compose_scouted(mix_plan, ms, missions, 2, scout_types=scouts, n_paths=m.tasks.n_paths)
        idle = compose_scouted(mix_plan, ms, missions, 2, scout_types=(), n_paths=m.tasks.n_paths)
        h_full = compose_missions(home_plan, hs[""]["full"], missions, 3, n_boot=50)
        m_full = compose_missions(mix_plan, {x: v["full"] for x, v in ms.items()}, missions, 3, n_boot=50)
        lead = compose_scouted(mix_plan, ms, missions, 2, scout_types=scouts, n_paths=m.tasks.n_paths, route="lead")
        kap = knowledge_factor(hs[""])
        v_mix = [m_eslv[t] for t in mix_types_names]
        aware = None
        if math.isfinite(kap):
            a_plan, led = scout_aware_plan(m, mix_types, v_mix, kap, rng=0)
            a_drive = compose_scouted(a_plan, ms, missions, 2, scout_types=scouts, n_paths=m.tasks.n_paths,
                                      route="lead", lead=led)
            a_idle = compose_scouted(a_plan, ms, missions, 2, scout_types=(), n_paths=m.tasks.n_paths)
            aware = {"led": list(led), "scout_driving": a_drive.to_dict(), "scout_idle": a_idle.to_dict()}
        gain = (idle.mean - drive.mean) / idle.mean if math.isfinite(idle.mean) and math.isfinite(drive.mean) else None
        vs = (drive.mean - h_sens.mean) / h_sens.mean if math.isfinite(drive.mean) and math.isfinite(h_sens.mean) else None
        row = {"factor": f, "bump_L_per_m2": m.terrain.bump_L,
               "homogeneous_sensing": h_sens.to_dict(), "mixed_scout_driving": drive.to_dict(),
               "mixed_scout_idle": idle.to_dict(), "scouting_gain_relative": gain,
               "mixed_lead_route": lead.to_dict(), "mixed_scout_aware": aware, "knowledge_factor": kap,
               "segment_counts": {x or "homogeneous": {q: v[q].counts for q in ("full", "sensing")}
                                  for x, v in {**hs, **ms}.items()},
               "mixed_vs_homogeneous_relative": vs,
               "homogeneous_full": {"mean_s": h_full.mean, "ci95_s": [h_full.ci95_low, h_full.ci95_high]},
               "mixed_full": {"mean_s": m_full.mean, "ci95_s": [m_full.ci95_low, m_full.ci95_high]},
               "segment_eslv_m_s": {"homogeneous": {q: hs[""][q].eslv() for q in ("full", "sensing")},
                                    **{x: {q: v[q].eslv() for q in ("full", "sensing")} for x, v in ms.items()}}}
        out["densities"][str(f)] = row
        print(f"{f:g} | {_mci(h_sens)} | {_mci(drive)} | {_mci(idle)} | {_pct(gain)} | {_pct(vs)} | "
              f"{_h(h_full.mean)} / {_h(m_full.mean)}", flush=True)
        print(f"    kappa {kap:.3f}; lead route {_mci(lead)}; scout-aware plan: "
              + ("–" if aware is None else f"scout driving {_mci(a_drive)}, idle {_mci(a_idle)}")
              + "; unfinished sensing segments: " + ", ".join(f"{x or 'homogeneous'} {v['sensing'].n_not_ok}/{v['sensing'].n}"
                                                              for x, v in {**hs, **ms}.items()), flush=True)
    # the search with the scouting objective: is any composition with a scout the fastest when scouts are scored
    # for what their maps save?  At the measured kappas and the extra ones.
    kaps = [out["densities"][k]["knowledge_factor"] for k in out["densities"]]
    if not a.quick:
        kaps += [float(x) for x in a.kappas.split(",") if x.strip()]
    only_corers = mission.replace(plans=(), team_types=tuple(t if t.can("core") else replace(t, count_min=0, count_max=0)
                                                   for t in narrowed_types(mission.team_types, r0, 2, False)))
    with_scouts = mission.replace(team_types=narrowed_types(mission.team_types, r0, 2, True))
    settings = dict(RUN_SEARCH, ladder=2) if a.quick else RUN_SEARCH
    out["scouting_search"] = []
    for kap in kaps:
        if not math.isfinite(kap):
            continue
        s0 = design_scouted_team(only_corers, kap, seed=a.seed, **settings).best
        s1 = design_scouted_team(with_scouts, kap, seed=a.seed, **settings).best
        row = {"knowledge_factor": kap, "best_corers_only": None if s0 is None else s0.to_dict(),
               "best_with_scout": None if s1 is None else s1.to_dict(),
               "scout_pays": None if s0 is None or s1 is None else bool(s1.time < s0.time),
               "relative": None if s0 is None or s1 is None else (s1.time - s0.time) / s0.time}
        out["scouting_search"].append(row)
        print(f"scouting objective at kappa {kap:.3f}: corers only {s0.counts if s0 else None} {_h(s0.time if s0 else None)} h; "
              f"with a scout {s1.counts if s1 else None} {_h(s1.time if s1 else None)} h"
              + ("" if row["relative"] is None else f" ({100 * row['relative']:+.1f} %)"), flush=True)
    if a.failures:
        from rovsim.study.scouting import mixed_fidelity

        fail = load_mission("mars_viking1_failures")
        mf = mission.replace(reliability=fail.reliability)
        r = mixed_fidelity(mf, mix_plan, mix_designs, segments=n, seed=a.seed, executor=ex,
                           replicates=20 if a.quick else 200)
        out["failures"] = {"mixed_mean_s": r.mean, "mixed_ci95_s": list(r.ci95), "mixed_p_complete": r.p_complete,
                           "mixed_p_complete_ci95": list(r.p_complete_ci95), "missions": 20 if a.quick else 200}
        print(f"failures (VL1, full knowledge): mixed team {_h(r.mean)} h ({_h(r.ci95[0])}–{_h(r.ci95[1])}), "
              f"P(complete) {r.p_complete:.3f} ({r.p_complete_ci95[0]:.3f}–{r.p_complete_ci95[1]:.3f})")
    out["wall_s"] = time.perf_counter() - t0
    p = Path(a.out)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(dumps(out, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {p} ({out['wall_s']:.0f} s)")
    return out


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
