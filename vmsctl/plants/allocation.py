"""Thrust allocation: generalised tau -> actuator commands u through B(q).

``lsq_clip`` (default): the minimum-norm least-squares solution u = B^+ tau, then saturation to
the actuator limits. ``bounded``: bounded least squares (scipy.optimize.lsq_linear), the best
tau achievable within the limits. Both report the achieved generalised force B u and the
residual tau - B u.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Allocation", "Allocator", "ALLOCATORS"]

ALLOCATORS = ("lsq_clip", "bounded")


@dataclass
class Allocation:
    u: np.ndarray  # (nu) commands, within limits
    achieved: np.ndarray  # (nv) B u
    residual: np.ndarray  # (nv) tau - B u
    saturated: np.ndarray  # (nu) bool, command at a limit after allocation


class Allocator:
    """Least-squares allocation with saturation (or bounded least squares)."""

    def __init__(self, lower: np.ndarray, upper: np.ndarray, method: str = "lsq_clip",
                 rcond: float = 1e-10):
        if method not in ALLOCATORS:
            raise ValueError(f"controller.allocation={method!r}: expected one of {ALLOCATORS}")
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.method = method
        self.rcond = rcond
        # a command within 1e-9 (relative) of a finite limit counts as saturated
        with np.errstate(invalid="ignore"):
            self._hi_sat = np.where(np.isfinite(self.upper), self.upper - 1e-9 * np.maximum(
                1.0, np.abs(self.upper)), np.inf)
            self._lo_sat = np.where(np.isfinite(self.lower), self.lower + 1e-9 * np.maximum(
                1.0, np.abs(self.lower)), -np.inf)

    def _min_norm(self, B: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """u = B^+ tau, the minimum-norm least-squares solution.

        B (nv x nu, nu >= nv) of full row rank: u = B^T (B B^T)^{-1} tau by Cholesky (fast);
        otherwise (e.g. a straight snake has no roll authority) the SVD-based lstsq.
        """
        G = B @ B.T
        try:
            L = np.linalg.cholesky(G)
        except np.linalg.LinAlgError:
            return np.linalg.lstsq(B, tau, rcond=self.rcond)[0]
        dg = np.diag(L)
        if dg.min() <= 1e-6 * dg.max():  # nearly rank deficient: cond(B) > 1e6
            return np.linalg.lstsq(B, tau, rcond=self.rcond)[0]
        y = np.linalg.solve(L, tau)
        return B.T @ np.linalg.solve(L.T, y)

    def __call__(self, B: np.ndarray, tau: np.ndarray) -> Allocation:
        if self.method == "lsq_clip":
            u = self._min_norm(B, tau)
            u = np.clip(u, self.lower, self.upper)
        else:
            from scipy.optimize import lsq_linear  # only here: scipy costs ~0.5 s to import

            u = lsq_linear(B, tau, bounds=(self.lower, self.upper), method="bvls").x
            u = np.clip(u, self.lower, self.upper)  # bvls may overshoot a bound by an ulp
        achieved = B @ u
        sat = (u >= self._hi_sat) | (u <= self._lo_sat)
        return Allocation(u=u, achieved=achieved, residual=tau - achieved, saturated=sat)
