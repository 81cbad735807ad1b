"""The Python front door: one experiment or a sweep from the command line's override strings.

    import vmsctl
    r = vmsctl.run("plant=uvms", "controller=csma", "scenario=uvms_short")
    r.metrics["pos_mean_cm"], r.timeseries.head(), r.config.plant.name, r.warnings
    df = vmsctl.sweep(["controller=standard,csma", "plant=aiauv,uvms"], launcher="joblib")

:func:`run` composes ``conf/config.yaml`` with the overrides through Hydra's Compose API
(:func:`vmsctl.jobs.compose.compose`) and checks them with the functions ``python -m
benchmarks.run`` uses (:mod:`vmsctl.jobs.compose`), so it accepts what the command line accepts and
rejects what it rejects, with the same one line: a :class:`vmsctl.errors.ConfigError` naming the
key (its ``str`` is the line the command prints after ``vmsctl: error: ConfigError:``), raised
before any simulation. A diverged or failed run is a result (``status``), not an exception.

Outputs: by default nothing is written (the result lives in memory: a notebook calling
:func:`run` a hundred times leaves no files behind). With ``output_dir=DIR`` the run writes
into DIR the files a command-line job writes (``metrics.json``, ``timeseries.csv.gz``, and
``frames.npz`` with ``sim.video_fps > 0``: :mod:`vmsctl.jobs.jobfiles`), so
``benchmarks.viz.render``,
``benchmarks.viz.replay`` and ``benchmarks.sweep.aggregate`` read it. :func:`sweep` with
``output_dir=DIR``
writes job ``i`` into ``DIR/i`` (Hydra's ``hydra.sweep.subdir`` layout).

:func:`sweep` expands the overrides as Hydra's basic sweeper does (the override grammar's
choice, range and glob sweeps, parsed by the public ``hydra.core.override_parser`` API; the
cartesian product in the order given; an experiment's ``hydra.sweeper.params`` first, the
arguments' own overrides of the same key replacing them) and runs the jobs in this process
(``launcher="basic"``) or in joblib's worker processes (``launcher="joblib"``). It composes and
checks every job before running any (a bad override stops the sweep, as in a multirun). Jobs
run through joblib directly rather than through Hydra's multirun: the multirun has no public
in-process entry point (``@hydra.main`` reads ``sys.argv`` and exits), its callbacks would
write the sweep's tables into a directory the caller did not ask for, and its jobs' results
would have to be read back from files; here each job returns its metrics to the caller.
"""

from __future__ import annotations

import itertools
import os
import time
import typing
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["RunOutput", "run", "sweep", "load_plant", "compose_container", "run_container"]

#: the launchers :func:`sweep` accepts
LAUNCHERS = ("basic", "joblib")


@dataclass
class RunOutput:
    """What :func:`run` gives: the metrics (as in ``metrics.json``), the time series, the
    resolved config and the run's warnings (:mod:`vmsctl.sim.diagnostics`)."""

    metrics: dict
    config: typing.Any  # a read-only omegaconf DictConfig of the resolved experiment config
    result: typing.Any = field(repr=False)  # the vmsctl.sim.loop.RunResult
    output_dir: Path | None = None  # where the files were written (output_dir=), else None

    @property
    def timeseries(self):
        """The recorded time series as a ``pandas.DataFrame`` (t, task errors, inputs, ...)."""
        return self.result.timeseries

    @property
    def warnings(self) -> list[str]:
        """The run's warnings (``metrics["warnings"]``), one line each."""
        return list(self.metrics.get("warnings") or [])

    @property
    def status(self) -> str:
        """``ok``, ``diverged`` or ``failed``."""
        return str(self.metrics.get("status"))


def _flat(overrides: typing.Iterable) -> list[str]:
    """Override strings from strings and (nested) lists of them."""
    out: list[str] = []
    for o in overrides:
        if isinstance(o, str):
            out.append(o)
        elif isinstance(o, list | tuple):
            out.extend(_flat(o))
        else:
            from vmsctl.errors import ConfigError

            raise ConfigError("override", o, "a string key=value as on the command line "
                              "(e.g. 'plant=uvms')")
    return out


def compose_container(overrides: typing.Sequence[str], quiet: bool = True) -> dict:
    """The resolved experiment config of ``overrides`` (``quiet=true`` first where ``quiet``:
    a later ``quiet=false`` wins), checked as the command line checks it up to the build."""
    from vmsctl.jobs.compose import compose, resolve_config

    cfg = compose((["quiet=true"] if quiet else []) + list(overrides))
    container = resolve_config(cfg)
    container.pop("resume", None)
    container.pop("hydra", None)
    return container


def _write_files(out_dir: Path, result, metrics: dict) -> None:
    from vmsctl.jobs.jobfiles import (
        remove_stale_temporaries,
        write_frames,
        write_json_atomic,
        write_timeseries,
    )

    out_dir.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(out_dir)
    if result is not None:
        write_timeseries(out_dir / "timeseries.csv.gz", result.series)
        write_frames(out_dir / "frames.npz", result.frames)
    write_json_atomic(out_dir / "metrics.json", metrics)


def _track(container: dict, overrides: typing.Sequence[str], metrics: dict,
           out: Path | None) -> None:
    """With ``+tracking=mlflow``: log the run to MLflow (:mod:`vmsctl.jobs.tracking`); a failure is
    a warning in ``metrics`` (and ``metrics.json``) and on stderr, never an exception."""
    tracking = container.get("tracking") or {}
    if tracking.get("backend") != "mlflow":
        return
    import sys

    from vmsctl.jobs.tracking import track

    name = " ".join(overrides) or str(metrics.get("controller"))
    record, warning = track(tracking, name, metrics.get("provenance", {}).get("config", {}),
                            metrics, out)
    if warning is not None:
        print(f"vmsctl: warning: {warning}", file=sys.stderr, flush=True)
        metrics["warnings"] = [*(metrics.get("warnings") or []), warning]
    else:
        metrics["tracking"] = record
    if out is not None:
        from vmsctl.jobs.jobfiles import write_json_atomic

        write_json_atomic(out / "metrics.json", metrics)


def run_container(container: dict, overrides: typing.Sequence[str] = (),
                  output_dir: str | Path | None = None) -> RunOutput:
    """Build and run the experiment of a resolved config (:func:`compose_container`); invalid
    input raises (ConfigError and the other VmsctlErrors, or the ValueError/TypeError that
    building raised)."""
    from omegaconf import OmegaConf

    from vmsctl.jobs.compose import BuildError, build_experiment
    from vmsctl.jobs.jobfiles import finish_metrics

    t0 = time.perf_counter()
    try:
        exp = build_experiment(container)
    except BuildError as exc:
        raise exc.__cause__ from None
    result = exp.run()
    metrics = dict(result.metrics)
    metrics.setdefault("message", result.message)
    out = None if output_dir is None else Path(output_dir)
    finish_metrics(metrics, container, list(overrides), out, time.perf_counter() - t0)
    if out is not None:
        from vmsctl.jobs.results_db import (
            record_row,  # the run's row in results.dir, as a CLI job's
        )

        record_row(metrics, container, list(overrides), out, container.get("results"),
                   os.getcwd())
        _write_files(out, result, metrics)
    _track(container, overrides, metrics, out)
    config = OmegaConf.create(container)
    OmegaConf.set_readonly(config, True)
    return RunOutput(metrics=metrics, config=config, result=result, output_dir=out)


def run(*overrides: str, output_dir: str | Path | None = None, quiet: bool = True) -> RunOutput:
    """One experiment, as ``python -m benchmarks.run OVERRIDES`` runs it.

    ``overrides``: the command line's strings (``"plant=uvms"``, ``"controller.kp=5"``,
    ``"+controller.module=my_pkg.my_laws"``; lists of them are flattened). ``output_dir``: write
    the job's files there (default: write nothing). ``quiet``: no progress lines on stderr
    (``quiet=false`` among the overrides also switches them on). Raises ConfigError (one line
    naming the key) for invalid input, before the first step."""
    overrides = _flat(overrides)
    container = compose_container(overrides, quiet=quiet)
    return run_container(container, overrides, output_dir)


# ---------------------------------------------------------------------------- sweeps
def _group_options(group: str) -> list[str]:
    from vmsctl.jobs.compose import CONF_DIR

    return sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml")
                  if not p.stem.startswith("schema_"))


def _choices(o) -> list[tuple[str, object]]:
    """(override string, value) of each choice of a parsed override (one for a plain one)."""
    from vmsctl.errors import ConfigError

    key = o.get_key_element()
    if not o.is_sweep_override():
        return [(f"{key}={o.get_value_element_as_str()}", o.value())]
    if o.value_type.name == "GLOB_CHOICE_SWEEP":
        names = o.value().filter(_group_options(o.key_or_group))
        return [(f"{key}={n}", n) for n in names]
    if not o.is_discrete_sweep():
        raise ConfigError(o.key_or_group, o.input_line, "a choice, range or glob sweep "
                          "(an interval is for an optimising sweeper, e.g. benchmarks.tune)")
    return list(zip((f"{key}={s}" for s in o.sweep_string_iterator()), o.sweep_iterator(),
                    strict=True))


def _sweeper_params(fixed: list[str]) -> list[str]:
    """``hydra.sweeper.params`` of the config the fixed overrides compose (an experiment's
    sweep, e.g. ``experiment=table2``), as ``key=value`` strings."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    from vmsctl.jobs.compose import COMPOSE_ERRORS, CONF_DIR, config_error_from_hydra

    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            cfg = hydra_compose("config", overrides=fixed, return_hydra_config=True)
    except COMPOSE_ERRORS as exc:
        raise config_error_from_hydra(exc, fixed) from None
    params = OmegaConf.select(cfg, "hydra.sweeper.params", default=None) or {}
    return [f"{k}={v}" for k, v in params.items()]


def expand(overrides: typing.Sequence[str]) -> tuple[list[str], list[list[tuple[str, object]]]]:
    """(swept keys, jobs): each job a list of (override string, value), one per override, in
    the order given; the swept keys are those with more than one choice. Sweeps of the
    experiment's ``hydra.sweeper.params`` come first; an argument of the same key replaces it."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from vmsctl.errors import ConfigError
    from vmsctl.jobs.compose import register_schemas
    from vmsctl.jobs.user_laws import prepare

    overrides = _flat(overrides)
    parser = OverridesParser.create()
    try:
        parsed = parser.parse_overrides(overrides)
    except Exception as exc:  # noqa: BLE001 - Hydra's OverrideParseException
        from vmsctl.jobs.compose import config_error_from_hydra

        raise config_error_from_hydra(exc, overrides) from None
    register_schemas()
    prepare(overrides)
    fixed = [o.input_line for o in parsed if not o.is_sweep_override()]
    from_config = parser.parse_overrides(_sweeper_params(fixed))
    given = {o.key_or_group for o in parsed}
    ordered = [o for o in from_config if o.key_or_group not in given] + list(parsed)
    axes = [_choices(o) for o in ordered]
    for o, a in zip(ordered, axes, strict=True):
        if not a:
            raise ConfigError(o.key_or_group, o.input_line, "a sweep with at least one choice")
    swept = [o.key_or_group for o, a in zip(ordered, axes, strict=True) if len(a) > 1]
    return swept, [list(job) for job in itertools.product(*axes)]


def _sweep_job(container: dict, overrides: list[str], out_dir: str | None) -> dict:
    """One job of :func:`sweep` (in a worker process under joblib): its metrics; invalid input
    found while building is a ``failed`` row, as in a multirun."""
    from vmsctl.errors import VmsctlError
    from vmsctl.jobs.compose import error_message
    from vmsctl.jobs.jobfiles import failed_metrics, finish_metrics

    t0 = time.perf_counter()
    try:
        return run_container(container, overrides, out_dir).metrics
    except (VmsctlError, ValueError, TypeError) as exc:
        metrics = failed_metrics(container, error_message(exc))
        finish_metrics(metrics, container, overrides, None if out_dir is None else Path(out_dir),
                       time.perf_counter() - t0)
        if out_dir is not None:
            _write_files(Path(out_dir), None, metrics)
        return metrics


def _row(swept: list[str], job: list[tuple[str, object]], metrics: dict) -> dict:
    values = {}
    for tok, value in job:
        key = tok.split("=", 1)[0].lstrip("+~")
        if key in swept:
            values[key] = value
    scalars = {k: v for k, v in metrics.items()
               if isinstance(v, str | int | float | bool) or v is None}
    scalars["warnings"] = list(metrics.get("warnings") or [])
    return {**values, **{k: v for k, v in scalars.items() if k not in values}}


def sweep(overrides: typing.Sequence[str], launcher: str = "basic", n_jobs: int = 2,
          output_dir: str | Path | None = None, quiet: bool = True):
    """Every job of a sweep of ``overrides`` (Hydra's sweep syntax: ``"controller=standard,csma"``,
    ``"seed=range(0,4)"``, ``"controller=glob(s*)"``, fixed ones such as ``"scenario=short"``)
    and a ``pandas.DataFrame`` of their metrics: one row per job in Hydra's job order, the swept
    keys as the first columns, then every scalar metric (``status``, ``pos_mean_cm``, ...) and
    ``warnings``. ``launcher``: ``basic`` (one job after the other, in this process) or
    ``joblib`` (``n_jobs`` worker processes; a law registered only in ``__main__`` is not seen
    there: name its module with ``+controller.module=...``). ``output_dir``: job ``i``'s files in
    ``output_dir/i`` (default: none written)."""
    import pandas as pd

    from vmsctl.errors import ConfigError

    if launcher not in LAUNCHERS:
        raise ConfigError("launcher", launcher, f"one of {', '.join(LAUNCHERS)}")
    swept, jobs = expand(overrides)
    job_overrides = [[tok for tok, _ in job] for job in jobs]
    containers = [compose_container(o, quiet=quiet) for o in job_overrides]  # all checked first
    dirs = [None if output_dir is None else str(Path(output_dir) / str(i))
            for i in range(len(jobs))]
    args = list(zip(containers, job_overrides, dirs, strict=True))
    if launcher == "joblib" and len(jobs) > 1:
        from joblib import Parallel, delayed

        metrics = Parallel(n_jobs=n_jobs)(delayed(_sweep_job)(*a) for a in args)
    else:
        metrics = [_sweep_job(*a) for a in args]
    return pd.DataFrame([_row(swept, job, m) for job, m in zip(jobs, metrics, strict=True)])


# ---------------------------------------------------------------------------- plants
def load_plant(plant: str | Path = "aiauv"):
    """A :class:`vmsctl.plants.plant.Plant`: by its config name (``aiauv``, ``uvms``, ``space``, an
    option of ``conf/plant``, composed as ``plant=NAME``: its MJCF, sites and keyframe) or by an
    MJCF path (``plant.mjcf=PATH``: sites ``ee`` and ``base``, keyframe ``c_shape``, as the
    command line takes it)."""
    from vmsctl.jobs.compose import compose
    from vmsctl.plants.plant import Plant
    from vmsctl.sim.experiment import resolve_mjcf

    name = str(plant)
    over = [f"plant={name}"] if name in _group_options("plant") else [f"plant.mjcf={name}"]
    p = compose(over).plant
    return Plant.load(resolve_mjcf(p.mjcf), p.ee_site, p.base_site, p.keyframe)
