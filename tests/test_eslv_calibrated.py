"""The map-calibrated ESLV (rovsim/model/eslv_calibrated.py) and ``[model] eslv``.

Truths: the limiting case of the form (no correction: τ = 1, b_c = 1 gives
v / (1 + K_c), the thesis's Eq. 3.15 with K_m = 0); the stored map-mode runs
(validation/data/eslv_calibration_data.json, full-knowledge map mode, not the
model) for the held-out error; the optimizer's own optimality (the calibrated
optimum is at least as good under the calibrated objective as the thesis's
design); byte-identical defaults.
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from _script_loader import load_module
from rovsim.io.mission import MISSIONS_DIR, MissionError, load_mission
from rovsim.model import eslv as es
from rovsim.model import eslv_calibrated as ec
from rovsim.model.evaluation import evaluate, evaluate_batch
from rovsim.model.robot import named_design

ROOT = Path(__file__).resolve().parents[1]
IDENTITY = {"alpha_usm": 0.0, "alpha_dsm": 0.0, "a_keepout": 0.0, "eta_c": 1.128,
            "b_usc0": 1.0, "b_usc1": 0.0, "b_bc0": 1.0, "b_bc1": 0.0, "b_dc0": 1.0, "b_dc1": 0.0}


@pytest.fixture(scope="module")
def mars():
    return load_mission(MISSIONS_DIR / "mars_viking1.toml")


@pytest.fixture(scope="module")
def cal(mars):
    return mars.replace(**{"model.eslv": "map_calibrated"})


def test_identity_coefficients_reduce_to_eq_3_15_without_avoided_classes():
    K = {"usc": 0.17, "usm": 0.0, "dsc": 0.0, "dsm": 0.0, "bc": 0.2, "bm": 0.0, "dc": 0.1, "dm": 0.0}
    v = 1.5
    got = ec.calibrated_eslv(v, K, 0.4, IDENTITY)
    classes = es.ObstacleClasses(N={c: K[c] for c in es.CLASSES}, T_hat={c: 1.0 / v for c in es.CLASSES})
    assert float(got.eslv) == pytest.approx(float(es.eslv(v, classes).eslv), rel=1e-14)  # v (1-0)/(1+K_c)
    assert float(got.eslv) == pytest.approx(v / 1.47, rel=1e-14)  # by hand: 1 + 0.17 + 0.2 + 0.1


def test_tortuosity_by_hand_and_no_finite_value_beyond_eta_c():
    c = dict(IDENTITY, alpha_usm=0.2, alpha_dsm=0.5, a_keepout=0.1, eta_c=1.0)
    # 1 + 0.2*0.1 + 0.5*0.04 + 0.1*0.5/(1-0.5) = 1.14
    assert float(ec.tortuosity(0.1, 0.04, 0.5, c)) == pytest.approx(1.14, rel=1e-14)
    K = dict.fromkeys(es.CLASSES, 0.0)
    eta = np.array([0.5, 0.999, 1.0, 1.3])
    r = ec.calibrated_eslv(2.0, K, eta, c)
    assert r.finite.tolist() == [True, True, False, False]
    assert r.eslv[2] == 0.0 and r.eslv[3] == 0.0
    assert 0 < r.eslv[1] < 0.03 * r.eslv[0]  # it falls towards 0 as η -> η_c (detours diverge)


def test_continued_eslv_matches_below_eta_s_and_keeps_falling_beyond():
    K = {"usc": 0.15, "usm": 0.01, "dsc": 0.0, "dsm": 0.05, "bc": 0.3, "bm": 0.05, "dc": 0.1, "dm": 0.0}
    eta_s = ec.CONTINUATION_FRACTION * ec.COEFFICIENTS["eta_c"]
    eta = np.linspace(0.1, eta_s, 7)
    np.testing.assert_allclose(ec.continued_eslv(2.0, K, eta), ec.calibrated_eslv(2.0, K, eta).eslv, rtol=1e-13)
    h = 1e-7  # value and slope continuous at η_s (one-sided differences agree to O(h))
    f = lambda x: float(ec.continued_eslv(2.0, K, x))  # noqa: E731
    assert f(eta_s + h) == pytest.approx(f(eta_s), rel=1e-5)
    assert (f(eta_s + h) - f(eta_s)) / h == pytest.approx((f(eta_s) - f(eta_s - h)) / h, rel=1e-4)
    beyond = ec.continued_eslv(2.0, K, np.array([1.2, 1.5, 2.0]))
    assert np.all(np.diff(beyond) < 0) and np.all(beyond > 0)


def test_quick_fit_reproduces_stored_coefficients_and_held_out_error(tmp_path):
    mod = load_module(ROOT / "validation" / "eslv_calibration.py")
    assert mod.main([str(tmp_path), "--quick"]) == 0
    doc = json.loads((tmp_path / "eslv_calibration.json").read_text())
    # the module's stored coefficients are the fit of the stored data (rounded to 5 decimals by the script)
    for k, v in doc["coefficients"].items():
        assert ec.COEFFICIENTS[k] == pytest.approx(v, abs=2e-3), k
    held = [r for r in doc["cases"] if r["category"] in ("new design", "new density", "new design + density")]
    assert len(held) >= 20 and {r["category"] for r in held} == {"new design", "new density", "new design + density"}
    inside = [r for r in held if r["in_fitted_range"]]
    assert inside and max(abs(r["err_calibrated"]) for r in inside) < 0.03  # the target
    # and the thesis is much further off on the same cases (the calibration is not vacuous)
    assert np.sqrt(np.mean([r["err_thesis"] ** 2 for r in inside])) > 0.08
    assert "| design |" in (tmp_path / "summary.md").read_text()


def test_default_is_thesis_and_hash_dict_unchanged(mars):
    assert mars.model.eslv == "thesis"
    assert "eslv" not in mars.to_dict()["model"]
    explicit = mars.replace(**{"model.eslv": "thesis"})
    assert explicit.to_dict() == mars.to_dict()
    assert mars.replace(**{"model.eslv": "map_calibrated"}).to_dict()["model"]["eslv"] == "map_calibrated"
    d = named_design("thesis-table-4.3")
    assert evaluate(d, explicit, 3).to_dict() == evaluate(d, mars, 3).to_dict()


def test_bad_choice_names_the_field(mars):
    with pytest.raises(MissionError, match="eslv"):
        mars.replace(**{"model.eslv": "map"})


def test_evaluate_uses_calibrated_eslv_and_batch_agrees(mars, cal):
    d = named_design("thesis-table-4.3")
    e = evaluate(d, cal, 4)
    ref = evaluate(d, mars, 4)
    K = {**{k: ref.K_c[k] for k in es.CROSS_CLASSES}, **{k: ref.K_m[k] for k in es.AVOID_CLASSES}}
    want = float(ec.calibrated_eslv(ref.nominal_velocity, K, ref.covering["total"]).eslv)
    assert e.eslv == pytest.approx(want, rel=1e-12) and e.ceslv == pytest.approx(4 * want, rel=1e-12)
    assert e.K_c == ref.K_c and e.margins == ref.margins  # only the ESLV changes
    X = np.stack([d.to_array(), d.to_array() * 1.01])
    b = evaluate_batch(X, cal, 4)
    assert b.eslv[0] == pytest.approx(e.eslv, rel=1e-12)


def test_out_of_range_warns_and_can_raise(mars, cal):
    d = named_design("thesis-table-4.3")
    with warnings.catch_warnings():
        warnings.simplefilter("error", ec.CalibrationRangeWarning)
        evaluate(d, cal, 1)  # in range: silent
    rough = cal.replace(**{"terrain.slope_sigma": "15 deg"})
    with pytest.warns(ec.CalibrationRangeWarning, match="slope_sigma"):
        evaluate(d, rough, 1)
    dense = cal.replace(**{"terrain.bump_L": "7.5 1/m^2", "terrain.ditch_L": "7.5 1/m^2"})
    eta = float(evaluate(d, mars.replace(**{"terrain.bump_L": "7.5 1/m^2", "terrain.ditch_L": "7.5 1/m^2"}), 1).covering["total"])
    assert eta > ec.FITTED_RANGE["covering"][1]
    with pytest.raises(ec.CalibrationRangeError, match="covering"):
        ec.check_fitted_range(d, dense, eta, action="raise")


def test_calibrated_objective_changes_the_design(mars, cal):
    from rovsim.optimize.design import optimize_teams

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ec.CalibrationRangeWarning)
        t = optimize_teams(mars, (12,), starts=2, seed=0)[12]
        c = optimize_teams(cal, (12,), starts=2, seed=0)[12]
        assert t.feasible and c.feasible
        rel = np.abs(c.design.to_array() / t.design.to_array() - 1.0)
        assert rel.max() > 0.01  # a different design, not a re-scaled score
        # each optimum beats the other's design under its own objective (to SLSQP's tolerance)
        assert c.ceslv >= evaluate(t.design, cal, 12).ceslv * (1 - 1e-6)
        assert t.ceslv >= evaluate(c.design, mars, 12).ceslv * (1 - 1e-6)
        assert math.isfinite(c.ceslv) and "calibrated ESLV" in c.message
        # the slope limits stay inside the fitted range (refused outside it), the thesis's need not
        for name in ("theta_up", "theta_dn"):
            lo, hi = ec.FITTED_RANGE[name]
            assert lo * (1 - 1e-9) <= getattr(c.design, name) <= hi * (1 + 1e-9)
