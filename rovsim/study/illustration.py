"""The main job's illustrations: a map-mode replicate in a child process, and the ground it drove on.

:func:`map_illustration` runs one map-mode replicate (with tracks) in a child
process with a wall-time budget; :func:`map_window_data` rebuilds that
replicate's terrain map from its stream and collects, as JSON-ready data, what
the map figure draws (:func:`rovsim.report.run.plot_map` only draws it).

Units: lengths [m], angles [rad].
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["map_illustration", "map_window_data"]


def _map_worker(params, child, conn) -> None:  # pragma: no cover - runs in a child process
    try:
        from rovsim.sim.mission.executor import run_mission

        conn.send(("ok", run_mission(params, child, record_tracks=True)))
    except BaseException as exc:  # reported to the parent, which decides
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


def map_illustration(params, child, seconds: float) -> tuple:
    """Run one map-mode replicate (with tracks) in a child process, stopped after ``seconds`` [s].

    Returns ``(MissionRun, None)``, or ``(None, note)`` when it failed or ran
    out of time (the child process is then terminated).  Map mode's cost
    grows steeply with the number of rocks a design must drive round: a
    design with a bump limit of a millimetre avoids nearly all of them.
    """
    from rovsim.runtime.backends import mp_context

    ctx = mp_context()
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_map_worker, args=(params, child, send), daemon=True)
    try:
        proc.start()
    except (RuntimeError, OSError) as exc:  # e.g. a script without an ``if __name__ == "__main__":`` guard
        recv.close()
        send.close()
        return None, f"map figure not made: could not start its child process ({type(exc).__name__}: {str(exc).strip()[:120]})"
    send.close()
    try:
        if recv.poll(seconds):
            kind, value = recv.recv()
        else:
            kind, value = "timeout", None
    except (EOFError, OSError):
        kind, value = "error", "the child process ended without a result"
    finally:
        recv.close()
        if proc.is_alive():
            proc.terminate()
        proc.join(10)
    if kind == "ok":
        return value, None
    if kind == "timeout":
        return None, (f"map figure not made: the map-mode replicate did not finish within {seconds:g} s "
                      "(raise --map-seconds or lower --map-window)")
    return None, f"map figure not made: the map-mode replicate failed with {value}"


def map_window_data(run, team_result, mission, seed, window: float) -> dict:
    """The ground and tracks of a map-mode window replicate, as JSON-ready data (SI).

    Obstacles are those whose centre lies within 3 m of a robot's planned
    window legs; slope cells within the same band are listed with their
    slope vector g [rad] (along-track slope on heading u is g·u).
    """
    from rovsim.sim.mission.executor import MissionParams, replicate_map, route_legs
    from rovsim.sim.traversability import Traversability

    design = team_result.design.design
    params = MissionParams(team_result.plan, design, mission, mode="map", window=window, traversability=team_result.traversability)
    tmap = replicate_map(params, seed)
    trav = team_result.traversability if team_result.traversability is not None else Traversability.analytic(design)
    legs = [(j, leg) for j, rp in enumerate(team_result.plan.robots) for leg in route_legs(rp, window)]
    margin = 3.0
    parts = [tmap.obstacles_near_segment((leg.x0, leg.y0), (leg.x1, leg.y1), margin) for _, leg in legs if leg.length > 0]
    if parts:
        obs = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
        _, keep = np.unique(obs["id"], return_index=True)
        obs = {k: v[keep] for k, v in obs.items()}
    else:
        obs = {"kind": np.zeros(0, int), "x": np.zeros(0), "y": np.zeros(0), "diameter": np.zeros(0), "id": np.zeros(0, int)}
    limit = np.where(obs["kind"] == 0, trav.rock_or_bump_limit, trav.ditch_limit)
    a = tmap.slope_cell
    xs = [leg.x0 for _, leg in legs] + [leg.x1 for _, leg in legs]
    ys = [leg.y0 for _, leg in legs] + [leg.y1 for _, leg in legs]
    for rb in run.robots:  # detours can leave the band round the planned legs: keep every track in the frame
        for tr in rb.tracks:
            a_ = np.asarray(tr, float).reshape(-1, 2)
            xs += a_[:, 0].tolist()
            ys += a_[:, 1].tolist()
    box = (min(xs) - margin, max(xs) + margin, min(ys) - margin, max(ys) + margin) if xs else (-1.0, 1.0, -1.0, 1.0)
    ix, iy = np.meshgrid(np.arange(math.floor(box[0] / a), math.floor(box[1] / a) + 1),
                         np.arange(math.floor(box[2] / a), math.floor(box[3] / a) + 1), indexing="ij")
    g = tmap.slope_vectors(ix.ravel(), iy.ravel())
    steep = np.hypot(g[:, 0], g[:, 1]) > min(trav.theta_up, trav.theta_dn)
    return {
        "schema": "rovsim.map_window/1",
        "window_m": float(window),
        "box_m": list(box),
        "traversability": trav.to_dict(),
        "obstacles": {"kind": obs["kind"].tolist(), "x_m": obs["x"].tolist(), "y_m": obs["y"].tolist(),
                      "diameter_m": obs["diameter"].tolist(), "traversable": (obs["diameter"] <= limit).tolist()},
        "slope_cell_m": float(a),
        "steep_cells": {"ix": ix.ravel()[steep].tolist(), "iy": iy.ravel()[steep].tolist(),
                        "g_rad": g[steep].tolist()},
        "legs": [{"robot": j, "x0_m": leg.x0, "y0_m": leg.y0, "x1_m": leg.x1, "y1_m": leg.y1} for j, leg in legs],
        "tracks": [{"robot": rb.robot, "status": rb.status, "track_m": [np.asarray(t).tolist() for t in rb.tracks],
                    "planned_m": rb.planned_distance, "driven_m": rb.driven_distance,
                    "counts": {k: int(v) for k, v in rb.counts.items()}} for rb in run.robots],
    }
