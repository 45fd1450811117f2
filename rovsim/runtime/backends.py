"""Where a sweep's tasks run: the serial, process-pool and Dask backends, and the task itself.

A task is :func:`run_chunk`: replicates ``indices`` of a sweep, each from its
own child stream of the root seed (:mod:`rovsim.runtime.seeds`).  The driver
(:func:`rovsim.runtime.parallel.run_replicates`) submits tasks to one backend,
collects :class:`ChunkResult` objects and stores them as they come back.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import pickle
import signal
import sys
import threading
import time
import traceback
from dataclasses import dataclass

import numpy as np

from rovsim.errors import RovsimError
from rovsim.runtime.seeds import replicate_from_state
from rovsim.runtime.store import normalise_record

__all__ = ["EXECUTORS", "DASK_INSTALL", "ParallelError", "ChunkResult", "Split", "SharedProcessPool", "run_chunk", "run_part_chunk",
           "replicate_stream", "default_workers", "make_backend", "check_work_fn", "DaskBackend", "start_method", "mp_context"]

EXECUTORS = ("serial", "process", "dask")
DASK_INSTALL = 'pip install "rovsim[dask]"'
#: Tasks kept queued per worker.
IN_FLIGHT_PER_WORKER = 2


class ParallelError(RovsimError):
    """Bad executor options, or an executor that cannot be started or reached."""


def default_workers() -> int:
    """Number of CPUs this process may run on (``os.sched_getaffinity`` where available, else ``os.cpu_count()``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - macOS/Windows
        return max(1, os.cpu_count() or 1)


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


@dataclass(frozen=True)
class Split:
    """A replicate made of independent parts that may run as separate tasks.

    For a replicate whose work is a few long, independent pieces (the robots
    of a map-mode mission), one task per piece balances the workers far
    better than one task per replicate.  The parts of replicate i all get
    replicate i's stream, so ``combine(child, params, [part(child, params, k)
    for k in range(n_parts(params))])`` must equal ``work_fn(child, params)``
    (bit for bit): splitting changes where the work runs, never the record.

    Attributes
    ----------
    n_parts : callable
        ``n_parts(params) -> int``: parts per replicate (1: the replicate runs whole, unsplit).
    part : callable
        ``part(child, params, k) -> object``: part k's (picklable) result; a top-level function.
    combine : callable
        ``combine(child, params, parts) -> dict``: the replicate's record from its parts, in the order k = 0, 1, ...
        (run by the coordinator when the last part is in).
    order : callable or None
        ``order(params) -> sequence``: the order in which a replicate's parts are queued (every k once);
        longest first keeps the workers busy to the end.  None: k = 0, 1, ...
    """

    n_parts: object
    part: object
    combine: object
    order: object = None


def replicate_stream(root: tuple, i: int) -> np.random.SeedSequence:
    """Replicate ``i``'s stream: child i of the root ``root`` = (entropy, spawn_key, pool_size)
    (:func:`rovsim.runtime.seeds.replicate_from_state`)."""
    return replicate_from_state(root, int(i))


def run_chunk(work_fn, params, root: tuple, indices) -> ChunkResult:
    """Run replicates ``indices`` of a sweep (the task every executor runs)."""
    items = []
    error = None
    t0 = time.perf_counter()
    for i in indices:
        stream = replicate_stream(root, i)
        try:
            items.append((int(i), normalise_record(work_fn(stream, params), int(i))))
        except Exception as exc:  # reported to the coordinator with the replicate index
            error = (int(i), type(exc).__name__, str(exc), traceback.format_exc())
            break
    return ChunkResult(tuple(items), time.perf_counter() - t0, error)


def run_part_chunk(part_fn, params, root: tuple, units) -> ChunkResult:
    """Run parts ``units`` ((replicate, part) pairs) of a split sweep; items are ((i, k), part result)."""
    items = []
    error = None
    t0 = time.perf_counter()
    for i, k in units:
        try:
            items.append(((int(i), int(k)), part_fn(replicate_stream(root, i), params, int(k))))
        except Exception as exc:
            error = (int(i), type(exc).__name__, f"part {int(k)}: {exc}", traceback.format_exc())
            break
    return ChunkResult(tuple(items), time.perf_counter() - t0, error)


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


def start_method() -> str:
    return "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"


def mp_context():
    """The multiprocessing context of every worker process rovsim starts (:func:`start_method`).

    With forkserver, workers fork from a server that has numpy and rovsim
    imported already ('__main__' stays, so functions of a guarded script
    still unpickle); the preload is set before the first process starts the server.
    """
    ctx = multiprocessing.get_context(start_method())
    if start_method() == "forkserver":
        ctx.set_forkserver_preload(["__main__", "rovsim.runtime.parallel"])
    return ctx


class _ProcessBackend:
    kind = "process"
    in_flight = IN_FLIGHT_PER_WORKER

    def __init__(self, workers: int):
        self.workers = workers
        self.method = start_method()
        self.ctx = mp_context()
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


class SharedProcessPool:
    """One process pool lent to every sweep of an executor session (:func:`rovsim.runtime.parallel.executor_session`).

    Starting a pool (forkserver, worker imports) costs about half a second;
    a run of 19 team sizes would pay it 19 times.  The pool starts at the
    first sweep that borrows it and is shut down by :meth:`close`.  A sweep
    that ends in an error or an interruption terminates it (its chunks are
    not waited for); the next sweep starts a fresh one.  Results do not
    depend on it, bit for bit (every replicate is a pure function of its stream).
    """

    def __init__(self, workers: int):
        self.workers = int(workers)
        self._backend = None

    def lend(self) -> "_LentPool":
        if self._backend is None or getattr(self._backend, "pool", None) is None:
            self._backend = _ProcessBackend(self.workers)
        return _LentPool(self._backend)

    def close(self) -> None:
        if self._backend is not None:
            self._backend.close()
            self._backend = None


class _LentPool:
    """A sweep's view of a :class:`SharedProcessPool`: closing it normally leaves the pool running."""

    kind = "process"
    in_flight = IN_FLIGHT_PER_WORKER

    def __init__(self, backend: _ProcessBackend):
        self._b = backend
        self.workers = backend.workers

    def submit(self, fn, *args):
        return self._b.submit(fn, *args)

    def wait_any(self, futures):
        return self._b.wait_any(futures)

    def result(self, fut):
        return self._b.result(fut)

    def restart(self):
        self._b.restart()

    def close(self, cancel=False):
        if cancel:  # do not wait for chunks nobody will read; the session's next sweep starts a new pool
            self._b.close(cancel=True)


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


class DaskBackend:
    kind = "dask"
    in_flight = 2 * IN_FLIGHT_PER_WORKER  # a scheduler round trip is slower than a pool's: keep more queued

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


def make_backend(opts, n_pending: int):
    """The backend for ``opts`` (an :class:`rovsim.runtime.parallel.ExecutorOptions`) and ``n_pending`` replicates."""
    if opts.executor == "serial":
        return _SerialBackend()
    if opts.executor == "process" and opts.pool is not None:
        return opts.pool.lend()
    workers = min(opts.workers or default_workers(), max(1, n_pending))
    if opts.executor == "process":
        return _ProcessBackend(workers)
    return DaskBackend(workers, opts.scheduler)


def check_work_fn(work_fn, params, executor: str) -> None:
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
