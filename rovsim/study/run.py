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
   (:func:`rovsim.runtime.parallel.run_replicates`).  Team r's replicate i uses the
   stream ``SeedSequence(seed, spawn_key=(r, i))``, so teams are
   independent of each other and any team can be rerun alone.  With an
   output directory every replicate is stored at once in
   ``DIR/sim/team_XX`` (:mod:`rovsim.runtime.store`); ``resume=True`` continues an
   interrupted run without redoing finished replicates.
4. **Comparison.**  (a) the thesis's CESLV estimate, plan-free: the sum of
   the path lengths / CESLV + total sampling time / r (§3.2.3; with the
   plan's own distance as a second reading), and (b) the plan-aware
   estimate max_i(D_i / ESLV + S_i) (:mod:`rovsim.planning.predict`), each against
   (c) the simulated completion time: mean, 95 % confidence interval
   (Student t), 5th and 95th percentiles.
5. **Writing.**  :func:`rovsim.report.run.write_report`: ``summary.md``,
   ``run.json`` (the tradespace JSON schema plus a ``simulation`` block per
   team), ``run.csv``, ``tradespace.json``, and the figures.

Units: lengths m, times s, speeds m/s.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rovsim.io.mission import Mission
from rovsim.errors import RovsimError
from rovsim.planning.plan import TeamPlan, make_plan
from rovsim.planning.predict import PlanEstimate, Predictions, plan_estimate, predict
from rovsim.runtime.progress import progress_bar, progress_enabled
from rovsim.runtime.seeds import planner_seed, team_seed

__all__ = [
    "RUN_SCHEMA",
    "TRADESPACE_SCHEMA",
    "DEFAULT_REPLICATES",
    "RUN_PLANNERS",
    "TRAVERSABILITY_SOURCES",
    "RunError",
    "RunOptions",
    "CompletionStats",
    "completed_stats",
    "OptimisedTeams",
    "TeamResult",
    "RunResult",
    "optimise",
    "plan_team",
    "team_traversability",
    "map_illustration",
    "team_seed",
    "simulate_plan",
    "run_study",
    "best_simulated_team",
    "status_names",
    "BEST_SIMULATED_RULE",
]

RUN_SCHEMA = "rovsim.run/1"
TRADESPACE_SCHEMA = "rovsim.tradespace/1"
#: Replicates per team of ``rovsim run`` (the defaults finish in < 5 min on 2 cores: docs/mission-simulator.md).
DEFAULT_REPLICATES = 100
DEFAULT_MAP_REPLICATES = 5  #: map-mode replicates per compared team (rovsim.study.map_compare)
#: Planners the run can simulate (``explicit`` needs ``[[plans]]`` in the mission for every team).
RUN_PLANNERS = ("makespan", "natural", "explicit")
#: Where the crossing limits come from: the design's own (Table 3.1) or the pymunk side-view model.
TRAVERSABILITY_SOURCES = ("analytic", "physics")


class RunError(RovsimError):
    """Bad options for the main job, or an output directory that cannot be used."""


# ----------------------------------------------------------------------------
# Options and statistics
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class RunOptions:
    """Options of :func:`run_study` (checked when built).

    Attributes
    ----------
    teams : tuple of int or None
        Team sizes; None = the mission's ``budget.team_sizes``.
    replicates : int
        Mission replicates per team (>= 1).
    mode : {"thesis", "map"}
        Executor mode (:mod:`rovsim.sim.mission.executor`).
    planner : {"makespan", "natural", "explicit"}
        The plan that is simulated; the natural plan is always reported too.
    seed : int
        Root seed of the optimizer's starts, the makespan planner and the simulation.
    starts : int
        Multistart SLSQP starts per team size.
    route : {"whole", "legs"}
        Thesis mode: one traverse per robot route (fast) or one per leg.
    figures : bool
        Also make the figures (and their illustration replicates).
    map_window : float
        Length of route each robot drives in the map figure [m].
    traversability : {"analytic", "physics"}
        Crossing limits the simulation uses: the design's own θ_up, θ_dn, h, L
        (the thesis's), or :func:`rovsim.physics.limits.physics_traversability`
        (pymunk side view; the slope limits stay the design's).  Plans and
        predictions (a), (b) always use the design's analytic ESLV; with
        physics limits (b) is also given for the ESLV of the limits simulated.
    map_seconds : float
        Wall-time budget of the map-figure replicate [s]; it runs in a child
        process that is stopped after this long (a design that avoids nearly
        every rock can take far longer), and the figure is then left out with a note.
    map_replicates : int
        Thesis-mode runs: map-mode replicates of the whole mission for each
        compared team (:mod:`rovsim.study.map_compare`); 0 leaves the
        comparison out.  Ignored in map mode (the simulation is map mode).
    map_teams : tuple of int or None
        Teams of the map-mode comparison; None: the team with the highest
        CESLV and the simulated best team.
    """

    teams: tuple | None = None
    replicates: int = DEFAULT_REPLICATES
    mode: str = "thesis"
    planner: str = "makespan"
    seed: int = 0
    starts: int = 16
    route: str = "whole"
    figures: bool = True
    map_window: float = 2.0
    traversability: str = "analytic"
    map_seconds: float = 30.0
    map_replicates: int = DEFAULT_MAP_REPLICATES
    map_teams: tuple | None = None

    def __post_init__(self):
        from rovsim.sim.mission.executor import MODES, ROUTES

        problems = []

        def count(name, lo):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                problems.append(f"{name}={v!r} is not allowed: it must be an integer >= {lo}")

        count("replicates", 1)
        count("starts", 1)
        count("seed", 0)
        count("map_replicates", 0)

        def team_sizes(name):  # None, or a non-empty set of team sizes (stored sorted)
            v = getattr(self, name)
            if v is None:
                return
            sizes = tuple(v)
            if not sizes or any(isinstance(t, bool) or not isinstance(t, (int, np.integer)) or t < 1 for t in sizes):
                problems.append(f"{name}={v!r} is not allowed: team sizes are integers >= 1")
            else:
                object.__setattr__(self, name, tuple(sorted({int(t) for t in sizes})))

        team_sizes("teams")
        team_sizes("map_teams")
        if self.mode not in MODES:
            problems.append(f"mode={self.mode!r} is not allowed; allowed: {', '.join(MODES)}")
        if self.route not in ROUTES:
            problems.append(f"route={self.route!r} is not allowed; allowed: {', '.join(ROUTES)}")
        if self.planner not in RUN_PLANNERS:
            problems.append(f"planner={self.planner!r} is not allowed; allowed: {', '.join(RUN_PLANNERS)}")
        w = self.map_window
        if isinstance(w, bool) or not (isinstance(w, (int, float)) and math.isfinite(w) and w > 0):
            problems.append(f"map_window={w!r} is not allowed: it must be a finite length > 0 [m]")
        if self.traversability not in TRAVERSABILITY_SOURCES:
            problems.append(f"traversability={self.traversability!r} is not allowed; allowed: {', '.join(TRAVERSABILITY_SOURCES)}")
        w = self.map_seconds
        if isinstance(w, bool) or not (isinstance(w, (int, float)) and math.isfinite(w) and w > 0):
            problems.append(f"map_seconds={w!r} is not allowed: it must be a finite time > 0 [s]")
        if problems:
            raise RunError("run options: " + "; ".join(problems))

    def to_dict(self) -> dict:
        return {"teams": None if self.teams is None else list(self.teams), "replicates": self.replicates, "mode": self.mode,
                "planner": self.planner, "seed": self.seed, "starts": self.starts, "route": self.route,
                "figures": self.figures, "map_window_m": self.map_window, "traversability": self.traversability,
                "map_seconds": self.map_seconds, "map_replicates": self.map_replicates,
                "map_teams": None if self.map_teams is None else list(self.map_teams)}


@dataclass(frozen=True)
class CompletionStats:
    """The simulated distribution of the mission completion time (prediction (c)).

    Only replicates that finished enter the statistics; the others are
    counted, with the reason each did not finish.  When no replicate finished
    every statistic is NaN ("undefined"; ``null`` in ``run.json``), never 0
    or an infinite time.

    Attributes
    ----------
    n : int
        Replicates.
    n_failed : int
        Replicates that did not finish (a robot's detour cascade diverged, it
        was blocked, ...); ``n_unfinished`` is the same number.
    mean, std, se : float
        Sample mean, standard deviation (ddof=1) and standard error of the
        finished replicates [s].
    ci95_low, ci95_high : float
        95 % confidence interval of the mean, mean ± t_{0.975, n-1} · se [s]
        (NaN for fewer than two finished replicates).
    p5, p95, minimum, maximum : float
        Percentiles (linear interpolation) and extremes of the finished replicates [s].
    reasons : dict
        Why replicates did not finish: {status: count} (``"diverged"``, ``"blocked"``, ...).
    """

    n: int
    n_failed: int
    mean: float
    std: float
    se: float
    ci95_low: float
    ci95_high: float
    p5: float
    p95: float
    minimum: float
    maximum: float
    reasons: dict = field(default_factory=dict)

    @property
    def n_finished(self) -> int:
        """Replicates that finished."""
        return self.n - self.n_failed

    @property
    def n_unfinished(self) -> int:
        """Replicates that did not finish (= ``n_failed``)."""
        return self.n_failed

    @property
    def all_finished(self) -> bool:
        return self.n_failed == 0

    @property
    def defined(self) -> bool:
        """True when at least one replicate finished (the mean exists)."""
        return self.n_failed < self.n

    def reasons_text(self) -> str:
        """``"3 blocked, 1 diverged"`` ('' when every replicate finished)."""
        return ", ".join(f"{v} {k}" for k, v in sorted(self.reasons.items(), key=lambda kv: (-kv[1], kv[0])))

    @classmethod
    def from_times(cls, times, statuses=None) -> "CompletionStats":
        """Statistics of completion times ``times`` [s] (1-d, at least one).

        ``statuses`` (same length, optional) names why each replicate did not
        finish; a non-finite time with no status counts as ``"not finished"``.
        """
        from scipy import stats

        x = np.asarray(times, dtype=float).ravel()
        if x.size == 0:
            raise RunError("no completion times to summarise (replicates must be >= 1)")
        n = int(x.size)
        st = None if statuses is None else [str(v) for v in statuses]
        if st is not None and len(st) != n:
            raise RunError(f"{len(st)} statuses for {n} completion times")
        done = np.isfinite(x)
        if st is not None:
            done &= np.array([v == "ok" for v in st])
        reasons = {}
        for i in np.flatnonzero(~done):
            why = "not finished" if st is None or st[i] == "ok" else st[i]
            reasons[why] = reasons.get(why, 0) + 1
        f = x[done]
        k = int(f.size)
        nan = math.nan
        if k == 0:
            return cls(n, n, nan, nan, nan, nan, nan, nan, nan, nan, nan, reasons)
        mean = float(f.mean())
        std = float(f.std(ddof=1)) if k > 1 else nan
        se = std / math.sqrt(k) if k > 1 else nan
        half = float(stats.t.ppf(0.975, k - 1)) * se if k > 1 else nan
        p5, p95 = (float(v) for v in np.percentile(f, [5.0, 95.0]))
        return cls(n, n - k, mean, std, se, mean - half, mean + half, p5, p95, float(f.min()), float(f.max()), reasons)

    def to_dict(self) -> dict:
        """The ``completion_time_s`` block of ``run.json`` (mean, ci95_low, ci95_high, p5, p95, ...).

        Statistics are over the finished replicates (``n_finished``); ``null``
        when none finished.  ``unfinished_reasons`` counts the others by reason.
        """
        return {"mean": self.mean, "ci95_low": self.ci95_low, "ci95_high": self.ci95_high, "p5": self.p5, "p95": self.p95,
                "std": self.std, "se": self.se, "min": self.minimum, "max": self.maximum, "n": self.n,
                "n_finished": self.n_finished, "n_failed": self.n_failed, "n_unfinished": self.n_unfinished,
                "unfinished_reasons": dict(self.reasons)}


def status_names(codes) -> list:
    """Replicate status names from the executor's integer ``status_code`` values (:data:`STATUS_CODES`)."""
    from rovsim.sim.mission.executor import STATUS_CODES

    names = {v: k for k, v in STATUS_CODES.items()}
    return [names.get(int(c), f"status {int(c)}") for c in codes]


#: How the simulated best team is chosen (written into run.json next to it).
BEST_SIMULATED_RULE = ("lowest mean simulated completion time among the teams whose every replicate finished; "
                       "teams with unfinished replicates are never the best")


def ceslv_best_team(tradespace) -> int | None:
    """The feasible team of ``tradespace`` (:class:`OptimisedTeams`) with the highest CESLV (smaller team on a tie)."""
    feas = [t for t in tradespace.teams.values() if t.feasible]
    return max(feas, key=lambda t: (t.ceslv, -t.team)).team if feas else None


def best_simulated_team(teams: dict):
    """The team with the lowest mean simulated completion time among those whose every replicate finished.

    ``teams`` maps team size -> :class:`TeamResult`.  Returns None when no
    team finished all its replicates (ties go to the smaller team).
    """
    ok = [r for r, t in teams.items() if t.stats.all_finished and math.isfinite(t.stats.mean)]
    return min(ok, key=lambda r: (teams[r].stats.mean, r)) if ok else None


def completed_stats(times) -> CompletionStats:
    """:class:`CompletionStats` of a mission with failures: NaN times are incomplete missions (reason
    ``"incomplete"``); the statistics are over the completed replicates."""
    x = np.asarray(times, float)
    return CompletionStats.from_times(x, ["ok" if np.isfinite(v) else "incomplete" for v in x])


# ----------------------------------------------------------------------------
# Step 1: the tradespace
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class OptimisedTeams:
    """The optimizer's result for the run: ``teams`` {r: TeamDesign} and its tradespace JSON.

    Attributes
    ----------
    teams : dict
        Team size -> :class:`rovsim.optimize.design.TeamDesign`.
    doc : dict
        The tradespace JSON (schema ``rovsim.tradespace/1``).
    source : object
        The :class:`rovsim.optimize.tradespace.Tradespace` when that module produced it, else None.
    """

    teams: dict
    doc: dict
    source: object = field(default=None, repr=False)

    def write(self, directory) -> None:
        """Write ``DIR/tradespace.json`` (through ``Tradespace.write`` when available)."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        if self.source is not None and callable(getattr(self.source, "write", None)):
            self.source.write(d)
            return
        from rovsim.io.jsonout import dumps

        (d / "tradespace.json").write_text(dumps(self.doc, indent=1) + "\n", encoding="utf-8")


def optimise(mission: Mission, teams, starts: int = 16, seed: int = 0, progress: bool = True,
             background_b: bool = False) -> OptimisedTeams:
    """Best design per team size: :func:`rovsim.optimize.tradespace.run_tradespace`.

    Parameters
    ----------
    mission : Mission
    teams : iterable of int
        Team sizes r >= 1.
    starts : int
        Sobol starts per team size.
    seed : int
        Seed of the starts (same seed, same tradespace).
    progress : bool
        Progress bar on a terminal.
    background_b : bool
        Strategy (b) in a second process, alongside the sweep (same results).
    """
    from rovsim.optimize.tradespace import run_tradespace

    teams = sorted({int(t) for t in teams})
    ts = run_tradespace(mission, teams, starts=starts, seed=seed, progress=progress, background_b=background_b)
    return OptimisedTeams(dict(ts.teams), ts.to_dict(), ts)


# ----------------------------------------------------------------------------
# Steps 2-3: plans and simulation
# ----------------------------------------------------------------------------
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
                  route: str = "whole", traversability=None, store=None, executor=None, progress: bool = True) -> tuple:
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

    Returns
    -------
    completion_times : ndarray (replicates,)
        [s], in replicate order.
    records : list of dict
        :func:`rovsim.sim.mission.executor.mission_replicate` records.
    """
    from rovsim.runtime.parallel import ExecutorOptions, run_replicates
    from rovsim.sim.mission.executor import MissionParams, mission_replicate, mission_split

    opts = executor if executor is not None else ExecutorOptions()
    kw = opts.run_kwargs()
    kw["progress"] = bool(kw["progress"] and progress)
    if store is None:
        kw["resume"] = False
    params = MissionParams(plan, design, mission, mode=mode, traversability=traversability, route=route)
    work, split = mission_replicate, mission_split()  # map mode: one task per robot (the same records)
    if mission.reliability.active:  # failures on: the executor with failures (rovsim.sim.mission.failures); NaN = incomplete
        from rovsim.sim.mission.failures import failure_replicate as work  # robots re-planned together: whole replicates

        split = None
    records = run_replicates(work, params, seed, replicates, store=None if store is None else str(store), split=split, **kw)
    return np.array([r["completion_time_s"] for r in records], float), records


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


def _map_worker(params, child, conn) -> None:  # pragma: no cover - runs in a child process
    try:
        from rovsim.sim.mission.executor import run_mission

        conn.send(("ok", run_mission(params, child, record_tracks=True)))
    except BaseException as exc:  # reported to the parent, which decides
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


def map_illustration(params, child, seconds: float) -> tuple:
    """Run one map-mode replicate (with tracks) in a child process, stopped after ``seconds`` [s].

    Returns ``(MissionRun, None)``, or ``(None, note)`` when it failed or ran
    out of time (the child process is then terminated).  Map mode's cost
    grows steeply with the number of rocks a design must drive round: a
    design with a bump limit of a millimetre avoids nearly all of them.
    """
    from rovsim.runtime.backends import mp_context

    ctx = mp_context()
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_map_worker, args=(params, child, send), daemon=True)
    try:
        proc.start()
    except (RuntimeError, OSError) as exc:  # e.g. a script without an ``if __name__ == "__main__":`` guard
        recv.close()
        send.close()
        return None, f"map figure not made: could not start its child process ({type(exc).__name__}: {str(exc).strip()[:120]})"
    send.close()
    try:
        if recv.poll(seconds):
            kind, value = recv.recv()
        else:
            kind, value = "timeout", None
    except (EOFError, OSError):
        kind, value = "error", "the child process ended without a result"
    finally:
        recv.close()
        if proc.is_alive():
            proc.terminate()
        proc.join(10)
    if kind == "ok":
        return value, None
    if kind == "timeout":
        return None, (f"map figure not made: the map-mode replicate did not finish within {seconds:g} s "
                      "(raise --map-seconds or lower --map-window)")
    return None, f"map figure not made: the map-mode replicate failed with {value}"


# ----------------------------------------------------------------------------
# Results
# ----------------------------------------------------------------------------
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
        Every replicate's completion time [s].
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
    reliability: object = None  #: rovsim.report.reliability.TeamReliability when the mission has failures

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
        """(prediction - simulated mean) for (a) paths, (a) plan distance and (b): seconds, relative, and in SE."""
        out = {}
        m, se = self.stats.mean, self.stats.se
        for key, pred in (("ceslv", self.predictions.ceslv_paths.time), ("ceslv_plan_distance", self.predictions.ceslv_plan.time),
                          ("plan", self.predictions.plan.time)):
            with np.errstate(invalid="ignore", divide="ignore"):
                out[key] = {"error_s": pred - m, "relative": (pred - m) / m if m else math.nan,
                            "z": (pred - m) / se if se and math.isfinite(se) and se > 0 else math.nan}
        return out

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
        among the teams whose every replicate finished (:func:`best_simulated_team`; with failures
        :func:`rovsim.report.reliability.most_reliable_team`);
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
        Team size -> :class:`rovsim.study.map_compare.MapComparison`: the
        map-mode replicates beside the thesis-mode ones (empty when not run).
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

    @property
    def best_team_ceslv(self) -> int | None:
        """The feasible team with the highest CESLV (the thesis's choice; smaller team on a tie)."""
        return ceslv_best_team(self.tradespace)

    @property
    def any_finished(self) -> bool:
        """True when at least one replicate of one team finished."""
        return any(t.stats.defined for t in self.teams.values())

    def rows(self) -> list:
        """``run.csv`` rows, by team size."""
        return [self.teams[r].row() for r in sorted(self.teams)]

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
            teams.append(entry)
        doc["teams"] = teams
        # Two different answers, named apart: the highest CESLV (the thesis's pick, plan-free) and the lowest
        # simulated mean completion time.  The tradespace's ambiguous "best_team" is not repeated here.
        doc.pop("best_team", None)
        ceslv_best = self.best_team_ceslv
        doc["best_team_ceslv"] = ceslv_best
        doc["best_team_simulated"] = self.best_team
        doc["best_team_simulated_rule"] = BEST_SIMULATED_RULE
        doc["unfinished_teams"] = {str(r): {"n_unfinished": t.stats.n_unfinished, "n": t.stats.n,
                                            "reasons": dict(t.stats.reasons)}
                                   for r, t in sorted(self.teams.items()) if not t.stats.all_finished}
        doc["map_comparison_teams"] = {str(r): list(c.why) for r, c in sorted(self.map_comparison.items())}
        if self.mission.reliability.active:
            from rovsim.report.reliability import run_reliability_dict

            doc["reliability"] = run_reliability_dict(self.teams)
        doc["run"] = {"options": self.options.to_dict(), "executor": self.executor, "best_team_simulated": self.best_team,
                      "seconds": dict(self.seconds), "notes": list(self.notes),
                      "seed_streams": "team r, replicate i: SeedSequence(seed, spawn_key=(r, i))"}
        return doc


# ----------------------------------------------------------------------------
# The pipeline
# ----------------------------------------------------------------------------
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
            statuses = None if mission.reliability.active else status_names([rec["status_code"] for rec in records])
            limits_pred = plan_estimate(plan, limits_eslv).time if limits_eslv > 0 else math.inf
            rel = stats = None
            if mission.reliability.active:
                from rovsim.report.reliability import team_reliability

                rel, stats = team_reliability(records, mission.reliability), completed_stats(times)
            results[r] = TeamResult(r, td, plan, natural, predict(plan, td.eslv), plan_estimate(natural, td.eslv),
                                    stats or CompletionStats.from_times(times, statuses), times, options.mode,
                                    "legs" if options.mode == "map" else options.route, None if store is None else str(store),
                                    trav, limits_eslv, limits_pred, rel)
    seconds["simulation"] = time.perf_counter() - t0
    if mission.reliability.active:
        from rovsim.report.reliability import most_reliable_team

        best = most_reliable_team(results)
    else:
        best = best_simulated_team(results)

    timeline = map_run = map_seed = None
    notes = []
    comparison = {}
    if options.mode == "thesis" and options.map_replicates > 0:
        from rovsim.study.map_compare import map_comparison_teams, run_map_comparison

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
            f"team {r}: {s.n_unfinished} of {s.n} did not finish ({s.reasons_text()})" for r, s in unfinished.items())
            + "), so there is no simulated best team and no illustration")
    if options.figures and best is not None:
        t0 = time.perf_counter()
        b = results[best]
        child = replicate_seed(team_seed(options.seed, best), 0)
        _say(f"illustrations: one leg-by-leg replicate of team {best}, and a map-mode replicate of its first "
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
        seconds["illustrations"] = time.perf_counter() - t0
    result = RunResult(mission, options, ts, results, best, seconds, executor.to_dict(), timeline, map_run, map_seed, tuple(notes),
                       comparison)
    if out is not None:
        from rovsim.report.run import write_report

        t0 = time.perf_counter()
        write_report(result, out)
        seconds["report"] = time.perf_counter() - t0
    return result
