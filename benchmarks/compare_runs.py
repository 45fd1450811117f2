"""Compare the results of two ``rovsim run`` output directories, wall times aside.

    python benchmarks/compare_runs.py OLD_DIR NEW_DIR

A refactoring that must not change any result (the split of ``rovsim/sim``,
the analysis layer) is checked by running the default job before and after
and comparing the two directories with this script.  It compares

* ``run.json`` and ``tradespace.json`` value by value, ignoring the wall-time
  keys (``elapsed_s``, ``seconds``, ``created``, ``wall_s``) and reading each directory's
  own path in a string as ``<out>``;
* ``run.csv``, ``tradespace.csv``, every ``designs/*.toml``, ``gantt_*.csv``
  and ``map_*.json`` byte for byte;
* every replicate table (``sim/*/replicates.csv``, ``sim_map/*/replicates.csv``,
  ``sim_fidelity/*/replicates.csv``, ...)
  row by row after sorting by replicate (a pool stores replicates in the order
  they finish), on the columns both tables have; columns only one table has
  are listed as a schema change.

The store manifests are not compared (they hold creation times and the work
function's import path).  Exit status 0 when everything compared is equal,
1 otherwise; every difference is printed.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

#: Keys whose values are wall-clock measurements or timestamps.
WALL_KEYS = {"elapsed_s", "seconds", "created", "wall_s"}


def _relative(x, root: str):
    """``x`` with the output directory's path replaced by ``<out>`` in every string (paths differ between runs)."""
    if isinstance(x, str):
        return x.replace(root, "<out>")
    if isinstance(x, dict):
        return {k: _relative(v, root) for k, v in x.items()}
    if isinstance(x, list):
        return [_relative(v, root) for v in x]
    return x


def _diff_json(a, b, where: str, out: list) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in WALL_KEYS:
                continue
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only in {'new' if k in b else 'old'}")
                continue
            _diff_json(a[k], b[k], f"{where}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{where}: length {len(a)} != {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            _diff_json(x, y, f"{where}[{i}]", out)
    elif isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return
    elif a != b or type(a) is not type(b):
        out.append(f"{where}: {a!r} != {b!r}")


def _read_table(path: Path) -> tuple[list, list]:
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    i = head.index("replicate") if "replicate" in head else 0
    body.sort(key=lambda r: int(r[i]))
    return head, body


def _diff_table(a: Path, b: Path, name: str, out: list, notes: list) -> None:
    ha, ra = _read_table(a)
    hb, rb = _read_table(b)
    only_a, only_b = [c for c in ha if c not in hb], [c for c in hb if c not in ha]
    if only_a or only_b:
        notes.append(f"{name}: schema change: removed {only_a}, added {only_b}")
    if len(ra) != len(rb):
        out.append(f"{name}: {len(ra)} rows != {len(rb)} rows")
        return
    common = [c for c in ha if c in hb]
    ia, ib = [ha.index(c) for c in common], [hb.index(c) for c in common]
    for x, y in zip(ra, rb):
        for c, i, j in zip(common, ia, ib):
            if x[i] != y[j]:
                out.append(f"{name}: replicate row {x[0]}, column {c}: {x[i]} != {y[j]}")


def compare(old: Path, new: Path) -> tuple[list, list]:
    """(differences, notes) between two run directories."""
    out, notes = [], []
    for name in ("run.json", "tradespace.json"):
        if (old / name).exists() or (new / name).exists():
            if not ((old / name).exists() and (new / name).exists()):
                out.append(f"{name}: present in only one directory")
                continue
            _diff_json(_relative(json.loads((old / name).read_text()), str(old)),
                       _relative(json.loads((new / name).read_text()), str(new)), name, out)
    exact = sorted({p.relative_to(old).as_posix() for pat in ("run.csv", "tradespace.csv", "designs/*.toml", "gantt_*.csv", "map_*.json")
                    for p in old.glob(pat)} | {p.relative_to(new).as_posix() for pat in ("run.csv", "tradespace.csv", "designs/*.toml",
                                                                                           "gantt_*.csv", "map_*.json") for p in new.glob(pat)})
    for rel in exact:
        a, b = old / rel, new / rel
        if not (a.exists() and b.exists()):
            out.append(f"{rel}: present in only one directory")
        elif a.read_bytes() != b.read_bytes():
            out.append(f"{rel}: contents differ")
    tables = sorted({p.relative_to(old).as_posix() for p in old.glob("sim*/*/replicates.csv")}
                    | {p.relative_to(new).as_posix() for p in new.glob("sim*/*/replicates.csv")})
    for rel in tables:
        a, b = old / rel, new / rel
        if not (a.exists() and b.exists()):
            out.append(f"{rel}: present in only one directory")
        else:
            _diff_table(a, b, rel, out, notes)
    return out, notes


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    args = ap.parse_args(argv)
    diffs, notes = compare(args.old, args.new)
    for n in notes:
        print("note:", n)
    for d in diffs[:200]:
        print("DIFF:", d)
    if len(diffs) > 200:
        print(f"... and {len(diffs) - 200} more differences")
    print(f"{len(diffs)} difference(s)" if diffs else "identical (wall times aside)")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
