"""Fit the calibrated ESLV (rovsim/model/eslv_calibrated.py) on map-mode runs and test it on held-out cases.

Usage::

    python validation/eslv_calibration.py OUTDIR [--quick] [--rebuild SWEEP_JSON DEFAULT_RUN_DIR] [--write-module]

Data (full-knowledge map mode, Viking Lander 1 statistics with rock and ditch
density L varied): validation/data/eslv_calibration_data.json, built by
``--rebuild`` from

* the ``validation/eslv_vs_map.py`` sweep (designs Table 4.3 and the CESLV
  optima of 8, 12 and 16 robots x L in {0.25, 0.5, 1, 2, 3, 4, 5.61, 8} m^-2,
  6 legs of 300 m each, seed 2024): map ESLV with its 95 % CI, tortuosity and
  the per-class delays relative to Table 3.4;
* the map-fidelity segment samples of a default ``rovsim run`` (the optimal
  designs of teams 1-16 at L = 5.61 m^-2, 100 legs of 400 m each):
  ESLV = 400 m / mean time of the finished legs, tortuosity = mean driven / 400 m.

A case enters only with at least two finished legs (a CI needs two).

Split.  Training designs: Table 4.3, the 8- and 16-robot optima and the optima
of the odd teams 1, 3, ..., 15 of the default run; training densities: 0.25, 1,
3, 5.61, 8 m^-2.  The fit uses only cases whose design AND density are both in
training (and whose legs all finished).  Every other case is held out: a new
design (the 12-robot optimum, the even teams 2-14), a new density (0.5, 2,
4 m^-2), or both.

Fit: least squares (scipy.optimize.least_squares) on log(ESLV_pred/ESLV_map)
and log(τ_pred/τ_map) of every training case, plus 0.1 x (τ b_c - measured
per-class ratio) for the three corrected classes of the sweep's cases.

Writes OUTDIR/eslv_calibration.json (coefficients, fitted range, every case
with its prediction), OUTDIR/summary.md (the held-out error table) and
OUTDIR/eslv_calibration.png; prints the COEFFICIENTS / FITTED_RANGE block of
the module, which ``--write-module`` writes into rovsim/model/eslv_calibrated.py.
``--quick``: the same on the stored data without the figure and with one start
of the fit (a smoke test of the machinery; the stored data are the same).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATA = HERE / "data" / "eslv_calibration_data.json"
MODULE = HERE.parent / "rovsim" / "model" / "eslv_calibrated.py"
TRAIN_DENSITIES = (0.25, 1.0, 3.0, 5.61, 8.0)
TRAIN_DESIGNS = ("table_4_3", "ceslv_8", "ceslv_16") + tuple(f"team_{t:02d}" for t in (1, 3, 5, 7, 9, 11, 13, 15))
PARAMS = ("alpha_usm", "alpha_dsm", "a_keepout", "eta_c", "b_usc0", "b_usc1", "b_bc0", "b_bc1", "b_dc0", "b_dc1")
P0 = (0.1, 0.4, 0.06, 1.1, 0.25, 0.5, 0.6, 0.3, 0.7, 0.3)
LB = (-1.0, -1.0, 0.0, 0.9, -2.0, -2.0, -2.0, -2.0, -2.0, -2.0)
UB = (2.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0)
RANGE_KEYS = ("covering", "bump_L", "ditch_L", "bump_s", "ditch_s", "slope_sigma", "slope_mean", "k_slope",
              "t_star_bump", "t_star_ditch", "B", "width", "theta_up", "theta_dn", "h", "L")


def _mission(L):
    from rovsim.io.mission import MISSIONS_DIR, load_mission

    return load_mission(MISSIONS_DIR / "mars_viking1.toml").replace(**{"terrain.bump_L": L, "terrain.ditch_L": L})


def rebuild(sweep_json: Path, default_dir: Path) -> dict:
    """The dataset from the sweep's JSON and a default run's directory (designs/, sim_fidelity/)."""
    from rovsim.model.evaluation import evaluate
    from rovsim.model.robot import RobotDesign, named_design

    sweep = json.loads(Path(sweep_json).read_text())
    designs = {"table_4_3": named_design("thesis-table-4.3")}
    for r in (8, 12, 16):
        designs[f"ceslv_{r}"] = RobotDesign.from_file(default_dir / "designs" / f"team_{r:02d}.toml")
    cases = []
    for row in sweep["rows"]:
        if row["knowledge"] != "full":
            continue
        d = designs[row["design"]]
        ref = evaluate(d, _mission(row["L"]), 1).eslv
        if not math.isclose(ref, row["eslv_analytic"], rel_tol=1e-4):  # the same optimum to SLSQP's tolerance
            raise SystemExit(f"{row['design']} at L={row['L']}: the default run's design is not the sweep's "
                             f"(analytic ESLV {ref} vs {row['eslv_analytic']})")
        if row["n_ok"] < 2:
            continue
        cases.append({"source": "eslv_vs_map", "design": row["design"], "L": row["L"], "design_vars": d.to_dict(),
                      "eslv_map": row["eslv_sim"], "eslv_lo": row["eslv_lo"], "eslv_hi": row["eslv_hi"],
                      "tortuosity": row["tortuosity"], "n": row["n"], "n_ok": row["n_ok"], "leg_m": row["leg_m"],
                      "ratio_per_class": {c: row["ratio_per_class"][c] for c in ("usc", "bc", "dc")}})
    for team_dir in sorted((default_dir / "sim_fidelity").glob("team_*")):
        t = int(team_dir.name.split("_")[1])
        with open(team_dir / "replicates.csv") as fh:
            reps = list(csv.DictReader(fh))
        ok = [x for x in reps if int(x["status_code"]) == 0]
        if len(ok) < 2:
            continue
        T = np.array([float(x["time_s"]) for x in ok])
        dist = np.array([float(x["distance_m"]) for x in ok])
        D = 400.0
        se = T.std(ddof=1) / math.sqrt(T.size)
        cases.append({"source": "default_run_map_fidelity", "design": f"team_{t:02d}", "L": 5.61,
                      "design_vars": RobotDesign.from_file(default_dir / "designs" / f"team_{t:02d}.toml").to_dict(),
                      "eslv_map": D / T.mean(), "eslv_lo": D / (T.mean() + 1.96 * se), "eslv_hi": D / (T.mean() - 1.96 * se),
                      "tortuosity": float(dist.mean() / D), "n": len(reps), "n_ok": len(ok), "leg_m": D,
                      "ratio_per_class": None})
    return {"about": "full-knowledge map-mode ESLV per design x density (validation/eslv_calibration.py --rebuild)",
            "sweep": {"file": str(sweep_json), "seed": sweep["seed"], "replicates": sweep["replicates"], "leg_m": sweep["leg_m"]},
            "default_run": str(default_dir), "cases": cases}


def features(cases) -> list:
    """Table 3.4 per-class K, v, η and the thesis ESLV of each case (closed forms, analytic limits)."""
    from rovsim.model.evaluation import evaluate
    from rovsim.model.robot import RobotDesign

    out = []
    for c in cases:
        d = RobotDesign(**c["design_vars"])
        m = _mission(c["L"])
        e = evaluate(d, m, 1)
        out.append({"v": e.nominal_velocity, "K": {**{k: e.K_c[k] for k in e.K_c if k != "total"},
                                                   **{k: e.K_m[k] for k in e.K_m if k != "total"}},
                    "eta": e.covering["total"], "eslv_thesis": e.eslv, "design": d, "mission": m})
    return out


def predict(coeffs: dict, f: dict):
    from rovsim.model.eslv_calibrated import CROSS_CORRECTED, calibrated_eslv, crossing_factors

    cal = calibrated_eslv(f["v"], f["K"], f["eta"], coeffs)
    b = crossing_factors(f["eta"], coeffs)
    return float(cal.eslv), float(cal.tortuosity), {k: float(cal.tortuosity * b[k]) for k in CROSS_CORRECTED}


def is_train(c) -> bool:
    return c["design"] in TRAIN_DESIGNS and c["L"] in TRAIN_DENSITIES and c["n_ok"] == c["n"]


def fit(cases, feats, starts: int = 4, seed: int = 0) -> dict:
    from scipy.optimize import least_squares

    idx = [i for i, c in enumerate(cases) if is_train(c)]

    def resid(p):
        co = dict(zip(PARAMS, p))
        out = []
        for i in idx:
            c, f = cases[i], feats[i]
            e, tau, a = predict(co, f)
            out.append(math.log(max(e, 1e-9) / c["eslv_map"]) if math.isfinite(tau) else 10.0)
            out.append(math.log(tau / c["tortuosity"]) if math.isfinite(tau) else 10.0)
            if c["ratio_per_class"]:
                for k, r in c["ratio_per_class"].items():
                    if r is not None:
                        out.append(0.1 * (a[k] - r))
        return np.array(out)

    rng = np.random.default_rng(seed)
    best = None
    for s in range(starts):
        p0 = np.array(P0) if s == 0 else np.clip(np.array(P0) * rng.uniform(0.5, 1.5, len(P0)), LB, UB)
        sol = least_squares(resid, p0, bounds=(LB, UB))
        if best is None or sol.cost < best.cost:
            best = sol
    return {k: round(float(v), 5) for k, v in zip(PARAMS, best.x)}


def fitted_range(cases, feats) -> dict:
    from rovsim.model.eslv_calibrated import _quantities

    q = [_quantities(f["design"], f["mission"], f["eta"]) for c, f in zip(cases, feats) if is_train(c)]
    out = {}
    for k in RANGE_KEYS:
        vals = [float(x[k]) for x in q]
        lo, hi = min(vals), max(vals)
        if lo == hi:  # a fixed value: allow rounding (1e-6 relative)
            tol = 1e-6 * max(abs(lo), 1e-12)
            lo, hi = lo - tol, hi + tol
        out[k] = (lo, hi)
    return out


def module_block(coeffs, frange) -> str:
    lines = ["COEFFICIENTS = {"]
    lines += [f'    "{k}": {coeffs[k]!r},' for k in PARAMS]
    lines.append("}")
    lines.append("FITTED_RANGE = {")
    lines += [f'    "{k}": ({lo!r}, {hi!r}),' for k, (lo, hi) in frange.items()]
    lines.append("}")
    return "\n".join(lines) + "\n"


def write_module(block: str) -> None:
    text = MODULE.read_text()
    a = text.index("(BEGIN COEFFICIENTS) ---\n") + len("(BEGIN COEFFICIENTS) ---\n")
    b = text.index("# --- (END COEFFICIENTS)")
    MODULE.write_text(text[:a] + block + text[b:])


def category(c) -> str:
    new_d = c["design"] not in TRAIN_DESIGNS
    new_L = c["L"] not in TRAIN_DENSITIES
    if not new_d and not new_L:
        return "train" if is_train(c) else "not fitted (legs unfinished)"
    return {(True, False): "new design", (False, True): "new density", (True, True): "new design + density"}[(new_d, new_L)]


def evaluate_cases(cases, feats, coeffs, frange):
    from rovsim.model.eslv_calibrated import range_violations

    rows = []
    for c, f in zip(cases, feats):
        e, tau, _ = predict(coeffs, f)
        bad = range_violations(f["design"], f["mission"], f["eta"], frange)
        rows.append({"design": c["design"], "L": c["L"], "source": c["source"], "category": category(c),
                     "covering": f["eta"], "eslv_map": c["eslv_map"], "eslv_lo": c["eslv_lo"], "eslv_hi": c["eslv_hi"],
                     "n_ok": c["n_ok"], "n": c["n"], "eslv_thesis": f["eslv_thesis"], "eslv_calibrated": e,
                     "err_calibrated": e / c["eslv_map"] - 1.0, "err_thesis": f["eslv_thesis"] / c["eslv_map"] - 1.0,
                     "tortuosity_map": c["tortuosity"], "tortuosity_pred": tau,
                     "in_fitted_range": not bad, "out_of_range": [n for n, *_ in bad]})
    return rows


def summary(rows, coeffs, frange, cmd) -> str:
    held = [r for r in rows if r["category"] not in ("train", "not fitted (legs unfinished)")]
    train = [r for r in rows if r["category"] == "train"]
    hin = [r for r in held if r["in_fitted_range"]]

    def stats(sel, key):
        a = np.abs([r[key] for r in sel])
        return (float(a.max()), float(np.sqrt(np.mean(a ** 2)))) if a.size else (float("nan"), float("nan"))

    L = ["# Calibrated ESLV: fit and held-out test", "", f"Command: `{cmd}`", "",
         "Coefficients: " + ", ".join(f"{k} = {v:g}" for k, v in coeffs.items()), ""]
    for name, sel in (("training", train), ("held out, all", held), ("held out, inside the fitted range", hin)):
        for key, lab in (("err_calibrated", "calibrated"), ("err_thesis", "thesis")):
            mx, rms = stats(sel, key)
            L.append(f"* {name} ({len(sel)} cases), {lab}: max |error| {100 * mx:.1f} %, rms {100 * rms:.1f} %")
    L += ["", "| design | L [1/m²] | case | η | map ESLV [m/s] (95 % CI) | legs | thesis | error | calibrated | error | τ map / pred | in range |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["category"] == "train", r["design"], r["L"])):
        L.append(f"| {r['design']} | {r['L']:g} | {r['category']} | {r['covering']:.2f} | {r['eslv_map']:.3f} "
                 f"({r['eslv_lo']:.3f}–{r['eslv_hi']:.3f}) | {r['n_ok']}/{r['n']} | {r['eslv_thesis']:.3f} | "
                 f"{100 * r['err_thesis']:+.1f} % | {r['eslv_calibrated']:.3f} | {100 * r['err_calibrated']:+.1f} % | "
                 f"{r['tortuosity_map']:.3f} / {r['tortuosity_pred']:.3f} | "
                 f"{'yes' if r['in_fitted_range'] else 'no: ' + ', '.join(r['out_of_range'])} |")
    L += ["", "Fitted range (training cases): " + "; ".join(f"{k} ∈ [{lo:.4g}, {hi:.4g}]" for k, (lo, hi) in frange.items())]
    return "\n".join(L) + "\n"


def figure(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for key, lab, mk in (("err_thesis", "thesis (Table 3.4)", "s"), ("err_calibrated", "calibrated", "o")):
        for tr, fill in ((True, "full"), (False, "none")):
            sel = [r for r in rows if (r["category"] == "train") == tr]
            ax.plot([r["covering"] for r in sel], [100 * r[key] for r in sel], mk, fillstyle=fill, ls="none",
                    color="C0" if key == "err_thesis" else "C1", label=f"{lab}, {'training' if tr else 'held out'}")
    ax.axhspan(-3, 3, color="0.9", zorder=0)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xlabel("covering number η of the keep-out discs")
    ax.set_ylabel("ESLV predicted / map mode - 1 [%]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdir", type=Path)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--rebuild", nargs=2, metavar=("SWEEP_JSON", "DEFAULT_RUN_DIR"), type=Path)
    ap.add_argument("--write-module", action="store_true", help="write the fitted block into rovsim/model/eslv_calibrated.py")
    a = ap.parse_args(argv)
    if a.rebuild:
        data = rebuild(*a.rebuild)
        DATA.parent.mkdir(parents=True, exist_ok=True)
        DATA.write_text(json.dumps(data, indent=1))
    data = json.loads(DATA.read_text())
    cases = data["cases"]
    feats = features(cases)
    coeffs = fit(cases, feats, starts=1 if a.quick else 4)
    frange = fitted_range(cases, feats)
    block = module_block(coeffs, frange)
    if a.write_module:
        write_module(block)
    rows = evaluate_cases(cases, feats, coeffs, frange)
    a.outdir.mkdir(parents=True, exist_ok=True)
    cmd = "python validation/eslv_calibration.py OUTDIR" + (" --quick" if a.quick else "")
    (a.outdir / "eslv_calibration.json").write_text(json.dumps(
        {"coefficients": coeffs, "fitted_range": frange, "train_designs": TRAIN_DESIGNS,
         "train_densities": TRAIN_DENSITIES, "data": {k: v for k, v in data.items() if k != "cases"}, "cases": rows}, indent=1))
    (a.outdir / "summary.md").write_text(summary(rows, coeffs, frange, cmd))
    if not a.quick:
        figure(rows, a.outdir / "eslv_calibration.png")
    print(block)
    print((a.outdir / "summary.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
