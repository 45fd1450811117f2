"""Rock abundance, the way landing-site studies state a site's rocks (Golombek-Rapp).

The cumulative fractional area covered by rocks of diameter >= D is
F_k(D) = k exp(-q(k) D), q(k) = 1.79 + 0.152/k, with k the rock abundance
(Golombek & Rapp 1997; Golombek et al. 2003).  The mission loader converts it,
once, at the edge, to the size-frequency form N(h) = L e^{-s h} of Eq. (2.2)
that the terrain model uses (rovsim.model.terrain re-exports these functions).
Units: D [m], q and s [1/m], L [1/m^2], k [-].

References
----------
.. [1] Golombek, M. and Rapp, D. (1997), Size-frequency distributions of rocks
   on Mars and Earth analog sites, JGR 102(E2), 4117-4129.
.. [2] Golombek, M. P. et al. (2003), Rock size-frequency distributions on Mars
   and implications for Mars Exploration Rover landing safety and operations,
   JGR 108(E12), 8086.
"""

from __future__ import annotations

import numpy as np

__all__ = ["golombek_rapp_q", "rock_abundance_area_fraction", "size_frequency_from_rock_abundance"]


def golombek_rapp_q(k):
    """Exponent of the Golombek-Rapp fractional-area model, q(k) = 1.79 + 0.152/k [1/m].

    Parameters
    ----------
    k : numeric
        Rock abundance: the fractional area covered by rocks of all sizes [-].
    """
    return 1.79 + 0.152 / np.asanyarray(k, dtype=float)  # Golombek & Rapp (1997); Golombek et al. (2003)


def rock_abundance_area_fraction(D, k):
    """Cumulative fractional area of rocks of diameter >= D, F_k(D) = k e^{-q(k) D} [-].

    Parameters
    ----------
    D : numeric
        Rock diameter [m].
    k : numeric
        Rock abundance [-].
    """
    return k * np.exp(-golombek_rapp_q(k) * np.asanyarray(D, dtype=float))


def size_frequency_from_rock_abundance(k):
    r"""Size-frequency parameters (L, s) of Eq. (2.2) for a rock abundance k.

    The engine's rocks are discs of diameter y with n(y) = L s e^{-s y}
    (Eq. 2.3).  Their cumulative fractional area is

    .. math:: F(D) = \int_D^\infty \frac{\pi y^2}{4} n(y)\,dy
              = \frac{\pi L}{4} e^{-sD}\left(D^2 + \frac{2D}{s} + \frac{2}{s^2}\right).

    Taking the Golombek-Rapp exponent, s = q(k), and matching the total
    covered area, F(0) = πL/(2s²) = k, gives L = 2 k q(k)² / π.  The two
    models then agree in total area and in the exponential fall-off; at
    diameter D the engine's F exceeds k e^{-qD} by the factor
    1 + qD + (qD)²/2, i.e. it has more large rocks (conservative).

    Parameters
    ----------
    k : numeric
        Rock abundance, 0 < k < 1 [-].

    Returns
    -------
    L : numeric
        Areal density of rocks of any size [1/m^2].
    s : numeric
        Exponential size parameter [1/m].
    """
    q = golombek_rapp_q(k)
    return 2.0 * np.asanyarray(k, dtype=float) * q * q / np.pi, q  # F(0) = pi L / (2 s^2) = k
