"""The task hierarchy of Section 3 (vmsctl/control/hierarchy.py) and the controller's Gamma, Delta.

Pure-matrix part: the M-weighted Moore-Penrose inverse A^+ = A^+_{I,M} on random full-rank
and rank-deficient A (Penrose conditions with weight M, 1e-10) and its singular-value cut.

Model part: 5 seeded random AIAUV states (velocities ~ N(0, 1)) with the paper's task stack
(vmsctl.sim.scenario.build_stack: ee pose, base pose, 8 joint tasks; m = 20 > d = 14), with the
exact model and with the paper's 40 % error in M and C. Then along a real closed-loop
trajectory: 0.3 s of the paper scenario, CSMA (16), K'_p = K'_d = 3, K'_s = 5, 40 % model
error, RK4 at 1 ms, the controller run from MuJoCo's control callback (1200 evaluations).

Worst residuals measured (relative = Frobenius norm of the difference over that of the
reference; mujoco 4.1.0, numpy 2.4 for the derivative rows, mujoco 4.0.1 for the others):

| identity                                         | tolerance  | worst measured          |
|--------------------------------------------------|------------|-------------------------|
| Penrose conditions, M weight (4 conditions)      | 1e-10 rel  | 3.3e-14                 |
| decompose vs recursion (7)-(8) by weighted_pinv  | 1e-9 rel   | 1.9e-13                 |
| J = T Jbar                                       | 1e-10 rel  | 1.0e-14                 |
| T unit lower block-triangular                    | exact      | exact                   |
| Lambda off-diagonal blocks (full product)        | 1e-9 rel   | 3.9e-14                 |
| Lambda = Jbar^+T M Jbar^+                        | 1e-10 rel  | 4.0e-14                 |
| Proposition 3, proj X = X (6 matrices)           | 1e-8 rel   | 7.5e-15                 |
| Jbar Jbar^+ = proj (no nonzero value cut)        | 1e-10 rel  | 1.4e-13                 |
| Gamma_s + Gamma_s^T vs Gamma, random states      | 1e-11 rel  | 5.2e-13                 |
| dLambda/dt = Gamma_d + Gamma_d^T, random states  | 2e-6 rel   | 1.4e-7 (seed 201)       |
| Gamma_s + Gamma_s^T vs Gamma, trajectory         | 1e-10 rel  | 5.3e-12                 |
| dLambda/dt = Gamma_d + Gamma_d^T, trajectory     | 5e-8 rel   | 3.4e-9                  |
| decompose backend numba vs numpy                 | 1e-10 rel  | 2.7e-13                 |

The controller takes its derivatives analytically (``derivatives=analytic``, the default:
d(Jbar^+)/dt from dJ/dt and Mdot = C + C^T), so Gamma_s is skew to round-off (5e-13). The
dLambda/dt residuals are the error of the *test's own* central difference of Lambda (step
1e-5; measured 1.4e-7 at seed 201, the random state closest to a rank change: its ee task has
a weighted singular value of 7.6e-3, just below the 0.01 cut). With ``derivatives=fd`` the
controller's own difference error adds to it and scales as deriv_step^2
(test_lambda_dot_residual_is_the_controllers_fd_error). Along the trajectory the velocities
are ~0.2-0.3 instead of ~4 (norm), hence the smaller residuals. Each tolerance is 10-20x the
worst measured value, so a real regression shows.

The controller runs the numba backend (its default); the test's own decompositions use the
numpy reference. A fresh numba cache adds ~20 s of compilation to the first run.

test_jbar_jbar_pinv_is_proj_when_a_nonzero_value_is_cut (once an xfail of a library bug, fixed:
at seed 201 Jbar Jbar^+ was not proj) holds Jbar Jbar^+ = proj where a nonzero singular value
is cut.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from vmsctl.control.controller import Gains, HierarchicalController, ModelError
from vmsctl.control.hierarchy import (
    block_diagonal,
    block_gain,
    block_slices,
    decompose,
    projected_gain,
    weighted_pinv,
)
from vmsctl.control.laws import make_law
from vmsctl.plants.plant import Plant
from vmsctl.sim.scenario import ScenarioSpec, build_stack

SEEDS = range(5)
SV_TOL = 0.01
LAMBDA_FD_STEP = 1e-5


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """||a - b|| / ||b|| (Frobenius)."""
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def random_spd(rng: np.random.Generator, n: int, cond: float = 1e3) -> np.ndarray:
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return Q @ np.diag(np.geomspace(1.0, cond, n)) @ Q.T


# ================================================================ weighted pinv (pure numpy)


def _penrose_residuals(A, X, M) -> list[float]:
    AX, XA = A @ X, X @ A
    MXA = M @ XA
    return [rel(AX @ A, A), rel(XA @ X, X), rel(AX.T, AX), rel(MXA.T, MXA)]


@pytest.mark.parametrize("shape", [(3, 7), (6, 6), (9, 5), (1, 4)])
@pytest.mark.parametrize("seed", range(3))
def test_weighted_pinv_penrose_full_rank(shape, seed):
    rng = np.random.default_rng(seed)
    m, d = shape
    A = rng.normal(size=shape)
    M = random_spd(rng, d)
    X = weighted_pinv(A, M, tol=1e-8)
    assert X.shape == (d, m)
    assert max(_penrose_residuals(A, X, M)) < 1e-10  # measured <= 3.3e-14
    # it is the minimiser of ||A x - b|| with the smallest x^T M x
    b = rng.normal(size=m)
    x = X @ b
    if m <= d:  # consistent: A x = b, and any null-space move increases x^T M x
        assert rel(A @ x, b) < 1e-10
        N = np.linalg.svd(A)[2][m:].T
        for z in N.T:
            y = x + 0.1 * z
            assert y @ M @ y > x @ M @ x
    else:  # overdetermined, full column rank: the ordinary least-squares solution
        np.testing.assert_allclose(x, np.linalg.lstsq(A, b, rcond=None)[0], rtol=1e-9,
                                   atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_weighted_pinv_penrose_rank_deficient(seed):
    rng = np.random.default_rng(10 + seed)
    m, d, r = 6, 8, 3
    A = rng.normal(size=(m, r)) @ rng.normal(size=(r, d))
    M = random_spd(rng, d)
    X = weighted_pinv(A, M)
    assert np.linalg.matrix_rank(X) == r
    assert max(_penrose_residuals(A, X, M)) < 1e-10


def test_weighted_pinv_identity_weight_is_ordinary_pinv():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 7))
    np.testing.assert_allclose(weighted_pinv(A, np.eye(7)), np.linalg.pinv(A), rtol=0,
                               atol=1e-13)


def _with_weighted_singular_values(rng, M, S, m=3):
    """A (m x d) whose weighted matrix A L^{-T} (M = L L^T) has singular values S."""
    d = M.shape[0]
    L = np.linalg.cholesky(M)
    U, _ = np.linalg.qr(rng.normal(size=(m, m)))
    V, _ = np.linalg.qr(rng.normal(size=(d, m)))
    return U @ np.diag(S) @ V.T @ L.T


def test_weighted_pinv_tol_cut():
    """Singular values of A L^{-T} below tol are dropped, those at or above are kept."""
    rng = np.random.default_rng(4)
    M = random_spd(rng, 6, cond=50)
    tol = 0.01
    below = _with_weighted_singular_values(rng, M, [2.0, 0.5, tol * (1 - 1e-6)])
    above = _with_weighted_singular_values(rng, M, [2.0, 0.5, tol * (1 + 1e-6)])
    Xb, Xa = weighted_pinv(below, M, tol), weighted_pinv(above, M, tol)
    assert np.linalg.matrix_rank(Xb, tol=1e-6) == 2
    assert np.linalg.matrix_rank(Xa, tol=1e-6) == 3
    # the kept part is the exact inverse on the kept directions: ||X|| jumps from ~1/0.5 to
    # ~1/tol in the weighted norm when the third value crosses the cut
    L = np.linalg.cholesky(M)
    assert np.linalg.norm(L.T @ Xb, 2) == pytest.approx(1 / 0.5, rel=1e-9)
    assert np.linalg.norm(L.T @ Xa, 2) == pytest.approx(1 / (tol * (1 + 1e-6)), rel=1e-9)
    # the cut is on the weighted singular values, not on those of A itself
    assert np.linalg.svd(below, compute_uv=False).min() > tol
    # the same cut in decompose (one task): rank 2 vs 3
    assert decompose(below, [3], M, tol).ranks.tolist() == [2]
    assert decompose(above, [3], M, tol).ranks.tolist() == [3]


def test_weighted_pinv_rejects_non_spd_weight():
    with pytest.raises(ValueError, match="not symmetric positive definite"):
        weighted_pinv(np.ones((2, 3)), -np.eye(3))


def test_block_gain_and_projected_gain():
    dims = [6, 6, 1, 1]
    K = block_gain([1.0, [1, 2, 3, 4, 5, 6], 7.0, 8.0], dims)
    np.testing.assert_array_equal(np.diag(K), [1] * 6 + [1, 2, 3, 4, 5, 6] + [7, 8])
    np.testing.assert_array_equal(block_gain(2.5, dims), 2.5 * np.eye(14))
    with pytest.raises(ValueError, match="controller.kp"):
        block_gain([1.0, 2.0], dims, "controller.kp")
    with pytest.raises(ValueError, match="3 values for a task of dimension 6"):
        block_gain([1.0, [1, 2, 3], 1.0, 1.0], dims)
    P = np.diag([1.0] * 10 + [0.0] * 4)
    np.testing.assert_array_equal(projected_gain(K, P), P @ K @ P)


# ================================================================ model-based (AIAUV)


class Setup:
    """The paper scenario on the AIAUV: plant, data at c_shape, task stack, controller."""

    def __init__(self, plant: Plant, model_error: ModelError, law: str = "csma",
                 gains: Gains | None = None):
        self.plant = plant
        self.model = plant.model
        self.data = plant.make_data()
        self.stack = build_stack(plant, self.data, ScenarioSpec())
        self.me = model_error
        self.ctrl = HierarchicalController(
            plant, self.stack, make_law(law), gains or Gains(kp=3, kd=3, ks=5),
            model_error=model_error,
        )

    def M_hat(self, data: mujoco.MjData) -> np.ndarray:
        M = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, data, M)
        return self.me.inertia_scale * M

    def lambda_dot_fd(self, data: mujoco.MjData, t: float, ranks, h: float = LAMBDA_FD_STEP):
        """dLambda/dt by central differences along the flow, ranks frozen at ``ranks``."""
        m = self.model
        out = []
        for sign in (1.0, -1.0):
            s = mujoco.MjData(m)
            s.qpos[:] = data.qpos
            mujoco.mj_integratePos(m, s.qpos, data.qvel, sign * h)
            mujoco.mj_forward(m, s)
            ev = self.stack.evaluate(m, s, t + sign * h)
            dec = decompose(ev.J, self.stack.dims, self.M_hat(s), SV_TOL, ranks=ranks)
            out.append(dec.Lambda)
        return (out[0] - out[1]) / (2 * h)


MODEL_ERRORS = {"exact": ModelError(), "paper40": ModelError(1.4, 1.4)}


@pytest.fixture(scope="module", params=list(MODEL_ERRORS), ids=list(MODEL_ERRORS))
def setup(request, aiauv: Plant) -> Setup:
    return Setup(aiauv, MODEL_ERRORS[request.param])


@pytest.fixture(scope="module")
def exact(aiauv: Plant) -> Setup:
    return Setup(aiauv, ModelError())


STATE_TIME = 0.7


@pytest.fixture(params=SEEDS, ids=[f"seed{s}" for s in SEEDS])
def state(request, aiauv: Plant, random_state) -> mujoco.MjData:
    return random_state(aiauv, 200 + request.param)


def _decompose_at(s: Setup, d: mujoco.MjData):
    ev = s.stack.evaluate(s.model, d, STATE_TIME)
    M = s.M_hat(d)
    return ev, M, decompose(ev.J, s.stack.dims, M, SV_TOL)


def test_paper_stack_dimensions(exact: Setup):
    assert exact.stack.dims == [6, 6] + [1] * 8
    assert exact.stack.m == 20 and exact.model.nv == 14


def test_decompose_matches_recursion_7_8(exact: Setup, state):
    """decompose == Definition 1 computed literally with weighted_pinv: Jbar_i = J_i P_{i-1},
    P_i = P_{i-1} (I - Jbar_i^+ Jbar_i)."""
    ev, M, dec = _decompose_at(exact, state)
    d = M.shape[0]
    P = np.eye(d)
    Jbar, Jp = np.zeros_like(ev.J), np.zeros_like(ev.J.T)
    for sl in block_slices(exact.stack.dims):
        Jbar[sl] = ev.J[sl] @ P
        Jp[:, sl] = weighted_pinv(Jbar[sl], M, SV_TOL)
        P = P @ (np.eye(d) - Jp[:, sl] @ Jbar[sl])
    for sv in dec.singular_values:  # no weighted singular value sits at the cut (seed check)
        assert np.all(np.abs(sv - SV_TOL) > 1e-6)
    assert rel(dec.Jbar_full, Jbar) < 1e-9
    assert rel(dec.Jbar_pinv, Jp) < 1e-9
    assert np.linalg.norm(dec.P_last - P) < 1e-10 * max(1.0, np.linalg.norm(P))
    # the active set of the paper's stack: both poses (nearly) fully ranked, then the first
    # joint tasks take what is left of the d = 14 directions
    assert dec.ranks[0] >= 5 and dec.ranks[1] >= 5 and int(dec.ranks.sum()) <= 14


def test_J_equals_T_Jbar(setup: Setup, state):
    ev, M, dec = _decompose_at(setup, state)
    # (9b)/(10): J = T Jbar for the untruncated Jbar_i = J_i P_{i-1}; the truncated Jbar
    # used by the laws differs from it only by the cut singular values (< sv_tol each)
    assert rel(dec.T @ dec.Jbar_full, ev.J) < 1e-10  # measured <= 1.0e-14
    LinvT = np.linalg.inv(np.linalg.cholesky(M)).T
    for sl in dec.slices:  # what the truncation removed: weighted singular values < tol
        cut = np.linalg.svd((dec.Jbar_full - dec.Jbar)[sl] @ LinvT, compute_uv=False)
        assert cut.max() < SV_TOL


def test_T_unit_lower_block_triangular(setup: Setup, state):
    _, _, dec = _decompose_at(setup, state)
    sl = dec.slices
    for i, si in enumerate(sl):
        np.testing.assert_array_equal(dec.T[si, si], np.eye(dec.dims[i]))
        for sj in sl[i + 1:]:
            np.testing.assert_array_equal(dec.T[si, sj], 0.0)
    # and the lower blocks are J_i Jbar_j^+, (10)
    ev = setup.stack.evaluate(setup.model, state, STATE_TIME)
    for i, si in enumerate(sl):
        for sj in sl[:i]:
            np.testing.assert_array_equal(dec.T[si, sj], (ev.J @ dec.Jbar_pinv)[si, sj])


def test_lambda_block_diagonal_and_definition(setup: Setup, state):
    _, M, dec = _decompose_at(setup, state)
    full = dec.Jbar_pinv.T @ M @ dec.Jbar_pinv  # the definition, (11)
    off = full - block_diagonal(full, dec.dims)
    assert np.linalg.norm(off) < 1e-9 * np.linalg.norm(full)  # measured <= 3.9e-14
    assert rel(dec.Lambda, full) < 1e-10
    np.testing.assert_array_equal(dec.Lambda - block_diagonal(dec.Lambda, dec.dims), 0.0)
    assert rel(dec.Lambda.T, dec.Lambda) < 1e-14
    # positive definite on the active directions, zero on the cut ones: rank = sum of ranks
    ev_ = np.linalg.eigvalsh(dec.Lambda)
    assert int(np.sum(ev_ > 1e-9 * ev_.max())) == int(dec.ranks.sum())
    assert ev_.min() > -1e-12 * ev_.max()
    # the projector is symmetric, idempotent, block diagonal, of rank sum(ranks)
    P = dec.proj
    assert rel(P.T, P) < 1e-14
    assert rel(P @ P, P) < 1e-12
    for si in dec.slices:  # diagonal blocks: Jbar_i Jbar_i^+ = U_k U_k^T (the retained part)
        assert np.linalg.norm(dec.Jbar[si] @ dec.Jbar_pinv[:, si] - P[si, si]) < 1e-10
    assert np.trace(P) == pytest.approx(dec.ranks.sum(), abs=1e-10)


def _cut_nonzero_singular_value(dec) -> bool:
    """A task above the last active one has a weighted singular value in (1e-8, tol)."""
    return any(np.any((sv > 1e-8) & (sv < SV_TOL)) for sv in dec.singular_values)


def test_jbar_jbar_pinv_is_proj_when_no_nonzero_value_is_cut(exact: Setup, random_state):
    """Where the cut only removes structurally zero singular values (c_shape, and the
    random states 200, 202, 203, 204), Jbar Jbar^+ is the block-diagonal symmetric proj."""
    states = [exact.plant.make_data()] + [random_state(exact.plant, s) for s in (200, 202, 203,
                                                                                 204)]
    for d in states:
        _, _, dec = _decompose_at(exact, d)
        assert not _cut_nonzero_singular_value(dec)
        assert rel(dec.Jbar @ dec.Jbar_pinv, dec.proj) < 1e-10  # measured <= 1.4e-13


def test_jbar_jbar_pinv_is_proj_when_a_nonzero_value_is_cut(exact: Setup, random_state):
    d = random_state(exact.plant, 201)  # ee pose: weighted singular value 7.6e-3 < 0.01 cut
    x, dec, _ = exact.ctrl.law_inputs(d, STATE_TIME)
    assert dec.ranks.tolist()[:2] == [5, 6] and _cut_nonzero_singular_value(dec)
    PP = dec.Jbar @ dec.Jbar_pinv
    assert rel(PP @ x.Lambda, x.Lambda) < 1e-8  # measured 3.2e-13 (0.13 before the fix)
    assert rel(PP, dec.proj) < 1e-10  # measured 1.0e-13 (0.042 before the fix)


def test_proposition_3(setup: Setup, state):
    """Jbar Jbar^+ X = X for Lambda, Gamma, Gamma_d, Gamma_s, Delta_d, Delta_nd."""
    x, dec, _ = setup.ctrl.law_inputs(state, STATE_TIME)
    P = dec.proj
    mats = {
        "Lambda": x.Lambda,
        "Gamma": x.Gamma_d + x.Gamma_s,
        "Gamma_d": x.Gamma_d,
        "Gamma_s": x.Gamma_s,
        "Delta_d": x.Delta_d,
        "Delta_nd": x.Delta_nd,
    }
    for name, X in mats.items():
        assert np.linalg.norm(X) > 0, name
        assert rel(P @ X, X) < 1e-8, name  # measured <= 7.5e-15
    # Gamma_d, Delta_d block diagonal; Delta_d PSD (from (4c))
    for X in (x.Gamma_d, x.Delta_d):
        np.testing.assert_array_equal(X - block_diagonal(X, dec.dims), 0.0)
    for X in (x.Gamma_s, x.Delta_nd):
        np.testing.assert_array_equal(block_diagonal(X, dec.dims), 0.0)
    eig = np.linalg.eigvalsh(0.5 * (x.Delta_d + x.Delta_d.T))
    assert eig.min() > -1e-10 * eig.max()
    # the same holds for the projected gains K_d, K_s, and v_r = P v_r
    for X in (x.K_d, x.K_s):
        assert rel(P @ X, X) < 1e-12
    assert rel(P @ x.v_r, x.v_r) < 1e-12
    np.testing.assert_allclose(x.s, x.v - x.v_r, rtol=0, atol=0)


def _gamma_skew_residual(x) -> float:
    Gamma = x.Gamma_d + x.Gamma_s
    return float(np.linalg.norm(x.Gamma_s + x.Gamma_s.T) / np.linalg.norm(Gamma))


def _lambda_dot_residual(s: Setup, d: mujoco.MjData, t: float) -> float:
    x, dec, _ = s.ctrl.law_inputs(d, t)
    Ldot = s.lambda_dot_fd(d, t, dec.ranks)
    return rel(x.Gamma_d + x.Gamma_d.T, Ldot)


def test_gamma_s_skew_symmetric(setup: Setup, state):
    x, _, _ = setup.ctrl.law_inputs(state, STATE_TIME)
    assert _gamma_skew_residual(x) < 1e-11  # measured <= 5.2e-13 (analytic rates)


def test_lambda_dot_equals_gamma_d_plus_transpose(setup: Setup, state):
    """dLambda/dt = Gamma_d + Gamma_d^T (Section 3.2), FD of Lambda along the flow."""
    # measured <= 1.4e-7 (seed 201): the test's own difference of Lambda, step 1e-5
    assert _lambda_dot_residual(setup, state, STATE_TIME) < 2e-6


def test_lambda_dot_residual_is_the_controllers_fd_error(aiauv: Plant, random_state):
    """With derivatives=fd the residual falls as deriv_step^2: it is truncation error, not a
    missing term."""
    d = random_state(aiauv, 200)
    res = []
    for h in (1e-3, 1e-4):
        s = Setup(aiauv, ModelError())
        s.ctrl.derivatives = "fd"
        s.ctrl.h = h
        res.append(_lambda_dot_residual(s, d, STATE_TIME))
    assert res[0] / res[1] == pytest.approx(100.0, rel=0.2)  # measured ratio 102


@pytest.mark.parametrize("seed", [200, 201, 202])
def test_analytic_rates_are_the_limit_of_the_fd_rates(aiauv: Plant, random_state, seed):
    """derivatives=analytic is the h -> 0 limit of derivatives=fd: the gap in Jbar^+_dot
    (through Gamma_d) and in v_r_dot falls as h^2 (truncation error of the differences)."""
    d = random_state(aiauv, seed)
    s = Setup(aiauv, ModelError(1.4, 1.4))
    xa, dec, _ = s.ctrl.law_inputs(d, STATE_TIME)
    assert s.ctrl.analytic
    gaps = []
    for h in (1e-3, 1e-4):
        s.ctrl.derivatives, s.ctrl.h = "fd", h
        xf, _, _ = s.ctrl.law_inputs(d, STATE_TIME)
        gaps.append((rel(xf.Gamma_d, xa.Gamma_d), rel(xf.vr_dot, xa.vr_dot)))
        s.ctrl.derivatives = "analytic"
    for k in range(2):
        # measured at h = 1e-4: <= 1e-6, and 6.4e-6 at seed 201, where a retained singular
        # value sits close to a cut one (the rate has 1 / (s_r^2 - s_c^2) terms)
        assert gaps[1][k] < 3e-5
        assert gaps[0][k] / gaps[1][k] == pytest.approx(100.0, rel=0.3)


def test_analytic_lambda_dot_identity_is_limited_by_the_tests_fd(exact: Setup, random_state):
    """With analytic rates, Gamma_d + Gamma_d^T - dLambda/dt is only the error of this test's
    own finite difference of Lambda (it falls as that step^2)."""
    d = random_state(exact.plant, 202)
    x, dec, _ = exact.ctrl.law_inputs(d, STATE_TIME)
    res = [rel(x.Gamma_d + x.Gamma_d.T, exact.lambda_dot_fd(d, STATE_TIME, dec.ranks, h))
           for h in (1e-3, 1e-4)]
    assert res[1] < 1e-6
    assert res[0] / res[1] == pytest.approx(100.0, rel=0.3)


# ---------------------------------------------------------------- along a real trajectory

TRAJ_DURATION = 0.3
TRAJ_SAMPLES = 5


@pytest.fixture(scope="module")
def csma_trajectory(aiauv: Plant):
    """0.3 s of the paper scenario under CSMA (16) with the paper's 40 % model error.

    Returns the setup and 5 snapshots (t, qpos, qvel) at t = 0.06, 0.12, ..., 0.3 s.
    """
    s = Setup(aiauv, ModelError(1.4, 1.4), law="csma", gains=Gains(kp=3, kd=3, ks=5))
    m, d = s.model, s.data
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and m.opt.timestep == 0.001

    def control(model, data):
        data.ctrl[:] = s.ctrl.evaluate(data).allocation.u

    n_steps = round(TRAJ_DURATION / m.opt.timestep)
    every = n_steps // TRAJ_SAMPLES
    snaps = []
    mujoco.set_mjcb_control(control)
    try:
        for k in range(1, n_steps + 1):
            mujoco.mj_step(m, d)
            if k % every == 0:
                snaps.append((float(d.time), d.qpos.copy(), d.qvel.copy()))
    finally:
        mujoco.set_mjcb_control(None)
    assert s.ctrl.n_evaluations == 4 * n_steps  # RK4: one evaluation per stage
    assert all(w.number == 0 for w in d.warning)
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    return s, snaps


def _forwarded(model, t, qpos, qvel) -> mujoco.MjData:
    d = mujoco.MjData(model)
    d.time, d.qpos[:], d.qvel[:] = t, qpos, qvel
    mujoco.mj_forward(model, d)  # the callback is removed: plain forward dynamics
    return d


def test_trajectory_moves(csma_trajectory):
    s, snaps = csma_trajectory
    assert len(snaps) == TRAJ_SAMPLES
    assert snaps[-1][0] == pytest.approx(TRAJ_DURATION, abs=1e-9)
    # the robot is being driven (not at rest) and the task error is shrinking
    e = [np.linalg.norm(s.stack.evaluate(s.model, _forwarded(s.model, *sn), sn[0]).error)
         for sn in snaps]
    assert all(np.linalg.norm(sn[2]) > 0.05 for sn in snaps)
    assert e[-1] < e[0]


@pytest.mark.parametrize("k", range(TRAJ_SAMPLES))
def test_lambda_dot_identity_along_csma_trajectory(csma_trajectory, k):
    s, snaps = csma_trajectory
    t, qpos, qvel = snaps[k]
    d = _forwarded(s.model, t, qpos, qvel)
    assert _lambda_dot_residual(s, d, t) < 5e-8  # measured <= 3.4e-9 (the test's own FD)
    x, _, _ = s.ctrl.law_inputs(d, t)
    assert _gamma_skew_residual(x) < 1e-10  # measured <= 5.3e-12


# ---------------------------------------------------------------- compiled backend


def test_numba_backend_equals_numpy_reference(setup: Setup, state):
    """The controller's default backend (numba) reproduces the numpy reference decompose."""
    ev = setup.stack.evaluate(setup.model, state, STATE_TIME)
    M = setup.M_hat(state)
    ref = decompose(ev.J, setup.stack.dims, M, SV_TOL, backend="numpy")
    fast = decompose(ev.J, setup.stack.dims, M, SV_TOL, backend="numba")
    np.testing.assert_array_equal(fast.ranks, ref.ranks)
    for name in ("Jbar", "Jbar_pinv", "proj", "T", "Lambda"):
        assert rel(getattr(fast, name), getattr(ref, name)) < 1e-10, name  # measured <= 2.7e-13
    frozen = decompose(ev.J, setup.stack.dims, M, SV_TOL, ranks=ref.ranks, backend="numba")
    assert rel(frozen.Lambda, ref.Lambda) < 1e-10
