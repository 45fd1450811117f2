"""Monte Carlo traverses of one design on a mission's terrain, compared with ESLV.

Each replicate drives a straight leg of --distance, either through the thesis's
renewal process (--mode thesis: exactly the assumptions of Table 3.4 and App. D)
or across its own sampled terrain map (--mode map: real geometry, see
docs/simulator.md).  The summary gives the simulated ESLV (straight distance /
mean time) with its 95 % confidence interval next to the closed form
(Eq. 3.15), and per obstacle class (Table 3.3) the simulated encounters per
metre driven and delay per encounter next to Table 3.4.  ``--json`` prints one
object (``"schema": "rovsim.traverse_cli/1"``); values are SI.  A replicate that does
not finish (blocked, with the certificate's kind and corridor; unresolved; or a
diverging detour cascade) is counted with its reason and
left out of the statistics; when none finishes they are "undefined" and the command
exits with status 3.

With --traversability physics the cross/avoid limits are the pymunk side-view
limits (rovsim.physics.limits.physics_traversability, about 1 s per design, cached
with --cache) instead of the design's own h and L.
"""

from __future__ import annotations

HELP = "Monte Carlo traverses of a design (thesis or map mode): simulated vs analytic ESLV and per-class delays"


def _count(text: str, lo: int) -> int:
    from rovsim.cli._common import int_at_least

    return int_at_least(lo)(text)


def add_arguments(p) -> None:
    from rovsim.cli._common import add_design_argument, add_mission_arguments, add_seed_argument, length_type

    add_mission_arguments(p)
    add_design_argument(p)
    p.add_argument("--distance", type=length_type(), default=12000.0, metavar="LENGTH",
                   help="straight-line length of each leg, with unit (default 12km)")
    p.add_argument("--replicates", type=lambda s: _count(s, 1), default=100, metavar="N", help="number of replicates (default 100)")
    p.add_argument("--mode", choices=("thesis", "map"), default="thesis",
                   help="thesis: renewal process of the thesis (fast); map: sampled 2D terrain map, real detours (slower)")
    p.add_argument("--traversability", choices=("analytic", "physics"), default="analytic",
                   help="cross/avoid limits: the design's own h, L (analytic, default) or the pymunk side-view limits (physics)")
    p.add_argument("--cache", default=None, metavar="DIR", help="on-disk cache for the physics limits")
    add_planner_arguments(p)
    p.add_argument("--knowledge", choices=("full", "sensing"), default="full",
                   help="map mode: the robot knows the whole map (full) or only what came within --sensing-radius (sensing)")
    p.add_argument("--sensing-radius", type=length_type(), default=None, metavar="LENGTH",
                   help="map mode with --knowledge sensing: sensing radius, with unit (default 3m, a Mars rover's hazard cameras)")
    add_seed_argument(p, "root seed; replicate i uses SeedSequence(seed).spawn child i (default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")


def add_planner_arguments(p) -> None:
    """--corridor, --max-corridor, --on-blocked: the map-mode leg planner's options over the mission's ``[planner]``
    (also used by ``rovsim run``)."""
    from rovsim.cli._common import length_type

    p.add_argument("--corridor", type=length_type(), default=None, metavar="LENGTH",
                   help="map mode: half-width W of the corridor round each leg's line, with unit (default: the "
                        "mission's planner.corridor, 25m)")
    p.add_argument("--max-corridor", type=length_type(), default=None, metavar="LENGTH",
                   help="map mode: widest corridor half-width tried with --on-blocked widen, with unit (default: the "
                        "mission's planner.max_corridor, 100m)")
    p.add_argument("--on-blocked", choices=("widen", "fail"), default=None,
                   help="map mode: when no path is found within the corridor, widen it (doubling, up to --max-corridor) "
                        "or keep it (default: the mission's planner.on_blocked, widen)")


def planner_overrides(args) -> dict:
    """The planner options given on the command line, as ``PlannerOptions`` keyword arguments (SI)."""
    vals = {"corridor": args.corridor, "max_corridor": args.max_corridor, "on_blocked": args.on_blocked}
    return {k: v for k, v in vals.items() if v is not None}


def planner_options_from_args(args, mission):
    """The map-mode ``PlannerOptions`` of ``rovsim traverse``: the mission's ``[planner]`` section, overridden
    by --corridor, --max-corridor, --on-blocked and --knowledge/--sensing-radius.

    Raises
    ------
    rovsim.errors.RovsimError
        Naming the options when they do not fit together or with the mission (a corridor wider than the
        widest one).
    """
    from rovsim.errors import RovsimError
    from rovsim.sim.leg_params import TraverseError
    from rovsim.sim.map.path_planner import DEFAULT_SENSING_RADIUS, PlannerOptions

    opts = planner_overrides(args)
    if args.knowledge == "sensing":
        opts["sensing_radius"] = args.sensing_radius or DEFAULT_SENSING_RADIUS
    try:
        return PlannerOptions.from_mission(mission, **opts)
    except TraverseError as exc:
        given = " ".join(f"--{k.replace('_', '-')} {v!r}" for k, v in planner_overrides(args).items())
        where = f" ({given}, over mission {mission.name}'s [planner] section)" if given else ""
        raise RovsimError(f"rovsim traverse: {exc}{where}") from None


def _finite(x):
    """x as a float, or None when it is None or not finite (an undefined statistic)."""
    import math

    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def summarize(batch, ref) -> dict:
    """The comparison printed by the command, as a dict (also the --json body).

    Statistics over no finished replicate are undefined: ``None`` here (``null`` in JSON), never 0.
    ``unfinished_reasons`` counts the replicates that did not finish by status.
    """
    from rovsim.model.eslv import CLASSES
    from rovsim.sim.traverse_results import z_score

    est = batch.eslv()
    n_ok = int(est.get("n") or 0)
    statuses = [str(v) for v in batch.status]
    reasons = {}
    for v in statuses:
        if v != "ok":
            reasons[v] = reasons.get(v, 0) + 1
    defined = n_ok > 0
    pc = batch.per_class() if defined else {}
    classes = {}
    for c in CLASSES:
        e = pc.get(c) or {}
        N, N_se = e.get("N") or (None, None)
        T, T_se = e.get("T_hat") or (None, None)
        N, N_se, T, T_se = (_finite(v) for v in (N, N_se, T, T_se))
        classes[c] = {
            "N_per_m": N, "N_se": N_se, "N_table_3_4": ref.N[c],
            "N_z": z_score(N, ref.N[c], N_se),
            "T_hat_s": T, "T_hat_se": T_se, "T_hat_table_3_4": ref.T_hat[c],
            "T_hat_z": z_score(T, ref.T_hat[c], T_se),
            "count_mean": _finite(e.get("count_mean")),
        }
    eslv = _finite(est.get("eslv")) if defined else None
    lo, hi = (_finite(est.get("lo")), _finite(est.get("hi"))) if defined else (None, None)
    se = _finite(est.get("se")) if defined else None
    z = z_score(eslv, ref.eslv, se)
    return {
        "eslv_sim_m_s": eslv, "eslv_ci95_m_s": [lo, hi], "eslv_se_m_s": se,
        "eslv_analytic_m_s": ref.eslv, "eslv_z": z, "n_ok": n_ok, "n_not_ok": len(statuses) - n_ok,
        "unfinished_reasons": reasons,
        "K_c": ref.K_c, "K_m": ref.K_m, "analytic_finite": ref.finite, "classes": classes,
    }


def _g(x, spec=".5g") -> str:
    return "undefined" if x is None else format(x, spec)


#: Exit status when no replicate finished (the summary says why).
NOTHING_FINISHED = 3


def run(args) -> int:
    import sys

    from rovsim.report.designs import resolve_design
    from rovsim.runtime.progress import progress_bar
    from rovsim.sim import traverse as tv
    from rovsim.sim.traversability import Traversability
    from rovsim.cli._common import load_mission_from_args, print_json

    mission = load_mission_from_args(args)
    choice = resolve_design(args.design)
    design = choice.design
    if args.traversability == "physics":
        from rovsim.physics.limits import physics_traversability

        trav = physics_traversability(design, mission, cache_dir=args.cache)
    else:
        trav = Traversability.analytic(design)
    planner = planner_options_from_args(args, mission)  # checked in either mode; thesis mode plans no legs
    kw = {"planner": planner} if args.mode == "map" else {}
    sim = tv.simulate_thesis if args.mode == "thesis" else tv.simulate_map
    # rovsim's own bar (a sensible width when the terminal reports none), fed replicate by replicate
    with progress_bar(args.replicates, desc=f"{args.mode} traverse", quiet=args.quiet or args.json) as bar:
        batch = sim(design, mission, args.distance, args.replicates, rng=args.seed, traversability=trav, progress=False,
                    on_result=lambda i, r: bar.update(1), **kw)
    ref = tv.analytic_reference(design, mission, trav)
    s = summarize(batch, ref)
    if args.json:
        out = {"schema": "rovsim.traverse_cli/1", "mission": mission.name, "design": design.to_dict(),
               "design_source": choice.source, "mode": args.mode,
               "seed": args.seed, "distance_m": args.distance, "replicates": args.replicates,
               "traversability": trav.to_dict(), "comparison": s, "batch": batch.to_dict()}
        print_json(out)
        return 0 if s["n_ok"] else NOTHING_FINISHED
    print(f"mission {mission.name}  design {choice.source}  mode {args.mode}  traversability {trav.source}")
    reasons = ", ".join(f"{v} {k}" for k, v in sorted(s["unfinished_reasons"].items(), key=lambda kv: (-kv[1], kv[0])))
    print(f"  {args.replicates} replicates of a {args.distance:g} m leg, seed {args.seed}; {s['n_ok']} finished"
          + (f", {s['n_not_ok']} did not finish ({reasons}): left out of the statistics" if s["n_not_ok"] else ""))
    print(f"  limits: theta_up {trav.theta_up:.4f} rad, theta_dn {trav.theta_dn:.4f} rad, bump {trav.rock_or_bump_limit:.4f} m,"
          f" ditch {trav.ditch_limit:.4f} m;  v = {batch.nominal_velocity:.4f} m/s")
    lo, hi = s["eslv_ci95_m_s"]
    zs = "" if s["eslv_z"] is None else f"   (sim - analytic) / SE = {s['eslv_z']:+.2f}"
    an = f"{s['eslv_analytic_m_s']:.5f} m/s" if s["analytic_finite"] else "undefined (K_m >= 1)"
    if s["eslv_sim_m_s"] is None:
        print(f"  ESLV simulated undefined (no replicate finished)   analytic {an}")
    else:
        ci = "undefined" if lo is None or hi is None else f"[{lo:.5f}, {hi:.5f}]"
        print(f"  ESLV simulated {s['eslv_sim_m_s']:.5f} m/s  95% CI {ci}   analytic {an}{zs}")
    print(f"  K_c {s['K_c']:.4f}   K_m {s['K_m']:.4f}" + ("" if s["analytic_finite"] else "   (K_m >= 1: no finite analytic ESLV)"))
    print("  class   N sim [1/m]  +- SE       Table 3.4   | T_hat sim [s]  +- SE       Table 3.4   | mean count")
    for c, e in s["classes"].items():
        print(f"  {c:5s} {_g(e['N_per_m']):>11} {_g(e['N_se'], '.2g'):>10} {e['N_table_3_4']:11.5g}   | {_g(e['T_hat_s']):>11}"
              f" {_g(e['T_hat_se'], '.2g'):>10} {e['T_hat_table_3_4']:11.5g}   | {_g(e['count_mean'], '.4g')}")
    if not s["n_ok"]:
        print(f"rovsim traverse: no replicate finished ({reasons}); the simulated statistics are undefined", file=sys.stderr)
        return NOTHING_FINISHED
    return 0
