"""A single run through Hydra's Compose API (benchmarks/single_run.py) writes what
``@hydra.main``'s run mode writes (``--run`` still takes that way): the same .hydra/ files but
for the job dir, the same metrics and time series; flags and mode overrides are not eligible."""

from __future__ import annotations

import gzip
import json
import os
import subprocess
import sys
from pathlib import Path

from cli_env import warnings_env

from benchmarks.single_run import eligible

ROOT = Path(__file__).resolve().parent.parent
ARGS = ["controller=csma", "scenario.duration=0.3", "scenario.transient=0.1", "quiet=true"]
_PLACE = ("wall_time", "rtf", "first_step_s", "provenance", "output_dir")


def _run(args, out: Path) -> subprocess.CompletedProcess:
    env = warnings_env({k: v for k, v in os.environ.items()
                        if k not in ("HYDRA_FULL_ERROR", "VMSCTL_NO_RESUME", "MUJOCO_GL")})
    r = subprocess.run([sys.executable, "-m", "benchmarks.run", *args, f"hydra.run.dir={out}"],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    return r


def test_eligible_only_for_overrides():
    assert eligible(["controller=csma", "+tracking=mlflow", "hydra.run.dir=x"])
    for argv in (["-m", "controller=a,b"], ["--cfg", "job"], ["--run"], ["-cp", "/x"],
                 ["hydra.mode=MULTIRUN"], ["+hydra.searchpath=[pkg://x]"], ["--info"]):
        assert not eligible(argv), argv


def test_the_compose_path_writes_what_hydra_main_writes(tmp_path):
    composed, main = tmp_path / "composed", tmp_path / "main"
    _run(ARGS, composed)
    _run(["--run", *ARGS], main)
    for f in ("config.yaml", "hydra.yaml", "overrides.yaml"):
        assert (composed / ".hydra" / f).read_text().replace(str(composed), "DIR") \
            == (main / ".hydra" / f).read_text().replace(str(main), "DIR"), f
    ma, mb = (json.loads((d / "metrics.json").read_text()) for d in (composed, main))
    assert ma["status"] == "ok" and ma["overrides"] == ARGS
    assert {k: v for k, v in ma.items() if k not in _PLACE} \
        == {k: v for k, v in mb.items() if k not in _PLACE}
    with gzip.open(composed / "timeseries.csv.gz") as fa, \
            gzip.open(main / "timeseries.csv.gz") as fb:
        assert fa.read() == fb.read()
    assert (composed / "run.log").is_file() and (main / "run.log").is_file()
