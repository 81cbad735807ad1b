"""The compiled control callback: the closed loop's RK4 stages without Python.

With ``sim.compiled=true`` (default) and a configuration the fused kernel covers (built-in
tasks, references and compiled laws, ``lsq_clip`` allocation, analytic derivatives, a
disturbance with a :meth:`~vmsctl.sim.disturbances.Disturbance.compiled_form`), MuJoCo's
``mjcb_control`` is a C function pointer: a ten-instruction forwarder (:class:`_Forwarder`,
emitted by llvmlite) that calls :func:`vmsctl.kernels.callback.cb_stage`, a numba ``cfunc``
cached on disk. Per stage
it applies the disturbance, rebuilds M from MuJoCo's sparse inertia (``mj_fullM``'s result,
bit for bit), runs :func:`vmsctl.kernels.fused_evaluate` and writes ``ctrl``; at the first
stage of a step it copies the output to the buffer the recorder reads. This is the same
computation as the Python callback of :class:`vmsctl.sim.loop.ClosedLoop` (held equal by
``tests/test_fast_path.py``) without the per-stage Python calls.

How the C callback finds its arrays: :data:`_SLOT` (one per process, its address compiled
into the forwarder) holds the address and length of the active *context*, an int64 array
``[mjData*, offsetof(mjData, time), (address, n0, n1) per array of kernels.CONTEXT]``. Every array
it points to is kept alive by :class:`CompiledCallback`. The callback checks the ``mjData*``
MuJoCo passes against the context's and does nothing to any other MjData (status
``CB_ERR_WRONG_DATA``). It cannot raise: errors are status codes that the loop checks after
each step.
"""

from __future__ import annotations

import ctypes
from contextlib import contextmanager

import mujoco
import numpy as np

from vmsctl import kernels as K
from vmsctl._numba_cache import cached_cfunc
from vmsctl.kernels import callback as KC

__all__ = ["CompiledCallback", "time_offset"]

_SLOT = np.zeros(2, dtype=np.int64)  # [context address, context length]; 0 = inactive
_CFUNC = None
_STAGE = None
_TIME_OFFSET: int | None = None


def _stage_cfunc():
    """:func:`vmsctl.kernels.callback.cb_stage` as a C function, cached on disk like the kernels."""
    global _STAGE
    if _STAGE is None:
        import numba

        sig = numba.types.void(numba.types.int64, numba.types.int64, numba.types.int64)
        _STAGE = cached_cfunc(K.cb_stage, sig)
    return _STAGE


class _Forwarder:
    """The process's MuJoCo callback ``void control(const mjModel*, mjData*)``: if
    :data:`_SLOT` holds a context, call the stage function with it and the mjData pointer.
    Both addresses are constants of this ten-instruction function, so it is emitted as LLVM
    IR and compiled by llvmlite directly (a few ms; a numba cfunc for it cost 0.2-0.4 s per
    process, as its constants defeat numba's cache)."""

    def __init__(self, slot_addr: int, stage_addr: int):
        import llvmlite.binding as llvm
        from llvmlite import ir

        i64 = ir.IntType(64)
        vp = ir.IntType(8).as_pointer()
        mod = ir.Module(name="vmsctl_control")
        fn = ir.Function(mod, ir.FunctionType(ir.VoidType(), [vp, vp]), name="vmsctl_control")
        b = ir.IRBuilder(fn.append_basic_block())
        slot = b.inttoptr(ir.Constant(i64, slot_addr), i64.as_pointer())
        ctx = b.load(slot)
        n = b.load(b.gep(slot, [ir.Constant(ir.IntType(32), 1)]))
        with b.if_then(b.icmp_unsigned("!=", ctx, ir.Constant(i64, 0))):
            sig = ir.FunctionType(ir.VoidType(), [i64, i64, i64])
            b.call(b.inttoptr(ir.Constant(i64, stage_addr), sig.as_pointer()),
                   [ctx, n, b.ptrtoint(fn.args[1], i64)])
        b.ret_void()
        llvm.initialize_native_target()
        llvm.initialize_native_asmprinter()
        tm = llvm.Target.from_default_triple().create_target_machine()
        m = llvm.parse_assembly(str(mod))
        m.verify()
        self._engine = llvm.create_mcjit_compiler(m, tm)  # owns the code: kept alive here
        self._engine.finalize_object()
        addr = self._engine.get_function_address("vmsctl_control")
        self.ctypes = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)(addr)


def control_cfunc():
    """The process's MuJoCo callback (:class:`_Forwarder`), built once."""
    global _CFUNC
    if _CFUNC is None:
        _CFUNC = _Forwarder(int(_SLOT.ctypes.data), int(_stage_cfunc().address))
    return _CFUNC


_SUPPORTED: bool | None = None


def supported(data: mujoco.MjData) -> bool:
    """Whether this MuJoCo takes a C function pointer as ``mjcb_control`` and exposes what the
    context needs (``MjData._address``, the sparse inertia ``MjData.M``); probed once per
    process (MuJoCo 4.0 does). Without it the Python callback runs."""
    global _SUPPORTED
    if _SUPPORTED is None:
        ok = hasattr(data, "_address") and hasattr(data, "M")
        if ok:
            prev = mujoco.get_mjcb_control()
            try:
                mujoco.set_mjcb_control(control_cfunc().ctypes)
            except (TypeError, ValueError):
                ok = False
            finally:
                mujoco.set_mjcb_control(prev)
        _SUPPORTED = ok
    return _SUPPORTED


def _find_u64(base: int, value: int, limit: int = 1 << 22, step: int = 512) -> int:
    """The first 8-aligned byte offset from ``base`` whose uint64 equals ``value``, reading in
    small chunks so that nothing far past the field found is read."""
    off = 0
    while off < limit:
        a = np.frombuffer((ctypes.c_uint64 * (step // 8)).from_address(base + off), np.uint64)
        hit = np.flatnonzero(a == np.uint64(value))
        if hit.size:
            return off + int(hit[0]) * 8
        off += step
    raise RuntimeError("field not found in mjData")


def time_offset(data: mujoco.MjData) -> int:
    """offsetof(mjData, time), found once per process: ``time`` lies before the array pointers
    (``qpos`` first among them), and is the one double there that follows three sentinel
    values written to ``data.time``."""
    global _TIME_OFFSET
    if _TIME_OFFSET is None:
        base = int(data._address)
        end = _find_u64(base, int(data.qpos.ctypes.data))
        arr = np.frombuffer((ctypes.c_double * (end // 8)).from_address(base), np.float64)
        old, hits = data.time, None
        try:
            for s in (1234.5678125, -9876.25, 3.0e-300):
                data.time = s
                h = set(np.flatnonzero(arr == s).tolist())
                hits = h if hits is None else hits & h
        finally:
            data.time = old
        if not hits or len(hits) != 1:
            raise RuntimeError(f"offsetof(mjData, time) not found ({hits})")
        _TIME_OFFSET = hits.pop() * 8
    return _TIME_OFFSET


def _warning_counters(data: mujoco.MjData) -> np.ndarray:
    """MuJoCo's ``mjData.warning`` (mjWarningStat: int lastinfo, int number) as a live int32
    array of shape (mjNWARNING, 2), for the compiled stage to read."""
    num = data.warning.number
    n = num.shape[0]
    arr = np.frombuffer((ctypes.c_int32 * (2 * n)).from_address(int(num.ctypes.data) - 4),
                        np.int32).reshape(n, 2)
    if num.strides != (8,) or not np.array_equal(arr[:, 1], num):
        raise RuntimeError("mjData.warning is not the expected array of (lastinfo, number)")
    return arr


def _unchanged(obj, name: str) -> bool:
    """Whether ``obj.name`` is the library's method: not replaced on the instance (e.g. a test
    or a user wrapping it) nor overridden by a subclass outside vmsctl; otherwise the Python
    callback runs, so that the replacement is what gets called."""
    if name in vars(obj):
        return False
    return getattr(type(obj), name).__module__.startswith("vmsctl.")


class CompiledCallback:
    """The context of one closed loop (see the module docstring); ``build`` gives None when
    the configuration is not covered (the Python callback runs instead)."""

    #: what the per-step loop tells the step index (vmsctl.sim.sensed_callback; None: nothing)
    sensing = None

    def __init__(self):
        self.arrays: dict[str, np.ndarray] = {}

    @classmethod
    def build(cls, controller, disturbance, data: mujoco.MjData, sampled: bool,
              state_data: mujoco.MjData | None = None):
        """The context for the plant's ``data``; the controller reads ``state_data`` (its
        own MjData, kept in sync by the stage: vmsctl.sim.sensed_callback) or ``data``."""
        if not K.HAVE_NUMBA or not _unchanged(controller, "evaluate") \
                or not _unchanged(disturbance, "apply"):
            return None
        fp = controller._fast_path()
        form = disturbance.compiled_form()
        if fp is None or not fp.fast_alloc or fp.py_law or form is None \
                or not supported(data):
            return None
        self = cls()
        self.fp, self.data, self.model = fp, data, fp.model
        sd = data if state_data is None else state_data
        fp.prepare(sd)  # binds the data, refreshes ip/fsc/gains from the controller
        dist, dsc = form
        nv, nu = fp.nv, fp.nu
        st = np.zeros(K.CB_NSTATE, dtype=np.int64)
        st[K.CB_MODE] = 1 if sampled else 0
        m, d = self.model, data
        arrays = {**fp.par._asdict(), **fp.tab._asdict(), **fp.state._asdict()}
        arrays.update(
            out=np.zeros(fp.size), ranks=np.zeros(len(fp.dims), dtype=np.int64), ws=fp.ws,
            olay=fp.olay, wlay=fp.wlay, M=sd.M,
            M_rownnz=m.M_rownnz, M_rowadr=m.M_rowadr, M_colind=m.M_colind, ctrl=d.ctrl,
            qfrc_applied=d.qfrc_applied, xmat=d.xmat, state=st,
            last_out=np.full(fp.size, np.nan), last_ranks=np.zeros(len(fp.dims), np.int64),
            u_hold=np.zeros(nu), err_buf=np.full(fp.m, np.nan),
            dist=np.ascontiguousarray(dist, dtype=float), dsc=np.asarray(dsc, dtype=float),
            summary=np.full(3, np.nan),
            # the chunked loop's records (bind_run): none until bound
            run_u=np.zeros((1, nu)), run_ee_pos=np.zeros(1), run_ee_ori=np.zeros(1),
            run_emax=np.zeros(1), run_switch=np.zeros(1, np.int64),
            run_prev_ranks=np.zeros(len(fp.dims), np.int64), run_warn=_warning_counters(d),
            run_fsc=np.zeros(1),
        )
        ctx = K.context(arrays, head=(int(d._address), time_offset(d)))
        self.arrays = arrays
        self.ctx = np.array(ctx, dtype=np.int64)
        from vmsctl.control.controller import FastOutput

        self._last = FastOutput(fp, arrays["last_out"], arrays["last_ranks"], None)
        self._last_err = fp.view(arrays["last_out"], "error")
        self.state = st
        self.nv, self.nu = nv, nu
        # a law with an integral state: the stage advances it (kernels.callback, "Law state")
        self.law_state = fp.ctl.law.state if fp.sta else None
        return self

    # what a chunk changes besides MjData: everything the stage and the kernels write, the
    # law's state sta_w and the workspace (it carries the SVD warm starts, kernels.decompose)
    # included; saved at a chunk's start, restored for its replay (vmsctl.sim.experiment)
    _MUTABLE = ("state", "out", "ranks", "ws", "M0", "last_out", "last_ranks", "u_hold",
                "err_buf", "summary", "sta_w", "run_prev_ranks")

    def bind_run(self, u, ee_pos, ee_ori, emax, switch, max_error: float, hold: int,
                 stages_per_step: int) -> None:
        """Switch the stage to chunked stepping (kernels.callback, "Chunked stepping"): it
        writes step k's records into row k of these run arrays (n_steps rows each), stops at
        what would stop the loop (``max_error``: sim.max_error), counts the steps itself
        (``stages_per_step`` calls each) and samples every ``hold`` steps. Before
        :meth:`installed`; MuJoCo's warning count now is the run's start."""
        a, st = self.arrays, self.state
        a.update(run_u=u, run_ee_pos=ee_pos, run_ee_ori=ee_ori, run_emax=emax,
                 run_switch=switch, run_fsc=np.array([float(max_error)]))
        self.ctx = K.context(a, head=(int(self.data._address), time_offset(self.data)))
        st[KC.CB_CHUNKED], st[KC.CB_K], st[KC.CB_STOP] = 1, 0, 0
        st[KC.CB_NPER], st[KC.CB_HOLD] = int(stages_per_step), int(hold)
        st[KC.CB_NWARN0] = int(a["run_warn"][:, 1].sum())
        self._saved = {k: a[k].copy() for k in self._MUTABLE}

    def snapshot(self) -> None:
        """Save what a chunk changes (:data:`_MUTABLE`)."""
        a = self.arrays
        for k, v in self._saved.items():
            np.copyto(v, a[k])

    def restore(self) -> None:
        """Back to the last :meth:`snapshot`, and the stage back to one step per ``mj_step``
        (the loop replays from there step by step)."""
        a = self.arrays
        for k, v in self._saved.items():
            np.copyto(a[k], v)
        self.state[KC.CB_CHUNKED] = 0

    @property
    def advances_state(self) -> bool:
        """Whether the compiled stage advances the law's integral state itself (then the
        simulation loop must not call the law's ``advance``)."""
        return self.law_state is not None

    def finish_state(self) -> None:
        """The run's last state update (still due after the last step) and the clamp count
        into the law's :class:`~vmsctl.control.laws.baselines.state.IntegralState`."""
        if self.law_state is None:
            return
        K.advance_pending(self.ctx)
        self.law_state.n_clamped += int(self.state[K.CB_W_CLAMPED])
        self.state[K.CB_W_CLAMPED] = 0

    @contextmanager
    def installed(self):
        """MuJoCo's control callback is the compiled one for a ``with`` block (restored after,
        also on error)."""
        fn = control_cfunc()
        prev = mujoco.get_mjcb_control()
        _SLOT[1] = self.ctx.size
        _SLOT[0] = self.ctx.ctypes.data
        mujoco.set_mjcb_control(fn.ctypes)
        try:
            yield self
        finally:
            mujoco.set_mjcb_control(prev)
            _SLOT[0] = 0
            _SLOT[1] = 0
            self.finish_state()

    def set_summary(self, ee_row: int | None, pose: bool) -> None:
        """Which rows of x~ the per-step summary's end-effector norms take: a pose task at
        ``ee_row`` (position and orientation), a position task (``pose`` false), or none."""
        st = self.state
        st[K.CB_EE_ROW] = 0 if ee_row is None else int(ee_row)
        st[K.CB_EE_KIND] = (K.CB_EE_NONE if ee_row is None else
                            K.CB_EE_POSE if pose else K.CB_EE_POS)

    @property
    def summary(self) -> np.ndarray:
        """[|x~_ee,pos|, |x~_ee,ori|, max |x~|] of the last step's stage 1 (NaN: no such
        task)."""
        return self.arrays["summary"]

    def begin_step(self, sample_due: bool) -> None:
        self.state[K.CB_STAGE] = 0
        self.state[K.CB_SAMPLE_DUE] = 1 if sample_due else 0

    @property
    def status(self) -> int:
        return int(self.state[K.CB_STATUS])

    def status_message(self) -> str:
        code = self.status
        if code == K.CB_ERR_M_NOT_PD:
            return "ValueError: the inertia matrix M is not symmetric positive definite"
        if code == K.CB_ERR_WRONG_DATA:
            return "RuntimeError: the compiled callback was called for another MjData"
        return ""

    def last_output(self):
        """The stage-1 output of the last evaluated step: one object over the context's fixed
        buffer, its lazily computed parts reset (valid until the next step)."""
        out = self._last
        out._alloc = None
        out._dec = None
        return out

    @property
    def last_task_error(self) -> np.ndarray:
        """x~ of the last evaluated stage 1 (a fixed view of the output buffer)."""
        return self._last_err

    @property
    def last_error(self) -> np.ndarray:
        """The task error at the last step start between samples (sampled mode)."""
        return self.arrays["err_buf"]

    @property
    def u_hold(self) -> np.ndarray:
        return self.arrays["u_hold"]

    @property
    def evaluations(self) -> int:
        return int(self.state[K.CB_NEVAL])

    @property
    def calls(self) -> int:
        return int(self.state[K.CB_CALLS])
