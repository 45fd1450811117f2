"""benchmarks/compare_runs.py: the check that a refactoring left the main job's results unchanged.

Truths: two directories written with the same values compare identical whatever their paths, wall times and
the order in which replicates were stored; one changed value, one changed design file or one missing replicate
is found and named.
"""

from __future__ import annotations

import json
from pathlib import Path

from _script_loader import load_module

compare = load_module(Path(__file__).resolve().parents[1] / "benchmarks" / "compare_runs.py").compare


def _write(d: Path, *, time=1.0, elapsed=3.0, rows=((0, "10.5"), (1, "11.25")), design="B = \"1 m\"\n", extra_col=False):
    (d / "designs").mkdir(parents=True)
    (d / "sim" / "team_02").mkdir(parents=True)
    (d / "run.json").write_text(json.dumps({"elapsed_s": elapsed, "seconds": {"x": elapsed},
                                            "teams": [{"team": 2, "store": str(d / "sim" / "team_02"), "mean_s": time}]}))
    (d / "run.csv").write_text("team,mean_s\n2,%r\n" % time)
    (d / "designs" / "team_02.toml").write_text(design)
    head = "replicate,mission_time_s" + (",certificate" if extra_col else "")
    body = "".join(f"{i},{t}" + (",-1" if extra_col else "") + "\n" for i, t in rows)
    (d / "sim" / "team_02" / "replicates.csv").write_text(head + "\n" + body)


def test_same_results_compare_identical_across_paths_wall_times_and_store_order(tmp_path):
    _write(tmp_path / "a")
    _write(tmp_path / "b", elapsed=99.0, rows=((1, "11.25"), (0, "10.5")))
    assert compare(tmp_path / "a", tmp_path / "b") == ([], [])


def test_a_changed_value_design_or_replicate_is_found(tmp_path):
    _write(tmp_path / "a")
    _write(tmp_path / "b", time=1.5)
    diffs, _ = compare(tmp_path / "a", tmp_path / "b")
    assert any("mean_s" in d for d in diffs) and any(d.startswith("run.csv") for d in diffs)
    _write(tmp_path / "c", design="B = \"2 m\"\n")
    diffs, _ = compare(tmp_path / "a", tmp_path / "c")
    assert diffs == ["designs/team_02.toml: contents differ"]
    _write(tmp_path / "d", rows=((0, "10.5"), (1, "11.5")))
    diffs, _ = compare(tmp_path / "a", tmp_path / "d")
    assert diffs == ["sim/team_02/replicates.csv: replicate row 1, column mission_time_s: 11.25 != 11.5"]
    _write(tmp_path / "e", rows=((0, "10.5"),))
    assert compare(tmp_path / "a", tmp_path / "e")[0] == ["sim/team_02/replicates.csv: 2 rows != 1 rows"]


def test_a_new_column_is_a_schema_note_not_a_difference(tmp_path):
    _write(tmp_path / "a")
    _write(tmp_path / "b", extra_col=True)
    diffs, notes = compare(tmp_path / "a", tmp_path / "b")
    assert diffs == [] and notes == ["sim/team_02/replicates.csv: schema change: removed [], added ['certificate']"]
