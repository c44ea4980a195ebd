"""The C allocator told to keep the memory a process frees, for the next image.

A check allocates and frees some 100 MB of images and windows (40 renders of a megabyte, their
comparisons, the fragment stage's renders). glibc's malloc gives freed memory back to the kernel
(``trim``) and serves large arrays from fresh mappings (``mmap``, a threshold it adjusts as it
goes), so many a new array is new pages, each a page fault and a page of zeros: 4,800 faults per
submission of the benchmark batch, 9,000 to 14,000 per check of one pair checked again and again.
Kept, freed memory serves the next array: in one process grading the benchmark's 50 submissions,
240,000 page faults -> 58,000; a pair checked again and again, 9,000-12,000 faults a check -> 20
and 126-136 -> 103-119 ms; a worker's peak RSS the same (560-600 MiB). ``benchmarks/README.md``
(9) has the figures.
"""

from __future__ import annotations

import ctypes
import sys

# glibc's mallopt parameters (malloc.h)
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
TRIM_THRESHOLD = 2**30  # free memory at the heap's top kept up to this much
MMAP_THRESHOLD = 32 * 2**20  # arrays below this come from the heap (glibc's largest allowed value)


def keep_freed_memory() -> bool:
    """Whether the allocator took the settings: only glibc's does (elsewhere nothing changes)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    # both: a trim threshold alone also fixes the mmap threshold at its default (128 KiB), and
    # every image then came from a fresh mapping (670,000 faults instead of 240,000)
    return bool(mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD)) and bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD))
