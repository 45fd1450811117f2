"""The typed replicate record (rovsim/analysis/record.py): one vocabulary, one row format, old rows read."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rovsim.analysis.record import (STATUSES, RecordFormatError, ReplicateRecord, check_resumable, records_from_rows,
                                    row_format)
from rovsim.errors import RovsimError
from rovsim.planning.plan import make_plan
from rovsim.runtime.store import ResultsStore
from rovsim.sim.mission.executor import MissionParams, mission_replicate
from rovsim.sim.mission.failures import failure_replicate

from _plan_helpers import tiny


def _record(status):
    t = 3600.0 if status == "ok" else None
    return ReplicateRecord(status, t, 0 if status == "ok" else 2, 1234.5, 7 if status == "blocked" else None,
                           {"travel_time_s": 99.0, "count.bm": 3})


def test_the_vocabulary_is_the_six_statuses_in_code_order():
    assert STATUSES == ("ok", "diverged", "blocked", "unresolved", "failed", "incomplete")


@pytest.mark.parametrize("status", ["ok", "diverged", "blocked", "unresolved", "failed", "incomplete"])
def test_round_trip_through_the_flat_row(status):
    rec = _record(status)
    row = rec.to_row()
    # the row holds scalars only (what the store can hold), the record's columns first
    assert list(row)[:5] == ["status_code", "mission_time_s", "n_failed_robots", "driven_distance_m", "certificate"]
    assert all(isinstance(v, (int, float)) for v in row.values())
    assert row["status_code"] == STATUSES.index(status)
    back = ReplicateRecord.from_row(row)
    assert back == rec
    if status == "ok":
        assert back.completion_time == 3600.0 and back.finished
    else:  # no time: None in the record, NaN in the row
        assert back.completion_time is None and math.isnan(row["mission_time_s"]) and not back.finished
    assert row["certificate"] == (7 if status == "blocked" else -1)


def test_a_replicate_that_did_not_finish_cannot_carry_a_time():
    with pytest.raises(RecordFormatError, match="completion_time=inf is not allowed for status 'blocked'"):
        ReplicateRecord("blocked", math.inf)
    with pytest.raises(RecordFormatError, match="completion_time=None is not allowed for status 'ok'"):
        ReplicateRecord("ok", None)
    with pytest.raises(RecordFormatError, match="status='stuck' is not allowed; allowed: ok, diverged, blocked"):
        ReplicateRecord("stuck", None)
    with pytest.raises(RecordFormatError, match="only 'blocked' has one"):
        ReplicateRecord("diverged", None, certificate=3)
    with pytest.raises(RecordFormatError, match="status_code=9 is not allowed"):
        ReplicateRecord.from_row(dict(_record("ok").to_row(), status_code=9))


def test_failure_free_and_failures_replicates_give_the_same_fields(table43):
    m = tiny(n_paths=2, sites=2)
    plan = make_plan(m, 2, 0.7, "natural")
    p = MissionParams(plan, table43, m)
    child = np.random.SeedSequence(5)
    plain = ReplicateRecord.from_row(mission_replicate(child, p))
    with_failures = ReplicateRecord.from_row(failure_replicate(child, p))  # every rate zero: the same traverses
    assert plain.status == with_failures.status == "ok"
    # the same mission driven by both executors: same time, same distance, no robot lost
    assert plain.completion_time == pytest.approx(with_failures.completion_time, rel=1e-12)
    assert plain.driven_distance == pytest.approx(with_failures.driven_distance, rel=1e-12)
    assert plain.n_failed_robots == with_failures.n_failed_robots == 0
    assert plain.certificate is None and with_failures.certificate is None


def test_executor_rows_round_trip(table43):
    m = tiny(n_paths=1, sites=3)
    p = MissionParams(make_plan(m, 1, 0.7, "natural"), table43, m, max_extra_factor=1e-9)  # diverges at once
    row = mission_replicate(np.random.SeedSequence(1), p)
    rec = ReplicateRecord.from_row(row)
    assert rec.status == "diverged" and rec.completion_time is None and rec.n_failed_robots == 1
    assert rec.to_row().keys() == row.keys()
    assert all(rec.to_row()[k] == v or (math.isnan(v) and math.isnan(rec.to_row()[k])) for k, v in row.items())


def test_old_rows_load():
    # a failure-free row of the old format: inf time, status_code 2 = blocked, n_failed_robots
    old = {"completion_time_s": math.inf, "last_robot": 0, "ok": 0, "status_code": 2, "n_failed_robots": 3,
           "travel_time_s": 0.0, "driven_distance_m": 12.5}
    assert row_format(old) == "old-no-failures"
    rec = ReplicateRecord.from_row(old)
    assert (rec.status, rec.completion_time, rec.n_failed_robots, rec.driven_distance) == ("blocked", None, 3, 12.5)
    assert rec.details == {"last_robot": 0, "ok": 0, "travel_time_s": 0.0}
    done = ReplicateRecord.from_row(dict(old, completion_time_s=100.0, status_code=0, n_failed_robots=0, ok=1))
    assert done.status == "ok" and done.completion_time == 100.0
    # a row of the old executor with failures: NaN time, complete, n_failed
    oldf = {"completion_time_s": math.nan, "complete": 0, "end_time_s": 50.0, "n_failed": 2, "driven_distance_m": 9.0}
    assert row_format(oldf) == "old-failures"
    rec = ReplicateRecord.from_row(oldf)
    assert (rec.status, rec.completion_time, rec.n_failed_robots) == ("incomplete", None, 2)
    assert records_from_rows([oldf])[0] == rec
    with pytest.raises(RecordFormatError, match="not a replicate row: columns .* are missing"):
        ReplicateRecord.from_row({"x": 1.0})


def test_resuming_an_old_store_is_refused_with_what_to_do(tmp_path):
    d = tmp_path / "sim" / "team_02"
    old = {"completion_time_s": 10.0, "last_robot": 0, "ok": 1, "status_code": 0, "n_failed_robots": 0,
           "driven_distance_m": 1.0}
    with ResultsStore.open(d, {"work_fn": "x"}) as st:
        st.append([(0, old), (1, old)])
    check_resumable(d, 2)  # every replicate stored: the old rows are read, nothing is appended
    with pytest.raises(RovsimError) as err:
        check_resumable(d, 5)
    msg = str(err.value)
    assert str(d) in msg and "old row format" in msg and "new --out directory" in msg
    check_resumable(tmp_path / "none", 5)  # no store yet: nothing to check
