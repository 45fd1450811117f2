"""Team-size tradespace: the optimum design for every team size r (thesis §3.3, §4.2).

:func:`run_tradespace` runs strategy (a) of §3.3, a sweep over team sizes with
multistart SLSQP and warm starts between neighbouring sizes
(:func:`rovsim.optimize.design.optimize_teams`), and strategy (b), the most
mass-efficient robot followed by the two nearest integer team sizes
(:func:`rovsim.optimize.design.strategy_b`), and says whether the two agree.

:meth:`Tradespace.write` writes ``tradespace.json`` (schema
``rovsim.tradespace/1``, documented in docs/optimizer.md) and
``tradespace.csv`` (one row per team size, SI units in the column names).
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rovsim.optimize import design as ds
from rovsim.model import evaluation as ev
from rovsim.io.mission import MissionError, parse_team_sizes
from rovsim.model.robot import DESIGN_VARIABLES, RobotDesign
from rovsim.io.units import DEG

__all__ = ["SCHEMA", "Tradespace", "run_tradespace", "load_tradespace", "parse_teams", "CSV_COLUMNS"]

SCHEMA = "rovsim.tradespace/1"

_UNITS = {"B": "m", "d_w": "m", "b_w": "m", "eps": "m", "h_c": "m", "b_c": "m", "theta_up": "rad", "theta_dn": "rad", "h": "m", "L": "m"}

#: Columns of ``tradespace.csv`` (units in the names; angles also in degrees).
CSV_COLUMNS = (
    ["team", "feasible", "ceslv_m_s", "eslv_m_s", "nominal_velocity_m_s", "K_c", "K_m", "covering"]
    + [f"{n}_{_UNITS[n]}" for n in DESIGN_VARIABLES]
    + ["theta_up_deg", "theta_dn_deg", "d_w_over_B"]
    + [f"mass_{k}_kg" for k in ev.MASS_KEYS]
    + ["robot_mass_kg", "team_mass_kg", "drive_power_W", "active_constraints", "blocking", "best_start", "n_evaluations", "message"]
)


def parse_teams(text) -> tuple:
    """Team sizes from ``--teams`` (or ``run_tradespace(teams="1-20")``): the one wrapper of
    :func:`rovsim.io.fields.parse_team_sizes` that turns its error into a :class:`MissionError`.

    Parameters
    ----------
    text : str or sequence of int
        ``"1-20"``, ``"8,11,12"``, ``"1-5,8"`` or a sequence of ints.

    Returns
    -------
    tuple of int
        The team sizes, sorted, each once.

    Raises
    ------
    MissionError
        Naming ``--teams``, the value, and the syntax allowed.
    """
    try:
        return parse_team_sizes(text)
    except (ValueError, TypeError) as exc:
        raise MissionError("--teams", [(str(text), f"{exc}; use team sizes like '1-20' or '8,11,12,16' (integers >= 1)")]) from None


@dataclass(frozen=True)
class Tradespace:
    """The optimum for every team size of a study.

    Attributes
    ----------
    mission : Mission
    teams : dict
        {r: :class:`rovsim.optimize.design.TeamDesign`}, sorted by r.
    starts : int
        Seeded starts per team size.
    seed : int or None
        Seed of the Sobol scrambling (None if a Generator was passed).
    strategy_b : StrategyB or None
        Strategy (b) of §3.3, if it was run.
    elapsed_s : float
        Wall time of the study [s].
    """

    mission: object = field(repr=False)
    teams: dict
    starts: int
    seed: int | None
    strategy_b: ds.StrategyB | None = None
    elapsed_s: float = 0.0

    @property
    def best(self) -> ds.TeamDesign | None:
        """The feasible team with the highest CESLV (the smaller team on a tie), or None."""
        feas = [t for t in self.teams.values() if t.feasible]
        return max(feas, key=lambda t: (t.ceslv, -t.team)) if feas else None

    @property
    def best_team(self) -> int | None:
        b = self.best
        return None if b is None else b.team

    @property
    def n_evaluations(self) -> int:
        n = sum(t.n_evaluations for t in self.teams.values())
        if self.strategy_b is not None:
            n += self.strategy_b.efficient.n_evaluations + sum(t.n_evaluations for t in self.strategy_b.candidates.values())
        return n

    def strategies_agree(self) -> bool | None:
        """Whether strategy (b) picks the same team as the sweep.

        None if (b) was not run, found nothing, or picked a team size the sweep did not cover
        (then the two cannot be compared).
        """
        if self.strategy_b is None or self.strategy_b.best_team is None or self.best_team is None:
            return None
        if self.strategy_b.best_team not in self.teams:
            return None
        return self.strategy_b.best_team == self.best_team

    def ceslv_curve(self):
        """(teams, CESLV) arrays; NaN where infeasible (for plots only; files use null)."""
        r = np.array(sorted(self.teams))
        return r, np.array([np.nan if not self.teams[k].feasible else self.teams[k].ceslv for k in r])

    def to_dict(self) -> dict:
        """The ``rovsim.tradespace/1`` document (docs/optimizer.md)."""
        from rovsim import __version__

        sb = None
        if self.strategy_b is not None:
            sb = {**self.strategy_b.to_dict(), "agrees_with_sweep": self.strategies_agree(), "sweep_best_team": self.best_team}
        return {
            "schema": SCHEMA,
            "rovsim_version": __version__,
            "mission": self.mission.to_dict(),
            "options": {"teams": sorted(self.teams), "starts": self.starts, "seed": self.seed},
            "teams": [self.teams[r].to_dict() for r in sorted(self.teams)],
            "best_team": self.best_team,
            "best_ceslv_m_s": None if self.best is None else self.best.ceslv,
            "strategy_b": sb,
            "constraints": list(ev.CONSTRAINTS),
            "optimizer": {
                "method": "multistart SLSQP (scipy.optimize.minimize), scaled variables, Sobol starts, neighbour warm starts",
                "bounds": {k: {"lower": v[0], "upper": v[1], "scaling": v[2], "meaning": v[3]} for k, v in ds.BOUNDS.items()},
                "feasibility_margin": ds.FEASIBILITY_MARGIN,
                "verify_tol": ds.VERIFY_TOL,
                "wave": ds.WAVE,
            },
            "n_evaluations": self.n_evaluations,
            "elapsed_s": self.elapsed_s,
        }

    def rows(self) -> list:
        """One dict per team size, keyed by :data:`CSV_COLUMNS`."""
        out = []
        for r in sorted(self.teams):
            t = self.teams[r]
            row = {c: "" for c in CSV_COLUMNS}
            row.update(team=r, feasible=t.feasible, blocking=";".join(t.blocking), best_start=t.best_start,
                       n_evaluations=t.n_evaluations, message=t.message)
            if t.feasible:
                e, d = t.evaluation, t.design
                row.update(ceslv_m_s=e.ceslv, eslv_m_s=e.eslv, nominal_velocity_m_s=e.nominal_velocity,
                           K_c=e.K_c["total"], K_m=e.K_m["total"], covering=e.covering["total"], theta_up_deg=d.theta_up / DEG,
                           theta_dn_deg=d.theta_dn / DEG, d_w_over_B=d.d_w / d.B, robot_mass_kg=e.masses["robot"],
                           team_mass_kg=e.team_mass, drive_power_W=e.drive_power, active_constraints=";".join(e.active))
                row.update({f"{n}_{_UNITS[n]}": getattr(d, n) for n in DESIGN_VARIABLES})
                row.update({f"mass_{k}_kg": e.masses[k] for k in ev.MASS_KEYS})
            out.append(row)
        return out

    def write(self, out_dir) -> dict:
        """Write ``tradespace.json`` and ``tradespace.csv`` into ``out_dir`` (created); returns their paths."""
        from rovsim.io.jsonout import dumps

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        pj, pc = out / "tradespace.json", out / "tradespace.csv"
        _atomic_write(pj, dumps(self.to_dict(), indent=2) + "\n")
        rows = self.rows()
        tmp = pc.with_suffix(".csv.tmp")
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.DictWriter(fh, fieldnames=list(CSV_COLUMNS))
            w.writeheader()
            for row in rows:
                w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})
        tmp.replace(pc)
        return {"json": pj, "csv": pc}


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


def _progress(progress, desc):
    if progress is True:
        from rovsim.runtime.progress import progress_bar

        return progress_bar(0, desc=desc, unit="start")
    if progress is False or progress is None:
        return None
    return progress


class _Background:
    """``fn(*args, **kw)`` running in one worker process (forkserver where available), started at once."""

    def __init__(self, fn, *args, **kw):
        from concurrent.futures import ProcessPoolExecutor

        from rovsim.runtime.backends import mp_context

        self._pool = ProcessPoolExecutor(max_workers=1, mp_context=mp_context())
        self._fut = self._pool.submit(fn, *args, **kw)

    def result(self):
        return self._fut.result()

    def close(self):
        if not self._fut.done():  # an error or an interruption in the caller: do not wait for it
            for proc in list((getattr(self._pool, "_processes", None) or {}).values()):
                proc.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)


def run_tradespace(mission, teams=None, *, starts: int = 16, seed=0, progress=True, strategy_b: bool = True,
                   max_active: int | None = None, warm_starts=None, background_b: bool = False) -> Tradespace:
    """Optimise every team size (strategy (a)) and run strategy (b) of §3.3.

    Parameters
    ----------
    mission : Mission
    teams : iterable of int or str, optional
        Team sizes (``"1-20"`` works); default ``mission.budget.team_sizes``.
    starts : int
        Seeded Sobol starts per team size.
    seed : int or numpy.random.Generator
        Seed of the starts; the same seed gives the same tradespace.
    progress : bool or tqdm-like
        True: a bar on stderr when it is a terminal (:mod:`rovsim.runtime.progress`).
    strategy_b : bool
        Also run strategy (b) and record whether it agrees with the sweep.
    max_active : int, optional
        Concurrent SLSQP threads per group (:mod:`rovsim.optimize.lockstep`).
    warm_starts : dict, optional
        {r: [RobotDesign, ...]} extra starts per team size (e.g. a nominal optimum).
    background_b : bool
        Run strategy (b) in a second process while this one runs the sweep
        (both are single-threaded; on two cores the tradespace then takes the
        sweep's time, not the sum).  Only with an int ``seed``: each strategy
        then draws its starts from the seed alone, so the results are the same
        as run one after the other, bit for bit.  A Generator seed runs them in turn.

    Returns
    -------
    Tradespace
    """
    teams = mission.budget.team_sizes if teams is None else (parse_teams(teams) if isinstance(teams, str) else tuple(teams))
    if not teams:
        raise MissionError("run_tradespace", [("teams", "no team sizes given")])
    t0 = time.perf_counter()
    bar = _progress(progress, "tradespace")
    other = None
    if strategy_b and background_b and isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        other = _Background(ds.strategy_b, mission, starts=starts, seed=int(seed))
    try:
        designs = ds.optimize_teams(mission, teams, starts=starts, seed=seed, progress=bar, max_active=max_active,
                                    warm_starts=warm_starts or ())
        if other is not None:
            sb = other.result()
        else:
            sb = ds.strategy_b(mission, starts=starts, seed=seed, progress=bar) if strategy_b else None
    finally:
        if other is not None:
            other.close()
        if bar is not None and progress is True:
            bar.close()
    return Tradespace(mission=mission, teams=dict(sorted(designs.items())), starts=int(starts),
                      seed=int(seed) if isinstance(seed, (int, np.integer)) else None, strategy_b=sb,
                      elapsed_s=time.perf_counter() - t0)


def load_tradespace(path, mission) -> Tradespace:
    """Read ``tradespace.json`` back for ``mission``, re-evaluating (and so re-verifying) every stored design.

    Raises :class:`MissionError` if the file was written for a different mission
    (any value differs) or does not follow the schema.  Strategy (b) is not restored.
    """
    p = Path(path)
    if p.is_dir():
        p = p / "tradespace.json"
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise MissionError(str(p), [("<file>", f"cannot read a tradespace: {exc}")]) from None
    if data.get("schema") != SCHEMA:
        raise MissionError(str(p), [("schema", f"{data.get('schema')!r}; expected {SCHEMA!r}")])
    from rovsim.io.jsonout import dumps

    if json.loads(dumps(mission.to_dict())) != data.get("mission"):
        raise MissionError(str(p), [("mission", "the file was written for a different mission (values differ)")])
    teams = {}
    for entry in data["teams"]:
        r = int(entry["team"])
        if entry.get("feasible") and entry.get("design"):
            d = RobotDesign(**{k: float(entry["design"][k]) for k in DESIGN_VARIABLES})
            e = ev.evaluate(d, mission, team=r, feasibility_tol=ds.VERIFY_TOL)
            teams[r] = ds.TeamDesign(team=r, feasible=e.feasible, design=d, evaluation=e, ceslv=e.ceslv if e.feasible else None,
                                     eslv=e.eslv if e.feasible else None, blocking=() if e.feasible else e.violated,
                                     n_evaluations=int(entry.get("n_evaluations", 0)), message=entry.get("message", ""),
                                     n_starts=int(entry.get("n_starts", 0)), n_feasible_starts=int(entry.get("n_feasible_starts", 0)),
                                     best_start=entry.get("best_start", ""), objective=entry.get("objective", "ceslv"))
        else:
            teams[r] = ds.TeamDesign(team=r, feasible=False, design=None, evaluation=None, ceslv=None, eslv=None,
                                     blocking=tuple(entry.get("blocking", ())), n_evaluations=int(entry.get("n_evaluations", 0)),
                                     message=entry.get("message", ""), n_starts=int(entry.get("n_starts", 0)),
                                     max_violation=entry.get("max_normalized_violation"))
    opts = data.get("options", {})
    return Tradespace(mission=mission, teams=dict(sorted(teams.items())), starts=int(opts.get("starts", 0)),
                      seed=opts.get("seed"), strategy_b=None, elapsed_s=float(data.get("elapsed_s") or 0.0))
