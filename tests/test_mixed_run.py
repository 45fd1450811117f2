"""`rovsim run` on a mission with robot types, end to end (rovsim/study/mixed_run.py, rovsim/report/mixed_section.py).

A small mixed study is made once per module: the mixed Mars file narrowed to two radial paths of three sites
on sparse ground, corers 2..3 and scouts 0..1, the homogeneous team 3, and cheap search settings (the run's
:data:`rovsim.study.mixed_run.RUN_SEARCH` replaced for the module: the search is the costly part; the settings
do not change what is checked).  Once without and once with ``[reliability]`` (mars_viking1_failures.toml's,
rates raised so that 8 replicates of a ~1 h mission see failures).

Independent truths: the type count ranges and the shared mass budget recomputed from the designs
(``rovsim.evaluate`` of each type's design), the plan's stops against the types' capabilities, prediction (b)
recomputed by hand from the plan's waypoints (max_j D_j / v_j + S_j), the comparison's arithmetic, P(complete)
and its Wilson interval recomputed from the stored replicate CSVs, the summary's numbers formatted here from
the objects, and the same numbers from a 2-worker process pool.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import re

import numpy as np
import pytest

from rovsim.io.mission import load_mission
from rovsim.io.team_types import TASK_CAPABILITY
from rovsim.model.evaluation import evaluate
from rovsim.optimize.mixed import type_mission
from rovsim.planning.mixed import team_robot_types
from rovsim.planning.predict import predict
from rovsim.runtime.parallel import ExecutorOptions, executor_session
from rovsim.study import mixed_run
from rovsim.study.run import RunOptions, run_study

MIXED = load_mission("mars_viking1_mixed")
FAIL = load_mission("mars_viking1_failures")
CORER, SCOUT = MIXED.team_types
TYPES = (dataclasses.replace(CORER, count_min=2, count_max=3), dataclasses.replace(SCOUT, count_min=0, count_max=1))
# two 1.2-km paths of 3 sites on sparse ground (as tests/test_run_fidelity.py): every design gets through
SMALL = MIXED.replace(**{"tasks.n_paths": 2, "tasks.sites_per_path": 3, "terrain.bump_L": 0.05, "terrain.ditch_L": 0.05,
                         "terrain.slope_sigma": math.radians(10.0)}, team_types=TYPES, plans=())
# failure rates raised so that a ~1 h, 2.4 km mission of 3-4 robots loses robots in a few of 8 replicates
RELIABLE = SMALL.replace(reliability=FAIL.reliability,
                         **{"reliability.failure_rate_time": 0.1 / 3600.0, "reliability.failure_rate_distance": 2e-4,
                            "reliability.deadline": 4.0 * 3600.0})
SEARCH = {"starts": 1, "grid": 2, "refine": 0, "ladder": 2, "scout_segments": 2}
N = 8
OPTIONS = RunOptions(teams=(3,), replicates=N, segments=4, starts=4, seed=3, map_seconds=20.0)
SERIAL = ExecutorOptions(executor="serial", progress=False)
H = 3600.0


def _run(mission, out, options=OPTIONS):
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(mixed_run, "RUN_SEARCH", dict(SEARCH))
        res = run_study(mission, options, out=out, executor=SERIAL, progress=False)
    return res, out, json.loads((out / "run.json").read_text(encoding="utf-8")), (out / "summary.md").read_text()


@pytest.fixture(scope="module")
def plain(tmp_path_factory):
    return _run(SMALL, tmp_path_factory.mktemp("mixed") / "out")


@pytest.fixture(scope="module")
def reliable(tmp_path_factory):
    return _run(RELIABLE, tmp_path_factory.mktemp("mixedf") / "out", dataclasses.replace(OPTIONS, figures=False))


def _json_like(x):
    """What the strict JSON writer makes of a value (NaN and inf: null; tuples: lists)."""
    if isinstance(x, dict):
        return {str(k): _json_like(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_like(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def _section(text):
    assert "## Mixed teams" in text
    return text.split("## Mixed teams", 1)[1].split("\n## ", 1)[0]


def _row(section, first):
    rows = [ln for ln in section.splitlines() if ln.startswith(f"| {first} |")]
    assert rows, first
    return [c.strip() for c in rows[0].strip("|").split("|")]


def _hf(x):
    return f"{x / H:.3f}"


def _wilson(k, n, z=1.959963984540054):
    """Wilson score interval, written out (E. B. Wilson 1927)."""
    p = k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, c - h), min(1.0, c + h)


def _stored(out, label):
    with (out / "sim_mixed" / label / "replicates.csv").open() as fh:
        return list(csv.DictReader(fh))


# ----------------------------------------------------------------------------
def test_run_json_mixed_block_is_the_mixed_run(plain):
    res, out, doc, _ = plain
    mx = res.mixed
    assert mx is not None and [t.label for t in mx.teams] == ["best", "best_with_scout"]
    assert doc["mixed"] == _json_like(mx.to_dict())
    assert doc["mixed"]["settings"] == {"starts": 1, "grid": 2, "refine": 0, "ladder": 2, "near": mixed_run.NEAR,
                                        "scout_segments": 2}
    # every mixed team has its own map fidelity and scouting reading, with the segments actually used
    for t in mx.teams:
        assert t.fidelity is not None and t.fidelity.scouted["segments"] == 2
        assert set(t.fidelity.samples) == {n for n, k in t.counts_by_name().items() if k and n == "corer"}
    assert (out / "gantt_mixed_best_with_scout.png").is_file()


def test_compositions_respect_the_count_ranges_and_the_shared_budget(plain):
    res, *_ = plain
    mx = res.mixed
    B = SMALL.budget.mass_budget
    assert mx.around == 3
    for key, s in mx.searches.items():
        assert len(s.results) > 0
        for c in s.results:
            for t, n in zip(TYPES, c.counts):
                assert t.count_min <= n <= t.count_max
                if t.can(TASK_CAPABILITY):
                    assert abs(n - mx.around) <= mixed_run.NEAR
                elif key == "with_scout":
                    assert n >= 1
            if not c.feasible:
                continue
            # the masses recomputed by the model: each design on its type's mission (payload), one robot
            total = 0.0
            for td in c.designs:
                ev = evaluate(td.design.design, type_mission(SMALL, td.type, td.budget / td.count), 1)
                assert ev.masses["robot"] == pytest.approx(td.design.evaluation.masses["robot"], rel=1e-9)
                total += td.count * ev.masses["robot"]
            assert total <= B * (1 + 1e-6)
            assert sum(c.budgets) == pytest.approx(B, rel=1e-9)  # the shares split the whole budget
    assert mx.searches["all"].best.counts == mx.teams[0].composition.counts
    assert mx.teams[1].composition.counts[1] >= 1  # the best team with a scout has one


def test_plans_give_no_stop_to_a_robot_that_cannot_core_and_b_is_recomputed(plain):
    res, *_ = plain
    kinds = {t.name: t for t in TYPES}
    sites = SMALL.tasks.n_paths * SMALL.tasks.sites_per_path
    for t in res.mixed.teams:
        c, plan = t.composition, t.plan
        assert plan.robot_types == tuple(k.name for k in team_robot_types(SMALL, c.counts))
        assert len(t.designs) == plan.team == c.team
        taken = {}
        for j, rp in enumerate(plan.robots):
            if not kinds[plan.robot_types[j]].can(TASK_CAPABILITY):
                assert rp.stops == ()
            for s in rp.stops:
                taken[s.site.key] = taken.get(s.site.key, 0) + s.samples
        assert len(taken) == sites and all(v == SMALL.tasks.samples_per_site for v in taken.values())
        v = c.eslv
        # (b) by hand: max_j (driven distance along the waypoints / v_j + sampling time)
        fin = [float(np.sum(np.hypot(*np.diff(rp.waypoints(), axis=0).T))) / v[j] + sum(s.sampling_time for s in rp.stops)
               for j, rp in enumerate(plan.robots)]
        assert c.time == pytest.approx(max(fin), rel=1e-9)
        assert c.time == pytest.approx(predict(plan, v).plan.time, rel=1e-12)


def test_comparison_arithmetic(plain):
    res, *_ = plain
    mx = res.mixed
    r0 = mx.homogeneous["team"]
    assert r0 == res.headline_team and mx.homogeneous["source"] == "map fidelity"
    f0 = res.fidelity[r0]
    assert mx.homogeneous["mean_s"] == f0.mean
    assert set(mx.comparison) >= {"best", "best_with_scout"}
    for t in mx.teams:
        c = mx.comparison[t.label]
        assert c["regime"] == "map fidelity"
        assert c["mean_s"] == t.fidelity.mean and c["homogeneous_mean_s"] == f0.mean
        assert c["difference_s"] == pytest.approx(t.fidelity.mean - f0.mean, rel=1e-12, abs=1e-9)
        assert c["relative"] == pytest.approx((t.fidelity.mean - f0.mean) / f0.mean, rel=1e-12, abs=1e-15)
        h = math.hypot((t.fidelity.ci95[1] - t.fidelity.ci95[0]) / 2, (f0.ci95[1] - f0.ci95[0]) / 2)
        assert c["difference_ci95_s"] == pytest.approx([c["difference_s"] - h, c["difference_s"] + h], rel=1e-12)
        sc, s0 = t.fidelity.scouted, mx.homogeneous["sensing_no_scout"]
        k = t.label + "_scouting"
        if math.isfinite(sc["mean_s"]) and s0["mean_s"] is not None and math.isfinite(s0["mean_s"]):
            assert mx.comparison[k]["difference_s"] == pytest.approx(sc["mean_s"] - s0["mean_s"], rel=1e-12, abs=1e-9)
        else:
            assert k not in mx.comparison


def test_summary_section_agrees_with_the_mixed_run(plain):
    res, _, _, text = plain
    mx = res.mixed
    sec = _section(text)
    assert "1 start," in sec and "share grid 2, refine 0, ladder 2" in sec
    assert f"within {mixed_run.NEAR} of the homogeneous team 3" in sec
    assert "2 segments per sample" in sec
    for t in mx.teams:
        cells = _row(sec, t.label.replace("_", " "))
        st, f, sc = t.stats, t.fidelity, t.fidelity.scouted
        assert cells[1] == " + ".join(f"{n} {k}" for k, n in t.counts_by_name().items() if n)
        assert cells[2] == _hf(t.composition.time)
        assert cells[3] == f"{_hf(st.mean)} ({_hf(st.ci95_low)}–{_hf(st.ci95_high)})"
        assert cells[4] == f"{_hf(f.mean)} ({_hf(f.ci95[0])}–{_hf(f.ci95[1])})"
        assert cells[5] == f"{_hf(sc['mean_s'])} ({_hf(sc['ci95_s'][0])}–{_hf(sc['ci95_s'][1])})"
        c = mx.comparison[t.label]
        line = (f"- {t.label.replace('_', ' ')}, in map fidelity: {_hf(c['mean_s'])} h against "
                f"{_hf(c['homogeneous_mean_s'])} h for the homogeneous team ({c['difference_s'] / H:+.3f} h")
        assert line in sec
        assert f"{100 * c['relative']:+.1f} %)" in sec
        # the scouts' worth and the scout-aware plan, from the scouting reading
        idle = sc["scouts_idle"]
        if t.counts_by_name().get("scout"):
            assert sc["route"] == "lead"
            g = idle["mean_s"] - sc["mean_s"]
            assert idle["scouting_gain_s"] == pytest.approx(g, rel=1e-12)
            assert (f"- {t.label.replace('_', ' ')}: scouts on the 'lead' route; with them idle {_hf(idle['mean_s'])} "
                    f"({_hf(idle['ci95_s'][0])}–{_hf(idle['ci95_s'][1])}) h, so their maps are worth {g / 60:+.1f} min") in sec
            aw = sc["scout_aware"]
            assert (f"scout-aware plan (the led corer(s) {aw['led']} planned at full-knowledge speed, the others at "
                    f"κ = {aw['knowledge_factor']:.3f} × theirs): {_hf(aw['mean_s'])}") in sec
        else:
            assert idle is None and "scout_aware" not in sc
    home = _row(sec, "homogeneous (headline)")
    tr = res.teams[3]
    assert home[1] == "3" and home[2] == _hf(tr.predictions.plan.time)
    assert home[4].startswith(_hf(res.fidelity[3].mean))
    assert not re.search(r"\bnan\b|\binf\b", sec, re.IGNORECASE)


def test_reliability_in_the_run_mode_and_in_map_fidelity_with_failures(reliable):
    res, out, doc, text = reliable
    mx = res.mixed
    sec = _section(text)
    assert "P(complete)" in sec
    n_incomplete = 0
    for t, e in zip(mx.teams, doc["mixed"]["teams"]):
        rows = _stored(out, t.label)
        assert len(rows) == N
        done = [int(x["status_code"]) == 0 for x in rows]
        k = sum(done)
        n_incomplete += N - k
        # the run's mode, from the stored CSV
        rel = t.reliability
        assert rel is not None and rel.n == N and rel.p_complete == k / N
        assert e["reliability"]["p_complete"] == k / N
        assert e["reliability"]["p_complete_ci95"] == pytest.approx(list(_wilson(k, N)), abs=1e-12)
        tt = np.array([float(x["mission_time_s"]) for x in rows])
        assert np.all(np.isnan(tt[~np.array(done)]))  # an incomplete replicate has no time: never 0 or inf
        assert t.stats.n_failed == N - k and e["simulation"]["n_unfinished"] == N - k
        if k:
            assert t.stats.mean == pytest.approx(tt[np.array(done)].mean(), rel=1e-12)
        # map fidelity with failures
        ff = t.fidelity.failures
        assert ff is not None and ff.n == N
        kf = round(ff.p_complete * N)
        assert e["map_fidelity"]["failures"]["p_complete"] == ff.p_complete
        assert e["map_fidelity"]["p_complete_ci95"] == pytest.approx(list(_wilson(kf, N)), abs=1e-12)
        # its time CI is Student t over the completed missions with failures, as the homogeneous teams'
        fr = t.fidelity.failure_records
        done_f = np.array([r.time_or_nan for r in fr], float)
        done_f = done_f[np.isfinite(done_f)]
        assert len(fr) == N
        if done_f.size >= 2:
            from scipy import stats

            half = stats.t.ppf(0.975, done_f.size - 1) * done_f.std(ddof=1) / np.sqrt(done_f.size)
            assert t.fidelity.ci95 == pytest.approx((done_f.mean() - half, done_f.mean() + half), rel=1e-9)
        # the summary's reliability row: P(complete) (CI) and the completed mean, in both regimes
        cells = _row(sec.split("With failures", 1)[1], t.label.replace("_", " "))
        lo, hi = _wilson(k, N)
        assert cells[2] == f"{k / N:.3f} ({lo:.3f}–{hi:.3f})"
        assert cells[3] == (_hf(rel.time_mean) if k else "–")
        lo, hi = _wilson(kf, N)
        assert cells[4] == f"{ff.p_complete:.3f} ({lo:.3f}–{hi:.3f})"
        assert cells[5] == (_hf(ff.time_mean) if kf else "–")
        if k < N:
            assert f"- {t.label.replace('_', ' ')}: {N - k} of {N} thesis-mode replicates did not finish" in sec
        # the comparison with failures carries both P(complete)
        c = mx.comparison[t.label]
        assert c["p_complete"] == ff.p_complete and c["homogeneous_p_complete"] == res.fidelity[3].p_complete
    assert n_incomplete > 0  # the rates make failures happen: the incomplete branch is exercised
    assert "NaN" not in (out / "run.json").read_text() and "Infinity" not in (out / "run.json").read_text()
    assert not re.search(r"\bnan\b|\binf\b", sec, re.IGNORECASE)


def _numbers(d):
    """The mixed block without wall times (which differ between runs)."""
    if isinstance(d, dict):
        return {k: _numbers(v) for k, v in d.items() if k not in ("seconds", "wall_s", "store")}
    if isinstance(d, list):
        return [_numbers(v) for v in d]
    return d


def test_same_seed_same_mixed_numbers_serial_and_on_a_two_worker_pool(reliable):
    res, *_ = reliable
    pool = ExecutorOptions(executor="process", workers=2, progress=False)
    with executor_session(pool) as ex:
        again = mixed_run.run_mixed(res.mission, dataclasses.replace(res, mixed=None), res.options, executor=ex,
                                    search=SEARCH)
    assert _numbers(_json_like(again.to_dict())) == _numbers(_json_like(res.mixed.to_dict()))


def test_a_mission_without_types_has_no_mixed_block(tmp_path):
    out = tmp_path / "out"
    res = run_study(SMALL.replace(team_types=()), RunOptions(teams=(3,), replicates=4, segments=0, starts=2, seed=3,
                                                             figures=False),
                    out=out, executor=SERIAL, progress=False)
    assert res.mixed is None
    assert "mixed" not in json.loads((out / "run.json").read_text())
    assert "## Mixed teams" not in (out / "summary.md").read_text()
    assert not (out / "sim_mixed").exists()


def test_an_unfinished_scouting_reading_names_the_segments_that_did_not_finish():
    from types import SimpleNamespace

    from rovsim.report.mixed_section import _scouting_lines

    sc = {"sensing_radius_m": 3.0, "result": {"p_finished": 0.0, "n_missions": 1000}, "mean_s": float("nan"),
          "ci95_s": [float("nan")] * 2, "route": "lead", "scouts_idle": None,
          "segment_counts": {"corer": {"full": {"ok": 12, "blocked": 0, "unresolved": 0},
                                       "sensing": {"ok": 11, "blocked": 0, "unresolved": 1}},
                             "scout": {"full": {"ok": 12, "blocked": 0, "unresolved": 0},
                                       "sensing": {"ok": 12, "blocked": 0, "unresolved": 0}}}}
    team = SimpleNamespace(label="best_with_scout", fidelity=SimpleNamespace(scouted=sc))
    mx = SimpleNamespace(teams=(team,), homogeneous={"team": 12, "sensing_no_scout": None},
                         settings={"scout_segments": 12})
    lines = _scouting_lines(mx)
    assert ("- best with scout, scouting regime: 0.000 of 1000 composed missions finished, so it has no completion "
            "time (segments that did not finish: corer's sensing sample 0 blocked and 1 unresolved of 12).") in lines
