"""The best-team rules.

* :func:`ceslv_best_team`: the thesis's pick, the feasible team with the highest CESLV;
* :func:`best_simulated_team`: the lowest mean simulated completion time among
  the teams whose every replicate finished (:data:`BEST_SIMULATED_RULE`);
* :func:`fidelity_recommendation`: the run's headline, the fastest team in map
  fidelity among those with P(complete) >= min_complete (:data:`RECOMMENDATION_RULE`);
* with failures, :func:`best_teams` (the best team under each objective of
  :data:`OBJECTIVES`) and :func:`most_reliable_team` (the run's headline team).

Units: times [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["BEST_SIMULATED_RULE", "OBJECTIVES", "ceslv_best_team", "best_simulated_team", "best_teams",
           "most_reliable_team", "run_reliability_dict", "RECOMMENDATION_RULE", "Recommendation",
           "fidelity_recommendation"]

#: Objectives of :func:`best_teams`: key -> (description, higher is better).
OBJECTIVES = {
    "time_completed": ("lowest mean completion time among completed missions", False),
    "p_complete": ("highest P(mission completes)", True),
    "p_complete_by_deadline": ("highest P(complete by the deadline)", True),
    "samples_by_deadline": ("most samples expected by the deadline", True),
}


#: How the simulated best team is chosen (written into run.json next to it).
BEST_SIMULATED_RULE = ("lowest mean simulated completion time among the teams whose every replicate finished; "
                       "teams with unfinished replicates are never the best")


def ceslv_best_team(tradespace) -> int | None:
    """The feasible team of ``tradespace`` (:class:`rovsim.study.optimise.OptimisedTeams`) with the highest CESLV (smaller team on a tie)."""
    feas = [t for t in tradespace.teams.values() if t.feasible]
    return max(feas, key=lambda t: (t.ceslv, -t.team)).team if feas else None


def best_simulated_team(teams: dict):
    """The team with the lowest mean simulated completion time among those whose every replicate finished.

    ``teams`` maps team size -> :class:`rovsim.study.results.TeamResult`.  Returns None when no
    team finished all its replicates (ties go to the smaller team).
    """
    ok = [r for r, t in teams.items() if t.stats.all_finished and math.isfinite(t.stats.mean)]
    return min(ok, key=lambda r: (teams[r].stats.mean, r)) if ok else None


def best_teams(results) -> dict:
    """Best team size under each objective of :data:`OBJECTIVES`: key -> dict(team, value, se, runner_up, ...).

    ``results``: team size -> :class:`rovsim.study.results.TeamResult` (with ``reliability``) or -> TeamReliability.
    Objectives whose value is NaN for every team (no deadline, nothing completed) map to None.
    """
    rel = {r: (v.reliability if hasattr(v, "reliability") else v) for r, v in results.items()}
    out = {}
    for key, (_, higher) in OBJECTIVES.items():
        vals = {r: rel[r].objective(key) for r in rel if math.isfinite(rel[r].objective(key)[0])}
        if not vals:
            out[key] = None
            continue
        ranked = sorted(vals, key=lambda r: ((-1 if higher else 1) * vals[r][0], r))
        best = ranked[0]
        entry = {"team": best, "value": vals[best][0], "se": vals[best][1], "runner_up": None,
                 "all_equal": len({vals[r][0] for r in vals}) == 1,
                 "tied_with": [r for r in ranked[1:] if vals[r][0] == vals[best][0]]}
        if len(ranked) > 1:
            r2 = ranked[1]
            d = vals[best][0] - vals[r2][0]
            se = math.hypot(vals[best][1], vals[r2][1]) if all(math.isfinite(v[1]) for v in (vals[best], vals[r2])) else math.nan
            entry.update(runner_up=r2, runner_up_value=vals[r2][0], difference=d, difference_se=se,
                         significant=bool(math.isfinite(se) and se > 0 and abs(d) > 1.96 * se))
        out[key] = entry
    return out


def run_reliability_dict(results) -> dict | None:
    """The top-level ``reliability`` block of ``run.json`` (None without failures).

    ``{"objectives": {key: description}, "higher_is_better": {key: bool}, "best_teams": best_teams(...),
    "deadline_s"}``; ``results``: team size -> TeamResult.
    """
    teams = {r: v for r, v in results.items() if getattr(v, "reliability", None) is not None}
    if not teams:
        return None
    best = best_teams(teams)
    return {"objectives": {k: d for k, (d, _) in OBJECTIVES.items()},
            "higher_is_better": {k: h for k, (_, h) in OBJECTIVES.items()},
            "best_teams": {k: (None if b is None else {kk: (int(v) if kk in ("team", "runner_up") and v is not None else v)
                                                      for kk, v in b.items()}) for k, b in best.items()},
            "deadline_s": float(next(iter(teams.values())).reliability.deadline)}


def most_reliable_team(results) -> int:
    """The run's headline team with failures: highest P(complete by the deadline), or P(complete) without one;
    ties broken by the lower mean completion time among completed missions, then the smaller team."""
    def key(r):
        rel = results[r].reliability
        p = rel.p_by_deadline if rel.deadline > 0 else rel.p_complete
        t = rel.time_mean if math.isfinite(rel.time_mean) else math.inf
        return (-p, t, r)

    return min(results, key=key)


#: How the run's headline team is chosen from map fidelity (written into run.json next to it).
RECOMMENDATION_RULE = ("the fastest team in map fidelity (lowest mean completion time of the missions composed from "
                       "certified map-mode segments) among the teams with P(complete) >= min_complete; when no team "
                       "reaches it, none is recommended and the most likely team (highest P(complete)) is named")


@dataclass(frozen=True)
class Recommendation:
    """The headline answer of a run, from map fidelity (:func:`fidelity_recommendation`).

    Attributes
    ----------
    team : int or None
        The fastest qualifying team; None when no team has P(complete) >= ``min_complete``.
    min_complete : float
        The threshold on P(complete) [-].
    qualifying : tuple of int
        Teams with P(complete) >= ``min_complete`` and a completion time, fastest first.
    runner_up : int or None
        The second-fastest qualifying team.
    margin, margin_low, margin_high : float
        Runner-up mean − recommended mean and its 95 % CI (normal, each team's CI half-width / 1.96 as its
        SE, the two samples independent) [s]; NaN without a runner-up.
    most_likely : int or None
        The team with the highest P(complete) (ties: the faster, then the smaller team): the run's best
        guess when nobody qualifies.
    """

    team: int | None
    min_complete: float
    qualifying: tuple
    runner_up: int | None
    margin: float
    margin_low: float
    margin_high: float
    most_likely: int | None

    @property
    def margin_significant(self) -> bool:
        return bool(math.isfinite(self.margin_low) and self.margin_low > 0)

    def to_dict(self) -> dict:
        return {"source": "map fidelity", "rule": RECOMMENDATION_RULE, "team": self.team,
                "min_complete": self.min_complete, "qualifying": list(self.qualifying), "runner_up": self.runner_up,
                "margin_s": self.margin, "margin_ci95_s": [self.margin_low, self.margin_high],
                "margin_significant": self.margin_significant, "most_likely": self.most_likely}


def _se(lo: float, hi: float) -> float:
    return (hi - lo) / (2 * 1.96) if math.isfinite(lo) and math.isfinite(hi) else math.nan


def fidelity_recommendation(fidelity: dict, min_complete: float) -> Recommendation:
    """The headline team from map fidelity (:data:`RECOMMENDATION_RULE`).

    ``fidelity``: team size -> an object with ``mean`` [s], ``ci95`` (low, high) [s] and ``p_complete`` [-]
    (:class:`rovsim.study.fidelity_runs.TeamFidelity`).  Ties go to the smaller team.
    """
    if not (isinstance(min_complete, (int, float)) and 0.0 <= min_complete <= 1.0):
        raise ValueError(f"min_complete={min_complete!r} must be a probability in [0, 1]")
    ok = sorted((r for r, f in fidelity.items() if math.isfinite(f.mean) and f.p_complete >= min_complete),
                key=lambda r: (fidelity[r].mean, r))
    best = ok[0] if ok else None
    r2 = ok[1] if len(ok) > 1 else None
    d = lo = hi = math.nan
    if r2 is not None:
        a, b = fidelity[best], fidelity[r2]
        d = b.mean - a.mean
        se = math.hypot(_se(*a.ci95), _se(*b.ci95))
        if math.isfinite(se):
            lo, hi = d - 1.96 * se, d + 1.96 * se
    likely = (min(fidelity, key=lambda r: (-fidelity[r].p_complete,
                                           fidelity[r].mean if math.isfinite(fidelity[r].mean) else math.inf, r))
              if fidelity else None)
    return Recommendation(best, float(min_complete), tuple(ok), r2, d, lo, hi, likely)
