"""numba's on-disk cache, loaded the light way: what a job pays for its compiled code.

numba's own cache load (``FunctionCache.load_overload``, reached from a ``cfunc`` decorator or
a dispatcher's first call) refreshes the target context first: it imports and installs every
lowering registry numba has (numba.np.*, typed containers, jitclass, ...), ~0.3-0.5 s of a
job's start-up that only *compiling* needs. Rebuilding cached object code needs the context's
code generator, its C helpers and math symbols (set up when the context is created) and
numba's runtime (``rtsys.initialize``). The two functions here do just that, then read the
cache entry as numba does (``FunctionCache._load_overload``: the same index key and rebuild),
so the machine code is the cached code numba itself would load. On a cache miss, or if any of
the numba internals used here differ, they fall back to numba's public path (refresh, load
or compile, save). Consequence: numba's check that scipy's BLAS integer width matches its
own (run when ``numba.np.linalg`` is first imported) runs only where numba refreshes; BLAS
itself is looked up by numba's C helpers at the first call, as always.
"""

from __future__ import annotations

__all__ = ["cached_cfunc", "load_cached_overload"]


def cached_cfunc(pyfunc, sig):
    """``numba.cfunc(sig, cache=True)(pyfunc)``, from numba's cache the light way (see the
    module docstring) where the cache has it, else by that decorator."""
    import numba

    try:
        from numba.core import sigutils
        from numba.core.ccallback import CFunc
        from numba.core.compiler_lock import global_compiler_lock
        from numba.core.runtime import nrt

        cf = CFunc(pyfunc, sigutils.normalize_signature(sig), locals={}, options={})
        cf.enable_caching()
        with global_compiler_lock:
            ctx = cf._targetdescr.target_context
            nrt.rtsys.initialize(ctx)
            cres = cf._cache._load_overload(cf._sig, ctx)
            if cres is not None:
                cf._library = cres.library
                cf._wrapper_name = cres.fndesc.llvm_cfunc_wrapper_name
                cf._wrapper_address = cf._library.get_pointer_to_function(cf._wrapper_name)
                cf._cache_hits += 1
                if cf.address:
                    return cf
    except Exception:  # noqa: BLE001 - any drift of numba's internals: the public way
        pass
    return numba.cfunc(sig, cache=True)(pyfunc)


def load_cached_overload(dispatcher, args) -> bool:
    """Add the cached overload of the numba ``dispatcher`` for the types of ``args`` (the
    values it will be called with, or values of the same types) the light way; True if the
    dispatcher has it now. False leaves the dispatcher as it was: its first call then loads
    or compiles as usual."""
    try:
        from numba.core.compiler_lock import global_compiler_lock
        from numba.core.runtime import nrt

        argtypes = tuple(dispatcher.typeof_pyval(a) for a in args)
        with global_compiler_lock:
            if dispatcher.overloads.get(argtypes) is not None:
                return True
            ctx = dispatcher.targetctx
            nrt.rtsys.initialize(ctx)
            cres = dispatcher._cache._load_overload(argtypes, ctx)
            if cres is None or cres.objectmode:
                return False
            dispatcher._cache_hits[argtypes] += 1
            ctx.insert_user_function(cres.entry_point, cres.fndesc, [cres.library])
            dispatcher.add_overload(cres)
            return dispatcher.overloads.get(argtypes) is not None
    except Exception:  # noqa: BLE001 - any drift of numba's internals: the public way
        return False
