"""The main job: tradespace -> plan each team -> simulate -> compare -> write.

:func:`run_study` does, for one mission:

1. **Tradespace.**  The best design for every team size r (multistart SLSQP,
   :func:`rovsim.optimize.tradespace.run_tradespace`).  Teams default to the mission's
   ``budget.team_sizes``.
2. **Plans.**  For every feasible team, the simulated plan (``planner``,
   default the makespan planner) and the thesis's natural plan (always
   computed and reported), both planned with the team's ESLV
   (:mod:`rovsim.planning.plan`).
3. **Simulation.**  ``replicates`` mission replicates per team through the
   mission executor (:mod:`rovsim.sim.mission.executor`) on the parallel layer
   (:func:`rovsim.runtime.parallel.run_replicates`), each read back as a
   typed record (:class:`rovsim.analysis.record.ReplicateRecord`).  Team r's replicate i uses the
   stream ``SeedSequence(seed, spawn_key=(r, i))``, so teams are
   independent of each other and any team can be rerun alone.  With an
   output directory every replicate is stored at once in
   ``DIR/sim/team_XX`` (:mod:`rovsim.runtime.store`); ``resume=True`` continues an
   interrupted run without redoing finished replicates.
4. **Map fidelity** (the headline; :mod:`rovsim.study.fidelity_runs`).  For every
   feasible team, certified map-mode segments of the site spacing composed
   into missions of its plan: mean completion time with a 95 % CI,
   P(complete) and the verdict of every segment that did not finish.  The
   recommended team is the fastest with P(complete) >= ``min_complete``
   (:func:`rovsim.analysis.best_team.fidelity_recommendation`).
5. **Comparison.**  (a) the thesis's CESLV estimate, plan-free: the sum of
   the path lengths / CESLV + total sampling time / r (§3.2.3; with the
   plan's own distance as a second reading), and (b) the plan-aware
   estimate max_i(D_i / ESLV + S_i) (:mod:`rovsim.planning.predict`), each against
   (c) the simulated completion time: mean, 95 % confidence interval
   (Student t), 5th and 95th percentiles (:mod:`rovsim.analysis`).
6. **Writing.**  :func:`rovsim.report.run.write_report`: ``summary.md``,
   ``run.json`` (the tradespace JSON schema plus a ``simulation`` block per
   team, :mod:`rovsim.study.results`), ``run.csv``, ``tradespace.json``, and
   the figures.  ``run.json`` is written again once the report's own wall
   time is known, so the file and the returned :class:`RunResult` agree.

Units: lengths m, times s, speeds m/s.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from pathlib import Path

from rovsim.analysis.best_team import best_simulated_team, ceslv_best_team, fidelity_recommendation, most_reliable_team
from rovsim.analysis.completion import CompletionStats
from rovsim.analysis.reliability import team_reliability
from rovsim.io.mission import Mission
from rovsim.planning.predict import plan_estimate, predict
from rovsim.runtime.progress import progress_bar, progress_enabled
from rovsim.runtime.seeds import team_seed
from rovsim.study.illustration import map_illustration, map_window_data
from rovsim.study.optimise import optimise
from rovsim.study.options import RunError, RunOptions
from rovsim.study.results import RunResult, TeamResult
from rovsim.study.simulate import plan_team, simulate_plan, team_traversability

__all__ = ["run_study"]


def _say(msg: str, show: bool) -> None:
    if show:
        print(msg, file=sys.stderr, flush=True)


def _check_out(out: Path, resume: bool) -> None:
    sim = out / "sim"
    if out.exists() and not out.is_dir():
        raise RunError(f"--out {out} exists and is not a directory")
    if not resume and sim.is_dir() and any(sim.iterdir()):
        raise RunError(f"{out} already holds a rovsim run ({sim} has simulation results); pass --resume to continue it "
                       "(finished replicates are reused), or choose a new --out directory")


def run_study(mission: Mission, options: RunOptions | None = None, out=None, executor=None, progress: bool = True) -> RunResult:
    """Optimise, plan, simulate and compare every team size (the module docstring lists the steps).

    Parameters
    ----------
    mission : Mission
    options : RunOptions, optional
    out : path, optional
        Output directory: replicates go to ``out/sim/team_XX`` as they finish and
        :func:`rovsim.report.run.write_report` writes the tables and figures.
        None keeps everything in memory (nothing is written).
    executor : rovsim.runtime.parallel.ExecutorOptions, optional
        How replicates run (default: local process pool); ``resume`` continues ``out``.
    progress : bool
        Progress bars and step messages on a terminal.

    Returns
    -------
    RunResult
    """
    from rovsim.runtime import parallel
    from rovsim.runtime.parallel import ExecutorOptions, replicate_seed
    from rovsim.sim.mission.executor import MissionParams, run_mission

    options = RunOptions() if options is None else options
    executor = ExecutorOptions() if executor is None else executor
    if not isinstance(mission, Mission):
        raise RunError(f"mission must be a rovsim.Mission, not {type(mission).__name__}")
    mission = options.planner_mission(mission)  # --corridor, --max-corridor, --on-blocked act through [planner]
    show = progress and progress_enabled(not executor.progress)
    out = None if out is None else Path(out)
    if out is not None:
        _check_out(out, executor.resume)
    elif executor.resume:
        raise RunError("resume needs an output directory (--out DIR) to resume from")
    teams = options.teams if options.teams is not None else tuple(mission.budget.team_sizes)
    seconds = {}

    t0 = time.perf_counter()
    _say(f"[1/3] optimising the tradespace: teams {teams[0]}..{teams[-1]} ({len(teams)} sizes), {options.starts} starts each", show)
    # strategy (b) beside the sweep on a second core, unless the run was asked to stay in this process
    ts = optimise(mission, teams, starts=options.starts, seed=options.seed, progress=show,
                  background_b=executor.executor != "serial")
    seconds["tradespace"] = time.perf_counter() - t0
    feasible = [r for r in sorted(ts.teams) if ts.teams[r].feasible]
    if not feasible:
        raise RunError(f"no team size in {list(teams)} has a feasible design; see the blocking constraints in the tradespace")

    t0 = time.perf_counter()
    _say(f"[2/3] planning {len(feasible)} feasible team(s) ({options.planner} and natural plans)", show)
    planned = {}
    for r in feasible:
        td = ts.teams[r]
        planned[r] = plan_team(mission, r, td.eslv, options.planner, options.seed)
    seconds["planning"] = time.perf_counter() - t0

    limits = {}
    if options.traversability == "physics":
        t0 = time.perf_counter()
        _say(f"[2/3] physics crossing limits (pymunk) for {len(feasible)} design(s)", show)
        cache = None if out is None else out / "physics_limits"
        with progress_bar(len(feasible), desc="physics limits", unit="design", quiet=not show) as bar:
            for r in feasible:
                limits[r] = team_traversability(ts.teams[r].design, mission, "physics", cache)
                bar.update(1)
        seconds["physics_limits"] = time.perf_counter() - t0
    else:
        for r in feasible:
            limits[r] = team_traversability(ts.teams[r].design, mission, "analytic")
    if mission.reliability.immobilisation == "physics":  # p(y) from the pymunk crossing model (docs/failures.md)
        from rovsim.physics.immobilisation import with_crossing_failure

        t0 = time.perf_counter()
        _say(f"      crossing-failure tables (pymunk) for {len(feasible)} design(s)", show)
        cache = None if out is None else out / "physics_limits"
        for r in feasible:
            trav, eslv_r = limits[r]
            limits[r] = (with_crossing_failure(ts.teams[r].design, mission, trav, cache), eslv_r)
        seconds["crossing_failure"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    results = {}
    with parallel.executor_session(executor) as ex_opts:
        for k, r in enumerate(feasible):
            td = ts.teams[r]
            plan, natural = planned[r]
            trav, limits_eslv = limits[r]
            _say(f"[3/3] simulating team {r} ({k + 1}/{len(feasible)}): {options.replicates} {options.mode}-mode replicates"
                 + ("" if trav is None or trav.source != "physics" else ", physics limits"), show)
            store = None if out is None else out / "sim" / f"team_{r:02d}"
            times, records = simulate_plan(mission, td.design, plan, replicates=options.replicates,
                                           seed=team_seed(options.seed, r), mode=options.mode, route=options.route,
                                           traversability=trav, store=store, executor=ex_opts, progress=show)
            limits_pred = plan_estimate(plan, limits_eslv).time if limits_eslv > 0 else math.inf
            rel = team_reliability(records, mission.reliability) if mission.reliability.active else None
            results[r] = TeamResult(r, td, plan, natural, predict(plan, td.eslv), plan_estimate(natural, td.eslv),
                                    CompletionStats.from_records(records), times, options.mode,
                                    "legs" if options.mode == "map" else options.route, None if store is None else str(store),
                                    trav, limits_eslv, limits_pred, rel)
    seconds["simulation"] = time.perf_counter() - t0
    # the headline rule: with failures the most reliable team (P(complete)), without them the fastest that always finishes
    best = most_reliable_team(results) if mission.reliability.active else best_simulated_team(results)

    timeline = map_run = map_seed = map_window = None
    notes = []
    comparison = {}
    fidelity = {}
    n_seg = options.fidelity_segments
    if n_seg > 0 and mission.terrain.slope_mean != 0.0:
        notes.append("map fidelity not run: map mode needs terrain.slope_mean = 0; the headline comes from the "
                     f"{options.mode}-mode simulation")
    elif n_seg > 0:
        from rovsim.study.fidelity_runs import run_team_fidelity

        t0 = time.perf_counter()
        _say(f"[map fidelity] {len(feasible)} team(s): up to {n_seg} certified map-mode segments of "
             f"{mission.tasks.site_spacing:g} m each, composed into missions of each team's plan", show)
        with parallel.executor_session(executor) as ex_opts, progress_bar(
                n_seg * len(feasible), desc="map fidelity", unit="segment", quiet=not show) as bar:
            for r in feasible:
                fidelity[r] = run_team_fidelity(mission, results[r], segments=n_seg, seed=options.seed,
                                                min_complete=options.min_complete, out=out, executor=ex_opts, bar=bar)
        seconds["map_fidelity"] = time.perf_counter() - t0
        if mission.reliability.active:  # the missions with failures, every leg drawn from the team's segments
            from rovsim.study.fidelity_failures import run_team_fidelity_failures

            t0 = time.perf_counter()
            _say(f"[map fidelity] failures: {options.replicates} missions with failures per team, legs drawn from "
                 "each team's segments", show)
            with parallel.executor_session(executor) as ex_opts, progress_bar(
                    len(feasible), desc="map fidelity, failures", unit="team", quiet=not show) as bar:
                for r in feasible:
                    ff = run_team_fidelity_failures(mission, results[r], fidelity[r], replicates=options.replicates,
                                                    seed=options.seed, out=out, executor=ex_opts)
                    fidelity[r] = dataclasses.replace(fidelity[r], failures=ff)
                    bar.update(1)
            seconds["map_fidelity_failures"] = time.perf_counter() - t0
    recommendation = fidelity_recommendation(fidelity, options.min_complete) if fidelity else None
    if recommendation is not None and recommendation.team is None:
        lk = recommendation.most_likely
        notes.append(f"no team reaches P(complete) >= {options.min_complete:g} in map fidelity; the most likely to "
                     f"complete is team {lk} (P(complete) {fidelity[lk].p_complete:.3g})")
    if options.mode == "thesis" and options.map_replicates > 0:
        from rovsim.study.map_runs import map_comparison_teams, run_map_comparison

        chosen = map_comparison_teams(ceslv_best_team(ts), best, options.map_teams, results)
        if options.map_teams is not None:
            missing = [r for r in options.map_teams if r not in chosen]
            if missing:
                notes.append(f"map-mode comparison: team(s) {', '.join(map(str, missing))} asked for but not simulated "
                             "(no feasible design or not among --teams)")
        if mission.terrain.slope_mean != 0.0:
            notes.append("map-mode comparison not run: map mode needs terrain.slope_mean = 0")
        elif chosen:
            t0 = time.perf_counter()
            with parallel.executor_session(executor) as ex_opts:
                for k, (r, why) in enumerate(chosen.items()):
                    _say(f"[map] team {r} ({' and '.join(why)}; {k + 1}/{len(chosen)}): {options.map_replicates} map-mode "
                         "replicates of the whole mission (real paths on sampled ground)", show)
                    comparison[r] = run_map_comparison(mission, results[r], why, replicates=options.map_replicates,
                                                       seed=options.seed, out=out, executor=ex_opts, progress=show)
            seconds["map_comparison"] = time.perf_counter() - t0
    if best is None:
        unfinished = {r: results[r].stats for r in results if not results[r].stats.all_finished}
        notes.append("no team finished every replicate (" + "; ".join(
            f"team {r}: {s.n_failed} of {s.n} did not finish ({s.reasons_text()})" for r, s in unfinished.items())
            + f"), so there is no {options.mode}-mode simulated best team")
    # the figures show the team the run leads with: the map-fidelity recommendation, else the simulated best
    shown = recommendation.team if recommendation is not None and recommendation.team is not None else best
    if options.figures and shown is not None:
        t0 = time.perf_counter()
        b = results[shown]
        child = replicate_seed(team_seed(options.seed, shown), 0)
        _say(f"illustrations: one leg-by-leg replicate of team {shown}, and a map-mode replicate of its first "
             f"{options.map_window:g} m (at most {options.map_seconds:g} s)", show)
        timeline = run_mission(MissionParams(b.plan, b.design.design, mission, mode=options.mode, route="legs",
                                             traversability=b.traversability), child)
        map_seed = child
        if mission.terrain.slope_mean != 0.0:
            notes.append("map figure not made: map mode needs terrain.slope_mean = 0")
        else:
            # an illustration only: the run's numbers do not depend on it, so a failure is reported and the run goes on
            map_run, note = map_illustration(MissionParams(b.plan, b.design.design, mission, mode="map",
                                                           traversability=b.traversability, window=options.map_window),
                                             child, options.map_seconds)
            if note:
                notes.append(note)
                _say(f"warning: {note}", True)
            else:
                map_window = map_window_data(map_run, b, mission, child, options.map_window)
        seconds["illustrations"] = time.perf_counter() - t0
    result = RunResult(mission, options, ts, results, best, seconds, executor.to_dict(), timeline, map_run, map_seed, tuple(notes),
                       comparison, map_window, fidelity, recommendation)
    if mission.team_types:  # a mission with robot types: the best composition beside the homogeneous teams
        from rovsim.study.mixed_run import run_mixed

        t0 = time.perf_counter()
        _say("[mixed] searching the compositions of the robot types (design_mixed_team at the run's settings), "
             "then simulating the best", show)
        with parallel.executor_session(executor) as ex_opts:
            mixed = run_mixed(mission, result, options, out=out, executor=ex_opts, show=show)
        seconds["mixed"] = time.perf_counter() - t0
        result = dataclasses.replace(result, mixed=mixed, seconds=dict(seconds))
    if out is not None:
        from rovsim.report.run import write_report, write_run_json

        t0 = time.perf_counter()
        write_report(result, out)
        # the report's wall time goes into a new result, and run.json is written again from it: file and object agree
        result = dataclasses.replace(result, seconds=dict(seconds, report=time.perf_counter() - t0))
        write_run_json(result, out)
    return result
