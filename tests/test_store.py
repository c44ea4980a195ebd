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
