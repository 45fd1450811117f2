"""Plan a team's mission: each robot's stops, planned distance and predicted finish.

Stops are printed in the mission-file syntax ``path:first-last[:samples]``
(0-based; ``[:samples]`` only when a stop takes part of a site's samples), so a
printed plan can be pasted into a ``[[plans]]`` table.  The ESLV comes from
``--eslv`` or from evaluating ``--design`` on the mission; the design used is
always printed.  ``--design RESULTS_DIR:TEAM`` (e.g. out/mars:16) takes a run's
optimal design for that team and makes TEAM the default ``--team``; with
``--design RESULTS_DIR`` the design of ``--team`` in that run is used.  Without
``--design`` or ``--eslv`` the thesis's Table 4.3 design (thesis-table-4.3) is
used, and the output says so.  The default planner is the one ``rovsim run``
simulates (makespan).  Predictions: (a) total distance / CESLV + sampling / r, with the
plan's distance and with the sum of the path lengths; (b) the last robot's
planned distance / ESLV + sampling (docs/planning.md).  ``--json`` prints one
object: the plan (schema rovsim.plan/1, with finish times) and the predictions.
"""

from __future__ import annotations

HELP = "plan a team's mission (natural, makespan or explicit plan) and predict its completion time"


def add_arguments(p) -> None:
    from rovsim.cli._common import DESIGN_HELP, add_mission_arguments, add_seed_argument, add_team_argument

    add_mission_arguments(p)
    add_team_argument(p, "team size r >= 1 (default: the team of a --design RESULTS_DIR:TEAM reference; else required)")
    p.add_argument("--planner", choices=("makespan", "natural", "explicit"), default="makespan",
                   help="makespan-minimising (default, as rovsim run), the natural plans of thesis §4.2, "
                        "or the mission file's [[plans]]")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--eslv", type=float, metavar="V", help="ESLV of every robot [m/s]")
    g.add_argument("--design", metavar="DESIGN", default=None,
                   help="design whose ESLV is used: " + DESIGN_HELP + "; default thesis-table-4.3")
    add_seed_argument(p, "seed of the makespan planner's perturbations, the same stream as rovsim run --seed uses for "
                         "this team (default 0)")
    p.add_argument("--return-to-start", action="store_true", help="robots drive back to the start at the end")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")


def run(args) -> int:
    from rovsim.model.evaluation import evaluate
    from rovsim.planning.plan import format_stops, make_plan
    from rovsim.runtime.seeds import planner_seed
    from rovsim.planning.predict import predict
    from rovsim.report.designs import resolve_design
    from rovsim.io.mission import MissionError
    from rovsim.cli._common import load_mission_from_args, print_json

    mission = load_mission_from_args(args)
    team = args.team
    design = None
    if args.eslv is not None:
        eslv, source = args.eslv, "--eslv"
    else:
        choice = resolve_design(args.design or "thesis-table-4.3", team=team)
        if team is None:
            team = choice.team
        design = choice.design
        ev = evaluate(design, mission)  # ESLV does not depend on the team size
        eslv = ev.eslv
        source = choice.source + ("" if args.design else " (the default: no --design given)")
    if team is None:
        raise MissionError("rovsim plan", [("--team", "missing: give --team N, or --design RESULTS_DIR:TEAM "
                                                      "(e.g. out/mars:16) to plan a run's team")])
    opts = {"return_to_start": args.return_to_start}
    plan = make_plan(mission, team, eslv, args.planner, rng=planner_seed(args.seed, team), **opts)
    pred = predict(plan, eslv)
    if args.json:
        print_json({"schema": "rovsim.plan-command/1", "mission": mission.name, "eslv_m_s": eslv, "eslv_source": source,
                    "design": None if design is None else design.to_dict(),
                    "plan": plan.to_dict(eslv), "predictions": pred.to_dict()})
        return 0
    fin = plan.finish_times(eslv)
    print(f"mission {mission.name}  team {plan.team}  planner {plan.planner} ({plan.variant})  "
          f"return to start: {'yes' if plan.return_to_start else 'no'}")
    print(f"  ESLV {eslv:.4f} m/s from {source}")
    print(f"  {'robot':>5}  {'distance km':>11}  {'samples':>7}  {'finish h':>8}  stops")
    for r, t in zip(plan.robots, fin):
        print(f"  {r.robot:5d}  {r.distance / 1000:11.3f}  {r.n_samples:7d}  {t / 3600:8.3f}  {' '.join(format_stops(r.stops)) or '(idle)'}")
    b, a, a2 = pred.plan, pred.ceslv_plan, pred.ceslv_paths
    print(f"  total distance {plan.total_distance / 1000:.3f} km; sampling {plan.total_sampling_time / 3600:.3f} h in all")
    print(f"  (b) plan-aware prediction: {b.time / 3600:.3f} h (robot {b.critical_robot} finishes last)")
    print(f"  (a) CESLV prediction, plan distance:  {a.time / 3600:.3f} h  (CESLV {a.ceslv:.4f} m/s, {a.distance / 1000:.3f} km)")
    print(f"  (a) CESLV prediction, path lengths:   {a2.time / 3600:.3f} h  ({a2.distance / 1000:.3f} km)")
    return 0
