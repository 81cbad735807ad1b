"""Small dense linear algebra of the kernels: Cholesky, L^{-T}, the Gram-matrix Jacobi SVD of a
task block, the singular-value cut-off, y = A x. Loops where they beat BLAS at these sizes."""

from __future__ import annotations

import numpy as np

from .jit import jit

__all__ = ["retained", "retained_scalar", "chol", "inv_lower_T", "gram_svd", "matvec",
           "gain_matvec", "gain_matvec_d", "gain_is_diagonal"]


@jit
def retained(S, ns, tol, use_ranks, rank_in):
    """How many of the ns singular values S[:ns] a task keeps: the frozen rank if given,
    else those >= tol (the cut-off rule of vmsctl.control.hierarchy)."""
    if use_ranks:
        return rank_in
    k = 0
    for j in range(ns):
        if S[j] >= tol:
            k += 1
    return k


@jit
def retained_scalar(sig, tol, use_ranks, rank_in):
    """The same rule for a scalar task of singular value sig (a frozen rank 1 needs sig > 0)."""
    if use_ranks:
        return 1 if (rank_in > 0 and sig > 0) else 0
    return 1 if sig >= tol else 0


@jit
def chol(A, L):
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


@jit
def inv_lower_T(L, W):
    """W = L^{-T} (upper triangular) for lower-triangular L: row j of W is column j of
    X = L^{-1} by forward substitution. Two rows at a time (two independent recurrences
    interleaved: about 20 % faster at 14 x 14), every entry the same operations in the same
    order as one row at a time."""
    n = L.shape[0]
    for j in range(n):
        for i in range(n):
            W[j, i] = 0.0
    j = 0
    while j < n:
        W[j, j] = 1.0 / L[j, j]
        if j + 1 == n:
            break
        j1 = j + 1
        W[j1, j1] = 1.0 / L[j1, j1]
        s = 0.0
        s -= L[j1, j] * W[j, j]
        W[j, j1] = s / L[j1, j1]
        for i in range(j1 + 1, n):
            s0 = 0.0
            for k in range(j, i):
                s0 -= L[i, k] * W[j, k]
            s1 = 0.0
            for k in range(j1, i):
                s1 -= L[i, k] * W[j1, k]
            lii = L[i, i]
            W[j, i] = s0 / lii
            W[j1, i] = s1 / lii
        j += 2


@jit
def gram_svd(A, n, d, U, S, Vt, G, nrm, Ucp, order, warm, T):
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
    UT = Ucp  # U^T during the sweeps (rows contiguous)
    for a in range(n):
        for b in range(n):
            UT[a, b] = U[b, a]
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
                # G <- R^T G R with R the (p, q) rotation [[c, s], [-s, c]]. G stays exactly
                # symmetric (it starts so), so the columns' update G R equals the rows'
                # (the same operations on the same operands): rows p, q (contiguous), copied
                # to the columns; then the new G_pp, G_qq. U's columns as rows of U^T (in
                # Ucp during the sweeps).
                for k in range(n):
                    gpk = G[p, k]
                    gqk = G[q, k]
                    G[p, k] = cs * gpk - sn * gqk
                    G[q, k] = sn * gpk + cs * gqk
                gpp = cs * G[p, p] - sn * G[p, q]
                gqq = sn * G[q, p] + cs * G[q, q]
                for k in range(n):
                    G[k, p] = G[p, k]
                    G[k, q] = G[q, k]
                G[p, p] = gpp
                G[q, q] = gqq
                G[p, q] = 0.0
                G[q, p] = 0.0
                for k in range(n):
                    ukp = UT[p, k]
                    ukq = UT[q, k]
                    UT[p, k] = cs * ukp - sn * ukq
                    UT[q, k] = sn * ukp + cs * ukq
        if not rotated:
            break
    for a in range(n):
        for b in range(n):
            U[a, b] = UT[b, a]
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
            for c in range(d):  # row by row of A (contiguous), per entry the order over i
                Vt[jj, c] = 0.0
            for i in range(n):
                uij = Ucp[i, j]
                for c in range(d):
                    Vt[jj, c] += uij * A[i, c]
            for c in range(d):
                Vt[jj, c] *= inv
        else:
            for c in range(d):
                Vt[jj, c] = 0.0


@jit
def matvec(A, x, y):
    """y = A x (row-major A, sums in column order)."""
    for a in range(A.shape[0]):
        sacc = 0.0
        for c in range(A.shape[1]):
            sacc += A[a, c] * x[c]
        y[a] = sacc



@jit
def gain_is_diagonal(K):
    """Whether the gain matrix K has no nonzero entry off its diagonal (counted with
    branch-free integer sums, which LLVM vectorises)."""
    m = K.shape[0]
    nz = 0
    for a in range(m):
        for b in range(m):
            nz += 1 if K[a, b] != 0.0 else 0
        nz -= 1 if K[a, a] != 0.0 else 0
    return nz == 0


@jit
def gain_matvec_d(K, diag, x, y):
    """:func:`gain_matvec` with K's diagonality (:func:`gain_is_diagonal`) known."""
    m = x.shape[0]
    bad = 0
    for a in range(m):  # a NaN or inf in x (abs(x) <= max float is False for both)
        bad += 0 if abs(x[a]) <= 1.7976931348623157e308 else 1
    if not diag or bad != 0:
        matvec(K, x, y)
        return
    for a in range(m):
        y[a] = 0.0 + K[a, a] * x[a]


@jit
def gain_matvec(K, x, y):
    """y = K x for a gain matrix K (m x m; :func:`vmsctl.control.hierarchy.block_gain` makes them
    diagonal), bit for bit :func:`matvec`: where K is diagonal and x finite, every
    off-diagonal term of a row's sum is a signed zero, so the sum 0.0 + ... is exactly
    0.0 + K_aa x_a (m products instead of m^2); otherwise (a full K, or a NaN/inf in x that
    0 * x would spread to every row) the full sums."""
    gain_matvec_d(K, gain_is_diagonal(K), x, y)
