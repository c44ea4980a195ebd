"""#include expansion: the size cap enforced while expanding, the work bounded, cycles and depth
refused (no GL needed)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from helpers import fifo

from harness.submission.candidates import DiscoveryError
from harness.submission.discovery import discover
from harness.submission.includes import inline_includes
from harness.submission.limits import MAX_INCLUDE_DEPTH

VERT = """#version 330 core
in vec3 position;
void main() { gl_Position = vec4(position, 1.0); }
"""


def frag_including(name: str) -> str:
    return f'#version 330 core\n#include "{name}"\nout vec4 color;\nvoid main() {{ color = vec4(1.0); }}\n'


def write(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        p = root / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return root


def test_doubling_chain_stops_at_the_cap(tmp_path, monkeypatch):
    """22 files, each including the next twice: 4 million copies of the last (18 files: 54 s
    before, the 256 KiB cap checked only after expanding everything). Each file is read once."""
    from harness.submission import includes

    reads = []
    real_open = includes.open_regular
    monkeypatch.setattr(includes, "open_regular", lambda p: reads.append(p) or real_open(p))
    n = 22
    files = {f"inc/i{i}.glsl": f'#include "i{i + 1}.glsl"\n#include "i{i + 1}.glsl"\n' for i in range(n - 1)}
    files[f"inc/i{n - 1}.glsl"] = "float x;\n"
    write(tmp_path, {**files, "task3.vert": VERT, "task3.frag": frag_including("inc/i0.glsl")})
    t0 = time.perf_counter()
    with pytest.raises(DiscoveryError) as e:
        discover(tmp_path)
    dt = time.perf_counter() - t0
    print(f"includes, 22 files each including the next twice: {dt:.2f} s")
    assert e.value.reason == "source-size" and e.value.file == "task3.frag" and e.value.stage == "fragment"
    assert "task3.frag" in str(e.value) and "256 KiB" in str(e.value)
    assert len(reads) == len(set(reads)) == n


def test_output_cap_checked_while_expanding(tmp_path):
    """Each file includes the next four times and the last is 1 KiB: 262,144 KiB in all; the
    expansion stops once the output passes 256 KiB."""
    files = {f"i{i}.glsl": f'#include "i{i + 1}.glsl"\n' * 4 for i in range(9)}
    files["i9.glsl"] = ("float y;" + " " * 100 + "\n") * 10
    write(tmp_path, {**files, "task3.vert": VERT, "task3.frag": frag_including("i0.glsl")})
    t0 = time.perf_counter()
    with pytest.raises(DiscoveryError) as e:
        discover(tmp_path)
    dt = time.perf_counter() - t0
    print(f"includes, 262 MiB of output: {dt:.2f} s")
    assert e.value.reason == "source-size" and e.value.file == "task3.frag"
    assert "is over 256 KiB with its includes" in str(e.value)


def test_includes_that_make_no_output_are_bounded_too(tmp_path):
    """An empty file included 10,000 times by each of 10,000 lines: little output, much work;
    the bytes gone through are bounded (each inclusion counted as 256 bytes at least)."""
    lines = '#include "empty.glsl"\n' * 10_000
    write(
        tmp_path, {"empty.glsl": "", "many.glsl": lines, "task3.vert": VERT, "task3.frag": frag_including("many.glsl")}
    )
    t0 = time.perf_counter()
    with pytest.raises(DiscoveryError) as e:
        discover(tmp_path)
    dt = time.perf_counter() - t0
    print(f"includes, 10,000 inclusions of an empty file: {dt:.2f} s")
    assert e.value.reason == "source-size" and e.value.file == "task3.frag"
    assert "included over and over" in str(e.value)


def test_a_file_included_several_times_is_inlined_each_time(tmp_path):
    write(
        tmp_path,
        {
            "lib.glsl": "float a;\n",
            "both.glsl": '#include "lib.glsl"\n#include "lib.glsl"\n',
            "task3.vert": VERT,
            "task3.frag": frag_including("both.glsl"),
        },
    )
    _, f, _ = discover(tmp_path)
    lines = f.text.split("\n")
    assert lines.count("float a;") == 2
    i = lines.index("float a;")
    assert f.origin(i + 1) == ("lib.glsl", 1)


def test_nesting_depth_still_refused(tmp_path):
    n = MAX_INCLUDE_DEPTH + 5
    files = {f"d{i}.glsl": f'#include "d{i + 1}.glsl"\n' for i in range(n)}
    files[f"d{n}.glsl"] = "float z;\n"
    write(tmp_path, {**files, "task3.vert": VERT, "task3.frag": frag_including("d0.glsl")})
    with pytest.raises(DiscoveryError, match="nested more than") as e:
        discover(tmp_path)
    assert e.value.reason == "include"


def test_cycle_still_refused(tmp_path):
    write(tmp_path, {"a.glsl": '#include "b.glsl"\n', "b.glsl": '#include "a.glsl"\n'})
    with pytest.raises(DiscoveryError, match="cycle") as e:
        inline_includes(frag_including("a.glsl"), "x.frag", tmp_path / "x.frag", tmp_path, [], 1, "fragment")
    assert e.value.reason == "include" and e.value.file == "b.glsl"


def test_included_file_over_the_cap(tmp_path):
    write(
        tmp_path,
        {"big.glsl": "// " + "x" * 300_000 + "\n", "task3.vert": VERT, "task3.frag": frag_including("big.glsl")},
    )
    with pytest.raises(DiscoveryError, match="over 256 KiB") as e:
        discover(tmp_path)
    assert e.value.reason == "source-size" and e.value.line == 2


def test_include_of_a_fifo_is_not_opened(tmp_path):
    write(tmp_path, {"task3.vert": VERT, "task3.frag": frag_including("pipe.glsl")})
    with fifo(tmp_path / "pipe.glsl"):
        with pytest.raises(DiscoveryError) as e:
            discover(tmp_path)
    assert e.value.reason == "include" and "pipe.glsl" in str(e.value)


def _include_pair(tmp_path):
    """A correct pair whose fragment shader includes its lighting from the course's folder."""
    from pathlib import Path

    src = Path(__file__).resolve().parent.parent / "shaders" / "compound" / "fe-define-varying"
    course = tmp_path / "course"
    course.mkdir()
    frag = (src / "task3.frag").read_text()
    head, _, body = frag.partition("void main()")
    (course / "lighting.glsl").write_text(head.replace("#version 330 core\n", ""))
    (tmp_path / "task3.frag").write_text('#version 330 core\n#include "lighting.glsl"\nvoid main()' + body)
    (tmp_path / "task3.vert").write_text((src / "task3.vert").read_text())
    return {"kind": "pair", "vertex": str(tmp_path / "task3.vert"), "fragment": str(tmp_path / "task3.frag")}, course


def test_check_of_a_pair_expands_includes_from_the_include_folder(tmp_path):
    """`harness check VERT FRAG --include-dir DIR`: #include expanded as `grade` expands it."""
    from harness.batch.task import grade_task

    entry, course = _include_pair(tmp_path)
    done = grade_task("s", entry, {"include_dirs": [str(course)], "reports": False})
    assert done["result"]["passed"], done["result"]["errors"]
    assert done["sources"]["fragment"][1].startswith('#version 330 core\n#include "lighting.glsl"')  # as written


def test_check_of_a_pair_without_the_include_folder_names_the_line(tmp_path):
    from harness.batch.task import grade_task

    entry, _ = _include_pair(tmp_path)
    done = grade_task("s", entry, {"reports": False})
    (error,) = done["result"]["errors"]
    assert error["kind"] == "discovery" and error["line"] == 2 and "--include-dir" in error["message"]
