"""Performance tooling: the report (:mod:`.measure`, ``python -m benchmarks.perf``), one row per
law (:mod:`.laws`, ``python -m benchmarks.perf_laws``), the CLI start-up by phase
(:mod:`.startup_phases`) and the report's writer (:mod:`.emit`); docs/performance.md.

``from benchmarks.perf import X``, the path before the re-layout (issue 25), still gives
:mod:`benchmarks.perf.measure`'s ``X``.
"""

from __future__ import annotations

import importlib


def __getattr__(name: str):
    """The report's public names under the package's path (PEP 562)."""
    if name.startswith("__"):
        raise AttributeError(name)
    return getattr(importlib.import_module("benchmarks.perf.measure"), name)
