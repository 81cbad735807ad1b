"""Generator of snake-like AIAUV MJCF models.

`mjcf/aiauv/aiauv.xml` is the output of ``python -m vmsctl.plants.generators.aiauv`` with the
default :class:`SnakeParams`; ``tests/test_plant.py`` checks that the committed file and the
generator agree, so every number in ``mjcf/aiauv/README.md`` has exactly one source: this file.
The generator also builds longer snakes (16, 32 joints) for the performance benchmark.

Modelling choices (reasons in ``mjcf/aiauv/README.md``):

- links are solid cylinders of radius ``radius`` and length ``link_length``, in a chain along
  the link x-axis, joints alternating about the link z-axis (odd joints) and y-axis (even
  joints), Eelume-style double-joint modules;
- buoyancy acts at a centre of buoyancy (CB) per link: a welded, near-massless child body at
  the volume centroid whose ``gravcomp`` lifts rho*V*g; the centre of gravity sits ``cg_drop``
  below it, which gives roll and pitch restoring moments;
- linear (skin-friction) damping is the Stokes term of MuJoCo's ellipsoid fluid model, made
  significant by an *effective* viscosity ``viscosity``; quadratic drag and lift are MuJoCo's
  ellipsoid model at water density;
- thrusters are site-transmission force actuators, joint motors are ``<motor>`` actuators.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from vmsctl.plants.generators.xml import fmt, vec, write_xml

__all__ = ["SnakeParams", "ThrusterSpec", "snake_xml", "default_thrusters"]


@dataclass(frozen=True)
class ThrusterSpec:
    """One thruster: a site on link ``link`` at ``pos`` (link frame), pushing along ``axis``."""

    name: str
    link: int
    pos: tuple[float, float, float]
    axis: tuple[float, float, float]


def default_thrusters(n_links: int, link_length: float, radius: float) -> list[ThrusterSpec]:
    """The 7-thruster layout: 2 tail surge, 2 sway tunnels, 3 heave tunnels
    (see mjcf/aiauv/README.md).

    Heave tunnels sit on the second, the middle and the second-to-last link, so that in the
    C-shape their sites span a plane (roll, pitch and heave authority); sway tunnels on the
    second and second-to-last link give sway and yaw; the tail surge pair gives surge and yaw.
    """
    c = link_length / 2
    first, mid, last = 1, n_links // 2, n_links - 2
    off = radius + 0.02
    return [
        ThrusterSpec("thr_surge_port", 0, (0.0, off, 0.0), (1.0, 0.0, 0.0)),
        ThrusterSpec("thr_surge_stbd", 0, (0.0, -off, 0.0), (1.0, 0.0, 0.0)),
        ThrusterSpec("thr_sway_fore", last, (c, 0.0, 0.0), (0.0, 1.0, 0.0)),
        ThrusterSpec("thr_sway_aft", first, (c, 0.0, 0.0), (0.0, 1.0, 0.0)),
        ThrusterSpec("thr_heave_fore", last, (c, 0.0, 0.0), (0.0, 0.0, 1.0)),
        ThrusterSpec("thr_heave_mid", mid, (c, 0.0, 0.0), (0.0, 0.0, 1.0)),
        ThrusterSpec("thr_heave_aft", first, (c, 0.0, 0.0), (0.0, 0.0, 1.0)),
    ]


@dataclass(frozen=True)
class SnakeParams:
    """Every physical parameter of the generated snake (SI units)."""

    n_joints: int = 8
    link_length: float = 0.5  # m
    radius: float = 0.1  # m (0.2 m diameter hull)
    water_density: float = 1025.0  # kg/m^3, sea water
    viscosity: float = 7.0  # Pa s, *effective*: sets the Stokes (linear) damping, see README
    buoyancy_ratio: float = 1.01  # rho*V / m per link: 1 % positively buoyant
    cg_drop: float = 0.02  # m, centre of gravity below the centre of buoyancy
    cb_mass: float = 0.01  # kg, the near-massless CB body (part of the link mass budget)
    cb_radius: float = 0.001  # m, its fluid-model sphere (keeps MuJoCo's inertia-box model off)
    armature: float = 0.01  # kg m^2, joint motor rotor inertia reflected to the joint
    joint_range_deg: float = 90.0
    thrust_limit: float = 40.0  # N
    torque_limit: float = 10.0  # N m
    c_shape_deg: float = 30.0  # keyframe c_shape: every z-joint at this angle
    timestep: float = 0.001
    integrator: str = "RK4"
    gravity: float = 9.81
    thrusters: tuple[ThrusterSpec, ...] | None = field(default=None)

    @property
    def n_links(self) -> int:
        return self.n_joints + 1

    @property
    def link_volume(self) -> float:
        return math.pi * self.radius**2 * self.link_length

    @property
    def link_mass(self) -> float:
        """Total rigid-body mass of one link (hull + ballast + CB body)."""
        return self.water_density * self.link_volume / self.buoyancy_ratio

    @property
    def cb_gravcomp(self) -> float:
        """``gravcomp`` of the CB body so that it lifts rho*V*g."""
        return self.water_density * self.link_volume / self.cb_mass

    def thruster_list(self) -> list[ThrusterSpec]:
        if self.thrusters is not None:
            return list(self.thrusters)
        return default_thrusters(self.n_links, self.link_length, self.radius)


def snake_xml(p: SnakeParams | None = None, model_name: str = "aiauv") -> str:
    """Return the MJCF text of a snake AIAUV with parameters ``p``."""
    p = p or SnakeParams()
    if p.n_joints < 2:
        raise ValueError(f"n_joints={p.n_joints}: a snake needs at least 2 joints")
    L, r = p.link_length, p.radius
    m_hull = p.link_mass - p.cb_mass
    ixx = 0.5 * m_hull * r**2
    iyy = m_hull * (3 * r**2 + L**2) / 12.0
    thr = p.thruster_list()
    by_link: dict[int, list[ThrusterSpec]] = {}
    for t in thr:
        if not 0 <= t.link < p.n_links:
            raise ValueError(f"thruster {t.name}: link {t.link} not in 0..{p.n_links - 1}")
        by_link.setdefault(t.link, []).append(t)

    out: list[str] = []
    w = out.append
    w(f'<mujoco model="{model_name}">')
    w("  <!-- Generated by `python -m vmsctl.mjcf_gen`; edit SnakeParams, not this file. -->")
    w("  <!-- Parameters and their sources: mjcf/aiauv/README.md. -->")
    w('  <compiler angle="degree" autolimits="true"/>')
    w(
        f'  <option timestep="{fmt(p.timestep)}" integrator="{p.integrator}" '
        f'density="{fmt(p.water_density)}" viscosity="{fmt(p.viscosity)}" '
        f'gravity="0 0 {fmt(-p.gravity)}">'
    )
    w('    <flag contact="disable"/>')
    w("  </option>")
    w("")
    w("  <default>")
    w('    <default class="aiauv">')
    w('      <geom contype="0" conaffinity="0" fluidshape="ellipsoid"/>')
    w(f'      <joint type="hinge" range="-{fmt(p.joint_range_deg)} {fmt(p.joint_range_deg)}" '
      f'armature="{fmt(p.armature)}"/>')
    w('      <site size="0.02" group="4"/>')
    w('      <default class="hull">')
    w(f'        <geom type="cylinder" size="{fmt(r)} {fmt(L / 2)}" zaxis="1 0 0" '
      'rgba="0.95 0.75 0.1 1"/>')
    w("      </default>")
    w('      <default class="buoyancy">')
    w(f'        <geom type="sphere" size="{fmt(p.cb_radius)}" group="3" rgba="0 0.5 1 0.5"/>')
    w("      </default>")
    w('      <default class="zjoint">')
    w('        <joint axis="0 0 1"/>')
    w("      </default>")
    w('      <default class="yjoint">')
    w('        <joint axis="0 1 0"/>')
    w("      </default>")
    w('      <default class="thruster">')
    w(f'        <general ctrlrange="-{fmt(p.thrust_limit)} {fmt(p.thrust_limit)}"/>')
    w('        <site type="cylinder" size="0.03 0.02" rgba="0.2 0.2 0.2 1"/>')
    w("      </default>")
    w('      <default class="joint_motor">')
    w(f'        <motor ctrlrange="-{fmt(p.torque_limit)} {fmt(p.torque_limit)}"/>')
    w("      </default>")
    w("    </default>")
    w("  </default>")
    w("")
    w("  <worldbody>")

    def link_body(i: int, indent: str) -> None:
        name = f"link{i}"
        pos = "0 0 0" if i == 0 else f"{fmt(L)} 0 0"
        w(f'{indent}<body name="{name}" pos="{pos}" childclass="aiauv">')
        if i == 0:
            w(f'{indent}  <freejoint name="root"/>')
        else:
            cls = "zjoint" if i % 2 == 1 else "yjoint"
            w(f'{indent}  <joint name="joint{i}" class="{cls}"/>')
        w(f'{indent}  <inertial pos="{fmt(L / 2)} 0 {fmt(-p.cg_drop)}" mass="{fmt(m_hull)}" '
          f'diaginertia="{fmt(ixx)} {fmt(iyy)} {fmt(iyy)}"/>')
        w(f'{indent}  <geom name="hull{i}" class="hull" pos="{fmt(L / 2)} 0 0"/>')
        if i == 0:
            w(f'{indent}  <site name="base" pos="0 0 0"/>')
        for t in by_link.get(i, []):
            w(f'{indent}  <site name="{t.name}" class="thruster" pos="{vec(t.pos)}" '
              f'zaxis="{vec(t.axis)}"/>')
        w(f'{indent}  <body name="cb{i}" pos="{fmt(L / 2)} 0 0" gravcomp="{fmt(p.cb_gravcomp)}">')
        w(f'{indent}    <inertial pos="0 0 0" mass="{fmt(p.cb_mass)}" '
          'diaginertia="1e-06 1e-06 1e-06"/>')
        w(f'{indent}    <geom name="cb{i}" class="buoyancy"/>')
        w(f"{indent}  </body>")
        if i == p.n_links - 1:
            w(f'{indent}  <site name="ee" pos="{fmt(L)} 0 0"/>')
        else:
            link_body(i + 1, indent + "  ")
        w(f"{indent}</body>")

    link_body(0, "    ")
    w("  </worldbody>")
    w("")
    w("  <actuator>")
    for t in thr:
        # the site's z-axis is the thrust axis (zaxis= above), so the gear is a pure +z force
        w(f'    <general name="{t.name}" class="thruster" site="{t.name}" gear="0 0 1 0 0 0"/>')
    for j in range(1, p.n_links):
        w(f'    <motor name="motor{j}" class="joint_motor" joint="joint{j}"/>')
    w("  </actuator>")
    w("")
    w("  <keyframe>")
    qj = [p.c_shape_deg * math.pi / 180 if j % 2 == 1 else 0.0 for j in range(1, p.n_links)]
    w(f'    <key name="c_shape" qpos="0 0 0 1 0 0 0 {vec(qj)}"/>')
    w("  </keyframe>")
    w("</mujoco>")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n-joints", type=int, default=8)
    ap.add_argument("--out", default="-", help="output file (default: stdout)")
    a = ap.parse_args(argv)
    write_xml(snake_xml(SnakeParams(n_joints=a.n_joints)), a.out)


if __name__ == "__main__":
    main()
