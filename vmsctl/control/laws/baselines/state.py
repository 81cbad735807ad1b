"""Controller state of the baselines (STA/GSTA's w, TPIK's velocity integral).

**Integration rule (one rule for every stateful law).** MuJoCo's RK4 calls the control
callback four times per step, at intermediate states that are not points of the trajectory.
A law's integral state z is therefore *held* over a step: every stage of step k reads z_k.
The state's rate is taken from the step's **first-stage** evaluation (the state at the step
start t_k, the evaluation the recorder also reads) and the state advances at the step boundary
by explicit Euler,

    z_{k+1} = z_k + dt * zdot(stage-1 evaluation of step k),

called by the simulation loop after each ``mj_step`` (:meth:`IntegralState.advance`). In
``sim.control=sampled`` mode the stage-1 evaluation of the last sampling step is reused (the
rate is held with the command, a zero-order hold), so the state still advances every step.
The rule does not depend on the number of stages, is deterministic (bit-reproducible: same
inputs, same floating-point operations in the same order) and makes z a function of the
recorded trajectory only. A run always starts from z = 0 (:meth:`IntegralState.reset`); the
harness' resume re-runs a job from its start or re-uses its finished result, never restarts
a run in the middle, so no state has to be saved.

**Anti-windup (clamping, "conditional integration").** If any actuator was at its limit in
the stage-1 allocation of the step, the components of zdot that would not decrease |z_i|
(z_i zdot_i >= 0) are set to zero (z_i is held; it may still decrease towards 0), and
|z_i| <= ``z_max`` always (element-wise clip; default: no bound).
``anti_windup=false`` integrates regardless (the ablation).

**One array.** :attr:`IntegralState.z` is updated in place (:meth:`advance`, :meth:`reset` at
an unchanged size), so the compiled kernels can read the very array (``kernels.layout.Params``
``sta_w`` for STA/GSTA). With the compiled control callback the update above runs inside the
callback (``kernels.laws.sta_advance``, the same floating-point operations in the same order,
so the Python and compiled callbacks stay bit-identical): at the first stage of step k+1,
before its evaluation, from step k's stage-1 output, and once more when the callback is
uninstalled at the run's end (so z after a run is z_N either way); :attr:`n_clamped` counts the
clamped steps of both.
"""

from __future__ import annotations

import numpy as np

__all__ = ["IntegralState"]


class IntegralState:
    """An integral controller state z with the stepping and anti-windup rule of this module."""

    def __init__(self, anti_windup: bool = True, z_max: float = np.inf):
        self.anti_windup = bool(anti_windup)
        self.z_max = float(z_max)
        self.z: np.ndarray | None = None
        self.n_clamped = 0  # steps in which the anti-windup clamp held a component

    def reset(self, n: int | None = None) -> None:
        """z = 0 (of size n, or lazily at the first evaluation)."""
        if n is None:
            self.z = None
        elif self.z is not None and self.z.shape == (n,):
            self.z[:] = 0.0  # in place: the compiled kernels may hold this array
        else:
            self.z = np.zeros(n)
        self.n_clamped = 0

    def value(self, n: int) -> np.ndarray:
        """The held state z_k (zeros of size n before the first step)."""
        if self.z is None or self.z.shape != (n,):
            self.z = np.zeros(n)
        return self.z

    def advance(self, zdot: np.ndarray, dt: float, saturated: bool) -> None:
        """z_{k+1} = clip(z_k + dt * zdot', +-z_max), zdot' = zdot with the clamp applied."""
        z = self.value(len(zdot))
        r = np.asarray(zdot, dtype=float)
        if self.anti_windup and saturated:
            grow = z * r >= 0.0
            if grow.any():
                r = np.where(grow, 0.0, r)
                self.n_clamped += 1
        z[:] = z + dt * r  # in place (module doc)
        if np.isfinite(self.z_max):
            np.clip(z, -self.z_max, self.z_max, out=z)
