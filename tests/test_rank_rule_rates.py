"""The continuous rank rules' analytic rates (vmsctl/control/spectral.py,
hierarchy.decomposition_rate)
against central differences of vmsctl.control.hierarchy.decompose, on random task stacks.

The cut-off ``tol`` is set to the median weighted singular value, so several directions sit
inside the smooth rule's band (and the damped rule's weights are far from 0 and 1): there the
activation's own change dh/ds * s_dot is a first-order part of every rate. Measured relative
gaps at h = 1e-5 (3 seeds): <= 1.1e-9 (Jbar^+, proj, Lambda, P_r); tolerance 1e-6, and the gap
must fall as h^2 (a missing term would leave an h-independent gap; the negative control drops
dh/ds and is off by > 1e-2)."""

from __future__ import annotations

import numpy as np
import pytest

import vmsctl.control.hierarchy as H
from vmsctl.control.hierarchy import decompose, decomposition_rate
from vmsctl.control.spectral import activation, activation_slope, weighted_block_rate

DIMS = [3, 2, 1, 4, 2]


def _stack(seed, d=11):
    rng = np.random.default_rng(seed)
    m = sum(DIMS)
    J, Jd = rng.normal(size=(m, d)), rng.normal(size=(m, d))
    B = rng.normal(size=(d, d))
    M = B @ B.T + d * np.eye(d)
    Md = rng.normal(size=(d, d))
    return J, Jd, M, Md + Md.T


def _gaps(J, Jd, M, Md, tol, rule, h):
    r = decomposition_rate(J, Jd, DIMS, M, Md, tol, rule=rule, band=0.5)
    dp = decompose(J + h * Jd, DIMS, M + h * Md, tol, rule=rule, band=0.5)
    dm = decompose(J - h * Jd, DIMS, M - h * Md, tol, rule=rule, band=0.5)
    out = {}
    for name in ("Jbar_pinv", "proj", "Lambda", "P_last"):
        fd = (getattr(dp, name) - getattr(dm, name)) / (2 * h)
        out[name] = float(np.linalg.norm(getattr(r, name) - fd) / np.linalg.norm(fd))
    return out


def _median_tol(J, M):
    return float(np.median(np.concatenate(decompose(J, DIMS, M, 0.01).singular_values)))


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("rule", ["damped", "smooth"])
def test_weighted_rates_are_the_limit_of_central_differences(rule, seed):
    J, Jd, M, Md = _stack(seed)
    tol = _median_tol(J, M)
    S = np.concatenate(decompose(J, DIMS, M, tol).singular_values)
    assert np.sum(np.abs(S / tol - 1) < 0.5) >= 2  # directions inside the band
    g4, g5 = _gaps(J, Jd, M, Md, tol, rule, 1e-4), _gaps(J, Jd, M, Md, tol, rule, 1e-5)
    for name in g5:
        assert g5[name] < 1e-6, (name, g5)
        assert g4[name] / g5[name] == pytest.approx(100.0, rel=0.3), (name, g4, g5)


@pytest.mark.parametrize("rule", ["damped", "smooth"])
def test_negative_control_without_dh_ds_the_rates_are_wrong(rule, monkeypatch):
    """The same comparison with the activation's slope dropped (h frozen along the flow):
    the gap stays at the size of the dropped term, so the test above can fail."""
    J, Jd, M, Md = _stack(0)
    tol = _median_tol(J, M)
    monkeypatch.setattr(H, "activation_slope", lambda S, *a, **k: np.zeros_like(S))
    g = _gaps(J, Jd, M, Md, tol, rule, 1e-5)
    assert min(g.values()) > 1e-2, g


@pytest.mark.parametrize("seed", range(2))
def test_weighted_block_rate_with_hard_weights_is_the_frozen_rank_rate(seed, monkeypatch):
    """h in {0, 1} with dh/ds = 0 through the weighted formulas equals the hard rule's
    constant-rank rates (truncated_rate/pinv_rate): two derivations, one answer."""
    J, Jd, M, Md = _stack(seed)
    tol = _median_tol(J, M)
    hard = decomposition_rate(J, Jd, DIMS, M, Md, tol)
    monkeypatch.setattr(H, "activation", lambda S, t, rule, band: activation(S, t, "hard"))
    monkeypatch.setattr(H, "activation_slope", lambda S, *a, **k: np.zeros_like(S))
    frozen = decomposition_rate(J, Jd, DIMS, M, Md, tol, rule="smooth")
    for name in ("Jbar_pinv", "proj", "Lambda", "P_last"):
        a, b = getattr(frozen, name), getattr(hard, name)
        assert np.linalg.norm(a - b) <= 1e-10 * np.linalg.norm(b), name


def test_block_rate_scalar_and_zero_singular_value():
    """A block with an exact zero singular value (a left null direction, no v): the damped
    inverse is analytic there and its rate matches central differences (q0 = 1 / tol^2)."""
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(2, 7))
    A = np.vstack([a, b, a + b])  # rank 2
    Ad = rng.normal(size=(3, 7))
    tol = 0.7

    def parts(X):
        U, S, Vt = np.linalg.svd(X, full_matrices=False)
        S = np.where(S > 1e-12, S, 0.0)
        return U, S, Vt

    U, S, Vt = parts(A)
    h = activation(S, tol, "damped")
    out = weighted_block_rate(A, Ad, U, S, Vt, h, activation_slope(S, tol, "damped"),
                              1.0 / tol**2)
    eps = 1e-6

    def pinv(X):
        return X.T @ np.linalg.inv(X @ X.T + tol**2 * np.eye(3))  # V diag(s/(s^2+l^2)) U^T

    fd = (pinv(A + eps * Ad) - pinv(A - eps * Ad)) / (2 * eps)
    np.testing.assert_allclose(out[0], pinv(A), atol=1e-12)
    np.testing.assert_allclose(out[1], fd, rtol=0, atol=1e-7 * np.abs(fd).max())


@pytest.mark.parametrize("rule", ["damped", "smooth"])
def test_controller_analytic_rates_are_the_limit_of_its_fd_rates(aiauv, rule):
    """On the AIAUV (dJ/dt, Mdot = C + C^T from the plant): derivatives=analytic under the
    rule is the h -> 0 limit of derivatives=fd, the gap in Gamma_d and vr_dot falling as h^2.
    sv_tol = 0.02 puts the joint tasks' singular values inside the smooth band."""
    from conftest import random_state

    from vmsctl.control.controller import Gains, HierarchicalController, ModelError
    from vmsctl.control.laws import make_law
    from vmsctl.sim.scenario import ScenarioSpec, build_stack

    d = random_state(aiauv, 2)  # three directions inside the band at this state
    stack = build_stack(aiauv, aiauv.make_data(), ScenarioSpec())
    ctl = HierarchicalController(aiauv, stack, make_law("csma"),
                                 Gains(kp=3, kd=3, ks=5, sv_tol=0.02, rank_rule=rule),
                                 model_error=ModelError(1.4, 1.4), backend="numpy")
    assert ctl.analytic
    xa, dec, _ = ctl.law_inputs(d, 0.37)
    S = np.concatenate(dec.singular_values)
    assert np.any(np.abs(S / 0.02 - 1.0) < 0.5)
    gaps = []
    for h in (1e-3, 1e-4):
        ctl.derivatives, ctl.h = "fd", h
        xf, _, _ = ctl.law_inputs(d, 0.37)
        gaps.append((rel(xf.Gamma_d, xa.Gamma_d), rel(xf.vr_dot, xa.vr_dot)))
        ctl.derivatives = "analytic"
    # measured at h = 1e-4: damped 1.2e-6 / 1.5e-6, smooth 4.0e-4 / 9.9e-5 (the smoothstep's
    # curvature 6 / (2 band tol)^2 makes the differences' h^2 error large); both fall as h^2
    limit = 1e-5 if rule == "damped" else 2e-3
    for k in range(2):
        assert gaps[1][k] < limit, gaps
        assert gaps[0][k] / gaps[1][k] == pytest.approx(100.0, rel=0.3), gaps


def rel(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))
