"""Sensitivity studies (rovsim.optimize.sensitivity): the Fig. 4.7 one-at-a-time study and the global Sobol study.

Truths: the perturbed values are nominal x (1 + step/100) (hand calculation);
relaxing only the mass budget can only help every team size, because the
nominal optimum stays feasible and is a warm start of the variant (invariant);
a parameter the model does not use (Terzaghi's N_c with bulldozing off,
docs/thesis-notes.md E10) has Sobol indices exactly 0 (invariant); cached
reruns give the same numbers.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from rovsim.optimize import sensitivity as sa
from rovsim.cli import main
from rovsim.io.mission import MissionError
from rovsim.optimize.tradespace import run_tradespace

TEAMS = (11, 12)


@pytest.fixture(scope="module")
def baseline(mission):
    return run_tradespace(mission, TEAMS, starts=1, seed=0, progress=False, strategy_b=False)


@pytest.fixture(scope="module")
def oat(mission, baseline, tmp_path_factory):
    cache = tmp_path_factory.mktemp("oat_cache")
    study = sa.one_at_a_time(mission, ["mass_budget"], [-25, 25], teams=TEAMS, starts=1, seed=0, progress=False,
                             cache_dir=cache, baseline=baseline)
    return study, cache


def test_perturb_values_and_errors(mission):
    m = sa.perturb(mission, "slope_sigma", -25)
    assert m.terrain.slope_sigma == pytest.approx(0.75 * mission.terrain.slope_sigma, rel=1e-15)
    m = sa.perturb(mission, "soil.cohesion", 10)
    assert m.soil.cohesion == pytest.approx(1.1 * mission.soil.cohesion, rel=1e-15)
    with pytest.raises(MissionError, match="not a numeric mission parameter"):
        sa.perturb(mission, "wheel_count", 10)
    with pytest.raises(MissionError, match="is 0"):
        sa.perturb(mission, "slope_mean", 10)  # 0 in the Mars mission: no relative change
    with pytest.raises(MissionError, match="out of range"):
        sa.perturb(mission, "friction_angle", 500)  # 30 deg x 6 > 90 deg


def test_oat_mass_budget(mission, baseline, oat):
    study, _ = oat
    assert [(v.param, v.step) for v in study.variants] == [("mass_budget", -25.0), ("mass_budget", 25.0)]
    for v in study.variants:
        assert v.value == pytest.approx(mission.budget.mass_budget * (1 + v.step / 100), rel=1e-15)
        assert v.tradespace.mission.budget.mass_budget == v.value
    up = study.variants_of("mass_budget")[1].tradespace
    for r in TEAMS:
        # +25 % budget: the nominal optimum is still feasible and is a warm start, so CESLV cannot drop.
        assert up.teams[r].ceslv >= baseline.teams[r].ceslv
    rows = study.rows()
    assert rows[0]["param"] == "nominal" and rows[0]["best_team"] == baseline.best_team
    for row in rows[1:]:
        t = study.variants[rows.index(row) - 1].tradespace
        assert row["best_team"] == t.best_team
        assert row["ceslv_change_percent"] == pytest.approx(100 * (t.best.ceslv / baseline.best.ceslv - 1), rel=1e-12)


def test_oat_cache_is_reused(mission, baseline, oat, monkeypatch):
    study, cache = oat
    assert (cache / "mass_budget_+25" / "tradespace.json").exists()

    def fail(*a, **k):
        raise AssertionError("a cached tradespace was recomputed")

    monkeypatch.setattr(sa, "run_tradespace", fail)
    again = sa.one_at_a_time(mission, ["mass_budget"], [-25, 25], teams=TEAMS, starts=1, seed=0, progress=False,
                             cache_dir=cache, baseline=baseline)
    for a, b in zip(study.variants, again.variants):
        for r in TEAMS:
            assert a.tradespace.teams[r].ceslv == b.tradespace.teams[r].ceslv


def test_oat_files(oat, tmp_path):
    study, _ = oat
    paths = study.write(tmp_path)
    doc = json.loads(paths["json"].read_text())
    assert doc["schema"] == "rovsim.sensitivity_oat/1" and len(doc["variants"]) == 2
    assert paths["csv"].read_text().splitlines()[0].startswith("param,key,step_percent")


def test_global_sobol_indices(mission, baseline):
    n = 16
    g = sa.global_sensitivity(mission, ["bearing_Nc", "slope_sigma"], spread=0.25, n=n, teams=[12], baseline=baseline,
                              seed=1, progress=False, n_resamples=20)
    assert g.samples.shape == (n * (2 + 2), 2) and g.values.shape == (n * 4, 2)
    lo, hi = g.ranges[1]
    assert lo == pytest.approx(0.75 * mission.terrain.slope_sigma) and hi == pytest.approx(1.25 * mission.terrain.slope_sigma)
    assert np.all((g.samples[:, 1] >= lo) & (g.samples[:, 1] <= hi))
    assert g.n_infeasible == 0 and np.all(g.values[:, 1] == 12)
    # N_c does not enter the model without bulldozing: its indices vanish (the optimizer's batches may differ in
    # the last digits between sets, hence 1e-6 rather than exactly 0).
    assert abs(g.first_order[0, 0]) < 1e-6 and abs(g.total_order[0, 0]) < 1e-6
    # Sets are stored A (n rows), B (n rows), then AB interleaved as scipy evaluates it: row 2n + j d + i is A_j
    # with column i taken from B_j.  A and AB_(N_c) differ only in N_c, so their outputs agree, and AB_(sigma)
    # carries B's slope sigma.
    d = 2
    np.testing.assert_array_equal(g.samples[2 * n::d, 1], g.samples[:n, 1])
    np.testing.assert_array_equal(g.samples[2 * n::d, 0], g.samples[n:2 * n, 0])
    np.testing.assert_allclose(g.values[2 * n::d, 0], g.values[:n, 0], rtol=1e-9)
    # slope_sigma is then the only input that matters: its true total index is 1; with N = 16 the estimate
    # scatters by ~0.2, so > 0.5 is a safe bound that still fails if the columns were mixed up.
    assert g.total_order[0, 1] > 0.5
    doc = g.to_dict()
    assert doc["schema"] == "rovsim.sensitivity_global/1" and "Saltelli" in doc["method"]


def test_global_bad_arguments(mission, baseline):
    with pytest.raises(MissionError, match="power of 2"):
        sa.global_sensitivity(mission, ["slope_sigma"], n=6, baseline=baseline, progress=False)
    with pytest.raises(MissionError, match="spread"):
        sa.global_sensitivity(mission, ["slope_sigma"], n=4, spread=1.5, baseline=baseline, progress=False)
    with pytest.raises(MissionError, match="distinct"):
        sa.global_sensitivity(mission, ["slope_sigma", "terrain.slope_sigma"], n=4, baseline=baseline, progress=False)


def test_cli_sensitivity(mission_path, tmp_path, capsys):
    out = tmp_path / "sens"
    rc = main(["sensitivity", str(mission_path), "--param", "bump_s", "--steps", "-25,25", "--teams", "12", "--starts", "1",
               "--global-samples", "0", "--out", str(out), "--quiet"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "bump_s" in text and "-25.0" in text
    for name in ("sensitivity_oat.json", "sensitivity_oat.csv", "fig_4_7_sensitivity.png"):
        assert (out / name).stat().st_size > 0


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--param", "wheels"], "wheels"),
        (["--steps", "0"], "--steps"),
        (["--steps", "abc"], "--steps"),
        (["--global-samples", "3"], "--global-samples"),
    ],
)
def test_cli_sensitivity_bad_options(mission_path, extra, needle, capsys):
    rc = main(["sensitivity", str(mission_path), "--quiet", "--teams", "12", "--starts", "1", *extra])
    assert rc == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
