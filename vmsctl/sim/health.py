"""Whether a finished run did what it was asked: the ``lost`` status and the tracking warnings.

A run that ends ``ok`` is numerically healthy (:mod:`vmsctl.sim.loop`: finite, no MuJoCo warning,
every task error inside its divergence bound). That alone does not say the task was done.
This module adds what a user must know beyond it (docs/status-and-warnings.md):

- **status ``lost``** (:func:`lost_message`): the steady-state mean end-effector position
  error is above the error at t = 0, i.e. the run ended further from its target than it
  started. Such a run is a result (like ``diverged``), not ``ok``.
- **joint limit** (:class:`JointLimitWatch`): a joint that sits at a bound of its MuJoCo range
  (``jnt_range``, within ``warnings.joint_limit_margin`` of the range's width) at more than
  ``warnings.joint_pinned`` of the steady state's recorded samples.
- **tracking error** (:func:`tracking_warnings`): a steady-state mean end-effector position
  error above ``warnings.ee_pos_reach`` times the arm's reach (:func:`arm_reach`), or a mean
  orientation error above ``warnings.ee_ori_rad`` radians. The orientation metric is the norm
  of the error quaternion's vector part, |v| = sin(theta/2) for a rotation by theta about
  one axis, so the angle is theta = 2 asin |v| (at most pi).

Each warning line starts with its kind and a colon, as those of :mod:`vmsctl.sim.diagnostics`.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

__all__ = ["arm_reach", "JointLimitWatch", "tracking_warnings", "lost_message",
           "orientation_angle"]

_JOINTED = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))


def arm_reach(model: mujoco.MjModel, site: int) -> float:
    """The length of the chain that carries ``site`` (m): |site_pos| plus |body_pos| of every
    body from the site's body up to, not including, the first body without a hinge or slide
    joint (the vehicle, or a fixed arm base). An upper bound of the arm's reach from its first
    joint; 0 for a site on a body without such joints."""
    b = int(model.site_bodyid[site])
    if not _has_joint(model, b):
        return 0.0
    length = float(np.linalg.norm(model.site_pos[site]))
    while b > 0 and _has_joint(model, b):
        length += float(np.linalg.norm(model.body_pos[b]))
        b = int(model.body_parentid[b])
    return length


def _has_joint(model: mujoco.MjModel, body: int) -> bool:
    first, n = int(model.body_jntadr[body]), int(model.body_jntnum[body])
    return any(int(model.jnt_type[j]) in _JOINTED for j in range(first, first + n))


class JointLimitWatch:
    """Per limited hinge/slide joint: at how many of the steady state's recorded samples
    (t >= ``transient``) it sits within ``margin`` x (range width) of a bound of its range.

    :meth:`sample` is called at the loop's sample points; a sample is kept per step index,
    so the chunked loop's replay of a stretch overwrites its own samples with the same
    values."""

    def __init__(self, model: mujoco.MjModel, transient: float, margin: float):
        ids = [j for j in range(model.njnt)
               if int(model.jnt_type[j]) in _JOINTED and bool(model.jnt_limited[j])]
        self.names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"
                      for j in ids]
        self.qadr = np.array([int(model.jnt_qposadr[j]) for j in ids], dtype=np.intp)
        rng = np.array([model.jnt_range[j] for j in ids], dtype=float).reshape(-1, 2)
        tol = margin * (rng[:, 1] - rng[:, 0])
        self.lo, self.hi = rng[:, 0] + tol, rng[:, 1] - tol
        self.transient = transient
        self.at_limit: dict[int, np.ndarray] = {}

    def sample(self, k: int, t: float, qpos: np.ndarray) -> None:
        if len(self.qadr) and t >= self.transient - 1e-12:
            q = qpos[self.qadr]
            self.at_limit[k] = (q <= self.lo) | (q >= self.hi)

    def fractions(self, k_done: int) -> dict[str, float]:
        """joint name -> fraction of the steady-state samples (steps < ``k_done``) at a
        limit; empty without such samples."""
        rows = [v for k, v in self.at_limit.items() if k < k_done]
        if not rows:
            return {}
        frac = np.mean(np.array(rows), axis=0)
        return {n: float(f) for n, f in zip(self.names, frac, strict=True)}


def joint_limit_warnings(fractions: dict[str, float], thresholds) -> list[str]:
    """``joint limit: ...`` per joint at a limit longer than ``warnings.joint_pinned``."""
    th = thresholds.joint_pinned
    return [f"joint limit: {name} at a bound of its range {100 * f:.0f} % of the steady state "
            f"(> warnings.joint_pinned={th:g})" for name, f in fractions.items() if f > th]


def orientation_angle(v: float) -> float:
    """theta = 2 asin |v| (rad) of an error quaternion's vector-part norm |v|."""
    return 2.0 * math.asin(min(1.0, abs(v)))


def tracking_warnings(metrics: dict, reach_m: float, thresholds) -> list[str]:
    """``tracking error: ...`` where the steady-state mean ee position error exceeds
    ``warnings.ee_pos_reach`` x ``reach_m`` or the mean orientation error exceeds
    ``warnings.ee_ori_rad`` (module docstring)."""
    w: list[str] = []
    pos, ori = metrics.get("pos_mean_cm"), metrics.get("ori_mean")
    bound_cm = 100.0 * thresholds.ee_pos_reach * reach_m
    if isinstance(pos, float) and math.isfinite(pos) and reach_m > 0 and pos > bound_cm:
        w.append(f"tracking error: ee position {pos:.3g} cm in the steady state, "
                 f"{pos / reach_m:.1f} % of the arm's reach {reach_m:.3g} m "
                 f"(> warnings.ee_pos_reach={thresholds.ee_pos_reach:g})")
    if isinstance(ori, float) and math.isfinite(ori):
        theta = orientation_angle(ori)
        if theta > thresholds.ee_ori_rad:
            w.append(f"tracking error: ee orientation {theta:.3g} rad in the steady state "
                     f"(ori_mean {ori:.3g} = sin(theta/2); > warnings.ee_ori_rad="
                     f"{thresholds.ee_ori_rad:g})")
    return w


def lost_message(metrics: dict) -> str | None:
    """Why a finished run is ``lost`` (its steady-state mean ee position error above the
    error at t = 0), or None."""
    ss, p0 = metrics.get("pos_mean_cm"), metrics.get("initial_pos_cm")
    if isinstance(ss, float) and isinstance(p0, float) and math.isfinite(ss) \
            and math.isfinite(p0) and ss > p0:
        return (f"lost: the steady-state ee position error {ss:.3g} cm is above the initial "
                f"{p0:.3g} cm (the run ended further from its target than it started)")
    return None
