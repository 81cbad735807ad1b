"""Log a finished job to MLflow: one MLflow run per job, the sweep as the experiment
(docs/tracking.md).

What a job logs (:func:`log_job`): its resolved config as params (dotted keys, ``hydra`` left
out; lists as their text), its numeric metrics (``pos_mean_cm``, ``energy_thrusters``, ...,
finite numbers only), tags (``status``, ``controller``, ``plant``, ``scenario``, ``output_dir``,
``config_sha256``, ``git_commit``) and its files as artifacts: ``metrics.json``,
``timeseries.csv.gz``, Hydra's ``.hydra/*.yaml`` and any figure or video in the job dir
(``.png``, ``.pdf``, ``.svg``, ``.mp4``, ``.gif``, ``.webp``); ``frames.npz`` (raw state for
rendering) is left out.

Where (:func:`settings`): ``tracking.uri`` (default ``sqlite:///<working dir>/mlflow.db``,
one database for every sweep started there, its artifacts in ``mlartifacts/`` beside it), the
experiment ``tracking.experiment`` (default: the sweep dir, absolute, for a multirun;
``vmsctl`` for a single run). A tracking server's HTTP requests get
``MLFLOW_HTTP_REQUEST_TIMEOUT=tracking.timeout_s`` and
``MLFLOW_HTTP_REQUEST_MAX_RETRIES=tracking.retries`` (unless those variables are set), so a
server that is down costs seconds, not MLflow's default of minutes of retries.

Logging never fails a job: :func:`track` turns any error into a warning line that the caller
adds to the job's ``warnings`` (so it is in ``metrics.json``) and prints on stderr.
"""

from __future__ import annotations

import contextlib
import math
import os
from pathlib import Path

__all__ = ["settings", "log_job", "track", "http_limits", "flat_params", "numeric_metrics",
           "ARTIFACT_SUFFIXES", "experiment_id"]

#: files of a job dir logged as artifacts besides metrics.json, the time series and .hydra/
ARTIFACT_SUFFIXES = (".png", ".pdf", ".svg", ".mp4", ".gif", ".webp")
_MAX_PARAM_CHARS = 6000  # MLflow's limit on a param value (MLflow 2.x/3.x)
_BATCH = 100  # MLflow's limit on params per log_batch request


def settings(tracking: dict | None, multirun_dir: str | None = None) -> dict:
    """The resolved tracking settings of a job's ``tracking`` config node: ``uri``,
    ``experiment``, ``timeout_s``, ``retries``, ``artifacts``, ``artifact_location``."""
    t = dict(tracking or {})
    uri = t.get("uri") or f"sqlite:///{Path.cwd() / 'mlflow.db'}"
    experiment = t.get("experiment") or (str(Path(multirun_dir).resolve()) if multirun_dir
                                         else "vmsctl")
    location = None
    if uri.startswith("sqlite:///"):
        location = (Path(uri.removeprefix("sqlite:///")).resolve().parent / "mlartifacts").as_uri()
    return {"uri": uri, "experiment": experiment, "timeout_s": int(t.get("timeout_s", 10)),
            "retries": int(t.get("retries", 0)), "artifacts": bool(t.get("artifacts", True)),
            "artifact_location": location}


@contextlib.contextmanager
def http_limits(s: dict):
    """MLflow's HTTP timeout and retries for this block, where the user did not set them."""
    env = {"MLFLOW_HTTP_REQUEST_TIMEOUT": str(s["timeout_s"]),
           "MLFLOW_HTTP_REQUEST_MAX_RETRIES": str(s["retries"])}
    added = [k for k in env if k not in os.environ]
    os.environ.update({k: env[k] for k in added})
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


def flat_params(config: dict, prefix: str = "") -> dict[str, str]:
    """``config`` flattened to dotted keys with string values (lists as their text, cut to
    MLflow's 6000 characters); ``hydra`` left out."""
    out: dict[str, str] = {}
    for k, v in config.items():
        if not prefix and k == "hydra":
            continue
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            out.update(flat_params(v, key + "."))
        else:
            out[key] = str(v)[:_MAX_PARAM_CHARS]
    return out


def numeric_metrics(metrics: dict) -> dict[str, float]:
    """The finite numbers of ``metrics`` (top level; booleans as 0/1)."""
    out = {}
    for k, v in metrics.items():
        if isinstance(v, bool):
            out[k] = float(v)
        elif isinstance(v, int | float) and math.isfinite(v):
            out[k] = float(v)
    return out


def experiment_id(client, s: dict) -> str:
    """The id of experiment ``s["experiment"]``, created where missing (another process may
    create it at the same time: then its id is read back)."""
    from mlflow.exceptions import MlflowException

    exp = client.get_experiment_by_name(s["experiment"])
    if exp is not None:
        return exp.experiment_id
    try:
        return client.create_experiment(s["experiment"], artifact_location=s["artifact_location"])
    except MlflowException:
        exp = client.get_experiment_by_name(s["experiment"])
        if exp is None:
            raise
        return exp.experiment_id


def _tags(metrics: dict, config: dict, out_dir: Path | None) -> dict[str, str]:
    prov = metrics.get("provenance") or {}
    tags = {"status": metrics.get("status"), "controller": metrics.get("controller"),
            "plant": (config.get("plant") or {}).get("name"),
            "scenario": (config.get("scenario") or {}).get("name"),
            "output_dir": None if out_dir is None else str(out_dir),
            "config_sha256": prov.get("config_sha256"),
            "git_commit": (prov.get("git") or {}).get("commit")}
    return {f"vmsctl.{k}": str(v) for k, v in tags.items() if v is not None}


def _files(out_dir: Path) -> list[tuple[Path, str | None]]:
    """(file, artifact subdir) of a job dir to log."""
    files = [(out_dir / n, None) for n in ("metrics.json", "timeseries.csv.gz")]
    files += [(p, None) for p in sorted(out_dir.iterdir()) if p.suffix in ARTIFACT_SUFFIXES]
    files += [(p, "hydra") for p in sorted((out_dir / ".hydra").glob("*.yaml"))]
    return [(p, a) for p, a in files if p.is_file()]


def log_job(s: dict, run_name: str, config: dict, metrics: dict,
            out_dir: Path | None) -> dict:
    """Log one job as an MLflow run (raises what MLflow raises). Returns ``{"uri",
    "experiment", "experiment_id", "run_id"}``."""
    from mlflow.entities import Metric, Param
    from mlflow.tracking import MlflowClient

    with http_limits(s):
        client = MlflowClient(tracking_uri=s["uri"])
        exp_id = experiment_id(client, s)
        tags = {"mlflow.runName": run_name, **_tags(metrics, config, out_dir)}
        run = client.create_run(exp_id, run_name=run_name, tags=tags)
        rid = run.info.run_id
        try:
            params = [Param(k, v) for k, v in flat_params(config).items()]
            for i in range(0, len(params), _BATCH):
                client.log_batch(rid, params=params[i:i + _BATCH])
            now = int(run.info.start_time)
            client.log_batch(rid, metrics=[Metric(k, v, now, 0) for k, v in
                                           numeric_metrics(metrics).items()])
            if s["artifacts"] and out_dir is not None:
                for path, sub in _files(out_dir):
                    client.log_artifact(rid, str(path), artifact_path=sub)
        except BaseException:
            client.set_terminated(rid, status="FAILED")
            raise
        client.set_terminated(rid, status="FINISHED")
    return {"uri": s["uri"], "experiment": s["experiment"], "experiment_id": exp_id,
            "run_id": rid}


def track(tracking: dict | None, run_name: str, config: dict, metrics: dict,
          out_dir: Path | None, multirun_dir: str | None = None) -> tuple[dict | None, str | None]:
    """:func:`log_job` that never raises: ``(record, None)`` when logged, ``(None, warning)``
    when not (MLflow missing, the server down or refusing, ...)."""
    s = settings(tracking, multirun_dir)
    try:
        return log_job(s, run_name, config, metrics, out_dir), None
    except ImportError as exc:
        return None, (f"tracking: not logged to MLflow ({exc}; install the extra: "
                      "pip install -e '.[track]')")
    except Exception as exc:  # noqa: BLE001 - a tracking failure must not fail the job
        text = "; ".join(p.strip() for p in str(exc).splitlines() if p.strip())[:300]
        return None, f"tracking: not logged to MLflow at {s['uri']} ({type(exc).__name__}: {text})"
