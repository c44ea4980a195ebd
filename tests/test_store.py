"""The batch store: rows survive a kill, and --resume reuses exactly what the status policy keeps."""

from __future__ import annotations

import json
import os

import pytest

from harness.batch.store import Store
from harness.status import Status

KEY = ("hash-of-content", "0.1.0", "suite-hash", "options-hash")


@pytest.mark.parametrize("status", list(Status))
def test_resume_reuses_a_row_unless_its_status_is_regraded(tmp_path, status):
    store = Store(tmp_path)
    try:
        doc = {"status": str(status), "passed": status == Status.PASSED, "score": 0.0, "max_score": 20.0}
        store.put("alice", "alice.zip", *KEY, doc, [], {}, None)
        kept = store.is_current("alice", *KEY)
        assert (kept is None) == status.policy.regrade_on_resume
        if kept is not None:
            assert kept.status == status
    finally:
        store.close()


def test_a_changed_key_is_always_regraded(tmp_path):
    store = Store(tmp_path)
    try:
        store.put(
            "bob", "bob.zip", *KEY, {"status": "passed", "passed": True, "score": 20.0, "max_score": 20.0}, [], {}, None
        )
        assert store.is_current("bob", *KEY) is not None
        for i in range(len(KEY)):
            changed = list(KEY)
            changed[i] += "-changed"
            assert store.is_current("bob", *changed) is None
    finally:
        store.close()


def test_an_unknown_stored_status_is_a_harness_problem_not_a_pass():
    assert Status.of("weird") == Status.ERROR and Status.of("weird").harness_fault
    assert Status.of("passed") == Status.PASSED and not Status.PASSED.harness_fault


def test_a_name_that_is_not_utf8_is_stored_escaped(tmp_path):
    """A folder named b"\\xff\\xfe" reaches the store as lone surrogates (surrogateescape); the
    row keeps a readable escaped form instead of raising UnicodeEncodeError."""
    source = str(tmp_path) + "/" + os.fsdecode(b"\xff\xfe")
    doc = {
        "status": "failed",
        "passed": False,
        "errors": [{"kind": "discovery", "message": os.fsdecode(b"the shader \xfe.frag is not text")}],
        "sources": {os.fsdecode(b"\xff"): os.fsdecode(b"a\xff.frag")},
    }
    with Store(tmp_path) as store:
        row = store.put("xff_xfe", source, *KEY, doc, [os.fsdecode(b"note \xff")], {}, None)
        assert row.source == str(tmp_path) + "/\\xff\\xfe"
        assert row.result["errors"][0]["message"] == "the shader \\xfe.frag is not text"
        assert row.result["sources"] == {"\\xff": "a\\xff.frag"} and row.notes == ["note \\xff"]
        json.dumps(row.result, ensure_ascii=False).encode("utf-8")  # every output can write it


# ---------------------------------------------------------------- damaged rows (issue 24, item 3)

GOOD = {"status": "passed", "passed": True, "score": 20.0, "max_score": 20.0}


def _class_with_damage(tmp_path, column: str, value) -> None:
    import sqlite3

    with Store(tmp_path) as store:
        for s in ("alice", "bob", "carol"):
            store.put(s, f"{s}.zip", *KEY, GOOD, ["a note"], {"total_s": 1.0}, None)
    db = sqlite3.connect(tmp_path / "results.sqlite")
    with db:
        db.execute(f"UPDATE submissions SET {column} = ? WHERE student = 'bob'", (value,))
    db.close()


DAMAGE = [
    ("result_json", "{not json"),
    ("result_json", "[]"),
    ("result_json", '"a string"'),
    ("result_json", "null"),
    ("result_json", '{"checks": "nope"}'),
    ("result_json", '{"errors": [{"kind": "compile-error"}]}'),  # an ErrorInfo without its message
    ("result_json", '{"cases": [{"id": 1, "unknown_field": 2}]}'),
    ("result_json", b"\xff\xfe{"),
    ("result_json", ""),
    ("score", "abc"),
    ("max_score", "nan"),
]


@pytest.mark.parametrize("column, value", DAMAGE, ids=[f"{c}={v!r}" for c, v in DAMAGE])
def test_a_damaged_row_is_that_students_error_row(tmp_path, column, value):
    _class_with_damage(tmp_path, column, value)
    with Store(tmp_path) as store:
        rows = {r.student: r for r in store.all()}
        assert sorted(rows) == ["alice", "bob", "carol"]
        bob = rows["bob"]
        assert bob.status == "error" and not bob.passed and bob.main_diagnosis == "harness"
        assert Status.of(bob.status).harness_fault  # not the student's fault
        assert "damaged" in bob.result["errors"][0]["message"] and "--resume" in bob.result["errors"][0]["message"]
        assert store.is_current("bob", *KEY) is None  # --resume grades it again
        assert store.is_current("alice", *KEY) is not None and rows["alice"].status == "passed"


@pytest.mark.parametrize("column", ["notes_json", "timings_json"])
def test_damaged_notes_or_timings_keep_the_verdict(tmp_path, column):
    _class_with_damage(tmp_path, column, "{broken")
    with Store(tmp_path) as store:
        bob = store.get("bob")
    assert bob.status == "passed" and bob.score == 20.0
    assert any("damaged" in n for n in bob.notes)


def test_every_output_is_written_around_a_damaged_row(tmp_path):
    from harness.commands.grade import write_outputs

    _class_with_damage(tmp_path, "result_json", "{not json")
    written: list[str] = []
    rows = write_outputs(tmp_path, reports=True, written=written)
    assert written == ["results.csv", "junit.xml", "gradescope/", "index.html"]
    assert [r.student for r in rows] == ["alice", "bob", "carol"]
    table = (tmp_path / "results.csv").read_text(encoding="utf-8")
    assert "bob,error,0," in table and "damaged" in table
    for s in ("alice", "bob", "carol"):
        doc = json.loads((tmp_path / "gradescope" / s / "results.json").read_text(encoding="utf-8"))
        assert ("damaged" in json.dumps(doc)) == (s == "bob")
    assert 'classname="bob"' in (tmp_path / "junit.xml").read_text(encoding="utf-8")


def test_a_full_disk_while_storing_is_disk_full_and_keeps_the_earlier_rows(tmp_path, monkeypatch):
    """SQLite's "database or disk is full" is DiskFull naming the row; the rows before stay. (The real
    full disk, a tmpfs, is in tests/hostile_batchsafe.py.)"""
    import sqlite3

    from harness.batch.stop import DiskFull, disk_full

    with Store(tmp_path) as store:
        store.put("alice", "a", *KEY, GOOD, [], {}, None)
        store.db.execute("PRAGMA max_page_count = 1")  # the file cannot grow: SQLITE_FULL
        with pytest.raises(DiskFull, match="the row of bob"):
            store.put("bob", "b", *KEY, {**GOOD, "notes": "x" * 100_000}, [], {}, None)
    with Store(tmp_path) as store:
        assert [r.student for r in store.all()] == ["alice"]
    assert disk_full(OSError(28, "No space left on device")) and not disk_full(OSError(13, "denied"))
    assert disk_full(sqlite3.OperationalError("database or disk is full"))
