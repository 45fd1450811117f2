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


# ----------------------------------------------------------------------------
# A replicate split into parts (rovsim.runtime.parallel.Split)
# ----------------------------------------------------------------------------
def split_n(params):
    """Parts per replicate."""
    return params["parts"]


def split_order(params):
    """Queue the parts last first (so parts finish out of order)."""
    return list(range(params["parts"]))[::-1]


def split_part(child, params, k):
    """Part k: synthetic_traverse on the replicate's sub-stream k (a pure function of child and k).

    Part params['bad_part'] of replicate params['bad'] raises while the file params['fail_flag'] exists;
    with params['log'], each call appends "replicate part" to that file first.
    """
    import numpy as np

    if params.get("log"):
        with open(params["log"], "a") as fh:
            fh.write(f"{_index(child)} {k}\n")
    sub = np.random.SeedSequence(child.entropy, spawn_key=tuple(child.spawn_key) + (k,), pool_size=child.pool_size)
    rec = synthetic_traverse(sub, params)
    if k == params.get("bad_part", -1) and _index(child) == params.get("bad", -1) and os.path.exists(params["fail_flag"]):
        raise ValueError(f"synthetic failure in part {k}")
    return (k, rec["time"])


def split_combine(child, params, parts):
    """The record: the parts' times in order (an order mix-up changes it), their sum, and which part came first."""
    assert [k for k, _ in parts] == list(range(params["parts"])), "parts must come in the order k = 0, 1, ..."
    rec = {f"time.{k}": t for k, t in parts}
    rec["total"] = sum(t for _, t in parts)
    return rec


def split_whole(child, params):
    """The unsplit replicate: combine of every part, run here in order."""
    return split_combine(child, params, [split_part(child, params, k) for k in range(params["parts"])])


def pid_traverse(child, params):
    """synthetic_traverse plus the pid of the process that ran it."""
    return dict(synthetic_traverse(child, params), pid=os.getpid())
