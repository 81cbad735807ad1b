"""The plant handle: an MJCF vehicle-manipulator model with its named parts resolved.

A :class:`Plant` loads an MJCF file, checks that it is a floating-base VMS (free joint on the
base, the task sites, thrusters and joint motors), resolves names into indices, and offers the
two maps every controller needs:

- :meth:`Plant.actuator_map`: B(q), nv x nu, the generalised force per unit actuator command,
  read from MuJoCo's actuator moments (``data.actuator_moment``);
- :meth:`Plant.paper_to_qfrc`: a generalised force given in the paper's coordinates of (3b)
  (body-fixed base linear, body-fixed base angular, joints) mapped into MuJoCo's generalised
  coordinates (free joint: world-frame linear, body-frame angular velocity).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import mujoco
import numpy as np

from vmsctl.config import MJCF_DIR
from vmsctl.errors import PlantError

__all__ = ["Plant", "DEFAULT_MJCF"]

DEFAULT_MJCF = MJCF_DIR / "aiauv" / "aiauv.xml"


@dataclass
class Plant:
    """An MJCF VMS with resolved indices (build with :meth:`Plant.load`)."""

    model: mujoco.MjModel
    path: str
    ee_site: int
    base_site: int
    base_body: int
    free_joint: int
    hinge_joints: np.ndarray  # joint ids of the manipulator joints, in dof order
    hinge_dofs: np.ndarray  # their dof addresses
    thrusters: np.ndarray  # actuator ids with a site transmission
    motors: np.ndarray  # actuator ids with a joint transmission
    keyframe: int | None = None
    names: dict[str, list[str]] = field(default_factory=dict)

    # ------------------------------------------------------------------ loading
    @classmethod
    def load(
        cls,
        path: str | os.PathLike | None = None,
        ee_site: str = "ee",
        base_site: str = "base",
        keyframe: str | None = "c_shape",
    ) -> Plant:
        """Load and check an MJCF plant; raise :class:`PlantError` naming every missing part."""
        path = str(DEFAULT_MJCF if path is None else path)
        if not os.path.isfile(path):
            raise PlantError(f"plant.mjcf={path!r}: no such file (expected a path to an MJCF .xml)")
        try:
            model = mujoco.MjModel.from_xml_path(path)
        except Exception as exc:  # MuJoCo's compile error, one line
            raise PlantError(f"plant.mjcf={path!r}: MuJoCo cannot compile it: {exc}") from exc
        return cls.from_model(model, path, ee_site, base_site, keyframe)

    @classmethod
    def from_model(
        cls,
        model: mujoco.MjModel,
        path: str = "<model>",
        ee_site: str = "ee",
        base_site: str = "base",
        keyframe: str | None = "c_shape",
    ) -> Plant:
        missing: list[str] = []
        free = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        if len(free) != 1:
            missing.append(f"exactly one free joint on the base body (found {len(free)})")
        elif model.jnt_dofadr[free[0]] != 0:
            missing.append("the free joint must be the first joint (dofs 0..5)")
        others = [j for j in range(model.njnt) if j not in free]
        bad = [
            mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"#{j}"
            for j in others
            if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE
        ]
        if bad:
            missing.append(f"only hinge joints besides the free joint (found non-hinge: {bad})")
        sites = {}
        for role, name in (("ee", ee_site), ("base", base_site)):
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
            if sid < 0:
                missing.append(f"site {name!r} (the {role} task site)")
            sites[role] = sid
        thr = [
            a for a in range(model.nu) if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_SITE
        ]
        mot = [
            a for a in range(model.nu) if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
        ]
        if not thr:
            missing.append("thruster actuators (site transmission)")
        if others and not mot:
            missing.append("joint motor actuators (joint transmission)")
        key = None
        if keyframe is not None:
            key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
            if key < 0:
                missing.append(f"keyframe {keyframe!r}")
        if missing:
            raise PlantError(
                f"plant.mjcf={path!r} is not a usable vehicle-manipulator model; missing: "
                + "; ".join(missing)
            )
        hinge = np.array(sorted(others, key=lambda j: model.jnt_dofadr[j]), dtype=int)

        def nm(obj, ids):
            return [mujoco.mj_id2name(model, obj, int(i)) or f"#{i}" for i in ids]

        return cls(
            model=model,
            path=path,
            ee_site=sites["ee"],
            base_site=sites["base"],
            base_body=int(model.jnt_bodyid[free[0]]),
            free_joint=int(free[0]),
            hinge_joints=hinge,
            hinge_dofs=np.array([model.jnt_dofadr[j] for j in hinge], dtype=int),
            thrusters=np.array(thr, dtype=int),
            motors=np.array(mot, dtype=int),
            keyframe=key,
            names={
                "joints": nm(mujoco.mjtObj.mjOBJ_JOINT, hinge),
                "thrusters": nm(mujoco.mjtObj.mjOBJ_ACTUATOR, thr),
                "motors": nm(mujoco.mjtObj.mjOBJ_ACTUATOR, mot),
            },
        )

    # ------------------------------------------------------------------ basics
    @property
    def nv(self) -> int:
        return int(self.model.nv)

    @property
    def nu(self) -> int:
        return int(self.model.nu)

    @property
    def n_joints(self) -> int:
        return len(self.hinge_joints)

    def make_data(self) -> mujoco.MjData:
        """A fresh MjData at the keyframe (if any), forwarded."""
        data = mujoco.MjData(self.model)
        self.reset(data)
        return data

    def reset(self, data: mujoco.MjData) -> None:
        if self.keyframe is not None:
            mujoco.mj_resetDataKeyframe(self.model, data, self.keyframe)
        else:
            mujoco.mj_resetData(self.model, data)
        mujoco.mj_forward(self.model, data)

    def ctrl_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) actuator limits; +-inf where an actuator is unlimited."""
        m = self.model
        lo = np.full(m.nu, -np.inf)
        hi = np.full(m.nu, np.inf)
        lim = m.actuator_ctrllimited.astype(bool)
        lo[lim] = m.actuator_ctrlrange[lim, 0]
        hi[lim] = m.actuator_ctrlrange[lim, 1]
        return lo, hi

    # ------------------------------------------------------------------ maps
    def actuator_map(self, data: mujoco.MjData, out: np.ndarray | None = None) -> np.ndarray:
        """B(q) (nv x nu): column k is the generalised force of a unit command on actuator k.

        Read from MuJoCo's actuator moments (sparse ``data.actuator_moment``, filled by
        ``mj_transmission`` in ``mj_fwdPosition``); assumes unit-gain force actuators
        (``gainprm[0] = 1``, no bias), as the thrusters and motors of ``mjcf/aiauv/aiauv.xml`` are.
        """
        m = self.model
        moment = np.zeros((m.nu, m.nv))
        mujoco.mju_sparse2dense(
            moment, data.actuator_moment, data.moment_rownnz, data.moment_rowadr,
            data.moment_colind,
        )
        gain = m.actuator_gainprm[:, 0]
        B = moment.T * gain[None, :]
        if out is not None:
            out[...] = B
            return out
        return B

    def base_rotation(self, data: mujoco.MjData) -> np.ndarray:
        """World-from-base rotation matrix R (3 x 3) of the base body."""
        return data.xmat[self.base_body].reshape(3, 3)

    def paper_to_qfrc(self, data: mujoco.MjData, f: np.ndarray,
                      out: np.ndarray | None = None) -> np.ndarray:
        """Map f of (3b), in the paper's coordinates, into MuJoCo's ``qfrc`` (nv).

        The paper's zeta = [v_body, omega_body, theta_dot]; MuJoCo's free joint uses
        [v_world, omega_body]. With v_world = R v_body, equal power f.zeta = qfrc.qvel gives
        qfrc = [R f_lin, f_ang, f_joints]. ``out``: write into this array (e.g.
        ``data.qfrc_applied``) instead of a new one.
        """
        f = np.asarray(f, dtype=float)
        if f.shape != (self.nv,):
            raise ValueError(
                f"disturbance has shape {f.shape}, expected ({self.nv},): base linear (3), "
                f"base angular (3), then {self.nv - 6} joints"
            )
        q = np.empty(self.nv) if out is None else out
        q[:3] = self.base_rotation(data) @ f[:3]
        q[3:] = f[3:]
        return q

    def qvel_to_paper(self, data: mujoco.MjData, qvel: np.ndarray | None = None) -> np.ndarray:
        """MuJoCo's qvel -> the paper's zeta (body-fixed base linear velocity)."""
        v = np.array(data.qvel if qvel is None else qvel, dtype=float)
        v[:3] = self.base_rotation(data).T @ v[:3]
        return v
