"""A run's ``warnings`` (issue 18, item 10): what a user must know beyond the status.

- the sliding-condition margin K'_s - |Jbar_i^+T f| (:func:`vmsctl.sim.diagnostics.sliding_margin`)
  recomputed independently at the initial state (numpy decomposition, f mapped by hand);
- each threshold of :class:`vmsctl.config.WarningsConf` fires above it and not below;
- end to end: ``scenario.tasks=[ee_position,base_pose,joints]`` ends ``ok`` with saturation,
  sliding-condition and steady-state-error warnings in metrics.json, one ``[law] warning:``
  line each after the summary line, and a warnings column in the table; the paper's run of
  (12) has none of the saturation / error kinds.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd
import pytest

from vmsctl.config import ExperimentConf, WarningsConf
from vmsctl.control.hierarchy import decompose
from vmsctl.sim.diagnostics import (
    boundary_layer_bandwidth,
    run_warnings,
    sliding_margin,
    warning_tags,
)
from vmsctl.sim.experiment import Experiment

ROOT = Path(__file__).resolve().parent.parent


def _conf(**scenario) -> ExperimentConf:
    c = ExperimentConf()
    c.quiet = True
    c.scenario.duration, c.scenario.transient = 0.05, 0.02
    for k, v in scenario.items():
        setattr(c.scenario, k, v)
    return c


def test_sliding_margin_at_the_start_recomputed_by_hand():
    exp = Experiment(_conf())
    res = exp.run()
    m = res.metrics
    # by hand at the initial state: the controller's M (1.4 M), numpy SVDs, f = 1 in the
    # paper's coordinates mapped to qfrc = [R f_lin, f_ang, f_joints]
    d = mujoco.MjData(exp.model)
    exp.plant.reset(d)
    mujoco.mj_forward(exp.model, d)
    M = np.zeros((exp.model.nv, exp.model.nv))
    mujoco.mj_fullM(exp.model, d, M)
    J = exp.stack.evaluate(exp.model, d, 0.0).J
    dec = decompose(J, exp.stack.dims, 1.4 * M, 0.01, backend="numpy")
    R = d.xmat[exp.plant.base_body].reshape(3, 3)
    f = np.ones(exp.model.nv)
    qfrc = np.concatenate([R @ f[:3], f[3:]])
    tf = np.abs(dec.Jbar_pinv.T @ qfrc)
    offs = np.cumsum([0, *exp.stack.dims])
    ee = 5.0 - tf[offs[0]:offs[1]].max()  # K'_s = 5
    assert sliding_margin(dec, exp.controller.Ks, qfrc)[0] == pytest.approx(ee, rel=1e-9)
    # the run's minimum over its samples is at most the initial value (within the 1 ms by
    # which the recorder's base orientation lags the sample)
    assert m["sliding_margin_ee_pose"] <= ee + 1e-3
    assert m["sliding_margin_ee_pose"] == pytest.approx(ee, abs=0.05)  # 50 ms: near the start
    assert -5.0 < ee < 5.0  # the disturbance takes a real part of K'_s at the start
    # the boundary layer's bandwidth of the first task: (K'_d + K'_s/eps)/lambda_min(Lambda_1)
    lam = np.linalg.eigvalsh(dec.Lambda[:6, :6]).min()
    assert m["bandwidth_ee_pose"] == pytest.approx((3.0 + 5.0 / 0.01) / lam, rel=1e-3)
    bw = boundary_layer_bandwidth(dec, exp.controller.Kd, exp.controller.Ks, 0.01)
    assert bw[0] == pytest.approx((3.0 + 5.0 / 0.01) / lam, rel=1e-9)


def test_laws_without_a_sliding_term_record_no_margin():
    c = _conf()
    c.controller.name, c.controller.kp, c.controller.kd, c.controller.ks = "standard", 1.2, 200, 0
    m = Experiment(c).run().metrics
    assert not [k for k in m if k.startswith(("sliding_margin_", "bandwidth_"))]
    assert isinstance(m["warnings"], list)


@pytest.mark.parametrize("law", ["osc", "gsta"])
def test_a_ks_given_to_a_law_without_one_records_no_margin(law):
    """OSC has no K'_s and GSTA replaces it by k1, k2, k3: a K'_s given anyway is unused, so
    no sliding margin (of a condition the law does not have) is recorded."""
    c = _conf()
    c.controller.name, c.controller.ks = law, 5.0
    if law == "gsta":
        c.controller.k1, c.controller.k2, c.controller.k3 = 8.0, 4.0, 0.2
    m = Experiment(c).run().metrics
    assert m["status"] == "ok"
    assert not [k for k in m if k.startswith(("sliding_margin_", "bandwidth_"))]


def test_each_threshold_fires_above_and_not_below():
    th = WarningsConf()
    quiet = {"saturated_fraction_thrusters": 0.2, "saturated_fraction_joints": 0.0,
             "sliding_margin_ee_pose": 0.3, "sliding_margin_ee_pose_t": 0.0,
             "bandwidth_ee_pose": 900.0, "active_set_switch_rate": 4.0, "pos_mean_cm": 17.0,
             "initial_pos_cm": 17.3}
    assert run_warnings(quiet, th, 1e-3) == []
    loud = {"saturated_fraction_thrusters": 0.64, "saturated_fraction_joints": 0.3,
            "sliding_margin_ee_pose": -1.2, "sliding_margin_ee_pose_t": 0.25,
            "bandwidth_ee_pose": 1781.0, "active_set_switch_rate": 12.0, "pos_mean_cm": 62.3,
            "initial_pos_cm": 17.3}
    w = run_warnings(loud, th, 1e-3)
    assert warning_tags(w) == ("saturation, sliding condition, boundary layer, "
                               "active-set switching, steady-state error")
    assert len(w) == 6  # saturation twice (thrusters, joints)
    assert "margin -1.2 at t=0.250 s" in w[2]
    # a stricter key makes the quiet run warn; a looser one silences the loud run
    strict = WarningsConf(saturation=0.1, sliding_margin=0.5, bandwidth_dt=0.5, switch_rate=1,
                          error_growth=0.5)
    assert len(run_warnings(quiet, strict, 1e-3)) == 5
    loose = WarningsConf(saturation=1, sliding_margin=-2, bandwidth_dt=2, switch_rate=20,
                         error_growth=4)
    assert run_warnings(loud, loose, 1e-3) == []
    # the bandwidth is per control period: sampled at 250 Hz, 900 1/s is 3.6 per period
    assert warning_tags(run_warnings(quiet, th, 4e-3)) == "boundary layer"
    assert warning_tags("not a list") == "" and warning_tags([]) == ""


def test_disabled_warnings_give_an_empty_list():
    c = _conf()
    c.warnings.enabled = False
    m = Experiment(c).run().metrics
    assert m["warnings"] == [] and "sliding_margin_ee_pose" not in m


def test_a_bad_task_stack_warns_end_to_end(tmp_path):
    """The issue's example on the short scenario (7 s, steady state after 5 s): status ok,
    but saturated, the sliding condition fails and the ee error ends far above its initial
    17 cm (measured 62 cm, thrusters saturated 75 %)."""
    cmd = [sys.executable, "-m", "benchmarks.run", "-m",
           "scenario.tasks=[ee_position,base_pose,joints]", "scenario=short",
           "quiet=true", "+hydra.callbacks.aggregate.figures=false",
           f"hydra.sweep.dir={tmp_path}"]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "0" / "metrics.json").read_text())
    assert m["status"] == "lost"  # further from the target than at the start
    tags = warning_tags(m["warnings"])
    for kind in ("saturation", "sliding condition", "steady-state error"):
        assert kind in tags, m["warnings"]
    assert m["pos_mean_cm"] > m["initial_pos_cm"] == pytest.approx(100 * math.sqrt(0.03))
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("[csma] warning: ")]
    assert [ln.removeprefix("[csma] warning: ") for ln in lines] == m["warnings"]
    df = pd.read_csv(tmp_path / "table2.csv", keep_default_na=False)
    ours = df[df.source == "vmsctl"]
    assert list(ours.warnings) == [tags]
    assert list(ours.status) == ["lost"]
    assert "paper" not in set(df.source)  # scenario=short: no paper rows beside it
    md = (tmp_path / "table2.md").read_text()
    assert "| warnings" in md and f"warning: {m['warnings'][0]}" in md


def test_bandwidth_with_per_direction_gains_is_the_generalised_eigenvalue():
    """Lambda s_dot = -G s: the fastest rate is max eig(G, Lambda), not max(G)/min(Lambda),
    which pairs the largest gain with the lightest direction (an overstatement)."""
    import types

    import scipy.linalg

    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 6))
    lam = A @ A.T + 0.05 * np.eye(6)
    dec = types.SimpleNamespace(dims=[6], ranks=[6], Lambda=lam)
    kd, ks = np.diag([3.0, 3, 3, 40, 40, 40]), np.diag([5.0, 5, 5, 1, 1, 1])
    g = np.diag(kd) + np.diag(ks) / 0.01
    bw = boundary_layer_bandwidth(dec, kd, ks, 0.01)[0]
    assert bw == pytest.approx(scipy.linalg.eigh(np.diag(g), lam, eigvals_only=True).max(),
                               rel=1e-9)
    assert bw < 0.99 * g.max() / np.linalg.eigvalsh(lam).min()
    # a cut direction (Lambda singular there) has no dynamics: only the range counts
    U = np.linalg.qr(rng.normal(size=(6, 6)))[0]
    lam2 = U @ np.diag([0, 0, 1.0, 2, 3, 4]) @ U.T
    dec2 = types.SimpleNamespace(dims=[6], ranks=[4], Lambda=lam2)
    W = U[:, 2:] / np.sqrt([1.0, 2, 3, 4])
    expect = np.linalg.eigvalsh(W.T @ np.diag(g) @ W).max()
    assert boundary_layer_bandwidth(dec2, kd, ks, 0.01)[0] == pytest.approx(expect, rel=1e-9)
