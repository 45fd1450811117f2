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

A replicate made of a few long, independent pieces (the robots of a
map-mode mission, minutes each) can be *split* (:class:`Split`): each piece
runs as its own task from the replicate's stream, and the coordinator
combines the pieces into the replicate's record, the same record bit for
bit.  Five map-mode replicates on two workers then take 2.5 rounds of work
instead of 3, and the long robots start first.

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
import math
import os
import sys
import traceback
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rovsim.errors import RovsimError
from rovsim.runtime.progress import progress_bar
from rovsim.runtime.backends import (
    DASK_INSTALL,
    EXECUTORS,
    ChunkResult,
    DaskBackend,
    ParallelError,
    SharedProcessPool,
    Split,
    check_work_fn,
    default_workers,
    make_backend,
    start_method,
    replicate_stream,
    run_chunk,
    run_part_chunk,
)
from rovsim.runtime.seeds import SeedError, as_seed_sequence, replicate_seed, seed_state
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
    "Split",
]

#: Wanted duration of one chunk [s]: at least 20x the per-task cost measured by benchmarks/scaling.py
#: on a busy 2-core machine (process pool 0.24-0.50 ms; 2-worker Dask LocalCluster 11-21 ms), so the
#: scheduling overhead stays under 5 % (docs/scaling.md has the numbers).
TARGET_CHUNK_SECONDS = {"serial": 0.1, "process": 0.1, "dask": 0.5}
_MAX_POOL_RESTARTS = 3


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
    pool : SharedProcessPool or None
        A process pool lent by :func:`executor_session` (``executor="process"``
        only); None: each sweep starts its own.  Not recorded: results do not depend on it.
    """

    executor: str = "process"
    workers: int | None = None
    scheduler: object = None
    chunk_size: int | None = None
    resume: bool = False
    progress: bool = True
    pool: object = None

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
        if self.pool is not None and not isinstance(self.pool, SharedProcessPool):
            problems.append(f"pool must be a SharedProcessPool (from executor_session) or None, not {type(self.pool).__name__}")
        elif self.pool is not None and (self.executor != "process" or self.scheduler is not None):
            problems.append("pool (a shared process pool) works only with executor 'process'")
        if problems:
            raise ParallelError("; ".join(problems))
        if self.scheduler is not None:
            object.__setattr__(self, "executor", "dask")

    def run_kwargs(self) -> dict:
        """Keyword arguments for :func:`run_replicates`."""
        return {"executor": self.executor, "workers": self.workers, "scheduler": self.scheduler,
                "chunk_size": self.chunk_size, "resume": self.resume, "progress": self.progress, "pool": self.pool}

    def to_dict(self) -> dict:
        d = self.run_kwargs()
        del d["pool"]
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
    yielded options point at it.  With ``executor="process"`` one process
    pool (:class:`SharedProcessPool`, started by the first call) serves every
    call: starting a pool costs about half a second, paid once instead of
    once per call.  Any other options are yielded unchanged (a given
    scheduler is already running; serial needs nothing).  Results do not
    depend on it, bit for bit.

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
    if options.executor == "process" and options.pool is None:
        shared = SharedProcessPool(options.workers or default_workers())
        try:
            yield dataclasses.replace(options, pool=shared)
        finally:
            shared.close()
        return
    if options.executor != "dask" or options.scheduler is not None:
        yield options
        return
    backend = DaskBackend(options.workers or default_workers(), None)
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
        return seed_state(as_seed_sequence(seed))
    except SeedError as exc:
        raise ParallelError(str(exc)) from None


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
# The driver
# ----------------------------------------------------------------------------
def run_replicates(work_fn, params, seed, n_replicates, *, executor="process", workers=None, scheduler=None, store=None,
                   resume=False, chunk_size=None, progress=True, split=None, pool=None, first=0) -> list:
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
    split : Split, optional
        Run each replicate as ``split.n_parts(params)`` separate part tasks
        (chunks then count parts), combined into its record by the
        coordinator when the last part is in; the record is the same as
        ``work_fn``'s, bit for bit.  A replicate is stored once all its parts
        are in: an interrupted run loses the parts of unfinished replicates.
    pool : SharedProcessPool, optional
        The process pool of an :func:`executor_session` (``executor="process"``), reused by every sweep of the session.
    first : int
        Run only replicates ``first .. n_replicates-1`` (each with its own stream, as always); the entries
        below ``first`` are None unless they are read from ``store``.  Lets a caller run a sweep in batches
        (0 <= first <= n_replicates).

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
                           resume=resume, progress=progress, pool=pool)
    if isinstance(n_replicates, bool) or not isinstance(n_replicates, (int, np.integer)) or n_replicates < 0:
        raise ParallelError(f"n_replicates={n_replicates!r} is not allowed: it must be an integer >= 0")
    n = int(n_replicates)
    if isinstance(first, bool) or not isinstance(first, (int, np.integer)) or not 0 <= first <= n:
        raise ParallelError(f"first={first!r} is not allowed: it must be an integer with 0 <= first <= n_replicates = {n}")
    first = int(first)
    root = _root(seed)
    check_work_fn(work_fn, params, opts.executor)
    order = _split_order(split, params, opts.executor)
    if opts.resume and store is None:
        raise ParallelError("resume=True needs a results directory (store=...) to resume from")

    results: list = [None] * n
    st = None
    if store is not None:
        if not isinstance(store, (str, os.PathLike)):
            raise ParallelError(f"store must be a directory path, not {type(store).__name__}")
        inputs, missions = describe_inputs(work_fn, params, {"entropy": root[0], "spawn_key": list(root[1]), "pool_size": root[2]})
        session = dict(opts.to_dict(), n_replicates=n, start_method=start_method() if opts.executor == "process" else None)
        st = ResultsStore.open(Path(store), inputs, missions=missions, resume=opts.resume, session=session)
        for i, rec in st.records.items():
            if i < n:
                results[i] = rec
    try:
        pending = [i for i in range(first, n) if results[i] is None]
        label = getattr(work_fn, "__name__", "replicates")
        per = 1 if order is None else len(order)  # a split run counts parts
        with progress_bar((n - first) * per, desc=label, initial=(n - first - len(pending)) * per,
                          quiet=not opts.progress) as bar:
            if pending:
                _drive(opts, (work_fn, split, order), params, root, pending, results, st, bar)
    except KeyboardInterrupt:
        if st is not None:
            print(f"interrupted: {len(st.records)} replicate(s) are saved in {st.directory}; "
                  "run the same command with --resume to finish", file=sys.stderr)
        raise
    finally:
        if st is not None:
            st.close()
    return results


def _split_order(split, params, executor: str):
    """The validated queue order of a replicate's parts (None: the replicate runs whole)."""
    if split is None:
        return None
    if not isinstance(split, Split):
        raise ParallelError(f"split must be a rovsim.runtime.parallel.Split or None, not {type(split).__name__}")
    n = split.n_parts(params)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ParallelError(f"split.n_parts(params) = {n!r} is not allowed: it must be an integer >= 1")
    if n == 1:
        return None
    order = list(range(int(n))) if split.order is None else [int(k) for k in split.order(params)]
    if sorted(order) != list(range(int(n))):
        raise ParallelError(f"split.order(params) = {order!r} must list every part 0..{int(n) - 1} once")
    check_work_fn(split.part, params, executor)
    return order


def _drive(opts, work, params, root, pending, results, st, bar) -> None:
    n_units = len(pending) * (1 if work[2] is None else len(work[2]))
    backend = make_backend(opts, n_units)
    ok = False
    try:
        _schedule(backend, opts, work, params, root, pending, results, st, bar)
        ok = True
    finally:
        backend.close(cancel=not ok)


class _Parts:
    """The coordinator's side of a split sweep: parts in, whole replicate records out."""

    def __init__(self, split: Split, params, root, n_parts: int):
        self.split, self.params, self.root, self.n = split, params, root, n_parts
        self.got: dict = {}

    def add(self, items) -> list:
        """Take ((i, k), result) items; return (i, record) of every replicate now complete."""
        done = []
        for (i, k), val in items:
            have = self.got.setdefault(i, {})
            have[k] = val
            if len(have) == self.n:
                del self.got[i]
                try:
                    rec = self.split.combine(replicate_stream(self.root, i), self.params, [have[q] for q in range(self.n)])
                    done.append((i, normalise_record(rec, i)))
                except Exception as exc:
                    raise ReplicateError(i, type(exc).__name__, f"combining its parts: {exc}", traceback.format_exc()) from exc
        return done


def _schedule(backend, opts, work, params, root, pending, results, st, bar) -> None:
    work_fn, split, order = work
    if order is None:
        queue = deque(pending)
        task, fn, parts = run_chunk, work_fn, None
    else:
        queue = deque((i, k) for i in pending for k in order)
        task, fn, parts = run_part_chunk, split.part, _Parts(split, params, root, len(order))
    n_units = len(queue)
    target = TARGET_CHUNK_SECONDS[backend.kind]
    limit = backend.workers * backend.in_flight
    size = opts.chunk_size or 1
    timed_reps, timed_seconds = 0, 0.0
    in_flight: dict = {}
    deaths: dict = {}  # replicate (or (replicate, part)) -> times a pool broke while it was in flight

    def submit_more():
        while queue and len(in_flight) < limit:
            k = min(size, len(queue))
            idx = tuple(queue.popleft() for _ in range(k))
            in_flight[backend.submit(task, fn, params, root, idx)] = idx

    def accept(res: ChunkResult):
        items = res.items if parts is None else parts.add(res.items)
        if st is not None and items:
            st.append(items)
        for i, rec in items:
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
                size = auto_chunk_size(timed_seconds / timed_reps, n_units, backend.workers, target)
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
