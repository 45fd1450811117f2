"""Tests of the tradespace explorer page without a browser (rovsim.report.explore, ``rovsim explore``).

The results directories used here are built from REAL evaluations
(:func:`rovsim.evaluate` on the Table 4.3 design and scaled variants of it, on
the canonical Mars mission), written in the agreed ``tradespace.json`` /
``run.json`` schema.  The truth for "the page shows the results" is the
results file itself, parsed independently of the explorer's own reader (the
stdlib HTML parser, not :func:`rovsim.report.explore.extract_page_data`).

The helpers at the top (:func:`write_results`, :func:`make_results_dirs`,
:func:`embedded_data`) are reused by tests/test_explore_browser.py.
"""

from __future__ import annotations

import dataclasses
import html.parser
import json
import re
import threading
import urllib.error
import urllib.request
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rovsim
from rovsim.report import explore as ex
from rovsim.cli import main

LENGTH_VARS = ("B", "d_w", "b_w", "eps", "h_c", "b_c", "h", "L")


# ----------------------------------------------------------------------------
# Helpers: results directories from real evaluations
# ----------------------------------------------------------------------------
def scaled_design(scale: float):
    """The Table 4.3 design with every length scaled by ``scale`` (angles kept)."""
    d0 = rovsim.named_design("thesis-table-4.3")
    return dataclasses.replace(d0, **{k: getattr(d0, k) * scale for k in LENGTH_VARS})


def team_entry(design, mission, team: int) -> dict:
    """One team entry of the agreed schema, from a real evaluation."""
    e = rovsim.evaluate(design, mission, team)
    if not e.feasible:
        return {"team": team, "feasible": False, "design": None, "blocking": list(e.violated)}
    d = e.to_dict()
    d.pop("params")
    return {**d, "blocking": []}


def write_results(out: Path, mission, teams, simulate: bool = False, seed: int = 0, unfinished=None) -> Path:
    """Write ``out/tradespace.json`` (or ``out/run.json`` with ``simulate``) and return its path.

    Team r gets the Table 4.3 design scaled by 1 + 0.05 (12 - r): bigger robots
    for smaller teams, so that some team sizes break the mass budget or a
    traction constraint and appear as infeasible entries.

    The ``simulation`` blocks (``simulate=True``) stand in for ``rovsim run``
    output until the simulator exists: the CESLV prediction is computed from
    the mission's tasks (total path length / CESLV + sampling time / r) and the
    "replicates" are that prediction with seeded 3 % noise.  They are marked
    ``mode = "fixture"``; they test that the page shows what the file says,
    not the simulator.  ``unfinished`` {team: (count, reason)} marks that many of
    a team's replicates as not finished (left out of its statistics, as
    ``rovsim run`` does; all of them: the statistics are null).  The run names
    ``best_team_simulated`` (lowest mean among teams whose every replicate
    finished) and ``best_team_ceslv`` as ``run.json`` does.
    """
    rng = np.random.default_rng(seed)
    entries = []
    for r in teams:
        entry = team_entry(scaled_design(1.0 + 0.05 * (12 - r)), mission, r)
        if simulate and entry["feasible"]:
            t = mission.tasks
            distance = t.n_paths * (t.first_site_distance + (t.sites_per_path - 1) * t.site_spacing)
            pred = distance / entry["ceslv_m_s"] + t.total_sampling_time / r
            n_all = 16
            k, why = (unfinished or {}).get(r, (0, None))
            x = rng.normal(pred, 0.03 * pred, n_all)[k:]
            ct = {"n": n_all, "n_finished": int(x.size), "n_failed": k, "n_unfinished": k,
                  "unfinished_reasons": {why: k} if k else {}}
            if x.size:
                se = x.std(ddof=1) / np.sqrt(x.size)
                ct.update({"mean": float(x.mean()), "ci95_low": float(x.mean() - 1.96 * se), "ci95_high": float(x.mean() + 1.96 * se),
                           "p5": float(np.percentile(x, 5)), "p95": float(np.percentile(x, 95))})
            else:
                ct.update({"mean": None, "ci95_low": None, "ci95_high": None, "p5": None, "p95": None})
            entry["simulation"] = {
                "mode": "fixture",
                "replicates": n_all,
                "completion_time_s": ct,
                "prediction_ceslv_s": float(pred),
                "prediction_plan_s": float(pred * 1.1),
            }
        entries.append(entry)
    feasible = [e for e in entries if e["feasible"]]
    doc = {
        "schema": "rovsim.tradespace/1",
        "rovsim_version": rovsim.__version__,
        "mission": mission.to_dict(),
        "options": {"starts": 4, "seed": seed},
        "teams": entries,
        "best_team": max(feasible, key=lambda e: e["ceslv_m_s"])["team"] if feasible else None,
    }
    if simulate:
        done = [e for e in feasible if e["simulation"]["completion_time_s"]["n_unfinished"] == 0]
        doc["best_team_ceslv"] = doc.pop("best_team")
        doc["best_team_simulated"] = min(done, key=lambda e: e["simulation"]["completion_time_s"]["mean"])["team"] if done else None
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / ("run.json" if simulate else "tradespace.json")
    from rovsim.io.jsonout import dumps

    path.write_text(dumps(doc, indent=1), encoding="utf-8")
    return path


def make_results_dirs(root: Path):
    """Two runs: 'baseline' (tradespace, r = 6..15) and 'sigma20' (run with simulations,
    slope sigma 20 deg, r = 8..14).  Returns the two JSON file paths."""
    m = rovsim.load_mission("mars_viking1")
    m20 = rovsim.load_mission("mars_viking1", overrides=[("terrain.slope_sigma", "20 deg")])
    a = write_results(Path(root) / "baseline", m, range(6, 16))
    b = write_results(Path(root) / "sigma20", m20, range(8, 15), simulate=True, seed=1)
    return a, b


def write_optimizer_results(out: Path, teams=(11, 12, 30), starts: int = 2, seed: int = 0) -> Path:
    """``out/tradespace.json`` from the real optimizer (:func:`rovsim.optimize.design.optimize_teams`, few starts),
    each entry :meth:`TeamDesign.to_dict` as agreed.  r = 30 cannot fit the mass budget (30 x 20.4 kg of
    fixed payload, electronics and thermal mass > 453.6 kg), so it is an infeasible entry."""
    from rovsim.optimize import design
    from rovsim.io.jsonout import dumps

    mission = rovsim.load_mission("mars_viking1")
    res = design.optimize_teams(mission, teams, starts=starts, seed=seed)
    entries = [res[r].to_dict() for r in sorted(res)]
    feasible = [e for e in entries if e["feasible"]]
    doc = {"schema": "rovsim.tradespace/1", "rovsim_version": rovsim.__version__, "mission": mission.to_dict(),
           "options": {"starts": starts, "seed": seed},
           "teams": entries, "best_team": max(feasible, key=lambda e: e["ceslv_m_s"])["team"] if feasible else None}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "tradespace.json").write_text(dumps(doc, indent=1), encoding="utf-8")
    return out / "tradespace.json"


class _DataBlock(html.parser.HTMLParser):
    """Collects the embedded data script, every tag with its attributes, and script/style text."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.tags, self.data, self.code = [], [], []
        self._in = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append((tag, a))
        if tag == "script" and a.get("id") == "rovsim-explorer-data":
            self._in = "data"
        elif tag in ("script", "style"):
            self._in = "code"
            self.code.append("")

    def handle_endtag(self, tag):
        if tag in ("script", "style"):
            self._in = None

    def handle_data(self, text):
        if self._in == "data":
            self.data.append(text)
        elif self._in == "code":
            self.code[-1] += text


def parse_page(html_text: str) -> _DataBlock:
    p = _DataBlock()
    p.feed(html_text)
    p.close()
    return p


def embedded_data(html_text: str) -> dict:
    """The page's data block, read with the stdlib HTML parser."""
    return json.loads("".join(parse_page(html_text).data))


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return make_results_dirs(tmp_path_factory.mktemp("results"))


# ----------------------------------------------------------------------------
# The page's embedded data equals the results files
# ----------------------------------------------------------------------------
def test_embedded_data_equals_results_files(results):
    page = ex.build_page([p.parent for p in results])
    data = embedded_data(page.html)
    assert data["schema"] == ex.DATA_SCHEMA
    assert [r["label"] for r in data["runs"]] == ["baseline", "sigma20"]
    assert [r["kind"] for r in data["runs"]] == ["tradespace", "run"]
    for run, path in zip(data["runs"], results):
        truth = json.loads(path.read_text(encoding="utf-8"))
        assert run["data"] == truth  # exact: floats round-trip through JSON
        assert Path(run["path"]) == path
    # The fixtures really contain what the page must show: feasible and infeasible teams.
    teams = data["runs"][0]["data"]["teams"]
    assert any(t["feasible"] for t in teams) and any(not t["feasible"] for t in teams)
    assert all(t["blocking"] for t in teams if not t["feasible"])
    # The explorer's own reader gives the same block.
    assert ex.extract_page_data(page.html) == data


def test_fixture_reproduces_the_thesis_design_numbers(results):
    # Independent anchors for the fixture: r = 12 is the unscaled Table 4.3 design, so
    # v = 2(2h + L) = 2(2 * 5.678 + 16.89) in/s = 56.492 in/s = 1.43490 m/s (Table 4.3 by hand),
    # and its ESLV must satisfy Eq. (3.15), ESLV = v (1 - K_m) / (1 + K_c), with the K's it carries.
    run = json.loads(results[0].read_text())
    t12 = next(t for t in run["teams"] if t["team"] == 12)
    assert t12["nominal_velocity_m_s"] == pytest.approx(56.492 * 0.0254, rel=1e-12)
    expected = t12["nominal_velocity_m_s"] * (1 - t12["K_m"]["total"]) / (1 + t12["K_c"]["total"])
    assert t12["eslv_m_s"] == pytest.approx(expected, rel=1e-12)
    assert 0 < t12["K_m"]["total"] < 1  # a finite ESLV (Eq. 3.15 needs K_m < 1)
    assert t12["ceslv_m_s"] == pytest.approx(12 * t12["eslv_m_s"], rel=1e-12)  # Eq. (3.18)


def test_real_optimizer_output_is_embedded_verbatim(tmp_path):
    path = write_optimizer_results(tmp_path / "optimizer")
    truth = json.loads(path.read_text(encoding="utf-8"))
    assert [t["feasible"] for t in truth["teams"]] == [True, True, False]
    assert truth["teams"][2]["blocking"] == ["mass"] and truth["teams"][2]["design"] is None
    data = embedded_data(ex.build_page([path.parent]).html)
    assert data["runs"][0]["data"] == truth


def test_real_tradespace_output(tmp_path):
    # rovsim/tradespace.py is being written in parallel; this runs once it exists.
    ts = pytest.importorskip("rovsim.optimize.tradespace")
    mission = rovsim.load_mission("mars_viking1")
    result = ts.run_tradespace(mission, teams=[11, 12], starts=2, seed=0)
    result.write(tmp_path / "ts")
    files = [tmp_path / "ts" / n for n in ex.RESULT_FILES if (tmp_path / "ts" / n).exists()]
    assert files, "run_tradespace(...).write(dir) wrote neither run.json nor tradespace.json"
    truth = json.loads(files[0].read_text(encoding="utf-8"))
    data = embedded_data(ex.build_page([tmp_path / "ts"]).html)
    assert data["runs"][0]["data"] == truth
    assert sorted(t["team"] for t in truth["teams"]) == [11, 12]


def test_meta_names_follow_the_analytic_modules():
    from rovsim.model import eslv as es
    from rovsim.model import evaluation as ev
    from rovsim.model.robot import DESIGN_VARIABLES

    meta = ex.page_data([])["meta"]
    assert [c["key"] for c in meta["constraints"]] == list(ev.CONSTRAINTS)
    assert [v["key"] for v in meta["design_variables"]] == list(DESIGN_VARIABLES)
    assert {v["key"] for v in meta["design_variables"] if v["kind"] == "angle"} == {"theta_up", "theta_dn"}
    assert [c["key"] for c in meta["classes"]] == list(es.CLASSES)
    # Display factors: 1 deg = pi/180 rad, so slope_sigma's factor is 180/pi.
    assert meta["mission_units"]["terrain"]["slope_sigma"]["factor"] == pytest.approx(180 / np.pi, rel=1e-15)


def test_page_is_self_contained(results):
    page = ex.build_page([p.parent for p in results])
    p = parse_page(page.html)
    for tag, attrs in p.tags:
        assert tag not in ("link", "img", "iframe", "object", "embed", "base"), tag
        for key in ("src", "href", "data", "action", "poster"):
            if key in attrs:
                assert attrs[key].startswith("#"), f"<{tag} {key}={attrs[key]!r}> would load something"
    code = "".join(p.code)
    assert "fetch(" not in code and "XMLHttpRequest" not in code and "import(" not in code and "@import" not in code
    # The only URL in the page's code is the SVG namespace name, which is never fetched.
    urls = set(re.findall(r"https?://[^\s\"')]+", code))
    assert urls <= {"http://www.w3.org/2000/svg"}
    # Exactly two inline scripts (data + code) and one style: nothing else is pulled in.
    assert [t for t, _ in p.tags].count("script") == 2
    assert [t for t, _ in p.tags].count("style") == 1


def test_run_json_preferred_and_file_paths_accepted(tmp_path, results):
    m = rovsim.load_mission("mars_viking1")
    write_results(tmp_path / "both", m, [11, 12])
    run_path = write_results(tmp_path / "both", m, [11, 12], simulate=True)
    r = ex.load_results(tmp_path / "both")
    assert (r.path, r.kind) == (str(run_path), "run")
    f = ex.load_results(results[0])  # the JSON file itself
    assert (f.label, f.kind) == ("baseline", "tradespace")
    assert f.data == json.loads(results[0].read_text())


def test_duplicate_directory_names_get_distinct_labels(tmp_path):
    m = rovsim.load_mission("mars_viking1")
    a = write_results(tmp_path / "x" / "run", m, [12])
    b = write_results(tmp_path / "y" / "run", m, [11])
    page = ex.build_page([a.parent, b.parent])
    assert [r.label for r in page.runs] == ["run (1)", "run (2)"]


def test_minimal_and_nonfinite_results_are_read_tolerantly(tmp_path):
    # Only the required part: a team list.  NaN/Infinity (which Python's json writes) and
    # numbers that overflow a double become null.
    d = tmp_path / "minimal"
    d.mkdir()
    (d / "tradespace.json").write_text(
        '{"teams": [{"team": 3, "feasible": false, "design": null},'
        ' {"team": 4, "feasible": true, "ceslv_m_s": NaN, "margins": {"mass": -Infinity, "bump_force": 1e999}}]}'
    )
    page = ex.build_page([d])
    data = embedded_data(page.html)
    assert data["runs"][0]["data"] == {"teams": [{"team": 3, "feasible": False, "design": None},
                                                 {"team": 4, "feasible": True, "ceslv_m_s": None, "margins": {"mass": None, "bump_force": None}}]}
    assert "NaN" not in "".join(parse_page(page.html).data)


@pytest.mark.parametrize(
    "content, needle",
    [
        ("{not json", "not valid JSON (line 1"),
        ('{"schema": "rovsim.evaluation/1", "teams": []}', "schema 'rovsim.evaluation/1' is not a results schema; allowed: rovsim.tradespace/1, rovsim.run/1"),
        ('{"schema": "rovsim.tradespace/2", "teams": []}', "has a version this rovsim does not read"),
        ('{"teams": {"12": {}}}', "'teams' must be a list"),
        ('{"teams": [{"feasible": true}]}', "teams[0].team = None: must be an integer team size >= 1"),
        ('{"teams": [{"team": 2}, {"team": 2}]}', "teams[1].team = 2: team size given twice"),
        ('{"teams": [{"team": 2, "margins": [1, 2]}]}', "teams[0].margins must be an object or null"),
        ('[1, 2]', "the top level must be a JSON object"),
    ],
)
def test_bad_results_files_are_reported_clearly(tmp_path, capsys, content, needle):
    d = tmp_path / "bad"
    d.mkdir()
    (d / "tradespace.json").write_text(content)
    with pytest.raises(ex.ExploreError) as info:
        ex.load_results(d)
    msg = str(info.value)
    assert str(d / "tradespace.json") in msg and needle in msg
    # The CLI prints it without a traceback and exits 2.
    assert main(["explore", str(d), "--out", str(tmp_path / "p.html")]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert not (tmp_path / "p.html").exists()


def test_missing_paths_are_reported(tmp_path, capsys):
    assert main(["explore", str(tmp_path / "nope")]) == 2
    assert f"{tmp_path / 'nope'}: no such results directory or file" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "notes.txt").write_text("x")
    assert main(["explore", str(tmp_path / "empty")]) == 2
    err = capsys.readouterr().err
    assert "holds neither run.json nor tradespace.json" in err and "notes.txt" in err


# ----------------------------------------------------------------------------
# Embedding is safe for any text (labels, mission names, options)
# ----------------------------------------------------------------------------
_json_leaf = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                       st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=30))
_json = st.recursive(_json_leaf, lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=8), kids, max_size=4),
                     max_leaves=20)
_nasty = st.sampled_from(["</script>", "</SCRIPT >", "<!--", "<script>", "]]>", "\u2028", "\u2029", "&amp;", "{{ROVSIM_JS}}", "{{ROVSIM_DATA}}"])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(label=st.text(max_size=20) | _nasty, name=_nasty | st.text(max_size=20), options=_json)
def test_any_text_round_trips_through_the_page(label, name, options):
    # Invariant: whatever strings the results hold, the embedded block parses back to them
    # and cannot end the <script> element early or fill a template slot.
    run = ex.ResultsSet(label=label, path="p/tradespace.json", kind="tradespace",
                        data={"mission": {"name": name}, "options": options, "teams": [{"team": 1, "note": name}]})
    page = ex.build_page([run], title=name)
    p = parse_page(page.html)
    assert json.loads("".join(p.data))["runs"] == [run.to_dict()]
    assert [t for t, _ in p.tags].count("script") == 2
    # Every slot was filled from the assets, and nothing the data holds leaked into the code.
    assets = resources.files("rovsim.report").joinpath("explorer_assets")
    assert [c.strip() for c in p.code] == [assets.joinpath(n).read_text(encoding="utf-8").strip() for n in ("explorer.css", "explorer.js")]


# ----------------------------------------------------------------------------
# The command
# ----------------------------------------------------------------------------
def test_command_writes_the_page(tmp_path, results, capsys):
    out = tmp_path / "sub" / "explorer.html"
    rc = main(["explore", str(results[0].parent), str(results[1].parent), "--out", str(out),
               "--label", "Mars baseline", "--label", "sigma 20 deg", "--title", "Mars <study>"])
    assert rc == 0
    text = out.read_text(encoding="utf-8")
    data = embedded_data(text)
    assert [r["label"] for r in data["runs"]] == ["Mars baseline", "sigma 20 deg"]
    assert data["title"] == "Mars <study>" and "<title>Mars &lt;study&gt;</title>" in text
    assert "2 run(s)" in capsys.readouterr().out
    # One label per directory, or none.
    assert main(["explore", str(results[0].parent), str(results[1].parent), "--label", "A", "--out", str(out)]) == 2
    assert "--label given 1 time(s) for 2 results" in capsys.readouterr().err
    # --out naming a directory is refused.
    assert main(["explore", str(results[0].parent), "--out", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_server_is_localhost_only_and_serves_the_page(monkeypatch):
    page = ex.build_page([ex.ResultsSet("r", "r/tradespace.json", "tradespace", {"teams": []})]).html.encode()
    with pytest.raises(ex.ExploreError, match="not a loopback address"):
        ex.make_server(page, host="0.0.0.0")
    with pytest.raises(ex.ExploreError, match="--port 70000"):
        ex.make_server(page, port=70000)
    opened = []
    monkeypatch.setattr("webbrowser.open", lambda url: opened.append(url) or True)
    server = ex.make_server(page)
    host, port = server.server_address[:2]
    assert host == "127.0.0.1"
    lines = []
    th = threading.Thread(target=ex.serve, args=(server,), kwargs={"announce": lines.append}, daemon=True)
    th.start()
    try:
        url = f"http://127.0.0.1:{port}/"
        with urllib.request.urlopen(url, timeout=10) as resp:
            assert resp.status == 200 and resp.read() == page
            assert resp.headers["Content-Type"].startswith("text/html")
        with pytest.raises(urllib.error.HTTPError) as info:
            urllib.request.urlopen(url + "etc/passwd", timeout=10)
        assert info.value.code == 404
    finally:
        server.shutdown()
        th.join(10)
    assert opened == [url] and url in lines[0]


def test_command_serve_wires_the_page_to_a_localhost_server(tmp_path, results, monkeypatch):
    seen = {}

    def fake_serve(server, open_browser=True, announce=print):
        seen["addr"], seen["open"] = server.server_address[:2], open_browser
        server.server_close()
        return ""

    monkeypatch.setattr(ex, "serve", fake_serve)
    out = tmp_path / "e.html"
    assert main(["explore", str(results[0].parent), "--out", str(out), "--serve", "--no-browser"]) == 0
    assert seen["addr"][0] == "127.0.0.1" and seen["open"] is False
