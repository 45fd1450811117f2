"""Evaluate one design on a mission: every Table 3.2 margin, subsystem mass, the
eight N·T̂ terms, K_c, K_m, ESLV and CESLV.  ``--json`` prints one JSON object
(schema: README, 'Evaluation JSON schema'); values are SI."""

from __future__ import annotations

HELP = "evaluate one robot design on a mission (margins, masses, ESLV, CESLV)"


def add_arguments(p) -> None:
    from rovsim.cli._common import add_design_argument, add_mission_arguments, add_team_argument

    add_mission_arguments(p)
    add_design_argument(p)
    add_team_argument(p, "team size r for CESLV and the mass constraint (default: the team of a result reference, else 1)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")


def run(args) -> int:
    from rovsim.model import evaluation as ev
    from rovsim.report.designs import resolve_design
    from rovsim.io.units import DEG, LBM
    from rovsim.cli._common import load_mission_from_args, print_json

    mission = load_mission_from_args(args)
    choice = resolve_design(args.design, team=args.team)
    design = choice.design
    team = args.team if args.team is not None else (choice.team or 1)
    e = ev.evaluate(design, mission, team=team)
    if args.json:
        print_json(e.to_dict())
        return 0
    print(f"mission {mission.name}  design {choice.source}  team {e.team}")
    if not e.feasible:
        # the verdict first: the speeds below describe a design that breaks these constraints
        print(f"  INFEASIBLE for a team of {e.team}: violates {', '.join(e.violated)} "
              "(the speeds below are those of a design that cannot be built or driven as specified)")
    print(f"  nominal velocity {e.nominal_velocity:.4f} m/s   ESLV {e.eslv:.4f} m/s   CESLV {e.ceslv:.4f} m/s"
          + ("" if e.eslv_finite else "   (K_m >= 1: no finite ESLV)"))
    print(f"  K_c {e.K_c['total']:.4f} (" + ", ".join(f"{k} {v:.4f}" for k, v in e.K_c.items() if k != 'total') + ")")
    print(f"  K_m {e.K_m['total']:.4f} (" + ", ".join(f"{k} {v:.4f}" for k, v in e.K_m.items() if k != 'total') + ")")
    print("  masses: " + ", ".join(f"{k} {v:.3f} kg ({v / LBM:.2f} lb)" for k, v in e.masses.items() if k in ev.MASS_KEYS + ("robot",)))
    print(f"  team mass {e.team_mass:.2f} kg of budget {mission.budget.mass_budget:.2f} kg;  drive power {e.drive_power:.2f} W")
    print(f"  feasible: {e.feasible}   active: {', '.join(e.active) or '-'}   violated: {', '.join(e.violated) or '-'}")
    print("  margins (<= 0 satisfied):")
    for name in ev.CONSTRAINTS:
        unit = ev.CONSTRAINT_UNITS[name]
        val = e.margins[name]
        extra = f" ({val / DEG:+.3f} deg)" if unit == "rad" else ""
        print(f"    {name:26s} {val:+.6g} {unit}{extra}")
    return 0
