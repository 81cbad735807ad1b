"""Nothing lost, nothing doubled (issue 28, item 5): a Monte Carlo study killed with SIGKILL
(the sweep's process, or one of its joblib workers) mid-study, then the same command again:
every seed x law is in the results exactly once (job dirs, the results dataset, the study's
tables), no job that had finished runs again (its files untouched, its skip line printed),
and the sweep prints its progress lines (benchmarks.sweep.progress)."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from cli_env import warnings_env

from vmsctl.jobs.results_db import results

ROOT = Path(__file__).resolve().parent.parent
LAWS, SEEDS = ("standard", "csma"), range(4)


def _args(tmp: Path) -> list[str]:
    """8 short Monte Carlo jobs (2 laws x 4 seeds) through joblib's 2 workers."""
    return ["-m", "experiment=montecarlo", f"controller={','.join(LAWS)}",
            f"seed=range(0,{len(SEEDS)})", "scenario.duration=0.4", "scenario.transient=0.1",
            "hydra/launcher=joblib", "+hydra.callbacks.aggregate.figures=false",
            f"hydra.sweep.dir={tmp / 'sweep'}", f"results.dir={tmp / 'results'}"]


def _env() -> dict:
    env = {k: v for k, v in os.environ.items()
           if k not in ("HYDRA_FULL_ERROR", "VMSCTL_NO_RESUME")}
    return warnings_env(env)


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (Linux /proc)."""
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                stat = (p / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(p.name))
    return out


def _finished(sweep: Path) -> dict[str, bytes]:
    return {f.parent.name: f.read_bytes() for f in sweep.glob("*/metrics.json")}


def _kill_after(args: list[str], n_done: int, sweep: Path, victim) -> subprocess.Popen:
    """Start the study, SIGKILL ``victim(proc)`` once ``n_done`` jobs have finished, wait
    until no process of the study is left (its own process group)."""
    p = subprocess.Popen([sys.executable, "-m", "benchmarks.run", *args], cwd=ROOT, env=_env(),
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    t0 = time.perf_counter()
    try:
        while (len(_finished(sweep)) < n_done and p.poll() is None
               and time.perf_counter() - t0 < 300):
            time.sleep(0.02)
        assert p.poll() is None, "the study ended before it could be killed"
        os.kill(victim(p), signal.SIGKILL)
        p.wait(timeout=120)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
        p.wait()
        deadline = time.perf_counter() + 60  # orphaned workers end on their own: wait
        while _group_alive(p.pid) and time.perf_counter() < deadline:
            time.sleep(0.1)
    assert not _group_alive(p.pid), "a worker of the killed study kept running"
    return p


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
        return True
    except ProcessLookupError:
        return False


def _rerun_and_check(args: list[str], tmp: Path, done: dict[str, bytes]) -> str:
    sweep = tmp / "sweep"
    assert 0 < len(done) < 8 and not (sweep / "montecarlo.csv").exists()
    r = subprocess.run([sys.executable, "-m", "benchmarks.run", *args], cwd=ROOT, env=_env(),
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    skipped = sorted(Path(x.split("-> ")[-1]).name for x in r.stdout.splitlines()
                     if "] skip (result exists" in x)
    assert skipped == sorted(done)  # every finished job skipped, nothing else
    for n, b in done.items():
        assert (sweep / n / "metrics.json").read_bytes() == b  # not recomputed
    pairs = []
    for f in sweep.glob("*/metrics.json"):
        m = json.loads(f.read_text())
        assert m["status"] == "ok" and m["callback"] == "compiled"
        pairs.append((m["controller"], m["provenance"]["config"]["seed"]))
    want = sorted((law, s) for law in LAWS for s in SEEDS)
    assert sorted(pairs) == want  # each seed x law once among the job dirs
    rows = results(tmp / "results")
    assert sorted(zip(rows.controller, rows.seed.astype(int), strict=True)) == want
    runs = pd.read_csv(sweep / "montecarlo_runs.csv")
    assert sorted(zip(runs.controller, runs.seed.astype(int), strict=True)) == want
    st = pd.read_csv(sweep / "stats.csv")
    assert set(st.n) == {len(SEEDS)}
    lines = re.findall(r"^\[sweep\] (\d+)% \((\d+)/8 runs\) .* runs/min, ETA .*$", r.stderr,
                       flags=re.M)
    assert lines and lines[-1][:2] == ("100", "8")
    assert len({p for p, _ in lines}) == len(lines)  # one line per percent
    return r.stdout


@pytest.mark.parametrize("victim", ["sweep", "worker"])
def test_killed_study_completes_with_each_run_once(tmp_path, victim):
    """SIGKILL of the sweep's process (its workers end with it) or of one joblib worker
    (the sweep then fails) after 3 of 8 jobs; the same command completes the study."""
    args = _args(tmp_path)

    def pick(p: subprocess.Popen) -> int:
        if victim == "sweep":
            return p.pid
        kids = []
        deadline = time.perf_counter() + 30
        while not kids and time.perf_counter() < deadline:
            kids = [k for k in _children(p.pid) if _children(k) == []]
        return max(kids)  # a worker (loky's resource tracker is the first child)

    _kill_after(args, 3, tmp_path / "sweep", pick)
    done = _finished(tmp_path / "sweep")
    _rerun_and_check(args, tmp_path, done)
