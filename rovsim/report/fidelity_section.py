"""Map fidelity in ``summary.md``: the recommendation that opens the answer, and the table of every team.

Every sentence is computed from the run's numbers (:class:`rovsim.study.fidelity_runs.TeamFidelity`,
:class:`rovsim.analysis.best_team.Recommendation`); a team that did not reach the
threshold is named with its P(complete) and the verdicts of the segments that did
not finish, never with a time it does not have.
"""

from __future__ import annotations

import math

__all__ = ["fidelity_answer_lines", "fidelity_section", "fidelity_method_words"]

HOUR = 3600.0


def _h(x, digits: int = 2) -> str:
    return f"{x / HOUR:.{digits}f}" if x is not None and math.isfinite(x) else "undefined"


def _ci(lo, hi, digits: int = 2) -> str:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "undefined"
    return f"{lo / HOUR:.{digits}f}–{hi / HOUR:.{digits}f}"


def _p(x) -> str:
    if not math.isfinite(x):
        return "undefined"
    if x == 0.0 or x >= 0.001:
        return f"{x:.3f}"
    return f"{x:.1e}"


def _rel(v, m) -> str:
    if not (math.isfinite(v) and math.isfinite(m) and m > 0):
        return "–"
    return f"{100.0 * (v - m) / m:+.1f} %"


def fidelity_method_words(result) -> str:
    """How map fidelity was computed in this run, in one sentence."""
    o, m = result.options, result.mission
    fid = result.fidelity
    driven = sum(f.segments.n for f in fid.values())
    missions = next(iter(fid.values())).composed.n if fid else 0
    fails = any(f.failures is not None for f in fid.values())
    tail = (f" With failures ([reliability]): {o.replicates} missions with failures per team, every leg drawn "
            "from the team's segments (robots on the same ground share a draw); P(complete) and the completion "
            "time (Student t over the completed missions) are theirs, and each cause of an incomplete mission is "
            "given separately." if fails else "")
    return (f"Map fidelity: up to {o.fidelity_segments} certified map-mode segments of {m.tasks.site_spacing:g} m per team "
            f"({driven} driven in all; planner corridor W = {m.planner.corridor:g} m, widening to "
            f"{m.planner.max_corridor:g} m, on_blocked = {m.planner.on_blocked}), composed into {missions} missions of "
            "each team's own plan, robots on the same ground sharing its draw; 95 % CIs from a bootstrap over the "
            "segments; a team stops early once the 95 % upper bound of its P(complete) is below "
            f"min_complete = {o.min_complete:g}." + tail)


def _causes(f) -> str:
    """With failures: P(incomplete) by cause with Wilson 95 % intervals (empty without failures)."""
    c = f.causes
    if c is None:
        return ""
    parts = []
    for key, words in (("robot_failures", "robot failures"), ("blocked", "blocked ground"), ("unresolved", "unresolved ground")):
        lo, hi = c.ci95(key)
        parts.append(f"{words} {_p(c.p(key))} ({_p(lo)}–{_p(hi)})")
    return f"incomplete over {c.n} missions with failures: " + ", ".join(parts)


def _eta(result, r) -> str:
    """The team's covering number η (total) from its evaluation, or "–"."""
    td = result.tradespace.teams.get(r)
    ev = getattr(td, "evaluation", None)
    eta = (getattr(ev, "covering", None) or {}).get("total")
    return f"{eta:.3f}" if isinstance(eta, float) and math.isfinite(eta) else "–"


def _why_incomplete(f) -> str:
    """Why a team's missions do not all complete: the causes with failures, else the segment verdicts."""
    return _causes(f) if f.causes is not None else f"segments not finished: {_not_finished(f)}"


def _not_finished(f) -> str:
    words = "; ".join(f"{n}× {w}" for w, n in sorted(f.reasons().items(), key=lambda kv: -kv[1]))
    return words or "every segment finished"


def fidelity_answer_lines(result, out_name: str) -> list:
    """The bullets that open ``## Answer`` (empty when the run has no map fidelity)."""
    rec, fid = result.recommendation, result.fidelity
    if rec is None or not fid:
        return []
    L = []
    thr = rec.min_complete
    if rec.team is None:
        lk = rec.most_likely
        f = fid[lk]
        L.append(f"- **No team reaches P(complete) ≥ {thr:g} on real paths (map fidelity)**, so none is recommended. "
                 f"The most likely to complete is team {lk}: P(complete) {_p(f.p_complete)} (95 % CI "
                 f"{_p(f.p_complete_ci95[0])}–{_p(f.p_complete_ci95[1])}), mean completion time {_h(f.mean)} h over the "
                 f"missions that finished; {_why_incomplete(f)}.")
    else:
        b = rec.team
        f = fid[b]
        L.append(f"- **Recommended: team {b}**, the fastest on real paths (map fidelity) among the teams with "
                 f"P(complete) ≥ {thr:g}: mean completion time **{_h(f.mean, 3)} h** (95 % CI {_ci(*f.ci95, 3)} h), "
                 f"P(complete) {_p(f.p_complete)} (95 % CI {_p(f.p_complete_ci95[0])}–{_p(f.p_complete_ci95[1])}; "
                 f"{f.segments.n - f.segments.n_not_ok} of {f.segments.n} segments finished"
                 + (f"; {_causes(f)}" if f.causes is not None else "") + ").")
        L.append(f"- Its design: `designs/team_{b:02d}.toml` (`--design {out_name}/designs/team_{b:02d}.toml` or "
                 f"`--design {out_name}:{b}`).")
        if rec.runner_up is not None:
            verdict = "significant at 95 %" if rec.margin_significant else "not significant at 95 %"
            L.append(f"- Runner-up in map fidelity: team {rec.runner_up}, {_h(fid[rec.runner_up].mean, 3)} h: "
                     f"{_h(rec.margin, 3)} h slower (95 % CI of the difference {_h(rec.margin_low, 3)} to "
                     f"{_h(rec.margin_high, 3)} h; {verdict}).")
        else:
            L.append("- No runner-up: no other team reaches the threshold.")
        if b in result.teams:
            t = result.teams[b]
            L.append(f"- The predictions for team {b}, against its map-fidelity mean: {result.options.mode}-mode "
                     f"simulation {_h(t.stats.mean, 3)} h ({_rel(t.stats.mean, f.mean)}), (a) CESLV estimate "
                     f"{_h(t.predictions.ceslv_paths.time, 3)} h ({_rel(t.predictions.ceslv_paths.time, f.mean)}), "
                     f"(b) plan-aware estimate {_h(t.predictions.plan.time, 3)} h ({_rel(t.predictions.plan.time, f.mean)}).")
    cb = result.best_team_ceslv
    if cb is not None and cb in fid:
        if cb == rec.team:
            L.append(f"- CESLV's pick (team {cb}, the thesis's choice) stands in map fidelity.")
        elif fid[cb].qualifies(thr) and rec.team is not None:
            L.append(f"- CESLV's pick, team {cb}, reaches the threshold but is {_h(fid[cb].mean - fid[rec.team].mean, 3)} h "
                     f"slower than team {rec.team} in map fidelity: it does not stand.")
        else:
            L.append(f"- CESLV's pick, team {cb}, does not reach the threshold in map fidelity: P(complete) "
                     f"{_p(fid[cb].p_complete)} ({_why_incomplete(fid[cb])}).")
    sb = result.best_team
    if sb is not None and sb in fid and sb != rec.team and sb != cb:
        f = fid[sb]
        why = (f"P(complete) {_p(f.p_complete)}, below the threshold ({_why_incomplete(f)})" if not f.qualifies(thr)
               else f"{_h(f.mean - fid[rec.team].mean, 3)} h slower than team {rec.team}" if rec.team is not None else "")
        which = "best team (with failures: the highest P(complete))" if result.mission.reliability.active else "fastest team"
        L.append(f"- The {result.options.mode}-mode simulation's {which}, {sb}, on real paths: {why}.")
    below = [r for r in sorted(fid) if not fid[r].qualifies(thr)]
    if below:
        L.append(f"- Below P(complete) {thr:g} in map fidelity: " + "; ".join(
            f"team {r} ({_p(fid[r].p_complete)})" for r in below) + ".")
    return L


def fidelity_section(result) -> list:
    """The ``## Map fidelity`` section: one row per team (empty when the run has no map fidelity)."""
    fid = result.fidelity
    if not fid:
        return []
    rec = result.recommendation
    L = ["## Map fidelity: every team on real paths", "", fidelity_method_words(result), "",
         "Errors are (prediction − map-fidelity mean) / map-fidelity mean. Times in hours.", "",
         "η is the covering number of the design's keep-out discs (closed form, docs/connectivity.md §1; not "
         "measured by this run: `validation/connectivity_curve.py` measures where corridors stop connecting, "
         "docs/connectivity.md §2).", "",
         "| r | η | segments (ok/blocked/unresolved) | segment ESLV [m/s] | mean | 95 % CI | P(complete) | 95 % CI "
         f"| {result.options.mode} mode | err | (a) err | (b) err | notes |",
         "|---:|---:|---|---:|---:|---|---:|---|---:|---:|---:|---:|---|"]
    for r in sorted(fid):
        f = fid[r]
        c = f.segments.counts
        t = result.teams.get(r)
        th = t.stats.mean if t is not None else math.nan
        pa = t.predictions.ceslv_paths.time if t is not None else math.nan
        pb = t.predictions.plan.time if t is not None else math.nan
        eslv = f.segments.eslv()
        note = []
        if rec is not None and r == rec.team:
            note.append("**recommended**")
        if f.stopped:
            note.append(f"stopped early after {f.segments.n} of {f.requested} segments")
        if f.segments.n_not_ok:
            note.append(_not_finished(f))
        if f.causes is not None:
            note.append(_causes(f))
        L.append(f"| {r} | {_eta(result, r)} | {c['ok']}/{c['blocked']}/{c['unresolved']} | {f'{eslv:.4f}' if math.isfinite(eslv) else '–'} | {_h(f.mean, 3)} | {_ci(*f.ci95, 3)} "
                 f"| {_p(f.p_complete)} | {_p(f.p_complete_ci95[0])}–{_p(f.p_complete_ci95[1])} | {_h(th, 3)} "
                 f"| {_rel(th, f.mean)} | {_rel(pa, f.mean)} | {_rel(pb, f.mean)} | {'; '.join(note)} |")
    L.append("")
    return L
