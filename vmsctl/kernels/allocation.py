"""Thrust allocation (:class:`vmsctl.plants.allocation.Allocator`, ``lsq_clip``): B(q) from MuJoCo's
sparse actuator moments, u = clip(B^T (B B^T)^{-1} tau) by Cholesky while B B^T is safely
invertible, else the allocator's fallback (minimum-norm least squares, rcond 1e-10)."""

from __future__ import annotations

import numpy as np

from .jit import jit
from .layout import O, W, view1, view2
from .linalg import chol

__all__ = ["actuator_map", "lsq_clip", "lstsq_clip", "finish"]


@jit
def actuator_map(st, actfp, B):
    """B (nv x nu): the actuator moments (CSR rows) times the gains actfp[0]."""
    nv, nu = B.shape
    for a in range(nv):
        for c in range(nu):
            B[a, c] = 0.0
    for c in range(nu):
        adr = st.moment_rowadr[c]
        gain = actfp[0, c]
        for k in range(st.moment_rownnz[c]):
            B[st.moment_colind[adr + k], c] = st.actuator_moment[adr + k] * gain


@jit
def finish(B, tau, u, actfp, out, ol):
    """Clip u to actfp[1:3] in place, then saturated / achieved / residual into ``out``."""
    nv, nu = B.shape
    satur, achieved, residual = (view1(out, ol, O.saturated), view1(out, ol, O.achieved),
                                 view1(out, ol, O.residual))
    for c in range(nu):
        x = u[c]
        lo, hi = actfp[1, c], actfp[2, c]
        if x > hi:
            x = hi
        elif x < lo:
            x = lo
        u[c] = x
        satur[c] = 1.0 if (x >= actfp[3, c] or x <= actfp[4, c]) else 0.0
    for a in range(nv):
        sacc = 0.0
        for c in range(nu):
            sacc += B[a, c] * u[c]
        achieved[a] = sacc
        residual[a] = tau[a] - sacc


@jit
def lsq_clip(actfp, out, ol, ws, wl):
    """u = clip(B^T (B B^T)^{-1} tau) from the buffer's B and tau; False (nothing written) if
    B B^T is not safely positive definite (the caller falls back to :func:`lstsq_clip`)."""
    B, tau, u = view2(out, ol, O.B), view1(out, ol, O.tau), view1(out, ol, O.u)
    G, LG, yv = view2(ws, wl, W.G), view2(ws, wl, W.LG), view1(ws, wl, W.yv)
    nv, nu = B.shape
    # B B^T with B^T copied out: a plain product runs OpenBLAS's small kernel, the same
    # sums bit for bit as the general path (packing) a transposed factor takes
    BT = view2(ws, wl, W.BT)
    for c in range(nu):
        for a in range(nv):
            BT[c, a] = B[a, c]
    np.dot(B, BT, G)
    if not chol(G, LG):
        return False
    dmin = LG[0, 0]
    dmax = LG[0, 0]
    for a in range(nv):
        if LG[a, a] < dmin:
            dmin = LG[a, a]
        if LG[a, a] > dmax:
            dmax = LG[a, a]
    if dmin <= 1e-6 * dmax:
        return False
    for a in range(nv):
        sacc = tau[a]
        for k in range(a):
            sacc -= LG[a, k] * yv[k]
        yv[a] = sacc / LG[a, a]
    for a in range(nv - 1, -1, -1):
        sacc = yv[a]
        for k in range(a + 1, nv):
            sacc -= LG[k, a] * yv[k]
        yv[a] = sacc / LG[a, a]
    for c in range(nu):
        sacc = 0.0
        for a in range(nv):
            sacc += BT[c, a] * yv[a]
        u[c] = sacc
    finish(B, tau, u, actfp, out, ol)
    return True


@jit
def lstsq_clip(actfp, out, ol):
    """The allocator's fallback: u = lstsq(B, tau) with rcond 1e-10, clipped, then achieved /
    residual / saturated, from and into the output buffer."""
    B, tau, u = view2(out, ol, O.B), view1(out, ol, O.tau), view1(out, ol, O.u)
    x = np.linalg.lstsq(B.copy(), tau.copy(), rcond=1e-10)[0]
    for a in range(u.shape[0]):
        u[a] = x[a]
    finish(B, tau, u, actfp, out, ol)
