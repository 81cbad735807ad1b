"""The Python front door (issues 25.6, 29.2): ``import vmsctl`` is cheap and exports the public
API; ``vmsctl.run`` takes the command line's overrides and gives what the command line gives
(the same metrics, the same one-line errors); ``vmsctl.sweep`` expands Hydra's sweep syntax."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from cli_env import pythonwarnings

import vmsctl
from vmsctl.jobs.api import expand
from vmsctl.jobs.jobfiles import METRIC_KEYS

ROOT = Path(__file__).resolve().parent.parent
TINY = ["scenario.duration=0.3", "scenario.transient=0.1"]
HEAVY = ("hydra", "omegaconf", "mujoco", "numpy", "numba", "pandas")


def _cli(args, tmp_path=None):
    env = dict(os.environ, PYTHONWARNINGS=pythonwarnings(), PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "benchmarks.run", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=240)


def test_import_vmsctl_is_cheap_and_exports_the_api():
    code = (f"import sys, vmsctl; print([m for m in {HEAVY!r} if m in sys.modules]); "
            "print(sorted(vmsctl.__all__))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=60)
    loaded, names = r.stdout.strip().splitlines()
    assert loaded == "[]", loaded  # nothing heavy until a name is used
    for name in ("Experiment", "run_experiment", "register_law", "HierarchicalLaw", "Task",
                 "TaskStack", "load_plant", "run", "sweep", "results", "ConfigError"):
        assert repr(name) in names
    for name in vmsctl.__all__:
        if name == "results" and not any(importlib.util.find_spec(m) for m in (
                "vmsctl.results", "vmsctl.jobs.results_db")):
            continue  # the results dataset's module is not on this branch
        assert getattr(vmsctl, name) is not None
    assert vmsctl.Experiment is importlib.import_module("vmsctl.sim.experiment").Experiment
    assert vmsctl.register_law is importlib.import_module("vmsctl.control.laws").register_law
    with pytest.raises(AttributeError, match="no attribute 'nosuch'"):
        vmsctl.nosuch  # noqa: B018
    assert (ROOT / "vmsctl" / "py.typed").is_file()


def test_run_gives_what_the_command_line_gives(tmp_path):
    over = ["plant=uvms", "controller=csma", "scenario=uvms_short", *TINY]
    r = vmsctl.run(*over)
    assert set(METRIC_KEYS) <= set(r.metrics) and r.status == "ok"
    assert isinstance(r.timeseries, pd.DataFrame) and len(r.timeseries) > 10
    assert "t" in r.timeseries.columns
    assert r.config.plant.name == "uvms" and r.config.scenario.name == "uvms_short"
    assert isinstance(r.warnings, list) and r.output_dir is None
    assert r.metrics["overrides"] == over
    cli = _cli([*over, f"hydra.run.dir={tmp_path}"])
    assert cli.returncode == 0, cli.stderr[-2000:]
    m = json.loads((tmp_path / "metrics.json").read_text())
    for k in ("pos_mean_cm", "pos_max_cm", "ori_mean", "energy_thrusters", "energy_joints"):
        assert r.metrics[k] == m[k], k  # the same experiment, bit for bit
    assert r.metrics["provenance"]["config_sha256"] == m["provenance"]["config_sha256"]


@pytest.mark.parametrize("bad", [["plant=nosuch"], ["controller.kpp=3"], ["sim.timestep=abc"],
                                 ["controller.name=nosuch"], ["controller.gain_set=nosuch"],
                                 ["scenario.duration=-1"]])
def test_run_errors_are_the_command_lines_lines(bad, tmp_path):
    with pytest.raises(vmsctl.ConfigError) as e:
        vmsctl.run(*TINY, *bad)
    key = bad[0].split("=", 1)[0]
    assert e.value.key in (key, key.split(".")[0])
    cli = _cli([*TINY, *bad, f"hydra.run.dir={tmp_path}"])
    assert cli.returncode == 2
    assert cli.stderr.strip().splitlines()[-1] == f"vmsctl: error: ConfigError: {e.value}"


def test_run_writes_the_job_files_into_output_dir(tmp_path):
    r = vmsctl.run("scenario=short", *TINY, output_dir=tmp_path / "job")
    assert r.output_dir == tmp_path / "job"
    m = json.loads((tmp_path / "job" / "metrics.json").read_text())
    assert m["pos_mean_cm"] == r.metrics["pos_mean_cm"] and m["output_dir"] == str(r.output_dir)
    ts = pd.read_csv(tmp_path / "job" / "timeseries.csv.gz")
    assert len(ts) == len(r.timeseries)


def test_run_with_output_dir_adds_its_row_to_the_results_dataset(tmp_path):
    rdir = tmp_path / "results"
    r = vmsctl.run("scenario=short", *TINY, f"results.dir={rdir}", output_dir=tmp_path / "job")
    rows = vmsctl.results(rdir)
    assert len(rows) == 1
    assert rows["pos_mean_cm"].iloc[0] == r.metrics["pos_mean_cm"]
    assert rows["controller"].iloc[0] == r.metrics["controller"]
    vmsctl.run("scenario=short", *TINY, f"results.dir={rdir}")  # no output_dir: no row
    assert len(vmsctl.results(rdir)) == 1


def test_sweep_expansion_follows_hydra():
    swept, jobs = expand(["controller=standard,csma", "plant=aiauv,uvms", "seed=3"])
    assert swept == ["controller", "plant"]
    assert [[t for t, _ in j] for j in jobs] == [
        ["controller=standard", "plant=aiauv", "seed=3"],
        ["controller=standard", "plant=uvms", "seed=3"],
        ["controller=csma", "plant=aiauv", "seed=3"],
        ["controller=csma", "plant=uvms", "seed=3"]]
    swept, jobs = expand(["experiment=table2", "seed=range(0,2)"])  # hydra.sweeper.params
    assert swept == ["controller", "seed"] and len(jobs) == 8
    assert [v for _, v in jobs[-1]] == ["csma", "table2", 1]
    swept, jobs = expand(["experiment=table2", "controller=smc,csma"])  # the argument wins
    assert len(jobs) == 2
    _, jobs = expand(["controller=glob(s*)"])
    assert [v for ((_, v),) in jobs] == ["smc", "sta", "standard"]
    with pytest.raises(vmsctl.ConfigError, match="interval"):
        expand(["controller.kp=interval(1,2)"])
    with pytest.raises(vmsctl.ConfigError, match="launcher"):
        vmsctl.sweep(["controller=csma"], launcher="nosuch")


def test_sweep_with_joblib_returns_a_frame_of_metrics(tmp_path):
    df = vmsctl.sweep(["controller=standard,csma", "plant=aiauv,uvms", *TINY],
                      launcher="joblib", output_dir=tmp_path)
    assert list(df.columns[:2]) == ["controller", "plant"] and len(df) == 4
    assert list(zip(df.controller, df.plant, strict=True)) == [
        ("standard", "aiauv"), ("standard", "uvms"), ("csma", "aiauv"), ("csma", "uvms")]
    assert (df.status == "ok").all() and df.pos_mean_cm.notna().all()
    one = vmsctl.run("controller=csma", "plant=uvms", *TINY)
    assert df.pos_mean_cm.iloc[3] == one.metrics["pos_mean_cm"]
    assert json.loads((tmp_path / "3" / "metrics.json").read_text())["controller"] == "csma"
    with pytest.raises(vmsctl.ConfigError) as e:  # every job is checked before any runs
        vmsctl.sweep(["plant=aiauv,nosuch", *TINY], output_dir=tmp_path / "bad")
    assert e.value.key == "plant" and not (tmp_path / "bad").exists()


def test_load_plant_by_name_and_path():
    p = vmsctl.load_plant("uvms")
    assert p.model.nv == 10 and p.path.endswith("uvms.xml")
    q = vmsctl.load_plant(str(ROOT / "mjcf" / "aiauv" / "aiauv.xml"))
    assert q.model.nv == 14
    with pytest.raises(vmsctl.ConfigError) as e:  # what plant.mjcf=... gives on the CLI
        vmsctl.load_plant(str(ROOT / "nosuch.xml"))
    assert e.value.key == "plant.mjcf"


def test_a_law_registered_in_this_process_runs_by_its_group_name():
    """``controller=<law>`` for a law registered here (a notebook's own law): the law's
    ``config_base`` gains (default csma's), no yaml file needed."""
    import numpy as np

    class HalfSat(vmsctl.HierarchicalLaw):
        name = "half_sat_inproc"

        def sliding_term(self, s):
            return 0.5 * np.clip(np.asarray(s) / self.eps, -1, 1)

    vmsctl.register_law(HalfSat)
    try:
        r = vmsctl.run("controller=half_sat_inproc", *TINY)
        assert r.metrics["controller"] == "half_sat_inproc" and r.status == "ok"
        assert r.config.controller.ks == 5.0  # csma's paper K'_s
        csma = vmsctl.run("controller=csma", *TINY)
        assert r.metrics["pos_mean_cm"] != csma.metrics["pos_mean_cm"]
    finally:
        vmsctl.LAWS.pop("half_sat_inproc", None)
