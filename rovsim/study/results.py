"""What the main job found, and its file schema: :class:`TeamResult` (one team) and
:class:`RunResult` (the run), with the ``run.json`` (``rovsim.run/1``) and
``run.csv`` forms.

Units: lengths [m], times [s], speeds [m/s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rovsim.analysis.best_team import BEST_SIMULATED_RULE, ceslv_best_team, run_reliability_dict
from rovsim.analysis.comparisons import prediction_errors
from rovsim.analysis.completion import CompletionStats
from rovsim.io.mission import Mission
from rovsim.planning.plan import TeamPlan
from rovsim.planning.predict import PlanEstimate, Predictions
from rovsim.study.optimise import OptimisedTeams
from rovsim.study.options import RunOptions

__all__ = ["RUN_SCHEMA", "TRADESPACE_SCHEMA", "TeamResult", "RunResult"]

RUN_SCHEMA = "rovsim.run/1"
TRADESPACE_SCHEMA = "rovsim.tradespace/1"


@dataclass(frozen=True)
class TeamResult:
    """One team of the run: its design, plans, predictions and simulated completion times.

    Attributes
    ----------
    team : int
    design : rovsim.optimize.design.TeamDesign
    plan : TeamPlan
        The simulated plan.
    natural : TeamPlan
        The thesis's natural plan (§4.2), for comparison.
    predictions : rovsim.planning.predict.Predictions
        (a) with the sum of the path lengths (``ceslv_paths``, the headline)
        and with the plan's distance (``ceslv_plan``), and (b) (``plan``), for ``plan``.
    natural_prediction : rovsim.planning.predict.PlanEstimate
        (b) for the natural plan.
    stats : CompletionStats
        (c), the simulated completion time.
    completion_times : ndarray
        Every replicate's completion time [s] (NaN: did not finish; ``stats`` has why).
    mode, route : str
    store : str or None
        Results directory of the replicates.
    traversability : Traversability or None
        The crossing limits simulated (None: the design's own, analytic).
    limits_eslv : float
        ESLV of the design under the limits simulated (Eq. 3.15 with the
        Table 3.4 classes cut at those limits) [m/s]; equals ``design.eslv``
        for analytic limits.
    limits_prediction : float
        (b) with ``limits_eslv`` instead of the design's ESLV [s].
    """

    team: int
    design: object
    plan: TeamPlan
    natural: TeamPlan
    predictions: Predictions
    natural_prediction: PlanEstimate
    stats: CompletionStats
    completion_times: np.ndarray = field(repr=False)
    mode: str = "thesis"
    route: str = "whole"
    store: str | None = None
    traversability: object = None
    limits_eslv: float = math.nan
    limits_prediction: float = math.nan
    reliability: object = None  #: rovsim.analysis.reliability.TeamReliability when the mission has failures

    @property
    def traversability_source(self) -> str:
        """``"analytic"`` or ``"physics"``."""
        return "analytic" if self.traversability is None else str(self.traversability.source)

    @property
    def eslv(self) -> float:
        return float(self.design.eslv)

    @property
    def ceslv(self) -> float:
        return float(self.design.ceslv)

    def errors(self) -> dict:
        """(prediction - simulated mean) for (a) paths, (a) plan distance and (b): seconds, relative, and in SE
        (:func:`rovsim.analysis.comparisons.prediction_errors`)."""
        return prediction_errors(self.predictions, self.stats)

    def simulation_dict(self) -> dict:
        """The ``simulation`` block of this team's entry in ``run.json``."""
        p = self.predictions
        return {
            "mode": self.mode,
            "route": self.route,
            "replicates": self.stats.n,
            "completion_time_s": self.stats.to_dict(),
            "prediction_ceslv_s": p.ceslv_paths.time,
            "prediction_ceslv_plan_distance_s": p.ceslv_plan.time,
            "prediction_plan_s": p.plan.time,
            "planner": self.plan.planner,
            "variant": self.plan.variant,
            "errors": self.errors(),
            "plan": {"total_distance_m": self.plan.total_distance, "max_distance_m": float(self.plan.distances.max()),
                     "critical_robot": p.plan.critical_robot, "robots": [r.to_dict() for r in self.plan.robots]},
            "natural": {"variant": self.natural.variant, "prediction_plan_s": self.natural_prediction.time,
                        "total_distance_m": self.natural.total_distance,
                        "max_distance_m": float(self.natural.distances.max())},
            "store": self.store,
            "traversability": self.traversability_dict(),
            "eslv_simulated_limits_m_s": self.limits_eslv,
            "prediction_plan_simulated_limits_s": self.limits_prediction,
            "reliability": None if self.reliability is None else self.reliability.to_dict(),
        }

    def traversability_dict(self) -> dict:
        from rovsim.sim.traversability import Traversability

        t = self.traversability if self.traversability is not None else Traversability.analytic(self.design.design)
        return t.to_dict()

    def row(self) -> dict:
        """One flat row of ``run.csv`` (SI)."""
        p, s, e = self.predictions, self.stats, self.errors()
        return {
            "team": self.team, "ceslv_m_s": self.ceslv, "eslv_m_s": self.eslv, "planner": self.plan.planner,
            "variant": self.plan.variant, "total_distance_m": self.plan.total_distance,
            "max_robot_distance_m": float(self.plan.distances.max()),
            "prediction_ceslv_s": p.ceslv_paths.time, "prediction_ceslv_plan_distance_s": p.ceslv_plan.time,
            "prediction_plan_s": p.plan.time, "natural_variant": self.natural.variant,
            "natural_prediction_plan_s": self.natural_prediction.time, "replicates": s.n, "n_failed": s.n_failed,
            "unfinished_reasons": s.reasons_text(),
            "sim_mean_s": s.mean, "sim_ci95_low_s": s.ci95_low, "sim_ci95_high_s": s.ci95_high, "sim_p5_s": s.p5,
            "sim_p95_s": s.p95, "sim_std_s": s.std, "sim_se_s": s.se,
            "error_ceslv_rel": e["ceslv"]["relative"], "error_ceslv_plan_distance_rel": e["ceslv_plan_distance"]["relative"],
            "error_plan_rel": e["plan"]["relative"], "error_ceslv_z": e["ceslv"]["z"], "error_plan_z": e["plan"]["z"],
            "traversability": self.traversability_source, "eslv_simulated_limits_m_s": self.limits_eslv,
            "prediction_plan_simulated_limits_s": self.limits_prediction,
        }


@dataclass(frozen=True)
class RunResult:
    """Everything :func:`run_study` found.

    Attributes
    ----------
    mission : Mission
    options : RunOptions
    tradespace : OptimisedTeams
    teams : dict
        Team size -> :class:`TeamResult`, for the feasible teams.
    best_team : int or None
        The simulated best team: the lowest mean simulated completion time
        among the teams whose every replicate finished (:func:`rovsim.analysis.best_team.best_simulated_team`; with failures
        :func:`rovsim.analysis.best_team.most_reliable_team`);
        None when no team finished all its replicates.
    seconds : dict
        Wall time of each step [s].
    executor : dict
        The executor options used.
    timeline : MissionRun or None
        One replicate of the simulated best team, leg by leg (the Gantt chart).
    map_run : MissionRun or None
        One map-mode replicate of the best team's first ``map_window`` metres.
    map_seed : SeedSequence or None
        Its stream (:func:`rovsim.sim.mission.executor.replicate_map` rebuilds its ground).
    notes : tuple of str
        Things the reader should know (a figure that could not be made, ...).
    map_comparison : dict
        Team size -> :class:`rovsim.study.map_runs.MapComparison`: the
        map-mode replicates beside the thesis-mode ones (empty when not run).
    map_window : dict or None
        What the map figure draws of ``map_run`` (:func:`rovsim.study.illustration.map_window_data`).
    fidelity : dict
        Team size -> :class:`rovsim.study.fidelity_runs.TeamFidelity`: map fidelity of every feasible team
        (empty when not run).
    recommendation : rovsim.analysis.best_team.Recommendation or None
        The headline, from map fidelity (None when map fidelity was not run).
    mixed : rovsim.study.mixed_run.MixedRun or None
        A mission with ``[[team.types]]``: the best composition(s), simulated (``run.json``'s ``mixed``
        block); None for a mission without types (its ``run.json`` has no ``mixed`` key).
    """

    mission: Mission
    options: RunOptions
    tradespace: OptimisedTeams
    teams: dict
    best_team: int | None
    seconds: dict
    executor: dict
    timeline: object = field(default=None, repr=False)
    map_run: object = field(default=None, repr=False)
    map_seed: object = field(default=None, repr=False)
    notes: tuple = ()
    map_comparison: dict = field(default_factory=dict)
    map_window: dict | None = field(default=None, repr=False)
    fidelity: dict = field(default_factory=dict)
    recommendation: object = None
    mixed: object = None

    @property
    def best_team_ceslv(self) -> int | None:
        """The feasible team with the highest CESLV (the thesis's choice; smaller team on a tie)."""
        return ceslv_best_team(self.tradespace)

    @property
    def any_finished(self) -> bool:
        """True when at least one replicate of one team finished, in the simulation or in map fidelity."""
        return (any(t.stats.defined for t in self.teams.values())
                or any(f.defined for f in self.fidelity.values()))

    def fidelity_dict(self, r: int) -> dict:
        """Team r's ``map_fidelity`` block of ``run.json``: the model's statistics and each prediction's error."""
        return dict(self.fidelity[r].to_dict(), predictions=self.prediction_errors_vs_fidelity(r))

    def prediction_errors_vs_fidelity(self, r) -> dict | None:
        """Thesis mode (c), (a) and (b) of team r against its map-fidelity mean: value [s], error [s], relative."""
        if r is None or r not in self.fidelity or r not in self.teams:
            return None
        m = self.fidelity[r].mean
        t = self.teams[r]
        out = {}
        for key, v in (("thesis_mode", t.stats.mean), ("ceslv", t.predictions.ceslv_paths.time),
                       ("plan", t.predictions.plan.time)):
            ok = math.isfinite(m) and math.isfinite(v) and m > 0
            out[key] = {"value_s": v, "error_s": v - m if ok else math.nan, "relative": (v - m) / m if ok else math.nan}
        return out

    @property
    def headline_team(self) -> int | None:
        """The team the run leads with: the map-fidelity recommendation, else (no map fidelity, or no team reaches
        ``min_complete``) the simulated best team."""
        rec = self.recommendation
        if rec is not None and rec.team is not None:
            return rec.team
        return self.best_team

    def rows(self) -> list:
        """``run.csv`` rows, by team size: the team's row with its map-fidelity columns (NaN when not run)."""
        out = []
        for r in sorted(self.teams):
            row = self.teams[r].row()
            f = self.fidelity.get(r)
            nan = math.nan
            row.update({"fidelity_segments": f.segments.n if f else 0,
                        "fidelity_segments_not_finished": f.segments.n_not_ok if f else 0,
                        "fidelity_mean_s": f.mean if f else nan, "fidelity_ci95_low_s": f.ci95[0] if f else nan,
                        "fidelity_ci95_high_s": f.ci95[1] if f else nan,
                        "fidelity_p_complete": f.p_complete if f else nan,
                        "fidelity_p_complete_low": f.p_complete_ci95[0] if f else nan,
                        "fidelity_p_complete_high": f.p_complete_ci95[1] if f else nan})
            out.append(row)
        return out

    def to_dict(self) -> dict:
        """``run.json``: the tradespace JSON with a ``simulation`` block in every simulated team entry."""
        from rovsim import __version__

        doc = dict(self.tradespace.doc)
        doc["schema"] = RUN_SCHEMA
        doc.setdefault("rovsim_version", __version__)
        doc.setdefault("mission", self.mission.to_dict())
        teams = []
        for entry in doc.get("teams", []):
            entry = dict(entry)
            r = entry.get("team")
            if r in self.teams:
                entry["simulation"] = self.teams[r].simulation_dict()
            if r in self.map_comparison:
                entry["map_simulation"] = self.map_comparison[r].to_dict()
            if r in self.fidelity:
                entry["map_fidelity"] = self.fidelity_dict(r)
            teams.append(entry)
        doc["teams"] = teams
        # Two different answers, named apart: the highest CESLV (the thesis's pick, plan-free) and the lowest
        # simulated mean completion time.  The tradespace's ambiguous "best_team" is not repeated here.
        doc.pop("best_team", None)
        ceslv_best = self.best_team_ceslv
        doc["best_team_ceslv"] = ceslv_best
        doc["best_team_simulated"] = self.best_team
        doc["best_team_simulated_rule"] = BEST_SIMULATED_RULE
        doc["unfinished_teams"] = {str(r): {"n_unfinished": t.stats.n_failed, "n": t.stats.n,
                                            "reasons": dict(t.stats.reasons)}
                                   for r, t in sorted(self.teams.items()) if not t.stats.all_finished}
        rec = self.recommendation
        doc["recommendation"] = None if rec is None else dict(rec.to_dict(), predictions=self.prediction_errors_vs_fidelity(rec.team))
        doc["best_team_map_fidelity"] = None if rec is None else rec.team
        doc["map_comparison_teams"] = {str(r): list(c.why) for r, c in sorted(self.map_comparison.items())}
        if self.mixed is not None:  # a mission with robot types only
            doc["mixed"] = self.mixed.to_dict()
        reliability = run_reliability_dict(self.teams)  # None unless the teams were simulated with failures
        if reliability is not None:
            doc["reliability"] = reliability
        doc["run"] = {"options": self.options.to_dict(), "executor": self.executor, "best_team_simulated": self.best_team,
                      "seconds": dict(self.seconds), "notes": list(self.notes),
                      "seed_streams": "team r, replicate i: SeedSequence(seed, spawn_key=(r, i))"}
        return doc
