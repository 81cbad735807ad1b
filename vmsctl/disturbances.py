"""Plant-side disturbances f of (3b), chosen by name (``disturbance.kind``).

f is given in the paper's coordinates (body-fixed base linear, base angular, joints) and mapped
into MuJoCo's ``qfrc_applied`` by :meth:`vmsctl.plant.Plant.paper_to_qfrc` at every integrator
stage (the base rotates within a step). Every time-varying disturbance is a pure function of
time, so RK4 stages see a consistent f and runs are deterministic. ``current`` is a uniform
ocean current: MuJoCo's ``opt.wind`` (world frame), which enters the fluid forces.

Extension point: subclass :class:`Disturbance` and add it to :data:`DISTURBANCES`. A subclass
that can be written as a gated sum of sinusoids may also give :meth:`Disturbance.compiled_form`
so that the compiled control callback (:mod:`vmsctl._callback`) can apply it; otherwise the
closed loop runs the Python callback.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from .errors import ConfigError
from .plant import Plant

__all__ = ["Disturbance", "DISTURBANCES", "make_disturbance"]


def _vector(value, nv: int, key: str) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = np.full(nv, float(a))
    if a.shape != (nv,) or not np.all(np.isfinite(a)):
        raise ConfigError(
            key, value, f"a finite scalar or a list of {nv} numbers (base linear 3, base angular 3,"
            f" then {nv - 6} joints, paper coordinates)"
        )
    return a


class Disturbance:
    """f(t) = 0; subclasses override :meth:`paper_force`."""

    kind = "none"

    def __init__(self, plant: Plant, **_):
        self.plant = plant
        self.nv = plant.nv

    def setup(self, model: mujoco.MjModel) -> None:
        """Called once before the run (e.g. to set ``opt.wind``)."""

    def paper_force(self, t: float) -> np.ndarray | None:
        return None

    def compiled_form(self):
        """(table, params) for the compiled callback, or None (then the Python callback runs).

        f_j(t) = [t >= t_start] (c_j + sum_k a_jk sin(w_jk t + p_jk)) with
        table = [c | a (K) | w (K) | p (K)] (nv x (1 + 3 K)) and params = [enabled, t_start,
        base body]. The base: f = 0, and any subclass that overrides :meth:`paper_force`
        without overriding this method gets None."""
        if type(self).paper_force is not Disturbance.paper_force:
            return None
        return self._form(np.zeros(self.nv), enabled=False)

    def _form(self, c, a=None, w=None, p=None, t_start: float = -math.inf,
              enabled: bool = True):
        k = 0 if a is None else a.shape[1]
        table = np.zeros((self.nv, 1 + 3 * k))
        table[:, 0] = c
        if k:
            table[:, 1:1 + k] = a
            table[:, 1 + k:1 + 2 * k] = w
            table[:, 1 + 2 * k:] = p
        return table, np.array([1.0 if enabled else 0.0, t_start, float(self.plant.base_body)])

    def apply(self, data: mujoco.MjData, t: float) -> None:
        f = self.paper_force(t)
        if f is None:
            data.qfrc_applied[:] = 0.0
        else:
            self.plant.paper_to_qfrc(data, f, out=data.qfrc_applied)


class ConstantDisturbance(Disturbance):
    """f = value (the paper: f = 1, every component)."""

    kind = "constant"

    def __init__(self, plant, value=1.0, **_):
        super().__init__(plant)
        self.f = _vector(value, self.nv, "disturbance.value")

    def paper_force(self, t):
        return self.f

    def compiled_form(self):
        return self._form(self.f) if type(self) is ConstantDisturbance else None


class StepDisturbance(ConstantDisturbance):
    """f = value for t >= t_start, 0 before."""

    kind = "step"

    def __init__(self, plant, value=1.0, t_start=0.0, **_):
        super().__init__(plant, value)
        if not math.isfinite(t_start) or t_start < 0:
            raise ConfigError("disturbance.t_start", t_start, "a finite time >= 0 (s)")
        self.t_start = float(t_start)

    def paper_force(self, t):
        return self.f if t >= self.t_start else None

    def compiled_form(self):
        return self._form(self.f, t_start=self.t_start) if type(self) is StepDisturbance else None


class SinusoidDisturbance(ConstantDisturbance):
    """f = value * sin(2 pi frequency t)."""

    kind = "sinusoid"

    def __init__(self, plant, value=1.0, frequency=0.1, **_):
        super().__init__(plant, value)
        if not (math.isfinite(frequency) and frequency > 0):
            raise ConfigError("disturbance.frequency", frequency, "a positive frequency (Hz)")
        self.w = 2 * math.pi * float(frequency)

    def paper_force(self, t):
        return self.f * math.sin(self.w * t)

    def compiled_form(self):
        if type(self) is not SinusoidDisturbance:
            return None
        n = self.nv
        return self._form(np.zeros(n), self.f[:, None], np.full((n, 1), self.w), np.zeros((n, 1)))


class NoiseDisturbance(ConstantDisturbance):
    """Seeded band-limited noise: per component, a sum of 32 sinusoids with random phases and
    frequencies uniform in (0, bandwidth], scaled to standard deviation ``value``.

    A deterministic function of t (no state), so RK4 stages and reruns agree.
    """

    kind = "noise"
    n_terms = 32

    def __init__(self, plant, value=1.0, bandwidth=1.0, seed=0, **_):
        super().__init__(plant, value)
        if not (math.isfinite(bandwidth) and bandwidth > 0):
            raise ConfigError("disturbance.bandwidth", bandwidth, "a positive bandwidth (Hz)")
        rng = np.random.default_rng(int(seed))
        self.freq = rng.uniform(0.0, float(bandwidth), (self.nv, self.n_terms)) * 2 * math.pi
        self.phase = rng.uniform(0.0, 2 * math.pi, (self.nv, self.n_terms))
        # each sinusoid has variance 1/2: sum of n has n/2
        self.scale = self.f * math.sqrt(2.0 / self.n_terms)

    def paper_force(self, t):
        return self.scale * np.sin(self.freq * t + self.phase).sum(axis=1)

    def compiled_form(self):
        if type(self) is not NoiseDisturbance:
            return None
        a = np.repeat(self.scale[:, None], self.n_terms, axis=1)
        return self._form(np.zeros(self.nv), a, self.freq, self.phase)


class CurrentDisturbance(Disturbance):
    """A uniform ocean current (world frame, m/s), through MuJoCo's ``opt.wind``."""

    kind = "current"

    def __init__(self, plant, current=(0.1, 0.0, 0.0), **_):
        super().__init__(plant)
        c = np.asarray(current, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ConfigError("disturbance.current", current, "a list of 3 finite numbers (m/s)")
        self.current = c

    def setup(self, model):
        model.opt.wind[:] = self.current

    def compiled_form(self):  # f = 0: the current acts through the fluid model
        return self._form(np.zeros(self.nv), enabled=False) if type(self) is CurrentDisturbance \
            else None


DISTURBANCES: dict[str, type[Disturbance]] = {
    "none": Disturbance,
    "constant": ConstantDisturbance,
    "step": StepDisturbance,
    "sinusoid": SinusoidDisturbance,
    "noise": NoiseDisturbance,
    "current": CurrentDisturbance,
}


def make_disturbance(plant: Plant, kind: str, **params) -> Disturbance:
    """The disturbance registered as ``kind`` with its parameters."""
    try:
        cls = DISTURBANCES[kind]
    except KeyError:
        raise ConfigError("disturbance.kind", kind, f"one of {sorted(DISTURBANCES)}") from None
    return cls(plant, **params)
