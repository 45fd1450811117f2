"""The thesis's §4.2 question: which team finishes the Mars mission first, 11 or 12 (and 8 or 16)?

The thesis finds 11 robots CESLV-optimal, then argues that for the eight-path
coring mission a 12-robot team is probably better, because 12 divides the 8
paths better (less crossover between paths, so a shorter longest route), and
that short sampling times favour small teams, long ones large teams.  This
script answers both with the mission simulator:

1. the best design per team size (``rovsim.study.run.optimise``; the designs do not
   depend on the tasks, so one tradespace serves every sampling time);
2. for every sampling time (default 1, 5, 10, 30, 60 min per sample; the
   thesis's is 10) and both the thesis's natural plan and the makespan
   planner, each team's plan is simulated in thesis mode (``replicates``
   missions, Student-t 95 % CI of the mean);
3. the answer: per sampling time and planner, the team with the lowest mean
   completion time, the differences 11 − 12 and 8 − 16 with their 95 % CIs
   (independent teams: SE = sqrt(SE_a² + SE_b²), normal), and CESLV's own choice.

Streams: team r uses ``SeedSequence(seed, spawn_key=(r,))`` (replicate i its
child i) for every sampling time and planner: common random numbers, so that
a change in the answer with the sampling time is not Monte Carlo noise.

Usage::

    python validation/team_size_study.py OUTDIR            # full run (minutes on 2 cores)
    python validation/team_size_study.py OUTDIR --quick    # smoke test: 2 teams, 2 sampling times, few replicates

Writes ``OUTDIR/team_size_study.csv`` (one row per sampling time, planner and
team; SI), ``team_size_study.json`` (the same plus the verdicts and the
designs), ``team_size_study.png`` (completion time against sampling time,
relative to team 12) and ``summary.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

PLANNERS = ("natural", "makespan")
FULL = dict(teams=(8, 11, 12, 16), sample_times_min=(1.0, 5.0, 10.0, 30.0, 60.0), replicates=100, starts=16)
QUICK = dict(teams=(11, 12), sample_times_min=(1.0, 10.0), replicates=4, starts=1)
HOUR = 3600.0


def parse_args(argv=None):
    from rovsim.cli._common import floats_type, int_at_least, team_sizes_type

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("outdir", help="output directory")
    p.add_argument("--quick", action="store_true", help="smoke test: teams 11,12, sampling 1 and 10 min, 4 replicates, 1 start")
    p.add_argument("--teams", type=team_sizes_type, default=None, help="team sizes (default 8,11,12,16)")
    p.add_argument("--sample-times", type=floats_type('1,5,10,30,60 (sampling times in minutes)', 'sampling times [min]'), default=None, metavar="MIN",
                   help="minutes per sample (default 1,5,10,30,60)")
    p.add_argument("--replicates", type=int_at_least(1), default=None, help="missions per team and case (default 100)")
    p.add_argument("--starts", type=int_at_least(1), default=None, help="optimizer starts per team size (default 16)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--executor", choices=("serial", "process"), default="process")
    p.add_argument("--workers", type=int_at_least(1), default=None)
    p.add_argument("--quiet", action="store_true", help="no progress output")
    a = p.parse_args(argv)
    cfg = dict(QUICK if a.quick else FULL)
    for key, val in (("teams", a.teams), ("sample_times_min", a.sample_times), ("replicates", a.replicates),
                     ("starts", a.starts)):
        if val is not None:
            cfg[key] = tuple(val) if isinstance(val, (list, tuple)) else val
    return a, cfg


def _difference(a, b):
    """Mean of a − b and its normal 95 % CI for independent samples [s]."""
    d = a.mean - b.mean
    se = math.hypot(a.se, b.se)
    return d, d - 1.96 * se, d + 1.96 * se


def study(cfg, seed=0, executor="process", workers=None, progress=True) -> dict:
    """Run the study; returns the JSON document (rows, verdicts, designs)."""
    from rovsim.io.mission import MISSIONS_DIR, load_mission
    from rovsim.runtime.parallel import ExecutorOptions
    from rovsim.planning.predict import predict
    from rovsim.study.run import CompletionStats, optimise, plan_team, simulate_plan, team_seed

    mission = load_mission(MISSIONS_DIR / "mars_viking1.toml")
    ex = ExecutorOptions(executor=executor, workers=workers, progress=progress)
    t0 = time.perf_counter()
    ts = optimise(mission, cfg["teams"], starts=cfg["starts"], seed=seed, progress=progress)
    feasible = [r for r in sorted(ts.teams) if ts.teams[r].feasible]
    rows, stats = [], {}
    for T in cfg["sample_times_min"]:
        m = mission.replace(**{"tasks.sample_time": 60.0 * T})
        for planner in PLANNERS:
            for r in feasible:
                td = ts.teams[r]
                plan, natural = plan_team(m, r, td.eslv, planner, seed)
                if progress:
                    print(f"sampling {T:g} min, {planner} plan, team {r}", file=sys.stderr, flush=True)
                times, recs = simulate_plan(m, td.design, plan, replicates=cfg["replicates"], seed=team_seed(seed, r),
                                            executor=ex, progress=progress)
                s = CompletionStats.from_records(recs)
                p = predict(plan, td.eslv)
                stats[(T, planner, r)] = s
                rows.append({
                    "sample_time_min": T, "planner": planner, "variant": plan.variant, "team": r,
                    "ceslv_m_s": td.ceslv, "eslv_m_s": td.eslv, "longest_route_m": float(plan.distances.max()),
                    "total_distance_m": plan.total_distance, "prediction_ceslv_s": p.ceslv_paths.time,
                    "prediction_plan_s": p.plan.time, "replicates": s.n, "n_failed": s.n_failed, "sim_mean_s": s.mean,
                    "sim_ci95_low_s": s.ci95_low, "sim_ci95_high_s": s.ci95_high, "sim_p5_s": s.p5, "sim_p95_s": s.p95,
                    "sim_se_s": s.se,
                })
    verdicts = []
    for T in cfg["sample_times_min"]:
        for planner in PLANNERS:
            here = {r: stats[(T, planner, r)] for r in feasible}
            done = [r for r in here if here[r].all_finished]  # a team with unfinished replicates is never the fastest
            best = min(done, key=lambda r: (here[r].mean, r)) if done else None
            v = {"sample_time_min": T, "planner": planner, "fastest_team": best,
                 "fastest_mean_s": None if best is None else here[best].mean,
                 "ceslv_choice": max(feasible, key=lambda r: ts.teams[r].ceslv)}
            for a, b in ((11, 12), (8, 16), (11, 16), (12, 16)):
                if a in here and b in here:
                    d, lo, hi = _difference(here[a], here[b])
                    v[f"diff_{a}_minus_{b}_s"] = {"mean": d, "ci95_low": lo, "ci95_high": hi,
                                                  "faster": b if lo > 0 else (a if hi < 0 else None)}
            verdicts.append(v)
    return {
        "schema": "rovsim.team_size_study/1",
        "config": {**{k: list(v) if isinstance(v, tuple) else v for k, v in cfg.items()}, "seed": seed,
                   "executor": executor, "workers": workers},
        "mission": "missions/mars_viking1.toml (sample_time varied)",
        "designs": {str(r): {"feasible": ts.teams[r].feasible, "ceslv_m_s": ts.teams[r].ceslv if ts.teams[r].feasible else None,
                             "eslv_m_s": ts.teams[r].eslv if ts.teams[r].feasible else None,
                             "design": ts.teams[r].design.to_dict() if ts.teams[r].feasible else None}
                    for r in sorted(ts.teams)},
        "rows": rows,
        "verdicts": verdicts,
        "seconds": time.perf_counter() - t0,
    }


def trend_verdict(verdicts) -> str:
    """The thesis's claim (longer sampling favours larger teams) against one planner's verdicts, in one sentence.

    ``verdicts`` are that planner's entries of :func:`study`'s ``"verdicts"``.
    The claim is supported only if the fastest team changes with the sampling
    time, never gets smaller as the sampling time grows, and the change is
    significant: at the shortest sampling time the smaller of the two
    endpoint teams is faster by a 95 % CI that excludes zero, or at the
    longest the larger one is (the ``diff_a_minus_b_s`` entries).  A team
    that is fastest everywhere does not test the claim.
    """
    seq = sorted(((v["sample_time_min"], v["fastest_team"]) for v in verdicts), key=lambda x: x[0])
    listed = "fastest team by sampling time: " + ", ".join(f"{t:g} min → {r}" for t, r in seq)
    teams = [r for _, r in seq]
    if len(seq) < 2:
        return listed + " (one sampling time: the claim is not tested)."
    if len(set(teams)) == 1:
        return listed + f" (team {teams[0]} is fastest at every sampling time: the run shows no shift, so it neither supports nor tests the claim)."
    if any(b < a for a, b in zip(teams, teams[1:])):
        return listed + " (a smaller team is fastest at a longer sampling time: the run contradicts the claim)."
    small, large = teams[0], teams[-1]
    first, last = (next(v for v in verdicts if v["sample_time_min"] == t) for t in (seq[0][0], seq[-1][0]))
    key = f"diff_{small}_minus_{large}_s"
    sig = [d["faster"] for d in (first.get(key), last.get(key)) if d is not None]
    if sig and (sig[0] == small or sig[-1] == large):
        return listed + f" (the fastest team grows from {small} to {large}, significantly: consistent with the claim)."
    return listed + (f" (the fastest team grows from {small} to {large}, but the {small} − {large} difference is not significant at either "
                     "end: consistent with the claim, not evidence for it)." if sig else
                     f" (the fastest team grows from {small} to {large}; the {small} − {large} difference was not computed).")


def _fmt_diff(d) -> str:
    who = f"team {d['faster']} faster" if d["faster"] is not None else "not significant"
    return f"{d['mean'] / HOUR:+.3f} h [{d['ci95_low'] / HOUR:+.3f}, {d['ci95_high'] / HOUR:+.3f}] ({who})"


def write_outputs(doc: dict, outdir: Path) -> None:
    """CSV, JSON, figure and summary.md of a :func:`study` document."""
    import csv

    from rovsim.report.figure import new_figure

    outdir.mkdir(parents=True, exist_ok=True)
    (outdir / "team_size_study.json").write_text(json.dumps(doc, indent=1, allow_nan=True) + "\n", encoding="utf-8")
    with (outdir / "team_size_study.csv").open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(doc["rows"][0]))
        w.writeheader()
        for row in doc["rows"]:
            w.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})

    rows = doc["rows"]
    teams = sorted({r["team"] for r in rows})
    Ts = sorted({r["sample_time_min"] for r in rows})
    ref = 12 if 12 in teams else teams[0]
    fig = new_figure(11.0, 4.8)
    for k, planner in enumerate(PLANNERS):
        ax = fig.add_subplot(1, 2, k + 1)
        base = {r["sample_time_min"]: r for r in rows if r["planner"] == planner and r["team"] == ref}
        for team in teams:
            sel = sorted((r for r in rows if r["planner"] == planner and r["team"] == team), key=lambda r: r["sample_time_min"])
            x = [r["sample_time_min"] for r in sel]
            y = [(r["sim_mean_s"] - base[r["sample_time_min"]]["sim_mean_s"]) / HOUR for r in sel]
            half = [1.96 * math.hypot(r["sim_se_s"], base[r["sample_time_min"]]["sim_se_s"]) / HOUR if team != ref else 0.0
                    for r in sel]
            ax.errorbar(x, y, yerr=half, marker="o", capsize=3, label=f"team {team}")
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xscale("log")
        ax.set_xticks(Ts)
        ax.set_xticklabels([f"{t:g}" for t in Ts])
        ax.minorticks_off()
        ax.set_xlabel("sampling time per sample [min] (log scale)")
        ax.set_ylabel(f"mean completion time − team {ref}'s [h]")
        ax.set_title(f"{planner} plans: simulated mean (95 % CI of the difference)", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Mars mission, thesis mode: which team finishes first as the sampling time changes (§4.2)", fontsize=10)
    fig.tight_layout()
    fig.savefig(outdir / "team_size_study.png")

    L = ["# Team-size study (§4.2): 11 or 12 robots? 8 or 16?", ""]
    c = doc["config"]
    L.append(f"Mars mission (missions/mars_viking1.toml), thesis-mode simulation, {c['replicates']} replicates per team and "
             f"case, optimizer {c['starts']} starts per team size, seed {c['seed']}; wall time {doc['seconds']:.0f} s.")
    L.append("Times in hours; differences with normal 95 % CIs (independent teams).")
    L.append("")
    L.append("| team | CESLV [m/s] | ESLV [m/s] |")
    L.append("|---:|---:|---:|")
    for r, d in doc["designs"].items():
        L.append(f"| {r} | {d['ceslv_m_s']:.3f} | {d['eslv_m_s']:.4f} |" if d["feasible"] else f"| {r} | infeasible | |")
    L.append("")
    L.append("| sampling [min] | plan | team | longest route [km] | (a) CESLV [h] | (b) plan [h] | simulated mean [h] | 95 % CI [h] |")
    L.append("|---:|---|---:|---:|---:|---:|---:|---|")
    for r in rows:
        L.append(f"| {r['sample_time_min']:g} | {r['planner']} ({r['variant']}) | {r['team']} | {r['longest_route_m'] / 1000:.1f} "
                 f"| {r['prediction_ceslv_s'] / HOUR:.2f} | {r['prediction_plan_s'] / HOUR:.2f} | {r['sim_mean_s'] / HOUR:.3f} "
                 f"| {r['sim_ci95_low_s'] / HOUR:.3f}–{r['sim_ci95_high_s'] / HOUR:.3f} |")
    L.append("")
    L.append("## Verdicts")
    L.append("")
    for v in doc["verdicts"]:
        parts = [f"fastest team {v['fastest_team']} ({v['fastest_mean_s'] / HOUR:.3f} h)" if v["fastest_team"] is not None
                 else "no team finished every replicate: no fastest team"]
        for key, label in (("diff_11_minus_12_s", "11 − 12"), ("diff_8_minus_16_s", "8 − 16")):
            if key in v:
                parts.append(f"{label}: {_fmt_diff(v[key])}")
        L.append(f"- sampling {v['sample_time_min']:g} min, {v['planner']} plans: " + "; ".join(parts) + ".")
    L.append(f"- CESLV's own choice among these teams: team {doc['verdicts'][0]['ceslv_choice']}.")
    L.append("")
    for planner in PLANNERS:
        L.append(f"- {planner} plans: " + trend_verdict([v for v in doc["verdicts"] if v["planner"] == planner]))
    L.append("")
    (outdir / "summary.md").write_text("\n".join(L), encoding="utf-8")


def main(argv=None) -> int:
    from rovsim.errors import RovsimError
    from rovsim.runtime.progress import progress_enabled

    args, cfg = parse_args(argv)
    show = progress_enabled(args.quiet)
    try:
        doc = study(cfg, seed=args.seed, executor=args.executor, workers=args.workers, progress=show)
    except RovsimError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.outdir)
    write_outputs(doc, out)
    print((out / "summary.md").read_text(encoding="utf-8"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
