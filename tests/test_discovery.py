"""Finding the shader pair in a submission (no GL needed)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from helpers import fifo, zip_bytes

from harness.submission.candidates import strip_comments
from harness.submission.discovery import DiscoveryError, classify, discover, find_candidates, load_submission

VERT = """#version 330 core
in vec3 position;
uniform mat4 mvp;
void main() { gl_Position = mvp * vec4(position, 1.0); }
"""
FRAG = """#version 330 core
out vec4 color;
void main() { color = vec4(1.0); }
"""
FRAG_OLD = """#version 120
void main() { gl_FragColor = vec4(1.0); }
"""


def write(root: Path, files: dict[str, str | bytes]) -> Path:
    for name, text in files.items():
        p = root / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return root


def test_classify():
    assert classify(VERT) == "vertex"
    assert classify(FRAG) == "fragment"
    assert classify(FRAG_OLD) == "fragment"
    assert classify("// gl_Position mentioned in a comment\n" + FRAG) == "fragment"
    assert classify("vec3 helper(vec3 x) { return x; }") is None  # an include, not a shader


def test_by_extension(tmp_path):
    write(tmp_path, {"rtg/assets/shaders/task3/task3.vert": VERT, "rtg/assets/shaders/task3/task3.frag": FRAG})
    v, f, notes = discover(tmp_path)
    assert v.path == "rtg/assets/shaders/task3/task3.vert" and f.path.endswith("task3.frag")
    assert v.text == VERT and v.line_map is None
    assert any("vertex shader: rtg/assets/shaders/task3/task3.vert" in n for n in notes)


@pytest.mark.parametrize(
    "vname,fname", [("s.vs", "s.fs"), ("s.vsh", "s.fsh"), ("a.glsl", "b.glsl"), ("basic_v.shader", "basic_f.shader")]
)
def test_other_names(tmp_path, vname, fname):
    write(tmp_path, {vname: VERT, fname: FRAG})
    v, f, _ = discover(tmp_path)
    assert (v.path, f.path) == (vname, fname)


def test_content_decides_generic_names(tmp_path):
    write(
        tmp_path,
        {"shaders/one.glsl": FRAG, "shaders/two.glsl": VERT, "shaders/common.glsl": "float sq(float x){return x*x;}"},
    )
    v, f, notes = discover(tmp_path)
    assert v.path == "shaders/two.glsl" and f.path == "shaders/one.glsl"
    assert any("content" in n for n in notes)


def test_preference_task3_then_shortest(tmp_path):
    write(
        tmp_path,
        {
            "rtg/assets/shaders/task2/task2.vert": VERT,
            "rtg/assets/shaders/task2/task2.frag": FRAG,
            "rtg/assets/shaders/task3/task3.vert": VERT,
            "rtg/assets/shaders/task3/task3.frag": FRAG,
            "rtg/assets/shaders/task3/old/backup_task3.vert": VERT,
            "rtg/assets/shaders/task3/old/backup_task3.frag": FRAG,
        },
    )
    v, f, notes = discover(tmp_path)
    assert v.path == "rtg/assets/shaders/task3/task3.vert"
    assert f.path == "rtg/assets/shaders/task3/task3.frag"
    assert any("chosen over 2 other candidate" in n and "task3" in n for n in notes)
    v, f, _ = discover(tmp_path, preference=("task2",))
    assert v.path.endswith("task2.vert")
    v, f, _ = discover(tmp_path, preference="old")
    assert v.path.endswith("backup_task3.vert")


def test_ambiguous_pair_is_a_clear_error(tmp_path):
    write(tmp_path, {"a/x.vert": VERT, "a/x.frag": FRAG, "b/x.vert": VERT, "b/x.frag": FRAG})
    with pytest.raises(DiscoveryError) as e:
        discover(tmp_path)
    msg = str(e.value)
    assert "a/x.vert" in msg and "b/x.vert" in msg and "--prefer" in msg


def test_missing_fragment(tmp_path):
    write(tmp_path, {"src/main.cpp": "int main(){}", "shaders/task3.vert": VERT})
    with pytest.raises(DiscoveryError) as e:
        discover(tmp_path)
    msg = str(e.value)
    assert "no fragment shader" in msg and "shaders/task3.vert" in msg and ".frag" in msg


def test_nothing_found(tmp_path):
    write(tmp_path, {"README.md": "hello"})
    with pytest.raises(DiscoveryError, match="found no shader files"):
        discover(tmp_path)


def test_raw_strings_in_cpp(tmp_path):
    cpp = (
        "#include <cstdio>\n"
        'static const char* vs = R"(\n' + VERT + ')";\n'
        'static const char* fs = R"glsl(' + FRAG + ')glsl";\n'
        'static const char* other = R"(not a shader)";\n'
    )
    write(tmp_path, {"rtg/src/task3/main.cpp": cpp})
    v, f, notes = discover(tmp_path)
    assert v.path == f.path == "rtg/src/task3/main.cpp"
    assert "gl_Position" in v.text and "color = vec4" in f.text
    # line 1 of the vertex text is the rest of the R"( line (line 2), #version is line 3
    assert v.origin(2) == ("rtg/src/task3/main.cpp", 3)
    fs_line = cpp.split("\n").index('static const char* fs = R"glsl(#version 330 core') + 1
    assert f.origin(1) == ("rtg/src/task3/main.cpp", fs_line)
    assert any("raw string" in n for n in notes)


def test_adjacent_string_literals_in_cpp(tmp_path):
    # LearnOpenGL style: one literal per line, "\0" at the end, comments and odd literals about
    cpp = (
        "#include <cstdio>\n"
        'char quote = \'"\';  // a "quoted" comment\n'
        'const char *vertexShaderSource = "#version 330 core\\n"\n'
        '    "in vec3 position;\\n"  // the vertex\n'
        '    /* uniforms */ "uniform mat4 mvp;\\n"\n'
        '    "void main()\\n"\n'
        '    "{\\n"\n'
        '    "\\tgl_Position = mvp * vec4(position, 1.0);\\n"\n'
        '    "}\\0";\n'
        'const char *fragmentShaderSource = "#version 330 core\\nout vec4 color;\\n"\n'
        '    "void main() { color = vec4(1.0, 0.5, 0.2, 1.0); }\\n";\n'
        'int main() { std::printf("%s \\"%s\\"\\n", vertexShaderSource, "void main() {}"); }\n'
    )
    write(tmp_path, {"src/main.cpp": cpp})
    v, f, notes = discover(tmp_path)
    assert v.text == (
        "#version 330 core\nin vec3 position;\nuniform mat4 mvp;\nvoid main()\n{\n"
        "\tgl_Position = mvp * vec4(position, 1.0);\n}"
    )
    assert f.text.startswith("#version 330 core\nout vec4 color;\nvoid main()")
    lines = cpp.split("\n")
    for k, glsl in enumerate(v.text.split("\n"), 1):  # each line maps to the literal it starts in
        file, line = v.origin(k)
        assert file == "src/main.cpp" and glsl.strip() in lines[line - 1].replace("\\t", "\t"), (k, glsl)
    assert f.origin(1) == f.origin(2) == ("src/main.cpp", 10) and f.origin(3) == ("src/main.cpp", 11)
    assert any("string literals in C++ source" in n for n in notes)


def test_embedded_shaders_are_capped_per_file(tmp_path):
    from harness.submission.limits import MAX_EMBEDDED

    cpp = "".join(f'const char* v{i} = R"({VERT})"; const char* f{i} = R"({FRAG})";\n' for i in range(MAX_EMBEDDED))
    write(tmp_path, {"main.cpp": cpp})
    found = find_candidates(tmp_path)
    assert len(found.candidates) == MAX_EMBEDDED
    assert any(f"holds {2 * MAX_EMBEDDED} embedded shaders" in n for n in found.notes)


def test_shader_files_preferred_over_embedded(tmp_path):
    cpp = 'const char* vs = R"(' + VERT + ')"; const char* fs = R"(' + FRAG + ')";'
    write(tmp_path, {"src/main.cpp": cpp, "assets/a.vert": VERT, "assets/a.frag": FRAG})
    v, f, _ = discover(tmp_path)
    assert v.path == "assets/a.vert"


def test_sections_in_one_file(tmp_path):
    text = "// basic shader\n#shader vertex\n" + VERT + "\n#shader fragment\n" + FRAG
    write(tmp_path, {"res/shaders/Basic.shader": text})
    v, f, notes = discover(tmp_path)
    assert v.path == f.path == "res/shaders/Basic.shader"
    assert v.text.startswith("#version") and "gl_Position" in v.text and "color" not in v.text
    assert v.origin(1) == ("res/shaders/Basic.shader", 3)
    assert f.text.startswith("#version") and "gl_Position" not in f.text
    first_frag = text.split("\n").index("#shader fragment") + 2
    assert f.origin(1) == ("res/shaders/Basic.shader", first_frag)


def test_comment_markers(tmp_path):
    text = "// vertex shader\n" + VERT + "// --- fragment ---\n" + FRAG
    write(tmp_path, {"both.glsl": text})
    v, f, _ = discover(tmp_path)
    assert "gl_Position" in v.text and "gl_Position" not in f.text


def test_ifdef_stage_macros(tmp_path):
    text = (
        "#version 330 core\n#ifdef VERTEX\nin vec3 p;\nvoid main(){ gl_Position = vec4(p,1.0); }\n"
        "#endif\n#ifdef FRAGMENT\nout vec4 c;\nvoid main(){ c = vec4(1.0); }\n#endif\n"
    )
    write(tmp_path, {"uber.glsl": text})
    v, f, _ = discover(tmp_path)
    assert v.text.split("\n")[1] == "#define VERTEX 1"
    assert f.text.split("\n")[1] == "#define FRAGMENT 1"
    assert v.origin(3) == ("uber.glsl", 2)  # lines after the inserted #define keep their numbers


def test_includes_inlined_with_line_map(tmp_path):
    frag = (
        "#version 330 core\n#extension GL_GOOGLE_include_directive : require\n"
        '#include "lib/light.glsl"\n#include <camera>\nout vec4 color;\n'
        "void main() { color = vec4(lambert(), 1.0); }\n"
    )
    write(
        tmp_path / "sub",
        {
            "shaders/task3.vert": VERT,
            "shaders/task3.frag": frag,
            "shaders/lib/light.glsl": "// light\nvec3 lambert() { return vec3(1.0); }\n",
        },
    )
    inc = write(
        tmp_path / "framework",
        {"camera.glsl": 'uniform vec3 camPos;\n#include "detail.glsl"\n', "detail.glsl": "const float PI = 3.14159;\n"},
    )
    v, f, _ = discover(tmp_path / "sub", include_dirs=[inc])
    lines = f.text.split("\n")
    assert "#include" not in f.text
    assert lines[1].startswith("//")  # the include extension is commented out, the line kept
    i = lines.index("vec3 lambert() { return vec3(1.0); }")
    assert f.origin(i + 1) == ("shaders/lib/light.glsl", 2)
    i = lines.index("const float PI = 3.14159;")
    assert f.origin(i + 1) == (f"{inc.as_posix()}/detail.glsl", 1)
    i = lines.index("out vec4 color;")
    assert f.origin(i + 1) == ("shaders/task3.frag", 5)
    assert f.origin(1) == ("shaders/task3.frag", 1)


def test_missing_include(tmp_path):
    frag = "#version 330 core\n\n#include <camera>\nout vec4 c;\nvoid main(){ c = vec4(1.0); }\n"
    write(tmp_path, {"task3.vert": VERT, "task3.frag": frag})
    with pytest.raises(DiscoveryError) as e:
        discover(tmp_path)
    assert e.value.line == 3 and e.value.file == "task3.frag"
    assert "--include-dir" in str(e.value)


def test_include_cannot_escape(tmp_path):
    (tmp_path / "secret.glsl").write_text("float secret;\n")
    frag = '#version 330 core\n#include "../secret.glsl"\nout vec4 c;\nvoid main(){ c = vec4(1.0); }\n'
    write(tmp_path / "sub", {"task3.vert": VERT, "task3.frag": frag})
    with pytest.raises(DiscoveryError, match="not in the submission"):
        discover(tmp_path / "sub")


def test_include_cycle(tmp_path):
    frag = '#version 330 core\n#include "a.glsl"\nout vec4 c;\nvoid main(){ c = vec4(1.0); }\n'
    write(
        tmp_path,
        {"task3.vert": VERT, "task3.frag": frag, "a.glsl": '#include "b.glsl"\n', "b.glsl": '#include "a.glsl"\n'},
    )
    with pytest.raises(DiscoveryError, match="cycle"):
        discover(tmp_path)


def test_crlf_latin1_bom(tmp_path):
    write(
        tmp_path,
        {
            "task3.vert": b"\xef\xbb\xbf" + VERT.replace("\n", "\r\n").encode(),
            "task3.frag": ("// Schattierung f\xfcr Aufgabe 3\n" + FRAG).encode("latin-1"),
        },
    )
    v, f, _ = discover(tmp_path)
    assert "\r" not in v.text and v.text.startswith("#version")
    assert "für" in f.text


def test_source_size_cap(tmp_path):
    big = FRAG + "// " + "x" * 300_000 + "\n"
    write(tmp_path, {"task3.vert": VERT, "task3.frag": big})
    with pytest.raises(DiscoveryError) as e:
        discover(tmp_path)
    assert e.value.reason == "source-size" and "256 KiB" in str(e.value)


def test_binary_shader_file(tmp_path):
    write(tmp_path, {"task3.vert": VERT, "task3.frag": bytes(range(256)) * 8})
    with pytest.raises(DiscoveryError, match="binary"):
        discover(tmp_path)


def test_load_submission_zip_and_folder(tmp_path):
    files = {"rtg/assets/shaders/task3/task3.vert": VERT, "rtg/assets/shaders/task3/task3.frag": FRAG}
    z = tmp_path / "alice.zip"
    z.write_bytes(zip_bytes(files))
    v, f, notes = load_submission(z, tmp_path / "work")
    assert v.text == VERT and f.text == FRAG
    write(tmp_path / "bob", files)
    v, f, _ = load_submission(tmp_path / "bob")  # temporary work folder
    assert f.path == "rtg/assets/shaders/task3/task3.frag"


def test_load_submission_unsafezip_bytes(tmp_path):
    z = tmp_path / "mallory.zip"
    z.write_bytes(zip_bytes({"../../evil.vert": VERT, "x.frag": FRAG}))
    with pytest.raises(DiscoveryError, match="outside"):
        load_submission(z, tmp_path / "work")
    assert not list(tmp_path.parent.glob("evil.vert"))


def test_nested_archive_named_in_error(tmp_path):
    z = tmp_path / "eve.zip"
    z.write_bytes(zip_bytes({"rtg/shaders.zip": "PK"}))
    with pytest.raises(DiscoveryError, match="nested archive"):
        load_submission(z, tmp_path / "work")


def test_candidates_skip_build_dirs(tmp_path):
    write(tmp_path, {"build/task3.vert": VERT, "build/task3.frag": FRAG, "src/a.vert": VERT, "src/a.frag": FRAG})
    found = find_candidates(tmp_path)
    assert {c.path for c in found.candidates} == {"src/a.vert", "src/a.frag"}


# ---------------------------------------------------------------- hostile inputs: linear work


def test_unterminated_comment_runs_to_the_end():
    assert classify("/* an unclosed comment\n" + FRAG) is None  # as in C: all of it is comment
    assert classify(FRAG + "/* trailing, never closed") == "fragment"
    assert strip_comments("a /* b\nc */ d // e\nf /* g\nh") == "a \n d \nf \n"


def test_many_unterminated_comments_are_linear():
    """192 KB of unterminated ``/*`` after a shader: a lazy ``/\\*.*?\\*/`` searched the rest of
    the text from each (82 s; 23 KB: 2 s)."""
    text = FRAG + "/*x" * 64_000
    t0 = time.perf_counter()
    stage = classify(text)
    dt = time.perf_counter() - t0
    print(f"classify, 64,000 unterminated comments (192 KB): {dt:.2f} s")
    assert stage == "fragment"


def test_long_lines_of_spaces_are_linear(tmp_path):
    """Lines that almost match a section marker or an #ifdef, with long runs of spaces: each
    split of a run was tried (10,000 spaces: 2 to 4.5 s; these 80,000 would be minutes each)."""
    spaces = " " * 80_000
    text = VERT + "//" + spaces + "x\n// vertex" + spaces + "x\n#if defined" + spaces + "x\n"
    write(tmp_path, {"shaders/a.glsl": text, "shaders/a.frag": FRAG})
    t0 = time.perf_counter()
    v, f, _ = discover(tmp_path)
    dt = time.perf_counter() - t0
    print(f"discover, 3 lines of 80,000 spaces: {dt:.2f} s")
    assert v.path == "shaders/a.glsl" and f.path == "shaders/a.frag"


def test_many_section_markers_are_linear_and_capped(tmp_path):
    """100,000 marker lines in one file (1 MiB): each marker's line was counted from the start of
    the file (66 s). Only the first sections are candidates, and a note says so."""
    from harness.submission.limits import MAX_EMBEDDED

    text = "// vertex\n" + VERT + "// fragment\n" + FRAG + "// vertex\n// fragment\n" * 50_000
    write(tmp_path, {"res/Basic.shader": text})
    t0 = time.perf_counter()
    found = find_candidates(tmp_path)
    v, f, _ = discover(tmp_path)
    dt = time.perf_counter() - t0
    print(f"find_candidates + discover, 100,000 section markers: {dt:.2f} s")
    assert len(found.candidates) == MAX_EMBEDDED
    assert any(f"holds {100_002} shader sections; only the first {MAX_EMBEDDED}" in n for n in found.notes)
    assert "gl_Position" in v.text and v.origin(1) == ("res/Basic.shader", 2)
    assert "color = vec4" in f.text


def test_many_cpp_files_with_embedded_shaders(tmp_path):
    """400 C++ files with 16 shaders each, one of them in a task3 folder: found and chosen (every
    vertex x fragment pair was sorted: 100 files took 21 s)."""
    body = "".join(f'const char* v{i} = R"({VERT})"; const char* f{i} = R"({FRAG})";\n' for i in range(8))
    write(tmp_path, {f"src/f{i:03d}.cpp": body for i in range(399)} | {"src/task3/main.cpp": body})
    t0 = time.perf_counter()
    v, f, notes = discover(tmp_path)
    dt = time.perf_counter() - t0
    print(f"discover, 400 C++ files with 16 shaders each: {dt:.2f} s")
    assert v.path == f.path == "src/task3/main.cpp"
    assert v.origin(1) == ("src/task3/main.cpp", 1) and "chosen over 3199 other candidate(s)" in " ".join(notes)


# ---------------------------------------------------------------- special files


def test_fifo_in_the_walk_is_skipped_with_a_note(tmp_path):
    write(tmp_path, {"shaders/task3.vert": VERT, "shaders/task3.frag": FRAG})
    with fifo(tmp_path / "shaders/x.vert"), fifo(tmp_path / "src/y.cpp"):
        t0 = time.perf_counter()
        v, f, notes = discover(tmp_path)
        dt = time.perf_counter() - t0
    print(f"discover past two FIFOs: {dt:.2f} s")
    assert v.path == "shaders/task3.vert" and f.path == "shaders/task3.frag"
    assert "shaders/x.vert is not a regular file (a FIFO); skipped" in notes
    assert "src/y.cpp is not a regular file (a FIFO); skipped" in notes


def test_only_fifos_named_in_the_error(tmp_path):
    with fifo(tmp_path / "task3.vert"), fifo(tmp_path / "task3.frag"):
        with pytest.raises(DiscoveryError) as e:
            discover(tmp_path)
    assert "task3.vert is not a regular file (a FIFO)" in str(e.value)


def test_fifo_zip_submission_is_not_opened(tmp_path):
    with fifo(tmp_path / "alice.zip"):
        with pytest.raises(DiscoveryError) as e:
            load_submission(tmp_path / "alice.zip", tmp_path / "work")
    assert "alice.zip is not a regular file (a FIFO); skipped" in str(e.value)


def test_a_cpp_hand_in_in_the_course_layout_with_triple_quote_raw_strings(tmp_path):
    """The 2016 task3 hand-in's form (``R\"\"\"(...)\"\"\"``, delimiter ``""``): found, not "no shader files"."""
    cpp = f'const char* vs = R"""({VERT})""";\nconst char* fs = R"""({FRAG})""";\n'
    z = tmp_path / "handin.zip"
    z.write_bytes(zip_bytes({"rtg/source/task3/Renderer.cpp": cpp, "rtg/source/task3/Renderer.h": "#pragma once\n"}))
    v, f, notes = load_submission(z, tmp_path / "work")
    assert (v.text, f.text) == (VERT, FRAG) and v.path == f.path == "rtg/source/task3/Renderer.cpp"
    assert v.origin(1) == ("rtg/source/task3/Renderer.cpp", 1) and f.origin(1)[1] == 2 + VERT.count(
        "\n"
    )  # the line after )""";


def test_why_a_cpp_file_gave_no_shader_is_in_the_error(tmp_path):
    """An ill-formed C++ file's notes (here an unclosed raw string) are part of the "no shader" message."""
    write(tmp_path, {"src/main.cpp": f'const char* vs = R"glsl({VERT});\nconst char* fs = R"({FRAG})";\n'})
    with pytest.raises(DiscoveryError) as e:
        discover(tmp_path)
    assert 'src/main.cpp read as C++, line 1: the raw string R"glsl( is never closed by )glsl"' in str(e.value)


# ---------------------------------------------------------------- encodings

_ENCODINGS = {
    "utf-8": b"",
    "utf-8-bom": b"\xef\xbb\xbf",
    "utf-16-le-bom": b"\xff\xfe",
    "utf-16-be-bom": b"\xfe\xff",
    "utf-32-le-bom": b"\xff\xfe\x00\x00",
    "utf-32-be-bom": b"\x00\x00\xfe\xff",
    "utf-16-le": b"",
    "utf-16-be": b"",
}


def encoded(text: str, name: str) -> bytes:
    codec = name.removesuffix("-bom")
    return _ENCODINGS[name] + text.encode(codec)


@pytest.mark.parametrize("enc", list(_ENCODINGS))
def test_every_unicode_encoding_of_shader_files_with_crlf_keeps_lines(tmp_path, enc):
    frag = "// Schattierung für Aufgabe 3\r\n" + FRAG.replace("\n", "\r\n")
    write(tmp_path, {"task3.vert": encoded(VERT, enc), "task3.frag": encoded(frag, enc)})
    v, f, _ = discover(tmp_path)
    assert v.text == VERT and f.text == "// Schattierung für Aufgabe 3\n" + FRAG


@pytest.mark.parametrize("enc", list(_ENCODINGS))
def test_every_unicode_encoding_of_cpp_keeps_lines(tmp_path, enc):
    cpp_text = f'// header ü\r\nconst char* vs = R"({VERT})";\r\nconst char* fs = R"glsl({FRAG})glsl";\r\n'
    write(tmp_path, {"Renderer.cpp": encoded(cpp_text, enc)})
    v, f, _ = discover(tmp_path)
    assert (v.text, f.text) == (VERT, FRAG)
    assert f.origin(1) == ("Renderer.cpp", 7)  # VERT is lines 2-5, its ")"; line 6


def test_utf8_with_nul_bytes_stays_binary(tmp_path):
    """NULs at both parities, or decoding to U+0000: not UTF-16, still "not text"."""
    write(tmp_path, {"task3.vert": VERT, "task3.frag": FRAG.encode() + b"\0\0\0"})
    with pytest.raises(DiscoveryError, match="binary"):
        discover(tmp_path)


def test_bomless_utf16_sniffing_is_strict():
    from harness.submission.source import decode, unicode_text

    assert unicode_text(b"ab\0\0cd\0\0") is None  # NULs at both parities
    assert unicode_text(b"a\0b\0c\0\0\0") is None  # U+0000 in it
    assert unicode_text(b"a\0b\0c") is None  # odd length
    assert unicode_text("hällo wörld".encode("utf-16-le")) == "hällo wörld"
    assert decode(b"\xef\xbb\xbfx\r\ny") == "x\ny" and decode(b"\xe9t\xe9") == "été"


# ---------------------------------------------------------------- C++ conditional groups


def _cpp_pair(before: str = "", vs: str = VERT) -> str:
    return f'{before}const char* vs = R"({vs})";\nconst char* fs = R"({FRAG})";\n'


OLD_VERT = VERT.replace("mvp * vec4", "vec4")


def test_a_shader_under_if_0_is_not_a_candidate(tmp_path):
    write(tmp_path, {"Renderer.cpp": _cpp_pair(f'#if 0\nconst char* old = R"({OLD_VERT})";\n#endif\n')})
    found = find_candidates(tmp_path)
    assert [c.text for c in found.candidates if c.stage == "vertex"] == [VERT]


def test_an_undecided_branch_ranks_below_a_live_shader_in_another_file(tmp_path):
    """Unranked, A.cpp's own pair (one file) would win; its vertex shader is under ``#ifdef OLD``,
    which nothing in the hand-in defines, so B.cpp's live one is chosen."""
    write(
        tmp_path,
        {
            "task3/A.cpp": f'#ifdef OLD\nconst char* old = R"({OLD_VERT})";\n#endif\nconst char* fs = R"({FRAG})";\n',
            "task3/B.cpp": f'const char* vs = R"({VERT})";\n',
        },
    )
    v, f, notes = discover(tmp_path)
    assert (v.path, f.path) == ("task3/B.cpp", "task3/A.cpp") and v.text == VERT
    found = find_candidates(tmp_path)
    (old,) = [c for c in found.candidates if c.path == "task3/A.cpp" and c.stage == "vertex"]
    assert old.condition == "the branch #ifdef OLD (task3/A.cpp:1)" and old.kind_rank == 4


@pytest.mark.parametrize(
    "block, chosen",
    [
        ("#ifdef OLD\n{old}\n#else\n{new}\n#endif\n", "new"),  # OLD defined nowhere: the #else is likely
        ("#ifndef OLD\n{new}\n#else\n{old}\n#endif\n", "new"),
        ("#define OLD\n#ifdef OLD\n{old}\n#else\n{new}\n#endif\n", "old"),  # decided by the file
        ("#if 1\n{new}\n#else\n{old}\n#endif\n", "new"),
        ("#if 0\n{new}\n#elif 1\n{old}\n#endif\n", "old"),
    ],
)
def test_the_branch_the_compiler_or_the_hand_in_takes_is_chosen(tmp_path, block, chosen):
    old = f'const char* vs = R"({OLD_VERT})";'
    new = f'const char* vs = R"({VERT})";'
    write(tmp_path, {"Renderer.cpp": block.format(old=old, new=new) + f'const char* fs = R"({FRAG})";\n'})
    v, _, notes = discover(tmp_path)
    assert v.text == (OLD_VERT if chosen == "old" else VERT)


def test_a_macro_defined_in_another_file_of_the_hand_in_is_assumed_defined(tmp_path):
    old = f'const char* vs = R"({OLD_VERT})";'
    new = f'const char* vs = R"({VERT})";'
    write(
        tmp_path,
        {
            "config.h": "#define USE_NEW 1\n",
            "Renderer.cpp": f'#include "config.h"\n#ifdef USE_NEW\n{new}\n#else\n{old}\n#endif\n'
            f'const char* fs = R"({FRAG})";\n',
        },
    )
    v, _, notes = discover(tmp_path)
    assert v.text == VERT
    assert any("compiled only in the branch #ifdef USE_NEW (Renderer.cpp:2)" in n for n in notes), notes
