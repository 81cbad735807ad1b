"""The controller of the task-space laws (OSC, TPIK): model view -> task stack -> law ->
allocation, with the same model error, allocation and limits as the paper's laws.

It reuses :class:`vmsctl.controller.HierarchicalController`'s construction (model view, model
error, gains, allocator) and replaces only :meth:`evaluate`; the evaluation is stateless
(every RK4 stage sees only its own state; the laws' integral states are advanced by the
simulation loop, :mod:`vmsctl.baselines.state`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from ..controller import ControlOutput, HierarchicalController
from .model_law import ModelInputs, TaskSpaceLaw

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
    from ..laws import HydrodynamicLaw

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
    except Exception:  # an interface change of the fused path: the reference path runs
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

    def model_inputs(self, data: mujoco.MjData, t: float) -> ModelInputs:
        """M_hat, C_hat, D_lin, g and the stacked task quantities at the state in ``data``
        (``backend=numba``: the model terms, J and x~ from one compiled call, the fused kernel
        of :func:`shadow_fast_path`; ``numpy``: the reference, :meth:`model_inputs_reference`;
        equal to 1e-9, tests/test_baselines.py)."""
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

    def evaluate(self, data: mujoco.MjData, t: float | None = None) -> TaskSpaceOutput:
        t = float(data.time if t is None else t)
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
    from .sta import GSTALaw

    if isinstance(law, TaskSpaceLaw):
        return TaskSpaceController
    if isinstance(law, GSTALaw):
        return SuperTwistingController
    return HierarchicalController
