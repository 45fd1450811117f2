"""Reproduce the thesis's Mars case study (Ch. 4.2-4.3) and compare it with rovsim.

    python validation/case_study.py OUTDIR            # the full study (~15-20 min on 2 cores)
    python validation/case_study.py OUTDIR --quick    # a smoke run on a tiny configuration (r = 12, 1 start)

It runs, on ``missions/mars_viking1.toml``:

1. the tradespace r = 1..20 (strategy (a), multistart SLSQP) and strategy (b);
2. the Fig. 4.7 one-at-a-time study (mass budget, slope sigma, bump L and s by
   -25, -10, +10, +25 %);
3. the same tradespace for other values of the two parameters the thesis never
   gives, k (``delays.k_slope``, Eq. 3.5) and t* (``delays.t_star_bump`` and
   ``delays.t_star_ditch`` together, Eq. 3.2), and the (k, t*) pairs for which
   the Table 4.3 design reaches the thesis's 7.923 m/s at r = 12;
4. (unless ``--global-samples 0``) the global Sobol study of the optimal CESLV
   and team size to every terrain and soil parameter;

and writes into OUTDIR: ``case_study.md`` (the comparison, point by point),
``case_study.json`` (every number in it), the tradespace files and figures
(``tradespace/``), the sensitivity tables and figures (``sensitivity/``), and a
figure of the k/t* variants (``fig_delay_parameters.png``).  Finished
tradespaces are cached under ``OUTDIR/cache`` so that an interrupted run
resumes.  The script never changes directory and uses the Agg canvas.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

THESIS = {
    "best_team": 11,
    "best_ceslv": 7.95,
    "ceslv_12": 7.923,
    "trend_shift": (8, 9),
    "mass_budget_minus25_best": 8,
    "mass_budget_plus25_best": 14,
    "table43_masses_lb": {"payload": 30, "electronics": 10, "thermal": 5, "chassis": 3, "wheels": 6, "motors": 5, "power": 12},
}

DELAY_VARIANTS = (  # (label, k_slope, t_star [s])
    ("k = 0.5", 0.5, None),
    ("k = 2", 2.0, None),
    ("t* = 0.05 s", None, 0.05),
    ("t* = 0.3 s", None, 0.3),
)


def _parse(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("outdir", help="output directory (created)")
    p.add_argument("--quick", action="store_true", help="tiny configuration for a smoke test")
    p.add_argument("--teams", default=None, help="team sizes (default 1-20; --quick: 12)")
    p.add_argument("--starts", type=int, default=None, help="starts per team size, nominal tradespace (default 16; --quick: 1)")
    p.add_argument("--variant-starts", type=int, default=None,
                   help="seeded starts of every variant tradespace, which also warm-start from the nominal optimum (default 8; --quick: 1)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--params", default=None, help="Fig. 4.7 parameters (default mass_budget,slope_sigma,bump_L,bump_s; --quick: mass_budget)")
    p.add_argument("--steps", default=None, help="percent steps (default -25,-10,10,25; --quick: 25)")
    p.add_argument("--global-samples", type=int, default=None, help="Sobol base sample size (default 32; --quick: 0 = skip)")
    p.add_argument("--no-delay-variants", action="store_true", help="skip the k / t* tradespaces")
    p.add_argument("--no-strategy-b", action="store_true", help="skip strategy (b) of §3.3 (--quick implies it)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    a = p.parse_args(argv)
    q = a.quick
    a.teams = a.teams or ("12" if q else "1-20")
    a.starts = a.starts if a.starts is not None else (1 if q else 16)
    a.variant_starts = a.variant_starts if a.variant_starts is not None else (1 if q else 8)
    a.params = a.params or ("mass_budget" if q else "mass_budget,slope_sigma,bump_L,bump_s")
    a.steps = a.steps or ("25" if q else "-25,-10,10,25")
    a.no_strategy_b = a.no_strategy_b or q
    a.delay_variants = () if a.no_delay_variants else ((DELAY_VARIANTS[1], DELAY_VARIANTS[3]) if q else DELAY_VARIANTS)
    a.global_samples = a.global_samples if a.global_samples is not None else (0 if q else 32)
    return a


def _pct(a, b):
    """100 (a/b - 1), or None."""
    return None if a is None or b is None else 100.0 * (a / b - 1.0)


def _fmt(x, spec=".3f", none="—"):
    return none if x is None else format(x, spec)


def _table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def _delay_mission(mission, k, t_star):
    ch = {}
    if k is not None:
        ch["delays.k_slope"] = float(k)
    if t_star is not None:
        ch["delays.t_star_bump"] = ch["delays.t_star_ditch"] = float(t_star)
    return mission.replace(**ch)


def _calibrate_table43(mission, design, target, team=12):
    """(k, t*) pairs for which the Table 4.3 design has CESLV = target at r = team (brentq on each axis)."""
    import numpy as np
    from scipy.optimize import brentq

    from rovsim.model.evaluation import evaluate

    def ceslv(k, t):
        return evaluate(design, _delay_mission(mission, k, t), team=team).ceslv

    out = {"target_m_s": target, "team": team, "t_star_for_k": [], "k_for_t_star": []}
    for k in (0.0, 0.5, 1.0, 2.0):
        f = lambda t: ceslv(k, t) - target  # noqa: E731
        lo, hi = 0.0, 5.0
        out["t_star_for_k"].append({"k": k, "t_star_s": float(brentq(f, lo, hi, xtol=1e-9)) if f(lo) * f(hi) < 0 else None})
    for t in (0.0, 0.1, 0.2):
        f = lambda k: ceslv(k, t) - target  # noqa: E731
        lo, hi = 0.0, 50.0
        out["k_for_t_star"].append({"t_star_s": t, "k": float(brentq(f, lo, hi, xtol=1e-9)) if f(lo) * f(hi) < 0 else None})
    ks, ts = np.array([0.5, 1.0, 2.0]), np.array([0.05, 0.1, 0.3])
    out["grid"] = [{"k": float(k), "t_star_s": float(t), "ceslv_m_s": ceslv(float(k), float(t))} for k in ks for t in ts]
    return out


def _trend(ts):
    """d_w/B, mass shares and active sets of the optimum per team size; where they change most."""
    rows, feas = [], [r for r in sorted(ts.teams) if ts.teams[r].feasible]
    for r in feas:
        t = ts.teams[r]
        m = t.evaluation.masses
        rows.append({"team": r, "d_w_over_B": t.design.d_w / t.design.B, "wheels_kg": m["wheels"], "chassis_kg": m["chassis"],
                     "motors_kg": m["motors"], "power_kg": m["power"], "robot_kg": m["robot"],
                     "theta_up_deg": t.design.theta_up * 180 / 3.141592653589793,
                     "theta_dn_deg": t.design.theta_dn * 180 / 3.141592653589793, "h_m": t.design.h, "L_m": t.design.L,
                     "active": list(t.evaluation.active)})
    jumps = []
    for a, b in zip(rows, rows[1:]):
        if b["team"] != a["team"] + 1:
            continue
        jumps.append({"between": [a["team"], b["team"]], "d_ratio": b["d_w_over_B"] - a["d_w_over_B"],
                      "active_changed": sorted(set(a["active"]) ^ set(b["active"])),
                      "wheel_share_change": b["wheels_kg"] / b["robot_kg"] - a["wheels_kg"] / a["robot_kg"],
                      "chassis_motor_share_change": (b["chassis_kg"] + b["motors_kg"]) / b["robot_kg"]
                      - (a["chassis_kg"] + a["motors_kg"]) / a["robot_kg"]})
    # A trend shift is a change of curvature: the largest second difference of d_w/B.
    curv = []
    for a, b, c in zip(rows, rows[1:], rows[2:]):
        if c["team"] == a["team"] + 2:
            curv.append({"at": b["team"], "second_difference": c["d_w_over_B"] - 2 * b["d_w_over_B"] + a["d_w_over_B"]})
    biggest_jump = max(jumps, key=lambda j: abs(j["d_ratio"])) if jumps else None
    biggest_curv = max(curv, key=lambda c: abs(c["second_difference"])) if curv else None
    return {"rows": rows, "steps": jumps, "curvature": curv, "largest_step": biggest_jump, "largest_curvature": biggest_curv}


def run(argv=None) -> int:
    a = _parse(argv)
    from rovsim.report import tradespace as rep
    from rovsim.optimize import sensitivity as sa
    from rovsim.io.jsonout import dumps
    from rovsim.model.evaluation import evaluate
    from rovsim.io.mission import MISSIONS_DIR, load_mission
    from rovsim.runtime.progress import progress_bar
    from rovsim.model.robot import NAMED_DESIGNS
    from rovsim.optimize.tradespace import parse_teams, run_tradespace
    from rovsim.io.units import LBM

    out = Path(a.outdir)
    out.mkdir(parents=True, exist_ok=True)
    cache = out / "cache"
    teams = parse_teams(a.teams)
    params = [s.strip() for s in a.params.split(",") if s.strip()]
    steps = [float(s) for s in a.steps.split(",") if s.strip()]
    mission = load_mission(MISSIONS_DIR / "mars_viking1.toml")
    t43 = NAMED_DESIGNS["thesis-table-4.3"]
    t_start = time.perf_counter()
    doc = {"schema": "rovsim.case_study/1", "options": {"teams": list(teams), "starts": a.starts, "variant_starts": a.variant_starts,
           "seed": a.seed, "params": params, "steps": steps, "global_samples": a.global_samples, "quick": a.quick},
           "thesis": {k: (list(v) if isinstance(v, tuple) else v) for k, v in THESIS.items()}}

    with progress_bar(0, desc="case study", unit="start", quiet=a.quiet) as bar:
        # 1. nominal tradespace, strategies (a) and (b)
        nominal = run_tradespace(mission, teams, starts=a.starts, seed=a.seed, progress=bar, strategy_b=not a.no_strategy_b)
        nominal.write(out / "tradespace")
        rep.write_tradespace_figures(nominal, out / "tradespace")
        warm = {r: [t.design] for r, t in nominal.teams.items() if t.feasible}
        # Table 4.3 is also a warm start at r = 12 (the optimum must be at least as good, when it is feasible).
        warm.setdefault(12, []).append(t43)

        # 2. Fig. 4.7 study
        oat = sa.one_at_a_time(mission, params, steps, teams=teams, starts=a.variant_starts, seed=a.seed, progress=bar,
                               cache_dir=cache / "oat", baseline=nominal)
        oat.write(out / "sensitivity")
        rep.save(rep.figure_sensitivity(oat), out / "sensitivity" / "fig_4_7_sensitivity.png")

        # 3. k and t*
        delay = []
        for label, k, t in a.delay_variants:
            m = _delay_mission(mission, k, t)
            tag = label.replace(" ", "").replace("*", "star").replace("=", "_")
            ts = sa.cached_tradespace(m, teams, a.variant_starts, a.seed, cache / "delays" / tag, bar, warm)
            delay.append((label, k, t, ts))

        # 4. global sensitivity
        gsa = None
        if a.global_samples:
            gsa = sa.global_sensitivity(mission, sa.GLOBAL_PARAMS, spread=0.25, n=a.global_samples, baseline=nominal,
                                        seed=a.seed, progress=bar, cache_dir=cache / "global")
            gsa.write(out / "sensitivity")
            rep.save(rep.figure_global(gsa), out / "sensitivity" / "sensitivity_global.png")

    # ---------------------------------------------------------------- numbers
    best = nominal.best
    t11, t12 = nominal.teams.get(11), nominal.teams.get(12)
    c11 = t11.ceslv if t11 is not None and t11.feasible else None
    c12 = t12.ceslv if t12 is not None and t12.feasible else None
    e43 = evaluate(t43, mission, team=12)
    # The optimum at r = 12 with Table 4.3 as an extra warm start.
    from rovsim.optimize.design import optimize_team

    t12_warm = optimize_team(mission, 12, starts=0, warm_starts=[t43] + ([t12.design] if c12 is not None else []))
    trend = _trend(nominal)
    calib = _calibrate_table43(mission, t43, THESIS["ceslv_12"])
    sb = nominal.strategy_b
    doc["nominal"] = {
        "best_team": nominal.best_team, "best_ceslv_m_s": None if best is None else best.ceslv,
        "ceslv_11_m_s": c11, "ceslv_12_m_s": c12, "ceslv_12_over_11_percent": _pct(c12, c11),
        "curve": [{"team": r, "ceslv_m_s": t.ceslv, "blocking": list(t.blocking)} for r, t in nominal.teams.items()],
        "strategy_b": None if sb is None else {**sb.to_dict(), "agrees_with_sweep": nominal.strategies_agree()},
        "n_evaluations": nominal.n_evaluations, "elapsed_s": nominal.elapsed_s,
    }
    doc["trend"] = trend
    doc["table43"] = {
        "ceslv_12_m_s": e43.ceslv, "eslv_m_s": e43.eslv, "feasible": e43.feasible, "active": list(e43.active),
        "masses_lb": {k: e43.masses[k] / LBM for k in THESIS["table43_masses_lb"]},
        "robot_lb": e43.masses["robot"] / LBM, "optimum_12_with_table43_warm_start_m_s": t12_warm.ceslv,
        "optimum_12_best_start": t12_warm.best_start,
    }
    doc["oat"] = oat.to_dict()["summary"]
    doc["delays"] = {"calibration": calib, "variants": [
        {"label": lab, "k_slope": k if k is not None else mission.delays.k_slope,
         "t_star_s": t if t is not None else mission.delays.t_star_bump, "best_team": ts.best_team,
         "best_ceslv_m_s": None if ts.best is None else ts.best.ceslv,
         "ceslv_12_m_s": ts.teams[12].ceslv if 12 in ts.teams else None,
         "curve": [{"team": r, "ceslv_m_s": x.ceslv} for r, x in ts.teams.items()]} for lab, k, t, ts in delay]}
    doc["global"] = None if gsa is None else {kk: v for kk, v in gsa.to_dict().items() if kk not in ("samples", "values")}
    doc["elapsed_s"] = time.perf_counter() - t_start

    if delay:
        fig = rep.figure_ceslv([nominal] + [d[3] for d in delay],
                               labels=[f"nominal (k = {mission.delays.k_slope:g}, t* = {mission.delays.t_star_bump:g} s)"]
                               + [d[0] for d in delay],
                               title="Optimal CESLV against team size for other k (Eq. 3.5) and t* (Eq. 3.2)")
        rep.save(fig, out / "fig_delay_parameters.png")

    (out / "case_study.json").write_text(dumps(doc, indent=2) + "\n", encoding="utf-8")
    (out / "case_study.md").write_text(_markdown(doc, mission, nominal, oat, delay, gsa, e43, t12_warm), encoding="utf-8")
    print(f"wrote {out / 'case_study.md'} and {out / 'case_study.json'} ({doc['elapsed_s']:.0f} s)")
    return 0

#: Half the rounding step of Table 4.3's masses (whole pounds) [lb].
TABLE_ROUNDING_LB = 0.5
#: Relative CESLV change below which a warm-started optimum counts as no improvement (SLSQP's ftol is ~1e-9) [-].
IMPROVEMENT_TOL = 1e-6


def optimum_sentence(ceslv_43, ceslv_warm) -> str:
    """(i) of section 1: whether SLSQP started from Table 4.3 improves on it (m/s, None if not run)."""
    if ceslv_warm is None or ceslv_43 is None:
        return f"The Table 4.3 design evaluates to {_fmt(ceslv_43)} m/s at r = 12 here; no warm-started optimum was found."
    gain = ceslv_warm / ceslv_43 - 1.0
    if gain > IMPROVEMENT_TOL:
        return (f"The Table 4.3 design is not the optimum of the model as we read it: it evaluates to {ceslv_43:.3f} m/s at "
                f"r = 12 here, and SLSQP started from it reaches {ceslv_warm:.3f} m/s ({100 * gain:+.2f} %).")
    if gain < -IMPROVEMENT_TOL:
        return (f"The Table 4.3 design evaluates to {ceslv_43:.3f} m/s at r = 12 here, and SLSQP started from it ends lower, at "
                f"{ceslv_warm:.3f} m/s ({100 * gain:+.2f} %): the optimizer did not converge from this start.")
    return (f"The Table 4.3 design evaluates to {ceslv_43:.3f} m/s at r = 12 here, and SLSQP started from it does not improve "
            f"on it ({ceslv_warm:.3f} m/s): it is a local optimum of the model as we read it.")


def masses_sentence(max_diff_lb) -> str:
    """Section 3: whether the subsystem masses reproduce Table 4.3 within its rounding [lb]."""
    if max_diff_lb <= TABLE_ROUNDING_LB:
        return (f"Its subsystem masses differ from the table by at most {max_diff_lb:.2f} lb, within the table's rounding to "
                f"whole pounds (±{TABLE_ROUNDING_LB:g} lb): the readings E8, E9, E22 of docs/thesis-notes.md reproduce them.")
    return (f"Its subsystem masses differ from the table by up to {max_diff_lb:.2f} lb, more than the table's rounding to whole "
            f"pounds (±{TABLE_ROUNDING_LB:g} lb): the readings of docs/thesis-notes.md do not reproduce them.")


def budget_sentence(team_mass_43_lb, budget_lb, mass_active_43, team_mass_opt_lb=None) -> str:
    """Section 3: how much of the mass budget Table 4.3's team and the r = 12 optimum use [lb]."""
    share = team_mass_43_lb / budget_lb
    out = (f"Its team weighs {team_mass_43_lb:.0f} lb, {100 * share:.1f} % of the {budget_lb:.0f} lb budget; the mass constraint is "
           + ("active" if mass_active_43 else "not active") + " for it.")
    if team_mass_opt_lb is not None:
        out += f" rovsim's r = 12 optimum uses {team_mass_opt_lb:.0f} lb ({100 * team_mass_opt_lb / budget_lb:.1f} % of the budget)."
    return out


def warm_start_sentence(ceslv_43, ceslv_warm, best_start, feasible_43) -> str:
    """Section 3: what the optimizer started from Table 4.3 reaches, and whether that is an improvement."""
    if ceslv_warm is None:
        return "The optimizer started from Table 4.3 found no feasible design."
    gain = ceslv_warm / ceslv_43 - 1.0 if ceslv_43 else float("nan")
    head = f"The optimizer started from Table 4.3 reaches {ceslv_warm:.3f} m/s (best start: {best_start}): "
    if gain > IMPROVEMENT_TOL:
        tail = f"{100 * gain:+.2f} % over the Table 4.3 design"
    elif gain < -IMPROVEMENT_TOL:
        tail = f"{100 * gain:+.2f} %, below the Table 4.3 design"
    else:
        tail = "no improvement on the Table 4.3 design"
    return head + tail + ("" if feasible_43 else " (which is itself infeasible under our readings)") + "."


def truncation_sentence(best_teams, teams) -> str:
    """Section 4: whether a best team sits at an end of the swept range (then it may be a truncation)."""
    at_end = sorted({b for b in best_teams if b is not None and b in (min(teams), max(teams))})
    if not at_end:
        return f"No best team lies at an end of the swept range {min(teams)}-{max(teams)}."
    return (f"The best team {', '.join(map(str, at_end))} lies at an end of the swept range {min(teams)}-{max(teams)}, so it may be "
            "a truncation of the sweep.")


def delay_sentence(lo_pct, hi_pct, bests) -> str:
    """Section 6: what the k / t* variants do to the level and the location of the optimum."""
    moves = f"Across these k and t* the best CESLV moves by {lo_pct:+.0f} % to {hi_pct:+.0f} % from nominal"
    if len(bests) == 1:
        return (moves + f", and the best team stays at {bests[0]}: the level of the optimum depends on k and t*, its location "
                "does not (in this run).")
    return moves + f", and the best team ranges over {bests}: both the level and the location of the optimum depend on k and t*."


def sobol_sentence(rows) -> str:
    """Section 7: how wide the bootstrap intervals of the Sobol indices are, from the rows themselves."""
    widths = [r[f"{k}_high"] - r[f"{k}_low"] for r in rows for k in ("S1_ceslv", "ST_ceslv", "S1_team", "ST_team") if f"{k}_high" in r]
    if not widths:
        return "No bootstrap intervals were computed; the indices carry no error estimate."
    w = max(widths)
    big = sorted({r["param"] for r in rows for k in ("ST_ceslv", "ST_team") if r[k] > w / 2})
    return (f"The widest 95 % bootstrap interval is {w:.3f} wide (all in `sensitivity/sensitivity_global.csv`); "
            + (f"total-order indices larger than half of it: {', '.join(big)}." if big else "no total-order index exceeds half of it."))


def _markdown(doc, mission, nominal, oat, delay, gsa, e43, t12_warm) -> str:
    from rovsim.io.units import DEG, INCH, LBM

    n, th = doc["nominal"], THESIS
    L = []
    L.append("# Mars case study: rovsim against the thesis (Ch. 4.2-4.3)\n")
    o = doc["options"]
    L.append(f"Generated by `python validation/case_study.py` ({'--quick, a smoke run: the numbers are NOT the study' if o['quick'] else 'full run'}). "
             f"Teams {o['teams'][0]}-{o['teams'][-1]}, {o['starts']} seeded starts per team size for the nominal tradespace, "
             f"{o['variant_starts']} (plus warm starts from the nominal optimum) for every variant; seed {o['seed']}. "
             f"Readings: the defaults of docs/thesis-notes.md ({', '.join(f'{k} = {v}' for k, v in doc_model(mission).items())}); "
             f"k = {mission.delays.k_slope:g}, t* = {mission.delays.t_star_bump:g} s (bump) / {mission.delays.t_star_ditch:g} s (ditch). "
             "Every number below is in `case_study.json`.\n")

    # 1 best team
    L.append("## 1. Best team (§4.2, Fig. 4.4)\n")
    rows = [
        ["best team r", th["best_team"], _fmt(n["best_team"], "d"), ""],
        ["CESLV of the best team [m/s]", th["best_ceslv"], _fmt(n["best_ceslv_m_s"], ".3f"), _fmt(_pct(n["best_ceslv_m_s"], th["best_ceslv"]), "+.1f") + " %"],
        ["CESLV, r = 11 [m/s]", th["best_ceslv"], _fmt(n["ceslv_11_m_s"]), _fmt(_pct(n["ceslv_11_m_s"], th["best_ceslv"]), "+.1f") + " %"],
        ["CESLV, r = 12 [m/s]", th["ceslv_12"], _fmt(n["ceslv_12_m_s"]), _fmt(_pct(n["ceslv_12_m_s"], th["ceslv_12"]), "+.1f") + " %"],
        ["CESLV(12) / CESLV(11) - 1", "-0.3 %", _fmt(n["ceslv_12_over_11_percent"], "+.2f") + " %", ""],
    ]
    L.append(_table(["quantity", "thesis", "rovsim", "difference"], rows) + "\n")
    sb = n["strategy_b"]
    if sb is not None and sb.get("best_team") is not None:
        L.append(f"Strategy (b) of §3.3 (most mass-efficient single robot, then the two nearest integer team sizes): "
                 f"m_budget/m_robot = {sb['team_real']:.2f}, candidates {[c['team'] for c in sb['candidates']]}, best "
                 f"{sb['best_team']} ({_fmt(sb['best_ceslv_m_s'])} m/s); "
                 f"{ {True: 'it agrees with', False: 'it disagrees with', None: 'it cannot be compared with'}[sb['agrees_with_sweep']]} "
                 "the sweep (strategy (a)).\n")
    opt12 = nominal.teams.get(12)
    why = ["Why the numbers may differ. (i) " + optimum_sentence(e43.ceslv, t12_warm.ceslv if t12_warm.feasible else None)]
    if opt12 is not None and opt12.feasible:
        d, d43 = opt12.design, e43.design
        why.append(f"Our r = 12 optimum allows bumps h = {d.h:.3f} m (Table 4.3: {d43.h:.3f} m) and ditches L = {d.L:.3f} m "
                   f"({d43.L:.3f} m), hence a nominal velocity v = 2(2h + L) of {opt12.evaluation.nominal_velocity:.3f} m/s "
                   f"against {e43.nominal_velocity:.3f} m/s, and its team uses {opt12.evaluation.team_mass / LBM:.0f} lb of the "
                   f"1000 lb budget (Table 4.3: {12 * e43.masses['robot'] / LBM:.0f} lb).")
    why.append("(ii) k and t* are not given in the thesis; section 6 measures how they move the optimum. (iii) The readings "
               "of the printed errata used here are listed above (docs/thesis-notes.md).")
    if n["ceslv_11_m_s"] is not None and n["ceslv_12_m_s"] is not None:
        why.append(f"The thesis's r = 11 and r = 12 differ by 0.3 %; ours by {n['ceslv_12_over_11_percent']:+.2f} %.")
    L.append(" ".join(why) + "\n")
    curve = [[c["team"], _fmt(c["ceslv_m_s"]), ", ".join(c["blocking"]) or ""] for c in n["curve"]]
    L.append(_table(["r", "CESLV [m/s]", "blocking (infeasible only)"], curve) + "\n")

    # 2 trend shift
    tr = doc["trend"]
    L.append("## 2. The trend shift between 8 and 9 robots (Figs. 4.5, 4.6)\n")
    L.append("The thesis sees two trends in the optimal design, with a shift between 8 and 9 robots where mass moves from the "
             "chassis and motors to the wheels. rovsim's optimum per team size:\n")
    L.append(_table(["r", "d_w/B", "θ_up [°]", "θ_dn [°]", "h [m]", "L [m]", "wheels [kg]", "chassis [kg]", "motors [kg]", "robot [kg]", "active constraints"],
                    [[x["team"], f"{x['d_w_over_B']:.3f}", f"{x['theta_up_deg']:.1f}", f"{x['theta_dn_deg']:.1f}", f"{x['h_m']:.3f}",
                      f"{x['L_m']:.3f}", f"{x['wheels_kg']:.2f}", f"{x['chassis_kg']:.2f}", f"{x['motors_kg']:.2f}", f"{x['robot_kg']:.2f}",
                      ", ".join(x["active"])] for x in tr["rows"]]) + "\n")
    s89 = next((s for s in tr["steps"] if s["between"] == [8, 9]), None)
    if tr["largest_step"] is not None:
        ls, lc = tr["largest_step"], tr["largest_curvature"]
        L.append(f"Largest step of d_w/B: between {ls['between'][0]} and {ls['between'][1]} robots ({ls['d_ratio']:+.3f}); "
                 + (f"largest change of curvature at r = {lc['at']} (second difference {lc['second_difference']:+.3f}). " if lc else "")
                 + (f"Between 8 and 9: d_w/B changes by {s89['d_ratio']:+.3f}, the wheels' share of the robot mass by "
                    f"{100 * s89['wheel_share_change']:+.1f} points and chassis + motors by {100 * s89['chassis_motor_share_change']:+.1f} points; "
                    f"active constraints that change: {', '.join(s89['active_changed']) or 'none'}. " if s89 else "")
                 + "Team sizes where the active set changes: "
                 + (", ".join(f"{s['between'][0]}→{s['between'][1]} ({', '.join(s['active_changed'])})" for s in tr["steps"] if s["active_changed"]) or "none")
                 + ".\n")
        agree = ls["between"] == [8, 9] or (lc is not None and lc["at"] in (8, 9))
        bump_everywhere = all(any(c.startswith("bump_") and c.endswith("traction") for c in x["active"]) for x in tr["rows"])
        if agree:
            verdict = "rovsim puts its largest change of the d_w/B trend at the same place as the thesis. "
        else:
            verdict = "rovsim does not put its largest change of the d_w/B trend between 8 and 9 robots. "
            if bump_everywhere:
                verdict += ("A bump traction margin, which the thesis names as the cause of the shift, is active at every "
                            "feasible team size here. ")
        L.append(verdict + "See `tradespace/fig_4_5_wheel_ratio.png` and `tradespace/fig_4_6_obstacles.png`.\n")

    # 3 Table 4.3
    t = doc["table43"]
    L.append("## 3. The Table 4.3 design (r = 12)\n")
    d43 = e43.design
    dvars = [("B = C [in]", "B", INCH), ("d_w [in]", "d_w", INCH), ("b_w [in]", "b_w", INCH), ("ε [in]", "eps", INCH),
             ("b_c [in]", "b_c", INCH), ("h_c [in]", "h_c", INCH), ("θ_up [°]", "theta_up", DEG), ("θ_dn [°]", "theta_dn", DEG),
             ("h [in]", "h", INCH), ("L [in]", "L", INCH)]
    rows = []
    for lab, key, unit in dvars:
        rows.append([lab, f"{getattr(d43, key) / unit:.3f}",
                     "—" if opt12 is None or not opt12.feasible else f"{getattr(opt12.design, key) / unit:.3f}"])
    L.append(_table(["variable", "Table 4.3", "rovsim optimum, r = 12"], rows) + "\n")
    rows = [[k, th["table43_masses_lb"][k], f"{t['masses_lb'][k]:.2f}",
             "—" if opt12 is None or not opt12.feasible else f"{opt12.evaluation.masses[k] / LBM:.2f}"] for k in th["table43_masses_lb"]]
    rows.append(["robot", sum(th["table43_masses_lb"].values()), f"{t['robot_lb']:.2f}",
                 "—" if opt12 is None or not opt12.feasible else f"{opt12.evaluation.masses['robot'] / LBM:.2f}"])
    L.append(_table(["mass [lb]", "Table 4.3", "rovsim, Table 4.3 design", "rovsim optimum, r = 12"], rows) + "\n")
    budget_lb = mission.budget.mass_budget / LBM
    opt_mass = opt12.evaluation.team_mass / LBM if opt12 is not None and opt12.feasible else None
    max_diff = max(abs(t['masses_lb'][k] - th['table43_masses_lb'][k]) for k in th['table43_masses_lb'])
    L.append(f"Under our readings the Table 4.3 design is {'feasible' if t['feasible'] else 'infeasible'} at r = 12, with CESLV "
             f"{t['ceslv_12_m_s']:.3f} m/s (thesis 7.923, {_pct(t['ceslv_12_m_s'], th['ceslv_12']):+.1f} %) and active constraints "
             f"{', '.join(t['active']) or 'none'}. " + masses_sentence(max_diff) + " "
             + budget_sentence(12 * t['robot_lb'], budget_lb, "mass" in t["active"], opt_mass) + " "
             + warm_start_sentence(t['ceslv_12_m_s'], t['optimum_12_with_table43_warm_start_m_s'], t['optimum_12_best_start'],
                                   t['feasible']) + "\n")

    # 4 mass budget and 5 robustness
    L.append("## 4. Mass budget ±25 % (§4.3, Fig. 4.7)\n")
    summ = doc["oat"]
    mb = [s for s in summ if s["param"] == "mass_budget"]
    rows = [[f"{s['step_percent']:+g} %", {-25.0: th["mass_budget_minus25_best"], 25.0: th["mass_budget_plus25_best"]}.get(s["step_percent"], "—"),
             _fmt(s["best_team"], "d"), _fmt(s["best_ceslv_m_s"]), _fmt(s["ceslv_change_percent"], "+.1f")] for s in mb]
    L.append(_table(["mass budget", "thesis best r", "rovsim best r", "rovsim CESLV [m/s]", "CESLV change [%]"],
                    [["nominal", th["best_team"], _fmt(n["best_team"], "d"), _fmt(n["best_ceslv_m_s"]), "0"]] + rows) + "\n")
    if mb and n["best_team"] is not None:
        scaled = ", ".join(f"{n['best_team']} × {1 + s['step_percent'] / 100:g} = {n['best_team'] * (1 + s['step_percent'] / 100):.1f} "
                           f"(found {_fmt(s['best_team'], 'd')})" for s in mb)
        L.append("The thesis explains the shift by the optimizer driving each robot towards the most mass-efficient design, so "
                 f"that the best team size scales with the budget (thesis: 11 × 0.75 = 8.25 → 8, 11 × 1.25 = 13.75 → 14). "
                 f"rovsim, scaling its own nominal optimum: {scaled}. "
                 + truncation_sentence([n["best_team"]] + [s["best_team"] for s in mb], o["teams"]) + "\n")
    L.append("## 5. Robustness to slope σ and the bump parameters (§4.3)\n")
    rob = [s for s in summ if s["param"] not in ("nominal", "mass_budget")]
    if rob:
        L.append(_table(["parameter", "step", "best r", "shift", "best CESLV [m/s]", "CESLV change [%]"],
                        [[s["param"], f"{s['step_percent']:+g} %", _fmt(s["best_team"], "d"), _fmt(s["team_shift"], "+d"),
                          _fmt(s["best_ceslv_m_s"]), _fmt(s["ceslv_change_percent"], "+.1f")] for s in rob]) + "\n")
        shifts = [abs(s["team_shift"]) for s in rob if s["team_shift"] is not None]
        L.append(f"The thesis finds that these parameters do not shift the optimal team size significantly and mainly scale "
                 f"the tradespace vertically. rovsim: the largest shift of the best team is {max(shifts) if shifts else '—'} "
                 f"robot(s), against {max(abs(s['team_shift']) for s in mb if s['team_shift'] is not None) if mb else '—'} for "
                 "±25 % of the mass budget; the CESLV changes are listed above.\n")
    else:
        L.append("Not run in this configuration.\n")

    # 6 k and t*
    L.append("## 6. Dependence on k and t* (not given in the thesis)\n")
    c = doc["delays"]["calibration"]
    L.append(f"The thesis gives neither k (Eq. 3.5) nor t* (Eq. 3.2). Pairs for which the Table 4.3 design reaches the "
             f"thesis's {c['target_m_s']} m/s at r = 12:\n")
    L.append(_table(["k", "t* [s] giving 7.923 m/s"], [[x["k"], _fmt(x["t_star_s"], ".4f", "none in [0, 5] s")] for x in c["t_star_for_k"]]) + "\n")
    L.append(_table(["t* [s]", "k giving 7.923 m/s"], [[x["t_star_s"], _fmt(x["k"], ".3f", "none in [0, 50]")] for x in c["k_for_t_star"]]) + "\n")
    if delay:
        rows = [[f"nominal (k = {mission.delays.k_slope:g}, t* = {mission.delays.t_star_bump:g} s)", _fmt(n["best_team"], "d"),
                 _fmt(n["best_ceslv_m_s"]), _fmt(n["ceslv_12_m_s"])]]
        rows += [[v["label"], _fmt(v["best_team"], "d"), _fmt(v["best_ceslv_m_s"]), _fmt(v["ceslv_12_m_s"])] for v in doc["delays"]["variants"]]
        L.append(_table(["delay parameters", "best r", "best CESLV [m/s]", "CESLV, r = 12 [m/s]"], rows) + "\n")
        bests = sorted({v["best_team"] for v in doc["delays"]["variants"] if v["best_team"] is not None}
                       | ({n["best_team"]} if n["best_team"] is not None else set()))
        levels = [v["best_ceslv_m_s"] for v in doc["delays"]["variants"] if v["best_ceslv_m_s"] is not None]
        if levels and n["best_ceslv_m_s"]:
            lo, hi = _pct(min(levels), n["best_ceslv_m_s"]), _pct(max(levels), n["best_ceslv_m_s"])
            L.append(delay_sentence(lo, hi, bests) + " Figure: `fig_delay_parameters.png`.\n")
    else:
        L.append("Delay variants not run in this configuration.\n")

    # 7 global
    L.append("## 7. Global sensitivity (Sobol indices)\n")
    if gsa is None:
        L.append("Not run in this configuration (`--global-samples 0`).\n")
    else:
        L.append(f"{gsa.method}. Every terrain and soil parameter uniform within ±{100 * gsa.spread:g} % of its nominal value "
                 f"(slope mean: ±2°), N = {gsa.n} ({len(gsa.samples)} parameter sets), team sizes {list(gsa.teams)} re-optimised "
                 f"from their nominal optimum for every set; {gsa.n_infeasible} sets had no feasible team.\n")
        rows = [[r["param"], f"{r['S1_ceslv']:.3f}", f"{r['ST_ceslv']:.3f}", f"{r['S1_team']:.3f}", f"{r['ST_team']:.3f}"] for r in gsa.rows()]
        L.append(_table(["parameter", "S1 CESLV", "ST CESLV", "S1 team", "ST team"], rows) + "\n")
        L.append(sobol_sentence(gsa.rows()) + "\n")

    L.append("## Files\n")
    L.append("`tradespace/` (tradespace.json, tradespace.csv, Figs. 4.4-4.6, masses.png), `sensitivity/` (Fig. 4.7 study and "
             "global indices: CSV, JSON, PNG), `fig_delay_parameters.png`, `case_study.json`.\n")
    return "\n".join(L)


def doc_model(mission) -> dict:
    import dataclasses

    return {f.name: getattr(mission.model, f.name) for f in dataclasses.fields(mission.model)}


if __name__ == "__main__":
    sys.exit(run())
