"""Kinematic task-priority inverse kinematics + a model-based velocity PI loop
(docs/baselines.md).

Chiaverini (1997), Antonelli ("Underwater Robots", 2018, Ch. 7; 2009), Nakamura & Hanafusa
(1986). The kinematic layer (singularity-robust TPIK, orthogonal augmented projectors),
in priority order k = 1..r, zeta_r,0 = 0, N_0 = I:

    x_k_dot* = x_k_dot_d - K_k x~_k
    A_k = J_k N_(k-1)
    zeta_r,k = zeta_r,(k-1) + A_k^# (x_k_dot* - J_k zeta_r,(k-1))
    N_k = N_(k-1) - A_k^+ A_k                 (= I - J_aug,k^+ J_aug,k, orthogonal)

with A^# the damped least-squares inverse sum_i sigma_i / (sigma_i^2 + lambda^2) v_i u_i^T
and variable damping lambda^2 = (1 - (sigma_min/eps)^2) lambda_max^2 when sigma_min < eps
(else 0; ``controller.dls_damping`` = lambda_max, ``controller.dls_eps`` = eps), and A^+ the
plain pseudo-inverse with the hierarchy's cut-off (singular values of A below ``sv_tol`` set
to zero). A_k^# already lies in the range of N_(k-1), so N_(k-1) A_k^# = A_k^#. The projector
uses A^+, not A^#: then J_i N_k = 0 for i <= k (up to the cut directions), which is the
velocity-level priority (a lower task's x_dot* never changes J_i zeta_r of a higher one).

Feed-forward acceleration: the same recursion on accelerations, x_k_ddot* = x_k_ddot_d -
K_k x~_k_dot and zeta_r_dot,k = zeta_r_dot,(k-1) + A_k^# (x_k_ddot* - J_k_dot zeta -
J_k zeta_r_dot,(k-1)); the time derivatives of A_k^# and N_k are neglected (the usual
practice; it keeps the evaluation stateless, which RK4's stages require).

Dynamic layer (Antonelli 2018, Sec. 7.6; Trekel et al. 2025), with the controller's model:

    tau = M_hat zeta_r_dot + C_hat zeta_r + D_lin zeta_r + g
          + k_v M_hat (zeta_r - zeta) + k_i M_hat z,      z_dot = zeta_r - zeta

(gains on M-scaled velocity errors: ``controller.kd`` = k_v in 1/s, ``controller.ki`` = k_i
in 1/s^2; ``controller.kp`` = the kinematic gains K_k in 1/s). z is controller state
(:mod:`vmsctl.control.laws.baselines.state`: held over a step, advanced at the step boundary,
clamped under
saturation). Recorded s = J (zeta - zeta_r), the task-space velocity tracking error, with
v = J zeta and v_r = J zeta_r (task space, as every law's output).

This module is the numpy reference; ``backend=numba`` runs the same law compiled
(:mod:`vmsctl.kernels.taskspace`, ``kernel_code``; z copied into the kernel's workspace when
it advances, ``kernel_state``), equal to 1e-10 in tau (tests/test_baselines.py).
"""

from __future__ import annotations

import numpy as np

from vmsctl.control.laws.baselines.model_law import (
    ModelInputs,
    TaskSpaceLaw,
    TaskSpaceTorque,
    register_task_space_law,
)
from vmsctl.control.laws.baselines.state import IntegralState
from vmsctl.kernels.taskspace import TS_TPIK

__all__ = ["TPIKLaw", "dls_pinv", "tpik_velocity"]


def dls_pinv(A: np.ndarray, lam_max: float, eps: float, tol: float = 0.0):
    """(A^#, A^+): damped (variable damping) and plain (cut at ``tol``) pseudo-inverses."""
    U, S, Vt = np.linalg.svd(A, full_matrices=False)
    smin = S[-1] if S.size else 0.0
    lam2 = (1.0 - (smin / eps) ** 2) * lam_max**2 if smin < eps else 0.0
    keep = S >= tol
    with np.errstate(divide="ignore", invalid="ignore"):
        damped = np.where(S > 0, S / (S * S + lam2), 0.0)
        plain = np.where(keep, 1.0 / np.where(keep, S, 1.0), 0.0)
    Ash = (Vt.T * damped) @ U.T
    Ap = (Vt.T * plain) @ U.T
    return Ash, Ap, int(keep.sum())


def tpik_velocity(J, xdot_star, dims, lam_max, eps, tol, xddot_star=None, Jdot_zeta=None,
                  project=True):
    """(zeta_r, zeta_r_dot or None, ranks) of the recursion above.

    ``project=False`` is the negative control of the priority test (no null-space
    projection: every task is solved against the full J_k)."""
    d = J.shape[1]
    zr = np.zeros(d)
    zrd = np.zeros(d) if xddot_star is not None else None
    N = np.eye(d)
    ranks = np.zeros(len(dims), dtype=int)
    o = 0
    for i, n in enumerate(dims):
        s = slice(o, o + n)
        o += n
        Jk = J[s]
        A = Jk @ N if project else Jk
        Ash, Ap, ranks[i] = dls_pinv(A, lam_max, eps, tol)
        zr = zr + Ash @ (xdot_star[s] - Jk @ zr)
        if zrd is not None:
            zrd = zrd + Ash @ (xddot_star[s] - Jdot_zeta[s] - Jk @ zrd)
        if project:
            N = N - Ap @ A
    return zr, zrd, ranks


@register_task_space_law
class TPIKLaw(TaskSpaceLaw):
    """Singularity-robust TPIK + model-based velocity PI with restoring-force compensation."""

    name = "tpik"
    equation = "TPIK (Chiaverini 1997; Antonelli 2018) + velocity PI"
    stateful = True
    kernel_code = TS_TPIK

    def __init__(self, eps: float = 0.01, use_vr: bool = False):
        super().__init__(eps=eps, use_vr=use_vr)
        self.ki, self.lam_max, self.dls_eps = 0.0, 0.05, 0.1
        self.state = IntegralState()
        self.kernel_state = None  # the compiled kernel's copy of z (set by the controller)

    @property
    def kv(self) -> float:
        """k_v (``controller.kd``, a scalar)."""
        return float(np.ravel(self.kd)[0]) if np.ndim(self.kd) else float(self.kd)

    def kernel_scalars(self) -> tuple[float, float, float, float]:
        return (self.kv, self.ki, self.lam_max, self.dls_eps)

    def configure(self, cc) -> None:
        super().configure(cc)
        self.ki, self.lam_max, self.dls_eps = float(cc.ki), float(cc.dls_damping), \
            float(cc.dls_eps)
        self.state = IntegralState(cc.anti_windup, cc.w_max)

    def bind(self, dims) -> None:
        super().bind(dims)
        self.state.reset()

    def compute(self, x: ModelInputs) -> TaskSpaceTorque:
        Kk = self.Kp  # kinematic gains (per task element)
        xdot_star = x.xd_dot - Kk * x.error
        xddot_star = x.xd_ddot - Kk * x.error_dot
        zr, zrd, ranks = tpik_velocity(x.J, xdot_star, x.dims, self.lam_max, self.dls_eps,
                                       x.sv_tol, xddot_star, x.Jdot_zeta)
        e = zr - x.zeta
        z = self.state.value(len(zr))
        tau = (x.M @ (zrd + self.kv * e + self.ki * z) + x.C @ zr + x.D @ zr + x.g)
        v, v_r = x.J @ x.zeta, x.J @ zr
        return TaskSpaceTorque(tau, v - v_r, v, v_r, ranks, {"zeta_err": e, "zeta_r": zr})

    def advance(self, out, dt: float) -> None:
        """Advance z over one step from the stage-1 output ``out`` (state module's rule); the
        compiled kernel's copy follows (held there over the next step's stages)."""
        extra = getattr(out, "extra", None)
        if extra is not None:  # the reference's output
            e, sat = extra["zeta_err"], bool(np.any(out.allocation.saturated))
        else:  # the fused kernel's buffer (its slots read directly: once per step)
            buf, lay = out._out, out._fp.layout
            (oe, ne), (osat, nsat) = lay["zeta_err"], lay["saturated"]
            e, sat = buf[oe:oe + ne], bool(buf[osat:osat + nsat].any())
        self.state.advance(e, dt, sat)
        if self.kernel_state is not None:
            self.kernel_state[:] = self.state.z
