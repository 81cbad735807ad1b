"""The compiler switch of the kernels: ``jit`` (numba's ``njit``, cached on disk, no
fastmath) and, when numba is missing, a pass-through so that the modules still import."""

from __future__ import annotations

try:
    import numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - numba is a declared dependency
    numba = None
    HAVE_NUMBA = False

__all__ = ["HAVE_NUMBA", "jit"]

if HAVE_NUMBA:
    jit = numba.njit(cache=True, fastmath=False)
else:  # pragma: no cover
    def jit(f):
        return f
