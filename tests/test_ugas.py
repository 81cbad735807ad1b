"""UGAS in free motion (Theorem 8 / Corollary 9), docs/implementation.md.

Plant variant whose only damping is the linear one (MuJoCo's quadratic fluid drag off:
``plant.quadratic_drag=false``), the controller's model exact (``model_error`` none), f = 0,
actuators unlimited. Each law of Table 1 with its paper gains must drive the pose-task errors
(end effector and base, position and orientation stacked) down by at least 100x within the
run: the largest error over the first 0.5 s against the largest over the last 0.5 s.

The standard law (12) is the exception the paper's mathematics makes: Theorem 8 and
Corollary 9 claim UGAS for (13), (14) and (16); (12) (Garofalo and Ott's law) does not
compensate D, so on a damped plant Delta v is an unmatched disturbance in the s-dynamics
and the tracking error stays bounded, not zero (measured: only ~10x reduction, a 2 cm
residual following the moving reference). (12) is UGAS on the undamped plant
(``plant.linear_damping=false`` as well), which is what its test uses; a second test records
that (12) does not reach 100x on the damped plant, so a change that made it would be seen.

A 1 kHz zero-order hold (``sim.control=sampled``) keeps the test fast; callback mode is
covered by the closed-loop tests. Measured reduction factors are in the closing note.
"""

from __future__ import annotations

import numpy as np
import pytest

from vmsctl.config import ExperimentConf
from vmsctl.sim.experiment import run_experiment

PAPER_GAINS = {
    "standard": (1.2, 200.0, 0.0),
    "hydrodynamic": (1.2, 200.0, 0.0),
    "smc": (3.0, 3.0, 5.0),
    "csma": (3.0, 3.0, 5.0),
}
# (12) with K'_p = 1.2 converges slowest; an active-set switch near 2.3 s re-activates a joint
# task with a large error (0.57 rad), from which it converges at rate K'_p again
DURATION = {"standard": 12.0, "hydrodynamic": 8.0, "smc": 5.0, "csma": 5.0}


def ugas_conf(law: str, damped: bool = True) -> ExperimentConf:
    c = ExperimentConf()
    c.quiet = True
    c.controller.name = law
    c.controller.kp, c.controller.kd, c.controller.ks = PAPER_GAINS[law]
    c.model_error.name, c.model_error.inertia_scale, c.model_error.coriolis_scale = "none", 1, 1
    c.disturbance.name, c.disturbance.kind = "none", "none"
    c.plant.quadratic_drag = False
    c.plant.linear_damping = damped
    c.plant.actuator_limits = False
    c.sim.control = "sampled"
    c.sim.record_every = 5
    c.scenario.duration = DURATION[law]
    c.scenario.transient = 1.0
    return c


@pytest.mark.slow
@pytest.mark.parametrize("law", list(PAPER_GAINS))
def test_each_law_is_ugas_without_disturbance(law):
    # (12) compensates no damping: its UGAS case is the undamped plant (module docstring)
    r = run_experiment(ugas_conf(law, damped=law != "standard"))
    assert r.status == "ok", r.message
    factor = _reduction(r)
    print(f"{law}: pose error reduction {factor:.3g}x")
    assert factor >= 100.0
    # the saturation-free variant really ran unsaturated: the commands went beyond the real
    # actuators' limits (40 N, 10 N m; measured peaks: (16) 102 N / 17.6 N m, the lowest, up
    # to (12)'s 2.1e5 N), so the limits were off, and the allocation achieved every tau
    # (B u = tau; measured max |tau - B u| 2.6e-13 (16) ... 4.6e-10 (12) against max |tau|
    # 5e2 ... 4.7e5). With plant.actuator_limits=true the residual is 1.2e3 for (14): fails.
    assert r.metrics["peak_thrusters"] > 40.0 and r.metrics["peak_joints"] > 10.0
    ts = r.timeseries
    assert ts.residual_norm.max() <= 1e-13 * ts.tau_norm.max() + 1e-9


@pytest.mark.slow
def test_standard_law_is_not_ugas_on_the_damped_plant():
    r = run_experiment(ugas_conf("standard", damped=True))
    assert r.status == "ok", r.message
    factor = _reduction(r)
    print(f"standard, damped plant: reduction {factor:.3g}x")
    assert 2.0 < factor < 100.0


def _reduction(r) -> float:
    ts = r.timeseries
    pose = np.sqrt(ts.ee_pos_err**2 + ts.ee_ori_err**2 + ts.base_pos_err**2
                   + ts.base_ori_err**2).to_numpy()
    t = ts.t.to_numpy()
    early = pose[t <= 0.5].max()
    late = pose[t >= t[-1] - 0.5].max()
    return float(early / late)
