"""Blocked replicates carry their certificate; unresolved ones say what was tried (records, figure, words).

The blocked leg is made certain by construction: ``traverse_leg`` is replaced in the executors by a stand-in
that drives every leg straight ("ok") except one chosen leg, whose verdict is the real
:func:`rovsim.sim.map.leg_verdict.decide_on_discs` on a wall of overlapping keep-out discs laid across it from
corridor wall to corridor wall (geometry: neighbours 1.5 R apart overlap), or "unresolved".
"""

from __future__ import annotations

import math
from dataclasses import asdict, replace

import numpy as np
import pytest

from rovsim.analysis.record import CertificateSummary, ReplicateRecord, UnresolvedLeg, check_resumable
from rovsim.model.eslv import CLASSES
from rovsim.planning.plan import make_plan
from rovsim.sim.leg_params import check_traversability, leg_params
from rovsim.sim.map.leg_verdict import decide_on_discs
from rovsim.sim.map.path_planner import PlannerOptions
from rovsim.sim.mission import executor as ex
from rovsim.sim.mission import failures as fl
from rovsim.sim.traverse_results import TraverseResult

from _plan_helpers import tiny

W0 = 3.0  # corridor half-width of the stand-in's planner [m]
R = 0.3  # keep-out radius of the wall's discs [m]


def _flat(m):
    return m.replace(**{"terrain.bump_L": 0.0, "terrain.ditch_L": 0.0, "terrain.slope_sigma": 1e-6, "delays.k_slope": 0.0})


def _wall(A, B, lo=-40.0, hi=40.0):
    """Discs across the leg A -> B at its middle, from d = lo to d = hi (world centres, radii)."""
    A, B = np.asarray(A, float), np.asarray(B, float)
    D = float(np.hypot(*(B - A)))
    e = (B - A) / D
    n = np.array([-e[1], e[0]])
    d = np.arange(lo, hi + 1e-9, 1.5 * R)
    cen = A + 0.5 * D * e + d[:, None] * n
    return cen, np.full(d.size, R)


class StandIn:
    """``traverse_leg`` whose ``target``-th call (0-based, over the whole replicate) is blocked or unresolved."""

    def __init__(self, design, mission, target, verdict="blocked"):
        self.p = leg_params(design, mission, check_traversability(None, design))
        self.target, self.verdict, self.calls = target, verdict, 0
        self.legs = []

    def __call__(self, design, mission, start, goal, tmap, trav=None, record_track=False, *, planner=None, fixed_start=False):
        k, self.calls = self.calls, self.calls + 1
        A, B = np.asarray(start, float), np.asarray(goal, float)
        D = float(np.hypot(*(B - A)))
        counts, delays = {c: 0 for c in CLASSES}, {c: 0.0 for c in CLASSES}
        info = {"verdict": "ok", "verdict_words": "path", "corridor_m": W0, "resolution_m": 0.05, "attempts": [],
                "certificate": None, "end_xy": (float(B[0]), float(B[1])), "slope_cell_m": 1.0}
        if k != self.target or D == 0.0:
            return TraverseResult(D / self.p.v, D, D, counts, delays, self.p.v, "map", "ok", info,
                                  np.array([A, B]) if record_track else None)
        self.legs.append((A, B))
        if self.verdict == "blocked":
            cen, rad = _wall(A, B)
            v = decide_on_discs(self.p, A, B, cen, rad, PlannerOptions(corridor=W0, on_blocked="fail"), fixed_start=fixed_start)
            assert v.status == "blocked"
            self.scene = (cen, rad, v)
            info.update(verdict="blocked", verdict_words=v.words, corridor_m=v.corridor, resolution_m=v.resolution,
                        attempts=[a.to_dict() for a in v.attempts], certificate=v.certificate.to_dict())
        else:
            info.update(verdict="unresolved", verdict_words="unresolved", corridor_m=12.0, resolution_m=0.0125)
        return TraverseResult(math.inf, 0.0, D, counts, delays, self.p.v, "map", self.verdict, info,
                              np.array([A]) if record_track else None)


@pytest.fixture()
def setup(table43):
    m = _flat(tiny(n_paths=2, sites=2, spacing=5.0, first=5.0))
    plan = make_plan(m, 2, 0.7, "natural")
    return m, plan, ex.MissionParams(plan, table43, m, mode="map")


def _target(plan, robot, leg):
    """The call index of robot ``robot``'s leg ``leg`` when robots drive in order (every leg is driven)."""
    return sum(len(plan.robots[j].legs()) for j in range(robot)) + leg


@pytest.mark.parametrize("robot,leg", [(0, 1), (1, 0)])
def test_blocked_row_carries_the_reference_and_summary(setup, table43, monkeypatch, robot, leg):
    m, plan, p = setup
    fake = StandIn(table43, m, _target(plan, robot, leg))
    monkeypatch.setattr(ex, "traverse_leg", fake)
    run = ex.run_mission(p, 3)
    assert run.status == "blocked"
    rb = run.robots[robot]
    cert = fake.scene[2].certificate
    assert rb.status == "blocked" and rb.certificate == cert.to_dict() and rb.leg_verdict["leg"] == leg
    row = run.to_record()
    assert list(row) == list(ex.record_columns(2))
    assert row["certificate"] == robot * 2 ** 20 + leg == ex.certificate_id(robot, leg)
    assert ex.certificate_leg(row["certificate"]) == (robot, leg)
    assert row["cert_kind"] == ex.CERTIFICATE_KINDS["separates"] and row["cert_uses_walls"] == 1
    assert row["cert_members"] == cert.disc_index.size and row["cert_cells"] == 0
    # the wall lies across the middle of the leg: its centre is the mean of the chain's disc centres
    np.testing.assert_allclose([row["cert_x_m"], row["cert_y_m"]], cert.disc_centres.mean(axis=0))
    assert (row["cert_t_lo_m"], row["cert_t_hi_m"]) == tuple(cert.t_range)
    assert row["cert_corridor_m"] == fake.scene[2].corridor
    assert math.isnan(row["unresolved_resolution_m"])
    rec = ReplicateRecord.from_row(row)
    assert rec.status == "blocked" and rec.certificate == row["certificate"]
    assert rec.summary == CertificateSummary("separates", cert.disc_index.size, 0, row["cert_x_m"], row["cert_y_m"],
                                             *cert.t_range, row["cert_corridor_m"], True)
    assert rec.unresolved is None
    assert ReplicateRecord.from_row(rec.to_row()) == rec
    assert f"blocked within W = {row['cert_corridor_m']:g} m (certificate: chain of {cert.disc_index.size} discs" in rec.verdict_words


def test_stored_certificate_is_computed_again_from_the_stream(setup, table43, monkeypatch):
    m, plan, p = setup
    # robot 1 alone (mission_part): its leg 0 is the stand-in's first call
    monkeypatch.setattr(ex, "traverse_leg", StandIn(table43, m, _target(plan, 1, 0)))
    row = ex.mission_replicate(np.random.SeedSequence(5), p)
    monkeypatch.setattr(ex, "traverse_leg", StandIn(table43, m, 0))
    lv = ex.blocked_leg_verdict(np.random.SeedSequence(5), p, row["certificate"])
    assert lv["leg"] == 0 and lv["certificate"]["kind"] == "separates" and len(lv["certificate"]["disc_radii"]) == row["cert_members"]
    monkeypatch.setattr(ex, "traverse_leg", StandIn(table43, m, 99))  # not blocked any more: refused
    with pytest.raises(ex.ExecutorError, match="not blocked"):
        ex.blocked_leg_verdict(np.random.SeedSequence(5), p, row["certificate"])


def test_unresolved_leg_gives_an_unresolved_row_never_blocked(setup, table43, monkeypatch):
    m, plan, p = setup
    monkeypatch.setattr(ex, "traverse_leg", StandIn(table43, m, 0, "unresolved"))
    row = ex.run_mission(p, 3).to_record()
    rec = ReplicateRecord.from_row(row)
    assert rec.status == "unresolved" and rec.certificate is None and rec.summary is None
    assert rec.unresolved == UnresolvedLeg(0.0125, 12.0, False)  # every grid and corridor tried
    assert rec.verdict_words == "unresolved (no path on grids down to 1.25 cm within W = 12 m, no certificate)"
    assert "blocked" not in rec.verdict_words
    assert ReplicateRecord.from_row(rec.to_row()) == rec


def test_an_unresolved_leg_that_spent_the_work_limit_says_so_and_old_rows_still_read():
    lv = {"resolution_m": 0.0435, "corridor_m": 50.0, "certificate": None,
          "attempts": [{"corridor_m": 25.0, "resolution_m": 0.087, "status": "no path", "certificate": "none"},
                       {"corridor_m": 50.0, "resolution_m": 0.087, "status": "work limit", "certificate": "none"}]}
    cols = ex.verdict_columns("unresolved", lv)
    assert cols["unresolved_work_limit"] == 1
    row = dict(ReplicateRecord("unresolved", None, 1, 10.0).to_row(), **cols)
    rec = ReplicateRecord.from_row(row)
    assert rec.unresolved == UnresolvedLeg(0.0435, 50.0, True)
    assert rec.verdict_words == ("unresolved (no path on grids down to 4.35 cm within W = 50 m, no certificate; "
                                 "the work limit was spent first)")
    # every attempt made without the limit: 0, and the words stay as they were
    lv["attempts"][1]["status"] = "no path"
    assert ex.verdict_columns("unresolved", lv)["unresolved_work_limit"] == 0
    # a row written before the column existed: read, with the work limit unknown (None), words unchanged
    old = {k: v for k, v in row.items() if k != "unresolved_work_limit"}
    rec_old = ReplicateRecord.from_row(old)
    assert rec_old.unresolved == UnresolvedLeg(0.0435, 50.0, None)
    assert rec_old.verdict_words == "unresolved (no path on grids down to 4.35 cm within W = 50 m, no certificate)"


def test_blocked_wins_over_unresolved_and_carries_its_robots_certificate(setup, table43, monkeypatch):
    m, plan, p = setup

    class Two(StandIn):  # robot 0's first leg unresolved, robot 1's first leg blocked
        def __call__(self, *a, **k):
            self.verdict = "unresolved" if self.calls == 0 else "blocked"
            self.target = self.calls if self.calls in (0, 1) else -1  # robot 0 stops after its first call
            return super().__call__(*a, **k)

    monkeypatch.setattr(ex, "traverse_leg", Two(table43, m, 0))
    run = ex.run_mission(p, 3)
    assert [r.status for r in run.robots] == ["unresolved", "blocked"] and run.status == "blocked"
    assert run.to_record()["certificate"] == ex.certificate_id(1, 0)


def test_failure_executor_rows_carry_the_certificate(setup, table43, monkeypatch):
    m, plan, p = setup
    # with re-planning, robot 0 takes over the blocked robot's stop and the mission completes: no certificate
    monkeypatch.setattr(fl, "traverse_leg", StandIn(table43, m, _target(plan, 1, 1)))
    m_re = m.replace(**{"reliability.replanning": True})
    row = fl.failure_replicate(np.random.SeedSequence(2), replace(p, mission=m_re))
    assert row["status_code"] == ex.STATUS_CODES["ok"] and row["certificate"] == -1
    m = m.replace(**{"reliability.replanning": False})
    p = replace(p, mission=m)
    fake = StandIn(table43, m, _target(plan, 1, 1))
    monkeypatch.setattr(fl, "traverse_leg", fake)
    row = fl.failure_replicate(np.random.SeedSequence(2), p)
    assert set(row) == set(fl.failure_record_columns(2))
    rec = ReplicateRecord.from_row(row)
    assert rec.status == "blocked" and ex.certificate_leg(rec.certificate) == (1, 1)
    assert rec.summary.members == fake.scene[2].certificate.disc_index.size
    monkeypatch.setattr(fl, "traverse_leg", StandIn(table43, m, _target(plan, 1, 1)))
    lv = fl.failure_leg_verdict(np.random.SeedSequence(2), p, rec.certificate)
    assert lv["certificate"] == fake.scene[2].certificate.to_dict()
    monkeypatch.setattr(fl, "traverse_leg", StandIn(table43, m, 0, "unresolved"))
    rec = ReplicateRecord.from_row(fl.failure_replicate(np.random.SeedSequence(2), p))
    assert rec.status == "unresolved" and rec.unresolved is not None and rec.certificate is None


def test_old_rows_load_and_records_refuse_misplaced_summaries():
    old = {"status_code": 2, "mission_time_s": math.nan, "n_failed_robots": 1, "driven_distance_m": 3.0, "certificate": -1,
           "last_robot": 0}
    rec = ReplicateRecord.from_row(old)
    assert rec.status == "blocked" and rec.summary is None and rec.verdict_words == "blocked (no certificate recorded)"
    s = CertificateSummary("separates", 3, 0, 1.0, 2.0, 4.0, 5.0, 100.0, True)
    with pytest.raises(Exception, match="only 'blocked'"):
        ReplicateRecord("unresolved", None, 1, 0.0, None, {}, s)
    with pytest.raises(Exception, match="unresolved leg is not allowed"):
        ReplicateRecord("blocked", None, 1, 0.0, 7, {}, s, UnresolvedLeg(0.01, 3.0))


def test_figure_data_holds_the_chain_and_plot_map_draws_it(setup, table43, monkeypatch, tmp_path):
    from rovsim.report.run import plot_map
    from rovsim.study.illustration import map_window_data

    m, plan, p = setup
    fake = StandIn(table43, m, _target(plan, 0, 1))
    monkeypatch.setattr(ex, "traverse_leg", fake)
    run = ex.run_mission(p, 3, record_tracks=True)
    cert = fake.scene[2].certificate

    class Team:  # what map_window_data reads of a TeamResult
        design = type("D", (), {"design": table43})()
        traversability = None

    Team.plan = plan
    data = map_window_data(run, Team, m, 3, 1e6)
    c = data["certificate"]
    assert c["robot"] == 0 and c["leg"] == 1 and c["kind"] == "separates" and c["words"] == cert.verdict
    assert len(c["discs"]["x_m"]) == cert.disc_index.size
    # keep-out radii are the certificate's (rock radius + half the footprint), not the rock radii
    assert c["discs"]["keepout_radius_m"] == cert.disc_radii.tolist()
    assert f"a chain of {cert.disc_index.size} keep-out discs from wall to wall, blocked within W = {cert.W:g} m" in c["headline"]
    # the window is centred on the certificate
    box = data["box_m"]
    np.testing.assert_allclose([(box[0] + box[1]) / 2, (box[2] + box[3]) / 2], cert.disc_centres.mean(axis=0), atol=1e-9)
    # the drawn curve is the certificate's own, point for point (None where it passes outside the corridor)
    A, B = fake.legs[0]
    assert len(c["curve_m"]) == cert.curve.shape[0] and sum(q is not None for q in c["curve_m"]) >= 2
    for q, ref in zip(c["curve_m"], cert.curve):
        assert (q is None) == (not np.all(np.isfinite(ref)))
        if q is not None:
            assert q == [float(ref[0]), float(ref[1])]
    # corridor edges are |d| = W from the leg
    e = (B - A) / np.hypot(*(B - A))
    for (p0, p1) in c["corridor_edges_m"]:
        for q in (p0, p1):
            r = np.asarray(q) - A
            assert abs(e[0] * r[1] - e[1] * r[0]) == pytest.approx(cert.W)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    captured = {}
    real_savefig = plt.Figure.savefig

    def spy(fig, *a, **k):
        captured["fig"] = fig
        return real_savefig(fig, *a, **k)

    monkeypatch.setattr(plt.Figure, "savefig", spy)
    out = plot_map(data, tmp_path / "map.png", title="t")
    assert out.is_file()
    ax = captured["fig"].axes[0]
    discs = [a for a in ax.patches if a.get_gid() == "certificate-disc"]
    assert len(discs) == cert.disc_index.size
    assert sorted(d.get_radius() for d in discs) == sorted(cert.disc_radii.tolist())
    assert len([ln for ln in ax.lines if ln.get_gid() == "corridor-edge"]) == 2
    assert len([ln for ln in ax.lines if ln.get_gid() == "certificate-curve"]) == 1
    assert "blocked within W" in ax.get_title() and "keep-out discs" in ax.get_title()


def test_reasons_say_only_what_the_records_back(setup, table43, monkeypatch):
    from rovsim.analysis.completion import CompletionStats
    from rovsim.runtime.seeds import map_team_seed
    from rovsim.study.map_runs import stored_leg_verdict

    m, plan, p = setup
    rows = []
    monkeypatch.setattr(ex, "traverse_leg", StandIn(table43, m, 0))
    rows.append(ex.run_mission(p, 1).to_record())
    monkeypatch.setattr(ex, "traverse_leg", StandIn(table43, m, 0, "unresolved"))
    rows.append(ex.run_mission(p, 2).to_record())
    recs = [ReplicateRecord.from_row(r) for r in rows]
    text = CompletionStats.from_records(recs).reasons_text()
    n = recs[0].summary.members
    assert f"1 blocked within W = {recs[0].summary.corridor:g} m (certificate: chain of {n} discs)" in text
    assert "1 unresolved (no path on grids down to 1.25 cm within W = 12 m, no certificate)" in text
    assert "cannot" not in text and "no connected" not in text
    # the stored certificate from the team's root stream and the row's index
    root = map_team_seed(7, 2)
    from rovsim.runtime.parallel import replicate_seed

    monkeypatch.setattr(ex, "traverse_leg", StandIn(table43, m, 0))
    row = ex.mission_replicate(replicate_seed(root, 4), p)
    monkeypatch.setattr(ex, "traverse_leg", StandIn(table43, m, 0))
    lv = stored_leg_verdict(p, root, 4, row["certificate"])
    assert lv["verdict"] == "blocked" and len(lv["certificate"]["disc_index"]) == row["cert_members"]


def test_the_map_comparison_draws_the_first_blocked_replicates_wall(setup, table43, monkeypatch, tmp_path):
    # replicate 0 of a root stream: robot 1 blocked on its first leg.  The comparison's wall is that replicate's
    # certificate, its robot driven again from the same stream; a run with no blocked replicate has none.
    from rovsim.report.run import plot_map
    from rovsim.runtime.parallel import replicate_seed
    from rovsim.study.map_runs import _wall

    m, plan, p = setup
    root = np.random.SeedSequence(11)
    monkeypatch.setattr(ex, "traverse_leg", StandIn(table43, m, _target(plan, 1, 0)))
    row = ex.mission_replicate(replicate_seed(root, 0), p)
    ok_row = ex.mission_replicate(replicate_seed(root, 1), p)  # the stand-in's one blocked call is spent: all ok
    records = [ReplicateRecord.from_row(ok_row), ReplicateRecord.from_row(row)]
    assert [r.status for r in records] == ["ok", "blocked"]

    class Team:
        design = type("D", (), {"design": table43})()
        traversability = None
        team = 2

    Team.plan = plan
    monkeypatch.setattr(ex, "traverse_leg", StandIn(table43, m, 0))  # robot 1 alone: its first leg is the first call
    # replicate i's stream is replicate_seed(root, i): the blocked row (stream 0) goes first
    data, i = _wall(m, Team, [records[1], records[0]], root)
    assert i == 0
    c = data["certificate"]
    assert c["robot"] == 1 and c["leg"] == 0 and c["kind"] == "separates"
    assert len(c["discs"]["x_m"]) == row["cert_members"]
    plot_map(data, tmp_path / "wall.png", title="t")
    assert (tmp_path / "wall.png").stat().st_size > 0
    assert _wall(m, Team, [records[0]], root) == (None, None)


def test_the_run_reasons_say_when_unresolved_legs_spent_the_work_limit():
    from rovsim.analysis.completion import CompletionStats

    def rec(res, W, spent):
        lv = {"resolution_m": res, "corridor_m": W, "certificate": None,
              "attempts": [{"corridor_m": W, "resolution_m": res, "status": "work limit" if spent else "no path",
                            "certificate": "none"}]}
        return ReplicateRecord.from_row(dict(ReplicateRecord("unresolved", None, 1, 10.0).to_row(),
                                             **ex.verdict_columns("unresolved", lv)))

    words = lambda recs: CompletionStats.from_records(recs).reason_words["unresolved"]  # noqa: E731
    assert words([rec(0.05, 100.0, False)]) == "unresolved (no path on grids down to 5.00 cm within W = 100 m, no certificate)"
    assert words([rec(0.05, 100.0, True)]).endswith("no certificate; the work limit was spent first)")
    two = words([rec(0.05, 100.0, True), rec(0.025, 50.0, False)])
    assert two.startswith("unresolved (no path on grids down to 2.50 cm within W = 50")
    assert two.endswith("100 m, no certificate; the work limit was spent first in 1 of 2)")
