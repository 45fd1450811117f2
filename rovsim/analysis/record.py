"""One typed record per mission replicate, with one status vocabulary.

Both mission executors (:func:`rovsim.sim.mission.executor.mission_replicate`
without failures, :func:`rovsim.sim.mission.failures.failure_replicate` with
them; thesis and map mode) return a flat row of scalars, which is what the
results store (:mod:`rovsim.runtime.store`) holds.  Every row starts with the
same columns (:data:`rovsim.sim.mission.executor.ROW_HEAD`) and uses the same
status codes; :meth:`ReplicateRecord.from_row` turns it into the typed
:class:`ReplicateRecord` that every reader uses, and
:meth:`ReplicateRecord.to_row` turns it back.

Statuses (:data:`STATUSES`)
---------------------------
``ok``
    The mission finished: the only status with a completion time.
``diverged``
    Thesis mode: a robot's detour cascade diverged (K_m >= 1).
``blocked``
    Map mode: a robot's leg is certified blocked (a chain of keep-out discs
    and slope cells from wall to wall of the corridor W, or a ring round a
    site).  The record carries the certificate's reference (``certificate``:
    ``robot * 2**20 + leg``, :func:`rovsim.sim.mission.executor.certificate_id`)
    and its summary (:class:`CertificateSummary`); the full certificate is
    computed again from the replicate's stream
    (:func:`rovsim.study.map_runs.stored_leg_verdict`).
``unresolved``
    Map mode: no path on grids down to the finest side tried and no
    certificate that none exists (:class:`UnresolvedLeg`); never reported as blocked.
``failed``
    With failures: every robot stopped for a cause before the samples were taken.
``incomplete``
    With failures: some robots survived, but samples are missing.

A replicate that did not finish has no completion time: ``completion_time``
is None (``mission_time_s`` is NaN in the row).

Verdict columns
---------------
Rows written since certificates are recorded hold
:data:`rovsim.sim.mission.executor.VERDICT_COLUMNS` after ``ROW_HEAD``; rows
without them load with ``summary`` and ``unresolved`` None.

Old stores
----------
Stores written before this record have one of two older row formats (without
failures: ``completion_time_s`` with ``inf`` for a failed replicate,
``status_code``, ``n_failed_robots``; with failures: ``completion_time_s`` with
NaN, ``complete``, ``n_failed``).  :meth:`ReplicateRecord.from_row` reads both
(:func:`row_format` tells them apart); a store of an old format cannot take
new replicates (:func:`check_resumable`).

Units: times [s], lengths [m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from rovsim.errors import RovsimError
from rovsim.sim.mission.executor import (CERTIFICATE_KINDS, NO_CERTIFICATE, OPTIONAL_VERDICT_COLUMNS, ROW_HEAD, STATUS_CODES,
                                         VERDICT_COLUMNS)
from rovsim.sim.mission.verdict_words import certificate_words, members_words, unresolved_words

__all__ = ["STATUSES", "STATUS_CODES", "ROW_HEAD", "VERDICT_COLUMNS", "CERTIFICATE_KINDS", "FORMATS", "RecordFormatError",
           "CertificateSummary", "UnresolvedLeg", "ReplicateRecord", "row_format", "records_from_rows", "check_resumable"]

#: The status vocabulary, in code order.
STATUSES = tuple(sorted(STATUS_CODES, key=STATUS_CODES.get))
_NAMES = {v: k for k, v in STATUS_CODES.items()}
#: Row formats :func:`row_format` recognises.
FORMATS = ("record", "old-no-failures", "old-failures")
_OLD_NO_FAILURES = ("completion_time_s", "status_code", "n_failed_robots", "driven_distance_m")
_OLD_FAILURES = ("completion_time_s", "complete", "n_failed", "driven_distance_m")


_KIND_NAMES = {v: k for k, v in CERTIFICATE_KINDS.items()}


class RecordFormatError(RovsimError):
    """A replicate row, or a results directory, that is not in a format the analysis layer reads."""


@dataclass(frozen=True)
class CertificateSummary:
    """What a blocked replicate's row says of its certificate.

    Attributes
    ----------
    kind : str
        "separates" (a chain from wall to wall), "encloses_A" / "encloses_B"
        (a ring round a site), "start_covered" / "goal_covered".
    members : int
        Obstacles in the chain (keep-out discs and slope cells) [-].
    cells : int
        Of which slope cells [-].
    x, y : float
        World position of the centre of the chain's members [m].
    t_lo, t_hi : float
        Leg-frame t-range of the chain [m].
    corridor : float
        Half-width W of the corridor the certificate holds in [m].
    uses_walls : bool
        The chain runs from wall to wall: "blocked within W" only (a ring holds for every W).
    """

    kind: str
    members: int
    cells: int
    x: float
    y: float
    t_lo: float
    t_hi: float
    corridor: float
    uses_walls: bool

    def __post_init__(self):
        if self.kind not in CERTIFICATE_KINDS:
            raise RecordFormatError(f"certificate summary: kind={self.kind!r} is not allowed; allowed: {', '.join(CERTIFICATE_KINDS)}")

    @property
    def words(self) -> str:
        """The verdict in words the certificate backs (:func:`rovsim.sim.mission.verdict_words.certificate_words`)."""
        return certificate_words(self.kind, self.members, self.cells, self.corridor, self.uses_walls)

    @property
    def what(self) -> str:
        """``"12 discs"``, ``"10 discs and 2 slope cells"``: the chain's members."""
        return members_words(self.members, self.cells)

    def to_columns(self) -> dict:
        return {"cert_kind": CERTIFICATE_KINDS[self.kind], "cert_members": int(self.members),
                "cert_cells": int(self.cells), "cert_x_m": float(self.x),
                "cert_y_m": float(self.y), "cert_t_lo_m": float(self.t_lo), "cert_t_hi_m": float(self.t_hi),
                "cert_corridor_m": float(self.corridor), "cert_uses_walls": int(bool(self.uses_walls))}


@dataclass(frozen=True)
class UnresolvedLeg:
    """What an unresolved replicate's row says: the finest grid side tried and the corridor W [m]."""

    resolution: float
    corridor: float
    work_limit: bool | None = None  #: the leg's work limit was spent first (None: not recorded, an older row)

    @property
    def words(self) -> str:
        return unresolved_words(self.resolution, self.corridor, bool(self.work_limit))

    def to_columns(self) -> dict:
        return {"unresolved_resolution_m": float(self.resolution), "unresolved_corridor_m": float(self.corridor),
                "unresolved_work_limit": -1 if self.work_limit is None else int(bool(self.work_limit))}


def _empty_verdict_columns() -> dict:
    return {"cert_kind": -1, "cert_members": -1, "cert_cells": -1, "cert_x_m": math.nan, "cert_y_m": math.nan, "cert_t_lo_m": math.nan,
            "cert_t_hi_m": math.nan, "cert_corridor_m": math.nan, "cert_uses_walls": -1,
            "unresolved_resolution_m": math.nan, "unresolved_corridor_m": math.nan, "unresolved_work_limit": -1}


def _verdicts_from_row(row: dict) -> tuple:
    """(CertificateSummary or None, UnresolvedLeg or None) of a row's :data:`VERDICT_COLUMNS` (None when absent)."""
    if not set(VERDICT_COLUMNS) - set(OPTIONAL_VERDICT_COLUMNS) <= set(row):
        return None, None
    summary = unresolved = None
    code = int(float(row["cert_kind"]))
    if code >= 0:
        if code not in _KIND_NAMES:
            raise RecordFormatError(f"replicate row: cert_kind={code!r} is not allowed; allowed: -1 (none), "
                                    + ", ".join(f"{v} ({k})" for k, v in CERTIFICATE_KINDS.items()))
        summary = CertificateSummary(_KIND_NAMES[code], int(float(row["cert_members"])),
                                     int(float(row["cert_cells"])), float(row["cert_x_m"]),
                                     float(row["cert_y_m"]), float(row["cert_t_lo_m"]), float(row["cert_t_hi_m"]),
                                     float(row["cert_corridor_m"]), int(float(row["cert_uses_walls"])) > 0)
    h = float(row["unresolved_resolution_m"])
    if math.isfinite(h):
        wl = int(float(row.get("unresolved_work_limit", -1)))
        unresolved = UnresolvedLeg(h, float(row["unresolved_corridor_m"]), None if wl < 0 else wl == 1)
    return summary, unresolved


def row_format(columns) -> str:
    """Which row format has these ``columns`` (:data:`FORMATS`).

    Raises
    ------
    RecordFormatError
        Naming the columns that are missing for the current format.
    """
    cols = set(columns)
    if set(ROW_HEAD) <= cols:
        return "record"
    if set(_OLD_NO_FAILURES) <= cols:
        return "old-no-failures"
    if set(_OLD_FAILURES) <= cols:
        return "old-failures"
    raise RecordFormatError(f"not a replicate row: columns {sorted(set(ROW_HEAD) - cols)} are missing "
                            f"(a replicate row starts with {', '.join(ROW_HEAD)})")


@dataclass(frozen=True)
class ReplicateRecord:
    """One simulated mission replicate, whichever executor produced it.

    Attributes
    ----------
    status : str
        One of :data:`STATUSES` (module docstring).
    completion_time : float or None
        The mission's completion time [s] when ``status == "ok"``; None otherwise.
    n_failed_robots : int
        Robots that did not finish their work (failed, immobilised, diverged or blocked) [-].
    driven_distance : float
        Distance driven by the whole team, detours included [m].
    certificate : int or None
        ``blocked`` only: the reference of the proof that no path exists,
        ``robot * 2**20 + leg`` (:func:`rovsim.sim.mission.executor.certificate_leg`; None: no certificate).
    details : dict
        The executor's other scalars, by column name (obstacle delays and
        counts, per-robot times, samples, failure causes, ...).  Read only.
    summary : CertificateSummary or None
        ``blocked`` only: the certificate's kind, members, place, W and walls.
    unresolved : UnresolvedLeg or None
        ``unresolved`` only: the finest grid side tried and W.

    Raises
    ------
    RecordFormatError
        A status outside the vocabulary, a completion time on a replicate that
        did not finish (or none on one that did), a certificate (or its
        summary) on a replicate that is not blocked, an unresolved leg on one
        that is not unresolved, or details that repeat the record's columns.
    """

    status: str
    completion_time: float | None
    n_failed_robots: int = 0
    driven_distance: float = math.nan
    certificate: int | None = None
    details: dict = field(default_factory=dict, compare=True, repr=False)
    summary: CertificateSummary | None = None
    unresolved: UnresolvedLeg | None = None

    def __post_init__(self):
        problems = []
        if self.status not in STATUS_CODES:
            problems.append(f"status={self.status!r} is not allowed; allowed: {', '.join(STATUSES)}")
        t = self.completion_time
        if self.status == "ok":
            if t is None or isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) or t < 0:
                problems.append(f"completion_time={t!r} is not allowed for status 'ok': it must be a finite time >= 0 [s]")
        elif t is not None:
            problems.append(f"completion_time={t!r} is not allowed for status {self.status!r}: a replicate that did not "
                            "finish has no completion time (None)")
        if self.certificate is not None and self.status != "blocked":
            problems.append(f"certificate={self.certificate!r} is not allowed for status {self.status!r}: only 'blocked' has one")
        if self.summary is not None and self.status != "blocked":
            problems.append(f"a certificate summary is not allowed for status {self.status!r}: only 'blocked' has one")
        if self.unresolved is not None and self.status != "unresolved":
            problems.append(f"an unresolved leg is not allowed for status {self.status!r}")
        bad = [k for k in ROW_HEAD + VERDICT_COLUMNS if k in self.details]
        if bad:
            problems.append(f"details must not repeat the record's own columns {bad}")
        if problems:
            raise RecordFormatError("replicate record: " + "; ".join(problems))
        if t is not None:
            object.__setattr__(self, "completion_time", float(t))

    @property
    def finished(self) -> bool:
        """True when the mission finished (``status == "ok"``)."""
        return self.status == "ok"

    @property
    def time_or_nan(self) -> float:
        """The completion time [s], NaN when the replicate did not finish (for arrays)."""
        return math.nan if self.completion_time is None else self.completion_time

    @property
    def verdict_words(self) -> str:
        """Why it did not finish, in words its record backs ('' when ``ok``)."""
        if self.status == "blocked":
            return self.summary.words if self.summary is not None else "blocked (no certificate recorded)"
        if self.status == "unresolved":
            return self.unresolved.words if self.unresolved is not None else "unresolved (no certificate)"
        return "" if self.status == "ok" else self.status

    def detail(self, name: str, default=None):
        """The executor scalar ``name`` (``default`` when this record has none)."""
        return self.details.get(name, default)

    def to_row(self) -> dict:
        """The flat row of scalars the results store holds (:data:`ROW_HEAD`, :data:`VERDICT_COLUMNS`, then ``details``)."""
        row = {"status_code": STATUS_CODES[self.status], "mission_time_s": self.time_or_nan,
               "n_failed_robots": int(self.n_failed_robots), "driven_distance_m": float(self.driven_distance),
               "certificate": NO_CERTIFICATE if self.certificate is None else int(self.certificate)}
        row.update(_empty_verdict_columns())
        if self.summary is not None:
            row.update(self.summary.to_columns())
        if self.unresolved is not None:
            row.update(self.unresolved.to_columns())
        row.update(self.details)
        return row

    @classmethod
    def from_row(cls, row: dict) -> "ReplicateRecord":
        """The record of a flat row: the current format, or either old one (module docstring).

        Raises
        ------
        RecordFormatError
            The row is in no known format, or its status code is unknown.
        """
        fmt = row_format(row)
        if fmt == "record":
            code = int(row["status_code"])
            if code not in _NAMES:
                raise RecordFormatError(f"replicate row: status_code={code!r} is not allowed; allowed: "
                                        + ", ".join(f"{v} ({k})" for k, v in STATUS_CODES.items()))
            status, cert = _NAMES[code], int(row["certificate"])
            t = float(row["mission_time_s"])
            summary, unresolved = _verdicts_from_row(row)
            return cls(status, t if status == "ok" else None, int(row["n_failed_robots"]), float(row["driven_distance_m"]),
                       None if cert == NO_CERTIFICATE else cert,
                       {k: v for k, v in row.items() if k not in ROW_HEAD and k not in VERDICT_COLUMNS}, summary, unresolved)
        if fmt == "old-no-failures":
            code = int(row["status_code"])
            status = _NAMES.get(code)
            if status not in ("ok", "diverged", "blocked"):
                raise RecordFormatError(f"old replicate row: status_code={code!r} is not allowed; allowed: 0 (ok), "
                                        "1 (diverged), 2 (blocked)")
            n_failed = int(row["n_failed_robots"])
            skip = set(_OLD_NO_FAILURES)
        else:
            complete = int(row["complete"]) > 0
            n_failed = int(row["n_failed"])
            status = "ok" if complete else "incomplete"
            skip = set(_OLD_FAILURES)
        t = float(row["completion_time_s"])
        return cls(status, t if status == "ok" else None, n_failed, float(row["driven_distance_m"]), None,
                   {k: v for k, v in row.items() if k not in skip})


def records_from_rows(rows) -> list:
    """:meth:`ReplicateRecord.from_row` of every row (in order)."""
    return [ReplicateRecord.from_row(r) for r in rows]


def check_resumable(directory, n_replicates: int) -> None:
    """Refuse to add replicates to a results directory whose rows are in an old format.

    A store written before :class:`ReplicateRecord` reads (its rows load), but
    new rows cannot be appended to its table.  Nothing happens when
    ``directory`` holds no table, holds current rows, or already holds all
    ``n_replicates`` replicates.

    Raises
    ------
    RecordFormatError
        Naming the directory, its format and what to do.
    """
    from pathlib import Path

    from rovsim.runtime.store import TABLE_NAME, read_results

    d = Path(directory)
    if not (d / TABLE_NAME).is_file():
        return
    stored = read_results(d)
    if not stored.columns:
        return
    fmt = row_format(stored.columns)
    if fmt == "record" and not set(VERDICT_COLUMNS) <= set(stored.columns) and stored.missing(n_replicates):
        raise RecordFormatError(
            f"results directory {d} holds {len(stored.records)} replicate(s) written before rows carried their "
            f"certificate summary ({', '.join(VERDICT_COLUMNS)}), and --resume would have to add "
            f"{len(stored.missing(n_replicates))} more with them; the two cannot share a table. "
            f"Rerun into a new --out directory (or remove {d}) to simulate this run again")
    if fmt != "record" and stored.missing(n_replicates):
        raise RecordFormatError(
            f"results directory {d} holds {len(stored.records)} replicate(s) in an old row format ({fmt}: "
            "a completion time column instead of a status and no time), and --resume would have to add "
            f"{len(stored.missing(n_replicates))} more in the current format; the two cannot share a table. "
            f"Rerun into a new --out directory (or remove {d}) to simulate this run again")
