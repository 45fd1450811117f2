"""The tradespace (rovsim.optimize.tradespace) and the ``rovsim tradespace`` command.

Truths: re-evaluation with :func:`rovsim.evaluate` (the files carry what the
model gives for the stored design), exact equality between two runs with the
same seed, the mass floor of Eq. (2.13) for the infeasible case.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from rovsim.model import evaluation as ev
from rovsim.cli import main
from rovsim.optimize.design import fixed_mass
from rovsim.io.mission import MissionError
from rovsim.model.covering import design_covering
from rovsim.optimize.tradespace import CSV_COLUMNS, SCHEMA, load_tradespace, parse_teams, run_tradespace


def _strict(text):
    def bad(c):
        raise ValueError(f"non-strict JSON constant {c}")

    return json.loads(text, parse_constant=bad)


def _without_timing(doc):
    return {k: v for k, v in doc.items() if k not in ("elapsed_s",)}


@pytest.fixture(scope="module")
def ts(mission):
    return run_tradespace(mission, [11, 12], starts=8, seed=0, progress=False, strategy_b=False)


def test_same_seed_identical_tradespace(mission, ts, tmp_path):
    again = run_tradespace(mission, "11-12", starts=8, seed=0, progress=False, strategy_b=False)
    assert _without_timing(again.to_dict()) == _without_timing(ts.to_dict())
    a, b = tmp_path / "a", tmp_path / "b"
    ts.write(a)
    again.write(b)
    assert (a / "tradespace.csv").read_text() == (b / "tradespace.csv").read_text()


def test_strategy_b_in_a_second_process_gives_the_same_tradespace(mission, monkeypatch):
    # independent truth: the two strategies run one after the other in this process
    import os

    from rovsim.optimize import tradespace as tsm

    seq = run_tradespace(mission, [12], starts=2, seed=5, progress=False)
    pids = []
    real = tsm._Background

    def recording(fn, *args, **kw):  # records what was sent, and the pid a _Background task runs in
        assert fn.__name__ == "strategy_b"
        pids.append(real(os.getpid).result())
        return real(fn, *args, **kw)

    monkeypatch.setattr(tsm, "_Background", recording)
    par = run_tradespace(mission, [12], starts=2, seed=5, progress=False, background_b=True)
    assert len(pids) == 1 and pids[0] != os.getpid()  # strategy (b) did run in another process
    assert par.strategy_b is not None
    assert _without_timing(par.to_dict()) == _without_timing(seq.to_dict())
    # a Generator seed is shared by the two strategies in turn: they then run in turn (same numbers as sequential)
    g1 = run_tradespace(mission, [12], starts=2, seed=np.random.default_rng(9), progress=False)
    g2 = run_tradespace(mission, [12], starts=2, seed=np.random.default_rng(9), progress=False, background_b=True)
    assert _without_timing(g2.to_dict()) == _without_timing(g1.to_dict())
    assert len(pids) == 1  # no second process for a Generator seed


def test_files_round_trip_and_reverify(mission, ts, tmp_path):
    paths = ts.write(tmp_path)
    doc = _strict(paths["json"].read_text())
    assert doc["schema"] == SCHEMA
    assert [t["team"] for t in doc["teams"]] == [11, 12]
    assert doc["best_team"] == ts.best_team
    for entry in doc["teams"]:
        r, t = entry["team"], ts.teams[entry["team"]]
        assert entry["feasible"] and entry["ceslv_m_s"] == t.ceslv
        assert set(entry["margins"]) == set(ev.CONSTRAINTS)
        assert all(v <= 0 for v in entry["margins"].values())
        assert entry["masses_kg"]["robot"] == pytest.approx(entry["team_mass_kg"] / r, rel=1e-12)
        # the keep-out covering of the design (docs/connectivity.md), from the closed form
        assert entry["covering"]["total"] == float(design_covering(t.design, mission.terrain).total)
    with open(paths["csv"], newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == list(CSV_COLUMNS)
    for row in rows:
        t = ts.teams[int(row["team"])]
        assert float(row["ceslv_m_s"]) == t.ceslv  # repr() keeps every digit
        assert float(row["d_w_over_B"]) == pytest.approx(t.design.d_w / t.design.B, rel=1e-15)
        assert row["active_constraints"].split(";") == list(t.evaluation.active)
        assert float(row["covering"]) == t.evaluation.covering["total"]
    back = load_tradespace(tmp_path, mission)
    for r, t in ts.teams.items():
        assert back.teams[r].feasible and back.teams[r].ceslv == t.ceslv
        np.testing.assert_array_equal(back.teams[r].design.to_array(), t.design.to_array())
    with pytest.raises(MissionError, match="different mission"):
        load_tradespace(tmp_path, mission.replace(**{"budget.mass_budget": 400.0}))


def test_infeasible_teams_are_null_in_the_files(mission, tmp_path):
    m = mission.replace(**{"budget.mass_budget": 2.5 * fixed_mass(mission)})
    t = run_tradespace(m, [2, 3], starts=1, seed=0, progress=False, strategy_b=False)
    assert not t.teams[3].feasible and t.teams[3].ceslv is None
    doc = _strict(json.dumps(t.to_dict(), default=str))
    e3 = [e for e in doc["teams"] if e["team"] == 3][0]
    assert e3["ceslv_m_s"] is None and e3["blocking"] == ["mass"]
    t.write(tmp_path)
    rows = {int(r["team"]): r for r in csv.DictReader(open(tmp_path / "tradespace.csv", newline=""))}
    assert rows[3]["ceslv_m_s"] == "" and rows[3]["blocking"] == "mass" and rows[3]["feasible"] == "False"
    r, c = t.ceslv_curve()
    assert np.isnan(c[list(r).index(3)])


def test_parse_teams():
    assert parse_teams("1-3") == (1, 2, 3)
    assert parse_teams("8,11,12") == (8, 11, 12)
    for bad in ("0-3", "a-b", "3-1", ""):
        with pytest.raises(MissionError) as exc:
            parse_teams(bad)
        assert "--teams" in str(exc.value)


# ----------------------------------------------------------------------------
# The command
# ----------------------------------------------------------------------------
def test_cli_tradespace_writes_files_and_figures(mission_path, tmp_path, capsys):
    out = tmp_path / "ts"
    rc = main(["tradespace", str(mission_path), "--teams", "12", "--starts", "1", "--seed", "3", "--out", str(out),
               "--quiet", "--json", "--no-strategy-b", "--set", "terrain.slope_sigma=10 deg"])
    assert rc == 0
    doc = _strict(capsys.readouterr().out)
    assert doc["schema"] == SCHEMA and doc["options"] == {"teams": [12], "starts": 1, "seed": 3}
    assert doc["mission"]["terrain"]["slope_sigma"] == pytest.approx(np.deg2rad(10.0), rel=1e-12)  # --set applied
    assert doc["mission"]["overrides"] == [["terrain.slope_sigma", "10 deg"]]
    for name in ("tradespace.json", "tradespace.csv", "fig_4_4_ceslv.png", "fig_4_5_wheel_ratio.png", "fig_4_6_obstacles.png",
                 "covering.png"):
        f = out / name
        assert f.exists() and f.stat().st_size > 0, name
    assert (out / "fig_4_4_ceslv.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the optimum as a design file: read back by the ordinary reader, the JSON's design exactly
    from rovsim.model.robot import RobotDesign

    e12 = next(t for t in doc["teams"] if t["team"] == 12)
    if e12["feasible"]:
        assert RobotDesign.from_file(out / "designs" / "team_12.toml").to_dict() == e12["design"]


def test_cli_tradespace_negative_seed_is_refused(mission_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["tradespace", str(mission_path), "--quiet", "--seed", "-1"])
    assert e.value.code == 2 and "argument --seed: -1 is not allowed: it must be >= 0" in capsys.readouterr().err


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--teams", "0-3"], "--teams"),
        (["--teams", "x"], "--teams"),
        (["--starts", "0"], "--starts"),
        (["--set", "terrain.nonsense=3"], "nonsense"),
        (["--set", "budget.mass_budget=-3 kg"], "mass_budget"),
    ],
)
def test_cli_tradespace_bad_options(mission_path, extra, needle, capsys):
    rc = main(["tradespace", str(mission_path), "--quiet", *extra])
    assert rc == 2
    err = capsys.readouterr().err
    assert "error" in err and needle in err and "Traceback" not in err


def test_cli_tradespace_infeasible_budget(mission_path, mission, capsys):
    budget = 2.0 * fixed_mass(mission)  # kg: two robots' payload + electronics + thermal
    rc = main(["tradespace", str(mission_path), "--teams", "2-3", "--starts", "1", "--quiet", "--no-strategy-b",
               "--set", f"budget.mass_budget={budget:.6f} kg"])
    assert rc == 2
    cap = capsys.readouterr()
    assert "infeasible" in cap.out and "blocking: mass" in cap.out
    assert "no team size has a feasible design" in cap.err and "payload + electronics + thermal" in cap.err
    assert "Traceback" not in cap.err
