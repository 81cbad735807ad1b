"""Super-twisting on the hierarchy's sliding variables (BASELINES.md §1).

Everything of the SMC law (14) is kept and its switching term -K_s sgn(s) is replaced, element
by element of the decoupled sliding variable s = v - v_r (Section 3.3), by the generalized
super-twisting algorithm (Moreno & Osorio 2012, eqs. (3)-(4); k3 = 0: Levant's 1993 STA):

    F_sta = -k1 phi1(s) + w,           w_dot = -k2 phi2(s)
    phi1(s) = |s|^(1/2) sgn(s) + k3 s
    phi2(s) = 1/2 sgn(s) + 3/2 k3 |s|^(1/2) sgn(s) + k3^2 s

so that tau = g + Jbar^T [ Lambda vr_dot + (Gamma_d + Delta_d) v_r + (Gamma_s + Delta_nd) v
                           - K_d s + F_sta ].

The discontinuity sits behind the integral: the input is continuous, while s and s_dot still
converge in finite time for a Lipschitz disturbance (|d_dot| <= L; rules of thumb
k1 = 1.5 sqrt(L), k2 = 1.1 L, Levant 2003 / Moreno & Osorio 2012). Gains k1, k2, k3 are scalars
or one entry per task (``controller.k1|k2|k3``, as K'_s); with scalar or per-task gains the
term equals its projected form Jbar^T P K P phi (P = Jbar Jbar^+), because Jbar^T = Jbar^T P
and P is block diagonal. w is controller state: held over each RK4 step, advanced at the step
boundary from the first-stage s, clamped under actuator saturation
(:mod:`vmsctl.baselines.state`).
"""

from __future__ import annotations

import numpy as np

from ..hierarchy import block_gain
from ..laws import HierarchicalLaw, LawInputs, register_law
from .state import IntegralState

__all__ = ["GSTALaw", "STALaw", "phi1", "phi2"]


def phi1(s: np.ndarray, k3) -> np.ndarray:
    """|s|^(1/2) sgn(s) + k3 s (element-wise)."""
    return np.sqrt(np.abs(s)) * np.sign(s) + k3 * s


def phi2(s: np.ndarray, k3) -> np.ndarray:
    """phi1' phi1 = 1/2 sgn(s) + 3/2 k3 |s|^(1/2) sgn(s) + k3^2 s (element-wise)."""
    return 0.5 * np.sign(s) + 1.5 * k3 * np.sqrt(np.abs(s)) * np.sign(s) + k3 * k3 * s


def _diag_gain(value, dims, key) -> np.ndarray:
    return np.diag(block_gain(value, dims, key)).copy()


@register_law
class GSTALaw(HierarchicalLaw):
    """(14) with -K_s sgn(s) replaced by the generalized super-twisting term (module doc)."""

    name = "gsta"
    equation = "(14) with GSTA (Moreno & Osorio 2012)"
    stateful = True
    uses_ks = False  # K_s of (14) is replaced by k1, k2, k3

    def __init__(self, eps: float = 0.01, use_vr: bool = False):
        super().__init__(eps=eps, use_vr=use_vr)
        self.k1, self.k2, self.k3 = 1.0, 1.0, 1.0
        self.state = IntegralState()
        self._gains: tuple | None = None  # (dims, k1, k2, k3) as per-element vectors

    def configure(self, cc) -> None:
        """Read k1, k2, k3, anti_windup, w_max from a ControllerConf."""
        self.k1, self.k2, self.k3 = cc.k1, cc.k2, self._k3(cc)
        self.state = IntegralState(cc.anti_windup, cc.w_max)
        self._gains = None

    def _k3(self, cc):
        return cc.k3

    def _vectors(self, m: int, dims=None):
        if self._gains is None or self._gains[0] != m:
            dims = dims or [m]
            self._gains = (m, *(_diag_gain(k, dims, f"controller.{n}") for k, n in
                                ((self.k1, "k1"), (self.k2, "k2"), (self.k3, "k3"))))
        return self._gains[1:]

    def bind(self, dims) -> None:
        """Size the gains and the state for a task stack of block sizes ``dims``."""
        self._gains = None
        self._vectors(int(sum(dims)), list(dims))
        self.state.reset(int(sum(dims)))

    def sta_force(self, s: np.ndarray) -> np.ndarray:
        """F_sta = -k1 phi1(s) + w (w: the held state)."""
        k1, _, k3 = self._vectors(len(s))
        return -k1 * phi1(s, k3) + self.state.value(len(s))

    def w_rate(self, s: np.ndarray) -> np.ndarray:
        """w_dot = -k2 phi2(s)."""
        _, k2, k3 = self._vectors(len(s))
        return -k2 * phi2(s, k3)

    def task_force(self, x: LawInputs) -> np.ndarray:
        return super().task_force(x) + self.sta_force(x.s)

    def advance(self, out, dt: float) -> None:
        """Advance w over one step from the stage-1 output ``out`` (state module's rule)."""
        self.state.advance(self.w_rate(np.asarray(out.s)), dt,
                           bool(np.any(out.allocation.saturated)))


@register_law
class STALaw(GSTALaw):
    """The plain super-twisting algorithm (Levant 1993): GSTA with k3 = 0."""

    name = "sta"
    equation = "(14) with STA (Levant 1993)"

    def __init__(self, eps: float = 0.01, use_vr: bool = False):
        super().__init__(eps=eps, use_vr=use_vr)
        self.k3 = 0.0

    def _k3(self, cc):
        return 0.0
