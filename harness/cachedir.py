"""Where the harness keeps what it computes once: the user's cache folder, never the package.

``$HARNESS_CACHE_DIR`` names the reference cache itself (tests and benchmarks point it at a
private folder); otherwise everything lives under ``$XDG_CACHE_HOME/shader-harness`` (by default
``~/.cache/shader-harness``): ``references/`` and Mesa's compiled shaders in ``mesa/``. An
installed wheel stays read-only in ``site-packages``.
"""

from __future__ import annotations

import os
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
