"""One control evaluation, from MjData to actuator commands (docs/design.md, data flow).

    MjData -> model view (M, C, g, D_lin; controller-side model error) -> task stack
      -> hierarchy (Jbar, Jbar^+, T, Lambda) -> Gamma, Delta, v, v_r, s -> law -> allocation

Time derivatives (Jbar^+_dot for Gamma, v_r_dot for the feed-forward) are **stateless** and
taken *along the current flow*, with the current state's ranks frozen (see
:mod:`vmsctl.control.hierarchy`), so they never depend on which RK4 stage is evaluating or on
history:

- ``derivatives=analytic`` (default): exact, from the tasks' dJ/dt (``mj_jacDot``) and
  Mdot = C + C^T (4b), by :func:`vmsctl.control.hierarchy.decomposition_rate` and
  :meth:`HierarchicalController._rates`. A frozen rank makes a rate switch at the cut-off a
  jump of Jbar^+ and Lambda in time, never a spike in a derivative.
- ``derivatives=fd``: central differences, evaluating the hierarchy at q (+) (+-h) zeta and
  t +- h on a scratch MjData (positions only; ``mj_kinematics``/``mj_comPos``/``mj_crb``, never
  ``mj_forward``, so this is safe inside MuJoCo's control callback). Its error is O(h^2)
  (h = ``deriv_step``); it is also what runs when a user task gives no ``jacobian_dot``.

Backends: ``numpy`` is the reference implementation (:meth:`HierarchicalController.law_inputs`
step by step). ``numba`` (default) runs the same mathematics fused into one compiled call,
:func:`vmsctl.kernels.fused_evaluate`, after MuJoCo's own ``mj_fullM``, for the built-in
tasks, references, laws and ``lsq_clip`` allocation with analytic derivatives. A law the
kernels do not have (a user's) runs in Python on the compiled hierarchy: the kernel computes
every :class:`~vmsctl.control.laws.LawInputs` field, the law's ``torque`` runs, the allocation is
compiled again (tests/test_user_law_fast.py). Anything else (user tasks, ``derivatives=fd``)
runs the reference path with the compiled decomposition. ``tests/test_fast_path.py`` holds
the two backends equal to 1e-10.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from vmsctl import kernels as K
from vmsctl.control.hierarchy import (
    Decomposition,
    block_diagonal,
    block_gain,
    block_masks,
    decompose,
    decomposition_rate,
)
from vmsctl.control.laws.base import HierarchicalLaw, LawInputs
from vmsctl.control.laws.baselines.sta import GSTALaw, STALaw
from vmsctl.control.laws.table1 import CSMALaw, HydrodynamicLaw, SlidingModeLaw, StandardLaw
from vmsctl.control.references import Constant, Sinusoid
from vmsctl.control.spectral import RULE_CODES
from vmsctl.control.tasks import (
    JointTask,
    SiteOrientationTask,
    SitePoseTask,
    SitePositionTask,
    StackEvaluation,
    TaskStack,
)
from vmsctl.kernels.laws import STA_ANTI_WINDUP, STA_DT, STA_INERTIA, STA_W_MAX
from vmsctl.plants.allocation import Allocation, Allocator
from vmsctl.plants.dynamics import ModelView
from vmsctl.plants.plant import Plant

__all__ = ["ModelError", "Gains", "ControlOutput", "HierarchicalController", "DERIVATIVES"]

#: How the time derivatives of Jbar^+ and v_r are taken: ``analytic`` (exact, from dJ/dt and
#: Mdot = C + C^T; needs every task's ``jacobian_dot``, else falls back to ``fd``) or ``fd``
#: (central differences along the flow with step ``deriv_step``).
DERIVATIVES = ("analytic", "fd")


@dataclass(frozen=True)
class ModelError:
    """The controller's model: M_hat = inertia_scale M, C_hat = coriolis_scale C.

    The paper's 40 % error is inertia_scale = coriolis_scale = 1.4. Scaling M and C by the
    same factor keeps M_hat_dot = C_hat + C_hat^T, so the error does not break (4b) inside the
    controller. D is known only in its linear part (fluid Stokes term plus ``dof_damping``,
    always, exactly); g (gravity, buoyancy, joint springs) is exact (docs/known-model.md).
    """

    inertia_scale: float = 1.0
    coriolis_scale: float = 1.0


@dataclass
class Gains:
    """K'_p, K'_d, K'_s (scalars times I, or one entry per task), eps of (15), the SV cut-off."""

    kp: object = 1.2
    kd: object = 200.0
    ks: object = 0.0
    eps: float = 0.01
    sv_tol: float = 0.01
    #: :data:`vmsctl.control.hierarchy.RANK_RULES` (each runs the fused path and analytic rates;
    #: ``rank_band``: the smooth rule's half-width relative to ``sv_tol``)
    rank_rule: str = "hard"
    rank_band: float = 0.5


@dataclass
class ControlOutput:
    tau: np.ndarray
    allocation: Allocation
    error: np.ndarray  # x~ (m)
    s: np.ndarray
    v: np.ndarray
    v_r: np.ndarray
    ranks: np.ndarray
    decomposition: Decomposition = field(repr=False)


class HierarchicalController:
    """The paper's controller (Section 3) on a :class:`~vmsctl.plants.plant.Plant`."""

    def __init__(
        self,
        plant: Plant,
        stack: TaskStack,
        law: HierarchicalLaw,
        gains: Gains,
        model_error: ModelError | None = None,
        allocator: Allocator | None = None,
        deriv_step: float = 1e-4,
        backend: str = "numba",
        derivatives: str = "analytic",
    ):
        self.plant = plant
        self.model = plant.model
        self.stack = stack
        self.law = law
        self.gains = gains
        self.model_error = model_error or ModelError()
        lo, hi = plant.ctrl_limits()
        self.allocator = allocator or Allocator(lo, hi)
        self.h = float(deriv_step)
        self.backend = backend
        if derivatives not in DERIVATIVES:
            raise ValueError(f"derivatives={derivatives!r}: expected one of {list(DERIVATIVES)}")
        self.derivatives = derivatives
        self.view = ModelView(self.model)
        self._scratch = mujoco.MjData(self.model)
        self._Mbuf = np.zeros((self.model.nv, self.model.nv))
        dims = stack.dims
        self.Kp = block_gain(gains.kp, dims, "controller.kp")
        self.Kd = block_gain(gains.kd, dims, "controller.kd")
        self.Ks = block_gain(gains.ks, dims, "controller.ks")
        self.n_evaluations = 0
        self._fast: _FastPath | None = None
        self._fast_key: tuple = ()

    # ---------------------------------------------------------------- pieces
    def reference_velocity(self, dec: Decomposition, ev: StackEvaluation) -> np.ndarray:
        """v_r = v_d - K_p x~ with v_d = Jbar Jbar^+ T^{-1} xd_dot (Section 3.3)."""
        Tinv_xd = np.linalg.solve(dec.T, ev.xd_dot) if ev.xd_dot.any() else ev.xd_dot
        P = dec.proj
        return P @ Tinv_xd - P @ (self.Kp @ (P @ ev.error))

    def _perturbed(self, data: mujoco.MjData, t: float, sign: float, ranks):
        m, sd, h = self.model, self._scratch, self.h
        sd.qpos[:] = data.qpos
        mujoco.mj_integratePos(m, sd.qpos, data.qvel, sign * h)
        mujoco.mj_kinematics(m, sd)
        mujoco.mj_comPos(m, sd)
        mujoco.mj_crb(m, sd)
        mujoco.mj_fullM(m, sd, self._Mbuf)
        M = self.model_error.inertia_scale * self._Mbuf
        ev = self.stack.evaluate(m, sd, t + sign * h)
        dec = decompose(ev.J, self.stack.dims, M, self.gains.sv_tol, ranks=ranks,
                        backend=self.backend, rule=self.gains.rank_rule,
                        band=self.gains.rank_band)
        return dec, self.reference_velocity(dec, ev)

    @property
    def analytic(self) -> bool:
        """Whether this controller takes the analytic derivatives (``derivatives=analytic``
        and every task gives ``jacobian_dot``; a continuous rank rule also needs every task
        block to have at most nv rows)."""
        return (self.derivatives == "analytic" and self.stack.has_jacobian_dot
                and (self.gains.rank_rule == "hard"
                     or max(self.stack.dims, default=0) <= self.model.nv))

    def _rates(self, data, t, dec: Decomposition, ev: StackEvaluation, M, Mdot):
        """(d/dt Jbar^+, d/dt v_r) along the current flow, exactly, at the current ranks.

        v_r = P y - P K_p P x~ with y = T^{-1} x_d_dot and P = Jbar Jbar^+, so
        v_r_dot = P_dot (y - K_p P x~) + P (y_dot - K_p (P_dot x~ + P x~_dot)), with
        y_dot = T^{-1} (x_d_ddot - T_dot y), T_dot = lower(J_dot Jbar^+ + J Jbar^+_dot) (10),
        x~_dot = J zeta - x_d_dot."""
        m = self.model
        J, e, xd = ev.J, ev.error, ev.xd_dot
        Jd = self.stack.jacobian_dot(m, data)
        rate = decomposition_rate(J, Jd, self.stack.dims, M, Mdot, self.gains.sv_tol,
                                  dec.ranks, rule=self.gains.rank_rule,
                                  band=self.gains.rank_band)
        Jp, Jp_dot = dec.Jbar_pinv, rate.Jbar_pinv
        lower = block_masks(tuple(self.stack.dims))[0]
        T_dot = np.where(lower, Jd @ Jp + J @ Jp_dot, 0.0)
        y = np.linalg.solve(dec.T, xd)
        y_dot = np.linalg.solve(dec.T, self.stack.desired_acceleration(t) - T_dot @ y)
        e_dot = J @ data.qvel - xd
        P, P_dot, Kp = dec.proj, rate.proj, self.Kp
        vr_dot = (P_dot @ (y - Kp @ (P @ e))
                  + P @ (y_dot - Kp @ (P_dot @ e + P @ e_dot)))
        return Jp_dot, vr_dot

    def _fast_path(self) -> _FastPath | None:
        """The fused evaluation for the current configuration (None: the reference path)."""
        if self.gains.rank_rule != "hard" and not self.analytic:
            return None
        key = self._fast_key
        if (len(key) == 8 and key[0] is self.stack and key[1] is self.law
                and key[2] is self.allocator and key[3] is self.model_error
                and key[4] is self.gains and key[5] == self.backend and key[6] is self.model
                and key[7] == self.derivatives):
            return self._fast
        self._fast_key = (self.stack, self.law, self.allocator, self.model_error, self.gains,
                          self.backend, self.model, self.derivatives)
        self._fast = (_FastPath.build(self)
                      if self.backend == "numba" and self.derivatives == "analytic" else None)
        return self._fast

    # ---------------------------------------------------------------- evaluation
    def law_inputs(self, data: mujoco.MjData, t: float):
        """Everything (12)-(16) need at the state in ``data`` (forwarded) and time t."""
        fast = self._fast_path()
        if fast is not None:
            return fast.law_inputs(data, t)
        me = self.model_error
        terms = self.view.terms(data)
        M = me.inertia_scale * terms.M
        C = me.coriolis_scale * terms.C
        ev = self.stack.evaluate(self.model, data, t)
        dims = self.stack.dims
        dec = decompose(ev.J, dims, M, self.gains.sv_tol, backend=self.backend,
                        rule=self.gains.rank_rule, band=self.gains.rank_band)
        v_r = self.reference_velocity(dec, ev)
        if self.analytic:
            Mdot = me.inertia_scale * (terms.C + terms.C.T)  # (4b) for M_hat = s M
            Jp_dot, vr_dot = self._rates(data, t, dec, ev, M, Mdot)
        else:
            dec_p, vr_p = self._perturbed(data, t, +1.0, dec.ranks)
            dec_m, vr_m = self._perturbed(data, t, -1.0, dec.ranks)
            inv2h = 0.5 / self.h
            Jp_dot = (dec_p.Jbar_pinv - dec_m.Jbar_pinv) * inv2h
            vr_dot = (vr_p - vr_m) * inv2h
        v = dec.Jbar @ data.qvel
        x = assemble_law_inputs(dec, dec.Jbar_pinv, Jp_dot, M, C, terms.D, terms.g, v, v_r,
                                vr_dot, v - v_r, self.Kd, self.Ks)
        return x, dec, ev

    def evaluate(self, data: mujoco.MjData, t: float | None = None) -> ControlOutput:
        """tau and the allocated commands at the state in ``data`` (time ``data.time``)."""
        t = float(data.time if t is None else t)
        fast = self._fast_path()
        if fast is not None:
            self.n_evaluations += 1
            return fast.evaluate(data, t)
        x, dec, ev = self.law_inputs(data, t)
        tau = self.law.torque(x)
        alloc = self.allocator(self.plant.actuator_map(data), tau)
        self.n_evaluations += 1
        return ControlOutput(tau, alloc, ev.error, x.s, x.v, x.v_r, dec.ranks, dec)


# ----------------------------------------------------------------------------- fast path
#: law class -> (hydrodynamic: 0/1, switching function code of :mod:`vmsctl.kernels.laws`): the
#: laws the fused kernel evaluates; laws not listed run in Python on the compiled hierarchy
#: (:class:`_FastPath`, ``law_in_python``). Here, not in the kernels, so that the compiled
#: path imports no Python law class (docs/design.md, "Layers").
COMPILED_LAWS = {
    StandardLaw: (0, K.SLIDE_NONE),
    HydrodynamicLaw: (1, K.SLIDE_NONE),
    SlidingModeLaw: (1, K.SLIDE_SGN),
    CSMALaw: (1, K.SLIDE_SAT),
    GSTALaw: (1, K.SLIDE_GSTA),  # (14) with the generalized super-twisting term
    STALaw: (1, K.SLIDE_GSTA),  # its k3 = 0 case (the gains' k3 row is zero)
}
_LAW_CODES = COMPILED_LAWS  # law class -> (hydrodynamic, switching function)


def sta_records(law, m: int, dt: float, par=None):
    """(sta_w, sta_k, sta_p) of the :class:`~vmsctl.kernels.layout.Params` record: for a
    super-twisting law
    its state's own array (shared, never copied: what the kernel reads is the state the
    simulation loop or the compiled callback advances), its cached gains (3 x m) and the
    switches, refreshed in place; zeros for any other law. With ``par`` given: ``par`` with
    these fields, replaced only when an array changed (the callers rebuild contexts then)."""
    p = np.zeros(4) if par is None else par.sta_p
    if not isinstance(law, GSTALaw):
        return (np.zeros(m), np.zeros((3, m)), p) if par is None else par
    w, k = law.state.value(m), law.kernel_gains(m)
    p[STA_ANTI_WINDUP] = 1.0 if law.state.anti_windup else 0.0
    p[STA_W_MAX] = law.state.z_max
    p[STA_DT] = dt
    p[STA_INERTIA] = 1.0 if law.scale == "inertia" else 0.0
    if par is None:
        return w, k, p
    if par.sta_w is not w or par.sta_k is not k:
        par = par._replace(sta_w=w, sta_k=k)
    return par

_MAIN_FIELDS = ("qpos", "qvel", "xipos", "ximat", "cdof", "cdof_dot", "cvel", "subtree_com",
                "site_xpos", "site_xmat", "geom_xpos", "actuator_moment", "moment_rownnz",
                "moment_rowadr", "moment_colind")
_DSBL_GRAVITY = int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)


def assemble_law_inputs(dec: Decomposition, Jp, Jp_dot, M, C, D, g, v, v_r, vr_dot, s, Kd,
                        Ks) -> LawInputs:
    """:class:`LawInputs` from the hierarchy at a state (``Jp`` = Jbar^+, ``Jp_dot`` its time
    derivative): Gamma = Jbar^+T (C Jbar^+ +
    M Jbar^+_dot) and Delta = Jbar^+T D Jbar^+ of (11), split into block-diagonal and
    off-diagonal parts, and the projected gains K = Jbar Jbar^+ K' Jbar Jbar^+ (Section 3.3)."""
    dims = dec.dims
    Gamma = Jp.T @ (C @ Jp + M @ Jp_dot)
    Gamma_d = block_diagonal(Gamma, dims)
    Delta = Jp.T @ D @ Jp
    Delta_d = block_diagonal(Delta, dims)
    P = dec.proj
    return LawInputs(
        g=g, Jbar=dec.Jbar, Lambda=dec.Lambda,
        Gamma_d=Gamma_d, Gamma_s=Gamma - Gamma_d,
        Delta_d=Delta_d, Delta_nd=Delta - Delta_d,
        v=v, v_r=v_r, vr_dot=vr_dot, s=s,
        K_d=P @ Kd @ P, K_s=P @ Ks @ P,
    )


def _ref_params(ref, n: int):
    """(kind, [x0 (n), a (n), w]) for the references the fused path knows, else None."""
    if type(ref) is Constant and ref.x0.shape == (n,):
        return K.REF_CONST, np.concatenate([ref.x0, np.zeros(n), [0.0]])
    if type(ref) is Sinusoid and ref.x0.shape == (n,):
        return K.REF_SIN, np.concatenate([ref.x0, ref.a, [ref.w]])
    return None


def _last_dof(model: mujoco.MjModel, body: int) -> int:
    """The last dof of ``body``'s chain (as mj_jac walks it); -1 for a body welded to the world."""
    w = int(model.body_weldid[body])
    if w == 0:
        return -1
    return int(model.body_dofadr[w] + model.body_dofnum[w] - 1)


class _FastPath:
    """Static tables and buffers of the fused evaluation of one controller."""

    @classmethod
    def build(cls, ctl: HierarchicalController):
        law, alloc, stack = ctl.law, ctl.allocator, ctl.stack
        if not K.HAVE_NUMBA:
            return None
        model = ctl.model
        tasks, tfp = [], []
        for task, row in zip(stack.tasks, stack._offsets[:-1], strict=True):
            tp = type(task)
            if tp is JointTask:
                rp = _ref_params(task.reference, 1)
                if rp is None:
                    return None
                tasks.append([K.TASK_JOINT, row, task.qadr, task.dof, -1, 0, rp[0]])
                tfp.append(rp[1])
                continue
            if tp is SitePoseTask:
                site, rp = task.pos.site, _ref_params(task.pos.reference, 3)
                ori = task.ori
                kind = K.TASK_POSE
            elif tp is SitePositionTask:
                site, rp, ori, kind = task.site, _ref_params(task.reference, 3), None, K.TASK_POS
            elif tp is SiteOrientationTask:
                site, rp, ori, kind = task.site, (K.REF_CONST, np.zeros(0)), task, K.TASK_ORI
            else:
                return None
            if rp is None:
                return None
            body = int(model.site_bodyid[site])
            tasks.append([kind, row, site, body, _last_dof(model, body),
                          int(model.body_rootid[body]), rp[0]])
            f = [rp[1]]
            if ori is not None:
                f += [ori.quat_d, ori.Rd.reshape(9)]
            tfp.append(np.concatenate(f))
        self = cls()
        self.ctl = ctl
        self.model = model
        self.nv, self.nu, self.m = model.nv, model.nu, stack.m
        self.dims = np.asarray(stack.dims, dtype=np.int64)
        self.offs = np.asarray(stack._offsets[:-1], dtype=np.int64)
        self.tasks = np.asarray(tasks, dtype=np.int64).reshape(-1, 7)
        width = max(len(f) for f in tfp)
        self.tfp = np.zeros((len(tfp), width))
        for i, f in enumerate(tfp):
            self.tfp[i, : len(f)] = f
        # a law the kernels do not have runs in Python on the compiled hierarchy
        self.py_law = type(law) not in _LAW_CODES
        hydro, slide = _LAW_CODES.get(type(law), (0, K.SLIDE_NONE))
        self.fast_alloc = type(alloc) is Allocator and alloc.method == "lsq_clip"
        self.ip = np.array([hydro, slide, int(law.use_vr), 1, int(self.fast_alloc),
                            int(self.py_law)], dtype=np.int64)  # kernels.fused.IP_*
        me = ctl.model_error
        self.fsc = np.array([me.inertia_scale, me.coriolis_scale, ctl.h, ctl.gains.sv_tol,
                             law.eps, 0.0, 0.0, 0.0, 0.0, 0.5], dtype=float)  # 8, 9: rank rule
        self.Kp, self.Kd, self.Ks = ctl.Kp, ctl.Kd, ctl.Ks  # live (block_gain: float, C order)
        bj, damp = ctl.view.bj, ctl.view.damping
        self.bodies = np.array([[b, _last_dof(model, int(b)), model.body_rootid[b]]
                                for b in bj.bodies], dtype=np.int64).reshape(-1, 3)
        self.bfp = np.column_stack([bj.mass, bj.inertia, bj.mass * (1.0 - bj.gravcomp)]
                                   ).reshape(-1, 5).astype(float)
        jt = model.dof_jntid
        jtype = model.jnt_type[jt]
        J_ = mujoco.mjtJoint
        self.dof_parent = model.dof_parentid.astype(np.int64)
        self.dof_quat = ((jtype == J_.mjJNT_BALL) | ((jtype == J_.mjJNT_FREE) & (
            np.arange(model.nv) >= model.jnt_dofadr[jt] + 3))).astype(np.int64)
        self.dof_body = model.dof_bodyid.astype(np.int64)

        def rows(items):
            ii = np.array([[g, b, _last_dof(model, b), model.body_rootid[b]]
                           for g, b, _, _ in items], dtype=np.int64).reshape(-1, 4)
            ff = np.array([[bl, ba] for _, _, bl, ba in items], dtype=float).reshape(-1, 2)
            return ii, ff

        self.geoms, self.gfp = rows([(it.geom, it.body, it.beta_lin, it.beta_ang)
                                     for it in damp.items])
        self.boxes, self.bxfp = rows([(b, b, bl, ba) for b, bl, ba in damp.box_bodies])
        self.actfp = np.vstack([model.actuator_gainprm[:, 0], alloc.lower, alloc.upper,
                                alloc._hi_sat, alloc._lo_sat]).astype(float)
        self.layout = K.fused_layout(self.nv, self.m, self.nu)
        self.size = self.layout["size"][0]
        self.bound = None
        dims = dict(nv=self.nv, m=self.m, nu=self.nu, r=len(self.dims),
                    nmax=int(max(self.dims.max(initial=1), 1)), nb=len(self.bodies),
                    ns=len(self.geoms) + len(self.boxes))
        self.olay, _ = K.layout(K.OUT, **dims)
        self.wlay, wsize = K.layout(K.WORK, **dims)
        self.ws = np.zeros(wsize)  # zeroed: no SVD warm start yet (kernels.decompose)
        # a super-twisting law's held state and gains (zeros for the others; kernels.laws)
        self.sta = slide == K.SLIDE_GSTA
        self.par = K.Params(self.ip, self.fsc, self.dims, self.offs, self.tasks, self.tfp,
                            self.Kp, self.Kd, self.Ks,
                            *sta_records(law, self.m, model.opt.timestep))
        # the joint spring-dampers (kernels.jacobians.joint_passive; empty: none)
        springs = ctl.view.springs
        self.dmp = np.ascontiguousarray(damp.dof_damping, dtype=float)
        self.spi = np.ascontiguousarray(springs.rows, dtype=np.int64)
        self.spf = np.ascontiguousarray(springs.coef, dtype=float)
        self.tab = K.Tables(self.bodies, self.bfp, self.dof_parent, self.dof_quat,
                            self.dof_body, self.geoms, self.gfp, self.boxes, self.bxfp,
                            self.actfp, self.dmp, self.spi, self.spf)
        return self

    def _bind(self, data: mujoco.MjData) -> None:
        self.bound = data
        self.M0 = np.zeros((self.nv, self.nv))
        v = tuple(getattr(data, f) for f in _MAIN_FIELDS)
        self.state = K.State(v[0], v[1], self.M0, *v[2:])  # fixed arrays once bound
        self._out = np.zeros(self.size)
        self._ranks = np.zeros(len(self.dims), dtype=np.int64)
        self._ctx_par = None
        self._law_x = None
        self._gravity = self.model.opt.gravity  # a live view of the model's option

    def prepare(self, data: mujoco.MjData) -> None:
        """Bind ``data`` and copy in what a caller may have changed on the controller since
        the last evaluation (model error, law parameters, gains, gravity)."""
        if data is not self.bound:
            self._bind(data)
        opt = self.model.opt
        ctl = self.ctl
        fsc, ip = self.fsc, self.ip
        # what a caller may change between evaluations
        me, law = ctl.model_error, ctl.law
        fsc[0] = me.inertia_scale
        fsc[1] = me.coriolis_scale
        fsc[2] = ctl.h  # unused by the analytic rates (kept: the slot layout is shared)
        fsc[3] = ctl.gains.sv_tol
        fsc[4] = law.eps
        ip[2] = law.use_vr
        fsc[5:8] = self._gravity
        fsc[8] = RULE_CODES[ctl.gains.rank_rule]  # the rank rule (kernels.weighted) and band
        fsc[9] = ctl.gains.rank_band
        ip[3] = 0 if opt.disableflags & _DSBL_GRAVITY else 1
        par = self.par
        if par.Kp is not ctl.Kp or par.Kd is not ctl.Kd or par.Ks is not ctl.Ks:
            self.par = par._replace(**{k: np.ascontiguousarray(x, dtype=float) for k, x in (
                ("Kp", ctl.Kp), ("Kd", ctl.Kd), ("Ks", ctl.Ks))})
        if self.sta:  # the law's state array and gains (replaced only when changed)
            self.par = sta_records(law, self.m, self.model.opt.timestep, self.par)

    def run(self, data: mujoco.MjData, t: float):
        """The fused kernel at the state in ``data``; (out buffer, ranks, status)."""
        self.prepare(data)
        if self._ctx_par is not self.par:  # (re)built when bound or the gains were replaced
            self._ctx_par = self.par
            self._ctx = K.context({**self.par._asdict(), **self.tab._asdict(),
                                   **self.state._asdict(), "out": self._out,
                                   "ranks": self._ranks, "ws": self.ws, "olay": self.olay,
                                   "wlay": self.wlay}, upto="wlay")
        mujoco.mj_fullM(self.model, data, self.M0)
        status = K.evaluate_context(self._ctx, t)
        out, ranks = self._out.copy(), self._ranks.copy()  # the caller keeps them
        if status == K.ERR_M_NOT_PD:
            raise ValueError("the inertia matrix M is not symmetric positive definite")
        return out, ranks, status

    def view(self, out: np.ndarray, name: str, shape=None) -> np.ndarray:
        o, n = self.layout[name]
        a = out[o : o + n]
        return a if shape is None else a.reshape(shape)

    def evaluate(self, data: mujoco.MjData, t: float) -> ControlOutput:
        out, ranks, status = self.run(data, t)
        if self.py_law:
            return self._evaluate_py_law(out, ranks)
        alloc = None
        if status != K.OK or not self.fast_alloc:
            alloc = self.ctl.allocator(self.view(out, "B", (self.nv, self.nu)),
                                       self.view(out, "tau"))
        return FastOutput(self, out, ranks, alloc)

    def buffer_law_inputs(self, out: np.ndarray) -> LawInputs:
        """:class:`LawInputs` of the last evaluation (``out`` its output; the rest computed by
        the kernels into the workspace, ``kernels.laws.law_inputs``, for a law in Python):
        views, valid until the next evaluation; equal to the reference path's
        (tests/test_user_law_fast.py)."""
        ws, wl = self.ws, self.wlay

        def work(k):
            o, n0, n1 = wl[k]
            return ws[o:o + n0 * n1].reshape(n0, n1)

        return LawInputs(
            g=self.view(out, "g"), Jbar=work(K.W.Jbar), Lambda=work(K.W.Lam),
            Gamma_d=work(K.W.Gamma_d), Gamma_s=work(K.W.Gamma_s), Delta_d=work(K.W.Delta_d),
            Delta_nd=work(K.W.Delta_nd), v=self.view(out, "v"), v_r=self.view(out, "v_r"),
            vr_dot=self.view(out, "vr_dot"), s=self.view(out, "s"), K_d=work(K.W.K_d),
            K_s=work(K.W.K_s))

    def _evaluate_py_law(self, out: np.ndarray, ranks: np.ndarray) -> ControlOutput:
        """A law the kernels do not have: its Python ``torque`` on the compiled hierarchy's
        :class:`LawInputs`, then the compiled allocation (the allocator for other methods)."""
        if self._law_x is None:  # views of the bound buffers (this evaluation's values)
            self._law_x = self.buffer_law_inputs(self._out)
        tau = self.view(out, "tau")
        tau[:] = self.ctl.law.torque(self._law_x)
        alloc = None
        if not self.fast_alloc:
            alloc = self.ctl.allocator(self.view(out, "B", (self.nv, self.nu)), tau)
        elif not K.lsq_clip(self.actfp, out, self.olay, self.ws, self.wlay):
            K.lstsq_clip(self.actfp, out, self.olay)
        return FastOutput(self, out, ranks, alloc)

    def decomposition(self, out: np.ndarray, ranks: np.ndarray) -> Decomposition:
        """The full Decomposition at the evaluated state (its ranks), on demand."""
        nv, m = self.nv, self.m
        return decompose(self.view(out, "J", (m, nv)), self.ctl.stack.dims,
                         self.view(out, "M", (nv, nv)), self.ctl.gains.sv_tol, ranks=ranks,
                         backend="numba", rule=self.ctl.gains.rank_rule,
                         band=self.ctl.gains.rank_band)

    def law_inputs(self, data: mujoco.MjData, t: float):
        out, ranks, _ = self.run(data, t)
        nv, m = self.nv, self.m
        dec = self.decomposition(out, ranks)
        M = self.view(out, "M", (nv, nv))
        C = self.view(out, "C", (nv, nv))
        D = self.view(out, "D", (nv, nv))
        Jp = self.view(out, "Jbar_pinv", (nv, m))
        Jp_dot = self.view(out, "Jp_dot", (nv, m))
        ctl = self.ctl
        ev = StackEvaluation(error=self.view(out, "error"), J=self.view(out, "J", (m, nv)),
                             xd_dot=ctl.stack.evaluate(self.model, data, t).xd_dot)
        x = assemble_law_inputs(dec, Jp, Jp_dot, M, C, D, self.view(out, "g"), self.view(out, "v"),
                                self.view(out, "v_r"), self.view(out, "vr_dot"),
                                self.view(out, "s"), ctl.Kd, ctl.Ks)
        return x, dec, ev


class _OutView:
    """A read-only attribute that is a view of the fused kernel's output buffer (``name`` in
    the layout); ``as_bool`` turns the 0/1 floats of a flag vector into booleans."""

    def __init__(self, name: str, as_bool: bool = False):
        self.name, self.as_bool = name, as_bool

    def __get__(self, obj, objtype=None):
        if obj is None:
            return self
        a = obj._fp.view(obj._out, self.name)
        return a != 0.0 if self.as_bool else a


class _FastAllocation(Allocation):
    """An :class:`Allocation` whose arrays are views of the fused kernel's output."""

    achieved = _OutView("achieved")
    residual = _OutView("residual")
    saturated = _OutView("saturated", as_bool=True)

    def __init__(self, fp: _FastPath, out: np.ndarray):  # noqa: D107 - no dataclass init
        o, n = fp.layout["u"]
        self.u = out[o : o + n]
        self._fp, self._out = fp, out


class FastOutput(ControlOutput):
    """A :class:`ControlOutput` over the fused kernel's output buffer (views made on access;
    the decomposition is computed on first access)."""

    tau = _OutView("tau")
    error = _OutView("error")
    s = _OutView("s")
    v = _OutView("v")
    v_r = _OutView("v_r")

    def __init__(self, fp: _FastPath, out: np.ndarray, ranks: np.ndarray, alloc):
        self._fp, self._out, self._ranks = fp, out, ranks
        self._alloc = alloc
        self._dec = None

    @property
    def allocation(self):
        if self._alloc is None:
            self._alloc = _FastAllocation(self._fp, self._out)
        return self._alloc

    @property
    def ranks(self):
        return self._ranks

    @property
    def decomposition(self):
        if self._dec is None:
            self._dec = self._fp.decomposition(self._out, self._ranks)
        return self._dec
