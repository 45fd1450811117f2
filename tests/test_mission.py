"""Mission files: loading, unit-suffixed keys, overrides and every kind of bad input.

Each bad-input test starts from the canonical ``missions/mars_viking1.toml``
(read as raw TOML, never copied), breaks one thing, writes the result to a
temporary file and asserts that the single :class:`MissionError` names the file,
the field and the offending value.
"""

from __future__ import annotations

import copy
import math
import tomllib

import numpy as np
import pytest

from rovsim.io import units as u
from rovsim.io.mission import Mission, MissionError, load_mission, mission_from_dict, parse_override, parse_team_sizes


@pytest.fixture(scope="module")
def raw(mission_path):
    return tomllib.loads(mission_path.read_text(encoding="utf-8"))


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else ("-inf" if v == -math.inf else repr(v)))
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


def _dump(raw: dict) -> str:
    """A tiny TOML writer for the flat mission layout (top-level strings + tables)."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in raw.items() if not isinstance(v, dict)]
    for sec, tab in raw.items():
        if isinstance(tab, dict):
            lines.append(f"\n[{sec}]")
            lines += [f'"{k}" = {_toml_value(v)}' for k, v in tab.items()]
    return "\n".join(lines) + "\n"


def write(tmp_path, raw, name="m.toml"):
    p = tmp_path / name
    p.write_text(_dump(raw), encoding="utf-8")
    return p


def broken(tmp_path, raw, edit):
    r = copy.deepcopy(raw)
    edit(r)
    p = write(tmp_path, r)
    with pytest.raises(MissionError) as ei:
        load_mission(p)
    return p, ei.value


def assert_names(err, path, *parts):
    msg = str(err)
    assert str(path) in msg, msg
    for part in parts:
        assert part in msg, f"{part!r} not in:\n{msg}"


def test_round_trip_of_the_writer(tmp_path, raw, mission):
    # The helper's output loads to the same mission (guards the tests below).
    m = load_mission(write(tmp_path, copy.deepcopy(raw)))
    assert m.to_dict() | {"path": ""} == mission.to_dict() | {"path": ""}


def test_mission_is_frozen_and_si(mission):
    assert isinstance(mission, Mission)
    with pytest.raises(AttributeError):
        mission.name = "x"  # frozen
    # a few SI conversions, checked against the exact unit definitions
    assert mission.constants.gravity == pytest.approx(12.2 * 0.3048, rel=1e-15)
    assert mission.budget.mass_budget == pytest.approx(1000 * 0.45359237, rel=1e-15)
    assert mission.soil.friction_angle == pytest.approx(math.pi / 6, rel=1e-15)


def test_mission_file_encodes_section_4_1(mission):
    """Thesis §4.1: eight paths 45° apart from one start, 30 sites per path 400 m
    apart, the first 400 m out, two 10-minute core samples per site."""
    t = mission.tasks
    assert (t.n_paths, t.sites_per_path, t.samples_per_site) == (8, 30, 2)
    assert t.sample_time == pytest.approx(600.0)
    assert math.degrees(t.path_angle) == pytest.approx(45.0)
    pos = t.site_positions()
    assert pos.shape == (8, 30, 2)
    r = np.hypot(pos[..., 0] - t.start_x, pos[..., 1] - t.start_y)
    np.testing.assert_allclose(r, np.broadcast_to(400.0 * np.arange(1, 31), (8, 30)), rtol=1e-12)
    heads = np.degrees(np.arctan2(pos[:, 0, 1], pos[:, 0, 0])) % 360
    np.testing.assert_allclose(np.diff(heads), 45.0, atol=1e-9)
    assert t.total_sampling_time == pytest.approx(8 * 30 * 2 * 600.0)


# ----------------------------------------------------------------------------
# Unit-suffixed keys and overrides
# ----------------------------------------------------------------------------
def test_unit_suffixed_keys_load_the_same(tmp_path, raw, mission):
    """Every quantity of the file rewritten as ``<field>_<unit> = <number>``
    (``cohesion = "0.3 psi"`` -> ``cohesion_psi = 0.3``) loads to the same mission."""
    r = copy.deepcopy(raw)
    n_rewritten = 0
    for sec, table in r.items():
        if not isinstance(table, dict):
            continue
        for key, val in list(table.items()):
            if isinstance(val, str) and " " in val.strip():
                number, unit = val.split(None, 1)
                try:
                    x = float(number)
                except ValueError:
                    continue
                del table[key]
                table[f"{key}_{unit.replace(' ', '')}"] = x
                n_rewritten += 1
    assert n_rewritten >= 20  # most of the file (cohesion_psi, k_c_lbf/in^1.7, slope_sigma_deg, ...)
    assert "cohesion_psi" in r["soil"] and "k_c_lbf/in^1.7" in r["soil"]
    m = load_mission(write(tmp_path, r))
    for sec in ("soil", "terrain", "constants", "budget", "delays", "model", "tasks"):
        assert getattr(m, sec) == getattr(mission, sec), sec


def test_overrides_change_values(mission_path, mission):
    m = load_mission(mission_path, overrides=[("terrain.slope_sigma", "20 deg")])
    assert m.terrain.slope_sigma == pytest.approx(math.radians(20), rel=1e-15)
    assert m.overrides == (("terrain.slope_sigma", "20 deg"),)
    m2 = load_mission(mission_path, overrides=['terrain.slope_sigma="20 deg"', "model.bulldozing=true", "constants.wheel_slip=0.3"])
    assert m2.terrain.slope_sigma == m.terrain.slope_sigma
    assert m2.model.bulldozing is True and m2.constants.wheel_slip == 0.3
    # a suffixed override replaces the plain spelling in the file
    m3 = load_mission(mission_path, overrides=["soil.cohesion_psi=0.6"])
    assert m3.soil.cohesion == pytest.approx(2 * mission.soil.cohesion, rel=1e-14)
    # everything else untouched
    assert m.soil == mission.soil and m.constants == mission.constants


def test_parse_override_values():
    assert parse_override("a.b=0.8") == ("a.b", 0.8)
    assert parse_override("a.b = true") == ("a.b", True)
    assert parse_override('a.b="20 deg"') == ("a.b", "20 deg")
    assert parse_override("a.b=20 deg") == ("a.b", "20 deg")  # shell already stripped the quotes


def test_replace_takes_si(mission):
    m = mission.replace(**{"terrain.slope_sigma": 0.3, "model.cog_height": "clearance"})
    assert m.terrain.slope_sigma == 0.3 and m.model.cog_height == "clearance"
    assert mission.terrain.slope_sigma != 0.3  # original unchanged
    # a quantity may also carry its unit: 20 deg = pi/9 rad
    assert mission.replace(**{"terrain.slope_sigma": "20 deg"}).terrain.slope_sigma == pytest.approx(math.pi / 9, rel=1e-15)


def test_replace_validates_like_the_loader_and_reports_everything(mission):
    with pytest.raises(MissionError) as ei:
        mission.replace(**{"terrain.slope_sigma": -0.1, "model.cog_height": "top", "tasks.n_paths": 0,
                           "delays.t_star": 1.0, "constants.max_sinkage_ratio": 0.7})
    err = ei.value
    by_field = dict(err.problems)
    assert set(by_field) == {"terrain.slope_sigma", "model.cog_height", "tasks.n_paths", "delays.t_star", "constants.max_sinkage_ratio"}
    assert "-0.1" in by_field["terrain.slope_sigma"] and "> 0" in by_field["terrain.slope_sigma"]  # value and allowed range
    assert "'top'" in by_field["model.cog_height"] and "'axle', 'clearance'" in by_field["model.cog_height"]
    assert "0" in by_field["tasks.n_paths"] and ">= 1" in by_field["tasks.n_paths"]
    assert "t_star_bump, t_star_ditch" in by_field["delays.t_star"]  # the allowed fields
    assert "0.7" in by_field["constants.max_sinkage_ratio"] and "<= 0.5" in by_field["constants.max_sinkage_ratio"]
    assert str(err).startswith(f"{mission.path} (Mission.replace): 5 problem(s)")
    # a change that breaks the [[plans]] against the tasks is caught as the loader catches it
    from rovsim.io.mission import MISSIONS_DIR

    planned = load_mission(MISSIONS_DIR / "mars_viking1_explicit_plan.toml")
    # robot 1 of the 12-robot plan starts at path 1, site 0, which no longer exists
    with pytest.raises(MissionError, match=r"plans\[0\]\.robots\[1\]\[0\]: '1:0:2': path must be 0\.\.0"):
        planned.replace(**{"tasks.n_paths": 1})


def test_replace_takes_scenario_arrays_checked_elementwise(mission):
    """The optimizer evaluates many terrains at once with array-valued fields; each element is range-checked."""
    sig = np.array([0.2, 0.3, 0.4])
    m = mission.replace(**{"terrain.slope_sigma": sig})
    np.testing.assert_array_equal(m.terrain.slope_sigma, sig)
    with pytest.raises(MissionError) as ei:
        mission.replace(**{"terrain.slope_sigma": np.array([0.2, -0.1, 2.0]), "constants.wheel_slip": np.array([0.5, 1.5])})
    by_field = dict(ei.value.problems)
    assert "2 of 3 array values out of range (first -0.1 SI)" in by_field["terrain.slope_sigma"]  # -0.1 <= 0, 2.0 >= pi/2
    assert "1 of 2 array values out of range (first 1.5 SI)" in by_field["constants.wheel_slip"]  # slip must be < 1


def test_replace_and_set_record_their_changes(mission_path, mission):
    m = mission.replace(**{"terrain.slope_sigma": 0.3, "model.cog_height": mission.model.cog_height})
    # only what differs is recorded: field, old -> new, origin
    assert [(c.field, c.old, c.new, c.origin) for c in m.changes] == [("terrain.slope_sigma", mission.terrain.slope_sigma, 0.3, "api")]
    m2 = m.replace(origin="sensitivity study", **{"delays.t_star_bump": 0.25})
    assert [(c.field, c.origin) for c in m2.changes] == [("terrain.slope_sigma", "api"), ("delays.t_star_bump", "sensitivity study")]
    assert m2.to_dict()["changes"][1] == {"field": "delays.t_star_bump", "old": mission.delays.t_star_bump, "new": 0.25,
                                          "origin": "sensitivity study"}
    # --set: old is the file's value, new the overridden one (0.3 psi -> 0.6 psi = 2 x 2068.43 Pa)
    s = load_mission(mission_path, overrides=["soil.cohesion_psi=0.6"])
    (c,) = s.changes
    assert (c.field, c.origin) == ("soil.cohesion", "--set")
    assert (c.old, c.new) == pytest.approx((mission.soil.cohesion, 2 * mission.soil.cohesion), rel=1e-14)
    # the record is provenance, not value: equal values compare equal
    assert mission.replace(**{"terrain.slope_sigma": 0.3}).replace(**{"terrain.slope_sigma": mission.terrain.slope_sigma}) == mission


def test_team_sizes_parsing():
    assert parse_team_sizes("1-3,8") == (1, 2, 3, 8)
    assert parse_team_sizes([12, 8, 8]) == (8, 12)
    for bad in ("0-3", "5-2", "x", 2.5, ""):
        with pytest.raises(ValueError):
            parse_team_sizes(bad)


# ----------------------------------------------------------------------------
# One test per kind of bad input
# ----------------------------------------------------------------------------
def _set(section, key, value):
    return lambda r: r[section].update({key: value})


def _del(section, key=None):
    return (lambda r: r.pop(section)) if key is None else (lambda r: r[section].pop(key))


#: kind of bad input -> (edit of the raw file, strings the error must contain:
#: the field, the offending value where there is one, and what is allowed)
BAD_INPUTS = {
    "unknown key": (_set("soil", "cohesionn", "0.3 psi"), ["soil.cohesionn", "unknown key", "allowed"]),
    "unknown section": (lambda r: r.update({"soils": {"a": 1}}), ["soils", "unknown key or section"]),
    "missing key": (_del("constants", "gravity"), ["constants.gravity", "missing"]),
    "missing section": (_del("delays"), ["delays", "missing section"]),
    "wrong unit dimension": (_set("soil", "cohesion", "0.3 m"), ["soil.cohesion", "'0.3 m' is a length (m, cm, mm, km, in, ft), not a pressure (Pa, kPa, psi)"]),
    # k_c is in force/length^(n+1): with n changed, the file's lbf/in^1.7 no longer fits
    "k_c unit must follow n": (_set("soil", "n", 0.5), ["soil.k_c", "soil.k_phi", "dimension"]),
    "unknown unit": (_set("soil", "cohesion", "0.3 psu"), ["soil.cohesion", "'0.3 psu'", "unknown unit"]),
    "unitless number": (_set("soil", "cohesion", 0.3), ["soil.cohesion", "0.3", "no unit"]),
    "nan quantity": (_set("soil", "cohesion", "nan psi"), ["soil.cohesion", "'nan psi'", "out of range", "finite"]),
    "inf quantity": (_set("soil", "cohesion", "inf psi"), ["soil.cohesion", "'inf psi'", "out of range", "finite"]),
    "nan number": (_set("constants", "rolling_friction", float("nan")), ["constants.rolling_friction", "nan", "out of range"]),
    "negative density": (_set("constants", "chassis_density", "-0.1 lb/in^3"), ["constants.chassis_density", "'-0.1 lb/in^3'", "out of range", "> 0"]),
    "sigma zero": (_set("terrain", "slope_sigma", "0 deg"), ["terrain.slope_sigma", "'0 deg'", "> 0"]),
    "sigma negative": (_set("terrain", "slope_sigma", "-5 deg"), ["terrain.slope_sigma", "'-5 deg'", "> 0"]),
    "slip 0": (_set("constants", "wheel_slip", 0.0), ["constants.wheel_slip", "0.0", "> 0", "< 1"]),
    "slip 1": (_set("constants", "wheel_slip", 1.0), ["constants.wheel_slip", "1.0", "> 0", "< 1"]),
    "slip 1.5": (_set("constants", "wheel_slip", 1.5), ["constants.wheel_slip", "1.5", "> 0", "< 1"]),
    "negative rock density": (_set("terrain", "bump_L", "-1 1/m^2"), ["terrain.bump_L", "'-1 1/m^2'", ">= 0"]),
    "bad model choice": (_set("model", "cog_height", "middle"), ["model.cog_height", "'middle'", "'axle'", "'clearance'"]),
    "bad boolean": (_set("model", "bulldozing", "yes"), ["model.bulldozing", "'yes'", "true or false"]),
    "non-integer count": (_set("tasks", "n_paths", 8.5), ["tasks.n_paths", "8.5", "integer"]),
    "bad team sizes": (_set("budget", "team_sizes", "0-3"), ["budget.team_sizes", "'0-3'", ">= 1"]),
    "plain and suffixed key": (_set("soil", "cohesion_psi", 0.3), ["soil.cohesion", "given twice"]),
}


@pytest.mark.parametrize("kind", list(BAD_INPUTS))
def test_bad_input_is_named(tmp_path, raw, kind):
    edit, parts = BAD_INPUTS[kind]
    p, err = broken(tmp_path, raw, edit)
    assert_names(err, p, *parts)
    assert len(err.problems) == (2 if kind == "k_c unit must follow n" else 1), err.problems


@pytest.mark.parametrize(
    "key,part",
    [("terrain.nope", "unknown field"), ("nosection.x", "SECTION.FIELD"), ("slope_sigma", "SECTION.FIELD")],
)
def test_bad_set_key(mission_path, key, part):
    with pytest.raises(MissionError) as ei:
        load_mission(mission_path, overrides=[(key, "1 m")])
    assert_names(ei.value, mission_path, f"--set {key}", part)


def test_set_without_equals():
    with pytest.raises(MissionError, match="KEY=VALUE"):
        parse_override("terrain.slope_sigma")


def test_bad_set_value_is_validated(mission_path):
    with pytest.raises(MissionError) as ei:
        load_mission(mission_path, overrides=["terrain.slope_sigma=20"])
    assert_names(ei.value, mission_path, "terrain.slope_sigma", "no unit")


def test_all_problems_reported_in_one_error(tmp_path, raw):
    def edit(r):
        r["soil"]["cohesion"] = "0.3 m"
        r["terrain"]["slope_sigma"] = "0 deg"
        r["constants"]["wheel_slip"] = 2.0
        r["model"]["cog_height"] = "middle"
        r["delays"]["bogus"] = 1
        del r["tasks"]["site_spacing"]

    p, err = broken(tmp_path, raw, edit)
    fields = {f for f, _ in err.problems}
    expected = {"soil.cohesion", "terrain.slope_sigma", "constants.wheel_slip", "model.cog_height", "delays.bogus", "tasks.site_spacing"}
    assert expected <= fields
    assert len(err.problems) == len(expected)
    assert_names(err, p, f"{len(expected)} problem(s)", *expected)


def test_malformed_toml_and_missing_file(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[soil\ncohesion = ", encoding="utf-8")
    with pytest.raises(MissionError) as ei:
        load_mission(p)
    assert_names(ei.value, p, "not valid TOML")
    with pytest.raises(MissionError, match="no such mission file"):
        load_mission(tmp_path / "absent.toml")


def test_mission_path_that_is_a_directory(tmp_path):
    with pytest.raises(MissionError) as ei:
        load_mission(tmp_path)
    assert_names(ei.value, tmp_path, "is a directory", "mission TOML file")


def test_duplicate_key_is_named_with_its_lines(tmp_path, mission_path):
    text = mission_path.read_text(encoding="utf-8").splitlines()
    k = next(j for j, line in enumerate(text) if line.split("=")[0].strip() == "cohesion")  # inside [soil]
    text.insert(k + 1, 'cohesion = "1 kPa"')  # the same key again, on the next line
    p = tmp_path / "dup.toml"
    p.write_text("\n".join(text) + "\n", encoding="utf-8")
    with pytest.raises(MissionError) as ei:
        load_mission(p)
    # 1-based: the original at line k + 1, the copy at k + 2
    assert_names(ei.value, p, "soil.cohesion", "given twice", f"lines {k + 1} and {k + 2}")
    # a table declared twice
    q = tmp_path / "dup_table.toml"
    q.write_text(mission_path.read_text(encoding="utf-8") + "\n[delays]\nk_slope = 1.0\n", encoding="utf-8")
    with pytest.raises(MissionError) as ei:
        load_mission(q)
    assert_names(ei.value, q, "[delays]", "given twice")


def test_mission_by_name():
    assert load_mission("mars_viking1").name == "mars_viking1"


def test_from_dict_rejects_non_table():
    with pytest.raises(MissionError, match="top level"):
        mission_from_dict([1, 2])


def test_params_dict_is_complete(mission):
    d = mission.to_dict()
    assert {"k_slope", "t_star_bump", "t_star_ditch"} <= set(d["delays"])
    assert {"cog_height", "bulldozing", "grouser_surcharge", "solar_oversizing", "ditch_moment_c32"} <= set(d["model"])
    assert d["budget"]["team_sizes"] == list(mission.budget.team_sizes)
    # SI throughout: the gravity is in m/s^2, the sample time in s
    assert d["constants"]["gravity"] == pytest.approx(12.2 * u.FOOT)


def test_messages_name_dimensions_in_words_and_give_a_real_example(mission_path):
    # a bare number for a pressure: the message says what is wanted in words and shows a value with a real unit
    with pytest.raises(MissionError) as e:
        load_mission(mission_path, overrides=["soil.cohesion=0.3"])
    msg = str(e.value)
    assert "a pressure (Pa, kPa, psi)" in msg and '"0.3 psi"' in msg
    assert "<unit>" not in msg and "kg*m^-1*s^-2" not in msg


def test_an_unknown_set_section_is_reported_with_every_other_problem(mission_path):
    with pytest.raises(MissionError) as e:
        load_mission(mission_path, overrides=["soils.cohesion=0.3 psi", "terrain.slope_sigma=3 kg", "budget.nope=1"])
    fields = [f for f, _ in e.value.problems]
    # all three in one error: the unknown section, the unknown field and the wrong dimension
    assert "--set soils.cohesion" in fields and "--set budget.nope" in fields and "terrain.slope_sigma" in fields
    assert "is a mass (kg, g, lb), not an angle (deg, rad)" in str(e.value)
