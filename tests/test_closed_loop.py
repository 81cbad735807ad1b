"""The closed loop (``vmsctl.sim.experiment``): short paper-scenario runs of the four laws, the
control-callback contract (one evaluation per RK4 stage, zero-order hold in sampled mode, the
process-global callback always removed), the plant-side disturbances, divergence reporting and
the metrics.

Runs are kept short (0.02-2 s simulated, coarse steps where the test allows it) so that the whole
file stays well under a minute.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pandas as pd
import pytest

from vmsctl.config import ExperimentConf
from vmsctl.sim.disturbances import Disturbance
from vmsctl.sim.experiment import ClosedLoop, Experiment, compute_metrics, control_callback

# the paper's gains (Section 6): (12), (13) K'_p = 1.2, K'_d = 200; (14), (16) K'_p = K'_d = 3,
# K'_s = 5
PAPER_GAINS = {
    "standard": (1.2, 200.0, 0.0),
    "hydrodynamic": (1.2, 200.0, 0.0),
    "smc": (3.0, 3.0, 5.0),
    "csma": (3.0, 3.0, 5.0),
}
VOLATILE = ("wall_time", "rtf", "first_step_s")


def make_conf(law: str = "csma", duration: float = 0.1, transient: float = 0.05,
              **sim) -> ExperimentConf:
    """The paper scenario with the paper's gains for ``law``, short, quiet; ``sim`` overrides."""
    c = ExperimentConf()
    c.quiet = True
    c.controller.name = law
    c.controller.kp, c.controller.kd, c.controller.ks = PAPER_GAINS[law]
    c.scenario.duration = duration
    c.scenario.transient = transient
    for k, v in sim.items():
        setattr(c.sim, k, v)
    return c


def dist_conf(kind: str, **params) -> ExperimentConf:
    c = make_conf()
    c.disturbance.kind = kind
    for k, v in params.items():
        setattr(c.disturbance, k, v)
    return c


def u_columns(ts: pd.DataFrame) -> list[str]:
    return [k for k in ts.columns if k.startswith("u_")]


def same_value(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    return a == b


# every test starts and ends without a process-global control callback (conftest)
pytestmark = pytest.mark.usefixtures("no_callback_left")


# ------------------------------------------------------------------------ 1. paper runs
@pytest.mark.parametrize("law", list(PAPER_GAINS))
def test_paper_run_ok_finite_and_bit_reproducible(law):
    c = make_conf(law)
    r1 = Experiment(c).run()
    assert r1.status == "ok", r1.message
    assert r1.message == ""
    m = r1.metrics
    assert m["status"] == "ok" and m["controller"] == law
    assert m["n_steps"] == 100 and m["sim_time"] == pytest.approx(0.1, abs=1e-12)
    assert m["steady_state_samples"] == 50
    for k in ("pos_mean_cm", "pos_max_cm", "pos_std_mm", "ori_mean", "ori_max", "ori_std",
              "energy_thrusters", "energy_joints"):
        assert math.isfinite(m[k]), (k, m[k])
        assert m[k] >= 0.0, (k, m[k])
    assert m["pos_mean_cm"] <= m["pos_max_cm"]
    assert m["ori_mean"] <= m["ori_max"]
    assert m["energy_thrusters"] > 0.0 and m["energy_joints"] > 0.0
    # the robot starts 10 cm off the reference along each inertial axis (docs/implementation.md):
    # after 0.05-0.1 s the end-effector error is still of that size, below the initial
    # sqrt(3)*10 cm
    assert 10.0 < m["pos_mean_cm"] <= m["pos_max_cm"] < math.sqrt(3) * 10.0 + 1e-9

    ts1 = r1.timeseries
    assert len(ts1) == 10  # record_every = 10 steps of 1 ms
    assert np.allclose(ts1["t"].to_numpy(), np.arange(10) * 0.01, atol=1e-12)
    assert ts1["ee_pos_err"].iloc[0] == pytest.approx(math.sqrt(3) * 0.1, abs=1e-9)
    assert ts1["base_pos_err"].iloc[0] == pytest.approx(math.sqrt(3) * 0.1, abs=1e-9)

    r2 = Experiment(c).run()
    assert r2.status == r1.status and r2.message == r1.message
    assert set(r2.metrics) == set(m)
    diff = {k: (m[k], r2.metrics[k]) for k in m
            if k not in VOLATILE and not same_value(m[k], r2.metrics[k])}
    assert not diff, f"metrics differ between identical runs: {diff}"
    pd.testing.assert_frame_equal(ts1, r2.timeseries, check_exact=True)


# ------------------------------------------------------------------------ 2. the callback
def test_callback_mode_evaluates_at_every_rk4_stage():
    c = make_conf(duration=0.05, transient=0.02)
    r = Experiment(c).run()
    assert r.status == "ok", r.message
    n = r.metrics["n_steps"]
    assert n == 50
    assert r.metrics["callback_calls"] == 4 * n
    assert r.metrics["controller_evaluations"] == 4 * n
    assert mujoco.get_mjcb_control() is None


def test_sampled_mode_zero_order_hold_at_250hz():
    c = make_conf(duration=0.1, transient=0.05, control="sampled", control_rate=250.0,
                  record_every=1)
    exp = Experiment(c)
    assert exp.hold == 4
    orig = exp.controller.evaluate
    times = []

    def spy(data, t=None):
        times.append(float(data.time))
        return orig(data, t)

    exp.controller.evaluate = spy
    r = exp.run()
    assert r.status == "ok", r.message
    n = r.metrics["n_steps"]
    assert n == 100
    assert r.metrics["controller_evaluations"] == n // 4 == 25
    assert r.metrics["callback_calls"] == 4 * n  # the disturbance is still applied per stage
    # evaluated exactly at the sampling instants 0, 4 ms, 8 ms, ...
    assert np.allclose(times, np.arange(25) * 0.004, rtol=0, atol=1e-12)
    # the commands are held for 4 steps and change from one sample to the next
    u = r.timeseries[u_columns(r.timeseries)].to_numpy()
    assert u.shape == (100, exp.model.nu)
    blocks = u.reshape(25, 4, -1)
    assert np.array_equal(blocks, np.repeat(blocks[:, :1], 4, axis=1))
    assert np.all(np.any(np.diff(blocks[:, 0], axis=0) != 0, axis=1))
    assert mujoco.get_mjcb_control() is None


def test_controller_exception_is_reported_as_failed_and_callback_removed():
    exp = Experiment(make_conf(duration=0.02, transient=0.01))
    orig = exp.controller.evaluate
    calls = [0]

    def flaky(data, t=None):
        calls[0] += 1
        if calls[0] == 3:
            raise RuntimeError("synthetic controller fault")
        return orig(data, t)

    exp.controller.evaluate = flaky
    r = exp.run()  # must not raise
    assert r.status == "failed"
    assert r.metrics["status"] == "failed"
    assert "RuntimeError" in r.message and "synthetic controller fault" in r.message
    assert calls[0] == 3
    assert r.metrics["n_steps"] == 0  # the fault was in the first step (its third stage)
    assert mujoco.get_mjcb_control() is None
    # the process is left usable: a following run works normally
    r2 = Experiment(make_conf(duration=0.005, transient=0.002)).run()
    assert r2.status == "ok" and r2.metrics["callback_calls"] == 20
    assert mujoco.get_mjcb_control() is None


def test_control_callback_context_manager_restores_after_exception():
    def f1(m, d):
        pass

    def f2(m, d):
        pass

    with pytest.raises(ValueError, match="inside"):
        with control_callback(f1):
            assert mujoco.get_mjcb_control() is f1
            raise ValueError("raised inside the with-block")
    assert mujoco.get_mjcb_control() is None
    # nested: the inner block restores the outer callback, not None
    with control_callback(f1):
        with pytest.raises(KeyError):
            with control_callback(f2):
                assert mujoco.get_mjcb_control() is f2
                raise KeyError("inner")
        assert mujoco.get_mjcb_control() is f1
    assert mujoco.get_mjcb_control() is None


# ------------------------------------------------------------------------ 3. disturbances
NV = 14
RAMP = [float(i + 1) for i in range(NV)]  # 1, 2, ..., 14: distinguishes components


def one_callback(exp: Experiment) -> np.ndarray:
    """Call the closed loop's callback once at the current state; return qfrc_applied."""
    exp.data.qfrc_applied[:] = 123.0  # garbage the callback must overwrite
    ClosedLoop(exp)(exp.model, exp.data)
    return exp.data.qfrc_applied.copy()


def rotate_base_z90(exp: Experiment) -> None:
    exp.data.qpos[3:7] = [math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)]
    mujoco.mj_forward(exp.model, exp.data)


def test_constant_disturbance_maps_to_qfrc_after_one_callback():
    exp = Experiment(dist_conf("constant", value=1.0))
    assert exp.plant.nv == NV
    q = one_callback(exp)
    ones = np.ones(NV)
    assert np.array_equal(q, exp.plant.paper_to_qfrc(exp.data, ones))
    R = exp.data.xmat[exp.plant.base_body].reshape(3, 3)
    assert np.allclose(q[:3], R @ np.ones(3), atol=1e-15)
    assert np.array_equal(q[3:], np.ones(NV - 3))
    # the keyframe's base is level and unrotated: qfrc = 1 everywhere
    assert np.allclose(q, ones, atol=1e-12)


def test_constant_disturbance_follows_a_rotated_base():
    exp = Experiment(dist_conf("constant", value=1.0))
    rotate_base_z90(exp)
    q = one_callback(exp)
    # base x -> world y, base y -> world -x: R (1, 1, 1) = (-1, 1, 1)
    assert np.allclose(q[:3], [-1.0, 1.0, 1.0], atol=1e-12)
    assert np.array_equal(q[3:], np.ones(NV - 3))

    exp = Experiment(dist_conf("constant", value=RAMP))
    rotate_base_z90(exp)
    q = one_callback(exp)
    # R (1, 2, 3) = (-2, 1, 3) (R^T would give (2, -1, 3)); the rest passes through
    assert np.allclose(q, [-2.0, 1.0, 3.0] + RAMP[3:], atol=1e-12)


def test_step_disturbance_is_zero_before_t_start_and_value_after():
    exp = Experiment(dist_conf("step", value=RAMP, t_start=0.3))
    d, dist = exp.data, exp.disturbance
    expected = exp.plant.paper_to_qfrc(d, np.array(RAMP))
    for t in (0.0, 0.1, 0.2999999):
        d.qfrc_applied[:] = 5.0
        dist.apply(d, t)
        assert np.array_equal(d.qfrc_applied, np.zeros(NV)), t
    for t in (0.3, 0.31, 10.0):
        dist.apply(d, t)
        assert np.array_equal(d.qfrc_applied, expected), t
    # through the callback, at the data's time
    d.time = 0.1
    assert np.array_equal(one_callback(exp), np.zeros(NV))
    d.time = 0.5
    assert np.array_equal(one_callback(exp), expected)


def test_sinusoid_disturbance_value():
    exp = Experiment(dist_conf("sinusoid", value=2.0, frequency=3.0))
    d, dist = exp.data, exp.disturbance
    for t in (0.0, 0.05, 0.123, 1.0 / 12.0):
        dist.apply(d, t)
        s = 2.0 * math.sin(2 * math.pi * 3.0 * t)
        assert np.allclose(d.qfrc_applied, exp.plant.paper_to_qfrc(d, np.full(NV, s)),
                           rtol=0, atol=1e-12), t
        assert np.allclose(d.qfrc_applied[3:], s, rtol=0, atol=1e-12)
    dist.apply(d, 1.0 / 12.0)  # quarter period: the peak
    assert np.allclose(d.qfrc_applied[3:], 2.0, atol=1e-12)


def test_noise_disturbance_seeded_and_scaled():
    std = np.linspace(0.2, 2.0, NV)
    a = Experiment(dist_conf("noise", value=list(std), bandwidth=1.0, seed=7))
    b = Experiment(dist_conf("noise", value=list(std), bandwidth=1.0, seed=7))
    o = Experiment(dist_conf("noise", value=list(std), bandwidth=1.0, seed=8))
    probe = (0.0, 0.37, 1.5, 12.25)
    for t in probe:
        a.disturbance.apply(a.data, t)
        b.disturbance.apply(b.data, t)
        o.disturbance.apply(o.data, t)
        assert np.array_equal(a.data.qfrc_applied, b.data.qfrc_applied), t
        assert not np.allclose(a.data.qfrc_applied, o.data.qfrc_applied), t
    # a pure function of t: evaluating twice in any order gives the same value
    f1 = a.disturbance.paper_force(0.37)
    a.disturbance.paper_force(5.0)
    assert np.array_equal(f1, a.disturbance.paper_force(0.37))
    # sample standard deviation over a long grid ~ value, per component
    grid = np.arange(0.0, 2000.0, 0.1)
    F = np.array([a.disturbance.paper_force(t) for t in grid])
    ratio = F.std(axis=0) / std
    assert np.all(np.abs(ratio - 1.0) < 0.2), ratio
    assert np.all(np.abs(F.mean(axis=0)) < 0.2 * std)


def test_current_sets_wind_and_drives_the_fluid_force_at_rest():
    cur = Experiment(dist_conf("current", current=[0.3, 0.0, 0.0]))
    ref = Experiment(dist_conf("constant", value=0.0))
    assert np.array_equal(cur.model.opt.wind, [0.3, 0.0, 0.0])
    assert np.array_equal(ref.model.opt.wind, [0.0, 0.0, 0.0])
    for e in (cur, ref):
        assert np.all(e.data.qvel == 0.0)
        mujoco.mj_forward(e.model, e.data)
    assert np.allclose(ref.data.qfrc_fluid, 0.0, atol=1e-9)
    f = cur.data.qfrc_fluid
    assert np.max(np.abs(f)) > 1.0
    assert f[0] > 1.0  # the current pushes the resting robot along +x (world)
    # the current is not an applied force: qfrc_applied stays zero through the callback
    assert np.array_equal(one_callback(cur), np.zeros(NV))


def test_none_disturbance_class_applies_zero(aiauv):
    d = aiauv.make_data()
    d.qfrc_applied[:] = 7.0
    Disturbance(aiauv).apply(d, 0.5)
    assert np.array_equal(d.qfrc_applied, np.zeros(aiauv.nv))


def test_none_disturbance_experiment_leaves_qfrc_applied_zero():
    exp = Experiment(dist_conf("none"))
    assert np.array_equal(one_callback(exp), np.zeros(NV))
    r = exp.run()
    assert r.status == "ok"
    assert np.array_equal(exp.data.qfrc_applied, np.zeros(NV))


# ------------------------------------------------------------------------ 4. divergence
def diverge_conf(kp: float) -> ExperimentConf:
    # csma, 10 ms RK4 steps, controller sampled at 100 Hz, max task error 1 (m or rad)
    c = make_conf("csma", duration=2.0, transient=0.5, control="sampled", control_rate=100.0,
                  timestep=0.01, max_error=1.0, record_every=1)
    c.controller.kp = kp
    return c


def test_unstable_gain_is_recorded_as_diverged_not_raised():
    # K'_p = 1000 (paper: 3) saturates the thrusters and joints and drives the (lower-priority)
    # joint tasks past 1 rad at t ~ 0.76 s; with the paper's K'_p the same run stays below 0.4
    r = Experiment(diverge_conf(1e3)).run()
    assert r.status == "diverged"
    assert r.metrics["status"] == "diverged"
    assert "task error" in r.message and "sim.max_error=1.0" in r.message
    assert "t=" in r.message
    n = r.metrics["n_steps"]
    assert 0 < n < 200
    assert r.metrics["sim_time"] < 2.0 - 1e-9
    ts = r.timeseries
    assert len(ts) == n  # record_every = 1: everything up to the divergence is kept
    assert np.all(np.diff(ts["t"].to_numpy()) > 0)
    assert math.isfinite(r.metrics["pos_mean_cm"])  # steady state (t >= 0.5 s) was reached
    assert mujoco.get_mjcb_control() is None

    ok = Experiment(diverge_conf(3.0)).run()
    assert ok.status == "ok", ok.message
    assert ok.metrics["n_steps"] == 200


def test_mujoco_autoreset_divergence_reports_the_true_time(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
    c = make_conf("csma", duration=2.0, transient=0.5, control="sampled", control_rate=5.0,
                  timestep=0.2, max_error=10.0, record_every=1)
    c.controller.kp = 1e3
    r = Experiment(c).run()
    assert r.status == "diverged"
    assert r.metrics["n_steps"] == 7  # a pin of the step that diverges, checked just below
    t = r.timeseries["t"].to_numpy()
    assert np.all(np.diff(t) > 0), f"time series goes back in time: {t}"
    assert "t=1.2000" in r.message or "t=1.4000" in r.message, r.message
    # independently: the same run stopped after 6 steps (1.2 s) is healthy, so the divergence
    # is in the 7th step (from t = 1.2 s), which is what n_steps and the message report
    c.scenario.duration = 6 * 0.2
    first6 = Experiment(c).run()
    assert first6.status == "ok" and first6.metrics["n_steps"] == 6, first6.message
    assert r.metrics["sim_time"] == pytest.approx(7 * 0.2)


def test_callback_mode_records_the_stage1_command():
    c = make_conf(duration=0.02, transient=0.01, record_every=1)
    exp = Experiment(c)
    orig = exp.controller.evaluate
    us = []

    def spy(data, t=None):
        out = orig(data, t)
        us.append(out.allocation.u.copy())
        return out

    exp.controller.evaluate = spy
    r = exp.run()
    assert r.status == "ok"
    stage1 = np.array(us[0::4])
    assert stage1.shape == (20, exp.model.nu)
    plant, ts = exp.plant, r.timeseries
    rec = np.full_like(stage1, np.nan)  # back to actuator order
    for idx, key in ((plant.thrusters, "thrusters"), (plant.motors, "motors")):
        for a, name in zip(idx, plant.names[key], strict=True):
            rec[:, a] = ts[f"u_{name}"].to_numpy()
    assert np.all(np.isfinite(rec))
    assert np.allclose(rec, stage1, rtol=1e-12, atol=1e-12)
    thr = plant.thrusters
    assert r.metrics["energy_thrusters"] == pytest.approx(
        float(np.sum(stage1[:, thr] ** 2) * 1e-3), rel=1e-12)


# ------------------------------------------------------------------------ 5. metrics
def test_compute_metrics_on_synthetic_arrays():
    dt = 0.1
    t = np.arange(10) * dt  # transient 0.5 s: samples 5..9 are the steady state
    ee_pos = np.array([1.0] * 5 + [0.01, 0.02, 0.03, 0.04, 0.05])
    ee_ori = np.array([9.0] * 5 + [0.1, 0.2, 0.3, 0.4, 0.5])
    thr, mot = [0, 1], [2]
    lo, hi = np.array([-1.0, -1.0, -2.0]), np.array([1.0, 1.0, 2.0])
    u = np.zeros((10, 3))
    u[:, 0] = 1.0  # at the upper limit throughout
    u[:, 1] = 0.5 * (-1.0) ** np.arange(10)  # +-0.5, never saturated
    u[0, 2], u[-1, 2] = 2.0, -2.0  # joint: saturated twice
    m = compute_metrics(t, ee_pos, ee_ori, u, thr, mot, (lo, hi), dt, 0.5, "ok")
    exp = {
        "pos_mean_cm": 3.0,
        "pos_max_cm": 5.0,
        "pos_std_mm": math.sqrt(2e-4) * 1000.0,  # population std of 1..5 cm
        "ori_mean": 0.3,
        "ori_max": 0.5,
        "ori_std": math.sqrt(0.02),
        "energy_thrusters": (10 * 1.0 + 10 * 0.25) * dt,  # whole run, sum u^2 dt
        "energy_joints": (4.0 + 4.0) * dt,
        "peak_thrusters": 1.0,
        "peak_joints": 2.0,
        "chattering_thrusters": (9 * 0.0 + 9 * 1.0) / 18 / dt,
        "chattering_joints": (2.0 + 2.0) / 9 / dt,
        "saturated_fraction_thrusters": 0.5,
        "saturated_fraction_joints": 0.2,
    }
    for k, v in exp.items():
        assert m[k] == pytest.approx(v, rel=1e-12, abs=1e-12), (k, m[k], v)
    assert m["steady_state_samples"] == 5

    # a non-finite input row (a diverged step) is left out of the input metrics
    u2 = u.copy()
    u2[3] = np.nan
    m2 = compute_metrics(t, ee_pos, ee_ori, u2, thr, mot, (lo, hi), dt, 0.5, "diverged")
    assert m2["energy_thrusters"] == pytest.approx((9 * 1.0 + 9 * 0.25) * dt, rel=1e-12)
    assert m2["saturated_fraction_joints"] == pytest.approx(2 / 9, rel=1e-12)
    # a non-finite error in the steady state makes the tracking metrics NaN, not a number
    p3 = ee_pos.copy()
    p3[7] = np.nan
    m3 = compute_metrics(t, p3, ee_ori, u, thr, mot, (lo, hi), dt, 0.5, "diverged")
    assert all(math.isnan(m3[k]) for k in ("pos_mean_cm", "pos_max_cm", "pos_std_mm",
                                           "ori_mean", "ori_max", "ori_std"))
    # no steady-state sample at all
    m4 = compute_metrics(t[:3], ee_pos[:3], ee_ori[:3], u[:3], thr, mot, (lo, hi), dt, 0.5,
                         "diverged")
    assert m4["steady_state_samples"] == 0 and math.isnan(m4["pos_mean_cm"])
