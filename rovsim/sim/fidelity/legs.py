"""The legs of one mission replicate driven from a segment sample: its ground draws (:class:`FidelityLegs`).

In map fidelity a robot's leg is not driven on a map: it takes its time,
driven distance and crossings from draws of a :class:`SegmentSample`, one
draw per piece of ground it covers (:func:`rovsim.sim.fidelity.ground.leg_ground`):

* a leg along one path covers ground segments (p, k), each with weight
  ℓ_s / ℓ₀; a leg between other points is cross-country, with
  m = max(1, round(ℓ / ℓ₀)) draws of weight ℓ / (m ℓ₀) keyed by its
  unordered end points;
* the leg's time is Σ weight × time, its driven distance Σ weight × driven
  distance of the draws, and its crossings round(Σ weight × bc) bumps and
  round(Σ weight × dc) ditches (each draw is a real ℓ₀ traverse; only
  segment (p, 0), shorter or longer than ℓ₀, and cross-country legs have
  weights other than 1);
* a leg with a draw that did not finish is ``blocked`` (if one of its draws
  was blocked) or ``unresolved``; its verdict is that of the first such draw
  in the direction the leg is driven.

Draws are made lazily, when a leg first needs a piece of ground, and each
from its own stream, so they do not depend on which robot asks first or on
the order of driving: the piece with key ``("path", p, k)`` takes sample
index ``default_rng(child + (4, 0, p, k)).integers(K)``, the piece
``("cross", a, b, j)`` ``default_rng(child + (4, 1, a_p + 1, a_i + 1, b_p + 1, b_i + 1, j))``
(the start's key (−1, −1) shifted to 0).  Robots on the same ground, in
either direction, in their own routes or in tails appended by re-planning,
meet the same draw.

End points are given as coordinates (a tail starts where its robot stands);
they are matched to the plan's sites and start.

Units: lengths [m], times [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rovsim.runtime.seeds import as_seed_sequence, child as child_key
from rovsim.sim.fidelity.errors import MapFidelityError
from rovsim.sim.fidelity.ground import START_KEY, leg_ground, site_radii
from rovsim.sim.fidelity.segments import SegmentSample
from rovsim.sim.mission.executor import OPTIONAL_VERDICT_COLUMNS, VERDICT_COLUMNS

__all__ = ["GROUND_KEY", "LegDraw", "FidelityLegs", "MixedFidelityLegs"]

#: The first spawn-key word (after the replicate's own key) of the ground draws of a replicate.
GROUND_KEY = 4
_XY_TOL = 1e-6  # end points match a site within this distance [m] (relative to max(1, |xy|))
_INT_COLUMNS = ("cert_kind", "cert_members", "cert_cells", "cert_uses_walls", "unresolved_work_limit")


@dataclass(frozen=True)
class LegDraw:
    """One leg driven from the segment sample (the part of a traverse result the executor with failures reads).

    Attributes
    ----------
    status : str
        ``"ok"``, ``"blocked"`` or ``"unresolved"``.
    time : float
        Σ weight × time of the draws [s] (NaN unless ok).
    distance : float
        Σ weight × driven distance of the draws [m] (0 unless ok: a stuck robot stops at the leg's start).
    counts : dict
        ``{"bc": bumps, "dc": ditches}`` crossed (0 unless ok) [-].
    draws : tuple of (key, sample index)
        The ground draws of the leg, in driving order.
    deciding : int
        Sample index of the first draw that did not finish (-1 when ok).
    """

    status: str
    time: float
    distance: float
    counts: dict
    draws: tuple
    deciding: int = -1


class FidelityLegs:
    """The ground draws of one replicate, and the legs driven from them (module docstring).

    Parameters
    ----------
    plan : TeamPlan
        The replicate's plan (sites on radial paths from its start).
    segments : SegmentSample
    child : numpy.random.SeedSequence or int
        The replicate's stream (never advanced; its draws use the children ``(4, ...)``).
    """

    def __init__(self, plan, segments: SegmentSample, child):
        if not isinstance(segments, SegmentSample):
            raise MapFidelityError(f"segments must be a SegmentSample, not {type(segments).__name__}")
        self.segments = segments
        self.child = as_seed_sequence(child, "child")
        self.L0 = float(segments.length)
        self.radius = site_radii(plan)
        self.start = (float(plan.start[0]), float(plan.start[1]))
        self.points = {(float(s.x), float(s.y)): s.key for s in plan.sites}
        self._t = np.where(segments.ok, segments.time_array, 0.0)
        self._d = segments.distance_array
        self._c = segments.crossing_counts
        self._st = segments.statuses
        self.index: dict = {}  # ground key -> sample index (the draws made so far)

    @property
    def has_crossings(self) -> bool:
        """Whether the sample holds crossing counts (immobilisation can be drawn)."""
        return self._c is not None

    # -- keys ------------------------------------------------------------------
    def point_key(self, xy):
        """The site key of point ``xy`` [m] (None: the start)."""
        x, y = float(xy[0]), float(xy[1])
        key = self.points.get((x, y), False)
        if key is not False:
            return key
        tol = _XY_TOL * max(1.0, math.hypot(x, y))
        if math.hypot(x - self.start[0], y - self.start[1]) <= tol:
            return None
        for (sx, sy), k in self.points.items():
            if math.hypot(x - sx, y - sy) <= tol:
                return k
        raise MapFidelityError(f"map fidelity: the leg end point ({x:.6g}, {y:.6g}) m is neither a site of the plan "
                               "nor its start; legs driven from a segment sample join sites and the start")

    def draw(self, key) -> int:
        """Sample index of ground ``key`` (drawn on first use from its own stream, module docstring)."""
        i = self.index.get(key)
        if i is None:
            if key[0] == "path":
                sub = (0, int(key[1]), int(key[2]))
            else:
                (ap, ai), (bp, bi), j = key[1], key[2], key[3]
                sub = (1, ap - START_KEY[0], ai - START_KEY[1], bp - START_KEY[0], bi - START_KEY[1], int(j))
            i = int(np.random.default_rng(child_key(self.child, GROUND_KEY, *sub)).integers(0, self.segments.n))
            self.index[key] = i
        return i

    # -- legs ------------------------------------------------------------------
    def traverse(self, leg) -> LegDraw:
        """Leg ``leg`` (a :class:`rovsim.planning.plan.Leg` between sites or the start) driven from the sample."""
        if not leg.length > 0.0:
            return LegDraw("ok", 0.0, 0.0, {"bc": 0, "dc": 0}, ())
        a = self.point_key((leg.x0, leg.y0))
        b = self.point_key((leg.x1, leg.y1))
        covered, cross = leg_ground(a, b, float(leg.length), self.radius, self.L0)
        if not cross and not (a is None or (b is not None and a[1] < b[1])):
            covered = covered[::-1]  # inward along the path: driven from the outer end
        draws = tuple((key, self.draw(key)) for key, _ in covered)
        bad = [i for _, i in draws if self._st[i] != "ok"]
        if bad:
            status = "blocked" if any(self._st[i] == "blocked" for i in bad) else "unresolved"
            first = next(i for i in bad if self._st[i] == status)
            return LegDraw(status, math.nan, 0.0, {"bc": 0, "dc": 0}, draws, first)
        idx = np.array([i for _, i in draws], int)
        w = np.array([wt for _, wt in covered], float)
        t = float(w @ self._t[idx])
        d = float(w @ self._d[idx])
        if self._c is not None:
            bc, dc = (int(round(float(x))) for x in w @ self._c[idx])
        else:
            bc = dc = 0
        return LegDraw("ok", t, d, {"bc": bc, "dc": dc}, draws)

    def leg_verdict(self, result: LegDraw, leg: int, start, goal) -> dict:
        """What a leg that did not finish showed (a :attr:`rovsim.sim.mission.failures.RobotOutcome.leg_verdict`).

        Keys as in map mode (``leg``, ``start_m``, ``goal_m``, ``verdict``, ``words``, ``certificate`` None:
        the full certificate belongs to the segment, drawn again from the segment sample's stream), plus
        ``segment`` (the deciding draw's index in the sample), ``ground`` (its key, as a list) and
        ``verdict_columns`` (its row's :data:`rovsim.sim.mission.executor.VERDICT_COLUMNS`; None for a sample
        without rows).
        """
        i = int(result.deciding)
        key = next(k for k, j in result.draws if j == i)
        words = self.segments.verdict_words[i] if self.segments.verdict_words else result.status
        cols = None
        if len(self.segments.rows) == self.segments.n and set(VERDICT_COLUMNS) - set(OPTIONAL_VERDICT_COLUMNS) <= set(self.segments.rows[i]):
            row = self.segments.rows[i]
            cols = {c: (int(round(float(row.get(c, -1)))) if c in _INT_COLUMNS else float(row[c])) for c in VERDICT_COLUMNS}
        return {"leg": int(leg), "start_m": [float(start[0]), float(start[1])], "goal_m": [float(goal[0]), float(goal[1])],
                "verdict": result.status, "words": words, "certificate": None, "segment": i,
                "ground": [key[0], *[list(x) if isinstance(x, tuple) else x for x in key[1:]]],
                "verdict_columns": cols}


class MixedFidelityLegs:
    """A mixed team's ground draws: robot j drives from its own type's sample (:meth:`for_robot`).

    One :class:`FidelityLegs` per type, all on the replicate's ``child``, so every type draws the **same
    sample index** for the same piece of ground (its own stream ``child + (4, ...)``): segment i of every
    type's sample was driven on the same map and heading (the same segment stream), so robots of different
    types on the same ground meet the same terrain, each with its own design (docs/mixed-teams.md).

    Parameters
    ----------
    plan : TeamPlan
        With ``robot_types`` (one type name per robot).
    samples : dict
        {type name: SegmentSample}, every sample of the same size and length.
    child : numpy.random.SeedSequence or int
    """

    def __init__(self, plan, samples: dict, child):
        if not isinstance(samples, dict) or not samples or not all(isinstance(v, SegmentSample) for v in samples.values()):
            raise MapFidelityError("samples must be a non-empty dict {type name: SegmentSample}")
        if len({(v.n, v.length) for v in samples.values()}) != 1:
            raise MapFidelityError("samples: every type's sample must have the same size and length")
        names = tuple(plan.robot_types)
        if len(names) != len(plan.robots) or not set(names) <= set(samples):
            raise MapFidelityError(f"plan.robot_types {names!r} must name a sample ({sorted(samples)!r}) for each of "
                                   f"the plan's {len(plan.robots)} robots")
        self.names = names
        self.by_type = {k: FidelityLegs(plan, v, child) for k, v in samples.items()}
        shared: dict = {}
        for legs in self.by_type.values():
            legs.index = shared  # one draw per piece of ground for every type (the same index either way)

    @property
    def has_crossings(self) -> bool:
        return all(legs.has_crossings for legs in self.by_type.values())

    def for_robot(self, j: int) -> FidelityLegs:
        """Robot j's leg source: its type's :class:`FidelityLegs`."""
        return self.by_type[self.names[j]]
