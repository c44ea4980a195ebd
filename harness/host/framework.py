"""A course framework folder (the RTG framework of the assignment's year), opened and checked.

The harness never carries the course's code: the course supplies its framework as an input
(``--framework DIR`` or the course setting) and the harness builds over a scratch copy of the
parts task3 needs (:data:`NEEDED`), never changing the folder it was given.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from harness.errors import UsageError, shown

GPT = "build/dependencies/GL_platform_tools"
# What building task3 headless needs, relative to the framework's root (the folder holding
# source/ and build/). The X11 window/context/application parts are replaced (harness/host/native).
NEEDED = (
    "source/framework/BasicRenderer.h",
    "source/framework/BasicRenderer.cpp",
    f"{GPT}/include/GL/platform/Application.h",
    f"{GPT}/include/GL/platform/Context.h",
    f"{GPT}/include/GL/platform/Window.h",
    f"{GPT}/include/GL/platform/Renderer.h",
    f"{GPT}/include/GL/platform/DisplayHandler.h",
    f"{GPT}/include/GL/platform/DefaultDisplayHandler.h",
    f"{GPT}/include/GL/platform/InputHandler.h",
    f"{GPT}/include/GL/platform/interface.h",
    f"{GPT}/source/DefaultDisplayHandler.cpp",
    f"{GPT}/source/x11/X11Input.h",
    f"{GPT}/source/x11/include/GL/gl.h",
)
# Folders copied whole into the scratch tree (headers a hand-in may include: the math library).
COPIED_DIRS = ("source/framework", f"{GPT}/include", f"{GPT}/source/x11/include")
COPIED_FILES = (f"{GPT}/source/DefaultDisplayHandler.cpp", f"{GPT}/source/x11/X11Input.h")
GL_H = f"{GPT}/source/x11/include/GL/gl.h"
# The include folders of the course's CMake (framework/CMakeLists.txt, GL_platform_tools' CMake, non-WIN32).
INCLUDE_DIRS = (f"{GPT}/source", f"{GPT}/source/x11/include", f"{GPT}/include", "source/framework", "source")
_MAX_FILE = 8 * 2**20  # no framework header or source comes near (gl.h is 260 KB)


@dataclass(frozen=True)
class Framework:
    root: Path

    @classmethod
    def open(cls, path: str | Path) -> Framework:
        """The framework at ``path`` (its root, or a folder holding ``rtg/``); UsageError naming
        what is missing otherwise."""
        p = Path(path)
        if not p.is_dir():
            raise UsageError(
                f"framework {shown(p)}: not a folder; give the course framework's root (it holds source/ and build/)"
            )
        if not (p / "source").is_dir() and (p / "rtg" / "source").is_dir():
            p = p / "rtg"
        missing = [rel for rel in NEEDED if not (p / rel).is_file()]
        if missing:
            more = f" and {len(missing) - 3} more" if len(missing) > 3 else ""
            raise UsageError(
                f"framework {shown(p)}: {', '.join(missing[:3])}{more} missing; give the course framework's root "
                "(the folder with source/framework and build/dependencies/GL_platform_tools)"
            )
        return cls(p.resolve())

    def files(self) -> list[str]:
        """Every file the scratch tree copies, relative to the root, sorted."""
        out = set(COPIED_FILES)
        for d in COPIED_DIRS:
            for f in (self.root / d).rglob("*"):
                if f.is_file() and not f.is_symlink():
                    out.add(f.relative_to(self.root).as_posix())
        return sorted(out)

    @cached_property
    def content_hash(self) -> str:
        """SHA-256 of every copied file's path and bytes: the framework part's cache key."""
        h = hashlib.sha256()
        for rel in self.files():
            data = self.read(rel)
            h.update(rel.encode() + b"\0" + len(data).to_bytes(8, "little") + data)
        return h.hexdigest()

    def read(self, rel: str) -> bytes:
        path = self.root / rel
        if path.stat().st_size > _MAX_FILE:
            raise UsageError(
                f"framework {shown(path)}: larger than {_MAX_FILE >> 20} MiB; is this the course framework?"
            )
        return path.read_bytes()

    @cached_property
    def cxx_standard(self) -> str:
        """The ``-std=`` of the course CMake's non-WIN32 branch (``-std=c++11`` in 2016), or c++11."""
        cmake = self.root / "build/cmake/CMakeLists.txt"
        if cmake.is_file():
            m = re.search(r'CMAKE_CXX_FLAGS\s+"[^"]*(-std=[\w+]+)', cmake.read_text(encoding="utf-8", errors="replace"))
            if m:
                return m[1]
        return "-std=c++11"
