"""Each degree of freedom's control authority, and disturbances sized to it (SPEC §8).

The authority of DoF i is the largest generalised force the actuators can produce along e_i
alone, within their limits, in the paper's coordinates of (3b) (body-fixed base linear, base
angular, joints; the coordinates the disturbance f is given in):

    a_i^+ = max t  s.t.  B_p(q) u = t e_i,  lo <= u <= hi,  t >= 0        (LP)

and a_i^- the same along -e_i; the authority is a_i = min(a_i^+, a_i^-), what the plant can
push in either sense (thrusters with asymmetric limits, e.g. the T200's [-40.2, 50] N, differ
by direction). B_p is B(q) of :meth:`vmsctl.plants.plant.Plant.actuator_map` with its base-linear
rows rotated into the body frame (f_lin = R^T qfrc_lin, :meth:`Plant.paper_to_qfrc`), and
the limits are the actuators' ctrlrange, tightened by forcerange / gain where that is smaller
(u is a command; its force is gain x u, its generalised force B u includes the gear).

**Pure-axis reading.** Every other component of B_p u is constrained to zero: the authority
along roll is what the thrusters give in roll while holding surge, sway, ... and the joints at
zero, not the roll component of a wrench that also pushes elsewhere. This is the force a
disturbance along e_i alone must be countered with, so f_i / a_i is the fraction of the
plant's capacity that component takes. For a joint driven by one motor of gear g and limits
[lo, hi] it is g min(|lo|, |hi|) (the thrusters on the base give no joint torque); for the
base it depends on the whole thruster configuration. Solved with
:func:`scipy.optimize.linprog` (HiGHS) at the start state; a DoF the actuators cannot push
alone has authority 0; an unbounded LP (an unlimited actuator in the way) is refused.

``disturbance.scale=authority`` sets the level of f (the constant value, the step's and
sinusoid's amplitude, the noise's and waves' standard deviation) to
f_i = ``disturbance.value`` x ``disturbance.ratio`` x a_i, ``value`` then a dimensionless
multiple (1 in every shipped disturbance: f_i = ratio x a_i); ``disturbance.ratio`` defaults to
0.1, the paper's f = 1 N m against its 10 N m joints. ``scale=absolute`` (the default) keeps
``disturbance.value`` in N and N m.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from vmsctl.errors import ConfigError
from vmsctl.plants.plant import Plant

__all__ = ["SCALES", "paper_actuator_map", "command_limits", "axis_authority",
           "dof_authority", "check_ratio", "disturbance_level"]

#: the accepted values of ``disturbance.scale``
SCALES = ("absolute", "authority")


def paper_actuator_map(plant: Plant, data: mujoco.MjData) -> np.ndarray:
    """B_p(q) (nv x nu): B(q) in the paper's coordinates (base-linear rows body-fixed)."""
    B = plant.actuator_map(data).copy()
    B[:3] = plant.base_rotation(data).T @ B[:3]
    return B


def command_limits(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) per actuator command: ctrlrange where ctrllimited, tightened by forcerange /
    gain where forcelimited (gain = gainprm[0]); +-inf where neither limits it."""
    lo = np.full(model.nu, -np.inf)
    hi = np.full(model.nu, np.inf)
    c = model.actuator_ctrllimited.astype(bool)
    lo[c], hi[c] = model.actuator_ctrlrange[c, 0], model.actuator_ctrlrange[c, 1]
    g = model.actuator_gainprm[:, 0]
    for a in np.flatnonzero(model.actuator_forcelimited.astype(bool)):
        if g[a] > 0:
            flo, fhi = model.actuator_forcerange[a] / g[a]
            lo[a], hi[a] = max(lo[a], flo), min(hi[a], fhi)
    return lo, hi


def axis_authority(B: np.ndarray, lo: np.ndarray, hi: np.ndarray, i: int,
                   sign: float = 1.0) -> float:
    """max t >= 0 with B u = sign t e_i and lo <= u <= hi (the module's LP); 0 when only
    t = 0 is feasible, inf when unbounded."""
    from scipy.optimize import linprog

    n, nu = B.shape
    e = np.zeros(n)
    e[i] = sign
    A_eq = np.hstack([B, -e[:, None]])  # B u - sign t e_i = 0
    c = np.zeros(nu + 1)
    c[-1] = -1.0  # maximise t
    bounds = [(None if not math.isfinite(a) else float(a),
               None if not math.isfinite(b) else float(b)) for a, b in zip(lo, hi, strict=True)]
    res = linprog(c, A_eq=A_eq, b_eq=np.zeros(n), bounds=[*bounds, (0.0, None)],
                  method="highs")
    if res.status == 3:
        return math.inf
    if res.status != 0:  # infeasible cannot happen (u = 0, t = 0 is feasible): numerical
        raise RuntimeError(f"authority LP along DoF {i}: {res.message}")
    return max(0.0, float(res.x[-1]))


def dof_authority(plant: Plant, data: mujoco.MjData, both: bool = False):
    """Authority a_i of every DoF (nv, paper coordinates) at the state ``data``; with
    ``both`` also (a^+, a^-) per DoF. Raises :class:`ConfigError` (key
    ``disturbance.scale``) if a DoF's authority is unbounded (an actuator without limits)."""
    B = paper_actuator_map(plant, data)
    lo, hi = command_limits(plant.model)
    plus = np.array([axis_authority(B, lo, hi, i, 1.0) for i in range(plant.nv)])
    minus = np.array([axis_authority(B, lo, hi, i, -1.0) for i in range(plant.nv)])
    a = np.minimum(plus, minus)
    if not np.all(np.isfinite(a)):
        bad = [int(i) for i in np.flatnonzero(~np.isfinite(a))]
        raise ConfigError("disturbance.scale", "authority", "actuators with finite limits "
                          "(ctrlrange) on every DoF", f"disturbance.scale='authority' needs "
                          f"finite actuator limits: the authority of DoF {bad} is unbounded "
                          "(an actuator without ctrlrange, or plant.actuator_limits=false); "
                          "use disturbance.scale=absolute")
    return (a, plus, minus) if both else a


def check_ratio(ratio, nv: int) -> np.ndarray:
    """``disturbance.ratio`` as an nv-vector: a finite number >= 0, or a list of nv of them."""
    what = f"a finite number >= 0 or a list of {nv} such numbers (f_i / authority_i)"
    if isinstance(ratio, bool) or isinstance(ratio, str):
        raise ConfigError("disturbance.ratio", ratio, what)
    try:
        r = np.asarray(ratio, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError("disturbance.ratio", ratio, what) from None
    if r.ndim == 0:
        r = np.full(nv, float(r))
    if r.shape != (nv,) or not np.all(np.isfinite(r)) or np.any(r < 0):
        raise ConfigError("disturbance.ratio", ratio, what)
    return r


def disturbance_level(plant: Plant, data: mujoco.MjData, scale: str, value, ratio):
    """The level the disturbance is built with: ``value`` as given (``scale=absolute``, N and
    N m) or value x ratio x authority per DoF (``scale=authority``: ``value`` is then a
    dimensionless multiple, 1 in every shipped disturbance, so a sweep of
    ``disturbance.value`` scales the plant-sized f instead of being ignored)."""
    if scale == "absolute":
        return value
    if scale != "authority":
        raise ConfigError("disturbance.scale", scale, f"one of {list(SCALES)}")
    r = check_ratio(ratio, plant.nv)
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        v = np.full(0, np.nan)
    if v.ndim == 0:
        v = np.full(plant.nv, float(v))
    if v.shape != (plant.nv,) or not np.all(np.isfinite(v)):
        raise ConfigError("disturbance.value", value, f"a finite scalar or a list of "
                          f"{plant.nv} numbers (with disturbance.scale=authority: multiples "
                          "of disturbance.ratio x authority)")
    return (v * r * dof_authority(plant, data)).tolist()
