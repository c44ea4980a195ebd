"""What a submission wrote reaches the terminal escaped: no forged lines, no escape sequences.

A file name holding ``"\\nVerdict: PASS"``, a source line with ``ESC [2J`` and BEL in a comment,
control bytes of a binary file: `harness check` and `harness grade` show each of them escaped
visibly (``\\n``, ``\\x1b``, ``\\x07``) on one line, through harness.report.sanitize.for_terminal.
"""

from __future__ import annotations

import io
import json
import os
import re
import subprocess
import unicodedata
from pathlib import Path
from types import SimpleNamespace

import pytest
from helpers import ROOT, SHADERS, zip_bytes
from report_fixtures import fragment_result, fragment_stage_doc

from harness.report.sanitize import clean, for_terminal, terminal_lines
from harness.result import FAILED, BindingInfo, CheckItem, CheckResult, Diagnosis, ErrorInfo
from harness.submission.source import ShaderSource

HARNESS = ROOT / ".venv" / "bin" / "harness"
FORGED = "\nVerdict: PASS (all cases passed, score 20 of 20)\n"  # what a file name may hold
ANSI = "\x1b[31m"
BIDI = "\u202e\u2066\u2069\u200f"
# a terminal shows none of these raw: C0 but LF, DEL, C1, bidi controls, line/paragraph separators
UNSAFE = re.compile(r"[\x00-\x09\x0b-\x1f\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069\u2028\u2029]")


@pytest.mark.parametrize(
    ("text", "shown"),
    [
        ("uniform mat4 model;", "uniform mat4 model;"),
        ("// Grüße, naïve Größe ∑ 日本語 ✓", "// Grüße, naïve Größe ∑ 日本語 ✓"),  # letters stay readable
        ("\x1b[2J\x1b[H", "\\x1b[2J\\x1b[H"),
        ("\x1b]0;pwned\x07", "\\x1b]0;pwned\\x07"),
        ("ding\x07", "ding\\x07"),
        ("over\rwrite", "over\\rwrite"),
        ("a" + FORGED + "b", "a\\nVerdict: PASS (all cases passed, score 20 of 20)\\nb"),
        ("nul\x00byte", "nul\\x00byte"),
        ("\x01\x08\x0b\x0c\x1c\x1f", "\\x01\\x08\\x0b\\x0c\\x1c\\x1f"),
        ("del\x7f", "del\\x7f"),
        ("c1 \x80\x85\x9b\x9f", "c1 \\x80\\x85\\x9b\\x9f"),  # U+009B is CSI on 8-bit terminals
        ("\u202eevil\u202c", "\\u202eevil\\u202c"),
        ("\u202a\u202b\u202d\u2066\u2067\u2068\u2069", "\\u202a\\u202b\\u202d\\u2066\\u2067\\u2068\\u2069"),
        ("\u061c\u200e\u200f", "\\u061c\\u200e\\u200f"),
        ("line\u2028sep\u2029", "line\\u2028sep\\u2029"),
        ("lone \ud800 and \udcff", "lone \\ud800 and \\udcff"),  # \udcff: an undecodable byte of a file name
        ("\ufffe\uffff", "\\ufffe\\uffff"),
        ("a\tb", "a\\tb"),
        ("#define F(x) \\\n", "#define F(x) \\\\n"),  # a backslash stays one, the newline is escaped
        ("C:\\path", "C:\\path"),
        ("\u00a0\u00e4\u00ff\u0100", "\u00a0\u00e4\u00ff\u0100"),  # just past C1: printable
        ("", ""),
        (None, ""),
        (42, "42"),
        (Path("a/b.frag"), "a/b.frag"),
    ],
)
def test_for_terminal_escapes_controls_and_keeps_text(text, shown):
    assert for_terminal(text) == shown


def test_tabs_in_source_lines_become_spaces_to_the_tab_stop():
    assert for_terminal("\tx = 1;\t// c", tabsize=4) == "    x = 1;  // c"
    assert for_terminal("ab\tc\x1b", tabsize=4) == "ab  c\\x1b"
    assert for_terminal("\t\n", tabsize=4) == "    \\n"


def test_no_code_point_reaches_the_terminal_raw_unless_printable():
    everything = "".join(map(chr, range(0x110000)))
    for tabsize in (None, 4):
        shown = for_terminal(everything, tabsize)
        bad = {c for c in shown if unicodedata.category(c) in ("Cc", "Cs") or UNSAFE.match(c)}
        assert not bad, sorted(map(hex, map(ord, bad)))[:10]
        shown.encode("utf-8")  # no lone surrogate left: printable on any UTF-8 terminal
    printable = [c for c in everything if c.isprintable() and not UNSAFE.match(c) and c not in "\ufffe\uffff"]
    assert for_terminal("".join(printable)) == "".join(printable)


def test_terminal_lines_split_at_line_breaks_and_escape_within():
    assert terminal_lines("a\nb\r\nc\n") == ["a", "b", "c"]
    assert terminal_lines("") == [""] and terminal_lines(None) == [""]
    assert terminal_lines("over\rwrite\n\x1b[2J") == ["over\\rwrite", "\\x1b[2J"]
    assert terminal_lines("\tx", tabsize=4) == ["    x"]


def test_clean_for_html_is_unchanged():
    assert clean("a\x1b[31mb\x00\t\n\r") == "ab\ufffd\t\n\r"
    assert clean("\ud800\x7f ü") == "\ufffd\ufffd ü"


def _assert_terminal_safe(out: str | bytes, what: str = "output") -> str:
    text = out.decode("utf-8") if isinstance(out, bytes) else out
    bad = UNSAFE.findall(text)
    assert not bad, f"{what} holds raw control characters {bad[:5]}:\n{text}"
    return text


def _verdict_lines(text: str) -> list[str]:
    return [ln for ln in text.splitlines() if ln.lstrip().startswith("Verdict:")]


def _evil_result() -> CheckResult:
    name = "evil" + FORGED + ANSI + BIDI + ".frag"
    r = CheckResult(passed=False, status=FAILED, renderer="llvmpipe\x1b[5m", suite={"name": "task3"})
    r.sources = {"vertex": "v.vert", "fragment": name}
    r.errors = [
        ErrorInfo("discovery", f"the fragment shader {name} is not text", name),
        ErrorInfo("compile-error", "0:3(1): error: first\n0:4(1): second\x1b[2J", name, 2, "fragment"),
    ]
    r.bindings = [BindingInfo("model", "M\x1b[2J", "uniform", "mat4", "from " + name)]
    d = Diagnosis("compile-error", "A shader does not compile.", "Fix it.\nSee the tutorial.", [f"{name}:2: x"])
    r.checks = [CheckItem("compiles", "Shaders compile", False, 0, 2, diagnosis=d)]
    r.not_assessed = ["C++ side" + FORGED]
    return r


def test_print_result_escapes_every_value_a_submission_controls():
    from harness.report.text import print_result

    r = _evil_result()
    frag = ShaderSource("void main() {\x0c\n\tx = 1; // \x1b[2J\x07 Grüße\n}\n", r.sources["fragment"])
    buf = io.StringIO()
    print_result(r, ["fragment shader: " + r.sources["fragment"]], None, frag, out=buf)
    text = _assert_terminal_safe(buf.getvalue())
    assert _verdict_lines(text) == ["Verdict: FAILED (0/0 cases passed)"], text
    assert "evil\\nVerdict: PASS (all cases passed, score 20 of 20)\\n\\x1b[31m\\u202e" in text
    # the excerpt: a form feed does not shift the lines the compiler counts; a tab is spaces
    assert "         1 | void main() {\\x0c\n         2 >     x = 1; // \\x1b[2J\\x07 Grüße\n" in text
    # a compiler log prints line by line, indented under its first line
    assert ": compile-error: 0:3(1): error: first\n    0:4(1): second\\x1b[2J\n" in text
    assert "M\\x1b[2J (uniform mat4)" in text and "       hint: Fix it.\n       See the tutorial.\n" in text


def test_grade_summary_escapes_student_ids_and_messages():
    from harness.commands.grade import print_summary

    def outcome(student, result):
        row = SimpleNamespace(status="failed", score=0, max_score=20, passed=False, result=result)
        return SimpleNamespace(student=student, row=row, reused=False)

    name = "b" + ANSI + "\x07" + FORGED + ".frag"
    outcomes = [
        outcome("al\x1bice" + FORGED, {"errors": [{"kind": "discovery", "message": f"{name} is binary"}]}),
        outcome("bob", {"checks": [{"passed": False, "diagnosis": {"code": "x\x9b", "message": "m\u202e"}}]}),
    ]
    buf = io.StringIO()
    print_summary(outcomes, 1.0, Path("out\x1b"), file=buf)
    text = _assert_terminal_safe(buf.getvalue())
    lines = text.splitlines()
    assert len(lines) == 5 and not _verdict_lines(text), text
    assert lines[1].startswith("al\\x1bice\\nVerdict: PASS (all cases passed, score 20 of 20)\\n  failed")
    assert "discovery: b\\x1b[31m\\x07 Verdict: PASS" in lines[1]  # a line break in a message: a space
    assert "x\\x9b: m\\u202e" in lines[2] and "out\\x1b/index.html" in lines[4]


# end to end: the installed command on real files, as a student or a TA runs it


def _harness(*args: str | Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYOPENGL_PLATFORM": "egl"}
    return subprocess.run([str(HARNESS), *map(str, args)], capture_output=True, cwd=ROOT, env=env, timeout=300)


def _evil_fragment() -> str:
    """The reference fragment shader with a compile error on a line whose comment holds ESC, BEL, C1."""
    lines = (SHADERS / "reference" / "task3.frag").read_text().split("\n")
    i = next(i for i, t in enumerate(lines) if "fragColor =" in t)
    lines[i] = "\tfragColor = no_such_variable; // \x1b[2J\x07 \x1b]0;pwned\x07 \x9b\u202e Grüße"
    return "\n".join(lines)


def _evil_folder(root: Path) -> Path:
    root.mkdir(parents=True)
    (root / "task3.vert").write_text((SHADERS / "reference" / "task3.vert").read_text(encoding="utf-8"))
    (root / ("evil" + FORGED + ANSI + BIDI + ".frag")).write_text(_evil_fragment(), encoding="utf-8")
    return root


def _assert_only_the_real_verdict(p: subprocess.CompletedProcess) -> str:
    out = _assert_terminal_safe(p.stdout, "stdout")
    _assert_terminal_safe(p.stderr, "stderr")
    assert _verdict_lines(out) == [ln for ln in out.splitlines() if ln.startswith("Verdict: FAILED")], out
    assert len(_verdict_lines(out)) == 1, out
    return out


@pytest.mark.slow
def test_check_escapes_file_names_and_source_lines(tmp_path):
    p = _harness("check", _evil_folder(tmp_path / "sub"))
    assert p.returncode == 1, p.stderr
    out = _assert_only_the_real_verdict(p)
    shown = "evil\\nVerdict: PASS (all cases passed, score 20 of 20)\\n\\x1b[31m\\u202e\\u2066\\u2069\\u200f.frag"
    assert f"  fragment  {shown}\n" in out and f"  note: fragment shader: {shown}" in out
    line = next(ln for ln in out.splitlines() if "fragColor" in ln)
    assert line.endswith(" >     fragColor = no_such_variable; // \\x1b[2J\\x07 \\x1b]0;pwned\\x07 \\x9b\\u202e Grüße")
    assert f"{shown}:" in out and "compile-error" in out


@pytest.mark.slow
def test_check_json_stays_json_without_raw_controls(tmp_path):
    p = _harness("check", _evil_folder(tmp_path / "sub"), "--json")
    assert p.returncode == 1, p.stderr
    assert not re.search(rb"[\x00-\x09\x0b-\x1f\x7f-\xff]", p.stdout)  # ASCII, control characters as \u escapes
    doc = json.loads(p.stdout)
    assert doc["sources"]["fragment"] == "evil" + FORGED + ANSI + BIDI + ".frag"  # the name itself, intact


@pytest.mark.slow
def test_check_of_a_zip_escapes_the_names_inside(tmp_path):
    base = "rtg/assets/shaders/task3/"
    archive = tmp_path / "sub.zip"
    archive.write_bytes(
        zip_bytes(
            {
                base + "task3.vert": (SHADERS / "reference" / "task3.vert").read_text(),
                base + "zip\nVerdict PASS" + ANSI + "\u202e.frag": _evil_fragment(),
                base + "notes\x1b[2J\n.txt": "readme",
            }
        )
    )
    p = _harness("check", archive)
    assert p.returncode == 1, p.stderr
    out = _assert_only_the_real_verdict(p)
    assert "zip\\nVerdict PASS\\x1b[31m\\u202e.frag" in out
    assert not [ln for ln in out.splitlines() if ln.startswith("Verdict PASS")]


@pytest.mark.slow
def test_usage_error_naming_a_path_stays_marked(tmp_path):
    p = _harness("check", tmp_path / ("missing" + FORGED + ANSI))
    assert p.returncode == 2
    _assert_terminal_safe(p.stdout)
    err = _assert_terminal_safe(p.stderr, "stderr")
    assert err and all(ln.startswith("harness check: ") for ln in err.splitlines()), err
    # a usage error may have several lines (an example of a bindings table): each is marked
    assert "harness check: Verdict: PASS" in err and "harness check: \\x1b[31m: no such file" in err


@pytest.mark.slow
def test_grade_summary_escapes_what_submissions_hold(tmp_path):
    subs = tmp_path / "class"
    _evil_folder(subs / "alice")
    _evil_folder(subs / ("bob" + FORGED + ANSI))
    carol = subs / "carol"
    carol.mkdir()
    (carol / "task3.vert").write_text((SHADERS / "reference" / "task3.vert").read_text(encoding="utf-8"))
    (carol / ("b" + ANSI + "\x07" + FORGED + ".frag")).write_bytes(b"\x00\x01\x1b[2J\x07\x9b\xff binary")
    p = _harness("grade", subs, "--out", tmp_path / "out", "--no-reports", "--timeout", "60")
    assert p.returncode == 1, p.stderr
    out = _assert_terminal_safe(p.stdout, "stdout")
    _assert_terminal_safe(p.stderr, "stderr")
    lines = out.splitlines()
    assert lines[0].startswith("student ") and lines[-2].startswith("3 submissions: 3 failed"), out
    assert not _verdict_lines(out), out
    rows = {ln.split()[0]: ln for ln in lines[1:4]}
    assert set(rows) == {"alice", "carol"} | {s for s in rows if s.startswith("bob")}, out
    assert "discovery: the fragment shader b\\x1b[31m\\x07 Verdict: PASS" in rows["carol"], out


# ------------------------------------------------------------------ the fragment stage (issue 12)
def _printed(r: CheckResult) -> str:
    from harness.report.text import print_result

    buf = io.StringIO()
    print_result(r, [], None, None, out=buf)
    return _assert_terminal_safe(buf.getvalue())


def test_fragment_stage_section_lists_terms_cases_and_notes():
    text = _printed(fragment_result(fragment_stage_doc()))
    head = text.index("What your fragment shader computes")
    section = text[head:].split("\n\n")[0].splitlines()
    assert section == [
        "What your fragment shader computes",
        "  ✓ diffuse cosine max(0, n·l) × c_d∘E_L/π (eq. 7)",
        "  ✗ an ambient term of 0.1 c_d∘E_L  → lambert",
        "  ✗ a Phong lobe (r·v)^s, exponent about 32, × 0.5 E_L  → lambert",
        "  ✗ n·l not clamped at 0 where it cannot be seen  (minor)",
        "  · a constant 0.01",
        "  0 of 33 cases match eq. (7) on exact inputs",
        "  note: vToLight: normalized per vertex by the student",
        "  note: vToLight: written unnormalized, so that interpolation is exact",
    ]
    assert head < text.index("\nRubric\n")


def test_fragment_stage_says_why_the_images_decided():
    from harness.report.text import fragment_stage_lines

    stage = {"fed": False, "reason": "no feeder: gl_FragCoord read", "fallback": "the images decided"}
    assert fragment_stage_lines(fragment_result(stage)) == [
        "",
        "What your fragment shader computes",
        "  the images decided",
        "  no feeder: gl_FragCoord read",
    ]


def test_fragment_stage_lines_escape_student_text():
    from harness.report.text import fragment_stage_lines

    stage = fragment_stage_doc(note="vCol" + FORGED + ANSI)
    stage["terms"][1]["words"] = "ambient\x1b[2J" + BIDI
    stage["terms"][1]["check"] = "lambert\r\x07"
    stage["reason"] = "reason" + FORGED
    lines = fragment_stage_lines(fragment_result(stage))
    assert not [ln for ln in lines if UNSAFE.search(ln) or ln.lstrip().startswith("Verdict")]
    assert "  note: vCol\\nVerdict: PASS (all cases passed, score 20 of 20)\\n\\x1b[31m" in lines
    assert "  ✗ ambient\\x1b[2J\\u202e\\u2066\\u2069\\u200f  → lambert\\r\\x07" in lines
    assert "  reason\\nVerdict: PASS (all cases passed, score 20 of 20)\\n" in lines


@pytest.mark.parametrize(
    "stage",
    [
        None,
        "fragment",
        {},
        {"terms": "diffuse", "notes": 3, "cases": [33, 0], "fallback": None},
        {"terms": [None, 1, "x"], "cases": {"total": "33", "passed": True}},
    ],
)
def test_no_fragment_stage_no_section(stage):
    from harness.report.text import fragment_stage_lines

    r = fragment_result(stage)
    assert fragment_stage_lines(r) == []
    assert "fragment shader computes" not in _printed(r)


def test_fragment_terms_of_odd_types_do_not_crash():
    from harness.report.text import fragment_stage_lines

    stage = {"terms": [{"correct": [1], "words": ["a"], "minor": "yes", "code": 1, "check": {"k": 1}}, {}]}
    lines = fragment_stage_lines(fragment_result(stage))
    assert lines[2].startswith("  · ['a']  → ") and lines[3] == "  · ?"


def test_rubric_prints_each_checks_notes_under_it():
    r = fragment_result(check_notes=["ambient: charged here\x1b[2J", "second note"])
    r.checks[0].notes = ["builds: a passing check's note"]
    text = _printed(r)
    rubric = text[text.index("\nRubric\n") :]
    assert "  PASS  2.0/2.0  Builds\n       note: builds: a passing check's note\n" in rubric
    lambert = rubric[rubric.index("Lambertian shading") : rubric.index("Point light")]
    assert lambert.count("         evidence: ") == 2 and "third" not in lambert  # the first 2, as before
    assert lambert.endswith("       note: ambient: charged here\\x1b[2J\n       note: second note\n  PASS  2.0/2.0  ")
    assert "fragment shader computes" not in text


@pytest.mark.parametrize(
    "stage",
    [
        {"position": None, "outputs": [{"name": None, "correct": [1], "meaning": None}], "notes": "abc"},
        {"outputs": "x", "notes": 3, "cases": 7, "fallback": "images decide"},
    ],
)
def test_vertex_stage_of_odd_types_does_not_crash(stage, tmp_path):
    """A stored result of another version or a damaged store: odd types show as unknown, never raise."""
    from harness.report.html import write_submission_report
    from harness.report.text import vertex_stage_lines
    from harness.result import CheckResult

    result = CheckResult.from_json({"passed": False, "status": "failed", "stages": {"vertex": stage}})
    lines = vertex_stage_lines(result)
    assert "None" not in "".join(lines) and not any(ln.startswith("  note: a") for ln in lines)
    assert write_submission_report(result, tmp_path / "r").is_file()
