"""ESLV (thesis §3.2, Table 3.4, App. D) against independent truths.

* Table 3.4's N and T̂ of all eight classes are recomputed from their
  *definitions* (Eqs. 2.5, 2.12, 3.2-3.7, 3.14) with ``scipy.integrate.quad``
  and the Gaussian PDF of ``scipy.stats.norm``, and from Table 3.4's printed
  closed forms (typed here from the thesis, with errata 1-3 applied).
* App. D's closed form E[T] = T̄(1+K_c)/(1-K_m) is checked against the
  truncated layer series of Eq. (D.9).
* Limiting cases: no obstacles, σ → 0, y* → ∞, K_m ≥ 1.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate, stats
from scipy.special import erf

import rovsim
from rovsim.model import eslv as es

QUAD = dict(epsabs=0.0, epsrel=1e-12, limit=200)
# quad is good to ~1e-13 here; the closed forms subtract nearly equal terms
# (e.g. 1 - erf), so 1e-9 relative is a safe, still tight, tolerance.
RTOL = 1e-9


def quad(fun, a, b):
    return integrate.quad(fun, a, b, **QUAD)[0]


def _inputs(design, mission, **over):
    """Keyword arguments of es.obstacle_classes for a design on a mission."""
    t, dl, k = mission.terrain, mission.delays, mission.constants
    kw = dict(
        v=k.velocity_factor * (2.0 * design.h + design.L),  # Table E.1
        patch=design.B,  # Δ = B (§2.2.2)
        width=design.C + 2.0 * design.b_w,
        theta_up=design.theta_up,
        theta_dn=design.theta_dn,
        slope_sigma=t.slope_sigma,
        h=design.h,
        L=design.L,
        bump_L=t.bump_L,
        bump_s=t.bump_s,
        ditch_L=t.ditch_L,
        ditch_s=t.ditch_s,
        k_slope=dl.k_slope,
        t_star_bump=dl.t_star_bump,
        t_star_ditch=dl.t_star_ditch,
    )
    kw.update(over)
    return kw


def table34_by_quadrature(kw):
    """N per metre and T̂ [s] of the eight classes from their defining integrals."""
    v, D1 = kw["v"], kw["patch"]
    pdf = lambda x: stats.norm.pdf(x, 0.0, kw["slope_sigma"])  # noqa: E731
    up, dn = kw["theta_up"], -kw["theta_dn"]  # signed limits (θ_dn is a magnitude)
    N, T = {}, {}
    # Slopes, Eq. (3.14) per metre (D = 1 m) and Eqs. (3.5)-(3.7).
    N["usc"] = quad(pdf, 0.0, up) / D1
    mean_up = quad(lambda x: x * pdf(x), 0.0, up) / quad(pdf, 0.0, up)
    T["usc"] = kw["k_slope"] * D1 * mean_up / (v * up)  # Eq. (3.5), linear in θ
    N["usm"] = quad(pdf, up, np.inf) / D1
    T["usm"] = D1 / v  # Eq. (3.7)
    N["dsc"] = quad(pdf, dn, 0.0) / D1
    T["dsc"] = 0.0  # Eq. (3.6)
    N["dsm"] = quad(pdf, -np.inf, dn) / D1
    T["dsm"] = D1 / v
    # Bumps and ditches, Eqs. (2.5), (2.12), (3.2), (3.4).
    c = kw["width"]
    for kind, ystar, Ld, s, tstar in (
        ("b", kw["h"], kw["bump_L"], kw["bump_s"], kw["t_star_bump"]),
        ("d", kw["L"], kw["ditch_L"], kw["ditch_s"], kw["t_star_ditch"]),
    ):
        rate = lambda y: (c + y) * Ld * s * math.exp(-s * y)  # noqa: E731  (c+y) n(y)
        w = lambda y: (c + y) * s * math.exp(-s * y)  # noqa: E731  (c+y) f(y)
        yw = lambda y: y * w(y)  # noqa: E731
        N[kind + "c"] = quad(rate, 0.0, ystar)
        N[kind + "m"] = quad(rate, ystar, np.inf)
        T[kind + "c"] = tstar / ystar * quad(yw, 0.0, ystar) / quad(w, 0.0, ystar)
        T[kind + "m"] = (math.pi - 2.0) / (2.0 * v) * quad(yw, ystar, np.inf) / quad(w, ystar, np.inf)
    return N, T


def table34_printed(kw):
    """Table 3.4 as printed in the thesis (per metre, D = 1), with errata 1-3:
    θ_dn enters as the signed slope -θ_dn; the traversable-obstacle N is the
    integral from 0 to y*; its T̂ numerator has s(C+2b_w)+2 in place of sB+2."""
    v, Dl, sig = kw["v"], kw["patch"], kw["slope_sigma"]
    up, dn = kw["theta_up"], -kw["theta_dn"]
    e_up, e_dn = erf(up / math.sqrt(2 * sig**2)), erf(dn / math.sqrt(2 * sig**2))
    N = {
        "usc": e_up / (2 * Dl),
        "usm": (1 - e_up) / (2 * Dl),
        "dsc": -e_dn / (2 * Dl),
        "dsm": (1 + e_dn) / (2 * Dl),
    }
    T = {
        "usc": kw["k_slope"] * Dl / (v * up) * 2 / e_up * sig / math.sqrt(2 * math.pi) * (1 - math.exp(-(up**2) / (2 * sig**2))),
        "usm": Dl / v,
        "dsc": 0.0,
        "dsm": Dl / v,
    }
    c = kw["width"]
    for kind, y, L, s, tstar in (
        ("b", kw["h"], kw["bump_L"], kw["bump_s"], kw["t_star_bump"]),
        ("d", kw["L"], kw["ditch_L"], kw["ditch_s"], kw["t_star_ditch"]),
    ):
        E = math.exp(-s * y)
        big = s * s * c * y + s * c + s * s * y * y + 2 * s * y + 2
        N[kind + "c"] = L / s * (s * c + 1 - E * (s * y + s * c + 1))
        N[kind + "m"] = L * E * (s * y + s * c + 1) / s
        T[kind + "c"] = tstar / y * (s * c + 2 - E * big) / (s * (s * c + 1 - E * (s * c + s * y + 1)))
        T[kind + "m"] = (math.pi - 2) / (2 * v) * E * big / (s * E * (s * c + s * y + 1))
    return N, T


def _designs(table43):
    from dataclasses import replace

    return [
        table43,
        replace(table43, h=0.05, L=0.2, theta_up=0.4, theta_dn=0.3),
        replace(table43, h=0.3, L=0.1, theta_up=1.1, theta_dn=0.9, B=1.2, b_w=0.1),
    ]


@pytest.mark.parametrize("truth", [table34_by_quadrature, table34_printed], ids=["quadrature", "printed_with_errata"])
@pytest.mark.parametrize("i", range(3))
def test_table_3_4_all_eight_classes(mission, table43, i, truth):
    """N and T̂ of every class against the defining integrals and the printed table."""
    kw = _inputs(_designs(table43)[i], mission)
    got = es.obstacle_classes(**kw)
    N, T = truth(kw)
    for c in es.CLASSES:
        assert float(got.N[c]) == pytest.approx(N[c], rel=RTOL), ("N", c)
        assert float(got.T_hat[c]) == pytest.approx(T[c], rel=RTOL, abs=1e-300), ("T_hat", c)


def test_slope_classes_partition_all_slopes(mission, table43):
    # The four slope classes cover every slope exactly once: Σ N = 1/Δ (Eq. 2.1).
    kw = _inputs(table43, mission)
    got = es.obstacle_classes(**kw)
    total = sum(float(got.N[c]) for c in ("usc", "usm", "dsc", "dsm"))
    assert total == pytest.approx(1.0 / kw["patch"], rel=1e-14)


def test_table43_eslv_from_independent_quadrature(mission, table43):
    """K_c, K_m (Eqs. 3.16-3.17, with T̄ = D/v) and ESLV (3.15) rebuilt from the
    quadrature table agree with rovsim.evaluate on the Table 4.3 design."""
    kw = _inputs(table43, mission)
    N, T = table34_by_quadrature(kw)
    v = kw["v"]
    K_c = sum(N[c] * T[c] * v for c in ("usc", "dsc", "bc", "dc"))
    K_m = sum(N[c] * T[c] * v for c in ("usm", "dsm", "bm", "dm"))
    ev = rovsim.evaluate(table43, mission)
    assert ev.nominal_velocity == pytest.approx(v, rel=1e-15)
    assert ev.K_c["total"] == pytest.approx(K_c, rel=RTOL)
    assert ev.K_m["total"] == pytest.approx(K_m, rel=RTOL)
    assert ev.eslv == pytest.approx(v * (1 - K_m) / (1 + K_c), rel=RTOL)
    for c in es.CLASSES:
        assert ev.N_per_m[c] == pytest.approx(N[c], rel=RTOL)
        assert ev.NT_per_m[c] == pytest.approx(N[c] * T[c], rel=RTOL, abs=1e-300)
    # The per-class K's of evaluate() sum to the totals.
    assert sum(v_ for k_, v_ in ev.K_c.items() if k_ != "total") == pytest.approx(ev.K_c["total"], rel=1e-14)
    assert sum(v_ for k_, v_ in ev.K_m.items() if k_ != "total") == pytest.approx(ev.K_m["total"], rel=1e-14)


def test_closed_form_expected_time_matches_layer_series():
    # App. D: E[T] = T̄ + Σ_i (T̂_c,i + T̂_m,i), T̂_c,i = K_c K_m^(i-1) T̄, T̂_m,i = K_m^i T̄ (Eq. D.9).
    D, v = 1234.0, 1.3
    for K_c, K_m in ((0.5, 0.2), (0.1, 0.9), (0.0, 0.0)):
        Tbar = D / v
        series = Tbar + sum(K_c * K_m ** (i - 1) * Tbar + K_m**i * Tbar for i in range(1, 2000))
        assert float(es.expected_time(D, v, K_c, K_m)) == pytest.approx(series, rel=1e-12)
        if K_m < 1:
            r = es.eslv(v, es.ObstacleClasses({c: 0.0 for c in es.CLASSES}, {c: 0.0 for c in es.CLASSES}))
            assert float(r.eslv) == v  # no obstacles -> ESLV = v
    assert np.isinf(es.expected_time(D, v, 0.1, 1.0))
    assert np.isinf(es.expected_time(D, v, 0.1, 1.5))


# ----------------------------------------------------------------------------
# Delay functions (Eqs. 3.2-3.7), hand calculations
# ----------------------------------------------------------------------------
def test_delay_functions_hand_values():
    # Eq. (3.2): t* y / y* = 0.1 s * 0.05/0.2 = 0.025 s
    assert float(es.delay_traversable_obstacle(0.05, 0.2, 0.1)) == pytest.approx(0.025, rel=1e-15)
    # Eq. (3.3): (π-2)/2 * 0.3 m = 0.5707963 * 0.3 = 0.1712389 m; Eq. (3.4) divides by v = 2 m/s.
    assert float(es.detour_obstacle(0.3)) == pytest.approx(0.17123889803846897, rel=1e-14)
    assert float(es.delay_avoid_obstacle(0.3, 2.0)) == pytest.approx(0.085619449019234, rel=1e-14)
    # Eq. (3.5): k Δ θ/(v θ_up) = 1 * 0.7 * 0.2/(1.4 * 0.8) = 0.125 s
    assert float(es.delay_uphill_slope(0.2, 0.8, 0.7, 1.4, 1.0)) == pytest.approx(0.125, rel=1e-15)
    # Eq. (3.7): Δ/v = 0.7/1.4 = 0.5 s
    assert float(es.delay_avoid_slope(0.7, 1.4)) == pytest.approx(0.5, rel=1e-15)
    # Eq. (3.18): CESLV of 12 identical robots
    assert float(es.ceslv(0.7, 12)) == pytest.approx(8.4, rel=1e-15)


# ----------------------------------------------------------------------------
# Limiting cases
# ----------------------------------------------------------------------------
def test_no_obstacles_eslv_equals_v(mission, table43):
    """L = 0 for bumps and ditches and σ → 0 with every slope traversable: ESLV = v.

    The only residual delay is the traversable-uphill term, which for σ ≪ θ_up
    is K_usc = k σ / (θ_up √(2π)) (see the σ → 0 test); with σ = 1e-7 rad that is
    ~4e-8, so a relative tolerance of 1e-7 is justified."""
    m = mission.replace(**{"terrain.bump_L": 0.0, "terrain.ditch_L": 0.0, "terrain.slope_sigma": 1e-7})
    ev = rovsim.evaluate(table43, m)
    assert ev.eslv_finite
    assert ev.eslv == pytest.approx(ev.nominal_velocity, rel=1e-7)
    assert ev.K_m["total"] == 0.0
    # With k = 0 as well there is no delay at all: exactly v.
    m0 = m.replace(**{"delays.k_slope": 0.0})
    assert rovsim.evaluate(table43, m0).eslv == pytest.approx(ev.nominal_velocity, rel=1e-15)


@pytest.mark.parametrize("sigma", [1e-3, 1e-5, 1e-7])
def test_sigma_to_zero_no_slope_delay(mission, table43, sigma):
    """σ → 0 with all slopes traversable: the avoided-slope classes vanish and
    K_usc → k σ/(θ_up√(2π)) (E[θ | 0<θ<θ_up] → σ√(2/π), the half-normal mean)."""
    kw = _inputs(table43, mission, slope_sigma=sigma)
    r = es.eslv(kw["v"], es.obstacle_classes(**kw))
    assert float(r.K["usm"]) == 0.0 and float(r.K["dsm"]) == 0.0  # erf saturates at 1 for θ/σ > 6
    assert float(r.K["dsc"]) == 0.0
    expected = kw["k_slope"] * sigma / (kw["theta_up"] * math.sqrt(2 * math.pi))
    # exact apart from e^{-θ_up²/2σ²} corrections (< 1e-30 here)
    assert float(r.K["usc"]) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("ystar", [2.0, 10.0, 1e3])
def test_large_ystar_no_detours(mission, table43, ystar):
    """y* → ∞: nothing is avoided, so K_m of bumps and ditches → 0 (N_bm ∝ e^{-s y*}).

    v is held at the Table 4.3 value so only y* changes."""
    kw = _inputs(table43, mission, h=ystar, L=ystar)
    r = es.eslv(kw["v"], es.obstacle_classes(**kw))
    s = mission.terrain.bump_s
    for c in ("bm", "dm"):
        val = float(r.K[c])
        assert np.isfinite(val), c
        # K_bm = N_bm Ȳ (π-2)/2 <= L e^{-s y*}(s y* + s c + 1)/s * (y* + 2/s) (a loose upper bound)
        bound = mission.terrain.bump_L * math.exp(-s * ystar) * (s * ystar + s * kw["width"] + 1) / s * (ystar + 2 / s)
        assert 0.0 <= val <= bound + 1e-300
    assert bool(r.finite)
    assert np.isfinite(float(r.eslv)) and float(r.eslv) > 0


def test_km_above_one_reported_not_crash(mission, table43):
    """A rock density so high that K_m >= 1: no finite ESLV, reported as such."""
    m = mission.replace(**{"terrain.bump_L": 60.0})
    ev = rovsim.evaluate(table43, m, team=12)
    assert ev.K_m["total"] >= 1.0 and np.isfinite(ev.K_m["total"])
    assert ev.eslv_finite is False
    assert ev.eslv == 0.0 and ev.ceslv == 0.0
    json.dumps(ev.to_dict(), allow_nan=False)  # still strict JSON
    kw = _inputs(table43, m)
    r = es.eslv(kw["v"], es.obstacle_classes(**kw))
    assert not bool(r.finite) and float(r.eslv) == 0.0


def test_km_exactly_one_has_no_finite_eslv():
    N = {c: 0.0 for c in es.CLASSES}
    T = {c: 0.0 for c in es.CLASSES}
    N["bm"], T["bm"] = 2.0, 0.25  # K_bm = N T v = 2 * 0.25 * 2 = 1
    r = es.eslv(2.0, es.ObstacleClasses(N, T))
    assert float(r.K_m) == 1.0
    assert not bool(r.finite) and float(r.eslv) == 0.0


# ----------------------------------------------------------------------------
# Properties
# ----------------------------------------------------------------------------
design_params = dict(
    B=st.floats(0.2, 2.0),
    b_w=st.floats(0.01, 0.3),
    theta_up=st.floats(0.05, 1.4),
    theta_dn=st.floats(0.05, 1.4),
    h=st.floats(0.01, 0.6),
    L=st.floats(0.01, 0.6),
    sigma=st.floats(0.01, 1.0),
    Ld=st.floats(0.0, 30.0),
)


def _kw_from(mission, table43, B, b_w, theta_up, theta_dn, h, L, sigma, Ld, bump_L=None):
    from dataclasses import replace

    d = replace(table43, B=B, b_w=b_w, theta_up=theta_up, theta_dn=theta_dn, h=h, L=L)
    return _inputs(d, mission, slope_sigma=sigma, bump_L=Ld if bump_L is None else bump_L, ditch_L=Ld)


@settings(max_examples=80, deadline=None)
@given(**design_params)
def test_eslv_never_exceeds_nominal_velocity(mission, table43, B, b_w, theta_up, theta_dn, h, L, sigma, Ld):
    kw = _kw_from(mission, table43, B, b_w, theta_up, theta_dn, h, L, sigma, Ld)
    r = es.eslv(kw["v"], es.obstacle_classes(**kw))
    e = float(r.eslv)
    assert 0.0 <= e <= kw["v"] * (1 + 1e-15)
    assert float(r.K_c) >= 0 and float(r.K_m) >= 0
    assert bool(r.finite) == (float(r.K_m) < 1)


@settings(max_examples=60, deadline=None)
@given(**design_params, dL=st.floats(0.01, 10.0))
def test_eslv_falls_as_rock_density_rises(mission, table43, B, b_w, theta_up, theta_dn, h, L, sigma, Ld, dL):
    lo = _kw_from(mission, table43, B, b_w, theta_up, theta_dn, h, L, sigma, Ld, bump_L=Ld)
    hi = _kw_from(mission, table43, B, b_w, theta_up, theta_dn, h, L, sigma, Ld, bump_L=Ld + dL)
    e_lo = float(es.eslv(lo["v"], es.obstacle_classes(**lo)).eslv)
    e_hi = float(es.eslv(hi["v"], es.obstacle_classes(**hi)).eslv)
    if e_lo > 0:
        assert e_hi < e_lo  # strictly: every bump class's N grows linearly with L
    else:
        assert e_hi == 0.0


def test_eslv_falls_with_rock_density_through_evaluate(mission, table43):
    # The same property end to end (masses and margins do not enter ESLV).
    vals = [rovsim.evaluate(table43, mission.replace(**{"terrain.bump_L": L})).eslv for L in (0.0, 1.0, mission.terrain.bump_L, 10.0, 20.0)]
    assert all(b < a for a, b in zip(vals, vals[1:]))


def test_obstacle_classes_vectorised(mission, table43):
    kw = _inputs(table43, mission)
    hs = np.array([0.05, 0.1, 0.2])
    kwv = dict(kw, h=hs, v=mission.constants.velocity_factor * (2 * hs + table43.L))
    got = es.obstacle_classes(**kwv)
    for i, h in enumerate(hs):
        one = es.obstacle_classes(**dict(kw, h=float(h), v=float(kwv["v"][i])))
        for c in es.CLASSES:
            assert np.ravel(got.N[c])[min(i, np.size(got.N[c]) - 1)] == pytest.approx(float(one.N[c]), rel=1e-14)
            assert np.ravel(got.T_hat[c])[min(i, np.size(got.T_hat[c]) - 1)] == pytest.approx(float(one.T_hat[c]), rel=1e-14)
