"""Traversal of a leg A -> B: the thesis-mode batch engine and the map-mode agent.

Thesis mode (:func:`simulate_thesis`)
    A renewal process that follows the thesis's assumptions exactly (§2.2,
    §3.2, App. D).  Each replicate drives the straight distance D; what it
    meets is sampled by :class:`rovsim.sim.sampling.RenewalTerrain` and sorted
    into the eight classes of Table 3.3 by a :class:`Traversability`; crossing
    costs Eqs. (3.2), (3.5), (3.6); avoiding adds (π-2)y/2 (Eq. 3.3) or Δ
    (Eq. 3.7) of extra distance at speed v.  The extra distance of one layer is
    driven as the next layer's ground (the App. D cascade), until a layer adds
    none.  Vectorised over the obstacles of a layer: the Python loops are over
    replicates (each has its own ``SeedSequence`` stream) and cascade layers.

Map mode (:func:`traverse_leg`, :func:`simulate_map`)
    The robot drives a real leg across a :class:`rovsim.sim.sampling.TerrainMap`.
    Its footprint (width w = C + 2 b_w, a disc of diameter w for contact
    purposes) is swept along its path; the discs it touches and the slope
    cells it crosses are found by 2D contact checks
    (:func:`rovsim.sim.contact.discs_touching_path`).  Traversable ones cost
    the thesis's crossing delays.  Untraversable ones -- rocks and ditches
    larger than y*, and slope cells steeper than θ_up / θ_dn along the
    direction they are driven -- are driven round:

    * each blocked obstacle is a disc to keep the robot's centre out of: a rock
      or ditch of diameter y inflated by half the footprint width
      (radius y/2 + w/2); a blocked slope cell of side a by its circumscribed
      disc (radius a/√2; the robot's centre does not enter the cell);
    * blocked discs that overlap (the robot cannot pass between them) form a
      cluster, and clusters whose extents along the line overlap form one
      obstacle group; the robot leaves its line where the group begins, hugs
      the group's outline on the shorter side (the upper or lower envelope of
      the discs: circular arcs, straight pieces along its line, and sideways
      steps where an envelope begins or ends) and returns to its line;
    * whatever lies on the detour is met: traversable discs touched by the
      detour are crossed at their delay, slope cells on it are charged by the
      height climbed, and any blocked disc or too-steep cell the detour would
      touch joins the group, whose detour is then recomputed, until the
      detour touches nothing it cannot cross.

    The leg is processed in chunks of ``chunk_length`` metres, cut at points
    of the robot's line between obstacle groups; the work is vectorised over
    all groups of a chunk, with a Python loop over the (few) rounds of group
    growth, not per detour.

Units: lengths [m], times [s], speeds [m/s], angles [rad].
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

import numpy as np

from rovsim.model import eslv as es
from rovsim.io.mission import RovsimError
from rovsim.sim import contact as ct
from rovsim.sim.sampling import BUMP, DITCH, CLASS_INDEX, RenewalTerrain, TerrainMap, replicate_seeds
from rovsim.sim.traversability import Traversability

__all__ = [
    "TraverseResult",
    "TraverseBatch",
    "TraverseError",
    "analytic_reference",
    "simulate_thesis",
    "iter_thesis",
    "thesis_replicate",
    "traverse_leg",
    "simulate_map",
    "iter_map",
    "map_replicate",
]

CLASSES = es.CLASSES
_I = CLASS_INDEX


class TraverseError(RovsimError):
    """Bad input to the traversal engine (the message names the field and what is allowed)."""


# ----------------------------------------------------------------------------
# Results
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class TraverseResult:
    """One traverse of a leg.

    Attributes
    ----------
    time : float
        Travel time [s]; ``inf`` when ``status`` is not "ok".
    distance : float
        Distance driven, detours included [m].
    straight_distance : float
        Straight-line distance A -> B [m].
    counts : dict
        Encounters per Table 3.3 class (``rovsim.model.eslv.CLASSES``) [-].
    delays : dict
        Time lost per class [s]; for the avoided classes this is the extra
        distance of the detours divided by v.
    nominal_velocity : float
        v = 2(2h + L) of the design [m/s].
    mode : str
        "thesis" or "map".
    status : str
        "ok"; "diverged" (thesis mode: the cascade's extra distance passed
        ``max_extra_factor`` x D, as it does when K_m >= 1); "blocked" (map
        mode: no detour within the search limits).
    info : dict
        Mode-specific diagnostics (thesis: cascade ``layers``; map: ``groups``,
        ``growth_rounds``, ``chunks``, ``clip_conflicts`` ...).
    track : ndarray or None
        Driven track, (N, 2) world coordinates [m], when requested.
    """

    time: float
    distance: float
    straight_distance: float
    counts: dict
    delays: dict
    nominal_velocity: float
    mode: str
    status: str = "ok"
    info: dict = field(default_factory=dict)
    track: np.ndarray | None = field(default=None, repr=False)

    @property
    def eslv(self) -> float:
        """Straight distance / time for this one traverse [m/s]."""
        return self.straight_distance / self.time if self.time > 0 else float("inf")

    def to_dict(self, track: bool = False) -> dict:
        """JSON-ready dict (SI; ``track`` included only on request)."""
        d = {
            "schema": "rovsim.traverse_result/1",
            "mode": self.mode,
            "status": self.status,
            "time_s": self.time,
            "distance_m": self.distance,
            "straight_distance_m": self.straight_distance,
            "nominal_velocity_m_s": self.nominal_velocity,
            "counts": {c: int(self.counts[c]) for c in CLASSES},
            "delays_s": {c: float(self.delays[c]) for c in CLASSES},
            "info": dict(self.info),
        }
        if track and self.track is not None:
            d["track_m"] = np.asarray(self.track).tolist()
        return d


@dataclass(frozen=True)
class TraverseBatch:
    """Replicated traverses: arrays over replicates.

    Attributes
    ----------
    mode : str
    nominal_velocity : float
        [m/s].
    time, distance, straight_distance : ndarray, shape (n,)
        [s], [m], [m].
    counts, delays : dict
        Class -> ndarray (n,) of counts [-] and delays [s].
    status : ndarray of str, shape (n,)
    first_replicate : int
        Index of the first replicate (its ``SeedSequence`` spawn key).
    traversability : dict
        The limits used (``Traversability.to_dict()``).
    info : dict
        Per-replicate diagnostics (lists).
    """

    mode: str
    nominal_velocity: float
    time: np.ndarray
    distance: np.ndarray
    straight_distance: np.ndarray
    counts: dict
    delays: dict
    status: np.ndarray
    first_replicate: int = 0
    traversability: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_results(cls, results, mode, nominal_velocity, first_replicate=0, traversability=None) -> "TraverseBatch":
        """Stack :class:`TraverseResult` objects."""
        results = list(results)
        keys = sorted({k for r in results for k in r.info})
        return cls(
            mode=mode,
            nominal_velocity=float(nominal_velocity),
            time=np.array([r.time for r in results], float),
            distance=np.array([r.distance for r in results], float),
            straight_distance=np.array([r.straight_distance for r in results], float),
            counts={c: np.array([r.counts[c] for r in results], np.int64) for c in CLASSES},
            delays={c: np.array([r.delays[c] for r in results], float) for c in CLASSES},
            status=np.array([r.status for r in results], dtype=object),
            first_replicate=int(first_replicate),
            traversability=dict(traversability or {}),
            info={k: [r.info.get(k) for r in results] for k in keys},
        )

    @property
    def n(self) -> int:
        return int(self.time.size)

    @property
    def ok(self) -> np.ndarray:
        """Replicates that finished (status "ok")."""
        return self.status == "ok"

    def replicate(self, i: int) -> TraverseResult:
        """Replicate ``i`` (0-based within this batch) as a :class:`TraverseResult`."""
        return TraverseResult(
            float(self.time[i]), float(self.distance[i]), float(self.straight_distance[i]),
            {c: int(self.counts[c][i]) for c in CLASSES}, {c: float(self.delays[c][i]) for c in CLASSES},
            self.nominal_velocity, self.mode, str(self.status[i]), {k: v[i] for k, v in self.info.items()},
        )

    # -- estimators -------------------------------------------------------------
    def mean_time(self):
        """Mean time and its standard error [s] over the finished replicates."""
        t = self.time[self.ok]
        if t.size == 0:
            return float("nan"), float("nan")
        se = float(t.std(ddof=1) / math.sqrt(t.size)) if t.size > 1 else float("nan")
        return float(t.mean()), se

    def eslv(self, level: float = 0.95) -> dict:
        """Simulated ESLV = straight distance / mean time (Eq. 3.8) with a CI.

        The interval is the normal-theory interval for E[T] mapped through
        D / E[T] (a monotone map, so coverage is kept).  Replicates that did
        not finish are excluded and counted in ``n_not_ok``; with any of them
        the estimate is biased and says so.
        """
        from scipy.stats import norm

        ok = self.ok
        n_ok = int(ok.sum())
        if n_ok == 0:
            return {"eslv": 0.0, "lo": 0.0, "hi": 0.0, "se": float("nan"), "n": 0, "n_not_ok": int(self.n)}
        D = float(self.straight_distance[ok].mean())
        T, se = self.mean_time()
        z = float(norm.ppf(0.5 + level / 2))
        lo_t, hi_t = T - z * se, T + z * se
        return {
            "eslv": D / T,
            "lo": D / hi_t if np.isfinite(se) else float("nan"),
            "hi": (D / lo_t if lo_t > 0 else float("inf")) if np.isfinite(se) else float("nan"),
            "se": D * se / T**2,
            "n": n_ok,
            "n_not_ok": int(self.n - n_ok),
            "level": level,
        }

    def per_class(self) -> dict:
        """Per-class ratio estimates with delta-method standard errors.

        ``N`` = Σ counts / Σ distance driven [1/m] (the thesis's N per metre of
        path, Table 3.4), ``T_hat`` = Σ delays / Σ counts [s] and
        ``NT`` = Σ delays / Σ straight distance [s/m].
        """
        ok = self.ok
        out = {}
        x = self.distance[ok]
        D = self.straight_distance[ok]
        for c in CLASSES:
            y = self.counts[c][ok].astype(float)
            z = self.delays[c][ok]
            out[c] = {
                "N": _ratio(y, x),
                "T_hat": _ratio(z, y),
                "NT": _ratio(z, D),
                "count_mean": float(y.mean()) if y.size else float("nan"),
            }
        return out

    def to_dict(self, per_replicate: bool = False) -> dict:
        """JSON-ready summary (SI)."""
        T, se = self.mean_time()
        d = {
            "schema": "rovsim.traverse_batch/1",
            "mode": self.mode,
            "n_replicates": self.n,
            "first_replicate": self.first_replicate,
            "nominal_velocity_m_s": self.nominal_velocity,
            "traversability": self.traversability,
            "straight_distance_m": float(self.straight_distance.mean()) if self.n else float("nan"),
            "mean_time_s": T,
            "mean_time_se_s": se,
            "mean_distance_m": float(self.distance[self.ok].mean()) if self.ok.any() else float("nan"),
            "eslv": self.eslv(),
            "per_class": {c: {k: (list(v) if isinstance(v, tuple) else v) for k, v in e.items()} for c, e in self.per_class().items()},
            "status_counts": {s: int((self.status == s).sum()) for s in sorted(set(self.status.tolist()))},
        }
        if per_replicate:
            d["replicates"] = [self.replicate(i).to_dict() for i in range(self.n)]
        return d


def _ratio(y, x):
    """Ratio estimator Σy/Σx and its delta-method standard error (value, se)."""
    n = y.size
    sx = float(x.sum())
    if n == 0 or sx == 0:
        return (float("nan"), float("nan"))
    r = float(y.sum()) / sx
    if n < 2:
        return (r, float("nan"))
    xb = sx / n
    resid = y - r * x
    se = float(np.sqrt(resid.var(ddof=1) / n) / xb)
    return (r, se)


# ----------------------------------------------------------------------------
# Shared parameter handling
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class _Params:
    v: float
    patch: float
    width: float
    theta_up: float
    theta_dn: float
    bump_limit: float
    ditch_limit: float
    k_slope: float
    t_star_bump: float
    t_star_ditch: float


def _check_traversability(trav, design) -> Traversability:
    if trav is None:
        return Traversability.analytic(design)
    if not isinstance(trav, Traversability):
        raise TraverseError(f"traversability must be a rovsim.sim.traversability.Traversability or None, not {type(trav).__name__}")
    bad = [(n, getattr(trav, n)) for n in ("theta_up", "theta_dn", "bump_limit", "ditch_limit")
           if not (np.isfinite(getattr(trav, n)) and getattr(trav, n) > 0)]
    if trav.rock_limit is not None and not (np.isfinite(trav.rock_limit) and trav.rock_limit > 0):
        bad.append(("rock_limit", trav.rock_limit))
    if bad:
        raise TraverseError("traversability: " + "; ".join(f"{n} = {v!r} must be finite and > 0" for n, v in bad))
    return trav


def _params(design, mission, trav: Traversability) -> _Params:
    vals = design.to_array()
    if vals.ndim != 1 or not np.all(np.isfinite(vals)):
        raise TraverseError("design: every variable must be a finite scalar (one design per traverse)")
    v = float(mission.constants.velocity_factor * (2.0 * design.h + design.L))  # Table E.1: v = 2(2h + L)
    if not v > 0:
        raise TraverseError(f"design: nominal velocity v = 2(2h + L) = {v!r} m/s must be > 0")
    return _Params(
        v=v, patch=float(design.B), width=float(design.C + 2.0 * design.b_w),
        theta_up=float(trav.theta_up), theta_dn=float(trav.theta_dn),
        bump_limit=float(trav.rock_or_bump_limit), ditch_limit=float(trav.ditch_limit),
        k_slope=float(mission.delays.k_slope), t_star_bump=float(mission.delays.t_star_bump),
        t_star_ditch=float(mission.delays.t_star_ditch),
    )


def _check_distance(distance) -> float:
    try:
        D = float(distance)
    except (TypeError, ValueError):
        raise TraverseError(f"distance {distance!r} must be a number of metres") from None
    if not (np.isfinite(D) and D > 0):
        raise TraverseError(f"distance {distance!r} m must be finite and > 0")
    return D


def _check_n(n) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise TraverseError(f"n_replicates {n!r} must be an integer >= 1")
    return int(n)


def analytic_reference(design, mission, traversability=None) -> dict:
    """The closed form for the limits actually used: Table 3.4 N and T̂, K_c, K_m,
    ESLV (Eq. 3.15) and E[T] per metre (Eq. D.12).

    With ``traversability=None`` (the design's own limits) this equals
    ``rovsim.evaluate(design, mission)``'s ESLV terms.
    """
    trav = _check_traversability(traversability, design)
    p = _params(design, mission, trav)
    t = mission.terrain
    cls = es.obstacle_classes(
        v=p.v, patch=p.patch, width=p.width, theta_up=p.theta_up, theta_dn=p.theta_dn, slope_sigma=t.slope_sigma,
        h=p.bump_limit, L=p.ditch_limit, bump_L=t.bump_L, bump_s=t.bump_s, ditch_L=t.ditch_L, ditch_s=t.ditch_s,
        k_slope=p.k_slope, t_star_bump=p.t_star_bump, t_star_ditch=p.t_star_ditch, slope_mean=t.slope_mean,
    )
    res = es.eslv(p.v, cls)
    return {
        "nominal_velocity": p.v,
        "eslv": float(res.eslv),
        "finite": bool(res.finite),
        "K_c": float(res.K_c),
        "K_m": float(res.K_m),
        "K": {c: float(res.K[c]) for c in CLASSES},
        "N": {c: float(cls.N[c]) for c in CLASSES},
        "T_hat": {c: float(cls.T_hat[c]) for c in CLASSES},
        "time_per_m": float(es.expected_time(1.0, p.v, res.K_c, res.K_m)),
    }


def _progress(total, progress, desc):
    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="rep", leave=False)


def _run_batch(iterator, n, mode, v, first, trav, progress, on_result, desc):
    bar = _progress(n, progress, desc)
    results = []
    try:
        for r in iterator:
            results.append(r)
            if on_result is not None:
                on_result(len(results) - 1 + first, r)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return TraverseBatch.from_results(results, mode, v, first, trav.to_dict())


# ----------------------------------------------------------------------------
# Thesis mode
# ----------------------------------------------------------------------------
def thesis_replicate(design, mission, distance, seed, traversability=None, *, max_extra_factor: float = 100.0,
                     max_layers: int = 100000) -> TraverseResult:
    """One thesis-mode traverse of ``distance`` [m] with its own ``seed`` (a SeedSequence or int).

    The cascade (App. D): layer 0 is the straight distance D; layer i+1 is the
    extra distance of the detours of layer i, exposed to the same statistics.
    E[time] = (D/v)(1 + K_c)/(1 - K_m) (Eq. D.12).
    """
    trav = _check_traversability(traversability, design)
    p = _params(design, mission, trav)
    D = _check_distance(distance)
    terrain = RenewalTerrain.from_mission(design, mission)
    return _thesis_one(terrain, p, D, np.random.default_rng(seed), max_extra_factor, max_layers)


def _thesis_one(terrain: RenewalTerrain, p: _Params, D: float, gen, max_extra_factor, max_layers) -> TraverseResult:
    counts = np.zeros(8, np.int64)
    sums = np.zeros(8)
    x = D
    extra_total = 0.0
    layers = 0
    status = "ok"
    limit = max_extra_factor * D
    while x > 0.0:
        if layers >= max_layers or extra_total > limit:
            status = "diverged"
            break
        c, s = terrain.sample(gen, x, p.theta_up, p.theta_dn, p.bump_limit, p.ditch_limit)
        counts += c
        sums += s
        # extra distance of this layer's detours: Δ per avoided patch (Eq. 3.7 x v), (π-2)y/2 per obstacle (Eq. 3.3)
        x = p.patch * float(c[_I["usm"]] + c[_I["dsm"]]) + float(es.detour_obstacle(s[_I["bm"]] + s[_I["dm"]]))
        extra_total += x
        layers += 1
    delays = _thesis_delays(counts, sums, p)
    driven = D + extra_total
    time = driven / p.v + delays["usc"] + delays["bc"] + delays["dc"] if status == "ok" else float("inf")
    return TraverseResult(time, driven, D, {c: int(counts[_I[c]]) for c in CLASSES}, delays, p.v, "thesis", status, {"layers": layers})


def _thesis_delays(counts, sums, p: _Params) -> dict:
    """Per-class delays [s] from counts and size sums (every delay is linear in size)."""
    return {
        "usc": float(es.delay_uphill_slope(sums[_I["usc"]], p.theta_up, p.patch, p.v, p.k_slope)),  # Eq. (3.5)
        "usm": float(counts[_I["usm"]] * es.delay_avoid_slope(p.patch, p.v)),  # Eq. (3.7)
        "dsc": 0.0,  # Eq. (3.6)
        "dsm": float(counts[_I["dsm"]] * es.delay_avoid_slope(p.patch, p.v)),  # Eq. (3.7)
        "bc": float(es.delay_traversable_obstacle(sums[_I["bc"]], p.bump_limit, p.t_star_bump)),  # Eq. (3.2)
        "bm": float(es.delay_avoid_obstacle(sums[_I["bm"]], p.v)),  # Eq. (3.4)
        "dc": float(es.delay_traversable_obstacle(sums[_I["dc"]], p.ditch_limit, p.t_star_ditch)),  # Eq. (3.2)
        "dm": float(es.delay_avoid_obstacle(sums[_I["dm"]], p.v)),  # Eq. (3.4)
    }


def iter_thesis(design, mission, distance, n_replicates, rng=None, traversability=None, *, first_replicate: int = 0,
                max_extra_factor: float = 100.0):
    """Yield thesis-mode :class:`TraverseResult` replicates one by one (for streaming and resumable runs)."""
    trav = _check_traversability(traversability, design)
    p = _params(design, mission, trav)
    D = _check_distance(distance)
    n = _check_n(n_replicates)
    _check_factor(max_extra_factor)
    terrain = RenewalTerrain.from_mission(design, mission)
    for ss in replicate_seeds(rng, n, first_replicate):
        yield _thesis_one(terrain, p, D, np.random.default_rng(ss), max_extra_factor, 100000)


def _check_factor(f):
    if not (isinstance(f, (int, float)) and np.isfinite(f) and f > 0):
        raise TraverseError(f"max_extra_factor {f!r} must be a finite number > 0")


def simulate_thesis(design, mission, distance, n_replicates, rng=None, traversability=None, *, first_replicate: int = 0,
                    max_extra_factor: float = 100.0, progress=None, on_result=None) -> TraverseBatch:
    """Thesis-mode Monte Carlo: ``n_replicates`` traverses of a straight ``distance``.

    Parameters
    ----------
    design : RobotDesign
    mission : Mission
    distance : float
        Straight-line distance D [m].
    n_replicates : int
    rng : int, SeedSequence, Generator or None
        Root seed; replicate i uses child i (:func:`rovsim.sim.sampling.replicate_seeds`).
    traversability : Traversability or None
        Limits deciding cross or avoid; None = the design's own (analytic).
    first_replicate : int
        Spawn index of the first replicate (run replicate i alone with
        ``first_replicate=i, n_replicates=1``).
    max_extra_factor : float
        A replicate whose cascade has added more than this many times D is
        stopped and marked "diverged" (time = inf): K_m >= 1.
    progress : bool or None
        tqdm progress bar; None shows it only on a terminal.
    on_result : callable or None
        Called as ``on_result(index, TraverseResult)`` as each replicate
        finishes (to persist results of long runs).

    Returns
    -------
    TraverseBatch
    """
    trav = _check_traversability(traversability, design)
    p = _params(design, mission, trav)
    it = iter_thesis(design, mission, distance, n_replicates, rng, trav, first_replicate=first_replicate, max_extra_factor=max_extra_factor)
    return _run_batch(it, _check_n(n_replicates), "thesis", p.v, first_replicate, trav, progress, on_result, "thesis traverse")


# ----------------------------------------------------------------------------
# Map mode: geometry of detours (leg frame: t along A->B, y to the left)
# ----------------------------------------------------------------------------
_EPS = 1e-12  # [m] geometric tolerance (coordinates are O(1e4) m at most: float64 resolves 1e-12 m)
_HUG_TOL = 1e-9  # [m] a path within this of a disc's boundary hugs it rather than touching it


def _upper_envelope(g, t, d, R, lo, hi):
    """Upper envelope paths of groups of discs above the line y = 0.

    For group k the path runs from (lo_k, 0) to (hi_k, 0) along
    y(t) = max(0, max_i [d_i + sqrt(R_i^2 - (t - t_i)^2)]) over the discs i of
    the group, with sideways steps where a disc's profile begins or ends.

    Parameters
    ----------
    g : ndarray of int
        Group of each disc (0..G-1); groups' spans [lo, hi] are disjoint and
        increasing with k.
    t, d, R : ndarray
        Disc centres (leg frame) and radii [m].
    lo, hi : ndarray, shape (G,)
        Group spans [m].

    Returns
    -------
    pieces : dict of arrays
        Pieces in path order: ``group``, ``kind``, ``x0, y0, x1, y1`` and arc
        parameters ``cx, cy, r, a0, a1``, ``owner`` (disc index or -1).
    length : ndarray, shape (G,)
        Path length of each group [m].
    """
    G = lo.size
    n = t.size
    e0 = t - R
    e1 = t + R
    # --- special points: where the envelope's structure can change ---
    sp_g = [np.arange(G), np.arange(G), g, g]
    sp_t = [lo, hi, e0, e1]
    z = (d < 0) & (-d < R)  # caps that dip below the line cross it twice
    if np.any(z):
        h = np.sqrt(R[z] ** 2 - d[z] ** 2)
        sp_g += [g[z], g[z]]
        sp_t += [t[z] - h, t[z] + h]
    order = np.lexsort((e0, g))
    for k in range(1, n):
        # discs sorted by (group, start): once no disc overlaps its k-th successor
        # in the same group, no disc overlaps any later one either
        i, j = order[:-k], order[k:]
        m = (e0[j] < e1[i]) & (g[i] == g[j])
        if not np.any(m):
            break
        ii, jj = i[m], j[m]
        px, py = _circle_intersections(t[ii], d[ii], R[ii], t[jj], d[jj], R[jj])
        for qx, qy in ((px[0], py[0]), (px[1], py[1])):
            good = np.isfinite(qx) & (qy >= d[ii] - _EPS) & (qy >= d[jj] - _EPS)
            sp_g.append(g[ii][good])
            sp_t.append(qx[good])
    sg = np.concatenate(sp_g).astype(np.int64)
    st = np.concatenate(sp_t)
    st = np.clip(st, lo[sg], hi[sg])
    o = np.lexsort((st, sg))
    sg, st = sg[o], st[o]
    # --- elementary intervals between consecutive special points of a group ---
    same = sg[1:] == sg[:-1]
    wide = (st[1:] - st[:-1]) > _EPS
    keep = same & wide
    ia = st[:-1][keep]
    ib = st[1:][keep]
    ig = sg[:-1][keep]
    mid = 0.5 * (ia + ib)
    # --- owner of each interval: the disc with the highest profile at its midpoint ---
    best = np.zeros(mid.size)
    owner = np.full(mid.size, -1, np.int64)
    if n and mid.size:
        # intervals are sorted by (group, t) and spans are disjoint and increasing,
        # so mid is sorted; a disc covers the midpoints strictly inside its extent
        s0 = np.searchsorted(mid, e0, side="right")
        s1 = np.searchsorted(mid, e1, side="left")
        rows, cols = ct._ranges_to_pairs(s0, s1)
        ok = ig[cols] == g[rows]
        rows, cols = rows[ok], cols[ok]
        val = d[rows] + np.sqrt(np.maximum(R[rows] ** 2 - (mid[cols] - t[rows]) ** 2, 0.0))
        np.maximum.at(best, cols, val)
        win = (val >= best[cols]) & (val > 0.0)
        owner[cols[win]] = rows[win]
    # --- merge runs of the same owner ---
    if mid.size:
        newrun = np.ones(mid.size, bool)
        newrun[1:] = (owner[1:] != owner[:-1]) | (ig[1:] != ig[:-1])
        starts = np.nonzero(newrun)[0]
        ends = np.append(starts[1:], mid.size) - 1
        ra, rb, rg, ro = ia[starts], ib[ends], ig[starts], owner[starts]
    else:
        ra = rb = np.zeros(0)
        rg = ro = np.zeros(0, np.int64)
    ya = _profile(ro, ra, t, d, R)
    yb = _profile(ro, rb, t, d, R)
    # --- pieces: [step] run [step] run ... [step] per group ---
    nr = ra.size
    first = np.ones(nr, bool)
    first[1:] = rg[1:] != rg[:-1]
    last = np.ones(nr, bool)
    last[:-1] = rg[1:] != rg[:-1]
    prev_y = np.empty(nr)
    prev_y[first] = 0.0
    prev_y[~first] = yb[np.nonzero(~first)[0] - 1]
    prev_o = np.full(nr, -1, np.int64)
    prev_o[~first] = ro[np.nonzero(~first)[0] - 1]
    # step before run r at t = ra[r] from prev_y to ya
    step = np.abs(ya - prev_y) > _EPS
    step_owner = np.where(ya >= prev_y, ro, prev_o)
    end_step = last & (np.abs(yb) > _EPS)
    P = {k2: [] for k2 in ("group", "seq", "kind", "x0", "y0", "x1", "y1", "cx", "cy", "r", "a0", "a1", "owner")}

    def add(mask, gg, seq, kind, x0, y0, x1, y1, cx, cy, r, a0, a1, own):
        P["group"].append(gg[mask]); P["seq"].append(seq[mask]); P["kind"].append(np.full(int(mask.sum()), kind, np.int8))
        for key, val in (("x0", x0), ("y0", y0), ("x1", x1), ("y1", y1), ("cx", cx), ("cy", cy), ("r", r), ("a0", a0), ("a1", a1), ("owner", own)):
            P[key].append(np.broadcast_to(val, mask.shape)[mask])

    seq = np.arange(nr) * 3
    nan = np.full(nr, np.nan)
    add(step, rg, seq, ct.SEGMENT, ra, prev_y, ra, ya, nan, nan, nan, nan, nan, step_owner)
    line = ro < 0
    add(line, rg, seq + 1, ct.SEGMENT, ra, 0.0, rb, 0.0, nan, nan, nan, nan, nan, ro)
    arc = ~line
    oc = np.where(arc, ro, 0)
    if n:
        al = np.arccos(np.clip((ra - t[oc]) / R[oc], -1.0, 1.0))
        be = np.arccos(np.clip((rb - t[oc]) / R[oc], -1.0, 1.0))
        add(arc, rg, seq + 1, ct.ARC, t[oc] + R[oc] * np.cos(al), d[oc] + R[oc] * np.sin(al), t[oc] + R[oc] * np.cos(be),
            d[oc] + R[oc] * np.sin(be), t[oc], d[oc], R[oc], al, be, ro)
    add(end_step, rg, seq + 2, ct.SEGMENT, rb, yb, rb, 0.0, nan, nan, nan, nan, nan, ro)
    pieces = {k2: np.concatenate(v) if v else np.zeros(0) for k2, v in P.items()}
    o = np.lexsort((pieces["seq"], pieces["group"]))
    pieces = {k2: v[o] for k2, v in pieces.items()}
    pieces["group"] = pieces["group"].astype(np.int64)
    pieces["owner"] = pieces["owner"].astype(np.int64)
    plen = np.where(pieces["kind"] == ct.ARC, np.abs(pieces["a1"] - pieces["a0"]) * pieces["r"],
                    np.hypot(pieces["x1"] - pieces["x0"], pieces["y1"] - pieces["y0"]))
    length = np.bincount(pieces["group"], weights=plen, minlength=G) if plen.size else np.zeros(G)
    # groups whose span has no positive-length interval are just their line
    length = np.where(length > 0, length, hi - lo)
    return pieces, length


def _taut(pieces, G, lo, hi, step_angle):
    """Taut string over each group's upper envelope (its concave majorant).

    The envelope's arcs are replaced by their circumscribed tangent polygons
    (vertices every ``step_angle`` [rad]; the polygon lies outside the disc and
    is longer than the arc by a factor tan(δ/2)/(δ/2), 1 + δ²/12), then the
    upper convex hull of each group's vertices from (lo, 0) to (hi, 0) is taken
    by removing, in vectorised passes, every vertex on or below the chord of
    its neighbours (such a vertex is never on the hull, so removing all of
    them at once is safe).  The result lies on or above the envelope, so it
    keeps clear of every disc of the group.

    Returns the hull as straight pieces (dict of arrays, path order) and the
    length of each group's path [m].
    """
    kind = pieces["kind"]
    grp = pieces["group"]
    own = pieces["owner"]
    vx, vy, vg, vo, vs = [], [], [], [], []  # vertex x, y, group, owner, sequence key
    seq = np.arange(kind.size) * 1024
    seg = kind == ct.SEGMENT
    for x, y, k in ((pieces["x0"], pieces["y0"], 0), (pieces["x1"], pieces["y1"], 1023)):
        vx.append(x[seg]); vy.append(y[seg]); vg.append(grp[seg]); vo.append(own[seg]); vs.append(seq[seg] + k)
    arc = np.nonzero(kind == ct.ARC)[0]
    if arc.size:
        a0, a1 = pieces["a0"][arc], pieces["a1"][arc]
        nseg = np.maximum(1, np.ceil(np.abs(a1 - a0) / step_angle)).astype(np.int64)
        # end points on the circle
        for ang, k in ((a0, 0), (a1, 1023)):
            vx.append(pieces["cx"][arc] + pieces["r"][arc] * np.cos(ang)); vy.append(pieces["cy"][arc] + pieces["r"][arc] * np.sin(ang))
            vg.append(grp[arc]); vo.append(own[arc]); vs.append(seq[arc] + k)
        # tangent-polygon corners at the middle of each sub-arc
        rows, cols = ct._ranges_to_pairs(np.zeros(arc.size, np.int64), nseg)
        delta = (a1 - a0)[rows] / nseg[rows]
        ang = a0[rows] + (cols + 0.5) * delta
        rr = pieces["r"][arc][rows] / np.cos(0.5 * delta)
        vx.append(pieces["cx"][arc][rows] + rr * np.cos(ang)); vy.append(pieces["cy"][arc][rows] + rr * np.sin(ang))
        vg.append(grp[arc][rows]); vo.append(own[arc][rows]); vs.append(seq[arc][rows] + 1 + cols)
    # the fixed end points of every group
    gi = np.arange(G)
    vx += [lo, hi]; vy += [np.zeros(G), np.zeros(G)]; vg += [gi, gi]; vo += [np.full(G, -1), np.full(G, -1)]
    vs += [np.full(G, -1), np.full(G, 1 << 60)]
    vx, vy, vg, vo, vs = (np.concatenate(v) for v in (vx, vy, vg, vo, vs))
    o = np.lexsort((vs, vg))
    vx, vy, vg, vo = vx[o], vy[o], vg[o], vo[o].astype(np.int64)
    fixed = np.zeros(vx.size, bool)
    fixed[0] = fixed[-1] = True
    fixed[1:] |= vg[1:] != vg[:-1]
    fixed[:-1] |= vg[1:] != vg[:-1]
    alive = np.arange(vx.size)
    while True:
        a, b, c = alive[:-2], alive[1:-1], alive[2:]
        cross = (vx[c] - vx[a]) * (vy[b] - vy[a]) - (vy[c] - vy[a]) * (vx[b] - vx[a])
        drop = (cross <= 1e-15) & ~fixed[b]
        if not np.any(drop):
            break
        keep = np.ones(alive.size, bool)
        keep[1:-1] = ~drop
        alive = alive[keep]
    i, j = alive[:-1], alive[1:]
    same = vg[i] == vg[j]
    i, j = i[same], j[same]
    longer = np.hypot(vx[j] - vx[i], vy[j] - vy[i]) > _EPS
    i, j = i[longer], j[longer]
    owner = np.where(vy[j] >= vy[i], vo[j], vo[i])
    owner = np.where((vy[i] == 0) & (vy[j] == 0), -1, owner)
    n = i.size
    nan = np.full(n, np.nan)
    out = {"group": vg[i], "seq": np.arange(n), "kind": np.zeros(n, np.int8), "x0": vx[i], "y0": vy[i], "x1": vx[j], "y1": vy[j],
           "cx": nan, "cy": nan, "r": nan, "a0": nan, "a1": nan, "owner": owner}
    plen = np.hypot(vx[j] - vx[i], vy[j] - vy[i])
    length = np.bincount(vg[i], weights=plen, minlength=G) if n else np.zeros(G)
    return out, np.where(length > 0, length, hi - lo)


def _profile(owner, x, t, d, R):
    """Envelope height at x for a run owned by disc ``owner`` (-1: the line)."""
    o = np.where(owner >= 0, owner, 0)
    if t.size == 0:
        return np.zeros(x.size)
    y = d[o] + np.sqrt(np.maximum(R[o] ** 2 - (x - t[o]) ** 2, 0.0))
    return np.where(owner >= 0, y, 0.0)


def _circle_intersections(x1, y1, r1, x2, y2, r2):
    """Both intersection points of circle pairs (NaN where they do not intersect)."""
    dx = x2 - x1
    dy = y2 - y1
    dd = np.hypot(dx, dy)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):  # near-concentric pairs: a -> inf, h2 -> -inf, not ok
        a = (r1 * r1 - r2 * r2 + dd * dd) / (2.0 * dd)
        h2 = r1 * r1 - a * a
        ok = (dd > 0) & (h2 >= 0)
        h = np.sqrt(np.where(ok, h2, np.nan))
        mx = x1 + a * dx / dd
        my = y1 + a * dy / dd
        ux = -dy / dd
        uy = dx / dd
    return (mx + h * ux, mx - h * ux), (my + h * uy, my - h * uy)


def _reflect(pieces):
    """Mirror pieces in the line y = 0."""
    q = dict(pieces)
    for k in ("y0", "y1", "cy"):
        q[k] = -pieces[k]
    q["a0"] = -pieces["a0"]
    q["a1"] = -pieces["a1"]
    return q


def _to_path(pieces) -> ct.Path2D:
    return ct.Path2D(pieces["kind"].astype(np.int8), pieces["x0"], pieces["y0"], pieces["x1"], pieces["y1"], pieces["cx"],
                     pieces["cy"], pieces["r"], pieces["a0"], pieces["a1"], pieces["owner"].astype(np.int64))


def detour_envelope(t, d, R, lo=None, hi=None, side=0, detour="hug", step_angle=math.radians(6.0)):
    """Detour round one group of blocked discs (leg frame), for inspection and tests.

    Parameters
    ----------
    t, d, R : array_like
        Disc centres along/left of the line and radii [m] (already inflated).
    lo, hi : float or None
        Where the robot leaves and rejoins its line [m]; default the group's extent.
    side : int
        +1 left (upper envelope), -1 right, 0 the shorter.
    detour : {"hug", "taut"}
        "hug": the group's outline; "taut": the taut string over it, as the
        map agent drives it (arcs as tangent polygons with ``step_angle``
        [rad] corners).

    Returns
    -------
    path : Path2D
        The detour from (lo, 0) to (hi, 0).
    extra : float
        Path length minus (hi - lo) [m].
    """
    t, d, R = (np.atleast_1d(np.asarray(v, float)) for v in (t, d, R))
    lo = float(np.min(t - R)) if lo is None else float(lo)
    hi = float(np.max(t + R)) if hi is None else float(hi)
    g = np.zeros(t.size, np.int64)
    best = None
    for s in ((1, -1) if side == 0 else (side,)):
        pcs, length = _upper_envelope(g, t, s * d, R, np.array([lo]), np.array([hi]))
        if detour == "taut":
            pcs, length = _taut(pcs, 1, np.array([lo]), np.array([hi]), step_angle)
        elif detour != "hug":
            raise TraverseError(f"detour = {detour!r}: allowed 'hug' or 'taut'")
        if s < 0:
            pcs = _reflect(pcs)
        if best is None or length[0] < best[1]:
            best = (pcs, float(length[0]))
    return _to_path(best[0]), best[1] - (hi - lo)


# ----------------------------------------------------------------------------
# Map mode: slope cells along a path
# ----------------------------------------------------------------------------
def _cell_chords(path: ct.Path2D, a: float):
    """Split a world-frame path into chords inside square cells of side ``a``.

    Returns arrays in path order: piece index, cell ix, iy, chord length [m],
    entry point (x, y) and exit point (x, y) [m].
    """
    if path.n == 0:
        z = np.zeros(0)
        zi = np.zeros(0, np.int64)
        return zi, zi, zi, z, z, z, z, z
    pc, pf = [np.arange(path.n), np.arange(path.n)], [np.zeros(path.n), np.ones(path.n)]
    seg = np.nonzero(path.kind == ct.SEGMENT)[0]
    arc = np.nonzero(path.kind == ct.ARC)[0]
    # straight pieces: crossings of the grid lines x = i a and y = j a
    for c0, c1 in ((path.x0, path.x1), (path.y0, path.y1)):
        if seg.size == 0:
            break
        p0, p1 = c0[seg], c1[seg]
        lo = np.ceil(np.minimum(p0, p1) / a).astype(np.int64)
        hi = np.floor(np.maximum(p0, p1) / a).astype(np.int64) + 1
        rows, cols = ct._ranges_to_pairs(lo, hi)
        if rows.size:
            den = (p1 - p0)[rows]
            with np.errstate(invalid="ignore", divide="ignore"):
                f = (cols * a - p0[rows]) / den
            ok = np.isfinite(f) & (f > 0) & (f < 1)
            pc.append(seg[rows[ok]])
            pf.append(f[ok])
    # arcs: crossings of the circle with the grid lines, inside the swept angles
    if arc.size:
        cx, cy, r, a0, a1 = path.cx[arc], path.cy[arc], path.r[arc], path.a0[arc], path.a1[arc]
        for cc, use_cos in ((cx, True), (cy, False)):
            lo = np.ceil((cc - r) / a).astype(np.int64)
            hi = np.floor((cc + r) / a).astype(np.int64) + 1
            rows, cols = ct._ranges_to_pairs(lo, hi)
            if rows.size == 0:
                continue
            q = np.clip((cols * a - cc[rows]) / r[rows], -1.0, 1.0)
            if use_cos:
                base = np.arccos(q)
                cands = (base, -base)
            else:
                base = np.arcsin(q)
                cands = (base, np.pi - base)
            amin = np.minimum(a0, a1)[rows]
            span = np.abs(a1 - a0)[rows]
            for b in cands:
                rel = np.mod(b - amin, 2 * np.pi)
                ok = (rel > 0) & (rel < span)
                ang = amin + rel
                with np.errstate(invalid="ignore", divide="ignore"):
                    f = (ang - a0[rows]) / (a1 - a0)[rows]
                ok &= np.isfinite(f)
                pc.append(arc[rows[ok]])
                pf.append(f[ok])
    pc = np.concatenate(pc)
    pf = np.concatenate(pf)
    o = np.lexsort((pf, pc))
    pc, pf = pc[o], pf[o]
    same = pc[1:] == pc[:-1]
    i0 = np.nonzero(same)[0]
    piece = pc[i0]
    f0, f1 = pf[i0], pf[i0 + 1]
    keep = f1 - f0 > 0
    piece, f0, f1 = piece[keep], f0[keep], f1[keep]
    x0, y0 = _point_at(path, piece, f0)
    x1, y1 = _point_at(path, piece, f1)
    xm, ym = _point_at(path, piece, 0.5 * (f0 + f1))
    lens = path.lengths[piece] * (f1 - f0)
    ix = np.floor(xm / a).astype(np.int64)
    iy = np.floor(ym / a).astype(np.int64)
    keep = lens > _EPS
    return piece[keep], ix[keep], iy[keep], lens[keep], x0[keep], y0[keep], x1[keep], y1[keep]


def _point_at(path: ct.Path2D, piece, f):
    isarc = path.kind[piece] == ct.ARC
    ang = path.a0[piece] + f * (path.a1[piece] - path.a0[piece])
    xs = path.x0[piece] + f * (path.x1[piece] - path.x0[piece])
    ys = path.y0[piece] + f * (path.y1[piece] - path.y0[piece])
    xa = path.cx[piece] + path.r[piece] * np.cos(ang)
    ya = path.cy[piece] + path.r[piece] * np.sin(ang)
    return np.where(isarc, xa, xs), np.where(isarc, ya, ys)


def _runs(ix, iy):
    """Start index of each run of consecutive chords in the same cell."""
    if ix.size == 0:
        return np.zeros(0, np.int64)
    new = np.ones(ix.size, bool)
    new[1:] = (ix[1:] != ix[:-1]) | (iy[1:] != iy[:-1])
    return np.nonzero(new)[0]


# ----------------------------------------------------------------------------
# Map mode: the agent
# ----------------------------------------------------------------------------
class _MapLeg:
    """State of one map-mode leg (internal)."""

    def __init__(self, p: _Params, tmap: TerrainMap, A, B, rng, record_track, chunk_length, lookahead, band,
                 max_band, max_rounds, detour="taut", step_angle=math.radians(6.0)):
        self.p = p
        self.detour = detour
        self.step_angle = step_angle
        self.map = tmap
        self.A = np.asarray(A, float)
        self.B = np.asarray(B, float)
        delta = self.B - self.A
        self.D = float(np.hypot(*delta))
        self.heading = math.atan2(delta[1], delta[0]) if self.D > 0 else 0.0
        self.u = np.array([math.cos(self.heading), math.sin(self.heading)])
        self.nrm = np.array([-self.u[1], self.u[0]])
        self.rng = rng
        self.record_track = record_track
        self.chunk_length = chunk_length
        self.lookahead0 = lookahead
        self.band0 = band
        self.max_band = max_band
        self.max_rounds = max_rounds
        self.w = p.width
        self.a = tmap.slope_cell
        self.reach = 0.5 * self.w + max(tmap.reach(BUMP), tmap.reach(DITCH))
        self.cellA = (int(math.floor(self.A[0] / self.a)), int(math.floor(self.A[1] / self.a)))
        self.cellB = (int(math.floor(self.B[0] / self.a)), int(math.floor(self.B[1] / self.a)))
        # accumulators
        self.driven = 0.0
        self.counts = dict.fromkeys(CLASSES, 0)
        self.delays = dict.fromkeys(CLASSES, 0.0)
        self.extra = dict.fromkeys(CLASSES, 0.0)
        self.chords = []  # (ix, iy, gain, length) per committed chunk
        self.prev_touched = np.zeros(0, np.int64)
        self.tracks = []
        self.info = {"groups": 0, "growth_rounds": 0, "chunks": 0, "clip_conflicts": 0, "band_escalations": 0}

    # -- frames -----------------------------------------------------------------
    def world_path(self, path: ct.Path2D) -> ct.Path2D:
        return path.transformed(self.A[0], self.A[1], self.heading)

    def to_leg(self, x, y):
        dx = x - self.A[0]
        dy = y - self.A[1]
        return dx * self.u[0] + dy * self.u[1], dx * self.nrm[0] + dy * self.nrm[1]

    # -- loading ------------------------------------------------------------------
    def load(self, t0, t1, H):
        a = self.A + self.u * (t0 - self.reach)
        b = self.A + self.u * (t1 + self.reach)
        obs = self.map.obstacles_near_segment(a, b, H + self.reach)
        t, d = self.to_leg(obs["x"], obs["y"])
        R = 0.5 * obs["diameter"] + 0.5 * self.w
        limit = np.where(obs["kind"] == BUMP, self.p.bump_limit, self.p.ditch_limit)
        blocked = obs["diameter"] > limit
        # the robot stands at A and B: obstacles covering them are not in its way
        at_ends = (t * t + d * d < R * R) | ((t - self.D) ** 2 + d * d < R * R)
        keep_b = blocked & ~at_ends
        keep_t = ~blocked & ~at_ends
        self.bt, self.bd, self.bR = t[keep_b], d[keep_b], R[keep_b]
        self.bkind, self.bid = obs["kind"][keep_b], obs["id"][keep_b]
        self.tt, self.td, self.tR = t[keep_t], d[keep_t], R[keep_t]
        self.tkind, self.tid, self.tdiam = obs["kind"][keep_t], obs["id"][keep_t], obs["diameter"][keep_t]
        idx = ct.DiscIndex(np.stack([self.bt, self.bd], axis=1), self.bR)
        self.bindex = idx
        self.bpairs = idx.overlapping_pairs()

    # -- one chunk ------------------------------------------------------------------
    def run(self):
        t_a = 0.0
        while t_a < self.D:
            t_a = self.chunk(t_a)
            if t_a is None:
                return "blocked"
        return "ok"

    def chunk(self, t_a):
        H = self.band0
        M = self.lookahead0
        while True:
            t_lim = min(self.D, t_a + self.chunk_length + 0.5 * M)
            self.load(t_a, t_lim + M, H)
            res = self.solve(t_a, t_lim)
            if res is None:
                return None
            groups, path, ymax, t_end = res
            if ymax <= H and t_end <= t_lim + M:
                break
            if ymax > H:
                H *= 2.0
            if t_end > t_lim + M:
                M *= 2.0
            self.info["band_escalations"] += 1
            if H > self.max_band or M > self.max_band:
                return None
        return self.commit(t_a, t_lim, groups, path)

    def solve(self, t_a, t_lim):
        """Grow obstacle groups until the path touches nothing it cannot cross."""
        nb = self.bt.size
        active = np.zeros(nb, bool)
        cells = {}  # (ix, iy) -> blocking sign (+1 uphill, -1 downhill)
        met_cells = set()
        groups = self._groups(active, cells, t_a)
        path = ct.Path2D.segments(t_a, 0.0, t_lim, 0.0)
        for _ in range(self.max_rounds):
            self.info["growth_rounds"] += 1
            new = False
            # blocked discs the path touches (members are hugged, not touched)
            free = ~self._member_mask(groups, nb)
            if np.any(free):
                idx = np.nonzero(free)[0]
                hit = ct.discs_touching_path(path, self.bt[idx], self.bd[idx], self.bR[idx], tol=_HUG_TOL)
                if np.any(hit):
                    active[idx[hit]] = True
                    new = True
            # slope cells the path crosses more steeply than the design can drive
            for key, sign in self._steep_cells(path, cells):
                cells[key] = sign
                met_cells.add(key)
                new = True
            ymax = float(np.max(np.abs(np.concatenate([path.y0, path.y1])))) if path.n else 0.0
            if not new:
                t_end = float(np.max(np.concatenate([path.x0, path.x1]))) if path.n else t_lim
                groups["met_cells"] = met_cells
                groups["active"] = active
                return groups, path, ymax, t_end
            if ymax > self.max_band:
                return None
            groups = self._groups(active, cells, t_a)
            path = self._path(groups, t_a, t_lim)
        return None

    def _member_mask(self, groups, nb):
        m = np.zeros(nb, bool)
        if groups is not None and groups["disc_members"].size:
            m[groups["disc_members"]] = True
        return m

    def _steep_cells(self, path, cells):
        wp = self.world_path(path)
        piece, ix, iy, lens, x0, y0, x1, y1 = _cell_chords(wp, self.a)
        if ix.size == 0:
            return []
        g = self.map.slope_vectors(ix, iy)
        gain = g[:, 0] * (x1 - x0) + g[:, 1] * (y1 - y0)
        st = _runs(ix, iy)
        rgain = np.add.reduceat(gain, st)
        rlen = np.add.reduceat(lens, st)
        slope = rgain / rlen
        bad = (slope > self.p.theta_up * (1 + 1e-12)) | (slope < -self.p.theta_dn * (1 + 1e-12))
        out = []
        for k in np.nonzero(bad)[0]:
            key = (int(ix[st[k]]), int(iy[st[k]]))
            if key in cells or key == self.cellA or key == self.cellB:
                continue
            out.append((key, 1 if slope[k] > 0 else -1))
        return list(dict(out).items())

    def _groups(self, active, cells, t_a):
        """Connected blocked discs and cells -> obstacle groups with disjoint spans."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        nb = self.bt.size
        keys = list(cells)
        nc = len(keys)
        a = self.a
        if nc:
            cix = np.array([k[0] for k in keys], np.int64)
            ciy = np.array([k[1] for k in keys], np.int64)
            cxw = (cix + 0.5) * a
            cyw = (ciy + 0.5) * a
            ct_, cd_ = self.to_leg(cxw, cyw)
            cR = np.full(nc, a * math.sqrt(0.5))
            csign = np.array([cells[k] for k in keys], np.int64)
        else:
            cix = ciy = csign = np.zeros(0, np.int64)
            ct_ = cd_ = cR = np.zeros(0)
        rows = [self.bpairs[:, 0]] if self.bpairs.size else []
        cols = [self.bpairs[:, 1]] if self.bpairs.size else []
        if nc:
            k, i = self.bindex.touching_discs(np.stack([ct_, cd_], axis=1), cR)
            rows.append(nb + k)
            cols.append(i)
            di = cix[:, None] - cix[None, :]
            dj = ciy[:, None] - ciy[None, :]
            adj = (np.abs(di) <= 1) & (np.abs(dj) <= 1)
            p, q = np.nonzero(np.triu(adj, 1))
            rows.append(nb + p)
            cols.append(nb + q)
        N = nb + nc
        if rows:
            r = np.concatenate(rows)
            c = np.concatenate(cols)
            graph = coo_matrix((np.ones(r.size), (r, c)), shape=(N, N))
            ncomp, lab = connected_components(graph, directed=False)
        else:
            lab = np.arange(N)
        act = np.concatenate([active, np.ones(nc, bool)])
        comp_on = np.zeros(N, bool)
        comp_on[np.unique(lab[act])] = True
        mem = np.nonzero(comp_on[lab])[0]
        # member discs: blocked discs then cells
        allt = np.concatenate([self.bt, ct_])
        alld = np.concatenate([self.bd, cd_])
        allR = np.concatenate([self.bR, cR])
        mt, md, mR, ml = allt[mem], alld[mem], allR[mem], lab[mem]
        # spans per component, clipped to the leg ahead of t_a
        uc, inv = np.unique(ml, return_inverse=True)
        s0 = np.full(uc.size, np.inf)
        s1 = np.full(uc.size, -np.inf)
        np.minimum.at(s0, inv, mt - mR)
        np.maximum.at(s1, inv, mt + mR)
        s0c = np.maximum(s0, t_a)
        s1c = np.minimum(s1, self.D)
        # merge components whose spans overlap into groups
        o = np.argsort(s0c)
        runmax = np.maximum.accumulate(s1c[o])
        newg = np.ones(uc.size, bool)
        newg[1:] = s0c[o][1:] >= runmax[:-1]
        gid_sorted = np.cumsum(newg) - 1
        comp_group = np.empty(uc.size, np.int64)
        comp_group[o] = gid_sorted
        G = int(gid_sorted[-1] + 1) if uc.size else 0
        glo = np.full(G, np.inf)
        ghi = np.full(G, -np.inf)
        np.minimum.at(glo, comp_group, s0c)
        np.maximum.at(ghi, comp_group, s1c)
        unclipped_lo = np.full(G, np.inf)
        unclipped_hi = np.full(G, -np.inf)
        np.minimum.at(unclipped_lo, comp_group, s0)
        np.maximum.at(unclipped_hi, comp_group, s1)
        mg = comp_group[inv]
        is_cell = mem >= nb
        kind = np.where(is_cell, 2, np.concatenate([self.bkind.astype(np.int64), np.zeros(nc, np.int64)])[mem])
        sign = np.where(is_cell, np.concatenate([np.zeros(nb, np.int64), csign])[mem], 0)
        return {
            "G": G, "lo": glo, "hi": ghi, "clip_lo": glo > unclipped_lo + _EPS, "clip_hi": ghi < unclipped_hi - _EPS,
            "mt": mt, "md": md, "mR": mR, "mg": mg, "mkind": kind, "msign": sign, "mem": mem, "nb": nb,
            "disc_members": mem[~is_cell], "cell_keys": [keys[i - nb] for i in mem[is_cell]], "mcell": np.where(is_cell, mem - nb, -1),
        }

    def _path(self, groups, t_a, t_lim):
        """Line pieces between groups plus each group's shorter valid detour."""
        G = groups["G"]
        if G == 0:
            groups["pieces"] = None
            return ct.Path2D.segments(t_a, 0.0, t_lim, 0.0)
        o = np.argsort(groups["mg"], kind="stable")
        g, t, d, R = groups["mg"][o], groups["mt"][o], groups["md"][o], groups["mR"][o]
        lo, hi = groups["lo"], groups["hi"]
        up, len_up = _upper_envelope(g, t, d, R, lo, hi)
        dn, len_dn = _upper_envelope(g, t, -d, R, lo, hi)
        if self.detour == "taut":
            up, len_up = _taut(up, G, lo, hi, self.step_angle)
            dn, len_dn = _taut(dn, G, lo, hi, self.step_angle)
        dn = _reflect(dn)
        ok_up = ~self._clip_conflicts(up, groups, g, t, d, R)
        ok_dn = ~self._clip_conflicts(dn, groups, g, t, d, R)
        pick_up = np.where(ok_up == ok_dn, len_up <= len_dn, ok_up)
        if self.rng is not None:
            tie = np.abs(len_up - len_dn) <= _EPS
            if np.any(tie):
                pick_up[tie] = self.rng.random(int(tie.sum())) < 0.5
        groups["conflict"] = ~ok_up & ~ok_dn
        sel_up = pick_up[up["group"]]
        sel_dn = ~pick_up[dn["group"]]
        pieces = {k: np.concatenate([up[k][sel_up], dn[k][sel_dn]]) for k in up}
        # owners refer to the sorted member order -> map back to member rows
        own = pieces["owner"]
        pieces["owner"] = np.where(own >= 0, o[np.where(own >= 0, own, 0)], -1)
        # line pieces between groups
        gaps_lo = np.concatenate([[t_a], hi])
        gaps_hi = np.concatenate([lo, [max(t_lim, hi[-1])]])
        keep = gaps_hi - gaps_lo > _EPS
        line = {
            "group": np.concatenate([[-1], np.arange(G)])[keep],
            "kind": np.zeros(int(keep.sum()), np.int8),
            "x0": gaps_lo[keep], "y0": np.zeros(int(keep.sum())), "x1": gaps_hi[keep], "y1": np.zeros(int(keep.sum())),
            "cx": np.full(int(keep.sum()), np.nan), "cy": np.full(int(keep.sum()), np.nan), "r": np.full(int(keep.sum()), np.nan),
            "a0": np.full(int(keep.sum()), np.nan), "a1": np.full(int(keep.sum()), np.nan),
            "owner": np.full(int(keep.sum()), -1, np.int64), "seq": np.full(int(keep.sum()), 1 << 40),
        }
        # order: gap before group k has group key k-1 and a large seq: sort by (key, seq) with groups' own pieces
        allp = {k: np.concatenate([pieces[k], line[k]]) for k in pieces}
        order = np.lexsort((allp["seq"], allp["group"]))
        allp = {k: v[order] for k, v in allp.items()}
        groups["pieces"] = allp
        groups["pick_up"] = pick_up
        return _to_path(allp)

    def _clip_conflicts(self, pcs, groups, g, t, d, R):
        """Groups clipped at the chunk start or the leg end whose path would cut one of their discs."""
        G = groups["G"]
        bad = np.zeros(G, bool)
        clip = groups["clip_lo"] | groups["clip_hi"]
        if not np.any(clip):
            return bad
        vi = np.nonzero(clip[pcs["group"]])[0]
        starts = np.searchsorted(g, pcs["group"][vi], side="left")
        stops = np.searchsorted(g, pcs["group"][vi], side="right")
        rows, cols = ct._ranges_to_pairs(starts, stops)
        if rows.size == 0:
            return bad
        v = vi[rows]
        isarc = pcs["kind"][v] == ct.ARC
        dist = np.where(isarc, ct.point_arc_distance(t[cols], d[cols], pcs["cx"][v], pcs["cy"][v], pcs["r"][v], pcs["a0"][v], pcs["a1"][v]),
                        ct.point_segment_distance(t[cols], d[cols], pcs["x0"][v], pcs["y0"][v], pcs["x1"][v], pcs["y1"][v]))
        cut = dist < R[cols] - 1e-7
        bad[pcs["group"][v[cut]]] = True
        return bad

    # -- commit -----------------------------------------------------------------------
    def commit(self, t_a, t_lim, groups, path):
        """Account for the path up to a cut point on the line between groups; return the cut."""
        self.info["chunks"] += 1
        G = groups["G"]
        lo, hi = groups["lo"], groups["hi"]
        target = min(self.D, t_a + self.chunk_length)
        # stretches where the path is on its line: before, between and after the
        # groups (every point of them is clear); cut in the first that reaches the target
        glo = np.concatenate([[t_a], hi])
        ghi = np.concatenate([lo, [max(t_lim, hi[-1]) if G else t_lim]])
        k = int(np.argmax(ghi >= target - 1e-12))
        cut = float(np.clip(target, glo[k], ghi[k]))
        # the committed path: the pieces before the cut (a line piece across the cut is split)
        end = np.maximum(path.x0, path.x1)
        beyond = end > cut + 1e-9  # pieces are in driving order, so `end` never decreases
        i = int(np.argmax(beyond)) if np.any(beyond) else path.n
        parts = [path.take(np.arange(i))]
        if i < path.n and path.x0[i] < cut:
            parts.append(ct.Path2D.segments(path.x0[i], 0.0, cut, 0.0))
        pieces = ct.Path2D.concat(parts)
        length = pieces.length
        self.driven += length
        if self.record_track:
            self.tracks.append(self.world_path(pieces).points())
        # traversable discs touched
        hit = ct.discs_touching_path(pieces, self.tt, self.td, self.tR, tol=0.0)
        ids = self.tid[hit]
        fresh = ~np.isin(ids, self.prev_touched)
        self.prev_touched = ids
        kinds = self.tkind[hit][fresh]
        diam = self.tdiam[hit][fresh]
        nbc = int(np.sum(kinds == BUMP))
        ndc = int(np.sum(kinds == DITCH))
        self.counts["bc"] += nbc
        self.counts["dc"] += ndc
        self.delays["bc"] += float(es.delay_traversable_obstacle(diam[kinds == BUMP].sum(), self.p.bump_limit, self.p.t_star_bump))  # Eq. (3.2)
        self.delays["dc"] += float(es.delay_traversable_obstacle(diam[kinds == DITCH].sum(), self.p.ditch_limit, self.p.t_star_ditch))  # Eq. (3.2)
        # slope chords (classified per cell visit at the end of the leg)
        wp = self.world_path(pieces)
        piece, ix, iy, lens, x0, y0, x1, y1 = _cell_chords(wp, self.a)
        if ix.size:
            gv = self.map.slope_vectors(ix, iy)
            gain = gv[:, 0] * (x1 - x0) + gv[:, 1] * (y1 - y0)
            self.chords.append((ix, iy, gain, lens))
        # detours of the groups before the cut
        if G:
            done = hi <= cut + 1e-9
            self._account_groups(groups, pieces, done)
            self.info["groups"] += int(done.sum())
            self.info["clip_conflicts"] += int(np.sum(groups.get("conflict", np.zeros(G, bool)) & done))
        return cut

    def _account_groups(self, groups, pieces, done):
        """Counts and extra distance of the avoided classes, attributed to the obstacle driven round."""
        kind = groups["mkind"]
        sign = groups["msign"]
        cls_of = np.where(kind == BUMP, _I["bm"], np.where(kind == DITCH, _I["dm"], np.where(sign > 0, _I["usm"], _I["dsm"])))
        lens = pieces.lengths
        extra = lens - np.abs(pieces.x1 - pieces.x0)
        own = pieces.owner
        mask = own >= 0
        if np.any(mask):
            per = np.bincount(cls_of[own[mask]], weights=extra[mask], minlength=8)
            for c in CLASSES:
                self.extra[c] += float(per[_I[c]])
        # counted as avoided: members the detour was shaped by, or that the path met
        mg = groups["mg"]
        counted = np.zeros(mg.size, bool)
        if np.any(mask):
            counted[own[mask]] = True
        act = groups["active"]
        mem = groups["mem"]
        nb = groups["nb"]
        disc_rows = mem < nb
        counted[disc_rows] |= act[mem[disc_rows]]
        met = groups["met_cells"]
        keys = groups["cell_keys"]
        cell_rows = np.nonzero(~disc_rows)[0]
        for r, key in zip(cell_rows, keys):
            if key in met:
                counted[r] = True
        counted &= done[mg]
        per = np.bincount(cls_of[counted], minlength=8)
        for c in ("usm", "dsm", "bm", "dm"):
            self.counts[c] += int(per[_I[c]])

    # -- finish -----------------------------------------------------------------------
    def finish(self, status) -> TraverseResult:
        p = self.p
        if self.chords:
            ix = np.concatenate([c[0] for c in self.chords])
            iy = np.concatenate([c[1] for c in self.chords])
            gain = np.concatenate([c[2] for c in self.chords])
            st = _runs(ix, iy)
            rg = np.add.reduceat(gain, st)
            up = rg >= 0
            self.counts["usc"] = int(up.sum())
            self.counts["dsc"] = int((~up).sum())
            # Eq. (3.5) with Δθ read as the height climbed over the visit (small angles)
            self.delays["usc"] = float(p.k_slope * rg[up].sum() / (p.v * p.theta_up))
        for c in ("usm", "dsm", "bm", "dm"):
            self.delays[c] = self.extra[c] / p.v
        time = self.driven / p.v + self.delays["usc"] + self.delays["bc"] + self.delays["dc"] if status == "ok" else float("inf")
        track = np.concatenate(self.tracks) if (self.record_track and self.tracks) else None
        info = dict(self.info)
        info["slope_cell_m"] = self.a
        return TraverseResult(time, self.driven, self.D, dict(self.counts), dict(self.delays), p.v, "map", status, info, track)


def traverse_leg(design, mission, start_xy, end_xy, terrain_map: TerrainMap, traversability=None, rng=None,
                 record_track: bool = False, *, chunk_length: float = 256.0, lookahead: float = 16.0, band: float = 3.0,
                 max_band: float = 32.0, max_rounds: int = 2000, detour: str = "taut") -> TraverseResult:
    """Drive one leg A -> B across a :class:`TerrainMap` (map mode).

    Parameters
    ----------
    design : RobotDesign
    mission : Mission
        Delays (k, t*) and the velocity factor; the terrain comes from the map.
    start_xy, end_xy : (float, float)
        A and B in world coordinates [m].
    terrain_map : TerrainMap
        The ground (its slope cell is bound to 4B/π of ``design`` if unset).
    traversability : Traversability or None
        Limits deciding cross or avoid; None = the design's own.
    rng : int, Generator or None
        Used only to break exact ties between the two sides of a detour (None:
        the left side).  The terrain is the map's, not ``rng``'s.
    record_track : bool
        Also return the driven track (N, 2) [m].
    chunk_length, lookahead, band, max_band : float
        Processing window along the leg, look-ahead beyond it, initial
        half-width of the obstacle band loaded around the line, and the
        half-width beyond which a leg is declared "blocked" [m].  The default
        32 m: above about L = 3.5 m^-2 (Table 4.3 design) the blocked discs and
        cells come close to percolating and the groups to drive round grow
        without bound; each doubling of the band costs ~4x more time (a
        256 m band took 350 s to declare a 30 m leg at L = 4 m^-2 blocked,
        32 m takes ~6 s at the Viking Lander 1 density).
    max_rounds : int
        Rounds of group growth per chunk before declaring the leg "blocked".
    detour : {"taut", "hug"}
        "taut" (default): the detour is the taut string over the group (tangent
        segments and arcs, arcs as tangent polygons with 6° corners); "hug":
        it follows the group's outline (a Bug2-style wall follower).

    Returns
    -------
    TraverseResult
        ``mode="map"``.  ``time`` = driven distance / v + crossing delays.
    """
    trav = _check_traversability(traversability, design)
    p = _params(design, mission, trav)
    if not isinstance(terrain_map, TerrainMap):
        raise TraverseError(f"terrain_map must be a rovsim.sim.sampling.TerrainMap, not {type(terrain_map).__name__}")
    A = _check_point(start_xy, "start_xy")
    B = _check_point(end_xy, "end_xy")
    for name, val in (("chunk_length", chunk_length), ("lookahead", lookahead), ("band", band), ("max_band", max_band)):
        if not (np.isfinite(val) and val > 0):
            raise TraverseError(f"{name} = {val!r} must be a finite length > 0 [m]")
    if detour not in ("taut", "hug"):
        raise TraverseError(f"detour = {detour!r}: allowed 'taut' or 'hug'")
    terrain_map.bind_slope_cell(design)
    gen = None if rng is None else np.random.default_rng(rng)
    leg = _MapLeg(p, terrain_map, A, B, gen, record_track, float(chunk_length), float(lookahead), float(band), float(max_band),
                  int(max_rounds), detour)
    if leg.D == 0.0:
        return leg.finish("ok")
    status = leg.run()
    return leg.finish(status)


def _check_point(xy, name):
    try:
        a = np.asarray(xy, dtype=float).reshape(2)
    except (TypeError, ValueError):
        raise TraverseError(f"{name} {xy!r} must be a pair of coordinates (x, y) in metres") from None
    if not np.all(np.isfinite(a)):
        raise TraverseError(f"{name} {xy!r} must be finite")
    return a


def map_replicate(design, mission, distance, seed, traversability=None, *, heading=None, record_track=False, **leg_kw) -> TraverseResult:
    """One map-mode replicate: a fresh map from ``seed`` and a straight leg of ``distance`` [m].

    The map uses child (0,) of the replicate's SeedSequence; the heading
    (uniform on [0, 2π) unless given [rad]) uses child (1,).  The leg starts
    at the origin.
    """
    from rovsim.runtime.seeds import child, root_seed_sequence

    D = _check_distance(distance)
    ss = root_seed_sequence(seed)
    tmap = TerrainMap.for_design(mission, child(ss, 0), design)
    if heading is None:
        heading = float(np.random.default_rng(child(ss, 1)).uniform(0.0, 2.0 * math.pi))
    B = (D * math.cos(heading), D * math.sin(heading))
    r = traverse_leg(design, mission, (0.0, 0.0), B, tmap, traversability, None, record_track, **leg_kw)
    info = dict(r.info)
    info["heading_rad"] = float(heading)
    return TraverseResult(r.time, r.distance, r.straight_distance, r.counts, r.delays, r.nominal_velocity, r.mode, r.status, info, r.track)


def iter_map(design, mission, distance, n_replicates, rng=None, traversability=None, *, first_replicate: int = 0, heading=None, **leg_kw):
    """Yield map-mode replicates one by one (each on its own map)."""
    trav = _check_traversability(traversability, design)
    _params(design, mission, trav)
    _check_distance(distance)
    n = _check_n(n_replicates)
    for ss in replicate_seeds(rng, n, first_replicate):
        yield map_replicate(design, mission, distance, ss, trav, heading=heading, **leg_kw)


def simulate_map(design, mission, distance, n_replicates, rng=None, traversability=None, *, first_replicate: int = 0,
                 heading=None, progress=None, on_result=None, **leg_kw) -> TraverseBatch:
    """Map-mode Monte Carlo: each replicate drives a straight leg of ``distance`` [m]
    from the origin at a random heading across its own map (see :func:`map_replicate`).

    Arguments as :func:`simulate_thesis`; ``leg_kw`` go to :func:`traverse_leg`.
    """
    trav = _check_traversability(traversability, design)
    p = _params(design, mission, trav)
    TerrainMap(mission, 0)  # validates the terrain for map mode before any work
    it = iter_map(design, mission, distance, n_replicates, rng, trav, first_replicate=first_replicate, heading=heading, **leg_kw)
    return _run_batch(it, _check_n(n_replicates), "map", p.v, first_replicate, trav, progress, on_result, "map traverse")
