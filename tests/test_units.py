"""Unit conversions against their exact definitions and published values.

Exact definitions (NIST SP 811, App. B; the 1959 international yard and pound):
1 in = 0.0254 m, 1 ft = 0.3048 m, 1 lb = 0.45359237 kg, g_n = 9.80665 m/s²,
1 lbf = 1 lb x g_n, 1 psi = 1 lbf/in², 1 ksi = 1000 psi, 1 h = 3600 s,
1° = π/180 rad.  NIST's tabulated values (7 significant figures) are checked
separately: 1 lbf = 4.448222 N, 1 psi = 6.894757 kPa, 1 ksi = 6.894757 MPa.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from rovsim.io import units as u

EXACT = 1e-15  # products of exact decimal constants: only float rounding remains
INCH, FOOT, LB, GN = 0.0254, 0.3048, 0.45359237, 9.80665
LBF = LB * GN


@pytest.mark.parametrize(
    "text,dim,expected",
    [
        ("1 psi", u.PRESSURE, LBF / INCH**2),
        ("0.3 psi", u.PRESSURE, 0.3 * LBF / INCH**2),
        ("50 ksi", u.PRESSURE, 50e3 * LBF / INCH**2),
        ("2.3 lbf/in^1.7", u.FORCE * u.LENGTH ** (-1.7), 2.3 * LBF / INCH**1.7),
        ("16.8 lbf/in^2.7", u.FORCE * u.LENGTH ** (-2.7), 16.8 * LBF / INCH**2.7),
        ("2.3 lbf/in^(1.7)", u.FORCE * u.LENGTH ** (-1.7), 2.3 * LBF / INCH**1.7),
        ("0.0208 lbf/in^3", u.UNIT_WEIGHT, 0.0208 * LBF / INCH**3),
        ("12.2 ft/s^2", u.ACCEL, 12.2 * FOOT),
        ("145 W*h/kg", u.SPECIFIC_ENERGY, 145 * 3600.0),
        ("145 W·h/kg", u.SPECIFIC_ENERGY, 145 * 3600.0),
        ("24.98 deg", u.ANGLE, 24.98 * math.pi / 180),
        ("0.1 lb/in^3", u.DENSITY, 0.1 * LB / INCH**3),
        ("1000 lb", u.MASS, 1000 * LB),
        ("12.05 1/m", u.LINEAR_DENSITY, 12.05),
        ("5.61 1/m^2", u.AREAL_DENSITY, 5.61),
        ("5.61 m^-2", u.AREAL_DENSITY, 5.61),
        ("38.4 kg/kW", u.MASS_PER_POWER, 0.0384),
        ("1300 W/m^2", u.IRRADIANCE, 1300.0),
        ("10 min", u.TIME, 600.0),
        ("3 h", u.TIME, 10800.0),
        ("2 1/s", u.FREQ, 2.0),
        ("5 in", u.LENGTH, 5 * INCH),
        ("1e-3 km", u.LENGTH, 1.0),
        (".5 ft", u.LENGTH, 0.5 * FOOT),
    ],
)
def test_conversions_match_exact_definitions(text, dim, expected):
    assert u.to_si(text, dim) == pytest.approx(expected, rel=EXACT)


def test_constants_against_nist_tables():
    # NIST SP 811 Table B.8 values, given to 7 significant figures.
    assert u.LBF == pytest.approx(4.448222, rel=1e-7)
    assert u.PSI == pytest.approx(6.894757e3, rel=1e-7)
    assert u.KSI == pytest.approx(6.894757e6, rel=1e-7)
    assert u.LBM == 0.45359237 and u.INCH == 0.0254 and u.FOOT == 0.3048 and u.G0 == 9.80665
    assert u.DEG == math.pi / 180


def test_dimension_of_fractional_power_units():
    _, dim = u.parse_quantity("2.3 lbf/in^1.7")
    assert dim.close(u.Dim(kg=1, m=-0.7, s=-2))
    assert str(u.Dim(kg=1, m=-0.7, s=-2)) == "kg*m^-0.7*s^-2"


@pytest.mark.parametrize(
    "text,dim,match",
    [
        ("0.3 m", u.PRESSURE, r"'0.3 m' is a length \(m, cm, mm, km, in, ft\), not a pressure \(Pa, kPa, psi\)"),
        ("0.3 psu", u.PRESSURE, "unknown unit 'psu'"),
        ("psi", u.PRESSURE, "number"),
        ("0.3", u.PRESSURE, r"is a plain number, not a pressure"),
        ("1 lbf/", u.FORCE, "empty denominator"),
    ],
)
def test_bad_quantities_raise_unit_error(text, dim, match):
    with pytest.raises(u.UnitError, match=match):
        u.to_si(text, dim)


def test_non_string_quantity_rejected():
    with pytest.raises(u.UnitError, match="expected a string"):
        u.parse_quantity(0.3)


def test_non_finite_numbers_parse_as_such():
    # Parsing keeps them; the mission loader's range check rejects them (test_mission.py).
    assert math.isnan(u.to_si("nan psi", u.PRESSURE))
    assert u.to_si("inf m", u.LENGTH) == math.inf


@given(x=st.floats(-1e6, 1e6, allow_nan=False))
def test_linear_in_the_number(x):
    assert u.to_si(f"{x!r} psi", u.PRESSURE) == pytest.approx(x * LBF / INCH**2, rel=1e-14, abs=1e-300)
    assert u.to_si(f"{x!r} deg", u.ANGLE) == pytest.approx(x * math.pi / 180, rel=1e-14, abs=1e-300)
