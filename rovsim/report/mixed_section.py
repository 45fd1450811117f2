"""The ``## Mixed teams`` section of ``summary.md`` (a mission with ``[[team.types]]``; docs/mixed-teams.md).

Units: times shown in hours.
"""

from __future__ import annotations

import math

__all__ = ["mixed_section"]

_H = 3600.0


def _h(x, d: int = 3) -> str:
    return "–" if x is None or not math.isfinite(x) else f"{x / _H:.{d}f}"


def _ci(c, d: int = 3) -> str:
    if not c or any(x is None or not math.isfinite(x) for x in c):
        return "–"
    return f"{c[0] / _H:.{d}f}–{c[1] / _H:.{d}f}"


def _counts(t) -> str:
    return " + ".join(f"{n} {k}" for k, n in t.counts_by_name().items() if n)


def mixed_section(result) -> list:
    """Lines of the section (empty without a mixed step)."""
    mx = getattr(result, "mixed", None)
    if mx is None:
        return []
    s = mx.settings
    L = ["## Mixed teams", ""]
    L.append(f"Compositions of the mission's robot types searched by prediction (b) (`design_mixed_team`) at the "
             f"run's cheaper settings: {s.get('starts')} starts, share grid {s.get('grid')}, refine {s.get('refine')}, "
             f"ladder {s.get('ladder')}, coring counts within {s.get('near')} of the homogeneous team "
             f"{mx.around} (the full search of docs/mixed-teams.md takes about 10 min of one core). Each chosen "
             "team is simulated with every robot's own type design; map fidelity takes one segment sample per type "
             "(the same segment stream, so robots on the same ground meet the same terrain).")
    L.append("")
    home = mx.homogeneous
    L.append("| team | robots | (b) [h] | simulated, mean [h] (95 % CI) | map fidelity, mean [h] (95 % CI) | "
             "scouting regime [h] (95 % CI) |")
    L.append("|---|---|---:|---:|---:|---:|")
    r0 = home.get("team")
    if r0 is not None and r0 in result.teams:
        t = result.teams[r0]
        f = result.fidelity.get(r0) if result.fidelity else None
        sens = home.get("sensing_no_scout") or {}
        L.append(f"| homogeneous (headline) | {r0} | {_h(t.predictions.plan.time)} | {_h(t.stats.mean)} "
                 f"({_ci([t.stats.ci95_low, t.stats.ci95_high])}) | "
                 f"{_h(f.mean) if f else '–'} ({_ci(list(f.ci95)) if f else '–'}) | "
                 f"{_h(sens.get('mean_s'))} ({_ci(sens.get('ci95_s'))}) |")
    for t in mx.teams:
        st, f = t.stats, t.fidelity
        sc = None if f is None else f.scouted
        L.append(f"| {t.label.replace('_', ' ')} | {_counts(t)} | {_h(t.composition.time)} | {_h(st.mean)} "
                 f"({_ci([st.ci95_low, st.ci95_high])}) | {_h(f.mean) if f else '–'} "
                 f"({_ci(list(f.ci95)) if f else '–'}) | {_h(sc['mean_s']) if sc else '–'} "
                 f"({_ci(sc['ci95_s']) if sc else '–'}) |")
    L.append("")
    L.append("The scouting regime: corers plan with a sensing radius of "
             f"{(mx.teams[0].fidelity.scouted or {}).get('sensing_radius_m', 3.0) if mx.teams and mx.teams[0].fidelity else 3.0:g} m "
             "except on ground a scout has already mapped (full knowledge there); the homogeneous team in that regime "
             "has no scout, so every leg is planned with the sensing radius (rovsim.sim.fidelity.scouting, "
             f"{s.get('scout_segments')} segments per sample).")
    for k, c in mx.comparison.items():
        scouting = k.endswith("_scouting")
        name = (k[:-len("_scouting")] if scouting else k).replace("_", " ")
        regime = "in the scouting regime" if scouting else "in map fidelity"
        L.append(f"- {name}, {regime}: {_h(c['mean_s'])} h against {_h(c['homogeneous_mean_s'])} h for the "
                 f"homogeneous team ({100 * c['relative']:+.1f} %).")
    for n in mx.notes:
        L.append(f"- note: {n}")
    L.append("")
    return L
