"""Compilation of the control step's plain-float kernels with numba, when it is installed.

The kernels (``*_t`` functions: dual-quaternion products, the DH chain, the whole-body state, the
laws' task) are ordinary Python on floats, tuples and small arrays.  :func:`jit` compiles them
with ``numba.njit`` (cached on disk next to the source, or in the user's cache directory where
that is read-only), which makes the control step faster than the same step written with DQ
Robotics (``make bench`` prints both).  The source is the only implementation either way:
without numba, or with ``WBC_JIT=0`` in the environment, the same functions run as plain
Python, slower but with the same results (a test compares the two).

The first call of a kernel with new argument types compiles it (tens of seconds for both laws'
tick kernels on a cold cache, a fraction of a second to load them once cached: the README's
table has the figures); the controller warms its kernels up before it ticks, and a signal
during that ends it at once.

Numba's cache notices when a kernel's own file changes, not when a kernel it calls from another
file does: after editing a kernel, ``make clean-jit`` (or delete the ``*.nbi`` / ``*.nbc`` files
under ``__pycache__``).  ``test_jit.py`` catches a stale cache: compiled and plain runs differ.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, TypeVar, cast

__all__ = ["JIT_ENABLED", "c_function", "jit", "pack"]

F = TypeVar("F", bound=Callable[..., Any])


def _numba_njit() -> Callable[[F], F] | None:
    if os.environ.get("WBC_JIT", "1").strip().lower() in ("0", "false", "no", "off"):
        return None
    try:
        import numba
    except ImportError:  # numba is optional: a plain-Python step is correct, only slower
        return None
    return cast("Callable[[F], F]", numba.njit(cache=True, nogil=True))


_NJIT = _numba_njit()

#: Whether :func:`jit` compiles (numba present and not disabled by ``WBC_JIT=0``).
JIT_ENABLED = _NJIT is not None


def jit(fn: F) -> F:
    """``numba.njit(cache=True)`` of ``fn`` where numba is available, else ``fn`` itself."""
    return fn if _NJIT is None else _NJIT(fn)


def c_function(library: str, name: str, pointers: int) -> Any:
    """The C function ``void name(void *, ...)`` of the shared library at ``library``, with
    ``pointers`` pointer arguments, as kernels call it (the addresses as ints,
    ``array.ctypes.data``): where kernels are compiled, a numba external function, which
    numba's linker resolves by name (a kernel loaded from the cache stays valid; the library
    is loaded for it now); in plain Python, the ctypes function."""
    if JIT_ENABLED:
        import llvmlite.binding
        from numba import types

        llvmlite.binding.load_library_permanently(library)
        return types.ExternalFunction(name, types.void(*([types.intp] * pointers)))
    import ctypes

    fn = getattr(ctypes.CDLL(library), name)
    fn.argtypes = [ctypes.c_void_p] * pointers
    fn.restype = None
    return fn


def pack(settings: Any) -> Any:
    """A kernel's settings (a NamedTuple of floats, ints, bools and float arrays) as one
    structured numpy array of shape (1,) with the same field names.

    Kernels read it as ``settings[0].name``, as they would the NamedTuple, but numba takes it
    several times faster on each call from Python (a NamedTuple's type is worked out field by
    field every time).
    """
    import numpy as np

    fields: list[tuple[Any, ...]] = []
    for name, value in zip(settings._fields, settings, strict=True):
        if isinstance(value, np.ndarray):
            fields.append((name, np.float64, value.shape))
        elif isinstance(value, bool | np.bool_):
            fields.append((name, np.bool_))
        elif isinstance(value, int | np.integer):
            fields.append((name, np.int64))
        else:
            fields.append((name, np.float64))
    out = np.zeros(1, dtype=np.dtype(fields, align=True))
    for name, value in zip(settings._fields, settings, strict=True):
        out[0][name] = value
    out.setflags(write=False)
    # Plain Python reads fields as attributes of a recarray's records (numba takes a recarray
    # too, but as slowly as the NamedTuple).
    return out if JIT_ENABLED else out.view(np.recarray)

