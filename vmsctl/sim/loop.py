"""The closed loop of one run (:meth:`vmsctl.sim.experiment.Experiment.run`): MuJoCo's control
callback (the Python one, :meth:`ClosedLoop.__call__`, or the compiled one of
:mod:`vmsctl.sim.compiled_callback`), the stepping loops and what a run gives (:class:`RunResult`).

Two loops, the same records: the per-step loop (one ``mj_step`` per step from Python, the
recorder and the divergence checks after each) and, with the compiled callback, the chunked
loop (``mj_step(m, d, nstep)`` from one recorded step to the next, the compiled stage writing
each step's records and stopping on what would stop the per-step loop; a stop puts the run
back to its last snapshot and the per-step loop replays from there, so status, message, step,
metrics and time series are the per-step loop's: tests/test_chunked_loop.py). The recorder's
columns, the diagnostics and the metrics are :mod:`vmsctl.sim.recorder`'s. See
:mod:`vmsctl.sim.experiment` for the modes, divergence and the callback's rules.
"""

from __future__ import annotations

import math
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from vmsctl import fallbacks
from vmsctl import kernels as K
from vmsctl.control.controller import ControlOutput
from vmsctl.control.tasks import JointTask
from vmsctl.kernels import callback as KC
from vmsctl.plants.known_model import UnmodelledMonitor
from vmsctl.sim.diagnostics import run_warnings
from vmsctl.sim.health import (
    JointLimitWatch,
    arm_reach,
    joint_limit_warnings,
    lost_message,
    tracking_warnings,
)
from vmsctl.sim.recorder import RowColumns, RunDiagnostics, compute_metrics, recorded_site_tasks
from vmsctl.sim.recording import FrameRecorder
from vmsctl.sim.sensed_callback import build_callback
from vmsctl.sim.timeseries import TimeSeries

__all__ = ["RunResult", "control_callback", "CHUNKED", "SNAPSHOT_STEPS"]

#: MuJoCo's control-callback calls per mj_step by integrator (mj_step: one mj_forward, RK4
#: three more stages); the chunked loop runs for these (False: the per-step loop always)
_STAGES_PER_STEP = {"RK4": 4, "Euler": 1, "implicit": 1, "implicitfast": 1}
CHUNKED = True
#: steps between the chunked loop's snapshots (the most a diverging run replays step by step)
SNAPSHOT_STEPS = 100



@contextmanager
def control_callback(fn):
    """Install ``fn`` as MuJoCo's (process-global) control callback for a ``with`` block."""
    prev = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(fn)
    try:
        yield
    finally:
        mujoco.set_mjcb_control(prev)



# ---------------------------------------------------------------------------- results
@dataclass
class RunResult:
    """What a run gives: status, message, metrics, the recorded rows (``series``; as a
    DataFrame: :attr:`timeseries`) and, with ``sim.video_fps > 0``, the frames."""

    status: str  # ok | lost | diverged | failed (docs/status-and-warnings.md)
    message: str
    metrics: dict
    series: TimeSeries = field(repr=False)  # the recorded rows (vmsctl.sim.timeseries)
    frames: dict | None = field(default=None, repr=False)  # sim.video_fps > 0 (sim.recording)

    @property
    def timeseries(self):
        """The recorded time series as a ``pandas.DataFrame`` (built on first access)."""
        return self.series.frame


#: rad: a joint this close to a limit of its range counts as at the limit (joints_at_limit)
JOINT_LIMIT_TOL = 1e-3


def joints_at_limit(plant, data, tol: float = JOINT_LIMIT_TOL) -> list[str]:
    """The hinge joints of ``plant`` within ``tol`` rad of (or past) a limit of their range
    at the state ``data`` (limited joints only): at the run's end, the joints a law left
    pinned at a limit in the steady state."""
    m = plant.model
    out = []
    for j, name in zip(plant.hinge_joints, plant.names["joints"], strict=True):
        if m.jnt_limited[j]:
            q = float(data.qpos[m.jnt_qposadr[j]])
            lo, hi = m.jnt_range[j]
            if q <= lo + tol or q >= hi - tol:
                out.append(name)
    return out


def _saturation_metrics(metrics: dict, t, u, ee_pos, plant) -> None:
    """``saturation_onsets`` (vmsctl.sim.diagnostics.saturation_onsets, at most 8) and, for a run
    whose error grew, ``cause`` (vmsctl.sim.diagnostics.loss_cause) into ``metrics``."""
    from vmsctl.sim.diagnostics import loss_cause, saturation_onsets

    m = plant.model
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"#{a}"
             for a in range(m.nu)]
    lo, hi = plant.ctrl_limits()
    onsets = saturation_onsets(t, u, lo, hi, names)
    metrics["saturation_onsets"] = onsets[:8]
    cause = loss_cause(metrics, onsets, t, ee_pos)
    if cause is not None:
        metrics["cause"] = cause


class ClosedLoop:
    """The stepping loop, the callback and the recorder of one run."""

    def __init__(self, exp: Any):  # a vmsctl.sim.experiment.Experiment (it imports this module)
        self.exp = exp
        self.cfg = exp.cfg
        self.m, self.d = exp.model, exp.data
        self.stage = 0  # callback calls within the current step
        self.stage_calls = 0
        self.sample_due = True
        self.last: ControlOutput | None = None
        self.error: BaseException | None = None
        self.u_hold = np.zeros(self.m.nu)
        self.callback_mode = self.cfg.sim.control == "callback"

    # ---------------------------------------------------------------- the callback
    def __call__(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        self.stage_calls += 1
        first = self.stage == 0
        self.stage += 1
        try:
            self.exp.disturbance.apply(d, d.time)
            if self.callback_mode:
                out = self.exp.control.evaluate(d)
                d.ctrl[:] = out.allocation.u
                if first:
                    self.last = out
                    self.u_hold[:] = out.allocation.u  # recorded: the stage-1 command
            else:
                if first and self.sample_due:
                    out = self.exp.control.evaluate(d)
                    self.u_hold[:] = out.allocation.u
                    self.last = out
                elif first:
                    self.last_error = self.exp.stack.evaluate(m, d, d.time).error
                d.ctrl[:] = self.u_hold
        except Exception as exc:  # stop the run cleanly, report as failed
            self.error = exc
            d.ctrl[:] = 0.0
            raise

    # ---------------------------------------------------------------- the loop
    def run(self) -> RunResult:
        c, m, d, exp = self.cfg, self.m, self.d, self.exp
        dt = m.opt.timestep
        n_steps = int(round(c.scenario.duration / dt))
        rec_every = max(1, int(c.sim.record_every))
        plant = exp.plant
        thr, mot = plant.thrusters, plant.motors
        dims = exp.stack.dims
        offs = np.cumsum([0] + dims)
        names = exp.stack.names
        ee_i = names.index("ee_pose") if "ee_pose" in names else None
        # a position-only end-effector task gives the position metrics (orientation NaN)
        eep_i = names.index("ee_position") if ee_i is None and "ee_position" in names else None
        rec_tasks = recorded_site_tasks(names)
        diag = RunDiagnostics(exp) if c.warnings.enabled else None
        unmodelled = UnmodelledMonitor(m, c.sim.integrator)  # vmsctl.plants.known_model
        joint_idx = [i for i, t in enumerate(exp.stack.tasks) if isinstance(t, JointTask)]
        # full-rate arrays (metrics) and decimated rows (time series)
        t_arr = np.full(n_steps, np.nan)
        ee_pos = np.full(n_steps, np.nan)
        ee_ori = np.full(n_steps, np.nan)
        u_arr = np.full((n_steps, m.nu), np.nan)
        rows: list[dict] = []
        status, message = "ok", ""
        warn = d.warning.number  # a live view of MuJoCo's warning counters
        qpos_v, qvel_v = d.qpos, d.qvel  # live views (an attribute access makes a new one)
        n_warn0 = int(warn.sum())
        prev_ranks = None
        switches = 0
        wall0 = time.perf_counter()
        next_progress = c.sim.progress_every if c.sim.progress_every > 0 else math.inf
        k_done = 0
        ranks = np.zeros(len(dims), dtype=int)
        ee0 = int(offs[ee_i]) if ee_i is not None else 0
        eep0 = int(offs[eep_i]) if eep_i is not None else 0
        max_error = c.sim.max_error
        max_ori = c.sim.max_ori_error  # the ee orientation's own bound (|v| of the quaternion)
        limits = JointLimitWatch(m, c.scenario.transient, c.warnings.joint_limit_margin)
        # the compiled callback; with a perturbed model or sensing (exp.sensed) the stage keeps
        # the controller's own MjData itself (vmsctl.sensed_callback)
        cb = (build_callback(exp, d, sampled=not self.callback_mode) if c.sim.compiled
              else None)
        sensed = exp.sensed if cb is None else cb.sensing
        dist = exp.disturbance if exp.disturbance.updates_model else None
        self.compiled = cb is not None
        if cb is not None:
            cb.set_summary(ee0 if ee_i is not None else eep0 if eep_i is not None else None,
                           pose=ee_i is not None)
            summary = cb.summary
            cb_state, cb_u, cb_err, cb_err_between = cb.state, cb.u_hold, cb.last_task_error, \
                cb.last_error
            ST_STAGE, ST_STATUS, ST_DUE = K.CB_STAGE, K.CB_STATUS, K.CB_SAMPLE_DUE
        installed = cb.installed() if cb is not None else control_callback(self)
        # a law with integral state advances it at each step boundary from the step's
        # stage-1 output (held over the RK4 stages; vmsctl.control.laws.baselines.state)
        advance_state = getattr(exp.controller.law, "advance", None)
        if cb is not None and cb.advances_state:  # the compiled stage advances it itself
            advance_state = None
        frames = FrameRecorder.create(exp)  # None unless sim.video_fps > 0
        # the compiled callback with nothing for Python to do per step: steps in chunks
        chunked = (CHUNKED and cb is not None and frames is None and dist is None
                   and advance_state is None and c.sim.integrator in _STAGES_PER_STEP)
        if chunked:
            cb.bind_run(u_arr, ee_pos, ee_ori, np.full(n_steps, np.nan),
                        np.zeros(n_steps, np.int64), max_error, exp.hold,
                        _STAGES_PER_STEP[c.sim.integrator])

        def sample(k, err, out, ranks):  # the time-series row and the diagnostics at step k
            rows.append(self._row(k * dt, err, out, ranks, offs, rec_tasks, joint_idx, thr,
                                  mot, u_arr[k]))
            limits.sample(k, k * dt, qpos_v)
            if diag is not None:
                diag.sample(k * dt, d, out)
            unmodelled.sample(k * dt, d)

        first_step = [None]  # perf_counter at the end of step 0 (after any compile / load)

        def progress():
            nonlocal next_progress
            if first_step[0] is None:
                first_step[0] = (time.perf_counter(), d.time)
            if d.time >= next_progress and not c.quiet:
                wall = time.perf_counter() - wall0
                t1, s1 = first_step[0]  # the ETA from the steps after the first (compile out)
                rate = (time.perf_counter() - t1) / (d.time - s1) if d.time > s1 else 0.0
                eta = rate * (c.scenario.duration - d.time)
                print(f"[{c.controller.name}] t={d.time:5.1f}/{c.scenario.duration:g} s  "
                      f"wall {wall:6.1f} s  ETA {eta:6.1f} s", file=sys.stderr, flush=True)
                next_progress += c.sim.progress_every

        def keep():  # what the chunked loop's replay puts back (_run_chunked)
            return (colrec.n, diag.saved() if diag is not None else None, next_progress,
                    unmodelled.saved())

        def back(saved):
            nonlocal next_progress
            colrec.n, dsaved, next_progress, usaved = saved
            unmodelled.restore(usaved)
            if diag is not None:
                diag.restore(dsaved)

        k_start = 0
        if chunked:
            colrec = RowColumns(self, cb.fp, (n_steps - 1) // rec_every + 1)
            last_buf = cb.arrays["last_out"]

            def sample_chunk(k, err, out):  # sample() with the row as arrays (RowColumns)
                colrec.add(k, err, last_buf, out.ranks)
                limits.sample(k, k * dt, qpos_v)
                if diag is not None:
                    diag.sample(k * dt, d, out)
                unmodelled.sample(k * dt, d)

        with installed:
            if chunked:
                k_start = k_done = self._run_chunked(cb, n_steps, rec_every,
                                                     (max_error, max_ori, ee_ori), t_arr,
                                                     sample_chunk, progress, keep, back)
                if colrec.n:
                    cols = colrec.columns(dt, u_arr, offs, rec_tasks, joint_idx, thr, mot)
                    if k_start < n_steps:  # the per-step loop appends the replayed rows
                        rows = TimeSeries.from_columns(cols).rows
                if k_start:  # the per-step loop goes on from here (a replay, or nothing)
                    switches = int(cb.arrays["run_switch"][:k_start].sum())
                    self.last = cb.last_output()
                    ranks = self.last.ranks
                    prev_ranks = ranks.tobytes()
            for k in range(k_start, n_steps):
                if frames is not None and k == frames.next_k:
                    frames.capture(k, qpos_v)  # the state at the step start
                self.stage = 0
                self.sample_due = (k % exp.hold) == 0
                if sensed is not None:
                    sensed.begin_step(k)
                if dist is not None:
                    dist.step_update(m, k * dt)
                if cb is not None:  # CompiledCallback.begin_step, inlined
                    cb_state[ST_STAGE] = 0
                    cb_state[ST_DUE] = self.sample_due
                try:
                    mujoco.mj_step(m, d)
                except Exception as exc:
                    status, message = "failed", f"{type(exc).__name__}: {exc}"
                    break
                if cb is not None:
                    if cb_state[ST_STATUS]:
                        status, message = "failed", f"controller raised {cb.status_message()}"
                        break
                    u_now = cb_u
                    if self.sample_due:
                        out = self.last = cb.last_output()
                        err, ranks = cb_err, out.ranks
                    else:
                        out, err = self.last, cb_err_between
                else:
                    u_now = self.u_hold
                    out = self.last
                    if self.sample_due:
                        err, ranks = out.error, out.ranks
                    else:
                        err = self.last_error
                if advance_state is not None:  # integral states (control.laws.baselines.state)
                    advance_state(out, dt)
                t = k * dt  # the stage-1 evaluation was at the step start
                t_arr[k] = t
                u_arr[k] = u_now  # the stage-1 command (callback) or the held one
                if cb is not None:  # the same numbers, computed by the compiled stage
                    ee_pos[k], ee_ori[k], emax = summary.tolist()
                else:
                    if ee_i is not None:
                        e = err[ee0 : ee0 + 6].tolist()
                        ee_pos[k] = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
                        ee_ori[k] = math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
                    elif eep_i is not None:
                        e = err[eep0 : eep0 + 3].tolist()
                        ee_pos[k] = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
                    emax = float(np.abs(err).max())
                rk = ranks.tobytes()
                if prev_ranks is not None and rk != prev_ranks:
                    switches += 1
                prev_ranks = rk
                k_done = k + 1
                if k % rec_every == 0:
                    sample(k, err, out, ranks)
                # divergence checks at the step end (a sum is non-finite iff an entry is)
                if not math.isfinite(float(qpos_v.sum()) + float(qvel_v.sum())):
                    status, message = "diverged", f"non-finite state at t={t + dt:.4f} s"
                elif int(warn.sum()) > n_warn0:
                    kinds = [mujoco.mjtWarning(i).name for i, w in enumerate(d.warning)
                             if w.number > 0]
                    status, message = ("diverged",
                                       f"MuJoCo warning {kinds} in the step from t={t:.4f} s")
                elif not emax <= max_error:  # also NaN
                    status, message = ("diverged", f"task error {emax:.6g} > "
                                       f"sim.max_error={max_error} at t={t:.4f} s")
                elif ee_ori[k] > max_ori:  # NaN (no orientation task): no bound
                    status, message = ("diverged", f"ee orientation error {ee_ori[k]:.6g} > "
                                       f"sim.max_ori_error={max_ori} at t={t:.4f} s")
                if status != "ok":
                    break
                progress()
        wall = time.perf_counter() - wall0
        if cb is not None:
            self.stage_calls += cb.calls
            exp.controller.n_evaluations += cb.evaluations
        if status == "failed" and self.error is not None:
            message = f"controller raised {type(self.error).__name__}: {self.error}"
        ts = (TimeSeries.from_columns(cols) if chunked and k_start == n_steps and colrec.n
              else TimeSeries(rows))
        metrics = compute_metrics(
            t_arr[:k_done], ee_pos[:k_done], ee_ori[:k_done], u_arr[:k_done], thr, mot,
            plant.ctrl_limits(), dt, c.scenario.transient, status,
        )
        metrics.update(
            controller=c.controller.name,
            status=status,
            message=message,
            sim_time=float(k_done * dt),
            wall_time=float(wall),
            rtf=_rtf(k_done * dt, wall, first_step[0], wall0 + wall),
            first_step_s=(float(first_step[0][0] - wall0) if first_step[0] is not None
                          else float("nan")),
            n_steps=int(k_done),
            callback_calls=int(self.stage_calls),
            callback="compiled" if self.compiled else "python",
            controller_evaluations=int(exp.controller.n_evaluations),
            active_set_switches=int(switches),
            active_set_switch_rate=float(switches / max(k_done * dt, dt)),
            final_ranks=[int(r) for r in ranks],
        )
        if k_done:
            metrics["initial_pos_cm"] = float(ee_pos[0] * 100)
        _saturation_metrics(metrics, t_arr[:k_done], u_arr[:k_done], ee_pos[:k_done], plant)
        metrics["joints_at_limit"] = joints_at_limit(plant, d)  # at the run's end
        if diag is not None:
            metrics.update(diag.metrics())
        ctrl_period = dt * exp.hold
        metrics.update(unmodelled.metrics())
        metrics["warnings"] = (run_warnings(metrics, c.warnings, ctrl_period)
                               + unmodelled.warnings() if c.warnings.enabled else [])
        # fallbacks are warnings even with warnings.enabled=false (vmsctl.fallbacks)
        metrics["warnings"] += fallbacks.since(getattr(exp, "fallback_mark", 0))
        status, message = self._health(metrics, limits, k_done, status, message)
        fr = (frames.arrays(k_done, ee_pos, ee_ori, u_arr, status) if frames is not None
              else None)
        return RunResult(status, message, metrics, ts, fr)

    def _health(self, metrics: dict, limits: JointLimitWatch, k_done: int, status: str,
                message: str) -> tuple[str, str]:
        """The run's status ``lost`` and its joint-limit and tracking warnings
        (:mod:`vmsctl.sim.health`), written into ``metrics``; returns the status and message."""
        c = self.cfg
        fractions = limits.fractions(k_done)
        metrics["joint_limit_fraction"] = max(fractions.values(), default=float("nan"))
        reach = arm_reach(self.m, self.exp.plant.ee_site)
        metrics["arm_reach_m"] = reach
        if c.warnings.enabled and status == "ok":
            metrics["warnings"] += joint_limit_warnings(fractions, c.warnings)
            metrics["warnings"] += tracking_warnings(metrics, reach, c.warnings)
        lost = lost_message(metrics) if status == "ok" else None
        if lost is not None:
            status, message = "lost", lost
            metrics.update(status=status, message=message)
        return status, message

    def _run_chunked(self, cb, n_steps, rec_every, bounds, t_arr, sample, progress,
                     keep, back) -> int:
        """Step with ``mj_step(m, d, nstep)`` from one recorded step to the next (chunks end at
        k = 0, rec_every, 2 rec_every, ... and n_steps - 1), the compiled stage writing each
        step's records (:meth:`CompiledCallback.bind_run`), Python the row and diagnostics at
        each chunk's end, as the per-step loop does at those steps. Gives the steps done:
        n_steps, or, when anything could stop the run inside a chunk (the stage's stop, a
        failed stage, an exception, the end checks of its last step), the step of the last
        snapshot (one every :data:`SNAPSHOT_STEPS` steps at a chunk's start: MjData, the
        callback's state and the loop's own, ``keep()``): all is put back there (``back``)
        and the per-step loop replays from there, so that status, message, the step it stops
        at and every record are the same."""
        m, d = self.m, self.d
        dt = m.opt.timestep
        hold = self.exp.hold
        snap, snap_k, saved = mujoco.MjData(m), 0, None
        warn, qpos, qvel = d.warning.number, d.qpos, d.qvel
        n_warn0 = int(warn.sum())
        emax, st = cb.arrays["run_emax"], cb.state
        max_error, max_ori, ee_ori = bounds  # ee_ori: the stage's per-step records
        err_due, err_between = cb.last_task_error, cb.last_error
        nper = int(st[KC.CB_NPER])
        k0 = 0
        while k0 < n_steps:
            k1 = min(n_steps - 1, (k0 + rec_every - 1) // rec_every * rec_every)
            if k0 == 0 or k0 - snap_k >= SNAPSHOT_STEPS:
                mujoco.mj_copyData(snap, m, d)
                cb.snapshot()
                snap_k, saved = k0, keep()
            try:
                mujoco.mj_step(m, d, k1 - k0 + 1)
            except Exception:
                break
            if (st[KC.CB_STOP] or st[KC.CB_STATUS]
                    or not math.isfinite(float(qpos.sum()) + float(qvel.sum()))
                    or int(warn.sum()) > n_warn0 or not emax[k1] <= max_error
                    or np.any(ee_ori[k0:k1 + 1] > max_ori)):  # the stage checks no orientation
                break
            if st[KC.CB_K] != k1 + 1 or st[KC.CB_STAGE] != nper:
                raise RuntimeError(f"chunked loop: {st[KC.CB_K]} steps, "
                                   f"{st[KC.CB_STAGE]} stages in the last, expected "
                                   f"{k1 + 1} and {nper}")
            if k1 % rec_every == 0:
                sample(k1, err_due if k1 % hold == 0 else err_between, cb.last_output())
            progress()
            k0 = k1 + 1
        else:
            snap_k = n_steps
        if snap_k < n_steps:
            mujoco.mj_copyData(d, m, snap)
            cb.restore()
            back(saved)
        t_arr[:snap_k] = np.arange(snap_k) * dt  # k dt, as the per-step loop writes it
        return snap_k

    def vector_columns(self) -> dict[str, list[str]]:
        """Column names of the recorded vectors: s per task row (``s_<task>[_<k>]``), tau per
        MuJoCo dof (``tau_<joint>[_<k>]``), a saturation flag per actuator (``sat_<name>``)."""
        if getattr(self, "_cols", None) is None:
            m = self.m
            s_cols = []
            for tk in self.exp.stack.tasks:
                s_cols += ([f"s_{tk.name}"] if tk.dim == 1 else
                           [f"s_{tk.name}_{k}" for k in range(tk.dim)])
            tau_cols = []
            for j in range(m.njnt):
                n = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"
                nd = {0: 6, 1: 3}.get(int(m.jnt_type[j]), 1)  # free, ball, else 1
                tau_cols += [f"tau_{n}"] if nd == 1 else [f"tau_{n}_{k}" for k in range(nd)]
            sat_cols = [f"sat_{mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or a}"
                        for a in range(m.nu)]
            self._cols = {"s": s_cols, "tau": tau_cols, "sat": sat_cols}
        return self._cols

    def _row(self, t, err, out, ranks, offs, rec_tasks, joint_idx, thr, mot, u) -> dict:
        row = {"t": t}
        for key, i, pose in rec_tasks:
            e = err[offs[i]:offs[i] + (6 if pose else 3)].tolist()
            row[f"{key}_pos_err"] = math.hypot(e[0], e[1], e[2])
            if pose:
                row[f"{key}_ori_err"] = math.hypot(e[3], e[4], e[5])
        el, rl = err.tolist(), ranks.tolist()
        act = [abs(el[offs[i]]) for i in joint_idx if rl[i] > 0]
        ina = [abs(el[offs[i]]) for i in joint_idx if rl[i] == 0]
        row["joint_active_err_l1"] = float(sum(act))
        row["joint_inactive_err_l1"] = float(sum(ina))
        row["n_active_joint_tasks"] = len(act)
        row["rank_total"] = int(sum(rl))
        names = self.exp.plant.names
        if out is not None:
            s_vec, tau = out.s.tolist(), out.tau.tolist()
            alloc = out.allocation
            sat = alloc.saturated.tolist()
            row["s_norm"] = math.hypot(*s_vec)
            row["tau_norm"] = math.hypot(*tau)
            row["residual_norm"] = math.hypot(*alloc.residual.tolist())
            row["n_saturated"] = int(sum(sat))
            cols = self.vector_columns()
            row.update(zip(cols["s"], s_vec, strict=True))
            row.update(zip(cols["tau"], tau, strict=True))
            row.update(zip(cols["sat"], map(bool, sat), strict=True))
        ul = u.tolist()
        row["thrust_l1"] = float(sum(abs(ul[a]) for a in thr))
        row["torque_l1"] = float(sum(abs(ul[a]) for a in mot))
        for a, n in zip(thr, names["thrusters"], strict=True):
            row[f"u_{n}"] = ul[a]
        for a, n in zip(mot, names["motors"], strict=True):
            row[f"u_{n}"] = ul[a]
        for i, r in enumerate(rl):
            row[f"rank_{i}"] = int(r)
        return row


def _rtf(sim_time: float, wall: float, first, end: float) -> float:
    """Simulated s per wall s after the first step (``first``: its end, (perf_counter, sim
    time)), so that a compile or cache load at the first evaluation is not counted; the whole
    run's ratio where there is no later step."""
    if first is not None and sim_time > first[1] and end > first[0]:
        return float((sim_time - first[1]) / (end - first[0]))
    return float(sim_time / wall) if wall > 0 else float("nan")
