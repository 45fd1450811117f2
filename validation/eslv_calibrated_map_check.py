"""Map-mode check of a calibrated-ESLV optimum: does map mode agree with the prediction off the thesis's designs?

Usage::

    python validation/eslv_calibrated_map_check.py TRADESPACE_OUTDIR [--team 12] [--leg 300] [--replicates 6] [--seed 2024]

Reads OUTDIR/thesis/tradespace.json and OUTDIR/map_calibrated/tradespace.json
(written by validation/eslv_calibrated_tradespace.py), drives both designs of
team ``--team`` on full-knowledge map mode at the Viking Lander 1 statistics
(:func:`validation.eslv_vs_map.run_case`: N straight legs, each on its own
map) and prints, per design, the map-mode ESLV with its 95 % CI against the
thesis and the calibrated predictions.  Writes OUTDIR/map_check_team_R.json.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdir", type=Path)
    ap.add_argument("--team", type=int, default=12)
    ap.add_argument("--leg", type=float, default=300.0)
    ap.add_argument("--replicates", type=int, default=6)
    ap.add_argument("--seed", type=int, default=2024)
    a = ap.parse_args(argv)
    sys.path.insert(0, str(HERE))
    import eslv_vs_map as evm

    from rovsim.io.mission import MISSIONS_DIR, load_mission
    from rovsim.model.eslv_calibrated import CalibrationRangeWarning
    from rovsim.model.evaluation import evaluate
    from rovsim.model.robot import RobotDesign

    thesis_m = load_mission(MISSIONS_DIR / "mars_viking1.toml")
    cal_m = thesis_m.replace(**{"model.eslv": "map_calibrated"})
    out = {"team": a.team, "leg_m": a.leg, "replicates": a.replicates, "seed": a.seed, "designs": {}}
    for label in ("thesis", "map_calibrated"):
        ts = json.loads((a.outdir / label / "tradespace.json").read_text())
        t = [x for x in ts["teams"] if x["team"] == a.team][0]
        d = RobotDesign(**t["design"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CalibrationRangeWarning)
            pred = {"thesis": evaluate(d, thesis_m, 1).eslv, "map_calibrated": evaluate(d, cal_m, 1).eslv}
        r = evm.run_case(d, thesis_m, a.leg, a.replicates, a.seed, sensing=False)
        out["designs"][label] = {"design": t["design"], "eslv_map": r["eslv_sim"], "lo": r["eslv_lo"], "hi": r["eslv_hi"],
                                 "n_ok": r["n_ok"], "n": r["n"], "tortuosity": r["tortuosity"], "predicted": pred,
                                 "err_thesis": None if r["eslv_sim"] is None else pred["thesis"] / r["eslv_sim"] - 1,
                                 "err_calibrated": None if r["eslv_sim"] is None else pred["map_calibrated"] / r["eslv_sim"] - 1}
        print(label, json.dumps(out["designs"][label]), flush=True)
    (a.outdir / f"map_check_team_{a.team}.json").write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
