"""Missions with failures in map fidelity: the executor with failures, its legs drawn from a segment sample.

:func:`fidelity_failure_replicate` is :func:`rovsim.sim.mission.failures.failure_replicate`
(component clocks, partial failures, immobilisation, stuck robots,
re-planning of the orphaned stops) with every leg a robot drives, its own
route's and any tail appended after re-planning, taken from the replicate's
ground draws of a :class:`~rovsim.sim.fidelity.segments.SegmentSample`
(:class:`~rovsim.sim.fidelity.legs.FidelityLegs`) instead of a sampled map:

* a leg's time, driven distance and crossings are the weighted sums of its
  draws; the robot's clocks run on them as in map mode (operating time,
  driven distance), and one immobilisation draw per traverse (a robot's own
  route, or one appended tail) is made from the traverse's crossings, as in
  map mode;
* a leg with a draw that did not finish stops its robot at the leg's start
  (cause ``stuck``); the record's status is ``blocked`` / ``unresolved`` as
  in map mode, with the deciding segment's certificate summary or unresolved
  columns (the ``certificate`` reference is -1: the full certificate belongs
  to the segment, not to this replicate's stream).

Records have the columns of :func:`rovsim.sim.mission.failures.failure_record_columns`.

Random streams: the replicate's ``child`` as in the executor with failures
(robot j's failure draws ``child + (3, j)``), and the ground draws
``child + (4, ...)`` (:mod:`rovsim.sim.fidelity.legs`).

Units: lengths [m], times [s].
"""

from __future__ import annotations

from dataclasses import dataclass

from rovsim.runtime.seeds import as_seed_sequence
from rovsim.sim.fidelity.errors import MapFidelityError
from rovsim.sim.fidelity.legs import FidelityLegs, MixedFidelityLegs
from rovsim.sim.fidelity.segments import SegmentSample
from rovsim.sim.mission.executor import MissionParams
from rovsim.sim.mission.failures import FailureRun, failure_record, run_mission_failures

__all__ = ["FidelityFailureParams", "run_fidelity_failures", "fidelity_failure_replicate"]


@dataclass(frozen=True)
class FidelityFailureParams:
    """What one replicate of a mission with failures in map fidelity needs (picklable, read-only).

    Attributes
    ----------
    mission : MissionParams
        The plan, design, mission (its ``[reliability]`` section) and traversability; ``mode`` must be
        ``"map"`` (the legs are map-mode legs) and ``window`` None.
    segments : SegmentSample or dict
        The design's segments; with immobilisation on, a sample with crossing counts (``bc``, ``dc``).  A
        mixed team (``mission.designs`` and ``plan.robot_types`` set): {type name: SegmentSample}, robot j's
        legs from its own type's sample (:class:`~rovsim.sim.fidelity.legs.MixedFidelityLegs`).
    """

    mission: MissionParams
    segments: SegmentSample

    def __post_init__(self):
        problems = []
        if not isinstance(self.mission, MissionParams):
            problems.append(f"mission must be a rovsim.sim.mission.executor.MissionParams, not {type(self.mission).__name__}")
        elif self.mission.mode != "map" or self.mission.window is not None:
            problems.append(f"mission.mode {self.mission.mode!r} must be 'map' and mission.window "
                            f"{self.mission.window!r} None (legs of whole routes from map-mode segments)")
        if isinstance(self.segments, dict):
            if not self.segments or not all(isinstance(v, SegmentSample) for v in self.segments.values()):
                problems.append("segments: a mixed team's segments must be a non-empty dict {type name: SegmentSample}")
        elif not isinstance(self.segments, SegmentSample):
            problems.append(f"segments must be a rovsim.sim.fidelity.segments.SegmentSample, not "
                            f"{type(self.segments).__name__}")
        if problems:
            raise MapFidelityError("fidelity failure params: " + "; ".join(problems))


def run_fidelity_failures(params: FidelityFailureParams, child, *, replanning: bool | None = None) -> FailureRun:
    """One replicate of ``params`` as a :class:`rovsim.sim.mission.failures.FailureRun` (module docstring).

    ``child``: the replicate's stream (SeedSequence or int; never advanced).  ``replanning`` overrides
    ``reliability.replanning``.
    """
    if not isinstance(params, FidelityFailureParams):
        raise MapFidelityError(f"params must be a FidelityFailureParams, not {type(params).__name__}")
    child = as_seed_sequence(child, "child")
    if isinstance(params.segments, dict):
        legs = MixedFidelityLegs(params.mission.plan, params.segments, child)
    else:
        legs = FidelityLegs(params.mission.plan, params.segments, child)
    return run_mission_failures(params.mission, child, replanning=replanning, leg_source=legs)


def fidelity_failure_replicate(child, params: FidelityFailureParams) -> dict:
    """The work unit of :func:`rovsim.runtime.parallel.run_replicates`: one replicate's row
    (:func:`rovsim.sim.mission.failures.failure_record_columns`)."""
    return failure_record(run_fidelity_failures(params, child), params.mission.mission.reliability.deadline)
