"""Shared fixtures: the two test plants and a seeded random-state helper.

- ``aiauv``: the paper's snake AIAUV, ``mjcf/aiauv/aiauv.xml`` at keyframe ``c_shape`` (nv = 14).
- ``box_arm``: ``tests/models/box_arm.xml`` at keyframe ``home`` (nv = 9), a second
  floating-base VMS unlike the AIAUV (box vehicle, 3-hinge arm with z, y, x axes, off-centre
  COMs, a full inertia tensor, buoyancy via gravcomp), so the identities are checked on a model
  the library was not written against.
- ``vms``: parametrised over both (ids ``aiauv`` / ``box_arm``).
- ``random_state`` (fixture returning :func:`random_state`): fills an MjData with a random
  state (position, unit quaternion, joint angles inside their limits, velocities) and forwards.

Plants are session-scoped and must not be modified; a test that changes ``opt`` loads its own
copy with :func:`fresh_model`.
"""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np
import pytest

from vmsctl.plants.plant import Plant

TESTS_DIR = Path(__file__).resolve().parent
BOX_ARM_XML = TESTS_DIR / "models" / "box_arm.xml"

PLANT_NAMES = ("aiauv", "box_arm")


@pytest.fixture(scope="session", autouse=True)
def _results_dataset(tmp_path_factory):
    """The jobs tests run write their results rows (:mod:`vmsctl.jobs.results_db`) into a temporary
    dir (``VMSCTL_RESULTS_DIR``, the default of ``results.dir``), not into ``./results`` of the
    checkout nor the user's own dataset; a test of the dataset names its own ``results.dir``."""
    before = os.environ.get("VMSCTL_RESULTS_DIR")
    os.environ["VMSCTL_RESULTS_DIR"] = str(tmp_path_factory.mktemp("results"))
    yield
    if before is None:
        os.environ.pop("VMSCTL_RESULTS_DIR", None)
    else:
        os.environ["VMSCTL_RESULTS_DIR"] = before


def load_plant(name: str) -> Plant:
    if name == "aiauv":
        return Plant.load()
    if name == "box_arm":
        return Plant.load(BOX_ARM_XML, keyframe="home")
    raise ValueError(f"unknown test plant {name!r}: expected one of {PLANT_NAMES}")


def fresh_model(plant: Plant) -> mujoco.MjModel:
    """A private MjModel of ``plant`` that a test may modify (opt.density, opt.gravity)."""
    return mujoco.MjModel.from_xml_path(plant.path)


def random_state(
    plant: Plant,
    rng: np.random.Generator | int,
    data: mujoco.MjData | None = None,
    vel_scale: float = 1.0,
    limit_margin: float = 0.9,
) -> mujoco.MjData:
    """A random forwarded state of ``plant`` (seeded: pass an int or a Generator).

    Base position ~ N(0, 1) m, orientation a uniformly random unit quaternion, hinge angles
    uniform in ``limit_margin`` times their range (in (-pi, pi) for unlimited hinges), all
    velocities ~ N(0, vel_scale^2). ``data`` is reset first (keyframe), ``ctrl`` stays zero.
    """
    rng = np.random.default_rng(rng)
    m = plant.model
    if data is None:
        data = mujoco.MjData(m)
    plant.reset(data)
    data.qpos[:3] = rng.normal(size=3)
    q = rng.normal(size=4)
    data.qpos[3:7] = q / np.linalg.norm(q)
    for j in plant.hinge_joints:
        if m.jnt_limited[j]:
            lo, hi = m.jnt_range[j]
        else:
            lo, hi = -np.pi, np.pi
        data.qpos[m.jnt_qposadr[j]] = rng.uniform(limit_margin * lo, limit_margin * hi)
    data.qvel[:] = vel_scale * rng.normal(size=m.nv)
    mujoco.mj_forward(m, data)
    return data


@pytest.fixture(scope="session")
def aiauv() -> Plant:
    return load_plant("aiauv")


@pytest.fixture(scope="session")
def box_arm() -> Plant:
    return load_plant("box_arm")


@pytest.fixture(scope="session", params=PLANT_NAMES)
def vms(request) -> Plant:
    """Each test plant in turn."""
    return request.getfixturevalue(request.param)


@pytest.fixture(name="random_state")
def random_state_fixture():
    """The :func:`random_state` helper, for tests that prefer a fixture to an import."""
    return random_state


@pytest.fixture
def no_callback_left():
    """The test starts and ends without a process-global control callback (MuJoCo's, and the
    compiled callback's active context); modules use it with ``pytest.mark.usefixtures``."""
    from vmsctl.sim import compiled_callback as _callback

    assert mujoco.get_mjcb_control() is None
    yield
    left = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(None)
    assert left is None, "a control callback was left installed"
    assert _callback._SLOT[0] == 0, "the compiled callback's context was left active"
