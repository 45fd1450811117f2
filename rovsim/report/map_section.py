"""The map-mode comparison section of ``summary.md``: real paths on sampled ground beside thesis mode and (a), (b).

Every sentence is computed from the run's numbers; a team whose map-mode
replicates did not finish is said to have not finished (with the reasons),
never given a time.
"""

from __future__ import annotations

import math

__all__ = ["map_comparison_section", "map_answer_lines"]

HOUR = 3600.0


def _h(x) -> str:
    return f"{x / HOUR:.2f}" if x is not None and math.isfinite(x) else "undefined"


def _ci(s) -> str:
    if not (s.defined and math.isfinite(s.ci95_low)):
        return "undefined"
    return f"{s.ci95_low / HOUR:.2f}–{s.ci95_high / HOUR:.2f}"


def _rel(pred, mean) -> str:
    if not (math.isfinite(pred) and mean is not None and math.isfinite(mean) and mean > 0):
        return "–"
    return f"{100.0 * (pred - mean) / mean:+.1f} %"


def _finding(r, c, tr) -> str:
    """One computed sentence per compared team."""
    s = c.stats
    if not s.defined:
        return (f"- Team {r} ({' and '.join(c.why)}): no map-mode replicate finished ({s.reasons_text()}): so on their "
                "sampled ground these replicates give no completion time, whatever (a) and (b) predict.")
    pa, pb = tr.predictions.ceslv_paths.time, tr.predictions.plan.time
    words = []
    for name, pred in (("(a)", pa), ("(b)", pb)):
        lo, hi = s.ci95_low, s.ci95_high
        if math.isfinite(lo) and lo <= pred <= hi:
            words.append(f"{name} lies inside the map-mode 95 % CI")
        else:
            words.append(f"{name} is {_rel(pred, s.mean)} from the map-mode mean")
    th = tr.stats
    if th.defined:
        words.append(f"thesis mode's mean is {_rel(th.mean, s.mean)} from it")
    tail = "" if s.all_finished else f"; {s.n_failed} of {s.n} replicates did not finish ({s.reasons_text()})"
    tort = c.tortuosity
    drive = "" if tort is None else f"; the robots drove {tort:.3f}× the planned straight-line distance"
    return (f"- Team {r} ({' and '.join(c.why)}): map-mode mean {_h(s.mean)} h over {s.n_finished} finished "
            f"replicate(s); " + ", ".join(words) + drive + tail + ".")


def map_comparison_section(result) -> list:
    """Lines of the ``## Map mode`` section (empty when the run has no map-mode comparison)."""
    comp = getattr(result, "map_comparison", None) or {}
    if not comp:
        return []
    L = ["## Map mode: real paths on sampled ground", "",
         "Thesis mode samples exactly the thesis's assumptions; map mode drives every leg with the leg planner across "
         "one sampled terrain map per replicate (rocks and ditches it cannot cross are kept out of, slopes are judged "
         "by heading), shared by the whole team. Times in hours; (c) is thesis mode; statistics are over the "
         "replicates that finished.", "",
         "| r | compared as | (a) | (b) | (c) thesis mean | map mean | map 95 % CI | map finished | err (a) vs map "
         "| err (b) vs map | driven / planned | wall [s] |",
         "|---:|---|---:|---:|---:|---:|---|---|---:|---:|---:|---:|"]
    for r, c in sorted(comp.items()):
        tr = result.teams[r]
        s = c.stats
        fin = f"{s.n_finished} of {s.n}" + ("" if s.all_finished else f" ({s.reasons_text()})")
        m = s.mean if s.defined else None
        tort = "–" if c.tortuosity is None else f"{c.tortuosity:.3f}"
        L.append(f"| {r} | {', '.join(c.why)} | {_h(tr.predictions.ceslv_paths.time)} | {_h(tr.predictions.plan.time)} "
                 f"| {_h(tr.stats.mean) if tr.stats.defined else 'undefined'} | {_h(m)} | {_ci(s)} | {fin} "
                 f"| {_rel(tr.predictions.ceslv_paths.time, m)} | {_rel(tr.predictions.plan.time, m)} | {tort} "
                 f"| {c.seconds:.0f} |")
    L.append("")
    L.extend(_finding(r, c, result.teams[r]) for r, c in sorted(comp.items()))
    done = {r: c for r, c in comp.items() if c.stats.all_finished}
    if len(done) >= 2:
        fastest = min(done, key=lambda r: done[r].stats.mean)
        L.append(f"- Of the compared teams whose every map-mode replicate finished, team {fastest} is fastest in map "
                 f"mode ({_h(done[fastest].stats.mean)} h).")
    L.append("")
    return L


def map_answer_lines(result) -> list:
    """Bullets for the summary's answer: what map mode says of the compared teams (empty without a comparison)."""
    comp = getattr(result, "map_comparison", None) or {}
    if not comp:
        return []
    parts = []
    for r, c in sorted(comp.items()):
        s = c.stats
        if s.all_finished:
            parts.append(f"team {r} ({' and '.join(c.why)}) finished {s.n} of {s.n}, mean {_h(s.mean)} h "
                         f"(95 % CI {_ci(s)} h)")
        elif s.defined:
            parts.append(f"team {r} ({' and '.join(c.why)}) finished {s.n_finished} of {s.n} ({s.reasons_text()} did "
                         f"not), mean of those {_h(s.mean)} h")
        else:
            parts.append(f"team {r} ({' and '.join(c.why)}) finished none of {s.n} ({s.reasons_text()})")
    lines = ["- Map mode (real paths on sampled ground): " + "; ".join(parts) + "."]
    done = {r: c for r, c in comp.items() if c.stats.all_finished}
    best = result.best_team
    if best in comp and best not in done and done:
        fastest = min(done, key=lambda r: done[r].stats.mean)
        lines.append(f"- **On sampled ground the simulated best team {best} does not get through** "
                     f"({comp[best].stats.n_finished} of {comp[best].stats.n} map-mode replicates finished); of the "
                     f"teams compared in map mode, team {fastest} is the fastest that completes every replicate "
                     f"({_h(done[fastest].stats.mean)} h).")
    return lines
