"""The host stage's build (harness/host/build.py, framework.py, recorder.py) against the 2016
course framework: the framework part cached, a hand-in's own files compiled, compiler errors
named by the student's file and line, Windows include spellings fixed and reported."""

from __future__ import annotations

import re

import pytest

from harness.errors import UsageError
from harness.host import recorder
from harness.host.build import build, fix_includes, framework_part
from harness.host.framework import GL_H, Framework
from tests.host_helpers import RENDERER, framework, handin, line_of, needs_framework, part_cache


def test_a_folder_without_the_framework_is_refused_naming_what_is_missing(tmp_path):
    (tmp_path / "source/framework").mkdir(parents=True)
    (tmp_path / "source/framework/BasicRenderer.h").write_text("")
    with pytest.raises(UsageError, match=r"BasicRenderer\.cpp.*missing.*course framework's root"):
        Framework.open(tmp_path)
    with pytest.raises(UsageError, match="not a folder"):
        Framework.open(tmp_path / "nothing")


def test_include_lines_spelled_for_windows_are_fixed_and_reported(tmp_path):
    gl = tmp_path / "build/dependencies/GL_platform_tools/source/x11/include/GL/gl.h"
    gl.parent.mkdir(parents=True)
    gl.write_text("")
    (tmp_path / "own").mkdir()
    (tmp_path / "own/Renderer.h").write_text("")
    text = '#include <vector>\n#include <GL\\GL.h>\n  #include "renderer.h"\n#include "Renderer.h"\n'
    fixed, notes = fix_includes(text, "Renderer.cpp", tmp_path / "own", tmp_path)
    assert fixed.splitlines() == [
        "#include <vector>",
        "#include <GL/gl.h>",
        '  #include "Renderer.h"',
        '#include "Renderer.h"',
    ]
    assert [n.split(":")[1] for n in notes] == ["2", "3"]
    assert "Renderer.cpp:2: #include <GL\\GL.h> read as <GL/gl.h>" in notes[0]
    assert notes[0].endswith("[include-backslash][include-case]") and notes[1].endswith("[include-case]")
    # a blank line before an #include is not its line (the windows-includes hand-in's Renderer.h:9)
    _, notes = fix_includes("// x\n\n\n#include <GL\\GL.h>\n", "Renderer.h", tmp_path / "own", tmp_path)
    assert [n.split(":")[1] for n in notes] == ["4"]


@needs_framework
def test_the_recorder_wraps_every_function_of_the_frameworks_gl_h():
    fw = framework()
    functions = recorder.parse_gl_h(fw.read(GL_H).decode())
    assert len(functions) == 652  # the 2016 gl.h: GL 4.3 core
    code = recorder.generate(functions)
    defined = set(re.findall(r"^\S.*?\b(gl[A-Z]\w*)\(", code.split('extern "C" {', 1)[1], re.M))
    assert defined == {f.name for f in functions} - recorder.OWN
    # every glUniform*/glProgramUniform* records what it is given
    uniform = [f.name for f in functions if re.match(r"gl(Program)?Uniform(Matrix)?\d", f.name)]
    assert len(uniform) > 90 and all(
        f'"{name}"' in code.split(f" {name}(", 1)[1].split("}\n", 1)[0] for name in uniform
    )


@needs_framework
def test_the_framework_part_is_built_once_and_then_reused(tmp_path):
    fw = framework()
    first = framework_part(fw, part_cache())
    objects = {p.name: p.stat().st_mtime_ns for p in (first / "obj").iterdir()}
    assert set(objects) == {
        "BasicRenderer.o",
        "DefaultDisplayHandler.o",
        "headless.o",
        "recorder_gen.o",
        "recorder_hooks.o",
    }
    again = framework_part(fw, part_cache())
    assert again == first and {p.name: p.stat().st_mtime_ns for p in (again / "obj").iterdir()} == objects
    # the headless layer sits where the interface headers include the X11 one; the course's folder is untouched
    window = first / "tree/build/dependencies/GL_platform_tools/source/x11/X11GLWindow.h"
    assert "shader-harness headless platform layer" in window.read_text()
    assert (
        "shader-harness" not in (fw.root / "build/dependencies/GL_platform_tools/source/x11/X11GLWindow.h").read_text()
    )


@needs_framework
def test_a_correct_handin_builds_with_its_leniencies_reported(tmp_path):
    result = build(handin(tmp_path / "h"), framework(), tmp_path / "work", part_cache())
    assert result.ok, result.diagnostics
    assert result.exe is not None and result.exe.is_file()
    assert set(result.sources) == {"main.cpp", "Renderer.h", "Renderer.cpp"}
    assert (
        "Renderer.h:7: #include <GL\\GL.h> read as <GL/gl.h> (a Windows spelling) [include-backslash][include-case]"
        in result.leniencies
    )
    assert "assets/shaders/task3/Triangle.vert" in result.handin_files


@needs_framework
def test_a_compiler_error_names_the_students_file_and_line_never_a_scratch_path(tmp_path):
    h = handin(tmp_path / "h", Renderer_cpp=("float aspect =", "float aspect = undeclared_name +"))
    result = build(h, framework(), tmp_path / "work", part_cache())
    assert not result.ok and result.exe is None
    errors = [d for d in result.diagnostics if d.severity == "error"]
    line = line_of(h / RENDERER, "undeclared_name")
    assert [(d.file, d.line) for d in errors] == [("Renderer.cpp", line)]
    assert "undeclared_name" in errors[0].message and errors[0].column > 0
    for d in result.diagnostics:
        assert str(tmp_path) not in d.file + d.message and not d.file.startswith("/")


@needs_framework
def test_what_visual_cpp_accepts_builds_as_a_reported_leniency(tmp_path):
    # a void* assigned to an int*: an error for g++ -std=c++11, accepted by Visual C++ (where the
    # 2016 hand-ins were written) and by g++ -fpermissive
    h = handin(
        tmp_path / "h",
        Renderer_cpp=(
            "void Renderer::resize(int width, int height)\n{",
            "void Renderer::resize(int width, int height)\n{\n\tint* scratch = malloc(4);\n\tfree(scratch);",
        ),
    )
    text = (h / RENDERER).read_text(encoding="utf-8")
    (h / RENDERER).write_text("#include <cstdlib>\n" + text, encoding="utf-8")
    result = build(h, framework(), tmp_path / "work", part_cache())
    assert result.ok, result.diagnostics
    (note,) = [n for n in result.leniencies if n.endswith("[cxx-standard]")]
    line = line_of(h / RENDERER, "malloc(4)")
    assert (
        note.startswith("Renderer.cpp: does not compile as the course's -std=c++11") and f"Renderer.cpp:{line}" in note
    )
    assert not result.diagnostics or all(d.severity not in ("error", "fatal error") for d in result.diagnostics)


@needs_framework
def test_a_link_error_is_the_students_and_names_no_scratch_path(tmp_path):
    h = handin(
        tmp_path / "h",
        Renderer_cpp=(
            "void Renderer::resize(int width, int height)\n{",
            "void helper();\nvoid Renderer::resize(int width, int height)\n{\n\thelper();",
        ),
    )
    result = build(h, framework(), tmp_path / "work", part_cache())
    assert not result.ok
    assert any("undefined reference" in d.message and "helper" in d.message for d in result.diagnostics)
    assert all(str(tmp_path) not in d.file + d.message for d in result.diagnostics)


def test_a_handin_without_task3_says_what_is_missing(tmp_path):
    (tmp_path / "rtg/source/task4").mkdir(parents=True)
    result = build(tmp_path, Framework(tmp_path), tmp_path / "work")
    assert not result.ok and "rtg/source/task3" in result.diagnostics[0].message
