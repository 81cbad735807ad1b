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

**Rank rules** (``rule``, :data:`RANK_RULES`; ``controller.rank_rule``). ``hard`` is the
paper's cut-off above. The two continuous rules weight each singular direction (u_j, s_j, v_j)
of a task block by an activation h_j in [0, 1] instead of 0 or 1:

- ``smooth``: h = 3 x^2 - 2 x^3, x = (s - tol (1 - band)) / (2 band tol) clipped to [0, 1]
  (C^1; h = 0 below tol (1 - band), 1 above tol (1 + band), 1/2 at tol): the activation
  matrices of continuous null-space projections (Dietrich, Albu-Schaeffer and Hirzinger 2012),
  here per singular direction; Mansard, Khatib and Kheddar's (2009) continuous inverse
  reaches the same continuity by weighting task rows, not singular directions;
- ``damped``: h = s^2 / (s^2 + tol^2), i.e. the damped least-squares inverse
  V diag(s / (s^2 + tol^2)) U^T (Nakamura and Hanafusa 1986; Wampler 1986).

With these weights Jbar_i^+ = V diag(h / s) U^T, Jbar_i Jbar_i^+ = U diag(h) U^T (Jbar_i keeps
every direction with h > 0 untruncated), the block Lambda_i = U diag(h^2 / s^2) U^T and the
null space passed on is P~_i = P~_{i-1} - V diag(h) V^T. Where every h is 0 or 1 (all singular
values outside the band; for ``damped`` never exactly) this is the hard rule, to round-off in
``smooth``'s case. What is given up where some 0 < h < 1: Jbar Jbar^+ is no longer a projector
and P~_i no longer an orthogonal projector, so the lower-priority tasks' Jbar_j^+ are not
exactly M-orthogonal to task i's and Jbar^+T M Jbar^+ has off-diagonal blocks:
:class:`Decomposition` keeps Lambda as the block-diagonal part, and Proposition 3 (the
closed loop decoupled into the tasks' blocks, exact block-diagonal Lambda) and with it the
proofs of Theorem 8 / Corollary 9 hold only up to those off-diagonal terms. What it keeps
(tested): Jbar^+ and Lambda are continuous in the singular values (no jump at the cut-off),
the proj block is symmetric with eigenvalues h in [0, 1], the highest-priority task is still
solved with its own weighted inverse (J_1 Jbar_1^+ = U diag(h) U^T), and outside the band
``smooth`` equals ``hard``. ``ranks`` (reported) still counts the s >= tol, so the active set
means the same; frozen ``ranks`` are ignored (nothing to freeze).

**One loop, every rule.** :func:`decompose` runs the recursion once for all rules: per block
the kept directions with their activations h (``hard``: the first k with h = 1, so its
products are the paper's rank-k truncation bit for bit). :func:`decomposition_rate`
differentiates it along the flow: at frozen ranks for ``hard``; for the continuous rules
through :func:`vmsctl.control.spectral.weighted_block_rate`, which carries each activation's own
change dh/ds * s_dot (s_dot = u^T A_dot v), so no rule needs finite differences (tested
against central differences, tests/test_rank_rule_rates.py). The compiled twin is
:mod:`vmsctl.kernels.weighted` (every rule runs the fused path and compiled callback; task
blocks of at most nv rows).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from vmsctl.control.spectral import (
    RANK_RULES,
    activation,
    activation_slope,
    chol_rate,
    pinv_rate,
    pinv_weight,
    truncated_rate,
    weighted_block_rate,
)
from vmsctl.errors import ConfigError

__all__ = [
    "RANK_RULES",
    "activation",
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
def block_masks(dims: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
    return np.where(block_masks(tuple(int(n) for n in dims))[2], X, 0.0)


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
    rule: str = "hard",
    band: float = 0.5,
) -> Decomposition:
    """Run the recursion (7)-(8) on the stacked Jacobian J (m x d) with inertia M.

    ``ranks``: if given, retain exactly that many singular values per task (see module doc).
    ``rule``, ``band``: the rank rule (:data:`RANK_RULES`; ``damped``/``smooth`` ignore
    ``ranks`` and run this numpy reference for either backend: the compiled fused path has
    its own, :mod:`vmsctl.kernels.weighted`).
    ``backend``: ``numpy`` (this function, the reference) or ``numba`` (the same mathematics
    compiled, :func:`vmsctl.kernels.decompose_kernel`; equal to 1e-10).
    """
    J = np.asarray(J, dtype=float)
    dims = [int(n) for n in dims]
    m, d = J.shape
    if sum(dims) != m:
        raise ValueError(f"task dimensions {dims} sum to {sum(dims)}, but J has {m} rows")
    if rule not in RANK_RULES:
        raise ValueError(f"rank_rule={rule!r}: expected one of {list(RANK_RULES)}")
    if backend == "numba" and rule == "hard":
        return _decompose_compiled(J, dims, M, tol, ranks)
    if backend not in ("numpy", "numba"):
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
        U, S, Vt = _block_svd(A)
        svs.append(S)
        rk[i], keep, h = _weights(S, tol, rule, band, None if ranks is None else ranks[i])
        if not np.any(h[keep] > 0):
            continue
        Uk, Sk, Vk, hk = U[:, keep], S[keep], Vt[keep].T, h[keep]
        # h = 1 exactly for the hard rule: the products below are its products bit for bit
        Jtr_t[s] = A if n == 1 else (Uk * Sk) @ Vk.T
        Ainv_t[:, s] = ((Vk * hk) / Sk) @ Uk.T  # V diag(h / s) U^T
        Lam[s, s] = ((Uk * hk**2) / Sk**2) @ Uk.T  # U diag(h^2 / s^2) U^T
        proj[s, s] = (Uk * hk) @ Uk.T  # U diag(h) U^T
        Ptil -= (Vk * hk) @ Vk.T  # P~_i = P~_{i-1} - V diag(h) V^T
    Jbar_full = Jbar_t @ L.T
    Jbar = Jtr_t @ L.T
    Jbar_pinv = Linv_T @ Ainv_t
    # (10): T_ij = J_i Jbar_j^+ below the diagonal, I on it, 0 above; J = T Jbar holds exactly
    lower, eye, _ = block_masks(tuple(dims))
    T = np.where(lower, J @ Jbar_pinv, 0.0) + eye
    P_last = Linv_T @ Ptil @ L.T
    return Decomposition(dims, Jbar, Jbar_pinv, rk, svs, proj, T, Lam, P_last, Jbar_full)


def _block_svd(A):
    """(U, S, Vt) of a task block; a scalar task's is its row norm (Corollary 10's tasks)."""
    if A.shape[0] == 1:
        sig = float(np.sqrt(A[0] @ A[0]))
        return np.ones((1, 1)), np.array([sig]), A / sig if sig > 0 else np.zeros_like(A)
    return np.linalg.svd(A, full_matrices=False)


def _weights(S, tol, rule, band, rank):
    """(reported rank, the directions kept, their activations h) of a block's singular values
    S (descending). ``hard``: the first k (k = #{s >= tol} or the frozen ``rank``; a frozen
    scalar task needs s > 0), h = 1; otherwise every direction with h > 0 (and s > 0)."""
    if rule == "hard":
        if rank is None:
            k = int(np.sum(S >= tol))
        else:
            k = int(rank and S[0] > 0) if S.shape[0] == 1 else int(rank)
        return k, slice(0, k), np.ones(S.shape[0])  # h[:k] > 0 iff k > 0
    h = activation(S, tol, rule, band)
    return int(np.sum(S >= tol)), (S > 0) & (h > 0), h


@dataclass
class DecompositionRate:
    """Time derivatives along the flow of the hierarchy (see :func:`decomposition_rate`)."""

    Jbar_pinv: np.ndarray  # (d, m), d/dt [Jbar_1^+ ... Jbar_r^+]
    proj: np.ndarray  # (m, m), d/dt Jbar Jbar^+ (block diagonal, symmetric)
    Lambda: np.ndarray  # (m, m), d/dt Lambda (block diagonal)
    P_last: np.ndarray  # (d, d), d/dt P_r


def decomposition_rate(J, Jdot, dims, M, Mdot, tol=0.01, ranks=None, rule="hard",
                       band=0.5) -> DecompositionRate:
    """The exact time derivatives of Jbar^+, Jbar Jbar^+, Lambda and P_r along the flow.

    ``Jdot`` = dJ/dt and ``Mdot`` = dM/dt along the current flow (for the plant,
    Mdot = C + C^T, (4b)). The recursion (7)-(8) of :func:`decompose` is differentiated step by
    step in the coordinates y = L^T zeta: L_dot = L Phi (Cholesky), (L^{-T})_dot = -L^{-T}
    Phi^T; per task A_i = J_i L^{-T} P~_{i-1}. ``hard``: at frozen ranks (default: the ranks
    :func:`decompose` retains at this state), the rank-k_i truncation X_i
    (:func:`~.spectral.truncated_rate`), then the constant-rank derivative of X_i^+ and of
    the projectors X_i^+ X_i (into P~_i) and X_i X_i^+ (the block of Jbar Jbar^+): the limit
    h -> 0 of the central difference of :func:`decompose` at q (+) (+-h) zeta with those
    ranks frozen. ``damped``/``smooth``: the weighted blocks' rates
    (:func:`~.spectral.weighted_block_rate`), including dh/ds * s_dot per direction (no rank
    is frozen: the limit of plain central differences of :func:`decompose`).
    """
    J = np.asarray(J, dtype=float)
    Jdot = np.asarray(Jdot, dtype=float)
    dims = [int(n) for n in dims]
    m, d = J.shape
    L = _chol(M)
    W = np.linalg.inv(L).T  # L^{-T}
    Phi = chol_rate(L, np.asarray(Mdot, dtype=float))
    Wdot = -W @ Phi.T
    JL = J @ W
    JLdot = Jdot @ W + J @ Wdot
    Pt = np.eye(d)
    Ptdot = np.zeros((d, d))
    Ainv = np.zeros((d, m))
    Ainv_dot = np.zeros((d, m))
    proj_dot = np.zeros((m, m))
    Lam_dot = np.zeros((m, m))
    o = 0
    for i, n in enumerate(dims):
        s = slice(o, o + n)
        o += n
        A = JL[s] @ Pt
        Adot = JLdot[s] @ Pt + JL[s] @ Ptdot
        if rule != "hard":
            if n > d:
                raise ValueError(f"rank_rule={rule!r}: analytic rates need task blocks of at "
                                 f"most d = {d} rows (block {i} has {n})")
            U, S, Vt = _block_svd(A)
            h = activation(S, tol, rule, band)
            dh = activation_slope(S, tol, rule, band)
            Xp, Ainv_dot[:, s], proj_dot[s, s], Lam_dot[s, s], PV, PVdot = \
                weighted_block_rate(A, Adot, U, S, Vt, h, dh, pinv_weight(rule, tol))
            Ainv[:, s] = Xp
            Pt = Pt - PV
            Ptdot = Ptdot - PVdot
            continue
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
        Xdot = truncated_rate(A, Adot, U, S, k)
        Xp_dot = pinv_rate(X, Xp, Xdot)
        Ainv[:, s] = Xp
        Ainv_dot[:, s] = Xp_dot
        Lam_dot[s, s] = Xp_dot.T @ Xp + Xp.T @ Xp_dot  # Lambda_i = X^+T X^+
        PV = Xp @ X
        PVdot = Xp @ Xdot @ (np.eye(d) - PV)
        Pt = Pt - PV
        Ptdot = Ptdot - (PVdot + PVdot.T)
        PU = X @ Xp
        PUdot = (np.eye(n) - PU) @ Xdot @ Xp
        proj_dot[s, s] = PUdot + PUdot.T
    # P_r = L^{-T} P~ L^T: its rate Wd P~ L^T + L^{-T} (P~_dot L^T + P~ (L Phi)^T)
    P_last_dot = Wdot @ Pt @ L.T + W @ (Ptdot @ L.T + Pt @ (L @ Phi).T)
    return DecompositionRate(Jbar_pinv=Wdot @ Ainv + W @ Ainv_dot, proj=proj_dot,
                             Lambda=Lam_dot, P_last=P_last_dot)


def _decompose_compiled(J, dims, M, tol, ranks) -> Decomposition:
    from vmsctl.kernels import decompose_kernel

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
