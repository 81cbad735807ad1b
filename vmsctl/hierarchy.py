"""The task hierarchy of Section 3 (Definition 1, Proposition 2, (7)-(11)). Pure numpy.

Notation (the paper's): J_i the task Jacobians stacked in priority order, M the inertia,
A^+ = A^+_{I,M} the weighted Moore-Penrose inverse with weights I (task space) and M (joint
space). Everything is computed in the coordinates y = L^T zeta, with M = L L^T (Cholesky), where
the M-weighted inverse becomes the ordinary one:

    A^+_{I,M} = L^{-T} (A L^{-T})^+ .

**Singular-value cut-off (explicit choice).** The paper zeroes singular values "below 0.01"
without saying of which matrix. Here ``tol`` applies to the singular values of the *weighted*
matrix Jbar_i L^{-T} (equivalently of Jbar_i M^{-1/2}): these are invariant under any change of
velocity coordinates, including MuJoCo's world-frame vs the paper's body-fixed base velocity,
so the active set does not depend on the simulator's conventions. They scale with
1/sqrt(mass): a model error that scales M by (1 + e) scales them by 1/sqrt(1 + e).

**Truncated Jbar.** "Singular values below the cut-off are set to zero" is applied to Jbar_i
itself, not only to its inverse: ``Decomposition.Jbar`` is the rank-k reconstruction
U_k S_k V_k^T L^T, so that Jbar Jbar^+ = diag(U_k U_k^T) is exactly the symmetric
block-diagonal projector and Proposition 3 holds exactly, also when a nonzero singular value is
cut. The cut directions stay in P_i and pass to lower-priority tasks. The untruncated
J_i P_{i-1} is kept as ``Jbar_full``; J = T Jbar_full holds exactly, while J - T Jbar is the
(small, < tol per singular value) cut part.

**Frozen ranks.** :func:`decompose` accepts ``ranks`` to keep the number of retained singular
values per task fixed. Time derivatives are taken at the *current* state's ranks: exactly by
:func:`decomposition_rate` (the derivative of the rank-k truncations along the flow), or by
evaluating the hierarchy at neighbouring states along the flow with those ranks frozen (the
``fd`` option of the controller), so that a rank switch at the cut-off never enters a
derivative as a jump/h spike; the switch itself stays a jump of Jbar^+ and Lambda in time
(recorded by the closed loop).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError

__all__ = [
    "weighted_pinv",
    "Decomposition",
    "decompose",
    "DecompositionRate",
    "decomposition_rate",
    "block_diagonal",
    "block_slices",
    "projected_gain",
    "block_gain",
]


def _chol(M: np.ndarray) -> np.ndarray:
    try:
        return np.linalg.cholesky(M)
    except np.linalg.LinAlgError as exc:
        raise ValueError("the inertia matrix M is not symmetric positive definite") from exc


def weighted_pinv(A: np.ndarray, M: np.ndarray, tol: float = 0.01) -> np.ndarray:
    """A^+_{I,M}: the weighted Moore-Penrose inverse with weights I and M, by SVD.

    x = A^+ b minimises ||A x - b|| and, among minimisers, x^T M x. Singular values of
    A M^{-1/2} (computed as A L^{-T}, M = L L^T) below ``tol`` are set to zero (the paper's
    setting is 0.01, Section 6).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    L = _chol(np.asarray(M, dtype=float))
    Linv_T = np.linalg.inv(L).T
    At = A @ Linv_T
    U, S, Vt = np.linalg.svd(At, full_matrices=False)
    k = int(np.sum(S >= tol))
    return Linv_T @ (Vt[:k].T / S[:k]) @ U[:, :k].T


def block_slices(dims) -> list[slice]:
    out, o = [], 0
    for n in dims:
        out.append(slice(o, o + n))
        o += n
    return out


@functools.lru_cache(maxsize=64)
def _block_masks(dims: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(strictly-lower-block mask, identity, block-diagonal mask) for block sizes ``dims``."""
    ids = np.repeat(np.arange(len(dims)), dims)
    lower = ids[:, None] > ids[None, :]
    diag = ids[:, None] == ids[None, :]
    for a in (lower, diag):
        a.setflags(write=False)
    eye = np.eye(len(ids))
    eye.setflags(write=False)
    return lower, eye, diag


def block_diagonal(X: np.ndarray, dims) -> np.ndarray:
    """The block-diagonal part of X for task blocks of sizes ``dims``."""
    return np.where(_block_masks(tuple(int(n) for n in dims))[2], X, 0.0)


def block_gain(value, dims, key: str = "gain") -> np.ndarray:
    """K' (m x m), block diagonal: a scalar (times I), or one entry per task (scalar or vector).

    Raises ConfigError (a ValueError) naming ``key`` when the shape does not fit the stack.
    """
    m = int(sum(dims))
    if np.isscalar(value):
        return float(value) * np.eye(m)
    vals = list(value)
    if len(vals) != len(dims):
        raise ConfigError(key, value, f"a scalar or a list of {len(dims)} per-task entries "
                          f"(task dimensions {list(dims)})")
    diag = []
    for v, n in zip(vals, dims, strict=True):
        a = np.atleast_1d(np.asarray(v, dtype=float))
        if a.size == 1:
            a = np.full(n, float(a[0]))
        if a.size != n:
            raise ConfigError(key, value, f"per-task entries with 1 or m_i values; entry {v!r} "
                              f"has {a.size} values for a task of dimension {n}")
        diag.append(a)
    return np.diag(np.concatenate(diag))


def projected_gain(Kprime: np.ndarray, proj: np.ndarray) -> np.ndarray:
    """K = Jbar Jbar^+ K' Jbar Jbar^+ (Section 3.3)."""
    return proj @ Kprime @ proj


@dataclass
class Decomposition:
    """Dynamically consistent quantities at one state (Definition 1, Proposition 2, (11))."""

    dims: list[int]
    Jbar: np.ndarray  # (m, d), (7) with the cut singular values set to zero (used by the laws)
    Jbar_pinv: np.ndarray  # (d, m), [Jbar_1^+ ... Jbar_r^+]
    ranks: np.ndarray  # (r,) retained singular values per task
    singular_values: list[np.ndarray]  # weighted singular values per task, before the cut
    proj: np.ndarray  # (m, m), Jbar Jbar^+ (block diagonal, symmetric)
    T: np.ndarray  # (m, m), (10), unit lower block-triangular
    Lambda: np.ndarray  # (m, m), block diagonal Jbar^+T M Jbar^+
    P_last: np.ndarray  # (d, d), P_r of (8)
    Jbar_full: np.ndarray  # (m, d), J_i P_{i-1} exactly (7); J = T Jbar_full holds exactly

    @property
    def slices(self) -> list[slice]:
        return block_slices(self.dims)

    @property
    def active(self) -> np.ndarray:
        """Boolean per task: Jbar_i != 0 after the cut (Corollary 9's active set)."""
        return self.ranks > 0


def decompose(
    J: np.ndarray,
    dims,
    M: np.ndarray,
    tol: float = 0.01,
    ranks=None,
    backend: str = "numpy",
) -> Decomposition:
    """Run the recursion (7)-(8) on the stacked Jacobian J (m x d) with inertia M.

    ``ranks``: if given, retain exactly that many singular values per task (see module doc).
    ``backend``: ``numpy`` (this function, the reference) or ``numba`` (the same mathematics
    compiled, :func:`vmsctl.kernels.decompose_kernel`; equal to 1e-10).
    """
    J = np.asarray(J, dtype=float)
    dims = [int(n) for n in dims]
    m, d = J.shape
    if sum(dims) != m:
        raise ValueError(f"task dimensions {dims} sum to {sum(dims)}, but J has {m} rows")
    if backend == "numba":
        return _decompose_compiled(J, dims, M, tol, ranks)
    if backend != "numpy":
        raise ValueError(f"backend={backend!r}: expected 'numpy' or 'numba'")
    L = _chol(M)
    Linv_T = np.linalg.inv(L).T  # L^{-T} (L lower-triangular, small: inv is cheapest here)
    JL = J @ Linv_T  # J M^{-1/2} (weighted), m x d
    Ptil = np.eye(d)  # P_{i-1} in y-coordinates (orthogonal projector)
    Jbar_t = np.empty((m, d))  # J_i P_{i-1} L^{-T}, exact (7)
    Jtr_t = np.zeros((m, d))  # the same with the cut singular values set to zero
    Ainv_t = np.zeros((d, m))  # (Jbar L^{-T})^+
    Lam = np.zeros((m, m))
    proj = np.zeros((m, m))
    rk = np.zeros(len(dims), dtype=int)
    svs: list[np.ndarray] = []
    o = 0
    for i, n in enumerate(dims):
        s = slice(o, o + n)
        o += n
        A = JL[s] @ Ptil
        Jbar_t[s] = A
        if n == 1:  # scalar task: the SVD is the row norm (Corollary 10's tasks)
            a = A[0]
            sig = float(np.sqrt(a @ a))
            svs.append(np.array([sig]))
            k = int(sig >= tol) if ranks is None else int(ranks[i] and sig > 0)
            rk[i] = k
            if k == 0:
                continue
            vk = a / sig
            Jtr_t[o - 1] = a
            Ainv_t[:, o - 1] = vk / sig
            Lam[o - 1, o - 1] = 1.0 / (sig * sig)
            proj[o - 1, o - 1] = 1.0
            Ptil -= np.outer(vk, vk)
            continue
        U, S, Vt = np.linalg.svd(A, full_matrices=False)
        svs.append(S)
        k = int(np.sum(S >= tol)) if ranks is None else int(ranks[i])
        rk[i] = k
        if k == 0:
            continue
        Uk, Sk, Vk = U[:, :k], S[:k], Vt[:k].T
        Jtr_t[s] = (Uk * Sk) @ Vk.T
        Ainv_t[:, s] = (Vk / Sk) @ Uk.T
        Lam[s, s] = (Uk / Sk**2) @ Uk.T
        proj[s, s] = Uk @ Uk.T
        Ptil -= Vk @ Vk.T
    Jbar_full = Jbar_t @ L.T
    Jbar = Jtr_t @ L.T
    Jbar_pinv = Linv_T @ Ainv_t
    # (10): T_ij = J_i Jbar_j^+ below the diagonal, I on it, 0 above; J = T Jbar holds exactly
    lower, eye, _ = _block_masks(tuple(dims))
    T = np.where(lower, J @ Jbar_pinv, 0.0) + eye
    P_last = Linv_T @ Ptil @ L.T
    return Decomposition(dims, Jbar, Jbar_pinv, rk, svs, proj, T, Lam, P_last, Jbar_full)


@dataclass
class DecompositionRate:
    """Time derivatives along the flow of the hierarchy at frozen ranks (see
    :func:`decomposition_rate`)."""

    Jbar_pinv: np.ndarray  # (d, m), d/dt [Jbar_1^+ ... Jbar_r^+]
    proj: np.ndarray  # (m, m), d/dt Jbar Jbar^+ (block diagonal, symmetric)


def _chol_rate(L: np.ndarray, Mdot: np.ndarray) -> np.ndarray:
    """Phi with L_dot = L Phi for M = L L^T (Phi lower triangular, half diagonal)."""
    Linv = np.linalg.inv(L)
    G = Linv @ Mdot @ Linv.T
    return np.tril(G, -1) + 0.5 * np.diag(np.diag(G))


def _truncated_rate(A, Adot, U, S, k):
    """X_dot for the rank-k truncation X = U_k S_k V_k^T of A (n x d, n <= d).

    In the SVD basis, with P_cr = u_c^T A_dot v_r, the retained left singular vectors turn
    towards the cut ones at Y_rc = (s_r P_cr + u_r^T A_dot A^T u_c) / (s_r^2 - s_c^2)
    (first-order perturbation of the eigenvectors of A A^T), and
    X_dot = U_k (U_k^T A_dot + Y U_c^T A) + U_c Y^T S_k V_k^T.
    Only retained-vs-cut pairs enter (s_r >= cut-off > s_c); s_c = 0 is fine."""
    n = A.shape[0]
    Uk, Uc, Sk = U[:, :k], U[:, k:], S[:k]
    if k == n:
        return Adot.copy()
    Sc = S[k:n]
    Vk = (Uk.T @ A).T / Sk  # d x k
    Pcr = Uc.T @ Adot @ Vk  # (n-k) x k
    Rrc = Uk.T @ Adot @ A.T @ Uc  # k x (n-k)
    Y = (Sk[:, None] * Pcr.T + Rrc) / (Sk[:, None] ** 2 - Sc[None, :] ** 2)
    return Uk @ (Uk.T @ Adot + Y @ (Uc.T @ A)) + Uc @ (Y.T * Sk[None, :]) @ Vk.T


def _pinv_rate(X, Xp, Xdot):
    """d/dt X^+ for X of constant rank (Golub and Pereyra 1973):
    -X^+ X_dot X^+ + X^+ X^+T X_dot^T (I - X X^+) + (I - X^+ X) X_dot^T X^+T X^+."""
    n, d = X.shape
    PU = X @ Xp
    PV = Xp @ X
    return (-Xp @ Xdot @ Xp + Xp @ Xp.T @ Xdot.T @ (np.eye(n) - PU)
            + (np.eye(d) - PV) @ Xdot.T @ Xp.T @ Xp)


def decomposition_rate(J, Jdot, dims, M, Mdot, tol=0.01, ranks=None) -> DecompositionRate:
    """The exact time derivatives of Jbar^+ and of Jbar Jbar^+ along the flow, at frozen ranks.

    ``Jdot`` = dJ/dt and ``Mdot`` = dM/dt along the current flow (for the plant,
    Mdot = C + C^T, (4b)). The recursion (7)-(8) of :func:`decompose` is differentiated step by
    step in the coordinates y = L^T zeta: L_dot = L Phi (Cholesky), (L^{-T})_dot = -L^{-T}
    Phi^T; per task, A_i = J_i L^{-T} P~_{i-1} and its rank-k_i truncation X_i
    (:func:`_truncated_rate`), then the constant-rank derivative of X_i^+ and of the projectors
    X_i^+ X_i (into P~_i) and X_i X_i^+ (the block of Jbar Jbar^+). With ``ranks`` (default:
    the ranks :func:`decompose` retains at this state), this is the limit h -> 0 of the central
    difference of :func:`decompose` at q (+) (+-h) zeta with those ranks frozen.
    """
    J = np.asarray(J, dtype=float)
    Jdot = np.asarray(Jdot, dtype=float)
    dims = [int(n) for n in dims]
    m, d = J.shape
    L = _chol(M)
    W = np.linalg.inv(L).T  # L^{-T}
    Phi = _chol_rate(L, np.asarray(Mdot, dtype=float))
    Wdot = -W @ Phi.T
    JL = J @ W
    JLdot = Jdot @ W + J @ Wdot
    Pt = np.eye(d)
    Ptdot = np.zeros((d, d))
    Ainv = np.zeros((d, m))
    Ainv_dot = np.zeros((d, m))
    proj_dot = np.zeros((m, m))
    o = 0
    for i, n in enumerate(dims):
        s = slice(o, o + n)
        o += n
        A = JL[s] @ Pt
        Adot = JLdot[s] @ Pt + JL[s] @ Ptdot
        if n == 1:
            sig = float(np.sqrt(A[0] @ A[0]))
            k = int(sig >= tol) if ranks is None else int(ranks[i] and sig > 0)
            U, S = np.ones((1, 1)), np.array([sig])
        else:
            U, S, _ = np.linalg.svd(A, full_matrices=False)
            k = int(np.sum(S >= tol)) if ranks is None else int(ranks[i])
        if k == 0:
            continue
        Uk = U[:, :k]
        X = Uk @ (Uk.T @ A)  # U_k S_k V_k^T
        Xp = (A.T @ Uk / S[:k] ** 2) @ Uk.T  # V_k S_k^{-1} U_k^T
        Xdot = _truncated_rate(A, Adot, U, S, k)
        Xp_dot = _pinv_rate(X, Xp, Xdot)
        Ainv[:, s] = Xp
        Ainv_dot[:, s] = Xp_dot
        PV = Xp @ X
        PVdot = Xp @ Xdot @ (np.eye(d) - PV)
        Pt = Pt - PV
        Ptdot = Ptdot - (PVdot + PVdot.T)
        PU = X @ Xp
        PUdot = (np.eye(n) - PU) @ Xdot @ Xp
        proj_dot[s, s] = PUdot + PUdot.T
    return DecompositionRate(Jbar_pinv=Wdot @ Ainv + W @ Ainv_dot, proj=proj_dot)


def _decompose_compiled(J, dims, M, tol, ranks) -> Decomposition:
    from .kernels import decompose_kernel

    dims_a = np.asarray(dims, dtype=np.int64)
    use = ranks is not None
    rk_in = np.asarray(ranks, dtype=np.int64) if use else np.zeros(len(dims), dtype=np.int64)
    try:
        Jbar, Jp, rk, svs, proj, T, Lam, P_last, Jbar_full = decompose_kernel(
            np.ascontiguousarray(J), dims_a, np.ascontiguousarray(M, dtype=float), float(tol),
            rk_in, use)
    except np.linalg.LinAlgError as exc:
        raise ValueError("the inertia matrix M is not symmetric positive definite") from exc
    sv_list, o = [], 0
    d = J.shape[1]
    for n in dims:
        sv_list.append(svs[o : o + min(n, d)].copy())
        o += n
    return Decomposition(dims, Jbar, Jp, rk.astype(int), sv_list, proj, T, Lam, P_last,
                         Jbar_full)
