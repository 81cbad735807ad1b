"""Compiled (numba) kernels of the hot path: the same mathematics as the numpy reference.

:func:`decompose_kernel` is :func:`vmsctl.hierarchy.decompose` in one compiled function
(``tests/test_fast_path.py`` holds the two equal to 1e-10 on random states). Compilation is
cached on disk (``cache=True``, in ``__pycache__``), so only the first run in a fresh checkout
pays it (measured by ``python -m benchmarks.perf``).
"""

from __future__ import annotations

import numpy as np

try:
    import numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - numba is a declared dependency
    HAVE_NUMBA = False

__all__ = ["HAVE_NUMBA", "decompose_kernel", "fused_evaluate", "fused_layout"]


if HAVE_NUMBA:
    _jit = numba.njit(cache=True, fastmath=False)
else:  # pragma: no cover
    def _jit(f):
        return f


@_jit
def _retained(S, ns, tol, use_ranks, rank_in):
    """How many of the ns singular values S[:ns] a task keeps: the frozen rank if given,
    else those >= tol (the cut-off rule of vmsctl.hierarchy)."""
    if use_ranks:
        return rank_in
    k = 0
    for j in range(ns):
        if S[j] >= tol:
            k += 1
    return k


@_jit
def _retained_scalar(sig, tol, use_ranks, rank_in):
    """The same rule for a scalar task of singular value sig (a frozen rank 1 needs sig > 0)."""
    if use_ranks:
        return 1 if (rank_in > 0 and sig > 0) else 0
    return 1 if sig >= tol else 0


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
            k = _retained_scalar(sig, tol, use_ranks, ranks_in[i])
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
            k = _retained(S, ns, tol, use_ranks, ranks_in[i])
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


# =====================================================================================
# The fused evaluation (controller backend ``numba``): everything after MuJoCo's own
# position/velocity stages, in one compiled call. Same mathematics as the numpy reference
# path of :class:`vmsctl.controller.HierarchicalController` (held equal to 1e-10 by
# tests/test_fast_path.py); only the order of floating-point operations differs:
#
# - body/site/geom Jacobians and their time derivatives are MuJoCo's ``mj_jac`` /
#   ``mj_jacDot`` formulas (engine_core_util.c) on ``cdof``, ``cdof_dot``, ``cvel``,
#   ``subtree_com`` over each body's dof chain (checked against MuJoCo to 1e-12);
# - the SVD of each task block (n x d, n <= d) is a Jacobi eigen-decomposition of its Gram
#   matrix (n x n);
# - the rates along the flow (Jbar^+_dot, (Jbar Jbar^+)_dot, v_r_dot) are the analytic ones of
#   vmsctl.hierarchy.decomposition_rate, computed in the same pass as the decomposition;
# - Gamma and Delta are never formed: the laws need (Gamma_d + a Delta_d) v_r +
#   (Gamma_s + a Delta_nd) v_x = H_d (v_r - v_x) + H v_x with H = Jbar^+T (K Jbar^+ +
#   M Jbar^+_dot), K = C (+ D), i.e. matrix-vector products only; likewise Jbar = Jtr L^T is
#   applied as Jtr (L^T zeta) and L (Jtr^T F); T^{-1} xd_dot is a block forward substitution.
# =====================================================================================

# task kinds / reference kinds of the fused path's task table
TASK_JOINT, TASK_POS, TASK_ORI, TASK_POSE = 0, 1, 2, 3
REF_CONST, REF_SIN = 0, 1
# sliding terms
SLIDE_NONE, SLIDE_SGN, SLIDE_SAT = 0, 1, 2
# status codes of fused_evaluate
OK, ERR_M_NOT_PD, ALLOC_FALLBACK = 0, 1, 2

@_jit
def _chol(A, L):
    """Lower Cholesky factor of A into L; False if A is not (numerically) positive definite."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:  # also catches NaN
            return False
        ljj = np.sqrt(s)
        L[j, j] = ljj
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / ljj
        for i in range(j):
            L[i, j] = 0.0
    return True


@_jit
def _inv_lower_T(L, W):
    """W = L^{-T} (upper triangular) for lower-triangular L."""
    n = L.shape[0]
    # X = L^{-1} column by column (forward substitution), W = X^T
    for j in range(n):
        for i in range(n):
            W[j, i] = 0.0
        W[j, j] = 1.0 / L[j, j]
        for i in range(j + 1, n):
            s = 0.0
            for k in range(j, i):
                s -= L[i, k] * W[j, k]
            W[j, i] = s / L[i, i]


@_jit
def _gram_svd(A, n, d, U, S, Vt, G, nrm, Ucp, order, warm, T):
    """A (n x d, n <= d) = U diag(S) Vt from the eigen-decomposition of the Gram matrix
    G = A A^T = U diag(S^2) U^T (cyclic Jacobi, n x n), then Vt = diag(1/S) U^T A; S
    descending. About a quarter faster than a one-sided Jacobi SVD on the rows for the task
    blocks here (n <= 6, d = 14; 3.0 vs 4.1 us measured). Singular values follow from
    eigenvalues, so a
    small one carries an absolute error of about eps S_max^2 / S (1e-14 relative at
    S_max / S = 100, far below what the cut-off or the 1e-10 backend agreement can see).
    Workspaces: G (>= n x n), nrm (>= n), Ucp (>= n x n), order (>= n, int64).

    With ``warm``, U holds an orthogonal starting basis (this block's left singular vectors
    at the previous evaluation, a nearby state in a closed loop): the rotations start from
    U^T G U, which is nearly diagonal, and converge in fewer sweeps to the same
    decomposition (equal to round-off; T (>= n x n) is then a workspace)."""
    for a in range(n):
        for b in range(a + 1):
            sacc = 0.0
            for c in range(d):
                sacc += A[a, c] * A[b, c]
            G[a, b] = sacc
            G[b, a] = sacc
    if warm:
        for a in range(n):  # T = G U
            for b in range(n):
                sacc = 0.0
                for k in range(n):
                    sacc += G[a, k] * U[k, b]
                T[a, b] = sacc
        for a in range(n):  # G = U^T T (symmetric)
            for b in range(a + 1):
                sacc = 0.0
                for k in range(n):
                    sacc += U[k, a] * T[k, b]
                G[a, b] = sacc
                G[b, a] = sacc
    else:
        for a in range(n):
            for b in range(n):
                U[a, b] = 0.0
            U[a, a] = 1.0
    for _sweep in range(60):
        rotated = False
        for p in range(n - 1):
            for q in range(p + 1, n):
                gpq = G[p, q]
                if gpq == 0.0 or abs(gpq) <= 1e-15 * np.sqrt(abs(G[p, p] * G[q, q])):
                    continue
                rotated = True
                theta = (G[q, q] - G[p, p]) / (2.0 * gpq)
                if theta >= 0.0:
                    t = 1.0 / (theta + np.sqrt(1.0 + theta * theta))
                else:
                    t = -1.0 / (-theta + np.sqrt(1.0 + theta * theta))
                cs = 1.0 / np.sqrt(1.0 + t * t)
                sn = cs * t
                # G <- R^T G R with R the (p, q) rotation [[c, s], [-s, c]]
                for k in range(n):
                    gkp = G[k, p]
                    gkq = G[k, q]
                    G[k, p] = cs * gkp - sn * gkq
                    G[k, q] = sn * gkp + cs * gkq
                for k in range(n):
                    gpk = G[p, k]
                    gqk = G[q, k]
                    G[p, k] = cs * gpk - sn * gqk
                    G[q, k] = sn * gpk + cs * gqk
                G[p, q] = 0.0
                G[q, p] = 0.0
                for k in range(n):
                    ukp = U[k, p]
                    ukq = U[k, q]
                    U[k, p] = cs * ukp - sn * ukq
                    U[k, q] = sn * ukp + cs * ukq
        if not rotated:
            break
    for i in range(n):
        nrm[i] = np.sqrt(G[i, i]) if G[i, i] > 0.0 else 0.0
    # stable descending order (as argsort(-nrm, kind="mergesort")): insertion sort
    for i in range(n):
        key = i
        j = i - 1
        while j >= 0 and nrm[order[j]] < nrm[key]:
            order[j + 1] = order[j]
            j -= 1
        order[j + 1] = key
    for i in range(n):
        for j in range(n):
            Ucp[i, j] = U[i, j]
    for jj in range(n):
        j = order[jj]
        sj = nrm[j]
        S[jj] = sj
        for i in range(n):
            U[i, jj] = Ucp[i, j]
        if sj > 0.0:
            inv = 1.0 / sj
            for c in range(d):
                sacc = 0.0
                for i in range(n):
                    sacc += Ucp[i, j] * A[i, c]
                Vt[jj, c] = sacc * inv
        else:
            for c in range(d):
                Vt[jj, c] = 0.0


@_jit
def _decomp_ws_size(m, d, nmax):
    """(float, int) workspace sizes of :func:`_decomp_fused`."""
    return (3 * m * d + 7 * d * d + 3 * d * m + 14 * nmax * d + 11 * nmax * nmax
            + 4 * nmax + d, m + nmax)


@_jit
def _decomp_fused(J, Jd, dims, offs, Mh, Md, tol, L, W, Jp, Jpd, Jtr, proj, projd, Lam,
                  rk, svs, Uw, uval, wk, wi):
    """The recursion (7)-(8) as in :func:`vmsctl.hierarchy.decompose` and, along the flow,
    its exact derivative as in :func:`vmsctl.hierarchy.decomposition_rate` (Jd = dJ/dt,
    Md = dM/dt). Writes Jbar^+ (Jp, d x m) and its derivative Jpd, Jtr (the truncated Jbar in
    y-coordinates, Jbar = Jtr L^T), proj = Jbar Jbar^+ and its derivative projd, Lambda
    (block diagonal). False if M is not positive definite.

    Uw (r, nmax, nmax): the blocks' left singular vectors, kept between calls as the next
    call's starting basis where uval (r) is 1 (:func:`_gram_svd`). Once d directions are retained,
    P = 0 and the remaining tasks have Jbar_i = 0 (rank 0, Corollary 9): they are skipped.
    wk, wi: float64 / int64 workspaces of at least :func:`_decomp_ws_size` entries.
    """
    m, d = J.shape
    r = dims.shape[0]
    if not _chol(Mh, L):
        return False
    _inv_lower_T(L, W)
    nmax = 1
    for i in range(r):
        if dims[i] > nmax:
            nmax = dims[i]
    # workspaces, carved once per call (no allocation)
    w0 = 0
    JL = wk[w0:w0 + m * d].reshape((m, d))
    w0 += m * d
    JLd = wk[w0:w0 + m * d].reshape((m, d))
    w0 += m * d
    JLt = wk[w0:w0 + m * d].reshape((m, d))
    w0 += m * d
    Ptil = wk[w0:w0 + d * d].reshape((d, d))
    w0 += d * d
    Ptd = wk[w0:w0 + d * d].reshape((d, d))
    w0 += d * d
    G = wk[w0:w0 + d * d].reshape((d, d))
    w0 += d * d
    Wd = wk[w0:w0 + d * d].reshape((d, d))
    w0 += d * d
    E1 = wk[w0:w0 + d * d].reshape((d, d))
    w0 += d * d
    w0 += d * d  # spare
    Ainv = wk[w0:w0 + d * m].reshape((d, m))
    w0 += d * m
    Ainvd = wk[w0:w0 + d * m].reshape((d, m))
    w0 += d * m
    A = wk[w0:w0 + nmax * d].reshape((nmax, d))
    w0 += nmax * d
    Ad = wk[w0:w0 + nmax * d].reshape((nmax, d))
    w0 += nmax * d
    Xd = wk[w0:w0 + nmax * d].reshape((nmax, d))
    w0 += nmax * d
    Vt = wk[w0:w0 + nmax * d].reshape((nmax, d))
    w0 += nmax * d
    w0 += nmax * d  # spare
    Vs = wk[w0:w0 + nmax * d].reshape((nmax, d))
    w0 += nmax * d
    Qd = wk[w0:w0 + nmax * d].reshape((nmax, d))  # Q^T of the note below (n x d)
    w0 += nmax * d
    w0 += nmax * d  # spare
    U = wk[w0:w0 + nmax * nmax].reshape((nmax, nmax))
    w0 += nmax * nmax
    US = wk[w0:w0 + nmax * nmax].reshape((nmax, nmax))
    w0 += nmax * nmax
    Ucp = wk[w0:w0 + nmax * nmax].reshape((nmax, nmax))
    w0 += nmax * nmax
    w0 += nmax * nmax  # spare
    Yw = wk[w0:w0 + nmax * nmax].reshape((nmax, nmax))
    w0 += nmax * nmax
    Bw = wk[w0:w0 + nmax * nmax].reshape((nmax, nmax))
    w0 += nmax * nmax
    Hw = wk[w0:w0 + nmax * nmax].reshape((nmax, nmax))
    w0 += nmax * nmax
    S = wk[w0:w0 + nmax]
    w0 += nmax
    SS = wk[w0:w0 + nmax]
    w0 += nmax
    nrm = wk[w0:w0 + nmax]
    w0 += nmax
    w0 += nmax  # spare
    pt = wk[w0:w0 + d]
    w0 += d
    fw = wk[w0:w0 + 6 * nmax * d + d * d + 4 * nmax * nmax]  # _block_rate's
    active_col = wi[:m]
    order = wi[m:m + nmax]
    # JL = J L^{-T} (the larger products go to BLAS: several times faster than loops here)
    np.dot(J, W, JL)
    # the Cholesky factor's rate: G = L^{-1} Md L^{-T} = W^T Md W, L_dot = L Phi with
    # Phi = tril(G) - diag(G) / 2, so (L^{-T})_dot = Wd = -W Phi^T (upper triangular)
    np.dot(Md, W, E1)
    np.dot(W.T, E1, G)
    for a in range(d):  # G -> Phi
        G[a, a] *= 0.5
        for c in range(a + 1, d):
            G[a, c] = 0.0
    np.dot(W, G.T, Wd)
    for a in range(d):
        for c in range(d):
            Wd[a, c] = -Wd[a, c]
    # JLd = Jd W + J Wd
    np.dot(Jd, W, JLd)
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
        if removed >= d:  # P_{i-1} = 0: Jbar_i = 0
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
        if n == 1:
            s = 0.0
            for c in range(d):
                s += A[0, c] * A[0, c]
            sig = np.sqrt(s)
            svs[o] = sig
            k = _retained_scalar(sig, tol, False, 0)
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
                for a in range(d):
                    va = Vt[0, a]
                    xa = A[0, a] * i2
                    pa = pt[a] * i2
                    for c in range(d):
                        Ptil[a, c] -= va * Vt[0, c]
                        Ptd[a, c] -= xa * pt[c] + pa * A[0, c]
                removed += 1
            continue
        if n <= d:
            Ui = Uw[i]
            _gram_svd(A, n, d, Ui, S, Vt, Hw, nrm, Ucp, order, uval[i] == 1.0, Bw)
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
        k = _retained(S, ns, tol, False, 0)
        rk[i] = k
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
        for c in range(d):
            for a in range(n):
                s = 0.0
                for j in range(k):
                    s += Vs[j, c] * U[a, j]
                Ainv[c, o + a] = s
        for a in range(n):
            for c in range(d):
                Jtr[o + a, c] = 0.0
            for j in range(k):
                uaj = US[a, j]
                for c in range(d):
                    Jtr[o + a, c] += uaj * Vt[j, c]
            for b in range(n):
                s1 = 0.0
                s2 = 0.0
                for j in range(k):
                    uu = U[a, j] * U[b, j]
                    s1 += uu / SS[j]
                    s2 += uu
                proj[o + a, o + b] = s2
                Lam[o + a, o + b] = s1
        _block_rate(A, Ad, U, S, Vt, n, d, k, Jtr, Ainv, Ainvd, proj, projd, Lam, Ptd, o,
                    Xd, Qd, Yw, Bw, Hw, fw)
        np.dot(Vt[:k].T, Vt[:k], E1)  # V_k V_k^T
        for a in range(d):
            for c in range(d):
                Ptil[a, c] -= E1[a, c]
        removed += k
    # Jbar^+ = L^{-T} Ainv and its rate Wd Ainv + W Ainvd (inactive columns exactly 0)
    np.dot(W, Ainv, Jp)
    np.dot(Wd, Ainv, Jpd)
    np.dot(W, Ainvd, Ainv)  # Ainv is free now: W Ainvd
    for rr in range(d):
        for col in range(m):
            if active_col[col] == 0:
                Jp[rr, col] = 0.0
                Jpd[rr, col] = 0.0
            else:
                Jpd[rr, col] += Ainv[rr, col]
    return True


@_jit
def _block_rate(A, Ad, U, S, Vt, n, d, k, Jtr, Ainv, Ainvd, proj, projd, Lam, Ptd, o,
                Xd, Qd, Y, B, H, fw):
    """The rates of one task block (n > 1, rank k > 0) at rows/columns o..o+n, as in
    :func:`vmsctl.hierarchy.decomposition_rate`: X = U_k S_k V_k^T (Jtr rows), X^+ (Ainv
    columns), Pi_U = X X^+ (proj block), Lambda_i = X^+T X^+ (Lam block).

    X_dot (:func:`vmsctl.hierarchy._truncated_rate`), Z = X_dot X^+ (n x n), Q = X_dot^T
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
    w = 0
    Xp = fw[w:w + d * n].reshape((d, n))
    w += d * n
    Xdc = fw[w:w + n * d].reshape((n, d))
    w += n * d
    Qc = fw[w:w + n * d].reshape((n, d))
    w += n * d
    Q2 = fw[w:w + n * d].reshape((n, d))
    w += n * d
    Xr = fw[w:w + n * d].reshape((n, d))
    w += n * d
    Xpd = fw[w:w + d * n].reshape((d, n))
    w += d * n
    Ec = fw[w:w + d * d].reshape((d, d))
    w += d * d
    Zc = fw[w:w + n * n].reshape((n, n))
    w += n * n
    Lb = fw[w:w + n * n].reshape((n, n))
    w += n * n
    Hc = fw[w:w + n * n].reshape((n, n))
    w += n * n
    XQ = fw[w:w + n * n].reshape((n, n))
    w += n * n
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
    np.dot(Xr, Qc.T, XQ)  # X Q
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
            Ainvd[c, o + b] = Xpd[c, b] + Qc[b, c]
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
    for a in range(d):
        for c in range(a, d):
            e = Ec[a, c] + Ec[c, a]
            Ptd[a, c] -= e
            if c != a:
                Ptd[c, a] -= e


@_jit
def _ref_eval(kind, tfp, ti, t, out, o, n):
    """x_d(t) into out[o:o+n]; tfp[ti] = [x0 (n), a (n), w]."""
    if kind == REF_CONST:
        for j in range(n):
            out[o + j] = tfp[ti, j]
    else:
        sw = np.sin(tfp[ti, 2 * n] * t)
        for j in range(n):
            out[o + j] = tfp[ti, j] + tfp[ti, n + j] * sw


@_jit
def _ref_vel(kind, tfp, ti, t, out, o, n):
    if kind == REF_CONST:
        for j in range(n):
            out[o + j] = 0.0
    else:
        w = tfp[ti, 2 * n]
        cw = np.cos(w * t)
        for j in range(n):
            out[o + j] = tfp[ti, n + j] * w * cw


@_jit
def _ref_acc(kind, tfp, ti, t, out, o, n):
    if kind == REF_CONST:
        for j in range(n):
            out[o + j] = 0.0
    else:
        w = tfp[ti, 2 * n]
        sw = np.sin(w * t)
        for j in range(n):
            out[o + j] = -tfp[ti, n + j] * w * w * sw


@_jit
def _jac_rows(pts, pi, lastdof, root, dof_parent, cdof, subtree_com, out, ro):
    """mj_jac of the world point pts[pi] attached to a body (its last chain dof): jp into
    out[ro:ro+3], jr into out[ro+3:ro+6] (3 x nv each). Arrays and row offsets, no views
    (a view per call costs two atomic reference-count updates)."""
    nv = out.shape[1]
    for a in range(6):
        for c in range(nv):
            out[ro + a, c] = 0.0
    o0 = pts[pi, 0] - subtree_com[root, 0]
    o1 = pts[pi, 1] - subtree_com[root, 1]
    o2 = pts[pi, 2] - subtree_com[root, 2]
    i = lastdof
    while i >= 0:
        c0, c1, c2 = cdof[i, 0], cdof[i, 1], cdof[i, 2]
        out[ro + 3, i] = c0
        out[ro + 4, i] = c1
        out[ro + 5, i] = c2
        out[ro, i] = cdof[i, 3] + (c1 * o2 - c2 * o1)
        out[ro + 1, i] = cdof[i, 4] + (c2 * o0 - c0 * o2)
        out[ro + 2, i] = cdof[i, 5] + (c0 * o1 - c1 * o0)
        i = dof_parent[i]


@_jit
def _jacdot_rows(pts, pi, body, lastdof, root, dof_parent, dof_quat, dof_body, cdof,
                 cdof_dot, cvel, subtree_com, out, ro):
    """mj_jacDot of the world point pts[pi] attached to ``body``: djp into out[ro:ro+3], djr
    into out[ro+3:ro+6]."""
    nv = out.shape[1]
    for a in range(6):
        for c in range(nv):
            out[ro + a, c] = 0.0
    o0 = pts[pi, 0] - subtree_com[root, 0]
    o1 = pts[pi, 1] - subtree_com[root, 1]
    o2 = pts[pi, 2] - subtree_com[root, 2]
    # pvel = transformSpatial(cvel[body], motion, point, com): lin -= offset x ang
    w0, w1, w2 = cvel[body, 0], cvel[body, 1], cvel[body, 2]
    p3 = cvel[body, 3] - (o1 * w2 - o2 * w1)
    p4 = cvel[body, 4] - (o2 * w0 - o0 * w2)
    p5 = cvel[body, 5] - (o0 * w1 - o1 * w0)
    i = lastdof
    while i >= 0:
        if dof_quat[i]:
            # crossMotion(cvel[dof_body], cdof)
            vb = dof_body[i]
            v0, v1, v2 = cvel[vb, 0], cvel[vb, 1], cvel[vb, 2]
            v3, v4, v5 = cvel[vb, 3], cvel[vb, 4], cvel[vb, 5]
            x0, x1, x2 = cdof[i, 0], cdof[i, 1], cdof[i, 2]
            x3, x4, x5 = cdof[i, 3], cdof[i, 4], cdof[i, 5]
            cd0 = -v2 * x1 + v1 * x2
            cd1 = v2 * x0 - v0 * x2
            cd2 = -v1 * x0 + v0 * x1
            cd3 = -v2 * x4 + v1 * x5 + (-v5 * x1 + v4 * x2)
            cd4 = v2 * x3 - v0 * x5 + (v5 * x0 - v3 * x2)
            cd5 = -v1 * x3 + v0 * x4 + (-v4 * x0 + v3 * x1)
        else:
            cd0, cd1, cd2 = cdof_dot[i, 0], cdof_dot[i, 1], cdof_dot[i, 2]
            cd3, cd4, cd5 = cdof_dot[i, 3], cdof_dot[i, 4], cdof_dot[i, 5]
        out[ro + 3, i] += cd0
        out[ro + 4, i] += cd1
        out[ro + 5, i] += cd2
        c0, c1, c2 = cdof[i, 0], cdof[i, 1], cdof[i, 2]
        t10 = cd1 * o2 - cd2 * o1
        t11 = cd2 * o0 - cd0 * o2
        t12 = cd0 * o1 - cd1 * o0
        t20 = c1 * p5 - c2 * p4
        t21 = c2 * p3 - c0 * p5
        t22 = c0 * p4 - c1 * p3
        out[ro, i] += cd3 + t10 + t20
        out[ro + 1, i] += cd4 + t11 + t21
        out[ro + 2, i] += cd5 + t12 + t22
        i = dof_parent[i]


@_jit
def _jac_point(point, lastdof, root, dof_parent, cdof, subtree_com, jp, jr):
    """mj_jac: jp, jr (3 x nv) of a world point attached to a body (its last chain dof)."""
    out = np.empty((6, jp.shape[1]))
    _jac_rows(point.reshape((1, 3)), 0, lastdof, root, dof_parent, cdof, subtree_com, out, 0)
    jp[:, :] = out[:3]
    jr[:, :] = out[3:]


@_jit
def _jacdot_point(point, body, lastdof, root, dof_parent, dof_quat, dof_body, cdof,
                  cdof_dot, cvel, subtree_com, djp, djr):
    """mj_jacDot: djp, djr (3 x nv) of a world point attached to ``body``."""
    out = np.empty((6, djp.shape[1]))
    _jacdot_rows(point.reshape((1, 3)), 0, body, lastdof, root, dof_parent, dof_quat,
                 dof_body, cdof, cdof_dot, cvel, subtree_com, out, 0)
    djp[:, :] = out[:3]
    djr[:, :] = out[3:]


@_jit
def _half_eta_minus_skew(eta, x, y, z, sw, o):
    """sw[o:o+9] = 0.5 (eta I - [v]x) row-major, v = (x, y, z): the orientation task's E
    (and, from the rates, E_dot)."""
    sw[o] = 0.5 * eta
    sw[o + 1] = 0.5 * z
    sw[o + 2] = -0.5 * y
    sw[o + 3] = -0.5 * z
    sw[o + 4] = 0.5 * eta
    sw[o + 5] = 0.5 * x
    sw[o + 6] = 0.5 * y
    sw[o + 7] = -0.5 * x
    sw[o + 8] = 0.5 * eta


@_jit
def _times_rd_t(sw, src, dst, tfp, ti, rd):
    """sw[dst:dst+9] = X Rd^T for X at sw[src:src+9], Rd row-major at tfp[ti, rd:rd+9]."""
    for a in range(3):
        for b in range(3):
            sacc = 0.0
            for k in range(3):
                sacc += sw[src + 3 * a + k] * tfp[ti, rd + 3 * b + k]
            sw[dst + 3 * a + b] = sacc


@_jit
def _stack(tasks, tfp, m, nv, t, qpos, qvel, site_xpos, site_xmat, dof_parent, dof_quat,
           dof_body, cdof, cdof_dot, cvel, subtree_com, J, Jd, err, xd, xdd, jw, jwd, sw):
    """The task stack at one state: x~ (err), J, x_d_dot (xd), and along the flow dJ/dt (Jd)
    and x_d_ddot (xdd), as the tasks' ``jacobian_dot`` / ``desired_acceleration``. ``tasks``
    rows: [kind, row, site or qposadr, dof or the site's body, lastdof of the site's body,
    rootid, refkind]. Workspaces: jw, jwd (6 x nv) the site Jacobian [jp; jr] and its rate;
    sw (>= 48) x_d (3), E (9, row-major), E Rd^T (9), E_dot (9), E_dot Rd^T (9), omega,
    omega_d."""
    for a in range(m):
        xd[a] = 0.0
        xdd[a] = 0.0
        for c in range(nv):
            J[a, c] = 0.0
            Jd[a, c] = 0.0
    for ti in range(tasks.shape[0]):
        kind, row, idx = tasks[ti, 0], tasks[ti, 1], tasks[ti, 2]
        refk = tasks[ti, 6]
        if kind == TASK_JOINT:
            _ref_eval(refk, tfp, ti, t, sw, 0, 1)
            err[row] = qpos[idx] - sw[0]
            J[row, tasks[ti, 3]] = 1.0
            _ref_vel(refk, tfp, ti, t, xd, row, 1)
            _ref_acc(refk, tfp, ti, t, xdd, row, 1)
            continue
        _jac_rows(site_xpos, idx, tasks[ti, 4], tasks[ti, 5], dof_parent, cdof,
                   subtree_com, jw, 0)
        _jacdot_rows(site_xpos, idx, tasks[ti, 3], tasks[ti, 4], tasks[ti, 5], dof_parent,
                     dof_quat, dof_body, cdof, cdof_dot, cvel, subtree_com, jwd, 0)
        ro = row
        if kind == TASK_POS or kind == TASK_POSE:
            _ref_eval(refk, tfp, ti, t, sw, 0, 3)
            for a in range(3):
                err[row + a] = site_xpos[idx, a] - sw[a]
                for c in range(nv):
                    J[row + a, c] = jw[a, c]
                    Jd[row + a, c] = jwd[a, c]
            _ref_vel(refk, tfp, ti, t, xd, row, 3)
            _ref_acc(refk, tfp, ti, t, xdd, row, 3)
            ro = row + 3
        if kind == TASK_ORI or kind == TASK_POSE:
            # q_e = q_d^* (x) q_site (mju_mat2Quat, mju_mulQuat), scalar part >= 0
            m0, m1, m2 = site_xmat[idx, 0], site_xmat[idx, 1], site_xmat[idx, 2]
            m3, m4, m5 = site_xmat[idx, 3], site_xmat[idx, 4], site_xmat[idx, 5]
            m6, m7, m8 = site_xmat[idx, 6], site_xmat[idx, 7], site_xmat[idx, 8]
            if m0 + m4 + m8 > 0:
                q0 = 0.5 * np.sqrt(1 + m0 + m4 + m8)
                q1 = 0.25 * (m7 - m5) / q0
                q2 = 0.25 * (m2 - m6) / q0
                q3 = 0.25 * (m3 - m1) / q0
            elif m0 > m4 and m0 > m8:
                q1 = 0.5 * np.sqrt(1 + m0 - m4 - m8)
                q0 = 0.25 * (m7 - m5) / q1
                q2 = 0.25 * (m1 + m3) / q1
                q3 = 0.25 * (m2 + m6) / q1
            elif m4 > m8:
                q2 = 0.5 * np.sqrt(1 - m0 + m4 - m8)
                q0 = 0.25 * (m2 - m6) / q2
                q1 = 0.25 * (m1 + m3) / q2
                q3 = 0.25 * (m5 + m7) / q2
            else:
                q3 = 0.5 * np.sqrt(1 - m0 - m4 + m8)
                q0 = 0.25 * (m3 - m1) / q3
                q1 = 0.25 * (m2 + m6) / q3
                q2 = 0.25 * (m5 + m7) / q3
            nq = np.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
            if nq < 1e-15:
                q0, q1, q2, q3 = 1.0, 0.0, 0.0, 0.0
            elif abs(nq - 1.0) > 1e-15:
                ni = 1.0 / nq
                q0 *= ni
                q1 *= ni
                q2 *= ni
                q3 *= ni
            # quat_d at tfp[ti, ko:ko+4], Rd (row-major) at tfp[ti, ko+4:ko+13]
            ko = 7 if kind == TASK_POSE else 0
            a0, a1 = tfp[ti, ko], -tfp[ti, ko + 1]
            a2, a3 = -tfp[ti, ko + 2], -tfp[ti, ko + 3]
            e0 = a0 * q0 - a1 * q1 - a2 * q2 - a3 * q3
            e1 = a0 * q1 + a1 * q0 + a2 * q3 - a3 * q2
            e2 = a0 * q2 - a1 * q3 + a2 * q0 + a3 * q1
            e3 = a0 * q3 + a1 * q2 - a2 * q1 + a3 * q0
            if e0 < 0:
                e0, e1, e2, e3 = -e0, -e1, -e2, -e3
            err[ro] = e1
            err[ro + 1] = e2
            err[ro + 2] = e3
            # J = E Rd^T jr, E = 0.5 (eta I - [eps]x) at sw[3:12], E Rd^T at sw[12:21]
            _half_eta_minus_skew(e0, e1, e2, e3, sw, 3)
            _times_rd_t(sw, 3, 12, tfp, ti, ko + 4)
            for a in range(3):
                r0, r1, r2 = sw[12 + 3 * a], sw[13 + 3 * a], sw[14 + 3 * a]
                for c in range(nv):
                    J[ro + a, c] = r0 * jw[3, c] + r1 * jw[4, c] + r2 * jw[5, c]
                xd[ro + a] = 0.0
            # the rate (tasks._orientation_rates): omega = jr zeta (world), omega_d =
            # Rd^T omega, eps_dot = E omega_d, eta_dot = -eps . omega_d / 2,
            # E_dot = 0.5 (eta_dot I - [eps_dot]x), J_dot = E_dot Rd^T jr + E Rd^T jr_dot
            for a in range(3):
                sacc = 0.0
                for c in range(nv):
                    sacc += jw[3 + a, c] * qvel[c]
                sw[39 + a] = sacc
            for k in range(3):
                sw[42 + k] = (tfp[ti, ko + 4 + k] * sw[39] + tfp[ti, ko + 7 + k] * sw[40]
                              + tfp[ti, ko + 10 + k] * sw[41])
            ed1 = sw[3] * sw[42] + sw[4] * sw[43] + sw[5] * sw[44]
            ed2 = sw[6] * sw[42] + sw[7] * sw[43] + sw[8] * sw[44]
            ed3 = sw[9] * sw[42] + sw[10] * sw[43] + sw[11] * sw[44]
            ed0 = -0.5 * (e1 * sw[42] + e2 * sw[43] + e3 * sw[44])
            _half_eta_minus_skew(ed0, ed1, ed2, ed3, sw, 21)  # E_dot at sw[21:30]
            _times_rd_t(sw, 21, 30, tfp, ti, ko + 4)  # E_dot Rd^T at sw[30:39]
            for a in range(3):
                r0, r1, r2 = sw[12 + 3 * a], sw[13 + 3 * a], sw[14 + 3 * a]
                p0, p1, p2 = sw[30 + 3 * a], sw[31 + 3 * a], sw[32 + 3 * a]
                for c in range(nv):
                    Jd[ro + a, c] = (p0 * jw[3, c] + p1 * jw[4, c] + p2 * jw[5, c]
                                     + r0 * jwd[3, c] + r1 * jwd[4, c] + r2 * jwd[5, c])


@_jit
def _ref_velocity(dims, offs, proj, projd, Jp, Jpd, J, Jd, err, xd, xdd, qvel, Kp, vr,
                  vrdot, wv):
    """v_r = P (y - K_p P x~), y = T^{-1} x_d_dot by block forward substitution
    (T_ij = J_i Jbar_j^+ below the diagonal blocks), and its rate along the flow as in
    :meth:`vmsctl.controller.HierarchicalController._rates`:
    v_r_dot = P_dot (y - K_p P x~) + P (y_dot - K_p (P_dot x~ + P x~_dot)), with
    y_dot_i = x_d_ddot_i - J_dot_i z_i - J_i z_dot_i (z_i = sum_j<i Jbar_j^+ y_j) and
    x~_dot = J zeta - x_d_dot. Workspace wv (>= 7 m + 2 d)."""
    m = err.shape[0]
    d = J.shape[1]
    r = dims.shape[0]
    y = wv[:m]
    yd = wv[m:2 * m]
    pe = wv[2 * m:3 * m]
    ped = wv[3 * m:4 * m]
    kpe = wv[4 * m:5 * m]
    kped = wv[5 * m:6 * m]
    ed = wv[6 * m:7 * m]
    z = wv[7 * m:7 * m + d]
    zd = wv[7 * m + d:7 * m + 2 * d]
    for a in range(m):
        y[a] = 0.0
        yd[a] = 0.0
    anyxd = False
    for a in range(m):
        if xd[a] != 0.0 or xdd[a] != 0.0:
            anyxd = True
            break
    if anyxd:
        for c in range(d):  # z = sum_j<i Jbar_j^+ y_j and its rate
            z[c] = 0.0
            zd[c] = 0.0
        for i in range(r):
            o, n = offs[i], dims[i]
            for a in range(n):
                s = xd[o + a]
                sd = xdd[o + a]
                for c in range(d):
                    s -= J[o + a, c] * z[c]
                    sd -= Jd[o + a, c] * z[c] + J[o + a, c] * zd[c]
                y[o + a] = s
                yd[o + a] = sd
            for a in range(n):
                ya = y[o + a]
                yda = yd[o + a]
                for c in range(d):
                    z[c] += Jp[c, o + a] * ya
                    zd[c] += Jpd[c, o + a] * ya + Jp[c, o + a] * yda
    for a in range(m):
        sacc = -xd[a]
        for c in range(d):
            sacc += J[a, c] * qvel[c]
        ed[a] = sacc
    for i in range(r):
        o, n = offs[i], dims[i]
        for a in range(n):
            s = 0.0
            sd = 0.0
            for b in range(n):
                s += proj[o + a, o + b] * err[o + b]
                sd += projd[o + a, o + b] * err[o + b] + proj[o + a, o + b] * ed[o + b]
            pe[o + a] = s
            ped[o + a] = sd
    for a in range(m):
        s1 = 0.0
        s2 = 0.0
        for b in range(m):
            s1 += Kp[a, b] * pe[b]
            s2 += Kp[a, b] * ped[b]
        kpe[a] = s1
        kped[a] = s2
    for i in range(r):
        o, n = offs[i], dims[i]
        for a in range(n):
            s = 0.0
            sd = 0.0
            for b in range(n):
                w = y[o + b] - kpe[o + b]
                s += proj[o + a, o + b] * w
                sd += projd[o + a, o + b] * w + proj[o + a, o + b] * (yd[o + b] - kped[o + b])
            vr[o + a] = s
            vrdot[o + a] = sd


def fused_layout(nv, m, nu):
    """Offsets of the fused evaluation's flat output buffer: name -> (start, size)."""
    sizes = (("tau", nv), ("u", nu), ("achieved", nv), ("residual", nv), ("saturated", nu),
             ("error", m), ("s", m), ("v", m), ("v_r", m), ("vr_dot", m), ("J", m * nv),
             ("M", nv * nv), ("B", nv * nu), ("Jbar_pinv", nv * m), ("Jp_dot", nv * m),
             ("C", nv * nv), ("D", nv * nv), ("g", nv))
    out, o = {}, 0
    for name, n in sizes:
        out[name] = (o, n)
        o += n
    out["size"] = (o, 0)
    return out


@_jit
def _model_terms(bodies, bfp, dof_parent, dof_quat, dof_body, geoms, gfp, boxes, bxfp,
                 grav_on, gvec, qvel, xipos, ximat, cdof, cdof_dot, cvel, subtree_com,
                 geom_xpos, C, g, D):
    """C, g, D (see :func:`_model_terms_ws`), allocating its workspaces."""
    nv = qvel.shape[0]
    nb = bodies.shape[0]
    ns = geoms.shape[0] + boxes.shape[0]
    _model_terms_ws(bodies, bfp, dof_parent, dof_quat, dof_body, geoms, gfp, boxes, bxfp,
                    grav_on, gvec, qvel, xipos, ximat, cdof, cdof_dot, cvel, subtree_com,
                    geom_xpos, C, g, D, np.empty((6 * nb, nv)), np.empty((6 * nb, nv)),
                    np.empty((6 * ns, nv)), np.empty((2, 3, 3)))


@_jit
def _model_terms_ws(bodies, bfp, dof_parent, dof_quat, dof_body, geoms, gfp, boxes, bxfp,
                    grav_on, gvec, qvel, xipos, ximat, cdof, cdof_dot, cvel, subtree_com,
                    geom_xpos, C, g, D, P, Q, S, I3):
    """C (body sum, see vmsctl.dynamics), g (gravity minus buoyancy) and D_lin.

    As the numpy reference does, C = P^T Q with the per-body rows P_b = [m Jp; Jr],
    Q_b = [dJp; I_w dJr + [w]x I_w Jr] stacked, and D = S^T S with S_g = [sqrt(b_lin) Jp;
    sqrt(b_ang) Jr] (one matrix product each). Workspaces P, Q (6 nb x nv), S (6 (ngeom +
    nbox) x nv), I3 (2 x 3 x 3); every row of P, Q, S is written."""
    nv = qvel.shape[0]
    nb = bodies.shape[0]
    Iw = I3[0]
    WI = I3[1]
    for a in range(nv):
        g[a] = 0.0
    for bi in range(nb):
        b, last, root = bodies[bi, 0], bodies[bi, 1], bodies[bi, 2]
        mass = bfp[bi, 0]
        o = 6 * bi
        _jac_rows(xipos, b, last, root, dof_parent, cdof, subtree_com, P, o)
        _jacdot_rows(xipos, b, b, last, root, dof_parent, dof_quat, dof_body, cdof, cdof_dot,
                      cvel, subtree_com, Q, o)
        # world inertia R diag(I) R^T and [w]x Iw
        for a in range(3):
            for c in range(3):
                Iw[a, c] = (ximat[b, 3 * a] * bfp[bi, 1] * ximat[b, 3 * c] +
                            ximat[b, 3 * a + 1] * bfp[bi, 2] * ximat[b, 3 * c + 1] +
                            ximat[b, 3 * a + 2] * bfp[bi, 3] * ximat[b, 3 * c + 2])
        w0 = 0.0
        w1 = 0.0
        w2 = 0.0
        for c in range(last + 1):
            w0 += P[o + 3, c] * qvel[c]
            w1 += P[o + 4, c] * qvel[c]
            w2 += P[o + 5, c] * qvel[c]
        for c in range(3):
            WI[0, c] = -w2 * Iw[1, c] + w1 * Iw[2, c]
            WI[1, c] = w2 * Iw[0, c] - w0 * Iw[2, c]
            WI[2, c] = -w1 * Iw[0, c] + w0 * Iw[1, c]
        wg = bfp[bi, 4]
        for c in range(last + 1):
            d0, d1, d2 = Q[o + 3, c], Q[o + 4, c], Q[o + 5, c]
            r0, r1, r2 = P[o + 3, c], P[o + 4, c], P[o + 5, c]
            for a in range(3):
                Q[o + 3 + a, c] = (Iw[a, 0] * d0 + Iw[a, 1] * d1 + Iw[a, 2] * d2
                                   + WI[a, 0] * r0 + WI[a, 1] * r1 + WI[a, 2] * r2)
            if grav_on:
                g[c] -= wg * (P[o, c] * gvec[0] + P[o + 1, c] * gvec[1] + P[o + 2, c] * gvec[2])
            P[o, c] *= mass
            P[o + 1, c] *= mass
            P[o + 2, c] *= mass
    np.dot(P.T, Q, C)
    # linear damping: geoms (ellipsoid model) at their centres, boxes at the body COM
    ng = geoms.shape[0]
    nx = boxes.shape[0]
    for gi in range(ng + nx):
        o = 6 * gi
        if gi < ng:
            last, root = geoms[gi, 2], geoms[gi, 3]
            bl, ba = gfp[gi, 0], gfp[gi, 1]
            _jac_rows(geom_xpos, geoms[gi, 0], last, root, dof_parent, cdof, subtree_com,
                       S, o)
        else:
            last, root = boxes[gi - ng, 2], boxes[gi - ng, 3]
            bl, ba = bxfp[gi - ng, 0], bxfp[gi - ng, 1]
            _jac_rows(xipos, boxes[gi - ng, 0], last, root, dof_parent, cdof, subtree_com,
                       S, o)
        sl, sa = np.sqrt(bl), np.sqrt(ba)
        for c in range(last + 1):
            for a in range(3):
                S[o + a, c] *= sl
                S[o + 3 + a, c] *= sa
    np.dot(S.T, S, D)


@_jit
def _matvec(A, x, y):
    """y = A x (row-major A, sums in column order)."""
    for a in range(A.shape[0]):
        sacc = 0.0
        for c in range(A.shape[1]):
            sacc += A[a, c] * x[c]
        y[a] = sacc


@_jit
def _matvec2(A, x, B, z, y):
    """y = A x + B z."""
    for a in range(A.shape[0]):
        s1 = 0.0
        for c in range(A.shape[1]):
            s1 += A[a, c] * x[c]
        s2 = 0.0
        for c in range(B.shape[1]):
            s2 += B[a, c] * z[c]
        y[a] = s1 + s2


@_jit
def fused_ws_size(nv, m, nu, r, nmax, nb, ns):
    """Float workspace entries :func:`fused_evaluate` uses (it allocates if given fewer)."""
    nwk, _ = _decomp_ws_size(m, nv, nmax)
    return (nwk + 12 * nb * nv + 6 * ns * nv + 18 + 12 * nv + 48 + 4 * m * nv
            + 7 * m + 2 * nv + 6 * nv * nv + 3 * m * m + r * nmax * nmax + r + 9 * m + 9 * nv)


@_jit
def fused_evaluate(ip, fsc, dims, offs, tasks, tfp, Kp, Kd, Ks,
                   bodies, bfp, dof_parent, dof_quat, dof_body, geoms, gfp, boxes, bxfp,
                   actfp, t, qpos, qvel, M0, xipos, ximat, cdof, cdof_dot, cvel, subtree_com,
                   site_xpos, site_xmat, geom_xpos, act_moment, m_rownnz, m_rowadr, m_colind,
                   out, ranks_out, ws):
    """One controller evaluation (see the section comment). Returns a status code.

    ws: a float64 workspace of at least :func:`fused_ws_size` entries, zeroed when created and
    then kept: it carries the SVD starting bases from one call to the next (round-off only,
    see :func:`_gram_svd`); a smaller one (e.g. empty) is replaced by a fresh zeroed one."""
    hydro, slide, use_vr, grav_on, fast_alloc = ip[0], ip[1], ip[2], ip[3], ip[4]
    s_I, s_C, tol, eps = fsc[0], fsc[1], fsc[3], fsc[4]
    gvec = fsc[5:8]
    nv = qvel.shape[0]
    m = Kp.shape[0]
    nu = actfp.shape[1]
    r = dims.shape[0]
    nb = bodies.shape[0]
    ns = geoms.shape[0] + boxes.shape[0]
    nmax = 1
    for i in range(r):
        if dims[i] > nmax:
            nmax = dims[i]
    need = fused_ws_size(nv, m, nu, r, nmax, nb, ns)
    if ws.shape[0] < need:
        ws = np.zeros(need)
    nwk, nwi = _decomp_ws_size(m, nv, nmax)
    w0 = 0
    wk = ws[w0:w0 + nwk]
    w0 += nwk
    Pw = ws[w0:w0 + 6 * nb * nv].reshape((6 * nb, nv))
    w0 += 6 * nb * nv
    Qw = ws[w0:w0 + 6 * nb * nv].reshape((6 * nb, nv))
    w0 += 6 * nb * nv
    Sw = ws[w0:w0 + 6 * ns * nv].reshape((6 * ns, nv))
    w0 += 6 * ns * nv
    I3 = ws[w0:w0 + 18].reshape((2, 3, 3))
    w0 += 18
    jw6 = ws[w0:w0 + 6 * nv].reshape((6, nv))
    w0 += 6 * nv
    jwd6 = ws[w0:w0 + 6 * nv].reshape((6, nv))
    w0 += 6 * nv
    sw = ws[w0:w0 + 48]
    w0 += 48
    Jtr = ws[w0:w0 + m * nv].reshape((m, nv))
    w0 += m * nv
    Jd = ws[w0:w0 + m * nv].reshape((m, nv))
    w0 += m * nv
    KJ = ws[w0:w0 + nv * m].reshape((nv, m))
    w0 += nv * m
    KJt = ws[w0:w0 + nv * m].reshape((nv, m))
    w0 += nv * m
    wv = ws[w0:w0 + 7 * m + 2 * nv]  # _ref_velocity's workspace
    w0 += 7 * m + 2 * nv
    L = ws[w0:w0 + nv * nv].reshape((nv, nv))
    w0 += nv * nv
    W = ws[w0:w0 + nv * nv].reshape((nv, nv))
    w0 += nv * nv
    K = ws[w0:w0 + nv * nv].reshape((nv, nv))
    w0 += nv * nv
    LG = ws[w0:w0 + nv * nv].reshape((nv, nv))
    w0 += nv * nv
    Md = ws[w0:w0 + nv * nv].reshape((nv, nv))
    w0 += nv * nv
    G = ws[w0:w0 + nv * nv].reshape((nv, nv))
    w0 += nv * nv
    proj = ws[w0:w0 + m * m].reshape((m, m))
    w0 += m * m
    projd = ws[w0:w0 + m * m].reshape((m, m))
    w0 += m * m
    Lam = ws[w0:w0 + m * m].reshape((m, m))
    w0 += m * m
    Uw = ws[w0:w0 + r * nmax * nmax].reshape((r, nmax, nmax))
    w0 += r * nmax * nmax
    uval = ws[w0:w0 + r]  # 1: Uw[i] is a valid warm start (the workspace starts zeroed)
    w0 += r
    xd = ws[w0:w0 + m]
    w0 += m
    xdd = ws[w0:w0 + m]
    w0 += m
    svs = ws[w0:w0 + m]
    w0 += m
    F = ws[w0:w0 + m]
    w0 += m
    ps = ws[w0:w0 + m]
    w0 += m
    kds = ws[w0:w0 + m]
    w0 += m
    phi = ws[w0:w0 + m]
    w0 += m
    pphi = ws[w0:w0 + m]
    w0 += m
    kss = ws[w0:w0 + m]
    w0 += m
    ly = ws[w0:w0 + nv]
    w0 += nv
    w0 += nv  # spare
    w0 += nv  # spare
    X1 = ws[w0:w0 + nv]
    w0 += nv
    w0 += nv  # spare
    w0 += nv  # spare
    Xi = ws[w0:w0 + nv]
    w0 += nv
    jf = ws[w0:w0 + nv]
    w0 += nv
    yv = ws[w0:w0 + nv]
    w0 += nv
    wi = np.empty(nwi, dtype=np.int64)
    lay_o = 0
    tau = out[lay_o:lay_o + nv]
    lay_o += nv
    u = out[lay_o:lay_o + nu]
    lay_o += nu
    achieved = out[lay_o:lay_o + nv]
    lay_o += nv
    residual = out[lay_o:lay_o + nv]
    lay_o += nv
    satur = out[lay_o:lay_o + nu]
    lay_o += nu
    err = out[lay_o:lay_o + m]
    lay_o += m
    s_ = out[lay_o:lay_o + m]
    lay_o += m
    v = out[lay_o:lay_o + m]
    lay_o += m
    vr = out[lay_o:lay_o + m]
    lay_o += m
    vrdot = out[lay_o:lay_o + m]
    lay_o += m
    J = out[lay_o:lay_o + m * nv].reshape((m, nv))
    lay_o += m * nv
    Mh = out[lay_o:lay_o + nv * nv].reshape((nv, nv))
    lay_o += nv * nv
    B = out[lay_o:lay_o + nv * nu].reshape((nv, nu))
    lay_o += nv * nu
    Jp = out[lay_o:lay_o + nv * m].reshape((nv, m))
    lay_o += nv * m
    Jpd = out[lay_o:lay_o + nv * m].reshape((nv, m))
    lay_o += nv * m
    Ch = out[lay_o:lay_o + nv * nv].reshape((nv, nv))
    lay_o += nv * nv
    D = out[lay_o:lay_o + nv * nv].reshape((nv, nv))
    lay_o += nv * nv
    g = out[lay_o:lay_o + nv]

    # ---------------------------------------------------------------- model terms
    for a in range(nv):
        for c in range(nv):
            Mh[a, c] = s_I * M0[a, c]
    _model_terms_ws(bodies, bfp, dof_parent, dof_quat, dof_body, geoms, gfp, boxes, bxfp,
                    grav_on, gvec, qvel, xipos, ximat, cdof, cdof_dot, cvel, subtree_com,
                    geom_xpos, Ch, g, D, Pw, Qw, Sw, I3)
    # M_hat_dot = s_I (C + C^T) (4b), from the plant's C before the controller's scaling
    for a in range(nv):
        for c in range(nv):
            Md[a, c] = s_I * (Ch[a, c] + Ch[c, a])
    for a in range(nv):
        for c in range(nv):
            Ch[a, c] *= s_C

    # ---------------------------------------------------------------- hierarchy and rates
    _stack(tasks, tfp, m, nv, t, qpos, qvel, site_xpos, site_xmat, dof_parent, dof_quat,
           dof_body, cdof, cdof_dot, cvel, subtree_com, J, Jd, err, xd, xdd, jw6, jwd6, sw)
    for a in range(m):
        svs[a] = 0.0
        for c in range(nv):
            Jtr[a, c] = 0.0
        for c in range(m):
            proj[a, c] = 0.0
            projd[a, c] = 0.0
            Lam[a, c] = 0.0
    rk = ranks_out
    if not _decomp_fused(J, Jd, dims, offs, Mh, Md, tol, L, W, Jp, Jpd, Jtr, proj, projd,
                         Lam, rk, svs, Uw, uval, wk, wi):
        return ERR_M_NOT_PD
    _ref_velocity(dims, offs, proj, projd, Jp, Jpd, J, Jd, err, xd, xdd, qvel, Kp, vr,
                  vrdot, wv)

    # ---------------------------------------------------------------- the law
    # v = Jbar zeta = Jtr (L^T zeta)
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
    _matvec(KJ, vx, X1)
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
    _matvec(Kd, ps, kds)
    if slide != SLIDE_NONE:
        for a in range(m):
            x = s_[a]
            if slide == SLIDE_SGN:
                phi[a] = 1.0 if x > 0 else (-1.0 if x < 0 else x)
            else:
                y = x / eps
                phi[a] = 1.0 if y > 1.0 else (-1.0 if y < -1.0 else y)
        for i in range(r):
            o, n = offs[i], dims[i]
            for a in range(n):
                s1 = 0.0
                for b in range(n):
                    s1 += proj[o + a, o + b] * phi[o + b]
                pphi[o + a] = s1
        _matvec(Ks, pphi, kss)
        for a in range(m):
            kds[a] += kss[a]
    for i in range(r):
        o, n = offs[i], dims[i]
        for a in range(n):
            s1 = 0.0
            for b in range(n):
                s1 += proj[o + a, o + b] * kds[o + b]
            F[o + a] -= s1
    # tau = g + Jbar^T F = g + L (Jtr^T F)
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

    # ---------------------------------------------------------------- allocation
    for a in range(nv):
        for c in range(nu):
            B[a, c] = 0.0
    for c in range(nu):
        adr = m_rowadr[c]
        gain = actfp[0, c]
        for k in range(m_rownnz[c]):
            B[m_colind[adr + k], c] = act_moment[adr + k] * gain
    if not fast_alloc:
        return OK
    np.dot(B, B.T, G)
    if not _chol(G, LG):
        return ALLOC_FALLBACK
    dmin = LG[0, 0]
    dmax = LG[0, 0]
    for a in range(nv):
        if LG[a, a] < dmin:
            dmin = LG[a, a]
        if LG[a, a] > dmax:
            dmax = LG[a, a]
    if dmin <= 1e-6 * dmax:
        return ALLOC_FALLBACK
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
            sacc += B[a, c] * yv[a]
        lo, hi = actfp[1, c], actfp[2, c]
        if sacc > hi:
            sacc = hi
        elif sacc < lo:
            sacc = lo
        u[c] = sacc
        satur[c] = 1.0 if (sacc >= actfp[3, c] or sacc <= actfp[4, c]) else 0.0
    for a in range(nv):
        sacc = 0.0
        for c in range(nu):
            sacc += B[a, c] * u[c]
        achieved[a] = sacc
        residual[a] = tau[a] - sacc
    return OK



# =====================================================================================
# The compiled control callback (vmsctl._callback): one RK4 stage of the closed loop —
# disturbance, M from MuJoCo's sparse inertia, the fused evaluation, allocation fallback,
# ctrl, stage-1 bookkeeping — with no Python in between. MuJoCo calls a C function pointer
# (a small numba cfunc built by vmsctl._callback) that forwards to cb_stage, compiled as a
# cached cfunc, with the address of a context: an int64 array [mjData*, offsetof(mjData,
# time), then (address, n0, n1) per array in the order of CB_ARRAYS]. cb_stage lives in this
# module so that its on-disk cache is invalidated together with the kernels it calls.
# =====================================================================================

CB_ARRAYS = (
    "ip", "fsc", "dims", "offs", "tasks", "tfp", "Kp", "Kd", "Ks", "bodies", "bfp",
    "dof_parent", "dof_quat", "dof_body", "geoms", "gfp", "boxes", "bxfp", "actfp",
    "qpos", "qvel", "M0", "xipos", "ximat", "cdof", "cdof_dot", "cvel", "subtree_com",
    "site_xpos", "site_xmat", "geom_xpos", "actuator_moment", "moment_rownnz",
    "moment_rowadr", "moment_colind", "out", "ranks", "ws", "M", "M_rownnz", "M_rowadr",
    "M_colind", "ctrl", "qfrc_applied", "xmat", "state", "last_out", "last_ranks", "u_hold",
    "err_buf", "dist", "dsc", "summary",
)
# the callback's int64 state array
CB_STAGE, CB_STATUS, CB_NEVAL, CB_CALLS, CB_SAMPLE_DUE, CB_MODE, CB_EE_ROW, CB_EE_KIND = range(8)
CB_NSTATE = 8
# CB_EE_KIND: which end-effector norms the summary holds (none, pose: position and
# orientation, position only); summary = [|x~_ee,pos|, |x~_ee,ori|, max_i |x~_i|] at stage 1
CB_EE_NONE, CB_EE_POSE, CB_EE_POS = 0, 1, 2
# CB_STATUS codes (0 = OK)
CB_ERR_M_NOT_PD, CB_ERR_WRONG_DATA = 1, 2

if HAVE_NUMBA:
    from llvmlite import ir as _ir
    from numba.core import cgutils as _cgutils
    from numba.extending import intrinsic as _intrinsic

    @_intrinsic
    def _i2p(typingctx, src):
        """int64 -> void* (an address as a pointer)."""
        def codegen(context, builder, sig, args):
            return builder.inttoptr(args[0], _cgutils.voidptr_t)
        return numba.types.voidptr(src), codegen

    @_intrinsic
    def _p2i(typingctx, src):
        """void* -> int64."""
        def codegen(context, builder, sig, args):
            return builder.ptrtoint(args[0], _ir.IntType(64))
        return numba.types.int64(src), codegen

    @_jit
    def _cf1(c, i):
        o = 2 + 3 * i
        return numba.carray(_i2p(c[o]), c[o + 1], np.float64)

    @_jit
    def _cf2(c, i):
        o = 2 + 3 * i
        return numba.carray(_i2p(c[o]), (c[o + 1], c[o + 2]), np.float64)

    @_jit
    def _ci1(c, i):
        o = 2 + 3 * i
        return numba.carray(_i2p(c[o]), c[o + 1], np.int64)

    @_jit
    def _ci2(c, i):
        o = 2 + 3 * i
        return numba.carray(_i2p(c[o]), (c[o + 1], c[o + 2]), np.int64)

    @_jit
    def _cj1(c, i):
        o = 2 + 3 * i
        return numba.carray(_i2p(c[o]), c[o + 1], np.int32)

    def cb_stage(ctx_addr, ctx_len, d_addr):
        """One callback call (one RK4 stage); see the section comment and vmsctl._callback,
        which compiles this as a cached C function (``void(int64, int64, int64)``)."""
        c = numba.carray(_i2p(ctx_addr), ctx_len, np.int64)
        st = _ci1(c, 45)
        if d_addr != c[0]:  # MuJoCo is stepping another MjData: leave it alone
            st[CB_STATUS] = CB_ERR_WRONG_DATA
            return
        t = numba.carray(_i2p(d_addr + c[1]), 1, np.float64)[0]
        st[CB_CALLS] += 1
        first = st[CB_STAGE] == 0
        st[CB_STAGE] += 1
        ctrl = _cf1(c, 42)
        if st[CB_STATUS] != 0:
            for a in range(ctrl.shape[0]):
                ctrl[a] = 0.0
            return
        # the disturbance f of (3b), body-fixed base part: qfrc = [R f_lin, f_ang, f_joints]
        qfrc = _cf1(c, 43)
        _cb_disturbance(t, _cf2(c, 50), _cf1(c, 51), _cf2(c, 44), qfrc)
        u_hold = _cf1(c, 48)
        out = _cf1(c, 35)
        ranks = _ci1(c, 36)
        dims = _ci1(c, 2)
        evaluate = st[CB_MODE] == 0 or (first and st[CB_SAMPLE_DUE] != 0)
        if evaluate:
            M0 = _cf2(c, 21)
            _cb_full_m(_cf1(c, 38), _cj1(c, 39), _cj1(c, 40), _cj1(c, 41), M0)
            ip = _ci1(c, 0)
            actfp = _cf2(c, 18)
            status = fused_evaluate(
                ip, _cf1(c, 1), dims, _ci1(c, 3), _ci2(c, 4), _cf2(c, 5), _cf2(c, 6),
                _cf2(c, 7), _cf2(c, 8), _ci2(c, 9), _cf2(c, 10), _ci1(c, 11), _ci1(c, 12),
                _ci1(c, 13), _ci2(c, 14), _cf2(c, 15), _ci2(c, 16), _cf2(c, 17), actfp, t,
                _cf1(c, 19), _cf1(c, 20), M0, _cf2(c, 22), _cf2(c, 23), _cf2(c, 24),
                _cf2(c, 25), _cf2(c, 26), _cf2(c, 27), _cf2(c, 28), _cf2(c, 29), _cf2(c, 30),
                _cf1(c, 31), _cj1(c, 32), _cj1(c, 33), _cj1(c, 34), out, ranks, _cf1(c, 37))
            st[CB_NEVAL] += 1
            if status == ERR_M_NOT_PD:
                st[CB_STATUS] = CB_ERR_M_NOT_PD
                for a in range(ctrl.shape[0]):
                    ctrl[a] = 0.0
                return
            nv = M0.shape[0]
            nu = ctrl.shape[0]
            m = _cf2(c, 6).shape[0]
            if status == ALLOC_FALLBACK:
                _cb_alloc_lstsq(out, nv, nu, m, actfp)
            for a in range(nu):
                ctrl[a] = out[nv + a]
            if first:
                last = _cf1(c, 46)
                for a in range(out.shape[0]):
                    last[a] = out[a]
                lr = _ci1(c, 47)
                for a in range(ranks.shape[0]):
                    lr[a] = ranks[a]
                for a in range(nu):
                    u_hold[a] = out[nv + a]
                _cb_summary(st, out[3 * nv + 2 * nu:3 * nv + 2 * nu + m], _cf1(c, 52))
        else:
            if first:  # sampled mode between samples: the task error for the recorder
                _cb_task_error(c, t)
                _cb_summary(st, _cf1(c, 49), _cf1(c, 52))
            for a in range(ctrl.shape[0]):
                ctrl[a] = u_hold[a]

    @_jit
    def _cb_summary(st, err, summary):
        """The recorder's per-step scalars from the stage-1 task error (see CB_EE_KIND)."""
        e = 0.0
        for a in range(err.shape[0]):
            x = abs(err[a])
            if x != x:  # NaN: the maximum is NaN (as numpy's)
                e = x
                break
            if x > e:
                e = x
        summary[2] = e
        kind = st[CB_EE_KIND]
        o = st[CB_EE_ROW]
        if kind == CB_EE_NONE:
            summary[0] = np.nan
            summary[1] = np.nan
            return
        summary[0] = np.sqrt(err[o] ** 2 + err[o + 1] ** 2 + err[o + 2] ** 2)
        if kind == CB_EE_POSE:
            summary[1] = np.sqrt(err[o + 3] ** 2 + err[o + 4] ** 2 + err[o + 5] ** 2)
        else:
            summary[1] = np.nan

    @_jit
    def _cb_task_error(c, t):
        """x~ at the current state into err_buf (J and the rest go to scratch)."""
        tasks = _ci2(c, 4)
        Kp = _cf2(c, 6)
        m = Kp.shape[0]
        qvel = _cf1(c, 20)
        nv = qvel.shape[0]
        err = _cf1(c, 49)
        J = np.empty((m, nv))
        Jd = np.empty((m, nv))
        xd = np.empty(m)
        xdd = np.empty(m)
        _stack(tasks, _cf2(c, 5), m, nv, t, _cf1(c, 19), qvel, _cf2(c, 28), _cf2(c, 29),
               _ci1(c, 11), _ci1(c, 12), _ci1(c, 13), _cf2(c, 24), _cf2(c, 25), _cf2(c, 26),
               _cf2(c, 27), J, Jd, err, xd, xdd, np.empty((6, nv)), np.empty((6, nv)),
               np.empty(48))

    @_jit
    def _cb_disturbance(t, dist, dsc, xmat, qfrc):
        """qfrc_applied from f(t) = [t >= t_start] (c + sum_k a_k sin(w_k t + p_k)) per
        component; dist = [c | a (K) | w (K) | p (K)] (nv x (1 + 3 K)); dsc = [enabled,
        t_start, base body]; the base part is body-fixed (Plant.paper_to_qfrc)."""
        nv = qfrc.shape[0]
        if dsc[0] == 0.0 or t < dsc[1]:
            for a in range(nv):
                qfrc[a] = 0.0
            return
        nk = (dist.shape[1] - 1) // 3
        f = np.empty(nv)
        for a in range(nv):
            s = dist[a, 0]
            for k in range(nk):
                s += dist[a, 1 + k] * np.sin(dist[a, 1 + nk + k] * t + dist[a, 1 + 2 * nk + k])
            f[a] = s
        b = int(dsc[2])
        for a in range(3):
            qfrc[a] = xmat[b, 3 * a] * f[0] + xmat[b, 3 * a + 1] * f[1] + xmat[b, 3 * a + 2] * f[2]
        for a in range(3, nv):
            qfrc[a] = f[a]

    @_jit
    def _cb_full_m(Ms, rownnz, rowadr, colind, M0):
        """mj_fullM: the dense inertia from MuJoCo's sparse lower triangle (d.M, CSR)."""
        nv = M0.shape[0]
        for i in range(nv):
            for j in range(nv):
                M0[i, j] = 0.0
        for i in range(nv):
            adr = rowadr[i]
            for k in range(rownnz[i]):
                j = colind[adr + k]
                v = Ms[adr + k]
                M0[i, j] = v
                M0[j, i] = v

    @_jit
    def _cb_alloc_lstsq(out, nv, nu, m, actfp):
        """The allocator's fallback (B B^T not safely invertible): u = lstsq(B, tau) with
        rcond 1e-10, clipped, then achieved / residual / saturated, in the fused layout."""
        tau = out[0:nv]
        o = 3 * nv + 2 * nu + 5 * m + m * nv + nv * nv  # fused_layout: B
        B = out[o:o + nv * nu].reshape((nv, nu))
        u = np.linalg.lstsq(B.copy(), tau.copy(), rcond=1e-10)[0]
        for a in range(nu):
            x = u[a]
            lo, hi = actfp[1, a], actfp[2, a]
            if x > hi:
                x = hi
            elif x < lo:
                x = lo
            out[nv + a] = x
            out[3 * nv + nu + a] = 1.0 if (x >= actfp[3, a] or x <= actfp[4, a]) else 0.0
        for a in range(nv):
            s = 0.0
            for k in range(nu):
                s += B[a, k] * out[nv + k]
            out[nv + nu + a] = s
            out[2 * nv + nu + a] = tau[a] - s
