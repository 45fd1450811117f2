"""Where does ESLV hold?  Map-mode Monte Carlo (the leg planner) against the closed form.

Usage::

    python validation/eslv_vs_map.py OUTDIR [--quick] [--leg LENGTH_M] [--replicates N] [--seed S]

For each design (Table 4.3 and the CESLV optima for 8, 12 and 16 robots, from
:func:`rovsim.optimize.design.optimize_teams`), each rock/ditch density
L ∈ {0.25, 0.5, 1, 2, 3, 4, 5.61, 8} m^-2 (both kinds; the other Viking
Lander 1 statistics kept) and each knowledge mode (full map; sensing radius
3 m), N replicates of a straight leg each on its own map
(:func:`rovsim.sim.map.agent.simulate_map`).  Reported per case: simulated
ESLV with its 95 % CI against the analytic ESLV (Eq. 3.15), the ratio per
obstacle class (simulated N·T̂ / Table 3.4 N·T̂), the legs blocked (with a
certificate) and unresolved (no path and no certificate), the
tortuosity (driven / straight distance) and the covering number of the keep-
out discs, computed from the sampled maps (Σ π R² / area over the leg's
first 50 m x ±10 m, R = (y + C + 2 b_w)/2).

Writes OUTDIR/eslv_vs_map.json, OUTDIR/eslv_vs_map.png (ratio vs density per
design and mode) and OUTDIR/summary.md, whose sentences are computed from
the numbers of this run.  Sensing-mode legs are at most 100 m (a replan
every 3 m makes that mode ~10x slower).  ``--quick``: Table 4.3 only, L ∈ {0.25, 1, 5.61},
60 m legs, 2 replicates (a smoke test, not a finding).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

DENSITIES = (0.25, 0.5, 1.0, 2.0, 3.0, 4.0, 5.61, 8.0)
QUICK_DENSITIES = (0.25, 1.0, 5.61)


def _designs(mission, quick):
    from rovsim.model.robot import named_design

    out = {"table_4_3": named_design("thesis-table-4.3")}
    if quick:
        return out
    from rovsim.optimize.design import optimize_teams

    for r, td in sorted(optimize_teams(mission, (8, 12, 16), starts=16, seed=0).items()):
        if td.design is not None:
            out[f"ceslv_{r}"] = td.design
    return out


def covering_number(design, mission, seed, heading, size=(50.0, 10.0)) -> float:
    """Σ π R² / area of the keep-out discs with centres in the leg's first ``size`` = (length, half-width) [m]."""
    from rovsim.sim.leg_params import check_traversability, leg_params
    from rovsim.sim.map.path_planner import LegFrame
    from rovsim.runtime.seeds import child, root_seed_sequence
    from rovsim.sim.map.terrain_map import BUMP, TerrainMap

    p = leg_params(design, mission, check_traversability(None, design))
    tmap = TerrainMap.for_design(mission, child(root_seed_sequence(seed), 0), design)
    L, W = size
    B = (L * math.cos(heading), L * math.sin(heading))
    obs = tmap.obstacles_near_segment((0.0, 0.0), B, W)
    t, d = LegFrame((0.0, 0.0), B).to_leg(obs["x"], obs["y"])
    inside = (t >= 0) & (t <= L) & (np.abs(d) <= W)
    lim = np.where(obs["kind"] == BUMP, p.bump_limit, p.ditch_limit)
    R = 0.5 * (obs["diameter"] + p.width)
    ko = inside & (obs["diameter"] > lim)
    return float(np.sum(math.pi * R[ko] ** 2) / (L * 2 * W))


def run_case(design, mission, leg, n, seed, sensing):
    from rovsim.sim.map.path_planner import DEFAULT_SENSING_RADIUS, PlannerOptions
    from rovsim.runtime.seeds import replicate_seeds
    from rovsim.sim.thesis.engine import analytic_reference
    from rovsim.sim.map.agent import simulate_map

    opts = PlannerOptions(sensing_radius=DEFAULT_SENSING_RADIUS if sensing else None)
    t0 = time.perf_counter()
    b = simulate_map(design, mission, leg, n, rng=seed, planner=opts, progress=False)
    wall = time.perf_counter() - t0
    ref = analytic_reference(design, mission)
    est = b.eslv()
    pc = b.per_class()
    ratio = {}
    for c in pc:
        nt = pc[c]["NT"][0]
        a = ref.N[c] * ref.T_hat[c]
        ratio[c] = (nt / a) if (nt is not None and a > 0) else None
    ok = b.ok
    cover = [covering_number(design, mission, ss, h) for ss, h in
             zip(replicate_seeds(seed, n), b.info.get("heading_rad", [0.0] * n))]
    return {
        "eslv_sim": est["eslv"], "eslv_lo": est["lo"], "eslv_hi": est["hi"], "eslv_analytic": ref.eslv,
        "ratio": (est["eslv"] / ref.eslv) if est["eslv"] is not None else None,
        "ratio_per_class": ratio, "n": b.n, "n_ok": est["n"],
        "blocked": int(np.sum(b.status == "blocked")), "unresolved": int(np.sum(b.status == "unresolved")),
        "not_finished": est["not_finished"],
        "tortuosity": float(np.mean(b.distance[ok] / b.straight_distance[ok])) if ok.any() else None,
        "covering_number": float(np.mean(cover)), "wall_s": wall,
    }


def summary(rows) -> str:
    lines = ["# ESLV against map-mode Monte Carlo", ""]
    lines.append("| design | knowledge | L [1/m²] | covering | ESLV sim [m/s] (95 % CI) | analytic | ratio | blocked (certified) | unresolved | tortuosity |")
    lines.append("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        sim = "undefined" if r["eslv_sim"] is None else (
            f"{r['eslv_sim']:.3f}" + ("" if r["eslv_lo"] is None or r["eslv_hi"] is None else f" ({r['eslv_lo']:.3f}–{r['eslv_hi']:.3f})"))
        rat = "—" if r["ratio"] is None else f"{r['ratio']:.3f}"
        tor = "—" if r["tortuosity"] is None else f"{r['tortuosity']:.3f}"
        lines.append(f"| {r['design']} | {r['knowledge']} | {r['L']:g} | {r['covering_number']:.2f} | {sim} | {r['eslv_analytic']:.3f} |"
                     f" {rat} | {r['blocked']}/{r['n']} | {r['unresolved']}/{r['n']} | {tor} |")
    lines.append("")
    for d in sorted({r["design"] for r in rows}):
        for k in ("full", "sensing"):
            sel = [r for r in rows if r["design"] == d and r["knowledge"] == k]
            if not sel:
                continue
            within = [r["L"] for r in sel if r["eslv_lo"] is not None and r["eslv_hi"] is not None
                      and r["eslv_lo"] <= r["eslv_analytic"] <= r["eslv_hi"]]
            off = [(r["L"], r["ratio"]) for r in sel if r["ratio"] is not None and r["L"] not in within]
            stopped = [(r["L"], r["blocked"], r["unresolved"], r["n"]) for r in sel if r["blocked"] or r["unresolved"]]
            s = f"* {d}, {k} knowledge: the analytic ESLV lies inside the simulated 95 % CI " + (
                "at L = " + ", ".join(f"{x:g}" for x in within) if within else "at no density of the sweep") + "."
            if off:
                s += " Elsewhere the ratio simulated/analytic is " + ", ".join(f"{q:.3f} at L = {x:g}" for x, q in off) + "."
            if stopped:
                s += " Legs did not finish at " + ", ".join(
                    f"L = {x:g} ({nb}/{n} blocked with a certificate, {nu}/{n} unresolved)" for x, nb, nu, n in stopped) + "."
            lines.append(s)
    for d in sorted({r["design"] for r in rows}):
        pairs = {}
        for r in rows:
            if r["design"] == d and r["eslv_sim"] is not None:
                pairs.setdefault(r["L"], {})[r["knowledge"]] = r["eslv_sim"]
        cost = [(L, v["full"] / v["sensing"]) for L, v in sorted(pairs.items()) if "full" in v and "sensing" in v]
        if cost:
            lines.append(f"* {d}: cost of limited perception (ESLV full / sensing) " +
                         ", ".join(f"{c:.3f} at L = {L:g}" for L, c in cost) + ".")
    return "\n".join(lines) + "\n"


def figure(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for d in sorted({r["design"] for r in rows}):
        for k, ls in (("full", "-"), ("sensing", "--")):
            sel = sorted((r for r in rows if r["design"] == d and r["knowledge"] == k and r["ratio"] is not None), key=lambda r: r["L"])
            if sel:
                ax.plot([r["L"] for r in sel], [r["ratio"] for r in sel], ls, marker="o", label=f"{d} ({k})")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlabel("rock and ditch density L [1/m²]")
    ax.set_ylabel("ESLV map mode / analytic")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdir", type=Path)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--leg", type=float, default=None, help="leg length [m] (default 300; 60 with --quick)")
    ap.add_argument("--replicates", type=int, default=None, help="replicates per case (default 6; 2 with --quick)")
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--densities", default=None, help="comma-separated densities L [1/m²] instead of the sweep")
    a = ap.parse_args(argv)
    from rovsim.io.mission import MISSIONS_DIR, load_mission

    base = load_mission(MISSIONS_DIR / "mars_viking1.toml")
    leg = a.leg or (60.0 if a.quick else 300.0)
    n = a.replicates or (2 if a.quick else 6)
    if n < 2:
        ap.error(f"--replicates {n}: at least 2 (a confidence interval needs two)")
    designs = _designs(base, a.quick)
    rows = []
    dens = tuple(float(x) for x in a.densities.split(",")) if a.densities else (QUICK_DENSITIES if a.quick else DENSITIES)
    for L in dens:
        m = base.replace(**{"terrain.bump_L": L, "terrain.ditch_L": L})
        for name, d in designs.items():
            for sensing in (False, True):
                r = run_case(d, m, leg if not sensing else min(leg, 100.0), n, a.seed, sensing)
                r.update(design=name, knowledge="sensing" if sensing else "full", L=L, leg_m=leg if not sensing else min(leg, 100.0))
                rows.append(r)
                print(f"{name:10s} {r['knowledge']:8s} L={L:<5g} ratio {r['ratio']} blocked {r['blocked']}/{r['n']} unresolved {r['unresolved']}/{r['n']}"
                      f" covering {r['covering_number']:.2f} ({r['wall_s']:.0f} s)", flush=True)
    a.outdir.mkdir(parents=True, exist_ok=True)
    (a.outdir / "eslv_vs_map.json").write_text(json.dumps({"leg_m": leg, "replicates": n, "seed": a.seed, "rows": rows}, indent=2))
    figure(rows, a.outdir / "eslv_vs_map.png")
    (a.outdir / "summary.md").write_text(summary(rows))
    print((a.outdir / "summary.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
