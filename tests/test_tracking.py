"""``+tracking=mlflow`` (issue 29.5): each job of a sweep is one MLflow run in the sweep's
experiment, read back with MLflow's client from a real ``mlflow server`` this test starts on
127.0.0.1 (a free port; torn down after, its start waited for at most 300 s); a server that is
down makes the job warn, not fail; ``vmsctl.run`` logs to a local SQLite store."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
from cli_env import pythonwarnings

mlflow = pytest.importorskip("mlflow", reason="MLflow is the extra [track] (in [test])")
from mlflow.tracking import MlflowClient  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
TINY = ["scenario.duration=0.3", "scenario.transient=0.1"]
START_WAIT_S = 300  # a loaded 2-core machine took 98 s (22 s of it importing MLflow)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """A real MLflow tracking server on 127.0.0.1 (SQLite store, artifacts proxied)."""
    d = tmp_path_factory.mktemp("mlflow_server")
    port = _free_port()
    log = open(d / "server.log", "wb")  # noqa: SIM115 - closed when the server has ended
    proc = subprocess.Popen(
        [sys.executable, "-m", "mlflow", "server", "--host", "127.0.0.1", "--port", str(port),
         "--backend-store-uri", f"sqlite:///{d / 'mlflow.db'}",
         "--artifacts-destination", str(d / "artifacts"), "--workers", "1"],
        stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + START_WAIT_S
    try:
        while True:
            with contextlib.suppress(OSError):
                with urllib.request.urlopen(f"{url}/health", timeout=2) as r:
                    if r.status == 200:
                        break
            if proc.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"mlflow server did not start in {START_WAIT_S} s: "
                            f"{(d / 'server.log').read_text()[-2000:]}")
            time.sleep(0.5)
        yield url
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
        log.close()


def _run(args, timeout=300):
    env = dict(os.environ, PYTHONWARNINGS=pythonwarnings(), MPLBACKEND="Agg", PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "benchmarks.run", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


def test_a_sweep_logs_one_run_per_job_to_a_real_server(server, tmp_path):
    sweep = tmp_path / "sweep"
    r = _run(["-m", "controller=standard,csma", *TINY, "+tracking=mlflow",
              f"tracking.uri={server}", f"hydra.sweep.dir={sweep}"])
    assert r.returncode == 0, r.stderr[-3000:]
    client = MlflowClient(tracking_uri=server)
    exp = client.get_experiment_by_name(str(sweep.resolve()))
    assert exp is not None
    runs = {run.data.params["controller.name"]: run
            for run in client.search_runs([exp.experiment_id])}
    assert set(runs) == {"standard", "csma"}
    for i in (0, 1):
        m = json.loads((sweep / str(i) / "metrics.json").read_text())
        run = runs[m["controller"]]
        assert m["tracking"]["run_id"] == run.info.run_id and run.info.status == "FINISHED"
        assert run.data.metrics["pos_mean_cm"] == pytest.approx(m["pos_mean_cm"], rel=1e-12)
        assert run.data.params["plant.name"] == "aiauv"
        assert run.data.params["scenario.duration"] == "0.3"
        assert run.data.tags["vmsctl.status"] == "ok"
        assert run.data.tags["vmsctl.config_sha256"] == m["provenance"]["config_sha256"]
        names = {a.path for a in client.list_artifacts(run.info.run_id)}
        assert {"metrics.json", "timeseries.csv.gz", "hydra"} <= names
        logged = Path(client.download_artifacts(run.info.run_id, "metrics.json", str(tmp_path)))
        assert json.loads(logged.read_text())["pos_mean_cm"] == m["pos_mean_cm"]
        assert not any("tracking" in w for w in m.get("warnings") or [])


def test_a_server_that_is_down_makes_the_job_warn_not_fail(tmp_path):
    port = _free_port()  # nothing listens there
    t0 = time.monotonic()
    r = _run(["scenario=short", *TINY, "+tracking=mlflow", f"tracking.uri=http://127.0.0.1:{port}",
              "tracking.timeout_s=2", f"hydra.run.dir={tmp_path}"], timeout=180)
    assert r.returncode == 0, r.stderr[-3000:]
    assert time.monotonic() - t0 < 150
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["status"] == "ok" and "tracking" not in m
    warn = [w for w in m["warnings"] if w.startswith("tracking: not logged to MLflow")]
    assert len(warn) == 1 and f"127.0.0.1:{port}" in warn[0]
    assert f"vmsctl: warning: {warn[0]}" in r.stderr
    assert (tmp_path / "timeseries.csv.gz").stat().st_size > 0


def test_vmsctl_run_logs_to_a_local_sqlite_store(tmp_path):
    import vmsctl

    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    r = vmsctl.run("scenario=short", *TINY, "+tracking=mlflow", f"tracking.uri={uri}",
                   "tracking.experiment=front-door", output_dir=tmp_path / "job")
    assert "tracking" in r.metrics, r.metrics["warnings"]
    rec = r.metrics["tracking"]
    client = MlflowClient(tracking_uri=uri)
    run = client.get_run(rec["run_id"])
    assert client.get_experiment(run.info.experiment_id).name == "front-door"
    assert run.data.metrics["pos_mean_cm"] == r.metrics["pos_mean_cm"]
    assert (tmp_path / "mlartifacts").is_dir()  # artifacts beside the database
    on_disk = json.loads((tmp_path / "job" / "metrics.json").read_text())
    assert on_disk["tracking"]["run_id"] == rec["run_id"]


def test_tracking_settings_without_a_backend_are_an_error(tmp_path):
    r = _run(["scenario=short", *TINY, "tracking.uri=sqlite:///x.db", f"hydra.run.dir={tmp_path}"])
    assert r.returncode == 2
    assert ("ConfigError: tracking.uri='sqlite:///x.db' is invalid: expected a tracking backend "
            "to go with it: add +tracking=mlflow") in r.stderr
