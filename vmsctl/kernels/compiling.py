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
  ETA leave them out (vmsctl.sim.loop).
"""

from __future__ import annotations

import json
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from .jit import HAVE_NUMBA

__all__ = ["FIRST_COMPILE_S", "TABLE_PATH", "announcing", "seconds", "announcement"]

#: The measured table of cold compiles (an empty NUMBA_CACHE_DIR) per entry point, written by
#: ``python -m benchmarks.perf.first_compile --write-table`` with the machine's load: keys
#: ``stage:<variant>`` (the compiled callback's stage, vmsctl.sim.compiled_callback),
#: ``evaluate:<variant>`` (the fused evaluation called from Python: a law in Python),
#: ``decompose_kernel`` (the decomposition's numpy code compiled: the boundary-layer
#: bandwidth). Variants:
#: vmsctl.kernels.fused.VARIANTS; one not measured is announced with the hierarchy's stage.
TABLE_PATH = Path(__file__).with_name("first_compile.json")


def _table() -> dict:
    try:
        seconds = json.loads(TABLE_PATH.read_text())["seconds"]
    except (OSError, ValueError, KeyError, TypeError):  # no table: the default below
        return {}
    return {str(k): float(v) for k, v in seconds.items()}


FIRST_COMPILE_S = _table()
_DEFAULT_S = FIRST_COMPILE_S.get("stage:hierarchy", 60.0)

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
