"""The compiled callback's stage function from numba's own on-disk cache.

:func:`cached_cfunc` is ``numba.cfunc(sig, cache=True)(pyfunc)``: numba's public caching
(``cache=True``, files in ``__pycache__`` beside the source or under ``NUMBA_CACHE_DIR``),
as the kernels' ``@njit(cache=True)``. Earlier versions loaded the cache through numba's
internals to skip its target-context refresh at the first load (about 0.3-0.5 s per process;
issue 25 removed them); a sweep hides that cost in its warm workers
(``hydra/launcher=warm``), which load the compiled code once per worker.
"""

from __future__ import annotations

__all__ = ["cached_cfunc"]


def cached_cfunc(pyfunc, sig):
    """``numba.cfunc(sig, cache=True)(pyfunc)``: compiled on first use in a fresh checkout,
    loaded from numba's cache after."""
    import numba

    return numba.cfunc(sig, cache=True)(pyfunc)
