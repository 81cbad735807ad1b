"""The laws' task force and torque, (12)-(16) in one form (as :class:`vmsctl.laws.HierarchicalLaw`):

    F = Lambda vr_dot + (Gamma_d + a Delta_d) v_r + (Gamma_s + a Delta_nd) v_x - K_d s - K_s phi(s)
    tau = g + Jbar^T F

with a = 1 for the hydrodynamic laws, v_x = v (or v_r with ``use_vr``). Gamma and Delta are
never formed: with H = Jbar^+T (K Jbar^+ + M Jbar^+_dot), K = C (+ D), the velocity terms are
H_d (v_r - v_x) + H v_x (matrix-vector products only); Jbar = Jtr L^T is applied as
Jtr (L^T zeta) and L (Jtr^T F).

A compiled law is a row of :data:`COMPILED_LAWS` (the law class -> whether it compensates
damping, which switching function phi it uses); a new switching function is one more code and
one more branch of :func:`switching` (see the package README).
"""

from __future__ import annotations

import numpy as np

from ..laws import CSMALaw, HydrodynamicLaw, SlidingModeLaw, StandardLaw
from .jit import jit
from .layout import O, W, view1, view2
from .linalg import matvec

__all__ = ["SLIDE_NONE", "SLIDE_SGN", "SLIDE_SAT", "COMPILED_LAWS", "switching", "velocities",
           "task_force", "torque", "law_inputs"]

# switching functions phi of the sliding term
SLIDE_NONE, SLIDE_SGN, SLIDE_SAT = 0, 1, 2

#: law class -> (hydrodynamic: 0/1, switching function code); laws not listed run in Python
#: on the compiled hierarchy (controller._FastPath, ``law_in_python``)
COMPILED_LAWS = {
    StandardLaw: (0, SLIDE_NONE),
    HydrodynamicLaw: (1, SLIDE_NONE),
    SlidingModeLaw: (1, SLIDE_SGN),
    CSMALaw: (1, SLIDE_SAT),
}


@jit
def switching(code, x, eps):
    """phi(x) of the sliding term, element-wise: sgn (14) or sat_eps (15)."""
    if code == SLIDE_SGN:
        return 1.0 if x > 0 else (-1.0 if x < 0 else x)
    y = x / eps
    return 1.0 if y > 1.0 else (-1.0 if y < -1.0 else y)


@jit
def velocities(qvel, out, ol, ws, wl):
    """v = Jbar zeta = Jtr (L^T zeta) and s = v - v_r into the output buffer."""
    L, Jtr, ly = view2(ws, wl, W.L), view2(ws, wl, W.Jtr), view1(ws, wl, W.ly)
    v, s_, vr = view1(out, ol, O.v), view1(out, ol, O.s), view1(out, ol, O.v_r)
    nv = qvel.shape[0]
    m = v.shape[0]
    for a in range(nv):
        sacc = 0.0
        for k in range(a, nv):
            sacc += L[k, a] * qvel[k]
        ly[a] = sacc
    for a in range(m):
        sacc = 0.0
        for c in range(nv):
            sacc += Jtr[a, c] * ly[c]
        v[a] = sacc
        s_[a] = v[a] - vr[a]


@jit
def task_force(par, rk, out, ol, ws, wl):
    """F of the law coded in ``par.ip`` ([hydro, slide, use_vr, ...]) into ws's F."""
    hydro, slide, use_vr = par.ip[0], par.ip[1], par.ip[2]
    eps = par.fsc[4]
    dims, offs, Kd, Ks = par.dims, par.offs, par.Kd, par.Ks
    Mh, Ch, D = view2(out, ol, O.M), view2(out, ol, O.C), view2(out, ol, O.D)
    Jp, Jpd = view2(out, ol, O.Jbar_pinv), view2(out, ol, O.Jp_dot)
    v, s_ = view1(out, ol, O.v), view1(out, ol, O.s)
    vr, vrdot = view1(out, ol, O.v_r), view1(out, ol, O.vr_dot)
    Lam, proj = view2(ws, wl, W.Lam), view2(ws, wl, W.proj)
    K, KJ, KJt = view2(ws, wl, W.K), view2(ws, wl, W.KJ), view2(ws, wl, W.KJt)
    F, X1, Xi = view1(ws, wl, W.F), view1(ws, wl, W.X1), view1(ws, wl, W.Xi)
    ps, kds, phi = view1(ws, wl, W.ps), view1(ws, wl, W.kds), view1(ws, wl, W.phi)
    pphi, kss = view1(ws, wl, W.pphi), view1(ws, wl, W.kss)
    nv, m = Jp.shape
    r = dims.shape[0]
    for a in range(nv):
        for c in range(nv):
            K[a, c] = Ch[a, c]
    if hydro:
        for a in range(nv):
            for c in range(nv):
                K[a, c] += D[a, c]
    vx = vr if use_vr else v
    # H = Jbar^+T KJ with KJ = K Jbar^+ + M Jbar^+_dot (nv x m, two BLAS products)
    np.dot(K, Jp, KJ)
    np.dot(Mh, Jpd, KJt)
    for a in range(nv):
        for c in range(m):
            KJ[a, c] += KJt[a, c]
    # H v_x
    matvec(KJ, vx, X1)
    for a in range(m):
        sacc = 0.0
        for c in range(nv):
            sacc += Jp[c, a] * X1[c]
        F[a] = sacc
    # + H_d (v_r - v_x), block by block
    if not use_vr:
        for i in range(r):
            if rk[i] == 0:
                continue
            o, n = offs[i], dims[i]
            for c in range(nv):
                sa = 0.0
                for b in range(n):
                    sa += KJ[c, o + b] * (vr[o + b] - vx[o + b])
                Xi[c] = sa
            for a in range(n):
                sacc = 0.0
                for c in range(nv):
                    sacc += Jp[c, o + a] * Xi[c]
                F[o + a] += sacc
    # + Lambda vr_dot - K_d s - K_s phi(s), K_x = P K'_x P
    for i in range(r):
        o, n = offs[i], dims[i]
        for a in range(n):
            s1 = 0.0
            s2 = 0.0
            for b in range(n):
                s1 += Lam[o + a, o + b] * vrdot[o + b]
                s2 += proj[o + a, o + b] * s_[o + b]
            F[o + a] += s1
            ps[o + a] = s2
    matvec(Kd, ps, kds)
    if slide != SLIDE_NONE:
        for a in range(m):
            phi[a] = switching(slide, s_[a], eps)
        for i in range(r):
            o, n = offs[i], dims[i]
            for a in range(n):
                s1 = 0.0
                for b in range(n):
                    s1 += proj[o + a, o + b] * phi[o + b]
                pphi[o + a] = s1
        matvec(Ks, pphi, kss)
        for a in range(m):
            kds[a] += kss[a]
    for i in range(r):
        o, n = offs[i], dims[i]
        for a in range(n):
            s1 = 0.0
            for b in range(n):
                s1 += proj[o + a, o + b] * kds[o + b]
            F[o + a] -= s1


@jit
def torque(out, ol, ws, wl):
    """tau = g + Jbar^T F = g + L (Jtr^T F) into the output buffer."""
    L, Jtr = view2(ws, wl, W.L), view2(ws, wl, W.Jtr)
    F, jf = view1(ws, wl, W.F), view1(ws, wl, W.jf)
    g, tau = view1(out, ol, O.g), view1(out, ol, O.tau)
    m, nv = Jtr.shape
    for c in range(nv):
        jf[c] = 0.0
    for a in range(m):
        fa = F[a]
        if fa != 0.0:
            for c in range(nv):
                jf[c] += Jtr[a, c] * fa
    for a in range(nv):
        sacc = g[a]
        for k in range(a + 1):
            sacc += L[a, k] * jf[k]
        tau[a] = sacc


@jit
def _split_blocks(X, Xd, dims, offs):
    """X -> (Xd, X): the block-diagonal part of X (task blocks) into Xd, removed from X."""
    m = X.shape[0]
    for a in range(m):
        for c in range(m):
            Xd[a, c] = 0.0
    for i in range(dims.shape[0]):
        o, n = offs[i], dims[i]
        for a in range(o, o + n):
            for c in range(o, o + n):
                Xd[a, c] = X[a, c]
                X[a, c] = 0.0


@jit
def law_inputs(par, out, ol, ws, wl):
    """What :class:`vmsctl.laws.LawInputs` holds beyond the output buffer, into ws: Jbar =
    Jtr L^T; Gamma = Jbar^+T (C Jbar^+ + M Jbar^+_dot) and Delta = Jbar^+T D Jbar^+ of (11),
    split into block-diagonal and off-diagonal parts; K_x = P K'_x P (Section 3.3); as
    controller.assemble_law_inputs does (for a law that runs in Python)."""
    Mh, Ch, D = view2(out, ol, O.M), view2(out, ol, O.C), view2(out, ol, O.D)
    Jp, Jpd = view2(out, ol, O.Jbar_pinv), view2(out, ol, O.Jp_dot)
    L, Jtr, proj = view2(ws, wl, W.L), view2(ws, wl, W.Jtr), view2(ws, wl, W.proj)
    KJ, KJt, PK = view2(ws, wl, W.KJ), view2(ws, wl, W.KJt), view2(ws, wl, W.PK)
    Gs, Ds = view2(ws, wl, W.Gamma_s), view2(ws, wl, W.Delta_nd)
    np.dot(Jtr, L.T, view2(ws, wl, W.Jbar))
    np.dot(Ch, Jp, KJ)
    np.dot(Mh, Jpd, KJt)
    nv, m = Jp.shape
    for a in range(nv):
        for c in range(m):
            KJ[a, c] += KJt[a, c]
    np.dot(Jp.T, KJ, Gs)
    _split_blocks(Gs, view2(ws, wl, W.Gamma_d), par.dims, par.offs)
    np.dot(D, Jp, KJ)
    np.dot(Jp.T, KJ, Ds)
    _split_blocks(Ds, view2(ws, wl, W.Delta_d), par.dims, par.offs)
    np.dot(proj, par.Kd, PK)
    np.dot(PK, proj, view2(ws, wl, W.K_d))
    np.dot(proj, par.Ks, PK)
    np.dot(PK, proj, view2(ws, wl, W.K_s))
