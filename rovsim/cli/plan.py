"""Plan a team's mission: each robot's stops, planned distance and predicted finish.

Stops are printed in the mission-file syntax ``path:first-last[:samples]``
(0-based; ``[:samples]`` only when a stop takes part of a site's samples), so a
printed plan can be pasted into a ``[[plans]]`` table.  The ESLV comes from
``--eslv`` or from evaluating ``--design`` (default thesis-table-4.3) on the
mission.  Predictions: (a) total distance / CESLV + sampling / r, with the
plan's distance and with the sum of the path lengths; (b) the last robot's
planned distance / ESLV + sampling (docs/planning.md).  ``--json`` prints one
object: the plan (schema rovsim.plan/1, with finish times) and the predictions.
"""

from __future__ import annotations

HELP = "plan a team's mission (natural, makespan or explicit plan) and predict its completion time"


def add_arguments(p) -> None:
    from rovsim.cli._common import add_mission_arguments

    add_mission_arguments(p)
    p.add_argument("--team", type=int, required=True, metavar="R", help="team size r >= 1")
    p.add_argument("--planner", choices=("natural", "makespan", "explicit"), default="natural",
                   help="natural plans of thesis §4.2, makespan-minimising, or the mission file's [[plans]] (default natural)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--eslv", type=float, metavar="V", help="ESLV of every robot [m/s]")
    g.add_argument("--design", metavar="FILE_OR_NAME", default=None,
                   help="design whose ESLV is used (default thesis-table-4.3)")
    p.add_argument("--seed", type=int, default=0, help="seed of the makespan planner's perturbations, the same stream as rovsim run --seed uses for this team (default 0)")
    p.add_argument("--return-to-start", action="store_true", help="robots drive back to the start at the end")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")


def run(args) -> int:
    from rovsim.model.evaluation import evaluate
    from rovsim.planning.plan import format_stops, make_plan
    from rovsim.runtime.seeds import planner_seed
    from rovsim.planning.predict import predict
    from rovsim.model.robot import named_design
    from rovsim.cli._common import load_mission_from_args, print_json

    mission = load_mission_from_args(args)
    if args.eslv is not None:
        eslv, source = args.eslv, "--eslv"
    else:
        name = args.design or "thesis-table-4.3"
        ev = evaluate(named_design(name), mission)  # ESLV does not depend on the team size
        eslv, source = ev.eslv, f"design {name}"
    opts = {"return_to_start": args.return_to_start}
    plan = make_plan(mission, args.team, eslv, args.planner, rng=planner_seed(args.seed, args.team), **opts)
    pred = predict(plan, eslv)
    if args.json:
        print_json({"schema": "rovsim.plan-command/1", "mission": mission.name, "eslv_m_s": eslv, "eslv_source": source,
                    "plan": plan.to_dict(eslv), "predictions": pred.to_dict()})
        return 0
    fin = plan.finish_times(eslv)
    print(f"mission {mission.name}  team {plan.team}  planner {plan.planner} ({plan.variant})  "
          f"ESLV {eslv:.4f} m/s ({source})  return to start: {'yes' if plan.return_to_start else 'no'}")
    print(f"  {'robot':>5}  {'distance km':>11}  {'samples':>7}  {'finish h':>8}  stops")
    for r, t in zip(plan.robots, fin):
        print(f"  {r.robot:5d}  {r.distance / 1000:11.3f}  {r.n_samples:7d}  {t / 3600:8.3f}  {' '.join(format_stops(r.stops)) or '(idle)'}")
    b, a, a2 = pred.plan, pred.ceslv_plan, pred.ceslv_paths
    print(f"  total distance {plan.total_distance / 1000:.3f} km; sampling {plan.total_sampling_time / 3600:.3f} h in all")
    print(f"  (b) plan-aware prediction: {b.time / 3600:.3f} h (robot {b.critical_robot} finishes last)")
    print(f"  (a) CESLV prediction, plan distance:  {a.time / 3600:.3f} h  (CESLV {a.ceslv:.4f} m/s, {a.distance / 1000:.3f} km)")
    print(f"  (a) CESLV prediction, path lengths:   {a2.time / 3600:.3f} h  ({a2.distance / 1000:.3f} km)")
    return 0
