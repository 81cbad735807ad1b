"""Prioritized operational-space control, inverse-dynamics form (docs/baselines.md).

Khatib (1987); Sentis & Khatib (2005); Dietrich, Ott & Albu-Schaeffer (IJRR 2015). Per task k
(priority order), with the controller's model M_hat and task-space PD feedback,

    x_k_ddot* = x_k_ddot_d - K_D,k x~_k_dot - K_P,k x~_k
    Jbar(A) = M^-1 A^T (A M^-1 A^T)^+            (dynamically consistent inverse, A^+_{I,M})

**augmented** (``osc``, strict priority): a_0 = 0, N_0 = I,

    a_k = a_(k-1) + Jbar(J_k N_(k-1)) (x_k_ddot* - J_k_dot zeta - J_k a_(k-1))
    N_k = N_(k-1) - Jbar(J_k N_(k-1)) J_k N_(k-1)  (= I - Jbar(J_aug,k) J_aug,k)

These Jbar(J_k N_(k-1)) are exactly the hierarchy's Jbar_k^+ of Definition 1 (P_k = N_k), so
:func:`vmsctl.control.hierarchy.decompose` computes them, with the same SVD cut-off (``sv_tol``,
singular values of J_k N_(k-1) M^-1/2 below it set to zero; the cut directions stay in N_k
and pass to lower tasks). **successive** (``osc_successive``, the ablation of Dietrich et
al. 2015, Sec. 3): each task's own Jbar(J_k) and the product of the single-task projectors,

    a_k = a_(k-1) + N^s_(k-1) Jbar(J_k) (x_k_ddot* - J_k_dot zeta - J_k a_(k-1)),
    N^s_k = (I - Jbar(J_1) J_1) ... (I - Jbar(J_k) J_k)

(the acceleration-level form of their torque projector (I - J_1^T Jbar_1^T)...). It protects
the top task (J_1 N^s = 0) but in general not the others: J_2 N^s_2 != 0 when J_1 and J_2
are not M-orthogonal, so task 3's command moves task 2's acceleration.

Then tau = M_hat a_K + C_hat zeta + D_lin zeta + g (same model error as the paper's laws:
40 % in M and C, only the linear part of D known). Recorded s = x~_dot (task velocity error).

This module is the numpy reference; ``backend=numba`` runs the same recursion compiled
(:mod:`vmsctl.kernels.taskspace`, ``kernel_code``), equal to 1e-10 (tests/test_baselines.py).
"""

from __future__ import annotations

import numpy as np

from vmsctl.control.hierarchy import decompose, weighted_pinv
from vmsctl.control.laws.baselines.model_law import (
    ModelInputs,
    TaskSpaceLaw,
    TaskSpaceTorque,
    register_task_space_law,
)
from vmsctl.kernels.taskspace import TS_OSC, TS_OSC_SUCCESSIVE

__all__ = ["OSCLaw", "OSCSuccessiveLaw", "osc_acceleration"]


def osc_acceleration(J, Jdot_zeta, xdd_star, dims, M, tol=0.01, projector="augmented",
                     backend="numpy"):
    """(a_K, ranks): the prioritized joint acceleration of the recursion above."""
    d = J.shape[1]
    a = np.zeros(d)
    rhs0 = xdd_star - Jdot_zeta
    sl, o = [], 0
    for n in dims:
        sl.append(slice(o, o + n))
        o += n
    if projector == "augmented":
        dec = decompose(J, dims, M, tol, backend=backend)
        Jp = dec.Jbar_pinv
        for s, r in zip(sl, dec.ranks, strict=True):
            if r:
                a = a + Jp[:, s] @ (rhs0[s] - J[s] @ a)
        return a, dec.ranks
    if projector != "successive":
        raise ValueError(f"projector={projector!r}: expected 'augmented' or 'successive'")
    N = np.eye(d)
    ranks = np.zeros(len(dims), dtype=int)
    for i, s in enumerate(sl):
        Jk = J[s]
        Jbk = weighted_pinv(Jk, M, tol)
        ranks[i] = np.linalg.matrix_rank(Jk @ Jbk, tol=0.5) if Jbk.size else 0
        a = a + N @ (Jbk @ (rhs0[s] - Jk @ a))
        N = N @ (np.eye(d) - Jbk @ Jk)
    return a, ranks


@register_task_space_law
class OSCLaw(TaskSpaceLaw):
    """Prioritized OSC with the augmented projector (strict priority)."""

    name = "osc"
    equation = "OSC (Khatib 1987; Dietrich et al. 2015), augmented"
    projector = "augmented"
    backend = "numpy"
    kernel_code = TS_OSC

    def commanded_acceleration(self, x: ModelInputs) -> np.ndarray:
        """x_ddot* = x_d_ddot - K_D x~_dot - K_P x~."""
        return x.xd_ddot - self.Kd * x.error_dot - self.Kp * x.error

    def compute(self, x: ModelInputs) -> TaskSpaceTorque:
        a, ranks = osc_acceleration(x.J, x.Jdot_zeta, self.commanded_acceleration(x), x.dims,
                                    x.M, x.sv_tol, self.projector, self.backend)
        tau = x.M @ a + x.C @ x.zeta + x.D @ x.zeta + x.g
        v = x.J @ x.zeta
        return TaskSpaceTorque(tau, v - x.xd_dot, v, x.xd_dot, ranks, {"a": a})


@register_task_space_law
class OSCSuccessiveLaw(OSCLaw):
    """Prioritized OSC with the successive projector (the ablation; no strict priority)."""

    name = "osc_successive"
    equation = "OSC (Dietrich et al. 2015), successive"
    projector = "successive"
    kernel_code = TS_OSC_SUCCESSIVE
