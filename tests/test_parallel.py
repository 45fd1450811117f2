"""Executors, reproducibility, chunking, faults and progress (rovsim.runtime.parallel, rovsim.runtime.progress).

Truths used here: numpy's own ``SeedSequence.spawn`` (child streams), direct
serial calls of the work function (what every executor must reproduce bit for
bit), a closed form integrated with scipy.integrate.quad (the synthetic work
unit's mean), and hand calculations (chunk sizes).
"""

from __future__ import annotations

import argparse
import io
import json
import logging
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

import _parallel_helpers as helpers
from rovsim import load_mission
from rovsim.io.mission import MISSIONS_DIR
from rovsim.runtime.parallel import (
    ExecutorOptions,
    ParallelError,
    ReplicateError,
    Split,
    auto_chunk_size,
    executor_session,
    replicate_seed,
    run_replicates,
)
from rovsim.cli._common import add_executor_arguments, executor_options_from_args
from _workloads import synthetic_params, synthetic_traverse
from rovsim.runtime.progress import NullProgress, progress_bar, progress_enabled
from rovsim.runtime.store import normalise_record, read_results

MISSION = load_mission(MISSIONS_DIR / "mars_viking1.toml")
PARAMS = synthetic_params(MISSION, distance=500.0)  # about 0.2 ms per replicate


def reference(work_fn, params, seed, n):
    """Independent truth: each replicate computed directly from numpy's own spawn()."""
    children = np.random.SeedSequence(seed).spawn(n)
    return [normalise_record(work_fn(children[i], params), i) for i in range(n)]


# ----------------------------------------------------------------------------
# Seeds
# ----------------------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**128), n=st.integers(1, 50), data=st.data())
def test_replicate_seed_is_numpy_spawn_child(seed, n, data):
    i = data.draw(st.integers(0, n - 1))
    expected = np.random.SeedSequence(seed).spawn(n)[i]
    got = replicate_seed(seed, i)
    # Same state words -> identical streams; exact equality, no tolerance needed.
    assert np.array_equal(got.generate_state(8), expected.generate_state(8))


def test_replicate_seed_of_a_seedsequence_is_its_child():
    root = np.random.SeedSequence(12345).spawn(3)[2]  # a non-root sequence, spawn_key (2,)
    expected = np.random.SeedSequence(root.entropy, spawn_key=root.spawn_key).spawn(5)[4]
    assert np.array_equal(replicate_seed(root, 4).generate_state(4), expected.generate_state(4))


@pytest.mark.parametrize("seed", [-1, 1.5, "7", None, True, np.random.default_rng(1)])
def test_bad_seed_is_refused(seed):
    with pytest.raises(ParallelError, match="seed"):
        run_replicates(synthetic_traverse, PARAMS, seed, 2, executor="serial")


# ----------------------------------------------------------------------------
# The synthetic work unit against its closed form
# ----------------------------------------------------------------------------
def test_synthetic_traverse_mean_matches_eq_D12():
    p = synthetic_params(MISSION, distance=1000.0)
    c, L, s, ys, ts, v, D = (p[k] for k in ("width", "bump_L", "bump_s", "y_star", "t_star", "velocity", "distance"))

    def n_enc(y):  # encounters per metre per unit size, (c + y) n(y), Eqs. (2.3), (2.5)
        return (c + y) * L * s * np.exp(-s * y)

    lam_c, lam_m = quad(n_enc, 0, ys)[0], quad(n_enc, ys, np.inf)[0]
    y_c = quad(lambda y: y * n_enc(y), 0, ys)[0] / lam_c
    y_m = quad(lambda y: y * n_enc(y), ys, np.inf)[0] / lam_m
    K_c = v * lam_c * ts * y_c / ys  # Eq. (3.16), bumps only, T-hat from Eq. (3.2)
    K_m = lam_m * (np.pi - 2.0) * y_m / 2.0  # Eq. (3.17), T-hat from Eq. (3.4), times v
    expected_time = D / v * (1.0 + K_c) / (1.0 - K_m)  # Eq. (D.12)
    expected_path = D / (1.0 - K_m)  # detour layers D K_m^i summed

    res = run_replicates(synthetic_traverse, p, 2024, 600, executor="serial", progress=False)
    t = np.array([r["time"] for r in res])
    d = np.array([r["path_length"] for r in res])
    # Seeded statistical test: 4 standard errors (fails by chance with p ~ 6e-5, but the seed is fixed).
    assert abs(t.mean() - expected_time) < 4 * t.std(ddof=1) / math.sqrt(t.size)
    assert abs(d.mean() - expected_path) < 4 * d.std(ddof=1) / math.sqrt(d.size)
    assert all(r["n_crossed"] >= 0 and r["n_avoided"] >= 0 and r["layers"] >= 1 for r in res)


# ----------------------------------------------------------------------------
# Reproducibility across executors, worker counts and chunking
# ----------------------------------------------------------------------------
@settings(max_examples=25, deadline=None)
@given(n=st.integers(0, 30), chunk=st.one_of(st.none(), st.integers(1, 12)), seed=st.integers(0, 2**32))
def test_serial_equals_direct_calls_for_any_chunking(n, chunk, seed):
    got = run_replicates(synthetic_traverse, PARAMS, seed, n, executor="serial", chunk_size=chunk, progress=False)
    assert got == reference(synthetic_traverse, PARAMS, seed, n)  # exact float equality


def test_process_pool_matches_serial_bit_for_bit():
    ref = reference(synthetic_traverse, PARAMS, 99, 60)
    assert run_replicates(synthetic_traverse, PARAMS, 99, 60, executor="process", workers=2, progress=False) == ref
    # fixed small chunks, and a single worker: still the same numbers
    assert run_replicates(synthetic_traverse, PARAMS, 99, 60, executor="process", workers=2, chunk_size=7, progress=False) == ref
    assert run_replicates(synthetic_traverse, PARAMS, 99, 60, executor="process", workers=1, progress=False) == ref


def test_first_replicates_do_not_depend_on_n():
    # spawn key (i,) does not depend on how many replicates are spawned
    short = run_replicates(synthetic_traverse, PARAMS, 5, 4, executor="serial", progress=False)
    long = run_replicates(synthetic_traverse, PARAMS, 5, 9, executor="serial", progress=False)
    assert long[:4] == short


@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("distributed")
    environ = dict(os.environ)
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                       silence_logs=logging.CRITICAL)
    os.environ.clear()
    os.environ.update(environ)  # the nannies set OPENBLAS_NUM_THREADS=1 etc.: keep them out of later tests
    client = distributed.Client(cluster, set_as_default=False)
    yield cluster, client
    client.close()
    cluster.close()


def test_dask_matches_serial_bit_for_bit(dask_cluster):
    cluster, client = dask_cluster
    ref = reference(synthetic_traverse, PARAMS, 99, 60)
    assert run_replicates(synthetic_traverse, PARAMS, 99, 60, scheduler=client, progress=False) == ref
    # by address, as --scheduler tcp://host:8786 does
    assert run_replicates(synthetic_traverse, PARAMS, 99, 60, executor="dask", scheduler=cluster.scheduler_address,
                          chunk_size=5, progress=False) == ref


def test_dask_without_scheduler_starts_a_local_cluster():
    pytest.importorskip("distributed")
    ref = reference(synthetic_traverse, PARAMS, 3, 8)
    assert run_replicates(synthetic_traverse, PARAMS, 3, 8, executor="dask", workers=2, progress=False) == ref


def test_executor_session_shares_one_local_cluster():
    pytest.importorskip("distributed")
    opts = ExecutorOptions(executor="dask", workers=2, progress=False)
    other = dict(PARAMS, distance=300.0)
    with executor_session(opts) as session:
        client = session.scheduler
        assert session.executor == "dask" and session.workers is None
        assert sum(client.nthreads().values()) == 2  # the LocalCluster has the requested workers
        assert run_replicates(synthetic_traverse, PARAMS, 3, 8, **session.run_kwargs()) == reference(synthetic_traverse, PARAMS, 3, 8)
        assert client.status == "running"  # a call does not close the shared cluster
        assert run_replicates(synthetic_traverse, other, 4, 6, **session.run_kwargs()) == reference(synthetic_traverse, other, 4, 6)
    assert client.status == "closed"
    serial = ExecutorOptions(executor="serial")
    with executor_session(serial) as same:  # nothing to share: unchanged
        assert same is serial
    with pytest.raises(ParallelError, match="executor_session needs ExecutorOptions"):
        with executor_session({"executor": "dask"}):
            pass


def test_executor_session_lends_one_process_pool_to_every_sweep():
    # the same worker processes serve both sweeps of a session, and the numbers are the serial ones
    opts = ExecutorOptions(executor="process", workers=2, chunk_size=1, progress=False)
    with executor_session(opts) as session:
        assert session.pool is not None and session.to_dict() == opts.to_dict()  # the pool is not recorded
        a = run_replicates(helpers.pid_traverse, PARAMS, 3, 12, **session.run_kwargs())
        pool_a = session.pool._backend
        b = run_replicates(helpers.pid_traverse, PARAMS, 4, 12, **session.run_kwargs())
        assert session.pool._backend is pool_a  # the second sweep ran on the same pool
        # a sweep that fails terminates the pool; the session's next sweep starts a fresh one
        with pytest.raises(ReplicateError, match="replicate 2 failed"):
            run_replicates(helpers.failing_traverse, dict(PARAMS, bad=2), 5, 6, **session.run_kwargs())
        c = run_replicates(helpers.pid_traverse, PARAMS, 6, 4, **session.run_kwargs())
        assert session.pool._backend is not pool_a
    pids = lambda res: {r.pop("pid") for r in res}
    pa, pb, pc = pids(a), pids(b), pids(c)
    # both sweeps ran in the pool's (at most 2) workers -- on a loaded machine one worker may take every task
    # of a sweep -- and the fresh pool's workers are new processes
    assert 1 <= len(pa | pb) <= 2 and pc.isdisjoint(pa | pb)
    assert a == reference(synthetic_traverse, PARAMS, 3, 12) and b == reference(synthetic_traverse, PARAMS, 4, 12)
    assert c == reference(synthetic_traverse, PARAMS, 6, 4)


def test_a_shared_pool_needs_the_process_executor():
    from rovsim.runtime.parallel import SharedProcessPool

    with pytest.raises(ParallelError, match="pool \\(a shared process pool\\) works only with executor 'process'"):
        ExecutorOptions(executor="serial", pool=SharedProcessPool(1))
    with pytest.raises(ParallelError, match="pool must be a SharedProcessPool .* not int"):
        ExecutorOptions(pool=3)


def test_dask_not_installed_gives_install_hint(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)  # makes `import distributed` raise ImportError
    with pytest.raises(ParallelError, match=r'pip install "rovsim\[dask\]"'):
        run_replicates(synthetic_traverse, PARAMS, 1, 3, executor="dask", progress=False)


def test_unreachable_scheduler_is_a_clear_error():
    dask = pytest.importorskip("dask")
    pytest.importorskip("distributed")
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}), pytest.raises(ParallelError, match="cannot connect to the Dask scheduler at 'tcp://127.0.0.1:9'"):
        run_replicates(synthetic_traverse, PARAMS, 1, 3, scheduler="tcp://127.0.0.1:9", progress=False)


# ----------------------------------------------------------------------------
# Faults
# ----------------------------------------------------------------------------
def test_dask_worker_killed_mid_sweep_reruns_its_tasks(dask_cluster, tmp_path):
    cluster, client = dask_cluster
    params = dict(PARAMS, sleep=0.15)
    n = 16
    table = tmp_path / "out" / "replicates.csv"
    killed = {}

    def killer():
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            done = max(table.read_text().count("\n") - 1, 0) if table.exists() else 0
            busy = {w: ks for w, ks in client.processing().items() if ks}
            if done >= 2 and busy:
                victim = sorted(busy)[0]
                pid = client.run(os.getpid, workers=[victim])[victim]
                os.kill(pid, signal.SIGKILL)
                killed.update(victim=victim, done=done)
                return
            time.sleep(0.02)

    thread = threading.Thread(target=killer)
    thread.start()
    got = run_replicates(helpers.sleepy_traverse, params, 11, n, scheduler=client, chunk_size=1,
                         store=tmp_path / "out", progress=False)
    thread.join()
    assert killed, "the worker was never killed: the test did not exercise a fault"
    assert killed["done"] < n  # it died mid-sweep, with tasks in hand
    assert got == reference(synthetic_traverse, PARAMS, 11, n)
    assert read_results(tmp_path / "out").replicates == tuple(range(n))


def test_process_worker_death_is_survived(tmp_path):
    params = dict(PARAMS, victim=5, flag=str(tmp_path / "died"))
    got = run_replicates(helpers.die_once_traverse, params, 8, 24, executor="process", workers=2, chunk_size=2, progress=False)
    assert (tmp_path / "died").exists()  # a worker really was killed
    assert got == reference(synthetic_traverse, PARAMS, 8, 24)


def test_failing_replicate_is_reported_and_earlier_ones_kept(tmp_path):
    params = dict(PARAMS, bad=6)
    with pytest.raises(ReplicateError, match="replicate 6 failed: ValueError: synthetic failure") as info:
        run_replicates(helpers.failing_traverse, params, 4, 10, executor="serial", chunk_size=1,
                       store=tmp_path / "r", progress=False)
    assert "failing_traverse" in info.value.remote_traceback
    stored = read_results(tmp_path / "r")
    ref = reference(synthetic_traverse, PARAMS, 4, 6)
    assert stored.replicates == tuple(range(6)) and list(stored.records) == ref


def test_failing_replicate_in_a_pool_names_the_replicate():
    with pytest.raises(ReplicateError, match="replicate 3 failed"):
        run_replicates(helpers.failing_traverse, dict(PARAMS, bad=3), 4, 8, executor="process", workers=2, progress=False)


def test_non_scalar_result_is_refused():
    with pytest.raises(ReplicateError, match=r"result 'time' is a list .* allowed: int, float or bool"):
        run_replicates(helpers.bad_record, PARAMS, 1, 2, executor="serial", progress=False)


# ----------------------------------------------------------------------------
# A replicate split into parts
# ----------------------------------------------------------------------------
SPLIT = Split(helpers.split_n, helpers.split_part, helpers.split_combine, helpers.split_order)


def test_split_replicates_equal_the_whole_work_function():
    # independent truth: the unsplit work function on numpy's own spawn() children
    params = dict(PARAMS, parts=4)
    ref = reference(helpers.split_whole, params, 21, 9)
    assert run_replicates(helpers.split_whole, params, 21, 9, executor="serial", split=SPLIT, progress=False) == ref
    assert run_replicates(helpers.split_whole, params, 21, 9, executor="serial", split=SPLIT, chunk_size=3, progress=False) == ref
    # in a pool the parts finish out of order (queued last first, two workers): combine still gets them in order
    assert run_replicates(helpers.split_whole, params, 21, 9, executor="process", workers=2, split=SPLIT, chunk_size=1,
                          progress=False) == ref
    # one part per replicate: the split is not used at all
    one = dict(PARAMS, parts=1)
    assert run_replicates(helpers.split_whole, one, 21, 5, executor="serial", split=SPLIT, progress=False) == \
        reference(helpers.split_whole, one, 21, 5)


def test_split_run_stores_whole_replicates_and_resumes(tmp_path):
    flag = tmp_path / "fail"
    flag.write_text("")
    log = tmp_path / "calls.log"
    params = dict(PARAMS, parts=3, bad=4, bad_part=1, fail_flag=str(flag), log=str(log))
    with pytest.raises(ReplicateError, match="replicate 4 failed: ValueError: part 1: synthetic failure"):
        run_replicates(helpers.split_whole, params, 8, 7, executor="serial", split=SPLIT, chunk_size=1,
                       store=tmp_path / "r", progress=False)
    stored = read_results(tmp_path / "r")
    good = dict(PARAMS, parts=3)
    assert stored.replicates == tuple(range(4))  # replicates 0-3 whole; nothing of 4 is stored
    assert list(stored.records) == reference(helpers.split_whole, good, 8, 4)
    # the failure cleared and the run resumed: 0-3 are read, 4-6 computed, the same numbers as a fresh run
    flag.unlink()
    log.write_text("")
    got = run_replicates(helpers.split_whole, params, 8, 7, executor="serial", split=SPLIT,
                         store=tmp_path / "r", resume=True, progress=False)
    assert got == reference(helpers.split_whole, good, 8, 7)
    calls = sorted(tuple(map(int, line.split())) for line in log.read_text().split("\n") if line)
    assert calls == [(i, k) for i in (4, 5, 6) for k in range(3)]  # no part of a stored replicate ran again


@pytest.mark.parametrize("split, message", [
    ("parts", "split must be a rovsim.runtime.parallel.Split or None, not str"),
    (Split(helpers.split_n, helpers.split_part, helpers.split_combine, lambda p: [0, 0, 1]),
     r"split.order\(params\) = \[0, 0, 1\] must list every part 0..2 once"),
    (Split(lambda p: 0, helpers.split_part, helpers.split_combine), r"split.n_parts\(params\) = 0 is not allowed"),
])
def test_bad_split_is_refused(split, message):
    with pytest.raises(ParallelError, match=message):
        run_replicates(helpers.split_whole, dict(PARAMS, parts=3), 1, 2, executor="serial", split=split, progress=False)


# ----------------------------------------------------------------------------
# Options and their errors
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, message", [
    ({"executor": "threads"}, "executor 'threads' is not one of serial, process, dask"),
    ({"workers": 0}, r"workers=0 is not allowed: it must be an integer >= 1"),
    ({"chunk_size": -2}, r"chunk_size=-2 is not allowed"),
    ({"executor": "serial", "scheduler": "tcp://h:8786"}, "scheduler cannot be used with executor 'serial'"),
    ({"workers": 2, "scheduler": "tcp://h:8786"}, "cannot be combined with a scheduler"),
    ({"scheduler": 8786}, "scheduler must be an address like 'tcp://host:8786'"),
])
def test_bad_options_are_named(kwargs, message):
    with pytest.raises(ParallelError, match=message):
        run_replicates(synthetic_traverse, PARAMS, 1, 2, progress=False, **kwargs)


def test_other_bad_inputs():
    with pytest.raises(ParallelError, match="n_replicates=-1 is not allowed"):
        run_replicates(synthetic_traverse, PARAMS, 1, -1, executor="serial")
    with pytest.raises(ParallelError, match="must be a top-level function"):
        run_replicates(lambda c, p: {"x": 1.0}, PARAMS, 1, 2, executor="process")
    with pytest.raises(ParallelError, match="resume=True needs a results directory"):
        run_replicates(synthetic_traverse, PARAMS, 1, 2, executor="serial", resume=True)
    with pytest.raises(ParallelError, match="params cannot be sent to worker processes"):
        run_replicates(synthetic_traverse, {"f": lambda: 0}, 1, 2, executor="process")
    # serial accepts any callable
    assert run_replicates(lambda c, p: {"x": 1}, None, 1, 2, executor="serial", progress=False) == [{"x": 1}, {"x": 1}]


def test_work_fn_of_an_interactive_session_is_refused_for_the_pool():
    code = ("from rovsim.runtime.parallel import run_replicates\n"
            "def f(child, params):\n    return {'x': 1}\n"
            "run_replicates(f, None, 1, 2, executor='process', workers=2, progress=False)\n")
    proc = subprocess.run([sys.executable, "-"], input=code, capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0 and "defined in an interactive session, which pool workers cannot import" in proc.stderr


def test_scheduler_implies_dask():
    assert ExecutorOptions(scheduler="tcp://h:8786").executor == "dask"


def _parse(argv):
    parser = argparse.ArgumentParser()
    add_executor_arguments(parser)
    return executor_options_from_args(parser.parse_args(argv))


def test_cli_arguments():
    assert _parse([]) == ExecutorOptions()
    assert _parse(["--executor", "serial", "--quiet"]) == ExecutorOptions(executor="serial", progress=False)
    opts = _parse(["--workers", "3", "--chunk-size", "4", "--resume"])
    assert (opts.executor, opts.workers, opts.chunk_size, opts.resume) == ("process", 3, 4, True)
    opts = _parse(["--scheduler", "tcp://host:8786"])
    assert (opts.executor, opts.scheduler) == ("dask", "tcp://host:8786")
    assert opts.run_kwargs()["scheduler"] == "tcp://host:8786"
    with pytest.raises(ParallelError, match="--scheduler tcp://h:1 needs --executor dask"):
        _parse(["--scheduler", "tcp://h:1", "--executor", "process"])
    with pytest.raises(ParallelError, match="--workers cannot be combined with --scheduler"):
        _parse(["--scheduler", "tcp://h:1", "--workers", "2"])
    with pytest.raises(SystemExit):  # argparse names the option and the value
        _parse(["--workers", "0"])


# ----------------------------------------------------------------------------
# Chunk sizing
# ----------------------------------------------------------------------------
def test_auto_chunk_size_hand_calculations():
    assert auto_chunk_size(0.01, 10_000, 2, 0.1) == 10  # ceil(0.1 / 0.01)
    assert auto_chunk_size(0.003, 10_000, 2, 0.1) == 34  # ceil(33.3)
    assert auto_chunk_size(0.5, 10_000, 2, 0.1) == 1  # slow replicates: one per task
    assert auto_chunk_size(1e-6, 100, 2, 0.1) == 13  # capped at ceil(100 / (4 * 2)) for load balance
    assert auto_chunk_size(0.0, 100, 4, 0.1) == 7  # unmeasurable: the cap, ceil(100 / 16)


@settings(max_examples=60, deadline=None)
@given(t=st.floats(1e-9, 1e3), n=st.integers(1, 10**6), w=st.integers(1, 256), target=st.floats(1e-3, 10))
def test_auto_chunk_size_bounds(t, n, w, target):
    k = auto_chunk_size(t, n, w, target)
    assert 1 <= k <= max(1, math.ceil(n / (4 * w)))
    if k < math.ceil(n / (4 * w)):  # not capped: the chunk reaches the target, and one replicate less would not
        assert k * t >= target * (1 - 1e-12) or k == 1
        assert (k - 1) * t < target * (1 + 1e-12)


# ----------------------------------------------------------------------------
# Progress
# ----------------------------------------------------------------------------
class _FakeTTY(io.StringIO):
    def isatty(self):
        return True


def test_progress_quiet_when_asked_or_not_a_tty():
    assert isinstance(progress_bar(10, quiet=True, file=_FakeTTY()), NullProgress)
    assert isinstance(progress_bar(10, file=io.StringIO()), NullProgress)  # a pipe or a file: silent
    assert not progress_enabled(file=io.StringIO()) and progress_enabled(file=_FakeTTY())


def test_progress_shows_rate_and_eta_on_a_tty():
    out = _FakeTTY()
    with progress_bar(4, desc="sweep", initial=1, file=out) as bar:
        bar.update(1)
        time.sleep(0.25)  # past tqdm's mininterval so a refresh is drawn
        bar.update(1)
    text = out.getvalue()
    assert "sweep" in text and "3/4" in text
    assert "replicate/s" in text  # rate
    assert "<" in text  # elapsed<remaining: the ETA


def test_progress_on_a_terminal_without_a_size_still_draws_a_bar():
    # A bare pty reports 0 x 0; tqdm's dynamic width would then draw a bar of width 0, i.e. nothing.
    import pty

    master, slave = pty.openpty()
    try:
        with open(slave, "w", closefd=False) as term:
            assert os.get_terminal_size(slave).columns == 0 and progress_enabled(file=term)
            with progress_bar(5, desc="sweep", file=term) as bar:
                bar.update(5)
            term.flush()
        # One read returns only what the pty has delivered so far (often just the
        # first refresh); read until it has been quiet for a moment.
        import select

        chunks = []
        while select.select([master], [], [], 0.5)[0]:
            chunks.append(os.read(master, 65536))
        text = b"".join(chunks).decode("utf-8", "replace")
    finally:
        os.close(slave)
        os.close(master)
    assert "sweep" in text and "5/5" in text and "replicate/s" in text


# ----------------------------------------------------------------------------
# The scaling benchmark (smoke test on its tiny configuration)
# ----------------------------------------------------------------------------
BENCHMARK = Path(__file__).resolve().parents[1] / "benchmarks" / "scaling.py"


def _run_benchmark(tmp_path, *extra):
    out = tmp_path / "scaling.json"
    proc = subprocess.run([sys.executable, str(BENCHMARK), "--quick", "--json", str(out), *extra],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "speed-up" in proc.stdout and "start-up overhead" in proc.stdout
    return json.loads(out.read_text())


def test_scaling_benchmark_smoke(tmp_path):
    data = _run_benchmark(tmp_path, "--no-dask")
    sweep = data["sweep"]["process"]
    assert sweep["identical_to_serial"] and sweep["speedup"] > 0 and data["startup_s"]["process"] > 0
    assert data["work"] in ("thesis", "synthetic") and "dask" not in data["sweep"]


@pytest.mark.slow
def test_scaling_benchmark_smoke_with_dask(tmp_path):
    pytest.importorskip("distributed")
    data = _run_benchmark(tmp_path)
    assert data["sweep"]["dask"]["identical_to_serial"] and data["startup_s"]["dask"] > 0


def test_local_cluster_leaves_the_environment_alone():
    # distributed's nannies put OMP/MKL/OPENBLAS_NUM_THREADS=1 (and more) into os.environ; every later
    # subprocess of the caller would inherit them. Truth: the environment before the call.
    pytest.importorskip("distributed")
    before = dict(os.environ)
    assert run_replicates(synthetic_traverse, PARAMS, 2, 2, executor="dask", workers=1, progress=False) \
        == reference(synthetic_traverse, PARAMS, 2, 2)
    assert dict(os.environ) == before


def test_pool_from_a_script_on_standard_input_is_a_clear_error():
    # multiprocessing re-runs the main module's file in each new worker; a script
    # piped to python has none ('<stdin>'), so the pool is refused up front with
    # a message, instead of every worker dying.
    script = (
        f"import sys\nsys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "import rovsim\n"
        "from rovsim.runtime.parallel import run_replicates\nfrom _workloads import synthetic_params, synthetic_traverse\n"
        "p = synthetic_params(rovsim.load_mission('mars_viking1'), distance=10.0)\n"
        "try:\n"
        "    run_replicates(synthetic_traverse, p, 0, 2, executor='process', workers=2, progress=False)\n"
        "except rovsim.RovsimError as e:\n"
        "    print('REFUSED', e)\n"
    )
    out = subprocess.run([sys.executable, "-"], input=script, capture_output=True, text=True, timeout=120)
    assert "REFUSED" in out.stdout and "<stdin>" in out.stdout and "executor='serial'" in out.stdout, out.stdout + out.stderr
