"""The batch's results store: one SQLite row per submission, written as each one finishes.

The database (``OUT/results.sqlite``) runs in WAL mode and each row is one transaction, so a
batch killed part-way loses at most the submissions in flight. ``--resume`` skips a
submission whose content hash, harness version, suite hash and grading options are those of
its stored row; ``attempts`` counts how often a submission was graded and ``graded_at`` says
when, so a test can tell that nothing was regraded.
"""

from __future__ import annotations

import json
import math
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.batch.names import readable, readable_name
from harness.batch.stop import DiskFull, disk_full
from harness.errors import UsageError
from harness.result import CheckResult, ErrorInfo
from harness.status import Status

SCHEMA_VERSION = 1
DB_NAME = "results.sqlite"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS submissions (
    student TEXT PRIMARY KEY,
    source TEXT NOT NULL,              -- the submission's path as given
    content_hash TEXT NOT NULL,
    harness_version TEXT NOT NULL,
    suite_hash TEXT NOT NULL,
    options_hash TEXT NOT NULL,
    status TEXT NOT NULL,              -- passed / failed / error / timeout / crashed
    passed INTEGER NOT NULL,
    score REAL NOT NULL,
    max_score REAL NOT NULL,
    main_diagnosis TEXT,               -- code of the first failed check's diagnosis, or error kind
    result_json TEXT NOT NULL,         -- CheckResult.to_json(): checks, diagnoses, errors, timings
    notes_json TEXT NOT NULL,          -- discovery and unpacking notes
    timings_json TEXT NOT NULL,        -- wall-clock seconds of the whole task, worker id
    report_path TEXT,                  -- relative to the output folder
    graded_at REAL NOT NULL,           -- unix time the row was written
    attempts INTEGER NOT NULL DEFAULT 1
);
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
"""


@dataclass
class Row:
    student: str
    source: str
    content_hash: str
    harness_version: str
    suite_hash: str
    options_hash: str
    status: str
    passed: bool
    score: float
    max_score: float
    main_diagnosis: str | None
    result: dict[str, Any]
    notes: list[str]
    timings: dict[str, Any]
    report_path: str | None
    graded_at: float
    attempts: int


_COLUMNS = (
    "student, source, content_hash, harness_version, suite_hash, options_hash, status, passed, "
    "score, max_score, main_diagnosis, result_json, notes_json, timings_json, report_path, "
    "graded_at, attempts"
)


class Store:
    def __init__(self, out_dir: str | Path):
        self.path = Path(out_dir) / DB_NAME
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.db = sqlite3.connect(self.path, timeout=30, isolation_level=None)
        try:
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=NORMAL")
            self.db.executescript(_SCHEMA)
            self.db.execute("INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
        except sqlite3.DatabaseError as e:  # another file, or damaged: the TA's to move, never guessed at
            self.db.close()
            if disk_full(e):
                raise DiskFull(DB_NAME) from None
            raise UsageError(
                f"{self.path}: not a readable results store ({e}); move it away to start afresh, "
                "or choose another --out"
            ) from None

    def close(self) -> None:
        self.db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def put(
        self,
        student: str,
        source: str,
        content_hash: str,
        harness_version: str,
        suite_hash: str,
        options_hash: str,
        result: dict[str, Any],
        notes: list[str],
        timings: dict[str, Any],
        report_path: str | None,
    ) -> Row:
        """Write (or overwrite) one submission's row in its own transaction.

        Every text is stored as UTF-8: a name that was not (a folder named ``b"\\xff"``) in
        its escaped form (:func:`harness.batch.names.readable_name`), so one student's file
        names can never stop the batch."""
        student, source = readable_name(student), readable_name(source)
        report_path = report_path and readable_name(report_path)
        result_json = json.dumps(result, sort_keys=True)
        if "\\ud" in result_json:  # a surrogate, or a false alarm (an astral character, a "\\ud" in a text)
            result = readable(result)
            result_json = json.dumps(result, sort_keys=True)
        notes, timings = readable(notes), readable(timings)
        diag = main_diagnosis_code(result)
        now = time.time()
        try:
            self._write(
                (
                    student,
                    source,
                    content_hash,
                    harness_version,
                    suite_hash,
                    options_hash,
                    result.get("status", "error"),
                    int(bool(result.get("passed"))),
                    float(result.get("score") or 0.0),
                    float(result.get("max_score") or 0.0),
                    diag,
                    result_json,
                    json.dumps(notes),
                    json.dumps(timings, sort_keys=True),
                    report_path,
                    now,
                )
            )
        except sqlite3.Error as e:
            if disk_full(e):  # the row is not stored (its transaction rolled back); the earlier ones are
                raise DiskFull(f"{DB_NAME} (the row of {student})") from None
            raise
        return self.get(student)  # type: ignore[return-value]

    def _write(self, values: tuple) -> None:
        with self.db:  # BEGIN ... COMMIT
            self.db.execute("BEGIN IMMEDIATE")
            self.db.execute(
                f"INSERT INTO submissions ({_COLUMNS}) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,1) "
                "ON CONFLICT(student) DO UPDATE SET source=excluded.source, content_hash=excluded.content_hash, "
                "harness_version=excluded.harness_version, suite_hash=excluded.suite_hash, "
                "options_hash=excluded.options_hash, status=excluded.status, passed=excluded.passed, "
                "score=excluded.score, max_score=excluded.max_score, main_diagnosis=excluded.main_diagnosis, "
                "result_json=excluded.result_json, notes_json=excluded.notes_json, "
                "timings_json=excluded.timings_json, report_path=excluded.report_path, "
                "graded_at=excluded.graded_at, attempts=submissions.attempts + 1",
                values,
            )

    def get(self, student: str) -> Row | None:
        cur = self.db.execute(f"SELECT {_COLUMNS} FROM submissions WHERE student = ?", (student,))
        r = cur.fetchone()
        return _row(r) if r else None

    def all(self) -> list[Row]:
        cur = self.db.execute(f"SELECT {_COLUMNS} FROM submissions ORDER BY student")
        return [_row(r) for r in cur.fetchall()]

    def is_current(
        self, student: str, content_hash: str, harness_version: str, suite_hash: str, options_hash: str
    ) -> Row | None:
        """The stored row when it can be reused as is; harness problems and time-outs are regraded
        (the status policy)."""
        row = self.get(student)
        if (
            row
            and (row.content_hash, row.harness_version, row.suite_hash, row.options_hash)
            == (content_hash, harness_version, suite_hash, options_hash)
            and not Status.of(row.status).policy.regrade_on_resume
        ):
            return row
        return None


def _text(v: Any) -> str:
    if isinstance(v, bytes):  # a column written by something else than this module
        return readable_name(v.decode("utf-8", "surrogateescape"))
    return "" if v is None else str(v)


def _number(v: Any) -> float | None:
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _json(v: Any, kind: type) -> Any:
    doc = json.loads(_text(v))
    if not isinstance(doc, kind):
        raise ValueError(f"a {type(doc).__name__}, not a {kind.__name__}")
    return doc


def _row(r) -> Row:
    """The stored row as a :class:`Row`. A row damaged in the file (a result that is not JSON, or
    not a result; a score that is not a number) is that student's error row, the harness's fault
    (status ``error``, so ``--resume`` grades it again), never a reason to lose the class."""
    student = _text(r[0])
    damaged: list[str] = []
    try:
        result = _json(r[11], dict)
        CheckResult.from_json(result)  # every output rebuilds it: it must be one
    except Exception as e:
        damaged.append(f"result_json: {type(e).__name__}: {str(e)[:120]}")
        result = None
    notes: list[Any] = []
    timings: dict[str, Any] = {}
    try:
        notes = _json(r[12], list)
    except Exception as e:
        damaged.append(f"notes_json: {type(e).__name__}")
    try:
        timings = _json(r[13], dict)
    except Exception as e:
        damaged.append(f"timings_json: {type(e).__name__}")
    score, max_score, graded_at = _number(r[8]), _number(r[9]), _number(r[15])
    if score is None or max_score is None:
        damaged.append("score: not a number")
    attempts = int(_number(r[16]) or 1)
    status = _text(r[6])
    diagnosis = None if r[10] is None else _text(r[10])
    if result is None or score is None or max_score is None:
        message = (
            f"the stored result of {student} in {DB_NAME} is damaged ({'; '.join(damaged)}); "
            "not the student's fault: `harness grade --resume` grades this submission again"
        )
        result = CheckResult(passed=False, status=Status.ERROR, errors=[ErrorInfo("harness", message)]).to_json()
        status, score, max_score, diagnosis = Status.ERROR.value, 0.0, 0.0, "harness"
        notes = [*notes, message] if isinstance(notes, list) else [message]
    elif damaged:
        notes = [*notes, f"damaged in {DB_NAME}, left out: {'; '.join(damaged)}"]
    return Row(
        student,
        _text(r[1]),
        _text(r[2]),
        _text(r[3]),
        _text(r[4]),
        _text(r[5]),
        status,
        bool(r[7]) and status != Status.ERROR.value,
        score,
        max_score,
        diagnosis,
        result,
        notes,
        timings,
        None if r[14] is None else _text(r[14]),
        graded_at or 0.0,
        attempts,
    )


def main_diagnosis_code(result: dict[str, Any]) -> str | None:
    for c in result.get("checks") or []:
        if not c.get("passed") and c.get("diagnosis"):
            return c["diagnosis"].get("code")
    errs = result.get("errors") or []
    if errs:
        return errs[0].get("kind")
    return None
