"""The compiled control callback (vmsctl.sim.compiled_callback) against the Python callback.

Both compute the same closed loop; on the same configuration their metrics and recorded time
series are bit-identical (the stage function calls the same compiled kernel on the same
inputs; M from MuJoCo's sparse inertia equals mj_fullM exactly). Configurations the compiled
callback does not cover fall back to the Python one, and errors come back as statuses.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from same_run import assert_same_run

from vmsctl.config import ExperimentConf
from vmsctl.sim import compiled_callback as _callback
from vmsctl.sim.disturbances import ConstantDisturbance
from vmsctl.sim.experiment import Experiment

# every test starts and ends without a process-global control callback (conftest)
pytestmark = pytest.mark.usefixtures("no_callback_left")


def conf(law="csma", duration=0.2, transient=0.1, **over) -> ExperimentConf:
    c = ExperimentConf()
    c.quiet = True
    c.controller.name = law
    c.scenario.duration = duration
    c.scenario.transient = transient
    for k, v in over.items():
        sec, key = k.split(".")
        setattr(getattr(c, sec), key, v)
    return c


def run_both(c: ExperimentConf):
    out = {}
    for compiled in (True, False):
        c.sim.compiled = compiled
        out[compiled] = Experiment(c).run()
    assert out[True].metrics["callback"] == "compiled"
    assert out[False].metrics["callback"] == "python"
    return out[True], out[False]




@pytest.mark.parametrize("law", ["standard", "hydrodynamic", "smc", "csma"])
def test_compiled_equals_python_callback_mode(law):
    a, b = run_both(conf(law))
    assert a.status == "ok"
    assert a.metrics["callback_calls"] == 4 * a.metrics["n_steps"]
    assert a.metrics["controller_evaluations"] == 4 * a.metrics["n_steps"]
    assert_same_run(a, b)


# the super-twisting laws' gains (conf/controller/gsta.yaml; ExperimentConf's default is 0)
STA_GAINS = {"controller.k1": 8.0, "controller.k2": 4.0, "controller.k3": 0.2}


def run_both_with_state(c: ExperimentConf):
    """run_both, and each run's law state after it (z, clamped steps)."""
    out = {}
    for compiled in (True, False):
        c.sim.compiled = compiled
        exp = Experiment(c)
        r = exp.run()
        out[compiled] = (r, exp.controller.law.state.z.copy(), exp.controller.law.state.n_clamped)
    assert out[True][0].metrics["callback"] == "compiled"
    assert out[False][0].metrics["callback"] == "python"
    return out[True], out[False]


@pytest.mark.parametrize("law,mode", [("sta", "callback"), ("gsta", "callback"),
                                      ("gsta", "sampled")])
def test_compiled_equals_python_for_the_super_twisting_state(law, mode):
    """STA/GSTA: the held state w is advanced inside the compiled stage (kernels.callback)
    and by the loop with the Python callback; runs, w after the run (z_N) and the anti-windup
    clamp count are bit-identical, in callback and sampled mode (w advances every step)."""
    rate = {"sim.control_rate": 250.0} if mode == "sampled" else {}
    c = conf(law, duration=0.2, **STA_GAINS, **{"sim.control": mode}, **rate)
    (a, wa, na), (b, wb, nb) = run_both_with_state(c)
    assert a.status == "ok"
    assert_same_run(a, b)
    np.testing.assert_array_equal(wa, wb)
    assert na == nb > 0  # the paper's start saturates: the clamp held w in some steps
    assert np.abs(wa).max() > 0.1  # w moved (a frozen state would also be "equal")
    if mode == "sampled":
        assert a.metrics["controller_evaluations"] == a.metrics["n_steps"] // 4


@pytest.mark.parametrize("rule", ["smooth", "damped"])
def test_compiled_equals_python_callback_continuous_rank_rule(rule):
    """controller.rank_rule=smooth|damped runs the compiled callback, bit for bit the Python
    one (sv_tol = 0.02: the AIAUV's joint tasks start inside the smooth rule's band)."""
    a, b = run_both(conf("hydrodynamic", **{"controller.rank_rule": rule,
                                            "controller.sv_tol": 0.02}))
    assert a.status == "ok"
    assert_same_run(a, b)


def test_compiled_equals_python_sampled_mode_250hz():
    a, b = run_both(conf(**{"sim.control": "sampled", "sim.control_rate": 250.0}))
    assert a.metrics["controller_evaluations"] == a.metrics["n_steps"] // 4
    assert_same_run(a, b)


@pytest.mark.parametrize("kind,params", [
    ("none", {}),
    ("step", {"value": 2.0, "t_start": 0.05}),
    ("sinusoid", {"value": 3.0, "frequency": 5.0}),
    ("noise", {"value": 2.0, "bandwidth": 4.0, "seed": 3}),
    ("current", {"current": [0.2, -0.1, 0.0]}),
])
def test_compiled_equals_python_for_each_disturbance(kind, params):
    c = conf(duration=0.1, transient=0.05)
    c.disturbance.kind = kind
    for k, v in params.items():
        setattr(c.disturbance, k, v)
    a, b = run_both(c)
    if kind in ("noise", "sinusoid"):
        # the kernel's sin may differ from math.sin / numpy's by an ulp, and numpy sums the
        # noise's 32 sinusoids pairwise; equal to round-off
        np.testing.assert_allclose(a.timeseries.to_numpy(float), b.timeseries.to_numpy(float),
                                   rtol=1e-9, atol=1e-12)
    else:
        assert_same_run(a, b)


@pytest.mark.parametrize("kind", ["constant", "step", "sinusoid", "noise", "none", "current"])
def test_compiled_disturbance_form_maps_like_paper_to_qfrc(aiauv, random_state, kind):
    """The kernel's f(t) -> qfrc_applied ([R f_lin, f_ang, f_joints], R of a random base
    orientation) equals Disturbance.apply at several times (the step's gate included)."""
    from vmsctl import kernels as K
    from vmsctl.sim.disturbances import make_disturbance

    dist = make_disturbance(aiauv, kind, value=np.linspace(-2, 3, aiauv.nv), t_start=0.3,
                            frequency=2.0, bandwidth=3.0, seed=1, current=[0.1, 0, 0])
    d = random_state(aiauv, 11)
    table, params = dist.compiled_form()
    ref = np.empty(aiauv.nv)
    got = np.empty(aiauv.nv)
    for t in (0.0, 0.29, 0.3, 0.77, 4.1):
        dist.apply(d, t)
        ref[:] = d.qfrc_applied
        K._cb_disturbance(t, table, params, d.xmat, got)
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)
    assert (kind in ("none", "current")) == (not np.any(ref))


def test_full_m_from_the_sparse_inertia_is_mj_fullM(aiauv, random_state):
    from vmsctl import kernels as K

    m = aiauv.model
    d = random_state(aiauv, 5)
    ref = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, ref)
    M = np.full((m.nv, m.nv), np.nan)
    K.full_m_from_csr(d.M, m.M_rownnz, m.M_rowadr, m.M_colind, M)
    np.testing.assert_array_equal(M, ref)


def test_time_offset_reads_the_stage_time(aiauv):
    import ctypes

    d = mujoco.MjData(aiauv.model)
    off = _callback.time_offset(d)
    for t in (0.0, 1.25, -3.5e7):
        d.time = t
        assert ctypes.c_double.from_address(d._address + off).value == t


def test_uncovered_configurations_fall_back_to_python():
    # bounded allocation: not in the fused kernel
    r = Experiment(conf(duration=0.02, transient=0.01, **{"controller.allocation": "bounded"})
                   ).run()
    assert r.status == "ok" and r.metrics["callback"] == "python"
    # numpy backend, finite differences, and sim.compiled=false
    for over in ({"controller.backend": "numpy"}, {"controller.derivatives": "fd"},
                 {"sim.compiled": False}):
        r = Experiment(conf(duration=0.01, transient=0.005, **over)).run()
        assert r.status == "ok" and r.metrics["callback"] == "python", over
    # a user disturbance (subclass overriding paper_force) and a wrapped evaluate

    class Wobble(ConstantDisturbance):
        def paper_force(self, t):
            return self.f * np.cos(t)

    exp = Experiment(conf(duration=0.01, transient=0.005))
    exp.disturbance = Wobble(exp.plant, 0.5)
    r = exp.run()
    assert r.metrics["callback"] == "python"
    exp = Experiment(conf(duration=0.01, transient=0.005))
    calls = []
    orig = exp.controller.evaluate

    def counted(data, t=None):
        calls.append(1)
        return orig(data, t)

    exp.controller.evaluate = counted
    r = exp.run()
    assert r.metrics["callback"] == "python" and len(calls) == 40


def test_compiled_callback_ignores_another_mjdata_and_reports_it():
    """The callback is process-global: stepping a second MjData while it is installed leaves
    that MjData's ctrl alone and sets a status the loop turns into a failed run."""
    exp = Experiment(conf(duration=0.01, transient=0.005))
    cb = _callback.CompiledCallback.build(exp.controller, exp.disturbance, exp.data,
                                          sampled=False)
    assert cb is not None
    other = mujoco.MjData(exp.model)
    other.ctrl[:] = 0.25
    with cb.installed():
        cb.begin_step(True)
        mujoco.mj_step(exp.model, other)
    assert cb.status == _callback.K.CB_ERR_WRONG_DATA
    assert "another MjData" in cb.status_message()
    np.testing.assert_array_equal(other.ctrl, 0.25)
    assert mujoco.get_mjcb_control() is None


def test_inertia_not_positive_definite_is_a_failed_run(monkeypatch):
    """A non-PD M inside the compiled stage: status, ctrl = 0, the run is 'failed' with the
    Python path's message, and the callback is removed."""
    exp = Experiment(conf(duration=0.01, transient=0.005))
    exp.controller.model_error = type(exp.controller.model_error)(-1.0, 1.0)  # M_hat = -M
    r = exp.run()
    assert r.metrics["callback"] == "compiled"
    assert r.status == "failed"
    assert "not symmetric positive definite" in r.message
    c = conf(duration=0.01, transient=0.005, **{"sim.compiled": False})
    exp2 = Experiment(c)
    exp2.controller.model_error = type(exp2.controller.model_error)(-1.0, 1.0)
    r2 = exp2.run()
    assert r2.status == "failed" and "not symmetric positive definite" in r2.message


def test_user_task_without_jacobian_dot_runs_with_finite_differences():
    """A user task that gives no jacobian_dot: the controller falls back to derivatives along
    the flow by finite differences (reference path, Python callback), and the run agrees with
    the analytic one to the differences' truncation error."""
    from vmsctl.control.tasks import Task, TaskStack

    class UserJoint(Task):  # a joint task written by a user: error and Jacobian only
        def __init__(self, inner):
            self.inner, self.name = inner, "user_" + inner.name

        @property
        def dim(self):
            return 1

        def error(self, model, data, t):
            return self.inner.error(model, data, t)

        def jacobian(self, model, data):
            return self.inner.jacobian(model, data)

    c = conf(duration=0.05, transient=0.02)
    ref = Experiment(c).run()
    exp = Experiment(c)
    tasks = list(exp.stack.tasks)
    tasks[-1] = UserJoint(tasks[-1])
    exp.stack = TaskStack(tasks, exp.model.nv)
    exp.controller.stack = exp.stack
    assert not exp.controller.analytic
    r = exp.run()
    assert r.status == "ok" and r.metrics["callback"] == "python"
    for k in ("pos_mean_cm", "ori_mean", "energy_thrusters", "energy_joints"):
        assert r.metrics[k] == pytest.approx(ref.metrics[k], rel=1e-6), k


def test_allocation_fallback_in_the_stage_matches_the_allocator(aiauv):
    """At the straight configuration B(q) has rank 13 (no roll authority): B B^T is singular,
    the fused kernel returns ALLOC_FALLBACK and the compiled stage allocates by lstsq, as the
    Allocator does (minimum-norm least squares, clipped, achieved / residual / saturated)."""
    from vmsctl import kernels as K
    from vmsctl.plants.allocation import Allocator

    m = aiauv.model
    d = mujoco.MjData(m)  # qpos0: straight
    mujoco.mj_forward(m, d)
    B = aiauv.actuator_map(d)
    assert np.linalg.matrix_rank(B) == m.nv - 1
    nv, nu, mm = m.nv, m.nu, 20
    lo, hi = aiauv.ctrl_limits()
    alloc = Allocator(lo, hi)
    actfp = np.vstack([m.actuator_gainprm[:, 0], alloc.lower, alloc.upper, alloc._hi_sat,
                       alloc._lo_sat]).astype(float)
    lay = K.fused_layout(nv, mm, nu)
    out = np.zeros(lay["size"][0])
    o, n = lay["B"]
    out[o:o + n] = B.ravel()
    for tau in (np.linspace(-30, 30, nv), np.linspace(-1, 2, nv)):
        out[:nv] = tau
        K._cb_alloc_lstsq(out, nv, nu, mm, actfp)
        ref = alloc(B, tau)
        for name, want in (("u", ref.u), ("achieved", ref.achieved), ("residual", ref.residual),
                           ("saturated", ref.saturated.astype(float))):
            o, n = lay[name]
            np.testing.assert_allclose(out[o:o + n], want, rtol=1e-10, atol=1e-10, err_msg=name)
