# The standard law (12): Garofalo & Ott (2020) extended to VMS.
# Gains K'_p, K'_d, K'_s (scalars times I, or one entry per task) come from the gain set
# selected by `gain_set`; add your own set with
# `+controller.gain_sets.mine={kp:2,kd:5,ks:8} controller.gain_set=mine`; `controller.kp=5` still overrides.
defaults:
  - schema_controller
  - _self_

name: standard
gain_set: ${plant.gain_set}  # the plant's set (plant.gain_set: paper on the AIAUV)
gain_sets:
  paper:  # the paper's values (Section 6)
    kp: 1.2
    kd: 200.0
    ks: 0.0
  space_capped:  # benchmarks.plant_gains plant=space scenario=space_short --authority-cap 0.5 (benchmarks/plant_gains/space_capped.json): infeasible: loses control at f = 0: ends at 31.7 cm > initial 17.3 cm 
    kp: 0.002087
    kd: [[16, 12.4, 12.1, 0.1144, 7.339, 6.139], [450.4, 452.1, 453.9, 0.02504, 0.09269, 0.006678], 330.4, 127.1, 7.512, 1177, 0.3982, 0.02852]
    ks: [[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], 0, 0, 0, 0, 0, 0]
  # the plant's tuned set (plant.tuned_gain_set: tuned_aiauv, tuned_uvms, tuned_space; null where
  # this law has none for the plant)
  tuned: ${oc.select:controller.gain_sets.${plant.tuned_gain_set},null}
  tuned_aiauv:  # benchmarks.tune on aiauv, scenario=paper, 30 trials, seed 0: feasible
    # (error 0.254 vs the paper gains' 1; (12) paper = 1); provenance: benchmarks/tuned/aiauv-standard/best.yaml
    kp: 2.883
    kd: 374.1
    ks: 0.0
  uvms:  # benchmarks.plant_gains plant=uvms scenario=uvms_short (benchmarks/plant_gains/uvms.json): feasible
    kp: 1.2
    kd: [[424, 205, 260, 2.19, 91.3, 23], [1010, 991, 1270, 200, 471, 451], 0.83, 2.91, 1.1, 0.549]
    ks: [[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], 0, 0, 0, 0]
  space:  # benchmarks.plant_gains plant=space scenario=space_short (benchmarks/plant_gains/space.json): feasible
    kp: 1.2
    kd: [[9200, 7130, 6960, 65.8, 4220, 3530], [259000, 260000, 261000, 14.4, 53.3, 3.84], 190000, 73100, 4320, 677000, 229, 16.4]
    ks: [[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], 0, 0, 0, 0, 0, 0]
  tuned_uvms:  # benchmarks.tune on uvms, scenario=uvms, 30 trials, seed 0: feasible
    # (error 0.431 vs the uvms gains' 1; (12) uvms = 1); trial 14: kp=18.93, kd_scale=1.411
    # provenance: benchmarks/tuned/uvms-standard/best.yaml
    kp: 18.93
    kd: [[598.3, 289.3, 366.9, 3.09, 128.8, 32.45], [1425, 1398, 1792, 282.2, 664.6, 636.4], 1.171, 4.106, 1.552, 0.7746]
    ks: [[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], 0, 0, 0, 0]
  tuned_space:  # benchmarks.tune on space, scenario=space, 30 trials, seed 0: feasible
    # (error 0.593 vs the space gains' 1; (12) space = 1); trial 24: kp=0.4641, kd_scale=2.271
    # provenance: benchmarks/tuned/space-standard/best.yaml
    kp: 0.4641
    kd: [[20890, 16190, 15810, 149.4, 9584, 8017], [588200, 590500, 592700, 32.7, 121, 8.721], 431500, 166000, 9811, 1.537e+06, 520.1, 37.24]
    ks: [[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], 0, 0, 0, 0, 0, 0]
kp: ${.gain_sets.${.gain_set}.kp}
kd: ${.gain_sets.${.gain_set}.kd}
ks: ${.gain_sets.${.gain_set}.ks}
eps: 0.01  # sat_eps of (15)
sv_tol: 0.01  # singular-value cut-off of the weighted pseudo-inverse
