"""The plant family (issue 12): the UVMS and space models, any user's MJCF, and the doctor.

- the committed XML of each new plant equals its generator's output;
- the UVMS's numbers match the published ones (von Benzon et al. 2022, Table A1; Blue Robotics'
  T200 data; Kolano et al. 2022; the Reach Alpha 5's public description) within their rounding
  (vehicle mass, inertia, buoyancy, added mass, damping fit, thrusters and their asymmetric
  limits, arm joints, masses, torque limits), the space plant's match Yoshida 2003 / Yoshida &
  Abiko 2002;
- the compiled control callback honours asymmetric actuator ranges like the Python one;
- a model without a keyframe (``plant.keyframe=null``) and one with other site names run from
  the command line with overrides only, and the doctor reports on each (and refuses a bad model
  with one line, exit 2);
- the gain sets of the new plants are the output of the documented procedure, and the AIAUV
  still gets the paper's set.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from vmsctl.plants.generators.space import SpaceParams, space_xml
from vmsctl.plants.generators.uvms import UVMSParams, axis_damping, uvms_xml
from vmsctl.plants.plant import Plant

ROOT = Path(__file__).resolve().parent.parent
UVMS_XML = ROOT / "mjcf" / "uvms" / "uvms.xml"
SPACE_XML = ROOT / "mjcf" / "space" / "space.xml"
MODELS = Path(__file__).resolve().parent / "models"
P = UVMSParams()

# mjcf/uvms/README.md ("Hydrodynamics", "Actuator map B(q)"), mjcf/space/README.md
UVMS_COND_WORK = 8.364266
UVMS_QUAD_FIT = (143.0, 192.9, 204.9, 1.223, 0.4688, 1.459)  # per-axis, README table
UVMS_LIN_FIT = (15.57, 0.2799)  # translational, rotational (isotropic Stokes)


def _body(m: mujoco.MjModel, name: str) -> int:
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)


@pytest.fixture(scope="module")
def uvms() -> Plant:
    return Plant.load(UVMS_XML, keyframe="work")


@pytest.fixture(scope="module")
def space() -> Plant:
    return Plant.load(SPACE_XML, keyframe="work")


# ---------------------------------------------------------------- generated files
def test_committed_xml_matches_generators():
    assert UVMS_XML.read_text() == uvms_xml(), \
        "run `python -m vmsctl.plants.generators.uvms --out mjcf/uvms/uvms.xml`"
    assert SPACE_XML.read_text() == space_xml(), \
        "run `python -m vmsctl.plants.generators.space --out mjcf/space/space.xml`"


# ------------------------------------------- UVMS vs the published numbers (mjcf/uvms/README.md)
def test_uvms_vehicle_mass_inertia_buoyancy(uvms: Plant):
    m = uvms.model
    veh, cb, am = _body(m, "vehicle"), _body(m, "vehicle_cb"), _body(m, "added_mass")
    # rigid mass 13.5 kg (hull + the CB body)
    assert m.body_mass[veh] + m.body_mass[cb] == pytest.approx(13.5, abs=1e-9)
    # rigid inertia 0.26, 0.23, 0.37 + the rotational added inertia 0.189, 0.135, 0.222
    np.testing.assert_allclose(m.body_inertia[veh], [0.26 + 0.189, 0.23 + 0.135, 0.37 + 0.222],
                               atol=1e-9)
    # buoyancy rho V g = 1000 * 0.0134 * 9.82 at the CB, 0.01 m above the CG
    assert m.opt.density == 1000.0 and m.opt.gravity[2] == pytest.approx(-9.82)
    lift = m.body_gravcomp[cb] * m.body_mass[cb] * 9.82
    assert lift == pytest.approx(1000 * 0.0134 * 9.82, rel=1e-6)
    np.testing.assert_allclose(m.body_pos[cb], [0, 0, 0.01])
    np.testing.assert_allclose(m.body_ipos[veh], [0, 0, 0])
    # isotropic added mass min(6.36, 7.12, 18.68) with its weight cancelled, at the CG
    assert m.body_mass[am] == pytest.approx(6.36) and m.body_gravcomp[am] == 1.0
    np.testing.assert_allclose(m.body_pos[am], [0, 0, 0])
    # whole UVMS: 9.32 N heavy (mjcf/uvms/README.md)
    d = uvms.make_data()
    from vmsctl.plants.dynamics import gravity_vector

    assert gravity_vector(m, d)[2] == pytest.approx(9.3192, abs=1e-3)


def test_uvms_damping_fit_per_axis():
    """The fitted fluid ellipsoid gives the README's per-axis coefficients, and those are the
    published ones within the documented fit error (quadratic <= 11.2 %, the linear Stokes term
    the mean of the published translational ones)."""
    L, Q = axis_damping(uvms_xml(P, arm=False))
    np.testing.assert_allclose(Q, UVMS_QUAD_FIT, rtol=2e-3)
    rel = np.abs(np.array(Q) - P.quadratic_damping) / np.array(P.quadratic_damping)
    assert rel.max() < 0.112
    np.testing.assert_allclose(L[:3], UVMS_LIN_FIT[0], rtol=2e-3)
    np.testing.assert_allclose(L[3:], UVMS_LIN_FIT[1], rtol=2e-3)
    assert np.mean(L[:3]) == pytest.approx(np.mean(P.linear_damping[:3]), rel=2e-3)
    assert P.linear_damping == (13.7, 0.0, 33.0, 0.0, 0.8, 0.0)
    assert P.quadratic_damping == (141.0, 217.0, 190.0, 1.19, 0.47, 1.5)


def test_uvms_thrusters_and_arm(uvms: Plant):
    m = uvms.model
    assert (m.nv, m.nu) == (10, 12)
    assert len(uvms.thrusters) == 8 and len(uvms.motors) == 4
    lo, hi = uvms.ctrl_limits()
    np.testing.assert_array_equal(lo[uvms.thrusters], -40.2)
    np.testing.assert_array_equal(hi[uvms.thrusters], 50.0)
    assert uvms.names["joints"] == ["E", "D", "C", "B"]
    np.testing.assert_array_equal(hi[uvms.motors], [10.0, 10.0, 10.0, 0.6])
    np.testing.assert_array_equal(lo[uvms.motors], [-10.0, -10.0, -10.0, -0.6])
    ranges = [tuple(m.jnt_range[j]) for j in uvms.hinge_joints]
    assert ranges == [(0.0, 6.10), (-3.49, 3.49), (0.0, 3.22), (0.0, 3.22)]
    masses = {n: m.body_mass[_body(m, n)] for n in
              ("arm_base", "shoulder", "upper_arm", "elbow", "wrist")}
    assert masses == pytest.approx({"arm_base": 0.341, "shoulder": 0.194, "upper_arm": 0.429,
                                    "elbow": 0.115, "wrist": 0.333})
    assert m.body_subtreemass[_body(m, "arm_base")] == pytest.approx(1.412)
    # buoyancy of each link: rho V g with the published volumes (0.202 ... 0.115 L)
    vols = (0.202, 0.018, 0.203, 0.025, 0.115)
    for n, v in zip(masses, vols, strict=True):
        b = _body(m, n)
        assert m.body_gravcomp[b] * m.body_mass[b] == pytest.approx(v * 1e-3 * 1000, rel=1e-5)
    np.testing.assert_allclose(m.body_pos[_body(m, "arm_base")], [0.255, 0.110, -0.005])


def test_uvms_actuator_map_full_rank(uvms: Plant):
    d = uvms.make_data()
    B = uvms.actuator_map(d)
    sv = np.linalg.svd(B, compute_uv=False)
    assert sv.min() > 0.2
    assert sv[0] / sv[-1] == pytest.approx(UVMS_COND_WORK, rel=1e-5)
    svt = np.linalg.svd(B[:6][:, uvms.thrusters], compute_uv=False)
    assert svt.min() == pytest.approx(0.23911, rel=1e-3)  # 8 thrusters span the 6 DoF
    # positive commands on the vertical thrusters push up (world z)
    for a in uvms.thrusters[4:]:
        assert B[2, a] == pytest.approx(1.0)


def test_uvms_zero_control_one_second(uvms: Plant):
    m = uvms.model
    d = uvms.make_data()
    for _ in range(1000):
        mujoco.mj_step(m, d)
    assert not any(w.number for w in d.warning)
    assert np.all(np.isfinite(d.qpos))
    assert d.qpos[2] < 0  # 9.3 N heavy: it sinks
    assert abs(d.qpos[2]) < 0.1


# ----------------------------------------- space vs the published numbers (mjcf/space/README.md)
def test_space_masses_inertias(space: Plant):
    m = space.model
    p = SpaceParams()
    base = _body(m, "base_body")
    assert m.body_mass[base] == pytest.approx(2552.0)
    I = np.array([[6206, 48.16, 78.52], [48.16, 3541, -29.22], [78.52, -29.22, 7087]])
    np.testing.assert_allclose(np.sort(m.body_inertia[base]), np.sort(np.linalg.eigvalsh(I)),
                               rtol=1e-6)
    masses = [m.body_mass[_body(m, f"link{i}")] for i in range(1, 7)]
    np.testing.assert_allclose(masses, [35.01, 22.45, 21.89, 16.54, 26.0, 18.49])
    assert [lk.mass for lk in p.links] == pytest.approx(masses)
    np.testing.assert_allclose(m.body_pos[_body(m, "link1")], [-0.785, -0.295, 1.0])
    assert not np.any(m.opt.gravity) and m.opt.density == 0 and m.opt.viscosity == 0
    assert (m.nv, len(space.thrusters), len(space.motors)) == (12, 6, 6)
    B = space.actuator_map(space.make_data())
    sv = np.linalg.svd(B, compute_uv=False)
    assert sv.min() == pytest.approx(1.0) and sv.max() == pytest.approx(1.0)


# ---------------------------------------------------------------- asymmetric limits
def _run(cfg_overrides: dict):
    from vmsctl.config import ExperimentConf
    from vmsctl.sim.experiment import run_experiment

    c = ExperimentConf()
    c.quiet = True
    for dotted, v in cfg_overrides.items():
        obj = c
        *path, last = dotted.split(".")
        for part in path:
            obj = getattr(obj, part)
        setattr(obj, last, v)
    return run_experiment(c)


@pytest.mark.parametrize("law", ["csma"])
def test_compiled_callback_honours_asymmetric_limits(tmp_path, law):
    """Thruster range [-0.5, 3] N (deliberately saturating): the compiled and the Python
    callback give the same commands, every command within [-0.5, 3], and both bounds reached."""
    xml = UVMS_XML.read_text().replace('ctrlrange="-40.2 50"', 'ctrlrange="-0.5 3"')
    f = tmp_path / "uvms_narrow.xml"
    f.write_text(xml)
    base = {"plant.mjcf": str(f), "plant.keyframe": "work", "controller.name": law,
            "controller.kp": 3.0, "controller.kd": 1.0, "controller.ks": 2.0,
            "scenario.duration": 0.1, "scenario.transient": 0.05, "sim.record_every": 1,
            "scenario.ee_amplitude": [0.05, 0.0, 0.0], "scenario.offset": [0.03, 0.03, 0.03]}
    fast = _run({**base, "sim.compiled": True})
    slow = _run({**base, "sim.compiled": False})
    assert fast.metrics["callback"] == "compiled" and slow.metrics["callback"] == "python"
    cols = [c for c in fast.timeseries.columns if c.startswith("u_thr_")]
    assert len(cols) == 8
    uf, us = fast.timeseries[cols].to_numpy(), slow.timeseries[cols].to_numpy()
    np.testing.assert_allclose(uf, us, rtol=1e-6, atol=1e-9)
    assert uf.min() == pytest.approx(-0.5) and uf.max() == pytest.approx(3.0)
    assert np.all(uf >= -0.5) and np.all(uf <= 3.0)


# ---------------------------------------------------------------- any user's MJCF
def _cli(module: str, *args: str, timeout: int = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", module, *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


USER_MODELS = {
    "no_keyframe": ["plant.mjcf=tests/models/no_keyframe.xml", "plant.keyframe=null"],
    "other_sites": ["plant.mjcf=tests/models/other_sites.xml", "plant.ee_site=gripper_tip",
                    "plant.base_site=hull_origin", "plant.keyframe=deploy"],
}


@pytest.mark.parametrize("name", sorted(USER_MODELS))
def test_user_model_runs_from_the_command_line(tmp_path, name):
    out = tmp_path / name
    r = _cli("benchmarks.run", *USER_MODELS[name], "controller=standard", "quiet=true",
             "scenario.duration=0.4", "scenario.transient=0.2", "sim.timestep=0.002",
             f"hydra.run.dir={out}")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "ok", m["message"]
    assert math.isfinite(m["pos_mean_cm"]) and m["n_steps"] == 200


def _doctor(capsys, *args: str) -> subprocess.CompletedProcess:
    """``python -m benchmarks.doctor ARGS`` in this process (its main(); the same code path as
    the command line, without a second interpreter's start-up)."""
    from benchmarks.doctor import main

    rc = main(list(args))
    cap = capsys.readouterr()
    return subprocess.CompletedProcess(["benchmarks.doctor", *args], rc, cap.out, cap.err)


def test_user_model_without_keyframe_needs_null(capsys):
    r = _doctor(capsys, "plant.mjcf=tests/models/no_keyframe.xml")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vmsctl: error: PlantError")
    assert "keyframe 'c_shape'" in lines[0]


def test_doctor_on_a_model_without_keyframe(capsys):
    r = _doctor(capsys, *USER_MODELS["no_keyframe"])
    assert r.returncode == 0, r.stderr[-2000:]
    out = r.stdout
    assert "start: the model's qpos0 (plant.keyframe=null)" in out
    assert "DoF d = nv = 9 (6 free + 3 hinge)" in out
    assert "B(q) at the start: rank 9 of 9" in out
    assert "thr_surge_port: limits [-50, 50]" in out
    assert "1 s of zero control: MuJoCo warnings none" in out
    assert "no keyframe: the start is qpos0" in out
    # the sliding-condition table has one row per task
    for task in ("ee_pose", "base_pose", "shoulder", "elbow", "wrist"):
        assert any(line.strip().startswith(task) for line in out.splitlines()), task


def test_doctor_on_a_model_with_other_site_names(capsys):
    r = _doctor(capsys, *USER_MODELS["other_sites"], "controller=smc")
    assert r.returncode == 0, r.stderr[-2000:]
    out = r.stdout
    assert "sites ee='gripper_tip', base='hull_origin'" in out
    assert "start: keyframe 'deploy'" in out
    assert "weight" in out and "buoyancy (gravcomp)" in out
    assert "margin K's-|.|" in out


def test_doctor_on_the_uvms_names_what_cannot_hold(capsys):
    """With the paper's gains and the paper's absolute f = 1 (the uvms scenario sizes f to the
    authority since issue 26: disturbance.scale=absolute gives f = 1 back) the doctor predicts
    the RK4 problem and the sliding-condition violation, and that f = 1 N m exceeds the
    wrist's 0.6 N m (1.67 of its authority)."""
    r = _doctor(capsys, "plant=uvms", "scenario=uvms", "controller=csma",
                "controller.gain_set=paper", "disturbance.scale=absolute")
    assert r.returncode == 0, r.stderr[-2000:]
    out = r.stdout
    assert "B(q) at the start: rank 10 of 10, condition number 8.364" in out
    assert "(asymmetric)" in out
    assert "task ee_pose: rate 2.46e+04 1/s > 2785 1/s" in out and "divergence" in out
    assert "task ee_pose: sliding condition violated" in out
    assert "the disturbance on motor_B (1 N m) exceeds its torque limit 0.6" in out
    assert "the disturbance on B (1) is 1.67 of its authority 0.6 (> 0.5)" in out


def test_doctor_refuses_a_bad_model(tmp_path, capsys):
    bad = tmp_path / "fixed_base.xml"
    bad.write_text('<mujoco><worldbody><body name="b"><joint name="j" type="hinge"/>'
                   '<geom size="0.1"/><site name="ee"/><site name="base"/></body></worldbody>'
                   "</mujoco>")
    r = _doctor(capsys, f"plant.mjcf={bad}", "plant.keyframe=null")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vmsctl: error: PlantError")
    assert "exactly one free joint" in lines[0]


# ---------------------------------------------------------------- gains
def _compose(*overrides: str) -> dict:
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    import benchmarks

    with initialize_config_dir(str(benchmarks.CONF_DIR), version_base="1.3"):
        return OmegaConf.to_container(compose("config", overrides=list(overrides)), resolve=True)


def test_aiauv_keeps_the_paper_gain_set():
    c = _compose("controller=csma")
    assert c["controller"]["gain_set"] == "paper"
    assert (c["controller"]["kp"], c["controller"]["kd"], c["controller"]["ks"]) == (3, 3, 5)
    c = _compose("controller=standard", "plant=uvms", "controller.gain_set=paper")
    assert (c["controller"]["kp"], c["controller"]["kd"]) == (1.2, 200.0)


@pytest.mark.parametrize("plant", ["uvms", "space"])
def test_plant_gain_sets_are_the_procedure_output(plant):
    """conf/controller/*.yaml's `uvms` / `space` sets are benchmarks.tune.plant_gains' output:
    lambda_rate_gains at the start, SMC's K'_s raised to (1 + MARGIN) |Jbar^+T f|."""
    from benchmarks.doctor import lambda_rate_gains
    from vmsctl.sim.experiment import Experiment

    for law in ("standard", "smc"):
        c = _compose(f"plant={plant}", f"scenario={plant}", f"controller={law}", "quiet=true")
        assert c["controller"]["gain_set"] == plant
        e = Experiment(c)
        x, _, _ = e.controller.law_inputs(e.data, 0.0)
        g = lambda_rate_gains(e, x, law)
        assert c["controller"]["kp"] == g["kp"]
        for a, b in zip(c["controller"]["kd"], g["kd"], strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-9)
        if law != "smc":
            for a, b in zip(c["controller"]["ks"], g["ks"], strict=True):
                np.testing.assert_allclose(a, b, rtol=1e-9)
            continue
        # benchmarks.tune.plant_gains step 2: K'_s at least the sliding floor at the start (a task
        # inactive there may be raised further by the run correction), as the record says
        import json

        from benchmarks.tune import plant_gains as pg

        rec = json.loads((ROOT / "benchmarks" / "plant_gains" / f"{plant}.json").read_text())
        assert rec["laws"]["smc"]["gains"]["ks"] == c["controller"]["ks"]
        _, _, mg = pg.start_state(pg.with_set(c, g, False))
        for a, b in zip(c["controller"]["ks"], pg.sliding_floor(mg, g["ks"]), strict=True):
            assert np.all(np.asarray(a) >= np.asarray(b) * (1 - 1e-9))
