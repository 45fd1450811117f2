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

__all__ = ["StatsError", "CompletionStats", "status_names", "verdict_words"]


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
    reason_words : dict
        {status: words its records back} for ``blocked`` and ``unresolved`` (from
        :meth:`from_records`): "blocked within W = 100 m (certificate: chain of 12
        discs)", "unresolved (no path on grids down to 1.25 cm within W = 100 m,
        no certificate)"; :meth:`reasons_text` uses them.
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
    reason_words: dict = field(default_factory=dict, compare=False)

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
        """``"3 blocked within W = 100 m (certificates: chains of 9-14 discs), 1 diverged"`` ('' when every replicate finished)."""
        return ", ".join(f"{v} {self.reason_words.get(k, k)}"
                         for k, v in sorted(self.reasons.items(), key=lambda kv: (-kv[1], kv[0])))

    @classmethod
    def from_records(cls, records) -> "CompletionStats":
        """Statistics of typed replicate records (:class:`rovsim.analysis.record.ReplicateRecord`): the
        finished ones give the times, the others are counted by status."""
        from dataclasses import replace

        recs = list(records)
        st = cls.from_times([r.time_or_nan for r in recs], [r.status for r in recs])
        return replace(st, reason_words=verdict_words(recs))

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


def _span(values, unit="") -> str:
    lo, hi = min(values), max(values)
    return f"{lo:g}{unit}" if lo == hi else f"{lo:g}-{hi:g}{unit}"


def verdict_words(records) -> dict:
    """{status: words} for the blocked and unresolved records, saying no more than their certificates back."""
    out = {}
    blocked = [r for r in records if r.status == "blocked"]
    if blocked:
        parts = []
        walls = [r.summary for r in blocked if r.summary is not None and r.summary.uses_walls]
        rings = [r.summary for r in blocked if r.summary is not None and r.summary.kind in ("encloses_A", "encloses_B")]
        covered = [r.summary for r in blocked if r.summary is not None and r.summary.kind in ("start_covered", "goal_covered")]
        none = [r for r in blocked if r.summary is None]
        if walls:
            pl = "s" if len(walls) > 1 else ""
            what = "discs and cells" if any(w.cells for w in walls) else "discs"
            parts.append(f"within W = {_span([w.corridor for w in walls], ' m')} (certificate{pl}: chain{pl} of "
                         f"{_span([w.members for w in walls])} {what})")
        if rings:
            parts.append(f"in any corridor (certificate{'s' if len(rings) > 1 else ''}: ring{'s' if len(rings) > 1 else ''} "
                         f"of {_span([s.members for s in rings])} discs and cells round a site)")
        if covered:
            parts.append("at a site inside an obstacle (certificate: the covering obstacle)")
        if none:
            parts.append("with no certificate recorded")
        out["blocked"] = "blocked " + "; ".join(parts) if len(parts) == 1 else "blocked (" + "; ".join(parts) + ")"
    unres = [r for r in records if r.status == "unresolved"]
    if unres:
        known = [r.unresolved for r in unres if r.unresolved is not None]
        if known:
            spent = sum(bool(u.work_limit) for u in known)
            tail = ("" if not spent else "; the work limit was spent first" if spent == len(known)
                    else f"; the work limit was spent first in {spent} of {len(known)}")
            out["unresolved"] = (f"unresolved (no path on grids down to {100 * min(u.resolution for u in known):.2f} cm within "
                                 f"W = {_span([u.corridor for u in known], ' m')}, no certificate{tail})")
        else:
            out["unresolved"] = "unresolved (no path found, no certificate)"
    return out


def status_names(codes) -> list:
    """Replicate status names from integer ``status_code`` values (:data:`rovsim.analysis.record.STATUS_CODES`)."""
    from rovsim.analysis.record import STATUS_CODES

    names = {v: k for k, v in STATUS_CODES.items()}
    return [names.get(int(c), f"status {int(c)}") for c in codes]
