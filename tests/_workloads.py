"""Test-only work units for the executors and the results store.

:func:`synthetic_traverse` is a small thesis-mode work unit (a bump field with
the App. D detour cascade); worker processes import it by name, so it lives in
a module of its own.  The scaling benchmark uses it too.
"""

from __future__ import annotations

import numpy as np


def synthetic_params(mission, design=None, distance: float = 2000.0, max_layers: int = 200) -> dict:
    """Parameters of :func:`synthetic_traverse` for a design on a mission's bump field.

    Parameters
    ----------
    mission : rovsim.Mission
        Gives the bump statistics L, s (Table 4.2) and t* (Eq. 3.2).
    design : rovsim.RobotDesign, optional
        Default: the thesis's Table 4.3 design.
    distance : float
        Straight-line distance of one traverse D [m]; the cost of a replicate
        grows linearly with it.
    max_layers : int
        Detour layers followed before giving up (App. D cascade) [-].
    """
    from rovsim.model.evaluation import evaluate
    from rovsim.model.robot import named_design

    design = named_design("thesis-table-4.3") if design is None else design
    v = evaluate(design, mission).nominal_velocity  # v = 2(2h + L), Table E.1
    return {
        "distance": float(distance),
        "velocity": float(v),
        "width": float(design.C + 2.0 * design.b_w),  # path width C + 2 b_w (Fig. 2.9)
        "bump_L": float(mission.terrain.bump_L),
        "bump_s": float(mission.terrain.bump_s),
        "y_star": float(design.h),
        "t_star": float(mission.delays.t_star_bump),
        "max_layers": int(max_layers),
    }


def synthetic_traverse(child, params) -> dict:
    r"""One thesis-mode traverse of a bump field (bumps only), with the App. D detour cascade.

    Bumps are met as a Poisson stream of rate
    :math:`\lambda = \int_0^\infty (c+y) L s e^{-sy} dy = \frac{L}{s}(sc+1)`
    per metre (Eq. 2.5 with c = C + 2b_w), with encountered sizes of density
    :math:`\propto (c+y) s e^{-sy}` (the weighting of Eq. 2.12): a mixture of
    Exp(s) (weight sc/(sc+1)) and Gamma(2, 1/s).  A bump with y <= y* is
    crossed with delay t* y / y* (Eq. 3.2); a larger one is driven round,
    adding (π-2)y/2 of path (Eq. 3.3) and (π-2)y/(2v) of time (Eq. 3.4).  The
    added path meets bumps of its own (App. D), layer after layer.

    Parameters
    ----------
    child : numpy.random.SeedSequence
        This replicate's stream.
    params : dict
        From :func:`synthetic_params`: distance [m], velocity [m/s], width [m],
        bump_L [1/m^2], bump_s [1/m], y_star [m], t_star [s], max_layers [-].

    Returns
    -------
    dict
        ``time`` [s], ``path_length`` [m] (driven, detours included),
        ``n_crossed``, ``n_avoided``, ``layers`` [-].

    Notes
    -----
    Its mean is the closed form of Eq. (D.12),
    :math:`E[T] = \frac{D}{v}\frac{1+K_c}{1-K_m}`, restricted to the bump classes.
    """
    rng = np.random.default_rng(child)
    D, v, c = params["distance"], params["velocity"], params["width"]
    L, s, y_star, t_star = params["bump_L"], params["bump_s"], params["y_star"], params["t_star"]
    rate = L / s * (s * c + 1.0)  # Eq. (2.5), y from 0 to infinity [1/m]
    p_exp = s * c / (s * c + 1.0)
    time_s = D / v  # T-bar, Eq. (3.11)
    path = D
    exposed = D
    n_crossed = n_avoided = 0
    layers = 0
    while exposed > 0.0:
        if layers >= params["max_layers"]:
            raise ValueError(f"detour cascade did not end after {layers} layers (K_m >= 1?)")
        layers += 1
        n = int(rng.poisson(rate * exposed))
        k = int(rng.binomial(n, p_exp))
        y = np.concatenate((rng.exponential(1.0 / s, k), rng.gamma(2.0, 1.0 / s, n - k)))
        cross = y <= y_star
        time_s += t_star / y_star * float(y[cross].sum())  # Eq. (3.2)
        extra = 0.5 * (np.pi - 2.0) * float(y[~cross].sum())  # Eq. (3.3)
        time_s += extra / v  # Eq. (3.4)
        n_c = int(np.count_nonzero(cross))
        n_crossed += n_c
        n_avoided += n - n_c
        path += extra
        exposed = extra
    return {"time": time_s, "path_length": path, "n_crossed": n_crossed, "n_avoided": n_avoided, "layers": layers}
