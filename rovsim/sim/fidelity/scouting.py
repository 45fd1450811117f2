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
* **The scout's route.**  Scout s (of S) takes the radial paths s, s + S,
  s + 2S, ... in order.  On each it drives outwards, segment by segment, to
  the farthest site any corer of the plan visits on that path, planning with
  its sensing radius (it is the one exploring: its ``"sensing"`` sample),
  then back to the start on the ground it has just mapped (its ``"full"``
  sample), and on to its next path.  It takes no samples.
* **When its map is available.**  Ground segment (p, k) is mapped when the
  scout reaches its outer end; a corer uses full knowledge on (p, k) when it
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

__all__ = ["KNOWLEDGE", "ScoutedMissions", "scout_paths", "compose_scouted"]

#: The two samples of every type.
KNOWLEDGE = ("full", "sensing")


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
    """Robot ``rp``'s driving in order: a list of (key, weight) per leg, and the sampling time after each leg."""
    ends = [None] + [s.site.key for s in rp.stops] + ([None] if rp.return_to_start and rp.stops else [])
    legs = rp.legs()
    out = []
    for leg, a, b in zip(legs, ends[:-1], ends[1:]):
        S = leg.stop.sampling_time if leg.stop is not None else 0.0
        if leg.length <= 0.0:
            out.append(([], S))
            continue
        covered, cross = leg_ground(a, b, leg.length, radius, L0)
        if not cross and not (a is None or (b is not None and a[1] < b[1])):
            covered = covered[::-1]  # inward: driven from the outer end
        out.append((covered, S))
    return out


def compose_scouted(plan, samples: dict, n_missions: int, rng, *, scout_types=(), n_paths: int | None = None,
                    n_boot: int = 100, n_missions_boot: int = 100) -> ScoutedMissions:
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
    """
    from rovsim.runtime import seeds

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
        for covered, _ in pieces[j]:
            for key, _ in covered:
                if key[0] == "path":
                    depth[key[1]] = max(depth.get(key[1], -1), key[2])
    keys = {}
    for j in corers:
        for covered, _ in pieces[j]:
            for key, _ in covered:
                keys.setdefault(key, len(keys))
    for p, kmax in depth.items():
        for k in range(kmax + 1):
            keys.setdefault(("path", p, k), len(keys))
    seg_len = {("path", p, k): (radius[(p, k)] - (radius[(p, k - 1)] if k > 0 else 0.0)) / L0
               for (p, k) in radius}

    def arrays(name, kind):
        s = samples[name][kind]
        return np.where(s.ok, s.time_array, 0.0), s.ok

    def run(idx):
        M = idx.shape[0]
        avail = {}  # path key -> (M,) time the scout mapped it (inf: never)
        robot = np.full((M, len(plan.robots)), np.nan)
        for n_s, j in enumerate(scouts):
            tf, okf = arrays(names[j], "full")
            ts, oks = arrays(names[j], "sensing")
            t = np.zeros(M)
            alive = np.ones(M, bool)
            for p in (scout_paths(P, len(scouts))[n_s] if scouts else []):
                if p not in depth:
                    continue
                back = np.zeros(M)
                for k in range(depth[p] + 1):
                    g = keys[("path", p, k)]
                    i = idx[:, g]
                    w = seg_len.get(("path", p, k), 1.0)
                    alive &= oks[i]
                    t = t + w * ts[i]
                    avail[("path", p, k)] = np.where(alive, t, np.inf)
                    back = back + w * np.where(okf[i], tf[i], ts[i])  # its own map; sensing if that draw failed
                t = t + back
            robot[:, j] = np.where(alive, t, np.nan)
        full_w = np.zeros(M)
        all_w = 0.0
        for j in corers:
            tf, okf = arrays(names[j], "full")
            ts, oks = arrays(names[j], "sensing")
            t = np.zeros(M)
            ok = np.ones(M, bool)
            for covered, S in pieces[j]:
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
