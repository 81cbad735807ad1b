"""Baselines beyond Table 1 (docs/baselines.md): importing this package registers them in
:data:`vmsctl.laws.LAWS`.

- ``gsta``, ``sta``: super-twisting on the hierarchy's sliding variables (:mod:`.sta`);
- ``osc``, ``osc_successive``: prioritized operational-space control (:mod:`.osc`);
- ``tpik``: kinematic task priority + model-based velocity PI (:mod:`.tpik`).

The laws are pure numpy; :mod:`.controller` (imported on demand) evaluates the task-space ones.
Integral states and anti-windup: :mod:`.state`.
"""

from __future__ import annotations

from . import osc, sta, tpik  # noqa: F401  (registration)
from .model_law import TaskSpaceLaw, register_task_space_law
from .osc import OSCLaw, OSCSuccessiveLaw
from .sta import GSTALaw, STALaw
from .tpik import TPIKLaw

__all__ = ["GSTALaw", "STALaw", "OSCLaw", "OSCSuccessiveLaw", "TPIKLaw", "TaskSpaceLaw",
           "register_task_space_law", "BASELINE_LAWS"]

#: The baselines' names, in the order the comparison lists them.
BASELINE_LAWS = ("sta", "gsta", "osc", "osc_successive", "tpik")
