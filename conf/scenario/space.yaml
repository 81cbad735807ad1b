# The paper's scenario on the ETS-VII space manipulator (mjcf/space/README.md, "Scenario"), sized
# to the plant's authority (docs/space-scenario.md): start in keyframe `work`, 1 cm off the
# reference along each inertial axis (end effector and base); the end effector moves 6 cm along
# x and back in 10 s, starting at rest (x_0 + 0.03 (1 - cos(2 pi t / 10))). Task stack ee pose >
# base pose > 6 joint angles (m = 18 > d = 12). The paper's 10 cm offset, 20 cm amplitude and
# mid-stroke start asked the 100 N / 100 N m base for 140-322 x its authority at t = 0 (the
# 2692 kg system needs 4.6 s at half the authority to move 10 cm; the 20 cm stroke's peak
# acceleration alone asks base pitch for 2.5 x): measured by benchmarks.start_demand.
defaults:
  - paper
  - _self_

name: space
duration: 20.0
transient: 5.0
offset: [0.01, 0.01, 0.01]  # m: moved in 1.47 s at half the base's authority (<= half of 3 s)
ee_amplitude: [0.03, 0.0, 0.0]  # m: its peak acceleration asks <= 0.5 of any DoF's authority
ee_period: 10.0
ee_start: rest  # the sinusoid from its turning point: x_d_dot(0) = 0 (the paper's: 0.126 m/s)
tasks: [ee_pose, base_pose, joints]
disturbance_scale: authority  # f_i = disturbance.ratio x authority of DoF i (vmsctl.authority)
