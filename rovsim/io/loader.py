"""The frozen :class:`Mission` and its validating loader.

:func:`load_mission` reads a TOML file, applies ``--set`` overrides
(:mod:`rovsim.io.overrides`) and validates it with :func:`mission_from_dict`,
which reads every table against :data:`rovsim.io.fields.FIELD_SPECS`, runs
the cross-field checks and reads ``[[plans]]`` (:mod:`rovsim.io.plans`),
collecting *every* problem into one :class:`MissionError`.
:meth:`Mission.replace` sends its copy through the same function, which is why
the dataclass and the loader share this module.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from rovsim.io import units as u
from rovsim.io.mission_error import MissionError
from rovsim.io.fields import FIELD_SPECS, TOP_KEYS, FieldSpec, check_range, parse_team_sizes, unit_suffix_key
from rovsim.io.overrides import apply_overrides, parse_override
from rovsim.io.plans import check_plan_data, plans_to_raw, read_plans
from rovsim.io.rock_abundance import size_frequency_from_rock_abundance
from rovsim.io.sections import (
    Budget,
    Constants,
    Delays,
    FieldChange,
    ModelOptions,
    Planner,
    Reliability,
    Soil,
    Tasks,
    Terrain,
    same_value,
)
from rovsim.io.store_compat import (omit_default_planner_for_store_hash, omit_empty_team_for_store_hash,
                                   omit_unset_model_for_store_hash, omit_unset_reliability_for_store_hash)
from rovsim.io.team_types import RobotType, read_plan_types, read_team_types, team_types_to_raw

__all__ = ["MISSIONS_DIR", "Mission", "mission_from_dict", "load_mission", "duplicate_keys"]

#: The repository's ``missions/`` folder (present in a source checkout).
MISSIONS_DIR = Path(__file__).resolve().parents[1] / "_missions"  # the top-level missions/, shipped as package data

#: Top-level Mission fields that :meth:`Mission.replace` sets without recording a change (where it came from, not what it is).
_META_FIELDS = ("name", "source", "path")
#: Optional top-level keys besides the sections and the strings in TOP_KEYS.
_EXTRA_KEYS = ("plans", "team")


@dataclass(frozen=True)
class Mission:
    """A validated mission, all values SI.  Build it with :func:`load_mission`."""

    name: str
    source: str
    soil: Soil
    terrain: Terrain
    constants: Constants
    budget: Budget
    delays: Delays
    model: ModelOptions
    tasks: Tasks
    path: str = ""  #: file it was read from
    overrides: tuple = ()  #: the --set overrides applied, as (key, value) pairs, as written
    #: explicit team plans from ``[[plans]]``, validated, as plain ``(team, name, robots)`` tuples with
    #: ``robots[i]`` robot i's ordered ``(path, site, samples)`` stops, 0-based (:mod:`rovsim.io.plans`;
    #: :func:`rovsim.planning.explicit.explicit_plans` builds the plan objects; docs/planning.md)
    plans: tuple = ()
    reliability: Reliability = field(default_factory=Reliability)  #: ``[reliability]`` (default: robots never fail)
    #: ``[planner]``: the map-mode leg planner's corridor, grid and site options (default: PlannerOptions' defaults)
    planner: Planner = field(default_factory=Planner)
    #: ``[[team.types]]``: the robot types of a mixed team, :class:`rovsim.io.team_types.RobotType` in file order
    #: (empty: the thesis's homogeneous team, exactly as before; docs/mixed-teams.md)
    team_types: tuple = ()
    #: the ``types`` of explicit plans, ``(team, names)`` pairs with ``names[i]`` robot i's type (empty: none)
    plan_types: tuple = ()
    #: every value changed after the file was read (:class:`FieldChange`: field, old -> new, origin), oldest first;
    #: provenance only, so it takes no part in equality
    changes: tuple = field(default=(), compare=False)

    def replace(self, *, origin: str = "api", **changes) -> "Mission":
        """Return a validated copy with values replaced, the changes recorded.

        ``m.replace(**{"terrain.slope_sigma": 0.3})`` takes SI numbers (a
        quantity may also be given as a string with a unit, ``"20 deg"``).
        Keys: ``"section.field"``, a whole section (``delays=Delays(...)``),
        ``plans`` (a tuple of plain ``(team, name, robots)`` tuples, as
        :attr:`plans` holds them; ``ExplicitPlan.data`` gives one from a plan
        object of :mod:`rovsim.planning.explicit`), ``team_types`` (a tuple
        of :class:`~rovsim.io.team_types.RobotType`), or ``name``, ``source``,
        ``path``.  The robot types named by explicit plans
        (:attr:`plan_types`) stay with the plan of the same team size.  The copy goes through the loader's checks
        (:func:`mission_from_dict`, ranges, choices, cross-field checks and
        the plans against the tasks); every problem is reported at once in one
        :class:`MissionError`.  Each value that differs is appended to
        :attr:`changes` as a :class:`FieldChange` with ``origin`` (default
        ``"api"``); ``name``, ``source`` and ``path`` are not recorded.
        """
        where = f"{self.path or self.name} (Mission.replace)"
        if not isinstance(origin, str) or not origin:
            raise MissionError(where, [("origin", f"{origin!r} must be a non-empty string naming where the change comes from")])
        problems: list[tuple[str, str]] = []
        raw = self._raw_si()
        requested: list[str] = []
        meta = {}
        for key, val in changes.items():
            if "." in key:
                sec, name = key.split(".", 1)
                if sec not in FIELD_SPECS:
                    problems.append((key, f"unknown section {sec!r} (allowed: {', '.join(FIELD_SPECS)})"))
                elif name not in FIELD_SPECS[sec][1]:
                    problems.append((key, f"unknown field {name!r} (allowed: {', '.join(FIELD_SPECS[sec][1])})"))
                else:
                    raw[sec][name] = val
                    requested.append(key)
            elif key in FIELD_SPECS:
                cls = FIELD_SPECS[key][0]
                if not isinstance(val, cls):
                    problems.append((key, f"{val!r} must be a {cls.__name__} (or set its fields as {key}.FIELD)"))
                    continue
                for f in fields(cls):
                    raw[key][f.name] = getattr(val, f.name)
                    requested.append(f"{key}.{f.name}")
            elif key == "plans":
                shape = check_plan_data(val)
                if shape:
                    problems.extend(shape)
                    continue
                raw["plans"] = plans_to_raw(val)
                _attach_plan_types(raw["plans"], self.plan_types)
                requested.append("plans")
            elif key == "team_types":
                if not isinstance(val, (tuple, list)) or not all(isinstance(t, RobotType) for t in val):
                    problems.append((key, f"{val!r} must be a tuple of rovsim.io.team_types.RobotType"))
                    continue
                if val:
                    raw["team"] = team_types_to_raw(val)
                else:
                    raw.pop("team", None)
                requested.append("team_types")
            elif key in _META_FIELDS:
                if not isinstance(val, str):
                    problems.append((key, f"{val!r} must be a string"))
                    continue
                meta[key] = val
            else:
                problems.append((key, f"unknown field (allowed: {', '.join(_META_FIELDS)}, plans, team_types, a section "
                                      f"({', '.join(FIELD_SPECS)}) or SECTION.FIELD)"))
        for key in ("name", "source"):
            if key in meta:
                raw[key] = meta[key]
        try:
            new = mission_from_dict(raw, source=where, si=True)
        except MissionError as exc:
            problems.extend(exc.problems)
        if problems:
            raise MissionError(where, problems)
        recorded = []
        for key in dict.fromkeys(requested):
            if key == "plans":
                old_v, new_v = tuple(p[0] for p in self.plans), tuple(p[0] for p in new.plans)
                if self.plans == new.plans:
                    continue
            elif key == "team_types":
                old_v, new_v = tuple(t.name for t in self.team_types), tuple(t.name for t in new.team_types)
                if self.team_types == new.team_types:
                    continue
            else:
                sec, name = key.split(".", 1)
                old_v, new_v = getattr(getattr(self, sec), name), getattr(getattr(new, sec), name)
                if same_value(old_v, new_v):
                    continue
            recorded.append(FieldChange(key, old_v, new_v, origin))
        return dataclasses.replace(new, path=meta.get("path", self.path), overrides=self.overrides, changes=self.changes + tuple(recorded))

    def _raw_si(self) -> dict:
        """The mission as a raw dict of SI values, as :func:`mission_from_dict` reads with ``si=True``."""
        raw: dict[str, Any] = {"name": self.name, "source": self.source}
        for sec in FIELD_SPECS:
            section = getattr(self, sec)
            raw[sec] = {f.name: getattr(section, f.name) for f in fields(section)}
        if self.plans:
            raw["plans"] = plans_to_raw(self.plans)
            _attach_plan_types(raw["plans"], self.plan_types)
        if self.team_types:
            raw["team"] = team_types_to_raw(self.team_types)
        return raw

    def to_dict(self) -> dict:
        """Every value, SI, as plain JSON-able data (units in the README schema).

        ``[reliability]`` values left at their defaults are not written
        (:func:`rovsim.io.store_compat.omit_unset_reliability_for_store_hash`,
        which keeps the results store's hash of older missions), nor is a
        ``[planner]`` section at its defaults
        (:func:`~rovsim.io.store_compat.omit_default_planner_for_store_hash`);
        each plan is written as a ``{"team", "robots", "name"}`` table.  The
        robot types are written (``"team"``, and ``"types"`` in the plans that
        name them) only when the mission has them
        (:func:`~rovsim.io.store_compat.omit_empty_team_for_store_hash`).
        """
        d = omit_unset_reliability_for_store_hash(asdict(self), self.reliability)
        d = omit_default_planner_for_store_hash(d, self.planner)
        d = omit_unset_model_for_store_hash(d, self.model)  # [model] max_covering only when set
        d = omit_empty_team_for_store_hash(d, self.team_types, self.plan_types)
        # each plan as the table it was written as (the plain tuple's fields named)
        d["plans"] = [{"team": team, "robots": robots, "name": name} for team, name, robots in self.plans]
        for plan in d["plans"]:
            names = dict(self.plan_types).get(plan["team"])
            if names is not None:
                plan["types"] = list(names)
        d["budget"]["team_sizes"] = list(self.budget.team_sizes)
        d["overrides"] = [list(p) for p in self.overrides]
        d["changes"] = [c.to_dict() for c in self.changes]
        return d



def _plain(value):
    """A numpy scalar (or 0-d array) as the Python number it holds (``Mission.replace`` takes numpy values too)."""
    if isinstance(value, np.generic) or (isinstance(value, np.ndarray) and value.ndim == 0):
        return value.item()
    return value


def _si_array(spec: FieldSpec, fname: str, value, problems: list):
    """An array of SI values for a real-valued field (the optimizer's vectorised scenarios), checked elementwise; None if bad."""
    if value.dtype.kind not in "iuf" or value.size == 0:
        problems.append((fname, f"an array of dtype {value.dtype} is not allowed; must be real numbers, each {spec.allowed()}"))
        return None
    v = value.astype(float)
    ok = np.isfinite(v)  # check_range, elementwise
    if spec.lo is not None:
        ok &= (v > spec.lo) if spec.lo_open else (v >= spec.lo)
    if spec.hi is not None:
        ok &= (v < spec.hi) if spec.hi_open else (v <= spec.hi)
    if not ok.all():
        bad = v[~ok]
        problems.append((fname, f"{int(bad.size)} of {v.size} array values out of range (first {float(bad.flat[0])!r} SI); "
                                f"each must be {spec.allowed()}"))
        return None
    return v


def _read_section(sec: str, raw: Any, problems: list, si: bool = False) -> dict | None:
    cls, specs = FIELD_SPECS[sec]
    if raw is None:
        raw = {}
        if any(s.required for s in specs.values()):
            problems.append((sec, "missing section [" + sec + "]"))
            return None
    if not isinstance(raw, dict):
        problems.append((sec, f"expected a table [{sec}], got {raw!r}"))
        return None
    # Resolve unit-suffixed keys.
    vals: dict[str, Any] = {}
    for key, value in raw.items():
        if key in specs:
            if key in vals:
                problems.append((f"{sec}.{key}", "given twice (plain and unit-suffixed key)"))
            vals[key] = value
            continue
        hit = unit_suffix_key(key, specs)
        if hit and specs[hit[0]].kind == "q" and isinstance(value, (int, float)) and not isinstance(value, bool):
            name, suffix = hit
            if name in vals:
                problems.append((f"{sec}.{key}", f"given twice (also as {sec}.{name})"))
            vals[name] = f"{value!r} {suffix}"
            continue
        problems.append((f"{sec}.{key}", f"unknown key {key!r} (allowed: {', '.join(specs)})"))
    # Dimensionless first (k_c's unit depends on n).
    out: dict[str, Any] = {}
    order = sorted(specs, key=lambda k: specs[k].kind == "q")
    for name in order:
        spec = specs[name]
        fname = f"{sec}.{name}"
        if name not in vals:
            if spec.optional:
                out[name] = None  # left out: the section holds None (spec.unset says what that means)
                continue
            if spec.default is None:
                problems.append((fname, f"missing; must be {spec.allowed()}"))
                continue
            value = spec.default
        else:
            value = _plain(vals[name]) if si else vals[name]
        if value is None and si and spec.optional:  # Mission.replace passes the section's None back
            out[name] = None
            continue
        if spec.kind == "q":
            if callable(spec.dim) and "n" not in out:
                continue  # unit depends on n, which is itself invalid (reported)
            dim = spec.dim(out) if callable(spec.dim) else spec.dim
            if si and isinstance(value, np.ndarray):
                arr = _si_array(spec, fname, value, problems)
                if arr is not None:
                    out[name] = arr
                continue
            if si and isinstance(value, (int, float)) and not isinstance(value, bool):
                if not check_range(spec, float(value)):
                    problems.append((fname, f"{value!r} (SI) is out of range; must be {spec.allowed()}"))
                    continue
                out[name] = float(value)
                continue
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                problems.append(
                    (fname, f"{value!r} has no unit; write {u.describe(dim)} as a string with its unit, "
                            f"e.g. \"{value} {u.example_unit(dim)}\"")
                )
                continue
            try:
                v = u.to_si(value, dim)
            except u.UnitError as exc:
                problems.append((fname, f"{value!r}: {exc}"))
                continue
            if not check_range(spec, v):
                problems.append((fname, f"{value!r} (= {v:g} SI) is out of range; must be {spec.allowed(dim)}"))
                continue
            out[name] = v
        elif spec.kind == "num" and si and isinstance(value, np.ndarray):
            arr = _si_array(spec, fname, value, problems)
            if arr is not None:
                out[name] = arr
        elif spec.kind in ("num", "int"):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                problems.append((fname, f"{value!r} is not a number; must be {spec.allowed()}"))
                continue
            if spec.kind == "int" and (not isinstance(value, int)):
                problems.append((fname, f"{value!r} is not an integer; must be {spec.allowed()}"))
                continue
            if not check_range(spec, float(value)):
                problems.append((fname, f"{value!r} is out of range; must be {spec.allowed()}"))
                continue
            out[name] = int(value) if spec.kind == "int" else float(value)
        elif spec.kind == "bool":
            if not isinstance(value, bool):
                problems.append((fname, f"{value!r} is not a boolean; must be {spec.allowed()}"))
                continue
            out[name] = value
        elif spec.kind == "choice":
            if value not in spec.choices:
                problems.append((fname, f"{value!r} is not allowed; must be {spec.allowed()}"))
                continue
            out[name] = value
        elif spec.kind == "teams":
            try:
                out[name] = parse_team_sizes(value)
            except (ValueError, TypeError) as exc:
                problems.append((fname, f"{value!r}: {exc}; must be {spec.allowed()}"))
    if len(out) != len(specs):
        return None
    return out


def mission_from_dict(raw: dict, source: str = "<mission>", overrides=(), si: bool = False, problems=()) -> Mission:
    """Validate a raw (TOML-decoded) mission dict and build a :class:`Mission`.

    With ``si=True`` a quantity may be a plain number, read as SI (what
    :meth:`Mission.replace` passes); otherwise it must carry its unit.
    ``problems`` are ``(field, message)`` pairs found before (bad ``--set`` keys); they are reported
    together with every problem of the file in one :class:`MissionError`.
    """
    problems: list[tuple[str, str]] = list(problems)
    if not isinstance(raw, dict):
        raise MissionError(source, [("<file>", "top level must be a table")])
    for key in raw:
        if key not in FIELD_SPECS and key not in TOP_KEYS and key not in _EXTRA_KEYS:
            problems.append((key, f"unknown key or section {key!r} (allowed: {', '.join([*TOP_KEYS, *FIELD_SPECS, *_EXTRA_KEYS])})"))
    tops = {}
    for key in TOP_KEYS:
        val = raw.get(key, "")
        if not isinstance(val, str):
            problems.append((key, f"{val!r} must be a string"))
            val = ""
        tops[key] = val
    terrain_raw = _rock_abundance(raw.get("terrain"), problems)
    sections = {}
    for sec in FIELD_SPECS:
        sections[sec] = _read_section(sec, terrain_raw if sec == "terrain" else raw.get(sec), problems, si=si)
    # Cross-field checks.
    c = sections.get("constants")
    if c and c["max_sinkage_ratio"] >= 1:
        problems.append(("constants.max_sinkage_ratio", "must be < 1"))
    _physics_bounds(sections.get("reliability"), sections.get("soil"), c, problems)
    _planner_bounds(sections.get("planner"), problems)
    plans = read_plans(raw.get("plans"), sections.get("tasks"), problems)
    team_types = read_team_types(raw.get("team"), problems, si=si)
    plan_types = read_plan_types(raw.get("plans"), plans, team_types, problems)
    if problems:
        raise MissionError(source, problems)
    built = {sec: FIELD_SPECS[sec][0](**vals) for sec, vals in sections.items()}
    return Mission(
        name=tops["name"] or Path(source).stem,
        source=tops["source"],
        path=source,
        overrides=tuple(overrides),
        plans=plans,
        team_types=team_types,
        plan_types=plan_types,
        **built,
    )


def _attach_plan_types(raw_plans: list, plan_types: tuple) -> None:
    """Write each plan's robot types (``(team, names)`` pairs) into the raw ``[[plans]]`` table of the same team size."""
    names = dict(plan_types)
    for table in raw_plans:
        if table["team"] in names:
            table["types"] = list(names[table["team"]])


def _planner_bounds(pl, problems: list) -> None:
    """The widest corridor tried is at least the initial one; the finest grid, when both are given, at most the initial one."""
    if not pl:
        return
    if pl["max_corridor"] < pl["corridor"]:
        problems.append(("planner.max_corridor", f"{pl['max_corridor']:g} m is less than planner.corridor = "
                         f"{pl['corridor']:g} m; the widest corridor tried must be >= the initial one"))
    h0, h_min = pl["resolution"], pl["min_resolution"]
    if h0 is not None and h_min is not None and h_min > h0:
        problems.append(("planner.min_resolution", f"{h_min:g} m is coarser than planner.resolution = {h0:g} m; "
                         "the finest grid side of the refinement must be <= the initial one"))


def _physics_bounds(rel, soil, constants, problems: list) -> None:
    """The bounds of the physics-derived immobilisation must stay physical: c - Δc >= 0, 0 < φ ± Δφ < 90°,
    0 < μ - Δμ and μ + Δμ <= 5 (the pymunk model's friction range)."""
    if not rel or rel.get("immobilisation") != "physics" or not soil or not constants:
        return
    c, dc = soil["cohesion"], rel["physics_cohesion_range"]
    if c - dc < 0.0:
        problems.append(("reliability.physics_cohesion_range", f"{dc!r} Pa is larger than soil.cohesion = {c!r} Pa; "
                         "the cohesion c ± range must stay >= 0"))
    phi, dphi = soil["friction_angle"], rel["physics_friction_angle_range"]
    if not 0.0 < phi - dphi or not phi + dphi < 0.5 * math.pi:
        problems.append(("reliability.physics_friction_angle_range",
                         f"{math.degrees(dphi):g} deg around soil.friction_angle = {math.degrees(phi):g} deg leaves "
                         "(0, 90) deg; the friction angle φ ± range must stay inside it"))
    mu, dmu = constants["obstacle_friction"], rel["physics_obstacle_friction_range"]
    if not 0.0 < mu - dmu or not mu + dmu <= 5.0:
        problems.append(("reliability.physics_obstacle_friction_range",
                         f"{dmu!r} around constants.obstacle_friction = {mu!r} leaves (0, 5]; μ ± range must stay inside it"))


def _rock_abundance(raw_terrain, problems: list):
    """Turn ``[terrain] rock_abundance = k`` into the bump parameters of Eq. (2.2).

    The Golombek-Rapp model gives the bumps (rocks) only: s = q(k) and
    L = 2 k q(k)²/π (rovsim.io.rock_abundance.size_frequency_from_rock_abundance,
    derivation in docs/thesis-notes.md).  It may not be combined with an
    explicit ``bump_L`` or ``bump_s``; the ditches keep their own parameters.
    Returns the terrain table to validate, with bump_L and bump_s in place of k.
    """
    if not isinstance(raw_terrain, dict) or "rock_abundance" not in raw_terrain:
        return raw_terrain
    out = dict(raw_terrain)
    k = out.pop("rock_abundance")
    placeholders = {"bump_L": "1 1/m^2", "bump_s": "1 1/m"}  # keep the reader from also reporting them missing
    explicit = [key for key in out if key in placeholders or unit_suffix_key(key, tuple(placeholders))]
    if explicit:
        problems.append(("terrain.rock_abundance", f"given together with {', '.join('terrain.' + e for e in explicit)}; "
                         "the rock abundance sets bump_L and bump_s (Golombek-Rapp), so give either it or both of them"))
        return {**placeholders, **{key: v for key, v in out.items() if key not in explicit}}
    if isinstance(k, bool) or not isinstance(k, (int, float)) or not math.isfinite(k) or not 0.0 < k < 1.0:
        problems.append(("terrain.rock_abundance", f"{k!r} must be a number with 0 < k < 1 (the fractional area covered by rocks, e.g. 0.07)"))
        return {**out, **placeholders}
    L, s = size_frequency_from_rock_abundance(float(k))
    out["bump_L"] = f"{float(L)!r} 1/m^2"
    out["bump_s"] = f"{float(s)!r} 1/m"
    return out


def load_mission(path: str | Path, overrides=()) -> Mission:
    """Read, override and validate a mission file.

    Parameters
    ----------
    path : str or Path
        A TOML file, or the name of a file in the repository's ``missions/``
        (``"mars_viking1"``).
    overrides : iterable of (key, value) or "KEY=VALUE" strings
        Applied to the raw file before validation, e.g. ``("terrain.slope_sigma", "20 deg")``.
        Each value they change is recorded in ``Mission.changes`` (origin ``"--set"``).
    """
    p = Path(path)
    if not p.exists() and not p.suffix and (MISSIONS_DIR / f"{p}.toml").exists():
        p = MISSIONS_DIR / f"{p}.toml"
    source = str(path)
    if not p.exists():
        raise MissionError(source, [("<file>", "no such mission file")])
    if p.is_dir():
        raise MissionError(source, [("<file>", "is a directory; expected a mission TOML file (e.g. missions/mars_viking1.toml)")])
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise MissionError(source, [("<file>", f"is not UTF-8 text ({exc.reason} at byte {exc.start}); expected a mission TOML file")]) from None
    except OSError as exc:
        raise MissionError(source, [("<file>", f"cannot be read: {exc.strerror or exc}")]) from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        dup = duplicate_keys(text)
        if dup:
            raise MissionError(source, [(k, f"given twice, at lines {a} and {b}; keep one") for k, a, b in dup]) from None
        raise MissionError(source, [("<file>", f"not valid TOML: {exc}")]) from None
    ovr = [parse_override(o) if isinstance(o, str) else tuple(o) for o in overrides]
    over_raw, set_problems = apply_overrides(raw, ovr)
    m = mission_from_dict(over_raw, source=source, overrides=ovr, problems=set_problems)
    if not ovr:
        return m
    try:
        base = mission_from_dict(raw, source=source)
    except MissionError:  # the file alone does not validate; the overrides fix it
        base = None
    recorded = []
    for key, _ in ovr:
        parts = key.split(".")
        if len(parts) != 2:
            continue  # a top-level string (name, source): not a value
        sec, name = parts
        # terrain.rock_abundance is not a field: it changes bump_L and bump_s, which are recorded.
        names = ("bump_L", "bump_s") if (sec, name) == ("terrain", "rock_abundance") else (name,)
        for name in names:
            if name not in FIELD_SPECS[sec][1]:
                name = unit_suffix_key(name, FIELD_SPECS[sec][1])[0]
            new_v = getattr(getattr(m, sec), name)
            old_v = None if base is None else getattr(getattr(base, sec), name)
            if base is None or old_v != new_v:
                recorded.append(FieldChange(f"{sec}.{name}", old_v, new_v, "--set"))
    return dataclasses.replace(m, changes=tuple(recorded))


def duplicate_keys(text: str) -> list[tuple[str, int, int]]:
    """Keys (and tables) a TOML text defines twice, as ``(dotted key, first line, second line)``.

    A light line scanner for the error message only (tomllib names neither
    key nor table): headers ``[a.b]`` and ``[[a]]`` and ``key = value`` lines,
    multi-line strings skipped.  Empty when it finds none.
    """
    header = re.compile(r"^\s*(\[\[?)\s*([^\[\]]+?)\s*\]\]?\s*(#.*)?$")
    keyline = re.compile(r"^\s*((?:[A-Za-z0-9_-]+|\"[^\"]*\"|'[^']*')(?:\s*\.\s*(?:[A-Za-z0-9_-]+|\"[^\"]*\"|'[^']*'))*)\s*=")

    def norm(k):  # a key as a tuple of its parts (a quoted "a.b" is one part)
        return tuple(part.strip().strip("\"'") for part in re.split(r"\.(?=(?:[^\"']|\"[^\"]*\"|'[^']*')*$)", k))

    seen_tables: dict[tuple, int] = {}
    keys: dict[tuple, int] = {}
    table: tuple = ()
    out = []
    in_string = None
    for lineno, line in enumerate(text.splitlines(), start=1):
        if in_string:
            if in_string in line:
                in_string = None
            continue
        m = header.match(line)
        if m:
            table = norm(m[2])
            if m[1] == "[":
                if table in seen_tables:
                    out.append((f"[{'.'.join(table)}]", seen_tables[table], lineno))
                seen_tables.setdefault(table, lineno)
            else:  # [[array]]: a fresh table each time
                keys = {k: v for k, v in keys.items() if k[: len(table)] != table}
            continue
        m = keyline.match(line)
        if m:
            full = table + norm(m[1])
            if full in keys:
                out.append((".".join(full), keys[full], lineno))
            else:
                keys[full] = lineno
            rest = line[m.end():]
            for q in ('"""', "'''"):
                if rest.count(q) == 1:
                    in_string = q
    return out

