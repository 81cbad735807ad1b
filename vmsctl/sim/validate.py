"""Validation of an experiment configuration before any simulation (fail fast, one clear line).

Each check raises :class:`~vmsctl.errors.ConfigError` naming the key, the value and what is
accepted. Checks that need the model (MJCF file and parts, task-stack dimension, Assumption 4,
disturbance vector length, per-task gain count) run when the experiment is built, still before
the first step: :class:`~vmsctl.errors.PlantError`, :class:`~vmsctl.errors.TaskStackError`,
:class:`~vmsctl.errors.ConfigError`.
"""

from __future__ import annotations

import math

import numpy as np

from vmsctl.config import ExperimentConf
from vmsctl.control.laws import LAWS
from vmsctl.errors import ConfigError
from vmsctl.plants.allocation import ALLOCATORS
from vmsctl.sim.scenario import TASK_KINDS

__all__ = ["validate", "INTEGRATORS", "CONTROL_MODES"]

INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")
CONTROL_MODES = ("callback", "sampled")
BACKENDS = ("numba", "numpy")
DERIVATIVES = ("analytic", "fd")  # = vmsctl.control.controller.DERIVATIVES
MODEL_ERROR_KINDS = ("scale", "random")


def _finite_positive(key: str, value, allow_zero: bool = False) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    ok = ok and (value >= 0 if allow_zero else value > 0)
    if not ok:
        raise ConfigError(key, value, "a finite number " + (">= 0" if allow_zero else "> 0"))


def _gain(key: str, value, allow_zero: bool = False) -> None:
    """A gain: a scalar, or a list with one scalar or vector entry per task."""
    what = ("a finite number " + (">= 0" if allow_zero else "> 0")
            + " or a list of them (one entry per task, scalar or vector)")
    try:
        arr = np.concatenate([np.atleast_1d(np.asarray(v, dtype=float)).ravel()
                              for v in (value if isinstance(value, (list, tuple)) else [value])])
    except (TypeError, ValueError):
        raise ConfigError(key, value, what) from None
    if isinstance(value, bool) or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ConfigError(key, value, what)
    if np.any(arr < 0) or (not allow_zero and np.any(arr == 0)):
        raise ConfigError(key, value, what)


def _whole(key: str, value, minimum: int = 0) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(key, value, f"a whole number >= {minimum}")


def validate(c: ExperimentConf) -> None:
    """Raise ConfigError on the first invalid value of ``c`` (see module docstring)."""
    cc = c.controller
    if cc.name not in LAWS:
        raise ConfigError("controller.name", cc.name, f"one of {sorted(LAWS)}")
    if cc.gain_sets and cc.gain_set not in cc.gain_sets:
        raise ConfigError("controller.gain_set", cc.gain_set,
                          f"one of the gain sets {sorted(cc.gain_sets)} (controller.gain_sets)")
    _gain("controller.kp", cc.kp)
    _gain("controller.kd", cc.kd)
    # (12) and (13) have no sliding term: K_s is unused there and may be 0
    _gain("controller.ks", cc.ks, allow_zero=cc.name in ("standard", "hydrodynamic")
          or not getattr(LAWS[cc.name], "uses_ks", True))
    _validate_baseline_gains(cc)
    _finite_positive("controller.eps", cc.eps)
    _finite_positive("controller.sv_tol", cc.sv_tol)
    _finite_positive("controller.deriv_step", cc.deriv_step)
    if cc.allocation not in ALLOCATORS:
        raise ConfigError("controller.allocation", cc.allocation, f"one of {list(ALLOCATORS)}")
    if cc.backend not in BACKENDS:
        raise ConfigError("controller.backend", cc.backend, f"one of {list(BACKENDS)}")
    if cc.derivatives not in DERIVATIVES:
        raise ConfigError("controller.derivatives", cc.derivatives, f"one of {list(DERIVATIVES)}")
    from vmsctl.control.hierarchy import RANK_RULES

    if cc.rank_rule not in RANK_RULES:
        raise ConfigError("controller.rank_rule", cc.rank_rule, f"one of {list(RANK_RULES)}")
    if not (isinstance(cc.rank_band, int | float) and 0 < cc.rank_band < 1):
        raise ConfigError("controller.rank_band", cc.rank_band,
                          "a relative half-width in (0, 1) of the band around sv_tol")
    me = c.model_error
    _finite_positive("model_error.inertia_scale", me.inertia_scale)
    _finite_positive("model_error.coriolis_scale", me.coriolis_scale)
    if me.kind not in MODEL_ERROR_KINDS:
        raise ConfigError("model_error.kind", me.kind, f"one of {list(MODEL_ERROR_KINDS)}")
    if not (isinstance(me.spread, int | float) and math.isfinite(me.spread)
            and 0 <= me.spread < 1):
        raise ConfigError("model_error.spread", me.spread,
                          "a relative spread in [0, 1) (0.4 = +-40 %; every factor must stay "
                          "positive)")
    _finite_positive("model_error.length_scale", me.length_scale, allow_zero=True)
    if not (isinstance(me.static_spread, int | float) and math.isfinite(me.static_spread)
            and 0 <= me.static_spread < 1):
        raise ConfigError("model_error.static_spread", me.static_spread,
                          "a relative spread in [0, 1) of weight and buoyancy")
    s = c.sim
    _finite_positive("sim.timestep", s.timestep)
    if s.integrator not in INTEGRATORS:
        raise ConfigError("sim.integrator", s.integrator, f"one of {list(INTEGRATORS)}")
    if s.control not in CONTROL_MODES:
        raise ConfigError("sim.control", s.control, f"one of {list(CONTROL_MODES)}")
    _finite_positive("sim.control_rate", s.control_rate)
    if s.control == "sampled":
        ratio = 1.0 / (s.control_rate * s.timestep)
        k = round(ratio)
        if k < 1 or abs(ratio - k) > 1e-9 * max(ratio, 1.0):
            raise ConfigError(
                "sim.control_rate", s.control_rate,
                f"a rate whose period is a whole multiple of sim.timestep={s.timestep} s "
                f"(e.g. {1.0 / s.timestep:g} Hz divided by a whole number)",
            )
    if not (isinstance(s.record_every, int) and s.record_every >= 1):
        raise ConfigError("sim.record_every", s.record_every, "a whole number >= 1 (steps)")
    _finite_positive("sim.max_error", s.max_error)
    if not (isinstance(s.max_ori_error, int | float) and 0 < s.max_ori_error <= 1):
        raise ConfigError("sim.max_ori_error", s.max_ori_error,
                          "a bound in (0, 1] of the error quaternion's |v| = sin(theta/2)")
    _finite_positive("sim.progress_every", s.progress_every, allow_zero=True)
    _finite_positive("sim.video_fps", s.video_fps, allow_zero=True)
    if s.video_fps * s.timestep > 1.0:
        raise ConfigError("sim.video_fps", s.video_fps, f"0 (off) or a frame rate of at most "
                          f"1/sim.timestep = {1.0 / s.timestep:g} frames/s")

    sc = c.scenario
    _finite_positive("scenario.duration", sc.duration)
    _finite_positive("scenario.transient", sc.transient, allow_zero=True)
    if not sc.duration > sc.transient:
        raise ConfigError("scenario.duration", sc.duration,
                          f"a duration longer than scenario.transient={sc.transient} s "
                          "(the steady state must not be empty)")
    if sc.duration < s.timestep:
        raise ConfigError("scenario.duration", sc.duration,
                          f"at least one step of sim.timestep={s.timestep} s")
    _finite_positive("scenario.ee_period", sc.ee_period)
    for key in ("offset", "ee_amplitude"):
        v = getattr(sc, key)
        a = np.asarray(v, dtype=float) if isinstance(v, (list, tuple)) else np.array([])
        if a.shape != (3,) or not np.all(np.isfinite(a)):
            raise ConfigError(f"scenario.{key}", v, "a list of 3 finite numbers (m)")
    if not sc.tasks:
        raise ConfigError("scenario.tasks", sc.tasks,
                          f"a non-empty list of task kinds from {list(TASK_KINDS)}")
    unknown = [t for t in sc.tasks if t not in TASK_KINDS]
    if unknown:
        raise ConfigError("scenario.tasks", list(sc.tasks),
                          f"task kinds from {list(TASK_KINDS)} (unknown: "
                          f"{', '.join(repr(t) for t in unknown)})")
    _whole("seed", c.seed)
    _whole("model_error.seed", me.seed)
    sn = c.sensing
    for key in ("q_std", "zeta_std"):
        v = getattr(sn, key)
        what = ("a standard deviation >= 0, or a list of them (one per velocity coordinate: "
                "base linear 3, base angular 3, then the joints)")
        try:
            a = np.asarray(v, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"sensing.{key}", v, what) from None
        if isinstance(v, bool) or a.ndim > 1 or not np.all(np.isfinite(a)) or np.any(a < 0):
            raise ConfigError(f"sensing.{key}", v, what)
    if isinstance(sn.delay, bool) or not isinstance(sn.delay, int) or sn.delay < 0:
        raise ConfigError("sensing.delay", sn.delay, "a whole number of control updates >= 0")
    _whole("sensing.seed", sn.seed)


    d = c.disturbance
    from vmsctl.sim.disturbances import DISTURBANCES

    if d.kind not in DISTURBANCES:
        raise ConfigError("disturbance.kind", d.kind, f"one of {sorted(DISTURBANCES)}")
    from vmsctl.plants.authority import SCALES

    if d.scale not in SCALES:
        raise ConfigError("disturbance.scale", d.scale, f"one of {list(SCALES)}")
    _ratio("disturbance.ratio", d.ratio)
    if d.kind == "step":
        _finite_positive("disturbance.t_start", d.t_start, allow_zero=True)
    if d.kind == "sinusoid":
        _finite_positive("disturbance.frequency", d.frequency)
    if d.kind == "noise":
        _finite_positive("disturbance.bandwidth", d.bandwidth)
        _whole("disturbance.seed", d.seed)
    if d.kind == "waves":
        _finite_positive("disturbance.peak_period", d.peak_period)
        _whole("disturbance.seed", d.seed)
    if d.kind == "current_field":
        _finite_positive("disturbance.current_std", d.current_std, allow_zero=True)
        _finite_positive("disturbance.current_period", d.current_period)
        _whole("disturbance.seed", d.seed)
    if d.kind in ("current", "current_field"):
        cur = np.asarray(d.current, dtype=float) if isinstance(d.current, (list, tuple)) else None
        if cur is None or cur.shape != (3,) or not np.all(np.isfinite(cur)):
            raise ConfigError("disturbance.current", d.current, "a list of 3 finite numbers (m/s)")


def _ratio(key: str, v) -> None:
    """A finite number >= 0 or a list of them (its length is checked with the plant)."""
    what = "a finite number >= 0 or a list of nv such numbers (f_i / authority_i)"
    if isinstance(v, (bool, str)) or (isinstance(v, (list, tuple))
                                      and any(isinstance(x, (bool, str)) for x in v)):
        raise ConfigError(key, v, what)
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(key, v, what) from None
    if a.ndim > 1 or not np.all(np.isfinite(a)) or np.any(a < 0):
        raise ConfigError(key, v, what)


def _validate_baseline_gains(cc) -> None:
    """The baselines' own keys (vmsctl.control.laws.baselines): k1, k2 > 0 for gsta/sta, k3 >= 0
    for gsta;
    tpik's scalar velocity gain kd, ki >= 0 and its damped least squares; w_max > 0."""
    if cc.name in ("gsta", "sta"):
        _gain("controller.k1", cc.k1)
        _gain("controller.k2", cc.k2)
        _gain("controller.k3", cc.k3, allow_zero=True)
        if cc.sta_scale not in ("inertia", "force"):
            raise ConfigError("controller.sta_scale", cc.sta_scale, "one of ['inertia', 'force']")
    if cc.name == "tpik":
        if isinstance(cc.kd, (list, tuple)):
            raise ConfigError("controller.kd", cc.kd, "a scalar for tpik (k_v of the "
                              "velocity loop, 1/s, on M-scaled errors)")
        _finite_positive("controller.ki", cc.ki, allow_zero=True)
        _finite_positive("controller.dls_damping", cc.dls_damping, allow_zero=True)
        _finite_positive("controller.dls_eps", cc.dls_eps)
    if not (isinstance(cc.w_max, (int, float)) and not isinstance(cc.w_max, bool)
            and cc.w_max > 0):
        raise ConfigError("controller.w_max", cc.w_max, "a number > 0 (inf: no bound)")
