"""Tables and figures of ``rovsim run`` (:func:`rovsim.study.run.run_study`).

:func:`write_report` writes, into the run's output directory:

``summary.md``
    The tables: the tradespace, and per team the predictions (a) and (b)
    against the simulated completion time (c), with their errors.
``run.json`` / ``run.csv``
    ``run.json`` is the tradespace JSON (schema ``rovsim.run/1``) with a
    ``simulation`` block in every simulated team entry; ``run.csv`` has one
    row per simulated team (SI units).
``tradespace.json``
    The optimizer's result alone (``rovsim.tradespace/1``).
``completion_vs_team.png``
    Completion time against team size: the simulated mean with its 95 % CI
    band and the p5-p95 band, predictions (a) and (b), and CESLV on a second axis.
``gantt_team_XX.png`` / ``.csv``
    One replicate of the best team, leg by leg: each robot's drives and stops.
``map_team_XX.png`` / ``.json``
    One map-mode replicate of the first metres of every robot's route: the
    rocks and ditches (untraversable ones darker), steep slope cells, the
    planned straight legs and the tracks actually driven (with their detours).

Figures use matplotlib's object API with the Agg canvas (no pyplot, no global
backend change).  Times are shown in hours; the files stay SI.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

__all__ = ["write_report", "write_summary", "write_rows_csv", "plot_completion_vs_team", "plot_gantt", "plot_map",
           "map_window_data", "fmt_hours"]

HOUR = 3600.0  #: [s]


def _figure(width=8.0, height=5.0):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def fmt_hours(seconds, digits: int = 2) -> str:
    """Seconds as hours with ``digits`` decimals ('–' for NaN, '∞' for inf)."""
    x = float(seconds)
    if math.isnan(x):
        return "–"
    if math.isinf(x):
        return "∞"
    return f"{x / HOUR:.{digits}f}"


def _pct(x) -> str:
    x = float(x)
    return "–" if not math.isfinite(x) else f"{100.0 * x:+.1f} %"


def _num(x, digits=1) -> str:
    x = float(x)
    return "–" if not math.isfinite(x) else f"{x:+.{digits}f}"


# ----------------------------------------------------------------------------
# Files
# ----------------------------------------------------------------------------
def write_rows_csv(rows, path) -> None:
    """Write dict rows (same keys) to a CSV file; floats with ``repr`` (exact)."""
    rows = list(rows)
    path = Path(path)
    with path.open("w", newline="", encoding="utf-8") as fh:
        if not rows:
            return
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})


def write_report(result, out) -> dict:
    """Write every table, JSON/CSV file and figure of a :class:`rovsim.study.run.RunResult` into ``out``.

    Returns a dict name -> path of the files written.
    """
    from rovsim.io.jsonout import dumps

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    result.tradespace.write(out)
    files["tradespace.json"] = out / "tradespace.json"
    (out / "run.json").write_text(dumps(result.to_dict(), indent=1) + "\n", encoding="utf-8")
    files["run.json"] = out / "run.json"
    write_rows_csv(result.rows(), out / "run.csv")
    files["run.csv"] = out / "run.csv"
    figures = {}
    if result.options.figures:
        figures["completion"] = plot_completion_vs_team(result, out / "completion_vs_team.png")
        if result.timeline is not None:
            b = result.best_team
            name = f"gantt_team_{b:02d}"
            plot_gantt(result.timeline, out / f"{name}.png",
                       title=f"Team {b}: one replicate (replicate 0's stream, {result.timeline.mode} mode, leg by leg)")
            write_rows_csv([s.to_dict() for r in result.timeline.robots for s in r.segments], out / f"{name}.csv")
            figures["gantt"] = out / f"{name}.png"
        if result.map_run is not None:
            b = result.best_team
            name = f"map_team_{b:02d}"
            data = map_window_data(result.map_run, result.teams[b], result.mission, result.map_seed, result.options.map_window)
            plot_map(data, out / f"{name}.png",
                     title=f"Team {b}, map mode: first {result.options.map_window:g} m of every route (one replicate)")
            (out / f"{name}.json").write_text(dumps(data, indent=None) + "\n", encoding="utf-8")
            figures["map"] = out / f"{name}.png"
    files.update({k: v for k, v in figures.items()})
    write_summary(result, out / "summary.md", figures)
    files["summary.md"] = out / "summary.md"
    return files


# ----------------------------------------------------------------------------
# summary.md
# ----------------------------------------------------------------------------
def _difference(a, b) -> tuple:
    """Difference of two teams' mean completion times and its 95 % CI (independent samples, normal) [s]."""
    d = a.stats.mean - b.stats.mean
    se = math.hypot(a.stats.se, b.stats.se)
    return d, d - 1.96 * se, d + 1.96 * se


def _comparisons(result) -> list:
    lines = []
    teams = result.teams
    best = result.best_team
    ranked = sorted(teams, key=lambda r: teams[r].stats.mean)
    lines.append(f"- Lowest simulated mean completion time: **team {best}**, {fmt_hours(teams[best].stats.mean)} h "
                 f"(95 % CI {fmt_hours(teams[best].stats.ci95_low)}–{fmt_hours(teams[best].stats.ci95_high)} h).")
    if len(ranked) > 1:
        r2 = ranked[1]
        d, lo, hi = _difference(teams[r2], teams[best])
        verdict = "significant at 95 %" if lo > 0 else "not significant at 95 %"
        lines.append(f"- Runner-up: team {r2}, {fmt_hours(d, 3)} h slower (95 % CI of the difference "
                     f"{fmt_hours(lo, 3)} to {fmt_hours(hi, 3)} h; {verdict}).")
    ceslv_best = max(teams, key=lambda r: teams[r].ceslv)
    lines.append(f"- Highest CESLV among the simulated teams: team {ceslv_best} ({teams[ceslv_best].ceslv:.3f} m/s); "
                 f"CESLV's choice {'agrees with' if ceslv_best == best else 'differs from'} the simulation's.")
    pairs = [(11, 12), (8, 16)]
    for a, b in pairs:
        if a in teams and b in teams:
            d, lo, hi = _difference(teams[a], teams[b])
            first = b if d > 0 else a
            sig = "significant" if (lo > 0 or hi < 0) else "not significant"
            lines.append(f"- Team {a} − team {b}: {fmt_hours(d, 3)} h (95 % CI {fmt_hours(lo, 3)} to {fmt_hours(hi, 3)} h): "
                         f"team {first} finishes first on average ({sig} at 95 %).")
    return lines


def write_summary(result, path, figures=None) -> None:
    """Write ``summary.md``: inputs, tradespace table, prediction-vs-simulation table, findings, figures."""
    figures = figures or {}
    m, o = result.mission, result.options
    t = m.tasks
    L = []
    L.append(f"# rovsim run: {m.name}")
    L.append("")
    L.append(f"- Mission file: `{m.path}`" + (f"; overrides: {', '.join(f'{k}={v}' for k, v in m.overrides)}" if m.overrides else ""))
    if m.changes:
        L.append("- Values changed after the file was read (SI; field: old → new, origin): "
                 + "; ".join(f"`{c.field}`: {c.old!r} → {c.new!r} ({c.origin})" for c in m.changes) + ".")
    L.append(f"- Tasks: {t.n_paths} paths × {t.sites_per_path} sites × {t.samples_per_site} samples, "
             f"{t.sample_time / 60:g} min per sample ({t.total_sampling_time / HOUR:.1f} h of sampling in all).")
    L.append(f"- Simulation: {o.mode} mode" + (f" (route {o.route})" if o.mode == "thesis" else "")
             + f", {o.replicates} replicates per team, seed {o.seed}; planner {o.planner}; optimizer {o.starts} starts per team size.")
    L.append(f"- Crossing limits simulated: {o.traversability}"
             + (" (the design's own h, L, θ_up, θ_dn: the thesis's)" if o.traversability == "analytic" else
                " (pymunk side-view bump, rock and ditch limits per design; slope limits the design's own). "
                "Plans and (a), (b) use the design's analytic ESLV; (b*) below uses the ESLV of the limits simulated")
             + ".")
    kind = result.executor.get("executor")
    L.append(f"- Executor: {kind}" + ("" if kind == "serial" else f" (workers {result.executor.get('workers') or 'one per CPU'})") + ".")
    secs = ", ".join(f"{k} {v:.1f} s" for k, v in result.seconds.items())
    L.append(f"- Wall time: {secs}.")
    L.append("")
    L.append("## Tradespace")
    L.append("")
    L.append("| r | feasible | CESLV [m/s] | ESLV [m/s] | blocking constraints |")
    L.append("|---:|:---:|---:|---:|---|")
    for r in sorted(result.tradespace.teams):
        td = result.tradespace.teams[r]
        if td.feasible:
            L.append(f"| {r} | yes | {td.ceslv:.3f} | {td.eslv:.4f} | |")
        else:
            L.append(f"| {r} | no | – | – | {', '.join(td.blocking)} |")
    L.append("")
    L.append("## Completion time: predictions against the simulation")
    L.append("")
    L.append("(a) the thesis's CESLV estimate, plan-free: sum of the path lengths / CESLV + total sampling time / r "
             "(§3.2.3); (a′) the same with the plan's own total distance; (b) the plan-aware estimate, "
             "max over robots of planned distance / ESLV + sampling time; (c) the simulation. "
             "Errors are (prediction − simulated mean) / simulated mean; z is that difference in standard errors. "
             "Times in hours.")
    L.append("")
    L.append("| r | plan (variant) | longest route [km] | (a) | (a′) | (b) | natural (b) | (c) mean | (c) 95 % CI | (c) p5–p95 "
             "| err (a) | err (b) | z (b) |")
    L.append("|---:|---|---:|---:|---:|---:|---:|---:|---|---|---:|---:|---:|")
    for r in sorted(result.teams):
        tr = result.teams[r]
        p, s, e = tr.predictions, tr.stats, tr.errors()
        fail = f" ({s.n_failed} failed)" if s.n_failed else ""
        L.append(f"| {r} | {tr.plan.planner} ({tr.plan.variant}) | {tr.plan.distances.max() / 1000:.1f} | {fmt_hours(p.ceslv_paths.time)} "
                 f"| {fmt_hours(p.ceslv_plan.time)} | {fmt_hours(p.plan.time)} | {fmt_hours(tr.natural_prediction.time)} "
                 f"({tr.natural.variant}) | {fmt_hours(s.mean)}{fail} | {fmt_hours(s.ci95_low)}–{fmt_hours(s.ci95_high)} "
                 f"| {fmt_hours(s.p5)}–{fmt_hours(s.p95)} | {_pct(e['ceslv']['relative'])} | {_pct(e['plan']['relative'])} "
                 f"| {_num(e['plan']['z'])} |")
    L.append("")
    skipped = [r for r in sorted(result.tradespace.teams) if r not in result.teams]
    if skipped:
        L.append(f"Not simulated (no feasible design, see the tradespace table): team(s) {', '.join(map(str, skipped))}.")
        L.append("")
    if o.traversability != "analytic":
        L.append("### Crossing limits simulated")
        L.append("")
        L.append("(b*) is (b) with the ESLV the Table 3.4 classes give when cut at the limits simulated. "
                 "Analytic limits: the design's h (bump), L (ditch).")
        L.append("")
        L.append("| r | bump [m] (analytic h) | rock [m] | ditch [m] (analytic L) | ESLV analytic [m/s] | ESLV at limits [m/s] "
                 "| (b*) [h] | (c) mean [h] | err (b*) |")
        L.append("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for r in sorted(result.teams):
            tr = result.teams[r]
            lim, d = tr._traversability_dict(), tr.design.design
            rock = lim.get("rock_limit")
            err = (tr.limits_prediction - tr.stats.mean) / tr.stats.mean if tr.stats.mean else math.nan
            L.append(f"| {r} | {lim['bump_limit']:.4f} ({d.h:.4f}) | {'–' if rock is None else f'{rock:.4f}'} "
                     f"| {lim['ditch_limit']:.4f} ({d.L:.4f}) | {tr.eslv:.4f} | {tr.limits_eslv:.4f} "
                     f"| {fmt_hours(tr.limits_prediction)} | {fmt_hours(tr.stats.mean)} | {_pct(err)} |")
        L.append("")
    L.append("## Findings")
    L.append("")
    L.extend(_comparisons(result))
    L.append("- (b) is exact in expectation for one robot (App. D, Eq. 3.9); for r > 1 it is a lower bound on the "
             "mean of the last finish (E[max] ≥ max E), so its error is expected to be ≤ 0 and to grow with the number "
             "of robots that are nearly critical.")
    L.append("")
    if result.notes:
        L.append("## Notes")
        L.append("")
        L.extend(f"- {n}" for n in result.notes)
        L.append("")
    L.append("## Files")
    L.append("")
    L.append("- `run.json` (tradespace schema plus `simulation` per team), `run.csv` (one row per team), "
             "`tradespace.json`, `sim/team_XX/replicates.csv` (every replicate; `manifest.json` says how it was made).")
    for key, what in (("completion", "completion time against team size"), ("gantt", "timeline of one replicate of the best team"),
                      ("map", "map of one map-mode replicate near the start")):
        if key in figures:
            L.append(f"- `{Path(figures[key]).name}`: {what}.")
    L.append("")
    Path(path).write_text("\n".join(L), encoding="utf-8")


# ----------------------------------------------------------------------------
# Figures
# ----------------------------------------------------------------------------
def plot_completion_vs_team(result, path):
    """Completion time [h] against team size: simulation (mean, 95 % CI, p5-p95), (a), (b); CESLV on a second axis."""
    teams = sorted(result.teams)
    tr = [result.teams[r] for r in teams]
    x = np.array(teams, float)
    mean = np.array([t.stats.mean for t in tr]) / HOUR
    lo = np.array([t.stats.ci95_low for t in tr]) / HOUR
    hi = np.array([t.stats.ci95_high for t in tr]) / HOUR
    p5 = np.array([t.stats.p5 for t in tr]) / HOUR
    p95 = np.array([t.stats.p95 for t in tr]) / HOUR
    a = np.array([t.predictions.ceslv_paths.time for t in tr]) / HOUR
    b = np.array([t.predictions.plan.time for t in tr]) / HOUR
    nat = np.array([t.natural_prediction.time for t in tr]) / HOUR
    fig = _figure(9.0, 5.5)
    ax = fig.add_subplot(1, 1, 1)
    ax.fill_between(x, p5, p95, color="tab:blue", alpha=0.15, label="simulation p5–p95")
    ax.fill_between(x, lo, hi, color="tab:blue", alpha=0.45, label="simulation 95 % CI of the mean")
    ax.plot(x, mean, "o-", color="tab:blue", label=f"simulation mean ({result.options.replicates} replicates)")
    ax.plot(x, a, "s--", color="tab:red", label="(a) CESLV estimate (path lengths)")
    ax.plot(x, b, "^:", color="tab:green", label=f"(b) plan-aware estimate ({result.options.planner} plan)")
    if result.options.planner != "natural":
        ax.plot(x, nat, "v:", color="tab:olive", alpha=0.8, label="(b) for the natural plan")
    ax.set_xlabel("team size r [robots]")
    ax.set_ylabel("mission completion time [h]")
    ax.set_xticks(x)
    ax.grid(True, alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(x, [t.ceslv for t in tr], "d-", color="0.4", alpha=0.7, label="CESLV (right axis)")
    ax2.set_ylabel("CESLV [m/s]")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="upper right", fontsize=8)
    ax.set_title(f"{result.mission.name}: simulated completion time vs predictions (a), (b) "
                 f"[{result.options.mode} mode]", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    return Path(path)


def plot_gantt(run, path, title: str = ""):
    """Gantt chart of one :class:`rovsim.sim.executor.MissionRun` (leg by leg): drives and samples per robot [h]."""
    from matplotlib.patches import Patch

    fig = _figure(10.0, max(3.0, 0.35 * run.team + 1.8))
    ax = fig.add_subplot(1, 1, 1)
    colours = {"drive": "tab:blue", "sample": "tab:orange"}
    for rb in run.robots:
        for kind in ("drive", "sample"):
            spans = [(s.start / HOUR, (s.end - s.start) / HOUR) for s in rb.segments if s.kind == kind and math.isfinite(s.end)]
            if spans:
                ax.broken_barh(spans, (rb.robot - 0.4, 0.8), facecolors=colours[kind], edgecolor="none")
    line = None
    if math.isfinite(run.completion_time):
        line = ax.axvline(run.completion_time / HOUR, color="k", ls="--", lw=1,
                          label=f"completion {fmt_hours(run.completion_time)} h (robot {run.last_robot} last)")
    ax.set_yticks(range(run.team))
    ax.set_yticklabels([f"robot {j}" for j in range(run.team)], fontsize=7)
    ax.set_ylim(run.team + 1.4, -0.6)  # robot 0 on top; a free band at the bottom for the legend
    ax.set_xlabel("time since mission start [h]")
    ax.set_ylabel("robot")
    handles = [Patch(color=colours["drive"], label="driving (obstacle delays included)"),
               Patch(color=colours["sample"], label="sampling")] + ([line] if line is not None else [])
    ax.legend(handles=handles, loc="lower right", fontsize=8)
    ax.set_title(title or "Timeline of one mission replicate", fontsize=10)
    ax.grid(True, axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    return Path(path)


def map_window_data(run, team_result, mission, seed, window: float) -> dict:
    """The ground and tracks of a map-mode window replicate, as JSON-ready data (SI).

    Obstacles are those whose centre lies within 3 m of a robot's planned
    window legs; slope cells within the same band are listed with their
    slope vector g [rad] (along-track slope on heading u is g·u).
    """
    from rovsim.sim.executor import MissionParams, replicate_map, route_legs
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


def plot_map(data: dict, path, title: str = ""):
    """Plan view of :func:`map_window_data`: rocks/ditches, steep slope cells, planned legs and driven tracks [m]."""
    from matplotlib import colormaps
    from matplotlib.collections import PatchCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Patch, Rectangle

    fig = _figure(8.0, 8.0)
    ax = fig.add_subplot(1, 1, 1)
    a = data["slope_cell_m"]
    cells = [Rectangle((i * a, j * a), a, a) for i, j in zip(data["steep_cells"]["ix"], data["steep_cells"]["iy"])]
    if cells:
        ax.add_collection(PatchCollection(cells, facecolor="khaki", edgecolor="none", alpha=0.6))
    o = data["obstacles"]
    styles = {(0, True): ("0.65", "rock, traversable"), (0, False): ("darkred", "rock, untraversable"),
              (1, True): ("lightsteelblue", "ditch, traversable"), (1, False): ("navy", "ditch, untraversable")}
    for (kind, trav), (colour, _) in styles.items():
        circles = [Circle((x, y), d / 2) for k, x, y, d, t in zip(o["kind"], o["x_m"], o["y_m"], o["diameter_m"], o["traversable"])
                   if k == kind and t == trav]
        if circles:
            ax.add_collection(PatchCollection(circles, facecolor=colour, edgecolor="none", alpha=0.9))
    cmap = colormaps["tab20"]
    for leg in data["legs"]:
        ax.plot([leg["x0_m"], leg["x1_m"]], [leg["y0_m"], leg["y1_m"]], ls="--", lw=0.8, color="k", alpha=0.5)
    for tr in data["tracks"]:
        for seg in tr["track_m"]:
            s = np.asarray(seg, float).reshape(-1, 2)
            if s.size:
                ax.plot(s[:, 0], s[:, 1], lw=1.4, color=cmap(tr["robot"] % 20))
    box = data["box_m"]
    ax.set_xlim(box[0], box[1])
    ax.set_ylim(box[2], box[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    handles = [Patch(color=c, label=lab) for c, lab in styles.values()]
    handles += [Patch(color="khaki", label="slope cell steeper than min(θ_up, θ_dn) in its fall line"),
                Line2D([], [], ls="--", color="k", alpha=0.5, label="planned straight legs"),
                Line2D([], [], color=cmap(0), lw=1.4, label="driven tracks (one colour per robot)")]
    ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.9)
    ax.set_title(title or "Map-mode replicate", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    return Path(path)
