"""Thrust allocation tau -> u through the AIAUV's B(q) at keyframe c_shape
(vmsctl/plants/allocation.py).

B is 14 x 15 of full row rank there (7 thrusters +-40 N, 8 joint motors +-10 N m).

- Unsaturated: tau = B u0 with |u0| <= 20 % of the limits; both methods reproduce tau
  exactly, ||residual|| < 1e-9 max(1, ||tau||) (worst measured 1.7e-15 relative, both
  methods) with no command at a limit.
- Saturated: tau = B u0 with |u0| up to 3x the limits; every |u| within its limit, and the
  bounded least-squares residual is never larger than that of clip-after-least-squares
  (measured: 4 % to 65 % smaller on these seeds). scipy's bvls can overshoot a bound by 1-2
  ulp; the allocator clips its result, and test_bounded_allocation_exactly_within_limits
  (once an xfail of that bug) holds it exactly within the limits on 100 saturated seeds.
"""

from __future__ import annotations

import numpy as np
import pytest

from vmsctl.plants.allocation import ALLOCATORS, Allocator
from vmsctl.plants.plant import Plant

SEEDS = range(5)


@pytest.fixture(scope="module")
def B_and_limits(aiauv: Plant):
    d = aiauv.make_data()  # c_shape
    B = aiauv.actuator_map(d)
    lo, hi = aiauv.ctrl_limits()
    assert B.shape == (14, 15)
    assert np.linalg.matrix_rank(B) == 14
    assert np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))
    return B, lo, hi


@pytest.mark.parametrize("method", ALLOCATORS)
@pytest.mark.parametrize("seed", SEEDS)
def test_unsaturated_allocation_is_exact(B_and_limits, method, seed):
    B, lo, hi = B_and_limits
    rng = np.random.default_rng(400 + seed)
    u0 = rng.uniform(-0.2, 0.2, size=B.shape[1]) * hi
    tau = B @ u0
    a = Allocator(lo, hi, method)(B, tau)
    assert np.linalg.norm(a.residual) < 1e-9 * max(1.0, np.linalg.norm(tau))
    np.testing.assert_allclose(a.achieved, B @ a.u, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.residual, tau - a.achieved, rtol=0, atol=0)
    assert np.all(a.u > lo) and np.all(a.u < hi)
    assert not a.saturated.any()
    if method == "lsq_clip":  # the minimum-norm solution: no larger than the u0 we built from
        assert np.linalg.norm(a.u) <= np.linalg.norm(u0) + 1e-12
        np.testing.assert_allclose(a.u, np.linalg.pinv(B) @ tau, rtol=0, atol=1e-10)


@pytest.mark.parametrize("seed", SEEDS)
def test_saturated_allocation_within_limits_and_bounded_is_better(B_and_limits, seed):
    B, lo, hi = B_and_limits
    rng = np.random.default_rng(500 + seed)
    tau = B @ (rng.uniform(-3.0, 3.0, size=B.shape[1]) * hi)
    clip = Allocator(lo, hi, "lsq_clip")(B, tau)
    bnd = Allocator(lo, hi, "bounded")(B, tau)
    # both clip their result (bvls alone may overshoot a bound by 1-2 ulp), so both are
    # exactly within the limits
    assert np.all(clip.u >= lo) and np.all(clip.u <= hi)
    assert np.all(bnd.u >= lo) and np.all(bnd.u <= hi)
    for a in (clip, bnd):
        assert a.saturated.any()
        # the saturated flags mark exactly the commands at a limit
        at_limit = np.isclose(a.u, hi, rtol=1e-9, atol=0) | np.isclose(a.u, lo, rtol=1e-9,
                                                                      atol=0)
        np.testing.assert_array_equal(a.saturated, at_limit)
    r_clip, r_bnd = np.linalg.norm(clip.residual), np.linalg.norm(bnd.residual)
    assert r_clip > 1.0  # really saturated: tau is not reachable within the limits
    assert r_bnd <= r_clip * (1 + 1e-12)
    # bounded least squares is optimal: no feasible step along a random direction improves it
    for _ in range(20):
        du = rng.normal(size=B.shape[1])
        u = np.clip(bnd.u + 1e-3 * du, lo, hi)
        assert np.linalg.norm(tau - B @ u) >= r_bnd - 1e-9 * np.linalg.norm(tau)


def test_bounded_allocation_exactly_within_limits(B_and_limits):
    B, lo, hi = B_and_limits
    alloc = Allocator(lo, hi, "bounded")
    worst = 0.0
    for seed in range(100):
        rng = np.random.default_rng(600 + seed)
        u = alloc(B, B @ (rng.uniform(-3.0, 3.0, size=B.shape[1]) * hi)).u
        worst = max(worst, float(np.max(u - hi)), float(np.max(lo - u)))
    assert worst <= 0.0


def test_unknown_method_is_rejected():
    with pytest.raises(ValueError, match=r"controller.allocation='qp'.*lsq_clip"):
        Allocator(np.zeros(2), np.ones(2), "qp")
