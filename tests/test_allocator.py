"""The allocator keeps what a process frees (harness/allocator.py): a new image is old pages."""

from __future__ import annotations

import subprocess
import sys

import pytest

_FAULTS = """
import resource, sys
if sys.argv[1] == "harness":
    import harness  # noqa: F401  (the settings are made at import)
import numpy as np
def faults():
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt
def check():  # as a check does: 40 renders of a megabyte made, written, kept, then all freed
    images = [np.ones((256, 256, 4), np.float32) for _ in range(40)]
    del images
check()
before = faults()
for _ in range(5):
    check()
print(faults() - before)
"""


def _faults(mode: str) -> int:
    out = subprocess.run([sys.executable, "-c", _FAULTS, mode], capture_output=True, text=True, check=True)
    return int(out.stdout.strip())


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="mallopt is glibc's")
def test_a_freed_megabyte_serves_the_next_one_without_page_faults():
    from harness.allocator import keep_freed_memory

    assert keep_freed_memory()
    plain, kept = _faults("plain"), _faults("harness")
    # glibc's own policy gives the 40 MB back at the end of each check: the next one's are new
    # pages, 256 faults (4 KiB pages) a megabyte; kept, the same pages serve every check
    assert plain >= 5 * 40 * 200, plain
    assert kept < 500, kept
