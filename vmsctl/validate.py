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

from .allocation import ALLOCATORS
from .config import ExperimentConf
from .errors import ConfigError
from .laws import LAWS
from .scenario import TASK_KINDS

__all__ = ["validate", "INTEGRATORS", "CONTROL_MODES"]

INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")
CONTROL_MODES = ("callback", "sampled")
BACKENDS = ("numba", "numpy")
DERIVATIVES = ("analytic", "fd")  # = vmsctl.controller.DERIVATIVES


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
    _gain("controller.ks", cc.ks, allow_zero=cc.name in ("standard", "hydrodynamic"))
    _finite_positive("controller.eps", cc.eps)
    _finite_positive("controller.sv_tol", cc.sv_tol)
    _finite_positive("controller.deriv_step", cc.deriv_step)
    if cc.allocation not in ALLOCATORS:
        raise ConfigError("controller.allocation", cc.allocation, f"one of {list(ALLOCATORS)}")
    if cc.backend not in BACKENDS:
        raise ConfigError("controller.backend", cc.backend, f"one of {list(BACKENDS)}")
    if cc.derivatives not in DERIVATIVES:
        raise ConfigError("controller.derivatives", cc.derivatives, f"one of {list(DERIVATIVES)}")
    _finite_positive("model_error.inertia_scale", c.model_error.inertia_scale)
    _finite_positive("model_error.coriolis_scale", c.model_error.coriolis_scale)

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

    d = c.disturbance
    from .disturbances import DISTURBANCES

    if d.kind not in DISTURBANCES:
        raise ConfigError("disturbance.kind", d.kind, f"one of {sorted(DISTURBANCES)}")
    if d.kind == "step":
        _finite_positive("disturbance.t_start", d.t_start, allow_zero=True)
    if d.kind == "sinusoid":
        _finite_positive("disturbance.frequency", d.frequency)
    if d.kind == "noise":
        _finite_positive("disturbance.bandwidth", d.bandwidth)
        _whole("disturbance.seed", d.seed)
    if d.kind == "current":
        cur = np.asarray(d.current, dtype=float) if isinstance(d.current, (list, tuple)) else None
        if cur is None or cur.shape != (3,) or not np.all(np.isfinite(cur)):
            raise ConfigError("disturbance.current", d.current, "a list of 3 finite numbers (m/s)")
