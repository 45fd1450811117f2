"""Write tests/data/tradespace_reference.json: a small tradespace computed by the code *before*
``[model] max_covering`` existed (commit b7cb78a), for tests/test_connectivity_optimizer.py.

Usage (from the repository root; SRC is a checkout of that commit, e.g. ``git archive b7cb78a rovsim | tar -x -C SRC``)::

    PYTHONPATH=SRC python tests/data/make_tradespace_reference.py tests/data/tradespace_reference.json

Every float is written with ``float.hex`` so that the comparison is bit for bit.
"""

from __future__ import annotations

import json
import sys

import rovsim
from rovsim.optimize.tradespace import run_tradespace

TEAMS, STARTS, SEED = (12, 16), 8, 0


def reference() -> dict:
    from pathlib import Path

    m = rovsim.load_mission(Path(__file__).resolve().parents[2] / "missions" / "mars_viking1.toml")
    ts = run_tradespace(m, TEAMS, starts=STARTS, seed=SEED, progress=False, strategy_b=False)
    return {"teams": list(TEAMS), "starts": STARTS, "seed": SEED, "source": rovsim.__file__,
            "results": {str(r): {"feasible": t.feasible, "ceslv": float(t.ceslv).hex(),
                                 "design": [float(v).hex() for v in t.design.to_array()],
                                 "n_evaluations": t.n_evaluations, "best_start": t.best_start}
                        for r, t in ts.teams.items()}}


if __name__ == "__main__":
    doc = reference()
    with open(sys.argv[1], "w") as fh:
        json.dump(doc, fh, indent=1)
        fh.write("\n")
    print(doc["source"])
