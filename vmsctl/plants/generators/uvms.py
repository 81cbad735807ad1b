"""Generator of the UVMS plant: a BlueROV2 Heavy carrying a Reach Alpha 5 arm (10 DoF).

`mjcf/uvms/uvms.xml` is the output of ``python -m vmsctl.plants.generators.uvms`` with the default
:class:`UVMSParams`; ``tests/test_plants.py`` checks that the committed file and the generator
agree and that the model's numbers match the published ones (von Benzon et al. 2022, "An
open-source benchmark simulator: control of a BlueROV2 underwater robot", J. Mar. Sci. Eng.
10(12):1898, Table A1, Heavy configuration; Blue Robotics' T200 documentation; Kolano et al.
2022, arXiv 2209.13577, and public descriptions of the Reach Alpha 5).
Every number and its source: ``mjcf/uvms/README.md``.

Conventions: the sources use Fossen's body frame (x forward, y starboard, z down); MuJoCo's
world here is z-up, so every source vector (x, y, z) becomes (x, -y, -z) (a rotation by pi
about x: diagonal inertias, per-axis damping and added-mass coefficients are unchanged).

Modelling choices (reasons in the README):

- vehicle: one body with the published rigid mass and inertia plus the rotational added
  inertia (Kp', Mq', Nr') added to its inertia tensor; the isotropic part of the translational
  added mass (min(Xu', Yv', Zw')) as a welded child body at the CG whose ``gravcomp=1`` cancels
  its weight (it adds inertia, not weight); buoyancy at the centre of buoyancy (CB) as the
  AIAUV's: a welded near-massless child body whose ``gravcomp`` lifts rho V g;
- hydrodynamics: MuJoCo's ellipsoid fluid model on one invisible fluid ellipsoid per vehicle,
  its semi-axes and ``fluidcoef`` fitted (:func:`fit_fluid`) to the six published quadratic
  coefficients, its Stokes term (effective viscosity) to the six linear ones; the per-axis fit
  error is reported by :func:`axis_damping` (README table);
- arm: 4 revolute joints E, D, C, B (the jaw A left out: its mass is part of the wrist link),
  links as cylinders of the arm's 40 mm diameter with their own fluid ellipsoids (the arm's
  coefficients are unpublished: MuJoCo's defaults on its geometry), buoyancy at each link's
  centre of mass (``gravcomp`` = rho V / m; no CB offset is known);
- thrusters: the 8 T200 of the Heavy configuration (von Benzon et al. 2022's layout), each a
  site-transmission force actuator with the asymmetric range [-40.2, 50.0] N (16 V).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from vmsctl.plants.generators.xml import fmt, vec, write_xml

__all__ = ["UVMSParams", "ArmLink", "uvms_xml", "fit_fluid", "axis_damping", "THRUSTERS"]


def ned(v) -> tuple[float, float, float]:
    """A vector of the sources' NED body frame in this model's z-up body frame."""
    x, y, z = v
    return (float(x), -float(y), -float(z))


# von Benzon et al. 2022 (their simulator, Heavy): positions in NED; horizontal thrusters at
# +-45 deg in the x-y plane, vertical ones along z. The horizontal axes below follow the
# BlueROV2 vectored frame (front pair toe-in, rear pair toe-out; Blue Robotics' frame figure),
# sign pattern chosen so surge, sway and yaw all have authority (B has full rank 6, tested).
_S = math.sqrt(0.5)
THRUSTERS: tuple[tuple[str, tuple, tuple], ...] = (
    # name, NED position (m), NED thrust axis of positive command
    ("thr_h_fr", (0.156, 0.111, 0.085), (_S, -_S, 0.0)),
    ("thr_h_fl", (0.156, -0.111, 0.085), (_S, _S, 0.0)),
    ("thr_h_rr", (-0.156, 0.111, 0.085), (_S, _S, 0.0)),
    ("thr_h_rl", (-0.156, -0.111, 0.085), (_S, -_S, 0.0)),
    ("thr_v_fr", (0.12, 0.218, 0.0), (0.0, 0.0, -1.0)),
    ("thr_v_fl", (0.12, -0.218, 0.0), (0.0, 0.0, -1.0)),
    ("thr_v_rr", (-0.12, 0.218, 0.0), (0.0, 0.0, -1.0)),
    ("thr_v_rl", (-0.12, -0.218, 0.0), (0.0, 0.0, -1.0)),
)


@dataclass(frozen=True)
class ArmLink:
    """One moving link of the arm: the joint at the link's start, the link along its x-axis."""

    name: str
    joint: str
    axis: tuple[float, float, float]  # joint axis in the link frame
    joint_range: tuple[float, float]  # rad (published)
    ref: float  # rad: the joint value at which the link has the pose written in the XML
    length: float  # m, from this joint to the next joint (or to the tool point)
    mass: float  # kg
    inertia: tuple[float, float, float]  # principal, kg m^2 (published), about x, y, z
    volume: float  # m^3 (published, for buoyancy)
    torque_limit: float  # N m


@dataclass(frozen=True)
class UVMSParams:
    """Every physical parameter of the generated UVMS (SI units, z-up body frame)."""

    # --- water and gravity (von Benzon 2022: fresh water, g 9.82)
    water_density: float = 1000.0
    gravity: float = 9.82
    # --- vehicle (von Benzon 2022, Table A1, Heavy)
    vehicle_mass: float = 13.5  # kg, rigid body
    vehicle_volume: float = 0.0134  # m^3 displaced
    vehicle_inertia: tuple[float, float, float] = (0.26, 0.23, 0.37)  # Ix, Iy, Iz kg m^2
    cb_above_cg: float = 0.01  # m
    added_mass: tuple[float, float, float] = (6.36, 7.12, 18.68)  # Xu', Yv', Zw' kg
    added_inertia: tuple[float, float, float] = (0.189, 0.135, 0.222)  # Kp', Mq', Nr'
    linear_damping: tuple[float, ...] = (13.7, 0.0, 33.0, 0.0, 0.8, 0.0)  # Xu..Nr
    quadratic_damping: tuple[float, ...] = (141.0, 217.0, 190.0, 1.19, 0.47, 1.5)
    # --- the fitted fluid ellipsoid (fit_fluid(); README "Hydrodynamics")
    fluid_semiaxes: tuple[float, float, float] = (0.024796, 0.089061, 0.23746)  # m
    fluidcoef: tuple[float, ...] = (2.1517, 3.1924, 0.987977, 0.0, 0.0)
    viscosity: float = 6.93364  # Pa s, effective (Stokes term = the linear damping)
    # --- the frame's look (visual only, no fluid, no mass): BlueROV2 Heavy 457 x 575 x 254 mm
    frame_half: tuple[float, float, float] = (0.2285, 0.2875, 0.127)
    # --- thrusters (Blue Robotics T200 at 16 V: 5.1 kgf forward, 4.1 kgf reverse)
    thrust_forward: float = 50.0  # N
    thrust_reverse: float = 40.2  # N
    # --- arm (Reach Alpha 5; Kolano et al. 2022 hardware mount, NED (0.255, -0.110, 0.005))
    arm_mount: tuple[float, float, float] = (0.255, 0.110, -0.005)  # z-up
    arm_radius: float = 0.02  # m, 40 mm diameter
    arm_base_length: float = 0.1614  # m, mount to joint E (public description)
    arm_base_mass: float = 0.341
    arm_base_inertia: tuple[float, float, float] = (8.4e-5, 9.99e-4, 1.00e-3)
    arm_base_volume: float = 0.202e-3
    armature: float = 0.005  # kg m^2, reflected rotor inertia (choice, README)
    links: tuple[ArmLink, ...] = field(default_factory=lambda: (
        ArmLink("shoulder", "E", (1.0, 0.0, 0.0), (0.0, 6.10), 3.05, 0.033, 0.194,
                (1.39e-4, 1.58e-4, 6.2e-5), 0.018e-3, 10.0),
        ArmLink("upper_arm", "D", (0.0, 1.0, 0.0), (-3.49, 3.49), 0.0, 0.15, 0.429,
                (8.7e-5, 8.68e-4, 8.91e-4), 0.203e-3, 10.0),
        ArmLink("elbow", "C", (0.0, -1.0, 0.0), (0.0, 3.22), 0.0, 0.033, 0.115,
                (4.2e-5, 2.8e-5, 4.5e-5), 0.025e-3, 10.0),
        ArmLink("wrist", "B", (1.0, 0.0, 0.0), (0.0, 3.22), 1.61, 0.19, 0.333,
                (5.08e-4, 5.36e-4, 7.6e-5), 0.115e-3, 0.6),
    ))
    # keyframe `work`: E, D, C, B (rad); the arm reaches forward and down, elbow bent
    work_pose: tuple[float, float, float, float] = (3.05, 0.7, 1.2, 1.61)
    cb_mass: float = 0.01  # kg, near-massless CB body (part of the vehicle's mass budget)
    aux_radius: float = 0.001  # m, fluid sphere of the auxiliary bodies (no inertia-box model)
    timestep: float = 0.001
    integrator: str = "RK4"

    @property
    def isotropic_added_mass(self) -> float:
        return min(self.added_mass)

    def arm_mass(self) -> float:
        return self.arm_base_mass + sum(lk.mass for lk in self.links)

    def arm_volume(self) -> float:
        return self.arm_base_volume + sum(lk.volume for lk in self.links)


def uvms_xml(p: UVMSParams | None = None, arm: bool = True, model_name: str = "uvms") -> str:
    """The MJCF text of the UVMS (``arm=False``: the vehicle alone, used by the fluid fit)."""
    p = p or UVMSParams()
    out: list[str] = []
    w = out.append
    Ix, Iy, Iz = (a + b for a, b in zip(p.vehicle_inertia, p.added_inertia, strict=True))
    m_hull = p.vehicle_mass - p.cb_mass
    cb_gc = p.water_density * p.vehicle_volume / p.cb_mass
    w(f'<mujoco model="{model_name}">')
    w("  <!-- Generated by `python -m vmsctl.uvms_gen`; edit UVMSParams, not this file. -->")
    w("  <!-- Parameters and their sources: mjcf/uvms/README.md. -->")
    w('  <compiler angle="radian" autolimits="true"/>')
    w(f'  <option timestep="{fmt(p.timestep)}" integrator="{p.integrator}" '
      f'density="{fmt(p.water_density)}" viscosity="{fmt(p.viscosity)}" '
      f'gravity="0 0 {fmt(-p.gravity)}">')
    w('    <flag contact="disable"/>')
    w("  </option>")
    w("")
    w("  <default>")
    w('    <default class="uvms">')
    w('      <geom contype="0" conaffinity="0" fluidshape="ellipsoid"/>')
    w(f'      <joint type="hinge" armature="{fmt(p.armature)}"/>')
    w('      <site size="0.01" group="4"/>')
    w('      <default class="frame">')
    w('        <geom type="box" fluidshape="none" group="1" rgba="0.2 0.3 0.8 0.4"/>')
    w("      </default>")
    w('      <default class="fluid">')
    w(f'        <geom type="ellipsoid" group="3" rgba="0 0.6 1 0.2" '
      f'fluidcoef="{vec(p.fluidcoef)}"/>')
    w("      </default>")
    w('      <default class="aux">')
    w(f'        <geom type="sphere" size="{fmt(p.aux_radius)}" group="3" rgba="0 0.5 1 0.5"/>')
    w("      </default>")
    w('      <default class="link">')
    w('        <geom type="cylinder" zaxis="1 0 0" rgba="0.15 0.15 0.15 1"/>')
    w("      </default>")
    w('      <default class="thruster">')
    w(f'        <general ctrlrange="{fmt(-p.thrust_reverse)} {fmt(p.thrust_forward)}"/>')
    w('        <site type="cylinder" size="0.045 0.02" rgba="0.1 0.1 0.1 1" group="1"/>')
    w("      </default>")
    w("    </default>")
    w("  </default>")
    w("")
    w("  <worldbody>")
    w('    <body name="vehicle" childclass="uvms">')
    w('      <freejoint name="root"/>')
    w(f'      <inertial pos="0 0 0" mass="{fmt(m_hull)}" diaginertia="{fmt(Ix)} {fmt(Iy)} '
      f'{fmt(Iz)}"/>')
    w(f'      <geom name="frame" class="frame" size="{vec(p.frame_half)}"/>')
    w(f'      <geom name="vehicle_fluid" class="fluid" size="{vec(p.fluid_semiaxes)}"/>')
    w('      <site name="base" pos="0 0 0"/>')
    for name, pos, axis in THRUSTERS:
        w(f'      <site name="{name}" class="thruster" pos="{vec(ned(pos))}" '
          f'zaxis="{vec(ned(axis))}"/>')
    w(f'      <body name="vehicle_cb" pos="0 0 {fmt(p.cb_above_cg)}" gravcomp="{fmt(cb_gc)}">')
    w(f'        <inertial pos="0 0 0" mass="{fmt(p.cb_mass)}" diaginertia="1e-06 1e-06 1e-06"/>')
    w('        <geom name="vehicle_cb" class="aux"/>')
    w("      </body>")
    ma = p.isotropic_added_mass
    w('      <body name="added_mass" pos="0 0 0" gravcomp="1">')
    w(f'        <inertial pos="0 0 0" mass="{fmt(ma)}" diaginertia="1e-06 1e-06 1e-06"/>')
    w('        <geom name="added_mass" class="aux"/>')
    w("      </body>")
    if arm:
        _arm(p, w)
    w("    </body>")
    w("  </worldbody>")
    w("")
    w("  <actuator>")
    for name, _, _ in THRUSTERS:
        w(f'    <general name="{name}" class="thruster" site="{name}" gear="0 0 1 0 0 0"/>')
    if arm:
        for lk in p.links:
            w(f'    <motor name="motor_{lk.joint}" joint="{lk.joint}" '
              f'ctrlrange="{fmt(-lk.torque_limit)} {fmt(lk.torque_limit)}"/>')
    w("  </actuator>")
    if arm:
        w("")
        w("  <keyframe>")
        w(f'    <key name="work" qpos="0 0 0 1 0 0 0 {vec(p.work_pose)}"/>')
        w("  </keyframe>")
    w("</mujoco>")
    return "\n".join(out) + "\n"


def _arm(p: UVMSParams, w) -> None:
    r = p.arm_radius
    rho = p.water_density
    L0 = p.arm_base_length
    w(f'      <body name="arm_base" pos="{vec(p.arm_mount)}" '
      f'gravcomp="{fmt(rho * p.arm_base_volume / p.arm_base_mass)}">')
    w(f'        <inertial pos="{fmt(L0 / 2)} 0 0" mass="{fmt(p.arm_base_mass)}" '
      f'diaginertia="{vec(p.arm_base_inertia)}"/>')
    w(f'        <geom name="arm_base" class="link" size="{fmt(r)} {fmt(L0 / 2)}" '
      f'pos="{fmt(L0 / 2)} 0 0"/>')
    indent = "        "
    pos = L0
    for i, lk in enumerate(p.links):
        gc = rho * lk.volume / lk.mass
        w(f'{indent}<body name="{lk.name}" pos="{fmt(pos)} 0 0" gravcomp="{fmt(gc)}">')
        lo, hi = lk.joint_range
        w(f'{indent}  <joint name="{lk.joint}" axis="{vec(lk.axis)}" range="{fmt(lo)} {fmt(hi)}" '
          f'ref="{fmt(lk.ref)}"/>')
        w(f'{indent}  <inertial pos="{fmt(lk.length / 2)} 0 0" mass="{fmt(lk.mass)}" '
          f'diaginertia="{vec(lk.inertia)}"/>')
        w(f'{indent}  <geom name="{lk.name}" class="link" size="{fmt(r)} {fmt(lk.length / 2)}" '
          f'pos="{fmt(lk.length / 2)} 0 0"/>')
        if i == len(p.links) - 1:
            w(f'{indent}  <site name="ee" pos="{fmt(lk.length)} 0 0"/>')
        indent += "  "
        pos = lk.length
    for _ in p.links:
        indent = indent[:-2]
        w(f"{indent}</body>")
    w("      </body>")


# ---------------------------------------------------------------------------- fluid fit
def axis_damping(xml: str, speeds: tuple[float, float] = (0.2, 1.0)) -> tuple[list, list]:
    """Per-axis linear and quadratic damping of the vehicle in ``xml`` as MuJoCo applies it.

    The vehicle is put at rest-pose, level, and given a pure body-axis velocity e_i * v at two
    speeds; the fluid force along that axis, -(L_i v + Q_i v |v|), gives L_i and Q_i (surge,
    sway, heave in N s/m and N s^2/m^2; roll, pitch, yaw in N m s and N m s^2).
    """
    import mujoco
    import numpy as np

    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    L, Q = [], []
    v1, v2 = speeds
    for i in range(6):
        f = []
        for v in (v1, v2):
            mujoco.mj_resetData(m, d)
            d.qvel[:] = 0.0
            d.qvel[i] = v
            mujoco.mj_forward(m, d)
            f.append(-float(d.qfrc_fluid[i]))
        # f = L v + Q v^2 at the two speeds
        A = np.array([[v1, v1 * v1], [v2, v2 * v2]])
        lq = np.linalg.solve(A, np.array(f))
        L.append(float(lq[0]))
        Q.append(float(lq[1]))
    return L, Q


def _drag_basis(p: UVMSParams, semiaxes) -> list[list[float]]:
    """Per-axis quadratic coefficients of unit blunt, slender and angular drag (6 x 3)."""
    cols = []
    for coef in ((1.0, 0.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0, 0.0)):
        q = replace(p, fluid_semiaxes=tuple(float(v) for v in semiaxes), fluidcoef=coef,
                    viscosity=0.0)
        cols.append(axis_damping(uvms_xml(q, arm=False))[1])
    return [list(r) for r in zip(*cols, strict=True)]


#: deterministic starting semi-axes of the fit (m): the frame's half sizes, a few blunt shapes,
#: and the plate-like shape where the best fit was found
FIT_STARTS = ((0.2285, 0.2875, 0.127), (0.3, 0.2, 0.25), (0.25, 0.25, 0.25),
              (0.025, 0.09, 0.24))


def fit_fluid(p: UVMSParams | None = None) -> UVMSParams:
    """Fit the fluid ellipsoid to the published damping (README "Hydrodynamics").

    Quadratic: MuJoCo's per-axis quadratic coefficients are linear in (blunt, slender,
    angular) drag for fixed semi-axes, so the coefficients come from a non-negative least
    squares on the relative errors of the six published values, and the semi-axes from a
    Nelder-Mead search over the least-squares residual (starts: :data:`FIT_STARTS`). Lift
    (Kutta, Magnus) is 0: the published model has none. Linear: the Stokes term is isotropic
    (6 pi mu r_D v, 8 pi mu r_D^3 w), so one viscosity is fitted to the three translational
    coefficients (least squares); the rotational ones follow and are off (README table).
    """
    import numpy as np
    from scipy.optimize import minimize, nnls

    p = p or UVMSParams()
    Qt = np.array(p.quadratic_damping)
    Lt = np.array(p.linear_damping)

    def inner(x):
        A = np.array(_drag_basis(p, x)) / Qt[:, None]
        return nnls(A, np.ones(6))

    def objective(x):
        if np.any(x < 0.02) or np.any(x > 1.0):
            return 1e3
        return inner(x)[1]

    best = None
    for x0 in FIT_STARTS:
        s = minimize(objective, x0, method="Nelder-Mead",
                     options={"xatol": 1e-6, "fatol": 1e-10, "maxiter": 800})
        if best is None or s.fun < best.fun:
            best = s
    axes = tuple(float(f"{v:.6g}") for v in best.x)
    c = inner(np.array(axes))[0]
    q = replace(p, fluid_semiaxes=axes,
                fluidcoef=(*(float(f"{v:.6g}") for v in c), 0.0, 0.0), viscosity=1.0)
    L1 = np.array(axis_damping(uvms_xml(q, arm=False))[0][:3])  # per unit viscosity
    mu = float(L1 @ Lt[:3] / (L1 @ L1))
    return replace(q, viscosity=float(f"{mu:.6g}"))


def main(argv: list[str] | None = None) -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="-", help="output file (default: stdout)")
    ap.add_argument("--fit", action="store_true",
                    help="print the fluid fit's parameters and per-axis errors instead")
    a = ap.parse_args(argv)
    if a.fit:
        q = fit_fluid()
        print(f"fluid_semiaxes={tuple(round(v, 6) for v in q.fluid_semiaxes)}")
        print(f"fluidcoef={tuple(round(v, 6) for v in q.fluidcoef)}")
        print(f"viscosity={q.viscosity:.6g}")
        L, Q = axis_damping(uvms_xml(q, arm=False))
        for k, ax in enumerate(("surge", "sway", "heave", "roll", "pitch", "yaw")):
            print(f"{ax}: linear {L[k]:.4g} (published {q.linear_damping[k]}), "
                  f"quadratic {Q[k]:.4g} (published {q.quadratic_damping[k]})")
        return
    write_xml(uvms_xml(), a.out)


if __name__ == "__main__":
    main()
