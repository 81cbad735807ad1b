"""The submitit Slurm launcher with quiet, honest polling (``hydra/launcher=submitit_slurm``).

hydra-submitit-launcher's ``SlurmLauncher`` (1.2) waits for every job of the sweep's array and
asks Slurm for their states with ``sacct``. On a cluster without accounting
(``AccountingStorageType=accounting_storage/none``, e.g. ``benchmarks/slurm/local_cluster.sh``)
every poll fails with a warning (``Bypassing sacct error``), no state is ever known, and a job
that Slurm ends without a result (``scancel``, time limit, node failure) is waited for forever.
And where a job does end without a result, ``Job.results()`` raises, which stops the sweep
before Hydra's multirun-end callback aggregates the table.

:class:`SlurmLauncher` keeps everything of the upstream launcher (the same config keys, one
array job per sweep, submitit's pickles and logs in ``hydra.launcher.submitit_folder``) and
changes three things:

1. **Polling** (``hydra.launcher.poll``): ``auto`` (default) asks ``scontrol show config``
   once per sweep and polls with ``squeue`` where accounting is off, with ``sacct`` (submitit's
   own watcher) where it is on; ``squeue`` / ``sacct`` force one. :class:`SqueueInfoWatcher`
   reads the state and Slurm's reason from ``squeue --states=all`` (which lists a finished job
   for ``MinJobAge``, 300 s by default); a job it no longer lists has left the queue.
2. **A job that ends without a result** (killed by Slurm, or its Python process died outside
   the harness's own error handling) is reported on stderr and recorded like any failed job of
   the harness (:func:`benchmarks.run.record_failed_job`): ``metrics.json`` with status
   ``failed`` and a message naming the Slurm job, its state and Slurm's reason
   (e.g. ``Slurm job 12_1 TIMEOUT (reason TimeLimit)``), plus ``.hydra/`` where the job never
   started, so the aggregated table lists it. The sweep's other jobs are kept, the table is
   written, and resume re-runs the failed job on the next submit.
3. **The time limit named**: submitit stops a job itself at Slurm's signal ``signal_delay_s``
   before ``timeout_min``, by raising inside it; the harness records that as failed with
   submitit's words (``UncompletedJobError: Job not requeued because: timed-out ...``), and the
   launcher rewrites the message to say it was the Slurm time limit.
"""

from __future__ import annotations

import copy
import functools
import getpass
import logging
import os
import subprocess
import sys
import time
import typing as tp
from pathlib import Path

from hydra.core.hydra_config import HydraConfig
from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, JobStatus, filter_overrides
from hydra_plugins.hydra_submitit_launcher.config import BaseQueueConf
from hydra_plugins.hydra_submitit_launcher.submitit_launcher import (
    SlurmLauncher as _UpstreamSlurmLauncher,
)
from omegaconf import DictConfig, OmegaConf, open_dict, read_write

log = logging.getLogger(__name__)

POLL_MODES = ("auto", "squeue", "sacct")



def accounting_enabled() -> bool | None:
    """Whether the cluster stores accounting (``sacct`` has data); None if unknown."""
    try:
        out = subprocess.run(["scontrol", "show", "config"], capture_output=True, text=True,
                             timeout=30, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    for line in out.splitlines():
        key, _, value = line.partition("=")
        if key.strip() == "AccountingStorageType":
            return value.strip() not in ("accounting_storage/none", "(null)", "")
    return None


def squeue_watcher(delay_s: int = 60):
    """A new squeue watcher (:func:`squeue_watcher_class`)."""
    return squeue_watcher_class()(delay_s=delay_s)


@functools.cache
def squeue_watcher_class() -> type:
    """``SqueueInfoWatcher``: submitit's Slurm watcher, polling ``squeue`` instead of ``sacct``.

    One ``squeue --states=all --user=<me>`` call per poll reports every job of the user still
    known to the controller (pending, running, and finished ones for ``MinJobAge``) with its
    state and Slurm's reason; no job-id list, so a purged id cannot fail the call. A registered
    job not listed has left the queue: its state is ``LEFT_QUEUE`` (finished, state no longer
    known). Polls back off like submitit's (2 s, 4 s, ... at most ``delay_s``). Built on first
    use: Hydra's plugin scan imports this module at every start, submitit is imported only
    when a sweep launches."""
    from submitit.slurm.slurm import SlurmInfoWatcher

    class SqueueInfoWatcher(SlurmInfoWatcher):
        FIELDS = ("JobID", "State", "NodeList", "Reason")

        def __init__(self, delay_s: int = 60) -> None:
            super().__init__(delay_s=delay_s)
            self._asked: set[str] = set()

        def _make_command(self) -> list[str] | None:
            self._asked = self._registered - self._finished
            if not self._asked:
                return None
            return ["squeue", "--noheader", "--states=all", f"--user={getpass.getuser()}",
                    "--format=%i|%T|%N|%r"]

        def read_info(self, string: bytes | str) -> dict[str, dict[str, str]]:
            if not isinstance(string, str):
                string = string.decode()
            info = super().read_info("|".join(self.FIELDS) + "\n" + string)
            for job_id in self._asked - set(info):
                info[job_id] = {"JobID": job_id, "State": "LEFT_QUEUE", "NodeList": "",
                                "Reason": "no longer listed by squeue (finished > MinJobAge ago)"}
            return info

    return SqueueInfoWatcher


def slurm_reason(job) -> str:
    """``Slurm job <id> <STATE> (reason <Reason>)`` from ``job``'s watcher (no new poll)."""
    try:
        info = job.watcher.get_info(job.job_id, mode="cache")
    except Exception:  # pragma: no cover - a watcher without info
        info = {}
    state = info.get("State") or "UNKNOWN"
    text = f"Slurm job {job.job_id} {state}"
    reason = info.get("Reason")
    if reason and reason != "None":
        text += f" (reason {reason})"
    return text


def _last_line(text: str | None) -> str:
    lines = [ln.strip() for ln in (text or "").splitlines() if ln.strip()]
    return lines[-1] if lines else ""


class SlurmLauncher(_UpstreamSlurmLauncher):
    """hydra-submitit-launcher's SlurmLauncher with :class:`SqueueInfoWatcher` polling and
    jobs without a result recorded as failed (module docstring)."""

    def __init__(self, **params: tp.Any) -> None:
        poll = params.pop("poll", "auto")
        if poll not in POLL_MODES:
            raise ValueError(f"hydra.launcher.poll={poll} is invalid: expected one of "
                             f"{', '.join(POLL_MODES)}")
        self.poll = poll
        super().__init__(**params)

    # ------------------------------------------------------------------ submission
    def _executor(self):
        """The AutoExecutor of the upstream launcher, with its parameters."""
        import submitit

        params = self.params
        init_params = {"folder": params["submitit_folder"]}
        specific_init_keys = {"max_num_timeout"}
        init_params.update(**{f"{self._EXECUTOR}_{x}": y for x, y in params.items()
                              if x in specific_init_keys})
        init_keys = specific_init_keys | {"submitit_folder"}
        executor = submitit.AutoExecutor(cluster=self._EXECUTOR, **init_params)
        baseparams = set(OmegaConf.structured(BaseQueueConf).keys())
        executor.update_parameters(**{x if x in baseparams else f"{self._EXECUTOR}_{x}": y
                                      for x, y in params.items() if x not in init_keys})
        return executor

    def _watcher(self):
        """The squeue watcher, or None for submitit's own sacct watcher."""
        if self.poll == "sacct" or (self.poll == "auto" and accounting_enabled() is True):
            return None
        return squeue_watcher(delay_s=60)

    def launch(self, job_overrides: tp.Sequence[tp.Sequence[str]],
               initial_job_idx: int) -> tp.Sequence[JobReturn]:
        assert self.config is not None
        assert len(job_overrides) > 0
        executor = self._executor()
        log.info(f"Submitit '{self._EXECUTOR}' sweep output dir : {self.config.hydra.sweep.dir}")
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        sweep_dir.mkdir(parents=True, exist_ok=True)
        if "mode" in self.config.hydra.sweep:
            os.chmod(sweep_dir, mode=int(str(self.config.hydra.sweep.mode), 8))
        job_params: list[tp.Any] = []
        for idx, overrides in enumerate(job_overrides, start=initial_job_idx):
            log.info(f"\t#{idx} : {' '.join(filter_overrides(overrides))}")
            job_params.append((list(overrides), "hydra.sweep.dir", idx, f"job_id_for_{idx}",
                               Singleton.get_state()))
        started = time.time()
        jobs = executor.map_array(self, *zip(*job_params, strict=True))
        watcher = self._watcher()
        if watcher is not None:
            for job in jobs:  # this sweep's jobs only; submitit's shared watcher stays as it is
                job.watcher = watcher
                watcher.register_job(job.job_id)
        returns = []
        for (overrides, _, idx, _, _), job in zip(job_params, jobs, strict=True):
            try:
                ret = job.results()[0]
            except Exception as exc:  # UncompletedJobError / FailedJobError: no result
                ret = self._record_failed(job, idx, overrides, exc, started)
            self._name_time_limit(ret, job)
            returns.append(ret)
        return returns

    def _name_time_limit(self, ret: JobReturn, job) -> None:
        """A job stopped by submitit at Slurm's time-limit signal (``signal_delay_s`` before
        ``timeout_min``) raised submitit's ``UncompletedJobError: Job not requeued because:
        timed-out ...`` inside the harness, which recorded it as failed with that message; say
        in its metrics.json that this was the Slurm time limit."""
        import json

        from benchmarks.run import write_json_atomic

        try:
            mfile = Path(str(ret.hydra_cfg.hydra.runtime.output_dir)) / "metrics.json"
            metrics = json.loads(mfile.read_text())
        except Exception:  # no output dir or no readable metrics.json: nothing to name
            return
        message = str(metrics.get("message") or "")
        if not (metrics.get("status") == "failed" and message.startswith("UncompletedJobError")
                and "timed-out" in message):
            return

        metrics["message"] = (
            f"Slurm job {job.job_id}: time limit (hydra.launcher.timeout_min="
            f"{self.params.get('timeout_min')}): submitit stopped it at Slurm's signal "
            f"hydra.launcher.signal_delay_s={self.params.get('signal_delay_s')} s before the "
            f"limit ({message})")
        write_json_atomic(mfile, metrics)
        print(f"vmsctl: {metrics['message']} -> {mfile.parent}", file=sys.stderr, flush=True)

    # ------------------------------------------------------------------ a job without result
    def _job_config(self, idx: int, overrides: list[str], slurm_id: str) -> DictConfig:
        assert self.hydra_context is not None and self.config is not None
        cfg = self.hydra_context.config_loader.load_sweep_config(self.config, list(overrides))
        with open_dict(cfg.hydra.job):
            cfg.hydra.job.id = slurm_id
            cfg.hydra.job.num = idx
        return cfg

    def _record_failed(self, job, idx: int, overrides: list[str], exc: BaseException,
                       started: float) -> JobReturn:
        """Report ``job`` (no result) on stderr and record it as a failed job of the sweep."""
        from submitit.core.utils import FailedJobError

        if isinstance(exc, FailedJobError):  # the job's Python raised outside run_job
            trace = str(exc).split("----------------------")
            what = _last_line(trace[1] if len(trace) > 1 else str(exc))
            message = f"{slurm_reason(job)}: the job raised {what}"
        else:
            message = f"{slurm_reason(job)}: ended without a result"
            err = _last_line(job.stderr())
            if err:
                message += f"; last stderr line: {err}"
        message += f" (log: {job.paths.stderr})"
        cfg = self._job_config(idx, overrides, str(job.job_id))
        orig = HydraConfig.instance().cfg
        HydraConfig.instance().set_config(cfg)
        try:
            out_dir = Path(str(cfg.hydra.sweep.dir)) / str(cfg.hydra.sweep.subdir)
            with read_write(cfg.hydra.runtime), open_dict(cfg.hydra.runtime):
                cfg.hydra.runtime.output_dir = str(out_dir.absolute())
            task_cfg = copy.deepcopy(cfg)
            with read_write(task_cfg), open_dict(task_cfg):
                del task_cfg["hydra"]
            metrics = self._write_failed(out_dir, cfg, task_cfg, overrides, message, started)
        finally:
            if orig is not None:
                HydraConfig.instance().set_config(orig)
        print(f"vmsctl: job {idx}: {message}; recorded as failed -> {out_dir}",
              file=sys.stderr, flush=True)
        return JobReturn(overrides=list(overrides), cfg=task_cfg, hydra_cfg=cfg,
                         working_dir=os.getcwd(), task_name=str(cfg.hydra.job.name),
                         status=JobStatus.COMPLETED, _return_value=metrics)

    @staticmethod
    def _write_failed(out_dir: Path, cfg: DictConfig, task_cfg: DictConfig,
                      overrides: list[str], message: str, started: float) -> dict:
        """``out_dir``'s ``.hydra/`` (where the job never started) and a failed
        ``metrics.json``, unless the job wrote its own during this sweep."""
        import json

        from benchmarks.run import record_failed_job

        mfile = out_dir / "metrics.json"
        if mfile.is_file() and mfile.stat().st_mtime >= started:  # died after its result
            try:
                return json.loads(mfile.read_text())
            except (OSError, ValueError):
                pass
        hydra_dir = out_dir / str(cfg.hydra.output_subdir or ".hydra")
        if not (hydra_dir / "config.yaml").is_file():
            hydra_dir.mkdir(parents=True, exist_ok=True)
            OmegaConf.save(task_cfg, hydra_dir / "config.yaml")
            OmegaConf.save(OmegaConf.create({"hydra": cfg.hydra}), hydra_dir / "hydra.yaml")
            OmegaConf.save(cfg.hydra.overrides.task, hydra_dir / "overrides.yaml")
        try:
            container = OmegaConf.to_container(task_cfg, resolve=True)
        except Exception:  # an interpolation that does not resolve: record it unresolved
            container = OmegaConf.to_container(task_cfg, resolve=False)
        return record_failed_job(out_dir, container, message, list(overrides))
