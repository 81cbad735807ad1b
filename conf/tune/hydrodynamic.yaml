# Search space of benchmarks.tune for the hydrodynamic law: gain -> [low, high], log-uniform, about
# a decade either side of the paper's gains (K'_p = 1.2, K'_d = 200; K'_s is unused by this law).
# Override one range with tune.space.kp=[0.5,10]; drop a gain from the search with ~tune.space.kd.
space:
  kp: [0.1, 20.0]
  kd: [20.0, 2000.0]
# The UVMS and space plants: K'_p (a rate, 1/s) as on the AIAUV; K'_d of their per-task lambda_rate
# sets (conf/controller/*.yaml) scaled by one factor, the same decade either side (1 = the set).
plant_space:
  uvms:
    kp: [0.1, 20.0]
    kd_scale: [0.1, 10.0]
  space:
    kp: [0.1, 20.0]
    kd_scale: [0.1, 10.0]
