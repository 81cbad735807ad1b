"""The fused evaluation (controller backend ``numba``) against the numpy reference path.

The fused kernel (:func:`vmsctl.kernels.fused_evaluate`) re-implements, in one compiled call,
what :meth:`HierarchicalController.law_inputs` does with ``backend="numpy"`` (MuJoCo's Jacobian
formulas on cdof/cdof_dot/cvel, the hierarchy with a Jacobi SVD, v_r, the derivatives along
the flow, the law, the allocation). Only the order of floating-point operations differs.

| quantity                                   | tolerance   | measured (seeds below)      |
|--------------------------------------------|-------------|-----------------------------|
| body/site/geom Jacobians vs mj_jac/jacDot  | 1e-12 abs   | 0 (same formulas)           |
| C, g, D vs vmsctl.plants.dynamics                 | 1e-12 rel   | <= 3e-16                    |
| Jacobi SVD vs LAPACK (U S V^T, S)          | 1e-12 rel   | ~1e-15                      |
| Jbar^+, Lambda, v_r (no derivative)        | 5e-11 rel   | <= 8.1e-14                  |
| tau, Gamma, vr_dot (and the variants)      | 5e-11 rel   | <= 3.8e-12                  |
| u (B^+ tau, clipped)                       | 5e-11 rel   | <= 6.3e-13 (cond B ~ 16)    |
| tau along 50 closed-loop RK4 steps (CSMA)  | 5e-11 rel   | 1.8e-13                     |

Each tolerance is about 10x the worst measured value (mujoco 4.1.0, numpy 2.4.6),
so a real error shows while other LAPACK builds' round-off still passes.

Both paths take the derivatives analytically (``derivatives=analytic``: Jbar^+_dot and
v_r_dot from dJ/dt and Mdot = C + C^T, :func:`vmsctl.control.hierarchy.decomposition_rate`); no
finite
difference is involved, and ``deriv_step`` is unused by either (checked below). Gamma and
vr_dot differ more than Jbar^+ because the rates chain several products and solves of
round-off-different factors (the Jacobi SVD vs LAPACK's).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import random_state

from vmsctl import kernels as K
from vmsctl.control.controller import Gains, HierarchicalController, ModelError
from vmsctl.control.laws import LAWS, CSMALaw, make_law
from vmsctl.plants.allocation import Allocator
from vmsctl.plants.dynamics import coriolis_matrix, gravity_vector, linear_damping_matrix
from vmsctl.plants.plant import Plant
from vmsctl.sim.scenario import ScenarioSpec, build_stack

SEEDS = range(6)
RTOL = 5e-11  # measured worst 3.8e-12 (tau of the variants), see the table above
TOL: dict[str, float] = {}  # per-quantity exceptions (none needed: u measured 6.3e-13)


def rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    nb = np.linalg.norm(b)
    return float(np.linalg.norm(a - b) / nb) if nb > 0 else float(np.linalg.norm(a))


def _pair(plant: Plant, law: str = "csma", use_vr: bool = False,
          me: ModelError | None = None, allocation: str = "lsq_clip", **gains):
    data = plant.make_data()
    stack = build_stack(plant, data, ScenarioSpec())
    lo, hi = plant.ctrl_limits()
    out = []
    for backend in ("numba", "numpy"):
        out.append(HierarchicalController(
            plant, stack, make_law(law, use_vr=use_vr), Gains(kp=3, kd=3, ks=5, **gains),
            model_error=me or ModelError(1.4, 1.4), allocator=Allocator(lo, hi, allocation),
            backend=backend))
    return out


def _compare(fast: HierarchicalController, ref: HierarchicalController, d, t) -> dict:
    of, on = fast.evaluate(d, t), ref.evaluate(d, t)
    np.testing.assert_array_equal(of.ranks, on.ranks)
    xf, df, _ = fast.law_inputs(d, t)
    xn, dn, _ = ref.law_inputs(d, t)
    np.testing.assert_allclose(of.error, on.error, rtol=0, atol=1e-14)  # quaternion round-off
    return {
        "tau": rel(of.tau, on.tau),
        "u": rel(of.allocation.u, on.allocation.u),
        "residual": abs(np.linalg.norm(of.allocation.residual)
                        - np.linalg.norm(on.allocation.residual))
        / max(np.linalg.norm(on.tau), 1.0),
        "Jbar_pinv": rel(df.Jbar_pinv, dn.Jbar_pinv),
        "Lambda": rel(df.Lambda, dn.Lambda),
        "Gamma": rel(xf.Gamma_d + xf.Gamma_s, xn.Gamma_d + xn.Gamma_s),
        "Delta": rel(xf.Delta_d + xf.Delta_nd, xn.Delta_d + xn.Delta_nd),
        "v_r": rel(xf.v_r, xn.v_r),
        "vr_dot": rel(xf.vr_dot, xn.vr_dot),
        "v": rel(of.v, on.v),
        "s": rel(of.s, on.s) if np.linalg.norm(on.s) > 0 else 0.0,
        "decomposition.Jbar": rel(of.decomposition.Jbar, on.decomposition.Jbar),
    }


FUSED_LAWS = ("standard", "hydrodynamic", "smc", "csma", "sta", "gsta")


def _set_sta(ctls, seed: int, scale: str = "force") -> None:
    """The super-twisting laws' gains (per task, k3 = 0 for sta) and a seeded nonzero held
    state w, the same on each controller's law (the kernel reads w from its records)."""
    w = np.random.default_rng(50 + seed).normal(0.0, 2.0, ctls[0].stack.m)
    for c in ctls:
        law = c.law
        law.k1, law.k2 = np.linspace(8.0, 1.0, len(c.stack.dims)).tolist(), 4.0
        if law.name == "gsta":
            law.k3 = 0.2
        law.scale = scale
        law.bind(c.stack.dims)
        law.state.z[:] = w


@pytest.fixture(scope="module")
def pairs(aiauv):
    return {name: _pair(aiauv, name) for name in LAWS if name in FUSED_LAWS}


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("law", FUSED_LAWS)
def test_fused_equals_numpy_reference(pairs, aiauv, law, seed):
    fast, ref = pairs[law]
    if law in ("sta", "gsta"):  # (14) with the super-twisting term: gains and state w
        _set_sta((fast, ref), seed, scale="inertia" if seed == SEEDS[-1] else "force")
    assert fast._fast_path() is not None and ref._fast_path() is None
    assert not fast._fast_path().py_law  # the law itself in the kernel
    d = random_state(aiauv, seed)
    res = _compare(fast, ref, d, 0.37 * seed)
    bad = {k: v for k, v in res.items() if not v <= TOL.get(k, RTOL)}
    assert not bad, bad


# the continuous rank rules: sv_tol = 0.02 puts the AIAUV's joint tasks' weighted singular
# values (0.01-0.04) inside the smooth rule's band [0.01, 0.03] at these states (checked).
# Measured worst over the seeds: tau 2.5e-11 (smooth; 3.6e-12 damped), Jbar^+ 3.2e-13.
RANK_RTOL = 1e-10


@pytest.fixture(scope="module")
def rule_pairs(aiauv):
    return {(law, rule): _pair(aiauv, law, sv_tol=0.02, rank_rule=rule)
            for law in ("hydrodynamic", "csma") for rule in ("damped", "smooth")}


@pytest.mark.parametrize("seed", SEEDS[:4])
@pytest.mark.parametrize("rule", ["damped", "smooth"])
@pytest.mark.parametrize("law", ["hydrodynamic", "csma"])
def test_fused_equals_numpy_reference_rank_rules(rule_pairs, aiauv, law, rule, seed):
    fast, ref = rule_pairs[law, rule]
    assert fast._fast_path() is not None and ref._fast_path() is None
    assert fast.analytic and ref.analytic  # no finite differences in either
    d = random_state(aiauv, seed)
    res = _compare(fast, ref, d, 0.37 * seed)
    bad = {k: v for k, v in res.items() if not v <= RANK_RTOL}
    assert not bad, bad


def test_rank_rule_states_reach_the_band(rule_pairs, aiauv):
    """The states above put directions inside the smooth band (else smooth == hard there)."""
    ref = rule_pairs["csma", "smooth"][1]
    inside = 0
    for seed in SEEDS[:4]:
        d = random_state(aiauv, seed)
        S = np.concatenate(ref.evaluate(d, 0.37 * seed).decomposition.singular_values)
        inside += int(np.sum(np.abs(S / 0.02 - 1.0) < 0.5))
    assert inside >= 3  # measured 4


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_fused_equals_numpy_variants(aiauv, box_arm, seed):
    """use_vr, no model error, bounded allocation (kernel tau, Python allocator), box_arm."""
    for plant, kw in ((aiauv, {"use_vr": True}), (aiauv, {"me": ModelError()}),
                      (aiauv, {"allocation": "bounded"}), (box_arm, {}),
                      (box_arm, {"law": "standard"})):
        fast, ref = _pair(plant, **kw)
        assert fast._fast_path() is not None
        d = random_state(plant, 100 + seed)
        res = _compare(fast, ref, d, 1.3 + seed)
        bad = {k: v for k, v in res.items() if not v <= TOL.get(k, RTOL)}
        assert not bad, (plant.path, kw, bad)


def test_fused_along_the_closed_loop(aiauv):
    """Inside MuJoCo's control callback for 50 RK4 steps: both backends' commands agree."""
    fast, ref = _pair(aiauv, "csma")
    m = aiauv.model
    d = aiauv.make_data()
    worst = 0.0

    def cb(model, data):
        of, on = fast.evaluate(data), ref.evaluate(data)
        nonlocal worst
        worst = max(worst, rel(of.tau, on.tau))
        np.testing.assert_array_equal(of.ranks, on.ranks)
        data.ctrl[:] = on.allocation.u

    mujoco.set_mjcb_control(cb)
    try:
        for _ in range(50):
            mujoco.mj_step(m, d)
    finally:
        mujoco.set_mjcb_control(None)
    assert fast.n_evaluations == ref.n_evaluations == 200
    assert worst < RTOL


def test_user_law_runs_in_python_on_the_compiled_hierarchy(aiauv):
    class MyLaw(CSMALaw):
        """CSMA with twice its sliding term: a law the fused kernel does not know."""

        def sliding_term(self, s):
            return 2.0 * super().sliding_term(s)

    data = random_state(aiauv, 11)
    stack = build_stack(aiauv, aiauv.make_data(), ScenarioSpec())
    ctl = HierarchicalController(aiauv, stack, MyLaw(), Gains(kp=3, kd=3, ks=5))
    assert ctl._fast_path().py_law  # (tests/test_user_law_fast.py: equal to the reference)
    out = ctl.evaluate(data, 0.4)
    # its output is the user law's: MyLaw's torque of the numpy reference's law inputs ...
    ref = HierarchicalController(aiauv, stack, MyLaw(), Gains(kp=3, kd=3, ks=5),
                                 backend="numpy")
    x, _, _ = ref.law_inputs(data, 0.4)
    assert rel(out.tau, MyLaw().torque(x)) < RTOL
    # ... and not CSMA's (the doubled sliding term is seen: K_s sat(s) != 0 here)
    csma = CSMALaw().torque(x)
    assert rel(out.tau, csma) > 1e-3
    # a law swapped in at run time is picked up: the fused law, and CSMA's torque
    ctl.law = make_law("csma")
    assert not ctl._fast_path().py_law
    assert rel(ctl.evaluate(data, 0.4).tau, csma) < RTOL


def test_changed_gains_are_reread_and_deriv_step_is_unused(aiauv):
    """K_d changed after the fused path has evaluated (bound its tables) is re-read, both when
    a new array is assigned and when it is changed in place; h (``deriv_step``) is not used
    by the analytic rates: a fresh controller with another h gives the same first
    evaluation, bit for bit. (Bit for bit only between first evaluations: a repeated fused
    evaluation at the same state differs from the first by ~1e-14 relative, measured; the
    kernel's workspace carries something from one call to the next.)"""
    fast, ref = _pair(aiauv, "smc")
    d = random_state(aiauv, 7)
    t = 0.5
    before = fast.evaluate(d, t).tau.copy()
    assert fast._fast_path() is not None and fast._fast_path().bound is d
    other_h = _pair(aiauv, "smc")[0]
    other_h.h = 1e-3
    np.testing.assert_array_equal(other_h.evaluate(d, t).tau, before)
    for c in (fast, ref):
        c.h = 1e-3
    for c in (fast, ref):
        c.Kd = 2.0 * c.Kd  # a new array
    res = _compare(fast, ref, d, t)
    assert all(v <= TOL.get(k, RTOL) for k, v in res.items()), res
    doubled = fast.evaluate(d, t).tau.copy()
    assert rel(doubled, before) > 1e-3  # K_d s != 0: the new gain changed tau
    for c in (fast, ref):
        c.Kd *= 1.5  # in place
    res = _compare(fast, ref, d, t)
    assert all(v <= TOL.get(k, RTOL) for k, v in res.items()), res
    assert rel(fast.evaluate(d, t).tau, doubled) > 1e-3


# ---------------------------------------------------------------- pieces vs MuJoCo
def _chain_tables(model):
    from vmsctl.control.controller import _last_dof

    jt = model.dof_jntid
    jtype = model.jnt_type[jt]
    quat = ((jtype == mujoco.mjtJoint.mjJNT_BALL) | ((jtype == mujoco.mjtJoint.mjJNT_FREE) & (
        np.arange(model.nv) >= model.jnt_dofadr[jt] + 3))).astype(np.int64)
    return (model.dof_parentid.astype(np.int64), quat, model.dof_bodyid.astype(np.int64),
            _last_dof)


@pytest.mark.parametrize("seed", range(3))
def test_jacobians_equal_mujoco(vms: Plant, seed):
    m = vms.model
    d = random_state(vms, seed)
    parent, quat, dbody, last_dof = _chain_tables(m)
    nv = m.nv
    jp, jr, djp, djr = (np.zeros((3, nv)) for _ in range(4))
    ref = [np.zeros((3, nv)) for _ in range(4)]
    rng = np.random.default_rng(seed)
    for b in range(1, m.nbody):
        point = d.xipos[b] + 0.1 * rng.normal(size=3)
        K._jac_point(point, last_dof(m, b), m.body_rootid[b], parent, d.cdof, d.subtree_com,
                     jp, jr)
        K._jacdot_point(point, b, last_dof(m, b), m.body_rootid[b], parent, quat, dbody,
                        d.cdof, d.cdof_dot, d.cvel, d.subtree_com, djp, djr)
        mujoco.mj_jac(m, d, ref[0], ref[1], point, b)
        mujoco.mj_jacDot(m, d, ref[2], ref[3], point, b)
        for a, r in zip((jp, jr, djp, djr), ref, strict=True):
            np.testing.assert_allclose(a, r, rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_model_terms_equal_dynamics(vms: Plant, seed):
    m = vms.model
    d = random_state(vms, seed)
    data = vms.make_data()
    stack = build_stack(vms, data, ScenarioSpec())
    ctl = HierarchicalController(vms, stack, make_law("csma"), Gains(), backend="numba")
    fp = ctl._fast_path()
    nv = m.nv
    C, D, g = np.zeros((nv, nv)), np.zeros((nv, nv)), np.zeros(nv)
    K._model_terms(fp.bodies, fp.bfp, fp.dof_parent, fp.dof_quat, fp.dof_body, fp.geoms,
                   fp.gfp, fp.boxes, fp.bxfp, 1, m.opt.gravity.copy(), d.qvel, d.xipos,
                   d.ximat, d.cdof, d.cdof_dot, d.cvel, d.subtree_com, d.geom_xpos, C, g, D)
    assert rel(C, coriolis_matrix(m, d)) < 1e-12
    assert rel(g, gravity_vector(m, d)) < 1e-12
    assert rel(D, linear_damping_matrix(m, d)) < 1e-12


@pytest.mark.parametrize("shape", [(6, 14), (3, 9), (6, 6), (2, 5)])
def test_gram_svd_equals_lapack(shape):
    """The fused kernel's SVD (Jacobi on the Gram matrix): singular values to 1e-12 relative
    at a 1e-3 spread (1e-9 at 1e-6: the eps S_max^2 / S error of the Gram route), a
    reconstruction to 1e-13, orthonormal factors; a rank-deficient block gives S = 0."""
    rng = np.random.default_rng(sum(shape))
    n, dd = shape
    ws = (np.empty((n, n)), np.empty(n), np.empty((n, n)), np.empty(n, dtype=np.int64), False,
          np.empty((n, n)))
    for scale, rtol in ((1.0, 1e-12), (1e-3, 1e-12), (1e-6, 1e-9)):
        A = rng.normal(size=shape) * np.geomspace(1.0, scale, n)[:, None]
        U, S, Vt = np.empty((n, n)), np.empty(n), np.empty((n, dd))
        K._gram_svd(A, n, dd, U, S, Vt, *ws)
        S_ref = np.linalg.svd(A, compute_uv=False)
        np.testing.assert_allclose(S, S_ref, rtol=rtol)
        assert rel((U * S) @ Vt, A) < 1e-13
        np.testing.assert_allclose(U.T @ U, np.eye(n), atol=1e-13)
        np.testing.assert_allclose(Vt @ Vt.T, np.eye(n), atol=1e-12)
    # a warm start (a random orthogonal basis, then the cold result's own U) converges to the
    # same decomposition
    A = rng.normal(size=shape)
    U0, S0, Vt0 = np.empty((n, n)), np.empty(n), np.empty((n, dd))
    K._gram_svd(A, n, dd, U0, S0, Vt0, *ws)
    for start in (np.linalg.qr(rng.normal(size=(n, n)))[0], U0.copy()):
        U, S, Vt = np.ascontiguousarray(start), np.empty(n), np.empty((n, dd))
        K._gram_svd(A, n, dd, U, S, Vt, *ws[:4], True, ws[5])
        np.testing.assert_allclose(S, S0, rtol=1e-12)
        assert rel((U * S) @ Vt, A) < 1e-13
        np.testing.assert_allclose(np.abs(np.sum(U * U0, axis=0)), 1.0, atol=1e-9)
    A = rng.normal(size=shape)
    A[-1] = 0.5 * A[0] - 2.0 * A[1] if n > 2 else 3.0 * A[0]
    U, S, Vt = np.empty((n, n)), np.empty(n), np.empty((n, dd))
    K._gram_svd(A, n, dd, U, S, Vt, *ws)
    assert S[-1] < 1e-7 * S[0]
    assert rel((U * S) @ Vt, A) < 1e-12


def test_non_positive_definite_inertia_raises(aiauv):
    fast, _ = _pair(aiauv)
    d = random_state(aiauv, 0)
    fast.model_error = ModelError(-1.0, 1.0)
    with pytest.raises(ValueError, match="positive definite"):
        fast.evaluate(d)
