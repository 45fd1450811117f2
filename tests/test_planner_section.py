"""The mission's optional ``[planner]`` section: loading with units, validation, ``--set``, the store hash,
``PlannerOptions.from_mission`` and the command-line options that override it (``rovsim traverse``, ``rovsim run``).

The CLI tests check the objects built (PlannerOptions, RunOptions, the mission and MissionParams), never a run.
"""

from __future__ import annotations

import dataclasses

import pytest

from rovsim.cli import build_parser
from rovsim.errors import RovsimError
from rovsim.io.mission import MISSIONS_DIR, MissionError, Planner, load_mission
from rovsim.planning.plan import make_plan
from rovsim.runtime.store import content_hash, mission_content
from rovsim.sim.map.path_planner import PlannerOptions
from rovsim.sim.mission.executor import MissionParams
from rovsim.study.options import RunError, RunOptions

#: content_hash(load_mission(f)) of the four shipped missions before the section existed (they have none)
SHIPPED_HASHES = {
    "mars_pathfinder": "6ac321dada73cbbaddf887687584ea688cccba977cc021e42abc6b8575cc8ff3",
    "mars_viking1": "508095f6194a99f7cee4fe4d92177412acc67e83be089789cab88dc776386d22",
    "mars_viking1_explicit_plan": "0a7f00c9b9076bbd9423f912c11cfcf1d57514e155ff19e9d55a38925b595f74",
    "mars_viking1_failures": "7d454fc1f10c9bd3987e26937b888d0d087cd8508972ca011c0eac5bfec155f4",
}
SECTION_FIELDS = ("corridor", "max_corridor", "on_blocked", "resolution", "min_resolution", "site_radius", "site_radius_max")


def _with_section(tmp_path, mission_path, body: str):
    """The canonical mission file with a ``[planner]`` table appended."""
    p = tmp_path / "m.toml"
    p.write_text(mission_path.read_text(encoding="utf-8") + "\n[planner]\n" + body + "\n", encoding="utf-8")
    return p


def _problems(exc) -> dict:
    return dict(exc.value.problems)


# ----------------------------------------------------------------------------
# The section in mission files
# ----------------------------------------------------------------------------
def test_defaults_equal_the_planner_defaults(mission):
    assert mission.planner == Planner()
    opts = PlannerOptions()
    for name in SECTION_FIELDS:
        assert getattr(mission.planner, name) == getattr(opts, name), name
    assert PlannerOptions.from_mission(mission) == PlannerOptions()


def test_section_loads_with_units(tmp_path, mission_path):
    p = _with_section(tmp_path, mission_path, 'corridor = "0.04 km"\nmax_corridor_ft = 400\non_blocked = "fail"\n'
                                              'resolution = "6 cm"\nmin_resolution_mm = 10\nsite_radius = "3 m"\n'
                                              'site_radius_max = "12 m"')
    pl = load_mission(p).planner
    assert pl == Planner(corridor=40.0, max_corridor=pytest.approx(121.92), on_blocked="fail", resolution=pytest.approx(0.06),
                         min_resolution=pytest.approx(0.01), site_radius=3.0, site_radius_max=12.0)
    opts = PlannerOptions.from_mission(load_mission(p))
    assert (opts.corridor, opts.on_blocked, opts.resolution, opts.site_radius_max) == (40.0, "fail", pytest.approx(0.06), 12.0)
    assert opts.window == PlannerOptions().window  # fields the section does not hold keep their defaults


def test_partial_section_keeps_other_defaults(tmp_path, mission_path):
    pl = load_mission(_with_section(tmp_path, mission_path, 'corridor = "30 m"')).planner
    assert pl == dataclasses.replace(Planner(), corridor=30.0)
    assert pl.resolution is None and pl.min_resolution is None


def test_bad_values_are_reported_together(tmp_path, mission_path):
    p = _with_section(tmp_path, mission_path, 'corridor = "-3 m"\nmax_corridor = 50\non_blocked = "retry"\n'
                                              'resolution = "2 s"\nsite_radius = "0 m"\ncorridr = "3 m"')
    with pytest.raises(MissionError) as exc:
        load_mission(p)
    got = _problems(exc)
    assert set(got) >= {"planner.corridor", "planner.max_corridor", "planner.on_blocked", "planner.resolution",
                        "planner.site_radius", "planner.corridr"}
    assert "'-3 m'" in got["planner.corridor"] and "> 0" in got["planner.corridor"]
    assert "no unit" in got["planner.max_corridor"]
    assert "'widen', 'fail'" in got["planner.on_blocked"]
    assert "'2 s'" in got["planner.resolution"]
    assert "corridor" in got["planner.corridr"]  # the allowed names are listed
    assert str(p) in str(exc.value)


def test_cross_field_checks(tmp_path, mission_path):
    p = _with_section(tmp_path, mission_path, 'corridor = "50 m"\nmax_corridor = "40 m"\nresolution = "5 cm"\n'
                                              'min_resolution = "6 cm"')
    with pytest.raises(MissionError) as exc:
        load_mission(p)
    got = _problems(exc)
    assert "40 m" in got["planner.max_corridor"] and "planner.corridor = 50 m" in got["planner.max_corridor"]
    assert "planner.resolution" in got["planner.min_resolution"]
    # equal is fine, and a min_resolution alone is not compared with the (design-dependent) default grid
    ok = _with_section(tmp_path, mission_path, 'corridor = "50 m"\nmax_corridor = "50 m"\nmin_resolution = "6 cm"')
    assert load_mission(ok).planner.max_corridor == 50.0


def test_set_overrides(mission_path):
    m = load_mission(mission_path, overrides=['planner.corridor="50 m"', "planner.on_blocked=fail", "planner.resolution_cm=5"])
    assert (m.planner.corridor, m.planner.on_blocked, m.planner.resolution) == (50.0, "fail", pytest.approx(0.05))
    assert {c.field: (c.old, c.new, c.origin) for c in m.changes} == {
        "planner.corridor": (25.0, 50.0, "--set"), "planner.on_blocked": ("widen", "fail", "--set"),
        "planner.resolution": (None, pytest.approx(0.05), "--set")}
    with pytest.raises(MissionError) as exc:
        load_mission(mission_path, overrides=['planner.corridor="200 m"', "planner.windw=3"])
    got = _problems(exc)
    assert "planner.max_corridor" in got and "--set planner.windw" in got


def test_replace_round_trip(mission):
    m = mission.replace(**{"planner.corridor": 40.0, "planner.resolution": "4 cm"})
    assert (m.planner.corridor, m.planner.resolution) == (40.0, pytest.approx(0.04))
    back = m.replace(**{"planner.resolution": None, "planner.corridor": 25.0})
    assert back.planner == Planner() and back == mission
    assert mission.replace(planner=Planner(on_blocked="fail")).planner.on_blocked == "fail"
    with pytest.raises(MissionError) as exc:
        mission.replace(**{"planner.max_corridor": 10.0})
    assert "planner.max_corridor" in _problems(exc)


# ----------------------------------------------------------------------------
# The results store's hash
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(SHIPPED_HASHES))
def test_shipped_missions_hash_as_before(name):
    m = load_mission(MISSIONS_DIR / f"{name}.toml")
    assert "planner" not in m.to_dict()
    assert content_hash(m) == SHIPPED_HASHES[name]


def test_default_section_hashes_like_none_and_a_changed_one_differs(tmp_path, mission_path, mission):
    written = load_mission(_with_section(tmp_path, mission_path, 'corridor = "25 m"\non_blocked = "widen"'))
    assert content_hash(written) == content_hash(mission) == SHIPPED_HASHES["mars_viking1"]
    changed = load_mission(mission_path, overrides=['planner.corridor="30 m"'])
    assert content_hash(changed) != content_hash(mission)
    d = mission_content(changed)["planner"]
    assert d == {"corridor": 30.0, "max_corridor": 100.0, "on_blocked": "widen", "resolution": None, "min_resolution": None,
                 "site_radius": 2.0, "site_radius_max": 8.0}


# ----------------------------------------------------------------------------
# PlannerOptions.from_mission and MissionParams
# ----------------------------------------------------------------------------
def test_from_mission_overrides_and_checks(mission):
    m = mission.replace(**{"planner.corridor": 40.0})
    assert PlannerOptions.from_mission(m, sensing_radius=3.0) == PlannerOptions(corridor=40.0, sensing_radius=3.0)
    assert PlannerOptions.from_mission(m, corridor=60.0).corridor == 60.0
    with pytest.raises(RovsimError, match="corridr"):
        PlannerOptions.from_mission(m, corridr=1.0)
    with pytest.raises(RovsimError, match="max_corridor"):
        PlannerOptions.from_mission(m, corridor=500.0)


def test_mission_params_use_the_section_unless_planner_given(mission, table43):
    m = mission.replace(**{"planner.corridor": 40.0, "planner.on_blocked": "fail"})
    plan = make_plan(m, 2, 0.7, "natural")
    p = MissionParams(plan, table43, m, mode="map")
    assert p.planner is None  # the field is unchanged (it is part of the results store's parameters)
    assert p.planner_options == PlannerOptions(corridor=40.0, on_blocked="fail")
    given = PlannerOptions(corridor=10.0, max_corridor=10.0)
    assert MissionParams(plan, table43, m, mode="map", planner=given).planner_options is given
    assert MissionParams(plan, table43, mission, mode="map").planner_options == PlannerOptions()


# ----------------------------------------------------------------------------
# Command line
# ----------------------------------------------------------------------------
def _traverse_args(*extra):
    return build_parser().parse_args(["traverse", "mars_viking1", "--design", "thesis-table-4.3", "--mode", "map", *extra])


def test_traverse_flags_override_the_section():
    from rovsim.cli.traverse import planner_options_from_args

    m = load_mission("mars_viking1", overrides=['planner.corridor="30 m"', 'planner.site_radius="3 m"'])
    assert planner_options_from_args(_traverse_args(), m) == PlannerOptions(corridor=30.0, site_radius=3.0)
    args = _traverse_args("--corridor", "0.05km", "--max-corridor", "200m", "--on-blocked", "fail",
                          "--knowledge", "sensing", "--sensing-radius", "4m")
    assert planner_options_from_args(args, m) == PlannerOptions(corridor=50.0, max_corridor=200.0, on_blocked="fail",
                                                                site_radius=3.0, sensing_radius=4.0)
    with pytest.raises(RovsimError, match="--corridor 150.0"):
        planner_options_from_args(_traverse_args("--corridor", "150m"), m)


@pytest.mark.parametrize("flag", [["--corridor", "25"], ["--max-corridor", "-3m"], ["--on-blocked", "retry"]])
def test_bad_flags_are_refused_by_the_parser(flag, capsys):
    with pytest.raises(SystemExit):
        _traverse_args(*flag)
    with pytest.raises(SystemExit):
        build_parser().parse_args(["run", "mars_viking1", *flag])
    assert flag[0] in capsys.readouterr().err


def test_run_flags_reach_mission_params(table43, monkeypatch):
    from rovsim.cli.run import run_setup
    from rovsim.runtime import parallel
    from rovsim.study.simulate import simulate_plan

    args = build_parser().parse_args(["run", "mars_viking1", "--mode", "map", "--corridor", "40m", "--max-corridor", "0.2km",
                                      "--on-blocked", "fail"])
    mission, options = run_setup(args)
    assert (options.corridor, options.max_corridor, options.on_blocked) == (40.0, 200.0, "fail")
    assert mission.planner == dataclasses.replace(Planner(), corridor=40.0, max_corridor=200.0, on_blocked="fail")
    assert {c.field for c in mission.changes} == {"planner.corridor", "planner.max_corridor", "planner.on_blocked"}
    assert options.to_dict()["corridor_m"] == 40.0
    # the MissionParams simulate_plan hands to the parallel layer (captured, not run)
    seen = {}

    def fake_run_replicates(work, params, seed, n, **kw):
        seen["params"] = params
        return []

    monkeypatch.setattr(parallel, "run_replicates", fake_run_replicates)
    plan = make_plan(mission, 2, 0.7, "natural")
    simulate_plan(mission, table43, plan, replicates=1, seed=0, mode="map", progress=False)
    assert seen["params"].planner_options == PlannerOptions(corridor=40.0, max_corridor=200.0, on_blocked="fail")


def test_run_without_flags_keeps_the_mission():
    from rovsim.cli.run import run_setup

    mission, options = run_setup(build_parser().parse_args(["run", "mars_viking1"]))
    assert mission.planner == Planner() and mission.changes == () and "corridor_m" not in options.to_dict()
    assert content_hash(mission) == SHIPPED_HASHES["mars_viking1"]


def test_run_options_are_checked_naming_the_option():
    from rovsim.cli.run import run_setup

    with pytest.raises(RunError, match=r"--max-corridor 30.0 is not allowed: it must be >= --corridor 50.0"):
        run_setup(build_parser().parse_args(["run", "mars_viking1", "--corridor", "50m", "--max-corridor", "30m"]))
    with pytest.raises(RunError, match=r"--corridor 150.0 .*planner.max_corridor"):
        run_setup(build_parser().parse_args(["run", "mars_viking1", "--corridor", "150m"]))
    for kw, word in [(dict(corridor=0.0), "corridor=0.0"), (dict(max_corridor=float("inf")), "max_corridor=inf"),
                     (dict(on_blocked="retry"), "on_blocked='retry'"), (dict(corridor=True), "corridor=True")]:
        with pytest.raises(RunError, match=word.replace("(", r"\(")):
            RunOptions(**kw)
    assert RunOptions(corridor=30.0).planner_changes() == {"planner.corridor": 30.0}


def test_mission_file_section_matches_readme():
    """The README's "Mission files" bullet names the section and its fields."""
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    assert "[planner]" in readme
    for name in SECTION_FIELDS:
        assert name in readme, name
