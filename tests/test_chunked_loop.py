"""The chunked closed loop (vmsctl.sim.loop.ClosedLoop._run_chunked) against the per-step loop.

With the compiled callback the loop steps ``mj_step(m, d, nstep)`` from one recorded step to
the next, the compiled stage recording each step; a chunk in which anything could stop the run
is put back to its start and replayed step by step. Both must give the same job: metrics (but
wall time and rtf) and the time series byte for byte, for ok, diverged and failed runs.
"""

from __future__ import annotations

import json

import mujoco
import pytest

from vmsctl.config import ExperimentConf
from vmsctl.sim import loop
from vmsctl.sim.experiment import Experiment

pytestmark = pytest.mark.usefixtures("no_callback_left")

VOLATILE = ("wall_time", "rtf", "first_step_s")


def conf(**over) -> ExperimentConf:
    c = ExperimentConf()
    c.quiet = True
    for k, v in over.items():
        sec, key = k.split(".")
        setattr(getattr(c, sec), key, v)
    return c


def job_bytes(r) -> tuple[str, str]:
    """What a job writes: metrics.json's content (but the timings) and the CSV."""
    m = {k: v for k, v in r.metrics.items() if k not in VOLATILE}
    return json.dumps(m, sort_keys=True), r.series.to_csv()


def both(c: ExperimentConf, monkeypatch, prepare=None):
    out = {}
    for chunked in (True, False):
        monkeypatch.setattr(loop, "CHUNKED", chunked)
        exp = Experiment(c)
        if prepare is not None:
            prepare(exp)
        out[chunked] = exp.run()
        assert out[chunked].metrics["callback"] == "compiled"
    return out[True], out[False]


def assert_same_job(a, b):
    assert (a.status, a.message) == (b.status, b.message)
    ma, ta = job_bytes(a)
    mb, tb = job_bytes(b)
    assert ma == mb
    assert ta == tb


def test_sampled_mode_run_is_the_per_step_loops(monkeypatch):
    # 100 Hz: samples every 10th step, rows every 10th step from step 0 (the same steps)
    # and a chunk end that is not a row (n_steps - 1 = 304)
    c = conf(**{"scenario.duration": 0.305, "scenario.transient": 0.1,
                "sim.control": "sampled", "sim.control_rate": 100.0})
    a, b = both(c, monkeypatch)
    assert a.status == "ok" and a.metrics["n_steps"] == 305
    assert len(a.series) == 31
    assert a.metrics["controller_evaluations"] == 31
    assert a.metrics["callback_calls"] == 4 * 305
    assert_same_job(a, b)


@pytest.mark.parametrize("control, record_every", [("callback", 10), ("sampled", 7)])
def test_diverging_run_is_the_per_step_loops(monkeypatch, control, record_every):
    # K'_p = 1000 drives a joint task past sim.max_error = 1 rad inside a chunk: the chunk is
    # replayed step by step, so status, message, the step it stops at and the records agree
    c = conf(**{"scenario.duration": 2.0, "scenario.transient": 0.5, "sim.control": control,
                "sim.control_rate": 100.0, "sim.timestep": 0.01, "sim.max_error": 1.0,
                "sim.record_every": record_every, "controller.kp": 1e3})
    a, b = both(c, monkeypatch)
    assert a.status == "diverged" and "task error" in a.message
    n = a.metrics["n_steps"]
    assert 10 < n < 200 and (n - 1) % record_every != 0  # it stopped inside a chunk
    assert_same_job(a, b)


def test_mujoco_warning_divergence_is_the_per_step_loops(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
    c = conf(**{"scenario.duration": 2.0, "scenario.transient": 0.5, "sim.control": "sampled",
                "sim.control_rate": 5.0, "sim.timestep": 0.2, "sim.record_every": 4,
                "controller.kp": 1e3})
    a, b = both(c, monkeypatch)
    assert a.status == "diverged" and "MuJoCo warning" in a.message
    assert_same_job(a, b)


def test_failed_stage_is_the_per_step_loops(monkeypatch):
    def bad_model(exp):  # M_hat = -M: the stage fails at step 0
        exp.controller.model_error = type(exp.controller.model_error)(-1.0, 1.0)

    a, b = both(conf(**{"scenario.duration": 0.05, "scenario.transient": 0.01}), monkeypatch,
                bad_model)
    assert a.status == "failed" and "positive definite" in a.message
    assert_same_job(a, b)


def test_mj_step_exception_inside_a_chunk_is_the_per_step_loops(monkeypatch):
    real = mujoco.mj_step

    def mj_step(m, d, nstep=1):  # MuJoCo raising in the 24th step (a mju_error)
        for _ in range(nstep):
            if d.time >= 0.0235:
                raise mujoco.FatalError("mj_step failed here")
            real(m, d)

    monkeypatch.setattr(mujoco, "mj_step", mj_step)
    a, b = both(conf(**{"scenario.duration": 0.05, "scenario.transient": 0.01}), monkeypatch)
    assert a.status == "failed" and "mj_step failed here" in a.message
    assert a.metrics["n_steps"] == 24
    assert_same_job(a, b)


def test_one_stage_per_step_integrator_is_the_per_step_loops(monkeypatch):
    # Euler: one control-callback call per mj_step (the stage counts the steps by it)
    c = conf(**{"scenario.duration": 0.205, "scenario.transient": 0.1,
                "sim.integrator": "Euler", "sim.control": "sampled", "sim.control_rate": 200.0})
    a, b = both(c, monkeypatch)
    assert a.status == "ok" and a.metrics["callback_calls"] == 205
    assert_same_job(a, b)
