"""Design files and result references: reuse an optimal design from a results directory.

A *design file* is TOML with the ten Table 3.1 variables, each a string with
its unit (README, "Mission files"); :func:`design_toml` writes one in that
format, SI units at full precision, so reading it back gives the same numbers.
``rovsim run --out DIR`` and ``rovsim tradespace --out DIR`` write every
optimal design as ``DIR/designs/team_XX.toml`` (:func:`write_design_files`).

Wherever a design is asked for (``--design``), :func:`resolve_design` accepts

* a named design (``thesis-table-4.3``) or a design file, as before;
* a *result reference* ``DIR:R`` (``out/mars:16``): team R's optimal design
  in the results directory DIR (its ``run.json`` or ``tradespace.json``);
* ``DIR`` alone: the team given with ``--team``, or else the run's simulated
  best team (``run.json``) or CESLV best team (``tradespace.json``).

Units: SI (m, rad) in the files and in :class:`rovsim.model.robot.RobotDesign`.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

from rovsim.io.mission import MissionError
from rovsim.model.robot import DESIGN_VARIABLES, NAMED_DESIGNS, RobotDesign

__all__ = ["DesignChoice", "design_toml", "write_design_files", "design_file_name", "resolve_design", "RESULT_FILES"]

#: Results files a reference may point into, in order of preference.
RESULT_FILES = ("run.json", "tradespace.json")
_ANGLES = ("theta_up", "theta_dn")
_REF = re.compile(r"^(?P<dir>.+):(?P<team>\d+)$")


@dataclass(frozen=True)
class DesignChoice:
    """A design and where it came from.

    Attributes
    ----------
    design : RobotDesign
    source : str
        In words: ``"named design thesis-table-4.3"``, ``"file d.toml"``,
        ``"team 16 of out/mars/run.json"``.
    team : int or None
        The team size the design was optimised for (result references only).
    """

    design: RobotDesign
    source: str
    team: int | None = None


def design_file_name(team: int) -> str:
    """``team_XX.toml`` (two digits, like the run's ``sim/team_XX`` folders)."""
    return f"team_{int(team):02d}.toml"


def design_toml(design: RobotDesign, comments=()) -> str:
    """The design-file text of ``design``: lengths in m, angles in rad, every value exact (``repr``).

    ``comments`` are written as ``#`` lines at the top (what the design is, its CESLV, ...).
    """
    lines = [f"# {c}" for c in comments]
    lines.append("[design]")
    for name in DESIGN_VARIABLES:
        v = float(getattr(design, name))
        unit = "rad" if name in _ANGLES else "m"
        lines.append(f'{name} = "{v!r} {unit}"')
    return "\n".join(lines) + "\n"


def write_design_files(entries, directory) -> list:
    """Write ``directory/designs/team_XX.toml`` for every feasible team entry; return the paths.

    Parameters
    ----------
    entries : iterable of dict
        Team entries of a tradespace/run JSON document (``team``, ``feasible``,
        ``design`` in SI, ``ceslv_m_s``, ``eslv_m_s``, ``masses_kg``, optional
        ``simulation``).
    directory : path
        The results directory.
    """
    out = Path(directory) / "designs"
    paths = []
    for e in entries:
        if not e.get("feasible") or not isinstance(e.get("design"), dict):
            continue
        r = int(e["team"])
        d = RobotDesign.from_mapping(e["design"], source=f"team {r}")
        notes = [f"Optimal design for a team of {r} robots (rovsim; Table 3.1 variables, SI units).",
                 f"CESLV {e.get('ceslv_m_s', math.nan):.6g} m/s, ESLV {e.get('eslv_m_s', math.nan):.6g} m/s"
                 + (f", robot mass {e['masses_kg']['robot']:.6g} kg" if isinstance(e.get("masses_kg"), dict) else "") + "."]
        ct = (e.get("simulation") or {}).get("completion_time_s") or {}
        if ct.get("mean") is not None:
            notes.append(f"Simulated completion time: mean {ct['mean'] / 3600:.4f} h over {ct.get('n_finished', ct.get('n'))}"
                         f" finished replicates (95 % CI {ct['ci95_low'] / 3600:.4f}-{ct['ci95_high'] / 3600:.4f} h)"
                         if ct.get("ci95_low") is not None else
                         f"Simulated completion time: mean {ct['mean'] / 3600:.4f} h.")
        notes.append(f"Use it with --design {design_file_name(r)} or --design RESULTS_DIR:{r}.")
        out.mkdir(parents=True, exist_ok=True)
        p = out / design_file_name(r)
        p.write_text(design_toml(d, notes), encoding="utf-8")
        paths.append(p)
    return paths


def _results_file(directory: Path) -> Path | None:
    if directory.is_file() and directory.suffix == ".json":
        return directory
    for name in RESULT_FILES:
        if (directory / name).is_file():
            return directory / name
    return None


def _from_results(path: Path, team, text: str) -> DesignChoice:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise MissionError(text, [("--design", f"cannot read results file {path}: {exc}")]) from None
    entries = {e.get("team"): e for e in doc.get("teams", []) if isinstance(e, dict)}
    why = ""
    if team is None:
        if doc.get("best_team_simulated") is not None:
            team, why = doc["best_team_simulated"], " (the run's simulated best team)"
        elif doc.get("best_team_ceslv", doc.get("best_team")) is not None:
            team, why = doc.get("best_team_ceslv", doc.get("best_team")), " (the highest CESLV)"
        else:
            raise MissionError(text, [("--design", f"{path} names no best team; give one, e.g. {text}:12")])
    team = int(team)
    e = entries.get(team)
    feasible = sorted(r for r, x in entries.items() if isinstance(r, int) and x.get("feasible") and x.get("design"))
    if e is None or not e.get("feasible") or not isinstance(e.get("design"), dict):
        state = "has no team" if e is None else "has no feasible design for team"
        raise MissionError(text, [("--design", f"{path} {state} {team}; teams with a design: "
                                               f"{', '.join(map(str, feasible)) or 'none'}")])
    return DesignChoice(RobotDesign.from_mapping(e["design"], source=f"{path} team {team}"), f"team {team} of {path}{why}", team)


def resolve_design(text, team=None) -> DesignChoice:
    """The design a ``--design`` argument names (module docstring lists the forms).

    Parameters
    ----------
    text : str
        Named design, design file, ``DIR:R`` or ``DIR``.
    team : int or None
        With a bare ``DIR``: which team's design (default: the run's best).
    """
    text = str(text)
    if text in NAMED_DESIGNS:
        return DesignChoice(NAMED_DESIGNS[text], f"named design {text}")
    p = Path(text)
    if p.is_file() and p.suffix != ".json":
        return DesignChoice(RobotDesign.from_file(p), f"file {p}")
    m = _REF.match(text)
    if m and not p.exists():
        d = Path(m.group("dir"))
        f = _results_file(d)
        if f is None:
            raise MissionError(text, [("--design", f"{d} holds no {' or '.join(RESULT_FILES)} (a result reference is "
                                                   "RESULTS_DIR:TEAM, e.g. out/mars:16)")])
        return _from_results(f, int(m.group("team")), text)
    if p.exists():
        f = _results_file(p)
        if f is not None:
            return _from_results(f, team, text)
        raise MissionError(text, [("--design", f"{p} is a directory without {' or '.join(RESULT_FILES)}")])
    raise MissionError(text, [("--design", "not a design file, not a result reference (RESULTS_DIR:TEAM, e.g. out/mars:16) "
                                           f"and not a named design (named: {', '.join(NAMED_DESIGNS)})")])
