"""Functions of one task block's singular directions and their rates along the flow (numpy).

A task block A = J_i L^{-T} P~_{i-1} (n x d, n <= d) with SVD A = U diag(s) V^T enters the
hierarchy of :mod:`vmsctl.control.hierarchy` through four spectral functions, each direction
weighted
by its activation h_j = h(s_j) (:func:`activation`; ``hard``: h in {0, 1}):

    X^+  = V diag(g) U^T,     g = h / s           (the block's columns of Jbar^+)
    Pi_U = U diag(h) U^T                          (its block of Jbar Jbar^+)
    Lam  = U diag(g^2) U^T                        (its block of Lambda)
    Pi_V = V diag(h) V^T                          (what P~_i = P~_{i-1} - Pi_V removes)

:func:`weighted_block_rate` differentiates them along A(t) (first-order perturbation of the
SVD; Daleckii-Krein divided differences for the functions of A A^T and A^T A), including the
activation's own change dh/ds * s_dot with s_dot_j = u_j^T A_dot v_j. The hard rule's rates
at frozen ranks (:func:`truncated_rate`, :func:`pinv_rate`) are the constant-rank limit.
"""

from __future__ import annotations

import numpy as np

__all__ = ["RANK_RULES", "activation", "activation_slope", "pinv_weight", "weighted_block_rate",
           "chol_rate", "truncated_rate", "pinv_rate"]

#: ``controller.rank_rule`` options (see :mod:`vmsctl.control.hierarchy`)
RANK_RULES = ("hard", "damped", "smooth")
#: codes of the rules in the compiled kernels (``Params.fsc``)
RULE_CODES = {"hard": 0, "damped": 1, "smooth": 2}
_DEGENERATE = 1e-8  # relative gap below which a divided difference is taken as a derivative


def activation(S: np.ndarray, tol: float, rule: str = "hard", band: float = 0.5) -> np.ndarray:
    """The activation h in [0, 1] of singular values ``S`` under ``rule`` (:mod:`.hierarchy`):
    smooth h = 3 x^2 - 2 x^3, x = (s - tol (1 - band)) / (2 band tol) clipped to [0, 1];
    damped h = s^2 / (s^2 + tol^2); hard h = [s >= tol]."""
    S = np.asarray(S, dtype=float)
    if rule == "hard":
        return (S >= tol).astype(float)
    if rule == "smooth":
        x = np.clip((S - tol * (1.0 - band)) / (2.0 * band * tol), 0.0, 1.0)
        return x * x * (3.0 - 2.0 * x)
    if rule == "damped":
        return S * S / (S * S + tol * tol)
    raise ValueError(f"rank_rule={rule!r}: expected one of {list(RANK_RULES)}")


def activation_slope(S: np.ndarray, tol: float, rule: str = "hard", band: float = 0.5):
    """dh/ds of :func:`activation` (0 for ``hard`` away from the cut-off: frozen ranks)."""
    S = np.asarray(S, dtype=float)
    if rule == "hard":
        return np.zeros_like(S)
    if rule == "smooth":
        w = 2.0 * band * tol
        x = np.clip((S - tol * (1.0 - band)) / w, 0.0, 1.0)
        return 6.0 * x * (1.0 - x) / w
    if rule == "damped":
        return 2.0 * S * tol * tol / (S * S + tol * tol) ** 2
    raise ValueError(f"rank_rule={rule!r}: expected one of {list(RANK_RULES)}")


def pinv_weight(rule: str, tol: float) -> float:
    """lim_{s -> 0} h(s) / s^2: the weight a direction of singular value 0 gets in X^+'s rate
    (1 / tol^2 for ``damped``, whose inverse is analytic at rank loss; 0 otherwise)."""
    return 1.0 / (tol * tol) if rule == "damped" else 0.0


def _divided(fa, fb, xa, xb, slope):
    """(f_a - f_b) / (x_a - x_b) entrywise, ``slope`` (the derivative) where x_a ~ x_b."""
    dx = xa - xb
    close = np.abs(dx) <= _DEGENERATE * np.maximum(np.abs(xa), np.abs(xb))
    return np.where(close, slope, (fa - fb) / np.where(close, 1.0, dx))


def weighted_block_rate(A, Adot, U, S, Vt, h, dh, q0):
    """(X^+, X^+_dot, Pi_U_dot, Lam_dot, Pi_V, Pi_V_dot) of the weighted block (module doc).

    A, Adot: n x d (n <= d); U (n x n), S (n), Vt (n x d) its SVD; h, dh the activation and
    dh/ds per direction; q0 = :func:`pinv_weight`. Directions with s = 0 have no v (U's left
    null directions): they enter X^+_dot through q0 only. With P = U^T A_dot V (n x p) and
    the right complement H = U^T A_dot (I - V V^T):

    - X^+_dot^T = U C V^T + U diag(h / s^2) H, C_ak = D^g_sym (P_ak + P_ka) / 2 +
      D^g_skew (P_ak - P_ka) / 2 (D^g_sym = (g_a - g_k) / (s_a - s_k), D^g_skew =
      (g_a + g_k) / (s_a + s_k); on the diagonal g'(s_k) P_kk = g' s_dot);
    - Pi_U_dot = U (D^h o E) U^T, Lam_dot = U (D^{g^2} o E) U^T, E = P S + S P^T
      (D^f_ab = (f_a - f_b) / (s_a^2 - s_b^2), f'(s) / (2 s) where s_a = s_b);
    - Pi_V_dot = V (D^h o (P^T S + S P)) V^T + (I - V V^T) A_dot^T U diag(h / s) V^T + its
      transpose.
    """
    n, d = A.shape
    K = S > 0.0
    p = int(K.sum())
    s, hk = S[:p], h[:p]  # S descending: the s > 0 come first
    V = Vt[:p].T
    g = np.where(K, h / np.where(K, S, 1.0), 0.0)  # h / s per direction (0 where s = 0)
    q = np.where(K, g / np.where(K, S, 1.0), q0)  # h / s^2 (its limit q0 where s = 0)
    gk = g[:p]
    dg = (dh[:p] - gk) / s  # g' = (h' - g) / s
    Xp = (V * gk) @ U[:, :p].T
    Pfull = U.T @ Adot @ V  # n x p
    H = U.T @ Adot - Pfull @ V.T  # U^T A_dot (I - V V^T)
    # X^+_dot^T: the SVD basis part and the complement part
    Sa = S[:, None]  # rows a (all n), columns k (the p with s > 0)
    Pt = np.zeros((n, p))  # P_ka, rows a, cols k (0 where a has no v)
    Pt[:p] = Pfull[:p].T
    Dsym = _divided(g[:, None], gk[None, :], Sa, s[None, :], dg[None, :])
    Dskew = (g[:, None] + gk[None, :]) / (Sa + s[None, :])
    C = 0.5 * (Dsym * (Pfull + Pt) + Dskew * (Pfull - Pt))
    Xp_dot = (U @ C @ V.T + (U * q) @ H).T
    # functions of A A^T: Pi_U (h) and Lam (g^2)
    Ppad = np.zeros((n, n))
    Ppad[:, :p] = Pfull
    E = Ppad * S[None, :] + S[:, None] * Ppad.T
    mu = S * S

    def mu_fun(f, slope):  # divided differences of f(mu), f'(mu) = f'(s) / (2 s)
        sl = np.where(K, slope / (2.0 * np.where(K, S, 1.0)), 0.0)
        return _divided(f[:, None], f[None, :], mu[:, None], mu[None, :], sl[:, None])

    proj_dot = U @ (mu_fun(h, dh) * E) @ U.T
    g2 = g * g
    Lam_dot = U @ (mu_fun(g2, 2.0 * g * np.where(K, (dh - g) / np.where(K, S, 1.0), 0.0))
                   * E) @ U.T
    # the function of A^T A: Pi_V
    Pk = Pfull[:p]
    F = Pk.T * s[None, :] + s[:, None] * Pk
    Dv = mu_fun(h, dh)[:p, :p]
    Rc = Adot.T @ U[:, :p] - V @ (Pk.T)  # (I - V V^T) A_dot^T U_p, d x p
    X = Rc * (hk / s)[None, :] @ V.T
    PV = (V * hk) @ V.T
    PV_dot = V @ (Dv * F) @ V.T + X + X.T
    return Xp, Xp_dot, proj_dot, Lam_dot, PV, PV_dot


# ----------------------------------------------------------------------------- hard rule
def chol_rate(L: np.ndarray, Mdot: np.ndarray) -> np.ndarray:
    """Phi with L_dot = L Phi for M = L L^T (Phi lower triangular, half diagonal)."""
    Linv = np.linalg.inv(L)
    G = Linv @ Mdot @ Linv.T
    return np.tril(G, -1) + 0.5 * np.diag(np.diag(G))


def truncated_rate(A, Adot, U, S, k):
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


def pinv_rate(X, Xp, Xdot):
    """d/dt X^+ for X of constant rank (Golub and Pereyra 1973):
    -X^+ X_dot X^+ + X^+ X^+T X_dot^T (I - X X^+) + (I - X^+ X) X_dot^T X^+T X^+."""
    n, d = X.shape
    PU = X @ Xp
    PV = Xp @ X
    return (-Xp @ Xdot @ Xp + Xp @ Xp.T @ Xdot.T @ (np.eye(n) - PU)
            + (np.eye(d) - PV) @ Xdot.T @ Xp.T @ Xp)
