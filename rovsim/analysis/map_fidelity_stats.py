"""Statistics of the leg-level map-fidelity model (:mod:`rovsim.study.map_fidelity`).

Pure numpy on numbers the model hands over, so the report layer can use them
without importing the study layer:

* :func:`p_complete_from_segments`: P(complete) = (1 − p)^n of a plan that
  needs ``n`` distinct ground segments, each blocked (or unresolved) with
  probability p, with the 95 % interval carried over from the Wilson interval
  of p̂ = blocked / sampled (monotone in p, so the interval maps end to end).
  With a few dozen sampled segments and a plan of a few hundred segments the
  interval is wide; that is the honest answer, not a defect.
* :func:`percentile_ci`: the percentile interval of bootstrap replicates of a
  statistic (the outer bootstrap over the sampled segments).

Units: probabilities [-], times [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rovsim.analysis.reliability import wilson_interval
from rovsim.errors import RovsimError

__all__ = ["MapFidelityStatsError", "CompleteProbability", "p_complete_from_segments", "percentile_ci"]


class MapFidelityStatsError(RovsimError):
    """Input the map-fidelity statistics cannot use (see the message)."""


@dataclass(frozen=True)
class CompleteProbability:
    """P(complete) of a plan from the per-segment blocking estimate.

    Attributes
    ----------
    n_not_ok, n_sampled : int
        Sampled segments that did not finish (blocked or unresolved), and all sampled segments [-].
    n_needed : int
        Distinct ground segments (draws) the plan needs [-].
    p_segment, p_segment_low, p_segment_high : float
        p̂ = n_not_ok / n_sampled and its 95 % Wilson interval [-].
    p_complete, p_complete_low, p_complete_high : float
        (1 − p̂)^n_needed and its 95 % interval ((1 − p_high)^n, (1 − p_low)^n) [-].
    """

    n_not_ok: int
    n_sampled: int
    n_needed: int
    p_segment: float
    p_segment_low: float
    p_segment_high: float
    p_complete: float
    p_complete_low: float
    p_complete_high: float

    def to_dict(self) -> dict:
        return {"n_not_ok": self.n_not_ok, "n_sampled": self.n_sampled, "n_needed": self.n_needed,
                "p_segment": self.p_segment, "p_segment_ci95": [self.p_segment_low, self.p_segment_high],
                "p_complete": self.p_complete, "p_complete_ci95": [self.p_complete_low, self.p_complete_high],
                "method": "Wilson interval of the per-segment rate, mapped through (1 - p)^n_needed"}


def p_complete_from_segments(n_not_ok: int, n_sampled: int, n_needed: int) -> CompleteProbability:
    """P(no needed segment blocked) = (1 − p̂)^n_needed, with the Wilson interval of p̂ mapped through it.

    Parameters
    ----------
    n_not_ok : int
        Sampled segments that were blocked or unresolved [-].
    n_sampled : int
        Sampled segments (>= 1) [-].
    n_needed : int
        Distinct ground segments the plan needs (>= 0) [-].
    """
    for name, v in (("n_not_ok", n_not_ok), ("n_sampled", n_sampled), ("n_needed", n_needed)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise MapFidelityStatsError(f"{name}={v!r} must be an integer >= 0")
    if n_sampled < 1 or n_not_ok > n_sampled:
        raise MapFidelityStatsError(f"need 0 <= n_not_ok <= n_sampled and n_sampled >= 1 (got {n_not_ok}, {n_sampled})")
    p = n_not_ok / n_sampled
    lo, hi = wilson_interval(int(n_not_ok), int(n_sampled))
    lo = 0.0 if n_not_ok == 0 else lo  # the Wilson end at k = 0 (k = n) is 0 (1) up to rounding
    hi = 1.0 if n_not_ok == n_sampled else hi
    n = int(n_needed)
    return CompleteProbability(int(n_not_ok), int(n_sampled), n, p, lo, hi, (1.0 - p) ** n, (1.0 - hi) ** n, (1.0 - lo) ** n)


def percentile_ci(values, level: float = 0.95) -> tuple:
    """(low, high) percentile interval of the finite bootstrap replicates ``values`` (NaN, NaN when none)."""
    x = np.asarray(values, float).ravel()
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan, math.nan
    a = 100.0 * (1.0 - level) / 2.0
    lo, hi = np.percentile(x, [a, 100.0 - a])
    return float(lo), float(hi)
