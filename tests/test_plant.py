"""Tests of the plant: mjcf/aiauv/aiauv.xml, its generator and the Plant handle
(vmsctl/plants/plant.py).

Every test asserts a number with a stated tolerance; the documented values live in
mjcf/aiauv/README.md and are repeated here as module constants.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from vmsctl.errors import PlantError
from vmsctl.plants.generators.aiauv import SnakeParams, snake_xml
from vmsctl.plants.plant import DEFAULT_MJCF, Plant

MJCF_DIR = Path(__file__).resolve().parent.parent / "mjcf" / "aiauv"
PARAMS = SnakeParams()

# Documented in mjcf/aiauv/README.md ("Actuator map B(q)"). A regression pin: the number was copied
# from the code's own output, nothing derives it independently; what is checked independently
# is B itself (= MuJoCo's qfrc_actuator per unit command,
# test_actuator_map_equals_applied_qfrc_actuator), and the pin then guards the geometry.
COND_C_SHAPE = 15.631122  # sigma_max / sigma_min of B(q) at keyframe c_shape (pin)
RANK_C_SHAPE = 14
RANK_STRAIGHT = 13
NET_BUOYANCY_FRACTION = 0.01  # (buoyancy - weight) / weight
RANK_TOL = 1e-9  # singular values below this count as zero


@pytest.fixture(scope="module")
def plant() -> Plant:
    return Plant.load()


def fresh_model() -> mujoco.MjModel:
    """A model the test may modify (opt.density, opt.gravity) without affecting others."""
    return mujoco.MjModel.from_xml_path(str(DEFAULT_MJCF))


def roll_angle(quat: np.ndarray) -> float:
    """Roll (rad) of a (w, x, y, z) quaternion, ZYX convention."""
    w, x, y, z = quat
    return math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))


def kinetic_energy(m: mujoco.MjModel, d: mujoco.MjData) -> float:
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    return 0.5 * float(d.qvel @ M @ d.qvel)


def warnings(d: mujoco.MjData) -> dict[str, int]:
    return {
        mujoco.mjtWarning(i).name: int(d.warning[i].number)
        for i in range(len(d.warning))
        if d.warning[i].number
    }


# ---------------------------------------------------------------- model file


def test_committed_xml_matches_generator():
    assert DEFAULT_MJCF.read_text() == snake_xml(), (
        "mjcf/aiauv/aiauv.xml is stale: run "
        "`python -m vmsctl.plants.generators.aiauv --out mjcf/aiauv/aiauv.xml`"
    )


def test_model_loads_with_expected_sizes(plant: Plant):
    m = plant.model
    assert (m.nq, m.nv, m.nu) == (7 + 8, 14, 15)
    assert len(plant.thrusters) == 7 and len(plant.motors) == 8
    assert plant.n_joints == 8
    axes = [tuple(m.jnt_axis[j]) for j in plant.hinge_joints]
    assert axes == [(0.0, 0.0, 1.0), (0.0, 1.0, 0.0)] * 4  # z, y, z, y, ...
    lo, hi = plant.ctrl_limits()
    np.testing.assert_array_equal(hi[plant.thrusters], 40.0)
    np.testing.assert_array_equal(hi[plant.motors], 10.0)
    np.testing.assert_array_equal(lo, -hi)
    assert m.opt.timestep == 0.001
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4


def test_scene_loads_and_adds_only_visuals():
    scene = mujoco.MjModel.from_xml_path(str(MJCF_DIR / "scene.xml"))
    robot = mujoco.MjModel.from_xml_path(str(DEFAULT_MJCF))
    assert (scene.nq, scene.nv, scene.nu, scene.nbody) == (robot.nq, robot.nv, robot.nu,
                                                           robot.nbody)
    assert scene.ngeom == robot.ngeom  # floor-free: no extra geoms
    assert scene.nlight >= 1
    assert mujoco.mj_name2id(scene, mujoco.mjtObj.mjOBJ_KEY, "c_shape") >= 0


def test_zero_control_10s_no_warning(plant: Plant):
    m = plant.model
    d = plant.make_data()
    n = round(10.0 / m.opt.timestep)
    for _ in range(n):
        mujoco.mj_step(m, d)
    assert warnings(d) == {}
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    assert np.all(np.isfinite(d.qacc))
    # it floats up slowly (1 % positive buoyancy), it does not fly away: < 1 m in 10 s
    assert abs(d.qpos[2]) < 1.0
    assert np.linalg.norm(d.qvel) < 1.0


# ---------------------------------------------------------------- buoyancy, restoring


def test_link_mass_and_volume_match_params(plant: Plant):
    m = plant.model
    V = math.pi * 0.1**2 * 0.5
    assert PARAMS.link_volume == pytest.approx(V, rel=1e-15)
    # link body (hull) + its CB body = rho V / 1.01; XML keeps 6 significant digits
    for i in range(PARAMS.n_links):
        link = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"link{i}")
        cb = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"cb{i}")
        assert m.body_mass[link] + m.body_mass[cb] == pytest.approx(1025 * V / 1.01, rel=1e-5)
        assert m.body_mass[cb] * m.body_gravcomp[cb] == pytest.approx(1025 * V, rel=1e-5)
        assert m.body_gravcomp[link] == 0.0


def test_net_buoyancy_is_documented_one_percent(plant: Plant):
    m = plant.model
    mass = float(np.sum(m.body_mass))
    lift = float(np.sum(m.body_mass * m.body_gravcomp))
    frac = (lift - mass) / mass
    assert abs(frac) < 0.02  # roughly neutral
    # documented 1 %; the XML's 6-digit rounding moves it by ~5e-6
    assert frac == pytest.approx(NET_BUOYANCY_FRACTION, abs=1e-4)
    # and MuJoCo really applies it: at rest, level, the heave generalised force is the net lift
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    net = d.qfrc_passive - d.qfrc_bias
    assert net[2] == pytest.approx((lift - mass) * -m.opt.gravity[2], rel=1e-9)
    np.testing.assert_allclose(net[[0, 1, 3, 5]], 0.0, atol=1e-9)


def test_static_roll_restoring_moment(plant: Plant):
    """Straight snake rolled by phi: moment -sum(m_hull) g cg_drop sin(phi) about its axis."""
    m = plant.model
    d = mujoco.MjData(m)
    phi = math.radians(20)
    d.qpos[3:7] = [math.cos(phi / 2), math.sin(phi / 2), 0, 0]
    mujoco.mj_forward(m, d)
    m_hull = sum(
        m.body_mass[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"link{i}")]
        for i in range(PARAMS.n_links)
    )
    expected = -m_hull * 9.81 * PARAMS.cg_drop * math.sin(phi)
    roll_moment = (d.qfrc_passive - d.qfrc_bias)[3]
    assert roll_moment == pytest.approx(expected, rel=1e-9)
    assert expected == pytest.approx(-9.621, abs=1e-3)  # documented in mjcf/aiauv/README.md


def test_straight_vehicle_rolled_20deg_returns_to_level():
    m = fresh_model()
    d = mujoco.MjData(m)
    phi0 = math.radians(20)
    d.qpos[3:7] = [math.cos(phi0 / 2), math.sin(phi0 / 2), 0, 0]
    mujoco.mj_forward(m, d)
    rolls = {}
    for k in range(1, 3001):
        mujoco.mj_step(m, d)
        if k % 500 == 0:
            rolls[k / 1000] = roll_angle(d.qpos[3:7])
    # measured: 20 deg -> 1.2 deg at 0.5 s, 0.4 deg at 1 s, 0.01 deg at 2 s (damping ratio ~0.57)
    assert abs(rolls[0.5]) < 0.5 * phi0
    assert abs(rolls[1.0]) < 0.05 * phi0
    assert max(abs(rolls[t]) for t in (2.0, 2.5, 3.0)) < math.radians(0.1)
    assert warnings(d) == {}


def _kick(m: mujoco.MjModel, d: mujoco.MjData) -> None:
    d.qvel[:] = 0
    d.qvel[0], d.qvel[1], d.qvel[5] = 0.5, 0.2, 0.3
    d.qvel[6:] = 0.2
    mujoco.mj_forward(m, d)


def test_kinetic_energy_decays_without_gravity():
    """No gravity/buoyancy, zero thrust: fluid forces only dissipate, KE never rises."""
    m = fresh_model()
    m.opt.gravity[:] = 0
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    _kick(m, d)
    e0 = kinetic_energy(m, d)
    prev, worst_rise = e0, 0.0
    for _ in range(3000):
        mujoco.mj_step(m, d)
        e = kinetic_energy(m, d)
        worst_rise = max(worst_rise, e - prev)
        prev = e
    assert e0 > 100.0
    assert worst_rise <= 1e-9 * e0  # monotone (measured: exactly 0)
    assert prev < 1e-2 * e0  # measured: 137.5 J -> 0.0072 J after 3 s


def test_kinetic_energy_decays_to_terminal_rise_with_buoyancy():
    """With buoyancy on, KE decays to that of the slow buoyant rise (about 0.34 J)."""
    m = fresh_model()
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    _kick(m, d)
    e0 = kinetic_energy(m, d)
    for _ in range(3000):
        mujoco.mj_step(m, d)
    e3 = kinetic_energy(m, d)
    assert e3 < 1e-2 * e0
    assert e3 < 1.0
    assert 0.0 < d.qvel[2] < 0.1  # rising, at under 10 cm/s


# ---------------------------------------------------------------- linear damping (Stokes term)


def _single_link_xml(p: SnakeParams, density: float) -> str:
    return f"""<mujoco>
  <option density="{density}" viscosity="{p.viscosity}" gravity="0 0 0"/>
  <worldbody>
    <body name="link">
      <freejoint/>
      <geom type="cylinder" size="{p.radius} {p.link_length / 2}" zaxis="1 0 0" mass="16"
            fluidshape="ellipsoid" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>"""


def test_linear_damping_single_link_pure_translation():
    r_d = (PARAMS.radius + PARAMS.radius + PARAMS.link_length / 2) / 3
    assert r_d == pytest.approx(0.15, rel=1e-15)
    c_lin = 6 * math.pi * PARAMS.viscosity * r_d
    c_ang = 8 * math.pi * PARAMS.viscosity * r_d**3
    assert c_lin == pytest.approx(19.79, abs=0.005)  # documented 19.8 N s/m per link
    assert c_ang == pytest.approx(0.5938, abs=5e-5)  # documented 0.594 N m s per link
    m = mujoco.MjModel.from_xml_string(_single_link_xml(PARAMS, density=0.0))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.normal(size=4)
        d.qpos[3:7] = q / np.linalg.norm(q)
        d.qvel[:] = 0
        v = rng.normal(size=3)
        d.qvel[:3] = v
        mujoco.mj_forward(m, d)
        np.testing.assert_allclose(d.qfrc_fluid[:3], -c_lin * v, rtol=1e-9, atol=0)
        np.testing.assert_allclose(d.qfrc_fluid[3:], 0.0, atol=1e-12)
        # pure rotation: torque -8 pi mu r_D^3 omega (body frame = free joint's angular dofs)
        d.qvel[:] = 0
        w = rng.normal(size=3)
        d.qvel[3:] = w
        mujoco.mj_forward(m, d)  # the geom centre is the body origin: pure rotation
        np.testing.assert_allclose(d.qfrc_fluid[3:], -c_ang * w, rtol=1e-9, atol=0)


def test_fluid_force_is_exactly_stokes_on_full_model_without_density():
    """With density 0, qfrc_fluid = sum over geoms of J^T(-6 pi mu r_D v, -8 pi mu r_D^3 w)."""
    m = fresh_model()
    m.opt.density = 0.0
    mu = m.opt.viscosity
    d = mujoco.MjData(m)
    rng = np.random.default_rng(2)
    jp, jr, vel = np.zeros((3, m.nv)), np.zeros((3, m.nv)), np.zeros(6)
    for _ in range(3):
        mujoco.mj_resetDataKeyframe(m, d, 0)
        q = rng.normal(size=4)
        d.qpos[3:7] = q / np.linalg.norm(q)
        d.qpos[7:] += rng.uniform(-0.5, 0.5, size=8)
        d.qvel[:] = rng.normal(size=m.nv)
        mujoco.mj_forward(m, d)
        expected = np.zeros(m.nv)
        for g in range(m.ngeom):
            size = m.geom_size[g]
            if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER:
                r_d = (2 * size[0] + size[1]) / 3
            else:
                assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
                r_d = size[0]
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_GEOM, g, vel, 1)
            R = d.geom_xmat[g].reshape(3, 3)
            force = R @ (-6 * math.pi * mu * r_d * vel[3:])
            torque = R @ (-8 * math.pi * mu * r_d**3 * vel[:3])
            mujoco.mj_jac(m, d, jp, jr, d.geom_xpos[g], m.geom_bodyid[g])
            expected += jp.T @ force + jr.T @ torque
        np.testing.assert_allclose(d.qfrc_fluid, expected, rtol=0,
                                   atol=1e-9 * np.max(np.abs(expected)))


def test_fluid_force_has_no_added_mass_acceleration_term(plant: Plant):
    """Same state, different accelerations (via ctrl): qfrc_fluid is unchanged; M is rigid."""
    m = plant.model
    d = plant.make_data()
    d.qvel[:] = np.random.default_rng(3).normal(size=m.nv)
    mujoco.mj_forward(m, d)
    f0, a0 = d.qfrc_fluid.copy(), d.qacc.copy()
    d.ctrl[:] = 5.0
    mujoco.mj_forward(m, d)
    assert np.max(np.abs(d.qacc - a0)) > 1.0
    np.testing.assert_array_equal(d.qfrc_fluid, f0)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    assert M[0, 0] == pytest.approx(float(np.sum(m.body_mass)), rel=1e-12)  # no added mass


# ---------------------------------------------------------------- actuator map B(q)


def _sv(B: np.ndarray) -> np.ndarray:
    return np.linalg.svd(B, compute_uv=False)


def test_actuator_map_rank_and_condition_at_c_shape(plant: Plant):
    d = plant.make_data()
    B = plant.actuator_map(d)
    assert B.shape == (14, 15)
    s = _sv(B)
    assert int(np.sum(s > RANK_TOL)) == RANK_C_SHAPE
    assert s[0] / s[-1] == pytest.approx(COND_C_SHAPE, abs=1e-6)
    # the thrusters alone span every base wrench direction at c_shape
    assert _sv(B[:6, plant.thrusters])[-1] > 0.3


def test_actuator_map_rank_straight_lacks_roll(plant: Plant):
    m = plant.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    B = plant.actuator_map(d)
    U, s, _ = np.linalg.svd(B)
    assert int(np.sum(s > RANK_TOL)) == RANK_STRAIGHT
    assert s[-1] < 1e-12 and s[-2] > 0.4
    # the unreachable generalised-force direction is base roll (dof 3)
    assert abs(U[3, -1]) == pytest.approx(1.0, abs=1e-12)


def _random_state(plant: Plant, d: mujoco.MjData, rng: np.random.Generator) -> None:
    plant.reset(d)
    q = rng.normal(size=4)
    d.qpos[:3] = rng.normal(size=3)
    d.qpos[3:7] = q / np.linalg.norm(q)
    d.qpos[7:] = rng.uniform(-1.2, 1.2, size=plant.n_joints)
    d.qvel[:] = rng.normal(size=plant.nv)
    mujoco.mj_forward(plant.model, d)


@pytest.mark.parametrize("state", ["c_shape", "random"])
def test_thruster_columns_are_site_jacobian_times_axis(plant: Plant, state: str):
    m = plant.model
    d = plant.make_data()
    if state == "random":
        _random_state(plant, d, np.random.default_rng(4))
    B = plant.actuator_map(d)
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for k in plant.thrusters:
        site = m.actuator_trnid[k, 0]
        mujoco.mj_jacSite(m, d, jp, jr, site)
        axis = d.site_xmat[site].reshape(3, 3)[:, 2]
        np.testing.assert_allclose(B[:, k], jp.T @ axis, rtol=0, atol=1e-12)
    for k in plant.motors:
        e = np.zeros(m.nv)
        e[m.jnt_dofadr[m.actuator_trnid[k, 0]]] = 1.0
        np.testing.assert_allclose(B[:, k], e, rtol=0, atol=1e-12)


def test_actuator_map_equals_applied_qfrc_actuator(plant: Plant):
    m = plant.model
    d = plant.make_data()
    _random_state(plant, d, np.random.default_rng(5))
    B = plant.actuator_map(d)
    for k in range(m.nu):
        d.ctrl[:] = 0
        d.ctrl[k] = 1.0
        mujoco.mj_forward(m, d)
        np.testing.assert_allclose(d.qfrc_actuator, B[:, k], rtol=0, atol=1e-12)
    rng = np.random.default_rng(6)
    u = rng.uniform(-1, 1, size=m.nu) * plant.ctrl_limits()[1]
    d.ctrl[:] = u
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.qfrc_actuator, B @ u, rtol=0, atol=1e-10)


# ---------------------------------------------------------------- disturbance mapping


def test_paper_to_qfrc_base_yawed_90deg(plant: Plant):
    d = plant.make_data()
    d.qpos[3:7] = [math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)]
    mujoco.mj_forward(plant.model, d)
    f = np.zeros(plant.nv)
    f[0] = 1.0  # body-fixed surge force
    f[5] = 2.0  # body-fixed yaw moment
    f[6:] = np.arange(1, 9)
    q = plant.paper_to_qfrc(d, f)
    np.testing.assert_allclose(q[:3], [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_array_equal(q[3:], f[3:])


def test_paper_to_qfrc_preserves_power(plant: Plant):
    d = plant.make_data()
    rng = np.random.default_rng(7)
    for _ in range(20):
        _random_state(plant, d, rng)
        f = rng.normal(size=plant.nv)
        zeta = plant.qvel_to_paper(d)
        qfrc = plant.paper_to_qfrc(d, f)
        assert f @ zeta == pytest.approx(qfrc @ d.qvel, rel=1e-12, abs=1e-12)
        np.testing.assert_allclose(np.linalg.norm(qfrc[:3]), np.linalg.norm(f[:3]), rtol=1e-14)


def test_paper_to_qfrc_rejects_wrong_shape(plant: Plant):
    d = plant.make_data()
    with pytest.raises(ValueError, match=r"expected \(14,\)"):
        plant.paper_to_qfrc(d, np.ones(13))


# ---------------------------------------------------------------- missing parts

_BASE = '<freejoint name="root"/>'
_EE = '<site name="ee" pos="0.5 0 0"/>'
_ACT = """<actuator>
    <general name="thr" site="thr" gear="0 0 1 0 0 0"/>
    <motor name="m1" joint="j1"/>
  </actuator>"""


def _vms_xml(free: str = _BASE, ee: str = _EE, act: str = _ACT) -> str:
    return f"""<mujoco>
  <worldbody>
    <body name="b0">
      {free}
      <geom type="box" size="0.25 0.1 0.1" pos="0.25 0 0"/>
      <site name="base"/>
      <site name="thr" pos="0.25 0 0"/>
      <body name="b1" pos="0.5 0 0">
        <joint name="j1" type="hinge" axis="0 0 1"/>
        <geom type="box" size="0.25 0.1 0.1" pos="0.25 0 0"/>
        {ee}
      </body>
    </body>
  </worldbody>
  {act}
</mujoco>"""


def _write(tmp_path: Path, xml: str) -> Path:
    path = tmp_path / "vms.xml"
    path.write_text(xml)
    return path


def test_minimal_vms_loads(tmp_path: Path):
    p = Plant.load(_write(tmp_path, _vms_xml()), keyframe=None)
    assert (p.nv, p.nu, len(p.thrusters), len(p.motors)) == (7, 2, 1, 1)


def test_missing_free_joint(tmp_path: Path):
    with pytest.raises(PlantError, match="free joint"):
        Plant.load(_write(tmp_path, _vms_xml(free="")), keyframe=None)


def test_missing_ee_site(tmp_path: Path):
    with pytest.raises(PlantError, match=r"site 'ee'"):
        Plant.load(_write(tmp_path, _vms_xml(ee="")), keyframe=None)


def test_missing_actuators(tmp_path: Path):
    with pytest.raises(PlantError) as exc:
        Plant.load(_write(tmp_path, _vms_xml(act="")), keyframe=None)
    assert "thruster actuators" in str(exc.value)
    assert "joint motor actuators" in str(exc.value)


def test_missing_keyframe(tmp_path: Path):
    with pytest.raises(PlantError, match="keyframe 'c_shape'"):
        Plant.load(_write(tmp_path, _vms_xml()))


def test_missing_file(tmp_path: Path):
    path = tmp_path / "nowhere" / "robot.xml"
    with pytest.raises(PlantError, match="no such file") as exc:
        Plant.load(path)
    assert str(path) in str(exc.value)


def test_uncompilable_file(tmp_path: Path):
    path = _write(tmp_path, "<mujoco><worldbody><body><geom type='nope'/></body>"
                             "</worldbody></mujoco>")
    with pytest.raises(PlantError, match="cannot compile") as exc:
        Plant.load(path)
    assert str(path) in str(exc.value)
