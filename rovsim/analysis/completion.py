"""The simulated distribution of the mission completion time (prediction (c)).

:class:`CompletionStats` summarises the replicates of one team: the mean, the
95 % confidence interval of the mean (Student t), percentiles and extremes over
the replicates that finished, and the others counted by status.  Replicates
are read as typed records (:class:`rovsim.analysis.record.ReplicateRecord`),
whichever executor produced them.

Units: times [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rovsim.errors import RovsimError

__all__ = ["StatsError", "CompletionStats", "status_names"]


class StatsError(RovsimError):
    """Input the statistics cannot summarise (see the message)."""


@dataclass(frozen=True)
class CompletionStats:
    """The simulated distribution of the mission completion time (prediction (c)).

    Only replicates that finished enter the statistics; the others are
    counted, with the reason each did not finish.  When no replicate finished
    every statistic is NaN ("undefined"; ``null`` in ``run.json``), never 0
    or an infinite time.

    Attributes
    ----------
    n : int
        Replicates.
    n_failed : int
        Replicates that did not finish (a robot's detour cascade diverged, it
        was blocked, ...).
    mean, std, se : float
        Sample mean, standard deviation (ddof=1) and standard error of the
        finished replicates [s].
    ci95_low, ci95_high : float
        95 % confidence interval of the mean, mean ± t_{0.975, n-1} · se [s]
        (NaN for fewer than two finished replicates).
    p5, p95, minimum, maximum : float
        Percentiles (linear interpolation) and extremes of the finished replicates [s].
    reasons : dict
        Why replicates did not finish: {status: count} (``"diverged"``, ``"blocked"``, ...).
    """

    n: int
    n_failed: int
    mean: float
    std: float
    se: float
    ci95_low: float
    ci95_high: float
    p5: float
    p95: float
    minimum: float
    maximum: float
    reasons: dict = field(default_factory=dict)

    @property
    def n_finished(self) -> int:
        """Replicates that finished."""
        return self.n - self.n_failed

    @property
    def all_finished(self) -> bool:
        return self.n_failed == 0

    @property
    def defined(self) -> bool:
        """True when at least one replicate finished (the mean exists)."""
        return self.n_failed < self.n

    def reasons_text(self) -> str:
        """``"3 blocked, 1 diverged"`` ('' when every replicate finished)."""
        return ", ".join(f"{v} {k}" for k, v in sorted(self.reasons.items(), key=lambda kv: (-kv[1], kv[0])))

    @classmethod
    def from_records(cls, records) -> "CompletionStats":
        """Statistics of typed replicate records (:class:`rovsim.analysis.record.ReplicateRecord`): the
        finished ones give the times, the others are counted by status."""
        recs = list(records)
        return cls.from_times([r.time_or_nan for r in recs], [r.status for r in recs])

    @classmethod
    def from_times(cls, times, statuses=None) -> "CompletionStats":
        """Statistics of completion times ``times`` [s] (1-d, at least one).

        ``statuses`` (same length, optional) names why each replicate did not
        finish; a non-finite time with no status counts as ``"not finished"``.
        """
        from scipy import stats

        x = np.asarray(times, dtype=float).ravel()
        if x.size == 0:
            raise StatsError("no completion times to summarise (replicates must be >= 1)")
        n = int(x.size)
        st = None if statuses is None else [str(v) for v in statuses]
        if st is not None and len(st) != n:
            raise StatsError(f"{len(st)} statuses for {n} completion times")
        done = np.isfinite(x)
        if st is not None:
            done &= np.array([v == "ok" for v in st])
        reasons = {}
        for i in np.flatnonzero(~done):
            why = "not finished" if st is None or st[i] == "ok" else st[i]
            reasons[why] = reasons.get(why, 0) + 1
        f = x[done]
        k = int(f.size)
        nan = math.nan
        if k == 0:
            return cls(n, n, nan, nan, nan, nan, nan, nan, nan, nan, nan, reasons)
        mean = float(f.mean())
        std = float(f.std(ddof=1)) if k > 1 else nan
        se = std / math.sqrt(k) if k > 1 else nan
        half = float(stats.t.ppf(0.975, k - 1)) * se if k > 1 else nan
        p5, p95 = (float(v) for v in np.percentile(f, [5.0, 95.0]))
        return cls(n, n - k, mean, std, se, mean - half, mean + half, p5, p95, float(f.min()), float(f.max()), reasons)

    def to_dict(self) -> dict:
        """The ``completion_time_s`` block of ``run.json`` (mean, ci95_low, ci95_high, p5, p95, ...).

        Statistics are over the finished replicates (``n_finished``); ``null``
        when none finished.  ``unfinished_reasons`` counts the others by reason;
        ``n_unfinished`` repeats ``n_failed`` (a key of the ``rovsim.run/1`` schema).
        """
        return {"mean": self.mean, "ci95_low": self.ci95_low, "ci95_high": self.ci95_high, "p5": self.p5, "p95": self.p95,
                "std": self.std, "se": self.se, "min": self.minimum, "max": self.maximum, "n": self.n,
                "n_finished": self.n_finished, "n_failed": self.n_failed, "n_unfinished": self.n_failed,
                "unfinished_reasons": dict(self.reasons)}


def status_names(codes) -> list:
    """Replicate status names from integer ``status_code`` values (:data:`rovsim.analysis.record.STATUS_CODES`)."""
    from rovsim.analysis.record import STATUS_CODES

    names = {v: k for k, v in STATUS_CODES.items()}
    return [names.get(int(c), f"status {int(c)}") for c in codes]
