"""One experiment from a configuration to metrics and a time series (the loop itself:
:mod:`vmsctl.sim.loop`; its recorder's columns, diagnostics and metrics:
:mod:`vmsctl.sim.recorder`).

``sim.control=callback`` (default): the controller runs in MuJoCo's control callback, so it is
evaluated at every RK4 stage, like the paper's continuous controller under ode4.
``sim.control=sampled``: a zero-order hold at ``sim.control_rate`` Hz, evaluated at the first
stage of a sampling step (which sees exactly the state at the sampling instant).

In both modes the callback also applies the disturbance f (plant side) at every stage, so a
body-fixed f follows the base through the stages. With ``sim.compiled=true`` (default) the
callback is compiled code wherever the fused kernel covers the configuration
(:mod:`vmsctl.sim.compiled_callback`: no Python per stage); otherwise, and with
``sim.compiled=false``, it
is the Python method :meth:`vmsctl.sim.loop.ClosedLoop.__call__`. Both compute the same thing;
metrics.json records which ran (``callback``). The callback is process-global: it is
installed for one run and always removed (also on error); it never calls ``mj_forward`` or
``mj_step``. The recorder samples at step starts (= previous step ends) from the stage-1
evaluation, every step for the metrics and every ``sim.record_every`` steps for the saved
time series.
With ``sim.video_fps > 0`` a :class:`vmsctl.sim.recording.FrameRecorder` also copies ``qpos`` at
the step starts nearest to the frame times (for ``benchmarks.viz.render`` /
``benchmarks.viz.replay``).

Divergence (NaN/Inf, a MuJoCo warning, a task error above ``sim.max_error``) stops the run
with status ``diverged`` and keeps what was recorded; an exception in the controller stops it
with status ``failed``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import mujoco
import numpy as np

from vmsctl import fallbacks
from vmsctl.config import ExperimentConf, shipped_mjcf
from vmsctl.control.controller import Gains, ModelError
from vmsctl.control.laws import make_law
from vmsctl.errors import ConfigError
from vmsctl.plants.allocation import Allocator
from vmsctl.plants.authority import disturbance_level
from vmsctl.plants.plant import Plant
from vmsctl.sim.disturbances import make_disturbance

# the loop's names, re-exported: vmsctl.sim.experiment stays the module users import them from
from vmsctl.sim.loop import ClosedLoop, RunResult, control_callback  # noqa: F401
from vmsctl.sim.recorder import compute_metrics  # noqa: F401
from vmsctl.sim.scenario import ScenarioSpec, build_stack
from vmsctl.sim.uncertainty import (
    SensedController,
    perturb_damping,
    perturb_joint_terms,
    perturb_model,
)
from vmsctl.sim.validate import validate

__all__ = ["RunResult", "Experiment", "run_experiment", "control_callback", "resolve_mjcf",
           "to_conf"]

PROJECT_ROOT = Path(__file__).resolve().parents[2]


# ---------------------------------------------------------------------------- config helpers
def to_conf(cfg) -> ExperimentConf:
    """An :class:`ExperimentConf` from a dataclass, dict or DictConfig (types checked; a
    structured config of ExperimentConf, e.g. ``benchmarks.run._validate``'s merge onto the
    schema, is converted as it is)."""
    if isinstance(cfg, ExperimentConf):
        return cfg
    from omegaconf import DictConfig, OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    try:
        if isinstance(cfg, DictConfig) and OmegaConf.get_type(cfg) is ExperimentConf:
            return OmegaConf.to_object(cfg)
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


#: the shipped models' paths before each got its folder (mjcf/<plant>/) -> their paths now
MOVED_MJCF = {"mjcf/aiauv.xml": "mjcf/aiauv/aiauv.xml", "mjcf/scene.xml": "mjcf/aiauv/scene.xml"}


def resolve_mjcf(path: str) -> str:
    """An MJCF path: as given if it exists (absolute or relative to the cwd), else relative to
    the project root; raise ConfigError naming ``plant.mjcf`` if neither exists."""
    p = Path(path).expanduser()
    if p.is_file():
        return str(p)
    q = PROJECT_ROOT / path
    if not p.is_absolute() and q.is_file():
        return str(q)
    shipped = shipped_mjcf(path)  # mjcf/<plant>/... of an installed package
    if shipped is not None and shipped.is_file():
        return str(shipped)
    moved = MOVED_MJCF.get(Path(path).as_posix())
    if moved is not None:
        raise ConfigError("plant.mjcf", path, f"{moved} (the model's folder since issue 25)")
    raise ConfigError("plant.mjcf", path, "an existing MJCF file (absolute, or relative to the "
                      f"working directory or to {PROJECT_ROOT})")


def _nonzero(value) -> bool:
    return bool(np.any(np.asarray(value, dtype=float) != 0))


# ---------------------------------------------------------------------------- experiment
class Experiment:
    """Plant, task stack, controller and disturbance of one configuration, ready to run."""

    def __init__(self, cfg):
        self.cfg = c = to_conf(cfg)
        validate(c)
        self.fallback_mark = fallbacks.mark()  # the run reports the fallbacks from here on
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
        if hasattr(law, "configure"):  # the baselines' own keys (vmsctl.control.laws.baselines)
            law.configure(cc)
        lo, hi = self.plant.ctrl_limits()
        from vmsctl.control.laws.baselines.controller import controller_class_for  # OSC, TPIK, GSTA

        # the controller's model: the plant's, or a randomly perturbed copy (vmsctl.sim.uncertainty)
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
            perturb_joint_terms(self.controller.view, me.spread, me.static_spread, rng,
                                perturbation)
        if hasattr(law, "bind"):
            law.bind(self.stack.dims)
        dc = c.disturbance
        # the level: disturbance.value, or ratio x each DoF's authority (vmsctl.plants.authority)
        level = disturbance_level(self.plant, self.data, dc.scale, dc.value, dc.ratio)
        self.disturbance = make_disturbance(
            self.plant, dc.kind, value=level, t_start=dc.t_start, frequency=dc.frequency,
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
        return ClosedLoop(self).run()


def run_experiment(cfg) -> RunResult:
    """Build and run one experiment (config: ExperimentConf, dict or DictConfig)."""
    return Experiment(cfg).run()
