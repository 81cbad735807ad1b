"""Super-twisting on the hierarchy's sliding variables (docs/baselines.md).

Everything of the SMC law (14) is kept and its switching term -K_s sgn(s) is replaced, element
by element of the decoupled sliding variable s = v - v_r (Section 3.3), by the generalized
super-twisting algorithm (Moreno & Osorio 2012, eqs. (3)-(4); k3 = 0: Levant's 1993 STA):

    F_sta = -k1 phi1(s) + w,           w_dot = -k2 phi2(s)
    phi1(s) = |s|^(1/2) sgn(s) + k3 s
    phi2(s) = 1/2 sgn(s) + 3/2 k3 |s|^(1/2) sgn(s) + k3^2 s

so that tau = g + Jbar^T [ Lambda vr_dot + (Gamma_d + Delta_d) v_r + (Gamma_s + Delta_nd) v
                           - K_d s + S F_sta ].

**Scaling S (explicit choice, ``controller.sta_scale``).** ``force`` (default): S = I, the
literal replacement of K_s sgn(s) of (14) in force units, gains comparable to K'_s = 5.
``inertia``: S = Lambda (block diagonal), so that k1, k2 are in acceleration units and
Levant's conditions (stated for a unit control gain; here the gain is Lambda^-1, (19)) apply
channel by channel. Measured on the AIAUV (paper scenario, 3 s): ``inertia`` is much worse
(29 cm mean position error vs 3.3 cm), because Lambda_i = 1/sigma_i^2 reaches 1/sv_tol^2 = 1e4
in the nearly singular directions the hierarchy keeps, and the square-root term is then huge
there; it stays as the ablation.

**Compiled.** With ``backend=numba`` the whole law runs in the fused kernel
(``kernels.laws.SLIDE_GSTA``, a row of ``COMPILED_LAWS``): the kernel reads w from
``Params.sta_w``, which *is* this law's ``state.z`` (one array, never copied), and the gains
from :meth:`GSTALaw.kernel_gains`. The state's step-boundary update runs where the stepping
runs: :meth:`GSTALaw.advance` (numpy) after each ``mj_step`` with the Python callback, the
compiled callback's own :func:`vmsctl.kernels.laws.sta_advance` (the same operations, bit for
bit) with the compiled one (:mod:`.state` has the rule).
"""

from __future__ import annotations

import numpy as np

from vmsctl.control.hierarchy import block_gain
from vmsctl.control.laws.base import HierarchicalLaw, LawInputs, register_law
from vmsctl.control.laws.baselines.state import IntegralState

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
        self._kmat: tuple | None = None  # (the _gains it was stacked from, [k1; k2; k3])
        self.scale = "force"

    #: S of the module doc: ``inertia`` (S = Lambda) or ``force`` (S = I)
    STA_SCALES = ("inertia", "force")

    def configure(self, cc) -> None:
        """Read k1, k2, k3, sta_scale, anti_windup, w_max from a ControllerConf."""
        self.k1, self.k2, self.k3 = cc.k1, cc.k2, self._k3(cc)
        self.scale = cc.sta_scale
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

    def kernel_gains(self, m: int) -> np.ndarray:
        """[k1; k2; k3] per element (3 x m, C order) for the compiled kernel; the same array
        while the gains are unchanged (the kernel's records are rebuilt when it changes)."""
        self._vectors(m)
        if self._kmat is None or self._kmat[0] is not self._gains:
            self._kmat = (self._gains, np.ascontiguousarray(np.vstack(self._gains[1:]),
                                                            dtype=float))
        return self._kmat[1]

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

    def scaled_sta_force(self, s: np.ndarray, Lambda: np.ndarray) -> np.ndarray:
        """S F_sta (S = Lambda or I, module doc)."""
        F = self.sta_force(s)
        return Lambda @ F if self.scale == "inertia" else F

    def task_force(self, x: LawInputs) -> np.ndarray:
        return super().task_force(x) + self.scaled_sta_force(x.s, x.Lambda)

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
