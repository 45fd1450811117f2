"""Statistical terrain model (thesis §2.2, Eqs. 2.1-2.6, 2.10-2.12, Table 3.4).

Slopes are Gaussian in angle; bumps (rocks) and ditches are Poisson in the
plane with exponential sizes (Golombek & Rapp).  All functions are numpy
vectorised.  Units: lengths [m], angles [rad], L [1/m^2], s [1/m].

References
----------
.. [1] The seed thesis, *Design Methods for Cost-Effective Teams of Mobile
   Robots in Uncertain Terrain*, Ch. 2.
.. [2] Golombek, M. and Rapp, D. (1997), Size-frequency distributions of rocks
   on Mars and Earth analog sites, JGR 102(E2).
.. [3] Golombek, M. P. et al. (2003), Rock size-frequency distributions on Mars
   and implications for Mars Exploration Rover landing safety and operations,
   JGR 108(E12), 8086: F_k(D) = k exp(-q(k) D), q(k) = 1.79 + 0.152/k.
"""

from __future__ import annotations

import numpy as np
from scipy.special import erf

from rovsim.io.rock_abundance import golombek_rapp_q, rock_abundance_area_fraction, size_frequency_from_rock_abundance  # noqa: F401  (re-exported: the rock model belongs with the terrain statistics)

_SQRT2 = np.sqrt(2.0)
_SQRT2PI = np.sqrt(2.0 * np.pi)


# ----------------------------------------------------------------------------
# Slopes
# ----------------------------------------------------------------------------
def slope_pdf(theta, sigma, mean=0.0):
    r"""Gaussian slope PDF :math:`f_\theta(\theta)` (§2.2.2, Table 4.2).

    Parameters
    ----------
    theta : numeric
        Slope angle along the heading [rad]; positive is uphill.
    sigma : numeric
        Standard deviation of slope angle [rad].
    mean : numeric
        Mean slope [rad]; the thesis uses 0.
    """
    z = (np.asanyarray(theta) - mean) / sigma
    return np.exp(-0.5 * z * z) / (sigma * _SQRT2PI)


def slope_probability(lo, hi, sigma, mean=0.0):
    r"""Probability that a slope lies in ``[lo, hi]`` [-], the integral in Eq. (3.14).

    .. math:: P = \tfrac12\left[\mathrm{erf}\frac{hi-\mu}{\sqrt2\sigma}
              - \mathrm{erf}\frac{lo-\mu}{\sqrt2\sigma}\right]
    """
    return 0.5 * (erf((np.asanyarray(hi) - mean) / (_SQRT2 * sigma)) - erf((np.asanyarray(lo) - mean) / (_SQRT2 * sigma)))


def slope_partial_moment(lo, hi, sigma, mean=0.0):
    r"""First partial moment :math:`\int_{lo}^{hi}\theta f_\theta d\theta` [rad].

    For a zero-mean Gaussian this is
    :math:`\frac{\sigma}{\sqrt{2\pi}}(e^{-lo^2/2\sigma^2}-e^{-hi^2/2\sigma^2})`,
    the numerator of Eq. (2.10) and of Table 3.4's :math:`\hat T_{usc}`.
    """
    lo = np.asanyarray(lo, dtype=float)
    hi = np.asanyarray(hi, dtype=float)
    a = (lo - mean) / sigma
    b = (hi - mean) / sigma
    with np.errstate(over="ignore", invalid="ignore"):
        g = sigma / _SQRT2PI * (np.exp(-0.5 * a * a) - np.exp(-0.5 * b * b))
    return g + mean * slope_probability(lo, hi, sigma, mean)


def mean_slope(theta_lo, theta_hi, sigma, mean=0.0):
    r"""Mean of the slopes driven on, Eq. (2.10) [rad].

    .. math:: \bar\theta = \frac{\int_{\theta_{lo}}^{\theta_{hi}}\theta f_\theta d\theta}
                               {\int_{\theta_{lo}}^{\theta_{hi}} f_\theta d\theta}

    Parameters
    ----------
    theta_lo : numeric
        Lower bound, the signed allowable downhill slope (-θ_dn) [rad].
    theta_hi : numeric
        Upper bound, the allowable uphill slope θ_up [rad].
    sigma, mean : numeric
        Slope distribution [rad].
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        return slope_partial_moment(theta_lo, theta_hi, sigma, mean) / slope_probability(theta_lo, theta_hi, sigma, mean)


def slope_patch_count(distance, patch_length):
    """Number of slope patches met over ``distance``, Eq. (2.1): D/B [-].

    Parameters
    ----------
    distance : numeric
        Path length D [m].
    patch_length : numeric
        Slope patch length Δ, equal to the wheelbase B [m].
    """
    return np.asanyarray(distance) / patch_length


# ----------------------------------------------------------------------------
# Bumps and ditches
# ----------------------------------------------------------------------------
def cumulative_frequency(h, L, s):
    """Rocks per area with size >= h, Eq. (2.2): N(h) = L e^{-s h} [1/m^2].

    Parameters
    ----------
    h : numeric
        Obstacle magnitude [m].
    L : numeric
        Areal density of obstacles of any size [1/m^2].
    s : numeric
        Exponential size parameter [1/m].
    """
    return L * np.exp(-s * np.asanyarray(h))


def frequency_density(h, L, s):
    """Size-frequency density n(h) = L s e^{-s h}, Eq. (2.3) [1/m^3]."""
    return L * s * np.exp(-s * np.asanyarray(h))


def size_pdf(y, s):
    """PDF of obstacle size f(y) = s e^{-s y}, Eq. (2.6) [1/m]."""
    return s * np.exp(-s * np.asanyarray(y))


def _g0(y, s, c):
    # s * integral_y^inf (c + t) s e^{-st} dt / L  ... helper: e^{-sy}(s y + s c + 1)
    y = np.asanyarray(y, dtype=float)
    with np.errstate(invalid="ignore", over="ignore"):
        out = np.exp(-s * y) * (s * y + s * c + 1.0)
    return np.where(np.isinf(y), 0.0, out)


def _g1(y, s, c):
    # e^{-sy}(s^2 c y + s c + s^2 y^2 + 2 s y + 2)
    y = np.asanyarray(y, dtype=float)
    with np.errstate(invalid="ignore", over="ignore"):
        out = np.exp(-s * y) * (s * s * c * y + s * c + s * s * y * y + 2.0 * s * y + 2.0)
    return np.where(np.isinf(y), 0.0, out)


def encounter_rate(y0, y1, width, L, s):
    r"""Encounters per metre with obstacles of size in (y0, y1), Eq. (2.5) [1/m].

    .. math:: \lambda(y_0,y_1) = \int_{y_0}^{y_1}(c+y)\,n(y)\,dy
              = \frac{L}{s}\left[e^{-sy_0}(sy_0+sc+1) - e^{-sy_1}(sy_1+sc+1)\right]

    with path width :math:`c = C + 2b_w` (Fig. 2.9).

    Parameters
    ----------
    y0, y1 : numeric
        Size bounds [m]; ``y1`` may be ``np.inf``.
    width : numeric
        Robot path width C + 2 b_w [m].
    L : numeric
        Areal density [1/m^2].
    s : numeric
        Size parameter [1/m].
    """
    return L / s * (_g0(y0, s, width) - _g0(y1, s, width))  # Eq. (2.5)


def mean_encountered_size(y0, y1, width, s):
    r"""Mean size of the obstacles met with size in (y0, y1), Eq. (2.12) [m].

    .. math:: \bar Y = \frac{\int y (c+y) f(y) dy}{\int (c+y) f(y) dy}

    Closed form (Table 3.4 with errata 1-2):
    :math:`\frac{1}{s}\frac{g_1(y_0)-g_1(y_1)}{g_0(y_0)-g_0(y_1)}` with
    :math:`g_0(y)=e^{-sy}(sy+sc+1)` and
    :math:`g_1(y)=e^{-sy}(s^2cy+sc+s^2y^2+2sy+2)`.
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        return (_g1(y0, s, width) - _g1(y1, s, width)) / (s * (_g0(y0, s, width) - _g0(y1, s, width)))
