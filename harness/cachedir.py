"""Where the harness keeps what it computes once: the user's cache folder, never the package.

``$HARNESS_CACHE_DIR`` names the reference cache itself (tests and benchmarks point it at a
private folder); otherwise everything lives under ``$XDG_CACHE_HOME/shader-harness`` (by default
``~/.cache/shader-harness``): ``references/`` (with the checked suites in ``suites/`` and the
diagnosis's lighting bases in ``diagnosis/``) and Mesa's compiled shaders in ``mesa/``. An
installed wheel stays read-only in ``site-packages``. What is kept is keyed by
:func:`code_hash` of the code that makes it, so a changed harness never trusts it.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable
from functools import cache
from importlib.resources import files
from pathlib import Path


def user_cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "shader-harness"


def references_dir() -> Path:
    env = os.environ.get("HARNESS_CACHE_DIR")
    return Path(env) if env else user_cache_dir() / "references"


def mesa_cache_dir() -> Path:
    """For MESA_SHADER_CACHE_DIR: llvmpipe's first draw of a program costs 40-60 ms without it, 8 with it."""
    return user_cache_dir() / "mesa"


def code_hash(paths: Iterable[str]) -> str:
    """SHA-256 (hex) of package files, by path inside ``harness`` ("scene/suite.py"), as
    installed (a wheel or a checkout): each file's path, length and bytes, in the order given."""
    return _code_hash(tuple(paths))


@cache
def _code_hash(paths: tuple[str, ...]) -> str:
    h = hashlib.sha256()
    root = files("harness")
    for rel in paths:
        text = root.joinpath(*rel.split("/")).read_bytes()
        h.update(rel.encode() + b"\0" + len(text).to_bytes(8, "little") + text)
    return h.hexdigest()
