"""Shader source text as a student wrote it, and where each line came from.

Students hand in CRLF files, byte-order marks, Latin-1 comments and ``#include`` lines;
the text given to the compiler must still map every line back to the student's file.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


def decode(data: bytes) -> str:
    """Bytes to text: UTF-8 (BOM dropped) or, failing that, Latin-1; newlines made LF."""
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = data.decode("latin-1")
    return text.replace("\r\n", "\n").replace("\r", "\n")


@dataclass
class ShaderSource:
    text: str
    path: str  # as shown to the user
    # origin of each line of ``text`` (1-based) as (file, line); None means (path, same line)
    line_map: list[tuple[str, int]] | None = field(default=None, repr=False)

    @classmethod
    def from_file(cls, path: str | Path) -> ShaderSource:
        p = Path(path)
        return cls(decode(p.read_bytes()), str(path))

    @classmethod
    def from_bytes(cls, data: bytes, path: str) -> ShaderSource:
        return cls(decode(data), path)

    def origin(self, line: int) -> tuple[str, int]:
        """The student's file and line for a line of ``text``."""
        if self.line_map and 1 <= line <= len(self.line_map):
            return self.line_map[line - 1]
        return self.path, line
