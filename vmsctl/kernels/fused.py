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
from .decompose import decompose_continuous, decompose_hard
from .jacobians import model_terms
from .jit import jit
from .laws import law_inputs, task_force, torque, velocities
from .layout import O, W, view1, view2
from .tasks import reference_velocity, stack
from .taskspace import task_space_law

__all__ = ["OK", "ERR_M_NOT_PD", "ALLOC_FALLBACK", "IP", "VARIANTS", "fused_evaluate",
           "fused_hierarchy", "fused_continuous", "fused_taskspace", "fused_python_law",
           "fused_python_law_continuous", "make_fused"]

# status codes of fused_evaluate
OK, ERR_M_NOT_PD, ALLOC_FALLBACK = 0, 1, 2
# the integer switches Params.ip: [hydro, slide, use_vr, gravity on, lsq_clip allocation,
# law in Python (stop after v, s and B: the caller computes tau and allocates)]
IP_HYDRO, IP_SLIDE, IP_USE_VR, IP_GRAVITY, IP_FAST_ALLOC, IP_PY_LAW = range(6)
IP = 6


def make_fused(taskspace: bool, continuous: bool, python_law: bool):
    """The fused evaluation ``f(par, tab, st, t, buf) -> status`` of one variant, compiled on
    its first call with only the stages the variant runs: ``taskspace`` (the OSC / TPIK
    baselines instead of the hierarchy and the law), ``continuous`` (a continuous rank rule,
    :func:`~.decompose.decompose_continuous`, else the hard one), ``python_law`` (stop after
    v, s and B and the law's inputs: the law runs in Python). The switches are constants of
    the closure: numba drops the branches not taken before typing, so a run compiles only
    what it uses (and its cache entry is keyed on them).

    par: :class:`~.layout.Params` (controller), tab: ``Tables`` (model), st: ``State``
    (MjData's arrays, M0 the dense inertia), buf: ``Buffers`` (output and workspace with their
    layouts, :mod:`.layout`; the workspace is zeroed when created and then kept: it carries
    the SVD starting bases from one call to the next, round-off only)."""

    @jit
    def fused(par, tab, st, t, buf):
        out, ol, ws, wl = buf.out, buf.olay, buf.ws, buf.wlay
        _model(par, tab, st, buf)
        if taskspace:  # a task-space baseline (taskspace.py): the stack, the law, no hierarchy
            stack(par, tab, st, t, buf)
            if not task_space_law(par, st, buf.ranks, out, ol, ws, wl):
                return ERR_M_NOT_PD
            return _allocate(par, tab, st, buf)
        # hierarchy and rates
        stack(par, tab, st, t, buf)
        if continuous:
            ok = decompose_continuous(par, buf)
        else:
            ok = decompose_hard(par, buf)
        if not ok:
            return ERR_M_NOT_PD
        reference_velocity(par, st, buf)
        velocities(st.qvel, out, ol, ws, wl)
        # the law (unless it runs in Python) and allocation
        if python_law:
            actuator_map(st, tab.actfp, view2(out, ol, O.B))
            law_inputs(par, out, ol, ws, wl)
            return OK
        task_force(par, buf.ranks, out, ol, ws, wl)
        torque(out, ol, ws, wl)
        return _allocate(par, tab, st, buf)

    return fused


@jit
def _model(par, tab, st, buf):
    """The model terms: M_hat = s_I M, C_hat = s_C C, g, D, and M_hat_dot = s_I (C + C^T)
    (4b), from the plant's C before scaling, by pairs (a, c), (c, a): x + y == y + x
    exactly."""
    ip, fsc = par.ip, par.fsc
    s_I, s_C = fsc[0], fsc[1]
    out, ol, ws, wl = buf.out, buf.olay, buf.ws, buf.wlay
    Mh, Ch, D = view2(out, ol, O.M), view2(out, ol, O.C), view2(out, ol, O.D)
    g = view1(out, ol, O.g)
    Md = view2(ws, wl, W.Md)
    nv = st.qvel.shape[0]
    M0 = st.M0
    for a in range(nv):
        for c in range(nv):
            Mh[a, c] = s_I * M0[a, c]
    model_terms(tab, ip[IP_GRAVITY], fsc[5:8], st, Ch, g, D, buf)
    for a in range(nv):
        for c in range(a, nv):
            cac, cca = Ch[a, c], Ch[c, a]
            md = s_I * (cac + cca)
            Md[a, c] = md
            Md[c, a] = md
            Ch[a, c] = cac * s_C
            Ch[c, a] = cca * s_C


@jit
def _allocate(par, tab, st, buf):
    """B(q) and, with ``lsq_clip`` allocation, u; OK, or ALLOC_FALLBACK where B B^T is not
    safely invertible (the caller runs the fallback)."""
    out, ol = buf.out, buf.olay
    actuator_map(st, tab.actfp, view2(out, ol, O.B))
    if not par.ip[IP_FAST_ALLOC]:
        return OK
    return OK if lsq_clip(tab.actfp, out, ol, buf.ws, buf.wlay) else ALLOC_FALLBACK


#: the variants (name -> the switches of :func:`make_fused`); :func:`variant` picks one
VARIANTS = {
    "hierarchy": (False, False, False),
    "continuous": (False, True, False),
    "taskspace": (True, False, False),
    "python_law": (False, False, True),
    "python_law_continuous": (False, True, True),
}
fused_hierarchy = make_fused(*VARIANTS["hierarchy"])
fused_continuous = make_fused(*VARIANTS["continuous"])
fused_taskspace = make_fused(*VARIANTS["taskspace"])
fused_python_law = make_fused(*VARIANTS["python_law"])
fused_python_law_continuous = make_fused(*VARIANTS["python_law_continuous"])


def variant(taskspace: bool, continuous: bool, python_law: bool) -> str:
    """The name of the variant that runs these switches (a task-space baseline has neither
    a rank rule nor a law in Python)."""
    if taskspace:
        return "taskspace"
    name = "python_law" if python_law else ""
    if continuous:
        name = f"{name}_continuous" if name else "continuous"
    return name or "hierarchy"


@jit
def fused_evaluate(par, tab, st, t, buf):
    """One controller evaluation at the state ``st`` and time t (the variant chosen from the
    records at run time; every variant is compiled with it, so the compiled path calls a
    variant itself); returns a status code (see :func:`make_fused`)."""
    ws, wl = buf.ws, buf.wlay
    if view1(ws, wl, W.tsp)[0] != 0.0:
        return fused_taskspace(par, tab, st, t, buf)
    continuous = int(par.fsc[8]) != 0
    if par.ip[IP_PY_LAW]:
        if continuous:
            return fused_python_law_continuous(par, tab, st, t, buf)
        return fused_python_law(par, tab, st, t, buf)
    if continuous:
        return fused_continuous(par, tab, st, t, buf)
    return fused_hierarchy(par, tab, st, t, buf)
