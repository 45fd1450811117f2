"""The main job's map-fidelity step: a map-mode completion time, P(complete) and its causes for every team.

Whole map-mode missions cost minutes of CPU each, so the main job answers
"how fast on real paths?" with the leg-level model of
:mod:`rovsim.study.map_fidelity` for EVERY feasible team:

1. ``segments`` independent map-mode segments of the team's design, each a
   leg of the mission's site spacing on its own sampled map with the certified
   leg verdict (ok / blocked with a certificate / unresolved) and the mission's
   ``[planner]`` policy (``on_blocked``, corridors);
2. ``missions`` missions of the team's own plan composed from them, robots on
   the same ground sharing its draw (:func:`~rovsim.study.map_fidelity.compose_missions`).

Sequential sampling (why a team can stop early)
------------------------------------------------
Segments run in batches whose ends double: 2, 4, 8, ... up to ``segments``
(fixed by the count alone, never by the worker count, so the numbers do not
depend on the executor).  After each batch the 95 % upper bound of
P(complete) (the Wilson interval of the not-finished fraction p̂ through
(1 − p)^n, n the plan's distinct ground draws) is computed; once it lies below
``min_complete`` the team cannot reach the threshold at 95 % confidence and
sampling stops: its P(complete) and completion time are reported from the
segments driven, with the reason.  A team whose legs are blocked (team 16 on
Mars: every 400 m leg unresolved within 100 m) so costs two segments instead
of a hundred, each of which widens to 100 m and refines the grid.

Streams: team r's segment i is ``SeedSequence(seed, spawn_key=(SEGMENT_STREAM, r, i))``
and its composition ``(COMPOSE_STREAM, r)`` (:mod:`rovsim.runtime.seeds`).  With an
output directory every segment is stored at once in ``OUT/sim_fidelity/team_XX``
(``--resume`` reuses it).

Units: lengths [m], times [s].
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

from rovsim.analysis.map_fidelity_stats import p_complete_from_segments
from rovsim.runtime.seeds import compose_seed, segment_seed
from rovsim.study.map_fidelity import (ComposedMissions, SegmentParams, SegmentSample, compose_missions, plan_ground,
                                       segment_replicate)

__all__ = ["DEFAULT_MIN_COMPLETE", "DEFAULT_FIDELITY_MISSIONS", "FIRST_BATCH", "batch_ends", "TeamFidelity",
           "run_team_fidelity"]

#: The headline's threshold on P(complete) (``--min-complete``).
DEFAULT_MIN_COMPLETE = 0.95
#: Missions of the plan composed per team (composition is cheap: the segments are the cost).
DEFAULT_FIDELITY_MISSIONS = 2000
#: Segments of the first batch (one per core of a 2-core machine).
FIRST_BATCH = 2


def batch_ends(n: int, first: int = FIRST_BATCH) -> list:
    """Cumulative segment counts after each batch: ``first``, doubling, ending at ``n`` (``[n]`` if n <= first)."""
    ends, k = [], int(first)
    while k < n:
        ends.append(k)
        k *= 2
    ends.append(int(n))
    return ends


@dataclass(frozen=True)
class TeamFidelity:
    """Map fidelity of one team: its segment sample and the missions of its plan composed from it.

    Attributes
    ----------
    team : int
    requested : int
        Segments asked for.
    segments : SegmentSample
        The segments driven (``segments.n`` <= ``requested``).
    composed : ComposedMissions
        The composed missions: ``mean`` with ``ci95_low``/``ci95_high`` (bootstrap over the segments) [s],
        ``p_complete`` ((1 − p̂)^n with its 95 % interval) and ``statuses``.
    stopped : str or None
        Why sampling stopped before ``requested`` (None: every requested segment was driven).
    min_complete : float
        The threshold the stopping rule used [-].
    seconds : float
        Wall time of the team's segments and composition [s].
    store : str or None
        Directory of the stored segments.
    """

    team: int
    requested: int
    segments: SegmentSample
    composed: ComposedMissions = field(repr=False)
    stopped: str | None
    min_complete: float
    seconds: float
    store: str | None = None
    failures: object = None

    @property
    def mean(self) -> float:
        """Mean completion time [s] (NaN if none finished): of the composed missions, or with failures of the
        completed missions with failures."""
        if self.failures is not None:
            return float(self.failures.mean)
        return float(self.composed.mean)

    @property
    def ci95(self) -> tuple:
        """95 % CI of the expected completion time [s] (NaN, NaN when undefined): the bootstrap over the
        segments, or with failures Student t over the completed missions."""
        if self.failures is not None:
            from rovsim.analysis.completion import CompletionStats

            st = CompletionStats.from_records(self.failures.records)
            return float(st.ci95_low), float(st.ci95_high)
        return float(self.composed.ci95_low), float(self.composed.ci95_high)

    @property
    def p_complete(self) -> float:
        """P(complete) [-]: (1 − p̂)^n from the segments, or with failures the fraction of missions with
        failures that completed (robot failures and blocking both count)."""
        if self.failures is not None:
            return float(self.failures.p_complete)
        return float(self.composed.p_complete.p_complete)

    @property
    def p_complete_ci95(self) -> tuple:
        if self.failures is not None:
            lo, hi = self.failures.p_complete_ci95
            return float(lo), float(hi)
        pc = self.composed.p_complete
        return float(pc.p_complete_low), float(pc.p_complete_high)

    @property
    def causes(self):
        """With failures: :class:`rovsim.analysis.reliability.CompletionCauses` (None without)."""
        return None if self.failures is None else self.failures.causes

    @property
    def defined(self) -> bool:
        """True when some composed mission finished (so a completion time exists)."""
        return bool(math.isfinite(self.mean))

    def qualifies(self, min_complete: float) -> bool:
        """P(complete) >= ``min_complete`` and a completion time exists."""
        return self.defined and self.p_complete >= min_complete

    def reasons(self) -> dict:
        """What the segments that did not finish showed: {verdict words: count}."""
        out: dict = {}
        for st, words in zip(self.segments.statuses, self.segments.verdict_words or ("",) * self.segments.n):
            if st != "ok":
                out[words] = out.get(words, 0) + 1
        return out

    def reasons_text(self) -> str:
        c = self.segments.counts
        parts = [f"{c[k]} {k}" for k in ("blocked", "unresolved") if c.get(k)]
        return ", ".join(parts) if parts else "none"

    def to_dict(self) -> dict:
        d = self._blocking_dict()
        if self.failures is None:
            return d
        # with failures the headline numbers are the missions with failures; the composition stays beside them
        lo, hi = self.ci95
        blocking = {k: d[k] for k in ("completion_time_s", "p_complete", "p_complete_ci95", "missions",
                                      "mission_statuses", "p_finished_composed")}
        d.update({"completion_time_s": {"mean": self.mean, "ci95": [lo, hi],
                                        "over": "completed missions with failures (Student t)"},
                  "p_complete": self.p_complete, "p_complete_ci95": list(self.p_complete_ci95),
                  "incomplete_causes": self.failures.causes.to_dict(), "failures": self.failures.to_dict(),
                  "blocking_only": blocking})
        return d

    def _blocking_dict(self) -> dict:
        seg, com = self.segments, self.composed
        pc = com.p_complete
        return {"method": "leg-level model (rovsim.study.map_fidelity): certified map-mode segments composed into "
                          "missions of the team's plan",
                "segment_length_m": seg.length, "segments_requested": self.requested, "segments": seg.n,
                "segment_counts": seg.counts, "segment_eslv_m_s": seg.eslv(), "stopped": self.stopped,
                "min_complete": self.min_complete,
                "completion_time_s": {"mean": com.mean, "ci95": [com.ci95_low, com.ci95_high],
                                      "mc_ci95": [com.mc_ci95_low, com.mc_ci95_high]},
                "p_complete": pc.p_complete, "p_complete_ci95": [pc.p_complete_low, pc.p_complete_high],
                "p_segment_not_finished": pc.p_segment, "p_segment_not_finished_ci95": [pc.p_segment_low, pc.p_segment_high], "p_finished_composed": com.p_finished,
                "missions": com.n, "mission_statuses": {s: com.statuses.count(s) for s in ("ok", "blocked", "unresolved")},
                "n_draws": com.ground.n_draws, "n_path_segments": com.ground.n_path_segments,
                "n_cross_legs": com.ground.n_cross_legs,
                "not_finished_segments": [{"segment": i, "status": s, "verdict": w} for i, (s, w) in enumerate(
                    zip(seg.statuses, seg.verdict_words or ("",) * seg.n)) if s != "ok"],
                "wall_s": self.seconds, "store": self.store}


def _stop_reason(n_bad: int, n: int, n_draws: int, min_complete: float) -> str | None:
    pc = p_complete_from_segments(n_bad, n, n_draws)
    hi = float(pc.p_complete_high)
    if hi < min_complete:
        return (f"stopped after {n} segments: {n_bad} did not finish, so P(complete) <= {hi:.3g} "
                f"(95 % upper bound over the plan's {n_draws} ground draws) < min_complete {min_complete:g}")
    return None


def run_team_fidelity(mission, team_result, *, segments: int, seed, min_complete: float = DEFAULT_MIN_COMPLETE,
                      missions: int = DEFAULT_FIDELITY_MISSIONS, out=None, executor=None, bar=None,
                      early_stop: bool = True) -> TeamFidelity:
    """Map fidelity of one team (module docstring): segments in doubling batches, then the composed missions.

    Parameters
    ----------
    mission : Mission
        With ``terrain.slope_mean = 0`` (map mode) and the ``[planner]`` section the run uses.
    team_result : rovsim.study.results.TeamResult
        The team's design, plan and crossing limits.
    segments : int
        Segments asked for (>= 1).
    seed : int
        The run's root seed (team r's streams are derived from it).
    min_complete : float
        Threshold of the stopping rule.
    missions : int
        Composed missions.
    out : path or None
        Run directory: segments are stored in ``out/sim_fidelity/team_XX``.
    executor : ExecutorOptions or None
    bar : progress bar or None
        Advanced by one per segment driven.
    early_stop : bool
        Apply the stopping rule (False: every requested segment is driven).
    """
    from rovsim.runtime.parallel import ExecutorOptions, run_replicates
    from rovsim.sim.map.path_planner import PlannerOptions

    r = int(team_result.team)
    t0 = time.perf_counter()
    L = float(mission.tasks.site_spacing)
    params = SegmentParams(team_result.design.design, mission, L, PlannerOptions.from_mission(mission),
                           team_result.traversability)
    n_draws = plan_ground(team_result.plan, L).n_draws
    ex = executor if executor is not None else ExecutorOptions()
    kw = ex.run_kwargs()
    kw["progress"] = False
    store = None if out is None else Path(out) / "sim_fidelity" / f"team_{r:02d}"
    root = segment_seed(seed, r)
    rows: list = []
    stopped = None
    done = 0
    for k, end in enumerate(batch_ends(int(segments))):
        if store is not None:
            kw["resume"] = bool(ex.resume) or k > 0
        else:
            kw["resume"] = False
        got = run_replicates(segment_replicate, params, root, end, store=store, first=0 if store is not None else done,
                             **kw)
        rows.extend(got[done:end])
        if bar is not None:
            bar.update(end - done)
        done = end
        if early_stop and end < segments:
            n_bad = sum(int(x["status_code"]) != 0 for x in rows)
            stopped = _stop_reason(n_bad, len(rows), n_draws, min_complete)
            if stopped is not None:
                if bar is not None:
                    bar.update(int(segments) - end)
                break
    sample = SegmentSample.from_rows(rows, L)
    composed = compose_missions(team_result.plan, sample, int(missions), compose_seed(seed, r))
    return TeamFidelity(r, int(segments), sample, composed, stopped, float(min_complete), time.perf_counter() - t0,
                        None if store is None else str(store))

