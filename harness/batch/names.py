"""Names as found on disk, made into text every output takes: SQLite, CSV, JSON, XML, a terminal.

Python holds a file name that is not valid UTF-8 (a folder named ``b"\\xff\\xfe"``) with lone
surrogates (PEP 383's surrogateescape); encoding such a string as UTF-8 raises. The batch keeps
paths as found for opening them and writes :func:`readable_name`'s escaped form everywhere else.
"""

from __future__ import annotations

import re
from typing import Any

_SURROGATE = re.compile("[\ud800-\udfff]")


def _escape(m: re.Match) -> str:
    code = ord(m.group())
    if 0xDC80 <= code <= 0xDCFF:  # an undecodable byte of a file name (surrogateescape)
        return f"\\x{code - 0xDC00:02x}"
    return f"\\u{code:04x}"


def readable_name(text: str) -> str:
    """``text`` with each undecodable byte written ``\\xff`` (any other lone surrogate
    ``\\udXXX``): valid UTF-8 text a person can read. Everything else is unchanged."""
    return _SURROGATE.sub(_escape, text)


def readable(value: Any) -> Any:
    """:func:`readable_name` applied to every string of a JSON-like document, keys included
    (tuples become lists, as JSON has them); other values unchanged."""
    if isinstance(value, str):
        return readable_name(value)
    if isinstance(value, dict):
        return {readable(k): readable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [readable(v) for v in value]
    return value
