"""The main job's map-mode comparison: real paths on sampled ground beside thesis mode and the predictions.

Thesis mode samples exactly the thesis's assumptions, so it can check the
algebra but never find ESLV wrong.  Map mode drives every leg with the leg
planner (:mod:`rovsim.sim.map.path_planner`) across one sampled terrain map per
replicate, shared by the whole team.  By default the main job runs it for the
team with the highest CESLV (the thesis's pick) and for the simulated best team,
a few replicates each; their completion times are set beside (a), (b) and
thesis mode in ``summary.md``.

Streams: team r's map-mode replicate i is
``SeedSequence(seed, spawn_key=(MAP_STREAM, r, i))``
(:func:`rovsim.runtime.seeds.map_team_seed`), independent of its thesis-mode
replicates.  Replicates are stored in ``OUT/sim_map/team_XX`` as they finish
(``--resume`` reuses them).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rovsim.analysis.completion import CompletionStats
from rovsim.runtime.seeds import MAP_STREAM, map_team_seed
from rovsim.study.simulate import simulate_plan

__all__ = ["MapComparison", "map_comparison_teams", "run_map_comparison", "stored_leg_verdict"]


@dataclass(frozen=True)
class MapComparison:
    """Map-mode replicates of one team, beside its thesis-mode replicates.

    Attributes
    ----------
    team : int
    why : tuple of str
        Why this team was compared: ``"ceslv-best"``, ``"simulated-best"`` or ``"asked"``.
    stats : rovsim.analysis.completion.CompletionStats
        Completion time over the replicates that finished; the others are
        counted with their reason in words their records back ("blocked within
        W = 100 m (certificate: chain of 12 discs)": a certified chain of
        keep-out discs from wall to wall of the corridor; "unresolved": no path
        on the grids tried and no certificate).
    completion_times : ndarray
        Every replicate's completion time [s] (NaN: did not finish; its status is in ``stats``).
    driven_m : ndarray
        Distance every replicate's robots drove in all [m] (finished or not).
    planned_m : float
        The plan's total straight-line distance [m].
    blocked_robots : ndarray of int
        Robots of each replicate that did not finish their work (the record's ``n_failed_robots``,
        with or without failures).
    seconds : float
        Wall time of the team's map-mode replicates [s].
    store : str or None
    wall : dict or None
        The first blocked replicate's certificate as map-figure data
        (:func:`rovsim.study.illustration.map_window_data`, centred on the
        certificate), its blocked robot driven again from the replicate's
        stream; None when no replicate is blocked.
    wall_replicate : int or None
        That replicate's index.
    """

    team: int
    why: tuple
    stats: object
    completion_times: np.ndarray = field(repr=False)
    driven_m: np.ndarray = field(repr=False)
    planned_m: float
    blocked_robots: np.ndarray = field(repr=False)
    seconds: float
    store: str | None = None
    wall: dict | None = field(default=None, repr=False)
    wall_replicate: int | None = None

    @property
    def tortuosity(self) -> float | None:
        """Mean driven / planned distance over the finished replicates (None when none finished)."""
        ok = np.isfinite(self.completion_times)
        if not ok.any() or self.planned_m <= 0:
            return None
        return float(np.mean(self.driven_m[ok]) / self.planned_m)

    def to_dict(self) -> dict:
        return {"team": self.team, "why": list(self.why), "mode": "map", "replicates": int(self.completion_times.size),
                "completion_time_s": self.stats.to_dict(), "driven_distance_m": [float(x) for x in self.driven_m],
                "planned_distance_m": self.planned_m, "tortuosity": self.tortuosity,
                "robots_not_finished": [int(x) for x in self.blocked_robots], "seconds": self.seconds,
                "store": self.store, "seed_streams": "team r, replicate i: SeedSequence(seed, spawn_key=(MAP_STREAM, r, i)), "
                                                     f"MAP_STREAM = {MAP_STREAM}"}


def map_comparison_teams(ceslv_best, simulated_best, asked, simulated) -> dict:
    """Team -> reasons it is compared: ``asked`` (a tuple, or None for the CESLV-best and simulated-best teams).

    Only teams in ``simulated`` (those with a feasible design and a plan) can be compared.
    """
    out = {}
    if asked is not None:
        for r in asked:
            if r in simulated:
                out.setdefault(int(r), []).append("asked")
        return {r: tuple(w) for r, w in sorted(out.items())}
    for r, why in ((ceslv_best, "ceslv-best"), (simulated_best, "simulated-best")):
        if r is not None and r in simulated:
            out.setdefault(int(r), []).append(why)
    return {r: tuple(w) for r, w in sorted(out.items())}


def run_map_comparison(mission, team_result, why, *, replicates: int, seed: int, out=None, executor=None,
                       progress: bool = True) -> MapComparison:
    """Run ``replicates`` map-mode missions of ``team_result``'s plan and design.

    Parameters
    ----------
    mission : Mission
        Its terrain must have ``slope_mean`` = 0 (map mode's isotropic slope field).
    team_result : rovsim.study.results.TeamResult
        The team's design, plan and crossing limits (as simulated in thesis mode).
    why : tuple of str
    replicates : int
    seed : int
        The run's root seed.
    out : path or None
        Run directory: replicates go to ``out/sim_map/team_XX``.
    executor : rovsim.runtime.parallel.ExecutorOptions or None
    progress : bool
    """
    r = team_result.team
    store = None if out is None else Path(out) / "sim_map" / f"team_{r:02d}"
    t0 = time.perf_counter()
    times, records = simulate_plan(mission, team_result.design.design, team_result.plan, replicates=replicates,
                                   seed=map_team_seed(seed, r), mode="map", traversability=team_result.traversability,
                                   store=store, executor=executor, progress=progress)
    seconds = time.perf_counter() - t0
    stats = CompletionStats.from_records(records)
    driven = np.array([rec.driven_distance for rec in records], float)
    blocked = np.array([rec.n_failed_robots for rec in records], int)
    wall, wall_i = _wall(mission, team_result, records, map_team_seed(seed, r))
    return MapComparison(r, tuple(why), stats, np.asarray(times, float), driven, float(team_result.plan.total_distance),
                         blocked, seconds, None if store is None else str(store), wall, wall_i)


def _wall(mission, team_result, records, root):
    """Figure data of the first blocked replicate's certificate (its blocked robot driven again), or (None, None).

    The replicate is a pure function of its stream, so driving its blocked robot again
    (:func:`rovsim.sim.mission.executor.mission_part`) gives the same leg and certificate.
    """
    import types

    from rovsim.runtime.parallel import replicate_seed
    from rovsim.sim.mission.executor import MissionParams, certificate_leg, mission_part
    from rovsim.study.illustration import map_window_data

    i = next((k for k, rec in enumerate(records) if rec.status == "blocked" and rec.certificate is not None), None)
    if i is None:
        return None, None
    robot, _ = certificate_leg(records[i].certificate)
    params = MissionParams(team_result.plan, team_result.design.design, mission, mode="map",
                           traversability=team_result.traversability)
    child = replicate_seed(root, i)
    run = mission_part(child, params, robot)
    if run.certificate is None:  # cannot happen for a pure replicate; say so rather than draw something else
        raise RuntimeError(f"team {team_result.team}, replicate {i}: robot {robot} driven again is not blocked")
    # a window of 1 cm: the figure holds the certificate's ground, not the routes
    return map_window_data(types.SimpleNamespace(robots=(run,)), team_result, mission, child, 0.01), i


def stored_leg_verdict(params, root, replicate: int, certificate: int, *, failures: bool = False) -> dict:
    """The full certificate of a stored blocked replicate, computed again from its stream.

    ``root`` is the team's root stream (``map_team_seed(seed, r)`` for the map
    comparison's ``sim_map/team_XX``, ``team_seed(seed, r)`` for ``sim/team_XX``),
    ``replicate`` the row's index and ``certificate`` its ``certificate``
    reference (``robot * 2**20 + leg``).  The replicate is a pure function of
    its child stream and ``params`` (a :class:`rovsim.sim.mission.executor.MissionParams`
    as simulated), so the blocked robot is driven again
    (:func:`rovsim.sim.mission.executor.blocked_leg_verdict`; with failures the
    whole replicate, :func:`rovsim.sim.mission.failures.failure_leg_verdict`).
    Returns the leg verdict: ``certificate`` (discs, keep-out radii, cells,
    chain), ``words``, ``corridor_m``, ``start_m``/``goal_m``, ``leg``.
    """
    from rovsim.runtime.parallel import replicate_seed

    child = replicate_seed(root, int(replicate))
    if failures:
        from rovsim.sim.mission.failures import failure_leg_verdict

        return failure_leg_verdict(child, params, certificate)
    from rovsim.sim.mission.executor import blocked_leg_verdict

    return blocked_leg_verdict(child, params, certificate)
