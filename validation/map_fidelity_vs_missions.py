"""The leg-level map-fidelity model against whole map-mode missions, for teams 10, 12 and 14.

Usage::

    python validation/map_fidelity_vs_missions.py OUTDIR [--quick] [--teams 10,12,14] [--replicates N]
                                                  [--segments K] [--missions M] [--seed S]
                                                  [--executor serial|process] [--workers W]

For each team r, the optimal design of ``run_tradespace(mission, mission.budget.team_sizes, starts=16, seed=0)``
(the main job's designs)
(``missions/mars_viking1.toml``) and its makespan plan
(:func:`rovsim.study.simulate.plan_team` with the design's analytic ESLV, as the main job plans it) are

* driven as N whole map-mode missions (:func:`rovsim.study.simulate.simulate_plan`, ``mode="map"``; replicate
  i has the stream ``SeedSequence(S, spawn_key=(MAP_STREAM, r, i))``, the main job's map-mode comparison
  stream), every robot on one sampled terrain map per replicate;
* modelled leg by leg (:mod:`rovsim.study.map_fidelity`): K independent 400 m segments of the design
  (:func:`~rovsim.study.map_fidelity.sample_segments`, root ``segment_seed(S, r)``) composed into M missions
  of the plan (:func:`~rovsim.study.map_fidelity.compose_missions`, root ``compose_seed(S, r)``).

Compared: the mean completion time with its 95 % CI (whole missions: Student t over the finished
replicates; model: percentile interval of an outer bootstrap over the K segments), the difference and its
z (each CI's half-width / 1.96 taken as its SE), whether the CIs overlap, P(finished) of both (the model's
P(complete) with its Wilson-based interval), and the wall time of each.

Writes OUTDIR/map_fidelity_vs_missions.json, .csv (one row per team) and .png (the two means with their
CIs per team).  ``--quick``: team 12 on a small variant of the mission (2 paths of 3 sites), 2 whole
missions, 8 segments, 400 composed missions (a smoke test, not a finding).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path

TEAMS = (10, 12, 14)
QUICK_TEAMS = (12,)
QUICK_OVERRIDES = [("tasks.n_paths", 2), ("tasks.sites_per_path", 3)]
CSV_FIELDS = ("team", "eslv_m_s", "plan_max_distance_m", "n_draws", "mission_replicates", "mission_finished",
              "mission_mean_h", "mission_ci95_low_h", "mission_ci95_high_h", "model_segments", "model_segments_ok",
              "model_eslv_m_s", "model_missions", "model_mean_h", "model_ci95_low_h", "model_ci95_high_h",
              "model_p_complete", "model_p_complete_low", "model_p_complete_high", "difference_h", "relative", "z",
              "cis_overlap", "mission_wall_s", "segments_wall_s", "compose_wall_s")


def _h(x):
    return None if x is None or not math.isfinite(x) else x / 3600.0


def _finite(x):
    return None if x is None or not (isinstance(x, (int, float)) and math.isfinite(x)) else x


def compare(mission_stats, model) -> dict:
    """Difference, relative difference, z and CI overlap of the model's mean against the whole missions' mean [s]."""
    a, b = model.mean, mission_stats.mean
    out = {"difference_s": None, "relative": None, "z": None, "cis_overlap": None}
    if not (math.isfinite(a) and math.isfinite(b)):
        return out
    out["difference_s"] = a - b
    out["relative"] = (a - b) / b
    se_a = (model.ci95_high - model.ci95_low) / (2 * 1.959963984540054) if math.isfinite(model.ci95_low) else math.nan
    se_b = (mission_stats.ci95_high - mission_stats.ci95_low) / (2 * 1.959963984540054)
    se = math.sqrt((se_a if math.isfinite(se_a) else 0.0) ** 2 + (se_b if math.isfinite(se_b) else 0.0) ** 2)
    out["z"] = (a - b) / se if se > 0 else None
    if math.isfinite(model.ci95_low) and math.isfinite(mission_stats.ci95_low):
        out["cis_overlap"] = bool(model.ci95_low <= mission_stats.ci95_high and mission_stats.ci95_low <= model.ci95_high)
    return out


def run_team(mission, design, team, *, replicates, segments, missions, seed, executor) -> dict:
    """Whole missions and the leg-level model of one team; a JSON-ready dict."""
    from rovsim.analysis.completion import CompletionStats
    from rovsim.runtime.seeds import map_team_seed
    from rovsim.sim.traverse import analytic_reference
    from rovsim.study.map_fidelity import compose_missions, compose_seed, sample_segments, segment_seed
    from rovsim.study.simulate import plan_team, simulate_plan

    eslv = float(analytic_reference(design, mission).eslv)
    plan, _ = plan_team(mission, team, eslv, "makespan", seed)
    t0 = time.perf_counter()
    _, records = simulate_plan(mission, design, plan, replicates=replicates, seed=map_team_seed(seed, team), mode="map",
                               executor=executor, progress=False)
    t_mission = time.perf_counter() - t0
    ms = CompletionStats.from_records(records)
    t0 = time.perf_counter()
    seg = sample_segments(design, mission, segments, segment_seed(seed, team), executor=executor)
    t_seg = time.perf_counter() - t0
    t0 = time.perf_counter()
    model = compose_missions(plan, seg, missions, compose_seed(seed, team))
    t_comp = time.perf_counter() - t0
    cmp = compare(ms, model)
    return {
        "team": team, "eslv_m_s": eslv, "plan": {"variant": plan.variant, "max_distance_m": float(plan.distances.max()),
                                                   "total_distance_m": plan.total_distance,
                                                   "prediction_plan_s": plan.makespan(eslv)},
        "missions": {"replicates": replicates, "completion_time_s": ms.to_dict(), "reasons": ms.reasons_text(),
                     "wall_s": t_mission},
        "segments": dict(seg.to_dict(), wall_s=t_seg),
        "model": dict(model.to_dict(), wall_s=t_comp),
        "comparison": cmp,
    }


def csv_row(res) -> dict:
    ms, mo, cmp = res["missions"]["completion_time_s"], res["model"], res["comparison"]
    pc = mo["p_complete"]
    return {"team": res["team"], "eslv_m_s": res["eslv_m_s"], "plan_max_distance_m": res["plan"]["max_distance_m"],
            "n_draws": mo["n_draws"], "mission_replicates": ms["n"], "mission_finished": ms["n_finished"],
            "mission_mean_h": _h(ms["mean"]), "mission_ci95_low_h": _h(ms["ci95_low"]), "mission_ci95_high_h": _h(ms["ci95_high"]),
            "model_segments": res["segments"]["n"], "model_segments_ok": res["segments"]["counts"]["ok"],
            "model_eslv_m_s": _finite(res["segments"]["eslv_m_s"]), "model_missions": mo["n_missions"],
            "model_mean_h": _h(mo["mean_s"]), "model_ci95_low_h": _h(mo["ci95_s"][0]), "model_ci95_high_h": _h(mo["ci95_s"][1]),
            "model_p_complete": pc["p_complete"], "model_p_complete_low": pc["p_complete_ci95"][0],
            "model_p_complete_high": pc["p_complete_ci95"][1], "difference_h": _h(cmp["difference_s"]),
            "relative": cmp["relative"], "z": cmp["z"], "cis_overlap": cmp["cis_overlap"],
            "mission_wall_s": res["missions"]["wall_s"], "segments_wall_s": res["segments"]["wall_s"],
            "compose_wall_s": res["model"]["wall_s"]}


def figure(results, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for i, res in enumerate(results):
        ms, mo = res["missions"]["completion_time_s"], res["model"]
        for dx, (m, lo, hi, label, col) in zip((-0.12, 0.12), (
                (ms["mean"], ms["ci95_low"], ms["ci95_high"], "whole missions", "C0"),
                (mo["mean_s"], mo["ci95_s"][0], mo["ci95_s"][1], "leg-level model", "C1"))):
            if m is None or not math.isfinite(m):
                ax.plot(i + dx, 0, "x", color=col)
                continue
            lo = m if lo is None or not math.isfinite(lo) else lo
            hi = m if hi is None or not math.isfinite(hi) else hi
            ax.errorbar(i + dx, m / 3600, yerr=[[(m - lo) / 3600], [(hi - m) / 3600]], fmt="o", color=col, capsize=4,
                        label=label if i == 0 else None)
    ax.set_xticks(range(len(results)), [f"r = {res['team']}" for res in results])
    ax.set_ylabel("completion time [h] (mean, 95 % CI)")
    ax.set_title("map mode: leg-level model vs whole missions")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--teams", default=None)
    ap.add_argument("--replicates", type=int, default=None)
    ap.add_argument("--segments", type=int, default=None)
    ap.add_argument("--missions", type=int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--executor", choices=("serial", "process"), default="serial")
    ap.add_argument("--workers", type=int, default=None)
    a = ap.parse_args(argv)

    from rovsim.io.mission import MISSIONS_DIR, load_mission
    from rovsim.runtime.parallel import ExecutorOptions
    from rovsim.tradespace import run_tradespace

    teams = tuple(int(t) for t in a.teams.split(",")) if a.teams else (QUICK_TEAMS if a.quick else TEAMS)
    N = a.replicates if a.replicates is not None else (2 if a.quick else 5)
    K = a.segments if a.segments is not None else (8 if a.quick else 24)
    M = a.missions if a.missions is not None else (400 if a.quick else 2000)
    path = MISSIONS_DIR / "mars_viking1.toml"
    mission = load_mission(path, overrides=QUICK_OVERRIDES if a.quick else [])
    base = load_mission(path)
    ex = ExecutorOptions(executor=a.executor, workers=a.workers if a.executor == "process" else None, progress=False)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    # the designs do not depend on the tasks: optimise on the full mission, over every team size of the mission as
    # the main job does (the sweep warm-starts each size from its neighbours: r = 10 optimised alone lands on a
    # design with CESLV 6.70 m/s instead of 10.55 m/s)
    ts = run_tradespace(base, list(base.budget.team_sizes), starts=16, seed=0, progress=False, strategy_b=False)
    t_ts = time.perf_counter() - t0
    results = []
    for r in teams:
        if not ts.teams[r].feasible:
            print(f"team {r}: infeasible, skipped", file=sys.stderr)
            continue
        res = run_team(mission, ts.teams[r].design, r, replicates=N, segments=K, missions=M, seed=a.seed, executor=ex)
        results.append(res)
        c = res["comparison"]
        ms = res["missions"]["completion_time_s"]
        print(f"team {r}: whole missions {_fmt(ms['mean'], ms['ci95_low'], ms['ci95_high'])} ({ms['n_finished']}/{ms['n']} "
              f"finished, {res['missions']['wall_s']:.1f} s); model {_fmt(res['model']['mean_s'], *res['model']['ci95_s'])} "
              f"({res['segments']['counts']['ok']}/{K} segments ok, {res['segments']['wall_s']:.1f} s + "
              f"{res['model']['wall_s']:.1f} s); relative {_pct(c['relative'])}, z {_num(c['z'])}, CIs overlap {c['cis_overlap']}")
    doc = {"schema": "rovsim.map_fidelity_vs_missions/1", "quick": a.quick, "teams": list(teams), "replicates": N,
           "segments": K, "missions": M, "seed": a.seed, "executor": ex.to_dict(),
           "mission_overrides": [list(o) for o in (QUICK_OVERRIDES if a.quick else [])], "tradespace_wall_s": t_ts,
           "wall_s": time.perf_counter() - t0, "results": results}
    (out / "map_fidelity_vs_missions.json").write_text(json.dumps(_clean(doc), indent=1, allow_nan=False))
    with open(out / "map_fidelity_vs_missions.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_FIELDS)
        w.writeheader()
        for res in results:
            w.writerow(csv_row(res))
    figure(results, out / "map_fidelity_vs_missions.png")
    return 0


def _clean(o):
    """``o`` with every non-finite float as None (strict JSON)."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def _fmt(m, lo, hi):
    if m is None or not math.isfinite(m):
        return "undefined"
    f = lambda x: "nan" if x is None or not math.isfinite(x) else f"{x / 3600:.3f}"  # noqa: E731
    return f"{m / 3600:.3f} h ({f(lo)}-{f(hi)})"


def _pct(x):
    return "n/a" if x is None else f"{100 * x:+.2f} %"


def _num(x):
    return "n/a" if x is None else f"{x:.2f}"


if __name__ == "__main__":
    sys.exit(main())
