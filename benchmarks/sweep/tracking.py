"""``+tracking=mlflow``: a Hydra callback that logs every job of ``benchmarks.run`` to MLflow
(:mod:`vmsctl.jobs.tracking` does the logging; conf/tracking/mlflow.yaml; docs/tracking.md).

- ``on_multirun_start`` (the launching process): the sweep's experiment is created (or found)
  once, before parallel workers would race to create it and to set up a new SQLite database;
- ``on_job_end`` (the job's own process, a joblib or submitit worker too): the job's
  ``metrics.json`` (written by :func:`benchmarks.run.run_job`) is logged with its resolved config,
  its metrics and its files as one MLflow run; the record (``uri``, ``experiment_id``,
  ``run_id``) is added to ``metrics.json`` as ``tracking``. A resumed job that already holds a
  record for the same URI is not logged twice.

A tracking failure (MLflow not installed, the server down) never fails the job: the job's files
are written as always, and a ``tracking: not logged ...`` line is added to its ``warnings`` in
``metrics.json`` and printed on stderr. A single run that exits with an error (invalid input,
status failed) is not logged: Hydra calls no job-end callback after ``sys.exit``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from hydra.experimental.callback import Callback
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from vmsctl.jobs import tracking
from vmsctl.jobs.jobfiles import write_json_atomic

__all__ = ["MlflowCallback"]


def _sweep_dir(config: DictConfig) -> str | None:
    hc = config.get("hydra")
    if hc is None or hc.get("mode") != RunMode.MULTIRUN:
        return None
    return str(hc.sweep.dir)


def _tracking_node(config: DictConfig) -> dict:
    node = OmegaConf.select(config, "tracking", default=None)
    return {} if node is None else OmegaConf.to_container(node, resolve=True)


def _run_name(config: DictConfig, metrics: dict) -> str:
    num = OmegaConf.select(config, "hydra.job.num", default=None)
    over = " ".join(metrics.get("overrides") or []) or str(metrics.get("controller"))
    return f"{num}: {over}" if num is not None and _sweep_dir(config) else over


def _warn(line: str) -> None:
    print(f"vmsctl: warning: {line}", file=sys.stderr, flush=True)


class MlflowCallback(Callback):
    """Log each job to MLflow (see the module docstring). Holds no client: Hydra pickles its
    callbacks into launcher workers."""

    def on_multirun_start(self, config: DictConfig, **kwargs) -> None:
        s = tracking.settings(_tracking_node(config), _sweep_dir(config))
        try:
            from mlflow.tracking import MlflowClient

            with tracking.http_limits(s):
                tracking.experiment_id(MlflowClient(tracking_uri=s["uri"]), s)
        except Exception as exc:  # noqa: BLE001 - each job warns again in its metrics.json
            _warn(f"tracking: MLflow at {s['uri']} not ready ({type(exc).__name__}: "
                  f"{str(exc).splitlines()[0][:200] if str(exc) else ''}); the jobs run and "
                  "warn")

    def on_job_end(self, config: DictConfig, job_return, **kwargs) -> None:
        out_dir = Path(config.hydra.runtime.output_dir)
        f = out_dir / "metrics.json"
        try:
            metrics = json.loads(f.read_text())
        except (OSError, ValueError):
            return  # the job wrote no result (it died): nothing to log
        node = _tracking_node(config)
        sweep_dir = _sweep_dir(config)
        old = metrics.get("tracking") or {}
        if old.get("run_id") and old.get("uri") == tracking.settings(node, sweep_dir)["uri"]:
            return  # a resumed job, logged when it ran
        cfg = (metrics.get("provenance") or {}).get("config") or {}
        record, warning = tracking.track(node, _run_name(config, metrics), cfg, metrics,
                                         out_dir, sweep_dir)
        if warning is not None:
            _warn(warning)
            metrics["warnings"] = [*(metrics.get("warnings") or []), warning]
        else:
            metrics["tracking"] = record
        write_json_atomic(f, metrics)
