"""One evaluation entry point: a design on a mission -> every margin, mass and ESLV term.

``evaluate(design, mission, team=1)`` returns an :class:`Evaluation`.
``evaluate_batch(X, mission, team)`` is the vectorised form used in bulk (the
optimizer's finite differences, sensitivity sweeps): X has shape (n, 10) in
:data:`rovsim.model.robot.DESIGN_VARIABLES` order.

The robot mass is implicit (weight -> drive power -> motor and power masses
-> weight; erratum 23).  It is solved by fixed-point iteration, which
contracts because d(mass)/d(mass) is about 0.1 for rover-sized designs; a
design whose iteration does not converge (a runaway power loop) gets an
infinite mass and so violates the mass constraint.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rovsim.model import chassis as ch
from rovsim.model import covering as cv
from rovsim.model import eslv as es
from rovsim.model import eslv_calibrated as ec
from rovsim.model import mechanics as mech
from rovsim.model import robot as rb
from rovsim.model import terrain as tr
from rovsim.model.soil import wheel_forces

__all__ = ["CONSTRAINTS", "Evaluation", "evaluate", "evaluate_batch", "margin_scales", "slope_soil_resistance"]

#: Table 3.2 constraints, in order.  Each margin is signed: <= 0 means satisfied.
CONSTRAINTS = (
    "mass",
    "uphill_stability",
    "uphill_traction",
    "downhill_stability",
    "crosshill_stability",
    "bump_front_traction",
    "bump_rear_traction",
    "bump_force",
    "bump_stability",
    "bump_clearance",
    "ditch_front_traction",
    "ditch_rear_traction",
    "ditch_clearance",
    "uphill_stress",
    "downhill_stress",
    "crosshill_stress",
    "bump_stress",
    "ditch_stress",
    "wheel_separation",
    "cog_forward_limit",
    "cog_backward_limit",
    "min_wheel_width",
    "chassis_thickness_ratio",
    "sinkage_limit",
)

#: Units of each margin, for reports.
CONSTRAINT_UNITS = {
    "mass": "kg",
    "uphill_stability": "rad",
    "uphill_traction": "N",
    "downhill_stability": "rad",
    "crosshill_stability": "rad",
    "bump_front_traction": "N",
    "bump_rear_traction": "N",
    "bump_force": "N",
    "bump_stability": "m",
    "bump_clearance": "m",
    "ditch_front_traction": "N",
    "ditch_rear_traction": "N",
    "ditch_clearance": "m",
    "uphill_stress": "Pa",
    "downhill_stress": "Pa",
    "crosshill_stress": "Pa",
    "bump_stress": "Pa",
    "ditch_stress": "Pa",
    "wheel_separation": "m",
    "cog_forward_limit": "m",
    "cog_backward_limit": "m",
    "min_wheel_width": "-",
    "chassis_thickness_ratio": "-",
    "sinkage_limit": "m",
}

MASS_KEYS = ("payload", "electronics", "thermal", "chassis", "wheels", "motors", "power")


def _axle_traction(axle_load, d, soil, consts, opts):
    """Available traction of one axle (two wheels) carrying ``axle_load`` [N]."""
    return 2.0 * wheel_forces(0.5 * axle_load, d.d_w, d.b_w, soil, consts, opts).drawbar_pull


def slope_soil_resistance(W, theta_bar, d, z_cg, mission):
    """Soil and rolling resistance of the four wheels on the mean slope [N]: Eq. (2.8)'s R_slope less W sin θ̄.

    Each wheel's R_c + R_b + R_r (App. A) at its own load from
    :func:`rovsim.mechanics.slope_wheel_loads` (``[model] slope_wheel_loads``).

    Parameters
    ----------
    W : numeric
        Robot weight [N].
    theta_bar : numeric
        Mean slope, Eq. (2.10) [rad].
    d : RobotDesign
    z_cg : numeric
        CoG height [m].
    mission : Mission
    """
    opts = mission.model
    if opts.slope_wheel_loads == "equal":  # every wheel at W cos θ̄ / 4
        return 4.0 * wheel_forces(0.25 * W * np.cos(theta_bar), d.d_w, d.b_w, mission.soil, mission.constants, opts).resistance
    w1, w2 = mech.slope_wheel_loads(W, d.B, d.eps, z_cg, theta_bar, "axle")
    r1 = wheel_forces(w1, d.d_w, d.b_w, mission.soil, mission.constants, opts).resistance
    r2 = wheel_forces(w2, d.d_w, d.b_w, mission.soil, mission.constants, opts).resistance
    return 2.0 * (r1 + r2)


def _max_level_sinkage(W, d, z_cg, mission):
    """Sinkage of the most heavily loaded wheel on level ground [m] (Eq. A.5)."""
    w1, w2 = mech.slope_wheel_loads(W, d.B, d.eps, z_cg, 0.0, mission.model.slope_wheel_loads)
    heaviest = np.maximum(w1, w2)  # sinkage rises with load (A.5), so the heaviest wheel sinks most
    return wheel_forces(heaviest, d.d_w, d.b_w, mission.soil, mission.constants, mission.model).sinkage


def _core(d: rb.RobotDesign, mission, max_iter: int = 100, rtol: float = 1e-12) -> dict:
    soil, terr, k, opts = mission.soil, mission.terrain, mission.constants, mission.model
    g = k.gravity
    mu, f = k.obstacle_friction, k.rolling_friction
    B, C = np.asarray(d.B, float), np.asarray(d.C, float)
    z_cg, z_ch = mech.cog_height(d.d_w, k.body_height, opts.cog_height)
    width = C + 2.0 * d.b_w
    v = k.velocity_factor * (2.0 * d.h + d.L)  # Table E.1: v = 2(2h + L)

    # --- terrain statistics that enter the drive power (Eqs. 2.10-2.12) ---
    theta_bar = tr.mean_slope(-d.theta_dn, d.theta_up, terr.slope_sigma, terr.slope_mean)  # Eq. (2.10)
    Nb = tr.encounter_rate(0.0, d.h, width, terr.bump_L, terr.bump_s)  # Eq. (2.11)
    Yb = np.nan_to_num(tr.mean_encountered_size(0.0, d.h, width, terr.bump_s))  # Eq. (2.12)
    Nd = tr.encounter_rate(0.0, d.L, width, terr.ditch_L, terr.ditch_s)
    Yd = np.nan_to_num(tr.mean_encountered_size(0.0, d.L, width, terr.ditch_s))
    # Threshold impedances scale exactly with W: evaluate at W = 1 N once.
    bfm = mech.bump_front_forces(1.0, B, d.eps, z_cg, d.d_w, Yb, mu, f).FT2
    brm = mech.bump_rear_forces(1.0, B, d.eps, z_cg, d.d_w, Yb, mu, f).FT1
    dfm = mech.ditch_front_forces(1.0, B, d.eps, z_cg, d.d_w, Yd, mu, f).FT2
    drm = mech.ditch_rear_forces(1.0, B, d.eps, z_cg, d.d_w, Yd, mu, f).FT1
    r_bump_unit = np.nan_to_num(rb.obstacle_resistance(bfm, brm))  # Eq. (2.9) per newton of weight
    r_ditch_unit = np.nan_to_num(rb.obstacle_resistance(dfm, drm))

    m_fixed = k.payload_mass + k.electronics_mass + k.thermal_mass
    m_chassis = rb.chassis_mass(k.chassis_density, d.b_c, d.h_c, B, C)
    m_wheels = rb.wheel_mass(d.d_w, d.b_w)
    m_struct = m_fixed + m_chassis + m_wheels

    def subsystem(m):
        W = m * g
        R_slope = W * np.sin(theta_bar) + slope_soil_resistance(W, theta_bar, d, z_cg, mission)  # slope gravity + soil resistance of 4 wheels
        P_drive = rb.drive_power(v, R_slope, Nb, Yb, r_bump_unit * W, Nd, Yd, r_ditch_unit * W)  # Eq. (2.8)
        P = P_drive + k.electrical_power
        m_motor = rb.motor_mass(P_drive, k.motor_a, k.motor_b, k.motor_power_ref)  # Eq. (2.16)
        m_solar = rb.solar_mass(P, k.solar_density, k.solar_oversizing, k.solar_efficiency, k.solar_irradiance, opts.solar_oversizing)
        m_batt = rb.battery_mass(P, k.battery_backup_time, k.battery_specific_energy)
        m_mgmt = rb.management_mass(P, k.power_management_coefficient)
        return P_drive, P, m_motor, m_solar, m_batt, m_mgmt

    m = np.asarray(m_struct, dtype=float) * 1.2
    # A row stops updating once it has converged, so that its result is the same
    # bits whether it is evaluated alone or in a batch with slower rows.
    converged = np.zeros(np.shape(m), dtype=bool)
    for _ in range(max_iter):
        P_drive, P, m_motor, m_solar, m_batt, m_mgmt = subsystem(m)
        m_new = m_struct + m_motor + m_solar + m_batt + m_mgmt  # Eq. (2.13)
        with np.errstate(invalid="ignore"):
            now = np.isfinite(m_new) & (np.abs(m_new - m) <= rtol * np.abs(m_new))  # inf - inf is not convergence
        m = np.where(converged, m, m_new)
        converged = converged | now
        if np.all(converged | ~np.isfinite(m)):
            break
    m = np.where(converged & np.isfinite(m), m, np.inf)
    P_drive, P, m_motor, m_solar, m_batt, m_mgmt = subsystem(np.where(np.isfinite(m), m, m_struct))
    W = m * g
    Wfin = np.where(np.isfinite(W), W, m_struct * g)

    # --- margins (Table 3.2) ---
    mg = {}
    mg["uphill_stability"] = d.theta_up - mech.uphill_stability_limit(B, d.eps, z_cg)  # B.1
    R1u, R2u = mech.slope_axle_loads(Wfin, B, d.eps, z_cg, d.theta_up)
    Fdp_up = _axle_traction(R1u, d, soil, k, opts) + _axle_traction(R2u, d, soil, k, opts) - Wfin * np.sin(d.theta_up)  # B.6
    mg["uphill_traction"] = -Fdp_up
    mg["downhill_stability"] = d.theta_dn - mech.downhill_stability_limit(B, d.eps, z_cg)  # B.2
    mg["crosshill_stability"] = 0.5 * (d.theta_up + d.theta_dn) - mech.crosshill_stability_limit(C, d.b_w, z_cg)  # B.3
    bf = mech.bump_front_forces(Wfin, B, d.eps, z_cg, d.d_w, d.h, mu, f)
    br = mech.bump_rear_forces(Wfin, B, d.eps, z_cg, d.d_w, d.h, mu, f)
    mg["bump_front_traction"] = bf.FT2 - _axle_traction(bf.R2, d, soil, k, opts)  # B.15
    mg["bump_rear_traction"] = br.FT1 - _axle_traction(br.R1, d, soil, k, opts)  # B.26
    mg["bump_force"] = -br.R2  # B.25
    mg["bump_stability"] = d.h - mech.bump_stability_limit(B, d.eps, z_cg, d.d_w, opts.bump_stability)  # B.8, B.9
    mg["bump_clearance"] = d.h - d.d_w  # B.30
    df = mech.ditch_front_forces(Wfin, B, d.eps, z_cg, d.d_w, d.L, mu, f)
    dr = mech.ditch_rear_forces(Wfin, B, d.eps, z_cg, d.d_w, d.L, mu, f)
    mg["ditch_front_traction"] = df.FT2 - _axle_traction(df.R2, d, soil, k, opts)  # B.36
    mg["ditch_rear_traction"] = dr.FT1 - _axle_traction(dr.R1, d, soil, k, opts)  # B.49
    mg["ditch_clearance"] = d.L - d.d_w  # B.54 (erratum 16)
    sy = k.yield_strength
    mg["uphill_stress"] = ch.slope_stress(Wfin, B, d.eps, z_cg, z_ch, d.b_c, d.h_c, d.theta_up) - sy
    mg["downhill_stress"] = ch.downhill_stress(Wfin, B, d.eps, z_cg, z_ch, d.b_c, d.h_c, d.theta_dn, opts.downhill_stress) - sy
    mg["crosshill_stress"] = ch.crosshill_stress(Wfin, B, C, d.b_w, d.eps, z_cg, d.b_c, d.h_c, 0.5 * (d.theta_up + d.theta_dn)) - sy
    mg["bump_stress"] = ch.bump_stress(bf, br, B, d.eps, d.d_w, d.b_c, d.h_c) - sy
    mg["ditch_stress"] = ch.ditch_stress(df, dr, Wfin, B, d.eps, z_cg, z_ch, d.d_w, d.b_c, d.h_c, opts.ditch_moment_c32) - sy
    mg["wheel_separation"] = d.d_w - B + k.min_wheel_separation
    mg["cog_forward_limit"] = d.eps - 0.5 * B
    mg["cog_backward_limit"] = -np.asarray(d.eps) - 0.5 * B
    mg["min_wheel_width"] = k.min_wheel_width_ratio - d.b_w / d.d_w
    mg["chassis_thickness_ratio"] = d.h_c / d.b_c - k.chassis_thickness_ratio
    level = wheel_forces(0.25 * Wfin, d.d_w, d.b_w, soil, k, opts)
    mg["sinkage_limit"] = _max_level_sinkage(Wfin, d, z_cg, mission) - k.max_sinkage_ratio * d.d_w  # A.5

    # --- ESLV (Table 3.4, Eq. 3.15) ---
    cls = es.obstacle_classes(
        v=v, patch=B, width=width, theta_up=d.theta_up, theta_dn=d.theta_dn, slope_sigma=terr.slope_sigma,
        h=d.h, L=d.L, bump_L=terr.bump_L, bump_s=terr.bump_s, ditch_L=terr.ditch_L, ditch_s=terr.ditch_s,
        k_slope=mission.delays.k_slope, t_star_bump=mission.delays.t_star_bump,
        t_star_ditch=mission.delays.t_star_ditch, slope_mean=terr.slope_mean,
    )
    if getattr(mission.model, "eslv", "thesis") == "map_calibrated":  # [model] eslv: the map-calibrated ESLV
        eta = cv.design_covering(d, terr).total
        res = ec.calibrated_result(v, cls, eta)  # K_c, K_m stay Table 3.4's
        objective = ec.objective_eslv(v, cls, eta)  # continued past η_c for the optimizer
    else:
        res = es.eslv(v, cls)  # Eq. (3.15)
        objective = None  # the optimizer continues Eq. (3.15) itself
    masses = {
        "payload": k.payload_mass + np.zeros(np.shape(m)),  # not 0 * m: that is NaN for an infinite mass
        "electronics": k.electronics_mass + np.zeros(np.shape(m)),
        "thermal": k.thermal_mass + np.zeros(np.shape(m)),
        "chassis": m_chassis,
        "wheels": m_wheels,
        "motors": m_motor,
        "power": m_solar + m_batt + m_mgmt,
        "solar": m_solar,
        "battery": m_batt,
        "management": m_mgmt,
        "robot": m,
    }
    return dict(
        v=v, z_cg=z_cg, z_chassis=z_ch, margins=mg, masses=masses, eslv=res, eslv_objective=objective, mass_converged=converged,
        drive_power=P_drive, total_power=P, mean_slope=theta_bar, level=level, weight=W,
        bump_front=bf, bump_rear=br, ditch_front=df, ditch_rear=dr,
    )


def margin_scales(mission, design_B=None) -> dict:
    """Characteristic size of each margin, used to normalise them (optimizer, 'active' test)."""
    k = mission.constants
    W_ref = (k.payload_mass + k.electronics_mass + k.thermal_mass) * k.gravity
    s = {}
    for name, unit in CONSTRAINT_UNITS.items():
        s[name] = {"kg": mission.budget.mass_budget, "rad": 1.0, "N": W_ref, "Pa": k.yield_strength, "m": 0.1, "-": 1.0}[unit]
    return s


@dataclass(frozen=True)
class Evaluation:
    """A design evaluated on a mission, all SI.  See the README for the JSON schema.

    Attributes
    ----------
    design : RobotDesign
    team : int
        Team size r used for CESLV and the mass constraint.
    nominal_velocity : float
        v = 2(2h + L) [m/s].
    eslv, ceslv : float
        [m/s]; 0 when ``eslv_finite`` is False (K_m >= 1).
    eslv_finite : bool
    K_c, K_m : dict
        Per-class contributions and ``"total"`` [-].
    N_per_m, T_hat, NT_per_m : dict
        Per-class encounters per metre [1/m], delay per encounter [s] and their
        product, delay per metre of path [s/m].
    masses : dict
        Subsystem masses [kg]: payload, electronics, thermal, chassis, wheels,
        motors, power (= solar + battery + management) and robot.
    team_mass : float
        r x robot mass [kg].
    margins : dict
        Every Table 3.2 constraint (:data:`CONSTRAINTS`), <= 0 satisfied, SI.
    normalized_margins : dict
        Margins divided by :func:`margin_scales`.
    active : tuple
        Constraints whose normalised margin is within ``active_tol`` of zero.
    feasible : bool
        All margins finite and normalised margins <= ``feasibility_tol``.
    drive_power, total_power : float
        [W].
    z_cg : float
        CoG height of the chosen reading [m].
    mass_converged : bool
        Whether the implicit mass loop converged.
    params : dict
        Every mission value used (SI) and the model options.
    covering : dict
        Covering number of the design's map-mode keep-out discs
        (:func:`rovsim.model.covering.design_covering`, analytic limits h, L):
        ``bump``, ``ditch``, ``total`` [-], ``area_fraction`` = 1 - e^{-total}
        and the equal-disc percolation threshold, for comparison.
    """

    design: rb.RobotDesign
    team: int
    nominal_velocity: float
    eslv: float
    ceslv: float
    eslv_finite: bool
    K_c: dict
    K_m: dict
    N_per_m: dict
    T_hat: dict
    NT_per_m: dict
    masses: dict
    team_mass: float
    margins: dict
    normalized_margins: dict
    active: tuple
    feasible: bool
    drive_power: float
    total_power: float
    mean_slope: float
    z_cg: float
    mass_converged: bool
    params: dict = field(repr=False)
    feasibility_tol: float = 1e-6
    active_tol: float = 1e-3
    covering: dict = field(default_factory=dict)

    @property
    def violated(self) -> tuple:
        """Names of the violated constraints."""
        return tuple(n for n, v in self.normalized_margins.items() if not (np.isfinite(v) and v <= self.feasibility_tol))

    def to_dict(self) -> dict:
        """JSON-ready dict with stable keys (README: 'Evaluation JSON schema')."""
        return {
            "schema": "rovsim.evaluation/1",
            "team": self.team,
            "design": self.design.to_dict(),
            "nominal_velocity_m_s": self.nominal_velocity,
            "eslv_m_s": self.eslv,
            "ceslv_m_s": self.ceslv,
            "eslv_finite": self.eslv_finite,
            "K_c": dict(self.K_c),
            "K_m": dict(self.K_m),
            "N_per_m": dict(self.N_per_m),
            "T_hat_s": dict(self.T_hat),
            "NT_s_per_m": dict(self.NT_per_m),
            "masses_kg": dict(self.masses),
            "team_mass_kg": self.team_mass,
            "drive_power_W": self.drive_power,
            "total_power_W": self.total_power,
            "mean_slope_rad": self.mean_slope,
            "z_cg_m": self.z_cg,
            "mass_converged": self.mass_converged,
            "margins": dict(self.margins),
            "normalized_margins": dict(self.normalized_margins),
            "active_constraints": list(self.active),
            "violated_constraints": list(self.violated),
            "feasible": self.feasible,
            "covering": dict(self.covering),
            "params": self.params,
        }


def _f(x) -> float:
    return float(np.asarray(x))


def evaluate(design: rb.RobotDesign, mission, team: int = 1, feasibility_tol: float = 1e-6, active_tol: float = 1e-3) -> Evaluation:
    """Evaluate one design on a mission for a team of ``team`` robots.

    Parameters
    ----------
    design : RobotDesign
        Decision variables, SI.
    mission : Mission
    team : int
        Team size r >= 1.
    feasibility_tol, active_tol : float
        Tolerances on the normalised margins (see :func:`margin_scales`).
    """
    from rovsim.io.mission import MissionError

    if isinstance(team, bool) or not isinstance(team, (int, np.integer)) or team < 1:
        raise MissionError("evaluate", [("team", f"{team!r} must be an integer >= 1")])
    vals = design.to_array()
    if not np.all(np.isfinite(vals)):
        bad = [n for n, x in zip(rb.DESIGN_VARIABLES, vals) if not np.isfinite(x)]
        raise MissionError("design", [(n, "must be finite") for n in bad])
    c = _core(design, mission)
    r = c["eslv"]
    covering = cv.design_covering(design, mission.terrain)
    if getattr(mission.model, "eslv", "thesis") == "map_calibrated":  # warn outside the calibration's fitted range
        ec.check_fitted_range(design, mission, float(covering.total), action="warn", what=f"the design (team of {team})")
    team_mass = team * _f(c["masses"]["robot"])
    margins = {n: _f(c["margins"][n]) for n in CONSTRAINTS if n != "mass"}
    margins = {"mass": team_mass - mission.budget.mass_budget, **margins}
    scales = margin_scales(mission)
    norm = {n: margins[n] / scales[n] for n in CONSTRAINTS}
    finite = bool(np.asarray(r.finite))
    K_c = {cl: _f(r.K[cl]) for cl in es.CROSS_CLASSES}
    K_c["total"] = _f(r.K_c)
    K_m = {cl: _f(r.K[cl]) for cl in es.AVOID_CLASSES}
    K_m["total"] = _f(r.K_m)
    N = {cl: _f(r.classes.N[cl]) for cl in es.CLASSES}
    T = {cl: _f(r.classes.T_hat[cl]) for cl in es.CLASSES}
    e = _f(r.eslv)
    return Evaluation(
        design=design,
        team=int(team),
        nominal_velocity=_f(c["v"]),
        eslv=e,
        ceslv=float(team * e),
        eslv_finite=finite,
        K_c=K_c,
        K_m=K_m,
        N_per_m=N,
        T_hat=T,
        NT_per_m={cl: N[cl] * T[cl] for cl in es.CLASSES},
        masses={key: _f(c["masses"][key]) for key in (*MASS_KEYS, "solar", "battery", "management", "robot")},
        team_mass=team_mass,
        margins=margins,
        normalized_margins=norm,
        active=tuple(n for n in CONSTRAINTS if np.isfinite(norm[n]) and abs(norm[n]) <= active_tol),
        feasible=bool(all(np.isfinite(x) and x <= feasibility_tol for x in norm.values())),
        drive_power=_f(c["drive_power"]),
        total_power=_f(c["total_power"]),
        mean_slope=_f(c["mean_slope"]),
        z_cg=_f(c["z_cg"]),
        mass_converged=bool(np.asarray(c["mass_converged"])),
        params=mission.to_dict(),
        feasibility_tol=feasibility_tol,
        active_tol=active_tol,
        covering=covering.to_dict(),
    )


@dataclass(frozen=True)
class BatchEvaluation:
    """Vectorised evaluation of n designs (arrays of shape (n,)).

    ``margins`` has shape (n, len(CONSTRAINTS)) in :data:`CONSTRAINTS` order,
    SI; ``normalized`` is the same divided by :func:`margin_scales`.
    """

    eslv: np.ndarray
    ceslv: np.ndarray
    robot_mass: np.ndarray
    margins: np.ndarray
    normalized: np.ndarray
    K_c: np.ndarray
    K_m: np.ndarray
    nominal_velocity: np.ndarray
    eslv_objective: np.ndarray | None = None  #: [model] eslv = "map_calibrated": the ESLV continued past η_c (else None)


def evaluate_batch(X, mission, team: int = 1) -> BatchEvaluation:
    """Evaluate an (n, 10) array of designs at once (see :func:`evaluate`)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    d = rb.RobotDesign.from_array(X) if X.shape[0] > 1 else rb.RobotDesign(*(X[:, i] for i in range(X.shape[1])))
    with np.errstate(all="ignore"):
        c = _core(d, mission)
    n = X.shape[0]
    m = np.broadcast_to(c["masses"]["robot"], (n,))
    cols = [team * m - mission.budget.mass_budget] + [np.broadcast_to(c["margins"][k], (n,)) for k in CONSTRAINTS[1:]]
    margins = np.stack(cols, axis=1)
    scales = margin_scales(mission)
    normalized = margins / np.array([scales[k] for k in CONSTRAINTS])
    r = c["eslv"]
    e = np.broadcast_to(r.eslv, (n,))
    return BatchEvaluation(
        eslv=np.array(e), ceslv=team * np.array(e), robot_mass=np.array(m), margins=margins, normalized=normalized,
        K_c=np.broadcast_to(r.K_c, (n,)).copy(), K_m=np.broadcast_to(r.K_m, (n,)).copy(),
        nominal_velocity=np.broadcast_to(c["v"], (n,)).copy(),
        eslv_objective=None if c["eslv_objective"] is None else np.broadcast_to(c["eslv_objective"], (n,)).copy(),
    )
