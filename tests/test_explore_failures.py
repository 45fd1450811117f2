"""The explorer's Failures panel (rovsim/report/explorer_assets, run.json's reliability blocks).

One real `rovsim run` with failures (two 1.2-km paths, teams 1 and 2, sparse
ground and raised rates, as in tests/test_run_failures.py) and one with every
rate zero are made once per module.  Truth: the stored replicates
(``sim/team_XX/replicates.csv``, floats written with repr so they read back
bit for bit), never rovsim's own summary code:

* P(complete) = completed / n, and its 95 % Wilson interval checked by its
  defining property (each end p0 solves |k/n - p0| = z sqrt(p0 (1 - p0) / n));
* the completion-time quantiles = numpy.percentile of the completed times;
* the CDF's steps = the sorted completed times, its last level = completed / n;
* the best team under each objective recomputed from the replicates;
* a run without failures: no Failures panel at all (no empty panel, no zeros).

The browser tests follow tests/test_explore_browser.py (Debian chromium via
playwright; SKIP locally without them, FAIL under CI).
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from _explore_pages import browser_helpers as _browser_module

from rovsim.io.mission import MISSIONS_DIR, load_mission
from rovsim.report import explore as ex
from rovsim.runtime.parallel import ExecutorOptions
from rovsim.study.run import RunOptions, run_study

BASE = load_mission(MISSIONS_DIR / "mars_viking1_failures.toml")
# rates raised so that a 1.2 km, ~5 h mission fails often enough for both outcomes to occur in 20 replicates
MISSION = BASE.replace(**{"tasks.n_paths": 2, "tasks.sites_per_path": 3, "terrain.bump_L": 0.05, "terrain.ditch_L": 0.05,
                          "terrain.slope_sigma": math.radians(10.0),
                          "reliability.failure_rate_time": 0.1 / 3600.0, "reliability.failure_rate_distance": 2e-4,
                          "reliability.deadline": 4.0 * 3600.0})
ZERO = MISSION.replace(**{"reliability.failure_rate_time": 0.0, "reliability.failure_rate_distance": 0.0,
                          "reliability.immobilisation_p_max": 0.0, "reliability.partial_failure_rate": 0.0})
N = 20
TEAMS = (1, 2)
Z95 = 1.959963984540054  # the 97.5 % standard normal quantile
SERIAL = ExecutorOptions(executor="serial", progress=False)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("explore_failures")
    out = {}
    for name, mission, n in (("failures", MISSION, N), ("nofail", ZERO, 4)):
        d = root / name
        run_study(mission, RunOptions(teams=TEAMS, replicates=n, starts=1, seed=4, map_window=1.0, map_seconds=20.0,
                                           map_replicates=0),
                  out=d, executor=SERIAL, progress=False)
        out[name] = d
    out["page"] = ex.build_page([out["failures"], out["nofail"]]).write(root / "explorer.html")
    out["page_nofail"] = ex.build_page([out["nofail"]]).write(root / "nofail.html")
    return out


def _doc(d):
    return json.loads((d / "run.json").read_text(encoding="utf-8"))


def _stored(d, r):
    with (d / "sim" / f"team_{r:02d}" / "replicates.csv").open() as fh:
        return list(csv.DictReader(fh))


def _truth(d, r):
    """What the explorer must show for team r, from the stored replicates only."""
    rows = _stored(d, r)
    done = np.array([int(x["status_code"]) == 0 for x in rows], bool)
    t = np.array([float(x["mission_time_s"]) for x in rows])
    byd = np.array([int(x["complete_by_deadline"]) for x in rows], bool)
    return {"n": len(rows), "k": int(done.sum()), "times": np.sort(t[done]), "k_deadline": int(byd.sum()),
            "samples_by_deadline": float(np.mean([int(x["samples_by_deadline"]) for x in rows])),
            "nr_complete": float(np.mean([int(x["nr_complete"]) for x in rows]))}


def _check_wilson(lo, hi, k, n):
    """The Wilson ends are the roots p0 of (k/n - p0)^2 = z^2 p0 (1 - p0) / n, lo <= k/n <= hi."""
    p = k / n
    for p0 in (lo, hi):
        assert (p - p0) ** 2 == pytest.approx(Z95 ** 2 * p0 * (1 - p0) / n, rel=1e-9, abs=1e-15)
    assert 0.0 <= lo <= p <= hi <= 1.0
    if 0 < k < n:
        assert lo < p < hi


def _rel(doc, r):
    return next(t for t in doc["teams"] if t["team"] == r)["simulation"]["reliability"]


def test_the_mission_makes_both_outcomes(runs):
    # the fixture exercises the panel: some replicates complete, some do not (else the CDF tests are vacuous)
    k = [_truth(runs["failures"], r)["k"] for r in TEAMS]
    assert sum(k) > 0 and any(x < N for x in k)


def test_run_json_reliability_blocks_follow_from_the_replicates(runs):
    doc = _doc(runs["failures"])
    for r in TEAMS:
        tr, rel = _truth(runs["failures"], r), _rel(doc, r)
        assert rel["n"] == tr["n"] == N
        assert rel["p_complete"] == tr["k"] / N
        _check_wilson(*rel["p_complete_ci95"], tr["k"], N)
        _check_wilson(*rel["p_by_deadline_ci95"], tr["k_deadline"], N)
        assert rel["completion_times_s"] == tr["times"].tolist()  # repr-written floats: exact
        if tr["k"]:
            p5, p50, p95 = np.percentile(tr["times"], [5, 50, 95])
            assert (rel["time_p5"], rel["time_p50"], rel["time_p95"]) == pytest.approx((p5, p50, p95), rel=1e-12)
        assert rel["samples_by_deadline_mean"] == pytest.approx(tr["samples_by_deadline"], rel=1e-12)


def _best_from_replicates(d):
    """Best team under each objective, from the replicates (ties to the smaller team)."""
    tr = {r: _truth(d, r) for r in TEAMS}
    vals = {"p_complete": {r: tr[r]["k"] / N for r in TEAMS},
            "p_complete_by_deadline": {r: tr[r]["k_deadline"] / N for r in TEAMS},
            "samples_by_deadline": {r: tr[r]["samples_by_deadline"] for r in TEAMS},
            "time_completed": {r: float(tr[r]["times"].mean()) for r in TEAMS if tr[r]["k"]}}
    out = {}
    for key, v in vals.items():
        sign = 1 if key == "time_completed" else -1
        out[key] = min(v, key=lambda r: (sign * v[r], r)) if v else None
        out[key + "_value"] = v[out[key]] if v else None
        out[key + "_all_equal"] = len(set(v.values())) == 1
    return out


def test_run_json_best_teams_follow_from_the_replicates(runs):
    blk = _doc(runs["failures"])["reliability"]
    truth = _best_from_replicates(runs["failures"])
    assert blk["deadline_s"] == 4.0 * 3600.0
    for key in ("p_complete", "p_complete_by_deadline", "samples_by_deadline", "time_completed"):
        b = blk["best_teams"][key]
        assert b["team"] == truth[key], key
        assert b["value"] == pytest.approx(truth[key + "_value"], rel=1e-12)
        assert b["all_equal"] == truth[key + "_all_equal"]


def test_a_run_without_failures_has_no_reliability_data(runs):
    doc = _doc(runs["nofail"])
    assert "reliability" not in doc
    assert all(t["simulation"]["reliability"] is None for t in doc["teams"] if t.get("simulation"))
    data = ex.extract_page_data(runs["page_nofail"].read_text(encoding="utf-8"))
    assert all(t.get("simulation", {}).get("reliability") is None for t in data["runs"][0]["data"]["teams"])


# ----------------------------------------------------------------------------
# In the browser
# ----------------------------------------------------------------------------
def _open(browser, path):
    return _browser_module().BrowserPage(browser, path.as_uri())


def test_failures_panel_shows_run_json_values(browser, runs):
    t = _open(browser, runs["page"])
    try:
        p = t.page
        assert t.errors == []
        assert p.is_visible("#failures") and p.is_visible("#nav-failures")
        # one panel, for the run with failures only (run 0); the rates-zero run (run 1) gets none
        assert p.eval_on_selector_all("#failures-body .failures-run", "ds => ds.map(d => d.dataset.run)") == ["0"]
        cells = p.eval_on_selector_all(
            "#failures-table-0 tbody tr",
            "rs => rs.map(r => [+r.dataset.team, Object.fromEntries([...r.querySelectorAll('td[data-key]')].map("
            "c => [c.dataset.key, [c.dataset.si, c.dataset.lo, c.dataset.hi, c.textContent]]))])")
        assert [r for r, _ in cells] == list(TEAMS)
        for r, c in cells:
            tr = _truth(runs["failures"], r)
            assert float(c["p_complete"][0]) == tr["k"] / N
            _check_wilson(float(c["p_complete_ci95"][1]), float(c["p_complete_ci95"][2]), tr["k"], N)
            _check_wilson(float(c["p_by_deadline_ci95"][1]), float(c["p_by_deadline_ci95"][2]), tr["k_deadline"], N)
            assert float(c["p_by_deadline"][0]) == tr["k_deadline"] / N
            assert float(c["nr_p_complete"][0]) == tr["nr_complete"]
            assert float(c["samples_by_deadline_mean"][0]) == pytest.approx(tr["samples_by_deadline"], rel=1e-12)
            if tr["k"]:
                for key, q in zip(("time_p5", "time_p50", "time_p95"), np.percentile(tr["times"], [5, 50, 95])):
                    assert float(c[key][0]) == pytest.approx(q, rel=1e-12)
                    # displayed in hours to 4 significant digits
                    assert float(c[key][3].split()[0]) == pytest.approx(q / 3600, rel=5e-4)
            else:  # nothing completed: no time, shown as a dash, never 0 h
                assert c["time_p50"][0] == "" and c["time_p50"][3] == "—"
        # the CDF: one trace per team, stepping at each completed time, levelling off at completed / n
        cdf = p.eval_on_selector_all(
            "#chart-failures-cdf-0 g.cdf",
            "gs => gs.map(g => [+g.dataset.team, g.dataset.times, g.dataset.final, +g.dataset.completed,"
            " (g.querySelector('path') ? g.querySelector('path').getAttribute('d').split('V').length - 1 : 0)])")
        assert [x[0] for x in cdf] == list(TEAMS)
        for r, times, final, completed, steps in cdf:
            tr = _truth(runs["failures"], r)
            got = [float(x) for x in times.split()] if times else []
            assert got == tr["times"].tolist()
            assert float(final) == tr["k"] / N and completed == tr["k"] and steps == tr["k"]
        assert float(p.get_attribute("#chart-failures-cdf-0 line.deadline", "data-si")) == 4.0 * 3600.0
        # P(complete) against team size, with its CI band
        ys = p.eval_on_selector_all('#chart-failures-p-0 g[data-series="p_complete"] .point',
                                    "ps => ps.map(q => [+q.dataset.team, +q.dataset.y])")
        assert dict(ys) == {r: _truth(runs["failures"], r)["k"] / N for r in TEAMS}
        # the best team under each objective, recomputed from the replicates
        best = p.eval_on_selector_all("#failures-best-0 li", "ls => ls.map(l => [l.dataset.key, l.dataset.team, l.dataset.si])")
        truth = _best_from_replicates(runs["failures"])
        assert {k for k, _, _ in best} == {"p_complete", "p_complete_by_deadline", "samples_by_deadline", "time_completed"}
        for key, team, si in best:
            if truth[key + "_all_equal"]:
                assert team is None
            else:
                assert int(team) == truth[key]
            assert float(si) == pytest.approx(truth[key + "_value"], rel=1e-12)
        assert t.errors == []
    finally:
        t.page.close()


def test_a_run_without_failures_shows_nothing_new(browser, runs):
    t = _open(browser, runs["page_nofail"])
    try:
        p = t.page
        assert t.errors == []
        assert not p.is_visible("#failures") and not p.is_visible("#nav-failures")
        assert p.eval_on_selector_all("#failures-body *", "es => es.length") == 0
        assert p.query_selector("[data-chart='failures-cdf']") is None
    finally:
        t.page.close()


def test_hiding_the_run_with_failures_says_so(browser, runs):
    t = _open(browser, runs["page"])
    try:
        t.page.uncheck('#runs-table input[data-run="0"]')
        assert "hidden" in t.page.text_content("#failures-hidden")
        assert t.page.query_selector("#failures-table-0") is None
        assert t.errors == []
    finally:
        t.page.close()
