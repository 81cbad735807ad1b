"""Issue 25's speed ratios (item 3) and issue 28's ``montecarlo_runs_per_min`` (item 2), each
measured in one run of ``python -m benchmarks.perf --ratios``:

- ``job_over_loop``: the 20 s paper CSMA job end to end (``python -m benchmarks.run
  controller=csma``, process start to exit, best of 3) against the bare closed loop of the
  same job in this process (:class:`vmsctl.sim.experiment.Experiment` ``run()``, best of 3 after a
  warm-up): ``loop_s / job_s``, the job's speed as a fraction of the loop's (target >= 0.9);
- ``sweep_over_loops_<launcher>``: the Table 2 sweep's wall time (process start to exit)
  against the sum of its four jobs' own loop times (each job's ``wall_time`` in its
  ``metrics.json``, the same sweep): the basic launcher runs them one after the other (target
  <= 1.1); a parallel launcher's ratio is below 1 where its workers overlap;
- ``startup_over_imports``: the 0.1 s job's wall time (best of 3) against ``python -c "import
  numpy, mujoco, hydra"`` (best of 3; target <= 2);
- ``montecarlo_runs_per_min``: ``experiment=montecarlo`` with ``seed=range(0,S)`` (4 laws x S
  runs of the short scenario) through a launcher with W workers; ``montecarlo_over_bound`` is
  the sweep's wall time over N x (the jobs' mean loop time) / W (issue 28: <= 1.2).

All from :func:`measure` as one dict; the durations are options (a short report for tests).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: what ``startup_over_imports`` compares the CLI's start-up with
IMPORT_BASELINE = "import numpy, mujoco, hydra"


def best_wall(cmd: list[str], repeats: int, cwd: Path = ROOT) -> float:
    """The least wall time of ``repeats`` runs of ``cmd`` (stdout dropped; a failure raises)."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=cwd, check=True, stdout=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - t0)
    return best


def import_baseline_s(repeats: int = 3) -> float:
    """Wall seconds of ``python -c "import numpy, mujoco, hydra"``, best of ``repeats``."""
    return best_wall([sys.executable, "-c", IMPORT_BASELINE], repeats)


def cli_wall(duration: float, repeats: int = 3) -> float:
    """Wall seconds of ``python -m benchmarks.run controller=csma scenario.duration=...``
    (process start to exit, outputs written; the transient at most half the run), the best
    of ``repeats`` (as :func:`benchmarks.perf.measure.cli_wall`)."""
    with tempfile.TemporaryDirectory() as tmp:
        return best_wall([sys.executable, "-m", "benchmarks.run", "controller=csma",
                          f"scenario.duration={duration}",
                          f"scenario.transient={min(5.0, duration / 2)}", "quiet=true",
                          f"hydra.run.dir={tmp}/job"], repeats)


def bare_loop_s(duration: float, repeats: int = 3) -> float:
    """The closed loop of the paper's CSMA job (``duration`` s) in this process, outside the
    command line: the least ``metrics['wall_time']`` of ``repeats`` runs after a warm-up."""
    from vmsctl.sim.experiment import Experiment

    Experiment(paper_job_conf(0.05, 0.0)).run()
    return min(float(Experiment(paper_job_conf(duration, min(5.0, duration / 2))).run()
                     .metrics["wall_time"]) for _ in range(repeats))


def paper_job_conf(duration: float, transient: float):
    """The paper's CSMA job (the defaults of :class:`vmsctl.config.ExperimentConf`), quiet,
    with ``duration`` and ``transient``."""
    from vmsctl.config import ExperimentConf

    c = ExperimentConf()
    c.quiet = True
    c.sim.progress_every = 0.0
    c.scenario.duration, c.scenario.transient = duration, transient
    return c


def sweep_run(overrides: list[str], launcher: str) -> dict:
    """One multirun of ``python -m benchmarks.run -m <overrides>`` through ``launcher`` into a
    temporary dir: ``wall_s`` (process start to exit), ``loops_s`` (every job's own
    ``wall_time``), ``n`` (jobs with a ``metrics.json``) and their statuses."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "benchmarks.run", "-m", *overrides, "quiet=true",
               f"hydra.sweep.dir={tmp}", f"hydra/launcher={launcher}"]
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        jobs = [json.loads(f.read_text()) for f in sorted(Path(tmp).glob("*/metrics.json"))]
    return {"wall_s": wall, "loops_s": [float(j.get("wall_time") or 0.0) for j in jobs],
            "n": len(jobs), "statuses": sorted({str(j.get("status")) for j in jobs})}


def table2_sweep(launcher: str, duration: float) -> dict:
    """The Table 2 sweep through ``launcher`` at ``scenario.duration=duration``:
    :func:`sweep_run` plus ``sum_loops_s`` and ``ratio`` = wall / sum of loops."""
    r = sweep_run(["experiment=table2", f"scenario.duration={duration}",
                   f"scenario.transient={min(5.0, duration / 2)}"], launcher)
    r["sum_loops_s"] = sum(r["loops_s"])
    r["ratio"] = r["wall_s"] / r["sum_loops_s"] if r["sum_loops_s"] else None
    return r


def montecarlo(launcher: str, seeds: int, workers: int) -> dict:
    """``experiment=montecarlo seed=range(0,seeds)`` through ``launcher`` with ``workers``
    workers: runs per minute and the wall time over N x (mean loop time) / workers."""
    over = ["experiment=montecarlo", f"seed=range(0,{seeds})"]
    if launcher != "basic":
        over.append(f"hydra.launcher.n_jobs={workers}")
    r = sweep_run(over, launcher)
    n = r["n"]
    mean_loop = sum(r["loops_s"]) / n if n else math.nan
    bound = n * mean_loop / (workers if launcher != "basic" else 1)
    return {"launcher": launcher, "runs": n, "workers": workers, "wall_s": r["wall_s"],
            "mean_loop_s": mean_loop, "bound_s": bound, "statuses": r["statuses"],
            "runs_per_min": 60.0 * n / r["wall_s"], "over_bound": r["wall_s"] / bound}


def measure(job_duration: float = 20.0, sweep_duration: float = 20.0,
            launchers: tuple[str, ...] = ("basic", "joblib"), mc_seeds: int = 0,
            mc_launcher: str = "joblib", mc_workers: int = 2, repeats: int = 3) -> dict:
    """Every ratio of the module docstring in one run (``sweep_duration`` 0 or ``mc_seeds`` 0
    skips that part)."""
    rep: dict = {"job_duration_s": job_duration}
    rep["bare_loop_s"] = bare_loop_s(job_duration, repeats)
    rep["cli_job_wall_s"] = cli_wall(job_duration, repeats)
    rep["job_over_loop"] = rep["bare_loop_s"] / rep["cli_job_wall_s"]
    rep["import_baseline_s"] = import_baseline_s(repeats)
    rep["cli_startup_s"] = cli_wall(0.1, repeats)
    rep["startup_over_imports"] = rep["cli_startup_s"] / rep["import_baseline_s"]
    if sweep_duration > 0:
        rep["sweep_duration_s"] = sweep_duration
        for launcher in launchers:
            s = table2_sweep(launcher, sweep_duration)
            rep[f"sweep_wall_s_{launcher}"] = s["wall_s"]
            rep[f"sweep_sum_loops_s_{launcher}"] = s["sum_loops_s"]
            rep[f"sweep_over_loops_{launcher}"] = s["ratio"]
    if mc_seeds > 0:
        mc = montecarlo(mc_launcher, mc_seeds, mc_workers)
        rep["montecarlo"] = mc
        rep["montecarlo_runs_per_min"] = mc["runs_per_min"]
        rep["montecarlo_over_bound"] = mc["over_bound"]
    return rep
