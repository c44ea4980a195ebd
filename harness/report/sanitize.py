"""Student text made printable: for a page (:func:`clean`) and for a terminal line (:func:`for_terminal`).

What a submission or its compiler wrote may carry terminal escapes, NULs, lone surrogates (a
file name that was not UTF-8) or bidi overrides that would garble a page or a terminal, or
forge a line of the output. Escaping for HTML is not done here: Jinja2's autoescape does it
(harness.report.templating), so this module never produces markup.

Both share one table of what no output carries raw (:data:`_CONTROL`). A page keeps line
breaks and tabs, and loses ANSI colour codes and control characters (each becomes U+FFFD).
A terminal line escapes them visibly instead (``\\x1b``, ``\\n``, ``\\u202e``), so a reader sees
that they were there, and escapes as well what moves the cursor or the line: tab, line feed,
carriage return, the C1 controls, the line and paragraph separators and the bidi controls,
which reorder what a line shows.
"""

from __future__ import annotations

import re

# no output carries these raw: C0 controls but tab, line feed and carriage return; DEL; lone
# surrogates (undecodable bytes of a file name); the noncharacters U+FFFE and U+FFFF
_CONTROL = r"\x00-\x08\x0b\x0c\x0e-\x1f\x7f\ud800-\udfff\ufffe\uffff"
# a terminal line carries none of these either: line feed and carriage return, the C1
# controls, the line and paragraph separators, and the bidi marks, embeddings, overrides and
# isolates; nor a tab (escaped, or expanded to spaces in source lines)
_LINE = r"\n\r\x80-\x9f\u2028\u2029\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069"

_CTRL = re.compile(f"[{_CONTROL}]")
_TERMINAL = re.compile(f"[{_CONTROL}{_LINE}\\t]")
_TERMINAL_BUT_TAB = re.compile(f"[{_CONTROL}{_LINE}]")
_ANSI = re.compile(r"\x1b\[[0-9;?]*[ -/]*[@-~]")
_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _text(text: object) -> str:
    return "" if text is None else str(text)


def clean(text: object) -> str:
    """Text as a str without ANSI colour codes and control characters (keeps \\n, \\r and \\t): for HTML."""
    s = _ANSI.sub("", _text(text))
    return _CTRL.sub("\ufffd", s)


def _escape(m: re.Match) -> str:
    ch = m.group()
    if ch in _NAMED:
        return _NAMED[ch]
    code = ord(ch)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def for_terminal(text: object, tabsize: int | None = None) -> str:
    """Text safe for one terminal line: every control character escaped visibly, the rest unchanged.

    C0 controls (``\\n``, ``\\r`` and ``\\t`` by name, others as ``\\x1b``), DEL, C1 controls,
    lone surrogates, U+FFFE/U+FFFF, U+2028/U+2029 and bidi controls (``\\u202e``) are escaped;
    printable text, non-ASCII letters included, passes unchanged. A backslash is not escaped, so
    GLSL's line continuations read as written. With ``tabsize`` (source lines), tabs become spaces
    to the next tab stop instead of ``\\t``.
    """
    s = _text(text)
    if tabsize is None:
        return _TERMINAL.sub(_escape, s)
    return _TERMINAL_BUT_TAB.sub(_escape, s).expandtabs(tabsize)


def terminal_lines(text: object, tabsize: int | None = None) -> list[str]:
    """A multi-line text as terminal lines (split at LF or CRLF), each escaped by :func:`for_terminal`.

    Always at least one line (``[""]`` for empty text); a trailing line break adds no empty line.
    """
    s = _text(text).replace("\r\n", "\n")
    lines = s.split("\n")
    if len(lines) > 1 and lines[-1] == "":
        lines.pop()
    return [for_terminal(ln, tabsize) for ln in lines]


def first_line(text: object) -> str:
    """The first non-empty line of cleaned text (a compiler log's headline)."""
    s = clean(text).strip()
    return s.splitlines()[0] if s else ""


def shorten(text: object, n: int) -> str:
    """Cleaned text cut to ``n`` characters, an ellipsis marking the cut."""
    s = clean(text)
    return s if len(s) <= n else s[: n - 1] + "…"
