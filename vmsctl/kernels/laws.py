"""The laws' task force and torque, (12)-(16) in one form (as
:class:`vmsctl.control.laws.HierarchicalLaw`):

    F = Lambda vr_dot + (Gamma_d + a Delta_d) v_r + (Gamma_s + a Delta_nd) v_x - K_d s - K_s phi(s)
    tau = g + Jbar^T F

with a = 1 for the hydrodynamic laws, v_x = v (or v_r with ``use_vr``). Gamma and Delta are
never formed: with H = Jbar^+T (K Jbar^+ + M Jbar^+_dot), K = C (+ D), the velocity terms are
H_d (v_r - v_x) + H v_x (matrix-vector products only); Jbar = Jtr L^T is applied as
Jtr (L^T zeta) and L (Jtr^T F).

A compiled law is a row of :data:`vmsctl.control.controller.COMPILED_LAWS` (the law class ->
whether it compensates
damping, which switching function phi it uses); a new switching function is one more code and
one more branch of :func:`switching` (see the package README).

The super-twisting baselines (``SLIDE_GSTA``, :mod:`vmsctl.control.laws.baselines.sta`) replace
-K_s phi(s)
by S F_sta, F_sta = -k1 phi1(s) + w element-wise, with the integral state w read from the
``Params`` record (``sta_w``: the law's :class:`~vmsctl.control.laws.baselines.state.IntegralState`
array
itself, held over the RK4 stages); :func:`sta_advance` is the state's step-boundary update
(the compiled callback's, bit for bit :meth:`IntegralState.advance`).
"""

from __future__ import annotations

import numpy as np

from .jit import jit
from .layout import O, W, view1, view2
from .linalg import gain_matvec, matvec

__all__ = ["SLIDE_NONE", "SLIDE_SGN", "SLIDE_SAT", "SLIDE_GSTA", "switching",
           "velocities", "task_force", "torque", "law_inputs", "sta_force", "sta_advance",
           "STA_ANTI_WINDUP", "STA_W_MAX", "STA_DT", "STA_INERTIA"]

# switching functions phi of the sliding term (SLIDE_GSTA: the super-twisting term instead)
SLIDE_NONE, SLIDE_SGN, SLIDE_SAT, SLIDE_GSTA = 0, 1, 2, 3
# the slots of Params.sta_p: anti-windup on, |w_i| bound, the step dt, S = Lambda (else I)
STA_ANTI_WINDUP, STA_W_MAX, STA_DT, STA_INERTIA = range(4)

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
    for a in range(m):  # F = Jbar^+T X1 row by row of Jbar^+ (per F[a] the order over c)
        F[a] = 0.0
    for c in range(nv):
        x1c = X1[c]
        for a in range(m):
            F[a] += Jp[c, a] * x1c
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
    gain_matvec(Kd, ps, kds)
    if slide == SLIDE_SGN or slide == SLIDE_SAT:
        for a in range(m):
            phi[a] = switching(slide, s_[a], eps)
        for i in range(r):
            o, n = offs[i], dims[i]
            for a in range(n):
                s1 = 0.0
                for b in range(n):
                    s1 += proj[o + a, o + b] * phi[o + b]
                pphi[o + a] = s1
        gain_matvec(Ks, pphi, kss)
        for a in range(m):
            kds[a] += kss[a]
    for i in range(r):
        o, n = offs[i], dims[i]
        for a in range(n):
            s1 = 0.0
            for b in range(n):
                s1 += proj[o + a, o + b] * kds[o + b]
            F[o + a] -= s1
    if slide == SLIDE_GSTA:
        sta_force(par, s_, Lam, phi, F)


@jit
def _sgn(x):
    """np.sign of a float: 1, -1, 0.0 for +-0, NaN for NaN."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0 if x == 0.0 else x


@jit
def sta_phi1(x, k3):
    """phi1(x) = |x|^(1/2) sgn(x) + k3 x (baselines.sta.phi1, the same operations)."""
    return np.sqrt(abs(x)) * _sgn(x) + k3 * x


@jit
def sta_phi2(x, k3):
    """phi2(x) = 1/2 sgn(x) + 3/2 k3 |x|^(1/2) sgn(x) + k3^2 x (baselines.sta.phi2, the same
    operations in the same order: the compiled state update equals numpy's bit for bit)."""
    sq = np.sqrt(abs(x))
    sg = _sgn(x)
    return 0.5 * sg + 1.5 * k3 * sq * sg + k3 * k3 * x


@jit
def sta_force(par, s_, Lam, fs, F):
    """F += S F_sta with F_sta = -k1 phi1(s) + w element-wise (into fs), S = I or the task
    blocks of Lambda (``sta_p[STA_INERTIA]``); GSTALaw.scaled_sta_force."""
    k, w, p = par.sta_k, par.sta_w, par.sta_p
    m = s_.shape[0]
    for a in range(m):
        fs[a] = -k[0, a] * sta_phi1(s_[a], k[2, a]) + w[a]
    if p[STA_INERTIA] == 0.0:
        for a in range(m):
            F[a] += fs[a]
        return
    dims, offs = par.dims, par.offs
    for i in range(dims.shape[0]):
        o, n = offs[i], dims[i]
        for a in range(n):
            s1 = 0.0
            for b in range(n):
                s1 += Lam[o + a, o + b] * fs[o + b]
            F[o + a] += s1


@jit
def sta_advance(w, s_, saturated, k, p):
    """The step-boundary update of the held state (vmsctl.control.laws.baselines.state, bit for bit
    IntegralState.advance): w <- clip(w + dt w_dot', +-w_max) with w_dot = -k2 phi2(s) of the
    step's stage-1 s; while an actuator saturated at that stage (and anti-windup is on), the
    components with w_i w_dot_i >= 0 are held. Returns 1 if the clamp held one, else 0."""
    sat = False
    if p[STA_ANTI_WINDUP] != 0.0:
        for a in range(saturated.shape[0]):
            if saturated[a] != 0.0:
                sat = True
                break
    dt, wmax = p[STA_DT], p[STA_W_MAX]
    bounded = wmax - wmax == 0.0  # finite (inf - inf and NaN are NaN)
    clamped = 0
    for a in range(w.shape[0]):
        r = -k[1, a] * sta_phi2(s_[a], k[2, a])
        if sat and w[a] * r >= 0.0:
            r = 0.0
            clamped = 1
        z = w[a] + dt * r
        if bounded:
            if z < -wmax:
                z = -wmax
            elif z > wmax:
                z = wmax
        w[a] = z
    return clamped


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
    """What :class:`vmsctl.control.laws.LawInputs` holds beyond the output buffer, into ws: Jbar =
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
