"""The Mars tradespace under the thesis's ESLV and under the map-calibrated ESLV (``[model] eslv``).

Usage::

    python validation/eslv_calibrated_tradespace.py OUTDIR [--teams 1-20] [--starts 16] [--seed 0]

Runs :func:`rovsim.optimize.tradespace.run_tradespace` (strategy (a) only) on
missions/mars_viking1.toml with ``[model] eslv = "thesis"`` (the default) and
with ``"map_calibrated"`` (rovsim/model/eslv_calibrated.py), and writes
OUTDIR/eslv_calibrated_tradespace.json and OUTDIR/summary.md: per team size the
CESLV of the thesis's design under both ESLVs, the CESLV of the calibrated
design, the covering number η of both designs, whether the calibrated design
is inside the calibration's fitted range, the design changes and the best team
(the recommendation of strategy (a)) under each.  Both tradespaces are also
written (OUTDIR/thesis, OUTDIR/map_calibrated).  Numbers quoted in docs/connectivity.md.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

VARS = ("B", "d_w", "b_w", "theta_up", "theta_dn", "h", "L")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--teams", default="1-20")
    ap.add_argument("--starts", type=int, default=16)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    import rovsim
    from rovsim.model.eslv_calibrated import CalibrationRangeWarning, range_violations
    from rovsim.model.evaluation import evaluate
    from rovsim.optimize.tradespace import run_tradespace

    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    thesis_m = rovsim.load_mission(Path(__file__).resolve().parents[1] / "missions" / "mars_viking1.toml")
    cal_m = thesis_m.replace(**{"model.eslv": "map_calibrated"})
    t0 = time.perf_counter()
    tss = {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", CalibrationRangeWarning)
        for label, m in (("thesis", thesis_m), ("map_calibrated", cal_m)):
            tss[label] = run_tradespace(m, a.teams, starts=a.starts, seed=a.seed, progress=False, strategy_b=False)
            tss[label].write(out / label)
            print(f"{label}: {tss[label].elapsed_s:.0f} s, best team {tss[label].best_team}", flush=True)
    range_warnings = sorted({str(w.message) for w in caught if issubclass(w.category, CalibrationRangeWarning)})
    rows = []
    for r in sorted(tss["thesis"].teams):
        row = {"team": r}
        t, c = tss["thesis"].teams[r], tss["map_calibrated"].teams[r]
        if t.feasible:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", CalibrationRangeWarning)
                cross = evaluate(t.design, cal_m, team=r)  # the thesis's design under the calibrated ESLV
            row["thesis"] = {"ceslv_thesis_m_s": t.ceslv, "ceslv_calibrated_m_s": cross.ceslv,
                             "covering": t.evaluation.covering["total"], **{v: getattr(t.design, v) for v in VARS},
                             "out_of_range": [n for n, *_ in range_violations(t.design, cal_m, t.evaluation.covering["total"])]}
        else:
            row["thesis"] = None
        if c.feasible:
            row["map_calibrated"] = {"ceslv_calibrated_m_s": c.ceslv, "covering": c.evaluation.covering["total"],
                                     "ceslv_thesis_m_s": evaluate(c.design, thesis_m, team=r).ceslv,
                                     **{v: getattr(c.design, v) for v in VARS},
                                     "out_of_range": [n for n, *_ in range_violations(c.design, cal_m, c.evaluation.covering["total"])],
                                     "active": list(c.evaluation.active)}
        else:
            row["map_calibrated"] = None
        rows.append(row)
    doc = {"schema": "rovsim.eslv_calibrated_tradespace/1", "teams": a.teams, "starts": a.starts, "seed": a.seed,
           "rows": rows, "best_team": {k: v.best_team for k, v in tss.items()},
           "best_ceslv_m_s": {k: (None if v.best is None else v.best.ceslv) for k, v in tss.items()},
           "range_warnings": range_warnings, "elapsed_s": time.perf_counter() - t0}
    (out / "eslv_calibrated_tradespace.json").write_text(json.dumps(doc, indent=2) + "\n")
    lines = [f"# Mars tradespace: thesis ESLV vs map-calibrated ESLV (starts {a.starts}, seed {a.seed})", "",
             "| r | CESLV thesis design, thesis ESLV | same design, calibrated ESLV | CESLV calibrated design, calibrated ESLV | "
             "(its thesis CESLV) | η thesis → calibrated | B [m] | h [m] | L [m] | θ_up [deg] | b_w [m] | in fitted range |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    import math

    for row in rows:
        t, c = row["thesis"], row["map_calibrated"]
        if not (t and c):
            lines.append(f"| {row['team']} | {'-' if not t else '%.4f' % t['ceslv_thesis_m_s']} | | "
                         f"{'-' if not c else '%.4f' % c['ceslv_calibrated_m_s']} | | | | | | | | |")
            continue
        lines.append(f"| {row['team']} | {t['ceslv_thesis_m_s']:.4f} | {t['ceslv_calibrated_m_s']:.4f} | "
                     f"{c['ceslv_calibrated_m_s']:.4f} | {c['ceslv_thesis_m_s']:.4f} | {t['covering']:.3f} → {c['covering']:.3f} | "
                     f"{t['B']:.3f} → {c['B']:.3f} | {t['h']:.3f} → {c['h']:.3f} | {t['L']:.3f} → {c['L']:.3f} | "
                     f"{math.degrees(t['theta_up']):.1f} → {math.degrees(c['theta_up']):.1f} | {t['b_w']:.4f} → {c['b_w']:.4f} | "
                     f"{'yes' if not c['out_of_range'] else 'no: ' + ', '.join(c['out_of_range'])} |")
    lines += ["", f"Best team (strategy (a)): thesis ESLV {doc['best_team']['thesis']} ({doc['best_ceslv_m_s']['thesis']:.4f} m/s), "
                  f"calibrated ESLV {doc['best_team']['map_calibrated']} ({doc['best_ceslv_m_s']['map_calibrated']:.4f} m/s).",
              f"Range warnings during the calibrated run: {len(range_warnings)}.",
              f"Elapsed {doc['elapsed_s']:.0f} s."]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
