"""What the controller knows and sees, inside the compiled callback: its own MjData (the
perturbed model of ``model_error.kind=random``, noisy and delayed sensing; vmsctl.sim.uncertainty).

The Python path (:class:`vmsctl.sim.uncertainty.SensedController`) evaluates the controller on
its own MjData, kept in sync with the plant's at every evaluation. The compiled stage
(:func:`~.callback.cb_stage`) does the same when the callback state's ``CB_SENSED`` holds the
address of a *sensed context*: an int64 array ``[SC_* head, then (address, n0, n1) per array
of SENSED]`` (built by vmsctl.sim.sensed_callback):

- before each evaluation, :func:`measure`: the plant's q and zeta into the controller's
  MjData, plus step k's noise (q's in the tangent space by MuJoCo's ``mj_integratePos``,
  zeta's added), then MuJoCo's position and velocity stages on the controller's model and
  data, C functions called through their addresses (``fns``, ``SC_INTEGRATE``): SensedController
  calls ``mj_fwdPosition`` and ``mj_comVel``; ``fns`` is those two or the parts of
  ``mj_fwdPosition`` that compute what the fused evaluation reads (vmsctl.sim.sensed_callback
  checks that they give the same numbers), so the controller reads the same numbers;
- at a step's (or sample's) evaluation, :func:`delay`: the output enters a ring of
  ``delay + 1`` slots and the one computed ``delay`` updates earlier (before that, the first)
  becomes the applied output: SensedController's queue;
- the recorded task error is the true one (from the plant's state) where the controller's is
  not (noise or delay, ``SC_TRUTH``): the stage evaluates x~ on a second callback context
  over the plant's MjData (``SC_PLANT``), as SensedController's ``stack.evaluate`` on it.

The fused evaluation itself then runs on the controller's MjData, unchanged.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from .jit import HAVE_NUMBA, jit, numba

__all__ = ["SC_MODEL", "SC_DATA", "SC_INTEGRATE", "SC_TIME",
           "SC_NOISY", "SC_DELAY", "SC_TRUTH", "SC_PLANT", "SC_PLANT_N", "SC_HEAD", "SENSED",
           "SN", "SST_K", "SST_N", "sensed_context", "at", "measure", "delay"]

# the head of a sensed context: the controller's mjModel* and mjData*, the address of
# mj_integratePos, offsetof(mjData, time), noise on (0/1), the delay (updates), whether the
# recorded error is the plant's (0/1), the plant's context (address, length)
SC_MODEL, SC_DATA, SC_INTEGRATE, SC_TIME = range(4)
SC_NOISY, SC_DELAY, SC_TRUTH, SC_PLANT, SC_PLANT_N = range(4, 9)
SC_HEAD = 9

_F, _I = "f8", "i8"
# (name, dtype, ndim): the noise per step ([q | zeta], (n_steps + 1) x 2 nv), q's noise as a
# vector for mj_integratePos, the controller's qpos and qvel, the plant's qpos and qvel, the
# delay ring (delay + 1 outputs and ranks), the small state SST_* and the addresses of the
# MuJoCo functions ``void f(const mjModel*, mjData*)`` that forward the controller's MjData,
# called in order
SENSED = (("noise", _F, 2), ("dq", _F, 1), ("sd_qpos", _F, 1), ("sd_qvel", _F, 1),
          ("qpos", _F, 1), ("qvel", _F, 1), ("ring_out", _F, 2), ("ring_ranks", _I, 2),
          ("sst", _I, 1), ("fns", _I, 1))
SN = IntEnum("SN", [(n, i) for i, (n, _, _) in enumerate(SENSED)])
# sst: the step the per-step loop is in (noise row; the chunked stage counts its own), and
# the evaluations that entered the delay ring
SST_K, SST_N = 0, 1


def sensed_context(arrays: dict, head) -> np.ndarray:
    """The int64 sensed context ``[*head, (address, n0, n1) per array of SENSED]``, checking
    each array's dtype, rank and C order (the caller keeps them alive)."""
    ctx = [int(h) for h in head]
    if len(ctx) != SC_HEAD:
        raise ValueError(f"a sensed context's head has {SC_HEAD} entries, not {len(ctx)}")
    for name, dtype, ndim in SENSED:
        a = arrays[name]
        if a.dtype != np.dtype(dtype) or not a.flags.c_contiguous or a.ndim != ndim:
            raise TypeError(f"sensed context: {name} is {a.dtype} {a.shape}, expected "
                            f"C-contiguous {np.dtype(dtype).name} of rank {ndim}")
        ctx += [int(a.ctypes.data), a.shape[0], a.shape[1] if ndim == 2 else 0]
    return np.array(ctx, dtype=np.int64)


if HAVE_NUMBA:
    from llvmlite import ir as _ir
    from numba.core import cgutils as _cgutils
    from numba.extending import intrinsic as _intrinsic

    @_intrinsic
    def _ptr(typingctx, src):
        """int64 -> void* (an address as a pointer)."""
        def codegen(context, builder, sig, args):
            return builder.inttoptr(args[0], _cgutils.voidptr_t)
        return numba.types.voidptr(src), codegen

    @_intrinsic
    def _call_md(typingctx, fn, m, d):
        """``void fn(const mjModel* m, mjData* d)``, fn, m and d given as addresses."""
        def codegen(context, builder, sig, args):
            vp = _cgutils.voidptr_t
            f = builder.inttoptr(args[0], _ir.FunctionType(_ir.VoidType(), [vp, vp])
                                 .as_pointer())
            builder.call(f, [builder.inttoptr(args[1], vp), builder.inttoptr(args[2], vp)])
            return context.get_dummy_value()
        return numba.types.void(fn, m, d), codegen

    @_intrinsic
    def _call_integrate(typingctx, fn, m, qpos, qvel, dt):
        """``void mj_integratePos(const mjModel* m, mjtNum* qpos, const mjtNum* qvel,
        mjtNum dt)`` at address fn (m, qpos, qvel as addresses)."""
        def codegen(context, builder, sig, args):
            vp = _cgutils.voidptr_t
            fnty = _ir.FunctionType(_ir.VoidType(), [vp, vp, vp, _ir.DoubleType()])
            f = builder.inttoptr(args[0], fnty.as_pointer())
            builder.call(f, [builder.inttoptr(args[1], vp), builder.inttoptr(args[2], vp),
                             builder.inttoptr(args[3], vp), args[4]])
            return context.get_dummy_value()
        return numba.types.void(fn, m, qpos, qvel, dt), codegen

    @jit
    def at(addr, n):
        """The int64 array of ``n`` entries at ``addr`` (a context)."""
        return numba.carray(_ptr(addr), n, np.int64)

    @jit
    def _f1(s, i):
        o = SC_HEAD + 3 * i
        return numba.carray(_ptr(s[o]), s[o + 1], np.float64)

    @jit
    def _f2(s, i):
        o = SC_HEAD + 3 * i
        return numba.carray(_ptr(s[o]), (s[o + 1], s[o + 2]), np.float64)

    @jit
    def _i1(s, i):
        o = SC_HEAD + 3 * i
        return numba.carray(_ptr(s[o]), s[o + 1], np.int64)

    @jit
    def _i2(s, i):
        o = SC_HEAD + 3 * i
        return numba.carray(_ptr(s[o]), (s[o + 1], s[o + 2]), np.int64)

    @jit
    def measure(s, k, t):
        """The controller's MjData at the plant's state plus step k's noise (k < 0: the step
        the per-step loop set, ``SST_K``), then its position and velocity stages
        (SensedController._measure, the same MuJoCo functions on the same inputs)."""
        q, v = _f1(s, SN.qpos), _f1(s, SN.qvel)
        sq, sv = _f1(s, SN.sd_qpos), _f1(s, SN.sd_qvel)
        for i in range(q.shape[0]):
            sq[i] = q[i]
        for i in range(v.shape[0]):
            sv[i] = v[i]
        numba.carray(_ptr(s[SC_DATA] + s[SC_TIME]), 1, np.float64)[0] = t
        if s[SC_NOISY] != 0:
            if k < 0:
                k = _i1(s, SN.sst)[SST_K]
            nz = _f2(s, SN.noise)
            row = min(k, nz.shape[0] - 1)
            dq = _f1(s, SN.dq)
            nv = dq.shape[0]
            for i in range(nv):
                dq[i] = nz[row, i]
            o_q, o_dq = SC_HEAD + 3 * SN.sd_qpos, SC_HEAD + 3 * SN.dq
            _call_integrate(s[SC_INTEGRATE], s[SC_MODEL], s[o_q], s[o_dq], 1.0)
            for i in range(nv):
                sv[i] += nz[row, nv + i]
        for f in _i1(s, SN.fns):
            _call_md(f, s[SC_MODEL], s[SC_DATA])

    @jit
    def delay(s, out, ranks):
        """The delayed output (SensedController's queue): ``out`` and ``ranks`` (this
        update's) enter the ring and are replaced by those of ``delay`` updates earlier (the
        first update's before that); nothing with no delay."""
        n_delay = s[SC_DELAY]
        if n_delay == 0:
            return
        ro, rr, sst = _f2(s, SN.ring_out), _i2(s, SN.ring_ranks), _i1(s, SN.sst)
        n = sst[SST_N]
        w = n % (n_delay + 1)
        for a in range(out.shape[0]):
            ro[w, a] = out[a]
        for a in range(ranks.shape[0]):
            rr[w, a] = ranks[a]
        r = max(0, n - n_delay) % (n_delay + 1)
        for a in range(out.shape[0]):
            out[a] = ro[r, a]
        for a in range(ranks.shape[0]):
            ranks[a] = rr[r, a]
        sst[SST_N] = n + 1
