"""The task stack and the reference velocity: x~, J, dJ/dt, x_d_dot, x_d_ddot of the built-in
tasks (joint, site position, orientation, pose; constant and sinusoidal references, as
:mod:`vmsctl.control.tasks` and :mod:`vmsctl.control.references`), and v_r with its rate along the
flow
(Section 3.3, as :meth:`vmsctl.control.controller.HierarchicalController._rates`)."""

from __future__ import annotations

import numpy as np

from .jacobians import dof_rates, jac_jacdot_rows
from .jit import jit
from .layout import W, view1, view2
from .linalg import gain_is_diagonal, gain_matvec_d

__all__ = ["TASK_JOINT", "TASK_POS", "TASK_ORI", "TASK_POSE", "REF_CONST", "REF_SIN",
           "stack", "reference_velocity"]

# task kinds / reference kinds of the task table (controller._FastPath builds it)
TASK_JOINT, TASK_POS, TASK_ORI, TASK_POSE = 0, 1, 2, 3
REF_CONST, REF_SIN = 0, 1


@jit
def _ref_eval(kind, tfp, ti, t, out, o, n):
    """x_d(t) into out[o:o+n]; tfp[ti] = [x0 (n), a (n), w]."""
    if kind == REF_CONST:
        for j in range(n):
            out[o + j] = tfp[ti, j]
    else:
        sw = np.sin(tfp[ti, 2 * n] * t)
        for j in range(n):
            out[o + j] = tfp[ti, j] + tfp[ti, n + j] * sw


@jit
def _ref_vel(kind, tfp, ti, t, out, o, n):
    if kind == REF_CONST:
        for j in range(n):
            out[o + j] = 0.0
    else:
        w = tfp[ti, 2 * n]
        cw = np.cos(w * t)
        for j in range(n):
            out[o + j] = tfp[ti, n + j] * w * cw


@jit
def _ref_acc(kind, tfp, ti, t, out, o, n):
    if kind == REF_CONST:
        for j in range(n):
            out[o + j] = 0.0
    else:
        w = tfp[ti, 2 * n]
        sw = np.sin(w * t)
        for j in range(n):
            out[o + j] = -tfp[ti, n + j] * w * w * sw


@jit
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


@jit
def _times_rd_t(sw, src, dst, tfp, ti, rd):
    """sw[dst:dst+9] = X Rd^T for X at sw[src:src+9], Rd row-major at tfp[ti, rd:rd+9]."""
    for a in range(3):
        for b in range(3):
            sacc = 0.0
            for k in range(3):
                sacc += sw[src + 3 * a + k] * tfp[ti, rd + 3 * b + k]
            sw[dst + 3 * a + b] = sacc


@jit
def _stack(tasks, tfp, m, nv, t, qpos, qvel, site_xpos, site_xmat, dof_parent, dof_quat,
           dof_body, cdof, cdof_dot, cvel, subtree_com, J, Jd, err, xd, xdd, jw, jwd, sw):
    """:func:`_stack_ws` with its dof-rate table allocated."""
    _stack_ws(tasks, tfp, m, nv, t, qpos, qvel, site_xpos, site_xmat, dof_parent, dof_quat,
              dof_body, cdof, cdof_dot, cvel, subtree_com, J, Jd, err, xd, xdd, jw, jwd, sw,
              np.empty((nv, 6)))


@jit
def _stack_ws(tasks, tfp, m, nv, t, qpos, qvel, site_xpos, site_xmat, dof_parent, dof_quat,
              dof_body, cdof, cdof_dot, cvel, subtree_com, J, Jd, err, xd, xdd, jw, jwd, sw,
              cdd):
    """The task stack at one state: x~ (err), J, x_d_dot (xd), and along the flow dJ/dt (Jd)
    and x_d_ddot (xdd), as the tasks' ``jacobian_dot`` / ``desired_acceleration``. ``tasks``
    rows: [kind, row, site or qposadr, dof or the site's body, lastdof of the site's body,
    rootid, refkind]. Workspaces: jw, jwd (6 x nv) the site Jacobian [jp; jr] and its rate;
    sw (>= 48) x_d (3), E (9, row-major), E Rd^T (9), E_dot (9), E_dot Rd^T (9), omega,
    omega_d; cdd (nv x 6): the dofs' axis rates (jacobians.dof_rates)."""
    dof_rates(dof_quat, dof_body, cdof, cdof_dot, cvel, cdd)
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
        jac_jacdot_rows(site_xpos, idx, tasks[ti, 3], tasks[ti, 4], tasks[ti, 5],
                        dof_parent, cdd, cdof, cvel, subtree_com, jw, 0, jwd, 0)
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


@jit
def _ref_velocity(dims, offs, proj, projd, Jp, Jpd, J, Jd, err, xd, xdd, qvel, Kp, vr,
                  vrdot, y, yd, pe, ped, kpe, kped, ed, z, zd):
    """v_r = P (y - K_p P x~), y = T^{-1} x_d_dot by block forward substitution
    (T_ij = J_i Jbar_j^+ below the diagonal blocks), and its rate along the flow as in
    :meth:`vmsctl.control.controller.HierarchicalController._rates`:
    v_r_dot = P_dot (y - K_p P x~) + P (y_dot - K_p (P_dot x~ + P x~_dot)), with
    y_dot_i = x_d_ddot_i - J_dot_i z_i - J_i z_dot_i (z_i = sum_j<i Jbar_j^+ y_j) and
    x~_dot = J zeta - x_d_dot. Workspaces y .. ed (m), z, zd (d)."""
    m = err.shape[0]
    d = J.shape[1]
    r = dims.shape[0]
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
    dk = gain_is_diagonal(Kp)
    gain_matvec_d(Kp, dk, pe, kpe)
    gain_matvec_d(Kp, dk, ped, kped)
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



@jit
def stack(par, tab, st, t, J, Jd, err, xd, xdd, ws, wl):
    """:func:`_stack_ws` on the records (:class:`~.layout.Params`, ``Tables``, ``State``)."""
    _stack_ws(par.tasks, par.tfp, J.shape[0], J.shape[1], t, st.qpos, st.qvel, st.site_xpos,
              st.site_xmat, tab.dof_parent, tab.dof_quat, tab.dof_body, st.cdof, st.cdof_dot,
              st.cvel, st.subtree_com, J, Jd, err, xd, xdd, view2(ws, wl, W.jw),
              view2(ws, wl, W.jwd), view1(ws, wl, W.sw), view2(ws, wl, W.cdd))


@jit
def reference_velocity(par, proj, projd, Jp, Jpd, J, Jd, err, xd, xdd, qvel, vr, vrdot, ws,
                       wl):
    """:func:`_ref_velocity` with its workspace from ``ws``."""
    _ref_velocity(par.dims, par.offs, proj, projd, Jp, Jpd, J, Jd, err, xd, xdd, qvel, par.Kp,
                  vr, vrdot, view1(ws, wl, W.y), view1(ws, wl, W.yd), view1(ws, wl, W.pe),
                  view1(ws, wl, W.ped), view1(ws, wl, W.kpe), view1(ws, wl, W.kped),
                  view1(ws, wl, W.ed), view1(ws, wl, W.z), view1(ws, wl, W.zd))
