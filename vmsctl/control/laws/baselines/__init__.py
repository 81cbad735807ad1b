"""Baselines beyond Table 1 (docs/baselines.md): importing this package registers them in
:data:`vmsctl.control.laws.LAWS`.

- ``gsta``, ``sta``: super-twisting on the hierarchy's sliding variables (:mod:`.sta`);
- ``osc``, ``osc_successive``: prioritized operational-space control (:mod:`.osc`);
- ``tpik``: kinematic task priority + model-based velocity PI (:mod:`.tpik`).

The laws are pure numpy; :mod:`.controller` (imported on demand) evaluates the task-space ones.
Integral states and anti-windup: :mod:`.state`.
"""

from __future__ import annotations

from vmsctl.control.laws.baselines import osc, sta, tpik  # noqa: F401  (registration)
from vmsctl.control.laws.baselines.model_law import TaskSpaceLaw, register_task_space_law
from vmsctl.control.laws.baselines.osc import OSCLaw, OSCSuccessiveLaw
from vmsctl.control.laws.baselines.sta import GSTALaw, STALaw
from vmsctl.control.laws.baselines.tpik import TPIKLaw

__all__ = ["GSTALaw", "STALaw", "OSCLaw", "OSCSuccessiveLaw", "TPIKLaw", "TaskSpaceLaw",
           "register_task_space_law", "BASELINE_LAWS"]

#: The baselines' names, in the order the comparison lists them.
BASELINE_LAWS = ("sta", "gsta", "osc", "osc_successive", "tpik")
