# The paper's scenario on the ETS-VII space manipulator (mjcf/space/README.md, "Scenario"): start
# in keyframe `work`, 10 cm off the reference along each inertial axis (end effector and base),
# the end effector moves 20 cm forth and back along x (x_0 + 0.2 sin(2 pi t / 10)): 10 % of the
# arm's ~2 m reach. Task stack ee pose > base pose > 6 joint angles (m = 18 > d = 12).
defaults:
  - paper
  - _self_

name: space
duration: 20.0
transient: 5.0
offset: [0.1, 0.1, 0.1]
ee_amplitude: [0.2, 0.0, 0.0]
ee_period: 10.0
tasks: [ee_pose, base_pose, joints]
disturbance_scale: authority  # f_i = disturbance.ratio x authority of DoF i (vmsctl.authority)
