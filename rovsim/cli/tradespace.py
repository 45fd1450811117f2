"""Optimise the robot design for every team size (thesis §3.3 strategy (a)), run strategy (b),
and report CESLV, ESLV, the design, the masses and the active constraints of each team size.

With ``--out DIR`` it writes DIR/tradespace.json (schema rovsim.tradespace/1,
docs/optimizer.md), DIR/tradespace.csv, figures like the thesis's Figs. 4.4,
4.5 and 4.6, and every optimal design as DIR/designs/team_XX.toml (use it with
--design DIR:XX).  ``--json`` prints the JSON document instead of the table.
A team size with no feasible design is listed with the constraints that block
it; if no team size is feasible the command exits with status 2."""

from __future__ import annotations

HELP = "optimise the design for every team size: CESLV tradespace (CSV, JSON, figures)"


def add_arguments(p) -> None:
    from rovsim.cli._common import add_mission_arguments

    add_mission_arguments(p)
    add_study_arguments(p)
    p.add_argument("--no-strategy-b", action="store_true", help="skip strategy (b) of §3.3 (mass-efficient robot, two nearest team sizes)")


def add_study_arguments(p) -> None:
    """--teams, --starts, --seed, --out, --json, --quiet (shared with the sensitivity command)."""
    p.add_argument("--teams", default=None, metavar="SIZES", help="team sizes, e.g. 1-20 or 8,11,12 (default: the mission's budget.team_sizes)")
    p.add_argument("--starts", type=int, default=16, metavar="N", help="seeded Sobol starts per team size (default 16)")
    from rovsim.cli._common import add_seed_argument

    add_seed_argument(p, "seed of the starts (default 0)")
    p.add_argument("--out", default=None, metavar="DIR", help="write JSON, CSV and figures into DIR")
    p.add_argument("--json", action="store_true", help="print the JSON document instead of a table")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def check_study_arguments(args):
    from rovsim.io.mission import MissionError
    from rovsim.optimize.tradespace import parse_teams

    problems = []
    if args.starts < 1:
        problems.append(("--starts", f"{args.starts} must be an integer >= 1"))
    if args.seed < 0:
        problems.append(("--seed", f"{args.seed} must be an integer >= 0"))
    if problems:
        raise MissionError("rovsim", problems)
    return None if args.teams is None else parse_teams(args.teams)


def progress_for(args, desc):
    from rovsim.runtime.progress import progress_bar

    return progress_bar(0, desc=desc, unit="start", quiet=args.quiet)


def print_table(ts, file=None) -> None:
    import sys

    from rovsim.io.units import DEG

    out = file or sys.stdout
    m = ts.mission
    print(f"mission {m.name}: budget {m.budget.mass_budget:.2f} kg, {ts.starts} starts per team size, seed {ts.seed}, "
          f"{ts.n_evaluations} designs evaluated in {ts.elapsed_s:.1f} s", file=out)
    print(f"{'r':>3} {'CESLV':>8} {'ESLV':>7} {'B':>6} {'d_w':>6} {'d_w/B':>6} {'th_up':>6} {'th_dn':>6} {'h':>6} {'L':>6} "
          f"{'robot':>7} {'team':>7} {'cover':>6}  active constraints / blocking", file=out)
    print(f"{'':>3} {'m/s':>8} {'m/s':>7} {'m':>6} {'m':>6} {'-':>6} {'deg':>6} {'deg':>6} {'m':>6} {'m':>6} {'kg':>7} {'kg':>7} {'-':>6}", file=out)
    for r, t in ts.teams.items():
        if not t.feasible:
            print(f"{r:>3} {'infeasible':>8}  blocking: {', '.join(t.blocking) or '-'}", file=out)
            continue
        d, e = t.design, t.evaluation
        print(f"{r:>3} {e.ceslv:8.4f} {e.eslv:7.4f} {d.B:6.3f} {d.d_w:6.3f} {d.d_w / d.B:6.3f} {d.theta_up / DEG:6.1f} "
              f"{d.theta_dn / DEG:6.1f} {d.h:6.3f} {d.L:6.3f} {e.masses['robot']:7.2f} {e.team_mass:7.1f} {e.covering['total']:6.3f}  {', '.join(e.active) or '-'}",
              file=out)
    b = ts.best
    if b is not None:
        print(f"best (strategy a): {b.team} robots, CESLV {b.ceslv:.4f} m/s", file=out)
    sb = ts.strategy_b
    if sb is not None:
        if sb.best_team is None:
            print("strategy (b): no feasible mass-efficient design", file=out)
        else:
            agree = ts.strategies_agree()
            print(f"strategy (b): ESLV/mass optimum gives m_budget/m_robot = {sb.team_real:.2f}; best of "
                  f"{sorted(sb.candidates)} is {sb.best_team} robots, CESLV {sb.best.ceslv:.4f} m/s; "
                  f"{ {True: 'agrees', False: 'disagrees', None: 'not comparable (outside the swept team sizes)'}[agree]} "
                  "with strategy (a)", file=out)


def run(args) -> int:
    from rovsim.optimize.design import InfeasibleError
    from rovsim.report.tradespace import write_tradespace_figures
    from rovsim.optimize.tradespace import run_tradespace
    from rovsim.cli._common import load_mission_from_args, print_json

    teams = check_study_arguments(args)
    mission = load_mission_from_args(args)
    with progress_for(args, "tradespace") as bar:
        ts = run_tradespace(mission, teams, starts=args.starts, seed=args.seed, progress=bar,
                            strategy_b=not args.no_strategy_b)
    if args.out:
        from rovsim.report.designs import write_design_files

        paths = ts.write(args.out)
        figs = write_tradespace_figures(ts, args.out)
        designs = write_design_files(ts.to_dict()["teams"], args.out)
    if args.json:
        print_json(ts.to_dict())
    else:
        print_table(ts)
        if args.out:
            print(f"wrote {paths['json']}, {paths['csv']}, {len(figs)} figures and {len(designs)} design files "
                  f"(designs/team_XX.toml) in {args.out}")
    if ts.best is None:
        lines = [t.message for t in ts.teams.values()]
        raise InfeasibleError("no team size has a feasible design:\n  " + "\n  ".join(lines))
    return 0
