"""One experiment: ``python -m benchmarks.run [overrides]`` (``-m`` for a sweep).

Composes ``conf/config.yaml`` (schema :class:`vmsctl.config.ExperimentConf`), runs
:func:`vmsctl.sim.experiment.run_experiment` and writes into the job's output dir
(``HydraConfig.get().runtime.output_dir``):

- ``metrics.json``: every metric of the run, ``message``, ``overrides``, ``output_dir`` and
  ``provenance`` (:func:`vmsctl.provenance.collect`); non-finite numbers are written as null;
- ``timeseries.csv.gz``: the recorded time series (t, task errors, inputs, ranks, ...).
- ``frames.npz``: with ``sim.video_fps > 0`` only, the state at the frame rate for
  ``benchmarks.viz.render`` / ``benchmarks.viz.replay`` (:mod:`vmsctl.sim.recording`).

Both are written atomically (a temporary file in the same dir, then ``os.replace``), so a
reader never sees half a file; ``metrics.json`` is written last, so its presence means the job
finished. A one-line summary goes to stdout, followed by one ``[law] warning: ...`` line per
entry of the run's ``warnings`` (:mod:`vmsctl.sim.diagnostics`); progress lines go to stderr unless
``quiet=true``.

Errors: invalid input is reported as ONE line on stderr, ``vmsctl: error: <Type>: <key>=<value>
is invalid: expected <what is accepted>``, before any simulation, and no traceback (set
``HYDRA_FULL_ERROR=1`` to get Hydra's and Python's full traceback instead). Invalid input is

- what Hydra rejects while composing the config (unknown config-group option, misspelt key,
  wrong type, unparsable override; in a multirun Hydra composes every job first, so such an
  error stops the sweep before any job runs);
- a :class:`vmsctl.errors.VmsctlError` (:func:`vmsctl.sim.validate.validate`'s ConfigError, a
  PlantError or TaskStackError from building the experiment), or a ValueError/TypeError raised
  while building it (before the first step).

Exit codes of a single run: 0 for status ``ok``, ``lost`` or ``diverged`` (a lost or diverged
run is a result, its time series is kept; docs/status-and-warnings.md), 1 for ``failed`` (the
controller raised), 2 for invalid input (a ``metrics.json`` with status ``failed`` and the
message is still written where the job dir exists). In a multirun a job never stops the sweep:
a job with invalid input, or any other exception, records a ``metrics.json`` with status
``failed`` and the message, the other jobs run, the aggregated table lists every job with its
status; then one line names the failed jobs and the sweep exits 1 (0 when none failed;
diverged and lost runs fail it only with ``hydra.callbacks.aggregate.fail_on_diverged=true``:
:mod:`benchmarks.sweep.exit_status`).

Resume (multirun only): a job whose dir already holds a ``metrics.json`` with status ``ok``,
``lost`` or ``diverged`` and the same config hash (:func:`vmsctl.provenance.config_hash`: the
resolved experiment config, without ``hydra``, ``quiet`` and ``resume``) is not run again: it prints
``[law] skip (result exists, config hash <12 hex>, status ok) -> DIR`` and re-uses the file. A
job without a result, with another hash, with status ``failed`` or with an unreadable file runs.
So does a job whose result came from other code: its provenance's ``code_sha256`` (the sources
of ``vmsctl/`` and of this harness, :func:`vmsctl.provenance.code_hash`) or ``mjcf_sha256``
(the plant file) differs from the running code's, or is absent (an older result); it prints
``vmsctl: re-running DIR: the result came from other code (code hash <12 hex> != <12 hex>)``
on stderr (also with ``quiet=true``).
Re-running the same command into the same ``hydra.sweep.dir`` therefore completes a killed
sweep. Switch it off with the override ``+resume=false`` or the environment variable
``VMSCTL_NO_RESUME=1`` (either one re-runs every job). A single run always runs.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
import traceback
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

import benchmarks  # registers the config schemas
from benchmarks.config_checks import config_warnings
from vmsctl import provenance
from vmsctl.errors import ConfigError, VmsctlError
from vmsctl.jobs import user_laws
from vmsctl.jobs.compose import COMPOSE_ERRORS as _COMPOSE_ERRORS
from vmsctl.jobs.compose import BuildError as _BuildError
from vmsctl.jobs.compose import (
    build_experiment,
    describe_hydra_error,
    error_message,
    unknown_key_message,
)
from vmsctl.jobs.compose import one_line as _one_line  # noqa: F401 - benchmarks' modules use it
from vmsctl.jobs.compose import resolve_config as _resolve
from vmsctl.jobs.compose import schema_config as _schema  # noqa: F401 - tests use it
from vmsctl.jobs.compose import validate_container as _validate  # noqa: F401 - benchmarks.tune.study
from vmsctl.jobs.jobfiles import METRIC_KEYS, finish_metrics, write_atomic, write_json_atomic
from vmsctl.jobs.jobfiles import RESULT_FILES as _RESULT_FILES  # noqa: F401
from vmsctl.jobs.jobfiles import failed_metrics as _failed_metrics
from vmsctl.jobs.jobfiles import remove_stale_temporaries as _remove_stale_temporaries
from vmsctl.jobs.jobfiles import write_frames as _write_frames
from vmsctl.jobs.jobfiles import write_timeseries as _write_timeseries

__all__ = ["main", "cli", "run_job", "write_atomic", "write_json_atomic", "METRIC_KEYS",
           "RESUME_STATUSES", "NO_RESUME_ENV", "existing_result", "describe_hydra_error",
           "build_experiment", "error_message", "summary_line", "code_identity",
           "unknown_key_message",
           "warning_lines"]

#: statuses of a result that resume re-uses (``failed`` jobs run again)
RESUME_STATUSES = ("ok", "lost", "diverged")
#: ``VMSCTL_NO_RESUME=1`` (or true/yes/on) re-runs every job, like ``+resume=false``
NO_RESUME_ENV = "VMSCTL_NO_RESUME"
#: set by :func:`cli` where it sets HYDRA_FULL_ERROR=1 itself (the user did not ask for it)
_IMPLIED_FULL_ERROR = "_VMSCTL_IMPLIED_HYDRA_FULL_ERROR"


# ---------------------------------------------------------------------------- messages
def _user_full_error() -> bool:
    """True where the user asked for full tracebacks (``HYDRA_FULL_ERROR=1``)."""
    return os.environ.get("HYDRA_FULL_ERROR") == "1" and not os.environ.get(_IMPLIED_FULL_ERROR)


# ---------------------------------------------------------------------------- checks
def _resume_enabled(container: dict) -> bool:
    """Pop ``resume`` (``+resume=...``) from ``container``; False also under VMSCTL_NO_RESUME."""
    flag = container.pop("resume", True)
    if not isinstance(flag, bool):
        raise ConfigError("resume", flag, "true or false (+resume=false re-runs every job)")
    env = os.environ.get(NO_RESUME_ENV, "").strip().lower()
    return flag and env not in ("1", "true", "yes", "on")


def code_identity(container: dict) -> dict:
    """The code a job of ``container`` runs: ``code_sha256``, ``mjcf_sha256`` and the library
    ``versions`` as in its provenance (:func:`vmsctl.provenance.code_hash`,
    :func:`vmsctl.provenance.mjcf_hash`, :func:`vmsctl.provenance.versions`)."""
    return {"code_sha256": provenance.code_hash(), "mjcf_sha256": provenance.mjcf_hash(container),
            "versions": provenance.versions()}


_CODE_WHAT = {"code_sha256": "code", "mjcf_sha256": "plant MJCF", "versions": "library versions"}


def existing_result(out_dir: Path, config_sha256: str,
                    code: dict | None = None) -> tuple[dict | None, str]:
    """``(metrics, "")`` if ``out_dir/metrics.json`` is a result resume may re-use (readable,
    status in :data:`RESUME_STATUSES`, the same config hash and, where ``code`` is given
    (:func:`code_identity`), the same code and MJCF hashes and library versions), else
    ``(None, why not)``."""
    f = Path(out_dir) / "metrics.json"
    if not f.is_file():
        return None, "no metrics.json"
    try:
        m = json.loads(f.read_text())
    except (OSError, ValueError) as exc:
        return None, f"metrics.json unreadable ({type(exc).__name__})"
    if not isinstance(m, dict):
        return None, "metrics.json is not an object"
    old = (m.get("provenance") or {}).get("config_sha256")
    if old != config_sha256:
        return None, f"config hash {str(old)[:12]} != {config_sha256[:12]}"
    for key, new in (code or {}).items():
        was = (m.get("provenance") or {}).get(key)
        if was != new:
            what = _CODE_WHAT.get(key, key)
            if key == "versions":
                return None, (f"the result came from other {what} "
                              f"({provenance.versions_difference(was, new)})")
            if was is None:
                return None, f"the result records no {what} hash (written by older code)"
            return None, (f"the result came from other {what} ({what} hash {str(was)[:12]} != "
                          f"{str(new)[:12]})")
    if m.get("status") not in RESUME_STATUSES:
        return None, f"status {m.get('status')!r}"
    return m, ""


def format_number(x, spec: str) -> str:
    """``x`` formatted by ``spec``; ``nan`` for a missing or non-finite number."""
    return "nan" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(
        x, spec)


def summary_line(metrics: dict, out_dir: Path) -> str:
    """One line: law, status, Table 2's end-effector errors, energies, wall time, output dir."""
    def f(key: str, spec: str) -> str:
        return format_number(metrics.get(key), spec)

    return (f"[{metrics.get('controller')}] {metrics.get('status')}: ee pos mean"
            f" {f('pos_mean_cm', '.3f')} / max {f('pos_max_cm', '.3f')} cm,"
            f" std {f('pos_std_mm', '.3f')} mm; ori mean {f('ori_mean', '.3e')}"
            f" / max {f('ori_max', '.3e')}; energy thr {f('energy_thrusters', '.4g')}"
            f" joints {f('energy_joints', '.4g')}; wall {f('wall_time', '.1f')} s"
            f" (rtf {f('rtf', '.3f')}) -> {out_dir}")


def warning_lines(metrics: dict) -> list[str]:
    """``[law] warning: ...`` per entry of ``metrics["warnings"]``
    (:func:`vmsctl.sim.diagnostics.run_warnings`), printed after the summary line."""
    return [f"[{metrics.get('controller')}] warning: {w}"
            for w in metrics.get("warnings") or ()]


# ---------------------------------------------------------------------------- the job
def run_job(cfg: DictConfig) -> dict:
    """Run the experiment of ``cfg`` (a composed Hydra config) and write its files.

    Returns the metrics written to (or, on resume, read from) ``metrics.json``. In a single
    run, exits the process with code 2 on invalid input and 1 on status ``failed`` (see the
    module docstring); in a multirun it never raises."""
    hc = HydraConfig.get()
    out_dir = Path(hc.runtime.output_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    multirun = hc.mode == RunMode.MULTIRUN
    t0 = time.perf_counter()
    exit_code = 0
    container: dict = {}
    result = None
    invalid: BaseException | None = None
    try:
        try:
            container = _resolve(cfg)
        except ConfigError:
            container = OmegaConf.to_container(cfg, resolve=False)
            container.pop("resume", None)
            raise
        resume = _resume_enabled(container) and multirun
        if resume:
            chash = provenance.config_hash(container)
            old, why = existing_result(out_dir, chash, code_identity(container))
            if old is not None:
                print(f"[{old.get('controller')}] skip (result exists, config hash "
                      f"{chash[:12]}, status {old.get('status')}) -> {out_dir}", flush=True)
                _record_results(old, container, out_dir, only_missing=True)
                return old
            # a result of other code is dropped: say so even with quiet=true
            if why != "no metrics.json" and (not container.get("quiet") or "code" in why
                                              or "MJCF" in why or "versions" in why):
                print(f"vmsctl: re-running {out_dir}: {why}", file=sys.stderr, flush=True)
        _remove_stale_temporaries(out_dir)
        result = build_experiment(container).run()
    except (VmsctlError, _BuildError) as exc:
        invalid = exc.__cause__ if isinstance(exc, _BuildError) else exc
        message = error_message(invalid)
        print(f"vmsctl: error: {message}", file=sys.stderr, flush=True)
        if multirun and _user_full_error():
            traceback.print_exception(invalid, file=sys.stderr)
        metrics = _failed_metrics(container, message)
        exit_code = 2
    except Exception as exc:  # a bug: keep a multirun going, let a single run show it
        if not multirun:
            raise
        message = _one_line(f"{type(exc).__name__}: {exc}")
        traceback.print_exc(file=sys.stderr)
        print(f"vmsctl: error in job {hc.job.num}: {message}", file=sys.stderr, flush=True)
        metrics = _failed_metrics(container, message)
        exit_code = 1
    if result is not None:
        metrics = dict(result.metrics)
        metrics.setdefault("message", result.message)
        metrics["warnings"] = [*(metrics.get("warnings") or ()), *config_warnings(container)]
        _write_timeseries(out_dir / "timeseries.csv.gz", result.series)
        _write_frames(out_dir / "frames.npz", result.frames)
        if result.status == "failed":
            exit_code = 1
    else:  # no series of this config: a stale one of an earlier config must not be plotted
        (out_dir / "timeseries.csv.gz").unlink(missing_ok=True)
        (out_dir / "frames.npz").unlink(missing_ok=True)
    finish_metrics(metrics, container, list(hc.overrides.task), out_dir,
                   time.perf_counter() - t0)
    _record_results(metrics, container, out_dir)
    write_json_atomic(out_dir / "metrics.json", metrics)
    if exit_code != 2:
        print(summary_line(metrics, out_dir), flush=True)
        for line in warning_lines(metrics):
            print(line, flush=True)
    elif multirun:
        print(f"[{metrics.get('controller')}] failed (invalid input) -> {out_dir}", flush=True)
    if exit_code and not multirun:
        if invalid is not None and _user_full_error():
            raise invalid
        sys.exit(exit_code)
    return metrics


def record_failed_job(out_dir: Path, container: dict, message: str,
                      overrides: list[str]) -> dict:
    """Write ``out_dir/metrics.json`` for a job that ended without writing one itself (a
    launcher saw it die: e.g. Slurm killed it, ``hydra_plugins.vmsctl_launcher.slurm_launcher``):
    status ``failed``, ``message``, NaN metrics, the overrides, the output dir and provenance, as
    :func:`run_job` records a failed job. A stale ``timeseries.csv.gz`` is removed. Returns the
    metrics."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    container = dict(container)
    container.pop("resume", None)
    metrics = _failed_metrics(container, message)
    metrics["overrides"] = list(overrides)
    metrics["output_dir"] = str(out_dir)
    metrics["provenance"] = provenance.collect(container, container.get("seed"), None)
    _remove_stale_temporaries(out_dir)
    (out_dir / "timeseries.csv.gz").unlink(missing_ok=True)
    from benchmarks.sweep.results import record_row

    record_row(metrics, container, list(overrides), out_dir, container.get("results"),
               os.getcwd(), sweep_dir=out_dir.parent)
    write_json_atomic(out_dir / "metrics.json", metrics)
    return metrics


def _record_results(metrics: dict, container: dict, out_dir: Path,
                    only_missing: bool = False) -> None:
    """The job's row in the results dataset (``results.dir``, :mod:`benchmarks.sweep.results`)."""
    from benchmarks.sweep.results import record_job

    record_job(metrics, container, out_dir, only_missing)


@hydra.main(config_path=str(benchmarks.CONF_DIR), config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    run_job(cfg)


def cli(app=None) -> None:
    """``python -m benchmarks.run``: :func:`main` (or ``app``, another ``@hydra.main`` function
    calling :func:`run_job`) with Hydra's composition errors as one line and exit code 2.

    Hydra prints those errors over several lines (or a traceback) and exits 1; here Hydra is
    asked to raise them (``HYDRA_FULL_ERROR=1`` for this process, marked as implied so the job
    still reports invalid input in one line), and they are printed as one line. Where the user
    set ``HYDRA_FULL_ERROR=1``, everything is re-raised with its traceback. The user's law
    modules (``+controller.module=...``, entry points) are loaded first
    (:func:`vmsctl.jobs.user_laws.prepare`), so ``controller=<their law>`` composes."""
    app = main if app is None else app
    try:
        user_laws.prepare(sys.argv[1:])
    except VmsctlError as exc:
        print(f"vmsctl: error: {error_message(exc)}", file=sys.stderr, flush=True)
        sys.exit(2)
    if _user_full_error():
        _run_app(app)
        _exit_after_sweep()
        return
    os.environ["HYDRA_FULL_ERROR"] = "1"
    os.environ[_IMPLIED_FULL_ERROR] = "1"
    try:
        _run_app(app)
        _exit_after_sweep()
    except _COMPOSE_ERRORS as exc:
        print(f"vmsctl: error: {describe_hydra_error(exc, sys.argv[1:])}", file=sys.stderr,
              flush=True)
        sys.exit(2)
    except ValueError as exc:
        if not str(exc).startswith(_ONE_MODE):
            raise
        print(f"vmsctl: error: {mode_conflict_message(sys.argv[1:])}", file=sys.stderr,
              flush=True)
        sys.exit(2)


def _run_app(app) -> None:
    """``app()``; for :func:`main` and a command line of overrides only, the single run with
    one composition instead (:mod:`benchmarks.single_run`: Hydra's Compose API)."""
    from benchmarks import single_run

    argv = sys.argv[1:]
    if app is main and single_run.eligible(argv):
        single_run.run(run_job, argv, str(benchmarks.CONF_DIR))
    else:
        app()


def _exit_after_sweep() -> None:
    """Exit 1 after a multirun with failed jobs (or, with
    ``hydra.callbacks.aggregate.fail_on_diverged=true``, diverged or lost runs): the status
    :mod:`benchmarks.sweep.exit_status` settled at the sweep's end; nothing after a single run."""
    from benchmarks.sweep import exit_status as sweep_exit

    code = sweep_exit.exit_code()
    if code:
        sys.exit(code)


def _import_mujoco_without_gl() -> None:
    """Import MuJoCo without its OpenGL backend (GLFW: ~0.1 s) in the process of ``python -m
    benchmarks.run``, where nothing renders (``benchmarks.viz.render`` is its own process and sets
    ``MUJOCO_GL=egl`` itself). ``MUJOCO_GL=disable`` is MuJoCo's own switch
    (``mujoco/rendering/classic/gl_context.py``); it is set for the import only and never where
    the user set ``MUJOCO_GL``."""
    if "mujoco" in sys.modules or "MUJOCO_GL" in os.environ:
        return
    os.environ["MUJOCO_GL"] = "disable"
    try:
        import mujoco  # noqa: F401
    except ImportError:  # pragma: no cover - reported where vmsctl imports it
        pass
    finally:
        os.environ.pop("MUJOCO_GL", None)


_ONE_MODE = "Only one of --run, --multirun, --cfg"
_MODE_FLAGS = {"-r": "--run", "--run": "--run", "-m": "--multirun", "--multirun": "--multirun",
               "-c": "--cfg", "--cfg": "--cfg", "-i": "--info", "--info": "--info",
               "-sc": "--shell-completion", "--shell-completion": "--shell-completion"}


def mode_conflict_message(argv: list[str]) -> str:
    """One line for Hydra's "Only one of --run, --multirun, --cfg ..." (e.g. ``-m --cfg job``)."""
    given = list(dict.fromkeys(_MODE_FLAGS[a.split("=", 1)[0]] for a in argv
                               if a.split("=", 1)[0] in _MODE_FLAGS))
    return (f"{' and '.join(given) or 'these flags'} given together: Hydra takes one of "
            "--run, --multirun, --cfg, --info, --shell-completion (to see a sweep's config, "
            "drop -m: `--cfg job` with the same overrides prints one job's config)")


if __name__ == "__main__":
    _import_mujoco_without_gl()
    try:
        cli()
    finally:
        # every result is on disk: the interpreter's collections at exit skip the objects
        # alive now (gc.freeze, a public API; measured 1.9 s -> 0.25 s of exit on a loaded
        # 2-core machine); atexit handlers and module teardown run as always
        import gc

        gc.freeze()
