"""The results store: append-only CSV + manifest, torn lines, refusal to mix runs,
and resume after SIGKILL / Ctrl-C (rovsim.runtime.store, rovsim.runtime.parallel.run_replicates).

Truths used here: the values written (exact round trip of IEEE doubles,
compared by their bits), pandas' and numpy's own CSV readers, direct serial
calls of the work function (the uninterrupted run), and a log of which
replicates each session actually computed.
"""

from __future__ import annotations

import json
import os
import signal
import struct
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import _parallel_helpers as helpers
from rovsim import __version__, load_mission
from rovsim.io.mission import MISSIONS_DIR
from rovsim.runtime.parallel import run_replicates
from _workloads import synthetic_params, synthetic_traverse
from rovsim.runtime.store import (
    MANIFEST_NAME,
    TABLE_NAME,
    RecordError,
    ResultsStore,
    StoreBusyError,
    StoreError,
    StoreMismatchError,
    content_hash,
    describe_inputs,
    normalise_record,
    read_results,
)

MISSION_FILE = MISSIONS_DIR / "mars_viking1.toml"
MISSION = load_mission(MISSION_FILE)
PARAMS = synthetic_params(MISSION, distance=500.0)
SEED = {"entropy": 1, "spawn_key": [], "pool_size": 4}


def reference(params, seed, n):
    children = np.random.SeedSequence(seed).spawn(n)
    return [normalise_record(synthetic_traverse(children[i], params), i) for i in range(n)]


def _inputs(params=PARAMS, seed=SEED, fn=synthetic_traverse):
    return describe_inputs(fn, params, seed)


def _bits(x):
    return struct.pack("<d", x) if isinstance(x, float) else x


# ----------------------------------------------------------------------------
# Round trip and readers
# ----------------------------------------------------------------------------
scalars = st.one_of(st.floats(allow_nan=False, width=64), st.integers(-(2**70), 2**70), st.booleans())


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(rows=st.lists(st.tuples(scalars, scalars), min_size=1, max_size=8))
def test_values_round_trip_bit_for_bit(tmp_path_factory, rows):
    d = tmp_path_factory.mktemp("rt")
    inputs, missions = _inputs()
    with ResultsStore.open(d, inputs, missions=missions) as store:
        store.append([(i, normalise_record({"a": a, "b": b}, i)) for i, (a, b) in enumerate(rows)])
    back = read_results(d)
    for i, (a, b) in enumerate(rows):
        rec = back.records[i]
        # Expected value: the value written (bools are stored as 0/1), compared bit for bit.
        assert _bits(rec["a"]) == _bits(int(a) if isinstance(a, bool) else a)
        assert _bits(rec["b"]) == _bits(int(b) if isinstance(b, bool) else b)


def test_non_finite_floats_round_trip(tmp_path):
    inputs, missions = _inputs()
    with ResultsStore.open(tmp_path, inputs, missions=missions) as store:
        store.append([(0, {"x": float("nan"), "y": float("inf"), "z": -float("inf")})])
    rec = read_results(tmp_path).records[0]
    assert np.isnan(rec["x"]) and rec["y"] == np.inf and rec["z"] == -np.inf


def test_pandas_and_numpy_read_the_table_directly(tmp_path):
    res = run_replicates(synthetic_traverse, PARAMS, 21, 12, executor="serial", store=tmp_path, progress=False)
    table = tmp_path / TABLE_NAME
    arr = np.genfromtxt(table, delimiter=",", names=True)
    order = np.argsort(arr["replicate"])
    assert np.array_equal(arr["replicate"][order], np.arange(12))
    assert np.array_equal(arr["time"][order], [r["time"] for r in res])  # exact: repr round-trips doubles
    pd = pytest.importorskip("pandas")
    df = pd.read_csv(table).sort_values("replicate")
    assert list(df.columns) == ["replicate", "time", "path_length", "n_crossed", "n_avoided", "layers"]
    assert df["n_crossed"].dtype.kind == "i" and df["time"].dtype.kind == "f"
    assert np.array_equal(df["time"].to_numpy(), [r["time"] for r in res])


def test_read_results_is_sorted_and_reports_missing(tmp_path):
    inputs, missions = _inputs()
    with ResultsStore.open(tmp_path, inputs, missions=missions) as store:
        store.append([(3, {"t": 3.5}), (0, {"t": 0.5})])
        store.append([(1, {"t": 1.5})])
    back = read_results(tmp_path)
    assert back.replicates == (0, 1, 3)
    assert np.array_equal(back.column("t"), [0.5, 1.5, 3.5])
    assert back.missing(5) == [2, 4]
    assert back.to_dict()["columns"] == ["t"]
    with pytest.raises(KeyError, match="no column 'u'"):
        back.column("u")


# ----------------------------------------------------------------------------
# Torn and corrupted tables
# ----------------------------------------------------------------------------
def test_torn_last_line_is_dropped_on_reopen(tmp_path):
    inputs, missions = _inputs()
    with ResultsStore.open(tmp_path, inputs, missions=missions) as store:
        store.append([(0, {"t": 1.0}), (1, {"t": 2.0})])
    table = tmp_path / TABLE_NAME
    with open(table, "ab") as fh:
        fh.write(b"2,3.14")  # a write cut short by a crash: no newline
    assert read_results(tmp_path).replicates == (0, 1)  # readers ignore it without touching the file
    with ResultsStore.open(tmp_path, inputs, missions=missions, resume=True) as store:
        assert store.dropped_bytes == len(b"2,3.14")
        assert sorted(store.records) == [0, 1]
        store.append([(2, {"t": 3.0})])
    assert table.read_text() == "replicate,t\n0,1.0\n1,2.0\n2,3.0\n"


def test_torn_header_is_dropped(tmp_path):
    inputs, missions = _inputs()
    ResultsStore.open(tmp_path, inputs, missions=missions).close()
    (tmp_path / TABLE_NAME).write_bytes(b"repli")
    with ResultsStore.open(tmp_path, inputs, missions=missions, resume=True) as store:
        assert store.records == {} and store.columns is None
        store.append([(0, {"t": 1.0})])
    assert (tmp_path / TABLE_NAME).read_text() == "replicate,t\n0,1.0\n"


def test_corrupted_middle_line_is_refused(tmp_path):
    inputs, missions = _inputs()
    ResultsStore.open(tmp_path, inputs, missions=missions).close()
    (tmp_path / TABLE_NAME).write_text("replicate,t\n0,1.0\n1,oops\n2,3.0\n")
    with pytest.raises(StoreError, match=r"line 3 is corrupted"):
        ResultsStore.open(tmp_path, inputs, missions=missions, resume=True)
    with pytest.raises(StoreError, match=r"line 3 is corrupted"):
        read_results(tmp_path)


def test_record_keys_must_match_the_columns(tmp_path):
    inputs, missions = _inputs()
    with ResultsStore.open(tmp_path, inputs, missions=missions) as store:
        store.append([(0, {"t": 1.0, "u": 2})])
        store.append([(1, {"u": 3, "t": 1.5})])  # same keys, other order: fine
        with pytest.raises(RecordError, match=r"replicate 2: result keys \['t'\] differ .*missing \['u'\]"):
            store.append([(2, {"t": 1.0})])
        with pytest.raises(StoreError, match="replicate 0 is already stored"):
            store.append([(0, {"t": 1.0, "u": 2})])
    assert read_results(tmp_path).records[1] == {"t": 1.5, "u": 3}


@pytest.mark.parametrize("record, message", [
    ([1.0], "returned a list; it must return a dict"),
    ({}, "returned an empty dict"),
    ({"replicate": 1.0}, "result key 'replicate' is not allowed"),
    ({"a,b": 1.0}, "result key 'a,b' is not allowed"),
    ({"1x": 1.0}, "result key '1x' is not allowed"),
    ({"name": "mars"}, "result 'name' is a str"),
    ({"v": np.zeros(3)}, "result 'v' is a ndarray"),
])
def test_bad_records_are_named(record, message):
    with pytest.raises(RecordError, match=message):
        normalise_record(record, 7)


def test_normalise_record_converts_numpy_scalars():
    rec = normalise_record({"a": np.float32(0.5), "b": np.int16(3), "c": np.bool_(True), "d": np.array(2.5)}, 0)
    assert rec == {"a": 0.5, "b": 3, "c": 1, "d": 2.5}
    assert [type(v) for v in rec.values()] == [float, int, int, float]


# ----------------------------------------------------------------------------
# Manifest and refusal to mix runs
# ----------------------------------------------------------------------------
def test_manifest_records_mission_seed_options_and_version(tmp_path):
    run_replicates(synthetic_traverse, {"mission": MISSION, "distance": 3.0}, 42, 0, executor="serial", store=tmp_path)
    man = json.loads((tmp_path / MANIFEST_NAME).read_text())
    assert man["inputs"]["seed"] == {"entropy": 42, "spawn_key": [], "pool_size": 4}
    assert man["inputs"]["rovsim_version"] == __version__
    assert man["inputs"]["work_fn"] == "_workloads:synthetic_traverse"
    (m,) = man["missions"]
    assert m["sha256"] == content_hash(MISSION) == man["inputs"]["missions_sha256"][0]
    assert m["to_dict"]["terrain"]["bump_L"] == MISSION.terrain.bump_L
    assert m["to_dict"]["path"].endswith("mars_viking1.toml")
    assert man["inputs"]["params"]["mission"]["terrain"]["slope_sigma"] == MISSION.terrain.slope_sigma
    (session,) = man["sessions"]
    assert session["executor"] == "serial" and session["n_replicates"] == 0 and session["numpy"] == np.__version__


def test_mission_hash_ignores_where_it_was_read_from(tmp_path):
    copy = tmp_path / "copy.toml"
    copy.write_text(MISSION_FILE.read_text())
    assert content_hash(load_mission(copy)) == content_hash(MISSION)  # same values, other file
    assert content_hash(load_mission(MISSION_FILE, overrides=["terrain.slope_sigma=20 deg"])) != content_hash(MISSION)


def test_existing_run_needs_resume(tmp_path):
    run_replicates(synthetic_traverse, PARAMS, 1, 3, executor="serial", store=tmp_path, progress=False)
    with pytest.raises(StoreError, match=r"already holds a run \(3 replicate\(s\) stored\); pass --resume"):
        run_replicates(synthetic_traverse, PARAMS, 1, 3, executor="serial", store=tmp_path, progress=False)


def test_foreign_directory_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(StoreError, match="is not empty and is not a rovsim results directory"):
        run_replicates(synthetic_traverse, PARAMS, 1, 3, executor="serial", store=tmp_path, progress=False)
    with pytest.raises(StoreError, match="exists and is not a directory"):
        run_replicates(synthetic_traverse, PARAMS, 1, 3, executor="serial", store=tmp_path / "notes.txt", progress=False)


def test_different_mission_is_refused_naming_the_field(tmp_path):
    run_replicates(synthetic_traverse, {"mission": MISSION}, 1, 0, executor="serial", store=tmp_path)
    other = load_mission(MISSION_FILE, overrides=["terrain.slope_sigma=20 deg"])
    with pytest.raises(StoreMismatchError) as info:
        run_replicates(synthetic_traverse, {"mission": other}, 1, 0, executor="serial", store=tmp_path, resume=True)
    text = str(info.value)
    assert "params.mission.terrain.slope_sigma: stored 0.4359832" in text and "requested 0.349065" in text
    assert "missions_sha256" in text and "refusing to mix runs" in text


@pytest.mark.parametrize("change, field", [
    ({"seed": 2}, "seed.entropy: stored 1, requested 2"),
    ({"params": dict(PARAMS, distance=501.0)}, "params.distance: stored 500.0, requested 501.0"),
    ({"params": dict(PARAMS, extra=1)}, "params.extra: stored (absent), requested 1"),
    ({"work_fn": helpers.sleepy_traverse}, "work_fn: stored \"_workloads:synthetic_traverse\""),
])
def test_different_inputs_are_refused(tmp_path, change, field):
    run_replicates(synthetic_traverse, PARAMS, 1, 2, executor="serial", store=tmp_path, progress=False)
    kw = {"work_fn": synthetic_traverse, "params": PARAMS, "seed": 1} | change
    with pytest.raises(StoreMismatchError, match="refusing to mix") as info:
        run_replicates(kw["work_fn"], kw["params"], kw["seed"], 2, executor="serial", store=tmp_path, resume=True, progress=False)
    assert field in str(info.value)


def test_different_rovsim_version_is_refused(tmp_path, monkeypatch):
    import rovsim

    run_replicates(synthetic_traverse, PARAMS, 1, 0, executor="serial", store=tmp_path)
    monkeypatch.setattr(rovsim, "__version__", "99.0")
    with pytest.raises(StoreMismatchError, match=f"rovsim_version: stored \"{__version__}\", requested \"99.0\""):
        run_replicates(synthetic_traverse, PARAMS, 1, 0, executor="serial", store=tmp_path, resume=True)


def test_unrecordable_params_are_named(tmp_path):
    with pytest.raises(StoreError, match=r"params.bad\[1\] is a builtins.object"):
        run_replicates(synthetic_traverse, {"bad": [1, object()]}, 1, 0, executor="serial", store=tmp_path)


def test_second_writer_is_refused(tmp_path):
    inputs, missions = _inputs()
    with ResultsStore.open(tmp_path, inputs, missions=missions):
        with pytest.raises(StoreBusyError, match=f"being written by another run \\(pid {os.getpid()}\\)"):
            ResultsStore.open(tmp_path, inputs, missions=missions, resume=True)
    ResultsStore.open(tmp_path, inputs, missions=missions, resume=True).close()  # free again once closed


def test_resume_extends_a_finished_run_without_redoing_it(tmp_path):
    log = tmp_path / "calls.log"
    params = dict(PARAMS, log=str(log))
    run_replicates(helpers.logged_traverse, params, 6, 5, executor="serial", store=tmp_path / "r", progress=False)
    got = run_replicates(helpers.logged_traverse, params, 6, 8, executor="serial", store=tmp_path / "r", resume=True, progress=False)
    assert [int(x) for x in log.read_text().split()] == list(range(8))  # each replicate computed exactly once
    assert got == reference(PARAMS, 6, 8)


# ----------------------------------------------------------------------------
# Interruption: SIGKILL and Ctrl-C, then --resume
# ----------------------------------------------------------------------------
_SCRIPT = """
import json, signal, sys
# a job started in the background of a non-interactive shell inherits SIGINT ignored; a terminal's Ctrl-C
# (what the test simulates) reaches a process with Python's default handler, so restore it
signal.signal(signal.SIGINT, signal.default_int_handler)
sys.path.insert(0, {tests!r})
import _parallel_helpers as helpers
from rovsim.runtime.parallel import run_replicates

if __name__ == "__main__":
    params = json.loads({params!r})
    run_replicates(helpers.logged_traverse, params, {seed}, {n}, executor={executor!r}, workers=2, chunk_size=1,
                   store={store!r}, progress=False)
"""


def _start(tmp_path, params, seed, n, executor):
    script = tmp_path / "run.py"
    script.write_text(textwrap.dedent(_SCRIPT.format(tests=str(Path(__file__).parent), params=json.dumps(params), seed=seed, n=n,
                                                     executor=executor, store=str(tmp_path / "results"))))
    # own process group: the kill below reaches the coordinator and its pool workers, like a crash of the whole job
    return subprocess.Popen([sys.executable, str(script)], start_new_session=True, stderr=subprocess.PIPE, text=True)


def _wait_for_lines(table: Path, k: int, proc, timeout=60.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if table.exists() and table.read_bytes().count(b"\n") - 1 >= k:
            return
        if proc.poll() is not None:
            raise AssertionError(f"the run ended before it could be interrupted: {proc.stderr.read()}")
        time.sleep(0.01)
    raise AssertionError("the run did not write results in time")


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_interrupted_run_resumes_to_the_uninterrupted_result(tmp_path, sig):
    # 40 replicates of >= 0.1 s on 2 workers: after the 6th is stored, at least 1.7 s of work is left, so the
    # signal lands while the run is busy even on a loaded machine (with 30 x 0.03 s it could finish first)
    n, seed = 40, 77
    log = tmp_path / "calls.log"
    params = dict(PARAMS, log=str(log), sleep=0.1)
    proc = _start(tmp_path, params, seed, n, "process")
    table = tmp_path / "results" / TABLE_NAME
    _wait_for_lines(table, 6, proc)
    os.killpg(proc.pid, sig)  # SIGINT to the group is what Ctrl-C in a terminal does
    proc.wait(timeout=30)
    err = proc.stderr.read()
    assert proc.returncode != 0
    if sig == signal.SIGINT:
        assert "interrupted:" in err and "--resume" in err
    time.sleep(0.2)  # let any orphaned worker finish dying before the log is read

    before = read_results(tmp_path / "results")
    assert 6 <= len(before.replicates) < n
    ref = reference(PARAMS, seed, n)
    assert list(before.records) == [ref[i] for i in before.replicates]  # nothing stored is wrong
    n_logged = len(log.read_text().split())

    got = run_replicates(helpers.logged_traverse, params, seed, n, executor="process", workers=2,
                         store=tmp_path / "results", resume=True, progress=False)
    assert got == ref  # bit for bit the uninterrupted run
    redone = {int(x) for x in log.read_text().split()[n_logged:]}
    assert redone.isdisjoint(before.replicates)  # nothing finished was computed again
    assert redone | set(before.replicates) == set(range(n))
    after = read_results(tmp_path / "results")
    assert after.replicates == tuple(range(n)) and list(after.records) == ref
    assert len((tmp_path / "results" / TABLE_NAME).read_text().splitlines()) == n + 1  # no duplicate lines
    assert len(after.manifest["sessions"]) == 2


def test_dotted_column_names_are_read_by_numpy_and_pandas(tmp_path):
    # The mission replicate's columns are named like ``delay_s.usc`` (rovsim.sim.mission.executor.record_columns).
    inputs, missions = _inputs()
    recs = [(0, {"delay_s.usc": 1.25, "count.usc": 3}), (1, {"delay_s.usc": 0.1, "count.usc": 2**60 + 1})]
    with ResultsStore.open(tmp_path, inputs, missions=missions) as store:
        store.append(recs)
    table = tmp_path / TABLE_NAME
    # numpy keeps the names with deletechars="" (its default deletes '.'), and the int types with dtype=None.
    arr = np.genfromtxt(table, delimiter=",", names=True, deletechars="", dtype=None)
    assert arr.dtype.names == ("replicate", "delay_s.usc", "count.usc")
    assert arr["delay_s.usc"].tolist() == [1.25, 0.1] and arr["count.usc"].tolist() == [3, 2**60 + 1]
    assert arr["count.usc"].dtype.kind == "i"  # 2**60 + 1 is not a double: it survived as an integer
    pd = pytest.importorskip("pandas")
    df = pd.read_csv(table)
    assert list(df.columns) == ["replicate", "delay_s.usc", "count.usc"]
    assert df["delay_s.usc"].tolist() == [1.25, 0.1] and df["count.usc"].tolist() == [3, 2**60 + 1]


def test_mismatch_lists_the_changed_input_before_what_follows_from_it(tmp_path):
    # A different seed or mission also changes the optimised design and plan (derived, many lines);
    # the message must start with what the user changed.
    derived = {f"x{i:02d}": float(i) for i in range(20)}  # sorts before "mission" and outnumbers the line limit
    params = {"design": derived, "mission": MISSION}
    run_replicates(synthetic_traverse, dict(PARAMS, **params), 1, 0, executor="serial", store=tmp_path)
    other = load_mission(MISSION_FILE, overrides=["terrain.slope_sigma=20 deg"])
    changed = {"design": {k: v + 1.0 for k, v in derived.items()}, "mission": other}
    with pytest.raises(StoreMismatchError) as info:
        run_replicates(synthetic_traverse, dict(PARAMS, **changed), 2, 0, executor="serial", store=tmp_path, resume=True)
    lines = [x for x in str(info.value).splitlines() if x.startswith("  - ")]
    assert lines[0] == "  - seed.entropy: stored 1, requested 2"
    assert lines[1].startswith("  - params.mission.terrain.slope_sigma: stored ")
    assert lines[2].startswith("  - params.design.x00: stored 0.0, requested 1.0")
    diffs = info.value.differences  # seed, the mission field, 20 design fields, then the two hashes
    assert len(diffs) == 1 + 1 + 20 + 2 and lines[-1] == f"  - ... and {len(diffs) - 12} more"
    assert [d.split(":")[0] for d in diffs[-2:]] == ["missions_sha256[0]", "params_sha256"]
