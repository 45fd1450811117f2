"""The explorer page in a real headless browser: Debian's chromium driven by playwright.

The page is opened from file:// (no server), clicked, and every number it
shows is checked against the results file it was built from.  Truth: the JSON
file on disk.  Machine-readable values sit in ``data-si`` attributes, written
with JavaScript's ``String(number)`` (the shortest string that round-trips the
IEEE double), so they must equal the file's values exactly; the visible text
is checked to its display precision (4 significant digits -> rel 5e-4).

Needs ``/usr/bin/chromium`` (apt-get install -y chromium) and the Python
package ``playwright`` (pip install playwright; never ``playwright install``).
Missing either, the tests SKIP locally and FAIL when the CI variable is set.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest
from _script_loader import load_module

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run"]
DISPLAY_RTOL = 5e-4  # 4 significant digits shown: half a unit in the 4th digit is <= 5e-4 relative


def _helpers():
    """tests/test_explore.py's fixture builders (loaded by path: tests/ is not a package)."""
    return load_module(Path(__file__).with_name("test_explore.py"), "_rovsim_explore_test_helpers")


def require_browser():
    missing = []
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        missing.append("the Python package playwright (pip install playwright)")
    if not Path(CHROMIUM).exists():
        missing.append(f"{CHROMIUM} (apt-get install -y chromium)")
    if missing:
        msg = "the browser tests need " + " and ".join(missing)
        if os.environ.get("CI"):
            pytest.fail(msg + "; CI must install them (.ci/run)", pytrace=False)
        pytest.skip(msg)


@pytest.fixture(scope="module")
def browser():
    require_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """Two results directories from real evaluations and the page built from them."""
    from rovsim.report import explore as ex

    h = _helpers()
    root = tmp_path_factory.mktemp("explorer")
    files = h.make_results_dirs(root)
    out = ex.build_page([f.parent for f in files]).write(root / "explorer.html")
    runs = [json.loads(f.read_text(encoding="utf-8")) for f in files]
    return {"url": out.as_uri(), "runs": runs}


class BrowserPage:
    """A fresh tab on the explorer that records console errors, page errors and requests."""

    def __init__(self, browser, url):
        self.page = browser.new_page(viewport={"width": 1400, "height": 1000})
        self.errors, self.requests = [], []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.goto(url)
        self.page.wait_for_selector("body[data-ready]", timeout=15000)

    def si(self, selector):
        """data-si of every element matching selector, keyed by data-key."""
        return self.page.eval_on_selector_all(
            selector, "els => Object.fromEntries(els.map(e => [e.closest('[data-key]').getAttribute('data-key'), e.getAttribute('data-si')]))")


@pytest.fixture
def tab(browser, site):
    t = BrowserPage(browser, site["url"])
    yield t
    t.page.close()


def _team(run, r):
    return next(t for t in run["teams"] if t["team"] == r)


def _num(text):
    return float(re.match(r"[-+]?[\d.]+(?:e[-+]?\d+)?", text.strip().replace("\u2212", "-")).group(0))


def test_page_loads_without_console_errors_or_network(tab, site):
    assert tab.errors == []
    # Nothing but the page itself is requested: no CDN, no server.
    assert tab.requests and all(u.startswith(("file:", "data:", "about:")) for u in tab.requests), tab.requests
    for sec in ("history", "detail", "comparison", "trends", "inputs"):
        assert tab.page.is_visible(f"#{sec}")


def test_one_trace_per_run(tab, site):
    traces = tab.page.eval_on_selector_all(
        "#chart-history-ceslv g.trace", "gs => gs.map(g => [g.dataset.run, g.querySelectorAll('.point').length])")
    # One trace per run, with one point per team entry of that run (feasible or not).
    assert traces == [[str(i), len(run["teams"])] for i, run in enumerate(site["runs"])]
    legend = tab.page.eval_on_selector_all("#chart-history-ceslv .legend-entry text", "ts => ts.map(t => t.textContent)")
    assert legend[:2] == ["baseline", "sigma20"]
    # CESLV of every feasible point equals the file's.
    ys = tab.page.eval_on_selector_all(
        "#chart-history-ceslv .point:not(.infeasible)", "ps => ps.map(p => [+p.dataset.run, +p.dataset.team, p.dataset.y])")
    expected = sorted((i, t["team"], t["ceslv_m_s"]) for i, run in enumerate(site["runs"]) for t in run["teams"] if t["feasible"])
    assert sorted((i, r, float(y)) for i, r, y in ys) == expected
    # Simulated completion times: only the run that has them gets a trace, with a CI band.
    sim = tab.page.eval_on_selector_all("#chart-history-time g.trace", "gs => gs.map(g => [g.dataset.run, !!g.querySelector('path.band')])")
    assert sim == [["1", True]]
    means = tab.page.eval_on_selector_all("#chart-history-time g.trace .point", "ps => ps.map(p => [+p.dataset.team, +p.dataset.y])")
    truth = {t["team"]: t["simulation"]["completion_time_s"]["mean"] / 3600 for t in site["runs"][1]["teams"] if "simulation" in t}
    assert dict(means) == truth  # s -> h is the same IEEE division (x / 3600) in JS and here: exact


def test_clicking_a_point_shows_that_design(tab, site):
    run_i, r = 1, 10
    truth = _team(site["runs"][run_i], r)
    assert truth["feasible"]
    tab.page.click(f'#chart-history-ceslv .point[data-run="{run_i}"][data-team="{r}"]')
    tab.page.wait_for_selector(f'#detail-header[data-run="{run_i}"][data-team="{r}"]')
    p = tab.page
    # Summary numbers, exact (data-si) and as displayed.
    cards = tab.si("#detail-cards .card")
    assert float(cards["ceslv_m_s"]) == truth["ceslv_m_s"]
    assert float(cards["eslv_m_s"]) == truth["eslv_m_s"]
    assert float(cards["K_c"]) == truth["K_c"]["total"] and float(cards["K_m"]) == truth["K_m"]["total"]
    assert float(cards["robot_mass_kg"]) == truth["masses_kg"]["robot"]
    # the closed-form covering number of the keep-out discs (docs/connectivity.md)
    assert float(cards["covering"]) == truth["covering"]["total"]
    shown = _num(p.text_content('#detail-cards .card[data-key="ceslv_m_s"] .v'))
    assert shown == pytest.approx(truth["ceslv_m_s"], rel=DISPLAY_RTOL)
    # Decision variables: every one, exactly; B displayed in cm and in inches.
    design = tab.si("#detail-design td.val")
    for k, v in truth["design"].items():
        assert float(design[k]) == v, k
    assert _num(p.text_content('#detail-design tr[data-key="B"] td.val')) == pytest.approx(100 * truth["design"]["B"], rel=DISPLAY_RTOL)
    assert _num(p.text_content('#detail-design tr[data-key="theta_up"] td.val')) == pytest.approx(
        truth["design"]["theta_up"] * 180 / 3.141592653589793, rel=DISPLAY_RTOL)
    # Every constraint margin, and the active / violated ones highlighted.
    margins = tab.si("#detail-margins td.val")
    assert {k: float(v) for k, v in margins.items()} == truth["margins"]
    active = p.eval_on_selector_all("#detail-margins tr.active", "rs => rs.map(r => r.dataset.key)")
    violated = p.eval_on_selector_all("#detail-margins tr.violated", "rs => rs.map(r => r.dataset.key)")
    assert active and sorted(active) == sorted(set(truth["active_constraints"]) - set(truth["violated_constraints"]))
    assert sorted(violated) == sorted(truth["violated_constraints"])
    # Subsystem masses as bars.
    bars = tab.si("#detail-masses g.bar")
    assert set(bars) == {"payload", "electronics", "thermal", "chassis", "wheels", "motors", "power"}
    assert {k: float(v) for k, v in bars.items()} == {k: truth["masses_kg"][k] for k in bars}
    # ESLV by obstacle class: N, T-hat and the K share of each of the eight classes.
    n = tab.si("#detail-eslv td.n")
    k = tab.si("#detail-eslv td.k")
    for c in ("usc", "usm", "dsc", "dsm", "bc", "bm", "dc", "dm"):
        assert float(n[c]) == truth["N_per_m"][c]
        assert float(k[c]) == (truth["K_c"] if c in ("usc", "dsc", "bc", "dc") else truth["K_m"])[c]
    # The simulated mission of this team.
    sim = tab.si("#detail-simulation td.val")
    assert float(sim["completion_time_s.mean"]) == truth["simulation"]["completion_time_s"]["mean"]
    # The clicked point is marked.
    assert p.get_attribute(f'#chart-history-ceslv .point[data-run="{run_i}"][data-team="{r}"]', "class").split() == ["point", "selected"]
    assert tab.errors == []


def test_clicking_an_infeasible_team_shows_its_blocking_constraints(tab, site):
    run = site["runs"][0]
    bad = next(t for t in run["teams"] if not t["feasible"])
    tab.page.click(f'#chart-history-ceslv .point.infeasible[data-run="0"][data-team="{bad["team"]}"]')
    tab.page.wait_for_selector(f'#detail-header[data-run="0"][data-team="{bad["team"]}"]')
    text = tab.page.text_content("#detail-blocking")
    assert all(name in text for name in bad["blocking"])
    assert tab.page.query_selector("#detail-design") is None
    assert tab.errors == []


def test_trend_points_are_clickable_and_match_the_designs(tab, site):
    pts = tab.page.eval_on_selector_all("#chart-trend-wheel .point", "ps => ps.map(p => [+p.dataset.run, +p.dataset.team, +p.dataset.y])")
    truth = [(i, t["team"], t["design"]["d_w"] / t["design"]["B"]) for i, run in enumerate(site["runs"]) for t in run["teams"] if t["feasible"]]
    assert sorted(map(tuple, pts)) == sorted(truth)  # same IEEE division in JS and Python: exact
    ditch = tab.page.eval_on_selector_all('#chart-trend-obstacles g.trace[data-var="L"] .point', "ps => ps.map(p => [+p.dataset.run, +p.dataset.team, +p.dataset.y])")
    # cm = 100 * m: the same IEEE product in JS and Python, so exact.
    assert sorted(map(tuple, ditch)) == sorted((i, t["team"], 100 * t["design"]["L"]) for i, run in enumerate(site["runs"]) for t in run["teams"] if t["feasible"])
    tab.page.click('#chart-trend-slopes g.trace[data-var="theta_dn"] .point[data-run="0"][data-team="7"]')
    tab.page.wait_for_selector('#detail-header[data-run="0"][data-team="7"]')
    assert float(tab.si("#detail-design td.val")["theta_dn"]) == _team(site["runs"][0], 7)["design"]["theta_dn"]


def test_comparison_shows_two_designs_side_by_side(tab, site):
    tab.page.select_option("#compare-a", "0:9")
    tab.page.select_option("#compare-b", "1:11")
    a, b = _team(site["runs"][0], 9), _team(site["runs"][1], 11)
    col_a, col_b = tab.si("#compare-table td.a"), tab.si("#compare-table td.b")
    diff = tab.si("#compare-table td.d")
    assert float(col_a["ceslv_m_s"]) == a["ceslv_m_s"] and float(col_b["ceslv_m_s"]) == b["ceslv_m_s"]
    assert float(diff["ceslv_m_s"]) == b["ceslv_m_s"] - a["ceslv_m_s"]
    for k in a["design"]:
        assert float(col_a[f"design.{k}"]) == a["design"][k] and float(col_b[f"design.{k}"]) == b["design"][k]
    for k in a["margins"]:
        assert float(col_a[f"margins.{k}"]) == a["margins"][k] and float(col_b[f"margins.{k}"]) == b["margins"][k]
    # The Detail panel's buttons fill the comparison too.
    tab.page.click('#chart-history-ceslv .point[data-run="0"][data-team="12"]')
    tab.page.click("#set-compare-b")
    assert tab.page.input_value("#compare-b") == "0:12"
    assert float(tab.si("#compare-table td.b")["ceslv_m_s"]) == _team(site["runs"][0], 12)["ceslv_m_s"]
    assert tab.errors == []


def test_inputs_show_each_runs_terrain_and_soil(tab, site):
    for sec in ("terrain", "soil"):
        for i, run in enumerate(site["runs"]):
            cells = tab.page.eval_on_selector_all(
                f'#inputs-{sec} td[data-run="{i}"]', "cs => cs.map(c => [c.closest('tr').dataset.key, c.dataset.si])")
            assert {key.split(".", 1)[1]: float(v) for key, v in cells} == run["mission"][sec]
    row = '#inputs-terrain tr[data-key="terrain.slope_sigma"]'
    assert "differs" in tab.page.get_attribute(row, "class").split()
    assert _num(tab.page.text_content(row + ' td[data-run="1"]')) == pytest.approx(20.0, rel=DISPLAY_RTOL)  # "20 deg" override
    assert _num(tab.page.text_content(row + ' td[data-run="0"]')) == pytest.approx(24.98, rel=DISPLAY_RTOL)  # Table 4.2


def test_real_optimizer_output_in_the_browser(browser, tmp_path):
    from rovsim.report import explore as ex

    path = _helpers().write_optimizer_results(tmp_path / "optimizer")
    truth = json.loads(path.read_text(encoding="utf-8"))
    t = BrowserPage(browser, ex.build_page([path.parent]).write(tmp_path / "e.html").as_uri())
    try:
        assert t.page.eval_on_selector_all("#chart-history-ceslv g.trace", "gs => gs.length") == 1
        t.page.click('#chart-history-ceslv .point[data-run="0"][data-team="11"]')
        t.page.wait_for_selector('#detail-header[data-run="0"][data-team="11"]')
        e11 = _team(truth, 11)
        assert {k: float(v) for k, v in t.si("#detail-design td.val").items() if k != "d_w/B"} == e11["design"]
        assert float(t.si("#detail-cards .card")["ceslv_m_s"]) == e11["ceslv_m_s"]
        assert sorted(t.page.eval_on_selector_all("#detail-margins tr.active", "rs => rs.map(r => r.dataset.key)")) == \
            sorted(set(e11["active_constraints"]) - set(e11["violated_constraints"]))
        assert e11["message"] in t.page.text_content("#detail-optimizer")
        t.page.click('#chart-history-ceslv .point.infeasible[data-team="30"]')
        assert "mass" in t.page.text_content("#detail-blocking")
        assert t.errors == []
    finally:
        t.page.close()


def test_hiding_a_run_and_deep_links(browser, site):
    t = BrowserPage(browser, site["url"] + "#sel=1:11")
    try:
        assert t.page.get_attribute("#detail-header", "data-run") == "1"
        assert t.page.get_attribute("#detail-header", "data-team") == "11"
        t.page.uncheck('#runs-table input[data-run="0"]')
        assert t.page.eval_on_selector_all("#chart-history-ceslv g.trace", "gs => gs.map(g => g.dataset.run)") == ["1"]
        assert t.errors == []
    finally:
        t.page.close()


# ----------------------------------------------------------------------------
# The simulated best team and failed replicates
# ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def failures(tmp_path_factory):
    """One run with simulations where the fastest team (12, also the highest CESLV) had 3 of 16 replicates
    blocked and team 11 had every replicate blocked: the simulated best team is then 10, not 12."""
    import rovsim
    from rovsim.report import explore as ex

    root = tmp_path_factory.mktemp("failures")
    m = rovsim.load_mission("mars_viking1", overrides=[("terrain.slope_sigma", "20 deg")])
    f = _helpers().write_results(root / "failures", m, range(8, 13), simulate=True, seed=1,
                                 unfinished={12: (3, "blocked"), 11: (16, "blocked")})
    doc = json.loads(f.read_text(encoding="utf-8"))
    out = ex.build_page([f.parent]).write(root / "explorer.html")
    return {"url": out.as_uri(), "run": doc}


def test_the_simulated_best_team_is_ringed_listed_and_opened(browser, failures):
    run = failures["run"]
    sb, cb = run["best_team_simulated"], run["best_team_ceslv"]
    means = {t["team"]: t["simulation"]["completion_time_s"]["mean"] for t in run["teams"] if "simulation" in t}
    # the truth, from the file: the fastest mean belongs to a team with unfinished replicates, so it is not the best
    assert (sb, cb) == (10, 12) and min((v, r) for r, v in means.items() if v is not None)[1] == 12
    t = BrowserPage(browser, failures["url"])
    try:
        p = t.page
        # opens on the simulated best team
        assert p.get_attribute("#detail-header", "data-team") == str(sb)
        # rings: the bold ring on the simulated best (CESLV and completion charts), the thin one on the CESLV pick
        assert p.eval_on_selector_all("#chart-history-ceslv .best-ring.sim", "rs => rs.map(r => r.dataset.team)") == [str(sb)]
        assert p.eval_on_selector_all("#chart-history-ceslv .best-ring.ceslv", "rs => rs.map(r => r.dataset.team)") == [str(cb)]
        assert p.eval_on_selector_all("#chart-history-time .best-ring.sim", "rs => rs.map(r => r.dataset.team)") == [str(sb)]
        # the runs table names both
        assert p.get_attribute("#runs-table td.sim-best", "data-team") == str(sb)
        assert p.get_attribute("#runs-table td.ceslv-best", "data-team") == str(cb)
        assert float(p.get_attribute("#runs-table td.sim-best-time", "data-si")) == means[sb]
        # Comparison opens on A = simulated best, B = CESLV pick, with completion time rows
        assert p.input_value("#compare-a") == f"0:{sb}" and p.input_value("#compare-b") == f"0:{cb}"
        a, b = tab_si(t, "#compare-table td.a"), tab_si(t, "#compare-table td.b")
        ta, tb = _team(run, sb)["simulation"], _team(run, cb)["simulation"]
        for k in ("mean", "ci95_low", "ci95_high"):
            assert float(a[f"completion_time_s.{k}"]) == ta["completion_time_s"][k]
            assert float(b[f"completion_time_s.{k}"]) == tb["completion_time_s"][k]
        for k in ("prediction_ceslv_s", "prediction_plan_s"):
            assert float(a[k]) == ta[k] and float(b[k]) == tb[k]
        assert p.text_content('#compare-table tr[data-key="replicates_finished"] td.b') == "13 of 16"
        # the CI cells show enough digits for their two ends to differ
        lo = p.text_content('#compare-table tr[data-key="completion_time_s.ci95_low"] td.a')
        hi = p.text_content('#compare-table tr[data-key="completion_time_s.ci95_high"] td.a')
        assert lo != hi
        assert t.errors == []
    finally:
        t.page.close()


def tab_si(t, selector):
    return {k: v for k, v in t.si(selector).items() if v not in (None, "")}


def test_failed_replicates_are_shown_as_such(browser, failures):
    run = failures["run"]
    t = BrowserPage(browser, failures["url"])
    try:
        p = t.page
        text = p.text_content("#runs-table td.unfinished")
        assert "team 11: 16 of 16 (16 blocked)" in text and "team 12: 3 of 16 (3 blocked)" in text
        # team 11 finished nothing: a cross on the completion chart's axis, not a point at 0 h or off to infinity
        assert p.eval_on_selector_all("#chart-history-time .point.infeasible", "ps => ps.map(p => p.dataset.team)") == ["11"]
        p.click('#chart-history-time .point.infeasible[data-team="11"]')
        p.wait_for_selector('#detail-header[data-team="11"]')
        assert "undefined" in p.text_content('#detail-simulation tr[data-key="completion_time_s.mean"] td')
        assert p.text_content('#detail-simulation tr[data-key="finished"] td') == "0 of 16 (16 blocked)"
        p.click('#chart-history-ceslv .point[data-team="12"]')
        p.wait_for_selector('#detail-header[data-team="12"]')
        assert p.text_content('#detail-simulation tr[data-key="finished"] td') == "13 of 16 (3 blocked)"
        assert float(t.si("#detail-simulation td.val")["completion_time_s.mean"]) == _team(run, 12)["simulation"]["completion_time_s"]["mean"]
        assert t.errors == []
    finally:
        t.page.close()


def test_hiding_the_only_simulated_run_says_so(browser, failures):
    t = BrowserPage(browser, failures["url"])
    try:
        t.page.uncheck('#runs-table input[data-run="0"]')
        assert "hidden" in t.page.text_content("#history-time-hidden")
        assert t.page.query_selector("#history-time-none") is None
    finally:
        t.page.close()


def test_points_are_reachable_by_keyboard_and_detail_comes_into_view(browser, failures):
    t = BrowserPage(browser, failures["url"])
    try:
        p = t.page
        assert p.get_attribute('#chart-history-ceslv .point[data-team="9"]', "tabindex") == "0"
        p.focus('#chart-history-ceslv .point[data-team="9"]')
        p.keyboard.press("Enter")
        p.wait_for_selector('#detail-header[data-team="9"]')
        top = p.evaluate("document.getElementById('detail').getBoundingClientRect().top")
        assert 0 <= top < 200  # scrolled to the Detail panel (below the sticky header)
    finally:
        t.page.close()


def test_series_of_one_run_differ_in_colour_and_near_zero_margins_get_no_percentage(tab, site):
    p = tab.page
    for chart, keys in (("trend-slopes", ("theta_up", "theta_dn")), ("trend-obstacles", ("h", "L"))):
        colours = [p.get_attribute(f'#chart-{chart} g.trace[data-run="1"][data-var="{k}"] path.line', "stroke") for k in keys]
        assert colours[0] != colours[1], chart
    p.select_option("#compare-a", "0:9")
    p.select_option("#compare-b", "1:11")
    rows = p.eval_on_selector_all('#compare-table tr[data-key^="margins."]',
                                  "rs => rs.map(r => [r.dataset.key.slice(8), r.querySelector('td.a').dataset.si, r.querySelector('td.b').dataset.si, r.querySelector('td.d').textContent])")
    A, B = _team(site["runs"][0], 9), _team(site["runs"][1], 11)
    near = 0
    for key, a, b, d in rows:
        a, b = float(a), float(b)
        na, nb = A["normalized_margins"][key], B["normalized_margins"][key]
        if min(abs(na), abs(nb)) < 1e-3:  # a near-zero (active) margin: the absolute difference only
            near += 1
            assert "%" not in d and d != "—", (key, d)
        if "%" in d:  # a percentage only where A is not near zero next to B
            assert abs(a) >= 0.01 * max(abs(a), abs(b))
    assert near > 0  # the designs have active constraints, so the rule was exercised
