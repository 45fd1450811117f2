r"""Covering number of a design's keep-out discs: how much of the ground it cannot enter.

Map mode (:mod:`rovsim.sim.map.path_planner`, :mod:`rovsim.sim.map.certificate`)
treats a rock or ditch of diameter y larger than the design's limit y* as a
keep-out disc for the robot's centre of radius R = (y + w)/2, with
w = C + 2 b_w the path width (Fig. 2.9, the ``width`` of
:class:`rovsim.sim.leg_params.LegParams`).  Obstacle centres are a Poisson
field of density L [1/m^2] with exponential sizes, density s e^{-sy}
(Eqs. 2.2, 2.3, 2.6).  The expected area of keep-out discs per unit area of
ground -- the *covering number* of the Boolean model -- of one class is

.. math::

    \eta = L \int_{y^*}^{\infty} \pi \Big(\frac{y + w}{2}\Big)^2 s e^{-s y}\, dy
         = \frac{\pi L}{4} e^{-s y^*} \Big[(y^* + w)^2 + \frac{2 (y^* + w)}{s} + \frac{2}{s^2}\Big]

(substitute y = y* + u and use ∫ u^k s e^{-su} du = k!/s^k).  Its derivatives are

.. math::

    \frac{\partial \eta}{\partial y^*} = -\frac{\pi L s}{4} e^{-s y^*} (y^* + w)^2, \qquad
    \frac{\partial \eta}{\partial w} = \frac{\pi L}{2} e^{-s y^*} \Big[(y^* + w) + \frac{1}{s}\Big].

Rocks (bumps) and ditches are independent Poisson layers, so their covering
numbers add, and the fraction of ground inside some keep-out disc is
1 - e^{-η} (Boolean model).  For equal discs free space stops percolating at
η_c ≈ 1.128 (area fraction 0.6763; Quintanilla & Ziff 2007); see
docs/connectivity.md for the connectivity curve of the Viking sizes.

All functions are numpy-vectorised.  Units: lengths [m], L [1/m^2], s [1/m],
η [-].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["covering_number", "covering_gradient", "Covering", "design_covering", "design_covering_gradient",
           "EQUAL_DISC_THRESHOLD"]

#: Critical covering number of the Boolean model of equal discs (Quintanilla & Ziff 2007, η_c = 1.12808737).
EQUAL_DISC_THRESHOLD = 1.12808737


def _bracket(limit, width, s):
    a = np.maximum(np.asanyarray(limit, dtype=float), 0.0) + np.asanyarray(width, dtype=float)
    return a, a * a + 2.0 * a / s + 2.0 / (s * s)


def covering_number(limit, width, L, s):
    r"""Expected covering of the keep-out discs of one obstacle class [-].

    .. math:: \eta = \frac{\pi L}{4} e^{-s y^*}\Big[(y^*+w)^2 + \frac{2(y^*+w)}{s} + \frac{2}{s^2}\Big]

    the integral over the exponential size law (Eqs. 2.2, 2.6), above the
    design's limit, of the disc area π((y + w)/2)^2 times the density.

    Parameters
    ----------
    limit : numeric
        Largest size crossed y* [m] (h for bumps, L for ditches); obstacles
        with y > y* are keep-outs.  Negative values are read as 0 (sizes are >= 0).
    width : numeric
        Path width w = C + 2 b_w [m]; the keep-out radius is (y + w)/2.
    L : numeric
        Areal density of the class [1/m^2] (0 gives 0).
    s : numeric
        Exponential size parameter [1/m], > 0.
    """
    y = np.maximum(np.asanyarray(limit, dtype=float), 0.0)
    _, br = _bracket(limit, width, s)
    return 0.25 * np.pi * L * np.exp(-s * y) * br


def covering_gradient(limit, width, L, s):
    r"""(∂η/∂y*, ∂η/∂w) of :func:`covering_number` [1/m each].

    ∂η/∂y* = -(πLs/4) e^{-sy*}(y*+w)^2 (the integrand at the lower limit,
    Leibniz) and ∂η/∂w = (πL/2) e^{-sy*}[(y*+w) + 1/s].  For y* < 0 the
    limit is clamped at 0 and ∂η/∂y* is 0.
    """
    lim = np.asanyarray(limit, dtype=float)
    y = np.maximum(lim, 0.0)
    a = y + np.asanyarray(width, dtype=float)
    e = np.exp(-s * y)
    d_lim = np.where(lim > 0.0, -0.25 * np.pi * L * s * e * a * a, 0.0)
    d_w = 0.5 * np.pi * L * e * (a + 1.0 / s)
    return d_lim, d_w


@dataclass(frozen=True)
class Covering:
    """Covering numbers of a design's keep-out discs on a terrain.

    Attributes
    ----------
    bump, ditch : float or numpy.ndarray
        Covering number of the rocks (bumps) and of the ditches [-].
    total : float or numpy.ndarray
        bump + ditch [-].
    """

    bump: object
    ditch: object
    total: object

    @property
    def area_fraction(self):
        """Expected fraction of the ground inside some keep-out disc, 1 - e^{-η} [-] (Boolean model)."""
        return -np.expm1(-np.asanyarray(self.total, dtype=float))

    def to_dict(self) -> dict:
        """Plain floats: ``bump``, ``ditch``, ``total``, ``area_fraction`` and the equal-disc threshold."""
        return {"bump": float(self.bump), "ditch": float(self.ditch), "total": float(self.total),
                "area_fraction": float(self.area_fraction), "equal_disc_threshold": EQUAL_DISC_THRESHOLD}


def design_covering(design, terrain, bump_limit=None, ditch_limit=None) -> Covering:
    """Covering numbers of ``design``'s keep-out discs on ``terrain`` (map mode's discs).

    Parameters
    ----------
    design : RobotDesign
        Fields may be arrays (one covering per design).  Path width C + 2 b_w [m].
    terrain : rovsim.io.sections.Terrain
        bump_L, ditch_L [1/m^2], bump_s, ditch_s [1/m].
    bump_limit, ditch_limit : numeric or None
        Largest rock and ditch crossed [m]; None: the design's own h and L
        (the analytic :class:`rovsim.sim.traversability.Traversability`).
        Pass ``trav.rock_or_bump_limit`` and ``trav.ditch_limit`` to match a
        map-mode run with physics limits.
    """
    w = np.asanyarray(design.C, dtype=float) + 2.0 * np.asanyarray(design.b_w, dtype=float)
    yb = design.h if bump_limit is None else bump_limit
    yd = design.L if ditch_limit is None else ditch_limit
    b = covering_number(yb, w, terrain.bump_L, terrain.bump_s)
    d = covering_number(yd, w, terrain.ditch_L, terrain.ditch_s)
    return Covering(bump=b, ditch=d, total=b + d)


def design_covering_gradient(design, terrain) -> dict:
    """Derivatives of the total covering (analytic limits h, L) by the design variables it depends on [1/m].

    Returns ``{"B": ..., "b_w": ..., "h": ..., "L": ...}``; with C = B
    (Table 3.1) and w = C + 2 b_w, ∂η/∂B = ∂η/∂w and ∂η/∂b_w = 2 ∂η/∂w.
    Every other variable has derivative 0.
    """
    w = np.asanyarray(design.C, dtype=float) + 2.0 * np.asanyarray(design.b_w, dtype=float)
    db_lim, db_w = covering_gradient(design.h, w, terrain.bump_L, terrain.bump_s)
    dd_lim, dd_w = covering_gradient(design.L, w, terrain.ditch_L, terrain.ditch_s)
    dw = db_w + dd_w
    return {"B": dw, "b_w": 2.0 * dw, "h": db_lim, "L": dd_lim}
