"""Robot types of a mixed team (``[[team.types]]``) and the robot types of explicit plans, validated.

A mission may list the kinds of robot its team is made of (thesis §5.2;
docs/mixed-teams.md)::

    [[team.types]]
    name = "corer"
    payload_mass = "30 lb"         # replaces constants.payload_mass for this type
    capabilities = ["core"]
    count = "4..14"                # a range to search, both ends included

    [[team.types]]
    name = "scout"
    payload_mass = "5 kg"
    capabilities = ["scout"]
    count = 1                      # or a fixed count

Every type is designed by the optimizer with its own payload; the mass
budget (``budget.mass_budget``) is shared by the whole team.  A mission
without ``[[team.types]]`` is the thesis's homogeneous team, exactly as
before (``Mission.team_types`` is then empty and ``Mission.to_dict()`` has no
``team`` entry).

An explicit plan (``[[plans]]``) of a mission with types may name the type
of every robot, ``types = ["corer", "corer", "scout"]``; a robot whose type
cannot core (no ``"core"`` capability) may then have no stops.  The names
are kept apart from the plan tuples (``Mission.plan_types``, pairs
``(team, names)``) so that ``Mission.plans`` keeps its shape.

This module only reads and writes the file's syntax; the planner's rule
(:mod:`rovsim.planning.mixed`) and the design search
(:mod:`rovsim.optimize.mixed`) live in their layers.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from rovsim.io import units as u
from rovsim.io.fields import Q, check_range, unit_suffix_key

__all__ = ["CAPABILITIES", "TASK_CAPABILITY", "TYPE_KEYS", "TEAM_KEYS", "RobotType", "read_team_types",
           "team_types_to_raw", "read_plan_types", "check_team_types"]

#: What a robot type may be able to do: ``"core"`` takes samples (every task of the radial-path mission needs it);
#: ``"scout"`` maps the ground ahead of the corers (used by map mode once scouts are wired in; docs/mixed-teams.md).
CAPABILITIES = ("core", "scout")
#: The capability every task of the ``radial_paths`` layout needs: each site is a set of samples to core.
TASK_CAPABILITY = "core"
#: Keys of one ``[[team.types]]`` table.
TYPE_KEYS = ("name", "payload_mass", "capabilities", "count")
#: Keys of the ``[team]`` table.
TEAM_KEYS = ("types",)

_PAYLOAD = Q(u.MASS, lo=0)
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_-]*$")
_RANGE = re.compile(r"^\s*(\d+)\s*\.\.\s*(\d+)\s*$")
#: Largest count of one type (a bound on the composition search, like team sizes in practice).
MAX_COUNT = 1000


@dataclass(frozen=True)
class RobotType:
    """One kind of robot of a mixed team, SI.

    Attributes
    ----------
    name : str
        Unique among the mission's types (letters, digits, ``_``, ``-``; a letter first).
    payload_mass : float
        What one robot of this type carries [kg]; replaces ``constants.payload_mass`` in its design.
    capabilities : tuple of str
        What it can do, a subset of :data:`CAPABILITIES`, in file order.
    count_min, count_max : int
        How many robots of this type the team has: ``count_min == count_max`` for a fixed count
        (``count = 3``), otherwise the range the composition search covers (``count = "0..4"``, both ends included).
    """

    name: str
    payload_mass: float
    capabilities: tuple
    count_min: int
    count_max: int

    @property
    def fixed(self) -> bool:
        """True when the count is fixed (not searched)."""
        return self.count_min == self.count_max

    @property
    def counts(self) -> range:
        """Every count the search may give this type."""
        return range(self.count_min, self.count_max + 1)

    def can(self, capability: str) -> bool:
        """True when robots of this type have ``capability``."""
        return capability in self.capabilities

    @property
    def count_text(self) -> str:
        """The count as the file writes it: ``"3"`` or ``"0..4"``."""
        return str(self.count_min) if self.fixed else f"{self.count_min}..{self.count_max}"

    def to_dict(self) -> dict:
        return {"name": self.name, "payload_mass_kg": self.payload_mass, "capabilities": list(self.capabilities),
                "count_min": self.count_min, "count_max": self.count_max}


def _count(value, where: str, problems: list):
    allowed = 'an integer >= 0 (a fixed count) or a range "MIN..MAX" with 0 <= MIN <= MAX (e.g. "0..4")'
    if isinstance(value, int) and not isinstance(value, bool):
        if not 0 <= value <= MAX_COUNT:
            problems.append((where, f"{value!r} is out of range; must be {allowed}, at most {MAX_COUNT}"))
            return None
        return value, value
    m = _RANGE.match(value) if isinstance(value, str) else None
    if not m:
        problems.append((where, f"{value!r} is not a count; must be {allowed}"))
        return None
    lo, hi = int(m[1]), int(m[2])
    if hi < lo or hi > MAX_COUNT:
        problems.append((where, f"{value!r} is an empty or too large range; must be {allowed}, at most {MAX_COUNT}"))
        return None
    return lo, hi


def _payload(table: dict, where: str, problems: list, si: bool):
    keys = [k for k in table if k == "payload_mass" or unit_suffix_key(k, ("payload_mass",))]
    if not keys:
        problems.append((f"{where}.payload_mass", f"missing; must be {_PAYLOAD.allowed()}"))
        return None
    if len(keys) > 1:
        problems.append((f"{where}.payload_mass", f"given twice ({', '.join(keys)}); keep one"))
        return None
    key = keys[0]
    value = table[key]
    fname = f"{where}.{key}"
    if key != "payload_mass":  # unit-suffixed: payload_mass_kg = 5
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            problems.append((fname, f"{value!r} is not a number; a unit-suffixed key takes a bare number"))
            return None
        value = f"{value!r} {key[len('payload_mass_'):]}"
    if si and isinstance(value, (int, float)) and not isinstance(value, bool):
        v = float(value)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        problems.append((fname, f"{value!r} has no unit; write {u.describe(u.MASS)} as a string with its unit, "
                                f"e.g. \"{value} kg\""))
        return None
    else:
        try:
            v = u.to_si(value, u.MASS)
        except u.UnitError as exc:
            problems.append((fname, f"{value!r}: {exc}"))
            return None
    if not check_range(_PAYLOAD, v):
        problems.append((fname, f"{value!r} (= {v:g} kg) is out of range; must be {_PAYLOAD.allowed()}"))
        return None
    return v


def _capabilities(value, where: str, problems: list):
    allowed = "a non-empty list of distinct names from " + ", ".join(repr(c) for c in CAPABILITIES)
    if not isinstance(value, list) or not value:
        problems.append((where, f"{value!r} is not allowed; must be {allowed}, e.g. [\"core\"]"))
        return None
    bad = [c for c in value if c not in CAPABILITIES]
    if bad:
        problems.append((where, f"{', '.join(repr(c) for c in bad)} not allowed; must be {allowed}"))
        return None
    if len(set(value)) != len(value):
        problems.append((where, f"{value!r} names a capability twice; must be {allowed}"))
        return None
    return tuple(value)


def read_team_types(raw, problems: list, si: bool = False) -> tuple:
    """Validate the file's ``[team]`` table (``[[team.types]]``); every problem is appended to ``problems``.

    Parameters
    ----------
    raw : dict or None
        The TOML-decoded ``team`` table (None: the file has none, the homogeneous team).
    problems : list
        ``(field, message)`` pairs.
    si : bool
        Accept a bare number as a payload mass in kg (what :meth:`Mission.replace` passes back).

    Returns
    -------
    tuple of RobotType
        In file order; empty when the file has no types (or they are invalid: then ``problems`` says why).
    """
    if raw is None:
        return ()
    if not isinstance(raw, dict):
        problems.append(("team", f"expected a table [team] with [[team.types]] tables, got {raw!r}"))
        return ()
    for key in raw:
        if key not in TEAM_KEYS:
            problems.append((f"team.{key}", f"unknown key {key!r} (allowed: {', '.join(TEAM_KEYS)})"))
    types = raw.get("types")
    if not isinstance(types, list) or not types or not all(isinstance(t, dict) for t in types):
        problems.append(("team.types", "must be a non-empty array of tables, written [[team.types]] with name, "
                                       "payload_mass, capabilities and count"))
        return ()
    bad = len(problems)
    out, seen = [], {}
    for k, table in enumerate(types):
        where = f"team.types[{k}]"
        for key in table:
            if key not in TYPE_KEYS and not unit_suffix_key(key, ("payload_mass",)):
                problems.append((f"{where}.{key}", f"unknown key {key!r} (allowed: {', '.join(TYPE_KEYS)})"))
        name = table.get("name")
        if not isinstance(name, str) or not _NAME.match(name):
            problems.append((f"{where}.name", f"{name!r} must be a name of letters, digits, '_' or '-' starting "
                                              "with a letter (e.g. \"corer\")"))
            name = None
        elif name in seen:
            problems.append((f"{where}.name", f"{name!r} is already the name of team.types[{seen[name]}]; "
                                              "every type needs its own name"))
        else:
            seen[name] = k
        payload = _payload(table, where, problems, si)
        caps = count = None
        if "capabilities" in table:
            caps = _capabilities(table["capabilities"], f"{where}.capabilities", problems)
        else:
            problems.append((f"{where}.capabilities", f"missing; must be a list of names from {CAPABILITIES!r}, e.g. [\"core\"]"))
        if "count" in table:
            count = _count(table["count"], f"{where}.count", problems)
        else:
            problems.append((f"{where}.count", 'missing; must be an integer >= 0 (fixed) or a range "MIN..MAX" (searched)'))
        if None not in (name, payload, caps, count):
            out.append(RobotType(name, payload, caps, count[0], count[1]))
    if len(problems) > bad:
        return ()
    check_team_types(tuple(out), problems)
    return tuple(out) if len(problems) == bad else ()


def check_team_types(types: tuple, problems: list) -> None:
    """Checks across types: some composition has at least one robot."""
    if types and sum(t.count_max for t in types) < 1:
        problems.append(("team.types", "every type has count 0; at least one robot is needed (give some type a "
                                       "count >= 1 or a range reaching 1)"))


def team_types_to_raw(types) -> dict:
    """Robot types written back as the file's ``[team]`` table, payloads as bare SI numbers (read with ``si=True``)."""
    return {"types": [{"name": t.name, "payload_mass": t.payload_mass, "capabilities": list(t.capabilities),
                       "count": t.count_min if t.fixed else t.count_text} for t in types]}


def read_plan_types(raw_plans, plans: tuple, types: tuple, problems: list) -> tuple:
    """The ``types`` key of the file's ``[[plans]]``: the type of every robot of an explicit plan.

    Parameters
    ----------
    raw_plans : list of dict or None
        The TOML-decoded ``plans`` array (its shape is checked by :func:`rovsim.io.plans.read_plans`).
    plans : tuple
        The validated plans, plain ``(team, name, robots)`` tuples.
    types : tuple of RobotType
        The mission's robot types (empty: no plan may name types).
    problems : list
        ``(field, message)`` pairs; every problem found is appended.

    Returns
    -------
    tuple
        ``(team, names)`` pairs in file order, ``names[i]`` the type of robot i, for each plan that names types.

    Rules: one name per robot, each a name of ``[[team.types]]``; the number
    of robots of each type within that type's count; a robot whose type lacks
    ``"core"`` has no stops (every task needs coring).
    """
    if not isinstance(raw_plans, list):
        return ()
    by_name = {t.name: t for t in types}
    valid = {p[0]: p for p in plans}
    out = []
    for k, plan in enumerate(raw_plans):
        if not isinstance(plan, dict) or "types" not in plan:
            continue
        where = f"plans[{k}].types"
        names = plan["types"]
        if not types:
            problems.append((where, "names robot types, but the mission has no [[team.types]]; add them or drop types"))
            continue
        allowed = ", ".join(repr(n) for n in by_name)
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            problems.append((where, f"{names!r} must be a list of type names, one per robot (allowed names: {allowed})"))
            continue
        unknown = sorted({n for n in names if n not in by_name})
        if unknown:
            problems.append((where, f"{', '.join(repr(n) for n in unknown)} not a robot type; allowed: {allowed}"))
            continue
        team = plan.get("team")
        if team not in valid:
            continue  # the plan itself is invalid (reported by read_plans)
        robots = valid[team][2]
        if len(names) != len(robots):
            problems.append((where, f"has {len(names)} name(s) but the plan has {len(robots)} robot(s); give one per robot"))
            continue
        bad = len(problems)
        for t in types:
            n = names.count(t.name)
            if not t.count_min <= n <= t.count_max:
                problems.append((where, f"{n} robot(s) of type {t.name!r}, but team.types allows count {t.count_text}"))
        for i, (name, stops) in enumerate(zip(names, robots)):
            if stops and not by_name[name].can(TASK_CAPABILITY):
                problems.append((f"plans[{k}].robots[{i}]", f"has {len(stops)} stop(s), but its type {name!r} has "
                                 f"capabilities {list(by_name[name].capabilities)!r}: every task needs "
                                 f"{TASK_CAPABILITY!r}; give this robot no stops ([])"))
        if len(problems) == bad:
            out.append((team, tuple(names)))
    return tuple(out)
