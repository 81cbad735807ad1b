"""The hierarchy's decomposition (7)-(10): :func:`decompose_kernel` is
:func:`vmsctl.control.hierarchy.decompose` compiled (numpy calls, LAPACK SVD), and
:func:`decompose_with_rates` the fused path's version with its exact rates along the flow, as
:func:`vmsctl.control.hierarchy.decomposition_rate` (Gram-matrix Jacobi SVD, warm-started; the
block rates in :mod:`.rates`). Held equal to the numpy reference by tests/test_fast_path.py."""

from __future__ import annotations

import numpy as np

from .jit import HAVE_NUMBA, jit, numba
from .layout import O, W, view1, view2
from .linalg import chol, gram_svd, inv_lower_T, retained, retained_scalar
from .rates import block_rate
from .weighted import RULE_HARD, weighted_block

__all__ = ["decompose_kernel", "decompose_with_rates", "decompose_hard", "decompose_continuous"]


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
def decompose_with_rates(par, buf):
    """The recursion (7)-(8) as in :func:`vmsctl.control.hierarchy.decompose` and, along the flow,
    its exact derivative as in :func:`vmsctl.control.hierarchy.decomposition_rate`, under the rank
    rule of ``par.fsc[8]`` (:data:`vmsctl.control.spectral.RULE_CODES`): :func:`decompose_hard` or
    :func:`decompose_continuous`. A compiled caller that knows its rule calls that one (only
    it is compiled then: vmsctl.kernels.fused). False if M is not positive definite.

    Reads from ``buf`` (:class:`~.layout.Buffers`) J and M_hat (output), Jd = dJ/dt and
    Md = dM/dt (workspace); writes Jbar^+ (``Jbar_pinv``, d x m) and its derivative
    (``Jp_dot``), the ranks, and in the workspace Jtr (the truncated Jbar in y-coordinates,
    Jbar = Jtr L^T), proj = Jbar Jbar^+ and its derivative projd, Lambda (block diagonal),
    svs (the weighted singular values), L and L^{-T}."""
    if int(par.fsc[8]) == RULE_HARD:
        return decompose_hard(par, buf)
    return decompose_continuous(par, buf)


@jit
def decompose_hard(par, buf):
    """:func:`decompose_with_rates` under the hard rank rule: each block's truncated SVD
    (:func:`_block_svd`, cut at sv_tol), its quantities and rates (:func:`_hard_block`,
    :func:`~.rates.block_rate`; one row: :func:`_hard_row`). Uw (r nmax x nmax): the blocks'
    left singular vectors, kept between calls as the next call's starting basis where uval
    (r) is 1 (:func:`~.linalg.gram_svd`). Once d directions are retained, P = 0 and the
    remaining tasks have Jbar_i = 0 (rank 0, Corollary 9): they are skipped."""
    active_col, order = _index_buffers(par.dims)
    if not _begin(par, buf, active_col):
        return False
    ws, wl, rk = buf.ws, buf.wlay, buf.ranks
    dims, offs, tol = par.dims, par.offs, par.fsc[3]
    d = view2(ws, wl, W.L).shape[0]
    svs, S = view1(ws, wl, W.svs), view1(ws, wl, W.Sv)
    removed = 0
    for i in range(dims.shape[0]):
        n, o = dims[i], offs[i]
        if removed >= d:  # P_{i-1} = 0: Jbar_i = 0
            rk[i] = 0
            for a in range(min(n, d)):
                svs[o + a] = 0.0
            continue
        _block_inputs(ws, wl, o, n, removed)
        if n == 1:
            k = _hard_row(ws, wl, o, tol, active_col)
            rk[i] = k
            removed += k
            continue
        ns = _block_svd(ws, wl, i, n, o, order)
        k = retained(S, ns, tol, False, 0)
        rk[i] = k
        if k == 0:
            continue
        for a in range(n):
            active_col[o + a] = 1
        _hard_block(ws, wl, n, k, o)
        removed += k
    _finish(buf, active_col)
    return True


@jit
def decompose_continuous(par, buf):
    """:func:`decompose_with_rates` under a continuous rank rule (damped/smooth, ``fsc[9]``
    its band; blocks of at most d rows): each block is :func:`~.weighted.weighted_block`
    (every direction weighted by its activation, rates with dh/ds * s_dot); nothing is
    skipped and every column of Jbar^+ is computed."""
    active_col, order = _index_buffers(par.dims)
    if not _begin(par, buf, active_col):
        return False
    ws, wl, rk = buf.ws, buf.wlay, buf.ranks
    dims, offs, tol = par.dims, par.offs, par.fsc[3]
    rule, band = int(par.fsc[8]), par.fsc[9]
    d = view2(ws, wl, W.L).shape[0]
    svs, S = view1(ws, wl, W.svs), view1(ws, wl, W.Sv)
    U, Vt, A = view2(ws, wl, W.U), view2(ws, wl, W.Vt), view2(ws, wl, W.A)
    removed = 0
    for i in range(dims.shape[0]):
        n, o = dims[i], offs[i]
        _block_inputs(ws, wl, o, n, removed)
        if n == 1:  # one direction: u = 1, v = a / |a|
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
            removed += weighted_block(ws, wl, 1, o, tol, rule, band)
            active_col[o] = 1
            continue
        ns = _block_svd(ws, wl, i, n, o, order)
        rk[i] = retained(S, ns, tol, False, 0)
        removed += weighted_block(ws, wl, n, o, tol, rule, band)
        for a in range(n):
            active_col[o + a] = 1
    _finish(buf, active_col)
    return True


@jit
def _index_buffers(dims):
    """(active_col (m), order (nmax)): the decomposition's two integer scratch vectors."""
    m = 0
    nmax = 1
    for i in range(dims.shape[0]):
        m += dims[i]
        if dims[i] > nmax:
            nmax = dims[i]
    wi = np.empty(m + nmax, dtype=np.int64)
    return wi[:m], wi[m:m + nmax]


@jit
def _begin(par, buf, active_col):
    """What every block needs: the output slots zeroed (Jtr, svs; of the block-diagonal proj,
    projd, Lam only the diagonal blocks are ever written, the entries off them keep the zeros
    the workspace was created with), L (Cholesky of M_hat) and L^{-T}; JL = J L^{-T} and its
    rate JLd = Jd L^{-T} + J (L^{-T})_dot; P~ = I, its rate 0; Ainv, Ainvd, active_col 0.
    False if M_hat is not positive definite."""
    out, ol, ws, wl = buf.out, buf.olay, buf.ws, buf.wlay
    J, Mh = view2(out, ol, O.J), view2(out, ol, O.M)
    Jd, Md = view2(ws, wl, W.Jd), view2(ws, wl, W.Md)
    m, d = J.shape
    L, LiT = view2(ws, wl, W.L), view2(ws, wl, W.Linv_T)
    Jtr, svs = view2(ws, wl, W.Jtr), view1(ws, wl, W.svs)
    proj, projd, Lam = view2(ws, wl, W.proj), view2(ws, wl, W.projd), view2(ws, wl, W.Lam)
    for a in range(m):
        svs[a] = 0.0
        for c in range(d):
            Jtr[a, c] = 0.0
    for i in range(par.dims.shape[0]):
        o, n = par.offs[i], par.dims[i]
        for a in range(n):
            for c in range(n):
                proj[o + a, o + c] = 0.0
                projd[o + a, o + c] = 0.0
                Lam[o + a, o + c] = 0.0
    if not chol(Mh, L):
        return False
    inv_lower_T(L, LiT)
    JL, JLd, JLt = view2(ws, wl, W.JL), view2(ws, wl, W.JLd), view2(ws, wl, W.JLt)
    G, Wd, E1 = view2(ws, wl, W.Phi), view2(ws, wl, W.Wd), view2(ws, wl, W.E1)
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
    Ptil, Ptd = view2(ws, wl, W.Ptil), view2(ws, wl, W.Ptd)
    for a in range(d):
        for c in range(d):
            Ptil[a, c] = 0.0
            Ptd[a, c] = 0.0
        Ptil[a, a] = 1.0
    Ainv, Ainvd = view2(ws, wl, W.Ainv), view2(ws, wl, W.Ainvd)
    for c in range(d):
        for a in range(m):
            Ainv[c, a] = 0.0
            Ainvd[c, a] = 0.0
    for a in range(m):
        active_col[a] = 0
    return True


@jit
def _block_inputs(ws, wl, o, n, removed):
    """Block i's A = JL_i P~ and Ad = JLd_i P~ + JL_i P~_dot (rows o..o+n): JL's rows
    themselves while nothing is removed (P~ = I), BLAS for a block, axpys over P~'s rows for
    one row (the same summation order per entry; cheaper than BLAS there)."""
    JL, JLd = view2(ws, wl, W.JL), view2(ws, wl, W.JLd)
    Ptil, Ptd = view2(ws, wl, W.Ptil), view2(ws, wl, W.Ptd)
    A, Ad, Xd = view2(ws, wl, W.A), view2(ws, wl, W.Ad), view2(ws, wl, W.Xd)
    d = JL.shape[1]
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


@jit
def _hard_row(ws, wl, o, tol, active_col):
    """A one-row block (row o, A's first row a) under the hard rule: its rank k (0 or 1);
    for k = 1: X^+ = a^T / s^2 and its rate a_dot^T / s^2 - 2 a^T (a . a_dot) / s^4; the
    projector a^T a / s^2 with rate (a^T b + b^T a) / s^2, b = a_dot - (a . a_dot) a / s^2;
    P~ and its rate updated."""
    A, Ad, Vt = view2(ws, wl, W.A), view2(ws, wl, W.Ad), view2(ws, wl, W.Vt)
    Ainv, Ainvd = view2(ws, wl, W.Ainv), view2(ws, wl, W.Ainvd)
    proj, projd, Lam = view2(ws, wl, W.proj), view2(ws, wl, W.projd), view2(ws, wl, W.Lam)
    Jtr, Ptil, Ptd = view2(ws, wl, W.Jtr), view2(ws, wl, W.Ptil), view2(ws, wl, W.Ptd)
    svs, pt = view1(ws, wl, W.svs), view1(ws, wl, W.pt)
    d = A.shape[1]
    s = 0.0
    for c in range(d):
        s += A[0, c] * A[0, c]
    sig = np.sqrt(s)
    svs[o] = sig
    k = retained_scalar(sig, tol, False, 0)
    if k != 1:
        return k
    active_col[o] = 1
    inv = 1.0 / sig
    ad = 0.0
    for c in range(d):
        vc = A[0, c] * inv
        Vt[0, c] = vc
        Ainv[c, o] = vc * inv
        ad += A[0, c] * Ad[0, c]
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
    return k


@jit
def _block_svd(ws, wl, i, n, o, order):
    """The SVD of block i's A (n rows) into U, S (``Sv``), Vt and its singular values into
    svs[o..]; returns their number. n <= d: the Gram-matrix Jacobi SVD (:func:`~.linalg.
    gram_svd`) warm-started from Uw's block i where uval[i] is 1 (kept for the next call);
    more rows than dofs: LAPACK (U square: the cut directions include U's n - d null
    directions, singular value 0)."""
    A, U, Vt = view2(ws, wl, W.A), view2(ws, wl, W.U), view2(ws, wl, W.Vt)
    S, svs = view1(ws, wl, W.Sv), view1(ws, wl, W.svs)
    d = A.shape[1]
    if n <= d:
        Uw, uval = view2(ws, wl, W.Uw), view1(ws, wl, W.uval)
        nmax = Uw.shape[1]
        Ui = Uw[i * nmax:(i + 1) * nmax]
        gw = (view2(ws, wl, W.Hw), view1(ws, wl, W.nrm), view2(ws, wl, W.Ucp), order,
              view2(ws, wl, W.Bw))
        gram_svd(A, n, Ui, S, Vt, uval[i] == 1.0, gw)
        uval[i] = 1.0 if np.isfinite(S[0]) else 0.0  # a warm start for the next call
        for a in range(n):
            for j in range(n):
                U[a, j] = Ui[a, j]
        ns = n
    else:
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
    return ns


@jit
def _hard_block(ws, wl, n, k, o):
    """A block of n > 1 rows at o with k > 0 directions retained: Ainv[:, s] = (Vk / Sk)
    Uk^T, Jtr's rows U_k S_k V_k^T, proj = U_k U_k^T and Lam = U_k S_k^-2 U_k^T (its
    diagonal block), their rates (:func:`~.rates.block_rate`), and P~ -= V_k V_k^T. The
    factors Vt/S, U S and S^2 are formed once (the same roundings as forming them inside the
    sums), the sums run in the same order."""
    U, Vt, S = view2(ws, wl, W.U), view2(ws, wl, W.Vt), view1(ws, wl, W.Sv)
    Vs, US, SS = view2(ws, wl, W.Vs), view2(ws, wl, W.US), view1(ws, wl, W.SS)
    Ainv, Jtr, pt = view2(ws, wl, W.Ainv), view2(ws, wl, W.Jtr), view1(ws, wl, W.pt)
    proj, Lam = view2(ws, wl, W.proj), view2(ws, wl, W.Lam)
    Ptil, E1 = view2(ws, wl, W.Ptil), view2(ws, wl, W.E1)
    d = Vt.shape[1]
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
    block_rate(ws, wl, n, k, o)
    np.dot(Vt[:k].T, Vt[:k], E1)  # V_k V_k^T
    for a in range(d):
        for c in range(d):
            Ptil[a, c] -= E1[a, c]


@jit
def _finish(buf, active_col):
    """Jbar^+ = L^{-T} Ainv and its rate Wd Ainv + LiT Ainvd into the output (inactive
    columns exactly 0)."""
    ws, wl = buf.ws, buf.wlay
    Jp, Jpd = view2(buf.out, buf.olay, O.Jbar_pinv), view2(buf.out, buf.olay, O.Jp_dot)
    LiT, Wd = view2(ws, wl, W.Linv_T), view2(ws, wl, W.Wd)
    Ainv, Ainvd = view2(ws, wl, W.Ainv), view2(ws, wl, W.Ainvd)
    d, m = Jp.shape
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
