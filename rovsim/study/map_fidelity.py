"""The leg-level map-fidelity model: map-mode segment times sampled per design, composed into missions per plan.

A whole map-mode mission replicate (:func:`rovsim.sim.mission.executor.run_mission`
with ``mode="map"``) drives every leg of every robot on one sampled terrain
map: about 2 minutes of one core for the 12-robot Mars plan.  This model
gives a map-fidelity completion time for every team in seconds to minutes:

1. :func:`sample_segments` drives ``n_segments`` independent legs of the
   mission's site spacing (``tasks.site_spacing``, 400 m on Mars) with the
   map-mode leg planner (:func:`rovsim.sim.map.agent.traverse_leg`), each from
   the origin at a uniform random heading on its own fresh map
   (:func:`rovsim.sim.map.agent.map_replicate`), and returns a
   :class:`SegmentSample`: per segment its time, status (``ok`` /
   ``blocked`` / ``unresolved``) and verdict words.  Segment i is replicate i
   of :func:`rovsim.runtime.parallel.run_replicates`: the child ``(i,)`` of the
   root stream, its map ``(i, 0)``, its heading ``(i, 1)``; the same root
   gives the same numbers serially or on a pool.
2. :func:`compose_missions` composes missions of a plan from the sample
   (a bootstrap) and returns :class:`ComposedMissions`: completion time per
   composed mission, its mean with a 95 % CI, and P(complete).

Ground indexing (:func:`plan_ground`)
-------------------------------------
Ground segment (p, k) is the stretch of radial path p between site k−1 and
site k (the start for k = 0); the definition, and which segments a leg
covers, are in :mod:`rovsim.sim.fidelity.ground`.  Each ground segment takes
ONE draw per composed mission, shared by every robot (and every pass, either
direction) that drives it: robots on the same ground meet the same terrain,
as in whole-mission map mode.  Direction is not modelled: a segment driven
back the other way takes the same time (the sample is isotropic, so each
draw's law is right; only the correlation of the two directions is taken as
perfect).

Cross-country rule
------------------
A leg that is not along one path (between paths, e.g. 306 m between the
first sites of neighbouring paths or 3 km from site 10 of one path to site 9
of the next) gets m = max(1, round(ℓ / ℓ₀)) draws of its own and takes
(ℓ / (m ℓ₀)) × the sum of their times: the time per metre of m random
segment draws, scaled to its length (m draws rather than one so that a 3 km
leg has the spread of 3 km of ground, not of 400 m scaled up).  The draws are
keyed by the unordered pair of the leg's end points, so two robots that
drive the same cross-country leg share them.  The leg does not finish if any
of its draws did not.

Blocking
--------
A draw of a segment that was blocked or unresolved makes every robot that
needs that ground not finish; a composed mission with such a robot has no
completion time (NaN) and the status ``blocked`` (if any needed draw was
blocked) or ``unresolved``.  P(complete) = (1 − p)^n with n the plan's
distinct draws (:attr:`PlanGround.n_draws`) and p̂ = not-ok segments /
sampled, with the Wilson interval of p̂ mapped through it
(:func:`rovsim.analysis.map_fidelity_stats.p_complete_from_segments`).

What the model leaves out (compared with whole missions): a 4.4 km leg is
driven as 11 segments that each end within the site radius of a site (the
whole-mission robot drives through), and the terrain of neighbouring
segments is independent.  ``validation/map_fidelity_vs_missions.py`` measures
the difference.

Where things live: the pure parts (:class:`SegmentSample`, :class:`PlanGround`,
:func:`plan_ground`, :func:`leg_ground`, :class:`MapFidelityError`) are in
:mod:`rovsim.sim.fidelity` (the executor with failures drives missions from a
sample: docs/failures.md, "Failures in map fidelity") and re-exported here.

Random streams: :func:`segment_seed` and :func:`compose_seed` give team r's
roots ``SeedSequence(seed, spawn_key=(SEGMENT_STREAM, r))`` and
``(COMPOSE_STREAM, r)``, independent of the main job's other streams.

Units: lengths [m], times [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rovsim.analysis.map_fidelity_stats import CompleteProbability, p_complete_from_segments, percentile_ci
from rovsim.runtime import seeds
from rovsim.runtime.seeds import COMPOSE_STREAM, SEGMENT_STREAM, compose_seed, segment_seed
from rovsim.sim.fidelity.errors import MapFidelityError
from rovsim.sim.fidelity.ground import PlanGround, leg_ground, plan_ground, site_radii
from rovsim.sim.fidelity.segments import SEGMENT_STATUS, SegmentSample

__all__ = [
    "SEGMENT_STREAM", "COMPOSE_STREAM", "MapFidelityError", "SegmentParams", "SegmentSample", "PlanGround",
    "ComposedMissions", "segment_seed", "compose_seed", "segment_replicate", "sample_segments", "plan_ground",
    "compose_missions", "leg_ground", "site_radii", "SEGMENT_STATUS",
]

_STATUS = SEGMENT_STATUS  # rovsim.sim.mission.executor.STATUS_CODES of the leg verdicts


# ----------------------------------------------------------------------------
# Segments
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class SegmentParams:
    """What one segment replicate needs (picklable, read-only).

    Attributes
    ----------
    design : RobotDesign
    mission : Mission
    length : float
        Straight length of a segment [m].
    planner : PlannerOptions
        The leg planner's options.
    traversability : Traversability or None
        Limits deciding cross or avoid; None = the design's own.
    """

    design: object
    mission: object
    length: float
    planner: object
    traversability: object = None


def segment_replicate(child, params: SegmentParams) -> dict:
    """The work unit of :func:`sample_segments`: one segment on its own map, as a dict of scalars.

    ``child`` is the segment's stream; the map is its child ``(0,)`` and the
    heading (uniform on [0, 2π)) its child ``(1,)``
    (:func:`rovsim.sim.map.agent.map_replicate`).  The leg starts at the best
    free point within the site radius of the origin and ends within the site
    radius of the goal, as a leg between sites does.

    Keys: ``status_code`` (0 ok, 2 blocked, 3 unresolved), ``time_s`` (NaN
    unless ok), ``distance_m`` (driven), ``heading_rad``, ``corridor_m`` and
    ``resolution_m`` of the deciding attempt, ``bc`` and ``dc`` (bumps and
    ditches crossed, the traverse's ``counts``: what immobilisation is drawn
    from in map fidelity with failures), and the verdict columns
    :data:`rovsim.sim.mission.executor.VERDICT_COLUMNS`.
    """
    from rovsim.sim.map.agent import map_replicate
    from rovsim.sim.mission.executor import leg_verdict_of, verdict_columns

    r = map_replicate(params.design, params.mission, params.length, child, params.traversability, planner=params.planner)
    info = r.info
    if r.status not in _STATUS:
        raise MapFidelityError(f"segment status {r.status!r} is not a leg verdict ({', '.join(_STATUS)})")
    h = float(info["heading_rad"])
    goal = (params.length * math.cos(h), params.length * math.sin(h))
    row = {"status_code": _STATUS[r.status], "time_s": float(r.time) if r.status == "ok" else math.nan,
           "distance_m": float(r.distance), "heading_rad": h, "corridor_m": float(info["corridor_m"]),
           "resolution_m": float(info["resolution_m"]), "bc": int(r.counts["bc"]), "dc": int(r.counts["dc"])}
    lv = None if r.status == "ok" else leg_verdict_of(r, 0, (0.0, 0.0), goal)
    row.update(verdict_columns(r.status, lv))
    return row


def sample_segments(design, mission, n_segments: int, rng, *, planner=None, traversability=None, length=None,
                    executor=None, progress: bool = False) -> SegmentSample:
    """Drive ``n_segments`` independent segments of ``design`` in map mode and return them as a :class:`SegmentSample`.

    Parameters
    ----------
    design : RobotDesign
    mission : Mission
        Needs ``terrain.slope_mean = 0`` (map mode).
    n_segments : int
        Segments (>= 1).
    rng : int or numpy.random.SeedSequence
        Root stream; segment i is its child ``(i,)`` (map ``(i, 0)``, heading ``(i, 1)``), so segment i is the
        same whichever executor runs it.  For team r of a run use :func:`segment_seed` ``(seed, r)``.
    planner : PlannerOptions or None
        The leg planner's options; None: the mission's ``[planner]`` section (as whole-mission map mode).
    traversability : Traversability or None
        Limits deciding cross or avoid; None: the design's own.
    length : float or None
        Segment length [m]; None: ``mission.tasks.site_spacing``.
    executor : rovsim.runtime.parallel.ExecutorOptions or None
        How segments run (None: the process pool, as :func:`rovsim.study.simulate.simulate_plan`).
    progress : bool
    """
    from rovsim.runtime.parallel import ExecutorOptions, run_replicates
    from rovsim.sim.map.path_planner import PlannerOptions

    if isinstance(n_segments, bool) or not isinstance(n_segments, (int, np.integer)) or n_segments < 1:
        raise MapFidelityError(f"n_segments={n_segments!r} must be an integer >= 1")
    if mission.terrain.slope_mean != 0.0:
        raise MapFidelityError(f"map mode needs terrain.slope_mean = 0 (got {mission.terrain.slope_mean!r} rad)")
    L = float(mission.tasks.site_spacing if length is None else length)
    opts = planner if planner is not None else PlannerOptions.from_mission(mission)
    params = SegmentParams(design, mission, L, opts, traversability)
    ex = executor if executor is not None else ExecutorOptions()
    kw = ex.run_kwargs()
    kw["progress"] = bool(kw["progress"] and progress)
    kw["resume"] = False
    rows = run_replicates(segment_replicate, params, rng, int(n_segments), **kw)
    return SegmentSample.from_rows(rows, L)


# ----------------------------------------------------------------------------
# Composition
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class ComposedMissions:
    """Missions of one plan composed from a segment sample (:func:`compose_missions`).

    Attributes
    ----------
    times : ndarray (n_missions,)
        Completion time of each composed mission, the last robot's finish [s]; NaN when a robot did not finish.
    statuses : tuple of str
        ``"ok"``, ``"blocked"`` or ``"unresolved"`` per composed mission.
    robot_times : ndarray (n_missions, robots)
        Each robot's finish [s] (NaN when it did not finish; 0 for an idle robot).
    draws : ndarray of int (n_missions, n_draws)
        Index into the sample of every ground draw (:attr:`PlanGround.keys`) of every composed mission.
    ground : PlanGround
    mean : float
        Mean completion time of the finished composed missions [s] (NaN if none).
    ci95_low, ci95_high : float
        95 % CI of the expected completion time [s]: percentile interval of the mean over ``n_boot`` bootstrap
        resamples of the segment sample (each composed into ``n_missions_boot`` missions).  It carries the
        uncertainty of the finite segment sample, which dominates.
    mc_ci95_low, mc_ci95_high : float
        Student-t 95 % CI of ``mean`` over the composed missions alone (composition noise only, given the sample) [s].
    p_finished : float
        Fraction of the composed missions that finished [-].
    p_complete : CompleteProbability
        (1 − p̂)^n_draws with its Wilson-based 95 % interval.
    """

    times: np.ndarray
    statuses: tuple
    robot_times: np.ndarray
    draws: np.ndarray
    ground: PlanGround
    mean: float
    ci95_low: float
    ci95_high: float
    mc_ci95_low: float
    mc_ci95_high: float
    p_finished: float
    p_complete: CompleteProbability

    @property
    def n(self) -> int:
        return int(self.times.size)

    def to_dict(self) -> dict:
        return {"n_missions": self.n, "mean_s": self.mean, "ci95_s": [self.ci95_low, self.ci95_high],
                "mc_ci95_s": [self.mc_ci95_low, self.mc_ci95_high], "p_finished": self.p_finished,
                "statuses": {s: self.statuses.count(s) for s in _STATUS},
                "n_draws": self.ground.n_draws, "n_path_segments": self.ground.n_path_segments,
                "n_cross_legs": self.ground.n_cross_legs, "p_complete": self.p_complete.to_dict()}


def _compose(ground: PlanGround, t_ok, ok, blocked, idx):
    """Robot finishes (M, R), mission times (M,) and statuses of draws ``idx`` (M, G) into a sample."""
    robot = t_ok[idx] @ ground.weights.T + ground.sampling[None, :]
    if robot.shape[1] == 0:  # no robots: nothing to do, done at 0
        z = np.zeros(idx.shape[0])
        return robot, z, np.ones(idx.shape[0], bool), np.zeros(idx.shape[0], bool)
    if ok.all():  # every sampled segment finished: so does every composed robot
        return robot, robot.max(axis=1), np.ones(idx.shape[0], bool), np.zeros(idx.shape[0], bool)
    needs = ground.needs.T.astype(float)
    bad = (~ok[idx]).astype(float) @ needs > 0.0
    robot = np.where(bad, np.nan, robot)
    done = ~bad.any(axis=1)
    times = np.where(done, robot.max(axis=1), np.nan)
    hit_blocked = (blocked[idx].astype(float) @ needs > 0.0).any(axis=1)
    return robot, times, done, hit_blocked


def _type_rows(plan, samples: dict, ground: PlanGround) -> list:
    """For a mixed team: (sample, robot indices) per type name of ``plan.robot_types``, in ``samples`` order.

    A type whose robots drive on no ground (a scout with no stops) needs no sample."""
    names = tuple(plan.robot_types)
    if len(names) != len(plan.robots):
        raise MapFidelityError(f"a mixed team's segments (one sample per type {sorted(samples)!r}) need the plan's "
                               f"robot_types, one per robot (got {len(names)} for {len(plan.robots)} robots)")
    driving = {n for j, n in enumerate(names) if ground.needs[j].any()}
    missing = sorted(driving - set(samples))
    if missing:
        raise MapFidelityError(f"segments: no sample for robot type(s) {missing!r} (samples for {sorted(samples)!r})")
    out = []
    for name, smp in samples.items():
        rows = np.array([j for j, n in enumerate(names) if n == name], int)
        out.append((smp, rows))
    return out


def _compose_mixed(ground: PlanGround, parts, idx):
    """:func:`_compose` for a mixed team: robot j's draws from its own type's sample, at the same indices ``idx``.

    ``parts``: (t_ok (K,), ok (K,), blocked (K,), robot rows) per type.
    """
    M, R = idx.shape[0], ground.weights.shape[0]
    robot = np.zeros((M, R))
    bad = np.zeros((M, R), bool)
    hit = np.zeros((M, R), bool)
    for t_ok, ok, blocked, rows in parts:
        if rows.size == 0:
            continue
        W = ground.weights[rows]
        needs = ground.needs[rows].T.astype(float)
        robot[:, rows] = t_ok[idx] @ W.T + ground.sampling[rows][None, :]
        bad[:, rows] = (~ok[idx]).astype(float) @ needs > 0.0
        hit[:, rows] = blocked[idx].astype(float) @ needs > 0.0
    if R == 0:
        z = np.zeros(M)
        return robot, z, np.ones(M, bool), np.zeros(M, bool)
    robot = np.where(bad, np.nan, robot)
    done = ~bad.any(axis=1)
    times = np.where(done, robot.max(axis=1), np.nan)
    return robot, times, done, hit.any(axis=1)


def compose_missions(plan, segments, n_missions: int, rng, *, sampling_time=None, n_boot: int = 200,
                     n_missions_boot: int = 200) -> ComposedMissions:
    """Compose ``n_missions`` missions of ``plan`` from ``segments`` (module docstring) and summarise them.

    Parameters
    ----------
    plan : TeamPlan
    segments : SegmentSample or dict
        The team's sample; for a mixed team (``plan.robot_types`` set) a dict {type name: SegmentSample}, one
        sample per type (each type's design), all of the same size and length.  Robot j's draws are taken
        from its own type's sample **at the same indices** as every other robot's: segment i of every type
        was driven on the same map and heading (the same segment stream, :func:`segment_seed`), so robots of
        different types on the same ground meet the same terrain, each with its own design.
    n_missions : int
        Composed missions (>= 1).
    rng : int, SeedSequence, Generator or None
        The bootstrap's stream (for team r of a run :func:`compose_seed` ``(seed, r)``).  The composed missions
        use its child ``(0,)``, the outer bootstrap of the CI its child ``(1,)``.
    sampling_time : float or None
        Time of one sample [s] replacing every site's own; None: the plan's own.
    n_boot, n_missions_boot : int
        Outer bootstrap resamples of the segment sample, and missions composed per resample, for ``ci95``
        (``n_boot = 0``: no outer bootstrap, ci95 is NaN).
    """
    from rovsim.analysis.completion import CompletionStats

    if isinstance(n_missions, bool) or not isinstance(n_missions, (int, np.integer)) or n_missions < 1:
        raise MapFidelityError(f"n_missions={n_missions!r} must be an integer >= 1")
    mixed = isinstance(segments, dict)
    if mixed:
        if not segments or not all(isinstance(v, SegmentSample) for v in segments.values()):
            raise MapFidelityError("segments: a mixed team's segments must be a non-empty dict {type name: SegmentSample}")
        first = next(iter(segments.values()))
        if len({(v.n, v.length) for v in segments.values()}) != 1:
            raise MapFidelityError("segments: every type's sample must have the same number of segments and length "
                                   f"(got {[(k, v.n, v.length) for k, v in segments.items()]})")
        type_rows = _type_rows(plan, segments, plan_ground(plan, first.length, sampling_time))
        parts = [(np.where(sm.ok, sm.time_array, 0.0), sm.ok, np.array([x == "blocked" for x in sm.statuses], bool),
                  rows) for sm, rows in type_rows]
        used = [sm for sm, rows in type_rows if rows.size]
        segments = first
    elif not isinstance(segments, SegmentSample):
        raise MapFidelityError(f"segments must be a SegmentSample, not {type(segments).__name__}")
    ground = plan_ground(plan, segments.length, sampling_time)
    if isinstance(rng, np.random.Generator):
        g_main, g_boot = rng.spawn(2) if hasattr(rng, "spawn") else (rng, rng)
    else:
        root = seeds.root_seed_sequence(rng)
        g_main, g_boot = (np.random.default_rng(seeds.child(root, k)) for k in (0, 1))
    K, G = segments.n, ground.n_draws
    ok = segments.ok
    blocked = np.array([s == "blocked" for s in segments.statuses], bool)
    t_ok = np.where(ok, segments.time_array, 0.0)
    idx = g_main.integers(0, K, size=(int(n_missions), G))
    if mixed:
        def comp(sub):
            return _compose_mixed(ground, parts, sub)
    else:
        def comp(sub):
            return _compose(ground, t_ok, ok, blocked, sub)
    robot, times, done, hit_blocked = comp(idx)
    statuses = tuple("ok" if d else ("blocked" if b else "unresolved") for d, b in zip(done, hit_blocked))
    st = CompletionStats.from_times(times, statuses)
    lo = hi = math.nan
    if n_boot > 0:
        means = np.full(int(n_boot), np.nan)
        for b in range(int(n_boot)):
            pick = g_boot.integers(0, K, size=K)  # a resample of the segment sample
            sub = pick[g_boot.integers(0, K, size=(int(n_missions_boot), G))]
            _, tb, db, _ = comp(sub)
            if db.any():
                means[b] = tb[db].mean()
        lo, hi = percentile_ci(means)
    if not math.isfinite(st.mean):  # no composed mission finished: no completion time, and no interval for one
        lo = hi = math.nan
    if mixed:  # a segment index is bad when any used type's segment there did not finish (a conservative p̂)
        n_bad = int(np.logical_or.reduce([~sm.ok for sm in used]).sum()) if used else 0
        pc = p_complete_from_segments(n_bad, K, G)
    else:
        pc = p_complete_from_segments(segments.n_not_ok, K, G)
    return ComposedMissions(times, statuses, robot, idx, ground, st.mean, lo, hi, st.ci95_low, st.ci95_high,
                            float(done.mean()), pc)
