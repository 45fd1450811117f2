"""Scale end to end through the command line: ``python -m rovsim run`` on a tiny mission.

(a) serial and a 2-process pool (and, slow, a 2-worker Dask LocalCluster) give
    the same run, bit for bit; (b) a run SIGKILLed (slow: or Ctrl-C'd, SIGINT
    to its process group) part-way through the simulation resumes with
    --resume, schedules only the replicates it had not stored and ends
    identical to an uninterrupted run; (c) --resume with another --set
    or --seed is refused, naming the field.  The progress bar is checked on
    the way: drawn on a terminal (a pty), silent with --quiet and when stderr
    is a pipe.

Truth: the uninterrupted serial run of the same command (the executor, worker
count, chunking and interruptions must not change a single bit), and the
append-only contract of the results table (the lines stored before the kill
are a byte prefix of the final table; every replicate appears exactly once).

The tiny mission: 2 sites per path, teams 2 and 3, one optimizer start,
60 thesis-mode replicates per team.  Each command costs about 6-7 s on an
idle 2-core machine, mostly the tradespace (which even a refused --resume
recomputes before it reaches the results store); the non-slow tests run five
of them, about 35 s.
"""

from __future__ import annotations

import fcntl
import json
import os
import pty
import re
import shutil
import signal
import struct
import subprocess
import sys
import termios
import threading
import time
from pathlib import Path

import pytest

from rovsim import load_mission
from rovsim.runtime.store import MANIFEST_NAME, TABLE_NAME, read_results

REPLICATES = 60
TEAMS = (2, 3)
BASE = ["mars_viking1", "--set", "tasks.sites_per_path=2", "--teams", ",".join(map(str, TEAMS)),
        "--replicates", str(REPLICATES), "--starts", "1", "--no-figures", "--map-replicates", "0"]
TIMEOUT = 300  # [s] generous: a command takes ~7 s alone, more on a loaded 2-core machine


# The environment as it was when the tests were collected, before any test started a Dask LocalCluster
# in this process: a LocalCluster sets OPENBLAS_NUM_THREADS=1 and more in os.environ, and the optimizer's
# designs depend on the BLAS thread count in their last digits (see docs/scaling.md), so
# every command must get the same environment for the runs to be comparable.
_ENVIRON = {k: v for k, v in os.environ.items() if k != "COLUMNS"}


def _env():
    return dict(_ENVIRON)


def _cli(args, cwd, tty=False):
    """Run ``python -m rovsim run`` -> (returncode, stdout, stderr); stderr is a pty with ``tty=True``."""
    cmd = [sys.executable, "-m", "rovsim", "run", *args]
    if not tty:
        p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=TIMEOUT, stdin=subprocess.DEVNULL, env=_env())
        return p.returncode, p.stdout, p.stderr
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))  # a real terminal has a size
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=slave, stdin=subprocess.DEVNULL, env=_env())
    os.close(slave)
    chunks = []

    def drain():  # keep reading, or the child blocks once the pty buffer is full
        while True:
            try:
                b = os.read(master, 65536)
            except OSError:  # EIO: the child closed its end
                return
            if not b:
                return
            chunks.append(b)

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    try:
        out, _ = proc.communicate(timeout=TIMEOUT)
    finally:
        proc.kill()
        reader.join(timeout=10)
        os.close(master)
    return proc.returncode, out.decode(), b"".join(chunks).decode("utf-8", "replace")


def _check(rc, out, err, what):
    assert rc == 0, f"{what} failed (exit {rc}):\n{out}\n{err}"


def _simulation_blocks(out_dir: Path) -> dict:
    """Every team's ``simulation`` block of run.json, without the store path (which names the directory)."""
    doc = json.loads((out_dir / "run.json").read_text())
    blocks = {}
    for entry in doc["teams"]:
        if "simulation" in entry:
            sim = dict(entry["simulation"])
            sim.pop("store")
            blocks[entry["team"]] = sim
    assert sorted(blocks) == list(TEAMS), "every team must have been simulated"
    return blocks


def _tables(out_dir: Path) -> dict:
    """team -> (replicate indices, records), sorted by replicate; lines are stored in the order they finished."""
    out = {}
    for r in TEAMS:
        res = read_results(out_dir / "sim" / f"team_{r:02d}")
        # NaN marks a value a replicate does not have (e.g. a certificate column of a finished one); as a
        # string it compares equal to itself, so the comparison stays exact and bit for bit (repr round-trips)
        out[r] = (res.replicates, tuple({k: repr(v) for k, v in rec.items()} for rec in res.records))
    return out


def _team_dirs(out_dir: Path):
    return [out_dir / "sim" / f"team_{r:02d}" for r in TEAMS]


def _lines(table: Path) -> list:
    return table.read_bytes().split(b"\n")[1:-1] if table.exists() else []


@pytest.fixture(scope="module")
def serial_run(tmp_path_factory):
    """The reference: the uninterrupted serial run, with --quiet on a terminal (so the bar must stay silent)."""
    d = tmp_path_factory.mktemp("scale")
    rc, out, err = _cli([*BASE, "--executor", "serial", "--quiet", "--out", "serial"], d, tty=True)
    _check(rc, out, err, "the serial run")
    return d / "serial", err


def test_quiet_draws_no_bar_even_on_a_terminal(serial_run):
    _, err = serial_run
    assert "replicate/s" not in err and "\r" not in err.replace("\r\n", ""), err[-500:]


def test_serial_and_process_pool_give_identical_runs(serial_run, tmp_path):
    ref_dir, _ = serial_run
    rc, out, err = _cli([*BASE, "--executor", "process", "--workers", "2", "--out", "pool"], tmp_path, tty=True)
    _check(rc, out, err, "the process-pool run")
    pool_dir = tmp_path / "pool"
    for d in _team_dirs(pool_dir):  # the pool really ran, with 2 workers
        (session,) = json.loads((d / MANIFEST_NAME).read_text())["sessions"]
        assert (session["executor"], session["workers"]) == ("process", 2)
    # Exact equality: floats from JSON and CSV are compared as parsed values, which repr round-trips bit for bit.
    assert _simulation_blocks(pool_dir) == _simulation_blocks(ref_dir)
    assert _tables(pool_dir) == _tables(ref_dir)
    assert all(reps == tuple(range(REPLICATES)) for reps, _ in _tables(pool_dir).values())
    assert (pool_dir / "run.csv").read_text() == (ref_dir / "run.csv").read_text()
    # On a terminal without --quiet the bar is drawn, with count, rate and ETA (elapsed<remaining).
    assert f"{REPLICATES}/{REPLICATES} [" in err and "replicate/s]" in err and "<" in err, err[-800:]


def _wait_for_rows(table: Path, k: int, proc, timeout=TIMEOUT):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if len(_lines(table)) >= k:
            return
        if proc.poll() is not None:
            raise AssertionError(f"the run ended before it could be killed (exit {proc.returncode}): {proc.stderr.read()}")
        time.sleep(0.005)
    raise AssertionError(f"{table} did not get {k} rows in {timeout} s")


@pytest.mark.parametrize("sig", [signal.SIGKILL, pytest.param(signal.SIGINT, marks=pytest.mark.slow)],
                         ids=["SIGKILL", "SIGINT"])
def test_killed_run_resumes_without_redoing_and_matches_the_uninterrupted_run(serial_run, tmp_path, sig):
    ref_dir, _ = serial_run
    out_dir = tmp_path / "killed"
    # One replicate per task, so rows arrive one at a time and the kill lands mid-team.
    cmd = [sys.executable, "-m", "rovsim", "run", *BASE, "--executor", "process", "--workers", "2", "--chunk-size", "1",
           "--out", str(out_dir)]
    # Own process group: the kill reaches the coordinator and its pool workers at once, like a crash of the job.
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            stdin=subprocess.DEVNULL, start_new_session=True, env=_env())
    try:
        first = out_dir / "sim" / f"team_{TEAMS[0]:02d}" / TABLE_NAME
        _wait_for_rows(first, 5, proc)
        os.killpg(proc.pid, sig)  # SIGINT to the group is what Ctrl-C in a terminal does
        proc.wait(timeout=60)
        err = proc.stderr.read()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    if sig == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
    else:  # the CLI cancels the rest, says what is saved and how to go on, and exits 130
        assert proc.returncode == 130, err
        assert "interrupted: " in err and "replicate(s) are saved in" in err and "--resume" in err, err
    # stderr was a pipe, not a terminal: no progress bar was drawn.
    assert "replicate/s" not in err and "\r" not in err, err[-500:]
    assert not (out_dir / "run.json").exists()  # killed before the report

    ref = _tables(ref_dir)
    before = {}
    had_manifest = {r: (d / MANIFEST_NAME).exists() for r, d in zip(TEAMS, _team_dirs(out_dir))}
    for r, d in zip(TEAMS, _team_dirs(out_dir)):
        table = d / TABLE_NAME
        before[r] = table.read_bytes() if table.exists() else b""
        if table.exists():
            stored = read_results(d)
            # nothing stored is wrong: each stored replicate is the uninterrupted run's
            assert [{k: repr(v) for k, v in rec.items()} for rec in stored.records] == [ref[r][1][i] for i in stored.replicates]
    n_before = {r: len(_lines(d / TABLE_NAME)) for r, d in zip(TEAMS, _team_dirs(out_dir))}
    assert 5 <= n_before[TEAMS[0]] + n_before[TEAMS[1]] < len(TEAMS) * REPLICATES, n_before  # killed part-way

    # On a terminal, so the bar shows what the resumed run counts as already done.
    rc, out, err = _cli([*BASE, "--executor", "process", "--workers", "2", "--out", str(out_dir), "--resume"], tmp_path, tty=True)
    _check(rc, out, err, "the resumed run")
    # Each team's bar is first drawn at the count already stored (only the missing replicates were scheduled),
    # then rises to the total; a new bar starts where the count drops.
    counts = [int(c) for c in re.findall(rf"\| *(\d+)/{REPLICATES} \[", err)]
    starts = [counts[0]] + [c for prev, c in zip(counts, counts[1:]) if c < prev] if counts else []
    assert starts == [n_before[r] for r in TEAMS] and counts[-1] == REPLICATES, (n_before, counts, err[-800:])
    assert _simulation_blocks(out_dir) == _simulation_blocks(ref_dir)  # identical to the uninterrupted run
    assert _tables(out_dir) == ref
    for r, d in zip(TEAMS, _team_dirs(out_dir)):
        data = (d / TABLE_NAME).read_bytes()
        # Append-only: what was stored before the kill is untouched, byte for byte, at the start of the table ...
        assert data.startswith(before[r])
        lines = _lines(d / TABLE_NAME)
        indices = [int(line.split(b",", 1)[0]) for line in lines]
        # ... and every replicate is stored exactly once: the resume appended only the missing ones.
        assert sorted(indices) == list(range(REPLICATES))
        sessions = json.loads((d / MANIFEST_NAME).read_text())["sessions"]
        assert len(sessions) == (2 if had_manifest[r] else 1) and sessions[-1]["resume"] is True


def _refused(serial_run, tmp_path, extra):
    ref_dir, _ = serial_run
    out_dir = tmp_path / "copy"
    shutil.copytree(ref_dir, out_dir)

    def contents():
        return {p.relative_to(out_dir): p.read_bytes() for p in out_dir.rglob("*") if p.is_file() and p.name != ".lock"}

    before = contents()
    rc, out, err = _cli([*BASE, "--executor", "serial", "--quiet", "--out", str(out_dir), "--resume", *extra], tmp_path)
    assert contents() == before  # a refused resume changes nothing
    return rc, err


def test_resume_with_another_set_is_refused_naming_the_field(serial_run, tmp_path):
    rc, err = _refused(serial_run, tmp_path, ["--set", "terrain.slope_sigma=20 deg"])
    assert rc == 2
    assert "refusing to mix runs" in err and "Traceback" not in err
    # The field the user changed comes first (before the design and plan that follow from it), with both
    # values in SI as the mission loader gives them (exact: the message prints repr of the stored floats).
    stored = load_mission("mars_viking1", overrides=["tasks.sites_per_path=2"]).terrain.slope_sigma
    requested = load_mission("mars_viking1", overrides=["tasks.sites_per_path=2", "terrain.slope_sigma=20 deg"]).terrain.slope_sigma
    first = err.split("refusing to mix runs:\n", 1)[1].splitlines()[0]
    assert first == f"  - params.mission.terrain.slope_sigma: stored {stored!r}, requested {requested!r}", err


@pytest.mark.slow
def test_resume_with_another_seed_is_refused_naming_the_field(serial_run, tmp_path):
    rc, err = _refused(serial_run, tmp_path, ["--seed", "1"])
    assert rc == 2 and "refusing to mix runs" in err and "Traceback" not in err
    first = err.split("refusing to mix runs:\n", 1)[1].splitlines()[0]
    assert first == "  - seed.entropy: stored 0, requested 1", err


@pytest.mark.slow
def test_dask_local_cluster_gives_the_identical_run(serial_run, tmp_path):
    pytest.importorskip("distributed")
    ref_dir, _ = serial_run
    rc, out, err = _cli([*BASE, "--executor", "dask", "--workers", "2", "--quiet", "--out", "dask"], tmp_path)
    _check(rc, out, err, "the Dask run")
    assert _simulation_blocks(tmp_path / "dask") == _simulation_blocks(ref_dir)
    assert _tables(tmp_path / "dask") == _tables(ref_dir)


@pytest.mark.slow
def test_dask_scheduler_address_gives_the_identical_run(serial_run, tmp_path):
    distributed = pytest.importorskip("distributed")
    import logging

    ref_dir, _ = serial_run
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=logging.CRITICAL) as cluster:
        rc, out, err = _cli([*BASE, "--scheduler", cluster.scheduler_address, "--quiet", "--out", "sched"], tmp_path)
    _check(rc, out, err, "the run on a running Dask scheduler")
    assert _simulation_blocks(tmp_path / "sched") == _simulation_blocks(ref_dir)
    assert _tables(tmp_path / "sched") == _tables(ref_dir)
