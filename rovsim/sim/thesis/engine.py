"""Thesis-mode traversal: the renewal process of the thesis (§2.2, §3.2, App. D).

Each replicate drives the straight distance D; what it meets is sampled by
:class:`rovsim.sim.thesis.renewal.RenewalTerrain` and sorted into the eight classes
of Table 3.3 by a :class:`Traversability`; crossing costs Eqs. (3.2), (3.5),
(3.6); avoiding adds (π-2)y/2 (Eq. 3.3) or Δ (Eq. 3.7) of extra distance at
speed v.  The extra distance of one layer is driven as the next layer's
ground (the App. D cascade), until a layer adds none.  Vectorised over the
obstacles of a layer: the Python loops are over replicates (each has its own
``SeedSequence`` stream) and cascade layers.

Units: lengths [m], times [s], speeds [m/s], angles [rad].
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from rovsim.model import eslv as es
from rovsim.model.eslv import CLASSES
from rovsim.sim.leg_params import LegParams, TraverseError, check_distance, check_n, check_traversability, leg_params
from rovsim.sim.traverse_results import TraverseResult, TraverseBatch, run_batch
from rovsim.sim.thesis.renewal import CLASS_INDEX as _I
from rovsim.runtime.seeds import replicate_seeds
from rovsim.sim.thesis.renewal import RenewalTerrain

__all__ = ["AnalyticReference", "analytic_reference", "simulate_thesis", "iter_thesis", "thesis_replicate"]


@dataclass(frozen=True)
class AnalyticReference:
    """The closed form for one design and set of crossing limits (what a simulation is compared with).

    Attributes
    ----------
    nominal_velocity : float
        v = c_v (2h + L) [m/s] (Eq. 2.17).
    eslv : float
        Eq. (3.15) [m/s] (0 when not finite).
    finite : bool
        False when K_m >= 1 (the detour cascade diverges).
    K_c, K_m : float
        Crossing and avoidance delay factors (Eqs. 3.11, 3.12) [-].
    K : dict
        Class -> N T̂ v, the factor of each Table 3.4 class [-].
    N : dict
        Class -> encounters per metre (Table 3.4) [1/m].
    T_hat : dict
        Class -> mean delay per encounter (Table 3.4) [s].
    time_per_m : float
        E[T] per metre of straight line (Eq. D.12) [s/m].
    """

    nominal_velocity: float
    eslv: float
    finite: bool
    K_c: float
    K_m: float
    K: dict
    N: dict
    T_hat: dict
    time_per_m: float

    def to_dict(self) -> dict:
        return asdict(self)


def analytic_reference(design, mission, traversability=None) -> AnalyticReference:
    """The closed form for the limits actually used: Table 3.4 N and T̂, K_c, K_m,
    ESLV (Eq. 3.15) and E[T] per metre (Eq. D.12).

    With ``traversability=None`` (the design's own limits) this equals
    ``rovsim.evaluate(design, mission)``'s ESLV terms.
    """
    trav = check_traversability(traversability, design)
    p = leg_params(design, mission, trav)
    t = mission.terrain
    cls = es.obstacle_classes(
        v=p.v, patch=p.patch, width=p.width, theta_up=p.theta_up, theta_dn=p.theta_dn, slope_sigma=t.slope_sigma,
        h=p.bump_limit, L=p.ditch_limit, bump_L=t.bump_L, bump_s=t.bump_s, ditch_L=t.ditch_L, ditch_s=t.ditch_s,
        k_slope=p.k_slope, t_star_bump=p.t_star_bump, t_star_ditch=p.t_star_ditch, slope_mean=t.slope_mean,
    )
    res = es.eslv(p.v, cls)
    return AnalyticReference(
        nominal_velocity=p.v, eslv=float(res.eslv), finite=bool(res.finite), K_c=float(res.K_c), K_m=float(res.K_m),
        K={c: float(res.K[c]) for c in CLASSES}, N={c: float(cls.N[c]) for c in CLASSES},
        T_hat={c: float(cls.T_hat[c]) for c in CLASSES},
        time_per_m=float(es.expected_time(1.0, p.v, res.K_c, res.K_m)),  # Eq. (D.12)
    )


def thesis_replicate(design, mission, distance, seed, traversability=None, *, max_extra_factor: float = 100.0,
                     max_layers: int = 100000) -> TraverseResult:
    """One thesis-mode traverse of ``distance`` [m] with its own ``seed`` (a SeedSequence or int).

    The cascade (App. D): layer 0 is the straight distance D; layer i+1 is the
    extra distance of the detours of layer i, exposed to the same statistics.
    E[time] = (D/v)(1 + K_c)/(1 - K_m) (Eq. D.12).
    """
    trav = check_traversability(traversability, design)
    p = leg_params(design, mission, trav)
    D = check_distance(distance)
    terrain = RenewalTerrain.from_mission(design, mission)
    return _thesis_one(terrain, p, D, np.random.default_rng(seed), max_extra_factor, max_layers)


def _thesis_one(terrain: RenewalTerrain, p: LegParams, D: float, gen, max_extra_factor, max_layers) -> TraverseResult:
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


def _thesis_delays(counts, sums, p: LegParams) -> dict:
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
    trav = check_traversability(traversability, design)
    p = leg_params(design, mission, trav)
    D = check_distance(distance)
    n = check_n(n_replicates)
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
        Root seed; replicate i uses child i (:func:`rovsim.runtime.seeds.replicate_seeds`).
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
    trav = check_traversability(traversability, design)
    p = leg_params(design, mission, trav)
    it = iter_thesis(design, mission, distance, n_replicates, rng, trav, first_replicate=first_replicate, max_extra_factor=max_extra_factor)
    return run_batch(it, check_n(n_replicates), "thesis", p.v, first_replicate, trav, progress, on_result, "thesis traverse")

