"""Student ids (issue 24, item 3): distinct for distinct names, a function of the names alone,
one row per student; and the one escaping policy of every output (item 7). No grading here:
tests/hostile_batchsafe.py grades the same names for real."""

from __future__ import annotations

import os
import signal
import unicodedata

import pytest

from harness.batch import stop
from harness.batch.submissions import find_submissions, safe_student_id, student_id
from harness.report.sanitize import clean, for_cell, for_text, spreadsheet_cell

V, F = b"#version 330 core\nvoid main() {}\n", b"#version 330 core\nout vec4 c;\nvoid main() { c = vec4(1); }\n"


def _folder(root, name) -> None:
    d = os.path.join(os.fsencode(root), os.fsencode(name))
    os.mkdir(d)
    for n, data in ((b"a.vert", V), (b"a.frag", F)):
        with open(os.path.join(d, n), "wb") as f:
            f.write(data)


def _loose(root, stem) -> None:
    (root / f"{stem}.vert").write_bytes(V)
    (root / f"{stem}.frag").write_bytes(F)


def ids(root, notes=None) -> dict[str, str]:
    return {s.student: s.kind for s in find_submissions(root, notes=notes)}


def test_loose_files_whose_names_differ_only_once_made_safe_are_two_students(tmp_path):
    _loose(tmp_path, "a b")
    _loose(tmp_path, "a_b")
    got = find_submissions(tmp_path)
    assert len(got) == 2 and {s.student for s in got} == {"a_b", student_id("a b")}
    assert all(len(s.paths) == 2 for s in got)  # each its own pair, none merged


def test_ids_depend_on_the_name_alone(tmp_path):
    """A late hand-in named "a b" graded into the same --out later must not take a_b's row."""
    (tmp_path / "one").mkdir()
    (tmp_path / "two").mkdir()
    _loose(tmp_path / "one", "a b")
    _loose(tmp_path / "two", "a b")
    _loose(tmp_path / "two", "a_b")
    assert student_id("a b") in ids(tmp_path / "one") and student_id("a b") in ids(tmp_path / "two")
    assert ids(tmp_path / "two") == ids(tmp_path / "two")  # a rerun: the same ids


@pytest.mark.parametrize(
    "names",
    [
        [b"caf\xff", b"caf\xfe", b"caf_", b"caf"],
        ["_alice", "alice", "alice_", "alice."],
        ["-rf", "rf", "--rf"],
        ["x" * 150 + "1", "x" * 150 + "2"],
        [unicodedata.normalize("NFC", "é"), unicodedata.normalize("NFD", "é"), "e", "_"],
        ["a\x1bb", "a\u202eb", "a b", "a_b", "a\tb", "a\nb"],
    ],
)
def test_distinct_names_get_distinct_ids(tmp_path, names):
    for n in names:
        _folder(tmp_path, n)
    got = ids(tmp_path)
    assert len(got) == len(names), got
    for sid in got:
        assert sid[0] not in "-._~" and all(c.isascii() and (c.isalnum() or c in "._~-") for c in sid), sid


def test_safe_names_keep_their_id_and_others_never_start_with_a_dash():
    for n in ("alice", "Bob.Smith", "x-1", "results.csv", "a_b"):
        assert student_id(n) == n
    assert safe_student_id("-rf") == "rf" and student_id("-rf").startswith("rf~")
    assert "~" not in safe_student_id("a~b")  # a kept name never holds the harness's mark


def test_a_zip_beside_a_folder_of_one_name_are_graded_apart_with_a_note(tmp_path):
    _folder(tmp_path, "alice")
    (tmp_path / "alice.zip").write_bytes(b"PK\x05\x06" + b"\0" * 18)
    _loose(tmp_path, "alice")
    (tmp_path / "alice.rar").write_bytes(b"Rar!")
    notes: list[str] = []
    assert ids(tmp_path, notes) == {"alice": "dir", "alice~zip": "zip", "alice~files": "files", "alice~rar": "refused"}
    assert any("4 entries of one name" in n and "alice~zip" in n for n in notes), notes


def test_a_fifo_or_a_link_among_loose_files_is_one_refused_row(tmp_path):
    os.mkfifo(tmp_path / "alice.vert")
    (tmp_path / "alice.frag").write_bytes(F)
    (tmp_path / "bob.frag").write_bytes(F)
    os.symlink("bob.frag", tmp_path / "bob.vert")
    subs = {s.student: s for s in find_submissions(tmp_path)}
    assert sorted(subs) == ["alice", "bob"]
    assert subs["alice"].kind == "refused" and "not a regular file (a FIFO)" in subs["alice"].problem
    assert subs["bob"].kind == "refused" and "symbolic link" in subs["bob"].problem
    assert len(subs["alice"].paths) == 2


def test_names_that_look_alike_get_a_note(tmp_path):
    _folder(tmp_path, b"caf\xff")
    _folder(tmp_path, b"caf\\xff")
    _folder(tmp_path, "Bob")
    _folder(tmp_path, "bob")
    notes: list[str] = []
    assert len(ids(tmp_path, notes)) == 4
    alike = [n for n in notes if "look alike" in n]
    assert len(alike) == 2 and any("Bob/ as Bob" in n for n in alike), notes


# ---------------------------------------------------------------- one escaping policy (item 7)

CONTROLS = ["\x1b", "\x00", "\x07", "\x7f", "\x85", "\x9b", "\u202e", "\u2066", "\u200f", "\u061c", "\u2028", "\u2029"]


@pytest.mark.parametrize("ch", CONTROLS, ids=[f"U+{ord(c):04X}" for c in CONTROLS])
def test_no_output_carries_a_control_character_raw(ch):
    text = f"name{ch}end"
    for out in (for_cell(text), for_text(text), spreadsheet_cell(text), clean(text)):
        assert ch not in out and out.startswith("name") and out.endswith("end"), repr(out)
    assert f"\\x{ord(ch):02x}" in for_cell(text) or f"\\u{ord(ch):04x}" in for_cell(text)


def test_texts_of_several_lines_keep_line_feeds_and_tabs_but_cells_do_not():
    assert for_text("a\r\nb\tc\rd") == "a\nb\tc\\rd"
    assert for_cell("a\nb\tc") == "a\\nb\\tc"


@pytest.mark.parametrize("cell", ["=1+1", "+1", "-rf", "@SUM(A1)", "\tx", "\rx", "\uff1dx"])
def test_a_cell_a_spreadsheet_would_run_is_quoted(cell):
    out = spreadsheet_cell(cell)
    assert out.startswith("'") and out[1:] == for_cell(cell)


@pytest.mark.parametrize("cell", ["alice", "3", "a=b", "x-1", "", "'quoted"])
def test_a_plain_cell_is_kept(cell):
    assert spreadsheet_cell(cell) == cell


# ---------------------------------------------------------------- SIGINT and SIGTERM, one mechanism (item 4)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_raises_interrupted_once_and_waits_for_a_deferred_block(sig):
    with stop.stop_on_signals():
        with pytest.raises(stop.Interrupted) as caught:
            with stop.deferred():
                os.kill(os.getpid(), sig)
                finished = True  # the block is not cut short ...
        assert finished and caught.value.signum == sig  # ... and the signal is raised at its end
        os.kill(os.getpid(), sig)  # a second one while cleaning up: ignored
        with stop.deferred():
            pass
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored


def test_a_signal_outside_a_deferred_block_stops_at_once():
    with stop.stop_on_signals():
        with pytest.raises(stop.Interrupted):
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(10_000_000):  # never reached to the end
                pass
        assert stop.fired() == signal.SIGINT
