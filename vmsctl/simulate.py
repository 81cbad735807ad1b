"""The closed loop: one experiment from a configuration to metrics and a time series.

``sim.control=callback`` (default): the controller runs in MuJoCo's control callback, so it is
evaluated at every RK4 stage, like the paper's continuous controller under ode4.
``sim.control=sampled``: a zero-order hold at ``sim.control_rate`` Hz, evaluated at the first
stage of a sampling step (which sees exactly the state at the sampling instant).

In both modes the callback also applies the disturbance f (plant side) at every stage, so a
body-fixed f follows the base through the stages. With ``sim.compiled=true`` (default) the
callback is compiled code wherever the fused kernel covers the configuration
(:mod:`vmsctl._callback`: no Python per stage); otherwise, and with ``sim.compiled=false``, it
is the Python method :meth:`_ClosedLoop.__call__`. Both compute the same thing; metrics.json
records which ran (``callback``). The callback is process-global: it is
installed for one run and always removed (also on error); it never calls ``mj_forward`` or
``mj_step``. The recorder samples at step starts (= previous step ends) from the stage-1
evaluation, every step for the metrics and every ``sim.record_every`` steps for the saved
time series.
With ``sim.video_fps > 0`` a :class:`vmsctl.recording.FrameRecorder` also copies ``qpos`` at
the step starts nearest to the frame times (for ``benchmarks.render`` / ``benchmarks.replay``).

Divergence (NaN/Inf, a MuJoCo warning, a task error above ``sim.max_error``) stops the run
with status ``diverged`` and keeps what was recorded; an exception in the controller stops it
with status ``failed``.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from . import kernels as K
from ._callback import CompiledCallback
from .allocation import Allocator
from .config import ExperimentConf
from .controller import ControlOutput, Gains, ModelError
from .diagnostics import boundary_layer_bandwidth, run_warnings, task_margins
from .disturbances import make_disturbance
from .errors import ConfigError
from .kernels import callback as KC
from .laws import CSMALaw, make_law
from .plant import Plant
from .recording import FrameRecorder
from .scenario import ScenarioSpec, build_stack
from .tasks import JointTask
from .timeseries import TimeSeries
from .uncertainty import SensedController, perturb_damping, perturb_model
from .validate import validate

__all__ = ["RunResult", "Experiment", "run_experiment", "control_callback", "resolve_mjcf",
           "to_conf"]

PROJECT_ROOT = Path(__file__).resolve().parent.parent
#: MuJoCo's control-callback calls per mj_step by integrator (mj_step: one mj_forward, RK4
#: three more stages); the chunked loop runs for these (False: the per-step loop always)
_STAGES_PER_STEP = {"RK4": 4, "Euler": 1, "implicit": 1, "implicitfast": 1}
CHUNKED = True
#: steps between the chunked loop's snapshots (the most a diverging run replays step by step)
SNAPSHOT_STEPS = 100


# ---------------------------------------------------------------------------- config helpers
def to_conf(cfg) -> ExperimentConf:
    """An :class:`ExperimentConf` from a dataclass, dict or DictConfig (types checked)."""
    if isinstance(cfg, ExperimentConf):
        return cfg
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    try:
        merged = OmegaConf.merge(OmegaConf.structured(ExperimentConf), cfg)
        return OmegaConf.to_object(merged)
    except OmegaConfBaseException as exc:
        from omegaconf.errors import ConfigAttributeError, ConfigKeyError

        key = str(getattr(exc, "full_key", None) or "config")
        msg = str(exc).splitlines()[0]
        if isinstance(exc, (ConfigKeyError, ConfigAttributeError)):
            raise ConfigError(key, None, "a key of vmsctl.config.ExperimentConf",
                              f"{key} is not a config key ({msg})") from None
        raise ConfigError(key, getattr(exc, "value", None),
                          f"the type in vmsctl.config.ExperimentConf ({msg})") from None


def resolve_mjcf(path: str) -> str:
    """An MJCF path: as given if it exists (absolute or relative to the cwd), else relative to
    the project root; raise ConfigError naming ``plant.mjcf`` if neither exists."""
    p = Path(path).expanduser()
    if p.is_file():
        return str(p)
    q = PROJECT_ROOT / path
    if not p.is_absolute() and q.is_file():
        return str(q)
    raise ConfigError("plant.mjcf", path, "an existing MJCF file (absolute, or relative to the "
                      f"working directory or to {PROJECT_ROOT})")


@contextmanager
def control_callback(fn):
    """Install ``fn`` as MuJoCo's (process-global) control callback for a ``with`` block."""
    prev = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(fn)
    try:
        yield
    finally:
        mujoco.set_mjcb_control(prev)


def _nonzero(value) -> bool:
    return bool(np.any(np.asarray(value, dtype=float) != 0))


# ---------------------------------------------------------------------------- results
@dataclass
class RunResult:
    """What a run gives: status, message, metrics, the recorded rows (``series``; as a
    DataFrame: :attr:`timeseries`) and, with ``sim.video_fps > 0``, the frames."""

    status: str  # ok | diverged | failed
    message: str
    metrics: dict
    series: TimeSeries = field(repr=False)  # the recorded rows (vmsctl.timeseries)
    frames: dict | None = field(default=None, repr=False)  # sim.video_fps > 0 (vmsctl.recording)

    @property
    def timeseries(self):
        """The recorded time series as a ``pandas.DataFrame`` (built on first access)."""
        return self.series.frame


# ---------------------------------------------------------------------------- experiment
class Experiment:
    """Plant, task stack, controller and disturbance of one configuration, ready to run."""

    def __init__(self, cfg):
        self.cfg = c = to_conf(cfg)
        validate(c)
        self.plant = Plant.load(resolve_mjcf(c.plant.mjcf), c.plant.ee_site, c.plant.base_site,
                                c.plant.keyframe)
        m = self.model = self.plant.model
        m.opt.timestep = c.sim.timestep
        integ = {"RK4": mujoco.mjtIntegrator.mjINT_RK4, "Euler": mujoco.mjtIntegrator.mjINT_EULER,
                 "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
                 "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST}
        m.opt.integrator = integ[c.sim.integrator]
        if not c.plant.quadratic_drag:
            m.opt.density = 0.0
        if not c.plant.linear_damping:
            m.opt.viscosity = 0.0
        if not c.plant.actuator_limits:
            m.actuator_ctrllimited[:] = 0
            m.actuator_forcelimited[:] = 0
        # a diverging run must stop and be reported, not be silently reset to qpos0 by MuJoCo
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        self.data = self.plant.make_data()
        sc = c.scenario
        self.spec = ScenarioSpec(sc.duration, sc.transient, list(sc.offset),
                                 list(sc.ee_amplitude), sc.ee_period, list(sc.tasks),
                                 sc.allow_underdetermined)
        self.stack = build_stack(self.plant, self.data, self.spec)
        cc = c.controller
        law = make_law(cc.name, eps=cc.eps, use_vr=cc.use_vr)
        if hasattr(law, "configure"):  # the baselines' own keys (vmsctl.baselines)
            law.configure(cc)
        lo, hi = self.plant.ctrl_limits()
        from .baselines.controller import controller_class_for  # OSC, TPIK, GSTA

        # the controller's model: the plant's, or a randomly perturbed copy (vmsctl.uncertainty)
        me = c.model_error
        ctl_plant, perturbation, rng = self.plant, None, None
        if me.kind == "random":
            ctl_model, perturbation, rng = perturb_model(m, me.spread, me.seed, me.length_scale,
                                                        me.static_spread)
            ctl_plant = dataclasses.replace(self.plant, model=ctl_model)
        self.perturbation = perturbation
        controller_class = controller_class_for(law)
        self.controller = controller_class(
            ctl_plant, self.stack, law,
            Gains(kp=cc.kp, kd=cc.kd, ks=cc.ks, eps=cc.eps, sv_tol=cc.sv_tol,
                  rank_rule=cc.rank_rule, rank_band=cc.rank_band),
            ModelError(me.inertia_scale, me.coriolis_scale),
            Allocator(lo, hi, cc.allocation), deriv_step=cc.deriv_step, backend=cc.backend,
            derivatives=cc.derivatives,
        )
        if rng is not None:
            perturb_damping(self.controller.view.damping, me.spread, rng, perturbation)
        if hasattr(law, "bind"):
            law.bind(self.stack.dims)
        dc = c.disturbance
        self.disturbance = make_disturbance(
            self.plant, dc.kind, value=dc.value, t_start=dc.t_start, frequency=dc.frequency,
            bandwidth=dc.bandwidth, seed=dc.seed, current=list(dc.current),
            peak_period=dc.peak_period, gamma=dc.gamma, current_std=dc.current_std,
            current_period=dc.current_period,
        )
        self.disturbance.setup(m)
        # what the closed loop evaluates: the controller itself, or the controller on what it
        # knows and sees (a perturbed model, noisy / delayed sensing)
        sn = c.sensing
        self.sensed = None
        if me.kind == "random" or sn.delay or _nonzero(sn.q_std) or _nonzero(sn.zeta_std):
            self.sensed = SensedController(
                self.controller, ctl_plant.model, m, self.stack,
                int(round(c.scenario.duration / c.sim.timestep)), sn.q_std, sn.zeta_std,
                sn.delay, sn.seed)
        self.control = self.sensed if self.sensed is not None else self.controller
        # steps per control sample (validated to be whole); 1 in callback mode
        self.hold = 1
        if c.sim.control == "sampled":
            self.hold = int(round(1.0 / (c.sim.control_rate * c.sim.timestep)))

    # ------------------------------------------------------------------ running
    def run(self) -> RunResult:
        return _ClosedLoop(self).run()


class _ClosedLoop:
    """The stepping loop, the callback and the recorder of one run."""

    def __init__(self, exp: Experiment):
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
        rec_tasks = _recorded_site_tasks(names)
        diag = _Diagnostics(exp) if c.warnings.enabled else None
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
        # the compiled callback evaluates the controller on the plant's own MjData: not with a
        # perturbed model or sensing (exp.sensed), which run the Python callback
        cb = (CompiledCallback.build(exp.controller, exp.disturbance, d,
                                     sampled=not self.callback_mode)
              if c.sim.compiled and exp.sensed is None else None)
        sensed = exp.sensed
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
        # stage-1 output (held over the RK4 stages; vmsctl.baselines.state)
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
            if diag is not None:
                diag.sample(k * dt, d, out)

        def progress():
            nonlocal next_progress
            if d.time >= next_progress and not c.quiet:
                wall = time.perf_counter() - wall0
                eta = wall / d.time * (c.scenario.duration - d.time)
                print(f"[{c.controller.name}] t={d.time:5.1f}/{c.scenario.duration:g} s  "
                      f"wall {wall:6.1f} s  ETA {eta:6.1f} s", file=sys.stderr, flush=True)
                next_progress += c.sim.progress_every

        def keep():  # what the chunked loop's replay puts back (_run_chunked)
            return (colrec.n, diag.saved() if diag is not None else None, next_progress)

        def back(saved):
            nonlocal next_progress
            colrec.n, dsaved, next_progress = saved
            if diag is not None:
                diag.restore(dsaved)

        k_start = 0
        if chunked:
            colrec = _RowColumns(self, cb.fp, (n_steps - 1) // rec_every + 1)
            last_buf = cb.arrays["last_out"]

            def sample_chunk(k, err, out):  # sample() with the row as arrays (_RowColumns)
                colrec.add(k, err, last_buf, out.ranks)
                if diag is not None:
                    diag.sample(k * dt, d, out)

        with installed:
            if chunked:
                k_start = k_done = self._run_chunked(cb, n_steps, rec_every, max_error, t_arr,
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
                if advance_state is not None:  # integral states (vmsctl.baselines.state)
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
            rtf=float(k_done * dt / wall) if wall > 0 else float("nan"),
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
        if diag is not None:
            metrics.update(diag.metrics())
        ctrl_period = dt * exp.hold
        metrics["warnings"] = (run_warnings(metrics, c.warnings, ctrl_period)
                               if c.warnings.enabled else [])
        fr = (frames.arrays(k_done, ee_pos, ee_ori, u_arr, status) if frames is not None
              else None)
        return RunResult(status, message, metrics, ts, fr)

    def _run_chunked(self, cb, n_steps, rec_every, max_error, t_arr, sample, progress,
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
                    or int(warn.sum()) > n_warn0 or not emax[k1] <= max_error):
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

    def _vector_columns(self) -> dict[str, list[str]]:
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
            cols = self._vector_columns()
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


class _RowColumns:
    """The chunked loop's time series: at each recorded step the arrays :meth:`_ClosedLoop._row`
    reads (x~, the ranks, s, tau, the residual and the saturation flags of the stage-1 output
    buffer; u is the loop's) copied into preallocated rows, and at the end the same columns
    computed column by column with the same operations on the same values (``math.hypot``
    and Python's ``sum`` per row), so that the series is the rows' byte for byte
    (tests/test_chunked_loop.py)."""

    _PARTS = ("s", "tau", "residual", "saturated")

    def __init__(self, loop: _ClosedLoop, fp, n_rows: int):
        self.loop = loop
        sl, o = {}, 0
        for name in self._PARTS:
            n = fp.layout[name][1]
            sl[name] = slice(o, o + n)
            o += n
        self.parts = sl
        self.idx = np.concatenate([np.arange(fp.layout[p][0], fp.layout[p][0] + fp.layout[p][1])
                                   for p in self._PARTS])
        self.k = np.zeros(n_rows, dtype=np.int64)
        self.err = np.zeros((n_rows, fp.m))
        self.ranks = np.zeros((n_rows, len(fp.dims)), dtype=np.int64)
        self.out = np.zeros((n_rows, o))
        self.n = 0

    def add(self, k: int, err: np.ndarray, out_buf: np.ndarray, ranks: np.ndarray) -> None:
        j = self.n
        self.k[j] = k
        self.err[j] = err
        self.ranks[j] = ranks
        np.take(out_buf, self.idx, out=self.out[j])
        self.n = j + 1

    def columns(self, dt, u_arr, offs, rec_tasks, joint_idx, thr, mot) -> dict[str, list]:
        """name -> values, in the key order of :meth:`_ClosedLoop._row`."""
        n = self.n
        ks, err, rk, out = self.k[:n], self.err[:n], self.ranks[:n], self.out[:n]
        u = u_arr[ks]
        cols: dict[str, list] = {"t": [k * dt for k in ks.tolist()]}
        for key, i, pose in rec_tasks:
            e = [err[:, offs[i] + a].tolist() for a in range(6 if pose else 3)]
            cols[f"{key}_pos_err"] = list(map(math.hypot, e[0], e[1], e[2]))
            if pose:
                cols[f"{key}_ori_err"] = list(map(math.hypot, e[3], e[4], e[5]))
        # the sums as _row's: Python's sum over the same lists (its rounding is Python's own)
        ej = np.abs(err[:, [offs[i] for i in joint_idx]]).tolist()
        rj = rk[:, joint_idx].tolist()
        pairs = [list(zip(ea, ra, strict=True)) for ea, ra in zip(ej, rj, strict=True)]
        cols["joint_active_err_l1"] = [float(sum([a for a, r in pr if r > 0])) for pr in pairs]
        cols["joint_inactive_err_l1"] = [float(sum([a for a, r in pr if r == 0])) for pr in pairs]
        cols["n_active_joint_tasks"] = [sum(r > 0 for r in ra) for ra in rj]
        cols["rank_total"] = rk.sum(axis=1).tolist()
        p = self.parts
        s, tau, res = out[:, p["s"]], out[:, p["tau"]], out[:, p["residual"]]
        sat = out[:, p["saturated"]] != 0.0
        cols["s_norm"] = [math.hypot(*r) for r in s.tolist()]
        cols["tau_norm"] = [math.hypot(*r) for r in tau.tolist()]
        cols["residual_norm"] = [math.hypot(*r) for r in res.tolist()]
        cols["n_saturated"] = sat.sum(axis=1).tolist()
        vc = self.loop._vector_columns()
        for names, arr in ((vc["s"], s), (vc["tau"], tau), (vc["sat"], sat)):
            for j, name in enumerate(names):
                cols[name] = arr[:, j].tolist()
        for key, idx in (("thrust_l1", thr), ("torque_l1", mot)):
            cols[key] = [float(sum(r)) for r in np.abs(u[:, list(idx)]).tolist()]
        pn = self.loop.exp.plant.names
        for a, name in [*zip(thr, pn["thrusters"], strict=True),
                        *zip(mot, pn["motors"], strict=True)]:
            cols[f"u_{name}"] = u[:, a].tolist()
        for i in range(rk.shape[1]):
            cols[f"rank_{i}"] = rk[:, i].tolist()
        return cols


class _Diagnostics:
    """The sliding-condition margin (at the recorder's sample points) and the boundary-layer
    bandwidth (at the first sample) of :mod:`vmsctl.diagnostics`, for laws with a sliding
    term (K'_s != 0 in a law that uses it: a K'_s given to a law without one, e.g. OSC, TPIK or
    the super-twisting laws, means nothing there); nothing for the others, so their per-step
    cost is unchanged."""

    def __init__(self, exp: Experiment):
        self.exp = exp
        ctl = exp.controller
        self.active = bool(np.any(ctl.Ks)) and getattr(ctl.law, "uses_ks", True)
        self.names = exp.stack.names
        self.margin = np.full(len(self.names), np.inf)
        self.margin_t = np.full(len(self.names), np.nan)
        self.bandwidth = None
        self.ks = np.diag(ctl.Ks).copy()
        self.starts = np.cumsum([0, *exp.stack.dims[:-1]]).astype(np.intp)
        self.qfrc = np.zeros(exp.model.nv)
        self.nv, self.m = exp.model.nv, exp.stack.m
        self._jb = self._jb_buf = None  # Jbar^+ of the last sample and the buffer it views
        if self.active and isinstance(ctl.law, CSMALaw) and K.HAVE_NUMBA \
                and ctl._fast_path() is not None:
            self._preload_decomposition(len(exp.stack.dims))

    def _preload_decomposition(self, n: int) -> None:
        """The bandwidth's decomposition on the fused path runs numba's decomposition kernel
        (``vmsctl.hierarchy._decompose_compiled``): load it from numba's cache the light way
        (:mod:`vmsctl._numba_cache`; same code, ~0.3 s less than numba's own first-call load).
        Arguments of the types that call passes; a miss leaves the first call to numba."""
        from ._numba_cache import load_cached_overload

        ints = np.zeros(n, dtype=np.int64)
        load_cached_overload(K.decompose_kernel, (np.zeros((self.m, self.nv)), ints,
                                                  np.zeros((self.nv, self.nv)), 0.0, ints,
                                                  True))

    def _jbar_pinv(self, out: ControlOutput) -> np.ndarray:
        """Jbar^+ of the evaluation ``out``: a view of the fused kernel's output where it has
        one (no new decomposition: ~600 us saved per sample), else its decomposition's."""
        try:
            return out._fp.view(out._out, "Jbar_pinv", (self.nv, self.m))
        except (AttributeError, KeyError):
            return out.decomposition.Jbar_pinv

    def sample(self, t: float, d: mujoco.MjData, out: ControlOutput | None) -> None:
        if not self.active or out is None:
            return
        exp, ctl = self.exp, self.exp.controller
        if self.bandwidth is None and isinstance(exp.controller.law, CSMALaw):
            self.bandwidth = boundary_layer_bandwidth(out.decomposition, ctl.Kd, ctl.Ks,
                                                      ctl.law.eps)
        f = exp.disturbance.paper_force(t)
        if f is None:
            self.qfrc[:] = 0.0
        else:
            exp.plant.paper_to_qfrc(d, f, out=self.qfrc)
        buf = getattr(out, "_out", None)  # the same fixed buffer at every sample: one view
        if buf is None or buf is not self._jb_buf:
            self._jb, self._jb_buf = self._jbar_pinv(out), buf
        mg = task_margins(self._jb, self.ks, self.starts, self.qfrc)
        lower = mg < self.margin
        if lower.any():
            self.margin[lower] = mg[lower]
            self.margin_t[lower] = t

    def saved(self):
        """What :meth:`sample` changes (for a replay: vmsctl.simulate._ClosedLoop)."""
        return self.margin.copy(), self.margin_t.copy(), self.bandwidth

    def restore(self, saved) -> None:
        self.margin[:], self.margin_t[:], self.bandwidth = saved

    def metrics(self) -> dict:
        """``sliding_margin_<task>`` (min over the samples) and ``sliding_margin_<task>_t``
        (when), ``bandwidth_<task>`` (CSMA, at the start)."""
        out: dict = {}
        if not self.active or not np.all(np.isfinite(self.margin)):
            return out
        for i, n in enumerate(self.names):
            out[f"sliding_margin_{n}"] = float(self.margin[i])
            out[f"sliding_margin_{n}_t"] = float(self.margin_t[i])
        if self.bandwidth is not None:
            for n, b in zip(self.names, self.bandwidth, strict=True):
                out[f"bandwidth_{n}"] = float(b)
        return out


def _recorded_site_tasks(names: list[str]) -> list[tuple[str, int, bool]]:
    """``(prefix, task index, is_pose)`` of the end-effector and base tasks the recorder writes
    as ``<prefix>_pos_err`` (and ``<prefix>_ori_err`` for a pose task): ``ee_pose`` or
    ``ee_position``, ``base_pose`` or ``base_position`` (the first of each in the stack)."""
    out = []
    for prefix in ("ee", "base"):
        for kind, pose in ((f"{prefix}_pose", True), (f"{prefix}_position", False)):
            if kind in names:
                out.append((prefix, names.index(kind), pose))
                break
    return out


def _decay_rate(t: np.ndarray, e: np.ndarray) -> float:
    """Minus the least-squares slope of ln e over (t, e) (positive samples only), 1/s; NaN
    with fewer than two such samples or any non-finite one."""
    ok = e > 0
    if np.sum(ok) < 2 or not np.all(np.isfinite(e)):
        return float("nan")
    tt, y = t[ok], np.log(e[ok])
    tc = tt - tt.mean()
    den = float(tc @ tc)
    return float(-(tc @ (y - y.mean())) / den) if den > 0 else float("nan")


def compute_metrics(t, ee_pos, ee_ori, u, thr, mot, limits, dt, transient, status) -> dict:
    """Table 2's metrics after the transient and the input figures of Section 6.

    Position: two-norm of the end-effector position error, mean / max (cm), std (mm);
    orientation: two-norm of the error quaternion's vector part, mean / max / std.
    Energy proxy sum_k u[k]^2 dt over the whole run, thrusters and joints separately.
    Chattering index: mean |u[k+1] - u[k]| / dt (N/s, N m/s) per actuator group; total
    variation sum_k sum_a |u_a[k+1] - u_a[k]| per group.
    ``pos_rate`` (1/s): minus the least-squares slope of ln |e_pos(t)| over the steady state,
    the rate at which the ee position error decays there (negative: it grows). On the sliding
    surface s = 0 of (14) the task error obeys x~_dot = -K_p x~, so SMC's rate is about K'_p;
    unlike the error's level (mean, median) it does not depend on the size of an earlier
    round-off-sensitive excursion (benchmarks/baselines/README.md), so the gate can hold SMC
    to it.
    """
    ss = t >= transient - 1e-12
    nan = float("nan")
    out: dict = {}
    if np.any(ss) and np.all(np.isfinite(ee_pos[ss])):
        p, o = ee_pos[ss], ee_ori[ss]
        out.update(pos_mean_cm=float(p.mean() * 100), pos_max_cm=float(p.max() * 100),
                   pos_std_mm=float(p.std() * 1000), ori_mean=float(o.mean()),
                   ori_max=float(o.max()), ori_std=float(o.std()))
    else:
        out.update(pos_mean_cm=nan, pos_max_cm=nan, pos_std_mm=nan, ori_mean=nan,
                   ori_max=nan, ori_std=nan)
    out["pos_rate"] = _decay_rate(t[ss], ee_pos[ss])
    out["steady_state_samples"] = int(np.sum(ss))
    ok = np.all(np.isfinite(u), axis=1)
    uu = u[ok]
    lo, hi = limits
    for key, idx in (("thrusters", thr), ("joints", mot)):
        x = uu[:, idx] if len(uu) else np.zeros((0, len(idx)))
        out[f"energy_{key}"] = float(np.sum(x**2) * dt)
        out[f"peak_{key}"] = float(np.max(np.abs(x))) if len(x) else nan
        out[f"chattering_{key}"] = (float(np.mean(np.abs(np.diff(x, axis=0))) / dt)
                                    if len(x) > 1 else nan)
        # input total variation sum_k sum_a |u_a[k+1] - u_a[k]| (N, N m), the baselines' metric
        out[f"total_variation_{key}"] = (float(np.sum(np.abs(np.diff(x, axis=0))))
                                         if len(x) > 1 else nan)
        if len(x):
            at = (x >= hi[idx] - 1e-9) | (x <= lo[idx] + 1e-9)
            out[f"saturated_fraction_{key}"] = float(np.mean(at))
        else:
            out[f"saturated_fraction_{key}"] = nan
    return out


def run_experiment(cfg) -> RunResult:
    """Build and run one experiment (config: ExperimentConf, dict or DictConfig)."""
    return Experiment(cfg).run()
