"""Jacobians and model terms: MuJoCo's ``mj_jac`` / ``mj_jacDot`` (engine_core_util.c) on
``cdof``, ``cdof_dot``, ``cvel``, ``subtree_com`` over a body's dof chain (held equal to MuJoCo
to 1e-12), and from them the body sums C (Coriolis), g (gravity minus buoyancy) and D_lin of
:mod:`vmsctl.plants.dynamics` (Section 2, (3)-(4)), then the joint spring-dampers of ``mj_passive``
(:func:`joint_passive`: ``dof_damping`` into D, the joint springs into g)."""

from __future__ import annotations

import math

import numpy as np

from .jit import jit
from .layout import W, view2

__all__ = ["jac_rows", "jac_jacdot_rows", "dof_rates", "jac_point", "jacdot_point",
           "model_terms", "joint_passive", "sub_quat"]

_JNT_FREE, _JNT_BALL = 0, 1  # mjtJoint


@jit
def jac_rows(pts, pi, lastdof, root, dof_parent, cdof, subtree_com, out, ro):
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


@jit
def dof_rates(dof_quat, dof_body, cdof, cdof_dot, cvel, cdd):
    """cdd[i] (nv x 6): the rate of dof i's motion axis as mj_jacDot uses it, cdof_dot, or
    for a quaternion dof crossMotion(cvel[dof_body], cdof). A point's Jacobian rate reads it
    for every dof of its chain, so it is formed once per state (:func:`jac_jacdot_rows`)."""
    for i in range(cdof.shape[0]):
        if dof_quat[i]:
            vb = dof_body[i]
            v0, v1, v2 = cvel[vb, 0], cvel[vb, 1], cvel[vb, 2]
            v3, v4, v5 = cvel[vb, 3], cvel[vb, 4], cvel[vb, 5]
            x0, x1, x2 = cdof[i, 0], cdof[i, 1], cdof[i, 2]
            x3, x4, x5 = cdof[i, 3], cdof[i, 4], cdof[i, 5]
            cdd[i, 0] = -v2 * x1 + v1 * x2
            cdd[i, 1] = v2 * x0 - v0 * x2
            cdd[i, 2] = -v1 * x0 + v0 * x1
            cdd[i, 3] = -v2 * x4 + v1 * x5 + (-v5 * x1 + v4 * x2)
            cdd[i, 4] = v2 * x3 - v0 * x5 + (v5 * x0 - v3 * x2)
            cdd[i, 5] = -v1 * x3 + v0 * x4 + (-v4 * x0 + v3 * x1)
        else:
            for a in range(6):
                cdd[i, a] = cdof_dot[i, a]


@jit
def jac_jacdot_rows(pts, pi, body, lastdof, root, dof_parent, cdd, cdof, cvel, subtree_com,
                    J, rj, Jd, rd):
    """mj_jac and mj_jacDot of the world point pts[pi] attached to ``body`` in one walk of its
    chain: jp, jr into J[rj:rj+3], J[rj+3:rj+6] (the operations of :func:`jac_rows`) and djp,
    djr into Jd[rd:rd+3], Jd[rd+3:rd+6]; cdd: the dofs' axis rates (:func:`dof_rates`). One
    walk instead of two: ~0.19 us less per evaluation for the AIAUV's 18 bodies (1.44 against
    1.64 us, min of 200 batches, 2026-12-16)."""
    nv = J.shape[1]
    for a in range(6):
        for c in range(nv):
            J[rj + a, c] = 0.0
    for a in range(6):
        for c in range(nv):
            Jd[rd + a, c] = 0.0
    o0 = pts[pi, 0] - subtree_com[root, 0]
    o1 = pts[pi, 1] - subtree_com[root, 1]
    o2 = pts[pi, 2] - subtree_com[root, 2]
    w0, w1, w2 = cvel[body, 0], cvel[body, 1], cvel[body, 2]
    p3 = cvel[body, 3] - (o1 * w2 - o2 * w1)
    p4 = cvel[body, 4] - (o2 * w0 - o0 * w2)
    p5 = cvel[body, 5] - (o0 * w1 - o1 * w0)
    i = lastdof
    while i >= 0:
        c0, c1, c2 = cdof[i, 0], cdof[i, 1], cdof[i, 2]
        J[rj + 3, i] = c0
        J[rj + 4, i] = c1
        J[rj + 5, i] = c2
        J[rj, i] = cdof[i, 3] + (c1 * o2 - c2 * o1)
        J[rj + 1, i] = cdof[i, 4] + (c2 * o0 - c0 * o2)
        J[rj + 2, i] = cdof[i, 5] + (c0 * o1 - c1 * o0)
        cd0, cd1, cd2 = cdd[i, 0], cdd[i, 1], cdd[i, 2]
        cd3, cd4, cd5 = cdd[i, 3], cdd[i, 4], cdd[i, 5]
        Jd[rd + 3, i] += cd0
        Jd[rd + 4, i] += cd1
        Jd[rd + 5, i] += cd2
        t10 = cd1 * o2 - cd2 * o1
        t11 = cd2 * o0 - cd0 * o2
        t12 = cd0 * o1 - cd1 * o0
        t20 = c1 * p5 - c2 * p4
        t21 = c2 * p3 - c0 * p5
        t22 = c0 * p4 - c1 * p3
        Jd[rd, i] += cd3 + t10 + t20
        Jd[rd + 1, i] += cd4 + t11 + t21
        Jd[rd + 2, i] += cd5 + t12 + t22
        i = dof_parent[i]


@jit
def jac_point(point, lastdof, root, dof_parent, cdof, subtree_com, jp, jr):
    """mj_jac: jp, jr (3 x nv) of a world point attached to a body (its last chain dof)."""
    out = np.empty((6, jp.shape[1]))
    jac_rows(point.reshape((1, 3)), 0, lastdof, root, dof_parent, cdof, subtree_com, out, 0)
    jp[:, :] = out[:3]
    jr[:, :] = out[3:]


@jit
def jacdot_point(point, body, lastdof, root, dof_parent, dof_quat, dof_body, cdof,
                  cdof_dot, cvel, subtree_com, djp, djr):
    """mj_jacDot: djp, djr (3 x nv) of a world point attached to ``body`` (the Jacobian rows
    :func:`jac_jacdot_rows` also gives are dropped)."""
    jac = np.empty((6, djp.shape[1]))
    out = np.empty((6, djp.shape[1]))
    cdd = np.empty((cdof.shape[0], 6))
    dof_rates(dof_quat, dof_body, cdof, cdof_dot, cvel, cdd)
    jac_jacdot_rows(point.reshape((1, 3)), 0, body, lastdof, root, dof_parent, cdd, cdof, cvel,
                    subtree_com, jac, 0, out, 0)
    djp[:, :] = out[:3]
    djr[:, :] = out[3:]



@jit
def _model_terms(bodies, bfp, dof_parent, dof_quat, dof_body, geoms, gfp, boxes, bxfp,
                 grav_on, gvec, qvel, xipos, ximat, cdof, cdof_dot, cvel, subtree_com,
                 geom_xpos, C, g, D):
    """C, g, D (see :func:`model_terms_ws`) from plain arrays, allocating the workspaces."""
    nv = qvel.shape[0]
    nb = bodies.shape[0]
    ns = geoms.shape[0] + boxes.shape[0]
    model_terms_ws(bodies, bfp, dof_parent, dof_quat, dof_body, geoms, gfp, boxes, bxfp,
                   grav_on, gvec, qvel, xipos, ximat, cdof, cdof_dot, cvel, subtree_com,
                   geom_xpos, C, g, D, np.empty((6 * nb, nv)), np.empty((6 * nb, nv)),
                   np.empty((6 * ns, nv)), np.empty((3, 3)), np.empty((3, 3)),
                   np.empty((nv, 6)))


@jit
def model_terms(tab, grav_on, gvec, st, C, g, D, ws, wl):
    """C, g, D at the state ``st`` (a :class:`~.layout.State`) for the model tables ``tab``
    (a :class:`~.layout.Tables`), the workspaces from ``ws`` (layout ``wl``)."""
    model_terms_ws(tab.bodies, tab.bfp, tab.dof_parent, tab.dof_quat, tab.dof_body, tab.geoms,
                   tab.gfp, tab.boxes, tab.bxfp, grav_on, gvec, st.qvel, st.xipos, st.ximat,
                   st.cdof, st.cdof_dot, st.cvel, st.subtree_com, st.geom_xpos, C, g, D,
                   view2(ws, wl, W.P), view2(ws, wl, W.Q), view2(ws, wl, W.S),
                   view2(ws, wl, W.Iw), view2(ws, wl, W.WI), view2(ws, wl, W.cdd))
    joint_passive(tab.dmp, tab.spi, tab.spf, st.qpos, g, D)


@jit
def sub_quat(qa, qb, res):
    """MuJoCo's ``mju_subQuat``: res (3) with qb * quat(res) = qa, the rotation vector of
    qb^-1 qa (``mju_mulQuat`` of the conjugate, then ``mju_quat2Vel`` with dt = 1: an angle
    above pi is taken the other way round)."""
    a0, a1, a2, a3 = qa[0], qa[1], qa[2], qa[3]
    b0, b1, b2, b3 = qb[0], -qb[1], -qb[2], -qb[3]
    w = b0 * a0 - b1 * a1 - b2 * a2 - b3 * a3
    x = b0 * a1 + b1 * a0 + b2 * a3 - b3 * a2
    y = b0 * a2 - b1 * a3 + b2 * a0 + b3 * a1
    z = b0 * a3 + b1 * a2 - b2 * a1 + b3 * a0
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-15:  # mjMINVAL: mju_normalize3 gives the x axis
        x, y, z = 1.0, 0.0, 0.0
    else:
        x, y, z = x / s, y / s, z / s
    angle = 2.0 * math.atan2(s, w)
    if angle > math.pi:
        angle -= 2.0 * math.pi
    res[0] = x * angle
    res[1] = y * angle
    res[2] = z * angle


@jit
def joint_passive(dmp, spi, spf, qpos, g, D):
    """The joint spring-dampers of ``mj_passive`` on the left side of (3b): D += diag(dmp)
    (``dof_damping``; ``dmp`` empty when all zero) and g += k (q - q_spring) per spring row
    (``spi`` [type, qposadr, dofadr], ``spf`` [k, q_spring (7)]; ball and free rotations by
    :func:`sub_quat`), as :class:`vmsctl.plants.dynamics.JointSprings` does. Nothing to do (not a
    bit changed) for a plant without them."""
    for a in range(dmp.shape[0]):
        D[a, a] += dmp[a]
    if spi.shape[0] == 0:
        return
    dif = np.empty(3)
    for i in range(spi.shape[0]):
        jt, pa, da = spi[i, 0], spi[i, 1], spi[i, 2]
        k = spf[i, 0]
        r = 1
        if jt == _JNT_FREE:
            for c in range(3):
                g[da + c] += k * (qpos[pa + c] - spf[i, 1 + c])
            pa += 3
            da += 3
            r = 4
        if jt == _JNT_FREE or jt == _JNT_BALL:
            sub_quat(qpos[pa:pa + 4], spf[i, r:r + 4], dif)
            for c in range(3):
                g[da + c] += k * dif[c]
        else:
            g[da] += k * (qpos[pa] - spf[i, 1])


@jit
def model_terms_ws(bodies, bfp, dof_parent, dof_quat, dof_body, geoms, gfp, boxes, bxfp,
                    grav_on, gvec, qvel, xipos, ximat, cdof, cdof_dot, cvel, subtree_com,
                    geom_xpos, C, g, D, P, Q, S, Iw, WI, cdd):
    """C (body sum, see vmsctl.plants.dynamics), g (gravity minus buoyancy) and D_lin.

    As the numpy reference does, C = P^T Q with the per-body rows P_b = [m Jp; Jr],
    Q_b = [dJp; I_w dJr + [w]x I_w Jr] stacked, and D = S^T S with S_g = [sqrt(b_lin) Jp;
    sqrt(b_ang) Jr] (one matrix product each). Workspaces P, Q (6 nb x nv), S (6 (ngeom +
    nbox) x nv), Iw, WI (3 x 3), cdd (nv x 6, :func:`dof_rates`); every row of P, Q, S is
    written."""
    nv = qvel.shape[0]
    nb = bodies.shape[0]
    dof_rates(dof_quat, dof_body, cdof, cdof_dot, cvel, cdd)
    for a in range(nv):
        g[a] = 0.0
    for bi in range(nb):
        b, last, root = bodies[bi, 0], bodies[bi, 1], bodies[bi, 2]
        mass = bfp[bi, 0]
        o = 6 * bi
        jac_jacdot_rows(xipos, b, b, last, root, dof_parent, cdd, cdof, cvel, subtree_com,
                        P, o, Q, o)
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
        # the 3 x 3 factors in locals, one pass per output (column by column, as before)
        i00, i01, i02 = Iw[0, 0], Iw[0, 1], Iw[0, 2]
        i10, i11, i12 = Iw[1, 0], Iw[1, 1], Iw[1, 2]
        i20, i21, i22 = Iw[2, 0], Iw[2, 1], Iw[2, 2]
        k00, k01, k02 = WI[0, 0], WI[0, 1], WI[0, 2]
        k10, k11, k12 = WI[1, 0], WI[1, 1], WI[1, 2]
        k20, k21, k22 = WI[2, 0], WI[2, 1], WI[2, 2]
        for c in range(last + 1):
            d0, d1, d2 = Q[o + 3, c], Q[o + 4, c], Q[o + 5, c]
            r0, r1, r2 = P[o + 3, c], P[o + 4, c], P[o + 5, c]
            Q[o + 3, c] = i00 * d0 + i01 * d1 + i02 * d2 + k00 * r0 + k01 * r1 + k02 * r2
            Q[o + 4, c] = i10 * d0 + i11 * d1 + i12 * d2 + k10 * r0 + k11 * r1 + k12 * r2
            Q[o + 5, c] = i20 * d0 + i21 * d1 + i22 * d2 + k20 * r0 + k21 * r1 + k22 * r2
        if grav_on:
            g0, g1, g2 = gvec[0], gvec[1], gvec[2]
            for c in range(last + 1):
                g[c] -= wg * (P[o, c] * g0 + P[o + 1, c] * g1 + P[o + 2, c] * g2)
        for a in range(3):  # row by row (contiguous)
            for c in range(last + 1):
                P[o + a, c] *= mass
    np.dot(P.T, Q, C)
    # linear damping: geoms (ellipsoid model) at their centres, boxes at the body COM
    ng = geoms.shape[0]
    nx = boxes.shape[0]
    for gi in range(ng + nx):
        o = 6 * gi
        if gi < ng:
            last, root = geoms[gi, 2], geoms[gi, 3]
            bl, ba = gfp[gi, 0], gfp[gi, 1]
            jac_rows(geom_xpos, geoms[gi, 0], last, root, dof_parent, cdof, subtree_com,
                     S, o)
        else:
            last, root = boxes[gi - ng, 2], boxes[gi - ng, 3]
            bl, ba = bxfp[gi - ng, 0], bxfp[gi - ng, 1]
            jac_rows(xipos, boxes[gi - ng, 0], last, root, dof_parent, cdof, subtree_com,
                       S, o)
        sl, sa = np.sqrt(bl), np.sqrt(ba)
        for a in range(3):  # row by row (contiguous)
            for c in range(last + 1):
                S[o + a, c] *= sl
            for c in range(last + 1):
                S[o + 3 + a, c] *= sa
    np.dot(S.T, S, D)
