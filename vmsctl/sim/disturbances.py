"""Plant-side disturbances f of (3b), chosen by name (``disturbance.kind``).

f is given in the paper's coordinates (body-fixed base linear, base angular, joints) and mapped
into MuJoCo's ``qfrc_applied`` by :meth:`vmsctl.plants.plant.Plant.paper_to_qfrc` at every
integrator
stage (the base rotates within a step). Every time-varying disturbance is a pure function of
time, so RK4 stages see a consistent f and runs are deterministic. ``current`` is a uniform
ocean current: MuJoCo's ``opt.wind`` (world frame), which enters the fluid forces.

Sea-state kinds (seeded, parameters below): ``waves`` is wave-like forcing, a sum of sinusoids
whose amplitudes follow a JONSWAP spectrum (:func:`jonswap`); ``current_field`` is a slowly
varying current, ``opt.wind`` updated at every step start (:meth:`Disturbance.step_update`).

Extension point: subclass :class:`Disturbance` and add it to :data:`DISTURBANCES`. A subclass
that can be written as a gated sum of sinusoids may also give :meth:`Disturbance.compiled_form`
so that the compiled control callback (:mod:`vmsctl.sim.compiled_callback`) can apply it; otherwise
the
closed loop runs the Python callback.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from vmsctl.errors import ConfigError
from vmsctl.plants.plant import Plant

__all__ = ["Disturbance", "DISTURBANCES", "make_disturbance", "jonswap"]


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

    #: True if :meth:`step_update` must be called before every step (the closed loop does)
    updates_model = False

    def setup(self, model: mujoco.MjModel) -> None:
        """Called once before the run (e.g. to set ``opt.wind``)."""

    def step_update(self, model: mujoco.MjModel, t: float) -> None:
        """Called before the step starting at t where :attr:`updates_model` (e.g. a current
        that varies in time: ``opt.wind`` is held over the step's RK4 stages)."""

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


def jonswap(w: np.ndarray, hs: float, tp: float, gamma: float = 3.3) -> np.ndarray:
    """JONSWAP wave spectrum S(w) (m^2 s/rad) of significant height ``hs`` (m), peak period
    ``tp`` (s) and peak enhancement ``gamma`` (gamma = 1: Pierson-Moskowitz); DNV-RP-C205
    (2010), eq. 3.5.5.1-2: S = A_g 5/16 hs^2 wp^4 w^-5 exp(-5/4 (w/wp)^-4) gamma^r,
    r = exp(-(w - wp)^2 / (2 s^2 wp^2)), s = 0.07 (w <= wp) / 0.09, A_g = 1 - 0.287 ln gamma."""
    wp = 2 * math.pi / tp
    sig = np.where(w <= wp, 0.07, 0.09)
    r = np.exp(-((w - wp) ** 2) / (2 * sig**2 * wp**2))
    return ((1 - 0.287 * math.log(gamma)) * 5 / 16 * hs**2 * wp**4 * w**-5.0
            * np.exp(-1.25 * (w / wp) ** -4) * gamma**r)


class WaveDisturbance(ConstantDisturbance):
    """Wave-like forcing: per component f_j(t) = value_j eta_j(t) / std(eta), eta_j a sea
    elevation with a JONSWAP spectrum (:func:`jonswap`, ``peak_period`` Tp, ``gamma``).

    ``n_terms`` = 32 frequencies, one per equal bin of [0.5, 3] w_p with a seeded random
    position inside its bin (no common period), amplitudes sqrt(2 S(w_k) dw), random phases,
    drawn independently per component (``seed``). The spectrum's shape sets how the force's
    power spreads over frequency; its level is ``value`` (the force's standard deviation per
    component, N or N m, like the paper's f = 1), so ``hs`` cancels: no wave-body hydrodynamics
    (depth attenuation, added mass, excitation transfer functions) is modelled. A sum of
    sinusoids, so the compiled callback applies it."""

    kind = "waves"
    n_terms = 32

    def __init__(self, plant, value=1.0, peak_period=8.0, gamma=3.3, seed=0, **_):
        super().__init__(plant, value)
        if not (math.isfinite(peak_period) and peak_period > 0):
            raise ConfigError("disturbance.peak_period", peak_period, "a positive period (s)")
        if not (math.isfinite(gamma) and 1.0 <= gamma <= 10.0):
            raise ConfigError("disturbance.gamma", gamma,
                              "a peak enhancement in [1, 10] (1: Pierson-Moskowitz, 3.3: JONSWAP)")
        rng = np.random.default_rng(int(seed))
        wp = 2 * math.pi / float(peak_period)
        edges = np.linspace(0.5 * wp, 3.0 * wp, self.n_terms + 1)
        dw = edges[1] - edges[0]
        self.freq = edges[:-1][None, :] + dw * rng.uniform(0, 1, (self.nv, self.n_terms))
        a = np.sqrt(2 * jonswap(self.freq, 1.0, float(peak_period), float(gamma)) * dw)
        a /= np.sqrt((a**2).sum(axis=1, keepdims=True) / 2)  # unit std per component
        self.amp = a * self.f[:, None]
        self.phase = rng.uniform(0.0, 2 * math.pi, (self.nv, self.n_terms))

    def paper_force(self, t):
        return (self.amp * np.sin(self.freq * t + self.phase)).sum(axis=1)

    def compiled_form(self):
        if type(self) is not WaveDisturbance:
            return None
        return self._form(np.zeros(self.nv), self.amp, self.freq, self.phase)


class CurrentFieldDisturbance(CurrentDisturbance):
    """A slowly varying ocean current (world frame, m/s): per axis,
    c(t) = current + current_std sqrt(2/K) sum_k sin(w_k t + p_k), K = 4 terms with periods
    uniform in [current_period / 2, 2 current_period] (s) and random phases (``seed``).

    MuJoCo's fluid model takes one uniform ``opt.wind``, so the field varies in time, not in
    space; it is updated at every step start and held over the step's RK4 stages (at 1 ms
    steps and periods of tens of seconds the hold changes c by < 1e-4 of its variation)."""

    kind = "current_field"
    updates_model = True
    n_terms = 4

    def __init__(self, plant, current=(0.1, 0.0, 0.0), current_std=0.05, current_period=60.0,
                 seed=0, **_):
        super().__init__(plant, current)
        if not (math.isfinite(current_std) and current_std >= 0):
            raise ConfigError("disturbance.current_std", current_std, "a std >= 0 (m/s)")
        if not (math.isfinite(current_period) and current_period > 0):
            raise ConfigError("disturbance.current_period", current_period,
                              "a positive period (s)")
        rng = np.random.default_rng(int(seed))
        T = rng.uniform(0.5 * current_period, 2.0 * current_period, (3, self.n_terms))
        self.w = 2 * math.pi / T
        self.p = rng.uniform(0.0, 2 * math.pi, (3, self.n_terms))
        self.scale = float(current_std) * math.sqrt(2.0 / self.n_terms)

    def current_at(self, t: float) -> np.ndarray:
        return self.current + self.scale * np.sin(self.w * t + self.p).sum(axis=1)

    def setup(self, model):
        model.opt.wind[:] = self.current_at(0.0)

    def step_update(self, model, t):
        model.opt.wind[:] = self.current_at(t)

    def compiled_form(self):  # f = 0; the loop updates opt.wind between steps
        return self._form(np.zeros(self.nv), enabled=False) \
            if type(self) is CurrentFieldDisturbance else None


DISTURBANCES: dict[str, type[Disturbance]] = {
    "none": Disturbance,
    "constant": ConstantDisturbance,
    "step": StepDisturbance,
    "sinusoid": SinusoidDisturbance,
    "noise": NoiseDisturbance,
    "current": CurrentDisturbance,
    "waves": WaveDisturbance,
    "current_field": CurrentFieldDisturbance,
}


def make_disturbance(plant: Plant, kind: str, **params) -> Disturbance:
    """The disturbance registered as ``kind`` with its parameters."""
    try:
        cls = DISTURBANCES[kind]
    except KeyError:
        raise ConfigError("disturbance.kind", kind, f"one of {sorted(DISTURBANCES)}") from None
    return cls(plant, **params)
