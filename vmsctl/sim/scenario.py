"""The paper's experiment (Section 6) as a task stack with references.

Tasks, highest priority first: end-effector pose (6), base pose (6), each joint angle (8 x 1):
m = 20 > d = 14. The robot starts in the keyframe (``c_shape``); every reference is built from
that initial state:

- end-effector position: x_d(t) = p_ee(0) - offset + a sin(2 pi t / period) e_x,
  a = 0.2 m, period = 10 s (the project's choice, docs/implementation.md: the paper gives none);
- base position: x_d = p_base(0) - offset;
- orientations: the initial ones (error quaternion's vector part);
- joints: the initial angles.

``offset`` = (0.1, 0.1, 0.1) m: the robot starts 10 cm off its reference along each inertial
axis, end effector and base alike (a rigid translation, so the references stay compatible).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from vmsctl.control.references import Constant, Sinusoid
from vmsctl.control.tasks import JointTask, SitePoseTask, SitePositionTask, Task, TaskStack
from vmsctl.errors import ConfigError
from vmsctl.plants.plant import Plant

__all__ = ["ScenarioSpec", "build_stack", "TASK_KINDS"]

TASK_KINDS = ("ee_pose", "base_pose", "joints", "ee_position", "base_position")


@dataclass
class ScenarioSpec:
    duration: float = 20.0
    transient: float = 5.0
    offset: list[float] = field(default_factory=lambda: [0.1, 0.1, 0.1])
    ee_amplitude: list[float] = field(default_factory=lambda: [0.2, 0.0, 0.0])
    ee_period: float = 10.0
    tasks: list[str] = field(default_factory=lambda: ["ee_pose", "base_pose", "joints"])
    allow_underdetermined: bool = False


def _site_quat(data: mujoco.MjData, site: int) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, data.site_xmat[site])
    return q


def build_stack(plant: Plant, data: mujoco.MjData, spec: ScenarioSpec) -> TaskStack:
    """The stack of ``spec.tasks`` with references from the (forwarded) initial ``data``."""
    m = plant.model
    off = np.asarray(spec.offset, dtype=float)
    if off.shape != (3,):
        raise ConfigError("scenario.offset", spec.offset, "a list of 3 numbers (m)")
    amp = np.asarray(spec.ee_amplitude, dtype=float)
    if amp.shape != (3,):
        raise ConfigError("scenario.ee_amplitude", spec.ee_amplitude, "a list of 3 numbers (m)")
    tasks: list[Task] = []
    for kind in spec.tasks:
        if kind in ("ee_pose", "ee_position"):
            p0 = data.site_xpos[plant.ee_site] - off
            ref = Sinusoid(p0, amp, spec.ee_period)
            if kind == "ee_pose":
                tasks.append(SitePoseTask(plant.ee_site, ref, _site_quat(data, plant.ee_site),
                                          "ee_pose"))
            else:
                tasks.append(SitePositionTask(plant.ee_site, ref, "ee_position"))
        elif kind in ("base_pose", "base_position"):
            ref = Constant(data.site_xpos[plant.base_site] - off)
            if kind == "base_pose":
                tasks.append(SitePoseTask(plant.base_site, ref,
                                          _site_quat(data, plant.base_site), "base_pose"))
            else:
                tasks.append(SitePositionTask(plant.base_site, ref, "base_position"))
        elif kind == "joints":
            for j in plant.hinge_joints:
                tasks.append(JointTask(m, int(j), float(data.qpos[m.jnt_qposadr[j]])))
        else:
            raise ConfigError("scenario.tasks", kind, f"task kinds from {list(TASK_KINDS)}")
    return TaskStack(tasks, m.nv, allow_underdetermined=spec.allow_underdetermined)
