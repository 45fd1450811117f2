"""``[model] max_covering``: the connectivity constraint of the optimizer (rovsim.optimize.connectivity).

Truths used here:
* the code before the constraint existed (commit b7cb78a): a small tradespace it computed is stored bit for
  bit in tests/data/tradespace_reference.json (tests/data/make_tradespace_reference.py; same venv) and a
  mission without the key must give exactly those designs;
* central differences of the constraint in the optimizer's scaled coordinates (the gradient is derived by
  the chain rule, independently);
* the constraint itself: a binding max_covering must hold at the optimum returned (re-verified exactly).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rovsim.io.mission import MissionError, load_mission
from rovsim.model.covering import design_covering
from rovsim.optimize import connectivity as cn
from rovsim.optimize import design as ds
from rovsim.optimize.tradespace import run_tradespace

REFERENCE = Path(__file__).resolve().parent / "data" / "tradespace_reference.json"


def test_without_the_key_the_tradespace_is_bit_for_bit_the_old_one(mission):
    ref = json.loads(REFERENCE.read_text())
    assert mission.model.max_covering is None and "max_covering" not in mission.to_dict()["model"]
    ts = run_tradespace(mission, ref["teams"], starts=ref["starts"], seed=ref["seed"], progress=False, strategy_b=False)
    for r, want in ref["results"].items():
        t = ts.teams[int(r)]
        assert t.feasible == want["feasible"] and t.best_start == want["best_start"]
        assert float(t.ceslv).hex() == want["ceslv"]
        assert [float(v).hex() for v in t.design.to_array()] == want["design"]
        assert t.n_evaluations == want["n_evaluations"]


def test_gradient_matches_central_differences(mission):
    con = cn.CoveringConstraint(0.9, mission.terrain, ds.DEFAULT_SPACE)
    h = 1e-6
    for u in ds.sobol_starts(6, seed=4):
        u = np.clip(u, 0.01, 0.99)
        g = con.gradient(u)
        fd = np.array([(con.values((u + h * e)[None])[0] - con.values((u - h * e)[None])[0]) / (2 * h)
                       for e in np.eye(u.size)])
        # central differences: error ~ h² |c'''| + 1e-16/h, far below 1e-6 of the largest entry
        np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-8 * np.abs(fd).max())
        assert np.all(g[[3, 4, 5, 6, 7]] == 0.0)  # ε, h_c, b_c, θ_up, θ_dn do not enter the covering
        x = ds.DEFAULT_SPACE.to_design_array(u)
        assert con.covering(x) == pytest.approx(float(design_covering(ds.DEFAULT_SPACE.to_design(u), mission.terrain).total),
                                                rel=1e-14)


def test_binding_constraint_holds_at_the_optimum(mission):
    free = ds.optimize_team(mission, 16, starts=8, seed=0)
    eta_free = free.evaluation.covering["total"]
    cap = round(0.9 * eta_free, 3)
    m = mission.replace(**{"model.max_covering": cap})
    td = ds.optimize_team(m, 16, starts=8, seed=0)
    assert td.feasible
    assert td.evaluation.covering["total"] <= cap  # re-verified exactly
    assert td.evaluation.covering["total"] > 0.99 * cap  # the constraint is active: it was binding
    assert f"max_covering {cap:g}" in td.message
    # the constrained optimum is a feasible point of the free problem: it cannot beat the free optimum by more
    # than the multistart's own spread (1 %)
    assert td.ceslv <= free.ceslv * 1.01


def test_impossible_cap_is_reported_as_blocking(mission):
    m = mission.replace(**{"model.max_covering": 1e-4})
    td = ds.optimize_team(m, 12, starts=1, seed=0)
    assert not td.feasible and cn.NAME in td.blocking


def test_mission_field_parsing(tmp_path, mission_path):
    text = Path(mission_path).read_text()
    good = tmp_path / "m.toml"
    good.write_text(text.replace("[model]\n", "[model]\nmax_covering = 0.9\n"))
    m = load_mission(good)
    assert m.model.max_covering == 0.9 and m.to_dict()["model"]["max_covering"] == 0.9
    for bad, what in (("-0.5", "-0.5 is out of range"), ("\"high\"", "'high' is not a number"), ("0", "0 is out of range")):
        p = tmp_path / "bad.toml"
        p.write_text(text.replace("[model]\n", f"[model]\nmax_covering = {bad}\n"))
        with pytest.raises(MissionError) as exc:
            load_mission(p)
        msg = str(exc.value)
        assert "model.max_covering" in msg and what in msg and "> 0 and <= 10" in msg
