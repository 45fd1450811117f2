"""Which ground draws the legs of a plan cover (:func:`plan_ground`, :func:`leg_ground`).

Sites lie on radial paths from the start: site ``(p, k)`` is the k-th site of
path p.  **Ground segment (p, k)** is the stretch of path p between site k−1
and site k; **segment (p, 0)** runs from the start to site 0.  A leg between
two points on the same path (the start lies on every path) covers the
segments between them, in either direction: site a → site b covers
(p, min(a,b)+1) … (p, max(a,b)), and start → site b covers (p, 0) … (p, b);
its straight length must equal the covered segments' lengths (else it is a
cross-country leg).  Each ground segment takes ONE draw from the segment
sample, shared by every robot (and every pass, either direction) that drives
it.  A segment of length ℓ_s takes its draw's time × ℓ_s / ℓ₀.

A leg that is not along one path gets m = max(1, round(ℓ / ℓ₀)) draws of
its own, keyed by the unordered pair of its end points, each with weight
ℓ / (m ℓ₀).  (The model and its reasons: :mod:`rovsim.study.map_fidelity`.)

Keys: ``("path", p, k)`` for ground segment (p, k); ``("cross", a, b, j)``
for draw j of the cross-country leg between end points a <= b, given as
site keys ``(path, index)`` with ``(-1, -1)`` for the start.

Units: lengths [m], times [s].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovsim.sim.fidelity.errors import MapFidelityError

__all__ = ["START_KEY", "PlanGround", "site_radii", "leg_ground", "plan_ground"]

#: The end-point key of the start in cross-country keys.
START_KEY = (-1, -1)
_REL_TOL = 1e-6  # a leg is along a path when its length matches the covered segments to this relative tolerance


def site_radii(plan) -> dict:
    """Distance of every site of ``plan`` from its start [m], by site key ``(path, index)``."""
    start = np.asarray(plan.start, float)
    return {s.key: float(np.hypot(s.x - start[0], s.y - start[1])) for s in plan.sites}


def leg_ground(a, b, length: float, radius: dict, segment_length: float) -> tuple:
    """The ground draws of one leg: ``(covered, cross)``.

    Parameters
    ----------
    a, b : tuple or None
        Site keys ``(path, index)`` of the leg's end points (None: the start).
    length : float
        The leg's straight length [m] (> 0).
    radius : dict
        :func:`site_radii` of the plan [m].
    segment_length : float
        ℓ₀ [m].

    Returns
    -------
    covered : list of (key, weight)
        The draws the leg drives on (module docstring) and their weights [-]: ℓ_s / ℓ₀ along a path (in
        order of k, outward from the start, whichever way the leg is driven), ℓ / (m ℓ₀) cross-country
        (j = 0 … m−1).  The leg's time is Σ weight × (time of the draw).
    cross : bool
        True for a cross-country leg.
    """
    L0 = float(segment_length)
    pa = None if a is None else a[0]
    pb = None if b is None else b[0]
    if pa is None or pb is None or pa == pb:
        p = pa if pa is not None else pb
        if p is not None:
            ia = -1 if a is None else a[1]
            ib = -1 if b is None else b[1]
            lo, hi = min(ia, ib), max(ia, ib)
            ks = [k for k in range(lo + 1, hi + 1)]
            if all((p, k) in radius for k in ks):
                seg = [radius[(p, k)] - (radius[(p, k - 1)] if k > 0 else 0.0) for k in ks]
                if abs(sum(seg) - length) <= _REL_TOL * max(1.0, length):
                    return [(("path", p, k), s / L0) for k, s in zip(ks, seg)], False
    m = max(1, int(round(length / L0)))  # cross-country: m draws of its own, time per metre scaled to its length
    ka = START_KEY if a is None else tuple(a)
    kb = START_KEY if b is None else tuple(b)
    ka, kb = min(ka, kb), max(ka, kb)
    return [(("cross", ka, kb, j), length / (m * L0)) for j in range(m)], True


@dataclass(frozen=True)
class PlanGround:
    """Which ground draws each robot of a plan needs, and with what weight.

    Attributes
    ----------
    keys : tuple
        The distinct draws, in order of first use: ``("path", p, k)`` for ground segment (p, k) (module
        docstring), ``("cross", a, b, j)`` for draw j of the cross-country leg between end points a and b
        (site keys ``(path, index)``, ``(-1, -1)`` for the start; a <= b).
    weights : ndarray (robots, draws)
        Robot j's time = Σ_g weights[j, g] × (time of draw g) + sampling[j] [-].
    needs : ndarray of bool (robots, draws)
        Robot j drives on draw g (it does not finish if draw g did not).
    sampling : ndarray (robots,)
        Sampling time of each robot [s].
    segment_length : float
        ℓ₀, the sampled segment length the weights refer to [m].
    n_cross_legs : int
        Cross-country legs of the plan (all robots) [-].
    """

    keys: tuple
    weights: np.ndarray
    needs: np.ndarray
    sampling: np.ndarray
    segment_length: float
    n_cross_legs: int

    @property
    def n_draws(self) -> int:
        """Distinct draws the plan needs (the n of P(complete) = (1 − p)^n)."""
        return len(self.keys)

    @property
    def n_path_segments(self) -> int:
        return sum(k[0] == "path" for k in self.keys)


def plan_ground(plan, segment_length: float, sampling_time=None) -> PlanGround:
    """The ground draws of ``plan`` (module docstring; each leg by :func:`leg_ground`).

    Parameters
    ----------
    plan : TeamPlan
        Sites on radial paths from ``plan.start`` (the ``radial_paths`` layout).
    segment_length : float
        ℓ₀, the length of the sampled segments [m].
    sampling_time : float or None
        Time of one sample [s] replacing every site's own; None: the plan's own sampling times.
    """
    L0 = float(segment_length)
    radius = site_radii(plan)
    keys: dict = {}
    rows = []
    n_cross = 0
    for rp in plan.robots:
        w: dict = {}
        ends = [None] + [s.site.key for s in rp.stops] + ([None] if rp.return_to_start and rp.stops else [])
        legs = rp.legs()
        if len(legs) != len(ends) - 1:
            raise MapFidelityError(f"robot {rp.robot}: {len(legs)} legs for {len(ends)} way points")
        for leg, a, b in zip(legs, ends[:-1], ends[1:]):
            if leg.length <= 0.0:
                continue  # a second visit to the same site: no driving
            covered, cross = leg_ground(a, b, leg.length, radius, L0)
            n_cross += int(cross)
            for key, wt in covered:
                g = keys.setdefault(key, len(keys))
                w[g] = w.get(g, 0.0) + wt
        S = rp.sampling_time if sampling_time is None else float(sum(s.samples for s in rp.stops) * float(sampling_time))
        rows.append((w, S))
    G, R = len(keys), len(plan.robots)
    W = np.zeros((R, G))
    for j, (w, _) in enumerate(rows):
        for g, wt in w.items():
            W[j, g] = wt
    return PlanGround(tuple(keys), W, W > 0.0, np.array([S for _, S in rows], float), L0, n_cross)
