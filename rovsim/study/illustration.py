"""The main job's illustrations: a map-mode replicate in a child process, and the ground it drove on.

:func:`map_illustration` runs one map-mode replicate (with tracks) in a child
process with a wall-time budget; :func:`map_window_data` rebuilds that
replicate's terrain map from its stream and collects, as JSON-ready data, what
the map figure draws (:func:`rovsim.report.run.plot_map` only draws it).  When a
robot of the replicate is blocked, the data hold its certificate
(:func:`certificate_figure_data`: the chain's keep-out discs, cells and curve,
the corridor edges, the certificate's own words) and the window is centred on it.

Units: lengths [m], angles [rad].
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["map_illustration", "map_window_data", "certificate_figure_data"]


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


def _leg_frame(A, B):
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    D = float(np.hypot(*(B - A)))
    e = (B - A) / D
    return A, D, e, np.array([-e[1], e[0]])


def certificate_figure_data(robot: int, leg_verdict: dict) -> dict:
    """What the map figure draws of a blocked leg's certificate (JSON-ready, SI, world frame).

    ``leg_verdict`` is a :attr:`rovsim.sim.mission.executor.RobotRun.leg_verdict`
    with a certificate.  Keys: ``robot``, ``leg``, ``start_m``/``goal_m``,
    ``kind``, ``uses_walls``, ``words`` (the certificate's own verdict),
    ``corridor_m`` (W), ``discs`` (the chain's discs: ``x_m``, ``y_m`` and
    ``keepout_radius_m``, the rock radius plus half the footprint, which is
    what stops the robot's centre), ``cells`` (``ix``, ``iy`` of the chain's
    slope cells, side ``cell_side_m``), ``curve_m`` (the chain's closed curve,
    (:attr:`rovsim.sim.map.certificate.Certificate.curve`), ``null`` where it passes outside the
    corridor), ``corridor_edges_m`` (the two lines |d| = W along the leg, t
    from -W to D + W) and ``centre_m`` (centre of the chain's members).
    """
    from rovsim.sim.mission.executor import certificate_centre

    cert = leg_verdict["certificate"]
    a = float(leg_verdict["slope_cell_m"])
    A, D, e, nrm = _leg_frame(leg_verdict["start_m"], leg_verdict["goal_m"])
    W = float(cert["W"])
    edges = [[(A - W * e + s * W * nrm).tolist(), (A + (D + W) * e + s * W * nrm).tolist()] for s in (-1.0, 1.0)]
    dc = np.asarray(cert["disc_centres"], float).reshape(-1, 2)
    ij = np.asarray(cert["cell_ij"], int).reshape(-1, 2)
    n_discs, n_cells = int(dc.shape[0]), int(ij.shape[0])
    what = f"{n_discs} keep-out disc{'s' if n_discs != 1 else ''}" + (
        f" and {n_cells} slope cell{'s' if n_cells != 1 else ''}" if n_cells else "")
    if cert["uses_walls"]:
        headline = f"certificate: a chain of {what} from wall to wall, blocked within W = {W:g} m"
    elif cert["kind"] in ("encloses_A", "encloses_B"):
        headline = f"certificate: a ring of {what} round the {'start' if cert['kind'] == 'encloses_A' else 'goal'}, blocked in any corridor"
    else:
        headline = f"certificate: the {'start' if cert['kind'] == 'start_covered' else 'goal'} lies inside an obstacle"
    return {
        "robot": int(robot), "leg": int(leg_verdict["leg"]), "start_m": list(map(float, A)),
        "goal_m": [float(x) for x in leg_verdict["goal_m"]], "kind": cert["kind"], "uses_walls": bool(cert["uses_walls"]),
        "words": cert["verdict"], "headline": headline, "corridor_m": W,
        "discs": {"x_m": dc[:, 0].tolist(), "y_m": dc[:, 1].tolist(),
                  "keepout_radius_m": [float(r) for r in cert["disc_radii"]]},
        "cells": {"ix": ij[:, 0].tolist(), "iy": ij[:, 1].tolist()}, "cell_side_m": a,
        "curve_m": list(cert["curve"]),  # the certificate's own closed curve (None where it passes outside)
        "corridor_edges_m": edges, "centre_m": list(certificate_centre(cert, a)),
    }


def map_window_data(run, team_result, mission, seed, window: float) -> dict:
    """The ground and tracks of a map-mode window replicate, as JSON-ready data (SI).

    Obstacles are those whose centre lies within 3 m of a robot's planned
    window legs; slope cells within the same band are listed with their
    slope vector g [rad] (along-track slope on heading u is g·u).  When a
    robot is blocked, ``certificate`` holds the first blocked robot's
    certificate (:func:`certificate_figure_data`; otherwise None), the
    obstacles within 3 m of its curve are added and the window is centred on
    the chain's members, 3 m beyond its discs and its curve.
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
    blocked = next((rb for rb in run.robots if rb.status == "blocked" and rb.certificate is not None), None)
    cert = None if blocked is None else certificate_figure_data(blocked.robot, blocked.leg_verdict)
    if cert is not None:
        pts = [p for p in cert["curve_m"] if p is not None] + [[x, y] for x, y in zip(cert["discs"]["x_m"], cert["discs"]["y_m"])]
        parts += [tmap.obstacles_near_segment(p, q, margin) for p, q in zip(pts[:-1], pts[1:])]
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
    if cert is not None:  # centred on the certificate: its discs (keep-out radii) and curve, 3 m beyond
        cx, cy = cert["centre_m"]
        r = np.asarray(cert["discs"]["keepout_radius_m"], float)
        ext = [abs(x - cx) + rr for x, rr in zip(cert["discs"]["x_m"], r)] + [abs(y - cy) + rr for y, rr in zip(cert["discs"]["y_m"], r)]
        ext += [max(abs(p[0] - cx), abs(p[1] - cy)) for p in cert["curve_m"] if p is not None]
        half = max(ext, default=0.0) + margin
        box = (cx - half, cx + half, cy - half, cy + half)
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
        "certificate": cert,
        "tracks": [{"robot": rb.robot, "status": rb.status, "track_m": [np.asarray(t).tolist() for t in rb.tracks],
                    "planned_m": rb.planned_distance, "driven_m": rb.driven_distance,
                    "counts": {k: int(v) for k, v in rb.counts.items()}} for rb in run.robots],
    }
