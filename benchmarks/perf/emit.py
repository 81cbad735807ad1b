"""The performance report's writer, shared by :mod:`benchmarks.perf.measure` and
:mod:`benchmarks.perf.laws`."""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["emit_report"]


def emit_report(rep: dict, out: str | None) -> None:
    """Print the report as indented JSON, and write the same text to ``out`` if given."""
    text = json.dumps(rep, indent=2)
    print(text)
    if out:
        Path(out).write_text(text + "\n")
