"""Sensitivity of the optimal team (thesis §4.3, Fig. 4.7) and a global sensitivity study.

One at a time (:func:`one_at_a_time`)
    The thesis's Fig. 4.7: the whole tradespace is re-optimised with one
    mission parameter changed by each step (default -25, -10, +10, +25 %),
    for the mass budget, the slope standard deviation and the two bump
    parameters.  Each variant warm-starts from the nominal optimum of every
    team size as well as from the seeded starts.

Global (:func:`global_sensitivity`)
    Variance-based Sobol indices of two outputs, the optimal CESLV [m/s] and
    the optimal team size [robots], to every terrain and soil parameter, each
    drawn independently and uniformly within ±``spread`` of its nominal value
    (±2° absolute for the zero mean slope).  The estimator is Saltelli et al.
    (2010) as implemented by :func:`scipy.stats.sobol_indices`: N·(d + 2)
    parameter sets for d parameters.  For each set the design of every team
    size in a window around the nominal optimum is re-optimised by SLSQP from
    that team's nominal optimum (a local continuation, not a fresh multistart:
    it follows the nominal design family), and the outputs are the best team
    and its CESLV.  Confidence intervals come from a seeded percentile
    bootstrap over the N base samples.

Both studies write every finished piece to ``cache_dir`` as it finishes; a
rerun with the same inputs and the same ``cache_dir`` reuses it, so an
interrupted run loses nothing already finished.

References
----------
.. [1] Saltelli, A. et al. (2010), Variance based sensitivity analysis of model
   output. Design and estimator for the total sensitivity index, Computer
   Physics Communications 181(2), 259-270.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rovsim.optimize import design as ds
from rovsim.io.mission import MissionError
from rovsim.optimize.tradespace import Tradespace, load_tradespace, run_tradespace
from rovsim.runtime.seeds import bootstrap_seed, sobol_sample_rng

__all__ = [
    "PARAMETERS",
    "FIG_4_7_PARAMS",
    "FIG_4_7_STEPS",
    "GLOBAL_PARAMS",
    "resolve_param",
    "perturb",
    "Variant",
    "OATStudy",
    "one_at_a_time",
    "GlobalSensitivity",
    "global_sensitivity",
]

#: Short names accepted by ``--param`` -> mission key (``section.field``).
PARAMETERS = {
    "mass_budget": "budget.mass_budget",
    "slope_mean": "terrain.slope_mean",
    "slope_sigma": "terrain.slope_sigma",
    "bump_s": "terrain.bump_s",
    "bump_L": "terrain.bump_L",
    "ditch_s": "terrain.ditch_s",
    "ditch_L": "terrain.ditch_L",
    "cohesion": "soil.cohesion",
    "friction_angle": "soil.friction_angle",
    "k_c": "soil.k_c",
    "k_phi": "soil.k_phi",
    "n": "soil.n",
    "shear_modulus_K": "soil.shear_modulus_K",
    "unit_weight": "soil.unit_weight",
    "bearing_Nc": "soil.bearing_Nc",
    "bearing_Ngamma": "soil.bearing_Ngamma",
    "k_slope": "delays.k_slope",
    "t_star_bump": "delays.t_star_bump",
    "t_star_ditch": "delays.t_star_ditch",
}
FIG_4_7_PARAMS = ("mass_budget", "slope_sigma", "bump_L", "bump_s")
FIG_4_7_STEPS = (-25.0, -10.0, 10.0, 25.0)
#: Every terrain and soil parameter (the global study's default).
GLOBAL_PARAMS = tuple(k for k in PARAMETERS if PARAMETERS[k].split(".")[0] in ("terrain", "soil"))
#: Absolute half-widths [SI] for parameters whose nominal value may be zero.
ABSOLUTE_SPREAD = {"terrain.slope_mean": 2.0 * math.pi / 180.0}


def resolve_param(name: str) -> str:
    """A short name (``slope_sigma``) or a ``section.field`` key -> the mission key."""
    from rovsim.io.mission import FIELD_SPECS

    key = PARAMETERS.get(name, name)
    sec, _, fld = key.partition(".")
    if sec not in FIELD_SPECS or fld not in FIELD_SPECS[sec][1] or FIELD_SPECS[sec][1][fld].kind not in ("q", "num"):
        raise MissionError("--param", [(name, f"not a numeric mission parameter; use one of {', '.join(PARAMETERS)} "
                                              "or SECTION.FIELD (e.g. soil.cohesion)")])
    return key


def _get(mission, key):
    sec, fld = key.split(".")
    return getattr(getattr(mission, sec), fld)


def _check_value(key, value, what):
    from rovsim.io.mission import FIELD_SPECS, check_range

    sec, fld = key.split(".")
    spec = FIELD_SPECS[sec][1][fld]
    if not check_range(spec, float(value)):
        raise MissionError(what, [(key, f"{value:g} (SI) is out of range; must be {spec.allowed()}")])


def perturb(mission, key: str, percent: float):
    """The mission with ``key`` scaled by (1 + percent/100); the new value is range-checked.

    Parameters
    ----------
    mission : Mission
    key : str
        Mission key or short name (:data:`PARAMETERS`).
    percent : float
        Relative change [%].
    """
    key = resolve_param(key)
    nominal = _get(mission, key)
    if nominal == 0:
        raise MissionError("--steps", [(key, "is 0 in this mission, so a percentage change leaves it at 0")])
    value = nominal * (1.0 + percent / 100.0)
    _check_value(key, value, f"{key} {percent:+g} %")
    return mission.replace(**{key: value})


def _hash(obj) -> str:
    from rovsim.io.jsonout import dumps

    return hashlib.sha256(dumps(obj, sort_keys=True).encode()).hexdigest()[:16]


def _bar(progress, desc):
    if progress is True:
        from rovsim.runtime.progress import progress_bar

        return progress_bar(0, desc=desc, unit="start"), True
    return (None if progress is False else progress), False


# ----------------------------------------------------------------------------
# One at a time (Fig. 4.7)
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Variant:
    """One changed-parameter tradespace.  ``step`` [%], ``value`` and ``nominal`` in SI."""

    param: str
    key: str
    step: float
    value: float
    nominal: float
    tradespace: Tradespace = field(repr=False)


@dataclass(frozen=True)
class OATStudy:
    """The Fig. 4.7 study: the nominal tradespace and one per (parameter, step)."""

    baseline: Tradespace = field(repr=False)
    variants: tuple
    params: tuple
    steps: tuple

    def variants_of(self, param) -> list:
        return [v for v in self.variants if v.param == param]

    def rows(self) -> list:
        """One row per variant (plus the nominal): best team, its CESLV and the change from nominal."""
        b = self.baseline
        out = [{"param": "nominal", "key": "", "step_percent": 0.0, "value_si": "", "best_team": b.best_team,
                "best_ceslv_m_s": None if b.best is None else b.best.ceslv, "team_shift": 0, "ceslv_change_percent": 0.0,
                "ceslv_at_nominal_best_m_s": None if b.best is None else b.best.ceslv}]
        for v in self.variants:
            t = v.tradespace
            at_nom = t.teams.get(b.best_team) if b.best_team is not None else None
            out.append({
                "param": v.param, "key": v.key, "step_percent": v.step, "value_si": v.value,
                "best_team": t.best_team, "best_ceslv_m_s": None if t.best is None else t.best.ceslv,
                "team_shift": None if (t.best is None or b.best is None) else t.best.team - b.best.team,
                "ceslv_change_percent": None if (t.best is None or b.best is None) else 100.0 * (t.best.ceslv / b.best.ceslv - 1.0),
                "ceslv_at_nominal_best_m_s": None if (at_nom is None or not at_nom.feasible) else at_nom.ceslv,
            })
        return out

    def to_dict(self) -> dict:
        def curve(ts):
            return [{"team": r, "feasible": t.feasible, "ceslv_m_s": t.ceslv, "blocking": list(t.blocking)} for r, t in ts.teams.items()]

        return {
            "schema": "rovsim.sensitivity_oat/1",
            "params": list(self.params),
            "steps_percent": list(self.steps),
            "summary": self.rows(),
            "nominal": curve(self.baseline),
            "variants": [{"param": v.param, "key": v.key, "step_percent": v.step, "value_si": v.value, "nominal_si": v.nominal,
                          "best_team": v.tradespace.best_team, "tradespace": curve(v.tradespace)} for v in self.variants],
        }

    def write(self, out_dir) -> dict:
        """``sensitivity_oat.json`` and ``sensitivity_oat.csv`` in ``out_dir``."""
        return _write_table(out_dir, "sensitivity_oat", self.to_dict(), self.rows())


def _write_table(out_dir, stem, doc, rows) -> dict:
    import csv

    from rovsim.io.jsonout import dumps

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    pj, pc = out / f"{stem}.json", out / f"{stem}.csv"
    pj.write_text(dumps(doc, indent=2) + "\n", encoding="utf-8")
    with open(pc, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if v is None else (repr(v) if isinstance(v, float) else v)) for k, v in row.items()})
    return {"json": pj, "csv": pc}


def cached_tradespace(mission, teams, starts, seed, cache, bar, warm=None):
    """run_tradespace, or its copy in ``cache`` (a directory) when it was written for the same inputs."""
    if cache is not None:
        cache = Path(cache)
        f = cache / "tradespace.json"
        if f.exists():
            try:
                ts = load_tradespace(f, mission)
                if sorted(ts.teams) == sorted(teams) and ts.starts == starts and ts.seed == seed:
                    return ts
            except MissionError:
                pass
    ts = run_tradespace(mission, teams, starts=starts, seed=seed, progress=bar, strategy_b=False, warm_starts=warm)
    if cache is not None:
        ts.write(cache)
    return ts


def one_at_a_time(mission, params=FIG_4_7_PARAMS, steps=FIG_4_7_STEPS, *, teams=None, starts: int = 16, seed=0,
                  progress=True, cache_dir=None, baseline: Tradespace | None = None) -> OATStudy:
    """The Fig. 4.7 study: re-optimise the tradespace with each parameter changed by each step.

    Parameters
    ----------
    mission : Mission
    params : sequence of str
        Short names (:data:`PARAMETERS`) or ``section.field`` keys.
    steps : sequence of float
        Relative changes [%].
    teams : iterable of int, optional
        Default ``mission.budget.team_sizes``.
    starts, seed
        As in :func:`rovsim.optimize.tradespace.run_tradespace`.
    progress : bool or tqdm-like
    cache_dir : path, optional
        Each finished tradespace is written to ``cache_dir/<param>_<step>/`` and reused by a rerun.
    baseline : Tradespace, optional
        The nominal tradespace, if already computed.
    """
    keys = [resolve_param(p) for p in params]
    steps = tuple(float(s) for s in steps)
    variants_m = [(p, k, s, perturb(mission, k, s)) for p, k in zip(params, keys) for s in steps]  # checks all first
    teams = tuple(mission.budget.team_sizes if teams is None else teams)
    bar, own = _bar(progress, "sensitivity")
    cache = None if cache_dir is None else Path(cache_dir)
    try:
        if baseline is None:
            baseline = cached_tradespace(mission, teams, starts, seed, None if cache is None else cache / "nominal", bar)
        warm = {r: [t.design] for r, t in baseline.teams.items() if t.feasible}
        out = []
        for p, k, s, m in variants_m:
            sub = None if cache is None else cache / f"{p}_{s:+g}"
            ts = cached_tradespace(m, teams, starts, seed, sub, bar, warm)
            out.append(Variant(p, k, s, _get(m, k), _get(mission, k), ts))
    finally:
        if own and bar is not None:
            bar.close()
    return OATStudy(baseline, tuple(out), tuple(params), steps)


# ----------------------------------------------------------------------------
# Global sensitivity (Sobol indices, Saltelli 2010)
# ----------------------------------------------------------------------------
OUTPUTS = ("optimal CESLV [m/s]", "optimal team size [robots]")


@dataclass(frozen=True)
class GlobalSensitivity:
    """Sobol indices of the optimal CESLV and the optimal team size.

    Attributes
    ----------
    params : tuple of str
        Mission keys, in column order.
    outputs : tuple of str
    n : int
        Base sample size N; N·(d + 2) parameter sets were optimised.
    spread : float
        Relative half-width of the uniform ranges.
    ranges : tuple of (low, high)
        SI ranges actually used.
    first_order, total_order : ndarray (2, d)
    first_order_ci, total_order_ci : tuple of ndarray (2, d) or None
        (low, high) 95 % percentile-bootstrap intervals.
    samples : ndarray (N(d+2), d)
        Every parameter set, SI.
    values : ndarray (N(d+2), 2)
        The two outputs for every set (0 where no team was feasible).
    n_infeasible : int
        Sets with no feasible team.
    teams : tuple
        Team sizes optimised for every set.
    method : str
    """

    params: tuple
    outputs: tuple
    n: int
    spread: float
    ranges: tuple
    first_order: np.ndarray
    total_order: np.ndarray
    first_order_ci: tuple | None
    total_order_ci: tuple | None
    samples: np.ndarray = field(repr=False)
    values: np.ndarray = field(repr=False)
    n_infeasible: int
    teams: tuple
    method: str

    def rows(self) -> list:
        out = []
        for j, p in enumerate(self.params):
            row = {"param": p, "low_si": self.ranges[j][0], "high_si": self.ranges[j][1]}
            for k, name in enumerate(("ceslv", "team")):
                row[f"S1_{name}"] = float(self.first_order[k, j])
                row[f"ST_{name}"] = float(self.total_order[k, j])
                if self.first_order_ci is not None:
                    row[f"S1_{name}_low"], row[f"S1_{name}_high"] = float(self.first_order_ci[0][k, j]), float(self.first_order_ci[1][k, j])
                    row[f"ST_{name}_low"], row[f"ST_{name}_high"] = float(self.total_order_ci[0][k, j]), float(self.total_order_ci[1][k, j])
            out.append(row)
        return out

    def to_dict(self) -> dict:
        return {
            "schema": "rovsim.sensitivity_global/1",
            "method": self.method,
            "params": list(self.params),
            "outputs": list(self.outputs),
            "n_base": self.n,
            "n_sets": int(self.samples.shape[0]),
            "spread": self.spread,
            "ranges_si": [list(r) for r in self.ranges],
            "teams": list(self.teams),
            "n_infeasible": self.n_infeasible,
            "indices": self.rows(),
            "output_mean": self.values.mean(axis=0).tolist(),
            "output_std": self.values.std(axis=0).tolist(),
            "samples": self.samples.tolist(),
            "values": self.values.tolist(),
        }

    def write(self, out_dir) -> dict:
        """``sensitivity_global.json`` and ``sensitivity_global.csv`` in ``out_dir``."""
        return _write_table(out_dir, "sensitivity_global", self.to_dict(), self.rows())


def _set_optima(mission, keys, values, teams, warm, bar, cache, max_active=None):
    """Best (CESLV, team) for every parameter set (rows of ``values``), warm-started per team from ``warm``.

    Sets are processed in chunks, one engine group per chunk; a finished chunk
    is written to ``cache`` (if given) and reused on a rerun.
    """
    from rovsim.optimize import lockstep

    def _covering(m, ks, row, sp):  # [model] max_covering on the scenario's own terrain, or None
        from rovsim.optimize.connectivity import covering_constraint

        if m.model.max_covering is None:
            return None
        return covering_constraint(m.replace(**{k: float(v) for k, v in zip(ks, row)}), sp)

    n_sets = len(values)
    space = ds.DEFAULT_SPACE
    warm_u = {r: space.from_design_array(warm[r].to_array()) for r in teams}
    per = max(1, lockstep.MAX_ACTIVE // max(1, len(teams)))
    chunks = [list(range(i, min(i + per, n_sets))) for i in range(0, n_sets, per)]
    out = np.zeros((n_sets, 2))
    infeasible = np.zeros(n_sets, dtype=bool)
    evaluator = ds.RoundEvaluator(mission, space, scenarios={k: values[:, j] for j, k in enumerate(keys)})
    engine = lockstep.Engine(evaluator, max_active=max_active or lockstep.MAX_ACTIVE,
                             on_task_done=(bar.update if bar is not None else None))
    todo = {}
    base = {"mission": mission.to_dict(), "keys": list(keys), "teams": list(teams),
            "warm": {str(r): warm[r].to_dict() for r in teams}, "requests": ds.WARM_REQUESTS}
    for c, idx in enumerate(chunks):
        tag = _hash({**base, "values": values[idx].tolist()})
        f = None if cache is None else Path(cache) / f"chunk_{c:05d}_{tag}.json"
        if f is not None and f.exists():
            data = json.loads(f.read_text())
            out[idx] = np.array(data["values"])
            infeasible[idx] = np.array(data["infeasible"], bool)
            continue
        jobs = [_job for s in idx for _job in (ds.DesignJob(r, warm_u[r], f"nominal r={r}", scenario=s, budget=ds.MAX_REQUESTS,
                                                            covering=_covering(mission, keys, values[s], space))
                                               for r in teams)]
        todo[c] = (idx, jobs, f)
        engine.add_group(c, [lambda request, j=j: ds.solve_start(j, request) for j in jobs])
    if bar is not None and hasattr(bar, "total"):
        bar.total = (bar.total or 0) + sum(len(v[1]) for v in todo.values())
        if hasattr(bar, "refresh"):
            bar.refresh()

    def done(c, results):
        idx, jobs, f = todo.pop(c)
        k = 0
        for s in idx:
            m_s = mission.replace(**{key: float(values[s, j]) for j, key in enumerate(keys)})
            best = None
            for r in teams:
                res = results[k]
                k += 1
                td = ds.team_design(m_s, r, [res], space, "ceslv")
                if td.feasible and (best is None or td.ceslv > best[0]):
                    best = (td.ceslv, r)
            out[s] = best if best is not None else (0.0, 0.0)
            infeasible[s] = best is None
        if f is not None:
            f.parent.mkdir(parents=True, exist_ok=True)
            f.write_text(json.dumps({"values": out[idx].tolist(), "infeasible": infeasible[idx].tolist()}))

    engine.run(done)
    return out, infeasible


def global_sensitivity(mission, params=GLOBAL_PARAMS, *, spread: float = 0.25, n: int = 64, teams=None,
                       baseline: Tradespace | None = None, window: int = 3, starts: int = 16, seed=0,
                       progress=True, cache_dir=None, n_resamples: int = 500) -> GlobalSensitivity:
    """Sobol indices (Saltelli 2010) of the optimal CESLV and team size to terrain and soil parameters.

    Parameters
    ----------
    mission : Mission
    params : sequence of str
        Short names or mission keys; default :data:`GLOBAL_PARAMS`.
    spread : float
        Each parameter is uniform in nominal x [1 - spread, 1 + spread]
        (a zero nominal uses :data:`ABSOLUTE_SPREAD`).
    n : int
        Base sample size N (a power of 2); N·(d + 2) sets are optimised.
    teams : iterable of int, optional
        Team sizes; default: the nominal best ± ``window`` (feasible ones).
    baseline : Tradespace, optional
        Nominal tradespace (else run with ``starts``/``seed``); its optimum
        for each team size is the warm start of every set.
    seed : int
        Seeds the Saltelli sampling and the bootstrap.
    cache_dir : path, optional
        Finished chunks of sets are written there and reused by a rerun.
    n_resamples : int
        Bootstrap resamples for the 95 % intervals (0: none).
    """
    from scipy import stats

    if n < 2 or (n & (n - 1)):
        raise MissionError("--global-samples", [(str(n), "must be a power of 2 >= 2 (Saltelli sampling)")])
    if not 0.0 < spread < 1.0:
        raise MissionError("--global-spread", [(str(spread), "must be a fraction in (0, 1), e.g. 0.25")])
    keys = [resolve_param(p) for p in params]
    if len(set(keys)) != len(keys) or not keys:
        raise MissionError("--global-params", [(",".join(params), "need distinct parameters")])
    ranges = []
    for k in keys:
        x0 = _get(mission, k)
        half = abs(x0) * spread if x0 != 0 else ABSOLUTE_SPREAD.get(k)
        if half is None:
            raise MissionError("--global-params", [(k, "is 0 in this mission; no relative range")])
        lo, hi = x0 - half, x0 + half
        for v in (lo, hi):
            _check_value(k, v, f"{k} range")
        ranges.append((float(lo), float(hi)))
    bar, own = _bar(progress, "global sensitivity")
    try:
        if baseline is None:
            baseline = run_tradespace(mission, teams, starts=starts, seed=seed, progress=bar, strategy_b=False)
        if baseline.best is None:
            raise ds.InfeasibleError("the nominal mission has no feasible team size; no global sensitivity")
        if teams is None:
            b = baseline.best_team
            teams = [r for r in range(b - window, b + window + 1) if r in baseline.teams and baseline.teams[r].feasible]
        teams = tuple(sorted(teams))
        missing = [r for r in teams if r not in baseline.teams or not baseline.teams[r].feasible]
        if missing:
            raise MissionError("global_sensitivity", [("teams", f"{missing} have no feasible nominal design to start from")])
        warm = {r: baseline.teams[r].design for r in teams}
        dists = [stats.uniform(loc=lo, scale=hi - lo) for lo, hi in ranges]

        recorded = []

        def record(x):
            recorded.append(np.array(x, copy=True))
            return np.zeros((2, x.shape[1]))

        stats.sobol_indices(func=record, n=n, dists=dists, rng=sobol_sample_rng(seed))
        samples = np.concatenate([x.T for x in recorded], axis=0)  # A, B, AB columns -> rows
        vals, infeasible = _set_optima(mission, keys, samples, teams, warm, bar, cache_dir)
        sizes = [x.shape[1] for x in recorded]
        parts = np.split(vals, np.cumsum(sizes)[:-1])
        it = iter(zip(recorded, parts))

        def lookup(x):
            rec, v = next(it)
            if not np.array_equal(rec, x):  # the same seed must give the same samples
                raise RuntimeError("scipy.stats.sobol_indices drew different samples on the second pass")
            return v.T.copy()  # sobol_indices centres its inputs in place

        res = stats.sobol_indices(func=lookup, n=n, dists=dists, rng=sobol_sample_rng(seed))
        f_A, f_B = parts[0].T, parts[1].T
        d = len(keys)
        f_AB = np.moveaxis(parts[2].T.reshape((-1, n, d)), -1, 0)  # as sobol_indices reshapes AB
        full = stats.sobol_indices(func={"f_A": f_A, "f_B": f_B, "f_AB": f_AB}, n=n)
        if not (np.allclose(full.first_order, res.first_order) and np.allclose(full.total_order, res.total_order)):
            raise RuntimeError("could not reproduce scipy's Sobol indices from the stored outputs")
        ci1 = ci2 = None
        if n_resamples:
            rng = np.random.default_rng(bootstrap_seed(seed))
            b1, b2 = [], []
            for _ in range(n_resamples):
                i = rng.integers(0, n, n)
                r_ = stats.sobol_indices(func={"f_A": f_A[:, i], "f_B": f_B[:, i], "f_AB": f_AB[..., i]}, n=n)
                b1.append(np.atleast_2d(r_.first_order))
                b2.append(np.atleast_2d(r_.total_order))
            b1, b2 = np.array(b1), np.array(b2)
            ci1 = (np.percentile(b1, 2.5, axis=0), np.percentile(b1, 97.5, axis=0))
            ci2 = (np.percentile(b2, 2.5, axis=0), np.percentile(b2, 97.5, axis=0))
    finally:
        if own and bar is not None:
            bar.close()
    return GlobalSensitivity(
        params=tuple(keys), outputs=OUTPUTS, n=n, spread=spread, ranges=tuple(ranges),
        first_order=np.atleast_2d(res.first_order), total_order=np.atleast_2d(res.total_order),
        first_order_ci=ci1, total_order_ci=ci2, samples=samples, values=vals, n_infeasible=int(infeasible.sum()),
        teams=teams, method="Sobol indices, Saltelli (2010) estimator (scipy.stats.sobol_indices); "
                            "uniform independent inputs; 95 % percentile bootstrap over base samples",
    )
