"""Terrain model (thesis §2.2): closed forms against numerical integration.

Truths used here:
* Eq. (2.5), (2.11), (2.12) and (2.10) are *defined* as integrals; every closed
  form is checked against ``scipy.integrate.quad`` of that definition, with the
  Gaussian PDF taken from ``scipy.stats.norm`` (not from rovsim).
* λ(0, ∞) = L (c + 1/s) is the elementary integral ∫(c+y) L s e^{-sy} dy.
* Monotonicity and additivity are properties of the integrals (hypothesis).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate, stats

from rovsim.model import terrain as tr

# quad reaches ~1e-13 relative on these smooth integrands; 1e-9 leaves room for
# cancellation in the closed forms' differences (e.g. g0(y0) - g0(y1)).
RTOL = 1e-9
QUAD = dict(epsabs=0.0, epsrel=1e-12, limit=200)


def quad(fun, a, b):
    val, _err = integrate.quad(fun, a, b, **QUAD)
    return val


def lam_quad(y0, y1, c, L, s):
    """Eq. (2.5) by definition: ∫ (c + y) n(y) dy with n(y) = L s e^{-sy} (Eq. 2.3)."""
    return quad(lambda y: (c + y) * L * s * math.exp(-s * y), y0, y1)


def mean_size_quad(y0, y1, c, s):
    """Eq. (2.12) by definition, with f(y) = s e^{-sy} (Eq. 2.6)."""
    f = lambda y: s * math.exp(-s * y)  # noqa: E731
    return quad(lambda y: y * (c + y) * f(y), y0, y1) / quad(lambda y: (c + y) * f(y), y0, y1)


def path_width(design):
    return design.C + 2.0 * design.b_w  # C + 2 b_w (Fig. 2.9)


# ----------------------------------------------------------------------------
# Bumps and ditches
# ----------------------------------------------------------------------------
def _bounds(design):
    h = design.h
    return [(0.0, h), (h, np.inf), (0.0, np.inf), (0.05, 0.3), (0.5 * h, 2.0 * h)]


def test_encounter_rate_matches_quadrature_of_eq_2_5(mission, table43):
    t = mission.terrain
    c = path_width(table43)
    for y0, y1 in _bounds(table43):
        got = tr.encounter_rate(y0, y1, c, t.bump_L, t.bump_s)
        assert got == pytest.approx(lam_quad(y0, y1, c, t.bump_L, t.bump_s), rel=RTOL), (y0, y1)


def test_encounter_rate_total_is_elementary_integral(mission, table43):
    # ∫_0^∞ (c + y) L s e^{-sy} dy = L c + L/s  (hand integration).
    t = mission.terrain
    c = path_width(table43)
    assert tr.encounter_rate(0.0, np.inf, c, t.ditch_L, t.ditch_s) == pytest.approx(
        t.ditch_L * (c + 1.0 / t.ditch_s), rel=1e-14
    )


def test_mean_encountered_size_matches_quadrature_of_eq_2_12(mission, table43):
    t = mission.terrain
    c = path_width(table43)
    for y0, y1 in _bounds(table43):
        got = tr.mean_encountered_size(y0, y1, c, t.bump_s)
        assert got == pytest.approx(mean_size_quad(y0, y1, c, t.bump_s), rel=RTOL), (y0, y1)


def test_mean_size_of_all_obstacles_closed_form(mission, table43):
    # Over (0, ∞): E[y(c+y)]/E[c+y] with E[y] = 1/s, E[y^2] = 2/s^2 -> (c/s + 2/s^2)/(c + 1/s).
    s = mission.terrain.bump_s
    c = path_width(table43)
    expected = (c / s + 2.0 / s**2) / (c + 1.0 / s)
    assert tr.mean_encountered_size(0.0, np.inf, c, s) == pytest.approx(expected, rel=1e-14)


def test_cumulative_frequency_is_integral_of_density(mission):
    # Eq. (2.4): N(h) = ∫_h^∞ n(y) dy.
    t = mission.terrain
    for h in (0.0, 0.05, 0.3):
        n_int = quad(lambda y: tr.frequency_density(y, t.bump_L, t.bump_s), h, np.inf)
        assert tr.cumulative_frequency(h, t.bump_L, t.bump_s) == pytest.approx(n_int, rel=RTOL)
    assert quad(lambda y: tr.size_pdf(y, t.bump_s), 0.0, np.inf) == pytest.approx(1.0, rel=RTOL)


def test_encounter_rate_vectorised(mission):
    t = mission.terrain
    y1 = np.array([0.05, 0.1, 0.2, np.inf])
    got = tr.encounter_rate(0.0, y1, 0.8, t.bump_L, t.bump_s)
    assert got.shape == (4,)
    for g, b in zip(got, y1):
        assert g == pytest.approx(lam_quad(0.0, b, 0.8, t.bump_L, t.bump_s), rel=RTOL)


widths = st.floats(0.05, 3.0)
sizes = st.floats(0.0, 1.0)
s_params = st.floats(1.0, 50.0)
densities = st.floats(0.01, 20.0)


@settings(max_examples=60, deadline=None)
@given(c1=widths, dc=st.floats(1e-3, 2.0), y0=sizes, dy=st.floats(1e-3, 1.0), L=densities, s=s_params)
def test_encounter_rate_rises_with_track_width(c1, dc, y0, dy, L, s):
    # dλ/dc = ∫ n(y) dy > 0: a wider path meets more obstacles.
    lo = tr.encounter_rate(y0, y0 + dy, c1, L, s)
    hi = tr.encounter_rate(y0, y0 + dy, c1 + dc, L, s)
    # The exact increase is dc * (N(y0) - N(y0+dy)) (Eq. 2.4), positive.
    inc = dc * L * (math.exp(-s * y0) - math.exp(-s * (y0 + dy)))
    assert hi > lo
    assert hi - lo == pytest.approx(inc, rel=1e-6, abs=1e-12 * L)  # cancellation in hi - lo


@settings(max_examples=60, deadline=None)
@given(c=widths, a=sizes, d1=st.floats(0.0, 1.0), d2=st.floats(0.0, 1.0), L=densities, s=s_params)
def test_encounter_rate_is_additive_and_mean_size_bracketed(c, a, d1, d2, L, s):
    b, e = a + d1, a + d1 + d2
    lab, lbe, lae = (tr.encounter_rate(x, y, c, L, s) for x, y in ((a, b), (b, e), (a, e)))
    assert lab + lbe == pytest.approx(lae, rel=1e-9, abs=1e-15)
    if d1 + d2 > 1e-6:
        ybar = tr.mean_encountered_size(a, e, c, s)
        assert a - 1e-9 <= ybar <= e + 1e-9


# ----------------------------------------------------------------------------
# Slopes
# ----------------------------------------------------------------------------
def test_slope_pdf_is_gaussian(mission):
    sig = mission.terrain.slope_sigma
    th = np.linspace(-1.5, 1.5, 13)
    np.testing.assert_allclose(tr.slope_pdf(th, sig), stats.norm.pdf(th, 0.0, sig), rtol=1e-13)
    np.testing.assert_allclose(tr.slope_pdf(th, sig, 0.1), stats.norm.pdf(th, 0.1, sig), rtol=1e-13)


@pytest.mark.parametrize("mu", [0.0, 0.07])
@pytest.mark.parametrize("lo,hi", [(0.0, 0.9), (-0.7, 0.9), (-np.inf, -0.7), (0.9, np.inf), (-0.2, 0.0)])
def test_slope_integrals_match_quadrature(mission, lo, hi, mu):
    sig = mission.terrain.slope_sigma
    pdf = lambda x: stats.norm.pdf(x, mu, sig)  # noqa: E731
    p = quad(pdf, lo, hi)
    m1 = quad(lambda x: x * pdf(x), lo, hi)
    assert tr.slope_probability(lo, hi, sig, mu) == pytest.approx(p, rel=RTOL)
    assert tr.slope_partial_moment(lo, hi, sig, mu) == pytest.approx(m1, rel=RTOL, abs=1e-15)


def test_mean_slope_eq_2_10_matches_quadrature(mission, table43):
    # Eq. (2.10) between the signed downhill limit -θ_dn and θ_up.
    sig = mission.terrain.slope_sigma
    lo, hi = -table43.theta_dn, table43.theta_up
    pdf = lambda x: stats.norm.pdf(x, 0.0, sig)  # noqa: E731
    expected = quad(lambda x: x * pdf(x), lo, hi) / quad(pdf, lo, hi)
    assert tr.mean_slope(lo, hi, sig) == pytest.approx(expected, rel=RTOL)
    # θ_up > θ_dn, so more uphill than downhill slope is driven: the mean is positive.
    assert expected > 0


def test_mean_slope_symmetric_limits_is_zero(mission):
    sig = mission.terrain.slope_sigma
    assert tr.mean_slope(-0.6, 0.6, sig) == pytest.approx(0.0, abs=1e-15)


def test_slope_patch_count_eq_2_1():
    assert tr.slope_patch_count(1000.0, 0.5) == pytest.approx(2000.0, rel=1e-15)


# ----------------------------------------------------------------------------
# Rock abundance (Golombek-Rapp) -> Eq. (2.2)
# ----------------------------------------------------------------------------
def test_rock_abundance_conversion_by_hand():
    """k = 0.07: q = 1.79 + 0.152/0.07 = 1.79 + 2.171429 = 3.961429 1/m;
    L = 2 x 0.07 x 3.961429^2 / pi = 0.14 x 15.69292 / 3.141593 = 0.6993295 1/m^2.
    k = 0.19 (Pathfinder): q = 1.79 + 0.8 = 2.59 1/m; L = 0.38 x 6.7081 / pi = 0.8113967 1/m^2."""
    L, s = tr.size_frequency_from_rock_abundance(0.07)
    assert float(s) == pytest.approx(3.961429, rel=1e-6) and float(L) == pytest.approx(0.6993295, rel=1e-6)
    L, s = tr.size_frequency_from_rock_abundance(0.19)
    assert float(s) == pytest.approx(2.59, rel=1e-12) and float(L) == pytest.approx(0.8113967, rel=1e-6)


@pytest.mark.parametrize("k", [0.02, 0.07, 0.19, 0.35])
def test_rock_abundance_area_fraction_by_integration(k):
    """F(D) = ∫_D^∞ (π y²/4) n(y) dy with n = L s e^{-sy} (Eq. 2.3), integrated with quad:
    equals k at D = 0 (the matching condition), and k e^{-qD} (1 + qD + (qD)²/2) beyond."""
    L, s = (float(v) for v in tr.size_frequency_from_rock_abundance(k))

    def F(D):
        return integrate.quad(lambda y: 0.25 * np.pi * y * y * float(tr.frequency_density(y, L, s)), D, np.inf, epsrel=1e-12)[0]

    assert F(0.0) == pytest.approx(k, rel=1e-10)
    q = float(tr.golombek_rapp_q(k))
    for D in (0.1, 0.5, 1.5):
        gr = float(tr.rock_abundance_area_fraction(D, k))
        assert gr == pytest.approx(k * math.exp(-q * D), rel=1e-14)
        assert F(D) == pytest.approx(gr * (1 + q * D + 0.5 * (q * D) ** 2), rel=1e-9)


def test_rock_abundance_in_the_mission_loader(mission_path):
    from rovsim.io.mission import MissionError, load_mission

    m = load_mission(mission_path, overrides=[("terrain.rock_abundance", 0.07)])
    assert m.terrain.bump_s == pytest.approx(3.961429, rel=1e-6) and m.terrain.bump_L == pytest.approx(0.6993295, rel=1e-6)
    base = load_mission(mission_path)
    assert (m.terrain.ditch_s, m.terrain.ditch_L) == (base.terrain.ditch_s, base.terrain.ditch_L)  # ditches untouched
    # the override's provenance: the two bump parameters it replaced, old and new
    assert [(c.field, c.old, c.new) for c in m.changes] == [
        ("terrain.bump_L", base.terrain.bump_L, m.terrain.bump_L), ("terrain.bump_s", base.terrain.bump_s, m.terrain.bump_s)]
    for bad in (0.0, 1.0, -0.1, "7 %", True):
        with pytest.raises(MissionError) as exc:
            load_mission(mission_path, overrides=[("terrain.rock_abundance", bad)])
        assert "terrain.rock_abundance" in str(exc.value) and "0 < k < 1" in str(exc.value)
        assert "bump_L: missing" not in str(exc.value)


def test_rock_abundance_excludes_explicit_bumps(tmp_path, mission_path):
    from rovsim.io.mission import MissionError, load_mission

    text = mission_path.read_text(encoding="utf-8").replace('bump_L = "5.61 1/m^2"', 'bump_L = "5.61 1/m^2"\nrock_abundance = 0.07')
    p = tmp_path / "both.toml"
    p.write_text(text, encoding="utf-8")
    with pytest.raises(MissionError) as exc:
        load_mission(p)
    msg = str(exc.value)
    assert "terrain.rock_abundance" in msg and "terrain.bump_L" in msg and "terrain.bump_s" in msg


def test_pathfinder_mission_is_the_conversion():
    from rovsim.io.mission import load_mission

    m = load_mission("mars_pathfinder")
    L, s = tr.size_frequency_from_rock_abundance(0.19)
    assert (m.terrain.bump_L, m.terrain.bump_s) == (float(L), float(s))
    # ditches "as bumps", written with 4 significant figures in the file
    assert m.terrain.ditch_s == pytest.approx(float(s), rel=1e-12) and m.terrain.ditch_L == pytest.approx(float(L), rel=1e-4)
