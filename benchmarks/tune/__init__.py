"""Tuning: the Optuna study over a law's gains (:mod:`.study`, ``python -m benchmarks.tune``),
its report, figures and ``best.yaml`` (:mod:`.report`, ``python -m benchmarks.tune_report``),
the shipped tuned sets (:mod:`.shipped`, ``python -m benchmarks.tune_shipped``) and the gains
measured from a plant's model (:mod:`.plant_gains`, ``python -m benchmarks.plant_gains``);
docs/tuning.md.

``from benchmarks.tune import X``, the path of the study's names before the re-layout
(issue 25), still gives :mod:`benchmarks.tune.study`'s ``X``.
"""

from __future__ import annotations

import importlib


def __getattr__(name: str):
    """The study's public names under the package's path (PEP 562)."""
    if name.startswith("__"):
        raise AttributeError(name)
    return getattr(importlib.import_module("benchmarks.tune.study"), name)
