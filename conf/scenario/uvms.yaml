# The paper's scenario scaled to the UVMS (mjcf/uvms/README.md, "Scenario"): start in keyframe
# `work`, 3 cm off the reference along each inertial axis (end effector and base), the end
# effector moves 5 cm forth and back along x (x_0 + 0.05 sin(2 pi t / 10)): the AIAUV's 10 cm /
# 20 cm on its 4.5 m body become 3 cm / 5 cm on the arm's ~0.35 m reach (about 15 %).
# Task stack ee pose > base pose > 4 joint angles (m = 16 > d = 10); steady state after 5 s.
defaults:
  - paper
  - _self_

name: uvms
duration: 20.0
transient: 5.0
offset: [0.03, 0.03, 0.03]
ee_amplitude: [0.05, 0.0, 0.0]
ee_period: 10.0
tasks: [ee_pose, base_pose, joints]
disturbance_scale: authority  # f_i = disturbance.ratio x authority of DoF i (vmsctl.authority)
