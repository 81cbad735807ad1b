# Search space of benchmarks.tune for TPIK + velocity PI (tpik): gain -> [low, high], log-uniform, a
# decade either side of its gains (conf/controller/tpik.yaml: kinematic gain kp = 1/s, velocity loop
# kd = k_v = 5, ki = k_i = 5, DLS damping lambda_max = 0.05); the literature set `published`
# (4, 10, 25, 0.005) lies inside.
space:
  kp: [0.1, 10.0]
  kd: [0.5, 50.0]
  ki: [0.5, 50.0]
  dls_damping: [0.001, 0.5]
