"""Map fidelity of a mixed team: per-type segment samples, composed; scouts that drive.

:func:`mixed_fidelity` gives a mixed team's map fidelity in two readings:

* **as the run's map fidelity** (the mission's ``[planner]``, full knowledge
  of the map): one segment sample per type with robots (each type's design),
  all from the segment stream of team key 0, composed by
  :func:`rovsim.study.map_fidelity.compose_missions`; a scout has no stops and,
  with full knowledge everywhere, nothing to add.  With ``[reliability]``, the
  missions with failures drawn from those samples
  (:class:`rovsim.sim.fidelity.failures.FidelityFailureParams` with a dict).
* **with scouting** (:func:`scouted_reading`): the corers plan with a sensing
  radius (:data:`rovsim.sim.map.path_planner.DEFAULT_SENSING_RADIUS`) except on
  ground a scout has already mapped (:mod:`rovsim.sim.fidelity.scouting`):
  every type's ``"full"`` and ``"sensing"`` samples, ``scout_segments`` of each
  (default :data:`SCOUT_SEGMENTS`, fewer than the run's: four samples per
  team).  The fair homogeneous reference is the same team plan without scouts
  in the same regime (every leg sensing), given by :func:`homogeneous_sensing`.

Units: lengths [m], times [s].
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from pathlib import Path

from rovsim.io.team_types import TASK_CAPABILITY

__all__ = ["SCOUT_SEGMENTS", "MixedFidelity", "type_samples", "mixed_fidelity", "scouted_reading",
           "homogeneous_sensing", "scout_aware_plan", "scouting_time", "scouting_objective", "design_scouted_team",
           "knowledge_factor"]

#: Segments per sample of the scouting reading (each team needs a full and a sensing sample per type).
SCOUT_SEGMENTS = 24


def type_samples(mission, designs: dict, n: int, root, *, planner=None, executor=None, store=None) -> dict:
    """{type name: SegmentSample} of ``n`` segments per design, every type from the same ``root`` stream
    (segment i of every type on the same map and heading)."""
    from rovsim.runtime.parallel import ExecutorOptions, run_replicates
    from rovsim.sim.fidelity.segments import SegmentSample
    from rovsim.sim.map.path_planner import PlannerOptions
    from rovsim.study.map_fidelity import SegmentParams, segment_replicate

    L = float(mission.tasks.site_spacing)
    opts = planner if planner is not None else PlannerOptions.from_mission(mission)
    ex = executor if executor is not None else ExecutorOptions()
    out = {}
    for name, d in designs.items():
        kw = ex.run_kwargs()
        kw["progress"] = False
        st = None if store is None else Path(store) / name
        if st is None:
            kw["resume"] = False
        rows = run_replicates(segment_replicate, SegmentParams(d, mission, L, opts, None), root, int(n),
                              store=None if st is None else str(st), **kw)
        out[name] = SegmentSample.from_rows(rows, L)
    return out


@dataclass(frozen=True)
class MixedFidelity:
    """Map fidelity of one mixed team (:func:`mixed_fidelity`)."""

    samples: dict
    composed: object
    failures: object = None
    scouted: object = None
    seconds: float = 0.0
    failure_records: tuple = ()

    @property
    def mean(self) -> float:
        if self.failures is not None:
            return float(self.failures.time_mean)
        return float(self.composed.mean)

    @property
    def ci95(self) -> tuple:
        """95 % CI of the expected completion time [s]: the bootstrap over the segments, or with failures Student t
        over the completed missions with failures (as the homogeneous teams' map fidelity)."""
        if self.failures is not None:
            from rovsim.analysis.completion import CompletionStats

            st = CompletionStats.from_records(self.failure_records)
            return float(st.ci95_low), float(st.ci95_high)
        return float(self.composed.ci95_low), float(self.composed.ci95_high)

    @property
    def p_complete_ci95(self) -> tuple:
        """95 % interval of P(complete): Wilson over the missions with failures, or that of (1 − p̂)^n."""
        if self.failures is not None:
            return tuple(float(x) for x in self.failures.p_complete_ci95())
        pc = self.composed.p_complete
        return float(pc.p_complete_low), float(pc.p_complete_high)

    @property
    def p_complete(self) -> float:
        if self.failures is not None:
            return float(self.failures.p_complete)
        return float(self.composed.p_complete.p_complete)

    def to_dict(self) -> dict:
        d = {"segments": {k: {"n": s.n, "counts": s.counts, "eslv_m_s": s.eslv()} for k, s in self.samples.items()},
             "composed": self.composed.to_dict(), "mean_s": self.mean, "ci95_s": list(self.ci95),
             "p_complete": self.p_complete, "p_complete_ci95": list(self.p_complete_ci95), "wall_s": self.seconds}
        if self.failures is not None:
            d["failures"] = self.failures.to_dict()
        if self.scouted is not None:
            d["scouting"] = self.scouted
        return d


def mixed_fidelity(mission, plan, designs: dict, *, segments: int, seed, index: int = 0, out=None, executor=None,
                   replicates: int = 100, missions: int | None = None) -> MixedFidelity:
    """The run's map fidelity of a mixed team (module docstring): ``designs`` {type name: RobotDesign}."""
    from rovsim.runtime.seeds import child, compose_seed, fidelity_failure_seed, segment_seed
    from rovsim.study.fidelity_runs import DEFAULT_FIDELITY_MISSIONS
    from rovsim.study.map_fidelity import compose_missions

    t0 = time.perf_counter()
    names = tuple(plan.robot_types)
    driving = {names[j] for j, rp in enumerate(plan.robots) if rp.stops}
    root = segment_seed(seed, 0)
    store = None if out is None else Path(out) / "sim_mixed_fidelity" / f"team_{int(index)}"
    samples = type_samples(mission, {k: v for k, v in designs.items() if k in driving}, segments, root,
                           executor=executor, store=store)
    composed = compose_missions(plan, samples, int(missions or DEFAULT_FIDELITY_MISSIONS),
                                child(compose_seed(seed, 0), int(index)))
    failures, records = None, ()
    if mission.reliability.active:
        from rovsim.analysis.reliability import team_reliability
        from rovsim.analysis.record import ReplicateRecord
        from rovsim.runtime.parallel import ExecutorOptions, run_replicates
        from rovsim.sim.fidelity.failures import FidelityFailureParams, fidelity_failure_replicate
        from rovsim.sim.mission.executor import MissionParams

        per = tuple(designs[n] for n in names)
        full = dict(samples)
        for n in names:  # a robot with no ground still needs a leg source: its type's sample (never drawn from)
            full.setdefault(n, next(iter(samples.values())))
        params = FidelityFailureParams(MissionParams(plan, per[0], mission, mode="map", designs=per), full)
        kw = (executor if executor is not None else ExecutorOptions()).run_kwargs()
        kw["progress"], kw["resume"] = False, False
        rows = run_replicates(fidelity_failure_replicate, params, child(fidelity_failure_seed(seed, 0), int(index)),
                              int(replicates), **kw)
        records = tuple(ReplicateRecord.from_row(x) for x in rows)
        failures = team_reliability(records, mission.reliability)
    return MixedFidelity(samples, composed, failures, None, time.perf_counter() - t0,
                         records if failures is not None else ())


def _knowledge_samples(mission, designs: dict, n: int, seed, key: int, executor=None) -> dict:
    """{type: {"full", "sensing"}} samples, both knowledge modes from one segment stream (``key``)."""
    from rovsim.runtime.seeds import child, segment_seed
    from rovsim.sim.map.path_planner import DEFAULT_SENSING_RADIUS, PlannerOptions

    root = child(segment_seed(seed, 0), 1_000 + int(key))
    full = type_samples(mission, designs, n, root, executor=executor)
    sens = type_samples(mission, designs, n, root, executor=executor,
                        planner=PlannerOptions.from_mission(mission, sensing_radius=DEFAULT_SENSING_RADIUS))
    return {k: {"full": full[k], "sensing": sens[k]} for k in designs}


def scouted_reading(mission, plan, designs: dict, *, segments: int = SCOUT_SEGMENTS, seed=0, key: int = 0,
                    missions: int = 1000, executor=None, samples=None, route: str = "lead") -> dict:
    """A mixed team with its scouts driving ahead (module docstring); ``samples`` reuses knowledge samples.

    ``route``: the scouts' route rule (:data:`rovsim.sim.fidelity.scouting.ROUTES`).  With scouts on the
    ``"lead"`` route the reading also gives the team's **scout-aware plan** (:func:`scout_aware_plan` at the
    plan's speeds and the corers' measured knowledge factor κ), its scouts leading the corers it counted on.
    """
    from rovsim.runtime.seeds import child, compose_seed
    from rovsim.sim.fidelity.scouting import compose_scouted

    t0 = time.perf_counter()
    kinds = {t.name: t for t in mission.team_types}
    scout_types = tuple(n for n in designs if n in kinds and not kinds[n].can(TASK_CAPABILITY))
    if samples is None:
        samples = _knowledge_samples(mission, designs, segments, seed, key, executor)
    stream = child(compose_seed(seed, 0), 1_000 + int(key))

    def reading(p, lead=()):
        c = compose_scouted(p, samples, missions, stream, scout_types=scout_types, n_paths=mission.tasks.n_paths,
                            route=route, lead=lead)
        scouts = [j for j, n in enumerate(p.robot_types) if n in scout_types]
        idle = None
        if scouts:  # the same team, plan and samples with its scouts idle: what the scouts' driving is worth
            i = compose_scouted(p, samples, missions, stream, scout_types=(), n_paths=mission.tasks.n_paths)
            idle = {"mean_s": i.mean, "ci95_s": [i.ci95_low, i.ci95_high], "p_finished": i.p_finished,
                    "scouting_gain_s": i.mean - c.mean, "scouting_gain_relative": (i.mean - c.mean) / i.mean
                    if math.isfinite(i.mean) and math.isfinite(c.mean) and i.mean > 0 else math.nan}
        return c, scouts, idle

    c, scouts, idle = reading(plan)
    out = {"sensing_radius_m": _sensing(), "segments": segments, "route": route, "result": c.to_dict(),
           "mean_s": c.mean, "p_finished": c.p_finished, "scouts_idle": idle,
           "ci95_s": [c.ci95_low, c.ci95_high],
           "scout_finish_mean_s": [float(_nanmean(c.robot_times[:, j])) for j in scouts],
           "segment_eslv_m_s": {k: {m: v[m].eslv() for m in v} for k, v in samples.items()},
           "segment_counts": {k: {m: v[m].counts for m in v} for k, v in samples.items()}}
    corer_types = sorted({n for j, n in enumerate(plan.robot_types) if plan.robots[j].stops})
    if scouts and route == "lead" and len(corer_types) == 1:
        kap = knowledge_factor(samples[corer_types[0]])
        if math.isfinite(kap):
            types = tuple(kinds[n] for n in plan.robot_types)
            aware, led = scout_aware_plan(mission, types, plan.planned_eslv, kap, rng=0)
            ca, _, ia = reading(aware, led)
            out["scout_aware"] = {"knowledge_factor": kap, "led": list(led), "mean_s": ca.mean,
                                  "ci95_s": [ca.ci95_low, ca.ci95_high], "p_finished": ca.p_finished,
                                  "scouts_idle": ia, "stops": [len(rp.stops) for rp in aware.robots]}
    out["wall_s"] = time.perf_counter() - t0
    return out


def homogeneous_sensing(mission, plan, design, *, segments: int = SCOUT_SEGMENTS, seed=0, key: int = 0,
                        missions: int = 1000, executor=None) -> dict:
    """A homogeneous team's plan in the scouting regime without scouts: every leg with the sensing radius."""
    mixed = dataclasses.replace(plan, robot_types=())
    return scouted_reading(mission, mixed, {"": design}, segments=segments, seed=seed, key=key, missions=missions,
                           executor=executor)


def _sensing() -> float:
    from rovsim.sim.map.path_planner import DEFAULT_SENSING_RADIUS

    return float(DEFAULT_SENSING_RADIUS)


def _nanmean(x) -> float:
    import numpy as np

    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return float(x.mean()) if x.size else math.nan


def scout_aware_plan(mission, robot_types, eslv, knowledge_factor: float, *, rng=0, restarts: int = 6):
    """A mixed team's plan that counts on its scouts: ``(plan, led)``.

    Each scout leads one corer (route ``"lead"`` of :func:`rovsim.sim.fidelity.scouting.compose_scouted`): the
    first S robots able to core (S scouts) are planned at their full-knowledge ESLV, every other corer at
    ``knowledge_factor`` × its ESLV (the sensing radius), so the makespan planner gives the led corers more of the
    mission.  ``led``: those corers' robot indices, in scout order.  ``knowledge_factor`` = 1 gives the plan of
    prediction (b) (:func:`rovsim.planning.mixed.plan_mixed`).

    Parameters
    ----------
    robot_types : sequence of RobotType
        One per robot (type order of the composition).
    eslv : sequence of float
        Every robot's full-knowledge ESLV [m/s].
    knowledge_factor : float
        κ in (0, 1]: ESLV with the sensing radius / ESLV with full knowledge [-] (measured:
        :func:`knowledge_factor`).
    """
    import numpy as np

    from rovsim.planning.mixed import plan_mixed

    kf = _check_factor(knowledge_factor)
    v = np.asarray(eslv, float).copy()
    core = [j for j, t in enumerate(robot_types) if t.can(TASK_CAPABILITY)]
    n_scouts = sum(t.can("scout") and not t.can(TASK_CAPABILITY) for t in robot_types)
    led = tuple(core[:n_scouts])
    for j in core:
        if j not in led:
            v[j] *= kf
    return plan_mixed(mission, tuple(robot_types), v, rng=rng, restarts=restarts), led


def scouting_time(mission, plan, eslv: dict, knowledge_factor: float, *, led=(), route: str = "lead") -> float:
    """The expected-time analogue of the scouting reading [s]: the composition of
    :func:`rovsim.sim.fidelity.scouting.compose_scouted` with every segment at its mean time, ℓ₀ / v with full
    knowledge and ℓ₀ / (κ v) with the sensing radius, for each type's ESLV v (``eslv``: {type name: m/s}).

    With κ = 1 it is prediction (b) of ``plan`` at those speeds; with no scout driving it is prediction (b) at
    κ × the speeds.  inf when the plan has no corer.
    """
    from rovsim.sim.fidelity.scouting import compose_scouted
    from rovsim.sim.fidelity.segments import SegmentSample

    kf = _check_factor(knowledge_factor)
    if not any(rp.stops for rp in plan.robots):
        return math.inf
    L0 = float(mission.tasks.site_spacing)
    names = tuple(plan.robot_types) if plan.robot_types else ("",) * len(plan.robots)
    samples = {n: {"full": SegmentSample.synthetic([L0 / float(eslv[n])], L0),
                   "sensing": SegmentSample.synthetic([L0 / (kf * float(eslv[n]))], L0)} for n in set(names)}
    kinds = {t.name: t for t in mission.team_types}
    scouts = tuple(n for n in set(names) if n in kinds and not kinds[n].can(TASK_CAPABILITY))
    c = compose_scouted(plan, samples, 1, 0, scout_types=scouts, n_paths=mission.tasks.n_paths, n_boot=0,
                        route=route, lead=led)
    return float(c.times[0]) if c.p_finished == 1.0 else math.inf


def design_scouted_team(mission, knowledge_factor: float, *, rng=0, restarts: int = 6, starts: int = 8, seed=0,
                        grid: int = 4, refine: int = 2, prune: bool = True, ladder: int = 8, progress=None):
    """The fastest composition when scouts are worth what their maps save: :func:`rovsim.optimize.mixed.search_mixed`
    with :func:`scouting_time` of :func:`scout_aware_plan` as the objective (docs/mixed-teams.md).

    Every composition is scored in the scouting regime: corers plan with the sensing radius (ESLV × κ) except on
    ground a scout has mapped before they drive it, so a corer-only team is scored at κ × its speeds, and a team
    with scouts gains what its scouts' maps save the led corers.  ``knowledge_factor`` κ as in
    :func:`scout_aware_plan`; the other arguments as :func:`rovsim.planning.mixed.design_mixed_team`.
    """
    from rovsim.optimize.mixed import search_mixed

    team_time = scouting_objective(mission, knowledge_factor, rng=rng, restarts=restarts)
    return search_mixed(mission, team_time, starts=starts, seed=seed, grid=grid, refine=refine, prune=prune,
                        ladder=ladder, progress=progress)


def scouting_objective(mission, knowledge_factor: float, *, rng=0, restarts: int = 6):
    """``team_time(robot_types, eslv) -> s`` for :func:`rovsim.optimize.mixed.search_mixed`: :func:`scouting_time`
    of :func:`scout_aware_plan` (inf when no robot can core).  At κ = 1 it is prediction (b),
    :func:`rovsim.planning.mixed.plan_time`."""
    kf = _check_factor(knowledge_factor)

    def team_time(robot_types, eslv):
        from rovsim.planning.mixed import no_corer
        from rovsim.planning.tasks import PlanError

        try:
            plan, led = scout_aware_plan(mission, robot_types, eslv, kf, rng=rng, restarts=restarts)
        except PlanError as exc:
            if no_corer(exc):
                return math.inf
            raise
        v = {}
        for t, e in zip(robot_types, eslv):
            v.setdefault(t.name, float(e))
        return scouting_time(mission, plan, v, kf, led=led)

    return team_time


def knowledge_factor(samples: dict) -> float:
    """κ = ESLV with the sensing radius / ESLV with full knowledge [-] of one type's knowledge samples
    (``{"full": SegmentSample, "sensing": SegmentSample}``, from one segment stream), capped at 1; NaN when either
    sample has no finished segment."""
    full, sens = samples["full"].eslv(), samples["sensing"].eslv()
    if not (math.isfinite(full) and math.isfinite(sens)) or full <= 0:
        return math.nan
    return min(1.0, sens / full)


def _check_factor(k) -> float:
    from rovsim.errors import RovsimError

    try:
        k = float(k)
    except (TypeError, ValueError):
        k = math.nan
    if not (0.0 < k <= 1.0):
        raise RovsimError(f"knowledge_factor: {k!r}; allowed: a number in (0, 1] (ESLV with the sensing radius / "
                          "ESLV with full knowledge)")
    return k
