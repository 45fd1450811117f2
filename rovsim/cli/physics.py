"""Contact physics (pymunk side view): the largest bump, rock and ditch a design
crosses, found by bisection, next to the thesis's quasi-static App. B limits.

``--calibrate-delays`` measures the crossing delay against obstacle size and
prints the ``--set delays.t_star_bump=... --set delays.t_star_ditch=...``
values that make the mission's t* (Eq. 3.2) physics-based, for the limits
named by ``--calibrate-for`` (the engine divides by its own y*).  ``--json`` prints
one JSON object; values are SI.  See docs/physics.md."""

from __future__ import annotations

HELP = "pymunk side-view crossing limits of a design (bump, rock, ditch) and physics-based t* calibration"

_SHAPES = ("bump", "rock", "ditch")


def _speed(text):
    import argparse

    if text in ("nominal", "creep"):
        return text
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected 'nominal', 'creep' or a speed in m/s") from None
    if not v > 0 or v != v or v == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r}: a speed must be finite and > 0 m/s")
    return v


def add_arguments(p) -> None:
    from rovsim.cli._common import add_design_argument, add_mission_arguments, length_type

    add_mission_arguments(p)
    add_design_argument(p)
    p.add_argument("--shape", choices=_SHAPES + ("all",), default="all", help="obstacle shape to bisect (default all)")
    p.add_argument("--speed", type=_speed, default="nominal", metavar="nominal|creep|M_S",
                   help="approach speed: the design's nominal v = 2(2h+L), creep (0.01 m/s), or a value in m/s")
    p.add_argument("--torque-cap", type=float, default=None, metavar="N_M",
                   help="motor torque cap per axle [N m] (default: the traction torque r F_thrust(W); inf = unlimited)")
    p.add_argument("--mu", type=float, default=None, metavar="MU", help="wheel-obstacle friction (default: the mission's)")
    p.add_argument("--ditch-depth", type=length_type(), default=None, metavar="LENGTH",
                   help="finite ditch depth with its unit, e.g. 30cm (default: infinitely deep)")
    p.add_argument("--dt", type=float, default=None, metavar="S", help="time step [s] (default 1/240, at most 1/120)")
    p.add_argument("--tol", type=length_type(), default=1e-3, metavar="LENGTH", help="bisection tolerance with its unit (default 1mm)")
    p.add_argument("--cache", default=None, metavar="DIR", help="on-disk cache directory for the limits")
    p.add_argument("--calibrate-delays", action="store_true", help="measure delays vs size and print the t* --set values")
    p.add_argument("--calibrate-for", choices=("analytic", "physics"), default="analytic",
                   help="the --traversability the calibrated t* will be used with, whose limits are the y* of Eq. (3.2): "
                        "analytic (the design's h, L; default) or physics (the pymunk rock and ditch limits)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("--quiet", action="store_true", help="no progress bar (none is drawn when stderr is not a terminal)")


def run(args) -> int:
    import math

    from rovsim.runtime.progress import progress_bar
    from rovsim.report.designs import resolve_design
    from rovsim.physics import limits as lm
    from rovsim.physics.physics import PhysicsSettings
    from rovsim.physics.statics import app_b_limits
    from rovsim.cli._common import load_mission_from_args, print_json

    mission = load_mission_from_args(args)
    choice = resolve_design(args.design)
    design = choice.design
    kw = {"speed": args.speed}
    if args.torque_cap is not None:
        kw["torque_cap"] = args.torque_cap
    if args.mu is not None:
        kw["obstacle_friction"] = args.mu
    if args.ditch_depth is not None:
        kw["ditch_depth"] = args.ditch_depth
    if args.dt is not None:
        kw["dt"] = args.dt
    settings = PhysicsSettings.from_kwargs(**kw)
    shapes = _SHAPES if args.shape == "all" else (args.shape,)
    from rovsim.physics.delays import DEFAULT_FRACTIONS, calibrate_delays

    n_cal = 2 * len(DEFAULT_FRACTIONS) if args.calibrate_delays else 0
    with progress_bar(len(shapes) + n_cal, desc="physics", unit="step", quiet=args.quiet) as bar:
        limits = {}
        for sh in shapes:
            limits[sh] = lm.crossing_limit(design, mission, sh, tol=args.tol, settings=settings, cache_dir=args.cache)
            bar.update(1)
        cal = None
        if args.calibrate_delays:
            target = "analytic"
            if args.calibrate_for == "physics":
                target = lm.physics_traversability(design, mission, tol=args.tol, cache_dir=args.cache, settings=settings)
            cal = calibrate_delays(design, mission, settings=settings, fractions=DEFAULT_FRACTIONS, traversability=target,
                                   progress=lambda: bar.update(1))
    ref = app_b_limits(design, mission)
    if args.json:
        out = {
            "schema": "rovsim.physics/1",
            "design": design.to_dict(),
            "settings": settings.to_dict(),
            "limits": {sh: r.to_dict() for sh, r in limits.items()},
            "app_b": ref.to_dict(),
            "geometric": {"bump_m": float(design.d_w), "ditch_m": float(design.d_w)},
        }
        if cal is not None:
            out["delays"] = cal.to_dict()
        print_json(out)
        return 0
    speed = next(iter(limits.values())).speed
    print(f"mission {mission.name}  design {choice.source}  approach speed {speed:.4g} m/s  (pymunk side view)")
    what = {"bump": "bump height", "rock": "rock diameter", "ditch": "ditch length"}
    for sh, r in limits.items():
        extra = "" if r.bounded else "  (no failure found: lower bound)"
        print(f"  {what[sh]:14s} limit {r.limit:.4f} m   bracket [{r.lo:.4f}, {r.hi:.4f}] m, above it: {r.hi_outcome}{extra}")
    print(f"  quasi-static App. B:   h* {ref.h_star:.4f} m ({ref.h_binding}),  L* {ref.L_star:.4f} m ({ref.L_binding})")
    print(f"  geometric limits:      h <= d_w = {design.d_w:.4f} m,  L < d_w = {design.d_w:.4f} m")
    print(f"  design's own limits:   h {design.h:.4f} m,  L {design.L:.4f} m")
    if cal is not None:
        for c in (cal.bump, cal.ditch):
            lin = f"r2 {c.r2:.3f}, power-law exponent {c.exponent:.2f}" if math.isfinite(c.exponent) else f"r2 {c.r2:.3f}"
            print(f"  {c.shape} delays: t* = {c.t_star:.4g} s at y* = {c.y_star:.4f} m ({c.slope:.4g} s/m; measured at y*: {c.t_star_measured:.4g} s;"
                  f" {lin}; {c.n_crossed}/{len(c.sizes)} crossed)")
        print(f"  use with --traversability {cal.target}:  " + " ".join(f'--set "{o}"' for o in cal.overrides()))
    return 0
