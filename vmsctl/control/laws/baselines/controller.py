"""The controller of the task-space laws (OSC, TPIK): model view -> task stack -> law ->
allocation, with the same model error, allocation and limits as the paper's laws.

It reuses :class:`vmsctl.control.controller.HierarchicalController`'s construction (model view,
model
error, gains, allocator) and replaces :meth:`evaluate` and :meth:`_fast_path`; the evaluation
is stateless (every RK4 stage sees only its own state; the laws' integral states are held and
advanced by the simulation loop, :mod:`vmsctl.control.laws.baselines.state`).

With ``backend=numba`` the whole evaluation (model terms, task stack, the law's recursion,
tau, allocation) is one call of the fused kernel, the law being its task-space branch
(:mod:`vmsctl.kernels.taskspace`, selected by the law's ``kernel_code`` written into the
workspace with the law's gains and TPIK's held z), so the compiled control callback runs these
laws too; ``backend=numpy`` is the reference (the law's ``compute`` on
:meth:`TaskSpaceController.model_inputs_reference`), held equal by tests/test_baselines.py.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from vmsctl import fallbacks
from vmsctl import kernels as K
from vmsctl.control.controller import ControlOutput, HierarchicalController
from vmsctl.control.laws.baselines.model_law import ModelInputs, TaskSpaceLaw

__all__ = ["TaskSpaceController", "TaskSpaceOutput", "SuperTwistingController",
           "controller_class_for", "shadow_fast_path"]


@dataclass
class TaskSpaceOutput(ControlOutput):
    """:class:`ControlOutput` plus the law's extras (e.g. TPIK's zeta_r - zeta)."""

    extra: dict = field(default_factory=dict, repr=False)


def shadow_fast_path(ctl: HierarchicalController):
    """The fused compiled evaluation of the hydrodynamic law (13) with ``ctl``'s model, model
    error, tasks, gains and allocation (None where the fused path does not cover them). Its
    output buffer holds the hierarchy (s, v, v_r, Jbar^+) and the model (M_hat, C_hat, D, g,
    J, x~) at the evaluated state; the baselines read what they need from it."""
    from vmsctl.control.laws.table1 import HydrodynamicLaw

    if ctl.backend != "numba" or not ctl.analytic:
        return None
    sh = ctl.__dict__.get("_shadow")
    if sh is None or sh.law.use_vr != ctl.law.use_vr or sh.gains is not ctl.gains \
            or sh.model_error is not ctl.model_error:
        sh = HierarchicalController.__new__(HierarchicalController)
        sh.__dict__.update({k: v for k, v in ctl.__dict__.items() if k != "_shadow"})
        sh.law = HydrodynamicLaw(eps=ctl.law.eps, use_vr=ctl.law.use_vr)
        sh._fast, sh._fast_key = None, ()
        ctl._shadow = sh
    sh.Kp, sh.Kd, sh.Ks = ctl.Kp, ctl.Kd, ctl.Ks
    try:
        return sh._fast_path()
    except Exception as exc:  # noqa: BLE001 - whatever stops the fused path: named, below
        # e.g. an interface change of the fused path: the reference path runs, and says so
        fallbacks.record("fused path", f"controller={ctl.law.name} evaluates in Python (the "
                         "reference path) instead of the fused compiled kernel", exc)
        return None


class TaskSpaceController(HierarchicalController):
    """Evaluates a :class:`TaskSpaceLaw` on the controller's (erroneous) model."""

    def __init__(self, plant, stack, law: TaskSpaceLaw, gains, *args, **kwargs):
        if not isinstance(law, TaskSpaceLaw):
            raise TypeError(f"{law!r} is not a TaskSpaceLaw")
        super().__init__(plant, stack, law, gains, *args, **kwargs)
        if self.derivatives != "analytic" or not stack.has_jacobian_dot:
            raise ValueError(f"controller={law.name} needs every task's jacobian_dot "
                             "(derivatives=analytic)")
        law.bind(stack.dims)
        if hasattr(law, "backend"):  # the decomposition's backend (numba: compiled, equal)
            law.backend = self.backend

    def _fast_path(self):
        """The fused evaluation with this law compiled (:mod:`vmsctl.kernels.taskspace`, the
        law's ``kernel_code``), its inputs written into the workspace; None where the fused
        path does not cover the configuration (then the reference path runs)."""
        law = self.law
        fp = super()._fast_path()
        if fp is None or not law.kernel_code or int(fp.dims.max(initial=1)) > fp.nv:
            return None
        if fp.py_law:  # a fresh fast path: the law runs in the kernel, not in Python
            fp.py_law = False
            fp.ip[K.IP_PY_LAW] = 0
            ws, wl = fp.ws, fp.wlay
            fp.ts_inputs = tuple(ws[wl[k, 0]:wl[k, 0] + wl[k, 1] * max(wl[k, 2], 1)]
                                 for k in (K.W.tsp, K.W.tkp, K.W.tkd, K.W.tz))
        tsp, kp, kd, z = fp.ts_inputs
        tsp[0] = law.kernel_code
        tsp[1:5] = law.kernel_scalars()
        kp[:] = law.Kp
        kd[:] = law.Kd
        if law.stateful:  # the held state z_k (advanced by the loop, baselines.state)
            z[:] = law.state.value(fp.nv)
            law.kernel_state = z
        return fp

    def law_inputs(self, data: mujoco.MjData, t: float):
        """The hierarchy's :class:`LawInputs` at the state (what the paper's laws would see,
        e.g. for ``benchmarks.doctor``): those of :func:`shadow_fast_path`'s controller, not
        of this law's fused branch (which computes no hierarchy)."""
        if shadow_fast_path(self) is not None:
            return self._shadow.law_inputs(data, t)
        return super().law_inputs(data, t)  # backend=numpy: the reference

    def model_inputs(self, data: mujoco.MjData, t: float) -> ModelInputs:
        """M_hat, C_hat, D_lin, g and the stacked task quantities at the state in ``data``
        (``backend=numba``: the model terms, J and x~ from one compiled call, the fused kernel
        of :func:`shadow_fast_path`; ``numpy``: the reference, :meth:`model_inputs_reference`;
        equal to 1e-9, tests/test_baselines.py). What the property tests and a law without a
        ``kernel_code`` use; :meth:`evaluate` with the compiled law does not need it."""
        fp = shadow_fast_path(self)
        if fp is None:
            return self.model_inputs_reference(data, t)
        out, _, _ = fp.run(data, t)
        nv, m = fp.nv, fp.m
        zeta = data.qvel.copy()
        J = fp.view(out, "J", (m, nv)).copy()
        xd = np.concatenate([np.asarray(tk.desired_velocity(t), dtype=float).reshape(tk.dim)
                             for tk in self.stack.tasks])
        Jd = self.stack.jacobian_dot(self.model, data)
        return ModelInputs(M=fp.view(out, "M", (nv, nv)).copy(),
                           C=fp.view(out, "C", (nv, nv)).copy(),
                           D=fp.view(out, "D", (nv, nv)).copy(), g=fp.view(out, "g").copy(),
                           zeta=zeta, J=J, Jdot_zeta=Jd @ zeta,
                           error=fp.view(out, "error").copy(), xd_dot=xd,
                           xd_ddot=self.stack.desired_acceleration(t),
                           dims=list(self.stack.dims), sv_tol=self.gains.sv_tol)

    def model_inputs_reference(self, data: mujoco.MjData, t: float) -> ModelInputs:
        """The numpy reference of :meth:`model_inputs`."""
        me = self.model_error
        terms = self.view.terms(data)
        ev = self.stack.evaluate(self.model, data, t)
        zeta = data.qvel.copy()
        Jd = self.stack.jacobian_dot(self.model, data)
        return ModelInputs(M=me.inertia_scale * terms.M, C=me.coriolis_scale * terms.C,
                           D=terms.D, g=terms.g, zeta=zeta, J=ev.J, Jdot_zeta=Jd @ zeta,
                           error=ev.error, xd_dot=ev.xd_dot,
                           xd_ddot=self.stack.desired_acceleration(t),
                           dims=list(self.stack.dims), sv_tol=self.gains.sv_tol)

    def evaluate(self, data: mujoco.MjData, t: float | None = None) -> ControlOutput:
        """tau and the allocated commands: the compiled law (:meth:`_fast_path`; the fast
        output's views, ``zeta_err`` etc. in its buffer) or the law's Python ``compute``
        (``backend=numpy``: the reference)."""
        t = float(data.time if t is None else t)
        fp = self._fast_path()
        if fp is not None:
            self.n_evaluations += 1
            return fp.evaluate(data, t)
        x = self.model_inputs(data, t)
        r = self.law.compute(x)
        alloc = self.allocator(self.plant.actuator_map(data), r.tau)
        self.n_evaluations += 1
        return TaskSpaceOutput(r.tau, alloc, x.error, r.s, r.v, r.v_r, np.asarray(r.ranks),
                               None, extra=r.extra)


class SuperTwistingController(HierarchicalController):
    """The hierarchy's controller for gsta/sta: :class:`HierarchicalController` whose law has
    state (sized here). With ``backend=numba`` the whole evaluation runs in the fused kernel
    (``kernels.laws.SLIDE_GSTA``; the held state w in its records) and the compiled callback
    also advances w; ``backend=numpy`` is the reference. ``tests/test_fast_path.py`` and
    ``tests/test_baselines.py`` hold the two equal (1e-10, 1e-9).
    """

    def __init__(self, plant, stack, law, gains, *args, **kwargs):
        super().__init__(plant, stack, law, gains, *args, **kwargs)
        law.bind(stack.dims)


def controller_class_for(law) -> type[HierarchicalController]:
    """The controller class that evaluates ``law``."""
    from vmsctl.control.laws.baselines.sta import GSTALaw

    if isinstance(law, TaskSpaceLaw):
        return TaskSpaceController
    if isinstance(law, GSTALaw):
        return SuperTwistingController
    return HierarchicalController
