"""Robot types in the mission file (``[[team.types]]``, rovsim.io.team_types; docs/mixed-teams.md).

Truths: the store hash and every field value of each shipped mission as computed before types existed
(tests/data/mission_hashes.json, made at b7cb78a by tests/data/make_mission_hashes.py); hand-written files with
known answers (units converted by hand: 30 lb = 30 x 0.45359237 kg); and the error of every bad field.
"""

from __future__ import annotations

import copy
import json
import sys
import tomllib
from pathlib import Path

import pytest

from rovsim.io.loader import MISSIONS_DIR, load_mission, mission_from_dict
from rovsim.io.mission_error import MissionError
from rovsim.io.team_types import RobotType
from rovsim.runtime.store import content_hash, mission_content

DATA = Path(__file__).resolve().parent / "data"
sys.path.insert(0, str(DATA))
import make_mission_hashes  # noqa: E402  (tests/data, the script that made the golden hashes)

MARS_RAW = tomllib.loads((MISSIONS_DIR / "mars_viking1.toml").read_text(encoding="utf-8"))
LB = 0.45359237  # kg, exact by definition

CORER = {"name": "corer", "payload_mass": "30 lb", "capabilities": ["core"], "count": "2..5"}
SCOUT = {"name": "scout", "payload_mass": "5 kg", "capabilities": ["scout"], "count": 1}


def with_types(*types, plans=None):
    raw = copy.deepcopy(MARS_RAW)
    raw["team"] = {"types": [dict(t) for t in types]}
    if plans is not None:
        raw["plans"] = plans
    return raw


def problems_of(raw) -> list:
    with pytest.raises(MissionError) as exc:
        mission_from_dict(raw, source="t.toml")
    return exc.value.problems


# ----------------------------------------------------------------------------
# A mission without types is exactly what it was
# ----------------------------------------------------------------------------
GOLDEN = json.loads((DATA / "mission_hashes.json").read_text(encoding="utf-8"))


@pytest.mark.parametrize("fname", sorted(GOLDEN["missions"]))
def test_missions_without_types_are_unchanged(fname):
    m = load_mission(MISSIONS_DIR / fname)
    want = GOLDEN["missions"][fname]
    assert m.team_types == () and m.plan_types == ()
    assert content_hash(m) == want["content_hash"]  # the results store's hash: old result directories resume
    assert make_mission_hashes.fields_hash(m, GOLDEN["fields"]) == want["fields_sha256"]  # every value as before
    assert "team" not in mission_content(m) and "team_types" not in m.to_dict()
    assert all("types" not in p for p in m.to_dict()["plans"])


def test_every_shipped_mission_without_types_was_hashed():
    # A new homogeneous mission file must be added to the golden data (re-run the script at a pre-change commit).
    shipped = {p.name for p in MISSIONS_DIR.glob("*.toml") if not load_mission(p).team_types}
    assert shipped == set(GOLDEN["missions"])


# ----------------------------------------------------------------------------
# Parsing
# ----------------------------------------------------------------------------
def test_types_are_read_in_file_order_with_si_payloads_and_counts():
    m = mission_from_dict(with_types(CORER, SCOUT, {"name": "big", "payload_mass_lb": 10, "capabilities": ["core", "scout"], "count": "0..0"}))
    corer, scout, big = m.team_types
    assert corer == RobotType("corer", 30 * LB, ("core",), 2, 5)
    assert scout == RobotType("scout", 5.0, ("scout",), 1, 1) and scout.fixed and list(scout.counts) == [1]
    assert big.payload_mass == pytest.approx(10 * LB, rel=1e-15) and big.count_text == "0"
    assert list(corer.counts) == [2, 3, 4, 5] and corer.count_text == "2..5" and not corer.fixed
    assert corer.can("core") and not scout.can("core")
    # the homogeneous sections are untouched: constants.payload_mass stays the file's
    assert m.constants.payload_mass == pytest.approx(30 * LB, rel=1e-15)


def test_types_change_the_store_hash_and_are_written_by_to_dict():
    plain = mission_from_dict(copy.deepcopy(MARS_RAW))
    mixed = mission_from_dict(with_types(CORER, SCOUT))
    assert content_hash(mixed) != content_hash(plain)
    assert mission_content(mixed)["team"]["types"][1] == {"name": "scout", "payload_mass_kg": 5.0,
                                                          "capabilities": ["scout"], "count_min": 1, "count_max": 1}
    other = mission_from_dict(with_types(CORER, {**SCOUT, "count": 2}))
    assert content_hash(other) != content_hash(mixed)


def test_replace_keeps_types_and_takes_new_ones():
    m = mission_from_dict(with_types(CORER, SCOUT))
    again = m.replace(**{"delays.k_slope": 2.0})
    assert again.team_types == m.team_types
    assert content_hash(m.replace(**{"delays.k_slope": 1.0})) == content_hash(m)  # a round trip through SI values
    two = m.replace(team_types=(m.team_types[0],))
    assert [t.name for t in two.team_types] == ["corer"]
    assert [c.field for c in two.changes] == ["team_types"] and two.changes[0].new == ("corer",)
    assert m.replace(team_types=()).team_types == ()
    with pytest.raises(MissionError, match="team_types"):
        m.replace(team_types=("corer",))
    bad = RobotType("corer", -1.0, ("core",), 1, 1)
    with pytest.raises(MissionError, match=r"team.types\[0\].payload_mass"):
        m.replace(team_types=(bad,))


def test_mixed_mars_mission_is_the_mars_mission_plus_types():
    mixed = load_mission("mars_viking1_mixed")
    mars = load_mission("mars_viking1")
    assert [t.name for t in mixed.team_types] == ["corer", "scout"]
    corer, scout = mixed.team_types
    assert corer.payload_mass == mars.constants.payload_mass and corer.capabilities == ("core",)
    assert scout.payload_mass == 5.0 and scout.capabilities == ("scout",) and list(scout.counts) == [0, 1, 2, 3]
    assert mixed.plan_types == ((13, ("corer",) * 12 + ("scout",)),)
    same = mixed.replace(name=mars.name, path=mars.path, plans=(), team_types=())
    assert same == mars  # every other section is a verbatim copy


# ----------------------------------------------------------------------------
# Errors name the field, the value and what is allowed
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("change, field, words", [
    ({"count": "5..2"}, "team.types[0].count", ["'5..2'", "MIN..MAX"]),
    ({"count": -1}, "team.types[0].count", ["-1", "integer >= 0"]),
    ({"count": "many"}, "team.types[0].count", ["'many'", "MIN..MAX"]),
    ({"count": 2.5}, "team.types[0].count", ["2.5", "integer >= 0"]),
    ({"capabilities": ["drill"]}, "team.types[0].capabilities", ["'drill'", "'core'", "'scout'"]),
    ({"capabilities": []}, "team.types[0].capabilities", ["[]", "non-empty"]),
    ({"capabilities": ["core", "core"]}, "team.types[0].capabilities", ["twice"]),
    ({"payload_mass": 30}, "team.types[0].payload_mass", ["no unit", "30 kg"]),
    ({"payload_mass": "30 m"}, "team.types[0].payload_mass", ["'30 m'"]),
    ({"payload_mass": "-3 kg"}, "team.types[0].payload_mass", ["'-3 kg'", ">= 0"]),
    ({"name": "2nd"}, "team.types[0].name", ["'2nd'", "letter"]),
    ({"colour": "red"}, "team.types[0].colour", ["unknown key", "capabilities"]),
])
def test_bad_type_fields_are_named(change, field, words):
    problems = problems_of(with_types({**CORER, **change}, SCOUT))
    msgs = [m for f, m in problems if f == field]
    assert msgs, problems
    for w in words:
        assert w in msgs[0], (w, msgs[0])


def test_missing_keys_duplicate_names_and_empty_teams_are_reported_together():
    corer = {k: v for k, v in CORER.items() if k not in ("count", "payload_mass")}
    problems = problems_of(with_types(corer, {**SCOUT, "name": "corer"}))
    fields_ = [f for f, _ in problems]
    assert "team.types[0].count" in fields_ and "team.types[0].payload_mass" in fields_
    assert any(f == "team.types[1].name" and "already the name of team.types[0]" in m for f, m in problems)
    zero = problems_of(with_types({**CORER, "count": 0}, {**SCOUT, "count": "0..0"}))
    assert zero == [("team.types", zero[0][1])] and "at least one robot" in zero[0][1]
    raw = copy.deepcopy(MARS_RAW)
    raw["team"] = {"types": []}
    assert [f for f, _ in problems_of(raw)] == ["team.types"]
    raw["team"] = {"types": [CORER], "size": 3}
    assert [f for f, _ in problems_of(raw)] == ["team.size"]
    twice = with_types({**CORER, "payload_mass_kg": 3})
    assert any(f == "team.types[0].payload_mass" and "twice" in m for f, m in problems_of(twice))


# ----------------------------------------------------------------------------
# Explicit plans that name robot types
# ----------------------------------------------------------------------------
def plan(team, robots, types=None):
    p = {"team": team, "robots": robots}
    if types is not None:
        p["types"] = types
    return p


WHOLE = [[f"{k}:0-29" for k in range(0, 4)], [f"{k}:0-29" for k in range(4, 8)]]


def test_plan_types_are_read_and_written_back():
    m = mission_from_dict(with_types(CORER, SCOUT, plans=[plan(3, [*WHOLE, []], ["corer", "corer", "scout"])]))
    assert m.plan_types == ((3, ("corer", "corer", "scout")),)
    assert m.to_dict()["plans"][0]["types"] == ["corer", "corer", "scout"]
    again = m.replace(**{"delays.k_slope": 2.0})
    assert again.plan_types == m.plan_types


@pytest.mark.parametrize("robots, types, field, words", [
    ([WHOLE[0], [], WHOLE[1]], ["corer", "scout", "scout"], "plans[0].robots[2]", ["'scout'", "'core'", "no stops"]),
    ([*WHOLE, []], ["corer", "corer", "rover"], "plans[0].types", ["'rover'", "'corer'", "'scout'"]),
    ([*WHOLE, []], ["corer", "corer"], "plans[0].types", ["2 name(s)", "3 robot(s)"]),
    ([*WHOLE, [], []], ["corer", "corer", "scout", "scout"], "plans[0].types", ["2 robot(s) of type 'scout'", "count 1"]),
    ([WHOLE[0] + WHOLE[1], []], ["corer", "scout"], "plans[0].types", ["1 robot(s) of type 'corer'", "2..5"]),
    ([*WHOLE, []], "corer", "plans[0].types", ["list of type names"]),
])
def test_bad_plan_types_are_named(robots, types, field, words):
    problems = problems_of(with_types(CORER, SCOUT, plans=[plan(len(robots), robots, types)]))
    msgs = [m for f, m in problems if f == field]
    assert msgs, problems
    for w in words:
        assert w in msgs[0], (w, msgs[0])


def test_plan_types_need_team_types():
    raw = copy.deepcopy(MARS_RAW)
    raw["plans"] = [plan(2, WHOLE, ["a", "b"])]
    assert [f for f, _ in problems_of(raw)] == ["plans[0].types"]
