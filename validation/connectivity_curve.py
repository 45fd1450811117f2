r"""P(a corridor connects) against the covering number of the keep-out discs, for the Viking Lander 1 sizes.

Usage::

    python validation/connectivity_curve.py OUTDIR [--quick] [--replicates N] [--seed S]

The question.  A corridor of half-width W and length D: the obstacles whose
centres lie in t ∈ (0, D), any d, with exponential sizes (s = 12.05 1/m, the
Viking Lander 1 value of Table 4.2, Eqs. 2.2, 2.6), the keep-out discs of a
design (every rock larger than h, every ditch larger than L, radius
(y + C + 2 b_w)/2, exactly as map mode builds them), both kinds at density L.
The corridor *connects* when its free space joins t = -∞ to t = +∞ inside the
strip |d| < W.  By planar duality it does not iff one cluster of overlapping
keep-out discs touches both walls d = W and d = -W.

The exact test (:func:`blocked`).  Each disc meets the strip in a convex set,
so the union's components inside the strip are the components of the graph
joining two discs when disc_i ∩ disc_j ∩ strip ≠ ∅.  For a convex lens and a
slab in d this holds iff the lens's d-range meets (-W, W); the d-range is
computed exactly (circle tops inside the other disc and the two circle
intersection points).  Tangencies have probability 0.  Pairs come from
``scipy.spatial.cKDTree``, components from ``scipy.sparse.csgraph``.

The certificate cross-check.  On a subset of the samples the verdict is also
asked of :func:`rovsim.sim.map.certificate.separation_certificate` (the map
mode's exact proof, independent code): A and B are put in the empty ends of
the corridor (beyond every disc), the rectangle is (A_t - 1, B_t + 1) x (-W, W).
A wall-to-wall cluster must give a "separates" certificate, and no cluster
must give None; every certificate found is verified with
:meth:`Certificate.verify`.  Disagreements are counted and reported.

Cases.  The covering number η is varied by the density at a fixed design
shape (the size law then fixes the disc-radius distribution):

* ``table_4_3``: the Table 4.3 design (w = C + 2 b_w = 0.796 m, h = 0.144 m,
  L = 0.429 m) -- nearly equal discs (radius 0.47 m + Exp(mean 0.041 m));
* ``small``: w = 0.39 m, h = 0.05 m, L = 0.10 m (a 16-robot-sized robot),
  wider relative spread of the radii;
* ``equal_discs``: every disc of radius 0.5 m (the control: its infinite-plane
  threshold is η_c = 1.128, Quintanilla & Ziff 2007).

For each shape and each (W, D) -- squares (D = 2W, whose crossing probability
at criticality tends to 1/2 by Cardy's formula, so the η at P = 0.5 estimates
η_c) and long corridors (D >> W, which block earlier) -- and each η on a grid,
N replicates give P(connect) with a Wilson 95 % interval.  The threshold
η_50 (P = 0.5) is the maximum-likelihood logistic fit P = 1/(1 + e^{(η - η_50)/a});
its 95 % interval is where the Wilson bands cross 0.5 (interpolated; conservative).

Writes OUTDIR/connectivity_curve.json, OUTDIR/connectivity_curve.png and
prints a table.  ``--quick``: two small boxes, a coarse grid, few replicates
(a smoke test, not a finding).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

S_VIKING = 12.05  #: size parameter of rocks and ditches at Viking Lander 1 [1/m] (Table 4.2)

#: Design shapes: keep-out of rocks above h and ditches above L, path width w [m]; or equal discs of radius R.
SHAPES = {
    "table_4_3": {"w": 0.710184 + 2 * 0.0430276, "h": 0.1442212, "L": 0.429006},
    "small": {"w": 0.35 + 2 * 0.02, "h": 0.05, "L": 0.10},
    "equal_discs": {"R": 0.5},
}

FULL_BOXES = ((5.0, 10.0), (10.0, 20.0), (20.0, 40.0), (10.0, 100.0), (25.0, 100.0), (25.0, 400.0))
QUICK_BOXES = ((5.0, 10.0), (5.0, 40.0))
FULL_ETAS = tuple(np.round(np.arange(0.70, 1.501, 0.05), 3))
#: The map-mode leg of the Mars mission: 400 m between sites (missions/mars_viking1.toml) in the default
#: corridor of half-width 25 m ([planner] corridor), Table 4.3 sizes, more replicates below the threshold.
LEG = {"shape": "table_4_3", "W": 25.0, "D": 400.0, "etas": (0.80, 0.85, 0.90, 0.95, 1.00), "replicates": 500}
QUICK_ETAS = (0.8, 1.1, 1.4)


# ----------------------------------------------------------------------------
# Sampling
# ----------------------------------------------------------------------------
def covering_per_density(shape) -> float:
    """η per unit density L (both kinds at L) [m^2]; closed form of rovsim.model.covering."""
    if "R" in shape:
        return math.pi * shape["R"] ** 2
    from rovsim.model.covering import covering_number

    return float(covering_number(shape["h"], shape["w"], 1.0, S_VIKING) + covering_number(shape["L"], shape["w"], 1.0, S_VIKING))


def sample_discs(shape, eta, W, D, rng):
    """Keep-out discs (centres (n, 2) in the leg frame (t, d), radii (n,)) of one corridor at covering ``eta``.

    Centres: Poisson in t ∈ (0, D), d ∈ (-W - M, W + M) with M beyond which a disc reaches the strip with
    probability < 1e-9; only discs that reach |d| < W are returned.
    """
    L = eta / covering_per_density(shape)
    cs, rs = [], []
    if "R" in shape:
        classes = [(L, None, 2.0 * shape["R"])]
    else:
        # keep-outs of one class: density L e^{-s y*}, diameter y = y* + Exp(s) (memorylessness)
        classes = [(L * math.exp(-S_VIKING * shape[k]), shape[k], None) for k in ("h", "L")]
    for dens, ystar, fixed in classes:
        if fixed is None:
            M = 0.5 * (ystar + shape["w"]) + 0.5 * 21.0 / S_VIKING
        else:
            M = 0.5 * fixed
        n = rng.poisson(dens * D * 2.0 * (W + M))
        t = rng.random(n) * D
        d = (rng.random(n) * 2.0 - 1.0) * (W + M)
        if fixed is None:
            R = 0.5 * (ystar + rng.standard_exponential(n) / S_VIKING + shape["w"])
        else:
            R = np.full(n, 0.5 * fixed)
        keep = np.abs(d) - R < W
        cs.append(np.stack([t[keep], d[keep]], axis=1))
        rs.append(R[keep])
    return np.concatenate(cs), np.concatenate(rs)


# ----------------------------------------------------------------------------
# The exact wall-to-wall cluster test
# ----------------------------------------------------------------------------
def _lens_d_range(ci, cj, Ri, Rj):
    """Exact (min d, max d) of the lens disc_i ∩ disc_j (arrays of pairs; the discs overlap)."""
    dt = cj[:, 0] - ci[:, 0]
    dd = cj[:, 1] - ci[:, 1]
    dist = np.hypot(dt, dd)
    lo = np.full(dist.shape, np.inf)
    hi = np.full(dist.shape, -np.inf)
    # circle extremes lying inside the other disc
    for c, R, o, Ro in ((ci, Ri, cj, Rj), (cj, Rj, ci, Ri)):
        for sgn in (1.0, -1.0):
            py = c[:, 1] + sgn * R
            inside = np.hypot(c[:, 0] - o[:, 0], py - o[:, 1]) <= Ro
            lo = np.where(inside, np.minimum(lo, py), lo)
            hi = np.where(inside, np.maximum(hi, py), hi)
    # the two circle intersection points (when the circles cross)
    cross = dist > np.abs(Ri - Rj)
    with np.errstate(invalid="ignore", divide="ignore"):
        a = (Ri * Ri - Rj * Rj + dist * dist) / (2.0 * dist)
        hgt = np.sqrt(np.maximum(Ri * Ri - a * a, 0.0))
        my = ci[:, 1] + a * dd / dist
        off = hgt * dt / dist
    for y in (my + off, my - off):
        lo = np.where(cross, np.minimum(lo, y), lo)
        hi = np.where(cross, np.maximum(hi, y), hi)
    return lo, hi


def blocked(c, R, W) -> bool:
    """True when a cluster of overlapping discs, joined inside the strip |d| < W, touches both walls."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    n = R.size
    if n == 0:
        return False
    top = c[:, 1] + R > W
    bot = c[:, 1] - R < -W
    if not (top.any() and bot.any()):
        return False
    if np.any(top & bot):
        return True
    pairs = cKDTree(c).query_pairs(2.0 * float(R.max()), output_type="ndarray")
    if pairs.size:
        i, j = pairs[:, 0], pairs[:, 1]
        ok = np.hypot(*(c[i] - c[j]).T) < R[i] + R[j]
        i, j = i[ok], j[ok]
        # a lens of two discs whose centres lie in the strip contains points of the centre segment, inside the strip
        out = (np.abs(c[i, 1]) >= W) | (np.abs(c[j, 1]) >= W)
        if out.any():
            lo, hi = _lens_d_range(c[i[out]], c[j[out]], R[i[out]], R[j[out]])
            good = np.ones(i.size, bool)
            good[np.nonzero(out)[0]] = (hi > -W) & (lo < W)
            i, j = i[good], j[good]
    else:
        i = j = np.zeros(0, np.int64)
    g = coo_matrix((np.ones(i.size), (i, j)), shape=(n, n))
    _, lab = connected_components(g, directed=False)
    return bool(np.intersect1d(lab[top], lab[bot]).size)


def certificate_verdict(c, R, W, D):
    """The map mode's certificate on the same corridor: (kind or None, verified)."""
    from rovsim.sim.map.certificate import separation_certificate

    margin = float(R.max()) + 1.0 if R.size else 1.0
    A = np.array([-margin, 0.0])
    B = np.array([D + margin, 0.0])
    rect = (-1.0, D + 2.0 * margin + 1.0, W)  # (t_lo, t_hi, W) in the leg frame of A -> B (t from A, along +x)
    centres = c  # world frame = (t, d) of the corridor
    cert = separation_certificate(A, B, rect, centres, R)
    if cert is None:
        return None, True
    return cert.kind, cert.verify(A, B, rect, centres, R)


# ----------------------------------------------------------------------------
# Statistics
# ----------------------------------------------------------------------------
def wilson(k, n, z=1.959963984540054):
    """Wilson score 95 % interval of a binomial proportion k/n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, mid - half), min(1.0, mid + half))


def logistic_fit(eta, k, n):
    """Maximum-likelihood (η_50, a) of P(connect) = 1 / (1 + exp((η - η_50)/a)); None if degenerate."""
    from scipy.optimize import minimize

    eta, k, n = (np.asarray(x, float) for x in (eta, k, n))
    if not (np.any(k > 0) and np.any(k < n)):
        return None

    def nll(p):
        e50, la = p
        z = (eta - e50) / math.exp(la)
        logp = -np.logaddexp(0.0, z)  # log P(connect)
        logq = -np.logaddexp(0.0, -z)
        return -float(np.sum(k * logp + (n - k) * logq))

    p0 = np.interp(0.5, (k / n)[::-1], eta[::-1]) if np.all(np.diff(k / n) <= 0) else float(np.median(eta))
    r = minimize(nll, [p0, math.log(0.05)], method="Nelder-Mead", options={"xatol": 1e-6, "fatol": 1e-9, "maxiter": 4000})
    return float(r.x[0]), float(math.exp(r.x[1]))


def _cross(eta, p, level=0.5):
    """First η where the (decreasing) curve p crosses ``level``, linear interpolation; None if it does not."""
    for a in range(len(eta) - 1):
        if (p[a] - level) * (p[a + 1] - level) <= 0 and p[a] != p[a + 1]:
            return float(eta[a] + (level - p[a]) * (eta[a + 1] - eta[a]) / (p[a + 1] - p[a]))
    return None


def threshold(eta, k, n):
    """η_50 (logistic MLE) and its conservative 95 % interval from the Wilson bands."""
    fit = logistic_fit(eta, k, n)
    lo_band = [wilson(a, b)[0] for a, b in zip(k, n)]
    hi_band = [wilson(a, b)[1] for a, b in zip(k, n)]
    return {"eta_50": None if fit is None else fit[0], "width": None if fit is None else fit[1],
            "ci95": [_cross(eta, lo_band), _cross(eta, hi_band)]}


# ----------------------------------------------------------------------------
# Run
# ----------------------------------------------------------------------------
def run(shapes, boxes, etas, n_rep, seed, n_cert):
    from rovsim.runtime.seeds import root_seed_sequence

    root = root_seed_sequence(seed)
    cases = []
    cert_stats = {"checked": 0, "agree": 0, "verified": 0, "disagreements": []}
    for sname, shape in shapes.items():
        si = list(SHAPES).index(sname)  # streams keyed by the full lists' indices: a subset run gives the same numbers
        for W, D in boxes:
            bi = (FULL_BOXES + QUICK_BOXES).index((W, D))
            rows = []
            for ei, eta in enumerate(etas):
                ss = np.random.SeedSequence(root.entropy, spawn_key=(si, bi, ei))  # one stream per point
                k = 0
                for rep, child in enumerate(ss.spawn(n_rep)):
                    rng = np.random.default_rng(child)
                    c, R = sample_discs(shape, eta, W, D, rng)
                    b = blocked(c, R, W)
                    k += not b
                    if rep < n_cert and (W, D) == boxes[0]:
                        kind, ok = certificate_verdict(c, R, W, D)
                        cert_stats["checked"] += 1
                        cert_stats["verified"] += bool(ok)
                        agree = (kind == "separates") if b else (kind is None)
                        cert_stats["agree"] += agree
                        if not agree:
                            cert_stats["disagreements"].append({"shape": sname, "W": W, "D": D, "eta": eta, "rep": rep,
                                                                "cluster_blocked": b, "certificate": kind})
                lo, hi = wilson(k, n_rep)
                rows.append({"eta": float(eta), "area_fraction": 1.0 - math.exp(-eta), "n": n_rep, "connected": k,
                             "p": k / n_rep, "ci95": [lo, hi]})
            th = threshold([r["eta"] for r in rows], [r["connected"] for r in rows], [r["n"] for r in rows])
            cases.append({"shape": sname, "W": W, "D": D, "points": rows, "threshold": th})
            t50 = th["eta_50"]
            print(f"{sname:12s} W={W:5.1f} D={D:6.1f}  eta_50 = {('%.3f' % t50) if t50 is not None else '-':>6s}  "
                  f"95% [{_fmt(th['ci95'][0])}, {_fmt(th['ci95'][1])}]  P: "
                  + " ".join(f"{r['p']:.2f}" for r in rows), flush=True)
    return cases, cert_stats


def _fmt(x):
    return "-" if x is None else f"{x:.3f}"


def leg_case(seed, quick):
    """P(a Mars leg connects) just below the threshold, and the blocking rate per km -ln(P)/D (Wilson bounds)."""
    shape = SHAPES[LEG["shape"]]
    W, D = LEG["W"], LEG["D"]
    n = 30 if quick else LEG["replicates"]
    etas = LEG["etas"][1::2] if quick else LEG["etas"]
    rows = []
    for ei, eta in enumerate(etas):
        ss = np.random.SeedSequence(seed, spawn_key=(99, ei))
        k = sum(not blocked(*sample_discs(shape, eta, W, D, np.random.default_rng(ch)), W) for ch in ss.spawn(n))
        lo, hi = wilson(k, n)
        per_km = [max(0.0, -math.log(p) / D * 1000.0) if p > 0 else None for p in (hi, k / n, lo)]
        rows.append({"eta": float(eta), "n": n, "connected": int(k), "p": k / n, "ci95": [lo, hi],
                     "blocking_per_km": per_km[1], "blocking_per_km_ci95": [per_km[0], per_km[2]]})
        print(f"leg W={W:g} D={D:g} eta={eta:.2f}: P(connect) = {k}/{n} = {k / n:.3f} [{lo:.3f}, {hi:.3f}]; "
              f"blocked per km {per_km[1]:.3f} [{per_km[0]:.3f}, {_fmt(per_km[2])}]", flush=True)
    return {"shape": LEG["shape"], "W": W, "D": D, "points": rows}


def figure(cases, path):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    shapes = list(dict.fromkeys(c["shape"] for c in cases))
    fig = Figure(figsize=(4.2 * len(shapes), 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(shapes), squeeze=False)[0]
    for ax, sname in zip(axes, shapes):
        for c in (c for c in cases if c["shape"] == sname):
            eta = [p["eta"] for p in c["points"]]
            p = [p["p"] for p in c["points"]]
            lo = [p["ci95"][0] for p in c["points"]]
            hi = [p["ci95"][1] for p in c["points"]]
            line, = ax.plot(eta, p, "o-", ms=3, label=f"W = {c['W']:g} m, D = {c['D']:g} m")
            ax.fill_between(eta, lo, hi, color=line.get_color(), alpha=0.15)
        ax.axvline(1.128, color="k", ls=":", lw=0.8, label="equal discs, plane: η_c = 1.128")
        ax.axhline(0.5, color="0.5", lw=0.5)
        ax.set_xlabel("covering number of the keep-out discs η [-]")
        ax.set_ylabel("P(corridor connects)")
        ax.set_title(sname.replace("_", " "))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    fig.savefig(path, dpi=150)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--replicates", type=int, default=None, help="corridors per point (default 120; 20 with --quick)")
    ap.add_argument("--certificates", type=int, default=None,
                    help="replicates per point of the first box also checked by the certificate (default 10; 3 quick)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--shapes", default=None, help="comma list of shapes to run (default all)")
    ap.add_argument("--boxes", default=None, help="comma list WxD of the full boxes to run, e.g. 5x10,10x20 (default all)")
    ap.add_argument("--no-leg", action="store_true", help="skip the Mars leg case")
    a = ap.parse_args(argv)
    boxes = QUICK_BOXES if a.quick else FULL_BOXES
    etas = QUICK_ETAS if a.quick else FULL_ETAS
    n_rep = a.replicates or (20 if a.quick else 120)
    n_cert = a.certificates if a.certificates is not None else (3 if a.quick else 10)
    t0 = time.perf_counter()
    shapes = SHAPES if a.shapes is None else {k: SHAPES[k] for k in a.shapes.split(",")}
    if a.boxes is not None:
        boxes = tuple(tuple(float(v) for v in b.split("x")) for b in a.boxes.split(","))
    cases, cert = run(shapes, boxes, etas, n_rep, a.seed, n_cert)
    leg = None if a.no_leg else leg_case(a.seed, a.quick)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    doc = {"schema": "rovsim.connectivity_curve/1", "quick": a.quick, "seed": a.seed, "replicates": n_rep,
           "size_parameter_1_m": S_VIKING, "shapes": SHAPES, "equal_disc_threshold": 1.12808737,
           "cases": cases, "leg": leg, "certificate_check": cert, "elapsed_s": time.perf_counter() - t0}
    (out / "connectivity_curve.json").write_text(json.dumps(doc, indent=2) + "\n")
    figure(cases, out / "connectivity_curve.png")
    print(f"certificate cross-check: {cert['agree']} of {cert['checked']} agree, {cert['verified']} verified; "
          f"{doc['elapsed_s']:.0f} s")
    return 0 if cert["agree"] == cert["checked"] else 1


if __name__ == "__main__":
    sys.exit(main())
