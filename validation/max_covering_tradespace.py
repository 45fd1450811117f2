"""The Mars tradespace with and without the connectivity constraint ``[model] max_covering``.

Usage::

    python validation/max_covering_tradespace.py OUTDIR [--max-covering 0.9] [--teams 1-20] [--starts 16] [--seed 0]

Runs :func:`rovsim.optimize.tradespace.run_tradespace` (strategy (a) only) on
missions/mars_viking1.toml as it is, and again with ``[model] max_covering``
set, and writes OUTDIR/max_covering_tradespace.json and OUTDIR/summary.md: per
team size the CESLV, the covering number η of the keep-out discs and the
design variables it depends on (B, b_w, h, L), the CESLV given up
(1 - CESLV_constrained / CESLV_free) and the best team of each.  Both
tradespaces are also written (OUTDIR/free, OUTDIR/capped).  Numbers quoted in
docs/connectivity.md.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--max-covering", type=float, default=0.9)
    ap.add_argument("--teams", default="1-20")
    ap.add_argument("--starts", type=int, default=16)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    import rovsim
    from rovsim.optimize.tradespace import run_tradespace

    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    free_m = rovsim.load_mission(Path(__file__).resolve().parents[1] / "missions" / "mars_viking1.toml")
    cap_m = free_m.replace(**{"model.max_covering": a.max_covering})
    t0 = time.perf_counter()
    tss = {}
    for label, m in (("free", free_m), ("capped", cap_m)):
        tss[label] = run_tradespace(m, a.teams, starts=a.starts, seed=a.seed, progress=False, strategy_b=False)
        tss[label].write(out / label)
        print(f"{label}: {tss[label].elapsed_s:.0f} s, best team {tss[label].best_team}", flush=True)
    rows = []
    for r in sorted(tss["free"].teams):
        row = {"team": r}
        for label in ("free", "capped"):
            t = tss[label].teams[r]
            if t.feasible:
                d = t.design
                row[label] = {"ceslv_m_s": t.ceslv, "eslv_m_s": t.eslv, "covering": t.evaluation.covering["total"],
                              "B_m": d.B, "b_w_m": d.b_w, "d_w_m": d.d_w, "h_m": d.h, "L_m": d.L,
                              "robot_mass_kg": t.evaluation.masses["robot"], "active": list(t.evaluation.active)}
            else:
                row[label] = None
        f, c = row["free"], row["capped"]
        # an inactive extra constraint perturbs SLSQP's path at the level of its own tolerance (~1e-8 relative):
        # a design "changed" when its CESLV moved by more than 1e-6 relative
        row["changed"] = bool(f and c and (abs(f["ceslv_m_s"] - c["ceslv_m_s"]) > 1e-6 * f["ceslv_m_s"]))
        row["ceslv_rel_change"] = (c["ceslv_m_s"] / f["ceslv_m_s"] - 1.0) if (f and c) else None
        row["ceslv_given_up"] = (1.0 - c["ceslv_m_s"] / f["ceslv_m_s"]) if (f and c) else None
        rows.append(row)
    doc = {"schema": "rovsim.max_covering_tradespace/1", "max_covering": a.max_covering, "teams": a.teams,
           "starts": a.starts, "seed": a.seed, "rows": rows,
           "best_team": {k: v.best_team for k, v in tss.items()},
           "best_ceslv_m_s": {k: (None if v.best is None else v.best.ceslv) for k, v in tss.items()},
           "elapsed_s": time.perf_counter() - t0}
    (out / "max_covering_tradespace.json").write_text(json.dumps(doc, indent=2) + "\n")
    lines = [f"# Mars tradespace with max_covering = {a.max_covering:g} (starts {a.starts}, seed {a.seed})", "",
             "| r | CESLV free [m/s] | η free | CESLV capped [m/s] | η capped | given up | B free → capped [m] | "
             "h free → capped [m] | L free → capped [m] |", "|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        f, c = row["free"], row["capped"]
        if not (f and c):
            fs = "-" if not f else "%.4f" % f["ceslv_m_s"]
            cs = "-" if not c else "%.4f" % c["ceslv_m_s"]
            lines.append(f"| {row['team']} | {fs} | | {cs} | | | | | |")
            continue
        lines.append(f"| {row['team']} | {f['ceslv_m_s']:.4f} | {f['covering']:.3f} | {c['ceslv_m_s']:.4f} | {c['covering']:.3f} | "
                     f"{100 * row['ceslv_given_up']:.2f} % | {f['B_m']:.3f} → {c['B_m']:.3f} | {f['h_m']:.3f} → {c['h_m']:.3f} | "
                     f"{f['L_m']:.3f} → {c['L_m']:.3f} |")
    lines += ["", f"Best team: free {doc['best_team']['free']} ({doc['best_ceslv_m_s']['free']:.4f} m/s), "
                  f"capped {doc['best_team']['capped']} ({doc['best_ceslv_m_s']['capped']:.4f} m/s).",
              f"Designs changed: {', '.join(str(r['team']) for r in rows if r['changed']) or 'none'}."]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
