"""Work functions for tests/test_parallel.py and tests/test_store.py.

They live in a plain module (no pytest import) so that pool and Dask worker
processes can import them by name.  Each wraps :func:`_workloads.synthetic_traverse`,
so its results equal an undisturbed serial run of that function.
"""

from __future__ import annotations

import os
import signal
import time

from _workloads import synthetic_traverse


def _index(child) -> int:
    return int(child.spawn_key[-1])


def sleepy_traverse(child, params):
    """synthetic_traverse after sleeping params['sleep'] seconds (slow tasks for fault tests)."""
    time.sleep(params["sleep"])
    return synthetic_traverse(child, params)


def logged_traverse(child, params):
    """synthetic_traverse that appends its replicate index to params['log'] (one O_APPEND write per call)."""
    fd = os.open(params["log"], os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, f"{_index(child)}\n".encode())
    finally:
        os.close(fd)
    time.sleep(params.get("sleep", 0.0))
    return synthetic_traverse(child, params)


def die_once_traverse(child, params):
    """synthetic_traverse, except that the worker running replicate params['victim'] SIGKILLs itself the first time."""
    if _index(child) == params["victim"] and not os.path.exists(params["flag"]):
        with open(params["flag"], "w") as fh:
            fh.write(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
    return synthetic_traverse(child, params)


def failing_traverse(child, params):
    """synthetic_traverse that raises on replicate params['bad']."""
    if _index(child) == params["bad"]:
        raise ValueError(f"synthetic failure at replicate {params['bad']}")
    return synthetic_traverse(child, params)


def bad_record(child, params):
    """Returns a non-scalar result (a list), which the store must refuse."""
    return {"time": [1.0, 2.0]}
