"""What the controller knows and sees: a randomly perturbed model, noisy and delayed sensing.

Two independent pieces, both seeded and pure functions of the configuration (so a run is
bit-reproducible per seed, whatever launcher runs it):

**Random model error** (``model_error.kind=random``, :func:`perturb_model`). The controller
gets its own copy of the MjModel with every inertial, buoyancy, damping and actuator parameter
perturbed independently; the plant stays the true one. Each factor is ``1 + spread * u`` with
``u ~ U(-1, 1)`` independent (``model_error.spread``, default 0.4 = +-40 %), each offset
``length_scale * spread * u`` per axis (``model_error.length_scale``, m), except the two static
forces, whose factors are ``1 + static_spread * u`` (``model_error.static_spread``, default
0.02 = +-2 %):

- every body with ``gravcomp == 0`` (a rigid link): its mass *as inertia* (in M and C), each of
  its three principal inertias, its centre of mass ``body_ipos`` (an offset per axis), and its
  weight (in g; a separate factor with ``static_spread``, realised as a link ``gravcomp`` of
  1 - weight factor / mass factor in the controller's copy, which only its g reads);
- every body with ``gravcomp > 0`` (a buoyancy carrier, the AIAUV's ``cb{i}``): its buoyancy
  force, i.e. the displaced volume (``gravcomp``, a ``static_spread`` factor) and the centre of
  buoyancy ``body_pos`` (an offset per axis);
- the known linear (Stokes) damping of each fluid geom or inertia box, its translational and
  rotational coefficient (a factor each), on the controller's
  :class:`~vmsctl.plants.dynamics.LinearDamping`;
- each actuator's gain ``gainprm[0]`` (a factor), so the controller's allocation inverts a
  wrong B;
- where the plant has them (:func:`perturb_joint_terms`, drawn last, so a plant without them
  draws exactly as before): each dof's joint damping ``dof_damping`` (a ``spread`` factor, as
  the fluid's damping coefficients) and each joint spring's stiffness (a ``static_spread``
  factor: a spring is a static, configuration-dependent force like weight and buoyancy, and
  is known as they are, by measuring it). The spring reference ``springref`` is kinematics
  and stays exact.

The controller's M, C, g and D then all come from the perturbed model, consistently
(Mdot = C + C^T (4b) holds for the perturbed M and C, unlike for a separate error in C).
Kinematics (frames, sites, joint axes) are exact: the perturbation changes no body frame of a
link, so every task Jacobian is the plant's. Default ``length_scale`` 0.02 m is the AIAUV's
CG-CB distance (the lever arm of its restoring moment), so at +-40 % the COM and the CB each
move up to 8 mm per axis. Why weight and buoyancy get their own, small spread: on the AIAUV
each link weighs 156 N and displaces 158 N; +-40 % on each would be an error of up to 126 N per
link in g, 90 times the paper's f = 1, which no law of the paper is meant to reject (a vehicle
is trimmed by weighing it; +-2 % is about 3 N per link, twice the true net buoyancy).

**Sensing** (``sensing.*``, :class:`SensedController`): the controller is evaluated on a
measured state q (+) n_q, zeta + n_zeta instead of the true one, with per-step Gaussian noise
(``sensing.q_std``, ``sensing.zeta_std``: a scalar or one std per velocity coordinate,
MuJoCo's: base linear in the world frame (m, m/s), base angular in the body frame (rad,
rad/s), then the joints; q's noise is applied in the tangent space with ``mj_integratePos``),
drawn once per step (every RK4 stage of a step sees the same noise) from
``numpy.random.default_rng(sensing.seed)``. ``sensing.delay = n`` delays the command by n
control updates: the command applied is the one computed n updates earlier (before that, the
first one). With ``sim.control=callback`` and n > 0 the controller updates once per step (at
its start), so the delay is n steps; with ``sim.control=sampled`` it is n control periods.
The recorded errors and metrics are always the *true* ones (from the plant's state).

With the Python control callback, :class:`SensedController` keeps the controller's MjData in
sync at every evaluation; the compiled callback does the same inside its stage
(:mod:`vmsctl.sim.sensed_callback`, :mod:`vmsctl.kernels.sensing`) from the draws made here, with
the same results (tests/test_sensed_callback.py).
"""

from __future__ import annotations

import copy
import math
from collections import deque
from dataclasses import dataclass, field

import mujoco
import numpy as np

from vmsctl.errors import ConfigError

__all__ = ["Perturbation", "perturb_model", "perturb_damping", "perturb_joint_terms",
           "SensedController", "sensing_vector"]


@dataclass
class Perturbation:
    """The factors and offsets drawn by :func:`perturb_model` (for the record and tests)."""

    mass: dict[int, float]  # body -> factor
    inertia: dict[int, np.ndarray]  # body -> 3 factors
    com: dict[int, np.ndarray]  # body -> offset (m)
    buoyancy: dict[int, float]  # carrier body -> factor on gravcomp (volume)
    cb: dict[int, np.ndarray]  # carrier body -> offset of body_pos (m)
    gain: np.ndarray  # per actuator factor
    weight: dict[int, float] = field(default_factory=dict)  # body -> factor on its weight
    damping_lin: np.ndarray | None = None  # per damping item (geoms, then boxes)
    damping_ang: np.ndarray | None = None
    joint_damping: np.ndarray | None = None  # per dof factor on dof_damping (where any)
    joint_stiffness: np.ndarray | None = None  # per spring factor on jnt_stiffness (where any)


def _factor(rng: np.random.Generator, spread: float, size=None):
    return 1.0 + spread * rng.uniform(-1.0, 1.0, size)


def perturb_model(model: mujoco.MjModel, spread: float, seed: int,
                  length_scale: float = 0.02, static_spread: float = 0.02
                  ) -> tuple[mujoco.MjModel, Perturbation, np.random.Generator]:
    """A perturbed copy of ``model`` (see the module docstring), the draws, and the generator
    (its state after the model draws; :func:`perturb_damping` continues from it)."""
    if not (isinstance(spread, int | float) and math.isfinite(spread) and 0 <= spread < 1):
        raise ConfigError("model_error.spread", spread,
                          "a relative spread in [0, 1) (0.4 = +-40 %; every factor must stay "
                          "positive)")
    if not (isinstance(length_scale, int | float) and math.isfinite(length_scale)
            and length_scale >= 0):
        raise ConfigError("model_error.length_scale", length_scale, "a length >= 0 (m)")
    if not (isinstance(static_spread, int | float) and math.isfinite(static_spread)
            and 0 <= static_spread < 1):
        raise ConfigError("model_error.static_spread", static_spread,
                          "a relative spread in [0, 1) of weight and buoyancy")
    rng = np.random.default_rng(int(seed))
    m = copy.copy(model)
    p = Perturbation({}, {}, {}, {}, {}, np.ones(m.nu))
    for b in range(1, m.nbody):
        if m.body_gravcomp[b] > 0:
            f = float(_factor(rng, static_spread))
            m.body_gravcomp[b] *= f
            off = length_scale * spread * rng.uniform(-1.0, 1.0, 3)
            m.body_pos[b] += off
            p.buoyancy[b], p.cb[b] = f, off
        elif m.body_mass[b] > 0:
            fm = float(_factor(rng, spread))
            fi = _factor(rng, spread, 3)
            off = length_scale * spread * rng.uniform(-1.0, 1.0, 3)
            fw = float(_factor(rng, static_spread))
            m.body_mass[b] *= fm
            m.body_inertia[b] *= fi
            m.body_ipos[b] += off
            m.body_gravcomp[b] = 1.0 - fw / fm  # weight fw * m_true in the controller's g
            p.mass[b], p.inertia[b], p.com[b], p.weight[b] = fm, fi, off, fw
    p.gain = _factor(rng, spread, m.nu)
    m.actuator_gainprm[:, 0] *= p.gain
    return m, p, rng


def perturb_damping(damping, spread: float, rng: np.random.Generator,
                    record: Perturbation | None = None) -> None:
    """Scale each linear-damping coefficient of a :class:`~vmsctl.plants.dynamics.LinearDamping`
    (the
    controller's, before its first use) by an independent factor 1 + spread u."""
    n = len(damping.items) + len(damping.box_bodies)
    fl, fa = _factor(rng, spread, n), _factor(rng, spread, n)
    for i, it in enumerate(damping.items):
        it.beta_lin *= float(fl[i])
        it.beta_ang *= float(fa[i])
    k = len(damping.items)
    damping.box_bodies[:] = [(b, bl * float(fl[k + i]), ba * float(fa[k + i]))
                             for i, (b, bl, ba) in enumerate(damping.box_bodies)]
    if record is not None:
        record.damping_lin, record.damping_ang = fl, fa


def perturb_joint_terms(view, spread: float, static_spread: float, rng: np.random.Generator,
                        record: Perturbation | None = None) -> None:
    """Scale the controller's joint damping (``view.damping.dof_damping``, one factor
    1 + spread u per dof) and joint springs (``view.springs``, one factor
    1 + static_spread u per spring) of a :class:`~vmsctl.plants.dynamics.ModelView`, before its
    first use. Nothing is drawn for a term the plant does not have."""
    dmp, springs = view.damping.dof_damping, view.springs
    if len(dmp):
        f = _factor(rng, spread, len(dmp))
        dmp *= f
        if record is not None:
            record.joint_damping = f
    if len(springs.rows):
        f = _factor(rng, static_spread, len(springs.rows))
        springs.coef[:, 0] *= f
        if record is not None:
            record.joint_stiffness = f


def sensing_vector(value, nv: int, key: str) -> np.ndarray:
    """A per-channel std: a scalar or a list of ``nv`` numbers, all finite and >= 0."""
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = np.full(nv, float(a))
    if a.shape != (nv,) or not np.all(np.isfinite(a)) or np.any(a < 0):
        raise ConfigError(key, value, f"a standard deviation >= 0, or a list of {nv} of them "
                          "(MuJoCo's velocity coordinates: base linear 3, base angular 3, then "
                          f"{nv - 6} joints)")
    return a


class _TrueError:
    """A controller output whose ``error`` is the true task error (everything else: the
    controller's, computed on what it measured)."""

    def __init__(self, out, error):
        self._inner, self.error = out, error

    def __getattr__(self, name):
        return getattr(self._inner, name)


class SensedController:
    """Evaluates a controller on what it knows and sees (see the module docstring).

    ``controller`` is built on the controller's model (``ctl_model``: perturbed, or the plant's
    own); every evaluation copies the plant's state into the controller's MjData (plus noise),
    runs ``mj_fwdPosition`` and ``mj_comVel`` there (never ``mj_forward``: this runs inside the
    control callback) and evaluates the controller on it. :meth:`begin_step` is called by the
    closed loop before each step."""

    def __init__(self, controller, ctl_model: mujoco.MjModel, plant_model: mujoco.MjModel,
                 stack, n_steps: int, q_std=0.0, zeta_std=0.0, delay: int = 0, seed: int = 0):
        self.controller = controller
        self.cm = ctl_model
        self.pm = plant_model
        self.stack = stack
        self.sd = mujoco.MjData(ctl_model)
        nv = ctl_model.nv
        self.q_std = sensing_vector(q_std, nv, "sensing.q_std")
        self.zeta_std = sensing_vector(zeta_std, nv, "sensing.zeta_std")
        if isinstance(delay, bool) or not isinstance(delay, int) or delay < 0:
            raise ConfigError("sensing.delay", delay, "a whole number of control updates >= 0")
        self.delay = delay
        self.noisy = bool(self.q_std.any() or self.zeta_std.any())
        self.noise = None
        if self.noisy:  # one draw per step, all of them up front (bit-reproducible)
            z = np.random.default_rng(int(seed)).standard_normal((max(n_steps, 1) + 1, 2, nv))
            self.noise = z * np.stack([self.q_std, self.zeta_std])[None]
        self.k = 0
        self._fresh = True
        self._queue: deque = deque()
        self._held = None
        self._dq = np.zeros(nv)

    @property
    def n_evaluations(self) -> int:
        return self.controller.n_evaluations

    @n_evaluations.setter
    def n_evaluations(self, value: int) -> None:
        self.controller.n_evaluations = value

    def begin_step(self, k: int) -> None:
        self.k = k
        self._fresh = True

    def _measure(self, d: mujoco.MjData) -> mujoco.MjData:
        sd, cm = self.sd, self.cm
        sd.time = d.time
        sd.qpos[:] = d.qpos
        sd.qvel[:] = d.qvel
        if self.noisy:
            n = self.noise[min(self.k, len(self.noise) - 1)]
            self._dq[:] = n[0]
            mujoco.mj_integratePos(cm, sd.qpos, self._dq, 1.0)
            sd.qvel[:] += n[1]
        mujoco.mj_fwdPosition(cm, sd)
        mujoco.mj_comVel(cm, sd)
        return sd

    def _true(self, out, d):
        if not (self.noisy or self.delay):
            return out  # same kinematics: the controller's task error is the true one
        return _TrueError(out, self.stack.evaluate(self.pm, d, float(d.time)).error.copy())

    def evaluate(self, d: mujoco.MjData, t: float | None = None):
        first, self._fresh = self._fresh, False
        if self.delay == 0:
            out = self.controller.evaluate(self._measure(d), float(d.time))
            return self._true(out, d) if first else out
        if not first and self._held is not None:
            return self._held  # one update per step (callback mode)
        out = self.controller.evaluate(self._measure(d), float(d.time))
        self._queue.append(out)
        applied = self._queue[0]
        if len(self._queue) > self.delay:
            self._queue.popleft()
        self._held = self._true(applied, d)
        return self._held
