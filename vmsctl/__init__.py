"""vmsctl: robust hierarchical tracking control of vehicle-manipulator systems in MuJoCo
(Dyrhaug et al. 2023), and the harness that benchmarks it.

The public API, imported on first use (PEP 562 module ``__getattr__``), so ``import vmsctl``
costs no more than reading this file; ``vmsctl.run`` loads Hydra, MuJoCo and the compiled
kernels when it is first touched:

- experiments from the command line's overrides: :func:`run`, :func:`sweep`
(:mod:`vmsctl.jobs.api`),
  every run of a results dataset: :func:`results` (:mod:`vmsctl.results`);
- experiments from a config object: :class:`Experiment`, :func:`run_experiment`
  (:mod:`vmsctl.sim.experiment`), with the schema :class:`ExperimentConf` (:mod:`vmsctl.config`);
- your own law: :class:`HierarchicalLaw`, :class:`LawInputs`, :func:`register_law`,
  :data:`LAWS` (:mod:`vmsctl.control.laws`); tasks: :class:`Task`, :class:`TaskStack`
  (:mod:`vmsctl.control.tasks`); plants: :func:`load_plant`, :class:`Plant`;
- errors: :class:`VmsctlError`, :class:`ConfigError`, :class:`PlantError`,
  :class:`TaskStackError` (:mod:`vmsctl.errors`).

See docs/python-api.md.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types

from . import moved

moved.install()  # the module paths before issue 25's re-layout answer (vmsctl.moved)

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (~5 ms)

#: public name -> the module that defines it
_EXPORTS = {
    "run": "vmsctl.jobs.api",
    "sweep": "vmsctl.jobs.api",
    "load_plant": "vmsctl.jobs.api",
    "RunOutput": "vmsctl.jobs.api",
    "results": ("vmsctl.results", "vmsctl.jobs.results_db"),  # the first that exists
    "Experiment": "vmsctl.sim.experiment",
    "run_experiment": "vmsctl.sim.experiment",
    "RunResult": "vmsctl.sim.loop",
    "ExperimentConf": "vmsctl.config",
    "HierarchicalLaw": "vmsctl.control.laws",
    "LawInputs": "vmsctl.control.laws",
    "register_law": "vmsctl.control.laws",
    "LAWS": "vmsctl.control.laws",
    "Task": "vmsctl.control.tasks",
    "TaskStack": "vmsctl.control.tasks",
    "Plant": "vmsctl.plants.plant",
    "VmsctlError": "vmsctl.errors",
    "ConfigError": "vmsctl.errors",
    "PlantError": "vmsctl.errors",
    "TaskStackError": "vmsctl.errors",
}

__all__ = sorted(_EXPORTS)

if TYPE_CHECKING:  # for type checkers and IDEs; nothing is imported at run time
    from vmsctl.control.laws import LAWS, HierarchicalLaw, LawInputs, register_law  # noqa: F401
    from vmsctl.control.tasks import Task, TaskStack  # noqa: F401
    from vmsctl.jobs.api import RunOutput, load_plant, run, sweep  # noqa: F401
    from vmsctl.plants.plant import Plant  # noqa: F401
    from vmsctl.sim.experiment import Experiment, run_experiment  # noqa: F401
    from vmsctl.sim.loop import RunResult  # noqa: F401

    from .config import ExperimentConf  # noqa: F401
    from .errors import ConfigError, PlantError, TaskStackError, VmsctlError  # noqa: F401
    from .results import results  # noqa: F401


#: public names that are also submodules (``vmsctl.results`` the function, in
#: ``vmsctl/results.py`` the module)
_SHADOWED = frozenset(n for n, m in _EXPORTS.items()
                      if f"vmsctl.{n}" in (m if isinstance(m, tuple) else (m,)))


class _Package(types.ModuleType):
    """The package's module type: importing the submodule ``vmsctl.results`` (which binds the
    submodule as the package's attribute ``results``) leaves ``vmsctl.results`` the function.
    (Setting a module's ``__class__`` to a ModuleType subclass: Python reference, "Customizing
    module attribute access".) Reach the module with ``from vmsctl.results import ...`` or
    ``importlib.import_module("vmsctl.results")``."""

    def __setattr__(self, name: str, value) -> None:
        if name in _SHADOWED and isinstance(value, types.ModuleType):
            self.__dict__.pop(name, None)  # resolved by __getattr__ to the function
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __getattr__(name: str):
    """Import the module of a public name on first access and cache the name here."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'vmsctl' has no attribute {name!r}")
    if isinstance(module, tuple):
        found = [m for m in module if importlib.util.find_spec(m) is not None]
        if not found:
            raise AttributeError(f"vmsctl.{name} needs one of the modules {', '.join(module)}, "
                                 "none of which is installed")
        module = found[0]
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
