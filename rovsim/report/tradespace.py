"""Figures of the tradespace and sensitivity studies, like the thesis's Figs. 4.4-4.7.

Every function draws on a :class:`matplotlib.figure.Figure` with the Agg
canvas (no pyplot, no global backend switch), labels its axes with units, adds
a legend and a title, and returns the figure; ``write_*`` functions save PNGs
and return their paths.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rovsim.io.units import DEG

__all__ = [
    "THESIS_POINTS",
    "figure_ceslv",
    "figure_wheel_ratio",
    "figure_obstacles",
    "figure_covering",
    "figure_masses",
    "figure_sensitivity",
    "figure_global",
    "write_tradespace_figures",
    "save",
]

#: CESLV values the thesis states in §4.2: {team size: CESLV [m/s]}.
THESIS_POINTS = {11: 7.95, 12: 7.923}

_MASS_COLORS = {"payload": "#4c72b0", "electronics": "#55a868", "thermal": "#c44e52", "chassis": "#8172b2",
                "wheels": "#ccb974", "motors": "#64b5cd", "power": "#dd8452"}


def _figure(w=6.4, h=4.2, ncols=1, nrows=1):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def save(fig, path) -> Path:
    """Save a figure as PNG (150 dpi)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=150)
    return p


def _feasible(ts):
    r = [k for k in sorted(ts.teams) if ts.teams[k].feasible]
    return r, [ts.teams[k] for k in r]


def _team_axis(ax):
    from matplotlib.ticker import MaxNLocator

    ax.set_xlabel("team size r [robots]")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))


def _mark_infeasible(ax, ts, y=0.0):
    bad = [k for k in sorted(ts.teams) if not ts.teams[k].feasible]
    if bad:
        ax.plot(bad, [y] * len(bad), "x", color="0.4", label="no feasible design")


def figure_ceslv(tradespaces, labels=None, thesis: bool = True, title=None):
    """CESLV against team size (Fig. 4.4); one curve per tradespace, best team marked."""
    tradespaces = list(tradespaces) if isinstance(tradespaces, (list, tuple)) else [tradespaces]
    labels = labels or ["rovsim"] * len(tradespaces)
    fig, ax = _figure()
    ax = ax[0, 0]
    for ts, lab in zip(tradespaces, labels):
        r, t = _feasible(ts)
        line, = ax.plot(r, [x.ceslv for x in t], "o-", ms=4, label=lab)
        if ts.best is not None:
            ax.plot([ts.best.team], [ts.best.ceslv], "*", ms=14, color=line.get_color(),
                    label=f"{lab}: best r = {ts.best.team} ({ts.best.ceslv:.3f} m/s)")
    if thesis:
        ax.plot(list(THESIS_POINTS), list(THESIS_POINTS.values()), "s", color="k", mfc="none", ms=8,
                label="thesis §4.2 (r = 11: 7.95, r = 12: 7.923 m/s)")
    _mark_infeasible(ax, tradespaces[0])
    _team_axis(ax)
    ax.set_ylabel("CESLV [m/s]")
    ax.set_title(title or "Optimal CESLV against team size (cf. thesis Fig. 4.4)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def figure_wheel_ratio(ts, title=None):
    """Wheel diameter over wheelbase d_w/B of the optimum against team size (Fig. 4.5)."""
    fig, ax = _figure()
    ax = ax[0, 0]
    r, t = _feasible(ts)
    ax.plot(r, [x.design.d_w / x.design.B for x in t], "o-", ms=4, label="rovsim optimum d_w/B")
    ax.axvspan(8, 9, color="0.85", label="thesis: trend shift between r = 8 and 9")
    _team_axis(ax)
    ax.set_ylabel("wheel diameter / wheelbase d_w/B [-]")
    ax.set_title(title or "Wheel-size ratio of the optimal design (cf. thesis Fig. 4.5)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def figure_obstacles(ts, title=None):
    """Largest traversable slope, bump and ditch of the optimum against team size (Fig. 4.6)."""
    fig, axes = _figure(6.4, 6.0, nrows=2)
    r, t = _feasible(ts)
    a0, a1 = axes[0, 0], axes[1, 0]
    a0.plot(r, [x.design.theta_up / DEG for x in t], "o-", ms=4, label="uphill θ_up")
    a0.plot(r, [x.design.theta_dn / DEG for x in t], "s-", ms=4, label="downhill θ_dn")
    a0.set_ylabel("largest slope [deg]")
    a0.set_title(title or "Largest traversable obstacles of the optimal design (cf. thesis Fig. 4.6)")
    a1.plot(r, [x.design.h for x in t], "o-", ms=4, label="bump height h")
    a1.plot(r, [x.design.L for x in t], "s-", ms=4, label="ditch length L")
    a1.set_ylabel("largest bump / ditch [m]")
    for a in (a0, a1):
        _team_axis(a)
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    return fig


def figure_covering(ts, title=None):
    """Covering number of the optimum's keep-out discs against team size, with the equal-disc threshold.

    The covering number is :func:`rovsim.model.covering.design_covering` (bumps + ditches), as reported in
    each team's ``evaluation.covering``; free space stops connecting near the threshold (docs/connectivity.md).
    """
    from rovsim.model.covering import EQUAL_DISC_THRESHOLD

    fig, ax = _figure()
    ax = ax[0, 0]
    r, t = _feasible(ts)
    ax.plot(r, [x.evaluation.covering["total"] for x in t], "o-", ms=4, label="rocks + ditches")
    ax.plot(r, [x.evaluation.covering["bump"] for x in t], "s--", ms=3, label="rocks (bumps)")
    ax.plot(r, [x.evaluation.covering["ditch"] for x in t], "^--", ms=3, label="ditches")
    ax.axhline(EQUAL_DISC_THRESHOLD, color="k", lw=0.8, ls=":",
               label=f"equal-disc percolation threshold {EQUAL_DISC_THRESHOLD:.3f}")
    _team_axis(ax)
    ax.set_ylabel("covering number of the keep-out discs η [-]")
    ax.set_title(title or "How much ground the optimal design cannot enter")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def figure_masses(ts, title=None):
    """Subsystem masses of one robot of the optimum, stacked, against team size."""
    from rovsim.model.evaluation import MASS_KEYS

    fig, ax = _figure()
    ax = ax[0, 0]
    r, t = _feasible(ts)
    bottom = np.zeros(len(r))
    for k in MASS_KEYS:
        vals = np.array([x.evaluation.masses[k] for x in t])
        ax.bar(r, vals, bottom=bottom, color=_MASS_COLORS.get(k), label=k)
        bottom += vals
    _team_axis(ax)
    ax.set_ylabel("mass of one robot [kg]")
    ax.set_title(title or "Subsystem masses of the optimal robot against team size")
    ax.legend(fontsize=7, ncols=2)
    ax.grid(alpha=0.3, axis="y")
    return fig


def figure_sensitivity(study, title=None):
    """Fig. 4.7: tradespaces for each parameter change, one panel per parameter."""
    params = list(study.params)
    ncols = min(2, len(params))
    nrows = int(np.ceil(len(params) / ncols))
    fig, axes = _figure(6.4 * ncols / 1.4, 3.6 * nrows, ncols=ncols, nrows=nrows)
    base_r, base_c = study.baseline.ceslv_curve()
    for k, p in enumerate(params):
        ax = axes[k // ncols, k % ncols]
        ax.plot(base_r, base_c, "k-", lw=2, label=f"nominal (best r = {study.baseline.best_team})")
        for v in study.variants_of(p):
            r, c = v.tradespace.ceslv_curve()
            ax.plot(r, c, "o-", ms=3, lw=1, label=f"{v.step:+g} % (best r = {v.tradespace.best_team})")
        _team_axis(ax)
        ax.set_ylabel("CESLV [m/s]")
        ax.set_title(f"{p}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    for k in range(len(params), nrows * ncols):
        axes[k // ncols, k % ncols].set_visible(False)
    fig.suptitle(title or "Tradespaces for changes in mission parameters (cf. thesis Fig. 4.7)")
    return fig


def figure_global(gsa, title=None):
    """Sobol first-order and total indices of each output, with bootstrap intervals."""
    outs = list(gsa.outputs)
    fig, axes = _figure(7.0, 3.2 * len(outs), nrows=len(outs))
    x = np.arange(len(gsa.params))
    for k, name in enumerate(outs):
        ax = axes[k, 0]
        s1, st = gsa.first_order[k], gsa.total_order[k]
        e1 = e2 = None
        if gsa.first_order_ci is not None:
            lo, hi = gsa.first_order_ci[0][k], gsa.first_order_ci[1][k]
            e1 = np.vstack([np.clip(s1 - lo, 0, None), np.clip(hi - s1, 0, None)])
            lo, hi = gsa.total_order_ci[0][k], gsa.total_order_ci[1][k]
            e2 = np.vstack([np.clip(st - lo, 0, None), np.clip(hi - st, 0, None)])
        ax.bar(x - 0.2, s1, 0.4, yerr=e1, capsize=2, label="first order S_i")
        ax.bar(x + 0.2, st, 0.4, yerr=e2, capsize=2, label="total order S_Ti")
        ax.set_xticks(x, list(gsa.params), rotation=45, ha="right", fontsize=7)
        ax.set_ylabel("Sobol index [-]")
        ax.set_xlabel("parameter (uniform ±{:.0f} % around nominal)".format(100 * gsa.spread))
        ax.set_title(f"{name}")
        ax.grid(alpha=0.3, axis="y")
        ax.legend(fontsize=7)
    fig.suptitle(title or f"Global sensitivity (Sobol indices, Saltelli 2010, N = {gsa.n})")
    return fig


def write_tradespace_figures(ts, out_dir, prefix: str = "") -> list:
    """Write the Fig. 4.4/4.5/4.6-like figures and the mass breakdown of a tradespace; returns the paths."""
    out = Path(out_dir)
    if not any(t.feasible for t in ts.teams.values()):
        return []
    figs = {
        "fig_4_4_ceslv.png": figure_ceslv(ts),
        "fig_4_5_wheel_ratio.png": figure_wheel_ratio(ts),
        "fig_4_6_obstacles.png": figure_obstacles(ts),
        "masses.png": figure_masses(ts),
        "covering.png": figure_covering(ts),
    }
    return [save(f, out / f"{prefix}{name}") for name, f in figs.items()]
