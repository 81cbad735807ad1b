"""The baselines beyond Table 1 (vmsctl.control.laws.baselines, docs/baselines.md): each law's
defining property,
with a negative control that a plausible bug fails, the integral states' stepping rule and
anti-windup, and the fast path held equal to the numpy reference.

Property tests use the exact model (model_error=none), no disturbance and unlimited actuators
unless a test says otherwise.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

import benchmarks  # noqa: F401  (registers the config schemas)
from vmsctl import kernels as K
from vmsctl.control.hierarchy import weighted_pinv
from vmsctl.control.laws.baselines import BASELINE_LAWS
from vmsctl.control.laws.baselines.osc import osc_acceleration
from vmsctl.control.laws.baselines.sta import GSTALaw, phi1, phi2
from vmsctl.control.laws.baselines.state import IntegralState
from vmsctl.control.laws.baselines.tpik import dls_pinv, tpik_velocity
from vmsctl.errors import ConfigError
from vmsctl.sim.experiment import PROJECT_ROOT, Experiment

pytestmark = pytest.mark.usefixtures("no_callback_left")


def conf(law: str, *overrides: str) -> dict:
    """The harness' composed config for ``controller=law`` (its shipped gains), quiet."""
    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base=None):
        cfg = compose("config", overrides=[f"controller={law}", "quiet=true", *overrides])
    return OmegaConf.to_container(cfg, resolve=True)


EXACT = ("model_error=none", "disturbance=none", "plant.actuator_limits=false")


def exact_experiment(law: str, *overrides: str) -> Experiment:
    return Experiment(conf(law, *EXACT, *overrides))


def moved_state(exp: Experiment, seed: int = 3) -> mujoco.MjData:
    """The C-shape start with joint angles and all velocities perturbed (seeded), forwarded."""
    rng = np.random.default_rng(seed)
    d = exp.data
    m = exp.model
    d.qpos[7:] += rng.uniform(-0.3, 0.3, m.nq - 7)
    d.qvel[:] = rng.normal(0.0, 0.2, m.nv)
    mujoco.mj_forward(m, d)
    return d


# ----------------------------------------------------------------------------- OSC
def _task_acc_change(exp: Experiment, projector: str, lower_from: int):
    """Per task: |J_i dqacc| when only the commands of tasks >= ``lower_from`` change, with
    dqacc from MuJoCo's own M (mj_solveM) and the exact model; and |dx_ddot*| applied."""
    d = moved_state(exp)
    x = exp.controller.model_inputs(d, 0.0)
    rng = np.random.default_rng(7)
    xdd = rng.normal(0.0, 1.0, len(x.error))
    offs = np.cumsum([0] + x.dims)
    xdd2 = xdd.copy()
    xdd2[offs[lower_from]:] += rng.normal(0.0, 1.0, len(xdd) - offs[lower_from])
    a1, _ = osc_acceleration(x.J, x.Jdot_zeta, xdd, x.dims, x.M, x.sv_tol, projector)
    a2, _ = osc_acceleration(x.J, x.Jdot_zeta, xdd2, x.dims, x.M, x.sv_tol, projector)
    dtau = x.M @ (a2 - a1)
    dqacc = np.zeros(exp.model.nv)
    mujoco.mj_solveM(exp.model, d, dqacc.reshape(1, -1), dtau.reshape(1, -1))
    return [np.linalg.norm(x.J[offs[i]:offs[i + 1]] @ dqacc) for i in range(len(x.dims))], \
        np.linalg.norm(dqacc)


def test_osc_augmented_strict_priority_and_successive_violates_it():
    exp = exact_experiment("osc")
    # augmented: changing the joint tasks' commands (tasks 2..) moves neither the end
    # effector (task 0) nor the base (task 1), to round-off, through MuJoCo's own dynamics
    acc, total = _task_acc_change(exp, "augmented", lower_from=2)
    assert total > 1e-2  # the lower commands do act
    assert acc[0] < 1e-10 * total and acc[1] < 1e-10 * total, (acc[:2], total)
    # and changing the base command does not move the end effector
    acc, total = _task_acc_change(exp, "augmented", lower_from=1)
    assert acc[0] < 1e-10 * total, (acc[0], total)
    # successive (negative control, Dietrich et al. 2015): the top task is still protected by
    # construction (J_1 N^s = 0), but the joint tasks' commands move the base measurably
    acc, total = _task_acc_change(exp, "successive", lower_from=2)
    assert acc[0] < 1e-10 * total
    assert acc[1] > 1e-3 * total, (acc[1], total)


def test_osc_tracks_a_feasible_top_task_exactly():
    """J_1 qacc + J_1_dot zeta = x_1_ddot* for the full-rank top task (exact model)."""
    exp = exact_experiment("osc")
    d = moved_state(exp)
    x = exp.controller.model_inputs(d, 0.0)
    xdd = np.random.default_rng(1).normal(0.0, 1.0, len(x.error))
    a, ranks = osc_acceleration(x.J, x.Jdot_zeta, xdd, x.dims, x.M, x.sv_tol)
    assert ranks[0] == 6
    np.testing.assert_allclose(x.J[:6] @ a + x.Jdot_zeta[:6], xdd[:6], atol=1e-9)


# ----------------------------------------------------------------------------- TPIK
def _tpik_change(J, dims, project, lam=0.05, eps=0.1, tol=0.01, lower_from=2, seed=5):
    rng = np.random.default_rng(seed)
    xs = rng.normal(0.0, 1.0, J.shape[0])
    offs = np.cumsum([0] + list(dims))
    xs2 = xs.copy()
    xs2[offs[lower_from]:] += rng.normal(0.0, 1.0, len(xs) - offs[lower_from])
    z1, _, _ = tpik_velocity(J, xs, dims, lam, eps, tol, project=project)
    z2, _, _ = tpik_velocity(J, xs2, dims, lam, eps, tol, project=project)
    dz = z2 - z1
    return [np.linalg.norm(J[offs[i]:offs[i + 1]] @ dz) for i in range(len(dims))], \
        np.linalg.norm(dz), z1, xs


def test_tpik_kinematic_priority_at_velocity_level():
    exp = exact_experiment("tpik")
    d = moved_state(exp)
    x = exp.controller.model_inputs(d, 0.0)
    acc, total, zr, xs = _tpik_change(x.J, x.dims, project=True)
    assert total > 1e-2
    assert acc[0] < 1e-10 * total and acc[1] < 1e-10 * total, (acc[:2], total)
    # the top task (full rank, sigma_min > eps: no damping) is met exactly
    S = np.linalg.svd(x.J[:6], compute_uv=False)
    assert S.min() > 0.1
    np.testing.assert_allclose(x.J[:6] @ zr, xs[:6], atol=1e-10)
    # negative control: without the null-space projection (the plausible bug) the joint
    # tasks' references move the end effector (the base twist has no joint-rate component,
    # so the base happens to stay unaffected)
    acc_bad, total_bad, _, _ = _tpik_change(x.J, x.dims, project=False)
    assert acc_bad[0] > 1e-3 * total_bad


def test_dls_variable_damping():
    """lambda^2 = (1 - (s_min/eps)^2) lambda_max^2 below eps, none above; A^+ cut at tol."""
    U, _ = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))
    V, _ = np.linalg.qr(np.random.default_rng(1).normal(size=(5, 5)))
    for S, lam2 in (([2.0, 1.0, 0.5], 0.0), ([2.0, 1.0, 0.05], (1 - 0.25) * 0.1**2)):
        A = U @ np.diag(S) @ V[:3]
        Ash, Ap, k = dls_pinv(A, 0.1, 0.1, tol=0.06)
        s = np.asarray(S)
        np.testing.assert_allclose(Ash, V[:3].T @ np.diag(s / (s**2 + lam2)) @ U.T, atol=1e-12)
        keep = s >= 0.06
        assert k == keep.sum()
        np.testing.assert_allclose(Ap, V[:3].T[:, keep] @ np.diag(1 / s[keep]) @ U.T[keep],
                                   atol=1e-12)


# ----------------------------------------------------------------------------- STA
def _sta_channel(law: GSTALaw, n_steps: int, dt: float, advance: bool = True):
    """The law's super-twisting term on s_dot = F_sta + d(t), |d_dot| <= L = 2 (per element),
    integrated like the closed loop: RK4 stages with w held, w advanced at step boundaries
    from the stage-1 s. Returns (t, s, s_dot)."""
    def d(t):
        return np.array([1.0 + np.sin(2 * t), 0.5 * np.cos(2 * t)])  # |d_dot| <= 2

    @dataclasses.dataclass
    class Out:
        s: np.ndarray
        allocation: object

    sat = type("A", (), {"saturated": np.zeros(1, dtype=bool)})()
    s = np.array([0.5, -0.3])
    ts, ss, sd = [], [], []
    for k in range(n_steps):
        t = k * dt

        def f(tt, x):
            return law.sta_force(x) + d(tt)

        k1 = f(t, s)
        k2 = f(t + dt / 2, s + dt / 2 * k1)
        k3 = f(t + dt / 2, s + dt / 2 * k2)
        k4 = f(t + dt, s + dt * k3)
        ts.append(t), ss.append(s.copy()), sd.append(k1)
        if advance:
            law.advance(Out(s.copy(), sat), dt)
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.array(ts), np.array(ss), np.array(sd)


@pytest.mark.parametrize("k3", [0.0, 1.0])
def test_super_twisting_finite_time_convergence_under_bounded_rate_disturbance(k3):
    L = 2.0
    law = GSTALaw()
    law.k1, law.k2, law.k3 = 1.5 * np.sqrt(L) * 2, 1.1 * L * 2, k3  # Levant's rule x2 margin
    law.bind([2])
    t, s, sd = _sta_channel(law, 8000, 1e-3)
    late = t > 4.0
    # s and s_dot reach (a discretisation-sized neighbourhood of) zero in finite time and
    # stay there although d keeps moving: |s| = O(dt^2), |s_dot| = O(dt)
    assert np.abs(s[late]).max() < 1e-5, np.abs(s[late]).max()
    assert np.abs(sd[late]).max() < 2e-2, np.abs(sd[late]).max()
    # w has learned the disturbance: w -> -d
    dt_end = t[-1]
    np.testing.assert_allclose(law.state.z, -np.array([1 + np.sin(2 * dt_end),
                                                       0.5 * np.cos(2 * dt_end)]), atol=2e-2)
    # negative control: the state never advanced (w = 0; the plausible bug of a law whose
    # integral is not stepped): only the square-root term acts and s stays O((d/k1)^2) away
    law2 = GSTALaw()
    law2.k1, law2.k2, law2.k3 = law.k1, law.k2, k3
    law2.bind([2])
    _, s2, _ = _sta_channel(law2, 8000, 1e-3, advance=False)
    assert np.abs(s2[late]).max() > 1e-2


def test_phi2_is_the_derivative_form_of_phi1():
    """phi2 = phi1' phi1 (Moreno & Osorio 2012), element-wise, away from 0."""
    s = np.array([-2.0, -0.3, 0.01, 0.7, 3.0])
    for k3 in (0.0, 0.8):
        dphi1 = 0.5 / np.sqrt(np.abs(s)) + k3
        np.testing.assert_allclose(phi2(s, k3), dphi1 * phi1(s, k3), rtol=1e-12)


def test_integral_state_anti_windup_clamps_under_saturation():
    st = IntegralState(anti_windup=True)
    st.reset(3)
    st.z[:] = [0.5, -0.5, 0.0]
    st.advance(np.array([1.0, 1.0, 1.0]), 0.1, saturated=True)
    # growing |z| is held, shrinking is allowed, z = 0 does not start to grow
    np.testing.assert_array_equal(st.z, [0.5, -0.4, 0.0])
    st.advance(np.array([1.0, 1.0, 1.0]), 0.1, saturated=False)
    np.testing.assert_allclose(st.z, [0.6, -0.3, 0.1])
    off = IntegralState(anti_windup=False)
    off.reset(1)
    for _ in range(10):
        off.advance(np.array([1.0]), 0.1, saturated=True)
    assert off.z[0] == pytest.approx(1.0)
    bounded = IntegralState(anti_windup=True, z_max=0.25)
    bounded.reset(1)
    for _ in range(10):
        bounded.advance(np.array([1.0]), 0.1, saturated=False)
    assert bounded.z[0] == 0.25


@pytest.mark.parametrize("anti_windup,w_max", [(True, np.inf), (True, 0.3), (False, np.inf)])
def test_compiled_state_update_is_integral_state_advance_bit_for_bit(anti_windup, w_max):
    """kernels.laws.sta_advance (the compiled callback's step-boundary update) against
    GSTALaw.advance / IntegralState.advance: the same bits, the same clamp count, over
    seeded steps with and without saturation (so the clamp and the bound both act)."""
    from vmsctl import kernels as K

    law = GSTALaw()
    law.k1, law.k2, law.k3 = 8.0, [4.0, 2.0], [0.2, 0.0]
    law.state = IntegralState(anti_windup, w_max)
    law.bind([3, 2])
    p = np.array([float(anti_windup), w_max, 1e-3, 0.0])
    k = law.kernel_gains(5)
    w = np.zeros(5)
    rng = np.random.default_rng(9)
    clamped = 0
    for step in range(300):
        s = rng.normal(0.5, 1.0, 5) * 10.0 ** rng.uniform(-6, 1)  # drifts: w grows
        sat = rng.uniform() < 0.5
        out = type("Out", (), {"s": s, "allocation": type("A", (), {
            "saturated": np.array([False, sat, False])})()})()
        law.advance(out, 1e-3)
        clamped += K.sta_advance(w, s, np.array([0.0, float(sat), 0.0]), k, p)
        assert w.tobytes() == law.state.z.tobytes(), step
    assert clamped == law.state.n_clamped
    assert (clamped > 0) == anti_windup
    assert np.abs(w).max() > 0.05 and np.abs(w).max() <= w_max


# ----------------------------------------------------------------------------- closed loop
def test_sta_input_total_variation_10x_below_smc_on_the_paper_scenario():
    """The paper's scenario (40 % model error, f = 1, limits), first 1.5 s: the input's total
    variation sum_k |u[k+1] - u[k]| of sta is at least 10x below SMC's (14)."""
    tv, exps = {}, {}
    for law in ("smc", "sta"):
        exps[law] = exp = Experiment(conf(law, "scenario.duration=1.5",
                                          "scenario.transient=1.0", "sim.record_every=1"))
        r = exp.run()
        assert r.status == "ok", r.message
        u = r.timeseries[[c for c in r.timeseries.columns if c.startswith("u_")]].to_numpy()
        tv[law] = float(np.abs(np.diff(u, axis=0)).sum())
        # the metric the comparison reports is the same sum at full rate
        assert r.metrics["total_variation_thrusters"] + r.metrics["total_variation_joints"] \
            == pytest.approx(tv[law], rel=1e-9)
    assert tv["sta"] * 10 <= tv["smc"], tv
    # the start saturates the thrusters: the anti-windup clamp held w in some steps
    assert exps["sta"].controller.law.state.n_clamped > 0


def test_state_rule_held_over_stages_and_bit_reproducible():
    """w advances by explicit Euler from the recorded stage-1 s only (not from the other RK4
    stages), and two runs are bit-identical."""
    over = ("scenario.duration=0.05", "scenario.transient=0.01", "sim.record_every=1")
    runs = []
    for _ in range(2):
        exp = exact_experiment("sta", *over)
        r = exp.run()
        assert r.status == "ok"
        runs.append((r, exp.controller.law.state.z.copy(), exp))
    (r1, w1, exp), (r2, w2, _) = runs
    np.testing.assert_array_equal(w1, w2)
    s_cols = [c for c in r1.timeseries.columns if c.startswith("s_") and c != "s_norm"]
    assert r1.timeseries[s_cols].equals(r2.timeseries[s_cols])
    law = exp.controller.law
    w = np.zeros(len(s_cols))
    for s in r1.timeseries[s_cols].to_numpy():
        w = w + 0.001 * law.w_rate(s)
    np.testing.assert_allclose(w1, w, rtol=1e-12, atol=1e-15)


def test_gsta_fast_path_equals_the_numpy_reference():
    exp = Experiment(conf("gsta"))
    d = moved_state(exp)
    ctl = exp.controller
    law = ctl.law
    law.state.z[:] = np.random.default_rng(2).normal(0.0, 1.0, law.state.z.shape)
    fast = ctl.evaluate(d)
    assert ctl._fast_path() is not None and not ctl._fast_path().py_law  # the law compiled
    ctl.backend = "numpy"
    ref = ctl.evaluate(d)
    for k in ("tau", "s", "v", "v_r", "error"):
        a, b = getattr(fast, k), getattr(ref, k)
        assert np.abs(a - b).max() <= 1e-9 * max(np.abs(b).max(), 1.0), k
    np.testing.assert_allclose(fast.allocation.u, ref.allocation.u, atol=1e-9)


@pytest.mark.parametrize("law", ["osc", "tpik"])
def test_task_space_fast_model_inputs_equal_the_numpy_reference(law):
    exp = Experiment(conf(law))
    d = moved_state(exp)
    ctl = exp.controller
    fast, ref = ctl.model_inputs(d, 0.3), ctl.model_inputs_reference(d, 0.3)
    for k in ("M", "C", "D", "g", "J", "Jdot_zeta", "error", "xd_dot", "xd_ddot"):
        a, b = getattr(fast, k), getattr(ref, k)
        assert np.abs(a - b).max() <= 1e-9 * max(np.abs(b).max(), 1.0), k
    out_fast = ctl.evaluate(d)
    ctl.backend = "numpy"
    out_ref = ctl.evaluate(d)
    np.testing.assert_allclose(out_fast.tau, out_ref.tau, rtol=0,
                               atol=1e-9 * np.abs(out_ref.tau).max())


def test_osc_compiled_decomposition_equals_numpy():
    exp = exact_experiment("osc")
    d = moved_state(exp)
    x = exp.controller.model_inputs(d, 0.0)
    xdd = np.random.default_rng(4).normal(0.0, 1.0, len(x.error))
    a_n, r_n = osc_acceleration(x.J, x.Jdot_zeta, xdd, x.dims, x.M, x.sv_tol, backend="numpy")
    a_c, r_c = osc_acceleration(x.J, x.Jdot_zeta, xdd, x.dims, x.M, x.sv_tol, backend="numba")
    np.testing.assert_array_equal(r_n, r_c)
    np.testing.assert_allclose(a_c, a_n, rtol=0, atol=1e-9 * np.abs(a_n).max())


@pytest.mark.parametrize("law", ["osc", "osc_successive", "tpik"])
def test_task_space_compiled_law_equals_the_numpy_reference(law):
    """The law compiled (kernels.taskspace, the fused evaluation's branch) = its numpy
    reference: tau and u to 1e-10, the recorded s, v, v_r to 1e-9 (TPIK's zeta_r carries the
    Gram SVD's round-off near the cut), the ranks exactly; TPIK with a non-zero held z."""
    exp = Experiment(conf(law))
    d = moved_state(exp)
    ctl = exp.controller
    if law == "tpik":
        ctl.law.state.z = np.random.default_rng(2).normal(0.0, 1.0, exp.model.nv)
    fast = ctl.evaluate(d)
    fp = ctl._fast_path()
    assert fp is not None and not fp.py_law and fp.ws[fp.wlay[K.W.tsp, 0]] == ctl.law.kernel_code
    got = {k: np.array(getattr(fast, k)) for k in ("tau", "s", "v", "v_r", "error", "ranks")}
    u = np.array(fast.allocation.u)
    ctl.backend = "numpy"
    ref = ctl.evaluate(d)
    for k, tol in (("tau", 1e-10), ("s", 1e-9), ("v", 1e-10), ("v_r", 1e-9), ("error", 1e-10)):
        b = getattr(ref, k)
        assert np.abs(got[k] - b).max() <= tol * max(np.abs(b).max(), 1.0), k
    np.testing.assert_array_equal(got["ranks"], ref.ranks)
    np.testing.assert_allclose(u, ref.allocation.u, rtol=0,
                               atol=1e-10 * np.abs(ref.allocation.u).max())
    if law == "tpik":
        np.testing.assert_allclose(fp.view(fast._out, "zeta_err"), ref.extra["zeta_err"],
                                   rtol=0, atol=1e-9)
    # law_inputs stays the hierarchy's (benchmarks.doctor), not the law branch's buffers
    x_ref, dec_ref, _ = ctl.law_inputs(d, 0.0)
    ctl.backend = "numba"
    x, dec, _ = ctl.law_inputs(d, 0.0)
    np.testing.assert_array_equal(dec.ranks, dec_ref.ranks)
    assert np.abs(x.Lambda - x_ref.Lambda).max() <= 1e-10 * np.abs(x_ref.Lambda).max()


@pytest.mark.parametrize("law", ["osc", "tpik"])
def test_task_space_compiled_callback_is_bit_identical(law):
    """The compiled callback (no Python per stage) = the Python callback bit for bit, TPIK's
    integral state included (held in the kernel over a step, advanced by the loop)."""
    runs = []
    for compiled in ("true", "false"):
        exp = Experiment(conf(law, "scenario.duration=0.2", "scenario.transient=0.1",
                              "plant.actuator_limits=false", f"sim.compiled={compiled}"))
        runs.append((exp, exp.run()))
    (e1, r1), (e2, r2) = runs
    assert (r1.metrics["callback"], r2.metrics["callback"]) == ("compiled", "python")
    assert r1.timeseries.equals(r2.timeseries)
    np.testing.assert_array_equal(e1.data.qpos, e2.data.qpos)
    if law == "tpik":
        z1, z2 = e1.controller.law.state.z, e2.controller.law.state.z
        assert np.abs(z1).max() > 1e-4  # the state moved
        np.testing.assert_array_equal(z1, z2)


def test_weighted_pinv_is_the_dynamically_consistent_inverse():
    """Jbar(A) = M^-1 A^T (A M^-1 A^T)^-1 for a full-rank A (what osc_successive uses)."""
    rng = np.random.default_rng(0)
    A = rng.normal(size=(3, 6))
    R = rng.normal(size=(6, 6))
    M = R @ R.T + 6 * np.eye(6)
    Mi = np.linalg.inv(M)
    np.testing.assert_allclose(weighted_pinv(A, M, 1e-9), Mi @ A.T @ np.linalg.inv(A @ Mi @ A.T),
                               atol=1e-12)


@pytest.mark.parametrize("law", BASELINE_LAWS)
def test_each_baseline_runs_the_paper_scenario_briefly(law):
    r = Experiment(conf(law, "scenario.duration=0.2", "scenario.transient=0.1")).run()
    assert r.status == "ok", r.message
    assert r.metrics["controller"] == law
    assert np.isfinite(r.metrics["pos_mean_cm"]) and r.metrics["energy_thrusters"] > 0


@pytest.mark.parametrize("key,value", [("controller.k1", -1.0), ("controller.k2", 0.0),
                                       ("controller.sta_scale", "mass")])
def test_bad_sta_gain_names_the_key(key, value):
    from vmsctl.sim.experiment import to_conf
    from vmsctl.sim.validate import validate

    c = to_conf(conf("gsta"))
    setattr(c.controller, key.split(".")[1], value)
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        validate(c)
