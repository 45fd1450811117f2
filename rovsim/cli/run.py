"""The main job: optimise the tradespace, plan every feasible team, simulate its mission
and compare the simulated completion times with the thesis's CESLV estimate (a) and
the plan-aware estimate (b).

Writes into --out DIR: summary.md (the answer first: the fastest simulated team, how
sure, its design file; then the tables), run.json (the tradespace JSON with a
"simulation" block per team and both best_team_simulated and best_team_ceslv;
`rovsim explore DIR` reads it), run.csv, tradespace.json, designs/team_XX.toml (every
optimal design; or use --design DIR:XX), sim/team_XX/ (every replicate, resumable with
--resume), completion_vs_team.png, mission_map_team_XX.png (every robot's route),
gantt_team_XX.png/.csv (one replicate of the best team), map_team_XX.png/.json (a
map-mode replicate of the first --map-window of every route) and the tradespace
figures (fig_4_4_ceslv.png, fig_4_5_wheel_ratio.png, fig_4_6_obstacles.png, masses.png).

Exit status: 0 when replicates finished, 3 when no replicate of any team finished
(blocked with a certificate, unresolved, diverged, ...; the files are still written and say why),
2 for bad input.

By default a thesis-mode run also drives the whole mission in map mode (the leg
planner on one sampled terrain map per replicate) for the team with the highest
CESLV and for the simulated best team, --map-replicates each (default 5;
sim_map/team_XX/), and sets those completion times beside (a), (b) and thesis
mode; --map-replicates 0 leaves that out.  --mode map simulates every team in
map mode.  Thesis mode takes a few minutes on 2 cores for the defaults (all team
sizes, 16 starts, 100 replicates per team); a map-mode replicate of the Mars
mission drives 100-140 km, about a minute to several minutes on one core
(docs/mission-simulator.md gives the measured times).
"""

from __future__ import annotations

HELP = "the main job: tradespace -> plans -> simulated missions -> predictions vs simulation (summary, JSON, CSV, figures)"


def _positive(text: str) -> int:
    from rovsim.cli._common import int_at_least

    return int_at_least(1)(text)


def _count(text: str) -> int:
    from rovsim.cli._common import int_at_least

    return int_at_least(0)(text)


def _probability(text: str) -> float:
    import argparse
    import math

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number (a probability in [0, 1] is allowed)") from None
    if not (math.isfinite(v) and 0.0 <= v <= 1.0):
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: a probability in [0, 1] is")
    return v


def add_arguments(p) -> None:
    from rovsim.cli._common import add_executor_arguments
    from rovsim.study.run import (DEFAULT_MAP_REPLICATES, DEFAULT_MIN_COMPLETE, DEFAULT_REPLICATES, MAP_MODE_REPLICATES,
                                  RUN_PLANNERS, TRAVERSABILITY_SOURCES)
    from rovsim.cli._common import add_mission_arguments, add_seed_argument, length_type, team_sizes_type

    add_mission_arguments(p)
    p.add_argument("--teams", type=team_sizes_type, default=None, metavar="SIZES",
                   help="team sizes, e.g. 8,11,12,16 or 1-20 (default: the mission's budget.team_sizes)")
    p.add_argument("--replicates", type=_positive, default=None, metavar="N",
                   help=f"simulated missions per team (default {DEFAULT_REPLICATES} in thesis mode, "
                        f"{MAP_MODE_REPLICATES} in map mode)")
    p.add_argument("--mode", choices=("thesis", "map"), default="thesis",
                   help="thesis: the renewal process of the thesis (fast); map: robots drive a shared terrain map (slow)")
    p.add_argument("--route", choices=("whole", "legs"), default="whole",
                   help="thesis mode: one traverse per robot route (default, fast; same distribution) or one per leg")
    p.add_argument("--planner", choices=RUN_PLANNERS, default="makespan",
                   help="the plan that is simulated (default makespan); the natural plan is always reported too")
    p.add_argument("--out", metavar="DIR", default=None, help="output directory (default: run_<mission name>)")
    add_seed_argument(p, "root seed of optimizer starts, planner and simulation (default 0)")
    p.add_argument("--starts", type=_positive, default=16, metavar="N", help="optimizer starts per team size (default 16)")
    p.add_argument("--traversability", choices=TRAVERSABILITY_SOURCES, default="analytic",
                   help="crossing limits simulated: analytic (the design's own h, L, θ_up, θ_dn; the thesis's) or "
                        "physics (pymunk side-view bump/rock/ditch limits per design, seconds per design, cached in "
                        "DIR/physics_limits)")
    p.add_argument("--map-window", type=length_type(), default=2.0, metavar="LENGTH",
                   help="length of every route driven in the map figure, with its unit (default 2m; map mode costs grow "
                        "steeply with it)")
    p.add_argument("--map-seconds", type=float, default=30.0, metavar="S",
                   help="time budget of the map figure's replicate; it is left out with a note when exceeded (default 30)")
    p.add_argument("--map-replicates", type=_count, default=DEFAULT_MAP_REPLICATES, metavar="N",
                   help=f"thesis-mode runs: map-mode replicates of the whole mission for the compared teams, minutes of "
                        f"CPU each (default {DEFAULT_MAP_REPLICATES}: left out; every team gets map fidelity instead)")
    p.add_argument("--map-teams", type=team_sizes_type, default=None, metavar="SIZES",
                   help="teams of the map-mode comparison (default: the highest-CESLV team and the simulated best team)")
    p.add_argument("--segments", type=_count, default=None, metavar="N",
                   help="map fidelity (the headline): certified map-mode segments of the site spacing per team, composed "
                        "into missions of the team's plan (default: --replicates, at most 64; a team that cannot reach --min-complete "
                        "stops early; 0 leaves map fidelity out)")
    p.add_argument("--min-complete", type=_probability, default=DEFAULT_MIN_COMPLETE, metavar="P",
                   help=f"the recommended team is the fastest in map fidelity among the teams with P(complete) >= P "
                        f"(default {DEFAULT_MIN_COMPLETE:g})")
    from rovsim.cli.traverse import add_planner_arguments

    add_planner_arguments(p)  # --corridor, --max-corridor, --on-blocked: every map-mode drive of the run
    p.add_argument("--no-figures", action="store_true", help="tables and JSON/CSV only")
    p.add_argument("--json", action="store_true", help="print run.json on standard output instead of the table")
    add_executor_arguments(p)


def _map_warning(mission, options) -> None:
    import sys

    if options.mode != "map":
        return
    t = mission.tasks
    km = t.n_paths * (t.first_site_distance + (t.sites_per_path - 1) * t.site_spacing) / 1000.0
    print(f"note: map mode drives at least {km:.3g} km per replicate of every team ({options.replicates} replicates "
          "each); its measured speed at the Viking Lander 1 density is in docs/mission-simulator.md", file=sys.stderr)


def _h(stats, value, digits=3) -> str:
    import math

    return f"{value / 3600:.{digits}f}" if stats.defined and math.isfinite(value) else "undefined"


def run_setup(args) -> tuple:
    """The mission and the :class:`~rovsim.study.options.RunOptions` of ``rovsim run``, checked.

    --corridor, --max-corridor and --on-blocked become RunOptions fields and act through the mission's
    ``[planner]`` section (:meth:`RunOptions.planner_mission`): the returned mission is the one to simulate.
    A bad option raises :class:`~rovsim.study.options.RunError` naming it.
    """
    import math

    from rovsim.cli._common import load_mission_from_args
    from rovsim.study.run import MAP_MODE_REPLICATES, DEFAULT_REPLICATES, RunError, RunOptions

    mission = load_mission_from_args(args)
    if not (math.isfinite(args.map_window) and args.map_window > 0):
        raise RunError(f"--map-window {args.map_window!r} is not allowed: it must be a finite length > 0 [m]")
    if not (math.isfinite(args.map_seconds) and args.map_seconds > 0):
        raise RunError(f"--map-seconds {args.map_seconds!r} is not allowed: it must be a finite time > 0 [s]")
    replicates = args.replicates or (MAP_MODE_REPLICATES if args.mode == "map" else DEFAULT_REPLICATES)
    try:
        options = RunOptions(teams=args.teams, replicates=replicates, mode=args.mode, planner=args.planner, seed=args.seed,
                             starts=args.starts, route=args.route, figures=not args.no_figures, map_window=args.map_window,
                             traversability=args.traversability, map_seconds=args.map_seconds,
                             map_replicates=args.map_replicates, map_teams=args.map_teams, corridor=args.corridor,
                             max_corridor=args.max_corridor, on_blocked=args.on_blocked, segments=args.segments,
                             min_complete=args.min_complete)
        # the planner options act through the mission's [planner] section (every map-mode drive of the run reads it)
        return options.planner_mission(mission), options
    except RunError as exc:  # name the command-line options, not the RunOptions fields
        text = str(exc)
        for name in ("max_corridor", "corridor", "on_blocked"):
            text = text.replace(f" {name}=", f" --{name.replace('_', '-')} ")
        raise RunError(text) from None


def run(args) -> int:
    import math
    import sys
    from pathlib import Path

    from rovsim.cli._common import executor_options_from_args
    from rovsim.study.run import run_study

    mission, options = run_setup(args)
    opts = executor_options_from_args(args)
    out = Path(args.out) if args.out else Path(f"run_{mission.name}")
    _map_warning(mission, options)
    result = run_study(mission, options, out=out, executor=opts, progress=not (args.quiet or args.json))
    status = 0 if result.any_finished else NOTHING_FINISHED
    if args.json:  # exactly the run.json written (the report's own wall time is not in it)
        sys.stdout.write((out / "run.json").read_text(encoding="utf-8"))
        if status:
            print(f"rovsim run: no replicate of any team finished; see {out}/summary.md", file=sys.stderr)
        return status
    print(f"rovsim run {mission.name}: {len(result.teams)} team(s) simulated, {options.replicates} {options.mode}-mode "
          f"replicates each, {options.traversability} crossing limits; results in {out}/ (summary.md, run.json, run.csv, "
          "designs/)")
    skipped = [r for r in sorted(result.tradespace.teams) if r not in result.teams]
    if skipped:
        print(f"  not simulated (no feasible design): team(s) {', '.join(map(str, skipped))}")
    _print_fidelity(result, out)
    if mission.reliability.active:
        return _print_failures(result)
    print(f"  {'r':>3}  {'CESLV m/s':>9}  {'(a) h':>7}  {'(b) h':>7}  {'sim mean h':>10}  {'95% CI h':>17}  finished")
    for r in sorted(result.teams):
        t = result.teams[r]
        s = t.stats
        ci = "undefined" if not (s.defined and math.isfinite(s.ci95_low)) else f"{s.ci95_low / 3600:.3f}-{s.ci95_high / 3600:.3f}"
        fin = f"{s.n_finished}/{s.n}" + ("" if s.all_finished else f" ({s.reasons_text()})")
        print(f"  {r:3d}  {t.ceslv:9.3f}  {t.predictions.ceslv_paths.time / 3600:7.2f}  {t.predictions.plan.time / 3600:7.2f}  "
              f"{_h(s, s.mean):>10}  {ci:>17}  {fin}")
    b, cb = result.best_team, result.best_team_ceslv
    if b is not None:
        s = result.teams[b].stats
        print(f"  fastest in the {result.options.mode}-mode simulation: team {b}, {_h(s, s.mean)} h (95% CI {_h(s, s.ci95_low)}-{_h(s, s.ci95_high)} h);"
              f" its design: {out / 'designs' / f'team_{b:02d}.toml'} (or --design {out}:{b})")
    elif result.any_finished:
        print("  no simulated best team: no team finished every one of its replicates")
    else:
        print("  no replicate of any team finished: every simulated completion time is undefined")
    if cb is not None:
        print(f"  highest CESLV (the thesis's choice): team {cb}" + (" (the same team)" if cb == b else ""))
    for r, c in sorted(result.map_comparison.items()):
        s = c.stats
        ci = "undefined" if not (s.defined and math.isfinite(s.ci95_low)) else f"{s.ci95_low / 3600:.3f}-{s.ci95_high / 3600:.3f}"
        fin = f"{s.n_finished}/{s.n}" + ("" if s.all_finished else f" ({s.reasons_text()})")
        print(f"  map mode, team {r} ({' and '.join(c.why)}): mean {_h(s, s.mean)} h (95% CI {ci} h), finished {fin}")
    for n in result.notes:
        print(f"  note: {n}")
    return status


def _print_fidelity(result, out) -> None:
    """The map-fidelity table and the recommendation, first (nothing when the run has no map fidelity)."""
    import math

    fid, rec = result.fidelity, result.recommendation
    if not fid or rec is None:
        return

    def h(x):
        return f"{x / 3600:.3f}" if math.isfinite(x) else "undefined"

    print(f"  map fidelity (real paths: certified map-mode segments composed into each team's plan; "
          f"up to {result.options.fidelity_segments} segments per team):")
    print(f"  {'r':>3}  {'mean h':>8}  {'95% CI h':>15}  {'P(complete)':>11}  segments ok/blocked/unresolved")
    for r in sorted(fid):
        f = fid[r]
        c = f.segments.counts
        ci = "undefined" if not math.isfinite(f.ci95[0]) else f"{h(f.ci95[0])}-{h(f.ci95[1])}"
        mark = "  <- recommended" if r == rec.team else ""
        print(f"  {r:3d}  {h(f.mean):>8}  {ci:>15}  {f.p_complete:11.3g}  {c['ok']}/{c['blocked']}/{c['unresolved']}"
              + (" (stopped early)" if f.stopped else "") + mark)
    if rec.team is not None:
        f = fid[rec.team]
        tail = ""
        if rec.runner_up is not None:
            tail = (f"; runner-up team {rec.runner_up}, {h(rec.margin)} h slower (95% CI {h(rec.margin_low)} to "
                    f"{h(rec.margin_high)} h)")
        print(f"  RECOMMENDED: team {rec.team}, {h(f.mean)} h on real paths (95% CI {h(f.ci95[0])}-{h(f.ci95[1])} h), "
              f"P(complete) {f.p_complete:.3g} >= {rec.min_complete:g}{tail}; its design: "
              f"{out / 'designs' / f'team_{rec.team:02d}.toml'}")
    else:
        lk = rec.most_likely
        print(f"  no team reaches P(complete) >= {rec.min_complete:g} on real paths; the most likely to complete is "
              f"team {lk} (P(complete) {fid[lk].p_complete:.3g})")
    print(f"  {result.options.mode}-mode simulation and predictions (a), (b), beside it:")


#: Exit status of ``rovsim run`` when no replicate of any team finished (the results are still written).
NOTHING_FINISHED = 3


def _print_failures(result) -> int:
    """The terminal table of a run with failures: P(complete), completion among completed, samples."""
    from rovsim.analysis.best_team import best_teams

    print(f"  {'r':>3}  {'CESLV m/s':>9}  {'(b) h':>7}  {'P(complete)':>11}  {'mean h, completed':>17}  {'samples':>8}")
    for r in sorted(result.teams):
        t, rel = result.teams[r], result.teams[r].reliability
        mean = "–" if rel.time_mean != rel.time_mean else f"{rel.time_mean / 3600:.3f}"
        print(f"  {r:3d}  {t.ceslv:9.3f}  {t.predictions.plan.time / 3600:7.2f}  {100 * rel.p_complete:10.1f}%  "
              f"{mean:>17}  {rel.samples_mean:8.1f}")
    for key, b in best_teams(result.teams).items():
        if b is not None:
            print(f"  best team by {key.replace('_', ' ')}: {b['team']}")
    for n in result.notes:
        print(f"  note: {n}")
    return 0
