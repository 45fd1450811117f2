"""Contact physics (pymunk side view) against the quasi-static analysis of App. B.

Usage::

    python validation/physics_vs_quasistatic.py OUTDIR [--quick] [--starts N] [--teams 4,8,12,16] [--map-replicates N]

For the Table 4.3 design and the optimized designs across team sizes
(rovsim.optimize.design.optimize_teams; if the optimizer is not available, a family of
Table 4.3 designs scaled in size), it writes to OUTDIR:

* ``designs.csv``: per design, the quasi-static App. B h* and L* (Table 3.2
  margins at the design's own weight), the geometric limits (h <= d_w,
  L < d_w), the quasi-static limits of the physics model (LP force balance,
  rovsim.physics.statics), and the pymunk limits at creep speed and at the
  nominal speed for a box bump, a round rock, an infinitely deep ditch and a
  ditch of finite depth (one wheel radius); the nominal-speed limits also
  without the upward scan (``*_single_switch_m``), which shows where the
  outcome is not monotone in the size.
* ``sweep_mu.csv``, ``sweep_speed.csv``, ``sweep_torque.csv``: how the gap
  depends on the obstacle friction μ, the approach speed and the motor torque
  cap (Table 4.3 design).
* ``convergence.csv``: the limits over the time step and the solver's
  iteration count (and the collision slop).
* ``delays.csv``: measured crossing delay against obstacle size, with the
  physics-based t* (Eq. 3.2) and the linearity check.
* ``traverse.csv``: ESLV and travel time with the analytic limits and with the
  physics limits (closed form of Table 3.4 for the limits used, thesis-mode
  Monte Carlo, and, without ``--quick``, map mode), from rovsim.sim.traverse,
  and the completion time of the 12-robot coring mission (rovsim.study.run).
* ``summary.json``: everything above, plus the settings.
* Figures (PNG): ``limits_by_design.png``, ``sweeps.png``,
  ``convergence.png``, ``delays.png``, ``snapshot.png`` (a crossing's
  trajectory), ``traverse.png``.

``--quick`` runs a tiny configuration (Table 4.3 only, coarse tolerances, no
creep-speed bisection) for the smoke test.  Nothing is run at import time.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from pathlib import Path

import numpy as np


def _write_csv(path: Path, rows: list[dict]) -> None:
    if not rows:
        path.write_text("")
        return
    keys = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in keys})


def _label(ax, xlabel, ylabel, title, which="major"):
    """Axis labels (with units), title, grid and legend of one panel."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3, which=which)
    ax.legend(fontsize=7)


def _save(fig, path):
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _designs(mission, quick, teams, starts, log):
    """[(label, team or None, design)]: Table 4.3 plus optimized (or scaled) designs."""
    from rovsim.model.robot import RobotDesign, named_design

    t43 = named_design("thesis-table-4.3")
    out = [("table-4.3", 12, t43)]
    if quick:
        return out, "table-4.3 only (--quick)"
    try:
        from rovsim.optimize.design import optimize_teams
    except ImportError:  # pragma: no cover - the optimizer is part of the package now
        optimize_teams = None
    if optimize_teams is not None:
        log(f"optimizing team sizes {teams} ({starts} starts each)")
        res = optimize_teams(mission, teams, starts=starts, seed=0)
        for r in teams:
            td = res[r]
            if td.feasible:
                out.append((f"optimized r={r}", r, td.design))
        return out, f"table-4.3 and rovsim.optimize.design.optimize_teams(teams={list(teams)}, starts={starts}, seed=0)"
    x = t43.to_array()  # pragma: no cover
    for f in (0.7, 1.4):  # pragma: no cover - documented fallback: every length scaled by f, angles kept
        y = x.copy()
        for i, n in enumerate(RobotDesign.__dataclass_fields__):
            if n not in ("theta_up", "theta_dn"):
                y[i] *= f
        out.append((f"table-4.3 x{f}", None, RobotDesign.from_array(y)))
    return out, "table-4.3 and lengths scaled by 0.7 and 1.4 (optimizer not available)"


def _limit(design, mission, shape, settings, tol, lo=None, hi=None, model=None, scan_step="auto"):
    from rovsim.physics.limits import crossing_limit

    return crossing_limit(design, mission, shape, tol=tol, settings=settings, lo=lo, hi=hi, model=model, scan_step=scan_step)


def run(outdir: Path, quick: bool = False, teams=(4, 8, 12, 16), starts: int = 8, quiet: bool = False, map_replicates: int = 10) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rovsim.model.evaluation import evaluate
    from rovsim.io.mission import load_mission
    from rovsim.runtime.progress import progress_bar
    from rovsim.physics.delays import measure_delays
    from rovsim.physics.physics import CREEP_SPEED, PhysicsSettings, rover_model, simulate_crossing, Obstacle
    from rovsim.physics.statics import app_b_limits, static_limit

    outdir.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()

    def log(msg):
        if not quiet:
            print(f"[{time.perf_counter() - t_start:7.1f} s] {msg}", file=sys.stderr, flush=True)

    mission = load_mission("mars_viking1")
    tol = 2e-2 if quick else 1e-3  # bisection tolerance of the pymunk limits [m]
    stol = 1e-4 if quick else 1e-5  # of the static (LP) limits [m]
    creep = PhysicsSettings(speed="creep", dt=1.0 / 120.0)  # dt = 1/120 s at 1 cm/s: see the convergence table
    nominal = PhysicsSettings()
    summary = {"schema": "rovsim.validation.physics/1", "quick": quick, "tolerance_m": tol, "creep_speed_m_s": CREEP_SPEED,
               "settings_nominal": nominal.to_dict(), "settings_creep": creep.to_dict()}

    # ------------------------------------------------------------------ designs
    designs, how = _designs(mission, quick, list(teams), starts, log)
    summary["designs_source"] = how
    rows = []
    shapes = ("bump", "rock", "ditch")
    bar = progress_bar(len(designs), desc="designs", unit="design", quiet=quiet)
    for label, team, d in designs:
        e = evaluate(d, mission, team or 1)
        mdl = rover_model(d, mission, nominal, evaluation=e)
        ref = app_b_limits(d, mission)
        row = {"design": label, "team": team, "B_m": d.B, "d_w_m": d.d_w, "eps_m": d.eps, "mass_kg": e.masses["robot"],
               "nominal_velocity_m_s": e.nominal_velocity, "h_design_m": d.h, "L_design_m": d.L,
               "h_star_app_b_m": ref.h_star, "h_app_b_binding": ref.h_binding, "L_star_app_b_m": ref.L_star,
               "L_app_b_binding": ref.L_binding, "bump_geometric_m": d.d_w, "ditch_geometric_m": d.d_w,
               "body_clearance_m": mdl.body_bottom, "traction_torque_N_m": mdl.traction_torque}
        for sh in shapes:
            sl = static_limit(mdl, sh, tol=stol)
            row[f"{sh}_static_m"] = sl.limit
            row[f"{sh}_static_binding"] = sl.binding
            if not quick:
                lc = _limit(d, mission, sh, creep, tol, lo=max(sl.limit - 0.02, 1e-3), hi=sl.limit + 0.02, model=mdl)
                row[f"{sh}_creep_m"] = lc.limit
                row[f"{sh}_creep_fails_by"] = lc.hi_outcome
            ln = _limit(d, mission, sh, nominal, tol, model=mdl)
            row[f"{sh}_nominal_m"] = ln.limit
            row[f"{sh}_nominal_fails_by"] = ln.hi_outcome
            row[f"{sh}_nominal_bounded"] = ln.bounded
            # the same bisection without the upward scan (assumes a single switch): where the two
            # differ, the outcome is not monotone in the size (docs/physics.md)
            row[f"{sh}_nominal_single_switch_m"] = _limit(d, mission, sh, nominal, tol, model=mdl, scan_step=None).limit
        fin = PhysicsSettings(ditch_depth=mdl.r)
        lf = _limit(d, mission, "ditch", fin, tol, model=rover_model(d, mission, fin, evaluation=e))
        row["ditch_depth_r_nominal_m"] = lf.limit
        row["ditch_depth_r_nominal_bounded"] = lf.bounded
        rows.append(row)
        bar.update(1)
        log(f"design {label}: App. B h* {ref.h_star:.4f}, static bump {row['bump_static_m']:.4f}, nominal bump {row['bump_nominal_m']:.4f} m")
    bar.close()
    _write_csv(outdir / "designs.csv", rows)
    summary["designs"] = rows

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    x = np.arange(len(rows))
    labels = [r["design"] for r in rows]
    for ax, (sh, app, title) in zip(axes, (("bump", "h_star_app_b_m", "bump height"), ("ditch", "L_star_app_b_m", "ditch length"))):
        ax.plot(x, [r[app] for r in rows], "ks-", label="App. B quasi-static (thesis)")
        ax.plot(x, [r[f"{sh}_static_m"] for r in rows], "b^--", label="physics model, static LP")
        if not quick:
            ax.plot(x, [r[f"{sh}_creep_m"] for r in rows], "go-", label=f"pymunk, creep {CREEP_SPEED} m/s")
        ax.plot(x, [r[f"{sh}_nominal_m"] for r in rows], "rv-", label="pymunk, nominal speed")
        if sh == "bump":
            ax.plot(x, [r["rock_nominal_m"] for r in rows], "mv:", label="pymunk rock (diameter), nominal")
            if not quick:
                ax.plot(x, [r["rock_creep_m"] for r in rows], "mo:", label="pymunk rock (diameter), creep")
        ax.plot(x, [r["d_w_m"] for r in rows], "k:", label="geometric limit d_w")
        ax.set_xticks(x, labels, rotation=20)
        _label(ax, "design", f"largest crossable {title} [m]", f"Largest {title}: physics vs quasi-static")
    _save(fig, outdir / "limits_by_design.png")

    # ------------------------------------------------------------------ sweeps (Table 4.3)
    label, _, t43 = designs[0]
    e43 = evaluate(t43, mission)
    m43 = rover_model(t43, mission, nominal, evaluation=e43)
    mus = (0.3, 0.7) if quick else (0.3, 0.4, 0.5, 0.6, 0.7, 0.8)
    speeds = (0.2, "nominal") if quick else (CREEP_SPEED, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, "nominal", 2.0)
    tau_ref = m43.r * m43.weight / 2.0  # the torque for a tangential force of half the weight on one axle
    tau_power = e43.drive_power / (e43.nominal_velocity / m43.r) / 2.0  # the design's average drive power as torque, per axle
    cap_fracs = (0.5, None) if quick else (0.1, 0.2, 0.35, 0.5, 0.75, 1.0, 2.0, None, math.inf)
    summary["tau_ref_N_m"] = tau_ref
    summary["tau_average_power_N_m"] = tau_power
    n_jobs = len(mus) + len(speeds) + len(cap_fracs)
    bar = progress_bar(n_jobs, desc="sweeps", unit="point", quiet=quiet)
    sweep_mu = []
    for mu in mus:
        mm = mission.replace(**{"constants.obstacle_friction": mu})
        ref = app_b_limits(t43, mm, weight=m43.weight)  # the same rover (mass held) at another μ
        md = rover_model(t43, mm, nominal, evaluation=e43)
        row = {"mu": mu, "h_star_app_b_m": ref.h_star, "L_star_app_b_m": ref.L_star}
        for sh in shapes:
            sl = static_limit(md, sh, tol=stol)
            row[f"{sh}_static_m"] = sl.limit
            if not quick:
                row[f"{sh}_creep_m"] = _limit(t43, mm, sh, creep, tol, lo=max(sl.limit - 0.02, 1e-3), hi=sl.limit + 0.02, model=md).limit
            row[f"{sh}_nominal_m"] = _limit(t43, mm, sh, nominal, tol, model=md).limit
        sweep_mu.append(row)
        bar.update(1)
    sweep_speed = []
    for sp in speeds:
        s = PhysicsSettings(speed=sp, dt=1.0 / 120.0 if (sp != "nominal" and sp <= 0.02) else 1.0 / 240.0)
        row = {"speed_m_s": m43.nominal_velocity if sp == "nominal" else sp, "nominal": sp == "nominal"}
        for sh in shapes:
            res = _limit(t43, mission, sh, s, tol, model=m43)
            row[f"{sh}_m"] = res.limit
            row[f"{sh}_fails_by"] = res.hi_outcome
        sweep_speed.append(row)
        bar.update(1)
    sweep_torque = []
    for fr in cap_fracs:
        cap = None if fr is None else fr * tau_ref
        s = PhysicsSettings(torque_cap=cap)
        tq = m43.traction_torque if cap is None else cap
        row = {"torque_cap_N_m": tq, "cap_over_tau_ref": tq / tau_ref, "default_traction_torque": fr is None}
        for sh in shapes:
            sl = static_limit(m43, sh, torque_cap=None if not math.isfinite(tq) else tq, tol=stol)
            row[f"{sh}_static_m"] = sl.limit
            if not quick:
                row[f"{sh}_creep_m"] = _limit(t43, mission, sh, PhysicsSettings(speed="creep", dt=1.0 / 120.0, torque_cap=cap), tol,
                                               lo=max(sl.limit - 0.02, 1e-3), hi=max(sl.limit + 0.02, 0.03), model=m43).limit
            row[f"{sh}_nominal_m"] = _limit(t43, mission, sh, s, tol, model=m43).limit
        sweep_torque.append(row)
        bar.update(1)
    bar.close()
    _write_csv(outdir / "sweep_mu.csv", sweep_mu)
    _write_csv(outdir / "sweep_speed.csv", sweep_speed)
    _write_csv(outdir / "sweep_torque.csv", sweep_torque)
    summary.update(sweep_mu=sweep_mu, sweep_speed=sweep_speed, sweep_torque=sweep_torque)
    log("sweeps done")

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    ax = axes[0]
    mu_x = [r["mu"] for r in sweep_mu]
    ax.plot(mu_x, [r["h_star_app_b_m"] for r in sweep_mu], "ks-", label="bump, App. B")
    ax.plot(mu_x, [r["bump_static_m"] for r in sweep_mu], "b^--", label="bump, static LP")
    if not quick:
        ax.plot(mu_x, [r["bump_creep_m"] for r in sweep_mu], "go-", label="bump, pymunk creep")
    ax.plot(mu_x, [r["bump_nominal_m"] for r in sweep_mu], "rv-", label="bump, pymunk nominal")
    ax.plot(mu_x, [r["L_star_app_b_m"] for r in sweep_mu], "ks:", label="ditch, App. B")
    ax.plot(mu_x, [r["ditch_nominal_m"] for r in sweep_mu], "rv:", label="ditch, pymunk nominal")
    _label(ax, "wheel-obstacle friction μ [-]", "largest crossable size [m]", "Dependence on μ (Table 4.3 design)")
    ax = axes[1]
    v_x = [r["speed_m_s"] for r in sweep_speed]
    for sh, c in (("bump", "r"), ("rock", "m"), ("ditch", "b")):
        ax.semilogx(v_x, [r[f"{sh}_m"] for r in sweep_speed], c + "o-", label=f"{sh}, pymunk")
    ax.axhline(rows[0]["h_star_app_b_m"], color="k", ls="--", label="bump h*, App. B")
    ax.axhline(rows[0]["L_star_app_b_m"], color="k", ls=":", label="ditch L*, App. B")
    ax.axvline(m43.nominal_velocity, color="0.5", lw=0.8, label="nominal v = 2(2h+L)")
    _label(ax, "approach speed [m/s]", "largest crossable size [m]", "Dependence on approach speed (Table 4.3)", "both")
    ax = axes[2]
    fin = [r for r in sweep_torque if math.isfinite(r["cap_over_tau_ref"])]
    c_x = [r["cap_over_tau_ref"] for r in fin]
    ax.plot(c_x, [r["bump_static_m"] for r in fin], "b^--", label="bump, static LP")
    if not quick:
        ax.plot(c_x, [r["bump_creep_m"] for r in fin], "go-", label="bump, pymunk creep")
    ax.plot(c_x, [r["bump_nominal_m"] for r in fin], "rv-", label="bump, pymunk nominal")
    ax.plot(c_x, [r["ditch_nominal_m"] for r in fin], "bv:", label="ditch, pymunk nominal")
    ax.axvline(tau_power / tau_ref, color="0.5", lw=0.8, label="average drive power as torque")
    _label(ax, "motor torque cap per axle / (r W / 2) [-]", "largest crossable size [m]", "Dependence on the motor torque cap")
    _save(fig, outdir / "sweeps.png")

    # ------------------------------------------------------------------ convergence
    dts = (1 / 120, 1 / 240) if quick else (1 / 120, 1 / 240, 1 / 480, 1 / 960)
    iters = (5, 20) if quick else (5, 10, 20, 40)
    slops = () if quick else (0.0005, 0.001, 0.002, 0.004)
    conv = []
    jobs = [("dt", dt, it, 0.002, "nominal") for dt in dts for it in iters]
    jobs += [("slop", 1 / 240, 20, sl, "nominal") for sl in slops]
    if not quick:
        jobs += [("dt", dt, 20, 0.002, "creep") for dt in dts[:3]]
    bar = progress_bar(len(jobs), desc="convergence", unit="setting", quiet=quiet)
    for kind, dt, it, sl, sp in jobs:
        s = PhysicsSettings(dt=dt, iterations=it, collision_slop=sl, speed=sp)
        row = {"study": kind, "speed": sp, "dt_s": dt, "steps_per_s": round(1 / dt), "iterations": it, "collision_slop_m": sl}
        for sh in (shapes if sp == "nominal" else ("bump",)):
            lo = hi = None
            if sp == "creep":
                ref = static_limit(m43, sh, tol=stol).limit
                lo, hi = ref - 0.02, ref + 0.02
            row[f"{sh}_m"] = _limit(t43, mission, sh, s, tol, lo=lo, hi=hi, model=m43).limit
        conv.append(row)
        bar.update(1)
    bar.close()
    _write_csv(outdir / "convergence.csv", conv)
    summary["convergence"] = conv
    log("convergence done")

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    ax = axes[0]
    for it, mk in zip(iters, "os^dv"):
        sel = [r for r in conv if r["study"] == "dt" and r["speed"] == "nominal" and r["iterations"] == it]
        ax.semilogx([r["steps_per_s"] for r in sel], [r["bump_m"] for r in sel], "r-" + mk, label=f"bump, {it} iterations")
        ax.semilogx([r["steps_per_s"] for r in sel], [r["ditch_m"] for r in sel], "b:" + mk, label=f"ditch, {it} iterations")
    sel = [r for r in conv if r["speed"] == "creep"]
    if sel:
        ax.semilogx([r["steps_per_s"] for r in sel], [r["bump_m"] for r in sel], "g-o", label="bump, creep, 20 iterations")
    _label(ax, "steps per second 1/dt [1/s]", "limit [m]", "Convergence over the time step and solver iterations", "both")
    ax = axes[1]
    sel = [r for r in conv if r["study"] == "slop"]
    if sel:
        for sh, c in (("bump", "r"), ("rock", "m"), ("ditch", "b")):
            ax.semilogx([1000 * r["collision_slop_m"] for r in sel], [r[f"{sh}_m"] for r in sel], c + "o-", label=sh)
        _label(ax, "collision slop [mm]", "limit at nominal speed [m]", "Sensitivity to the collision slop", "both")
    _save(fig, outdir / "convergence.png")

    # ------------------------------------------------------------------ delays
    fracs = (0.25, 0.5, 1.0) if quick else (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
    delay_rows, curves = [], {}
    dspeeds = ("nominal",) if quick else ("nominal", 0.2)
    for sp in dspeeds:
        for sh in shapes:
            c = measure_delays(t43, mission, sh, fractions=fracs, settings=PhysicsSettings(speed=sp), model=m43)
            curves[(sp, sh)] = c
            for y, dly, o in zip(c.sizes, c.delays, c.outcomes):
                delay_rows.append({"speed": sp, "shape": sh, "size_m": y, "delay_s": dly, "outcome": o, "y_star_m": c.y_star,
                                   "t_star_fit_s": c.t_star, "t_star_measured_s": c.t_star_measured, "r2_through_origin": c.r2,
                                   "power_law_exponent": c.exponent, "intercept_s": c.intercept, "slope_affine_s_per_m": c.slope_affine})
    _write_csv(outdir / "delays.csv", delay_rows)
    summary["delays"] = {f"{sp}/{sh}": c.to_dict() for (sp, sh), c in curves.items()}
    # for the analytic limits (y* = h, L): rocks stand for the bump class, as in calibrate_delays and the engine's terrain
    summary["t_star_calibration_nominal"] = {
        "for_traversability": "analytic", "bump_shape": "rock",
        "t_star_bump_s": max(curves[("nominal", "rock")].t_star, 0.0), "t_star_ditch_s": max(curves[("nominal", "ditch")].t_star, 0.0),
        "mission_t_star_bump_s": mission.delays.t_star_bump, "mission_t_star_ditch_s": mission.delays.t_star_ditch}
    fig, axes = plt.subplots(1, len(dspeeds), figsize=(6.5 * len(dspeeds), 4.6), squeeze=False)
    for ax, sp in zip(axes[0], dspeeds):
        for sh, c in (("bump", "r"), ("rock", "m"), ("ditch", "b")):
            cv = curves[(sp, sh)]
            y = np.array(cv.sizes)
            ax.plot(y, cv.delays, c + "o", label=f"{sh}: measured (p = {cv.exponent:.2f})")
            yy = np.linspace(0, y.max(), 50)
            ax.plot(yy, cv.slope * yy, c + "--", lw=1, label=f"{sh}: Eq. 3.2 fit, t* = {cv.t_star:.3f} s")
        vv = m43.nominal_velocity if sp == "nominal" else sp
        _label(ax, "obstacle size y (bump height, rock diameter, ditch length) [m]", "crossing delay t̂ [s]",
               f"Measured delay vs Eq. (3.2), approach {vv:.3g} m/s")
    _save(fig, outdir / "delays.png")
    log("delays done")

    # ------------------------------------------------------------------ trajectory snapshot
    snap_cases = [("nominal", nominal, 0.9 * rows[0]["bump_nominal_m"])]
    if not quick:
        snap_cases.append(("creep", creep, rows[0]["bump_creep_m"]))
    fig, axes = plt.subplots(len(snap_cases), 1, figsize=(11, 3.6 * len(snap_cases)), squeeze=False)
    snaps = []
    for ax, (name, s, h) in zip(axes[:, 0], snap_cases):
        res = simulate_crossing(m43, Obstacle("bump", h), s, record=max(1, int(0.02 / s.dt)) if name == "nominal" else int(0.5 / s.dt))
        tr = res.trajectory
        snaps.append({"case": name, "bump_m": h, "outcome": res.outcome, "time_s": res.time, "max_pitch_rad": res.max_pitch})
        ax.add_patch(plt.Rectangle((0, 0), h, h, color="0.55", label=f"box bump h = {h:.3f} m"))
        ax.axhline(0, color="0.3", lw=1)
        k = np.linspace(0, len(tr["t"]) - 1, 9).astype(int)
        cmap = plt.get_cmap("viridis")
        for j, i in enumerate(k):
            col = cmap(j / (len(k) - 1))
            for wx, wz in ((tr["front_x"][i], tr["front_z"][i]), (tr["rear_x"][i], tr["rear_z"][i])):
                ax.add_patch(plt.Circle((wx, wz), m43.r, fill=False, color=col, lw=1))
            ang = tr["angle"][i]
            c, sn = math.cos(ang), math.sin(ang)
            mid = (0.5 * (tr["front_x"][i] + tr["rear_x"][i]), 0.5 * (tr["front_z"][i] + tr["rear_z"][i]))
            hl, zb, zt = 0.5 * m43.body_length, m43.body_bottom - m43.r, m43.body_bottom - m43.r + m43.body_height
            pts = [(-hl, zb), (hl, zb), (hl, zt), (-hl, zt), (-hl, zb)]
            ax.plot([mid[0] + c * px - sn * pz for px, pz in pts], [mid[1] + sn * px + c * pz for px, pz in pts], color=col, lw=1.2,
                    label=f"t = {tr['t'][i]:.2f} s" if j in (0, len(k) - 1) else None)
        ax.plot(tr["x"], tr["z"], "k:", lw=0.8, label="chassis centre of mass")
        ax.set_aspect("equal")
        ax.set_xlim(tr["rear_x"][0] - 1.2 * m43.r, max(tr["front_x"].max(), h) + 1.2 * m43.r)
        ax.set_ylim(-0.05, max(tr["front_z"].max(), tr["z"].max()) + m43.r + 0.2)
        ax.set_xlabel("x, along the path [m]")
        ax.set_ylabel("z, height [m]")
        ax.set_title(f"Table 4.3 design crossing a {h:.3f} m box bump at {res.speed:.3g} m/s ({name}): {res.outcome}")
        ax.legend(fontsize=7, loc="upper left", ncol=2)
    _save(fig, outdir / "snapshot.png")
    summary["snapshots"] = snaps

    # ------------------------------------------------------------------ use in the simulator
    trav_rows = _traverse_comparison(t43, mission, quick, log, map_replicates, summary)
    if trav_rows:
        _write_csv(outdir / "traverse.csv", trav_rows)
        es = [r for r in trav_rows if "eslv_m_s" in r]
        ms = [r for r in trav_rows if "mission_time_s" in r]
        fig, axes = plt.subplots(1, 2 if ms else 1, figsize=(13 if ms else 8, 4.6), squeeze=False, gridspec_kw={"width_ratios": [3, 1] if ms else [1]})
        ax = axes[0, 0]
        ax.bar(range(len(es)), [r["eslv_m_s"] for r in es], color=["C0" if r["limits"] == "analytic" else "C3" for r in es],
               label="ESLV (blue: analytic limits, red: physics limits)")
        lo = [r["eslv_m_s"] - (r.get("eslv_lo_m_s") or r["eslv_m_s"]) for r in es]
        hi = [(r.get("eslv_hi_m_s") or r["eslv_m_s"]) - r["eslv_m_s"] for r in es]
        ax.errorbar(range(len(es)), [r["eslv_m_s"] for r in es], yerr=[lo, hi], fmt="none", ecolor="k", capsize=3,
                    label="95 % interval (Monte Carlo)")
        ax.set_xticks(range(len(es)), [f"{r['mode']}\n{r['limits']}" for r in es], fontsize=6)
        _label(ax, "traversal mode and limits used", "ESLV [m/s]", "Table 4.3 design: ESLV with analytic vs pymunk (nominal-speed) limits")
        if ms:
            ax = axes[0, 1]
            ax.bar(range(len(ms)), [r["mission_time_s"] / 3600 for r in ms], yerr=[2 * r["mission_time_se_s"] / 3600 for r in ms],
                   color=["C0" if r["limits"] == "analytic" else "C3" for r in ms], capsize=3, label="mean ± 2 SE")
            ax.set_xticks(range(len(ms)), [r["limits"] for r in ms], fontsize=6, rotation=15)
            _label(ax, "limits used", "mission completion time [h]", "12-robot coring mission")
        _save(fig, outdir / "traverse.png")
    summary["traverse"] = trav_rows
    summary["elapsed_s"] = time.perf_counter() - t_start
    from rovsim.io.jsonout import dumps  # strict JSON: NaN and inf become null

    (outdir / "summary.json").write_text(dumps(summary, indent=1) + "\n", encoding="utf-8")
    log(f"done: {outdir}")
    return summary


def _traverse_comparison(design, mission, quick, log, map_replicates=10, summary=None) -> list:
    """ESLV and travel time with analytic vs physics limits (rovsim.sim.traverse), [] if it is not available."""
    try:
        from rovsim.sim import traverse as tv
    except ImportError:  # pragma: no cover - the traversal engine is part of the package now
        log("rovsim.sim.traverse not available: no simulator comparison")
        return []
    from rovsim.physics.delays import calibrate_delays
    from rovsim.physics.limits import physics_traversability

    phys = physics_traversability(design, mission, tol=2e-2 if quick else 1e-3)
    # t* on the scale the engine charges it: measured on rocks and ditches up to the physics limits (y* of Eq. 3.2)
    cal = calibrate_delays(design, mission, fractions=(0.25, 0.5, 1.0) if quick else (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0),
                           traversability=phys)
    log(f"calibrated for the physics limits: t*_bump {cal.t_star_bump:.4f} s (rocks to {cal.y_star_bump:.4f} m), "
        f"t*_ditch {cal.t_star_ditch:.4f} s (ditches to {cal.y_star_ditch:.4f} m)")
    if summary is not None:
        summary["t_star_calibration_physics"] = cal.to_dict()
    m_cal = mission.replace(origin="t* calibrated for the physics limits",
                            **{"delays.t_star_bump": cal.t_star_bump, "delays.t_star_ditch": cal.t_star_ditch})
    cases = [("analytic", None, mission), ("physics", phys, mission), ("physics + calibrated t*", phys, m_cal)]
    rows = _mission_time_comparison(design, cases, quick, log)
    n, D = (20, 200.0) if quick else (400, 1000.0)
    base_T = None
    for name, trav, m in cases:
        ref = tv.analytic_reference(design, m, trav)
        row = {"mode": "closed form (Table 3.4)", "limits": name, "eslv_m_s": ref.eslv, "K_c": ref.K_c, "K_m": ref.K_m,
               "time_per_km_s": 1000.0 * ref.time_per_m,
               "bump_limit_m": design.h if trav is None else trav.bump_limit, "ditch_limit_m": design.L if trav is None else trav.ditch_limit,
               "rock_limit_m": None if trav is None else trav.rock_limit,
               "t_star_bump_s": m.delays.t_star_bump, "t_star_ditch_s": m.delays.t_star_ditch}
        rows.append(row)
        b = tv.simulate_thesis(design, m, D, n, rng=2024, traversability=trav, progress=False)
        est = b.eslv()
        T, se = b.mean_time()
        rows.append({"mode": f"thesis Monte Carlo ({n} x {D:g} m)", "limits": name, "eslv_m_s": est["eslv"], "eslv_lo_m_s": est["lo"],
                     "eslv_hi_m_s": est["hi"], "time_per_km_s": 1000.0 * T / D, "time_per_km_se_s": 1000.0 * se / D,
                     "t_star_bump_s": m.delays.t_star_bump, "t_star_ditch_s": m.delays.t_star_ditch})
        if not quick and map_replicates > 0:  # about 25 s per 100-m replicate on a 2-core machine
            bm = tv.simulate_map(design, m, 100.0, map_replicates, rng=2024, traversability=trav, progress=False)
            em = bm.eslv()
            Tm, sem = bm.mean_time()
            rows.append({"mode": f"map Monte Carlo ({map_replicates} x 100 m)", "limits": name, "eslv_m_s": em["eslv"], "eslv_lo_m_s": em["lo"],
                         "eslv_hi_m_s": em["hi"], "time_per_km_s": 10.0 * Tm, "time_per_km_se_s": 10.0 * sem,
                         "t_star_bump_s": m.delays.t_star_bump, "t_star_ditch_s": m.delays.t_star_ditch})
        log(f"traverse with {name} limits: ESLV {ref.eslv:.4f} m/s (closed form), {est['eslv']:.4f} m/s (thesis MC)")
    for r in rows:
        base = next(x for x in rows if x["mode"] == r["mode"] and x["limits"] == "analytic")
        key = "mission_time_s" if "mission_time_s" in r else "time_per_km_s"
        r["time_ratio_vs_analytic"] = r[key] / base[key]
    return rows


def _mission_time_comparison(design, cases, quick, log) -> list:
    """Completion time of the 12-robot coring mission (Table 4.3 design, makespan plan) with each set of limits.

    The plan is made once from the analytic ESLV and kept, so the difference is the
    traversal alone (rovsim.study.run.simulate_plan, thesis-mode terrain, serial executor).
    """
    try:
        from rovsim.runtime.parallel import ExecutorOptions
        from rovsim.study.run import plan_team, simulate_plan
    except ImportError:  # pragma: no cover - the executor is part of the package now
        log("rovsim.study.run not available: no mission-time comparison")
        return []
    from rovsim.model.evaluation import evaluate

    team = 12
    mission0 = cases[0][2]
    plan, _ = plan_team(mission0, team, evaluate(design, mission0, team).eslv)
    n = 4 if quick else 40
    rows = []
    for name, trav, m in cases:
        T, _ = simulate_plan(m, design, plan, replicates=n, seed=2024, traversability=trav,
                             executor=ExecutorOptions(executor="serial", progress=False), progress=False)
        rows.append({"mode": f"mission, {team} robots, makespan plan ({n} replicates, thesis terrain)", "limits": name,
                     "mission_time_s": float(T.mean()), "mission_time_se_s": float(T.std(ddof=1) / np.sqrt(n)),
                     "t_star_bump_s": m.delays.t_star_bump, "t_star_ditch_s": m.delays.t_star_ditch})
        log(f"mission with {name} limits: {T.mean() / 3600:.3f} h (SE {T.std(ddof=1) / np.sqrt(n) / 3600:.4f} h)")
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("outdir", type=Path, help="output directory (created)")
    p.add_argument("--quick", action="store_true", help="tiny configuration for the smoke test")
    p.add_argument("--teams", default="4,8,12,16", help="team sizes of the optimized designs (default 4,8,12,16)")
    p.add_argument("--starts", type=int, default=8, help="optimizer starts per team size (default 8)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument("--map-replicates", type=int, default=10,
                   help="map-mode replicates (100 m each, about 25 s apiece per case) in the traverse comparison; 0 skips map mode (default 10)")
    a = p.parse_args(argv)
    if a.map_replicates < 0:
        p.error(f"--map-replicates {a.map_replicates}: expected an integer >= 0")
    teams = tuple(int(t) for t in a.teams.split(",") if t.strip())
    run(a.outdir, quick=a.quick, teams=teams, starts=a.starts, quiet=a.quiet, map_replicates=a.map_replicates)
    return 0


if __name__ == "__main__":
    sys.exit(main())
