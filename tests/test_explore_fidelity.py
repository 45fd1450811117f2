"""Map fidelity in the explorer: History's headline and chart, Detail's block, Comparison's rows.

Two real ``rovsim run`` results are made once per module with ``run_study``
(as tests/test_run_fidelity.py does, on two short paths of sparse ground, so
map fidelity takes seconds):

* ``sparse``: teams 1 and 2, every segment finishes, both teams reach
  P(complete) >= 0.95, so one is recommended;
* ``dense``: team 1 on ground too dense to cross: its segments are blocked,
  sampling stops early, no composed mission finishes (mean undefined), and no
  team is recommended.

Truth: the run.json files on disk, and the recommendation rule applied by hand
to their ``map_fidelity`` blocks (the fastest team with a completion time and
P(complete) >= min_complete; rovsim.analysis.best_team), never the explorer's
JavaScript.  ``data-si`` attributes carry the file's numbers (JavaScript's
``String(number)`` round-trips the double), so they must be equal; visible
text is checked to its display precision (4 significant digits).

Two further pages are made from copies of the sparse run.json, changed on
purpose and saying how: one with every map-fidelity key removed (an older
run.json must still load and show what it has), one with team 2's P(complete)
set to 0.5 and the top-level recommendation removed (the page must apply the
rule itself and mark the team below the threshold).

The browser tests follow tests/test_explore_browser.py (Debian chromium via
playwright; SKIP locally without them, FAIL under CI).
"""

from __future__ import annotations

import copy
import json
import math
import re
from pathlib import Path

import pytest
from _plan_helpers import MARS
from _explore_pages import browser_helpers as _browser_module
from _explore_pages import explore_helpers as _explore_helpers
from _explore_pages import read_doc as _doc

from rovsim.report import explore as ex
from rovsim.runtime.parallel import ExecutorOptions
from rovsim.study.run import RunOptions, run_study

SPARSE = MARS.replace(**{"tasks.n_paths": 2, "tasks.sites_per_path": 3, "terrain.bump_L": 0.05, "terrain.ditch_L": 0.05,
                         "terrain.slope_sigma": math.radians(10.0)})
DENSE = SPARSE.replace(**{"terrain.bump_L": 8.0, "terrain.ditch_L": 8.0, "tasks.n_paths": 1})
SERIAL = ExecutorOptions(executor="serial", progress=False)
SEED = 5
DISPLAY_RTOL = 5e-4  # 4 significant digits shown


def _team(doc, r):
    return next(t for t in doc["teams"] if t["team"] == r)


def _fid(doc, r):
    return _team(doc, r)["map_fidelity"]


def _rule(doc):
    """The recommendation rule applied by hand: (recommended team or None, teams below the threshold)."""
    fids = {t["team"]: t["map_fidelity"] for t in doc["teams"] if t.get("map_fidelity")}
    thr = next(iter(fids.values()))["min_complete"]
    ok = sorted((r for r, f in fids.items() if f["completion_time_s"]["mean"] is not None and f["p_complete"] >= thr),
                key=lambda r: (fids[r]["completion_time_s"]["mean"], r))
    return (ok[0] if ok else None), sorted(set(fids) - set(ok)), thr


def _strip_fidelity(doc):
    """An older run.json: the same run without any map-fidelity key."""
    d = copy.deepcopy(doc)
    for k in ("recommendation", "best_team_map_fidelity"):
        d.pop(k, None)
    for t in d["teams"]:
        t.pop("map_fidelity", None)
    return d


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("explore_fidelity")
    out = {}
    for name, mission, teams, seg in (("sparse", SPARSE, (1, 2), 4), ("dense", DENSE, (1,), 20)):
        d = root / name
        run_study(mission, RunOptions(teams=teams, replicates=3, segments=seg, starts=1, seed=SEED, map_seconds=30.0,
                                      figures=False),
                  out=d, executor=SERIAL, progress=False)
        out[name] = d
    sparse = _doc(out["sparse"] / "run.json")
    old = root / "old"
    old.mkdir()
    (old / "run.json").write_text(json.dumps(_strip_fidelity(sparse)), encoding="utf-8")
    out["old"] = old
    edited = copy.deepcopy(sparse)
    edited.pop("recommendation")
    edited.pop("best_team_map_fidelity")
    _fid(edited, 2)["p_complete"] = 0.5  # below 0.95 on purpose: the page must not recommend it
    ed = root / "edited"
    ed.mkdir()
    (ed / "run.json").write_text(json.dumps(edited), encoding="utf-8")
    out["edited"] = ed
    out["page"] = ex.build_page([out["sparse"], out["dense"]]).write(root / "explorer.html")
    out["page_old"] = ex.build_page([old]).write(root / "old.html")
    out["page_edited"] = ex.build_page([ed]).write(root / "edited.html")
    return out


def test_the_fixture_runs_exercise_both_outcomes(runs):
    sparse, dense = _doc(runs["sparse"] / "run.json"), _doc(runs["dense"] / "run.json")
    rec, below, _ = _rule(sparse)
    assert rec is not None and below == [] and sparse["recommendation"]["team"] == rec == sparse["best_team_map_fidelity"]
    rec, below, _ = _rule(dense)
    assert rec is None and below == [1] and dense["recommendation"]["team"] is None
    f = _fid(dense, 1)
    assert f["stopped"] and f["not_finished_segments"] and f["completion_time_s"]["mean"] is None


# ----------------------------------------------------------------------------
# Data (no browser)
# ----------------------------------------------------------------------------
def test_map_fidelity_is_embedded_verbatim(runs):
    data = _explore_helpers().embedded_data(Path(runs["page"]).read_text(encoding="utf-8"))
    for k, name in enumerate(("sparse", "dense")):
        doc = _doc(runs[name] / "run.json")
        got = data["runs"][k]["data"]
        assert got["recommendation"] == doc["recommendation"]
        assert got["best_team_map_fidelity"] == doc["best_team_map_fidelity"]
        assert [t.get("map_fidelity") for t in got["teams"]] == [t.get("map_fidelity") for t in doc["teams"]]


def test_an_older_run_json_without_map_fidelity_loads(runs):
    rs = ex.load_results(runs["old"])
    assert rs.kind == "run" and "recommendation" not in rs.data
    assert all("map_fidelity" not in t for t in rs.teams)


def test_non_finite_map_fidelity_numbers_become_null(tmp_path, runs):
    doc = _doc(runs["sparse"] / "run.json")
    _fid(doc, 1)["completion_time_s"]["mean"] = math.nan
    _fid(doc, 1)["completion_time_s"]["ci95"] = [math.inf, -math.inf]
    (tmp_path / "run.json").write_text(json.dumps(doc), encoding="utf-8")  # Python writes NaN / Infinity
    assert "NaN" in (tmp_path / "run.json").read_text()
    ct = next(t for t in ex.load_results(tmp_path).teams if t["team"] == 1)["map_fidelity"]["completion_time_s"]
    assert ct["mean"] is None and ct["ci95"] == [None, None]


@pytest.mark.parametrize("where, value, needle", [
    ("top", [1, 2], "'recommendation' must be an object or null, got [1, 2]"),
    ("team", "fast", "teams[0].map_fidelity must be an object or null, got 'fast'"),
])
def test_malformed_map_fidelity_parts_are_refused_by_name(tmp_path, runs, where, value, needle):
    doc = _doc(runs["sparse"] / "run.json")
    if where == "top":
        doc["recommendation"] = value
    else:
        doc["teams"][0]["map_fidelity"] = value
    (tmp_path / "run.json").write_text(json.dumps(doc), encoding="utf-8")
    with pytest.raises(ex.ExploreError) as err:
        ex.load_results(tmp_path)
    assert needle in str(err.value) and str(tmp_path / "run.json") in str(err.value)


# ----------------------------------------------------------------------------
# In the browser
# ----------------------------------------------------------------------------
@pytest.fixture
def tab(browser, runs):
    t = _browser_module().BrowserPage(browser, Path(runs["page"]).as_uri())
    yield t
    t.page.close()


def _open(browser, path, hash_=""):
    return _browser_module().BrowserPage(browser, Path(path).as_uri() + hash_)


def _hours(text):
    """Every number followed by ' h' in text, in hours."""
    return [float(x) for x in re.findall(r"([-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?)(?:–[-+]?\d+(?:\.\d+)?)? h\b", text)]


def _ci_hours(text):
    return [(float(a), float(b)) for a, b in re.findall(r"CI ([-+]?\d+(?:\.\d+)?)–([-+]?\d+(?:\.\d+)?) h", text)]


def test_history_leads_with_the_recommendation(tab, runs):
    p = tab.page
    sparse = _doc(runs["sparse"] / "run.json")
    rec, _, thr = _rule(sparse)
    f = _fid(sparse, rec)
    head = p.query_selector('#history-headline .headline[data-run="0"]')
    assert head.get_attribute("data-team") == str(rec) and head.get_attribute("data-source") == "map fidelity"
    text = head.text_content()
    assert f"Recommended: team {rec} (map fidelity)" in text and f"P(complete) ≥ {thr:g}" in text
    mean = f["completion_time_s"]["mean"]
    assert _hours(text)[0] == pytest.approx(mean / 3600, rel=DISPLAY_RTOL)
    lo, hi = _ci_hours(text)[0]
    ci = f["completion_time_s"]["ci95"]
    assert lo == pytest.approx(ci[0] / 3600, rel=DISPLAY_RTOL) and hi == pytest.approx(ci[1] / 3600, rel=DISPLAY_RTOL)
    # the runner-up and the margin, from the two teams' means
    other = next(r for r in (1, 2) if r != rec)
    margin = _fid(sparse, other)["completion_time_s"]["mean"] - mean
    assert f"runner-up team {other}, " in text
    shown = float(re.search(r"runner-up team \d+, ([\d.]+) h slower", text).group(1))
    assert shown == pytest.approx(margin / 3600, rel=DISPLAY_RTOL)
    assert ("significant at 95 %" in text) and (sparse["recommendation"]["margin_significant"] == ("not significant" not in text))
    # the page opens on the recommended team
    assert p.get_attribute("#detail-header", "data-run") == "0" and p.get_attribute("#detail-header", "data-team") == str(rec)
    assert p.get_attribute("#runs-table tr[data-run='0'] td.fid-rec", "data-team") == str(rec)
    assert tab.errors == []


def test_history_says_when_no_team_reaches_the_threshold(tab, runs):
    dense = _doc(runs["dense"] / "run.json")
    _, _, thr = _rule(dense)
    head = tab.page.query_selector('#history-headline .headline[data-run="1"]')
    assert head.get_attribute("data-team") is None
    text = head.text_content()
    likely = dense["recommendation"]["most_likely"]
    assert f"No team reaches P(complete) ≥ {thr:g}" in text and f"most likely team {likely}" in text
    assert "mean completion time undefined" in text and " 0 h" not in text
    assert "none reaches" in tab.page.text_content("#runs-table tr[data-run='1'] td.fid-rec")


def test_history_chart_shows_means_with_their_ci_and_marks_teams_below(tab, runs):
    p = tab.page
    for i, name in enumerate(("sparse", "dense")):
        doc = _doc(runs[name] / "run.json")
        rec, below, _ = _rule(doc)
        g = f'#chart-history-fidelity g.trace[data-run="{i}"]'
        pts = p.eval_on_selector_all(g + " .point", "ps => ps.map(p => [+p.dataset.team, p.dataset.y, p.classList.contains('below'), p.classList.contains('infeasible')])")
        truth = []
        for t in doc["teams"]:
            m = t["map_fidelity"]["completion_time_s"]["mean"]
            truth.append([t["team"], "" if m is None else str(m / 3600), t["team"] in below, m is None])
        assert [[r, ("" if y == "" else str(float(y))), b, x] for r, y, b, x in pts] == truth  # s -> h: same IEEE division
        rings = p.eval_on_selector_all(g + " .best-ring.fid", "rs => rs.map(r => +r.dataset.team)")
        assert rings == ([rec] if rec is not None else [])
        has_band = p.eval_on_selector_all(g + " path.band", "bs => bs.length")
        assert has_band == (1 if any(t["map_fidelity"]["completion_time_s"]["ci95"][0] is not None for t in doc["teams"]) else 0)


def test_detail_shows_the_map_fidelity_block(tab, runs):
    p = tab.page
    sparse = _doc(runs["sparse"] / "run.json")
    for r in (1, 2):
        p.click(f'#chart-history-fidelity .point[data-run="0"][data-team="{r}"]')
        p.wait_for_selector(f'#detail-header[data-run="0"][data-team="{r}"]')
        f = _fid(sparse, r)
        rows = "#detail-fidelity-table tr[data-key='{}'] td"
        assert float(p.get_attribute(rows.format("completion_time_s.mean"), "data-si")) == f["completion_time_s"]["mean"]
        assert float(p.text_content(rows.format("completion_time_s.mean")).split()[0]) == pytest.approx(
            f["completion_time_s"]["mean"] / 3600, rel=DISPLAY_RTOL)
        ci = p.query_selector(rows.format("completion_time_s.ci95"))
        assert [float(ci.get_attribute("data-lo")), float(ci.get_attribute("data-hi"))] == f["completion_time_s"]["ci95"]
        assert float(p.get_attribute(rows.format("p_complete"), "data-si")) == f["p_complete"]
        pc = p.query_selector(rows.format("p_complete_ci95"))
        assert [float(pc.get_attribute("data-lo")), float(pc.get_attribute("data-hi"))] == f["p_complete_ci95"]
        counts = p.query_selector(rows.format("segment_counts"))
        assert {k: int(counts.get_attribute(f"data-{k}")) for k in ("ok", "blocked", "unresolved")} == f["segment_counts"]
        assert int(p.get_attribute(rows.format("segments"), "data-si")) == f["segments"]
        assert p.text_content(rows.format("stopped")).startswith("no")  # every requested segment was driven
        assert p.query_selector("#detail-fidelity-unfinished") is None
        preds = p.eval_on_selector_all("#detail-fidelity-predictions tbody tr", "rs => rs.map(r => [r.dataset.key, r.querySelector('.value').dataset.si, r.querySelector('.error').dataset.si, r.querySelector('.relative').dataset.si])")
        assert [k for k, *_ in preds] == ["thesis_mode", "ceslv", "plan"]
        for key, v, e, rel in preds:
            want = f["predictions"][key]
            assert (float(v), float(e), float(rel)) == (want["value_s"], want["error_s"], want["relative"])
            # each error is against the map-fidelity mean, by definition
            assert want["error_s"] == pytest.approx(want["value_s"] - f["completion_time_s"]["mean"], rel=1e-12)
        # the thesis-mode value is that team's thesis-mode simulated mean
        assert f["predictions"]["thesis_mode"]["value_s"] == _team(sparse, r)["simulation"]["completion_time_s"]["mean"]
        status = p.get_attribute("#detail-fidelity-status", "data-qualifies")
        assert status == "1"
    assert tab.errors == []


def test_detail_of_a_team_that_never_finished_shows_undefined_and_the_verdicts(tab, runs):
    p = tab.page
    dense = _doc(runs["dense"] / "run.json")
    f = _fid(dense, 1)
    p.click('#chart-history-fidelity .point[data-run="1"][data-team="1"]')
    p.wait_for_selector('#detail-header[data-run="1"][data-team="1"]')
    rows = "#detail-fidelity-table tr[data-key='{}'] td"
    assert p.get_attribute(rows.format("completion_time_s.mean"), "data-si") in (None, "")
    assert p.text_content(rows.format("completion_time_s.mean")).startswith("undefined")
    assert p.text_content(rows.format("completion_time_s.ci95")) == "undefined"
    assert float(p.get_attribute(rows.format("p_complete"), "data-si")) == f["p_complete"]
    assert p.text_content(rows.format("stopped")) == f["stopped"]
    assert p.get_attribute("#detail-fidelity-status", "data-qualifies") == "0"
    got = p.eval_on_selector_all("#detail-fidelity-unfinished tbody tr", "rs => rs.map(r => [+r.dataset.segment, r.querySelector('.status').textContent, r.querySelector('.verdict').textContent])")
    assert got == [[s["segment"], s["status"], s["verdict"]] for s in f["not_finished_segments"]]
    for key in ("thesis_mode", "ceslv", "plan"):
        row = f"#detail-fidelity-predictions tr[data-key='{key}']"
        assert float(p.get_attribute(row + " .value", "data-si")) == f["predictions"][key]["value_s"]
        assert p.get_attribute(row + " .error", "data-si") in (None, "")
        assert p.text_content(row + " .error").startswith("undefined") and p.text_content(row + " .relative") == "undefined"
    assert tab.errors == []


def test_comparison_puts_map_fidelity_side_by_side(tab, runs):
    p = tab.page
    sparse, dense = _doc(runs["sparse"] / "run.json"), _doc(runs["dense"] / "run.json")
    p.select_option("#compare-a", "0:1")
    p.select_option("#compare-b", "0:2")
    fa, fb = _fid(sparse, 1), _fid(sparse, 2)
    row = "#compare-table tr[data-key='map_fidelity.{}'] td.{}"

    def si(key, col):
        v = p.get_attribute(row.format(key, col), "data-si")
        return None if v in (None, "") else float(v)

    pairs = {"mean": lambda f: f["completion_time_s"]["mean"], "ci95_low": lambda f: f["completion_time_s"]["ci95"][0],
             "ci95_high": lambda f: f["completion_time_s"]["ci95"][1], "p_complete": lambda f: f["p_complete"],
             "p_complete_ci95_low": lambda f: f["p_complete_ci95"][0], "p_complete_ci95_high": lambda f: f["p_complete_ci95"][1],
             "segments": lambda f: f["segments"], "segments_ok": lambda f: f["segment_counts"]["ok"],
             "segments_blocked": lambda f: f["segment_counts"]["blocked"],
             "segments_unresolved": lambda f: f["segment_counts"]["unresolved"]}
    for key, get in pairs.items():
        assert (si(key, "a"), si(key, "b")) == (get(fa), get(fb)), key
        assert si(key, "d") == get(fb) - get(fa), key
    assert _hours(p.text_content(row.format("mean", "a")))[0] == pytest.approx(fa["completion_time_s"]["mean"] / 3600, rel=DISPLAY_RTOL)
    # against a team whose mean is undefined: "undefined" and no difference, never 0
    p.select_option("#compare-b", "1:1")
    assert p.text_content(row.format("mean", "b")) == "undefined" and si("mean", "b") is None
    assert p.text_content(row.format("mean", "d")) == "—" and si("mean", "d") is None
    assert si("p_complete", "b") == _fid(dense, 1)["p_complete"]
    assert si("segments_blocked", "b") == _fid(dense, 1)["segment_counts"]["blocked"]
    assert p.text_content(row.format("stopped", "b")) == "stopped early"
    assert tab.errors == []


def test_a_run_json_without_map_fidelity_still_works(browser, runs):
    doc = _doc(runs["old"] / "run.json")
    t = _open(browser, runs["page_old"])
    try:
        p = t.page
        sb = doc["best_team_simulated"]
        head = p.query_selector("#history-headline .headline")
        assert head.get_attribute("data-source") == "simulation" and head.get_attribute("data-team") == str(sb)
        assert head.text_content().startswith(f"No map fidelity in this run; fastest simulated team: {sb}")
        assert p.query_selector("#history-fidelity-none") is not None
        assert p.query_selector("#chart-history-fidelity svg") is None
        assert p.get_attribute("#detail-header", "data-team") == str(sb)
        assert p.query_selector("#detail-fidelity") is None
        assert p.eval_on_selector_all("#compare-table tr[data-key^='map_fidelity.']", "rs => rs.length") == 0
        assert p.text_content("#runs-table td.fid-rec").startswith("—")
        # the rest of the page is as before: the simulated mean of the opened team
        assert float(t.si("#detail-simulation td.val")["completion_time_s.mean"]) == _team(doc, sb)["simulation"]["completion_time_s"]["mean"]
        assert t.errors == []
    finally:
        t.page.close()


def test_without_a_recommendation_block_the_page_applies_the_rule(browser, runs):
    doc = _doc(runs["edited"] / "run.json")
    rec, below, thr = _rule(doc)
    assert rec == 1 and below == [2]  # the edit made the faster team 2 fall below the threshold
    t = _open(browser, runs["page_edited"])
    try:
        p = t.page
        head = p.query_selector("#history-headline .headline")
        assert head.get_attribute("data-team") == str(rec) and f"Recommended: team {rec} (map fidelity)" in head.text_content()
        assert "no runner-up" in head.text_content()
        # team 2 keeps its mean on the chart but is hollow, marked below the threshold; team 1 is ringed
        pt = '#chart-history-fidelity .point[data-team="2"]'
        assert p.get_attribute(pt, "class").split() == ["point", "below"]
        assert float(p.get_attribute(pt, "data-y")) == _fid(doc, 2)["completion_time_s"]["mean"] / 3600
        assert p.get_attribute(pt, "fill") == "#fff"
        assert p.eval_on_selector_all("#chart-history-fidelity .best-ring.fid", "rs => rs.map(r => +r.dataset.team)") == [rec]
        # opens on the recommended team, not on the (faster) simulated best
        assert doc["best_team_simulated"] != rec and p.get_attribute("#detail-header", "data-team") == str(rec)
        p.click(pt)
        p.wait_for_selector('#detail-header[data-team="2"]')
        assert p.get_attribute("#detail-fidelity-status", "data-qualifies") == "0"
        assert f"below P(complete) ≥ {thr:g}" in p.text_content("#detail-fidelity-status")
        assert t.errors == []
    finally:
        t.page.close()


def test_hiding_the_runs_with_map_fidelity_says_so(browser, runs):
    t = _open(browser, runs["page"])
    try:
        for i in (0, 1):
            t.page.uncheck(f'#runs-table input[data-run="{i}"]')
        assert "hidden" in t.page.text_content("#history-fidelity-hidden")
        assert t.page.eval_on_selector_all("#history-headline .headline", "hs => hs.length") == 0
        assert t.errors == []
    finally:
        t.page.close()
