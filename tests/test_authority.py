"""Disturbances sized to each plant (vmsctl.plants.authority, issue 26 item 2), the doctor's
authority
flag, the saturation diagnostics of a run that loses control, and the plant-gain procedure's
pieces (benchmarks.tune.plant_gains). No closed-loop run: each test takes seconds."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vmsctl.config import ExperimentConf
from vmsctl.errors import ConfigError
from vmsctl.plants.authority import axis_authority, check_ratio, dof_authority
from vmsctl.plants.plant import Plant
from vmsctl.sim.diagnostics import loss_cause, saturation_onsets
from vmsctl.sim.validate import validate

ROOT = Path(__file__).resolve().parent.parent


# ---------------------------------------------------------------- the LP
def test_two_thrusters_by_hand():
    """Surge = u1 + u2, yaw = u1 - u2, each u in [-1, 2]. Pure surge: u1 = u2 = t/2, so
    +4 (u = 2) and -2 (u = -1); pure yaw: u1 = -u2 = t/2, bounded by -1 on one side: 2 both
    ways. The authority is the smaller sense."""
    B = np.array([[1.0, 1.0], [1.0, -1.0]])
    lo, hi = np.array([-1.0, -1.0]), np.array([2.0, 2.0])
    assert axis_authority(B, lo, hi, 0, 1.0) == pytest.approx(4.0)
    assert axis_authority(B, lo, hi, 0, -1.0) == pytest.approx(2.0)
    assert axis_authority(B, lo, hi, 1, 1.0) == pytest.approx(2.0)
    assert axis_authority(B, lo, hi, 1, -1.0) == pytest.approx(2.0)


def test_pure_axis_and_unbounded():
    """One thruster that pushes surge and yaw together has no pure surge (others held at
    zero): authority 0; an unlimited actuator gives an unbounded LP."""
    B = np.array([[1.0], [0.5]])
    assert axis_authority(B, np.array([-1.0]), np.array([1.0]), 0) == 0.0
    assert axis_authority(np.eye(1), np.array([-np.inf]), np.array([np.inf]), 0) == np.inf


def test_uvms_joints_are_their_motor_limits():
    """On the UVMS the thrusters sit on the base: a joint's authority is its motor's
    gear x min(|lo|, |hi|) (joint B: 0.6 N m); the base's surge differs by sense (the T200s'
    [-40.2, 50] N)."""
    p = Plant.load(ROOT / "mjcf" / "uvms" / "uvms.xml", "ee", "base", "work")
    d = p.make_data()
    a, plus, minus = dof_authority(p, d, both=True)
    m = p.model
    for k, act in enumerate(p.motors):
        lim = min(abs(m.actuator_ctrlrange[act]).tolist()) * abs(m.actuator_gear[act, 0])
        assert a[6 + k] == pytest.approx(lim, rel=1e-9)
    assert a[9] == pytest.approx(0.6)
    assert plus[0] > minus[0] == pytest.approx(a[0])
    assert np.all(a[:6] > 0)


def test_unlimited_actuators_are_refused():
    p = Plant.load(ROOT / "mjcf" / "space" / "space.xml", "ee", "base", "work")
    p.model.actuator_ctrllimited[:] = 0
    p.model.actuator_forcelimited[:] = 0
    with pytest.raises(ConfigError, match="disturbance.scale"):
        dof_authority(p, p.make_data())


# ---------------------------------------------------------------- config and errors
@pytest.mark.parametrize("key,value", [("scale", "relative"), ("ratio", -0.1),
                                       ("ratio", "abc"), ("ratio", [0.1, float("nan")]),
                                       ("ratio", True)])
def test_bad_scale_or_ratio_is_refused(key, value):
    c = ExperimentConf()
    setattr(c.disturbance, key, value)
    with pytest.raises(ConfigError, match=f"disturbance.{key}"):
        validate(c)


def test_ratio_of_the_wrong_length():
    with pytest.raises(ConfigError, match="disturbance.ratio"):
        check_ratio([0.1, 0.2], 10)
    assert check_ratio(0.2, 3).tolist() == [0.2, 0.2, 0.2]


def test_bad_ratio_on_the_command_line_is_one_line_exit_2():
    r = subprocess.run([sys.executable, "-m", "benchmarks.run", "disturbance.ratio=-1",
                        "quiet=true"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "disturbance.ratio=-1" in lines[0], r.stderr


def _compose(*overrides):
    from benchmarks.tune.study import compose_experiment

    return compose_experiment(list(overrides))


def test_aiauv_paper_disturbance_is_unchanged():
    """The paper's scenario keeps f = 1 absolute in every component."""
    from vmsctl.sim.experiment import Experiment

    for sc in ("paper", "short"):
        c = _compose(f"scenario={sc}")
        assert c["disturbance"]["scale"] == "absolute" and c["disturbance"]["value"] == 1.0
    e = Experiment(_compose("scenario=short"))
    assert e.disturbance.f.tolist() == [1.0] * 14


@pytest.mark.parametrize("plant", ["uvms", "space"])
def test_plant_scenarios_size_f_to_authority(plant):
    """Every f_i of the plant's own scenarios is 0.1 x authority_i (so <= 0.5 of it);
    disturbance.scale=absolute gives back f = 1."""
    from vmsctl.sim.experiment import Experiment

    for sc in (plant, f"{plant}_short"):
        c = _compose(f"plant={plant}", f"scenario={sc}")
        assert c["disturbance"]["scale"] == "authority"
    e = Experiment(_compose(f"plant={plant}", f"scenario={plant}_short"))
    a = dof_authority(e.plant, e.data)
    np.testing.assert_allclose(e.disturbance.f, 0.1 * a, rtol=1e-12)
    e2 = Experiment(_compose(f"plant={plant}", f"scenario={plant}_short",
                             "disturbance.value=2"))  # a multiple of ratio x authority
    np.testing.assert_allclose(e2.disturbance.f, 0.2 * a, rtol=1e-12)
    e = Experiment(_compose(f"plant={plant}", f"scenario={plant}_short",
                            "disturbance.scale=absolute"))
    assert e.disturbance.f.tolist() == [1.0] * e.plant.nv


# ---------------------------------------------------------------- the doctor's flag
def test_doctor_flags_a_component_above_half_the_authority():
    """The UVMS with the paper's absolute f = 1: 1 N m on joint B is 1.67 of its 0.6 N m;
    with the authority scaling nothing is flagged."""
    from benchmarks.doctor import authority_rows
    from vmsctl.sim.experiment import Experiment

    rows = authority_rows(Experiment(_compose("plant=uvms", "scenario=uvms_short",
                                              "disturbance.scale=absolute")))
    flagged = {r["dof"]: r["ratio"] for r in rows if r["flag"]}
    assert flagged == {"B": pytest.approx(1 / 0.6)}
    rows = authority_rows(Experiment(_compose("plant=uvms", "scenario=uvms_short")))
    assert not any(r["flag"] for r in rows)
    assert max(r["ratio"] for r in rows) == pytest.approx(0.1)


# ---------------------------------------------------------------- saturation diagnostics
def test_saturation_onsets_and_cause():
    """Actuator 1 sits at its upper limit from t = 2.3 s; actuator 0 touches its limit for
    one sample only (not sustained)."""
    t = np.arange(0, 5, 0.01)
    u = np.zeros((len(t), 2))
    u[100, 0] = -1.0
    u[230:, 1] = 10.0
    on = saturation_onsets(t, u, np.array([-1.0, -10.0]), np.array([1.0, 10.0]), ["a", "b"])
    assert [(r["actuator"], r["limit"]) for r in on] == [("b", "upper")]
    assert on[0]["t"] == pytest.approx(2.3) and on[0]["fraction_after"] == 1.0
    e = np.where(t < 2.2, 0.17 - 0.05 * t, 0.06 + 0.2 * (t - 2.2))  # min at t = 2.2 s
    cause = loss_cause({"pos_mean_cm": 30.0, "initial_pos_cm": 17.0}, on, t, e)
    assert "growing from t=2.2 s" in cause and "b at its upper limit from t=2.3 s" in cause
    assert loss_cause({"pos_mean_cm": 3.0, "initial_pos_cm": 17.0}, on) is None
    assert "not saturation" in loss_cause({"pos_mean_cm": 30.0, "initial_pos_cm": 17.0}, [])


# ---------------------------------------------------------------- the procedure's pieces
def test_sliding_floor_raises_and_never_lowers():
    from benchmarks.tune.plant_gains import MARGIN, sliding_floor

    margins = [{"Jf": np.array([4.0, 0.1])}, {"Jf": np.array([0.0])}]
    out = sliding_floor(margins, [[1.0, 2.0], 0.5])
    assert out == [[pytest.approx((1 + MARGIN) * 4.0), 2.0], 0.5]
    out = sliding_floor(margins, [[1.0, 2.0], 0.5], scale=[2.0, 1.0])
    assert out[0][0] == pytest.approx(2 * (1 + MARGIN) * 4.0)


def test_write_gain_set_replaces_only_its_block(tmp_path):
    from benchmarks.tune.plant_gains import write_gain_set

    (tmp_path / "controller").mkdir()
    src = (ROOT / "conf" / "controller" / "smc.yaml").read_text()
    (tmp_path / "controller" / "smc.yaml").write_text(src)
    g = {"kp": 3.0, "kd": [[1.0, 2.0], 10000.0], "ks": [[0.5, 1.5e-5], 3.0]}
    write_gain_set("smc", "uvms", g, "test", conf_dir=tmp_path)
    new = (tmp_path / "controller" / "smc.yaml").read_text()
    assert "  uvms:  # test\n    kp: 3\n    kd: [[1, 2], 10000]\n    ks: [[0.5, 0.000015], 3]\n" \
        in new
    import re

    block = re.compile(r"^  uvms:.*\n(?:    .*\n)*", re.M)
    assert block.sub("", new) == block.sub("", src)  # every other line as it was
    import yaml

    assert yaml.safe_load(new)["gain_sets"]["uvms"]["kd"] == [[1, 2], 10000]


def test_run_margin_correction():
    """A task the disturbance reaches at the start (D = 4) with run margin -2 gets its floor
    x (4 + 2) / 4; one inactive at the start (D = 0) with margin -1 gets 1.25 added."""
    from benchmarks.tune.plant_gains import MARGIN, raise_for_run_margins

    margins = [{"task": "ee", "Jf": np.array([4.0, 1.0]), "disturbance": 4.0},
               {"task": "j", "Jf": np.array([0.0]), "disturbance": 0.0},
               {"task": "k", "Jf": np.array([0.0]), "disturbance": 0.0}]
    ks, raised = raise_for_run_margins(margins, [[5.0, 5.0], 0.5, 0.7],
                                       {"sliding_margin_ee": -2.0, "sliding_margin_j": -1.0,
                                        "sliding_margin_k": 0.3})
    assert raised
    assert ks[0] == [pytest.approx((1 + MARGIN) * 4.0 * 1.5), 5.0]
    assert ks[1] == pytest.approx(0.5 + (1 + MARGIN) * 1.0) and ks[2] == 0.7
    assert raise_for_run_margins(margins, [[5.0, 5.0], 0.5, 0.7], {}) == \
        ([[5.0, 5.0], 0.5, 0.7], False)


def test_joints_at_limit():
    """A UVMS joint set to its range's upper end is reported; the keyframe's are not."""
    from vmsctl.sim.loop import joints_at_limit

    p = Plant.load(ROOT / "mjcf" / "uvms" / "uvms.xml", "ee", "base", "work")
    d = p.make_data()
    assert joints_at_limit(p, d) == []
    j = p.hinge_joints[-1]
    d.qpos[p.model.jnt_qposadr[j]] = p.model.jnt_range[j][1]
    assert joints_at_limit(p, d) == [p.names["joints"][-1]]


def test_recorded_verdicts():
    """Every law of both plant records has a verdict that starts with feasible / infeasible
    and gives its reasons; the reference (12) is feasible by construction of the budget."""
    from benchmarks.tune.plant_gains import LAWS, recorded_verdict

    for plant in ("uvms", "space"):
        for law in LAWS:
            v = recorded_verdict(plant, law)
            assert v == "feasible" or v.startswith("infeasible: "), (plant, law, v)
        assert recorded_verdict(plant, "standard") == "feasible"
    assert recorded_verdict("nosuch", "smc") is None


def test_scaled_gains_keeps_the_sliding_floor():
    from benchmarks.tune.plant_gains import scaled_gains

    g = {"kp": 3.0, "kd": [[10.0, 20.0], 4.0], "ks": [[8.0, 1.0], 2.0]}
    out = scaled_gains(g, 0.5, ks_floor=[[5.0, 0.0], 1.5])
    assert out["kp"] == 1.5 and out["kd"] == [[5.0, 10.0], 2.0]
    assert out["ks"] == [[5.0, 0.5], 1.5]  # 4 -> floor 5, 0.5 free, 1 -> floor 1.5


def test_authority_cap_bisects_and_reports_infeasible(monkeypatch):
    """A utilisation u(sigma) = c0 + c1 sigma (per DoF) on a fake start: the cap finds the
    largest sigma with max u <= rho; with c0 > rho no sigma meets it (infeasible, the DoF
    named); with u(1) <= rho the set is unchanged."""
    import benchmarks.tune.plant_gains as pg

    def fake(c0, c1):
        def util(container, gains):
            return np.array([c0 + c1 * gains["kp"] / 2.0, 0.01])
        return util

    g = {"kp": 2.0, "kd": [1.0], "ks": [0.0]}
    monkeypatch.setattr(pg, "start_utilization", fake(0.1, 4.0))
    r = pg.authority_cap({}, g, rho=0.5, steps=30)
    assert r["why"] is None and r["sigma"] == pytest.approx(0.1, rel=1e-3)
    assert max(r["utilization"]) <= 0.5 and r["utilization_uncapped"][0] == pytest.approx(4.1)
    monkeypatch.setattr(pg, "start_utilization", fake(0.6, 4.0))
    r = pg.authority_cap({}, g, rho=0.5)
    assert r["why"].startswith("authority cap: DoF 0 needs 0.6")
    monkeypatch.setattr(pg, "start_utilization", fake(0.1, 0.3))
    r = pg.authority_cap({}, g, rho=0.5)
    assert r["sigma"] == 1.0 and r["gains"] is g


def test_authority_cap_bad_value_is_one_line(capsys):
    from benchmarks.tune.plant_gains import main

    assert main(["plant=space", "--authority-cap", "2"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "vmsctl: error: --authority-cap=2.0 is invalid: expected a fraction in (0, 1]"
