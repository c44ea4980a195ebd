"""Where the harness keeps what it computes once: the user's cache folder, never the package.

``$HARNESS_CACHE_DIR`` names the reference cache itself (tests and benchmarks point it at a
private folder); otherwise everything lives under ``$XDG_CACHE_HOME/shader-harness`` (by default
``~/.cache/shader-harness``): ``references/`` (with the checked suites in ``suites/`` and the
diagnosis's lighting bases in ``diagnosis/``) and Mesa's compiled shaders in ``mesa/``. An
installed wheel stays read-only in ``site-packages``. What is kept is keyed by
:func:`code_hash` of the code that makes it, so a changed harness never trusts it.

A cache costs only time: every file of it is read by :func:`harness.safefile.read_cached`
(a regular file, not a link, at most :data:`MAX_CACHE_FILE` bytes), and one that is absent,
damaged, a FIFO, a device or too large is made again; one that cannot be written (read-only,
full, over quota) is not kept, and grading goes on, the same.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable
from functools import cache
from importlib.resources import files
from pathlib import Path

# The largest file the harness keeps is a suite's lighting bases (harness.judge.diagnosis): 20 MB
# for the default suite's 40 renders of 256x256. 256 MiB holds those of a suite 12 times larger
# and is read in well under a second; a larger file is made again instead of read (time only),
# and never fills a grading child's memory (its limit is at least 1.5 GiB, batch.options).
MAX_CACHE_FILE = 256 * 2**20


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
        text = root.joinpath(*rel.split("/")).read_bytes()  # the harness's own code, as installed
        h.update(rel.encode() + b"\0" + len(text).to_bytes(8, "little") + text)
    return h.hexdigest()
