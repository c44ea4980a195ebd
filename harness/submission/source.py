"""Shader source text as a student wrote it, and where each line came from.

Students hand in CRLF files, byte-order marks, Latin-1 comments and ``#include`` lines;
the text given to the compiler must still map every line back to the student's file.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

_BOMS = (  # longest first: a UTF-32 LE BOM begins with the UTF-16 LE one
    (b"\xff\xfe\x00\x00", "utf-32-le"),
    (b"\x00\x00\xfe\xff", "utf-32-be"),
    (b"\xef\xbb\xbf", "utf-8"),
    (b"\xff\xfe", "utf-16-le"),
    (b"\xfe\xff", "utf-16-be"),
)
# BOM-less UTF-16 is told by its NULs in the first 4 KiB: every byte of one parity NUL but for at
# most 1 % (the high bytes of ASCII text are all NUL; Latin-1 letters too), none of the other
# parity, and the whole decodes with no U+0000 (a UTF-8 file with stray NULs has NULs at both
# parities or decodes to U+0000 and stays binary).
_SNIFF = 4096


def _bomless_utf16(data: bytes) -> str | None:
    if len(data) < 4 or len(data) % 2:
        return None
    sample = data[:_SNIFF]
    half = len(sample) // 2
    for enc, high, low in (("utf-16-le", sample[1::2], sample[0::2]), ("utf-16-be", sample[0::2], sample[1::2])):
        if low.count(0) == 0 and high.count(0) >= 0.99 * half:
            try:
                text = data.decode(enc)
            except UnicodeDecodeError:
                return None
            return None if "\0" in text else text
    return None


def unicode_text(data: bytes) -> str | None:
    """``data`` decoded where a byte-order mark or the NUL pattern of UTF-16 says its encoding
    (Visual Studio saves "Unicode" as UTF-16 LE with a BOM); None where neither does. Such text
    holds NUL bytes, so it is told apart before any binary check."""
    for bom, enc in _BOMS:
        if data.startswith(bom):
            try:
                return data[len(bom) :].decode(enc)
            except UnicodeDecodeError:
                return data[len(bom) :].decode(enc, "replace") if enc != "utf-8" else None
    return _bomless_utf16(data)


def decode(data: bytes) -> str:
    """Bytes to text: by byte-order mark (UTF-8, UTF-16 or UTF-32; dropped), BOM-less UTF-16 by its
    NULs, else UTF-8 or, failing that, Latin-1; newlines made LF (line numbers are kept: one line
    of text per line of the file in any of these encodings)."""
    text = unicode_text(data)
    if text is None:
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
