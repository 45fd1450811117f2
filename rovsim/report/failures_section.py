"""What failures do to a team: completion probability, completion-time distributions, samples by a deadline.

:func:`team_reliability` summarises one team's :func:`rovsim.sim.mission.failures.failure_replicate`
records; :func:`best_teams` picks the best team size under each objective;
:func:`reliability_section` and :func:`write_reliability_figures` add them
to ``rovsim run``'s ``summary.md`` and figures when the mission has a
``[reliability]`` section with non-zero rates.

Honest numbers: an incomplete mission has no completion time.  Completion
times are summarised over the completed replicates only (and said to be);
the empirical CDF of the completion time levels off at P(complete), not at 1.

Units: times [s] inside, hours in the tables and figures.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rovsim.report.figure import new_figure

__all__ = ["TeamReliability", "OBJECTIVES", "team_reliability", "best_teams", "most_reliable_team", "wilson_interval",
           "run_reliability_dict",
           "reliability_section", "write_reliability_figures", "plot_completion_cdf", "plot_reliability_vs_team"]

HOUR = 3600.0  #: [s]

#: Objectives of :func:`best_teams`: key -> (description, higher is better).
OBJECTIVES = {
    "time_completed": ("lowest mean completion time among completed missions", False),
    "p_complete": ("highest P(mission completes)", True),
    "p_complete_by_deadline": ("highest P(complete by the deadline)", True),
    "samples_by_deadline": ("most samples expected by the deadline", True),
}


def _prop(k: int, n: int) -> tuple:
    """Proportion k/n and its binomial standard error sqrt(p(1-p)/n)."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    return p, math.sqrt(p * (1.0 - p) / n)


def wilson_interval(k: int, n: int, z: float = 1.959963984540054) -> tuple:
    """Wilson score interval (low, high) of a binomial proportion k/n [-]; z = 1.96 is 95 %.

    Unlike p ± z·SE it stays inside [0, 1] and is not empty at k = 0 or k = n.
    """
    if n <= 0:
        return math.nan, math.nan
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2.0 * n)) / den
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / den
    return max(0.0, mid - half), min(1.0, mid + half)


def _mean(x) -> tuple:
    x = np.asarray(x, float)
    if x.size == 0:
        return math.nan, math.nan
    return float(x.mean()), (float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else math.nan)


@dataclass(frozen=True)
class TeamReliability:
    """One team's outcomes under failures (re-planning as simulated, and the no-replanning baseline).

    Attributes
    ----------
    n : int
        Replicates.
    replanning : bool
        Whether the simulated policy re-plans (the baseline is always the robots' own routes).
    p_complete, p_complete_se : float
        P(every sample taken) and its standard error [-].
    nr_p_complete, nr_p_complete_se : float
        The same without re-planning.
    time_mean, time_se, time_p5, time_p50, time_p95 : float
        Completion time over the completed replicates [s] (NaN if none completed).
    samples_required : int
    samples_mean, samples_se : float
        Samples taken per mission (all replicates) [-].
    nr_samples_mean : float
        Without re-planning [-].
    deadline : float
        The mission's deadline [s] (0: none; the by-deadline fields are then NaN).
    p_by_deadline, p_by_deadline_se : float
        P(complete by the deadline) [-].
    samples_by_deadline_mean, samples_by_deadline_se : float
        Samples taken by the deadline [-].
    nr_p_by_deadline, nr_samples_by_deadline_mean : float
        The same without re-planning.
    failed_mean : float
        Robots lost per mission (failed, immobilised or stuck) [-].
    causes : dict
        Cause -> robots lost per mission, summed over replicates / n [-].
    partial_mean : float
        Robots slowed to half speed per mission [-].
    replans_mean : float
        Re-planning events per mission [-].
    incomplete_end_mean : float
        When the last robot stopped, over the incomplete replicates [s] (NaN if none).
    completion_times : ndarray
        Sorted completion times of the completed replicates [s] (for the CDF).
    """

    n: int
    replanning: bool
    p_complete: float
    p_complete_se: float
    nr_p_complete: float
    nr_p_complete_se: float
    time_mean: float
    time_se: float
    time_p5: float
    time_p50: float
    time_p95: float
    samples_required: int
    samples_mean: float
    samples_se: float
    nr_samples_mean: float
    deadline: float
    p_by_deadline: float
    p_by_deadline_se: float
    samples_by_deadline_mean: float
    samples_by_deadline_se: float
    nr_p_by_deadline: float
    nr_samples_by_deadline_mean: float
    failed_mean: float
    causes: dict
    partial_mean: float
    replans_mean: float
    incomplete_end_mean: float
    completion_times: np.ndarray = field(repr=False, default=None)

    def objective(self, key: str) -> tuple:
        """(value, standard error) of objective ``key`` (:data:`OBJECTIVES`)."""
        return {"time_completed": (self.time_mean, self.time_se), "p_complete": (self.p_complete, self.p_complete_se),
                "p_complete_by_deadline": (self.p_by_deadline, self.p_by_deadline_se),
                "samples_by_deadline": (self.samples_by_deadline_mean, self.samples_by_deadline_se)}[key]

    def p_complete_ci95(self) -> tuple:
        """95 % Wilson score interval of P(complete) [-] ((NaN, NaN) without replicates)."""
        return wilson_interval(round(self.p_complete * self.n) if self.n else 0, self.n)

    def to_dict(self) -> dict:
        """The ``simulation.reliability`` block of a team in ``run.json``.

        Besides the fields: ``p_complete_ci95`` and ``p_by_deadline_ci95`` ([low, high], Wilson; the
        latter None without a deadline) and
        ``completion_times_s`` (the sorted completion times of the completed
        replicates [s], from which the explorer draws the CDF).
        """
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "completion_times"}
        d["causes"] = dict(self.causes)
        d["p_complete_ci95"] = list(self.p_complete_ci95())
        d["p_by_deadline_ci95"] = (list(wilson_interval(round(self.p_by_deadline * self.n), self.n))
                                   if math.isfinite(self.p_by_deadline) else None)
        t = self.completion_times
        d["completion_times_s"] = [] if t is None else [float(x) for x in t]
        d["units"] = "times in s; probabilities and counts dimensionless; time_* over completed replicates only"
        return d


def team_reliability(records, rel) -> TeamReliability:
    """Summarise :func:`rovsim.sim.mission.failures.failure_replicate` records of one team; ``rel`` is the mission's Reliability."""
    from rovsim.sim.mission.failures import CAUSES

    recs = list(records)
    n = len(recs)
    col = lambda k: np.array([r[k] for r in recs], float)
    done = col("complete") > 0
    t = np.sort(col("completion_time_s")[done])
    p, pse = _prop(int(done.sum()), n)
    q, qse = _prop(int((col("nr_complete") > 0).sum()), n)
    sm, sse = _mean(col("samples_taken"))
    dl = float(rel.deadline)
    if dl > 0:
        pb, pbse = _prop(int((col("complete_by_deadline") > 0).sum()), n)
        sb, sbse = _mean(col("samples_by_deadline"))
        nb = float((col("nr_complete_by_deadline") > 0).mean())
        nsb = float(col("nr_samples_by_deadline").mean())
    else:
        pb = pbse = sb = sbse = nb = nsb = math.nan
    pct = np.percentile(t, [5.0, 50.0, 95.0]) if t.size else [math.nan] * 3
    tm, tse = _mean(t)
    end = col("end_time_s")[~done]
    return TeamReliability(
        n=n, replanning=bool(rel.replanning), p_complete=p, p_complete_se=pse, nr_p_complete=q, nr_p_complete_se=qse,
        time_mean=tm, time_se=tse, time_p5=float(pct[0]), time_p50=float(pct[1]), time_p95=float(pct[2]),
        samples_required=int(recs[0]["samples_required"]) if recs else 0, samples_mean=sm, samples_se=sse,
        nr_samples_mean=float(col("nr_samples_taken").mean()) if n else math.nan, deadline=dl, p_by_deadline=pb,
        p_by_deadline_se=pbse, samples_by_deadline_mean=sb, samples_by_deadline_se=sbse, nr_p_by_deadline=nb,
        nr_samples_by_deadline_mean=nsb, failed_mean=float(col("n_failed").mean()) if n else math.nan,
        causes={c: float(col(f"n_{c}").mean()) for c in CAUSES if c != "none"},
        partial_mean=float(col("n_partial").mean()) if n else math.nan,
        replans_mean=float(col("replans").mean()) if n else math.nan,
        incomplete_end_mean=float(end.mean()) if end.size else math.nan, completion_times=t)


def best_teams(results) -> dict:
    """Best team size under each objective of :data:`OBJECTIVES`: key -> dict(team, value, se, runner_up, ...).

    ``results``: team size -> :class:`rovsim.study.run.TeamResult` (with ``reliability``) or -> TeamReliability.
    Objectives whose value is NaN for every team (no deadline, nothing completed) map to None.
    """
    rel = {r: (v.reliability if hasattr(v, "reliability") else v) for r, v in results.items()}
    out = {}
    for key, (_, higher) in OBJECTIVES.items():
        vals = {r: rel[r].objective(key) for r in rel if math.isfinite(rel[r].objective(key)[0])}
        if not vals:
            out[key] = None
            continue
        ranked = sorted(vals, key=lambda r: ((-1 if higher else 1) * vals[r][0], r))
        best = ranked[0]
        entry = {"team": best, "value": vals[best][0], "se": vals[best][1], "runner_up": None,
                 "all_equal": len({vals[r][0] for r in vals}) == 1,
                 "tied_with": [r for r in ranked[1:] if vals[r][0] == vals[best][0]]}
        if len(ranked) > 1:
            r2 = ranked[1]
            d = vals[best][0] - vals[r2][0]
            se = math.hypot(vals[best][1], vals[r2][1]) if all(math.isfinite(v[1]) for v in (vals[best], vals[r2])) else math.nan
            entry.update(runner_up=r2, runner_up_value=vals[r2][0], difference=d, difference_se=se,
                         significant=bool(math.isfinite(se) and se > 0 and abs(d) > 1.96 * se))
        out[key] = entry
    return out


def run_reliability_dict(results) -> dict | None:
    """The top-level ``reliability`` block of ``run.json`` (None without failures).

    ``{"objectives": {key: description}, "higher_is_better": {key: bool}, "best_teams": best_teams(...),
    "deadline_s"}``; ``results``: team size -> TeamResult.
    """
    teams = {r: v for r, v in results.items() if getattr(v, "reliability", None) is not None}
    if not teams:
        return None
    best = best_teams(teams)
    return {"objectives": {k: d for k, (d, _) in OBJECTIVES.items()},
            "higher_is_better": {k: h for k, (_, h) in OBJECTIVES.items()},
            "best_teams": {k: (None if b is None else {kk: (int(v) if kk in ("team", "runner_up") and v is not None else v)
                                                      for kk, v in b.items()}) for k, b in best.items()},
            "deadline_s": float(next(iter(teams.values())).reliability.deadline)}


def most_reliable_team(results) -> int:
    """The run's headline team with failures: highest P(complete by the deadline), or P(complete) without one;
    ties broken by the lower mean completion time among completed missions, then the smaller team."""
    def key(r):
        rel = results[r].reliability
        p = rel.p_by_deadline if rel.deadline > 0 else rel.p_complete
        t = rel.time_mean if math.isfinite(rel.time_mean) else math.inf
        return (-p, t, r)

    return min(results, key=key)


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
