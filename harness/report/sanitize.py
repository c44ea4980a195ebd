"""Student text made printable: ANSI colour codes dropped, control characters replaced.

What a submission or its compiler wrote may carry terminal escapes, NULs or lone surrogates
that would garble a page or a terminal. Escaping for HTML is not done here: Jinja2's autoescape
does it (harness.report.templating), so this module never produces markup.
"""

from __future__ import annotations

import re

_CTRL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f\ud800-\udfff\ufffe\uffff]")
_ANSI = re.compile(r"\x1b\[[0-9;?]*[ -/]*[@-~]")


def clean(text: object) -> str:
    """Text as a str without ANSI colour codes and control characters (keeps \\n and \\t)."""
    s = "" if text is None else str(text)
    s = _ANSI.sub("", s)
    return _CTRL.sub("\ufffd", s)


def first_line(text: object) -> str:
    """The first non-empty line of cleaned text (a compiler log's headline)."""
    s = clean(text).strip()
    return s.splitlines()[0] if s else ""


def shorten(text: object, n: int) -> str:
    """Cleaned text cut to ``n`` characters, an ellipsis marking the cut."""
    s = clean(text)
    return s if len(s) <= n else s[: n - 1] + "…"
