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
    Map mode: a robot found no path through its corridor.  A record may carry
    a certificate reference (``certificate``, an integer id); none do yet.
``unresolved``
    The planner could not decide between a path and a proof that none
    exists.  Representable; not produced yet.
``failed``
    With failures: every robot stopped for a cause before the samples were taken.
``incomplete``
    With failures: some robots survived, but samples are missing.

A replicate that did not finish has no completion time: ``completion_time``
is None (``mission_time_s`` is NaN in the row).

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
from rovsim.sim.mission.executor import NO_CERTIFICATE, ROW_HEAD, STATUS_CODES

__all__ = ["STATUSES", "STATUS_CODES", "ROW_HEAD", "FORMATS", "RecordFormatError", "ReplicateRecord", "row_format",
           "records_from_rows", "check_resumable"]

#: The status vocabulary, in code order.
STATUSES = tuple(sorted(STATUS_CODES, key=STATUS_CODES.get))
_NAMES = {v: k for k, v in STATUS_CODES.items()}
#: Row formats :func:`row_format` recognises.
FORMATS = ("record", "old-no-failures", "old-failures")
_OLD_NO_FAILURES = ("completion_time_s", "status_code", "n_failed_robots", "driven_distance_m")
_OLD_FAILURES = ("completion_time_s", "complete", "n_failed", "driven_distance_m")


class RecordFormatError(RovsimError):
    """A replicate row, or a results directory, that is not in a format the analysis layer reads."""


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
        ``blocked`` only: the id of the proof that no path exists (None: no certificate).
    details : dict
        The executor's other scalars, by column name (obstacle delays and
        counts, per-robot times, samples, failure causes, ...).  Read only.

    Raises
    ------
    RecordFormatError
        A status outside the vocabulary, a completion time on a replicate that
        did not finish (or none on one that did), a certificate on a replicate
        that is not blocked, or a detail that is not a scalar.
    """

    status: str
    completion_time: float | None
    n_failed_robots: int = 0
    driven_distance: float = math.nan
    certificate: int | None = None
    details: dict = field(default_factory=dict, compare=True, repr=False)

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
        bad = [k for k in ROW_HEAD if k in self.details]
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

    def detail(self, name: str, default=None):
        """The executor scalar ``name`` (``default`` when this record has none)."""
        return self.details.get(name, default)

    def to_row(self) -> dict:
        """The flat row of scalars the results store holds (:data:`ROW_HEAD` first, then ``details``)."""
        row = {"status_code": STATUS_CODES[self.status], "mission_time_s": self.time_or_nan,
               "n_failed_robots": int(self.n_failed_robots), "driven_distance_m": float(self.driven_distance),
               "certificate": NO_CERTIFICATE if self.certificate is None else int(self.certificate)}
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
            return cls(status, t if status == "ok" else None, int(row["n_failed_robots"]), float(row["driven_distance_m"]),
                       None if cert == NO_CERTIFICATE else cert, {k: v for k, v in row.items() if k not in ROW_HEAD})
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
    if fmt != "record" and stored.missing(n_replicates):
        raise RecordFormatError(
            f"results directory {d} holds {len(stored.records)} replicate(s) in an old row format ({fmt}: "
            "a completion time column instead of a status and no time), and --resume would have to add "
            f"{len(stored.missing(n_replicates))} more in the current format; the two cannot share a table. "
            f"Rerun into a new --out directory (or remove {d}) to simulate this run again")
