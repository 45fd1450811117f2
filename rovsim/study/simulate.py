"""Steps 2-3 of the main job: plan a team, choose its crossing limits and simulate its plan.

:func:`simulate_plan` runs the replicates of one plan through the mission
executor (without failures, :func:`rovsim.sim.mission.executor.mission_replicate`;
with them, :func:`rovsim.sim.mission.failures.failure_replicate`) on the parallel
layer, and returns every replicate as a typed record
(:class:`rovsim.analysis.record.ReplicateRecord`), whichever executor ran.

Units: lengths [m], times [s], speeds [m/s].
"""

from __future__ import annotations

import numpy as np

from rovsim.analysis.record import ReplicateRecord, check_resumable
from rovsim.io.mission import Mission
from rovsim.planning.plan import TeamPlan, make_plan
from rovsim.runtime.seeds import planner_seed
from rovsim.study.options import RUN_PLANNERS, TRAVERSABILITY_SOURCES, RunError

__all__ = ["plan_team", "simulate_plan", "team_traversability"]


def plan_team(mission: Mission, team: int, eslv: float, planner: str = "makespan", seed: int = 0) -> tuple:
    """The simulated plan (``planner``) and the natural plan for ``team`` robots of ESLV ``eslv`` [m/s].

    Returns ``(plan, natural)``; they are the same object when ``planner == "natural"``.
    """
    if planner not in RUN_PLANNERS:
        raise RunError(f"planner={planner!r} is not allowed; allowed: {', '.join(RUN_PLANNERS)}")
    natural = make_plan(mission, team, eslv, "natural")
    if planner == "natural":
        return natural, natural
    return make_plan(mission, team, eslv, planner, rng=planner_seed(seed, team)), natural  # its own stream (runtime.seeds)


def simulate_plan(mission: Mission, design, plan: TeamPlan, *, replicates: int, seed, mode: str = "thesis",
                  route: str = "whole", traversability=None, store=None, executor=None, progress: bool = True,
                  planner=None, designs=None) -> tuple:
    """Simulate ``replicates`` missions of ``plan`` and return ``(completion_times, records)``.

    Parameters
    ----------
    mission : Mission
    design : RobotDesign
        Every robot's design.
    plan : TeamPlan
    replicates : int
    seed : int or numpy.random.SeedSequence
        Root of the replicates' streams (replicate i: child i).
    mode, route : str
        See :class:`rovsim.sim.mission.executor.MissionParams`.
    traversability : Traversability or None
    store : path or None
        Results directory: each replicate is written as it finishes.
    executor : rovsim.runtime.parallel.ExecutorOptions or None
        How replicates run (default: the process pool; its ``resume`` applies to ``store``).
    progress : bool
    planner : PlannerOptions or None
        Map mode: the leg planner's options; None: the mission's ``[planner]`` section
        (:attr:`rovsim.sim.mission.executor.MissionParams.planner_options`).
    designs : tuple of RobotDesign or None
        A mixed team: one design per robot (:attr:`rovsim.sim.mission.executor.MissionParams.designs`;
        ``design`` is then the reference design).  None: every robot has ``design``.

    Returns
    -------
    completion_times : ndarray (replicates,)
        [s], in replicate order; NaN for a replicate that did not finish.
    records : list of ReplicateRecord
        Every replicate, in replicate order.
    """
    from rovsim.runtime.parallel import ExecutorOptions, run_replicates
    from rovsim.sim.mission.executor import MissionParams, mission_replicate, mission_split

    opts = executor if executor is not None else ExecutorOptions()
    kw = opts.run_kwargs()
    kw["progress"] = bool(kw["progress"] and progress)
    if store is None:
        kw["resume"] = False
    params = MissionParams(plan, design, mission, mode=mode, traversability=traversability, route=route, planner=planner,
                           designs=None if designs is None else tuple(designs))
    work, split = mission_replicate, mission_split()  # map mode: one task per robot (the same records)
    if mission.reliability.active:  # failures on: the executor with failures (rovsim.sim.mission.failures)
        from rovsim.sim.mission.failures import failure_replicate as work  # robots re-planned together: whole replicates

        split = None
    if store is not None and kw.get("resume"):
        check_resumable(store, replicates)
    rows = run_replicates(work, params, seed, replicates, store=None if store is None else str(store), split=split, **kw)
    records = [ReplicateRecord.from_row(r) for r in rows]
    return np.array([r.time_or_nan for r in records], float), records


def team_traversability(design, mission: Mission, source: str = "analytic", cache_dir=None):
    """The crossing limits a team's simulation uses, and the design's ESLV under them.

    Parameters
    ----------
    design : RobotDesign
    mission : Mission
    source : {"analytic", "physics"}
        ``"analytic"``: None (the design's own limits, Table 3.1);
        ``"physics"``: :func:`rovsim.physics.limits.physics_traversability` (pymunk
        side view, seconds per design at the first call, then cached).
    cache_dir : path or None
        On-disk cache of the physics limits.

    Returns
    -------
    (Traversability or None, float)
        The limits, and ESLV [m/s] for them (Eq. 3.15 with Table 3.4 cut at
        those limits; 0 if K_m >= 1).
    """
    from rovsim.sim.traverse import analytic_reference

    if source not in TRAVERSABILITY_SOURCES:
        raise RunError(f"traversability={source!r} is not allowed; allowed: {', '.join(TRAVERSABILITY_SOURCES)}")
    trav = None
    if source == "physics":
        from rovsim.physics.limits import physics_traversability

        trav = physics_traversability(design, mission, cache_dir=None if cache_dir is None else str(cache_dir))
    return trav, float(analytic_reference(design, mission, trav).eslv)
