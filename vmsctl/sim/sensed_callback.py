"""The compiled callback for a controller with its own model and sensing (issue 28, item 1).

With ``model_error.kind=random`` (the controller's perturbed MjModel) or ``sensing.*`` noise
or delay, the closed loop evaluates :class:`vmsctl.sim.uncertainty.SensedController`: the
controller on its own MjData, synced from the plant's at every evaluation. Here the compiled
stage does that itself (:mod:`vmsctl.kernels.sensing`): the callback's context points the
fused evaluation at the controller's MjData (:meth:`CompiledCallback.build`'s
``state_data``) and a *sensed context* gives the stage what SensedController holds (the
controller's model and data, the noise drawn up front, the delay ring) and the addresses of
the MuJoCo functions it calls (from the MuJoCo library the bindings load): ``mj_integratePos``
for q's noise, then the position stage and ``mj_comVel``. SensedController's position stage is
``mj_fwdPosition``; the stage calls only its parts that compute what the fused evaluation
reads (:data:`POSITION_PARTS`: no collision, constraints or factorisation) where, for the
controller's model, they give those arrays bit for bit as ``mj_fwdPosition`` does
(:func:`forward_functions` checks it at a random state), else ``mj_fwdPosition`` itself.
The draws are SensedController's own arrays (``perturb_model`` and the noise, same seeds), so
a seed gives the same perturbed model and noise on either path;
``tests/test_sensed_callback.py`` holds the two paths equal.

:func:`build_callback` is what the closed loop calls: the compiled callback for the
configuration, this one where the controller is sensed, or None (the Python callback; a
sensed controller the compiled path cannot take is then a recorded fallback).
"""

from __future__ import annotations

import ctypes
import glob
import os

import mujoco
import numpy as np

from vmsctl import fallbacks
from vmsctl import kernels as K
from vmsctl.kernels import callback as KC
from vmsctl.kernels import sensing as KS
from vmsctl.sim.compiled_callback import CompiledCallback, time_offset

__all__ = ["SensedCallback", "build_callback", "mujoco_functions"]

#: the parts of ``mj_fwdPosition`` (MuJoCo's engine_forward.c, in its order) that compute what
#: the fused evaluation reads: poses, COM frames, tendons, M, the actuator moments
POSITION_PARTS = ("mj_kinematics", "mj_comPos", "mj_tendon", "mj_makeM", "mj_transmission")
#: the MuJoCo C functions the stage may call (kernels.sensing)
FUNCTIONS = ("mj_fwdPosition", "mj_comVel", "mj_integratePos", *POSITION_PARTS)
_FUNCS: dict | None = None


def mujoco_functions() -> dict[str, int]:
    """The addresses of :data:`FUNCTIONS` in the MuJoCo library the ``mujoco`` package loads
    (its ``libmujoco.so*``, opened again by ``ctypes``: the same loaded library), checked once
    per process against the bindings on a scratch model; {} where not found or not equal."""
    global _FUNCS
    if _FUNCS is None:
        _FUNCS = {}
        libs = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__),
                                             "libmujoco.so*")))
        try:
            lib = ctypes.CDLL(libs[0])
            funcs = {n: int(ctypes.cast(getattr(lib, n), ctypes.c_void_p).value)
                     for n in FUNCTIONS}
            if _probe(lib):
                _FUNCS = funcs
        except (IndexError, OSError, AttributeError, TypeError) as exc:
            fallbacks.record("sensed callback", "MuJoCo's C library not found next to the "
                             "bindings: a sensed controller runs the Python callback", exc)
    return _FUNCS


def _probe(lib) -> bool:
    """Whether ``lib``'s functions compute what the bindings do (a two-body model)."""
    m = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='.1'/><body pos='0 0 .3'>"
        "<joint type='hinge'/><geom size='.1'/></body></body></worldbody></mujoco>")
    a, b = mujoco.MjData(m), mujoco.MjData(m)
    for d in (a, b):
        d.qpos[:] = [0.1, 0.2, 0.3, 0.9, 0.1, 0.2, 0.3, 0.4]
        d.qvel[:] = np.arange(1.0, m.nv + 1)
    dq = np.full(m.nv, 0.01)
    mujoco.mj_integratePos(m, a.qpos, dq, 1.0)
    mujoco.mj_fwdPosition(m, a)
    mujoco.mj_comVel(m, a)
    vp, dbl = ctypes.c_void_p, ctypes.c_double
    lib.mj_integratePos.argtypes = [vp, vp, vp, dbl]
    lib.mj_fwdPosition.argtypes = lib.mj_comVel.argtypes = [vp, vp]
    lib.mj_integratePos(m._address, b.qpos.ctypes.data, dq.ctypes.data, 1.0)
    lib.mj_fwdPosition(m._address, b._address)
    lib.mj_comVel(m._address, b._address)
    return all(np.array_equal(getattr(a, f), getattr(b, f))
               for f in ("qpos", "xipos", "cdof", "cvel", "cdof_dot", "M", "subtree_com"))


def forward_functions(model: mujoco.MjModel, funcs: dict[str, int]) -> np.ndarray:
    """The addresses the stage calls to forward the controller's MjData (kernels.sensing
    ``fns``): :data:`POSITION_PARTS` then ``mj_comVel`` where the parts give every array of
    the fused evaluation's ``State`` and M as ``mj_fwdPosition`` does for ``model`` (checked
    at a random state), else ``mj_fwdPosition`` then ``mj_comVel``."""
    a, b = mujoco.MjData(model), mujoco.MjData(model)
    rng = np.random.default_rng(0)
    dq = 0.1 * rng.standard_normal(model.nv)
    mujoco.mj_integratePos(model, a.qpos, dq, 1.0)
    b.qpos[:] = a.qpos
    mujoco.mj_fwdPosition(model, a)
    for name in POSITION_PARTS:
        getattr(mujoco, name)(model, b)
    fields = [f for f in K.State._fields if f not in ("M0", "qpos", "qvel", "cvel", "cdof_dot")]
    same = all(np.array_equal(getattr(a, f), getattr(b, f)) for f in [*fields, "M"])
    names = [*POSITION_PARTS] if same else ["mj_fwdPosition"]
    return np.array([funcs[n] for n in [*names, "mj_comVel"]], dtype=np.int64)


class _StepIndex:
    """What the per-step loop tells the stage: the step it is in (the noise's row)."""

    def __init__(self, sst: np.ndarray):
        self.sst = sst

    def begin_step(self, k: int) -> None:
        self.sst[KS.SST_K] = k


class SensedCallback(CompiledCallback):
    """:class:`CompiledCallback` whose controller reads its own MjData (module docstring)."""

    # what a chunk changes (CompiledCallback._MUTABLE) and the delay ring with its counters
    _MUTABLE = CompiledCallback._MUTABLE + ("sensed_ring_out", "sensed_ring_ranks",
                                            "sensed_sst")

    @classmethod
    def build_sensed(cls, sensed, controller, disturbance, data: mujoco.MjData,
                     sampled: bool):
        """The callback for ``sensed`` (a :class:`~vmsctl.sim.uncertainty.SensedController` over
        ``controller``), or None where the compiled path does not cover it. With a delay
        the controller updates once per step (or sample), as SensedController does: the
        stage then runs in sampled mode (every step a sample in callback mode)."""
        funcs = mujoco_functions()
        if not funcs:
            return None
        self = cls.build(controller, disturbance, data, sampled or sensed.delay > 0,
                         state_data=sensed.sd)
        if self is None:
            return None
        self._bind_sensed(sensed, data, funcs)
        return self

    def _bind_sensed(self, sensed, data: mujoco.MjData, funcs: dict) -> None:
        """The sensed context and the plant's context (its task error is the true one)."""
        a, fp = self.arrays, self.fp
        nv, n_delay = fp.nv, int(sensed.delay)
        noise = (np.zeros((1, 2 * nv)) if sensed.noise is None
                 else np.ascontiguousarray(sensed.noise.reshape(len(sensed.noise), 2 * nv)))
        a.update(sensed_ring_out=np.zeros((n_delay + 1, fp.size)),
                 sensed_ring_ranks=np.zeros((n_delay + 1, len(fp.dims)), np.int64),
                 sensed_sst=np.zeros(2, np.int64))
        plant = {f: getattr(data, f) for f in K.State._fields if f != "M0"}
        self.plant_arrays = {**a, **plant}
        self.plant_ctx = K.context(self.plant_arrays, head=(int(data._address),
                                                            time_offset(data)), upto="err_buf")
        sd = sensed.sd
        self.sensed_arrays = dict(
            noise=noise, dq=np.zeros(nv), sd_qpos=sd.qpos, sd_qvel=sd.qvel, qpos=data.qpos,
            qvel=data.qvel, ring_out=a["sensed_ring_out"], ring_ranks=a["sensed_ring_ranks"],
            sst=a["sensed_sst"], fns=forward_functions(sensed.cm, funcs))
        head = [0] * KS.SC_HEAD
        head[KS.SC_MODEL], head[KS.SC_DATA] = int(sensed.cm._address), int(sd._address)
        head[KS.SC_INTEGRATE] = funcs["mj_integratePos"]
        head[KS.SC_TIME] = time_offset(sd)
        head[KS.SC_NOISY], head[KS.SC_DELAY] = int(sensed.noisy), n_delay
        head[KS.SC_TRUTH] = int(sensed.noisy or n_delay > 0)
        head[KS.SC_PLANT], head[KS.SC_PLANT_N] = int(self.plant_ctx.ctypes.data), \
            self.plant_ctx.size
        self.sensed_ctx = KS.sensed_context(self.sensed_arrays, head)
        st = self.state
        st[KC.CB_SENSED] = int(self.sensed_ctx.ctypes.data)
        st[KC.CB_SENSED_N] = self.sensed_ctx.size
        self.sensing = _StepIndex(a["sensed_sst"])


def build_callback(exp, data: mujoco.MjData, sampled: bool):
    """The compiled callback of the experiment ``exp`` (vmsctl.sim.experiment.Experiment) on the
    plant's ``data``: :class:`CompiledCallback`, :class:`SensedCallback` where the controller
    is sensed (``exp.sensed``), or None (the Python callback runs)."""
    if exp.sensed is None:
        return CompiledCallback.build(exp.controller, exp.disturbance, data, sampled=sampled)
    return SensedCallback.build_sensed(exp.sensed, exp.controller, exp.disturbance, data,
                                       sampled)
