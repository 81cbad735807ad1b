"""Tasks (5)-(6) and the priority-ordered task stack.

A task gives, at a state and a time, its error x~_i = x_i - x_{i,d}, its Jacobian J_i
(x_i_dot = J_i zeta in MuJoCo's generalised velocities) and the desired velocity
x_{i,d}_dot (and acceleration, for analytic derivatives). Orientation tasks use the vector part
of the error quaternion q_e = q_d^* (x) q (Section 6); their x_d is 0.

Extension point: subclass :class:`Task`, implement ``dim``, ``error``, ``jacobian`` (and
``desired_velocity`` if the reference moves), and put it in a :class:`TaskStack`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import mujoco
import numpy as np

from vmsctl.control.references import Constant, Reference
from vmsctl.errors import TaskStackError

__all__ = [
    "Task",
    "SitePositionTask",
    "SiteOrientationTask",
    "SitePoseTask",
    "JointTask",
    "TaskStack",
    "StackEvaluation",
    "quat_error",
]


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def quat_error(q_d: np.ndarray, q: np.ndarray) -> np.ndarray:
    """q_e = q_d^* (x) q (w, x, y, z), sign chosen so that its scalar part is >= 0."""
    qe = np.empty(4)
    qd_conj = np.array([q_d[0], -q_d[1], -q_d[2], -q_d[3]])
    mujoco.mju_mulQuat(qe, qd_conj, np.asarray(q, dtype=float))
    return qe if qe[0] >= 0 else -qe


class Task(ABC):
    """One task x_i = h_i(xi) with a reference; see the module docstring."""

    name: str = "task"

    @property
    @abstractmethod
    def dim(self) -> int: ...

    @abstractmethod
    def error(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> np.ndarray:
        """x~_i = x_i - x_{i,d}(t) (m_i)."""

    @abstractmethod
    def jacobian(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """J_i (m_i x nv) with x_i_dot = J_i qvel."""

    def desired_velocity(self, t: float) -> np.ndarray:
        return np.zeros(self.dim)

    def desired_acceleration(self, t: float) -> np.ndarray:
        return np.zeros(self.dim)

    def jacobian_dot(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray | None:
        """dJ_i/dt along the current flow (m_i x nv), or None if the task does not know it
        (the controller then differentiates the hierarchy numerically along the flow).

        Needs MuJoCo's velocity stages (``cvel``, ``cdof_dot``), as inside the control
        callback or after ``mj_forward``. A task that gives it must also give
        :meth:`desired_acceleration` when its reference moves."""
        return None

    def evaluate(self, model: mujoco.MjModel, data: mujoco.MjData, t: float):
        """(x~_i, J_i, xd_dot_i) at once; override when the pieces share work."""
        return self.error(model, data, t), self.jacobian(model, data), self.desired_velocity(t)


class SitePositionTask(Task):
    """World position of a site, tracking a 3-D reference."""

    def __init__(self, site: int, reference: Reference, name: str = "position"):
        self.site, self.reference, self.name = int(site), reference, name
        self._jp = None

    @property
    def dim(self) -> int:
        return 3

    def error(self, model, data, t):
        return data.site_xpos[self.site] - self.reference.value(t)

    def jacobian(self, model, data):
        jp = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jp, None, self.site)
        return jp

    def desired_velocity(self, t):
        return self.reference.velocity(t)

    def desired_acceleration(self, t):
        return self.reference.acceleration(t)

    def jacobian_dot(self, model, data):
        jpd = np.zeros((3, model.nv))
        mujoco.mj_jacDot(model, data, jpd, None, data.site_xpos[self.site],
                         int(model.site_bodyid[self.site]))
        return jpd


def _orientation_rates(ori, model, data):
    """(J, J_dot) of the error quaternion's vector part (3 x nv each).

    With omega_d = R_d^T omega (world angular velocity in the desired frame),
    epsilon_dot = E omega_d, eta_dot = -1/2 epsilon . omega_d, E = 1/2 (eta I - [epsilon]x), so
    J = E R_d^T J_r and J_dot = E_dot R_d^T J_r + E R_d^T J_r_dot,
    E_dot = 1/2 (eta_dot I - [epsilon_dot]x)."""
    nv = model.nv
    jr = np.zeros((3, nv))
    jrd = np.zeros((3, nv))
    body = int(model.site_bodyid[ori.site])
    mujoco.mj_jacSite(model, data, None, jr, ori.site)
    mujoco.mj_jacDot(model, data, None, jrd, data.site_xpos[ori.site], body)
    qe = ori._qe(data)
    eta, eps = qe[0], qe[1:]
    E = 0.5 * (eta * np.eye(3) - _skew(eps))
    Rj = ori.Rd.T @ jr
    w_d = Rj @ data.qvel
    eps_dot = E @ w_d
    eta_dot = -0.5 * float(eps @ w_d)
    E_dot = 0.5 * (eta_dot * np.eye(3) - _skew(eps_dot))
    return E @ Rj, E_dot @ Rj + E @ (ori.Rd.T @ jrd)


class SiteOrientationTask(Task):
    """Vector part of q_e = q_d^* (x) q_site, for a constant desired orientation q_d.

    epsilon_dot = 1/2 (eta I - [epsilon]x) R_d^T omega_world, so J = 1/2 (eta I - [eps]x) R_d^T Jr.
    """

    def __init__(self, site: int, quat_d: np.ndarray, name: str = "orientation"):
        self.site, self.name = int(site), name
        self.quat_d = np.asarray(quat_d, dtype=float) / np.linalg.norm(quat_d)
        Rd = np.zeros(9)
        mujoco.mju_quat2Mat(Rd, self.quat_d)
        self.Rd = Rd.reshape(3, 3)

    @property
    def dim(self) -> int:
        return 3

    def _qe(self, data) -> np.ndarray:
        q = np.empty(4)
        mujoco.mju_mat2Quat(q, data.site_xmat[self.site])
        return quat_error(self.quat_d, q)

    def error(self, model, data, t):
        return self._qe(data)[1:].copy()

    def jacobian(self, model, data):
        jr = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, None, jr, self.site)
        qe = self._qe(data)
        E = 0.5 * (qe[0] * np.eye(3) - _skew(qe[1:]))
        return E @ self.Rd.T @ jr

    def jacobian_dot(self, model, data):
        return _orientation_rates(self, model, data)[1]


class SitePoseTask(Task):
    """Position (3) then orientation (3) of a site: the paper's end-effector and base tasks."""

    def __init__(self, site: int, position: Reference, quat_d: np.ndarray, name: str = "pose"):
        self.name = name
        self.pos = SitePositionTask(site, position, name + ".position")
        self.ori = SiteOrientationTask(site, quat_d, name + ".orientation")

    @property
    def dim(self) -> int:
        return 6

    def error(self, model, data, t):
        return np.concatenate([self.pos.error(model, data, t), self.ori.error(model, data, t)])

    def jacobian(self, model, data):
        jp = np.zeros((3, model.nv))
        jr = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jp, jr, self.pos.site)
        qe = self.ori._qe(data)
        E = 0.5 * (qe[0] * np.eye(3) - _skew(qe[1:]))
        return np.vstack([jp, E @ self.ori.Rd.T @ jr])

    def desired_velocity(self, t):
        return np.concatenate([self.pos.desired_velocity(t), np.zeros(3)])

    def evaluate(self, model, data, t):
        site = self.pos.site
        jp = np.zeros((3, model.nv))
        jr = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jp, jr, site)
        qe = self.ori._qe(data)
        E = 0.5 * (qe[0] * np.eye(3) - _skew(qe[1:]))
        err = np.empty(6)
        err[:3] = data.site_xpos[site] - self.pos.reference.value(t)
        err[3:] = qe[1:]
        xd = np.zeros(6)
        xd[:3] = self.pos.reference.velocity(t)
        return err, np.vstack([jp, E @ self.ori.Rd.T @ jr]), xd

    def desired_acceleration(self, t):
        return np.concatenate([self.pos.desired_acceleration(t), np.zeros(3)])

    def jacobian_dot(self, model, data):
        return np.vstack([self.pos.jacobian_dot(model, data),
                          self.ori.jacobian_dot(model, data)])


class JointTask(Task):
    """One hinge angle theta_j tracking a scalar reference (Corollary 10's configuration task)."""

    def __init__(self, model: mujoco.MjModel, joint: int, reference: Reference | float,
                 name: str | None = None):
        self.joint = int(joint)
        self.qadr = int(model.jnt_qposadr[joint])
        self.dof = int(model.jnt_dofadr[joint])
        self.reference = reference if isinstance(reference, Reference) else Constant([reference])
        self.name = name or (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
                             or f"joint#{joint}")

    @property
    def dim(self) -> int:
        return 1

    def error(self, model, data, t):
        return np.array([data.qpos[self.qadr]]) - self.reference.value(t)

    def jacobian(self, model, data):
        J = np.zeros((1, model.nv))
        J[0, self.dof] = 1.0
        return J

    def desired_velocity(self, t):
        return np.asarray(self.reference.velocity(t), dtype=float).reshape(1)

    def desired_acceleration(self, t):
        return np.asarray(self.reference.acceleration(t), dtype=float).reshape(1)

    def jacobian_dot(self, model, data):
        return np.zeros((1, model.nv))  # the row is constant


@dataclass
class StackEvaluation:
    """Stacked task quantities at one state and time."""

    error: np.ndarray  # x~ (m)
    J: np.ndarray  # (m, nv)
    xd_dot: np.ndarray  # (m)


class TaskStack:
    """Tasks in decreasing priority (the first is the highest)."""

    def __init__(self, tasks: list[Task], nv: int, allow_underdetermined: bool = False):
        if not tasks:
            raise TaskStackError("the task stack is empty: give at least one task")
        self.tasks = list(tasks)
        self.dims = [t.dim for t in self.tasks]
        self.m = int(sum(self.dims))
        self.nv = int(nv)
        if self.m < self.nv and not allow_underdetermined:
            raise TaskStackError(
                f"task stack dimension m={self.m} < d={self.nv}: Assumption 4 (m >= d) fails; "
                "add tasks (e.g. joint tasks) or set scenario.allow_underdetermined=true"
            )

        # fast path: joint tasks with constant references have constant Jacobian rows, zero
        # desired velocity and an error that is a gather from qpos
        self._offsets = np.cumsum([0] + self.dims)
        fixed = [i for i, tk in enumerate(self.tasks)
                 if isinstance(tk, JointTask) and isinstance(tk.reference, Constant)]
        self._general = [i for i in range(len(self.tasks)) if i not in fixed]
        self._j_rows = np.array([self._offsets[i] for i in fixed], dtype=int)
        self._j_qadr = np.array([self.tasks[i].qadr for i in fixed], dtype=int)
        self._j_ref = np.array([float(self.tasks[i].reference.x0[0]) for i in fixed])
        self._J0 = np.zeros((self.m, self.nv))
        for i in fixed:
            self._J0[self._offsets[i], self.tasks[i].dof] = 1.0

    @property
    def names(self) -> list[str]:
        return [t.name for t in self.tasks]

    def evaluate(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> StackEvaluation:
        err = np.empty(self.m)
        J = self._J0.copy()
        xd = np.zeros(self.m)
        err[self._j_rows] = data.qpos[self._j_qadr] - self._j_ref
        offs = self._offsets
        for i in self._general:
            s = slice(offs[i], offs[i + 1])
            err[s], J[s], xd[s] = self.tasks[i].evaluate(model, data, t)
        return StackEvaluation(error=err, J=J, xd_dot=xd)

    def desired_acceleration(self, t: float) -> np.ndarray:
        return np.concatenate([tk.desired_acceleration(t) for tk in self.tasks])

    def jacobian_dot(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray | None:
        """The stacked dJ/dt along the current flow, or None if a task does not give it."""
        rows = []
        for tk in self.tasks:
            jd = tk.jacobian_dot(model, data)
            if jd is None:
                return None
            rows.append(np.asarray(jd, dtype=float).reshape(tk.dim, model.nv))
        return np.vstack(rows)

    @property
    def has_jacobian_dot(self) -> bool:
        """Whether every task overrides :meth:`Task.jacobian_dot` (analytic derivatives)."""
        return all(type(tk).jacobian_dot is not Task.jacobian_dot for tk in self.tasks)
