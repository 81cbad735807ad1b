"""Reliability of the harness (benchmarks/run.py): bad input, divergence, sweep isolation,
atomic results, resume after a kill, provenance.

Every bad-input case runs the real CLI (``python -m benchmarks.run``) in a subprocess and checks
the exit code (2), that stderr is ONE line naming the key, the value and what is accepted, and
that there is no traceback (unless ``HYDRA_FULL_ERROR=1``). The subprocesses of the bad-input
cases run concurrently (module fixture ``bad_runs``) to keep the module fast.
"""

from __future__ import annotations

import gzip
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd
import pytest
from cli_env import warnings_env

from benchmarks import run as run_mod
from vmsctl import provenance
from vmsctl.errors import VmsctlError

ROOT = Path(__file__).resolve().parent.parent
TINY = ["scenario.duration=0.2", "scenario.transient=0.1", "quiet=true"]
#: a sweep of three jobs: ok (kp=3), invalid input (kp=-1), diverged (kp=1000)
MIXED = ["controller=csma", "controller.kp=3,-1,1000", "sim=sampled", "sim.timestep=0.01",
         "sim.control_rate=100", "sim.max_error=1", "scenario.duration=2",
         "scenario.transient=0.1", "quiet=true", "+hydra.callbacks.aggregate.figures=false"]
NO_FIGS = "+hydra.callbacks.aggregate.figures=false"


def _env(**extra: str) -> dict:
    env = {k: v for k, v in os.environ.items()
           if k not in ("HYDRA_FULL_ERROR", run_mod.NO_RESUME_ENV, run_mod._IMPLIED_FULL_ERROR)}
    return warnings_env(dict(env, **extra))


def _cli(args, env=None, timeout=120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "benchmarks.run", *args], cwd=ROOT,
                          env=env or _env(), capture_output=True, text=True, timeout=timeout)


# ---------------------------------------------------------------------------- tiny MJCFs
_TINY_VMS = """<mujoco model="tiny_vms">
  <worldbody>
    <body name="base">
      <freejoint/>
      <geom type="box" size=".2 .1 .1" mass="10"/>
      <site name="base"/>
      <site name="thr" pos="-.2 0 0"/>
      <body name="link" pos=".2 0 0">
        <joint name="j1" type="hinge" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 .2 0 0" size=".03" mass="1"/>
        <site name="ee" pos=".2 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="t1" site="thr" gear="1 0 0 0 0 0" ctrlrange="-10 10"/>
    <motor name="m1" joint="j1" ctrlrange="-1 1"/>
  </actuator>
  <keyframe><key name="c_shape"/></keyframe>
</mujoco>
"""
MJCFS = {
    "nofree": _TINY_VMS.replace("<freejoint/>", ""),
    "noee": _TINY_VMS.replace('site name="ee"', 'site name="tip"'),
    "noact": re.sub(r"<actuator>.*?</actuator>", "", _TINY_VMS, flags=re.S),
    "broken": "<mujoco><worldbody>\n<oops/></worldbody></mujoco>\n",
}

# ---------------------------------------------------------------------------- bad input
# (id, overrides, texts the one stderr line must contain); "{nofree}" etc: tiny MJCF paths
BAD_INPUT = [
    ("group_option", ["controller=pid"],
     ["ConfigError: controller=pid is invalid: expected one of csma, gsta, hydrodynamic, osc, "
      "osc_successive, smc, sta, standard, tpik"]),
    ("misspelt_key", ["controller.kpp=1"],
     ["ConfigError: controller.kpp=1 is not a config key: expected a key of controller (one of "
      "name, gain_set", "did you mean controller.kp?"]),
    ("resume_not_bool", ["+resume=maybe"],
     ["ConfigError: resume='maybe' is invalid: expected true or false"]),
    ("wrong_type", ["sim.timestep=abc"],
     ["ConfigError: sim.timestep=abc is invalid: expected a value of type float"]),
    ("unparsable", ["controller.kp=[1,2"],
     ["cannot parse the override 'controller.kp=[1,2'", "override grammar"]),
    ("kp_negative", ["controller.kp=-1"],
     ["ConfigError: controller.kp=-1 is invalid: expected a finite number > 0"]),
    ("kp_nan", ["controller.kp=nan"],
     ["ConfigError: controller.kp=nan is invalid: expected a finite number > 0"]),
    ("ks_zero_csma", ["controller.ks=0"],
     ["ConfigError: controller.ks=0 is invalid: expected a finite number > 0"]),
    ("ks_negative_standard", ["controller=standard", "controller.ks=-1"],
     ["ConfigError: controller.ks=-1 is invalid: expected a finite number >= 0"]),
    ("gain_count", ["controller.kp=[1,2]"],
     ["controller.kp=[1, 2]", "10 per-task entries"]),
    ("sv_tol_negative", ["controller.sv_tol=-1"],
     ["ConfigError: controller.sv_tol=-1.0 is invalid: expected a finite number > 0"]),
    ("duration_not_after_transient", ["scenario.duration=0.1"],
     ["ConfigError: scenario.duration=0.1 is invalid: expected a duration longer than "
      "scenario.transient=0.1 s"]),
    ("mjcf_missing", ["plant.mjcf=/nonexistent.xml"],
     ["ConfigError: plant.mjcf='/nonexistent.xml' is invalid: expected an existing MJCF file"]),
    ("mjcf_no_free_joint", ["plant.mjcf={nofree}"],
     ["PlantError: plant.mjcf='{nofree}' is not a usable vehicle-manipulator model; missing: "
      "exactly one free joint on the base body (found 0)"]),
    ("mjcf_no_ee_site", ["plant.mjcf={noee}"],
     ["PlantError: plant.mjcf='{noee}' is not a usable vehicle-manipulator model; missing: "
      "site 'ee' (the ee task site)"]),
    ("mjcf_no_actuators", ["plant.mjcf={noact}"],
     ["PlantError: plant.mjcf='{noact}' is not a usable vehicle-manipulator model; missing: "
      "thruster actuators (site transmission); joint motor actuators (joint transmission)"]),
    ("underdetermined", ["scenario.tasks=[ee_pose]"],
     ["TaskStackError: task stack dimension m=6 < d=14: Assumption 4 (m >= d) fails",
      "scenario.allow_underdetermined=true"]),
    ("disturbance_shape", ["disturbance.value=[1,2,3]"],
     ["ConfigError: disturbance.value=[1, 2, 3] is invalid: expected a finite scalar or a list "
      "of 14 numbers"]),
    ("control_rate_not_whole", ["sim=sampled", "sim.control_rate=300"],
     ["ConfigError: sim.control_rate=300.0 is invalid: expected a rate whose period is a whole "
      "multiple of sim.timestep=0.001 s"]),
    ("controller_name", ["controller.name=nosuch"],
     ["ConfigError: controller.name='nosuch' is invalid: expected one of ['csma', 'gsta', "
      "'hydrodynamic', 'osc', 'osc_successive', 'smc', 'sta', 'standard', 'tpik']"]),
    ("task_kind", ["scenario.tasks=[ee_pose,foo]"],
     ["ConfigError: scenario.tasks=['ee_pose', 'foo'] is invalid: expected task kinds from "
      "['ee_pose', 'base_pose', 'joints', 'ee_position', 'base_position'] (unknown: 'foo')"]),
    ("gain_set", ["controller.gain_set=nosuch"],
     ["ConfigError: controller.gain_set='nosuch' is invalid: expected one of the gain sets"]),
]
#: the same kind of cases, checked in-process (the same functions as the CLI, no subprocess)
BAD_INPUT_IN_PROCESS = [
    ("kp_zero", ["controller.kp=0"],
     ["ConfigError: controller.kp=0 is invalid: expected a finite number > 0"]),
    ("kd_negative", ["controller.kd=-2"],
     ["ConfigError: controller.kd=-2 is invalid: expected a finite number > 0"]),
    ("eps_zero", ["controller.eps=0"],
     ["ConfigError: controller.eps=0.0 is invalid: expected a finite number > 0"]),
    ("timestep_zero", ["sim.timestep=0"],
     ["ConfigError: sim.timestep=0.0 is invalid: expected a finite number > 0"]),
    ("duration_zero", ["scenario.duration=0"],
     ["ConfigError: scenario.duration=0.0 is invalid: expected a finite number > 0"]),
    ("integrator", ["sim.integrator=RK5"],
     ["ConfigError: sim.integrator='RK5' is invalid: expected one of ['RK4', 'Euler', "
      "'implicit', 'implicitfast']"]),
    ("launcher_option", ["hydra/launcher=nosuch"],
     ["hydra/launcher=nosuch is invalid: expected one of basic, joblib, submitit_local, "
      "submitit_slurm"]),
    ("misspelt_key_scenario", ["scenario.duratoin=3"],
     ["scenario.duratoin=3 is not a config key", "did you mean scenario.duration?"]),
    ("added_unknown_key", ["+foo=1"],
     ["ConfigError: foo=1 is not a config key: expected a key of the top level"]),
    ("resume_without_plus", ["resume=false"],
     ["resume=false is not a config key", "+resume=false"]),
    ("kp_inf", ["controller.kp=inf"],
     ["ConfigError: controller.kp=inf is invalid: expected a finite number > 0"]),
    ("kd_nan", ["controller.kd=nan"],
     ["ConfigError: controller.kd=nan is invalid: expected a finite number > 0"]),
    ("ks_zero_smc", ["controller=smc", "controller.ks=0"],
     ["ConfigError: controller.ks=0 is invalid: expected a finite number > 0"]),
    ("ks_inf_hydrodynamic", ["controller=hydrodynamic", "controller.ks=inf"],
     ["ConfigError: controller.ks=inf is invalid: expected a finite number >= 0"]),
    ("eps_nan", ["controller.eps=nan"],
     ["ConfigError: controller.eps=nan is invalid: expected a finite number > 0"]),
    # every shipped law has a tuned set on every shipped plant: a plant naming a set no law has
    ("gain_set_none_for_plant", ["controller=sta", "plant.tuned_gain_set=tuned_mars",
                                 "controller.gain_set=tuned"],
     ["ConfigError: controller.gain_set='tuned' is invalid: expected a gain set this law has "
      "on plant 'aiauv': one of ['paper', 'tuned_aiauv', 'tuned_space', 'tuned_uvms'] (no "
      "'tuned_mars' set"]),
    # a plant with no tuned sets (a user's own MJCF until benchmarks.tune.study made some)
    ("gain_set_tuned_on_untuned_plant", ["plant.tuned_gain_set=null", "controller.gain_set=tuned"],
     ["ConfigError: controller.gain_set='tuned' is invalid: expected a gain set this law has "
      "on plant 'aiauv': one of ['paper', 'space', 'space_capped', 'tuned_aiauv', "
      "'tuned_space', 'tuned_uvms', 'uvms'] (plant.tuned_gain_set is null: no tuned sets "
      "for this plant"]),
    ("sv_tol_inf", ["controller.sv_tol=inf"],
     ["ConfigError: controller.sv_tol=inf is invalid: expected a finite number > 0"]),
    ("timestep_negative", ["sim.timestep=-0.001"],
     ["ConfigError: sim.timestep=-0.001 is invalid: expected a finite number > 0"]),
    ("duration_negative", ["scenario.duration=-1"],
     ["ConfigError: scenario.duration=-1.0 is invalid: expected a finite number > 0"]),
    ("mjcf_does_not_compile", ["plant.mjcf={broken}"],
     ["PlantError: plant.mjcf='{broken}': MuJoCo cannot compile it: XML Error"]),
    ("seed_negative", ["seed=-1"],
     ["ConfigError: seed=-1 is invalid: expected a whole number >= 0"]),
]
#: what is accepted (exit 0): the boundary of a check above
ALLOWED = [
    ("ks_zero_standard", ["controller=standard", "controller.ks=0"]),
    ("underdetermined_allowed",
     ["scenario.tasks=[ee_pose]", "scenario.allow_underdetermined=true"]),
]


@pytest.fixture(scope="module")
def mjcf_paths(tmp_path_factory) -> dict[str, str]:
    d = tmp_path_factory.mktemp("mjcf")
    out = {}
    for name, text in MJCFS.items():
        (d / f"{name}.xml").write_text(text)
        out[name] = str(d / f"{name}.xml")
    return out


@pytest.fixture(scope="module")
def bad_runs(tmp_path_factory, mjcf_paths):
    """Every BAD_INPUT / ALLOWED case and the HYDRA_FULL_ERROR / multirun variants, run
    concurrently; id -> (CompletedProcess, run dir)."""
    base = tmp_path_factory.mktemp("bad")
    jobs = {}
    for cid, overrides in [(c[0], c[1]) for c in BAD_INPUT] + ALLOWED:
        args = [*TINY, *[o.format(**mjcf_paths) for o in overrides],
                f"hydra.run.dir={base / cid}"]
        jobs[cid] = (args, None, base / cid)
    full = _env(HYDRA_FULL_ERROR="1")
    jobs["full_error_job"] = ([*TINY, "controller.kp=-1", f"hydra.run.dir={base / 'fe1'}"],
                              full, base / "fe1")
    jobs["full_error_compose"] = ([*TINY, "controller.kpp=1"], full, None)
    jobs["multirun_compose"] = (["-m", *TINY, "controller=csma,pid",
                                 f"hydra.sweep.dir={base / 'mr'}"], None, base / "mr")

    def one(item):
        cid, (args, env, out) = item
        return cid, (_cli(args, env=env), out)

    with ThreadPoolExecutor(max_workers=max(2, (os.cpu_count() or 2))) as pool:
        return dict(pool.map(one, jobs.items()))


@pytest.mark.parametrize(("cid", "overrides", "texts"), BAD_INPUT, ids=[c[0] for c in BAD_INPUT])
def test_bad_input_is_one_line_and_exit_2(bad_runs, mjcf_paths, cid, overrides, texts):
    r, out = bad_runs[cid]
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    assert len(lines) == 1 and lines[0].startswith("vmsctl: error: "), r.stderr
    for text in texts:
        assert text.format(**mjcf_paths) in lines[0], lines[0]
    assert r.stdout.strip() == ""  # nothing ran, nothing to summarise
    # a job that got as far as its dir records the failure; nothing was simulated
    if (out / "metrics.json").is_file():
        m = json.loads((out / "metrics.json").read_text())
        assert m["status"] == "failed" and m["message"] == lines[0][len("vmsctl: error: "):]
        assert not (out / "timeseries.csv.gz").exists()


@pytest.fixture(scope="module")
def hydra_ctx():
    from hydra import initialize_config_dir

    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3",
                               job_name="test_reliability"):
        yield


def _in_process_error(overrides: list[str]) -> str:
    """The line the CLI would print for ``overrides``, from the same functions, in-process."""
    from hydra import compose
    from hydra.errors import ConfigCompositionException, OverrideParseException

    try:
        cfg = compose(config_name="config", overrides=overrides)
    except (ConfigCompositionException, OverrideParseException) as exc:
        return "vmsctl: error: " + run_mod.describe_hydra_error(exc, overrides)
    try:
        container = run_mod._resolve(cfg)
        run_mod._resume_enabled(container)
        run_mod.build_experiment(container)
    except run_mod._BuildError as exc:
        return "vmsctl: error: " + run_mod.error_message(exc.__cause__)
    except VmsctlError as exc:
        return "vmsctl: error: " + run_mod.error_message(exc)
    return ""


@pytest.mark.parametrize(("cid", "overrides", "texts"), BAD_INPUT_IN_PROCESS,
                         ids=[c[0] for c in BAD_INPUT_IN_PROCESS])
def test_bad_input_in_process(hydra_ctx, mjcf_paths, cid, overrides, texts):
    line = _in_process_error([*TINY, *[o.format(**mjcf_paths) for o in overrides]])
    assert line.startswith("vmsctl: error: ") and "\n" not in line, line
    for text in texts:
        assert text.format(**mjcf_paths) in line, line


def _without_laws_stored_here(line: str) -> str:
    """``line`` without the ``controller`` options this test process stored itself: a law
    registered by an earlier test without a yaml file (vmsctl.jobs.user_laws stores
    ``controller/<law>`` in Hydra's ConfigStore, which outlives the law's registration) is an
    option here and not in a fresh CLI process."""
    from hydra.core.config_store import ConfigStore

    yaml = {p.stem for p in (ROOT / "conf" / "controller").glob("*.yaml")}
    stored = {n.removesuffix(".yaml") for n in ConfigStore.instance().list("controller")}
    for name in sorted(stored - yaml):
        line = line.replace(f" {name}, ", " ").replace(f", {name} (", " (")
    return line


def test_in_process_check_agrees_with_the_cli(hydra_ctx, bad_runs, mjcf_paths):
    """The in-process helper prints what the CLI prints (so the in-process cases count)."""
    for cid, overrides, _ in BAD_INPUT:
        r, _ = bad_runs[cid]
        line = _in_process_error([*TINY, *[o.format(**mjcf_paths) for o in overrides]])
        assert _without_laws_stored_here(line) == r.stderr.strip(), cid


def test_unknown_group_option_lists_hydras_options(bad_runs):
    r, _ = bad_runs["group_option"]
    assert r.returncode != 0
    line = r.stderr.strip()
    for option in ("csma", "hydrodynamic", "smc", "standard"):
        assert option in line
    assert "schema_controller" not in line  # the schema entry is no option


@pytest.mark.parametrize(("cid", "overrides"), ALLOWED, ids=[c[0] for c in ALLOWED])
def test_boundary_values_are_accepted(bad_runs, cid, overrides):
    r, out = bad_runs[cid]
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "metrics.json").read_text())["status"] == "ok"


def test_hydra_full_error_reraises(bad_runs):
    r, out = bad_runs["full_error_job"]
    assert r.returncode != 0 and "Traceback" in r.stderr
    assert "ConfigError: controller.kp=-1 is invalid" in r.stderr
    assert json.loads((out / "metrics.json").read_text())["status"] == "failed"
    r, _ = bad_runs["full_error_compose"]
    assert r.returncode != 0 and "Traceback" in r.stderr
    assert "ConfigCompositionException" in r.stderr and "controller.kpp" in r.stderr


def test_multirun_composition_error_stops_before_any_job(bad_runs):
    r, out = bad_runs["multirun_compose"]
    assert r.returncode == 2 and "Traceback" not in r.stderr
    from vmsctl.jobs.user_laws import HOW_TO_REGISTER

    assert r.stderr.strip().splitlines() == [
        "vmsctl: error: ConfigError: controller=pid is invalid: expected one of csma, gsta, "
        "hydrodynamic, osc, osc_successive, smc, sta, standard, tpik (the options of config "
        f"group 'controller', Hydra: could not find 'controller/pid'); {HOW_TO_REGISTER}"]
    assert not list(out.glob("*/metrics.json"))  # Hydra composes every job before the first


# ---------------------------------------------------------------------------- divergence
def test_divergence_is_a_result(tmp_path):
    r = _cli(["controller=csma", "controller.kp=1000", "sim=sampled", "sim.timestep=0.01",
              "sim.control_rate=100", "sim.max_error=1", "scenario.duration=2",
              "scenario.transient=0.1", "quiet=true", f"hydra.run.dir={tmp_path}"])
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr and r.stdout.startswith("[csma] diverged:")
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["status"] == "diverged"
    assert m["message"].startswith("task error ") and "> sim.max_error=1.0 at t=" in m["message"]
    assert 0 < m["sim_time"] < 2.0  # stopped early
    ts = pd.read_csv(tmp_path / "timeseries.csv.gz")
    assert len(ts) >= 2 and ts["t"].iloc[-1] <= m["sim_time"]  # what was recorded is kept


# ---------------------------------------------------------------------------- isolation
def _table(sweep_dir: Path) -> pd.DataFrame:
    df = pd.read_csv(sweep_dir / "table2.csv")
    return df[df.source == "vmsctl"].reset_index(drop=True)


@pytest.mark.parametrize("launcher", ["basic", "joblib", "submitit_local"])
def test_sweep_isolation(tmp_path, launcher):
    """One job with invalid input and one diverging job stop neither each other nor the ok
    job, on every local launcher; the table lists all three with their status."""
    r = _cli(["-m", f"hydra/launcher={launcher}", *MIXED, f"hydra.sweep.dir={tmp_path}"],
             timeout=180)
    # the invalid job failed: the sweep names it and exits 1, the diverged one is a result
    assert r.returncode == 1, r.stdout + r.stderr
    assert "vmsctl: 1 of 3 jobs failed: job 1 (controller.kp=-1)" in r.stderr
    assert "vmsctl: 1 of 3 jobs diverged, results, exit 0" in r.stderr
    status = {}
    for num, kp in enumerate((3, -1, 1000)):
        m = json.loads((tmp_path / str(num) / "metrics.json").read_text())
        status[kp] = m["status"]
        assert m["provenance"]["config"]["controller"]["kp"] == kp
    assert status == {3: "ok", -1: "failed", 1000: "diverged"}
    assert (tmp_path / "0" / "timeseries.csv.gz").is_file()
    assert (tmp_path / "2" / "timeseries.csv.gz").is_file()  # the diverged job keeps its series
    assert not (tmp_path / "1" / "timeseries.csv.gz").exists()
    df = _table(tmp_path)
    assert list(df["controller.kp"]) == [3, -1, 1000]
    assert list(df.status) == ["ok", "failed", "diverged"]
    assert math.isfinite(df.pos_mean_cm[0]) and math.isnan(df.pos_mean_cm[1])
    assert "controller.kp=-1 is invalid" in df.message[1]
    assert "sim.max_error" in df.message[2]
    assert (tmp_path / "table2.md").read_text().count("diverged") >= 1
    assert "Traceback" not in r.stderr


# ---------------------------------------------------------------------------- atomic writes
class _Interrupted(BaseException):
    """Stands in for a kill in the middle of a write."""


def test_interrupted_write_leaves_old_file_intact(tmp_path, monkeypatch):
    target = tmp_path / "metrics.json"
    run_mod.write_json_atomic(target, {"status": "ok", "pos_mean_cm": 1.0})
    old = target.read_bytes()
    real_fdopen = os.fdopen

    class HalfWriter:
        def __init__(self, f):
            self.f = f

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

        def write(self, data):
            self.f.write(data[: len(data) // 2])
            self.f.flush()
            raise _Interrupted

    monkeypatch.setattr(run_mod.os, "fdopen", lambda fd, mode: HalfWriter(real_fdopen(fd, mode)))
    with pytest.raises(_Interrupted):
        run_mod.write_json_atomic(target, {"status": "ok", "pos_mean_cm": 2.0, "x": "y" * 1000})
    monkeypatch.undo()
    assert target.read_bytes() == old  # never truncated
    assert [p.name for p in tmp_path.iterdir()] == ["metrics.json"]  # no temporary left

    # no old file: a failed write leaves none at all
    fresh = tmp_path / "sub"
    fresh.mkdir()

    def boom(*a, **k):
        raise _Interrupted

    monkeypatch.setattr(run_mod.json, "dumps", boom)
    with pytest.raises(_Interrupted):
        run_mod.write_json_atomic(fresh / "metrics.json", {"status": "ok"})
    monkeypatch.undo()
    monkeypatch.setattr(run_mod.os, "replace", boom)
    with pytest.raises(_Interrupted):
        run_mod.write_json_atomic(fresh / "metrics.json", {"status": "ok"})
    assert list(fresh.iterdir()) == []


def test_job_killed_while_writing_keeps_the_old_metrics(tmp_path):
    """End to end: json.dump(s) raising while a job writes metrics.json over an old one."""
    old = {"status": "ok", "controller": "csma", "marker": "old"}
    (tmp_path / "metrics.json").write_text(json.dumps(old))
    code = ("import json, sys\n"
            "import benchmarks.run as r\n"
            "real = r.json.dumps\n"
            "def boom(obj, *a, **k):\n"
            "    if isinstance(obj, dict) and 'provenance' in obj:  # metrics.json only\n"
            "        raise KeyboardInterrupt('killed mid-write')\n"
            "    return real(obj, *a, **k)\n"
            "r.json.dumps = boom\n"
            "sys.argv[1:] = " + repr([*TINY, f"hydra.run.dir={tmp_path}"]) + "\n"
            "r.cli()\n")
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=_env(), capture_output=True,
                       text=True, timeout=120)
    assert p.returncode != 0 and "killed mid-write" in p.stderr, p.stderr
    assert (tmp_path / "timeseries.csv.gz").is_file()  # the run itself got to its end
    assert json.loads((tmp_path / "metrics.json").read_text()) == old
    assert not list(tmp_path.glob(".metrics.json.*"))


# ---------------------------------------------------------------------------- resume
RESUME_SWEEP = ["-m", "controller=csma", "controller.kp=3,4,5", *TINY, NO_FIGS]


def _skips(stdout: str) -> list[str]:
    return re.findall(r"skip \(result exists, config hash [0-9a-f]{12}, status ok\) -> (.*)",
                      stdout)


def _ran(stdout: str) -> list[str]:
    return re.findall(r"^\[csma\] ok: .* -> (.*)$", stdout, flags=re.M)


def test_resume_runs_only_the_missing_job(tmp_path):
    args = [*RESUME_SWEEP, f"hydra.sweep.dir={tmp_path}"]
    r1 = _cli(args)
    assert r1.returncode == 0, r1.stderr
    assert len(_ran(r1.stdout)) == 3 and not _skips(r1.stdout)
    before = {n: (tmp_path / n / "metrics.json").read_bytes() for n in "02"}
    (tmp_path / "1" / "metrics.json").unlink()
    (tmp_path / "table2.csv").unlink()
    t0 = time.perf_counter()
    r2 = _cli(args)
    wall2 = time.perf_counter() - t0
    assert r2.returncode == 0, r2.stderr
    assert _ran(r2.stdout) == [str(tmp_path / "1")]  # exactly one job simulated
    assert _skips(r2.stdout) == [str(tmp_path / "0"), str(tmp_path / "2")]
    for n, data in before.items():
        assert (tmp_path / n / "metrics.json").read_bytes() == data  # re-used, not rewritten
    df = _table(tmp_path)
    assert list(df["controller.kp"]) == [3, 4, 5] and list(df.status) == ["ok"] * 3
    # quiet is not part of the config hash; +resume=false re-runs (one job: kp=3 is job 0)
    one = [a if a != "controller.kp=3,4,5" else "controller.kp=3" for a in args]
    r3 = _cli([*one, "quiet=false"])
    assert _skips(r3.stdout) == [str(tmp_path / "0")], "quiet must not change the config hash"
    r4 = _cli([*one, "+resume=false"])
    assert _ran(r4.stdout) == [str(tmp_path / "0")] and not _skips(r4.stdout)
    print(f"resume re-run wall {wall2:.1f} s")


def test_resume_switches(monkeypatch):
    monkeypatch.delenv(run_mod.NO_RESUME_ENV, raising=False)
    assert run_mod._resume_enabled({"resume": True}) is True
    assert run_mod._resume_enabled({}) is True
    assert run_mod._resume_enabled({"resume": False}) is False
    c = {"resume": True, "seed": 0}
    run_mod._resume_enabled(c)
    assert c == {"seed": 0}  # popped: not part of the experiment
    for value in ("1", "true", "yes"):
        monkeypatch.setenv(run_mod.NO_RESUME_ENV, value)
        assert run_mod._resume_enabled({"resume": True}) is False
    monkeypatch.setenv(run_mod.NO_RESUME_ENV, "0")
    assert run_mod._resume_enabled({}) is True
    with pytest.raises(run_mod.ConfigError, match="resume='maybe' is invalid"):
        run_mod._resume_enabled({"resume": "maybe"})


def test_resume_reruns_failed_and_changed_jobs(tmp_path):
    """existing_result: a failed result, another hash or an unreadable file is not re-used."""
    chash = "a" * 64
    f = tmp_path / "metrics.json"
    assert run_mod.existing_result(tmp_path, chash) == (None, "no metrics.json")
    f.write_text('{"status": "ok", "provenance": {"config_sha2')  # truncated by hand
    assert run_mod.existing_result(tmp_path, chash)[0] is None
    f.write_text(json.dumps({"status": "failed", "provenance": {"config_sha256": chash}}))
    assert run_mod.existing_result(tmp_path, chash) == (None, "status 'failed'")
    f.write_text(json.dumps({"status": "ok", "provenance": {"config_sha256": "b" * 64}}))
    assert "config hash" in run_mod.existing_result(tmp_path, chash)[1]
    for status in ("ok", "diverged"):
        m = {"status": status, "provenance": {"config_sha256": chash}}
        f.write_text(json.dumps(m))
        assert run_mod.existing_result(tmp_path, chash) == (m, "")


def test_kill_9_then_rerun_completes(tmp_path):
    """A sweep (basic launcher, 3 jobs of about 3 s) killed with SIGKILL once the first
    metrics.json exists; the same command again completes it without recomputing job 0."""
    args = [sys.executable, "-m", "benchmarks.run", "-m", "controller=csma",
            "controller.kp=3,4,5", "scenario.duration=0.5", "scenario.transient=0.1",
            "quiet=true", NO_FIGS, f"hydra.sweep.dir={tmp_path}"]
    log = (tmp_path.parent / f"{tmp_path.name}-first.log").open("w")
    t0 = time.perf_counter()
    p = subprocess.Popen(args, cwd=ROOT, env=_env(), stdout=log, stderr=subprocess.STDOUT)
    first = tmp_path / "0" / "metrics.json"
    try:
        while not first.exists() and p.poll() is None and time.perf_counter() - t0 < 90:
            time.sleep(0.02)
        deadline = time.perf_counter() + 3  # let job 1 start: a job dir without a result
        while not (tmp_path / "1" / ".hydra").exists() and time.perf_counter() < deadline:
            time.sleep(0.02)
        assert p.poll() is None, "the sweep ended before it could be killed"
        os.kill(p.pid, signal.SIGKILL)
        t_kill = time.perf_counter() - t0
    finally:
        p.wait()
        log.close()
    assert p.returncode == -signal.SIGKILL
    assert not (tmp_path / "2" / "metrics.json").exists()
    job0 = first.read_bytes()
    json.loads(job0)
    t1 = time.perf_counter()
    r = _cli(args[3:], timeout=120)
    t_rerun = time.perf_counter() - t1
    assert r.returncode == 0, r.stdout + r.stderr
    assert _skips(r.stdout) == [str(tmp_path / "0")]
    assert _ran(r.stdout) == [str(tmp_path / "1"), str(tmp_path / "2")]
    assert first.read_bytes() == job0  # not recomputed
    for n in "012":
        m = json.loads((tmp_path / n / "metrics.json").read_text())
        assert m["status"] == "ok"
        with gzip.open(tmp_path / n / "timeseries.csv.gz") as fh:
            assert fh.read().startswith(b"t,")
    assert list(_table(tmp_path).status) == ["ok"] * 3
    print(f"killed after {t_kill:.1f} s; re-run {t_rerun:.1f} s\n{r.stdout}")


# ---------------------------------------------------------------------------- provenance
def test_provenance_in_every_metrics_json(tmp_path):
    import mujoco
    import numpy

    r = _cli([*TINY, "seed=7", f"hydra.run.dir={tmp_path}"])
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "metrics.json").read_text())
    p = m["provenance"]
    for key in ("config", "config_sha256", "versions", "git", "platform", "seed", "wall_time",
                "timestamp"):
        assert key in p, key
    cfg = p["config"]
    assert cfg["controller"]["kp"] == 3.0  # resolved, not an interpolation
    assert cfg["scenario"]["duration"] == 0.2 and cfg["seed"] == 7
    assert re.fullmatch(r"[0-9a-f]{64}", p["config_sha256"])
    assert p["config_sha256"] == provenance.config_hash(cfg)
    assert p["config_sha256"] == provenance.config_hash({**cfg, "quiet": not cfg["quiet"]})
    assert p["config_sha256"] != provenance.config_hash({**cfg, "seed": 8})
    v = p["versions"]
    assert v["vmsctl"] and v["mujoco"] == mujoco.__version__
    assert v["numpy"] == numpy.__version__
    assert v["python"] == ".".join(map(str, sys.version_info[:3]))
    if provenance.git_info() is not None:
        assert re.fullmatch(r"[0-9a-f]{40}", p["git"]["commit"])
        assert isinstance(p["git"]["dirty"], bool)
    else:
        assert p["git"] is None
    assert p["seed"] == 7
    assert isinstance(p["wall_time"], float) and p["wall_time"] > 0
    assert p["wall_time"] >= m["wall_time"] * 0.99  # the job's wall time includes the run's
