"""Simulated ESLV (thesis mode and map mode) against the closed form, Table 4.3 design and 30 variants.

Usage::

    python validation/eslv_vs_mc.py OUTDIR [--quick] [--seed S] [--quiet]

For every case (the Table 4.3 design on the Viking Lander 1 terrain, then 30
terrains x limits from easy to hard: rock/ditch density L, slope σ, and either
the design's own limits or reduced ones that push K_m above 0.7) it runs

* thesis mode: replicates of a straight leg through the renewal process; the
  closed form is exact for it, so |sim - analytic| < 4 SE is expected in every
  case (a failure is a bug in one of the two);
* map mode: replicates of a straight leg across a sampled terrain map with
  real detours; its departure from the analytic ESLV is measured, not tuned.

Writes into OUTDIR: ``eslv_vs_mc.csv`` (one row per case and mode),
``per_class.csv`` (simulated N and T̂ per class against Table 3.4),
``eslv_vs_mc.png`` (analytic against simulated ESLV, 95 % CI bars, y = x) and
``summary.md``.  ``--quick`` runs two low-density cases with tiny legs (the smoke test).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

CLASSES = ("usc", "usm", "dsc", "dsm", "bc", "bm", "dc", "dm")


def cases(mission, design, quick=False):
    """(name, mission, traversability or None) for the Table 4.3 case and the grid of variants."""
    from rovsim.sim.traversability import Traversability

    out = [("table43-viking1", mission, None)]
    dens = (0.1, 0.5, 1.0, 2.0, 5.61)
    sigmas = (10.0, 24.98, 35.0)
    limits = {"own": None, "weak": Traversability(0.5, 0.4, 0.02, 0.1)}
    if quick:
        dens, sigmas, limits = (0.5,), (10.0,), {"own": None, "weak": limits["weak"]}
    for L in dens:
        for sg in sigmas:
            m = mission.replace(**{"terrain.bump_L": L, "terrain.ditch_L": L, "terrain.slope_sigma": math.radians(sg)})
            for lname, trav in limits.items():
                out.append((f"L{L:g}-sigma{sg:g}-{lname}", m, trav))
    return out[1:4] if quick else out


def _row(name, mode, m, trav, design, batch, ref, wall):
    est = batch.eslv()
    se = est["se"]
    z = (est["eslv"] - ref.eslv) / se if (se and math.isfinite(se) and se > 0) else float("nan")
    n_avoid = sum(int(batch.counts[c][batch.ok].sum()) for c in ("usm", "dsm", "bm", "dm"))
    extra = float((batch.distance - batch.straight_distance)[batch.ok].sum())
    groups = batch.info.get("groups")
    n_groups = int(np.sum([g for g, ok in zip(groups, batch.ok) if ok])) if groups else 0
    t = m.terrain
    return {
        "case": name, "mode": mode, "bump_L_per_m2": t.bump_L, "slope_sigma_deg": math.degrees(t.slope_sigma),
        "limits": "own" if trav is None else "weak", "K_c": ref.K_c, "K_m": ref.K_m,
        "eslv_analytic": ref.eslv, "eslv_sim": est["eslv"], "ci_lo": est["lo"], "ci_hi": est["hi"], "se": se, "z": z,
        "ratio_sim_over_analytic": est["eslv"] / ref.eslv if ref.eslv > 0 else float("nan"),
        "n_ok": est["n"], "n_not_ok": est["n_not_ok"], "distance_m": float(batch.straight_distance.mean()),
        "extra_per_avoided_m": extra / n_avoid if n_avoid else float("nan"),
        "avoided_per_group": n_avoid / n_groups if n_groups else float("nan"),
        "wall_s": wall,
    }


def _map_batch(tv, design, m, D, n, root, trav, budget, kw):
    """Map-mode replicates 0, 1, ... of ``root`` until ``n`` are done or ``budget`` seconds have passed (at least 2).

    Near the blocking density a replicate can take minutes; the budget bounds
    the run, and the number of replicates actually run is reported.
    """
    t0 = time.perf_counter()
    results = []
    for r in tv.iter_map(design, m, D, n, root, trav, **kw):
        results.append(r)
        if len(results) >= 2 and time.perf_counter() - t0 > budget:
            break
    v = results[0].nominal_velocity
    t = trav if trav is not None else None
    return tv.TraverseBatch.from_results(results, "map", v, 0, (t.to_dict() if t is not None else {}))


def run(outdir: Path, quick=False, seed=0, quiet=False, map_budget=60.0):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import rovsim
    from rovsim.sim import traverse as tv

    mission = rovsim.load_mission(rovsim.io.mission.MISSIONS_DIR / "mars_viking1.toml")
    design = rovsim.named_design("thesis-table-4.3")
    outdir.mkdir(parents=True, exist_ok=True)
    if quick:
        thesis_D, thesis_n, map_D, map_n = 100.0, 20, 20.0, 2
    else:
        thesis_D, thesis_n, map_D, map_n = 1000.0, 200, 200.0, 12
    # map mode: a leg whose blocked region reaches 16 m sideways is declared "blocked" (see docs/simulator.md)
    map_kw = {}
    rows, pc_rows = [], []
    all_cases = cases(mission, design, quick)
    for k, (name, m, trav) in enumerate(all_cases):
        ref = tv.analytic_reference(design, m, trav)
        for mode in ("thesis", "map"):
            t0 = time.perf_counter()
            if mode == "thesis":
                batch = tv.simulate_thesis(design, m, thesis_D, thesis_n, rng=np.random.SeedSequence([seed, k]),
                                           traversability=trav, progress=False)
            else:
                batch = _map_batch(tv, design, m, map_D, map_n, np.random.SeedSequence([seed, k, 1]), trav, map_budget, map_kw)
            wall = time.perf_counter() - t0
            row = _row(name, mode, m, trav, design, batch, ref, wall)
            row["eta_avoided"] = filling_factor(design, m, trav)
            rows.append(row)
            if batch.ok.any():
                for c, e in batch.per_class().items():
                    pc_rows.append({"case": name, "mode": mode, "class": c, "N_sim_per_m": e["N"][0], "N_se": e["N"][1],
                                    "N_table_3_4": ref.N[c], "T_hat_sim_s": e["T_hat"][0], "T_hat_se": e["T_hat"][1],
                                    "T_hat_table_3_4": ref.T_hat[c]})
            if not quiet:
                print(f"[{k + 1}/{len(all_cases)}] {name:28s} {mode:6s} K_m {ref.K_m:.3f} analytic {ref.eslv:.4f}"
                      f" sim {row['eslv_sim']:.4f} z {row['z']:+.2f} ok {row['n_ok']}/{row['n_ok'] + row['n_not_ok']} ({wall:.1f} s)",
                      file=sys.stderr, flush=True)
    _write_csv(outdir / "eslv_vs_mc.csv", rows)
    _write_csv(outdir / "per_class.csv", pc_rows)
    _figure(plt, outdir / "eslv_vs_mc.png", rows)
    _summary(outdir / "summary.md", rows, pc_rows, thesis_D, thesis_n, map_D, map_n, quick)
    return rows


def _write_csv(path, rows):
    if not rows:
        path.write_text("")
        return
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def _figure(plt, path, rows):
    fig, ax = plt.subplots(figsize=(6.5, 6))
    hi = max(max(r["eslv_analytic"] for r in rows), max(r["eslv_sim"] for r in rows if math.isfinite(r["eslv_sim"]))) * 1.05
    ax.plot([0, hi], [0, hi], "k-", lw=0.8, label="y = x")
    stuck = [r for r in rows if r["mode"] == "map" and r["n_ok"] == 0]
    if stuck:
        ax.plot([r["eslv_analytic"] for r in stuck], [0.0] * len(stuck), "x", color="C3", ms=6,
                label="map mode: every leg blocked (plotted at 0)")
    for mode, mk, col in (("thesis", "o", "C0"), ("map", "s", "C3")):
        sel = [r for r in rows if r["mode"] == mode and r["n_ok"] > 0]
        x = np.array([r["eslv_analytic"] for r in sel])
        y = np.array([r["eslv_sim"] for r in sel])
        lo = np.array([r["ci_lo"] if math.isfinite(r["ci_lo"]) else r["eslv_sim"] for r in sel])
        up = np.array([r["ci_hi"] if math.isfinite(r["ci_hi"]) else r["eslv_sim"] for r in sel])
        ax.errorbar(x, y, yerr=[np.maximum(y - lo, 0), np.maximum(up - y, 0)], fmt=mk, ms=4, color=col, capsize=2,
                    label=f"{mode} mode (95 % CI)", mfc="none" if mode == "map" else col)
    ax.set_xlabel("analytic ESLV, Eq. (3.15) [m/s]")
    ax.set_ylabel("simulated ESLV = D / mean time [m/s]")
    ax.set_title(f"ESLV: closed form vs Monte Carlo (Table 4.3 design, {len(rows) // 2} cases)")
    ax.set_xlim(0, hi)
    ax.set_ylim(0, hi)
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


#: Continuum percolation threshold of equal discs, filling factor η_c (Quintanilla, Torquato & Ziff 2000, J. Phys. A 33 L399).
ETA_C_DISCS = 1.128


def filling_factor(design, mission, trav=None) -> float:
    """Filling factor η of the discs map mode must drive round (untraversable rocks and ditches), [-].

    A rock or ditch of size y blocks the robot's centre within R = (w + y)/2
    of its centre (w = C + 2 b_w, the footprint width).  Obstacles larger than
    the limit y* have density L e^{-s y*} (Eq. 2.2) and sizes y* + Exp(s)
    (Eq. 2.6), so with a = w + y*,
    η = L e^{-s y*} π E[R²] = L e^{-s y*} (π/4)(a² + 2a/s + 2/s²), summed over
    rocks and ditches.  Blocked slope cells are not included.
    """
    t = mission.terrain
    w = design.C + 2.0 * design.b_w
    y_b = design.h if trav is None else trav.rock_or_bump_limit
    y_d = design.L if trav is None else trav.ditch_limit
    eta = 0.0
    for L, s, y in ((t.bump_L, t.bump_s, y_b), (t.ditch_L, t.ditch_s, y_d)):
        a = w + y
        eta += L * math.exp(-s * y) * math.pi / 4.0 * (a * a + 2.0 * a / s + 2.0 / (s * s))
    return eta


def departure_lines(mp, pc_rows) -> list:
    """The map-mode departures from the analytic metric, measured in this run: one sentence per assumption.

    ``mp`` are the map-mode rows of :func:`run` (with ``eta_avoided``),
    ``pc_rows`` the per-class rows.  Every sentence is chosen by the numbers;
    a check with no data says so.
    """
    out = ["## Where map mode departs from the analytic metric (measured in this run)", ""]
    pm = [p for p in pc_rows if p["mode"] == "map"]
    zs = [abs(p["N_sim_per_m"] - p["N_table_3_4"]) / p["N_se"] for p in pm
          if p["class"] in ("bc", "dc") and p["N_se"] and math.isfinite(p["N_se"]) and p["N_se"] > 0]
    if zs:
        n_out = sum(z >= 4 for z in zs)
        out.append(f"* **Path width (crossed obstacles).** Map-mode encounter rates of crossed rocks and ditches (bc, dc) against"
                   f" Table 3.4: largest |z| = {max(zs):.2f} over {len(zs)} class-case pairs; "
                   + ("all within 4 SE." if n_out == 0 else f"{n_out} outside 4 SE: map mode meets crossed obstacles at another rate."))
    else:
        out.append("* **Path width (crossed obstacles).** No map-mode crossed-obstacle rate with a standard error in this run.")
    ratios = [p["T_hat_sim_s"] / p["T_hat_table_3_4"] for p in pm if p["class"] == "bm" and p["T_hat_table_3_4"] > 0
              and math.isfinite(p["T_hat_sim_s"]) and p["T_hat_sim_s"] > 0]
    if ratios:
        med = float(np.median(ratios))
        out.append(f"* **Detour length.** Map-mode delay per avoided rock over Table 3.4's (π−2)y/(2v): median {med:.2f}, range"
                   f" {min(ratios):.2f}–{max(ratios):.2f} over {len(ratios)} cases; on the median the map detours are "
                   + ("shorter than" if med < 1 else ("longer than" if med > 1 else "as long as")) + " the thesis's semicircles.")
    else:
        out.append("* **Detour length.** No avoided rock in a finished map leg in this run.")
    groups = [r["avoided_per_group"] for r in mp if math.isfinite(r["avoided_per_group"])]
    if groups:
        out.append(f"* **Independent detours.** Obstacles avoided per detour: {min(groups):.2f}–{max(groups):.2f} over {len(groups)} cases; "
                   + ("every detour went round a single obstacle, as the thesis assumes." if max(groups) <= 1.0 else
                      "some detours went round groups of obstacles, which the thesis counts as independent detours."))
    else:
        out.append("* **Independent detours.** No detour in a finished map leg in this run.")
    blocked = [r for r in mp if r["n_not_ok"] > 0]
    done = [r for r in mp if r["n_not_ok"] == 0]
    eta_line = (f"* **Blocking.** η is the filling factor of the inflated discs of the untraversable rocks and ditches (slope cells not"
                f" included; equal-disc continuum percolation at η_c = {ETA_C_DISCS}).  ")
    if blocked:
        lo = min(r["eta_avoided"] for r in blocked)
        eta_line += (f"{len(blocked)} of {len(mp)} cases had blocked legs, at η = {lo:.2f}–{max(r['eta_avoided'] for r in blocked):.2f}"
                     f" (lowest {lo / ETA_C_DISCS:.2f} η_c)")
        eta_line += (f"; in the cases where every leg finished η was at most {max(r['eta_avoided'] for r in done):.2f}." if done else
                     "; no case finished every leg.")
        if done and max(r["eta_avoided"] for r in done) > lo:
            eta_line += "  The two ranges overlap, so η from rocks and ditches alone does not separate blocked from finished cases."
    else:
        eta_line += f"No case had a blocked leg (η up to {max((r['eta_avoided'] for r in mp), default=float('nan')):.2f})."
    out.append(eta_line)
    return out


def _summary(path, rows, pc_rows, thesis_D, thesis_n, map_D, map_n, quick):
    th = [r for r in rows if r["mode"] == "thesis"]
    mp = [r for r in rows if r["mode"] == "map"]
    within = [r for r in th if math.isfinite(r["z"]) and abs(r["z"]) < 4]
    zmax = max((abs(r["z"]) for r in th if math.isfinite(r["z"])), default=float("nan"))
    pc_th = [p for p in pc_rows if p["mode"] == "thesis" and p["N_se"] and math.isfinite(p["N_se"]) and p["N_se"] > 0]
    pc_z = [abs(p["N_sim_per_m"] - p["N_table_3_4"]) / p["N_se"] for p in pc_th]
    lines = [
        "# ESLV: closed form vs Monte Carlo" + (" (quick smoke run)" if quick else ""),
        "",
        f"Thesis mode: {thesis_n} replicates of a {thesis_D:g} m leg per case; map mode: up to {map_n} replicates (fewer when a"
        f" case passed its time budget; the table gives the count) of a {map_D:g} m leg on its own map (random heading);"
        " a leg is 'blocked' when its detours need more than 16 m of sideways room.",
        "",
        "## Thesis mode (tests the algebra)",
        "",
        f"{len(within)}/{len(th)} cases within 4 SE of the closed form; largest |z| = {zmax:.2f}."
        f"  Per-class encounter rates N vs Table 3.4: largest |z| = {max(pc_z, default=float('nan')):.2f}"
        f" over {len(pc_z)} class-case pairs.",
        "",
        "## Map mode (tests the assumptions)",
        "",
        "| case | K_m | η | analytic | map sim [95 % CI] | sim/analytic | blocked | extra m per avoided | avoided per detour |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in mp:
        lines.append(f"| {r['case']} | {r['K_m']:.3f} | {r['eta_avoided']:.3f} | {r['eslv_analytic']:.4f} |"
                     f" {r['eslv_sim']:.4f} [{r['ci_lo']:.4f}, {r['ci_hi']:.4f}]"
                     f" | {r['ratio_sim_over_analytic']:.3f} | {r['n_not_ok']}/{r['n_ok'] + r['n_not_ok']} |"
                     f" {r['extra_per_avoided_m']:.3f} | {r['avoided_per_group']:.2f} |")
    ok = [r for r in mp if r["n_not_ok"] == 0 and math.isfinite(r["ratio_sim_over_analytic"])]
    blocked = [r for r in mp if r["n_not_ok"] > 0]
    if ok:
        ratios = np.array([r["ratio_sim_over_analytic"] for r in ok])
        lines += ["", f"Where every map leg finished ({len(ok)} cases) sim/analytic ranges {ratios.min():.3f} to {ratios.max():.3f}"
                  f" (median {np.median(ratios):.3f}).  {len(blocked)} cases had blocked legs."]
    lines += [""] + departure_lines(mp, pc_rows)
    path.write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("outdir", type=Path)
    p.add_argument("--quick", action="store_true", help="two low-density cases, tiny legs (smoke test)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--map-budget", type=float, default=60.0, metavar="S",
                   help="wall-clock seconds per case for map-mode replicates (at least 2 are run; default 60)")
    a = p.parse_args(argv)
    rows = run(a.outdir, a.quick, a.seed, a.quiet, a.map_budget)
    bad = [r["case"] for r in rows if r["mode"] == "thesis" and not (math.isfinite(r["z"]) and abs(r["z"]) < 4)]
    print(json.dumps({"cases": len(rows) // 2, "thesis_outside_4se": bad, "outdir": str(a.outdir)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
