"""Mixed teams in the explorer: run.json's ``mixed`` block in Detail, History and Comparison.

One real ``rovsim run`` of the mixed-team mission (missions/mars_viking1_mixed.toml)
is made once per module with ``run_study``, kept small: two short paths of
sparse ground (as tests/test_explore_fidelity.py), homogeneous teams 1 and 2,
the corer count cut to 1..2 and the scouts to 0..1, 3 replicates and 4 map-fidelity
segments (about 50 s of one core, most of it the composition search).  It
gives both compositions the run reports: ``best`` (corers only) and
``best_with_scout``, each with its simulation, map fidelity and scouting
reading, and their comparison with the homogeneous headline team.

Truth: the run.json on disk (``data-si`` attributes carry its numbers, so they
must be equal; visible text is checked to its display precision), invariants
of the block checked against other parts of the same file (each difference is
its two means subtracted; the homogeneous mean is that team's map-fidelity
mean), and the robots text rebuilt from the counts by hand, never the
explorer's JavaScript.

Two more pages are made from copies of that run.json, changed on purpose and
saying how: one without the ``mixed`` key (an older run.json must load and
show exactly what it did before), one where the scout composition never
finished (its means, CIs and scouting gain NaN, every replicate unfinished,
its comparison entries removed, as rovsim.study.mixed_run leaves them out
for a mean that is not finite): the page must say "undefined", never 0.

The browser tests follow tests/test_explore_browser.py (Debian chromium via
playwright; SKIP locally without them, FAIL under CI).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import re
from pathlib import Path

import pytest
from _explore_pages import browser_helpers as _browser_module
from _explore_pages import explore_helpers as _explore_helpers
from _explore_pages import read_doc as _doc

from rovsim.io.mission import MISSIONS_DIR, load_mission
from rovsim.report import explore as ex
from rovsim.runtime.parallel import ExecutorOptions
from rovsim.study.run import RunOptions, run_study

BASE = load_mission(MISSIONS_DIR / "mars_viking1_mixed.toml")
_COUNTS = {"corer": (1, 2), "scout": (0, 1)}  # searched counts cut down so the composition search takes seconds
MISSION = BASE.replace(plans=()).replace(**{
    "tasks.n_paths": 2, "tasks.sites_per_path": 3, "terrain.bump_L": 0.05, "terrain.ditch_L": 0.05,
    "terrain.slope_sigma": math.radians(10.0)}).replace(
    team_types=tuple(dataclasses.replace(t, count_min=_COUNTS[t.name][0], count_max=_COUNTS[t.name][1])
                     for t in BASE.team_types))
SERIAL = ExecutorOptions(executor="serial", progress=False)
SEED = 5
DISPLAY_RTOL = 5e-4  # 4 significant digits shown


def _mteam(doc, label):
    return next(t for t in doc["mixed"]["teams"] if t["label"] == label)


def _counts_text(counts):
    """The robots text of a composition, by hand: '2 corer + 1 scout' (types with no robot left out)."""
    return " + ".join(f"{n} {k}" for k, n in counts.items() if n > 0)


def _never_finished(doc):
    """The same run with its scout composition never finished (module docstring)."""
    d = copy.deepcopy(doc)
    t = _mteam(d, "best_with_scout")
    n = t["simulation"]["n"]
    t["simulation"].update(mean_s=math.nan, ci95_s=[math.nan, math.nan], n_unfinished=n, reasons={"blocked": n})
    f = t["map_fidelity"]
    f.update(mean_s=math.nan, ci95_s=[math.nan, math.nan], p_complete=0.0)
    f["scouting"].update(mean_s=math.nan, ci95_s=[math.nan, math.nan])
    f["scouting"]["scouts_idle"].update(scouting_gain_s=math.nan, scouting_gain_relative=math.nan)
    for k in ("best_with_scout", "best_with_scout_scouting"):
        d["mixed"]["comparison"].pop(k)
    return d


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("explore_mixed")
    out = {"mixed": root / "mixed"}
    run_study(MISSION, RunOptions(teams=(1, 2), replicates=3, segments=4, starts=1, seed=SEED, map_seconds=30.0,
                                  figures=False),
              out=out["mixed"], executor=SERIAL, progress=False)
    doc = _doc(out["mixed"] / "run.json")
    for name, edited in (("old", {k: v for k, v in doc.items() if k != "mixed"}), ("undef", _never_finished(doc))):
        d = root / name
        d.mkdir()
        (d / "run.json").write_text(json.dumps(edited), encoding="utf-8")  # Python writes NaN for the NaNs
        out[name] = d
    out["page"] = ex.build_page([out["mixed"], out["undef"]]).write(root / "explorer.html")
    out["page_old"] = ex.build_page([out["old"]]).write(root / "old.html")
    out["page_mixed_old"] = ex.build_page([out["mixed"], out["old"]]).write(root / "mixed_old.html")
    return out


def test_the_fixture_run_has_both_compositions_and_a_consistent_block(runs):
    doc = _doc(runs["mixed"] / "run.json")
    mx = doc["mixed"]
    assert [t["label"] for t in mx["teams"]] == ["best", "best_with_scout"]
    assert _mteam(doc, "best_with_scout")["counts"].get("scout", 0) >= 1
    assert _mteam(doc, "best")["counts"].get("scout", 0) == 0  # a scout is dead weight under (b) here
    for t in mx["teams"]:  # the counts add up to the team and to its list of robot types
        assert sum(t["counts"].values()) == t["team"] == len(t["robot_types"])
        assert all(t["robot_types"].count(k) == n for k, n in t["counts"].items())
    home = mx["homogeneous"]
    r0 = home["team"]
    # the homogeneous numbers are the headline team's map fidelity in the same file
    assert home["source"] == "map fidelity" and doc["recommendation"]["team"] == r0
    hf = next(t for t in doc["teams"] if t["team"] == r0)["map_fidelity"]
    assert home["mean_s"] == hf["completion_time_s"]["mean"] and home["ci95_s"] == hf["completion_time_s"]["ci95"]
    for label, c in mx["comparison"].items():
        base = label.removesuffix("_scouting")
        t = _mteam(doc, base)
        want = t["map_fidelity"]["scouting"]["mean_s"] if label.endswith("_scouting") else t["map_fidelity"]["mean_s"]
        ref = home["sensing_no_scout"]["mean_s"] if label.endswith("_scouting") else home["mean_s"]
        assert (c["mean_s"], c["homogeneous_mean_s"]) == (want, ref)
        assert c["difference_s"] == c["mean_s"] - c["homogeneous_mean_s"]
        assert c["relative"] == pytest.approx(c["difference_s"] / ref, rel=1e-12)
    assert set(mx["comparison"]) == {"best", "best_scouting", "best_with_scout", "best_with_scout_scouting"}


# ----------------------------------------------------------------------------
# Data (no browser)
# ----------------------------------------------------------------------------
def test_the_mixed_block_is_embedded_verbatim(runs):
    data = _explore_helpers().embedded_data(Path(runs["page"]).read_text(encoding="utf-8"))
    assert data["runs"][0]["data"]["mixed"] == _doc(runs["mixed"] / "run.json")["mixed"]
    # the edited copy's NaNs arrive as null, everything else verbatim
    got = data["runs"][1]["data"]["mixed"]
    t = next(x for x in got["teams"] if x["label"] == "best_with_scout")
    assert t["simulation"]["mean_s"] is None and t["simulation"]["ci95_s"] == [None, None]
    assert t["map_fidelity"]["scouting"]["scouts_idle"]["scouting_gain_s"] is None
    assert "best_with_scout" not in got["comparison"] and got["homogeneous"] == _doc(runs["mixed"] / "run.json")["mixed"]["homogeneous"]


def test_an_older_run_json_without_mixed_loads_as_before(runs):
    rs = ex.load_results(runs["old"])
    full = ex.load_results(runs["mixed"])
    assert rs.kind == full.kind == "run" and "mixed" not in rs.data
    assert rs.data == {k: v for k, v in full.data.items() if k != "mixed"}
    # the page's data block differs from the mixed run's only by the missing key
    old = _explore_helpers().embedded_data(Path(runs["page_old"]).read_text(encoding="utf-8"))["runs"][0]["data"]
    assert old == rs.data


def test_non_finite_mixed_numbers_become_null(tmp_path, runs):
    doc = _doc(runs["mixed"] / "run.json")
    t = _mteam(doc, "best")
    t["simulation"]["mean_s"] = math.nan
    t["map_fidelity"]["ci95_s"] = [math.inf, -math.inf]
    doc["mixed"]["comparison"]["best"]["difference_s"] = -math.inf
    doc["mixed"]["homogeneous"]["sensing_no_scout"]["mean_s"] = math.nan
    (tmp_path / "run.json").write_text(json.dumps(doc), encoding="utf-8")
    assert "NaN" in (tmp_path / "run.json").read_text() and "Infinity" in (tmp_path / "run.json").read_text()
    mx = ex.load_results(tmp_path).data["mixed"]
    t = next(x for x in mx["teams"] if x["label"] == "best")
    assert t["simulation"]["mean_s"] is None and t["map_fidelity"]["ci95_s"] == [None, None]
    assert mx["comparison"]["best"]["difference_s"] is None and mx["homogeneous"]["sensing_no_scout"]["mean_s"] is None
    assert t["simulation"]["n"] == 3  # the rest untouched


def _set(doc, path, value):
    cur = doc
    for k in path[:-1]:
        cur = cur[k]
    cur[path[-1]] = value


@pytest.mark.parametrize("path, value, needle", [
    (("mixed",), [1, 2], "'mixed' must be an object or null, got [1, 2]"),
    (("mixed", "teams"), "best", "mixed.teams = 'best': must be a list of composition entries or null"),
    (("mixed", "teams", 0, "label"), None, "mixed.teams[0].label = None: must be a non-empty string"),
    (("mixed", "teams", 1, "counts", "scout"), -1, "mixed.teams[1].counts['scout'] = -1: must be an integer count >= 0"),
    (("mixed", "teams", 0, "counts"), {}, "mixed.teams[0].counts = {}: must be an object {robot type: count}"),
    (("mixed", "teams", 1, "simulation", "mean_s"), "fast", "mixed.teams[1].simulation.mean_s = 'fast': must be a number (s) or null"),
    (("mixed", "teams", 0, "simulation", "n_unfinished"), 1.5, "mixed.teams[0].simulation.n_unfinished = 1.5: must be an integer >= 0 or null"),
    (("mixed", "teams", 0, "map_fidelity", "p_complete"), 1.5, "mixed.teams[0].map_fidelity.p_complete = 1.5: must be a number (probability) in [0, 1] or null"),
    (("mixed", "teams", 0, "map_fidelity", "ci95_s"), [1.0], "mixed.teams[0].map_fidelity.ci95_s = [1.0]: must be a [low, high] pair"),
    (("mixed", "teams", 1, "map_fidelity", "scouting", "scouts_idle"), 3, "mixed.teams[1].map_fidelity.scouting.scouts_idle = 3: must be an object or null"),
    (("mixed", "homogeneous", "team"), 0, "mixed.homogeneous.team = 0: must be an integer team size >= 1 or null"),
    (("mixed", "comparison", "best"), 5.0, "mixed.comparison.best = 5.0: must be an object or null"),
    (("mixed", "comparison", "best", "relative"), True, "mixed.comparison.best.relative = True: must be a number (fraction) or null"),
    (("mixed", "notes"), "none", "mixed.notes = 'none': must be a list of strings or null"),
])
def test_malformed_mixed_parts_are_refused_by_name(tmp_path, runs, path, value, needle):
    doc = _doc(runs["mixed"] / "run.json")
    _set(doc, path, value)
    (tmp_path / "run.json").write_text(json.dumps(doc), encoding="utf-8")
    with pytest.raises(ex.ExploreError) as err:
        ex.load_results(tmp_path)
    assert needle in str(err.value) and str(tmp_path / "run.json") in str(err.value)


def test_missing_and_null_mixed_parts_are_accepted(tmp_path, runs):
    """Every part may be missing or null (shown as undefined); only a part of the wrong kind is refused."""
    doc = _doc(runs["mixed"] / "run.json")
    t = _mteam(doc, "best")
    t["map_fidelity"] = None
    t.pop("simulation")
    doc["mixed"]["homogeneous"] = {"team": None}
    doc["mixed"]["comparison"] = None
    (tmp_path / "run.json").write_text(json.dumps(doc), encoding="utf-8")
    assert ex.load_results(tmp_path).data["mixed"]["teams"][0]["map_fidelity"] is None


# ----------------------------------------------------------------------------
# In the browser
# ----------------------------------------------------------------------------
def _open(browser, path, hash_=""):
    return _browser_module().BrowserPage(browser, Path(path).as_uri() + hash_)


@pytest.fixture
def tab(browser, runs):
    t = _open(browser, runs["page"])
    yield t
    t.page.close()


def _si(p, selector, attr="data-si"):
    v = p.get_attribute(selector, attr)
    return None if v in (None, "") else float(v)


def _first_hours(text):
    return float(re.match(r"([-+]?\d+(?:\.\d+)?) h", text).group(1))


def _ci_hours(text):
    a, b = re.search(r"CI ([-+]?\d+(?:\.\d+)?)–([-+]?\d+(?:\.\d+)?) h", text).groups()
    return float(a), float(b)


def _check_mean_ci(p, sel, mean, ci):
    """The cell shows mean and CI (data-si / data-lo / data-hi exactly, text in hours to 4+ digits)."""
    assert _si(p, sel) == mean and [_si(p, sel, "data-lo"), _si(p, sel, "data-hi")] == ci
    text = p.text_content(sel)
    assert _first_hours(text) == pytest.approx(mean / 3600, rel=DISPLAY_RTOL)
    lo, hi = _ci_hours(text)
    assert lo == pytest.approx(ci[0] / 3600, rel=DISPLAY_RTOL) and hi == pytest.approx(ci[1] / 3600, rel=DISPLAY_RTOL)


def _seconds(text):
    return float(re.match(r"([-+]?\d+(?:\.\d+)?) s", text).group(1))


def test_detail_shows_each_composition_with_its_numbers(tab, runs):
    p = tab.page
    doc = _doc(runs["mixed"] / "run.json")
    mx = doc["mixed"]
    assert p.get_attribute("#detail-header", "data-run") == "0"  # the page opens on run 0's headline team
    labels = p.eval_on_selector_all("#detail-mixed-table tr.composition", "rs => rs.map(r => r.dataset.label)")
    assert labels == [t["label"] for t in mx["teams"]]
    for t in mx["teams"]:
        row = f"#detail-mixed-table tr[data-label='{t['label']}'] td.{{}}"
        assert json.loads(p.get_attribute(row.format("counts"), "data-counts")) == t["counts"]
        assert p.text_content(row.format("counts")) == _counts_text(t["counts"])
        assert p.get_attribute(f"#detail-mixed-table tr[data-label='{t['label']}']", "data-team") == str(t["team"])
        assert _si(p, row.format("plan")) == t["plan_time_b_s"]
        assert _first_hours(p.text_content(row.format("plan"))) == pytest.approx(t["plan_time_b_s"] / 3600, rel=DISPLAY_RTOL)
        s, f = t["simulation"], t["map_fidelity"]
        _check_mean_ci(p, row.format("sim"), s["mean_s"], s["ci95_s"])
        assert _si(p, row.format("unfinished")) == s["n_unfinished"] == 0
        assert p.text_content(row.format("unfinished")) == f"0 of {s['n']}"
        _check_mean_ci(p, row.format("fid"), f["mean_s"], f["ci95_s"])
        assert _si(p, row.format("p-complete")) == f["p_complete"]
        assert p.text_content(row.format("p-complete")).startswith(f"{100 * f['p_complete']:.3g} %")
        assert "failures" not in f and p.text_content(row.format("p-failures")).startswith("– (no failures")
        sc = f["scouting"]
        _check_mean_ci(p, row.format("scouting"), sc["mean_s"], sc["ci95_s"])
        idle = sc["scouts_idle"]
        if t["counts"].get("scout", 0):
            _check_mean_ci(p, row.format("idle"), idle["mean_s"], idle["ci95_s"])
            assert _si(p, row.format("gain")) == idle["scouting_gain_s"]
            assert _si(p, row.format("gain"), "data-rel") == idle["scouting_gain_relative"]
            assert _seconds(p.text_content(row.format("gain"))) == pytest.approx(idle["scouting_gain_s"], rel=DISPLAY_RTOL)
            # the gain is the idle-scout team's mean minus the scouting team's, by definition
            assert idle["scouting_gain_s"] == pytest.approx(idle["mean_s"] - sc["mean_s"], rel=1e-12)
            # the route rule and the scout-aware plan (one coring type: it is made), with its measured kappa
            assert sc["route"] == "lead" and "; route lead" in p.text_content(row.format("scouting"))
            aw = sc["scout_aware"]
            _check_mean_ci(p, row.format("aware"), aw["mean_s"], aw["ci95_s"])
            assert f"κ {aw['knowledge_factor']:.3f}" in p.text_content(row.format("aware"))
            assert 0.0 < aw["knowledge_factor"] <= 1.0 and aw["stops"][-1] == 0  # the scout (last robot) never cores
        else:
            assert idle is None and p.text_content(row.format("idle")) == "– (no scout in this team)"
            assert _si(p, row.format("gain")) is None
            assert "scout_aware" not in sc and p.text_content(row.format("aware")) == "– (no scout in this team)"
        for cls, key in (("diff", t["label"]), ("diff-scouting", t["label"] + "_scouting")):
            c = mx["comparison"][key]
            assert _si(p, row.format(cls)) == c["difference_s"] and _si(p, row.format(cls), "data-rel") == c["relative"]
            text = p.text_content(row.format(cls))
            assert abs(c["difference_s"]) < 60 and _seconds(text) == pytest.approx(c["difference_s"], rel=DISPLAY_RTOL)
            pct = float(re.search(r"\(([-+]?[\d.]+) %\)", text).group(1))
            assert pct == pytest.approx(100 * c["relative"], rel=5e-3)  # 3 significant digits
    assert tab.errors == []


def test_detail_shows_the_homogeneous_headline_team_beside_them(tab, runs):
    p = tab.page
    doc = _doc(runs["mixed"] / "run.json")
    home = doc["mixed"]["homogeneous"]
    r0 = home["team"]
    head = "#detail-mixed-homogeneous"
    assert p.get_attribute(head, "data-team") == str(r0) and p.get_attribute(head, "data-source") == home["source"]
    assert _si(p, head) == home["mean_s"] and [_si(p, head, "data-lo"), _si(p, head, "data-hi")] == home["ci95_s"]
    text = p.text_content(head)
    assert text.startswith(f"Homogeneous headline team: {r0} robots") and f"({home['source']})" in text
    assert float(re.search(r"design, ([\d.]+) h", text).group(1)) == pytest.approx(home["mean_s"] / 3600, rel=DISPLAY_RTOL)
    # its row in the table: the run's own numbers for team r0
    team = next(t for t in doc["teams"] if t["team"] == r0)
    row = "#detail-mixed-table tr.homogeneous td.{}"
    assert p.get_attribute("#detail-mixed-table tr.homogeneous", "data-team") == str(r0)
    ct = team["simulation"]["completion_time_s"]
    _check_mean_ci(p, row.format("sim"), ct["mean"], [ct["ci95_low"], ct["ci95_high"]])
    _check_mean_ci(p, row.format("fid"), home["mean_s"], home["ci95_s"])
    sens = home["sensing_no_scout"]
    _check_mean_ci(p, row.format("scouting"), sens["mean_s"], sens["ci95_s"])
    assert _si(p, row.format("plan")) == team["simulation"]["prediction_plan_s"]
    assert p.text_content(row.format("diff")) == "reference" and _si(p, row.format("diff")) is None
    assert tab.errors == []


def test_history_notes_the_best_composition_against_the_homogeneous_team(tab, runs):
    doc = _doc(runs["mixed"] / "run.json")
    mx = doc["mixed"]
    best, home = _mteam(doc, "best"), mx["homogeneous"]
    note = tab.page.text_content('#history-headline .mixed-note[data-run="0"]')
    assert f"Mixed teams: best composition {_counts_text(best['counts'])}: " in note
    m = re.search(r"best composition [^:]+: ([\d.]+) h \(95 % CI ([\d.]+)–([\d.]+) h\), difference ([-+][\d.]+) s", note)
    f = best["map_fidelity"]  # compared in map fidelity, as the homogeneous number is map fidelity's
    assert float(m.group(1)) == pytest.approx(f["mean_s"] / 3600, rel=DISPLAY_RTOL)
    assert float(m.group(2)) == pytest.approx(f["ci95_s"][0] / 3600, rel=DISPLAY_RTOL)
    assert float(m.group(3)) == pytest.approx(f["ci95_s"][1] / 3600, rel=DISPLAY_RTOL)
    assert float(m.group(4)) == pytest.approx(mx["comparison"]["best"]["difference_s"], rel=DISPLAY_RTOL)
    h = re.search(rf"vs homogeneous team {home['team']}: ([\d.]+) h .*\(map fidelity\)\.$", note)
    assert float(h.group(1)) == pytest.approx(home["mean_s"] / 3600, rel=DISPLAY_RTOL)
    assert _counts_text(_mteam(doc, "best_with_scout")["counts"]) in note
    assert tab.errors == []


def test_a_composition_that_never_finished_shows_undefined_never_zero(browser, runs):
    doc = _doc(runs["undef"] / "run.json")  # NaNs as Python writes them
    t = _mteam(doc, "best_with_scout")
    t2 = _open(browser, runs["page"], "#sel=1:2")  # Detail of run 1 (the edited copy), team 2
    try:
        q = t2.page
        row = "#detail-mixed-table tr[data-label='best_with_scout'] td.{}"
        assert q.text_content(row.format("counts")) == _counts_text(t["counts"])
        for cls, why in (("sim", "no replicate finished"), ("fid", "no composed mission finished"),
                         ("scouting", "no scouted mission finished")):
            note = "; route lead" if cls == "scouting" else ""
            assert _si(q, row.format(cls)) is None and q.text_content(row.format(cls)) == f"undefined ({why}){note}"
        n = t["simulation"]["n"]
        assert _si(q, row.format("unfinished")) == n and q.text_content(row.format("unfinished")) == f"{n} of {n} ({n} blocked)"
        assert _si(q, row.format("p-complete")) == 0.0 and q.text_content(row.format("p-complete")).startswith("0 %")
        assert q.text_content(row.format("gain")) == "undefined (no finite means)"
        for cls in ("diff", "diff-scouting"):
            assert _si(q, row.format(cls)) is None
            assert q.text_content(row.format(cls)) == "undefined (no finite mean on both sides)"
        # the other composition keeps its numbers
        best = _mteam(doc, "best")
        assert _si(q, "#detail-mixed-table tr[data-label='best'] td.fid") == best["map_fidelity"]["mean_s"]
        note = q.text_content('#history-headline .mixed-note[data-run="1"]')
        assert "undefined (no composed mission finished), difference undefined" in note
        assert " 0 h" not in q.text_content("#detail-mixed") and " 0 s" not in q.text_content("#detail-mixed")
        assert t2.errors == []
    finally:
        t2.page.close()


def test_comparison_puts_the_mixed_rows_of_two_runs_side_by_side(tab, runs):
    p = tab.page
    a, b = _doc(runs["mixed"] / "run.json"), _doc(runs["undef"] / "run.json")
    p.select_option("#compare-a", "0:2")
    p.select_option("#compare-b", "1:2")
    row = "#compare-table tr[data-key='mixed.{}'] td.{}"
    assert p.text_content(row.format("best_with_scout.counts", "a")) == _counts_text(_mteam(a, "best_with_scout")["counts"])
    fa = _mteam(a, "best")["map_fidelity"]["mean_s"]
    assert _si(p, row.format("best.map_fidelity", "a")) == fa == _si(p, row.format("best.map_fidelity", "b"))
    assert _si(p, row.format("best.map_fidelity", "d")) == 0.0
    assert _si(p, row.format("best_with_scout.map_fidelity", "a")) == _mteam(a, "best_with_scout")["map_fidelity"]["mean_s"]
    assert _si(p, row.format("best_with_scout.map_fidelity", "b")) is None
    assert p.text_content(row.format("best_with_scout.map_fidelity", "b")) == "undefined"
    assert p.text_content(row.format("best_with_scout.map_fidelity", "d")) == "—"
    assert _si(p, row.format("best.difference", "a")) == a["mixed"]["comparison"]["best"]["difference_s"]
    assert _si(p, row.format("homogeneous.mean", "b")) == b["mixed"]["homogeneous"]["mean_s"]
    assert tab.errors == []


def test_a_run_json_without_mixed_shows_no_mixed_parts(browser, runs):
    t = _open(browser, runs["page_old"])
    try:
        p = t.page
        assert p.query_selector("#detail-header") is not None and p.query_selector("#detail-mixed") is None
        assert p.query_selector("#history-headline .mixed-note") is None
        assert p.eval_on_selector_all("#compare-table tr[data-key^='mixed.']", "rs => rs.length") == 0
        # the rest as before: the headline and the opened team's map-fidelity block
        doc = _doc(runs["old"] / "run.json")
        assert p.get_attribute("#history-headline .headline", "data-team") == str(doc["recommendation"]["team"])
        assert p.query_selector("#detail-fidelity-table") is not None
        assert t.errors == []
    finally:
        t.page.close()
    # beside a run with the block: its note and Detail block only for that run, no mixed rows in Comparison
    t = _open(browser, runs["page_mixed_old"], "#sel=1:2")
    try:
        p = t.page
        assert p.eval_on_selector_all("#history-headline .mixed-note", "ns => ns.map(n => n.dataset.run)") == ["0"]
        assert p.get_attribute("#detail-header", "data-run") == "1" and p.query_selector("#detail-mixed") is None
        p.select_option("#compare-a", "0:2")
        p.select_option("#compare-b", "1:2")
        assert p.eval_on_selector_all("#compare-table tr[data-key^='mixed.']", "rs => rs.length") == 0
        assert t.errors == []
    finally:
        t.page.close()
