# The sliding-mode law (14): (13) minus K_s sgn(s).
# Gains K'_p, K'_d, K'_s (scalars times I, or one entry per task) come from the gain set
# selected by `gain_set`; add your own set with
# `+controller.gain_sets.mine={kp:2,kd:5,ks:8} controller.gain_set=mine`; `controller.kp=5` still overrides.
defaults:
  - schema_controller
  - _self_

name: smc
gain_set: ${plant.gain_set}  # the plant's set (plant.gain_set: paper on the AIAUV)
gain_sets:
  paper:  # the paper's values (Section 6)
    kp: 3.0
    kd: 3.0
    ks: 5.0
  space_capped:  # benchmarks.plant_gains plant=space scenario=space_short --authority-cap 0.5 (benchmarks/plant_gains/space_capped.json): infeasible: authority cap: the run-corrected K'_s needs 0.505 of DoF 5
    kp: 0.006972
    kd: [[0.3207, 0.2487, 0.2417, 0.002291, 0.1471, 0.1232], [9.04, 9.087, 9.087, 0.000502, 0.001857, 0.0001339], 6.623, 2.556, 0.1504, 23.47, 0.007995, 0.000574]
    ks: [[0.5345, 4.621, 1.697, 13.6, 12.03, 9.718], [15.06, 15.13, 15.15, 0.09017, 0.2711, 0.01365], 11.06, 4.253, 0.251, 39.28, 0.01332, 0.0009552]
  # the plant's tuned set (plant.tuned_gain_set: tuned_aiauv, tuned_uvms, tuned_space; null where
  # this law has none for the plant)
  tuned: ${oc.select:controller.gain_sets.${plant.tuned_gain_set},null}
  tuned_aiauv:  # benchmarks.tune on aiauv, scenario=paper, 30 trials, seed 0: NO feasible trial: the least infeasible one
    # (error 0.56 vs the paper gains' 0.189; (12) paper = 1); provenance: benchmarks/tuned/aiauv-smc/best.yaml
    kp: 2.151
    kd: 14.93
    ks: 2.49
  uvms:  # benchmarks.plant_gains plant=uvms scenario=uvms_short (benchmarks/plant_gains/uvms.json): infeasible: energy_thrusters 4.93 x the reference's (> 1)
    kp: 3
    kd: [[6.35, 3.08, 3.9, 0.0329, 1.37, 0.345], [15.1, 14.9, 19, 2.99, 7.07, 6.77], 0.0125, 0.0437, 0.0165, 0.00823]
    ks: [[19.55, 5.811, 6.5, 0.1373, 2.28, 5.387], [29.47, 24.8, 31.6, 8.146, 11.8, 11.3], 0.0208, 0.0729, 0.0275, 0.0137]
  space:  # benchmarks.plant_gains plant=space scenario=space_short (benchmarks/plant_gains/space.json): infeasible: energy_thrusters 2.26 x the reference's (> 1); saturated_f
    kp: 3
    kd: [[138, 107, 104, 0.986, 63.3, 53], [3890, 3910, 3910, 0.216, 0.799, 0.0576], 2850, 1100, 64.7, 10100, 3.44, 0.247]
    ks: [[0.4831, 4.247, 1.56, 12.5, 11.05, 8.932], [12.8, 8.493, 13.92, 0.09014, 0.271, 0.01364], 5.805, 4.064, 108, 8.664, 5.73, 7.117]
  tuned_uvms:  # benchmarks.tune on uvms, scenario=uvms, 30 trials, seed 0: feasible
    # (error 0.479 vs the uvms gains' 0.714; (12) uvms = 1); trial 23: kp=28.73, kd_scale=2.784, ks_scale=0.881
    # provenance: benchmarks/tuned/uvms-smc/best.yaml
    kp: 28.73
    kd: [[17.68, 8.575, 10.86, 0.09159, 3.814, 0.9605], [42.04, 41.48, 52.9, 8.324, 19.68, 18.85], 0.0348, 0.1217, 0.04594, 0.02291]
    ks: [[9.339, 4.52, 5.726, 0.04828, 2.009, 0.5057], [22.2, 21.85, 27.84, 4.396, 10.4, 9.955], 0.01832, 0.06422, 0.02423, 0.01207]
  tuned_space:  # benchmarks.tune on space, scenario=space, 30 trials, seed 0: NO feasible trial: the least infeasible one
    # (error 1.52 vs the space gains' 6.25; (12) space = 1); trial 28: kp=27.91, kd_scale=0.589, ks_scale=0.1025
    # provenance: benchmarks/tuned/space-smc/best.yaml
    kp: 27.91
    kd: [[81.28, 63.02, 61.26, 0.5808, 37.28, 31.22], [2291, 2303, 2303, 0.1272, 0.4706, 0.03393], 1679, 647.9, 38.11, 5949, 2.026, 0.1455]
    ks: [[23.57, 18.24, 17.83, 0.1681, 10.87, 9.051], [664.2, 667.3, 668.3, 0.0368, 0.1363, 0.00984], 487.9, 187.6, 11.07, 1732, 0.5873, 0.04213]
kp: ${.gain_sets.${.gain_set}.kp}
kd: ${.gain_sets.${.gain_set}.kd}
ks: ${.gain_sets.${.gain_set}.ks}
eps: 0.01  # sat_eps of (15)
sv_tol: 0.01  # singular-value cut-off of the weighted pseudo-inverse
