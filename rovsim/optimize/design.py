"""Design optimizer: the best robot design for a team of r robots (thesis §3.1, §3.3).

For a team size r the problem of Eq. (3.1) is

.. math:: \\max_x\\; v_{cesl} = r\\,v_{esl}(x) \\quad\\text{s.t. every Table 3.2 margin}\\; c_j(x) \\le 0,

over the ten Table 3.1 variables x = (B = C, d_w, b_w, ε, h_c, b_c, θ_up, θ_dn, h, L)
(:data:`rovsim.model.robot.DESIGN_VARIABLES`).  It is solved by multistart SLSQP
(``scipy.optimize.minimize``) as in §3.3:

* **Scaled variables.**  SLSQP works on u ∈ [0, 1]^10 (:class:`VariableSpace`).
  Lengths that span decades are log-scaled; ε, h and L are written as
  fractions of B/2 and d_w (ε = e·B/2, h = a·d_w, L = b·d_w), so the CoG-limit
  and clearance constraints (Table 3.2) become bounds and the geometry never
  leaves the region where App. B is defined.  The bounds are listed in
  :data:`BOUNDS` and docs/optimizer.md.
* **Two phases per start.**  Phase 1 minimises the largest normalised
  violation (an epigraph problem in (u, t)); phase 2 maximises ESLV from the
  phase-1 point.  The least-violating point of phase 1 tells which
  constraints block a team size that has no feasible design.
* **Gradients** by forward differences: the centre and its ten perturbations
  (11 designs) go to :func:`rovsim.model.evaluation.evaluate_batch` in one call.
* **Batching across starts.**  Every start's SLSQP runs in its own thread; a
  coordinator collects the pending requests of a *group* of starts and
  evaluates them in one ``evaluate_batch`` call per round
  (:mod:`rovsim.optimize.lockstep`).  A group's batches depend only on its own starts,
  so the same seed gives the same numbers, serially or side by side.
* **Starts** (:class:`_Multistart`): a scrambled Sobol sequence
  (``scipy.stats.qmc.Sobol``, seeded), the same points for every team size, in
  waves of :data:`WAVE` starts, one group per wave; then warm starts from the
  optima of the neighbouring team sizes r - 1 and r + 1.  The starts of a
  smaller run are a prefix of a larger run's and the best is kept, so more
  starts never give a worse optimum (exactly, for start counts that are
  multiples of :data:`WAVE`).  Callers may add their own warm starts.
* **Stopping.**  SLSQP (``ftol`` :data:`FTOL`) is also stopped when the best
  feasible objective and SLSQP's own objective both moved less than
  :data:`STALL_TOL` (relative) in :data:`STALL_ITERS` iterations (creeping
  along an active set), and a start may use at most :data:`MAX_REQUESTS`
  evaluation rounds (:data:`WARM_REQUESTS` for a warm start).  A stopped or
  failed SLSQP is restarted up to :data:`RESTARTS` times.  Each start returns
  the best feasible design it evaluated.
* **Connectivity** (``[model] max_covering``, off by default): the covering
  number of the keep-out discs η(x) <= η_max is one more constraint, with its
  analytic gradient (:mod:`rovsim.optimize.connectivity`), and is part of the
  re-verification.  Without the key the problem is exactly the one above.
* **NaN margins** (a design where App. B's geometry is undefined) count as a
  violation of :data:`NAN_VIOLATION` normalised units; their finite-difference
  derivatives are set to zero.
* **Feasibility re-verification.**  SLSQP is asked for margins <=
  -:data:`FEASIBILITY_MARGIN` (normalised, :func:`rovsim.model.evaluation.margin_scales`);
  the design returned is re-evaluated with :func:`rovsim.evaluate` and must
  satisfy every margin <= :data:`VERIFY_TOL` (= 0, i.e. exactly).

A team size with no feasible design is reported with ``feasible=False``, no
CESLV, and the constraints that block it (:attr:`TeamDesign.blocking`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rovsim.model import evaluation as ev
from rovsim.model import eslv_calibrated as ec
from rovsim.model import robot as rb
from rovsim.optimize import connectivity as cn
from rovsim.io.mission import MissionError
from rovsim.errors import RovsimError
from rovsim.io.units import DEG, LBM

__all__ = [
    "BOUNDS",
    "VariableSpace",
    "DEFAULT_SPACE",
    "calibrated_space",
    "TeamDesign",
    "StrategyB",
    "optimize_team",
    "optimize_teams",
    "optimize_mass_efficiency",
    "strategy_b",
    "fixed_mass",
    "sobol_starts",
    "FEASIBILITY_MARGIN",
    "VERIFY_TOL",
    "NAN_VIOLATION",
    "WAVE",
]

#: Margin (normalised units) SLSQP is asked to keep inside every constraint.
FEASIBILITY_MARGIN = 1e-7
#: Tolerance of the final re-verification with :func:`rovsim.evaluate` (normalised margins <= 0).
VERIFY_TOL = 0.0
#: Normalised violation assigned to a NaN (undefined) margin.
NAN_VIOLATION = 10.0
#: Seeded starts per wave (see the module docstring: the prefix property is exact for multiples of it).
WAVE = 8
#: Forward-difference step in the scaled variables u ∈ [0, 1].
FD_STEP = 1e-7
#: SLSQP settings: iterations of phase 1 (feasibility) and phase 2 (ESLV), and ftol.
PHASE1_MAXITER = 100
PHASE2_MAXITER = 200
FTOL = 1e-7
#: A phase stops when its tracked value improved by less than STALL_TOL over STALL_ITERS iterations.
STALL_ITERS = 10
STALL_TOL = 1e-6
#: Evaluation requests (rounds) one start may use; then its best point so far is kept.
MAX_REQUESTS = 500
#: Requests a neighbour warm start may use (it starts next to an optimum).
WARM_REQUESTS = 150
#: Phase-2 restarts (fresh BFGS matrix) from an end point that is infeasible or not converged.
RESTARTS = 2
#: Phase 1 stops pushing inside the feasible set at this normalised depth.
PHASE1_DEPTH = 1e-3
#: Warm-start passes between neighbouring team sizes (each pass runs only if the last one improved a team).
WARM_PASSES = 4

# Constraints implied by the bounds of the scaled space (kept in the verification).
_BOUND_CONSTRAINTS = ("bump_clearance", "ditch_clearance", "cog_forward_limit", "cog_backward_limit")
_KEEP = np.array([n not in _BOUND_CONSTRAINTS for n in ev.CONSTRAINTS])

#: Bounds of the optimizer's coordinates: name -> (lower, upper, scaling, meaning).
#: Lengths in m, angles in rad.  ``eps/(B/2)``, ``h/d_w`` and ``L/d_w`` are ratios.
BOUNDS = {
    "B": (0.1, 3.0, "log", "wheelbase = track [m]"),
    "d_w": (0.05, 2.0, "log", "wheel diameter [m]"),
    "b_w": (0.005, 0.5, "log", "wheel width [m]"),
    "eps/(B/2)": (-1.0, 1.0, "linear", "CoG bias as a fraction of the half wheelbase (CoG limits of Table 3.2)"),
    "h_c": (5e-4, 0.1, "log", "chassis vertical thickness [m]"),
    "b_c": (5e-4, 0.1, "log", "chassis horizontal thickness [m]"),
    "theta_up": (0.0, 89.0 * DEG, "linear", "allowable uphill slope [rad]"),
    "theta_dn": (0.0, 89.0 * DEG, "linear", "allowable downhill slope, magnitude [rad]"),
    "h/d_w": (1e-3, 1.0, "log", "allowable bump as a fraction of d_w (bump clearance, B.30)"),
    "L/d_w": (1e-3, 1.0, "log", "allowable ditch as a fraction of d_w (ditch clearance, B.54)"),
}


@dataclass(frozen=True)
class VariableSpace:
    """Map between SLSQP's scaled coordinates u ∈ [0, 1]^10 and the Table 3.1 variables.

    Coordinate i is ``lower[i] + u_i (upper[i] - lower[i])`` (linear) or
    ``lower[i] (upper[i]/lower[i])^u_i`` (log).  Coordinates 3, 8 and 9 are
    the ratios ε/(B/2), h/d_w and L/d_w (see :data:`BOUNDS`).
    """

    lower: tuple = tuple(b[0] for b in BOUNDS.values())
    upper: tuple = tuple(b[1] for b in BOUNDS.values())
    log: tuple = tuple(b[2] == "log" for b in BOUNDS.values())

    def _arrays(self):
        lo, hi, lg = np.array(self.lower, float), np.array(self.upper, float), np.array(self.log, bool)
        return lo, hi, lg

    def to_design_array(self, u) -> np.ndarray:
        """Scaled coordinates (..., 10) -> design array (..., 10) in SI, :data:`DESIGN_VARIABLES` order."""
        lo, hi, lg = self._arrays()
        u = np.asarray(u, dtype=float)
        q = lo + u * (hi - lo)
        with np.errstate(divide="ignore"):
            llo, lhi = np.log(np.where(lg, lo, 1.0)), np.log(np.where(lg, hi, 1.0))
        q = np.where(lg, np.exp(llo + u * (lhi - llo)), q)
        x = q.copy()
        x[..., 3] = q[..., 3] * 0.5 * q[..., 0]  # eps = e B/2
        x[..., 8] = q[..., 8] * q[..., 1]  # h = a d_w
        x[..., 9] = q[..., 9] * q[..., 1]  # L = b d_w
        return x

    def from_design_array(self, x) -> np.ndarray:
        """Design array (..., 10) SI -> scaled coordinates, clipped to [0, 1]."""
        lo, hi, lg = self._arrays()
        x = np.asarray(x, dtype=float)
        q = x.copy()
        with np.errstate(divide="ignore", invalid="ignore"):
            q[..., 3] = x[..., 3] / (0.5 * x[..., 0])
            q[..., 8] = x[..., 8] / x[..., 1]
            q[..., 9] = x[..., 9] / x[..., 1]
            u = np.empty_like(q)
            for i in range(q.shape[-1]):
                if lg[i]:
                    u[..., i] = np.log(np.maximum(q[..., i], lo[i]) / lo[i]) / np.log(hi[i] / lo[i])
                else:
                    u[..., i] = (q[..., i] - lo[i]) / (hi[i] - lo[i])
        return np.clip(np.nan_to_num(u, nan=0.5), 0.0, 1.0)

    def to_design(self, u) -> rb.RobotDesign:
        """One scaled point -> :class:`RobotDesign`."""
        return rb.RobotDesign.from_array(self.to_design_array(np.asarray(u, float).reshape(-1)))


DEFAULT_SPACE = VariableSpace()


def calibrated_space(mission, space: VariableSpace) -> VariableSpace:
    """``space`` with θ_up, θ_dn kept inside the calibrated ESLV's fitted range under ``[model] eslv = "map_calibrated"``.

    The calibration (:mod:`rovsim.model.eslv_calibrated`) saw slope limits only
    in :data:`~rovsim.model.eslv_calibrated.FITTED_RANGE`; below it, its cheap
    avoided-slope term (α_usm K_usm) would reward a robot that cannot climb at
    all (θ_up -> 0), a design map mode never drove.  The optimizer therefore
    refuses to leave that range in the two slope limits (the bounds are
    intersected); every other quantity outside the range only warns.  Unchanged
    under ``"thesis"``.
    """
    if getattr(mission.model, "eslv", "thesis") != "map_calibrated":
        return space
    lo, hi = list(space.lower), list(space.upper)
    for i, name in ((6, "theta_up"), (7, "theta_dn")):
        flo, fhi = ec.FITTED_RANGE[name]
        lo[i], hi[i] = max(lo[i], flo), min(hi[i], fhi)
        if not lo[i] < hi[i]:
            raise RovsimError(f"[model] eslv = \"map_calibrated\": the design bounds of {name} [{space.lower[i]:.4g}, "
                              f"{space.upper[i]:.4g}] rad miss the calibration's fitted range [{flo:.4g}, {fhi:.4g}] rad")
    return VariableSpace(lower=tuple(lo), upper=tuple(hi), log=space.log)


def sobol_starts(n: int, seed=0) -> np.ndarray:
    """The first ``n`` points of a scrambled Sobol sequence in [0, 1)^10.

    Parameters
    ----------
    n : int
        Number of starts.
    seed : int or numpy.random.Generator
        Seed of the scrambling (normalised with ``np.random.default_rng``).

    Notes
    -----
    The sequence is drawn in a power-of-two block and truncated, so the first
    k points are the same for every n >= k (the prefix property).
    """
    from scipy.stats import qmc

    if n <= 0:
        return np.zeros((0, len(BOUNDS)))
    m = int(np.ceil(np.log2(max(n, 1))))
    return qmc.Sobol(d=len(BOUNDS), scramble=True, rng=np.random.default_rng(seed)).random_base2(m)[:n]


def fixed_mass(mission) -> float:
    """Payload + electronics + thermal mass of one robot [kg], the floor of every robot's mass (Eq. 2.13)."""
    k = mission.constants
    return k.payload_mass + k.electronics_mass + k.thermal_mass


# ----------------------------------------------------------------------------
# Results
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class TeamDesign:
    """The optimum found for one team size.

    Attributes
    ----------
    team : int
        Team size r.
    feasible : bool
        Whether a design satisfying every Table 3.2 margin was found.
    design : RobotDesign or None
        The best design (None if infeasible).
    evaluation : Evaluation or None
        ``rovsim.evaluate(design, mission, team)``, the re-verification.
    ceslv, eslv : float or None
        [m/s]; None (never a number) when infeasible.
    blocking : tuple of str
        Infeasible: the constraints violated at the least-violating design
        found (largest normalised violation first).  Feasible: ().
    n_evaluations : int
        Designs evaluated (objective + all constraints), batched rows included.
    message : str
        One line for people.
    n_starts, n_feasible_starts : int
        Starts run (seeded, warm and user) and how many ended feasible.
    best_start : str
        Which start gave the optimum (``"sobol 3"``, ``"warm r=11"``, ``"user 0"``).
    max_violation : float or None
        Infeasible: largest normalised margin at the least-violating design.
    least_violating : RobotDesign or None
        Infeasible: that design.
    objective : str
        ``"ceslv"`` or ``"eslv_per_mass"`` (strategy (b), §3.3).
    """

    team: int
    feasible: bool
    design: rb.RobotDesign | None
    evaluation: ev.Evaluation | None
    ceslv: float | None
    eslv: float | None
    blocking: tuple
    n_evaluations: int
    message: str
    n_starts: int = 0
    n_feasible_starts: int = 0
    best_start: str = ""
    max_violation: float | None = None
    least_violating: rb.RobotDesign | None = field(default=None, repr=False)
    objective: str = "ceslv"

    def to_dict(self) -> dict:
        """The tradespace JSON entry: team, feasible, blocking, ... plus ``evaluation.to_dict()`` without params."""
        head = {
            "team": self.team,
            "feasible": self.feasible,
            "blocking": list(self.blocking),
            "message": self.message,
            "objective": self.objective,
            "n_evaluations": self.n_evaluations,
            "n_starts": self.n_starts,
            "n_feasible_starts": self.n_feasible_starts,
            "best_start": self.best_start,
        }
        if self.evaluation is not None:
            body = {k: v for k, v in self.evaluation.to_dict().items() if k != "params"}
            body.pop("team", None)
            body.pop("feasible", None)
            return {**head, **body}
        return {
            **head,
            "design": None,
            "ceslv_m_s": None,
            "eslv_m_s": None,
            "max_normalized_violation": self.max_violation,
            "least_violating_design": None if self.least_violating is None else self.least_violating.to_dict(),
        }


# ----------------------------------------------------------------------------
# One start: two-phase SLSQP on the scaled variables
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class DesignJob:
    team: int
    u0: np.ndarray
    origin: str
    objective: str = "ceslv"  # or "eslv_per_mass"
    scenario: int = 0
    budget: int = 0  # evaluation requests allowed; 0 = MAX_REQUESTS
    covering: object = None  # CoveringConstraint (``[model] max_covering``) or None: off


@dataclass
class StartResult:
    job: DesignJob
    u_best: np.ndarray | None = None  # best feasible point seen
    f_best: float = np.inf
    u_least: np.ndarray | None = None  # point of smallest max violation
    g_least: np.ndarray | None = None  # its normalised margins (all 24, NaN kept)
    v_least: float = np.inf
    n_rows: int = 0
    status: str = ""


class RoundEvaluator:
    """Evaluates one round of requests: ``[(job, U (k, 10))] -> [(f (k,), g (k, 24))]``.

    ``f`` is the objective to minimise (-ESLV in m/s, or -ESLV·m_fixed/m_robot),
    with the Eq. (3.15) form v(1-K_m)/(1+K_c) continued below zero for K_m >= 1
    so that SLSQP has a slope to follow (under ``[model] eslv = "map_calibrated"``
    the calibrated ESLV, continued past its η_c:
    :func:`rovsim.model.eslv_calibrated.continued_eslv`); ``g`` are the normalised margins
    (NaN where undefined).  ``scenarios`` (optional) maps mission keys
    ("terrain.bump_s", ...) to arrays; job.scenario picks the row.
    """

    def __init__(self, mission, space: VariableSpace = DEFAULT_SPACE, scenarios=None):
        self.mission = mission
        self.space = space
        self.scenarios = {k: np.asarray(v, dtype=float) for k, v in (scenarios or {}).items()}
        self.m_ref = fixed_mass(mission)
        self.rows = 0

    def __call__(self, payloads):
        jobs = [p[0] for p in payloads]
        sizes = [len(p[1]) for p in payloads]
        U = np.concatenate([p[1] for p in payloads], axis=0)
        X = self.space.to_design_array(U)
        teams = np.repeat(np.array([j.team for j in jobs], dtype=float), sizes)
        mission = self.mission
        if self.scenarios:
            idx = np.repeat(np.array([j.scenario for j in jobs]), sizes)
            mission = mission.replace(**{k: v[idx] for k, v in self.scenarios.items()})
        b = ev.evaluate_batch(X, mission, team=teams)
        with np.errstate(all="ignore"):
            if b.eslv_objective is None:
                eslv_ext = b.nominal_velocity * (1.0 - b.K_m) / (1.0 + b.K_c)  # Eq. (3.15), continued for K_m >= 1
            else:  # [model] eslv = "map_calibrated", continued past η_c (rovsim.model.eslv_calibrated.continued_eslv)
                eslv_ext = b.eslv_objective
            per_mass = eslv_ext * self.m_ref / b.robot_mass
        is_pm = np.repeat(np.array([j.objective == "eslv_per_mass" for j in jobs]), sizes)
        f = -np.where(is_pm, per_mass, eslv_ext)
        self.rows += len(U)
        out, k = [], 0
        for s in sizes:
            out.append((f[k:k + s], b.normalized[k:k + s]))
            k += s
        return out


def _violation(g):
    """Internal constraint values (<= 0 satisfied) from normalised margins g (..., 24): kept columns,
    shifted by FEASIBILITY_MARGIN, NaN -> NAN_VIOLATION."""
    gk = g[..., _KEEP] + FEASIBILITY_MARGIN
    return np.where(np.isfinite(gk), gk, NAN_VIOLATION)


def _stalled(hist) -> bool:
    """True when, over the last STALL_ITERS iterations, both the tracked value (best feasible
    objective, or least violation) and SLSQP's own objective changed by less than STALL_TOL
    (relative to max(1, |value|)): SLSQP is creeping along the boundary."""
    if len(hist) <= STALL_ITERS:
        return False
    (b0, f0), (b1, f1) = hist[-STALL_ITERS - 1], hist[-1]
    if not (np.isfinite(b1) and np.isfinite(b0)):
        return False
    tol = STALL_TOL * max(1.0, abs(b1))
    return b0 - b1 < tol and abs(f0 - f1) < tol


def solve_start(job: DesignJob, request) -> StartResult:
    """Two-phase SLSQP from ``job.u0``; ``request(U)`` returns (f, g) for the rows U."""
    from scipy.optimize import minimize

    res = StartResult(job=job)
    n = len(job.u0)

    n_requests = [0]

    def ask(U):
        if n_requests[0] >= (job.budget or MAX_REQUESTS):
            raise _Budget
        n_requests[0] += 1
        f, g = request((job, U))
        res.n_rows += len(U)
        c = _violation(g)
        ok_g = np.isfinite(g[:, _KEEP])
        if job.covering is not None:  # the connectivity constraint, one more column (analytic, never NaN)
            c = np.hstack([c, (job.covering.values(U) + FEASIBILITY_MARGIN)[:, None]])
            ok_g = np.hstack([ok_g, np.ones((len(U), 1), bool)])
        cmax = c.max(axis=1)
        ff = np.where(np.isfinite(f), f, np.inf)
        # Track the best feasible point and the least-violating point over every evaluated row.
        # Feasible: every margin <= VERIFY_TOL (SLSQP aims FEASIBILITY_MARGIN inside, so its
        # converged iterates, which may sit ~1e-10 outside the shifted constraints, count).
        feas = (cmax <= FEASIBILITY_MARGIN + VERIFY_TOL) & np.isfinite(ff)
        if feas.any():
            i = int(np.argmin(np.where(feas, ff, np.inf)))
            if ff[i] < res.f_best:
                res.f_best, res.u_best = float(ff[i]), U[i].copy()
        i = int(np.argmin(cmax))
        if cmax[i] < res.v_least:
            res.v_least, res.u_least, res.g_least = float(cmax[i]), U[i].copy(), g[i].copy()
        return ff, c, ok_g

    point_cache, grad_cache = {}, {}

    def point(u):
        key = u.tobytes()
        if key not in point_cache:
            f, c, _ = ask(u[None, :])
            point_cache.clear()
            point_cache[key] = (float(np.where(np.isfinite(f[0]), f[0], 10.0)), c[0])
        return point_cache[key]

    def stencil(u):
        key = u.tobytes()
        if key not in grad_cache:
            step = np.where(u + FD_STEP > 1.0, -FD_STEP, FD_STEP)
            U = np.vstack([u, u + np.diag(step)])  # the 11-design stencil, one request
            f, c, ok_c = ask(U)
            ok_f = np.isfinite(f)
            df = np.where(ok_f[1:] & ok_f[0], (f[1:] - f[0]) / step, 0.0)
            # NaN-mapped entries have no derivative.
            dc = np.where(ok_c[1:] & ok_c[0], (c[1:] - c[0]) / step[:, None], 0.0).T  # (m, n)
            if job.covering is not None:
                dc[-1] = job.covering.gradient(u)  # analytic, in place of the difference quotient
            grad_cache.clear()
            grad_cache[key] = (df, dc)
        return grad_cache[key]

    bounds = [(0.0, 1.0)] * n

    def phase1(u_start, c_start):
        # min t  s.t.  c_j(u) <= t,  u in [0,1], t >= -PHASE1_DEPTH: the least-violating point.
        m = len(c_start)
        hist = []

        def stop(intermediate_result):
            hist.append((res.v_least, float(intermediate_result.fun)))
            if res.v_least <= -0.5 * PHASE1_DEPTH or _stalled(hist):
                raise StopIteration

        r = minimize(
            lambda w: w[-1], np.append(u_start, c_start.max()), jac=lambda w: np.eye(1, n + 1, n)[0], method="SLSQP",
            bounds=bounds + [(-PHASE1_DEPTH, None)],
            constraints=[{"type": "ineq", "fun": lambda w: w[-1] - point(w[:n])[1],
                          "jac": lambda w: np.hstack([-stencil(w[:n])[1], np.ones((m, 1))])}],
            options={"maxiter": PHASE1_MAXITER, "ftol": FTOL}, callback=stop,
        )
        return r.status

    def phase2(u_start):
        # min f(u)  s.t.  c_j(u) <= 0,  u in [0,1].
        hist = []

        def stop(intermediate_result):
            hist.append((res.f_best, float(intermediate_result.fun)))
            if _stalled(hist):
                raise StopIteration

        r = minimize(
            lambda u: point(u)[0], u_start, jac=lambda u: stencil(u)[0], method="SLSQP", bounds=bounds,
            constraints=[{"type": "ineq", "fun": lambda u: -point(u)[1], "jac": lambda u: -stencil(u)[1]}],
            options={"maxiter": PHASE2_MAXITER, "ftol": FTOL}, callback=stop,
        )
        return r

    statuses = []
    try:
        _run_phases(point, phase1, phase2, res, job, statuses)
    except _Budget:
        statuses.append("budget")
    res.status = " ".join(statuses)
    return res


class _Budget(Exception):
    """A start used its MAX_REQUESTS evaluation requests; its best point so far is kept."""


def _run_phases(point, phase1, phase2, res, job, statuses):
    """Phase 1 if the start is infeasible, then phase 2 with up to RESTARTS restarts."""
    u0 = np.clip(np.asarray(job.u0, float), 0.0, 1.0)
    _, c0 = point(u0)
    start = u0
    if c0.max() > 0.0:
        statuses.append(f"p1:{phase1(u0, c0)}")
        if res.v_least > 0.0:
            return
        start = res.u_least
    for k in range(RESTARTS + 1):
        before = res.f_best
        r2 = phase2(start)
        statuses.append(f"p2:{r2.status}")
        _, c_end = point(np.clip(r2.x, 0.0, 1.0))
        end_ok = c_end.max() <= FEASIBILITY_MARGIN + VERIFY_TOL
        if (r2.status == 0 and end_ok) or k == RESTARTS or (k > 0 and not res.f_best < before):
            break
        # Restart (fresh BFGS matrix) from the end point, restoring feasibility first if needed.
        start = np.clip(r2.x, 0.0, 1.0)
        if not end_ok:
            v_before, res.v_least = res.v_least, np.inf
            statuses.append(f"p1:{phase1(start, c_end)}")
            if res.v_least > 0.0:
                res.v_least = min(res.v_least, v_before)
                break
            start = res.u_least
            res.v_least = min(res.v_least, v_before)


# ----------------------------------------------------------------------------
# Many problems at once
# ----------------------------------------------------------------------------
def _check_team(team):
    if isinstance(team, bool) or not isinstance(team, (int, np.integer)) or team < 1:
        raise MissionError("design", [("team", f"{team!r} must be an integer >= 1")])
    return int(team)


def _check_starts(starts):
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 0:
        raise MissionError("design", [("starts", f"{starts!r} must be an integer >= 0")])
    return int(starts)


def _warm_u(space, warm) -> np.ndarray:
    if isinstance(warm, rb.RobotDesign):
        x = warm.to_array()
    else:
        x = np.asarray(warm, dtype=float).reshape(-1)
        if x.shape != (len(rb.DESIGN_VARIABLES),) or not np.all(np.isfinite(x)):
            raise MissionError("design", [("warm_starts", f"each warm start must be a RobotDesign or {len(rb.DESIGN_VARIABLES)} finite SI values, got {warm!r}")])
    return space.from_design_array(x)


def _mass_floor_message(mission, team):
    m0 = fixed_mass(mission)
    budget = mission.budget.mass_budget
    return (f"team of {team}: infeasible: the mass budget {budget:.3f} kg ({budget / LBM:.1f} lb) is not more than "
            f"{team} x {m0:.3f} kg of payload + electronics + thermal = {team * m0:.3f} kg ({team * m0 / LBM:.1f} lb), "
            "before any chassis, wheels, motors or power (blocking: mass)")


def team_design(mission, key, results, space, objective, n_extra=0) -> TeamDesign:
    """Aggregate a team's starts into a verified :class:`TeamDesign` (``[model] max_covering`` included)."""
    team = key
    cov = cn.covering_constraint(mission, space)
    n_rows = sum(r.n_rows for r in results) + n_extra
    feasible_starts = [r for r in results if r.u_best is not None]
    ranked = sorted(range(len(results)), key=lambda i: (results[i].f_best, i))
    for i in ranked:
        r = results[i]
        if r.u_best is None:
            break
        design = space.to_design(r.u_best)
        e = ev.evaluate(design, mission, team=team, feasibility_tol=VERIFY_TOL)
        n_rows += 1
        if e.feasible and (cov is None or cov.satisfied(design)):
            what = "ESLV per unit mass" if objective == "eslv_per_mass" else "CESLV"
            msg = (f"team of {team}: {what} optimum, CESLV {e.ceslv:.4f} m/s (ESLV {e.eslv:.4f} m/s), "
                   f"robot {e.masses['robot']:.2f} kg, team {e.team_mass:.1f} kg; active: {', '.join(e.active) or '-'}")
            if cov is not None:
                msg += f"; covering {e.covering['total']:.4f} (max_covering {cov.max_covering:g})"
            if getattr(mission.model, "eslv", "thesis") == "map_calibrated":
                bad = ec.range_violations(design, mission, e.covering["total"])
                msg += "; calibrated ESLV" + (f" outside its fitted range ({', '.join(n for n, *_ in bad)})" if bad else " in its fitted range")
            return TeamDesign(team=team, feasible=True, design=design, evaluation=e, ceslv=e.ceslv, eslv=e.eslv, blocking=(),
                              n_evaluations=n_rows, message=msg, n_starts=len(results), n_feasible_starts=len(feasible_starts),
                              best_start=r.job.origin, objective=objective)
    # No verified feasible design: report the least-violating point.
    least = min(results, key=lambda r: r.v_least) if results else None
    if least is None or least.g_least is None:
        return TeamDesign(team=team, feasible=False, design=None, evaluation=None, ceslv=None, eslv=None, blocking=(),
                          n_evaluations=n_rows, message=f"team of {team}: no starts were run", objective=objective)
    g = least.g_least
    viol = [(ev.CONSTRAINTS[j], (NAN_VIOLATION if not np.isfinite(g[j]) else float(g[j]))) for j in range(len(g))
            if not (np.isfinite(g[j]) and g[j] <= 0.0)]
    if cov is not None:
        c_cov = float(cov.values(least.u_least[None, :])[0])
        if c_cov > 0.0:
            viol.append((cn.NAME, c_cov))
    viol.sort(key=lambda t: -t[1])
    blocking = tuple(n for n, _ in viol)
    detail = ", ".join(f"{n} ({v:+.3g})" for n, v in viol)
    msg = (f"team of {team}: no feasible design found from {len(results)} starts; at the least-violating design the "
           f"violated constraints (normalised margin) are: {detail}")
    return TeamDesign(team=team, feasible=False, design=None, evaluation=None, ceslv=None, eslv=None, blocking=blocking,
                      n_evaluations=n_rows, message=msg, n_starts=len(results), n_feasible_starts=0,
                      max_violation=float(max(v for _, v in viol)) if viol else None,
                      least_violating=space.to_design(least.u_least), objective=objective)


class _Multistart:
    """Seeded waves and warm-start passes for several team sizes, on one :class:`rovsim.optimize.lockstep.Engine`.

    The starts are organised in *chains*, one per wave of :data:`WAVE` Sobol
    starts.  Chain w runs its seeded group S_w (all teams x the wave's starts),
    then up to :data:`WARM_PASSES` warm groups W_{w,p}: each team restarts from
    the best designs of r - 1 and r + 1 among the results of chains <= w (a
    pass runs only if the previous one improved some team).  Seeded groups of
    all chains run side by side; chain w's warm stage waits for chain w - 1.
    Every group's result depends only on its own jobs, so a run with k·WAVE
    starts computes exactly the first k chains of any larger run.
    """

    def __init__(self, evaluator, teams, objective, neighbours, progress, max_active=None):
        from rovsim.optimize import lockstep

        self.evaluator = evaluator
        self.teams = list(teams)
        self.objective = objective
        self.neighbours = neighbours and objective == "ceslv"
        self.progress = progress
        self.results = {r: [] for r in self.teams}  # r -> [(seq, StartResult)]
        self.tried = set()
        self.engine = lockstep.Engine(evaluator, max_active=max_active or lockstep.MAX_ACTIVE,
                                      on_task_done=(progress.update if progress is not None else None))
        self.n_chains = 0
        self.seeded_done, self.chain_done, self.warm_started = set(), set(), set()
        self.best_before = {}
        self.covering = None  # CoveringConstraint of the jobs ([model] max_covering), set by optimize_teams

    def _grow(self, k):
        bar = self.progress
        if bar is not None and hasattr(bar, "total"):
            bar.total = (bar.total or 0) + k
            if hasattr(bar, "refresh"):
                bar.refresh()

    def _add(self, key, jobs):
        self._grow(len(jobs))
        self.engine.add_group(key, [lambda request, j=j: solve_start(j, request) for _, j in jobs])
        self._jobs[key] = jobs

    def run(self, chains):
        """``chains``: list of lists of DesignJob (the seeded groups)."""
        self._jobs = {}
        self.n_chains = len(chains)
        for w, jobs in enumerate(chains):
            self._add(("S", w, 0), [((w, 0, 0, i), j) for i, j in enumerate(jobs)])
        self.engine.run(self._group_done)
        return {r: [res for _, res in sorted(v, key=lambda t: t[0])] for r, v in self.results.items()}

    def _best(self, r, max_chain):
        best = None
        for seq, res in sorted(self.results.get(r, []), key=lambda t: t[0]):
            if seq[0] <= max_chain and res.u_best is not None and (best is None or res.f_best < best.f_best):
                best = res
        return best

    def _group_done(self, key, outs):
        kind, w, p = key
        jobs = self._jobs.pop(key)
        for (seq, job), res in zip(jobs, outs):
            if res is not None:
                self.results[job.team].append((seq, res))
        if kind == "S":
            self.seeded_done.add(w)
        else:
            improved = any(self._best(r, w) is not None and (self.best_before[(w, p)].get(r) is None
                           or self._best(r, w).f_best < self.best_before[(w, p)][r].f_best) for r in self.teams)
            if not (improved and p + 1 < WARM_PASSES and self._warm(w, p + 1)):
                self.chain_done.add(w)
        # Start every warm stage whose prerequisites are met (chain order).
        for c in range(self.n_chains):
            if c in self.warm_started or c not in self.seeded_done or (c > 0 and c - 1 not in self.chain_done):
                continue
            self.warm_started.add(c)
            if not (self.neighbours and self._warm(c, 0)):
                self.chain_done.add(c)

    def _warm(self, w, p) -> bool:
        bests = {r: self._best(r, w) for r in self.teams}
        self.best_before[(w, p)] = bests
        jobs = []
        for r in self.teams:
            for nb in (r - 1, r + 1):
                b = bests.get(nb)
                if b is None or (r, b.u_best.tobytes()) in self.tried:
                    continue
                self.tried.add((r, b.u_best.tobytes()))
                jobs.append(((w, 1 + p, len(jobs), 0), DesignJob(r, b.u_best, f"warm r={nb}", self.objective, budget=WARM_REQUESTS,
                                                                 covering=self.covering)))
        if jobs:
            self._add(("W", w, p), jobs)
        return bool(jobs)


def optimize_teams(mission, teams, *, starts: int = 16, seed=0, warm_starts=(), neighbours: bool = True,
                   progress=None, objective: str = "ceslv", space: VariableSpace = DEFAULT_SPACE,
                   max_active: int | None = None) -> dict:
    """Optimise several team sizes together (strategy (a) of §3.3); returns {r: TeamDesign}.

    Parameters
    ----------
    mission : Mission
    teams : iterable of int
        Team sizes r >= 1.
    starts : int
        Seeded Sobol starts per team size (the same points for every r).
    seed : int or numpy.random.Generator
        Seed of the Sobol scrambling.
    warm_starts : sequence of RobotDesign (or SI arrays), or dict r -> sequence
        Extra starts, for every team (sequence) or per team (dict); they run
        in the first wave.
    neighbours : bool
        Warm-start every team from the optima of r - 1 and r + 1 (see
        :class:`_Multistart`).
    progress : tqdm-like or None
        ``update(n)`` as starts finish; its ``total`` grows as starts are added.
    objective : {"ceslv", "eslv_per_mass"}
    """
    teams = sorted({_check_team(t) for t in teams})
    starts = _check_starts(starts)
    space = calibrated_space(mission, space)
    if objective not in ("ceslv", "eslv_per_mass"):
        raise ValueError(f"objective must be 'ceslv' or 'eslv_per_mass', got {objective!r}")
    budget, m0 = mission.budget.mass_budget, fixed_mass(mission)
    blocked = {r for r in teams if r * m0 >= budget}
    live = [r for r in teams if r not in blocked]
    if isinstance(warm_starts, dict):
        user = {r: [_warm_u(space, w) for w in warm_starts.get(r, ())] for r in live}
    else:
        ws = [_warm_u(space, w) for w in warm_starts]
        user = {r: ws for r in live}
    sob = sobol_starts(starts, seed)
    cov = cn.covering_constraint(mission, space)  # None unless [model] max_covering is set
    chains = []
    for w0 in range(0, max(starts, 1), WAVE):
        jobs = [DesignJob(r, u, f"user {i}", objective, covering=cov) for r in live for i, u in enumerate(user[r])] if w0 == 0 else []
        jobs += [DesignJob(r, sob[i], f"sobol {i}", objective, covering=cov) for r in live for i in range(w0, min(w0 + WAVE, starts))]
        chains.append(jobs)
    ms = _Multistart(RoundEvaluator(mission, space), live, objective, neighbours, progress, max_active)
    ms.covering = cov
    for r in live:
        ms.tried.update((r, u.tobytes()) for u in user[r])
    results = ms.run(chains)
    out = {}
    for r in teams:
        if r in blocked:
            out[r] = TeamDesign(team=r, feasible=False, design=None, evaluation=None, ceslv=None, eslv=None,
                                blocking=("mass",), n_evaluations=0, message=_mass_floor_message(mission, r),
                                objective=objective)
        else:
            out[r] = team_design(mission, r, results[r], space, objective)
    return out


def optimize_team(mission, team, starts: int = 16, seed=0, warm_starts=(), progress=None) -> TeamDesign:
    """Best design for a team of ``team`` robots: multistart SLSQP maximising CESLV (Eq. 3.18).

    Parameters
    ----------
    mission : Mission
    team : int
        Team size r >= 1 (enters the mass constraint m_team = r m_robot, Eq. 2.14).
    starts : int
        Seeded Sobol starts.
    seed : int or numpy.random.Generator
        Seed of the Sobol scrambling; same seed, same result.
    warm_starts : sequence of RobotDesign or SI arrays (10,)
        Extra starting designs (run before the seeded ones).
    progress : tqdm-like, optional

    Returns
    -------
    TeamDesign
        ``feasible=False`` with ``blocking`` naming the constraints when no
        design satisfies every margin.
    """
    team = _check_team(team)
    return optimize_teams(mission, [team], starts=starts, seed=seed, warm_starts=warm_starts, neighbours=False,
                          progress=progress)[team]


def optimize_mass_efficiency(mission, starts: int = 16, seed=0, progress=None) -> TeamDesign:
    """Most mass-efficient single robot: maximise ESLV / m_robot (strategy (b) of §3.3).

    Every Table 3.2 constraint applies with r = 1.  The returned
    :class:`TeamDesign` has ``team=1`` and ``objective="eslv_per_mass"``.
    """
    return optimize_teams(mission, [1], starts=starts, seed=seed, neighbours=False, progress=progress,
                          objective="eslv_per_mass")[1]


@dataclass(frozen=True)
class StrategyB:
    """Strategy (b) of §3.3: the mass-efficient robot, then the two nearest integer team sizes.

    Attributes
    ----------
    efficient : TeamDesign
        Maximum of ESLV / m_robot for one robot.
    team_real : float or None
        m_budget / m_robot of that design [-].
    candidates : dict
        {r: TeamDesign} for floor and ceil of ``team_real`` (>= 1).
    best_team : int or None
        The better candidate.
    """

    efficient: TeamDesign
    team_real: float | None
    candidates: dict
    best_team: int | None

    @property
    def best(self) -> TeamDesign | None:
        return None if self.best_team is None else self.candidates[self.best_team]

    def to_dict(self) -> dict:
        e = self.efficient
        return {
            "efficient_design": None if e.design is None else e.design.to_dict(),
            "efficient_eslv_m_s": e.eslv,
            "efficient_robot_mass_kg": None if e.evaluation is None else e.evaluation.masses["robot"],
            "eslv_per_kg": None if e.evaluation is None else e.eslv / e.evaluation.masses["robot"],
            "team_real": self.team_real,
            "candidates": [{"team": r, "feasible": t.feasible, "ceslv_m_s": t.ceslv, "blocking": list(t.blocking)}
                           for r, t in sorted(self.candidates.items())],
            "best_team": self.best_team,
            "best_ceslv_m_s": None if self.best is None else self.best.ceslv,
        }


def strategy_b(mission, starts: int = 16, seed=0, progress=None) -> StrategyB:
    """Strategy (b) of §3.3: optimise ESLV per unit mass for one robot, then only the two nearest team sizes.

    The candidate teams are floor and ceil of m_budget / m_robot; each is
    optimised for CESLV with the mass-efficient design as a warm start plus
    the seeded starts.
    """
    eff = optimize_mass_efficiency(mission, starts=starts, seed=seed, progress=progress)
    if not eff.feasible:
        return StrategyB(eff, None, {}, None)
    r_real = mission.budget.mass_budget / eff.evaluation.masses["robot"]
    cands = sorted({max(1, int(np.floor(r_real))), max(1, int(np.ceil(r_real)))})
    designs = optimize_teams(mission, cands, starts=starts, seed=seed, warm_starts=[eff.design], neighbours=False,
                             progress=progress)
    feas = [r for r in cands if designs[r].feasible]
    best = max(feas, key=lambda r: (designs[r].ceslv, -r)) if feas else None
    return StrategyB(eff, float(r_real), designs, best)


class InfeasibleError(RovsimError):
    """No team size in a study has a feasible design (the message names the blocking constraints)."""
