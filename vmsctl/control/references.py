"""Reference trajectories x_d(t) with first and second time derivatives (Section 2.1)."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

__all__ = ["Reference", "Constant", "Sinusoid"]


class Reference(ABC):
    @abstractmethod
    def value(self, t: float) -> np.ndarray: ...

    @abstractmethod
    def velocity(self, t: float) -> np.ndarray: ...

    @abstractmethod
    def acceleration(self, t: float) -> np.ndarray: ...


class Constant(Reference):
    """x_d(t) = x0."""

    def __init__(self, x0):
        self.x0 = np.atleast_1d(np.asarray(x0, dtype=float)).copy()

    def value(self, t):
        return self.x0

    def velocity(self, t):
        return np.zeros_like(self.x0)

    def acceleration(self, t):
        return np.zeros_like(self.x0)


class Sinusoid(Reference):
    """x_d(t) = x0 + a sin(2 pi t / period + phase): the paper's forward-and-back end-effector
    motion (phase 0: it starts mid-stroke at its full speed a 2 pi / period).

    The paper gives no formula; the project fixes a = 0.2 m along inertial x, period 10 s.
    phase = -pi/2 starts the same motion at rest at a turning point, x0 - a cos(2 pi t / period)
    (``scenario.ee_start=rest``, :func:`vmsctl.scenario.build_stack`).
    """

    def __init__(self, x0, amplitude, period: float, phase: float = 0.0):
        self.x0 = np.atleast_1d(np.asarray(x0, dtype=float)).copy()
        self.a = np.broadcast_to(np.asarray(amplitude, dtype=float), self.x0.shape).copy()
        if not period > 0:
            raise ValueError(f"period={period!r}: expected a positive number of seconds")
        if not math.isfinite(phase):
            raise ValueError(f"phase={phase!r}: expected a finite angle (rad)")
        self.w = 2 * math.pi / float(period)
        self.phase = float(phase)

    def value(self, t):
        return self.x0 + self.a * math.sin(self.w * t + self.phase)

    def velocity(self, t):
        return self.a * self.w * math.cos(self.w * t + self.phase)

    def acceleration(self, t):
        return -self.a * self.w**2 * math.sin(self.w * t + self.phase)
