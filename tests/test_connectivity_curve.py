"""validation/connectivity_curve.py: the exact wall-to-wall cluster test on constructed scenes, its lens
geometry against brute force, and the --quick run (JSON, figure, agreement with the map mode's certificates).

Truths used here:
* constructed scenes whose verdict is known by inspection (a chain of discs across the strip, the same
  chain with one gap, a chain joined only beyond a wall);
* the d-range of a lens by brute force: the extreme d over a dense polar grid of points in both discs;
* the certificate of rovsim.sim.map.certificate (independent code) on the same sampled corridors.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from _script_loader import load_module

SCRIPT = Path(__file__).resolve().parents[1] / "validation" / "connectivity_curve.py"


@pytest.fixture(scope="module")
def mod():
    return load_module(SCRIPT)


def test_chain_across_the_strip_blocks_and_a_gap_opens_it(mod):
    W = 2.0
    d = np.linspace(-2.3, 2.3, 6)  # spacing 0.92 < 2 R = 1.0: overlapping, the end discs reach past both walls
    c = np.stack([np.full(6, 5.0), d], axis=1)
    R = np.full(6, 0.5)
    assert mod.blocked(c, R, W)
    c2 = c.copy()
    c2[3:, 0] += 1.01  # shift half the chain by more than the overlap allows: a gap
    assert not mod.blocked(c2, R, W)
    assert not mod.blocked(np.zeros((0, 2)), np.zeros(0), W)


def test_discs_from_beyond_the_walls(mod):
    W = 1.0
    # one disc wider than the strip touches both walls alone
    assert mod.blocked(np.array([[0.0, 0.0]]), np.array([1.2]), W)
    # two discs centred above the top wall, overlapping only beyond it (their lens lies at d > W), and two
    # below: each reaches 0.2 m into the strip, the middle stays free
    c = np.array([[0.0, 1.3], [0.9, 1.3], [0.0, -1.3], [0.9, -1.3]])
    R = np.full(4, 0.5)
    lo, hi = mod._lens_d_range(c[:1], c[1:2], R[:1], R[1:2])
    assert lo[0] > W
    assert not mod.blocked(c, R, W)
    # a disc in the middle joining a top disc and a bottom disc inside the strip closes it
    c2 = np.vstack([c, [[0.45, 0.0]]])
    R2 = np.append(R, 0.9)  # reaches d = ±0.9 (no wall alone); 1.375 m from each outer centre < 0.9 + 0.5
    assert mod.blocked(c2, R2, W)


def test_lens_d_range_matches_brute_force(mod):
    rng = np.random.default_rng(7)
    for _ in range(40):
        ci = rng.normal(size=2)
        Ri = rng.uniform(0.3, 1.5)
        Rj = rng.uniform(0.3, 1.5)
        ang = rng.uniform(0, 2 * np.pi)
        dist = rng.uniform(0.0, 0.98 * (Ri + Rj))
        cj = ci + dist * np.array([np.cos(ang), np.sin(ang)])
        lo, hi = mod._lens_d_range(ci[None], cj[None], np.array([Ri]), np.array([Rj]))
        r = np.sqrt(np.linspace(0, 1, 700))[:, None] * Ri
        th = np.linspace(0, 2 * np.pi, 1400)[None, :]
        px, py = ci[0] + r * np.cos(th), ci[1] + r * np.sin(th)
        inside = np.hypot(px - cj[0], py - cj[1]) <= Rj
        # the grid resolves the extremes to ~ R (π/1400)² + R/700 ~ 2e-3 m
        assert lo[0] == pytest.approx(py[inside].min(), abs=5e-3)
        assert hi[0] == pytest.approx(py[inside].max(), abs=5e-3)


def test_wilson_interval_known_values(mod):
    # Wilson (1927) interval for 0/10 is [0, 0.2775] and for 5/10 is [0.2366, 0.7634] (z = 1.96)
    assert mod.wilson(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-4)
    assert mod.wilson(5, 10) == pytest.approx((0.23659, 0.76341), abs=1e-4)


def test_quick_run_writes_curve_and_agrees_with_certificates(mod, tmp_path):
    assert mod.main([str(tmp_path), "--quick"]) == 0
    doc = json.loads((tmp_path / "connectivity_curve.json").read_text())
    cert = doc["certificate_check"]
    assert cert["checked"] > 0 and cert["agree"] == cert["checked"] and cert["verified"] == cert["checked"]
    for case in doc["cases"]:
        p = [pt["p"] for pt in case["points"]]
        assert p[0] >= 0.5 >= p[-1]  # connected below the grid, blocked above it
        for pt in case["points"]:
            assert pt["ci95"][0] <= pt["p"] <= pt["ci95"][1]
        th = case["threshold"]
        assert th["eta_50"] is not None and 0.7 < th["eta_50"] < 1.5
    assert doc["leg"]["W"] == 25.0 and doc["leg"]["D"] == 400.0
    assert (tmp_path / "connectivity_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
