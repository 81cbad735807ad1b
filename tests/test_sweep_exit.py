"""The exit status of a multirun (issue 27 item 6; benchmarks/sweep/exit_status.py): failed jobs are
named on one line and the sweep exits 1; diverged and lost runs are results (exit 0) unless
``hydra.callbacks.aggregate.fail_on_diverged=true``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from benchmarks.sweep import exit_status as sweep_exit

ROOT = Path(__file__).resolve().parent.parent


def _job(root: Path, n: int, status: str, message: str = "", overrides=()) -> None:
    d = root / str(n)
    (d / ".hydra").mkdir(parents=True)
    (d / ".hydra" / "config.yaml").write_text("{}\n")
    (d / "metrics.json").write_text(json.dumps({"status": status, "message": message,
                                                "overrides": list(overrides)}))


def test_verdict_names_failed_jobs_and_counts_diverged_only_on_request(tmp_path):
    _job(tmp_path, 0, "ok")
    _job(tmp_path, 1, "failed", "ConfigError: controller.kp=-1 is invalid", ["controller.kp=-1"])
    _job(tmp_path, 2, "diverged", "task error 11 > sim.max_error=10 at t=1 s")
    _job(tmp_path, 10, "lost", "lost: ...")
    (tmp_path / "3" / ".hydra").mkdir(parents=True)  # never wrote its metrics
    (tmp_path / "3" / ".hydra" / "config.yaml").write_text("{}\n")
    st = sweep_exit.job_statuses(tmp_path)
    assert [(j, s) for j, s, _, _ in st] == [("0", "ok"), ("1", "failed"), ("2", "diverged"),
                                             ("3", "missing"), ("10", "lost")]
    code, lines = sweep_exit.verdict(st)
    assert code == 1
    assert lines[0] == ("vmsctl: 2 of 5 jobs failed: job 1 (controller.kp=-1): ConfigError: "
                        "controller.kp=-1 is invalid; job 3: no readable metrics.json")
    assert lines[1].startswith("vmsctl: 1 of 5 jobs diverged, results, exit 0")
    assert lines[2].startswith("vmsctl: 1 of 5 jobs lost, results, exit 0")
    ok_only = [s for s in st if s[1] not in ("failed", "missing")]
    assert sweep_exit.verdict(ok_only)[0] == 0
    assert sweep_exit.verdict(ok_only, fail_on_diverged=True)[0] == 1
    assert sweep_exit.verdict([s for s in st if s[1] == "ok"], True) == (0, [])


def _sweep(tmp_path: Path, *over: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "benchmarks.run", "-m", "controller=standard", "scenario=short",
           "scenario.duration=0.6", "scenario.transient=0.3", "quiet=true",
           f"hydra.sweep.dir={tmp_path}", "+hydra.callbacks.aggregate.figures=false", *over]
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)


def test_sweep_with_a_failed_job_exits_1_and_names_it(tmp_path):
    r = _sweep(tmp_path / "f", "sim.timestep=0.001,1.0")
    assert r.returncode == 1, r.stderr[-2000:]
    line = [x for x in r.stderr.splitlines() if x.startswith("vmsctl: 1 of 2 jobs failed")]
    assert line and "job 1 (sim.timestep=1.0)" in line[0], r.stderr[-2000:]
    assert (tmp_path / "f" / "table2.csv").is_file()  # the table is still written


def test_diverged_runs_exit_0_unless_fail_on_diverged(tmp_path):
    r = _sweep(tmp_path / "d", "sim.max_ori_error=0.01,0.99")
    assert r.returncode == 0, r.stderr[-2000:]
    assert "vmsctl: 1 of 2 jobs diverged, results, exit 0" in r.stderr
    r = _sweep(tmp_path / "d", "sim.max_ori_error=0.01,0.99",
               "hydra.callbacks.aggregate.fail_on_diverged=true")
    assert r.returncode == 1, r.stderr[-2000:]
    assert "vmsctl: 1 of 2 jobs diverged, counted as failures" in r.stderr
