"""One task block under a continuous rank rule (``controller.rank_rule=damped|smooth``):
its weighted quantities and their rates along the flow, as
:func:`vmsctl.control.spectral.weighted_block_rate` (the reference's formulas, in loops).

Rule codes (:data:`vmsctl.control.spectral.RULE_CODES`): 0 hard (not handled here: the frozen-rank
block of :mod:`.decompose`/:mod:`.rates`), 1 damped, 2 smooth."""

from __future__ import annotations

from .jit import jit
from .layout import W, view1, view2

__all__ = ["RULE_DAMPED", "RULE_SMOOTH", "activation", "weighted_block"]

RULE_HARD, RULE_DAMPED, RULE_SMOOTH = 0, 1, 2
_DEGENERATE = 1e-8  # as vmsctl.control.spectral._DEGENERATE


@jit
def activation(s, tol, rule, band):
    """(h, dh/ds) of singular value s (vmsctl.control.spectral.activation / activation_slope)."""
    if rule == RULE_DAMPED:
        t2 = tol * tol
        den = s * s + t2
        return s * s / den, 2.0 * s * t2 / (den * den)
    if rule == RULE_SMOOTH:
        w = 2.0 * band * tol
        x = (s - tol * (1.0 - band)) / w
        if x <= 0.0:
            return 0.0, 0.0
        if x >= 1.0:
            return 1.0, 0.0
        return x * x * (3.0 - 2.0 * x), 6.0 * x * (1.0 - x) / w
    return 1.0 if s >= tol else 0.0, 0.0


@jit
def _divided(fa, fb, xa, xb, slope):
    dx = xa - xb
    if abs(dx) <= _DEGENERATE * max(abs(xa), abs(xb)):
        return slope
    return (fa - fb) / dx


@jit
def weighted_block(A, Ad, U, S, Vt, n, d, o, tol, rule, band, Jtr, Ainv, Ainvd, proj, projd,
                   Lam, Ptil, Ptd, ws, wl):
    """Block rows/columns o..o+n (n <= d) of Jtr, Ainv = X^+ = V diag(h/s) U^T and its rate
    Ainvd, proj = U diag(h) U^T and projd, Lam = U diag(h^2/s^2) U^T; P~ (Ptil) -= V diag(h)
    V^T and its rate (Ptd). U (n x n), S (n, descending), Vt (rows with s > 0) the block's
    SVD. Returns the number of directions with h > 0. Workspace: the slots hq, Pw, Cw, Ew,
    Hr, Zr (:data:`~.layout.WORK`), Ec."""
    hq = view1(ws, wl, W.hq)
    h, dh, g, q = hq[0:n], hq[n:2 * n], hq[2 * n:3 * n], hq[3 * n:4 * n]
    P = view2(ws, wl, W.Pw)  # U^T Ad V (n x p)
    C = view2(ws, wl, W.Cw)
    E = view2(ws, wl, W.Ew)
    Hr = view2(ws, wl, W.Hr)  # U^T Ad, then H = U^T Ad (I - V V^T) (n x d)
    Zr = view2(ws, wl, W.Zr)
    X = view2(ws, wl, W.Ec)
    q0 = 1.0 / (tol * tol) if rule == RULE_DAMPED else 0.0
    p = 0
    nh = 0
    for j in range(n):
        hj, dhj = activation(S[j], tol, rule, band)
        h[j] = hj
        dh[j] = dhj
        if S[j] > 0.0:
            p += 1
            g[j] = hj / S[j]
            q[j] = g[j] / S[j]
        else:
            h[j] = 0.0
            dh[j] = 0.0
            g[j] = 0.0
            q[j] = q0
        if h[j] > 0.0:
            nh += 1
    # Hr = U^T Ad; P = Hr V; H = Hr - P V^T
    for a in range(n):
        for c in range(d):
            sacc = 0.0
            for b in range(n):
                sacc += U[b, a] * Ad[b, c]
            Hr[a, c] = sacc
        for k in range(p):
            sacc = 0.0
            for c in range(d):
                sacc += Hr[a, c] * Vt[k, c]
            P[a, k] = sacc
    for a in range(n):
        for c in range(d):
            sacc = Hr[a, c]
            for k in range(p):
                sacc -= P[a, k] * Vt[k, c]
            Hr[a, c] = sacc
    # C (n x p): divided differences of g on the SVD basis' symmetric/skew parts of P
    for a in range(n):
        for k in range(p):
            sk = S[k]
            if a == k:
                C[a, k] = (dh[k] - g[k]) / sk * P[k, k]
                continue
            pka = P[k, a] if a < p else 0.0
            dsym = _divided(g[a], g[k], S[a], sk, (dh[k] - g[k]) / sk)
            dskew = (g[a] + g[k]) / (S[a] + sk)
            C[a, k] = 0.5 * (dsym * (P[a, k] + pka) + dskew * (P[a, k] - pka))
    # Ainvd[:, o+b] = sum_a U[b, a] Z[a, :], Z = C V^T + diag(q) H; Ainv = V diag(g) U^T
    for a in range(n):
        for c in range(d):
            sacc = q[a] * Hr[a, c]
            for k in range(p):
                sacc += C[a, k] * Vt[k, c]
            Zr[a, c] = sacc
    for c in range(d):
        for b in range(n):
            s1 = 0.0
            s2 = 0.0
            for a in range(n):
                s1 += U[b, a] * Zr[a, c]
            for k in range(p):
                s2 += Vt[k, c] * g[k] * U[b, k]
            Ainvd[c, o + b] = s1
            Ainv[c, o + b] = s2
    # Jtr rows: the directions with h > 0, untruncated
    for a in range(n):
        for c in range(d):
            sacc = 0.0
            for k in range(p):
                if h[k] > 0.0:
                    sacc += S[k] * U[a, k] * Vt[k, c]
            Jtr[o + a, c] = sacc
    # E = P S + S P^T (n x n), then Dh o E into E's place via C (n x n here): proj, Lam
    for a in range(n):
        for b in range(n):
            e = 0.0
            if b < p:
                e += P[a, b] * S[b]
            if a < p:
                e += S[a] * P[b, a]
            sa2, sb2 = S[a] * S[a], S[b] * S[b]
            sl = dh[a] / (2.0 * S[a]) if a < p else 0.0
            E[a, b] = _divided(h[a], h[b], sa2, sb2, sl) * e
    for a in range(n):
        for b in range(n):
            s1 = 0.0
            s2 = 0.0
            s3 = 0.0
            for k in range(n):
                uak = U[a, k]
                s1 += uak * h[k] * U[b, k]
                s2 += uak * g[k] * g[k] * U[b, k]
                t = 0.0
                for m2 in range(n):
                    t += E[k, m2] * U[b, m2]
                s3 += uak * t
            proj[o + a, o + b] = s1
            Lam[o + a, o + b] = s2
            projd[o + a, o + b] = s3
    # P~ -= V diag(h) V^T; P~_dot -= V (Dh o F) V^T + X + X^T, F = P_p^T S + S P_p,
    # X = H_p^T diag(h / s) V^T
    for j in range(p):
        for k in range(p):
            f = P[k, j] * S[k] + S[j] * P[j, k]
            C[j, k] = _divided(h[j], h[k], S[j] * S[j], S[k] * S[k], dh[j] / (2.0 * S[j])) * f
    for a in range(d):
        for c in range(d):
            sacc = 0.0
            for j in range(p):
                sacc += Hr[j, a] * (h[j] / S[j]) * Vt[j, c]
            X[a, c] = sacc
    for j in range(p):  # Zr rows: (Dh o F) V^T (p x d)
        for c in range(d):
            sacc = 0.0
            for k in range(p):
                sacc += C[j, k] * Vt[k, c]
            Zr[j, c] = sacc
    for a in range(d):
        for c in range(d):
            s1 = 0.0
            s2 = 0.0
            for j in range(p):
                vja = Vt[j, a]
                s1 += vja * h[j] * Vt[j, c]
                s2 += vja * Zr[j, c]
            Ptil[a, c] -= s1
            Ptd[a, c] -= s2 + X[a, c] + X[c, a]
    return nh
