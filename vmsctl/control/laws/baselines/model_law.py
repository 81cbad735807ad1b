"""Laws that are not of the hierarchy's form: they read the (erroneous) model and the task
stack directly (OSC, TPIK), a sibling of :class:`vmsctl.control.laws.HierarchicalLaw`.

A :class:`TaskSpaceLaw` gets a :class:`ModelInputs` at each evaluation (the controller's model
M_hat = s_M M, C_hat = s_C C, the known linear D, g; the stacked J, dJ/dt zeta, task errors and
references) and returns tau; :class:`vmsctl.control.laws.baselines.controller.TaskSpaceController`
does the
rest (allocation, limits) exactly as for the laws of Table 1. Register with
:func:`register_task_space_law` (same registry, :data:`vmsctl.control.laws.LAWS`, so
``controller=<name>`` selects it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vmsctl.control.hierarchy import block_gain, block_slices
from vmsctl.control.laws.base import LAWS

__all__ = ["ModelInputs", "TaskSpaceLaw", "TaskSpaceTorque", "register_task_space_law"]


@dataclass
class ModelInputs:
    """The controller's model and the task stack at one state (MuJoCo's coordinates)."""

    M: np.ndarray  # (d, d) M_hat
    C: np.ndarray  # (d, d) C_hat(q, zeta)
    D: np.ndarray  # (d, d) known (linear) damping
    g: np.ndarray  # (d) gravity minus buoyancy, (3b)'s sign
    zeta: np.ndarray  # (d) qvel
    J: np.ndarray  # (m, d) stacked task Jacobians (priority order)
    Jdot_zeta: np.ndarray  # (m) dJ/dt zeta
    error: np.ndarray  # (m) x~ = x - x_d
    xd_dot: np.ndarray  # (m)
    xd_ddot: np.ndarray  # (m)
    dims: list[int]
    sv_tol: float

    @property
    def slices(self) -> list[slice]:
        return block_slices(self.dims)

    @property
    def error_dot(self) -> np.ndarray:
        """x~_dot = J zeta - x_d_dot."""
        return self.J @ self.zeta - self.xd_dot


@dataclass
class TaskSpaceTorque:
    """A task-space law's result: tau and what the recorder shows as s, v, v_r, ranks."""

    tau: np.ndarray  # (d)
    s: np.ndarray  # (m) the law's tracking variable (see each law)
    v: np.ndarray
    v_r: np.ndarray
    ranks: np.ndarray  # (r) retained singular values per task
    extra: dict


class TaskSpaceLaw:
    """Base of the laws that compute tau from :class:`ModelInputs` (OSC, TPIK)."""

    name = "task_space"
    equation = ""
    stateful = False
    uses_ks = False
    task_space = True
    #: the law's code in the compiled kernel (:mod:`vmsctl.kernels.taskspace`; 0: none, the
    #: controller then runs :meth:`compute` in Python)
    kernel_code = 0

    def kernel_scalars(self) -> tuple[float, float, float, float]:
        """The kernel's scalar parameters [k_v, k_i, lambda_max, dls_eps] (unused ones 0)."""
        return (0.0, 0.0, 0.0, 0.0)

    def __init__(self, eps: float = 0.01, use_vr: bool = False):
        self.eps = float(eps)
        self.use_vr = bool(use_vr)
        self.kp, self.kd = 1.0, 1.0

    def configure(self, cc) -> None:
        self.kp, self.kd = cc.kp, cc.kd

    def bind(self, dims) -> None:
        """Build per-element gain vectors for a stack of block sizes ``dims``."""
        self.dims = [int(n) for n in dims]
        self.Kp = np.diag(block_gain(self.kp, self.dims, "controller.kp")).copy()
        self.Kd = np.diag(block_gain(self.kd, self.dims, "controller.kd")).copy()

    def compute(self, x: ModelInputs) -> TaskSpaceTorque:
        raise NotImplementedError


def register_task_space_law(cls: type[TaskSpaceLaw], name: str | None = None):
    """Register a :class:`TaskSpaceLaw` under ``name`` in :data:`vmsctl.control.laws.LAWS`."""
    if not (isinstance(cls, type) and issubclass(cls, TaskSpaceLaw)):
        raise TypeError(f"{cls!r} is not a subclass of TaskSpaceLaw")
    LAWS[name or cls.name] = cls
    return cls
