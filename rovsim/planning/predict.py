"""Predicted mission completion times from ESLV/CESLV .

Two predictions, each a frozen dataclass with ``to_dict()``:

(a) :func:`ceslv_estimate`, the thesis's CESLV estimate (§3.2.3, Eqs. 3.9
    and 3.18): total distance / CESLV + total sampling time / r.  The total
    distance is either the plan's total straight-line driving distance
    (``distance="plan"``, the default) or, plan-free as the thesis implies,
    the sum of the path lengths (``distance="paths"``: 8 x 12 km on Mars).
(b) :func:`plan_estimate`, a plan-aware estimate: the maximum over robots of
    planned distance / ESLV + that robot's sampling time (Eq. 3.9 per robot).

With one ESLV for the whole team, (b) >= (a, plan distance), because the
mean of the robots' finish times is exactly (a) and the maximum is never
below the mean; the two agree when the plan is perfectly balanced.

Units: distances m, times s, speeds m/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovsim.planning.plan import PlanError, TeamPlan, check_team, team_speeds, path_lengths, sites_from_tasks

__all__ = ["DISTANCE_BASES", "CESLVEstimate", "PlanEstimate", "Predictions", "ceslv_estimate", "plan_estimate", "predict"]

#: What "total distance" means in prediction (a).
DISTANCE_BASES = ("plan", "paths")


@dataclass(frozen=True)
class CESLVEstimate:
    """Prediction (a): the thesis's CESLV estimate of the completion time.

    Attributes
    ----------
    time : float
        distance / ceslv + sampling_time / team [s].
    travel_time : float
        distance / ceslv [s].
    distance : float
        Total distance [m] (see ``distance_basis``).
    distance_basis : str
        ``"plan"``: the plan's total straight-line driving distance;
        ``"paths"``: the sum of the path lengths (start to farthest site).
    ceslv : float
        Sum of the robots' ESLVs, Eq. (3.18) [m/s].
    team : int
        Team size r.
    sampling_time : float
        Total sampling time of the mission [s].
    """

    time: float
    travel_time: float
    distance: float
    distance_basis: str
    ceslv: float
    team: int
    sampling_time: float

    def to_dict(self) -> dict:
        return {"prediction": "ceslv", "time_s": self.time, "travel_time_s": self.travel_time, "distance_m": self.distance,
                "distance_basis": self.distance_basis, "ceslv_m_s": self.ceslv, "team": self.team,
                "sampling_time_s": self.sampling_time}


@dataclass(frozen=True)
class PlanEstimate:
    """Prediction (b): the plan-aware estimate, the last robot's planned finish.

    Attributes
    ----------
    time : float
        max_i (distances[i] / eslv[i] + sampling_times[i]) [s].
    critical_robot : int
        The robot that finishes last (lowest number on ties).
    finish_times, distances, sampling_times, eslv : tuple of float
        Per robot: planned finish [s], straight-line distance [m], sampling
        time [s], ESLV [m/s].
    team : int
    planner, variant : str
        Where the plan came from (:class:`rovsim.planning.plan.TeamPlan`).
    """

    time: float
    critical_robot: int
    finish_times: tuple
    distances: tuple
    sampling_times: tuple
    eslv: tuple
    team: int
    planner: str
    variant: str

    def to_dict(self) -> dict:
        return {"prediction": "plan", "time_s": self.time, "critical_robot": self.critical_robot,
                "finish_times_s": list(self.finish_times), "distances_m": list(self.distances),
                "sampling_times_s": list(self.sampling_times), "eslv_m_s": list(self.eslv), "team": self.team,
                "planner": self.planner, "variant": self.variant}


@dataclass(frozen=True)
class Predictions:
    """Both predictions for one plan: (a) with plan and path distances, and (b)."""

    ceslv_plan: CESLVEstimate
    ceslv_paths: CESLVEstimate
    plan: PlanEstimate

    def to_dict(self) -> dict:
        return {"ceslv_plan": self.ceslv_plan.to_dict(), "ceslv_paths": self.ceslv_paths.to_dict(), "plan": self.plan.to_dict()}


def _team_ceslv(eslv, ceslv, team: int) -> float:
    if (eslv is None) == (ceslv is None):
        raise PlanError([("eslv", "give exactly one of eslv (per robot, or one value) or ceslv [m/s]")])
    if ceslv is not None:
        return float(team_speeds(ceslv, 1)[0])
    return float(team_speeds(eslv, team).sum())  # Eq. (3.18)


def ceslv_estimate(source, eslv=None, *, ceslv=None, team: int | None = None, distance: str = "plan") -> CESLVEstimate:
    """Prediction (a): total distance / CESLV + total sampling time / r (§3.2.3).

    Parameters
    ----------
    source : TeamPlan, Mission or rovsim.io.mission.Tasks
        A plan (any distance basis), or a mission's tasks (``distance="paths"`` only).
    eslv : float or sequence of float, optional
        ESLV of each robot [m/s]; CESLV is their sum, Eq. (3.18).
    ceslv : float, optional
        CESLV directly [m/s] (instead of ``eslv``).
    team : int, optional
        Team size r; taken from a plan, required otherwise.
    distance : {"plan", "paths"}
        ``"plan"``: the plan's total straight-line driving distance;
        ``"paths"``: the sum of the path lengths, start to farthest site.

    Notes
    -----
    Eq. (3.9) for the team, E[T] = D / v_cesl, plus the sampling time shared
    equally by the r robots:

    .. math:: T_a = \\frac{D}{v_{cesl}} + \\frac{S_{tot}}{r}
    """
    if distance not in DISTANCE_BASES:
        raise PlanError([("distance", f"{distance!r}; allowed: 'plan', 'paths'")])
    if isinstance(source, TeamPlan):
        if team is not None and team != source.team:
            raise PlanError([("team", f"{team!r} differs from the plan's team of {source.team}")])
        r, sites, start = source.team, source.sites, source.start
        plan_distance = source.total_distance
    else:
        if distance == "plan":
            raise PlanError([("distance", "'plan' needs a TeamPlan; with a mission use distance='paths'")])
        if team is None:
            raise PlanError([("team", "needed when the source is not a plan")])
        r = check_team(team)
        sites = sites_from_tasks(source)
        tasks = getattr(source, "tasks", source)
        start, plan_distance = (tasks.start_x, tasks.start_y), float("nan")
    v_c = _team_ceslv(eslv, ceslv, r)
    D = plan_distance if distance == "plan" else float(sum(path_lengths(sites, start).values()))
    S = float(sum(s.samples * s.sample_time for s in sites))
    travel = D / v_c  # Eq. (3.9) with v_cesl of Eq. (3.18)
    return CESLVEstimate(travel + S / r, travel, D, distance, v_c, r, S)


def plan_estimate(plan: TeamPlan, eslv) -> PlanEstimate:
    """Prediction (b): max over robots of planned distance / ESLV + sampling time.

    Parameters
    ----------
    plan : TeamPlan
    eslv : float or sequence of float
        ESLV of each robot [m/s] (Eq. 3.15).

    Notes
    -----
    Eq. (3.9) for each robot, E[T_i] = D_i / v_esl,i, plus its sampling time:

    .. math:: T_b = \\max_i \\left(\\frac{D_i}{v_{esl,i}} + S_i\\right)
    """
    if not isinstance(plan, TeamPlan):
        raise PlanError([("plan", f"expected a rovsim.planning.plan.TeamPlan, got {type(plan).__name__}")])
    v = team_speeds(eslv, plan.team)
    fin = plan.finish_times(v)
    k = int(np.argmax(fin))
    return PlanEstimate(float(fin[k]), k, tuple(map(float, fin)), tuple(map(float, plan.distances)),
                        tuple(map(float, plan.sampling_times)), tuple(map(float, v)), plan.team, plan.planner, plan.variant)


def predict(plan: TeamPlan, eslv) -> Predictions:
    """Both predictions for ``plan`` with robot ESLV ``eslv`` [m/s]: (a) plan and path distances, and (b)."""
    return Predictions(ceslv_estimate(plan, eslv, distance="plan"), ceslv_estimate(plan, eslv, distance="paths"),
                       plan_estimate(plan, eslv))
