"""Build the bundled example submissions (ZIP archives in the course layout).

    python shaders/examples/make_examples.py

Each archive holds ``rtg/src/task3/main.cpp`` (a stub: this harness grades the shaders only),
``rtg/assets/shaders/task3/task3.vert|frag`` from ``shaders/reference`` or
``shaders/mutants/<code>/``, and a task 2 shader pair the discovery must pass over (the
default preference picks the ``task3`` folder). The archives are deterministic: fixed
timestamps, permissions and entry order, so rebuilding them changes nothing in git.
"""

from __future__ import annotations

import sys
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
SHADERS = HERE.parent
EXAMPLES = {
    # archive name -> folder with task3.vert and task3.frag
    "reference": SHADERS / "reference",
    "matrix-order": SHADERS / "mutants" / "matrix-order",
    "normals-untransformed": SHADERS / "mutants" / "normals-untransformed",
    "compile-error": SHADERS / "mutants" / "compile-error",
}
STAMP = (2016, 12, 6, 23, 59, 0)  # the assignment's deadline

MAIN_CPP = """\
// task 3: "Going 3D" (the application code is not graded by shader-harness)
#include <framework/application.h>

int main(int argc, char* argv[])
{
\treturn rtg::run_application("task3", argc, argv, "assets/shaders/task3/task3.vert",
\t                            "assets/shaders/task3/task3.frag");
}
"""
TASK2_VERT = """\
#version 330 core
// task 2: a 2D shape, kept in the archive like a real hand-in
in vec2 position;
void main() { gl_Position = vec4(position, 0.0, 1.0); }
"""
TASK2_FRAG = """\
#version 330 core
out vec4 color;
void main() { color = vec4(1.0, 0.5, 0.0, 1.0); }
"""


def _add(zf: zipfile.ZipFile, name: str, data: bytes) -> None:
    info = zipfile.ZipInfo(name, STAMP)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = 0o100644 << 16
    info.create_system = 3  # unix
    zf.writestr(info, data, compresslevel=9)


def build(name: str, shader_dir: Path, out_dir: Path = HERE) -> Path:
    files = {
        "rtg/src/task2/main.cpp": MAIN_CPP.replace("task3", "task2").encode(),
        "rtg/assets/shaders/task2/task2.vert": TASK2_VERT.encode(),
        "rtg/assets/shaders/task2/task2.frag": TASK2_FRAG.encode(),
        "rtg/src/task3/main.cpp": MAIN_CPP.encode(),
        "rtg/assets/shaders/task3/task3.vert": (shader_dir / "task3.vert").read_bytes(),
        "rtg/assets/shaders/task3/task3.frag": (shader_dir / "task3.frag").read_bytes(),
    }
    path = out_dir / f"{name}.zip"
    with zipfile.ZipFile(path, "w") as zf:
        for arc in sorted(files):
            _add(zf, arc, files[arc])
    return path


def main() -> int:
    missing = [str(d) for d in EXAMPLES.values() if not (d / "task3.vert").is_file()]
    if missing:
        print("missing shader folders: " + ", ".join(missing), file=sys.stderr)
        return 1
    for name, d in EXAMPLES.items():
        print(build(name, d).relative_to(SHADERS.parent))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
