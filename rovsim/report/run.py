"""Tables and figures of ``rovsim run`` (:func:`rovsim.study.run.run_study`).

:func:`write_report` writes, into the run's output directory:

``summary.md``
    The answer first (the simulated best team, how sure, its design file,
    CESLV's pick beside it, teams whose replicates did not finish), then the
    tables: the tradespace, the optimal designs, and per team the
    predictions (a) and (b) against the simulated completion time (c).
``run.json`` / ``run.csv``
    ``run.json`` is the tradespace JSON (schema ``rovsim.run/1``) with a
    ``simulation`` block in every simulated team entry and both answers,
    ``best_team_ceslv`` and ``best_team_simulated``; ``run.csv`` has one row
    per simulated team (SI units).
``tradespace.json`` and the tradespace figures
    The optimizer's result alone (``rovsim.tradespace/1``) and the Figs.
    4.4-4.6 analogues and subsystem masses (:mod:`rovsim.report_tradespace`).
``designs/team_XX.toml``
    Every optimal design in the design-file format (:mod:`rovsim.report.designs`).
``completion_vs_team.png``
    Completion time against team size: every team's distribution (box plot
    of the finished replicates), the mean with its 95 % CI, predictions (a)
    and (b), the simulated best team marked; a second panel zooms on the
    competitive teams.
``mission_map_team_XX.png``
    The mission at full scale: the paths, the sites and every robot's planned
    route of the best team in its own colour, keyed to robot numbers.
``gantt_team_XX.png`` / ``.csv``
    One replicate of the best team, leg by leg: each robot's drives and
    stops, every row labelled with the path and sites it serves.
``map_team_XX.png`` / ``.json``
    One map-mode replicate of the first metres of every robot's route
    (``RunResult.map_window``, computed by :mod:`rovsim.study.illustration`): the
    rocks and ditches (untraversable ones darker), steep slope cells, the
    planned straight legs and the tracks actually driven (with their detours).

Figures use matplotlib's object API with the Agg canvas (no pyplot, no global
backend change); the ``figure_*`` functions return the Figure, and the
artists a reader looks for carry a ``gid`` (``"best-team"``,
``"route-robot-3"``, ...).  Times are shown in hours; the files stay SI.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from rovsim.report.figure import new_figure

__all__ = ["write_report", "write_run_json", "write_summary", "write_rows_csv", "figure_completion_vs_team", "plot_completion_vs_team",
           "figure_mission_map", "figure_gantt", "plot_gantt", "plot_map", "fmt_hours",
           "competitive_teams", "route_words"]

HOUR = 3600.0  #: [s]
#: A team is "competitive" (zoomed panel) when its mean is within this fraction of the best mean.
COMPETITIVE_FRACTION = 0.25
UNDEFINED = "undefined"


def fmt_hours(seconds, digits: int = 2) -> str:
    """Seconds as hours with ``digits`` decimals ('–' for NaN, '∞' for inf)."""
    x = float(seconds)
    if math.isnan(x):
        return "–"
    if math.isinf(x):
        return "∞"
    return f"{x / HOUR:.{digits}f}"


def _stat(stats, value, digits: int = 2) -> str:
    """A simulated statistic in hours, or 'undefined' when no replicate finished."""
    return fmt_hours(value, digits) if stats.defined and math.isfinite(float(value)) else UNDEFINED


def _ci_hours(lo, hi, digits: int = 2) -> str:
    """A confidence interval in hours with enough decimals (at least ``digits``, at most 6) for its ends to differ."""
    d = digits
    while d < 6 and fmt_hours(lo, d) == fmt_hours(hi, d):
        d += 1
    return f"{fmt_hours(lo, d)}–{fmt_hours(hi, d)}"


def _pct(x) -> str:
    x = float(x)
    return "–" if not math.isfinite(x) else f"{100.0 * x:+.1f} %"


def _num(x, digits=1) -> str:
    x = float(x)
    return "–" if not math.isfinite(x) else f"{x:+.{digits}f}"


def _colours(n: int) -> list:
    """``n`` distinct colours (tab10, then tab20b/tab20c, then a hue wheel)."""
    from matplotlib import colormaps

    base = [colormaps["tab10"](i) for i in range(10)] + [colormaps["tab20b"](i) for i in range(0, 20, 2)] + \
        [colormaps["tab20c"](i) for i in range(0, 20, 4)]
    if n <= len(base):
        return base[:n]
    return [colormaps["hsv"](i / n) for i in range(n)]


def route_words(robot_plan) -> str:
    """The paths and sites a robot serves, in words: ``"path 3 sites 0–14"``, ``"path 1 sites 5–9 (1 of 2 samples)"``.

    Sites are numbered from 0 along each path, as in ``rovsim plan`` and ``[[plans]]``.
    """
    groups = {}
    for s in robot_plan.stops:
        g = groups.setdefault(s.site.path, {"sites": [], "partial": False})
        g["sites"].append(s.site.index)
        g["partial"] |= s.samples < s.site.samples
    if not groups:
        return "idle"
    parts = []
    for path, g in groups.items():
        idx = sorted(set(g["sites"]))
        runs, a = [], idx[0]
        for prev, cur in zip(idx, idx[1:] + [None]):
            if cur is None or cur != prev + 1:
                runs.append(f"{a}" if a == prev else f"{a}–{prev}")
                a = cur
        parts.append(f"path {path} site{'s' if len(idx) > 1 else ''} {', '.join(runs)}" + (" (part of the samples)" if g["partial"] else ""))
    return "; ".join(parts)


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
    """Write every table, JSON/CSV file, design file and figure of a :class:`rovsim.study.run.RunResult` into ``out``.

    Returns a dict name -> path of the files written.
    """
    from rovsim.io.jsonout import dumps
    from rovsim.report.designs import write_design_files

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    result.tradespace.write(out)
    files["tradespace.json"] = out / "tradespace.json"
    doc = result.to_dict()
    files["run.json"] = write_run_json(result, out, doc)
    write_rows_csv(result.rows(), out / "run.csv")
    files["run.csv"] = out / "run.csv"
    files["designs"] = write_design_files(doc.get("teams", []), out)
    figures = {}
    if result.options.figures:
        figures["completion"] = plot_completion_vs_team(result, out / "completion_vs_team.png")
        if result.tradespace.source is not None:
            from rovsim.report.tradespace import write_tradespace_figures

            figures["tradespace"] = write_tradespace_figures(result.tradespace.source, out)
        b = result.headline_team  # the illustration replicates are of this team (rovsim.study.main_job)
        if b is not None:
            name = f"mission_map_team_{b:02d}"
            _save(figure_mission_map(result.teams[b], result.mission), out / f"{name}.png")
            figures["mission_map"] = out / f"{name}.png"
        if result.timeline is not None:
            name = f"gantt_team_{b:02d}"
            plot_gantt(result.timeline, out / f"{name}.png", plan=result.teams[b].plan,
                       title=f"Team {b}: when each robot drives and takes samples (one simulated mission)")
            write_rows_csv([s.to_dict() for r in result.timeline.robots for s in r.segments], out / f"{name}.csv")
            figures["gantt"] = out / f"{name}.png"
        data = getattr(result, "map_window", None)
        if data is not None:
            name = f"map_team_{b:02d}"
            plot_map(data, out / f"{name}.png",
                     title=f"Team {b}, map mode: the first {result.options.map_window:g} m of every route (one replicate)")
            (out / f"{name}.json").write_text(dumps(data, indent=None) + "\n", encoding="utf-8")
            figures["map"] = out / f"{name}.png"
        for r, cmp in sorted(result.map_comparison.items()):
            if cmp.wall is not None:  # the wall that stopped a compared team, as its certificate shows it
                name = f"map_certificate_team_{r:02d}"
                plot_map(cmp.wall, out / f"{name}.png",
                         title=f"Team {r}, map mode, replicate {cmp.wall_replicate}: the certificate of its blocked leg")
                (out / f"{name}.json").write_text(dumps(cmp.wall, indent=None) + "\n", encoding="utf-8")
                figures[f"map_certificate_{r}"] = out / f"{name}.png"
        mx = getattr(result, "mixed", None)
        if mx is not None and mx.teams:  # the mixed team's Gantt chart, bars coloured by robot type
            from rovsim.runtime.seeds import replicate_seed, team_seed
            from rovsim.sim.mission.executor import MissionParams, run_mission

            t = mx.teams[-1]
            run = run_mission(MissionParams(t.plan, t.designs[0], result.mission, route="legs", designs=t.designs),
                              replicate_seed(team_seed(result.options.seed, 0), 0))
            name = f"gantt_mixed_{t.label}"
            plot_gantt(run, out / f"{name}.png", plan=t.plan,
                       title=f"Mixed team ({t.label.replace('_', ' ')}): when each robot drives and samples, by type")
            figures["gantt_mixed"] = out / f"{name}.png"
        if any(t.reliability is not None for t in result.teams.values()):
            from rovsim.report.failures_section import write_reliability_figures

            figures.update(write_reliability_figures(result, out))
    files.update({k: v for k, v in figures.items()})
    write_summary(result, out / "summary.md", figures)
    files["summary.md"] = out / "summary.md"
    return files


def write_run_json(result, out, doc=None) -> Path:
    """Write ``out/run.json`` from ``result.to_dict()`` (or ``doc``, that dict already made) and return its path."""
    from rovsim.io.jsonout import dumps

    path = Path(out) / "run.json"
    path.write_text(dumps(result.to_dict() if doc is None else doc, indent=1) + "\n", encoding="utf-8")
    return path


def _save(fig, path) -> Path:
    fig.savefig(path)
    return Path(path)


# ----------------------------------------------------------------------------
# summary.md
# ----------------------------------------------------------------------------
def _difference(a, b) -> tuple:
    """Difference of two teams' mean completion times and its 95 % CI (independent samples, normal) [s]."""
    d = a.stats.mean - b.stats.mean
    se = math.hypot(a.stats.se, b.stats.se)
    return d, d - 1.96 * se, d + 1.96 * se


def _unfinished_line(r, s) -> str:
    return f"team {r}: {s.n_failed} of {s.n} replicates did not finish ({s.reasons_text()})"


def _answer(result, out_name: str) -> list:
    """The headline bullets: simulated best team, how sure, its design file, CESLV's pick, unfinished teams, map mode."""
    from rovsim.report.map_section import map_answer_lines

    lines = []
    teams = result.teams
    best = result.best_team
    unfinished = [r for r in sorted(teams) if not teams[r].stats.all_finished]
    if not result.any_finished:
        lines.append("- **No replicate of any team finished**, so every simulated completion time is undefined and "
                     "there is no simulated best team.")
    elif best is None:
        lines.append("- **No simulated best team**: no team finished every one of its replicates "
                     "(a team whose replicates do not all finish is never called the best).")
    else:
        s = teams[best].stats
        title = ("Best team in the {}-mode simulation with failures (highest P(complete by the deadline), else "
                 "P(complete))" if result.mission.reliability.active else "Fastest team in the {}-mode simulation")
        lines.append(f"- {title.format(result.options.mode)}: **team {best}**, mean completion time {_stat(s, s.mean)} h "
                     f"(95 % CI {_ci_hours(s.ci95_low, s.ci95_high, 3) if math.isfinite(s.ci95_low) else UNDEFINED} h; "
                     "90 % of its missions took "
                     f"{_stat(s, s.p5)}–{_stat(s, s.p95)} h; "
                     + (f"{s.n} replicates, all finished)." if s.all_finished else
                        f"{s.n_finished} of {s.n} replicates finished ({s.reasons_text()}); see Failures)."))
        lines.append(f"- Its design: `designs/team_{best:02d}.toml`; other commands take it as "
                     f"`--design {out_name}/designs/team_{best:02d}.toml` or `--design {out_name}:{best}`.")
        ranked = sorted((r for r in teams if teams[r].stats.all_finished and r != best), key=lambda r: teams[r].stats.mean)
        if ranked:
            r2 = ranked[0]
            d, lo, hi = _difference(teams[r2], teams[best])
            verdict = "significant at 95 %" if lo > 0 else "not significant at 95 %"
            lines.append(f"- Runner-up: team {r2}, {fmt_hours(d, 3)} h slower on average (95 % CI of the difference "
                         f"{fmt_hours(lo, 3)} to {fmt_hours(hi, 3)} h; {verdict}).")
    cb = result.best_team_ceslv
    if cb is not None:
        td = result.tradespace.teams[cb]
        if cb in teams:
            s = teams[cb].stats
            same = cb == best
            txt = (f"- Highest CESLV (the thesis's choice): team {cb} ({td.ceslv:.3f} m/s); simulated mean "
                   f"{_stat(s, s.mean)} h" + ("" if s.all_finished else f", {s.n_failed} of {s.n} replicates unfinished"))
            if same:
                txt += "; CESLV and the simulation agree."
            elif best is not None and s.all_finished:
                d, lo, hi = _difference(teams[cb], teams[best])
                txt += (f", {fmt_hours(d, 3)} h slower than team {best} (95 % CI {fmt_hours(lo, 3)} to {fmt_hours(hi, 3)} h): "
                        "CESLV and the simulation disagree.")
            else:
                txt += "."
            lines.append(txt)
        else:
            lines.append(f"- Highest CESLV (the thesis's choice): team {cb} ({td.ceslv:.3f} m/s); not simulated in this run.")
    for r in unfinished:
        lines.append(f"- Did not finish: {_unfinished_line(r, teams[r].stats)}; its statistics use the finished "
                     "replicates only" + (" (none: undefined)." if not teams[r].stats.defined else "."))
    lines.extend(map_answer_lines(result))
    return lines


def _comparisons(result) -> list:
    lines = []
    teams = result.teams
    for a, b in ((11, 12), (8, 16)):
        if a in teams and b in teams and teams[a].stats.all_finished and teams[b].stats.all_finished:
            d, lo, hi = _difference(teams[a], teams[b])
            first = b if d > 0 else a
            sig = "significant" if (lo > 0 or hi < 0) else "not significant"
            lines.append(f"- Team {a} − team {b}: {fmt_hours(d, 3)} h (95 % CI {fmt_hours(lo, 3)} to {fmt_hours(hi, 3)} h): "
                         f"team {first} finishes first on average ({sig} at 95 %).")
    return lines


def _design_rows(result) -> list:
    from rovsim.io.units import DEG

    L = ["| r | B [m] | d_w [m] | b_w [m] | ε [m] | h_c [mm] | b_c [mm] | θ_up [°] | θ_dn [°] | h [m] | L [m] "
         "| robot [kg] | CESLV [m/s] | design file |",
         "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in sorted(result.tradespace.teams):
        td = result.tradespace.teams[r]
        if not td.feasible:
            continue
        d = td.design
        mass = td.evaluation.masses["robot"] if td.evaluation is not None else math.nan
        rec = result.recommendation
        marks = (["recommended"] if rec is not None and r == rec.team else []) + (
            [f"{result.options.mode}-mode fastest"] if r == result.best_team else [])
        mark = f" **({', '.join(marks)})**" if marks else ""
        L.append(f"| {r} | {d.B:.3f} | {d.d_w:.3f} | {d.b_w:.4f} | {d.eps:.4f} | {1000 * d.h_c:.2f} | {1000 * d.b_c:.2f} "
                 f"| {d.theta_up / DEG:.2f} | {d.theta_dn / DEG:.2f} | {d.h:.4f} | {d.L:.4f} | {mass:.2f} | {td.ceslv:.3f} "
                 f"| `designs/team_{r:02d}.toml`{mark} |")
    return L


def write_summary(result, path, figures=None) -> None:
    """Write ``summary.md``: the answer, inputs, tradespace and design tables, prediction-vs-simulation table, files."""
    from rovsim.report.fidelity_section import fidelity_answer_lines, fidelity_section
    from rovsim.report.map_section import map_comparison_section

    figures = figures or {}
    m, o = result.mission, result.options
    t = m.tasks
    L = []
    L.append(f"# rovsim run: {m.name}")
    L.append("")
    L.append("## Answer")
    L.append("")
    lead = fidelity_answer_lines(result, str(Path(path).parent))
    L.extend(lead)
    if lead:
        L.append("")
        what = ("the thesis's assumptions sampled exactly: it checks the algebra and the plans, not the terrain"
                if o.mode == "thesis" else "whole missions on sampled terrain maps")
        L.append(f"{o.mode.capitalize()}-mode simulation ({what}), beside the recommendation:")
        L.append("")
    L.extend(_answer(result, str(Path(path).parent)))
    L.append("")
    L.append("## Inputs")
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
    L.extend(fidelity_section(result))
    from rovsim.report.mixed_section import mixed_section

    L.extend(mixed_section(result))  # a mission with robot types only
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
    L.append("## Optimal designs")
    L.append("")
    L.append("The Table 3.1 variables of every team size's optimum (files in `designs/`, SI units at full precision).")
    L.append("")
    L.extend(_design_rows(result))
    L.append("")
    L.append("## Completion time: predictions against the simulation")
    L.append("")
    L.append("(a) the thesis's CESLV estimate, plan-free: sum of the path lengths / CESLV + total sampling time / r "
             "(§3.2.3); (a′) the same with the plan's own total distance; (b) the plan-aware estimate, "
             "max over robots of planned distance / ESLV + sampling time; (c) the simulation, over the replicates "
             "that finished. Errors are (prediction − simulated mean) / simulated mean; z is that difference in "
             "standard errors. Times in hours.")
    L.append("")
    L.append("| r | plan (variant) | longest route [km] | (a) | (a′) | (b) | natural (b) | (c) mean | (c) 95 % CI | (c) p5–p95 "
             "| finished | err (a) | err (b) | z (b) |")
    L.append("|---:|---|---:|---:|---:|---:|---:|---:|---|---|---|---:|---:|---:|")
    for r in sorted(result.teams):
        tr = result.teams[r]
        p, s, e = tr.predictions, tr.stats, tr.errors()
        fin = f"{s.n_finished} of {s.n}" + ("" if s.all_finished else f" ({s.reasons_text()})")
        ci = UNDEFINED if not (s.defined and math.isfinite(s.ci95_low)) else _ci_hours(s.ci95_low, s.ci95_high)
        pp = UNDEFINED if not s.defined else f"{fmt_hours(s.p5)}–{fmt_hours(s.p95)}"
        L.append(f"| {r} | {tr.plan.planner} ({tr.plan.variant}) | {tr.plan.distances.max() / 1000:.1f} | {fmt_hours(p.ceslv_paths.time)} "
                 f"| {fmt_hours(p.ceslv_plan.time)} | {fmt_hours(p.plan.time)} | {fmt_hours(tr.natural_prediction.time)} "
                 f"({tr.natural.variant}) | {_stat(s, s.mean)} | {ci} | {pp} | {fin} "
                 f"| {_pct(e['ceslv']['relative'])} | {_pct(e['plan']['relative'])} | {_num(e['plan']['z'])} |")
    L.append("")
    skipped = [r for r in sorted(result.tradespace.teams) if r not in result.teams]
    if skipped:
        L.append(f"Not simulated (no feasible design, see the tradespace table): team(s) {', '.join(map(str, skipped))}.")
        L.append("")
    L.extend(map_comparison_section(result))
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
            lim, d = tr.traversability_dict(), tr.design.design
            rock = lim.get("rock_limit")
            err = (tr.limits_prediction - tr.stats.mean) / tr.stats.mean if tr.stats.defined and tr.stats.mean else math.nan
            L.append(f"| {r} | {lim['bump_limit']:.4f} ({d.h:.4f}) | {'–' if rock is None else f'{rock:.4f}'} "
                     f"| {lim['ditch_limit']:.4f} ({d.L:.4f}) | {tr.eslv:.4f} | {tr.limits_eslv:.4f} "
                     f"| {fmt_hours(tr.limits_prediction)} | {_stat(tr.stats, tr.stats.mean)} | {_pct(err)} |")
        L.append("")
    if m.reliability.active:
        from rovsim.report.failures_section import reliability_section

        L.extend(reliability_section(result, figures))
    L.append("## Findings")
    L.append("")
    if m.reliability.active:  # the failure-free comparisons below would rank conditional means: see ## Failures
        L.append("- With failures, (c) above is the mean over the completed replicates only (the failed count is "
                 "the incomplete ones); the teams are compared under each objective in the Failures section.")
    else:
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
    L.append("- `run.json` (tradespace schema plus `simulation` per team; `best_team_simulated` and `best_team_ceslv`), "
             "`run.csv` (one row per team), `tradespace.json`, `designs/team_XX.toml` (every optimal design), "
             "`sim/team_XX/replicates.csv` (every replicate; `manifest.json` says how it was made)"
             + ("; `sim_map/team_XX/replicates.csv` (the map-mode replicates; `map_simulation` per team in `run.json`)"
                if result.map_comparison else "") + ".")
    for key, what in (("completion", "completion time against team size, with a panel zoomed on the competitive teams"),
                      ("mission_map", "the mission: paths, sites and every robot's planned route of the best team"),
                      ("gantt", "timeline of one replicate of the best team"),
                      ("map", "map of one map-mode replicate near the start")):
        if key in figures:
            L.append(f"- `{Path(figures[key]).name}`: {what}.")
    for r, cmp in sorted(result.map_comparison.items()):
        if f"map_certificate_{r}" in figures:
            L.append(f"- `{Path(figures[f'map_certificate_{r}']).name}`: team {r}'s first blocked map-mode replicate "
                     f"({cmp.wall_replicate}): {cmp.wall['certificate']['headline']}.")
    if figures.get("tradespace"):
        L.append("- " + ", ".join(f"`{Path(f).name}`" for f in figures["tradespace"])
                 + ": the tradespace (CESLV, wheel ratio, largest obstacles and subsystem masses against team size).")
    L.append("")
    Path(path).write_text("\n".join(L), encoding="utf-8")


# ----------------------------------------------------------------------------
# Figures
# ----------------------------------------------------------------------------
def competitive_teams(result) -> list:
    """The teams of the zoomed panel: with map fidelity, the qualifying teams whose map-fidelity mean is within
    :data:`COMPETITIVE_FRACTION` of the recommended team's (at least the three fastest); otherwise the teams whose
    every replicate finished and whose simulated mean is within it of the best mean (at least the three fastest)."""
    rec, fid = getattr(result, "recommendation", None), getattr(result, "fidelity", None) or {}
    if rec is not None and rec.team is not None:
        ok = [r for r in rec.qualifying if r in result.teams]
        means = {r: fid[r].mean for r in ok}
    else:
        ok = sorted((r for r, t in result.teams.items() if t.stats.all_finished and math.isfinite(t.stats.mean)),
                    key=lambda r: result.teams[r].stats.mean)
        means = {r: result.teams[r].stats.mean for r in ok}
    if not ok:
        return []
    lim = means[ok[0]] * (1.0 + COMPETITIVE_FRACTION)
    near = [r for r in ok if means[r] <= lim]
    return sorted(ok[:max(len(near), min(3, len(ok)))])


def _completion_panel(ax, result, teams, zoom: bool):
    tr = [result.teams[r] for r in teams]
    x = np.array(teams, float)
    data = [t.completion_times[np.isfinite(t.completion_times)] / HOUR for t in tr]
    have = [k for k, d in enumerate(data) if d.size]
    if have:
        bp = ax.boxplot([data[k] for k in have], positions=x[have], widths=0.5, whis=(5, 95), showfliers=zoom,
                        patch_artist=True, manage_ticks=False,
                        flierprops={"marker": ".", "markersize": 2, "alpha": 0.4},
                        boxprops={"facecolor": "tab:blue", "alpha": 0.25}, medianprops={"color": "tab:blue"})
        for k, box in zip(have, bp["boxes"]):
            box.set_gid(f"box-team-{teams[k]}")
    mean = np.array([t.stats.mean for t in tr]) / HOUR
    lo = np.array([t.stats.ci95_low for t in tr]) / HOUR
    hi = np.array([t.stats.ci95_high for t in tr]) / HOUR
    ok = np.isfinite(mean)
    ax.errorbar(x[ok], mean[ok], yerr=np.vstack([mean[ok] - lo[ok], hi[ok] - mean[ok]]) if ok.any() else None,
                fmt="o-", color="tab:blue", ms=4, capsize=3, lw=1.2,
                label=f"{result.options.mode}-mode simulation: mean and 95 % CI ({result.options.replicates} replicates; "
                      "box: quartiles, whiskers p5–p95)", alpha=0.7)
    a = np.array([t.predictions.ceslv_paths.time for t in tr]) / HOUR
    b = np.array([t.predictions.plan.time for t in tr]) / HOUR
    ax.plot(x, a, "s--", color="tab:red", ms=4, label="(a) CESLV estimate (path lengths)")
    ax.plot(x, b, "^:", color="tab:green", ms=4, label=f"(b) plan-aware estimate ({result.options.planner} plan)")
    bad = [r for r, t in zip(teams, tr) if not t.stats.all_finished]
    if bad:
        y0 = ax.get_ylim()[0] if np.isfinite(mean).any() else 0.0
        ax.plot(bad, [y0] * len(bad), "x", color="darkred", ms=8, mew=2, clip_on=False, gid="unfinished",
                label="team with replicates that did not finish")
    fid = getattr(result, "fidelity", None) or {}
    rec = getattr(result, "recommendation", None)
    fvals = []
    if fid:
        ft = [r for r in teams if r in fid]
        thr = rec.min_complete if rec is not None else 0.0
        good = [r for r in ft if fid[r].qualifies(thr)]
        weak = [r for r in ft if fid[r].defined and not fid[r].qualifies(thr)]
        none = [r for r in ft if not fid[r].defined]
        for group, style, label in (
                (good, dict(fmt="D", color="black", mfc="darkorange"), "map fidelity (real paths): mean and 95 % CI"),
                (weak, dict(fmt="D", color="grey", mfc="white"), f"map fidelity, P(complete) < {thr:g}")):
            if not group:
                continue
            m = np.array([fid[r].mean for r in group]) / HOUR
            lo = np.array([fid[r].ci95[0] for r in group]) / HOUR
            hi = np.array([fid[r].ci95[1] for r in group]) / HOUR
            lo, hi = np.where(np.isfinite(lo), lo, m), np.where(np.isfinite(hi), hi, m)
            ax.errorbar(group, m, yerr=np.vstack([m - lo, hi - m]), ms=6, capsize=4, lw=1.6, zorder=4,
                        label=label, gid="fidelity" if group is good else "fidelity-below", **style)
            fvals.extend(m)
        if none:
            y0 = ax.get_ylim()[0]
            ax.plot(none, [y0] * len(none), "v", color="darkred", ms=9, clip_on=False, gid="fidelity-none",
                    label="map fidelity: no composed mission finished")
    best = rec.team if rec is not None and rec.team is not None else result.best_team
    if best is not None and best in teams:
        by_fid = rec is not None and rec.team == best
        y = (fid[best].mean if by_fid else result.teams[best].stats.mean)
        what = "recommended (map fidelity)" if by_fid else "simulated best"
        ax.plot([best], [y / HOUR], "*", ms=16, color="gold", mec="k", zorder=5, gid="best-team",
                label=f"{what}: team {best}, {fmt_hours(y)} h")
        if zoom:
            ax.annotate(f"team {best}\n{fmt_hours(y, 2)} h", (best, y / HOUR), textcoords="offset points",
                        xytext=(0, -28), ha="center", fontsize=8)
    ax.set_xlabel("team size r [robots]")
    ax.set_xticks(x)
    ax.grid(True, alpha=0.3)
    if zoom and have:
        fv = np.array(fvals, float)
        vals = np.concatenate([np.percentile(d, [1, 99]) for d in (data[k] for k in have)] + [a[np.isfinite(a)], b[np.isfinite(b)],
                                                                                            fv[np.isfinite(fv)]])
        span = vals.max() - vals.min()
        ax.set_ylim(vals.min() - 0.08 * span, vals.max() + 0.08 * span)
        ax.set_xlim(x.min() - 0.7, x.max() + 0.7)


def figure_completion_vs_team(result):
    """Completion time [h] against team size, two panels: every simulated team, and the competitive teams zoomed.

    Each team: a box plot of the finished replicates (quartiles, whiskers p5-p95), the mean with its 95 % CI,
    predictions (a) and (b); the simulated best team is a star (gid ``"best-team"``); teams with unfinished
    replicates are crosses on the axis.  The legend sits below the panels, off the data.
    """
    teams = sorted(result.teams)
    comp = competitive_teams(result)
    fig = new_figure(12.0, 6.0)
    gs = fig.add_gridspec(1, 2, width_ratios=(1.4, 1.0))
    ax = fig.add_subplot(gs[0, 0])
    _completion_panel(ax, result, teams, zoom=False)
    ax.set_ylabel("mission completion time [h]")
    ax.set_title("every simulated team", fontsize=10)
    ax.set_gid("panel-all")
    if comp:
        az = fig.add_subplot(gs[0, 1])
        _completion_panel(az, result, comp, zoom=True)
        az.set_title(f"zoom: teams within {100 * COMPETITIVE_FRACTION:.0f} % of the fastest", fontsize=10)
        az.set_gid("panel-zoom")
    handles, labels = ax.get_legend_handles_labels()
    lead_first = sorted(range(len(labels)), key=lambda k: not labels[k].startswith(("map fidelity", "recommended")))
    handles, labels = [handles[k] for k in lead_first], [labels[k] for k in lead_first]
    lead = ("map fidelity (real paths) beside the " if getattr(result, "fidelity", None) else "")
    fig.suptitle(f"{result.mission.name}: how long the mission takes for each team size "
                 f"({lead}{result.options.mode}-mode simulation and predictions (a), (b))", fontsize=11)
    fig.tight_layout(rect=(0, 0.1, 1, 0.95))
    fig.legend(handles, labels, loc="lower center", ncols=2, fontsize=8, frameon=False)
    return fig


def plot_completion_vs_team(result, path):
    """Save :func:`figure_completion_vs_team` as ``path`` and return the path."""
    return _save(figure_completion_vs_team(result), path)


def figure_mission_map(team_result, mission):
    """Plan view of the whole mission: the paths, the sites and every robot's planned route in its own colour.

    Routes are drawn from the plan's waypoints (start, every stop, and back to the start when the plan
    returns), slightly offset sideways per robot so robots sharing a path stay visible; each route has
    gid ``"route-robot-J"`` and a legend entry "robot J: path ... sites ...".
    """
    from matplotlib.lines import Line2D

    plan = team_result.plan
    t = mission.tasks
    fig = new_figure(11.0, 8.5)
    ax = fig.add_subplot(1, 1, 1)
    sx, sy = plan.start
    sites = plan.sites
    by_path = {}
    for s in sites:
        by_path.setdefault(s.path, []).append(s)
    for path, ss in sorted(by_path.items()):
        far = max(ss, key=lambda s: math.hypot(s.x - sx, s.y - sy))
        ax.plot([sx, far.x], [sy, far.y], color="0.75", lw=5, solid_capstyle="round", zorder=1, gid=f"path-{path}")
        ax.text(far.x + 0.09 * (far.x - sx), far.y + 0.09 * (far.y - sy), f"path {path}", ha="center", va="center", fontsize=9)
    ax.plot([s.x for s in sites], [s.y for s in sites], "o", color="0.35", ms=3, zorder=2, gid="sites")
    ax.plot([sx], [sy], "k^", ms=10, zorder=6, gid="start")
    colours = _colours(plan.team)
    scale = max(max((math.hypot(s.x - sx, s.y - sy) for s in sites), default=1.0), 1.0)
    off = 0.03 * scale
    handles = [Line2D([], [], color="0.75", lw=5, label=f"{t.n_paths} paths"),
               Line2D([], [], ls="", marker="o", color="0.35", ms=3, label=f"{len(sites)} sampling sites"),
               Line2D([], [], ls="", marker="^", color="k", ms=8, label="start")]
    # robots that start on the same path are spread sideways so their routes stay apart
    first = {}
    for rp in plan.robots:
        if rp.stops:
            first.setdefault(rp.stops[0].site.path, []).append(rp.robot)
    for k, rp in enumerate(plan.robots):
        w = rp.waypoints()
        if len(w) < 2:
            continue
        mates = first[rp.stops[0].site.path]
        shift = (mates.index(rp.robot) - (len(mates) - 1) / 2.0) * off
        d = np.diff(w, axis=0)
        n = np.hypot(d[:, 0], d[:, 1])
        nrm = np.zeros_like(d)
        nz = n > 0
        nrm[nz] = np.column_stack([-d[nz, 1], d[nz, 0]]) / n[nz, None]
        pts_n = np.vstack([nrm[:1], (nrm[:-1] + nrm[1:]) / 2.0, nrm[-1:]]) if len(nrm) else nrm
        pw = w + shift * pts_n
        line, = ax.plot(pw[:, 0], pw[:, 1], "-", color=colours[k], lw=1.6, alpha=0.9, zorder=3, gid=f"route-robot-{rp.robot}",
                        label=f"robot {rp.robot}: {route_words(rp)}")
        ax.plot(pw[-1, 0], pw[-1, 1], "o", mfc="white", mec=colours[k], ms=6, zorder=4)
        ax.annotate(str(rp.robot), (pw[-1, 0], pw[-1, 1]), fontsize=7, ha="center", va="center", color=colours[k],
                    xytext=(7, 7), textcoords="offset points", fontweight="bold")
        handles.append(line)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.25)
    pad = 0.2 * scale
    ax.set_xlim(sx - scale - pad, sx + scale + pad)
    ax.set_ylim(sy - scale - pad, sy + scale + pad)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False,
              title="circle: end of the route", title_fontsize=7)
    ax.set_title(f"Team {plan.team}: every robot's planned route ({plan.planner} plan, {plan.variant}; "
                 f"{plan.total_distance / 1000:.1f} km in all)", fontsize=10)
    fig.tight_layout()
    return fig


#: Gantt colours of a mixed team's robot types, in order of first appearance: (driving, sampling).
TYPE_COLOURS = (("tab:blue", "lightskyblue"), ("tab:green", "lightgreen"), ("tab:purple", "plum"),
                ("tab:brown", "burlywood"))


def figure_gantt(run, plan=None, title: str = ""):
    """Gantt chart of one :class:`rovsim.sim.mission.executor.MissionRun` (leg by leg): drives and samples per robot [h].

    With ``plan`` (the :class:`rovsim.plan.TeamPlan` driven) every robot's row is labelled with the path and
    sites it serves, and each sampling bar wide enough carries its site number.  A mixed team's plan
    (``plan.robot_types``) colours every robot's bars by its type (:data:`TYPE_COLOURS`: a dark shade for
    driving, a light one for sampling) and names the type in its label; a homogeneous team's chart is as before.
    """
    from matplotlib.patches import Patch

    fig = new_figure(12.0, max(3.0, 0.42 * run.team + 2.0))
    ax = fig.add_subplot(1, 1, 1)
    colours = {"drive": "tab:blue", "sample": "tab:orange"}
    types = tuple(plan.robot_types) if plan is not None and getattr(plan, "robot_types", ()) else ()
    kinds = list(dict.fromkeys(types))
    by_type = {k: TYPE_COLOURS[i % len(TYPE_COLOURS)] for i, k in enumerate(kinds)}
    end = run.completion_time if math.isfinite(run.completion_time) else max(
        (s.end for rb in run.robots for s in rb.segments if math.isfinite(s.end)), default=1.0)
    for rb in run.robots:
        for kind in ("drive", "sample"):
            spans = [(s.start / HOUR, (s.end - s.start) / HOUR) for s in rb.segments if s.kind == kind and math.isfinite(s.end)]
            if spans:
                face = colours[kind] if not types else by_type[types[rb.robot]][0 if kind == "drive" else 1]
                ax.broken_barh(spans, (rb.robot - 0.4, 0.8), facecolors=face, edgecolor="none", gid=f"bars-robot-{rb.robot}-{kind}")
        for s in rb.segments:
            if s.kind == "sample" and math.isfinite(s.end) and (s.end - s.start) > 0.025 * end and s.site:
                ax.text((s.start + s.end) / 2 / HOUR, rb.robot, s.site.split(":")[-1], ha="center", va="center", fontsize=5.5)
        if rb.status != "ok":
            ax.text(end / HOUR, rb.robot, f"  {rb.status}: did not finish", va="center", fontsize=7, color="darkred")
    line = None
    if math.isfinite(run.completion_time):
        line = ax.axvline(run.completion_time / HOUR, color="k", ls="--", lw=1,
                          label=f"mission complete at {fmt_hours(run.completion_time)} h (robot {run.last_robot} is last)")
    labels = [f"robot {j}" for j in range(run.team)]
    if plan is not None:
        labels = [f"robot {rp.robot}" + (f" ({types[rp.robot]})" if types else "") + f": {route_words(rp)}"
                  for rp in plan.robots]
    ax.set_yticks(range(run.team))
    ax.set_yticklabels(labels, fontsize=7)
    ax.set_ylim(run.team - 0.4, -0.6)  # robot 0 on top
    ax.set_xlabel("time since the mission started [h]")
    handles = [Patch(color=colours["drive"], label="driving (obstacle delays included)"),
               Patch(color=colours["sample"], label="taking samples (number: site along its path)")]
    if types:
        handles = [Patch(color=by_type[k][c], label=f"{k}: {w}") for k in kinds
                   for c, w in ((0, "driving"), (1, "taking samples"))]
    handles += [line] if line is not None else []
    ax.set_title(title or "When each robot drives and takes samples (one simulated mission)", fontsize=10)
    ax.grid(True, axis="x", alpha=0.3)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.legend(handles=handles, loc="lower center", ncols=3, fontsize=8, frameon=False)
    return fig


def plot_gantt(run, path, title: str = "", plan=None):
    """Save :func:`figure_gantt` as ``path`` and return the path."""
    return _save(figure_gantt(run, plan=plan, title=title), path)


def plot_map(data: dict, path, title: str = ""):
    """Plan view of :func:`map_window_data`: rocks/ditches, steep slope cells, planned legs and driven tracks [m].

    With a ``certificate`` in the data (a blocked robot) it also draws the
    chain: each keep-out disc of the chain outlined at its keep-out radius
    (rock radius + half the footprint: what stops the robot's centre; one
    :class:`matplotlib.patches.Circle` each, ``gid="certificate-disc"``), its
    slope cells outlined, the chain's curve, the corridor edges |d| = W round
    the blocked leg, and the certificate's own words as the title.
    """
    from matplotlib import colormaps
    from matplotlib.collections import PatchCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Patch, Rectangle

    fig = new_figure(8.0, 8.0)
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
    cert = data.get("certificate")
    if cert is not None:
        cd = cert["discs"]
        for x, y, r in zip(cd["x_m"], cd["y_m"], cd["keepout_radius_m"]):
            ax.add_patch(Circle((x, y), r, fill=False, edgecolor="crimson", lw=1.0, gid="certificate-disc"))
        ca = cert["cell_side_m"]
        for i, j in zip(cert["cells"]["ix"], cert["cells"]["iy"]):
            ax.add_patch(Rectangle((i * ca, j * ca), ca, ca, fill=False, edgecolor="crimson", lw=1.0, gid="certificate-cell"))
        curve = np.array([[np.nan, np.nan] if p is None else p for p in cert["curve_m"]], float).reshape(-1, 2)
        if curve.size:
            ax.plot(curve[:, 0], curve[:, 1], color="crimson", lw=1.2, gid="certificate-curve")
        for k, (p, q) in enumerate(cert["corridor_edges_m"]):
            ax.plot([p[0], q[0]], [p[1], q[1]], color="purple", ls=":", lw=1.2, gid="corridor-edge")
        ax.plot(*cert["start_m"], marker="o", color="k", ms=4)
        ax.plot(*cert["goal_m"], marker="*", color="k", ms=7)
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
    if cert is not None:
        handles += [Line2D([], [], color="crimson", marker="o", mfc="none", ls="none",
                           label="certificate: keep-out discs of the chain (rock radius + half the footprint)"),
                    Line2D([], [], color="crimson", lw=1.2, label="certificate: the chain's curve"),
                    Line2D([], [], color="purple", ls=":", lw=1.2,
                           label=f"corridor edges |d| = W = {cert['corridor_m']:g} m of robot {cert['robot']}'s leg {cert['leg']}")]
    ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.9)
    head = title or "Map-mode replicate"
    if cert is not None:
        head = f"{head}\nrobot {cert['robot']}, leg {cert['leg']}: {cert['headline']}\n({cert['words']})"
    ax.set_title(head, fontsize=9 if cert is not None else 10)
    fig.tight_layout()
    fig.savefig(path)
    return Path(path)
