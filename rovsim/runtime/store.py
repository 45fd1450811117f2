"""A resumable, append-only results store for replicate sweeps.

A results directory holds three files:

``manifest.json``
    What produced the results: the work function, the seed, the parameters
    (any :class:`~rovsim.io.mission.Mission` in them is written out in full with a
    SHA-256 content hash), the rovsim version, and one entry per session (the
    executor options, host, Python and numpy versions).  Reopening the
    directory with different inputs is refused with an error that names every
    field that differs.
``replicates.csv``
    One line per finished replicate, ``replicate`` (the index) first, then the
    work function's scalars, in the order replicates finished.  Each batch of
    lines is written with one ``os.write`` on an ``O_APPEND`` descriptor and
    then ``fsync``-ed.  Reopening drops a torn last line (a write cut short by
    a crash) and refuses a file corrupted anywhere else.  Floats are written
    with ``repr`` so they read back bit for bit; ``pandas.read_csv(path)`` and
    ``numpy.genfromtxt(path, delimiter=",", names=True, deletechars="", dtype=None)``
    read it directly (``deletechars=""`` keeps dotted names like ``delay_s.usc``,
    which numpy's default would turn into ``delay_susc``).
``.lock``
    An advisory ``flock`` held while a run writes, so two runs never append to
    the same directory at once.  The lock goes away with its process, even
    after SIGKILL.

Only the coordinating process writes; workers return their results to it.
See docs/scaling.md for why CSV was chosen.
"""

from __future__ import annotations

import dataclasses
import datetime
import hashlib
import json
import math
import os
import platform
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rovsim.io.mission import Mission
from rovsim.errors import RovsimError

__all__ = [
    "StoreError",
    "StoreMismatchError",
    "StoreBusyError",
    "RecordError",
    "ResultsStore",
    "StoredResults",
    "read_results",
    "describe_inputs",
    "canonical",
    "content_hash",
    "mission_content",
    "normalise_record",
    "MANIFEST_NAME",
    "TABLE_NAME",
    "INDEX_COLUMN",
]

FORMAT = "rovsim-results/1"
MANIFEST_NAME = "manifest.json"
TABLE_NAME = "replicates.csv"
LOCK_NAME = ".lock"
INDEX_COLUMN = "replicate"
_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_.]*$")
_FLOAT_MARKS = frozenset(".eEnN")  # repr(float) always contains one of these; str(int) never does
_MAX_DIFFS = 12


class StoreError(RovsimError):
    """A results directory cannot be used as asked (see the message)."""


class StoreMismatchError(StoreError):
    """The results directory was produced by different inputs.

    ``differences`` lists one line per differing field.
    """

    def __init__(self, directory, differences):
        self.differences = list(differences)
        shown = self.differences[:_MAX_DIFFS]
        more = len(self.differences) - len(shown)
        lines = [f"results directory {directory} was produced by different inputs; refusing to mix runs:"]
        lines += [f"  - {d}" for d in shown]
        if more > 0:
            lines.append(f"  - ... and {more} more")
        lines.append("  use a new results directory for these inputs")
        super().__init__("\n".join(lines))


class StoreBusyError(StoreError):
    """Another process is writing to the same results directory."""


class RecordError(RovsimError, TypeError):
    """A work function returned something the store cannot hold."""


# ----------------------------------------------------------------------------
# Canonical JSON of the inputs
# ----------------------------------------------------------------------------
def mission_content(mission: Mission) -> dict:
    """A mission's values without where it was read from [SI, JSON-able].

    ``Mission.to_dict()`` minus ``path``, ``overrides`` and ``changes``: two
    missions with the same values have the same content (and hash) whichever
    file, ``--set`` options or ``Mission.replace`` calls produced them.
    """
    d = mission.to_dict()
    d.pop("path", None)
    d.pop("overrides", None)
    d.pop("changes", None)
    return d


def _float_token(x: float):
    if math.isfinite(x):
        return x
    return "NaN" if math.isnan(x) else ("Infinity" if x > 0 else "-Infinity")


def canonical(obj, where: str = "params"):
    """Plain JSON data describing ``obj``, for the manifest and its hashes.

    Missions become :func:`mission_content`; objects with ``to_dict()`` and
    dataclasses become dicts; numpy scalars and arrays become numbers and
    lists; non-finite floats become the strings ``"NaN"``, ``"Infinity"``,
    ``"-Infinity"``; functions and classes become ``"$callable:module:name"``.

    Raises
    ------
    StoreError
        For anything else, naming where in ``obj`` it is (``where``) and its type.
    """
    if isinstance(obj, Mission):
        return canonical(mission_content(obj), where)
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return _float_token(float(obj))
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            if not isinstance(k, str):
                raise StoreError(f"{where} has a key {k!r} of type {type(k).__name__}; the results manifest needs string keys")
            out[k] = canonical(v, f"{where}.{k}")
        return out
    if isinstance(obj, (list, tuple)):
        return [canonical(v, f"{where}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, np.ndarray):
        return canonical(obj.tolist(), where)
    if isinstance(obj, Path):
        return str(obj)
    if callable(getattr(obj, "to_dict", None)) and not isinstance(obj, type):
        return canonical(obj.to_dict(), where)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: canonical(getattr(obj, f.name), f"{where}.{f.name}") for f in dataclasses.fields(obj)}
    if callable(obj) and hasattr(obj, "__qualname__"):
        return f"$callable:{obj.__module__}:{obj.__qualname__}"
    raise StoreError(
        f"{where} is a {type(obj).__module__}.{type(obj).__qualname__}, which the results manifest cannot record; "
        "allowed: numbers, strings, lists, dicts with string keys, numpy arrays, dataclasses, objects with to_dict(), Missions"
    )


def content_hash(obj) -> str:
    """SHA-256 (hex) of the canonical JSON of ``obj`` (sorted keys, repr floats)."""
    text = json.dumps(canonical(obj, "value"), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _find_missions(obj, found: dict, depth: int = 0) -> None:
    if depth > 20:
        return
    if isinstance(obj, Mission):
        found.setdefault(content_hash(obj), obj)
    elif isinstance(obj, dict):
        for v in obj.values():
            _find_missions(v, found, depth + 1)
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            _find_missions(v, found, depth + 1)
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            _find_missions(getattr(obj, f.name), found, depth + 1)


def describe_inputs(work_fn, params, seed) -> tuple[dict, list]:
    """What identifies a run, and the missions it uses.

    Parameters
    ----------
    work_fn : callable
        The work function (recorded as ``module:qualname``).
    params : object
        Its parameters (see :func:`canonical`).
    seed : dict
        ``{"entropy": ..., "spawn_key": [...]}`` of the root SeedSequence.

    Returns
    -------
    inputs : dict
        Compared field by field when a directory is reopened.
    missions : list of dict
        ``{"sha256", "to_dict"}`` for each distinct mission found in ``params``.
    """
    from rovsim import __version__

    found: dict = {}
    _find_missions(params, found)
    canon = canonical(params, "params")
    inputs = {
        "work_fn": f"{getattr(work_fn, '__module__', '?')}:{getattr(work_fn, '__qualname__', repr(work_fn))}",
        "seed": canonical(seed, "seed"),
        "params": canon,
        "params_sha256": content_hash(canon),
        "missions_sha256": sorted(found),
        "rovsim_version": __version__,
    }
    missions = [{"sha256": h, "to_dict": canonical(m.to_dict(), "mission")} for h, m in sorted(found.items())]
    return inputs, missions


def _diff(stored, new, path: str, out: list) -> None:
    if isinstance(stored, dict) and isinstance(new, dict):
        for k in sorted(set(stored) | set(new)):
            p = f"{path}.{k}" if path else k
            if k not in new:
                out.append(f"{p}: stored {_short(stored[k])}, requested (absent)")
            elif k not in stored:
                out.append(f"{p}: stored (absent), requested {_short(new[k])}")
            else:
                _diff(stored[k], new[k], p, out)
    elif isinstance(stored, list) and isinstance(new, list) and len(stored) == len(new):
        for i, (a, b) in enumerate(zip(stored, new)):
            _diff(a, b, f"{path}[{i}]", out)
    elif stored != new or type(stored) is not type(new):
        out.append(f"{path}: stored {_short(stored)}, requested {_short(new)}")


_CAUSE_FIELDS = ("seed", "work_fn", "rovsim_version")
_DERIVED_FIELDS = ("missions_sha256", "params_sha256")


def _cause_first(line: str) -> int:
    """Rank of a difference line: what the user changed first, what follows from it last.

    A different seed or ``--set`` also changes the optimised design and the plan
    (dozens of lines), so the root cause must not be hidden behind them:
    0 = seed, work function, rovsim version; 1 = a mission field; 2 = other
    parameters; 3 = the hashes.
    """
    field = line.split(":", 1)[0]
    top = re.split(r"[.\[]", field, maxsplit=1)[0]
    if top in _CAUSE_FIELDS:
        return 0
    if top in _DERIVED_FIELDS:
        return 3
    if re.search(r"(^|\.)mission(\.|$)", field):
        return 1
    return 2


def _short(v) -> str:
    text = json.dumps(v, sort_keys=True)
    return text if len(text) <= 80 else text[:77] + "..."


# ----------------------------------------------------------------------------
# Records and CSV lines
# ----------------------------------------------------------------------------
def normalise_record(record, replicate: int) -> dict:
    """Check one work-function result and convert it to plain Python scalars.

    Allowed values are ints, floats and bools (numpy scalars too; bools are
    stored as 0/1 and come back as int).  Keys must be names of letters,
    digits, ``_`` and ``.``, not starting with a digit, and not ``replicate``.

    Raises
    ------
    RecordError
        Naming the replicate, the key and what was wrong.
    """
    if not isinstance(record, dict):
        raise RecordError(f"replicate {replicate}: the work function returned a {type(record).__name__}; it must return a dict of scalars")
    if not record:
        raise RecordError(f"replicate {replicate}: the work function returned an empty dict")
    out = {}
    for k, v in record.items():
        if not isinstance(k, str) or not _NAME_RE.match(k) or k == INDEX_COLUMN:
            raise RecordError(
                f"replicate {replicate}: result key {k!r} is not allowed; keys are names of letters, digits, '_' and '.', "
                f"not starting with a digit, and not {INDEX_COLUMN!r}"
            )
        if isinstance(v, np.ndarray) and v.ndim == 0:
            v = v[()]
        if isinstance(v, (bool, np.bool_)):
            out[k] = int(bool(v))
        elif isinstance(v, (int, np.integer)):
            out[k] = int(v)
        elif isinstance(v, (float, np.floating)):
            out[k] = float(v)
        else:
            raise RecordError(f"replicate {replicate}: result {k!r} is a {type(v).__name__} ({_short_repr(v)}); allowed: int, float or bool scalars")
    return out


def _short_repr(v) -> str:
    r = repr(v)
    return r if len(r) <= 60 else r[:57] + "..."


def _format(v) -> str:
    return repr(v) if isinstance(v, float) else str(v)


def _parse(text: str):
    if _FLOAT_MARKS.intersection(text):
        return float(text)
    return int(text)


def _parse_table(data: bytes, source: str):
    """Parse the CSV bytes -> (columns or None, {index: record}, length of the good prefix)."""
    good = data.rfind(b"\n") + 1  # anything after the last newline is a torn write
    if good == 0:
        return None, {}, 0
    try:
        lines = data[:good].decode("utf-8").split("\n")[:-1]
    except UnicodeDecodeError as exc:
        raise StoreError(f"{source}: not a rovsim results table (not UTF-8: {exc})") from None
    header = tuple(lines[0].split(","))
    if header[0] != INDEX_COLUMN or len(header) < 2 or not all(_NAME_RE.match(c) for c in header[1:]) or len(set(header)) != len(header):
        raise StoreError(f"{source}: line 1 is not a rovsim results header (it must start with {INDEX_COLUMN!r}): {lines[0][:80]!r}")
    records: dict = {}
    for lineno, line in enumerate(lines[1:], start=2):
        fields = line.split(",")
        try:
            if len(fields) != len(header):
                raise ValueError(f"{len(fields)} fields, header has {len(header)}")
            idx = int(fields[0])
            if idx < 0:
                raise ValueError(f"negative replicate index {idx}")
            rec = {c: _parse(f) for c, f in zip(header[1:], fields[1:])}
        except ValueError as exc:
            raise StoreError(f"{source}: line {lineno} is corrupted ({exc}): {line[:80]!r}; the file was changed by something other than rovsim") from None
        if idx in records and records[idx] != rec and not _same_bits(records[idx], rec):
            raise StoreError(f"{source}: replicate {idx} appears twice with different values (line {lineno})")
        records.setdefault(idx, rec)
    return header, records, good


def _same_bits(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(_format(a[k]) == _format(b[k]) for k in a)


def _write_all(fd: int, buf: bytes) -> None:
    view = memoryview(buf)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def _atomic_write_json(path: Path, obj) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    data = (json.dumps(obj, indent=2, sort_keys=False, allow_nan=False) + "\n").encode("utf-8")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    try:
        _write_all(fd, data)
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def _fsync_dir(directory: Path) -> None:
    try:
        dfd = os.open(directory, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(dfd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(dfd)


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


# ----------------------------------------------------------------------------
# The store
# ----------------------------------------------------------------------------
class ResultsStore:
    """An open results directory (see the module docstring).

    Create it with :meth:`open`; use it as a context manager or call
    :meth:`close`.  ``records`` maps replicate index -> record for every
    replicate finished so far (read at open, then kept up to date).
    """

    def __init__(self, directory: Path, manifest: dict, columns, records: dict, table_fd: int, lock_fd: int | None, dropped_bytes: int):
        self.directory = directory
        self.manifest = manifest
        self.columns = columns
        self.records = records
        self.dropped_bytes = dropped_bytes  #: length of a torn last line removed at open [bytes]
        self._fd = table_fd
        self._lock_fd = lock_fd

    # -- opening -------------------------------------------------------------
    @classmethod
    def open(cls, directory, inputs: dict, *, missions=(), resume: bool = False, session: dict | None = None) -> "ResultsStore":
        """Create a results directory, or reopen one to resume it.

        Parameters
        ----------
        directory : str or Path
            The results directory (created if missing).
        inputs : dict
            From :func:`describe_inputs`; must equal the stored inputs on reopen.
        missions : list of dict
            From :func:`describe_inputs`; recorded in the manifest.
        resume : bool
            Required to reopen a directory that already holds a run.
        session : dict, optional
            Options of this executor session (executor, workers, ...), appended to the manifest.

        Raises
        ------
        StoreError, StoreMismatchError, StoreBusyError
        """
        d = Path(directory)
        if d.exists() and not d.is_dir():
            raise StoreError(f"results directory {d} exists and is not a directory")
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"cannot create results directory {d}: {exc.strerror or exc}") from None
        lock_fd = _acquire_lock(d)
        try:
            manifest = cls._open_manifest(d, inputs, missions, resume)
            manifest.setdefault("sessions", []).append(dict(session or {}, started=_now(), host=platform.node(), pid=os.getpid(),
                                                            python=platform.python_version(), numpy=np.__version__))
            _atomic_write_json(d / MANIFEST_NAME, manifest)
            table = d / TABLE_NAME
            data = table.read_bytes() if table.exists() else b""
            columns, records, good = _parse_table(data, str(table))
            fd = os.open(table, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
            if good < len(data):  # drop a torn last line before appending after it
                os.ftruncate(fd, good)
                os.fsync(fd)
        except BaseException:
            _release_lock(lock_fd)
            raise
        return cls(d, manifest, columns, records, fd, lock_fd, len(data) - good)

    @staticmethod
    def _open_manifest(d: Path, inputs: dict, missions, resume: bool) -> dict:
        path = d / MANIFEST_NAME
        if not path.exists():
            others = sorted(p.name for p in d.iterdir() if p.name != LOCK_NAME and not p.name.startswith(f".{MANIFEST_NAME}."))
            if others:
                raise StoreError(f"{d} is not empty and is not a rovsim results directory (no {MANIFEST_NAME}; it holds {', '.join(others[:5])}); "
                                 "choose a new or empty directory")
            return {"format": FORMAT, "created": _now(), "inputs": inputs, "missions": list(missions), "table": TABLE_NAME, "sessions": []}
        try:
            manifest = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise StoreError(f"{path}: cannot read the manifest ({exc})") from None
        if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
            raise StoreError(f"{path}: not a rovsim results manifest (format {manifest.get('format') if isinstance(manifest, dict) else None!r}, expected {FORMAT!r})")
        if not resume:
            n = _count_lines(d / TABLE_NAME)
            raise StoreError(f"results directory {d} already holds a run ({n} replicate(s) stored); "
                             "pass --resume (resume=True) to continue it, or choose a new directory")
        diffs: list = []
        _diff(manifest.get("inputs"), inputs, "", diffs)
        diffs.sort(key=_cause_first)  # stable: alphabetical within a rank
        if diffs:
            raise StoreMismatchError(d, diffs)
        return manifest

    # -- writing -------------------------------------------------------------
    def append(self, items) -> None:
        """Write finished replicates at once: one ``os.write`` of whole lines, then ``fsync``.

        Parameters
        ----------
        items : iterable of (int, dict)
            Replicate index and its record (as from :func:`normalise_record`).

        Raises
        ------
        RecordError
            A record's keys differ from the table's columns.
        StoreError
            A replicate is already stored, or the store is closed.
        """
        items = list(items)
        if not items:
            return
        if self._fd is None:
            raise StoreError(f"results store {self.directory} is closed")
        head = b""
        if self.columns is None:
            self.columns = (INDEX_COLUMN,) + tuple(items[0][1])
            head = (",".join(self.columns) + "\n").encode("utf-8")
        names = self.columns[1:]
        lines = []
        for idx, rec in items:
            if idx in self.records:
                raise StoreError(f"replicate {idx} is already stored in {self.directory}")
            if tuple(rec) != names:
                if set(rec) != set(names):
                    raise RecordError(f"replicate {idx}: result keys {sorted(rec)} differ from the stored columns {sorted(names)} "
                                      f"(missing {sorted(set(names) - set(rec))}, extra {sorted(set(rec) - set(names))})")
            lines.append(",".join([str(int(idx))] + [_format(rec[c]) for c in names]))
        _write_all(self._fd, head + ("\n".join(lines) + "\n").encode("utf-8"))
        os.fsync(self._fd)
        for idx, rec in items:
            self.records[idx] = {c: rec[c] for c in names}

    def close(self) -> None:
        """Close the table and release the lock (idempotent)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        if self._lock_fd is not None:
            _release_lock(self._lock_fd)
            self._lock_fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):  # pragma: no cover - safety net
        try:
            self.close()
        except Exception:
            pass


def _count_lines(table: Path) -> int:
    try:
        data = table.read_bytes()
    except OSError:
        return 0
    return max(data.count(b"\n") - 1, 0)


def _acquire_lock(d: Path) -> int | None:
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows: no advisory lock
        return None
    fd = os.open(d / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        try:
            holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip() or "?"
        finally:
            os.close(fd)
        raise StoreBusyError(f"results directory {d} is being written by another run (pid {holder}); wait for it to finish or stop it") from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
    return fd


def _release_lock(fd: int | None) -> None:
    if fd is None:
        return
    try:
        os.ftruncate(fd, 0)
    except OSError:  # pragma: no cover
        pass
    os.close(fd)  # closing the descriptor releases the flock


# ----------------------------------------------------------------------------
# Reading
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class StoredResults:
    """The contents of a results directory, sorted by replicate index.

    Attributes
    ----------
    directory : str
        The results directory.
    manifest : dict
        The parsed ``manifest.json``.
    columns : tuple of str
        The result columns (without ``replicate``).
    replicates : tuple of int
        Stored replicate indices, ascending.
    records : tuple of dict
        One record per stored replicate, in the order of ``replicates``.
    """

    directory: str
    manifest: dict
    columns: tuple
    replicates: tuple
    records: tuple

    def column(self, name: str) -> np.ndarray:
        """One result column as an array, in replicate order."""
        if name == INDEX_COLUMN:
            return np.asarray(self.replicates, dtype=np.int64)
        if name not in self.columns:
            raise KeyError(f"no column {name!r}; columns are {list(self.columns)}")
        return np.asarray([r[name] for r in self.records])

    def missing(self, n_replicates: int) -> list:
        """Indices below ``n_replicates`` that are not stored yet."""
        have = set(self.replicates)
        return [i for i in range(n_replicates) if i not in have]

    def to_dict(self) -> dict:
        return {"directory": self.directory, "manifest": self.manifest, "columns": list(self.columns),
                "replicates": list(self.replicates), "records": [dict(r) for r in self.records]}


def read_results(directory) -> StoredResults:
    """Read a results directory without modifying it (a torn last line is ignored).

    Raises
    ------
    StoreError
        If it is not a rovsim results directory or its table is corrupted.
    """
    d = Path(directory)
    path = d / MANIFEST_NAME
    if not path.is_file():
        raise StoreError(f"{d} is not a rovsim results directory (no {MANIFEST_NAME})")
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise StoreError(f"{path}: cannot read the manifest ({exc})") from None
    table = d / TABLE_NAME
    data = table.read_bytes() if table.exists() else b""
    columns, records, _ = _parse_table(data, str(table))
    order = sorted(records)
    return StoredResults(str(d), manifest, tuple(columns[1:]) if columns else (), tuple(order), tuple(records[i] for i in order))

