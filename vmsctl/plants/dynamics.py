"""Model terms of (3b) read from MuJoCo: M, C, g and the linear part of D.

What the controller knows (docs/known-model.md): M (rigid body plus armature), C, the
configuration-dependent g = gravity - buoyancy (``gravcomp``) + the joint springs
(``jnt_stiffness`` about ``qpos_spring``, :class:`JointSprings`), and the linear D = the fluid's
Stokes term + the dofs' damping (``dof_damping``, :class:`LinearDamping`): every linear
joint- and body-level force ``mj_passive`` applies. What it does not know (tendon
spring-dampers, the fluid's nonlinear part, constraint forces, ...) is listed by
:mod:`vmsctl.plants.known_model`.

Everything is in MuJoCo's generalised coordinates (free joint: world-frame linear velocity of
the base origin, body-frame angular velocity; then hinge rates) and works for any
floating-base MJCF with hinge joints. ``data`` must be forwarded at the current state
(positions and velocities: ``xipos``, ``ximat``, ``cdof``, ``cvel`` and ``qM``), which holds
inside MuJoCo's control callback and after ``mj_forward``.

Why a body sum for C: MuJoCo's free-joint angular velocity is a quasi-velocity (not the time
derivative of any coordinate), so half the velocity-Jacobian of ``qfrc_bias`` is not a valid
Coriolis matrix. With the kinetic energy written body by body,

    M = sum_b m_b Jp_b^T Jp_b + Jr_b^T I_b Jr_b (+ armature),

the matrix

    C = sum_b m_b Jp_b^T dJp_b + Jr_b^T I_b dJr_b + Jr_b^T [w_b]x I_b Jr_b

(Jp, Jr at the body's centre of mass, world frame; dJ their time derivatives from
``mj_jacDot``; I_b the world-frame inertia) satisfies Mdot = C + C^T (4b) and C zeta equals
the Coriolis/centrifugal part of ``qfrc_bias``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = [
    "mass_matrix",
    "coriolis_matrix",
    "gravity_vector",
    "linear_damping_matrix",
    "restoring_vector",
    "JointSprings",
    "LinearDamping",
    "ModelTerms",
    "model_terms",
    "BodyJacobians",
]


def mass_matrix(model: mujoco.MjModel, data: mujoco.MjData, out: np.ndarray | None = None):
    """M(q) (nv x nv) of (3b): rigid-body inertia plus armature, from ``mj_fullM``.

    MuJoCo applies no added mass (docs/plants.md), so this is the plant's complete inertia.
    """
    if out is None:
        out = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, out)
    return out


class BodyJacobians:
    """Per-body centre-of-mass Jacobians and their time derivatives, reused by C, g and D.

    Only bodies with positive mass are kept. Arrays are preallocated once per model.
    """

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.bodies = np.array([b for b in range(1, model.nbody) if model.body_mass[b] > 0])
        nb, nv = len(self.bodies), model.nv
        self.jp = np.zeros((nb, 3, nv))
        self.jr = np.zeros((nb, 3, nv))
        self.djp = np.zeros((nb, 3, nv))
        self.djr = np.zeros((nb, 3, nv))
        self.mass = model.body_mass[self.bodies].copy()
        self.inertia = model.body_inertia[self.bodies].copy()  # principal, in the inertia frame
        self.gravcomp = model.body_gravcomp[self.bodies].copy()

    def update(self, data: mujoco.MjData, derivatives: bool = True) -> None:
        m = self.model
        for k, b in enumerate(self.bodies):
            point = data.xipos[b]
            mujoco.mj_jac(m, data, self.jp[k], self.jr[k], point, int(b))
            if derivatives:
                mujoco.mj_jacDot(m, data, self.djp[k], self.djr[k], point, int(b))

    def world_inertia(self, data: mujoco.MjData) -> np.ndarray:
        """(nb, 3, 3) inertia tensors about the COM, world frame: R diag(I) R^T."""
        R = data.ximat[self.bodies].reshape(-1, 3, 3)
        return np.einsum("bij,bj,bkj->bik", R, self.inertia, R)


def _coriolis_from(bj: BodyJacobians, data: mujoco.MjData, qvel: np.ndarray) -> np.ndarray:
    nv = bj.model.nv
    Iw = bj.world_inertia(data)
    w = bj.jr @ qvel  # (nb, 3) body angular velocities, world frame
    # [w]x I_w, batched
    wx = np.zeros((len(w), 3, 3))
    wx[:, 0, 1], wx[:, 0, 2] = -w[:, 2], w[:, 1]
    wx[:, 1, 0], wx[:, 1, 2] = w[:, 2], -w[:, 0]
    wx[:, 2, 0], wx[:, 2, 1] = -w[:, 1], w[:, 0]
    jr = bj.jr.reshape(-1, nv)
    mjp = (bj.mass[:, None, None] * bj.jp).reshape(-1, nv)
    C = mjp.T @ bj.djp.reshape(-1, nv)
    C += jr.T @ (Iw @ bj.djr + (wx @ Iw) @ bj.jr).reshape(-1, nv)
    return C


def coriolis_matrix(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """C(q, zeta) (nv x nv) with Mdot = C + C^T (4b) and C qvel = Coriolis part of qfrc_bias."""
    bj = BodyJacobians(model)
    bj.update(data)
    return _coriolis_from(bj, data, data.qvel)


def _gravity_from(bj: BodyJacobians, model: mujoco.MjModel) -> np.ndarray:
    if model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY:
        return np.zeros(model.nv)
    gvec = model.opt.gravity
    # gravity m g and buoyancy (gravcomp) -gravcomp m g, both at the body COM (as MuJoCo does)
    w = bj.mass * (1.0 - bj.gravcomp)
    return -(w[:, None] * (bj.jp.transpose(0, 2, 1) @ gvec)).sum(axis=0)


def gravity_vector(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """g(xi) of (3b): gravity minus buoyancy as a generalised force, on the left-hand side.

    M zeta_dot + C zeta + D zeta + g = tau + f, so g = -(sum_b m_b Jp_b^T gvec) minus the
    buoyancy MuJoCo applies through ``gravcomp`` (``qfrc_gravcomp``) at each body's COM.
    """
    bj = BodyJacobians(model)
    bj.update(data, derivatives=False)
    return _gravity_from(bj, model)


# ----------------------------------------------------------------------------- springs
_JNT_FREE, _JNT_BALL = int(mujoco.mjtJoint.mjJNT_FREE), int(mujoco.mjtJoint.mjJNT_BALL)


class JointSprings:
    """MuJoCo's joint springs (``mj_passive``'s ``qfrc_spring``) as a term of g(q), left side.

    MuJoCo applies to joint j with ``jnt_stiffness`` k != 0 (linear coefficient; springs are
    off under ``mjDSBL_SPRING``): hinge and slide -k (q - q_spring); ball -k subQuat(q,
    q_spring) (the rotation vector of q_spring^-1 q, body frame); free -k (p - p_spring) on its
    three translational dofs, then the ball term on its rotation. g gets +k (...) (the force
    moved to the left side of (3b)). ``rows`` holds ``[joint type, qposadr, dofadr]`` per
    spring and ``coef`` ``[k, q_spring (7, zero-padded)]``; empty when there are none (then
    :meth:`add_to` changes nothing, bit for bit)."""

    def __init__(self, model: mujoco.MjModel):
        on = not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SPRING
        js = [j for j in range(model.njnt) if on and model.jnt_stiffness[j] != 0]
        self.rows = np.array([[model.jnt_type[j], model.jnt_qposadr[j], model.jnt_dofadr[j]]
                              for j in js], dtype=np.int64).reshape(-1, 3)
        self.coef = np.zeros((len(js), 8))
        for i, j in enumerate(js):
            a = int(model.jnt_qposadr[j])
            n = {_JNT_FREE: 7, _JNT_BALL: 4}.get(int(model.jnt_type[j]), 1)
            self.coef[i, 0] = model.jnt_stiffness[j]
            self.coef[i, 1 : 1 + n] = model.qpos_spring[a : a + n]
        self._dif = np.zeros(3)

    def add_to(self, qpos: np.ndarray, g: np.ndarray) -> None:
        """g += k (q - q_spring) (translations, hinges, slides), k subQuat(q, q_spring)
        (rotations), spring by spring as ``mj_passive`` does."""
        for (jt, pa, da), c in zip(self.rows, self.coef, strict=True):
            k, ref = c[0], c[1:]
            if jt == _JNT_FREE:
                g[da : da + 3] += k * (qpos[pa : pa + 3] - ref[:3])
                pa, da, ref = pa + 3, da + 3, ref[3:]
            if jt in (_JNT_FREE, _JNT_BALL):
                mujoco.mju_subQuat(self._dif, qpos[pa : pa + 4], ref[:4])
                g[da : da + 3] += k * self._dif
            else:
                g[da] += k * (qpos[pa] - ref[0])


def restoring_vector(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The controller's g(q) of (3b): gravity minus buoyancy plus the joint springs
    (:class:`JointSprings`), on the left-hand side."""
    g = gravity_vector(model, data)
    JointSprings(model).add_to(data.qpos, g)
    return g


# ----------------------------------------------------------------------------- damping
def _geom_semiaxes(model: mujoco.MjModel, g: int) -> np.ndarray:
    """Semi-axes of the ellipsoid MuJoCo's fluid model assigns to geom g (mju_geomSemiAxes)."""
    s = model.geom_size[g]
    t = model.geom_type[g]
    G = mujoco.mjtGeom
    if t == G.mjGEOM_SPHERE:
        return np.array([s[0], s[0], s[0]])
    if t == G.mjGEOM_CAPSULE:
        return np.array([s[0], s[0], s[1] + s[0]])
    if t == G.mjGEOM_CYLINDER:
        return np.array([s[0], s[0], s[1]])
    return np.array(s[:3])  # ellipsoid, box


@dataclass
class _DampingGeom:
    geom: int
    body: int
    beta_lin: float
    beta_ang: float


class LinearDamping:
    """The linear damping the controller knows, as a matrix D (nv x nv): the linear (Stokes)
    part of MuJoCo's fluid forces plus the dofs' own damping.

    Joint damping (``dof_damping``; ``mj_passive``'s ``qfrc_damper = -dof_damping * qvel``,
    every dof, the free joint's included, off under ``mjDSBL_DAMPER``) is the diagonal
    ``dof_damping`` (kept empty when all zero, so that a plant without it gets D bit for bit
    as before).

    Ellipsoid model (geoms with ``fluidshape="ellipsoid"``): force -6 pi mu r_D v at the geom
    centre and torque -8 pi mu r_D^3 w, r_D the mean semi-axis. Bodies without such geoms get
    MuJoCo's inertia-box model, whose linear terms are -3 pi mu d_eq v at the COM and
    -pi mu d_eq^3 w, d_eq the mean box side. Velocities are relative to the fluid
    (``opt.wind``); D here multiplies the absolute velocity, as the paper's D does.
    """

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        mu = float(model.opt.viscosity)
        self.items: list[_DampingGeom] = []
        self.box_bodies: list[tuple[int, float, float]] = []
        self._jp = np.zeros((3, model.nv))
        self._jr = np.zeros((3, model.nv))
        damper_on = not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_DAMPER
        self.dof_damping = (model.dof_damping.copy() if damper_on and model.dof_damping.any()
                            else np.zeros(0))
        if mu <= 0:
            return
        ellipsoid_bodies = set()
        for g in range(model.ngeom):
            if model.body_mass[model.geom_bodyid[g]] < mujoco.mjMINVAL:
                continue  # MuJoCo's mj_fluid skips massless bodies entirely
            if model.geom_fluid[g, 0] > 0:  # fluid ellipsoid enabled on this geom
                rD = float(np.mean(_geom_semiaxes(model, g)))
                b = int(model.geom_bodyid[g])
                ellipsoid_bodies.add(b)
                self.items.append(
                    _DampingGeom(g, b, 6 * math.pi * mu * rD, 8 * math.pi * mu * rD**3)
                )
        for b in range(1, model.nbody):
            if b in ellipsoid_bodies or model.body_mass[b] < mujoco.mjMINVAL:
                continue
            I = model.body_inertia[b]
            mass = model.body_mass[b]
            box = np.sqrt(np.maximum(6.0 * (np.array([I[1] + I[2] - I[0], I[0] + I[2] - I[1],
                                                       I[0] + I[1] - I[2]])) / mass, 0.0))
            d_eq = float(np.mean(box))
            self.box_bodies.append((b, 3 * math.pi * mu * d_eq, math.pi * mu * d_eq**3))

    def matrix(self, data: mujoco.MjData, bj: BodyJacobians | None = None) -> np.ndarray:
        """D_lin(q). With ``bj`` (already updated at this state) no MuJoCo Jacobian call is
        made: a geom-centre Jacobian is Jp_com - [p_geom - p_com]x Jr of its body."""
        m = self.model
        D = np.zeros((m.nv, m.nv))
        if bj is not None and self._batch_ready(bj):
            k = self._bj_index
            r = data.geom_xpos[self._geoms] - data.xipos[self._gbodies]  # (ng, 3)
            jr = bj.jr[k]
            # [r]x jr, row by row (np.cross is slow on small batches)
            rx = r[:, :, None]
            jp = bj.jp[k].copy()
            jp[:, 0] -= rx[:, 1] * jr[:, 2] - rx[:, 2] * jr[:, 1]
            jp[:, 1] -= rx[:, 2] * jr[:, 0] - rx[:, 0] * jr[:, 2]
            jp[:, 2] -= rx[:, 0] * jr[:, 1] - rx[:, 1] * jr[:, 0]
            sl = np.sqrt(self._bl)[:, None, None] * jp
            sa = np.sqrt(self._ba)[:, None, None] * jr
            nv = m.nv
            D += sl.reshape(-1, nv).T @ sl.reshape(-1, nv)
            D += sa.reshape(-1, nv).T @ sa.reshape(-1, nv)
        else:
            jp, jr = self._jp, self._jr
            for it in self.items:
                mujoco.mj_jacGeom(m, data, jp, jr, it.geom)
                D += it.beta_lin * (jp.T @ jp) + it.beta_ang * (jr.T @ jr)
        for b, bl, ba in self.box_bodies:
            jp, jr = self._jp, self._jr
            mujoco.mj_jac(m, data, jp, jr, data.xipos[b], b)
            D += bl * (jp.T @ jp) + ba * (jr.T @ jr)
        if len(self.dof_damping):
            D[np.diag_indices(m.nv)] += self.dof_damping
        return D

    def _batch_ready(self, bj: BodyJacobians) -> bool:
        if getattr(self, "_bj_bodies", None) is not bj.bodies:
            pos = {int(b): i for i, b in enumerate(bj.bodies)}
            self._geoms = np.array([it.geom for it in self.items], dtype=int)
            self._gbodies = np.array([it.body for it in self.items], dtype=int)
            self._bl = np.array([it.beta_lin for it in self.items])
            self._ba = np.array([it.beta_ang for it in self.items])
            ok = all(int(b) in pos for b in self._gbodies)
            self._bj_index = np.array([pos.get(int(b), 0) for b in self._gbodies], dtype=int)
            self._batch_ok = ok and len(self.items) > 0
            self._bj_bodies = bj.bodies
        return self._batch_ok


def linear_damping_matrix(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """D_lin(q) (nv x nv): the linear damping the paper's controller knows (Section 6), the
    fluid's Stokes term plus ``dof_damping``."""
    return LinearDamping(model).matrix(data)


# ----------------------------------------------------------------------------- all at once
@dataclass
class ModelTerms:
    """M, C, g, D at one state, in MuJoCo's generalised coordinates."""

    M: np.ndarray
    C: np.ndarray
    g: np.ndarray
    D: np.ndarray


class ModelView:
    """Computes :class:`ModelTerms` with preallocated buffers (the controller's hot path)."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.bj = BodyJacobians(model)
        self.damping = LinearDamping(model)
        self.springs = JointSprings(model)
        self._M = np.zeros((model.nv, model.nv))

    def mass(self, data: mujoco.MjData) -> np.ndarray:
        mujoco.mj_fullM(self.model, data, self._M)
        return self._M.copy()

    def terms(self, data: mujoco.MjData) -> ModelTerms:
        self.bj.update(data)
        g = _gravity_from(self.bj, self.model)
        if len(self.springs.rows):
            self.springs.add_to(data.qpos, g)
        return ModelTerms(
            M=self.mass(data),
            C=_coriolis_from(self.bj, data, data.qvel),
            g=g,
            D=self.damping.matrix(data, self.bj),
        )


def model_terms(model: mujoco.MjModel, data: mujoco.MjData) -> ModelTerms:
    """M, C, g (with the joint springs) and D_lin (with ``dof_damping``) at the current
    (forwarded) state."""
    return ModelView(model).terms(data)
