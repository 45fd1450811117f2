"""Scouts in map fidelity: corers on scouted ground plan with full knowledge, elsewhere with
their sensing radius (:func:`compose_scouted`).

The model
---------
* **Knowledge.**  A corer plans a leg on ground it knows: on a stretch the
  scout has already mapped it has the scout's map (full knowledge,
  ``PlannerOptions.sensing_radius = None``); elsewhere it knows only what came
  within its sensing radius (``--knowledge sensing``).  So every type has two
  segment samples, ``"full"`` and ``"sensing"``, driven from the SAME segment
  stream: segment i of both lies on the same map and heading, and a piece of
  ground takes one sample index for every robot and both knowledge modes.
* **The scout's route** (``route``, :data:`ROUTES`).  It takes no samples.
  On ground nobody has mapped yet it plans with its sensing radius (it is the
  one exploring: its ``"sensing"`` draw); on ground already mapped (by itself
  or by a scout composed before it) it drives on that map (its ``"full"``
  draw; its sensing draw if that one did not finish).

  - ``"paths"``: scout s (of S) takes the radial paths s, s + S, s + 2S, ...
    in order; on each it drives outwards, segment by segment, to the farthest
    site any corer of the plan visits on that path, then back to the start on
    the ground it has just mapped, and on to its next path.
  - ``"lead"``: each scout **shadows a corer's route**, leg by leg, without
    stopping to core, so it pulls ahead at the corer's first coring stop and
    maps every later leg before the corer drives it.  The corers are led in
    the order ``lead`` (the corers a scout-aware plan counted on, see
    :func:`rovsim.study.scouting.scout_aware_plan`), then by predicted finish
    (all legs with the sensing radius), latest first.  A free scout (the one
    whose route ends earliest) joins the next corer at the first of its legs
    it can reach, along the radial paths through the start, before the corer
    starts it; a corer it cannot reach in time is skipped.  The route is fixed
    before the mission from the samples' mean segment times (a plan, not a
    reaction to the draws), and ends when no corer is left or its time passes
    the latest predicted finish.
* **When its map is available.**  A piece of ground is mapped when a scout
  has driven across it (reached its far end); a corer uses full knowledge on (p, k) when it
  **starts** driving that segment at or after that time, else its sensing
  draw.  (A corer that catches up with the scout mid-segment uses sensing for
  the whole segment: conservative.)  Cross-country legs are never scouted.
* **Completion.**  The mission is complete when the last corer has taken its
  last sample; a scout takes no sample, so its driving is not on the critical
  path (its finish is reported, ``scout_times``).  A corer whose draw (full or
  sensing, whichever it uses) did not finish does not finish; a scout's
  unfinished draw ends its route there (the rest of its paths stay unscouted).
* **Direction, weights, shared ground** as in
  :mod:`rovsim.study.map_fidelity` (a segment of length ℓ_s takes its draw ×
  ℓ_s / ℓ₀; robots on the same ground share its draw index).

Units: lengths [m], times [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rovsim.sim.fidelity.errors import MapFidelityError
from rovsim.sim.fidelity.ground import leg_ground, site_radii
from rovsim.sim.fidelity.segments import SegmentSample

__all__ = ["KNOWLEDGE", "ROUTES", "ScoutedMissions", "scout_paths", "compose_scouted"]

#: The two samples of every type.
KNOWLEDGE = ("full", "sensing")
#: The scouts' route rules (module docstring).
ROUTES = ("paths", "lead")


@dataclass(frozen=True)
class ScoutedMissions:
    """Missions of a plan with scouts composed from full-knowledge and sensing samples (:func:`compose_scouted`).

    Attributes
    ----------
    times : ndarray (M,)
        Completion time (last corer's finish) [s]; NaN when a corer did not finish.
    robot_times : ndarray (M, R)
        Every robot's finish [s] (a scout: the end of its route; NaN: did not finish).
    scouted_share : ndarray (M,)
        Fraction of the corers' path-segment driving [weight] done with full knowledge [-].
    mean, ci95_low, ci95_high : float
        Mean completion time of the finished missions [s] and its 95 % CI (percentile bootstrap over the
        segment indices, ``n_boot`` resamples; NaN when undefined).
    p_finished : float
    """

    times: np.ndarray
    robot_times: np.ndarray
    scouted_share: np.ndarray
    mean: float
    ci95_low: float
    ci95_high: float
    p_finished: float

    @property
    def n(self) -> int:
        return int(self.times.size)

    def to_dict(self) -> dict:
        return {"n_missions": self.n, "mean_s": self.mean, "ci95_s": [self.ci95_low, self.ci95_high],
                "p_finished": self.p_finished, "scouted_share_mean": float(np.mean(self.scouted_share))}


def scout_paths(n_paths: int, n_scouts: int) -> list:
    """The paths of each scout: scout s takes s, s + S, s + 2S, ... (S = ``n_scouts``)."""
    return [list(range(s, int(n_paths), int(n_scouts))) for s in range(int(n_scouts))]


def _robot_pieces(rp, radius, L0):
    """Robot ``rp``'s driving in order: per leg ``(covered, S, a, b)``: the (key, weight) draws in driving order,
    the sampling time after the leg [s], and the leg's end points (site keys; None: the start)."""
    ends = [None] + [s.site.key for s in rp.stops] + ([None] if rp.return_to_start and rp.stops else [])
    legs = rp.legs()
    out = []
    for leg, a, b in zip(legs, ends[:-1], ends[1:]):
        S = leg.stop.sampling_time if leg.stop is not None else 0.0
        if leg.length <= 0.0:
            out.append(([], S, a, b))
            continue
        covered, cross = leg_ground(a, b, leg.length, radius, L0)
        if not cross and not (a is None or (b is not None and a[1] < b[1])):
            covered = covered[::-1]  # inward: driven from the outer end
        out.append((covered, S, a, b))
    return out


def _radial(a, b, radius, L0) -> list:
    """The path ground from node ``a`` to node ``b`` (site keys; None: the start) along the radial paths, through
    the start when they lie on different paths: (key, weight) in driving order."""
    if a == b:
        return []
    if a is not None and b is not None and a[0] == b[0]:
        lo, hi = sorted((a[1], b[1]))
        keys = [(("path", a[0], k), (radius[(a[0], k)] - radius[(a[0], k - 1)]) / L0) for k in range(lo + 1, hi + 1)]
        return keys if a[1] < b[1] else keys[::-1]
    out = []
    if a is not None:
        out += [(("path", a[0], k), (radius[(a[0], k)] - (radius[(a[0], k - 1)] if k > 0 else 0.0)) / L0)
                for k in range(a[1], -1, -1)]
    if b is not None:
        out += [(("path", b[0], k), (radius[(b[0], k)] - (radius[(b[0], k - 1)] if k > 0 else 0.0)) / L0)
                for k in range(0, b[1] + 1)]
    return out


def _paths_routes(P: int, depth: dict, n_scouts: int, seg_len: dict) -> list:
    """Route ``"paths"``: scout s drives paths s, s + S, ... out to the farthest ground any corer needs and back."""
    routes = []
    for paths in scout_paths(P, n_scouts):
        r = []
        for p in paths:
            if p not in depth:
                continue
            out = [(("path", p, k), seg_len.get(("path", p, k), 1.0)) for k in range(depth[p] + 1)]
            r += out + out[::-1]
        routes.append(r)
    return routes


def _mean_time(sample) -> float:
    t = sample.time_array[sample.ok]
    return float(t.mean()) if t.size else math.inf


def _lead_routes(pieces: dict, corer_names: dict, scout_names: list, samples: dict, radius: dict, L0: float,
                 lead=None) -> list:
    """Route ``"lead"``: each scout shadows the corers in order of their predicted finish, latest first, or in
    the order ``lead`` (robot indices) and then so (module docstring); the route is fixed before the mission from
    the samples' mean segment times."""
    sens = {j: _mean_time(samples[n]["sensing"]) for j, n in corer_names.items()}
    sched = {}  # corer -> [(leg start time [s], leg)], predicted with the sensing radius everywhere
    finish = {}
    for j, legs in pieces.items():
        t, rows = 0.0, []
        for leg in legs:
            rows.append((t, leg))
            t += sum(w for _, w in leg[0]) * sens[j] + leg[1]
        sched[j], finish[j] = rows, t
    first = [j for j in (lead or ()) if j in pieces]
    order = first + sorted((j for j in pieces if j not in first), key=lambda j: (-finish[j], j))
    horizon = max(finish.values(), default=0.0)
    mapped = {}  # key -> predicted time mapped [s]
    state = [[0.0, None, []] for _ in scout_names]  # time [s], node, route
    speed = [(_mean_time(samples[n]["full"]), _mean_time(samples[n]["sensing"])) for n in scout_names]

    def drive(s, keys):
        tf, ts = speed[s]
        for key, w in keys:
            t = state[s][0] + w * (tf if mapped.get(key, math.inf) <= state[s][0] else ts)
            mapped[key] = min(mapped.get(key, math.inf), t)
            state[s][0] = t
            state[s][2].append((key, w))

    def transfer_time(s, keys):
        tf, ts = speed[s]
        t = state[s][0]
        for key, w in keys:
            t += w * (tf if mapped.get(key, math.inf) <= t else ts)
        return t

    for j in order:
        if not scout_names:
            break
        s = min(range(len(scout_names)), key=lambda q: (state[q][0], q))
        if not math.isfinite(state[s][0]) or state[s][0] >= horizon:
            break
        for n_leg, (t_leg, (covered, _, a, _)) in enumerate(sched[j]):
            if not covered:
                continue
            hop = _radial(state[s][1], a, radius, L0)
            if transfer_time(s, hop) <= t_leg:
                drive(s, hop)
                for cov, _, _, b in (leg for _, leg in sched[j][n_leg:]):
                    drive(s, cov)
                    if cov:
                        state[s][1] = b
                break
    return [st[2] for st in state]


def compose_scouted(plan, samples: dict, n_missions: int, rng, *, scout_types=(), n_paths: int | None = None,
                    n_boot: int = 100, n_missions_boot: int = 100, route: str = "paths",
                    lead=None) -> ScoutedMissions:
    """Compose missions of ``plan`` with its scouts driving ahead (module docstring).

    Parameters
    ----------
    plan : TeamPlan
        With ``robot_types`` for a mixed team (a plan without them: a homogeneous team, no scout, every leg
        with the sensing radius; its type name is ``""``).  Robots with stops are corers.
    samples : dict
        {type name: {"full": SegmentSample, "sensing": SegmentSample}}, every sample of the same size and length
        (a homogeneous plan: the key ``""``).
    n_missions : int
    scout_types : tuple of str
        Type names whose robots (with no stops) drive as scouts.
    rng : int or SeedSequence
        Child ``(0,)``: the composed missions' draws; ``(1,)``: the bootstrap.
    n_paths : int or None
        Radial paths (default: the largest path index of the plan's sites + 1).
    route : {"paths", "lead"}
        The scouts' route rule (module docstring, :data:`ROUTES`).
    lead : sequence of int, optional
        Route ``"lead"``: the corers (robot indices) the scouts lead first, in this order (one per scout when
        there are as many as scouts); then the others by predicted finish, latest first.
    """
    from rovsim.runtime import seeds

    if route not in ROUTES:
        raise MapFidelityError(f"route: {route!r}; allowed: " + ", ".join(repr(r) for r in ROUTES))
    names = tuple(plan.robot_types) if plan.robot_types else ("",) * len(plan.robots)
    flat = [v[k] for v in samples.values() for k in KNOWLEDGE]
    if not flat or not all(isinstance(x, SegmentSample) for x in flat):
        raise MapFidelityError("samples: {type: {'full': SegmentSample, 'sensing': SegmentSample}} for every type")
    if len({(x.n, x.length) for x in flat}) != 1:
        raise MapFidelityError("samples: every sample must have the same number of segments and length")
    K, L0 = flat[0].n, float(flat[0].length)
    radius = site_radii(plan)
    P = int(n_paths) if n_paths is not None else 1 + max(s.key[0] for s in plan.sites)
    scouts = [j for j, rp in enumerate(plan.robots) if not rp.stops and names[j] in tuple(scout_types)]
    corers = [j for j, rp in enumerate(plan.robots) if rp.stops]
    for j in corers + scouts:
        if names[j] not in samples:
            raise MapFidelityError(f"samples: no samples for robot type {names[j]!r} (robot {j})")
    pieces = {j: _robot_pieces(plan.robots[j], radius, L0) for j in corers}
    depth = {}  # path -> farthest ground segment any corer needs on it
    for j in corers:
        for covered, *_ in pieces[j]:
            for key, _ in covered:
                if key[0] == "path":
                    depth[key[1]] = max(depth.get(key[1], -1), key[2])
    seg_len = {("path", p, k): (radius[(p, k)] - (radius[(p, k - 1)] if k > 0 else 0.0)) / L0
               for (p, k) in radius}
    if route == "paths":
        routes = _paths_routes(P, depth, len(scouts), seg_len)
    else:
        routes = _lead_routes(pieces, {j: names[j] for j in corers}, [names[j] for j in scouts], samples, radius, L0,
                              lead)
    keys = {}
    for j in corers:
        for covered, *_ in pieces[j]:
            for key, _ in covered:
                keys.setdefault(key, len(keys))
    for r in routes:
        for key, _ in r:
            keys.setdefault(key, len(keys))

    def arrays(name, kind):
        s = samples[name][kind]
        return np.where(s.ok, s.time_array, 0.0), s.ok

    def run(idx):
        M = idx.shape[0]
        avail = {}  # key -> (M,) time a scout mapped it (inf: never)
        robot = np.full((M, len(plan.robots)), np.nan)
        for j, keys_j in zip(scouts, routes):
            tf, okf = arrays(names[j], "full")
            ts, oks = arrays(names[j], "sensing")
            t = np.zeros(M)
            alive = np.ones(M, bool)
            for key, w in keys_j:
                i = idx[:, keys[key]]
                known = avail[key] <= t if key in avail else np.zeros(M, bool)
                # on mapped ground its own map (sensing if that draw failed); elsewhere it explores (sensing)
                alive &= np.where(known, okf[i] | oks[i], oks[i])
                t = t + w * np.where(known & okf[i], tf[i], ts[i])
                new = np.where(alive, t, np.inf)
                avail[key] = np.minimum(avail[key], new) if key in avail else new
            robot[:, j] = np.where(alive, t, np.nan)
        full_w = np.zeros(M)
        all_w = 0.0
        for j in corers:
            tf, okf = arrays(names[j], "full")
            ts, oks = arrays(names[j], "sensing")
            t = np.zeros(M)
            ok = np.ones(M, bool)
            for covered, S, *_ in pieces[j]:
                for key, w in covered:
                    i = idx[:, keys[key]]
                    a = avail.get(key)
                    use_full = np.zeros(M, bool) if a is None else t >= a
                    t = t + w * np.where(use_full, tf[i], ts[i])
                    ok &= np.where(use_full, okf[i], oks[i])
                    full_w = full_w + w * use_full
                    all_w += w
                t = t + S
            robot[:, j] = np.where(ok, t, np.nan)
        cor = robot[:, corers] if corers else np.zeros((M, 0))
        done = ~np.isnan(cor).any(axis=1)
        times = np.where(done, cor.max(axis=1) if corers else 0.0, np.nan)
        return robot, times, done, full_w / all_w if all_w > 0 else np.zeros(M)

    root = seeds.root_seed_sequence(rng)
    g_main, g_boot = (np.random.default_rng(seeds.child(root, k)) for k in (0, 1))
    G = len(keys)
    idx = g_main.integers(0, K, size=(int(n_missions), G))
    robot, times, done, share = run(idx)
    mean = float(times[done].mean()) if done.any() else math.nan
    lo = hi = math.nan
    if n_boot > 0 and done.any():
        means = np.full(int(n_boot), np.nan)
        for b in range(int(n_boot)):
            pick = g_boot.integers(0, K, size=K)
            _, tb, db, _ = run(pick[g_boot.integers(0, K, size=(int(n_missions_boot), G))])
            if db.any():
                means[b] = tb[db].mean()
        good = means[np.isfinite(means)]
        if good.size:
            lo, hi = (float(x) for x in np.percentile(good, [2.5, 97.5]))
    return ScoutedMissions(times, robot, share, mean, lo, hi, float(done.mean()))
