"""Map fidelity's pure parts: a sample of map-mode segments and the ground a plan's legs cover.

* :mod:`rovsim.sim.fidelity.errors` -- :class:`MapFidelityError`;
* :mod:`rovsim.sim.fidelity.segments` -- :class:`SegmentSample`, independent
  certified map-mode segments of one design (times, statuses, verdicts,
  driven distances, crossing counts);
* :mod:`rovsim.sim.fidelity.ground` -- the ground indexing of a plan
  (:func:`plan_ground`, and :func:`leg_ground` for one leg);
* :mod:`rovsim.sim.fidelity.legs` -- the legs of a mission with failures
  driven from a segment sample (:class:`FidelityLegs`, one replicate's ground
  draws);
* :mod:`rovsim.sim.fidelity.failures` -- the work unit of a mission with
  failures in map fidelity (:func:`fidelity_failure_replicate`).

The model is described in :mod:`rovsim.study.map_fidelity` (which samples
the segments and composes failure-free missions, and re-exports the names
here) and in docs/failures.md ("Failures in map fidelity").
"""
