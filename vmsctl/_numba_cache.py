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
or compile, save). numba's check that scipy's BLAS integer width matches its own (run when
``numba.np.linalg`` is first imported) is made here without that import
(:func:`lapack_widths_match`); BLAS itself is looked up by numba's C helpers at the first
call, as always.

Four more costs of the cache load are cut the same way (issue 17), each with its fallback:

- :func:`lazy_numba_environments`: a cache entry pickles one "environment" per compiled
  function, which numba rebuilds by importing the function's module for its globals. For
  numba's own overloads (np.linalg, np.* math) that imports numba.np.linalg, numba.np.arraymath,
  numba.np.arrayobj, ... (~0.2-0.3 s), whose globals nopython code never reads (only object
  mode's lowering does; a cached nopython function reads its environment's ``consts`` only).
  While a cache entry is loaded, an environment of a ``numba.*`` module that is not imported
  yet gets a dict with the module's name as its globals instead; every other is numba's.
- :func:`preload_cython_linalg`: numba's C helpers (and numba.np.linalg's check) import
  ``scipy.linalg.cython_blas`` / ``cython_lapack`` for BLAS/LAPACK function pointers, which
  runs scipy.linalg's whole ``__init__`` (~0.1 s: mostly scipy's array API layer). The two
  extension modules are loaded from their files under their own names instead (as Python's
  path finder would load them), and attached to ``scipy.linalg`` when that is imported later.
- :func:`lazy_shared_modules`: a cached library's LLVM bitcode (its "shared module", kept to
  link it into later compiles) is parsed at every load only to list its symbols; the list is
  cached in :data:`CACHE_DIR` by the bitcode's hash and the bitcode parsed when a compile
  links the library.
- :func:`init_runtime`: numba's runtime compiles its NRT module (atomic inc/dec, incref/decref)
  through LLVM in every process (~30-60 ms); its object code is cached in
  :data:`CACHE_DIR` and loaded as numba loads a cached function.

The first two are skipped where the widths differ (numba's own check, in numba.np.linalg,
then runs and raises as it does without this module).
"""

from __future__ import annotations

import contextlib
import pickle
import sys
from pathlib import Path

from . import fallbacks

__all__ = ["cached_cfunc", "init_runtime", "lazy_numba_environments", "lazy_shared_modules",
           "load_cached_overload", "preload_cython_linalg"]

#: the Cython modules numba takes BLAS/LAPACK function pointers from
CYTHON_LINALG = ("scipy.linalg.cython_blas", "scipy.linalg.cython_lapack")
#: where :func:`init_runtime` caches numba's compiled runtime (``numba_nrt.<key>.nbo``) and
#: :func:`lazy_shared_modules` the names cached libraries define (``numba_symbols.<sha1>.json``)
CACHE_DIR = Path(__file__).resolve().parent / "__pycache__"
#: what a drift of numba's internals raises here (a name or attribute gone, a signature or
#: layout changed); each such fallback is recorded (vmsctl.fallbacks), anything else raises
NUMBA_DRIFT = (ImportError, AttributeError, TypeError, KeyError, ValueError, IndexError)


def cached_cfunc(pyfunc, sig):
    """``numba.cfunc(sig, cache=True)(pyfunc)``, from numba's cache the light way (see the
    module docstring) where the cache has it, else by that decorator."""
    import numba

    try:
        from numba.core import sigutils
        from numba.core.ccallback import CFunc
        from numba.core.compiler_lock import global_compiler_lock

        cf = CFunc(pyfunc, sigutils.normalize_signature(sig), locals={}, options={})
        cf.enable_caching()
        with global_compiler_lock, lazy_numba_environments(), lazy_shared_modules():
            ctx = cf._targetdescr.target_context
            init_runtime(ctx)
            cres = cf._cache._load_overload(cf._sig, ctx)
            if cres is not None:
                cf._library = cres.library
                cf._wrapper_name = cres.fndesc.llvm_cfunc_wrapper_name
                cf._wrapper_address = cf._library.get_pointer_to_function(cf._wrapper_name)
                cf._cache_hits += 1
                if cf.address:
                    return cf
    except NUMBA_DRIFT as exc:  # numba's internals laid out otherwise: the public way
        fallbacks.record("numba cache", f"{getattr(pyfunc, '__name__', pyfunc)} loaded by "
                         "numba.cfunc itself (slower start)", exc)
    return numba.cfunc(sig, cache=True)(pyfunc)


def load_cached_overload(dispatcher, args) -> bool:
    """Add the cached overload of the numba ``dispatcher`` for the types of ``args`` (the
    values it will be called with, or values of the same types) the light way; True if the
    dispatcher has it now. False leaves the dispatcher as it was: its first call then loads
    or compiles as usual."""
    try:
        from numba.core.compiler_lock import global_compiler_lock

        argtypes = tuple(dispatcher.typeof_pyval(a) for a in args)
        with global_compiler_lock, lazy_numba_environments(), lazy_shared_modules():
            if dispatcher.overloads.get(argtypes) is not None:
                return True
            ctx = dispatcher.targetctx
            init_runtime(ctx)
            cres = dispatcher._cache._load_overload(argtypes, ctx)
            if cres is None or cres.objectmode:
                return False
            dispatcher._cache_hits[argtypes] += 1
            ctx.insert_user_function(cres.entry_point, cres.fndesc, [cres.library])
            dispatcher.add_overload(cres)
            return dispatcher.overloads.get(argtypes) is not None
    except NUMBA_DRIFT as exc:  # numba's internals laid out otherwise: the public way
        fallbacks.record("numba cache", f"{getattr(dispatcher, '__name__', dispatcher)} "
                         "loaded or compiled by numba at its first call (slower start)", exc)
        return False


def lapack_widths_match() -> bool:
    """numba.np.linalg's ``_check_lapack_int_width`` without importing numba.np.linalg: whether
    the Fortran integer width numba's C helpers were built for (``LAPACK_BUILD_ILP64``) is the
    one scipy's cython_blas/cython_lapack provide (``scipy.__config__``), read as numba reads
    them."""
    try:
        from numba import _helperlib
    except ImportError:
        return False
    try:
        from scipy.__config__ import CONFIG

        runtime = bool(CONFIG["Build Dependencies"]["blas"]["cython blas ilp64"])
    except (ImportError, KeyError, TypeError):
        runtime = False  # as numba: scipy builds without the entry are LP64
    return runtime == bool(getattr(_helperlib, "LAPACK_BUILD_ILP64", False))


@contextlib.contextmanager
def lazy_numba_environments():
    """While a cache entry is unpickled: the environment of a function of a ``numba.*``
    module not imported yet is rebuilt without importing it (see the module docstring), and
    scipy's Cython BLAS/LAPACK are preloaded (:func:`preload_cython_linalg`). Yields True if
    so; False (numba's own rebuild) where numba's internals differ or the BLAS widths do not
    match (:func:`lapack_widths_match`)."""
    try:
        from numba.core import environment as env_mod

        original = env_mod._rebuild_env
        environment, lookup = env_mod.Environment, env_mod.lookup_environment
        memo = environment._memo
    except (ImportError, AttributeError):
        yield False
        return
    if not lapack_widths_match():
        yield False
        return
    preload_cython_linalg()

    def _rebuild_env(modname, consts, env_name):
        if not (isinstance(modname, str) and modname.startswith("numba.")) \
                or modname in sys.modules:
            return original(modname, consts, env_name)
        env = lookup(env_name)
        if env is not None:
            return env
        env = environment({"__name__": modname})
        env.consts[:] = consts
        env.env_name = env_name
        memo[env_name] = env
        return env

    env_mod._rebuild_env = _rebuild_env
    try:
        yield True
    finally:
        env_mod._rebuild_env = original


def preload_cython_linalg() -> bool:
    """Load :data:`CYTHON_LINALG` from their files under their own names, without running
    ``scipy.linalg``'s ``__init__`` (see the module docstring); a later ``import scipy.linalg``
    gets them as its attributes. True where both are in ``sys.modules`` now; False (nothing
    changed) where scipy or a file is missing or a load fails."""
    if all(name in sys.modules for name in CYTHON_LINALG):
        return True
    if "scipy.linalg" in sys.modules:  # imported already: the usual way
        try:
            for name in CYTHON_LINALG:
                __import__(name)
            return True
        except ImportError:
            return False
    try:
        import importlib.machinery
        import importlib.util

        import scipy

        folder = Path(scipy.__file__).resolve().parent / "linalg"
        todo = []
        for name in CYTHON_LINALG:
            if name in sys.modules:
                continue
            leaf = name.rpartition(".")[2]
            path = next((folder / (leaf + s) for s in importlib.machinery.EXTENSION_SUFFIXES
                         if (folder / (leaf + s)).is_file()), None)
            if path is None:
                return False
            todo.append((name, path))
        for name, path in todo:
            loader = importlib.machinery.ExtensionFileLoader(name, str(path))
            spec = importlib.util.spec_from_file_location(name, str(path), loader=loader)
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module
            try:
                loader.exec_module(module)
            except BaseException:
                sys.modules.pop(name, None)
                raise
    except (ImportError, OSError, AttributeError) as exc:  # scipy laid out otherwise
        fallbacks.record("numba cache", "scipy.linalg's Cython BLAS/LAPACK imported the usual "
                         "way (slower start)", exc)
        return False
    if not any(isinstance(f, _AttachToScipyLinalg) for f in sys.meta_path):
        sys.meta_path.insert(0, _AttachToScipyLinalg())
    return True


class _AttachToScipyLinalg:
    """A one-shot import hook: when ``scipy.linalg`` is imported after
    :func:`preload_cython_linalg`, the preloaded modules become its attributes once its
    ``__init__`` has run (as an ordinary import of a submodule makes them). Finds nothing
    itself: the spec is the next finder's, its loader's ``exec_module`` wrapped once."""

    def find_spec(self, name, path=None, target=None):
        if name != "scipy.linalg":
            return None
        with contextlib.suppress(ValueError):
            sys.meta_path.remove(self)
        for finder in sys.meta_path:
            find = getattr(finder, "find_spec", None)
            spec = find(name, path, target) if find is not None else None
            if spec is not None:
                break
        else:
            return None
        loader = spec.loader
        exec_module = getattr(loader, "exec_module", None)
        if exec_module is None:
            return spec

        def exec_and_attach(module):
            with contextlib.suppress(AttributeError):
                del loader.exec_module  # back to the loader's own method
            exec_module(module)
            for full in CYTHON_LINALG:
                if full in sys.modules:
                    setattr(module, full.rpartition(".")[2], sys.modules[full])

        try:
            loader.exec_module = exec_and_attach
        except AttributeError:  # a loader that takes no attributes: left as it is
            pass
        return spec


def init_runtime(ctx) -> bool:
    """numba's runtime for ``ctx`` (``nrt.rtsys.initialize(ctx)``, which every cached function
    needs), its compiled part (NRT's atomic inc/dec, incref/decref, meminfo data: an LLVM
    module that numba optimises and compiles in every process, ~30-60 ms) loaded from object
    code cached beside this module, as numba loads a cached function. The cache is keyed on
    numba's, llvmlite's, LLVM's and Python's versions, numba's codegen key (triple, CPU,
    features) and the module's IR text. On a miss the module is compiled as numba's
    ``compile_nrt_functions`` does, with object caching on, and written for the next process;
    where numba's internals differ, or with ``NUMBA_NRT_STATS``, numba's own initialize runs.
    True if the runtime came from the cache."""
    from numba.core import config
    from numba.core.runtime import nrt

    rt = nrt.rtsys
    if getattr(rt, "_init", None) is not False or config.NRT_STATS:  # numba's own way
        rt.initialize(ctx)
        return False
    try:
        from numba.core.compiler_lock import global_compiler_lock

        with global_compiler_lock:
            if rt._init:  # another thread initialised it meanwhile
                rt.initialize(ctx)
                return False
            path, ir_mod, library = _nrt_module(ctx)
            _add_nrt_symbols(nrt)  # before the module is linked, as numba does
            if path.is_file():
                try:
                    state = pickle.loads(path.read_bytes())
                    rt._library, rt._init = ctx.codegen().unserialize_library(state), True
                    return True
                except Exception:
                    path.unlink(missing_ok=True)  # broken: the next process writes it anew
                    raise
            library.enable_object_caching()
            library.add_ir_module(ir_mod)
            library.finalize()
            rt._library, rt._init = library, True
        _write_atomic(path, pickle.dumps(library.serialize_using_object_code(), protocol=4))
        return False
    except (*NUMBA_DRIFT, OSError, EOFError, pickle.UnpicklingError) as exc:
        fallbacks.record("numba cache", "numba's runtime initialised by numba itself "
                         "(compiled anew)", exc)
        rt.initialize(ctx)
        return False


def _nrt_module(ctx):
    """(cache path, IR module, empty library) of numba's NRT module for ``ctx``."""
    import hashlib

    import llvmlite
    import llvmlite.binding as ll
    import numba
    from numba.core.runtime import nrtdynmod

    ir_mod, library = nrtdynmod.create_nrt_module(ctx)
    key = repr((numba.__version__, llvmlite.__version__, tuple(ll.llvm_version_info),
                sys.version, ctx.codegen().magic_tuple(), str(ir_mod)))
    name = f"numba_nrt.{hashlib.sha256(key.encode()).hexdigest()[:20]}.nbo"
    return Path(CACHE_DIR) / name, ir_mod, library


def _add_nrt_symbols(nrt) -> None:
    """The C helpers of numba's runtime as LLVM symbols, as ``rtsys.initialize`` adds them."""
    import llvmlite.binding as ll

    for py_name, address in nrt._nrt.c_helpers.items():
        ll.add_symbol(py_name if py_name.startswith("_") else "NRT_" + py_name, address)


def _write_atomic(path, data: bytes) -> None:
    """``data`` to ``path`` via a temporary file and ``os.replace``; nothing where the folder
    is not writable (the next process compiles again)."""
    import os
    import tempfile

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    except OSError:
        return
    try:
        mask = os.umask(0o022)
        os.umask(mask)
        os.fchmod(fd, 0o666 & ~mask)  # as open() would make it (mkstemp's own is 0o600)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except OSError:
        pass
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


@contextlib.contextmanager
def lazy_shared_modules():
    """While a cache entry is rebuilt: numba's ``CodeLibrary._unserialize`` for object code
    (``FunctionCache`` entries) without parsing the library's shared bitcode where the names it
    defines are cached (:func:`_defined_names`, keyed by the bitcode's hash): the object code is
    loaded as numba loads it, the names go into the JIT engine's defined symbols (what numba's
    parse is for), and the bitcode is parsed when a compile links the library (its
    ``_get_module_for_linking``). A miss, or numba's internals laid out otherwise, is numba's
    own rebuild (and a miss writes the names for the next process). Yields True if active."""
    try:
        import llvmlite.binding as ll
        from numba.core import codegen as cg

        lib_cls = cg.JITCodeLibrary
        original = lib_cls._unserialize  # bound classmethod
        own = "_unserialize" in vars(lib_cls)
        assert isinstance(vars(cg.CPUCodeLibrary).get("_unserialize"), classmethod)
    except (ImportError, AttributeError, AssertionError):
        yield False
        return

    def _unserialize(cls, codegen, state):
        name, kind, data = state
        names = None
        if kind == "object" and cls is lib_cls:
            names = _defined_names(data[1])
        if names is None:
            library = original(codegen, state)
            if kind == "object":
                _write_defined_names(data[1], library)
            return library
        object_code, shared_bitcode = data
        library = codegen.create_library(name)
        library.enable_object_caching()
        library._set_compiled_object(object_code)

        def module_for_linking(library=library, bitcode=shared_bitcode):
            if library._shared_module is None:
                library._shared_module = ll.parse_bitcode(bitcode)
            return library._shared_module

        library._shared_module = None
        library._get_module_for_linking = module_for_linking
        library._finalize_final_module()
        codegen._engine._defined_symbols |= names
        return library

    lib_cls._unserialize = classmethod(_unserialize)
    try:
        yield True
    finally:
        if own:
            lib_cls._unserialize = vars(lib_cls)["_unserialize"]
        else:
            del lib_cls._unserialize


def _names_path(bitcode: bytes) -> Path:
    import hashlib

    return Path(CACHE_DIR) / f"numba_symbols.{hashlib.sha1(bitcode).hexdigest()}.json"


def _defined_names(bitcode: bytes) -> frozenset | None:
    """The names the library of ``bitcode`` defines, from their cache (None: not cached)."""
    import json

    try:
        names = json.loads(_names_path(bitcode).read_text())
    except (OSError, ValueError):
        return None
    if not (isinstance(names, list) and all(isinstance(n, str) for n in names)):
        return None
    return frozenset(names)


def _write_defined_names(bitcode: bytes, library) -> None:
    """Cache the names ``library`` (just rebuilt by numba from ``bitcode``) defines: those
    numba's ``JitEngine._load_defined_symbols`` takes from its shared module."""
    import json

    try:
        mod = library._shared_module
        names = sorted({gv.name for gvs in (mod.functions, mod.global_variables) for gv in gvs
                        if not gv.is_declaration})
    except AttributeError as exc:  # numba's library laid out otherwise: nothing cached
        fallbacks.record("numba cache", "the names of a cached library not cached (the next "
                         "load parses its bitcode as numba does)", exc)
        return
    _write_atomic(_names_path(bitcode), json.dumps(names).encode())
