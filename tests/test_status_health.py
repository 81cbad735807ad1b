"""Status ``lost``, the per-kind divergence bounds and the tracking warnings (issue 27 item 5;
vmsctl/sim/health.py, docs/status-and-warnings.md).

- the ee orientation error (|v| of the error quaternion, at most 1) has its own divergence
  bound ``sim.max_ori_error``: ``sim.max_error`` (m, rad) can never see it;
- a run whose steady-state ee position error is above its initial error is ``lost``;
- a joint at a bound of its range for more than ``warnings.joint_pinned`` of the steady state,
  or a steady-state ee error above ``warnings.ee_pos_reach`` x the arm's reach or
  ``warnings.ee_ori_rad`` radians, is a warning.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from benchmarks import run as brun
from benchmarks.tune.study import compose_experiment
from vmsctl.config import WarningsConf
from vmsctl.errors import ConfigError
from vmsctl.sim import health


def _run(*overrides: str):
    return brun.build_experiment(compose_experiment(["quiet=true", *overrides])).run()


# ---------------------------------------------------------------------------- units
def test_arm_reach_is_the_jointed_chain_length():
    m = mujoco.MjModel.from_xml_path("mjcf/uvms/uvms.xml")
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "ee")
    expect = float(np.linalg.norm(m.site_pos[site]))
    for name in ("wrist", "elbow", "upper_arm", "shoulder"):  # Reach Alpha 5, not arm_base
        expect += float(np.linalg.norm(m.body_pos[mujoco.mj_name2id(m, 1, name)]))
    assert health.arm_reach(m, site) == pytest.approx(expect, rel=1e-12)
    assert 0.5 < expect < 0.6
    aiauv = mujoco.MjModel.from_xml_path("mjcf/aiauv/aiauv.xml")
    assert health.arm_reach(aiauv, mujoco.mj_name2id(aiauv, 6, "ee")) == pytest.approx(4.5)


def test_lost_and_tracking_rules():
    assert health.lost_message({"pos_mean_cm": 35.0, "initial_pos_cm": 17.3}).startswith(
        "lost: the steady-state ee position error 35 cm is above the initial 17.3 cm")
    assert health.lost_message({"pos_mean_cm": 17.2, "initial_pos_cm": 17.3}) is None
    assert health.lost_message({"pos_mean_cm": math.nan, "initial_pos_cm": 17.3}) is None
    th = WarningsConf()
    w = health.tracking_warnings({"pos_mean_cm": 3.0, "ori_mean": 0.81}, 0.5, th)
    assert [x.split(":")[0] for x in w] == ["tracking error"] * 2
    assert "6.0 % of the arm's reach 0.5 m" in w[0]
    assert f"ee orientation {2 * math.asin(0.81):.3g} rad" in w[1]
    # 2.4 cm of 0.5 m (4.8 %) and 0.2 rad: below both bounds
    assert health.tracking_warnings({"pos_mean_cm": 2.4, "ori_mean": math.sin(0.1)}, 0.5,
                                    th) == []


def test_joint_limit_watch_counts_the_steady_state_only():
    m = mujoco.MjModel.from_xml_path("mjcf/uvms/uvms.xml")
    watch = health.JointLimitWatch(m, transient=1.0, margin=0.01)
    assert watch.names == ["E", "D", "C", "B"]
    q = np.zeros(m.nq)
    q[watch.qadr] = [3.05, 0.0, 1.0, 1.61]  # inside every range
    for k in range(10):
        q[watch.qadr[3]] = 3.22 if k >= 7 else 1.61  # B at its upper bound from k = 7
        watch.sample(k, 0.2 * k, q)  # t = 0..1.8 s: samples 5..9 are the steady state
    f = watch.fractions(10)
    assert f == {"E": 0.0, "D": 0.0, "C": 0.0, "B": pytest.approx(3 / 5)}
    assert health.joint_limit_warnings(f, WarningsConf()) == [
        "joint limit: B at a bound of its range 60 % of the steady state "
        "(> warnings.joint_pinned=0.2)"]
    assert watch.fractions(8)["B"] == pytest.approx(1 / 3)  # steps < 8 only


# ---------------------------------------------------------------------------- runs
def test_orientation_has_its_own_divergence_bound():
    """sim.max_error=10 never stops on an orientation error; sim.max_ori_error does, at the
    same step on the compiled (chunked) and the Python path."""
    base = ["controller=standard", "scenario=short", "scenario.duration=0.6",
            "scenario.transient=0.3", "sim.max_ori_error=0.01"]
    fast, slow = _run(*base), _run(*base, "sim.compiled=false")
    assert fast.status == slow.status == "diverged"
    assert fast.message == slow.message
    assert "ee orientation error" in fast.message and "> sim.max_ori_error=0.01" in fast.message
    assert fast.metrics["n_steps"] == slow.metrics["n_steps"] < 600
    ok = _run(*base[:-1])
    assert ok.status == "ok" and ok.metrics["ori_max"] > 0.01  # the same run, default bound
    with pytest.raises(ConfigError, match="sim.max_ori_error=1.5 is invalid"):
        _run(*base[:-1], "sim.max_ori_error=1.5")


def test_smc_without_disturbance_is_lost():
    """SMC on the short scenario without disturbance ends 35 cm off from a 17.3 cm start."""
    r = _run("controller=smc", "scenario=short", "disturbance=none")
    assert r.status == r.metrics["status"] == "lost"
    assert r.metrics["pos_mean_cm"] > r.metrics["initial_pos_cm"] > 10
    assert r.message.startswith("lost: the steady-state ee position error")


def test_uvms_standard_carries_tracking_and_joint_limit_warnings():
    # the case: f = 1 N m absolute in every component (the UVMS scenario's former
    # disturbance, above the 0.6 N m wrist motor; the scenario now sizes f to the authority)
    r = _run("controller=standard", "plant=uvms", "scenario=uvms_short", "disturbance=paper",
             "disturbance.scale=absolute")
    assert r.status == "ok"
    kinds = [w.split(":")[0] for w in r.metrics["warnings"]]
    assert "tracking error" in kinds, r.metrics["warnings"]
    assert any(w.startswith("tracking error: ee orientation") for w in r.metrics["warnings"])
    assert r.metrics["arm_reach_m"] == pytest.approx(0.567, abs=1e-3)
    # the wrist (joint B) sits at its bound through the steady state
    assert any(w.startswith("joint limit: B at a bound of its range") for w in
               r.metrics["warnings"]), r.metrics["warnings"]
    assert r.metrics["joint_limit_fraction"] > 0.9


def test_rtf_leaves_the_first_step_out():
    """A slow first evaluation (as a compile or cache load is) counts in wall_time and
    first_step_s, not in rtf (issue 27 item 12)."""
    import time

    exp = brun.build_experiment(compose_experiment(
        ["quiet=true", "controller=standard", "scenario=short", "scenario.duration=0.3",
         "scenario.transient=0.1", "sim.compiled=false"]))
    evaluate, calls = exp.control.evaluate, []

    def slow_first(d):
        if not calls:
            time.sleep(1.0)
        calls.append(1)
        return evaluate(d)

    exp.control.evaluate = slow_first
    m = exp.run().metrics
    assert m["first_step_s"] >= 1.0 and m["wall_time"] >= 1.0
    after = m["wall_time"] - m["first_step_s"]
    assert m["rtf"] == pytest.approx((m["sim_time"] - 0.001) / after, rel=0.05)
    assert m["rtf"] > 1.5 * m["sim_time"] / m["wall_time"]  # the old ratio counted the sleep
