# Search space of benchmarks.tune for the operational-space law osc_successive: gain -> [low, high],
# log-uniform, a decade either side of its task PD gains (K_P = 10, K_D = 6.3, conf/controller/osc_successive.yaml).
space:
  kp: [1.0, 100.0]
  kd: [0.63, 63.0]
