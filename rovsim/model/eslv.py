"""Time delays, the eight obstacle classes, ESLV and CESLV (thesis §3.2, Table 3.4, App. D).

Obstacle classes (Table 3.3): ``usc``/``usm`` uphill slopes crossed/avoided,
``dsc``/``dsm`` downhill slopes, ``bc``/``bm`` bumps, ``dc``/``dm`` ditches.
Counts are per metre of path, delays in seconds.  Units: [m], [rad], [s], [m/s].

With K_c = Σ_c N T̂ / T̄ and K_m = Σ_m N T̂ / T̄ (Eqs. 3.16, 3.17) the detour
cascade of App. D gives E[T] = T̄ (1+K_c)/(1-K_m) (D.12) and
ESLV = v (1-K_m)/(1+K_c) (Eqs. 3.15, D.13).  For K_m >= 1 the series diverges:
E[T] is infinite and there is no finite ESLV; :func:`eslv` then returns 0 and
:attr:`ESLVResult.finite` is False.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovsim.model import terrain as tr

__all__ = ["CLASSES", "CROSS_CLASSES", "AVOID_CLASSES", "ObstacleClasses", "obstacle_classes", "ESLVResult", "eslv", "ceslv"]

CROSS_CLASSES = ("usc", "dsc", "bc", "dc")
AVOID_CLASSES = ("usm", "dsm", "bm", "dm")
CLASSES = ("usc", "usm", "dsc", "dsm", "bc", "bm", "dc", "dm")


def delay_traversable_obstacle(y, y_star, t_star):
    """Delay to cross a bump or ditch of size y, Eq. (3.2): t* y / y* [s]."""
    return t_star * np.asanyarray(y) / y_star  # Eq. (3.2)


def delay_avoid_obstacle(y, v):
    """Delay to drive round an obstacle of size y, Eq. (3.4): (π-2) y / (2v) [s]."""
    return (np.pi - 2.0) * np.asanyarray(y) / (2.0 * v)  # Eq. (3.4)


def detour_obstacle(y):
    """Extra distance to drive round an obstacle of size y, Eq. (3.3): (π-2) y / 2 [m]."""
    return 0.5 * (np.pi - 2.0) * np.asanyarray(y)  # Eq. (3.3)


def delay_uphill_slope(theta, theta_up, patch, v, k):
    """Delay on a traversable uphill slope θ, Eq. (3.5): k Δ θ / (v θ_up) [s]."""
    return k * patch * np.asanyarray(theta) / (v * theta_up)  # Eq. (3.5)


def delay_avoid_slope(patch, v):
    """Delay to avoid an untraversable slope patch, Eq. (3.7): Δ / v [s]."""
    return patch / v  # Eq. (3.7)


@dataclass(frozen=True)
class ObstacleClasses:
    """Mean encounters per metre ``N`` and mean delay per encounter ``T_hat`` [s]
    for each of the eight classes (Table 3.4), as dicts keyed by class."""

    N: dict
    T_hat: dict

    def K(self, v) -> dict:
        """Per-class contribution N T̂ / T̄ = N T̂ v to K_c or K_m [-]."""
        return {c: self.N[c] * self.T_hat[c] * v for c in CLASSES}


def obstacle_classes(
    *,
    v,
    patch,
    width,
    theta_up,
    theta_dn,
    slope_sigma,
    h,
    L,
    bump_L,
    bump_s,
    ditch_L,
    ditch_s,
    k_slope,
    t_star_bump,
    t_star_ditch,
    slope_mean=0.0,
) -> ObstacleClasses:
    r"""Table 3.4 (with errata 1-3): N per metre and T̂ for the eight classes.

    Parameters
    ----------
    v : numeric
        Nominal velocity [m/s].
    patch : numeric
        Slope patch length Δ = B [m].
    width : numeric
        Path width C + 2 b_w [m].
    theta_up : numeric
        Allowable uphill slope [rad].
    theta_dn : numeric
        Allowable downhill slope, magnitude [rad] (signed slope -θ_dn).
    slope_sigma : numeric
        Slope standard deviation σ [rad].
    h, L : numeric
        Allowable bump height and ditch length, the y* of each type [m].
    bump_L, ditch_L : numeric
        Areal densities [1/m^2].
    bump_s, ditch_s : numeric
        Size parameters [1/m].
    k_slope : numeric
        k of Eq. (3.5) [-].
    t_star_bump, t_star_ditch : numeric
        t* of Eq. (3.2) [s].
    slope_mean : numeric
        Mean slope [rad]; Table 3.4 assumes 0 (the general Gaussian form is used).

    Notes
    -----
    Uphill: :math:`N_{usc} = \frac{1}{2\Delta}\mathrm{erf}\frac{\theta_{up}}{\sqrt2\sigma}`,
    :math:`\hat T_{usc} = \frac{k\Delta}{v\theta_{up}}E[\theta\,|\,0<\theta<\theta_{up}]`,
    :math:`N_{usm} = \frac{1}{2\Delta}[1-\mathrm{erf}\frac{\theta_{up}}{\sqrt2\sigma}]`,
    :math:`\hat T_{usm} = \Delta/v`; downhill likewise with θ_dn and
    :math:`\hat T_{dsc}=0` (Eq. 3.6).  Bumps and ditches:
    :math:`N_{bc}=\lambda(0,y^*)`, :math:`N_{bm}=\lambda(y^*,\infty)` (Eq. 2.5),
    :math:`\hat T_{bc}=\frac{t^*}{y^*}\bar Y(0,y^*)`,
    :math:`\hat T_{bm}=\frac{\pi-2}{2v}\bar Y(y^*,\infty)` (Eq. 2.12).
    """
    inv_patch = 1.0 / patch
    p_usc = tr.slope_probability(0.0, theta_up, slope_sigma, slope_mean)
    p_usm = tr.slope_probability(theta_up, np.inf, slope_sigma, slope_mean)
    p_dsc = tr.slope_probability(-theta_dn, 0.0, slope_sigma, slope_mean)
    p_dsm = tr.slope_probability(-np.inf, -theta_dn, slope_sigma, slope_mean)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_up = tr.slope_partial_moment(0.0, theta_up, slope_sigma, slope_mean) / p_usc
    N = {
        "usc": p_usc * inv_patch,
        "usm": p_usm * inv_patch,
        "dsc": p_dsc * inv_patch,
        "dsm": p_dsm * inv_patch,
        "bc": tr.encounter_rate(0.0, h, width, bump_L, bump_s),
        "bm": tr.encounter_rate(h, np.inf, width, bump_L, bump_s),
        "dc": tr.encounter_rate(0.0, L, width, ditch_L, ditch_s),
        "dm": tr.encounter_rate(L, np.inf, width, ditch_L, ditch_s),
    }
    zero = np.zeros(np.broadcast(v, patch, theta_up).shape)
    T = {
        "usc": np.where(p_usc > 0, delay_uphill_slope(mean_up, theta_up, patch, v, k_slope), 0.0),
        "usm": delay_avoid_slope(patch, v) + zero,
        "dsc": zero,  # Eq. (3.6)
        "dsm": delay_avoid_slope(patch, v) + zero,
        "bc": _safe(delay_traversable_obstacle(tr.mean_encountered_size(0.0, h, width, bump_s), h, t_star_bump), N["bc"]),
        "bm": _safe(delay_avoid_obstacle(tr.mean_encountered_size(h, np.inf, width, bump_s), v), N["bm"]),
        "dc": _safe(delay_traversable_obstacle(tr.mean_encountered_size(0.0, L, width, ditch_s), L, t_star_ditch), N["dc"]),
        "dm": _safe(delay_avoid_obstacle(tr.mean_encountered_size(L, np.inf, width, ditch_s), v), N["dm"]),
    }
    return ObstacleClasses(N, T)


def _safe(delay, count):
    # A class that is never met (y* = 0, L = 0, or y* so large that e^{-s y*}
    # underflows and the mean size is 0/0) contributes nothing, not NaN.
    return np.where(count > 0, np.nan_to_num(delay, nan=0.0), 0.0)


@dataclass(frozen=True)
class ESLVResult:
    """ESLV and its ingredients.

    Attributes
    ----------
    eslv : numeric
        Equivalent straight-line velocity [m/s]; 0 where K_m >= 1.
    finite : numeric (bool)
        False where K_m >= 1 (no finite ESLV: the detour cascade diverges).
    K_c, K_m : numeric
        Totals of Eqs. (3.16), (3.17) [-].
    K : dict
        Per-class contributions [-].
    classes : ObstacleClasses
    """

    eslv: object
    finite: object
    K_c: object
    K_m: object
    K: dict
    classes: ObstacleClasses


def eslv(v, classes: ObstacleClasses) -> ESLVResult:
    r"""ESLV, Eq. (3.15)/(D.13): :math:`v_{esl} = v\frac{1-K_m}{1+K_c}` [m/s].

    Parameters
    ----------
    v : numeric
        Nominal velocity [m/s].
    classes : ObstacleClasses
        From :func:`obstacle_classes`.
    """
    K = classes.K(v)
    K_c = sum(K[c] for c in CROSS_CLASSES)  # Eq. (3.16)
    K_m = sum(K[c] for c in AVOID_CLASSES)  # Eq. (3.17)
    finite = K_m < 1.0
    value = np.where(finite, v * (1.0 - K_m) / (1.0 + K_c), 0.0)  # Eq. (3.15)
    return ESLVResult(value, finite, K_c, K_m, K, classes)


def ceslv(eslv_value, team_size):
    """CESLV of a homogeneous team, Eq. (3.18): r x ESLV [m/s]."""
    return team_size * np.asanyarray(eslv_value)  # Eq. (3.18)


def expected_time(distance, v, K_c, K_m):
    """Mean time to cover a straight-line distance, Eq. (D.12): (D/v)(1+K_c)/(1-K_m) [s]; inf if K_m >= 1."""
    K_m = np.asanyarray(K_m, dtype=float)  # a float K_m = 1 must not raise ZeroDivisionError
    with np.errstate(divide="ignore"):
        return np.where(K_m < 1.0, distance / v * (1.0 + K_c) / (1.0 - K_m), np.inf)  # Eq. (D.12)
