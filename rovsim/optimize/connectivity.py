r"""The connectivity constraint of the design optimizer: covering(design) <= ``[model] max_covering``.

The covering number η of a design's keep-out discs
(:func:`rovsim.model.covering.design_covering`, rocks above h and ditches
above L, radius (y + C + 2 b_w)/2) measures how much ground the design cannot
enter; free space stops connecting near η ≈ 1 (docs/connectivity.md).  With
``[model] max_covering = η_max`` the SLSQP problem of
:mod:`rovsim.optimize.design` gets one more inequality, normalised as

.. math:: c(u) = \eta(x(u)) / \eta_{max} - 1 \le 0,

in the optimizer's scaled coordinates u (:class:`rovsim.optimize.design.VariableSpace`),
with its analytic gradient: η depends on B (= C), b_w, h and L only, and by the
chain rule through x(u) (B, d_w, b_w log-scaled; h = a d_w, L = b d_w with a, b log-scaled)

.. math::

    \frac{\partial c}{\partial u_B} = \frac{\eta_w}{\eta_{max}} \frac{dB}{du_B},\quad
    \frac{\partial c}{\partial u_{b_w}} = \frac{2\eta_w}{\eta_{max}} \frac{db_w}{du_{b_w}},\quad
    \frac{\partial c}{\partial u_{d_w}} = \frac{\eta_h a + \eta_L b}{\eta_{max}} \frac{dd_w}{du_{d_w}},\quad
    \frac{\partial c}{\partial u_a} = \frac{\eta_h d_w}{\eta_{max}} \frac{da}{du_a},\quad
    \frac{\partial c}{\partial u_b} = \frac{\eta_L d_w}{\eta_{max}} \frac{db}{du_b},

where dq/du = q ln(q_hi/q_lo) for a log-scaled coordinate and q_hi - q_lo for a linear one.

Units: lengths [m], η [-].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovsim.model import covering as cv

__all__ = ["CoveringConstraint", "covering_constraint", "NAME"]

#: Name of the constraint in blocking lists and messages.
NAME = "max_covering"


@dataclass(frozen=True)
class CoveringConstraint:
    """η(design) <= ``max_covering`` on ``terrain``, in the scaled coordinates of ``space``.

    Attributes
    ----------
    max_covering : float
        η_max [-], > 0.
    terrain : rovsim.io.sections.Terrain
        Scalar terrain statistics (L [1/m^2], s [1/m] of rocks and ditches).
    space : rovsim.optimize.design.VariableSpace
    """

    max_covering: float
    terrain: object
    space: object

    def covering(self, x):
        """Total covering η of design arrays x (..., 10) [-] (analytic limits h, L)."""
        x = np.asarray(x, float)
        w = x[..., 0] + 2.0 * x[..., 2]  # C + 2 b_w with C = B (Table 3.1)
        t = self.terrain
        return cv.covering_number(x[..., 8], w, t.bump_L, t.bump_s) + cv.covering_number(x[..., 9], w, t.ditch_L, t.ditch_s)

    def values(self, U):
        """Normalised constraint c = η/η_max - 1 (<= 0 satisfied) of scaled points U (k, 10)."""
        return self.covering(self.space.to_design_array(U)) / self.max_covering - 1.0

    def gradient(self, u):
        """∂c/∂u (10,) at one scaled point u (the chain rule of the module docstring)."""
        u = np.asarray(u, float).reshape(-1)
        sp = self.space
        lo, hi, lg = sp._arrays()
        with np.errstate(divide="ignore"):
            llo, lhi = np.log(np.where(lg, lo, 1.0)), np.log(np.where(lg, hi, 1.0))
        q = np.where(lg, np.exp(llo + u * (lhi - llo)), lo + u * (hi - lo))
        dq = np.where(lg, q * (lhi - llo), hi - lo)  # dq_i / du_i
        x = sp.to_design_array(u)
        B, d_w, b_w, h, L = x[0], x[1], x[2], x[8], x[9]
        t = self.terrain
        w = B + 2.0 * b_w
        eh, ew_b = cv.covering_gradient(h, w, t.bump_L, t.bump_s)
        eL, ew_d = cv.covering_gradient(L, w, t.ditch_L, t.ditch_s)
        ew = ew_b + ew_d
        g = np.zeros_like(u)
        g[0] = ew * dq[0]
        g[1] = (eh * q[8] + eL * q[9]) * dq[1]
        g[2] = 2.0 * ew * dq[2]
        g[8] = eh * d_w * dq[8]
        g[9] = eL * d_w * dq[9]
        return g / self.max_covering

    def satisfied(self, design) -> bool:
        """Whether ``design`` (a RobotDesign) meets η <= η_max exactly."""
        return bool(self.covering(design.to_array()) <= self.max_covering)


def covering_constraint(mission, space):
    """The constraint of ``mission``'s ``[model] max_covering``, or None when it is off (left out)."""
    m = getattr(mission.model, "max_covering", None)
    if m is None:
        return None
    return CoveringConstraint(float(m), mission.terrain, space)
