"""GL entry points moderngl does not wrap, called through ctypes on the current context.

The harness's contexts are EGL's (moderngl's EGL backend), and Mesa and NVIDIA give every core
function through ``eglGetProcAddress`` (EGL_KHR_get_all_proc_addresses). PyOpenGL would do,
but importing its GL module took 0.1 to 0.2 s and its first calls more: a large part of a check.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools


class GLUnavailable(RuntimeError):
    """The driver does not give a GL function the harness needs."""


@functools.cache
def _get_proc_address():
    try:
        egl = ctypes.CDLL("libEGL.so.1")  # the library moderngl's EGL backend loads
    except OSError:
        egl = ctypes.CDLL(ctypes.util.find_library("EGL") or "libEGL.so")
    gpa = egl.eglGetProcAddress
    gpa.restype, gpa.argtypes = ctypes.c_void_p, [ctypes.c_char_p]
    return gpa


def function(name: str, restype, *argtypes):
    """The GL function ``name`` with this C signature."""
    address = _get_proc_address()(name.encode())
    if not address:
        raise GLUnavailable(f"the GL driver does not give {name}")
    return ctypes.CFUNCTYPE(restype, *argtypes)(address)
