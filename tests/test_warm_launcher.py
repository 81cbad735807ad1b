"""``hydra/launcher=warm`` (hydra_plugins/vmsctl_launcher/warm_launcher.py): a sweep's jobs in
warm worker processes give the basic launcher's results; a failing job is reported; a worker
that dies fails its job only; neither ``kill -9`` nor Ctrl-C of the sweep leaves a worker."""

from __future__ import annotations

import gzip
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_env import warnings_env

ROOT = Path(__file__).resolve().parent.parent
ARGS = ["scenario.duration=0.3", "scenario.transient=0.1", "quiet=true",
        "+hydra.callbacks.aggregate.figures=false"]
#: keys of metrics.json that name the run's timing or place, not its result
_PLACE = ("wall_time", "rtf", "first_step_s", "provenance", "output_dir", "overrides")

#: a Hydra app of its own: job x writes its pid to x.pid, sleeps ``nap`` s, and kills its own
#: process where x == die
APP = '''
import os, signal, time
from dataclasses import dataclass
import hydra
from hydra.core.config_store import ConfigStore

@dataclass
class Conf:
    x: int = 0
    die: int = -1
    nap: float = 0.0
    out: str = "."

ConfigStore.instance().store(name="app", node=Conf)

def record(out_dir, container, message, overrides):
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(container["out"], f"{container['x']}.failed"), "w") as fh:
        fh.write(message)
    return {"status": "failed", "message": message}

@hydra.main(config_path=None, config_name="app", version_base="1.3")
def main(cfg):
    with open(os.path.join(cfg.out, f"{cfg.x}.pid"), "w") as fh:
        fh.write(str(os.getpid()))
    time.sleep(cfg.nap)
    if cfg.x == cfg.die:
        os.kill(os.getpid(), signal.SIGKILL)
    return cfg.x * 10

if __name__ == "__main__":
    main()
'''


def _env() -> dict:
    env = {k: v for k, v in os.environ.items()
           if k not in ("HYDRA_FULL_ERROR", "VMSCTL_NO_RESUME", "MUJOCO_GL")}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    return warnings_env(env)


def _sweep(args, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "benchmarks.run", "-m", *args], cwd=ROOT,
                          env=_env(), capture_output=True, text=True, timeout=600, **kw)


def _result(d: Path) -> tuple[dict, bytes]:
    m = json.loads((d / "metrics.json").read_text())
    with gzip.open(d / "timeseries.csv.gz") as fh:
        return {k: v for k, v in m.items() if k not in _PLACE}, fh.read()


def test_a_warm_sweep_gives_the_basic_launchers_results_and_reports_a_failed_job(tmp_path):
    laws = "standard,smc,csma"
    basic = _sweep([f"controller={laws}", *ARGS, f"hydra.sweep.dir={tmp_path / 'basic'}"])
    warm = _sweep([f"controller={laws}", *ARGS, "hydra/launcher=warm",
                   f"hydra.sweep.dir={tmp_path / 'warm'}"])
    assert basic.returncode == warm.returncode == 0, warm.stderr[-3000:]
    for i, law in enumerate(laws.split(",")):
        b, w = _result(tmp_path / "basic" / str(i)), _result(tmp_path / "warm" / str(i))
        assert w[0]["controller"] == law and w[0]["status"] == "ok"
        assert w[0]["callback"] == "compiled"
        assert w == b and len(w[1]) > 1000
    assert (tmp_path / "warm" / "table2.csv").read_text() \
        == (tmp_path / "basic" / "table2.csv").read_text().replace("basic", "warm")
    # a job with invalid input fails alone, is recorded and named, and fails the sweep (exit 1)
    bad = _sweep(["controller=csma", "scenario.duration=0.3,0.05", "scenario.transient=0.1",
                  "quiet=true", "+hydra.callbacks.aggregate.figures=false",
                  "hydra/launcher=warm", f"hydra.sweep.dir={tmp_path / 'bad'}"])
    assert bad.returncode == 1, bad.stderr[-3000:]
    ok, failed = (json.loads((tmp_path / "bad" / str(i) / "metrics.json").read_text())
                  for i in (0, 1))
    assert ok["status"] == "ok" and failed["status"] == "failed"
    assert "scenario.duration=0.05" in failed["message"]


def _app(tmp_path: Path, *args: str, **kw):
    (tmp_path / "app.py").write_text(APP)
    cmd = [sys.executable, str(tmp_path / "app.py"), "-m", *args, f"out={tmp_path}",
           "hydra/launcher=warm", f"hydra.sweep.dir={tmp_path / 'sweep'}"]
    return cmd, dict(cwd=tmp_path, env=_env(), **kw)


def test_a_dead_worker_fails_its_job_only_and_workers_stay_warm(tmp_path):
    cmd, kw = _app(tmp_path, "x=1,2,3,4,5", "die=2", "nap=0.3",
                   "hydra.launcher.record_failed=app:record")
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, **kw)
    assert r.returncode == 0, r.stderr[-3000:]
    # the job that kills its worker twice (once in the sweep, once run alone) is recorded as
    # failed; every other job ran to its end
    assert (tmp_path / "2.failed").read_text().startswith(
        "RuntimeError: worker process died while running the job (x=2")
    assert not any((tmp_path / f"{x}.failed").exists() for x in (1, 3, 4, 5))
    assert all((tmp_path / f"{x}.pid").is_file() for x in (1, 2, 3, 4, 5))
    # four jobs in two workers: each worker runs several
    for f in tmp_path.glob("*.pid"):
        f.unlink()
    cmd, kw = _app(tmp_path, "x=1,2,3,4", "nap=0.5")
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, **kw)
    assert r.returncode == 0, r.stderr[-3000:]
    pids = {int((tmp_path / f"{x}.pid").read_text()) for x in (1, 2, 3, 4)}
    assert len(pids) <= 2 and os.getpid() not in pids
    # without record_failed the dead worker's job is a failed JobReturn: Hydra stops with it
    for f in tmp_path.glob("*.pid"):
        f.unlink()
    cmd, kw = _app(tmp_path, "x=1,2", "die=2")
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, **kw)
    assert r.returncode != 0 and "worker process died while running the job" in r.stderr


def _gone(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return True
    return state in ("Z", "X")  # a zombie has ended (its parent reaps it)


def _wait(cond, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.1)
    return cond()


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGINT])
def test_killing_or_interrupting_the_sweep_leaves_no_worker(tmp_path, how):
    cmd, kw = _app(tmp_path, "x=1,2,3", "nap=60")
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, **kw)
    try:
        assert _wait(lambda: len(list(tmp_path.glob("*.pid"))) == 2, 120), "no job started"
        workers = [int(f.read_text()) for f in tmp_path.glob("*.pid")]
        assert proc.pid not in workers and not any(_gone(p) for p in workers)
        proc.send_signal(how)
        assert proc.wait(timeout=20) != 0  # well before the 60 s jobs end
        assert _wait(lambda: all(_gone(p) for p in workers), 10), workers
    finally:
        if proc.poll() is None:
            proc.kill()


def test_expected_jobs_counts_the_basic_sweepers_jobs_with_public_parsing():
    from omegaconf import OmegaConf

    from benchmarks.sweep.aggregate import expected_jobs

    def conf(params, task, target="hydra._internal.core_plugins.basic_sweeper.BasicSweeper"):
        return OmegaConf.create({"hydra": {"sweeper": {"_target_": target, "params": params},
                                           "overrides": {"task": task}}})

    assert expected_jobs(conf({"controller": "a,b,c,d"}, ["x=1"])) == 4
    assert expected_jobs(conf({"controller": "a,b"}, ["x=1,2,3", "y=[1,2]"])) == 6
    assert expected_jobs(conf({"seed": "range(0,10)", "controller": "a,b,c,d"},
                              ["seed=range(0,25)"])) == 100  # the command line wins
    assert expected_jobs(conf({"a": "1,2"}, [], "hydra_plugins.other.Sweeper")) is None
    assert expected_jobs(conf({}, ["x=glob(*)"])) is None
