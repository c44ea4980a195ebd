"""Student text made printable: for a page (:func:`clean`) and for a terminal line (:func:`for_terminal`).

What a submission or its compiler wrote may carry terminal escapes, NULs, lone surrogates (a
file name that was not UTF-8) or bidi overrides that would garble a page or a terminal, or
forge a line of the output. Escaping for HTML is not done here: Jinja2's autoescape does it
(harness.report.templating), so this module never produces markup.

One policy for every output (issue 24, item 7): no output carries raw a character of
:data:`_CONTROL` or :data:`_LINE` (C0 and C1 controls, DEL, lone surrogates, U+FFFE/U+FFFF, the
line and paragraph separators, the bidi marks, embeddings, overrides and isolates, which reorder
what a line shows). How each output shows them:

* a page (:func:`clean`) keeps line breaks and tabs, drops ANSI colour codes and shows every
  other one as U+FFFD;
* a terminal line (:func:`for_terminal`) and a one-line cell of a file (results.csv, JUnit
  attributes: :func:`for_cell`) escape them visibly (``\\x1b``, ``\\n``, ``\\u202e``), so a reader
  sees that they were there;
* a text of several lines in a file (JUnit bodies, Gradescope's output: :func:`for_text`)
  escapes them the same way but keeps line feeds and tabs.

:func:`spreadsheet_cell` adds what a CSV cell needs besides: a cell a spreadsheet would take
for a formula gets a leading single quote (OWASP's advice against CSV injection).
"""

from __future__ import annotations

import re

# no output carries these raw: C0 controls but tab, line feed and carriage return; DEL; lone
# surrogates (undecodable bytes of a file name); the noncharacters U+FFFE and U+FFFF; the C1
# controls, the line and paragraph separators, and the bidi marks, embeddings, overrides and
# isolates (a right-to-left override makes "gpj.exe" read "exe.jpg")
_CONTROL = (
    r"\x00-\x08\x0b\x0c\x0e-\x1f\x7f\ud800-\udfff\ufffe\uffff"
    r"\x80-\x9f\u2028\u2029\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069"
)
# one line of text carries none of these either: line feed and carriage return (and no tab,
# escaped, or expanded to spaces in source lines)
_LINE = r"\n\r"

_CTRL = re.compile(f"[{_CONTROL}]")
_TEXT = re.compile(f"[{_CONTROL}\\r]")
_TERMINAL = re.compile(f"[{_CONTROL}{_LINE}\\t]")
_TERMINAL_BUT_TAB = re.compile(f"[{_CONTROL}{_LINE}]")
_ANSI = re.compile(r"\x1b\[[0-9;?]*[ -/]*[@-~]")
_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _text(text: object) -> str:
    return "" if text is None else str(text)


def clean(text: object) -> str:
    """Text as a str without ANSI colour codes; every other control character (the table
    above: C0, C1, bidi controls, separators) shown as U+FFFD; keeps \\n, \\r and \\t: for HTML."""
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


def for_cell(text: object) -> str:
    """One cell of a file (a results.csv field, an XML attribute): :func:`for_terminal`'s escaping,
    the same text a terminal line shows."""
    return for_terminal(text)


def for_text(text: object) -> str:
    """A text of several lines in a file (a JUnit body, Gradescope's output): every control
    character escaped visibly as :func:`for_terminal` does, line feeds and tabs kept (CRLF as LF)."""
    return _TEXT.sub(_escape, _text(text).replace("\r\n", "\n"))


# what a spreadsheet takes for the start of a formula (OWASP, "CSV Injection"); a full-width
# variant is normalised to these by some spreadsheets, so it counts too
_FORMULA_START = ("=", "+", "-", "@", "\t", "\r", "\uff1d", "\uff0b", "\uff0d", "\uff20")


def spreadsheet_cell(text: object) -> str:
    """A CSV cell no spreadsheet runs: :func:`for_cell`'s escaping, and a leading single quote
    where the text starts with ``=``, ``+``, ``-``, ``@``, a tab or a carriage return (OWASP's
    advice; the quote shows, and a reader of the CSV strips it to get the text back)."""
    raw = _text(text)
    s = for_cell(raw)
    return "'" + s if raw.startswith(_FORMULA_START) else s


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
