"""A sample of independent map-mode segments of one design (:class:`SegmentSample`).

Segment i is one leg of length ℓ₀ (the mission's site spacing) driven by
the map-mode leg planner on its own sampled map
(:func:`rovsim.study.map_fidelity.segment_replicate`): its time, its certified
verdict (``ok`` / ``blocked`` / ``unresolved``), its driven distance and the
bumps and ditches it crossed.  Missions are composed from such a sample
(:func:`rovsim.study.map_fidelity.compose_missions`) or driven from it with
failures (:mod:`rovsim.sim.fidelity.failures`).

Units: lengths [m], times [s], headings [rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rovsim.sim.fidelity.errors import MapFidelityError
from rovsim.sim.mission.verdict_words import row_verdict_words

__all__ = ["SEGMENT_STATUS", "SegmentSample"]

#: Segment status -> code in segment rows (:data:`rovsim.sim.mission.executor.STATUS_CODES` of the leg verdicts).
SEGMENT_STATUS = {"ok": 0, "blocked": 2, "unresolved": 3}
_NAMES = {v: k for k, v in SEGMENT_STATUS.items()}


@dataclass(frozen=True)
class SegmentSample:
    """Independent map-mode segments of one design (what missions in map fidelity draw from).

    Attributes
    ----------
    length : float
        Straight length of every segment [m] (the mission's site spacing).
    times : tuple of float
        Time of each segment [s]; NaN for one that did not finish.
    statuses : tuple of str
        ``"ok"``, ``"blocked"`` (with a certificate) or ``"unresolved"`` per segment.
    verdict_words : tuple of str
        What each verdict shows, in words ("path found on a 10.81 cm grid within W = 25 m",
        "blocked within W = 100 m (certificate: chain of 12 discs from wall to wall)", ...).
    distances : tuple of float
        Driven distance of each segment [m] (empty: not known, as for a synthetic sample without them).
    headings : tuple of float
        Heading of each segment [rad].
    rows : tuple of dict
        Every segment's record as :func:`rovsim.study.map_fidelity.segment_replicate` returned it (rows since
        crossing counts are recorded hold ``bc`` and ``dc``); for a synthetic sample empty, or only the
        crossings given.
    """

    length: float
    times: tuple
    statuses: tuple
    verdict_words: tuple = ()
    distances: tuple = ()
    headings: tuple = ()
    rows: tuple = ()

    def __post_init__(self):
        n = len(self.times)
        problems = []
        if not (isinstance(self.length, (int, float)) and math.isfinite(self.length) and self.length > 0):
            problems.append(f"length {self.length!r} must be a finite length > 0 [m]")
        if n == 0:
            problems.append("a sample needs at least one segment")
        if len(self.statuses) != n:
            problems.append(f"{len(self.statuses)} statuses for {n} times")
        if self.distances and len(self.distances) != n:
            problems.append(f"{len(self.distances)} distances for {n} times")
        bad = sorted({s for s in self.statuses if s not in SEGMENT_STATUS})
        if bad:
            problems.append(f"statuses {bad} are not allowed; allowed: {', '.join(SEGMENT_STATUS)}")
        elif not problems:
            t = np.asarray(self.times, float)
            ok = np.array([s == "ok" for s in self.statuses])
            if not np.all(np.isfinite(t[ok]) & (t[ok] >= 0)):
                problems.append("an ok segment must have a finite time >= 0 [s]")
        if problems:
            raise MapFidelityError("segment sample: " + "; ".join(problems))

    @classmethod
    def from_rows(cls, rows, length: float) -> "SegmentSample":
        """The sample of :func:`rovsim.study.map_fidelity.segment_replicate` rows (in segment order)."""
        rows = tuple(dict(r) for r in rows)
        st = tuple(_NAMES[int(r["status_code"])] for r in rows)
        return cls(float(length), tuple(float(r["time_s"]) for r in rows), st,
                   tuple(row_verdict_words(r, s) for r, s in zip(rows, st)), tuple(float(r["distance_m"]) for r in rows),
                   tuple(float(r["heading_rad"]) for r in rows), rows)

    @classmethod
    def synthetic(cls, times, length: float, statuses=None, distances=None, crossings=None) -> "SegmentSample":
        """A sample of given times [s] (NaN or a status other than ok: not finished), for tests and what-ifs.

        ``distances``: driven distance of each segment [m] (None: not known; missions driven from the sample
        then take the straight length ℓ₀).  ``crossings``: (bumps, ditches) crossed by each segment (None:
        not known); its rows then hold only ``bc`` and ``dc``.
        """
        t = tuple(float(x) for x in times)
        st = tuple(statuses) if statuses is not None else tuple("ok" if math.isfinite(x) else "blocked" for x in t)
        t = tuple(x if s == "ok" else math.nan for x, s in zip(t, st))
        d = () if distances is None else tuple(float(x) for x in distances)
        rows = () if crossings is None else tuple({"bc": int(b), "dc": int(c)} for b, c in crossings)
        if rows and len(rows) != len(t):
            raise MapFidelityError(f"segment sample: {len(rows)} crossing counts for {len(t)} times")
        return cls(float(length), t, st, tuple("synthetic" for _ in t), d, (), rows)

    @property
    def n(self) -> int:
        return len(self.times)

    @property
    def time_array(self) -> np.ndarray:
        return np.asarray(self.times, float)

    @property
    def ok(self) -> np.ndarray:
        return np.array([s == "ok" for s in self.statuses], bool)

    @property
    def counts(self) -> dict:
        """{status: segments}."""
        return {s: sum(x == s for x in self.statuses) for s in SEGMENT_STATUS}

    @property
    def n_not_ok(self) -> int:
        return int(self.n - self.ok.sum())

    @property
    def distance_array(self) -> np.ndarray:
        """Driven distance of each segment [m]; the straight length ℓ₀ for every segment when not known."""
        if self.distances:
            return np.asarray(self.distances, float)
        return np.full(self.n, float(self.length))

    @property
    def crossing_counts(self) -> np.ndarray | None:
        """Bumps and ditches each segment crossed, (n, 2) of int [-]: columns ``bc``, ``dc`` of the rows.

        None when the sample does not hold them (a synthetic sample, or rows from before they were recorded).
        """
        if len(self.rows) != self.n or not all("bc" in r and "dc" in r for r in self.rows):
            return None
        return np.array([[int(round(float(r["bc"]))), int(round(float(r["dc"])))] for r in self.rows], int)

    def eslv(self) -> float:
        """Map-mode ESLV of the sample: length / mean time of the finished segments [m/s] (NaN if none)."""
        t = self.time_array[self.ok]
        return float(self.length / t.mean()) if t.size else math.nan

    def to_dict(self) -> dict:
        return {"length_m": self.length, "n": self.n, "counts": self.counts, "eslv_m_s": self.eslv(),
                "times_s": [None if not math.isfinite(x) else x for x in self.times], "statuses": list(self.statuses),
                "verdict_words": list(self.verdict_words)}
