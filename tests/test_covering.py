"""Covering number of the keep-out discs (rovsim.model.covering): closed form against quad, its
gradient against finite differences, sampled maps, and where it is reported.

Truths used here:
* the definition η = L ∫_{y*}^∞ π((y + w)/2)² s e^{-sy} dy, integrated by ``scipy.integrate.quad``;
* the limiting case y* = 0, w = 0: η = L π E[y²]/4 = π L / (2 s²) (E[y²] = 2/s² for an exponential);
* central differences of the closed form (its derivatives are derived independently, by Leibniz);
* sampled map-mode terrain (validation/covering_check.py): the mean over seeded maps of Σ π R² / area
  is an unbiased estimate of η, asserted within 4 SE.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate

from _script_loader import load_module
from rovsim.model import covering as cv
from rovsim.model.evaluation import evaluate

SCRIPT = Path(__file__).resolve().parents[1] / "validation" / "covering_check.py"


def _quad(limit, width, L, s):
    val, _ = integrate.quad(lambda y: math.pi * ((y + width) / 2.0) ** 2 * L * s * math.exp(-s * y), limit, math.inf,
                            epsabs=0.0, epsrel=1e-12, limit=200)
    return val


@pytest.mark.parametrize("limit,width,L,s", [(0.144, 0.796, 5.61, 12.05), (0.0, 0.3, 1.0, 12.05), (0.5, 0.1, 8.0, 3.0),
                                             (0.02, 2.0, 0.3, 40.0), (1.0, 0.5, 5.61, 12.05)])
def test_closed_form_matches_quad(limit, width, L, s):
    # quad reaches ~1e-13 on this smooth integrand; the closed form has no cancellation
    assert cv.covering_number(limit, width, L, s) == pytest.approx(_quad(limit, width, L, s), rel=1e-10)


def test_limiting_case_and_vectorisation():
    s, L = 12.05, 5.61
    assert cv.covering_number(0.0, 0.0, L, s) == pytest.approx(math.pi * L / (2 * s * s), rel=1e-14)
    assert cv.covering_number(0.3, 0.5, 0.0, s) == 0.0  # no obstacles, no covering
    lim = np.array([0.05, 0.1, 0.4])
    w = np.array([0.2, 0.8, 1.5])
    vec = cv.covering_number(lim, w, L, s)
    assert vec.shape == (3,)
    for i in range(3):
        assert vec[i] == pytest.approx(cv.covering_number(lim[i], w[i], L, s), rel=1e-15)


@pytest.mark.parametrize("limit,width", [(0.144, 0.796), (0.02, 0.3), (0.6, 1.9)])
def test_gradient_matches_central_differences(limit, width):
    L, s, h = 5.61, 12.05, 1e-6
    d_lim, d_w = cv.covering_gradient(limit, width, L, s)
    f = cv.covering_number
    # central differences: truncation error ~ h² f''' ~ 1e-10 relative here, rounding ~ 1e-16 / 1e-6
    assert d_lim == pytest.approx((f(limit + h, width, L, s) - f(limit - h, width, L, s)) / (2 * h), rel=1e-7)
    assert d_w == pytest.approx((f(limit, width + h, L, s) - f(limit, width - h, L, s)) / (2 * h), rel=1e-7)


def test_design_gradient_matches_central_differences(mission, table43):
    from dataclasses import replace

    g = cv.design_covering_gradient(table43, mission.terrain)
    h = 1e-6
    for name in ("B", "b_w", "h", "L"):
        up = replace(table43, **{name: getattr(table43, name) + h})
        dn = replace(table43, **{name: getattr(table43, name) - h})
        fd = (cv.design_covering(up, mission.terrain).total - cv.design_covering(dn, mission.terrain).total) / (2 * h)
        assert g[name] == pytest.approx(fd, rel=1e-7), name


def test_table_4_3_covers_58_percent_of_the_viking_ground(mission, table43):
    # the path planner's docstring states ~58 % for Table 4.3 at Viking Lander 1 (measured on maps earlier)
    c = cv.design_covering(table43, mission.terrain)
    assert c.total == pytest.approx(c.bump + c.ditch, rel=1e-15)
    assert c.area_fraction == pytest.approx(1 - math.exp(-c.total), rel=1e-14)
    assert 0.57 < c.area_fraction < 0.59


def test_sampled_maps_agree_within_4_se(mission):
    """4 designs x 3 densities, 16 seeded maps of 6 x 6 tiles each: the sampled mean within 4 SE of η."""
    mod = load_module(SCRIPT)
    rows = mod.check(mission, (1.0, 5.61, 8.0), n_maps=16, tiles=6, seed=3)
    assert len({r["design"] for r in rows}) == 4 and len({r["L"] for r in rows}) == 3
    for r in rows:
        assert abs(r["sampled_mean"] - r["closed_form"]) <= 4.0 * r["sampled_se"], r
        assert r["rel_err_quad"] < 1e-10


def test_script_quick_writes_json(tmp_path):
    mod = load_module(SCRIPT)
    assert mod.main([str(tmp_path), "--quick", "--maps", "8"]) == 0
    doc = json.loads((tmp_path / "covering_check.json").read_text())
    assert doc["all_within_4se"] and len(doc["rows"]) == 12


def test_evaluation_reports_the_covering(mission, table43):
    e = evaluate(table43, mission, team=1)
    want = cv.design_covering(table43, mission.terrain)
    assert e.covering["total"] == float(want.total)
    d = e.to_dict()
    assert d["covering"]["bump"] == float(want.bump) and d["covering"]["ditch"] == float(want.ditch)
    assert d["covering"]["equal_disc_threshold"] == cv.EQUAL_DISC_THRESHOLD
