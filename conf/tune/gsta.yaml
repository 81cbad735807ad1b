# Search space of benchmarks.tune for the generalised super-twisting law gsta: gain -> [low, high],
# log-uniform, a decade either side of its gains (k1 = 8, k2 = 4, k3 = 0.2, conf/controller/gsta.yaml).
# K'_p = K'_d = 3 stay those of (14) (add them with tune.space.kp=[0.3,30] tune.space.kd=[0.3,30]).
space:
  k1: [0.8, 80.0]
  k2: [0.4, 40.0]
  k3: [0.02, 2.0]
