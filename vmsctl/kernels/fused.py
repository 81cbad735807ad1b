"""The fused evaluation (controller backend ``numba``): one controller evaluation after
MuJoCo's own position/velocity stages, in one compiled call, stage by stage:

    model terms (M_hat, C_hat, g, D; M_hat_dot = s_I (C + C^T), (4b))   jacobians.model_terms
    task stack (x~, J, dJ/dt, x_d_dot, x_d_ddot)                         tasks.stack
    decomposition (7)-(10) and its rates along the flow       decompose.decompose_with_rates
    v_r and its rate (Section 3.3)                                       tasks.reference_velocity
    v, s; the law's task force and tau (12)-(16)                         laws
      (or, for OSC / TPIK, instead of the hierarchy and the law       taskspace)
    B(q) and lsq_clip allocation                                         allocation

The same mathematics as the numpy reference path of
:class:`vmsctl.control.controller.HierarchicalController` (held equal to 1e-10 by
tests/test_fast_path.py); only the order of floating-point operations differs (the SVD of a
task block is a Jacobi eigen-decomposition of its Gram matrix; the rates are the analytic ones
of :func:`vmsctl.control.hierarchy.decomposition_rate`; Gamma and Delta are never formed).
"""

from __future__ import annotations

from .allocation import actuator_map, lsq_clip
from .decompose import decompose_with_rates
from .jacobians import model_terms
from .jit import jit
from .laws import law_inputs, task_force, torque, velocities
from .layout import O, W, view1, view2
from .tasks import reference_velocity, stack
from .taskspace import task_space_law

__all__ = ["OK", "ERR_M_NOT_PD", "ALLOC_FALLBACK", "IP", "fused_evaluate"]

# status codes of fused_evaluate
OK, ERR_M_NOT_PD, ALLOC_FALLBACK = 0, 1, 2
# the integer switches Params.ip: [hydro, slide, use_vr, gravity on, lsq_clip allocation,
# law in Python (stop after v, s and B: the caller computes tau and allocates)]
IP_HYDRO, IP_SLIDE, IP_USE_VR, IP_GRAVITY, IP_FAST_ALLOC, IP_PY_LAW = range(6)
IP = 6


@jit
def fused_evaluate(par, tab, st, t, buf):
    """One controller evaluation at the state ``st`` and time t; returns a status code.

    par: :class:`~.layout.Params` (controller), tab: ``Tables`` (model), st: ``State``
    (MjData's arrays, M0 the dense inertia), buf: ``Buffers`` (output and workspace with their
    layouts, :mod:`.layout`; the workspace is zeroed when created and then kept: it carries
    the SVD starting bases from one call to the next, round-off only)."""
    ip, fsc = par.ip, par.fsc
    s_I, s_C, tol = fsc[0], fsc[1], fsc[3]
    out, ol, ws, wl = buf.out, buf.olay, buf.ws, buf.wlay
    Mh, Ch, D = view2(out, ol, O.M), view2(out, ol, O.C), view2(out, ol, O.D)
    g = view1(out, ol, O.g)
    J, Jp, Jpd = view2(out, ol, O.J), view2(out, ol, O.Jbar_pinv), view2(out, ol, O.Jp_dot)
    err, vr, vrdot = view1(out, ol, O.error), view1(out, ol, O.v_r), view1(out, ol, O.vr_dot)
    Md, Jd = view2(ws, wl, W.Md), view2(ws, wl, W.Jd)
    xd, xdd = view1(ws, wl, W.xd), view1(ws, wl, W.xdd)
    nv = st.qvel.shape[0]

    # model terms
    M0 = st.M0
    for a in range(nv):
        for c in range(nv):
            Mh[a, c] = s_I * M0[a, c]
    model_terms(tab, ip[IP_GRAVITY], fsc[5:8], st, Ch, g, D, ws, wl)
    for a in range(nv):  # M_hat_dot = s_I (C + C^T) (4b), from the plant's C before scaling,
        for c in range(a, nv):  # by pairs (a, c), (c, a): x + y == y + x exactly
            cac, cca = Ch[a, c], Ch[c, a]
            md = s_I * (cac + cca)
            Md[a, c] = md
            Md[c, a] = md
            Ch[a, c] = cac * s_C
            Ch[c, a] = cca * s_C

    if view1(ws, wl, W.tsp)[0] != 0.0:  # a task-space baseline (taskspace.py): the task
        stack(par, tab, st, t, J, Jd, err, xd, xdd, ws, wl)  # stack, the law, no hierarchy
        if not task_space_law(par, st, buf.ranks, out, ol, ws, wl):
            return ERR_M_NOT_PD
        actuator_map(st, tab.actfp, view2(out, ol, O.B))
        if not ip[IP_FAST_ALLOC]:
            return OK
        return OK if lsq_clip(tab.actfp, out, ol, ws, wl) else ALLOC_FALLBACK

    # hierarchy and rates
    stack(par, tab, st, t, J, Jd, err, xd, xdd, ws, wl)
    if not decompose_with_rates(J, Jd, par.dims, par.offs, Mh, Md, tol, int(fsc[8]), fsc[9],
                                Jp, Jpd, buf.ranks, ws, wl):
        return ERR_M_NOT_PD
    reference_velocity(par, view2(ws, wl, W.proj), view2(ws, wl, W.projd), Jp, Jpd, J, Jd,
                       err, xd, xdd, st.qvel, vr, vrdot, ws, wl)
    velocities(st.qvel, out, ol, ws, wl)

    # the law (unless it runs in Python) and allocation
    actuator_map(st, tab.actfp, view2(out, ol, O.B))
    if ip[IP_PY_LAW]:
        law_inputs(par, out, ol, ws, wl)
        return OK
    task_force(par, buf.ranks, out, ol, ws, wl)
    torque(out, ol, ws, wl)
    if not ip[IP_FAST_ALLOC]:
        return OK
    return OK if lsq_clip(tab.actfp, out, ol, ws, wl) else ALLOC_FALLBACK
