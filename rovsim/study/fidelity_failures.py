"""Missions with failures in map fidelity, per team: P(complete) counting robot failures and blocking.

:func:`run_team_fidelity_failures` runs ``replicates`` missions of a team's
plan with the failure model of the mission's ``[reliability]`` section
(component clocks, partial failures, immobilisation at crossings, re-planning
of the orphaned stops; docs/failures.md), every leg a robot drives taken from
the team's map-fidelity segment sample
(:func:`rovsim.sim.fidelity.failures.fidelity_failure_replicate`) instead of a
thesis-mode traverse or a whole map.  A leg on ground whose draw was blocked
or unresolved stops its robot (cause ``stuck``); its stops go back into the
pool like any failed robot's.

It returns :class:`TeamFidelityFailures`: the records, the failures summary
:func:`rovsim.analysis.reliability.team_reliability` (P(complete) with and
without re-planning, completion times of the completed missions, samples by
the deadline, robots lost by cause) and :class:`~rovsim.analysis.reliability.CompletionCauses`:
P(complete) and each cause of an incomplete mission separately (robot
failures, blocked, unresolved), with 95 % Wilson intervals.

Streams: team r's replicate i is ``SeedSequence(seed, spawn_key=(FIDELITY_FAILURE_STREAM, r, i))``
(:func:`rovsim.runtime.seeds.fidelity_failure_seed`), independent of the
main job's other streams; the same seed gives the same records serially or
on a pool.  With an output directory the records are stored in
``OUT/sim_fidelity_failures/team_XX`` (``resume`` reuses them).

Units: times [s], lengths [m].
"""

from __future__ import annotations

import math
import numbers
import time
from dataclasses import dataclass, field
from pathlib import Path

from rovsim.analysis.record import ReplicateRecord, check_resumable
from rovsim.analysis.reliability import CompletionCauses, TeamReliability, completion_causes, team_reliability
from rovsim.runtime.seeds import fidelity_failure_seed
from rovsim.sim.fidelity.errors import MapFidelityError
from rovsim.sim.fidelity.failures import FidelityFailureParams, fidelity_failure_replicate
from rovsim.sim.fidelity.segments import SegmentSample
from rovsim.sim.mission.executor import MissionParams

__all__ = ["TeamFidelityFailures", "run_team_fidelity_failures"]


@dataclass(frozen=True)
class TeamFidelityFailures:
    """One team's missions with failures in map fidelity (:func:`run_team_fidelity_failures`).

    Attributes
    ----------
    team : int
    segments : SegmentSample
        The segment sample the legs were drawn from.
    records : tuple of ReplicateRecord
        Every replicate, in replicate order (columns of
        :func:`rovsim.sim.mission.failures.failure_record_columns`; status ``ok``, ``blocked``,
        ``unresolved``, ``failed`` or ``incomplete``).
    reliability : TeamReliability
        :func:`rovsim.analysis.reliability.team_reliability` of the records: P(complete) (±SE), without
        re-planning, completion times of the completed missions [s], samples (by the deadline), robots lost
        per mission by cause (``causes["stuck"]``: robots stopped by a blocked or unresolved leg).
    causes : CompletionCauses
        P(complete) and P(incomplete) by cause (``robot_failures``, ``blocked``, ``unresolved``), Wilson 95 %.
    seconds : float
        Wall time [s].
    store : str or None
        Directory of the stored records.
    """

    team: int
    segments: SegmentSample = field(repr=False)
    records: tuple = field(repr=False)
    reliability: TeamReliability = field(repr=False)
    causes: CompletionCauses
    seconds: float
    store: str | None = None

    @property
    def n(self) -> int:
        return len(self.records)

    @property
    def p_complete(self) -> float:
        """P(complete) [-]: every sample taken, whatever the failures and blocked ground."""
        return float(self.causes.p_complete)

    @property
    def p_complete_ci95(self) -> tuple:
        """Wilson 95 % interval of P(complete) [-]."""
        return self.causes.p_complete_ci95()

    @property
    def mean(self) -> float:
        """Mean completion time of the completed missions [s] (NaN if none)."""
        return float(self.reliability.time_mean)

    @property
    def defined(self) -> bool:
        """True when some mission completed (so a completion time exists)."""
        return bool(math.isfinite(self.mean))

    def to_dict(self) -> dict:
        return {"method": "missions with failures (rovsim.sim.mission.failures) whose legs are drawn from the "
                          "team's map-fidelity segment sample (rovsim.sim.fidelity)",
                "team": self.team, "replicates": self.n, "segments": self.segments.n,
                "segment_counts": self.segments.counts, "p_complete": self.p_complete,
                "p_complete_ci95": list(self.p_complete_ci95), "completion": self.causes.to_dict(),
                "reliability": self.reliability.to_dict(), "wall_s": self.seconds, "store": self.store}


def run_team_fidelity_failures(mission, team_result, segments, *, replicates: int, seed, out=None,
                               executor=None) -> TeamFidelityFailures:
    """``replicates`` missions with failures of one team in map fidelity (module docstring).

    Parameters
    ----------
    mission : Mission
        With the ``[reliability]`` section to simulate and ``terrain.slope_mean = 0`` (map mode).
    team_result : rovsim.study.results.TeamResult
        The team's design (``design.design``), plan and crossing limits (``traversability``).
    segments : SegmentSample or rovsim.study.fidelity_runs.TeamFidelity
        The team's segment sample (a TeamFidelity: its ``segments``); with immobilisation on it must hold
        the crossing counts (samples driven since they are recorded).
    replicates : int
        Missions (>= 1).
    seed : int
        The run's root seed (team r's stream: :func:`rovsim.runtime.seeds.fidelity_failure_seed`).
    out : path or None
        Run directory: records are stored in ``out/sim_fidelity_failures/team_XX``.
    executor : ExecutorOptions or None
        How replicates run (None: the process pool); its ``resume`` reuses stored records.
    """
    from rovsim.runtime.parallel import ExecutorOptions, run_replicates

    sample = getattr(segments, "segments", segments)
    if not isinstance(sample, SegmentSample):
        raise MapFidelityError(f"segments must be a SegmentSample or a TeamFidelity, not {type(segments).__name__}")
    if isinstance(replicates, bool) or not isinstance(replicates, numbers.Integral) or replicates < 1:
        raise MapFidelityError(f"replicates={replicates!r} must be an integer >= 1")
    r = int(team_result.team)
    t0 = time.perf_counter()
    params = FidelityFailureParams(MissionParams(team_result.plan, team_result.design.design, mission, mode="map",
                                                 traversability=team_result.traversability), sample)
    ex = executor if executor is not None else ExecutorOptions()
    kw = ex.run_kwargs()
    store = None if out is None else Path(out) / "sim_fidelity_failures" / f"team_{r:02d}"
    if store is None:
        kw["resume"] = False
    elif kw.get("resume"):
        check_resumable(store, replicates)
    rows = run_replicates(fidelity_failure_replicate, params, fidelity_failure_seed(seed, r), int(replicates),
                          store=None if store is None else str(store), **kw)
    records = tuple(ReplicateRecord.from_row(x) for x in rows)
    rel = team_reliability(records, mission.reliability)
    return TeamFidelityFailures(r, sample, records, rel, completion_causes(records), time.perf_counter() - t0,
                                None if store is None else str(store))
