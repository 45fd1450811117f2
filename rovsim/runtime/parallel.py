"""How replicates run: serially, in a local process pool (the default), or on a Dask cluster.

A *work function* ``work_fn(child, params) -> dict`` computes one replicate
from its :class:`numpy.random.SeedSequence` child and the (read-only)
parameters, and returns a dict of small scalars.  It must be a top-level
function that worker processes can import, and it must not modify ``params``.
:func:`run_replicates` gives replicate ``i`` the child
``np.random.SeedSequence(seed).spawn(n_replicates)[i]`` wherever it runs, so
the results are bit-for-bit identical for any executor, worker count or
chunking.

Replicates travel in *chunks*: a chunk runs several replicates in one task so
that scheduling costs stay under about 5 % of the work.  Unless ``chunk_size``
is given, the first wave of tasks holds one replicate each; their measured
duration sets the chunk size so that a chunk lasts about
``TARGET_CHUNK_SECONDS`` (never more than ``n/(4·workers)`` replicates, so the
load stays balanced).  Every chunk's replicates are written to the results
store the moment the chunk comes back (:mod:`rovsim.runtime.store`); an interrupted
run loses at most the chunks in flight, which last about a tenth of a second
(pool) or half a second (Dask) each, or one replicate each when replicates
are slower than that.

Executors
---------
``"serial"``
    In this process, one replicate after another.
``"process"`` (default)
    A :class:`concurrent.futures.ProcessPoolExecutor` sized to the CPUs this
    process may use, started with the ``forkserver`` method where the platform
    has it and ``spawn`` otherwise (chosen at call time, never at import).  A
    worker that dies is replaced and its chunks rerun.
``"dask"``
    ``dask.distributed`` (the optional extra ``pip install "rovsim[dask]"``):
    connects to ``scheduler`` (``"tcp://host:8786"`` or a ``Client``) or, with
    no scheduler, starts a LocalCluster of ``workers`` single-threaded worker
    processes.  Dask reruns the tasks of a lost worker elsewhere.

"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import math
import multiprocessing
import os
import pickle
import signal
import sys
import threading
import time
import traceback
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rovsim.io.mission import RovsimError
from rovsim.runtime.progress import progress_bar
from rovsim.runtime.seeds import SeedError, as_seed_sequence, child, replicate_seed
from rovsim.runtime.store import ResultsStore, describe_inputs, normalise_record

__all__ = [
    "EXECUTORS",
    "DASK_INSTALL",
    "TARGET_CHUNK_SECONDS",
    "ParallelError",
    "ReplicateError",
    "ExecutorOptions",
    "executor_session",
    "run_replicates",
    "replicate_seed",
    "auto_chunk_size",
    "default_workers",
    "run_chunk",
    "ChunkResult",
]

EXECUTORS = ("serial", "process", "dask")
#: Wanted duration of one chunk [s]: at least 20x the per-task cost measured by benchmarks/scaling.py
#: on a busy 2-core machine (process pool 0.24-0.50 ms; 2-worker Dask LocalCluster 11-21 ms), so the
#: scheduling overhead stays under 5 % (docs/scaling.md has the numbers).
TARGET_CHUNK_SECONDS = {"serial": 0.1, "process": 0.1, "dask": 0.5}
_IN_FLIGHT_PER_WORKER = 2
_MAX_POOL_RESTARTS = 3
DASK_INSTALL = 'pip install "rovsim[dask]"'


class ParallelError(RovsimError):
    """Bad executor options, or an executor that cannot be started or reached."""


class ReplicateError(RovsimError):
    """A replicate's work function raised (the worker's traceback is in the message).

    Replicates finished before it are kept in the results store.
    """

    def __init__(self, replicate: int, kind: str, message: str, remote_traceback: str):
        self.replicate = replicate
        self.kind = kind
        self.remote_traceback = remote_traceback
        super().__init__(f"replicate {replicate} failed: {kind}: {message}\n--- traceback in the worker ---\n{remote_traceback.rstrip()}")


# ----------------------------------------------------------------------------
# Options and CLI arguments
# ----------------------------------------------------------------------------
def default_workers() -> int:
    """Number of CPUs this process may run on (``os.sched_getaffinity`` where available, else ``os.cpu_count()``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - macOS/Windows
        return max(1, os.cpu_count() or 1)


def _is_dask_handle(obj) -> bool:
    return hasattr(obj, "submit") and hasattr(obj, "nthreads") or hasattr(obj, "scheduler_address")


@dataclass(frozen=True)
class ExecutorOptions:
    """How to run replicates (validated when built).

    Attributes
    ----------
    executor : str
        ``"serial"``, ``"process"`` or ``"dask"``.  A ``scheduler`` implies ``"dask"``.
    workers : int or None
        Worker processes for the process pool or a LocalCluster; None means
        one per CPU.  Not allowed with ``scheduler`` (the cluster has its own size).
    scheduler : str, dask Client or None
        Address of a running Dask scheduler (``"tcp://host:8786"``), or a Client.
    chunk_size : int or None
        Replicates per task; None chooses it from a timing of the first tasks.
    resume : bool
        Continue the run already in the results directory.
    progress : bool
        Draw a progress bar (only ever on a terminal).
    """

    executor: str = "process"
    workers: int | None = None
    scheduler: object = None
    chunk_size: int | None = None
    resume: bool = False
    progress: bool = True

    def __post_init__(self):
        problems = []
        if self.executor not in EXECUTORS:
            problems.append(f"executor {self.executor!r} is not one of {', '.join(EXECUTORS)}")
        for name in ("workers", "chunk_size"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1):
                problems.append(f"{name}={v!r} is not allowed: it must be an integer >= 1 (or None for automatic)")
        if self.scheduler is not None:
            if isinstance(self.scheduler, str):
                if not self.scheduler.strip():
                    problems.append("scheduler is an empty string; give an address like tcp://host:8786")
            elif not _is_dask_handle(self.scheduler):
                problems.append(f"scheduler must be an address like 'tcp://host:8786' or a dask Client, not {type(self.scheduler).__name__}")
            if self.executor == "serial":
                problems.append("scheduler cannot be used with executor 'serial' (a scheduler means the dask executor)")
            if self.workers is not None:
                problems.append(f"workers={self.workers} cannot be combined with a scheduler: the cluster decides how many workers it has")
        if problems:
            raise ParallelError("; ".join(problems))
        if self.scheduler is not None:
            object.__setattr__(self, "executor", "dask")

    def run_kwargs(self) -> dict:
        """Keyword arguments for :func:`run_replicates`."""
        return {"executor": self.executor, "workers": self.workers, "scheduler": self.scheduler,
                "chunk_size": self.chunk_size, "resume": self.resume, "progress": self.progress}

    def to_dict(self) -> dict:
        d = self.run_kwargs()
        if d["scheduler"] is not None and not isinstance(d["scheduler"], str):
            d["scheduler"] = f"<{type(d['scheduler']).__name__}>"
        return d


@contextlib.contextmanager
def executor_session(options: ExecutorOptions):
    """Share one executor among several :func:`run_replicates` calls (e.g. one per team size).

    With ``executor="dask"`` and no ``scheduler``, every call would start (and
    stop) a LocalCluster of its own, which costs seconds each
    (benchmarks/scaling.py reports it).  Inside this context one LocalCluster
    of ``options.workers`` single-threaded workers serves every call: the
    yielded options point at it.  Any other options are yielded unchanged (a
    process pool starts in a fraction of a second; a given scheduler is
    already running).  Results do not depend on it, bit for bit.

    Usage::

        with executor_session(opts) as session_opts:
            for team in teams:
                run_replicates(work_fn, params[team], seed, n, **session_opts.run_kwargs())

    Raises
    ------
    ParallelError
        ``options`` is not an :class:`ExecutorOptions`, or dask.distributed is missing.
    """
    if not isinstance(options, ExecutorOptions):
        raise ParallelError(f"executor_session needs ExecutorOptions, not {type(options).__name__}")
    if options.executor != "dask" or options.scheduler is not None:
        yield options
        return
    backend = _DaskBackend(options.workers or default_workers(), None)
    try:
        yield dataclasses.replace(options, scheduler=backend.client, workers=None)
    finally:
        backend.close(cancel=True)


# ----------------------------------------------------------------------------
# Seeds and chunks
# ----------------------------------------------------------------------------
def _root(seed) -> tuple:
    """(entropy, spawn_key, pool_size) of the root SeedSequence (what a task carries to its worker)."""
    try:
        ss = as_seed_sequence(seed)
    except SeedError as exc:
        raise ParallelError(str(exc)) from None
    return (ss.entropy, tuple(ss.spawn_key), ss.pool_size)


@dataclass(frozen=True)
class ChunkResult:
    """What one task returns.

    Attributes
    ----------
    items : tuple of (int, dict)
        Finished replicates and their records, in the order run.
    elapsed : float
        Time spent in the work function, measured in the worker [s].
    error : tuple or None
        ``(replicate, exception type, message, traceback)`` of the first
        replicate that raised; later replicates of the chunk were not run.
    """

    items: tuple
    elapsed: float
    error: tuple | None = None


def run_chunk(work_fn, params, root: tuple, indices) -> ChunkResult:
    """Run replicates ``indices`` of a sweep (the task every executor runs)."""
    entropy, key, pool = root
    items = []
    error = None
    t0 = time.perf_counter()
    for i in indices:
        stream = child(np.random.SeedSequence(entropy, spawn_key=tuple(key), pool_size=pool), int(i))
        try:
            items.append((int(i), normalise_record(work_fn(stream, params), int(i))))
        except Exception as exc:  # reported to the coordinator with the replicate index
            error = (int(i), type(exc).__name__, str(exc), traceback.format_exc())
            break
    return ChunkResult(tuple(items), time.perf_counter() - t0, error)


def auto_chunk_size(seconds_per_replicate: float, n_replicates: int, workers: int, target_seconds: float) -> int:
    """Replicates per task so that a task lasts about ``target_seconds``.

    ``ceil(target / t)`` clipped to ``[1, ceil(n / (4 workers))]``: long enough
    that scheduling costs stay small, short enough that every worker gets at
    least about four tasks (load balance) and an interruption loses little.

    Parameters
    ----------
    seconds_per_replicate : float
        Measured time of one replicate [s].
    n_replicates : int
        Replicates still to run [-].
    workers : int
        Workers that run them [-].
    target_seconds : float
        Wanted task duration [s].
    """
    cap = max(1, math.ceil(n_replicates / (4 * max(1, workers))))
    if not (seconds_per_replicate > 0) or not math.isfinite(seconds_per_replicate):
        return cap
    return int(min(cap, max(1, math.ceil(target_seconds / seconds_per_replicate))))


# ----------------------------------------------------------------------------
# Backends
# ----------------------------------------------------------------------------
class _Done:
    """A finished stand-in future for the serial backend."""

    def __init__(self, fn, args):
        self._fn, self._args = fn, args

    def result(self):
        return self._fn(*self._args)


class _SerialBackend:
    kind = "serial"
    in_flight = 1

    def __init__(self):
        self.workers = 1

    def submit(self, fn, *args):
        return _Done(fn, args)

    def wait_any(self, futures):
        return futures[:1]

    def result(self, fut):
        return fut.result()

    def close(self, cancel=False):
        pass


def _worker_init(coordinator_pid: int):  # pragma: no cover - runs in worker processes
    # Ctrl-C goes to the whole process group: only the coordinator handles it.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # A worker forked by the forkserver is not the coordinator's child, and it is
    # never told when the coordinator is SIGKILLed: it watches for that itself.
    threading.Thread(target=_watch_coordinator, args=(coordinator_pid,), daemon=True, name="rovsim-watchdog").start()


def _watch_coordinator(pid: int, interval: float = 0.5) -> None:  # pragma: no cover - runs in worker processes
    while True:
        time.sleep(interval)
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            os._exit(1)
        except OSError:  # exists, owned by someone else: pid reused, so ours is gone
            os._exit(1)


def _start_method() -> str:
    return "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"


class _ProcessBackend:
    kind = "process"
    in_flight = _IN_FLIGHT_PER_WORKER

    def __init__(self, workers: int):
        self.workers = workers
        self.method = _start_method()
        self.ctx = multiprocessing.get_context(self.method)
        if self.method == "forkserver":
            # Workers fork from a server that has numpy and rovsim imported already
            # ('__main__' stays, so functions of a guarded script still unpickle).
            self.ctx.set_forkserver_preload(["__main__", "rovsim.runtime.parallel"])
        self._start()

    def _start(self):
        from concurrent.futures import ProcessPoolExecutor

        self.pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=self.ctx, initializer=_worker_init,
                                        initargs=(os.getpid(),))

    def restart(self):
        self.close(cancel=True)
        self._start()

    def submit(self, fn, *args):
        return self.pool.submit(fn, *args)

    def wait_any(self, futures):
        from concurrent.futures import FIRST_COMPLETED, wait

        return list(wait(futures, return_when=FIRST_COMPLETED).done)

    def result(self, fut):
        return fut.result()

    def close(self, cancel=False):
        pool = getattr(self, "pool", None)
        if pool is None:
            return
        self.pool = None
        if cancel:  # do not wait for chunks nobody will read
            for proc in list((getattr(pool, "_processes", None) or {}).values()):
                try:
                    proc.terminate()
                except Exception:  # pragma: no cover - already gone
                    pass
        pool.shutdown(wait=True, cancel_futures=cancel)


@contextlib.contextmanager
def _environ_kept():
    """Undo the changes a LocalCluster makes to this process's environment when it starts.

    Its nannies set OMP/MKL/OPENBLAS_NUM_THREADS=1, PYTHONHASHSEED and others in
    ``os.environ`` for their worker processes (distributed 2026.11; a nanny
    that restarts a lost worker later may set them again).  Left there, they
    leak into every later subprocess of the caller: pool workers, or a
    command run with ``subprocess``, whose BLAS would then use one thread.
    """
    saved = dict(os.environ)
    try:
        yield
    finally:
        for k in [k for k in os.environ if k not in saved]:
            del os.environ[k]
        for k, v in saved.items():
            if os.environ.get(k) != v:
                os.environ[k] = v


class _DaskBackend:
    kind = "dask"
    in_flight = 2 * _IN_FLIGHT_PER_WORKER  # a scheduler round trip is slower than a pool's: keep more queued

    def __init__(self, workers: int, scheduler):
        try:
            import distributed
        except ImportError:
            raise ParallelError(f"the dask executor needs dask.distributed, which is not installed: {DASK_INSTALL}") from None
        self._distributed = distributed
        self.cluster = None
        self.client = None
        self._own_client = True
        self._futures = set()
        try:
            self._connect(distributed, workers, scheduler)
        except BaseException:
            self.close(cancel=True)
            raise
        self.workers = max(1, sum(self.client.nthreads().values()))
        # results are gathered on Dask's event loop as tasks finish (no blocking round trip per result)
        self._done = distributed.as_completed(loop=self.client.loop, with_results=True, raise_errors=False)
        self._results = {}

    def _connect(self, distributed, workers, scheduler):
        if scheduler is None:
            # Our own cluster's logs stay quiet: a failing task or a lost worker reaches the caller as
            # ReplicateError / ParallelError (or is rerun), while the workers' own ERROR lines are mostly
            # heartbeats that raced the shutdown on a busy machine.
            with _environ_kept():
                self.cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                        dashboard_address=":0", silence_logs=logging.CRITICAL)
            self.client = distributed.Client(self.cluster, set_as_default=False)
        elif isinstance(scheduler, distributed.Client):
            self.client, self._own_client = scheduler, False
        elif hasattr(scheduler, "scheduler_address"):  # a cluster object
            self.client = distributed.Client(scheduler, set_as_default=False)
        else:
            try:
                # connection timeout: dask's config distributed.comm.timeouts.connect (30 s by default)
                self.client = distributed.Client(scheduler, set_as_default=False)
            except (OSError, TimeoutError, ValueError) as exc:
                raise ParallelError(f"cannot connect to the Dask scheduler at {scheduler!r}: {exc}") from None
        try:
            self.client.wait_for_workers(1, timeout=60)
        except (TimeoutError, OSError) as exc:
            raise ParallelError(f"the Dask cluster at {self.client.scheduler.address} has no workers after 60 s: {exc}") from None

    def submit(self, fn, *args):
        fut = self.client.submit(fn, *args, pure=False)
        self._futures.add(fut)
        self._done.add(fut)
        return fut

    def wait_any(self, futures):
        batch = [next(self._done)] + list(self._done.next_batch(block=False))
        self._results.update(batch)
        return [fut for fut, _ in batch]

    def result(self, fut):
        self._futures.discard(fut)
        res = self._results.pop(fut, None)
        if fut.status != "finished" or not isinstance(res, ChunkResult):
            return fut.result()  # raises the task's error (or fetches a result not gathered yet)
        return res

    def close(self, cancel=False):
        client, self.client = getattr(self, "client", None), None
        if cancel and client is not None and self._futures:
            try:
                client.cancel(list(self._futures))
            except Exception:  # pragma: no cover - scheduler already gone
                pass
        self._futures = set()
        cluster, self.cluster = self.cluster, None
        try:
            if self._own_client and client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
        except Exception:
            if not cancel:
                raise
            # already failing or interrupted: do not hide that behind a shutdown error


def _make_backend(opts: ExecutorOptions, n_pending: int):
    if opts.executor == "serial":
        return _SerialBackend()
    workers = min(opts.workers or default_workers(), max(1, n_pending))
    if opts.executor == "process":
        return _ProcessBackend(workers)
    return _DaskBackend(workers, opts.scheduler)


def _check_work_fn(work_fn, params, executor: str) -> None:
    if not callable(work_fn):
        raise ParallelError(f"work_fn must be a callable work_fn(child, params) -> dict, not {type(work_fn).__name__}")
    if executor == "serial":
        return
    qual = getattr(work_fn, "__qualname__", "")
    if "<locals>" in qual or "<lambda>" in qual:
        raise ParallelError(f"work_fn {qual!r} must be a top-level function that worker processes can import "
                            "(not a lambda or a nested function); or use executor='serial'")
    main = sys.modules.get("__main__")
    if executor == "process" and getattr(work_fn, "__module__", None) == "__main__" and not os.path.isfile(getattr(main, "__file__", None) or ""):
        raise ParallelError(f"work_fn {qual!r} is defined in an interactive session, which pool workers cannot import; "
                            "define it in a module (or a script file), or use executor='serial' or 'dask'")
    main_file = getattr(main, "__file__", None)
    if executor == "process" and main_file is not None and not os.path.isfile(main_file):
        # Python's multiprocessing re-runs the main module's file in every new worker
        # (spawn/forkserver); a script read from standard input has none to re-run.
        raise ParallelError(f"the process pool cannot start from a main script with no file ({main_file!r}, e.g. "
                            "a script piped to python's standard input); save the script to a file, or use "
                            "executor='serial' or 'dask'")
    for what, obj in (("work_fn", work_fn), ("params", params)):
        try:
            pickle.dumps(obj)
        except Exception as exc:
            raise ParallelError(f"{what} cannot be sent to worker processes (pickling failed: {type(exc).__name__}: {exc}); "
                                "use plain data and top-level functions, or executor='serial'") from None


# ----------------------------------------------------------------------------
# The driver
# ----------------------------------------------------------------------------
def run_replicates(work_fn, params, seed, n_replicates, *, executor="process", workers=None, scheduler=None, store=None,
                   resume=False, chunk_size=None, progress=True) -> list:
    """Run ``n_replicates`` independent replicates of ``work_fn`` and return their results in index order.

    Parameters
    ----------
    work_fn : callable
        ``work_fn(child: numpy.random.SeedSequence, params) -> dict`` of int,
        float or bool scalars; a picklable top-level function (any callable
        for ``executor="serial"``).
    params : object
        Passed unchanged to every call; must be picklable, and, with a
        ``store``, describable in JSON (see :func:`rovsim.runtime.store.canonical`).
    seed : int or numpy.random.SeedSequence
        Root seed; replicate i gets ``np.random.SeedSequence(seed).spawn(n_replicates)[i]``.
    n_replicates : int
        Number of replicates (>= 0).
    executor : {"process", "serial", "dask"}
        See the module docstring.
    workers : int, optional
        Worker processes (default one per CPU; never more than replicates to run).
    scheduler : str or dask Client, optional
        A running Dask cluster (implies ``executor="dask"``).
    store : str or Path, optional
        Results directory: every finished replicate is written at once (:mod:`rovsim.runtime.store`).
    resume : bool
        Continue the run in ``store``; stored replicates are read, not rerun.
    chunk_size : int, optional
        Replicates per task (default: automatic, :func:`auto_chunk_size`).
    progress : bool
        Show a progress bar with rate and ETA when stderr is a terminal.

    Returns
    -------
    list of dict
        ``results[i]`` is replicate i's record (bools come back as 0/1 ints,
        numpy scalars as Python numbers).

    Raises
    ------
    ParallelError
        Bad options, an executor that cannot start, or workers that keep dying.
    ReplicateError
        The work function raised; the replicates finished so far are stored.
    rovsim.runtime.store.StoreError
        The results directory cannot be used (holds another run, is busy, ...).
    KeyboardInterrupt
        After cancelling the remaining work; everything finished is stored.
    """
    opts = ExecutorOptions(executor=executor, workers=workers, scheduler=scheduler, chunk_size=chunk_size,
                           resume=resume, progress=progress)
    if isinstance(n_replicates, bool) or not isinstance(n_replicates, (int, np.integer)) or n_replicates < 0:
        raise ParallelError(f"n_replicates={n_replicates!r} is not allowed: it must be an integer >= 0")
    n = int(n_replicates)
    root = _root(seed)
    _check_work_fn(work_fn, params, opts.executor)
    if opts.resume and store is None:
        raise ParallelError("resume=True needs a results directory (store=...) to resume from")

    results: list = [None] * n
    st = None
    if store is not None:
        if not isinstance(store, (str, os.PathLike)):
            raise ParallelError(f"store must be a directory path, not {type(store).__name__}")
        inputs, missions = describe_inputs(work_fn, params, {"entropy": root[0], "spawn_key": list(root[1]), "pool_size": root[2]})
        session = dict(opts.to_dict(), n_replicates=n, start_method=_start_method() if opts.executor == "process" else None)
        st = ResultsStore.open(Path(store), inputs, missions=missions, resume=opts.resume, session=session)
        for i, rec in st.records.items():
            if i < n:
                results[i] = rec
    try:
        pending = [i for i in range(n) if results[i] is None]
        label = getattr(work_fn, "__name__", "replicates")
        with progress_bar(n, desc=label, initial=n - len(pending), quiet=not opts.progress) as bar:
            if pending:
                _drive(opts, work_fn, params, root, pending, results, st, bar)
    except KeyboardInterrupt:
        if st is not None:
            print(f"interrupted: {len(st.records)} replicate(s) are saved in {st.directory}; "
                  "run the same command with --resume to finish", file=sys.stderr)
        raise
    finally:
        if st is not None:
            st.close()
    return results


def _drive(opts, work_fn, params, root, pending, results, st, bar) -> None:
    backend = _make_backend(opts, len(pending))
    ok = False
    try:
        _schedule(backend, opts, work_fn, params, root, pending, results, st, bar)
        ok = True
    finally:
        backend.close(cancel=not ok)


def _schedule(backend, opts, work_fn, params, root, pending, results, st, bar) -> None:
    queue = deque(pending)
    target = TARGET_CHUNK_SECONDS[backend.kind]
    limit = backend.workers * backend.in_flight
    size = opts.chunk_size or 1
    timed_reps, timed_seconds = 0, 0.0
    in_flight: dict = {}
    deaths: dict = {}  # replicate -> times a pool broke while it was in flight

    def submit_more():
        while queue and len(in_flight) < limit:
            k = min(size, len(queue))
            idx = tuple(queue.popleft() for _ in range(k))
            in_flight[backend.submit(run_chunk, work_fn, params, root, idx)] = idx

    def accept(res: ChunkResult):
        if st is not None:
            st.append(res.items)
        for i, rec in res.items:
            results[i] = rec
        bar.update(len(res.items))
        if res.error is not None:
            raise ReplicateError(*res.error)

    submit_more()
    while in_flight:
        done = backend.wait_any(list(in_flight))
        for fut in done:
            idx = in_flight.pop(fut)
            try:
                res = backend.result(fut)
            except Exception as exc:
                if not _is_broken_pool(exc):
                    hint = ("; the work function and its parameters must be importable by the workers (a function of an "
                            "installed module or of a script guarded by `if __name__ == '__main__'`)"
                            if isinstance(exc, (AttributeError, ImportError)) else "")
                    raise ParallelError(f"the {backend.kind} executor lost the task of replicates {idx[0]}-{idx[-1]}: "
                                        f"{type(exc).__name__}: {exc}{hint}") from exc
                # A pool worker died: keep what finished, rerun the rest in a fresh pool.
                lost = [idx] + _salvage(backend, in_flight, accept)
                in_flight.clear()
                for i in (i for chunk in lost for i in chunk):
                    deaths[i] = deaths.get(i, 0) + 1
                worst = max(deaths.values())
                if worst > _MAX_POOL_RESTARTS:
                    suspects = sorted(i for i, k in deaths.items() if k == worst)[:10]
                    raise ParallelError(f"worker processes died {worst} times while replicates {suspects} were running "
                                        f"(last: {exc}); is the work function crashing the interpreter or running out of memory?") from exc
                for chunk in sorted(lost, reverse=True):
                    queue.extendleft(reversed(chunk))
                backend.restart()
                break
            accept(res)
            timed_reps += len(res.items) + (res.error is not None)
            timed_seconds += res.elapsed
            if opts.chunk_size is None and timed_reps:
                size = auto_chunk_size(timed_seconds / timed_reps, len(pending), backend.workers, target)
        submit_more()


def _is_broken_pool(exc) -> bool:
    from concurrent.futures.process import BrokenProcessPool

    return isinstance(exc, BrokenProcessPool)


def _salvage(backend, in_flight: dict, accept) -> list:
    """After a pool broke: accept the chunks that did finish, return those that did not."""
    lost = []
    for fut, idx in list(in_flight.items()):
        if fut.done() and not fut.cancelled() and fut.exception() is None:
            accept(backend.result(fut))
        else:
            lost.append(idx)
    return lost
