"""The controller's known model is complete (issue 26, item 1; docs/known-model.md).

- The known passive term (-D zeta, the joint springs in g, buoyancy) equals MuJoCo's
  ``qfrc_passive`` at random states of tests/models/damped_arm.xml (joint damping on every
  dof, joint springs about springref, no fluid), on the numpy reference and the compiled path,
  also with a spring on the free joint, and for ball and slide springs.
- On that plant, every model-based law with ``model_error=none disturbance=none`` converges:
  ee position error below 1e-4 m over the steady-state window.
- What is not modelled is listed (``metrics["unmodelled"]``) and warned about when it acts.
- ``model_error=random`` perturbs the joint terms, and only where the plant has them.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import TESTS_DIR, random_state
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

import benchmarks  # noqa: F401  (registers the config schemas)
from vmsctl import kernels as K
from vmsctl.control.controller import Gains, HierarchicalController
from vmsctl.control.laws import make_law
from vmsctl.plants.dynamics import JointSprings, ModelView, restoring_vector
from vmsctl.plants.known_model import UnmodelledMonitor, unmodelled_terms
from vmsctl.plants.plant import Plant
from vmsctl.sim.experiment import PROJECT_ROOT, Experiment
from vmsctl.sim.scenario import ScenarioSpec, build_stack

pytestmark = pytest.mark.usefixtures("no_callback_left")

DAMPED_ARM = TESTS_DIR / "models" / "damped_arm.xml"
MODEL_LAWS = ("standard", "hydrodynamic", "smc", "csma", "osc", "osc_successive")


def damped_arm(free_spring: bool = False) -> Plant:
    """The test plant; ``free_spring``: also a spring on the free joint (7 N/m and N m/rad)
    about a base pose away from the keyframe's."""
    m = mujoco.MjModel.from_xml_path(str(DAMPED_ARM))
    if free_spring:
        m.jnt_stiffness[0] = 7.0
        q = np.array([0.3, -0.2, 0.1, 0.9, 0.1, -0.3, 0.2])
        q[3:] /= np.linalg.norm(q[3:])
        m.qpos_spring[:7] = q
    return Plant.from_model(m, str(DAMPED_ARM), keyframe="home")


def weight_only(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    """-(sum_b m_b Jp_b^T g): MuJoCo's qfrc_bias at zero velocity (no buoyancy in it)."""
    d0 = mujoco.MjData(m)
    d0.qpos[:] = d.qpos
    mujoco.mj_forward(m, d0)
    return d0.qfrc_bias.copy()


def known_passive(D, g, m, d) -> np.ndarray:
    """The passive force the known model implies: -D zeta - (g - weight), i.e. the dampers,
    the springs and the buoyancy (``gravcomp``) on the right-hand side."""
    return -(D @ d.qvel) - g + weight_only(m, d)


def compiled_terms(plant: Plant, d: mujoco.MjData):
    """(D, g) of the fused kernel (the controller's compiled path) at the state in ``d``."""
    stack = build_stack(plant, plant.make_data(), ScenarioSpec())
    ctl = HierarchicalController(plant, stack, make_law("csma"), Gains(), backend="numba")
    fp = ctl._fast_path()
    assert fp is not None
    out, _, _ = fp.run(d, 0.0)
    nv = plant.model.nv
    return fp.view(out, "D", (nv, nv)).copy(), fp.view(out, "g").copy()


# ----------------------------------------------------------------------------- the terms
@pytest.mark.parametrize("free_spring", [False, True])
@pytest.mark.parametrize("seed", range(3))
def test_known_passive_equals_qfrc_passive(free_spring, seed):
    plant = damped_arm(free_spring)
    m = plant.model
    d = random_state(plant, seed)
    assert np.abs(d.qfrc_spring).max() > 1.0 and np.abs(d.qfrc_damper).max() > 1.0
    scale = np.abs(d.qfrc_passive).max()
    t = ModelView(m).terms(d)
    np.testing.assert_allclose(known_passive(t.D, t.g, m, d), d.qfrc_passive, rtol=0,
                               atol=1e-12 * scale)
    np.testing.assert_allclose(t.D, np.diag(m.dof_damping), rtol=0, atol=0)  # no fluid
    D, g = compiled_terms(plant, d)
    np.testing.assert_allclose(known_passive(D, g, m, d), d.qfrc_passive, rtol=0,
                               atol=1e-12 * scale)
    np.testing.assert_allclose(g, restoring_vector(m, d), rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("law", ["hydrodynamic", "osc"])
def test_compiled_and_numpy_controllers_agree_on_the_damped_arm(law):
    """The commands of the two backends at a random state of the damped arm (D's joint part
    in Delta = Jbar^+T D Jbar^+ or OSC's D zeta, the springs in g): equal to 1e-10."""
    from vmsctl.control.laws.baselines.controller import controller_class_for

    plant = damped_arm()
    stack = build_stack(plant, plant.make_data(), ScenarioSpec())
    taus = []
    for backend in ("numba", "numpy"):
        lw = make_law(law)
        ctl = controller_class_for(lw)(plant, stack, lw, Gains(kp=3.0, kd=20.0),
                                       backend=backend)
        d = random_state(plant, 7, vel_scale=0.3)
        taus.append(np.array(ctl.evaluate(d, 0.4).tau))
    assert np.abs(taus[0] - taus[1]).max() <= 1e-10 * np.abs(taus[1]).max()


BALL_SLIDE = """
<mujoco>
  <worldbody>
    <body>
      <joint name="ball" type="ball" stiffness="3" damping="0.5"/>
      <geom size="0.1" mass="1"/>
      <body pos="0.3 0 0">
        <joint name="slide" type="slide" axis="0 1 0" stiffness="5" springref="0.2"
               damping="0.7"/>
        <geom size="0.05" mass="0.5"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.mark.parametrize("seed", range(4))
def test_ball_and_slide_springs_numpy_and_kernel(seed):
    """JointSprings and kernels.joint_passive against qfrc_spring / qfrc_damper on ball and
    slide joints (which no plant carries: the library's terms are MuJoCo's for every type),
    rotations up to 2 pi from the spring pose (the angle-wrap branch of mju_subQuat)."""
    m = mujoco.MjModel.from_xml_string(BALL_SLIDE)
    rng = np.random.default_rng(seed)
    q = rng.normal(size=4)
    m.qpos_spring[:4] = q / np.linalg.norm(q)
    d = mujoco.MjData(m)
    q = rng.normal(size=4)
    d.qpos[:4] = q / np.linalg.norm(q)
    d.qpos[4] = rng.uniform(-1, 1)
    d.qvel[:] = rng.normal(size=m.nv)
    mujoco.mj_forward(m, d)
    g = np.zeros(m.nv)
    springs = JointSprings(m)
    springs.add_to(d.qpos, g)
    np.testing.assert_allclose(-g, d.qfrc_spring, rtol=0, atol=1e-12)
    gk, Dk = np.zeros(m.nv), np.zeros((m.nv, m.nv))
    K.joint_passive(m.dof_damping.copy(), springs.rows, springs.coef, d.qpos, gk, Dk)
    np.testing.assert_allclose(-gk, d.qfrc_spring, rtol=0, atol=1e-12)
    np.testing.assert_allclose(-Dk @ d.qvel, d.qfrc_damper, rtol=0, atol=1e-12)


def test_plants_without_joint_terms_get_empty_tables(box_arm):
    """A plant without joint damping or springs (every shipped plant) gets no joint rows,
    so its D and g are computed exactly as before (bit for bit: nothing is added)."""
    stack = build_stack(box_arm, box_arm.make_data(), ScenarioSpec())
    ctl = HierarchicalController(box_arm, stack, make_law("csma"), Gains(), backend="numba")
    fp = ctl._fast_path()
    assert fp.dmp.shape == (0,) and fp.spi.shape == (0, 3) and fp.spf.shape == (0, 8)
    assert ctl.view.damping.dof_damping.shape == (0,) and len(ctl.view.springs.rows) == 0


# ----------------------------------------------------------------------------- closed loop
SPRUNG_ARM = TESTS_DIR / "models" / "sprung_arm.xml"
#: gains for the test plant (a 56 kg vehicle with a 6 kg arm, not the AIAUV the shipped sets
#: were chosen for), each meeting its law's conditions: the error decays at K'_p = 3 (10 for
#: the OSC pair, their shipped sets) once s is reached. SMC / CSMA: the standard law's K'_d =
#: 200 instead of the paper's 3 (s decays at K'_d / Lambda, 3 / 56 1/s on the base with 3) and
#: a small K'_s (f = 0: the sliding condition K'_s >= |Jbar^+T f| = 0 holds for any K'_s > 0;
#: the paper's K'_s = 5 with eps = 0.01 leaves CSMA's boundary layer unresolved on this light
#: arm, 6.3 per 1 ms step, and it chatters at 0.13 cm).
TEST_GAINS = {
    "standard": ("controller.kp=3",),
    "hydrodynamic": ("controller.kp=3",),
    "smc": ("controller.kd=200", "controller.ks=0.05"),
    "csma": ("controller.kd=200", "controller.ks=0.05"),
    "osc": (),
    "osc_successive": (),
}


def conf(law: str, *overrides: str, mjcf=DAMPED_ARM) -> dict:
    """``controller=law`` with :data:`TEST_GAINS` on the damped arm, no model error, f = 0,
    5 s (steady state after 4 s)."""
    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base=None):
        cfg = compose("config", overrides=[
            f"controller={law}", "quiet=true", f"plant.mjcf={mjcf}",
            "plant.keyframe=home", "plant.quadratic_drag=false", "model_error=none",
            "disturbance=none", "scenario=short", "scenario.duration=5.0",
            "scenario.transient=4.0", *TEST_GAINS[law], *overrides])
    return OmegaConf.to_container(cfg, resolve=True)


@pytest.mark.parametrize("law", MODEL_LAWS)
def test_model_based_laws_converge_on_the_damped_arm(law):
    """Exact model, no disturbance: the ee error is below 1e-4 m over the whole steady-state
    window (before issue 26 the joint damping and springs were unknown to the controller).
    The standard law (12) has no damping term (Table 1: only (13)-(16) compensate D), so it
    runs on the same plant without the joint damping (its springs, in g, kept)."""
    r = Experiment(conf(law, mjcf=SPRUNG_ARM if law == "standard" else DAMPED_ARM)).run()
    mt = r.metrics
    assert r.status == "ok", r.message
    assert mt["pos_max_cm"] < 1e-2, (law, mt["pos_max_cm"])
    assert any(t.startswith("joint limit:") for t in mt["unmodelled"])
    assert not any(w.startswith("unmodelled:") for w in mt["warnings"]), mt["warnings"]
    assert mt["unmodelled_acting"] == []


# ----------------------------------------------------------------------------- unmodelled
def test_unmodelled_terms_of_the_shipped_plants():
    """The AIAUV: the fluid's nonlinear part and its joint limits; the space plant: its joint
    limits only (no fluid); a frictionless, limitless, contact-free plant: nothing."""
    aiauv = mujoco.MjModel.from_xml_path(str(PROJECT_ROOT / "mjcf" / "aiauv" / "aiauv.xml"))
    kinds = [t.split(":", 1)[0] for t in unmodelled_terms(aiauv)]
    assert kinds == ["fluid (nonlinear)", "joint limit"]
    space = mujoco.MjModel.from_xml_path(str(PROJECT_ROOT / "mjcf" / "space" / "space.xml"))
    assert [t.split(":", 1)[0] for t in unmodelled_terms(space)] == ["joint limit"]
    m = mujoco.MjModel.from_xml_path(str(DAMPED_ARM))
    m.jnt_limited[:] = 0
    assert unmodelled_terms(m, "RK4") == []
    assert [t.split(":", 1)[0] for t in unmodelled_terms(m, "Euler")] == ["implicit damping"]


def test_monitor_names_frictionloss_and_an_engaged_limit():
    m = mujoco.MjModel.from_xml_path(str(DAMPED_ARM))
    m.dof_frictionloss[7] = 0.5  # the elbow
    assert any(t.startswith("frictionloss:") and "elbow" in t for t in unmodelled_terms(m))
    m.opt.gravity[:] = 0.0
    d = mujoco.MjData(m)
    d.qpos[:] = m.qpos_spring  # every spring relaxed, no gravity, at rest: nothing loads
    mon = UnmodelledMonitor(m)  # the elbow, so neither its friction nor a limit acts
    mujoco.mj_forward(m, d)
    mon.sample(0.0, d)
    d.qvel[7] = 0.3  # the elbow moves: its dry friction acts
    d.qpos[m.jnt_qposadr[3]] = np.deg2rad(155)  # the wrist past its 150 deg limit
    mujoco.mj_forward(m, d)
    mon.sample(0.01, d)
    assert mon.metrics()["unmodelled_acting"] == ["frictionloss", "joint limit"] or \
        mon.metrics()["unmodelled_acting"] == ["joint limit", "frictionloss"]
    w = mon.warnings()
    assert any(x.startswith("unmodelled: frictionloss on ['elbow'] acted at 1 of 2") for x in w)
    assert any(x.startswith("unmodelled: joint limit on ['wrist'] acted at 1 of 2") for x in w)


def test_random_model_error_perturbs_the_joint_terms():
    exp = Experiment(conf("csma", "model_error=random", "seed=3"))
    p, view = exp.perturbation, exp.controller.view
    m = exp.model
    assert p.joint_damping.shape == (m.nv,) and p.joint_stiffness.shape == (3,)
    assert np.all(np.abs(p.joint_damping - 1) <= 0.4) and np.any(p.joint_damping != 1)
    assert np.all(np.abs(p.joint_stiffness - 1) <= 0.02)
    np.testing.assert_array_equal(view.damping.dof_damping, m.dof_damping * p.joint_damping)
    np.testing.assert_array_equal(view.springs.coef[:, 0], m.jnt_stiffness[1:] * p.joint_stiffness)


def test_a_run_names_an_engaged_joint_limit():
    """Through the closed loop (compiled, chunked): f = 1 N m absolute on every component (the
    UVMS scenario's former disturbance, above its 0.6 N m wrist motor) drives wrist joint B
    onto its range limit from t ~ 0.24 s under (12) (docs/known-model.md); the run lists the
    limits and names the engaged one in its warnings."""
    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base=None):
        cfg = compose("config", overrides=["controller=standard", "quiet=true", "plant=uvms",
                                           "disturbance=paper", "disturbance.scale=absolute",
                                           "scenario=uvms_short", "scenario.duration=0.6",
                                           "scenario.transient=0.3"])
    mt = Experiment(OmegaConf.to_container(cfg, resolve=True)).run().metrics
    assert [t.split(":", 1)[0] for t in mt["unmodelled"]] == ["fluid (nonlinear)", "joint limit"]
    assert mt["unmodelled_acting"] == ["joint limit"]
    w = [x for x in mt["warnings"] if x.startswith("unmodelled:")]
    assert len(w) == 1 and w[0].startswith("unmodelled: joint limit on ['B'] acted at"), w
