"""Designs of a mixed team: counts per robot type, each type's mass share and its optimal design (thesis §5.2).

A mission's ``[[team.types]]`` (:class:`rovsim.io.team_types.RobotType`)
lists the kinds of robot; a *composition* gives a count to each.  For one
composition the team's mission time is minimised over

* the **mass shares**: type k gets B_k = n_k m0_k + f_k S of the shared budget
  B, with m0_k its fixed mass (payload + electronics + thermal, Eq. 2.13),
  S = B - sum_k n_k m0_k the spare mass and f on the simplex (sum f_k = 1);
* each type's **design** under its own payload and its share: the optimizer
  of :mod:`rovsim.optimize.design` (multistart SLSQP, Eq. 3.1) with
  ``constants.payload_mass`` = the type's payload, for one robot under the
  cap B_k / n_k (the same problem as n_k robots under B_k), so every
  Table 3.2 margin holds and n_k m_k <= B_k (Eq. 2.14 per type;
  sum n_k m_k <= B for the team); see :class:`MixedDesigner`.

The objective is the team's mission time as the caller predicts it from
every robot's ESLV, ``team_time(robot_types, eslv) -> seconds`` (the
plan-aware estimate (b), max_i(D_i/ESLV_i + S_i), in
:func:`rovsim.planning.mixed.design_mixed_team`; CESLV cannot see roles).
For fixed shares, (b) only falls as any robot's ESLV rises (for a fixed plan
each D_i/v_i + S_i falls; the planner's optimum over plans with it), so each
type's design maximises its own ESLV and the shares are searched outside.

Search (docs/mixed-teams.md):

1. every composition in the product of the types' count ranges with at
   least one robot (exhaustive; for two types every pair of counts);
   compositions whose fixed masses alone reach the budget are infeasible
   ("mass"), and so are those with no robot able to core;
2. a ladder of per-robot caps for each distinct payload, optimised in
   increasing order with warm starts (:func:`ladder_caps`), so that every
   later design starts from a good design of a smaller cap;
3. a lower bound of each composition: every type designed with the whole
   spare mass S (the others at their fixed masses), i.e. each type's fastest
   possible robot.  Compositions are evaluated in increasing bound order, and
   one whose bound is above the best time found is skipped (``prune``);
4. for a composition with one type the share is the whole budget; with
   several, a grid over the simplex of spare shares (``grid`` divisions, plus
   the point where every robot gets the same spare mass, which for identical
   types is the homogeneous team's split); for two types the best grid point
   is then refined ``refine`` times by trying the two points half a step to
   either side.

Each (payload, per-robot cap) design is optimised once and cached, warm
started from its neighbours (:class:`MixedDesigner`).  Same seed, same result.  Masses in kg, speeds in m/s, times in s.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from rovsim.io.mission_error import MissionError
from rovsim.io.team_types import TASK_CAPABILITY
from rovsim.optimize.design import TeamDesign, optimize_team

__all__ = ["TypeDesign", "SharePoint", "CompositionResult", "MixedSearch", "type_fixed_mass", "type_mission",
           "compositions", "share_grid", "ladder_caps", "robot_types_of", "search_mixed", "MixedDesigner"]


@dataclass(frozen=True)
class TypeDesign:
    """One type's design in a composition.

    Attributes
    ----------
    type : RobotType
    count : int
        Robots of this type, n_k.
    budget : float
        The type's share of the mass budget, B_k [kg] (n_k robots, each <= B_k / n_k).
    design : TeamDesign
        The optimizer's result for one robot with the type's payload under the per-robot cap B_k / n_k, the same
        problem as n_k robots under B_k (``design.team`` is 1; ``eslv`` [m/s]; :class:`MixedDesigner`).
    """

    type: object
    count: int
    budget: float
    design: TeamDesign

    @property
    def feasible(self) -> bool:
        return self.design.feasible

    def to_dict(self) -> dict:
        d = self.design
        return {"type": self.type.name, "count": self.count, "budget_kg": self.budget, "feasible": d.feasible,
                "eslv_m_s": d.eslv, "robot_mass_kg": None if d.evaluation is None else d.evaluation.masses["robot"],
                "design": None if d.design is None else d.design.to_dict(), "blocking": list(d.blocking),
                "message": d.message}


@dataclass(frozen=True)
class SharePoint:
    """One point of the share search: the spare-mass fractions f_k and the team time there (None: infeasible)."""

    fractions: tuple
    time: float | None

    def to_dict(self) -> dict:
        return {"fractions": list(self.fractions), "time_s": self.time}


@dataclass(frozen=True)
class CompositionResult:
    """The best designs found for one composition.

    Attributes
    ----------
    counts : tuple of int
        Robots of each type, in ``[[team.types]]`` order.
    status : str
        ``"feasible"``; ``"mass"`` (the fixed masses alone reach the budget); ``"capability"`` (no robot can core);
        ``"design"`` (no feasible design at any share tried); ``"pruned"`` (its lower bound was above the best
        time found, so it was not searched).
    time : float or None
        The team's predicted mission time at the best share [s]; None unless feasible.
    bound : float or None
        The lower bound (every type at its fastest design) [s]; None when not computed or infeasible.
    designs : tuple of TypeDesign
        At the best share, one per type with count > 0; empty unless feasible.
    points : tuple of SharePoint
        Every share tried, in order.
    reason : str
        One line for people.
    """

    counts: tuple
    status: str
    time: float | None
    bound: float | None
    designs: tuple
    points: tuple
    reason: str

    @property
    def feasible(self) -> bool:
        return self.status == "feasible"

    @property
    def team(self) -> int:
        return int(sum(self.counts))

    @property
    def budgets(self) -> tuple:
        """Each type's share of the budget at the best point [kg] (types with count 0 left out)."""
        return tuple(d.budget for d in self.designs)

    @property
    def eslv(self) -> np.ndarray:
        """ESLV of every robot [m/s], robots in type order (what the planner and the simulation take)."""
        return np.concatenate([np.full(d.count, d.design.eslv) for d in self.designs]) if self.designs else np.zeros(0)

    def to_dict(self) -> dict:
        return {"counts": list(self.counts), "team": self.team, "status": self.status, "time_s": self.time,
                "bound_s": self.bound, "designs": [d.to_dict() for d in self.designs],
                "points": [p.to_dict() for p in self.points], "reason": self.reason}


@dataclass(frozen=True)
class MixedSearch:
    """Every composition's result and the best one.

    Attributes
    ----------
    types : tuple of RobotType
    results : tuple of CompositionResult
        In the order of :func:`compositions`.
    best : CompositionResult or None
        The fastest feasible composition (ties: fewer robots, then the earlier composition); None if none is feasible.
    grid, refine : int
        The share search's settings.
    prune : bool
    n_designs : int
        Distinct (type, count, budget) designs optimised.
    """

    types: tuple
    results: tuple
    best: CompositionResult | None
    grid: int
    refine: int
    prune: bool
    n_designs: int

    def result(self, counts) -> CompositionResult:
        """The result of the composition ``counts``."""
        counts = tuple(int(c) for c in counts)
        for r in self.results:
            if r.counts == counts:
                return r
        raise KeyError(counts)

    def to_dict(self) -> dict:
        return {"types": [t.to_dict() for t in self.types], "grid": self.grid, "refine": self.refine,
                "prune": self.prune, "n_designs": self.n_designs,
                "best": None if self.best is None else self.best.to_dict(),
                "compositions": [r.to_dict() for r in self.results]}


def type_fixed_mass(mission, robot_type) -> float:
    """Payload + electronics + thermal mass of one robot of ``robot_type`` [kg] (Eq. 2.13 with the type's payload)."""
    k = mission.constants
    return robot_type.payload_mass + k.electronics_mass + k.thermal_mass


def type_mission(mission, robot_type, budget: float):
    """The mission a type is designed on: its payload in ``constants.payload_mass``, its share ``budget`` [kg]."""
    return mission.replace(**{"constants.payload_mass": robot_type.payload_mass, "budget.mass_budget": float(budget)},
                           origin=f"mixed team: type {robot_type.name}")


def compositions(types) -> list:
    """Every composition (a count per type, in type order) with at least one robot: the product of the count ranges."""
    return [c for c in itertools.product(*(t.counts for t in types)) if sum(c) >= 1]


def robot_types_of(types, counts) -> tuple:
    """The type of every robot of a composition: ``counts[k]`` robots of ``types[k]``, in type order."""
    return tuple(t for t, n in zip(types, counts) for _ in range(int(n)))


def share_grid(counts, grid: int) -> list:
    """Spare-mass fractions to try for the types with count > 0: the simplex grid with ``grid`` divisions and the
    equal-spare-per-robot point f_k = n_k / N (first), each a tuple summing to 1."""
    active = [n for n in counts if n > 0]
    k, total = len(active), sum(active)
    equal = tuple(n / total for n in active)
    if k == 1:
        return [(1.0,)]
    pts = [equal]
    for parts in itertools.product(range(grid + 1), repeat=k - 1):
        if sum(parts) <= grid:
            f = tuple(p / grid for p in parts) + ((grid - sum(parts)) / grid,)
            if not any(np.allclose(f, q, rtol=0, atol=1e-12) for q in pts):
                pts.append(f)
    return pts


def ladder_caps(mission, robot_type, n: int) -> np.ndarray:
    """``n`` per-robot mass caps [kg] for a type's ladder: geometric from 1.25 x its fixed mass to the whole budget."""
    m0 = type_fixed_mass(mission, robot_type)
    hi = mission.budget.mass_budget
    lo = min(1.25 * m0, hi)
    return np.geomspace(lo, hi, n) if n > 1 else np.array([hi])[:max(n, 0)]


class MixedDesigner:
    """The per-type designs of one mission, each optimised once (cache by payload and per-robot mass cap).

    n robots under a budget B_k and one robot under the cap c = B_k / n are the same design problem (the team
    enters Table 3.2 only through the mass constraint n m <= B_k, Eq. 2.14), so a design is optimised for one
    robot with ``budget.mass_budget = c`` and kept under ``(payload, c)``: identical types share their designs.
    Each optimisation is warm-started from the fastest cached design of the same payload at a smaller cap
    (feasible at c, since only the mass constraint depends on c) and from the nearest at a larger one, and the
    design used at c is the fastest cached one at a cap <= c: a larger cap never gets a slower design than a
    smaller one (the optimum's ESLV cannot fall as its cap grows; the multistart optimizer alone does not
    guarantee it).
    """

    def __init__(self, mission, types, *, starts: int = 8, seed=0, ladder: int = 0):
        self.mission, self.types = mission, tuple(types)
        self.starts, self.seed, self.n_ladder = int(starts), seed, int(ladder)
        self.m0 = tuple(type_fixed_mass(mission, t) for t in self.types)
        self._cache: dict = {}  # (payload, cap) -> TeamDesign of one robot
        self._laddered: set = set()

    @property
    def n_designs(self) -> int:
        return len(self._cache)

    def robot_design(self, k: int, cap: float) -> TeamDesign:
        """Type k's best design of one robot of mass <= ``cap`` [kg].

        The optimizer is run at ``cap`` once (warm-started from the fastest cached design of the same payload at a
        smaller cap and from the nearest one at a larger cap); the design returned is the fastest of that result and
        every cached design of the same payload at a smaller cap, each of which is feasible at ``cap`` too.
        """
        payload = self.types[k].payload_mass
        if payload not in self._laddered:
            self._laddered.add(payload)
            self.ladder(k, ladder_caps(self.mission, self.types[k], self.n_ladder))
        key = (payload, float(cap))
        if key not in self._cache:
            same = sorted((c, d) for (p, c), d in self._cache.items() if p == payload and d.feasible)
            below = [d for c, d in same if c < cap]
            warm = [max(below, key=lambda d: d.eslv).design] if below else []
            warm += [d.design for c, d in same if c > cap][:1]
            m = type_mission(self.mission, self.types[k], cap)
            self._cache[key] = optimize_team(m, 1, starts=self.starts, seed=self.seed, warm_starts=warm)
        own = self._cache[key]
        ok = [d for (p, c), d in sorted(self._cache.items()) if p == payload and c <= cap and d.feasible]
        return max(ok, key=lambda d: d.eslv) if ok else own

    def ladder(self, k: int, caps) -> None:
        """Optimise type k at ``caps`` [kg] in increasing order, each warm-started from the fastest smaller one."""
        for cap in sorted(float(c) for c in caps):
            self.robot_design(k, cap)

    def design(self, k: int, count: int, budget: float) -> TypeDesign:
        """Type k's best design for ``count`` robots under ``budget`` [kg] (each robot <= budget / count)."""
        return TypeDesign(self.types[k], int(count), float(budget), self.robot_design(k, float(budget) / int(count)))

    def budgets(self, counts, fractions) -> list:
        """B_k = n_k m0_k + f_k S for the active types (count > 0), in type order [kg]."""
        spare = self.mission.budget.mass_budget - sum(n * m for n, m in zip(counts, self.m0))
        active = [k for k, n in enumerate(counts) if n > 0]
        return [counts[k] * self.m0[k] + f * spare for k, f in zip(active, fractions)]

    def designs(self, counts, fractions) -> tuple:
        active = [k for k, n in enumerate(counts) if n > 0]
        return tuple(self.design(k, counts[k], b) for k, b in zip(active, self.budgets(counts, fractions)))


def _time(team_time, types, counts, designs) -> float | None:
    if not all(d.feasible for d in designs):
        return None
    eslv = np.concatenate([np.full(d.count, d.design.eslv) for d in designs])
    t = float(team_time(robot_types_of(types, counts), eslv))
    return t if math.isfinite(t) else None


def _check(grid, refine, types):
    if not types:
        raise MissionError("mixed team", [("team.types", "the mission has no [[team.types]]; a mixed-team search needs them")])
    for name, v, lo in (("grid", grid, 1), ("refine", refine, 0)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            raise MissionError("mixed team", [(name, f"{v!r} must be an integer >= {lo}")])


def search_mixed(mission, team_time, *, types=None, starts: int = 8, seed=0, grid: int = 4, refine: int = 2,
                 prune: bool = True, ladder: int = 8, progress=None) -> MixedSearch:
    """Search every composition of the mission's robot types for the fastest team (see the module docstring).

    Parameters
    ----------
    mission : Mission
        With ``team_types`` (or pass ``types``); ``budget.mass_budget`` is shared by the whole team.
    team_time : callable
        ``team_time(robot_types, eslv) -> float``: the team's mission time [s] for one type per robot and every
        robot's ESLV [m/s] (robots in type order); inf or NaN when the team cannot do the mission.
    types : tuple of RobotType, optional
        Default ``mission.team_types``.
    starts, seed :
        The optimizer's Sobol starts and seed for every type design (:func:`rovsim.optimize.design.optimize_team`).
    grid : int
        Divisions of the simplex of spare-mass shares (>= 1).
    refine : int
        Refinement rounds around the best share of a two-type composition (>= 0).
    ladder : int
        Caps each distinct payload is optimised at first (when its first design is asked for), in increasing
        order with warm starts (:func:`ladder_caps`; 0: none), so that every later design starts from a good
        smaller one.
    prune : bool
        Skip compositions whose lower bound is above the best time found (exact when each type's optimum
        ESLV grows with its budget and the time falls with every ESLV; False: search every composition).
    progress : callable, optional
        ``progress(counts, result)`` after each composition.
    """
    types = tuple(mission.team_types if types is None else types)
    _check(grid, refine, types)
    des = MixedDesigner(mission, types, starts=starts, seed=seed, ladder=ladder)
    budget = mission.budget.mass_budget
    comps = compositions(types)
    out: dict = {}
    bounds: dict = {}
    for c in comps:
        floor = sum(n * m for n, m in zip(c, des.m0))
        if not any(types[k].can(TASK_CAPABILITY) for k, n in enumerate(c) if n > 0):
            out[c] = CompositionResult(c, "capability", None, None, (), (),
                                       f"no robot can take samples: every task needs {TASK_CAPABILITY!r}")
            continue
        if floor >= budget:
            out[c] = CompositionResult(c, "mass", None, None, (), (),
                                       f"the fixed masses {floor:.3f} kg (payload + electronics + thermal) reach the "
                                       f"budget {budget:.3f} kg before any chassis, wheels, motors or power")
            continue
        active = [k for k, n in enumerate(c) if n > 0]
        fastest = tuple(des.design(k, c[k], c[k] * des.m0[k] + (budget - floor)) for k in active)
        bad = [d for d in fastest if not d.feasible]
        if bad:
            out[c] = CompositionResult(c, "design", None, None, (), (),
                                       f"type {bad[0].type.name!r} has no feasible design for {bad[0].count} robot(s) "
                                       f"even with the whole spare mass: {bad[0].design.message}")
            continue
        bounds[c] = _time(team_time, types, c, fastest)
        if bounds[c] is None:
            out[c] = CompositionResult(c, "design", None, None, (), (), "the team cannot do the mission at any share")
            del bounds[c]
    best_time = math.inf
    for c in sorted(bounds, key=lambda c: (bounds[c], sum(c), comps.index(c))):
        # the designs found since may be faster: the bound with them (the designs at the full caps are cached)
        fastest = tuple(des.design(k, c[k], c[k] * des.m0[k] + budget - sum(n * m for n, m in zip(c, des.m0)))
                        for k, n in enumerate(c) if n > 0)
        bounds[c] = _time(team_time, types, c, fastest)
        if prune and bounds[c] > best_time:
            out[c] = CompositionResult(c, "pruned", None, bounds[c], (), (),
                                       f"lower bound {bounds[c]:.1f} s is above the best time {best_time:.1f} s")
        else:
            out[c] = _search_shares(des, team_time, types, c, grid, refine, bounds[c])
            if out[c].feasible:
                best_time = min(best_time, out[c].time)
        if progress is not None:
            progress(c, out[c])
    results = tuple(out[c] for c in comps)
    feas = [r for r in results if r.feasible]
    best = min(feas, key=lambda r: (r.time, r.team, comps.index(r.counts))) if feas else None
    return MixedSearch(types, results, best, int(grid), int(refine), bool(prune), des.n_designs)


def _search_shares(des, team_time, types, counts, grid, refine, bound) -> CompositionResult:
    points = []

    def at(f):
        ds = des.designs(counts, f)
        t = _time(team_time, types, counts, ds)
        points.append(SharePoint(tuple(float(x) for x in f), t))
        return t, ds

    best = (math.inf, None, None)
    for f in share_grid(counts, grid):
        t, ds = at(f)
        if t is not None and t < best[0]:
            best = (t, f, ds)
    active = [n for n in counts if n > 0]
    if len(active) == 2 and best[1] is not None:
        step = 1.0 / grid
        for _ in range(refine):
            step /= 2.0
            f0 = best[1][0]
            for a in (f0 - step, f0 + step):
                if 0.0 < a < 1.0:
                    t, ds = at((a, 1.0 - a))
                    if t is not None and t < best[0]:
                        best = (t, (a, 1.0 - a), ds)
    if best[1] is None:
        return CompositionResult(counts, "design", None, bound, (), tuple(points),
                                 f"no share of the {len(points)} tried gives every type a feasible design")
    names = ", ".join(f"{d.count} {d.type.name} ({d.budget:.1f} kg, ESLV {d.design.eslv:.4f} m/s)" for d in best[2])
    return CompositionResult(counts, "feasible", best[0], bound, best[2], tuple(points),
                             f"{names}: {best[0] / 3600.0:.3f} h")
