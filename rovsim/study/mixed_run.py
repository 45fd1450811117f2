"""The main job's mixed-team step: the best composition of the mission's robot types, simulated.

For a mission with ``[[team.types]]`` :func:`run_mixed` runs after the
homogeneous part of :func:`rovsim.study.main_job.run_study` (which stays
exactly as it is) and:

1. **searches** the compositions with :func:`rovsim.planning.mixed.design_mixed_team`
   (prediction (b) as the objective) at the run's cheaper settings
   :data:`RUN_SEARCH` (``starts=4, grid=2, refine=1, ladder=4``) and only over
   compositions whose count of coring robots is within :data:`NEAR` (2) of the
   homogeneous headline team (the map-fidelity recommendation, else the
   simulated best, else the highest CESLV).  The full search of
   docs/mixed-teams.md (``starts=8, grid=4, refine=2, ladder=8``, every count)
   costs about 10 min of one core on Mars; the run's costs about a minute.
   A second search, restricted to compositions with at least one robot that
   cannot core (a scout), gives the best such team, so the run always reports
   what a scout costs or gains;
2. **plans** each chosen composition with :func:`rovsim.planning.mixed.composition_plan`
   (the plan the search scored);
3. **simulates** it in the run's mode (thesis mode: every robot with its own
   type's design, :attr:`rovsim.sim.mission.executor.MissionParams.designs`;
   with failures the executor with failures, re-planned stops only to corers);
4. **map fidelity**: one segment sample per type (each type's design), all
   from the same segment stream, so segment i of every type lies on the same
   map and heading; robots draw the same sample index for the same ground
   (:func:`rovsim.study.map_fidelity.compose_missions` with a dict of samples).
   A scout that drives (:mod:`rovsim.study.scouting`) adds its own samples.

Streams: the mixed teams use **team key 0** (never a homogeneous team size):
the simulation ``team_seed(seed, 0)``, segments ``segment_seed(seed, 0)``,
composition ``compose_seed(seed, 0) + (k,)`` for the k-th chosen team, so the
best and the best-with-a-scout team are composed from the same segments.

Units: SI (times s, speeds m/s, masses kg).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field


from rovsim.analysis.completion import CompletionStats
from rovsim.io.team_types import TASK_CAPABILITY

__all__ = ["RUN_SEARCH", "NEAR", "MIXED_TEAM_KEY", "MixedTeam", "MixedRun", "narrowed_types", "run_mixed"]

#: The run's mixed-search settings (cheaper than design_mixed_team's defaults; docs/mixed-teams.md).
RUN_SEARCH = {"starts": 4, "grid": 2, "refine": 1, "ladder": 4}
#: Coring-robot counts searched: within NEAR of the homogeneous headline team.
NEAR = 2
#: The stream key of the mixed teams (team sizes are >= 1, so 0 is free).
MIXED_TEAM_KEY = 0
#: Segments per sample of the run's scouting reading (a full and a sensing sample per type per team).
RUN_SCOUT_SEGMENTS = 12


def narrowed_types(types, around: int | None, near: int = NEAR, need_other: bool = False) -> tuple:
    """The types with every coring type's count range cut to [around − near, around + near] (None: not cut);
    ``need_other``: every non-coring type at least 1 (the best team with a scout).  Raises ValueError when a
    range is empty."""
    out = []
    for t in types:
        lo, hi = t.count_min, t.count_max
        if t.can(TASK_CAPABILITY) and around is not None:
            lo, hi = max(lo, around - near), min(hi, around + near)
        if need_other and not t.can(TASK_CAPABILITY):
            lo = max(lo, 1)
        if lo > hi:
            raise ValueError(f"type {t.name}: no count in {t.count_min}..{t.count_max} near {around}")
        out.append(dataclasses.replace(t, count_min=lo, count_max=hi))
    return tuple(out)


@dataclass(frozen=True)
class MixedTeam:
    """One simulated composition.

    Attributes
    ----------
    label : str
        ``"best"`` (fastest by (b)) or ``"best_with_scout"``.
    composition : rovsim.optimize.mixed.CompositionResult
    plan : TeamPlan
    designs : tuple of RobotDesign
        Robot j's design (types in ``[[team.types]]`` order).
    stats : CompletionStats
        The run's mode simulation.
    fidelity : object or None
        :class:`rovsim.study.scouting.MixedFidelity` (None: map fidelity not run).
    """

    label: str
    composition: object
    plan: object
    designs: tuple
    stats: CompletionStats
    fidelity: object = None
    reliability: object = None

    def to_dict(self) -> dict:
        s = self.stats
        d = {"label": self.label, "counts": {t: n for t, n in self.counts_by_name().items()},
             "team": self.composition.team, "composition": self.composition.to_dict(),
             "plan_time_b_s": self.composition.time,
             "robot_types": list(self.plan.robot_types),
             "simulation": {"mean_s": s.mean, "ci95_s": [s.ci95_low, s.ci95_high], "n": s.n,
                            "n_finished": s.n_finished, "n_unfinished": s.n_failed, "reasons": dict(s.reasons),
                            "over": "finished replicates only"},
             "map_fidelity": None}
        if self.fidelity is not None:
            d["map_fidelity"] = self.fidelity.to_dict()
        if self.reliability is not None:
            d["reliability"] = self.reliability.to_dict()
        return d

    def counts_by_name(self) -> dict:
        return {td.type.name: td.count for td in self.composition.designs}


@dataclass(frozen=True)
class MixedRun:
    """The mixed-team step of a run (:func:`run_mixed`).

    Attributes
    ----------
    searches : dict
        {"all" | "with_scout": MixedSearch}.
    around : int or None
        The homogeneous team the coring counts were searched around.
    teams : tuple of MixedTeam
    homogeneous : dict
        The homogeneous headline team: ``team``, ``mean_s``, ``ci95_s``, ``source`` (map fidelity or the run's mode).
    seconds : dict
    settings : dict
    notes : tuple of str
    """

    searches: dict
    around: int | None
    teams: tuple
    homogeneous: dict
    seconds: dict
    settings: dict
    notes: tuple = ()
    comparison: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"method": "design_mixed_team (prediction (b)) at the run's settings, then simulated and composed in "
                          "map fidelity (one segment sample per type, shared index stream)",
                "settings": dict(self.settings), "around_team": self.around,
                "searches": {k: {"best": None if s.best is None else s.best.to_dict(), "n_designs": s.n_designs,
                                 "statuses": {st: sum(r.status == st for r in s.results)
                                              for st in ("feasible", "mass", "capability", "design", "pruned")}}
                             for k, s in self.searches.items()},
                "teams": [t.to_dict() for t in self.teams], "homogeneous": dict(self.homogeneous),
                "comparison": dict(self.comparison), "seconds": dict(self.seconds), "notes": list(self.notes),
                "seed_streams": "team key 0: team_seed(seed, 0), segment_seed(seed, 0), compose_seed(seed, 0)"}


def robot_designs(composition) -> tuple:
    """Robot j's RobotDesign, robots type by type (as :func:`rovsim.planning.mixed.team_robot_types`)."""
    return tuple(td.design.design for td in composition.designs for _ in range(td.count))


def type_designs(composition) -> dict:
    """{type name: RobotDesign} of the composition's types with count > 0."""
    return {td.type.name: td.design.design for td in composition.designs}


def fidelity_p_complete_ci95(f) -> tuple:
    """95 % interval of a :class:`rovsim.study.scouting.MixedFidelity`'s P(complete) [-]
    (:attr:`~rovsim.study.scouting.MixedFidelity.p_complete_ci95`)."""
    return f.p_complete_ci95


def _half(ci) -> float:
    """Half-width of a 95 % interval [s] (NaN when it is undefined)."""
    if ci is None or any(x is None or not math.isfinite(x) for x in ci):
        return math.nan
    return 0.5 * (float(ci[1]) - float(ci[0]))


def _entry(mean, ci, home_mean, home_ci, **extra) -> dict:
    """One comparison: the difference of two means from independent streams, its 95 % interval
    d ± sqrt(h1² + h2²) (h: each interval's half-width; normal approximation) and the relative difference."""
    d = mean - home_mean
    h = math.hypot(_half(ci), _half(home_ci))
    return dict({"mean_s": mean, "ci95_s": list(ci), "homogeneous_mean_s": home_mean,
                 "homogeneous_ci95_s": list(home_ci), "difference_s": d,
                 "difference_ci95_s": [d - h, d + h] if math.isfinite(h) else [math.nan, math.nan],
                 "relative": d / home_mean}, **extra)


def _homogeneous(result) -> dict:
    """The homogeneous headline team of a run and its numbers (map fidelity when the run has it, else the run's
    mode; with failures P(complete) and its 95 % Wilson interval in the same regime)."""
    r = result.headline_team if result.headline_team is not None else result.best_team_ceslv
    if r is None:
        return {"team": None}
    f = result.fidelity.get(r) if result.fidelity else None
    if f is not None:
        return {"team": r, "mean_s": f.mean, "ci95_s": list(f.ci95), "p_complete": f.p_complete,
                "p_complete_ci95": list(f.p_complete_ci95), "source": "map fidelity"}
    s = result.teams[r].stats
    d = {"team": r, "mean_s": s.mean, "ci95_s": [s.ci95_low, s.ci95_high], "source": f"{result.options.mode} mode"}
    rel = result.teams[r].reliability
    if rel is not None:
        d.update(p_complete=rel.p_complete, p_complete_ci95=list(rel.p_complete_ci95()))
    return d


def run_mixed(mission, result, options, *, out=None, executor=None, show: bool = False, search=None,
              fidelity: bool = True) -> MixedRun:
    """The mixed-team step (module docstring) after the homogeneous run ``result`` (a RunResult).

    ``search``: settings replacing :data:`RUN_SEARCH` (plus ``near``: the window of coring counts, ``None``
    searches every count; ``scout_segments``: segments per sample of the scouting reading, at most the run's
    map-fidelity segments; :attr:`MixedRun.settings` records the number used).  ``fidelity``: run map fidelity (when the run did and the mission allows it).
    """
    from rovsim.planning.mixed import composition_plan, design_mixed_team
    from rovsim.runtime.seeds import team_seed
    from rovsim.study.simulate import simulate_plan

    settings = dict(RUN_SEARCH, near=NEAR)
    settings.update(search or {})
    near = settings.pop("near")
    scout_segments = settings.pop("scout_segments", RUN_SCOUT_SEGMENTS)
    settings["scout_segments"] = scout_segments  # replaced by the number used when the scouting reading runs
    n_sc_used = None
    seconds, notes = {}, []
    home = _homogeneous(result)
    around = home.get("team") if near is not None else None
    searches = {}
    t0 = time.perf_counter()
    kinds = [("all", False)]
    if any(not t.can(TASK_CAPABILITY) and t.count_max >= 1 for t in mission.team_types):
        kinds.append(("with_scout", True))
    for key, need in kinds:
        try:
            types = narrowed_types(mission.team_types, around, near if near is not None else 0, need)
        except ValueError as exc:
            notes.append(f"mixed search {key}: {exc}")
            continue
        searches[key] = design_mixed_team(mission.replace(team_types=types), seed=options.seed,
                                          **{k: v for k, v in settings.items() if k != "scout_segments"})
    seconds["search"] = time.perf_counter() - t0
    chosen = []
    for key, label in (("all", "best"), ("with_scout", "best_with_scout")):
        s = searches.get(key)
        if s is None or s.best is None:
            if s is not None:
                notes.append(f"mixed search {key}: no feasible composition")
            continue
        if any(c.composition.counts == s.best.counts for c in chosen):
            continue
        chosen.append(_Chosen(label, s.best))
    teams = []
    t0 = time.perf_counter()
    for k, ch in enumerate(chosen):
        plan = composition_plan(mission, ch.composition)
        designs = robot_designs(ch.composition)
        store = None if out is None else out / "sim_mixed" / ch.label
        times, records = simulate_plan(mission, designs[0], plan, replicates=options.replicates,
                                       seed=team_seed(options.seed, MIXED_TEAM_KEY), mode=options.mode,
                                       route=options.route, store=store, executor=executor, progress=show,
                                       designs=designs)
        rel = None
        if mission.reliability.active:
            from rovsim.analysis.reliability import team_reliability

            rel = team_reliability(records, mission.reliability)
        teams.append(MixedTeam(ch.label, ch.composition, plan, designs, CompletionStats.from_records(records),
                               None, rel))
    seconds["simulation"] = time.perf_counter() - t0
    n_seg = options.fidelity_segments
    if fidelity and n_seg > 0 and mission.terrain.slope_mean == 0.0 and teams:
        from rovsim.study.scouting import mixed_fidelity

        t0 = time.perf_counter()
        done = []
        for k, t in enumerate(teams):
            f = mixed_fidelity(mission, t.plan, type_designs(t.composition), segments=n_seg, seed=options.seed,
                               index=k, out=out, executor=executor, replicates=options.replicates)
            done.append(MixedTeam(t.label, t.composition, t.plan, t.designs, t.stats, f, t.reliability))
        teams = done
        seconds["map_fidelity"] = time.perf_counter() - t0
        # the scouting reading: corers with a sensing radius except on scouted ground (rovsim.study.scouting)
        from rovsim.study.scouting import homogeneous_sensing, scouted_reading

        t0 = time.perf_counter()
        n_sc = n_sc_used = min(int(scout_segments), n_seg)
        r0 = home.get("team")
        if r0 is not None and r0 in result.teams:
            tr = result.teams[r0]
            home["sensing_no_scout"] = homogeneous_sensing(mission, tr.plan, tr.design.design, segments=n_sc,
                                                           seed=options.seed, key=0, executor=executor)
        done = []
        for k, t in enumerate(teams):
            sc = scouted_reading(mission, t.plan, type_designs(t.composition), segments=n_sc, seed=options.seed,
                                 key=k + 1, executor=executor)
            done.append(MixedTeam(t.label, t.composition, t.plan, t.designs, t.stats,
                                  dataclasses.replace(t.fidelity, scouted=sc), t.reliability))
        teams = done
        seconds["scouting"] = time.perf_counter() - t0
    comparison = {}
    m0, source = home.get("mean_s"), home.get("source")
    sens0 = home.get("sensing_no_scout") or {}
    for t in teams:
        sc = None if t.fidelity is None else t.fidelity.scouted
        s0 = sens0.get("mean_s")
        if sc is not None and _defined(s0) and _defined(sc["mean_s"]):
            comparison[t.label + "_scouting"] = _entry(sc["mean_s"], sc["ci95_s"], s0, sens0["ci95_s"],
                                                       regime="sensing radius except on scouted ground")
        elif sc is not None:
            notes.append(f"{t.label}: no comparison in the scouting regime (no completion time "
                         + ("of the homogeneous team" if not _defined(s0) else "of the mixed team") + ")")
        if m0 is None:
            continue
        # like with like: the mixed team in the regime the homogeneous headline's numbers come from
        if source == "map fidelity":
            if t.fidelity is None:
                notes.append(f"{t.label}: no map fidelity, so no comparison with the homogeneous team's map fidelity")
                continue
            m, ci, p, pci = t.fidelity.mean, t.fidelity.ci95, t.fidelity.p_complete, fidelity_p_complete_ci95(t.fidelity)
        else:
            s = t.stats
            m, ci = s.mean, (s.ci95_low, s.ci95_high)
            p = None if t.reliability is None else t.reliability.p_complete
            pci = None if t.reliability is None else t.reliability.p_complete_ci95()
        if not (_defined(m0) and _defined(m)):
            notes.append(f"{t.label}: no comparison in {source} (no completion time "
                         + ("of the homogeneous team" if not _defined(m0) else "of the mixed team") + ")")
            continue
        extra = {"regime": source}
        if mission.reliability.active and p is not None and "p_complete" in home:
            extra.update(p_complete=p, p_complete_ci95=list(pci), homogeneous_p_complete=home["p_complete"],
                         homogeneous_p_complete_ci95=list(home["p_complete_ci95"]),
                         over="completed missions only")
        comparison[t.label] = _entry(m, ci, m0, home["ci95_s"], **extra)
    if n_sc_used is not None:
        settings["scout_segments"] = n_sc_used
    return MixedRun(searches, around, tuple(teams), home, seconds, dict(settings, near=near), tuple(notes), comparison)


@dataclass(frozen=True)
class _Chosen:
    label: str
    composition: object


def _defined(x) -> bool:
    """True for a finite number (None and NaN: undefined)."""
    return x is not None and math.isfinite(float(x))
