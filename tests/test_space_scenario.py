"""The space plant's scenario (docs/space-scenario.md): the end effector's sinusoid started at
rest (``scenario.ee_start=rest``), compiled and numpy alike; the sliding term's authority
(benchmarks.tune.plant_gains step 2c); the scenario check (benchmarks.tune.scenario_check) and
the gain set verdicts in the tables (benchmarks.sweep.gain_verdicts)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from vmsctl.control.controller import Gains, HierarchicalController, ModelError
from vmsctl.control.laws import make_law
from vmsctl.control.references import Sinusoid
from vmsctl.plants.allocation import Allocator
from vmsctl.plants.plant import Plant
from vmsctl.sim.scenario import ScenarioSpec, build_stack, ee_reference

ROOT = Path(__file__).resolve().parent.parent


def test_phase_zero_is_the_paper_sinusoid_bit_for_bit():
    a, b = Sinusoid([1.0, 2.0, 3.0], [0.2, 0, 0], 10.0), Sinusoid([1.0, 2.0, 3.0], [0.2, 0, 0],
                                                                  10.0, phase=0.0)
    w = 2 * math.pi / 10.0
    for t in (0.0, 0.37, 2.5, 7.1):
        assert a.value(t)[0] == 1.0 + 0.2 * math.sin(w * t)  # the formula before the phase
        np.testing.assert_array_equal(a.value(t), b.value(t))
        np.testing.assert_array_equal(a.velocity(t), b.velocity(t))


def test_rest_start_keeps_the_start_point_and_is_at_rest():
    p = np.array([0.4, -0.3, 1.8])
    amp = np.array([0.2, 0.0, 0.0])
    ref = ee_reference(p, amp, 10.0, "rest")
    np.testing.assert_allclose(ref.value(0.0), p, atol=1e-15)
    np.testing.assert_allclose(ref.velocity(0.0), 0.0, atol=1e-15)
    w = 2 * math.pi / 10.0
    np.testing.assert_allclose(ref.acceleration(0.0), amp * w**2, rtol=1e-12)
    # the same stroke: from the start point to 2a and back in one period
    np.testing.assert_allclose(ref.value(5.0), p + 2 * amp, atol=1e-12)
    np.testing.assert_allclose(ref.value(10.0), p, atol=1e-12)
    moving = ee_reference(p, amp, 10.0, "moving")
    np.testing.assert_allclose(moving.velocity(0.0), amp * w, rtol=1e-12)


def test_unknown_ee_start_is_a_config_error():
    from vmsctl.errors import ConfigError

    with pytest.raises(ConfigError, match="scenario.ee_start"):
        ee_reference(np.zeros(3), np.zeros(3), 10.0, "sideways")


def _controllers(plant: Plant, start: str):
    data = plant.make_data()
    stack = build_stack(plant, data, ScenarioSpec(ee_start=start))
    lo, hi = plant.ctrl_limits()
    return data, [HierarchicalController(
        plant, stack, make_law("csma"), Gains(kp=3, kd=3, ks=5), model_error=ModelError(1.4, 1.4),
        allocator=Allocator(lo, hi, "lsq_clip"), backend=b) for b in ("numba", "numpy")]


@pytest.mark.parametrize("t", [0.0, 1.3])
def test_rest_start_compiled_equals_numpy(t):
    """The fused kernel's reference (phase in the task table) against references.Sinusoid."""
    plant = Plant.load(ROOT / "mjcf/space/space.xml", keyframe="work")
    data, (fast, ref) = _controllers(plant, "rest")
    ef, en = fast.evaluate(data, t), ref.evaluate(data, t)
    np.testing.assert_allclose(ef.error, en.error, rtol=0, atol=1e-14)
    np.testing.assert_allclose(ef.tau, en.tau, rtol=5e-11, atol=1e-9)
    xd = ref.stack.evaluate(plant.model, data, t).xd_dot[:3]
    want = 0.0 if t == 0.0 else 0.2 * (2 * math.pi / 10) * math.sin(2 * math.pi * t / 10)
    np.testing.assert_allclose(xd, [want, 0, 0], atol=1e-15)


def test_ee_start_cli_error_is_one_line(tmp_path):
    r = subprocess.run([sys.executable, "-m", "benchmarks.run", "plant=space",
                        "scenario=space_short", "scenario.ee_start=sideways",
                        f"hydra.run.dir={tmp_path}"], capture_output=True, text=True, cwd=ROOT,
                       timeout=300)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "scenario.ee_start" in lines[0] and "rest" in lines[0], r.stderr


def test_ks_at_floor_takes_the_floor_where_positive():
    from benchmarks.tune.plant_gains import ks_at_floor

    out = ks_at_floor([[230.0, 178.0, 12.5], 4760.0, 108.0], [[0.48, 4.2, 12.5], 5.8, 0.0])
    assert out == [[0.48, 4.2, 12.5], 5.8, 108.0]


def test_sliding_term_authority_on_the_space_plant():
    """Step 2c's measure: the lambda_rate K'_s of the space plant asks its base thrusters for
    tens of times their authority whatever the error; the shipped (floor) set at most 1."""
    from benchmarks.tune.plant_gains import SLIDING_AUTHORITY, sliding_utilization
    from benchmarks.tune.study import compose_experiment

    c = compose_experiment(["plant=space", "scenario=space_short", "controller=smc"])
    shipped = {k: c["controller"][k] for k in ("kp", "kd", "ks")}
    lam = dict(shipped, ks=[[230, 178, 174, 12.5, 106, 88.3], [6480, 6510, 6520, 0.359, 1.33,
                                                                0.096], 4760, 1830, 108, 16900,
                            5.73, 8.884])
    assert float(np.max(sliding_utilization(c, lam))) > 10.0
    assert float(np.max(sliding_utilization(c, shipped))) <= SLIDING_AUTHORITY


def _job_dir(tmp_path: Path, sat_thr: list[int], t: list[float]) -> Path:
    d = tmp_path / "0"
    d.mkdir()
    pd.DataFrame({"t": t, "sat_a": sat_thr, "sat_b": [0] * len(t), "sat_m": [1] * len(t)}
                 ).to_csv(d / "timeseries.csv.gz", index=False)
    return d


def test_steady_saturation_counts_the_steady_state_only(tmp_path):
    from benchmarks.tune.scenario_check import steady_saturation

    d = _job_dir(tmp_path, [1, 1, 1, 0, 1, 0], [0, 1, 2, 3, 4, 5])
    s = steady_saturation(d, 3.0, {"thrusters": ["a", "b"], "joints": ["m"]})
    assert s["thrusters"] == pytest.approx(1 / 6)  # a: 1 of 3 steady samples, b: none
    assert s["joints"] == 1.0 and s["worst"] == "m 1.00"


def test_scenario_check_verdicts(tmp_path):
    from benchmarks.tune import scenario_check as sc

    d = _job_dir(tmp_path, [0, 0, 0, 0], [0, 1, 2, 3])
    job = SimpleNamespace(dir=d, controller="csma", overrides={}, config={
        "plant": {"name": "x", "mjcf": str(ROOT / "mjcf/space/space.xml"), "keyframe": "work"},
        "scenario": {"name": "s", "transient": 2.0}, "disturbance": {"name": "paper"}},
        metrics={"status": "ok", "ori_mean": 0.2, "pos_mean_cm": 1.0,
                 "joint_limit_fraction": 0.0, "joints_at_limit": []})
    real = sc._groups
    sc._groups = lambda c: {"thrusters": ["a", "b"], "joints": ["m"]}
    try:
        row = sc.check_job(job, ratio=0.1)
        assert "joints saturated 1.00" in row["verdict"]  # sat_m is 1 throughout
        assert "orientation 0.403 rad" in row["verdict"]  # 2 asin(0.2)
        job.metrics["ori_mean"] = 0.1
        sc._groups = lambda c: {"thrusters": ["a", "b"], "joints": ["b"]}
        assert sc.check_job(job, ratio=0.1)["verdict"] == "pass"
        assert "f/a 0.6" in sc.check_job(job, ratio=0.6)["verdict"]
    finally:
        sc._groups = real


def test_scenario_check_missing_dir_is_exit_2(tmp_path):
    from benchmarks.tune.scenario_check import main

    assert main([str(tmp_path / "nope")]) == 2


def test_gain_set_label_and_claims_lines(tmp_path):
    from benchmarks.sweep.gain_verdicts import gain_set_label, infeasible_lines, set_verdict

    (tmp_path / "planet.json").write_text(json.dumps({"laws": {
        "smc": {"verdict": "infeasible: energy_thrusters 4.9 x the reference's (> 1)"},
        "standard": {"verdict": "feasible"}}}))
    cfg = {"controller": {"name": "smc", "gain_set": "planet"}}
    assert gain_set_label(cfg, tmp_path) == "planet (infeasible)"
    assert gain_set_label({"controller": {"name": "standard", "gain_set": "planet"}},
                          tmp_path) == "planet"
    assert gain_set_label({"controller": {"name": "smc", "gain_set": "paper"}},
                          tmp_path) == "paper"
    assert set_verdict("planet", "csma", tmp_path) is None
    lines = infeasible_lines([SimpleNamespace(config=cfg)] * 2, tmp_path)
    assert lines == ["- **smc**, gain set `planet` (benchmarks/plant_gains/planet.json): "
                     "infeasible: energy_thrusters 4.9 x the reference's (> 1)"]
