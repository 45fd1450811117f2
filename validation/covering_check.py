"""The covering number in closed form against quad and against sampled map-mode terrain.

Usage::

    python validation/covering_check.py OUTDIR [--quick] [--maps N] [--seed S]

For each design (Table 4.3 and three variants that change the footprint and
the limits) and each rock/ditch density L (both kinds; the other Viking Lander
1 statistics kept), the closed form of :func:`rovsim.model.covering.design_covering`
is compared with

* ``scipy.integrate.quad`` of its definition, L ∫_{y*}^∞ π((y + w)/2)² s e^{-sy} dy, per class;
* N sampled maps (:class:`rovsim.sim.map.terrain_map.TerrainMap`, each its own
  seed from one ``SeedSequence``): Σ π R² / area over the keep-out discs of the
  map mode (``diameter > limit``, R = (diameter + C + 2 b_w)/2, as in
  :meth:`rovsim.sim.map.path_planner.MapSource._read_tiles`) whose centres lie in
  a square of ``tiles`` x ``tiles`` obstacle tiles.  This is an unbiased
  estimate of η; the check is |mean - η| <= 4 SE over the N maps.

Writes OUTDIR/covering_check.json and prints a table (numbers quoted in
docs/connectivity.md).  ``--quick``: three densities, 6 maps of 6 x 6 tiles.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

DENSITIES = (1.0, 2.8, 5.61, 8.0)
QUICK_DENSITIES = (1.0, 5.61, 8.0)


def designs():
    """Table 4.3 and three variants (footprint, rock limit and ditch limit changed) [SI]."""
    from rovsim.model.robot import named_design

    t = named_design("thesis-table-4.3")
    return {
        "table_4_3": t,
        "small_low_limits": replace(t, B=0.35, b_w=0.02, h=0.05, L=0.10),
        "wide_high_limits": replace(t, B=1.2, b_w=0.10, h=0.30, L=0.60),
        "narrow_low_rock_limit": replace(t, B=0.5, b_w=0.03, h=0.08, L=0.40),
    }


def quad_covering(limit, width, L, s) -> float:
    """The definition by numerical integration (independent of the closed form)."""
    from scipy import integrate

    val, _ = integrate.quad(lambda y: math.pi * ((y + width) / 2.0) ** 2 * L * s * math.exp(-s * y), max(limit, 0.0),
                            math.inf, epsabs=0.0, epsrel=1e-12, limit=200)
    return val


def sampled_covering(design, mission, seed, tiles: int) -> float:
    """Σ π R² / area of map mode's keep-out discs with centres in tiles [0, tiles)² of one sampled map [-]."""
    from rovsim.sim.map.terrain_map import BUMP, TerrainMap

    tmap = TerrainMap(mission, seed)
    I, J = np.meshgrid(np.arange(tiles), np.arange(tiles), indexing="ij")
    obs = tmap.obstacles_in_tiles(np.stack([I.ravel(), J.ravel()], axis=1))
    diam = obs["diameter"]
    limit = np.where(obs["kind"] == BUMP, design.h, design.L)  # the analytic limits (Traversability.analytic)
    keep = diam > limit
    R = 0.5 * (diam[keep] + design.C + 2.0 * design.b_w)
    return float(np.sum(np.pi * R * R) / (tiles * tmap.tile_size) ** 2)


def check(mission, densities, n_maps, tiles, seed=0):
    """One row per (design, density): closed form, quad, sampled mean, SE, z."""
    from rovsim.model.covering import design_covering
    from rovsim.runtime.seeds import root_seed_sequence

    rows = []
    root = root_seed_sequence(seed)
    streams = iter(root.spawn(len(designs()) * len(densities)))
    for name, d in designs().items():
        for L in densities:
            m = mission.replace(**{"terrain.bump_L": L, "terrain.ditch_L": L})
            t = m.terrain
            cov = design_covering(d, t)
            w = d.C + 2.0 * d.b_w
            q = quad_covering(d.h, w, t.bump_L, t.bump_s) + quad_covering(d.L, w, t.ditch_L, t.ditch_s)
            samples = np.array([sampled_covering(d, m, ss, tiles) for ss in next(streams).spawn(n_maps)])
            mean = float(samples.mean())
            se = float(samples.std(ddof=1) / math.sqrt(n_maps))
            rows.append({"design": name, "L": L, "B": d.B, "b_w": d.b_w, "h": d.h, "L_ditch_limit": d.L,
                         "closed_form": float(cov.total), "bump": float(cov.bump), "ditch": float(cov.ditch),
                         "quad": q, "rel_err_quad": abs(float(cov.total) - q) / q,
                         "sampled_mean": mean, "sampled_se": se, "z": (mean - float(cov.total)) / se,
                         "n_maps": n_maps, "area_m2": (tiles * 8.0) ** 2})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--maps", type=int, default=None, help="sampled maps per case (default 24; 6 with --quick)")
    ap.add_argument("--tiles", type=int, default=None, help="square of tiles x tiles 8 m tiles (default 12; 6 with --quick)")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    import rovsim

    mission = rovsim.load_mission("mars_viking1")
    dens = QUICK_DENSITIES if a.quick else DENSITIES
    n_maps = a.maps or (6 if a.quick else 24)
    tiles = a.tiles or (6 if a.quick else 12)
    t0 = time.perf_counter()
    rows = check(mission, dens, n_maps, tiles, a.seed)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    worst_z = max(abs(r["z"]) for r in rows)
    doc = {"schema": "rovsim.covering_check/1", "quick": a.quick, "seed": a.seed, "rows": rows,
           "max_abs_z": worst_z, "max_rel_err_quad": max(r["rel_err_quad"] for r in rows),
           "all_within_4se": bool(worst_z <= 4.0), "elapsed_s": time.perf_counter() - t0}
    (out / "covering_check.json").write_text(json.dumps(doc, indent=2) + "\n")
    print(f"{'design':24s} {'L':>5s} {'closed':>8s} {'quad':>8s} {'sampled':>8s} {'SE':>7s} {'z':>6s}")
    for r in rows:
        print(f"{r['design']:24s} {r['L']:5.2f} {r['closed_form']:8.4f} {r['quad']:8.4f} {r['sampled_mean']:8.4f} "
              f"{r['sampled_se']:7.4f} {r['z']:+6.2f}")
    print(f"max |z| = {worst_z:.2f}; max relative error against quad = {doc['max_rel_err_quad']:.1e}; "
          f"{doc['elapsed_s']:.1f} s")
    return 0 if doc["all_within_4se"] else 1


if __name__ == "__main__":
    sys.exit(main())
