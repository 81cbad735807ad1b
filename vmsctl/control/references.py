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
    """x_d(t) = x0 + a sin(2 pi t / period): the paper's forward-and-back end-effector motion.

    The paper gives no formula; the project fixes a = 0.2 m along inertial x, period 10 s.
    """

    def __init__(self, x0, amplitude, period: float):
        self.x0 = np.atleast_1d(np.asarray(x0, dtype=float)).copy()
        self.a = np.broadcast_to(np.asarray(amplitude, dtype=float), self.x0.shape).copy()
        if not period > 0:
            raise ValueError(f"period={period!r}: expected a positive number of seconds")
        self.w = 2 * math.pi / float(period)

    def value(self, t):
        return self.x0 + self.a * math.sin(self.w * t)

    def velocity(self, t):
        return self.a * self.w * math.cos(self.w * t)

    def acceleration(self, t):
        return -self.a * self.w**2 * math.sin(self.w * t)
