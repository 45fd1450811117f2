"""What failures do to a team: P(complete), completion-time distributions, samples by a deadline.

:func:`team_reliability` summarises one team's replicates of the executor with
failures (:func:`rovsim.sim.mission.failures.failure_replicate`), read as typed
records (:class:`rovsim.analysis.record.ReplicateRecord`); :func:`p_complete`
and :func:`wilson_interval` give P(complete) for any team.

An incomplete mission has no completion time: completion times are summarised
over the completed replicates only (and said to be); the empirical CDF of the
completion time levels off at P(complete), not at 1.

Units: times [s].
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["TeamReliability", "team_reliability", "p_complete", "wilson_interval", "INCOMPLETE_CAUSES", "CompletionCauses",
           "completion_causes"]

#: The cause of an incomplete mission, by its replicate status: robot failures (``failed``: no robot survived;
#: ``incomplete``: survivors, but samples missing), a certified blocked leg, an unresolved leg, or (thesis mode)
#: a diverged detour cascade.
INCOMPLETE_CAUSES = {"failed": "robot_failures", "incomplete": "robot_failures", "blocked": "blocked",
                     "unresolved": "unresolved", "diverged": "diverged"}


def _prop(k: int, n: int) -> tuple:
    """Proportion k/n and its binomial standard error sqrt(p(1-p)/n)."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    return p, math.sqrt(p * (1.0 - p) / n)


def wilson_interval(k: int, n: int, z: float = 1.959963984540054) -> tuple:
    """Wilson score interval (low, high) of a binomial proportion k/n [-]; z = 1.96 is 95 %.

    Unlike p ± z·SE it stays inside [0, 1] and is not empty at k = 0 or k = n.
    """
    if n <= 0:
        return math.nan, math.nan
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2.0 * n)) / den
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / den
    # at k = 0 (k = n) the lower (upper) end is exactly 0 (1): mid - half cancels in closed form, not in floats
    lo = 0.0 if k == 0 else max(0.0, mid - half)
    hi = 1.0 if k == n else min(1.0, mid + half)
    return lo, hi


def _mean(x) -> tuple:
    x = np.asarray(x, float)
    if x.size == 0:
        return math.nan, math.nan
    return float(x.mean()), (float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else math.nan)


@dataclass(frozen=True)
class TeamReliability:
    """One team's outcomes under failures (re-planning as simulated, and the no-replanning baseline).

    Attributes
    ----------
    n : int
        Replicates.
    replanning : bool
        Whether the simulated policy re-plans (the baseline is always the robots' own routes).
    p_complete, p_complete_se : float
        P(every sample taken) and its standard error [-].
    nr_p_complete, nr_p_complete_se : float
        The same without re-planning.
    time_mean, time_se, time_p5, time_p50, time_p95 : float
        Completion time over the completed replicates [s] (NaN if none completed).
    samples_required : int
    samples_mean, samples_se : float
        Samples taken per mission (all replicates) [-].
    nr_samples_mean : float
        Without re-planning [-].
    deadline : float
        The mission's deadline [s] (0: none; the by-deadline fields are then NaN).
    p_by_deadline, p_by_deadline_se : float
        P(complete by the deadline) [-].
    samples_by_deadline_mean, samples_by_deadline_se : float
        Samples taken by the deadline [-].
    nr_p_by_deadline, nr_samples_by_deadline_mean : float
        The same without re-planning.
    failed_mean : float
        Robots lost per mission (failed, immobilised or stuck) [-].
    causes : dict
        Cause -> robots lost per mission, summed over replicates / n [-].
    partial_mean : float
        Robots slowed to half speed per mission [-].
    replans_mean : float
        Re-planning events per mission [-].
    incomplete_end_mean : float
        When the last robot stopped, over the incomplete replicates [s] (NaN if none).
    completion_times : ndarray
        Sorted completion times of the completed replicates [s] (for the CDF).
    """

    n: int
    replanning: bool
    p_complete: float
    p_complete_se: float
    nr_p_complete: float
    nr_p_complete_se: float
    time_mean: float
    time_se: float
    time_p5: float
    time_p50: float
    time_p95: float
    samples_required: int
    samples_mean: float
    samples_se: float
    nr_samples_mean: float
    deadline: float
    p_by_deadline: float
    p_by_deadline_se: float
    samples_by_deadline_mean: float
    samples_by_deadline_se: float
    nr_p_by_deadline: float
    nr_samples_by_deadline_mean: float
    failed_mean: float
    causes: dict
    partial_mean: float
    replans_mean: float
    incomplete_end_mean: float
    completion_times: np.ndarray = field(repr=False, default=None)

    def objective(self, key: str) -> tuple:
        """(value, standard error) of objective ``key`` (:data:`OBJECTIVES`)."""
        return {"time_completed": (self.time_mean, self.time_se), "p_complete": (self.p_complete, self.p_complete_se),
                "p_complete_by_deadline": (self.p_by_deadline, self.p_by_deadline_se),
                "samples_by_deadline": (self.samples_by_deadline_mean, self.samples_by_deadline_se)}[key]

    def p_complete_ci95(self) -> tuple:
        """95 % Wilson score interval of P(complete) [-] ((NaN, NaN) without replicates)."""
        return wilson_interval(round(self.p_complete * self.n) if self.n else 0, self.n)

    def to_dict(self) -> dict:
        """The ``simulation.reliability`` block of a team in ``run.json``.

        Besides the fields: ``p_complete_ci95`` and ``p_by_deadline_ci95`` ([low, high], Wilson; the
        latter None without a deadline) and
        ``completion_times_s`` (the sorted completion times of the completed
        replicates [s], from which the explorer draws the CDF).
        """
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "completion_times"}
        d["causes"] = dict(self.causes)
        d["p_complete_ci95"] = list(self.p_complete_ci95())
        d["p_by_deadline_ci95"] = (list(wilson_interval(round(self.p_by_deadline * self.n), self.n))
                                   if math.isfinite(self.p_by_deadline) else None)
        t = self.completion_times
        d["completion_times_s"] = [] if t is None else [float(x) for x in t]
        d["units"] = "times in s; probabilities and counts dimensionless; time_* over completed replicates only"
        return d


@dataclass(frozen=True)
class CompletionCauses:
    """P(complete) and, separately, each cause of an incomplete mission, with 95 % Wilson intervals.

    The cause of an incomplete mission is its status (:data:`INCOMPLETE_CAUSES`): a mission with a robot
    stopped by a blocked leg is ``blocked`` even if other robots also failed
    (:func:`rovsim.sim.mission.failures.failure_status`), one with an unresolved leg (and none blocked)
    ``unresolved``, otherwise ``robot_failures``.  So P(complete) + Σ P(cause) = 1.

    Attributes
    ----------
    n : int
        Replicates.
    complete : int
        Replicates that completed.
    counts : dict
        Cause -> incomplete replicates; always holds ``robot_failures``, ``blocked`` and ``unresolved``
        (``diverged`` only when some replicate diverged).
    """

    n: int
    complete: int
    counts: dict

    @property
    def p_complete(self) -> float:
        """P(complete) [-] (NaN without replicates)."""
        return self.complete / self.n if self.n else math.nan

    def p_complete_ci95(self) -> tuple:
        """Wilson 95 % interval of P(complete) [-]."""
        return wilson_interval(self.complete, self.n)

    def p(self, cause: str) -> float:
        """P(the mission is incomplete for ``cause``) [-]."""
        return self.counts[cause] / self.n if self.n else math.nan

    def ci95(self, cause: str) -> tuple:
        """Wilson 95 % interval of :meth:`p` [-]."""
        return wilson_interval(self.counts[cause], self.n)

    def to_dict(self) -> dict:
        return {"n": self.n, "p_complete": self.p_complete, "p_complete_ci95": list(self.p_complete_ci95()),
                "incomplete": {c: {"count": k, "p": self.p(c), "ci95": list(self.ci95(c))} for c, k in self.counts.items()},
                "units": "probabilities dimensionless; ci95: 95 % Wilson score intervals"}


def completion_causes(records) -> CompletionCauses:
    """P(complete) and each cause of an incomplete mission over replicate records (:class:`CompletionCauses`).

    ``records``: :class:`rovsim.analysis.record.ReplicateRecord` or flat rows.
    """
    from rovsim.analysis.record import ReplicateRecord

    recs = [r if isinstance(r, ReplicateRecord) else ReplicateRecord.from_row(r) for r in records]
    counts = {"robot_failures": 0, "blocked": 0, "unresolved": 0}
    done = 0
    for r in recs:
        if r.finished:
            done += 1
            continue
        c = INCOMPLETE_CAUSES[r.status]
        counts[c] = counts.get(c, 0) + 1
    return CompletionCauses(len(recs), done, counts)


def p_complete(records) -> tuple:
    """P(the mission completes) over typed replicate records: (p, standard error, Wilson 95 % low, high) [-]."""
    recs = list(records)
    k = sum(r.finished for r in recs)
    p, se = _prop(k, len(recs))
    return (p, se) + wilson_interval(k, len(recs))


def team_reliability(records, rel) -> TeamReliability:
    """Summarise one team's replicates of the executor with failures.

    ``records`` are :class:`rovsim.analysis.record.ReplicateRecord` (or flat
    rows of :func:`rovsim.sim.mission.failures.failure_replicate`, read with
    :meth:`~rovsim.analysis.record.ReplicateRecord.from_row`); a replicate
    completes when its status is ``ok``.  ``rel`` is the mission's Reliability.
    """
    from rovsim.analysis.record import ReplicateRecord
    from rovsim.sim.mission.failures import CAUSES

    recs = [r if isinstance(r, ReplicateRecord) else ReplicateRecord.from_row(r) for r in records]
    n = len(recs)
    col = lambda k: np.array([r.details[k] for r in recs], float)
    done = np.array([r.finished for r in recs], bool)
    t = np.sort(np.array([r.completion_time for r in recs if r.finished], float))
    p, pse = _prop(int(done.sum()), n)
    q, qse = _prop(int((col("nr_complete") > 0).sum()), n)
    sm, sse = _mean(col("samples_taken"))
    dl = float(rel.deadline)
    if dl > 0:
        pb, pbse = _prop(int((col("complete_by_deadline") > 0).sum()), n)
        sb, sbse = _mean(col("samples_by_deadline"))
        nb = float((col("nr_complete_by_deadline") > 0).mean())
        nsb = float(col("nr_samples_by_deadline").mean())
    else:
        pb = pbse = sb = sbse = nb = nsb = math.nan
    pct = np.percentile(t, [5.0, 50.0, 95.0]) if t.size else [math.nan] * 3
    tm, tse = _mean(t)
    end = col("end_time_s")[~done]
    failed = np.array([r.n_failed_robots for r in recs], float)
    return TeamReliability(
        n=n, replanning=bool(rel.replanning), p_complete=p, p_complete_se=pse, nr_p_complete=q, nr_p_complete_se=qse,
        time_mean=tm, time_se=tse, time_p5=float(pct[0]), time_p50=float(pct[1]), time_p95=float(pct[2]),
        samples_required=int(recs[0].details["samples_required"]) if recs else 0, samples_mean=sm, samples_se=sse,
        nr_samples_mean=float(col("nr_samples_taken").mean()) if n else math.nan, deadline=dl, p_by_deadline=pb,
        p_by_deadline_se=pbse, samples_by_deadline_mean=sb, samples_by_deadline_se=sbse, nr_p_by_deadline=nb,
        nr_samples_by_deadline_mean=nsb, failed_mean=float(failed.mean()) if n else math.nan,
        causes={c: float(col(f"n_{c}").mean()) for c in CAUSES if c != "none"},
        partial_mean=float(col("n_partial").mean()) if n else math.nan,
        replans_mean=float(col("replans").mean()) if n else math.nan,
        incomplete_end_mean=float(end.mean()) if end.size else math.nan, completion_times=t)
