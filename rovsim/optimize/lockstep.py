"""Lockstep batching: many blocking solvers in threads, their requests served in batches.

``scipy.optimize.minimize`` calls its objective one point at a time.  To give
:func:`rovsim.model.evaluation.evaluate_batch` big batches anyway, every solve runs
in its own thread, and each thread's evaluation request blocks until the
coordinator (the calling thread) serves it together with the requests of the
other solves of its *group*, in one ``evaluate`` call.

A group's round is served only when **every** running task of that group is
waiting, so the batches a group sees are a function of the group's tasks
alone: never of thread timing and never of other groups.  Running groups side
by side therefore changes when they finish, not what they compute.

Nothing here knows about rovers; :mod:`rovsim.optimize.design` supplies the tasks.
"""

from __future__ import annotations

import threading
from collections import deque

__all__ = ["Engine", "MAX_ACTIVE", "MAX_GROUPS"]

#: Concurrent tasks per group (the rest queue, in order).
MAX_ACTIVE = 256
#: Groups running at once (the rest queue, in the order they were added).
MAX_GROUPS = 8


class _Abort(BaseException):
    """Raised inside task threads when the coordinator stops (error or Ctrl-C)."""


class _Group:
    def __init__(self, key, tasks, evaluate):
        self.key = key
        self.tasks = list(tasks)
        self.evaluate = evaluate
        self.queue = deque(range(len(self.tasks)))
        self.active = set()
        self.pending = {}
        self.results = {}
        self.out = [None] * len(self.tasks)
        self.events = [threading.Event() for _ in self.tasks]
        self.n_done = 0
        self.n_reported = 0


class Engine:
    """Run groups of tasks; serve each group's requests in lockstep batches.

    Parameters
    ----------
    evaluate : callable
        Default ``evaluate(list_of_payloads) -> list_of_results`` for groups
        added without their own.
    max_active : int
        Concurrent tasks per group.
    max_groups : int
        Groups running at once.
    on_task_done : callable, optional
        ``on_task_done(n)`` after n more tasks finished (progress bars).

    Notes
    -----
    A task is ``task(request) -> result`` where ``request(payload)`` returns
    the evaluated payload.  :meth:`run` calls ``on_group_done(key, outputs)``
    in the coordinating thread each time a group finishes; it may
    :meth:`add_group` more groups.  An exception in a task or in ``evaluate``,
    or a KeyboardInterrupt, stops every thread and is re-raised by :meth:`run`.
    """

    def __init__(self, evaluate=None, max_active: int = MAX_ACTIVE, max_groups: int = MAX_GROUPS, on_task_done=None):
        self._evaluate = evaluate
        self._max_active = max(1, int(max_active))
        self._max_groups = max(1, int(max_groups))
        self._on_task_done = on_task_done
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._abort = False
        self._waiting = deque()
        self._running = []
        self._errors = []
        self._threads = []

    def add_group(self, key, tasks, evaluate=None) -> None:
        """Queue a group of tasks under ``key`` (served by ``evaluate`` or the engine's default)."""
        fn = evaluate or self._evaluate
        if fn is None:
            raise ValueError("no evaluate function for this group")
        with self._lock:
            self._waiting.append(_Group(key, tasks, fn))

    # -- coordinator -----------------------------------------------------
    def run(self, on_group_done=None) -> None:
        """Run until every group (including those added on the way) has finished."""
        try:
            while True:
                with self._lock:
                    while self._waiting and len(self._running) < self._max_groups:
                        g = self._waiting.popleft()
                        self._running.append(g)
                        self._fill(g)
                        self._wake.set()  # an empty group must be noticed as finished
                    if not self._running:
                        break
                self._step(on_group_done)
        except BaseException:
            self._stop()
            raise

    def _step(self, on_group_done):
        self._wake.wait(0.25)
        with self._lock:
            self._wake.clear()
            if self._errors:
                raise self._errors[0]
            batches, finished, progress = [], [], 0
            for g in self._running:
                progress += g.n_done - g.n_reported
                g.n_reported = g.n_done
                if len(g.pending) != len(g.active):
                    continue
                if g.queue and len(g.active) < self._max_active:
                    self._fill(g)
                    continue
                if not g.active:
                    finished.append(g)
                    continue
                batches.append((g, sorted(g.pending.items())))
                g.pending = {}
            for g in finished:
                self._running.remove(g)
        if progress and self._on_task_done is not None:
            self._on_task_done(progress)
        for g, batch in batches:
            results = g.evaluate([p for _, p in batch])
            with self._lock:
                for (i, _), r in zip(batch, results):
                    g.results[i] = r
            for i, _ in batch:
                g.events[i].set()
        for g in finished:
            if on_group_done is not None:
                on_group_done(g.key, g.out)
        if finished:
            with self._lock:
                self._threads = [t for t in self._threads if t.is_alive()]

    def _fill(self, g):
        # Lock held.  Start queued tasks of g up to max_active.
        while g.queue and len(g.active) < self._max_active:
            i = g.queue.popleft()
            g.active.add(i)
            t = threading.Thread(target=self._work, args=(g, i), daemon=True, name=f"rovsim-lockstep-{i}")
            self._threads.append(t)
            t.start()

    def _stop(self):
        self._abort = True
        with self._lock:
            groups = list(self._running)
        for g in groups:
            for e in g.events:
                e.set()
        for t in list(self._threads):
            t.join(timeout=5.0)

    # -- task threads ----------------------------------------------------
    def _request(self, g, i, payload):
        with self._lock:
            if self._abort:
                raise _Abort
            g.pending[i] = payload
            if len(g.pending) == len(g.active):
                self._wake.set()
        g.events[i].wait()
        g.events[i].clear()
        if self._abort:
            raise _Abort
        return g.results.pop(i)

    def _work(self, g, i):
        try:
            g.out[i] = g.tasks[i](lambda payload: self._request(g, i, payload))
        except _Abort:
            pass
        except BaseException as exc:  # handed to the coordinator, re-raised there
            with self._lock:
                self._errors.append(exc)
        finally:
            with self._lock:
                g.active.discard(i)
                g.n_done += 1
                self._wake.set()
