"""The compiled control callback's stage (vmsctl.sim.compiled_callback): one RK4 stage of the
closed loop
— disturbance, M from MuJoCo's sparse inertia, the fused evaluation, the allocation fallback,
ctrl, stage-1 bookkeeping — with no Python in between; for a law with an integral state
(super-twisting, ``SLIDE_GSTA``) also the state's step-boundary update (below).

MuJoCo calls a C function pointer (a small numba cfunc built by vmsctl.sim.compiled_callback) that
forwards to :func:`cb_stage`, compiled as a cached cfunc, with the address of a *context*: an
int64 array ``[mjData*, offsetof(mjData, time), then (address, n0, n1) per array of
layout.CONTEXT]``; :data:`~.layout.CB` names each array's index.

**Law state** (vmsctl.control.laws.baselines.state's rule): the held w (``sta_w``) is advanced at
the
first stage of step k+1, before that stage's evaluation, from step k's stage-1 output
(``last_out``: in sampled mode the last sample's) by :func:`~.laws.sta_advance`;
``CB_W_PENDING`` says that a step's update is due, and :func:`advance_pending` (called by
vmsctl.sim.compiled_callback when the callback is uninstalled) applies the last step's, so that w
after a
run is the Python loop's z_N. ``CB_W_CLAMPED`` counts the steps the anti-windup clamp held.

**Chunked stepping** (``CB_CHUNKED``; vmsctl.sim.experiment steps ``mj_step(m, d, nstep)``): the
stage finds the step boundaries itself (every ``CB_NPER`` calls: 4 under RK4), counts the
steps (``CB_K``), sets the sample-due rule (``k % CB_HOLD == 0``) and, at stage 1 of step k,
writes the loop's per-step records of step k (``run_*``: u, the summary, a rank switch). Before
that it checks the end of step k-1 for what would stop the Python loop (a failed stage,
a non-finite or huge state, a MuJoCo warning, max |x~| > sim.max_error): a superset of the
loop's checks; on any, it stops (``CB_STOP``: no more evaluations, calls or records, ctrl = 0)
and the loop replays the chunk step by step from its start, which decides exactly as before.
"""

from __future__ import annotations

import numpy as np

from .allocation import lstsq_clip
from .fused import (
    ALLOC_FALLBACK,
    ERR_M_NOT_PD,
    IP_SLIDE,
    VARIANTS,
    fused_continuous,
    fused_evaluate,
    fused_hierarchy,
    fused_python_law,
    fused_python_law_continuous,
    fused_taskspace,
)
from .jit import HAVE_NUMBA, jit, numba
from .laws import SLIDE_GSTA, sta_advance
from .layout import CB, Buffers, O, Params, State, Tables, view1
from .sensing import SC_PLANT, SC_PLANT_N, SC_TRUTH, at, delay, measure
from .tasks import task_error

__all__ = ["CB_STAGE", "CB_STATUS", "CB_NEVAL", "CB_CALLS", "CB_SAMPLE_DUE", "CB_MODE",
           "CB_EE_ROW", "CB_EE_KIND", "CB_NSTATE", "CB_EE_NONE", "CB_EE_POSE", "CB_EE_POS",
           "CB_ERR_M_NOT_PD", "CB_ERR_WRONG_DATA", "CB_W_PENDING", "CB_W_CLAMPED", "CB_CHUNKED",
           "CB_K", "CB_STOP", "CB_NPER", "CB_HOLD", "CB_NWARN0", "CB_SENSED", "CB_SENSED_N",
           "cb_stage",
           "evaluate_context", "advance_pending", "VARIANT_CODES", "make_stage", "EVALUATE"]

# the callback's int64 state array
@jit
def full_m_from_csr(Ms, rownnz, rowadr, colind, M0):
    """mj_fullM: the dense symmetric M0 (nv x nv) from MuJoCo's sparse lower triangle ``Ms``
    (d.M) in CSR form (m.M_rownnz, m.M_rowadr, m.M_colind)."""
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


CB_STAGE, CB_STATUS, CB_NEVAL, CB_CALLS, CB_SAMPLE_DUE, CB_MODE, CB_EE_ROW, CB_EE_KIND = range(8)
CB_W_PENDING, CB_W_CLAMPED = 8, 9  # the law state's update is due; steps clamped (docstring)
# the chunked loop (docstring): on; steps begun; stopped; stages per step; steps per sample;
# MuJoCo's warning count at the run's start
CB_CHUNKED, CB_K, CB_STOP, CB_NPER, CB_HOLD, CB_NWARN0 = range(10, 16)
# the controller's own MjData (kernels.sensing): the sensed context's address (0: none), length
CB_SENSED, CB_SENSED_N = 16, 17
CB_NSTATE = 18
#: the variants (vmsctl.kernels.fused.VARIANTS) by their code in make_stage / make_evaluate
VARIANT_CODES = tuple(VARIANTS)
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

    # context array i as a float64 / int64 / int32 vector or matrix
    @jit
    def _cf1(c, i):
        o = 2 + 3 * i
        return numba.carray(_i2p(c[o]), c[o + 1], np.float64)

    @jit
    def _cf2(c, i):
        o = 2 + 3 * i
        return numba.carray(_i2p(c[o]), (c[o + 1], c[o + 2]), np.float64)

    @jit
    def _ci1(c, i):
        o = 2 + 3 * i
        return numba.carray(_i2p(c[o]), c[o + 1], np.int64)

    @jit
    def _ci2(c, i):
        o = 2 + 3 * i
        return numba.carray(_i2p(c[o]), (c[o + 1], c[o + 2]), np.int64)

    @jit
    def _cj1(c, i):
        o = 2 + 3 * i
        return numba.carray(_i2p(c[o]), c[o + 1], np.int32)

    @jit
    def _cj2(c, i):
        o = 2 + 3 * i
        return numba.carray(_i2p(c[o]), (c[o + 1], c[o + 2]), np.int32)

    @jit
    def _params(c):
        return Params(_ci1(c, CB.ip), _cf1(c, CB.fsc), _ci1(c, CB.dims), _ci1(c, CB.offs),
                      _ci2(c, CB.tasks), _cf2(c, CB.tfp), _cf2(c, CB.Kp), _cf2(c, CB.Kd),
                      _cf2(c, CB.Ks), _cf1(c, CB.sta_w), _cf2(c, CB.sta_k), _cf1(c, CB.sta_p))

    @jit
    def _tables(c):
        return Tables(_ci2(c, CB.bodies), _cf2(c, CB.bfp), _ci1(c, CB.dof_parent),
                      _ci1(c, CB.dof_quat), _ci1(c, CB.dof_body), _ci2(c, CB.geoms),
                      _cf2(c, CB.gfp), _ci2(c, CB.boxes), _cf2(c, CB.bxfp), _cf2(c, CB.actfp),
                      _cf1(c, CB.dmp), _ci2(c, CB.spi), _cf2(c, CB.spf))

    @jit
    def _state(c):
        return State(_cf1(c, CB.qpos), _cf1(c, CB.qvel), _cf2(c, CB.M0), _cf2(c, CB.xipos),
                     _cf2(c, CB.ximat), _cf2(c, CB.cdof), _cf2(c, CB.cdof_dot),
                     _cf2(c, CB.cvel), _cf2(c, CB.subtree_com), _cf2(c, CB.site_xpos),
                     _cf2(c, CB.site_xmat), _cf2(c, CB.geom_xpos), _cf1(c, CB.actuator_moment),
                     _cj1(c, CB.moment_rownnz), _cj1(c, CB.moment_rowadr),
                     _cj1(c, CB.moment_colind))

    @jit
    def evaluate_context(c, t):
        """:func:`~.fused.fused_evaluate` on the records of a context (its arrays up to
        ``wlay``): how Python calls the fused evaluation, one int64 array to type at dispatch
        instead of some forty arrays in records (about 1 us against 10-20 us). Every variant
        is compiled with it: the controller calls :data:`EVALUATE`'s variant instead."""
        return fused_evaluate(_params(c), _tables(c), _state(c), t, _buffers(c))

    @jit
    def _buffers(c):
        return Buffers(_cf1(c, CB.out), _ci1(c, CB.ranks), _cf1(c, CB.ws), _ci2(c, CB.olay),
                       _ci2(c, CB.wlay))

    def make_evaluate(code):
        """:func:`evaluate_context` for the variant ``VARIANT_CODES[code]`` only."""

        @jit
        def evaluate(c, t):
            par, tab, st, buf = _params(c), _tables(c), _state(c), _buffers(c)
            if code == 0:
                return fused_hierarchy(par, tab, st, t, buf)
            if code == 1:
                return fused_continuous(par, tab, st, t, buf)
            if code == 2:
                return fused_taskspace(par, tab, st, t, buf)
            if code == 3:
                return fused_python_law(par, tab, st, t, buf)
            return fused_python_law_continuous(par, tab, st, t, buf)

        return evaluate

    #: variant name -> the compiled evaluation of that variant (compiled on its first call)
    EVALUATE = {name: make_evaluate(i) for i, name in enumerate(VARIANT_CODES)}

    def make_stage(code, sta, sampled):
        """The stage function of :func:`cb_stage` for one variant (``VARIANT_CODES[code]``),
        with the law state's update only where ``sta`` (a super-twisting law) and the
        between-samples path only where ``sampled``: constants of the closure, so that numba
        compiles only what the run uses (vmsctl.sim.compiled_callback compiles it as a cached C
        function, ``void(int64, int64, int64)``)."""

        def stage(ctx_addr, ctx_len, d_addr):
            c = numba.carray(_i2p(ctx_addr), ctx_len, np.int64)
            st = _ci1(c, CB.state)
            if d_addr != c[0]:  # MuJoCo is stepping another MjData: leave it alone
                st[CB_STATUS] = CB_ERR_WRONG_DATA
                return
            ctrl = _cf1(c, CB.ctrl)
            if not _cb_enter(c, st, ctrl):
                return
            t = numba.carray(_i2p(d_addr + c[1]), 1, np.float64)[0]
            first = st[CB_STAGE] == 1
            if sta:
                if first and st[CB_W_PENDING] != 0:  # the step boundary: the law's state
                    _cb_advance_state(c, st)
            # the disturbance f of (3b), body-fixed base part: qfrc = [R f_lin, f_ang, f_joints]
            _cb_disturbance(t, _cf2(c, CB.dist), _cf1(c, CB.dsc), _cf2(c, CB.xmat),
                            _cf1(c, CB.qfrc_applied))
            evaluate = st[CB_MODE] == 0 or (first and st[CB_SAMPLE_DUE] != 0)
            if evaluate:
                if st[CB_SENSED] != 0:  # the controller's MjData from the plant's (sensing)
                    measure(at(st[CB_SENSED], st[CB_SENSED_N]),
                            st[CB_K] - 1 if st[CB_CHUNKED] != 0 else -1, t)
                _cb_full_m(c)
                par, tab, sv, buf = _params(c), _tables(c), _state(c), _buffers(c)
                if code == 0:
                    status = fused_hierarchy(par, tab, sv, t, buf)
                elif code == 1:
                    status = fused_continuous(par, tab, sv, t, buf)
                elif code == 2:
                    status = fused_taskspace(par, tab, sv, t, buf)
                else:
                    status = fused_evaluate(par, tab, sv, t, buf)
                st[CB_NEVAL] += 1
                if not _cb_output(c, st, ctrl, status, first, t):
                    return
            else:
                if sampled:
                    if first:  # sampled mode between samples: the task error for the recorder
                        _cb_task_error(_cb_plant_context(c, st), t)
                        _cb_summary(st, _cf1(c, CB.err_buf), _cf1(c, CB.summary))
                u_hold = _cf1(c, CB.u_hold)
                for a in range(ctrl.shape[0]):
                    ctrl[a] = u_hold[a]
            if sta:
                if first and _ci1(c, CB.ip)[IP_SLIDE] == SLIDE_GSTA:
                    st[CB_W_PENDING] = 1  # this step's update, from last_out, at the next one
            if first and st[CB_CHUNKED] != 0:
                _cb_record(c, st[CB_K] - 1)

        return stage

    #: one callback call (one RK4 stage) of any variant (see the module docstring; it
    #: compiles every variant): vmsctl.sim.compiled_callback compiles a variant's :func:`make_stage`
    cb_stage = make_stage(len(VARIANT_CODES), True, True)

    @jit
    def _cb_enter(c, st, ctrl):
        """The call's bookkeeping before the evaluation: in chunked stepping the step
        boundaries and the stop rule (docstring, "Chunked stepping"); the call and stage
        counts; ctrl = 0 and False where the stage must not evaluate (stopped, or a failed
        stage earlier)."""
        if st[CB_CHUNKED] != 0:
            if st[CB_STOP] == 0:
                if st[CB_STAGE] == st[CB_NPER]:
                    st[CB_STAGE] = 0
                if st[CB_STAGE] == 0:
                    _cb_begin_step(c, st)
            if st[CB_STOP] != 0:
                for a in range(ctrl.shape[0]):
                    ctrl[a] = 0.0
                return False
        st[CB_CALLS] += 1
        st[CB_STAGE] += 1
        if st[CB_STATUS] != 0:
            for a in range(ctrl.shape[0]):
                ctrl[a] = 0.0
            return False
        return True

    @jit
    def _cb_output(c, st, ctrl, status, first, t):
        """After an evaluation: the status (M not positive definite: ctrl = 0, False), the
        allocation fallback, ctrl = u and, at stage 1, the copies the recorder reads."""
        out, ol, ranks = _cf1(c, CB.out), _ci2(c, CB.olay), _ci1(c, CB.ranks)
        if status == ERR_M_NOT_PD:
            st[CB_STATUS] = CB_ERR_M_NOT_PD
            for a in range(ctrl.shape[0]):
                ctrl[a] = 0.0
            return False
        if status == ALLOC_FALLBACK:
            lstsq_clip(_cf2(c, CB.actfp), out, ol)
        u = view1(out, ol, O.u)
        nu = ctrl.shape[0]
        for a in range(nu):
            ctrl[a] = u[a]
        if first:
            last = _cf1(c, CB.last_out)
            for a in range(out.shape[0]):
                last[a] = out[a]
            lr = _ci1(c, CB.last_ranks)
            for a in range(ranks.shape[0]):
                lr[a] = ranks[a]
            if st[CB_SENSED] != 0:  # the delayed output, the true task error (sensing)
                u = _cb_sensed_output(c, st, t, last, lr, ctrl)
            u_hold = _cf1(c, CB.u_hold)
            for a in range(nu):
                u_hold[a] = u[a]
            _cb_summary(st, view1(last, ol, O.error), _cf1(c, CB.summary))
        return True

    @jit
    def _cb_plant_context(c, st):
        """The context over the plant's MjData (its task error is the true one): ``c``
        itself unless the controller has its own MjData (CB_SENSED)."""
        if st[CB_SENSED] == 0:
            return c
        s = at(st[CB_SENSED], st[CB_SENSED_N])
        return at(s[SC_PLANT], s[SC_PLANT_N])

    @jit
    def _cb_sensed_output(c, st, t, last, lr, ctrl):
        """The step's output with the controller's own MjData (kernels.sensing): the delayed
        one in ``last``/``lr``, its error replaced by the true one (SC_TRUTH) and its u in
        ``ctrl``; gives that u."""
        s = at(st[CB_SENSED], st[CB_SENSED_N])
        delay(s, last, lr)
        ol = _ci2(c, CB.olay)
        if s[SC_TRUTH] != 0:
            _cb_task_error(at(s[SC_PLANT], s[SC_PLANT_N]), t)
            e, eb = view1(last, ol, O.error), _cf1(c, CB.err_buf)
            for a in range(e.shape[0]):
                e[a] = eb[a]
        u = view1(last, ol, O.u)
        for a in range(ctrl.shape[0]):
            ctrl[a] = u[a]
        return u

    @jit
    def _cb_begin_step(c, st):
        """Stage 1 of step k = CB_K: stop if step k-1 ended in what stops the Python loop (a
        superset of its checks: any entry of the state non-finite or above 1e300 in size, so
        that no sum of them overflows), else count the step and set its sample-due rule."""
        k = st[CB_K]
        if k > 0:
            stop = st[CB_STATUS] != 0
            for x in _cf1(c, CB.qpos):
                stop |= not abs(x) <= 1e300
            for x in _cf1(c, CB.qvel):
                stop |= not abs(x) <= 1e300
            w = _cj2(c, CB.run_warn)
            n = 0
            for i in range(w.shape[0]):
                n += w[i, 1]
            stop |= n > st[CB_NWARN0]
            stop |= not _cf1(c, CB.run_emax)[k - 1] <= _cf1(c, CB.run_fsc)[0]
            if stop:
                st[CB_STOP] = 1
                return
        st[CB_K] = k + 1
        st[CB_SAMPLE_DUE] = 1 if k % st[CB_HOLD] == 0 else 0

    @jit
    def _cb_record(c, k):
        """Step k's records for the loop (as vmsctl.sim.experiment's per-step loop writes them): the
        stage-1 (or held) u, the summary, and whether the ranks differ from step k-1's."""
        u, uk = _cf1(c, CB.u_hold), _cf2(c, CB.run_u)[k]
        for a in range(u.shape[0]):
            uk[a] = u[a]
        sm = _cf1(c, CB.summary)
        _cf1(c, CB.run_ee_pos)[k] = sm[0]
        _cf1(c, CB.run_ee_ori)[k] = sm[1]
        _cf1(c, CB.run_emax)[k] = sm[2]
        lr, pr = _ci1(c, CB.last_ranks), _ci1(c, CB.run_prev_ranks)
        sw = 0
        for a in range(lr.shape[0]):
            if k > 0 and lr[a] != pr[a]:
                sw = 1
            pr[a] = lr[a]
        _ci1(c, CB.run_switch)[k] = sw

    @jit
    def _cb_advance_state(c, st):
        """w <- the step-boundary update from last_out's s and saturation (sta_advance)."""
        last, ol = _cf1(c, CB.last_out), _ci2(c, CB.olay)
        st[CB_W_CLAMPED] += sta_advance(_cf1(c, CB.sta_w), view1(last, ol, O.s),
                                        view1(last, ol, O.saturated), _cf2(c, CB.sta_k),
                                        _cf1(c, CB.sta_p))
        st[CB_W_PENDING] = 0

    @jit
    def advance_pending(c):
        """The last step's state update if it is still due (at the end of a run)."""
        st = _ci1(c, CB.state)
        if st[CB_W_PENDING] != 0:
            _cb_advance_state(c, st)

    @jit
    def _cb_task_error(c, t):
        """x~ at the current state into err_buf (J and the rest go to scratch)."""
        task_error(_params(c), _tables(c), _state(c), t, _cf1(c, CB.err_buf))

    @jit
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

    @jit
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

    @jit
    def _cb_full_m(c):
        """mj_fullM: the dense inertia M0 from MuJoCo's sparse lower triangle (d.M, CSR)."""
        full_m_from_csr(_cf1(c, CB.M), _cj1(c, CB.M_rownnz), _cj1(c, CB.M_rowadr),
                        _cj1(c, CB.M_colind), _cf2(c, CB.M0))
