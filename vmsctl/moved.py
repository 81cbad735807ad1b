"""The module paths before the re-layout of issue 25, answering with the modules that replaced
them, so imports, ``python -m`` commands and Hydra ``_target_`` paths written for the old layout
keep working (docs/design.md, "Layers").

``import vmsctl.laws`` gives the module :mod:`vmsctl.control.laws` itself (the same object,
so attributes, ``isinstance`` and ``monkeypatch`` act on the real module), and
``python -m vmsctl.uvms_gen`` runs ``python -m vmsctl.plants.generators.uvms``. The finder sits
first on :data:`sys.meta_path` (before an editable install's finder, which would give another
checkout's file of the old name) and answers only for the names of its table; it uses the
public :mod:`importlib.abc` protocol (a finder's ``find_spec``, a loader's ``exec_module``
replacing its module in :data:`sys.modules`, and ``get_code`` for :mod:`runpy`). New code
imports the new paths; nothing in the project imports an old one.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys

__all__ = ["MOVED", "alias", "install"]

#: old module path -> the module that replaced it (vmsctl's; ``benchmarks`` adds its own)
MOVED: dict[str, str] = {
    "vmsctl.plant": "vmsctl.plants.plant",
    "vmsctl.dynamics": "vmsctl.plants.dynamics",
    "vmsctl.known_model": "vmsctl.plants.known_model",
    "vmsctl.allocation": "vmsctl.plants.allocation",
    "vmsctl.authority": "vmsctl.plants.authority",
    "vmsctl.mjcf_gen": "vmsctl.plants.generators.aiauv",
    "vmsctl.uvms_gen": "vmsctl.plants.generators.uvms",
    "vmsctl.space_gen": "vmsctl.plants.generators.space",
    "vmsctl.tasks": "vmsctl.control.tasks",
    "vmsctl.references": "vmsctl.control.references",
    "vmsctl.hierarchy": "vmsctl.control.hierarchy",
    "vmsctl.spectral": "vmsctl.control.spectral",
    "vmsctl.controller": "vmsctl.control.controller",
    "vmsctl.laws": "vmsctl.control.laws",
    "vmsctl.baselines": "vmsctl.control.laws.baselines",
    "vmsctl.baselines.controller": "vmsctl.control.laws.baselines.controller",
    "vmsctl.baselines.model_law": "vmsctl.control.laws.baselines.model_law",
    "vmsctl.baselines.osc": "vmsctl.control.laws.baselines.osc",
    "vmsctl.baselines.sta": "vmsctl.control.laws.baselines.sta",
    "vmsctl.baselines.state": "vmsctl.control.laws.baselines.state",
    "vmsctl.baselines.tpik": "vmsctl.control.laws.baselines.tpik",
    "vmsctl.simulate": "vmsctl.sim.experiment",
    "vmsctl.scenario": "vmsctl.sim.scenario",
    "vmsctl.disturbances": "vmsctl.sim.disturbances",
    "vmsctl.uncertainty": "vmsctl.sim.uncertainty",
    "vmsctl.loop": "vmsctl.sim.loop",
    "vmsctl._callback": "vmsctl.sim.compiled_callback",
    "vmsctl.recorder": "vmsctl.sim.recorder",
    "vmsctl.diagnostics": "vmsctl.sim.diagnostics",
    "vmsctl.health": "vmsctl.sim.health",
    "vmsctl.timeseries": "vmsctl.sim.timeseries",
    "vmsctl.recording": "vmsctl.sim.recording",
    "vmsctl.validate": "vmsctl.sim.validate",
    "vmsctl.compose": "vmsctl.jobs.compose",
    "vmsctl.api": "vmsctl.jobs.api",
    "vmsctl.user_laws": "vmsctl.jobs.user_laws",
    "vmsctl.jobfiles": "vmsctl.jobs.jobfiles",
    "vmsctl.results_db": "vmsctl.jobs.results_db",
    "vmsctl.tracking": "vmsctl.jobs.tracking",
}


class _Alias(importlib.abc.Loader):
    """Loads an old path as the module that replaced it."""

    def __init__(self, target: str):
        self.target = target

    def create_module(self, spec):
        return None  # a plain module, replaced in exec_module

    def exec_module(self, module) -> None:
        sys.modules[module.__name__] = importlib.import_module(self.target)

    def get_code(self, fullname: str):
        """The code ``python -m <old path>`` runs: ``python -m <new path>``."""
        return compile(f"import runpy\nrunpy.run_module({self.target!r}, run_name='__main__', "
                       "alter_sys=True)\n", f"<{fullname}: moved to {self.target}>", "exec")


class _MovedFinder(importlib.abc.MetaPathFinder):
    """Finds the old paths of :data:`MOVED` (and those :func:`alias` adds)."""

    def find_spec(self, fullname, path=None, target=None):
        new = MOVED.get(fullname)
        if new is None:
            return None
        return importlib.util.spec_from_loader(fullname, _Alias(new))


_FINDER = _MovedFinder()


def install() -> None:
    """Put the finder first on :data:`sys.meta_path` (once)."""
    if _FINDER not in sys.meta_path:
        sys.meta_path.insert(0, _FINDER)


def alias(moved: dict[str, str]) -> None:
    """Add old path -> new path pairs (``benchmarks`` registers its own) and install."""
    MOVED.update(moved)
    install()
