"""Fallbacks are never silent: each is a named warning in the run's ``metrics.json``.

Where vmsctl takes a slower or other path than the one it meant to (the fused compiled
evaluation could not be built, numba's cache could not be loaded the light way), the code
that falls back calls :func:`record` with the fallback's name, what it does instead and the
exception that made it. Each distinct line is kept once per process; every run reports, as
``fallback: ...`` lines of its ``warnings`` (kind ``fallback`` in the sweep's table), the
lines recorded since its experiment was built (:func:`mark`, :func:`since`), and the first
run of a process also those recorded before it (at import or a first load). A line is also
printed once on stderr, so a fallback outside any run (an import) is seen too.
"""

from __future__ import annotations

import sys

__all__ = ["record", "mark", "since"]

_lines: list[str] = []
_marked = False


def record(name: str, instead: str, exc: BaseException) -> str:
    """Keep ``fallback: <name>: <instead> (<exception>)`` once; returns the line."""
    text = " ".join(str(exc).split())[:300]
    line = f"fallback: {name}: {instead} ({type(exc).__name__}: {text})"
    if line not in _lines:
        _lines.append(line)
        print(f"vmsctl: warning: {line}", file=sys.stderr, flush=True)
    return line


def mark() -> int:
    """Where the lines of an experiment built now start (0 for the first of the process)."""
    global _marked
    if not _marked:
        _marked = True
        return 0
    return len(_lines)


def since(start: int) -> list[str]:
    """The lines recorded from ``start`` on."""
    return list(_lines[start:])
