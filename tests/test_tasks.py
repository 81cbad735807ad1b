"""Tasks (5)-(6) and the task stack (vmsctl/control/tasks.py), on both test plants.

Jacobians against central differences of the task error along the flow,

    (x~(q (+) h w) - x~(q (+) -h w)) / 2h  vs  J w,    h = 1e-6,

for the state's own velocity and 3 further random directions w, at 5 seeded random states per
plant, with the ee and base sites as task sites and random (seeded) references. Tolerance
1e-6 relative; worst measured 2.1e-8 (position 6.5e-10, orientation 4.8e-10, pose 4.7e-10,
joint 2.1e-8: the joint error is a difference of two O(1) angles, so its round-off is
~1e-16 / h relative to the joint rate, large only for small rates).

Orientation references are drawn within 120 deg of the current orientation, so the error
quaternion's scalar part stays >= cos(60 deg) = 0.5 and its sign flip (to keep eta >= 0)
cannot fall between the two evaluations.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from vmsctl.control.references import Constant, Sinusoid
from vmsctl.control.tasks import (
    JointTask,
    SiteOrientationTask,
    SitePoseTask,
    SitePositionTask,
    TaskStack,
    quat_error,
)
from vmsctl.errors import TaskStackError
from vmsctl.plants.plant import Plant
from vmsctl.sim.scenario import ScenarioSpec, build_stack

SEEDS = range(5)
FD_STEP = 1e-6
N_DIRECTIONS = 4  # qvel itself, then 3 random directions


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _site_quat(data: mujoco.MjData, site: int) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, data.site_xmat[site])
    return q


def _rotated(rng: np.random.Generator, quat: np.ndarray, max_angle: float) -> np.ndarray:
    """quat (x) a rotation by a random angle in [0, max_angle] about a random axis."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = rng.uniform(0.0, max_angle)
    dq = np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])
    out = np.empty(4)
    mujoco.mju_mulQuat(out, quat, dq)
    return out


def _tasks(plant: Plant, data: mujoco.MjData, rng: np.random.Generator) -> dict[str, list]:
    m = plant.model
    out: dict[str, list] = {"position": [], "orientation": [], "pose": [], "joint": []}
    for site in (plant.ee_site, plant.base_site):
        p_d = data.site_xpos[site] + rng.normal(size=3)
        q_d = _rotated(rng, _site_quat(data, site), math.radians(120))
        out["position"].append(SitePositionTask(site, Constant(p_d)))
        out["orientation"].append(SiteOrientationTask(site, q_d))
        out["pose"].append(SitePoseTask(site, Sinusoid(p_d, [0.2, 0.1, 0.0], 10.0), q_d))
    for j in plant.hinge_joints:
        out["joint"].append(JointTask(m, int(j), float(rng.uniform(-1, 1))))
    return out


def _error_at(task, model, data, w, h, t):
    s = mujoco.MjData(model)
    s.qpos[:] = data.qpos
    mujoco.mj_integratePos(model, s.qpos, w, h)
    mujoco.mj_kinematics(model, s)
    return task.error(model, s, t)


@pytest.mark.parametrize("kind", ["position", "orientation", "pose", "joint"])
@pytest.mark.parametrize("seed", SEEDS)
def test_jacobian_matches_finite_differences(vms: Plant, random_state, kind, seed):
    rng = np.random.default_rng(300 + seed)
    d = random_state(vms, rng)
    m = vms.model
    t = 1.3  # time is held fixed: the Jacobian maps qvel to d/dt of x (not of x_d)
    for task in _tasks(vms, d, rng)[kind]:
        J = task.jacobian(m, d)
        assert J.shape == (task.dim, m.nv)
        if kind == "orientation" or kind == "pose":
            qe = quat_error(task.quat_d if kind == "orientation" else task.ori.quat_d,
                            _site_quat(d, task.site if kind == "orientation" else task.pos.site))
            assert qe[0] >= 0.5  # away from the sign flip (see module docstring)
        for k in range(N_DIRECTIONS):
            w = d.qvel.copy() if k == 0 else rng.normal(size=m.nv)
            fd = (_error_at(task, m, d, w, FD_STEP, t) - _error_at(task, m, d, w, -FD_STEP, t))
            fd /= 2 * FD_STEP
            assert np.linalg.norm(J @ w) > 1e-3
            assert rel(fd, J @ w) < 1e-6, (task.name, k)


def test_pose_task_is_position_then_orientation(vms: Plant, random_state):
    rng = np.random.default_rng(7)
    d = random_state(vms, rng)
    m = vms.model
    q_d = _rotated(rng, _site_quat(d, vms.ee_site), 1.0)
    ref = Sinusoid(d.site_xpos[vms.ee_site], [0.2, 0.0, 0.0], 10.0)
    pose = SitePoseTask(vms.ee_site, ref, q_d)
    pos, ori = SitePositionTask(vms.ee_site, ref), SiteOrientationTask(vms.ee_site, q_d)
    np.testing.assert_array_equal(pose.error(m, d, 2.0)[:3], pos.error(m, d, 2.0))
    np.testing.assert_array_equal(pose.error(m, d, 2.0)[3:], ori.error(m, d, 2.0))
    np.testing.assert_allclose(pose.jacobian(m, d), np.vstack([pos.jacobian(m, d),
                                                               ori.jacobian(m, d)]),
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(pose.desired_velocity(2.0)[:3], ref.velocity(2.0), rtol=1e-15)
    np.testing.assert_array_equal(pose.desired_velocity(2.0)[3:], 0.0)


def test_joint_task_jacobian_is_unit_row(vms: Plant):
    m = vms.model
    d = vms.make_data()
    for j in vms.hinge_joints:
        task = JointTask(m, int(j), 0.25)
        J = task.jacobian(m, d)
        e = np.zeros((1, m.nv))
        e[0, m.jnt_dofadr[j]] = 1.0
        np.testing.assert_array_equal(J, e)
        assert task.error(m, d, 0.0)[0] == pytest.approx(d.qpos[m.jnt_qposadr[j]] - 0.25,
                                                          abs=1e-15)
        assert task.name == mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(j))


# ---------------------------------------------------------------- quaternion error


def test_quat_error_of_identical_orientations_is_zero():
    rng = np.random.default_rng(11)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        np.testing.assert_allclose(quat_error(q, q), [1, 0, 0, 0], rtol=0, atol=1e-15)
        # q and -q are the same orientation: the sign convention keeps eta >= 0
        np.testing.assert_allclose(quat_error(q, -q), [1, 0, 0, 0], rtol=0, atol=1e-15)


def test_orientation_task_error_zero_at_its_reference(vms: Plant, random_state):
    d = random_state(vms, 12)
    m = vms.model
    for site in (vms.ee_site, vms.base_site):
        task = SiteOrientationTask(site, _site_quat(d, site))
        np.testing.assert_allclose(task.error(m, d, 0.0), 0.0, rtol=0, atol=1e-15)
        # and at zero error the Jacobian is 1/2 R_d^T J_rot (eta = 1, epsilon = 0)
        jr = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, None, jr, site)
        np.testing.assert_allclose(task.jacobian(m, d), 0.5 * task.Rd.T @ jr, rtol=0,
                                   atol=1e-14)


def test_quat_error_known_rotation():
    """q_d = identity, q = 90 deg about z: q_e = (cos 45, 0, 0, sin 45)."""
    q = np.array([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])
    np.testing.assert_allclose(quat_error(np.array([1.0, 0, 0, 0]), q), q, rtol=0, atol=1e-16)
    np.testing.assert_allclose(quat_error(q, np.array([1.0, 0, 0, 0])), q * [1, 0, 0, -1],
                               rtol=0, atol=1e-16)


# ---------------------------------------------------------------- the stack


def test_stack_rejects_m_less_than_d(aiauv: Plant):
    d = aiauv.make_data()
    ee = SitePoseTask(aiauv.ee_site, Constant(d.site_xpos[aiauv.ee_site]),
                      _site_quat(d, aiauv.ee_site))
    with pytest.raises(TaskStackError, match=r"m=6 < d=14.*Assumption 4"):
        TaskStack([ee], aiauv.nv)
    stack = TaskStack([ee], aiauv.nv, allow_underdetermined=True)
    assert stack.m == 6 and stack.dims == [6]
    with pytest.raises(TaskStackError, match="empty"):
        TaskStack([], aiauv.nv)


def test_scenario_stack_underdetermined_flag(aiauv: Plant):
    d = aiauv.make_data()
    spec = ScenarioSpec(tasks=["ee_pose", "base_pose"])
    with pytest.raises(TaskStackError, match="m=12 < d=14"):
        build_stack(aiauv, d, spec)
    spec.allow_underdetermined = True
    assert build_stack(aiauv, d, spec).m == 12


def test_stack_evaluate_stacks_in_priority_order(vms: Plant, random_state):
    d = random_state(vms, 13)
    m = vms.model
    stack = build_stack(vms, vms.make_data(), ScenarioSpec())
    assert stack.dims == [6, 6] + [1] * vms.n_joints
    assert stack.m >= m.nv
    ev = stack.evaluate(m, d, 0.4)
    o = 0
    for task in stack.tasks:
        sl = slice(o, o + task.dim)
        np.testing.assert_array_equal(ev.J[sl], task.jacobian(m, d))
        np.testing.assert_array_equal(ev.error[sl], task.error(m, d, 0.4))
        np.testing.assert_array_equal(ev.xd_dot[sl], task.desired_velocity(0.4))
        o += task.dim
    assert o == stack.m
    # the scenario starts at its own references less the 10 cm offset
    ev0 = stack.evaluate(m, vms.make_data(), 0.0)
    np.testing.assert_allclose(ev0.error[:3], [0.1, 0.1, 0.1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ev0.error[3:6], 0.0, atol=1e-15)
    np.testing.assert_allclose(ev0.error[6:9], [0.1, 0.1, 0.1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ev0.error[12:], 0.0, atol=1e-15)
