"""The main job's documented import path: :func:`run_study`, its options and its results.

The code lives in one module per topic: :mod:`rovsim.study.options` (the
options and their checks), :mod:`rovsim.study.optimise` (the tradespace step),
:mod:`rovsim.study.simulate` (plans and simulated replicates),
:mod:`rovsim.study.results` (the results and the ``run.json``/``run.csv``
schema), :mod:`rovsim.study.illustration` (the figures' replicates),
:mod:`rovsim.study.map_runs` (the map-mode comparison) and
:mod:`rovsim.study.main_job` (the pipeline).  The statistics and the best-team
rules are in :mod:`rovsim.analysis`.
"""

from rovsim.analysis.best_team import BEST_SIMULATED_RULE, best_simulated_team, ceslv_best_team
from rovsim.analysis.completion import CompletionStats, status_names
from rovsim.runtime.seeds import team_seed
from rovsim.study.illustration import map_illustration, map_window_data
from rovsim.study.main_job import run_study
from rovsim.study.optimise import OptimisedTeams, optimise
from rovsim.study.options import (DEFAULT_MAP_REPLICATES, DEFAULT_MIN_COMPLETE, DEFAULT_REPLICATES, MAP_MODE_REPLICATES, RUN_PLANNERS, TRAVERSABILITY_SOURCES, RunError,
                                  RunOptions)
from rovsim.study.results import RUN_SCHEMA, TRADESPACE_SCHEMA, RunResult, TeamResult
from rovsim.study.simulate import plan_team, simulate_plan, team_traversability

__all__ = [
    "RUN_SCHEMA",
    "TRADESPACE_SCHEMA",
    "DEFAULT_REPLICATES",
    "DEFAULT_MAP_REPLICATES",
    "DEFAULT_MIN_COMPLETE",
    "MAP_MODE_REPLICATES",
    "RUN_PLANNERS",
    "TRAVERSABILITY_SOURCES",
    "RunError",
    "RunOptions",
    "CompletionStats",
    "OptimisedTeams",
    "TeamResult",
    "RunResult",
    "optimise",
    "plan_team",
    "team_traversability",
    "map_illustration",
    "map_window_data",
    "team_seed",
    "simulate_plan",
    "run_study",
    "best_simulated_team",
    "ceslv_best_team",
    "status_names",
    "BEST_SIMULATED_RULE",
]
