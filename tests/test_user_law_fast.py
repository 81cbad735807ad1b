"""A user's law (not in kernels.COMPILED_LAWS) at speed: the compiled hierarchy computes
everything in LawInputs, the law's Python ``torque`` runs last, the allocation is compiled.
Held equal to the numpy reference path (the same law on ``backend="numpy"``) to 1e-10."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_state

from vmsctl.control.controller import Gains, HierarchicalController, ModelError
from vmsctl.control.laws import HierarchicalLaw, LawInputs
from vmsctl.plants.allocation import Allocator
from vmsctl.sim.compiled_callback import CompiledCallback
from vmsctl.sim.disturbances import make_disturbance
from vmsctl.sim.scenario import ScenarioSpec, build_stack


class TanhLaw(HierarchicalLaw):
    """(13) minus K_s tanh(s / eps) (the README's example law)."""

    name = "tanh_test"

    def sliding_term(self, s):
        return np.tanh(np.asarray(s) / self.eps)


class OwnTorqueLaw(TanhLaw):
    """A law with its own torque (uses Jbar, Lambda and the gains directly)."""

    def torque(self, x: LawInputs) -> np.ndarray:
        return x.g + x.Jbar.T @ (x.Lambda @ x.vr_dot - x.K_d @ x.s - 0.1 * x.K_s @ x.s)


def rel(a, b) -> float:
    nb = np.linalg.norm(b)
    return float(np.linalg.norm(np.asarray(a) - b) / nb) if nb > 0 else float(np.linalg.norm(a))


def _pair(plant, law_cls, allocation="lsq_clip", use_vr=False):
    data = plant.make_data()
    stack = build_stack(plant, data, ScenarioSpec())
    lo, hi = plant.ctrl_limits()
    return [HierarchicalController(plant, stack, law_cls(use_vr=use_vr), Gains(kp=3, kd=3, ks=5),
                                   model_error=ModelError(1.4, 1.4),
                                   allocator=Allocator(lo, hi, allocation), backend=b)
            for b in ("numba", "numpy")]


@pytest.mark.parametrize("law_cls,kw", [(TanhLaw, {}), (TanhLaw, {"use_vr": True}),
                                        (OwnTorqueLaw, {}), (TanhLaw, {"allocation": "bounded"})])
def test_user_law_on_the_compiled_hierarchy_equals_the_reference(aiauv, law_cls, kw):
    fast, ref = _pair(aiauv, law_cls, **kw)
    fp = fast._fast_path()
    assert fp is not None and fp.py_law and ref._fast_path() is None
    for seed in range(3):
        d = random_state(aiauv, 40 + seed)
        t = 0.5 + seed
        of, on = fast.evaluate(d, t), ref.evaluate(d, t)
        np.testing.assert_array_equal(of.ranks, on.ranks)
        assert rel(of.tau, on.tau) < 1e-10
        assert rel(of.allocation.u, on.allocation.u) < 1e-9
        assert rel(of.allocation.achieved, on.allocation.achieved) < 1e-9
        for k in ("s", "v", "v_r", "error"):
            assert rel(getattr(of, k), getattr(on, k)) < 1e-10, k
        # every LawInputs field the law sees
        out, _, _ = fp.run(d, t)
        xf = fp.buffer_law_inputs(out)
        xn, _, _ = ref.law_inputs(d, t)
        for k in LawInputs.__dataclass_fields__:
            assert rel(getattr(xf, k), getattr(xn, k)) < 1e-10, k


def test_user_law_runs_the_python_callback(aiauv):
    """The compiled C callback cannot call the law: a user law closes the loop in Python."""
    fast, _ = _pair(aiauv, TanhLaw)
    d = aiauv.make_data()
    dist = make_disturbance(aiauv, "none")
    assert CompiledCallback.build(fast, dist, d, sampled=False) is None
