"""Step 1 of the main job: the best design of every team size (the tradespace).

Units: SI.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from rovsim.io.mission import Mission

__all__ = ["OptimisedTeams", "optimise"]


@dataclass(frozen=True)
class OptimisedTeams:
    """The optimizer's result for the run: ``teams`` {r: TeamDesign} and its tradespace JSON.

    Attributes
    ----------
    teams : dict
        Team size -> :class:`rovsim.optimize.design.TeamDesign`.
    doc : dict
        The tradespace JSON (schema ``rovsim.tradespace/1``).
    source : object
        The :class:`rovsim.optimize.tradespace.Tradespace` when that module produced it, else None.
    """

    teams: dict
    doc: dict
    source: object = field(default=None, repr=False)

    def write(self, directory) -> None:
        """Write ``DIR/tradespace.json`` (through ``Tradespace.write`` when available)."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        if self.source is not None and callable(getattr(self.source, "write", None)):
            self.source.write(d)
            return
        from rovsim.io.jsonout import dumps

        (d / "tradespace.json").write_text(dumps(self.doc, indent=1) + "\n", encoding="utf-8")


def optimise(mission: Mission, teams, starts: int = 16, seed: int = 0, progress: bool = True,
             background_b: bool = False) -> OptimisedTeams:
    """Best design per team size: :func:`rovsim.optimize.tradespace.run_tradespace`.

    Parameters
    ----------
    mission : Mission
    teams : iterable of int
        Team sizes r >= 1.
    starts : int
        Sobol starts per team size.
    seed : int
        Seed of the starts (same seed, same tradespace).
    progress : bool
        Progress bar on a terminal.
    background_b : bool
        Strategy (b) in a second process, alongside the sweep (same results).
    """
    from rovsim.optimize.tradespace import run_tradespace

    teams = sorted({int(t) for t in teams})
    ts = run_tradespace(mission, teams, starts=starts, seed=seed, progress=progress, background_b=background_b)
    return OptimisedTeams(dict(ts.teams), ts.to_dict(), ts)
