"""Robot failures: component lifetimes, the partial failure, and immobilisation at crossings.

The thesis's robots never fail (§1.3); its future work (§5.2) asks what
failures do to the best team.  This module samples the failure model of a
mission's ``[reliability]`` section (:class:`rovsim.io.mission.Reliability`);
:mod:`rovsim.sim.mission.failures` drives the robots with it.  docs/failures.md
states the model and its defaults.

Component failures
    Two independent clocks per robot: operating time (driving and sampling;
    an idle robot does not age) and distance driven.  Each has the
    cumulative hazard H(x) = (λ x)^k: ``lifetime = "exponential"`` is k = 1
    (constant rate λ), ``"weibull"`` uses ``weibull_shape`` k (k > 1: wear-out,
    k < 1: infant mortality), with characteristic life 1/λ.  The robot fails
    at the first of the two.  Survival to x: exp(−(λ x)^k).
Partial failure
    A third clock (operating time, rate ``partial_failure_rate``,
    exponential): from then on the robot drives at half speed (every drive,
    crossing delays included, takes twice as long).
Immobilisation
    Each crossing of a bump or ditch of size y below its crossing limit y*
    immobilises the robot with probability p(y) = p_max (y / y*)^n.
    The sizes of the crossings are independent draws of the thesis's
    encounter law (Eq. 2.5: density ∝ (c + y) s e^{−s y}, cut at y*), so the
    number of immobilising crossings among N crossings is Binomial(N, p̄)
    with p̄ = E[p(Y) | Y < y*] (:func:`mean_crossing_probability`, a closed
    form in incomplete gamma functions), and, the crossings being a Poisson
    stream along the distance driven, the first immobilising one lies at a
    Beta(1, K) fraction of the distance (the smallest of K uniforms).
    With ``immobilisation = "physics"`` p(y) is instead the probability that
    the pymunk crossing of size y fails when soil and friction vary within
    the stated bounds (:mod:`rovsim.physics.immobilisation`), and p̄ its
    mean over the same law by quadrature.

Units: times [s], lengths [m], rates [1/s] and [1/m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import special

from rovsim.io.mission import Reliability
from rovsim.sim.traversability import Traversability

__all__ = [
    "Lifetimes",
    "CrossingHazard",
    "sample_lifetimes",
    "survival",
    "immobilisation_probability",
    "mean_crossing_probability",
    "crossing_hazard",
    "first_immobilisation",
]


@dataclass(frozen=True)
class Lifetimes:
    """One robot's failure clocks (``inf`` where the rate is 0).

    Attributes
    ----------
    operating : float
        Operating time to a component failure [s].
    distance : float
        Distance driven to a component failure [m].
    partial : float
        Operating time to the partial failure (half speed) [s].
    """

    operating: float
    distance: float
    partial: float


@dataclass(frozen=True)
class CrossingHazard:
    """Probability that one crossing immobilises the robot, averaged over the crossed sizes.

    Attributes
    ----------
    bump, ditch : float
        p̄ for a crossed bump and a crossed ditch [-].
    """

    bump: float
    ditch: float


def _life(e: float, rate: float, shape: float) -> float:
    """Invert H(x) = (rate x)^shape = e (a standard exponential draw)."""
    if rate <= 0.0:
        return math.inf
    return float(e ** (1.0 / shape) / rate)


def sample_lifetimes(rel: Reliability, gen: np.random.Generator) -> Lifetimes:
    """Draw one robot's clocks from ``gen``.

    Three standard exponentials are always drawn (operating, distance,
    partial), whichever rates are zero, so the stream's later draws do not
    depend on which mechanisms are on.

    Parameters
    ----------
    rel : Reliability
        ``failure_rate_time`` [1/s], ``failure_rate_distance`` [1/m],
        ``weibull_shape`` [-], ``partial_failure_rate`` [1/s].
    gen : numpy.random.Generator
    """
    e = gen.standard_exponential(3)
    k = rel.weibull_shape if rel.lifetime == "weibull" else 1.0
    return Lifetimes(_life(float(e[0]), rel.failure_rate_time, k), _life(float(e[1]), rel.failure_rate_distance, k),
                     _life(float(e[2]), rel.partial_failure_rate, 1.0))


def survival(x, rate: float, shape: float = 1.0):
    """P(no component failure by x) = exp(−(rate x)^shape); x and rate in matching units (s and 1/s, or m and 1/m)."""
    return np.exp(-np.power(rate * np.asarray(x, float), shape))


def immobilisation_probability(y, y_star: float, p_max: float, exponent: float):
    """p(y) = p_max (y / y*)^n for 0 <= y <= y*, per crossing [-] (0 outside: larger obstacles are avoided).

    Parameters
    ----------
    y : float or array
        Obstacle size [m].
    y_star : float
        Crossing limit y* [m].
    p_max : float
        Probability at the limit [-].
    exponent : float
        n [-].
    """
    y = np.asarray(y, float)
    inside = (y >= 0.0) & (y <= y_star)
    return np.where(inside, p_max * np.power(np.clip(y / y_star, 0.0, 1.0), exponent), 0.0)


def _lower_gamma(a: float, x: float) -> float:
    """γ(a, x) = ∫_0^x t^(a-1) e^(-t) dt."""
    return float(special.gammainc(a, x) * special.gamma(a))


def mean_crossing_probability(y_star: float, s: float, width: float, p_max: float, exponent: float) -> float:
    """p̄ = E[p(Y) | Y < y*] for crossed sizes of the thesis's encounter law [-].

    The encounter rate density of Eq. (2.5) is L (c + y) s e^{−s y}; with
    X* = s y* and p(y) = p_max (y/y*)^n,

        numerator   = p_max X*^{−n} [c γ(n+1, X*) + γ(n+2, X*) / s]
        denominator = c γ(1, X*) + γ(2, X*) / s

    Parameters
    ----------
    y_star : float
        Crossing limit y* [m].
    s : float
        Size parameter of the obstacle law [1/m].
    width : float
        Path width c = C + 2 b_w [m].
    p_max, exponent : float
        p(y) = p_max (y / y*)^n.
    """
    if p_max <= 0.0 or y_star <= 0.0:
        return 0.0
    X = s * y_star
    n = exponent
    den = width * _lower_gamma(1.0, X) + _lower_gamma(2.0, X) / s
    if den <= 0.0:
        return 0.0
    scale = math.exp(-n * math.log(X))
    num = p_max * scale * (width * _lower_gamma(n + 1.0, X) + _lower_gamma(n + 2.0, X) / s)
    return float(min(max(num / den, 0.0), p_max))


def crossing_hazard(design, mission, traversability: Traversability | None = None) -> CrossingHazard:
    """p̄ per crossed bump and per crossed ditch for ``design`` on ``mission``'s terrain.

    The limits y* are the traversal engine's (the rock-or-bump limit and the
    ditch limit of ``traversability``; None = the design's own h and L).
    With ``immobilisation = "physics"`` the two p̄ are those carried by
    ``traversability.crossing_failure``: the pymunk crossing model's failure
    probability under the stated soil and friction bounds, computed above
    this layer (:func:`rovsim.physics.immobilisation.with_crossing_failure`).
    """
    rel = mission.reliability
    trav = Traversability.analytic(design) if traversability is None else traversability
    width = float(design.C + 2.0 * design.b_w)
    t = mission.terrain
    if rel.immobilisation == "physics":
        if trav.crossing_failure is None:
            from rovsim.io.mission import MissionError

            raise MissionError(mission.path or mission.name, [(
                "reliability.immobilisation", "'physics' needs the pymunk crossing-failure tables of the design: pass "
                "the Traversability of rovsim.physics.immobilisation.with_crossing_failure(design, mission) "
                "(rovsim run does), or use 'power_law'")])
        return CrossingHazard(float(trav.crossing_failure[0]), float(trav.crossing_failure[1]))
    pb = mean_crossing_probability(float(trav.rock_or_bump_limit), t.bump_s, width, rel.immobilisation_p_max,
                                   rel.immobilisation_exponent)
    pd = mean_crossing_probability(float(trav.ditch_limit), t.ditch_s, width, rel.immobilisation_p_max,
                                   rel.immobilisation_exponent)
    return CrossingHazard(pb, pd)


def first_immobilisation(gen: np.random.Generator, n_bump: int, n_ditch: int, hazard: CrossingHazard) -> float:
    """Fraction of a traverse's driven distance at which the first immobilising crossing lies (``inf``: none).

    K ~ Binomial(n_bump, p̄_bump) + Binomial(n_ditch, p̄_ditch); with K > 0 the
    first of K crossings uniform on the distance is at 1 − U^{1/K} (Beta(1, K)).
    Always draws three numbers, so the stream stays aligned.
    """
    kb = int(gen.binomial(int(n_bump), hazard.bump))
    kd = int(gen.binomial(int(n_ditch), hazard.ditch))
    u = float(gen.random())
    k = kb + kd
    return math.inf if k == 0 else 1.0 - u ** (1.0 / k)
