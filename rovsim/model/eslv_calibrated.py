r"""An ESLV that predicts map mode: Table 3.4 with per-class corrections fitted on map-mode runs.

The thesis's ESLV (Eq. 3.15, :mod:`rovsim.model.eslv`) charges every obstacle
the straight line meets.  A robot that plans its path on a map
(:mod:`rovsim.sim.map.agent`) slants across slopes, threads between crossable
rocks and passes keep-outs on tangents, so on sparse ground map mode is
13-30 % faster; near the percolation of the keep-out discs its detours grow
without bound and it is slower (docs/connectivity.md, section 4).

Map mode's time over a straight-line distance D is driven/v + crossing delays
(bc, dc, usc), exactly (``validation/eslv_vs_map.py`` reconstructs its ESLV
from these to 1e-3).  Written per straight-line metre:

.. math::

    v_{map} = \frac{v}{\tau\,\big(1 + \sum_{c \in \{usc, bc, dc\}} b_c K_c\big)}

with τ = driven/D the tortuosity and b_c the crossing delay per *driven* metre
relative to Table 3.4's per straight metre, K_c = N_c T̂_c v (Eqs. 3.16,
3.17).  The predictor models both from the design and terrain statistics:

.. math::

    \tau = 1 + \alpha_u K_{usm} + \alpha_d K_{dsm} + a\,\frac{\eta}{\eta_c - \eta},
    \qquad b_c = b_{c0} + b_{c1}\,\eta

* The avoided slope classes cost a fraction α of the thesis's detour: a
  forbidden slope cell forbids some headings only (pitch and roll limits), so
  the robot crosses it on a slant instead of driving round it.
* The keep-out discs (covering number η, :func:`rovsim.model.covering.design_covering`)
  lengthen the path as η/(η_c - η): linear at low covering (tangent passing,
  detours per disc met) and diverging at a fitted percolation point η_c
  (free space stops connecting; the equal-disc threshold is 1.128).
* b_usc is the climbing delay left after path choice (the robot picks its
  headings on slopes); it grows with η as keep-outs take that freedom away.
  b_bc, b_dc are the fraction of crossable rocks and ditches crossed
  (threading between them saves the rest).

Beyond η_c there is no finite prediction (``finite`` False, ESLV 0, as the
thesis's K_m >= 1).  The model is *fitted*: :data:`COEFFICIENTS` come from
``python validation/eslv_calibration.py OUTDIR`` (training subset, held-out
errors and the command line are in its output and in docs/connectivity.md);
:data:`FITTED_RANGE` bounds the designs and terrains it was fitted on, and
:func:`check_fitted_range` warns (:class:`CalibrationRangeWarning`) or raises
(:class:`CalibrationRangeError`) outside it.  It predicts full-knowledge map
mode (the map planner with the whole map), on legs of 300-400 m.

Units: v [m/s], K [-], η [-], lengths [m], angles [rad], densities [1/m^2].
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from rovsim.errors import RovsimError
from rovsim.model import covering as cv
from rovsim.model import eslv as es

__all__ = ["COEFFICIENTS", "FITTED_RANGE", "CROSS_CORRECTED", "CalibratedESLV", "calibrated_eslv", "tortuosity",
           "crossing_factors", "range_violations", "check_fitted_range", "CalibrationRangeWarning",
           "CalibrationRangeError", "REFIT_COMMAND", "continued_eslv", "objective_eslv", "calibrated_result",
           "CONTINUATION_FRACTION"]

#: The command that refits :data:`COEFFICIENTS` and :data:`FITTED_RANGE` (it prints both blocks).
REFIT_COMMAND = "python validation/eslv_calibration.py OUTDIR"

#: Crossed classes with a fitted correction b_c (dsc has no delay, Eq. 3.6).
CROSS_CORRECTED = ("usc", "bc", "dc")

# --- fitted by validation/eslv_calibration.py (BEGIN COEFFICIENTS) ---
COEFFICIENTS = {
    "alpha_usm": 0.17086,
    "alpha_dsm": 0.35735,
    "a_keepout": 0.08026,
    "eta_c": 1.11956,
    "b_usc0": 0.21238,
    "b_usc1": 0.65413,
    "b_bc0": 0.93799,
    "b_bc1": -0.07557,
    "b_dc0": 0.87361,
    "b_dc1": 0.07461,
}
FITTED_RANGE = {
    "covering": (0.018442812241018014, 0.978305587716553),
    "bump_L": (0.25, 8.0),
    "ditch_L": (0.25, 8.0),
    "bump_s": (12.04998795, 12.050012050000001),
    "ditch_s": (12.04998795, 12.050012050000001),
    "slope_sigma": (0.43598281116493637, 0.4359836831314307),
    "slope_mean": (-9.999999999999999e-19, 9.999999999999999e-19),
    "k_slope": (0.999999, 1.000001),
    "t_star_bump": (0.0999999, 0.10000010000000001),
    "t_star_ditch": (0.0999999, 0.10000010000000001),
    "B": (0.6718751183072916, 2.5723289357516563),
    "width": (0.7449554146888155, 2.9095233069147675),
    "theta_up": (0.5320418406709646, 1.133063724719753),
    "theta_dn": (0.6580621545182612, 0.7885288829786592),
    "h": (0.11915845141407465, 0.6319691939223965),
    "L": (0.3611536058649039, 1.6859701698455871),
}
# --- (END COEFFICIENTS) ---


class CalibrationRangeWarning(UserWarning):
    """The calibrated ESLV is asked about a design or terrain outside the range it was fitted on."""


class CalibrationRangeError(RovsimError):
    """Raised by :func:`check_fitted_range` with ``action="raise"`` outside the fitted range."""


@dataclass(frozen=True)
class CalibratedESLV:
    """The calibrated ESLV and its two factors.

    Attributes
    ----------
    eslv : numeric
        Predicted map-mode ESLV [m/s]; 0 where ``finite`` is False.
    finite : numeric (bool)
        False where η >= η_c (no connected free space in the model).
    tortuosity : numeric
        Predicted driven / straight-line distance τ [-] (inf where not finite).
    crossing : numeric
        1 + Σ b_c K_c, the crossing delays per driven metre [-].
    covering : numeric
        Total covering number η of the keep-out discs [-].
    """

    eslv: object
    finite: object
    tortuosity: object
    crossing: object
    covering: object


def tortuosity(K_usm, K_dsm, eta, coefficients=None):
    """τ = 1 + α_u K_usm + α_d K_dsm + a η/(η_c - η) [-]; inf for η >= η_c.

    Parameters
    ----------
    K_usm, K_dsm : numeric
        Table 3.4 contributions N T̂ v of the avoided uphill and downhill slopes [-].
    eta : numeric
        Total covering number of the keep-out discs [-].
    """
    c = COEFFICIENTS if coefficients is None else coefficients
    eta = np.asanyarray(eta, dtype=float)
    gap = c["eta_c"] - eta
    with np.errstate(divide="ignore", invalid="ignore"):
        perc = np.where(gap > 0, c["a_keepout"] * eta / np.where(gap > 0, gap, 1.0), np.inf)
    return 1.0 + c["alpha_usm"] * np.asanyarray(K_usm) + c["alpha_dsm"] * np.asanyarray(K_dsm) + perc


def crossing_factors(eta, coefficients=None) -> dict:
    """b_c = b_c0 + b_c1 η for c in usc, bc, dc [-] (crossing delay per driven metre / Table 3.4's per metre)."""
    c = COEFFICIENTS if coefficients is None else coefficients
    eta = np.asanyarray(eta, dtype=float)
    return {k: c[f"b_{k}0"] + c[f"b_{k}1"] * eta for k in CROSS_CORRECTED}


def calibrated_eslv(v, K: dict, eta, coefficients=None) -> CalibratedESLV:
    r"""Map-mode ESLV predicted from Table 3.4: :math:`v / [\tau (1 + \sum_c b_c K_c)]` [m/s].

    Parameters
    ----------
    v : numeric
        Nominal velocity [m/s].
    K : dict
        Per-class N T̂ v of Table 3.4 (:meth:`rovsim.model.eslv.ObstacleClasses.K`) [-].
    eta : numeric
        Total covering number of the keep-out discs (:func:`rovsim.model.covering.design_covering`) [-].
    coefficients : dict or None
        None: the fitted :data:`COEFFICIENTS`.
    """
    tau = tortuosity(K["usm"], K["dsm"], eta, coefficients)
    b = crossing_factors(eta, coefficients)
    cross = 1.0 + sum(b[k] * np.asanyarray(K[k]) for k in CROSS_CORRECTED)
    finite = np.isfinite(tau) & (cross > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        value = np.where(finite, np.asanyarray(v) / (np.where(finite, tau, 1.0) * np.where(finite, cross, 1.0)), 0.0)
    return CalibratedESLV(eslv=value, finite=finite, tortuosity=tau, crossing=cross, covering=eta)


#: Fraction of η_c up to which the optimizer's continued ESLV equals the calibrated one (beyond it, linear).
CONTINUATION_FRACTION = 0.98


def continued_eslv(v, K: dict, eta, coefficients=None):
    r"""The calibrated ESLV continued smoothly past η_c, for the optimizer's objective [m/s].

    Equal to :func:`calibrated_eslv` for η <= η_s = 0.98 η_c; beyond, the
    percolation term a η/(η_c - η) is replaced by its tangent at η_s (value and
    slope continuous), so the objective keeps falling with η and SLSQP's finite
    differences point back into the connected regime instead of meeting the flat
    0 of :func:`calibrated_eslv` (the role Eq. 3.15's own continuation for
    K_m >= 1 plays for the thesis's ESLV).
    """
    c = COEFFICIENTS if coefficients is None else coefficients
    eta = np.asanyarray(eta, dtype=float)
    ec_, a = c["eta_c"], c["a_keepout"]
    es_ = CONTINUATION_FRACTION * ec_
    lin = a * es_ / (ec_ - es_) + a * ec_ / (ec_ - es_) ** 2 * (eta - es_)  # tangent of a η/(η_c - η) at η_s
    safe = np.minimum(eta, es_)
    perc = np.where(eta <= es_, a * safe / (ec_ - safe), lin)
    tau = 1.0 + c["alpha_usm"] * np.asanyarray(K["usm"]) + c["alpha_dsm"] * np.asanyarray(K["dsm"]) + perc
    b = crossing_factors(eta, c)
    cross = 1.0 + sum(b[k] * np.asanyarray(K[k]) for k in CROSS_CORRECTED)
    return np.asanyarray(v) / (tau * cross)


def calibrated_result(v, classes: es.ObstacleClasses, eta) -> es.ESLVResult:
    """An :class:`rovsim.model.eslv.ESLVResult` whose ``eslv``/``finite`` are the calibrated ones.

    K_c, K_m and the per-class K stay those of Table 3.4 (the inputs of the correction).
    """
    ref = es.eslv(v, classes)
    cal = calibrated_eslv(v, ref.K, eta)
    return es.ESLVResult(cal.eslv, cal.finite, ref.K_c, ref.K_m, ref.K, classes)


def objective_eslv(v, classes: es.ObstacleClasses, eta):
    """:func:`continued_eslv` from Table 3.4's classes [m/s] (the optimizer's objective under ``map_calibrated``)."""
    return continued_eslv(v, classes.K(v), eta)


def _quantities(design, mission, eta):
    t = mission.terrain
    d = mission.delays
    w = np.asanyarray(design.C, dtype=float) + 2.0 * np.asanyarray(design.b_w, dtype=float)
    return {
        "covering": eta, "bump_L": t.bump_L, "ditch_L": t.ditch_L, "bump_s": t.bump_s, "ditch_s": t.ditch_s,
        "slope_sigma": t.slope_sigma, "slope_mean": t.slope_mean, "k_slope": d.k_slope,
        "t_star_bump": d.t_star_bump, "t_star_ditch": d.t_star_ditch,
        "B": design.B, "width": w, "theta_up": design.theta_up, "theta_dn": design.theta_dn,
        "h": design.h, "L": design.L,
    }


def range_violations(design, mission, eta=None, fitted_range=None) -> list:
    """Every quantity outside :data:`FITTED_RANGE`: a list of ``(name, value, lo, hi)`` (empty: in range).

    Parameters
    ----------
    design : RobotDesign
        One design (scalars).
    mission : Mission
        Its terrain statistics and delays are checked too.
    eta : float or None
        Covering number of the keep-out discs; None: computed (analytic limits h, L).
    """
    fr = FITTED_RANGE if fitted_range is None else fitted_range
    if eta is None:
        eta = float(cv.design_covering(design, mission.terrain).total)
    out = []
    for name, value in _quantities(design, mission, eta).items():
        if name not in fr:
            continue
        lo, hi = fr[name]
        x = float(value)
        if not (lo <= x <= hi):
            out.append((name, x, lo, hi))
    return out


def check_fitted_range(design, mission, eta=None, *, action: str = "warn", what: str = "design") -> list:
    """Warn (``action="warn"``), raise (``"raise"``) or stay silent (``"ignore"``) outside the fitted range.

    Returns the list of :func:`range_violations`.  The message names each
    quantity, its value and the fitted interval.
    """
    if action not in ("warn", "raise", "ignore"):
        raise ValueError(f"action={action!r}: must be 'warn', 'raise' or 'ignore'")
    bad = range_violations(design, mission, eta)
    if bad and action != "ignore":
        msg = (f"[model] eslv = \"map_calibrated\": {what} is outside the fitted range of the calibrated ESLV ("
               + "; ".join(f"{n} = {x:.4g} not in [{lo:.4g}, {hi:.4g}]" for n, x, lo, hi in bad)
               + "); the prediction is an extrapolation (docs/connectivity.md, section 4)")
        if action == "raise":
            raise CalibrationRangeError(msg)
        warnings.warn(msg, CalibrationRangeWarning, stacklevel=2)
    return bad
