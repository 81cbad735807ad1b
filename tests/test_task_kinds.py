"""Every task kind ``scenario.tasks`` accepts, end to end in a closed loop (issue 18, item 1).

Two stacks cover the five kinds of :data:`vmsctl.sim.scenario.TASK_KINDS` (the paper's
``[ee_pose, base_pose, joints]`` and the position-only ``[ee_position, base_position, joints]``,
m = 14 = d), a third mixes them. For each: the recorded series has the task's error columns
(``*_pos_err`` for every end-effector / base task, ``*_ori_err`` only for a pose task), finite
and at t = 0 equal to the norm of the task's own error recomputed from the stack,
the metrics are finite where the stack defines them (orientation NaN without an ee pose task),
and Fig. 1's panels of the tasks in the stack have lines.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from benchmarks.sweep import aggregate as agg
from benchmarks.sweep import figures as figs
from vmsctl.config import ExperimentConf
from vmsctl.sim.experiment import Experiment
from vmsctl.sim.scenario import TASK_KINDS

STACKS = (
    ("ee_pose", "base_pose", "joints"),
    ("ee_position", "base_position", "joints"),
    ("ee_position", "base_pose", "joints"),
)


def test_the_stacks_cover_every_task_kind():
    assert {k for s in STACKS for k in s} == set(TASK_KINDS)


def _conf(tasks) -> ExperimentConf:
    c = ExperimentConf()
    c.quiet = True
    c.scenario.tasks = list(tasks)
    c.scenario.duration, c.scenario.transient = 0.2, 0.1
    c.sim.record_every = 10
    return c


def _expected_columns(tasks) -> tuple[set[str], set[str]]:
    """(columns that must exist, columns that must not)."""
    have, absent = set(), set()
    for prefix in ("ee", "base"):
        if f"{prefix}_pose" in tasks:
            have |= {f"{prefix}_pos_err", f"{prefix}_ori_err"}
        elif f"{prefix}_position" in tasks:
            have.add(f"{prefix}_pos_err")
            absent.add(f"{prefix}_ori_err")
    return have, absent


@pytest.fixture(scope="module")
def runs():
    out = {}
    for tasks in STACKS:
        exp = Experiment(_conf(tasks))
        res = exp.run()
        out[tasks] = (exp, res)
    return out


@pytest.mark.parametrize("tasks", STACKS, ids=["-".join(s) for s in STACKS])
def test_series_columns_and_metrics_of_each_task_kind(runs, tasks):
    exp, res = runs[tasks]
    assert res.status == "ok", res.message
    ts = res.timeseries
    have, absent = _expected_columns(tasks)
    assert have <= set(ts.columns), sorted(have - set(ts.columns))
    assert not (absent & set(ts.columns)), sorted(absent & set(ts.columns))
    for col in have:
        assert np.all(np.isfinite(ts[col])), col
        if col.endswith("_pos_err"):  # the 10 cm offsets along each axis: 17.3 cm at t = 0
            assert ts[col].iloc[0] == pytest.approx(math.sqrt(3) * 0.1, rel=1e-6), col
        else:  # the orientation starts on its reference and is disturbed by the loop
            assert ts[col].max() > 0, col
    # the first row is the initial state: the recorded norms equal the stack's own errors there
    d0 = mujoco.MjData(exp.model)
    exp.plant.reset(d0)
    mujoco.mj_forward(exp.model, d0)
    err = exp.stack.evaluate(exp.model, d0, 0.0).error
    offs = np.cumsum([0] + exp.stack.dims)
    for i, name in enumerate(exp.stack.names):
        prefix, _, kind = name.partition("_")
        if prefix not in ("ee", "base"):
            continue
        e = err[offs[i]:offs[i + 1]]
        assert ts[f"{prefix}_pos_err"].iloc[0] == pytest.approx(np.linalg.norm(e[:3]),
                                                                rel=1e-12)
        if kind == "pose":
            assert ts[f"{prefix}_ori_err"].iloc[0] == pytest.approx(np.linalg.norm(e[3:6]),
                                                                    rel=1e-12, abs=1e-15)
    m = res.metrics
    assert math.isfinite(m["pos_mean_cm"]) and m["pos_mean_cm"] > 0
    if "ee_pose" in tasks:
        assert math.isfinite(m["ori_mean"]) and m["ori_mean"] > 0
    else:
        assert math.isnan(m["ori_mean"])
    # the metrics' ee position (every step) and the series' (every 10th) are the same signal
    ss = ts[ts.t >= 0.1 - 1e-12]
    assert ss.ee_pos_err.mean() * 100 == pytest.approx(m["pos_mean_cm"], rel=0.05)


@pytest.mark.parametrize("tasks", STACKS, ids=["-".join(s) for s in STACKS])
def test_fig1_panels_of_the_stack_are_not_empty(runs, tasks, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    exp, res = runs[tasks]
    job = agg.Job(tmp_path, {}, {}, {"controller": "csma"}, 0)
    fig = figs._plot_panels([(job, res.timeseries)], {tmp_path: "csma"}, list(figs.FIG1_PANELS),
                           2, "t", None)
    try:
        have, absent = _expected_columns(tasks)
        have |= {"joint_active_err_l1", "joint_inactive_err_l1"}
        for ax, (col, _, _) in zip(fig.axes, figs.FIG1_PANELS, strict=False):
            if col in have:
                assert len(ax.lines) == 1, col
                assert np.isfinite(ax.lines[0].get_ydata()).all(), col
            else:
                assert len(ax.lines) == 0, col
    finally:
        plt.close(fig)
