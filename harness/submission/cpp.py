"""A linear scanner of C++ source for its comments, raw strings and string literals, where course
frameworks keep shaders."""

from __future__ import annotations

import bisect
import re

# where a C++ comment, raw string, string or character literal may begin
_CPP_START = re.compile(r'//|/\*|\'|(?<![A-Za-z0-9_])(?:u8|u|U|L)?(R?)"')


_RAW_OPEN = re.compile(r'([^\s()\\"]{0,16})\(')


# every place a raw string could close, ``)delimiter"``: a delimiter holds no ')', so the ')' before
# a '"' is the only one that can start a closing there, and closings never overlap
_RAW_CLOSE = re.compile(r'\)([^\s()\\"]{0,16})"')


# possessive: an unterminated literal fails in one pass over its line
_STRING = re.compile(r'"((?:[^"\\\n]|\\.)*+)"', re.DOTALL)


_CHAR = re.compile(r"'(?:[^'\\\n]|\\.)*+'")


_ESCAPE = re.compile(r"\\(?:([0-7]{1,3})|x([0-9A-Fa-f]+)|u([0-9A-Fa-f]{4})|U([0-9A-Fa-f]{8})|(\n)|(.))", re.DOTALL)


_SIMPLE_ESCAPES = {"n": "\n", "t": "\t", "r": "\r", "a": "\a", "b": "\b", "f": "\f", "v": "\v"}


def unescape(body: str) -> str:
    """A C string literal's characters (escapes decoded; a backslash-newline joins lines)."""

    def one(m: re.Match) -> str:
        octal, hexa, u4, u8, newline, other = m.groups()
        if newline:
            return ""
        if octal or hexa or u4 or u8:
            code = int(octal, 8) if octal else int(hexa or u4 or u8, 16)
            return chr(code) if code <= 0x10FFFF else "\ufffd"
        return _SIMPLE_ESCAPES.get(other, other)

    return _ESCAPE.sub(one, body)


class _RawClosings:
    """Where each delimiter's ``)delimiter"`` closings are, found in one pass over the text the
    first time a raw string opens (searching the rest of the text from each unclosed opener,
    each with its own delimiter, was quadratic)."""

    def __init__(self, text: str):
        self.at: dict[str, list[int]] = {}
        for m in _RAW_CLOSE.finditer(text):
            self.at.setdefault(m.group(1), []).append(m.start())

    def find(self, delimiter: str, start: int) -> int:
        """The first closing of ``delimiter`` at or after ``start``, or -1."""
        where = self.at.get(delimiter)
        if not where:
            return -1
        i = bisect.bisect_left(where, start)
        return where[i] if i < len(where) else -1


def literals(text: str):
    """The comments, raw strings and ordinary string literals of C++ source: (kind, start, end,
    body, where the body starts). Linear in the text (up to a logarithm): a comment's end is
    searched for once, every raw-string closing is indexed in one pass, and an unterminated
    literal (ill-formed C++) ends at its line's end."""
    pos, closings = 0, None
    while (m := _CPP_START.search(text, pos)) is not None:
        tok, start = m.group(0), m.start()
        if tok in ("//", "/*"):
            end = text.find("\n" if tok == "//" else "*/", m.end())
            pos = len(text) if end < 0 else end + (0 if tok == "//" else 2)
            yield "comment", start, pos, "", start
            continue
        if m.group(1):  # R"delimiter( ... )delimiter"
            d = _RAW_OPEN.match(text, m.end())
            if d is not None:
                closings = closings or _RawClosings(text)
                close = closings.find(d.group(1), d.end())
                if close >= 0:
                    pos = close + len(d.group(1)) + 2
                    yield "raw", start, pos, text[d.end() : close], d.end()
                    continue
            pos = m.end()
            continue
        lit = (_CHAR if tok == "'" else _STRING).match(text, m.end() - 1)
        if lit is None:  # unterminated: go on at the next line
            end = text.find("\n", m.end())
            pos = len(text) if end < 0 else end
            continue
        pos = lit.end()
        if tok != "'":
            yield "string", start, pos, lit.group(1), lit.start(1)


class LineCounter:
    """The line of each of a series of increasing offsets into a text, counted on from the last
    (a line count from the start for each would be quadratic in a file of many literals)."""

    def __init__(self, text: str):
        self.text, self.pos, self.line = text, 0, 1

    def __call__(self, offset: int) -> int:
        if offset < self.pos:
            self.pos, self.line = 0, 1
        self.line += self.text.count("\n", self.pos, offset)
        self.pos = offset
        return self.line


def string_runs(text: str, literals: list) -> list[list[tuple[str, int]]]:
    """Runs of adjacent ordinary string literals (only spaces and comments between them), each
    literal as (its decoded characters, its line in ``text``)."""
    runs: list[list[tuple[str, int]]] = []
    current: list[tuple[str, int]] = []
    end, line_of = 0, LineCounter(text)
    for kind, start, stop, body, _ in literals:
        if kind == "raw" or text[end:start].strip():
            current = []  # code or a raw string between literals: a new run begins
        end = stop
        if kind == "string":
            if not current:
                runs.append(current)
            current.append((unescape(body), line_of(start)))
    return runs
