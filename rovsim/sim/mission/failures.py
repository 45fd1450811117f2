"""The mission executor with robot failures, immobilisation and re-planning.

:func:`run_mission_failures` drives a :class:`rovsim.planning.tasks.TeamPlan` like
:func:`rovsim.sim.mission.executor.run_mission` (same modes, routes, terrain and
streams) and adds the failure model of the mission's ``[reliability]``
section (:mod:`rovsim.sim.mission.failure_model`):

* every robot carries three clocks (operating time and distance to a
  component failure, operating time to the partial failure) and every
  traverse may hold an immobilising crossing;
* a robot that fails stops where it is.  The samples it took are kept; a
  stop it was sampling keeps the samples finished; its unvisited stops go
  back into the pool;
* with ``replanning = true`` the pool is shared at once among the surviving
  robots by :func:`rovsim.planning.replan.replan_orphans` (makespan criterion, each
  survivor's tail appended to its own route, planned with the design's ESLV;
  halved for a robot running at half speed), and the appended legs are
  driven like any other; with ``replanning = false`` (the baseline) those
  samples are lost.  Every record carries both: the baseline is what the
  robots' own routes give (``nr_*`` columns), because appending never changes
  a survivor's own route;
* a traverse that diverges (thesis mode, K_m >= 1) or is blocked (map mode)
  stops its robot at the start of that leg, like an immobilisation;
* the mission completes when every sample is taken.  An incomplete mission
  records the samples taken, which are missing and when its last robot
  stopped; it has no completion time (NaN), never ``inf`` or 0.

Inside a traverse the robot's progress in time and distance is taken as
uniform (each leg of a ``route="whole"`` traverse gets the share ℓ_k / D of
its time and driven distance, as in the thesis's renewal process, where the
expected time per metre is the same everywhere, Eq. D.12).

Random streams (extending the replicate's ``child`` spawn key, as the
executor does; keys 0-2 are the executor's and are used unchanged):

* ``child + (3, j)``: robot j's failure draws (three clocks, then the
  driven distance to its first immobilising crossing, used in thesis mode;
  in map mode one immobilisation draw per traverse follows, in driving
  order), so switching failures on does not perturb the terrain;
* ``child + (5, e, j)``: robot j's appended route after re-planning event e
  (thesis ``route="whole"``); ``child + (6, e, j, k)``: its leg k
  (leg by leg, and map mode's tie breaks);
* ``child + (1, j, c)`` and ``child + (5, e, j, c)``: piece c >= 1 of a whole
  route that is drawn in pieces because a failure clock runs out on it
  (:func:`_drive`);
* ``child + (4, ...)``: map fidelity's ground draws, when the legs come from a
  segment sample instead of a map (:mod:`rovsim.sim.fidelity.legs`; no map
  ``child + (0,)`` is sampled then).

With every rate zero the robots drive exactly the executor's traverses (the
tests check it); ``rovsim run`` then uses the executor itself.

Units: lengths [m], times [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rovsim.planning.tasks import Leg, PlanError, RobotPlan, Stop
from rovsim.planning.replan import Survivor, replan_orphans
from rovsim.runtime.seeds import as_seed_sequence, child as child_key
from rovsim.sim.mission.executor import (NO_CERTIFICATE, ROW_HEAD, VERDICT_COLUMNS, ExecutorError, MissionParams,
                                         certificate_id, certificate_leg, leg_verdict_of, replicate_map, route_legs, row_head,
                                         verdict_columns)
from rovsim.sim.mission.failure_model import CrossingHazard, crossing_hazard, first_immobilisation, sample_lifetimes
from rovsim.sim.traverse import analytic_reference, thesis_replicate, traverse_leg

__all__ = ["CAUSES", "RobotOutcome", "FailureRun", "run_mission_failures", "failure_replicate", "failure_record",
           "failure_record_columns", "failure_status", "failure_leg_verdict"]

#: Why a robot stopped early, and the code in records (0: it did not).
CAUSES = {"none": 0, "component_time": 1, "component_distance": 2, "immobilised": 3, "stuck": 4}


# ----------------------------------------------------------------------------
# Results
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class RobotOutcome:
    """One robot's fate.

    Attributes
    ----------
    robot : int
    cause : str
        A key of :data:`CAUSES` (``"none"``: it finished its work).
    stop_time : float
        When it stopped: its finish, or the failure [s].
    partial_time : float
        When it dropped to half speed [s] (NaN: never).
    samples : int
        Samples it took.
    samples_own : int
        Of those, samples of its original plan (what it takes without re-planning).
    own_cause : str
        Its cause on its original route alone (the no-replanning baseline).
    own_stop_time : float
        Its stop on its original route alone [s].
    driven_distance : float
        Distance driven [m].
    x, y : float
        Where it stopped [m].
    leg_verdict : dict or None
        Map mode, a robot stopped ("stuck") by a leg that is blocked or
        unresolved: what that leg's verdict showed
        (:attr:`rovsim.sim.mission.executor.RobotRun.leg_verdict`; ``leg``
        counts the legs it drove, those appended by re-planning after its own).
        In map fidelity (legs from a segment sample) the deciding segment's
        verdict: ``certificate`` None, with ``segment``, ``ground`` and
        ``verdict_columns`` (:meth:`rovsim.sim.fidelity.legs.FidelityLegs.leg_verdict`).
    """

    robot: int
    cause: str
    stop_time: float
    partial_time: float
    samples: int
    samples_own: int
    own_cause: str
    own_stop_time: float
    driven_distance: float
    x: float
    y: float
    leg_verdict: dict | None = field(default=None, repr=False)

    @property
    def verdict(self) -> str:
        """"blocked" or "unresolved" when a map-mode leg stopped it, else ""."""
        return "" if self.leg_verdict is None else self.leg_verdict["verdict"]

    @property
    def certificate(self) -> dict | None:
        """The full certificate (dict) of the leg that blocked it (None unless blocked)."""
        return None if self.leg_verdict is None else self.leg_verdict.get("certificate")

    @property
    def certificate_id(self) -> int:
        """The reference of that certificate (:func:`rovsim.sim.mission.executor.certificate_id`; -1: none)."""
        if self.verdict != "blocked" or self.certificate is None:
            return NO_CERTIFICATE
        return certificate_id(self.robot, self.leg_verdict["leg"])

    def to_dict(self) -> dict:
        d = {"robot": self.robot, "cause": self.cause, "stop_time_s": self.stop_time, "partial_time_s": self.partial_time,
             "samples": self.samples, "samples_own_route": self.samples_own, "own_route_cause": self.own_cause,
             "own_route_stop_time_s": self.own_stop_time, "driven_distance_m": self.driven_distance, "x_m": self.x,
             "y_m": self.y}
        if self.leg_verdict is not None:
            d["leg_verdict"] = self.leg_verdict
        return d


@dataclass(frozen=True)
class FailureRun:
    """One simulated mission with failures.

    Attributes
    ----------
    complete : bool
        Every required sample was taken.
    completion_time : float
        The last sample (or last surviving robot's finish) [s]; NaN if incomplete.
    end_time : float
        When the last robot stopped working (finished or failed) [s].
    samples_required, samples_taken : int
    missing : dict
        Site label ``"path:index"`` -> samples not taken.
    sample_times : ndarray
        Completion time of every sample taken [s], sorted.
    replans : int
        Re-planning events.
    robots : tuple of RobotOutcome
    baseline_complete : bool
        No re-planning (the robots' own routes only): every sample taken.
    baseline_completion_time : float
        Its completion time [s] (NaN if incomplete).
    baseline_end_time : float
        [s]
    baseline_sample_times : ndarray
        [s], sorted.
    """

    complete: bool
    completion_time: float
    end_time: float
    samples_required: int
    samples_taken: int
    missing: dict
    sample_times: np.ndarray = field(repr=False)
    replans: int = 0
    robots: tuple = ()
    baseline_complete: bool = False
    baseline_completion_time: float = math.nan
    baseline_end_time: float = math.nan
    baseline_sample_times: np.ndarray = field(default=None, repr=False)

    def samples_by(self, deadline: float, baseline: bool = False) -> int:
        """Samples taken by ``deadline`` [s] (with re-planning, or the baseline's)."""
        t = self.baseline_sample_times if baseline else self.sample_times
        return int(np.searchsorted(t, deadline, side="right"))

    def to_dict(self) -> dict:
        return {"schema": "rovsim.failure_run/1", "complete": self.complete, "completion_time_s": self.completion_time,
                "end_time_s": self.end_time, "samples_required": self.samples_required, "samples_taken": self.samples_taken,
                "missing": dict(self.missing), "replans": self.replans, "robots": [r.to_dict() for r in self.robots],
                "no_replanning": {"complete": self.baseline_complete, "completion_time_s": self.baseline_completion_time,
                                  "end_time_s": self.baseline_end_time,
                                  "samples_taken": int(self.baseline_sample_times.size)}}


def failure_status(run: "FailureRun") -> str:
    """The replicate status of ``run`` (:data:`rovsim.sim.mission.executor.STATUS_CODES`).

    ``"ok"`` when every sample was taken; otherwise ``"blocked"`` when a
    robot was stopped by a certified blocked map-mode leg (the replicate
    carries the first such robot's certificate), ``"unresolved"`` when one
    was stopped by an unresolved leg (and none blocked), ``"failed"`` when
    every robot stopped for a cause (none survived to finish its work) and
    ``"incomplete"`` when some survived but samples are missing.
    """
    if run.complete:
        return "ok"
    verdicts = [r.verdict for r in run.robots if r.cause == "stuck"]
    for v in ("blocked", "unresolved"):
        if v in verdicts:
            return v
    return "failed" if run.robots and all(r.cause != "none" for r in run.robots) else "incomplete"


def failure_record_columns(team: int) -> tuple:
    """Names of the scalars of a :func:`failure_replicate` record.

    :data:`rovsim.sim.mission.executor.ROW_HEAD` (``status_code``
    (:func:`failure_status`), ``mission_time_s`` [s] (NaN unless ``ok``),
    ``n_failed_robots`` (robots stopped by a cause), ``driven_distance_m``,
    ``certificate`` (:func:`rovsim.sim.mission.executor.certificate_id`)), then
    :data:`rovsim.sim.mission.executor.VERDICT_COLUMNS`, then ``end_time_s`` [s], ``samples_required``,
    ``samples_taken``, ``samples_missing``, ``samples_by_deadline`` (``-1``
    when the mission sets no deadline), ``complete_by_deadline`` (0/1, ``-1``
    without deadline), ``replans``, ``n_<cause>`` for every cause,
    ``n_partial``, ``first_failure_s`` [s] (NaN: none); the no-replanning
    baseline ``nr_complete``, ``nr_completion_time_s`` (NaN: incomplete),
    ``nr_end_time_s``, ``nr_samples_taken``, ``nr_samples_by_deadline``,
    ``nr_complete_by_deadline``; per robot ``cause.r<j>`` (:data:`CAUSES`)
    and ``stop_s.r<j>`` [s].
    """
    head = ROW_HEAD + VERDICT_COLUMNS + ("end_time_s", "samples_required", "samples_taken", "samples_missing",
                       "samples_by_deadline", "complete_by_deadline", "replans")
    causes = tuple(f"n_{c}" for c in CAUSES if c != "none")
    tail = ("n_partial", "first_failure_s", "nr_complete", "nr_completion_time_s", "nr_end_time_s",
            "nr_samples_taken", "nr_samples_by_deadline", "nr_complete_by_deadline")
    return head + causes + tail + tuple(f"cause.r{j}" for j in range(team)) + tuple(f"stop_s.r{j}" for j in range(team))


# ----------------------------------------------------------------------------
# One robot's timeline
# ----------------------------------------------------------------------------
class _Act:
    """A drive or a sample, with its place on the robot's clocks (mutable, internal)."""

    __slots__ = ("kind", "dur", "dist", "stop", "samples", "not_before", "own", "clock0", "op0", "dist0", "x0", "y0",
                 "x1", "y1", "stuck")

    def __init__(self, kind, dur, dist=0.0, stop=None, *, samples=0, own=True, xy0=(0.0, 0.0), xy1=(0.0, 0.0)):
        self.kind, self.dur, self.dist, self.stop, self.samples, self.own = kind, dur, dist, stop, samples, own
        self.not_before = 0.0
        self.clock0 = self.op0 = self.dist0 = 0.0
        self.x0, self.y0 = xy0
        self.x1, self.y1 = xy1
        self.stuck = False


class _Robot:
    def __init__(self, j, start, life, gen):
        self.j = j
        self.start = start
        self.map_pos = None  # map mode: where the robot stopped last (the next leg starts there); None before its first leg
        self.life = life
        self.gen = gen
        self.acts: list = []
        self.immob = math.inf  # cumulative driven distance of the first immobilising crossing [m]
        self.stuck_op = math.inf  # operating time at which a diverged/blocked traverse stops it [s]
        self.slow_from = math.inf  # operating time of the partial failure (applied) [s]
        self.failed = None  # (cause, clock, op) once failed
        self.cut = False  # True once legs beyond its reach were appended unsampled (see _reach)
        self.n_map_legs = 0  # map mode: legs driven so far (own, then appended), the index of a certificate's leg
        self.stuck_verdict = None  # map mode: the leg verdict of the leg that stopped it (RobotRun.leg_verdict)

    # -- building ------------------------------------------------------------
    def end_xy(self):
        return (self.acts[-1].x1, self.acts[-1].y1) if self.acts else self.start

    def retime(self):
        clock = op = dist = 0.0
        for a in self.acts:
            clock = max(clock, a.not_before)
            a.clock0, a.op0, a.dist0 = clock, op, dist
            clock += a.dur
            op += a.dur
            dist += a.dist

    @property
    def op_end(self) -> float:
        return (self.acts[-1].op0 + self.acts[-1].dur) if self.acts else 0.0

    @property
    def clock_end(self) -> float:
        return (self.acts[-1].clock0 + self.acts[-1].dur) if self.acts else 0.0

    @property
    def dist_end(self) -> float:
        return (self.acts[-1].dist0 + self.acts[-1].dist) if self.acts else 0.0

    # -- clocks ----------------------------------------------------------------
    def op_at_distance(self, x: float) -> float:
        if not math.isfinite(x) or x >= self.dist_end:
            return math.inf
        for a in self.acts:
            if a.kind == "drive" and a.dist > 0.0 and a.dist0 + a.dist > x:
                return a.op0 + a.dur * max(x - a.dist0, 0.0) / a.dist
        return math.inf

    def first_failure(self, limit_op: float | None = None) -> tuple:
        """(op time, cause) of the first total failure before the end of its work, or (inf, "none")."""
        end = self.op_end if limit_op is None else limit_op
        cands = ((self.life.operating, "component_time"), (self.op_at_distance(self.life.distance), "component_distance"),
                 (self.op_at_distance(self.immob), "immobilised"), (self.stuck_op, "stuck"))
        op, cause = min(cands, key=lambda c: c[0])
        return (op, cause) if op < end or (cause == "stuck" and op <= end) else (math.inf, "none")

    def apply_partial(self) -> None:
        """Halve the speed from the partial failure on, if it comes before the end of the work and before a failure."""
        tp = self.life.partial
        if math.isfinite(self.slow_from) or not math.isfinite(tp):
            return
        op_fail, _ = self.first_failure()
        if not (tp < min(op_fail, self.op_end)):
            return
        out = []
        for a in self.acts:
            if a.kind == "drive" and a.op0 + a.dur > tp:
                if a.op0 < tp:  # split: the part before at full speed, the rest at half speed
                    f = (tp - a.op0) / a.dur
                    xm, ym = a.x0 + f * (a.x1 - a.x0), a.y0 + f * (a.y1 - a.y0)
                    first = _Act("drive", tp - a.op0, f * a.dist, None, own=a.own, xy0=(a.x0, a.y0), xy1=(xm, ym))
                    first.not_before = a.not_before
                    rest = _Act("drive", 2.0 * (1.0 - f) * a.dur, (1.0 - f) * a.dist, a.stop, own=a.own, xy0=(xm, ym),
                                xy1=(a.x1, a.y1))
                    rest.stuck = a.stuck
                    out += [first, rest]
                    continue
                a.dur *= 2.0
            out.append(a)
        self.acts = out
        self.slow_from = tp
        # the stuck point moves with the slower driving after tp
        if math.isfinite(self.stuck_op) and self.stuck_op > tp:
            self.stuck_op = tp + 2.0 * (self.stuck_op - tp)
        self.retime()

    def where(self, op: float) -> tuple:
        """(clock time, x, y, index of the activity under way) at operating time ``op``."""
        for i, a in enumerate(self.acts):
            if a.stuck and a.op0 <= op:  # it never gets past a stuck traverse's start
                return a.clock0 + (op - a.op0), a.x0, a.y0, i
            if a.op0 + a.dur > op or i == len(self.acts) - 1:
                f = 0.0 if a.dur <= 0 else min(max((op - a.op0) / a.dur, 0.0), 1.0)
                if a.kind == "drive":
                    return a.clock0 + (op - a.op0), a.x0 + f * (a.x1 - a.x0), a.y0 + f * (a.y1 - a.y0), i
                return a.clock0 + (op - a.op0), a.x0, a.y0, i
        return 0.0, self.start[0], self.start[1], -1

    def samples_until(self, op: float, own_only: bool = False) -> list:
        """[(clock time of each sample finished by operating time ``op``, site key)]."""
        out = []
        for a in self.acts:
            if a.stuck or a.op0 > op:  # nothing after a stuck traverse is reached; acts are in time order
                break
            if a.kind != "sample" or (own_only and not a.own):
                continue
            site = a.stop.site
            st, key = site.sample_time, site.key
            for q in range(a.samples):
                end_op = a.op0 + (q + 1) * st
                if end_op <= op:
                    out.append((a.clock0 + (q + 1) * st, key))
        return out

    def remaining_stops(self, op: float) -> list:
        """Stops (with the samples not yet finished) at or after operating time ``op``."""
        out, beyond = [], False
        for a in self.acts:
            beyond = beyond or a.stuck  # nothing after a stuck traverse is ever reached
            if a.kind != "sample":
                continue
            if beyond:
                out.append(Stop(a.stop.site, a.samples))
                continue
            st = a.stop.site.sample_time
            done = 0 if st <= 0 else int(min(max(math.floor((op - a.op0) / st + 1e-12), 0), a.samples))
            if st <= 0 and a.op0 + a.dur <= op:
                done = a.samples
            if done < a.samples:
                out.append(Stop(a.stop.site, a.samples - done))
        return out


# ----------------------------------------------------------------------------
# Driving
# ----------------------------------------------------------------------------
def _reach(robot: _Robot, speed: float) -> float:
    """Straight-line distance [m] the robot can still cover before a component-failure clock runs out.

    An upper bound, from the clocks alone (drawn before any terrain): the
    distance driven is at least the straight distance, and the operating
    time at least the distance driven over v (``speed``; delays and half
    speed only add).  ``inf`` when neither clock can run out.
    """
    if robot.cut:
        return 0.0
    d = min(robot.life.distance, robot.immob) - robot.dist_end
    o = speed * (robot.life.operating - robot.op_end) if math.isfinite(robot.life.operating) else math.inf
    return max(0.0, min(d, o))


def _split_legs(legs, reach: float, split: bool) -> tuple:
    """(legs within straight distance ``reach``, legs beyond).  A leg across ``reach`` is split there (its
    first part ending with no stop) when ``split``, else kept whole among the near legs."""
    if not math.isfinite(reach):
        return list(legs), []
    near, far, acc = [], [], 0.0
    for leg in legs:
        if acc + leg.length <= reach or (not split and acc < reach):
            near.append(leg)
        elif acc >= reach:
            far.append(leg)
        else:
            f = (reach - acc) / leg.length
            xm, ym = leg.x0 + f * (leg.x1 - leg.x0), leg.y0 + f * (leg.y1 - leg.y0)
            near.append(Leg(leg.x0, leg.y0, xm, ym, reach - acc, None))
            far.append(Leg(xm, ym, leg.x1, leg.y1, leg.length - (reach - acc), leg.stop))
        acc += leg.length
    return near, far


def _expected_reach(robot: _Robot, prior: tuple) -> float:
    """Straight-line distance [m] at which a component-failure clock is *expected* to run out.

    From the robot's own driving so far (its driven distance and operating time per straight metre), or,
    before it has driven, from ``prior`` = (driven distance [m], time [s]) per straight metre of the closed
    form: 1/(1 - K_m) and Eq. (D.12)'s (1 + K_c)/(v (1 - K_m)) (:func:`_prior`).
    """
    straight = op = 0.0
    for a in robot.acts:
        if a.kind == "drive":
            straight += math.hypot(a.x1 - a.x0, a.y1 - a.y0)
            op += a.dur
    if straight > 0.0 and robot.dist_end > 0.0 and op > 0.0:
        per_m, t_per_m = robot.dist_end / straight, op / straight
    else:
        per_m, t_per_m = prior
    if not (per_m > 0.0 and t_per_m > 0.0 and math.isfinite(per_m) and math.isfinite(t_per_m)):
        return math.inf
    d = (min(robot.life.distance, robot.immob) - robot.dist_end) / per_m
    o = (robot.life.operating - robot.op_end) / t_per_m if math.isfinite(robot.life.operating) else math.inf
    return max(0.0, min(d, o))


def _immobilisation_rate(params: MissionParams, hazard: CrossingHazard) -> float:
    """Immobilising crossings per metre driven in thesis mode [1/m]: ρ = N_bc p̄_bump + N_dc p̄_ditch.

    N_bc, N_dc are the crossed bumps and ditches per metre of path (Table 3.4, from Eq. 2.5 with the
    traversal engine's limits).  Thesis mode meets them as a Poisson stream along the distance driven,
    detours included (App. D: every layer of the cascade is exposed to the same statistics), and each
    crossing immobilises with probability p̄ independently of the delay sums; thinning that stream leaves a
    Poisson stream of rate ρ, so the driven distance to the first immobilising crossing is Exp(ρ), drawn
    before any terrain.  0 in map mode, whose crossings are those of the driven path
    (:func:`rovsim.sim.mission.failure_model.first_immobilisation` per traverse).
    """
    if params.mode != "thesis" or not (hazard.bump > 0.0 or hazard.ditch > 0.0):
        return 0.0
    ref = analytic_reference(params.design, params.mission, params.traversability)
    return float(ref.N["bc"] * hazard.bump + ref.N["dc"] * hazard.ditch)


def _prior(params: MissionParams) -> tuple:
    """(driven distance [m], time [s]) per straight metre expected in thesis mode (inf when K_m >= 1)."""
    if params.mode != "thesis":
        return (math.inf, math.inf)
    ref = analytic_reference(params.design, params.mission, params.traversability)
    if not ref.K_m < 1.0:
        return (math.inf, math.inf)
    return (1.0 / (1.0 - ref.K_m), float(ref.time_per_m))  # the cascade's geometric series; Eq. (D.12)


def _append_unreached(robot: _Robot, legs, *, own: bool, not_before, slow_f: float, speed: float) -> None:
    """Append ``legs`` unsampled, at ``speed`` [m/s] with no delays: the robot fails before it gets there, and
    their stops go back into the pool when it does."""
    for leg in legs:
        a = _Act("drive", slow_f * leg.length / speed, leg.length, leg.stop, own=own, xy0=(leg.x0, leg.y0),
                 xy1=(leg.x1, leg.y1))
        if not_before is not None:
            a.not_before, not_before = not_before, None
        robot.acts.append(a)
        if leg.stop is not None:
            robot.acts.append(_Act("sample", leg.stop.sampling_time, 0.0, leg.stop, samples=leg.stop.samples,
                                   own=own, xy0=(leg.x1, leg.y1), xy1=(leg.x1, leg.y1)))
    robot.retime()


def _append(robot: _Robot, legs, results, *, own: bool, not_before, slow_f: float, speed: float) -> bool:
    """Append the drives (and samples) of ``legs`` with their (time, driven, ok); False if a traverse got stuck.
    ``not_before`` (None: none) holds the first drive back until then [s].

    A traverse that got stuck (diverged, or blocked in map mode) stops the robot at the start of its leg
    (``stuck_op``).  Its stop and every later leg are still appended, unsampled (:func:`_append_unreached`),
    so that they go back into the pool when the robot is taken out at that point.
    """
    for k, (leg, (t, d, ok)) in enumerate(zip(legs, results)):
        a = _Act("drive", slow_f * t, d, leg.stop, own=own, xy0=(leg.x0, leg.y0), xy1=(leg.x1, leg.y1))
        if not_before is not None:
            a.not_before, not_before = not_before, None
        if not ok:
            a.stuck, a.dur, a.dist = True, 0.0, 0.0
            robot.acts.append(a)
            if leg.stop is not None:
                robot.acts.append(_Act("sample", leg.stop.sampling_time, 0.0, leg.stop, samples=leg.stop.samples,
                                       own=own, xy0=(leg.x1, leg.y1), xy1=(leg.x1, leg.y1)))
            _append_unreached(robot, legs[k + 1:], own=own, not_before=None, slow_f=slow_f, speed=speed)
            robot.stuck_op = min(robot.stuck_op, a.op0)
            robot.cut = True  # nothing after this point is ever reached: sample no more terrain for it
            return False
        robot.acts.append(a)
        if leg.stop is not None:
            robot.acts.append(_Act("sample", leg.stop.sampling_time, 0.0, leg.stop, samples=leg.stop.samples, own=own,
                                   xy0=(leg.x1, leg.y1), xy1=(leg.x1, leg.y1)))
    robot.retime()
    return True


def _drive(params: MissionParams, legs, robot: _Robot, tmap, *, seeds, hazard: CrossingHazard, own: bool,
           not_before: float, slow: bool, speed: float, prior: tuple = (math.inf, math.inf), leg_source=None) -> None:
    """Traverse ``legs`` (the executor's way), append their drives and samples to ``robot``, draw immobilisation.

    Thesis mode samples terrain only as far as the robot can get (``speed``: the design's v [m/s];
    docs/failures.md, "Sampling only the ground reached"):

    * never beyond its :func:`_reach`, where a failure clock has surely run out (a component clock, or the
      driven distance to its first immobilising crossing, drawn up front: :func:`_immobilisation_rate`);
    * a whole route (one traverse) longer than its reach is drawn in pieces: first up to where a clock is
      expected to run out (:func:`_expected_reach`, from the robot's driving so far or the closed-form
      ``prior``), then up to the reach from there;
    * leg by leg, the leg across the reach is driven whole, so every leg the robot drives is unchanged.

    The legs not sampled are appended at v with no delays, so that their stops go back into the pool when
    the robot fails, which it does before it gets there.  A route within the reach is one traverse, as in
    the executor.

    ``leg_source`` (map mode only; None: the map ``tmap``) gives each leg instead of the leg planner:
    ``leg_source.traverse(leg)`` returns its status, time, driven distance and crossing ``counts``, and
    ``leg_source.leg_verdict(result, k, start, goal)`` what a leg that did not finish showed
    (:class:`rovsim.sim.fidelity.legs.FidelityLegs`).
    """
    slow_f = 2.0 if slow else 1.0
    if math.isfinite(robot.stuck_op):  # it is stuck before any of these legs: none is ever reached
        _append_unreached(robot, list(legs), own=own, not_before=not_before, slow_f=slow_f, speed=speed)
        return
    d_start = robot.dist_end
    if params.mode == "map" or params.route == "legs":
        near, far = _split_legs(legs, _reach(robot, speed) if params.mode == "thesis" else math.inf, split=False)
        results = []  # per leg: (time, driven, ok)
        counts_b = counts_d = 0
        total_driven = 0.0
        for k, leg in enumerate(near):
            seed = seeds(k)
            if leg_source is not None:
                r = leg_source.traverse(leg)
                if r.status != "ok" and robot.stuck_verdict is None:
                    robot.stuck_verdict = leg_source.leg_verdict(r, robot.n_map_legs, (leg.x0, leg.y0), (leg.x1, leg.y1))
                robot.n_map_legs += 1
            elif params.mode == "map":
                start = (leg.x0, leg.y0) if robot.map_pos is None else robot.map_pos
                r = traverse_leg(params.design, params.mission, start, (leg.x1, leg.y1), tmap, params.traversability,
                                 planner=params.planner_options, fixed_start=robot.map_pos is not None)
                if r.status == "ok":
                    robot.map_pos = tuple(r.info["end_xy"])
                elif robot.stuck_verdict is None:
                    robot.stuck_verdict = leg_verdict_of(r, robot.n_map_legs, start, (leg.x1, leg.y1))
                robot.n_map_legs += 1
            elif leg.length > 0.0:
                r = thesis_replicate(params.design, params.mission, leg.length, seed, params.traversability,
                                     max_extra_factor=params.max_extra_factor)
            else:
                r = None
            if r is None:
                results.append((0.0, 0.0, True))
                continue
            counts_b += r.counts["bc"]
            counts_d += r.counts["dc"]
            total_driven += r.distance
            results.append((r.time, r.distance, r.status == "ok"))
            if r.status != "ok":
                break
        ok = _append(robot, near, results, own=own, not_before=not_before, slow_f=slow_f, speed=speed)
        not_before = None if near else not_before
        if params.mode == "map":  # thesis mode drew its immobilisation clock up front (_immobilisation_rate)
            f = first_immobilisation(robot.gen, counts_b, counts_d, hazard)
            if math.isfinite(f):
                robot.immob = min(robot.immob, d_start + f * total_driven)
    else:
        pending, piece, ok = list(legs), 0, True
        while pending and ok:
            reach = _reach(robot, speed)
            # a route on which a clock surely runs out starts with a piece to where it is expected to
            if piece == 0 and reach < sum(leg.length for leg in pending):
                target = min(reach, _expected_reach(robot, prior))
            else:
                target = reach
            near, rest = _split_legs(pending, target, split=True)
            if not near:
                break
            pending = rest
            D = float(sum(leg.length for leg in near))
            if D > 0.0:
                seed = seeds(None) if piece == 0 else child_key(seeds(None), piece)
                r = thesis_replicate(params.design, params.mission, D, seed, params.traversability,
                                     max_extra_factor=params.max_extra_factor)
                results = ([(r.time * leg.length / D, r.distance * leg.length / D, True) for leg in near]
                           if r.status == "ok" else [(0.0, 0.0, False)])
            else:
                results = [(0.0, 0.0, True) for _ in near]
            ok = _append(robot, near, results, own=own, not_before=not_before, slow_f=slow_f, speed=speed)
            not_before = None
            piece += 1
        far = pending
    if far:  # never reached: after a stuck traverse, or beyond the reach
        if ok:
            robot.cut = True
        _append_unreached(robot, far, own=own, not_before=not_before if ok else None, slow_f=slow_f, speed=speed)


def _tail_legs(start, stops) -> tuple:
    return RobotPlan(0, tuple(stops), tuple(start)).legs()


# ----------------------------------------------------------------------------
# The mission
# ----------------------------------------------------------------------------
def _planned_remaining(robot: _Robot, op: float, eslv: float) -> float:
    """Planned time for the robot to finish its work from operating time ``op`` (ESLV for the drives) [s]."""
    t = 0.0
    for a in robot.acts:
        end = a.op0 + a.dur
        if end <= op:
            continue
        f = 1.0 if a.op0 >= op or a.dur <= 0 else (end - op) / a.dur
        if a.kind == "drive":
            L = math.hypot(a.x1 - a.x0, a.y1 - a.y0)
            t += f * L / eslv
        else:
            t += f * a.dur
    return t


def run_mission_failures(params: MissionParams, child, *, replanning: bool | None = None, eslv: float | None = None,
                         leg_source=None) -> FailureRun:
    """Simulate one replicate of ``params`` with the failures of ``params.mission.reliability``.

    Parameters
    ----------
    params : MissionParams
    child : numpy.random.SeedSequence or int
        The replicate's stream (never spawned from).
    replanning : bool, optional
        Override ``reliability.replanning``.
    eslv : float, optional
        The planner's speed for re-planning [m/s]; default the plan's
        ``planned_eslv`` (its first robot's), else the analytic ESLV of the design.
    leg_source : rovsim.sim.fidelity.legs.FidelityLegs, optional
        Map mode: every leg (own routes and appended tails) is taken from this
        replicate's ground draws of a segment sample instead of a map (map
        fidelity, docs/failures.md); no map is sampled.

    Returns
    -------
    FailureRun
    """
    if not isinstance(params, MissionParams):
        raise ExecutorError(f"params must be a rovsim.sim.mission.executor.MissionParams, not {type(params).__name__}")
    child = as_seed_sequence(child, "child")
    rel = params.mission.reliability
    replanning = rel.replanning if replanning is None else bool(replanning)
    if eslv is None:
        eslv = _plan_speed(params)
    n_rob = len(params.plan.robots)
    per = [params.for_robot(j) for j in range(n_rob)]  # a mixed team: each robot's own design
    if params.designs is None:  # a homogeneous team: one design, computed once
        hazards = [crossing_hazard(params.design, params.mission, params.traversability)] * n_rob
    else:
        hazards = [crossing_hazard(p.design, p.mission, p.traversability) for p in per]
    if leg_source is not None:
        if params.mode != "map" or params.window is not None:
            raise ExecutorError(f"a leg source drives map-mode legs of whole routes: mode {params.mode!r} must be "
                                f"'map' and window {params.window!r} None")
        if any(h.bump > 0.0 or h.ditch > 0.0 for h in hazards) and not leg_source.has_crossings:
            raise ExecutorError("immobilisation needs the crossing counts of the legs, and the leg source has none "
                                "(a segment sample without bc, dc: sample the segments again)")
    if params.designs is None:
        speeds = [params.nominal_velocity] * n_rob
        priors = [_prior(params) if params.route == "whole" else (math.inf, math.inf)] * n_rob
        rhos = [_immobilisation_rate(params, hazards[0])] * n_rob if n_rob else []
    else:
        speeds = [p.nominal_velocity for p in per]
        priors = [_prior(p) if params.route == "whole" else (math.inf, math.inf) for p in per]
        rhos = [_immobilisation_rate(p, h) for p, h in zip(per, hazards)]
    capable = [_can_core(params, j) for j in range(len(per))]
    tmap = replicate_map(params, child) if params.mode == "map" and leg_source is None else None
    robots = []
    need = {}
    for j, rp in enumerate(params.plan.robots):
        gen = np.random.default_rng(child_key(child, 3, j))
        rb = _Robot(j, tuple(rp.start), sample_lifetimes(rel, gen), gen)
        e_immob = float(gen.standard_exponential())  # always drawn: the stream stays aligned
        if rhos[j] > 0.0:
            rb.immob = e_immob / rhos[j]  # driven distance to the first immobilising crossing [m]
        legs = route_legs(rp, params.window)
        for leg in legs:
            if leg.stop is not None:
                need[leg.stop.site.key] = need.get(leg.stop.site.key, 0) + leg.stop.samples
        if params.mode == "map" or params.route == "legs":
            seeds = (lambda k, j=j: child_key(child, 2, j, k))
        else:
            seeds = (lambda k, j=j: child_key(child, 1, j))
        _drive(per[j], legs, rb, tmap, seeds=seeds, hazard=hazards[j], own=True, not_before=0.0, slow=False,
               speed=speeds[j], prior=priors[j], leg_source=_robot_source(leg_source, j))
        rb.apply_partial()
        robots.append(rb)

    # the baseline: every robot on its own route (appending never changes it)
    own = []
    for rb in robots:
        op, cause = rb.first_failure()
        stop_op = min(op, rb.op_end)
        clock = rb.where(stop_op)[0] if rb.acts else 0.0
        own.append((cause, clock, rb.samples_until(stop_op, own_only=True)))

    events = 0
    next_failure = {}  # robot -> (clock, robot, op, cause) of its next failure, or None; kept until its work changes
    while True:
        cands = []
        for rb in robots:
            if rb.failed is None:
                if rb.j not in next_failure:
                    op, cause = rb.first_failure()
                    next_failure[rb.j] = (rb.where(op)[0], rb.j, op, cause) if math.isfinite(op) else None
                if next_failure[rb.j] is not None:
                    cands.append(next_failure[rb.j])
        if not cands:
            break
        t_f, j, op_f, cause = min(cands)
        rb = robots[j]
        rb.failed = (cause, t_f, op_f)
        orphans = rb.remaining_stops(op_f)
        survivors = [b for b in robots if b.failed is None and capable[b.j]]  # orphaned samples go to corers only
        if not (replanning and orphans and survivors):
            continue
        surv = []
        for b in survivors:
            op_b = _op_at_clock(b, t_f)
            e_b = eslv if params.designs is None else _robot_eslv(params, b.j)  # a mixed team: each at its own ESLV
            speed = e_b / 2.0 if op_b >= b.slow_from else e_b  # the planner knows of a partial failure once it happened
            x, y = b.end_xy()
            surv.append(Survivor(b.j, x, y, t_f + _planned_remaining(b, op_b, speed), speed))
        try:
            tails = replan_orphans(orphans, surv)
        except PlanError as exc:  # pragma: no cover - survivors are checked above
            raise ExecutorError(f"re-planning failed: {exc}") from None
        for b in survivors:
            stops = tails.get(b.j)
            if not stops:
                continue
            legs = _tail_legs(b.end_xy(), stops)
            if params.mode == "map" or params.route == "legs":
                seeds = (lambda k, e=events, jj=b.j: child_key(child, 6, e, jj, k))
            else:
                seeds = (lambda k, e=events, jj=b.j: child_key(child, 5, e, jj))
            _drive(per[b.j], legs, b, tmap, seeds=seeds, hazard=hazards[b.j], own=False,
                   not_before=max(t_f, b.clock_end), slow=math.isfinite(b.slow_from), speed=speeds[b.j],
                   prior=priors[b.j], leg_source=_robot_source(leg_source, b.j))
            b.apply_partial()
            next_failure.pop(b.j, None)
        events += 1
    return _outcome(robots, own, need, events)


def _op_at_clock(rb: _Robot, t: float) -> float:
    """Operating time of the robot at clock time ``t`` (idle gaps do not count)."""
    for a in rb.acts:
        if a.clock0 + a.dur > t:
            return a.op0 + max(t - a.clock0, 0.0)
    return rb.op_end


def _can_core(params: MissionParams, j: int) -> bool:
    """Whether robot j may take samples (re-planned stops go only to such robots): always in a homogeneous
    team; in a mixed team when its type (``plan.robot_types[j]``, a name of ``mission.team_types``) can core."""
    names = params.plan.robot_types
    if not names:
        return True
    from rovsim.io.team_types import TASK_CAPABILITY

    kinds = {t.name: t for t in params.mission.team_types}
    t = kinds.get(names[j])
    return True if t is None else bool(t.can(TASK_CAPABILITY))


def _robot_eslv(params: MissionParams, j: int) -> float:
    """Robot j's planning speed [m/s]: the plan's ``planned_eslv[j]``, else the analytic ESLV of its design."""
    if len(params.plan.planned_eslv) > j:
        return float(params.plan.planned_eslv[j])
    from rovsim.model.evaluation import evaluate

    return float(evaluate(params.design_of(j), params.mission).eslv)


def _robot_source(leg_source, j: int):
    """The leg source robot j drives from: ``leg_source`` itself, or its ``for_robot(j)`` (a mixed team's
    :class:`rovsim.sim.fidelity.legs.MixedFidelityLegs`: robot j's legs from its own type's sample)."""
    if leg_source is None or not hasattr(leg_source, "for_robot"):
        return leg_source
    return leg_source.for_robot(j)


def _plan_speed(params: MissionParams) -> float:
    if params.plan.planned_eslv:
        return float(params.plan.planned_eslv[0])
    from rovsim.model.evaluation import evaluate

    return float(evaluate(params.design, params.mission).eslv)


def _outcome(robots, own, need: dict, events: int) -> FailureRun:
    """The mission's result from the robots' final timelines; ``need``: site key -> samples required."""
    required = sum(need.values())
    times, keys, outs = [], [], []
    own_times = []
    stops = []
    for rb, (own_cause, own_clock, own_samples) in zip(robots, own):
        if rb.failed is None:
            op, cause, clock = rb.op_end, "none", rb.clock_end
        else:
            cause, clock, op = rb.failed
        taken = rb.samples_until(op)
        times += [t for t, _ in taken]
        keys += [k for _, k in taken]
        own_times += [t for t, _ in own_samples]
        _, x, y, _ = rb.where(op)
        driven = 0.0
        for a in rb.acts:
            if a.kind == "drive":
                driven += a.dist * (1.0 if a.op0 + a.dur <= op else max(op - a.op0, 0.0) / a.dur if a.dur > 0 else 0.0)
        n_own = sum(1 for _ in rb.samples_until(op, own_only=True))
        outs.append(RobotOutcome(rb.j, cause, float(clock), float(rb.where(rb.slow_from)[0]) if math.isfinite(rb.slow_from)
                                 else math.nan, len(taken), n_own, own_cause, float(own_clock), float(driven), float(x), float(y),
                                 rb.stuck_verdict if cause == "stuck" else None))
        stops.append(float(clock))
    got = {}
    for k in keys:
        got[k] = got.get(k, 0) + 1
    missing = {f"{k[0]}:{k[1]}": n - got.get(k, 0) for k, n in sorted(need.items()) if n - got.get(k, 0) > 0}
    over = [k for k in got if got[k] > need.get(k, 0)]
    if over:  # pragma: no cover - an invariant: re-planning hands out each lost sample once
        raise ExecutorError(f"internal error: site(s) {over} sampled more often than required")
    t = np.sort(np.array(times, float))
    ot = np.sort(np.array(own_times, float))
    complete = len(times) == required
    surviving_end = max([o.stop_time for o in outs if o.cause == "none"], default=0.0)
    completion = float(max(t.max() if t.size else 0.0, surviving_end)) if complete else math.nan
    base_complete = len(own_times) == required
    base_end = max([c for _, c, _ in own], default=0.0)
    base_completion = float(max(ot.max() if ot.size else 0.0,
                                max([c for cause, c, _ in own if cause == "none"], default=0.0))) if base_complete else math.nan
    return FailureRun(complete, completion, float(max(stops, default=0.0)), int(required), len(times), missing, t, events,
                      tuple(outs), base_complete, base_completion, float(base_end), ot)


def failure_replicate(child, params: MissionParams) -> dict:
    """The work unit of :func:`rovsim.runtime.parallel.run_replicates` for missions with failures (keys: :func:`failure_record_columns`)."""
    return failure_record(run_mission_failures(params, child), params.mission.reliability.deadline)


def failure_record(run: FailureRun, deadline: float) -> dict:
    """The replicate row of ``run`` (keys: :func:`failure_record_columns`); ``deadline`` [s] (0: none).

    The verdict columns are those of the first robot stopped by a leg of the replicate's status: from its
    leg verdict's certificate, or, for a leg driven from a segment sample (map fidelity), the deciding
    segment's own columns (``leg_verdict["verdict_columns"]``).
    """
    dl = deadline
    status = failure_status(run)
    who = next((r for r in run.robots if r.cause == "stuck" and r.verdict == status), None)
    rec = row_head(status, run.completion_time, sum(r.cause != "none" for r in run.robots),
                   float(sum(r.driven_distance for r in run.robots)), NO_CERTIFICATE if who is None else who.certificate_id)
    lv = None if who is None else who.leg_verdict
    if lv is not None and "verdict_columns" in lv:  # a segment's own columns (None: a sample without them)
        rec.update(dict(lv["verdict_columns"]) if lv["verdict_columns"] is not None else verdict_columns(status, None))
    else:
        rec.update(verdict_columns(status, lv))
    rec.update({
        "end_time_s": run.end_time,
        "samples_required": run.samples_required,
        "samples_taken": run.samples_taken,
        "samples_missing": run.samples_required - run.samples_taken,
        "samples_by_deadline": run.samples_by(dl) if dl > 0 else -1,
        "complete_by_deadline": int(run.complete and run.completion_time <= dl) if dl > 0 else -1,
        "replans": run.replans,
    })
    for c in CAUSES:
        if c != "none":
            rec[f"n_{c}"] = sum(r.cause == c for r in run.robots)
    failures = [r.stop_time for r in run.robots if r.cause != "none"]
    rec["n_partial"] = sum(math.isfinite(r.partial_time) for r in run.robots)
    rec["first_failure_s"] = float(min(failures)) if failures else math.nan
    rec["nr_complete"] = int(run.baseline_complete)
    rec["nr_completion_time_s"] = run.baseline_completion_time
    rec["nr_end_time_s"] = run.baseline_end_time
    rec["nr_samples_taken"] = int(run.baseline_sample_times.size)
    rec["nr_samples_by_deadline"] = run.samples_by(dl, baseline=True) if dl > 0 else -1
    rec["nr_complete_by_deadline"] = int(run.baseline_complete and run.baseline_completion_time <= dl) if dl > 0 else -1
    for r in run.robots:
        rec[f"cause.r{r.robot}"] = CAUSES[r.cause]
    for r in run.robots:
        rec[f"stop_s.r{r.robot}"] = r.stop_time
    return rec


def failure_leg_verdict(child, params: MissionParams, certificate: int) -> dict:
    """The full verdict of a stored blocked replicate's leg (with failures), computed again from its stream.

    With failures the robots are coupled by re-planning, so the whole
    replicate is run again (:func:`run_mission_failures`) and the blocked
    robot's :attr:`RobotOutcome.leg_verdict` returned (its ``certificate``
    holds the discs, cells and radii).

    Raises
    ------
    ExecutorError
        When that robot is not blocked on that leg (another stream or params).
    """
    j, k = certificate_leg(certificate)
    run = run_mission_failures(params, child)
    if not 0 <= j < len(run.robots) or run.robots[j].certificate_id != int(certificate):
        raise ExecutorError(f"certificate {certificate}: robot {j} is not blocked on leg {k} when the replicate is run "
                            "again: this is not the replicate's stream or params")
    return run.robots[j].leg_verdict
