"""The design optimizer (rovsim.optimize.design): known optima, feasibility, seeds, starts, infeasible inputs.

Truths used here:

* a 2-variable reduction of the real model (θ_up and h/d_w free, everything
  else fixed at a strictly feasible variant of Table 4.3), brute-forced on a
  101 x 101 grid with ``evaluate_batch``, and its optimum located
  independently as the vertex of the two constraints active there (uphill
  stability fixes θ_up in closed form, B.1; the bump rear-traction margin is
  then solved for h with ``scipy.optimize.brentq``);
* re-evaluation of every returned design with :func:`rovsim.evaluate`;
* the prefix property of the seeded starts (more starts -> superset of work);
* the mass floor r x (payload + electronics + thermal) of Eq. (2.13).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.optimize import brentq

from rovsim.optimize import design as ds
from rovsim.model import evaluation as ev
from rovsim.model import mechanics as mech
from rovsim.io.mission import MissionError
from rovsim.errors import RovsimError
from rovsim.model.robot import RobotDesign


# ----------------------------------------------------------------------------
# Shared optimizer runs (module scope: each costs a few seconds)
# ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def run8(mission):
    """Teams 11 and 12 (the thesis's two best), 8 seeded starts (one wave)."""
    return ds.optimize_teams(mission, [11, 12], starts=8, seed=0)


@pytest.fixture(scope="module")
def run16(mission):
    """The same with 16 starts (two waves); its first wave is exactly run8's."""
    return ds.optimize_teams(mission, [11, 12], starts=16, seed=0)


# ----------------------------------------------------------------------------
# Known optimum: a 2-variable reduction of the real model
# ----------------------------------------------------------------------------
def _reduced_space(mission, table43):
    """θ_up in [0.5, 1.2] rad and h/d_w in [0.05, 0.6] free; the other eight coordinates fixed
    (lower == upper) at Table 4.3 with b_w = 0.11 d_w (Table 4.3 sits exactly on the minimum wheel
    width, where rounding decides feasibility)."""
    base = dataclasses.replace(table43, b_w=0.11 * table43.d_w)
    x = base.to_array()
    q = x.copy()
    q[3], q[8], q[9] = x[3] / (0.5 * x[0]), x[8] / x[1], x[9] / x[1]  # the ratio coordinates of BOUNDS
    lo, hi, lg = list(q), list(q), list(ds.DEFAULT_SPACE.log)
    for i, (a, b) in {6: (0.5, 1.2), 8: (0.05, 0.6)}.items():
        lo[i], hi[i], lg[i] = a, b, False
    return base, ds.VariableSpace(tuple(lo), tuple(hi), tuple(lg))


def test_reduced_problem_matches_brute_force_and_vertex(mission, table43):
    base, space = _reduced_space(mission, table43)
    team = 12
    # Brute force: a 101 x 101 grid of the two free coordinates.
    n = 101
    g1, g2 = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n), indexing="ij")
    U = np.full((n * n, 10), 0.5)
    U[:, 6], U[:, 8] = g1.ravel(), g2.ravel()
    X = space.to_design_array(U)
    b = ev.evaluate_batch(X, mission, team=team)
    feasible = np.all(b.normalized <= 0.0, axis=1)
    assert 0.1 < feasible.mean() < 0.9  # the constraints cut the square: the test is not trivial
    grid_best = np.max(np.where(feasible, b.ceslv, -np.inf))

    opt = ds.optimize_teams(mission, [team], starts=8, seed=0, neighbours=False, space=space)[team]
    assert opt.feasible
    # Every grid point is feasible for the optimizer, so it must do at least as well (1e-9: rounding).
    assert opt.ceslv >= grid_best - 1e-9
    # ... and not better than the grid allows: CESLV changes by < 2 % per grid cell here (|dCESLV/dθ| ~ 3 m/s/rad
    # times a cell of 0.007 rad, |dCESLV/dh| ~ 30 m/s/m times 0.0024 m), so 2 % is a generous bound.
    assert opt.ceslv <= grid_best * 1.02

    # Independent location of the optimum: the vertex of uphill stability (B.1, closed form) and bump rear traction.
    e = opt.evaluation
    assert {"uphill_stability", "bump_rear_traction"} <= set(e.active)
    z_cg = e.z_cg
    theta_star = float(mech.uphill_stability_limit(base.B, base.eps, z_cg))

    def rear_margin(h):
        d = dataclasses.replace(base, theta_up=theta_star, h=h)
        return ev.evaluate(d, mission, team=team).margins["bump_rear_traction"]

    # Bracket below the pole of B.25's denominator (near h = 0.47 d_w, beyond which the bump-force
    # constraint R_2 >= 0 is what excludes the designs): the margin is -160 N at 0.05 d_w and +190 N at 0.4 d_w.
    h_star = brentq(rear_margin, 0.05 * base.d_w, 0.4 * base.d_w, xtol=1e-12)
    vertex = ev.evaluate(dataclasses.replace(base, theta_up=theta_star, h=h_star), mission, team=team)
    # SLSQP stops FEASIBILITY_MARGIN (1e-7 normalised) inside the constraints: the variables agree to ~1e-6.
    assert opt.design.theta_up == pytest.approx(theta_star, rel=1e-5)
    assert opt.design.h == pytest.approx(h_star, rel=1e-4)
    assert opt.ceslv == pytest.approx(vertex.ceslv, rel=1e-5)


# ----------------------------------------------------------------------------
# Every returned design satisfies every margin
# ----------------------------------------------------------------------------
def test_every_returned_design_satisfies_every_margin(mission, run8, run16):
    for run in (run8, run16):
        for r, t in run.items():
            assert t.feasible and t.blocking == ()
            e = ev.evaluate(t.design, mission, team=r)  # an independent re-evaluation
            assert set(e.margins) == set(ev.CONSTRAINTS)
            bad = {k: v for k, v in e.margins.items() if not (np.isfinite(v) and v <= 0.0)}
            assert bad == {}, f"team {r}: violated margins {bad}"
            assert e.mass_converged and e.eslv_finite
            assert t.ceslv == pytest.approx(r * e.eslv, rel=1e-12)  # CESLV = r ESLV (Eq. 3.18)
            assert e.team_mass <= mission.budget.mass_budget


# ----------------------------------------------------------------------------
# Seeds and starts
# ----------------------------------------------------------------------------
def test_sobol_starts_are_nested_prefixes():
    big = ds.sobol_starts(32, seed=7)
    for n in (1, 5, 8, 16, 31):
        np.testing.assert_array_equal(ds.sobol_starts(n, seed=7), big[:n])
    assert big.shape == (32, 10) and np.all((big >= 0) & (big < 1))
    assert not np.array_equal(ds.sobol_starts(8, seed=8), big[:8])  # the seed matters


def test_more_starts_never_give_a_worse_optimum(run8, run16):
    # (Same seed, same tradespace: tests/test_tradespace.py::test_same_seed_identical_tradespace.)
    for r in run8:
        assert run16[r].ceslv >= run8[r].ceslv
        assert run16[r].n_starts > run8[r].n_starts
        assert run16[r].n_evaluations > run8[r].n_evaluations


def test_table43_warm_start_is_improved(mission, table43):
    """Table 4.3 as the only start at r = 12: the optimum must be at least its CESLV."""
    e43 = ev.evaluate(table43, mission, team=12)
    assert e43.feasible
    t = ds.optimize_team(mission, 12, starts=0, warm_starts=[table43])
    assert t.feasible and t.best_start == "user 0"
    assert t.ceslv >= e43.ceslv


# ----------------------------------------------------------------------------
# Infeasible inputs
# ----------------------------------------------------------------------------
def test_mass_budget_below_fixed_masses_is_reported_not_numbered(mission):
    m0 = ds.fixed_mass(mission)  # payload + electronics + thermal
    m = mission.replace(**{"budget.mass_budget": 2.5 * m0})
    res = ds.optimize_teams(m, [3, 4], starts=1, seed=0)
    for r in (3, 4):
        t = res[r]
        assert not t.feasible and t.ceslv is None and t.eslv is None and t.design is None
        assert t.blocking == ("mass",)
        assert "mass budget" in t.message and "payload + electronics + thermal" in t.message
        assert f"{2.5 * m0:.3f} kg" in t.message and f"{r * m0:.3f} kg" in t.message
        d = t.to_dict()
        assert d["ceslv_m_s"] is None and d["feasible"] is False and d["blocking"] == ["mass"]


def test_tight_budget_names_the_blocking_constraints(mission):
    """A budget 1 % above the fixed masses: no room for chassis, wheels, motors and power."""
    m = mission.replace(**{"budget.mass_budget": 1.01 * ds.fixed_mass(mission)})
    t = ds.optimize_team(m, 1, starts=1, seed=0)
    assert not t.feasible and t.ceslv is None
    assert "mass" in t.blocking
    assert t.max_violation is not None and t.max_violation > 0
    assert t.least_violating is not None
    assert "no feasible design" in t.message and "mass" in t.message
    # The reported blocking set is exactly what evaluate finds at the least-violating design.
    e = ev.evaluate(t.least_violating, m, team=1, feasibility_tol=0.0)
    assert set(t.blocking) <= set(e.violated) | set(ds._BOUND_CONSTRAINTS)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"teams": [0]}, "team"),
        ({"teams": [2.5]}, "team"),
        ({"teams": [True]}, "team"),
        ({"teams": [3], "starts": -1}, "starts"),
        ({"teams": [3], "warm_starts": [np.ones(3)]}, "warm_starts"),
        ({"teams": [3], "warm_starts": [np.full(10, np.nan)]}, "warm_starts"),
    ],
)
def test_bad_arguments_give_clear_errors(mission, kwargs, field):
    with pytest.raises(RovsimError) as exc:
        ds.optimize_teams(mission, **kwargs)
    assert isinstance(exc.value, MissionError)
    assert field in str(exc.value)


def test_unknown_objective(mission):
    with pytest.raises(ValueError, match="objective"):
        ds.optimize_teams(mission, [1], starts=1, objective="speed")


# ----------------------------------------------------------------------------
# Scaled variables
# ----------------------------------------------------------------------------
def test_variable_space_round_trip_and_bounds():
    sp = ds.DEFAULT_SPACE
    u = np.random.default_rng(3).random((200, 10))
    x = sp.to_design_array(u)
    np.testing.assert_allclose(sp.from_design_array(x), u, rtol=0, atol=1e-12)  # float round trip
    d = RobotDesign.from_array(x)
    # The bound-implied constraints of Table 3.2 hold for every point of the box.
    assert np.all(np.abs(d.eps) <= 0.5 * d.B * (1 + 1e-15))
    assert np.all(d.h <= d.d_w * (1 + 1e-15)) and np.all(d.L <= d.d_w * (1 + 1e-15))


# ----------------------------------------------------------------------------
# Strategy (b) of §3.3
# ----------------------------------------------------------------------------
def test_strategy_b(mission, run8):
    sb = ds.strategy_b(mission, starts=8, seed=0)
    eff = sb.efficient
    assert eff.feasible and eff.objective == "eslv_per_mass" and eff.team == 1
    m_robot = eff.evaluation.masses["robot"]
    assert sb.team_real == pytest.approx(mission.budget.mass_budget / m_robot, rel=1e-12)
    assert sorted(sb.candidates) == sorted({int(np.floor(sb.team_real)), int(np.ceil(sb.team_real))})
    # The r = 12 CESLV optimum also satisfies every constraint for one robot, so the mass-efficient design
    # must be at least as efficient (ESLV per kg), up to local optimality (0.5 %).
    e12 = run8[12].evaluation
    assert eff.eslv / m_robot >= e12.eslv / e12.masses["robot"] * (1 - 5e-3)
    # Each candidate is a verified CESLV optimum at least as good as the mass-efficient design scaled to it
    # (that design was one of its warm starts, when it fits the team's budget).
    for r, t in sb.candidates.items():
        assert t.feasible
        e = ev.evaluate(eff.design, mission, team=r)
        if e.feasible:
            assert t.ceslv >= e.ceslv
    assert sb.best_team in sb.candidates
    d = sb.to_dict()
    assert d["best_team"] == sb.best_team and d["eslv_per_kg"] == pytest.approx(eff.eslv / m_robot)
