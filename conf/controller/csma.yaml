# The continuous sliding-mode approximation (16): (13) minus K_s sat_eps(s).
# Gains K'_p, K'_d, K'_s (scalars times I, or one entry per task) come from the gain set
# selected by `gain_set`; add your own set with
# `+controller.gain_sets.mine={kp:2,kd:5,ks:8} controller.gain_set=mine`; `controller.kp=5` still overrides.
defaults:
  - schema_controller
  - _self_

name: csma
gain_set: ${plant.gain_set}  # the plant's set (plant.gain_set: paper on the AIAUV)
gain_sets:
  paper:  # the paper's values (Section 6)
    kp: 3.0
    kd: 3.0
    ks: 5.0
  space_capped:  # benchmarks.plant_gains plant=space scenario=space_short --authority-cap 0.5 (benchmarks/plant_gains/space_capped.json): infeasible: loses control at f = 0: ends at 40.5 cm > initial 17.3 cm 
    kp: 0.01045
    kd: [[0.4807, 0.3727, 0.3622, 0.003434, 0.2205, 0.1846], [13.55, 13.62, 13.62, 0.0007523, 0.002783, 0.0002006], 9.927, 3.831, 0.2254, 35.18, 0.01198, 0.0008603]
    ks: [[0.8011, 4.535, 1.665, 13.35, 11.8, 9.537], [22.57, 22.67, 22.71, 0.09017, 0.2711, 0.01365], 16.58, 6.374, 0.3762, 58.86, 0.01996, 0.001432]
  # the plant's tuned set (plant.tuned_gain_set: tuned_aiauv, tuned_uvms, tuned_space; null where
  # this law has none for the plant)
  tuned: ${oc.select:controller.gain_sets.${plant.tuned_gain_set},null}
  tuned_aiauv:  # benchmarks.tune on aiauv, scenario=paper, 30 trials, seed 0: feasible
    # (error 0.186 vs the paper gains' 0.186; (12) paper = 1); provenance: benchmarks/tuned/aiauv-csma/best.yaml
    kp: 3.0
    kd: 3.0
    ks: 5.0
  uvms:  # benchmarks.plant_gains plant=uvms scenario=uvms_short (benchmarks/plant_gains/uvms.json): infeasible: energy_thrusters 4.24 x the reference's (> 1); energy_join
    kp: 3
    kd: [[6.35, 3.08, 3.9, 0.0329, 1.37, 0.345], [15.1, 14.9, 19, 2.99, 7.07, 6.77], 0.0125, 0.0437, 0.0165, 0.00823]
    ks: [[19.55, 5.811, 6.5, 0.1373, 2.28, 5.387], [29.47, 24.8, 31.6, 8.146, 11.8, 11.3], 0.0208, 0.0729, 0.0275, 0.0137]
  space:  # benchmarks.plant_gains plant=space scenario=space_short (benchmarks/plant_gains/space.json): feasible
    kp: 3
    kd: [[138, 107, 104, 0.986, 63.3, 53], [3890, 3910, 3910, 0.216, 0.799, 0.0576], 2850, 1100, 64.7, 10100, 3.44, 0.247]
    ks: [[0.4831, 4.247, 1.56, 12.5, 11.05, 8.932], [12.8, 8.493, 13.92, 0.09014, 0.271, 0.01364], 5.805, 4.064, 108, 8.664, 5.73, 7.111]
  tuned_uvms:  # benchmarks.tune on uvms, scenario=uvms, 30 trials, seed 0: feasible
    # (error 0.41 vs the uvms gains' 0.707; (12) uvms = 1); trial 22: kp=18.3, kd_scale=0.3785, ks_scale=1.42
    # provenance: benchmarks/tuned/uvms-csma/best.yaml
    kp: 18.3
    kd: [[2.403, 1.166, 1.476, 0.01245, 0.5185, 0.1306], [5.715, 5.64, 7.192, 1.132, 2.676, 2.562], 0.004731, 0.01654, 0.006245, 0.003115]
    ks: [[15.05, 7.285, 9.23, 0.07782, 3.238, 0.8151], [35.78, 35.22, 44.87, 7.086, 16.76, 16.05], 0.02954, 0.1035, 0.03905, 0.01945]
  tuned_space:  # benchmarks.tune on space, scenario=space, 30 trials, seed 0: feasible
    # (error 1.38 vs the space gains' 2.85; (12) space = 1); trial 22: kp=20.94, kd_scale=1.467, ks_scale=0.1056
    # provenance: benchmarks/tuned/space-csma/best.yaml
    kp: 20.94
    kd: [[202.4, 157, 152.6, 1.446, 92.86, 77.75], [5707, 5736, 5736, 0.3169, 1.172, 0.0845], 4181, 1614, 94.91, 14820, 5.046, 0.3623]
    ks: [[24.29, 18.8, 18.37, 0.1732, 11.19, 9.324], [684.3, 687.5, 688.5, 0.03791, 0.1404, 0.01014], 502.7, 193.2, 11.4, 1785, 0.6051, 0.0434]
kp: ${.gain_sets.${.gain_set}.kp}
kd: ${.gain_sets.${.gain_set}.kd}
ks: ${.gain_sets.${.gain_set}.ks}
eps: 0.01  # sat_eps of (15)
sv_tol: 0.01  # singular-value cut-off of the weighted pseudo-inverse
