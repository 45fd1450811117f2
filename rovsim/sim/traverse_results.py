"""Results of traverses: one leg (:class:`TraverseResult`) and replicated legs
(:class:`TraverseBatch`, with the ESLV estimator and per-class ratio estimates).

Units: lengths [m], times [s], speeds [m/s].
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

import numpy as np

from rovsim.model.eslv import CLASSES

__all__ = ["TraverseResult", "TraverseBatch", "ratio_estimate", "z_score", "run_batch", "SE_FLOOR"]


@dataclass(frozen=True)
class TraverseResult:
    """One traverse of a leg.

    Attributes
    ----------
    time : float
        Travel time [s]; ``inf`` when ``status`` is not "ok" (written as null by :meth:`to_dict`).
    distance : float
        Distance driven, detours included [m].
    straight_distance : float
        Straight-line distance A -> B [m].
    counts : dict
        Encounters per Table 3.3 class (``rovsim.eslv.CLASSES``) [-].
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
        mode: a certificate proves that no path exists within the corridor,
        ``info["certificate"]``); "unresolved" (map mode: no path found on grids
        down to the finest tried, and no certificate).
    info : dict
        Mode-specific diagnostics (thesis: cascade ``layers``; map: the
        fields of :class:`rovsim.sim.map.agent.MapLegInfo`).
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
        """Straight distance / time for this one traverse [m/s]; None when it did not finish."""
        return self.straight_distance / self.time if (self.status == "ok" and self.time > 0) else None

    def to_dict(self, track: bool = False) -> dict:
        """JSON-ready dict (SI; ``track`` included only on request)."""
        d = {
            "schema": "rovsim.traverse_result/1",
            "mode": self.mode,
            "status": self.status,
            "time_s": _finite_or_none(self.time),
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
        """Mean time and its standard error [s] over the finished replicates (None, None if none finished)."""
        t = self.time[self.ok]
        if t.size == 0:
            return None, None
        se = float(t.std(ddof=1) / math.sqrt(t.size)) if t.size > 1 else None
        return float(t.mean()), se

    def not_finished(self) -> dict:
        """Replicates that did not finish: their count per status; in map mode a blocked one by what its
        certificate shows (``blocked:separates within W=100m``, ``blocked:encloses_B``) and an unresolved one by
        the corridor and finest grid tried."""
        out = {}
        certs = self.info.get("certificate", [None] * self.n)
        corridors = self.info.get("corridor_m", [None] * self.n)
        grids = self.info.get("resolution_m", [None] * self.n)
        for s, cert, W, h in zip(self.status.tolist(), certs, corridors, grids):
            if s == "ok":
                continue
            key = s
            if s == "blocked" and cert:
                key = f"blocked:{cert['kind']}" + (f" within W={cert['W']:g}m" if cert.get("uses_walls") else "")
            elif s == "unresolved" and W is not None:
                key = f"unresolved within W={W:g}m, grids down to {100 * h:.2f}cm"
            out[key] = out.get(key, 0) + 1
        return out

    def eslv(self, level: float = 0.95) -> dict:
        """Simulated ESLV = straight distance / mean time (Eq. 3.8) with a CI.

        The interval is the normal-theory interval for E[T] mapped through
        D / E[T] (a monotone map, so coverage is kept).  Replicates that did
        not finish are excluded and counted in ``n_not_ok`` (with their
        reasons in ``not_finished``); with any of them the estimate is biased.
        When none finished every statistic is None: a traverse that never
        arrives has no speed, neither 0 m/s nor infinity.
        """
        from scipy.stats import norm

        ok = self.ok
        n_ok = int(ok.sum())
        base = {"n": n_ok, "n_not_ok": int(self.n - n_ok), "not_finished": self.not_finished(), "level": level}
        if n_ok == 0:
            return {"eslv": None, "lo": None, "hi": None, "se": None, **base}
        D = float(self.straight_distance[ok].mean())
        T, se = self.mean_time()
        if se is None:
            return {"eslv": D / T, "lo": None, "hi": None, "se": None, **base}
        z = float(norm.ppf(0.5 + level / 2))
        lo_t, hi_t = T - z * se, T + z * se
        return {"eslv": D / T, "lo": D / hi_t, "hi": D / lo_t if lo_t > 0 else None, "se": D * se / T**2, **base}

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
                "N": ratio_estimate(y, x),
                "T_hat": ratio_estimate(z, y),
                "NT": ratio_estimate(z, D),
                "count_mean": float(y.mean()) if y.size else None,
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
            "straight_distance_m": float(self.straight_distance.mean()) if self.n else None,
            "mean_time_s": T,
            "mean_time_se_s": se,
            "mean_distance_m": float(self.distance[self.ok].mean()) if self.ok.any() else None,
            "eslv": self.eslv(),
            "per_class": {c: {k: (list(v) if isinstance(v, tuple) else v) for k, v in e.items()} for c, e in self.per_class().items()},
            "status_counts": {s: int((self.status == s).sum()) for s in sorted(set(self.status.tolist()))},
        }
        if per_replicate:
            d["replicates"] = [self.replicate(i).to_dict() for i in range(self.n)]
        return d


#: A standard error below this fraction of the estimate is rounding noise (the
#: quantity is the same in every replicate, e.g. T̂ of an avoided slope = Δ/v).
SE_FLOOR = 1e-9


def ratio_estimate(y, x):
    """Ratio estimator Σy/Σx and its delta-method standard error (value, se).

    None where undefined: no replicate or Σx = 0 (value and se), fewer than
    two replicates (se).  A standard error that is rounding noise
    (below :data:`SE_FLOOR` x |value|) is returned as exactly 0.
    """
    n = y.size
    sx = float(x.sum())
    if n == 0 or sx == 0:
        return (None, None)
    r = float(y.sum()) / sx
    if n < 2:
        return (r, None)
    xb = sx / n
    resid = y - r * x
    se = float(np.sqrt(resid.var(ddof=1) / n) / xb)
    if se <= SE_FLOOR * abs(r):
        se = 0.0
    return (r, se)


def z_score(value, reference, se):
    """(value - reference) / se, or None when either is undefined or se is degenerate (0 or rounding noise)."""
    if value is None or reference is None or se is None or not math.isfinite(se):
        return None
    if se <= SE_FLOOR * max(abs(value), abs(reference)):
        return None
    return (value - reference) / se


def _finite_or_none(x):
    x = float(x)
    return x if math.isfinite(x) else None



def _progress_bar(total, progress, desc):
    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="rep", leave=False)


def run_batch(iterator, n, mode, v, first, trav, progress, on_result, desc) -> "TraverseBatch":
    """Collect ``n`` replicates from ``iterator`` into a :class:`TraverseBatch` (tqdm bar, ``on_result`` callback)."""
    bar = _progress_bar(n, progress, desc)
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

