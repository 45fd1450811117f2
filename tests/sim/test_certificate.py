"""Tests of rovsim.sim.map.certificate against independent truths.

Hand-made scenes have their verdict by construction (a wall of overlapping
discs, a ring, a gap of 1 µm); ``cell_impassable`` is compared with a brute
force over 3600 headings; random corridors are compared with the connectivity
of a 1 cm raster of the same discs (scipy.ndimage.label), with the raster's
own error bounded by a sandwich (see ``test_random_corridors_agree_with_raster``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from rovsim.sim.map.certificate import EPS, Certificate, SlopeCells, cell_impassable, separation_certificate

A = np.array([0.0, 0.0])
B = np.array([4.0, 0.0])
RECT = (-1.0, 5.0, 1.0)  # leg frame: t in (-1, 5), d in (-1, 1) [m]


def wall(x=2.0, R=0.2, pitch=0.35, lo=-1.05, hi=1.06):
    """A column of discs of radius R at t = x, centres ``pitch`` apart (2R > pitch: consecutive ones overlap)."""
    d = np.arange(lo, hi, pitch)
    return np.stack([np.full(d.size, x), d], axis=1), np.full(d.size, R)


def ring(centre, n=12, rho=0.6, R=0.17):
    """n discs of radius R on a circle of radius rho: chord 2 rho sin(pi/n) = 0.311 m < 2R = 0.34 m (overlap)."""
    th = 2 * np.pi * np.arange(n) / n
    return np.asarray(centre) + rho * np.stack([np.cos(th), np.sin(th)], axis=1), np.full(n, R)


# ----------------------------------------------------------------------------
# Hand-made scenes
# ----------------------------------------------------------------------------
def test_wall_across_the_corridor_separates():
    # The wall's end discs (d = -1.05, 1.05) reach past the walls d = -1, 1: hand construction.
    c, R = wall()
    cert = separation_certificate(A, B, RECT, c, R)
    assert cert is not None and cert.kind == "separates" and cert.uses_walls
    assert ("outside", -1) in cert.chain
    assert cert.crossings % 2 == 1
    assert cert.verify(A, B, RECT, c, R)
    assert cert.t_range[0] == pytest.approx(1.8, abs=1e-12) and cert.t_range[1] == pytest.approx(2.2, abs=1e-12)
    assert "within W = 1" in cert.verdict


@pytest.mark.parametrize("gap", [1e-6, 0.0])
def test_wall_with_a_gap_is_not_a_certificate(gap):
    # Two consecutive discs at distance 2R + gap: a gap of 1 µm is a passage; at gap 0 the open discs are
    # tangent and the tangent point itself is free, so a path still exists (exact topology).
    c, R = wall()
    k = 3
    c[k + 1:, 1] += (2 * R[0] - (c[k + 1, 1] - c[k, 1])) + gap
    c = c[c[:, 1] < 1.3]
    R = R[: c.shape[0]]
    assert separation_certificate(A, B, RECT, c, R) is None


@pytest.mark.parametrize("site, kind", [(A, "encloses_A"), (B, "encloses_B")])
def test_ring_round_a_site_encloses_it_in_any_corridor(site, kind):
    c, R = ring(site)
    for W in (1.0, 50.0):
        rect = (-60.0, 64.0, W)
        cert = separation_certificate(A, B, rect, c, R)
        assert cert is not None and cert.kind == kind and not cert.uses_walls
        assert cert.verify(A, B, rect, c, R)
        assert sorted(k for _, k in cert.chain) == list(range(12))


def test_ring_with_a_gap_is_not_a_certificate():
    c, R = ring(A)
    c, R = c[1:], R[1:]  # one disc removed: gap 2 x 0.311 - 2 x 0.17 = 0.28 m
    assert separation_certificate(A, B, (-60.0, 64.0, 50.0), c, R) is None


def test_wall_one_disc_short_of_the_corridor_wall():
    c, R = wall()
    short = c[:, 1] < 0.9  # the top disc (d = 1.05) removed: the next ends at 0.7 + 0.2 = 0.9 < W = 1
    assert separation_certificate(A, B, RECT, c[short], R[short]) is None
    # a disc at d = 0.85 bridges the top disc's place and reaches past the wall (0.85 + 0.2 > 1)
    c2 = np.vstack([c[short], [2.0, 0.85]])
    R2 = np.append(R[short], 0.2)
    cert = separation_certificate(A, B, RECT, c2, R2)
    assert cert is not None and cert.uses_walls and cert.verify(A, B, RECT, c2, R2)
    # exactly tangent to the wall (0.8 + 0.2 = W): a contact within EPS is not claimed (documented)
    c3 = np.vstack([c[short], [2.0, 0.8]])
    assert separation_certificate(A, B, RECT, c3, R2) is None


def test_wall_of_discs_and_impassable_cells():
    # Cells of side 0.5 at i = 4 (x in [2, 2.5)), j = 0, 1 (y in [0, 1)): the top one crosses d = W = 0.9.
    # g = (0.5, 0): G^2 = 0.25 > 0.2^2 + 0.3^2 = 0.13, impassable (hand calculation, Eq. of cell_impassable).
    rect = (-1.0, 5.0, 0.9)
    cells = SlopeCells(0.5, [[4, 0], [4, 1], [0, 1]], [[0.5, 0.0], [0.0, -0.5], [0.01, 0.0]], 0.3, 0.3, 0.2)
    # discs below: centre (2.25, -0.1) is 0.1 from the cell (4, 0) < R = 0.2
    d = np.arange(-0.1, -1.1, -0.3)
    c = np.stack([np.full(d.size, 2.25), d], axis=1)
    R = np.full(d.size, 0.2)
    cert = separation_certificate(A, B, rect, c, R, cells)
    assert cert is not None and cert.kind == "separates"
    kinds = [t for t, _ in cert.chain]
    assert kinds.count("cell") == 2 and kinds.count("disc") >= 1
    assert cert.verify(A, B, rect, c, R, cells)
    # the upper cell made passable (G = 0.1): the wall is open at its top
    open_cells = SlopeCells(0.5, cells.ij, [[0.5, 0.0], [0.0, -0.1], [0.01, 0.0]], 0.3, 0.3, 0.2)
    assert separation_certificate(A, B, rect, c, R, open_cells) is None
    assert not cert.verify(A, B, rect, c, R, open_cells)


def test_cells_meeting_at_a_corner_are_not_joined():
    # A diagonal staircase of impassable cells across the corridor: with half-open cells one diagonal
    # is passable through the corner, so corner contact is never claimed (module docstring).
    a = 0.5
    ij = [[4 + k, -3 + k] for k in range(6)]  # y from -1.5 to 1.5, each cell touching the next at a corner
    cells = SlopeCells(a, ij, np.tile([0.0, 0.6], (6, 1)), 0.3, 0.3, 0.2)
    assert separation_certificate(A, B, RECT, np.zeros((0, 2)), np.zeros(0), cells) is None
    # the same staircase with edge-sharing cells added separates
    ij2 = ij + [[5 + k, -3 + k] for k in range(5)]
    cells2 = SlopeCells(a, ij2, np.tile([0.0, 0.6], (11, 1)), 0.3, 0.3, 0.2)
    cert = separation_certificate(A, B, RECT, np.zeros((0, 2)), np.zeros(0), cells2)
    assert cert is not None and cert.verify(A, B, RECT, np.zeros((0, 2)), np.zeros(0), cells2)


def test_site_covered_is_not_a_separation():
    c = np.array([[0.1, 0.0], [3.0, 3.0]])
    R = np.array([0.3, 0.2])
    cert = separation_certificate(A, B, RECT, c, R)  # |A - c_0| = 0.1 < 0.3
    assert cert.kind == "start_covered" and cert.chain == (("disc", 0),)
    assert cert.verify(A, B, RECT, c, R)
    # an impassable cell [3, 4) x [-1, 0): B3 = (3.6, -0.2) lies inside it
    cells = SlopeCells(1.0, [[3, -1]], [[1.0, 0.0]], 0.3, 0.3, 0.2)
    B3 = np.array([3.6, -0.2])
    cert = separation_certificate(A, B3, RECT, c[1:], R[1:], cells)
    assert cert.kind == "goal_covered" and cert.chain == (("cell", 0),)
    assert cert.verify(A, B3, RECT, c[1:], R[1:], cells)
    # B = (4, 0) is on the cell's excluded edges x = 4 and y = 0: not covered, and the lone cell
    # (its bottom edge on the wall d = -W, a contact within EPS) separates nothing
    assert separation_certificate(A, B, RECT, c[1:], R[1:], cells) is None


def test_rotated_leg_gives_the_same_certificate():
    # Rotating and shifting the whole scene (A, B, discs) keeps the verdict: the corridor is in the leg frame.
    c, R = wall()
    th = math.radians(37.0)
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    off = np.array([123.4, -56.7])
    Aw, Bw, cw = A @ rot.T + off, B @ rot.T + off, c @ rot.T + off
    cert = separation_certificate(Aw, Bw, RECT, cw, R)
    assert cert is not None and cert.kind == "separates" and cert.verify(Aw, Bw, RECT, cw, R)
    short = c[:, 1] < 0.9
    assert separation_certificate(Aw, Bw, RECT, cw[short], R[short]) is None


def test_bad_input_is_rejected():
    c, R = wall()
    with pytest.raises(ValueError, match="strictly inside"):
        separation_certificate(A, B, (0.0, 5.0, 1.0), c, R)
    with pytest.raises(ValueError, match="radii"):
        separation_certificate(A, B, RECT, c, R[:-1])
    with pytest.raises(ValueError, match="side"):
        SlopeCells(0.0, [[0, 0]], [[0.0, 0.0]], 0.3, 0.3, 0.2)


# ----------------------------------------------------------------------------
# verify() rejects tampered certificates
# ----------------------------------------------------------------------------
def _replace(cert: Certificate, **kw) -> Certificate:
    d = {f: getattr(cert, f) for f in cert.__dataclass_fields__}
    d.update(kw)
    return Certificate(**d)


def test_verify_rejects_tampered_certificates():
    c, R = ring(A)
    rect = (-60.0, 64.0, 50.0)
    cert = separation_certificate(A, B, rect, c, R)
    assert cert.problems(A, B, rect, c, R) == []
    # a member removed
    chain = cert.chain[:5] + cert.chain[6:]
    di = np.array([k for _, k in chain])
    bad = _replace(cert, chain=chain, disc_index=di, disc_centres=c[di], disc_radii=R[di])
    assert any("do not overlap" in p for p in bad.problems(A, B, rect, c, R))
    # parity flipped
    bad = _replace(cert, crossings=cert.crossings + 1)
    assert not bad.verify(A, B, rect, c, R)
    # a radius not as in the scene
    bad = _replace(cert, disc_radii=cert.disc_radii + 0.01)
    assert any("differ" in p for p in bad.problems(A, B, rect, c, R))
    # the scene changed under the certificate: smaller discs leave gaps
    assert not cert.verify(A, B, rect, c, R - 0.02)
    # wrong kind for a ring
    assert not _replace(cert, kind="separates").verify(A, B, rect, c, R)
    assert not _replace(cert, kind="encloses_B").verify(A, B, rect, c, R)
    # a ring round A checked against a leg from outside the ring to B: parity even
    A2 = np.array([-2.0, 0.0])
    assert not cert.verify(A2, B, rect, c, R)


# ----------------------------------------------------------------------------
# cell_impassable against brute force
# ----------------------------------------------------------------------------
def test_cell_impassable_matches_brute_force_over_3600_headings():
    rng = np.random.default_rng(20240611)
    n = 3000
    g = rng.normal(0.0, 0.35, (n, 2))
    lims = rng.uniform(0.05, 0.5, (n, 3))
    phi = 2 * np.pi * np.arange(3600) / 3600
    u = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    agree = 0
    for k in range(n):
        up, dn, cs = lims[k]
        pitch = u @ g[k]
        roll = np.abs(u[:, 0] * g[k, 1] - u[:, 1] * g[k, 0])
        brute = not np.any((pitch <= up) & (pitch >= -dn) & (roll <= cs))
        G2 = float(g[k] @ g[k])
        thr = cs ** 2 + max(up, dn) ** 2
        if abs(G2 - thr) < 0.02 * thr:  # near the threshold the allowed set is narrower than 0.1 degree
            continue
        assert bool(cell_impassable(g[k], up, dn, cs)) == brute, (g[k], lims[k])
        agree += 1
    assert agree > 2500
    # vectorised over cells: shape (..., 2) -> (...)
    out = cell_impassable(g.reshape(50, 60, 2), 0.2, 0.25, 0.15)
    assert out.shape == (50, 60) and out.any() and not out.all()
    # hand values: G = 0.5 with limits 0.3, 0.3, 0.4: 0.25 > 0.16 + 0.09 is false (boundary allowed)
    assert not cell_impassable([0.5, 0.0], 0.3, 0.3, 0.4)
    assert cell_impassable([0.5, 0.0], 0.3, 0.3, 0.39)


# ----------------------------------------------------------------------------
# Random corridors against a raster
# ----------------------------------------------------------------------------
L_T, HALF_W = 4.0, 0.75  # corridor x in [0, 4], y in [-0.75, 0.75] (world = leg frame shifted by A)
A_R = np.array([0.25, 0.0])
B_R = np.array([3.75, 0.0])
RECT_R = (-0.25, 3.75, HALF_W)  # leg frame of A_R -> B_R


def _scene(rng, kind, eta):
    """Poisson discs at covering number eta (density x mean disc area), centres in the corridor grown by 0.4 m."""
    if kind == "equal":
        mean_area = math.pi * 0.1 ** 2
    else:  # R = 0.05 + Exp(0.075): E[R^2] = 0.125^2 + 0.075^2
        mean_area = math.pi * (0.125 ** 2 + 0.075 ** 2)
    box = (-0.4, L_T + 0.4, -HALF_W - 0.4, HALF_W + 0.4)
    area = (box[1] - box[0]) * (box[3] - box[2])
    n = rng.poisson(eta / mean_area * area)
    c = np.stack([rng.uniform(box[0], box[1], n), rng.uniform(box[2], box[3], n)], axis=1)
    R = np.full(n, 0.1) if kind == "equal" else 0.05 + rng.exponential(0.075, n)
    # as MapSource does, no disc covers A or B
    keep = (np.hypot(*(c - A_R).T) >= R) & (np.hypot(*(c - B_R).T) >= R)
    return c[keep], R[keep]


def raster_separated(c, R, h):
    """A and B in different 4-connected components of the free pixels (centre not in any open disc)."""
    nx, ny = int(round(L_T / h)), int(round(2 * HALF_W / h))
    xs = (np.arange(nx) + 0.5) * h
    ys = -HALF_W + (np.arange(ny) + 0.5) * h
    free = np.ones((nx, ny), bool)
    for (x, y), r in zip(c, R):
        i0, i1 = max(0, int((x - r) / h) - 1), min(nx, int((x + r) / h) + 2)
        j0, j1 = max(0, int((y - r + HALF_W) / h) - 1), min(ny, int((y + r + HALF_W) / h) + 2)
        if i0 >= i1 or j0 >= j1:
            continue
        dx = xs[i0:i1, None] - x
        dy = ys[None, j0:j1] - y
        free[i0:i1, j0:j1] &= dx * dx + dy * dy >= r * r
    lab, _ = ndimage.label(free)
    ia, ja = int(A_R[0] / h), int((A_R[1] + HALF_W) / h)
    ib, jb = int(B_R[0] / h), int((B_R[1] + HALF_W) / h)
    return not (lab[ia, ja] and lab[ia, ja] == lab[ib, jb])


def _path_clearance(c, R, hi):
    """Largest inflation δ in [0, hi] of every radius with no certificate (bisection to 1e-6 m): the
    clearance of the best path from A to B (by completeness of the method) [m]."""
    lo = 0.0
    while hi - lo > 1e-6:
        mid = 0.5 * (lo + hi)
        if separation_certificate(A_R, B_R, RECT_R, c, R + mid) is None:
            lo = mid
        else:
            hi = mid
    return lo


def test_random_corridors_agree_with_raster():
    """60 corridors 4 m x 1.5 m, covering numbers 0.9-1.1, equal (R = 0.1 m) or exponential discs.

    Truth: a 1 cm raster (pixel free when its centre is outside every open disc).  The raster is itself
    exact up to one pitch h, by a sandwich: a 4-connected raster path from A to B, with the segments from
    A and B to their pixel centres, keeps h / sqrt(2) from the discs, so it is a path among the discs
    shrunk by h (no certificate may exist for R - h); and a path among discs grown by h visits only free
    pixels, so when no certificate exists for R + h (and the method is complete) the raster is connected.
    Hence the checks: raster separated => certificate at R + h; raster connected => none at R - h;
    and a disagreement at R itself is explained only when the verdicts at R - h and R + h differ (the
    scene is critical within one pitch); it is then re-checked on a 0.25 cm raster.
    """
    h = 0.01
    seeds = np.random.SeedSequence(7).spawn(60)
    verdicts = {"separated": 0, "connected": 0}
    explained = []
    for k, ss in enumerate(seeds):
        rng = np.random.default_rng(ss)
        kind = "equal" if k % 2 == 0 else "exponential"
        eta = 0.9 + 0.2 * rng.random()
        c, R = _scene(rng, kind, eta)
        cert = separation_certificate(A_R, B_R, RECT_R, c, R)
        lo = separation_certificate(A_R, B_R, RECT_R, c, R - h)
        hi = separation_certificate(A_R, B_R, RECT_R, c, R + h)
        for x, r in ((cert, R), (lo, R - h), (hi, R + h)):
            if x is not None:
                assert x.verify(A_R, B_R, RECT_R, c, r)
        # monotone: larger discs can only block more
        assert lo is None or cert is not None
        assert cert is None or hi is not None
        assert cert is None or cert.kind not in ("start_covered", "goal_covered")
        sep = raster_separated(c, R, h)
        if sep:
            assert hi is not None, f"corridor {k}: raster separated but no certificate for R + h"
        else:
            assert lo is None, f"corridor {k}: raster connected but a certificate for R - h"
        verdicts["separated" if cert is not None else "connected"] += 1
        if sep != (cert is not None):
            assert (lo is None) != (hi is None), f"corridor {k}: unexplained disagreement"
            fine = raster_separated(c, R, h / 4)
            row = [k, kind, round(eta, 3), "raster separated" if sep else "raster connected",
                   "0.25 cm raster agrees" if fine == (cert is not None) else "0.25 cm raster still differs"]
            if cert is None:  # a path exists; its clearance must be below the pitch that closed it (sandwich)
                delta = _path_clearance(c, R, h)
                assert delta < h
                if fine:
                    assert delta < h / 4
                row.append(f"path clearance {delta * 1e3:.3f} mm")
            explained.append(tuple(row))
    print(f"\nverdicts {verdicts}; raster disagreements, all explained (critical within 1 cm): {len(explained)}")
    for row in explained:
        print("  ", row)
    # both verdicts occur, so the comparison tests something
    assert verdicts["separated"] >= 10 and verdicts["connected"] >= 10
