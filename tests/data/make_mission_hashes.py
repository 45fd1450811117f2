"""Write tests/data/mission_hashes.json: the results-store content hash and a hash of every field value of every
missions/*.toml.

Run at a commit *before* a change to the mission loader (the shipped file was made at b7cb78a, before robot types
existed); tests/test_team_types.py checks that the loader still gives the same values for every file hashed then.
The field hash covers the fields recorded in the file (those that existed then), so a field added later with a
default does not change it; the content hash is the results store's own (rovsim.runtime.store.content_hash).
Usage: PYTHONPATH=. python tests/data/make_mission_hashes.py
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import subprocess
from pathlib import Path

from rovsim.io.loader import Mission, load_mission
from rovsim.runtime.store import content_hash

ROOT = Path(__file__).resolve().parents[2]
#: Provenance, not values (the path is the machine's).
PROVENANCE = ("path", "overrides", "changes")


def fields_hash(mission, names: dict) -> str:
    """SHA-256 of the repr of the named values (repr of a float is exact: equal hash, equal values)."""
    parts = []
    for top in sorted(names):
        value = getattr(mission, top)
        if names[top] is None:
            parts.append((top, repr(value)))
        else:
            parts.append((top, tuple((n, repr(getattr(value, n))) for n in names[top])))
    return hashlib.sha256(repr(parts).encode("utf-8")).hexdigest()


def main():
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    probe = load_mission(ROOT / "missions" / "mars_viking1.toml")
    names = {}
    for f in dataclasses.fields(Mission):
        if f.name in PROVENANCE:
            continue
        v = getattr(probe, f.name)
        names[f.name] = [g.name for g in dataclasses.fields(v)] if dataclasses.is_dataclass(v) else None
    out = {"commit": commit, "fields": names, "missions": {}}
    for p in sorted((ROOT / "missions").glob("*.toml")):
        m = load_mission(p)
        out["missions"][p.name] = {"content_hash": content_hash(m), "fields_sha256": fields_hash(m, names)}
    (ROOT / "tests" / "data" / "mission_hashes.json").write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    main()
