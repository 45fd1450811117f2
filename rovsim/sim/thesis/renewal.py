"""Thesis-mode terrain: the renewal sampler of the obstacles one footprint meets.

Randomness
----------
Every stochastic entry point takes ``rng`` (``int``, ``SeedSequence``,
``numpy.random.Generator`` or ``None``), normalised once with
``numpy.random.default_rng``.  Replicate ``i`` gets the child ``i`` of the
root ``SeedSequence`` (:func:`rovsim.runtime.seeds.replicate_seeds`), so it draws the same numbers
whether it runs alone, in a batch, serially or on any worker.

Thesis mode (a renewal process, §2.2, §3.2, App. D)
---------------------------------------------------
Along a stretch of ground of length ``x`` a robot with path width
``c = C + 2 b_w`` meets

* ``floor(x/Δ + U)`` slope patches (``U`` uniform, so E[count] = x/Δ exactly,
  Eq. 2.1 with Δ = B), each with a Gaussian angle (§2.2.2);
* bumps and ditches as a Poisson stream of rate
  λ = ∫(c + y) n(y) dy = L (c + 1/s) (Eq. 2.5), sizes distributed as
  (c + y) s² e^{-sy} / (s c + 1).  That size law is a mixture of Exp(s)
  (weight s c/(s c + 1)) and Gamma(2, s) (weight 1/(s c + 1)), so the stream is
  exactly the superposition of two independent Poisson streams: rate ``L c``
  with Exp(s) sizes and rate ``L/s`` with Gamma(2, s) sizes.  Sampling the two
  streams separately needs 1 + 1/(s c + 1) exponentials per obstacle instead of
  the 2-3 of the mixture draw.

Only the per-class counts and size sums are returned: every delay of
Eqs. (3.2)-(3.7) is linear in the obstacle size, so sums are all the engine
needs (the thesis makes the same remark in §3.2.2).

Units: lengths [m], angles [rad], densities [1/m^2], size parameters [1/m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rovsim.model.eslv import CLASSES

__all__ = ["RenewalTerrain", "CLASS_INDEX", "CHUNK"]

#: Position of each Table 3.3 class in the count/sum vectors.
CLASS_INDEX = {c: i for i, c in enumerate(CLASSES)}
_USC, _USM, _DSC, _DSM, _BC, _BM, _DC, _DM = (CLASS_INDEX[c] for c in CLASSES)


#: Random numbers are drawn in chunks of this many (cache-sized; fixed, so the
#: stream consumption, and hence every result, does not depend on the machine).
CHUNK = 1 << 16

# ----------------------------------------------------------------------------
# Thesis mode: the renewal process
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class RenewalTerrain:
    """The thesis's terrain as seen by one footprint (thesis mode).

    Attributes
    ----------
    patch : float
        Slope patch length Δ = B [m] (§2.2.2, Eq. 2.1).
    width : float
        Path width c = C + 2 b_w [m] (Fig. 2.9).
    slope_mean, slope_sigma : float
        Gaussian slope angle [rad].
    bump_L, ditch_L : float
        Areal densities [1/m^2].
    bump_s, ditch_s : float
        Exponential size parameters [1/m].
    """

    patch: float
    width: float
    slope_mean: float
    slope_sigma: float
    bump_L: float
    bump_s: float
    ditch_L: float
    ditch_s: float

    @classmethod
    def from_mission(cls, design, mission) -> "RenewalTerrain":
        """Δ = B and c = C + 2 b_w from the design, statistics from ``mission.terrain``."""
        t = mission.terrain
        return cls(float(design.B), float(design.C + 2.0 * design.b_w), float(t.slope_mean), float(t.slope_sigma),
                   float(t.bump_L), float(t.bump_s), float(t.ditch_L), float(t.ditch_s))

    def encounter_rates(self) -> dict:
        """Mean events per metre [1/m]: slope patches 1/Δ (Eq. 2.1) and bumps,
        ditches λ(0, ∞) = L (c + 1/s) (Eq. 2.5)."""
        return {
            "slope": 1.0 / self.patch,
            "bump": self.bump_L * (self.width + 1.0 / self.bump_s),
            "ditch": self.ditch_L * (self.width + 1.0 / self.ditch_s),
        }

    def sample(self, gen: np.random.Generator, length: float, theta_up: float, theta_dn: float,
               bump_limit: float, ditch_limit: float):
        """Sample one stretch of ground and sort what is met into the 8 classes.

        Parameters
        ----------
        gen : numpy.random.Generator
            The replicate's stream.
        length : float
            Length of ground driven [m].
        theta_up, theta_dn : float
            Steepest uphill slope and steepest downhill slope (magnitude) crossed [rad].
        bump_limit, ditch_limit : float
            Largest bump and ditch crossed, the y* of each type [m].

        Returns
        -------
        counts : ndarray of int64, shape (8,)
            Encounters per class, in :data:`rovsim.model.eslv.CLASSES` order.
        sums : ndarray of float, shape (8,)
            Size sums per class: Σθ [rad] for ``usc`` (0 <= θ <= θ_up),
            Σy [m] for the bump and ditch classes, 0 for the other slope classes.
        """
        counts = np.zeros(8, dtype=np.int64)
        sums = np.zeros(8)
        if length <= 0.0:
            return counts, sums
        n_patch = int(math.floor(length / self.patch + gen.random()))  # Eq. (2.1), E = length/Δ exactly
        self._slopes(gen, n_patch, theta_up, theta_dn, counts, sums)
        for L, s, limit, ic, im in ((self.bump_L, self.bump_s, bump_limit, _BC, _BM),
                                    (self.ditch_L, self.ditch_s, ditch_limit, _DC, _DM)):
            if L <= 0.0:
                continue
            n_exp = int(gen.poisson(L * self.width * length))  # c n(y) part of Eq. (2.5): Exp(s) sizes
            n_gam = int(gen.poisson(L / s * length))  # y n(y) part of Eq. (2.5): Gamma(2, s) sizes
            nc, sc, na, sa = _size_sums(gen, n_exp, n_gam, s * limit)
            counts[ic] += nc
            counts[im] += na
            sums[ic] += sc / s
            sums[im] += sa / s
        return counts, sums

    def _slopes(self, gen, n, theta_up, theta_dn, counts, sums):
        mu, sig = self.slope_mean, self.slope_sigma
        z_up = (theta_up - mu) / sig  # standardised class bounds
        z_0 = -mu / sig
        z_dn = (-theta_dn - mu) / sig
        n_usm = n_dsm = n_below0 = 0
        zsum = 0.0
        done = 0
        while done < n:
            k = min(CHUNK, n - done)
            z = gen.standard_normal(k)
            n_usm += np.count_nonzero(z > z_up)
            n_dsm += np.count_nonzero(z < z_dn)
            n_below0 += np.count_nonzero(z < z_0)
            np.clip(z, z_0, z_up, out=z)
            zsum += float(z.sum())
            done += k
        n_usc = n - n_below0 - n_usm
        # Σ z over z0 <= z <= z_up = Σ clip(z) - z0 * #(z < z0) - z_up * #(z > z_up)
        zsum_usc = zsum - z_0 * n_below0 - z_up * n_usm
        counts[_USC] += n_usc
        counts[_USM] += n_usm
        counts[_DSC] += n_below0 - n_dsm
        counts[_DSM] += n_dsm
        sums[_USC] += mu * n_usc + sig * zsum_usc


def _size_sums(gen, n_exp, n_gam, thr):
    """Count and sum standard-exponential sizes below/above ``thr`` = s y*.

    ``n_exp`` sizes are Exp(1), ``n_gam`` are Gamma(2, 1) (sum of two Exp(1)).
    Returns (n_cross, sum_cross, n_avoid, sum_avoid) in units of 1/s.
    """
    n_av = 0
    total = 0.0
    smin = 0.0  # Σ min(y, thr) = sum_cross + thr * n_avoid
    for n, two in ((n_exp, False), (n_gam, True)):
        done = 0
        while done < n:
            k = min(CHUNK, n - done)
            if two:
                e = gen.standard_exponential(2 * k)
                y = e[:k]
                y += e[k:]
            else:
                y = gen.standard_exponential(k)
            total += float(y.sum())
            n_av += np.count_nonzero(y > thr)
            np.minimum(y, thr, out=y)
            smin += float(y.sum())
            done += k
    n_tot = n_exp + n_gam
    if np.isinf(thr):
        return n_tot, total, 0, 0.0
    sum_cross = smin - thr * n_av
    return n_tot - n_av, sum_cross, n_av, total - sum_cross

