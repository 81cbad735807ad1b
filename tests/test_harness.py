"""Tests of the Hydra harness: conf/, benchmarks/run.py, benchmarks/sweep/aggregate.py, provenance.

Composition of every config-group option, schema rejection of misspelt keys and wrong types,
gain-set switching, and one tiny multirun through the real launcher machinery (a subprocess)
whose job files and aggregated table/figures are checked.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from cli_env import warnings_env
from figcheck import pdf_pages, png_colours
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf

import benchmarks
from benchmarks.run import METRIC_KEYS
from benchmarks.sweep.aggregate import LAW_ORDER, PAPER_TABLE2, TABLE_COLUMNS
from vmsctl import provenance
from vmsctl.config import ExperimentConf

ROOT = Path(__file__).resolve().parent.parent
CONF = ROOT / "conf"
TINY = ["scenario.duration=0.2", "scenario.transient=0.1"]
MIN_FIG_BYTES = 10_000

# group -> option -> expected values (dotted key within the group -> value)
EXPECTED = {
    "controller": {
        "standard": {"name": "standard", "kp": 1.2, "kd": 200.0, "ks": 0.0, "eps": 0.01},
        "hydrodynamic": {"name": "hydrodynamic", "kp": 1.2, "kd": 200.0, "ks": 0.0, "eps": 0.01},
        "smc": {"name": "smc", "kp": 3.0, "kd": 3.0, "ks": 5.0, "eps": 0.01},
        "csma": {"name": "csma", "kp": 3.0, "kd": 3.0, "ks": 5.0, "eps": 0.01},
        # the baselines (vmsctl.control.laws.baselines)
        "sta": {"name": "sta", "kp": 3.0, "kd": 3.0, "k1": 8.0, "k2": 4.0, "k3": 0.0},
        "gsta": {"name": "gsta", "kp": 3.0, "kd": 3.0, "k1": 8.0, "k2": 4.0, "k3": 0.2},
        "osc": {"name": "osc", "kp": 10.0, "kd": 6.3},
        "osc_successive": {"name": "osc_successive", "kp": 10.0, "kd": 6.3},
        "tpik": {"name": "tpik", "kp": 1.0, "kd": 5.0, "ki": 5.0, "dls_damping": 0.05},
    },
    "model_error": {
        "none": {"inertia_scale": 1.0, "coriolis_scale": 1.0},
        "paper": {"inertia_scale": 1.4, "coriolis_scale": 1.4},
        "random": {"kind": "random", "spread": 0.4, "static_spread": 0.02,
                   "inertia_scale": 1.0},
    },
    "disturbance": {
        "none": {"kind": "none"},
        "paper": {"kind": "constant", "value": 1.0},
        "step": {"kind": "step"},
        "sinusoid": {"kind": "sinusoid"},
        "noise": {"kind": "noise"},
        "current": {"kind": "current"},
        "waves": {"kind": "waves", "peak_period": 8.0, "gamma": 3.3},
        "current_field": {"kind": "current_field", "current_std": 0.05},
    },
    "scenario": {
        "paper": {"duration": 20.0, "transient": 5.0, "ee_period": 10.0},
        "short": {"duration": 7.0, "transient": 5.0, "ee_period": 10.0},
        "uvms": {"duration": 20.0, "transient": 5.0, "ee_amplitude": [0.05, 0.0, 0.0]},
        "uvms_short": {"duration": 4.0, "transient": 3.0},
        "space": {"duration": 20.0, "transient": 5.0, "ee_amplitude": [0.03, 0.0, 0.0],
                  "offset": [0.01, 0.01, 0.01], "ee_start": "rest"},
        "space_short": {"duration": 4.0, "transient": 3.0},
    },
    "sim": {
        "default": {"timestep": 0.001, "integrator": "RK4", "control": "callback"},
        "sampled": {"timestep": 0.001, "integrator": "RK4", "control": "sampled"},
    },
    "plant": {
        "aiauv": {"mjcf": "mjcf/aiauv/aiauv.xml", "quadratic_drag": True},
        "aiauv_linear": {"mjcf": "mjcf/aiauv/aiauv.xml", "quadratic_drag": False},
        "uvms": {"mjcf": "mjcf/uvms/uvms.xml", "keyframe": "work", "gain_set": "uvms"},
        "space": {"mjcf": "mjcf/space/space.xml", "keyframe": "work", "gain_set": "space"},
    },
    "sensing": {
        "exact": {"q_std": 0.0, "zeta_std": 0.0, "delay": 0},
        "noisy": {"q_std": 0.001, "zeta_std": 0.001, "delay": 0},
    },
}


@pytest.fixture(scope="module")
def hydra_ctx():
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3", job_name="test"):
        yield


def _compose(overrides=(), hydra_cfg=False):
    return compose(config_name="config", overrides=list(overrides),
                   return_hydra_config=hydra_cfg)


# ---------------------------------------------------------------------------- composition
def test_every_group_option_has_a_config_file():
    for group, options in EXPECTED.items():
        files = {p.stem for p in (CONF / group).glob("*.yaml")}
        assert files == set(options), group


@pytest.mark.parametrize(("group", "option"),
                         [(g, o) for g, opts in EXPECTED.items() for o in opts])
def test_compose_every_option(hydra_ctx, group, option):
    cfg = _compose([f"{group}={option}"])
    node = cfg[group]
    for key, value in EXPECTED[group][option].items():
        got = OmegaConf.select(node, key)
        assert got == pytest.approx(value) if isinstance(value, float) else got == value, key
    # the composed config is a valid ExperimentConf (what run_experiment gets)
    obj = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(ExperimentConf),
                                              OmegaConf.to_container(cfg, resolve=True)))
    assert isinstance(obj, ExperimentConf)


def test_defaults_are_the_paper_conditions_with_csma(hydra_ctx):
    cfg = _compose()
    assert cfg.controller.name == "csma"
    assert (cfg.model_error.inertia_scale, cfg.disturbance.value) == (1.4, 1.0)
    assert (cfg.scenario.duration, cfg.scenario.transient, cfg.sim.timestep) == (20.0, 5.0, 0.001)
    assert cfg.plant.quadratic_drag is True


def test_hydra_settings(hydra_ctx):
    h = _compose(hydra_cfg=True).hydra
    assert h.job.chdir is False
    assert h.run.dir.startswith("outputs/") and h.sweep.dir.startswith("multirun/")
    assert h.callbacks.aggregate._target_ == "benchmarks.sweep.aggregate.AggregateCallback"


def test_experiment_table2_sweeps_the_four_laws(hydra_ctx):
    cfg = _compose(["experiment=table2", "disturbance=none"], hydra_cfg=True)
    params = cfg.hydra.sweeper.params
    assert [s.strip() for s in params.controller.split(",")] == list(LAW_ORDER)
    assert cfg.model_error.name == "paper" and cfg.scenario.name == "paper"
    assert cfg.disturbance.name == "none"  # the command line still wins


@pytest.mark.parametrize(("launcher", "target"), [
    ("basic", "BasicLauncher"), ("joblib", "JoblibLauncher"),
    ("submitit_local", "LocalLauncher"), ("submitit_slurm", "SlurmLauncher"),
    ("warm", "WarmLauncher")])
def test_launchers_compose(hydra_ctx, launcher, target):
    h = _compose([f"hydra/launcher={launcher}"], hydra_cfg=True).hydra
    assert h.launcher._target_.endswith(target)
    if launcher in ("joblib", "warm"):
        assert h.launcher.n_jobs == 2
    if launcher == "warm":  # the harness's entry (benchmarks/__init__.py), not the plugin's
        assert h.launcher.warm_up == "benchmarks.sweep.warm:load_compiled"
        assert h.launcher.record_failed == "benchmarks.run:record_failed_job"


# ---------------------------------------------------------------------------- schema
@pytest.mark.parametrize("override", [
    "controller.kpp=1", "scenario.duratoin=3", "sim.timestep=abc", "plant.quadratic_drag=maybe",
    "seed=one", "controller=pid"])
def test_schema_rejects_bad_overrides(hydra_ctx, override):
    with pytest.raises(ConfigCompositionException):
        _compose([override])


def test_schema_is_the_experiment_conf(hydra_ctx):
    cfg = _compose()
    assert OmegaConf.get_type(cfg) is ExperimentConf
    assert OmegaConf.get_type(cfg.controller).__name__ == "ControllerConf"


# ---------------------------------------------------------------------------- gain sets
def test_gain_set_switching(hydra_ctx):
    for law in ("standard", "smc"):
        cfg = _compose([f"controller={law}"])
        paper = cfg.controller.gain_sets.paper
        assert (cfg.controller.kp, cfg.controller.kd, cfg.controller.ks) == (
            paper.kp, paper.kd, paper.ks)
        cfg = _compose([f"controller={law}", "+controller.gain_sets.mine={kp:2,kd:42,ks:7}",
                        "controller.gain_set=mine"])
        assert (cfg.controller.kp, cfg.controller.kd, cfg.controller.ks) == (2, 42, 7)
    cfg = _compose(["+controller.gain_sets.mine={kp:2,kd:42,ks:7}", "controller.gain_set=mine",
                    "controller.kp=5"])
    assert (cfg.controller.kp, cfg.controller.kd) == (5, 42)  # an explicit gain wins
    with pytest.raises(Exception, match="nosuch"):
        _compose(["controller.gain_set=nosuch"]).controller.kp  # noqa: B018


def _plants() -> dict:
    """plant name -> (its gain set, its tuned gain set) of conf/plant/*.yaml."""
    from vmsctl.config import PlantConf

    def load(stem: str) -> tuple:
        c = OmegaConf.load(CONF / "plant" / f"{stem}.yaml")
        base = [d for d in c.get("defaults", []) if isinstance(d, str)
                and (CONF / "plant" / f"{d}.yaml").exists()]  # a plant built on another one
        gs, ts = load(base[0]) if base else (PlantConf.gain_set, PlantConf.tuned_gain_set)
        return c.get("gain_set", gs), c.get("tuned_gain_set", ts)

    return {f.stem: load(f.stem) for f in (CONF / "plant").glob("*.yaml")}


def test_gain_sets_are_the_papers_one_per_new_plant_and_tuned():
    # `paper` (Section 6) for the AIAUV, one set per further plant (conf/plant/*.yaml with its
    # own `gain_set`, issue 12), and `tuned_<plant>` (benchmarks.tune.study on that plant, issue 14)
    # for the four laws of Table 1 on every plant: each tuned set is the best.yaml of its study,
    # kept next to it in benchmarks/tuned/<plant>-<law>/; `tuned` selects the plant's one
    # (plant.tuned_gain_set). The baselines (issue 13) have AIAUV gains (`paper`, tpik's
    # literature set `published`) and tuned sets where a study ran.
    from vmsctl.control.laws.baselines import BASELINE_LAWS

    plants = _plants()
    plant_sets = {gs for gs, _ in plants.values()}
    tuned_sets = {ts for _, ts in plants.values()}
    assert plant_sets == {"paper", "uvms", "space"}
    assert tuned_sets == {"tuned_aiauv", "tuned_uvms", "tuned_space"}
    selector = "${oc.select:controller.gain_sets.${plant.tuned_gain_set},null}"
    for f in (CONF / "controller").glob("*.yaml"):
        cfg = OmegaConf.load(f)
        raw = OmegaConf.to_container(cfg)
        sets = list(cfg.gain_sets)
        if f.stem in BASELINE_LAWS:
            assert sets[0] == "paper", f.name
            assert set(sets) <= {"paper", "published", "tuned"} | tuned_sets, f.name
        else:
            # plus the authority-capped variant of the space set (benchmarks.tune.plant_gains
            # --authority-cap; an option, not the plant's default)
            assert set(sets) == plant_sets | {"tuned", "space_capped"} | tuned_sets, f.name
            assert raw["gain_set"] == "${plant.gain_set}", f.name
        if "tuned" in sets:
            assert raw["gain_sets"]["tuned"] == selector, f.name
        # a study shipped in benchmarks/tuned/<plant>-<law>/ <=> the law's tuned_<plant> set
        studied = {f"tuned_{d.name.split('-', 1)[0]}"
                   for d in (ROOT / "benchmarks" / "tuned").glob(f"*-{f.stem}")
                   if d.name.split("-", 1)[1] == f.stem and (d / "best.yaml").exists()}
        assert set(sets) & tuned_sets == studied, f.name
        for name in set(sets) & tuned_sets:
            plant = name.removeprefix("tuned_")
            best = OmegaConf.load(ROOT / "benchmarks" / "tuned" / f"{plant}-{f.stem}" /
                                  "best.yaml")
            assert best.controller == f.stem and best.plant == plant, (f.name, name)
            assert raw["gain_sets"][name] == OmegaConf.to_container(best.gain_sets.tuned), \
                (f.name, name)


def test_tuned_selects_the_plants_tuned_set(hydra_ctx):
    plants = _plants()
    for law in ("standard", "csma", "gsta"):
        for plant, (_, tuned) in plants.items():
            cfg = _compose([f"controller={law}", f"plant={plant}", "controller.gain_set=tuned"])
            sets = OmegaConf.to_container(cfg.controller.gain_sets, resolve=True)
            if sets.get(tuned) is None:  # a law without a set for this plant: tuned is null
                assert sets["tuned"] is None, (law, plant)
                continue
            assert sets["tuned"] == sets[tuned], (law, plant)
            assert OmegaConf.to_container(cfg.controller, resolve=True)["kd"] == \
                sets[tuned]["kd"], (law, plant)


# ---------------------------------------------------------------------------- provenance
def test_provenance_record():
    cfg = {"b": [1, 2.5], "a": {"x": float("nan"), "y": "z"}}
    p = provenance.collect(cfg, 3, 1.5)
    assert p["seed"] == 3 and p["wall_time"] == 1.5
    assert p["config"]["a"]["x"] is None  # JSON-safe
    assert p["config_sha256"] == provenance.config_hash({"a": {"y": "z", "x": None},
                                                         "b": [1, 2.5]})
    assert len(p["config_sha256"]) == 64
    for key in ("vmsctl", "mujoco", "numpy", "python", "hydra"):
        assert p["versions"][key], key
    assert {"system", "machine"} <= set(p["platform"])
    if p["git"] is not None:
        assert len(p["git"]["commit"]) == 40 and isinstance(p["git"]["dirty"], bool)
    json.dumps(p, allow_nan=False)


# ---------------------------------------------------------------------------- a real multirun
def _run(args, cwd=ROOT, timeout=120):
    env = warnings_env(dict(os.environ))
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    r = _run(["-m", "benchmarks.run", "-m", "controller=standard,csma", *TINY, "quiet=true",
              f"hydra.sweep.dir={out}"])
    assert r.returncode == 0, r.stdout + r.stderr
    return out, r


def test_multirun_writes_one_metrics_json_per_job(sweep):
    out, r = sweep
    files = sorted(out.glob("*/metrics.json"))
    assert [f.parent.name for f in files] == ["0", "1"]
    laws = []
    for f in files:
        m = json.loads(f.read_text())
        assert set(METRIC_KEYS) | {"provenance"} <= set(m)
        assert m["status"] == "ok", m.get("message")
        for k in METRIC_KEYS[2:]:
            assert isinstance(m[k], float) and math.isfinite(m[k]), k
        prov = m["provenance"]
        assert prov["config"]["scenario"]["duration"] == 0.2
        assert prov["config_sha256"] == provenance.config_hash(prov["config"])
        assert (f.parent / "timeseries.csv.gz").stat().st_size > 0
        assert (f.parent / ".hydra" / "config.yaml").is_file()
        laws.append(m["controller"])
    assert laws == ["standard", "csma"]
    ts = pd.read_csv(files[0].parent / "timeseries.csv.gz")
    assert {"t", "ee_pos_err", "thrust_l1", "torque_l1"} <= set(ts.columns)
    assert ts["t"].iloc[-1] == pytest.approx(0.19, abs=0.011)
    assert r.stdout.count("[standard] ok") == 1 and r.stdout.count("[csma] ok") == 1


def _check_outputs(out: Path):
    df = pd.read_csv(out / "table2.csv")
    # the fixed columns in order; the shared overrides (TINY's scenario.duration, ...) between
    assert [c for c in df.columns if c in TABLE_COLUMNS] == list(TABLE_COLUMNS)
    assert {"scenario.duration", "scenario.transient"} <= set(df.columns)
    assert list(zip(df.source, df.controller, strict=True)) == [
        ("vmsctl", "standard"), ("paper", "standard"), ("vmsctl", "csma"), ("paper", "csma")]
    ours = df[df.source == "vmsctl"]
    assert list(ours.status) == ["ok", "ok"] and list(ours.equation) == ["(12)", "(16)"]
    assert ours[["pos_mean_cm", "energy_joints"]].notna().all().all()
    paper = df[df.source == "paper"].set_index("controller")
    assert paper.loc["csma", "pos_mean_cm"] == PAPER_TABLE2["csma"][0] == 0.24
    assert paper.loc["standard", "ori_std"] == pytest.approx(4.16e-4)
    md = (out / "table2.md").read_text()
    assert "| vmsctl" in md and "| paper" in md
    assert "\\toprule" in (out / "table2.tex").read_text()
    for name in ("fig1.png", "fig2.png", "energy.png"):  # standard (C0) and csma (C3) drawn
        assert (out / name).stat().st_size > MIN_FIG_BYTES, name
        png_colours(out / name, ["C0", "C3"])
    for name in ("fig1.pdf", "fig2.pdf"):
        assert pdf_pages(out / name) == 1, name
    return df


def test_multirun_aggregates_at_its_end(sweep):
    out, r = sweep
    _check_outputs(out)
    assert "| vmsctl" in r.stdout  # the table is printed


def test_aggregate_cli_rebuilds(sweep):
    out, _ = sweep
    before = pd.read_csv(out / "table2.csv")
    for name in ("table2.csv", "table2.md", "table2.tex", "fig1.png", "fig2.png"):
        (out / name).unlink()
    r = _run(["-m", "benchmarks.aggregate", str(out)])
    assert r.returncode == 0, r.stderr
    after = _check_outputs(out)
    pd.testing.assert_frame_equal(before, after)
    assert "| paper" in r.stdout


def test_failed_job_keeps_its_row(sweep, tmp_path):
    out, _ = sweep
    # a copy of the sweep where job 1 failed
    import shutil

    dst = tmp_path / "s"
    shutil.copytree(out, dst)
    m = json.loads((dst / "1" / "metrics.json").read_text())
    m.update(status="failed", message="ConfigError: boom", pos_mean_cm=None)
    (dst / "1" / "metrics.json").write_text(json.dumps(m))
    (dst / "0" / "metrics.json").unlink()  # a killed job
    from benchmarks.sweep.aggregate import aggregate

    df = aggregate(dst, figures=False, quiet=True)
    ours = df[df.source == "vmsctl"].set_index("controller")
    assert ours.loc["csma", "status"] == "failed" and math.isnan(ours.loc["csma", "pos_mean_cm"])
    assert ours.loc["standard", "status"] == "missing"


# ---------------------------------------------------------------------------- errors
def test_single_run_invalid_input_exits_2(tmp_path):
    r = _run(["-m", "benchmarks.run", "plant.mjcf=no/such.xml", *TINY,
              f"hydra.run.dir={tmp_path}"])
    assert r.returncode == 2
    lines = [s for s in r.stderr.splitlines() if s.startswith("vmsctl: error:")]
    assert len(lines) == 1 and "plant.mjcf" in lines[0]
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["status"] == "failed" and "plant.mjcf" in m["message"]


def test_unknown_law_is_a_config_error(tmp_path):
    r = _run(["-m", "benchmarks.run", "controller.name=nosuch", *TINY, f"hydra.run.dir={tmp_path}"])
    assert r.returncode == 2 and "controller.name='nosuch'" in r.stderr


def test_package_registers_schemas():
    from hydra.core.config_store import ConfigStore

    benchmarks.register_configs()
    cs = ConfigStore.instance()
    assert "config_schema.yaml" in cs.list("")
    for group in benchmarks.GROUP_SCHEMAS:
        assert f"schema_{group}.yaml" in cs.list(group)


# ---------------------------------------------------------------------------- README and CI
def test_readme_starts_with_the_two_commands_and_ci_runs_the_second():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert lines[0] == "```bash" and lines[3] == "```"
    run, test = lines[1], lines[2]
    assert run == ("python3 -m venv .venv && . .venv/bin/activate && pip install -e . && "
                   "python -m benchmarks.run -m experiment=table2")
    assert test == ("python3 -m venv .venv && . .venv/bin/activate && "
                    'pip install -e ".[test]" && python -m pytest -q')
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert ci[0].startswith("#!") and "set -euo pipefail" in ci
    assert ci[-1] == test  # verbatim
    assert os.access(ROOT / ".ci" / "run", os.X_OK)
