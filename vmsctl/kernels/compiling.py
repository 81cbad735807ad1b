"""What a first compile of the kernels costs, said before it starts and kept out of the timings.

numba compiles a kernel at its first call (``cache=True``: once per checkout; later processes
load it from the cache). Two things here, both on numba's public event API
(:mod:`numba.core.event`):

- :func:`announcing`: a ``with`` block around a first call that may compile; when numba starts
  compiling inside it (the event ``numba:compile``: a cache miss), one line goes to stderr
  first, "compiling <what> once, about N s; later runs load them from the cache", N from
  :data:`FIRST_COMPILE_S` (measured, see there). A cache load prints nothing.
- :func:`seconds`: the seconds this process has held numba's compiler lock (the event
  ``numba:compiler_lock``: compiling or loading from the cache), so that a run's ``rtf`` and
  ETA leave them out (vmsctl.loop).
"""

from __future__ import annotations

import sys
import time
from contextlib import contextmanager

from .jit import HAVE_NUMBA

__all__ = ["FIRST_COMPILE_S", "announcing", "seconds", "announcement"]

#: Seconds of a cold compile (an empty NUMBA_CACHE_DIR) per entry point and variant, measured
#: by ``python -m benchmarks.perf`` (``numba_first_compile``) on a 2-core machine; the numbers
#: printed before a compile. Keys: ``stage:<variant>`` (the compiled callback's stage,
#: vmsctl._callback), ``evaluate:<variant>`` (the fused evaluation called from Python: a law in
#: Python), ``decompose_kernel`` (the decomposition's numpy code compiled: the boundary-layer
#: bandwidth). Variants: vmsctl.kernels.variants.
FIRST_COMPILE_S = {
    "stage:hierarchy": 60.0,
    "stage:continuous": 75.0,
    "stage:taskspace": 60.0,
    "stage:sta": 65.0,
    "evaluate:python_law": 60.0,
    "decompose_kernel": 20.0,
}
_DEFAULT_S = 60.0

_state = {"depth": 0, "t0": 0.0, "total": 0.0, "pending": None, "registered": False}


def announcement(what: str, key: str) -> str:
    """The line printed before ``what`` is compiled (N from :data:`FIRST_COMPILE_S`)."""
    n = FIRST_COMPILE_S.get(key, _DEFAULT_S)
    them = "them" if what.endswith("s") else "it"
    return (f"vmsctl: compiling {what} once, about {n:.0f} s; later runs load {them} from the "
            "cache")


if HAVE_NUMBA:
    from numba.core import event as _event

    class _CompileStart(_event.Listener):
        """At the first compile inside :func:`announcing`: its line, once."""

        def on_start(self, event):
            line = _state["pending"]
            if line is not None:
                _state["pending"] = None
                print(line, file=sys.stderr, flush=True)

        def on_end(self, event):
            pass

    class _LockTime(_event.Listener):
        """Seconds with numba's compiler lock held (outermost acquisitions only)."""

        def on_start(self, event):
            if _state["depth"] == 0:
                _state["t0"] = time.perf_counter()
            _state["depth"] += 1

        def on_end(self, event):
            _state["depth"] -= 1
            if _state["depth"] == 0:
                _state["total"] += time.perf_counter() - _state["t0"]


def _register() -> None:
    if HAVE_NUMBA and not _state["registered"]:
        _state["registered"] = True
        _event.register("numba:compile", _CompileStart())
        _event.register("numba:compiler_lock", _LockTime())


def seconds() -> float:
    """Seconds this process has spent compiling or loading kernels since the watch started
    (the first :func:`announcing` or :func:`seconds` call); a running compile counts up to
    now."""
    _register()
    run = time.perf_counter() - _state["t0"] if _state["depth"] > 0 else 0.0
    return _state["total"] + run


@contextmanager
def announcing(what: str, key: str, quiet: bool = False):
    """A block whose first kernel calls may compile: if numba compiles in it, the line of
    :func:`announcement` is printed first (not with ``quiet``)."""
    _register()
    prev = _state["pending"]
    _state["pending"] = None if quiet else announcement(what, key)
    try:
        yield
    finally:
        _state["pending"] = prev
