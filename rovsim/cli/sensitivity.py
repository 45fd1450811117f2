"""Sensitivity of the optimal team to mission parameters (thesis §4.3, Fig. 4.7).

One at a time: the tradespace is re-optimised with each --param changed by each
of --steps percent (default: the thesis's mass budget, slope standard deviation
and bump parameters, by -25, -10, +10 and +25 %).  Global: Sobol indices
(Saltelli 2010, scipy.stats.sobol_indices) of the optimal CESLV and the optimal
team size to every terrain and soil parameter, each uniform within
±--global-spread of its nominal value; --global-samples 0 skips it.

With --out DIR it writes sensitivity_oat.{csv,json}, sensitivity_global.{csv,json},
fig_4_7_sensitivity.png and sensitivity_global.png, and keeps every finished
tradespace and chunk under DIR/cache so that a rerun resumes."""

from __future__ import annotations

HELP = "Fig. 4.7 one-at-a-time study and global Sobol sensitivity of the optimal team"


def add_arguments(p) -> None:
    from rovsim.optimize.sensitivity import FIG_4_7_PARAMS, FIG_4_7_STEPS
    from rovsim.cli._common import add_mission_arguments
    from rovsim.cli.tradespace import add_study_arguments

    import re

    # Let "--steps -25,-10,10,25" read the list as a value, not an option:
    # argparse only treats strings matching this pattern as negative numbers.
    p._negative_number_matcher = re.compile(r"^-\d*\.?\d+(?:[eE][-+]?\d+)?(?:,\s*[-+]?\d*\.?\d+(?:[eE][-+]?\d+)?)*$")
    add_mission_arguments(p)
    p.add_argument("--param", default=",".join(FIG_4_7_PARAMS), metavar="NAMES",
                   help=f"comma-separated parameters (default {','.join(FIG_4_7_PARAMS)}); short names or SECTION.FIELD")
    p.add_argument("--steps", default=",".join(f"{s:g}" for s in FIG_4_7_STEPS), metavar="PERCENTS",
                   help="comma-separated relative changes in percent (default -25,-10,10,25)")
    add_study_arguments(p)
    p.add_argument("--global-samples", type=int, default=32, metavar="N",
                   help="base sample size N of the Sobol study (power of 2; N*(d+2) sets; 0 skips it; default 32)")
    p.add_argument("--global-params", default=None, metavar="NAMES", help="parameters of the global study (default: every terrain and soil parameter)")
    p.add_argument("--global-spread", type=float, default=25.0, metavar="PERCENT", help="half-width of the uniform ranges (default 25 %%)")


def _split(text, what):
    from rovsim.io.mission import MissionError

    items = [t.strip() for t in str(text).split(",") if t.strip()]
    if not items:
        raise MissionError(what, [(str(text), "give a comma-separated list")])
    return items


def _steps(text):
    from rovsim.io.mission import MissionError

    out = []
    for t in _split(text, "--steps"):
        try:
            v = float(t)
        except ValueError:
            raise MissionError("--steps", [(t, "not a number; give percentages like -25,-10,10,25")]) from None
        if not -100.0 < v < 1000.0 or v == 0:
            raise MissionError("--steps", [(t, "must be a non-zero percentage in (-100, 1000)")])
        out.append(v)
    return out


def run(args) -> int:
    from pathlib import Path

    from rovsim.report import tradespace as rep
    from rovsim.optimize import sensitivity as sa
    from rovsim.io.mission import MissionError
    from rovsim.cli._common import load_mission_from_args, print_json
    from rovsim.cli.tradespace import check_study_arguments, progress_for

    teams = check_study_arguments(args)
    params = _split(args.param, "--param")
    for p in params:
        sa.resolve_param(p)
    steps = _steps(args.steps)
    gparams = sa.GLOBAL_PARAMS if args.global_params is None else tuple(_split(args.global_params, "--global-params"))
    n = args.global_samples
    if n and (n < 2 or n & (n - 1)):
        raise MissionError("--global-samples", [(str(n), "must be 0 or a power of 2 >= 2")])
    mission = load_mission_from_args(args)
    cache = None if args.out is None else Path(args.out) / "cache"
    with progress_for(args, "sensitivity") as bar:
        oat = sa.one_at_a_time(mission, params, steps, teams=teams, starts=args.starts, seed=args.seed, progress=bar,
                               cache_dir=None if cache is None else cache / "oat")
        gsa = None
        if n:
            gsa = sa.global_sensitivity(mission, gparams, spread=args.global_spread / 100.0, n=n, baseline=oat.baseline,
                                        seed=args.seed, progress=bar, cache_dir=None if cache is None else cache / "global")
    if args.out:
        oat.write(args.out)
        rep.save(rep.figure_sensitivity(oat), Path(args.out) / "fig_4_7_sensitivity.png")
        if gsa is not None:
            gsa.write(args.out)
            rep.save(rep.figure_global(gsa), Path(args.out) / "sensitivity_global.png")
    if args.json:
        print_json({"one_at_a_time": oat.to_dict(), "global": None if gsa is None else gsa.to_dict()})
        return 0
    print(f"{'parameter':>16} {'step':>7} {'value (SI)':>12} {'best r':>6} {'CESLV m/s':>10} {'shift':>6} {'dCESLV %':>9}")
    for row in oat.rows():
        val = "" if row["value_si"] == "" else f"{row['value_si']:.5g}"
        c = "-" if row["best_ceslv_m_s"] is None else f"{row['best_ceslv_m_s']:.4f}"
        dc = "-" if row["ceslv_change_percent"] is None else f"{row['ceslv_change_percent']:+.2f}"
        print(f"{row['param']:>16} {row['step_percent']:>+7.1f} {val:>12} {str(row['best_team']):>6} {c:>10} "
              f"{str(row['team_shift']):>6} {dc:>9}")
    if gsa is not None:
        print(f"global: Sobol indices (N = {gsa.n}, {len(gsa.samples)} sets, ±{100 * gsa.spread:g} %, teams {gsa.teams[0]}-{gsa.teams[-1]}"
              f"{'' if not gsa.n_infeasible else f', {gsa.n_infeasible} sets with no feasible team'})")
        print(f"{'parameter':>24} {'S1 CESLV':>9} {'ST CESLV':>9} {'S1 team':>8} {'ST team':>8}")
        for row in gsa.rows():
            print(f"{row['param']:>24} {row['S1_ceslv']:9.3f} {row['ST_ceslv']:9.3f} {row['S1_team']:8.3f} {row['ST_team']:8.3f}")
    if args.out:
        print(f"wrote tables and figures in {args.out}")
    return 0
