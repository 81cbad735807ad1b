# Search space of benchmarks.tune for the smc law: gain -> [low, high], log-uniform, about
# a decade either side of the paper's gains (K'_p = K'_d = 3, K'_s = 5).
# Override one range with tune.space.kp=[0.5,10]; drop a gain from the search with ~tune.space.ks.
space:
  kp: [0.3, 30.0]
  kd: [0.3, 30.0]
  ks: [0.5, 50.0]
# The UVMS and space plants: K'_p (a rate, 1/s) as on the AIAUV; K'_d, K'_s of their per-task
# lambda_rate sets (conf/controller/*.yaml) scaled by one factor each, the same decade either side
# (1 = the set).
plant_space:
  uvms:
    kp: [0.3, 30.0]
    kd_scale: [0.1, 10.0]
    ks_scale: [0.1, 10.0]
  space:
    kp: [0.3, 30.0]
    kd_scale: [0.1, 10.0]
    ks_scale: [0.1, 10.0]
