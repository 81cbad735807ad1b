"""The law base: the inputs of a law (:class:`LawInputs`), the common form of Table 1's laws
(:class:`HierarchicalLaw`) and the registry (:data:`LAWS`, :func:`register_law`,
:func:`make_law`). Pure numpy on the hierarchy's quantities; the four laws themselves are in
:mod:`vmsctl.control.laws.table1`.

All four share one form,

    tau = g + Jbar^T [ Lambda vr_dot + (Gamma_d + a Delta_d) v_r + (Gamma_s + a Delta_nd) v_x
                       - K_d s - K_s phi(s) ],

with a = 0 for the standard law (12) and 1 otherwise, phi = 0 (12, 13), sgn (14) or sat_eps
(15) for (16), and v_x = v (the paper's laws) or v_r (the variant that keeps stability but not
strict decoupling, Section 3.3). Extension point: subclass :class:`HierarchicalLaw` and
override :meth:`HierarchicalLaw.sliding_term` or :meth:`HierarchicalLaw.torque`, then register
it in :data:`LAWS`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "LawInputs",
    "HierarchicalLaw",
    "LAWS",
    "sat",
    "make_law",
    "register_law",
]


def sat(x: np.ndarray, eps: float) -> np.ndarray:
    """sat_eps(x) of (15), element-wise: sgn(x) if |x| > eps, x / eps otherwise."""
    return np.clip(np.asarray(x) / eps, -1.0, 1.0)


@dataclass
class LawInputs:
    """What every law of Table 1 needs at one state (Section 3.3 notation)."""

    g: np.ndarray  # (d)
    Jbar: np.ndarray  # (m, d)
    Lambda: np.ndarray  # (m, m)
    Gamma_d: np.ndarray
    Gamma_s: np.ndarray
    Delta_d: np.ndarray
    Delta_nd: np.ndarray
    v: np.ndarray  # (m) Jbar zeta
    v_r: np.ndarray  # (m)
    vr_dot: np.ndarray  # (m)
    s: np.ndarray  # (m) v - v_r
    K_d: np.ndarray  # (m, m) projected
    K_s: np.ndarray  # (m, m) projected


class HierarchicalLaw:
    """Common form of (12)-(16); subclasses set the hydrodynamic flag and the sliding term."""

    name = "hierarchical"
    equation = ""
    hydrodynamic = True

    def __init__(self, eps: float = 0.01, use_vr: bool = False):
        self.eps = float(eps)
        self.use_vr = bool(use_vr)

    def sliding_term(self, s: np.ndarray) -> np.ndarray | None:
        return None

    def task_force(self, x: LawInputs) -> np.ndarray:
        """The bracket of (12)-(16): a force in the decoupled task coordinates (m)."""
        vx = x.v_r if self.use_vr else x.v
        F = x.Lambda @ x.vr_dot - x.K_d @ x.s
        if self.hydrodynamic:
            F += (x.Gamma_d + x.Delta_d) @ x.v_r + (x.Gamma_s + x.Delta_nd) @ vx
        else:
            F += x.Gamma_d @ x.v_r + x.Gamma_s @ vx
        phi = self.sliding_term(x.s)
        if phi is not None:
            F -= x.K_s @ phi
        return F

    def torque(self, x: LawInputs) -> np.ndarray:
        """Generalised control force tau (d)."""
        return x.g + x.Jbar.T @ self.task_force(x)


#: law name -> class: what ``controller.name`` selects. Filled by :func:`register_law`, at import
#: of :mod:`vmsctl.control.laws` (Table 1's four laws, then the baselines) and of user law modules.
LAWS: dict[str, type[HierarchicalLaw]] = {}


def register_law(cls: type[HierarchicalLaw], name: str | None = None) -> type[HierarchicalLaw]:
    """Register a law class under ``name`` (default ``cls.name``); usable as a decorator.

    The registered name is what ``controller.name`` selects. Register at import time of a
    module that every worker imports (e.g. the module defining the law), so parallel
    launchers' workers see it too.
    """
    if not (isinstance(cls, type) and issubclass(cls, HierarchicalLaw)):
        raise TypeError(f"{cls!r} is not a subclass of HierarchicalLaw")
    LAWS[name or cls.name] = cls
    return cls


def make_law(name: str, eps: float = 0.01, use_vr: bool = False) -> HierarchicalLaw:
    """The law registered as ``name``; unknown names raise ConfigError listing the accepted."""
    try:
        cls = LAWS[name]
    except KeyError:
        from vmsctl.errors import ConfigError

        raise ConfigError("controller.name", name, f"one of {sorted(LAWS)}") from None
    return cls(eps=eps, use_vr=use_vr)
