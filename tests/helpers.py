"""Plain helpers shared by the tests (fixtures live in conftest.py)."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHADERS = ROOT / "shaders"


def pair(folder: Path):
    """The (vertex, fragment) ShaderSources of a shader pair folder."""
    from harness.submission.source import ShaderSource

    return (ShaderSource.from_file(next(folder.glob("*.vert"))), ShaderSource.from_file(next(folder.glob("*.frag"))))


def zip_bytes(files: dict[str, str | bytes]) -> bytes:
    """A ZIP archive in memory: archive name -> content."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in files.items():
            zf.writestr(name, data)
    return buf.getvalue()
