"""What redundancy is worth: the best team size and design of the Mars mission when robots fail (thesis §1.2, §5.2).

The thesis's robots never fail (§1.3); §5.2 conjectures that with dozens of
robots some will, and that designing for it could change the best team size
and the best design.  This script measures it with the mission simulator:

1. the tradespace's best design per team size (``rovsim.study.run.optimise`` on
   ``missions/mars_viking1.toml``) and its makespan plan;
2. a sweep of the failure rates: every rate of
   ``missions/mars_viking1_failures.toml`` (component failures per hour and per
   km, immobilisation p_max, partial failures) times a factor (default 0, 0.5,
   1, 2, 4), each team's plan simulated in thesis mode with re-planning (the
   no-replanning baseline comes in the same records); factor 0 is the
   failure-free executor;
3. per factor, the best team under each objective (lowest mean completion
   time -- among completed missions when robots fail --, highest
   P(complete), highest P(complete by the deadline), most samples expected by
   the deadline) and how the ranking of the team sizes moves away from the
   failure-free ranking (Kendall's tau);
4. design under failures: at the failure-free best team and at the best team
   by samples by the deadline (factor 1), the CESLV optimum against "margin"
   designs -- optimised for ground whose bumps and ditches are (1 + m) times
   larger (s / (1 + m)), so their crossing limits y* are larger and the
   crossings use less of them -- evaluated and simulated on the real ground.

Streams: team r uses ``SeedSequence(seed, spawn_key=(r,))`` for every factor
and design (common random numbers: the terrain of a replicate is the same in
every case, and the failure draws are scaled versions of the same uniforms).

Usage::

    python validation/failures_study.py OUTDIR           # full study (tens of minutes on 2 cores)
    python validation/failures_study.py OUTDIR --quick   # smoke test: 2 teams, 3 factors, few replicates

Writes ``failures_study.csv`` (one row per factor and team, and per margin
design), ``failures_study.json``, ``best_team_vs_failure_rate.png``,
``completion_cdf.png`` (factor 1), ``summary.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

FULL = dict(teams=tuple(range(1, 21)), factors=(0.0, 0.5, 1.0, 2.0, 4.0), replicates=100, starts=16, margins=(0.25, 0.5, 1.0))
QUICK = dict(teams=(4, 12), factors=(0.0, 1.0, 4.0), replicates=4, starts=1, margins=(0.5,))
HOUR = 3600.0
RATE_FIELDS = ("failure_rate_time", "failure_rate_distance", "immobilisation_p_max", "partial_failure_rate")


def parse_args(argv=None):
    from rovsim.cli._common import floats_type, int_at_least, team_sizes_type

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("outdir")
    p.add_argument("--quick", action="store_true", help="smoke test: teams 4,12, factors 0,1,4, 4 replicates, 1 start")
    p.add_argument("--teams", type=team_sizes_type, default=None)
    p.add_argument("--factors", type=floats_type('0,0.5,1,2', 'every value'), default=None, help="multipliers of the failures mission's rates")
    p.add_argument("--margins", type=floats_type('0,0.5,1,2', 'every value'), default=None, help="obstacle-size margins m of the margin designs")
    p.add_argument("--replicates", type=int_at_least(1), default=None)
    p.add_argument("--starts", type=int_at_least(1), default=None)
    p.add_argument("--sites-per-path", type=int_at_least(1), default=None,
                   help="shrink the mission's paths to this many sites (smoke tests; default: the mission's 30)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--executor", choices=("serial", "process"), default="process")
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args(argv)
    cfg = dict(QUICK if a.quick else FULL)
    cfg["sites_per_path"] = a.sites_per_path
    for key, val in (("teams", a.teams), ("factors", a.factors), ("margins", a.margins), ("replicates", a.replicates),
                     ("starts", a.starts)):
        if val is not None:
            cfg[key] = tuple(val) if isinstance(val, (list, tuple)) else val
    return a, cfg


def scaled(mission, factor: float):
    """``mission`` with every failure rate times ``factor`` (p_max capped at 1)."""
    rel = mission.reliability
    ch = {f"reliability.{f}": getattr(rel, f) * factor for f in RATE_FIELDS}
    ch["reliability.immobilisation_p_max"] = min(1.0, ch["reliability.immobilisation_p_max"])
    return mission.replace(**ch)


def _exposure(design, mission) -> float:
    """Expected immobilisations per km driven on ``mission``'s ground [1/km] (crossings per km x p̄)."""
    from rovsim.sim.mission.failure_model import crossing_hazard
    from rovsim.sim.traverse import analytic_reference

    ref = analytic_reference(design, mission)
    h = crossing_hazard(design, mission)
    per_m = (ref.N["bc"] * h.bump + ref.N["dc"] * h.ditch) / (1.0 - ref.K_m)
    return 1000.0 * per_m


def _simulate(mission, design, plan, cfg, seed, ex):
    """TeamReliability of one case, through the executor with failures (with every rate zero it gives the
    executor's own missions, tests/test_failures.py) so that factor 0 has sample times too."""
    from rovsim.runtime.parallel import run_replicates
    from rovsim.analysis.reliability import team_reliability
    from rovsim.study.run import team_seed
    from rovsim.sim.mission.executor import MissionParams
    from rovsim.sim.mission.failures import failure_replicate

    kw = ex.run_kwargs()
    kw["resume"] = False
    recs = run_replicates(failure_replicate, MissionParams(plan, design, mission), team_seed(seed, plan.team),
                          cfg["replicates"], store=None, **kw)
    return team_reliability(recs, mission.reliability)


def _row(kind, factor, r, *, design_label, ceslv, eslv, exposure, rel):
    return {"kind": kind, "factor": factor, "team": r, "design": design_label, "ceslv_m_s": ceslv, "eslv_m_s": eslv,
            "immobilisations_per_km": exposure, "replicates": rel.n, "p_complete": rel.p_complete,
            "p_complete_se": rel.p_complete_se, "nr_p_complete": rel.nr_p_complete, "time_mean_s": rel.time_mean,
            "time_se_s": rel.time_se, "time_p5_s": rel.time_p5, "time_p95_s": rel.time_p95, "samples_mean": rel.samples_mean,
            "samples_se": rel.samples_se, "p_by_deadline": rel.p_by_deadline, "p_by_deadline_se": rel.p_by_deadline_se,
            "samples_by_deadline": rel.samples_by_deadline_mean, "samples_by_deadline_se": rel.samples_by_deadline_se,
            "nr_samples_by_deadline": rel.nr_samples_by_deadline_mean, "robots_lost": rel.failed_mean,
            "replans": rel.replans_mean}


def study(cfg, seed=0, executor="process", progress=True) -> dict:
    from scipy import stats as sps

    from rovsim.model.evaluation import evaluate
    from rovsim.io.mission import MISSIONS_DIR, load_mission
    from rovsim.runtime.parallel import ExecutorOptions
    from rovsim.analysis.best_team import best_teams
    from rovsim.study.run import optimise, plan_team

    t0 = time.perf_counter()
    base = load_mission(MISSIONS_DIR / "mars_viking1.toml")
    fail = load_mission(MISSIONS_DIR / "mars_viking1_failures.toml")
    if cfg.get("sites_per_path"):
        base, fail = (x.replace(**{"tasks.sites_per_path": cfg["sites_per_path"]}) for x in (base, fail))
    deadline = fail.reliability.deadline
    ex = ExecutorOptions(executor=executor, progress=False)
    say = (lambda msg: print(msg, file=sys.stderr, flush=True)) if progress else (lambda msg: None)
    say(f"tradespace: teams {cfg['teams'][0]}..{cfg['teams'][-1]}, {cfg['starts']} starts")
    ts = optimise(base, cfg["teams"], starts=cfg["starts"], seed=seed, progress=False)
    feasible = [r for r in sorted(ts.teams) if ts.teams[r].feasible]
    plans = {r: plan_team(base, r, ts.teams[r].eslv, "makespan", seed)[0] for r in feasible}
    rows, rel_by = [], {}
    for f in cfg["factors"]:
        m = scaled(fail, f)
        for r in feasible:
            say(f"factor {f:g}, team {r}")
            td = ts.teams[r]
            rel = _simulate(m, td.design, plans[r], cfg, seed, ex)
            rows.append(_row("sweep", f, r, design_label="ceslv_optimum", ceslv=td.ceslv, eslv=td.eslv,
                             exposure=_exposure(td.design, fail), rel=rel))
            rel_by[(f, r)] = rel
    # failure-free ranking: the simulated mean completion time
    free = {x["team"]: x for x in rows if x["factor"] == 0.0}
    best = {f: best_teams({r: rel_by[(f, r)] for r in feasible}) for f in cfg["factors"]}
    rank = []
    if free:
        order_free = sorted(free, key=lambda r: (free[r]["time_mean_s"], r))
        for f in cfg["factors"]:
            if f == 0.0:
                continue
            for key in ("p_complete_by_deadline", "samples_by_deadline", "time_completed"):
                vals = {r: rel_by[(f, r)].objective(key)[0] for r in feasible}
                if not all(math.isfinite(v) for v in vals.values()) or len(vals) < 2:
                    continue
                sign = 1.0 if key == "time_completed" else -1.0
                tau = sps.kendalltau([free[r]["time_mean_s"] for r in feasible], [sign * vals[r] for r in feasible]).statistic
                if not math.isfinite(tau):  # every team equal under this objective: no ranking
                    continue
                rank.append({"factor": f, "objective": key, "kendall_tau_vs_failure_free": float(tau),
                             "top3": sorted(feasible, key=lambda r: (sign * vals[r], r))[:3], "top3_failure_free": order_free[:3]})
    # design under failures
    margin = []
    f1 = 1.0 if 1.0 in cfg["factors"] else max(cfg["factors"])
    targets = []
    if 0.0 in best and best[0.0]["time_completed"]:
        targets.append(best[0.0]["time_completed"]["team"])
    if f1 in best and best[f1].get("samples_by_deadline"):
        targets.append(best[f1]["samples_by_deadline"]["team"])
    targets = sorted(set(targets))
    m1 = scaled(fail, f1)
    for r in targets:
        td = ts.teams[r]
        ref_row = next(x for x in rows if x["factor"] == f1 and x["team"] == r)
        margin.append(dict(ref_row, kind="margin", margin=0.0, y_star_bump_m=float(td.design.h), y_star_ditch_m=float(td.design.L),
                           feasible=True))
        for mg in cfg["margins"]:
            harsh = base.replace(**{"terrain.bump_s": base.terrain.bump_s / (1.0 + mg),
                                    "terrain.ditch_s": base.terrain.ditch_s / (1.0 + mg)})
            say(f"margin design m = {mg:g} for team {r}")
            tsh = optimise(harsh, (r,), starts=cfg["starts"], seed=seed, progress=False)
            th = tsh.teams[r]
            if not th.feasible:
                margin.append({"kind": "margin", "factor": f1, "team": r, "margin": mg, "feasible": False})
                continue
            ev = evaluate(th.design, base, team=r)
            if not (ev.feasible and ev.eslv > 0):
                margin.append({"kind": "margin", "factor": f1, "team": r, "margin": mg, "feasible": False})
                continue
            plan = plan_team(base, r, ev.eslv, "makespan", seed)[0]
            rel = _simulate(m1, th.design, plan, cfg, seed, ex)
            row = _row("margin", f1, r, design_label=f"margin_{mg:g}", ceslv=float(ev.ceslv), eslv=float(ev.eslv),
                       exposure=_exposure(th.design, fail), rel=rel)
            margin.append(dict(row, margin=mg, y_star_bump_m=float(th.design.h), y_star_ditch_m=float(th.design.L), feasible=True))
    cdf = {r: rel_by[(f1, r)].completion_times.tolist() for r in feasible if (f1, r) in rel_by}
    return {
        "schema": "rovsim.failures_study/1",
        "config": {**{k: list(v) if isinstance(v, tuple) else v for k, v in cfg.items()}, "seed": seed, "executor": executor},
        "missions": {"designs_and_plans": "missions/mars_viking1.toml",
                     "failure_rates": "missions/mars_viking1_failures.toml (rates x factor)"},
        "rates_at_factor_1": {f: getattr(fail.reliability, f) for f in RATE_FIELDS},
        "rate_units": "failure_rate_time, partial_failure_rate [1/s]; failure_rate_distance [1/m]; p_max [-]",
        "deadline_s": deadline,
        "rows": rows,
        "best": {str(f): best[f] for f in best},
        "ranking": rank,
        "margin": margin,
        "cdf_factor": f1,
        "cdf_completion_times_s": {str(r): v for r, v in cdf.items()},
        "replicates_per_team": {str(r): cfg["replicates"] for r in feasible},
        "seconds": time.perf_counter() - t0,
    }


def _h(x, d=2):
    return "–" if x is None or not math.isfinite(x) else f"{x / HOUR:.{d}f}"


def _pc(x, se=None):
    if x is None or not math.isfinite(x):
        return "–"
    return f"{100 * x:.1f} %" + ("" if se is None or not math.isfinite(se) else f" ± {100 * se:.1f}")


def _n(x, se=None):
    if x is None or not math.isfinite(x):
        return "–"
    return f"{x:.1f}" + ("" if se is None or not math.isfinite(se) else f" ± {se:.1f}")


def write_outputs(doc: dict, outdir: Path) -> None:
    import csv

    import numpy as np

    from rovsim.analysis.best_team import OBJECTIVES
    from rovsim.report.figure import new_figure

    outdir.mkdir(parents=True, exist_ok=True)
    (outdir / "failures_study.json").write_text(json.dumps(doc, indent=1, allow_nan=True) + "\n", encoding="utf-8")
    allrows = doc["rows"] + [m for m in doc["margin"] if m.get("feasible") and m.get("margin", 0) > 0]
    keys = []
    for r in allrows:
        keys += [k for k in r if k not in keys]
    with (outdir / "failures_study.csv").open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for row in allrows:
            w.writerow({k: repr(row[k]) if isinstance(row.get(k), float) else row.get(k, "") for k in keys})

    factors = [float(f) for f in doc["config"]["factors"]]
    fig = new_figure(8.0, 5.0)
    ax = fig.add_subplot(1, 1, 1)
    marks = {"time_completed": "o-", "p_complete": "s--", "p_complete_by_deadline": "^-.", "samples_by_deadline": "d:"}
    for k, (desc, _) in OBJECTIVES.items():
        xs, ys = [], []
        for f in factors:
            b = doc["best"].get(str(f), {}).get(k)
            if b and not b.get("all_equal") and not b.get("tied_with"):  # a tie names no best team: no point
                xs.append(f)
                ys.append(b["team"])
        if xs:
            ax.plot(xs, ys, marks[k], label=desc, alpha=0.8)
    ax.set_xlabel("failure rates / rates of missions/mars_viking1_failures.toml")
    ax.set_ylabel("best team size r")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Best team size against failure rate (Mars mission, CESLV-optimal designs; ties left out)", fontsize=10)
    fig.tight_layout()
    fig.savefig(outdir / "best_team_vs_failure_rate.png")

    fig = new_figure()
    ax = fig.add_subplot(1, 1, 1)
    cdf = doc["cdf_completion_times_s"]
    n = doc["config"]["replicates"]
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    teams = sorted(int(r) for r in cdf)
    for k, r in enumerate(teams):
        x = np.sort(np.array(cdf[str(r)])) / HOUR
        if x.size:
            ax.step(np.concatenate([[x[0]], x]), np.concatenate([[0.0], np.arange(1, x.size + 1) / n]), where="post",
                    color=cmap(k / max(len(teams) - 1, 1)), label=f"r = {r}")
    ax.axvline(doc["deadline_s"] / HOUR, color="k", ls=":", lw=1, label="deadline")
    ax.set_xlabel("completion time [h]")
    ax.set_ylabel("P(complete by t)")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(f"Completion time CDF at failure factor {doc['cdf_factor']:g} (levels off at P(complete))", fontsize=10)
    fig.tight_layout()
    fig.savefig(outdir / "completion_cdf.png")
    (outdir / "summary.md").write_text("\n".join(summary_lines(doc)) + "\n", encoding="utf-8")


def summary_lines(doc: dict) -> list:
    """summary.md: every sentence from the numbers of ``doc``."""
    from rovsim.analysis.best_team import OBJECTIVES

    rows = doc["rows"]
    cfg = doc["config"]
    rates = doc["rates_at_factor_1"]
    L = ["# Failures study: what redundancy is worth on the Mars mission", ""]
    L.append(f"- Teams {cfg['teams'][0]}–{cfg['teams'][-1]}, {cfg['replicates']} thesis-mode replicates per team and case, "
             f"optimizer {cfg['starts']} starts, seed {cfg['seed']}; makespan plans; re-planning on (baseline in the same records).")
    L.append(f"- Rates at factor 1: {rates['failure_rate_time'] * HOUR:g} component failures per operating hour, "
             f"{rates['failure_rate_distance'] * 1000:g} per km, immobilisation p_max {rates['immobilisation_p_max']:g} "
             f"(p = p_max (y/y*)^n), {rates['partial_failure_rate'] * HOUR:g} partial failures per hour; deadline "
             f"{doc['deadline_s'] / HOUR:g} h. Factors: {', '.join(f'{f:g}' for f in cfg['factors'])}.")
    L.append(f"- Wall time {doc['seconds'] / 60:.1f} min.")
    L.append("")
    L.append("## Best team size against the failure rate")
    L.append("")
    L.append("| factor | " + " | ".join(d for d, _ in OBJECTIVES.values()) + " |")
    L.append("|---:|" + "---:|" * len(OBJECTIVES))
    for f in cfg["factors"]:
        b = doc["best"].get(str(float(f)), {})
        cells = []
        for k in OBJECTIVES:
            e = b.get(k)
            if not e:
                cells.append("–")
                continue
            if e.get("all_equal"):
                cells.append("all equal")
                continue
            if e.get("tied_with"):
                cells.append(f"{e['team']} (tied with {', '.join(map(str, e['tied_with']))})")
                continue
            sig = "" if "significant" not in e else (" (runner-up %s, %s)" % (e["runner_up"], "significant" if e["significant"] else "n.s."))
            cells.append(f"{e['team']}{sig}")
        L.append(f"| {f:g} | " + " | ".join(cells) + " |")
    L.append("")
    free = doc["best"].get("0.0", {}).get("time_completed", {}).get("team")
    if free is not None:
        moved = []
        for f in cfg["factors"]:
            if f == 0:
                continue
            for k in ("samples_by_deadline", "p_complete_by_deadline", "p_complete"):
                e = doc["best"].get(str(float(f)), {}).get(k)
                if e and not e.get("all_equal") and not e.get("tied_with") and e["team"] != free:
                    moved.append((f, k, e["team"]))
        if moved:
            L.append(f"Failure-free, team {free} finishes first. With failures the best team moves: "
                     + "; ".join(f"at factor {f:g}, by {k.replace('_', ' ')}, to team {t}" for f, k, t in moved) + ".")
        else:
            L.append(f"Failure-free, team {free} finishes first, and it stays best under every failure objective at every factor.")
        L.append("")
    L.append("## Per team (factor 1)")
    L.append("")
    f1 = doc["cdf_factor"]
    L.append("| r | CESLV [m/s] | immob. per km | P(complete) | no re-plan | completion [h], completed | samples | "
             "P(by deadline) | samples by deadline | no re-plan | robots lost |")
    L.append("|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|")
    for x in sorted((x for x in rows if x["factor"] == f1), key=lambda x: x["team"]):
        L.append(f"| {x['team']} | {x['ceslv_m_s']:.3f} | {x['immobilisations_per_km']:.4f} | {_pc(x['p_complete'], x['p_complete_se'])} "
                 f"| {_pc(x['nr_p_complete'])} | {_h(x['time_mean_s'])} ({_h(x['time_p5_s'])}–{_h(x['time_p95_s'])}) "
                 f"| {_n(x['samples_mean'], x['samples_se'])} | {_pc(x['p_by_deadline'], x['p_by_deadline_se'])} "
                 f"| {_n(x['samples_by_deadline'], x['samples_by_deadline_se'])} | {_n(x['nr_samples_by_deadline'])} "
                 f"| {x['robots_lost']:.2f} |")
    L.append("")
    sw = [x for x in rows if x["factor"] == f1]
    if sw:
        rp = [x for x in sw if math.isfinite(x["p_complete"])]
        better = sum(x["p_complete"] > x["nr_p_complete"] for x in rp)
        L.append(f"Re-planning raises P(complete) above the no-replanning baseline for {better} of {len(rp)} team sizes at factor {f1:g}.")
        L.append("")
    L.append("## Ranking of team sizes: failures against failure-free")
    L.append("")
    if doc["ranking"]:
        L.append("| factor | objective | Kendall's tau vs failure-free | top 3 | top 3 failure-free |")
        L.append("|---:|---|---:|---|---|")
        for x in doc["ranking"]:
            L.append(f"| {x['factor']:g} | {x['objective'].replace('_', ' ')} | {x['kendall_tau_vs_failure_free']:+.2f} "
                     f"| {', '.join(map(str, x['top3']))} | {', '.join(map(str, x['top3_failure_free']))} |")
        L.append("")
        lo = min(doc["ranking"], key=lambda x: x["kendall_tau_vs_failure_free"])
        if lo["kendall_tau_vs_failure_free"] >= 1.0:
            L.append("Every failure ranking computed is the failure-free order (tau = 1).")
        else:
            L.append(f"The ranking departs most from the failure-free one at factor {lo['factor']:g} by "
                     f"{lo['objective'].replace('_', ' ')} (tau {lo['kendall_tau_vs_failure_free']:+.2f}; tau = 1 is the "
                     "same order).")
        L.append("")
    else:
        L.append("Not computed (fewer than two teams, or an objective undefined).")
        L.append("")
    L.append("## Design under failures: margin designs against the CESLV optimum (factor %g)" % f1)
    L.append("")
    L.append("Margin m: the design optimised for bumps and ditches (1 + m) times larger, then evaluated and simulated on "
             "the real ground.")
    L.append("")
    L.append("| r | m | y* bump [m] | y* ditch [m] | CESLV [m/s] | immob. per km | P(complete) | P(by deadline) | "
             "samples by deadline | completion [h], completed |")
    L.append("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    for x in doc["margin"]:
        if not x.get("feasible"):
            L.append(f"| {x['team']} | {x['margin']:g} | – | – | – | – | infeasible on the real mission | | | |")
            continue
        L.append(f"| {x['team']} | {x['margin']:g} | {x['y_star_bump_m']:.4f} | {x['y_star_ditch_m']:.4f} | {x['ceslv_m_s']:.3f} "
                 f"| {x['immobilisations_per_km']:.4f} | {_pc(x['p_complete'], x['p_complete_se'])} "
                 f"| {_pc(x['p_by_deadline'], x['p_by_deadline_se'])} | {_n(x['samples_by_deadline'], x['samples_by_deadline_se'])} "
                 f"| {_h(x['time_mean_s'])} |")
    L.append("")
    for r in sorted({x["team"] for x in doc["margin"]}):
        here = [x for x in doc["margin"] if x["team"] == r and x.get("feasible")]
        opt = next((x for x in here if x["margin"] == 0.0), None)
        alts = [x for x in here if x["margin"] > 0]
        if opt is None or not alts:
            continue
        for key, se_key, what in (("samples_by_deadline", "samples_by_deadline_se", "samples by the deadline"),
                                  ("p_by_deadline", "p_by_deadline_se", "P(complete by the deadline)")):
            if not math.isfinite(opt[key]):
                continue
            best_alt = max(alts, key=lambda x: x[key])
            d = best_alt[key] - opt[key]
            se = math.hypot(best_alt[se_key], opt[se_key])
            sig = "significant" if se > 0 and abs(d) > 1.96 * se else "not significant"
            verdict = "beats" if d > 0 else "does not beat"
            L.append(f"- Team {r}, {what}: the best margin design (m = {best_alt['margin']:g}, {best_alt['immobilisations_per_km']:.4f} "
                     f"immobilisations per km against {opt['immobilisations_per_km']:.4f}, CESLV {best_alt['ceslv_m_s']:.3f} against "
                     f"{opt['ceslv_m_s']:.3f} m/s) {verdict} the CESLV optimum: {d:+.3g} ({sig} at 95 %).")
    L.append("")
    L.append("## Files")
    L.append("")
    L.append("- `failures_study.csv`, `failures_study.json` (every number above), `best_team_vs_failure_rate.png`, "
             "`completion_cdf.png`.")
    return L


def main(argv=None) -> int:
    a, cfg = parse_args(argv)
    doc = study(cfg, seed=a.seed, executor=a.executor, progress=not a.quiet)
    out = Path(a.outdir)
    write_outputs(doc, out)
    for f in cfg["factors"]:
        b = doc["best"].get(str(float(f)), {})
        print(f"factor {f:g}: best team " + ", ".join(f"{k} {v['team']}" for k, v in b.items() if v))
    print(f"wrote {out}/summary.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
