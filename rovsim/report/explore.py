"""The tradespace explorer: one self-contained HTML page from one or more results directories.

The page is the web form of the thesis's GUI (§3.3.2, Fig. 3.3): a history of
CESLV against team size for every loaded run, led (for ``rovsim run`` results
with map fidelity) by the map-fidelity recommendation and the mean completion
time on real paths with its 95 % CI, the detail of any design
(decision variables, every Table 3.2 margin, subsystem masses, ESLV by
obstacle class), the terrain and soil inputs of each run, a side-by-side
comparison of two designs and the trends of Figs. 4.5-4.6.  A run of a mission
with robot types (``[[team.types]]``) also has run.json's ``mixed`` block
(:meth:`rovsim.study.mixed_run.MixedRun.to_dict`): Detail shows each simulated
composition (robots per type, prediction (b), simulated and map-fidelity means
with their 95 % CIs, P(complete), the scouting reading) beside the homogeneous
headline team and its difference to it, History a one-line note, Comparison
the two runs' compositions side by side.  Its parts are checked
(:func:`_check_mixed`): a part of the wrong kind is refused by name.

Inputs are directories written by ``rovsim tradespace ... --out DIR``
(``DIR/tradespace.json``) or ``rovsim run ... --out DIR`` (``DIR/run.json``,
which wins when both exist), or the JSON files themselves.  They are read
tolerantly: every optional part that is missing is simply not shown.

The page embeds the results verbatim as JSON (non-finite numbers become
``null``) in a ``<script type="application/json">`` block, with the page's
CSS and JavaScript inline (package data in ``rovsim/report/explorer_assets/``).
Nothing is loaded from the network, so it works from ``file://``.
``rovsim explore --serve`` serves it on 127.0.0.1 only (:func:`make_server`).

All values in the results are SI; the page converts for display only.
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from rovsim.errors import RovsimError

__all__ = [
    "DATA_SCHEMA",
    "RESULT_FILES",
    "ExploreError",
    "ResultsSet",
    "ExplorerPage",
    "load_results",
    "page_data",
    "build_page",
    "extract_page_data",
    "make_server",
    "serve",
]

#: Schema tag of the data block embedded in the page.
DATA_SCHEMA = "rovsim.explorer/1"
#: Results file names looked for in a directory, in order of preference.
RESULT_FILES = ("run.json", "tradespace.json")
#: Schema families the explorer reads (any version ``/1``).
_SCHEMA_PREFIXES = ("rovsim.tradespace/", "rovsim.run/")
_SCHEMA_MAJOR = "1"
_DATA_ID = "rovsim-explorer-data"
_ASSETS = ("explorer.html", "explorer.css", "explorer.js")


class ExploreError(RovsimError):
    """A results directory or file that the explorer cannot read (CLI: exit 2)."""


# ----------------------------------------------------------------------------
# Display metadata (labels from the thesis's tables; names and units from the code)
# ----------------------------------------------------------------------------
#: Table 3.1 names of the decision variables.
_DESIGN_LABELS = {
    "B": "Wheelbase = track B",
    "d_w": "Wheel diameter d_w",
    "b_w": "Wheel width b_w",
    "eps": "CoG front bias ε",
    "h_c": "Chassis vertical thickness h_c",
    "b_c": "Chassis horizontal thickness b_c",
    "theta_up": "Allowable uphill slope θ_up",
    "theta_dn": "Allowable downhill slope θ_dn",
    "h": "Allowable bump height h",
    "L": "Allowable ditch length L",
}
#: Table 3.2 equations of origin.
_CONSTRAINT_ORIGIN = {
    "mass": "Eq. 2.14",
    "uphill_stability": "Eq. B.1",
    "uphill_traction": "Eq. B.6",
    "downhill_stability": "Eq. B.2",
    "crosshill_stability": "Eq. B.3",
    "bump_front_traction": "Eq. B.15",
    "bump_rear_traction": "Eq. B.26",
    "bump_force": "Eq. B.25",
    "bump_stability": "Eqs. B.8, B.9",
    "bump_clearance": "Eq. B.30",
    "ditch_front_traction": "Eq. B.36",
    "ditch_rear_traction": "Eq. B.49",
    "ditch_clearance": "Eq. B.54",
    "uphill_stress": "Eqs. C.5, C.6, C.10",
    "downhill_stress": "App. C",
    "crosshill_stress": "Eq. C.16",
    "bump_stress": "Eqs. C.21-C.26",
    "ditch_stress": "Eqs. C.27-C.32",
    "sinkage_limit": "Eq. A.5",
}
#: Table 3.3 names of the eight obstacle classes.
_CLASS_LABELS = {
    "usc": "uphill slopes, crossed",
    "usm": "uphill slopes, avoided",
    "dsc": "downhill slopes, crossed",
    "dsm": "downhill slopes, avoided",
    "bc": "bumps, crossed",
    "bm": "bumps, avoided",
    "dc": "ditches, crossed",
    "dm": "ditches, avoided",
}
_MASS_LABELS = {
    "payload": "Payload",
    "electronics": "Electronics",
    "thermal": "Thermal management",
    "chassis": "Chassis",
    "wheels": "Wheels",
    "motors": "Motors",
    "power": "Power supply",
    "solar": "solar panels",
    "battery": "battery",
    "management": "power management",
    "robot": "Robot",
}


def _display_unit(dim):
    """(display unit, factor from SI) for a :class:`rovsim.io.units.Dim`."""
    from rovsim.io import units as u

    table = [
        (u.ANGLE, "deg", 1.0 / u.DEG),
        (u.LENGTH, "m", 1.0),
        (u.MASS, "kg", 1.0),
        (u.TIME, "s", 1.0),
        (u.PRESSURE, "kPa", 1e-3),
        (u.FORCE, "N", 1.0),
        (u.POWER, "W", 1.0),
        (u.ACCEL, "m/s²", 1.0),
        (u.DENSITY, "kg/m³", 1.0),
        (u.UNIT_WEIGHT, "N/m³", 1.0),
        (u.FREQ, "1/s", 1.0),
        (u.AREAL_DENSITY, "1/m²", 1.0),
        (u.LINEAR_DENSITY, "1/m", 1.0),
        (u.SPECIFIC_ENERGY, "J/kg", 1.0),
        (u.IRRADIANCE, "W/m²", 1.0),
        (u.MASS_PER_AREA, "kg/m²", 1.0),
        (u.MASS_PER_POWER, "kg/W", 1.0),
        (u.SPEED, "m/s", 1.0),
    ]
    for d, unit, factor in table:
        if dim.close(d):
            return unit, factor
    return f"SI ({dim})", 1.0


def _mission_field_units() -> dict:
    """{section: {field: {"unit", "factor"}}} for the mission's fields (display only)."""
    from rovsim.io import mission as ms

    out: dict = {}
    for sec, (_cls, specs) in ms.FIELD_SPECS.items():
        out[sec] = {}
        for name, spec in specs.items():
            if spec.kind != "q":
                continue
            if callable(spec.dim):  # k_c, k_phi: unit depends on n
                unit = {"k_c": "N/m^(n+1)", "k_phi": "N/m^(n+2)"}.get(name, "SI")
                out[sec][name] = {"unit": unit, "factor": 1.0}
            else:
                unit, factor = _display_unit(spec.dim)
                out[sec][name] = {"unit": unit, "factor": factor}
    return out


def _meta() -> dict:
    """Names, units and labels the page needs, taken from the analytic modules."""
    from rovsim.model import eslv as es
    from rovsim.model import evaluation as ev
    from rovsim.model import robot as rb
    from rovsim.io import units as u

    dims = getattr(rb, "_DIMS", {})
    design = []
    for name in rb.DESIGN_VARIABLES:
        kind = "angle" if dims.get(name) is not None and dims[name].close(u.ANGLE) else "length"
        design.append({"key": name, "label": _DESIGN_LABELS.get(name, name), "kind": kind})
    constraints = [
        {"key": n, "label": n.replace("_", " ").capitalize(), "unit": ev.CONSTRAINT_UNITS.get(n, "-"),
         "origin": _CONSTRAINT_ORIGIN.get(n, "")}
        for n in ev.CONSTRAINTS
    ]
    classes = [{"key": c, "label": _CLASS_LABELS.get(c, c), "group": "K_c" if c in es.CROSS_CLASSES else "K_m"}
               for c in es.CLASSES]
    masses = [{"key": k, "label": _MASS_LABELS.get(k, k)} for k in ev.MASS_KEYS]
    power_parts = [{"key": k, "label": _MASS_LABELS[k]} for k in ("solar", "battery", "management")]
    return {
        "design_variables": design,
        "constraints": constraints,
        "classes": classes,
        "masses": masses,
        "power_parts": power_parts,
        "mission_units": _mission_field_units(),
        "conversions": {"inch_m": u.INCH, "deg_rad": u.DEG, "lbm_kg": u.LBM},
    }


# ----------------------------------------------------------------------------
# Reading results
# ----------------------------------------------------------------------------
def _finite_or_none(text: str):
    x = float(text)
    return x if math.isfinite(x) else None


def _resolve(path) -> Path:
    p = Path(path)
    if p.is_dir():
        for name in RESULT_FILES:
            if (p / name).is_file():
                return p / name
        found = sorted(x.name for x in p.iterdir())[:10]
        raise ExploreError(
            f"{p}: not a results directory: it holds neither {' nor '.join(RESULT_FILES)} "
            f"(write one with `rovsim tradespace ... --out DIR` or `rovsim run ... --out DIR`); "
            f"found: {', '.join(found) or 'nothing'}"
        )
    if p.is_file():
        return p
    raise ExploreError(f"{p}: no such results directory or file")


def _check(data) -> list[str]:
    """Problems that make a results file unusable (everything else is optional)."""
    problems = []
    if not isinstance(data, dict):
        return [f"the top level must be a JSON object, got {type(data).__name__}"]
    schema = data.get("schema")
    if schema is not None:
        ok = isinstance(schema, str) and any(schema.startswith(p) for p in _SCHEMA_PREFIXES)
        if not ok:
            problems.append(f"schema {schema!r} is not a results schema; allowed: "
                            + ", ".join(p + _SCHEMA_MAJOR for p in _SCHEMA_PREFIXES))
        elif schema.split("/", 1)[1] != _SCHEMA_MAJOR:
            problems.append(f"schema {schema!r} has a version this rovsim does not read; allowed: "
                            + ", ".join(p + _SCHEMA_MAJOR for p in _SCHEMA_PREFIXES))
    rec = data.get("recommendation")
    if rec is not None and not isinstance(rec, dict):
        problems.append(f"'recommendation' must be an object or null, got {_short(rec)}")
    teams = data.get("teams")
    if not isinstance(teams, list):
        problems.append(f"'teams' must be a list of team entries, got {_short(teams)}")
        return problems
    seen = set()
    for i, entry in enumerate(teams):
        if not isinstance(entry, dict):
            problems.append(f"teams[{i}] must be an object, got {_short(entry)}")
            continue
        r = entry.get("team")
        if isinstance(r, bool) or not isinstance(r, int) or r < 1:
            problems.append(f"teams[{i}].team = {_short(r)}: must be an integer team size >= 1")
            continue
        if r in seen:
            problems.append(f"teams[{i}].team = {r}: team size given twice")
        seen.add(r)
        for key in ("design", "margins", "masses_kg", "K_c", "K_m", "N_per_m", "T_hat_s", "simulation", "map_fidelity"):
            if entry.get(key) is not None and not isinstance(entry[key], dict):
                problems.append(f"teams[{i}].{key} must be an object or null, got {_short(entry[key])}")
    problems += _check_mixed(data.get("mixed"))
    return problems


# ----------------------------------------------------------------------------
# run.json's "mixed" block (a mission with [[team.types]]; rovsim.study.mixed_run.MixedRun.to_dict)
# ----------------------------------------------------------------------------
def _is_num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _is_count(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool) and x >= 0


class _Checker:
    """Collects problems of one nested block, each naming its path, the value and what is allowed."""

    def __init__(self):
        self.problems: list[str] = []

    def bad(self, path, value, allowed):
        self.problems.append(f"{path} = {_short(value)}: must be {allowed}")

    def obj(self, d, key, path) -> dict | None:
        """d[key] as an object (None when missing or null; a problem when it is anything else)."""
        v = d.get(key)
        if v is None:
            return None
        if not isinstance(v, dict):
            self.bad(f"{path}.{key}", v, "an object or null")
            return None
        return v

    def num(self, d, key, path, unit="s", lo=None, hi=None):
        v = d.get(key)
        if v is None:
            return
        rng = "" if lo is None else f" in [{lo:g}, {hi:g}]"
        if not _is_num(v) or (lo is not None and not lo <= v <= hi):
            self.bad(f"{path}.{key}", v, f"a number ({unit}){rng} or null")

    def ci(self, d, key, path, unit="s", lo=None, hi=None):
        v = d.get(key)
        if v is None:
            return
        rng = "" if lo is None else f" in [{lo:g}, {hi:g}]"
        ok = isinstance(v, list) and len(v) == 2 and all(
            x is None or (_is_num(x) and (lo is None or lo <= x <= hi)) for x in v)
        if not ok:
            self.bad(f"{path}.{key}", v, f"a [low, high] pair of numbers ({unit}){rng} or nulls, or null")

    def count(self, d, key, path):
        v = d.get(key)
        if v is not None and not _is_count(v):
            self.bad(f"{path}.{key}", v, "an integer >= 0 or null")

    def team(self, d, key, path):
        v = d.get(key)
        if v is not None and not (_is_count(v) and v >= 1):
            self.bad(f"{path}.{key}", v, "an integer team size >= 1 or null")

    def text(self, d, key, path):
        v = d.get(key)
        if v is not None and not isinstance(v, str):
            self.bad(f"{path}.{key}", v, "a string or null")

    def mean_ci(self, d, path):
        self.num(d, "mean_s", path)
        self.ci(d, "ci95_s", path)


def _check_mixed(mx) -> list[str]:
    """Problems of run.json's ``mixed`` block (None: no block, nothing to check).

    Only the parts the page reads are checked; every one may be missing or null
    (shown as undefined), but a part of the wrong kind is refused by name.
    """
    if mx is None:
        return []
    if not isinstance(mx, dict):
        return [f"'mixed' must be an object or null, got {_short(mx)}"]
    c = _Checker()
    c.team(mx, "around_team", "mixed")
    teams = mx.get("teams")
    if teams is not None and not isinstance(teams, list):
        c.bad("mixed.teams", teams, "a list of composition entries or null")
        teams = None
    for k, t in enumerate(teams or []):
        p = f"mixed.teams[{k}]"
        if not isinstance(t, dict):
            c.bad(p, t, "an object")
            continue
        if not isinstance(t.get("label"), str) or not t["label"]:
            c.bad(p + ".label", t.get("label"), 'a non-empty string (e.g. "best", "best_with_scout")')
        counts = t.get("counts")
        if not isinstance(counts, dict) or not counts:
            c.bad(p + ".counts", counts, "an object {robot type: count} with at least one type")
        else:
            for name, n in counts.items():
                if not _is_count(n):
                    c.bad(f"{p}.counts[{name!r}]", n, "an integer count >= 0")
        c.team(t, "team", p)
        c.num(t, "plan_time_b_s", p)
        rt = t.get("robot_types")
        if rt is not None and not (isinstance(rt, list) and all(isinstance(x, str) for x in rt)):
            c.bad(p + ".robot_types", rt, "a list of robot type names or null")
        sim = c.obj(t, "simulation", p)
        if sim is not None:
            c.mean_ci(sim, p + ".simulation")
            c.count(sim, "n", p + ".simulation")
            c.count(sim, "n_unfinished", p + ".simulation")
            r = c.obj(sim, "reasons", p + ".simulation")
            for why, n in (r or {}).items():
                if not _is_count(n):
                    c.bad(f"{p}.simulation.reasons[{why!r}]", n, "an integer count >= 0")
        f = c.obj(t, "map_fidelity", p)
        if f is not None:
            q = p + ".map_fidelity"
            c.mean_ci(f, q)
            c.num(f, "p_complete", q, "probability", 0.0, 1.0)
            segs = c.obj(f, "segments", q)
            for name in (segs or {}):
                s = c.obj(segs, name, q + ".segments")
                if s is not None:
                    c.count(s, "n", f"{q}.segments.{name}")
                    c.num(s, "eslv_m_s", f"{q}.segments.{name}", "m/s")
                    cnt = c.obj(s, "counts", f"{q}.segments.{name}")
                    for st in ("ok", "blocked", "unresolved"):
                        c.count(cnt or {}, st, f"{q}.segments.{name}.counts")
            comp = c.obj(f, "composed", q)
            pc = c.obj(comp or {}, "p_complete", q + ".composed")
            if pc is not None:
                c.ci(pc, "p_complete_ci95", q + ".composed.p_complete", "probability", 0.0, 1.0)
            fail = c.obj(f, "failures", q)
            if fail is not None:
                c.num(fail, "p_complete", q + ".failures", "probability", 0.0, 1.0)
                c.ci(fail, "p_complete_ci95", q + ".failures", "probability", 0.0, 1.0)
            sc = c.obj(f, "scouting", q)
            if sc is not None:
                c.mean_ci(sc, q + ".scouting")
                c.count(sc, "segments", q + ".scouting")
                c.num(sc, "sensing_radius_m", q + ".scouting", "m")
                idle = c.obj(sc, "scouts_idle", q + ".scouting")
                if idle is not None:
                    c.mean_ci(idle, q + ".scouting.scouts_idle")
                    c.num(idle, "scouting_gain_s", q + ".scouting.scouts_idle")
                    c.num(idle, "scouting_gain_relative", q + ".scouting.scouts_idle", "fraction")
                aware = c.obj(sc, "scout_aware", q + ".scouting")
                if aware is not None:
                    c.mean_ci(aware, q + ".scouting.scout_aware")
                    c.num(aware, "knowledge_factor", q + ".scouting.scout_aware", "fraction", 0.0, 1.0)
        rel = c.obj(t, "reliability", p)
        if rel is not None:
            c.num(rel, "p_complete", p + ".reliability", "probability", 0.0, 1.0)
    home = c.obj(mx, "homogeneous", "mixed")
    if home is not None:
        c.team(home, "team", "mixed.homogeneous")
        c.mean_ci(home, "mixed.homogeneous")
        c.num(home, "p_complete", "mixed.homogeneous", "probability", 0.0, 1.0)
        c.text(home, "source", "mixed.homogeneous")
        sens = c.obj(home, "sensing_no_scout", "mixed.homogeneous")
        if sens is not None:
            c.mean_ci(sens, "mixed.homogeneous.sensing_no_scout")
    comp = c.obj(mx, "comparison", "mixed")
    for label in (comp or {}):
        e = c.obj(comp, label, "mixed.comparison")
        if e is not None:
            for key in ("mean_s", "homogeneous_mean_s", "difference_s"):
                c.num(e, key, f"mixed.comparison.{label}")
            c.num(e, "relative", f"mixed.comparison.{label}", "fraction")
    notes = mx.get("notes")
    if notes is not None and not (isinstance(notes, list) and all(isinstance(n, str) for n in notes)):
        c.bad("mixed.notes", notes, "a list of strings or null")
    c.obj(mx, "seconds", "mixed")
    return c.problems


def _short(x) -> str:
    s = repr(x)
    return s if len(s) <= 60 else s[:57] + "..."


@dataclass(frozen=True)
class ResultsSet:
    """One loaded results file.

    Attributes
    ----------
    label : str
        Name shown in the page's legends (default: the directory's name).
    path : str
        The JSON file that was read.
    kind : str
        ``"run"`` (has simulated completion times) or ``"tradespace"``.
    data : dict
        The file's content, with non-finite numbers replaced by None.
    """

    label: str
    path: str
    kind: str
    data: dict = field(repr=False)

    @property
    def teams(self) -> list:
        """The team entries, as in the file."""
        return list(self.data.get("teams", []))

    def to_dict(self) -> dict:
        return {"label": self.label, "path": self.path, "kind": self.kind, "data": self.data}


def load_results(path, label: str | None = None) -> ResultsSet:
    """Read one results directory (``run.json`` preferred over ``tradespace.json``) or file.

    Parameters
    ----------
    path : str or Path
        A directory written by ``rovsim tradespace``/``rovsim run``, or its JSON file.
    label : str, optional
        Name for the page; default: the directory's name.

    Raises
    ------
    ExploreError
        Missing path, no results file, invalid JSON, wrong schema, or no usable
        ``teams`` list; the message names the file and every problem.
    """
    f = _resolve(path)
    try:
        text = f.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ExploreError(f"{f}: cannot read: {exc}") from None
    try:
        # NaN / Infinity / -Infinity (which Python's json writes) and overflowing numbers (1e999)
        # become None: the page holds strict JSON.
        data = json.loads(text, parse_constant=lambda _name: None, parse_float=_finite_or_none)
    except json.JSONDecodeError as exc:
        raise ExploreError(f"{f}: not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})") from None
    problems = _check(data)
    if problems:
        raise ExploreError(f"{f}: {len(problems)} problem(s):\n" + "\n".join(f"  - {p}" for p in problems))
    has_sim = any(isinstance(t, dict) and isinstance(t.get("simulation"), dict) for t in data["teams"])
    schema = data.get("schema") or ""
    kind = "run" if (f.name == "run.json" or schema.startswith("rovsim.run/") or has_sim) else "tradespace"
    if label is None:
        label = f.parent.name if f.name in RESULT_FILES else f.stem
        label = label or str(f)
    return ResultsSet(label=str(label), path=str(f), kind=kind, data=data)


# ----------------------------------------------------------------------------
# Building the page
# ----------------------------------------------------------------------------
def _unique_labels(labels: list[str]) -> list[str]:
    out, count = [], {}
    for lab in labels:
        count[lab] = count.get(lab, 0) + 1
    seen: dict = {}
    for lab in labels:
        if count[lab] > 1:
            seen[lab] = seen.get(lab, 0) + 1
            out.append(f"{lab} ({seen[lab]})")
        else:
            out.append(lab)
    return out


def page_data(runs, title: str | None = None) -> dict:
    """The data block embedded in the page: ``{"schema", "title", "rovsim_version", "meta", "runs"}``.

    ``runs[i]`` is :meth:`ResultsSet.to_dict`, whose ``data`` is the results
    file verbatim (non-finite numbers as null).
    """
    from rovsim import __version__

    runs = list(runs)
    return {
        "schema": DATA_SCHEMA,
        "title": title or "rovsim tradespace explorer",
        "rovsim_version": __version__,
        "meta": _meta(),
        "runs": [r.to_dict() for r in runs],
    }


def _script_json(obj) -> str:
    """JSON safe inside a ``<script>`` element: no ``<``, ``>``, ``&`` or line separators."""
    text = json.dumps(obj, allow_nan=False, ensure_ascii=False, separators=(",", ":"))
    for ch, esc in (("<", "\\u003c"), (">", "\\u003e"), ("&", "\\u0026"), ("\u2028", "\\u2028"), ("\u2029", "\\u2029")):
        text = text.replace(ch, esc)
    return text


def _html_text(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _asset(name: str) -> str:
    return resources.files("rovsim.report").joinpath("explorer_assets", name).read_text(encoding="utf-8")


_SLOT_RE = re.compile(r"\{\{ROVSIM_(CSS|JS|DATA|TITLE)\}\}")


def _render(data: dict) -> str:
    template, css, js = (_asset(n) for n in _ASSETS)
    for name, text in (("explorer.css", css), ("explorer.js", js)):
        if re.search(r"</(script|style)", text, re.I):  # would end the inline element early
            raise RuntimeError(f"explorer asset {name} contains a closing </script> or </style> tag")
    slots = {"CSS": css, "JS": js, "DATA": _script_json(data), "TITLE": _html_text(data["title"])}
    # One pass, so text inserted into one slot is never scanned for another.
    return _SLOT_RE.sub(lambda m: slots[m.group(1)], template)


@dataclass(frozen=True)
class ExplorerPage:
    """A built explorer page.

    Attributes
    ----------
    runs : tuple of ResultsSet
        The loaded results, in legend order.
    data : dict
        The embedded data block (:func:`page_data`).
    html : str
        The whole self-contained page.
    """

    runs: tuple
    data: dict = field(repr=False)
    html: str = field(repr=False)

    def write(self, path) -> Path:
        """Write the page to ``path`` (parent folders are created; replaced atomically)."""
        p = Path(path)
        if p.is_dir():
            raise ExploreError(f"--out {p}: is a directory; give a file name such as {p / 'explorer.html'}")
        try:
            p.parent.mkdir(parents=True, exist_ok=True)
            tmp = p.with_name(p.name + ".tmp")
            tmp.write_text(self.html, encoding="utf-8")
            os.replace(tmp, p)
        except OSError as exc:
            raise ExploreError(f"--out {p}: cannot write: {exc}") from None
        return p

    def to_dict(self) -> dict:
        return self.data


def build_page(results, labels=None, title: str | None = None) -> ExplorerPage:
    """Build the explorer page from results directories/files (or :class:`ResultsSet` objects).

    Parameters
    ----------
    results : iterable of str, Path or ResultsSet
        One entry per run, in legend order.
    labels : sequence of str, optional
        One legend name per run (default: directory names, made unique).
    title : str, optional
        Page title.
    """
    items = list(results)
    if not items:
        raise ExploreError("no results given: name at least one results directory")
    if labels is not None:
        labels = list(labels)
        if len(labels) != len(items):
            raise ExploreError(f"--label given {len(labels)} time(s) for {len(items)} results director(ies); "
                               "give one label per RESULTS_DIR, or none")
    runs = [x if isinstance(x, ResultsSet) else load_results(x) for x in items]
    names = labels if labels is not None else _unique_labels([r.label for r in runs])
    runs = tuple(ResultsSet(label=n, path=r.path, kind=r.kind, data=r.data) for n, r in zip(names, runs))
    data = page_data(runs, title=title)
    return ExplorerPage(runs=runs, data=data, html=_render(data))


def extract_page_data(html: str) -> dict:
    """The data block embedded in an explorer page (inverse of the embedding in :func:`build_page`)."""
    m = re.search(r'<script type="application/json" id="' + _DATA_ID + r'">(.*?)</script>', html, re.S)
    if not m:
        raise ExploreError("not a rovsim explorer page: no embedded data block")
    return json.loads(m.group(1))


# ----------------------------------------------------------------------------
# Serving on localhost
# ----------------------------------------------------------------------------
def make_server(page: bytes, port: int = 0, host: str = "127.0.0.1"):
    """An ``http.server`` that serves ``page`` at ``/`` (and ``/explorer.html``) on localhost only.

    Parameters
    ----------
    page : bytes
        The HTML page.
    port : int
        TCP port; 0 picks a free one (read it from ``server.server_address``).
    host : str
        Must be a loopback address; the explorer never listens on a network.
    """
    import http.server
    import ipaddress

    try:
        loopback = ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = host == "localhost"
    if not loopback:
        raise ExploreError(f"--serve: host {host!r} is not a loopback address; the explorer serves on 127.0.0.1 only")
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ExploreError(f"--port {port!r}: must be an integer from 0 to 65535 (0: any free port)")

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):  # noqa: N802 (http.server API)
            if self.path.split("?", 1)[0] not in ("/", "/index.html", "/explorer.html"):
                self.send_error(404, "the explorer serves one page, at /")
                return
            self.send_response(200)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.send_header("Content-Length", str(len(page)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(page)

        def log_message(self, fmt, *args):  # keep the terminal quiet
            pass

    try:
        return http.server.ThreadingHTTPServer((host, port), Handler)
    except OSError as exc:
        raise ExploreError(f"--serve: cannot listen on {host}:{port}: {exc}") from None


def serve(server, open_browser: bool = True, announce=print) -> str:
    """Serve until interrupted (Ctrl-C) or ``server.shutdown()``; open the page in a browser first.

    Parameters
    ----------
    server : http.server.HTTPServer
        From :func:`make_server`.
    open_browser : bool
        Open the page with :mod:`webbrowser` (a failure to find a browser is not an error).
    announce : callable
        Called once with a line naming the URL.

    Returns
    -------
    str
        The URL that was served.
    """
    import webbrowser

    host, port = server.server_address[:2]
    url = f"http://{host}:{port}/"
    announce(f"serving the explorer at {url} (localhost only); press Ctrl-C to stop")
    if open_browser:
        try:
            webbrowser.open(url)
        except webbrowser.Error:
            announce("no web browser found; open the URL yourself")
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
    return url
