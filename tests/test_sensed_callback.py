"""The compiled callback with the controller's own model and sensing (vmsctl.sim.sensed_callback,
vmsctl.kernels.sensing) against the Python callback (vmsctl.sim.uncertainty.SensedController).

The Monte Carlo configuration (``experiment=montecarlo``: ``model_error=random``,
``sensing=noisy``, the paper's disturbance) for every law of Table 1 and the baselines, on a
few seeds, with delay, in sampled mode: the two paths give the same run, bit for bit. Both
evaluate the same compiled kernel on the controller's MjData, forwarded from the same inputs by
MuJoCo functions that compute the same arrays (the stage calls the parts of mj_fwdPosition that
the kernel reads), and the true task error recorded under noise or delay is computed by the
same kernel on the plant's MjData.
"""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf
from same_run import assert_same_run

from vmsctl.jobs.compose import compose
from vmsctl.sim.experiment import Experiment

LAWS = ("standard", "hydrodynamic", "smc", "csma", "sta", "gsta", "osc", "osc_successive",
        "tpik")

pytestmark = pytest.mark.usefixtures("no_callback_left")


def mc_conf(law: str, seed: int = 0, duration: float = 0.15, *extra: str) -> dict:
    """``experiment=montecarlo`` for ``law`` and ``seed``, ``duration`` s (transient half)."""
    cfg = compose(["experiment=montecarlo", f"controller={law}", f"seed={seed}",
                   f"scenario.duration={duration}", f"scenario.transient={duration / 2}",
                   *extra])
    return OmegaConf.to_container(cfg, resolve=True)


def run_both(cfg: dict):
    out = {}
    for compiled in (True, False):
        cfg["sim"]["compiled"] = compiled
        exp = Experiment(cfg)
        out[compiled] = exp.run()
        assert exp.sensed is not None
    assert out[True].metrics["callback"] == "compiled"
    assert out[False].metrics["callback"] == "python"
    return out[True], out[False]




@pytest.mark.parametrize("law", LAWS)
def test_montecarlo_run_compiled_equals_python_for_every_law(law):
    """Random model error and noisy sensing under the paper's disturbance: the compiled run
    is the Python one, bit for bit, for each law (the errors recorded: the true ones)."""
    a, b = run_both(mc_conf(law, seed=1))
    assert a.status == "ok"
    assert a.metrics["controller_evaluations"] == b.metrics["controller_evaluations"] > 0
    assert_same_run(a, b)


@pytest.mark.parametrize("seed", [0, 2, 7])
def test_montecarlo_run_compiled_equals_python_on_seeds(seed):
    a, b = run_both(mc_conf("csma", seed=seed))
    assert_same_run(a, b)


def test_model_error_alone_is_bit_identical():
    """model_error=random without noise or delay: the recorded error is the controller's
    (same kinematics), so nothing differs at all."""
    a, b = run_both(mc_conf("smc", 3, 0.15, "sensing=exact"))
    assert_same_run(a, b)


@pytest.mark.parametrize("law,mode", [("csma", "callback"), ("gsta", "callback"),
                                      ("tpik", "callback"), ("csma", "sampled"),
                                      ("gsta", "sampled")])
def test_delay_compiled_equals_python(law, mode):
    """sensing.delay = 3 control updates (with the noise and the model error): the command
    applied is the one of three updates earlier; one update per step (callback mode) or per
    sample (sampled, 250 Hz)."""
    extra = ["sensing.delay=3", f"sim.control={mode}", "sim.record_every=1"]
    if mode == "sampled":
        extra.append("sim.control_rate=250")
    a, b = run_both(mc_conf(law, 4, 0.15, *extra))
    assert a.status == "ok"
    n = a.metrics["n_steps"]
    assert a.metrics["controller_evaluations"] == (n if mode == "callback" else -(-n // 4))
    assert_same_run(a, b)
    u = [c for c in a.timeseries.columns if c.startswith("u_")]
    # the first update's command until the delay is over: steps 0-3 (callback), 0-15
    # (samples at steps 0, 4, 8, 12), then the second update's
    n_first = 4 if mode == "callback" else 16
    cmd = a.timeseries[u].to_numpy()
    assert np.all(cmd[:n_first] == cmd[0]) and not np.array_equal(cmd[n_first], cmd[0])

