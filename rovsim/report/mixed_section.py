"""The ``## Mixed teams`` section of ``summary.md`` (a mission with ``[[team.types]]``; docs/mixed-teams.md).

Every number is read from the run's :class:`rovsim.study.mixed_run.MixedRun` (and the homogeneous headline team
of the same :class:`~rovsim.study.results.RunResult`); an undefined number (no finished replicate, no reading) is
printed as "–" and said why, never as 0, inf or NaN.

Units: times shown in hours, probabilities dimensionless.
"""

from __future__ import annotations

import math

__all__ = ["mixed_section"]

_H = 3600.0


def _ok(x) -> bool:
    return x is not None and math.isfinite(float(x))


def _h(x, d: int = 3) -> str:
    return f"{float(x) / _H:.{d}f}" if _ok(x) else "–"


def _ci(c, d: int = 3) -> str:
    if not c or not all(_ok(x) for x in c):
        return "–"
    return f"{c[0] / _H:.{d}f}–{c[1] / _H:.{d}f}"


def _mci(m, c, d: int = 3) -> str:
    """``mean (low–high)`` in hours; ``–`` alone when the mean is undefined."""
    return "–" if not _ok(m) else f"{_h(m, d)} ({_ci(c, d)})"


def _mci_h(m, c) -> str:
    """``mean (low–high) h``, or why there is none."""
    return f"{_mci(m, c)} h" if _ok(m) else "undefined (no composed mission finished)"


def _p(p, c) -> str:
    """P(complete) with its 95 % interval."""
    if not _ok(p):
        return "–"
    return f"{p:.3f}" + (f" ({c[0]:.3f}–{c[1]:.3f})" if c and all(_ok(x) for x in c) else "")


def _counts(t) -> str:
    return " + ".join(f"{n} {k}" for k, n in t.counts_by_name().items() if n)


def _plural(n, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def _settings(mx) -> str:
    s = mx.settings
    near = s.get("near")
    where = (f"coring counts within {near} of the homogeneous team {mx.around}" if near is not None and mx.around is not None
             else "every coring count")
    took = mx.seconds.get("search")
    return (f"Compositions of the mission's robot types searched by prediction (b) (`design_mixed_team`) at the run's "
            f"settings: {_plural(s.get('starts'), 'start')}, share grid {s.get('grid')}, refine {s.get('refine')}, "
            f"ladder {s.get('ladder')}, {where}"
            + (f"; the search took {took:.1f} s" if _ok(took) else "")
            + " (docs/mixed-teams.md gives the full search's settings and cost). Each chosen team is simulated with "
              "every robot's own type design; map fidelity takes one segment sample per type (the same segment "
              "stream, so robots on the same ground meet the same terrain).")


def _reliability_lines(result, mx) -> list:
    """The table of P(complete) with failures: the run's mode and map fidelity with failures."""
    mode = result.options.mode
    home = mx.homogeneous
    r0 = home.get("team")
    L = ["With failures (`[reliability]`): P(complete) is the fraction of missions in which every sample was taken, "
         "with its 95 % Wilson interval; completion times are over the completed missions only (an incomplete "
         "mission has none).", "",
         f"| team | robots | P(complete), {mode} mode (95 % CI) | completed, {mode} mode, mean [h] | "
         "P(complete), map fidelity with failures (95 % CI) | completed, map fidelity with failures, mean [h] |",
         "|---|---|---:|---:|---:|---:|"]
    if r0 is not None and r0 in result.teams:
        rel = result.teams[r0].reliability
        f = result.fidelity.get(r0) if result.fidelity else None
        ff = None if f is None else f.failures
        L.append(f"| homogeneous (headline) | {r0} | "
                 + (f"{_p(rel.p_complete, rel.p_complete_ci95())} | {_h(rel.time_mean)}" if rel is not None else "– | –")
                 + " | " + (f"{_p(ff.p_complete, ff.p_complete_ci95)} | {_h(ff.mean)}" if ff is not None else "– | –")
                 + " |")
    for t in mx.teams:
        rel = t.reliability
        ff = None if t.fidelity is None else t.fidelity.failures
        L.append(f"| {t.label.replace('_', ' ')} | {_counts(t)} | "
                 + (f"{_p(rel.p_complete, rel.p_complete_ci95())} | {_h(rel.time_mean)}" if rel is not None else "– | –")
                 + " | " + (f"{_p(ff.p_complete, ff.p_complete_ci95())} | {_h(ff.time_mean)}" if ff is not None
                            else "– | –") + " |")
    L.append("")
    return L


def _scouting_lines(mx) -> list:
    """What the scouting column is, and every reading in it that is not a full answer."""
    radius = next((t.fidelity.scouted["sensing_radius_m"] for t in mx.teams
                   if t.fidelity is not None and t.fidelity.scouted is not None), None)
    if radius is None:
        return []
    L = [f"The scouting regime: corers plan with a sensing radius of {radius:g} m except on ground a scout has already "
         "mapped (full knowledge there); the homogeneous team in that regime has no scout, so every leg is planned "
         f"with the sensing radius (rovsim.sim.fidelity.scouting, {mx.settings.get('scout_segments')} segments per "
         "sample)."]
    readings = [(f"homogeneous team {mx.homogeneous.get('team')}", mx.homogeneous.get("sensing_no_scout"))]
    readings += [(t.label.replace("_", " "), None if t.fidelity is None else t.fidelity.scouted) for t in mx.teams]
    for name, sc in readings:
        if not sc:
            continue
        res = sc.get("result") or {}
        pf, n = res.get("p_finished"), res.get("n_missions")
        if _ok(pf) and pf < 1.0:
            bad = [f"{k or 'the design'}'s {m} sample {c.get('blocked', 0)} blocked and {c.get('unresolved', 0)} "
                   f"unresolved of {sum(c.values())}" for k, v in (sc.get("segment_counts") or {}).items()
                   for m, c in v.items() if c.get("blocked", 0) or c.get("unresolved", 0)]
            L.append(f"- {name}, scouting regime: {pf:.3f} of {n} composed missions finished"
                     + ("" if _ok(sc.get("mean_s")) else ", so it has no completion time")
                     + (f" (segments that did not finish: {'; '.join(bad)})" if bad else "") + ".")
        idle = sc.get("scouts_idle")
        if idle:
            g = idle.get("scouting_gain_s")
            L.append(f"- {name}: scouts on the {sc.get('route', 'paths')!r} route; with them idle "
                     f"{_mci_h(idle.get('mean_s'), idle.get('ci95_s'))}, so their maps are worth "
                     + (f"{g / 60:+.1f} min ({100 * idle['scouting_gain_relative']:+.1f} %)" if _ok(g)
                        else "an undefined time (a side has no completion time)") + ".")
        aware = sc.get("scout_aware")
        if aware:
            ai = aware.get("scouts_idle") or {}
            L.append(f"- {name}, scout-aware plan (the led corer(s) {aware['led']} planned at full-knowledge speed, "
                     f"the others at κ = {aware['knowledge_factor']:.3f} × theirs): "
                     f"{_mci_h(aware.get('mean_s'), aware.get('ci95_s'))} with its scouts leading them, "
                     f"{_mci_h(ai.get('mean_s'), ai.get('ci95_s'))} with them idle.")
    return L


def _comparison_line(key, c) -> str:
    scouting = key.endswith("_scouting")
    name = (key[:-len("_scouting")] if scouting else key).replace("_", " ")
    regime = "the scouting regime" if scouting else c.get("regime", "map fidelity")
    lo, hi = c.get("difference_ci95_s", (math.nan, math.nan))
    diff = f"{c['difference_s'] / _H:+.3f} h" + (f", 95 % CI {lo / _H:+.3f} to {hi / _H:+.3f} h" if _ok(lo) and _ok(hi)
                                                  else "")
    line = (f"- {name}, in {regime}: {_h(c['mean_s'])} h against {_h(c['homogeneous_mean_s'])} h for the homogeneous "
            f"team ({diff}; {100 * c['relative']:+.1f} %)")
    if "p_complete" in c:
        line += (f"; over completed missions only, P(complete) {_p(c['p_complete'], c['p_complete_ci95'])} against "
                 f"{_p(c['homogeneous_p_complete'], c['homogeneous_p_complete_ci95'])}")
    return line + "."


def mixed_section(result) -> list:
    """Lines of the section (empty without a mixed step)."""
    mx = getattr(result, "mixed", None)
    if mx is None:
        return []
    mode = result.options.mode
    L = ["## Mixed teams", "", _settings(mx), ""]
    home = mx.homogeneous
    L.append(f"| team | robots | (b) [h] | {mode} mode, mean [h] (95 % CI) | map fidelity, mean [h] (95 % CI) | "
             "scouting regime [h] (95 % CI) |")
    L.append("|---|---|---:|---:|---:|---:|")
    r0 = home.get("team")
    unfinished = []
    if r0 is not None and r0 in result.teams:
        t = result.teams[r0]
        f = result.fidelity.get(r0) if result.fidelity else None
        sens = home.get("sensing_no_scout") or {}
        L.append(f"| homogeneous (headline) | {r0} | {_h(t.predictions.plan.time)} | "
                 f"{_mci(t.stats.mean, [t.stats.ci95_low, t.stats.ci95_high])} | "
                 f"{_mci(f.mean, list(f.ci95)) if f else '–'} | {_mci(sens.get('mean_s'), sens.get('ci95_s'))} |")
    for t in mx.teams:
        st, f = t.stats, t.fidelity
        sc = None if f is None else f.scouted
        L.append(f"| {t.label.replace('_', ' ')} | {_counts(t)} | {_h(t.composition.time)} | "
                 f"{_mci(st.mean, [st.ci95_low, st.ci95_high])} | {_mci(f.mean, list(f.ci95)) if f else '–'} | "
                 f"{_mci(sc['mean_s'], sc['ci95_s']) if sc else '–'} |")
        if st.n_failed:
            unfinished.append(f"- {t.label.replace('_', ' ')}: {st.n_failed} of {st.n} {mode}-mode replicates did not "
                              f"finish ({st.reasons_text()}); "
                              + (f"its mean is over the {st.n_finished} that did." if st.n_finished
                                 else "it has no completion time."))
    L.append("")
    if unfinished:
        L.extend(unfinished)
        L.append("")
    if result.mission.reliability.active:
        L.extend(_reliability_lines(result, mx))
    sc_lines = _scouting_lines(mx)
    L.extend(sc_lines)
    if sc_lines:
        L.append("")
    for k, c in mx.comparison.items():
        L.append(_comparison_line(k, c))
    for n in mx.notes:
        L.append(f"- note: {n}")
    L.append("")
    return L
