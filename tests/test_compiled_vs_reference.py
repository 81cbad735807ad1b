"""The compiled closed loop against the numpy reference, per law (issue 18, item 6).

The compiled path (``sim.compiled=true``, ``controller.backend=numba``: the fused kernel inside
the compiled control callback) and the reference (``sim.compiled=false``,
``controller.backend=numpy``: :meth:`HierarchicalController.law_inputs` step by step in the
Python callback) share no code below the task stack, so this is the end-to-end check that the
fused kernel computes the paper's laws. The paper scenario (40 % model error, f = 1), RK4 at
1 ms with the controller at every stage, over the first 0.2 s of the short scenario's
transient (a horizon that keeps the reference's cost at a few seconds per law; the reference
runs ~15x slower than the compiled path), every step recorded.

Measured over 0.3 s (mujoco 4.1.0, numpy 2.4.6), the largest difference up to time t:

| law            | commands, max |du| / max |u| | ee position error, max abs (m) |
|----------------|------------------------------|--------------------------------|
| standard (12)  | 4.8e-13 (t >= 0.2 s)         | 8.4e-15                        |
| hydrodyn. (13) | 8.0e-13                      | 8.7e-15                        |
| CSMA (16)      | 4.1e-13 at 0.2 s, 8.0e-13    | 4.1e-15                        |
| SMC (14)       | 0.14 at t = 0, 0.59 at 0.2 s | 7.2e-7 at 0.2 s, 7.2e-7        |

For the continuous laws round-off grows slowly: tolerance 1e-11 on the commands and 1e-12 m
on the error (~10-100x). SMC's sgn(s) turns round-off-size components of s (s = 0 at the
start) into full-size command differences from the first step, so its commands are not
compared pointwise; the trajectories stay within 7.2e-7 m where OpenBLAS runs its SkylakeX
kernels and within 2.43e-5 m under its Haswell kernels (a 2-core machine of 2026-12-23; the
same at eb147b7, so a property of the platform's round-off, not of a change): tolerance 1e-4 m,
4x the larger spread and 280x below the 2.8 cm the end effector moves in the window.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_closed_loop import make_conf

from vmsctl.sim.experiment import run_experiment

HORIZON = 0.2  # s
U_RTOL = 1e-11  # continuous laws: max |du| / max |u|, measured <= 8.0e-13
E_ATOL = {"smc": 1e-4}  # m; measured 7.2e-7 (SkylakeX kernels), 2.43e-5 (Haswell kernels)
E_ATOL_CONTINUOUS = 1e-12  # m; measured <= 8.7e-15


def _run(law: str, compiled: bool):
    c = make_conf(law, duration=HORIZON, transient=HORIZON / 2, record_every=1,
                  compiled=compiled)
    if not compiled:
        c.controller.backend = "numpy"
    r = run_experiment(c)
    assert r.status == "ok", r.message
    return r


@pytest.mark.parametrize("law", ["standard", "hydrodynamic", "smc", "csma"])
def test_compiled_closed_loop_equals_numpy_reference(law):
    fast, ref = _run(law, True), _run(law, False)
    assert fast.metrics["callback"] == "compiled" and ref.metrics["callback"] == "python"
    a, b = fast.timeseries, ref.timeseries
    assert len(a) == len(b) == round(HORIZON / 1e-3)
    np.testing.assert_array_equal(a.t, b.t)
    de = float(np.abs(a.ee_pos_err - b.ee_pos_err).max())
    assert de <= E_ATOL.get(law, E_ATOL_CONTINUOUS), de
    assert float(b.ee_pos_err.iloc[0] - b.ee_pos_err.iloc[-1]) > 1e-3  # the robot moved
    if law != "smc":
        ucols = [k for k in a.columns if k.startswith("u_")]
        ua, ub = a[ucols].to_numpy(), b[ucols].to_numpy()
        du = float(np.abs(ua - ub).max() / np.abs(ub).max())
        assert du <= U_RTOL, du
        np.testing.assert_array_equal(a.filter(like="rank_"), b.filter(like="rank_"))
