"""The leg-level map-fidelity model: map-mode segment times sampled per design, composed into missions per plan.

A whole map-mode mission replicate (:func:`rovsim.sim.mission.executor.run_mission`
with ``mode="map"``) drives every leg of every robot on one sampled terrain
map: about 2 minutes of one core for the 12-robot Mars plan.  This model
gives a map-fidelity completion time for every team in seconds to minutes:

1. :func:`sample_segments` drives ``n_segments`` independent legs of the
   mission's site spacing (``tasks.site_spacing``, 400 m on Mars) with the
   map-mode leg planner (:func:`rovsim.sim.map.agent.traverse_leg`), each from
   the origin at a uniform random heading on its own fresh map
   (:func:`rovsim.sim.map.agent.map_replicate`), and returns a
   :class:`SegmentSample`: per segment its time, status (``ok`` /
   ``blocked`` / ``unresolved``) and verdict words.  Segment i is replicate i
   of :func:`rovsim.runtime.parallel.run_replicates`: the child ``(i,)`` of the
   root stream, its map ``(i, 0)``, its heading ``(i, 1)``; the same root
   gives the same numbers serially or on a pool.
2. :func:`compose_missions` composes missions of a plan from the sample
   (a bootstrap) and returns :class:`ComposedMissions`: completion time per
   composed mission, its mean with a 95 % CI, and P(complete).

Ground indexing (:func:`plan_ground`)
-------------------------------------
Sites lie on radial paths from the start: site ``(p, k)`` is the k-th site of
path p.  **Ground segment (p, k)** is the stretch of path p between site k−1
and site k; **segment (p, 0)** runs from the start to site 0.  A leg between
two points on the same path (the start lies on every path) covers the
segments between them, in either direction: site a → site b covers
(p, min(a,b)+1) … (p, max(a,b)), and start → site b covers (p, 0) … (p, b);
its straight length must equal the covered segments' lengths (else it is a
cross-country leg).  Each ground segment takes ONE draw per composed mission,
shared by every robot (and every pass, either direction) that drives it:
robots on the same ground meet the same terrain, as in whole-mission map
mode.  A segment of length ℓ_s other than the sampled length ℓ₀ (segment
(p, 0) when ``first_site_distance`` ≠ ``site_spacing``) takes its draw's time
× ℓ_s / ℓ₀.  Direction is not modelled: a segment driven back the other way
takes the same time (the sample is isotropic, so each draw's law is right;
only the correlation of the two directions is taken as perfect).

Cross-country rule
------------------
A leg that is not along one path (between paths, e.g. 306 m between the
first sites of neighbouring paths or 3 km from site 10 of one path to site 9
of the next) gets m = max(1, round(ℓ / ℓ₀)) draws of its own and takes
(ℓ / (m ℓ₀)) × the sum of their times: the time per metre of m random
segment draws, scaled to its length (m draws rather than one so that a 3 km
leg has the spread of 3 km of ground, not of 400 m scaled up).  The draws are
keyed by the unordered pair of the leg's end points, so two robots that
drive the same cross-country leg share them.  The leg does not finish if any
of its draws did not.

Blocking
--------
A draw of a segment that was blocked or unresolved makes every robot that
needs that ground not finish; a composed mission with such a robot has no
completion time (NaN) and the status ``blocked`` (if any needed draw was
blocked) or ``unresolved``.  P(complete) = (1 − p)^n with n the plan's
distinct draws (:attr:`PlanGround.n_draws`) and p̂ = not-ok segments /
sampled, with the Wilson interval of p̂ mapped through it
(:func:`rovsim.analysis.map_fidelity_stats.p_complete_from_segments`).

What the model leaves out (compared with whole missions): a 4.4 km leg is
driven as 11 segments that each end within the site radius of a site (the
whole-mission robot drives through), and the terrain of neighbouring
segments is independent.  ``validation/map_fidelity_vs_missions.py`` measures
the difference.

Random streams: :func:`segment_seed` and :func:`compose_seed` give team r's
roots ``SeedSequence(seed, spawn_key=(SEGMENT_STREAM, r))`` and
``(COMPOSE_STREAM, r)``, independent of the main job's other streams.

Units: lengths [m], times [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rovsim.analysis.map_fidelity_stats import CompleteProbability, p_complete_from_segments, percentile_ci
from rovsim.errors import RovsimError
from rovsim.runtime import seeds
from rovsim.runtime.seeds import COMPOSE_STREAM, SEGMENT_STREAM, compose_seed, segment_seed

__all__ = [
    "SEGMENT_STREAM", "COMPOSE_STREAM", "MapFidelityError", "SegmentParams", "SegmentSample", "PlanGround",
    "ComposedMissions", "segment_seed", "compose_seed", "segment_replicate", "sample_segments", "plan_ground",
    "compose_missions",
]

_STATUS = {"ok": 0, "blocked": 2, "unresolved": 3}  # rovsim.sim.mission.executor.STATUS_CODES of the leg verdicts
_NAMES = {v: k for k, v in _STATUS.items()}
_REL_TOL = 1e-6  # a leg is along a path when its length matches the covered segments to this relative tolerance


class MapFidelityError(RovsimError):
    """Bad input to the map-fidelity model (the message says what is allowed)."""


# ----------------------------------------------------------------------------
# Segments
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class SegmentParams:
    """What one segment replicate needs (picklable, read-only).

    Attributes
    ----------
    design : RobotDesign
    mission : Mission
    length : float
        Straight length of a segment [m].
    planner : PlannerOptions
        The leg planner's options.
    traversability : Traversability or None
        Limits deciding cross or avoid; None = the design's own.
    """

    design: object
    mission: object
    length: float
    planner: object
    traversability: object = None


def segment_replicate(child, params: SegmentParams) -> dict:
    """The work unit of :func:`sample_segments`: one segment on its own map, as a dict of scalars.

    ``child`` is the segment's stream; the map is its child ``(0,)`` and the
    heading (uniform on [0, 2π)) its child ``(1,)``
    (:func:`rovsim.sim.map.agent.map_replicate`).  The leg starts at the best
    free point within the site radius of the origin and ends within the site
    radius of the goal, as a leg between sites does.

    Keys: ``status_code`` (0 ok, 2 blocked, 3 unresolved), ``time_s`` (NaN
    unless ok), ``distance_m`` (driven), ``heading_rad``, ``corridor_m`` and
    ``resolution_m`` of the deciding attempt, and the verdict columns
    :data:`rovsim.sim.mission.executor.VERDICT_COLUMNS`.
    """
    from rovsim.sim.map.agent import map_replicate
    from rovsim.sim.mission.executor import leg_verdict_of, verdict_columns

    r = map_replicate(params.design, params.mission, params.length, child, params.traversability, planner=params.planner)
    info = r.info
    if r.status not in _STATUS:
        raise MapFidelityError(f"segment status {r.status!r} is not a leg verdict ({', '.join(_STATUS)})")
    h = float(info["heading_rad"])
    goal = (params.length * math.cos(h), params.length * math.sin(h))
    row = {"status_code": _STATUS[r.status], "time_s": float(r.time) if r.status == "ok" else math.nan,
           "distance_m": float(r.distance), "heading_rad": h, "corridor_m": float(info["corridor_m"]),
           "resolution_m": float(info["resolution_m"])}
    lv = None if r.status == "ok" else leg_verdict_of(r, 0, (0.0, 0.0), goal)
    row.update(verdict_columns(r.status, lv))
    return row


def _row_words(row: dict, status: str) -> str:
    """The verdict in words the row backs (the words of the leg verdict, rebuilt from its scalar columns)."""
    from rovsim.analysis.record import _KIND_NAMES, CertificateSummary, UnresolvedLeg

    if status == "ok":
        return f"path found on a {100 * row['resolution_m']:.2f} cm grid within W = {row['corridor_m']:g} m"
    if status == "unresolved":
        return UnresolvedLeg(row["unresolved_resolution_m"], row["unresolved_corridor_m"]).words
    kind = _KIND_NAMES.get(int(row["cert_kind"]))
    if kind is None:
        return "blocked (no certificate recorded)"
    return CertificateSummary(kind, int(row["cert_members"]), int(row["cert_cells"]), row["cert_x_m"], row["cert_y_m"],
                              row["cert_t_lo_m"], row["cert_t_hi_m"], row["cert_corridor_m"],
                              bool(row["cert_uses_walls"])).words


@dataclass(frozen=True)
class SegmentSample:
    """Independent map-mode segments of one design (what :func:`compose_missions` draws from).

    Attributes
    ----------
    length : float
        Straight length of every segment [m] (the mission's site spacing).
    times : tuple of float
        Time of each segment [s]; NaN for one that did not finish.
    statuses : tuple of str
        ``"ok"``, ``"blocked"`` (with a certificate) or ``"unresolved"`` per segment.
    verdict_words : tuple of str
        What each verdict shows, in words ("path found on a 10.81 cm grid within W = 25 m",
        "blocked within W = 100 m (certificate: chain of 12 discs from wall to wall)", ...).
    distances : tuple of float
        Driven distance of each segment [m].
    headings : tuple of float
        Heading of each segment [rad].
    rows : tuple of dict
        Every segment's record as :func:`segment_replicate` returned it (empty for a synthetic sample).
    """

    length: float
    times: tuple
    statuses: tuple
    verdict_words: tuple = ()
    distances: tuple = ()
    headings: tuple = ()
    rows: tuple = ()

    def __post_init__(self):
        n = len(self.times)
        problems = []
        if not (isinstance(self.length, (int, float)) and math.isfinite(self.length) and self.length > 0):
            problems.append(f"length {self.length!r} must be a finite length > 0 [m]")
        if n == 0:
            problems.append("a sample needs at least one segment")
        if len(self.statuses) != n:
            problems.append(f"{len(self.statuses)} statuses for {n} times")
        bad = sorted({s for s in self.statuses if s not in _STATUS})
        if bad:
            problems.append(f"statuses {bad} are not allowed; allowed: {', '.join(_STATUS)}")
        elif not problems:
            t = np.asarray(self.times, float)
            ok = np.array([s == "ok" for s in self.statuses])
            if not np.all(np.isfinite(t[ok]) & (t[ok] >= 0)):
                problems.append("an ok segment must have a finite time >= 0 [s]")
        if problems:
            raise MapFidelityError("segment sample: " + "; ".join(problems))

    @classmethod
    def from_rows(cls, rows, length: float) -> "SegmentSample":
        """The sample of :func:`segment_replicate` rows (in segment order)."""
        rows = tuple(dict(r) for r in rows)
        st = tuple(_NAMES[int(r["status_code"])] for r in rows)
        return cls(float(length), tuple(float(r["time_s"]) for r in rows), st,
                   tuple(_row_words(r, s) for r, s in zip(rows, st)), tuple(float(r["distance_m"]) for r in rows),
                   tuple(float(r["heading_rad"]) for r in rows), rows)

    @classmethod
    def synthetic(cls, times, length: float, statuses=None) -> "SegmentSample":
        """A sample of given times [s] (NaN or a status other than ok: not finished), for tests and what-ifs."""
        t = tuple(float(x) for x in times)
        st = tuple(statuses) if statuses is not None else tuple("ok" if math.isfinite(x) else "blocked" for x in t)
        t = tuple(x if s == "ok" else math.nan for x, s in zip(t, st))
        return cls(float(length), t, st, tuple("synthetic" for _ in t))

    @property
    def n(self) -> int:
        return len(self.times)

    @property
    def time_array(self) -> np.ndarray:
        return np.asarray(self.times, float)

    @property
    def ok(self) -> np.ndarray:
        return np.array([s == "ok" for s in self.statuses], bool)

    @property
    def counts(self) -> dict:
        """{status: segments}."""
        return {s: sum(x == s for x in self.statuses) for s in _STATUS}

    @property
    def n_not_ok(self) -> int:
        return int(self.n - self.ok.sum())

    def eslv(self) -> float:
        """Map-mode ESLV of the sample: length / mean time of the finished segments [m/s] (NaN if none)."""
        t = self.time_array[self.ok]
        return float(self.length / t.mean()) if t.size else math.nan

    def to_dict(self) -> dict:
        return {"length_m": self.length, "n": self.n, "counts": self.counts, "eslv_m_s": self.eslv(),
                "times_s": [None if not math.isfinite(x) else x for x in self.times], "statuses": list(self.statuses),
                "verdict_words": list(self.verdict_words)}


def sample_segments(design, mission, n_segments: int, rng, *, planner=None, traversability=None, length=None,
                    executor=None, progress: bool = False) -> SegmentSample:
    """Drive ``n_segments`` independent segments of ``design`` in map mode and return them as a :class:`SegmentSample`.

    Parameters
    ----------
    design : RobotDesign
    mission : Mission
        Needs ``terrain.slope_mean = 0`` (map mode).
    n_segments : int
        Segments (>= 1).
    rng : int or numpy.random.SeedSequence
        Root stream; segment i is its child ``(i,)`` (map ``(i, 0)``, heading ``(i, 1)``), so segment i is the
        same whichever executor runs it.  For team r of a run use :func:`segment_seed` ``(seed, r)``.
    planner : PlannerOptions or None
        The leg planner's options; None: the mission's ``[planner]`` section (as whole-mission map mode).
    traversability : Traversability or None
        Limits deciding cross or avoid; None: the design's own.
    length : float or None
        Segment length [m]; None: ``mission.tasks.site_spacing``.
    executor : rovsim.runtime.parallel.ExecutorOptions or None
        How segments run (None: the process pool, as :func:`rovsim.study.simulate.simulate_plan`).
    progress : bool
    """
    from rovsim.runtime.parallel import ExecutorOptions, run_replicates
    from rovsim.sim.map.path_planner import PlannerOptions

    if isinstance(n_segments, bool) or not isinstance(n_segments, (int, np.integer)) or n_segments < 1:
        raise MapFidelityError(f"n_segments={n_segments!r} must be an integer >= 1")
    if mission.terrain.slope_mean != 0.0:
        raise MapFidelityError(f"map mode needs terrain.slope_mean = 0 (got {mission.terrain.slope_mean!r} rad)")
    L = float(mission.tasks.site_spacing if length is None else length)
    opts = planner if planner is not None else PlannerOptions.from_mission(mission)
    params = SegmentParams(design, mission, L, opts, traversability)
    ex = executor if executor is not None else ExecutorOptions()
    kw = ex.run_kwargs()
    kw["progress"] = bool(kw["progress"] and progress)
    kw["resume"] = False
    rows = run_replicates(segment_replicate, params, rng, int(n_segments), **kw)
    return SegmentSample.from_rows(rows, L)


# ----------------------------------------------------------------------------
# Ground of a plan
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class PlanGround:
    """Which ground draws each robot of a plan needs, and with what weight.

    Attributes
    ----------
    keys : tuple
        The distinct draws, in order of first use: ``("path", p, k)`` for ground segment (p, k) (module
        docstring), ``("cross", a, b, j)`` for draw j of the cross-country leg between end points a and b
        (site keys ``(path, index)``, ``(-1, -1)`` for the start; a <= b).
    weights : ndarray (robots, draws)
        Robot j's time = Σ_g weights[j, g] × (time of draw g) + sampling[j] [-].
    needs : ndarray of bool (robots, draws)
        Robot j drives on draw g (it does not finish if draw g did not).
    sampling : ndarray (robots,)
        Sampling time of each robot [s].
    segment_length : float
        ℓ₀, the sampled segment length the weights refer to [m].
    n_cross_legs : int
        Cross-country legs of the plan (all robots) [-].
    """

    keys: tuple
    weights: np.ndarray
    needs: np.ndarray
    sampling: np.ndarray
    segment_length: float
    n_cross_legs: int

    @property
    def n_draws(self) -> int:
        """Distinct draws the plan needs (the n of P(complete) = (1 − p)^n)."""
        return len(self.keys)

    @property
    def n_path_segments(self) -> int:
        return sum(k[0] == "path" for k in self.keys)


def plan_ground(plan, segment_length: float, sampling_time=None) -> PlanGround:
    """The ground draws of ``plan`` (module docstring: ground indexing and the cross-country rule).

    Parameters
    ----------
    plan : TeamPlan
        Sites on radial paths from ``plan.start`` (the ``radial_paths`` layout).
    segment_length : float
        ℓ₀, the length of the sampled segments [m].
    sampling_time : float or None
        Time of one sample [s] replacing every site's own; None: the plan's own sampling times.
    """
    L0 = float(segment_length)
    start = np.asarray(plan.start, float)
    radius = {s.key: float(np.hypot(s.x - start[0], s.y - start[1])) for s in plan.sites}
    by_path: dict = {}
    for s in plan.sites:
        by_path.setdefault(s.path, []).append(s.index)
    for p in by_path:
        by_path[p].sort()

    def seg_len(p, k):  # ground segment (p, k): site k-1 (the start for k = 0) to site k
        return radius[(p, k)] - (radius[(p, k - 1)] if k > 0 else 0.0)

    keys: dict = {}
    rows = []
    n_cross = 0

    def key_index(key):
        if key not in keys:
            keys[key] = len(keys)
        return keys[key]

    for rp in plan.robots:
        w: dict = {}
        ends = [None] + [s.site.key for s in rp.stops] + ([None] if rp.return_to_start and rp.stops else [])
        legs = rp.legs()
        if len(legs) != len(ends) - 1:
            raise MapFidelityError(f"robot {rp.robot}: {len(legs)} legs for {len(ends)} way points")
        for leg, a, b in zip(legs, ends[:-1], ends[1:]):
            if leg.length <= 0.0:
                continue  # a second visit to the same site: no driving
            covered = None
            pa = None if a is None else a[0]
            pb = None if b is None else b[0]
            if pa is None or pb is None or pa == pb:
                p = pa if pa is not None else pb
                if p is not None:
                    ia = -1 if a is None else a[1]
                    ib = -1 if b is None else b[1]
                    lo, hi = min(ia, ib), max(ia, ib)
                    ks = [k for k in range(lo + 1, hi + 1)]
                    if all((p, k) in radius for k in ks):
                        total = sum(seg_len(p, k) for k in ks)
                        if abs(total - leg.length) <= _REL_TOL * max(1.0, leg.length):
                            covered = [(("path", p, k), seg_len(p, k) / L0) for k in ks]
            if covered is None:  # cross-country: m draws of its own, time per metre scaled to its length
                n_cross += 1
                m = max(1, int(round(leg.length / L0)))
                ka = (-1, -1) if a is None else tuple(a)
                kb = (-1, -1) if b is None else tuple(b)
                ka, kb = min(ka, kb), max(ka, kb)
                covered = [(("cross", ka, kb, j), leg.length / (m * L0)) for j in range(m)]
            for key, wt in covered:
                g = key_index(key)
                w[g] = w.get(g, 0.0) + wt
        S = rp.sampling_time if sampling_time is None else float(sum(s.samples for s in rp.stops) * float(sampling_time))
        rows.append((w, S))
    G, R = len(keys), len(plan.robots)
    W = np.zeros((R, G))
    for j, (w, _) in enumerate(rows):
        for g, wt in w.items():
            W[j, g] = wt
    return PlanGround(tuple(keys), W, W > 0.0, np.array([S for _, S in rows], float), L0, n_cross)


# ----------------------------------------------------------------------------
# Composition
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class ComposedMissions:
    """Missions of one plan composed from a segment sample (:func:`compose_missions`).

    Attributes
    ----------
    times : ndarray (n_missions,)
        Completion time of each composed mission, the last robot's finish [s]; NaN when a robot did not finish.
    statuses : tuple of str
        ``"ok"``, ``"blocked"`` or ``"unresolved"`` per composed mission.
    robot_times : ndarray (n_missions, robots)
        Each robot's finish [s] (NaN when it did not finish; 0 for an idle robot).
    draws : ndarray of int (n_missions, n_draws)
        Index into the sample of every ground draw (:attr:`PlanGround.keys`) of every composed mission.
    ground : PlanGround
    mean : float
        Mean completion time of the finished composed missions [s] (NaN if none).
    ci95_low, ci95_high : float
        95 % CI of the expected completion time [s]: percentile interval of the mean over ``n_boot`` bootstrap
        resamples of the segment sample (each composed into ``n_missions_boot`` missions).  It carries the
        uncertainty of the finite segment sample, which dominates.
    mc_ci95_low, mc_ci95_high : float
        Student-t 95 % CI of ``mean`` over the composed missions alone (composition noise only, given the sample) [s].
    p_finished : float
        Fraction of the composed missions that finished [-].
    p_complete : CompleteProbability
        (1 − p̂)^n_draws with its Wilson-based 95 % interval.
    """

    times: np.ndarray
    statuses: tuple
    robot_times: np.ndarray
    draws: np.ndarray
    ground: PlanGround
    mean: float
    ci95_low: float
    ci95_high: float
    mc_ci95_low: float
    mc_ci95_high: float
    p_finished: float
    p_complete: CompleteProbability

    @property
    def n(self) -> int:
        return int(self.times.size)

    def to_dict(self) -> dict:
        return {"n_missions": self.n, "mean_s": self.mean, "ci95_s": [self.ci95_low, self.ci95_high],
                "mc_ci95_s": [self.mc_ci95_low, self.mc_ci95_high], "p_finished": self.p_finished,
                "statuses": {s: self.statuses.count(s) for s in _STATUS},
                "n_draws": self.ground.n_draws, "n_path_segments": self.ground.n_path_segments,
                "n_cross_legs": self.ground.n_cross_legs, "p_complete": self.p_complete.to_dict()}


def _compose(ground: PlanGround, t_ok, ok, blocked, idx):
    """Robot finishes (M, R), mission times (M,) and statuses of draws ``idx`` (M, G) into a sample."""
    robot = t_ok[idx] @ ground.weights.T + ground.sampling[None, :]
    if robot.shape[1] == 0:  # no robots: nothing to do, done at 0
        z = np.zeros(idx.shape[0])
        return robot, z, np.ones(idx.shape[0], bool), np.zeros(idx.shape[0], bool)
    if ok.all():  # every sampled segment finished: so does every composed robot
        return robot, robot.max(axis=1), np.ones(idx.shape[0], bool), np.zeros(idx.shape[0], bool)
    needs = ground.needs.T.astype(float)
    bad = (~ok[idx]).astype(float) @ needs > 0.0
    robot = np.where(bad, np.nan, robot)
    done = ~bad.any(axis=1)
    times = np.where(done, robot.max(axis=1), np.nan)
    hit_blocked = (blocked[idx].astype(float) @ needs > 0.0).any(axis=1)
    return robot, times, done, hit_blocked


def compose_missions(plan, segments: SegmentSample, n_missions: int, rng, *, sampling_time=None, n_boot: int = 200,
                     n_missions_boot: int = 200) -> ComposedMissions:
    """Compose ``n_missions`` missions of ``plan`` from ``segments`` (module docstring) and summarise them.

    Parameters
    ----------
    plan : TeamPlan
    segments : SegmentSample
    n_missions : int
        Composed missions (>= 1).
    rng : int, SeedSequence, Generator or None
        The bootstrap's stream (for team r of a run :func:`compose_seed` ``(seed, r)``).  The composed missions
        use its child ``(0,)``, the outer bootstrap of the CI its child ``(1,)``.
    sampling_time : float or None
        Time of one sample [s] replacing every site's own; None: the plan's own.
    n_boot, n_missions_boot : int
        Outer bootstrap resamples of the segment sample, and missions composed per resample, for ``ci95``
        (``n_boot = 0``: no outer bootstrap, ci95 is NaN).
    """
    from rovsim.analysis.completion import CompletionStats

    if isinstance(n_missions, bool) or not isinstance(n_missions, (int, np.integer)) or n_missions < 1:
        raise MapFidelityError(f"n_missions={n_missions!r} must be an integer >= 1")
    if not isinstance(segments, SegmentSample):
        raise MapFidelityError(f"segments must be a SegmentSample, not {type(segments).__name__}")
    ground = plan_ground(plan, segments.length, sampling_time)
    if isinstance(rng, np.random.Generator):
        g_main, g_boot = rng.spawn(2) if hasattr(rng, "spawn") else (rng, rng)
    else:
        root = seeds.root_seed_sequence(rng)
        g_main, g_boot = (np.random.default_rng(seeds.child(root, k)) for k in (0, 1))
    K, G = segments.n, ground.n_draws
    ok = segments.ok
    blocked = np.array([s == "blocked" for s in segments.statuses], bool)
    t_ok = np.where(ok, segments.time_array, 0.0)
    idx = g_main.integers(0, K, size=(int(n_missions), G))
    robot, times, done, hit_blocked = _compose(ground, t_ok, ok, blocked, idx)
    statuses = tuple("ok" if d else ("blocked" if b else "unresolved") for d, b in zip(done, hit_blocked))
    st = CompletionStats.from_times(times, statuses)
    lo = hi = math.nan
    if n_boot > 0:
        means = np.full(int(n_boot), np.nan)
        for b in range(int(n_boot)):
            pick = g_boot.integers(0, K, size=K)  # a resample of the segment sample
            sub = pick[g_boot.integers(0, K, size=(int(n_missions_boot), G))]
            _, tb, db, _ = _compose(ground, t_ok, ok, blocked, sub)
            if db.any():
                means[b] = tb[db].mean()
        lo, hi = percentile_ci(means)
    if not math.isfinite(st.mean):  # no composed mission finished: no completion time, and no interval for one
        lo = hi = math.nan
    pc = p_complete_from_segments(segments.n_not_ok, K, G)
    return ComposedMissions(times, statuses, robot, idx, ground, st.mean, lo, hi, st.ci95_low, st.ci95_high,
                            float(done.mean()), pc)
