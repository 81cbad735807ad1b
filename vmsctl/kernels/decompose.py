"""The hierarchy's decomposition (7)-(10): :func:`decompose_kernel` is
:func:`vmsctl.control.hierarchy.decompose` compiled (numpy calls, LAPACK SVD), and
:func:`decompose_with_rates` the fused path's version with its exact rates along the flow, as
:func:`vmsctl.control.hierarchy.decomposition_rate` (Gram-matrix Jacobi SVD, warm-started; the
block rates in :mod:`.rates`). Held equal to the numpy reference by tests/test_fast_path.py."""

from __future__ import annotations

import numpy as np

from .jit import HAVE_NUMBA, jit, numba
from .layout import W, view1, view2
from .linalg import chol, gram_svd, inv_lower_T, retained, retained_scalar
from .rates import block_rate
from .weighted import RULE_HARD, weighted_block

__all__ = ["decompose_kernel", "decompose_with_rates"]


def _decompose_py(J, dims, M, tol, ranks_in, use_ranks):
    m, d = J.shape
    r = dims.shape[0]
    L = np.linalg.cholesky(M)
    Linv_T = np.ascontiguousarray(np.linalg.inv(L).T)
    JL = J @ Linv_T
    Ptil = np.eye(d)
    Jbar_t = np.empty((m, d))
    Jtr_t = np.zeros((m, d))
    Ainv_t = np.zeros((d, m))
    Lam = np.zeros((m, m))
    proj = np.zeros((m, m))
    rk = np.zeros(r, dtype=np.int64)
    svs = np.zeros(m)  # block i's singular values at rows o..o+min(n, d)
    o = 0
    for i in range(r):
        n = dims[i]
        A = JL[o : o + n] @ Ptil
        Jbar_t[o : o + n] = A
        if n == 1:
            a = A[0]
            sig = np.sqrt(np.dot(a, a))
            svs[o] = sig
            k = retained_scalar(sig, tol, use_ranks, ranks_in[i])
            rk[i] = k
            if k == 1:
                vk = a / sig
                Jtr_t[o] = a
                Ainv_t[:, o] = vk / sig
                Lam[o, o] = 1.0 / (sig * sig)
                proj[o, o] = 1.0
                Ptil -= np.outer(vk, vk)
        else:
            U, S, Vt = np.linalg.svd(A, full_matrices=False)
            ns = S.shape[0]
            svs[o : o + ns] = S
            k = retained(S, ns, tol, use_ranks, ranks_in[i])
            rk[i] = k
            if k > 0:
                Uk = np.ascontiguousarray(U[:, :k])
                Vk = np.ascontiguousarray(Vt[:k].T)
                Sk = S[:k]
                Jtr_t[o : o + n] = (Uk * Sk) @ Vk.T
                Ainv_t[:, o : o + n] = (Vk / Sk) @ Uk.T
                Lam[o : o + n, o : o + n] = (Uk / (Sk * Sk)) @ Uk.T
                proj[o : o + n, o : o + n] = Uk @ Uk.T
                Ptil -= Vk @ Vk.T
        o += n
    Jbar_full = Jbar_t @ L.T
    Jbar = Jtr_t @ L.T
    Jbar_pinv = Linv_T @ Ainv_t
    JJp = J @ Jbar_pinv
    T = np.zeros((m, m))
    # (10): J_i Jbar_j^+ strictly below the diagonal blocks, I on them
    ob = 0
    for i in range(r):
        n = dims[i]
        for a in range(n):
            T[ob + a, ob + a] = 1.0
            for c in range(ob):
                T[ob + a, c] = JJp[ob + a, c]
        ob += n
    P_last = Linv_T @ Ptil @ L.T
    return Jbar, Jbar_pinv, rk, svs, proj, T, Lam, P_last, Jbar_full


if HAVE_NUMBA:
    decompose_kernel = numba.njit(cache=True, fastmath=False)(_decompose_py)
else:  # pragma: no cover
    decompose_kernel = _decompose_py


@jit
def decompose_with_rates(J, Jd, dims, offs, Mh, Md, tol, rule, band, Jp, Jpd, rk, ws, wl):
    """The recursion (7)-(8) as in :func:`vmsctl.control.hierarchy.decompose` and, along the flow,
    its exact derivative as in :func:`vmsctl.control.hierarchy.decomposition_rate` (Jd = dJ/dt,
    Md = dM/dt). Writes Jbar^+ (Jp, d x m) and its derivative Jpd, Jtr (the truncated Jbar in
    y-coordinates, Jbar = Jtr L^T), proj = Jbar Jbar^+ and its derivative projd, Lambda
    (block diagonal). False if M is not positive definite.

    L, L^{-T}, Jtr, proj, projd, Lam, svs (the weighted singular values) are the workspace
    slots of those names (:data:`~.layout.WORK`; the workspace is created zeroed, and of the
    block-diagonal proj, projd, Lam only the diagonal blocks are written); Uw (r nmax x
    nmax): the blocks' left singular vectors, kept between calls as the next call's starting
    basis where uval (r) is 1 (:func:`~.linalg.gram_svd`). Once d directions are retained,
    P = 0 and the remaining tasks have Jbar_i = 0 (rank 0, Corollary 9): they are skipped.

    ``rule`` (:data:`vmsctl.control.spectral.RULE_CODES`), ``band``: the rank rule. Under a
    continuous rule (damped/smooth; blocks of at most d rows) each block is
    :func:`~.weighted.weighted_block` (every direction weighted by its activation, rates
    with dh/ds * s_dot), nothing is skipped and every column of Jbar^+ is computed.
    """
    m, d = J.shape
    r = dims.shape[0]
    L = view2(ws, wl, W.L)
    LiT = view2(ws, wl, W.Linv_T)
    Jtr = view2(ws, wl, W.Jtr)
    proj = view2(ws, wl, W.proj)
    projd = view2(ws, wl, W.projd)
    Lam = view2(ws, wl, W.Lam)
    svs = view1(ws, wl, W.svs)
    Uw = view2(ws, wl, W.Uw)
    uval = view1(ws, wl, W.uval)  # 1: Uw's block i is a valid warm start (ws starts zeroed)
    for a in range(m):
        svs[a] = 0.0
        for c in range(d):
            Jtr[a, c] = 0.0
    # proj, projd, Lam are block diagonal: only their diagonal blocks are ever written (the
    # entries off them keep the zeros the workspace was created with)
    for i in range(r):
        o, n = offs[i], dims[i]
        for a in range(n):
            for c in range(n):
                proj[o + a, o + c] = 0.0
                projd[o + a, o + c] = 0.0
                Lam[o + a, o + c] = 0.0
    if not chol(Mh, L):
        return False
    inv_lower_T(L, LiT)
    nmax = 1
    for i in range(r):
        if dims[i] > nmax:
            nmax = dims[i]
    JL, JLd, JLt = view2(ws, wl, W.JL), view2(ws, wl, W.JLd), view2(ws, wl, W.JLt)
    Ptil, Ptd, G = view2(ws, wl, W.Ptil), view2(ws, wl, W.Ptd), view2(ws, wl, W.Phi)
    Wd, E1 = view2(ws, wl, W.Wd), view2(ws, wl, W.E1)
    Ainv, Ainvd = view2(ws, wl, W.Ainv), view2(ws, wl, W.Ainvd)
    A, Ad, Xd = view2(ws, wl, W.A), view2(ws, wl, W.Ad), view2(ws, wl, W.Xd)
    Vt, Vs = view2(ws, wl, W.Vt), view2(ws, wl, W.Vs)
    Qd = view2(ws, wl, W.Qd)  # Q^T of block_rate (n x d)
    U, US, Ucp = view2(ws, wl, W.U), view2(ws, wl, W.US), view2(ws, wl, W.Ucp)
    Yw, Bw, Hw = view2(ws, wl, W.Yw), view2(ws, wl, W.Bw), view2(ws, wl, W.Hw)
    S, SS, nrm = view1(ws, wl, W.Sv), view1(ws, wl, W.SS), view1(ws, wl, W.nrm)
    pt = view1(ws, wl, W.pt)
    wi = np.empty(m + nmax, dtype=np.int64)
    active_col = wi[:m]
    order = wi[m:m + nmax]
    # JL = J L^{-T} (the larger products go to BLAS: several times faster than loops here)
    np.dot(J, LiT, JL)
    # the Cholesky factor's rate: G = L^{-1} Md L^{-T} = LiT^T Md LiT, L_dot = L Phi with
    # Phi = tril(G) - diag(G) / 2, so (L^{-T})_dot = Wd = -LiT Phi^T (upper triangular)
    np.dot(Md, LiT, E1)
    np.dot(LiT.T, E1, G)
    for a in range(d):  # G -> Phi
        G[a, a] *= 0.5
        for c in range(a + 1, d):
            G[a, c] = 0.0
    # Phi^T into E1 (free until V_k V_k^T below): LiT Phi^T as a plain product. OpenBLAS
    # runs a transposed second factor (np.dot(LiT, G.T)) through its general path (packing,
    # about 2.5x slower at 14 x 14); the small kernel's sums are the same, bit for bit
    # (checked on random 14 x 14 and n x 14 x n products; the jobs byte-identical)
    for a in range(d):
        for c in range(d):
            E1[a, c] = G[c, a]
    np.dot(LiT, E1, Wd)
    for a in range(d):
        for c in range(d):
            Wd[a, c] = -Wd[a, c]
    # JLd = Jd LiT + J Wd
    np.dot(Jd, LiT, JLd)
    np.dot(J, Wd, JLt)
    for i in range(m):
        for c in range(d):
            JLd[i, c] += JLt[i, c]
    for a in range(d):
        for c in range(d):
            Ptil[a, c] = 0.0
            Ptd[a, c] = 0.0
        Ptil[a, a] = 1.0
    for c in range(d):
        for a in range(m):
            Ainv[c, a] = 0.0
            Ainvd[c, a] = 0.0
    for a in range(m):
        active_col[a] = 0
    removed = 0
    for i in range(r):
        n = dims[i]
        o = offs[i]
        if removed >= d and rule == RULE_HARD:  # P_{i-1} = 0: Jbar_i = 0
            rk[i] = 0
            for a in range(min(n, d)):
                svs[o + a] = 0.0
            continue
        # A = JL_s Ptil and Ad = JLd_s Ptil + JL_s Ptd
        if removed == 0:
            for a in range(n):
                for c in range(d):
                    A[a, c] = JL[o + a, c]
                    Ad[a, c] = JLd[o + a, c]
        elif n > 1:  # a block: BLAS (for one row the loops below are cheaper)
            np.dot(JL[o:o + n], Ptil, A[:n])
            np.dot(JLd[o:o + n], Ptil, Ad[:n])
            np.dot(JL[o:o + n], Ptd, Xd[:n])
            for a in range(n):
                for c in range(d):
                    Ad[a, c] += Xd[a, c]
        else:
            # row a of JL_s Ptil as axpys over Ptil's rows (same summation order per entry)
            for a in range(n):
                for c in range(d):
                    A[a, c] = 0.0
                    Ad[a, c] = 0.0
                for k in range(d):
                    jk = JL[o + a, k]
                    jdk = JLd[o + a, k]
                    for c in range(d):
                        A[a, c] += jk * Ptil[k, c]
                        Ad[a, c] += jdk * Ptil[k, c] + jk * Ptd[k, c]
        if n == 1 and rule != RULE_HARD:  # one direction: u = 1, v = a / |a|
            s = 0.0
            for c in range(d):
                s += A[0, c] * A[0, c]
            sig = np.sqrt(s)
            svs[o] = sig
            rk[i] = retained_scalar(sig, tol, False, 0)
            U[0, 0] = 1.0
            S[0] = sig
            for c in range(d):
                Vt[0, c] = A[0, c] / sig if sig > 0.0 else 0.0
            removed += weighted_block(A, Ad, U, S, Vt, 1, d, o, tol, rule, band, Jtr, Ainv,
                                      Ainvd, proj, projd, Lam, Ptil, Ptd, ws, wl)
            active_col[o] = 1
            continue
        if n == 1:
            s = 0.0
            for c in range(d):
                s += A[0, c] * A[0, c]
            sig = np.sqrt(s)
            svs[o] = sig
            k = retained_scalar(sig, tol, False, 0)
            rk[i] = k
            if k == 1:
                active_col[o] = 1
                inv = 1.0 / sig
                ad = 0.0
                for c in range(d):
                    vc = A[0, c] * inv
                    Vt[0, c] = vc
                    Ainv[c, o] = vc * inv
                    ad += A[0, c] * Ad[0, c]
                # X^+ = a^T / s^2: its rate a_dot^T / s^2 - 2 a^T (a . a_dot) / s^4; the
                # projector a^T a / s^2: (a^T b + b^T a) / s^2, b = a_dot - (a . a_dot) a / s^2
                i2 = inv * inv
                c2 = ad * i2
                for c in range(d):
                    Ainvd[c, o] = (Ad[0, c] - 2.0 * c2 * A[0, c]) * i2
                    pt[c] = Ad[0, c] - c2 * A[0, c]
                proj[o, o] = 1.0
                projd[o, o] = 0.0
                for c in range(d):
                    Jtr[o, c] = A[0, c]
                Lam[o, o] = i2
                for a in range(d):  # two loops: fewer arrays each (LLVM vectorises)
                    va = Vt[0, a]
                    for c in range(d):
                        Ptil[a, c] -= va * Vt[0, c]
                for a in range(d):
                    xa = A[0, a] * i2
                    pa = pt[a] * i2
                    for c in range(d):
                        Ptd[a, c] -= xa * pt[c] + pa * A[0, c]
                removed += 1
            continue
        if n <= d:
            Ui = Uw[i * nmax:(i + 1) * nmax]
            gram_svd(A, n, d, Ui, S, Vt, Hw, nrm, Ucp, order, uval[i] == 1.0, Bw)
            uval[i] = 1.0 if np.isfinite(S[0]) else 0.0  # a warm start for the next call
            for a in range(n):
                for j in range(n):
                    U[a, j] = Ui[a, j]
            ns = n
        else:  # more rows than dofs: LAPACK (U square: the cut directions include U's
            # n - d null directions, singular value 0)
            Uf, Sf, Vtf = np.linalg.svd(A[:n].copy(), full_matrices=True)
            ns = Sf.shape[0]
            for a in range(n):
                for j in range(n):
                    U[a, j] = Uf[a, j]
            for j in range(n):
                S[j] = Sf[j] if j < ns else 0.0
            for j in range(ns):
                for c in range(d):
                    Vt[j, c] = Vtf[j, c]
        for j in range(ns):
            svs[o + j] = S[j]
        k = retained(S, ns, tol, False, 0)
        rk[i] = k
        if rule != RULE_HARD:
            removed += weighted_block(A, Ad, U, S, Vt, n, d, o, tol, rule, band, Jtr, Ainv,
                                      Ainvd, proj, projd, Lam, Ptil, Ptd, ws, wl)
            for a in range(n):
                active_col[o + a] = 1
            continue
        if k == 0:
            continue
        for a in range(n):
            active_col[o + a] = 1
        # Ainv[:, s] = (Vk / Sk) Uk^T. The factors Vt/S, U S and S^2 are formed once (the
        # same roundings as forming them inside the sums), the sums run in the same order.
        for j in range(k):
            sj = S[j]
            SS[j] = sj * sj
            for c in range(d):
                Vs[j, c] = Vt[j, c] / sj
            for a in range(n):
                US[a, j] = U[a, j] * sj
        # (Ainv's sums over j row by row of Vs, d entries innermost: every entry's sum is the
        # same terms added in the same order from 0.0; vectorised, about 30 % faster here)
        for a in range(n):
            for c in range(d):
                pt[c] = 0.0
            for j in range(k):
                uaj = U[a, j]
                for c in range(d):
                    pt[c] += Vs[j, c] * uaj
            for c in range(d):
                Ainv[c, o + a] = pt[c]
            for c in range(d):
                Jtr[o + a, c] = 0.0
            for j in range(k):
                uaj = US[a, j]
                for c in range(d):
                    Jtr[o + a, c] += uaj * Vt[j, c]
            for b in range(a + 1):  # symmetric: U_aj U_bj == U_bj U_aj, entry (b, a) is (a, b)
                s1 = 0.0
                s2 = 0.0
                for j in range(k):
                    uu = U[a, j] * U[b, j]
                    s1 += uu / SS[j]
                    s2 += uu
                proj[o + a, o + b] = s2
                Lam[o + a, o + b] = s1
                proj[o + b, o + a] = s2
                Lam[o + b, o + a] = s1
        block_rate(A, Ad, U, S, Vt, n, d, k, Jtr, Ainv, Ainvd, proj, projd, Lam, Ptd, o,
                    Xd, Qd, Yw, Bw, Hw, ws, wl)
        np.dot(Vt[:k].T, Vt[:k], E1)  # V_k V_k^T
        for a in range(d):
            for c in range(d):
                Ptil[a, c] -= E1[a, c]
        removed += k
    # Jbar^+ = L^{-T} Ainv and its rate Wd Ainv + LiT Ainvd (inactive columns exactly 0)
    np.dot(LiT, Ainv, Jp)
    np.dot(Wd, Ainv, Jpd)
    np.dot(LiT, Ainvd, Ainv)  # Ainv is free now: LiT Ainvd
    for rr in range(d):
        for col in range(m):
            if active_col[col] == 0:
                Jp[rr, col] = 0.0
                Jpd[rr, col] = 0.0
            else:
                Jpd[rr, col] += Ainv[rr, col]
    return True
