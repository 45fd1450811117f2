"""``--set`` overrides: ``KEY=VALUE`` parsing and their application to a raw mission file.

:func:`load_mission(path, overrides=...) <rovsim.io.loader.load_mission>`
applies them to the TOML-decoded file before it is validated, so an override
is checked exactly like a value written in the file.
"""

from __future__ import annotations

import copy
import tomllib
from typing import Any

from rovsim.io.mission_error import MissionError
from rovsim.io.fields import FIELD_SPECS, TOP_KEYS, unit_suffix_key

__all__ = ["parse_override", "apply_overrides"]


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``KEY=VALUE`` from ``--set``.  VALUE is read as a TOML value when it
    parses as one (``0.8``, ``true``, ``"20 deg"``), otherwise as a string."""
    if "=" not in text:
        raise MissionError("--set", [(text, "expected KEY=VALUE, e.g. terrain.slope_sigma=\"20 deg\"")])
    key, _, value = text.partition("=")
    key, value = key.strip(), value.strip()
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    return key, parsed


def apply_overrides(raw: dict, overrides) -> tuple[dict, list[tuple[str, str]]]:
    """A copy of the raw mission ``raw`` with the ``(key, value)`` ``overrides`` written in.

    Each key is ``SECTION.FIELD`` (any unit-suffixed spelling; it replaces
    every other spelling of the same field in the file) or a top-level string
    (``name``, ``source``).  ``terrain.rock_abundance`` replaces the file's
    ``bump_L`` and ``bump_s``, and an explicit bump parameter replaces a
    file's rock abundance.  Returns the new raw dict and the problems of
    unknown keys as ``(field, message)`` pairs.
    """
    raw = copy.deepcopy(raw)
    problems = []
    for key, value in overrides:
        parts = key.split(".")
        if len(parts) == 1 and key in TOP_KEYS:
            raw[key] = value
            continue
        if len(parts) != 2 or parts[0] not in FIELD_SPECS:
            problems.append((f"--set {key}", f"must be SECTION.FIELD with SECTION one of {', '.join(FIELD_SPECS)}"))
            continue
        sec, name = parts
        specs = FIELD_SPECS[sec][1]
        target = raw.setdefault(sec, {})
        if (sec, name) == ("terrain", "rock_abundance"):
            # Describing the rocks by their abundance replaces the file's bump_L and bump_s.
            for k in list(target):
                if k in ("bump_L", "bump_s") or unit_suffix_key(k, ("bump_L", "bump_s")):
                    del target[k]
            target[name] = value
            continue
        if sec == "terrain" and (name in ("bump_L", "bump_s") or unit_suffix_key(name, ("bump_L", "bump_s"))):
            target.pop("rock_abundance", None)  # an explicit bump parameter replaces a file's rock abundance
        hit = None if name in specs else unit_suffix_key(name, specs)
        if name not in specs and not hit:
            problems.append((f"--set {key}", f"unknown field (allowed: {', '.join(specs)})"))
            continue
        base = hit[0] if hit else name
        # Remove any other spelling of the same field.
        for k in list(target):
            if k == base or (unit_suffix_key(k, [base]) is not None):
                del target[k]
        target[name] = value
    return raw, problems

