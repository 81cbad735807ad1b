"""The task-space baselines compiled: prioritized OSC (augmented and successive projector)
and TPIK with its velocity PI (:mod:`vmsctl.control.laws.baselines.osc`,
:mod:`vmsctl.control.laws.baselines.tpik`,
docs/baselines.md), one branch of the fused evaluation after the model terms and the task
stack (no hierarchy and no rates: these laws do not use them).

The law and its parameters are inputs in the workspace, written by
:class:`vmsctl.control.laws.baselines.controller.TaskSpaceController` (slots of
:data:`~.layout.WORK`):
``tsp = [code, k_v, k_i, lambda_max, dls_eps, 0, 0, 0]`` (code :data:`TS_OSC`,
:data:`TS_OSC_SUCCESSIVE`, :data:`TS_TPIK`; 0: not a task-space law), ``tkp`` / ``tkd`` the
per-element gains (OSC: K_P, K_D; TPIK: the kinematic gains in tkp) and ``tz`` TPIK's held
integral state z (advanced by the simulation loop at step boundaries,
:mod:`vmsctl.control.laws.baselines.state`). Outputs: tau, s, v, v_r, the ranks, and ``ts_acc``
(OSC: a;
TPIK: zeta_r_dot), ``zeta_r``, ``zeta_err`` (TPIK) in the output buffer.

Same mathematics as the numpy reference (``backend=numpy``; held equal to 1e-10 by
tests/test_baselines.py); the order of operations differs:

- OSC works in y-coordinates of M_hat = L L^T: JL = J L^{-T}, a = L^{-T} b, and
  Jbar(J_k N_{k-1}) = L^{-T} (JL_k Ptil)^+ with Ptil the orthogonal projector (augmented), or
  L^{-T} Nt (JL_k)^+ with Nt = prod (I - V_k V_k^T) (successive); V_k, S_k from the
  Gram-matrix Jacobi SVD of the block (:func:`~.linalg.gram_svd`, cold start), cut at sv_tol.
- TPIK's damped inverse as A^# = A^T U diag(1 / (S^2 + lambda^2)) U^T (= V diag(S / (S^2 +
  lambda^2)) U^T), which needs no accurate small singular vector; the projector
  N -= V_k V_k^T over the retained (S >= sv_tol) directions (= N - A^+ A).
- Augmented OSC and TPIK skip the tasks below once d directions are retained (the projector
  is 0: rank 0, no contribution; the reference gets the same from an SVD of a zero block).
"""

from __future__ import annotations

import numpy as np

from .jit import jit
from .layout import O, W, view1, view2
from .linalg import chol, gram_svd, inv_lower_T, matvec, retained

__all__ = ["TS_NONE", "TS_OSC", "TS_OSC_SUCCESSIVE", "TS_TPIK", "task_space_law"]

TS_NONE, TS_OSC, TS_OSC_SUCCESSIVE, TS_TPIK = 0, 1, 2, 3


@jit
def _common(st, out, ol, ws, wl):
    """x~_dot = J zeta - x_d_dot (s), v = J zeta, v_r = x_d_dot, and dJ/dt zeta (tjz)."""
    J, Jd = view2(out, ol, O.J), view2(ws, wl, W.Jd)
    xd = view1(ws, wl, W.xd)
    v, s_, vr = view1(out, ol, O.v), view1(out, ol, O.s), view1(out, ol, O.v_r)
    jz = view1(ws, wl, W.tjz)
    zeta = st.qvel
    m = J.shape[0]
    matvec(J, zeta, v)
    matvec(Jd, zeta, jz)
    for a in range(m):
        vr[a] = xd[a]
        s_[a] = v[a] - xd[a]


@jit
def _osc(successive, par, rk, out, ol, ws, wl):
    """a_K of the prioritized OSC recursion (osc.py's docstring) into ts_acc; False if M_hat
    is not positive definite."""
    dims, offs, tol = par.dims, par.offs, par.fsc[3]
    Mh, J = view2(out, ol, O.M), view2(out, ol, O.J)
    err, ed = view1(out, ol, O.error), view1(out, ol, O.s)
    xdd, jz = view1(ws, wl, W.xdd), view1(ws, wl, W.tjz)
    kp, kd = view1(ws, wl, W.tkp), view1(ws, wl, W.tkd)
    L, LiT, JL, N = view2(ws, wl, W.tL), view2(ws, wl, W.tLi), view2(ws, wl, W.tJL), \
        view2(ws, wl, W.tN)
    A, U, Vt = view2(ws, wl, W.tA), view2(ws, wl, W.tU), view2(ws, wl, W.tVt)
    G, T, Ucp = view2(ws, wl, W.tG), view2(ws, wl, W.tT), view2(ws, wl, W.tUc)
    S, nrm, r_ = view1(ws, wl, W.tS), view1(ws, wl, W.tn), view1(ws, wl, W.tr)
    b, q, NV = view1(ws, wl, W.tb), view1(ws, wl, W.tq), view2(ws, wl, W.tNV)
    a_ = view1(out, ol, O.ts_acc)
    m, d = J.shape
    if not chol(Mh, L):
        return False
    inv_lower_T(L, LiT)
    np.dot(J, LiT, JL)
    order = np.empty(A.shape[0], dtype=np.int64)
    for c in range(d):
        b[c] = 0.0
        for e in range(d):
            N[c, e] = 0.0
        N[c, c] = 1.0
    removed = 0  # directions taken by the tasks above (augmented: Ptil = 0 once d)
    for i in range(dims.shape[0]):
        n, o = dims[i], offs[i]
        if not successive and removed >= d:  # Jbar_i = 0: rank 0 (as decompose_with_rates)
            rk[i] = 0
            continue
        if successive:  # A = JL_k
            for e in range(n):
                for c in range(d):
                    A[e, c] = JL[o + e, c]
        else:  # A = JL_k Ptil
            np.dot(JL[o:o + n], N, A[:n])
        gram_svd(A, n, d, U, S, Vt, G, nrm, Ucp, order, False, T)
        k = retained(S, n, tol, False, 0)
        rk[i] = k
        removed += k
        if k == 0:
            continue
        # r = x_ddot*_k - dJ_k/dt zeta - JL_k b, then q = V_k S_k^-1 U_k^T r (= A^+ r)
        for e in range(n):
            sacc = 0.0
            for c in range(d):
                sacc += JL[o + e, c] * b[c]
            r_[e] = (xdd[o + e] - kd[o + e] * ed[o + e] - kp[o + e] * err[o + e]
                     - jz[o + e] - sacc)
        for c in range(d):
            q[c] = 0.0
        for j in range(k):
            sacc = 0.0
            for e in range(n):
                sacc += U[e, j] * r_[e]
            sacc /= S[j]
            for c in range(d):
                q[c] += Vt[j, c] * sacc
        if successive:  # b += Nt q, Nt -= (Nt V_k) V_k^T
            for c in range(d):
                sacc = 0.0
                for e in range(d):
                    sacc += N[c, e] * q[e]
                b[c] += sacc
            for c in range(d):
                for j in range(k):
                    sacc = 0.0
                    for e in range(d):
                        sacc += N[c, e] * Vt[j, e]
                    NV[c, j] = sacc
            for c in range(d):
                for e in range(d):
                    sacc = 0.0
                    for j in range(k):
                        sacc += NV[c, j] * Vt[j, e]
                    N[c, e] -= sacc
        else:  # b += q, Ptil -= V_k V_k^T
            for c in range(d):
                b[c] += q[c]
            for c in range(d):
                for e in range(d):
                    sacc = 0.0
                    for j in range(k):
                        sacc += Vt[j, c] * Vt[j, e]
                    N[c, e] -= sacc
    matvec(LiT, b, a_)
    return True


@jit
def _dls_apply(A, n, d, U, S, lam2, rhs, x):
    """x += A^T U diag(1 / (S^2 + lam2)) U^T rhs (= A^# rhs, the damped inverse)."""
    for j in range(n):
        den = S[j] * S[j] + lam2
        if den == 0.0:
            continue
        sacc = 0.0
        for e in range(n):
            sacc += U[e, j] * rhs[e]
        sacc /= den
        for e in range(n):
            w = U[e, j] * sacc
            for c in range(d):
                x[c] += A[e, c] * w


@jit
def _tpik(par, rk, out, ol, ws, wl):
    """zeta_r (zeta_r), zeta_r_dot (ts_acc) of the TPIK recursion (tpik.py's docstring)."""
    dims, offs, tol = par.dims, par.offs, par.fsc[3]
    J = view2(out, ol, O.J)
    err, ed = view1(out, ol, O.error), view1(out, ol, O.s)
    xd, xdd, jz = view1(ws, wl, W.xd), view1(ws, wl, W.xdd), view1(ws, wl, W.tjz)
    kk, tsp = view1(ws, wl, W.tkp), view1(ws, wl, W.tsp)
    lam_max, eps = tsp[3], tsp[4]
    N, A, U, Vt = view2(ws, wl, W.tN), view2(ws, wl, W.tA), view2(ws, wl, W.tU), \
        view2(ws, wl, W.tVt)
    G, T, Ucp = view2(ws, wl, W.tG), view2(ws, wl, W.tT), view2(ws, wl, W.tUc)
    S, nrm, r_, rd = view1(ws, wl, W.tS), view1(ws, wl, W.tn), view1(ws, wl, W.tr), \
        view1(ws, wl, W.trd)
    zr, zrd = view1(out, ol, O.zeta_r), view1(out, ol, O.ts_acc)
    m, d = J.shape
    order = np.empty(A.shape[0], dtype=np.int64)
    for c in range(d):
        zr[c] = 0.0
        zrd[c] = 0.0
        for e in range(d):
            N[c, e] = 0.0
        N[c, c] = 1.0
    removed = 0  # directions retained by the tasks above: N = 0 once d, then A_k = 0
    for i in range(dims.shape[0]):
        n, o = dims[i], offs[i]
        if removed >= d:
            rk[i] = 0
            continue
        np.dot(J[o:o + n], N, A[:n])  # A = J_k N_(k-1)
        gram_svd(A, n, d, U, S, Vt, G, nrm, Ucp, order, False, T)
        smin = S[n - 1]
        lam2 = (1.0 - (smin / eps) ** 2) * lam_max * lam_max if smin < eps else 0.0
        for e in range(n):  # x_dot* - J_k zeta_r and x_ddot* - dJ_k/dt zeta - J_k zeta_r_dot
            s1 = 0.0
            s2 = 0.0
            for c in range(d):
                s1 += J[o + e, c] * zr[c]
                s2 += J[o + e, c] * zrd[c]
            r_[e] = xd[o + e] - kk[o + e] * err[o + e] - s1
            rd[e] = xdd[o + e] - kk[o + e] * ed[o + e] - jz[o + e] - s2
        _dls_apply(A, n, d, U, S, lam2, r_, zr)
        _dls_apply(A, n, d, U, S, lam2, rd, zrd)
        k = retained(S, n, tol, False, 0)
        rk[i] = k
        removed += k
        for c in range(d):  # N -= V_k V_k^T (= N - A^+ A)
            for e in range(d):
                sacc = 0.0
                for j in range(k):
                    sacc += Vt[j, c] * Vt[j, e]
                N[c, e] -= sacc


@jit
def task_space_law(par, st, rk, out, ol, ws, wl):
    """tau of the task-space law coded in ws's tsp[0] into the output buffer (and s, v, v_r,
    ranks); False if M_hat is not positive definite."""
    tsp = view1(ws, wl, W.tsp)
    code = int(tsp[0])
    Mh, Ch, D = view2(out, ol, O.M), view2(out, ol, O.C), view2(out, ol, O.D)
    g, tau = view1(out, ol, O.g), view1(out, ol, O.tau)
    acc, w = view1(out, ol, O.ts_acc), view1(ws, wl, W.tw)
    zeta = st.qvel
    d = zeta.shape[0]
    _common(st, out, ol, ws, wl)
    if code == TS_TPIK:
        _tpik(par, rk, out, ol, ws, wl)
        # tau = M_hat (zr_dot + k_v e + k_i z) + (C_hat + D) zr + g, e = zr - zeta
        zr, e_, z = view1(out, ol, O.zeta_r), view1(out, ol, O.zeta_err), view1(ws, wl, W.tz)
        kv, ki = tsp[1], tsp[2]
        for c in range(d):
            e_[c] = zr[c] - zeta[c]
            w[c] = acc[c] + kv * e_[c] + ki * z[c]
        vel = zr
        J, s_, vr = view2(out, ol, O.J), view1(out, ol, O.s), view1(out, ol, O.v_r)
        matvec(J, zr, vr)  # recorded: v_r = J zr, s = J (zeta - zr)
        v = view1(out, ol, O.v)
        for a in range(J.shape[0]):
            s_[a] = v[a] - vr[a]
    else:
        if not _osc(code == TS_OSC_SUCCESSIVE, par, rk, out, ol, ws, wl):
            return False
        for c in range(d):
            w[c] = acc[c]
        vel = zeta
    # tau = M_hat w + C_hat vel + D vel + g
    for a in range(d):
        sacc = 0.0
        for c in range(d):
            sacc += Mh[a, c] * w[c]
        sacc2 = 0.0
        for c in range(d):
            sacc2 += Ch[a, c] * vel[c]
        sacc3 = 0.0
        for c in range(d):
            sacc3 += D[a, c] * vel[c]
        tau[a] = sacc + sacc2 + sacc3 + g[a]
    return True
