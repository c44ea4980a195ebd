"""Caps on what discovery reads, so that a hostile hand-in costs bounded work."""

from __future__ import annotations

MAX_SOURCE = 256 * 1024  # bytes per stage after includes are inlined


MAX_INCLUDE_DEPTH = 32


MAX_EMBEDDED = 16  # shaders taken from one C++ file, or sections from one shader file
