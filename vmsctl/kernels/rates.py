"""The rates of one task block along the flow: the derivative of its truncated SVD quantities
(X = U_k S_k V_k^T, X^+, Pi_U, Lambda_i and the next projector), exactly as
:func:`vmsctl.control.hierarchy.decomposition_rate` (frozen ranks)."""

from __future__ import annotations

import numpy as np

from .jit import jit
from .layout import W, view2, view_n

__all__ = ["block_rate"]


@jit
def block_rate(A, Ad, U, S, Vt, n, d, k, Jtr, Ainv, Ainvd, proj, projd, Lam, Ptd, o,
               Xd, Qd, Y, B, H, ws, wl):
    """The rates of one task block (n > 1, rank k > 0) at rows/columns o..o+n, as in
    :func:`vmsctl.control.hierarchy.decomposition_rate`: X = U_k S_k V_k^T (Jtr rows), X^+ (Ainv
    columns), Pi_U = X X^+ (proj block), Lambda_i = X^+T X^+ (Lam block).

    X_dot (:func:`vmsctl.control.spectral.truncated_rate`), Z = X_dot X^+ (n x n), Q = X_dot^T
    Lambda_i (d x n); then X^+_dot = X^+ (Z^T (I - Pi_U) - Z - X Q) + Q,
    Pi_U_dot = (I - Pi_U) Z + its transpose, and Ptd -= E + E^T with E = X^+ (X_dot - Z X)
    (= X^+ X_dot (I - Pi_V))."""
    # X_dot: Ad itself when nothing is cut
    if k == n:
        for a in range(n):
            for c in range(d):
                Xd[a, c] = Ad[a, c]
    else:
        nc = n - k
        # B = U_k^T Ad A^T U_c (k x nc) via H = Ad A^T (n x n); Pcr = U_c^T Ad V_k (nc x k)
        for a in range(n):
            for b in range(n):
                sacc = 0.0
                for c in range(d):
                    sacc += Ad[a, c] * A[b, c]
                H[a, b] = sacc
        for rr in range(k):
            sr = S[rr]
            for cc in range(nc):
                sc = S[k + cc]
                bsum = 0.0
                for a in range(n):
                    ua = U[a, rr]
                    for b in range(n):
                        bsum += ua * H[a, b] * U[b, k + cc]
                # Pcr = u_c^T Ad v_r, v_r = Vt[rr]
                psum = 0.0
                for a in range(n):
                    sacc = 0.0
                    for c in range(d):
                        sacc += Ad[a, c] * Vt[rr, c]
                    psum += U[a, k + cc] * sacc
                Y[rr, cc] = (sr * psum + bsum) / (sr * sr - sc * sc)
        # X_dot = U_k (U_k^T Ad + Y U_c^T A) + U_c Y^T S_k V_k^T; with Pi_U = U_k U_k^T,
        # U_k U_k^T Ad = Pi_U Ad (proj block), U_c^T A = S_c V_c^T
        for a in range(n):
            for c in range(d):
                sacc = 0.0
                for b in range(n):
                    sacc += proj[o + a, o + b] * Ad[b, c]
                Xd[a, c] = sacc
        # B[rr, c-part] = (Y U_c^T A) row rr: sum_cc Y[rr, cc] sum_b U[b, k+cc] A[b, c]
        for a in range(n):
            for rr in range(k):
                sacc = 0.0
                for cc in range(nc):
                    sacc += Y[rr, cc] * U[a, k + cc]
                B[a, rr] = sacc  # (U_c Y^T)[a, rr]
        # U_k Y U_c^T A = U_k (B^T A), B = U_c Y^T; Qd rows 0..k-1 hold B^T A (k x d)
        for rr in range(k):
            for c in range(d):
                sacc = 0.0
                for b in range(n):
                    sacc += B[b, rr] * A[b, c]
                Qd[rr, c] = sacc
        for a in range(n):
            for c in range(d):
                s1 = 0.0
                s2 = 0.0
                for rr in range(k):
                    s1 += U[a, rr] * Qd[rr, c]
                    s2 += B[a, rr] * S[rr] * Vt[rr, c]
                Xd[a, c] += s1 + s2
    # the products below by BLAS on contiguous copies: Xp = X^+ (d x n), Lb = Lambda_i,
    # Pb = Pi_U (n x n), Xr = X (Jtr rows, n x d), Xdc = X_dot (n x d)
    Xp = view_n(ws, wl, W.Xp, d, n)
    Xdc = view_n(ws, wl, W.Xdc, n, d)
    Qc = view_n(ws, wl, W.Qc, n, d)
    Q2 = view_n(ws, wl, W.Q2, n, d)
    Xr = view_n(ws, wl, W.Xr, n, d)
    Xpd = view_n(ws, wl, W.Xpd, d, n)
    Ec = view2(ws, wl, W.Ec)
    Zc = view_n(ws, wl, W.Zc, n, n)
    Lb = view_n(ws, wl, W.Lb, n, n)
    Hc = view_n(ws, wl, W.Hc, n, n)
    XQ = view_n(ws, wl, W.XQ, n, n)
    for c in range(d):
        for a in range(n):
            Xp[c, a] = Ainv[c, o + a]
    for a in range(n):
        for c in range(d):
            Xdc[a, c] = Xd[a, c]
            Xr[a, c] = Jtr[o + a, c]
        for b in range(n):
            Lb[a, b] = Lam[o + a, o + b]
    np.dot(Xdc, Xp, Zc)  # Z = X_dot X^+
    np.dot(Lb, Xdc, Qc)  # Q^T = Lambda_i X_dot
    # X Q = Xr (Q^T)^T with Q (d x n) copied out (into Q2's slot, free until E below): a
    # plain product is OpenBLAS's small kernel, the same sums bit for bit as the general
    # path a transposed factor takes (see decompose.decompose_with_rates)
    QcT = view_n(ws, wl, W.Q2, d, n)
    for c in range(d):
        for a in range(n):
            QcT[c, a] = Qc[a, c]
    np.dot(Xr, QcT, XQ)  # X Q
    # H = Z^T (I - Pi_U) - Z - X Q
    for a in range(n):
        for b in range(n):
            sacc = Zc[b, a]
            for j in range(n):
                sacc -= Zc[j, a] * proj[o + j, o + b]
            Hc[a, b] = sacc - Zc[a, b] - XQ[a, b]
    # X^+_dot = X^+ H + Q
    np.dot(Xp, Hc, Xpd)
    for c in range(d):
        for b in range(n):
            Ainvd[c, o + b] = Xpd[c, b] + QcT[c, b]
    # Pi_U_dot = (I - Pi_U) Z + ((I - Pi_U) Z)^T
    for a in range(n):
        for b in range(n):
            sacc = Zc[a, b]
            for j in range(n):
                sacc -= proj[o + a, o + j] * Zc[j, b]
            B[a, b] = sacc
    for a in range(n):
        for b in range(n):
            projd[o + a, o + b] = B[a, b] + B[b, a]
    # E = X^+ (X_dot - Z X); Ptd -= E + E^T
    np.dot(Zc, Xr, Q2)
    for a in range(n):
        for c in range(d):
            Q2[a, c] = Xdc[a, c] - Q2[a, c]
    np.dot(Xp, Q2, Ec)
    for a in range(d):  # every entry once, row by row (x + y == y + x: E + E^T exactly
        for c in range(d):  # symmetric, as the pairs (a, c), (c, a) gave it)
            Ptd[a, c] -= Ec[a, c] + Ec[c, a]

