"""The failures section of ``rovsim run``'s report: completion probability, completion-time distributions,
samples by a deadline.

The numbers come from :mod:`rovsim.analysis.reliability` (one
:class:`~rovsim.analysis.reliability.TeamReliability` per team) and
:func:`rovsim.analysis.best_team.best_teams`; :func:`reliability_section` and
:func:`write_reliability_figures` format and draw them in ``summary.md`` and
the figures when the teams were simulated with failures.

Honest numbers: an incomplete mission has no completion time.  Completion
times are summarised over the completed replicates only (and said to be);
the empirical CDF of the completion time levels off at P(complete), not at 1.

Units: times [s] inside, hours in the tables and figures.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rovsim.analysis.best_team import OBJECTIVES, best_teams
from rovsim.report.figure import new_figure

__all__ = ["reliability_section", "write_reliability_figures", "plot_completion_cdf", "plot_reliability_vs_team"]

HOUR = 3600.0  #: [s]

# ----------------------------------------------------------------------------
# summary.md
# ----------------------------------------------------------------------------
def _h(x, d=2) -> str:
    x = float(x)
    return "–" if not math.isfinite(x) else f"{x / HOUR:.{d}f}"


def _p(x, se=None) -> str:
    x = float(x)
    if not math.isfinite(x):
        return "–"
    return f"{100 * x:.1f} %" + ("" if se is None or not math.isfinite(se) else f" ± {100 * se:.1f}")


def _n(x, se=None, d=1) -> str:
    x = float(x)
    if not math.isfinite(x):
        return "–"
    return f"{x:.{d}f}" + ("" if se is None or not math.isfinite(se) else f" ± {se:.{d}f}")


def _rates(rel) -> str:
    k = f", Weibull shape {rel.weibull_shape:g}" if rel.lifetime == "weibull" else ""
    if rel.immobilisation == "physics":
        im = (f"immobilisation p(y) = P(the pymunk crossing fails) with soil cohesion ± {rel.physics_cohesion_range:g} Pa, "
              f"friction angle ± {math.degrees(rel.physics_friction_angle_range):g} deg and obstacle friction ± "
              f"{rel.physics_obstacle_friction_range:g} ({rel.physics_samples} draws, seed {rel.physics_seed})")
    else:
        im = f"immobilisation p(y) = {rel.immobilisation_p_max:g} (y/y*)^{rel.immobilisation_exponent:g} per crossing"
    return (f"component failures {rel.failure_rate_time * HOUR:g} per operating hour and {rel.failure_rate_distance * 1000:g} "
            f"per km driven ({rel.lifetime}{k}); {im}; partial failures (half speed) {rel.partial_failure_rate * HOUR:g} "
            f"per operating hour; re-planning {'on' if rel.replanning else 'off'}; "
            + (f"deadline {rel.deadline / HOUR:g} h" if rel.deadline > 0 else "no deadline"))


def reliability_section(result, figures=None) -> list:
    """The ``## Failures`` section of ``summary.md`` (lines), every number from ``result``."""
    figures = figures or {}
    rel = result.mission.reliability
    teams = {r: tr for r, tr in result.teams.items() if tr.reliability is not None}
    if not teams:
        return []
    L = ["## Failures", "", f"Model (`[reliability]`): {_rates(rel)}.", "",
         "P(complete) is the fraction of replicates in which every sample was taken (± one standard error). "
         "Completion times are over the completed replicates only; an incomplete mission has none. "
         "\"no re-plan\" is the same replicates with the failed robots' samples lost (the robots' own routes).", ""]
    dl = rel.deadline > 0
    head = "| r | P(complete) | no re-plan | completion [h] mean (p5–p95), completed | samples of " \
           f"{next(iter(teams.values())).reliability.samples_required} | no re-plan |"
    sep = "|---:|---:|---:|---|---:|---:|"
    if dl:
        head += " P(by deadline) | samples by deadline | no re-plan |"
        sep += "---:|---:|---:|"
    head += " robots lost | re-plans |"
    sep += "---:|---:|"
    L += [head, sep]
    for r in sorted(teams):
        t = teams[r].reliability
        row = (f"| {r} | {_p(t.p_complete, t.p_complete_se)} | {_p(t.nr_p_complete)} | {_h(t.time_mean)} "
               f"({_h(t.time_p5)}–{_h(t.time_p95)}) | {_n(t.samples_mean, t.samples_se)} | {_n(t.nr_samples_mean)} |")
        if dl:
            row += (f" {_p(t.p_by_deadline, t.p_by_deadline_se)} | {_n(t.samples_by_deadline_mean, t.samples_by_deadline_se)} "
                    f"| {_n(t.nr_samples_by_deadline_mean)} |")
        row += f" {_n(t.failed_mean, d=2)} | {_n(t.replans_mean, d=2)} |"
        L.append(row)
    L.append("")
    best = best_teams(teams)
    L.append("Best team size under each objective:")
    L.append("")
    for key, (desc, _) in OBJECTIVES.items():
        b = best[key]
        if b is None:
            why = "no deadline set" if "deadline" in key else "no replicate completed"
            L.append(f"- {desc}: – ({why}).")
            continue
        fmt = (lambda v: f"{_h(v)} h") if key == "time_completed" else (_p if key.startswith("p_") else _n)
        if b["all_equal"]:
            L.append(f"- {desc}: every team equal ({fmt(b['value'])}).")
            continue
        line = f"- {desc}: **team {b['team']}** ({fmt(b['value'])})"
        if b["tied_with"]:
            L.append(line + f", tied with team(s) {', '.join(map(str, b['tied_with']))} (the smallest team is named).")
            continue
        if b["runner_up"] is not None:
            sig = "significant" if b["significant"] else "not significant"
            line += f"; runner-up team {b['runner_up']} ({fmt(b['runner_up_value'])}, difference {sig} at 95 %)"
        L.append(line + ".")
    no_fail = min(teams, key=lambda r: (teams[r].predictions.plan.time, r))
    L.append(f"- For comparison, the plan-aware failure-free prediction (b) is lowest for team {no_fail}.")
    causes = {c: sum(teams[r].reliability.causes[c] for r in teams) for c in next(iter(teams.values())).reliability.causes}
    total = sum(causes.values())
    if total > 0:
        L.append("- Robots lost, by cause (all teams): " + ", ".join(f"{c.replace('_', ' ')} {100 * v / total:.0f} %"
                                                                    for c, v in causes.items() if v > 0) + ".")
    L.append("")
    if "gantt" in figures:
        L.append(f"- `{Path(figures['gantt']).name}` is the failure-free timeline of replicate 0's stream (the executor "
                 "without failures).")
    for key, what in (("completion_cdf", "CDF of the completion time per team (it levels off at P(complete))"),
                      ("reliability_vs_team", "P(complete) and samples against team size, with and without re-planning")):
        if key in figures:
            L.append(f"- `{Path(figures[key]).name}`: {what}.")
    L.append("")
    return L


# ----------------------------------------------------------------------------
# Figures
# ----------------------------------------------------------------------------
def plot_completion_cdf(teams: dict, path, title: str = "") -> Path:
    """Empirical CDF of the completion time per team [h]; each curve ends at its P(complete).

    ``teams``: team size -> TeamReliability.
    """
    fig = new_figure()
    ax = fig.add_subplot(1, 1, 1)
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    sizes = sorted(teams)
    for k, r in enumerate(sizes):
        t = teams[r]
        x = t.completion_times / HOUR
        if x.size == 0:
            continue
        y = np.arange(1, x.size + 1) / t.n
        ax.step(np.concatenate([[x[0]], x]), np.concatenate([[0.0], y]), where="post",
                color=cmap(k / max(len(sizes) - 1, 1)), label=f"r = {r}")
    if sizes and teams[sizes[0]].deadline > 0:
        ax.axvline(teams[sizes[0]].deadline / HOUR, color="k", ls=":", lw=1, label="deadline")
    ax.set_xlabel("mission completion time [h]")
    ax.set_ylabel("P(complete by t)")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(title or "Completion time under failures (curves level off at P(complete))", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    return Path(path)


def plot_reliability_vs_team(teams: dict, path, title: str = "") -> Path:
    """P(complete) (left) and samples taken, total and by the deadline (right), against team size."""
    fig = new_figure(10.0, 4.5)
    sizes = sorted(teams)
    t = [teams[r] for r in sizes]
    ax = fig.add_subplot(1, 2, 1)
    ax.errorbar(sizes, [x.p_complete for x in t], yerr=[2 * x.p_complete_se for x in t], marker="o", capsize=2,
                label="re-planning")
    ax.plot(sizes, [x.nr_p_complete for x in t], "s--", label="no re-planning")
    if t and t[0].deadline > 0:
        ax.plot(sizes, [x.p_by_deadline for x in t], "^:", label="by the deadline (re-planning)")
    ax.set_xlabel("team size r")
    ax.set_ylabel("P(mission completes)")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax = fig.add_subplot(1, 2, 2)
    ax.errorbar(sizes, [x.samples_mean for x in t], yerr=[2 * x.samples_se for x in t], marker="o", capsize=2,
                label="taken, re-planning")
    ax.plot(sizes, [x.nr_samples_mean for x in t], "s--", label="taken, no re-planning")
    if t and t[0].deadline > 0:
        ax.plot(sizes, [x.samples_by_deadline_mean for x in t], "^:", label="by the deadline")
    if t:
        ax.axhline(t[0].samples_required, color="k", lw=0.8, ls=":")
    ax.set_xlabel("team size r")
    ax.set_ylabel("samples per mission")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(title or "Failures: completion probability and samples (error bars ± 2 SE)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    return Path(path)


def write_reliability_figures(result, out) -> dict:
    """The failure figures of a run (nothing when the mission has no failures): name -> path."""
    teams = {r: tr.reliability for r, tr in result.teams.items() if tr.reliability is not None}
    if not teams:
        return {}
    out = Path(out)
    return {"completion_cdf": plot_completion_cdf(teams, out / "completion_cdf.png"),
            "reliability_vs_team": plot_reliability_vs_team(teams, out / "reliability_vs_team.png")}
