# The paper's scenario (Section 6; docs/implementation.md, Scenario): C-shape start 10 cm off the reference along each
# inertial axis, the end effector moves 20 cm forth and back along x (x_0 + 0.2 sin(2 pi t / 10)),
# task stack ee pose > base pose > 8 joint angles; steady state after a 5 s transient.
defaults:
  - schema_scenario
  - _self_

name: paper
duration: 20.0  # s
transient: 5.0  # s
offset: [0.1, 0.1, 0.1]  # m
ee_amplitude: [0.2, 0.0, 0.0]  # m
ee_period: 10.0  # s
tasks: [ee_pose, base_pose, joints]
