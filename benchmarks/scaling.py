"""Scaling benchmark: how much faster a process pool and a Dask LocalCluster run a fixed sweep than serial.

    python benchmarks/scaling.py                  # the fixed sweep (about 1-2 minutes on 2 cores)
    python benchmarks/scaling.py --json out.json  # also write the numbers as JSON
    python benchmarks/scaling.py --quick          # a tiny configuration (smoke test)

Every number is measured in this run; speed-ups are ratios against the serial
baseline measured in the same run (best of ``--repeats``, which is the least
noisy estimate on a shared machine; in the sweeps serial and the executors
take turns round by round, so a change of load hits them alike).  The
machine's load average at start and end is reported with the numbers.
Reported:

* the cost of one replicate of the work unit [s];
* the fixed start-up overhead of each executor: the wall time of a run of
  one near-empty replicate per worker (pool or cluster start, worker imports,
  first task, shutdown) [s];
* the per-task scheduling cost: worker-seconds per near-empty task, measured
  with one replicate per task after subtracting the start-up [s], and what it
  is as a fraction of an automatically sized chunk (goal < 5 %);
* the sweep: wall time serial / process pool / Dask, the end-to-end speed-up
  (start-up included) and the steady-state speed-up and parallel efficiency
  (start-up excluded); goal >= 1.7x on 2 cores;
* the machine's own ceiling: the speed-up of ``workers`` independent
  pure-Python processes over running them serially, timed in the same
  rounds (``workers``x on an idle machine; less when other jobs compete);
* the same for a sweep of tiny replicates with one replicate per task versus
  automatic chunks, to show what chunking buys.

The work unit of the fixed sweep is a real thesis-mode traverse
(:func:`rovsim.sim.traverse.thesis_replicate`, ``--work thesis``, the
default when the simulator is installed): the Table 4.3 design on the
canonical Mars mission, 500 replicates of a 100 km straight leg.  ``--work
synthetic`` uses :func:`tests/_workloads.synthetic_traverse` instead (a
bump-only thesis-mode traverse with the App. D cascade; 1000 replicates of
100 km).  The near-empty tasks and the tiny-replicate sweep always use the
synthetic unit.  Results of every executor are checked to be bit-for-bit
those of the serial run.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np


def thesis_work(child, params) -> dict:
    """One thesis-mode traverse as a :func:`rovsim.runtime.parallel.run_replicates` work unit.

    ``params``: ``design`` (RobotDesign), ``mission`` (Mission), ``distance`` [m].
    Returns the travel time [s], the distance driven [m], the status and the
    encounters per Table 3.3 class.
    """
    from rovsim.sim.traverse import thesis_replicate

    r = thesis_replicate(params["design"], params["mission"], params["distance"], child)
    return {"time": r.time, "distance": r.distance, "ok": r.status == "ok", **{f"n_{c}": n for c, n in r.counts.items()}}


def _has_simulator() -> bool:
    try:
        import rovsim.sim.traverse  # noqa: F401
    except ImportError:
        return False
    return True


def _timed(fn, repeats: int):
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _spin(n: int) -> int:
    """Pure-Python busy work of ``n`` iterations (no numpy, no rovsim): the machine's own parallel ceiling."""
    x = 0
    for i in range(n):
        x = (x * 1103515245 + i) & 0xFFFFFFFF
    return x


def _ceiling_contenders(workers: int, seconds: float):
    """(serial, parallel, pool): ``workers`` spins of about ``seconds`` each, serially and in a running pool.

    Their ratio is the speed-up the machine offers right now to ``workers``
    processes that share nothing: with other jobs competing it falls below
    ``workers``, and the executors cannot do better than it.
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    t0 = time.perf_counter()
    _spin(200_000)
    n = max(10_000, int(200_000 * seconds / max(time.perf_counter() - t0, 1e-6)))
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("fork"))
    list(pool.map(_spin, [1000] * workers))  # workers started before any timing
    return (lambda: [_spin(n) for _ in range(workers)]), (lambda: list(pool.map(_spin, [n] * workers))), pool


def _interleaved(fns: dict, repeats: int):
    """Best wall time [s] and last output of each of ``fns``, timed round-robin ``repeats`` times."""
    best = {k: np.inf for k in fns}
    outputs = {}
    for _ in range(repeats):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            outputs[k] = fn()
            best[k] = min(best[k], time.perf_counter() - t0)
    return best, outputs


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--work", choices=("thesis", "synthetic"), default=None,
                        help="work unit of the sweep: a real thesis-mode traverse (default when rovsim.sim.traverse exists) or the synthetic one")
    parser.add_argument("--replicates", type=int, default=None, help="replicates in the fixed sweep (default 500 thesis, 1000 synthetic)")
    parser.add_argument("--distance", type=float, default=None, help="straight leg of one replicate [m] (default 100 km)")
    parser.add_argument("--workers", type=int, default=2, help="workers of the pool and of the Dask LocalCluster (default 2)")
    parser.add_argument("--repeats", type=int, default=3, help="timings per measurement; the best is kept (default 3)")
    parser.add_argument("--no-dask", action="store_true", help="skip the Dask measurements")
    parser.add_argument("--quick", action="store_true", help="tiny configuration for a smoke test")
    parser.add_argument("--json", metavar="PATH", help="write the results as JSON")
    args = parser.parse_args(argv)
    work = args.work or ("thesis" if _has_simulator() else "synthetic")
    if work == "thesis" and not _has_simulator():
        parser.error("--work thesis needs rovsim.sim.traverse")
    defaults = {"thesis": (500, 100_000.0), "synthetic": (1000, 100_000.0)}[work]
    args.replicates = args.replicates or defaults[0]
    args.distance = args.distance or defaults[1]
    if args.quick:
        args.replicates, args.distance, args.repeats = 40, 1_000.0, 1

    from rovsim import __version__, load_mission
    from rovsim.io.mission import MISSIONS_DIR
    from rovsim.runtime.parallel import TARGET_CHUNK_SECONDS, auto_chunk_size, run_replicates

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the test-only work unit
    from _workloads import synthetic_params, synthetic_traverse

    from rovsim import named_design

    mission = load_mission(MISSIONS_DIR / "mars_viking1.toml")
    design = named_design("thesis-table-4.3")
    if work == "thesis":
        sweep_fn, params = thesis_work, {"design": design, "mission": mission, "distance": args.distance}
    else:
        sweep_fn, params = synthetic_traverse, synthetic_params(mission, design, distance=args.distance)
    empty = synthetic_params(mission, distance=1e-3)  # a near-empty task (~30 us)
    w, n, rep = args.workers, args.replicates, args.repeats
    use_dask = not args.no_dask
    if use_dask:
        try:
            import distributed  # noqa: F401
        except ImportError:
            print('dask.distributed is not installed (pip install "rovsim[dask]"): skipping Dask', file=sys.stderr)
            use_dask = False
    executors = ["process"] + (["dask"] if use_dask else [])
    out = {"work": work, "rovsim_version": __version__, "python": platform.python_version(), "numpy": np.__version__,
           "cpus": _cpus(), "workers": w, "replicates": n, "distance_m": args.distance, "repeats": rep,
           "load_average_start": _load()}

    def run(executor, p, k, chunk=None, seed=1, fn=synthetic_traverse):
        return run_replicates(fn, p, seed, k, executor=executor, workers=None if executor == "serial" else w,
                              chunk_size=chunk, progress=False)

    # -- start-up overhead: a run of one near-empty replicate per worker (the first pool also starts the forkserver) --
    startup = {}
    t0 = time.perf_counter()
    run("process", empty, w, chunk=1)
    startup["process_cold"] = time.perf_counter() - t0
    for ex in executors:
        startup[ex], _ = _timed(lambda ex=ex: run(ex, empty, w, chunk=1), rep)
    out["startup_s"] = startup

    client = cluster = None
    if use_dask:  # a running cluster, for the steady-state numbers (start-up excluded by construction)
        import logging

        import distributed

        cluster = distributed.LocalCluster(n_workers=w, threads_per_worker=1, processes=True, dashboard_address=":0",
                                           silence_logs=logging.CRITICAL)
        client = distributed.Client(cluster, set_as_default=False)

    def run_on_cluster(p, k, chunk=None, fn=synthetic_traverse):
        return run_replicates(fn, p, 1, k, scheduler=client, chunk_size=chunk, progress=False)

    # -- per-task scheduling cost [worker-seconds per task], near-empty tasks of one replicate --
    n_tasks = 50 if args.quick else 1000
    per_task = {}
    t1, _ = _timed(lambda: run("process", empty, n_tasks, chunk=1), rep)
    t2, _ = _timed(lambda: run("process", empty, 2 * n_tasks, chunk=1), rep)
    per_task["process"] = max(t2 - t1, 0.0) * w / n_tasks  # the start-up cancels in the difference
    if use_dask:
        t, _ = _timed(lambda: run_on_cluster(empty, n_tasks, chunk=1), rep)
        per_task["dask"] = t * w / n_tasks
    out["per_task_overhead_s"] = per_task

    # -- the fixed sweep: the executors take turns, round after round, so that a change of the machine's
    # load during the benchmark hits the baseline and the executors alike --
    contenders = {"serial": lambda: run("serial", params, n, fn=sweep_fn)}
    for ex in executors:
        contenders[ex] = lambda ex=ex: run(ex, params, n, fn=sweep_fn)
    if use_dask:
        contenders["dask_steady"] = lambda: run_on_cluster(params, n, fn=sweep_fn)
    spin_serial, spin_parallel, spin_pool = _ceiling_contenders(w, 0.05 if args.quick else 1.0)
    contenders["ceiling_serial"], contenders["ceiling_parallel"] = spin_serial, spin_parallel
    try:
        best, outputs = _interleaved(contenders, rep)
    finally:
        spin_pool.shutdown()
    out["machine_ceiling_speedup"] = best["ceiling_serial"] / best["ceiling_parallel"]
    t_serial, ref = best["serial"], outputs["serial"]
    per_rep = t_serial / n
    out["seconds_per_replicate"] = per_rep
    sweep = {"serial_s": t_serial}
    for ex in executors:
        t, res = best[ex], outputs[ex]
        if ex == "dask":
            t_steady, res2 = best["dask_steady"], outputs["dask_steady"]
        else:
            t_steady, res2 = max(t - startup[ex], 1e-12), res
        if res != ref or res2 != ref:
            raise SystemExit(f"{ex} results differ from serial: reproducibility is broken")
        c = auto_chunk_size(per_rep, n, w, TARGET_CHUNK_SECONDS[ex])
        sweep[ex] = {
            "wall_s": t,
            "speedup": t_serial / t,
            "steady_wall_s": t_steady,
            "steady_speedup": t_serial / t_steady,
            "efficiency": t_serial / (w * t_steady),
            "auto_chunk_size": c,
            "task_overhead_fraction": per_task[ex] / (c * per_rep),
            "identical_to_serial": True,
        }
    out["sweep"] = sweep
    if client is not None:
        client.close()
        cluster.close()

    # -- tiny replicates: one per task versus automatic chunks (process pool) --
    tiny = synthetic_params(mission, distance=2_000.0)
    n_tiny = 100 if args.quick else 4000
    best, outputs = _interleaved({"serial": lambda: run("serial", tiny, n_tiny),
                                  "one": lambda: run("process", tiny, n_tiny, chunk=1),
                                  "auto": lambda: run("process", tiny, n_tiny)}, rep)
    (t_tiny_serial, tiny_ref), (t_one, r_one), (t_auto, r_auto) = ((best[k], outputs[k]) for k in ("serial", "one", "auto"))
    if r_one != tiny_ref or r_auto != tiny_ref:
        raise SystemExit("process results differ from serial on the tiny sweep")
    out["tiny_sweep"] = {"replicates": n_tiny, "seconds_per_replicate": t_tiny_serial / n_tiny, "serial_s": t_tiny_serial,
                         "process_chunk1_s": t_one, "process_auto_s": t_auto,
                         "speedup_chunk1": t_tiny_serial / t_one, "speedup_auto": t_tiny_serial / t_auto,
                         "auto_chunk_size": auto_chunk_size(t_tiny_serial / n_tiny, n_tiny, w, TARGET_CHUNK_SECONDS["process"])}

    out["load_average_end"] = _load()
    _report(out, executors)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(out, fh, indent=2)
            fh.write("\n")
    return 0


def _cpus() -> int:
    from rovsim.runtime.parallel import default_workers

    return default_workers()


def _load():
    """1-minute load average of the machine (None where the platform has none): other work competing for the CPUs."""
    try:
        return round(os.getloadavg()[0], 2)
    except (AttributeError, OSError):  # pragma: no cover - Windows
        return None


def _report(out: dict, executors) -> None:
    s = out["sweep"]
    unit = "thesis-mode traverse" if out["work"] == "thesis" else "synthetic bump traverse"
    print(f"rovsim {out['rovsim_version']} scaling benchmark: {out['replicates']} replicates x "
          f"{out['seconds_per_replicate'] * 1e3:.2f} ms ({unit} of {out['distance_m'] / 1e3:g} km), "
          f"{out['workers']} workers, {out['cpus']} CPUs, best of {out['repeats']}")
    print(f"  start-up overhead: process pool {out['startup_s']['process']:.3f} s "
          f"(first pool, forkserver start included: {out['startup_s']['process_cold']:.3f} s)"
          + (f", Dask LocalCluster {out['startup_s']['dask']:.3f} s" if "dask" in executors else ""))
    print("  per-task cost: " + ", ".join(f"{ex} {out['per_task_overhead_s'][ex] * 1e3:.3f} ms" for ex in executors))
    print(f"  serial: {s['serial_s']:.3f} s")
    for ex in executors:
        e = s[ex]
        print(f"  {ex:8s}: {e['wall_s']:.3f} s  speed-up {e['speedup']:.2f}x end-to-end, {e['steady_speedup']:.2f}x on a running pool/cluster "
              f"(efficiency {e['efficiency']:.0%}); auto chunk {e['auto_chunk_size']} -> task overhead {e['task_overhead_fraction']:.2%}; "
              "results identical to serial")
    t = out["tiny_sweep"]
    print(f"  machine ceiling: {out['workers']} independent pure-Python processes run {out['machine_ceiling_speedup']:.2f}x "
          f"faster than serially right now (timed in the same rounds as the sweep; {out['workers']}x on an idle machine)")
    la, lb = out["load_average_start"], out["load_average_end"]
    if la is not None:
        busy = max(la, lb) > 0.25 * out["cpus"]
        print(f"  load average at start/end: {la:.2f}/{lb:.2f} on {out['cpus']} CPUs"
              + (" -- other work was competing for the CPUs: timings are noisy" if busy else ""))
    print(f"  tiny replicates ({t['replicates']} x {t['seconds_per_replicate'] * 1e3:.2f} ms), process pool: "
          f"one per task {t['speedup_chunk1']:.2f}x, automatic chunks of {t['auto_chunk_size']} {t['speedup_auto']:.2f}x")


if __name__ == "__main__":
    sys.exit(main())
