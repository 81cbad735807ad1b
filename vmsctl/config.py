"""Experiment configuration: structured-config schemas (dataclasses) shared by Hydra and code.

The Hydra harness (``conf/``, ``benchmarks/run.py``) registers :class:`ExperimentConf` as the
schema of ``config.yaml``, so a misspelt key or a wrong type is rejected by Hydra itself;
:func:`vmsctl.sim.experiment.run_experiment` takes the same object (or a plain dict / DictConfig
with
these keys). Defaults are the paper's conditions (Section 6) with the CSMA law.

Gain sets (``controller.gain_set``, by default the plant's ``plant.gain_set``): ``paper`` are
the paper's values (Section 6), the AIAUV's set. ``tuned`` is the plant's tuned set
(``plant.tuned_gain_set``: ``tuned_aiauv``, ``tuned_uvms``, ``tuned_space``), the best gains of
a ``benchmarks.tune.study`` study on that plant under the paper's fairness criterion (energy and
saturation budgets relative to (12) with the plant's gains), with provenance in
``benchmarks/tuned/<plant>-<law>/best.yaml``. The UVMS and the space plant have their own sets
(``uvms``, ``space``: ``python -m benchmarks.plant_gains plant=NAME``, the lambda_rate procedure
of :mod:`benchmarks.doctor` with K'_s raised to the sliding condition;
docs/disturbances-and-gains.md); users add their own under ``controller.gain_sets``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any


def _shipped_dir(name: str) -> Path:
    """The folder ``name`` (``conf``, ``mjcf``) at the project root of a checkout, else the copy
    an installed wheel carries as package data (``vmsctl/<name>``, importlib.resources)."""
    checkout = Path(__file__).resolve().parent.parent / name
    if checkout.is_dir() and (Path(__file__).resolve().parent.parent / "pyproject.toml").is_file():
        return checkout
    return Path(str(resources.files("vmsctl").joinpath(name)))


#: the harness's Hydra configs (``config.yaml`` and one folder per config group)
CONF_DIR = _shipped_dir("conf")
#: the shipped models (``mjcf/<plant>/``); config paths ``mjcf/...`` name files in it
MJCF_DIR = _shipped_dir("mjcf")


def shipped_mjcf(path: str) -> Path | None:
    """The shipped model a relative ``plant.mjcf`` path ``mjcf/<rest>`` names (in the checkout
    or the installed package), or None for any other path."""
    parts = Path(path).parts
    if Path(path).is_absolute() or len(parts) < 2 or parts[0] != "mjcf":
        return None
    return MJCF_DIR.joinpath(*parts[1:])

__all__ = [
    "ControllerConf",
    "ModelErrorConf",
    "DisturbanceConf",
    "ScenarioConf",
    "SimConf",
    "PlantConf",
    "SensingConf",
    "WarningsConf",
    "ResultsConf",
    "TrackingConf",
    "ExperimentConf",
]


@dataclass
class ControllerConf:
    name: str = "csma"  # standard | hydrodynamic | smc | csma
    gain_set: str = "paper"
    gain_sets: dict = field(default_factory=dict)  # name -> {kp, kd, ks}; conf/controller/*.yaml
    kp: Any = 3.0  # K'_p: scalar (times I) or one entry per task
    kd: Any = 3.0
    ks: Any = 5.0
    eps: float = 0.01  # (15)
    sv_tol: float = 0.01  # singular-value cut-off of the weighted pseudo-inverse
    use_vr: bool = False  # v_r in place of v in (12)-(16)
    derivatives: str = "analytic"  # analytic (exact rates of Jbar^+, v_r) | fd (differences)
    deriv_step: float = 1e-4  # s, central differences along the flow (derivatives=fd)
    allocation: str = "lsq_clip"  # lsq_clip | bounded
    backend: str = "numba"  # numba (compiled hot path) | numpy (reference); same mathematics
    # how singular directions of each task enter (vmsctl.control.hierarchy.RANK_RULES): hard (the
    # paper's cut-off at sv_tol) | damped (damped least squares, lambda = sv_tol) | smooth
    # (activation rising across [sv_tol (1 - rank_band), sv_tol (1 + rank_band)])
    rank_rule: str = "hard"
    rank_band: float = 0.5
    # baselines (vmsctl.control.laws.baselines; docs/baselines.md): super-twisting gains of
    # gsta/sta (scalars or
    # one entry per task), TPIK's velocity-loop integral gain and damped least squares, and
    # the integral states' anti-windup (vmsctl.control.laws.baselines.state)
    k1: Any = 0.0  # gsta/sta: -k1 phi1(s)
    k2: Any = 0.0  # gsta/sta: w_dot = -k2 phi2(s)
    k3: Any = 0.0  # gsta only (sta: 0)
    sta_scale: str = "force"  # gsta/sta: S F_sta with S = I (force) or Lambda (inertia)
    ki: float = 0.0  # tpik: k_i M_hat int(zeta_r - zeta), 1/s^2
    dls_damping: float = 0.05  # tpik: lambda_max of the variable damping
    dls_eps: float = 0.1  # tpik: damping starts when sigma_min < dls_eps
    anti_windup: bool = True  # integral states held under actuator saturation
    w_max: float = float("inf")  # |w_i|, |z_i| bound of the integral states


@dataclass
class ModelErrorConf:
    name: str = "paper"
    inertia_scale: float = 1.4  # controller's M = scale * M (the paper: 40 % error)
    coriolis_scale: float = 1.4
    kind: str = "scale"  # scale (the factors above) | random (vmsctl.sim.uncertainty.perturb_model)
    spread: float = 0.4  # random: relative spread of every factor, 1 + spread U(-1, 1)
    length_scale: float = 0.02  # m, random: COM / CB offsets are length_scale spread U(-1, 1)
    static_spread: float = 0.02  # random: relative spread of each link's weight and buoyancy
    seed: int = 0  # random


@dataclass
class DisturbanceConf:
    name: str = "paper"
    kind: str = "constant"  # none | constant | step | sinusoid | noise | current
    value: Any = 1.0  # scalar or list of nv, paper coordinates (level / amplitude / std)
    t_start: float = 0.0  # step
    frequency: float = 0.1  # Hz, sinusoid
    bandwidth: float = 1.0  # Hz, noise
    seed: int = 0  # noise
    current: list[float] = field(default_factory=lambda: [0.1, 0.0, 0.0])  # m/s, world
    peak_period: float = 8.0  # s, waves (JONSWAP T_p)
    gamma: float = 3.3  # waves (JONSWAP peak enhancement; 1: Pierson-Moskowitz)
    current_std: float = 0.05  # m/s, current_field
    current_period: float = 60.0  # s, current_field
    # how the level is given (vmsctl.plants.authority): absolute (`value`, N / N m) | authority
    # (f_i = ratio x the authority of DoF i: its motor limit, the thrusters' LP maximum);
    # conf/disturbance/*.yaml take it from scenario.disturbance_scale
    scale: str = "absolute"
    ratio: Any = 0.1  # scale=authority: f_i / authority_i (scalar or list of nv), >= 0


@dataclass
class SensingConf:
    """What the controller measures (vmsctl.sim.uncertainty.SensedController)."""

    name: str = "exact"
    q_std: Any = 0.0  # scalar or list of nv: noise std on q (tangent space; m, rad)
    zeta_std: Any = 0.0  # scalar or list of nv: noise std on zeta (m/s, rad/s)
    delay: int = 0  # control updates of command delay (steps in callback mode)
    seed: int = 0


@dataclass
class ScenarioConf:
    name: str = "paper"
    duration: float = 20.0  # s
    transient: float = 5.0  # s; steady-state metrics after it
    offset: list[float] = field(default_factory=lambda: [0.1, 0.1, 0.1])  # m, start off ref
    ee_amplitude: list[float] = field(default_factory=lambda: [0.2, 0.0, 0.0])  # m
    ee_period: float = 10.0  # s
    tasks: list[str] = field(default_factory=lambda: ["ee_pose", "base_pose", "joints"])
    allow_underdetermined: bool = False  # allow m < d (Assumption 4 off)
    # the disturbance.scale this scenario sizes f with (absolute: the paper's f = 1; the
    # UVMS and space scenarios: authority, vmsctl.plants.authority)
    disturbance_scale: str = "absolute"


@dataclass
class SimConf:
    timestep: float = 0.001  # s
    integrator: str = "RK4"
    control: str = "callback"  # callback (every RK4 stage) | sampled (zero-order hold)
    control_rate: float = 1000.0  # Hz, sampled mode
    record_every: int = 10  # steps between recorded samples
    max_error: float = 10.0  # m (position rows) or rad (joint rows): beyond it, diverged
    # the ee orientation error's own divergence bound: |v| of the error quaternion
    # (sin(theta/2) <= 1, which max_error never reaches); 0.99: theta > 163 deg
    max_ori_error: float = 0.99
    progress_every: float = 2.0  # simulated seconds between progress lines (0: never)
    compiled: bool = True  # the compiled control callback where it covers the configuration
    video_fps: float = 0.0  # frames/s of qpos for playback (frames.npz, benchmarks.render); 0: off


@dataclass
class PlantConf:
    name: str = "aiauv"
    mjcf: str = "mjcf/aiauv/aiauv.xml"  # relative paths: to the current dir, then the project root
    ee_site: str = "ee"
    base_site: str = "base"
    keyframe: str | None = "c_shape"  # null: start from the model's qpos0
    quadratic_drag: bool = True  # False: fluid density 0, only the linear (Stokes) damping
    linear_damping: bool = True  # False: viscosity 0, no linear (Stokes) damping either
    actuator_limits: bool = True  # False: unlimited thrusters and motors (theory checks)
    # the gain set of each law that fits this plant (conf/controller/*.yaml, `gain_sets`); the
    # controller configs default `gain_set` to it, `controller.gain_set=...` still overrides
    gain_set: str = "paper"
    # the gain set `controller.gain_set=tuned` selects on this plant (benchmarks.tune.study's best
    # gains on it, conf/controller/*.yaml; provenance in benchmarks/tuned/<plant>-<law>/);
    # null (a user's own plant until a study made some): `tuned` is refused in one line
    tuned_gain_set: str | None = None


@dataclass
class WarningsConf:
    """Thresholds of a run's ``warnings`` (:func:`vmsctl.sim.diagnostics.run_warnings`); a warning
    never changes the status."""

    enabled: bool = True  # false: no diagnostics, an empty warnings list
    saturation: float = 0.25  # fraction of commands at a limit (thrusters or joints)
    sliding_margin: float = 0.0  # min over the run of K'_s - |Jbar_i^+T f| per task
    bandwidth_dt: float = 1.0  # (K'_d + K'_s/eps)/lambda_min(Lambda_i) x control period
    switch_rate: float = 5.0  # active-set switches per simulated second
    error_growth: float = 1.0  # steady-state mean ee position error / initial error
    joint_pinned: float = 0.2  # fraction of the steady state a joint sits at a limit
    joint_limit_margin: float = 0.01  # 'at a limit': within this x the range's width
    ee_pos_reach: float = 0.05  # steady-state mean ee position error / the arm's reach
    ee_ori_rad: float = 0.5  # steady-state mean ee orientation error, rad


@dataclass
class ResultsConf:
    """The results dataset (:mod:`vmsctl.jobs.results_db`): each job writes one Parquet row into
    ``dir`` (relative: to the command's working dir); not part of the config hash."""

    enabled: bool = True
    dir: str = "results"  # conf/config.yaml: ${oc.env:VMSCTL_RESULTS_DIR,results}


@dataclass
class TrackingConf:
    """Where a job is logged besides its output dir (``+tracking=mlflow``:
    :mod:`benchmarks.sweep.tracking`, docs/tracking.md). Not part of the experiment: left out of the
    config hash (:data:`vmsctl.provenance.HASH_EXCLUDED_KEYS`)."""

    backend: str | None = None  # null: no tracking; mlflow (set by +tracking=mlflow)
    uri: str | None = None  # the tracking URI; null: sqlite:///<working dir>/mlflow.db
    experiment: str | None = None  # null: the sweep dir (a multirun), "vmsctl" (a single run)
    timeout_s: int = 10  # per HTTP request to a tracking server (MLFLOW_HTTP_REQUEST_TIMEOUT)
    retries: int = 0  # HTTP retries (MLFLOW_HTTP_REQUEST_MAX_RETRIES): a down server fails fast
    artifacts: bool = True  # log the job's files (metrics.json, time series, figures, video)


@dataclass
class ExperimentConf:
    controller: ControllerConf = field(default_factory=ControllerConf)
    model_error: ModelErrorConf = field(default_factory=ModelErrorConf)
    disturbance: DisturbanceConf = field(default_factory=DisturbanceConf)
    scenario: ScenarioConf = field(default_factory=ScenarioConf)
    sim: SimConf = field(default_factory=SimConf)
    plant: PlantConf = field(default_factory=PlantConf)
    sensing: SensingConf = field(default_factory=SensingConf)
    warnings: WarningsConf = field(default_factory=WarningsConf)
    results: ResultsConf = field(default_factory=ResultsConf)
    tracking: TrackingConf = field(default_factory=TrackingConf)
    seed: int = 0
    quiet: bool = False
