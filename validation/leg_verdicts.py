"""Certified leg verdicts of the optimal designs: ok, blocked (with a certificate) or unresolved, at W = 25 m and widened to 100 m.

Usage::

    python validation/leg_verdicts.py OUTDIR [--quick] [--legs N] [--length L] [--seed S]

For each team size r in 12..16, the optimal design of the default run's
tradespace (``run_tradespace(mission, teams, starts=16, seed=0)`` as
:func:`rovsim.study.optimise.optimise` calls it, ``missions/mars_viking1.toml``) drives N (default 20) straight
legs of L (default 400) m, each from the origin at a uniform random heading
on its own map (:func:`rovsim.sim.map.agent.map_replicate`; leg i of team r
uses the stream ``team_seed(S, r)`` child ``(i,)`` of
:mod:`rovsim.runtime.seeds`, its map child ``(i, 0)``, its heading ``(i, 1)``).
Every leg is decided twice (:func:`rovsim.sim.map.leg_verdict.decide_leg`
through :func:`rovsim.sim.map.agent.traverse_leg`), on a fresh copy of the
same map:

* ``w25_fail``: corridor half-width W = 25 m, ``on_blocked = "fail"``;
* ``widen_100``: W = 25 m, ``on_blocked = "widen"`` up to ``max_corridor`` = 100 m.

Recorded per leg: the verdict, the W of the deciding attempt (the W needed),
the grid side, every attempt, the certificate's kind and members, the wall
time of the leg [s] (map built lazily inside it, as in a run), the planner's
statistics and the ESLV of a finished leg (straight distance / time).  Per
team and policy: the counts of ok / blocked / unresolved with the W each
needed, the ESLV (Eq. 3.8: straight distance / mean time of the finished
legs, with its 95 % CI, as :meth:`rovsim.sim.traverse_results.TraverseBatch.eslv`)
and the mean of the per-leg ESLVs, the median leg wall time and the
max / median ratio, with the legs slower than 10x the median of their design
and policy (and their planner statistics).

``--leg-timeout S`` stops a leg after S seconds (each leg then runs in a
forked child, one at a time, timed inside the child) and records it as
"timeout" with wall time S, a lower bound: a verdict that takes that long is
itself a finding.

Writes OUTDIR/leg_verdicts.json, OUTDIR/leg_verdicts.csv (one row per team,
policy and leg) and OUTDIR/leg_verdicts.png (stacked bars of the verdicts
per team, W = 25 m against widening to 100 m).  ``--quick``: teams 12 and 16,
2 legs of 60 m (a smoke test, not a finding).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import statistics
import sys
import time
from pathlib import Path

TEAMS = (12, 13, 14, 15, 16)
QUICK_TEAMS = (12, 16)
POLICIES = ("w25_fail", "widen_100")
VERDICTS = ("ok", "blocked", "unresolved", "timeout")  # "timeout": stopped by --leg-timeout
POLICY_LABEL = {"w25_fail": "W = 25 m, no widening", "widen_100": "widen to W = 100 m"}
SLOW_FACTOR = 10.0
STATS = ("windows", "widenings", "backups", "cut_tests", "nodes", "site_growths", "max_band_m", "max_excursion_m")


def policy_options(policy):
    """The :class:`PlannerOptions` of a policy."""
    from rovsim.sim.map.path_planner import PlannerOptions

    if policy == "w25_fail":
        return PlannerOptions(corridor=25.0, on_blocked="fail")
    if policy == "widen_100":
        return PlannerOptions(corridor=25.0, on_blocked="widen", max_corridor=100.0)
    raise ValueError(f"unknown policy {policy!r}")


def optimal_designs(mission, teams):
    """{r: RobotDesign}: the default run's tradespace optimum of every feasible team size."""
    from rovsim.tradespace import run_tradespace

    # the call of rovsim.study.optimise.optimise (starts=16, seed=0) without strategy (b), which does not change the designs
    ts = run_tradespace(mission, list(teams), starts=16, seed=0, progress=False, strategy_b=False)
    return {r: ts.teams[r].design for r in sorted(ts.teams) if ts.teams[r].feasible}


def certificate_summary(cert):
    """Kind, member counts and members of a certificate dict (or empties)."""
    if cert is None:
        return {"cert_kind": "", "cert_members": 0, "cert_discs": 0, "cert_cells": 0, "cert_uses_walls": None,
                "cert_chain": []}
    chain = [list(m) for m in cert["chain"]]
    return {"cert_kind": cert["kind"], "cert_members": len(chain),
            "cert_discs": sum(m[0] == "disc" for m in chain), "cert_cells": sum(m[0] == "cell" for m in chain),
            "cert_uses_walls": bool(cert["uses_walls"]), "cert_chain": chain,
            "cert_t_range_m": list(cert["t_range"]), "cert_d_range_m": list(cert["d_range"])}


def run_leg(design, mission, length, ss, policy):
    """One leg decided under ``policy``: a flat record (and the TraverseResult)."""
    from rovsim.sim.map.agent import map_replicate

    t0 = time.perf_counter()
    r = map_replicate(design, mission, length, ss, planner=policy_options(policy))
    wall = time.perf_counter() - t0
    info = r.info
    ok = r.status == "ok"
    rec = {
        "policy": policy, "verdict": info["verdict"], "corridor_m": info["corridor_m"],
        "resolution_m": info["resolution_m"], "n_attempts": len(info["attempts"]), "attempts": info["attempts"],
        "wall_s": wall, "heading_rad": info["heading_rad"], "straight_m": r.straight_distance,
        "time_s": r.time if ok else None, "distance_m": r.distance if ok else None,
        "eslv_m_s": r.eslv if ok else None, "tortuosity": r.distance / r.straight_distance if ok else None,
        "blocked_reason": info["blocked_reason"], "verdict_words": info["verdict_words"],
        **{k: info[k] for k in STATS},
        **certificate_summary(info["certificate"]),
    }
    return rec, r


def _leg_child(conn, design, mission, length, ss, policy):
    try:
        conn.send(run_leg(design, mission, length, ss, policy))
    finally:
        conn.close()


def run_leg_limited(design, mission, length, ss, policy, timeout):
    """:func:`run_leg`, in a forked child stopped after ``timeout`` [s] (None: in this process, no limit).

    A stopped leg is recorded with verdict "timeout" and wall time ``timeout`` (a lower bound); its result is None.
    """
    if timeout is None:
        return run_leg(design, mission, length, ss, policy)
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_leg_child, args=(send, design, mission, length, ss, policy), daemon=True)
    proc.start()
    send.close()
    try:
        if recv.poll(timeout):
            out = recv.recv()
            proc.join()
            return out
    except EOFError:
        pass
    proc.kill()
    proc.join()
    rec = {"policy": policy, "verdict": "timeout", "corridor_m": None, "resolution_m": None, "n_attempts": 0,
           "attempts": [], "wall_s": float(timeout), "heading_rad": None, "straight_m": length, "time_s": None,
           "distance_m": None, "eslv_m_s": None, "tortuosity": None, "blocked_reason": None,
           "verdict_words": f"stopped after {timeout:g} s without a verdict", **{k: None for k in STATS},
           **certificate_summary(None)}
    return rec, None


def team_summary(recs, results, v):
    """Counts, W needed, ESLV and timing of one team under one policy."""
    from rovsim.sim.traverse_results import TraverseBatch

    counts = {s: sum(r["verdict"] == s for r in recs) for s in VERDICTS}
    w_needed = {s: [f"{r['corridor_m']:g}" if r["corridor_m"] is not None else "unknown" for r in recs
                    if r["verdict"] == s] for s in counts}  # "unknown": stopped before a verdict
    w_hist = {s: {w: w_needed[s].count(w) for w in sorted(set(w_needed[s]), key=lambda x: (len(x), x))} for s in counts}
    kinds = {}
    for r in recs:
        if r["verdict"] == "blocked":
            kinds[r["cert_kind"]] = kinds.get(r["cert_kind"], 0) + 1
    done = [x for x in results if x is not None]
    est = TraverseBatch.from_results(done, "map", v).eslv() if done else {"eslv": None, "lo": None, "hi": None,
                                                                            "se": None, "n": 0, "n_not_ok": 0}
    est["n_not_ok"] += len(results) - len(done)  # stopped legs did not finish either
    per_leg = [r["eslv_m_s"] for r in recs if r["eslv_m_s"] is not None]
    if len(per_leg) > 1:
        from scipy.stats import t as student

        m = statistics.fmean(per_leg)
        half = float(student.ppf(0.975, len(per_leg) - 1)) * statistics.stdev(per_leg) / math.sqrt(len(per_leg))
        leg_mean = {"mean": m, "lo": m - half, "hi": m + half, "n": len(per_leg)}
    else:
        leg_mean = {"mean": per_leg[0] if per_leg else None, "lo": None, "hi": None, "n": len(per_leg)}
    walls = [r["wall_s"] for r in recs]
    med = statistics.median(walls)
    slow = [{"leg": r["leg"], "wall_s": r["wall_s"], "ratio_to_median": r["wall_s"] / med, "verdict": r["verdict"],
             "attempts": r["attempts"], **{k: r[k] for k in STATS}}
            for r in recs if r["wall_s"] > SLOW_FACTOR * med]
    return {"counts": counts, "w_needed_m": w_hist, "certificate_kinds": kinds,
            "eslv": {k: est[k] for k in ("eslv", "lo", "hi", "se", "n", "n_not_ok")}, "eslv_mean_of_legs": leg_mean,
            "median_wall_s": med, "max_wall_s": max(walls), "max_over_median": max(walls) / med if med > 0 else None,
            "total_wall_s": sum(walls), "slow_legs": slow}


def figure(doc, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    teams = [int(r) for r in doc["teams"]]
    colours = {"ok": "tab:green", "blocked": "tab:red", "unresolved": "tab:gray", "timeout": "tab:orange"}
    fig, ax = plt.subplots(figsize=(11, 4.5))
    x = np.arange(len(teams))
    width = 0.38
    for k, pol in enumerate(POLICIES):
        bottom = np.zeros(len(teams))
        for s in VERDICTS:
            vals = np.array([doc["summary"][str(r)][pol]["counts"][s] for r in teams], float)
            ax.bar(x + (k - 0.5) * width, vals, width, bottom=bottom, color=colours[s], edgecolor="k",
                   hatch="" if k == 0 else "//", label=f"{s} ({POLICY_LABEL[pol]})")
            bottom += vals
    ax.set_xticks(x)
    ax.set_xticklabels([f"{r}\n(left: W=25, right: widen)" if i == 0 else str(r) for i, r in enumerate(teams)])
    ax.set_xlabel("team size r (its optimal design)")
    ax.set_ylabel(f"legs of {doc['length_m']:g} m [count]")
    ax.set_title(f"Leg verdicts: W = 25 m without widening vs widening to 100 m ({doc['legs']} legs per team)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


CSV_FIELDS = ("team", "policy", "leg", "verdict", "corridor_m", "resolution_m", "n_attempts", "cert_kind",
              "cert_members", "cert_discs", "cert_cells", "wall_s", "time_s", "eslv_m_s", "tortuosity",
              "heading_rad", "blocked_reason") + STATS


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdir", type=Path)
    ap.add_argument("--quick", action="store_true", help="teams 12 and 16, 2 legs of 60 m (smoke test)")
    ap.add_argument("--legs", type=int, default=None, help="legs per team (default 20; 2 with --quick)")
    ap.add_argument("--length", type=float, default=None, help="leg length [m] (default 400; 60 with --quick)")
    ap.add_argument("--seed", type=int, default=2024, help="root seed of the legs (default 2024)")
    ap.add_argument("--leg-timeout", type=float, default=None,
                    help="stop a leg after this many seconds and record it as 'timeout' (each leg then runs in a "
                         "forked child, one at a time); default: no limit")
    a = ap.parse_args(argv)
    from rovsim.io.mission import MISSIONS_DIR, load_mission
    from rovsim.runtime.seeds import replicate_seeds, team_seed

    n = a.legs or (2 if a.quick else 20)
    length = a.length or (60.0 if a.quick else 400.0)
    if n < 1 or length <= 0:
        ap.error("--legs must be >= 1 and --length > 0")
    teams = QUICK_TEAMS if a.quick else TEAMS
    mission = load_mission(MISSIONS_DIR / "mars_viking1.toml")
    t0 = time.perf_counter()
    designs = optimal_designs(mission, teams)
    print(f"tradespace (teams {list(teams)}): {time.perf_counter() - t0:.1f} s", flush=True)
    # warm-up: the numba kernels load (or compile) before any leg is timed
    run_leg(designs[min(designs)], mission, 10.0, replicate_seeds(0, 1)[0], "widen_100")

    rows, summary = [], {}
    for r, d in designs.items():
        summary[str(r)] = {}
        seeds = replicate_seeds(team_seed(a.seed, r), n)
        per = {p: ([], []) for p in POLICIES}
        for i, ss in enumerate(seeds):
            for pol in POLICIES:
                rec, res = run_leg_limited(d, mission, length, ss, pol, a.leg_timeout)
                rec.update(team=r, leg=i)
                per[pol][0].append(rec)
                per[pol][1].append(res)
                rows.append(rec)
                print(f"r={r} leg {i:2d} {pol:9s} {rec['verdict']:10s} W={rec['corridor_m']} h={rec['resolution_m']}"
                      f" attempts={rec['n_attempts']} cert={rec['cert_kind'] or '-'} {rec['wall_s']:.1f} s"
                      f" ESLV={rec['eslv_m_s']}", flush=True)
        for pol in POLICIES:
            summary[str(r)][pol] = team_summary(*per[pol], 2.0 * (2.0 * d.h + d.L))  # v = 2(2h + L)
            s = summary[str(r)][pol]
            print(f"r={r} {pol}: {s['counts']} W needed {s['w_needed_m']} ESLV {s['eslv']['eslv']}"
                  f" median {s['median_wall_s']:.2f} s max/median {s['max_over_median']:.2f}", flush=True)

    doc = {"mission": "mars_viking1", "teams": list(designs), "legs": n, "length_m": length, "seed": a.seed,
           "leg_timeout_s": a.leg_timeout,
           "design_source": "rovsim.tradespace.run_tradespace(mission, teams, starts=16, seed=0) (as rovsim.study.optimise)",
           "policies": {p: {"label": POLICY_LABEL[p], **{k: getattr(policy_options(p), k)
                                                         for k in ("corridor", "on_blocked", "max_corridor")}}
                        for p in POLICIES},
           "slow_factor": SLOW_FACTOR,
           "designs": {str(r): d.to_dict() for r, d in designs.items()},
           "summary": summary, "legs_detail": rows, "wall_s": time.perf_counter() - t0}
    a.outdir.mkdir(parents=True, exist_ok=True)
    (a.outdir / "leg_verdicts.json").write_text(json.dumps(doc, indent=1, default=float))
    with open(a.outdir / "leg_verdicts.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for rec in rows:
            w.writerow(rec)
    figure(doc, a.outdir / "leg_verdicts.png")
    print(f"wrote {a.outdir / 'leg_verdicts.json'}, .csv, .png ({doc['wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
