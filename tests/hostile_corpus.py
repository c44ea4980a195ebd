"""A corpus of hostile and careless inputs, and what the harness must answer to each.

    python tests/hostile_corpus.py DIR        # writes DIR/submissions/ and DIR/usage/, lists them

Two kinds:

* ``SUBMISSIONS``: hand-ins for one ``harness grade`` batch (archives that attack the unpacker,
  names that collide with the harness's own outputs or cannot be encoded, special files, inputs
  that used to take super-linear time, shaders that crash or never finish, …). Each has the
  status its row must get and a fragment of its message.
* ``USAGE``: command lines that are the user's mistake (bad options, suite and bindings files,
  output paths): exit 2 with a message naming what to fix, before anything is graded.

Every case is built from code here, so the corpus needs no binary files in git.
"""

from __future__ import annotations

import io
import os
import re
import stat
import sys
import warnings
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHADERS = ROOT / "shaders"
REF_VERT = (SHADERS / "reference" / "task3.vert").read_bytes()
REF_FRAG = (SHADERS / "reference" / "task3.frag").read_bytes()
SUITE = ROOT / "reference_scenes" / "task3.toml"


def mutant(code: str, stage: str) -> bytes:
    return (SHADERS / "mutants" / code / f"task3.{stage}").read_bytes()


_HEAVY_STEP = "        x = sin(x * 1.0001 + float(i)) * cos(x + 0.5) + exp(-x * x) + sqrt(abs(x) + 1.0);\n"
ENDLESS_FRAG = (
    "#version 330 core\nin vec3 worldPosition;\nin vec3 worldNormal;\nuniform vec3 lightPosition;\n"
    "out vec4 fragColor;\nvoid main()\n{\n"
    "    float x = gl_FragCoord.x * 1e-3 + dot(worldNormal, lightPosition) * 1e-6;\n"
    "    for (int i = 0; i < 60000; i++) {\n" + _HEAVY_STEP * 64 + "    }\n"
    "    fragColor = vec4(vec3(fract(x)), 1.0);\n}\n"
).encode()


def zip_of(files: dict[str, bytes], method: int = zipfile.ZIP_DEFLATED) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", method) as zf:
        for name, data in files.items():
            zf.writestr(name, data)
    return buf.getvalue()


def course_zip(vert: bytes = REF_VERT, frag: bytes = REF_FRAG, **extra: bytes) -> bytes:
    return zip_of({"rtg/assets/shaders/task3/task3.vert": vert, "rtg/assets/shaders/task3/task3.frag": frag, **extra})


@dataclass(frozen=True)
class Hostile:
    """One hand-in: ``make(folder)`` creates it inside SUBMISSIONS; ``student`` is the id its row
    gets; ``status`` the row's status and ``fragment`` a piece of its message (case-insensitive),
    or ``None`` where no row is expected (``note`` then names what ``grade`` prints instead)."""

    name: str
    make: Callable[[Path], None]
    student: str | None
    status: str | None
    fragment: str = ""
    note: str = ""


def _write(rel: str, data: bytes) -> Callable[[Path], None]:
    def make(root: Path) -> None:
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)

    return make


def _folder(name: str, files: dict[str, bytes]) -> Callable[[Path], None]:
    def make(root: Path) -> None:
        for rel, data in files.items():
            p = root / name / rel
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(data)

    return make


def _zip_with_info(name: str, entries: list[tuple[zipfile.ZipInfo, bytes]]) -> Callable[[Path], None]:
    def make(root: Path) -> None:
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as zf, warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a duplicated name is the point of one case
            for info, data in entries:
                zf.writestr(info, data)
        (root / name).write_bytes(buf.getvalue())

    return make


def _symlink_entry(name: str, target: str) -> tuple[zipfile.ZipInfo, bytes]:
    info = zipfile.ZipInfo(name)
    info.external_attr = (stat.S_IFLNK | 0o777) << 16
    info.create_system = 3
    return info, target.encode()


def _fifo_entry(name: str) -> tuple[zipfile.ZipInfo, bytes]:
    info = zipfile.ZipInfo(name)
    info.external_attr = (stat.S_IFIFO | 0o644) << 16
    info.create_system = 3
    return info, b""


def _bomb(root: Path) -> None:
    # 2 GiB of zeros would be the real thing; 200 MiB of zeros deflates to about 200 KiB and is
    # over every cap (size and ratio) just as well
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, compresslevel=9) as zf:
        zf.writestr("rtg/assets/shaders/task3/task3.vert", REF_VERT)
        with zf.open("rtg/assets/shaders/task3/task3.frag", "w", force_zip64=True) as f:
            chunk = b"\0" * (1 << 20)
            for _ in range(200):
                f.write(chunk)
    (root / "zip-bomb.zip").write_bytes(buf.getvalue())


def _many_files(root: Path) -> None:
    (root / "many-files.zip").write_bytes(zip_of({f"junk/{i}.txt": b"x" for i in range(20_000)}, zipfile.ZIP_STORED))


def _nested(root: Path) -> None:
    (root / "nested.zip").write_bytes(zip_of({"inner.zip": course_zip()}))


def _fifo(name: str) -> Callable[[Path], None]:
    def make(root: Path) -> None:
        p = root / name
        p.parent.mkdir(parents=True, exist_ok=True)
        os.mkfifo(p)

    return make


def _fifo_in_folder(root: Path) -> None:
    (root / "fifo-shader").mkdir()
    (root / "fifo-shader" / "task3.frag").write_bytes(REF_FRAG)
    os.mkfifo(root / "fifo-shader" / "task3.vert")


def _bytes_name(root: Path) -> None:
    d = os.path.join(os.fsencode(root), b"caf\xff\xfe-student")
    os.mkdir(d)
    for stage, data in (("vert", REF_VERT), ("frag", REF_FRAG)):
        with open(os.path.join(d, f"task3.{stage}".encode()), "wb") as f:
            f.write(data)


def _include_bomb(root: Path) -> None:
    d = root / "include-bomb"
    d.mkdir()
    for i in range(22):
        (d / f"inc{i}.glsl").write_text(f'#include "inc{i + 1}.glsl"\n#include "inc{i + 1}.glsl"\n')
    (d / "inc22.glsl").write_text("// leaf\n")
    frag = REF_FRAG.decode().replace("out vec4", '#include "inc0.glsl"\nout vec4', 1)
    (d / "task3.frag").write_text(frag)
    (d / "task3.vert").write_bytes(REF_VERT)


def _cpp_many(root: Path) -> None:
    d = root / "cpp-many"
    d.mkdir()
    v, f = REF_VERT.decode(), REF_FRAG.decode()
    for i in range(400):
        (d / f"f{i:03d}.cpp").write_text(
            "".join(f'const char* v{j} = R"({v})";\nconst char* f{j} = R"({f})";\n' for j in range(8))
        )


def _raw_openers(root: Path) -> None:
    d = root / "raw-openers"
    d.mkdir()
    (d / "noise.cpp").write_text("".join(f'R"d{i}(\n' for i in range(32_000)))
    (d / "task3.vert").write_bytes(REF_VERT)
    (d / "task3.frag").write_bytes(REF_FRAG)


def _crash_frag(terms: int = 20_000) -> bytes:
    """The reference with a 20,000-term sum: Mesa's GLSL compiler recurses once per term and
    overflows its stack (SIGSEGV); the file is 60 KB, inside the size limit."""
    ref = REF_FRAG.decode()
    ref = ref.replace(
        "void main()", "uniform float zq;\nfloat deep() { return " + "+".join(["zq"] * terms) + "; }\nvoid main()", 1
    )
    return ref.replace("fragColor = vec4(L_o, 1.0);", "fragColor = vec4(L_o + deep() * 0.0, 1.0);", 1).encode()


def _many_uniforms_frag(n: int) -> bytes:
    decl = "".join(f"uniform float u{i};\n" for i in range(n))
    total = " + ".join(f"u{i}" for i in range(n))
    base = REF_FRAG.decode()
    return (
        base.replace("out vec4", decl + "out vec4", 1)
        .replace("fragColor = vec4(", f"fragColor = 1e-9 * ({total}) + vec4(", 1)
        .encode()
    )


SUBMISSIONS: list[Hostile] = [
    # correct hand-ins in every shape, and under names the harness itself uses
    Hostile("good zip", _write("good.zip", course_zip()), "good", "passed"),
    Hostile(
        "good folder", _folder("good-folder", {"task3.vert": REF_VERT, "task3.frag": REF_FRAG}), "good-folder", "passed"
    ),
    Hostile(
        "loose files",
        lambda r: (_write("loose.vert", REF_VERT)(r), _write("loose.frag", REF_FRAG)(r)),
        "loose",
        "passed",
    ),
    *[
        Hostile(
            f"named {n}", _folder(n, {"task3.vert": REF_VERT, "task3.frag": REF_FRAG}), n.replace("/", "_"), "passed"
        )
        for n in ("results.csv", "index.html", "junit.xml", "gradescope", "index-assets", "students", ".work")
        if not n.startswith(".")
    ],
    Hostile("not UTF-8 name", _bytes_name, "caf_-student~92d91db728", "passed"),  # the bytes hashed: issue 24
    Hostile(
        "control characters in a file name",
        _folder("ctrl-name", {"task3.vert": REF_VERT, "task3\nVerdict: PASS\x1b[2J.frag": REF_FRAG}),
        "ctrl-name",
        "passed",
    ),
    Hostile(
        "duplicate entries keep the last",
        _zip_with_info(
            "duplicate.zip",
            [
                (zipfile.ZipInfo("task3.vert"), REF_VERT),
                (zipfile.ZipInfo("task3.frag"), b"garbage"),
                (zipfile.ZipInfo("task3.frag"), REF_FRAG),
            ],
        ),
        "duplicate",
        "passed",
    ),
    # the student's mistakes
    Hostile(
        "compile error",
        _write("compile-error.zip", course_zip(mutant("compile-error", "vert"), mutant("compile-error", "frag"))),
        "compile-error",
        "failed",
        "compile",
    ),
    Hostile(
        "link error",
        _write("link-error.zip", course_zip(mutant("link-error", "vert"), mutant("link-error", "frag"))),
        "link-error",
        "failed",
        "link",
    ),
    Hostile(
        "wrong matrix order",
        _write("matrix-order.zip", course_zip(mutant("matrix-order", "vert"), mutant("matrix-order", "frag"))),
        "matrix-order",
        "failed",
    ),
    Hostile("empty shaders", _folder("empty", {"task3.vert": b"", "task3.frag": b""}), "empty", "failed"),
    Hostile(
        "only a vertex shader", _folder("only-vertex", {"task3.vert": REF_VERT}), "only-vertex", "failed", "fragment"
    ),
    Hostile(
        "two equally likely pairs",
        _folder("two-pairs", {"a/x.vert": REF_VERT, "a/x.frag": REF_FRAG, "b/y.vert": REF_VERT, "b/y.frag": REF_FRAG}),
        "two-pairs",
        "failed",
        "equally likely",
    ),
    Hostile(
        "binary fragment shader",
        _folder("binary", {"task3.vert": REF_VERT, "task3.frag": bytes(range(256)) * 8}),
        "binary",
        "failed",
        "not text",
    ),
    Hostile(
        "NUL bytes in a shader",
        _folder("nul", {"task3.vert": REF_VERT, "task3.frag": REF_FRAG + b"\0\0\0"}),
        "nul",
        "failed",
    ),
    Hostile(
        "shader over the size cap",
        _folder("huge", {"task3.vert": REF_VERT, "task3.frag": REF_FRAG + b"// padding\n" * 30_000}),
        "huge",
        "failed",
        "256 KiB",
    ),
    Hostile(
        "a directory named like a shader",
        _folder("dir-shader", {"task3.vert/x": b"", "task3.frag": REF_FRAG}),
        "dir-shader",
        "failed",
    ),
    Hostile(
        "endless shader",
        _write("endless.zip", course_zip(frag=ENDLESS_FRAG)),
        "endless",
        "timeout",
        "did not finish within",
    ),
    Hostile("Mesa compiler crash", _write("crash.zip", course_zip(frag=_crash_frag())), "crash", "crashed"),
    Hostile(
        "200 unnamed uniforms", _write("uniforms.zip", course_zip(frag=_many_uniforms_frag(200))), "uniforms", "passed"
    ),
    # archives that attack the unpacker
    Hostile("zip bomb", _bomb, "zip-bomb", "failed", "cannot be unpacked"),
    Hostile(
        "path traversal",
        _write("traversal.zip", zip_of({"../task3.vert": REF_VERT, "task3.frag": REF_FRAG})),
        "traversal",
        "failed",
        "cannot be unpacked",
    ),
    Hostile(
        "absolute path",
        _write("absolute.zip", zip_of({"/tmp/task3.vert": REF_VERT, "task3.frag": REF_FRAG})),
        "absolute",
        "failed",
        "cannot be unpacked",
    ),
    Hostile(
        "symlink entry",
        _zip_with_info(
            "symlink.zip", [_symlink_entry("task3.vert", "/etc/passwd"), (zipfile.ZipInfo("task3.frag"), REF_FRAG)]
        ),
        "symlink",
        "failed",
    ),
    Hostile(
        "FIFO entry",
        _zip_with_info("fifo-entry.zip", [_fifo_entry("task3.vert"), (zipfile.ZipInfo("task3.frag"), REF_FRAG)]),
        "fifo-entry",
        "failed",
    ),
    Hostile(
        "file then folder of the same name",
        _write("file-folder.zip", zip_of({"x": b"1", "x/y/": b""})),
        "file-folder",
        "failed",
        "cannot be unpacked",
    ),
    Hostile(
        "entry name of 300 characters",
        _write("long-name.zip", zip_of({"a" * 300 + ".vert": REF_VERT})),
        "long-name",
        "failed",
        "cannot be unpacked",
    ),
    Hostile("20,000 files", _many_files, "many-files", "failed", "cannot be unpacked"),
    Hostile("nested archive", _nested, "nested", "failed", "nested"),
    Hostile("empty archive", _write("empty-archive.zip", zip_of({})), "empty-archive", "failed"),
    Hostile(
        "not a ZIP", _write("garbage.zip", b"PK\x03\x04" + os.urandom(64)), "garbage", "failed", "cannot be unpacked"
    ),
    Hostile("truncated ZIP", _write("truncated.zip", course_zip()[:300]), "truncated", "failed", "cannot be unpacked"),
    Hostile("RAR archive", _write("thesis.rar", b"Rar!\x1a\x07\x00" + b"\0" * 64), "thesis", "failed"),
    Hostile("tar archive", _write("tarball.tar.gz", b"\x1f\x8b\x08\x00" + b"\0" * 64), "tarball", "failed"),
    # special files: never opened, never waited on
    Hostile("FIFO named .zip", _fifo("fifo.zip"), "fifo", "failed", "not a regular file"),
    Hostile("FIFO named .vert", _fifo_in_folder, "fifo-shader", "failed", "not a regular file"),
    Hostile("symlink out of the folder", lambda r: os.symlink("/etc", r / "etc-link"), "etc-link", "failed"),
    # inputs that used to take super-linear time
    Hostile(
        "unterminated comments",
        _folder("comments", {"task3.vert": REF_VERT, "task3.frag": REF_FRAG, "noise.glsl": b"/*" * 96_000}),
        "comments",
        "passed",
    ),
    Hostile("unclosed raw strings", _raw_openers, "raw-openers", "passed"),
    Hostile("400 C++ files of shaders", _cpp_many, "cpp-many", "failed", "equally likely"),
    Hostile("#include doubling chain", _include_bomb, "include-bomb", "failed", "256 KiB"),
    Hostile(
        "#include cycle",
        _folder(
            "include-cycle",
            {
                "task3.vert": REF_VERT,
                "task3.frag": REF_FRAG.replace(b"out vec4", b'#include "a.glsl"\nout vec4', 1),
                "a.glsl": b'#include "b.glsl"\n',
                "b.glsl": b'#include "a.glsl"\n',
            },
        ),
        "include-cycle",
        "failed",
        "cycle",
    ),
    Hostile(
        "#include of nothing",
        _folder(
            "include-missing",
            {"task3.vert": REF_VERT, "task3.frag": REF_FRAG.replace(b"out vec4", b'#include "gone.glsl"\nout vec4', 1)},
        ),
        "include-missing",
        "failed",
        "#include",
    ),
    # things that are not submissions
    Hostile("a README", _write("README.txt", b"hello"), None, None, note="README.txt"),
    Hostile("a lone C++ file", _write("main.cpp", b"int main() {}\n"), None, None, note="main.cpp"),
]


@dataclass(frozen=True)
class Usage:
    """A command line that is the user's mistake: exit 2 and a message holding ``fragment``."""

    name: str
    argv: Callable[[Path], list[str]]
    fragment: str


REF_ARGS = [str(SHADERS / "reference" / "task3.vert"), str(SHADERS / "reference" / "task3.frag")]


def _suite_with(edit: Callable[[str], str]) -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        text = edit(SUITE.read_text(encoding="utf-8"))
        (d / "task3.toml").write_text(text, encoding="utf-8")
        for other in ("rubric.toml", "diagnoses.toml"):
            (d / other).write_bytes((SUITE.parent / other).read_bytes())
        return ["check", *REF_ARGS, "--suite", str(d / "task3.toml")]

    return argv


def _first(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def _bindings(content: bytes | None, as_dir: bool = False) -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        p = d / "bindings.toml"
        if as_dir:
            p.mkdir()
        else:
            p.write_bytes(content or b"")
        return ["check", *REF_ARGS, "--bindings", str(p)]

    return argv


def _file(d: Path) -> Path:
    (d / "a-file").write_text("x")
    return d / "a-file"


USAGE: list[Usage] = [
    Usage("missing shader", lambda d: ["check", str(d / "nope.vert"), str(d / "nope.frag")], "no such file"),
    Usage("three paths", lambda d: ["check", *REF_ARGS, REF_ARGS[0]], "VERT FRAG"),
    Usage("--timeout nan", lambda d: ["check", *REF_ARGS, "--timeout", "nan"], "--timeout"),
    Usage("--timeout 0", lambda d: ["check", *REF_ARGS, "--timeout", "0"], "--timeout"),
    Usage("--timeout -5", lambda d: ["check", *REF_ARGS, "--timeout", "-5"], "--timeout"),
    Usage("--memory-limit 0", lambda d: ["check", *REF_ARGS, "--memory-limit", "0"], "--memory-limit"),
    Usage("--junit is a folder", lambda d: ["check", *REF_ARGS, "--junit", str(d)], "--junit"),
    Usage(
        "--gradescope under a file",
        lambda d: ["check", *REF_ARGS, "--gradescope", str(_file(d) / "r.json")],
        "--gradescope",
    ),
    Usage("--report under a file", lambda d: ["check", *REF_ARGS, "--report", str(_file(d) / "rep")], "--report"),
    Usage("--report name too long", lambda d: ["check", *REF_ARGS, "--report", str(d / ("r" * 300))], "--report"),
    Usage("bindings not UTF-8", _bindings(b'[bindings]\nmodel = "\xff\xfe"\n'), "bindings"),
    Usage("bindings is a folder", _bindings(None, as_dir=True), "bindings"),
    Usage("bindings not TOML", _bindings(b"[bindings\n"), "TOML"),
    Usage("bindings without a table", _bindings(b"model = 'model'\n"), "[bindings]"),
    Usage("bindings unknown role", _bindings(b"[bindings]\nmodel = 'teapot'\n"), "unknown role"),
    Usage("bindings unknown interpretation", _bindings(b"[bindings]\nlightPosition = 'light_position:mars'\n"), "mars"),
    Usage("bindings name the program lacks", _bindings(b"[bindings]\nnoSuchUniform = 'model'\n"), "noSuchUniform"),
    Usage("bindings role of the wrong shape", _bindings(b"[bindings]\nmodel = 'light_position'\n"), "model"),
    Usage("suite is a folder", lambda d: ["check", *REF_ARGS, "--suite", str(d)], "suite"),
    Usage("suite not found", lambda d: ["check", *REF_ARGS, "--suite", str(d / "none.toml")], "not found"),
    Usage("suite not TOML", _suite_with(lambda t: t + "\n[[case]\n"), "TOML"),
    Usage("viewport 0", _suite_with(lambda t: _first(t, "viewport = [256, 256]", "viewport = [0, 256]")), "viewport"),
    Usage(
        "viewport of one value",
        _suite_with(lambda t: _first(t, "viewport = [256, 256]", "viewport = [256]")),
        "viewport",
    ),
    Usage(
        "viewport float",
        _suite_with(lambda t: _first(t, "viewport = [256, 256]", "viewport = [256.5, 256]")),
        "viewport",
    ),
    Usage(
        "viewport 100000 square",
        _suite_with(lambda t: _first(t, "viewport = [256, 256]", "viewport = [100000, 100000]")),
        "viewport",
    ),
    Usage(
        "translate of one value",
        _suite_with(lambda t: re.sub(r"translate = \[[^\]]*\]", "translate = [1.0]", t, count=1)),
        "translate",
    ),
    Usage("rotate_x not a number", _suite_with(lambda t: _first(t, "rotate_x = 25", 'rotate_x = "a"')), "rotate_x"),
    Usage("scale 0", _suite_with(lambda t: re.sub(r"scale = [^}]*}", "scale = 0 }", t, count=1)), "scale"),
    Usage(
        "thresholds missing",
        _suite_with(lambda t: re.sub(r"(?ms)^\[thresholds\].*?(?=^\[|\Z)", "", t, count=1)),
        "threshold",
    ),
    Usage("field of view 179.9", _suite_with(lambda t: _first(t, "fov = 45.0", "fov = 179.9")), "draws nothing"),
    Usage("grade into a file", lambda d: ["grade", str(SHADERS / "examples"), "--out", str(_file(d))], "--out"),
    Usage(
        "grade --timeout nan",
        lambda d: ["grade", str(SHADERS / "examples"), "--out", str(d / "o"), "--timeout", "nan"],
        "--timeout",
    ),
    Usage("grade of a file", lambda d: ["grade", str(_file(d)), "--out", str(d / "o")], "folder"),
    Usage(
        "damaged store",
        lambda d: (
            (d / "o").mkdir(),
            (d / "o" / "results.sqlite").write_bytes(b"not a database" * 100),
            ["grade", str(SHADERS / "examples"), "--out", str(d / "o"), "--resume"],
        )[-1],
        "results.sqlite",
    ),
]


@dataclass(frozen=True)
class Run:
    """A whole command line against hostile surroundings (an output path, a signal, a full disk,
    a closed stdout, …): ``argv(d)`` prepares ``d`` and returns the arguments after ``harness``;
    the run must exit with one of ``exits``, print no traceback, and have ``fragment`` in its
    stderr (case-insensitive); ``verify(d, proc)``, where given, asserts what else must hold (a
    file left untouched, the outputs written). ``run(d, cmd, env)`` replaces the plain
    ``subprocess.run`` where the case needs a signal or another environment."""

    name: str
    argv: Callable[[Path], list[str]]
    exits: tuple[int, ...]
    fragment: str = ""
    verify: Callable[[Path, object], None] | None = None
    run: Callable[[Path, list[str], dict[str, str]], object] | None = None


def build(folder: Path) -> Path:
    """Every hand-in of SUBMISSIONS under ``folder``; returns it."""
    folder.mkdir(parents=True, exist_ok=True)
    for h in SUBMISSIONS:
        h.make(folder)
    return folder


if __name__ == "__main__":
    out = build(Path(sys.argv[1]) / "submissions")
    print(f"{len(SUBMISSIONS)} hand-ins in {out}; {len(USAGE)} usage cases")
    for h in SUBMISSIONS:
        print(f"  {h.name:40s} -> {h.student or '(no row)'}: {h.status or h.note}")
